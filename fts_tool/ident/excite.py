"""Excitation signals and simulated measurements, to plan and test an identification."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..artefacts.models import Plant
from ..errors import InputError

__all__ = ["chirp", "multisine", "simulate_measurement"]


def chirp(f_start: float, f_stop: float, duration: float, fs: float, amplitude: float
          ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Linear sweep from f_start to f_stop (the FTS paper's 10 Hz -> 5 kHz, 1 V)."""
    _check(f_start, f_stop, duration, fs, amplitude)
    t = np.arange(int(round(duration * fs))) / fs
    k = (f_stop - f_start) / duration
    return t, amplitude * np.sin(2 * np.pi * (f_start * t + 0.5 * k * t**2))


def multisine(f_start: float, f_stop: float, duration: float, fs: float, amplitude: float,
              *, periods: int = 1, seed: int = 0) -> tuple[NDArray[np.float64],
                                                           NDArray[np.float64], int]:
    """Random-phase multisine, flat amplitude spectrum on every line from f_start to f_stop of
    a period of ``duration`` s, repeated ``periods`` times; scaled to peak ``amplitude``.
    Returns (t, u, period_samples)."""
    _check(f_start, f_stop, duration, fs, amplitude)
    n = int(round(duration * fs))
    lines = np.arange(n // 2 + 1)
    f = lines * fs / n
    sel = (f >= f_start) & (f <= f_stop) & (lines > 0)
    if not np.any(sel):
        raise InputError("no DFT line between f-start and f-stop; lengthen --duration",
                         where="--duration")
    rng = np.random.default_rng(seed)
    spec = np.zeros(lines.size, complex)
    spec[sel] = np.exp(2j * np.pi * rng.uniform(size=int(sel.sum())))
    u = np.fft.irfft(spec, n)
    u *= amplitude / np.max(np.abs(u))
    u = np.tile(u, periods)
    return np.arange(u.size) / fs, u, n


def _check(f_start: float, f_stop: float, duration: float, fs: float, amplitude: float) -> None:
    if not (0 <= f_start < f_stop):
        raise InputError(f"expected 0 <= f-start < f-stop, found {f_start} and {f_stop} Hz",
                         where="--f-start/--f-stop")
    if f_stop > fs / 2:
        raise InputError(f"f-stop {f_stop:g} Hz is above the Nyquist frequency {fs / 2:g} Hz",
                         where="--f-stop")
    if not duration > 0 or not amplitude > 0:
        raise InputError("expected a positive duration and amplitude", where="--duration")


def simulate_measurement(plant: Plant, u: NDArray[np.float64], fs: float, *,
                         noise: float = 0.0, noise_relative: bool = False,
                         hysteresis: float = 0.0, seed: int = 0
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Output (and force, if the plant has a ``force_model``) for input samples ``u`` held by
    a zero-order hold, as a DAQ does (which delays the response by about half a sample).

    ``noise`` is the output noise RMS in output units, or a fraction of the output RMS when
    ``noise_relative``; ``hysteresis`` a Bouc-Wen strength on the input (see
    :mod:`fts_tool.verify.hysteresis`), calibrated to the input's half-span.
    """
    from ..verify.hysteresis import calibrate_bouc_wen
    from ..verify.simulate import discretize_plant

    if plant.model is None:
        raise InputError("the plant has no 'model' to simulate", where="plant")
    v = np.asarray(u, float)
    if hysteresis > 0:
        bw = calibrate_bouc_wen(hysteresis, float(np.max(np.abs(v))))
        v = v - bw.run(v)
    d = int(round(plant.model.delay_s * fs))
    if d:
        v = np.concatenate([np.zeros(d), v[:-d]])

    def run(num: list[float], den: list[float]) -> NDArray[np.float64]:
        from scipy.signal import lfilter

        dp = discretize_plant([(np.asarray(num), np.asarray(den))], fs)
        # ZOH state-space -> exact difference equation via scipy's lfilter on the z-domain TF
        from scipy.signal import ss2tf

        b, a = ss2tf(dp.A[0], dp.B[0][:, None], dp.C[0][None, :], np.array([[dp.D[0]]]))
        return lfilter(b[0], a, v)

    y = run(plant.model.num, plant.model.den)
    rng = np.random.default_rng(seed)
    if noise > 0:
        sigma = noise * np.sqrt(np.mean(y**2)) if noise_relative else noise
        y = y + sigma * rng.standard_normal(y.size)
    force = None
    if plant.force_model is not None:
        force = run(plant.force_model.num, plant.force_model.den)
    return y, force
