"""``verify``: does a controller meet its requirements on a plant? (issue #5)

Analysis, in order:

1. the feedback loop L = C P (model with its delay, or the measured FRF): all margins,
   MATLAB conventions (see :mod:`fts_tool.verify.margins`), closed-loop stability from the
   closed-loop polynomial or the Nyquist criterion;
2. with a DOB, the loop broken at the plant input, L_u = (C + Q/P_m) P / (1 - Q), its margins
   and stability (the DOB trades robustness for disturbance rejection; both are reported);
3. closed-loop r -> y for each configuration (pid, pid+ff, pid+ff+dob; or iff+pi):
   -3 dB bandwidth and peak; S and T peaks;
4. time-domain simulation at the controller's sample rate with the discrete blocks (ZOH plant,
   Bouc-Wen hysteresis, saturation, noise) and, separately, the continuous linear loop;
5. optional Monte-Carlo over plant parameters, vectorised across samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts.models import Check, Controller, Plant, Report
from ..errors import InputError
from ..systems import Tf, closed_loop_den, freq_response, frequency_grid, is_hurwitz
from .hysteresis import BoucWen, calibrate_bouc_wen
from .margins import Margins, bandwidth_hz, loop_margins, nyquist_unstable_closed_loop_poles
from .requirements import Requirements, requirements_from_specs
from .scenarios import make_scenario
from .simulate import SimResult, discretize_plant, simulate_iff, simulate_pid

__all__ = ["VerifyOptions", "VerifyResult", "verify", "DEFAULT_VARIATIONS"]

# relative half-ranges of the uniform Monte-Carlo variations
DEFAULT_VARIATIONS = {"f0_hz": 0.10, "zeta": 0.50, "gain": 0.10, "tau_s": 0.20,
                      "mass_kg": (0.54, 1.84),  # Table 3 payloads 47.8-163.3 g about 88.8 g
                      "stiffness": 0.10}


@dataclass
class VerifyOptions:
    use_frf: bool = False
    open_loop_unstable_poles: int | None = None
    scenarios: tuple[str, ...] = ("sine",)
    frequency_hz: float = 100.0
    amplitude: float = 5e-6
    duration_s: float | None = None
    hysteresis: float = 0.12
    saturation: float | None = None
    noise_rms: float = 0.0
    disturbance_amplitude: float = 0.0
    computation_delay: bool = False
    continuous: bool = True
    monte_carlo: int = 0
    seed: int = 0
    variations: dict[str, Any] = field(default_factory=lambda: dict(DEFAULT_VARIATIONS))
    sample_rate_hz: float = 50e3


@dataclass
class VerifyResult:
    report: Report
    omega: NDArray[np.float64]
    loop: NDArray[np.complex128]
    margins: Margins
    closed_loop: dict[str, NDArray[np.complex128]]
    traces: dict[str, dict[str, SimResult]]


def _f(x: Any) -> Any:
    """JSON-safe float: inf/nan -> None."""
    if x is None:
        return None
    if isinstance(x, bool | np.bool_):
        return bool(x)
    x = float(x)
    return x if math.isfinite(x) else None


def _margins_dict(m: Margins) -> dict[str, Any]:
    return {
        "gain_margin": _f(m.gain_margin), "gain_margin_db": _f(m.gain_margin_db),
        "phase_margin_deg": _f(m.phase_margin_deg),
        "crossover_hz": _f(float(np.min(m.gain_crossovers_rad_s)) / (2 * np.pi))
        if m.gain_crossovers_rad_s.size else None,
        "phase_crossover_hz": _f(m.phase_crossover_hz), "delay_margin_s": _f(m.delay_margin_s),
        "stability_margin": _f(m.stability_margin), "peak_sensitivity": _f(m.peak_sensitivity),
        "peak_complementary": _f(m.peak_complementary),
        "all_crossings": {
            "gain_crossovers_hz": [_f(w / (2 * np.pi)) for w in m.gain_crossovers_rad_s],
            "phase_margins_deg": [_f(v) for v in m.phase_margins_deg],
            "phase_crossovers_hz": [_f(w / (2 * np.pi)) for w in m.phase_crossovers_rad_s],
            "gain_margins": [_f(v) for v in m.gain_margins],
        },
    }


def _tf(block: Any) -> Tf:
    return np.asarray(block.num, float), np.asarray(block.den, float)


def _origin_poles(den: NDArray[np.float64]) -> int:
    d = np.trim_zeros(np.asarray(den, float), "f")
    n = 0
    while n < d.size - 1 and d[d.size - 1 - n] == 0.0:
        n += 1
    return n


def _rhp_poles(den: NDArray[np.float64]) -> int:
    d = np.trim_zeros(np.asarray(den, float), "f")
    if d.size <= 1:
        return 0
    r = np.roots(d)
    return int(np.sum(r.real > 1e-9 * np.maximum(1.0, np.abs(r))))


def _check_units(plant: Plant, controller: Controller, where: str) -> None:
    if controller.plant_units is not None and controller.plant_units != plant.units:
        pu, cu = plant.units, controller.plant_units
        raise InputError(f"units mismatch: the plant is {pu.input} -> {pu.output} but the "
                         f"controller was designed for {cu.input} -> {cu.output}", where=where)


def _analysis_grid(dens: list[NDArray[np.float64]], hint_hz: float | None) -> NDArray[np.float64]:
    ws = [abs(r) for d in dens if np.count_nonzero(d) > 1 for r in np.roots(d) if abs(r) > 0]
    lo = min(ws) / (2 * np.pi) if ws else 1.0
    hi = max(ws) / (2 * np.pi) if ws else 1e4
    if hint_hz:
        lo, hi = min(lo, hint_hz), max(hi, hint_hz)
    return frequency_grid(lo / 1e4, hi * 50, 6000, dens, per_mode=1500)


def verify(plant: Plant, controller: Controller, requirements: Requirements | None = None,
           options: VerifyOptions | None = None, *, where: str = "verify") -> VerifyResult:
    """Verify ``controller`` on ``plant`` against ``requirements``.

    Parameters
    ----------
    plant : Plant
    controller : Controller
    requirements : Requirements, optional
        Limits to check; default: the controller's own design specs.
    options : VerifyOptions, optional
        Scenarios, nonlinearities, Monte-Carlo and frequency-data options.

    Returns
    -------
    VerifyResult
        ``report`` is the ``fts.report/1`` artefact (without provenance).
    """
    opts = options or VerifyOptions()
    req = requirements or requirements_from_specs(dict(controller.specs), controller.strategy)
    _check_units(plant, controller, where)
    if controller.strategy == "iff":
        return _verify_iff(plant, controller, req, opts, where)
    return _verify_feedback(plant, controller, req, opts, where)


# --- feedback strategies (pid / custom) ---------------------------------------------------------

def _plant_response(plant: Plant, opts: VerifyOptions, dens: list[NDArray[np.float64]],
                    hint_hz: float | None, where: str) -> tuple[NDArray[np.float64], Any, bool]:
    """Grid (rad/s) and P as a function (model) or values (FRF)."""
    if opts.use_frf:
        if plant.frf is None:
            raise InputError("--use-frf given but the plant has no 'frf'", where=where)
        w = 2 * np.pi * np.asarray(plant.frf.freq_hz)
        return w, np.asarray(plant.frf.re) + 1j * np.asarray(plant.frf.im), False
    if plant.model is None:
        raise InputError("the plant has no parametric 'model'", where=where,
                         hint="use --use-frf to verify on the measured FRF")
    m = plant.model
    num, den, delay = np.asarray(m.num), np.asarray(m.den), float(m.delay_s)
    w = _analysis_grid([den, *dens], hint_hz)
    return w, (lambda x: freq_response(num, den, x, delay)), True


def _verify_feedback(plant: Plant, c: Controller, req: Requirements, opts: VerifyOptions,
                     where: str) -> VerifyResult:
    warnings: list[str] = []
    C = _tf(c.feedback)
    F = (np.asarray(c.feedforward.num), np.asarray(c.feedforward.den)) if c.feedforward else None
    Q = _tf(c.dob.q) if c.dob else None
    Qi = _tf(c.dob.q_inverse_plant) if c.dob else None
    hint = c.specs.get("crossover_hz") if isinstance(c.specs.get("crossover_hz"), float) else None
    w, P, is_model = _plant_response(plant, opts, [C[1]], hint, where)
    Pw = P(w) if callable(P) else P
    Cw = freq_response(*C, w)
    L = Cw * Pw
    loop_fn = (lambda x: freq_response(*C, x) * P(x)) if callable(P) else None
    margins = loop_margins(loop_fn if loop_fn else L, w)

    # open-loop unstable poles: model and controller; FRF-only needs to be told
    n_origin = _origin_poles(C[1])
    if is_model:
        assert plant.model is not None
        p_unstable = _rhp_poles(np.asarray(plant.model.den)) + _rhp_poles(C[1])
        n_origin += _origin_poles(np.asarray(plant.model.den))
    else:
        p_unstable = (opts.open_loop_unstable_poles or 0) + _rhp_poles(C[1])
    z = nyquist_unstable_closed_loop_poles(L, w, open_loop_unstable=p_unstable,
                                           origin_poles=n_origin)
    if z < 0:
        raise InputError(f"the loop given as an FRF encircles -1 the wrong way (Nyquist count "
                         f"{z}): the open loop is unstable", where=where,
                         hint="give the number of unstable plant poles with "
                              "--open-loop-unstable-poles N")
    stable = z == 0
    if is_model and plant.model is not None and plant.model.delay_s == 0.0:
        stable_poles = is_hurwitz(closed_loop_den(C, (np.asarray(plant.model.num),
                                                         np.asarray(plant.model.den))))
        if stable_poles != stable:
            warnings.append("Nyquist count and closed-loop poles disagree; trusting the poles")
        stable = stable_poles

    metrics: dict[str, Any] = {**_margins_dict(margins), "closed_loop_stable": stable,
                               "closed_loop_unstable_poles": z}
    # closed loops r -> y: pid, pid+ff, pid+ff+dob (general formula, valid with model mismatch)
    S = 1.0 / (1.0 + L)
    closed: dict[str, NDArray[np.complex128]] = {"pid": L * S}
    Fw = freq_response(*F, w) if F else None
    if Fw is not None:
        closed["pid+ff"] = (Cw + Fw) * Pw * S
    dob_loop_margins = None
    if Q is not None and Qi is not None:
        Qw, Qiw = freq_response(*Q, w), freq_response(*Qi, w)
        closed["pid+ff+dob" if Fw is not None else "pid+dob"] = \
            (Cw + (Fw if Fw is not None else 0)) * Pw / (1 - Qw + Pw * (Cw + Qiw))
        Lu = (Cw + Qiw) * Pw / (1 - Qw)
        lu_fn = None
        if callable(P):
            def lu_fn(x: NDArray[np.float64]) -> NDArray[np.complex128]:
                return (freq_response(*C, x) + freq_response(*Qi, x)) * P(x) / (
                    1 - freq_response(*Q, x))
        dob_loop_margins = loop_margins(lu_fn if lu_fn else Lu, w)
        z_dob = nyquist_unstable_closed_loop_poles(Lu, w, open_loop_unstable=p_unstable,
                                                   origin_poles=n_origin + 1)
        metrics["dob_loop"] = {**_margins_dict(dob_loop_margins),
                               "closed_loop_stable": z_dob == 0}
        if z_dob != 0:
            warnings.append("the loop with the DOB is unstable on this plant")
    bw = {}
    for name, T in closed.items():
        mag = np.abs(T)
        bw[name] = {"bandwidth_hz": _f(bandwidth_hz(T, w)),
                    "peak_db": _f(20 * np.log10(np.max(mag) / mag[0])),
                    "peak_hz": _f(w[int(np.argmax(mag))] / (2 * np.pi))}
    full = list(closed)[-1]
    metrics["bandwidth_hz"] = bw[full]["bandwidth_hz"]
    metrics["closed_loop"] = bw
    metrics["full_configuration"] = full

    # time domain
    tracking: dict[str, Any] = {}
    continuous: dict[str, Any] = {}
    traces: dict[str, dict[str, SimResult]] = {}
    settings: dict[str, Any] = {}
    if not is_model:
        warnings.append("no parametric plant model: time-domain simulation skipped")
    else:
        assert plant.model is not None
        tracking, continuous, traces, settings = _simulate_feedback(plant, c, opts, warnings)
    metrics["tracking"] = tracking
    if continuous:
        metrics["continuous"] = continuous
    if opts.monte_carlo:
        metrics["monte_carlo"] = _monte_carlo_feedback(plant, c, opts, w, warnings)
    checks = _checks(req, metrics, full)
    report = Report(passed=all(ch.passed for ch in checks), checks=checks, metrics=metrics,
                    settings={**settings, "requirements_source": req.source,
                              "use_frf": opts.use_frf, "strategy": c.strategy},
                    warnings=warnings)
    return VerifyResult(report, w, L, margins, closed, traces)


def _hysteresis_for(opts: VerifyOptions, dc_gain: float) -> BoucWen | None:
    if opts.hysteresis <= 0:
        return None
    half_span = opts.amplitude / abs(dc_gain)
    return calibrate_bouc_wen(opts.hysteresis, half_span)


def _metrics(res: SimResult, settle_s: float, span: float) -> dict[str, Any]:
    keep = res.t >= settle_s
    e = res.error[:, keep]
    mx = np.max(np.abs(e), axis=1)
    rms = np.sqrt(np.mean(e**2, axis=1))
    return {"max_abs_error_m": mx, "rms_error_m": rms, "max_abs_error_pct": 100 * mx / span,
            "rms_error_pct": 100 * rms / span, "u_peak": np.max(np.abs(res.u), axis=1)}


def _first(d: dict[str, Any]) -> dict[str, Any]:
    return {k: _f(v[0]) for k, v in d.items()}


def _sat_default(plant: Plant, opts: VerifyOptions) -> float | None:
    if opts.saturation is not None:
        return opts.saturation if opts.saturation > 0 else None
    return 10.0 if plant.units.input == "V" else None


def _pid_blocks(c: Controller, fs: float) -> dict[str, tuple]:
    """Discrete blocks at the controller's rate (or discretise at ``fs`` for custom ones)."""
    if c.discrete is not None:
        return {k: (b.num, b.den) for k, b in c.discrete.blocks.items()}
    from ..tuning.discretize import discretize

    blocks = {"feedback": _tf(c.feedback)}
    return {k: discretize(v, fs) for k, v in blocks.items()}


