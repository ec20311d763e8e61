"""Issue 15: verify analyses the loop that runs.

The plant of the issue: a 2.4 kHz resonance (zeta 0.02, the FTS paper's Eq. 8 form with a
50 us actuator lag, 1 um/V), a 30 us delay, sampled at 40 kHz. Identified through the
DAQ's hold, its delay reads 42.5 us (30 us + half a sample). Every expected number below comes
from python-control alone (tests/verify/independent.py), never from fts.
"""

from __future__ import annotations

import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.tuning.pid import tune_pid
from fts_tool.verify import check
from fts_tool.verify.common import VerifyOptions
from fts_tool.verify.requirements import Requirements

from .independent import closed_loop_output, dense_margins, discrete_loop, lifted_plant

FS = 40e3
T = 1 / FS
PARAMS = {"gain": 1e-6, "f0_hz": 2400.0, "zeta": 0.02, "tau_s": 5e-5}
TRUE_DELAY, HOLD = 30e-6, 0.5 / FS
SPEC = dict(gain_margin=2.0, phase_margin_deg=45.0, crossover_hz=300.0)


def plant(delay_s: float):
    return parse_artefact({"schema": "fts.plant/1", "model": {
        "structure": "fts3", "params": PARAMS, "delay_s": delay_s}}, "plant")


@pytest.fixture(scope="module")
def design():
    """The paper's LP on the continuous loop, as fts tune designed before issue 15: blind to
    the sampling and to the computation delay (no DOB, no FF)."""
    return tune_pid(plant(TRUE_DELAY + HOLD), **SPEC, sample_rate_hz=FS, dob_cutoff_hz=None,
                    ff_cutoff_hz=None, method="lp", loop="continuous").artefact


def _independent_margins(c, m: int) -> tuple[float, float]:
    p = plant(0.0).model
    fb = c.discrete.blocks["feedback"]
    loop = discrete_loop(fb.num, fb.den, lifted_plant(p.num, p.den, TRUE_DELAY, FS, 20), m)
    return dense_margins(loop, FS)


@pytest.mark.parametrize("m", [0, 1])
def test_sampled_margins_equal_python_control(design, m):
    """30 us delay at 40 kHz, m samples of computation delay: GM to 0.5 %, PM to 0.5 deg."""
    gm, pm = _independent_margins(design, m)
    opts = VerifyOptions(computation_delay_samples=m, hysteresis=0.0, scenarios=("sine",))
    lp = check(plant(TRUE_DELAY), design, options=opts).artefact.metrics.loop
    assert lp.loop == "sampled" and lp.computation_delay_samples == m
    assert lp.gain_margin == pytest.approx(gm, rel=5e-3)
    assert lp.phase_margin_deg == pytest.approx(pm, abs=0.5)
    # the identified plant (42.5 us) with its hold delay removed is the same loop
    ident = check(plant(TRUE_DELAY + HOLD), design, options=VerifyOptions(
        computation_delay_samples=m, hold_delay_s=HOLD, hysteresis=0.0)).artefact
    assert ident.metrics.loop.gain_margin == pytest.approx(gm, rel=5e-3)
    assert ident.settings.hold_delay_s == HOLD


def test_design_without_the_delay_is_flagged(design):
    """The continuous design meets GM 2 (continuous loop GM ~3); the real loop with one
    sample of computation delay has GM ~1.6 (python-control) and verify fails it."""
    gm, _ = _independent_margins(design, 1)
    assert gm < 2.0
    rep = check(plant(TRUE_DELAY), design, Requirements(gain_margin_min=2.0,
                                                        phase_margin_min_deg=45.0),
                VerifyOptions(computation_delay_samples=1, hysteresis=0.0)).artefact
    assert not rep.passed
    failed = {c.name for c in rep.failed()}
    assert "gain_margin" in failed
    by = {c.name: c for c in rep.checks}
    assert by["gain_margin"].kind == "requirement"
    assert "1 sample of computation delay" in by["gain_margin"].detail
    assert rep.metrics.continuous_loop.gain_margin > 2.0  # the design loop looked fine


def test_design_tuned_with_the_delay_meets_the_specs_on_that_loop():
    """Tuned for the loop that runs (sampled, one sample of computation delay, the hold
    removed), the LP meets GM >= 2 / PM >= 45 deg there: verify, with the loop taken from the
    design record, passes, and its margins equal python-control's on that loop."""
    c = tune_pid(plant(TRUE_DELAY + HOLD), **SPEC, sample_rate_hz=FS, dob_cutoff_hz=None,
                 ff_cutoff_hz=None, method="lp", computation_delay_samples=1,
                 hold_delay_s=HOLD).artefact
    rep = check(plant(TRUE_DELAY + HOLD), c, Requirements(gain_margin_min=2.0,
                                                          phase_margin_min_deg=45.0),
                VerifyOptions(hysteresis=0.0)).artefact
    assert rep.passed, [ch.name for ch in rep.failed()]
    assert rep.settings.computation_delay_samples == 1 and rep.settings.hold_delay_s == HOLD
    gm, pm = _independent_margins(c, 1)
    assert rep.metrics.loop.gain_margin == pytest.approx(gm, rel=5e-3) and gm >= 2.0
    assert rep.metrics.loop.phase_margin_deg == pytest.approx(pm, abs=0.5) and pm >= 45.0


