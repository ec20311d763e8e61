"""Beyond the LP's inner approximation: sequential linear programming on the true specs.

The LP of Eq. 11 keeps L(jw) on one side of the fixed lines l1 and l2 at every frequency,
which is sufficient for the margins but far from necessary: the true constraints only concern
the gain crossovers (phase margin), the phase crossings (gain margin), the lowest crossover
and, for robustness, |1 + L| >= 1/Ms everywhere. Starting from a design that meets them (the
LP's), each iteration linearises them at the current loop and solves an LP inside a trust
region (sequential LP; the convex-concave procedure for the modulus margin):

- at every gain crossover w_c (|L| = 1), the phase margin pm = arg(-L(w_c)) with w_c moving
  with the parameters (implicit function: dw_c = -Re(dlogL) / Re(dlogL/dw)), kept beyond
  +-phi_m on the side where it is;
- at every phase crossing w_p (L on the negative real axis), log|L(w_p)| with
  dw_p = -Im(dlogL) / Im(dlogL/dw), kept beyond +-log g_m on the side where it is;
- the lowest crossover, and |L| >= 1 below the crossover spec (tangent lines);
- |1 + L| >= 1/Ms at every grid frequency (tangent lines, an inner approximation).

Every candidate is re-checked on the exact loops (:func:`~fts_tool.tuning.design.evaluate`)
and accepted only if it meets every spec and improves the objective (with a backtracking line
search toward the current point), so every iterate is a design that meets its specs; the
trust region shrinks when a step fails and grows when it succeeds. The result is a local
optimum of the true problem near the LP's design.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..lti import LoopResult, LoopSpecs
from .design import DesignPlant, Evaluation, Problem, Stage, evaluate, gain_bound_grid
from .lp import gain_bound_rows, magnitude_rows, sensitivity_rows
from .solver import solve_small_lp

__all__ = ["refine", "objective_value", "OBJECTIVES"]

OBJECTIVES = ("integral", "crossover")

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

_H = 1e-6  # relative step of the frequency derivative of log L
# how far inside the acceptance specs the linearised constraints aim (relative; deg for PM)
_AIM = {"gain_margin": 2e-3, "phase_margin_deg": 0.1, "crossover_hz": 2e-3,
        "max_sensitivity": 2e-3}


@dataclass
class _Lin:
    """Blocks of rows a x <= b of the linearised problem (x the scaled parameters)."""

    a: list[Array]
    b: list[Array]

    def add(self, a: Array, b: float | Array) -> None:
        """One row (a 1-D) or a block of rows (a 2-D); rows that are not finite are dropped."""
        aa = np.atleast_2d(np.asarray(a, float))
        bb = np.atleast_1d(np.asarray(b, float))
        keep = np.all(np.isfinite(aa), axis=1) & np.isfinite(bb)
        self.a.append(aa[keep])
        self.b.append(bb[keep])


def objective_value(problem: Problem, ev: Evaluation, objective: str) -> float:
    """ki, or the lowest crossover relative to its spec (worst plant).

    Parameters
    ----------
    problem : Problem
        The design problem (structure and plants' crossover specs).
    ev : Evaluation
        A checked design.
    objective : {"integral", "crossover"}
        ``"integral"``: the integral gain; ``"crossover"``: the worst plant's lowest gain
        crossover over its spec (a spec of None counts as 1 Hz).

    Returns
    -------
    float
        ki (the structure's integral parameter, unscaled), or min over plants of
        w_c,lowest/(2 pi f_c,spec), dimensionless (0 for a plant without a gain crossover).

    Raises
    ------
    InputError
        An ``objective`` not in :data:`OBJECTIVES`.
    """
    if objective not in OBJECTIVES:
        # run_design checks it first, but refine and this function are public: a typo must
        # not be read as "crossover" here while the subproblem maximises ki
        raise InputError(f"unknown objective {objective!r}; expected one of: "
                         f"{', '.join(OBJECTIVES)}", where="${objective}")
    if objective == "integral":
        return float(ev.rho[problem.structure.integral_index])
    ratios = []
    for dp, r in zip(problem.plants, ev.results, strict=True):
        wc = r.margins.gain_crossovers_rad_s
        spec = dp.specs.crossover_hz or 1.0
        ratios.append(float(np.min(wc)) / (2 * np.pi * spec) if wc.size else 0.0)
    return min(ratios)


def _dlog(problem: Problem, dp: DesignPlant, w: float, x: Array
          ) -> tuple[complex, CArray, complex]:
    """L, dlogL/dx (per scaled parameter) and dlogL/dw at one frequency."""
    pts = np.array([w * (1 - _H), w, w * (1 + _H)])
    basis = dp.basis(problem.structure, pts) / problem.scale
    loops = basis @ x
    dldx = basis[1] / loops[1]
    dldw = np.log(loops[2] / loops[0]) / (2 * _H * w)
    return complex(loops[1]), np.asarray(dldx, dtype=complex), complex(dldw)


def _aimed(problem: Problem, dp: DesignPlant) -> LoopSpecs:
    """What the linearised constraints aim at: a little inside what an iterate must meet,
    so that a step along an active constraint is not lost to the constraint's curvature."""
    s = problem.design_specs(dp.specs)
    return LoopSpecs(
        None if s.gain_margin is None else s.gain_margin * (1 + _AIM["gain_margin"]),
        None if s.phase_margin_deg is None else s.phase_margin_deg + _AIM["phase_margin_deg"],
        None if s.crossover_hz is None else s.crossover_hz * (1 + _AIM["crossover_hz"]),
        None if s.max_sensitivity is None
        else s.max_sensitivity * (1 - _AIM["max_sensitivity"]))


def _crossing_rows(problem: Problem, dp: DesignPlant, r: LoopResult, x: Array,
                   lin: _Lin, crossover_target: float | None) -> None:
    """Linearised phase margins, gain margins and lowest crossover of one plant."""
    spec = _aimed(problem, dp)
    m = r.margins
    wcs = m.gain_crossovers_rad_s
    for k, wc in enumerate(wcs):
        loop, dldx, dldw = _dlog(problem, dp, float(wc), x)
        if abs(dldw.real) < 1e-300:
            continue
        dw = -dldx.real / dldw.real
        if spec.phase_margin_deg is not None:
            dpm = dldx.imag + dldw.imag * dw
            pm = float(np.angle(-loop))
            side = 1.0 if pm >= 0 else -1.0  # |pm| >= phi on the side the crossing is
            aim = min(np.radians(spec.phase_margin_deg), side * pm)  # feasible at x
            lin.add(-side * dpm, side * pm - aim - side * dpm @ x)
        if k == 0 and crossover_target is not None:
            # lowest crossover >= target, in units of the target
            lin.add(-dw / crossover_target, (wc - crossover_target) / crossover_target
                    - (dw / crossover_target) @ x)
    if spec.gain_margin is None:
        return
    log_g = np.log(spec.gain_margin)
    for wp in m.phase_crossovers_rad_s:
        loop, dldx, dldw = _dlog(problem, dp, float(wp), x)
        if abs(dldw.imag) < 1e-300:
            continue
        dw = -dldx.imag / dldw.imag
        dl = dldx.real + dldw.real * dw
        level = float(np.log(abs(loop)))
        side = 1.0 if level > 0 else -1.0
        # side * (level + dl (x' - x)) >= log g (or what x already holds, if less)
        lin.add(-side * dl, side * level - min(log_g, side * level) - side * dl @ x)


def _pointwise_rows(problem: Problem, dp: DesignPlant, x: Array, radius: Array, lin: _Lin,
                    below_rad_s: float | None) -> None:
    """Tangent lines: |1 + L| >= 1/Ms everywhere, |L| >= 1 below ``below_rad_s``.

    A row that no step inside the trust region can make active (|L| moves by at most
    |basis| @ radius) is left out: it cannot change the solution, and the LP stays small.
    """
    basis = dp.design_basis(problem.structure) / problem.scale
    loop = basis @ x
    reach = np.abs(basis) @ radius
    spec = _aimed(problem, dp)
    if spec.max_sensitivity is not None:
        dist = np.abs(1 + loop)
        near = dist - reach < 1 / spec.max_sensitivity
        # aim at 1/Ms, or at the distance x already keeps if that is less
        bound = 1 / np.minimum(1 / spec.max_sensitivity, dist[near])
        lin.add(*sensitivity_rows(basis[near], loop[near], bound))
    if below_rad_s is not None:
        low = (dp.omega <= below_rad_s) & (np.abs(loop) - reach < 1)
        lin.add(*magnitude_rows(basis[low], loop[low]))


def _sector_rows(problem: Problem, dp: DesignPlant, x: Array, r: LoopResult, lin: _Lin
                 ) -> None:
    """Where new crossings would break a margin, keep each point on its side (tangent lines).

    Above the lowest crossover, a point within phi_m of -1's direction stays inside (or
    outside) the unit circle, and a point within 15 deg of the negative real axis stays
    inside 1/g_m (or outside g_m) - the crossings the linearisation at existing crossings
    cannot see coming.
    """
    spec = problem.design_specs(dp.specs)
    wcs = r.margins.gain_crossovers_rad_s
    if not wcs.size:
        return
    above = dp.omega > float(np.min(wcs)) * 1.001
    basis = (dp.basis(problem.structure, dp.omega[above]) / problem.scale)
    loop = basis @ x
    mag = np.abs(loop)
    v = loop / np.maximum(mag, 1e-300)
    dev = np.abs(np.angle(-loop))  # angle from the negative real axis
    proj = np.asarray((np.conj(v)[:, None] * basis).real, dtype=float)
    if spec.phase_margin_deg is not None:
        sector = dev < np.radians(spec.phase_margin_deg)
        inside = sector & (mag < 1)
        outside = sector & (mag >= 1)
        lin.add(proj[inside], np.ones(int(inside.sum())))
        lin.add(-proj[outside], -np.ones(int(outside.sum())))
    if spec.gain_margin is not None:
        g = spec.gain_margin
        axis = dev < np.radians(15.0)
        small = axis & (mag <= 1 / g)
        large = axis & (mag >= g)
        lin.add(proj[small], np.full(int(small.sum()), 1 / g))
        lin.add(-proj[large], -np.full(int(large.sum()), g))


def _subproblem(problem: Problem, cur: Evaluation, delta: float, objective: str,
                ki_floor: float | None = None) -> Array | None:
    """Solve the LP linearised at ``cur`` within the trust region; the new scaled x."""
    x = cur.rho * problem.scale
    n = x.size
    lin = _Lin([], [])
    crossover = objective == "crossover"
    radius = delta * (np.abs(x) + 0.05 * np.max(np.abs(x)))
    for dp, r in zip(problem.plants, cur.results, strict=True):
        spec = problem.design_specs(dp.specs)
        target = 2 * np.pi * spec.crossover_hz if spec.crossover_hz else None
        lowest = r.margins.gain_crossovers_rad_s
        below = (0.99 * float(np.min(lowest)) if crossover and lowest.size else target)
        _crossing_rows(problem, dp, r, x, lin, target)
        _pointwise_rows(problem, dp, x, radius, lin, below)
    if problem.max_controller_gain is not None:
        dp = problem.plants[0]
        w = gain_bound_grid(problem, dp.omega)
        lin.add(*gain_bound_rows(dp.controller_basis(problem.structure, w) / problem.scale,
                                 problem.max_controller_gain))
    if crossover and ki_floor is not None:
        # a higher crossover is not bought with the integral action: ki stays at least
        # what the start had
        k = problem.structure.integral_index
        row = np.zeros(n)
        row[k] = -1.0
        lin.add(row, -ki_floor * problem.scale[k])
    A = np.vstack(lin.a)
    b = np.concatenate(lin.b)
    lin_rows = A.shape[0]
    # solve for the step in trust-region units, y = (x' - x)/radius in [-1, 1]: the LP is
    # then well scaled whatever the parameters' magnitudes have become
    A, b = A * radius, b - A @ x
    if crossover:
        A, b, c = _crossover_epigraph(problem, cur, x, radius, A, b)
    else:
        c = np.zeros(n)
        c[problem.structure.integral_index] = radius[problem.structure.integral_index]
    m = A.shape[1]
    always = np.zeros(A.shape[0], dtype=bool)
    always[lin_rows:] = True  # the epigraph rows, when there are any
    lp = solve_small_lp(c, A, b, [(-1.0, 1.0)] * n + [(None, None)] * (m - n), always=always)
    if lp.x is None or lp.group == "error":
        return None
    return x + radius * lp.x[:n]


def _crossover_epigraph(problem: Problem, cur: Evaluation, x: Array, radius: Array,
                        A: Array, b: Array) -> tuple[Array, Array, Array]:
    """maximise t with (lowest crossover of each plant)/(its spec) >= t, linearised
    (rows in the step y of the trust region, x' = x + radius y)."""
    n = x.size
    rows, rhs = [np.hstack([A, np.zeros((A.shape[0], 1))])], [b]
    for dp, r in zip(problem.plants, cur.results, strict=True):
        wcs = r.margins.gain_crossovers_rad_s
        if not wcs.size:
            continue
        w0 = float(np.min(wcs))
        _, dldx, dldw = _dlog(problem, dp, w0, x)
        dw = -dldx.real / dldw.real
        ref = 2 * np.pi * (dp.specs.crossover_hz or 1.0)
        # t <= (w0 + dw radius y)/ref
        rows.append(np.hstack([-dw * radius / ref, [1.0]])[None, :])
        rhs.append(np.array([w0 / ref]))
    c = np.zeros(n + 1)
    c[n] = 1.0
    return np.vstack(rows), np.concatenate(rhs), c


def refine(problem: Problem, start: Evaluation, objective: str = "integral", *,
           max_iterations: int = 100) -> Stage:
    """Sequential LP from ``start`` (which must meet every spec) toward a local optimum, then
    (for the integral objective) the quasi-Newton polish of :mod:`~fts_tool.tuning.polish`;
    every design it keeps meets every spec.

    It stops on counts and tolerances only (the trust region below 1e-3, three steps that
    gain less than 1e-5, or ``max_iterations``), never on elapsed time: the same problem gives
    the same design on an idle and on a loaded machine.

    The trust region (relative, in the scaled parameters) starts at 0.3, shrinks by 4 when a
    subproblem fails or no step of 1, 1/2 or 1/4 toward its answer is feasible and better,
    and doubles (to at most 1) after a full step; the integral gain never falls below
    ``start``'s. The polish is restarted up to three times while it gains 1e-4 or more.

    Parameters
    ----------
    problem : Problem
        The design problem (its grids may be extended by the exact checks).
    start : Evaluation
        A feasible design (the LP's, or a loop-shaping start).
    objective : {"integral", "crossover"}
        What is maximised (:func:`objective_value`); only ``"integral"`` is polished.
    max_iterations : int
        The most sequential-LP iterations.

    Returns
    -------
    Stage
        The final evaluation, the iterations (each polish counts one), 0 grid refinements,
        the wall-clock time (s), the status ``"local optimum"`` (trust region below 1e-3) or
        ``"stopped"`` (iteration limit or stalls), no solver iteration count, and the solvers
        that ran: ``"HIGHS"`` (the subproblems, :func:`~fts_tool.tuning.solver.solve_small_lp`)
        or ``"HIGHS+SLSQP"`` (with the polish, the integral objective).

    Raises
    ------
    InputError
        An ``objective`` not in :data:`OBJECTIVES` (:func:`objective_value`).
    """
    t0 = time.perf_counter()  # reported as the stage's solve time, never a stopping rule
    cur = start
    best = objective_value(problem, cur, objective)
    ki_floor = float(start.rho[problem.structure.integral_index])
    delta, its, stalls = 0.3, 0, 0
    while its < max_iterations and delta > 1e-3:
        its += 1
        new_x = _subproblem(problem, cur, delta, objective, ki_floor)
        if new_x is None:
            delta /= 4
            continue
        x = cur.rho * problem.scale
        accepted = None
        for t in (1.0, 0.5, 0.25):
            cand = evaluate(problem, (x + t * (new_x - x)) / problem.scale)
            value = objective_value(problem, cand, objective)
            if cand.feasible and value > best * (1 + 1e-9) + 1e-300:
                accepted = (cand, value, t)
                break
        if accepted is None:
            delta /= 4
            continue
        cand, value, t = accepted
        stalls = stalls + 1 if value < best * (1 + 1e-5) else 0
        cur, best = cand, value
        delta = min(2 * delta, 1.0) if t == 1.0 else delta
        if stalls >= 3:
            break
    if objective == "integral":
        from .polish import polish  # imports this module: a function-level import

        for _ in range(3):  # restart SLSQP (a new box) while it keeps improving
            before = float(cur.rho[problem.structure.integral_index])
            cur, _ = polish(problem, cur)
            its += 1
            if cur.rho[problem.structure.integral_index] < before * (1 + 1e-4):
                break
    # the record names what solved this stage, not the LP stage's Clarabel (Stage's default)
    solver = "HIGHS+SLSQP" if objective == "integral" else "HIGHS"
    return Stage(cur, its, 0, time.perf_counter() - t0, "local optimum" if delta <= 1e-3
                 else "stopped", None, solver)