def _simulate_feedback(plant: Plant, c: Controller, opts: VerifyOptions,
                       warnings: list[str]) -> tuple[dict, dict, dict, dict]:
    assert plant.model is not None
    fs = c.discrete.sample_rate_hz if c.discrete else opts.sample_rate_hz
    blocks = _pid_blocks(c, fs)
    num, den = np.asarray(plant.model.num), np.asarray(plant.model.den)
    dplant = discretize_plant([(num, den)], fs)
    delay_samples = int(round(plant.model.delay_s * fs))
    if plant.model.delay_s and abs(plant.model.delay_s * fs - delay_samples) > 1e-6:
        warnings.append(f"plant delay {plant.model.delay_s:.3g} s rounded to {delay_samples} "
                        "samples in the sampled simulation")
    dc = float(num[-1] / den[-1]) if den[-1] != 0 else 1.0
    hyst = _hysteresis_for(opts, dc)
    sat = _sat_default(plant, opts)
    rng = np.random.default_rng(opts.seed)
    configs: dict[str, dict[str, Any]] = {"pid": {}}
    if "feedforward" in blocks:
        configs["pid+ff"] = {"feedforward": blocks["feedforward"]}
    if "dob_q" in blocks:
        name = "pid+ff+dob" if "feedforward" in blocks else "pid+dob"
        configs[name] = {**({"feedforward": blocks["feedforward"]} if "feedforward" in blocks
                            else {}), "dob": (blocks["dob_q"], blocks["dob_q_inverse_plant"])}
    tracking: dict[str, Any] = {k: {} for k in configs}
    continuous: dict[str, Any] = {}
    traces: dict[str, dict[str, SimResult]] = {k: {} for k in configs}
    for sc_name in opts.scenarios:
        sc = make_scenario(sc_name, sample_rate_hz=fs, frequency_hz=opts.frequency_hz,
                           amplitude=opts.amplitude, duration_s=opts.duration_s,
                           disturbance_amplitude=opts.disturbance_amplitude, seed=opts.seed)
        noise = (opts.noise_rms * rng.standard_normal((1, sc.t.size))
                 if opts.noise_rms > 0 else None)
        for name, extra in configs.items():
            res = simulate_pid(dplant, sc.r, sc.disturbance, feedback=blocks["feedback"],
                               hysteresis=hyst, saturation=sat, noise=noise,
                               delay_samples=delay_samples,
                               computation_delay=opts.computation_delay, sample_rate_hz=fs,
                               **extra)
            m = _metrics(res, sc.settle_s, sc.span)
            if sat is not None and np.any(np.abs(res.u) >= sat):
                warnings.append(f"{name}/{sc_name}: the command saturates at ±{sat:g}")
            tracking[name][sc_name] = _first(m)
            traces[name][sc_name] = res
        if opts.continuous:
            continuous.update(_continuous(plant, c, sc))
    settings = {
        "sample_rate_hz": fs, "scenarios": list(opts.scenarios),
        "frequency_hz": opts.frequency_hz, "amplitude": opts.amplitude,
        "duration_s": opts.duration_s, "saturation": sat, "noise_rms": opts.noise_rms,
        "computation_delay": opts.computation_delay, "delay_samples": delay_samples,
        "hysteresis": {"model": "bouc-wen", "strength": opts.hysteresis,
                       "input_half_span": opts.amplitude / abs(dc),
                       **(hyst.as_dict() if hyst else {})},
    }
    return tracking, continuous, traces, settings


