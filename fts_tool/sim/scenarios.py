"""Reference and disturbance profiles for the time-domain simulations."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["SCENARIOS", "Scenario", "make_scenario"]

SCENARIOS = ("sine", "triangle", "step", "cutting")
MAX_SIM_SAMPLES = 2_000_000


@dataclass(frozen=True)
class Scenario:
    """A reference (and disturbance) profile with the window its metrics use."""

    name: str
    t: NDArray[np.float64]
    r: NDArray[np.float64]
    disturbance: NDArray[np.float64]  # at the plant input, input units
    settle_s: float  # metrics are taken for t >= settle_s
    span: float  # reference span for % figures (output units)
    params: dict[str, float]


def make_scenario(name: str, *, sample_rate_hz: float, frequency_hz: float, amplitude: float,
                  duration_s: float | None, disturbance_amplitude: float = 0.0,
                  seed: int = 0) -> Scenario:
    """Build a reference scenario for the simulated tracking.

    - ``sine`` (FTS paper Fig. 7: 100 Hz, 5 um), ``triangle`` (IFF paper Fig. 14): metrics after
      the first period.
    - ``step``: a step of ``amplitude`` at t = 0; metrics over the second half.
    - ``cutting``: the micro-grid surface of Sec. V, z = A_s (cos 2 pi f_s x + sin 2 pi f_s y)
      with A_s = amplitude/4 (1.25 um for 5 um), spatial period 250 um, along a circle of radius
      2 mm at 15 rpm, sped up to ``frequency_hz`` per spatial period so the record stays
      short, plus an input-equivalent cutting disturbance: a force proportional to the depth of
      cut (``disturbance_amplitude`` at full depth; 0, the signature's default, stands for
      0.5 input units, 0.5 V being the order of the paper's DOB output, Fig. 10c) with 10 %
      seeded broadband noise.

    Parameters
    ----------
    name : {"sine", "triangle", "step", "cutting"}
        The scenario (``SCENARIOS``).
    sample_rate_hz : float
        The loop's sample rate, Hz.
    frequency_hz : float
        The reference frequency, Hz (below Nyquist except for ``step``).
    amplitude : float
        Peak reference, in the plant's output units (m).
    duration_s : float or None
        Simulated time, s; None: five periods, at least 20 ms.
    disturbance_amplitude : float
        The cutting disturbance at full depth, in the plant's input units; 0 (the default)
        means 0.5 (a cutting scenario always has a disturbance; the scenario's
        ``params["disturbance_amplitude"]`` records the one used).
    seed : int
        Seed of the cutting disturbance's noise.

    Returns
    -------
    Scenario
        Time, reference, input disturbance, the settling time before metrics and the span.

    Raises
    ------
    InputError
        An unknown name, a non-positive or non-finite frequency, amplitude or sample rate, a
        frequency at or above Nyquist, or fewer than 20 or too many samples.
    """
    if name not in SCENARIOS:
        raise InputError(f"unknown scenario {name!r}; expected one of: {', '.join(SCENARIOS)}",
                         where="${scenario}")
    if not (math.isfinite(frequency_hz) and frequency_hz > 0):
        raise InputError(f"expected a positive, finite frequency, found {frequency_hz} Hz",
                         where="${frequency_hz}")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise InputError(f"expected a positive, finite amplitude, found {amplitude}",
                         where="${amplitude}")
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise InputError(f"expected a positive sample rate, found {sample_rate_hz} Hz",
                         where="${controller}: discrete.sample_rate_hz")
    if name != "step" and frequency_hz >= sample_rate_hz / 2:
        raise InputError(f"the scenario frequency {frequency_hz:g} Hz is not below the Nyquist "
                         f"frequency {sample_rate_hz / 2:g} Hz of the loop sampled at "
                         f"{sample_rate_hz:g} Hz", where="${frequency_hz} / ${controller}: "
                         "discrete.sample_rate_hz")
    period = 1.0 / frequency_hz
    duration = duration_s if duration_s is not None else max(5 * period, 0.02)
    n = int(round(duration * sample_rate_hz))
    if n < 20:
        raise InputError(f"{duration:g} s at {sample_rate_hz:g} Hz is {n} samples; at least 20 "
                         "are simulated", where="${duration_s}" if duration_s is not None
                         else "${controller}: discrete.sample_rate_hz")
    if n > MAX_SIM_SAMPLES:
        raise InputError(f"{duration:g} s at {sample_rate_hz:g} Hz is {n} samples; at most "
                         f"{MAX_SIM_SAMPLES} are simulated", where="${duration_s}")
    t = np.arange(int(round(duration * sample_rate_hz))) / sample_rate_hz
    d = np.zeros_like(t)
    params = {"frequency_hz": frequency_hz, "amplitude": amplitude, "duration_s": duration}
    if name == "sine":
        r = amplitude * np.sin(2 * np.pi * frequency_hz * t)
        settle, span = period, 2 * amplitude
    elif name == "triangle":
        phase = (frequency_hz * t + 0.25) % 1.0
        r = amplitude * (4 * np.abs(phase - 0.5) - 1) * -1
        settle, span = period, 2 * amplitude
    elif name == "step":
        r = np.full_like(t, amplitude)
        settle, span = duration / 2, amplitude
    else:
        a_s, radius, period_m = amplitude / 4, 2e-3, 250e-6
        # angular speed so one spatial period passes in 1/frequency_hz seconds
        omega = period_m * frequency_hz / radius
        x, y = radius * np.cos(omega * t), radius * np.sin(omega * t)
        fs = 1 / period_m
        r = a_s * (np.cos(2 * np.pi * fs * x) + np.sin(2 * np.pi * fs * y))
        depth = (r - r.min()) / max(np.ptp(r), 1e-30)
        rng = np.random.default_rng(seed)
        amp = disturbance_amplitude or 0.5
        d = -amp * depth * (1 + 0.1 * rng.standard_normal(t.size))
        settle, span = min(period, duration / 4), float(np.ptp(r))
        params.update({"surface_amplitude": a_s, "radius_m": radius, "spatial_period_m": period_m,
                       "disturbance_amplitude": amp})
    return Scenario(name, t, r, d, settle, span, params)
