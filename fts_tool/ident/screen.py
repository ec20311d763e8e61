"""Robust screening of isolated outlier lines in a measured FRF (no input spectrum to say
which lines were excited).

Each line is predicted from its ``2 half`` nearest neighbours by a complex quadratic in
frequency (the line itself left out); the prediction error of a line that belongs to a smooth
response is noise-sized, while an unexcited line (where G = Y/U is noise divided by almost
nothing) or a glitch sticks out. The error is compared with its running median over 51 lines
(robust to the outliers themselves; it follows the noise level along the band). A line whose
error exceeds ``threshold`` times that median is an outlier: for complex Gaussian noise the
chance of a clean line doing so is exp(-ln2 threshold^2), 1e-11 at 6. The worst line is taken
out and the test repeated, so one outlier does not hide behind the predictions it spoils.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._filters import running_median

__all__ = ["isolated_outliers", "shows_feature"]


def _loo_errors(f: NDArray[np.float64], h: NDArray[np.complex128], half: int
                ) -> NDArray[np.float64]:
    """|H[k] - quadratic prediction from the 2 half nearest other lines|."""
    n = h.size
    width = 2 * half + 1
    k = np.arange(n)
    start = np.clip(k - half, 0, n - width)
    idx = start[:, None] + np.arange(width)[None, :]
    others = idx[idx != k[:, None]].reshape(n, width - 1)
    df = np.median(np.diff(f)) if n > 1 else 1.0
    x = (f[others] - f[:, None]) / (half * df)
    V = np.stack([np.ones_like(x), x, x**2], axis=2)  # (n, 2 half, 3)
    G = np.einsum("nij,nik->njk", V, V)
    rhs = np.einsum("nij,ni->nj", V, h[others])
    try:
        coef = np.linalg.solve(G, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return np.zeros(n)
    return np.abs(h - coef[:, 0])


def _ratios(f: NDArray[np.float64], h: NDArray[np.complex128], half: int
            ) -> NDArray[np.float64]:
    e = _loo_errors(f, h, half)
    scale = running_median(e, min(51, e.size), "mirror")
    return e / np.maximum(scale, 1e-300)


def isolated_outliers(f: NDArray[np.float64], h: NDArray[np.complex128], *, half: int = 3,
                      threshold: float = 6.0, max_fraction: float = 0.02
                      ) -> NDArray[np.bool_]:
    """Mask of the isolated outlier lines (see the module docstring). A candidate is taken
    out only if its neighbours then look clean: a cluster of large errors is a feature of
    the response (a resonance sharper than the line spacing), not an outlier.

    Parameters
    ----------
    f : ndarray, shape (n,)
        Frequency lines, Hz, increasing (the quadratic's variable is scaled by the median
        spacing).
    h : ndarray of complex, shape (n,)
        The measured FRF on those lines.
    half : int, optional
        Each line is predicted from its ``2 half`` nearest other lines.
    threshold : float, optional
        A line is an outlier when its prediction error exceeds this many times the running
        median of the errors (51 lines).
    max_fraction : float, optional
        Largest fraction of the lines taken out (flagging stops once ``max_fraction * n`` are;
        at least one line can be flagged whatever n).

    Returns
    -------
    ndarray of bool, shape (n,)
        True at the outlier lines; all False with fewer than ``4 half + 3`` lines.
    """
    n = h.size
    bad = np.zeros(n, bool)
    feature = np.zeros(n, bool)
    if n < 4 * half + 3:
        return bad
    for _ in range(max(1, int(max_fraction * n)) * 2):
        keep = np.flatnonzero(~bad)
        ratio = _ratios(f[keep], h[keep], half)
        ratio[feature[keep]] = 0.0
        worst = int(np.argmax(ratio))
        if not ratio[worst] > threshold or np.count_nonzero(bad) >= max_fraction * n:
            break
        trial = np.delete(keep, worst)
        after = _ratios(f[trial], h[trial], half)
        near = slice(max(worst - 2 * half, 0), worst + 2 * half)
        if np.max(after[near]) < threshold:
            bad[keep[worst]] = True
        else:
            feature[keep[worst]] = True
    return bad


def shows_feature(f: NDArray[np.float64], h: NDArray[np.complex128], f0: float, *,
                  half: int = 3, threshold: float = 6.0) -> bool:
    """The data themselves show a peak or notch at ``f0`` (Hz): one of the two lines nearest
    to it stands out from a quadratic through its neighbours by more than ``threshold``
    times the local noise (the running median of those prediction errors, as in
    :func:`isolated_outliers`). A feature narrower than the line spacing that the model has
    but the lines do not show is not supported by the data.

    Parameters
    ----------
    f : ndarray, shape (n,)
        Frequency lines, Hz, increasing.
    h : ndarray of complex, shape (n,)
        The measured FRF on those lines.
    f0 : float
        Frequency of the model's peak or notch, Hz.
    half : int, optional
        Each line is predicted from its ``2 half`` nearest other lines.
    threshold : float, optional
        How many times the local noise a line must stand out (errors computed on the up to
        120 lines around ``f0``).

    Returns
    -------
    bool
        True when the line just below or at/above ``f0`` stands out; False when it does not,
        when ``f0`` lies outside [f[0], f[-1]] or with fewer than ``4 half + 3`` lines.
    """
    n = h.size
    if n < 4 * half + 3 or not f[0] <= f0 <= f[-1]:
        return False
    k = int(np.searchsorted(f, f0))
    lo, hi = max(k - 60, 0), min(k + 60, n)
    if hi - lo < 4 * half + 3:
        lo, hi = max(0, hi - (4 * half + 3)), min(n, lo + 4 * half + 3)
    ratio = _ratios(f[lo:hi], h[lo:hi], half)
    near = [i for i in (k - 1, k) if lo <= i < hi]
    return bool(max(ratio[i - lo] for i in near) > threshold)
