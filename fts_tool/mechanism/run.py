"""``optimize``: the public function behind ``fts optimize``."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from .._pool import MAX_WORKERS, check_workers
from ..artefacts import (
    ActuatorRecord,
    Fts3Params,
    Mechanism,
    MechanismDesign,
    MechanismPerformance,
    Objective,
    OptimizerRecord,
    Plant,
    PlantModel,
    TemplateRecord,
)
from ..errors import InputError
from ..progress import Progress
from .model import Mechanism as MechanismModel
from .optimize import (
    DESIGN_VARS,
    OptimizeConfig,
    fe_checks,
    objective,
    optimize_design,
    pareto_designs,
    predicted_plant,
    tolerance_study,
)
from .performance import Performance, evaluate

if TYPE_CHECKING:
    from .fe import FeResult

__all__ = ["OptimizeRun", "optimize", "MAX_POPSIZE", "MAX_GENERATIONS", "MAX_WORKERS"]

MAX_POPSIZE = 200
MAX_GENERATIONS = 10_000


@dataclass(frozen=True)
class OptimizeRun:
    """Result of :func:`optimize`.

    Attributes
    ----------
    artefact : Mechanism
        The ``fts.mechanism/2`` record (without provenance).
    mechanism : fts_tool.mechanism.model.Mechanism
        The template with the design's parameters (for the mode-shape figure).
    performance : Performance
        The design's figures, with mode and static shapes.
    history : list of float
        Best objective per generation.
    fe : FeResult or None
        The finer mesh of the 2D FE check, when asked for.
    """

    artefact: Mechanism
    mechanism: MechanismModel
    performance: Performance
    history: list[float]
    fe: FeResult | None = None


def _validate(seed: int, maxiter: int, popsize: int, workers: int | str,
              tolerance_m: float | None, pareto: int, fe_plane: str) -> None:
    checks = [
        (0 <= seed < 2**32, "seed", f"expected a seed in [0, 2^32), found {seed}"),
        (1 <= maxiter <= MAX_GENERATIONS, "maxiter",
         f"expected 1 to {MAX_GENERATIONS} generations, found {maxiter}"),
        (4 <= popsize <= MAX_POPSIZE, "popsize",
         f"expected a population factor of 4 to {MAX_POPSIZE}, found {popsize}"),
        (tolerance_m is None or 0 < tolerance_m < 1e-3, "tolerance",
         f"expected a machining tolerance in (0, 1 mm), found {tolerance_m} m"),
        (0 <= pareto <= 1000, "pareto", f"expected 0 to 1000 Pareto designs, found {pareto}"),
        (fe_plane in ("stress", "strain"), "fe_plane",
         f"unknown plane model {fe_plane!r}; expected stress or strain"),
    ]
    for ok, name, message in checks:
        if not ok:
            raise InputError(message, where="${" + name + "}")
    check_workers(workers)


def _de_progress(progress: Progress | None, maxiter: int
                 ) -> Callable[[int, float], None] | None:
    """The DE's (generation, best objective) callback as a stage of ``progress``."""
    if progress is None:
        return None
    report = progress
    return lambda gen, best: report(f"differential evolution: best O = {best:.4f}",
                                    min(gen, maxiter), maxiter)


