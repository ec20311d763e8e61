"""Running median and running mean of a sequence of lines, in numpy.

scipy.ndimage has both (``median_filter``, ``uniform_filter1d``), but importing it costs
0.8 s of a 3.5 s ``fts identify`` (it pulls scipy's array-API layer and numpy.f2py), for
filters of a few thousand lines. These follow its conventions, so that a window, a rank and
an edge mean the same: the window of line i is lines i - size//2 ... i - size//2 + size - 1;
the median is the element of rank size//2 of the sorted window (the upper one of an even
window, not the mean of the two); ``mode="nearest"`` repeats the edge line, ``"mirror"``
reflects about it without repeating it (d c b | a b c d | c b a).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["running_median", "running_mean"]

_PAD = {"nearest": "edge", "mirror": "reflect"}
_BLOCK = 1 << 16  # windows sorted at a time: bounds the copy at 65536 x size values


def _padded(x: NDArray[np.float64], size: int, mode: str, axis: int) -> NDArray[np.float64]:
    if size < 1:
        raise ValueError(f"expected a window of at least 1 line, found {size}")
    if mode not in _PAD:
        raise ValueError(f"expected mode 'nearest' or 'mirror', found {mode!r}")
    left = size // 2
    pad = [(0, 0)] * x.ndim
    pad[axis] = (left, size - 1 - left)
    if mode == "mirror" and x.shape[axis] == 1:  # nothing to reflect about
        return np.pad(x, pad, mode="edge")
    return np.pad(x, pad, mode=_PAD[mode])  # type: ignore[call-overload]


def running_median(x: NDArray[np.float64], size: int, mode: str = "nearest"
                   ) -> NDArray[np.float64]:
    """Running median of a 1-D array over ``size`` lines (scipy.ndimage's median_filter).

    Parameters
    ----------
    x : ndarray
        The values, one per line.
    size : int
        The window, in lines (at least 1).
    mode : {"nearest", "mirror"}
        How the window continues past the ends (see the module docstring).

    Returns
    -------
    ndarray
        One median per line, the shape of ``x``.

    Raises
    ------
    ValueError
        ``size`` below 1 or an unknown ``mode``.
    """
    x = np.asarray(x, float)
    p = _padded(x, size, mode, 0)
    windows = np.lib.stride_tricks.sliding_window_view(p, size)
    out = np.empty(x.size)
    k = size // 2
    for s in range(0, x.size, _BLOCK):
        block = np.partition(windows[s:s + _BLOCK], k, axis=1)
        out[s:s + _BLOCK] = block[:, k]
    return out


def running_mean(x: NDArray[np.float64], size: int, mode: str = "nearest", axis: int = 0
                 ) -> NDArray[np.float64]:
    """Running mean along ``axis`` over ``size`` lines (scipy.ndimage's uniform_filter1d).

    Parameters
    ----------
    x : ndarray
        The values; ``axis`` runs over the lines.
    size : int
        The window, in lines (at least 1).
    mode : {"nearest", "mirror"}
        How the window continues past the ends (see the module docstring).
    axis : int
        The axis of the lines.

    Returns
    -------
    ndarray
        The running mean, the shape of ``x``.

    Raises
    ------
    ValueError
        ``size`` below 1 or an unknown ``mode``.
    """
    x = np.moveaxis(np.asarray(x, float), axis, 0)
    n, w = x.shape[0], size
    p = _padded(x, w, mode, 0)
    # Window sums from sums within blocks of w lines (suffix sums of one block plus prefix
    # sums of the next): each sum runs over one window's values only, as a direct sum does.
    # A cumulative sum over the whole record would subtract totals of other lines, losing a
    # small variance beside a resonance's large one.
    blocks = -(-p.shape[0] // w)
    q = np.zeros((blocks * w, *p.shape[1:]))
    q[:p.shape[0]] = p
    b = q.reshape(blocks, w, *p.shape[1:])
    pre = np.cumsum(b, axis=1).reshape(q.shape)
    suf = np.cumsum(b[:, ::-1], axis=1)[:, ::-1].reshape(q.shape)
    i = np.arange(n)
    total = suf[i] + np.where((i % w != 0).reshape(-1, *([1] * (x.ndim - 1))),
                              pre[i + w - 1], 0.0)
    return np.moveaxis(total / w, 0, axis)
