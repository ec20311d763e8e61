"""The controller artefact ``fts.controller/4``.

C(s) in ``feedback`` maps the tracking error (plant output units) to the command (plant input
units); the strategy-specific blocks (PID gains, DOB, feedforward, IFF damping loop, tracking
controller), their discrete realisation, the figures predicted at design time and the design
specs are typed records. Version 4 (issue 26) adds the optional plug-in repetitive
controller (``repetitive``).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from .base import Artefact, Frozen, unit
from .plant import SignalUnits, TransferFunctionData

__all__ = [
    "PidGains",
    "DobRobustness",
    "DobDesign",
    "FeedforwardDesign",
    "DiscreteBlock",
    "DiscreteController",
    "TrackingSine",
    "Predicted",
    "SolverRecord",
    "IffClassical",
    "IffClosedForm",
    "IffNumerical",
    "IffDesign",
    "IntegralComparison",
    "TrackingDesign",
    "FilterRecord",
    "StructureRecord",
    "LoopCheck",
    "DesignStage",
    "PlantSpecs",
    "DesignRecord",
    "PidSpecs",
    "IffSpecs",
    "Specs",
    "RepetitiveCheck",
    "RepetitiveDesign",
    "Controller",
]


class PidGains(Frozen):
    """C(s) = kp + ki/s + kd * W s/(s + W), W = derivative_pole_rad_s (FTS paper Eq. 9)."""

    kp: float = Field(description="proportional gain, plant input per plant output unit "
                      "(e.g. V/m); negative for a plant of negative low-frequency gain")
    ki: float = Field(description="integral gain, plant input per plant output unit per s")
    kd: float = Field(description="derivative gain, plant input per plant output unit times s")
    derivative_pole_rad_s: float = Field(gt=0, description="W, the derivative's filter pole",
                                         json_schema_extra=unit("rad/s"))


class DobRobustness(Frozen):
    """The checks of Proposition 1 (FTS paper) and the loop's stability with the delay."""

    pf_hurwitz: bool = Field(description="P_f of Eq. 16 Hurwitz for |R_d| <= rd_bound")
    rd_bound: float
    plant_minimum_phase: bool
    plant_stable: bool
    stable_with_delay: bool
    delay_s: float = Field(json_schema_extra=unit("s"))


class DobDesign(Frozen):
    """Disturbance observer (FTS paper Eqs. 12-13): Q on the command, Q/P_m on the output."""

    cutoff_hz: float = Field(gt=0, json_schema_extra=unit("Hz"))
    order: int = Field(ge=1)
    q: TransferFunctionData
    q_inverse_plant: TransferFunctionData
    robust_stability: DobRobustness


class FeedforwardDesign(Frozen):
    """Dynamics-inversion feedforward F_c = Q_c / P_m (FTS paper Eq. 14)."""

    cutoff_hz: float = Field(gt=0, json_schema_extra=unit("Hz"))
    order: int = Field(ge=1)
    num: list[float]
    den: list[float]


class DiscreteBlock(Frozen):
    """One discretised block: z-domain coefficients (descending powers of z) and SOS rows."""

    num: list[float] = Field(min_length=1)
    den: list[float] = Field(min_length=1)
    sos: list[list[float]] = Field(description="rows [b0, b1, b2, 1, a1, a2]")

    @model_validator(mode="after")
    def _shape(self) -> DiscreteBlock:
        if self.den[0] == 0.0:
            raise ValueError("expected a non-zero leading denominator coefficient, found 0")
        for i, row in enumerate(self.sos):
            if len(row) != 6:
                raise ValueError(f"expected SOS rows of 6 coefficients [b0, b1, b2, 1, a1, a2], "
                                 f"found {len(row)} in row {i}")
            if row[3] != 1.0:
                raise ValueError(f"expected a0 = 1 in SOS row {i}, found {row[3]}")
        return self


class DiscreteController(Frozen):
    """Every block of the controller at one sample rate."""

    sample_rate_hz: float = Field(gt=0, json_schema_extra=unit("Hz"))
    method: Literal["tustin", "zoh"]
    prewarp_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    blocks: dict[str, DiscreteBlock]

    @model_validator(mode="after")
    def _feedback(self) -> DiscreteController:
        if "feedback" not in self.blocks:
            raise ValueError(f"expected a 'feedback' block, found blocks {sorted(self.blocks)}")
        return self


class TrackingSine(Frozen):
    """Predicted steady-state error amplitude for a sine reference (plant output units)."""

    frequency_hz: float = Field(json_schema_extra=unit("Hz"))
    amplitude: float
    pid_error_amplitude: float
    pid_ff_error_amplitude: float | None = None


