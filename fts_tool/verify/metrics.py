"""Figures of a simulated scenario: errors, saturation, growth over periods, step response.

Periodic scenarios (sine, triangle, cutting) are measured after their first period, so the
start-up transient is skipped; their *growth* compares the largest error of the last period
with that of the period before it: 1 in a periodic steady state, below 1 while a transient
decays, above 1 while the error still grows (a loop that slowly loses stability, a limit
cycle building up). A step is measured on its transient (overshoot, 10-90 %
rise time, settling time to a band, steady-state error); its ``max_abs_error`` is taken over
the second half of the record. A diverged run (the simulation stopped it) has no figures.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts import TrackingMetrics
from ..artefacts.report import StepMetrics
from ..sim import Scenario, SimResult
from .common import finite

__all__ = ["error_figures", "tracking_record", "step_metrics", "error_growth",
           "GROWTH_FLOOR"]

Array = NDArray[np.float64]

# errors below this fraction of the span do not count as growth
GROWTH_FLOOR = 1e-3


def error_figures(res: SimResult, sc: Scenario) -> dict[str, Array]:
    """Per batch member: max and RMS error after the scenario's settling time, in units and %
    of span, and the peak command; NaN for a member that diverged.

    Parameters
    ----------
    res : SimResult
        A batch run: ``t`` (n,), ``y`` and ``u`` (b, n), error r - y.
    sc : Scenario
        Its scenario: the errors are taken for t >= ``sc.settle_s``; ``sc.span`` is the span
        of the % figures.

    Returns
    -------
    dict of str to (b,) ndarray of float
        ``"max_abs_error_m"`` and ``"rms_error_m"`` (plant output units, whatever the key's
        ``_m`` says), ``"max_abs_error_pct"`` and ``"rms_error_pct"`` (% of the span) and
        ``"u_peak"`` (max |u| over the whole record, plant input units).
    """
    keep = res.t >= sc.settle_s
    e = res.error[:, keep]
    with np.errstate(invalid="ignore"):
        mx = np.max(np.abs(e), axis=1)
        rms = np.sqrt(np.mean(e**2, axis=1))
        u_peak = np.max(np.abs(res.u), axis=1)
    bad = res.diverged
    mx[bad], rms[bad], u_peak[bad] = np.nan, np.nan, np.nan
    return {"max_abs_error_m": mx, "rms_error_m": rms, "max_abs_error_pct": 100 * mx / sc.span,
            "rms_error_pct": 100 * rms / sc.span, "u_peak": u_peak}


def _crossing_time(t: Array, y: Array, level: float) -> float | None:
    """First time y reaches ``level`` (linear between samples); None if never."""
    above = np.flatnonzero(y >= level)
    if above.size == 0:
        return None
    i = int(above[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))


def step_metrics(t: Array, y: Array, amplitude: float, band_pct: float) -> StepMetrics:
    """Overshoot, 10-90 % rise time, settling time to +/- ``band_pct`` % and steady-state error
    of the response ``y`` to a step of ``amplitude`` at t = 0 (any sign).

    A negative step is measured on -y. The crossing times are interpolated linearly between
    samples; the settling time is the first sample after the last one outside the band (the
    record's start when none is outside); the steady-state error is |amplitude - mean(y)| over
    the last tenth of the record.

    Parameters
    ----------
    t : (n,) ndarray of float
        Times, s.
    y : (n,) ndarray of float
        The response, plant output units.
    amplitude : float
        The step, plant output units (non-zero).
    band_pct : float
        Settling band, % of |amplitude|.

    Returns
    -------
    StepMetrics
        ``overshoot_pct`` (%, 0 without overshoot), ``rise_time_s`` (None when 10 % or 90 % is
        never reached), ``settling_time_s`` (None when the last sample is still outside the
        band), ``settling_band_pct`` and ``steady_state_error`` (output units).
    """
    sign = 1.0 if amplitude >= 0 else -1.0
    a = abs(amplitude)
    yn = sign * np.asarray(y, float)
    over = max(0.0, 100.0 * (float(np.max(yn)) - a) / a)
    t10, t90 = _crossing_time(t, yn, 0.1 * a), _crossing_time(t, yn, 0.9 * a)
    rise = None if t10 is None or t90 is None else t90 - t10
    outside = np.flatnonzero(np.abs(yn - a) > band_pct / 100.0 * a)
    if outside.size == 0:
        settle: float | None = float(t[0])
    elif outside[-1] >= yn.size - 1:
        settle = None
    else:
        settle = float(t[outside[-1] + 1])
    tail = yn[int(0.9 * yn.size):]
    return StepMetrics(overshoot_pct=finite(over), rise_time_s=finite(rise),
                       settling_time_s=finite(settle), settling_band_pct=band_pct,
                       steady_state_error=finite(abs(a - float(np.mean(tail)))))


def error_growth(res: SimResult, sc: Scenario, member: int = 0) -> float | None:
    """max |e| over the last period / over the period before it (floored at
    :data:`GROWTH_FLOOR` x span); None for a step or a record shorter than two measured
    periods.

    Parameters
    ----------
    res : SimResult
        The run (uniformly sampled ``t``).
    sc : Scenario
        Its periodic scenario: period 1 / ``sc.params["frequency_hz"]``, measured from
        ``sc.settle_s``.
    member : int
        Index of the batch member.

    Returns
    -------
    float or None
        The growth (1 in a periodic steady state, > 1 while the error grows); None for a step,
        when less than two periods lie after the settling time, or when a period has no sample.
    """
    if sc.name == "step":
        return None
    period = 1.0 / sc.params["frequency_hz"]
    t = res.t
    end = t[-1] + (t[1] - t[0])
    last = t >= end - period
    first = (t >= end - 2 * period) & ~last
    if end - sc.settle_s < 2 * period * (1 - 1e-9) or not np.any(first) or not np.any(last):
        return None
    e = np.abs(res.error[member])
    floor = GROWTH_FLOOR * sc.span
    return float(max(float(np.max(e[last])), floor) / max(float(np.max(e[first])), floor))


def tracking_record(res: SimResult, sc: Scenario, saturation: float | None,
                    band_pct: float, member: int = 0) -> TrackingMetrics:
    """The :class:`~fts_tool.artefacts.TrackingMetrics` of one batch member.

    Parameters
    ----------
    res : SimResult
        The run.
    sc : Scenario
        Its scenario.
    saturation : float, optional
        The command limit, plant input units; None: no saturated fraction is recorded.
    band_pct : float
        Settling band of a step, % of the step.
    member : int
        Index of the batch member.

    Returns
    -------
    TrackingMetrics
        The :func:`error_figures` of the member; unless it diverged (then only those, as None,
        and ``diverged=True``), also the fraction of samples with |u| at the limit, the
        :func:`error_growth` and, for a step, the :func:`step_metrics` (of the step
        ``sc.r[-1]``).
    """
    figs: dict[str, Any] = {k: finite(v[member]) for k, v in error_figures(res, sc).items()}
    if bool(res.diverged[member]):
        return TrackingMetrics(**figs, diverged=True)
    sat = None
    if saturation is not None:
        sat = float(np.mean(np.abs(res.u[member]) >= saturation * (1 - 1e-12)))
    step = (step_metrics(res.t, res.y[member], float(sc.r[-1]), band_pct)
            if sc.name == "step" else None)
    return TrackingMetrics(**figs, saturated_fraction=sat,
                           error_growth=finite(error_growth(res, sc, member)), step=step)
