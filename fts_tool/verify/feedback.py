"""Frequency-domain verification of a feedback controller (PID or custom) on one plant.

Every loop is analysed twice with :func:`fts_tool.lti.analyse_loop` (one implementation,
shared with tuning):

1. the loop that runs, which is checked: the discrete blocks the controller exports, the exact
   ZOH equivalent of the plant with its fractional delay (the hold the model was identified
   through removed first), and the computation delay z^-m; its closed-loop stability from the
   eigenvalues of the sampled loop (:func:`fts_tool.lti.closed_loop_eigenvalues`);
2. the continuous design loop C(s) P(s) with the plant's delay, reported for comparison.

Loops: the feedback loop L = C P (all margins, MATLAB conventions, plus the phase crossing a
sampled loop can have exactly at the Nyquist frequency, :mod:`fts_tool.lti.edge`); with a DOB
the loop broken at the plant input, L_u = (C + Q/P_m) P / (1 - Q) (FTS paper Fig. 3); and the
closed loops r -> y of each configuration (pid, pid+ff, pid+ff+dob) with their -3 dB bandwidth,
peak and stability (a configuration is stable when its loop is and its open-loop blocks, the
feedforward, are).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..artefacts import ClosedLoopMetrics, Controller, LoopMetrics, Plant
from ..errors import InputError
from ..lti import (
    DTf,
    InputLoop,
    LoopResult,
    Margins,
    PlantView,
    Tf,
    analyse_loop,
    bandwidth_hz,
    input_loop_controller,
    origin_poles,
)
from ..systems import plant_model
from ..units import hz_to_rad_s, rad_s_to_hz
from .common import VerifyOptions, analysis_grid, finite, loop_metrics
from .sampling import LoopSettings, plant_delay_after_hold

__all__ = ["FeedbackAnalysis", "analyse_feedback", "configuration_names", "plant_views",
           "closed_loops", "sampled_loop", "checked", "closed_record"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass
class FeedbackAnalysis:
    """Margins and closed loops of a feedback design on one plant (see the module doc)."""

    omega: Array
    loop: CArray
    margins: Margins
    loop_record: LoopMetrics
    continuous_record: LoopMetrics
    continuous_omega: Array
    continuous_loop: CArray
    dob_record: LoopMetrics | None
    dob_continuous_record: LoopMetrics | None
    closed: dict[str, CArray]
    closed_records: dict[str, ClosedLoopMetrics]
    continuous_stable: dict[str, bool]
    full: str
    warnings: list[str] = field(default_factory=list)


def configuration_names(blocks: dict[str, object]) -> list[str]:
    """pid, pid+ff, pid+ff+dob (or pid+dob), as the blocks allow."""
    names = ["pid"]
    if "feedforward" in blocks:
        names.append("pid+ff")
    if "dob_q" in blocks:
        names.append("pid+ff+dob" if "feedforward" in blocks else "pid+dob")
    return names


@dataclass(frozen=True)
class _Views:
    continuous: PlantView
    sampled: PlantView
    grid: Array
    sampled_grid: Array
    model: Tf | None


def _frf_counts(c: Controller | None, name: str | None) -> tuple[int, int]:
    """(integrators, unstable poles) the controller's design assumed for the FRF of the plant
    ``name`` (the only plant, the one of that name, or what every plant of the set shares)."""
    recs = list(c.design.plants) if c is not None and c.design is not None else []
    if len(recs) > 1:
        named = [r for r in recs if r.plant == name]
        if named:
            recs = named
    pairs = {(r.open_loop_integrators, r.open_loop_unstable_poles) for r in recs}
    return pairs.pop() if len(pairs) == 1 else (0, 0)


def plant_views(plant: Plant, c_cont: Tf, loop: LoopSettings, opts: VerifyOptions,
                hint_hz: float | None, controller: Controller | None = None,
                name: str | None = None) -> _Views:
    """The continuous and the sampled view of the plant, with a grid for each."""
    fs, m = loop.sample_rate_hz, loop.computation_delay_samples
    nyq = 0.999 * fs / 2
    if opts.use_frf:
        if plant.frf is None:
            raise InputError("${use_frf} given but the plant has no 'frf'", where="${plant}")
        f = np.asarray(plant.frf.freq_hz, float)
        h = np.asarray(plant.frf.re) + 1j * np.asarray(plant.frf.im)
        model = plant_model(plant) if plant.model is not None else None
        rec_i, rec_u = _frf_counts(controller, name)
        integrators = (origin_poles(model.den) if model is not None
                       else rec_i if opts.open_loop_integrators is None
                       else opts.open_loop_integrators)
        counts = dict(unstable_poles=rec_u if opts.open_loop_unstable_poles is None
                      else opts.open_loop_unstable_poles, integrators=integrators)
        cont = PlantView.of_frf(f, h, **counts, model=model)
        # the hold already in the measurement is removed before the hold's response is added
        h_free = h * np.exp(2j * np.pi * f * loop.hold_delay_s)
        keep = f < nyq
        if np.count_nonzero(keep) < 2:
            raise InputError(f"expected FRF lines below the Nyquist frequency {fs / 2:g} Hz, "
                             f"found {np.count_nonzero(keep)}", where="${plant}: frf")
        samp = PlantView.of_frf(f[keep], h_free[keep], fs, m, **counts, model=model)
        w = hz_to_rad_s(f)
        return _Views(cont, samp, w, w[keep], model)
    model = plant_model(plant)
    plant_delay_after_hold(model, loop.hold_delay_s, loop.hold_from)
    cont = PlantView.of_model(model)
    samp = PlantView.of_model(model, fs, m, hold_delay_s=loop.hold_delay_s)
    w = analysis_grid([model, c_cont], hint_hz)
    ws = samp.grid(rad_s_to_hz(w[0]), nyq, 4000, per_mode=1500,
                   extra_hz=[hint_hz] if hint_hz else None)
    return _Views(cont, samp, w, ws, model)


def checked(res: LoopResult, what: str) -> LoopResult:
    """``res``, refused when its Nyquist count says the open loop's unstable poles are
    missing (an FRF cannot tell)."""
    if res.undecided:
        raise InputError(f"the {what}'s closed-loop stability cannot be decided: "
                         f"{res.undecided}", where="${plant}: frf",
                         hint="measure lower (or higher) lines, or give the plant a model")
    z = res.unstable_closed_loop_poles
    if z is not None and z < 0:
        raise InputError(f"the {what} encircles -1 the wrong way (Nyquist count {z}): the "
                         "open loop is unstable", where="${controller}",
                         hint="give the number of unstable plant poles with "
                              "${open_loop_unstable_poles}")
    return res


def sampled_loop(k: DTf | InputLoop, view: PlantView, grid: Array, loop: LoopSettings,
                 what: str) -> tuple[LoopResult, Margins, LoopMetrics]:
    """A sampled loop's analysis, its margins with the Nyquist-frequency crossing, record."""
    res = checked(analyse_loop(k, view, grid), what)
    m = res.margins  # with the Nyquist-frequency edge (analyse_loop adds it)
    rec = loop_metrics(m, res.stable, res.unstable_closed_loop_poles,
                       sample_rate_hz=loop.sample_rate_hz,
                       computation_delay_samples=loop.computation_delay_samples)
    return res, m, rec


