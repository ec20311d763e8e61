"""Control rows (FTS paper Sec. III-B, IV-B): the LP PID, the paper's own Eq. 20 controller
with its DOB and feedforward, the tracking of Fig. 7 against the hysteresis strength (the one
parameter chosen to match it), the bandwidth, and the closed forms of Eqs. 12 and 18.

The Eq. 20 controller is built here from public fts functions (``pid_tf``, ``design_dob``,
``design_feedforward``, ``discretize_blocks``) with the paper's cut-offs (800 Hz, 2 kHz) and
the same discretisation as ``tune_pid``, so ``fts_tool.verify.run.check`` simulates it exactly
as it simulates fts's own design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .plant import eq19_plant
from .table import Row, Section, g, pct

__all__ = ["EQ20", "eq20_gains", "eq20_controller", "sine_errors", "hurwitz_interval",
           "FIG7", "HYSTERESIS_GRID", "control_sections"]

# Eq. 20: C(s) = 0.28 (s^2 - 3.4e4 s + 5.3e8) / (s (s + 5e4)), V/um
EQ20 = {"k": 0.28, "b": 3.4e4, "c": 5.3e8, "omega": 5e4}
FIG7 = {"pid": 0.85e-6, "pid+ff": 0.35e-6, "pid+ff+dob": 0.18e-6}  # max errors, Fig. 7
CONFIGS = ("pid", "pid+ff", "pid+ff+dob")
BAND = 1.6  # the factor tests/verify/test_verify.py allows around Fig. 7
HYSTERESIS_GRID = (0.0, 0.03, 0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24)
DEFAULT_HYSTERESIS = 0.12  # fts verify's default Bouc-Wen strength
T_PID = "`tests/tuning/test_pid.py`"
T_REP = "`tests/test_reproduction.py`"
T_REP_SLOW = "`tests/test_reproduction.py` (slow)"


def eq20_gains() -> tuple[float, float, float, float]:
    """Eq. 20 in Eq. 9's form, SI (V/m): (rho1, rho2, rho3, Omega).

    k s^2 - k b s + k c over s (s + W) equals rho1 + rho2/s + rho3 W s/(s + W) with
    rho2 = k c/W, rho1 = -(k b + rho2)/W and rho3 = (k - rho1)/W.

    Returns
    -------
    tuple of (float, float, float, float)
        rho1 (V/m), rho2 (V/(m s)), rho3 (V s/m), i.e. the printed V/um values times 1e6, and
        the derivative filter pole Omega = 5e4 rad/s; about (-2.498e5, 2.968e9, 10.6, 5e4).
    """
    k, b, c, w = EQ20["k"], EQ20["b"], EQ20["c"], EQ20["omega"]
    ki = k * c / w
    kp = -(k * b + ki) / w
    kd = (k - kp) / w
    return kp * 1e6, ki * 1e6, kd * 1e6, w


def eq20_controller(plant: Any, base: Any) -> Any:
    """The paper's Eq. 20 with fts's DOB (Eq. 12) and feedforward (Eq. 14) at ``base``'s
    cut-offs and sample rate (``base``: a PID controller artefact from ``tune_pid``).

    The DOB is designed on the delay-free plant for a multiplicative uncertainty of 0.2, with
    its loop checked against the plant's delay on a 4000-point grid of 1 Hz to 100 kHz; the
    feedback, DOB and feedforward blocks are discretised with ``base``'s sample rate and
    method, prewarped at the Eq. 20 loop's phase-margin frequency.

    Parameters
    ----------
    plant : Plant
        The plant artefact the DOB and feedforward invert (the Eq. 19 plant, V -> m).
    base : Controller
        A PID controller artefact whose ``specs`` give ``dob_cutoff_hz``, ``ff_cutoff_hz``,
        ``sample_rate_hz`` and ``discretization``, and whose ``plant_units`` are copied.

    Returns
    -------
    Controller
        A ``strategy="pid"`` controller artefact with the Eq. 20 feedback and gains
        (:func:`eq20_gains`), the DOB, the feedforward, their discrete blocks, and ``base``'s
        specs copied unchanged (``check`` reads their sample rate, computation delay and
        crossover); it has no ``predicted`` record. Its ``warnings`` say that the specs are
        ``base``'s, which Eq. 20 was not designed from (it crosses below their crossover).

    Raises
    ------
    InputError
        From ``plant_model`` or ``design_dob``: the plant has no parametric model, or P_m is
        not strictly proper or not minimum phase.
    InfeasibleError
        From ``design_dob``: Eq. 16 is not Hurwitz for the uncertainty, or the DOB loop is
        unstable with the plant's delay.
    """
    from ...artefacts import Controller, PidGains, TransferFunctionData
    from ...lti import frequency_grid, loop_margins
    from ...systems import plant_model
    from ...tuning.blocks import discretize_blocks
    from ...tuning.dob import design_dob
    from ...tuning.feedforward import design_feedforward
    from ...tuning.pid import pid_tf

    kp, ki, kd, w = eq20_gains()
    c = pid_tf(kp, ki, kd, w)
    model = plant_model(plant)
    pm = model.without_delay()
    grid = frequency_grid(1, 1e5, 4000, [model])
    specs = base.specs
    dob = design_dob(pm, c, model.delay_s, specs.dob_cutoff_hz, 0.2, grid)
    ff = design_feedforward(pm, specs.ff_cutoff_hz)
    m = loop_margins(lambda x: c.response(x) * model.response(x), grid)
    blocks = {"feedback": c, "dob_q": dob.q, "dob_q_inverse_plant": dob.q_inverse_plant,
              "feedforward": ff.f}
    disc = discretize_blocks(blocks, specs.sample_rate_hz, specs.discretization,
                             prewarp_hz=m.pm_frequency_hz)
    return Controller(strategy="pid", plant_units=base.plant_units,
                      feedback=TransferFunctionData(num=c.num.tolist(), den=c.den.tolist()),
                      pid=PidGains(kp=kp, ki=ki, kd=kd, derivative_pole_rad_s=w),
                      dob=dob.record, feedforward=ff.record, discrete=disc, specs=specs,
                      # the specs are kept for what check reads from them (sample rate, delay,
                      # crossover hint), but they are not what this controller was made from
                      warnings=[f"the paper's Eq. 20, not designed from these specs: they are "
                                f"the base PID design's (its DOB and feedforward cut-offs, "
                                f"sample rate and discretisation are reused); Eq. 20 crosses "
                                f"at {m.crossover_hz:.0f} Hz against their "
                                f"{specs.crossover_hz:g} Hz"])


def sine_errors(c: Any, model: Any, qc: Any, frequency_hz: float, amplitude: float
                ) -> tuple[float, float]:
    """Steady-state error amplitudes of the linear loop for a sine: |1/(1 + C P)| A (PID) and
    |(1 - Q_c)/(1 + C P)| A (PID + feedforward F_c = Q_c/P).

    Parameters
    ----------
    c : Tf
        The feedback controller C(s) (V/m).
    model : Tf
        The plant P(s) (m/V), delay included.
    qc : Tf
        The feedforward's low-pass Q_c(s) (dimensionless).
    frequency_hz : float
        The sine's frequency (Hz).
    amplitude : float
        The reference sine's amplitude A (m).

    Returns
    -------
    tuple of (float, float)
        The error amplitudes (m) with PID alone and with PID + feedforward, both at
        `frequency_hz`, in the units of `amplitude`.
    """
    w = np.array([2 * math.pi * frequency_hz])
    loop = complex((c.response(w) * model.response(w))[0])
    q = complex(qc.response(w)[0])
    return abs(1 / (1 + loop)) * amplitude, abs((1 - q) / (1 + loop)) * amplitude


def hurwitz_interval(d: Any, n: Any) -> tuple[float, float]:
    """The interval of R around 0 for which d(s) + R n(s) is Hurwitz (bisection on
    ``is_hurwitz``, each end to 1e-12 or to the spacing of doubles there).

    Each end is bracketed by doubling from +/-1 (at most 60 times) and then bisected to a
    width of max(1e-12, 4 eps |edge|) (an absolute 1e-12 alone cannot be reached beyond
    about 4.5e3, where doubles are spaced wider). A side that stays Hurwitz through all the
    doublings (up to +/-2^60, about 1.15e18) is taken as unbounded: +/-infinity.

    Parameters
    ----------
    d : array_like of float
        The polynomial d(s), coefficients in descending powers; it must be Hurwitz.
    n : array_like of float
        The polynomial n(s), descending powers (of any length).

    Returns
    -------
    tuple of (float, float)
        (lower, upper): the last values found Hurwitz on the negative and positive side; the
        polynomial is Hurwitz for R strictly between the true edges, which are within
        max(1e-12, 4 eps |edge|) outside these values; ``-inf`` / ``inf`` for a side that is
        still Hurwitz at -2^60 / 2^60.

    Raises
    ------
    ValueError
        d(s) itself is not Hurwitz.
    """
    from ...lti import is_hurwitz, poly_add

    def ok(r: float) -> bool:
        return is_hurwitz(poly_add(d, r * np.asarray(n, float)))

    if not ok(0.0):
        raise ValueError("d(s) itself is not Hurwitz")

    def edge(sign: float) -> float:
        a, b = 0.0, sign
        for _ in range(61):  # expand until unstable: b = +/-1, 2, ..., 2^60
            if not ok(b):
                break
            a, b = b, 2 * b
        else:
            return sign * math.inf  # still Hurwitz at 2^60: no edge on this side
        # bisect to 1e-12, or to a few ulps where doubles are spaced wider than that (an
        # absolute 1e-12 alone is never reached there: mid rounds to a or b and the loop
        # would not end); the mid-equals-an-end test is a backstop of the same kind
        while abs(b - a) > max(1e-12, 4 * np.finfo(float).eps * abs(b)):
            mid = (a + b) / 2
            if mid in (a, b):
                break
            a, b = (mid, b) if ok(mid) else (a, mid)
        return a

    return edge(-1.0), edge(1.0)


@dataclass
class _Designs:
    plant: Any
    model: Any
    lp: Any  # fts's LP design (PidDesign)
    eq20: Any  # the paper's controller artefact
    sweep: dict[str, dict[float, dict[str, float]]]  # controller -> h -> config -> error
    reports: dict[str, Any]  # controller -> report at the default hysteresis


def _designs() -> _Designs:
    from ...systems import plant_model
    from ...tuning.pid import tune_pid
    from ...verify.common import VerifyOptions
    from ...verify.requirements import Requirements
    from ...verify.run import check

    plant = eq19_plant()
    # the paper's LP (Eqs. 10-11) on the paper's continuous loop with its DOB and feedforward
    # cut-offs (Sec. IV-B): not the refinement (the default method), not the sampled-loop
    # design (the default loop), not the DOB cut-off fts would choose (800 Hz breaks the
    # margins at the plant input, which tune refuses unless accepted knowingly)
    lp = tune_pid(plant, method="lp", loop="continuous", dob_cutoff_hz=800.0, ff_cutoff_hz=2000.0,
                  accept_dob_margins=True)
    eq20 = eq20_controller(plant, lp.artefact)
    sweep: dict[str, dict[float, dict[str, float]]] = {"eq20": {}, "lp": {}}
    reports = {}
    for name, c in (("eq20", eq20), ("lp", lp.artefact)):
        for h in HYSTERESIS_GRID:
            rep = check(plant, c, Requirements(), VerifyOptions(hysteresis=h)).artefact
            tr = rep.metrics.tracking
            sweep[name][h] = {k: float(tr[k]["sine"].max_abs_error_m or 0.0) for k in CONFIGS}
            if h == DEFAULT_HYSTERESIS:
                reports[name] = rep
    return _Designs(plant, plant_model(plant), lp, eq20, sweep, reports)


def _in_band(e: dict[str, float]) -> bool:
    ordered = e["pid"] > e["pid+ff"] > e["pid+ff+dob"]
    return ordered and all(1 / BAND <= e[k] / FIG7[k] <= BAND for k in CONFIGS)


def band_range(sweep: dict[float, dict[str, float]]) -> tuple[float, float] | None:
    """Smallest and largest strength of the grid at which all three errors are ordered and
    within the band around Fig. 7 (None when none is).

    "Ordered" is PID > PID+FF > PID+FF+DOB; "within the band" is each error within a factor
    :data:`BAND` (1.6) of Fig. 7's. Strengths between the two returned need not all qualify.

    Parameters
    ----------
    sweep : dict of float to dict of str to float
        Bouc-Wen strength -> configuration (``"pid"``, ``"pid+ff"``, ``"pid+ff+dob"``) -> the
        simulated maximum tracking error (m), for one controller.

    Returns
    -------
    tuple of (float, float) or None
        (smallest, largest) qualifying strength, or ``None`` when no strength qualifies.
    """
    ok = [h for h, e in sweep.items() if _in_band(e)]
    return (min(ok), max(ok)) if ok else None


def _errs(e: dict[str, float]) -> str:
    return f"{e['pid'] * 1e6:.2f} / {e['pid+ff'] * 1e6:.2f} / {e['pid+ff+dob'] * 1e6:.3f} µm"


def _lp_rows(d: _Designs) -> list[Row]:
    from ...lti import frequency_grid, loop_margins
    from ...systems import feedback_model

    c = d.lp.artefact
    assert c.pid is not None and c.predicted is not None
    pr = c.predicted
    kp, ki, kd, _ = eq20_gains()
    c20 = feedback_model(d.eq20)
    grid = frequency_grid(1, 1e5, 4000, [d.model])
    m20 = loop_margins(lambda x: c20.response(x) * d.model.response(x), grid)
    return [
        Row("Eq. 20 in Eq. 9's form: ρ1, ρ2, ρ3", "−0.25 V/µm, 2968 V/(µm·s), 1.06e-5 V·s/µm",
            f"{g(kp * 1e-6)}, {ki * 1e-6:.0f}, {g(kd * 1e-6)}", "reproduced",
            "expanding the printed Eq. 20 (Ω = 5e4 rad/s)", T_REP),
        Row("LP PID (Eqs. 10–11) on Eq. 19: ρ1, ρ2, ρ3", "Eq. 20: −0.25, 2968, 1.06e-5",
            f"{g(c.pid.kp * 1e-6, 3)}, {c.pid.ki * 1e-6:.0f} ({pct(c.pid.ki, ki)}), "
            f"{g(c.pid.kd * 1e-6)}", "does not reproduce",
            f"the paper's Eq. 20 crosses at {m20.crossover_hz:.0f} Hz on Eq. 19 (below), under "
            "the 500 Hz that the constraint l2 enforces as fts reads the geometry (docs/tune.md), "
            "so it is not a solution of the LP as stated; fts's optimum meets every spec (next "
            "row). The paper does not give its frequency grid or solver settings",
            T_PID + ", " + T_REP),
        Row("GM / PM / crossover of fts's LP design", "specs 1.5 / 50° / 500 Hz",
            f"{pr.gain_margin:.2f} ({pr.gain_margin_db:.1f} dB) / {pr.phase_margin_deg:.2f}° / "
            f"{pr.crossover_hz:.1f} Hz", "reproduced",
            "the LP of Eqs. 10–11 with the paper's specs is feasible and its solution meets "
            "them (re-verified with python-control)", T_PID),
        Row("Eq. 20 on Eq. 19: GM / PM / crossover", "specs 1.5 / 50° / 500 Hz",
            f"{m20.gain_margin:.2f} / {m20.phase_margin_deg:.1f}° / {m20.crossover_hz:.0f} Hz",
            "does not reproduce", f"GM and PM are met; the crossover is "
            f"{pct(m20.crossover_hz, 500.0)} from the 500 Hz spec", T_REP),
    ]


def _tracking_rows(d: _Designs) -> list[Row]:
    from ...systems import feedback_model
    from ...tuning.feedforward import design_feedforward

    pm = d.model.without_delay()
    qc = design_feedforward(pm, d.lp.artefact.specs.ff_cutoff_hz).qc
    e20 = sine_errors(feedback_model(d.eq20), d.model, qc, 100.0, 5e-6)
    elp = sine_errors(feedback_model(d.lp.artefact), d.model, qc, 100.0, 5e-6)
    h = DEFAULT_HYSTERESIS
    s20, slp = d.sweep["eq20"][h], d.sweep["lp"][h]
    r20, rlp = band_range(d.sweep["eq20"]), band_range(d.sweep["lp"])

    def rng(r: tuple[float, float] | None) -> str:
        return f"{r[0]:g} to {r[1]:g}" if r else "no strength"

    fitted = (f"the Bouc–Wen strength ({100 * h:.0f} %, fts verify's default) is the one "
              f"parameter chosen to match Fig. 7, whose hysteresis the paper does not quantify; "
              f"on the grid below every strength from {rng(r20)} (Eq. 20) and {rng(rlp)} (fts's "
              f"LP) keeps all three ordered and within ×{BAND:g}")
    lin = "linear, continuous, steady state; 100 Hz, 5 µm sine"
    return [
        Row(f"tracking with the paper's Eq. 20, {lin}: PID / PID+FC", "±0.85 / ±0.35 µm "
            "(measured)", f"{e20[0] * 1e6:.3f} / {e20[1] * 1e6:.3f} µm", "does not reproduce",
            f"the paper's controller on the paper's model already gives "
            f"{pct(e20[0], FIG7['pid'], 0)} on the measured PID error (in the sweep below "
            "hysteresis only adds to it); the model has no hysteresis, which is what limits "
            "PID+FC", T_REP),
        Row(f"tracking with fts's LP controller, {lin}: PID / PID+FC", "±0.85 / ±0.35 µm "
            "(measured)", f"{elp[0] * 1e6:.3f} / {elp[1] * 1e6:.3f} µm", "does not reproduce",
            f"fts's controller, not the paper's: its PID error is closer to 0.85 µm because its "
            f"ρ2 is larger than Eq. 20's, not because it reproduces the paper (Eq. 20: "
            f"{e20[0] * 1e6:.3f} µm)", T_REP),
        Row(f"Fig. 7, Eq. 20 + DOB (800 Hz) + FC (2 kHz), {100 * h:.0f} % Bouc–Wen, sampled at "
            "50 kHz: PID / PID+FC / PID+FC+DOB", "±0.85 / 0.35 / 0.18 µm", _errs(s20),
            "calibrated", fitted + f"; PID is {pct(s20['pid'], FIG7['pid'], 0)}", T_REP_SLOW),
        Row("Fig. 7, fts's LP design, same conditions", "±0.85 / 0.35 / 0.18 µm", _errs(slp),
            "calibrated", fitted + f"; PID is {pct(slp['pid'], FIG7['pid'], 0)}",
            "`tests/verify/test_verify.py`"),
    ]


def _loop_rows(d: _Designs) -> list[Row]:
    rep = d.reports["eq20"]
    cl = rep.metrics.closed_loop
    bw = {k: cl[k].bandwidth_hz for k in CONFIGS}
    dob = rep.metrics.dob_loop
    assert dob is not None and None not in bw.values()
    return [
        Row("closed-loop −3 dB bandwidth, Eq. 20: PID / PID+FC / PID+FC+DOB",
            "1730 Hz (measured, PID+FC+DOB)",
            " / ".join(f"{bw[k]:.0f}" for k in CONFIGS) + " Hz", "does not reproduce",
            f"on the nominal model the DOB leaves r → y unchanged (PID+FC and PID+FC+DOB "
            f"differ by {100 * abs(bw['pid+ff+dob'] / bw['pid+ff'] - 1):.2f} % on the 50 kHz "
            "sampled loop, where the discrete Q/P_m meets the ZOH plant), so the model "
            f"gives the PID+FC value, {pct(bw['pid+ff+dob'], 1730.0, 0)} on the measurement: "
            "the measured 1730 Hz comes from what Eq. 19 does not model", T_REP_SLOW),
        Row("Proposition 1: Eq. 20 with the DOB at 800 Hz", "robustly internally stable",
            f"{'stable' if dob.closed_loop_stable else 'unstable'}; loop at the plant input "
            f"GM {dob.gain_margin:.2f}, PM {dob.phase_margin_deg:.1f}°", "reproduced",
            "Proposition 1 guarantees stability, not margins: the DOB costs robustness",
            T_REP_SLOW),
    ]


def _closed_form_rows(d: _Designs) -> list[Row]:
    from ...lti import Tf, bandwidth_hz, butterworth, frequency_grid, poly_mul

    dob = d.eq20.dob
    assert dob is not None
    fc = dob.cutoff_hz
    wq = 2 * math.pi * fc
    q = butterworth(dob.order, wq)
    q_db = 20 * math.log10(abs(complex(q.response(np.array([wq]))[0])))
    tau = 2 * math.pi / wq  # Eq. 12 as printed
    printed = Tf(np.array([1.0]), poly_mul([tau, 1.0], [tau**2, tau, 1.0]))
    grid = frequency_grid(1, 1e5, 4000, [])
    bw_printed = bandwidth_hz(lambda w: printed.response(w), grid)
    unit = butterworth(dob.order, 1.0)
    lo, hi = hurwitz_interval(unit.den, unit.num)
    return [
        Row("Eq. 12 τ", "τ = 2π/ω", f"τ = 1/ω: fts's Q for {fc:.0f} Hz has a gain of "
            f"{g(q_db, 3)} dB there; with τ = 2π/ω the −3 dB point would be {bw_printed:.0f} Hz",
            "does not reproduce", "a typo in the paper: a Butterworth with cut-off ω has "
            "τ = 1/ω", T_REP),
        Row("Eq. 18, P_f Hurwitz", "for R_d ∈ (−1, 1)",
            f"exactly for R_d ∈ ({g(lo, 4)}, {g(hi, 4)})", "reproduced",
            "the paper's claim holds; the exact range (bisection on P_f = D_q(s, 1) + R_d "
            "N_q(s, 1) from fts's Butterworth) is wider", T_REP),
    ]


def _sweep_text(d: _Designs) -> str:
    lines = ["| Bouc–Wen strength | Eq. 20: PID / PID+FC / PID+FC+DOB (µm) | ordered, within "
             f"×{BAND:g} | fts's LP: PID / PID+FC / PID+FC+DOB (µm) | ordered, within ×{BAND:g} |",
             "|---|---|---|---|---|"]
    for h in HYSTERESIS_GRID:
        a, b = d.sweep["eq20"][h], d.sweep["lp"][h]
        lines.append(f"| {h:g} | {_errs(a)[:-3]} | {'yes' if _in_band(a) else 'no'} | "
                     f"{_errs(b)[:-3]} | {'yes' if _in_band(b) else 'no'} |")
    return ("""### Fig. 7 against the hysteresis strength (the calibrated parameter)

