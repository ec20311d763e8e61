"""Monte-Carlo robustness: one engine for every strategy.

A strategy supplies the sampled plants the controller sees (the fts3 plant with varied f0,
zeta, gain and tau for PID; the damped IFF plant with varied payload mass and stiffness for
IFF); the engine computes each sample's margins, bandwidth and closed-loop stability on its
own refined grid, and the strategy's batch simulation gives the tracking errors of all samples
in one vectorised run.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from ..artefacts import (
    Controller,
    Fts3Params,
    MonteCarloMetrics,
    MonteCarloTracking,
    PhysicalParams,
    Plant,
    fts3_coefficients,
)
from ..errors import InputError
from ..lti import (
    DTf,
    ForceLoopPlant,
    InputLoop,
    PlantView,
    Tf,
    analyse_loop,
    bandwidth_hz,
    damped_plant,
    damping_loop_poles,
    first_mode_damping,
    input_loop_controller,
    single_dof_plant,
)
from ..lti.sampled import ZohPlant
from ..progress import chunks
from ..systems import force_loop_plant, plant_model, single_dof
from .common import VerifyOptions, command_gain, hysteresis_for, saturation_for, spread
from .metrics import error_figures
from .sampling import LoopSettings
from .timedomain import configurations, exact_plants, run_pid_batch, scenario, simulate_iff_loop

__all__ = ["monte_carlo_feedback", "monte_carlo_iff"]

T = TypeVar("T")
P = TypeVar("P")


@dataclass(frozen=True)
class _Figures:
    gain_margin: float
    phase_margin_deg: float
    bandwidth_hz: float
    stable: bool
    zoh: ZohPlant | None = None


def _figures(c: DTf, p: Tf, loop: LoopSettings, full: DTf | InputLoop | None) -> _Figures:
    """Margins, bandwidth and stability of the sampled loop C_d z^-m P_d for one sample, on the
    sample's own grid; stable = the full configuration's loop is (``full``, else C_d's)."""
    view = PlantView.of_model(p, loop.sample_rate_hz, loop.computation_delay_samples,
                              hold_delay_s=loop.hold_delay_s)
    poles = [abs(r) for r in p.poles if abs(r) > 0]
    lo = (min(poles) if poles else 2 * np.pi) / (2 * np.pi) / 1e4
    w = view.grid(lo, loop.sample_rate_hz / 2, 2000, per_mode=600)
    res = analyse_loop(c, view, w)
    m = res.margins  # with the Nyquist-frequency edge
    stable = res.stable if full is None else analyse_loop(full, view, w).stable
    return _Figures(m.gain_margin, m.phase_margin_deg,
                    bandwidth_hz(res.loop / (1 + res.loop), w), bool(stable and res.stable),
                    view.zoh)


def _feedback_task(samples: list[Tf], payload: tuple[DTf, LoopSettings, DTf | InputLoop | None]
                   ) -> list[_Figures]:
    """The figures of a batch of fts3 samples (a task of the pool)."""
    c, loop, full = payload
    return [_figures(c, p, loop, full) for p in samples]


def _iff_task(pairs: list[tuple[Tf, ForceLoopPlant]],
              payload: tuple[DTf, LoopSettings, float, float]) -> list[_Figures]:
    """The figures of a batch of IFF samples (a task): a sample is stable when its damping
    loop (analog) and its sampled tracking loop are."""
    c, nominal, gain, beta = payload
    out = []
    for damped, fp in pairs:
        f = _figures(c, damped, nominal, None)
        out.append(dataclasses.replace(f, stable=f.stable and bool(np.all(
            damping_loop_poles(fp, gain, beta).real < 0))))
    return out


def _each(items: Sequence[T], task: Callable[[list[T], P], list[_Figures]], payload: P,
          opts: VerifyOptions, workers: int | str) -> list[_Figures]:
    """``task`` on batches of the samples, by ``workers``, reassembled in order, reporting
    progress; the last of ``n + 1`` steps is the batch simulation (:func:`_engine`).

    The samples are drawn before, and each one's figures are computed on their own, so the
    batches (one sample each in this process, about eight per worker elsewhere) change
    nothing but the progress steps."""
    from .._pool import open_pool

    n = len(items)
    out: list[_Figures] = []
    pool = open_pool(workers, payload)
    try:
        size = 1 if pool.slots == 1 else max(1, math.ceil(n / (8 * pool.slots)))
        batches = [list(items[sl]) for sl in chunks(n, size)]
        for figs in pool.imap(task, batches):
            out.extend(figs)
            if opts.progress is not None:
                opts.progress("Monte-Carlo", len(out), n + 1)
    finally:
        pool.close()
    return out


def _engine(figs: list[_Figures], simulate: Callable[[], tuple[str, NDArray[np.float64]]],
            opts: VerifyOptions, variations: dict[str, float | list[float]],
            warnings: list[str], damping: list[float] | None = None) -> MonteCarloMetrics:
    plants = figs
    stable = np.array([f.stable for f in figs])
    if opts.progress is not None:
        opts.progress("Monte-Carlo: simulating every sample", len(figs), len(figs) + 1)
    scenario_name, errors = simulate()
    if opts.progress is not None:
        opts.progress("Monte-Carlo: done", len(figs) + 1, len(figs) + 1)
    err = np.where(stable & np.isfinite(errors), errors, np.inf)
    if not np.all(stable):
        warnings.append(f"{int(np.sum(~stable))} of {len(plants)} Monte-Carlo samples are "
                        "unstable")
    return MonteCarloMetrics(
        samples=len(plants), seed=opts.seed, variations=variations,
        stable_fraction=float(np.mean(stable)),
        gain_margin=spread([f.gain_margin for f in figs], "min_abs_log"),
        phase_margin_deg=spread([f.phase_margin_deg for f in figs], "min_abs"),
        bandwidth_hz=spread([f.bandwidth_hz for f in figs], "min"),
        damping=spread(damping, "min") if damping is not None else None,
        tracking=MonteCarloTracking(scenario=scenario_name, max_abs_error_m=spread(err, "max")))


def _fts3_samples(plant: Plant, opts: VerifyOptions) -> list[Tf]:
    if plant.model is None or plant.model.params is None:
        raise InputError("Monte-Carlo varies f0, zeta, gain and tau: it needs a plant with "
                         "model.structure 'fts3' (or 'physical' for IFF)",
                         where="${monte_carlo}")
    p, var, delay = plant.model.params, opts.variations, plant.model.delay_s
    rng = np.random.default_rng(opts.seed)
    out = []
    for _ in range(opts.monte_carlo):
        q = Fts3Params(gain=p.gain * (1 + var["gain"] * rng.uniform(-1, 1)),
                       f0_hz=p.f0_hz * (1 + var["f0_hz"] * rng.uniform(-1, 1)),
                       zeta=p.zeta * (1 + var["zeta"] * rng.uniform(-1, 1)),
                       tau_s=p.tau_s * (1 + var["tau_s"] * rng.uniform(-1, 1)))
        num, den = fts3_coefficients(q)
        out.append(Tf(num, den, delay))
    return out


def monte_carlo_feedback(plant: Plant, c: Controller, loop: LoopSettings, opts: VerifyOptions,
                         warnings: list[str], *, workers: int | str = 1) -> MonteCarloMetrics:
    """Monte-Carlo of a feedback controller (PID, with its DOB and feedforward) on fts3
    plants whose parameters are varied uniformly.

    Each sample's margins and bandwidth are those of the sampled feedback loop; it is
    stable when the full configuration is (with the DOB: its loop at the plant input); the
    full configuration is simulated on all the samples in one vectorised run. Every sample
    is drawn here from ``default_rng(opts.seed)``; the per-sample analysis is done by
    ``workers`` and reassembled in order, and the batch simulation stays here, so the
    result does not depend on ``workers``.

    Parameters
    ----------
    plant : Plant
        The nominal plant; its model must be an ``fts3`` one (``model.params``).
    c : Controller
        The controller verified (its blocks are in ``loop``).
    loop : LoopSettings
        The sampled loop: rate, delays and the controller's discrete blocks.
    opts : VerifyOptions
        ``monte_carlo`` samples, ``seed``, ``variations`` (relative half-ranges of f0_hz,
        zeta, gain, tau_s), the first of ``scenarios`` simulated, and ``progress``.
    warnings : list of str
        Appended to: how many samples are unstable, if any.
    workers : int or str
        1 (this process), 2 to 64 local processes, or a Dask scheduler address
        ``tcp://host:port`` that analyse the samples.

    Returns
    -------
    MonteCarloMetrics
        The stable fraction, the spreads of the margins and bandwidths, and the worst
        simulated tracking error.

    Raises
    ------
    InputError
        The plant has no fts3 parameters, ``workers`` is invalid, or its Dask scheduler
        cannot be used.
    """
    samples = _fts3_samples(plant, opts)
    b = loop.blocks
    full = (input_loop_controller(b["feedback"], b["dob_q"], b["dob_q_inverse_plant"])
            if "dob_q" in b else None)
    figs = _each(samples, _feedback_task, (b["feedback"], loop, full), opts, workers)

    def simulate() -> tuple[str, NDArray[np.float64]]:
        sc = scenario(opts.scenarios[0], loop.sample_rate_hz, opts)
        dplant = exact_plants([f.zoh for f in figs if f.zoh is not None], loop)
        hyst = hysteresis_for(opts, command_gain(plant_model(plant), opts))
        extra = list(configurations(loop).values())[-1]
        res = run_pid_batch(dplant, sc, loop, extra, hyst, saturation_for(plant, opts), None)
        return sc.name, error_figures(res, sc)["max_abs_error_m"]

    variations: dict[str, float | list[float]] = {
        k: float(v) for k, v in opts.variations.items() if k in ("f0_hz", "zeta", "gain", "tau_s")}
    return _engine(figs, simulate, opts, variations, warnings)


def monte_carlo_iff(plant: Plant, c: Controller, loop: LoopSettings, opts: VerifyOptions,
                    warnings: list[str], *, workers: int | str = 1) -> MonteCarloMetrics:
    """Monte-Carlo of an IFF controller: payload mass (Table 3 range) and flexure stiffness
    varied; IFF + PI simulated on every sample.

    Every sample is drawn here from ``default_rng(opts.seed)``; each one's margins,
    bandwidth and damping-loop stability are computed by ``workers`` and reassembled in
    order, and the batch simulation stays here, so the result does not depend on
    ``workers``.

    Parameters
    ----------
    plant : Plant
        The nominal plant, with ``physical`` parameters.
    c : Controller
        The IFF controller (``iff`` and ``discrete`` records).
    loop : LoopSettings
        The sampled loop: rate, delays and the controller's discrete blocks.
    opts : VerifyOptions
        ``monte_carlo`` samples, ``seed``, ``variations`` (``mass_kg`` range and
        ``stiffness`` half-range), the first of ``scenarios`` simulated, and ``progress``.
    warnings : list of str
        Appended to: how many samples are unstable, if any.
    workers : int or str
        1 (this process), 2 to 64 local processes, or a Dask scheduler address
        ``tcp://host:port`` that analyse the samples.

    Returns
    -------
    MonteCarloMetrics
        The stable fraction, the spreads of the margins, bandwidths and damping, and the
        worst simulated tracking error.

    Raises
    ------
    InputError
        The plant has no physical parameters, ``workers`` is invalid, or its Dask scheduler
        cannot be used.
    """
    assert c.iff is not None and c.discrete is not None
    if plant.physical is None:
        raise InputError("Monte-Carlo on an IFF design needs 'physical' parameters",
                         where="${monte_carlo}")
    ph = plant.physical
    rng = np.random.default_rng(opts.seed)
    lo, hi = opts.variations["mass_kg"]
    ks = opts.variations["stiffness"]
    fps: list[ForceLoopPlant] = []
    for _ in range(opts.monte_carlo):
        fps.append(single_dof_plant(single_dof(PhysicalParams(
            mass_kg=ph.mass_kg * rng.uniform(lo, hi),
            flexure_stiffness_n_per_m=ph.flexure_stiffness_n_per_m * (1 + ks * rng.uniform(-1, 1)),
            actuator_stiffness_n_per_m=ph.actuator_stiffness_n_per_m,
            damping_n_s_per_m=ph.damping_n_s_per_m))))
    iff = c.iff
    damped = [damped_plant(fp, iff.gain, iff.beta) for fp in fps]
    zetas = [first_mode_damping(damping_loop_poles(fp, iff.gain, iff.beta)) for fp in fps]
    nominal = LoopSettings(loop.sample_rate_hz, loop.computation_delay_samples, 0.0,
                           loop.blocks, loop.continuous)
    figs = _each(list(zip(damped, fps, strict=True)), _iff_task,
                 (loop.blocks["feedback"], nominal, iff.gain, iff.beta), opts, workers)

    def simulate() -> tuple[str, NDArray[np.float64]]:
        sc = scenario(opts.scenarios[0], loop.sample_rate_hz, opts)
        hyst = hysteresis_for(opts, command_gain(force_loop_plant(plant).position, opts))
        res = simulate_iff_loop(fps[0], fps, sc, c, hyst, saturation_for(plant, opts), opts,
                                loop)
        return sc.name, error_figures(res, sc)["max_abs_error_m"]

    return _engine(figs, simulate, opts,
                   {"mass_kg": [float(lo), float(hi)], "stiffness": float(ks)}, warnings,
                   damping=zetas)
