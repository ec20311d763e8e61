"""Time-domain verification: the sampled loops that run, and the continuous loops' periodic
steady state.

Sampled. The plant is the exact ZOH equivalent of its model with the fractional delay
(modified z-transform, :func:`fts_tool.lti.zoh_plant`), after removing the delay the model
carries for the hold it was identified through, so the hold is applied once and the delay is
never rounded; the discrete blocks the controller exports run at its rate, with the
computation delay in samples; Bouc-Wen hysteresis, saturation and sensor noise act as in
:func:`fts_tool.sim.simulate_pid`. A run whose output leaves 1000 x the reference span is
stopped and reported as diverged.

Continuous. For the periodic references (sine, triangle) the linear continuous closed loops
(with the plant's delay exact, no Pade) are evaluated in the frequency domain at the
reference's harmonics: e = sum_n (1 - T(j n w)) r_n, the exact periodic steady state. No
state-space realisation is built, so no high-order polynomial can overflow. Step and cutting
references, and loops that are not stable, have no continuous figure.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts import Controller, HysteresisSettings, Plant, TrackingMetrics
from ..errors import InputError
from ..lti import (
    DTf,
    ForceLoopPlant,
    SosDTf,
    StateSpace,
    Tf,
    c2d_ss,
    damping_loop_poles,
    discretize,
)
from ..lti.sampled import ZohPlant, zoh_plant, zoh_state_space
from ..sim import (
    BoucWen,
    DiscretePlant,
    Scenario,
    SimResult,
    make_scenario,
    simulate_iff,
    stack_plants,
)
from ..sim import simulate_pid as sim_pid
from ..systems import plant_model
from .common import VerifyOptions, command_gain, hysteresis_for, saturation_for
from .feedback import closed_loops
from .metrics import tracking_record
from .sampling import LoopSettings, plant_delay_after_hold

__all__ = ["FeedbackRun", "exact_plants", "scenario", "simulate_feedback", "configurations",
           "run_form", "run_pid_batch", "iff_oversampling", "simulate_iff_loop",
           "continuous_errors", "DIVERGENCE_SPANS", "hysteresis_settings"]

Block = tuple[Any, Any]
DIVERGENCE_SPANS = 1e3  # a run is stopped when |y| exceeds this many reference spans


def exact_plants(models: list[Tf] | list[ZohPlant], loop: LoopSettings) -> DiscretePlant:
    """The exact sampled plants (ZOH equivalent with the delay line) of a batch (continuous
    models, or their ZOH equivalents already computed).

    One sample of each plant's whole-sample delay is kept in its state space (it removes the
    feed-through D from the output); the rest is the batch's input delay, run as a ring
    buffer by the simulation.

    Parameters
    ----------
    models : list of Tf or list of ZohPlant
        The batch: continuous models with their delay (the hold delay of ``loop`` is taken off
        it, :func:`~fts_tool.verify.sampling.plant_delay_after_hold`), or ZOH equivalents at
        the loop's rate.
    loop : LoopSettings
        Rate (Hz) and hold delay (s) of the loop.

    Returns
    -------
    DiscretePlant
        The stacked state spaces, (b, n, n) etc., with the common input delay in samples.

    Raises
    ------
    InputError
        A plant has direct feed-through and no delay (its sampled output would depend on the
        command of the same sample); the plants' delays differ by whole samples; the hold
        delay exceeds a model's delay; the plants are not all of the same order
        (:func:`fts_tool.sim.stack_plants`).
    """
    out, rings = [], set()
    for mdl in models:
        zp = mdl if isinstance(mdl, ZohPlant) else zoh_plant(
            mdl, loop.sample_rate_hz,
            plant_delay_after_hold(mdl, loop.hold_delay_s, loop.hold_from))
        # one sample of the delay in the state space (it takes a feed-through D off the
        # output), the rest a ring buffer in the simulation
        ring = max(zp.delay_samples - 1, 0)
        rings.add(ring)
        a, b, c, d = zoh_state_space(dataclasses.replace(zp, delay_samples=zp.delay_samples
                                                         - ring))
        if d != 0.0:
            raise InputError("the plant has direct feed-through and no delay: its sampled "
                             "output depends on the command of the same sample, which no "
                             "controller can compute", where="${plant}: model")
        out.append(StateSpace(a, b, c, d, loop.dt))
    if len(rings) > 1:
        raise InputError("expected plants of one delay in a batch", where="simulation")
    return stack_plants(out, rings.pop())


def scenario(name: str, fs: float, opts: VerifyOptions) -> Scenario:
    """The reference profile ``name`` sampled at ``fs``.

    Parameters
    ----------
    name : {"sine", "triangle", "step", "cutting"}
        The scenario (:data:`fts_tool.sim.SCENARIOS`).
    fs : float
        Sample rate of the loop, Hz.
    opts : VerifyOptions
        Options with the frequency (Hz) and amplitude (plant output units) resolved
        (:func:`~fts_tool.verify.common.scenario_options`); ``duration_s``,
        ``disturbance_amplitude`` (plant input units) and ``seed`` are passed on.

    Returns
    -------
    Scenario
        Time, reference, disturbance, settling time and span (:func:`fts_tool.sim.make_scenario`).
    """
    return make_scenario(name, sample_rate_hz=fs, frequency_hz=opts.reference_frequency_hz,
                         amplitude=opts.reference_amplitude, duration_s=opts.duration_s,
                         disturbance_amplitude=opts.disturbance_amplitude, seed=opts.seed)


def run_form(block: DTf) -> Any:
    """A block as the simulation runs it: its second-order sections when it has them (what
    the exported C code runs), else (num, den).

    Parameters
    ----------
    block : DTf
        A discrete block (an :class:`~fts_tool.lti.SosDTf` has sections).

    Returns
    -------
    ndarray or tuple of ndarray
        The (k, 6) array of sections [b0, b1, b2, 1, a1, a2], or the (num, den) coefficient
        arrays in descending powers of z.
    """
    return np.asarray(block.sections) if isinstance(block, SosDTf) else (block.num, block.den)


def configurations(loop: LoopSettings) -> dict[str, dict[str, Any]]:
    """pid, pid+ff, pid+ff+dob (as the blocks allow): the extra blocks of each.

    Parameters
    ----------
    loop : LoopSettings
        Its discrete blocks; ``"feedforward"``, ``"dob_q"`` and ``"dob_q_inverse_plant"`` are
        read.

    Returns
    -------
    dict of str to dict
        Configuration name -> the keyword arguments that add its blocks to
        :func:`fts_tool.sim.simulate_pid`, in :func:`run_form`: ``{}`` for pid,
        ``feedforward`` for pid+ff, and ``feedforward`` (when there is one) and
        ``dob`` = (Q, Q/P_m) for pid+ff+dob or pid+dob. The full configuration is last.
    """
    b = {k: run_form(v) for k, v in loop.blocks.items()}
    configs: dict[str, dict[str, Any]] = {"pid": {}}
    if "feedforward" in b:
        configs["pid+ff"] = {"feedforward": b["feedforward"]}
    if "dob_q" in b:
        name = "pid+ff+dob" if "feedforward" in b else "pid+dob"
        configs[name] = {**({"feedforward": b["feedforward"]} if "feedforward" in b else {}),
                         "dob": (b["dob_q"], b["dob_q_inverse_plant"])}
    return configs


def run_pid_batch(dplant: DiscretePlant, sc: Scenario, loop: LoopSettings,
                  extra: dict[str, Any], hyst: BoucWen | None, sat: float | None,
                  noise: NDArray[np.float64] | None) -> SimResult:
    """One sampled closed-loop run of a batch of plants.

    The feedback block of ``loop`` runs with its computation delay; a member whose |y| exceeds
    :data:`DIVERGENCE_SPANS` x the scenario's span is stopped (diverged).

    Parameters
    ----------
    dplant : DiscretePlant
        The batch of exact sampled plants (:func:`exact_plants`).
    sc : Scenario
        The reference and the input disturbance.
    loop : LoopSettings
        Rate, computation delay and the feedback block.
    extra : dict
        Further keyword arguments of :func:`fts_tool.sim.simulate_pid`: the configuration's
        blocks (:func:`configurations`), and ``repetitive`` for a plug-in repetitive
        controller.
    hyst : BoucWen, optional
        Hysteresis on the plant input; None for none.
    sat : float, optional
        Command limit, plant input units; None for none.
    noise : ndarray of float, optional
        Sensor noise added to the measured output, (b, n) for the b plants, plant output
        units; None for none.

    Returns
    -------
    SimResult
        Time, reference and the batch's outputs and commands, (b, n).
    """
    return sim_pid(dplant, sc.r, sc.disturbance, feedback=run_form(loop.blocks["feedback"]),
                   hysteresis=hyst,
                   saturation=sat, noise=noise,
                   computation_delay_samples=loop.computation_delay_samples,
                   divergence_limit=DIVERGENCE_SPANS * sc.span,
                   sample_rate_hz=loop.sample_rate_hz, **extra)


@dataclass
class FeedbackRun:
    """Errors and traces of every configuration and scenario.

    Attributes
    ----------
    tracking : dict of str to dict of str to TrackingMetrics
        configuration -> scenario -> figures of the sampled run.
    continuous : dict of str to dict of str to TrackingMetrics
        configuration -> scenario -> periodic steady state of the continuous loop (stable
        configurations, sine and triangle only).
    traces : dict of str to dict of str to SimResult
        configuration -> scenario -> the simulation.
    spans : dict of str to float
        Reference span of each scenario, plant output units.
    saturation : float or None
        The command limit used, plant input units (None: none).
    hysteresis : HysteresisSettings or None
        The hysteresis model used.
    """

    tracking: dict[str, dict[str, TrackingMetrics]] = field(default_factory=dict)
    continuous: dict[str, dict[str, TrackingMetrics]] = field(default_factory=dict)
    traces: dict[str, dict[str, SimResult]] = field(default_factory=dict)
    spans: dict[str, float] = field(default_factory=dict)
    saturation: float | None = None
    hysteresis: HysteresisSettings | None = None


def hysteresis_settings(opts: VerifyOptions, hyst: BoucWen | None, half_span: float | None
                        ) -> HysteresisSettings:
    """The artefact record of the hysteresis model used.

    Parameters
    ----------
    opts : VerifyOptions
        ``hysteresis``, the strength (fraction of span).
    hyst : BoucWen, optional
        The calibrated model, whose parameters are recorded; None when there is none.
    half_span : float, optional
        The input half-span it was calibrated to, plant input units (None: not recorded).

    Returns
    -------
    HysteresisSettings
        Strength, half-span and the Bouc-Wen parameters.
    """
    return HysteresisSettings(strength=opts.hysteresis, input_half_span=half_span,
                              **(hyst.as_dict() if hyst else {}))


def simulate_feedback(plant: Plant, c: Controller, loop: LoopSettings, opts: VerifyOptions,
                      band_pct: float, continuous_stable: dict[str, bool]) -> FeedbackRun:
    """Every configuration on every scenario, sampled as the controller runs.

    Each scenario of ``opts.scenarios`` (not the periodic one) is run on the plant's exact
    sampled model for every configuration (:func:`configurations`), with the hysteresis
    calibrated to amplitude / :func:`~fts_tool.verify.common.command_gain`, the saturation and
    the seeded sensor noise (the same noise for every configuration of a scenario); with
    ``opts.continuous`` the continuous configurations' periodic steady state is added
    (:func:`continuous_errors`).

    Parameters
    ----------
    plant : Plant
        The plant; its model is simulated.
    c : Controller
        The feedback controller (its blocks are those of ``loop``).
    loop : LoopSettings
        The loop that runs.
    opts : VerifyOptions
        Options with the scenario resolved (:func:`~fts_tool.verify.common.scenario_options`).
    band_pct : float
        Settling band of the step scenario, % of the step.
    continuous_stable : dict of str to bool
        Stability of each continuous configuration: only stable ones get continuous figures.

    Returns
    -------
    FeedbackRun
        Tracking figures and traces by configuration and scenario, the continuous figures,
        the span of each scenario (plant output units), the saturation and the hysteresis
        settings.
    """
    model = plant_model(plant)
    dplant = exact_plants([model], loop)
    gain = command_gain(model, opts)
    hyst = hysteresis_for(opts, gain)
    sat = saturation_for(plant, opts)
    rng = np.random.default_rng(opts.seed)
    configs = configurations(loop)
    run = FeedbackRun(tracking={k: {} for k in configs}, traces={k: {} for k in configs},
                      saturation=sat,
                      hysteresis=hysteresis_settings(opts, hyst,
                                                     opts.reference_amplitude / gain))
    for sc_name in opts.scenarios:
        sc = scenario(sc_name, loop.sample_rate_hz, opts)
        run.spans[sc_name] = sc.span
        noise = (opts.noise_rms * rng.standard_normal((1, sc.t.size))
                 if opts.noise_rms > 0 else None)
        for name, extra in configs.items():
            res = run_pid_batch(dplant, sc, loop, extra, hyst, sat, noise)
            run.tracking[name][sc_name] = tracking_record(res, sc, sat, band_pct)
            run.traces[name][sc_name] = res
        if opts.continuous:
            for name, rec in continuous_errors(model, loop, sc, continuous_stable).items():
                run.continuous.setdefault(name, {})[sc.name] = rec
    return run


def _harmonics(sc: Scenario, fs: float) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Harmonic numbers n and sine amplitudes b_n of a periodic reference (None otherwise):
    r(t) = sum b_n sin(n w t); the triangle's series is kept below the Nyquist frequency."""
    f, a = sc.params["frequency_hz"], sc.params["amplitude"]
    if sc.name == "sine":
        return np.array([1.0]), np.array([a])
    if sc.name == "triangle":
        n = np.arange(1, max(2, int(fs / 2 / f)), 2, dtype=float)
        return n, 8 * a / np.pi**2 * (-1.0) ** ((n - 1) / 2) / n**2
    return None


