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
           "NOISE_FLOOR"]

NOISE_FLOOR = 0.01  # of the smoothed magnitude: the least noise a line is taken to have


@dataclass(frozen=True)
class FitQuality:
    """NRMSE = ||H - M|| / ||H|| over the lines, and the worst magnitude and phase errors."""

    nrmse: float
    max_mag_error_db: float
    max_phase_error_deg: float


def fit_quality(h: NDArray[np.complex128], model: NDArray[np.complex128]) -> FitQuality:
    """Quality of ``model`` against the measured ``h`` on the same lines."""
    err = h - model
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = model / h
        mag = np.abs(20 * np.log10(np.abs(ratio)))
    mag = mag[np.isfinite(mag)]
    return FitQuality(nrmse=float(np.linalg.norm(err) / np.linalg.norm(h)),
                      max_mag_error_db=float(np.max(mag)) if mag.size else float("inf"),
                      max_phase_error_deg=float(np.max(np.abs(np.degrees(np.angle(ratio))))))


def weighted_nrmse(h: NDArray[np.complex128], model: NDArray[np.complex128],
                   w: NDArray[np.float64]) -> float:
    """||w (H - M)|| / ||w H||: the error the weighted fit minimises, normalised."""
    return float(np.linalg.norm(w * (h - model)) / np.linalg.norm(w * h))


def line_sigma(h: NDArray[np.complex128], coherence: NDArray[np.float64] | None,
               variance: NDArray[np.float64] | None, n_averages: int = 1,
               sigma: NDArray[np.float64] | None = None) -> NDArray[np.float64] | None:
    """sigma of H per line, floored at 1 % of its median so that no line's weight runs away;
    None when the data says nothing about its noise, or when that noise is at the level of
    rounding (median sigma below 1e-6 |H|: noise-free data, where the misfit is all model
    error and 1/sigma would weight lines at random)."""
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
    the noise is unknown."""
    sig = line_sigma(h, coherence, variance)
    if sig is None:
        return np.ones(h.size)
    return np.abs(h) / sig


def smoothed_magnitude(h: NDArray[np.complex128]) -> NDArray[np.float64]:
    """|H| as a running median over a hundredth of the lines (at least 5)."""
    mag = np.abs(np.asarray(h))
    size = max(5, mag.size // 100) | 1
    return running_median(mag, min(size, mag.size), "nearest")


def estimated_sigma(h: NDArray[np.complex128]) -> NDArray[np.float64]:
    """The noise of each line estimated from the lines themselves: the square root of the
    fourth-difference variance (:func:`~fts_tool.ident.frf.difference_variance`)."""
    from .frf import difference_variance

    return np.sqrt(np.maximum(difference_variance(np.asarray(h, complex)), 0.0))


def noise_weights(h: NDArray[np.complex128], sigma: NDArray[np.float64] | None = None
                  ) -> NDArray[np.float64]:
    """1/sigma per line, sigma the noise given (the spread between periods, a sweep's
    differences, a ``sigma`` column) or estimated from the lines (:func:`estimated_sigma`:
    a leakage-biased resonance, smooth, is not taken for noise as an H1 coherence takes it),
    at least ``NOISE_FLOOR`` of the smoothed magnitude (no line is asked to fit better than
    1 % of its size: noise-free data are weighted relative to the response, every decade of
    it alike); normalised to a largest weight of 1."""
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
    that resonance. For a response of constant noise and modest range the two agree."""
    plain = float(np.linalg.norm(h - model) / np.linalg.norm(h))
    return max(plain, weighted_nrmse(h, model, noise_weights(h, sigma)))
