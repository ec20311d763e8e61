"""The verification report ``fts.report/4``: checks, the figures they were taken from (one
record per plant verified), the stability of every exported block, and the settings of the
run.

Version 3 (issue 15): the margins that are checked are those of the loop that runs (the
sampled loop with the discrete blocks, the exact ZOH equivalent of the plant and the
computation delay), with the continuous design loop reported beside them; a check names its
plant and says whether it is a user requirement or a default sanity gate; tracking records say
whether the simulation diverged or saturated and give step metrics.

Version 4 (issue 26) adds the optional periodic scenario: per configuration, the error per
revolution, the steady state and the form error of the machined surface (``periodic``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .base import Artefact, Frozen, unit
from .controller import RepetitiveCheck

__all__ = [
    "Check",
    "Crossings",
    "StepMetrics",
    "BlockStability",
    "PlantVerification",
    "LoopMetrics",
    "ClosedLoopMetrics",
    "TrackingMetrics",
    "PeriodicMetrics",
    "Spread",
    "MonteCarloTracking",
    "MonteCarloMetrics",
    "VerifyMetrics",
    "HysteresisSettings",
    "VerifySettings",
    "Report",
]


class Check(Frozen):
    """One requirement or default gate: the measured value, its limit and whether it holds."""

    name: str
    value: float | bool | None = Field(description="None = infinite (e.g. no phase crossing) "
                                       "or not measurable (e.g. a diverged simulation)")
    limit: float | bool | None
    unit: str
    passed: bool
    plant: str | None = Field(None, description="the plant the check was made on")
    kind: Literal["requirement", "gate"] = Field(
        "requirement", description="requirement: a limit the user or the controller's specs "
        "set; gate: a default sanity check made whatever the requirements")
    detail: str | None = Field(None, description="what was measured, on which loop, and "
                               "where it fails")


class Crossings(Frozen):
    """Every crossing of the loop (MATLAB ``allmargin``)."""

    gain_crossovers_hz: list[float] = Field(json_schema_extra=unit("Hz"))
    phase_margins_deg: list[float] = Field(json_schema_extra=unit("deg"))
    phase_crossovers_hz: list[float] = Field(json_schema_extra=unit("Hz"))
    gain_margins: list[float | None]


class LoopMetrics(Frozen):
    """Margins and stability of one loop (``None`` margin = infinite)."""

    loop: Literal["continuous", "sampled"] = Field(
        "continuous", description="continuous: C(s) on P(s) with its delay; sampled: the "
        "discrete blocks on the exact ZOH equivalent of P with the computation delay")
    sample_rate_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    computation_delay_samples: int | None = Field(None, ge=0)
    gain_margin: float | None = None
    gain_margin_db: float | None = Field(None, json_schema_extra=unit("dB"))
    phase_margin_deg: float | None = Field(None, json_schema_extra=unit("deg"))
    crossover_hz: float | None = Field(None, description="lowest gain crossover",
                                       json_schema_extra=unit("Hz"))
    phase_margin_hz: float | None = Field(None, description="crossover of the reported PM",
                                          json_schema_extra=unit("Hz"))
    phase_crossover_hz: float | None = Field(None, description="phase crossover of the "
                                             "reported GM", json_schema_extra=unit("Hz"))
    delay_margin_s: float | None = Field(None, json_schema_extra=unit("s"))
    stability_margin: float | None = Field(None, description="min |1 + L| = 1/Ms")
    peak_sensitivity: float | None = None
    peak_complementary: float | None = None
    crossings: Crossings
    closed_loop_stable: bool
    unstable_closed_loop_poles: int | None = None


class ClosedLoopMetrics(Frozen):
    """r -> y of one configuration."""

    bandwidth_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    peak_db: float | None = Field(None, json_schema_extra=unit("dB"))
    peak_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    closed_loop_stable: bool | None = Field(None, description="every pole of the "
                                            "configuration, open-loop blocks included")


class StepMetrics(Frozen):
    """Step response of one configuration (the step of the ``step`` scenario at t = 0)."""

    overshoot_pct: float | None = Field(None, description="100 (max y - r)/r, >= 0")
    rise_time_s: float | None = Field(None, description="10 % to 90 % of the step; None = "
                                      "never reached", json_schema_extra=unit("s"))
    settling_time_s: float | None = Field(None, description="last time |y - r| exceeds the "
                                          "band; None = not settled within the record",
                                          json_schema_extra=unit("s"))
    settling_band_pct: float = Field(description="band of the settling time, % of the step")
    steady_state_error: float | None = Field(None, description="|r - mean y| over the last "
                                             "10 % of the record, plant output units")


class TrackingMetrics(Frozen):
    """Errors of one simulated scenario (plant output units; % of the reference span).

    Periodic scenarios measure after the first period; ``max_abs_error_m`` of a step is taken
    over the second half of the record, and its transient is in ``step``. A diverged
    simulation has ``diverged`` set and no error figures (they would be meaningless).
    """

    max_abs_error_m: float | None
    rms_error_m: float | None
    max_abs_error_pct: float | None = None
    rms_error_pct: float | None = None
    u_peak: float | None = Field(None, description="peak command, plant input units")
    diverged: bool = Field(False, description="the simulation was stopped: the output left "
                           "1000 x the reference span")
    saturated_fraction: float | None = Field(None, description="fraction of the samples at "
                                             "the command limit (None = no limit)")
    error_growth: float | None = Field(None, description="max |error| over the last period "
                                       "/ over the period before it (periodic scenarios)")
    step: StepMetrics | None = None


class PeriodicMetrics(Frozen):
    """The periodic scenario on one configuration (plant output units).

    Revolution k holds the samples round((k - 1) N) .. round(k N) - 1, N = fs/F. The steady
    state is the last ``steady_revolutions``; the form error is the machined surface minus
    the one asked for, y - r, over the steady state: ``form_error_pv_m`` = max - min,
    ``form_error_rms_m`` = sqrt(mean((y - r)^2)). ``converged_revolution`` is the first
    revolution from which every revolution's max |error| stays within 1.25 x the steady
    state's (None: it never does, or the run diverged). ``error_ratio`` (with the repetitive
    controller) is the steady-state max |error| over that of the same loop without it.
    """

    reference: Literal["harmonics", "surface"]
    frequency_hz: float = Field(gt=0, json_schema_extra=unit("Hz"),
                                description="revolution frequency F")
    revolution_samples: float = Field(gt=0)
    revolutions: int = Field(ge=1)
    steady_revolutions: int = Field(ge=1)
    harmonics: int | None = Field(None, ge=1)
    surface: str | None = Field(None, description="name of the surface cut (its tool path "
                                "is the reference)")
    feed_m: float | None = Field(None, ge=0, description="radial feed per revolution",
                                 json_schema_extra=unit("m"))
    repetitive: bool = Field(description="the plug-in repetitive controller ran")
    per_revolution_max_abs_error_m: list[float | None]
    per_revolution_rms_error_m: list[float | None]
    max_abs_error_m: float | None = Field(None, description="steady state")
    rms_error_m: float | None = Field(None, description="steady state")
    form_error_pv_m: float | None = None
    form_error_rms_m: float | None = None
    converged_revolution: int | None = Field(None, ge=1)
    error_ratio: float | None = None
    u_peak: float | None = Field(None, description="peak command, plant input units")
    diverged: bool = False
    saturated_fraction: float | None = None
    error_growth: float | None = Field(None, description="max |error| of the last revolution "
                                       "/ of the one before it")


class Spread(Frozen):
    """Worst value and percentiles over Monte-Carlo samples."""

    worst: float | None
    p5: float | None
    p50: float | None
    p95: float | None


class MonteCarloTracking(Frozen):
    """Tracking error of the full configuration over the samples."""

    scenario: str
    max_abs_error_m: Spread


class MonteCarloMetrics(Frozen):
    """Robustness over plant variations."""

    samples: int
    seed: int
    variations: dict[str, float | list[float]]
    stable_fraction: float
    gain_margin: Spread
    phase_margin_deg: Spread
    bandwidth_hz: Spread
    damping: Spread | None = None
    tracking: MonteCarloTracking


class VerifyMetrics(Frozen):
    """Everything ``verify`` measured on one plant."""

    loop: LoopMetrics = Field(description="the feedback loop that is checked: sampled when "
                              "the controller runs sampled")
    continuous_loop: LoopMetrics | None = Field(None, description="the continuous design "
                                                "loop C(s) P(s), for comparison")
    dob_loop: LoopMetrics | None = Field(None, description="loop broken at the plant input "
                                         "with the DOB (as ``loop``: sampled when sampled)")
    dob_continuous_loop: LoopMetrics | None = None
    damping_loop: LoopMetrics | None = Field(None, description="IFF damping loop, broken at "
                                             "the actuator input (analog)")
    closed_loop: dict[str, ClosedLoopMetrics]
    full_configuration: str
    bandwidth_hz: float | None = Field(None, description="of the full configuration",
                                       json_schema_extra=unit("Hz"))
    tracking: dict[str, dict[str, TrackingMetrics]] = Field(
        default_factory=dict, description="configuration -> scenario -> errors (sampled)")
    continuous: dict[str, dict[str, TrackingMetrics]] | None = Field(
        None, description="configuration -> scenario -> errors (continuous, linear)")
    monte_carlo: MonteCarloMetrics | None = None
    periodic: dict[str, PeriodicMetrics] | None = Field(
        None, description="configuration -> the periodic scenario (sampled)")
    repetitive: RepetitiveCheck | None = Field(
        None, description="the repetitive controller's stability condition on this plant, "
        "on the loop that runs")
    damping: float | None = Field(None, description="IFF damping loop, first mode")
    damping_loop_stable: bool | None = None
    iff_min_actuator_gain: float | None = None


class HysteresisSettings(Frozen):
    """The Bouc-Wen model used on the actuator input."""

    model: Literal["bouc-wen"] = "bouc-wen"
    strength: float
    input_half_span: float | None = None
    alpha: float | None = None
    beta: float | None = None
    gamma: float | None = None
    n: float | None = None


class VerifySettings(Frozen):
    """How the verification was run."""

    strategy: str
    requirements_source: str
    use_frf: bool = False
    loop: Literal["continuous", "sampled"] = "sampled"
    sample_rate_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    computation_delay_samples: int = Field(0, ge=0)
    hold_delay_s: float = Field(0.0, ge=0, description="delay of the plant model already due "
                                "to the hold it was identified through (replaced by the exact "
                                "hold)", json_schema_extra=unit("s"))
    scenarios: list[str] = Field(default_factory=list)
    frequency_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    amplitude: float | None = None
    duration_s: float | None = Field(None, json_schema_extra=unit("s"))
    saturation: float | None = None
    noise_rms: float = 0.0
    hysteresis: HysteresisSettings | None = None
    iff_inner_rate_hz: float | None = Field(None, json_schema_extra=unit("Hz"))
    damped_dc_gain: float | None = None


class BlockStability(Frozen):
    """Open-loop stability of one exported discrete block."""

    name: str
    stable: bool
    max_pole_magnitude: float | None = Field(None, description="largest |z| of its poles "
                                             "(None for a static gain)")
    note: str | None = None


class PlantVerification(Frozen):
    """The figures of one plant of the set."""

    name: str
    passed: bool = Field(description="every check made on this plant passed")
    metrics: VerifyMetrics


class Report(Artefact):
    """``fts.report/4``: the outcome of ``fts verify`` on one or more plants."""

    schema_: Literal["fts.report/4"] = Field("fts.report/4", alias="schema")
    passed: bool
    checks: list[Check]
    plants: list[PlantVerification] = Field(min_length=1)
    blocks: list[BlockStability] = Field(default_factory=list)
    settings: VerifySettings
    warnings: list[str] = Field(default_factory=list)

    @property
    def metrics(self) -> VerifyMetrics:
        """The first plant's metrics (the only plant's, for a single-plant verification)."""
        return self.plants[0].metrics

    def failed(self) -> list[Check]:
        """The checks that did not pass."""
        return [c for c in self.checks if not c.passed]
