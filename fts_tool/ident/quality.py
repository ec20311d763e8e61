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

__all__ = ["FitQuality", "fit_quality", "line_sigma", "line_weights", "weighted_nrmse",
           "magnitude_weights", "score_nrmse", "MAGNITUDE_FLOOR"]

MAGNITUDE_FLOOR = 0.1  # of the median smoothed magnitude: the floor of the relative weights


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


def magnitude_weights(h: NDArray[np.complex128]) -> NDArray[np.float64]:
    """1/|H| smoothed (a running median over a hundredth of the lines, at least 5), floored
    at ``MAGNITUDE_FLOOR`` times its median: weights under which every part of the response
    counts in proportion to its own size (a double integrator's modes three decades down as
    much as its low-frequency lines), while a narrow resonance keeps its peak's weight and a
    deep notch or a noise-level roll-off cannot dominate."""
    from scipy.ndimage import median_filter

    mag = np.abs(np.asarray(h))
    size = max(5, mag.size // 100) | 1
    smooth = np.asarray(median_filter(mag, size=min(size, mag.size), mode="nearest"), float)
    floor = MAGNITUDE_FLOOR * float(np.median(smooth))
    return 1.0 / np.maximum(smooth, max(floor, 1e-300))


def score_nrmse(h: NDArray[np.complex128], model: NDArray[np.complex128]) -> float:
    """The NRMSE every choice of identify is made on: ||w (H - M)|| / ||w H|| with the
    :func:`magnitude_weights` of H (for a response of modest dynamic range, the plain NRMSE).
    """
    w = magnitude_weights(h)
    return weighted_nrmse(h, model, w)
