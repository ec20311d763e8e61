"""Requirements and default gates against measured figures: the list of
:class:`~fts_tool.artefacts.Check` of one plant.

Requirements (``kind="requirement"``) are the user's limits, or the controller's own specs,
checked on the loop that runs (the sampled loop). Margins are read as the lti layer reads them
(:mod:`fts_tool.lti.loops`): the gain margin nearest 0 dB must satisfy |log gm| >= log g (a
conditionally stable loop is held in both directions), and the phase margin nearest 0 deg
must satisfy |pm| >= the limit. Every inner loop that runs (the DOB loop at the plant input,
the IFF damping loop) is held to the same margins unless the requirements opt out.

Gates (``kind="gate"``) are made whatever the requirements say (issue 15): every configuration
is closed-loop stable; every simulation stayed finite (did not diverge), kept its error within
the reference span, never drove the command into its limit, and (periodic references) did
not grow from the last-but-one period to the last by more than :data:`GROWTH_MAX`.
"""

from __future__ import annotations

import math

from ..artefacts import Check, LoopMetrics, TrackingMetrics, VerifyMetrics
from .requirements import SCENARIO_KEYS, STEP_KEYS, Requirements

__all__ = ["limit_check", "plant_checks", "GROWTH_MAX"]

GROWTH_MAX = 1.25


def limit_check(name: str, value: float | None, limit: float | None, unit: str,
                kind: str, *, plant: str | None = None, detail: str | None = None
                ) -> Check | None:
    """``value`` against a minimum (``kind="min"``) or maximum; None when there is no limit.

    ``kind="min_abs"`` compares |value|; ``"min_abs_log"`` compares |log value| with
    log limit (a gain margin). A ``None`` value is an infinite margin (no crossing): it passes
    any minimum and fails any maximum.

    Parameters
    ----------
    name : str
        The check's name in the report (e.g. ``"phase_margin_deg"``, ``"rms_error[pid/sine]"``).
    value : float or None
        The measured value, in ``unit``; None = infinite or not measurable.
    limit : float or None
        The limit, in ``unit``; None: nothing to check (the function returns None).
    unit : str
        Unit recorded with the check (``"abs"``, ``"dB"``, ``"deg"``, ``"Hz"``, ``"s"``,
        ``"m"``, ...).
    kind : {"min", "min_abs", "min_abs_log", "max"}
        How ``value`` is compared: value >= limit, |value| >= limit, value > 0 and
        |ln value| >= ln limit, or (any other string) value <= limit.
    plant : str, optional
        The plant the check was made on (None: a single, unnamed plant).
    detail : str, optional
        What was measured and on which loop, shown with the check.

    Returns
    -------
    Check or None
        A ``kind="requirement"`` check with ``value`` as a float (or None) and ``passed`` set;
        None when ``limit`` is None.
    """
    if limit is None:
        return None
    v = None if value is None else float(value)
    if v is None:
        passed = kind != "max"
    elif kind == "min":
        passed = v >= limit
    elif kind == "min_abs":
        passed = abs(v) >= limit
    elif kind == "min_abs_log":
        passed = v > 0 and abs(math.log(v)) >= math.log(limit)
    else:
        passed = v <= limit
    return Check(name=name, value=v, limit=float(limit), unit=unit, passed=passed,
                 plant=plant, detail=detail)


def _gate(name: str, value: float | bool | None, limit: float | bool, unit: str,
          passed: bool, plant: str | None, detail: str | None = None) -> Check:
    return Check(name=name, value=value, limit=limit, unit=unit, passed=passed, plant=plant,
                 kind="gate", detail=detail)


def describe_loop(lp: LoopMetrics, what: str) -> str:
    """'feedback loop, sampled at 50 kHz with 1 sample of computation delay'.

    Parameters
    ----------
    lp : LoopMetrics
        The loop's record; its ``loop``, ``sample_rate_hz`` (Hz) and
        ``computation_delay_samples`` (None counts as 0) are read.
    what : str
        What the loop is (``"feedback loop"``, ``"configuration pid+ff"``, ...): the start of the
        text.

    Returns
    -------
    str
        ``"<what>, sampled at <fs> Hz with <m> sample(s) of computation delay"`` for a sampled
        loop with a rate, else ``"<what>, continuous"``.
    """
    if lp.loop == "sampled" and lp.sample_rate_hz:
        m = lp.computation_delay_samples or 0
        return (f"{what}, sampled at {lp.sample_rate_hz:g} Hz with {m} sample"
                f"{'' if m == 1 else 's'} of computation delay")
    return f"{what}, continuous"


