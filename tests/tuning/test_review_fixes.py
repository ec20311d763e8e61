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
