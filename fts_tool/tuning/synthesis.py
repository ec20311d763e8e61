"""The design pipeline: the LP of the paper, then (by default) the refinement on the true specs.

``method="lp"`` is the FTS paper's linear programme as published (made safe by the exact
re-check and grid refinement of :func:`~fts_tool.tuning.design.lp_stage`);
``method="refine"`` starts from it and climbs to a local optimum of the true problem
(:func:`~fts_tool.tuning.refine.refine`) while holding a modulus margin: by default
Ms <= max(Ms of the LP design, 2.0), so the refinement never buys integral gain with a loop
more fragile than the usual 6 dB limit, or than the LP's when that is already above it.

``objective="crossover"`` asks for the highest lowest-crossover that meets the margins: the
LP's crossover spec is raised by bisection while the LP stays feasible, and the refinement
then maximises the crossover itself.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from ..errors import FtsError, InfeasibleError, InputError
from .design import Evaluation, Problem, Stage, evaluate, lp_stage
from .refine import OBJECTIVES, objective_value, refine
from .start import shaped_start

__all__ = ["DesignStages", "run_design", "METHODS_PID", "OBJECTIVES", "DEFAULT_MS"]

METHODS_PID = ("lp", "refine")
DEFAULT_MS = 2.0
BISECTION_STEPS = 8
PHASE_ONE_RATIOS = (0.8, 0.6, 0.4, 0.2)
# Second starts for the refinement: the LP with every crossover spec raised by these ratios.
# Its designs meet the true specs too (a higher lowest crossover), and on plants that allow a
# crossover far above the spec (an integrator, a mode below the crossover) they lie in the
# basin of a much higher integral gain than the LP at the spec does.
LADDER_RATIOS = (3.0, 10.0, 30.0, 100.0, 300.0, 1000.0)
LADDER_GAIN = 1.5  # a second start must beat the LP's integral gain by this factor
FRF_BACK_OFF = 20.0  # multiples of design.BACK_OFF a design on an FRF alone keeps inside


@dataclass(frozen=True)
class DesignStages:
    """The LP stage (None when the LP is infeasible but the refinement found a design), the
    refined stage (None for ``method="lp"``) and the final design."""

    lp: Stage | None
    refined: Stage | None
    final: Evaluation
    max_sensitivity: float | None
    lp_note: str | None = None  # why there is no LP stage
    warnings: tuple[str, ...] = ()  # what the design had to give up, for the artefact


def _peak_sensitivity(ev: Evaluation) -> float:
    return max(float(r.margins.peak_sensitivity) for r in ev.results)


def _crossover_limit(problem: Problem) -> float:
    """How far the crossover spec may be raised: a quarter of each design grid's top."""
    ratios = []
    for dp in problem.plants:
        spec = dp.specs.crossover_hz or 1.0
        ratios.append(dp.omega[-1] / (2 * np.pi) / 4 / spec)
    return max(min(ratios), 1.0)


def _bisect_crossover(problem: Problem, start: Stage) -> Stage:
    """Raise every plant's crossover spec by one factor while the LP stays feasible."""
    lo, hi = 1.0, _crossover_limit(problem)
    best = start
    for _ in range(BISECTION_STEPS):
        if hi / lo < 1.01:
            break
        mid = float(np.sqrt(lo * hi))
        with _crossovers_scaled(problem, mid):
            try:
                best, lo = lp_stage(problem, explain=False), mid
            except FtsError:
                hi = mid
    ev = evaluate(problem, best.evaluation.rho)
    return replace(best, evaluation=ev)


@contextmanager
def _crossovers_scaled(problem: Problem, ratio: float) -> Iterator[None]:
    """Every plant's crossover spec times ``ratio`` inside the block, the variables scaled
    at the raised crossover."""
    specs, scale = [dp.specs for dp in problem.plants], problem.scale
    try:
        for dp, s in zip(problem.plants, specs, strict=True):
            assert s.crossover_hz is not None
            dp.specs = replace(s, crossover_hz=s.crossover_hz * ratio)
        problem.rescale()
        yield
    finally:
        for dp, s in zip(problem.plants, specs, strict=True):
            dp.specs = s
        problem.scale = scale


def _ladder_start(problem: Problem, start: Evaluation) -> tuple[float, Evaluation] | None:
    """The LP design at raised crossover specs (LADDER_RATIOS, up to the first infeasible one)
    with the largest integral gain, if it beats ``start``'s by LADDER_GAIN: its ratio and its
    evaluation at the raised specs; else None."""
    limit = _crossover_limit(problem)
    i = problem.structure.integral_index
    best, best_ki = None, float(start.rho[i]) * LADDER_GAIN
    for ratio in LADDER_RATIOS:
        if ratio > limit:
            break
        with _crossovers_scaled(problem, ratio):
            try:
                ev = lp_stage(problem, explain=False).evaluation
            except FtsError:
                break
        if float(ev.rho[i]) > best_ki:
            best, best_ki = (ratio, ev), float(ev.rho[i])
    return best


