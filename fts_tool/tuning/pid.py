"""Feedback synthesis with DOB and feedforward (FTS paper Sec. III-B): ``tune_pid``.

The steps: every plant as the loop sees it (continuous, or sampled with the exact ZOH and
the delays) on a grid refined at its resonances (:mod:`~fts_tool.tuning.plants`); the LP of
Eqs. 10-11 on all of them at once, re-checked exactly with automatic grid refinement, then by
default its refinement on the true specs (:mod:`~fts_tool.tuning.synthesis`); the DOB (Eq. 12,
Proposition 1) and the feedforward (Eq. 14) on the first plant, with the loop broken at the
plant input checked against the same margins; the predicted figures; the discrete blocks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import NDArray

from .._args import checked_fields, expect_instance, expect_instances
from ..artefacts import (
    Controller,
    DesignRecord,
    PidGains,
    PidSpecs,
    Plant,
    PlantSpecs,
    SolverRecord,
    TrackingSine,
    TransferFunctionData,
)
from ..errors import FtsError, InfeasibleError, InputError
from ..lti import (
    METHODS,
    LoopSpecs,
    Margins,
    Tf,
    analyse_loop,
    controller_as_run,
    input_loop_controller,
)
from ..notices import records_warnings
from .blocks import discretize_blocks
from .design import DesignPlant, Problem
from .dob import DobParts, design_dob
from .exported import exported_loop_warnings, feedforward_departure
from .feedforward import FeedforwardParts, design_feedforward
from .lp import Lines, constraint_lines
from .plants import (
    LoopOptions,
    design_plant,
    frf_resolution_warnings,
    low_frequency_sign,
    plant_label,
)
from .records import predicted, stage_record
from .structures import STRUCTURES, Structure, auto_notches, lowpass, notch
from .synthesis import METHODS_PID, OBJECTIVES, DesignStages, run_design

__all__ = ["PidDesign", "PidOptions", "pid_tf", "tune_pid", "METHODS_PID", "LOOPS"]

LOOPS = ("sampled", "continuous")
DEFAULT_SAMPLE_RATE_HZ = 50e3
# dob_cutoff_hz="auto": the ladder of cut-offs tried, from the highest down. 800 Hz is the
# paper's DOB cut-off (Sec. IV-B), which on its own plant costs the loop at the plant input
# half its phase margin; 0.85^19 spans a factor 22.
DOB_AUTO_MAX_HZ = 800.0
DOB_AUTO_STEP = 0.85
DOB_AUTO_RUNGS = 20

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


def pid_tf(kp: float, ki: float, kd: float, pole_rad_s: float) -> Tf:
    """Eq. 9 as one transfer function: ((kp + kd W) s^2 + (kp W + ki) s + ki W)/(s (s + W)).

    C(s) = kp + ki/s + kd W s/(s + W), no fixed filters.

    Parameters
    ----------
    kp : float
        Proportional gain, plant input units per output unit (e.g. V/m).
    ki : float
        Integral gain, the same units per second (e.g. V/(m s)).
    kd : float
        Derivative gain, the same units times seconds (e.g. V s/m).
    pole_rad_s : float
        W, the derivative filter's pole, rad/s.

    Returns
    -------
    Tf
        C(s), delay-free, s in rad/s.
    """
    return Structure("pid", derivative_pole_rad_s=pole_rad_s).tf([kp, ki, kd])


@dataclass(frozen=True)
class PidOptions:
    """Every option of :func:`tune_pid` (SI; Hz where a name says ``_hz``).

    Specs (one value for every plant, or one per plant): ``gain_margin`` (absolute, > 1),
    ``phase_margin_deg``, ``crossover_hz`` (the lowest gain crossover, a minimum).

    Structure: ``structure`` "pid" (Eq. 9, derivative filter pole ``derivative_pole_rad_s``)
    or "laguerre" (``laguerre_order`` terms, pole ``laguerre_pole_hz``, default the
    crossover); fixed filters: notches at ``notch_hz`` and, with ``auto_notch``, at the first
    plant's lightly damped modes above the crossover (width ``notch_width``, the notch pole
    damping, in (0, 2] and above the damping of every mode notched), a Butterworth roll-off
    at ``lowpass_hz`` of ``lowpass_order``.

    Design: ``method`` "refine" (default: the LP, then the refinement on the true specs) or
    "lp" (the paper's: Eq. 11 in full on every plant, so each loop crosses l2 at its own
    ``crossover_hz``; with several plants that Eq. 11 cannot meet, the crossover bounded from
    below only, with a warning); ``objective`` "integral" (max ki) or "crossover" (max lowest
    crossover); ``max_sensitivity`` (None: max(Ms of the LP design, 2) for refine, none for
    lp; inf: none); ``max_controller_gain`` |C| bound above ``controller_gain_above_hz``
    (default 10x the crossover).

    Loop: ``loop`` "sampled" (default: design against the ZOH plant at ``sample_rate_hz``,
    default the rate of the first plant's identification data, else 50 kHz, with
    ``computation_delay_samples``; ``hold_delay_s`` of the model's delay is the hold of its
    identification, default the plant's ``model.hold_delay_s``, and is replaced by the exact
    one) or "continuous"; ``discretization`` "tustin" (pre-warped at the crossover) or "zoh"
    of the controller.

    Plants: ``use_frf`` designs on the measured FRFs (``open_loop_integrators`` poles at 0
    and ``open_loop_unstable_poles`` in the right half-plane each: an FRF cannot tell, and
    the Nyquist count needs them), ``grid_points`` log-spaced design points (refined at resonances),
    ``plant_labels`` their names in messages.

    DOB and feedforward: ``dob_cutoff_hz`` ("auto": the highest cut-off up to 800 Hz whose
    loop at the plant input keeps the margins, no DOB if none does), ``ff_cutoff_hz``
    ("auto": the paper's 2000 Hz, at most 0.2 of the sample rate, and no feedforward when P_m
    is non-minimum phase, whose inverse is unstable; a number: that cut-off, refused on such
    a P_m; None = none), ``dob_uncertainty`` (Proposition 1's bound). An explicit DOB
    cut-off whose loop at the plant input breaks the margins, which verification fails, is
    refused (an InfeasibleError) unless ``accept_dob_margins`` (then kept, with a warning).
    ``tracking_frequency_hz``/``tracking_amplitude``: the sine of the predicted tracking
    error (default: the FTS paper's 100 Hz, at most a fifth of the crossover spec; 5 um for
    a length output, else what one input unit gives there).
    """

    gain_margin: float | Sequence[float] = 1.5
    phase_margin_deg: float | Sequence[float] = 50.0
    crossover_hz: float | Sequence[float] = 500.0
    structure: str = "pid"
    derivative_pole_rad_s: float = 5e4
    laguerre_order: int = 4
    laguerre_pole_hz: float | None = None
    notch_hz: Sequence[float] = ()
    auto_notch: bool = False
    notch_width: float = 0.5
    lowpass_hz: float | None = None
    lowpass_order: int = 2
    method: str = "refine"
    objective: str = "integral"
    max_sensitivity: float | None = None
    max_controller_gain: float | None = None
    controller_gain_above_hz: float | None = None
    loop: str = "sampled"
    sample_rate_hz: float | None = None
    computation_delay_samples: int = 0
    hold_delay_s: float | None = None
    discretization: str = "tustin"
    grid_points: int = 4000
    use_frf: bool = False
    open_loop_integrators: int = 0
    open_loop_unstable_poles: int = 0
    plant_labels: Sequence[str] | None = None
    dob_cutoff_hz: float | Literal["auto"] | None = "auto"
    ff_cutoff_hz: float | Literal["auto"] | None = "auto"
    dob_uncertainty: float = 0.2
    accept_dob_margins: bool = False
    tracking_frequency_hz: float | None = None
    tracking_amplitude: float | None = None

    @property
    def rate(self) -> float:
        """The sample rate (Hz), resolved."""
        return float(DEFAULT_SAMPLE_RATE_HZ if self.sample_rate_hz is None else self.sample_rate_hz)

    @property
    def hold(self) -> float:
        """The hold delay (s), resolved."""
        return float(0.0 if self.hold_delay_s is None else self.hold_delay_s)


@dataclass(frozen=True)
class PidDesign:
    """Result of :func:`tune_pid`: the controller artefact plus what the plots need.

    Attributes
    ----------
    artefact : Controller
        The ``fts.controller`` record (without provenance).
    omega : (n,) ndarray of float
        The first plant's design grid, rad/s.
    plant_response : (n,) ndarray of complex
        The first plant on ``omega`` as the loop sees it.
    lines : Lines
        The constraint lines of Eq. 11 for its specs.
    crossover_rad_s : float
        Its crossover spec, rad/s.
    margins : Margins
        Its margins, re-checked on a fine grid.
    stages : DesignStages
        The LP and refined designs.
    loop_values : (n,) ndarray of complex
        L = C P on ``omega`` (as the loop runs it).
    """

    artefact: Controller
    omega: Array
    plant_response: CArray
    lines: Lines
    crossover_rad_s: float
    margins: Margins
    stages: DesignStages
    loop_values: CArray

    def loop(self) -> CArray:
        """L = C P on the design grid (as the loop runs it)."""
        return self.loop_values


def _per_plant(value: float | Sequence[float], n: int, name: str) -> list[float]:
    vals = [float(value)] if isinstance(value, int | float) else [float(v) for v in value]
    if len(vals) == 1:
        vals = vals * n
    if len(vals) != n:
        raise InputError(f"expected one {name} or one per plant ({n}), found {len(vals)}",
                         where="${" + name + "}")
    return vals


def _check(ok: bool, name: str, message: str, hint: str | None = None) -> None:
    if not ok:
        raise InputError(message, where="${" + name + "}", hint=hint)


def _validate_specs(gms: list[float], pms: list[float], fcs: list[float]) -> None:
    for gm, pm, fc in zip(gms, pms, fcs, strict=True):
        _check(gm > 1.0 and np.isfinite(gm), "gain_margin",
               f"expected a gain margin > 1 (absolute), found {gm}", "1.5 is 3.5 dB")
        _check(0.0 < pm <= 90.0, "phase_margin_deg",
               f"expected a phase margin in (0, 90] deg, found {pm}")
        _check(0.0 < fc < np.inf, "crossover_hz",
               f"expected a positive crossover frequency, found {fc} Hz")


MAX_RATE_HZ = 1e8  # as verify's bound


def _validate(o: PidOptions, n: int) -> None:
    fs = o.rate
    _check(0.0 < fs <= MAX_RATE_HZ, "sample_rate_hz",
           f"expected a sample rate in (0, {MAX_RATE_HZ:g}] Hz, found {fs:g} Hz")

    def cutoff(x: float | None) -> bool:
        return x is None or (0.0 < x < np.inf and x < fs / 2)

    choices = (("method", o.method, METHODS_PID), ("objective", o.objective, OBJECTIVES),
               ("loop", o.loop, LOOPS), ("structure", o.structure, STRUCTURES),
               ("discretization", o.discretization, METHODS))
    for name, value, allowed in choices:
        _check(value in allowed, name, f"unknown {name} {value!r}; expected one of: "
               f"{', '.join(allowed)}")
    checks = [
        (o.dob_cutoff_hz == "auto" or cutoff(o.dob_cutoff_hz),
         "dob_cutoff_hz", f"expected a positive DOB cut-off below "
         f"the Nyquist frequency, found {o.dob_cutoff_hz} Hz"),
        (o.ff_cutoff_hz == "auto" or cutoff(o.ff_cutoff_hz), "ff_cutoff_hz",
         f"expected a positive feedforward cut-off below the Nyquist frequency, found "
         f"{o.ff_cutoff_hz} Hz"),
        (50 <= o.grid_points <= 200_000, "grid_points",
         f"expected 50 to 200000 grid points, found {o.grid_points}"),
        (0 <= o.computation_delay_samples <= 100, "computation_delay_samples",
         f"expected 0 to 100 samples of computation delay, found {o.computation_delay_samples}"),
        (0.0 <= o.hold < np.inf, "hold_delay_s",
         f"expected a non-negative hold delay, found {o.hold} s"),
        (0 <= o.open_loop_integrators <= 3, "open_loop_integrators",
         f"expected 0 to 3 integrators, found {o.open_loop_integrators}"),
        (0 <= o.open_loop_unstable_poles <= 100, "open_loop_unstable_poles",
         f"expected 0 to 100 unstable poles, found {o.open_loop_unstable_poles}"),
        (o.max_sensitivity is None or o.max_sensitivity > 1.0, "max_sensitivity",
         f"expected a sensitivity bound > 1 (or inf), found {o.max_sensitivity}"),
        (o.max_controller_gain is None or 0 < o.max_controller_gain < np.inf,
         "max_controller_gain", f"expected a positive controller-gain bound, found "
         f"{o.max_controller_gain}"),
        (0.0 < o.dob_uncertainty < 1.0, "dob_uncertainty",
         f"expected a DOB uncertainty bound in (0, 1), found {o.dob_uncertainty}"),
        (o.laguerre_pole_hz is None or 0 < o.laguerre_pole_hz < np.inf, "laguerre_pole_hz",
         f"expected a positive Laguerre pole, found {o.laguerre_pole_hz} Hz"),
        (all(cutoff(f) for f in o.notch_hz), "notch_hz", f"expected notch frequencies above 0 "
         f"and below the Nyquist frequency {fs / 2:g} Hz, found "
         f"{', '.join(f'{f:g}' for f in o.notch_hz)} Hz"),
        (cutoff(o.lowpass_hz), "lowpass_hz", f"expected a roll-off frequency above 0 and below "
         f"the Nyquist frequency {fs / 2:g} Hz, found {o.lowpass_hz} Hz"),
        (0.0 < o.notch_width <= 2.0, "notch_width", f"expected a notch width (the notch "
         f"poles' damping) in (0, 2], found {o.notch_width}"),
        (o.controller_gain_above_hz is None or 0 < o.controller_gain_above_hz < np.inf,
         "controller_gain_above_hz", f"expected a positive frequency, found "
         f"{o.controller_gain_above_hz} Hz"),
    ]
    for ok, name, message in checks:
        _check(ok, name, message)
    _check(o.loop == "sampled" or o.computation_delay_samples == 0, "computation_delay_samples",
           f"expected no computation delay with the continuous loop (it has no samples), "
           f"found {o.computation_delay_samples}; design the sampled loop instead")
    fcs = _per_plant(o.crossover_hz, n, "crossover_hz")
    _validate_specs(_per_plant(o.gain_margin, n, "gain_margin"),
                    _per_plant(o.phase_margin_deg, n, "phase_margin_deg"), fcs)
    if o.loop == "sampled" and max(fcs) >= fs / 2:
        raise InputError(f"expected a crossover below the Nyquist frequency {fs / 2:g} Hz, "
                         f"found {max(fcs):g} Hz", where="${crossover_hz}")


def _from_plant(o: PidOptions, plant: Plant) -> PidOptions:
    """Sample rate and hold delay from the plant's identification when not given."""
    rate = o.sample_rate_hz
    if rate is None:
        rate = (plant.fit.sample_rate_hz if plant.fit and plant.fit.sample_rate_hz
                else DEFAULT_SAMPLE_RATE_HZ)
    hold = o.hold_delay_s
    if hold is None:
        hold = plant.model.hold_delay_s if plant.model is not None else 0.0
    return replace(o, sample_rate_hz=rate, hold_delay_s=hold)


@records_warnings
def tune_pid(plant: Plant | Sequence[Plant], options: PidOptions | None = None,
             **kwargs: Any) -> PidDesign:
    """Synthesise one feedback controller for one or more plants (FTS paper Eqs. 9-14).

    Parameters
    ----------
    plant : Plant or sequence of Plant
        P(s) from the command to the measured output (``model``, or ``frf`` with
        ``use_frf``); with several, the controller meets the specs on every one and the DOB
        and feedforward are designed on the first.
    options : PidOptions, optional
        Every option (see :class:`PidOptions`); keyword arguments override its fields.
    **kwargs
        Fields of :class:`PidOptions` by name (e.g. ``crossover_hz=500``,
        ``phase_margin_deg=50``); an unknown name is an ``InputError``.

    Returns
    -------
    PidDesign
        ``artefact`` is the ``fts.controller`` record; the margins re-checked on a fine grid,
        the stages of the design and the loop on the design grid come with it.

    Raises
    ------
    InputError
        A bad option or plant (:class:`~fts_tool.errors.InputTypeError`, also a
        ``TypeError``, for an argument of the wrong type, e.g. a path for ``plant``).
    InfeasibleError
        The specs cannot be met (the message names the spec, the plant and the frequency).
    """
    known = {f.name for f in fields(PidOptions)}
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise InputError(f"unknown option {unknown[0]!r}", where="tune_pid")
    if options is not None:
        expect_instance(options, PidOptions, "options")
    opts = checked_fields(replace(options or PidOptions(), **kwargs))
    plants = expect_instances(plant, Plant, "plant")
    opts = _from_plant(opts, plants[0])
    _validate(opts, len(plants))
    return _synthesise(plants, opts)


def _problem(plants: list[Plant], o: PidOptions) -> Problem:
    n = len(plants)
    gms, pms = _per_plant(o.gain_margin, n, "gain_margin"), _per_plant(o.phase_margin_deg, n,
                                                                       "phase_margin_deg")
    fcs = _per_plant(o.crossover_hz, n, "crossover_hz")
    sampled = o.loop == "sampled"
    lopts = LoopOptions(o.rate if sampled else None, o.computation_delay_samples,
                        o.hold, fcs[0] if sampled else None, o.grid_points, o.use_frf,
                        o.open_loop_integrators, o.open_loop_unstable_poles)
    dps = []
    for i, p in enumerate(plants):
        label, specs = plant_label(i, o.plant_labels), LoopSpecs(gms[i], pms[i], fcs[i])
        dps.append(design_plant(p, label, specs, lopts))
        if o.use_frf and p.model is not None:
            # the measurement where it was taken, its model between the lines (a resonance
            # narrower than the line spacing is only seen by the model)
            dps.append(design_plant(p, f"{label} (model)", specs, replace(lopts,
                                                                          use_frf=False)))
    for dp in dps:
        dp.method = o.discretization
    structure = Structure(cast(Literal["pid", "laguerre"], o.structure),
                          o.derivative_pole_rad_s, o.laguerre_order,
                          2 * np.pi * (o.laguerre_pole_hz or fcs[0]),
                          tuple(_filters(dps[0], o, fcs[0])), _sign(dps))
    above = o.controller_gain_above_hz if o.controller_gain_above_hz else 10 * fcs[0]
    return Problem(structure, dps, None, o.max_controller_gain, 2 * np.pi * above,
                   o.discretization)


def _sign(dps: list[DesignPlant]) -> float:
    """The common sign of the plants' low-frequency gain; plants of both signs are refused
    (no controller of one sign stabilises both)."""
    signs = [low_frequency_sign(dp) for dp in dps]
    if len(set(signs)) > 1:
        neg = [dp.label for dp, sg in zip(dps, signs, strict=True) if sg < 0]
        raise InputError(f"expected plants of one sign, found a negative low-frequency gain "
                         f"for {', '.join(neg)} only", where="${plant}")
    return signs[0]


def _filters(dp: DesignPlant, o: PidOptions, crossover_hz: float) -> list[Any]:
    out = [notch(f, 0.0, o.notch_width) for f in o.notch_hz]
    if o.auto_notch:
        model = dp.view.model
        if model is None:
            raise InputError("${auto_notch} needs the plant's model to find its modes",
                             where=dp.label)
        out += auto_notches(model, crossover_hz, o.notch_width)
    if o.lowpass_hz is not None:
        out.append(lowpass(o.lowpass_hz, o.lowpass_order))
    return out


def _resolution(plants: list[Plant], problem: Problem, rho: NDArray[np.float64],
                o: PidOptions) -> list[str]:
    """The FRF-only plants' unresolved resonances, against the designed loop
    (:func:`~fts_tool.tuning.plants.frf_resolution_warnings`)."""
    out: list[str] = []
    for i, p in enumerate(plants):
        dp = next(d for d in problem.plants if d.label == plant_label(i, o.plant_labels))
        c = problem.controller(rho, dp.view)

        def loop_at(w: NDArray[np.float64], c: Any = c, dp: DesignPlant = dp
                    ) -> NDArray[np.complex128]:
            # lines beyond the designed band (above the Nyquist frequency) are not in the loop
            inside = (w >= dp.omega[0]) & (w <= dp.omega[-1])
            out = np.zeros(w.shape, complex)
            out[inside] = c.response(w[inside]) * dp.view.response(w[inside])
            return out

        out += frf_resolution_warnings(p, dp.label, loop_at)
    return out


def _frf_notes(problem: Problem) -> list[str]:
    """What the Nyquist count of each FRF-only plant assumed (an FRF cannot tell)."""
    return [f"{dp.label}: an FRF cannot tell the plant's unstable poles; its Nyquist count "
            f"assumed {dp.view.unstable_poles} in the right half-plane "
            f"(${{open_loop_unstable_poles}}) and {dp.view.integrators} at the origin "
            "(${open_loop_integrators})"
            for dp in problem.plants if dp.view.use_frf and dp.view.model is None]


def _dob_and_feedforward(problem: Problem, c: Tf, o: PidOptions, warnings: list[str],
                         notes: list[str]) -> tuple[DobParts | None, FeedforwardParts | None]:
    """The DOB (Eq. 12) and the feedforward (Eq. 14) on the first plant's model."""
    dp = problem.plants[0]
    model = dp.view.model
    if model is None:
        if o.dob_cutoff_hz is not None or o.ff_cutoff_hz is not None:
            warnings.append("no parametric model P_m in the plant: DOB and feedforward, which "
                            "invert P_m, were not designed")
        return None, None
    pm = model.without_delay()
    dob = None
    if o.dob_cutoff_hz == "auto":
        dob = _auto_dob(problem, c, pm, o, warnings, notes)
    elif o.dob_cutoff_hz is not None:
        dob = design_dob(pm, c, model.delay_s, float(o.dob_cutoff_hz), o.dob_uncertainty,
                         dp.check)
        broken = _input_loop_broken(problem, c, dob, o)
        if broken:
            text = (f"the loop broken at the plant input with the DOB at {o.dob_cutoff_hz:g} Hz "
                    f"breaks the margins: {broken}")
            if not o.accept_dob_margins:
                raise InfeasibleError(text, where="dob", hint="lower ${dob_cutoff_hz}, turn "
                                      "the DOB off, or keep it knowingly "
                                      "(${accept_dob_margins})")
            warnings.append(text + " (accepted: verify holds the DOB loop to the margins "
                            "and fails it); lower dob_cutoff_hz or turn the DOB off")
    return dob, _feedforward(pm, o, warnings, notes)


FF_CUTOFF_HZ = 2000.0  # the paper's Q_c cut-off (Sec. III-B), at its 50 kHz loop
FF_RATE_FRACTION = 0.2  # a slower loop gets at most this fraction of its sample rate


def _feedforward(pm: Tf, o: PidOptions, warnings: list[str], notes: list[str]
                 ) -> FeedforwardParts | None:
    """Eq. 14's F_c = Q_c/P_m, or None. F_c is stable only if P_m is minimum phase: "auto"
    then designs none (and says so), an explicit cut-off is refused."""
    if o.ff_cutoff_hz is None:
        return None
    zeros = pm.zeros
    bad = zeros[zeros.real >= 0] if zeros.size else zeros
    if bad.size:
        shown = ", ".join(f"{z:.4g}" for z in bad[:3])
        text = (f"F_c = Q_c/P_m inverts P_m, which has zeros with Re >= 0 ({shown} rad/s): "
                "the feedforward would be unstable")
        if o.ff_cutoff_hz != "auto":
            raise InputError(text, where="${plant}: model.num", hint="leave out "
                             "${ff_cutoff_hz}: the default designs no feedforward on such a "
                             "P_m")
        warnings.append(f"no feedforward: {text}")
        return None
    if o.ff_cutoff_hz == "auto":
        cut = min(FF_CUTOFF_HZ, FF_RATE_FRACTION * o.rate)
        if cut < FF_CUTOFF_HZ:
            notes.append(f"feedforward cut-off {cut:.4g} Hz: the paper's {FF_CUTOFF_HZ:g} Hz "
                         f"capped at {FF_RATE_FRACTION:g} of the {o.rate:.4g} Hz sample rate")
        return design_feedforward(pm, cut)
    return design_feedforward(pm, float(o.ff_cutoff_hz))


def _auto_dob(problem: Problem, c: Tf, pm: Tf, o: PidOptions, warnings: list[str],
              notes: list[str]) -> DobParts | None:
    """The highest DOB cut-off up to DOB_AUTO_MAX_HZ whose loop at the plant input keeps the
    margins. The DOB's Q adds phase lag at the plant input near its cut-off, so the input
    loop's margins fall as the cut-off rises: walk down a geometric ladder, then bisect."""
    dp = problem.plants[0]
    delay = dp.view.model.delay_s if dp.view.model is not None else 0.0
    nyquist = o.rate / 2 if o.loop == "sampled" else np.inf

    def trial(fc: float) -> tuple[DobParts | None, str]:
        try:
            dob = design_dob(pm, c, delay, fc, o.dob_uncertainty, dp.check)
        except FtsError as e:
            return None, e.message
        broken = _input_loop_broken(problem, c, dob, o)
        return (None, broken) if broken else (dob, "")

    top = min(DOB_AUTO_MAX_HZ, 0.45 * nyquist)
    ladder = top * DOB_AUTO_STEP ** np.arange(DOB_AUTO_RUNGS)
    failed, reason = top / DOB_AUTO_STEP, ""
    for fc in ladder:
        dob, why = trial(float(fc))
        if dob is not None:
            break
        failed, reason = float(fc), why
    else:
        warnings.append(f"no DOB: no cut-off from {top:g} down to {ladder[-1]:.3g} Hz keeps the "
                        f"margins of the loop at the plant input ({reason})")
        return None
    lo = float(fc)
    if lo < top:
        for _ in range(6):  # bisect in log between the passing and the failing rung
            mid = float(np.sqrt(lo * failed))
            got, _why = trial(mid)
            if got is not None:
                lo, dob = mid, got
            else:
                failed = mid
        notes.append(f"DOB cut-off {lo:.4g} Hz: the highest up to {top:g} Hz that keeps the "
                        f"margins of the loop at the plant input (above it: {reason})")
    return dob


def _input_loop_broken(problem: Problem, c: Tf, dob: DobParts, o: PidOptions) -> str:
    """The loop broken at the plant input with the DOB, as it runs, against the margins, on
    every plant (the DOB is designed on the first plant's P_m and runs with each); what it
    breaks ('' if nothing)."""
    out: list[str] = []
    for dp in problem.plants:
        parts = [controller_as_run(x, dp.view, o.discretization, dp.prewarp_hz)
                 for x in (c, dob.q, dob.q_inverse_plant)]
        k = input_loop_controller(*parts)
        specs = LoopSpecs(dp.specs.gain_margin, dp.specs.phase_margin_deg)
        r = analyse_loop(k, dp.view, dp.check, specs, plant_values=dp.check_values)
        broken = ([] if r.stable else ["unstable"]) + [v.describe() for v in r.violations]
        tag = f"{dp.label}: " if len(problem.plants) > 1 else ""
        out += [tag + b for b in broken]
    return "; ".join(out)


def _aliasing(problem: Problem) -> list[str]:
    """Lightly damped modes above the Nyquist frequency of a sampled loop."""
    out = []
    for dp in problem.plants:
        v = dp.view
        if not v.sampled or v.model is None:
            continue
        nyq = v.nyquist_rad_s
        modes = [abs(p) for p in v.model.poles
                 if p.imag > 0 and -p.real / abs(p) < 0.2 and abs(p) > nyq]
        if modes:
            out.append(f"{dp.label}: the mode at {min(modes) / (2 * np.pi):.4g} Hz lies above "
                       f"the loop's Nyquist frequency {nyq / (2 * np.pi):.4g} Hz and aliases "
                       "into its band; the design accounts for it exactly on the model, but "
                       "the loop cannot tell it from a mode below; sample faster")
    return out


def _with_sampling_cost(err: InfeasibleError, problem: Problem, o: PidOptions
                        ) -> InfeasibleError:
    """The phase the hold and the delays cost at the crossover, when it explains a failure."""
    dp = problem.plants[0]
    if not dp.view.sampled or dp.specs.crossover_hz is None:
        return err
    lag = 360.0 * dp.specs.crossover_hz * (0.5 + o.computation_delay_samples) / o.rate
    if lag >= 10.0:
        err.message += (f"; at the crossover the hold and {o.computation_delay_samples} "
                        f"sample(s) of computation delay cost {lag:.0f} deg of phase at "
                        f"{o.rate:g} Hz (${{sample_rate_hz}})")
        err.args = (err.one_line(),)
    return err


def _with_structure_hint(err: InfeasibleError, plants: list[Plant], problem: Problem,
                         o: PidOptions) -> InfeasibleError:
    """A PID of Eq. 9 without filters that cannot meet the specs on a plant with lightly
    damped modes above the crossover (a voice coil's flexible modes, which its derivative
    lifts above 1/g_m): the message says whether the same PID with notches at those modes
    (``auto_notch``) meets them, found by designing it."""
    dp = problem.plants[0]
    model = dp.view.model
    if (o.auto_notch or o.notch_hz or o.lowpass_hz or o.structure != "pid"
            or model is None or dp.specs.crossover_hz is None):
        return err
    try:
        modes = auto_notches(model, dp.specs.crossover_hz, o.notch_width)
    except InputError:  # a notch_width given without notches, too narrow for the modes:
        return err  # no hint, rather than an InputError in place of the infeasibility
    if not modes:
        return err
    at = ", ".join(f"{f.frequency_hz:.4g}" for f in modes)
    try:
        other = _problem(plants, replace(o, auto_notch=True))
        got = run_design(other, o.method, o.objective, o.max_sensitivity).final
    except FtsError:
        err.message += (f"; the plant's lightly damped modes at {at} Hz are what a PID cannot "
                        "keep off -1, and notches at them (${auto_notch}) do not meet the "
                        "specs either: try a roll-off (${lowpass_hz}) or lower "
                        "${crossover_hz}")
    else:
        m = got.results[0].margins
        err.message += (f"; a PID with notches at the plant's modes ({at} Hz, "
                        f"${{auto_notch}}) meets them: ki {got.rho[1]:.4g}, lowest crossover "
                        f"{m.crossover_hz:.4g} Hz")
    err.args = (err.one_line(),)
    return err


TRACKING_HZ = 100.0  # FTS paper Fig. 7: a 100 Hz ...
TRACKING_M = 5e-6  # ... 5 um sine, a fifth below its 500 Hz crossover


def _tracking_sine(plant: Plant, problem: Problem, o: PidOptions) -> tuple[float, float]:
    """The sine of the predicted tracking error: the options', else 100 Hz (at most a fifth
    of the first plant's crossover spec) and 5 um (a length output) or what one input unit
    gives at that frequency."""
    fc = problem.plants[0].specs.crossover_hz
    f = o.tracking_frequency_hz or min(TRACKING_HZ, (fc or 5 * TRACKING_HZ) / 5)
    if o.tracking_amplitude:
        return f, o.tracking_amplitude
    if plant.units.output == "m" or problem.plants[0].view.model is None:
        return f, TRACKING_M
    gain = abs(complex(problem.plants[0].view.model.response_hz(np.array([f]))[0]))
    return f, float(gain) if np.isfinite(gain) and gain > 0 else 1.0


def _design_record(problem: Problem, stages: DesignStages, o: PidOptions,
                   notes: list[str]) -> DesignRecord:
    plants = [PlantSpecs(plant=dp.label, gain_margin=float(dp.specs.gain_margin or 0),
                         phase_margin_deg=float(dp.specs.phase_margin_deg or 0),
                         crossover_hz=float(dp.specs.crossover_hz or 0),
                         design_on="frf" if dp.view.use_frf else "model",
                         open_loop_integrators=dp.view.integrators,
                         open_loop_unstable_poles=dp.view.unstable_poles)
             for dp in problem.plants]
    recs = [stage_record(problem, stages.lp, "lp")] if stages.lp is not None else []
    if stages.refined is not None:
        recs.append(stage_record(problem, stages.refined, "refine"))
    sampled = o.loop == "sampled"
    return DesignRecord(
        loop=cast(Literal["continuous", "sampled"], o.loop),
        sample_rate_hz=o.rate if sampled else None,
        computation_delay_samples=o.computation_delay_samples if sampled else 0,
        hold_delay_s=o.hold if sampled else 0.0,
        objective=cast(Literal["integral", "crossover"], o.objective),
        max_sensitivity=stages.max_sensitivity, max_controller_gain=o.max_controller_gain,
        controller_gain_above_hz=(problem.controller_gain_above_rad_s / (2 * np.pi)
                                  if o.max_controller_gain and
                                  problem.controller_gain_above_rad_s else None),
        plants=plants, stages=recs, notes=([stages.lp_note] if stages.lp_note else []) + notes)


def _synthesise(plants: list[Plant], o: PidOptions) -> PidDesign:
    """The design, its exact re-check, DOB, feedforward and discrete blocks (see tune_pid)."""
    warnings: list[str] = []
    if o.loop == "sampled" and o.discretization == "zoh":
        warnings.append("the controller is discretised by ZOH, which adds half a sample of lag "
                        "a Tustin block does not; the design and its check include it")
    problem = _problem(plants, o)
    warnings += _aliasing(problem)
    try:
        stages = run_design(problem, o.method, o.objective, o.max_sensitivity)
    except InfeasibleError as err:
        err = _with_structure_hint(err, plants, problem, o)
        raise _with_sampling_cost(err, problem, o) from None
    warnings += stages.warnings
    rho = stages.final.rho
    from .design import evaluate

    final = evaluate(problem, rho, strict=False)
    if not final.feasible:  # every stage accepts only feasible designs: a bug if reached
        raise InfeasibleError("the design breaks its specs on the exact re-check: "
                              + "; ".join(final.violations([p.label for p in problem.plants])),
                              where="tune")
    c = problem.structure.tf(rho)
    if o.use_frf:
        warnings += _resolution(plants, problem, rho, o)
    notes = _frf_notes(problem)
    if problem.structure.sign < 0:
        notes.append("the plant's gain is negative at low frequency: the design runs on -P "
                     "and the controller is its negative (structure.sign = -1; every gain "
                     "negative)")
    dob, ff = _dob_and_feedforward(problem, c, o, warnings, notes)
    blocks: dict[str, Tf] = {"feedback": c}
    if dob is not None:
        blocks.update(dob_q=dob.q, dob_q_inverse_plant=dob.q_inverse_plant)
    if ff is not None:
        blocks["feedforward"] = ff.f
    dp = problem.plants[0]
    m = final.results[0].margins
    prewarp = dp.prewarp_hz if dp.view.sampled else (
        m.pm_frequency_hz if np.isfinite(m.pm_frequency_hz) else dp.specs.crossover_hz)
    artefact = _artefact(plants[0], problem, stages, o, c, dob, ff, prewarp, warnings, notes)
    discrete = discretize_blocks(blocks, o.rate, o.discretization, prewarp_hz=prewarp)
    exported = (exported_loop_warnings(problem, discrete, o.hold, o.accept_dob_margins)
                if o.loop == "continuous" else [])
    f_tr, a_tr = _tracking_sine(plants[0], problem, o)
    departure = (feedforward_departure(ff.f, discrete, f_tr)
                 if ff is not None else None)
    artefact = artefact.model_copy(update={
        "discrete": discrete,
        "warnings": artefact.warnings + exported + ([departure] if departure else []),
        "predicted": predicted(problem, final, ff.f if ff else None,
                               TrackingSine(frequency_hz=f_tr, amplitude=a_tr,
                                            pid_error_amplitude=0.0), prewarp)})
    spec = dp.specs
    lines = constraint_lines(float(spec.gain_margin or 1.5), float(spec.phase_margin_deg or 50))
    loop = dp.basis(problem.structure, dp.omega) @ rho
    return PidDesign(artefact, dp.omega, dp.view.response(dp.omega), lines,
                     2 * np.pi * float(spec.crossover_hz or 0), m, stages, loop)


def _artefact(plant: Plant, problem: Problem, stages: DesignStages, o: PidOptions, c: Tf,
              dob: DobParts | None, ff: FeedforwardParts | None, prewarp: float | None,
              warnings: list[str], notes: list[str]) -> Controller:
    rho = stages.final.rho
    s = problem.structure
    dp = problem.plants[0]
    g = s.sign * np.asarray(rho, dtype=float)  # the controller's own gains
    pid = (PidGains(kp=float(g[0]), ki=float(g[1]), kd=float(g[2]),
                    derivative_pole_rad_s=s.derivative_pole_rad_s)
           if s.kind == "pid" and not s.filters else None)
    specs = PidSpecs(
        gain_margin=float(dp.specs.gain_margin or 0), crossover_hz=float(dp.specs.crossover_hz
                                                                       or 0),
        phase_margin_deg=float(dp.specs.phase_margin_deg or 0),
        derivative_pole_rad_s=s.derivative_pole_rad_s,
        dob_cutoff_hz=dob.record.cutoff_hz if dob else None,
        ff_cutoff_hz=ff.record.cutoff_hz if ff else None, sample_rate_hz=o.rate,
        computation_delay_samples=o.computation_delay_samples if o.loop == "sampled" else 0,
        max_sensitivity=stages.max_sensitivity,
        method=cast(Literal["lp", "refine"], o.method), grid_points=int(dp.omega.size),
        design_on="frf" if dp.view.use_frf else "model",
        discretization=cast(Literal["tustin", "zoh"], o.discretization))
    lp = stages.lp if stages.lp is not None else stages.refined
    assert lp is not None
    del prewarp
    return Controller(
        strategy="pid", plant_units=plant.units,
        feedback=TransferFunctionData(num=c.num.tolist(), den=c.den.tolist()), pid=pid,
        structure=s.record(rho), design=_design_record(problem, stages, o, notes),
        dob=dob.record if dob else None, feedforward=ff.record if ff else None,
        specs=specs,
        solver=SolverRecord(name=lp.solver, status=lp.solver_status,
                            solve_time_s=lp.solve_time_s, iterations=lp.solver_iterations,
                            objective=float(rho[s.integral_index]),
                            grid_points=int(dp.omega.size)),
        warnings=warnings)
