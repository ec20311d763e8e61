"""Simulated measurements of a plant (to plan and test an identification) and the
nonlinearity check of an identified model against the measured record."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..artefacts import Plant
from ..errors import FtsError, InputError
from ..lti import Tf, discretize
from ..sim import calibrate_bouc_wen
from ..systems import model_tf, plant_model

__all__ = ["simulate_measurement", "simulate_plant_measurement", "nonlinear_distortion_db",
           "zoh_response_exact", "NONLINEARITY_SAMPLES", "DISTORTION_EXCESS_DB",
           "DISTORTION_LEVEL_DB"]

NONLINEARITY_SAMPLES = 1 << 22
DISTORTION_EXCESS_DB = 10.0  # distortion this far above the noise is evidence
DISTORTION_LEVEL_DB = -60.0  # and only worth a warning at this level of the output


def _zoh_filter(model: Tf, v: NDArray[np.float64], fs: float) -> NDArray[np.float64]:
    """Exact ZOH response of the rational part of ``model`` to the samples ``v``."""
    from scipy.signal import lfilter

    d = discretize(model.without_delay(), fs, "zoh")
    return np.asarray(lfilter(d.num, d.den, v), dtype=float)


def simulate_measurement(model: Tf, u: NDArray[np.float64], fs: float, *,
                         force_model: Tf | None = None, noise: float = 0.0,
                         noise_relative: bool = False, hysteresis: float = 0.0, seed: int = 0
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Output (and force, with ``force_model``) for input samples ``u`` held by a zero-order
    hold, as a DAQ does (which delays the response by about half a sample).

    Parameters
    ----------
    model : Tf
        The plant, with its delay (applied in whole samples).
        Its delay is rounded to the nearest whole number of samples; the plant must be stable
        (no pole in the right half-plane; poles at the origin are allowed).
    u : (n,) ndarray
        Input samples, plant input units.
    fs : float, Hz
        Sample rate (the hold's rate).
    force_model : Tf, optional
        The collocated force channel; its response is computed from the same held, delayed
        (and hysteretic) input, so ``model``'s delay applies and ``force_model``'s own delay is
        not used. No noise is added to it. None: no force output.
    noise : float
        Output noise RMS in output units, or a fraction of the output RMS when
        ``noise_relative``.
        White Gaussian noise, added to the output only.
    noise_relative : bool
        Whether ``noise`` is a fraction of the noise-free output's RMS.
    hysteresis : float
        Bouc-Wen strength on the input (:mod:`fts_tool.sim.hysteresis`), calibrated to the
        input's half-span.
        In [0, 0.5); 0 (default) is a linear plant.
    seed : int
        Seed of the noise generator (``numpy.random.default_rng``), in [0, 2**32).

    Returns
    -------
    y : (n,) ndarray
        Simulated output samples, plant output units.
    force : (n,) ndarray or None
        Simulated force samples (units of ``force_model``'s output), None without
        ``force_model``.

    Raises
    ------
    InputError
        ``noise`` negative or not finite; ``hysteresis`` outside [0, 0.5); ``seed`` outside
        [0, 2**32); the delay is not shorter than the record; the plant is unstable; the
        simulated output overflows.
    """
    if not (math.isfinite(noise) and noise >= 0):
        raise InputError(f"expected a non-negative, finite noise level, found {noise}",
                         where="${noise}")
    if not (math.isfinite(hysteresis) and 0 <= hysteresis < 0.5):
        raise InputError(f"expected a hysteresis strength in [0, 0.5), found {hysteresis}",
                         where="${hysteresis}")
    if not 0 <= seed < 2**32:
        raise InputError(f"expected a seed in [0, 2^32), found {seed}", where="${seed}")
    v = np.asarray(u, float)
    if hysteresis > 0:
        bw = calibrate_bouc_wen(hysteresis, float(np.max(np.abs(v))))
        v = v - bw.run(v)
    d = int(round(model.delay_s * fs))
    if d >= v.size:
        raise InputError(f"the plant's delay ({model.delay_s:g} s, {d} samples) is not shorter "
                         f"than the excitation ({v.size} samples): the output would be all "
                         "zero", where="${plant}: model.delay_s")
    if d:
        v = np.concatenate([np.zeros(d), v[:-d]])
    re = np.real(np.asarray(model.poles, complex))
    if re.size and np.max(re) > 1e-9 * max(1.0, float(np.max(np.abs(model.poles)))):
        raise InputError(f"the plant is unstable (a pole at {np.max(re):.4g} rad/s in the right "
                         "half-plane): its open-loop response diverges, and no open-loop "
                         "measurement of it exists", where="${plant}")
    with np.errstate(over="ignore", invalid="ignore"):
        y = _zoh_filter(model, v, fs)
    if not np.all(np.isfinite(y)):
        raise InputError("the simulated output overflows; simulate a shorter record",
                         where="${plant}")
    rng = np.random.default_rng(seed)
    if noise > 0:
        sigma = noise * np.sqrt(np.mean(y**2)) if noise_relative else noise
        y = y + sigma * rng.standard_normal(y.size)
    force = _zoh_filter(force_model, v, fs) if force_model is not None else None
    return y, force


