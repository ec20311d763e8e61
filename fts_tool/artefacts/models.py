"""Pydantic models of the versioned JSON artefacts.

Every artefact carries ``schema = "fts.<kind>/<version>"`` and, when written by fts, a
``provenance`` record. Units are SI throughout; a field whose name ends in ``_hz``, ``_rad_s``,
``_s``, ``_deg``, ``_m``, ``_n_per_m``, ``_kg`` or ``_pa`` is in that unit, other signal values are
in the plant's declared ``units``. Infinite values (e.g. a gain margin with no phase crossing) are
written as ``null``, as JSON has no infinity.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

__all__ = [
    "Provenance",
    "SignalUnits",
    "TransferFunctionData",
    "Fts3Params",
    "PlantModel",
    "FrfData",
    "FitReport",
    "PhysicalParams",
    "Plant",
    "PidGains",
    "DobDesign",
    "FeedforwardDesign",
    "DiscreteBlock",
    "DiscreteController",
    "Predicted",
    "SolverRecord",
    "IffClassical",
    "IffDesign",
    "TrackingDesign",
    "Controller",
    "Check",
    "Report",
    "Mechanism",
    "SCHEMAS",
]


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Provenance(_Frozen):
    """Who made an artefact, from what, with which libraries."""

    tool: Literal["fts"] = "fts"
    tool_version: str
    created_utc: str
    command: list[str]
    inputs: dict[str, str] = Field(default_factory=dict, description="path -> sha256 hex digest")
    libraries: dict[str, str] = Field(default_factory=dict)


class SignalUnits(_Frozen):
    """Units of a plant's input and output signals (SI, e.g. "V" and "m")."""

    input: str = "V"
    output: str = "m"

    @field_validator("input", "output")
    @classmethod
    def _known(cls, value: str) -> str:
        from ..units import parse_unit, si_unit

        canonical = parse_unit(value)
        if si_unit(canonical) != canonical:
            raise ValueError(f"expected an SI unit such as {si_unit(canonical)!r}, "
                             f"found {value!r} (artefacts store SI values)")
        return canonical


def _check_coefficients(values: list[float], name: str) -> list[float]:
    if len(values) == 0:
        raise ValueError(f"expected at least one {name} coefficient, found an empty list")
    return values


class TransferFunctionData(_Frozen):
    """Continuous-time transfer function, coefficients in descending powers of s."""

    num: list[float]
    den: list[float]

    @field_validator("num")
    @classmethod
    def _num(cls, v: list[float]) -> list[float]:
        return _check_coefficients(v, "numerator")

    @field_validator("den")
    @classmethod
    def _den(cls, v: list[float]) -> list[float]:
        _check_coefficients(v, "denominator")
        if v[0] == 0.0:
            raise ValueError("expected a non-zero leading denominator coefficient, found 0")
        return v

    @model_validator(mode="after")
    def _proper(self) -> TransferFunctionData:
        num = list(self.num)
        while len(num) > 1 and num[0] == 0.0:
            num.pop(0)
        if len(num) > len(self.den):
            raise ValueError(f"expected a proper transfer function (numerator degree <= "
                             f"denominator degree {len(self.den) - 1}), found numerator degree "
                             f"{len(num) - 1}")
        return self


class Fts3Params(_Frozen):
    """Parameters of the FTS paper's Eq. 8: eps*w0^2 / ((1 + tau s)(s^2 + 2 zeta w0 s + w0^2))."""

    gain: float = Field(description="static gain epsilon, output units per input unit")
    f0_hz: float = Field(gt=0)
    zeta: float = Field(ge=0)
    tau_s: float = Field(ge=0)

    @field_validator("gain")
    @classmethod
    def _nonzero(cls, v: float) -> float:
        if v == 0.0:
            raise ValueError("expected a non-zero gain, found 0")
        return v


