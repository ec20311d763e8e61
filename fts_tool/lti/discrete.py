"""Discretisation: the one path from a continuous :class:`Tf` to a sampled system.

Every conversion goes through :func:`c2d_ss`: a balanced state-space realisation of the
continuous system (SI coefficients otherwise give state scales 12 orders apart and a badly
conditioned matrix exponential), discretised by ``scipy.signal.cont2discrete``:

- ``zoh``: exact for a piecewise-constant input (the DAC of a DAQ);
- ``tustin``: bilinear, optionally pre-warped at ``prewarp_hz`` so that the discrete block
  matches the continuous one exactly there (MATLAB ``c2d(..., 'tustin', PrewarpFrequency)``:
  the bilinear map with the warped step 2 tan(w T/2)/w).

:func:`discretize` turns the result into z-domain coefficients (:class:`DTf`), which is what
controllers are deployed as.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .tf import Tf, poly_add, poly_mul, roots, trim

__all__ = ["METHODS", "DTf", "SosDTf", "StateSpace", "realise", "cascade_realise", "c2d_ss",
           "discretize", "sos", "zpk_sections"]

METHODS = ("tustin", "zoh")

Array = NDArray[np.float64]


@dataclass(frozen=True)
class StateSpace:
    """x' = A x + B u, y = C x + D u (continuous) or x[k+1] = ... (discrete, ``dt`` > 0)."""

    A: Array
    B: Array  # (n,)
    C: Array  # (n,)
    D: float
    dt: float = 0.0


