"""Bouc-Wen hysteresis: a large input increment must follow the ODE, not overshoot it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fts_tool.sim import BoucWen, calibrate_bouc_wen


@pytest.mark.parametrize("span", [0.5, 5.0, 50.0])
def test_a_large_step_follows_the_ode(span):
    """For dv > 0 from h = 0, dh/dv = alpha - (beta + gamma) h (h >= 0), so after a step of
    size V: h = alpha/(beta + gamma) (1 - exp(-(beta + gamma) V)). One explicit update gives
    alpha V instead, ten times too much at V = 5/(beta + gamma): with a command step the
    loop then "diverged" on stable designs (fresh-plant trial D6)."""
    bw = calibrate_bouc_wen(0.12, 1.0)
    k = bw.beta + bw.gamma
    v = span / k
    exact = bw.alpha / k * (1 - math.exp(-k * v))
    assert bw.run(np.array([0.0, v]))[-1] == pytest.approx(exact, rel=1e-9)
    assert float(bw.step(np.zeros(1), np.array([v]))[0]) == pytest.approx(exact, rel=1e-9)


def test_small_increments_are_the_explicit_update():
    """Below the split the update is the plain explicit one (numbers unchanged)."""
    bw = BoucWen(alpha=0.3, beta=1.0, gamma=1.0)
    h, dv = np.array([0.2, -0.1]), np.array([0.01, -0.02])
    expected = h + 0.3 * dv - np.abs(dv) * h - dv * np.abs(h)
    np.testing.assert_array_equal(bw.step(h, dv), expected)


@pytest.mark.parametrize(("h0", "dv"), [(0.2, -3.0), (-0.25, 4.0), (0.1, 0.7), (0.0, -2.0)])
def test_a_large_step_through_zero_matches_an_ode_solver(h0, dv):
    """The state may change sign inside one increment (the decay rate changes there):
    against scipy's solve_ivp of dh/dx = s alpha - beta h - gamma s |h| over x = |dv|."""
    from scipy.integrate import solve_ivp

    bw = BoucWen(alpha=0.35, beta=1.2, gamma=0.8)
    s = math.copysign(1.0, dv)
    sol = solve_ivp(lambda _x, h: [s * bw.alpha - bw.beta * h[0] - bw.gamma * s * abs(h[0])],
                    (0.0, abs(dv)), [h0], rtol=1e-11, atol=1e-13)
    got = float(bw.step(np.array([h0]), np.array([dv]))[0])
    assert got == pytest.approx(sol.y[0, -1], rel=1e-7, abs=1e-10)


def test_run_is_step_one_sample_at_a_time():
    """``run`` (the scalar path of open-loop simulations and of the strength calibration) and
    ``step`` (the batch path of the closed loop) are one update: equal to the last bit along
    a path with small increments, large ones (exact integration) and sign changes of h."""
    bw = BoucWen(alpha=0.35, beta=1.3, gamma=0.6)
    rng = np.random.default_rng(4)
    v = np.concatenate([np.sin(np.linspace(0, 6 * np.pi, 400)), [2.5, -1.0, -1.02, 0.3],
                        np.cumsum(rng.normal(0, 0.02, 200))])
    h = np.zeros(1)
    stepped = [0.0]
    for k in range(1, v.size):
        h = bw.step(h, np.array([v[k] - v[k - 1]]))
        stepped.append(float(h[0]))
    np.testing.assert_array_equal(bw.run(v), np.array(stepped))


def test_run_follows_the_hand_integrated_branches():
    """Bouc-Wen (n = 1) integrated by hand on a slow full cycle, beta != gamma so each term's
    sign matters. Rising from h = 0 (dv > 0, h >= 0): dh/dv = alpha - (beta + gamma) h, so
    h = h_inf (1 - e^{-(beta + gamma) v}), h_inf = alpha/(beta + gamma). Falling from the top
    (dv < 0, h > 0): dh = alpha dv + beta dv h - gamma dv h = dv (alpha + (beta - gamma) h), so
    h = -c + (h_top + c) e^{(beta - gamma)(v - V)}, c = alpha/(beta - gamma), until h = 0.
    The explicit update's error is first order in the step (1e-5 here)."""
    a, b, g = 0.3, 2.0, 0.5
    bw = BoucWen(alpha=a, beta=b, gamma=g)
    top = 1.5
    up = np.linspace(0.0, top, 150_001)
    h_up = bw.run(up)
    exact_up = a / (b + g) * (1 - np.exp(-(b + g) * up))
    np.testing.assert_allclose(h_up, exact_up, rtol=0, atol=2e-6)
    down = np.linspace(top, -top, 300_001)
    h = bw.run(np.concatenate([up, down[1:]]))[up.size - 1:]
    c = a / (b - g)
    exact_down = -c + (exact_up[-1] + c) * np.exp((b - g) * (down - top))
    positive = exact_down > 0
    assert positive[0] and not positive[-1]
    np.testing.assert_allclose(h[positive], exact_down[positive], rtol=0, atol=4e-6)
    # below h = 0 (dv < 0, h < 0): dh/dv = alpha + (beta + gamma) h, towards -h_inf
    assert h[-1] == pytest.approx(-a / (b + g), rel=2e-3)
