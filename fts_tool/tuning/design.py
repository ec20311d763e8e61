"""The feedback design problem: plants, structure, specs, and the LP stage of the FTS paper.

A :class:`Problem` holds one controller structure (:mod:`~fts_tool.tuning.structures`) and
one or more :class:`DesignPlant` (a plant as the loop sees it, continuous or sampled, with its
own specs and grids). :func:`evaluate` checks a parameter vector on the *exact* loops (the
same :func:`fts_tool.lti.analyse_loop` verification uses, so the design is judged on the loop
that runs). :func:`lp_stage` is the paper's LP (Eqs. 10-11) on every plant at once
(multimodel constraints), with two additions that make it safe:

- the grid is refined automatically around every frequency where the exact check finds a
  spec broken between grid points, and the LP solved again; a design that still breaks a spec
  is refused with the spec named (never returned);
- a modulus-margin bound (|S| <= Ms) and a controller-gain bound (|C| <= Ku above a
  frequency) are linear constraints too (tangent lines of the convex-concave procedure, an
  inscribed polygon).

The design aims a hair inside every spec (:data:`BACK_OFF`) so that a design touching a
constraint is not refused, or failed by a verification on another grid, for rounding.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InfeasibleError, InputError
from ..lti import (
    DTf,
    LoopResult,
    LoopSpecs,
    PlantView,
    Tf,
    analyse_loop,
    controller_as_run,
    discretize,
    frequency_grid,
    tustin_s,
)
from .lp import (
    Rows,
    check_lp,
    constraint_lines,
    gain_bound_rows,
    margin_rows,
    mirrored,
    sensitivity_rows,
    solve_rows,
)
from .structures import Structure

__all__ = ["DesignPlant", "Problem", "Evaluation", "Stage", "evaluate", "lp_stage",
           "gain_bound_grid",
           "BACK_OFF", "MAX_GRID_REFINEMENTS"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

# relative (gain margin, crossover, Ms) and absolute (phase margin, deg) back-off of the design
BACK_OFF = {"gain_margin": 5e-4, "crossover_hz": 5e-4, "phase_margin_deg": 0.02,
            "max_sensitivity": 5e-4}
ROUNDING = 1e-6  # relative shortfall a touching LP design may show between grid points
MAX_GRID_REFINEMENTS = 6
MAX_CCP_ITERATIONS = 8


@dataclass
class DesignPlant:
    """One plant of the set: how the loop sees it, its specs, its design and check grids."""

    label: str
    view: PlantView
    specs: LoopSpecs
    omega: Array
    check: Array
    prewarp_hz: float | None = None
    method: str = "tustin"
    _check_values: CArray | None = field(default=None, repr=False)
    _basis: CArray | None = field(default=None, repr=False)
    _basis_key: tuple[int, int] | None = field(default=None, repr=False)

    def controller_basis(self, structure: Structure, w: Array) -> CArray:
        """F phi_i on ``w`` as the loop runs them: C = controller_basis @ rho.

        Continuous: at s = j w. Sampled with Tustin: at the Tustin image of e^{j w T}, where
        C(s) is exactly the discretised block. Sampled with ZOH: each basis function
        discretised (the ZOH equivalent is linear in the parameters too).
        """
        w = np.asarray(w, float)
        if not self.view.sampled:
            return structure.basis(1j * w)
        fs = self.view.sample_rate_hz
        assert fs is not None
        if self.method == "tustin":
            return structure.basis(tustin_s(w, fs, self.prewarp_hz))
        cols = [discretize(t, fs, "zoh").response(w) for t in structure.basis_tfs()]
        return np.asarray(np.stack(cols, axis=-1), dtype=complex)

    def basis(self, structure: Structure, w: Array, plant: CArray | None = None) -> CArray:
        """F phi_i P on ``w``: L = basis @ rho."""
        p = self.view.response(w) if plant is None else plant
        return np.asarray(self.controller_basis(structure, w) * p[:, None], dtype=complex)

    def design_basis(self, structure: Structure) -> CArray:
        """:meth:`basis` on the design grid (cached until the grid is refined)."""
        key = (id(structure), self.omega.size)
        if self._basis_key != key:
            self._basis = self.basis(structure, self.omega)
            self._basis_key = key
        assert self._basis is not None
        return self._basis

    @property
    def check_values(self) -> CArray:
        """The plant on the check grid (computed once)."""
        if self._check_values is None:
            self._check_values = self.view.response(self.check)
        return self._check_values

    mirrored: bool = False

    def extend(self, up: bool) -> bool:
        """Add a decade above (or below) both grids of a model plant, up to Nyquist for a
        sampled loop; False when the grid cannot grow (an FRF, the Nyquist frequency, or
        three decades added already)."""
        if self.view.use_frf or self.view.model is None:
            return False
        lo, hi = self.check[0], self.check[-1]
        if up:
            top = min(hi * 10, 0.999 * self.view.nyquist_rad_s)
            if top <= hi * 1.01 or hi > 1e3 * self.omega_top0:
                return False
            band = (hi, top)
        else:
            if lo < 1e-3 * self.omega_bottom0:
                return False
            band = (lo / 10, lo)
        f = np.array(band) / (2 * np.pi)
        new = frequency_grid(f[0], f[1], 800, [self.view.model], per_mode=2000)
        self.check = np.unique(np.concatenate([self.check, new]))
        self.omega = np.unique(np.concatenate([self.omega, new[::2]]))
        self._check_values = None
        self._basis_key = None
        return True

    def __post_init__(self) -> None:
        self.omega_top0 = float(self.check[-1])
        self.omega_bottom0 = float(self.check[0])

    def refine_at(self, omegas: list[float], whole_check: bool) -> None:
        """Add design points around ``omegas`` (rad/s), or the whole check grid."""
        parts = [self.omega]
        if whole_check:
            parts.append(self.check)
        lo, hi = self.check[0], self.check[-1]
        edge_too = whole_check
        for w in omegas:
            if np.isfinite(w) and lo < w < hi:
                parts.append(np.clip(np.geomspace(w / 1.03, w * 1.03, 81), lo, hi))
            elif np.isfinite(w) and w >= hi:
                edge_too = True
        if edge_too and self.view.sampled and not self.view.use_frf:
            # a spec broken at the Nyquist frequency (or an unstable loop), where the sampled
            # loop is real and may cross the negative real axis (lti.edge): rows up to a hair
            # below it (where the Tustin image of the basis is still finite; L is even there)
            edge = self.view.nyquist_rad_s * (1 - 1e-6)
            parts.append(np.geomspace(min(hi, edge / 1.03), edge, 41))
        self.omega = np.unique(np.concatenate(parts))


@dataclass
class Problem:
    """What to design: a structure for every plant, with the robustness bounds."""

    structure: Structure
    plants: list[DesignPlant]
    max_sensitivity: float | None = None
    max_controller_gain: float | None = None
    controller_gain_above_rad_s: float | None = None
    discretization: str = "tustin"
    scale: Array = field(default_factory=lambda: np.ones(1))
    accept_times: float = 1.0  # back-off (multiples of BACK_OFF) a design must meet
    line_times: float = 2.0  # back-off the LP's lines aim at
    paper_lines: bool = True  # all of Eq. 11, or without l2's bound above the crossover

    def __post_init__(self) -> None:
        # Eq. 11 also keeps L inside l2 above the crossover, pinning |L| near 1 at w_c: with
        # several plants that leaves no room for any spread in gain, so with several plants
        # the crossover is bounded from below only, as the specs ask
        self.paper_lines = len(self.plants) == 1
        self.rescale()

    def rescale(self) -> None:
        """Scale the variables so that every basis column is O(1) at the nominal plant's
        crossover spec (the LP and the trust regions are conditioned by it)."""
        nominal = self.plants[0]
        wc = np.array([2 * np.pi * (nominal.specs.crossover_hz or 1.0)])
        col = np.abs(nominal.basis(self.structure, wc)[0])
        if not np.all(np.isfinite(col)) or np.any(col == 0):
            raise InputError("the plant response is zero or not finite at the crossover "
                             "frequency", where="${plant}")
        self.scale = col

    def design_specs(self, specs: LoopSpecs, times: float | None = None) -> LoopSpecs:
        """``specs`` with ``times`` (default :attr:`accept_times`) the back-off of
        :data:`BACK_OFF`, and the Ms bound. ``times=0`` is the specs as given, less a
        rounding tolerance of :data:`ROUNDING` (the paper's LP design touches its constraints,
        and between grid points the exact loop may fall short by far less than any
        measurement resolves); a negative ``times`` is the specs exactly."""
        t = self.accept_times if times is None else times
        if t > 0:
            b = {k: v * t for k, v in BACK_OFF.items()}
        elif t == 0:  # the specs less the rounding tolerance
            b = {k: -ROUNDING * (50.0 if k == "phase_margin_deg" else 1.0) for k in BACK_OFF}
        else:  # exactly the specs (the paper's lines)
            b = dict.fromkeys(BACK_OFF, 0.0)
        ms = self.max_sensitivity
        return LoopSpecs(
            gain_margin=None if specs.gain_margin is None
            else specs.gain_margin * (1 + b["gain_margin"]),
            phase_margin_deg=None if specs.phase_margin_deg is None
            else specs.phase_margin_deg + b["phase_margin_deg"],
            crossover_hz=None if specs.crossover_hz is None
            else specs.crossover_hz * (1 + b["crossover_hz"]),
            max_sensitivity=None if ms is None else ms * (1 - b["max_sensitivity"]))


    def controller(self, rho: Array, view: PlantView) -> Tf | DTf:
        """The controller as the loop of ``view`` runs it."""
        c = self.structure.tf(rho)
        prewarp = self.plants[0].prewarp_hz
        return controller_as_run(c, view, self.discretization, prewarp)


@dataclass
class Evaluation:
    """A parameter vector checked exactly on every plant's loop."""

    rho: Array
    results: list[LoopResult]
    gain_ok: bool
    strict: bool  # checked against the backed-off design specs
    resolved: bool = True  # every plant's grid reaches where |L| is small

    @property
    def feasible(self) -> bool:
        """Stable, every spec met on every plant, the controller-gain bound held, and the
        grid reaching where the loop gain is small (else crossings could hide above it)."""
        return self.resolved and self.gain_ok and all(r.meets_specs for r in self.results)

    def violations(self, labels: list[str]) -> list[str]:
        """'plant: phase margin 43 deg < 50 deg at 612 Hz', ... for the message."""
        out = []
        for label, r in zip(labels, self.results, strict=True):
            prefix = f"{label}: " if len(labels) > 1 else ""
            if r.undecided:
                out.append(f"{prefix}closed-loop stability undecided: {r.undecided}")
            elif not r.stable:
                out.append(f"{prefix}closed loop unstable")
            out += [prefix + v.describe() for v in r.violations]
        if not self.gain_ok:
            out.append("controller gain above the bound (max_controller_gain)")
        if not self.resolved:
            out.append("the loop gain is not small at the top of the analysed band (the "
                       "plant's FRF or the Nyquist frequency ends there), so crossings above "
                       "it cannot be checked")
        return out


