"""Excitation signals to plan an identification (chirp, random-phase multisine)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["chirp", "multisine"]


def chirp(f_start: float, f_stop: float, duration: float, fs: float, amplitude: float,
          *, tail_s: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Linear sweep from f_start to f_stop (the FTS paper's 10 Hz -> 5 kHz, 1 V).

    u(t) = amplitude sin(2 pi (f_start t + k t^2 / 2)), k = (f_stop - f_start) / duration,
    then ``tail_s`` of zeros: the record of a sweep needs a tail as long as the plant's
    delay and its modes' decay, or the response to the sweep's last part is cut off.

    Parameters
    ----------
    f_start, f_stop : float
        Start and stop frequencies, Hz.
    duration : float
        Length of the sweep, s.
    fs : float
        Sample rate, Hz.
    amplitude : float
        Peak value, in the plant's input units (e.g. V).
    tail_s : float
        Silence after the sweep, s (at least 0).

    Returns
    -------
    t : ndarray of float
        Sample times, s (round(duration fs) + round(tail_s fs) samples).
    u : ndarray of float
        The sweep.

    Raises
    ------
    InputError
        A non-finite or out-of-range argument (f_start not below f_stop, a non-positive
    duration, amplitude or sample rate).
    """
    _check(f_start, f_stop, duration, fs, amplitude)
    if not (isinstance(tail_s, int | float) and math.isfinite(tail_s) and 0 <= tail_s <= 1e3):
        raise InputError(f"expected a tail of 0 to 1000 s, found {tail_s!r}", where="${tail_s}")
    n = int(round(duration * fs))
    t = np.arange(n + int(round(tail_s * fs))) / fs
    k = (f_stop - f_start) / duration
    u = amplitude * np.sin(2 * np.pi * (f_start * t + 0.5 * k * t**2))
    u[n:] = 0.0
    return t, u


def multisine(f_start: float, f_stop: float, duration: float, fs: float, amplitude: float,
              *, periods: int = 1, seed: int = 0) -> tuple[NDArray[np.float64],
                                                           NDArray[np.float64], int]:
    """Random-phase multisine with a flat amplitude spectrum.

    Every DFT line from f_start to f_stop of a period of ``duration`` s carries the same
    amplitude and a phase drawn from ``np.random.default_rng(seed)``; the period is repeated
    ``periods`` times and scaled to peak ``amplitude``.

    Parameters
    ----------
    f_start, f_stop : float
        The excited band, Hz.
    duration : float
        Length of one period, s (the line spacing is 1/duration Hz).
    fs : float
        Sample rate, Hz.
    amplitude : float
        Peak value, in the plant's input units.
    periods : int
        Number of repetitions of the period.
    seed : int
        Seed of the random phases.

    Returns
    -------
    t : ndarray of float
        Sample times, s.
    u : ndarray of float
        The signal.
    period_samples : int
        Samples per period.

    Raises
    ------
    InputError
        A non-finite or out-of-range argument, or no DFT line between f_start and f_stop.
    """
    _check(f_start, f_stop, duration, fs, amplitude, periods, seed)
    n = int(round(duration * fs))
    lines = np.arange(n // 2 + 1)
    f = lines * fs / n
    sel = (f >= f_start) & (f <= f_stop) & (lines > 0)
    if not np.any(sel):
        raise InputError("no DFT line between the start and stop frequencies; lengthen "
                         "${duration}", where="${duration}")
    rng = np.random.default_rng(seed)
    spec = np.zeros(lines.size, complex)
    spec[sel] = np.exp(2j * np.pi * rng.uniform(size=int(sel.sum())))
    u = np.fft.irfft(spec, n)
    u *= amplitude / np.max(np.abs(u))
    u = np.tile(u, periods)
    return np.arange(u.size) / fs, u, n


MAX_SAMPLES = 100_000_000  # 800 MB of float64 per signal


def _finite(*values: float) -> bool:
    return all(isinstance(v, int | float) and math.isfinite(v) for v in values)


def _check(f_start: float, f_stop: float, duration: float, fs: float, amplitude: float,
           periods: int = 1, seed: int = 0) -> None:
    checks = [
        (_finite(fs) and 0 < fs <= 1e9, "fs", f"expected a sample rate in (0, 1e9] Hz, found "
         f"{fs}"),
        (_finite(f_stop) and f_stop > 0, "f_stop",
         f"expected a positive, finite stop frequency, found {f_stop} Hz"),
        (_finite(f_start) and 0 <= f_start < f_stop, "f_start",
         f"expected 0 <= start frequency < stop frequency, found {f_start} and {f_stop} Hz"),
        (_finite(duration) and duration > 0, "duration",
         f"expected a positive, finite duration, found {duration} s"),
        (_finite(amplitude) and amplitude > 0, "amplitude",
         f"expected a positive, finite amplitude, found {amplitude}"),
        (1 <= periods <= 100_000, "periods", f"expected 1 to 100000 periods, found {periods}"),
        (0 <= seed < 2**32, "seed", f"expected a seed in [0, 2^32), found {seed}"),
    ]
    for ok, name, message in checks:
        if not ok:
            raise InputError(message, where="${" + name + "}")
    if f_stop > fs / 2:
        raise InputError(f"the stop frequency {f_stop:g} Hz is above the Nyquist frequency "
                         f"{fs / 2:g} Hz", where="${f_stop}")
    n = duration * fs * periods
    if n > MAX_SAMPLES:
        raise InputError(f"the signal would have {n:.3g} samples; at most {MAX_SAMPLES:.0e} "
                         "are written", where="${duration}")
    if int(round(duration * fs)) < 16:
        raise InputError(f"expected at least 16 samples, found {int(round(duration * fs))}",
                         where="${duration}")

