"""A quasi-Newton polish of a refined design (SLSQP on the exact margins), kept only where
the exact re-check passes.

The sequential LP of :mod:`~fts_tool.tuning.refine` keeps every iterate feasible but
zig-zags along active constraints that curve (two margins active with three parameters leave
a curve of designs, which linear models only follow in short steps). SLSQP's BFGS model of
the Lagrangian follows it in a few iterations. Its iterates need not be feasible, so the
result is re-checked exactly; if it breaks a spec, the largest feasible step toward it (by
bisection) is kept instead, and nothing worse than the start is ever returned.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..lti import Margins
from .design import DesignPlant, Evaluation, Problem, evaluate
from .refine import _dlog

__all__ = ["polish"]

Array = NDArray[np.float64]

SMS_CAP = 10.0  # |S| cap that keeps SLSQP away from -1 when the design has no Ms bound


def _entries(problem: Problem, ev: Evaluation, x: Array) -> tuple[list[float], list[Array]]:
    """Scaled constraint values (>= 0 when met) and their gradients in the scaled parameters
    x, per plant: worst phase margin, worst gain margin, lowest crossover, peak sensitivity,
    stability; then the grid and gain bound. Gradients of a worst-case value are those of
    the crossing that is worst (implicit differentiation, as in the refinement)."""
    vals: list[float] = []
    grads: list[Array] = []
    zero = np.zeros(x.size)
    ms = problem.max_sensitivity or SMS_CAP
    for dp, r in zip(problem.plants, ev.results, strict=True):
        s = problem.design_specs(dp.specs)
        m = r.margins
        if s.phase_margin_deg is not None:
            _phase(problem, dp, m, x, s.phase_margin_deg, vals, grads)
        if s.gain_margin is not None:
            _gain(problem, dp, m, x, s.gain_margin, vals, grads)
        if s.crossover_hz is not None:
            wcs = m.gain_crossovers_rad_s
            ref = 2 * np.pi * s.crossover_hz
            if wcs.size:
                _, dldx, dldw = _dlog(problem, dp, float(wcs[0]), x)
                vals.append(float(wcs[0]) / ref - 1)
                grads.append(-dldx.real / dldw.real / ref)
            else:
                vals.append(-1.0)
                grads.append(zero)
        i = int(np.argmin(np.abs(1 + r.loop)))
        basis = dp.basis(problem.structure, r.omega[i:i + 1])[0] / problem.scale
        g = 1 + complex(r.loop[i])
        peak = 1 / abs(g)
        # d(1/|1 + L|) = -Re(conj(u) dL)/|1 + L|^2, u = (1 + L)/|1 + L|
        dpeak = -np.real(np.conj(g / abs(g)) * basis) * peak**2
        vals.append(1 - peak / (ms * 0.999))
        grads.append(-dpeak / (ms * 0.999))
        vals.append(1.0 if r.stable else -1.0)
        grads.append(zero)
    vals.append(1.0 if ev.resolved and ev.gain_ok else -1.0)
    grads.append(zero)
    return vals, grads


def _phase(problem: Problem, dp: DesignPlant, m: Margins, x: Array, pm_spec: float,
           vals: list[float], grads: list[Array]) -> None:
    if not m.phase_margins_deg.size:
        vals.append(180.0 / pm_spec - 1)
        grads.append(np.zeros(x.size))
        return
    j = int(np.argmin(np.abs(m.phase_margins_deg)))
    loop, dldx, dldw = _dlog(problem, dp, float(m.gain_crossovers_rad_s[j]), x)
    dw = -dldx.real / dldw.real
    side = 1.0 if np.angle(-loop) >= 0 else -1.0
    vals.append(abs(float(m.phase_margins_deg[j])) / pm_spec - 1)
    grads.append(side * (dldx.imag + dldw.imag * dw) * np.degrees(1.0) / pm_spec)


def _gain(problem: Problem, dp: DesignPlant, m: Margins, x: Array, gm_spec: float,
          vals: list[float], grads: list[Array]) -> None:
    log_g = float(np.log(gm_spec))
    if not m.gain_margins.size:
        vals.append(10.0 / log_g - 1)
        grads.append(np.zeros(x.size))
        return
    j = int(np.argmin(np.abs(np.log(m.gain_margins))))
    loop, dldx, dldw = _dlog(problem, dp, float(m.phase_crossovers_rad_s[j]), x)
    dw = -dldx.imag / dldw.imag
    level = float(np.log(abs(loop)))
    side = 1.0 if level > 0 else -1.0
    vals.append(abs(level) / log_g - 1)
    grads.append(side * (dldx.real + dldw.real * dw) / log_g)


def polish(problem: Problem, start: Evaluation, *, box: float = 0.5,
           max_iterations: int = 30) -> tuple[Evaluation, int]:
    """SLSQP from ``start`` within +-``box`` (relative) of it; the best feasible design found
    (``start`` if none is better) and the number of evaluations.

    SLSQP maximises the integral gain in the variables y, x = x0 + sc y with |y| <= 1,
    x0 = ``start.rho * problem.scale`` and sc = ``box`` (|x0| + 0.05 max |x0|), subject to
    the scaled margin, crossover and sensitivity entries being >= 0. Its answer is kept if
    it is exactly feasible with a larger integral gain; else the step toward it is bisected
    (10 halvings) and the feasible point of largest integral gain kept.

    Parameters
    ----------
    problem : Problem
        The design problem (structure, plants, specs, bounds).
    start : Evaluation
        A feasible design to start from (typically :func:`fts_tool.tuning.refine.refine`'s).
    box : float
        The half-width of the search box relative to each parameter's magnitude (plus 5 % of
        the largest), dimensionless.
    max_iterations : int
        SLSQP's iteration limit.

    Returns
    -------
    Evaluation
        The best feasible design found, never of a lower integral gain than ``start``
        (``start`` itself when nothing better is feasible).
    int
        The number of distinct exact evaluations made.
    """
    from scipy.optimize import minimize

    k = problem.structure.integral_index
    x0 = start.rho * problem.scale
    sc = box * (np.abs(x0) + 0.05 * np.max(np.abs(x0)))
    cache: dict[tuple[float, ...], tuple[Evaluation, list[float], list[Array]]] = {}

    def ev(y: Array) -> tuple[Evaluation, list[float], list[Array]]:
        key = tuple(np.round(y, 14))
        if key not in cache:
            x = x0 + sc * y
            e = evaluate(problem, x / problem.scale)
            vals, grads = _entries(problem, e, x)
            cache[key] = (e, vals, grads)
        return cache[key]

    def fun(y: Array) -> Array:
        return np.asarray(ev(y)[1])

    def jac(y: Array) -> Array:
        g = np.vstack(ev(y)[2]) * sc  # chain rule: x = x0 + sc y
        return np.nan_to_num(g, nan=0.0, posinf=0.0, neginf=0.0)

    objective_grad = np.zeros(x0.size)
    objective_grad[k] = -sc[k] / abs(x0[k])
    res = minimize(lambda y: -(x0[k] + sc[k] * y[k]) / abs(x0[k]), np.zeros(x0.size),
                   jac=lambda y: objective_grad, method="SLSQP",
                   bounds=[(-1.0, 1.0)] * x0.size,
                   constraints=[{"type": "ineq", "fun": fun, "jac": jac}],
                   options={"maxiter": max_iterations, "ftol": 1e-6})
    best = start
    target = np.clip(res.x, -1, 1)
    cand = ev(target)[0]
    if cand.feasible and cand.rho[k] > best.rho[k]:
        return cand, len(cache)
    lo, hi = 0.0, 1.0  # the largest feasible step toward SLSQP's answer
    for _ in range(10):
        mid = (lo + hi) / 2
        c = ev(mid * target)[0]
        if c.feasible:
            lo = mid
            if c.rho[k] > best.rho[k]:
                best = c
        else:
            hi = mid
    return best, len(cache)
