"""Rational fits: Sanathanan-Koerner + NLS in zero-pole form.

``rational``: Sanathanan-Koerner iterations (linearised least squares with the previous
denominator as weight) in the normalised variable s/w_n for given numerator/denominator orders,
refined by NLS; for many poles, vector fitting (Gustavsen & Semlyen 1999, relaxed) in
pole-residue form. Unstable poles are reflected into the left half-plane; poles at or near the
origin (rigid-body modes) are allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..lti import roots
from .quality import FitQuality, fit_quality

__all__ = ["RationalFit", "fit_rational", "eval_zpk", "reflect", "conj_pairs"]


@dataclass
class RationalFit:
    """A rational fit in zero-pole form (and polynomials), with its quality."""

    num: NDArray[np.float64]
    den: NDArray[np.float64]
    delay_s: float
    poles: NDArray[np.complex128]
    zeros: NDArray[np.complex128]
    quality: FitQuality
    method: str
    warnings: list[str] = field(default_factory=list)
    order_scan: list[dict[str, float]] = field(default_factory=list)
    residues: tuple[NDArray[np.complex128], NDArray[np.float64], float] | None = None
    gain: float | None = None
    pole_residue: Any = None  # vectfit.PoleResidue of a vector fit
    modes: list[dict[str, float]] = field(default_factory=list)
    mag_std_db: NDArray[np.float64] | None = None
    validation_nrmse: float | None = None
    notes: list[str] = field(default_factory=list)

    def response(self, freq_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        """The fitted model at ``freq_hz`` (Hz), delay included."""
        return eval_zpk(self.zeros, self.poles, self.k, 2j * np.pi * np.asarray(freq_hz)) * \
            np.exp(-2j * np.pi * np.asarray(freq_hz) * self.delay_s)

    @property
    def k(self) -> float:
        """Gain of the zero-pole-gain form."""
        return float(self.gain) if self.gain is not None else float(self.num[0] / self.den[0])


def eval_zpk(z: NDArray[np.complex128], p: NDArray[np.complex128], k: float,
             s: ArrayLike) -> NDArray[np.complex128]:
    """k prod(s - z) / prod(s - p) at the points ``s`` (factors interleaved, so that 40
    zeros and poles at 1e5 rad/s neither overflow nor underflow).

    Parameters
    ----------
    z : ndarray of complex
        Zeros, rad/s (any number, may be empty).
    p : ndarray of complex
        Poles, rad/s.
    k : float
        Gain of the zero-pole-gain form (the ratio of the leading coefficients).
    s : array_like of complex
        Points of the Laplace variable, rad/s (``2j * pi * f`` for frequencies f in Hz); any
        shape.

    Returns
    -------
    ndarray of complex
        The rational function at ``s``, same shape as ``s``; no delay.
    """
    s = np.asarray(s, dtype=complex)
    out = np.full(s.shape, k, dtype=complex)
    nz, np_ = len(z), len(p)
    for i in range(max(nz, np_)):
        if i < nz:
            out *= s - z[i]
        if i < np_:
            out /= s - p[i]
    return out


def reflect(poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Stable poles: reflect Re > 0 into the left half-plane (poles at 0 stay).

    Parameters
    ----------
    poles : ndarray of complex
        Poles, rad/s.

    Returns
    -------
    ndarray of complex
        The poles with the real part of each one with Re > 0 negated (imaginary parts kept;
        poles with Re <= 0, those on the imaginary axis included, unchanged), same order.
    """
    return np.where(poles.real > 0, -poles.real + 1j * poles.imag, poles)