def _continuous(plant: Plant, c: Controller, sc: Any) -> dict[str, Any]:
    """Linear continuous closed loops (no hysteresis; delay by a 5th-order Pade), built as
    state-space interconnections: transfer-function algebra on SI coefficients gives
    high-order polynomials whose realisations are numerically unstable."""
    import control

    assert plant.model is not None
    P = control.ss(control.tf(plant.model.num, plant.model.den))
    if plant.model.delay_s:
        P = P * control.ss(control.tf(*control.pade(plant.model.delay_s, 5)))
    C = control.ss(control.tf(c.feedback.num, c.feedback.den))
    out: dict[str, Any] = {}
    # r -> y with u = C (r - y) [+ F r]: y = P (C + F) S r, S = 1/(1 + P C)
    S = control.feedback(control.ss([], [], [], [[1.0]]), P * C)
    systems = {"pid": P * C * S}
    if c.feedforward is not None:
        F = control.ss(control.tf(c.feedforward.num, c.feedforward.den))
        systems["pid+ff"] = P * (C + F) * S
    for name, sys in systems.items():
        y = control.forced_response(sys, sc.t, sc.r).outputs
        keep = sc.t >= sc.settle_s
        e = sc.r[keep] - y[keep]
        out.setdefault(name, {})[sc.name] = {
            "max_abs_error_m": _f(np.max(np.abs(e))), "rms_error_m": _f(np.sqrt(np.mean(e**2)))}
    return out