def continuous_errors(model: Tf, loop: LoopSettings, sc: Scenario,
                      stable: dict[str, bool], points: int = 4096
                      ) -> dict[str, TrackingMetrics]:
    """Periodic steady-state error of each stable continuous configuration (module doc).

    Parameters
    ----------
    model : Tf
        The plant's continuous model, with its delay (exact, no Pade).
    loop : LoopSettings
        Its continuous blocks and its rate (the triangle's harmonics are kept below the Nyquist
        frequency).
    sc : Scenario
        The scenario; only ``"sine"`` and ``"triangle"`` have continuous figures.
    stable : dict of str to bool
        Stability of each continuous configuration; an unstable or unlisted one is left out.
    points : int
        Samples of one period at which the steady-state error is evaluated.

    Returns
    -------
    dict of str to TrackingMetrics
        By configuration: max and RMS error (plant output units) and both in % of the span;
        empty for a step or cutting scenario.
    """
    harm = _harmonics(sc, loop.sample_rate_hz)
    if harm is None:
        return {}
    n, b = harm
    w = 2 * np.pi * sc.params["frequency_hz"] * n
    closed = closed_loops(loop.continuous, model.response(w), w)
    phase = 2 * np.pi * np.arange(points) / points
    out: dict[str, TrackingMetrics] = {}
    for name, t in closed.items():
        if not stable.get(name, False):
            continue
        coef = (1 - t) * b  # e(t) = Im sum coef_n e^{j n phase}
        e = np.imag(np.exp(1j * np.outer(phase, n)) @ coef)
        mx, rms = float(np.max(np.abs(e))), float(np.sqrt(np.mean(e**2)))
        out[name] = TrackingMetrics(max_abs_error_m=mx, rms_error_m=rms,
                                    max_abs_error_pct=100 * mx / sc.span,
                                    rms_error_pct=100 * rms / sc.span)
    return out


