"""A loop-shaping start for the refinement where the paper's LP has none.

The LP of Eq. 11 keeps L beyond the line l2 at every frequency up to the crossover. A loop
that is only conditionally stable cannot: with a double integrator in the plant (a voice
coil, a hard-disk arm), the PID's integrator makes L ~ ki b/(j w)^3 at low frequency, on the
positive imaginary axis for ki > 0, on the wrong side of l2, so the LP's optimum has ki <= 0
at any crossover. Such loops still meet the true specs (the phase crossing below the
crossover, where |L| >> 1, has a gain margin of |L| >= g), and the refinement
(:mod:`~fts_tool.tuning.refine`) climbs from any design that meets them.

This module finds one by classical loop shaping. Since C = basis @ rho is linear in the
PID's parameters (Eq. 9), three real equations fix them: at a target crossover w_t the loop
is L(j w_t) = -e^{j phi_t} (unit gain, phase margin phi_t), and the integral corner sits a
factor beta below it (ki = kp w_t / beta). A small ladder of (w_t, phi_t, beta) is tried, each
design checked exactly on every plant (:func:`~fts_tool.tuning.design.evaluate`); the feasible
one with the largest integral gain is the start.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .design import Evaluation, Problem, evaluate

__all__ = ["shaped_start", "CROSSOVER_RATIOS", "PHASE_LEADS_DEG", "INTEGRAL_RATIOS"]

Array = NDArray[np.float64]

CROSSOVER_RATIOS = (1.1, 1.4, 2.0, 3.0)  # w_t over the crossover spec
PHASE_LEADS_DEG = (8.0, 20.0, 35.0)  # phi_t over the phase-margin spec
INTEGRAL_RATIOS = (5.0, 12.0, 30.0)  # w_t over the integral corner
MAX_FEASIBLE = 3  # feasible designs collected before the ladder stops


def _shaped(problem: Problem, w_t: float, phi_t: float, beta: float) -> Array | None:
    """The PID parameters (scaled as the problem's rho) with L(j w_t) = -e^{j phi_t} on the
    first plant and ki = kp w_t / beta; None when the equations are singular."""
    dp = problem.plants[0]
    row = dp.basis(problem.structure, np.array([w_t]))[0]
    target = -np.exp(1j * phi_t)
    # Re and Im of row @ rho = target, and ki - kp w_t / beta = 0
    a = np.array([row.real, row.imag, [-w_t / beta, 1.0, 0.0]])
    b = np.array([target.real, target.imag, 0.0])
    try:
        rho = np.linalg.solve(a, b)
    except np.linalg.LinAlgError:
        return None
    return rho if np.all(np.isfinite(rho)) and rho[1] > 0 else None


def shaped_start(problem: Problem) -> Evaluation | None:
    """A design of the PID structure that meets every spec, by loop shaping (module doc);
    None if no rung of the ladder does (or the structure is not a PID).

    Rungs whose target crossover reaches 0.45 of the first plant's Nyquist frequency are
    not tried; at most :data:`MAX_FEASIBLE` feasible designs are collected.

    Parameters
    ----------
    problem : Problem
        The design problem; the first plant's crossover and phase-margin specs (both set)
        place the ladder, and every plant checks each rung (strict specs).

    Returns
    -------
    Evaluation or None
        The feasible design of largest integral gain found, or None.
    """
    s = problem.structure
    if s.kind != "pid":
        return None
    spec = problem.plants[0].specs
    assert spec.crossover_hz is not None and spec.phase_margin_deg is not None
    found: list[Evaluation] = []
    for ratio in CROSSOVER_RATIOS:
        w_t = 2 * np.pi * spec.crossover_hz * ratio
        if w_t >= 0.45 * problem.plants[0].view.nyquist_rad_s:
            break
        for lead in PHASE_LEADS_DEG:
            phi_t = np.radians(min(spec.phase_margin_deg + lead, 85.0))
            for beta in INTEGRAL_RATIOS:
                rho = _shaped(problem, w_t, phi_t, beta)
                if rho is None:
                    continue
                ev = evaluate(problem, rho)
                if ev.feasible:
                    found.append(ev)
                    break  # a wider integral corner only lowers ki at this rung
            if len(found) >= MAX_FEASIBLE:
                break
        if len(found) >= MAX_FEASIBLE:
            break
    if not found:
        return None
    return max(found, key=lambda e: float(e.rho[s.integral_index]))