@dataclass(frozen=True)
class DTf:
    """Discrete transfer function num(z)/den(z), descending powers of z, den[0] = 1."""

    num: Array
    den: Array
    dt: float

    @property
    def sample_rate_hz(self) -> float:
        """1/dt, Hz."""
        return 1.0 / self.dt

    def response(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """H(e^{j omega dt}), ``omega`` in rad/s."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.dt)
        return np.asarray(np.polyval(self.num, z) / np.polyval(self.den, z), dtype=complex)

    def poles(self) -> NDArray[np.complex128]:
        """Roots of den(z)."""
        return roots(self.den)

    def is_stable(self) -> bool:
        """Every pole strictly inside the unit circle."""
        p = self.poles()
        return bool(np.all(np.abs(p) < 1.0)) if p.size else True

    # --- algebra (same sample time; polynomials in z, descending) ---------------------------
    def _other(self, other: DTf | float) -> DTf:
        if not isinstance(other, DTf):
            return DTf(np.array([float(other)]), np.ones(1), self.dt)
        if not np.isclose(other.dt, self.dt, rtol=1e-12, atol=0.0):
            raise InputError(f"cannot combine blocks sampled at {1 / self.dt:g} and "
                             f"{1 / other.dt:g} Hz", where="discrete block")
        return other

    def _normalised(self, num: Array, den: Array) -> DTf:
        den = np.atleast_1d(den)
        return DTf(np.atleast_1d(num) / den[0], den / den[0], self.dt)

    def __mul__(self, other: DTf | float) -> DTf:
        o = self._other(other)
        return self._normalised(poly_mul(self.num, o.num), poly_mul(self.den, o.den))

    __rmul__ = __mul__

    def __add__(self, other: DTf | float) -> DTf:
        o = self._other(other)
        return self._normalised(poly_add(poly_mul(self.num, o.den), poly_mul(o.num, self.den)),
                                poly_mul(self.den, o.den))

    __radd__ = __add__

    def __neg__(self) -> DTf:
        return DTf(-self.num, self.den, self.dt)

    def __sub__(self, other: DTf | float) -> DTf:
        return self + (-other if isinstance(other, DTf) else -float(other))

    def __rsub__(self, other: float) -> DTf:
        return (-self) + float(other)

    def inv(self) -> DTf:
        """1/H."""
        return self._normalised(self.den, self.num)


@dataclass(frozen=True)
class SosDTf(DTf):
    """A discrete block held as second-order sections: the form the exported C header runs
    (DF-II transposed per section) and the one verification checks.

    ``sections`` rows are [b0, b1, b2, 1, a1, a2], each (b0 z^2 + b1 z + b2)/(z^2 + a1 z + a2).
    ``num``/``den`` are their expanded product (descending powers of z), for the algebra of
    :class:`DTf`; the response, the poles and the state space come from the sections: an
    expanded polynomial of high order with roots clustered near z = 1 (an 8th-order DOB Q
    at 100 Hz sampled at 50 kHz) cannot hold them in double precision (a pole at
    |z| = 1.007 for one inside), the sections do.
    """

    sections: Array = field(default_factory=lambda: np.zeros((0, 6)))

    @classmethod
    def from_sections(cls, sections: ArrayLike, dt: float) -> SosDTf:
        """The block of ``sections`` rows [b0, b1, b2, 1, a1, a2] at period ``dt``."""
        sec = np.atleast_2d(np.asarray(sections, float))
        if sec.ndim != 2 or sec.shape[1] != 6 or sec.shape[0] == 0:
            raise InputError(f"expected second-order sections of shape (n, 6), found "
                             f"{sec.shape}", where="discrete block")
        num, den = np.ones(1), np.ones(1)
        for row in sec:
            num, den = np.convolve(num, row[:3]), np.convolve(den, row[3:])
        # a first-order section carries z/z (a2 = b2 = 0): cancel the common powers of z
        while den.size > 1 and den[-1] == 0.0 and num[-1] == 0.0:
            num, den = num[:-1], den[:-1]
        # num keeps den's length (leading zeros for a strictly proper block), as scipy's
        # filters read coefficients in powers of z^-1
        return cls(num / den[0], den / den[0], dt, sec)

    def response(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """H(e^{j omega dt}) as the product of the sections."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * self.dt)
        out = np.ones(z.shape, dtype=complex)
        for row in self.sections:
            out *= np.polyval(row[:3], z) / np.polyval(row[3:], z)
        return out

    def section_tfs(self) -> list[tuple[Array, Array]]:
        """(num, den) of every section, descending powers of z, the powers of z common to
        both cancelled (a first-order section is written z (z - p)/z^2 ...)."""
        out = []
        for row in self.sections:
            b, a = row[:3].copy(), row[3:].copy()
            while a.size > 1 and a[-1] == 0.0 and b[-1] == 0.0:
                a, b = a[:-1], b[:-1]
            out.append((b, a))
        return out

    def poles(self) -> NDArray[np.complex128]:
        """The roots of every section's denominator."""
        out = [roots(a) for _, a in self.section_tfs()]
        return np.concatenate(out) if out else np.zeros(0, complex)


def zpk_sections(zeros: ArrayLike, poles: ArrayLike, gain: float) -> Array:
    """Second-order sections [b0, b1, b2, 1, a1, a2] of k prod(z - z_i)/prod(z - p_i) (roots
    in conjugate pairs, no more zeros than poles).

    Poles and zeros are paired into real factors (:func:`_factors`), complex zero pairs
    first into two-pole sections. A section of denominator degree 1 is written
    z (z - p); a numerator of lower degree than its section's denominator keeps its leading
    zeros (a strictly proper block delays; ``scipy.signal.zpk2sos`` would instead pad zeros
    at z = 0, i.e. advance it by a sample for every missing zero). The gain is in the first
    section.

    Parameters
    ----------
    zeros : (nz,) array_like of complex
        The zeros z_i in the z-plane; complex ones in conjugate pairs.
    poles : (np,) array_like of complex
        The poles p_i in the z-plane, conjugate pairs; ``np >= nz``.
    gain : float
        k, the leading-coefficient gain (multiplies b0, b1, b2 of the first section).

    Returns
    -------
    (n_sections, 6) ndarray of float
        Rows [b0, b1, b2, 1, a1, a2], each (b0 z^2 + b1 z + b2)/(z^2 + a1 z + a2); one
        section per real pole factor (ceil(np/2) rows), or the single row
        [k, 0, 0, 1, 0, 0] when there are no poles.

    Raises
    ------
    InputError
        More zeros than poles (an improper block).
    """
    zr, pr = np.asarray(zeros, complex), np.asarray(poles, complex)
    if zr.size > pr.size:
        raise InputError(f"expected a proper discrete block, found {zr.size} zeros for "
                         f"{pr.size} poles", where="discrete block")
    sections = _assign_zeros(_factors(zr), _factors(pr))
    assert sections is not None  # floor(Z/2) quadratic zero factors, floor(P/2) sections
    rows = []
    for num, den in sections or [[np.ones(1), np.ones(1)]]:
        deg = den.size - 1
        b = np.concatenate([np.zeros(deg + 1 - num.size), num, np.zeros(2 - deg)])
        a = np.concatenate([den, np.zeros(2 - deg)])
        rows.append(np.concatenate([b, a]))
    out = np.array(rows, float)
    out[0, :3] *= gain
    return out


def _assign_zeros(nums: list[Array], dens: list[Array]) -> list[list[Array]] | None:
    """Sections [num, den]: each zero factor (largest first) in the first section that stays
    proper with it; None when one does not fit (never, for factors from :func:`_factors`
    and no more zeros than poles: the floor(Z/2) quadratic zero factors take floor(Z/2) of
    the floor(P/2) two-pole sections, and an odd zero finds room in what is left)."""
    sections: list[list[Array]] = [[np.ones(1), d] for d in dens]
    for f in sorted(nums, key=lambda d: -d.size):
        for sec in sections:
            if sec[0].size - 1 + f.size - 1 <= sec[1].size - 1:
                sec[0] = np.convolve(sec[0], f)
                break
        else:
            return None
    return sections


def realise(tf: Tf) -> StateSpace:
    """Balanced controllable-canonical realisation of the rational part of ``tf``.

    The realisation is balanced by a diagonal similarity (``scipy.linalg.matrix_balance``)
    so that SI coefficients do not give states of wildly different scales; the delay is left
    out.

    Parameters
    ----------
    tf : Tf
        A proper continuous transfer function (s in rad/s).

    Returns
    -------
    StateSpace
        Continuous (``dt = 0``) A, B, C, D; no states for a static gain.

    Raises
    ------
    InputError
        ``tf`` is improper (numerator degree above the denominator's).
    """
    from scipy.linalg import matrix_balance
    from scipy.signal import tf2ss

    if tf.relative_degree < 0:
        raise InputError("expected a proper transfer function (numerator degree <= "
                         "denominator degree)", where="transfer function")
    if tf.den.size == 1:  # a static gain (tf2ss would give it a dummy state at s = 0)
        return StateSpace(np.zeros((0, 0)), np.zeros(0), np.zeros(0),
                          float(tf.num[-1] / tf.den[0]))
    # tf2ss drops leading numerator coefficients below 1e-14 in absolute value: realise
    # num/max|num| and rescale the output
    k = float(np.max(np.abs(tf.num))) or 1.0
    a, b, c, d = tf2ss(tf.num / k, tf.den)
    c, d = c * k, d * k
    if a.size:
        a, t = matrix_balance(a, permute=False)
        b, c = np.linalg.solve(t, b), c @ t
    return StateSpace(np.asarray(a, float), np.asarray(b, float).reshape(-1),
                      np.asarray(c, float).reshape(-1), float(np.asarray(d).ravel()[0]))


def _factors(roots_: NDArray[np.complex128]) -> list[Array]:
    """Real monic factors of degree 2 (a complex pair, or two real roots) and at most one of
    degree 1, from roots given in conjugate pairs."""
    r = np.asarray(roots_, complex)
    tol = 1e-9 * np.maximum(1.0, np.abs(r))
    cplx = r[(r.imag > tol)]
    real = r[np.abs(r.imag) <= tol].real
    real = real[np.argsort(np.abs(real))]  # the roots at the origin pair with each other
    out = [np.array([1.0, -2 * c.real, abs(c) ** 2]) for c in cplx]
    for i in range(0, real.size - 1, 2):
        out.append(np.array([1.0, -(real[i] + real[i + 1]), real[i] * real[i + 1]]))
    if real.size % 2:
        out.append(np.array([1.0, -real[-1]]))
    return out


def cascade_realise(tf: Tf) -> StateSpace:
    """A series realisation of ``tf``'s rational part from its zeros and poles: one state
    space of first- and second-order sections.

    Each section holds two poles (a complex pair or two real ones; one section may hold
    one) and the zeros that keep it proper, complex pairs first, scaled to unit gain at its
    poles' magnitude; the sections with poles at the origin come first (next to the input)
    and the gain is one factor at the output. Unlike a companion form of the expanded
    polynomials, whose coefficients span many decades for a high order or a repeated pole
    at the origin (and which no diagonal balancing repairs), every entry is a coefficient of
    one section, so the matrix exponential of the ZOH equivalent
    (:func:`fts_tool.lti.zoh_plant`) keeps its digits: on double and triple integrators
    with lightly damped modes its response agrees with an independent one to 1e-10
    (``tests/lti/test_zoh_exact.py``).

    Parameters
    ----------
    tf : Tf
        A proper continuous transfer function (s in rad/s); its delay is left out.

    Returns
    -------
    StateSpace
        Continuous (``dt = 0``) A (n, n), B (n,), C (n,), D, n the number of poles; A is
        block lower triangular (one block per section), and the leftover gain multiplies C
        and D. No states for a static gain.

    Raises
    ------
    InputError
        ``tf`` is improper (numerator degree above the denominator's).
    """
    if tf.relative_degree < 0:
        raise InputError("expected a proper transfer function (numerator degree <= "
                         "denominator degree)", where="transfer function")
    dens = sorted(_factors(tf.poles), key=lambda d: (d[-1] != 0.0, -d.size))
    sections = _assign_zeros(_factors(tf.zeros), dens)
    assert sections is not None  # floor(Z/2) quadratic zero factors, floor(P/2) sections
    a = np.zeros((0, 0))
    b, c, d = np.zeros(0), np.zeros(0), 1.0
    gain = float(tf.k)
    for num, den in sections:  # y_i = S_i(y_{i-1}); the gain left over at the output
        g = _unit_gain(num, den)
        gain /= g
        ai, bi, ci, di = _section(num * g, den)
        n0, n1 = a.shape[0], ai.shape[0]
        big = np.zeros((n0 + n1, n0 + n1))
        big[:n0, :n0], big[n0:, n0:] = a, ai
        big[n0:, :n0] = np.outer(bi, c)
        a, b = big, np.concatenate([b, bi * d])
        c, d = np.concatenate([di * c, ci]), di * d
    return StateSpace(np.asarray(a, float), np.asarray(b, float), np.asarray(c, float) * gain,
                      d * gain)


def _unit_gain(num: Array, den: Array) -> float:
    """The factor that gives num/den unit gain at s = w0, its poles' largest magnitude
    (1 rad/s when they are all at the origin; a real s, away from any resonance), so every
    section's states have the scale of its input and the overall gain is one factor at the
    output."""
    w0 = float(np.max(np.abs(np.roots(den)), initial=0.0)) if den.size > 1 else 0.0
    s0 = w0 if w0 > 0 else 1.0
    ratio = abs(np.polyval(den, s0)) / abs(np.polyval(num, s0))
    return float(ratio) if np.isfinite(ratio) and ratio > 0 else 1.0


def _section(num: Array, den: Array) -> tuple[Array, Array, Array, float]:
    """Controllable canonical form of num/den (monic den, degree 1 or 2)."""
    n = den.size - 1
    nn = np.pad(num, (n + 1 - num.size, 0))
    dd = nn[0]
    rest = nn[1:] - dd * den[1:]  # num - dd den, degree < n
    a = np.zeros((n, n))
    a[0, :] = -den[1:]
    if n == 2:
        a[1, 0] = 1.0
    b = np.zeros(n)
    b[0] = 1.0
    return a, b, rest.astype(float), float(dd)


def c2d_ss(tf: Tf, sample_rate_hz: float, method: str = "zoh",
           prewarp_hz: float | None = None) -> StateSpace:
    """Discretise the rational part of ``tf`` at ``sample_rate_hz`` (see the module doc).

    Parameters
    ----------
    tf : Tf
        A proper continuous transfer function; its delay is not included.
    sample_rate_hz : float
        The sample rate, Hz (positive, finite).
    method : {"zoh", "tustin"}
        Zero-order-hold equivalent or bilinear map.
    prewarp_hz : float, optional
        Tustin only: the frequency (Hz, below Nyquist) where the discrete block matches the
        continuous one exactly.

    Returns
    -------
    StateSpace
        The discrete system, ``dt = 1 / sample_rate_hz`` (s).

    Raises
    ------
    InputError
        An unknown method, a non-positive sample rate, a pre-warp frequency at or above
        Nyquist, an improper ``tf``, or a state space that overflows.
    """
    from scipy.signal import cont2discrete

    if method not in METHODS:
        raise InputError(f"unknown discretisation {method!r}; expected one of: "
                         f"{', '.join(METHODS)}", where="${discretization}")
    if not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise InputError(f"expected a positive, finite sample rate, found {sample_rate_hz} Hz",
                         where="${sample_rate_hz}")
    dt = 1.0 / sample_rate_hz
    step = dt
    if method == "tustin" and prewarp_hz:
        w = 2 * np.pi * prewarp_hz
        if not w * dt < np.pi:
            raise InputError(f"expected a pre-warp frequency below the Nyquist frequency "
                             f"{sample_rate_hz / 2:g} Hz, found {prewarp_hz:g} Hz",
                             where="${sample_rate_hz}")
        step = 2 * np.tan(w * dt / 2) / w
    ss = realise(tf)
    if ss.A.size == 0:
        return StateSpace(ss.A, ss.B, ss.C, ss.D, dt)
    if not (np.all(np.isfinite(ss.A)) and np.all(np.isfinite(ss.B))
            and np.all(np.isfinite(ss.C)) and np.isfinite(ss.D)):
        raise InputError("the system's state space is not finite (coefficients overflow)",
                         where="transfer function")
    ad, bd, cd, dd, _ = cont2discrete((ss.A, ss.B[:, None], ss.C[None, :], np.array([[ss.D]])),
                                      step, method="bilinear" if method == "tustin" else "zoh")
    if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(bd))):
        raise InputError(f"the system cannot be discretised at {sample_rate_hz:g} Hz: its "
                         "matrix exponential overflows (a pole far beyond the sample rate)",
                         where="transfer function")
    return StateSpace(ad, bd[:, 0], cd[0], float(dd[0, 0]), dt)