def iff_oversampling(c: Controller, fp: ForceLoopPlant, fs: float) -> int:
    """Inner-rate factor so the damping loop's fastest pole is below a tenth of the rate.

    The fastest of the damping loop's closed-loop poles and |K beta / (g_inf + beta)| (the
    pole of C_d2 with beta fed back around it), both rad/s, is held below a tenth of the
    inner rate: |p| <= 2 pi n fs / 10.

    Parameters
    ----------
    c : Controller
        An IFF controller (``c.iff`` set).
    fp : ForceLoopPlant
        The nominal position and force plants.
    fs : float
        Sample rate of the tracking loop, Hz.

    Returns
    -------
    int
        n >= 1: the damping loop runs at n ``fs``.
    """
    assert c.iff is not None
    fastest = float(np.max(np.abs(damping_loop_poles(fp, c.iff.gain, c.iff.beta))))
    fastest = max(fastest, abs(c.iff.gain * c.iff.beta / (c.iff.force_hf_gain + c.iff.beta)))
    return max(1, int(math.ceil(10 * fastest / (2 * np.pi * fs))))


def simulate_iff_loop(fp: ForceLoopPlant, samples: list[ForceLoopPlant], sc: Scenario,
                      c: Controller, hyst: BoucWen | None, sat: float | None,
                      opts: VerifyOptions, loop: LoopSettings) -> SimResult:
    """IFF + structured PI, sampled; sensor noise on the position measurement (seeded).

    The plants are discretised (ZOH) and the IFF controller (Tustin) at the inner rate
    n fs (:func:`iff_oversampling` of ``fp``); the tracking block of ``loop`` runs at fs with
    its computation delay.

    Parameters
    ----------
    fp : ForceLoopPlant
        The nominal plant, which sets the inner rate.
    samples : list of ForceLoopPlant
        The batch to simulate (``[fp]``, or the Monte-Carlo samples), all of one order.
    sc : Scenario
        The reference and the input disturbance.
    c : Controller
        The IFF controller (``c.iff``: its controller C_hat).
    hyst : BoucWen, optional
        Hysteresis on the actuator input; None for none.
    sat : float, optional
        Command limit, plant input units; None for none.
    opts : VerifyOptions
        ``noise_rms`` (plant output units, 0 = none) and ``seed``.
    loop : LoopSettings
        Rate, computation delay and the tracking block.

    Returns
    -------
    SimResult
        Time, reference and the batch's outputs and commands, (len(samples), n).
    """
    assert c.iff is not None
    fs = loop.sample_rate_hz
    n_over = iff_oversampling(c, fp, fs)
    inner = fs * n_over
    pos = stack_plants([c2d_ss(s.position, inner, "zoh") for s in samples])
    frc = stack_plants([c2d_ss(s.force, inner, "zoh") for s in samples])
    c_hat = discretize(Tf(c.iff.controller.num, c.iff.controller.den), inner, "tustin")
    fb = loop.blocks["feedback"]
    noise = (opts.noise_rms * np.random.default_rng(opts.seed).standard_normal(
        (len(samples), sc.t.size)) if opts.noise_rms > 0 else None)
    return simulate_iff(pos, frc, sc.r, sc.disturbance, tracking=(fb.num, fb.den),
                        iff=(c_hat.num, c_hat.den), hysteresis=hyst, saturation=sat,
                        noise=noise, oversample=n_over, sample_rate_hz=fs,
                        computation_delay_samples=loop.computation_delay_samples,
                        divergence_limit=DIVERGENCE_SPANS * sc.span)
