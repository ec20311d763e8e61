"""Issue 24: verify's default scenario scaled to the plant, a long delay simulated as a ring
buffer, blocks verified as the sections they export.

Expected values are written out from the plant (|P(j 2 pi f)| by numpy's polyval), or come
from the same loop run another way.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fts_tool.artefacts import DiscreteBlock, parse_artefact
from fts_tool.errors import InputError
from fts_tool.lti import Tf, discretize, sos
from fts_tool.lti.sampled import zoh_plant, zoh_state_space
from fts_tool.sim import simulate_pid, stack_plants
from fts_tool.verify.common import VerifyOptions, scenario_options
from fts_tool.verify.sampling import exported_block

TWO_PI = 2 * np.pi


def _plant(num, den, units=("V", "m"), delay=0.0):
    return parse_artefact({"schema": "fts.plant/1", "units": dict(zip(
        ("input", "output"), units, strict=True)), "model": {
        "structure": "rational", "num": num, "den": den, "delay_s": delay}}, "plant")


def test_default_scenario_of_a_thermal_loop():
    """0.08 K/W, a 900 s time constant, designed to cross at 0.01 Hz: the sine is at a fifth
    of that (the default 100 Hz lies above it) and its amplitude what one watt gives there
    (no default limit for a W input)."""
    p = _plant([0.08], [900.0, 1.0], ("W", "K"), 4.0)
    opts, notes = scenario_options(p, VerifyOptions(), 0.01)
    assert opts.frequency_hz == pytest.approx(0.002)
    s = 1j * TWO_PI * 0.002
    assert opts.amplitude == pytest.approx(abs(0.08 / (900 * s + 1)), rel=1e-12)
    assert len(notes) == 2 and "0.002 Hz" in notes[0] and "W" in notes[1]


def test_default_scenario_never_saturates_the_default_limit():
    """2e-4/(s (0.0025 s + 1)) m/V at a 500 Hz crossover spec: 5 um at 100 Hz needs 29 V of
    a 10 V amplifier; the default amplitude is what 5 V gives, 0.85 um. With a limit the
    user gives, the default amplitude stays 5 um (the gate then says it saturates)."""
    p = _plant([2e-4], [0.0025, 1.0, 0.0])
    s = 1j * TWO_PI * 100.0
    gain = abs(2e-4 / (s * (0.0025 * s + 1)))
    opts, notes = scenario_options(p, VerifyOptions(), 500.0)
    assert opts.frequency_hz == 100.0
    assert opts.amplitude == pytest.approx(0.5 * 10.0 * gain, rel=1e-12)
    assert any("half the 10 V" in n for n in notes)
    mine, _ = scenario_options(p, VerifyOptions(saturation=10.0), 500.0)
    assert mine.amplitude == 5e-6
    paper, notes = scenario_options(_plant([1.1e-6], [1.5e-4, 1.0]), VerifyOptions(), 500.0)
    assert (paper.frequency_hz, paper.amplitude, notes) == (100.0, 5e-6, [])  # Fig. 7's


def test_a_length_amplitude_above_a_metre_is_refused():
    p = _plant([1e-6], [1e-4, 1.0])
    with pytest.raises(InputError, match="amplitude"):
        scenario_options(p, VerifyOptions(amplitude=2.0), 500.0)


def test_a_long_delay_runs_as_a_ring_buffer():
    """0.8 K/W behind a 57.4-sample delay at 100 Hz and a PI: the closed loop simulated with
    the delay as 56 samples of ring buffer is the one with all 58 register states."""
    fs = 100.0
    zp = zoh_plant(Tf([0.8], [30.0, 1.0]), fs, 57.4 / fs)
    full = stack_plants([_ss(zoh_state_space(zp))])
    short = dataclasses.replace(zp, delay_samples=1)
    ring = stack_plants([_ss(zoh_state_space(short))], input_delay=zp.delay_samples - 1)
    c = discretize(Tf([2.0, 0.05], [1.0, 0.0]), fs)
    r = np.sin(TWO_PI * 0.05 * np.arange(500) / fs)
    kw = dict(feedback=(c.num, c.den), sample_rate_hz=fs)
    a = simulate_pid(full, r, np.zeros_like(r), **kw)
    b = simulate_pid(ring, r, np.zeros_like(r), **kw)
    assert full.A.shape[1] == short.order + zp.delay_samples + 1
    np.testing.assert_allclose(b.y, a.y, rtol=1e-9, atol=1e-12 * np.max(np.abs(a.y)))


def _ss(abcd):
    from fts_tool.lti import StateSpace

    a, b, c, d = abcd
    return StateSpace(a, b, c, d)


def test_blocks_are_verified_as_their_sections():
    """An 8th-order Butterworth at 100 Hz sampled at 50 kHz (a DOB's Q): its expanded
    polynomial puts a pole at |z| > 1 that its sections do not have. Verify takes the
    sections (what the C header runs), and says by how much num/den departs from them."""
    from scipy.signal import butter

    b, a = butter(8, TWO_PI * 100.0, analog=True)
    q = discretize(Tf(b, a), 50e3, "tustin")
    block = DiscreteBlock(num=q.num.tolist(), den=q.den.tolist(), sos=sos(q))
    notes: list[str] = []
    got = exported_block("dob_q", block, 1 / 50e3, notes)
    assert np.max(np.abs(got.poles())) < 1.0
    assert np.max(np.abs(np.roots(block.den))) > 1.0  # the polynomial cannot hold them
    assert len(notes) == 1 and "dob_q" in notes[0] and "second-order sections" in notes[0]
    w = TWO_PI * np.array([10.0, 100.0, 1000.0])
    exact = np.polyval(b, 1j * np.tan(w / 1e5) * 1e5) / np.polyval(a, 1j * np.tan(w / 1e5) * 1e5)
    np.testing.assert_allclose(got.response(w), exact, rtol=1e-8)