def _sample_fts3(plant: Plant, n: int, opts: VerifyOptions) -> list[Tf]:
    from ..artefacts.models import Fts3Params, fts3_coefficients

    if plant.model is None or plant.model.params is None:
        raise InputError("--monte-carlo varies f0, zeta, gain and tau: it needs a plant with "
                         "model.structure 'fts3' (or 'physical' for IFF)", where="--monte-carlo")
    p = plant.model.params
    rng = np.random.default_rng(opts.seed)
    var = opts.variations
    out = []
    for _ in range(n):
        q = Fts3Params(
            gain=p.gain * (1 + var["gain"] * rng.uniform(-1, 1)),
            f0_hz=p.f0_hz * (1 + var["f0_hz"] * rng.uniform(-1, 1)),
            zeta=p.zeta * (1 + var["zeta"] * rng.uniform(-1, 1)),
            tau_s=p.tau_s * (1 + var["tau_s"] * rng.uniform(-1, 1)))
        num, den = fts3_coefficients(q)
        out.append((np.asarray(num), np.asarray(den)))
    return out


def _summary(values: NDArray[np.float64], worst: str) -> dict[str, Any]:
    v = np.asarray(values, float)
    finite = v[np.isfinite(v)]
    if finite.size == 0:
        return {"worst": None, "p5": None, "p50": None, "p95": None}
    w = np.min(v) if worst == "min" else np.max(v)
    return {"worst": _f(w), "p5": _f(np.percentile(finite, 5)),
            "p50": _f(np.percentile(finite, 50)), "p95": _f(np.percentile(finite, 95))}