def discretize(tf: Tf, sample_rate_hz: float, method: str = "tustin",
               prewarp_hz: float | None = None) -> SosDTf:
    """``tf`` at ``sample_rate_hz`` as second-order sections (:class:`SosDTf`).

    The sections come from its zeros and poles, never through one state space of the
    expanded polynomials (a PID with three notches is an 8th-order polynomial whose companion
    form, discretised, came out 40 times off at a notch).

    - ``tustin``: every zero and pole mapped by z = (k + s)/(k - s), k = 2/T (or
      w1/tan(w1 T/2) pre-warped at w1), the zeros at infinity to z = -1, the gain
      k_s prod(k - z_i)/prod(k - p_i): exact;
    - ``zoh``: the poles z = e^{p T}; the zeros those of the exact ZOH equivalent of the
      cascade realisation (:func:`cascade_realise`), the finite eigenvalues of its system
      pencil (invariant zeros); the gain matched to its response at a point of the unit
      circle away from every root.

    Parameters
    ----------
    tf : Tf
        A proper continuous transfer function (delay-free).
    sample_rate_hz : float
        The sample rate, Hz.
    method : {"tustin", "zoh"}
        The map from s to z.
    prewarp_hz : float, optional
        Tustin only: the pre-warp frequency, Hz.

    Returns
    -------
    SosDTf
        Sections [b0, b1, b2, 1, a1, a2] with ``dt = 1 / sample_rate_hz``.

    Raises
    ------
    InputError
        As :func:`c2d_ss` (an invalid method, sample rate or pre-warp frequency).
    """
    c2d_ss(Tf([1.0], [1.0]), sample_rate_hz, method, prewarp_hz)  # validates the options
    dt = 1.0 / sample_rate_hz
    if tf.order == 0:
        return SosDTf.from_sections([[tf.k, 0.0, 0.0, 1.0, 0.0, 0.0]], dt)
    if method == "tustin":
        k = (2 * np.pi * prewarp_hz / np.tan(np.pi * prewarp_hz * dt) if prewarp_hz
             else 2.0 / dt)
        z, p = tf.zeros, tf.poles
        if np.any(np.abs(k - p) < 1e-12 * k):  # a pole at s = k has no image
            d = _discretize_ss(tf, sample_rate_hz, method, prewarp_hz)
            return SosDTf.from_sections(sos(d), dt)
        gain = float(np.real(tf.k * np.prod(k - z) / np.prod(k - p)))
        zd = np.concatenate([(k + z) / (k - z), -np.ones(p.size - z.size)])
        return SosDTf.from_sections(zpk_sections(zd, (k + p) / (k - p), gain), dt)
    zd, pd, gain = _zoh_zpk(tf, dt)
    return SosDTf.from_sections(zpk_sections(zd, pd, gain), dt)


