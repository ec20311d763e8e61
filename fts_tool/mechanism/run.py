"""``run_optimize``: the public function behind ``fts optimize``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..artefacts.models import (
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
from .model import Mechanism as MechanismModel
from .optimize import (
    DESIGN_VARS,
    OptimizeConfig,
    objective,
    optimize_design,
    pareto_designs,
    predicted_plant,
    tolerance_study,
)
from .performance import evaluate

__all__ = ["OptimizeRun", "run_optimize"]


@dataclass
class OptimizeRun:
    artefact: Mechanism  # replaced (model_copy) when the FE check is added
    mechanism: MechanismModel
    shapes: dict[str, Any]
    history: list[float]


def _scalar(v: Any) -> Any:
    a = np.asarray(v).ravel()
    if not a.size:
        return None
    return a[0].item() if hasattr(a[0], "item") else a[0]


def run_optimize(cfg: OptimizeConfig, *, evaluate_only: bool = False, seed: int = 0,
                 maxiter: int = 300, popsize: int = 15, workers: int = 1,
                 tolerance_m: float | None = None, pareto: int = 0,
                 progress: Callable[[int, float], None] | None = None) -> OptimizeRun:
    """Evaluate or optimise the config's design and build the ``fts.mechanism/1`` artefact."""
    mech = cfg.mechanism()
    record = None
    history: list[float] = []
    if evaluate_only:
        design = dict(cfg.design)
    else:
        res = optimize_design(cfg, seed=seed, maxiter=maxiter, popsize=popsize,
                              workers=workers, progress=progress)
        design = res.design
        history = res.history
        record = OptimizerRecord(seed=seed, evaluations=res.evaluations,
                                 generations=res.generations, message=res.message,
                                 wall_s=res.wall_s, history=history,
                                 bounds={k: list(cfg.bounds[k]) for k in DESIGN_VARS})
    perf = evaluate(mech, design, cfg.actuator, cfg.fatigue, with_shapes=True)
    o, terms = objective(perf, cfg)
    p = predicted_plant(perf, cfg.actuator)
    plant = Plant(model=PlantModel(structure="fts3", params=Fts3Params(**p)))
    perf_rec = MechanismPerformance(**{k: _scalar(perf[k]) for k in
                                       MechanismPerformance.model_fields})
    art = Mechanism(
        design=MechanismDesign(**design), performance=perf_rec,
        objective=Objective(value=float(o[0]), terms={k: float(v[0]) for k, v in terms.items()},
                            targets=dict(cfg.targets), weights=dict(cfg.weights)),
        optimizer=record,
        template=TemplateRecord(name=cfg.template, fixed={
            k: float(v) for k, v in mech.parameters.items() if k not in DESIGN_VARS}),
        actuator={k: float(v) for k, v in asdict(cfg.actuator).items()},
        tolerance=tolerance_study(cfg, design, tolerance_m, seed=seed) if tolerance_m else None,
        pareto=pareto_designs(cfg, pareto, seed=seed) if pareto else None,
        predicted_plant=plant)
    return OptimizeRun(art, mech, perf, history)