def _monte_carlo_feedback(plant: Plant, c: Controller, opts: VerifyOptions,
                          w: NDArray[np.float64], warnings: list[str]) -> dict[str, Any]:
    assert plant.model is not None
    samples = _sample_fts3(plant, opts.monte_carlo, opts)
    delay = float(plant.model.delay_s)
    C = _tf(c.feedback)
    gms, pms, bws, stable = [], [], [], []
    for num, den in samples:
        wi = frequency_grid(w[0] / (2 * np.pi), w[-1] / (2 * np.pi), 3000, [den], per_mode=600)
        Li = freq_response(*C, wi) * freq_response(num, den, wi, delay)
        m = loop_margins(Li, wi)
        gms.append(m.gain_margin)
        pms.append(m.phase_margin_deg)
        if delay == 0.0:
            stable.append(is_hurwitz(closed_loop_den(C, (num, den))))
        else:
            stable.append(nyquist_unstable_closed_loop_poles(
                Li, wi, origin_poles=_origin_poles(C[1])) == 0)
        bws.append(bandwidth_hz(Li / (1 + Li), wi))
    out: dict[str, Any] = {
        "samples": opts.monte_carlo, "seed": opts.seed,
        "variations": {k: v for k, v in opts.variations.items() if k in ("f0_hz", "zeta",
                                                                         "gain", "tau_s")},
        "stable_fraction": float(np.mean(stable)),
        "gain_margin": _summary(np.array(gms), "min"),
        "phase_margin_deg": _summary(np.array(pms), "min"),
        "bandwidth_hz": _summary(np.array(bws), "min"),
    }
    # vectorised simulation of the full configuration on the first scenario
    fs = c.discrete.sample_rate_hz if c.discrete else opts.sample_rate_hz
    blocks = _pid_blocks(c, fs)
    sc = make_scenario(opts.scenarios[0], sample_rate_hz=fs, frequency_hz=opts.frequency_hz,
                       amplitude=opts.amplitude, duration_s=opts.duration_s,
                       disturbance_amplitude=opts.disturbance_amplitude, seed=opts.seed)
    dplant = discretize_plant(samples, fs)
    num, den = np.asarray(plant.model.num), np.asarray(plant.model.den)
    hyst = _hysteresis_for(opts, float(num[-1] / den[-1]))
    extra: dict[str, Any] = {}
    if "feedforward" in blocks:
        extra["feedforward"] = blocks["feedforward"]
    if "dob_q" in blocks:
        extra["dob"] = (blocks["dob_q"], blocks["dob_q_inverse_plant"])
    stable_mask = np.array(stable)
    res = simulate_pid(dplant, sc.r, sc.disturbance, feedback=blocks["feedback"],
                       hysteresis=hyst, saturation=_sat_default(plant, opts),
                       delay_samples=int(round(delay * fs)),
                       computation_delay=opts.computation_delay, sample_rate_hz=fs, **extra)
    m = _metrics(res, sc.settle_s, sc.span)
    err = np.where(stable_mask & np.isfinite(m["max_abs_error_m"]), m["max_abs_error_m"], np.inf)
    out["tracking"] = {"scenario": sc.name, "max_abs_error_m": _summary(err, "max")}
    if not np.all(stable_mask):
        warnings.append(f"{int(np.sum(~stable_mask))} of {opts.monte_carlo} Monte-Carlo "
                        "samples are unstable")
    return out