Paper (Fig. 7, measured): ±0.85 / 0.35 / 0.18 µm. Sampled at 50 kHz with the controllers'
discrete blocks (`fts_tool.verify.run.check`, 100 Hz 5 µm sine); the strength is the
Bouc–Wen model's share of the span on the actuator input. The paper gives no hysteresis data, so
the strength is fitted, not predicted: the band of `tests/verify/test_verify.py` holds for a
range of strengths.

""" + "\n".join(lines) + "\n")


def control_sections() -> list[Section]:
    """The control section and the Fig. 7 sweep.

    Tunes fts's LP PID on the Eq. 19 plant (the paper's continuous loop, DOB at 800 Hz,
    feedforward at 2 kHz), builds the Eq. 20 controller with the same blocks, and simulates
    both (``fts_tool.verify.run.check``) at every strength of :data:`HYSTERESIS_GRID`: this
    takes most of the table's time.

    Returns
    -------
    list of Section
        One section, "FTS paper — control (Sec. III-B, IV-B)": the LP and Eq. 20 rows, the
        tracking rows, the bandwidth and Proposition 1 rows and the Eq. 12 and 18 closed-form
        rows, with the hysteresis sweep table as its ``after`` text.
    """
    d = _designs()
    rows = _lp_rows(d) + _tracking_rows(d) + _loop_rows(d) + _closed_form_rows(d)
    return [Section("FTS paper — control (Sec. III-B, IV-B)", rows, after=_sweep_text(d))]