def _at(hz: float | None) -> str:
    return f" at {hz:.4g} Hz" if hz is not None else ""


def _margin_checks(prefix: str, lp: LoopMetrics | None, gm: float | None, pm: float | None,
                   what: str, plant: str | None) -> list[Check | None]:
    if lp is None:
        return []
    where = describe_loop(lp, what)
    return [
        limit_check(f"{prefix}gain_margin", lp.gain_margin, gm, "abs", "min_abs_log",
                    plant=plant, detail=f"{where}: gain margin {_fmt(lp.gain_margin)} "
                    f"({_fmt(lp.gain_margin_db)} dB){_at(lp.phase_crossover_hz)}"),
        limit_check(f"{prefix}phase_margin_deg", lp.phase_margin_deg, pm, "deg", "min_abs",
                    plant=plant, detail=f"{where}: phase margin {_fmt(lp.phase_margin_deg)} "
                    f"deg{_at(lp.phase_margin_hz)}"),
    ]


def _fmt(x: float | None) -> str:
    return "inf" if x is None else f"{x:.4g}"


def _loop_checks(req: Requirements, m: VerifyMetrics, plant: str | None) -> list[Check]:
    lp, mc = m.loop, m.monte_carlo
    where = describe_loop(lp, "feedback loop")
    dob_gm, dob_pm = req.inner_limits("dob")
    dl_gm, dl_pm = req.inner_limits("damping_loop")
    candidates = [
        *_margin_checks("", lp, req.gain_margin_min, req.phase_margin_min_deg,
                        "feedback loop", plant),
        limit_check("gain_margin_db", lp.gain_margin_db, req.gain_margin_min_db, "dB",
                    "min_abs", plant=plant, detail=f"{where}: gain margin "
                    f"{_fmt(lp.gain_margin_db)} dB{_at(lp.phase_crossover_hz)}"),
        limit_check("crossover_hz", lp.crossover_hz, req.crossover_min_hz, "Hz", "min",
                    plant=plant, detail=f"{where}: lowest gain crossover"),
        limit_check("bandwidth_hz", m.bandwidth_hz, req.bandwidth_min_hz, "Hz", "min",
                    plant=plant, detail=f"-3 dB bandwidth of {m.full_configuration}"),
        limit_check("delay_margin_s", lp.delay_margin_s, req.delay_margin_min_s, "s", "min",
                    plant=plant, detail=where),
        limit_check("stability_margin", lp.stability_margin, req.stability_margin_min, "abs",
                    "min", plant=plant, detail=f"{where}: min |1 + L| = 1/Ms"),
        *_margin_checks("dob_", m.dob_loop, dob_gm, dob_pm,
                        "loop broken at the plant input with the DOB", plant),
        *_margin_checks("damping_loop_", m.damping_loop, dl_gm, dl_pm,
                        "IFF damping loop at the actuator input", plant),
        limit_check("damping", m.damping, req.damping_min, "", "min", plant=plant,
                    detail="IFF damping loop, first mode"),
        limit_check("monte_carlo_stable_fraction", mc.stable_fraction,
                    req.monte_carlo_stable_fraction_min, "", "min", plant=plant)
        if mc else None,
    ]
    return [c for c in candidates if c is not None]


def _stability_gates(m: VerifyMetrics, plant: str | None) -> list[Check]:
    out = []
    for name, cl in m.closed_loop.items():
        ok = bool(cl.closed_loop_stable)
        out.append(_gate(f"closed_loop_stable[{name}]", ok, True, "", ok, plant,
                         describe_loop(m.loop, f"configuration {name}")))
    if m.damping_loop_stable is not None:
        ok = m.damping_loop_stable
        out.append(_gate("damping_loop_stable", ok, True, "", ok, plant,
                         "IFF damping loop (analog)"))
    return out