# --- IFF ----------------------------------------------------------------------------------------

def _verify_iff(plant: Plant, c: Controller, req: Requirements, opts: VerifyOptions,
                where: str) -> VerifyResult:
    from ..tuning.iff import (
        damped_plant,
        damping_loop_poles,
        first_mode_damping,
        force_loop_plant,
    )

    assert c.iff is not None
    warnings: list[str] = []
    fp = force_loop_plant(plant, where)
    damped = damped_plant(fp, c.iff.gain, c.iff.beta)
    Ct = _tf(c.feedback)
    w = _analysis_grid([damped[1], fp.force[1]], None)

    def loop_fn(x: NDArray[np.float64]) -> NDArray[np.complex128]:
        return freq_response(*Ct, x) * freq_response(*damped, x)

    L = loop_fn(w)
    margins = loop_margins(loop_fn, w)
    stable = is_hurwitz(closed_loop_den(Ct, damped))
    damping_poles = damping_loop_poles(fp, c.iff.gain, c.iff.beta)
    zeta = first_mode_damping(damping_poles)
    T = L / (1 + L)
    mag = np.abs(T)
    metrics: dict[str, Any] = {
        **_margins_dict(margins), "closed_loop_stable": stable,
        "damping": zeta, "damping_loop_stable": bool(np.all(damping_poles.real < 0)),
        "bandwidth_hz": _f(bandwidth_hz(lambda x: loop_fn(x) / (1 + loop_fn(x)), w)),
        "full_configuration": "iff+pi",
    }
    # beta multiplies the commanded v while F_s sees the actual expansion: if the actuator's
    # incremental gain g drops (hysteresis), g G_f + beta must keep a positive DC and HF gain
    g_min = max(-c.iff.beta / fp.force_dc_gain, -c.iff.beta / fp.force_hf_gain, 0.0)
    metrics["iff_min_actuator_gain"] = g_min
    metrics["closed_loop"] = {"iff+pi": {"bandwidth_hz": metrics["bandwidth_hz"],
                                         "peak_db": _f(20 * np.log10(np.max(mag) / mag[0])),
                                         "peak_hz": _f(w[int(np.argmax(mag))] / (2 * np.pi))}}
    fs = c.discrete.sample_rate_hz if c.discrete else opts.sample_rate_hz
    if c.discrete is None:
        raise InputError("the IFF controller has no discrete blocks", where=where)
    blk = c.discrete.blocks
    tracking: dict[str, Any] = {"iff+pi": {}}
    traces: dict[str, dict[str, SimResult]] = {"iff+pi": {}}
    dc = float(damped[0][-1] / damped[1][-1]) if damped[1][-1] else 1.0
    # hysteresis acts on the actuator input v; its half-span is the input the loop needs
    dc_v = float(fp.position[0][-1] / fp.position[1][-1])
    hyst = _hysteresis_for(opts, dc_v)
    if hyst is not None and 1 - hyst.alpha < g_min:
        warnings.append(f"the damping loop needs the actuator's incremental gain above "
                        f"{g_min:.3f} of nominal (beta = {c.iff.beta:.4g}), but the "
                        f"{opts.hysteresis:.0%} Bouc-Wen hysteresis lowers it to "
                        f"{1 - hyst.alpha:.3f} after reversals: expect loss of damping or "
                        "instability; choose a smaller target damping (beta further from its "
                        "limit) or linearise the actuator")
    sat = _sat_default(plant, opts)
    for sc_name in opts.scenarios:
        sc = make_scenario(sc_name, sample_rate_hz=fs, frequency_hz=opts.frequency_hz,
                           amplitude=opts.amplitude, duration_s=opts.duration_s,
                           disturbance_amplitude=opts.disturbance_amplitude, seed=opts.seed)
        res = _sim_iff(fp, [fp], sc, c, hyst, sat, opts, fs)
        tracking["iff+pi"][sc_name] = _first(_metrics(res, sc.settle_s, sc.span))
        traces["iff+pi"][sc_name] = res
    metrics["tracking"] = tracking
    if opts.monte_carlo:
        metrics["monte_carlo"] = _monte_carlo_iff(plant, c, opts, blk, hyst, sat, fs, warnings)
    settings = {"sample_rate_hz": fs, "scenarios": list(opts.scenarios),
                "frequency_hz": opts.frequency_hz, "amplitude": opts.amplitude,
                "iff_inner_rate_hz": fs * iff_oversampling(c, fp, fs), "saturation": sat,
                "noise_rms": opts.noise_rms,
                "hysteresis": {"model": "bouc-wen", "strength": opts.hysteresis,
                               **(hyst.as_dict() if hyst else {})},
                "requirements_source": req.source, "strategy": "iff", "damped_dc_gain": dc}
    checks = _checks(req, metrics, "iff+pi")
    report = Report(passed=all(ch.passed for ch in checks), checks=checks, metrics=metrics,
                    settings=settings, warnings=warnings)
    return VerifyResult(report, w, L, margins, {"iff+pi": T}, traces)


