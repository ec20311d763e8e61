"""The collocated force channel of an IFF plant, fitted on the position model's poles."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..lti import Tf

__all__ = ["fit_force_numerator"]


def fit_force_numerator(f: NDArray[np.float64], hf: NDArray[np.complex128], model: Tf,
                        w: NDArray[np.float64]) -> Tf:
    """G_f = N_f / D with D (and the delay) of ``model``: the numerator, of the denominator's
    degree (a collocated force is biproper), by weighted linear least squares in the
    normalised variable s/w_n.

    The error minimised is the linear (equation) error ``w |H_f D - N_f|`` with the delay
    removed from the data, not the output error ``|H_f - N_f / D|``; w_n is 2 pi times the
    geometric mean of the first and last line, f[0] and f[-1].

    Parameters
    ----------
    f : ndarray, shape (n,)
        Frequency lines, Hz, positive and increasing (f[0] and f[-1] set the scaling).
    hf : ndarray of complex, shape (n,)
        Measured force-channel FRF on those lines (e.g. N/V).
    model : Tf
        The position model whose denominator (descending coefficients in s, rad/s, no leading
        zero) and ``delay_s`` (s) are kept.
    w : ndarray, shape (n,)
        Non-negative weight of each line.

    Returns
    -------
    Tf
        ``N_f / D`` with ``model``'s denominator and delay, the numerator of the same degree
        (coefficients in s, descending).
    """
    den, delay = model.den, model.delay_s
    wn = 2 * np.pi * math.sqrt(f[0] * f[-1])
    x = 2j * np.pi * f / wn
    n = den.size - 1
    d_scaled = den * wn ** np.arange(n, -1, -1)  # den(s) = sum a_k s^k -> in x
    dx = np.polyval(d_scaled, x)
    target = hf * np.exp(2j * np.pi * f * delay) * dx
    V = np.vander(x, n + 1) * w[:, None]
    A = np.vstack([V.real, V.imag])
    b = np.concatenate([(target * w).real, (target * w).imag])
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    return Tf(coef / wn ** np.arange(n, -1, -1), den, delay)