def _zoh_zpk(tf: Tf, dt: float) -> tuple[NDArray[np.complex128], NDArray[np.complex128],
                                          float]:
    """Zeros, poles and gain of the exact ZOH equivalent of ``tf``'s rational part.

    One augmented matrix exponential of the cascade realisation (A, B, C, D) gives Phi and
    Gamma, and H(z) = C (zI - Phi)^{-1} Gamma + D exactly at any z. The poles are e^{p T}.
    The zeros two ways: the finite generalised eigenvalues of the (balanced) system pencil
    ([[Phi, Gamma], [C, D]], diag(I, 0)), and the roots of den(z) H(z) interpolated at n + 1
    points of the unit circle (a DFT); the pair whose sections match H best on a grid up to
    the Nyquist frequency is kept (each fails where the other does not: the pencil on a high
    relative degree, the roots on many clustered zeros; together within 5e-6 over 300
    random systems of up to 5 poles spanning 1 to 5e4 rad/s).
    """
    from scipy.linalg import eigvals, expm, matrix_balance

    ss = cascade_realise(tf.without_delay())
    n = ss.A.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n] = ss.A, ss.B
    e = expm(aug * dt)
    phi, gamma = e[:n, :n], e[:n, n]
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(gamma))):
        raise InputError(f"the system cannot be discretised at {1 / dt:g} Hz: its matrix "
                         "exponential overflows (a pole far beyond the sample rate)",
                         where="transfer function")

    def h(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
        m = z[:, None, None] * np.eye(n)[None] - phi[None]
        x = np.linalg.solve(m, np.broadcast_to(gamma, (z.size, n))[..., None])[..., 0]
        return np.asarray(x @ ss.C + ss.D, dtype=complex)

    pd = np.exp(tf.poles * dt)
    pencil = np.block([[phi, gamma[:, None]], [ss.C[None, :], np.array([[ss.D]])]])
    # balanced first (a diagonal similarity leaves diag(I, 0) and the eigenvalues as they
    # are): C of a PID is 1e14 where Gamma is 1e-10, and QZ's backward error is relative
    pencil, _ = matrix_balance(pencil, permute=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        gev = eigvals(pencil, np.diag(np.r_[np.ones(n), 0.0]))
    den = np.real(np.poly(pd))
    zk = np.exp(2j * np.pi * (np.arange(n + 1) + 0.5) / (n + 1))
    # den(zk) H(zk) = sum_j a_j zk^j = sum_j (a_j e^{i pi j/(n+1)}) e^{2 pi i k j/(n+1)}
    # (a_j ascending): a DFT of the values, un-rotated by the half step
    a_asc = np.fft.fft(np.polyval(den, zk) * h(zk)) / (n + 1) * np.exp(
        -1j * np.pi * np.arange(n + 1) / (n + 1))
    num = trim(np.where(np.abs(a_asc.real) > 1e-13 * np.max(np.abs(a_asc.real)),
                        a_asc.real, 0.0)[::-1])
    grid = np.exp(1j * np.pi * np.geomspace(1e-4, 0.98, 64))
    ref = h(grid)
    best: tuple[float, NDArray[np.complex128], float] | None = None
    for zeros in (gev[np.isfinite(gev) & (np.abs(gev) < 1e8)],
                  roots(num) if num.size > 1 else np.zeros(0, complex)):
        zd = _conjugate_pairs(zeros)
        if zd.size > pd.size:
            continue
        # the gain at the point of the unit circle farthest from every root
        dist = np.min(np.abs(grid[:, None] - np.concatenate([zd, pd])[None, :]), axis=1)
        i = int(np.argmax(dist))
        gain = float(np.real(ref[i] * np.prod(grid[i] - pd) / np.prod(grid[i] - zd)))
        fit = gain * np.prod(grid[:, None] - zd[None, :], axis=1) / np.prod(
            grid[:, None] - pd[None, :], axis=1)
        err = float(np.max(np.abs(fit - ref) / np.maximum(np.abs(ref), 1e-300)))
        if best is None or err < best[0]:
            best = (err, zd, gain)
    assert best is not None  # the pencil has at most n finite eigenvalues
    return best[1], pd, best[2]


def _conjugate_pairs(r: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Roots of a real polynomial computed in floating point, made exactly conjugate
    (tiny imaginary parts dropped; each complex root paired with its conjugate)."""
    tol = 1e-9 * np.maximum(1.0, np.abs(r))
    real = r[np.abs(r.imag) <= tol].real.astype(complex)
    upper = r[r.imag > tol]
    return np.concatenate([real, upper, upper.conj()])


def _discretize_ss(tf: Tf, sample_rate_hz: float, method: str,
                   prewarp_hz: float | None) -> DTf:
    """Through one state space (:func:`c2d_ss`) and ``ss2tf``."""
    from scipy.signal import ss2tf

    ss = c2d_ss(tf, sample_rate_hz, method, prewarp_hz)
    if ss.A.size == 0:
        return DTf(np.array([ss.D]), np.ones(1), ss.dt)
    b, a = ss2tf(ss.A, ss.B[:, None], ss.C[None, :], np.array([[ss.D]]))
    num = np.atleast_1d(np.asarray(b, float).ravel())
    den = np.atleast_1d(np.asarray(a, float).ravel())
    return DTf(num / den[0], den / den[0], ss.dt)


def sos(block: DTf) -> list[list[float]]:
    """Second-order sections [b0, b1, b2, 1, a1, a2] of a discrete block.

    A :class:`SosDTf` gives its own; any other :class:`DTf` is factored from the roots of its
    polynomials (:func:`zpk_sections`, which keeps a strictly proper block's delay).

    Parameters
    ----------
    block : DTf
        A discrete block (descending powers of z).

    Returns
    -------
    list of list of float
        One row of six coefficients per section.
    """
    if isinstance(block, SosDTf):
        return np.asarray(block.sections, float).tolist()
    num, den = trim(block.num), trim(block.den)
    gain = float(num[0] / den[0])
    zs = roots(num) if num.size > 1 else np.zeros(0, complex)
    ps = roots(den) if den.size > 1 else np.zeros(0, complex)
    return zpk_sections(_conjugate_pairs(zs), _conjugate_pairs(ps), gain).tolist()