def closed_record(t: CArray, w: Array, stable: bool) -> ClosedLoopMetrics:
    """Bandwidth, peak and stability of a closed loop r -> y given on ``w``."""
    mag = np.abs(t)
    return ClosedLoopMetrics(bandwidth_hz=finite(bandwidth_hz(t, w)),
                             peak_db=finite(20 * np.log10(np.max(mag) / mag[0])),
                             peak_hz=finite(rad_s_to_hz(w[int(np.argmax(mag))])),
                             closed_loop_stable=bool(stable))


def closed_loops(blocks: dict[str, DTf] | dict[str, Tf], pw: CArray, w: Array
                  ) -> dict[str, CArray]:
    """r -> y of every configuration from the blocks' and the plant's responses."""
    cw = blocks["feedback"].response(w)
    loop = cw * pw
    out = {"pid": loop / (1 + loop)}
    fw = blocks["feedforward"].response(w) if "feedforward" in blocks else 0.0
    if "feedforward" in blocks:
        out["pid+ff"] = (cw + fw) * pw / (1 + loop)
    if "dob_q" in blocks:
        qw, qiw = blocks["dob_q"].response(w), blocks["dob_q_inverse_plant"].response(w)
        name = "pid+ff+dob" if "feedforward" in blocks else "pid+dob"
        out[name] = (cw + fw) * pw / (1 - qw + pw * (cw + qiw))
    return {k: np.asarray(v, dtype=complex) for k, v in out.items()}


def _stabilities(feedback_stable: bool, dob_stable: bool | None, ff_stable: bool | None
                 ) -> dict[str, bool]:
    out = {"pid": feedback_stable}
    if ff_stable is not None:
        out["pid+ff"] = feedback_stable and ff_stable
    if dob_stable is not None:
        name = "pid+ff+dob" if ff_stable is not None else "pid+dob"
        out[name] = dob_stable and (ff_stable is not False)
    return out


def analyse_feedback(plant: Plant, c: Controller, loop: LoopSettings, opts: VerifyOptions,
                     name: str | None = None) -> FeedbackAnalysis:
    """Both loops of the module docstring, on one plant."""
    warnings: list[str] = []
    cb, db = loop.continuous, loop.blocks
    hint = c.specs.crossover_hz if c.specs is not None and c.specs.strategy == "pid" else None
    views = plant_views(plant, cb["feedback"], loop, opts, hint, c, name)
    fb, m, rec = sampled_loop(db["feedback"], views.sampled, views.sampled_grid, loop,
                              "sampled loop")
    fc = checked(analyse_loop(cb["feedback"], views.continuous, views.grid), "loop")
    dob_rec = dob_cont = None
    dob_ok = dob_cont_ok = None
    if "dob_q" in db:
        kd = input_loop_controller(db["feedback"], db["dob_q"], db["dob_q_inverse_plant"])
        dres, _, dob_rec = sampled_loop(kd, views.sampled, views.sampled_grid, loop,
                                        "sampled loop with the DOB")
        kc = input_loop_controller(cb["feedback"], cb["dob_q"], cb["dob_q_inverse_plant"])
        dcont = checked(analyse_loop(kc, views.continuous, views.grid), "loop with the DOB")
        dob_cont = loop_metrics(dcont.margins, dcont.stable, dcont.unstable_closed_loop_poles)
        dob_ok, dob_cont_ok = dres.stable, dcont.stable
    ff = "feedforward" in db
    stable = _stabilities(fb.stable, dob_ok, db["feedforward"].is_stable() if ff else None)
    cont_stable = _stabilities(fc.stable, dob_cont_ok,
                               cb["feedforward"].is_stable() if ff else None)
    pw = views.sampled.response(views.sampled_grid)
    closed = closed_loops(db, pw, views.sampled_grid)
    records = {k: closed_record(t, views.sampled_grid, stable[k]) for k, t in closed.items()}
    return FeedbackAnalysis(views.sampled_grid, fb.loop, m, rec,
                            loop_metrics(fc.margins, fc.stable, fc.unstable_closed_loop_poles),
                            views.grid, fc.loop, dob_rec, dob_cont, closed, records,
                            cont_stable, list(closed)[-1], warnings)
