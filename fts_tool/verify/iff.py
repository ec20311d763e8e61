"""Verification of an IFF design: the tracking loop around the damped plant (sampled, as it
runs, and continuous, as designed), the damping loop (analog, broken at the actuator input:
L_d = C_d2 (G_f + beta), C_d2 = K/((g_inf + beta) s), IFF paper Eq. 15), the actuator-gain
tolerance of beta, and the sampled IFF + structured PI simulation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..artefacts import ClosedLoopMetrics, Controller, LoopMetrics, Plant, TrackingMetrics
from ..errors import InputError
from ..lti import (
    ForceLoopPlant,
    Margins,
    PlantView,
    Tf,
    analyse_loop,
    damped_plant,
    damping_loop_poles,
    first_mode_damping,
)
from ..sim import BoucWen, SimResult
from ..systems import force_loop_plant
from .common import (
    VerifyOptions,
    analysis_grid,
    command_gain,
    hysteresis_for,
    loop_metrics,
    saturation_for,
)
from .feedback import checked, closed_record, sampled_loop
from .metrics import tracking_record
from .sampling import LoopSettings
from .timedomain import scenario, simulate_iff_loop

__all__ = ["IffAnalysis", "analyse_iff", "damping_loop_controller"]


@dataclass
class IffAnalysis:
    """Everything measured on an IFF design.

    Attributes
    ----------
    fp : ForceLoopPlant
        The plant's position and force transfer functions.
    omega : (n,) ndarray of float
        The sampled tracking loop's grid, rad/s.
    loop : (n,) ndarray of complex
        The sampled tracking loop C_t on the damped plant, on ``omega``.
    margins : Margins
        Its margins.
    loop_record, continuous_record : LoopMetrics
        Records of the sampled and of the continuous tracking loop.
    continuous_omega : (k,) ndarray of float
        The continuous loop's grid, rad/s.
    continuous_loop : (k,) ndarray of complex
        The continuous tracking loop on ``continuous_omega``.
    damping_record : LoopMetrics
        Margins of the analog damping loop C_d2 (G_f + beta), broken at the actuator input.
    closed : dict of str to (n,) ndarray of complex
        ``{"iff+pi": T}``, the sampled closed loop r -> y.
    closed_record : ClosedLoopMetrics
        Its bandwidth and peak; stable when the tracking and the damping loop are.
    damping : float
        Damping ratio of the damping loop's first mode.
    damping_loop_stable : bool
        Every closed-loop pole of the damping loop has Re < 0.
    min_actuator_gain : float
        Smallest fraction of the actuator's nominal incremental gain the damping loop
        tolerates (g G_f + beta keeps a positive DC and high-frequency gain).
    damped_dc_gain : float
        DC gain of the damped plant (1.0 when it has a pole at the origin).
    hysteresis : BoucWen or None
        The calibrated actuator hysteresis (None: none).
    saturation : float or None
        The command limit, plant input units (None: none).
    tracking : dict of str to TrackingMetrics
        Figures of each simulated scenario.
    traces : dict of str to SimResult
        The simulation of each scenario.
    spans : dict of str to float
        Reference span of each scenario, plant output units.
    warnings : list of str
        Messages for the report (hysteresis below the tolerated gain).
    input_half_span : float or None
        The actuator-input half-span the hysteresis was calibrated to, amplitude /
        :func:`~fts_tool.verify.common.command_gain` of the position channel, plant input
        units (None when the analysis was built without it).
    """

    fp: ForceLoopPlant
    omega: NDArray[np.float64]
    loop: NDArray[np.complex128]
    margins: Margins
    loop_record: LoopMetrics
    continuous_record: LoopMetrics
    continuous_omega: NDArray[np.float64]
    continuous_loop: NDArray[np.complex128]
    damping_record: LoopMetrics
    closed: dict[str, NDArray[np.complex128]]
    closed_record: ClosedLoopMetrics
    damping: float
    damping_loop_stable: bool
    min_actuator_gain: float
    damped_dc_gain: float
    hysteresis: BoucWen | None
    saturation: float | None
    tracking: dict[str, TrackingMetrics] = field(default_factory=dict)
    traces: dict[str, SimResult] = field(default_factory=dict)
    spans: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    input_half_span: float | None = None


def damping_loop_controller(c: Controller) -> Tf:
    """C_d2 = K/((g_inf + beta) s) of Eq. 15.

    Parameters
    ----------
    c : Controller
        An IFF controller (``c.iff`` set): its gain K, feedthrough beta and the force
        sensor's high-frequency gain g_inf (``force_hf_gain``).

    Returns
    -------
    Tf
        The integral damping controller K / ((g_inf + beta) s), continuous (analog).
    """
    assert c.iff is not None
    return Tf([c.iff.gain], [c.iff.force_hf_gain + c.iff.beta, 0.0])


def _damping_loop(c: Controller, fp: ForceLoopPlant) -> LoopMetrics:
    """Margins of the analog damping loop C_d2 (G_f + beta), broken at the actuator input."""
    assert c.iff is not None
    gfb = fp.force + c.iff.beta
    view = PlantView.of_model(gfb)
    res = checked(analyse_loop(damping_loop_controller(c), view,
                               analysis_grid([gfb, fp.position])), "damping loop")
    return loop_metrics(res.margins, res.stable, res.unstable_closed_loop_poles)


def _hysteresis_warning(c: Controller, hyst: BoucWen | None, g_min: float,
                        strength: float) -> list[str]:
    assert c.iff is not None
    if hyst is None or 1 - hyst.alpha >= g_min:
        return []
    return [f"the damping loop needs the actuator's incremental gain above {g_min:.3f} of "
            f"nominal (beta = {c.iff.beta:.4g}), but the {strength:.0%} Bouc-Wen "
            f"hysteresis lowers it to {1 - hyst.alpha:.3f} after reversals: expect loss of "
            "damping or instability; choose a smaller target damping (beta further from its "
            "limit) or linearise the actuator"]


def analyse_iff(plant: Plant, c: Controller, loop: LoopSettings, opts: VerifyOptions,
                band_pct: float) -> IffAnalysis:
    """Margins of C_t on the damped plant (sampled and continuous), the damping loop's margins
    and damping, and the sampled simulation.

    The damping loop is analog and checked continuous; the tracking controller C_t runs on
    the plant damped by it (:func:`fts_tool.lti.damped_plant`), sampled at the loop's rate
    with its computation delay. ``min_actuator_gain`` is the smallest fraction of the
    actuator's nominal incremental gain that keeps g G_f + beta of positive DC and
    high-frequency gain; a warning is added when the calibrated hysteresis lowers the gain
    below it. Every scenario of ``opts.scenarios`` is simulated (IFF + PI, sampled).

    Parameters
    ----------
    plant : Plant
        The plant with a force-sensor output (:func:`fts_tool.systems.force_loop_plant`).
    c : Controller
        An IFF controller with its discrete blocks.
    loop : LoopSettings
        The loop that runs (rate, computation delay, blocks); its hold delay must be 0.
    opts : VerifyOptions
        Options with the scenario resolved (:func:`~fts_tool.verify.common.scenario_options`):
        scenarios, hysteresis, saturation, noise, seed.
    band_pct : float
        Settling band of the step scenario, % of the step.

    Returns
    -------
    IffAnalysis
        Grids, loops, margins and records of the sampled and continuous tracking loops, the
        damping loop's record, the closed loop ``"iff+pi"`` and its record, first-mode damping,
        damping-loop stability, minimum actuator gain, DC gain of the damped plant, the
        hysteresis (and the input half-span it was calibrated to) and saturation used, and per
        scenario the tracking figures, trace and span.

    Raises
    ------
    InputError
        The controller has no discrete blocks, or the loop has a hold delay (> 0 s); also
        from :func:`~fts_tool.verify.feedback.checked` when a loop's stability cannot be
        decided.
    """
    assert c.iff is not None
    if c.discrete is None:
        raise InputError("the IFF controller has no discrete blocks", where="${controller}")
    if loop.hold_delay_s > 0:
        raise InputError(f"expected no hold delay for an IFF plant, whose models are "
                         f"delay-free, found {loop.hold_delay_s:g} s", where="${hold_delay_s}")
    fp = force_loop_plant(plant)
    damped = damped_plant(fp, c.iff.gain, c.iff.beta)
    ct = loop.continuous["feedback"]
    w = analysis_grid([damped, fp.force])
    cont = checked(analyse_loop(ct, PlantView.of_model(damped), w), "loop")
    sview = PlantView.of_model(damped, loop.sample_rate_hz, loop.computation_delay_samples)
    ws = sview.grid(w[0] / (2 * np.pi), 0.999 * loop.sample_rate_hz / 2, 4000, per_mode=1500)
    res, margins, rec = sampled_loop(loop.blocks["feedback"], sview, ws, loop,
                                     "sampled tracking loop")
    poles = damping_loop_poles(fp, c.iff.gain, c.iff.beta)
    damping_ok = bool(np.all(poles.real < 0))
    t = res.loop / (1 + res.loop)
    # beta multiplies the commanded v while F_s sees the actual expansion: if the actuator's
    # incremental gain g drops (hysteresis), g G_f + beta must keep a positive DC and HF gain
    g_min = max(-c.iff.beta / fp.force_dc_gain, -c.iff.beta / fp.force_hf_gain, 0.0)
    # hysteresis acts on the actuator input v; its half-span is the input the loop needs
    gain = command_gain(fp.position, opts)
    hyst = hysteresis_for(opts, gain)
    out = IffAnalysis(fp, ws, res.loop, margins, rec,
                      loop_metrics(cont.margins, cont.stable, cont.unstable_closed_loop_poles),
                      w, cont.loop, _damping_loop(c, fp), {"iff+pi": t},
                      closed_record(t, ws, res.stable and damping_ok),
                      first_mode_damping(poles), damping_ok, g_min,
                      damped.dc_gain() if damped.den[-1] else 1.0, hyst,
                      saturation_for(plant, opts))
    # recorded (it was None), as the feedback path records the half-span it calibrated to
    out.input_half_span = opts.reference_amplitude / gain
    out.warnings += _hysteresis_warning(c, hyst, g_min, opts.hysteresis)
    for sc_name in opts.scenarios:
        sc = scenario(sc_name, loop.sample_rate_hz, opts)
        sim = simulate_iff_loop(fp, [fp], sc, c, hyst, out.saturation, opts, loop)
        out.tracking[sc_name] = tracking_record(sim, sc, out.saturation, band_pct)
        out.traces[sc_name] = sim
        out.spans[sc_name] = sc.span
    return out
