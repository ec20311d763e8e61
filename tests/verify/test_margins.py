"""Margin engine against published numbers (issue #5)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from fts_tool.lti import Tf, bandwidth_hz, loop_margins, nyquist_unstable_closed_loop_poles


def freq_response(num, den, w):
    return Tf(num, den).response(w)

NUM, DEN = [25.0], [1.0, 10.0, 10.0, 10.0]  # MATLAB allmargin example, "controller 1"
W = np.geomspace(1e-3, 1e3, 3000)


@pytest.mark.parametrize("as_frf", [False, True])
def test_allmargin_example(as_frf):
    """L = 25/(s^3 + 10 s^2 + 10 s + 10): GM 3.6 at 3.162 rad/s, PM 29.11 deg at 1.784 rad/s,
    delay margin 0.2847 s (MATLAB allmargin documentation). Same numbers from the FRF."""
    loop = freq_response(NUM, DEN, W) if as_frf else (lambda w: freq_response(NUM, DEN, w))
    m = loop_margins(loop, W)
    tol = 1e-4 if as_frf else 1e-9
    assert m.gain_margin == pytest.approx(3.6, rel=tol)
    assert m.gm_frequency_rad_s == pytest.approx(np.sqrt(10), rel=tol)
    assert m.phase_margin_deg == pytest.approx(29.11, abs=0.01)
    assert m.pm_frequency_rad_s == pytest.approx(1.784, abs=1e-3)
    assert m.delay_margin_s == pytest.approx(0.2847, abs=2e-4)
    assert m.gain_margin_db == pytest.approx(20 * np.log10(3.6), rel=tol)


def test_no_crossing_is_infinite():
    """A loop that never reaches -180 deg has an infinite gain margin (MATLAB: Inf)."""
    w = np.geomspace(1e-2, 1e4, 500)
    m = loop_margins(lambda x: freq_response([10.0], [1.0, 1.0], x), w)
    assert np.isinf(m.gain_margin)
    assert m.phase_margin_deg == pytest.approx(180 - np.degrees(np.arctan(np.sqrt(99))), abs=1e-6)


def test_agrees_with_python_control_on_random_loops():
    rng = np.random.default_rng(3)
    for _ in range(20):
        k = 10 ** rng.uniform(0, 2)
        p = 10 ** rng.uniform(-1, 1, size=3)
        den = np.poly(-p)
        w = np.geomspace(1e-3, 1e3, 4000)
        m = loop_margins(lambda x, d=den, kk=k: freq_response([kk], d, x), w)
        gm, pm, _, wpc, wgc, _ = control.stability_margins(control.tf([k], den))
        if np.isfinite(gm):
            assert m.gain_margin == pytest.approx(gm, rel=1e-6)
        if np.isfinite(pm):
            assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)


def test_nyquist_counts_match_closed_loop_poles():
    w = np.geomspace(1e-4, 1e4, 20000)
    for k in (5.0, 25.0, 100.0, 300.0):
        z = nyquist_unstable_closed_loop_poles(freq_response([k], DEN, w), w)
        poles = np.roots(np.polyadd(DEN, [k]))
        assert z == int(np.sum(poles.real > 0))
    # one integrator: K/(s (s + 1)^2) unstable for K > 2
    den = np.polymul([1, 0], [1, 2, 1])
    for k, expected in ((1.0, 0), (4.0, 2)):
        assert nyquist_unstable_closed_loop_poles(freq_response([k], den, w), w,
                                                  origin_poles=1) == expected


def test_bandwidth_first_order():
    """T = 1/(s/wb + 1): -3 dB (strictly -3.0103) at wb; -3 dB exactly slightly below."""
    wb = 2 * np.pi * 50
    w = np.geomspace(1, 1e5, 2000)
    f = bandwidth_hz(lambda x: freq_response([1.0], [1 / wb, 1.0], x), w)
    expected = wb * np.sqrt(10 ** 0.3 - 1) / (2 * np.pi)
    assert f == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("as_frf", [False, True])
@pytest.mark.parametrize("tau", [0.0, 3e-5, 1e-4, 2.5e-4])
def test_delay_margin_of_an_integrator_with_a_delay_is_the_closed_form(as_frf, tau):
    """L = k e^{-s tau}/s: |L| = 1 at omega_c = k, PM = pi/2 - k tau, so the delay margin is
    PM/omega_c = pi/(2k) - tau (the extra delay that brings L to -1). Issue 27 reported
    ``delay_margin_s = 0.0`` for an array (FRF) input; here the array and the function agree
    with the closed form, and the reported margin is the least over the crossings."""
    k = 2 * np.pi * 700.0
    w = np.geomspace(2 * np.pi * 1, 2 * np.pi * 1e4, 4000)

    def loop(x):
        return k / (1j * x) * np.exp(-1j * x * tau)

    m = loop_margins(loop(w) if as_frf else loop, w)
    expect = np.pi / (2 * k) - tau
    tol = 2e-4 if as_frf else 1e-10
    assert m.delay_margin_s == pytest.approx(expect, rel=tol)
    assert m.delay_margins_s.size == 1
    assert m.delay_margin_s == pytest.approx(float(np.min(m.delay_margins_s)), rel=1e-12)
    assert m.phase_margin_deg == pytest.approx(90 - np.degrees(k * tau), abs=1e-6 if not as_frf
                                               else 2e-3)


@pytest.mark.parametrize("as_frf", [False, True])
def test_delay_margin_is_the_least_over_several_crossings(as_frf):
    """A loop that crosses |L| = 1 three times (k/s plus a resonance that lifts |L| above 1
    again near 3 kHz): the delay margin is the least of PM_i/omega_i, with a negative PM_i
    taken + 360 deg (MATLAB allmargin), each computed here from the loop's own crossing."""
    k, w0, zeta = 2 * np.pi * 500.0, 2 * np.pi * 3000.0, 0.01
    w = np.geomspace(2 * np.pi * 10, 2 * np.pi * 3e4, 20000)

    def loop(x):
        s = 1j * x
        return k / s * w0**2 / (s**2 + 2 * zeta * w0 * s + w0**2) * np.exp(-s * 2e-5)

    m = loop_margins(loop(w) if as_frf else loop, w)
    assert m.gain_crossovers_rad_s.size == 3
    wc = m.gain_crossovers_rad_s
    pm = np.angle(loop(wc)) + np.pi  # in (0, 2 pi]: the lag that reaches -1
    pm = np.mod(pm, 2 * np.pi)
    expect = float(np.min(pm / wc))
    assert m.delay_margin_s == pytest.approx(expect, rel=2e-3 if as_frf else 1e-9)
    assert m.delay_margin_s > 0
