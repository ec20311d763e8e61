"""The LP of the FTS paper (Eqs. 10-11) and the other linear constraint rows: arrays in.

The PID of Eq. 9, C(s) = rho1 + rho2/s + rho3 * W s/(s + W), makes L(jw) = C(jw) P(jw) linear
in rho = (rho1, rho2, rho3) at every frequency, so the geometric margin and crossover
constraints of Eq. 11 are linear inequalities and maximising the integral gain rho2 (Eq. 10)
is a linear programme (after Sadeghpour, de Oliveira & Karimi 2012).

Geometry implemented (one consistent reading of Eq. 11 and Fig. 4, see docs/tune.md):

- l1 is the line through (-1/g_m, 0) and the unit-circle point at angle -180 deg + phi_m.
  For w > w_c, L(jw) must stay on the origin's side of l1: every later crossing of the unit
  circle has at least phi_m of phase margin and every crossing of the negative real axis is
  to the right of -1/g_m.
- l2 is the tangent to the unit circle at angle -(135 deg - phi_m/2) (gamma = pi/4 - phi_m/2
  below -90 deg, Sec. III-B). For w <= w_c, L(jw) must lie beyond l2 (which implies |L| >= 1,
  so the crossover is at least w_c); for w > w_c on the origin's side of l2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InfeasibleError, SolverError
from .solver import LpResult, solve_lp

__all__ = ["Lines", "constraint_lines", "mirrored", "margin_rows", "sensitivity_rows",
           "magnitude_rows", "gain_bound_rows", "solve_rows", "diagnose", "check_lp", "Rows"]

Rows = dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]


@dataclass(frozen=True)
class Lines:
    """The constraint lines in the Nyquist plane (Eq. 11, Fig. 4)."""

    l1_point: complex
    l1_through: complex
    l1_normal: complex  # unit normal pointing to the origin's side
    l1_offset: float  # origin's side: Re(conj(n) z) >= offset
    l2_tangent: complex  # unit vector to the tangent point; beyond l2: Re(conj(t) z) >= 1


def constraint_lines(gain_margin: float, phase_margin_deg: float) -> Lines:
    """l1 and l2 of Eq. 11 for the given gain margin (absolute) and phase margin (deg).

    Parameters
    ----------
    gain_margin : float
        g_m, absolute (not dB), > 0: l1 passes through (-1/g_m, 0).
    phase_margin_deg : float
        phi_m, deg: l1 passes through the unit-circle point at -180 deg + phi_m, and l2 is
        tangent to the unit circle at -(135 deg - phi_m/2).

    Returns
    -------
    Lines
        l1's two points, its unit normal towards the origin and offset, and the unit vector
        to l2's tangent point.
    """
    a = complex(-1.0 / gain_margin, 0.0)
    phm = math.radians(phase_margin_deg)
    b = complex(-math.cos(phm), -math.sin(phm))
    d = b - a
    n = complex(d.imag, -d.real)
    n /= abs(n)
    if (n.conjugate() * (0 - a)).real < 0:
        n = -n
    offset = (n.conjugate() * a).real
    theta = -math.radians(135.0 - phase_margin_deg / 2.0)
    return Lines(a, b, n, offset, complex(math.cos(theta), math.sin(theta)))


def mirrored(lines: Lines) -> Lines:
    """The lines reflected about the real axis (for crossovers in the upper half-plane).

    Parameters
    ----------
    lines : Lines
        The lines of :func:`constraint_lines`.

    Returns
    -------
    Lines
        Every point and direction complex-conjugated; the offset (a real number, unchanged
        by the reflection) kept.
    """
    return Lines(lines.l1_point.conjugate(), lines.l1_through.conjugate(),
                 lines.l1_normal.conjugate(), lines.l1_offset, lines.l2_tangent.conjugate())


def _along(basis: NDArray[np.complex128], u: complex | NDArray[np.complex128]
           ) -> NDArray[np.float64]:
    """Re(conj(u) * L) = sum_k Re(conj(u) * basis_k) x_k, as rows."""
    uu = np.asarray(u, dtype=complex)
    if uu.ndim:
        uu = uu[:, None]
    return np.asarray((np.conj(uu) * basis).real, dtype=float)


def margin_rows(basis: NDArray[np.complex128], lines: Lines, low: NDArray[np.bool_],
                tag: str = "") -> Rows:
    """Eq. 11 as A x <= b for L = basis @ x; ``low`` marks w <= w_c.

    Parameters
    ----------
    basis : (n, p) ndarray of complex
        L's columns on the design grid: L(j w_i) = basis[i] @ x for the p variables x.
    lines : Lines
        l1 and l2 (:func:`constraint_lines`).
    low : (n,) ndarray of bool
        True where w_i <= w_c (the crossover spec).
    tag : str
        Appended to every family's name (e.g. `` [plant label]`` with several plants).

    Returns
    -------
    Rows
        Three families (A, b), A (k, p), b (k,): ``margins (l1, above crossover)`` (origin's
        side of l1 for w > w_c), ``crossover (l2, up to crossover)`` (beyond l2 for
        w <= w_c) and ``crossover (l2, above crossover)`` (origin's side of l2 for w > w_c),
        each name followed by ``tag``.
    """
    n1 = _along(basis, lines.l1_normal)
    t2 = _along(basis, lines.l2_tangent)
    high = ~low
    return {
        # origin's side of l1 for w > wc:  n.L >= offset  ->  -n.L <= -offset
        f"margins (l1, above crossover){tag}": (-n1[high],
                                                -np.full(high.sum(), lines.l1_offset)),
        # beyond l2 for w <= wc: t.L >= 1
        f"crossover (l2, up to crossover){tag}": (-t2[low], -np.ones(low.sum())),
        # origin's side of l2 for w > wc: t.L <= 1
        f"crossover (l2, above crossover){tag}": (t2[high], np.ones(high.sum())),
    }


def sensitivity_rows(basis: NDArray[np.complex128], loop_now: NDArray[np.complex128],
                     max_sensitivity: float | NDArray[np.float64]
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """|1 + L| >= 1/Ms, made linear at the current loop (convex-concave procedure): the
    tangent half-plane Re(conj(u)(1 + L)) >= 1/Ms, u = (1 + L_now)/|1 + L_now|, lies outside
    the disk |1 + L| < 1/Ms, so it is a sufficient (inner) condition.

    Parameters
    ----------
    basis : (n, p) ndarray of complex
        L's columns on the grid (L = basis @ x).
    loop_now : (n,) ndarray of complex
        The current loop L_now on the same grid, where the constraint is linearised.
    max_sensitivity : float or (n,) ndarray of float
        Ms, the bound on |S| = 1/|1 + L| (absolute), one for all points or one per point.

    Returns
    -------
    A : (n, p) ndarray of float
        -Re(conj(u_i) basis[i]).
    b : (n,) ndarray of float
        Re(conj(u_i)) - 1/Ms, so that A x <= b is the tangent half-plane.
    """
    g = 1.0 + loop_now
    u = g / np.maximum(np.abs(g), 1e-300)
    return -_along(basis, u), np.real(np.conj(u)) - 1.0 / max_sensitivity


def magnitude_rows(basis: NDArray[np.complex128], loop_now: NDArray[np.complex128]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """|L| >= 1 made linear at the current loop: Re(conj(v) L) >= 1, v = L_now/|L_now|.

    Parameters
    ----------
    basis : (n, p) ndarray of complex
        L's columns on the grid (L = basis @ x).
    loop_now : (n,) ndarray of complex
        The current loop L_now on the same grid.

    Returns
    -------
    A : (n, p) ndarray of float
        -Re(conj(v_i) basis[i]).
    b : (n,) ndarray of float
        All -1, so that A x <= b is Re(conj(v) L) >= 1 (sufficient for |L| >= 1).
    """
    v = loop_now / np.maximum(np.abs(loop_now), 1e-300)
    return -_along(basis, v), -np.ones(loop_now.size)


def gain_bound_rows(cbasis: NDArray[np.complex128], bound: float, sides: int = 8
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """|C| <= bound by an inscribed polygon: Re(e^{-j theta_k} C) <= bound cos(pi/sides).

    theta_k = 2 pi k/sides; the polygon's vertices lie on the circle |C| = bound, so the
    rows are sufficient (conservative by at most a factor cos(pi/sides)).

    Parameters
    ----------
    cbasis : (n, p) ndarray of complex
        C's columns on the grid: C(w_i) = cbasis[i] @ x.
    bound : float
        Ku, the bound on |C| (plant input units per output unit, e.g. V/m, in the units of
        the columns).
    sides : int
        The polygon's number of sides.

    Returns
    -------
    A : (sides n, p) ndarray of float
        Re(e^{-j theta_k} cbasis[i]), k-major (all points for theta_0, then theta_1, ...).
    b : (sides n,) ndarray of float
        All bound cos(pi/sides).
    """
    rows = [_along(cbasis, np.exp(1j * 2 * np.pi * k / sides)) for k in range(sides)]
    a = np.vstack(rows)
    return a, np.full(a.shape[0], bound * np.cos(np.pi / sides))


def solve_rows(rows: Rows, objective: NDArray[np.float64]) -> LpResult:
    """max objective @ x subject to every family of rows.

    Parameters
    ----------
    rows : Rows
        Constraint families by name, each (A, b) for A x <= b, A (k, p).
    objective : (p,) ndarray of float
        The objective's coefficients (maximised).

    Returns
    -------
    LpResult
        The solver's outcome (:func:`fts_tool.tuning.solver.solve_lp`; rows normalised).
    """
    A = np.vstack([a for a, _ in rows.values()])
    b = np.concatenate([bb for _, bb in rows.values()])
    return solve_lp(objective, A, b, maximize=True)


def diagnose(rows: Rows, objective: NDArray[np.float64]) -> str:
    """Which constraint family, dropped alone, makes the LP feasible (for the message).

    The LP is solved once without each family in turn; a family counts when the rest is
    feasible: the LP without it has a solution (``solution`` or ``inaccurate``) or is
    unbounded (a family that alone bounds the integral gain, such as l1, is what conflicts
    too). A solver failure does not count.

    Parameters
    ----------
    rows : Rows
        The infeasible LP's constraint families by name.
    objective : (p,) ndarray of float
        Its objective (maximised).

    Returns
    -------
    str
        A sentence naming the families whose removal alone makes the LP feasible, joined by
        "or", with advice on the specs to relax; or that no single family explains it.
    """
    freeing = []
    for name in rows:
        rest = {k: v for k, v in rows.items() if k != name}
        if not rest:
            continue
        lp = solve_rows(rest, objective)
        # unbounded is feasible: the user needs the families in conflict, whatever bounds ki
        if lp.group != "error" or lp.status.startswith("unbounded"):
            freeing.append(name)
    if freeing:
        return ("the binding constraint family is " + " or ".join(freeing)
                + "; relax the margins (${gain_margin}, ${phase_margin_deg}) or lower "
                "${crossover_hz}")
    return ("no single constraint family explains it; lower ${crossover_hz} and relax "
            "${gain_margin}/${phase_margin_deg}")


def check_lp(lp: LpResult, rows: Rows, objective: NDArray[np.float64], what: str, *,
             explain: bool = True) -> NDArray[np.float64]:
    """The LP's solution, or the error that explains why there is none.

    Parameters
    ----------
    lp : LpResult
        The outcome of :func:`solve_rows` on ``rows`` and ``objective``.
    rows : Rows
        The LP's constraint families (for the diagnosis of an infeasible LP).
    objective : (p,) ndarray of float
        The LP's objective.
    what : str
        The controller's description for the message (e.g. "a PID of Eq. 9").
    explain : bool
        True: an infeasible LP is diagnosed with :func:`diagnose` (one more solve per
        family); False: the message says only that there is no solution.

    Returns
    -------
    (p,) ndarray of float
        The LP's solution x (the scaled variables).

    Raises
    ------
    InfeasibleError
        The specs cannot be met by ``what`` on this grid (names the binding family), or the
        LP is unbounded (nothing limits the integral gain).
    SolverError
        The solver failed or was inaccurate.
    """
    if lp.group == "error":
        if lp.status.startswith("infeasible"):
            # the diagnosis solves the LP once more per constraint family: only when the
            # message is shown, not for a probe whose failure is expected (explain=False)
            why = diagnose(rows, objective) if explain else "the LP has no solution"
            raise InfeasibleError(f"specs infeasible for {what}: {why}", where="tune")
        if lp.status.startswith("unbounded"):
            raise InfeasibleError(f"the LP for {what} is unbounded: no constraint limits the "
                                  "integral gain (the loop never reaches the negative real "
                                  "axis on the design band)", where="tune",
                                  hint="bound the controller gain (${max_controller_gain})")
        raise SolverError(f"LP solver failed ({lp.status})", where="tune")
    if lp.group == "inaccurate" or lp.x is None:
        raise SolverError(f"the LP solve was numerically inaccurate ({lp.status}); the "
                          "result is not used", where="tune",
                          hint="change ${grid_points} or ${derivative_pole_rad_s}")
    return lp.x