def fts3_coefficients(p: Fts3Params) -> tuple[list[float], list[float]]:
    """num/den of Eq. 8 in descending powers of s."""
    w0 = 2.0 * math.pi * p.f0_hz
    second = [1.0, 2.0 * p.zeta * w0, w0 * w0]
    if p.tau_s > 0:
        den = [p.tau_s * second[0], p.tau_s * second[1] + second[0],
               p.tau_s * second[2] + second[1], second[2]]
    else:
        den = second
    return [p.gain * w0 * w0], den


class PlantModel(_Frozen):
    """A parametric plant model: rational transfer function (optionally Eq. 8) plus pure delay."""

    # params first: with an invalid 'params' the first error reported is about them
    structure: Literal["rational", "fts3"] = "rational"
    params: Fts3Params | None = None
    num: list[float]
    den: list[float]
    delay_s: float = Field(default=0.0, ge=0)

    @model_validator(mode="before")
    @classmethod
    def _derive(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("structure") == "fts3":
            params = data.get("params")
            if params is None:
                raise ValueError("structure 'fts3' needs 'params' {gain, f0_hz, zeta, tau_s}")
            try:
                p = params if isinstance(params, Fts3Params) else Fts3Params.model_validate(params)
            except ValidationError:
                return data  # field validation reports the error at model.params.<field>
            num, den = fts3_coefficients(p)
            for key, derived in (("num", num), ("den", den)):
                given = data.get(key)
                if given is not None and not _close(given, derived):
                    raise ValueError(f"'{key}' {given} contradicts 'params', which give {derived}; "
                                     f"drop '{key}' to derive it")
            data = {**data, "num": num, "den": den}
        return data

    @model_validator(mode="after")
    def _tf(self) -> PlantModel:
        TransferFunctionData(num=self.num, den=self.den)
        if self.structure == "rational" and self.params is not None:
            raise ValueError("'params' is only used with structure 'fts3'")
        return self


def _close(a: Any, b: list[float]) -> bool:
    try:
        return len(a) == len(b) and all(math.isclose(float(x), y, rel_tol=1e-6, abs_tol=0.0)
                                        for x, y in zip(a, b, strict=True))
    except (TypeError, ValueError):
        return False


class FrfData(_Frozen):
    """A measured frequency response, one complex value per frequency."""

    freq_hz: list[float]
    re: list[float]
    im: list[float]
    coherence: list[float] | None = None

    @model_validator(mode="after")
    def _shape(self) -> FrfData:
        n = len(self.freq_hz)
        if n < 2:
            raise ValueError(f"expected at least 2 frequencies, found {n}")
        for name in ("re", "im", "coherence"):
            values = getattr(self, name)
            if values is not None and len(values) != n:
                raise ValueError(f"expected '{name}' of length {n} (as freq_hz), "
                                 f"found {len(values)}")
        if any(f <= 0 for f in self.freq_hz):
            raise ValueError("expected positive frequencies in freq_hz")
        if any(b <= a for a, b in zip(self.freq_hz, self.freq_hz[1:], strict=False)):
            raise ValueError("expected strictly increasing freq_hz")
        if self.coherence is not None and any(not 0 <= c <= 1 for c in self.coherence):
            raise ValueError("expected coherence values in [0, 1]")
        return self


class FitReport(_Frozen):
    """Quality of an identified model."""

    nrmse: float
    fmin_hz: float
    fmax_hz: float
    param_std: dict[str, float] = Field(default_factory=dict)
    max_mag_error_db: float | None = None
    max_phase_error_deg: float | None = None
    coherence_min: float | None = None
    method: str | None = None
    warnings: list[str] = Field(default_factory=list)


class PhysicalParams(_Frozen):
    """Single-DOF positioner of the IFF paper, Sec. 2 (Eqs. 1-8)."""

    mass_kg: float = Field(gt=0)
    flexure_stiffness_n_per_m: float = Field(gt=0)
    actuator_stiffness_n_per_m: float = Field(gt=0)
    damping_n_s_per_m: float = Field(ge=0)


class Plant(_Frozen):
    """``fts.plant/1``: a plant model and/or a measured FRF."""

    schema_: Literal["fts.plant/1"] = Field("fts.plant/1", alias="schema")
    units: SignalUnits = Field(default_factory=SignalUnits)
    model: PlantModel | None = None
    frf: FrfData | None = None
    force_model: PlantModel | None = None
    physical: PhysicalParams | None = None
    fit: FitReport | None = None
    provenance: Provenance | None = None

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)

    @model_validator(mode="after")
    def _something(self) -> Plant:
        if self.model is None and self.frf is None and self.physical is None:
            raise ValueError("expected at least one of 'model', 'frf' or 'physical', found none")
        return self


