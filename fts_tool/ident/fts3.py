"""Fit of the FTS paper's Eq. 8 with a pure delay to a frequency response.

``fts3`` (FTS paper Eq. 8 with a pure delay):
    P(s) = eps w0^2 exp(-s T) / ((1 + tau s)(s^2 + 2 zeta w0 s + w0^2))
Start: peak picking (f0 from the refined magnitude peak, zeta from the half-power width, eps
from the low-frequency magnitude), then a grid search of tau and T on the phase below the
resonance. Then nonlinear least squares (``scipy.optimize.least_squares``) on the complex
logarithmic error log(P/H) (magnitude in nepers, phase in rad), weighted by 1/sigma per line
(sigma from the coherence or the between-period noise). Parameter standard deviations come from
the Jacobian, cov = s^2 (J^T J)^-1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .quality import FitQuality, fit_quality

__all__ = ["Fts3Fit", "fit_fts3", "fts3_response"]


def fts3_response(freq_hz: NDArray[np.float64], gain: float, f0: float, zeta: float, tau: float,
                  delay: float) -> NDArray[np.complex128]:
    """Eq. 8 with a pure delay at ``freq_hz`` (Hz).

    P(j w) = gain w0^2 exp(-j w T) / ((1 + tau j w)((j w)^2 + 2 zeta w0 j w + w0^2)), with
    w = 2 pi f and w0 = 2 pi f0.

    Parameters
    ----------
    freq_hz : ndarray
        Frequencies, Hz (any shape).
    gain : float
        Static gain eps, output per input in SI units (e.g. m/V).
    f0 : float
        Natural frequency of the mode, Hz.
    zeta : float
        Damping ratio of the mode (dimensionless).
    tau : float
        Time constant of the first-order lag, s.
    delay : float
        Pure delay T, s.

    Returns
    -------
    ndarray of complex
        P at each frequency, same shape as ``freq_hz``.
    """
    s = 2j * np.pi * freq_hz
    w0 = 2 * np.pi * f0
    return gain * w0**2 * np.exp(-s * delay) / ((1 + tau * s) * (s**2 + 2 * zeta * w0 * s
                                                               + w0**2))


@dataclass
class Fts3Fit:
    """Eq. 8 parameters, their standard deviations and the fit quality."""

    gain: float
    f0_hz: float
    zeta: float
    tau_s: float
    delay_s: float
    std: dict[str, float]
    quality: FitQuality
    warnings: list[str] = field(default_factory=list)

    def response(self, freq_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        """The fitted model at ``freq_hz`` (Hz)."""
        return fts3_response(freq_hz, self.gain, self.f0_hz, self.zeta, self.tau_s,
                             self.delay_s)


def _peak(freq: NDArray[np.float64], h: NDArray[np.complex128]) -> tuple[float, float, float]:
    mag = np.abs(h)
    i = int(np.argmax(mag))
    f0 = freq[i]
    if 0 < i < freq.size - 1:  # parabolic refinement of log|H| in log f
        x = np.log(freq[i - 1:i + 2])
        yv = np.log(mag[i - 1:i + 2])
        a, b, _ = np.polyfit(x, yv, 2)
        if a < 0:
            f0 = float(np.exp(np.clip(-b / (2 * a), x[0], x[2])))
    half = mag[i] / math.sqrt(2)
    lo = np.flatnonzero(mag[:i] < half)
    hi = np.flatnonzero(mag[i:] < half)
    if lo.size and hi.size:
        f1 = np.interp(half, [mag[lo[-1]], mag[lo[-1] + 1]], [freq[lo[-1]], freq[lo[-1] + 1]])
        j = i + hi[0]
        f2 = np.interp(half, [mag[j], mag[j - 1]], [freq[j], freq[j - 1]])
        zeta = max((f2 - f1) / (2 * f0), 1e-4)
    else:
        zeta = float("nan")
    return float(f0), float(zeta), float(mag[i])


def _phase_start(f: NDArray[np.float64], h: NDArray[np.complex128], w: NDArray[np.float64],
                 f0: float, zeta: float, estimate_delay: bool) -> tuple[float, float]:
    """tau and the delay from the phase below the resonance (grid search)."""
    sel = f < 0.8 * f0
    if np.count_nonzero(sel) < 4:
        sel = f < f0
    idx = np.flatnonzero(sel)
    sel = idx[np.unique(np.linspace(0, idx.size - 1, min(idx.size, 200)).astype(int))]
    ph_meas = np.unwrap(np.angle(h[sel]))
    s = 2j * np.pi * f[sel]
    w0 = 2 * np.pi * f0
    ph_res = np.unwrap(np.angle(w0**2 / (s**2 + 2 * zeta * w0 * s + w0**2)))
    taus = np.concatenate([[0.0], np.geomspace(1e-3 / w0, 100 / w0, 120)])
    delays = np.linspace(0, 2.0 / (f0 * 4), 81) if estimate_delay else np.array([0.0])
    # The whole (tau, delay) grid at once; residual r[i, j, :] for taus[i], delays[j].
    wf = 2 * np.pi * f[sel]
    base = ph_res[None, :] - np.arctan(wf[None, :] * taus[:, None])
    r = ph_meas - (base[:, None, :] - wf[None, None, :] * delays[None, :, None])
    r -= 2 * np.pi * np.round(np.median(r, axis=-1, keepdims=True) / (2 * np.pi))
    cost = np.sum((w[sel] * r) ** 2, axis=-1)
    cost[~np.isfinite(cost)] = np.inf
    # argmin takes the first minimum in (tau, delay) order, as a scan with a strict < would
    i, j = np.unravel_index(int(np.argmin(cost)), cost.shape)
    return float(taus[i]), float(delays[j])


@dataclass(frozen=True)
class _Problem:
    """The NLS of Eq. 8 in x = (log |eps|, log f0, log zeta, tau w0, T w0): residual and its
    exact Jacobian (``w0`` the start's angular frequency, fixed)."""

    f: NDArray[np.float64]
    h: NDArray[np.complex128]
    w: NDArray[np.float64]
    w0: float
    sign: float
    estimate_delay: bool

    def unpack(self, x: NDArray[np.float64]) -> tuple[float, float, float, float, float]:
        return (self.sign * math.exp(x[0]), math.exp(x[1]), math.exp(x[2]), x[3] / self.w0,
                (x[4] / self.w0) if self.estimate_delay else 0.0)

    def resid(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        m = fts3_response(self.f, *self.unpack(x))
        d = np.log(m / self.h).real + 1j * np.angle(m / self.h)
        return np.concatenate([self.w * d.real, self.w * d.imag])

    def jac(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        # d log P / d x, exact: log P = log eps + 2 log w + log e^{-sT} - log(1 + tau s)
        # - log(s^2 + 2 zeta w s + w^2), w = 2 pi e^{x1}, zeta = e^{x2}, tau, T = x3, x4 / w0
        _, f0, zeta, tau, _ = self.unpack(x)
        s = 2j * np.pi * self.f
        w = 2 * np.pi * f0
        den = s**2 + 2 * zeta * w * s + w**2
        cols = [np.ones(s.size, complex), 2 - (2 * zeta * w * s + 2 * w**2) / den,
                -(2 * zeta * w * s) / den, -(s / self.w0) / (1 + tau * s),
                -s / self.w0 if self.estimate_delay else np.zeros(s.size, complex)]
        J = np.column_stack(cols)
        return np.vstack([self.w[:, None] * J.real, self.w[:, None] * J.imag])


def _std(res: object, p: _Problem, warnings: list[str]) -> dict[str, float]:
    """1-sigma of the parameters from the Jacobian at the optimum, cov = s^2 (J^T J)^-1."""
    J, fun, x = res.jac, res.fun, res.x  # type: ignore[attr-defined]
    gain, f0, zeta, _, _ = p.unpack(x)
    s2 = float(np.sum(fun**2) / max(fun.size - x.size, 1))
    free = [0, 1, 2, 3] + ([4] if p.estimate_delay else [])
    try:
        sd = np.sqrt(np.maximum(np.diag(np.linalg.inv(J[:, free].T @ J[:, free]) * s2), 0))
    except np.linalg.LinAlgError:
        sd = np.full(len(free), np.nan)
        warnings.append("parameter covariance is singular: some parameters are not identifiable "
                        "from this band")
    std = {"gain": abs(gain) * sd[0], "f0_hz": f0 * sd[1], "zeta": zeta * sd[2],
           "tau_s": sd[3] / p.w0}
    if p.estimate_delay:
        std["delay_s"] = sd[4] / p.w0
    return std


def fit_fts3(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
             weights: NDArray[np.float64] | None = None, *, estimate_delay: bool = True,
             max_nfev: int = 300) -> Fts3Fit:
    """Fit Eq. 8 (+ delay) to a measured FRF; see the module docstring.

    Parameters
    ----------
    freq_hz : (n,) ndarray, Hz
    h : (n,) ndarray
        The measured FRF.
    weights : (n,) ndarray, optional
        Weights of the log error per line (|H|/sigma; ones when omitted).
    estimate_delay : bool
        Fit the pure delay (else it is 0).
    max_nfev : int
        At most this many residual evaluations.

    Returns
    -------
    Fts3Fit

    Raises
    ------
    InputError
        Fewer than 8 lines, or a band whose magnitude peaks at its edge.
    """
    from scipy.optimize import least_squares

    f = np.asarray(freq_hz, float)
    w = np.ones(f.size) if weights is None else np.asarray(weights, float)
    # weights of unit size: least_squares' gtol is absolute, so weights |H| of 1e-6 m/V
    # (the absolute error's) had it stop at the first step
    w = w / np.max(w)
    warnings: list[str] = []
    if f.size < 8:
        raise InputError(f"expected at least 8 frequency lines to fit, found {f.size}",
                         where="fit")
    good = w >= np.percentile(w, 25)  # start values from the well-determined lines only
    fg, hg = f[good], h[good]
    f0, zeta, peak = _peak(fg, hg)
    if not (f[0] < f0 < f[-1]) or np.argmax(np.abs(h)) in (0, f.size - 1):
        raise InputError(f"the band {f[0]:g}-{f[-1]:g} Hz does not contain the resonance "
                         "(the magnitude peaks at its edge)", where="${fmin}/${fmax}",
                         hint="widen the band to cover f0")
    low = fg < 0.3 * f0
    gain = float(np.median(np.abs(hg[low]))) if np.any(low) else float(np.abs(hg[0]))
    if math.isnan(zeta):
        zeta = max(gain / (2 * peak), 1e-4)
    tau0, T0 = _phase_start(f, h, w, f0, zeta, estimate_delay)
    w0 = 2 * np.pi * f0
    lowest = hg[: max(3, int(np.count_nonzero(low)))]
    sign = 1.0 if np.median(np.real(lowest)) >= 0 else -1.0
    prob = _Problem(f, np.asarray(h, complex), w, w0, sign, estimate_delay)
    x0 = np.array([math.log(gain), math.log(f0), math.log(zeta), tau0 * w0,
                   T0 * w0 if estimate_delay else 0.0])
    # the gain within 1e+-20 of its start: a wild trial step must not overflow exp()
    lb = np.array([x0[0] - 46.0, math.log(f[0]), math.log(1e-5), 0.0, 0.0])
    ub = np.array([x0[0] + 46.0, math.log(f[-1]), math.log(2.0), 1e4, 50.0])
    x0 = np.clip(x0, lb + 1e-12, ub - 1e-12)
    # without the delay its parameter is left out, not boxed in [-1e-12, 1e-12]: so narrow a
    # box distorted the trust region's scaling (200 steps fell 1e6 short of convergence)
    n = 5 if estimate_delay else 4
    res = least_squares(lambda v: prob.resid(np.append(v, x0[4:])[:5]), x0[:n],
                        jac=lambda v: prob.jac(np.append(v, x0[4:])[:5])[:, :n],
                        bounds=(lb[:n], ub[:n]), x_scale="jac", method="trf", xtol=1e-12,
                        ftol=1e-12, gtol=1e-12, max_nfev=max_nfev)
    if not estimate_delay:
        res.x = np.append(res.x, 0.0)
        res.jac = np.hstack([res.jac, np.zeros((res.jac.shape[0], 1))])
    gain_, f0_, zeta_, tau_, T_ = prob.unpack(res.x)
    std = _std(res, prob, warnings)
    if res.status == 0:
        warnings.append(f"the Eq. 8 fit did not converge in {res.nfev} steps: the data are "
                        "not a single resonance")
    if tau_ == 0.0 or abs(res.x[3]) < 1e-9:
        warnings.append("tau is at its bound 0: the band shows no amplifier pole")
    quality = fit_quality(h, fts3_response(f, gain_, f0_, zeta_, tau_, T_))
    return Fts3Fit(gain_, f0_, zeta_, tau_, T_, std, quality, warnings)
