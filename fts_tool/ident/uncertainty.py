"""Parameter covariance of a rational fit and what follows from it.

The model is taken in zero-pole-gain form (Re, Im of each upper pole and zero, the real
ones, and log k), the form that is stored; the weighted residual is r = w (H - M) with
w = 1/sigma. The linearised covariance
is cov = s^2 (J^T J)^-1 with s^2 = ||r||^2 / (2 m - n_par) (Pintelon & Schoukens, Sec. 7; the
same as MATLAB's ``tfest``/``ssest``). It is propagated by the delta method to each mode's
natural frequency |p|/2 pi and damping -Re p/|p|, and to the model magnitude per line (the
confidence band of the Bode plot).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .vectfit import PoleResidue

__all__ = ["RationalUncertainty", "rational_uncertainty", "partial_fractions"]


@dataclass(frozen=True)
class RationalUncertainty:
    """Modes (f_hz, zeta with 1-sigma std), and the model magnitude std per line, dB."""

    modes: list[dict[str, float]]
    mag_std_db: NDArray[np.float64]
    scale: float  # s, the residual standard deviation of the weighted fit


def partial_fractions(zeros: NDArray[np.complex128], poles: NDArray[np.complex128],
                      k: float, proper: bool) -> PoleResidue | None:
    """The zero-pole-gain model as poles, real residue coefficients and constant (simple
    poles); None when two poles coincide (the residues are then not defined).

    The poles are taken as the upper-half-plane ones (sorted by magnitude), their conjugates
    and the real ones (sorted); the lower-half-plane poles given must be those conjugates
    (within 1e-9 of the largest pole's magnitude).

    Parameters
    ----------
    zeros : ndarray of complex
        Zeros, rad/s; no more than there are poles (else None is returned).
    poles : ndarray of complex
        Poles, rad/s, conjugate-symmetric (else None is returned).
    k : float
        Gain of the zero-pole-gain form.
    proper : bool
        Whether the model has a constant term: with as many zeros as poles it must be True
        (``d = k``; False would lose the constant, and None is returned); ignored (``d = 0``)
        when there are fewer zeros.

    Returns
    -------
    PoleResidue or None
        ``poles`` in the basis order of :func:`~fts_tool.ident.vectfit.vf_basis`, coefficients
        ``c`` (Re and Im of each upper pole's residue, then each real pole's), constant ``d``
        and ``proper = d != 0``; None when the poles are not conjugate-symmetric or two of
        them coincide (relative distance below 1e-9), when the zeros outnumber the poles, or
        when they are as many and ``proper`` is False.
    """
    if len(zeros) > len(poles) or (len(zeros) == len(poles) and not proper):
        return None  # no pole-residue form, or one that would lose the constant term k
    up = poles[poles.imag > 0]
    up = up[np.argsort(np.abs(up))]
    re = np.sort(poles[poles.imag == 0].real) + 0j
    ordered = np.concatenate([up, np.conj(up), re])
    if ordered.size != poles.size:
        return None
    tol = 1e-9 * max(np.max(np.abs(ordered)), 1e-300) if ordered.size else 0.0
    if up.size:
        # the lower poles are the upper ones' conjugates (they were only counted, so any
        # set with as many lower as upper poles was taken for a symmetric one)
        gap = np.abs(up[:, None] - np.conj(poles[poles.imag < 0])[None, :])
        if np.max(np.min(gap, axis=1)) > tol or np.max(np.min(gap, axis=0)) > tol:
            return None
    dist = np.abs(ordered[:, None] - ordered[None, :])
    dist[np.diag_indices(ordered.size)] = np.inf
    if ordered.size > 1 and np.min(dist) < tol:
        return None
    c: list[float] = []
    for a in np.concatenate([up, re]):
        r = complex(k)
        others = ordered[ordered != a]
        for i in range(max(len(zeros), len(others))):  # interleaved: no overflow
            if i < len(zeros):
                r *= a - zeros[i]
            if i < len(others):
                r /= a - others[i]
        if a.imag > 0:
            c += [r.real, r.imag]  # the basis pair with (c1, c2) has residue c1 + j c2 at a
        else:
            c.append(r.real)
    d = float(k) if proper and len(zeros) == len(poles) else 0.0
    return PoleResidue(ordered, np.array(c), d, d != 0.0)


def _pair_columns(s: NDArray[np.complex128], roots: NDArray[np.complex128], sign: float
                  ) -> tuple[list[NDArray[np.complex128]], list[complex]]:
    """d log M / d(Re a, Im a) of each upper root a (with its conjugate) and d/d a of each
    real root; ``sign`` -1 for poles, +1 for zeros."""
    cols: list[NDArray[np.complex128]] = []
    up = roots[roots.imag > 0]
    for a in up:
        g1, g2 = 1 / (s - a), 1 / (s - np.conj(a))
        cols += [-sign * (g1 + g2), -sign * 1j * (g1 - g2)]
    for a in roots[roots.imag == 0]:
        cols.append(-sign / (s - a))
    return cols, list(up)


def rational_uncertainty(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
                         w: NDArray[np.float64], model: NDArray[np.complex128],
                         zeros: NDArray[np.complex128], poles: NDArray[np.complex128],
                         ) -> RationalUncertainty | None:
    """Covariance of the weighted fit at its solution in zero-pole-gain parameters (Re, Im of
    each upper pole and zero, the real ones, log k), ``model`` = M at the lines with the
    delay; propagated to the modes and the magnitude; None when singular.

    d M / d p = M / (s - p), d M / d z = -M / (s - z), d M / d log k = M: the family is
    exactly the fitted one, whatever the relative degree.

    Parameters
    ----------
    freq_hz : ndarray, shape (m,)
        Frequency lines, Hz.
    h : ndarray of complex, shape (m,)
        The measured FRF on those lines.
    w : ndarray, shape (m,)
        Weights 1/sigma of the fit's absolute error per line.
    model : ndarray of complex, shape (m,)
        The fitted model's response on those lines, delay included (the delay is not a
        parameter here).
    zeros : ndarray of complex
        The model's zeros, rad/s (conjugate-symmetric).
    poles : ndarray of complex
        The model's poles, rad/s (conjugate-symmetric).

    Returns
    -------
    RationalUncertainty or None
        ``modes``: per upper pole, sorted by frequency, a dict with ``f_hz`` = |p|/2 pi,
        ``zeta`` = -Re p/|p| and their 1-sigma standard deviations ``f_std_hz`` and
        ``zeta_std``; ``mag_std_db``, the 1-sigma of 20 log10 |M| per line, dB, shape (m,);
        ``scale``, the residual standard deviation s. None when there are no more real
        equations (2 m) than parameters, the Jacobian is not finite, has a zero column or is
        singular (smallest singular value below 1e-13 of the largest).
    """
    s = 2j * np.pi * np.asarray(freq_hz, float)
    pole_cols, up = _pair_columns(s, poles, -1.0)
    zero_cols, _ = _pair_columns(s, zeros, 1.0)
    J = np.column_stack(pole_cols + zero_cols + [np.ones(s.size)]) * model[:, None]
    Jw = J * w[:, None]
    Jr = np.vstack([Jw.real, Jw.imag])
    resid = w * (h - model)
    dof = 2 * s.size - Jr.shape[1]
    if dof <= 0 or not np.all(np.isfinite(Jr)):
        return None
    s2 = float(np.sum(np.abs(resid) ** 2) / dof)
    col = np.linalg.norm(Jr, axis=0)
    if np.any(col == 0):
        return None
    try:
        _, sv, vt = np.linalg.svd(Jr / col, full_matrices=False)
    except np.linalg.LinAlgError:
        return None
    if sv[-1] <= 1e-13 * sv[0]:
        return None
    cov = s2 * ((vt.T / sv**2) @ vt) / np.outer(col, col)
    return RationalUncertainty(_modes(np.array(up), cov), _mag_std(J, cov, model),
                               float(np.sqrt(s2)))


def _modes(up: NDArray[np.complex128], cov: NDArray[np.float64]) -> list[dict[str, float]]:
    out = []
    for i, a in enumerate(up):
        C = cov[2 * i:2 * i + 2, 2 * i:2 * i + 2]
        m = abs(a)
        g_f = np.array([a.real, a.imag]) / m / (2 * np.pi)
        g_z = np.array([-a.imag**2, a.real * a.imag]) / m**3
        out.append({"f_hz": m / (2 * np.pi), "zeta": -a.real / m,
                    "f_std_hz": float(np.sqrt(max(g_f @ C @ g_f, 0.0))),
                    "zeta_std": float(np.sqrt(max(g_z @ C @ g_z, 0.0)))})
    return sorted(out, key=lambda d: d["f_hz"])


def _mag_std(J: NDArray[np.complex128], cov: NDArray[np.float64],
             model: NDArray[np.complex128]) -> NDArray[np.float64]:
    """1-sigma of 20 log10 |M| per line: d|M| = Re(conj(M) dM) / |M|."""
    mag = np.maximum(np.abs(model), 1e-300)
    g = np.real(np.conj(model)[:, None] * J) / mag[:, None]
    var = np.einsum("ij,jk,ik->i", g, cov, g)
    return 20 / np.log(10) * np.sqrt(np.maximum(var, 0.0)) / mag