class PidGains(_Frozen):
    """C(s) = kp + ki/s + kd * W s/(s + W), W = derivative_pole_rad_s (FTS paper Eq. 9)."""

    kp: float
    ki: float
    kd: float
    derivative_pole_rad_s: float = Field(gt=0)


class DobDesign(_Frozen):
    """Disturbance observer (FTS paper Eqs. 12-13): Q on the command, Q/P_m on the output."""

    cutoff_hz: float = Field(gt=0)
    order: int = Field(ge=1)
    q: TransferFunctionData
    q_inverse_plant: TransferFunctionData
    robust_stability: dict[str, Any] = Field(default_factory=dict)


class FeedforwardDesign(_Frozen):
    """Dynamics-inversion feedforward F_c = Q_c / P_m (FTS paper Eq. 14)."""

    cutoff_hz: float = Field(gt=0)
    order: int = Field(ge=1)
    num: list[float]
    den: list[float]


class DiscreteBlock(_Frozen):
    """One discretised block: z-domain coefficients (descending powers of z) and SOS rows."""

    num: list[float]
    den: list[float]
    sos: list[list[float]] = Field(description="rows [b0, b1, b2, 1, a1, a2]")


class DiscreteController(_Frozen):
    sample_rate_hz: float = Field(gt=0)
    method: Literal["tustin", "zoh"]
    prewarp_hz: float | None = None
    blocks: dict[str, DiscreteBlock]


class Predicted(_Frozen):
    """Closed-loop figures computed after design (``None`` margin = infinite)."""

    gain_margin: float | None = None
    gain_margin_db: float | None = None
    phase_margin_deg: float | None = None
    crossover_hz: float | None = None
    phase_crossover_hz: float | None = None
    delay_margin_s: float | None = None
    bandwidth_hz: float | None = None
    bandwidth_with_ff_hz: float | None = None
    peak_sensitivity: float | None = None
    closed_loop_stable: bool | None = None
    damping: float | None = None
    tracking_sine: dict[str, float] | None = None


class SolverRecord(_Frozen):
    name: str
    status: str
    solve_time_s: float
    iterations: int | None = None
    objective: float | None = None
    grid_points: int | None = None


class IffClassical(_Frozen):
    """Classical IFF, C_d1 = K_d1/(g_inf s) (Eq. 10): optimal gain and maximum damping."""

    gain: float
    damping_max: float
    integrator_gain: float = Field(description="K_d1/g_inf, the gain of C = K/s")


class IffDesign(_Frozen):
    """Damping loop of the IFF paper (Eqs. 11-18)."""

    beta: float = Field(description="feed-through, force units per actuator-input unit")
    gain: float = Field(description="K_d2 of Eq. 15, rad/s")
    integrator_gain: float = Field(description="K_d2/(g_inf + beta), the gain of C = K/s")
    damping_target: float | None
    damping_achieved: float
    zero_rad_s: float
    pole_rad_s: float
    extra_pole_rad_s: float
    classical: IffClassical
    closed_form: dict[str, float] = Field(default_factory=dict,
                                          description="Eqs. 11-17 values (physical plants)")
    numerical: dict[str, float] = Field(default_factory=dict,
                                        description="root-locus refined beta, gain, damping")
    force_hf_gain: float = Field(description="g_inf = G_f(inf): K_a for the model of Sec. 2")
    controller: TransferFunctionData = Field(description="equivalent controller, Eq. 18: "
                                             "v = C_hat (u - F_s)")


