"""Issues 24 and 29: loop analysis where the old code broke, against independent results.

Each expected value comes from a computation that shares no code with fts: python-control's
interconnection and eigenvalues (tests/verify/independent.py), a closed form, or a time-domain
run of the closed loop's own state matrix.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from fts_tool.errors import InputError
from fts_tool.lti import (
    InputLoop,
    PlantView,
    Tf,
    analyse_loop,
    butterworth,
    discretize,
    loop_margins,
)
from fts_tool.lti.loops import sampled_nyquist_count
from fts_tool.lti.sampled import tustin_dtf

from ..verify.independent import (
    closed_loop_matrix,
    exact_zoh,
    feedback_controller,
    frequency_values,
    sections_ss,
    spectral_radius,
)

TWO_PI = 2 * np.pi


def test_a_zero_on_the_axis_is_not_a_phase_crossing():
    """L = -2 (w0^2 - w^2)/(w0^2 + 0.3j w0 w - w^2) e^{-jw 1e-5}: at w0 the phase turns by
    180 deg as L passes through the origin (an undamped notch zero); refined onto it, L is
    exactly 0 there. That is no crossing of the negative real axis (it was 1/0: the
    --notch-hz crash). The one real phase crossing is where the numerator's sign flips the
    loop onto the negative axis, near 1953 Hz: gain margin 1/|L| there."""
    w0 = TWO_PI * 700

    def loop(w):
        w = np.asarray(w, float)
        v = -2.0 * (w0 * w0 - w * w) / (w0 * w0 + 0.3j * w0 * w - w * w) * np.exp(-1j * w * 1e-5)
        return np.where(np.abs(w - w0) < 1e-7 * w0, 0.0, v)

    m = loop_margins(loop, np.geomspace(10, 1e5, 2000))
    assert m.gain_margins.size == 1
    wp = m.phase_crossovers_rad_s[0]
    assert abs(np.imag(loop(np.array([wp]))[0])) < 1e-9
    assert m.gain_margins[0] == pytest.approx(1 / abs(loop(np.array([wp]))[0]), rel=1e-9)


def _dob_case(f_mode: float, zeta: float, cutoff_hz: float, kp: float, ki: float, kd: float,
              fs: float = 50e3, delay: float = 1e-5):
    """A plant with one mode and a lag, a PID, and a DOB of Eq. 12 on the delay-free model:
    (plant sections, PID Tf, Q Tf, Q/P_m Tf)."""
    w, wl = TWO_PI * f_mode, TWO_PI * 3000
    sections = [([1e-6 * w * w], [1.0, 2 * zeta * w, w * w]), ([wl], [1.0, wl])]
    pm = Tf(sections[0][0], sections[0][1]) * Tf(*sections[1])
    q = butterworth(pm.relative_degree, TWO_PI * cutoff_hz)
    c = Tf([kp + kd * 5e4, kp * 5e4 + ki, ki * 5e4], [1.0, 5e4, 0.0])
    return sections, pm, c, q, q * pm.inv()


DOB_CASES = [  # (f_mode, zeta, DOB cut-off, kp, ki, kd)
    (2400, 0.02, 300.0, -5e4, 3e8, 4.0),
    (2400, 0.02, 900.0, -5e4, 3e8, 4.0),
    (3200, 0.008, 200.0, 2e4, 1e9, 2.0),
    (1800, 0.03, 600.0, 1e5, 2e8, 1.0),
    (2800, 0.01, 1500.0, -2e4, 6e8, 6.0),
]


@pytest.mark.parametrize("case", DOB_CASES)
def test_dob_loop_stability_from_the_interconnection_of_the_blocks(case):
    """Five plants with a PID and a DOB, discretised at 50 kHz: fts's stability of the loop
    at the plant input (the state space of the blocks' own realisations; a merged
    14th-order polynomial had spurious unstable roots) is that of the closed loop's state
    matrix built by python-control, and of a 40 000-sample run of it: a loop that is
    stable decays from a random state, one that is not grows."""
    fs, delay = 50e3, 1e-5
    sections, pm, c, q, qi = _dob_case(*case[:3], *case[3:])
    blocks = {k: discretize(t, fs, "tustin", 500.0) for k, t in
              (("feedback", c), ("dob_q", q), ("dob_q_inverse_plant", qi))}
    view = PlantView.of_model(pm.with_delay(delay), fs)
    k = InputLoop(blocks["feedback"], blocks["dob_q"], blocks["dob_q_inverse_plant"])
    got = analyse_loop(k, view, view.grid(1.0, fs / 2, 3000)).stable
    art = {n: {"num": b.num.tolist(), "den": b.den.tolist()} for n, b in blocks.items()}
    pd = exact_zoh(sections_ss(sections), delay, fs)
    a = closed_loop_matrix(pd, feedback_controller(art, 1 / fs), 0)
    radius = spectral_radius(a)
    x = np.random.default_rng(1).standard_normal(a.shape[0])
    norms = []
    for _ in range(40):  # 40 x 1000 samples, renormalised (the growth per 1000 samples)
        for _ in range(1000):
            x = a @ x
        norms.append(np.linalg.norm(x))
        x /= norms[-1]
    growth = np.prod(norms[-10:]) ** (1 / 10_000)  # the dominant modes' |z| per sample
    assert got == (radius < 1)
    assert growth == pytest.approx(radius, abs=5e-4)
    assert got == (growth < 1)


def test_the_cases_hold_stable_and_unstable_loops():
    """The five DOB cases include both verdicts (else the test above checks one side)."""
    fs = 50e3
    verdicts = set()
    for case in DOB_CASES:
        sections, pm, c, q, qi = _dob_case(*case[:3], *case[3:])
        art = {n: {"num": b.num.tolist(), "den": b.den.tolist()} for n, b in (
            ("feedback", discretize(c, fs, "tustin", 500.0)),
            ("dob_q", discretize(q, fs, "tustin", 500.0)),
            ("dob_q_inverse_plant", discretize(qi, fs, "tustin", 500.0)))}
        pd = exact_zoh(sections_ss(sections), 1e-5, fs)
        verdicts.add(spectral_radius(closed_loop_matrix(pd, feedback_controller(art, 1 / fs),
                                                        0)) < 1)
    assert verdicts == {True, False}


def test_long_delay_count_is_the_eigenvalue_count():
    """e^{-s tau}/(s/a + 1)^3 with 70-150 samples of delay at 1 kHz and random PIDs: the
    sampled Nyquist count (used beyond 60 samples; the grid resolves the phase only where
    |L| >= 0.3) equals the number of eigenvalues of python-control's closed loop outside
    the unit circle; both verdicts occur."""
    rng = np.random.default_rng(3)
    fs = 1000.0
    seen = set()
    for _ in range(12):
        d = int(rng.integers(70, 150))
        tau = (d + rng.uniform(0, 1)) / fs
        a = rng.uniform(0.5, 5)
        p = Tf([a**3], [1, 3 * a, 3 * a * a, a**3], tau)
        view = PlantView.of_model(p, fs, int(rng.integers(0, 3)))
        kp, ki, kd = rng.uniform(0, 8), rng.uniform(0.05, 10), rng.uniform(0, 0.5)
        c = tustin_dtf(Tf([kp + kd * 100, kp * 100 + ki, ki * 100], [1, 100, 0]), fs, 0.05)

        def fn(x, c=c, view=view):
            return c.response(x) * view.response(x)

        n = sampled_nyquist_count(fn, view.grid(0.001, 500, 3000), view.nyquist_rad_s,
                                  origin_poles=1)
        pd = exact_zoh(sections_ss([([a**3], [1, 3 * a, 3 * a * a, a**3])]), tau, fs)
        k = control.ss(control.tf(c.num, c.den, 1 / fs))
        ev = np.linalg.eigvals(closed_loop_matrix(pd, k, view.computation_delay_samples))
        assert n == int(np.sum(np.abs(ev) >= 1))
        seen.add(n == 0)
    assert seen == {True, False}


def _double_integrator_frf(lines: int = 2000):
    """1/(m s^2), m = 20 g, with modes at 3.1 and 5.4 kHz: its sections and its FRF."""
    sections = [([50.0], [1.0, 0.0, 0.0])]
    for f, z in ((3100.0, 0.02), (5400.0, 0.01)):
        w = TWO_PI * f
        sections.append(([w * w], [1.0, 2 * z * w, w * w]))
    f = np.geomspace(5.0, 20e3, lines)
    s = TWO_PI * 1j * f
    h = np.ones(f.size, complex)
    for num, den in sections:
        h *= np.polyval(num, s) / np.polyval(den, s)
    return sections, f, h


@pytest.mark.parametrize("kp", [10.0, 150.0])
def test_frf_only_double_integrator_count(kp):
    """A PID on the FRF of a double integrator (two poles at the origin declared): the
    count is an integer (it was 0.37 whatever the options) and gives the stability of the
    closed loop's state matrix built from the plant's sections, stable or not."""
    sections, f, h = _double_integrator_frf()
    fs = 50e3
    ki, kd = 0.1 * kp * TWO_PI * 10, kp / (TWO_PI * 20)
    c = tustin_dtf(Tf([kp + kd * 5e4, kp * 5e4 + ki, ki * 5e4], [1, 5e4, 0]), fs, 50.0)
    view = PlantView.of_frf(f[f < 0.999 * fs / 2], h[f < 0.999 * fs / 2], fs, integrators=2)
    got = analyse_loop(c, view, TWO_PI * view.freq_hz)
    pd = exact_zoh(sections_ss(sections), 0.0, fs)
    radius = spectral_radius(closed_loop_matrix(pd, control.ss(control.tf(c.num, c.den, 1 / fs)),
                                                0))
    assert got.unstable_closed_loop_poles is not None and not got.undecided
    assert got.stable == (radius < 1)


def test_frf_count_refuses_integrators_the_frf_does_not_show():
    """Declared integrators that the FRF's lowest lines do not follow (0 or 1 for a double
    integrator) are refused, naming the option: the count closes the loop with them."""
    _, f, h = _double_integrator_frf(400)
    for n in (0, 1):
        with pytest.raises(InputError, match="open_loop_integrators.*f\\^-2.00"):
            PlantView.of_frf(f, h, 50e3, integrators=n)
    assert PlantView.of_frf(f, h, 50e3, integrators=2).integrators == 2


def test_resonance_between_lines_interpolated_from_its_inverse():
    """A 3.9 kHz mode (zeta 0.006, a 47 Hz half-power band) with lines 12 Hz apart: between
    them, where the phase turns by more than 1 deg per line, the FRF view is a pure mode to
    1e-8 (1/H is then a quadratic in s, which the cubic holds) and the mode with a lag to
    2e-3 (log-linear interpolation: 3e-2)."""
    w0, zeta = TWO_PI * 3900, 0.006
    sections = [([1.6e-6 * w0 * w0], [1.0, 2 * zeta * w0, w0 * w0]), ([TWO_PI * 1200],
                                                                       [1.0, TWO_PI * 1200])]
    f = np.geomspace(10.0, 24e3, 2500)
    s = TWO_PI * 1j * f
    h = np.polyval(sections[0][0], s) / np.polyval(sections[0][1], s)
    pure = PlantView.of_frf(f, h)
    between = np.sqrt(f[1:] * f[:-1])
    turn = np.degrees(np.abs(np.angle(h[1:] / h[:-1])))
    near = between[turn > 1.0]  # the resonance: where the phase turns by 1 deg per line
    assert 3700 < near.min() and near.max() < 4100
    sw = TWO_PI * 1j * near
    exact = np.polyval(sections[0][0], sw) / np.polyval(sections[0][1], sw)
    np.testing.assert_allclose(pure.response(TWO_PI * near), exact, rtol=1e-8)
    h2 = h * np.polyval(sections[1][0], s) / np.polyval(sections[1][1], s)
    view = PlantView.of_frf(f, h2)
    exact2 = exact * np.polyval(sections[1][0], sw) / np.polyval(sections[1][1], sw)
    assert np.max(np.abs(view.response(TWO_PI * near) / exact2 - 1)) < 2e-3


def test_sampled_views_of_a_long_delay_need_no_delay_states():
    """The exact ZOH of a 1000-sample delay is z^-1000 times the delay-free one: the view's
    response against the independent exact ZOH (which holds the register as states)."""
    fs, tau = 1000.0, 1.0004
    p = Tf([1.0], [1.0, 3.0, 3.0, 1.0], tau)
    w = TWO_PI * np.geomspace(0.001, 0.4 * fs, 60)
    ref = frequency_values(exact_zoh(sections_ss([([1.0], [1.0, 3.0, 3.0, 1.0])]),
                                     tau - 1.0, fs), w) * np.exp(-1j * w * 1000 / fs)
    np.testing.assert_allclose(PlantView.of_model(p, fs).response(w), ref, rtol=1e-9)


@pytest.mark.parametrize("lines", [1, 0])
def test_frf_asymptote_check_of_fewer_than_two_lines_is_an_input_error(lines):
    """Review finding 4: one line made lines[[0, last]] (last = 1) an IndexError."""
    import numpy as np

    from fts_tool.errors import InputError
    from fts_tool.lti import PlantView

    f = np.array([10.0, 20.0][:lines])
    with pytest.raises(InputError, match=rf"^plant: frf: expected at least 2 FRF lines .*"
                       rf"found {lines}$"):
        PlantView.of_frf(f, 1 / (2j * np.pi * f), integrators=1)
