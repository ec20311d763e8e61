"""The one place fts calls an LP solver: cvxpy + Clarabel, and HiGHS for small LPs in bulk and
where Clarabel stalls.

Solver statuses are mapped once, here, into three groups: ``solution``, ``inaccurate`` and
``error`` (infeasible / unbounded / solver failure), as cvxpy itself does at its boundary.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["LpResult", "solve_lp", "solve_small_lp"]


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

    Clarabel (through cvxpy) first; when it is inaccurate or fails for a reason other than
    infeasibility or unboundedness, HiGHS (``scipy.optimize.linprog``) solves the same LP,
    and its answer is returned unless it fails too.

    Parameters
    ----------
    c : (p,) ndarray of float
        The objective's coefficients.
    A : (m, p) ndarray of float
        The constraint matrix (zero rows are left unscaled).
    b : (m,) ndarray of float
        The right-hand sides.
    maximize : bool
        True: maximise c @ x; False: minimise it.

    Returns
    -------
    LpResult
        x ((p,) or None), the solver's status and its group ("solution", "inaccurate",
        "error"), the solve time (s), iterations, objective value and the solver's name
        ("CLARABEL" or "HIGHS"). A cvxpy ``SolverError`` is returned as the group "error",
        not raised.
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
        # cvxpy warns "Solution may be inaccurate" beside the status OPTIMAL_INACCURATE, which
        # is mapped to the group "inaccurate" below (never used as a solution by the callers)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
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
    out = LpResult(value, status, group, solve_time, iters, obj)
    if group == "inaccurate" or (group == "error" and not status.startswith(
            ("infeasible", "unbounded"))):
        # an interior-point method can stall on rows that span many decades (a double
        # integrator's loop over a wide grid); the simplex method settles the same LP
        fallback = _highs(c, An, bn, maximize, status)
        if fallback.group != "error" or fallback.status.startswith(("infeasible", "unbounded")):
            return fallback
    return out


def _highs(c: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
           maximize: bool, first: str) -> LpResult:
    """The LP by HiGHS (scipy's linprog), after Clarabel returned ``first``."""
    from scipy.optimize import linprog

    t0 = time.perf_counter()
    res = linprog(-c if maximize else c, A_ub=A, b_ub=b, bounds=(None, None), method="highs")
    wall = time.perf_counter() - t0
    status = {0: "optimal", 2: "infeasible", 3: "unbounded"}.get(res.status, str(res.message))
    ok = res.status == 0 and res.x is not None
    x = np.asarray(res.x, float) if ok else None
    return LpResult(x, f"{status} (Clarabel: {first})", "solution" if ok else "error", wall,
                    int(res.nit or 0), float(c @ x) if x is not None else None, solver="HIGHS")


def solve_small_lp(c: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
                   bounds: list[tuple[float | None, float | None]], *,
                   always: NDArray[np.bool_] | None = None, working: int = 60,
                   rounds: int = 30) -> LpResult:
    """max c @ x subject to A @ x <= b and ``bounds``, for a few variables and many rows (the
    refinement's subproblems); rows marked ``always`` are in every working set.

    Constraint generation: with a handful of variables at most that many rows are active,
    so the LP is solved on a working set (the rows with the least slack at x = 0) and the
    rows the solution violates are added until none is; the answer is that of the full LP.
    Each small LP goes to HiGHS's dual simplex (through scipy), in milliseconds.

    Parameters
    ----------
    c : (p,) ndarray of float
        The objective's coefficients (maximised).
    A : (m, p) ndarray of float
        The constraint matrix; rows are scaled to unit norm.
    b : (m,) ndarray of float
        The right-hand sides.
    bounds : list of (float or None, float or None)
        One (lower, upper) pair per variable, None for no bound (``linprog``'s convention).
    always : (m,) ndarray of bool, optional
        Rows in every working set; None: none besides the tightest ones.
    working : int
        How many rows (least slack at x = 0) start the working set, and at most how many of
        the most violated rows are added per round.
    rounds : int
        The most working-set LPs solved; the status is "iteration limit" if the last one
        still violates rows.

    Returns
    -------
    LpResult
        ``x`` the full LP's optimum (group "solution", status "optimal"), or None with the
        group "error" and the status "infeasible", "unbounded" (of the working set's LP),
        HiGHS's message, or "iteration limit"; the solver is "HIGHS", the time s.
    """
    from scipy.optimize import linprog

    norms = np.linalg.norm(A, axis=1)
    norms[norms == 0] = 1.0
    An, bn = A / norms[:, None], b / norms
    t0 = time.perf_counter()
    active = np.zeros(An.shape[0], dtype=bool) if always is None else always.copy()
    active[np.argsort(bn)[:working]] = True
    status, x, nit = "iteration limit", None, 0
    for _ in range(rounds):
        res = linprog(-c, A_ub=An[active], b_ub=bn[active], bounds=bounds, method="highs-ds")
        nit += int(res.nit or 0)
        if res.status != 0 or res.x is None:
            status, x = {2: "infeasible", 3: "unbounded"}.get(res.status, str(res.message)), None
            break
        slack = bn - An @ res.x
        worst = np.flatnonzero(~active & (slack < -1e-9))
        if worst.size == 0:
            status, x = "optimal", np.asarray(res.x, float)
            break
        active[worst[np.argsort(slack[worst])[:working]]] = True
    wall = time.perf_counter() - t0
    ok = x is not None
    return LpResult(x, status, "solution" if ok else "error", wall, nit,
                    float(c @ x) if x is not None else None, solver="HIGHS")
