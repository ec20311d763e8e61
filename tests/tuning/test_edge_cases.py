"""Issues 24 and 29, the pieces of tune that need no design run: the LP's solver fallback,
the feedforward's departure at the tracking frequency, the plant units beyond a positioner.

Expected values are independent: scipy's own linprog, the exact ZOH of the feedforward
built from its sections by tests/verify/independent.py, unit factors written out.
"""

from __future__ import annotations

import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.lti import Tf
from fts_tool.tuning.blocks import discretize_blocks
from fts_tool.tuning.exported import FF_DEPARTURE_TOL, feedforward_departure
from fts_tool.tuning.feedforward import design_feedforward
from fts_tool.tuning.solver import solve_lp
from fts_tool.units import parse_quantity

from ..verify.independent import exact_zoh, frequency_values, sections_ss

TWO_PI = 2 * np.pi


def _lp():
    """max x1 + 2 x2 s.t. x1 + x2 <= 4, x1 - x2 <= 2, -x1 <= 0, -x2 <= 0, x2 <= 3."""
    c = np.array([1.0, 2.0])
    a = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
    b = np.array([4.0, 2.0, 0.0, 0.0, 3.0])
    return c, a, b


def test_highs_settles_an_lp_clarabel_gives_up_on(monkeypatch):
    """Clarabel stopped after one iteration (its 'user_limit', the status a collocated
    plant at a 10 Hz crossover met, which was exit 2): the LP is solved by HiGHS, to the
    optimum scipy's linprog gives on its own (x = (1, 3))."""
    import cvxpy as cp
    from scipy.optimize import linprog

    original = cp.Problem.solve

    def one_iteration(self, *args, **kwargs):
        return original(self, *args, **{**kwargs, "max_iter": 1})

    monkeypatch.setattr(cp.Problem, "solve", one_iteration)
    c, a, b = _lp()
    got = solve_lp(c, a, b)
    ref = linprog(-c, A_ub=a, b_ub=b, bounds=(None, None), method="highs-ipm")
    assert got.group == "solution" and got.solver == "HIGHS"
    assert "Clarabel" in got.status
    np.testing.assert_allclose(got.x, ref.x, atol=1e-9)
    np.testing.assert_allclose(got.x, [1.0, 3.0], atol=1e-9)


def _integrating_feedforward():
    """P_m = 2e-4/(s (0.0025 s + 1)) and F_c = Q_c/P_m with the 2 kHz Butterworth Q_c of
    order 2: F_c differentiates (a zero at s = 0). Its sections, for the reference."""
    pm = Tf([2e-4], [0.0025, 1.0, 0.0])
    ff = design_feedforward(pm, 2000.0).f
    wq = TWO_PI * 2000.0
    sections = [([0.0025 / 2e-4, 1 / 2e-4, 0.0], [1 / wq**2, np.sqrt(2) / wq, 1.0])]
    return ff, sections


def test_zoh_feedforward_on_an_integrating_plant_is_warned_about():
    """Its ZOH block is 2.95 times F_c at 100 Hz (the exact ZOH of F_c's sections, computed
    independently): more than 5 %, so tune warns and names the ratio. Tustin stays within
    the tolerance there: no warning."""
    ff, sections = _integrating_feedforward()
    w = np.array([TWO_PI * 100.0])
    s = 1j * w
    fc = np.polyval(sections[0][0], s) / np.polyval(sections[0][1], s)
    np.testing.assert_allclose(ff.response(w), fc, rtol=1e-9)  # the same F_c
    ratio = abs(frequency_values(exact_zoh(sections_ss(sections), 0.0, 50e3), w)[0] / fc[0])
    assert ratio == pytest.approx(2.95, abs=0.01)
    c = Tf([1.0, 1e3], [1.0, 0.0])  # a feedback block (every controller has one)
    zoh = discretize_blocks({"feedback": c, "feedforward": ff}, 50e3, "zoh")
    text = feedforward_departure(ff, zoh, 100.0)
    assert text is not None and f"{ratio:.3g} times F_c" in text and "tustin" in text
    # the blocks' own method decides the explanation (review finding 7: a separate
    # ``method`` argument could contradict them)
    assert "a ZOH block holds F_c's step response" in text
    tustin = discretize_blocks({"feedback": c, "feedforward": ff}, 50e3, "tustin",
                               prewarp_hz=500.0)
    assert feedforward_departure(ff, tustin, 100.0) is None
    assert FF_DEPARTURE_TOL == 0.05


def test_plants_beyond_a_positioner_have_their_units():
    """A heater (W) and a temperature (K), a velocity loop, a torque: accepted in SI; a kW
    input refused (artefacts store SI); quantities in those units convert by their factor."""
    for units in (("W", "K"), ("V", "rad/s"), ("A", "N*m"), ("V", "Pa"), ("V", "m/s^2")):
        p = parse_artefact({"schema": "fts.plant/1", "units": dict(zip(("input", "output"),
                                                                       units, strict=True)),
                            "model": {"structure": "rational", "num": [0.08],
                                      "den": [900.0, 1.0], "delay_s": 4.0}}, "plant")
        assert (p.units.input, p.units.output) == units
    with pytest.raises(ValueError, match="SI unit such as 'W'"):
        parse_artefact({"schema": "fts.plant/1", "units": {"input": "kW", "output": "K"},
                        "model": {"structure": "rational", "num": [1.0], "den": [1.0, 1.0]}},
                       "plant")
    assert parse_quantity("20mK", default_unit="K") == pytest.approx(0.02)
    assert parse_quantity("1.5kPa", default_unit="Pa") == pytest.approx(1500.0)
    assert parse_quantity("3", default_unit="mm/s") == pytest.approx(3e-3)
    assert parse_quantity("2 Nm", default_unit="N*m") == pytest.approx(2.0)
