"""The mechanism artefact ``fts.mechanism/2``: a flexure design, its performance, and the
plant it predicts."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .base import Artefact, Frozen
from .plant import Plant

__all__ = ["MechanismDesign", "MechanismPerformance", "Objective", "OptimizerRecord",
           "TemplateRecord", "ActuatorRecord", "SpreadStats", "ToleranceStudy", "ParetoDesign",
           "FeRow", "FeMesh", "FeCheck", "Mechanism"]


class MechanismDesign(Frozen):
    """The six dimensions of Table I (metres; alpha = l_g/l_p dimensionless)."""

    R: float = Field(gt=0)
    l_s: float = Field(gt=0)
    l_p: float = Field(gt=0)
    t_c: float = Field(gt=0)
    t_s: float = Field(gt=0)
    alpha: float = Field(gt=0, lt=1)


class MechanismPerformance(Frozen):
    """The matrix model's figures of the design (SI units)."""

    k_in_n_per_m: float
    k_out_n_per_m: float
    f1_hz: float
    f2_hz: float
    amplification: float
    stroke_m: float
    parasitic_ratio: float
    max_stress_pa: float
    max_stress_element: str
    fatigue_safety_factor: float


class Objective(Frozen):
    """Eq. 3's objective: its value, terms, targets and weights."""

    value: float
    terms: dict[str, float]
    targets: dict[str, float]
    weights: dict[str, float]


class OptimizerRecord(Frozen):
    """What the differential evolution did."""

    method: str = "scipy.optimize.differential_evolution"
    seed: int
    evaluations: int
    generations: int
    message: str
    wall_s: float
    history: list[float] = Field(description="best objective per generation (Fig. 1c)")
    bounds: dict[str, list[float]]


class TemplateRecord(Frozen):
    """The mechanism template and its fixed (not optimised) parameters."""

    name: str
    fixed: dict[str, float]


class ActuatorRecord(Frozen):
    """The PEA and amplifier assumed (FTS paper Sec. II-A, IV)."""

    stiffness_n_per_m: float
    free_stroke_m: float
    max_voltage_v: float
    amplifier_gain: float
    capacitance_f: float
    amplifier_resistance_ohm: float
    damping_ratio: float


class SpreadStats(Frozen):
    """Mean, standard deviation and percentiles of one quantity over tolerance samples."""

    mean: float
    std: float
    p5: float
    p95: float
    rel_std: float


class ToleranceStudy(Frozen):
    """Machining-tolerance Monte-Carlo of the design."""

    tolerance_m: float
    samples: int
    seed: int
    k_in_n_per_m: SpreadStats
    k_out_n_per_m: SpreadStats
    f1_hz: SpreadStats
    amplification: SpreadStats
    stroke_m: SpreadStats
    fatigue_safety_factor: SpreadStats


class FeRow(Frozen):
    """One quantity, matrix model against 2D FE."""

    matrix: float
    fe: float
    error: float
    matrix_fe_corrected: float | None = None
    error_corrected: float | None = None


class FeMesh(Frozen):
    """One mesh of the convergence pair."""

    hinge_size_m: float
    nodes: int
    triangles: int
    seconds: float


class FeCheck(Frozen):
    """2D FE of the design beside the matrix model."""

    plane: Literal["stress", "strain"]
    rows: dict[str, FeRow]
    convergence: dict[str, float]
    mesh: list[FeMesh]
    max_von_mises_pa: float
    max_von_mises_at: str
    note: str


class ParetoDesign(Frozen):
    """One non-dominated design (stroke, f1, k_out), with its 2D FE check when asked for."""

    design: MechanismDesign
    stroke_m: float
    f1_hz: float
    k_out_n_per_m: float
    fe_check: FeCheck | None = Field(default=None, description="2D FE vs matrix model of "
                                     "this design (fts.mechanism/2)")


class Mechanism(Artefact):
    """``fts.mechanism/2``: a flexure design, its performance, and the plant it predicts."""

    schema_: Literal["fts.mechanism/2"] = Field("fts.mechanism/2", alias="schema")
    design: MechanismDesign
    performance: MechanismPerformance
    objective: Objective
    optimizer: OptimizerRecord | None = None
    template: TemplateRecord
    actuator: ActuatorRecord
    tolerance: ToleranceStudy | None = None
    pareto: list[ParetoDesign] | None = None
    fe_check: FeCheck | None = Field(default=None, description="2D FE vs matrix model")
    predicted_plant: Plant