def _resolved(dp: DesignPlant, c: Tf | DTf) -> bool:
    """Extend the check grid until |L| is small at its top and large (or flat) at its
    bottom, so every crossing is on it; False if it cannot be."""
    for _ in range(4):
        ends = c.response(dp.check[[0, -1]]) * dp.check_values[[0, -1]]
        small_top = abs(ends[1]) < 0.05 or (dp.view.sampled and dp.check[-1] >= 0.99 *
                                              0.999 * dp.view.nyquist_rad_s)
        large_bottom = abs(ends[0]) > 20.0
        if small_top and large_bottom:
            return True
        if not small_top and not dp.extend(up=True):
            return False
        if not large_bottom and not dp.extend(up=False):
            return small_top  # a loop without integral action may stay small at DC
    return False


def evaluate(problem: Problem, rho: Array, *, strict: bool = True) -> Evaluation:
    """Check ``rho`` on every plant's exact loop: ``strict``, against what a design must meet
    (:meth:`Problem.design_specs`); else against the specs as given (to the rounding).

    Each plant's check grid may be extended first (by decades, see
    :meth:`DesignPlant.extend`) until |L| is small at its top and large at its bottom; the
    plants' grids are modified in place.

    Parameters
    ----------
    problem : Problem
        The design problem: structure, plants (views, specs, check grids) and bounds.
    rho : (n_params,) ndarray of float
        The structure's parameters, unscaled (C = ``problem.structure.tf(rho)``; not the
        LP's scaled variables, which are ``rho * problem.scale``).
    strict : bool
        True: against the specs backed off by :data:`BACK_OFF` times
        ``problem.accept_times``; False: against the specs less :data:`ROUNDING`.

    Returns
    -------
    Evaluation
        ``rho``, one :class:`~fts_tool.lti.LoopResult` per plant (margins, stability,
        violations), whether |C| <= ``max_controller_gain`` holds, ``strict``, and whether
        every check grid reaches where the loop gain is small.
    """
    results, resolved = [], True
    for dp in problem.plants:
        c = problem.controller(rho, dp.view)
        resolved = _resolved(dp, c) and resolved
        specs = problem.design_specs(dp.specs, None if strict else 0.0)
        results.append(analyse_loop(c, dp.view, dp.check, specs, plant_values=dp.check_values))
    return Evaluation(np.asarray(rho, float), results, _gain_ok(problem, rho), strict,
                      resolved)


