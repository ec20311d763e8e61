"""Model fitting to a frequency response.

``fts3`` (FTS paper Eq. 8 with a pure delay):
    P(s) = eps w0^2 exp(-s T) / ((1 + tau s)(s^2 + 2 zeta w0 s + w0^2))
Start: peak picking (f0 from the refined magnitude peak, zeta from the half-power width, eps
from the low-frequency magnitude), then a grid search of tau and T on the phase below the
resonance. Then nonlinear least squares (``scipy.optimize.least_squares``) on the complex
logarithmic error log(P/H) (magnitude in nepers, phase in rad), weighted by 1/sigma per line
(sigma from the coherence or the between-period noise). Parameter standard deviations come from
the Jacobian, cov = s^2 (J^T J)^-1.

``rational``: Sanathanan-Koerner iterations (linearised least squares with the previous
denominator as weight) in the normalised variable s/w_n for given numerator/denominator orders,
refined by NLS; for many poles, vector fitting (Gustavsen & Semlyen 1999, relaxed) in
pole-residue form. Unstable poles are reflected into the left half-plane; poles at or near the
origin (rigid-body modes) are allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["Fts3Fit", "RationalFit", "fit_fts3", "fit_rational", "vector_fit", "fit_quality",
           "fts3_response", "line_weights"]


def fts3_response(freq_hz: NDArray[np.float64], gain: float, f0: float, zeta: float, tau: float,
                  delay: float) -> NDArray[np.complex128]:
    s = 2j * np.pi * freq_hz
    w0 = 2 * np.pi * f0
    return gain * w0**2 * np.exp(-s * delay) / ((1 + tau * s) * (s**2 + 2 * zeta * w0 * s
                                                               + w0**2))


def fit_quality(h: NDArray[np.complex128], model: NDArray[np.complex128]) -> dict[str, float]:
    """NRMSE = ||H - M|| / ||H|| over the band; max |dB| and |deg| errors."""
    err = h - model
    ratio = model / h
    return {"nrmse": float(np.linalg.norm(err) / np.linalg.norm(h)),
            "max_mag_error_db": float(np.max(np.abs(20 * np.log10(np.abs(ratio))))),
            "max_phase_error_deg": float(np.max(np.abs(np.degrees(np.angle(ratio)))))}


def line_weights(h: NDArray[np.complex128], coherence: NDArray[np.float64] | None,
                 variance: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """1/sigma of the log-FRF per line (sigma_log ~ sigma_H/|H|), floor-limited."""
    if variance is not None:
        rel = np.sqrt(np.maximum(variance, 0)) / np.maximum(np.abs(h), 1e-300)
    elif coherence is not None:
        c = np.clip(coherence, 1e-6, 1 - 1e-9)
        rel = np.sqrt((1 - c) / (2 * c))
    else:
        return np.ones(h.size)
    rel = np.maximum(rel, 1e-4 * np.median(rel) + 1e-12)
    return 1.0 / rel


@dataclass
class Fts3Fit:
    gain: float
    f0_hz: float
    zeta: float
    tau_s: float
    delay_s: float
    std: dict[str, float]
    quality: dict[str, float]
    warnings: list[str] = field(default_factory=list)

    def response(self, freq_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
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


def fit_fts3(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
             weights: NDArray[np.float64] | None = None, *, estimate_delay: bool = True
             ) -> Fts3Fit:
    """Fit Eq. 8 (+ delay) to a measured FRF; see the module docstring."""
    from scipy.optimize import least_squares

    f = np.asarray(freq_hz, float)
    w = np.ones(f.size) if weights is None else np.asarray(weights, float)
    warnings: list[str] = []
    if f.size < 8:
        raise InputError(f"expected at least 8 frequency lines to fit, found {f.size}",
                         where="fit")
    good = w >= np.percentile(w, 25)  # start values from the well-determined lines only
    fg, hg = f[good], h[good]
    f0, zeta, peak = _peak(fg, hg)
    if not (f[0] < f0 < f[-1]) or np.argmax(np.abs(h)) in (0, f.size - 1):
        raise InputError(f"the band {f[0]:g}-{f[-1]:g} Hz does not contain the resonance "
                         "(the magnitude peaks at its edge)", where="--fmin/--fmax",
                         hint="widen the band to cover f0")
    low = fg < 0.3 * f0
    gain = float(np.median(np.abs(hg[low]))) if np.any(low) else float(np.abs(hg[0]))
    if math.isnan(zeta):
        zeta = max(gain / (2 * peak), 1e-4)
    # tau and delay from the phase below the resonance (grid search)
    sel = f < 0.8 * f0
    if np.count_nonzero(sel) < 4:
        sel = f < f0
    ph_meas = np.unwrap(np.angle(h[sel]))
    s = 2j * np.pi * f[sel]
    w0 = 2 * np.pi * f0
    ph_res = np.unwrap(np.angle(w0**2 / (s**2 + 2 * zeta * w0 * s + w0**2)))
    best = (np.inf, 0.0, 0.0)
    taus = np.concatenate([[0.0], np.geomspace(1e-3 / w0, 100 / w0, 120)])
    delays = np.linspace(0, 2.0 / (f0 * 4), 81) if estimate_delay else np.array([0.0])
    for tau in taus:
        base = ph_res - np.arctan(2 * np.pi * f[sel] * tau)
        for T in delays:
            r = ph_meas - (base - 2 * np.pi * f[sel] * T)
            r -= 2 * np.pi * np.round(np.median(r) / (2 * np.pi))
            cost = float(np.sum((w[sel] * r) ** 2))
            if cost < best[0]:
                best = (cost, tau, T)
    _, tau0, T0 = best

    lowest = hg[: max(3, int(np.count_nonzero(low)))]
    sign = 1.0 if np.median(np.real(lowest)) >= 0 else -1.0

    def unpack(x: NDArray[np.float64]) -> tuple[float, float, float, float, float]:
        return (sign * math.exp(x[0]), math.exp(x[1]), math.exp(x[2]), x[3] / w0,
                (x[4] / w0) if estimate_delay else 0.0)

    def resid(x: NDArray[np.float64]) -> NDArray[np.float64]:
        m = fts3_response(f, *unpack(x))
        d = np.log(m / h)
        d = d.real + 1j * (np.angle(m / h))
        return np.concatenate([w * d.real, w * d.imag])

    x0 = np.array([math.log(gain), math.log(f0), math.log(zeta), tau0 * w0,
                   T0 * w0 if estimate_delay else 0.0])
    lb = [-np.inf, math.log(f[0]), math.log(1e-5), 0.0, 0.0 if estimate_delay else -1e-12]
    ub = [np.inf, math.log(f[-1]), math.log(2.0), 1e4, 50.0 if estimate_delay else 1e-12]
    x0 = np.clip(x0, np.array(lb) + 1e-12, np.array(ub) - 1e-12)
    res = least_squares(resid, x0, bounds=(lb, ub), x_scale="jac", method="trf",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    gain_, f0_, zeta_, tau_, T_ = unpack(res.x)
    J = res.jac
    dof = max(res.fun.size - res.x.size, 1)
    s2 = float(np.sum(res.fun**2) / dof)
    free = [0, 1, 2, 3] + ([4] if estimate_delay else [])
    try:
        cov = np.linalg.inv(J[:, free].T @ J[:, free]) * s2
        sd = np.sqrt(np.maximum(np.diag(cov), 0))
    except np.linalg.LinAlgError:
        sd = np.full(len(free), np.nan)
        warnings.append("parameter covariance is singular: some parameters are not identifiable "
                        "from this band")
    std = {"gain": abs(gain_) * sd[0], "f0_hz": f0_ * sd[1], "zeta": zeta_ * sd[2],
           "tau_s": sd[3] / w0}
    if estimate_delay:
        std["delay_s"] = sd[4] / w0
    if tau_ == 0.0 or abs(res.x[3]) < 1e-9:
        warnings.append("tau is at its bound 0: the band shows no amplifier pole")
    quality = fit_quality(h, fts3_response(f, gain_, f0_, zeta_, tau_, T_))
    return Fts3Fit(gain_, f0_, zeta_, tau_, T_, std, quality, warnings)


@dataclass
class RationalFit:
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    delay_s: float
    poles: NDArray[np.complex128]
    zeros: NDArray[np.complex128]
    quality: dict[str, float]
    method: str
    warnings: list[str] = field(default_factory=list)
    order_scan: list[dict[str, float]] = field(default_factory=list)

    def response(self, freq_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        return _eval_zpk(self.zeros, self.poles, self._k, 2j * np.pi * np.asarray(freq_hz)) * \
            np.exp(-2j * np.pi * np.asarray(freq_hz) * self.delay_s)

    @property
    def _k(self) -> float:
        return float(self.num[0] / self.den[0])


def _eval_zpk(z: NDArray[np.complex128], p: NDArray[np.complex128], k: float,
              s: NDArray[np.complex128]) -> NDArray[np.complex128]:
    out = np.full(s.shape, k, dtype=complex)
    for zz in z:
        out *= s - zz
    for pp in p:
        out /= s - pp
    return out


def _reflect(poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Stable poles: reflect Re > 0 into the left half-plane (poles at 0 stay)."""
    return np.where(poles.real > 0, -poles.real + 1j * poles.imag, poles)