def simulate_plant_measurement(plant: Plant, u: NDArray[np.float64], fs: float, *,
                               noise: float = 0.0, noise_relative: bool = False,
                               hysteresis: float = 0.0, seed: int = 0
                               ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """:func:`simulate_measurement` of a plant artefact (with its force model, if any).

    Parameters
    ----------
    plant : Plant
        A single-channel plant artefact with a parametric ``model`` (its delay included) and
        optionally a ``force_model``.
    u : (n,) ndarray
        Input samples, plant input units.
    fs : float
        Sample rate, Hz.
    noise : float
        Output noise RMS in output units, or a fraction of the output RMS when
        ``noise_relative``.
    noise_relative : bool
        Whether ``noise`` is a fraction of the noise-free output's RMS.
    hysteresis : float
        Bouc-Wen strength on the input, in [0, 0.5) (see :func:`simulate_measurement`).
    seed : int
        Seed of the noise generator, in [0, 2**32).

    Returns
    -------
    y : (n,) ndarray
        Simulated output samples.
    force : (n,) ndarray or None
        Simulated force samples, None when the plant has no force model.

    Raises
    ------
    InputError
        The plant has several channels or no parametric model
        (:func:`~fts_tool.systems.plant_model`), or any error of :func:`simulate_measurement`.
    """
    force = model_tf(plant.force_model) if plant.force_model is not None else None
    return simulate_measurement(plant_model(plant), u, fs, force_model=force, noise=noise,
                                noise_relative=noise_relative, hysteresis=hysteresis,
                                seed=seed)


def _periodic_distortion(u: NDArray[np.float64], y: NDArray[np.float64], fs: float,
                         model: Tf, period: int, skip: int, fmin: float, fmax: float
                         ) -> tuple[float, float] | None:
    """(excess over the noise in dB, level relative to the output in dB) of the output at the
    in-band lines a periodic excitation leaves out."""
    n_per = u.size // period - skip
    if n_per < 2:
        return None
    start = skip * period
    U = np.fft.rfft(u[start:start + n_per * period].reshape(n_per, period), axis=1)
    Y = np.fft.rfft(y[start:start + n_per * period].reshape(n_per, period), axis=1)
    f = np.fft.rfftfreq(period, 1 / fs)
    um = np.abs(U.mean(axis=0))
    excited = um >= 1e-2 * np.max(um[1:], initial=0.0)
    band = (f >= fmin) & (f <= fmax) & (f > 0)
    idle = band & ~excited
    if np.count_nonzero(idle) < 8 or not np.any(band & excited):
        return None
    # what a linear plant puts there: its response to the input's own content (a measured
    # input's distortion and noise); the rest is distortion or noise, told apart by the
    # spread between periods
    m = model.response_hz(f[idle])
    r = Y[:, idle] - m[None, :] * U[:, idle]
    mean = r.mean(axis=0)
    var = np.sum(np.abs(r - mean) ** 2, axis=0) / (n_per - 1) / n_per
    excess = float(np.mean(np.abs(mean) ** 2) / max(float(np.mean(var)), 1e-300))
    level = float(np.sum(np.abs(mean) ** 2) / max(float(np.sum(np.abs(Y[:, band & excited]
                                                                     .mean(axis=0)) ** 2)),
                                                 1e-300))
    return 10 * np.log10(max(excess, 1e-300)), 10 * np.log10(max(level, 1e-300))


def _harmonic_distortion(u: NDArray[np.float64], y: NDArray[np.float64], fs: float,
                         model: Tf, fmax: float) -> tuple[float, float] | None:
    """(excess in dB, level in dB) of the output above a non-periodic excitation's band,
    where its harmonics fall (1.1 - 3 fmax), over the output beyond them (3 fmax - 0.45 fs),
    both with the linear response to the input's own content there removed."""
    lo, hi, top = 1.1 * fmax, 3.0 * fmax, 0.45 * fs
    if top <= hi * 1.2:
        return None
    n = min(u.size, NONLINEARITY_SAMPLES)
    U, Y = np.fft.rfft(u[:n]), np.fft.rfft(y[:n])
    f = np.fft.rfftfreq(n, 1 / fs)
    near = (f > lo) & (f <= hi)
    far = (f > hi) & (f <= top)
    inband = (f > 0) & (f <= fmax)
    if np.count_nonzero(near) < 16 or np.count_nonzero(far) < 16:
        return None
    r = Y - model.response_hz(f) * U

    def med(sel: NDArray[np.bool_]) -> float:
        return float(np.median(np.abs(r[sel]) ** 2))

    excess = med(near) / max(med(far), 1e-300)
    level = float(np.sum(np.abs(r[near]) ** 2)) / max(float(np.sum(np.abs(Y[inband]) ** 2)),
                                                      1e-300)
    return 10 * np.log10(max(excess, 1e-300)), 10 * np.log10(max(level, 1e-300))


def _simulated(model: Tf, u: NDArray[np.float64], fs: float, hold_s: float
               ) -> NDArray[np.float64] | None:
    """The model's sampled output to ``u`` through a zero-order hold, its delay less the
    hold's half sample (which the simulation's hold restores), exactly; None when the model
    cannot be simulated at ``fs``."""
    sim = model.with_delay(max(model.delay_s - hold_s, 0.0))
    try:
        exact = zoh_response_exact(sim, u, fs)
        return exact if exact is not None else simulate_measurement(sim, u, fs)[0]
    except FtsError:
        return None


def _sweep_distortion(u: NDArray[np.float64], y: NDArray[np.float64], fs: float, model: Tf,
                      fmax: float, hold_s: float, parts: int = 64
                      ) -> tuple[float, float] | None:
    """(excess in dB, level in dB) of a sweep's 2nd and 3rd harmonics: the residual of the
    model simulated on the measured input (its ring-down included) in ``parts``
    Hann-windowed pieces, in the band each piece's input covers times 2 and 3, against the
    residual at the lines away from the fundamental and its harmonics; medians over the
    pieces whose harmonics stay in the band (a hysteretic actuator's distortion follows the
    sweep, a linear plant's noise does not)."""
    m = u.size // parts
    n = min(u.size, NONLINEARITY_SAMPLES)
    if m < 256 or parts * m > n:
        return None
    y_model = _simulated(model, u[:parts * m], fs, hold_s)
    if y_model is None:
        return None
    e = y[:parts * m] - y_model
    win = np.hanning(m)
    f = np.fft.rfftfreq(m, 1 / fs)
    top = 0.45 * fs  # the simulated model extends past the band: so does the comparison
    # pieces whose harmonics stay in the fitted band, and the rest: (ratio, level) each
    inside: list[tuple[float, float]] = []
    outside: list[tuple[float, float]] = []
    for i in range(parts):
        sl = slice(i * m, (i + 1) * m)
        mag = np.abs(np.fft.rfft((u[sl] - u[sl].mean()) * win))
        if mag.max() <= 0:
            continue
        live = np.flatnonzero(mag >= 1e-2 * mag.max())
        lo, hi = f[live[0]], f[live[-1]]
        if 3 * hi > top or lo <= 0:
            continue
        r = np.abs(np.fft.rfft((e[sl] - e[sl].mean()) * win)) ** 2
        near = np.zeros(f.size, bool)
        for k in (2, 3):
            near |= (f >= k * lo - 2 * fs / m) & (f <= k * hi + 2 * fs / m)
        quiet = ~near & ~((f >= lo - 3 * fs / m) & (f <= hi + 3 * fs / m)) & (f > 0) & \
            (f <= top)
        if np.count_nonzero(quiet) < 16 or not np.any(near):
            continue
        Y = np.fft.rfft((y[sl] - y[sl].mean()) * win)
        # above a low-pass plant's band its harmonics are filtered away: the pieces whose
        # harmonics stay in the fitted band say most, when there are enough of them
        (inside if 3 * hi <= fmax else outside).append((
            float(np.mean(r[near])) / max(float(np.median(r[quiet])), 1e-300),
            float(np.sum(r[near])) / max(float(np.sum(np.abs(Y[live]) ** 2)), 1e-300)))
    use = inside if len(inside) >= 4 else inside + outside
    if len(use) < 4:
        return None
    ratios, levels = zip(*use, strict=True)
    return (10 * np.log10(max(float(np.median(ratios)), 1e-300)),
            10 * np.log10(max(float(np.median(levels)), 1e-300)))


def nonlinear_distortion_db(u: NDArray[np.float64], y: NDArray[np.float64], fs: float,
                            model: Tf, fmin: float, fmax: float, *,
                            period: int | None = None, skip_periods: int = 0,
                            sweep: bool = False, hold_s: float = 0.0
                            ) -> tuple[float, float] | None:
    """Evidence of a nonlinear response in a record the linear ``model`` was fitted to.

    A linear plant's output is its response to the input plus noise; a nonlinearity (piezo
    hysteresis) adds distortion at frequencies the input does not excite. Periodic data
    (two periods or more): at the in-band lines the excitation leaves out, the output
    minus the model's response to the input's own content there, averaged over periods,
    against its spread between periods (Pintelon & Schoukens' detection of nonlinear
    distortions; for noise alone the ratio is 1, 0 dB). A single sweep: its 2nd and 3rd
    harmonics, which follow the sweep, piece by piece (:func:`_sweep_distortion`). Other
    data: above the excited band,
    where the harmonics fall (1.1 - 3 fmax), against the output beyond them, both without
    the model's response to the input there. The model is the fitted FRF model (the sampled
    data's response, hold included): nothing is simulated, so its own small errors inside
    the band do not read as a nonlinearity.

    Parameters
    ----------
    u, y : (n,) ndarray
        The record (SI).
    fs : float, Hz
    model : Tf
        The identified model (its delay included).
    fmin, fmax : float, Hz
        The band the model was fitted on.
    period : int, optional
        The excitation's period (samples), for periodic data.
    skip_periods : int
        Leading (transient) periods left out.
    sweep : bool
        The record is a single sweep.
    hold_s : float
        The part of the model's delay that is the data's zero-order hold (the sweep test
        simulates the model through a hold).

    Returns
    -------
    (float, float) or None
        The excess over the noise and the distortion's level relative to the output, dB;
        None when the record leaves nowhere to look (one period, every line excited, no band
        above the excitation).
    """
    if period is not None and u.size // period - skip_periods >= 2:
        return _periodic_distortion(u, y, fs, model, period, skip_periods, fmin, fmax)
    if period is not None:
        return None
    if sweep:
        found = _sweep_distortion(u, y, fs, model, fmax, hold_s)
        if found is not None:
            return found
    return _harmonic_distortion(u, y, fs, model, fmax)


def zoh_response_exact(model: Tf, u: NDArray[np.float64], fs: float
                       ) -> NDArray[np.float64] | None:
    """Sampled output of ``model`` (delay included, any fraction of a sample) to the samples
    ``u`` held by a zero-order hold, exactly: in modal form, with the delay split into D whole
    samples and a fraction f = delay - D T, each mode x' = a x + u(t - f) obeys
    x[k+1] = e^{aT} x[k] + (e^{a(T-f)} - 1)/a u[k] + e^{a(T-f)} (e^{af} - 1)/a u[k-1].
    None when the model has a repeated pole (no modal form).

    A direct feed-through (a biproper model) passes ``u`` on, one sample later when the delay
    has a fraction. The partial fractions are checked against the model at 7 lines from 1 Hz
    to fs/2; a relative mismatch above 1e-6 also gives None.

    Parameters
    ----------
    model : Tf
        The plant (proper), with its delay ``delay_s`` (s).
    u : (n,) ndarray
        Input samples, plant input units.
    fs : float
        Sample rate, Hz (T = 1/fs).

    Returns
    -------
    (n,) ndarray or None
        Output samples (plant output units) at the sampling instants t = k T, the hold of
        u[0] starting at t = 0; None when no accurate modal form exists.
    """
    from scipy.signal import lfilter

    from .uncertainty import partial_fractions

    rational = model.without_delay()
    z, p, k = rational.zeros, rational.poles, rational.k
    pr = partial_fractions(z, p, k, z.size == p.size)
    if pr is None:
        return None
    s_chk = 2j * np.pi * np.geomspace(1.0, fs / 2, 7)
    ref = rational.at(s_chk)
    if np.max(np.abs(pr.response(s_chk) - ref)) > 1e-6 * np.max(np.abs(ref)):
        return None
    dt = 1.0 / fs
    whole = int(np.floor(model.delay_s * fs + 1e-9))
    frac = max(model.delay_s - whole * dt, 0.0)
    v = np.concatenate([np.zeros(whole), u[:u.size - whole]]) if whole else np.asarray(u, float)
    y = np.zeros(v.size)
    up = pr.poles[pr.poles.imag > 0]
    re = pr.poles[pr.poles.imag == 0]
    for i, a in enumerate(np.concatenate([up, re])):
        is_pair = i < up.size
        r = complex(pr.c[2 * i], pr.c[2 * i + 1]) if is_pair else complex(pr.c[2 * up.size + i
                                                                               - up.size])
        phi = np.exp(a * dt)
        if abs(a) * dt < 1e-12:
            g0, g1 = dt - frac, frac
        else:
            g0 = (np.exp(a * (dt - frac)) - 1) / a
            g1 = np.exp(a * (dt - frac)) * (np.exp(a * frac) - 1) / a
        x = lfilter([0.0, g0, g1], [1.0, -phi], v.astype(complex))
        y += (2 * np.real(r * x)) if is_pair else np.real(r * x)
    if pr.d:
        y += pr.d * (np.concatenate([[0.0], v[:-1]]) if frac > 0 else v)
    return y