def gain_bound_grid(problem: Problem, grid: Array) -> Array:
    """Where |C| <= Ku is imposed: ``grid`` above the bound's frequency and on to where C has
    settled (four decades beyond, or the Nyquist frequency of a sampled loop).

    Parameters
    ----------
    problem : Problem
        The design problem; its ``controller_gain_above_rad_s`` (None: 0) and its first
        plant's view (for the Nyquist frequency) are used.
    grid : (n,) ndarray of float
        A grid, rad/s, increasing (a design or check grid).

    Returns
    -------
    (m,) ndarray of float
        The points of ``grid`` at or above the bound's frequency, then 200 log-spaced points
        from max(grid[-1], that frequency) up to 1e4 times it or 0.9999 of the Nyquist
        frequency, rad/s; never empty (a single point at the end of that tail at worst).
    """
    dp = problem.plants[0]
    above = problem.controller_gain_above_rad_s or 0.0
    top = max(float(grid[-1]), above)
    stop = min(top * 1e4, 0.9999 * dp.view.nyquist_rad_s)
    tail = np.geomspace(top, stop, 200) if stop > top else np.array([])
    w = np.concatenate([grid[grid >= above], tail])
    return w if w.size else np.array([stop])


def _gain_ok(problem: Problem, rho: Array) -> bool:
    if problem.max_controller_gain is None:
        return True
    dp = problem.plants[0]
    c = dp.controller_basis(problem.structure, gain_bound_grid(problem, dp.check)) @ rho
    return bool(np.max(np.abs(c), initial=0.0) <= problem.max_controller_gain * (1 + 1e-9))