def test_sampled_simulation_equals_an_exact_discretisation(design):
    """Linear loop (no hysteresis, saturation or noise), 100 Hz sine: the sampled simulation's
    output equals python-control's simulation of the lifted loop to 1e-6 of the amplitude."""
    amp = 5e-6
    for m in (0, 1):
        opts = VerifyOptions(computation_delay_samples=m, hold_delay_s=HOLD, hysteresis=0.0,
                             saturation=0.0, scenarios=("sine",), amplitude=amp,
                             duration_s=0.02)
        res = check(plant(TRUE_DELAY + HOLD), design, options=opts)
        trace = res.traces["pid"]["sine"]
        p = plant(0.0).model
        fb = design.discrete.blocks["feedback"]
        ref = closed_loop_output(fb.num, fb.den, lifted_plant(p.num, p.den, TRUE_DELAY, FS, 20),
                                 m, trace.r)
        np.testing.assert_allclose(trace.y[0], ref, rtol=0, atol=1e-6 * amp)


@pytest.fixture(scope="module")
def dob5k():
    """fts tune ... --dob-cutoff-hz 5000 on the issue's plant (the paper's continuous LP, as
    the issue found it)."""
    return tune_pid(plant(TRUE_DELAY + HOLD), **SPEC, sample_rate_hz=FS, dob_cutoff_hz=5000.0,
                    method="lp", loop="continuous", accept_dob_margins=True).artefact


def test_dob_5k_design_fails_naming_the_dob_loop_and_saturation(dob5k):
    """The loop broken at the plant input has PM ~4 deg; with one sample of computation delay
    the DOB configuration is unstable and saturates. verify fails the report naming the DOB
    loop margin, the configuration's stability and the saturation gate."""
    c = dob5k
    base = dict(hold_delay_s=HOLD, scenarios=("sine",))
    rep0 = check(plant(TRUE_DELAY + HOLD), c, options=VerifyOptions(**base)).artefact
    assert not rep0.passed
    by0 = {ch.name: ch for ch in rep0.checks}
    assert not by0["dob_phase_margin_deg"].passed and by0["dob_phase_margin_deg"].value < 10
    rep1 = check(plant(TRUE_DELAY + HOLD), c, options=VerifyOptions(
        **base, computation_delay_samples=1)).artefact
    failed = {ch.name for ch in rep1.failed()}
    assert {"dob_phase_margin_deg", "closed_loop_stable[pid+ff+dob]",
            "saturation[pid+ff+dob/sine]"} <= failed
    # the reduced configurations, which the DOB does not enter, still pass their gates
    assert "closed_loop_stable[pid]" not in failed and "saturation[pid/sine]" not in failed


def test_opt_out_of_the_inner_loop_margins(dob5k):
    c = dob5k
    opts = VerifyOptions(hold_delay_s=HOLD, hysteresis=0.0)
    req = Requirements(gain_margin_min=1.5, phase_margin_min_deg=45.0, inner_loop_margins=False)
    rep = check(plant(TRUE_DELAY + HOLD), c, req, opts).artefact
    names = {ch.name for ch in rep.checks}
    assert "dob_phase_margin_deg" not in names and "closed_loop_stable[pid+ff+dob]" in names
    own = Requirements(gain_margin_min=1.5, phase_margin_min_deg=45.0,
                       dob_phase_margin_min_deg=3.0)
    by = {ch.name: ch for ch in check(plant(TRUE_DELAY + HOLD), c, own, opts).artefact.checks}
    assert by["dob_phase_margin_deg"].limit == 3.0 and by["dob_phase_margin_deg"].passed
    assert by["dob_gain_margin"].limit == 1.5


def test_nyquist_frequency_crossing_sets_the_gain_margin():
    """P = 1/(tau s + 1) behind a ZOH is P_d = (1 - a)/(z - a), a = e^{-T/tau}, whose phase
    reaches -180 deg only at z = -1 (the Nyquist frequency). With C_d = k the loop's one phase
    crossing is there: GM = (1 + a)/(k (1 - a)) (closed form; the closed-loop pole
    a - k (1 - a) leaves the unit circle exactly at that gain). A grid that stops below the
    Nyquist frequency would report GM = inf."""
    tau, k = 1 / (2 * np.pi * 5000), 0.5
    a = np.exp(-T / tau)
    p = parse_artefact({"schema": "fts.plant/1", "model": {"num": [1.0], "den": [tau, 1.0]}},
                       "plant")
    block = {"num": [k], "den": [1.0], "sos": [[k, 0.0, 0.0, 1.0, 0.0, 0.0]]}
    c = parse_artefact({"schema": "fts.controller/3", "feedback": {"num": [k], "den": [1.0]},
                        "discrete": {"sample_rate_hz": FS, "method": "tustin",
                                     "blocks": {"feedback": block}}}, "controller")
    lp = check(p, c, options=VerifyOptions(hysteresis=0.0)).artefact.metrics.loop
    assert lp.gain_margin == pytest.approx((1 + a) / (k * (1 - a)), rel=1e-9)
    assert lp.phase_crossover_hz == pytest.approx(FS / 2, rel=1e-12)
    assert lp.closed_loop_stable