def _conj_pairs(r: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Make a root set exactly conjugate-symmetric (real polynomial)."""
    return np.roots(np.real(np.poly(r))) if r.size else r


def fit_rational(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
                 weights: NDArray[np.float64] | None = None, *, n_poles: int, n_zeros: int,
                 delay_s: float = 0.0, iterations: int = 30, refine: bool = True
                 ) -> RationalFit:
    """Sanathanan-Koerner fit of num (degree n_zeros) / den (degree n_poles), then NLS."""
    from scipy.optimize import least_squares

    if n_zeros > n_poles:
        raise InputError(f"expected --zeros <= --poles, found {n_zeros} > {n_poles}",
                         where="--zeros")
    if n_poles < 1:
        raise InputError("expected --poles >= 1", where="--poles")
    f = np.asarray(freq_hz, float)
    if f.size < n_poles + n_zeros + 2:
        raise InputError(f"{f.size} lines cannot support {n_poles} poles and {n_zeros} zeros",
                         where="fit")
    w = np.ones(f.size) if weights is None else np.asarray(weights, float)
    hd = h * np.exp(2j * np.pi * f * delay_s)  # remove a known delay
    wn = 2 * np.pi * math.sqrt(f[0] * f[-1])
    x = 2j * np.pi * f / wn  # normalised s
    vn = np.vander(x, n_zeros + 1, increasing=True)
    vd = np.vander(x, n_poles + 1, increasing=True)
    den_w = np.ones(f.size, complex)
    a = np.zeros(n_poles + 1)
    b = np.zeros(n_zeros + 1)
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
    poles = _conj_pairs(_reflect(np.roots(a[::-1]))) * wn
    zeros = np.roots(b[::-1]) * wn if n_zeros else np.array([])
    s = 2j * np.pi * f
    k0 = np.sum(w**2 * hd * np.conj(_eval_zpk(zeros, poles, 1.0, s))) / np.sum(
        w**2 * np.abs(_eval_zpk(zeros, poles, 1.0, s)) ** 2)
    k = float(np.real(k0))
    method = "sanathanan-koerner"
    if refine:
        # NLS on (log k, poles, zeros) parametrised by real pairs of quadratic factors
        zp, pp = _to_params(zeros), _to_params(poles)

        def model(v: NDArray[np.float64]) -> NDArray[np.complex128]:
            nz = len(zp)
            z_ = _from_params(v[1:1 + nz], zeros)
            p_ = _from_params(v[1 + nz:], poles)
            return _eval_zpk(z_, p_, np.sign(k) * math.exp(v[0]), s)

        def resid(v: NDArray[np.float64]) -> NDArray[np.float64]:
            r = np.log(model(v) / hd)
            r = r.real + 1j * np.angle(model(v) / hd)
            return np.concatenate([w * r.real, w * r.imag])

        v0 = np.concatenate([[math.log(abs(k))], zp, pp])
        try:
            sol = least_squares(resid, v0, method="lm", xtol=1e-12, ftol=1e-12, max_nfev=4000)
            cand = model(sol.x)
            if np.linalg.norm(w * (cand - hd) / np.abs(hd)) <= np.linalg.norm(
                    w * (k * _eval_zpk(zeros, poles, 1.0, s) - hd) / np.abs(hd)):
                nz = len(zp)
                zeros = _from_params(sol.x[1:1 + nz], zeros)
                poles = _conj_pairs(_reflect(_from_params(sol.x[1 + nz:], poles)))
                k = float(np.sign(k) * math.exp(sol.x[0]))
                method += "+nls"
        except (ValueError, np.linalg.LinAlgError):
            pass
    return _rational_result(f, h, zeros, poles, k, delay_s, method)


def _to_params(roots: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Roots as (re, im) of the upper-half-plane ones and reals, in a fixed order."""
    out = []
    for r in sorted(roots, key=lambda z: (abs(z.imag) < 1e-12 * max(1, abs(z)), abs(z))):
        if r.imag > 1e-12 * max(1, abs(r)):
            out += [r.real, r.imag]
        elif abs(r.imag) <= 1e-12 * max(1, abs(r)):
            out.append(r.real)
    return np.array(out, float)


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
    fit = RationalFit(num, den, delay_s, poles, zeros, {}, method)
    fit.quality = fit_quality(h, fit.response(f))
    return fit


def vector_fit(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
               weights: NDArray[np.float64] | None = None, *, n_pairs: int,
               iterations: int = 20, proper: bool = True, relative: bool = False,
               spacing: str = "linear") -> RationalFit:
    """Relaxed vector fitting with ``n_pairs`` complex pole pairs (strictly proper when
    ``proper`` is False, else with a constant term).

    The least-squares error is absolute (|H - M|, what NRMSE measures), times ``weights``
    (1/sigma per line) when given; ``relative`` divides by |H| instead. Starting poles are
    spread linearly over the band (Gustavsen's advice for lightly damped responses) or
    logarithmically, with 1 % damping.
    """
    f = np.asarray(freq_hz, float)
    s = 2j * np.pi * f
    w = np.ones(f.size) if weights is None else np.asarray(weights, float)
    if relative:
        w = w / np.abs(h)
    w = w / np.max(w)
    lo, hi = f[0] + 0.01 * (f[-1] - f[0]), f[-1]
    grid = np.linspace(lo, hi, n_pairs) if spacing == "linear" else np.geomspace(
        max(lo, f[0] * 1.05), hi / 1.05, n_pairs)
    wk = 2 * np.pi * grid
    poles = np.concatenate([-0.01 * wk + 1j * wk, -0.01 * wk - 1j * wk])
    n_const = 1 if proper else 0
    for _ in range(iterations):
        phi = _vf_basis(s, poles)  # (m, 2 n_pairs) real-coefficient basis
        m, nb = phi.shape
        # unknowns: residues c (nb), d (n_const), sigma residues ct (nb), sigma constant dt
        A = np.hstack([phi, np.ones((m, n_const)), -h[:, None] * phi, -h[:, None]])
        A = A * w[:, None]
        Ar = np.vstack([A.real, A.imag])
        # relaxation: Re sum(sigma) = m  (sum of sigma's basis + dt over lines)
        rel = np.concatenate([np.zeros(nb + n_const), np.real(phi.sum(axis=0)), [m]])
        Ar = np.vstack([Ar, rel * np.sqrt(np.sum(np.abs(Ar) ** 2)) / m])
        br = np.zeros(Ar.shape[0])
        br[-1] = np.sqrt(np.sum(np.abs(Ar[:-1]) ** 2))
        col = np.linalg.norm(Ar, axis=0)
        col[col == 0] = 1
        sol, *_ = np.linalg.lstsq(Ar / col, br, rcond=None)
        sol /= col
        ct = sol[nb + n_const:2 * nb + n_const]
        dt = sol[-1]
        if abs(dt) < 1e-8:
            dt = 1e-8
        poles = _vf_new_poles(poles, ct, dt)
        poles = _reflect(poles)
    # final residues with fixed poles
    phi = _vf_basis(s, poles)
    A = np.hstack([phi, np.ones((s.size, n_const))]) * w[:, None]
    sol, *_ = np.linalg.lstsq(np.vstack([A.real, A.imag]),
                              np.concatenate([(h * w).real, (h * w).imag]), rcond=None)
    c, d = sol[:phi.shape[1]], (float(sol[-1]) if proper else 0.0)
    # pole-residue -> zeros via the state-space realisation: zeros = eig(A - b c / d)
    num, den = _residues_to_tf(poles, c, d)
    zeros = np.roots(num) if num.size > 1 else np.array([])
    fit = RationalFit(num, den, 0.0, poles, zeros, {}, "vector-fitting")
    # quality from the pole-residue form (exact) rather than polynomials
    model = phi @ c + d
    fit.quality = fit_quality(h, model)
    fit._residues = (poles, c, d)  # type: ignore[attr-defined]
    return fit


def _vf_basis(s: NDArray[np.complex128], poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    cols = []
    for a in poles[poles.imag > 0]:
        cols.append(1 / (s - a) + 1 / (s - np.conj(a)))
        cols.append(1j / (s - a) - 1j / (s - np.conj(a)))
    for a in poles[poles.imag == 0]:
        cols.append(1 / (s - a))
    return np.stack(cols, axis=1)


def _vf_new_poles(poles: NDArray[np.complex128], ct: NDArray[np.float64], dt: float
                  ) -> NDArray[np.complex128]:
    """Zeros of sigma(s): eig(A - b ct^T / dt) of the real block realisation."""
    blocks, bvec = [], []
    for a in poles[poles.imag > 0]:
        blocks.append(np.array([[a.real, a.imag], [-a.imag, a.real]]))
        bvec += [2.0, 0.0]
    for a in poles[poles.imag == 0]:
        blocks.append(np.array([[a.real]]))
        bvec.append(1.0)
    from scipy.linalg import block_diag

    A = block_diag(*blocks)
    b = np.array(bvec)
    z = np.linalg.eigvals(A - np.outer(b, ct) / dt)
    return _conj_pairs(z)


def _residues_to_tf(poles: NDArray[np.complex128], c: NDArray[np.float64], d: float
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    den = np.real(np.poly(poles))
    num = np.zeros(den.size, complex)
    i = 0
    cp = []
    for a in poles[poles.imag > 0]:
        r = c[i] + 1j * c[i + 1]  # residue at a (basis: r/(s-a) + conj(r)/(s-conj(a)))
        cp += [(a, r), (np.conj(a), np.conj(r))]
        i += 2
    for a in poles[poles.imag == 0]:
        cp.append((a, c[i]))
        i += 1
    for a, r in cp:
        rest = np.poly([p for p in poles if p is not a and not np.isclose(p, a)])
        num += np.pad(r * rest, (den.size - rest.size, 0))
    num = np.real(num) + d * den
    # only the s^N coefficient (= d) may vanish; SI coefficients span tens of decades, so a
    # relative threshold would drop real terms
    return (num[1:] if d == 0 else num), den