class Predicted(Frozen):
    """Closed-loop figures computed after design (``None`` margin = infinite).

    ``crossover_hz`` is the lowest gain crossover; ``phase_margin_hz`` where the reported
    phase margin is measured; ``phase_crossover_hz`` where the reported gain margin is.
    """

    gain_margin: float | None = Field(None, description="gain margin of the feedback loop "
                                      "L = C P (sampled when designed sampled), absolute")
    gain_margin_db: float | None = Field(None, description="the same gain margin in dB",
                                         json_schema_extra=unit("dB"))
    phase_margin_deg: float | None = Field(None, description="phase margin of L (MATLAB's "
                                           "sign: negative when unstable)",
                                           json_schema_extra=unit("deg"))
    crossover_hz: float | None = Field(None, description="lowest gain crossover of L",
                                       json_schema_extra=unit("Hz"))
    phase_margin_hz: float | None = Field(None, description="the gain crossover the phase "
                                          "margin is taken at", json_schema_extra=unit("Hz"))
    phase_crossover_hz: float | None = Field(None, description="the phase crossover the gain "
                                             "margin is taken at",
                                             json_schema_extra=unit("Hz"))
    delay_margin_s: float | None = Field(None, description="smallest extra delay that "
                                         "destabilises L", json_schema_extra=unit("s"))
    bandwidth_hz: float | None = Field(None, description="-3 dB bandwidth of the feedback "
                                       "loop alone, L/(1 + L) (the report's metrics."
                                       "bandwidth_hz is the full configuration's, e.g. with "
                                       "the feedforward)", json_schema_extra=unit("Hz"))
    bandwidth_with_ff_hz: float | None = Field(None, description="-3 dB bandwidth of r -> y "
                                               "with the feedforward, (L + F P)/(1 + L)",
                                               json_schema_extra=unit("Hz"))
    peak_sensitivity: float | None = Field(None, description="max |1/(1 + L)| on the check "
                                           "grid, absolute")
    closed_loop_stable: bool | None = None
    closed_loop_damping: float | None = Field(
        None, description="damping ratio of the dominant closed-loop pole pair of the "
        "tracking loop (IFF)")
    tracking_sine: TrackingSine | None = None


class SolverRecord(Frozen):
    """What the convex solver reported."""

    name: str
    status: str
    solve_time_s: float = Field(json_schema_extra=unit("s"))
    iterations: int | None = None
    objective: float | None = None
    grid_points: int | None = None


class IffClassical(Frozen):
    """Classical IFF, C_d1 = K_d1/(g_inf s) (Eq. 10): optimal gain and maximum damping.

    For a physical plant these are Eqs. 12 and 11 (structural damping c_f neglected; the
    root-locus optimum with c_f is ``IffClosedForm.ciff_*_numerical``); for an identified model,
    the root-locus optimum.
    """

    gain: float = Field(json_schema_extra=unit("rad/s"))
    damping_max: float
    integrator_gain: float = Field(description="K_d1/g_inf, the gain of C = K/s")


class IffClosedForm(Frozen):
    """Eqs. 11-17 and 27 evaluated for a physical single-DOF plant."""

    ciff_gain: float
    ciff_damping_max: float
    ciff_gain_numerical: float
    ciff_damping_numerical: float
    beta: float | None = None
    gain: float | None = None
    zero_rad_s: float | None = Field(None, json_schema_extra=unit("rad/s"))
    damping_max: float | None = None
    damping_of_poles: float | None = None
    extra_pole_cardano_rad_s: float | None = Field(None, json_schema_extra=unit("rad/s"))


class IffNumerical(Frozen):
    """Root-locus refined beta, gain and damping."""

    beta: float
    gain: float
    damping: float


class IffDesign(Frozen):
    """Damping loop of the IFF paper (Eqs. 11-18)."""

    beta: float = Field(description="feed-through, force units per actuator-input unit")
    gain: float = Field(description="K_d2 of Eq. 15, rad/s")
    integrator_gain: float = Field(description="K_d2/(g_inf + beta), the gain of C = K/s")
    damping_target: float | None
    damping_achieved: float = Field(description="damping ratio of the damping loop's first "
                                    "mode")
    zero_rad_s: float = Field(json_schema_extra=unit("rad/s"))
    pole_rad_s: float = Field(json_schema_extra=unit("rad/s"))
    extra_pole_rad_s: float = Field(json_schema_extra=unit("rad/s"))
    classical: IffClassical
    closed_form: IffClosedForm | None = None
    numerical: IffNumerical | None = None
    force_hf_gain: float = Field(description="g_inf = G_f(inf): K_a for the model of Sec. 2")
    controller: TransferFunctionData = Field(description="equivalent controller, Eq. 18: "
                                             "v = C_hat (u - F_s)")


