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
