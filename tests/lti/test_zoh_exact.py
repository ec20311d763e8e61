"""Issue 29: the exact ZOH plant and the discrete blocks, against independent constructions.

The reference (tests/verify/independent.py, numpy/scipy/python-control only) builds the plant
as a series of its own sections, discretises it with two augmented matrix exponentials per
sample period (the fractional delay exactly) and evaluates it by a linear solve per
frequency. Before issue 29 a double integrator with flexible modes came out 17 times too small
at 1 kHz (a modal sum over the Jordan block at z = 1), a PID with three notches discretised by
Tustin 40 times off at a notch (one companion form of the expanded 8th-order polynomials),
and the second-order sections of a ZOH block one sample early.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, freqz, sosfreqz

from fts_tool.lti import DTf, Tf, discretize, sos
from fts_tool.lti.sampled import (
    closed_loop_eigenvalues,
    dtf_state_space,
    tustin_s,
    zoh_plant,
)

from ..verify.independent import exact_zoh, frequency_values, sections_ss

TWO_PI = 2 * np.pi


def _random_plant(rng: np.random.Generator, integrators: int, modes: int):
    """k/s^i times lightly damped modes (unit DC gain each): its sections, poles and gain."""
    k = 10 ** rng.uniform(-2, 3)
    sections = [([k], [1.0] + [0.0] * integrators)]
    poles: list[complex] = [0.0] * integrators
    gain = k
    for _ in range(modes):
        w = TWO_PI * 10 ** rng.uniform(2.5, 4.2)
        z = 10 ** rng.uniform(-3, -1.3)
        sections.append(([w * w], [1.0, 2 * z * w, w * w]))
        poles += [w * (-z + 1j * np.sqrt(1 - z * z)), w * (-z - 1j * np.sqrt(1 - z * z))]
        gain *= w * w
    return sections, poles, gain


@pytest.mark.parametrize("seed", range(6))
def test_repeated_poles_at_the_origin_with_modes(seed):
    """Double and triple integrators with 1-3 modes at 300 Hz-16 kHz (zeta 1e-3-0.05), whole
    and fractional delays, 20-100 kHz: the response to 1e-9 relative from fs/500 to 0.45 fs,
    in product and in polynomial form."""
    rng = np.random.default_rng(seed)
    for _ in range(5):
        sections, poles, gain = _random_plant(rng, int(rng.integers(2, 4)),
                                              int(rng.integers(1, 4)))
        fs = float(rng.choice([20e3, 50e3, 100e3]))
        delay = float(rng.choice([0.0, 0.3, 1.0, 2.7])) / fs
        w = TWO_PI * np.geomspace(fs / 500, 0.45 * fs, 300)
        ref = frequency_values(exact_zoh(sections_ss(sections), delay, fs), w)
        zpk = Tf.from_zpk([], poles, gain, delay)
        for p in (zpk, Tf(zpk.num, zpk.den, delay)):
            np.testing.assert_allclose(zoh_plant(p, fs).response(w), ref, rtol=1e-9)


def test_voice_coil_at_one_kilohertz():
    """1/(m s^2), m = 20 g, with modes at 3.1, 5.4 and 7.6 kHz, at 50 kHz: |P_d| at 1 kHz is
    that of the exact ZOH (the modal sum gave 1/17 of it)."""
    sections = [([50.0], [1.0, 0.0, 0.0])]
    for f, z in ((3100.0, 0.02), (5400.0, 0.01), (7600.0, 0.03)):
        w = TWO_PI * f
        sections.append(([w * w], [1.0, 2 * z * w, w * w]))
    p = Tf([50.0], [1.0, 0.0, 0.0])
    for num, den in sections[1:]:
        p = p * Tf(num, den)
    w = np.array([TWO_PI * 1000.0])
    ref = frequency_values(exact_zoh(sections_ss(sections), 0.0, 50e3), w)
    got = zoh_plant(p, 50e3).response(w)
    np.testing.assert_allclose(got, ref, rtol=1e-9)
    # and the exact ZOH is near the continuous plant there (the hold lags, it barely scales)
    assert abs(got[0]) == pytest.approx(abs(p.response(w)[0]), rel=0.01)


@pytest.mark.parametrize("integrators", [0, 2])
def test_high_order_plant(integrators):
    """13 modes (26 or 28 states) with and without a double integrator, a fractional
    delay: block forward substitution keeps every digit at every order."""
    rng = np.random.default_rng(7)
    sections, poles, gain = _random_plant(rng, integrators, 13)
    fs = 100e3
    w = TWO_PI * np.geomspace(fs / 500, 0.45 * fs, 400)
    ref = frequency_values(exact_zoh(sections_ss(sections), 0.4 / fs, fs), w)
    got = zoh_plant(Tf.from_zpk([], poles, gain, 0.4 / fs), fs).response(w)
    np.testing.assert_allclose(got, ref, rtol=1e-9)


def _notched_pid() -> tuple[Tf, list]:
    """A PID and three notches as one polynomial transfer function, and its sections."""
    kp, ki, kd, pole = 2e4, 3e7, 20.0, 5e4
    sections = [([kp + kd * pole, kp * pole + ki, ki * pole], [1.0, pole, 0.0])]
    for f, z in ((3400.0, 0.02), (5600.0, 0.015), (7900.0, 0.03)):
        w = TWO_PI * f
        sections.append(([1.0, 2 * z * w, w * w], [1.0, 2 * 0.5 * w, w * w]))
    c = Tf([1.0], [1.0])
    for num, den in sections:
        c = c * Tf(num, den)
    assert c.form == "poly" and c.order == 8
    return c, sections


def test_tustin_of_a_notched_pid_is_the_bilinear_map():
    """C(s) of order 8 (a PID and three notches): the block is C at the pre-warped Tustin
    image of e^{jwT} (tustin_s, a closed form) to 1e-9, and so are its sections."""
    (c, _), fs, prewarp = _notched_pid(), 50e3, 500.0
    w = TWO_PI * np.geomspace(1.0, 0.49 * fs, 500)
    exact = c.at(tustin_s(w, fs, prewarp))
    block = discretize(c, fs, "tustin", prewarp)
    np.testing.assert_allclose(block.response(w), exact, rtol=1e-9)
    sections = np.array(sos(block))
    np.testing.assert_allclose(sosfreqz(sections, w / fs)[1], exact, rtol=1e-9)


def test_zoh_of_a_controller_is_the_exact_zoh():
    """The ZOH-discretised notched PID and an 8th-order Butterworth: the block against the
    independent exact ZOH of a cascade of its sections."""
    fs = 50e3
    w = TWO_PI * np.geomspace(1.0, 0.49 * fs, 400)
    c, sections = _notched_pid()
    ref = frequency_values(exact_zoh(sections_ss(sections), 0.0, fs), w)
    np.testing.assert_allclose(discretize(c, fs, "zoh").response(w), ref, rtol=1e-6)
    bq, aq = butter(8, TWO_PI * 300.0, analog=True)
    _, poles, _ = butter(8, TWO_PI * 300.0, analog=True, output="zpk")
    pairs = [([abs(x) ** 2], [1.0, -2 * x.real, abs(x) ** 2]) for x in poles[poles.imag > 0]]
    ref = frequency_values(exact_zoh(sections_ss(pairs), 0.0, fs), w)
    np.testing.assert_allclose(discretize(Tf(bq, aq), fs, "zoh").response(w), ref, rtol=1e-6)


def test_sections_of_a_strictly_proper_block_keep_its_delay():
    """(2z - 1)/((z - 0.9)(z - 0.8)(z - 0.3)) as sections: scipy's freqz of the padded
    polynomials (descending powers of z) is the same filter, not one advanced by z^2."""
    num, den = np.array([0.0, 0.0, 2.0, -1.0]), np.poly([0.9, 0.8, 0.3])
    w = np.array([0.05, 0.5, 1.5, 3.0])
    rows = np.array(sos(DTf(np.array([2.0, -1.0]), den, 1.0)))
    np.testing.assert_allclose(sosfreqz(rows, w)[1], freqz(num, den, w)[1], rtol=1e-12)


def test_tiny_numerator_survives_the_state_space():
    """A block whose coefficients are all below 1e-14 (Q/P_m of a plant in m/V) keeps them
    (scipy's tf2ss would drop the leading ones): the closed loop's poles are those of the
    same loop with the block scaled up by 1e12 and the plant down by as much."""
    fs = 50e3
    p = Tf([1e-6 * (TWO_PI * 900) ** 2], [1.0, 2 * 0.02 * TWO_PI * 900, (TWO_PI * 900) ** 2])
    c = discretize(Tf([3e-9, 3e-5, 1e-2], [1.0, 1e3, 0.0]) * 1e-6, fs)
    small = DTf(c.num, c.den, c.dt)
    assert np.max(np.abs(small.num)) < 1e-14
    big = DTf(c.num * 1e12, c.den, c.dt)
    ev_small = closed_loop_eigenvalues(small, zoh_plant(p, fs))
    ev_big = closed_loop_eigenvalues(big, zoh_plant(p * 1e-12, fs))
    np.testing.assert_allclose(np.sort_complex(ev_small), np.sort_complex(ev_big), atol=1e-9)
    assert dtf_state_space(small).A.shape == (2, 2)