class IntegralComparison(Frozen):
    """The plain integral tracking controller of Eq. 19, for comparison."""

    gain: float
    gain_margin_db: float | None = Field(None, json_schema_extra=unit("dB"))
    phase_margin_deg: float | None = Field(None, json_schema_extra=unit("deg"))
    bandwidth_hz: float = Field(json_schema_extra=unit("Hz"))
    eq25_bound_product: float | None = None
    stability_bound_gain: float | None = None


class TrackingDesign(Frozen):
    """The tracking controller around the IFF loop (Eq. 27 structured PI)."""

    kind: Literal["structured_pi", "integral"]
    gain: float
    zero_rad_s: float | None = Field(None, json_schema_extra=unit("rad/s"))
    num: list[float]
    den: list[float]
    integral: IntegralComparison | None = None


class FilterRecord(Frozen):
    """A fixed filter multiplying the linear part of the controller (unit DC gain).

    notch: (s^2 + 2 zeta_zero w s + w^2)/(s^2 + 2 zeta_pole w s + w^2), w = 2 pi frequency_hz;
    lowpass: Butterworth of ``order`` with cut-off ``frequency_hz``.
    """

    kind: Literal["notch", "lowpass"]
    frequency_hz: float = Field(gt=0, json_schema_extra=unit("Hz"))
    zeta_zero: float | None = Field(None, ge=0)
    zeta_pole: float | None = Field(None, gt=0)
    order: int | None = Field(None, ge=1, le=8)
    placed: Literal["given", "auto"] = "given"

    @model_validator(mode="after")
    def _fields(self) -> FilterRecord:
        if self.kind == "notch" and (self.zeta_zero is None or self.zeta_pole is None):
            raise ValueError("a notch needs 'zeta_zero' and 'zeta_pole'")
        if self.kind == "lowpass" and self.order is None:
            raise ValueError("a lowpass needs 'order'")
        return self


class StructureRecord(Frozen):
    """C(s) = F(s) sum_i rho_i phi_i(s): the basis phi, its parameters rho and the filters F.

    pid: phi = (1, 1/s, W s/(s + W)) (FTS paper Eq. 9), rho = (kp, ki, kd);
    laguerre: phi = (1/s, 1, g, g^2, ..., g^(order-1)), g = (s - a)/(s + a),
    a = ``laguerre_pole_rad_s``, rho = (ki, r0, ..., r_{order-1}).
    ``ki`` (the integral gain lim s C(s)) is what the design maximises. ``sign`` = -1 for a
    plant of negative gain: C(s) = -F(s) sum_i rho_i phi_i(s) (the design runs on -P).
    """

    kind: Literal["pid", "laguerre"]
    names: list[str]
    parameters: list[float]
    derivative_pole_rad_s: float | None = Field(None, gt=0, json_schema_extra=unit("rad/s"))
    laguerre_pole_rad_s: float | None = Field(None, gt=0, json_schema_extra=unit("rad/s"))
    order: int | None = Field(None, ge=1, le=12)
    filters: list[FilterRecord] = Field(default_factory=list)
    sign: Literal[1, -1] = 1

    @model_validator(mode="after")
    def _sizes(self) -> StructureRecord:
        if len(self.names) != len(self.parameters):
            raise ValueError(f"expected as many names as parameters, found {len(self.names)} "
                             f"and {len(self.parameters)}")
        return self


class LoopCheck(Frozen):
    """One plant's loop as re-checked exactly (``None`` margin = infinite).

    ``phase_margin_deg`` and ``gain_margin`` are the worst over every crossing (the specs hold
    at every one), in MATLAB's convention as in ``predicted`` and the verify report: the
    phase margin 180 deg + angle L at the gain crossover where |PM| is least, signed (negative
    when L crosses in the upper half-plane), taken at ``phase_margin_hz``; the gain margin the
    one nearest 0 dB, at ``phase_crossover_hz``. ``crossover_hz`` is the lowest gain
    crossover (what the crossover spec constrains).
    """

    plant: str
    gain_margin: float | None = None
    gain_margin_db: float | None = Field(None, json_schema_extra=unit("dB"))
    phase_margin_deg: float | None = Field(None, json_schema_extra=unit("deg"))
    crossover_hz: float | None = Field(None, description="lowest gain crossover",
                                       json_schema_extra=unit("Hz"))
    phase_margin_hz: float | None = Field(None, description="crossover of the reported PM",
                                          json_schema_extra=unit("Hz"))
    phase_crossover_hz: float | None = Field(None, description="phase crossover of the "
                                             "reported GM", json_schema_extra=unit("Hz"))
    peak_sensitivity: float | None = None
    closed_loop_stable: bool
    meets_specs: bool
    violations: list[str] = Field(default_factory=list)