@dataclass
class Stage:
    """The result of one design stage."""

    evaluation: Evaluation
    iterations: int
    grid_refinements: int
    solve_time_s: float
    solver_status: str
    solver_iterations: int | None
    solver: str = "CLARABEL"


def _objective(problem: Problem) -> Array:
    c = np.zeros(problem.structure.size)
    c[problem.structure.integral_index] = 1.0
    return c


def _rows(problem: Problem, previous: Evaluation | None) -> Rows:
    rows: Rows = {}
    multi = len(problem.plants) > 1
    for dp in problem.plants:
        spec = problem.design_specs(dp.specs, times=problem.line_times or -1.0)
        assert spec.gain_margin and spec.phase_margin_deg and spec.crossover_hz
        basis = dp.design_basis(problem.structure) / problem.scale
        lines = constraint_lines(spec.gain_margin, spec.phase_margin_deg)
        low = dp.omega <= 2 * np.pi * spec.crossover_hz * (1 + 1e-12)
        tag = f" [{dp.label}]" if multi else ""
        paper = margin_rows(basis, lines, low, tag)
        if not problem.paper_lines:  # the true specs do not bound the crossover from above
            paper.pop(f"crossover (l2, above crossover){tag}")
        rows.update(paper)
        if dp.mirrored:
            # l1 reflected about the real axis: a crossover in the upper half-plane (a
            # resonance's circle, a sampled loop's phase wrap) keeps its phase margin too
            a, b = margin_rows(basis, mirrored(lines), low)[
                "margins (l1, above crossover)"]
            rows[f"margins (l1 reflected, above crossover){tag}"] = (a, b)
        if problem.max_sensitivity is not None and previous is not None:
            loop_now = basis @ (previous.rho * problem.scale)
            rows[f"modulus margin (|S| <= Ms){tag}"] = sensitivity_rows(
                basis, loop_now, spec.max_sensitivity or problem.max_sensitivity)
    if problem.max_controller_gain is not None:
        dp = problem.plants[0]
        w = gain_bound_grid(problem, dp.omega)
        cb = dp.controller_basis(problem.structure, w) / problem.scale
        rows["controller gain (|C| <= Ku)"] = gain_bound_rows(cb, problem.max_controller_gain)
    return rows


