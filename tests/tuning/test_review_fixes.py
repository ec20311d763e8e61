"""Fixes of reviewed suspected problems in fts_tool.tuning (one test or more per finding).

Expected values come from hand computations, closed forms or independent brute force
(numpy's roots), never from the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.errors import InputError


def _plant(num, den):
    return parse_artefact({"schema": "fts.plant/2", "units": {"input": "V", "output": "m"},
                           "model": {"num": [float(x) for x in num],
                                     "den": [float(x) for x in den], "delay_s": 0.0}},
                          "plant")


def _problem(num, den, **options):
    from fts_tool.tuning.pid import PidOptions, _from_plant, _problem

    p = _plant(num, den)
    o = _from_plant(PidOptions(loop="continuous", dob_cutoff_hz=None, ff_cutoff_hz=None,
                               grid_points=400, **options), p)
    return _problem([p], o)


# 1/(s (s/100 + 1)) at a 5 Hz crossover: a small, quick design problem
INTEGRATOR = ([1.0], [1 / 100, 1.0, 0.0])


@pytest.mark.parametrize("objective, solver", [("crossover", "HIGHS"),
                                               ("integral", "HIGHS+SLSQP")])
def test_refine_stage_names_the_solvers_that_ran(objective, solver):
    """Finding 1: the refinement's subproblems are solved by HiGHS (solve_small_lp) and the
    integral objective is polished by SLSQP; the stage said Clarabel (the default)."""
    from fts_tool.tuning.design import lp_stage
    from fts_tool.tuning.refine import refine

    problem = _problem(*INTEGRATOR, crossover_hz=5.0)
    start = lp_stage(problem)
    stage = refine(problem, start.evaluation, objective, max_iterations=3)
    assert stage.solver == solver


def _custom(blocks):
    """A hand-written custom controller whose discrete blocks are all a gain of 1."""
    from fts_tool.artefacts import Controller

    one = {"num": [1.0], "den": [1.0], "sos": [[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]]}
    return Controller.model_validate({
        "schema": "fts.controller/4", "feedback": {"num": [1.0], "den": [1.0]},
        "discrete": {"sample_rate_hz": 1000.0, "method": "tustin",
                     "blocks": {name: one for name in blocks}}})


def test_repetitive_c_without_a_repetitive_design_is_an_input_error():
    """Finding 2: an AssertionError before."""
    from fts_tool.tuning.export_c import repetitive_c

    with pytest.raises(InputError, match="repetitive"):
        repetitive_c(_custom(["feedback"]))


@pytest.mark.parametrize("guard", ["1ST_HEADER", "MY-HEADER_H", "", "A B", "CTRL_H\n#x"])
def test_c_header_guard_must_be_a_c_identifier(guard):
    """Finding 2: the guard was pasted into '#ifndef' as given."""
    from fts_tool.tuning.export_c import controller_c_header

    with pytest.raises(InputError, match=r"guard.*C identifier") as err:
        controller_c_header(_custom(["feedback"]), guard=guard)
    assert "\n" not in str(err.value)


def test_c_header_accepts_a_valid_guard():
    from fts_tool.tuning.export_c import controller_c_header

    text = controller_c_header(_custom(["feedback"]), guard="_My_Ctrl2_H")
    assert "#ifndef _My_Ctrl2_H\n#define _My_Ctrl2_H\n" in text


@pytest.mark.parametrize("names, clash", [
    (["feedback", "dob-q", "dob_q"], "dob-q.*dob_q"),
    (["feedback", "Feedback"], "Feedback.*feedback|feedback.*Feedback"),
    (["feedback", "sos"], "sos"),  # fts_sos_step() is the shared cascade step
])
def test_c_header_refuses_block_names_that_become_one_c_name(names, clash):
    """Finding 2: 'dob-q' and 'dob_q' both became FTS_DOB_Q_NSEC, fts_dob_q_sos, ... (a
    header that does not compile); so did names differing in case, and a block 'sos' gave a
    second fts_sos_step()."""
    from fts_tool.tuning.export_c import controller_c_header

    with pytest.raises(InputError, match=clash):
        controller_c_header(_custom(names))


def test_c_header_of_the_real_block_names_is_unchanged():
    """The names tune writes (PID with DOB and feedforward; IFF) stay distinct."""
    from fts_tool.tuning.export_c import controller_c_header

    text = controller_c_header(_custom(["feedback", "dob_q", "dob_q_inverse_plant",
                                        "feedforward", "iff"]))
    for name in ("DOB_Q", "DOB_Q_INVERSE_PLANT", "FEEDFORWARD", "IFF", "FEEDBACK"):
        assert text.count(f"#define FTS_{name}_NSEC ") == 1


def _eq19_plant():
    """Eq. 19 of the FTS paper: a 3215 Hz mode damped 0.008, a 1.5e-4 s pole."""
    w0, k, tau = 2 * np.pi * 3215, 1.1013e-6, 1.5e-4
    return _plant([k * w0**2], np.polymul([tau, 1], [1, 2 * 0.008 * w0, w0**2]))


NO_BLOCKS = {"dob_cutoff_hz": None, "ff_cutoff_hz": None, "loop": "continuous",
             "method": "lp"}


@pytest.mark.parametrize("width", [0.005, 0.008])
def test_auto_notch_width_not_above_the_modes_damping_is_refused_naming_the_option(width):
    """Finding 3: an auto notch has its zeros at the mode's damping (0.008 for Eq. 19's
    3215 Hz mode), so a notch_width (its pole damping) at or below it is no notch: the
    message names notch_width, auto_notch, the mode and its damping (before: notch()'s
    'notch zero damping < pole damping', about dampings the user never gave)."""
    from fts_tool.tuning.pid import tune_pid

    with pytest.raises(InputError, match=r"^notch_width: expected a notch width above the "
                       r"damping 0\.008 of the plant's mode at 3215 Hz that auto_notch "
                       rf"notches, found {width}$"):
        tune_pid(_eq19_plant(), auto_notch=True, notch_width=width, **NO_BLOCKS)


@pytest.mark.parametrize("width", [0.0, -0.1, 2.5, float("nan")])
def test_notch_width_outside_its_range_is_refused_at_the_option(width):
    from fts_tool.tuning.pid import tune_pid

    with pytest.raises(InputError, match=r"^notch_width: expected a notch width"):
        tune_pid(_eq19_plant(), notch_hz=[3000.0], notch_width=width, **NO_BLOCKS)


def test_a_narrow_notch_width_does_not_turn_an_infeasible_pid_into_an_input_error():
    """Finding 3: without notches, an infeasible PID's hint tried auto notches of the given
    (Python-only) notch_width and raised notch()'s InputError instead of the infeasibility."""
    from fts_tool.errors import InfeasibleError
    from fts_tool.tuning.pid import tune_pid

    with pytest.raises(InfeasibleError):
        tune_pid(_eq19_plant(), crossover_hz=1500.0, notch_width=0.005, **NO_BLOCKS)