class DesignStage(Frozen):
    """One stage of the design: the LP (the paper's) or its refinement."""

    method: Literal["lp", "refine"]
    integral_gain: float
    parameters: list[float]
    loops: list[LoopCheck]
    iterations: int = Field(ge=0)
    grid_refinements: int = Field(0, ge=0)
    solve_time_s: float = Field(ge=0, json_schema_extra=unit("s"))


class PlantSpecs(Frozen):
    """The specs one plant of the set was designed for."""

    plant: str
    gain_margin: float
    phase_margin_deg: float = Field(json_schema_extra=unit("deg"))
    crossover_hz: float = Field(json_schema_extra=unit("Hz"))
    design_on: Literal["model", "frf"]
    open_loop_integrators: int = Field(0, ge=0)
    open_loop_unstable_poles: int = Field(0, ge=0, description="open-loop poles in the right "
                                          "half-plane the Nyquist count of an FRF assumed")


class DesignRecord(Frozen):
    """How the feedback controller was designed: for which loop, to what objective, with
    which robustness bounds, and what each stage reached."""

    loop: Literal["continuous", "sampled"]
    sample_rate_hz: float | None = Field(None, gt=0, json_schema_extra=unit("Hz"))
    computation_delay_samples: int = Field(0, ge=0)
    hold_delay_s: float = Field(0.0, ge=0, json_schema_extra=unit("s"),
                                description="delay of the model already due to the hold it "
                                "was identified through (replaced by the exact hold)")
    objective: Literal["integral", "crossover"] = "integral"
    max_sensitivity: float | None = Field(None, gt=1)
    max_controller_gain: float | None = Field(None, gt=0)
    controller_gain_above_hz: float | None = Field(None, gt=0, json_schema_extra=unit("Hz"))
    plants: list[PlantSpecs]
    stages: list[DesignStage]
    notes: list[str] = Field(default_factory=list)


class PidSpecs(Frozen):
    """What ``tune_pid`` was asked for (the first plant's specs; ``design.plants`` has all)."""

    strategy: Literal["pid"] = "pid"
    gain_margin: float
    phase_margin_deg: float = Field(json_schema_extra=unit("deg"))
    crossover_hz: float = Field(json_schema_extra=unit("Hz"))
    derivative_pole_rad_s: float = Field(json_schema_extra=unit("rad/s"))
    dob_cutoff_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    ff_cutoff_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    sample_rate_hz: float = Field(json_schema_extra=unit("Hz"))
    computation_delay_samples: int = Field(0, ge=0)
    max_sensitivity: float | None = Field(None, gt=1)
    method: Literal["lp", "refine"] = "lp"
    grid_points: int
    design_on: Literal["model", "frf"]
    discretization: Literal["tustin", "zoh"]


class IffSpecs(Frozen):
    """What ``tune_iff`` was asked for."""

    strategy: Literal["iff"] = "iff"
    damping: float
    classical: bool
    beta: float | None = None
    phase_margin_deg: float = Field(json_schema_extra=unit("deg"))
    gain_margin_db: float = Field(json_schema_extra=unit("dB"))
    sample_rate_hz: float = Field(json_schema_extra=unit("Hz"))
    discretization: Literal["tustin", "zoh"]
    # the loop the tracking gain was designed on (artefacts before it: the continuous one)
    loop: Literal["continuous", "sampled"] = "continuous"


Specs = Annotated[PidSpecs | IffSpecs, Field(discriminator="strategy")]


class RepetitiveCheck(Frozen):
    """The stability condition max |Q H (1 - k L T)| on one plant's model or measured FRF."""

    plant: str
    data: Literal["model", "frf"]
    worst: float = Field(ge=0, description="largest value of the condition on the grid")
    worst_hz: float = Field(json_schema_extra=unit("Hz"))
    points: int = Field(ge=1, description="grid points checked")
    up_to_hz: float = Field(json_schema_extra=unit("Hz"), description="where the data stop "
                            "(the Nyquist frequency for a model, the last line of an FRF)")
    above_band_bound: float | None = Field(
        None, description="FRF only: the bound |Q H| (1 + k |L| max|T|) above the FRF's band")
    passed: bool