def optimize(cfg: OptimizeConfig | None = None, *, evaluate_only: bool = False, seed: int = 0,
             maxiter: int = 300, popsize: int = 15, workers: int | str = 1,
             tolerance_m: float | None = None, pareto: int = 0, check_fe: bool = False,
             fe_plane: str = "stress",
             progress: Progress | None = None) -> OptimizeRun:
    """Evaluate or optimise a flexure design and build the ``fts.mechanism/2`` artefact.

    Parameters
    ----------
    cfg : OptimizeConfig, optional
        Template, design, bounds, targets, weights (default: the FTS paper's).
    evaluate_only : bool
        Evaluate ``cfg.design`` instead of optimising.
    seed, maxiter, popsize : int
        Differential evolution: seed, generations, population factor.
    workers : int or str
        Local processes (1 to 64), or the address of a Dask scheduler (``tcp://host:port``,
        needs the optional extra ``dask`` and fts on its workers), that evaluate each DE
        generation, the tolerance samples, the Pareto candidates and the FE checks. Every
        random draw is made here and the results are reassembled in order, so the artefact
        does not depend on it (only the timings it records do).
    tolerance_m : float, optional
        Machining tolerance (m) of a Monte-Carlo of the result.
    pareto : int
        Also return up to this many non-dominated designs.
    check_fe : bool
        Add an independent 2D FE model of the result (needs the optional extra ``fe``), and
        of each Pareto design (in ``pareto[i].fe_check``): one task per design for
        ``workers``.
    fe_plane : {"stress", "strain"}
        Plane model of the FE check.
    progress : callable, optional
        ``progress(stage, done, total)`` (:mod:`fts_tool.progress`) after every DE
        generation ("differential evolution: best O = ..."), and as the tolerance study, the
        Pareto set and the FE check advance.

    Returns
    -------
    OptimizeRun
        The ``fts.mechanism`` artefact (without provenance) with the mechanism, its
        performance, the DE history and the FE result.

    Raises
    ------
    InputError
        An option is out of range (e.g. ``workers < 1``, an unknown ``fe_plane``), or the
        design has no usable first mode or stroke, or ``check_fe`` is asked without the
        optional ``fe`` extra installed, or a Dask scheduler given as ``workers`` cannot be
        used (``dask`` not installed, the scheduler unreachable).
    """
    _validate(seed, maxiter, popsize, workers, tolerance_m, pareto, fe_plane)
    cfg = cfg or OptimizeConfig()
    if check_fe:
        from .fe import require_fe

        require_fe()
    mech = cfg.mechanism()
    record, history = None, []
    design = dict(cfg.design)
    if not evaluate_only:
        res = optimize_design(cfg, seed=seed, maxiter=maxiter, popsize=popsize,
                              workers=workers, progress=_de_progress(progress, maxiter))
        if progress is not None:
            progress(f"differential evolution: {res.generations} generations", maxiter, maxiter)
        design, history = res.design, res.history
        record = OptimizerRecord(seed=seed, evaluations=res.evaluations,
                                 generations=res.generations, message=res.message,
                                 wall_s=res.wall_s, history=history,
                                 bounds={k: list(cfg.bounds[k]) for k in DESIGN_VARS})
    perf = evaluate(mech, design, cfg.actuator, cfg.fatigue, with_shapes=True)
    plant_params = predicted_plant(perf, cfg.actuator)
    if not all(math.isfinite(v) for v in plant_params.values()) or not (
            plant_params["f0_hz"] > 0 and plant_params["gain"] != 0):
        dims = ", ".join(f"{k} = {v:g}" for k, v in design.items())
        raise InputError(f"the design has no usable first mode or stroke (f1 = "
                         f"{plant_params['f0_hz']:g} Hz, stroke per volt = "
                         f"{plant_params['gain']:g} m/V): check its dimensions ({dims})",
                         where="${config}: design")
    o, terms = objective(perf, cfg)
    art = Mechanism(
        design=MechanismDesign(**design),
        performance=MechanismPerformance(**perf.record()),
        objective=Objective(value=float(o[0]), terms={k: float(v[0]) for k, v in terms.items()},
                            targets=dict(cfg.targets), weights=dict(cfg.weights)),
        optimizer=record,
        template=TemplateRecord(name=cfg.template, fixed={
            k: float(v) for k, v in mech.parameters.items() if k not in DESIGN_VARS}),
        actuator=ActuatorRecord(**{k: float(v) for k, v in asdict(cfg.actuator).items()}),
        tolerance=tolerance_study(cfg, design, tolerance_m, seed=seed, progress=progress,
                                  workers=workers) if tolerance_m else None,
        pareto=pareto_designs(cfg, pareto, seed=seed, progress=progress, workers=workers)
        if pareto else None,
        predicted_plant=Plant(model=PlantModel(structure="fts3",
                                               params=Fts3Params(**plant_params))))
    fe = None
    if check_fe:
        # the result first (its mesh and mode are kept for the figures), then every Pareto
        # design: one task each
        front = art.pareto or []
        checked = fe_checks(cfg, [design, *(p.design.model_dump() for p in front)],
                            plane=fe_plane, workers=workers, progress=progress)
        (summary, fe), rest = checked[0], checked[1:]
        update: dict[str, object] = {"fe_check": summary}
        if front:
            update["pareto"] = [p.model_copy(update={"fe_check": s})
                                for p, (s, _) in zip(front, rest, strict=True)]
        art = art.model_copy(update=update)
    return OptimizeRun(art, mech, perf, history, fe)