class TrackingDesign(_Frozen):
    kind: Literal["structured_pi", "integral"]
    gain: float
    zero_rad_s: float | None = None
    num: list[float]
    den: list[float]
    integral: dict[str, float] = Field(default_factory=dict)


class Controller(_Frozen):
    """``fts.controller/1``: C(s) from tracking error (plant output units) to command."""

    schema_: Literal["fts.controller/1"] = Field("fts.controller/1", alias="schema")
    strategy: Literal["custom", "pid", "iff"] = "custom"
    plant_units: SignalUnits | None = None
    feedback: TransferFunctionData
    pid: PidGains | None = None
    dob: DobDesign | None = None
    feedforward: FeedforwardDesign | None = None
    iff: IffDesign | None = None
    tracking: TrackingDesign | None = None
    discrete: DiscreteController | None = None
    predicted: Predicted | None = None
    specs: dict[str, float | int | str | bool | None] = Field(default_factory=dict)
    solver: SolverRecord | None = None
    warnings: list[str] = Field(default_factory=list)
    provenance: Provenance | None = None

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)


class Check(_Frozen):
    name: str
    value: float | bool | None
    limit: float | bool | None
    unit: str
    passed: bool


class Report(_Frozen):
    """``fts.report/1``: the outcome of ``fts verify``."""

    schema_: Literal["fts.report/1"] = Field("fts.report/1", alias="schema")
    passed: bool
    checks: list[Check]
    metrics: dict[str, Any] = Field(default_factory=dict)
    settings: dict[str, Any] = Field(default_factory=dict)
    warnings: list[str] = Field(default_factory=list)
    provenance: Provenance | None = None

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)


class MechanismDesign(_Frozen):
    """The six dimensions of Table I (metres; alpha = l_g/l_p dimensionless)."""

    R: float = Field(gt=0)
    l_s: float = Field(gt=0)
    l_p: float = Field(gt=0)
    t_c: float = Field(gt=0)
    t_s: float = Field(gt=0)
    alpha: float = Field(gt=0, lt=1)


class MechanismPerformance(_Frozen):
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


class Objective(_Frozen):
    value: float
    terms: dict[str, float]
    targets: dict[str, float]
    weights: dict[str, float]


class OptimizerRecord(_Frozen):
    method: str = "scipy.optimize.differential_evolution"
    seed: int
    evaluations: int
    generations: int
    message: str
    wall_s: float
    history: list[float] = Field(description="best objective per generation (Fig. 1c)")
    bounds: dict[str, list[float]]


class TemplateRecord(_Frozen):
    name: str
    fixed: dict[str, float]


class Mechanism(_Frozen):
    """``fts.mechanism/1``: a flexure design, its performance, and the plant it predicts."""

    schema_: Literal["fts.mechanism/1"] = Field("fts.mechanism/1", alias="schema")
    design: MechanismDesign
    performance: MechanismPerformance
    objective: Objective
    optimizer: OptimizerRecord | None = None
    template: TemplateRecord
    actuator: dict[str, float] = Field(default_factory=dict)
    tolerance: dict[str, Any] | None = None
    pareto: list[dict[str, Any]] | None = None
    fe_check: dict[str, Any] | None = Field(default=None, description="2D FE vs matrix model")
    predicted_plant: Plant
    provenance: Provenance | None = None

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)


# kind -> {version: model}
SCHEMAS: dict[str, dict[int, type[BaseModel]]] = {
    "mechanism": {1: Mechanism},
    "plant": {1: Plant},
    "controller": {1: Controller},
    "report": {1: Report},
}