def test_an_frf_left_with_one_line_below_nyquist_is_an_input_error():
    """Finding 4: lines at 100, 200 and 40000 Hz sampled at 350 Hz keep only the 100 Hz
    line below 0.999 of the 175 Hz Nyquist frequency: an IndexError before."""
    from fts_tool.tuning.pid import tune_pid

    f = np.array([100.0, 200.0, 40e3])
    h = 1 / (2j * np.pi * f)
    p = parse_artefact({"schema": "fts.plant/2", "frf": {
        "freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}}, "plant")
    with pytest.raises(InputError, match=r"frf: expected at least 2 FRF lines below 0\.999 of "
                       r"the Nyquist frequency 175 Hz of sample_rate_hz 350 Hz, found 1"):
        tune_pid(p, use_frf=True, open_loop_integrators=1, crossover_hz=150.0,
                 sample_rate_hz=350.0, dob_cutoff_hz=None, ff_cutoff_hz=None)


def _quad(w, z):
    return np.array([1.0, 2 * z * w, w * w])


def _brute_first_mode_damping(num, den, gains):
    """max over ``gains`` of the first mode's damping of the IFF loop, beta = 0: the roots
    of s D_f g_inf + K N_f (numpy's roots, one gain at a time)."""
    g = num[0] / den[0]
    best = (-2.0, 0.0)
    for k in gains:
        r = np.roots(np.polyadd(np.polymul([1.0, 0.0], den) * g, k * num))
        if np.any(r.real >= 0):
            continue
        cx = r[r.imag > 1e-9 * np.abs(r)]
        z = 1.0 if cx.size == 0 else float(-cx[np.argmin(np.abs(cx))].real
                                              / abs(cx[np.argmin(np.abs(cx))]))
        best = max(best, (z, k))
    return best


@pytest.mark.parametrize("hz", [(600.0, 1000.0, 4000.0, 5000.0), (0.5, 1.0, 3.0, 4.0),
                                (60e3, 100e3, 300e3, 400e3)])
def test_max_damping_gain_of_a_two_mode_force_channel(hz):
    """Finding 5: the gain grid was centred on sqrt(|D_f(0)/d_0|), for two modes the product
    of their natural frequencies (rad^2/s^2): at kHz modes the grid began three decades
    above the optimum, and the first mode's damping found was 0.037 for 0.35."""
    from fts_tool.lti import ForceLoopPlant, Tf
    from fts_tool.tuning.iff import max_damping_gain

    wz1, wp1, wz2, wp2 = (2 * np.pi * f for f in hz)
    den = np.polymul(_quad(wp1, 0.01), _quad(wp2, 0.01))
    num = 1e7 * np.polymul(_quad(wz1, 0.01), _quad(wz2, 0.01))
    fp = ForceLoopPlant(Tf([den[-1]], den), Tf(num, den))
    k, z = max_damping_gain(fp, 0.0)
    # 5001 gains over seven decades: 0.32 % apart, about the first mode's optimum
    z_ref, k_ref = _brute_first_mode_damping(num, den, np.geomspace(1e-3 * wp1, 1e4 * wp1,
                                                                    5001))
    assert z >= z_ref - 1e-6
    assert z == pytest.approx(z_ref, abs=1e-4)
    assert k == pytest.approx(k_ref, rel=5e-3)


@pytest.mark.parametrize("objective", ["integal", "Crossover", ""])
def test_refine_and_objective_value_refuse_an_unknown_objective(objective):
    """Finding 8: any objective but "integral" was taken as "crossover" by objective_value,
    while the refinement's subproblem maximised ki for it: a typo mixed both silently."""
    from fts_tool.tuning.design import lp_stage
    from fts_tool.tuning.refine import objective_value, refine

    problem = _problem(*INTEGRATOR, crossover_hz=5.0)
    start = lp_stage(problem).evaluation
    match = rf"^objective: unknown objective '{objective}'; expected one of: integral, crossover$"
    with pytest.raises(InputError, match=match):
        objective_value(problem, start, objective)
    with pytest.raises(InputError, match=match):
        refine(problem, start, objective)


def test_diagnose_names_a_family_whose_removal_leaves_the_lp_unbounded():
    """Finding 9: max x subject to 'low' (x >= 2) and 'high' (x <= 1) is infeasible; without
    'high' the rest is feasible but unbounded (x >= 2 alone), without 'low' it is x = 1.
    Either family alone makes the constraints feasible, so both are named; 'high' (what
    bounds the gain, like l1) was not."""
    from fts_tool.tuning.lp import diagnose

    rows = {"low": (np.array([[-1.0]]), np.array([-2.0])),
            "high": (np.array([[1.0]]), np.array([1.0]))}
    text = diagnose(rows, np.array([1.0]))
    assert text.startswith("the binding constraint family is low or high;")


def test_diagnose_of_an_lp_no_single_family_explains():
    """x >= 2, x >= 3, x <= 1, x <= 0: dropping any one family leaves it infeasible."""
    from fts_tool.tuning.lp import diagnose

    rows = {"low": (np.array([[-1.0]]), np.array([-2.0])),
            "low again": (np.array([[-1.0]]), np.array([-3.0])),
            "high": (np.array([[1.0]]), np.array([1.0])),
            "high again": (np.array([[1.0]]), np.array([0.0]))}
    assert diagnose(rows, np.array([1.0])).startswith("no single constraint family")
