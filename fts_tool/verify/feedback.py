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

from dataclasses import dataclass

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
    """Margins and closed loops of a feedback design on one plant (see the module doc).

    Attributes
    ----------
    omega : (n,) ndarray of float
        The sampled loop's grid, rad/s, below the Nyquist frequency.
    loop : (n,) ndarray of complex
        The loop that runs, L = C_d z^-m P_d, on ``omega``.
    margins : Margins
        Its margins, with the crossing exactly at the Nyquist frequency when there is one.
    loop_record : LoopMetrics
        The report's record of the sampled loop.
    continuous_record : LoopMetrics
        The record of the continuous design loop C(s) P(s).
    continuous_omega : (k,) ndarray of float
        The continuous loop's grid, rad/s.
    continuous_loop : (k,) ndarray of complex
        C(s) P(s) on ``continuous_omega``.
    dob_record, dob_continuous_record : LoopMetrics or None
        The loop broken at the plant input with the DOB, sampled and continuous; None without
        a DOB.
    closed : dict of str to (n,) ndarray of complex
        r -> y of each configuration on ``omega`` (sampled).
    closed_records : dict of str to ClosedLoopMetrics
        Bandwidth, peak and stability of each configuration.
    continuous_stable : dict of str to bool
        Stability of each continuous configuration.
    full : str
        Name of the full configuration (the last of ``closed``).

    Notes
    -----
    It carries no warnings: what the analysis finds out of order is a check of the report (an
    unstable configuration, the DOB's included, fails its ``closed_loop_stable`` gate) or an
    InputError (stability that cannot be decided, an undeclared unstable open loop).
    """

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


