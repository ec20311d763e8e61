"""Artefact records of a feedback design: each stage's loops, the design record, the
predicted closed-loop figures."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..artefacts import DesignStage, LoopCheck, Predicted, TrackingSine
from ..errors import InputError
from ..lti import DTf, LoopResult, Tf, bandwidth_hz, controller_as_run
from ..units import hz_to_rad_s
from .design import DesignPlant, Evaluation, Problem, Stage, evaluate

__all__ = ["loop_check", "stage_record", "predicted", "finite"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


def finite(x: float | None) -> float | None:
    """None for inf/nan (JSON has neither).

    Parameters
    ----------
    x : float or None
        A value.

    Returns
    -------
    float or None
        ``float(x)``, or None when ``x`` is None, infinite or NaN.
    """
    return None if x is None or not np.isfinite(x) else float(x)


def loop_check(label: str, r: LoopResult) -> LoopCheck:
    """One plant's loop as a record, in the convention of ``predicted`` and of the verify
    report (MATLAB ``allmargin``): the phase margin 180 deg + angle L at the crossover where
    |PM| is least, signed, with that crossover; the gain margin nearest 0 dB, with its phase
    crossover; the lowest crossover apart.

    Parameters
    ----------
    label : str
        The plant's name.
    r : LoopResult
        Its analysed loop (:func:`fts_tool.lti.analyse_loop`).

    Returns
    -------
    LoopCheck
        Gain margin (absolute and dB) with its phase-crossover frequency (Hz), phase margin
        (deg) with its crossover (Hz), the lowest crossover (Hz), peak sensitivity,
        closed-loop stability, whether the specs are met and the violations described;
        infinite or undefined figures are None.
    """
    m = r.margins
    return LoopCheck(plant=label, gain_margin=finite(m.gain_margin),
                     gain_margin_db=finite(m.gain_margin_db),
                     phase_margin_deg=finite(m.phase_margin_deg),
                     crossover_hz=finite(m.crossover_hz),
                     phase_margin_hz=finite(m.pm_frequency_hz),
                     phase_crossover_hz=finite(m.gm_frequency_hz),
                     peak_sensitivity=finite(m.peak_sensitivity), closed_loop_stable=r.stable,
                     meets_specs=r.meets_specs, violations=[v.describe() for v in r.violations])


def stage_record(problem: Problem, stage: Stage, method: Literal["lp", "refine"]
                 ) -> DesignStage:
    """The stage re-checked against the specs as given (no design back-off).

    Parameters
    ----------
    problem : Problem
        The design problem the stage was run on (its check grids may be extended by the
        re-check).
    stage : Stage
        The stage's result; its ``evaluation.rho`` is re-evaluated with ``strict=False``.
    method : {"lp", "refine"}
        Which stage it was, recorded as is.

    Returns
    -------
    DesignStage
        The method, the integral gain and every parameter (unscaled), one
        :func:`loop_check` per plant, and the stage's iterations, grid refinements and solve
        time (s).
    """
    ev = evaluate(problem, stage.evaluation.rho, strict=False)
    return DesignStage(
        method=method,
        integral_gain=float(ev.rho[problem.structure.integral_index]),
        parameters=[float(v) for v in ev.rho],
        loops=[loop_check(dp.label, r) for dp, r in zip(problem.plants, ev.results,
                                                       strict=True)],
        iterations=stage.iterations, grid_refinements=stage.grid_refinements,
        solve_time_s=stage.solve_time_s)


def _closed(c: Tf | DTf, dp: DesignPlant) -> Callable[[Array], CArray] | CArray:
    if dp.view.use_frf:
        loop = c.response(dp.check) * dp.check_values
        return np.asarray(loop / (1 + loop), dtype=complex)

    def t(w: Array) -> CArray:
        loop = c.response(w) * dp.view.response(w)
        return np.asarray(loop / (1 + loop), dtype=complex)

    return t


def predicted(problem: Problem, ev: Evaluation, ff: Tf | None, sine: TrackingSine,
              prewarp_hz: float | None = None) -> Predicted:
    """Margins, bandwidths and the steady-state sine error of the nominal (first) plant's
    loop, as it runs (sampled when designed sampled). With the feedforward F_c = Q_c/P_m,
    r -> y is (L + F P)/(1 + L) with the plant as the loop sees it (its delay and hold
    included, which F_c does not invert), F as it runs (discretised at ``prewarp_hz``).

    Parameters
    ----------
    problem : Problem
        The design problem; only its first (nominal) plant is used.
    ev : Evaluation
        The design's evaluation; its first result's margins are reported.
    ff : Tf, optional
        The continuous feedforward F_c; None: no feedforward figures.
    sine : TrackingSine
        The tracking sine (frequency, Hz, and amplitude, plant output units) whose
        steady-state error is predicted.
    prewarp_hz : float, optional
        The pre-warp frequency (Hz) at which F_c is discretised for a sampled loop.

    Returns
    -------
    Predicted
        Margins (gain, dB, phase, deg, with their frequencies, Hz), delay margin (s),
        closed-loop bandwidths with and without feedforward (Hz), peak sensitivity,
        stability, and the sine's error amplitudes |A/(1 + L)| and, with feedforward,
        |A (1 - F P)/(1 + L)| (None when the sine is at or above the Nyquist frequency of a
        sampled loop or outside a measured FRF's band); non-finite figures are None.
    """
    dp, r = problem.plants[0], ev.results[0]
    c = problem.controller(ev.rho, dp.view)
    m = r.margins
    bw = bandwidth_hz(_closed(c, dp), dp.check)
    bw_ff = None
    f_run = (controller_as_run(ff, dp.view, problem.discretization, prewarp_hz)
             if ff is not None else None)
    if f_run is not None:
        loop = c.response(dp.check) * dp.check_values
        fp = f_run.response(dp.check) * dp.check_values
        bw_ff = finite(bandwidth_hz((loop + fp) / (1 + loop), dp.check))
    tracking = None
    w_tr = np.array([hz_to_rad_s(sine.frequency_hz)])
    if dp.view.sampled and w_tr[0] >= dp.view.nyquist_rad_s:
        l_tr = None  # a sine at or above the Nyquist frequency is not tracked by this loop
    else:
        try:
            p_tr = complex(dp.view.response(w_tr)[0])
            l_tr = complex(c.response(w_tr)[0]) * p_tr
        except InputError:  # an FRF that does not reach the tracking frequency
            l_tr = None
    if l_tr is not None:
        err_ff = None
        if f_run is not None:
            err_ff = float(abs((1 - complex(f_run.response(w_tr)[0]) * p_tr) / (1 + l_tr)))
            err_ff *= sine.amplitude
        tracking = TrackingSine(frequency_hz=sine.frequency_hz, amplitude=sine.amplitude,
                                pid_error_amplitude=float(abs(1 / (1 + l_tr)) * sine.amplitude),
                                pid_ff_error_amplitude=err_ff)
    return Predicted(
        gain_margin=finite(m.gain_margin), gain_margin_db=finite(m.gain_margin_db),
        phase_margin_deg=finite(m.phase_margin_deg), crossover_hz=finite(m.crossover_hz),
        phase_margin_hz=finite(m.pm_frequency_hz), phase_crossover_hz=finite(m.gm_frequency_hz),
        delay_margin_s=finite(m.delay_margin_s), bandwidth_hz=finite(bw),
        bandwidth_with_ff_hz=bw_ff, peak_sensitivity=finite(m.peak_sensitivity),
        closed_loop_stable=r.stable, tracking_sine=tracking)
