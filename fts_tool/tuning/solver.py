"""The one place fts calls the convex solver (cvxpy + Clarabel).

Solver statuses are mapped once, here, into three groups: ``solution``, ``inaccurate`` and
``error`` (infeasible / unbounded / solver failure), as cvxpy itself does at its boundary.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["LpResult", "solve_lp"]


@dataclass(frozen=True)
class LpResult:
    """Outcome of :func:`solve_lp`.

    ``group`` is "solution", "inaccurate" or "error"; ``status`` the solver's own word
    ("optimal", "infeasible", "unbounded", ...). ``x`` is None unless group is "solution" or
    "inaccurate".
    """

    x: NDArray[np.float64] | None
    status: str
    group: str
    solve_time_s: float
    iterations: int | None
    objective: float | None
    solver: str = "CLARABEL"


def solve_lp(c: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
             *, maximize: bool = True) -> LpResult:
    """Solve max (or min) c @ x subject to A @ x <= b.

    Rows of ``A`` are scaled to unit norm before solving, so constraints written in any units
    are equally well conditioned; the caller scales the variables.
    """
    import cvxpy as cp

    norms = np.linalg.norm(A, axis=1)
    norms[norms == 0] = 1.0
    An, bn = A / norms[:, None], b / norms
    x = cp.Variable(A.shape[1])
    objective = cp.Maximize(c @ x) if maximize else cp.Minimize(c @ x)
    problem = cp.Problem(objective, [An @ x <= bn])
    t0 = time.perf_counter()
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as err:
        return LpResult(None, f"solver error: {err}", "error", time.perf_counter() - t0,
                        None, None)
    wall = time.perf_counter() - t0
    stats = problem.solver_stats
    solve_time = float(stats.solve_time) if stats and stats.solve_time is not None else wall
    iters = int(stats.num_iters) if stats and stats.num_iters is not None else None
    status = str(problem.status)
    if status == cp.OPTIMAL:
        group = "solution"
    elif status == cp.OPTIMAL_INACCURATE:
        group = "inaccurate"
    else:
        group = "error"
    value = None if x.value is None or group == "error" else np.asarray(x.value, float)
    obj = float(problem.value) if value is not None else None
    return LpResult(value, status, group, solve_time, iters, obj)