def configuration_names(blocks: dict[str, object]) -> list[str]:
    """pid, pid+ff, pid+ff+dob (or pid+dob), as the blocks allow.

    Parameters
    ----------
    blocks : dict of str to object
        The controller's blocks by name; only the presence of ``"feedforward"`` and
        ``"dob_q"`` is read.

    Returns
    -------
    list of str
        ``"pid"`` first, then ``"pid+ff"`` with a feedforward, then ``"pid+ff+dob"`` (or
        ``"pid+dob"`` without a feedforward) with a DOB; the last is the full configuration.
    """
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
    """The continuous and the sampled view of the plant, with a grid for each.

    On the model (the default): the continuous view carries the model with its delay; the
    sampled view its exact ZOH equivalent at the loop's rate with the computation delay,
    the hold delay taken off the model's delay first; the continuous grid is
    :func:`~fts_tool.verify.common.analysis_grid` of the model and the controller, the sampled
    grid resolves the plant's modes up to 0.999 x the Nyquist frequency. On the FRF
    (``opts.use_frf``): both views are the measured lines (the sampled one with the hold delay
    removed from the measurement and only the lines below 0.999 x the Nyquist frequency), the
    grids the lines; the integrators come from the model when the plant has one, else from
    ``opts``, else the controller's design record; the unstable poles from ``opts``, else the
    design record, else 0.

    Parameters
    ----------
    plant : Plant
        The plant (its model, or its FRF with ``opts.use_frf``).
    c_cont : Tf
        The continuous feedback controller C(s), whose poles widen the continuous grid.
    loop : LoopSettings
        The sampled loop: rate (Hz), computation delay (samples), hold delay (s).
    opts : VerifyOptions
        ``use_frf``, ``open_loop_integrators`` and ``open_loop_unstable_poles`` are read.
    hint_hz : float, optional
        A frequency both grids must include (the crossover spec), Hz; unused on the FRF,
        whose grids are its lines.
    controller : Controller, optional
        The controller whose design record gives the FRF's integrator and unstable-pole counts
        when ``opts`` does not.
    name : str, optional
        The plant's name, to find its own record in a design made on several plants.

    Returns
    -------
    _Views
        ``continuous`` and ``sampled`` (:class:`fts_tool.lti.PlantView`), ``grid`` and
        ``sampled_grid`` (rad/s) and ``model`` (the plant's model, or None for an FRF-only
        plant).

    Raises
    ------
    InputError
        ``use_frf`` is given but the plant has no FRF; the FRF has fewer than two lines below
        the Nyquist frequency; the hold delay exceeds the model's delay
        (:func:`~fts_tool.verify.sampling.plant_delay_after_hold`).
    """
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
    missing (an FRF cannot tell).

    Parameters
    ----------
    res : LoopResult
        A loop's analysis (:func:`fts_tool.lti.analyse_loop`).
    what : str
        The loop's name in the messages (``"sampled loop"``, ``"damping loop"``, ...).

    Returns
    -------
    LoopResult
        ``res`` itself, unchanged.

    Raises
    ------
    InputError
        The closed-loop stability could not be decided (``res.undecided``), or the Nyquist
        count of unstable closed-loop poles is negative (the loop encircles -1 the wrong way:
        the open loop has unstable poles that were not declared).
    """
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
    """A sampled loop's analysis, its margins with the Nyquist-frequency crossing, record.

    Parameters
    ----------
    k : DTf or InputLoop
        The discrete controller as it runs (the feedback block, or the loop broken at the
        plant input with a DOB, :func:`fts_tool.lti.input_loop_controller`).
    view : PlantView
        The sampled view of the plant (exact ZOH equivalent or FRF, with the computation
        delay).
    grid : (n,) ndarray of float
        The analysis grid, rad/s, below the Nyquist frequency.
    loop : LoopSettings
        Its rate (Hz) and computation delay (samples) go into the record.
    what : str
        The loop's name in the messages.

    Returns
    -------
    res : LoopResult
        The analysis (``res.loop`` is L on ``grid``).
    margins : Margins
        Its margins, with the phase crossing exactly at the Nyquist frequency when there is one.
    record : LoopMetrics
        The report's record of the sampled loop.

    Raises
    ------
    InputError
        Raised by :func:`checked`: the stability cannot be decided or the count is negative.
    """
    res = checked(analyse_loop(k, view, grid), what)
    m = res.margins  # with the Nyquist-frequency edge (analyse_loop adds it)
    rec = loop_metrics(m, res.stable, res.unstable_closed_loop_poles,
                       sample_rate_hz=loop.sample_rate_hz,
                       computation_delay_samples=loop.computation_delay_samples)
    return res, m, rec


def closed_record(t: CArray, w: Array, stable: bool) -> ClosedLoopMetrics:
    """Bandwidth, peak and stability of a closed loop r -> y given on ``w``.

    Parameters
    ----------
    t : (n,) ndarray of complex
        The closed loop T(j w) (or T(e^{j w T_s})) on ``w``.
    w : (n,) ndarray of float
        The grid, rad/s, increasing; its first point is the low-frequency reference.
    stable : bool
        The configuration's stability, recorded as it is.

    Returns
    -------
    ClosedLoopMetrics
        The -3 dB bandwidth (Hz, :func:`fts_tool.lti.bandwidth_hz`), the peak of |T| in dB
        relative to |T| at ``w[0]`` and its frequency (Hz), and ``closed_loop_stable``;
        non-finite values as None.
    """
    mag = np.abs(t)
    return ClosedLoopMetrics(bandwidth_hz=finite(bandwidth_hz(t, w)),
                             peak_db=finite(20 * np.log10(np.max(mag) / mag[0])),
                             peak_hz=finite(rad_s_to_hz(w[int(np.argmax(mag))])),
                             closed_loop_stable=bool(stable))


def closed_loops(blocks: dict[str, DTf] | dict[str, Tf], pw: CArray, w: Array
                  ) -> dict[str, CArray]:
    """r -> y of every configuration from the blocks' and the plant's responses.

    With C the feedback, F the feedforward, Q and Q/P_m the DOB's blocks and P the plant:
    pid = C P / (1 + C P), pid+ff = (C + F) P / (1 + C P) and with the DOB
    (C + F) P / (1 - Q + P (C + Q/P_m)) (F = 0 without a feedforward).

    Parameters
    ----------
    blocks : dict of str to DTf, or dict of str to Tf
        ``"feedback"`` and, when present, ``"feedforward"``, ``"dob_q"`` and
        ``"dob_q_inverse_plant"``: discrete blocks for the sampled loop, continuous ones for the
        design loop.
    pw : (n,) ndarray of complex
        The plant's response on ``w`` as the loop sees it (sampled: with the hold and the
        computation delay).
    w : (n,) ndarray of float
        The grid, rad/s.

    Returns
    -------
    dict of str to (n,) ndarray of complex
        T(w) by configuration name (:func:`configuration_names`), the full one last.
    """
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
    """Both loops of the module docstring, on one plant.

    Parameters
    ----------
    plant : Plant
        The plant (model, or FRF with ``opts.use_frf``).
    c : Controller
        A feedback controller (PID or custom, with optional DOB and feedforward); a PID's
        crossover spec is added to the grids.
    loop : LoopSettings
        The loop that runs: discrete and continuous blocks, rate, computation and hold delays.
    opts : VerifyOptions
        ``use_frf`` and the FRF's declared pole counts are read.
    name : str, optional
        The plant's name (finds its record in a design made on several plants).

    Returns
    -------
    FeedbackAnalysis
        The sampled loop (grid, L, margins, record), the continuous design loop, the DOB loops'
        records (None without a DOB), the sampled closed loops of every configuration with their
        records, the continuous configurations' stability and the full configuration's name.

    Raises
    ------
    InputError
        From :func:`plant_views` (no FRF, too few lines below Nyquist, hold delay too large) or
        :func:`checked` (a loop's stability cannot be decided, or an undeclared unstable open
        loop).
    """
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
                            cont_stable, list(closed)[-1])