def _second_refinement(problem: Problem, start: Evaluation, objective: str) -> Stage | None:
    """The refinement from the best ladder start: first at its raised crossover specs (a
    continuation that keeps the climb in the high-crossover basin; a climb at the true specs
    from there stalls in a lower local optimum on an integrating plant), then at the true
    specs. None without a ladder start."""
    second = _ladder_start(problem, start)
    if second is None:
        return None
    ratio, ev = second
    with _crossovers_scaled(problem, ratio):
        high = refine(problem, evaluate(problem, ev.rho), objective)
    true = evaluate(problem, high.evaluation.rho)
    if not true.feasible:
        return None
    more = refine(problem, true, objective)
    return replace(more, iterations=more.iterations + high.iterations,
                   solve_time_s=more.solve_time_s + high.solve_time_s)


def _phase_one(problem: Problem, error: InfeasibleError) -> Evaluation:
    """When the LP is infeasible at the specs: the LP at lower crossover specs, then the
    refinement raising the crossover until every plant meets its own (a design the paper's
    lines cannot certify may still meet the true specs); failing that, a loop-shaping start
    (:func:`~fts_tool.tuning.start.shaped_start`: a double integrator's loop is only
    conditionally stable, which no line of Eq. 11 admits)."""
    specs = [dp.specs for dp in problem.plants]
    problem.paper_lines = False  # Eq. 11 also bounds the crossover from above; the specs do not
    best, climbed = 0.0, None
    try:
        for ratio in (1.0, *PHASE_ONE_RATIOS):
            for dp, s in zip(problem.plants, specs, strict=True):
                assert s.crossover_hz is not None
                dp.specs = replace(s, crossover_hz=s.crossover_hz * ratio)
            try:
                start = lp_stage(problem, explain=False)
            except FtsError:
                continue
            climbed = start if ratio == 1.0 else refine(problem, start.evaluation, "crossover")
            reached = objective_value(problem, climbed.evaluation, "crossover") * ratio
            best = max(best, reached)
            if reached >= 1.0:
                break
    finally:
        problem.paper_lines = len(problem.plants) == 1
        for dp, s in zip(problem.plants, specs, strict=True):
            dp.specs = s
    if climbed is None or best < 1.0:
        shaped = shaped_start(problem)  # a conditionally stable loop the LP cannot certify
        if shaped is not None:
            return shaped
        if problem.structure.kind == "pid":
            error.message += "; no loop-shaping start meets the specs either"
            error.args = (error.one_line(),)
        if best > 0:
            error.message += (f"; with the margins met, the refinement raised the lowest "
                              f"crossover to {best:.3g} of its spec at most")
            error.args = (error.one_line(),)
        raise error
    ev = evaluate(problem, climbed.evaluation.rho)
    if not ev.feasible:
        raise error
    return ev


def run_design(problem: Problem, method: str = "refine", objective: str = "integral",
               max_sensitivity: float | None = None) -> DesignStages:
    """Design the controller of ``problem`` (see the module docstring).

    ``max_sensitivity``: None = the default rule above (no bound for ``method="lp"``),
    ``inf`` = no bound, else the bound (held by the LP as well).

    ``problem`` is modified in place: its ``max_sensitivity``, back-offs
    (``accept_times``, ``line_times``), ``paper_lines`` and the plants' grids. With
    ``max_sensitivity=inf`` the refinement first climbs under the default bound, then on
    without any bound from that optimum.

    Parameters
    ----------
    problem : Problem
        The design problem (structure, plants with specs and grids).
    method : {"refine", "lp"}
        ``"lp"``: the paper's LP alone; ``"refine"``: the LP (or, when it is infeasible, a
        phase one at lower crossover specs or a loop-shaping start), then the refinement on
        the true specs.
    objective : {"integral", "crossover"}
        Maximise the integral gain, or the lowest gain crossover (the LP's crossover spec
        raised by bisection first).
    max_sensitivity : float, optional
        The bound Ms on |S| (absolute, not dB), see above.

    Returns
    -------
    DesignStages
        The LP stage (None when it was infeasible), the refined stage (None for ``"lp"``),
        the final evaluation, the Ms bound in force at the end (None: none), why there is
        no LP stage, and the warnings (e.g. Eq. 11 in full infeasible for several plants).

    Raises
    ------
    InputError
        An unknown ``method`` or ``objective``.
    InfeasibleError
        No design meets the specs: the LP (``"lp"``), or the LP, the phase one and the
        loop-shaping start (``"refine"``).
    """
    if method not in METHODS_PID:
        raise InputError(f"unknown method {method!r}; expected one of: "
                         f"{', '.join(METHODS_PID)}", where="${method}")
    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r}; expected one of: "
                         f"{', '.join(OBJECTIVES)}", where="${objective}")
    explicit = max_sensitivity is not None and np.isfinite(max_sensitivity)
    problem.max_sensitivity = float(max_sensitivity) if explicit else None  # type: ignore[arg-type]
    # the paper's LP: its lines at the specs as given, its design checked against them
    problem.accept_times = problem.line_times = 0.0
    if method == "lp":
        paper, dropped = _paper_lp(problem)
        if objective == "crossover":
            paper = _bisect_crossover(problem, paper)
        return DesignStages(paper, None, paper.evaluation, problem.max_sensitivity,
                            warnings=(dropped,) if dropped else ())
    lp: Stage | None
    try:
        lp, lp_error = lp_stage(problem), None
    except InfeasibleError as err:
        lp, lp_error = None, err
    return _refined(problem, lp, lp_error, objective, max_sensitivity, explicit)


