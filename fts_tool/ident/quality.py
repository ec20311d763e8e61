"""Fit quality and the noise level per line of a frequency-response fit.

The noise of a line is sigma, the standard deviation of H there (E|H - H0|^2 = sigma^2), from
the spread between periods, from the coherence (Bendat & Piersol:
sigma^2 = (1 - gamma^2) / (2 n gamma^2) |H|^2), or from a ``sigma`` column of a measured FRF.
A rational fit weights the absolute error |H - M| / sigma; the fts3 fit, whose error is the
complex logarithm log(M/H), weights it by |H| / sigma (its first-order equivalent).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._filters import running_median

__all__ = ["FitQuality", "fit_quality", "line_sigma", "line_weights", "weighted_nrmse",
           "noise_weights", "score_nrmse", "estimated_sigma", "smoothed_magnitude",
           "NOISE_FLOOR", "noise_floor", "beyond_noise", "within_noise",
           "within_noise_warning", "MAX_CHECKING_FLOOR"]

NOISE_FLOOR = 0.01  # of the smoothed magnitude: the least noise a line is taken to have


@dataclass(frozen=True)
class FitQuality:
    """NRMSE = ||H - M|| / ||H|| over the lines, and the worst magnitude and phase errors."""

    nrmse: float
    max_mag_error_db: float
    max_phase_error_deg: float


def fit_quality(h: NDArray[np.complex128], model: NDArray[np.complex128]) -> FitQuality:
    """Quality of ``model`` against the measured ``h`` on the same lines.

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The measured FRF (SI units).
    model : ndarray of complex, shape (n,)
        The model's response on the same lines.

    Returns
    -------
    FitQuality
        ``nrmse`` = ||H - M|| / ||H|| (a fraction); ``max_mag_error_db``, the largest
        |20 log10 |M/H|| over the lines where it is finite (inf when it is finite nowhere);
        ``max_phase_error_deg``, the largest |angle(M/H)| in degrees (within [0, 180]) over
        the lines where M/H is finite (NaN when it is finite nowhere, e.g. H = 0 everywhere).
    """
    err = h - model
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = model / h
        mag = np.abs(20 * np.log10(np.abs(ratio)))
    mag = mag[np.isfinite(mag)]
    # the phase error only where M/H is finite too (a line with H = 0 made it NaN)
    phase = np.abs(np.degrees(np.angle(ratio[np.isfinite(ratio)])))
    return FitQuality(nrmse=float(np.linalg.norm(err) / np.linalg.norm(h)),
                      max_mag_error_db=float(np.max(mag)) if mag.size else float("inf"),
                      max_phase_error_deg=float(np.max(phase)) if phase.size else float("nan"))


def weighted_nrmse(h: NDArray[np.complex128], model: NDArray[np.complex128],
                   w: NDArray[np.float64]) -> float:
    """||w (H - M)|| / ||w H||: the error the weighted fit minimises, normalised.

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The measured FRF.
    model : ndarray of complex, shape (n,)
        The model's response on the same lines.
    w : ndarray, shape (n,)
        Non-negative weight per line (e.g. :func:`noise_weights`); only their ratios matter.

    Returns
    -------
    float
        The weighted NRMSE, a fraction (0.01 = 1 %).
    """
    return float(np.linalg.norm(w * (h - model)) / np.linalg.norm(w * h))


def line_sigma(h: NDArray[np.complex128], coherence: NDArray[np.float64] | None,
               variance: NDArray[np.float64] | None, n_averages: int = 1,
               sigma: NDArray[np.float64] | None = None) -> NDArray[np.float64] | None:
    """sigma of H per line, floored at 1 % of its median so that no line's weight runs away;
    None when the data says nothing about its noise, or when that noise is at the level of
    rounding (median sigma below 1e-6 |H|: noise-free data, where the misfit is all model
    error and 1/sigma would weight lines at random).

    The first source given is used: ``sigma``, else ``variance``, else ``coherence``
    (Bendat & Piersol, sigma^2 = (1 - gamma^2) / (2 n gamma^2) |H|^2, gamma^2 clipped to
    [1e-6, 1 - 1e-9]).

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The measured FRF (SI units).
    coherence : ndarray, shape (n,), or None
        Magnitude-squared coherence per line, in [0, 1].
    variance : ndarray, shape (n,), or None
        Variance of H per line, H's units squared (negative values read as 0).
    n_averages : int, optional
        Number of averages behind the coherence (the n above; at least 1 is used).
    sigma : ndarray, shape (n,), or None
        Standard deviation of H per line, H's units, as measured (e.g. a ``sigma`` column).

    Returns
    -------
    ndarray, shape (n,), or None
        sigma per line in H's units, at least 1 % of its median; None as said above (no
        source, a median of 0 or NaN, or noise at the rounding level).
    """
    if sigma is not None:
        out = np.asarray(sigma, float)
    elif variance is not None:
        out = np.sqrt(np.maximum(variance, 0))
    elif coherence is not None:
        c = np.clip(coherence, 1e-6, 1 - 1e-9)
        out = np.sqrt((1 - c) / (2 * max(n_averages, 1) * c)) * np.abs(h)
    else:
        return None
    med = float(np.median(out))
    if not med > 0 or np.median(out / np.maximum(np.abs(h), 1e-300)) < 1e-6:
        return None
    return np.maximum(out, 1e-2 * med)


def line_weights(h: NDArray[np.complex128], coherence: NDArray[np.float64] | None,
                 variance: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """1/sigma of the log-FRF per line (sigma_log = sigma_H/|H|), floor-limited; ones when
    the noise is unknown.

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The measured FRF.
    coherence : ndarray, shape (n,), or None
        Magnitude-squared coherence per line (read with one average).
    variance : ndarray, shape (n,), or None
        Variance of H per line, H's units squared (used before the coherence).

    Returns
    -------
    ndarray, shape (n,)
        |H| / sigma_H per line, sigma_H from :func:`line_sigma` (floored at 1 % of its median);
        ones when :func:`line_sigma` gives None. Not normalised.
    """
    sig = line_sigma(h, coherence, variance)
    if sig is None:
        return np.ones(h.size)
    return np.abs(h) / sig


def smoothed_magnitude(h: NDArray[np.complex128]) -> NDArray[np.float64]:
    """|H| as a running median over a hundredth of the lines (at least 5).

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The FRF on its lines.

    Returns
    -------
    ndarray, shape (n,)
        The running median of |H| over ``max(5, n // 100)`` lines made odd (at most n), the
        window shrinking at the ends; H's units.
    """
    mag = np.abs(np.asarray(h))
    size = max(5, mag.size // 100) | 1
    return running_median(mag, min(size, mag.size), "nearest")


def estimated_sigma(h: NDArray[np.complex128]) -> NDArray[np.float64]:
    """The noise of each line estimated from the lines themselves: the square root of the
    fourth-difference variance (:func:`~fts_tool.ident.frf.difference_variance`).

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        FRF on consecutive, evenly spaced lines.

    Returns
    -------
    ndarray, shape (n,)
        Estimated standard deviation of H per line, H's units.
    """
    from .frf import difference_variance

    return np.sqrt(np.maximum(difference_variance(np.asarray(h, complex)), 0.0))


def noise_weights(h: NDArray[np.complex128], sigma: NDArray[np.float64] | None = None
                  ) -> NDArray[np.float64]:
    """1/sigma per line, sigma the noise given (the spread between periods, a sweep's
    differences, a ``sigma`` column) or estimated from the lines (:func:`estimated_sigma`:
    a leakage-biased resonance, smooth, is not taken for noise as an H1 coherence takes it),
    at least ``NOISE_FLOOR`` of the smoothed magnitude (no line is asked to fit better than
    1 % of its size: noise-free data are weighted relative to the response, every decade of
    it alike); normalised to a largest weight of 1.

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The FRF on its lines.
    sigma : ndarray, shape (n,), optional
        Standard deviation of H per line, H's units; None (default): estimated from ``h``.

    Returns
    -------
    ndarray, shape (n,)
        Weights in (0, 1], the largest 1.
    """
    s = estimated_sigma(h) if sigma is None else np.asarray(sigma, float)
    w = 1.0 / np.maximum(np.maximum(s, NOISE_FLOOR * smoothed_magnitude(h)), 1e-300)
    return w / np.max(w)


def score_nrmse(h: NDArray[np.complex128], model: NDArray[np.complex128],
                sigma: NDArray[np.float64] | None = None) -> float:
    """The NRMSE every choice of identify is made on: the larger of the plain NRMSE
    ||H - M|| / ||H|| and the noise-weighted one ||w (H - M)|| / ||w H|| (the
    :func:`noise_weights` of H, with the lines' ``sigma`` when known). A model must be
    right in both: the plain NRMSE of a double integrator sees only its lowest lines and
    passes a model without its modes three decades down; the noise-weighted one, with a
    noise estimated from lines that do not resolve a resonance, can pass a model without
    that resonance. For a response of constant noise and modest range the two agree.

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The measured (held-out) lines.
    model : ndarray of complex, shape (n,)
        The model's response on the same lines.
    sigma : ndarray, shape (n,), optional
        Standard deviation of H per line, H's units; None: estimated from ``h``.

    Returns
    -------
    float
        The score, a fraction (0.01 = 1 %).
    """
    plain = float(np.linalg.norm(h - model) / np.linalg.norm(h))
    return max(plain, weighted_nrmse(h, model, noise_weights(h, sigma)))


def noise_floor(h: NDArray[np.complex128], sigma: NDArray[np.float64] | None = None) -> float:
    """The held-out score a perfect model would have on lines ``h``: their own noise
    (``sigma`` as measured, else :func:`estimated_sigma`), in the score's terms (the larger
    of the plain and the noise-weighted NRMSE, :func:`score_nrmse`).

    Parameters
    ----------
    h : ndarray of complex
        The held-out lines.
    sigma : ndarray, optional
        Their noise (standard deviation per line, the units of ``h``); estimated from the
        lines when None.

    Returns
    -------
    float
        The noise's NRMSE relative to ``h``.
    """
    sig = estimated_sigma(h) if sigma is None else sigma
    w = noise_weights(h, sig)
    return max(float(np.linalg.norm(sig) / np.linalg.norm(h)),
               float(np.linalg.norm(w * sig) / np.linalg.norm(w * h)))


# Above this noise floor (the held-out score of a perfect model) the data are mostly
# noise: their score checks no model, however well it "fits within the noise" (an output
# unrelated to the input has a floor of 1.0).
MAX_CHECKING_FLOOR = 0.5


def within_noise(held: float | None, limit: float, floor: float | None) -> bool:
    """Whether a held-out NRMSE above ``limit`` is the data's noise, not the model: the
    part beyond the noise (:func:`beyond_noise`) within ``limit``, on data whose noise
    floor is at most :data:`MAX_CHECKING_FLOOR`.

    Parameters
    ----------
    held : float or None
        The held-out NRMSE (None: not validated).
    limit : float
        The largest NRMSE that validates a model.
    floor : float or None
        What the noise alone gives (:func:`noise_floor`).

    Returns
    -------
    bool
        True when the score exceeds ``limit`` and the noise accounts for the excess.
    """
    if held is None or held <= limit or floor is None or not 0 < floor <= MAX_CHECKING_FLOOR:
        return False
    return beyond_noise(held, floor) <= limit


def beyond_noise(held: float, floor: float | None) -> float:
    """The part of a held-out NRMSE the data's noise does not account for.

    Held-out lines carry their own noise, independent of the fit, so the score's square is
    the model's error's plus the noise's: sqrt(held^2 - floor^2), 0 when the score is within
    the noise.

    Parameters
    ----------
    held : float
        The held-out NRMSE.
    floor : float or None
        What the noise alone gives (:func:`noise_floor`); None or 0: no noise known.

    Returns
    -------
    float
        The model's own error, as far as the data show it.
    """
    if floor is None or not floor > 0:
        return held
    return float(np.sqrt(max(held**2 - floor**2, 0.0)))


def within_noise_warning(held: float, limit: float, floor: float, what: str) -> str:
    """The warning of a held-out score the data's noise accounts for (:func:`within_noise`).

    Parameters
    ----------
    held, limit, floor : float
        The held-out NRMSE, the limit, and what the noise alone gives.
    what : str
        Text after "the held-out NRMSE x %": the figure's scope, e.g. " (RMS over channels)".

    Returns
    -------
    str
        The warning (it names ``${max_validation_error}``).
    """
    excess = beyond_noise(held, floor)
    return (f"the held-out NRMSE {100 * held:.3g} %{what} is above the limit "
            f"{100 * limit:.3g} % (${{max_validation_error}}), but the data's noise accounts "
            "for " + (f"all of it ({100 * floor:.3g} %)" if excess == 0 else
                      f"{100 * floor:.3g} % of it: beyond the noise the model is off by at "
                      f"most {100 * excess:.3g} %")
            + ", which is as far as these data can check the model (average more, or measure "
            "at a higher level, for a closer check)")
