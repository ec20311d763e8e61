"""Issue 16: tune never returns a design that breaks its specs; refinement, structures,
several plants, the sampled loop.

Every design is re-checked here by code that shares nothing with fts's margins: the loop's
frequency response from python-control (times e^{-jw tau} for a delay), crossings found by
sign changes on a dense grid, stability from python-control's closed-loop poles (a 12th-order
Pade for a delay) or, for a sampled loop, from python-control's discrete closed loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import pytest
from scipy.optimize import brentq

from fts_tool.artefacts import Controller, Plant, parse_artefact
from fts_tool.errors import InfeasibleError, InputError
from fts_tool.lti import Tf
from fts_tool.tuning.pid import tune_pid
from fts_tool.tuning.structures import Structure, notch

# the specs are met to 1e-6 relative (design.ROUNDING); nothing more is tolerated
TOL = 1e-6


def _plant(num, den, delay=0.0, frf=None) -> Plant:
    data: dict = {"schema": "fts.plant/2", "units": {"input": "V", "output": "m"},
                  "model": {"num": [float(x) for x in num], "den": [float(x) for x in den],
                            "delay_s": delay}}
    if frf is not None:
        f, h = frf
        data["frf"] = {"freq_hz": list(map(float, f)), "re": list(map(float, h.real)),
                       "im": list(map(float, h.imag))}
    return parse_artefact(data, "plant")


def _eq19(delay=0.0) -> tuple[np.ndarray, np.ndarray, float]:
    w0, k, tau = 2 * np.pi * 3215, 1.1013e-6, 1.5e-4
    return (np.array([k * w0**2]), np.polymul([tau, 1], [1, 2 * 0.008 * w0, w0**2]), delay)


def _mode(f, zeta, k=1.0):
    w = 2 * np.pi * f
    return np.array([k * w * w]), np.array([1.0, 2 * zeta * w, w * w])


@dataclass
class Check:
    """Independently computed margins of one loop."""

    min_pm_deg: float
    worst_gm: float  # |log|L|| smallest over the phase crossings, as a gain (inf: none)
    lowest_crossover_hz: float
    ms: float
    stable: bool


def _crossings(w, loop, fn):
    """Gain crossovers (bisected on the exact loop ``fn``), their |phase margin|, and the
    gains at the phase crossings."""
    mag = np.abs(loop)
    i = np.flatnonzero(np.diff(np.sign(mag - 1)))
    lo, hi = w[i].copy(), w[i + 1].copy()
    for _ in range(50):
        mid = np.sqrt(lo * hi)
        above = np.abs(fn(mid)) > 1
        same = above == (mag[i] > 1)
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    wc = np.sqrt(lo * hi)
    pm = np.degrees(np.abs(np.angle(-fn(wc)))) if wc.size else np.array([])
    j = np.flatnonzero((np.diff(np.sign(loop.imag)) != 0) & (loop.real[:-1] < 0))
    gms = 1 / np.abs(loop[j])
    return wc, pm, gms


def _check_continuous(c: Controller, num, den, delay, w) -> Check:
    C = control.tf(c.feedback.num, c.feedback.den)
    P = control.tf(num, den)
    def fn(x):
        return np.asarray((C * P)(1j * np.atleast_1d(x))).ravel() * np.exp(-1j * x * delay)

    loop = fn(w)
    wc, pm, gms = _crossings(w, loop, fn)
    if delay:
        pn, pd = control.pade(delay, 12)
        P = P * control.tf(pn, pd)
    poles = control.poles(control.feedback(control.minreal(C * P, verbose=False), 1))
    return Check(float(np.min(pm)) if pm.size else np.inf,
                 float(np.exp(np.min(np.abs(np.log(gms))))) if gms.size else np.inf,
                 float(wc[0] / (2 * np.pi)) if wc.size else np.nan,
                 float(np.max(np.abs(1 / (1 + loop)))), bool(np.all(np.real(poles) < 0)))


def _check_sampled(c: Controller, num, den, m: int) -> Check:
    """The loop that runs: ZOH plant (c2d), the exported feedback block, m samples of delay."""
    d = c.discrete
    T = 1 / d.sample_rate_hz
    b = d.blocks["feedback"]
    loop_sys = (control.tf(b.num, b.den, T) * control.c2d(control.tf(num, den), T, "zoh")
                * control.tf([1.0], [1.0] + [0.0] * m, T))
    w = 2 * np.pi * np.geomspace(1.0, 0.9999 * d.sample_rate_hz / 2, 400_000)

    def fn(x):
        return np.asarray(loop_sys(np.exp(1j * np.atleast_1d(x) * T))).ravel()

    loop = fn(w)
    wc, pm, gms = _crossings(w, loop, fn)
    poles = control.poles(control.feedback(control.minreal(loop_sys, verbose=False), 1))
    return Check(float(np.min(pm)), float(np.exp(np.min(np.abs(np.log(gms))))),
                 float(wc[0] / (2 * np.pi)), float(np.max(np.abs(1 / (1 + loop)))),
                 bool(np.all(np.abs(poles) < 1)))


def _meets(chk: Check, gm: float, pm: float, fc: float, ms: float | None = None) -> None:
    assert chk.stable
    assert chk.min_pm_deg >= pm * (1 - TOL)
    assert chk.worst_gm >= gm * (1 - TOL) * (1 - 1e-4)
    assert chk.lowest_crossover_hz >= fc * (1 - 1e-4)
    if ms is not None:
        assert chk.ms <= ms * (1 + 1e-3)


NO_BLOCKS = {"dob_cutoff_hz": None, "ff_cutoff_hz": None}


@pytest.mark.parametrize("method", ["lp", pytest.param("refine", marks=pytest.mark.slow)])
def test_mode_above_a_low_crossover(method):
    """A 100 Hz mode with the crossover asked below it (60 Hz): the old LP returned PM -72 deg
    with exit 0. Either the design meets the specs (re-checked) or tune refuses it."""
    num, den = _mode(100, 0.02, 1e-6)
    d = tune_pid(_plant(num, den), crossover_hz=60, loop="continuous", method=method,
                 **NO_BLOCKS)
    w = 2 * np.pi * np.geomspace(0.1, 1e5, 200_000)
    _meets(_check_continuous(d.artefact, num, den, 0.0, w), 1.5, 50, 60)


@pytest.mark.parametrize("fc_hz", [0.004, 0.01, 0.02])
def test_fopdt_meets_or_refuses(fc_hz):
    """2 e^{-2s}/(10s+1), GM 2 / PM 60 deg (the old LP: GM 1.98 < 2 with exit 0, and 'Nyquist
    count is not an integer' on 15 of 25 crossovers)."""
    num, den, delay = [2.0], [10.0, 1.0], 2.0
    try:
        d = tune_pid(_plant(num, den, delay), gain_margin=2, phase_margin_deg=60,
                     crossover_hz=fc_hz, derivative_pole_rad_s=10, loop="continuous",
                     method="lp", **NO_BLOCKS)
    except InfeasibleError as err:
        assert "crossover" in str(err) or "margin" in str(err)
        return
    w = 2 * np.pi * np.geomspace(fc_hz / 100, 50, 200_000)
    _meets(_check_continuous(d.artefact, num, den, delay, w), 2, 60, fc_hz)


def test_frf_of_150_lines_is_checked_between_its_lines():
    """Eq. 19 as a 150-line FRF (its resonance falls between lines) with its model: the design
    meets the specs on the true plant too (the old LP: PM 43 deg < 50 with exit 0)."""
    num, den, _ = _eq19()
    f = np.geomspace(10, 20e3, 150)
    h = Tf(num, den).response_hz(f)
    d = tune_pid(_plant(num, den, frf=(f, h)), use_frf=True, loop="continuous", **NO_BLOCKS)
    w = 2 * np.pi * np.geomspace(1, 2e5, 300_000)
    _meets(_check_continuous(d.artefact, num, den, 0.0, w), 1.5, 50, 500)
    labels = [p.plant for p in d.artefact.design.plants]
    assert labels == ["plant 1", "plant 1 (model)"]


def test_frf_without_model_refused_when_a_resonance_falls_between_lines():
    """Eq. 19's 3215 Hz mode (zeta 0.008, a 51 Hz half-power band) between lines 166 Hz
    apart, where the designed loop's gain is about 3: how high the mode peaks between them
    is not measured, so no loop is certified on the FRF (issue 24: a design had left with
    PM 34.7 deg on the true plant)."""
    num, den, _ = _eq19()
    f = np.geomspace(10, 20e3, 150)
    h = Tf(num, den).response_hz(f)
    p = parse_artefact({"schema": "fts.plant/2", "frf": {
        "freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}}, "plant")
    with pytest.raises(InfeasibleError, match="narrower than the line spacing.*loop's gain"):
        tune_pid(p, use_frf=True, loop="continuous", method="lp", **NO_BLOCKS)


def test_integrating_plant():
    """1/(s (s/100 + 1)): refused before; now designed (the Nyquist count indents around the
    double integrator of the loop)."""
    num, den = [1.0], [1 / 100, 1.0, 0.0]
    d = tune_pid(_plant(num, den), crossover_hz=5, loop="continuous", method="lp", **NO_BLOCKS)
    w = 2 * np.pi * np.geomspace(1e-3, 1e5, 200_000)
    _meets(_check_continuous(d.artefact, num, den, 0.0, w), 1.5, 50, 5)


def test_frf_only_plant_with_an_integrator():
    num, den = [1.0], [1 / 100, 1.0, 0.0]
    f = np.geomspace(0.01, 1e4, 3000)
    h = Tf(num, den).response_hz(f)
    p = parse_artefact({"schema": "fts.plant/2", "frf": {
        "freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}}, "plant")
    d = tune_pid(p, crossover_hz=5, use_frf=True, open_loop_integrators=1,
                 loop="continuous", method="lp", **NO_BLOCKS)
    w = 2 * np.pi * np.geomspace(1e-3, 1e5, 200_000)
    _meets(_check_continuous(d.artefact, num, den, 0.0, w), 1.5, 50, 5)


def test_refined_beats_the_lp_and_keeps_the_sensitivity_bound():
    num, den, _ = _eq19()
    d = tune_pid(_plant(num, den), loop="continuous", **NO_BLOCKS)
    lp, refined = d.artefact.design.stages
    assert lp.method == "lp" and refined.method == "refine"
    assert refined.integral_gain > 1.5 * lp.integral_gain
    bound = d.artefact.design.max_sensitivity
    assert bound == pytest.approx(2.0)  # the LP's Ms is 1.69: the default is 2
    w = 2 * np.pi * np.geomspace(1, 2e5, 300_000)
    _meets(_check_continuous(d.artefact, num, den, 0.0, w), 1.5, 50, 500, ms=bound)


def test_eq19_sampled_at_20khz_with_a_sample_of_computation_delay():
    """The loop that runs (ZOH, 20 kHz, one sample late) meets GM 1.5 / PM 50 / 500 Hz,
    re-checked with python-control's c2d and the exported discrete block."""
    num, den, _ = _eq19()
    d = tune_pid(_plant(num, den), sample_rate_hz=20e3, computation_delay_samples=1,
                 **NO_BLOCKS)
    c = d.artefact
    assert c.design.loop == "sampled" and c.specs.computation_delay_samples == 1
    _meets(_check_sampled(c, num, den, 1), 1.5, 50, 500, ms=c.design.max_sensitivity)


def test_a_continuous_design_breaks_the_sampled_loop():
    """Why the sampled loop is the default: the paper's continuous LP design, run at 20 kHz
    one sample late, loses most of its phase margin (independent check)."""
    num, den, _ = _eq19()
    c = tune_pid(_plant(num, den), sample_rate_hz=20e3, loop="continuous", method="lp",
                 **NO_BLOCKS).artefact
    chk = _check_sampled(c, num, den, 1)
    assert chk.min_pm_deg < 30 or chk.worst_gm < 1.5


def test_zoh_discretised_controller_is_designed_for():
    num, den, _ = _eq19()
    d = tune_pid(_plant(num, den), sample_rate_hz=20e3, discretization="zoh", method="lp",
                 **NO_BLOCKS)
    assert any("ZOH" in w for w in d.artefact.warnings)
    _meets(_check_sampled(d.artefact, num, den, 0), 1.5, 50, 500)


def test_sample_rate_too_low_is_refused_with_the_reason():
    num, den, _ = _eq19()
    with pytest.raises(InfeasibleError, match="deg of phase at 1100 Hz"):
        tune_pid(_plant(num, den), sample_rate_hz=1100, method="lp", **NO_BLOCKS)
    d = tune_pid(_plant(num, den), sample_rate_hz=1100, crossover_hz=50, method="lp",
                 **NO_BLOCKS)
    assert any("above the loop's Nyquist frequency" in w for w in d.artefact.warnings)


@pytest.mark.slow
def test_several_plants_one_controller():
    """Eq. 19 with its gain and resonance +-15 %: one controller meets the specs on all."""
    plants, models = [], []
    for g, fr in ((1.0, 1.0), (1.15, 0.85), (0.85, 1.15)):
        w0, k, tau = 2 * np.pi * 3215 * fr, 1.1013e-6 * g, 1.5e-4
        num, den = np.array([k * w0**2]), np.polymul([tau, 1], [1, 2 * 0.008 * w0, w0**2])
        plants.append(_plant(num, den))
        models.append((num, den))
    d = tune_pid(plants, loop="continuous", plant_labels=["nominal", "heavy", "light"],
                 **NO_BLOCKS)
    assert [p.plant for p in d.artefact.design.plants] == ["nominal", "heavy", "light"]
    w = 2 * np.pi * np.geomspace(1, 2e5, 300_000)
    for num, den in models:
        _meets(_check_continuous(d.artefact, num, den, 0.0, w), 1.5, 50, 500)


def test_per_plant_specs_count_must_match():
    num, den, _ = _eq19()
    with pytest.raises(InputError, match="one per plant"):
        tune_pid([_plant(num, den)] * 2, crossover_hz=[500, 400, 300], **NO_BLOCKS)


EPFL_PLANTS = [([4.0], [10.0, 1.0], 3.0), ([1.0], [1.0, 14.0, 7.5], 5.0),
               ([2.0], [20.0, 1.0], 1.0)]
EPFL_K = control.tf(13.9441 * np.polymul([1, 0.1735], [1, 0.5121]), [1.0, 20.0, 0.0])
# kp + ki/s + kd s/(0.05 s + 1) over s(s + 20): the published K's coefficients, solved by hand
EPFL_GAINS = np.array([(13.9441 * 0.6856 - 13.9441 * 0.08885 / 20) / 20,
                       13.9441 * 0.1735 * 0.5121 / 20,
                       (13.9441 - (13.9441 * 0.6856 - 13.9441 * 0.08885 / 20) / 20) / 20])


def _epfl_loop(num, den, delay):
    p = control.tf(num, den)
    return lambda w: (np.asarray((EPFL_K * p)(1j * np.atleast_1d(w))).ravel()
                      * np.exp(-1j * np.atleast_1d(w) * delay))


@pytest.mark.slow
def test_published_multimodel_example_misses_its_crossovers():
    """The EPFL toolbox's multimodel example (G1 = 4e^-3s/(10s+1), G2 = e^-5s/(s^2+14s+7.5),
    G3 = 2e^-s/(20s+1); specs 3 / 60 deg / 0.2, 0.01, 0.07 rad/s): the published
    K = 13.9441 (s+0.1735)(s+0.5121)/(s(s+20)) crosses below two of its specs (independent
    check), and no PID of that structure meets them all: tune refuses, naming the crossover
    (docs/tune.md)."""
    wcs = [0.2, 0.01, 0.07]
    crossings = []
    for (num, den, delay), wc in zip(EPFL_PLANTS, wcs, strict=True):
        w = np.geomspace(wc / 100, 10, 100_000)
        crossings.append(w[np.flatnonzero(np.abs(_epfl_loop(num, den, delay)(w)) < 1)[0]])
    assert crossings[0] < 0.2 and crossings[1] < 0.01 and crossings[2] > 0.07
    assert crossings[0] == pytest.approx(0.1833, rel=2e-3)
    assert crossings[1] == pytest.approx(0.00827, rel=2e-3)
    plants = [_plant(n, d, t) for n, d, t in EPFL_PLANTS]
    with pytest.raises(InfeasibleError, match="crossover"):
        tune_pid(plants, gain_margin=3, phase_margin_deg=60,
                 crossover_hz=[w / (2 * np.pi) for w in wcs], derivative_pole_rad_s=20,
                 loop="continuous", method="lp", **NO_BLOCKS)


def test_published_multimodel_gains_are_eq11_at_their_own_l2_crossings():
    """The published K is Eq. 11's LP optimum, every plant held to the frequency where K's own
    Nyquist curve crosses l2 (the tangent at -(135 - 60/2) deg = -105 deg; Sec. III-B): there
    ``method="lp"`` (l2 on both sides of each plant's crossover, as the toolbox poses it) gives
    the published gains within 1 % (the issue asks 5 %). The l2 crossings are computed here
    from the published K alone."""
    tangent = np.exp(-1j * np.radians(135 - 60 / 2))
    own = []
    for num, den, delay in EPFL_PLANTS:
        loop = _epfl_loop(num, den, delay)
        def beyond(w, loop=loop):
            return (np.conj(tangent) * loop(w)).real - 1
        w = np.geomspace(1e-4, 10, 20_000)
        k = np.flatnonzero(np.diff(np.sign(beyond(w))))[0]
        own.append(brentq(lambda x: float(beyond(x)[0]), w[k], w[k + 1], xtol=1e-14))
    # the published design sits 10 % and 20 % below, 6 % above the stated 0.2, 0.01, 0.07
    np.testing.assert_allclose(own, [0.1798, 0.00797, 0.0739], rtol=2e-3)
    plants = [_plant(n, d, t) for n, d, t in EPFL_PLANTS]
    d = tune_pid(plants, gain_margin=3, phase_margin_deg=60,
                 crossover_hz=[w / (2 * np.pi) for w in own], derivative_pole_rad_s=20,
                 loop="continuous", method="lp", **NO_BLOCKS).artefact
    gains = np.array([d.pid.kp, d.pid.ki, d.pid.kd])
    np.testing.assert_allclose(gains, [0.4749, 0.06195, 0.6735], rtol=1e-2)
    np.testing.assert_allclose(EPFL_GAINS, [0.4749, 0.06195, 0.6735], rtol=2e-4)
    # the full Eq. 11 was feasible: nothing was dropped (the delays of 1-5 s, 50000+ samples
    # at the default 50 kHz, are too long for the exported loop's sampled check: said so)
    assert all("not checked on the sampled loop" in w for w in d.warnings)
    # the true crossovers it reports are those of its own loops (independent check)
    for (num, den, delay), lc in zip(EPFL_PLANTS, d.design.stages[0].loops, strict=True):
        w = 2 * np.pi * np.geomspace(1e-5, 10, 200_000)
        chk = _check_continuous(d, num, den, delay, w)
        assert lc.crossover_hz == pytest.approx(chk.lowest_crossover_hz, rel=1e-4)
        assert lc.gain_margin == pytest.approx(chk.worst_gm, rel=1e-3)
        _meets(chk, 3, 60, 0.0)


def test_paper_lp_on_plants_it_cannot_pin_bounds_the_crossover_from_below():
    """Three plants +-5 % in gain at one crossover spec: Eq. 11 in full would hold all three
    crossovers at 500 Hz, which no controller does; ``method="lp"`` then bounds the crossover
    from below only and says so in the artefact. Every loop meets the specs (re-checked)."""
    num, den, _ = _eq19()
    plants = [_plant(num * g, den) for g in (1.0, 1.05, 0.95)]
    d = tune_pid(plants, loop="continuous", method="lp", **NO_BLOCKS).artefact
    assert any("Eq. 11 in full" in w and "from below only" in w for w in d.warnings)
    w = 2 * np.pi * np.geomspace(1, 2e5, 300_000)
    for g in (1.0, 1.05, 0.95):
        _meets(_check_continuous(d, num * g, den, 0.0, w), 1.5, 50, 500)


@pytest.mark.slow
def test_notch_at_the_resonance_raises_the_crossover():
    """PID + a notch at Eq. 19's mode: the highest crossover meeting GM 1.5 / PM 50 deg is at
    least 1.5x that of the PID alone (objective crossover)."""
    num, den, _ = _eq19()
    p = _plant(num, den)
    pid = tune_pid(p, objective="crossover", loop="continuous", **NO_BLOCKS).artefact
    nt = tune_pid(p, objective="crossover", loop="continuous", auto_notch=True,
                  **NO_BLOCKS).artefact
    assert [f.placed for f in nt.structure.filters] == ["auto"]
    assert nt.structure.filters[0].frequency_hz == pytest.approx(3215, rel=1e-9)
    w = 2 * np.pi * np.geomspace(1, 2e5, 300_000)
    a = _check_continuous(pid, num, den, 0.0, w)
    b = _check_continuous(nt, num, den, 0.0, w)
    _meets(a, 1.5, 50, 500)
    _meets(b, 1.5, 50, 500)
    assert b.lowest_crossover_hz >= 1.5 * a.lowest_crossover_hz
    assert nt.pid is None and nt.structure.names == ["kp", "ki", "kd"]


def test_laguerre_basis_is_its_transfer_function_and_meets_specs():
    s = Structure("laguerre", order=3, laguerre_pole_rad_s=2 * np.pi * 800,
                  filters=(notch(3215.0, 0.01, 0.5),))
    rho = np.array([3e9, -2e4, 5e4, 1e4])
    x = 1j * 2 * np.pi * np.array([10.0, 300.0, 3000.0])
    np.testing.assert_allclose(s.tf(rho).at(x), s.basis(x) @ rho, rtol=1e-9)
    num, den, _ = _eq19()
    d = tune_pid(_plant(num, den), structure="laguerre", laguerre_order=3, loop="continuous",
                 method="lp", **NO_BLOCKS)
    assert d.artefact.structure.kind == "laguerre" and len(d.artefact.structure.names) == 4
    w = 2 * np.pi * np.geomspace(1, 2e5, 300_000)
    _meets(_check_continuous(d.artefact, num, den, 0.0, w), 1.5, 50, 500)


@pytest.mark.slow
def test_controller_gain_bound_holds():
    num, den, _ = _eq19()
    ku = 2.0e5  # V/m above 5 kHz
    d = tune_pid(_plant(num, den), loop="continuous", max_controller_gain=ku,
                 controller_gain_above_hz=5000, **NO_BLOCKS)
    c = control.tf(d.artefact.feedback.num, d.artefact.feedback.den)
    w = 2 * np.pi * np.geomspace(5000, 1e6, 20_000)
    assert np.max(np.abs(np.asarray(c(1j * w)).ravel())) <= ku * (1 + 1e-6)


def _input_loop_sampled(c: Controller, num, den) -> Check:
    """The loop broken at the plant input with the DOB (Fig. 3: u = C(r - y) - d_hat,
    d_hat = Q (P_m^-1 y - u)), so u = -(C + Q P_m^-1) / (1 - Q) P u: the exported blocks, the
    ZOH plant (c2d), python-control's arithmetic."""
    d = c.discrete
    T = 1 / d.sample_rate_hz
    blk = {k: control.tf(b.num, b.den, T) for k, b in d.blocks.items()}
    pd = control.c2d(control.tf(num, den), T, "zoh")
    one = control.tf([1.0], [1.0], T)

    def fn(x):
        z = np.exp(1j * np.atleast_1d(x) * T)
        k = (blk["feedback"](z) + blk["dob_q_inverse_plant"](z)) / (1 - blk["dob_q"](z))
        return np.asarray(k * pd(z)).ravel()

    w = 2 * np.pi * np.geomspace(1.0, 0.9999 * d.sample_rate_hz / 2, 200_000)
    loop = fn(w)
    wc, pm, gms = _crossings(w, loop, fn)
    # every block is stable, so the closed-loop poles are the zeros of (1 - Q) + (C + Q/P_m) P
    char = (one - blk["dob_q"]) + (blk["feedback"] + blk["dob_q_inverse_plant"]) * pd
    poles = np.roots(np.asarray(char.num[0][0]))
    return Check(float(np.min(pm)), float(np.exp(np.min(np.abs(np.log(gms))))),
                 float(wc[0] / (2 * np.pi)), float(np.max(np.abs(1 / (1 + loop)))),
                 bool(np.all(np.abs(poles) < 1)))


def test_default_dob_is_the_highest_cut_off_that_keeps_the_input_loop_margins():
    """Sec. IV-B's 800 Hz DOB costs the loop at the plant input half its phase margin on the
    sampled Eq. 19 loop; the default picks the highest cut-off that keeps GM 1.5 / PM 50 there:
    the independent check passes at it and fails 3 % above it."""
    num, den, _ = _eq19()
    plant = _plant(num, den)
    c = tune_pid(plant, method="lp").artefact  # the DOB rule is the same after the LP
    fc = c.dob.cutoff_hz
    assert 100 < fc < 800
    assert any("DOB cut-off" in n for n in c.design.notes)
    _meets(_input_loop_sampled(c, num, den), 1.5, 50.0, 0.0)
    above = tune_pid(plant, method="lp", dob_cutoff_hz=1.03 * fc,
                     accept_dob_margins=True).artefact
    assert any("plant input" in w for w in above.warnings)
    chk = _input_loop_sampled(above, num, den)
    assert chk.min_pm_deg < 50.0 or chk.worst_gm < 1.5
    with pytest.raises(InfeasibleError, match="plant input"):  # refused by default
        tune_pid(plant, method="lp", dob_cutoff_hz=1.03 * fc)


def test_default_dob_left_out_of_a_non_minimum_phase_plant():
    """The DOB inverts P_m (Proposition 1): with a right-half-plane zero the default designs no
    DOB and says so; an explicit cut-off is refused."""
    w = 2 * np.pi * 1000
    plant = _plant(np.polymul([-1 / (2 * np.pi * 5000), 1], [w * w]), [1, 2 * 0.3 * w, w * w])
    kw = {"crossover_hz": 100.0, "ff_cutoff_hz": None, "method": "lp"}  # the DOB step alone
    c = tune_pid(plant, **kw).artefact
    assert c.dob is None
    assert any("no DOB" in x for x in c.warnings)
    with pytest.raises(InputError, match="minimum phase"):
        tune_pid(plant, dob_cutoff_hz=200.0, **kw)


def test_plant_of_negative_gain_gets_the_negative_controller():
    """-P (a 1->1 FSM channel has a negative DC gain): the design on -P is the design on P
    with every gain negated, a note says so, and the sampled loop meets its specs (the
    independent check on -P); plants of both signs are refused."""
    num, den, _ = _eq19()
    pos = tune_pid(_plant(num, den), method="lp", **NO_BLOCKS).artefact
    neg = tune_pid(_plant(-num, den), method="lp", **NO_BLOCKS).artefact
    assert neg.structure.sign == -1 and pos.structure.sign == 1
    for a, b in ((neg.pid.kp, pos.pid.kp), (neg.pid.ki, pos.pid.ki), (neg.pid.kd, pos.pid.kd)):
        assert a == pytest.approx(-b, rel=1e-6)
    assert any("negative" in n for n in neg.design.notes)
    _meets(_check_sampled(neg, -num, den, 0), 1.5, 50, 500)
    with pytest.raises(InputError, match="one sign"):
        tune_pid([_plant(num, den), _plant(-num, den)], method="lp", **NO_BLOCKS)


@pytest.mark.slow
def test_fsm_11_measured_frf_pid_and_notches():
    """Issue 16 item 6: the measured CubeSpec FSM 1->1 FRF (100 mV), identified with the
    defaults (--model rational --order auto), tuned on the FRF with its model for the Nyquist
    count at GM 1.5 / PM 50: the highest crossover of PID + notches at the identified modes
    above it is at least 1.5x PID alone's, each design re-checked on the measured lines (C
    from python-control times the measured H)."""
    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.io import FrfTable

    from ..ident.test_identify import _fsm_frf

    f, h = _fsm_frf("100mV")
    keep = (f >= 5) & (f < 3000)
    f, h = f[keep], h[keep]
    plant = identify(FrfTable(f, h), IdentifyOptions(model="rational", order_auto=True)).artefact
    kw = dict(use_frf=True, loop="continuous", objective="crossover", crossover_hz=20.0,
              **NO_BLOCKS)
    pid = tune_pid(plant, **kw).artefact
    notched = tune_pid(plant, auto_notch=True, notch_width=0.2, **kw).artefact
    assert pid.structure.sign == -1  # the channel's DC gain is negative
    w = 2 * np.pi * f
    out = {}
    for name, c in (("pid", pid), ("notched", notched)):
        cc = control.tf(c.feedback.num, c.feedback.den)
        loop = np.asarray(cc(1j * w)).ravel() * h
        i = np.flatnonzero(np.diff(np.sign(np.abs(loop) - 1)))
        wc = w[i[0]] / (2 * np.pi)
        pm = np.degrees(np.min(np.abs(np.angle(-loop[i]))))
        out[name] = wc
        assert pm >= 50 - 1.0  # on the measured lines (coarse: 0.78 Hz spacing)
    assert len(notched.structure.filters) >= 2
    assert out["notched"] >= 1.5 * out["pid"], out


@pytest.mark.parametrize("gm", [2.0, 2.5])
def test_gain_margin_at_the_nyquist_frequency_is_held(gm):
    """A 40 kHz mode behind an 8 kHz pole, sampled at 50 kHz, crossover >= 2 kHz: the Tustin
    derivative's gain peaks at the Nyquist frequency, where the sampled loop is real and
    negative, so that crossing decides the gain margin. fts had printed "inf" and written
    GM 2.002 < 2.5 with exit 0 (fresh-plant trial). Independent check: L(z = -1) from
    python-control's ZOH of the plant and the exported block."""
    w0 = 2 * np.pi * 40_000
    num = [1e-7]
    den = np.polymul([1 / (2 * np.pi * 8000), 1], [1 / w0**2, 2 * 0.005 / w0, 1])
    d = tune_pid(_plant(num, den), crossover_hz=2000, gain_margin=gm, sample_rate_hz=50e3,
                 **NO_BLOCKS).artefact
    T = 1 / 50e3
    b = d.discrete.blocks["feedback"]
    loop = control.tf(b.num, b.den, T) * control.c2d(control.tf(num, den), T, "zoh")
    at_nyquist = complex(np.asarray(loop(-1.0)).ravel()[0])
    assert abs(at_nyquist.imag) < 1e-9 * abs(at_nyquist) and at_nyquist.real < 0
    edge_gm = 1 / abs(at_nyquist)
    assert edge_gm >= gm * (1 - 1e-6)  # the spec holds at the edge too
    w = 2 * np.pi * np.geomspace(1.0, 0.9999 * 25e3, 400_000)  # every crossing below it

    def fn(x):
        return np.asarray(loop(np.exp(1j * np.atleast_1d(x) * T))).ravel()

    _, _, gms = _crossings(w, fn(w), fn)
    below = float(np.exp(np.min(np.abs(np.log(gms))))) if gms.size else np.inf
    assert below >= gm * (1 - 1e-6)
    assert np.all(np.abs(control.poles(control.feedback(loop, 1))) < 1)
    # what fts reports is the worst of them, the edge included
    assert d.predicted.gain_margin == pytest.approx(min(edge_gm, below), rel=1e-4)


def _rhp_zero_plant():
    """A 1 kHz mode with a right-half-plane zero at 2 kHz (non-minimum phase)."""
    w0, z = 2 * np.pi * 1000, 2 * np.pi * 2000
    return _plant(np.array([-1e-6 * w0**2 / z, 1e-6 * w0**2]), np.array([1.0, 2 * 0.02 * w0,
                                                                         w0**2]))


def test_default_feedforward_is_not_designed_on_a_non_minimum_phase_plant():
    """F_c = Q_c/P_m inverts P_m: with a zero at +2 kHz it has a pole there. The default
    designs no feedforward and warns (it had written an unstable F_c with exit 0); an
    explicit cut-off is refused."""
    d = tune_pid(_rhp_zero_plant(), crossover_hz=100, dob_cutoff_hz=None).artefact
    assert d.feedforward is None and "feedforward" not in d.discrete.blocks
    assert any(w.startswith("no feedforward") and "Re >= 0" in w for w in d.warnings)
    with pytest.raises(InputError, match="feedforward would be unstable"):
        tune_pid(_rhp_zero_plant(), crossover_hz=100, dob_cutoff_hz=None, ff_cutoff_hz=500.0)


def test_default_feedforward_cut_off_follows_a_slow_sample_rate():
    """At 10 Hz the paper's 2 kHz Q_c cut-off is above Nyquist (it was refused over an option
    nobody set): the default is 0.2 of the rate, 2 Hz, and the F_c block is stable."""
    d = tune_pid(_plant([3.0], [20.0, 1.0], 10.0), crossover_hz=0.01, sample_rate_hz=10,
                 dob_cutoff_hz=None).artefact
    assert d.feedforward.cutoff_hz == pytest.approx(2.0)
    b = d.discrete.blocks["feedforward"]
    assert np.all(np.abs(np.roots(b.den)) < 1)
    c = tune_pid(_plant(*_eq19()[:2]), dob_cutoff_hz=None).artefact
    assert c.feedforward.cutoff_hz == 2000.0  # the paper's value at 50 kHz


def test_the_dob_keeps_the_margins_at_every_plants_input():
    """Three plants (modes at 2.6, 3.0 and 3.5 kHz): the DOB is designed on the first plant's
    P_m and runs with each, so its cut-off must keep the margins of the loop broken at every
    plant's input. Only the first had been checked: 47.4 and 49.1 deg on the others, which
    verify then failed (fresh-plant trial D5). Independent check of
    L_i = (C + Q/P_m) P_i / (1 - Q) from the artefact's blocks."""
    family = [(3000, 0.008, 1.0e-6), (2600, 0.004, 1.2e-6), (3500, 0.015, 0.85e-6)]
    plants = []
    for f0, zeta, g in family:
        w0 = 2 * np.pi * f0
        plants.append(([g], np.polymul([1.2e-4, 1], [1 / w0**2, 2 * zeta / w0, 1])))
    d = tune_pid([_plant(n, dn) for n, dn in plants], loop="continuous",
                 ff_cutoff_hz=None).artefact
    assert d.dob is not None
    c, q, qip = (control.tf(b.num, b.den) for b in (d.feedback, d.dob.q, d.dob.q_inverse_plant))
    w = 2 * np.pi * np.geomspace(1, 1e6, 400_000)
    for num, den in plants:
        p = control.tf(num, den)

        def fn(x, p=p):
            s = 1j * np.atleast_1d(x)
            cv, qv, iv, pv = (np.asarray(t(s)).ravel() for t in (c, q, qip, p))
            return (cv + iv) * pv / (1 - qv)

        _, pm, gms = _crossings(w, fn(w), fn)
        assert np.min(pm) >= 50 * (1 - 1e-4)
        assert np.exp(np.min(np.abs(np.log(gms)))) >= 1.5 * (1 - 1e-4)


def test_the_predicted_feedforward_bandwidth_is_that_of_the_loop_that_runs():
    """2e-6/(1e-3 s + 1) with 200 us of delay at 50 kHz: F_c = Q_c/P_m cannot invert the
    delay or the hold, so r -> y is (C P + F P)/(1 + C P), not Q_c-ideal. fts had printed
    2152 Hz for a loop whose feedforward bandwidth is 3.7 kHz (fresh-plant trial D9).
    Independent check from the exported discrete blocks and python-control's ZOH plant
    (the delay is exactly 10 samples)."""
    num, den, delay = [2e-6], [1e-3, 1.0], 200e-6
    d = tune_pid(_plant(num, den, delay), dob_cutoff_hz=None).artefact
    T = 1 / 50e3
    blocks = d.discrete.blocks
    c = control.tf(blocks["feedback"].num, blocks["feedback"].den, T)
    f = control.tf(blocks["feedforward"].num, blocks["feedforward"].den, T)
    p = control.c2d(control.tf(num, den), T, "zoh") * control.tf([1.0], [1.0] + [0.0] * 10, T)
    w = 2 * np.pi * np.geomspace(1, 24_999, 200_000)
    z = np.exp(1j * w * T)
    cv, fv, pv = (np.asarray(s(z)).ravel() for s in (c, f, p))
    t = (cv * pv + fv * pv) / (1 + cv * pv)
    level = abs(t[0]) * 10 ** (-3 / 20)
    bw = w[np.flatnonzero(np.abs(t) < level)[0]] / (2 * np.pi)
    assert d.predicted.bandwidth_with_ff_hz == pytest.approx(bw, rel=2e-3)
    assert bw > 3000  # far from the ideal-Q_c figure


def test_a_double_integrator_tunes_on_the_sampled_loop():
    """2/s^2 (a force-driven mass), crossover >= 50 Hz at 50 kHz: a conditionally stable
    loop (gain margin 1/0.655 downwards). An always-present LP row at the Nyquist frequency
    had made the solver return optimal_inaccurate (exit 2) here; the row is added only where
    the exact check breaks a spec there (fresh-plant re-run N1). Independent check on the
    ZOH plant and the exported block."""
    num, den = [2.0], [1.0, 0.0, 0.0]
    d = tune_pid(_plant(num, den), crossover_hz=50, **NO_BLOCKS).artefact
    chk = _check_sampled(d, num, den, 0)
    _meets(chk, 1.5, 50, 50)