def iff_oversampling(c: Controller, fp: Any, fs: float) -> int:
    """Inner-rate factor so the damping loop's fastest pole is below a tenth of the rate."""
    assert c.iff is not None
    from ..tuning.iff import damping_loop_poles

    fastest = float(np.max(np.abs(damping_loop_poles(fp, c.iff.gain, c.iff.beta))))
    fastest = max(fastest, abs(c.iff.gain * c.iff.beta / (c.iff.force_hf_gain + c.iff.beta)))
    return max(1, int(math.ceil(10 * fastest / (2 * np.pi * fs))))


def _sim_iff(fp: Any, samples: list[Any], sc: Any, c: Controller, hyst: BoucWen | None,
             sat: float | None, opts: VerifyOptions, fs: float) -> SimResult:
    """IFF + structured PI, sampled; sensor noise on the position measurement (seeded)."""
    from ..tuning.discretize import discretize

    assert c.iff is not None and c.discrete is not None
    n_over = iff_oversampling(c, fp, fs)
    inner = fs * n_over
    pos = discretize_plant([s.position for s in samples], inner)
    frc = discretize_plant([s.force for s in samples], inner)
    c_hat = discretize(_tf(c.iff.controller), inner, "tustin")
    blk = c.discrete.blocks
    noise = (opts.noise_rms * np.random.default_rng(opts.seed).standard_normal(
        (len(samples), sc.t.size)) if opts.noise_rms > 0 else None)
    return simulate_iff(pos, frc, sc.r, sc.disturbance,
                        tracking=(blk["feedback"].num, blk["feedback"].den), iff=c_hat,
                        hysteresis=hyst, saturation=sat, noise=noise, oversample=n_over,
                        sample_rate_hz=fs)


