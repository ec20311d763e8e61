"""FRF estimation from sampled input/output data.

- Arbitrary excitation (chirps, noise): H1 = S_uy / S_uu from Welch-averaged (Hann) cross and
  auto spectra, with the magnitude-squared coherence gamma^2 = |S_uy|^2 / (S_uu S_yy); the
  variance of H1 is approximately (1 - gamma^2) / (2 n_avg gamma^2) |H|^2 (Bendat & Piersol).
- Periodic excitation (multisines, repeated chirps): the record is cut into whole periods, the
  first ``skip_periods`` (transient) dropped, and the DFT of each period taken. At the excited
  lines H = mean(Y)/mean(U) exactly (no leakage), and the noise variance per line is estimated
  from the spread of Y_p - H U_p between periods (Pintelon & Schoukens); with fewer than 8
  periods it is averaged over 9 neighbouring lines (one or two degrees of freedom per line
  would make the weights random).
- A single sweep (a chirp: the spectral centroid of successive parts of the record moves
  monotonically over the band): Welch's Hann segments see a transient, not a stationary
  signal (the last segment holds the ring-down only, and its coherence reads ~0), so the
  estimate is the full-record ratio H = Y/U (rectangular window, every DFT line independent
  for white noise). Its noise variance comes from the local fourth differences of H
  (E|H[k-2] - 4 H[k-1] + 6 H[k] - 4 H[k+1] + H[k+2]|^2 = 70 sigma^2 for a smooth FRF; second
  differences also measured a resonance's curvature), median-smoothed over 33 lines.
  More than ``MAX_SWEEP_LINES`` lines are merged in consecutive groups (inverse-variance
  weighted mean), so a long record does not make the artefact huge.
- Line screening: lines whose input amplitude is 40 dB or more below the excited ones (the
  non-excited lines of a multisine, the lines outside a chirp's band, Welch lines whose input
  power is 1e-4 of the largest) carry only noise and are dropped; ``screened`` says how many.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ._filters import running_mean, running_median

__all__ = ["FrfEstimate", "estimate_frf", "without_hold", "detect_period", "mimo_periodic_frf",
           "is_sweep",
           "PERIOD_SEARCH_SAMPLES", "MAX_SWEEP_LINES", "EXCITED_DB", "CLUSTER_GAP_DB",
           "is_one_period", "sweep_band"]

PERIOD_SEARCH_SAMPLES = 1 << 22
MAX_SWEEP_LINES = 4096
EXCITED_DB = 40.0  # a line whose input is this far below the excited ones is dropped
_EXCITED = 10 ** (-EXCITED_DB / 20)
CLUSTER_GAP_DB = 20.0  # one period: a cluster of lines this far below the excited ones is dropped


@dataclass
class FrfEstimate:
    """An FRF estimated from a record: lines (Hz), H, coherence or variance per line."""

    freq_hz: NDArray[np.float64]
    h: NDArray[np.complex128]  # (n,) or (n, outputs)
    coherence: NDArray[np.float64] | None
    variance: NDArray[np.float64] | None  # variance of h per line (same shape as h)
    method: str
    n_averages: int
    period_samples: int | None = None
    screened: list[tuple[str, NDArray[np.float64]]] | None = None  # (reason, lines dropped)
    resolution_hz: float | None = None  # the estimate's DFT line spacing
    skipped_periods: int = 0  # leading periods left out (a transient)
    description: str = ""  # what was done, in words (for the record)
    warnings: tuple[str, ...] = ()  # what the estimate could not do right


def without_hold(est: FrfEstimate, fs: float) -> FrfEstimate:
    """The estimate with a zero-order hold taken out (the response of the plant alone).

    A DAQ holds each input sample for one period T, so the sampled record relates its samples
    through the plant times the hold, e^{-j pi f T} sinc(f T): a half sample of delay and a
    droop of the magnitude (1.6 % at fs/10, 36 % at fs/2.1) that no pure delay describes. A
    model fitted with the hold in its data spends poles, zeros (right-half-plane pairs for
    the half sample) or a wrong delay on it, and a sampled loop that applies its own hold
    would count it twice. H is divided by the hold on every line and its noise by the droop
    (the hold's first image, at fs - f, is below the droop by the plant's roll-off and
    left); identify adds the half sample back to the model's delay as ``hold_delay_s``.

    Parameters
    ----------
    est : FrfEstimate
        The estimate from the sampled record; with several outputs (``h`` of shape
        (n, outputs)) only the first column is corrected (a second one, a collocated force,
        has a feed-through the hold does not delay).
    fs : float
        Sample rate of the record (the hold's rate), Hz.

    Returns
    -------
    FrfEstimate
        A copy with ``h`` divided by the hold, ``variance`` divided by the squared droop
        ``sinc(f/fs)**2``, and a note appended to ``description``; the coherence and the other
        fields are unchanged.
    """
    from dataclasses import replace as _replace

    g = np.sinc(est.freq_hz / fs) * np.exp(-1j * np.pi * est.freq_hz / fs)
    if est.h.ndim == 2:  # the first output only: a second one (a collocated force) has a
        # feed-through that the hold does not delay, and stays as measured
        g2 = np.ones(est.h.shape, complex)
        g2[:, 0] = g
    else:
        g2 = g
    var = None if est.variance is None else est.variance / (np.abs(g2) ** 2)
    text = (est.description + f"; the zero-order hold taken out (half a sample, "
            f"{0.5e6 / fs:.4g} us, and a droop of {100 * (1 - float(np.abs(g).min())):.2g} % "
            f"at {est.freq_hz[-1]:.5g} Hz)")
    return _replace(est, h=est.h / g2, variance=var, description=text)


def detect_period(u: NDArray[np.float64], *, min_periods: int = 2,
                  tolerance: float = 0.05) -> int | None:
    """Smallest lag P (N/P >= ``min_periods``) with u[k + P] = u[k] to within ``tolerance``
    of the RMS (a measured excitation carries noise; a chirp is far from periodic at any
    shorter lag), after the input has decorrelated (autocorrelation below 0.5), and the best
    of the consecutive lags that pass.

    Only the first ``PERIOD_SEARCH_SAMPLES`` samples are searched (N is their count), so a
    longer period must be given explicitly. Candidate lags are those whose normalised
    autocorrelation exceeds ``1 - tolerance**2``; the first that passes the RMS test starts a
    run of consecutive passing lags, and the lag of that run with the smallest mismatch is
    returned (so not always the smallest passing lag).

    Parameters
    ----------
    u : ndarray, shape (N,)
        The input record (any unit).
    min_periods : int, optional
        Least number of whole periods the record must hold (P <= N // ``min_periods``).
    tolerance : float, optional
        Largest RMS of ``u[k + P] - u[k]`` as a fraction of the RMS of ``u`` (mean removed).

    Returns
    -------
    int or None
        The period in samples; None for a constant input, one that never decorrelates
        within the searched lags, or when no lag passes.
    """
    x = u[:PERIOD_SEARCH_SAMPLES]  # a period longer than half this must be given explicitly
    n = x.size
    x = x - x.mean()
    scale = np.sqrt(np.mean(x**2))
    if scale == 0:
        return None
    f = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n] / np.arange(n, 0, -1)
    ac /= ac[0]
    # a period is a lag after the signal has decorrelated: a slowly varying input (a step, a
    # low-band signal) nearly repeats at a lag of one sample without being periodic
    dip = np.flatnonzero(ac[1: n // min_periods + 1] < 0.5)
    if dip.size == 0:
        return None
    candidates = np.flatnonzero(ac[1: n // min_periods + 1] > 1 - tolerance**2) + 1
    candidates = candidates[candidates > dip[0] + 1]

    def mismatch(p: int) -> float:
        return float(np.sqrt(np.mean((x[p:] - x[:n - p]) ** 2))) if p < n else np.inf

    for p in candidates:
        if mismatch(int(p)) <= tolerance * scale:
            # a smooth input also nearly repeats a few samples off its period: the best lag
            # of the run of lags that pass
            run = [int(p)]
            while run[-1] + 1 < n and mismatch(run[-1] + 1) <= tolerance * scale:
                run.append(run[-1] + 1)
            return min(run, key=mismatch)
    return None


def estimate_frf(u: NDArray[np.float64], y: NDArray[np.float64], fs: float, *,
                 fmin: float | None = None, fmax: float | None = None,
                 period_samples: int | None = None, skip_periods: int | None = None,
                 periodic: bool | None = None, nperseg: int | None = None) -> FrfEstimate:
    """FRF of y (one or more output columns) to u.

    The estimator is chosen from the data (see the module docstring): periodic (given or
    detected period, or a record that is one whole period of a multisine), a single sweep
    (full-record ratio), or H1 by Welch otherwise. Lines outside [fmin, fmax], the DC line
    and lines the input does not excite are dropped (``screened`` lists the latter).

    Parameters
    ----------
    u : (n,) ndarray
        The input record (its own unit, e.g. V), sampled at ``fs``.
    y : (n,) or (n, m) ndarray
        The output record(s), same length and sampling.
    fs : float, Hz
        Sample rate.
    fmin, fmax : float, Hz, optional
        Band kept in the estimate; default 0 and fs/2.
    period_samples : int, optional
        Period of a periodic excitation; detected when ``periodic`` is None or True.
        When given it is used whatever ``periodic`` says.
    skip_periods : int, optional
        Leading (transient) periods dropped; default: those whose output departs from the
        later periods' steady state (at most 2).
    periodic : bool, optional
        True: the input must be periodic (error when no period is given or found); False: no
        period is detected (Welch or the sweep estimator); None (default): detected.
    nperseg : int, optional
        Welch segment length, samples; giving it selects Welch for a non-periodic input (no
        sweep or one-period test). Default: chosen from ``fs``, ``fmin`` and n (at least 4
        lines per fmin, 8 averages when possible).

    Returns
    -------
    FrfEstimate
        Lines in Hz within the band; ``h``, ``coherence`` and ``variance`` of shape (k,) for a
        1-D ``y``, (k, m) for a 2-D one (``coherence`` None for a periodic estimate,
        ``variance`` None for a single period), with the method, averages, period and what was
        screened.

    Raises
    ------
    InputError
        ``fmin`` is at or above the Nyquist frequency, or not 0 <= fmin < fmax; ``periodic``
        is True but no period is given or found; a non-periodic record shorter than 2 periods
        of ``fmin``; ``skip_periods`` leaves no period; no line of a periodic input stands
        above its noise; a sweep excites fewer than 3 lines in the band; no line lies in the
        band.
    """
    y2 = y[:, None] if y.ndim == 1 else y
    n = u.size
    fmin = fmin if fmin is not None else 0.0
    fmax = fmax if fmax is not None else fs / 2
    if fmin >= fs / 2:
        raise InputError(f"the band starts at {fmin:g} Hz, above the Nyquist frequency "
                         f"{fs / 2:g} Hz of the data", where="${fmin}")
    if not 0 <= fmin < fmax:
        raise InputError(f"expected 0 <= fmin < fmax, found {fmin} and {fmax} Hz",
                         where="${fmin}/${fmax}")
    p = period_samples
    sweep: bool | None = None
    if p is None and periodic is not False:
        p = detect_period(u)
        # one whole period of a multisine: a single sweep keeps the sweep estimator (its
        # noise estimate), and an explicit Welch segment length is the user's choice
        if p is None and nperseg is None:
            sweep = is_sweep(u)
            if not sweep and is_one_period(u):
                p = n
    if periodic and p is None:
        raise InputError("the input is not periodic; give its period (${period_samples})",
                         where="${data}")
    if p is not None:
        est = _periodic(u, y2, fs, p, skip_periods)
    else:
        duration = n / fs
        lowest = max(fmin, 1.0 / duration)
        if duration * max(fmin, lowest) < 2 and fmin > 0:
            raise InputError(f"the record ({duration:.3g} s) is shorter than 2 periods of "
                             f"the lowest frequency {fmin:g} Hz", where="${data}")
        if nperseg is None and (is_sweep(u) if sweep is None else sweep):
            est = _sweep(u, y2, fs, fmin, fmax)
        else:
            est = _welch(u, y2, fs, fmin, nperseg)
    keep = (est.freq_hz >= fmin) & (est.freq_hz <= fmax) & (est.freq_hz > 0)
    screened = [(why, lines[(lines >= fmin) & (lines <= fmax) & (lines > 0)])
                for why, lines in (est.screened or [])]
    if not np.any(keep):
        raise InputError(f"no frequency line of the data lies in the band {fmin:g}-{fmax:g} "
                         "Hz", where="${fmin}/${fmax}")
    squeeze = y.ndim == 1

    def cut(a: NDArray[Any]) -> NDArray[Any]:
        a = a[keep]
        return a[:, 0] if squeeze and a.ndim == 2 else a

    return FrfEstimate(est.freq_hz[keep], cut(est.h),
                       None if est.coherence is None else cut(est.coherence),
                       None if est.variance is None else cut(est.variance),
                       est.method, est.n_averages, est.period_samples,
                       [(why, lines) for why, lines in screened if lines.size],
                       resolution_hz=est.resolution_hz, description=est.description,
                       skipped_periods=est.skipped_periods, warnings=est.warnings)


def _segment_spectra(u: NDArray[np.float64], y: NDArray[np.float64], nperseg: int,
                     batch: int = 64) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                               NDArray[np.complex128], int]:
    """Welch sums over Hann-windowed, mean-removed segments with 50 % overlap (as
    ``scipy.signal.welch``/``csd``), accumulated a batch of segments at a time so the memory
    does not grow with the record: sum |U|^2, sum |Y_j|^2, sum conj(U) Y_j, and the count."""
    from scipy.signal import get_window

    win = get_window("hann", nperseg)
    step = nperseg - nperseg // 2
    starts = np.arange(0, u.size - nperseg + 1, step)
    nf = nperseg // 2 + 1
    suu = np.zeros(nf)
    syy = np.zeros((nf, y.shape[1]))
    suy = np.zeros((nf, y.shape[1]), complex)
    idx = np.arange(nperseg)
    for b in range(0, starts.size, batch):
        rows = starts[b:b + batch, None] + idx[None, :]
        us = u[rows]
        U = np.fft.rfft((us - us.mean(axis=1, keepdims=True)) * win, axis=1)
        suu += np.sum(np.abs(U) ** 2, axis=0)
        for j in range(y.shape[1]):
            ys = y[:, j][rows]
            Y = np.fft.rfft((ys - ys.mean(axis=1, keepdims=True)) * win, axis=1)
            syy[:, j] += np.sum(np.abs(Y) ** 2, axis=0)
            suy[:, j] += np.sum(np.conj(U) * Y, axis=0)
    return suu, syy, suy, int(starts.size)


def _welch(u: NDArray[np.float64], y: NDArray[np.float64], fs: float, fmin: float,
           nperseg: int | None) -> FrfEstimate:
    n = u.size
    if nperseg is None:
        # resolution: at least 4 lines per fmin (when given) and 8 averages when possible
        want = int(2 ** np.ceil(np.log2(max(fs / max(fmin / 4, fs / n), 64))))
        nperseg = int(min(n, want, max(n // 4, 256)))
    f = np.asarray(np.fft.rfftfreq(nperseg, 1 / fs), dtype=float)
    puu, pyy, puy, n_seg = _segment_spectra(u, y, nperseg)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = puy / puu[:, None]
        coh = np.clip(np.abs(puy) ** 2 / (puu[:, None] * pyy), 0, 1)
    n_avg = max(1, n_seg)
    with np.errstate(divide="ignore", invalid="ignore"):
        var = (1 - coh) / (2 * n_avg * np.maximum(coh, 1e-12)) * np.abs(h) ** 2
    ok = puu > _EXCITED**2 * np.max(puu)
    text = (f"H1 = S_uy/S_uu, Welch: {n_avg} Hann segments of {nperseg} samples (50 % "
            f"overlap), {fs / nperseg:.4g} Hz lines; noise from the coherence")
    return FrfEstimate(f[ok], h[ok], coh[ok], var[ok], "h1-welch", n_avg,
                       screened=[(f"input power {EXCITED_DB:g} dB or more below the largest",
                                  f[~ok])], resolution_hz=fs / nperseg, description=text)


def is_sweep(u: NDArray[np.float64], parts: int = 16) -> bool:
    """A single sweep: the spectral centroid of ``parts`` consecutive pieces of the record
    moves monotonically (rank correlation with time 0.95 or more), over at least a factor
    1.5 (a chirp, linear or logarithmic, or a stepped sine; not noise or a multisine).
    Pieces without the sweep (the silence a DAQ records before and after it: power below
    1e-4 of the strongest piece's) are left out; at least 4 must carry it.

    Parameters
    ----------
    u : ndarray, shape (n,)
        The input record.
    parts : int, optional
        Number of equal pieces the record is cut into (a remainder of fewer than ``parts``
        samples at the end is ignored).

    Returns
    -------
    bool
        True for a sweep, rising or falling. False too when a piece would hold fewer than 16
        samples, when the live pieces are not one consecutive run (bursts), or when a
        centroid is zero or not finite.
    """
    m = u.size // parts
    if m < 16:
        return False
    x = u[:m * parts].reshape(parts, m)
    P = np.abs(np.fft.rfft(x - x.mean(axis=1, keepdims=True), axis=1)) ** 2
    power = P.sum(axis=1)
    live = power > 1e-4 * power.max() if power.max() > 0 else np.zeros(parts, bool)
    if np.count_nonzero(live) < 4:
        return False
    # the live pieces must be one run: a sweep, not bursts
    idx = np.flatnonzero(live)
    if idx[-1] - idx[0] + 1 != idx.size:
        return False
    k = np.arange(P.shape[1])
    c = (P[live] @ k) / power[live]
    if not np.all(np.isfinite(c)) or np.min(c) <= 0:
        return False
    # monotonic but for the leakage of the first few cycles: the rank correlation of the
    # centroids with time (Spearman's), which noise and multisines leave near 0
    ranks = np.argsort(np.argsort(c)).astype(float)
    t = np.arange(c.size, dtype=float)
    rho = float(np.corrcoef(ranks, t)[0, 1]) if c.size > 2 else 1.0
    return bool(abs(rho) >= 0.95 and np.max(c) / np.min(c) > 1.5)


def _running(x: NDArray[np.float64], half: int, how: str) -> NDArray[np.float64]:
    """Running median or mean over 2 half + 1 lines (shrinking at the ends)."""
    if how == "median":
        return running_median(x, 2 * half + 1, "nearest")
    return running_mean(x, 2 * half + 1, "nearest")


def difference_variance(h: NDArray[np.complex128], half: int = 16) -> NDArray[np.float64]:
    """Noise variance of a smooth FRF from its local fourth differences,
    E|H[k-2] - 4 H[k-1] + 6 H[k] - 4 H[k+1] + H[k+2]|^2 = 70 sigma^2, median-smoothed (the
    median of an exponential variate is ln 2 times its mean). Second differences also see a
    resonance's curvature (|H''| df^2, 1e-3 of |H| for 80 lines across the half-power band,
    which then weighed the resonance down on clean data); fourth differences see df^4.

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        FRF on consecutive, evenly spaced lines (one channel).
    half : int, optional
        Half-width of the running median, in lines: it spans ``2 half + 1`` lines (shrinking
        at the ends, where the first and last difference are repeated).

    Returns
    -------
    ndarray, shape (n,)
        Estimated variance of H per line, in H's units squared. With fewer than 5 lines, the
        variance of all of them on every line (0 for a single line).
    """
    if h.size < 5:
        return np.full(h.size, np.var(h) if h.size > 1 else 0.0)
    d4 = np.abs(h[:-4] - 4 * h[1:-3] + 6 * h[2:-2] - 4 * h[3:-1] + h[4:]) ** 2 / 70
    d4 = np.concatenate([d4[:1], d4[:1], d4, d4[-1:], d4[-1:]])
    return _running(d4, half, "median") / np.log(2)


def _group(f: NDArray[np.float64], h: NDArray[np.complex128], var: NDArray[np.float64],
           g: int) -> tuple[NDArray[np.float64], NDArray[np.complex128], NDArray[np.float64]]:
    """Inverse-variance weighted means of ``g`` consecutive lines (columns of h, var)."""
    n = (f.size // g) * g
    wv = 1 / np.maximum(var[:n], 1e-300)
    shape = (n // g, g) + h.shape[1:]
    wg = wv.reshape(shape)
    hg = np.sum(h[:n].reshape(shape) * wg, axis=1) / np.sum(wg, axis=1)
    return f[:n].reshape(n // g, g).mean(axis=1), hg, 1 / np.sum(wg, axis=1)


def _sweep(u: NDArray[np.float64], y: NDArray[np.float64], fs: float, fmin: float,
           fmax: float) -> FrfEstimate:
    """Full-record ratio of a single sweep, within the lines the sweep excites."""
    U = np.fft.rfft(u)
    f = np.fft.rfftfreq(u.size, 1 / fs)
    band = (f >= fmin) & (f <= fmax) & (f > 0)
    mag = np.abs(U)
    strong = band & (mag >= _EXCITED * np.max(mag[band] if np.any(band) else mag))
    lo, hi = sweep_band(u, fs)
    # outside the band the sweep ran through, the input is the record's edges only: H there
    # is biased by the truncated response, yet smooth, so its noise estimate is small
    ok = strong & (f >= lo) & (f <= hi)
    if np.count_nonzero(ok) < 3:
        raise InputError("the sweep excites fewer than 3 lines in the band", where="${data}")
    Y = np.fft.rfft(y, axis=0)
    h = Y[ok] / U[ok][:, None]
    fk = f[ok]
    var = np.column_stack([difference_variance(h[:, j]) for j in range(h.shape[1])])
    g = int(np.ceil(fk.size / MAX_SWEEP_LINES))
    if g > 1:
        fk, h, _ = _group(fk, h, var, g)
        # the noise of the merged lines, from their own differences: near a resonance the
        # full-record ratio ripples from line to line, and merging averages that ripple out
        var = np.column_stack([difference_variance(h[:, j]) for j in range(h.shape[1])])
    coh = np.abs(h) ** 2 / (np.abs(h) ** 2 + var)  # the SNR coherence |H|^2/(|H|^2 + sigma^2)
    warn = _no_tail(u, fs, hi)
    text = (f"single sweep ({lo:.4g}-{hi:.4g} Hz): full-record ratio Y/U, {fs / u.size:.4g} Hz "
            "lines" + (f" merged in groups of {g}" if g > 1 else "")
            + "; noise from the lines' fourth differences")
    return FrfEstimate(fk, h, coh, var, "sweep-ratio" + (f" ({g}-line groups)" if g > 1 else ""),
                       g, screened=[(f"input {EXCITED_DB:g} dB or more below the sweep's "
                                     "largest line", f[band & ~strong]),
                                    (f"outside the band the sweep ran through ({lo:.4g}-"
                                     f"{hi:.4g} Hz)", f[strong & ~ok])],
                       resolution_hz=g * fs / u.size, description=text, warnings=warn)


def _no_tail(u: NDArray[np.float64], fs: float, f_end: float) -> tuple[str, ...]:
    """A warning when a sweep runs to the record's end: the response to its last part (the
    plant's delay, the decay of its modes there) is cut off. The bias is smooth from line to
    line, so held-out lines do not show it: a 2 ms delay and a 3.8 kHz mode at the end of a
    4 kHz sweep gave 58 poles, the mode's damping a fifth of the truth, 14 % off, exit 0;
    0.1 s of silence after the sweep gave 4 poles and 0.06 %."""
    x = np.abs(u - np.median(u))
    big = np.flatnonzero(x > 0.1 * np.max(x))
    if big.size == 0:
        return ()
    tail = (u.size - 1 - int(big[-1])) / fs
    if tail >= min(0.05, 0.05 * u.size / fs):
        return ()
    return (f"the sweep runs to the end of the record ({1e3 * tail:.3g} ms after its last "
            "cycle): the response to its last part is cut off, a smooth bias near its end "
            f"({f_end:.4g} Hz) that held-out lines do not reveal; record a tail of silence "
            "after the sweep (longer than the plant's delay and its modes' decay), or fit "
            "below the sweep's end (${fmax})",)


def sweep_band(u: NDArray[np.float64], fs: float, parts: int = 64) -> tuple[float, float]:
    """The band a sweep's instantaneous frequency covers: the lowest and highest spectral
    peak of ``parts`` consecutive Hann-windowed pieces, widened by two of their lines.

    A piece's lines are fs/(n/parts) apart (32 Hz for 2 s at 25 kHz), too coarse for the
    low end of a sweep that starts at 20 Hz: the band had started at 0 Hz, and a drifting
    output then gave a pole pair at 1.9 Hz and a right-half-plane zero from lines the sweep
    never ran through. The low end is also bounded by the sweep's instantaneous frequency
    from the input's zero crossings (:func:`_crossing_start`), with a fifth of margin.

    Parameters
    ----------
    u : ndarray, shape (n,)
        The input record (a sweep).
    fs : float
        Sample rate, Hz.
    parts : int, optional
        Number of pieces; pieces whose peak is below 1e-3 of the strongest (silence) are left
        out.

    Returns
    -------
    lo, hi : float
        The band, Hz, within [0, fs/2]; (0, fs/2) when a piece would hold fewer than 16
        samples. ``lo`` is lowered to 0.8 times the zero-crossing estimate of the start when
        that lies below ``hi``.
    """
    low = _crossing_start(u, fs)
    lo, hi = _piece_band(u, fs, parts)
    if low is not None and 0.8 * low < hi:
        lo = 0.8 * low  # the pieces' lowest peak lies above a fast sweep's start
    return lo, hi


def _crossing_start(u: NDArray[np.float64], fs: float, k: int = 8) -> float | None:
    """The lowest instantaneous frequency of a sweep at its ends, from its zero crossings.

    Half a period lies between two crossings: f_j = fs / (2 (t_j+1 - t_j)). A crossing
    counts once the input has gone on to a twentieth of its amplitude on the other side (a
    measured input's noise crosses zero many times where a slow sweep's slope is small). A
    fast linear sweep has moved on by the first crossing (20 -> 50 Hz in 7.5 ms at
    4 kHz/s), so f over the first and the last ``k`` half periods is extrapolated to the
    sweep's first and last samples of more than a tenth of its amplitude, as a line in time
    (a linear sweep) or in log f (a logarithmic one), whichever fits those half periods
    better. None with fewer than 2 k crossings."""
    x = u - np.median(u)
    big = np.flatnonzero(np.abs(x) > 0.1 * np.max(np.abs(x)))
    if big.size < 2:
        return None
    a, b = int(big[0]), int(big[-1])
    x = x[a:b + 1] - np.mean(x[a:b + 1])
    h = 0.05 * np.max(np.abs(x))
    state = np.where(x > h, 1, np.where(x < -h, -1, 0))
    idx = np.flatnonzero(state)
    if idx.size < 2:
        return None
    entered = idx[1:][state[idx[1:]] != state[idx[:-1]]]  # first sample past +-h, other side
    neg = x < 0
    raw = np.flatnonzero(neg[:-1] != neg[1:])
    i = raw[np.searchsorted(raw, entered) - 1]  # the last zero crossing before it
    if i.size < 2 * k:
        return None
    t = i + x[i] / (x[i] - x[i + 1])  # the crossing between samples i and i + 1
    mid, f = (t[1:] + t[:-1]) / 2, fs / (2 * np.diff(t))
    ends = []
    for sl, at in ((slice(0, k), 0.0), (slice(-k, None), float(b - a))):
        lin, log = np.polyfit(mid[sl], f[sl], 1), np.polyfit(mid[sl], np.log(f[sl]), 1)
        r_lin = np.log(np.maximum(np.polyval(lin, mid[sl]), 1e-300)) - np.log(f[sl])
        r_log = np.polyval(log, mid[sl]) - np.log(f[sl])
        ends.append(float(np.polyval(lin, at)) if np.sum(r_lin**2) <= np.sum(r_log**2)
                    else float(np.exp(np.polyval(log, at))))
    return max(min(*ends, float(np.min(f))), 0.0)


def _piece_band(u: NDArray[np.float64], fs: float, parts: int) -> tuple[float, float]:
    """The lowest and highest spectral peak of ``parts`` Hann-windowed pieces, widened by two
    of their lines (:func:`sweep_band`)."""
    m = u.size // parts
    if m < 16:
        return 0.0, fs / 2
    window = np.hanning(m)
    peak_at, peak = np.empty(parts), np.empty(parts)
    for i in range(parts):  # piece by piece: a long record is not copied whole
        x = u[i * m:(i + 1) * m]
        P = np.abs(np.fft.rfft((x - x.mean()) * window))
        peak_at[i], peak[i] = np.argmax(P) * fs / m, P.max()
    live = peak > 1e-3 * peak.max()  # pieces that carry the sweep (not a silent tail)
    return (max(float(peak_at[live].min()) - 2 * fs / m, 0.0),
            min(float(peak_at[live].max()) + 2 * fs / m, fs / 2))


def _transient_periods(U: NDArray[np.complex128], Y: NDArray[np.complex128],
                       lines: NDArray[np.bool_]) -> int:
    """Leading periods (at most 2) whose output departs from the steady state of the later
    ones by more than 4x what their spread predicts: the transient of the plant's response,
    which an FRF from whole periods must leave out."""
    n_per = U.shape[0]
    skip = 0
    while skip < 2 and n_per - skip >= 4:
        rest = Y[:, skip + 1:, :][:, :, lines]
        mean = rest.mean(axis=1)
        var = np.sum(np.abs(rest - mean[:, None, :]) ** 2, axis=1) / (rest.shape[1] - 1)
        expected = float(np.sum(var)) * (1 + 1 / rest.shape[1])
        d = float(np.sum(np.abs(Y[:, skip, lines] - mean) ** 2))
        if not d > 4 * expected:
            break
        skip += 1
    return skip


def _periodic(u: NDArray[np.float64], y: NDArray[np.float64], fs: float, p: int,
              skip: int | None) -> FrfEstimate:
    total = u.size // p
    if skip is not None and total - skip < 1:
        raise InputError(f"the record holds {total} period(s) of {p} samples; "
                         f"cannot skip {skip}", where="${skip_periods}")
    U = np.fft.rfft(u[:total * p].reshape(total, p), axis=1)
    Y = np.fft.rfft(y[:total * p].T.reshape(y.shape[1], total, p), axis=2)
    f = np.fft.rfftfreq(p, 1 / fs)
    strong = np.abs(U.mean(axis=0)) >= _EXCITED * np.max(np.abs(U.mean(axis=0))[1:],
                                                         initial=0.0)
    strong[0] = False
    auto = skip is None
    if skip is None:
        skip = _transient_periods(U, Y, strong)
    U, Y = U[skip:], Y[:, skip:]
    n_per = total - skip
    um = U.mean(axis=0)
    # excited lines: well above the noise floor of a measured input (a multisine's lines are
    # within a few dB of each other; unexcited lines carry only noise)
    # relative to the largest line above DC: an input offset is not excitation
    excited = np.abs(um) >= _EXCITED * np.max(np.abs(um[1:]), initial=0.0)
    excited[0] = False
    dropped = f[~excited][1:]
    screened = [(f"not excited (input {EXCITED_DB:g} dB or more below the largest line)",
                 dropped)]
    if n_per >= 2:
        # a measured input carries noise on every line: a line is excited where the input's
        # periodic part stands 20 dB above the noise of its mean over the periods
        u_var = np.sum(np.abs(U - um) ** 2, axis=0) / (n_per - 1) / n_per
        noisy = excited & (np.abs(um) ** 2 < 100 * u_var)
        if np.any(noisy):
            screened.append(("input's periodic part less than 20 dB above its noise (a "
                             "measured input's noise, not excitation)", f[noisy]))
            excited &= ~noisy
    # lines whose input forms a separate cluster well below the multisine's designed level
    # are a measured input's harmonic distortion and noise, not its excitation: periodic
    # with the period (a current loop's reaction to cogging, an amplifier's distortion) they
    # pass the noise test above, yet the output there answers more than the input measured
    low = _below_the_excited_cluster(np.abs(um), excited)
    if np.any(low):
        screened.append((f"input a separate cluster {CLUSTER_GAP_DB:g} dB or more below "
                         "the excited lines (the measured input's distortion, not its "
                         "excitation)", f[low]))
        excited &= ~low
    if not np.any(excited):
        raise InputError("no line of the periodic input stands above its noise",
                         where="${data}")
    ym = Y[:, :, excited].mean(axis=1)  # (outputs, excited lines)
    um_e = um[excited]
    h = (ym / um_e).T
    var = None
    if n_per >= 2:
        resid = Y[:, :, excited] - h.T[:, None, :] * U[None, :, excited]
        var = (np.sum(np.abs(resid) ** 2, axis=1) / (n_per - 1) / n_per).T / np.abs(
            um_e[:, None]) ** 2
        if n_per < 8:
            var = np.column_stack([_running(var[:, j], 4, "mean") for j in range(var.shape[1])])
    coh = None
    if n_per == 1:
        text = (f"one period of {p} samples: exact DFT ratio Y/U at the {np.count_nonzero(excited)}"
                f" excited lines, {fs / p:.4g} Hz apart; no noise estimate")
    else:
        text = (f"{n_per} periods of {p} samples" + (f" (first {skip} skipped" + (
            ": a transient" if auto else "") + ")" if skip else "")
                + f": exact DFT ratios at the {np.count_nonzero(excited)} excited lines "
                f"({fs / p:.4g} Hz spacing); noise from the spread between periods")
    return FrfEstimate(f[excited], h, coh, var, "periodic", n_per, p, screened=screened,
                       resolution_hz=fs / p, description=text, skipped_periods=skip)


def is_one_period(u: NDArray[np.float64], *, floor_db: float = 80.0,
                  fraction: float = 0.25) -> bool:
    """The record is one whole period of a multisine.

    Its DFT is free of leakage: at least ``fraction`` of the lines lie ``floor_db`` or more
    below the largest (a record that is not periodic leaks into every line, so its floor
    stays far above that). And its excited lines (within ``EXCITED_DB`` of the largest) are
    a multisine's: either such empty lines sit between them (an odd or sparse multisine),
    or 90 % of them lie within 6 dB of their median (a flat multisine on every line; when
    their levels form two clusters 20 dB apart, as a measured input's distortion lines below
    the designed ones do, the upper cluster).
    Filtered noise also has empty lines, above its band only, and its in-band lines scatter
    as a Rayleigh variable (a tenth of them 8 dB or more below the median). Records longer
    than ``PERIOD_SEARCH_SAMPLES`` are not tested (give the period).

    Parameters
    ----------
    u : ndarray, shape (n,)
        The input record (mean removed before the DFT; the DC line is not counted).
    floor_db : float, optional
        How far below the largest line a line must lie to count as empty, dB.
    fraction : float, optional
        Least fraction of the lines that must be empty.

    Returns
    -------
    bool
        True for one whole period of a multisine; False also for fewer than 16 lines, an
        all-zero input or a record longer than ``PERIOD_SEARCH_SAMPLES``.
    """
    if u.size > PERIOD_SEARCH_SAMPLES:  # as for a period: a longer one must be given
        return False
    x = np.asarray(u, float) - np.mean(u)
    a = np.abs(np.fft.rfft(x))[1:]
    if a.size < 16 or not np.any(a > 0):
        return False
    empty = a <= a.max() * 10 ** (-floor_db / 20)
    if np.mean(empty) < fraction:
        return False
    candidates = a >= _EXCITED * a.max()
    excited = np.flatnonzero(candidates)
    if np.any(empty[excited[0]:excited[-1] + 1]):
        return True
    low = _below_the_excited_cluster(a, candidates)  # a measured input's distortion lines
    level = 20 * np.log10(a[candidates & ~low])
    return bool(np.mean(np.abs(level - np.median(level)) <= 6.0) >= 0.9)


def _below_the_excited_cluster(amp: NDArray[np.float64], candidates: NDArray[np.bool_]
                               ) -> NDArray[np.bool_]:
    """The candidate lines below Otsu's split of their input levels (dB), when the two
    clusters' means are ``CLUSTER_GAP_DB`` or more apart and the upper one holds 8 lines or
    more; else none (one cluster: a flat multisine)."""
    out = np.zeros(amp.size, dtype=bool)
    idx = np.flatnonzero(candidates)
    if idx.size < 9:
        return out
    db = 20 * np.log10(amp[idx])
    order = np.argsort(db)
    xs = db[order]
    n = xs.size
    csum = np.cumsum(xs)
    i = np.arange(1, n)  # split: xs[:i] low, xs[i:] high
    m_lo = csum[:-1] / i
    m_hi = (csum[-1] - csum[:-1]) / (n - i)
    j = int(np.argmax(i * (n - i) * (m_hi - m_lo) ** 2))
    if m_hi[j] - m_lo[j] >= CLUSTER_GAP_DB and n - i[j] >= 8:
        out[idx[order[:i[j]]]] = True
    return out


def mimo_periodic_frf(u: NDArray[np.float64], y: NDArray[np.float64], fs: float, *,
                      period: int = -1, floor_db: float = 80.0
                      ) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """MIMO FRF G(f) = Y(f) U(f)^-1 from a group of orthogonal multisine experiments.

    Parameters
    ----------
    u, y : (N, n_channels, n_experiments, n_periods) ndarray
        The layout of the CubeSpec FSM benchmark; n_experiments = n_channels.
        ``u`` holds the inputs, ``y`` the outputs (its second axis the outputs); N samples
        per period. ``U`` at each excited line must be invertible (the experiments'
        excitations linearly independent).
    fs : float
        Sample rate, Hz.
    period : int
        Period index used (default the last, i.e. steady state).
    floor_db : float
        Lines whose input power is this far below the largest are left out (80 dB keeps the
        FSM's unexcited 3000 Hz line, at -62 to -74 dB; ``EXCITED_DB`` drops it).
        The power is summed over inputs and experiments; the DC line is always left out.

    Returns
    -------
    freq_hz : (k,) ndarray, excited lines
        Frequencies of the kept lines, Hz.
    G : (k, n_out, n_in) ndarray
        The complex FRF matrix per line, in the records' units (output per input).
    """
    U = np.fft.rfft(u[:, :, :, period], axis=0)  # (lines, inputs, experiments)
    Y = np.fft.rfft(y[:, :, :, period], axis=0)
    f = np.fft.rfftfreq(u.shape[0], 1 / fs)
    power = np.sum(np.abs(U) ** 2, axis=(1, 2))
    excited = power > 10 ** (-floor_db / 10) * power.max()
    excited[0] = False
    G = np.einsum("koe,kei->koi", Y[excited], np.linalg.inv(U[excited]))
    return f[excited], G