def _what(problem: Problem) -> str:
    s = problem.structure
    name = "a PID of Eq. 9" if s.kind == "pid" else f"a Laguerre controller of order {s.order}"
    if s.filters:
        name += " with " + ", ".join(f"a {f.kind} at {f.frequency_hz:.4g} Hz" for f in s.filters)
    return name


def _refine_grids(problem: Problem, ev: Evaluation, refined_whole: bool) -> bool:
    """Add points where the exact check failed; True when the whole check grid was added."""
    whole = False
    for dp, r in zip(problem.plants, ev.results, strict=True):
        at = [v.omega_rad_s for v in r.violations]
        if any(v.spec == "phase_margin_deg" and v.value < 0 for v in r.violations):
            dp.mirrored = True
        if not r.stable and not refined_whole:
            whole = True
        dp.refine_at(at, whole)
    return whole


def lp_stage(problem: Problem, *, explain: bool = True) -> Stage:
    """The paper's LP on every plant, re-checked exactly; the grid is refined where a spec
    breaks between grid points and the LP solved again. ``explain=False``: an infeasible LP
    is not diagnosed (a probe whose failure the caller handles).

    The LP maximises the integral gain subject to the margin lines of Eq. 11 on every
    plant's design grid (and the |S| <= Ms tangent rows, iterated up to
    ``MAX_CCP_ITERATIONS`` times, and the |C| <= Ku polygon when those bounds are set). The
    plants' design grids are refined in place.

    Parameters
    ----------
    problem : Problem
        The design problem (structure, plants with specs and grids, bounds).
    explain : bool
        True: an infeasible LP is diagnosed (the constraints that conflict are named in
        the error); False: it is refused without the diagnosis.

    Returns
    -------
    Stage
        The exact evaluation of the design, the number of LP rounds (refinements + 1), of
        grid refinements, the wall-clock time (s), and the solver's status, iteration count
        and name.

    Raises
    ------
    InfeasibleError
        The LP is infeasible, its optimum has a non-positive integral gain, or its design
        still breaks a spec (named) after :data:`MAX_GRID_REFINEMENTS` refinements.
    """
    t0 = time.perf_counter()
    objective = _objective(problem)
    previous: Evaluation | None = None
    refined_whole = False
    status, its, name = "", None, "CLARABEL"
    for refinement in range(MAX_GRID_REFINEMENTS + 1):
        ev = None
        for _ in range(MAX_CCP_ITERATIONS if problem.max_sensitivity else 1):
            rows = _rows(problem, previous)
            lp = solve_rows(rows, objective)
            x = check_lp(lp, rows, objective, _what(problem), explain=explain)
            status, its, name = lp.status, lp.iterations, lp.solver
            if x[problem.structure.integral_index] <= 0:
                raise InfeasibleError(f"the paper's LP has no design of {_what(problem)} "
                                      "with a positive integral gain", where="tune",
                                      hint="relax the specs")
            ev = evaluate(problem, x / problem.scale)
            previous = ev
            sens_ok = all(not any(v.spec == "max_sensitivity" for v in r.violations)
                          for r in ev.results)
            if sens_ok:
                break
        assert ev is not None
        if ev.feasible:
            return Stage(ev, refinement + 1, refinement, time.perf_counter() - t0, status, its,
                         name)
        refined_whole = _refine_grids(problem, ev, refined_whole) or refined_whole
    assert ev is not None
    broken = "; ".join(ev.violations([p.label for p in problem.plants]))
    raise InfeasibleError(f"the LP design for {_what(problem)} still breaks its specs after "
                          f"{MAX_GRID_REFINEMENTS} grid refinements: {broken}", where="tune",
                          hint="relax the specs or change the controller structure")