def _simulation_gates(tag: str, v: TrackingMetrics, span: float, plant: str | None,
                      unit: str = "m") -> list[Check]:
    if v.diverged:
        return [_gate(f"divergence[{tag}]", True, False, "", False, plant,
                      "the simulated output left 1000 x the reference span")]
    out = [_gate(f"divergence[{tag}]", False, False, "", True, plant)]
    e = v.max_abs_error_m
    out.append(_gate(f"error_within_span[{tag}]", e, span, unit, e is not None and e <= span,
                     plant, "max |error| against the reference span"))
    if v.saturated_fraction is not None:
        f = v.saturated_fraction
        out.append(_gate(f"saturation[{tag}]", f, 0.0, "", f == 0.0, plant,
                         f"fraction of the samples with the command at its limit: {f:.3g}"))
    if v.error_growth is not None:
        g = v.error_growth
        out.append(_gate(f"error_growth[{tag}]", g, GROWTH_MAX, "", g <= GROWTH_MAX, plant,
                         "max |error| of the last period / of the period before it"))
    return out


def _tracking_checks(req: Requirements, m: VerifyMetrics, spans: dict[str, float],
                     plant: str | None, unit: str = "m") -> list[Check]:
    out: list[Check] = []
    full = m.full_configuration
    for sc_name, vals in m.tracking.get(full, {}).items():
        tag = f"{full}/{sc_name}"
        for key, metric in zip(SCENARIO_KEYS, ("max_abs_error_m", "rms_error_m"), strict=True):
            ch = limit_check(f"{metric.removesuffix('_m')}[{tag}]", getattr(vals, metric),
                             req.scenario_limit(sc_name, key), unit, "max", plant=plant)
            if ch is not None:
                out.append(ch)
        if sc_name == "step":
            out += _step_checks(req, vals, tag, plant, unit)
    for name, by in m.tracking.items():
        for sc_name, vals in by.items():
            out += _simulation_gates(f"{name}/{sc_name}", vals, spans[sc_name], plant, unit)
    return out


def _step_checks(req: Requirements, v: TrackingMetrics, tag: str, plant: str | None,
                 unit: str = "m") -> list[Check]:
    st = v.step
    band = req.scenario_limit("step", "settling_band_pct")
    values = {"overshoot_max_pct": (st.overshoot_pct if st else None, "%", "overshoot_pct"),
              "rise_time_max_s": (st.rise_time_s if st else None, "s", "rise_time_s"),
              "settling_time_max_s": (st.settling_time_s if st else None, "s",
                                      "settling_time_s"),
              "steady_state_error_max": (st.steady_state_error if st else None, unit,
                                         "steady_state_error")}
    out = []
    for key in STEP_KEYS:
        if key not in values:
            continue
        value, unit, name = values[key]
        detail = f"to within {band:g} % of the step" if key == "settling_time_max_s" else None
        ch = limit_check(f"{name}[{tag}]", value, req.scenario_limit("step", key), unit,
                         "max", plant=plant, detail=detail)
        if ch is not None:
            out.append(ch)
    return out


def plant_checks(req: Requirements, m: VerifyMetrics, spans: dict[str, float],
                 plant: str | None = None, unit: str = "m") -> list[Check]:
    """Every gate and every requirement that has a limit, in a fixed order; tracking errors
    in the plant's output ``unit`` (their fields say ``_m``, the length case).

    The order: the closed-loop stability gates (every configuration, the IFF damping loop), the
    loop requirements (margins of the feedback loop, the DOB loop and the IFF damping loop,
    crossover, bandwidth, delay and stability margins, damping, Monte-Carlo stable fraction),
    then the tracking requirements of the full configuration (and the step figures) and the
    simulation gates (divergence, error within the span, saturation, growth) of every
    configuration and scenario. The periodic scenario's checks are not made here
    (:func:`fts_tool.verify.periodic.periodic_checks`).

    Parameters
    ----------
    req : Requirements
        The limits (None = not checked); the gates are made whatever they say.
    m : VerifyMetrics
        The plant's measured figures (loops, closed loops, tracking, Monte-Carlo).
    spans : dict of str to float
        Reference span of each simulated scenario (by scenario name), in the plant's output
        units: the limit of the ``error_within_span`` gate. Every scenario in ``m.tracking``
        must have one.
    plant : str, optional
        The plant's name, recorded in every check (None: a single, unnamed plant).
    unit : str
        The plant's output unit (default ``"m"``), the unit of the tracking checks.

    Returns
    -------
    list of Check
        Gates (``kind="gate"``) and requirements (``kind="requirement"``).
    """
    return (_stability_gates(m, plant) + _loop_checks(req, m, plant)
            + _tracking_checks(req, m, spans, plant, unit))
