"""Options, results and helpers shared by the verification steps."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts import Crossings, LoopMetrics, Plant, Report, Spread
from ..errors import InputError
from ..lti import Margins, Tf, frequency_grid
from ..progress import Progress
from ..sim import BoucWen, SimResult, Surface, calibrate_bouc_wen
from ..units import rad_s_to_hz

__all__ = ["VerifyOptions", "VerifyResult", "PlantResult", "DEFAULT_VARIATIONS", "finite",
           "analysis_grid", "loop_metrics", "hysteresis_for", "saturation_for", "spread",
           "scenario_options"]

# relative half-ranges of the uniform Monte-Carlo variations
DEFAULT_VARIATIONS: dict[str, Any] = {
    "f0_hz": 0.10, "zeta": 0.50, "gain": 0.10, "tau_s": 0.20,
    "mass_kg": (0.54, 1.84),  # Table 3 payloads 47.8-163.3 g about 88.8 g
    "stiffness": 0.10}


@dataclass
class VerifyOptions:
    """How to verify: frequency data, scenarios, nonlinearities, Monte-Carlo.

    Attributes
    ----------
    use_frf : bool
        Analyse on the plant's measured FRF instead of its model.
    open_loop_unstable_poles, open_loop_integrators : int, optional
        Unstable plant poles and poles at the origin, for an FRF-only plant, which cannot tell
        (default: what the controller's design record says it assumed, else 0).
    scenarios : tuple of str
        Reference profiles (:data:`fts_tool.sim.SCENARIOS`).
    frequency_hz, amplitude : float, optional
        Scenario frequency (Hz) and amplitude (plant output units); default (None) scaled to
        each plant and controller (:func:`scenario_options`).
    duration_s : float, optional
        Simulated time; default per scenario.
    hysteresis : float
        Bouc-Wen strength on the actuator input (fraction of span; 0 = none).
    saturation : float, optional
        Command limit (plant input units); default 10 for V inputs, 0 = none.
    noise_rms : float
        Sensor noise RMS (plant output units).
    disturbance_amplitude : float
        Input disturbance of the cutting scenario (plant input units); 0 (the default) means
        0.5 (:func:`fts_tool.sim.make_scenario`).
    sample_rate_hz : float, optional
        Rate of the sampled loop; default the controller's (its discrete blocks', which no
        other rate may contradict), else its specs', else 50 kHz.
    computation_delay_samples : int, optional
        Samples between measuring and applying a command; default the controller's design
        record, else its specs, else 0.
    hold_delay_s : float, optional
        Delay the plant model carries for the hold it was identified through (removed before
        the exact ZOH adds its own); default the controller's design record, else 0.
    continuous : bool
        Also give the linear continuous loops' periodic steady-state errors.
    monte_carlo : int
        Number of plant samples (0 = none).
    seed : int
        Seed of every random draw.
    variations : dict
        Monte-Carlo half-ranges (see :data:`DEFAULT_VARIATIONS`); keys not given keep their
        defaults.
    progress : callable, optional
        ``progress("Monte-Carlo", done, total)`` (:mod:`fts_tool.progress`) as the samples
        are analysed and then simulated.
    spindle_hz : float, optional
        Revolution frequency of the periodic scenario, Hz (default: the controller's
        repetitive controller's, else ``frequency_hz``).
    revolutions : int
        Revolutions the periodic scenario simulates.
    harmonics : int
        Harmonics of the periodic scenario's reference (without a surface).
    surface : Surface, optional
        The surface whose tool path is the periodic scenario's reference.
    feed_m : float
        Radial feed per revolution of the surface's tool path, m.
    """

    use_frf: bool = False
    open_loop_unstable_poles: int | None = None
    open_loop_integrators: int | None = None
    scenarios: tuple[str, ...] = ("sine",)
    frequency_hz: float | None = None
    amplitude: float | None = None
    duration_s: float | None = None
    hysteresis: float = 0.12
    saturation: float | None = None
    noise_rms: float = 0.0
    disturbance_amplitude: float = 0.0
    sample_rate_hz: float | None = None
    computation_delay_samples: int | None = None
    hold_delay_s: float | None = None
    continuous: bool = True
    monte_carlo: int = 0
    seed: int = 0
    variations: dict[str, Any] = field(default_factory=lambda: dict(DEFAULT_VARIATIONS))
    progress: Progress | None = field(default=None, compare=False, repr=False)
    spindle_hz: float | None = None
    revolutions: int = 100
    harmonics: int = 1
    surface: Surface | None = None
    feed_m: float = 5e-6

    def __post_init__(self) -> None:
        # variations given in part keep the defaults of the others (the Monte-Carlo reads
        # every key)
        if isinstance(self.variations, dict):
            self.variations = {**DEFAULT_VARIATIONS, **self.variations}

    @property
    def reference_frequency_hz(self) -> float:
        """The scenario frequency, resolved (:func:`scenario_options`), Hz."""
        assert self.frequency_hz is not None, "scenario_options resolves the frequency"
        return float(self.frequency_hz)

    @property
    def reference_amplitude(self) -> float:
        """The scenario amplitude, resolved (:func:`scenario_options`), output units."""
        assert self.amplitude is not None, "scenario_options resolves the amplitude"
        return float(self.amplitude)


@dataclass
class PlantResult:
    """What the plots need of one plant's verification.

    Attributes
    ----------
    name : str
        The plant's name (its file, or "plant 1", ...).
    omega : (n,) ndarray, rad/s
        Grid of the checked loop (below the Nyquist frequency when sampled).
    loop : (n,) ndarray of complex
        The checked feedback loop L on ``omega`` (sampled: C_d z^-m P_d).
    margins : Margins
        The margins of ``loop``.
    closed_loop : dict of str to (n,) ndarray of complex
        r -> y of each configuration on ``omega``.
    traces : dict
        configuration -> scenario -> :class:`fts_tool.sim.SimResult`.
    continuous_omega, continuous_loop : ndarray, optional
        The continuous design loop C(s) P(s), for comparison.
    periodic : dict
        configuration -> :class:`fts_tool.verify.periodic.PeriodicTrace` of the periodic
        scenario.
    output_unit : str
        The plant's output unit (``plant.units.output``), the unit of the traces' reference,
        output and error (the figures scale a length to um or nm, show any other unit as is).
    """

    name: str
    omega: NDArray[np.float64]
    loop: NDArray[np.complex128]
    margins: Margins
    closed_loop: dict[str, NDArray[np.complex128]]
    traces: dict[str, dict[str, SimResult]]
    continuous_omega: NDArray[np.float64] | None = None
    continuous_loop: NDArray[np.complex128] | None = None
    periodic: dict[str, Any] = field(default_factory=dict)
    output_unit: str = "m"


@dataclass
class VerifyResult:
    """Result of :func:`fts_tool.verify.check`: the report and what the plots need.

    ``omega``, ``loop``, ``margins``, ``closed_loop`` and ``traces`` are the first plant's
    (the only one's, for a single plant); ``plants`` has every plant's.

    Attributes
    ----------
    artefact : Report
        The ``fts.report`` record (without provenance).
    plants : list of PlantResult
        Per plant: its grid, checked loop, margins, closed loops and simulations.
    """

    artefact: Report
    plants: list[PlantResult]

    @property
    def omega(self) -> NDArray[np.float64]:
        """The first plant's grid, rad/s."""
        return self.plants[0].omega

    @property
    def loop(self) -> NDArray[np.complex128]:
        """The first plant's checked loop."""
        return self.plants[0].loop

    @property
    def margins(self) -> Margins:
        """The first plant's margins of the checked loop."""
        return self.plants[0].margins

    @property
    def closed_loop(self) -> dict[str, NDArray[np.complex128]]:
        """The first plant's closed loops."""
        return self.plants[0].closed_loop

    @property
    def traces(self) -> dict[str, dict[str, SimResult]]:
        """The first plant's simulations."""
        return self.plants[0].traces


def finite(x: Any) -> Any:
    """JSON-safe number: inf/nan -> None; bools stay bools.

    Parameters
    ----------
    x : float, int, bool, numpy scalar or None
        The value; anything ``float()`` accepts.

    Returns
    -------
    float, bool or None
        ``bool(x)`` for a Python or NumPy bool, None for None, inf or NaN, else ``float(x)``.
    """
    if x is None:
        return None
    if isinstance(x, bool | np.bool_):
        return bool(x)
    x = float(x)
    return x if math.isfinite(x) else None


def analysis_grid(systems: Iterable[Tf], hint_hz: float | None = None, *, n: int = 6000,
                  per_mode: int = 1500) -> NDArray[np.float64]:
    """A grid from four decades below the slowest to 50x the fastest pole of ``systems``.

    Parameters
    ----------
    systems : iterable of Tf
        The continuous systems whose poles set the range (poles at s = 0 are ignored) and
        whose lightly damped modes are resolved (:func:`fts_tool.lti.frequency_grid`).
        Without a non-zero pole the range is 1 Hz to 10 kHz before widening.
    hint_hz : float, optional
        A frequency the range must include (e.g. the crossover spec), Hz; None or 0: none.
    n : int
        Number of log-spaced base points.
    per_mode : int
        Extra points around each lightly damped mode (damping ratio below 0.2).

    Returns
    -------
    (k,) ndarray of float
        Increasing angular frequencies, rad/s, from f_lo/1e4 to 50 f_hi, f_lo and f_hi the
        slowest and fastest pole frequencies (Hz, widened to ``hint_hz``): ``n`` log-spaced
        points and ``per_mode`` more around each lightly damped mode, sorted and unique.
    """
    items = list(systems)
    ws = [abs(r) for t in items for r in t.poles if abs(r) > 0]
    lo = rad_s_to_hz(min(ws)) if ws else 1.0
    hi = rad_s_to_hz(max(ws)) if ws else 1e4
    if hint_hz:
        lo, hi = min(lo, hint_hz), max(hi, hint_hz)
    return frequency_grid(lo / 1e4, hi * 50, n, items, per_mode=per_mode)


def loop_metrics(m: Margins, stable: bool, unstable_poles: int | None = None, *,
                 sample_rate_hz: float | None = None,
                 computation_delay_samples: int | None = None) -> LoopMetrics:
    """The artefact record of one loop's margins (sampled when ``sample_rate_hz`` is given).

    Parameters
    ----------
    m : Margins
        The loop's margins (:func:`fts_tool.lti.loop_margins`); infinite or NaN values are
        recorded as None.
    stable : bool
        Whether the closed loop is stable.
    unstable_poles : int, optional
        Number of unstable closed-loop poles (None: not counted, e.g. undecided).
    sample_rate_hz : float, optional
        Rate of a sampled loop, Hz; None (or 0) records a continuous loop.
    computation_delay_samples : int, optional
        Samples of computation delay of a sampled loop; dropped for a continuous one.

    Returns
    -------
    LoopMetrics
        Margins (gain margin absolute and in dB, phase margin in deg, delay margin in s,
        1/Ms), crossover frequencies in Hz, every crossing, peak sensitivities and stability.
    """
    return LoopMetrics(
        loop="sampled" if sample_rate_hz else "continuous", sample_rate_hz=sample_rate_hz,
        computation_delay_samples=computation_delay_samples if sample_rate_hz else None,
        gain_margin=finite(m.gain_margin), gain_margin_db=finite(m.gain_margin_db),
        phase_margin_deg=finite(m.phase_margin_deg), crossover_hz=finite(m.crossover_hz),
        phase_margin_hz=finite(m.pm_frequency_hz), phase_crossover_hz=finite(m.gm_frequency_hz),
        delay_margin_s=finite(m.delay_margin_s), stability_margin=finite(m.stability_margin),
        peak_sensitivity=finite(m.peak_sensitivity),
        peak_complementary=finite(m.peak_complementary),
        crossings=Crossings(
            gain_crossovers_hz=[float(rad_s_to_hz(w)) for w in m.gain_crossovers_rad_s],
            phase_margins_deg=[float(v) for v in m.phase_margins_deg],
            phase_crossovers_hz=[float(rad_s_to_hz(w)) for w in m.phase_crossovers_rad_s],
            gain_margins=[finite(v) for v in m.gain_margins]),
        closed_loop_stable=bool(stable), unstable_closed_loop_poles=unstable_poles)


DEFAULT_FREQUENCY_HZ = 100.0  # FTS paper Fig. 7: 100 Hz ...
DEFAULT_AMPLITUDE_M = 5e-6  # ... 5 um, at a 500 Hz crossover
CROSSOVER_RATIO = 5.0  # the default reference lies at most this far below the crossover
COMMAND_FRACTION = 0.5  # of the command limit the default reference may need
MAX_LENGTH = 1.0  # m: a positioner's stroke is micrometres to millimetres


def scenario_options(plant: Plant, opts: VerifyOptions, crossover_hz: float | None
                     ) -> tuple[VerifyOptions, list[str]]:
    """``opts`` with the scenario's frequency and amplitude resolved for one plant, and what
    was assumed.

    Unless given: the FTS paper's 100 Hz, at most a fifth of the controller's crossover spec
    (its 100 Hz sine sits a fifth below its 500 Hz crossover; a thermal loop designed to
    cross at 0.05 Hz gets 0.01 Hz); its 5 um for a length output, other outputs what one
    input unit gives at that frequency; with the default command limit (10 V for a voltage
    input) at most what half of it gives there, so the default scenario never saturates a
    design that is fine. A length amplitude or noise above 1 m is refused.

    Parameters
    ----------
    plant : Plant
        The plant: its units and (when it has one) its model's gain at the scenario frequency.
    opts : VerifyOptions
        The options; ``frequency_hz`` and ``amplitude`` are resolved when None.
    crossover_hz : float, optional
        The controller's crossover spec, Hz; None, 0 or non-finite: the 100 Hz default stands.

    Returns
    -------
    opts : VerifyOptions
        A copy with ``frequency_hz`` (Hz) and ``amplitude`` (plant output units) set.
    notes : list of str
        What was assumed (reported as warnings); empty when nothing was.

    Raises
    ------
    InputError
        The plant's output is a length (m) and the amplitude or the noise RMS exceeds 1 m.
    """
    notes: list[str] = []
    f = opts.frequency_hz
    if f is None:
        f = DEFAULT_FREQUENCY_HZ
        if crossover_hz and np.isfinite(crossover_hz) and crossover_hz / CROSSOVER_RATIO < f:
            f = crossover_hz / CROSSOVER_RATIO
            notes.append(f"scenario frequency {f:.4g} Hz: a fifth of the {crossover_hz:.4g} Hz "
                         "crossover (the default 100 Hz lies above it; give ${frequency_hz})")
    a = opts.amplitude
    if a is None:
        a, why = _default_amplitude(plant, opts, f)
        if why:
            notes.append(why)
    if plant.units.output == "m":
        for value, name in ((a, "amplitude"), (opts.noise_rms, "noise")):
            if value > MAX_LENGTH:
                raise InputError(f"expected a {name} of at most {MAX_LENGTH:g} m for a length "
                                 f"output, found {value:g} m", where="${" + name + "}")
    return dataclasses.replace(opts, frequency_hz=f, amplitude=a), notes


def _default_amplitude(plant: Plant, opts: VerifyOptions, f: float) -> tuple[float, str]:
    unit = plant.units.output
    gain = None
    if plant.model is not None:
        from ..systems import plant_model

        g = abs(complex(plant_model(plant).response_hz(np.array([f]))[0]))
        gain = g if np.isfinite(g) and g > 0 else None
    limit = saturation_for(plant, opts)
    if unit == "m":
        a, why = DEFAULT_AMPLITUDE_M, ""
    else:
        a = gain if gain is not None else 1.0
        why = (f"scenario amplitude {a:.4g} {unit}: what one {plant.units.input} gives at "
               f"{f:.4g} Hz (give ${{amplitude}})")
    if (opts.saturation is None and limit is not None and gain is not None
            and a / gain > COMMAND_FRACTION * limit):  # the default limit, not the user's
        a = COMMAND_FRACTION * limit * gain
        why = (f"scenario amplitude {a:.4g} {unit}: what half the {limit:g} {plant.units.input} "
               f"command limit gives at {f:.4g} Hz, so the default scenario does not saturate "
               "(give ${amplitude})")
    return float(a), why


def command_gain(model: Tf, opts: VerifyOptions) -> float:
    """|P| that turns the scenario's amplitude into the command it needs: the DC gain, or
    for a plant with poles at the origin (infinite DC gain) |P| at the scenario's frequency
    (an integrator's command falls as 1/f).

    Parameters
    ----------
    model : Tf
        The plant's continuous model.
    opts : VerifyOptions
        Options with the scenario frequency resolved (:func:`scenario_options`); read only
        when the DC gain is infinite or zero.

    Returns
    -------
    float
        The gain, plant output units per input unit; 1.0 when neither the DC gain nor |P| at
        the scenario frequency is finite and positive.
    """
    dc = abs(model.dc_gain())
    if np.isfinite(dc) and dc > 0:
        return float(dc)
    at = abs(complex(model.at(np.array([2j * np.pi * opts.reference_frequency_hz]))[0]))
    return float(at) if np.isfinite(at) and at > 0 else 1.0


def hysteresis_for(opts: VerifyOptions, gain: float) -> BoucWen | None:
    """Bouc-Wen model calibrated to the input half-span the scenario needs (``gain``: see
    :func:`command_gain`).

    Parameters
    ----------
    opts : VerifyOptions
        Options with the amplitude resolved (:func:`scenario_options`); ``hysteresis`` is the
        strength (fraction of span, 0 = none).
    gain : float
        Plant gain, output units per input unit: the half-span is amplitude / |gain|, in input
        units.

    Returns
    -------
    BoucWen or None
        The calibrated model (:func:`fts_tool.sim.calibrate_bouc_wen`); None when
        ``opts.hysteresis`` <= 0.
    """
    if opts.hysteresis <= 0:
        return None
    return calibrate_bouc_wen(opts.hysteresis, opts.reference_amplitude / abs(gain))


def saturation_for(plant: Plant, opts: VerifyOptions) -> float | None:
    """The command limit: the option, else 10 for a voltage input, else none.

    Parameters
    ----------
    plant : Plant
        The plant; its input unit decides the default.
    opts : VerifyOptions
        ``saturation`` (plant input units): None for the default, 0 (or less) for none.

    Returns
    -------
    float or None
        The limit on |command|, plant input units (10.0 by default for a ``"V"`` input); None
        for no limit.
    """
    if opts.saturation is not None:
        return opts.saturation if opts.saturation > 0 else None
    return 10.0 if plant.units.input == "V" else None


def spread(values: Iterable[float] | NDArray[np.float64], worst: str) -> Spread:
    """Worst of the measured values and the 5/50/95 % percentiles of the finite ones.

    A NaN (a None in ``values``) is a value that could not be measured and is left out of
    everything. ``worst`` is "min" or "max", over the measured values with infinities kept (an
    unstable Monte-Carlo sample's tracking error is recorded as inf and makes the worst
    unbounded; an infinite bandwidth is the best and never the "min"), "min_abs" (the finite
    value of least magnitude, its sign kept: a MATLAB-signed phase margin, -60 deg being worse
    than +70 deg) or "min_abs_log" (the finite value nearest 1: a gain margin, 0.5 on a
    conditionally stable loop being as far from 0 dB as 2).

    Parameters
    ----------
    values : iterable of float or ndarray
        The values (e.g. one per Monte-Carlo sample); inf/NaN are left out of the percentiles.
    worst : {"min", "max", "min_abs", "min_abs_log"}
        Which value is the worst; any string other than ``"min"``, ``"min_abs"`` and
        ``"min_abs_log"`` means ``"max"``.

    Returns
    -------
    Spread
        ``worst``, ``p5``, ``p50``, ``p95`` (None where not finite); all None when no value is
        finite. For ``"min"``/``"max"`` the worst is taken over every measured (non-NaN)
        value, infinities included: an infinity on the worst side makes it None.
    """
    v = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, float)
    fin = v[np.isfinite(v)]
    if fin.size == 0:
        return Spread(worst=None, p5=None, p50=None, p95=None)
    if worst == "min_abs":  # an infinite margin (no crossing) is never the worst
        w = fin[int(np.argmin(np.abs(fin)))]
    elif worst == "min_abs_log":
        with np.errstate(divide="ignore"):
            w = fin[int(np.argmin(np.abs(np.log(np.abs(fin)))))]
    else:
        # a NaN is unmeasured and left out; an infinity is a value (an unstable sample's
        # error is recorded as inf and must stay the worst)
        measured = v[~np.isnan(v)]
        w = np.min(measured) if worst == "min" else np.max(measured)
    return Spread(worst=finite(w), p5=finite(np.percentile(fin, 5)),
                  p50=finite(np.percentile(fin, 50)), p95=finite(np.percentile(fin, 95)))