def _paper_lp(problem: Problem) -> tuple[Stage, str | None]:
    """``method="lp"``: Eq. 11 in full on every plant, as the EPFL toolbox's multimodel design
    poses it (l2 also bounds each plant's crossover from above, so every crossover lands at
    its own spec). With several plants that pins every loop's gain at one frequency and is
    often infeasible (a payload spread of a few per cent is enough); the LP then bounds the
    crossover from below only, as the specs do, and the returned text says so."""
    if len(problem.plants) == 1:
        return lp_stage(problem), None
    problem.paper_lines = True
    try:
        return lp_stage(problem, explain=False), None
    except InfeasibleError:
        problem.paper_lines = False
    return lp_stage(problem), (
        "Eq. 11 in full (each plant's crossover held at its own spec, l2 above it too) is "
        "infeasible for these plants: the LP bounds the crossover from below only")


def _refined(problem: Problem, lp: Stage | None, lp_error: InfeasibleError | None,
             objective: str, max_sensitivity: float | None, explicit: bool) -> DesignStages:
    """The refinement from the LP's design (or from phase one when the LP is infeasible)."""
    if not explicit:
        # the LP design itself must stay feasible under the back-off of the bound
        peak = _peak_sensitivity(lp.evaluation) * 1.001 if lp is not None else DEFAULT_MS
        problem.max_sensitivity = max(peak, DEFAULT_MS)
    # the refinement's designs keep a hair inside every spec (design.BACK_OFF); on an FRF
    # alone, 1 % (0.4 deg of phase): its sampled loop has no aliasing and is interpolated
    # between lines, which on a fine FRF of a piezo stage moved Ms by 0.45 %
    times = FRF_BACK_OFF if any(dp.view.use_frf and dp.view.model is None
                                for dp in problem.plants) else 1.0
    problem.accept_times, problem.line_times = times, 2.0 * times
    if lp is None:
        assert lp_error is not None
        start = _phase_one(problem, lp_error)
    else:
        start = evaluate(problem, lp.evaluation.rho)
        if not start.feasible:  # the LP's design touches a spec: the LP a hair inside
            start = lp_stage(problem).evaluation
    if objective == "crossover":
        base = lp if lp is not None else Stage(start, 0, 0, 0.0, "phase one", None)
        start = _bisect_crossover(problem, replace(base, evaluation=start)).evaluation
    refined = refine(problem, start, objective)
    other = _second_refinement(problem, start, objective) if objective == "integral" else None
    if other is not None:
        if objective_value(problem, other.evaluation, objective) > objective_value(
                problem, refined.evaluation, objective):
            refined = replace(other, iterations=other.iterations + refined.iterations,
                              solve_time_s=other.solve_time_s + refined.solve_time_s)
    if max_sensitivity is not None and not explicit:
        # no bound asked: continue from the bounded optimum (feasible without the bound),
        # which reaches further than climbing straight from the LP's design
        problem.max_sensitivity = None
        more = refine(problem, evaluate(problem, refined.evaluation.rho), objective)
        refined = replace(more, iterations=more.iterations + refined.iterations,
                          solve_time_s=more.solve_time_s + refined.solve_time_s)
    note = None if lp_error is None else f"the paper's LP: {lp_error.message}"
    return DesignStages(lp, refined, refined.evaluation, problem.max_sensitivity, note)