def _monte_carlo_iff(plant: Plant, c: Controller, opts: VerifyOptions, blk: Any,
                     hyst: BoucWen | None, sat: float | None, fs: float,
                     warnings: list[str]) -> dict[str, Any]:
    from ..artefacts.models import PhysicalParams
    from ..tuning.iff import (
        damped_plant,
        damping_loop_poles,
        first_mode_damping,
        physical_transfer_functions,
    )

    assert c.iff is not None
    if plant.physical is None:
        raise InputError("--monte-carlo on an IFF design needs 'physical' parameters",
                         where="--monte-carlo")
    ph = plant.physical
    rng = np.random.default_rng(opts.seed)
    lo, hi = opts.variations["mass_kg"]
    ks = opts.variations["stiffness"]
    fps = []
    for _ in range(opts.monte_carlo):
        fps.append(physical_transfer_functions(PhysicalParams(
            mass_kg=ph.mass_kg * rng.uniform(lo, hi),
            flexure_stiffness_n_per_m=ph.flexure_stiffness_n_per_m * (1 + ks * rng.uniform(-1, 1)),
            actuator_stiffness_n_per_m=ph.actuator_stiffness_n_per_m,
            damping_n_s_per_m=ph.damping_n_s_per_m)))
    Ct = _tf(c.feedback)
    gms, pms, bws, zetas, stable = [], [], [], [], []
    for fp in fps:
        d = damped_plant(fp, c.iff.gain, c.iff.beta)
        wi = _analysis_grid([d[1]], None)
        Li = freq_response(*Ct, wi) * freq_response(*d, wi)
        m = loop_margins(Li, wi)
        gms.append(m.gain_margin)
        pms.append(m.phase_margin_deg)
        bws.append(bandwidth_hz(Li / (1 + Li), wi))
        stable.append(is_hurwitz(closed_loop_den(Ct, d)))
        zetas.append(first_mode_damping(damping_loop_poles(fp, c.iff.gain, c.iff.beta)))
    sc = make_scenario(opts.scenarios[0], sample_rate_hz=fs, frequency_hz=opts.frequency_hz,
                       amplitude=opts.amplitude, duration_s=opts.duration_s, seed=opts.seed)
    res = _sim_iff(fps[0], fps, sc, c, hyst, sat, opts, fs)
    m = _metrics(res, sc.settle_s, sc.span)
    if not all(stable):
        warnings.append(f"{len(stable) - sum(stable)} of {len(stable)} Monte-Carlo samples "
                        "are unstable")
    return {"samples": opts.monte_carlo, "seed": opts.seed,
            "variations": {"mass_kg": [lo, hi], "stiffness": ks},
            "stable_fraction": float(np.mean(stable)),
            "gain_margin": _summary(np.array(gms), "min"),
            "phase_margin_deg": _summary(np.array(pms), "min"),
            "bandwidth_hz": _summary(np.array(bws), "min"),
            "damping": _summary(np.array(zetas), "min"),
            "tracking": {"scenario": sc.name,
                         "max_abs_error_m": _summary(m["max_abs_error_m"], "max")}}


# --- checks -------------------------------------------------------------------------------------

def _check(name: str, value: Any, limit: float | None, unit: str, kind: str) -> Check | None:
    if limit is None:
        return None
    v = None if value is None else float(value)
    if kind == "min":
        # None = infinite margin (no crossing): passes any minimum
        passed = v is None or v >= limit
    else:
        passed = v is not None and v <= limit
    return Check(name=name, value=v, limit=float(limit), unit=unit, passed=passed)


def _checks(req: Requirements, m: dict[str, Any], full: str) -> list[Check]:
    out: list[Check] = [Check(name="closed_loop_stable", value=bool(m["closed_loop_stable"]),
                              limit=True, unit="", passed=bool(m["closed_loop_stable"]))]
    if "dob_loop" in m:
        ok = bool(m["dob_loop"]["closed_loop_stable"])
        out.append(Check(name="dob_loop_stable", value=ok, limit=True, unit="", passed=ok))
    dob = m.get("dob_loop", {})
    mc = m.get("monte_carlo", {})
    candidates = [
        _check("gain_margin", m["gain_margin"], req.gain_margin_min, "abs", "min"),
        _check("gain_margin_db", m["gain_margin_db"], req.gain_margin_min_db, "dB", "min"),
        _check("phase_margin_deg", m["phase_margin_deg"], req.phase_margin_min_deg, "deg",
               "min"),
        _check("crossover_hz", m["crossover_hz"], req.crossover_min_hz, "Hz", "min"),
        _check("bandwidth_hz", m["bandwidth_hz"], req.bandwidth_min_hz, "Hz", "min"),
        _check("delay_margin_s", m["delay_margin_s"], req.delay_margin_min_s, "s", "min"),
        _check("stability_margin", m["stability_margin"], req.stability_margin_min, "abs",
               "min"),
        _check("dob_gain_margin", dob.get("gain_margin"), req.dob_gain_margin_min, "abs", "min")
        if dob else None,
        _check("dob_phase_margin_deg", dob.get("phase_margin_deg"), req.dob_phase_margin_min_deg,
               "deg", "min") if dob else None,
        _check("damping", m.get("damping"), req.damping_min, "", "min"),
        _check("monte_carlo_stable_fraction", mc.get("stable_fraction"),
               req.monte_carlo_stable_fraction_min, "", "min") if mc else None,
    ]
    out += [c for c in candidates if c is not None]
    for sc_name, vals in m.get("tracking", {}).get(full, {}).items():
        for key, metric in (("tracking_error_max_m", "max_abs_error_m"),
                            ("rms_error_max_m", "rms_error_m")):
            ch = _check(f"{metric.removesuffix('_m')}[{full}/{sc_name}]", vals.get(metric),
                        req.scenario_limit(sc_name, key), "m", "max")
            if ch is not None:
                out.append(ch)
    return out
