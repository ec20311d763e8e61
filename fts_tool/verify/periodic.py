"""The periodic scenario (issue 26): a reference that repeats every revolution, simulated
with and without the controller's plug-in repetitive controller.

The reference is a sum of harmonics of the revolution frequency or the tool path of a surface
(:mod:`fts_tool.sim.periodic`, :mod:`fts_tool.sim.surface`); the loop is the controller's full
configuration, sampled as it runs (:mod:`fts_tool.verify.timedomain`: exact ZOH plant,
discrete blocks, computation delay), with Bouc-Wen hysteresis calibrated to the command the
reference needs, saturation and sensor noise. With a repetitive controller
(``controller.repetitive``) the same loop runs twice, without it and with it, so the report
says what the repetitive controller buys.

Figures (:class:`fts_tool.artefacts.PeriodicMetrics`): the max and RMS error of every
revolution (the convergence), the steady state (the last tenth of the revolutions), the form
error of the machined surface y - r there (PV = max - min, RMS), the revolution from which
the error stays within :data:`CONVERGED` x the steady state's, and the growth from the
last-but-one revolution to the last. :class:`FormErrorMap` bins y - r by revolution and angle
for the map of the machined surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts import (
    Check,
    Controller,
    HysteresisSettings,
    PeriodicMetrics,
    Plant,
    RepetitiveCheck,
)
from ..errors import InputError
from ..lti import tracking_closed_loop
from ..sim import (
    PERIODIC,
    PeriodicScenario,
    RepetitiveLoop,
    SimResult,
    calibrate_bouc_wen,
    make_periodic_scenario,
)
from ..systems import plant_model, repetitive_filters
from .checks import GROWTH_MAX, limit_check
from .common import VerifyOptions, command_gain, finite, saturation_for
from .feedback import plant_views
from .metrics import GROWTH_FLOOR
from .requirements import Requirements
from .sampling import LoopSettings
from .timedomain import DIVERGENCE_SPANS, configurations, exact_plants, run_pid_batch

__all__ = ["FormErrorMap", "PeriodicTrace", "PeriodicRun", "periodic_scenario",
           "simulate_periodic", "periodic_record", "form_error_map", "periodic_checks",
           "repetitive_recheck", "repetitive_checks", "CONVERGED", "ANGLE_BINS", "RC_SUFFIX"]

Array = NDArray[np.float64]
CONVERGED = 1.25  # a revolution within 1.25 x the steady state's max |error| has converged
ANGLE_BINS = 180
RC_SUFFIX = "+rc"


@dataclass
class FormErrorMap:
    """The form error y - r binned by revolution (rows) and angle (columns, bin centres).

    ``radius_m`` is the tool's radius in the middle of each revolution (a surface), else None;
    an empty or diverged bin is NaN.

    Attributes
    ----------
    revolution : (R,) ndarray of int
        Revolution numbers, 1 to R.
    radius_m : (R,) ndarray of float or None
        The tool's radius in the middle of each revolution, m.
    angle_rad : (A,) ndarray of float
        Centres of the angle bins, rad, in [0, 2 pi).
    error_m : (R, A) ndarray of float
        Mean y - r in each bin, plant output units.
    """

    revolution: NDArray[np.int64]
    radius_m: Array | None
    angle_rad: Array
    error_m: Array


@dataclass
class PeriodicTrace:
    """One configuration's run of the periodic scenario (what the plots need).

    Attributes
    ----------
    scenario : PeriodicScenario
        The reference that was run.
    result : SimResult
        The simulation.
    form_map : FormErrorMap
        Its form error binned by revolution and angle.
    per_revolution_max_m : (R,) ndarray of float
        max |error| of each revolution, plant output units (NaN where not finite).
    repetitive : bool
        Whether the run had the repetitive controller.
    """

    scenario: PeriodicScenario
    result: SimResult
    form_map: FormErrorMap
    per_revolution_max_m: Array
    repetitive: bool


@dataclass
class PeriodicRun:
    """Every configuration's figures and traces, and the nonlinearities used.

    Attributes
    ----------
    metrics : dict of str to PeriodicMetrics
        By configuration name (the full one, and with :data:`RC_SUFFIX` the same with the
        repetitive controller).
    traces : dict of str to PeriodicTrace
        The runs, by the same names.
    saturation : float or None
        The command limit used, plant input units (None: none).
    hysteresis : HysteresisSettings or None
        The hysteresis model used.
    """

    metrics: dict[str, PeriodicMetrics] = field(default_factory=dict)
    traces: dict[str, PeriodicTrace] = field(default_factory=dict)
    saturation: float | None = None
    hysteresis: HysteresisSettings | None = None


def periodic_frequency(c: Controller, opts: VerifyOptions) -> float:
    """The revolution frequency: the option, else the repetitive controller's, else
    ``frequency_hz``.

    Parameters
    ----------
    c : Controller
        The controller; its repetitive controller's ``frequency_hz`` is the first default.
    opts : VerifyOptions
        ``spindle_hz`` (Hz), else ``frequency_hz`` (resolved by
        :func:`~fts_tool.verify.common.scenario_options`).

    Returns
    -------
    float
        The revolution (spindle) frequency, Hz.
    """
    if opts.spindle_hz is not None:
        return float(opts.spindle_hz)
    if c.repetitive is not None:
        return float(c.repetitive.frequency_hz)
    assert opts.frequency_hz is not None, "scenario_options resolves it first"
    return float(opts.frequency_hz)


def periodic_scenario(c: Controller, fs: float, opts: VerifyOptions) -> PeriodicScenario:
    """The periodic reference of ``opts`` (its amplitude resolved by
    :func:`~fts_tool.verify.common.scenario_options`) sampled at ``fs``.

    Parameters
    ----------
    c : Controller
        The controller (its repetitive controller's frequency is the default revolution
        frequency, :func:`periodic_frequency`).
    fs : float
        Sample rate of the loop, Hz.
    opts : VerifyOptions
        ``revolutions``, ``amplitude`` (plant output units), ``harmonics``, ``surface`` and
        ``feed_m`` (m per revolution).

    Returns
    -------
    PeriodicScenario
        The reference (a sum of harmonics, or the surface's tool path) over ``revolutions``
        revolutions (:func:`fts_tool.sim.make_periodic_scenario`).
    """
    assert opts.amplitude is not None, "scenario_options resolves it first"
    return make_periodic_scenario(sample_rate_hz=fs, frequency_hz=periodic_frequency(c, opts),
                                  revolutions=opts.revolutions, amplitude=opts.amplitude,
                                  harmonics=opts.harmonics, surface=opts.surface,
                                  feed_m=opts.feed_m)


def _per_revolution(e: Array, bounds: NDArray[np.int64]) -> tuple[Array, Array]:
    mx = np.full(bounds.size - 1, np.nan)
    rms = np.full(bounds.size - 1, np.nan)
    for k in range(bounds.size - 1):
        seg = e[bounds[k]:bounds[k + 1]]
        if seg.size and np.all(np.isfinite(seg)):
            mx[k], rms[k] = np.max(np.abs(seg)), np.sqrt(np.mean(seg**2))
    return mx, rms


def _converged(per_rev: Array, steady_max: float) -> int | None:
    """First revolution (1-based) from which every revolution stays within CONVERGED x the
    steady state's max |error|."""
    if not np.all(np.isfinite(per_rev)):
        return None
    above = np.flatnonzero(per_rev > CONVERGED * steady_max)
    return 1 if above.size == 0 else int(above[-1]) + 2


def periodic_record(res: SimResult, sc: PeriodicScenario, saturation: float | None, *,
                    repetitive: bool, baseline_max: float | None = None,
                    surface: str | None = None, feed_m: float | None = None,
                    member: int = 0) -> PeriodicMetrics:
    """The :class:`~fts_tool.artefacts.PeriodicMetrics` of one batch member (module doc).

    Parameters
    ----------
    res : SimResult
        The run of the periodic scenario.
    sc : PeriodicScenario
        Its scenario (revolution boundaries, steady revolutions, span).
    saturation : float, optional
        The command limit, plant input units; None: no saturated fraction is recorded.
    repetitive : bool
        Whether the run had the repetitive controller (recorded).
    baseline_max : float, optional
        Steady-state max |error| of the run without the repetitive controller, plant output
        units; gives ``error_ratio`` (None when it is None or not positive).
    surface : str, optional
        Name of the surface whose tool path is the reference (recorded).
    feed_m : float, optional
        Radial feed per revolution of that tool path, m (recorded).
    member : int
        Index of the batch member.

    Returns
    -------
    PeriodicMetrics
        The per-revolution max and RMS errors; unless the run diverged or its steady state
        (the last ``sc.steady_revolutions`` revolutions) is not finite (then
        ``diverged=True``), also the steady-state max and RMS error, the form error y - r (PV,
        RMS), the converged revolution (1-based; None when a revolution is not finite), the
        error ratio, the peak command, the saturated fraction and the growth from the
        last-but-one revolution to the last (each floored at :data:`GROWTH_FLOOR` x span;
        None when the last-but-one revolution, outside a one-revolution steady state, is not
        finite). Errors in plant output units.
    """
    e = res.error[member]
    bounds = sc.boundaries()
    per_max, per_rms = _per_revolution(e, bounds)
    start = int(bounds[-1 - sc.steady_revolutions])
    steady = e[start:]
    base: dict[str, Any] = dict(
        reference=sc.reference, frequency_hz=sc.params["frequency_hz"],
        revolution_samples=sc.revolution_samples, revolutions=sc.revolutions,
        steady_revolutions=sc.steady_revolutions, repetitive=repetitive,
        harmonics=int(sc.params["harmonics"]) if "harmonics" in sc.params else None,
        surface=surface, feed_m=feed_m,
        per_revolution_max_abs_error_m=[finite(x) for x in per_max],
        per_revolution_rms_error_m=[finite(x) for x in per_rms])
    if bool(res.diverged[member]) or not np.all(np.isfinite(steady)):
        return PeriodicMetrics(**base, diverged=True)
    form = -steady  # the machined surface minus the one asked for: y - r
    mx = float(np.max(np.abs(steady)))
    sat = None
    if saturation is not None:
        sat = float(np.mean(np.abs(res.u[member]) >= saturation * (1 - 1e-12)))
    floor = GROWTH_FLOOR * sc.span
    # the last revolution is in the steady state (finite); the one before need not be (a
    # single steady revolution), and max(nan, floor) is nan: no growth without it
    growth = (float(max(per_max[-1], floor) / max(per_max[-2], floor))
              if np.isfinite(per_max[-2]) else None)
    return PeriodicMetrics(
        **base, max_abs_error_m=mx, rms_error_m=float(np.sqrt(np.mean(steady**2))),
        form_error_pv_m=float(np.max(form) - np.min(form)),
        form_error_rms_m=float(np.sqrt(np.mean(form**2))),
        converged_revolution=_converged(per_max, float(np.max(
            per_max[-sc.steady_revolutions:]))),
        error_ratio=None if baseline_max is None or baseline_max <= 0 else mx / baseline_max,
        u_peak=float(np.max(np.abs(res.u[member]))), saturated_fraction=sat,
        error_growth=growth)


def form_error_map(res: SimResult, sc: PeriodicScenario, member: int = 0,
                   angle_bins: int = ANGLE_BINS) -> FormErrorMap:
    """y - r binned by revolution and angle (the mean of the samples in each bin).

    Parameters
    ----------
    res : SimResult
        The run of the periodic scenario.
    sc : PeriodicScenario
        Its scenario: revolution boundaries, frequency (the angle is 2 pi F t modulo 2 pi) and
        the tool's radius (a surface).
    member : int
        Index of the batch member.
    angle_bins : int
        Number of equal angle bins over one revolution.

    Returns
    -------
    FormErrorMap
        ``revolution`` (1 to ``sc.revolutions``), ``radius_m`` (mid-revolution radius, m, or
        None), ``angle_rad`` (the bin centres, rad) and ``error_m`` of shape
        (revolutions, ``angle_bins``), plant output units; NaN where a bin has no finite sample.
    """
    bounds = sc.boundaries()
    n = int(bounds[-1])
    rev = np.searchsorted(bounds, np.arange(n), side="right") - 1
    phase = np.mod(2 * np.pi * sc.params["frequency_hz"] * sc.t[:n], 2 * np.pi)
    col = np.minimum((phase / (2 * np.pi) * angle_bins).astype(np.int64), angle_bins - 1)
    f = -res.error[member, :n]
    ok = np.isfinite(f)
    idx = rev[ok] * angle_bins + col[ok]
    size = sc.revolutions * angle_bins
    total = np.bincount(idx, weights=f[ok], minlength=size)
    count = np.bincount(idx, minlength=size)
    with np.errstate(invalid="ignore", divide="ignore"):
        grid = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    radius = None
    if sc.radius_m is not None:
        mids = np.minimum((bounds[:-1] + bounds[1:]) // 2, sc.t.size - 1)
        radius = np.asarray(sc.radius_m)[mids]
    centres = (np.arange(angle_bins) + 0.5) * 2 * np.pi / angle_bins
    return FormErrorMap(np.arange(1, sc.revolutions + 1), radius, centres,
                        grid.reshape(sc.revolutions, angle_bins))


def simulate_periodic(plant: Plant, c: Controller, loop: LoopSettings, opts: VerifyOptions
                      ) -> PeriodicRun:
    """The periodic scenario on the full configuration, without and (when the controller
    has one) with the repetitive controller (module docstring).

    The hysteresis is calibrated to the input half-span max |r| / :func:`command_gain`; the
    sensor noise (seeded with ``opts.seed``) is the same in both runs.

    Parameters
    ----------
    plant : Plant
        The plant; its model is simulated (exact ZOH equivalent with its delay).
    c : Controller
        A feedback controller (not IFF), with or without a repetitive controller.
    loop : LoopSettings
        The loop that runs.
    opts : VerifyOptions
        Options with the scenario resolved: the periodic reference, hysteresis, saturation,
        noise, seed.

    Returns
    -------
    PeriodicRun
        By configuration name (the full one, and ``<full>+rc`` with the repetitive controller)
        the metrics (the second with its error ratio to the first) and the traces; the
        saturation and the hysteresis settings used.

    Raises
    ------
    InputError
        The controller is an IFF controller; also from :func:`exact_plants` (hold delay
        larger than the plant's delay, direct feed-through without delay).
    """
    if c.strategy == "iff":
        raise InputError("the periodic scenario runs the feedback loop (PID, DOB, "
                         "feedforward); found an IFF controller", where="${scenario}")
    model = plant_model(plant)
    dplant = exact_plants([model], loop)
    sc = periodic_scenario(c, loop.sample_rate_hz, opts)
    gain = command_gain(model, opts)
    half = float(np.max(np.abs(sc.r))) / gain
    hyst = calibrate_bouc_wen(opts.hysteresis, half) if opts.hysteresis > 0 else None
    sat = saturation_for(plant, opts)
    noise = (opts.noise_rms * np.random.default_rng(opts.seed).standard_normal(
        (1, sc.t.size)) if opts.noise_rms > 0 else None)
    full, extra = list(configurations(loop).items())[-1]
    surface = opts.surface.name if opts.surface is not None else None
    feed = opts.feed_m if opts.surface is not None else None
    run = PeriodicRun(saturation=sat, hysteresis=HysteresisSettings(
        strength=opts.hysteresis, input_half_span=half, **(hyst.as_dict() if hyst else {})))
    runs = [(full, extra, False)]
    if c.repetitive is not None:  # at another spindle speed than its own: a robustness test
        runs.append((full + RC_SUFFIX, extra, True))
    baseline = None
    for name, blocks, with_rc in runs:
        kw = dict(blocks)
        if with_rc:
            f = repetitive_filters(c)
            kw["repetitive"] = RepetitiveLoop(f.delay_taps, f.delay_offset, f.learning_taps,
                                              f.learning_lead, f.learning_gain)
        res = run_pid_batch(dplant, sc, loop, kw, hyst, sat, noise)
        rec = periodic_record(res, sc, sat, repetitive=with_rc, baseline_max=baseline,
                              surface=surface, feed_m=feed)
        if not with_rc:
            baseline = rec.max_abs_error_m
        run.metrics[name] = rec
        per_max = np.array([np.nan if x is None else x
                            for x in rec.per_revolution_max_abs_error_m])
        run.traces[name] = PeriodicTrace(sc, res, form_error_map(res, sc), per_max, with_rc)
    return run


PERIODIC_LIMITS = (("tracking_error_max_m", "max_abs_error_m", "m"),
                   ("rms_error_max_m", "rms_error_m", "m"),
                   ("form_error_pv_max_m", "form_error_pv_m", "m"),
                   ("form_error_rms_max_m", "form_error_rms_m", "m"),
                   ("convergence_revolutions_max", "converged_revolution", "revolutions"),
                   ("error_ratio_max", "error_ratio", ""))


def _gates(tag: str, v: PeriodicMetrics, span: float, plant: str | None, unit: str
           ) -> list[Check]:
    def gate(name: str, value: Any, limit: Any, unit: str, passed: bool,
             detail: str | None = None) -> Check:
        return Check(name=f"{name}[{tag}]", value=value, limit=limit, unit=unit,
                     passed=passed, plant=plant, kind="gate", detail=detail)

    if v.diverged:
        return [gate("divergence", True, False, "", False, f"the simulated output left "
                     f"{DIVERGENCE_SPANS:g} x the reference span")]
    e = v.max_abs_error_m
    out = [gate("divergence", False, False, "", True),
           gate("error_within_span", e, span, unit, e is not None and e <= span,
                "steady-state max |error| against the reference span")]
    if v.saturated_fraction is not None:
        f = v.saturated_fraction
        out.append(gate("saturation", f, 0.0, "", f == 0.0, f"fraction of the samples with "
                        f"the command at its limit: {f:.3g}"))
    if v.error_growth is not None:
        g = v.error_growth
        out.append(gate("error_growth", g, GROWTH_MAX, "", g <= GROWTH_MAX,
                        "max |error| of the last revolution / of the one before it"))
    return out


def periodic_checks(req: Requirements, periodic: dict[str, PeriodicMetrics] | None,
                    span: float | None, plant: str | None = None, unit: str = "m"
                    ) -> list[Check]:
    """The periodic scenario's gates on every configuration and its requirements
    (``[requirements.scenarios.periodic]``, else the general limits) on the last one (with
    the repetitive controller when the controller has one).

    Parameters
    ----------
    req : Requirements
        The limits (:data:`PERIODIC_LIMITS`: tracking, RMS and form errors, convergence,
        error ratio).
    periodic : dict of str to PeriodicMetrics, optional
        The periodic figures by configuration (:attr:`PeriodicRun.metrics`); None or empty:
        no checks.
    span : float, optional
        The reference span, plant output units: the limit of the ``error_within_span`` gate
        (None counts as 0).
    plant : str, optional
        The plant's name, recorded in every check.
    unit : str
        The plant's output unit (default ``"m"``), the unit of the error checks (their
        requirement keys say ``_m``, the length case).

    Returns
    -------
    list of Check
        Per configuration the gates (divergence, steady-state error within the span,
        saturation, growth), then the requirements that have a limit.
    """
    if not periodic:
        return []
    out: list[Check] = []
    names = list(periodic)
    for name in names:
        out += _gates(f"{name}/{PERIODIC}", periodic[name], span or 0.0, plant, unit)
    last = names[-1]
    v = periodic[last]
    for key, metric, limit_unit in PERIODIC_LIMITS:
        # the errors are in the plant's output unit ("m" in the table is the length case)
        ch = limit_check(f"{metric.removesuffix('_m')}[{last}/{PERIODIC}]",
                         getattr(v, metric), req.scenario_limit(PERIODIC, key),
                         unit if limit_unit == "m" else limit_unit, "max", plant=plant,
                         detail=_detail(key, v))
        if ch is not None:
            out.append(ch)
    return out


def _detail(key: str, v: PeriodicMetrics) -> str:
    steady = f"the last {v.steady_revolutions} of {v.revolutions} revolutions"
    return {"tracking_error_max_m": f"max |error| over {steady}",
            "rms_error_max_m": f"RMS error over {steady}",
            "form_error_pv_max_m": f"form error y - r, max - min over {steady}",
            "form_error_rms_max_m": f"form error y - r, RMS over {steady}",
            "convergence_revolutions_max": f"first revolution from which max |error| stays "
                                           f"within {CONVERGED:g} x the steady state's",
            "error_ratio_max": "steady-state max |error| with the repetitive controller / "
                               "without it"}[key]


LINEAR_POINTS = 8192


def repetitive_recheck(plant: Plant, c: Controller, loop: LoopSettings, opts: VerifyOptions,
                       name: str) -> RepetitiveCheck:
    """The repetitive controller's condition max |Q H (1 - k L T)| on this plant, T the loop
    that runs (as :mod:`fts_tool.tuning.repetitive` checks it at design time): on the model,
    a grid of 8192 linear points and the analysis grid to the Nyquist frequency; on the FRF
    (``use_frf``), its lines, and above them for an FRF-only plant the bound with |T| at most
    its largest measured value.

    Parameters
    ----------
    plant : Plant
        The plant (model, or FRF with ``opts.use_frf``).
    c : Controller
        A controller with a repetitive controller (``c.repetitive``).
    loop : LoopSettings
        The loop that runs (its blocks give T).
    opts : VerifyOptions
        ``use_frf`` and the FRF's declared pole counts.
    name : str
        The plant's name (recorded, and finds its design record).

    Returns
    -------
    RepetitiveCheck
        The worst condition and its frequency (Hz), the data (``"model"`` or ``"frf"``), the
        number of points and the highest frequency checked (Hz), the bound above the FRF's
        band (None when not needed), and ``passed``: worst <= 1 - the design margin.

    Raises
    ------
    InputError
        From :func:`~fts_tool.verify.feedback.plant_views` (no FRF, too few lines, hold delay
        too large).
    """
    assert c.repetitive is not None
    f = repetitive_filters(c)
    hint = c.specs.crossover_hz if c.specs is not None and c.specs.strategy == "pid" else None
    views = plant_views(plant, loop.continuous["feedback"], loop, opts, hint, c, name)
    nyq = np.pi * loop.sample_rate_hz
    w = views.sampled_grid
    if not views.sampled.use_frf:
        lin = np.linspace(nyq / LINEAR_POINTS, nyq * (1 - 1e-6), LINEAR_POINTS)
        w = np.unique(np.concatenate([w, lin]))
    t = tracking_closed_loop(loop.blocks, views.sampled.response(w), w)
    values = f.condition(t, w)
    i = int(np.argmax(values))
    worst, at, above = float(values[i]), float(w[i] / (2 * np.pi)), None
    if views.sampled.use_frf and views.model is None and w[-1] < nyq * (1 - 1e-6):
        wa = np.linspace(float(w[-1]), nyq * (1 - 1e-6), 2048)
        bound = f.bound(wa, float(np.max(np.abs(t))))
        j = int(np.argmax(bound))
        above = float(bound[j])
        if above > worst:
            worst, at = above, float(wa[j] / (2 * np.pi))
    return RepetitiveCheck(plant=name, data="frf" if views.sampled.use_frf else "model",
                           worst=worst, worst_hz=at, points=int(w.size),
                           up_to_hz=float(w[-1] / (2 * np.pi)), above_band_bound=above,
                           passed=worst <= 1 - c.repetitive.margin)


def repetitive_checks(rc: RepetitiveCheck | None, margin: float | None, plant: str | None
                      ) -> list[Check]:
    """A gate (the condition below 1: the loop with the repetitive controller is stable) and
    a requirement (at or below 1 - the margin it was designed with).

    Parameters
    ----------
    rc : RepetitiveCheck, optional
        The recheck on the plant (:func:`repetitive_recheck`); None: no checks.
    margin : float, optional
        The repetitive controller's design margin; None: no checks.
    plant : str, optional
        The plant's name, recorded in both checks.

    Returns
    -------
    list of Check
        ``repetitive_stable`` (gate, worst < 1) and ``repetitive_condition`` (requirement,
        worst <= 1 - ``margin``); empty when ``rc`` or ``margin`` is None.
    """
    if rc is None or margin is None:
        return []
    where = f"max |Q H (1 - k L T)| at {rc.worst_hz:.4g} Hz on the {rc.data}"
    return [Check(name="repetitive_stable", value=rc.worst, limit=1.0, unit="",
                  passed=rc.worst < 1.0, plant=plant, kind="gate",
                  detail=f"{where}: < 1 is sufficient for stability"),
            Check(name="repetitive_condition", value=rc.worst, limit=1.0 - margin, unit="",
                  passed=rc.worst <= 1.0 - margin, plant=plant,
                  detail=f"{where}, against the margin {margin:g} it was designed with")]