def conj_pairs(r: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Make a root set exactly conjugate-symmetric (real polynomial).

    Parameters
    ----------
    r : ndarray of complex
        Roots (e.g. poles in rad/s) that are conjugate-symmetric up to rounding.

    Returns
    -------
    ndarray of complex
        The roots of the real part of the monic polynomial with roots ``r`` (so the
        complex ones come in exact conjugate pairs); the order may differ from ``r``. An empty
        ``r`` is returned as is.
    """
    return roots(np.real(np.poly(r))) if r.size else r


def fit_rational(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
                 weights: NDArray[np.float64] | None = None, *, n_poles: int, n_zeros: int,
                 delay_s: float = 0.0, iterations: int = 30, refine: bool = True,
                 rel_weights: NDArray[np.float64] | None = None) -> RationalFit:
    """Sanathanan-Koerner fit of num (degree n_zeros) / den (degree n_poles) with the
    absolute error weighted by ``weights`` (1/sigma), then NLS on the complex log error
    weighted by ``rel_weights`` (|H|/sigma; default ``weights``).

    The iterations work in s/w_n, w_n = 2 pi sqrt(f[0] f[-1]), with the denominator monic in
    its highest power. Unstable poles are reflected into the left half-plane
    (:func:`reflect`; zeros are not); the gain is the weighted least-squares one for those
    poles and zeros. The NLS result is kept only when it lowers the weighted relative error.

    Parameters
    ----------
    freq_hz : ndarray, shape (n,)
        Frequency lines, Hz, positive and increasing.
    h : ndarray of complex, shape (n,)
        The measured FRF on those lines (SI units), delay included.
    weights : ndarray, shape (n,), optional
        Weight of the absolute error per line (1/sigma); None: ones.
    n_poles : int
        Denominator degree, at least 1.
    n_zeros : int
        Numerator degree, at most ``n_poles``.
    delay_s : float, optional
        A known pure delay, s: taken out of the data before the fit and kept in the model.
    iterations : int, optional
        Most Sanathanan-Koerner iterations (they stop when the denominator no longer changes,
        relative tolerance 1e-10).
    refine : bool, optional
        Whether to refine by NLS (Levenberg-Marquardt, at most 300 evaluations).
    rel_weights : ndarray, shape (n,), optional
        Weights of the NLS's complex log error per line (|H|/sigma); None: ``weights``.

    Returns
    -------
    RationalFit
        Zeros, poles (rad/s), gain and polynomials in s, the delay, the quality against ``h``
        (delay in the model), and ``method`` (``"sanathanan-koerner"``, ``"+nls"`` when the
        refinement was kept).

    Raises
    ------
    InputError
        ``n_zeros > n_poles``, ``n_poles < 1``, or fewer than ``n_poles + n_zeros + 2`` lines.
    """
    if n_zeros > n_poles:
        raise InputError(f"expected no more zeros than poles, found {n_zeros} > {n_poles}",
                         where="${n_zeros}")
    if n_poles < 1:
        raise InputError(f"expected at least 1 pole, found {n_poles}", where="${n_poles}")
    f = np.asarray(freq_hz, float)
    if f.size < n_poles + n_zeros + 2:
        raise InputError(f"{f.size} lines cannot support {n_poles} poles and {n_zeros} zeros",
                         where="fit")
    w = np.ones(f.size) if weights is None else np.asarray(weights, float)
    wl = w if rel_weights is None else np.asarray(rel_weights, float)  # the NLS weights
    hd = h * np.exp(2j * np.pi * f * delay_s)  # remove a known delay
    wn = 2 * np.pi * math.sqrt(f[0] * f[-1])
    x = 2j * np.pi * f / wn  # normalised s
    vn = np.vander(x, n_zeros + 1, increasing=True)
    vd = np.vander(x, n_poles + 1, increasing=True)
    den_w = np.ones(f.size, complex)
    a, b = np.zeros(n_poles + 1), np.zeros(n_zeros + 1)
    for _ in range(iterations):
        # N(x) - H D(x) = 0 with D monic in the highest power, weighted by w/|D_prev|
        ww = (w / np.abs(den_w))[:, None]
        A = np.hstack([vn, -hd[:, None] * vd[:, :-1]]) * ww
        rhs = (hd * vd[:, -1]) * ww[:, 0]
        Ar = np.vstack([A.real, A.imag])
        br = np.concatenate([rhs.real, rhs.imag])
        col = np.linalg.norm(Ar, axis=0)
        col[col == 0] = 1
        sol, *_ = np.linalg.lstsq(Ar / col, br, rcond=None)
        sol /= col
        b = sol[:n_zeros + 1]
        a = np.concatenate([sol[n_zeros + 1:], [1.0]])
        new = vd @ a
        if np.allclose(new, den_w, rtol=1e-10):
            break
        den_w = new
    poles = conj_pairs(reflect(roots(a[::-1]))) * wn
    zeros = roots(b[::-1]) * wn if n_zeros else np.zeros(0, complex)
    s = np.asarray(2j * np.pi * f, dtype=complex)
    k0 = np.sum(w**2 * hd * np.conj(eval_zpk(zeros, poles, 1.0, s))) / np.sum(
        w**2 * np.abs(eval_zpk(zeros, poles, 1.0, s)) ** 2)
    k = float(np.real(k0))
    method = "sanathanan-koerner"
    if refine:
        refined = _nls(s, hd, wl, zeros, poles, k)
        if refined is not None:
            zeros, poles, k = refined
            method += "+nls"
    return _rational_result(f, h, zeros, poles, k, delay_s, method)


def _nls(s: NDArray[np.complex128], hd: NDArray[np.complex128], wl: NDArray[np.float64],
         zeros: NDArray[np.complex128], poles: NDArray[np.complex128], k: float
         ) -> tuple[NDArray[np.complex128], NDArray[np.complex128], float] | None:
    """NLS on (log k, poles, zeros), roots parametrised by real pairs of quadratic factors, on
    the complex log error weighted by ``wl``; the refined (zeros, poles, k), or None when it
    does not lower the weighted relative error (or fails)."""
    from scipy.optimize import least_squares

    zp, pp = _to_params(zeros), _to_params(poles)
    nz = len(zp)
    wl = wl / np.max(wl)  # unit-size weights: the stopping tests are absolute

    def model(v: NDArray[np.float64]) -> NDArray[np.complex128]:
        return eval_zpk(_from_params(v[1:1 + nz], zeros), _from_params(v[1 + nz:], poles),
                        np.sign(k) * math.exp(v[0]), s)

    def resid(v: NDArray[np.float64]) -> NDArray[np.float64]:
        r = np.log(model(v) / hd)  # log|M/H| + j arg(M/H), the angle in (-pi, pi]
        return np.concatenate([wl * r.real, wl * r.imag])

    def jac(v: NDArray[np.float64]) -> NDArray[np.float64]:
        # d log M / d(parameters), exact: log M = log k + sum log(s - z) - sum log(s - p)
        cols = [np.ones(s.size, complex), *_dlog_droots(v[1:1 + nz], zeros, s, -1.0),
                *_dlog_droots(v[1 + nz:], poles, s, 1.0)]
        J = np.column_stack(cols)
        return np.vstack([wl[:, None] * J.real, wl[:, None] * J.imag])

    v0 = np.concatenate([[math.log(abs(k))], zp, pp])
    try:
        # a few hundred Levenberg-Marquardt steps: from the linearised start the optimum is
        # near, and a run to 1e-12 on noisy data spent thousands of steps for nothing
        sol = least_squares(resid, v0, jac=jac, method="lm", xtol=1e-10, ftol=1e-10,
                            max_nfev=300)
    except (ValueError, OverflowError, FloatingPointError, np.linalg.LinAlgError):
        return None  # the NLS left the representable range: keep the linear fit
    before = np.linalg.norm(wl * (k * eval_zpk(zeros, poles, 1.0, s) - hd) / np.abs(hd))
    if np.linalg.norm(wl * (model(sol.x) - hd) / np.abs(hd)) > before:
        return None
    return (_from_params(sol.x[1:1 + nz], zeros),
            conj_pairs(reflect(_from_params(sol.x[1 + nz:], poles))),
            float(np.sign(k) * math.exp(sol.x[0])))


def _to_params(roots: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Roots as (re, im) of the upper-half-plane ones and reals, in a fixed order."""
    out = []
    for r in sorted(roots, key=lambda z: (abs(z.imag) < 1e-12 * max(1, abs(z)), abs(z))):
        if r.imag > 1e-12 * max(1, abs(r)):
            out += [r.real, r.imag]
        elif abs(r.imag) <= 1e-12 * max(1, abs(r)):
            out.append(r.real)
    return np.array(out, float)


def _dlog_droots(v: NDArray[np.float64], like: NDArray[np.complex128], s: NDArray[np.complex128],
                 sign: float) -> list[NDArray[np.complex128]]:
    """Columns d/dv of ``sign`` * sum log(s - r) over the roots r = :func:`_from_params` (v):
    ``sign`` = -1 for zeros (log M holds + log(s - z)), +1 for poles. A pair (a, b) is
    r = a +/- jb: d/da = sign (1/(s - r) + 1/(s - r*)), d/db = sign j (1/(s - r) - 1/(s - r*))."""
    n_cplx = int(np.sum(like.imag > 1e-12 * np.maximum(1, np.abs(like))))
    cols: list[NDArray[np.complex128]] = []
    for i in range(n_cplx):
        r = complex(v[2 * i], v[2 * i + 1])
        g, gc = 1.0 / (s - r), 1.0 / (s - np.conj(r))
        cols += [sign * (g + gc), sign * 1j * (g - gc)]
    cols += [sign / (s - x) for x in v[2 * n_cplx:]]
    return cols


def _from_params(v: NDArray[np.float64], like: NDArray[np.complex128]) -> NDArray[np.complex128]:
    n_cplx = int(np.sum(like.imag > 1e-12 * np.maximum(1, np.abs(like))))
    out: list[complex] = []
    i = 0
    for _ in range(n_cplx):
        out += [complex(v[i], v[i + 1]), complex(v[i], -v[i + 1])]
        i += 2
    out += [complex(x) for x in v[i:]]
    return np.array(out, complex)


def _rational_result(f: NDArray[np.float64], h: NDArray[np.complex128],
                     zeros: NDArray[np.complex128], poles: NDArray[np.complex128], k: float,
                     delay_s: float, method: str) -> RationalFit:
    num = k * np.real(np.poly(zeros)) if zeros.size else np.array([k])
    den = np.real(np.poly(poles))
    model = eval_zpk(zeros, poles, k, 2j * np.pi * f) * np.exp(-2j * np.pi * f * delay_s)
    return RationalFit(num, den, delay_s, poles, zeros, fit_quality(h, model), method, gain=k)