class RepetitiveDesign(Frozen):
    """A plug-in repetitive controller, w = Q z^-N (w + k L e), added to the reference of the
    feedback and the feedforward (e = r - y measured); :mod:`fts_tool.lti.repetitive` has the
    convention of the taps.

    ``q_taps`` Q(z) = sum_i q_i z^(m - i) (zero phase, 2m + 1 taps); ``interpolation_taps``
    the fractional part of N ([1] for an integer N, else the 4 cubic Lagrange taps over
    whole delays N_i - 1 .. N_i + 2); the delay line applies G = Q H =
    sum_j g_j z^-(delay_offset_samples + j), g = q * h; ``learning_taps``
    L(z) = sum_i l_i z^(learning_lead_samples - i).
    """

    injection: Literal["reference"] = Field("reference", description="the correction w is "
                                            "added to the reference the feedback and the "
                                            "feedforward see")
    frequency_hz: float = Field(gt=0, json_schema_extra=unit("Hz"),
                                description="revolution frequency F")
    period_samples: float = Field(gt=0, description="N = fs/F, possibly not an integer")
    delay_offset_samples: int = Field(ge=1)
    interpolation: Literal["none", "lagrange3"]
    interpolation_taps: list[float] = Field(min_length=1)
    q_cutoff_hz: float = Field(gt=0, json_schema_extra=unit("Hz"), description="|Q| = 1/2")
    q_cutoff_from: Literal["given", "auto"]
    q_passband_hz: float = Field(ge=0, json_schema_extra=unit("Hz"),
                                 description="|1 - Q| <= 0.01 up to here")
    q_taps: list[float] = Field(min_length=1)
    learning_gain: float = Field(gt=0, lt=2)
    learning_lead_samples: int = Field(ge=0)
    learning_taps: list[float] = Field(min_length=1)
    learning_from: Literal["model", "frf"]
    learning_plant: str
    margin: float = Field(ge=0, le=0.9, description="the condition must stay <= 1 - margin")
    worst_condition: float = Field(ge=0)
    worst_hz: float = Field(json_schema_extra=unit("Hz"))
    checks: list[RepetitiveCheck]
    memory_doubles: int = Field(ge=1, description="numbers kept between samples (delay line, "
                                "last errors, last corrections)")
    notes: list[str] = Field(default_factory=list)

    @model_validator(mode="after")
    def _shape(self) -> RepetitiveDesign:
        if len(self.q_taps) % 2 != 1:
            raise ValueError(f"expected an odd number of Q taps (zero phase), found "
                             f"{len(self.q_taps)}")
        n = len(self.interpolation_taps)
        if n != (1 if self.interpolation == "none" else 4):
            raise ValueError(f"expected {'1' if self.interpolation == 'none' else '4'} "
                             f"interpolation taps for {self.interpolation!r}, found {n}")
        # the offset follows from N and the taps: floor(N) - (1 with the fractional delay) - m
        whole = math.floor(self.period_samples + 1e-9)
        expected = whole - (0 if n == 1 else 1) - (len(self.q_taps) - 1) // 2
        if self.delay_offset_samples != expected:
            raise ValueError(f"expected delay_offset_samples = {expected} for a period of "
                             f"{self.period_samples:g} samples and {len(self.q_taps)} Q taps, "
                             f"found {self.delay_offset_samples}")
        if self.delay_offset_samples <= self.learning_lead_samples:
            raise ValueError(f"expected the delay offset ({self.delay_offset_samples}) to "
                             f"exceed the learning lead ({self.learning_lead_samples})")
        return self


class Controller(Artefact):
    """``fts.controller/4``: C(s) from tracking error (plant output units) to command."""

    schema_: Literal["fts.controller/4"] = Field("fts.controller/4", alias="schema")
    strategy: Literal["custom", "pid", "iff"] = "custom"
    plant_units: SignalUnits | None = None
    feedback: TransferFunctionData
    pid: PidGains | None = Field(None, description="the gains when C(s) is a plain PID; None "
                                 "when filters (notches, a low-pass) or another basis shape "
                                 "it: C(s) is then F(s) times the basis, with the gains in "
                                 "structure.parameters and the filters in structure.filters")
    structure: StructureRecord | None = None
    design: DesignRecord | None = None
    dob: DobDesign | None = None
    feedforward: FeedforwardDesign | None = None
    iff: IffDesign | None = None
    tracking: TrackingDesign | None = None
    discrete: DiscreteController | None = None
    predicted: Predicted | None = None
    specs: Specs | None = None
    solver: SolverRecord | None = None
    repetitive: RepetitiveDesign | None = None
    warnings: list[str] = Field(default_factory=list)
