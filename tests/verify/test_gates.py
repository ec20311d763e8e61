"""Issue 15: default sanity gates and step metrics. Each loop is built so its behaviour has a
closed form (second-order closed loops, a first-order lag behind a ZOH), and the sampled
figures are compared with python-control's simulation of the same loop."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.verify import check
from fts_tool.verify.common import VerifyOptions
from fts_tool.verify.metrics import step_metrics
from fts_tool.verify.requirements import Requirements

from .independent import closed_loop_output, lifted_plant

FS = 200e3


def _plant(num, den):
    return parse_artefact({"schema": "fts.plant/1", "model": {"num": num, "den": den}},
                          "plant")


def _static_controller(k: float, fs: float = FS):
    block = {"num": [k], "den": [1.0], "sos": [[k, 0.0, 0.0, 1.0, 0.0, 0.0]]}
    return parse_artefact({"schema": "fts.controller/3", "feedback": {"num": [k], "den": [1.0]},
                           "discrete": {"sample_rate_hz": fs, "method": "tustin",
                                        "blocks": {"feedback": block}}}, "controller")


def _second_order(zeta: float, fn_hz: float):
    """P = wn^2/(s (s + 2 zeta wn)) with C = 1: T = wn^2/(s^2 + 2 zeta wn s + wn^2)."""
    wn = 2 * np.pi * fn_hz
    return _plant([wn**2], [1.0, 2 * zeta * wn, 0.0]), wn


def test_step_with_overshoot_fails_its_limit():
    """zeta = 0.4: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 25.38 % (closed form, within
    0.5 % for the loop sampled at 200 kHz); the sampled figure equals python-control's
    simulation of the same sampled loop; a 20 % limit fails, naming the check."""
    zeta, fn = 0.4, 100.0
    p, wn = _second_order(zeta, fn)
    c = _static_controller(1.0)
    amp = 5e-6
    opts = VerifyOptions(scenarios=("step",), amplitude=amp, hysteresis=0.0, duration_s=0.05)
    res = check(p, c, Requirements(overshoot_max_pct=20.0, settling_time_max_s=0.1), opts)
    rep = res.artefact
    st = rep.metrics.tracking["pid"]["step"].step
    closed_form = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert st.overshoot_pct == pytest.approx(closed_form, rel=5e-3)
    trace = res.traces["pid"]["step"]
    ref = closed_loop_output([1.0], [1.0], lifted_plant(p.model.num, p.model.den, 0.0, FS, 1),
                             0, trace.r)
    ref_st = step_metrics(trace.t, ref, amp, 2.0)
    assert st.overshoot_pct == pytest.approx(ref_st.overshoot_pct, rel=1e-6)
    assert st.settling_time_s == pytest.approx(ref_st.settling_time_s, abs=1.5 / FS)
    # 4/(zeta wn) is the envelope estimate of the 2 % settling time
    assert st.settling_time_s == pytest.approx(4 / (zeta * wn), rel=0.25)
    assert st.steady_state_error < 1e-3 * amp
    by = {ch.name: ch for ch in rep.checks}
    assert not by["overshoot_pct[pid/step]"].passed and not rep.passed
    assert by["settling_time_s[pid/step]"].passed
    assert [ch.name for ch in rep.failed()] == ["overshoot_pct[pid/step]"]


def test_step_metrics_closed_forms():
    """A first-order response 1 - e^{-t/tau}: rise 10-90 % = tau ln 9, 2 % settling
    tau ln 50, no overshoot; a response that never enters the band has no settling time."""
    tau = 1e-3
    t = np.linspace(0, 20 * tau, 200_001)
    st = step_metrics(t, 1 - np.exp(-t / tau), 1.0, 2.0)
    assert st.rise_time_s == pytest.approx(tau * math.log(9), rel=1e-6)
    assert st.settling_time_s == pytest.approx(tau * math.log(50), rel=1e-4)
    assert st.overshoot_pct == 0.0
    assert step_metrics(t, 0.5 * (1 - np.exp(-t / tau)), 1.0, 2.0).settling_time_s is None
    neg = step_metrics(t, -(1 - np.exp(-t / tau)), -1.0, 2.0)
    assert neg.rise_time_s == pytest.approx(st.rise_time_s)


def test_error_larger_than_the_span_fails_by_default():
    """zeta = 0.05 at 100 Hz, tracked at 100 Hz: |1 - T(j wn)| = |1 - 1/(2 j zeta)| = 10.05,
    so the error is 10 amplitudes = 5 spans. Stable, no saturation: only that gate fails."""
    p, _ = _second_order(0.05, 100.0)
    rep = check(p, _static_controller(1.0), Requirements(),
                VerifyOptions(hysteresis=0.0, duration_s=0.1)).artefact
    by = {ch.name: ch for ch in rep.checks}
    g = by["error_within_span[pid/sine]"]
    assert g.kind == "gate" and not g.passed and g.limit == 1e-5
    assert g.value == pytest.approx(10.05 * 5e-6, rel=0.05)
    assert [ch.name for ch in rep.failed()] == ["error_within_span[pid/sine]"]
    cont = rep.metrics.continuous["pid"]["sine"].max_abs_error_m
    assert cont == pytest.approx(abs(1 - 1 / 0.1j) * 5e-6, rel=1e-9)


def _lag(tau: float = 1 / (2 * np.pi * 5000)):
    return _plant([1.0], [tau, 1.0]), math.exp(-1 / (40e3 * tau))


def test_diverging_loop_is_stopped_and_named():
    """P = 1/(tau s + 1) behind a ZOH at 40 kHz: P_d = (1 - a)/(z - a); C = k puts the
    closed-loop pole at a - k (1 - a). k with pole -1.2: unstable, the simulation is stopped
    (no overflow, no metric) and the divergence gate fails."""
    p, a = _lag()
    k = (a + 1.2) / (1 - a)
    rep = check(p, _static_controller(k, 40e3), Requirements(),
                VerifyOptions(hysteresis=0.0, saturation=0.0)).artefact
    tr = rep.metrics.tracking["pid"]["sine"]
    assert tr.diverged and tr.max_abs_error_m is None
    failed = {ch.name for ch in rep.failed()}
    assert {"closed_loop_stable[pid]", "divergence[pid/sine]"} <= failed
    assert rep.metrics.loop.closed_loop_stable is False
    # the continuous design loop k/(tau s + 1 + k) is stable: its steady state is reported
    tau = p.model.den[0]
    t100 = k / (tau * 2j * np.pi * 100 + 1 + k)
    assert rep.metrics.continuous_loop.closed_loop_stable
    assert rep.metrics.continuous["pid"]["sine"].max_abs_error_m == pytest.approx(
        abs(1 - t100) * 5e-6, rel=1e-9)


def test_slowly_growing_error_fails_the_growth_gate():
    """Closed-loop pole at -1.002: the oscillation grows by 1.002^400 = 2.2 from one 100 Hz
    period to the next (400 samples at 40 kHz) and by 1.002^2000 = 54 over the record, well
    below the divergence limit; the growth gate fails."""
    p, a = _lag()
    k = (a + 1.002) / (1 - a)
    rep = check(p, _static_controller(k, 40e3), Requirements(),
                VerifyOptions(hysteresis=0.0, saturation=0.0)).artefact
    by = {ch.name: ch for ch in rep.checks}
    assert by["divergence[pid/sine]"].passed
    g = by["error_growth[pid/sine]"]
    # the error is the steady tracking error plus the growing oscillation: its ratio is
    # above the limit and below the oscillation's own growth per period
    assert not g.passed and 1.25 < g.value < 1.002**400


def test_saturation_fails_by_default(fts_design):
    plant, ctrl = fts_design
    rep = check(plant, ctrl, Requirements(), VerifyOptions(saturation=2.0)).artefact
    failed = {ch.name for ch in rep.failed()}
    assert "saturation[pid+ff+dob/sine]" in failed
    frac = rep.metrics.tracking["pid+ff+dob"]["sine"].saturated_fraction
    assert 0 < frac < 1


@pytest.fixture(scope="module")
def fts_design():
    from fts_tool.tuning.pid import tune_pid

    from ..conftest import FTS_PLANT, PAPER_TUNE

    plant = parse_artefact(FTS_PLANT, "plant")
    return plant, tune_pid(plant, **PAPER_TUNE).artefact


def _all_metrics(rep):
    for pv in rep.plants:
        for group in (pv.metrics.tracking, pv.metrics.continuous or {}):
            for by in group.values():
                for v in by.values():
                    yield from (x for x in (v.max_abs_error_m, v.rms_error_m) if x is not None)


@pytest.mark.parametrize("scenario", ["sine", "triangle", "step", "cutting"])
def test_no_overflow_and_no_metric_above_1_m_when_diverging(scenario):
    """The diverging loop above on every scenario: no warning (filterwarnings = error), no
    metric above 1 m."""
    p, a = _lag()
    rep = check(p, _static_controller((a + 1.2) / (1 - a), 40e3), Requirements(),
                VerifyOptions(scenarios=(scenario,))).artefact
    assert all(x <= 1.0 for x in _all_metrics(rep))
    assert not rep.passed


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["sine", "triangle", "step", "cutting"])
def test_no_overflow_on_the_test_plants(scenario, fts_design):
    """Every default scenario on the test set's plants and designs (the paper's, the issue's
    DOB-5k with one sample of computation delay, the IFF example): no warning, no metric
    above 1 m."""
    from fts_tool.tuning.iff import tune_iff
    from fts_tool.tuning.pid import tune_pid

    from ..conftest import IFF_PLANT
    from .test_sampled_loop import FS as FS40
    from .test_sampled_loop import HOLD, SPEC, TRUE_DELAY
    from .test_sampled_loop import plant as issue_plant

    issue = issue_plant(TRUE_DELAY + HOLD)
    dob5k = tune_pid(issue, **SPEC, sample_rate_hz=FS40, dob_cutoff_hz=5000.0, method="lp",
                     loop="continuous", accept_dob_margins=True).artefact
    iff = parse_artefact(IFF_PLANT, "plant")
    cases = [(*fts_design, VerifyOptions(scenarios=(scenario,))),
             (issue, dob5k, VerifyOptions(scenarios=(scenario,), hold_delay_s=HOLD,
                                          computation_delay_samples=1)),
             (iff, tune_iff(iff, damping=0.707).artefact,
              VerifyOptions(scenarios=(scenario,), amplitude=1e-6, frequency_hz=200))]
    for p, c, opts in cases:
        rep = check(p, c, Requirements(), opts).artefact
        assert all(x <= 1.0 for x in _all_metrics(rep)), (c.strategy, scenario)


def test_python_control_agrees_on_the_lag_pole():
    """The closed form used above: the sampled loop's pole is a - k (1 - a)."""
    p, a = _lag()
    k = 0.7
    pd = control.c2d(control.tf(p.model.num, p.model.den), 1 / 40e3, "zoh")
    pole = control.poles(control.feedback(k * pd, 1))[0]
    assert pole == pytest.approx(a - k * (1 - a), rel=1e-9)


@pytest.mark.slow
def test_continuous_triangle_steady_state_equals_a_time_simulation():
    """metrics.continuous is the periodic steady state from the harmonics; python-control's
    continuous simulation of the same closed loop, after the transient, gives the same max
    error (zeta = 0.4 at 100 Hz, a 20 Hz triangle)."""
    p, wn = _second_order(0.4, 100.0)
    rep = check(p, _static_controller(1.0), Requirements(),
                VerifyOptions(scenarios=("triangle",), frequency_hz=20.0, hysteresis=0.0,
                              duration_s=0.2)).artefact
    got = rep.metrics.continuous["pid"]["triangle"].max_abs_error_m
    closed = control.tf([wn**2], [1.0, 0.8 * wn, wn**2])
    t = np.arange(0, 0.5, 1e-6)
    phase = (20.0 * t + 0.25) % 1.0
    r = -5e-6 * (4 * np.abs(phase - 0.5) - 1)
    y = np.asarray(control.forced_response(closed, t, r).outputs)
    last = t >= 0.45  # one period after 22 time constants
    assert got == pytest.approx(float(np.max(np.abs(r - y)[last])), rel=2e-3)
