"""The one transfer-function type of fts: SISO, continuous time, with a pure delay.

A :class:`Tf` holds either polynomial coefficients (descending powers of s, SI units) or
zeros, poles and gain; whichever it was built from is the *source* form and is what
:meth:`Tf.response` evaluates. Polynomials are exact for the low orders users write by hand
(Eq. 8, Eq. 9); for identified models of order 20-40 the SI coefficients span 70 decades and
the product form ``k prod(s - z) / prod(s - p)`` is the numerically safe one.
Series and parallel connections keep the product form when both operands have it.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

if TYPE_CHECKING:
    import control

__all__ = [
    "Tf",
    "trim",
    "poly_mul",
    "poly_add",
    "is_hurwitz",
    "butterworth",
    "closed_loop_den",
    "origin_poles",
    "rhp_poles",
    "roots",
]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


def trim(p: ArrayLike) -> Array:
    """Coefficients with leading zeros removed (``[0.]`` for the zero polynomial).

    Parameters
    ----------
    p : array_like of float
        Polynomial coefficients, descending powers.

    Returns
    -------
    ndarray of float
        At least one coefficient; the first non-zero unless the polynomial is zero.
    """
    a = np.atleast_1d(np.asarray(p, dtype=float))
    nz = np.flatnonzero(a)
    return a[nz[0]:] if nz.size else np.zeros(1)


def poly_mul(a: ArrayLike, b: ArrayLike) -> Array:
    """Product of two polynomials (descending powers).

    Parameters
    ----------
    a, b : array_like of float
        Coefficients, descending powers.

    Returns
    -------
    ndarray of float
        The coefficients of a b.
    """
    return np.convolve(trim(a), trim(b))


def poly_add(a: ArrayLike, b: ArrayLike) -> Array:
    """Sum of two polynomials (descending powers).

    Parameters
    ----------
    a, b : array_like of float
        Coefficients, descending powers (of any lengths).

    Returns
    -------
    ndarray of float
        The coefficients of a + b, leading zeros removed.
    """
    x, y = trim(a), trim(b)
    n = max(x.size, y.size)
    return trim(np.pad(x, (n - x.size, 0)) + np.pad(y, (n - y.size, 0)))


def roots(poly: ArrayLike) -> CArray:
    """Roots of a polynomial (descending powers) as a complex array.

    Parameters
    ----------
    poly : array_like of float
        Coefficients, descending powers.

    Returns
    -------
    ndarray of complex
        The roots (empty for a constant).
    """
    p = trim(poly)
    return np.asarray(np.roots(p), dtype=complex) if p.size > 1 else np.zeros(0, complex)


def is_hurwitz(poly: ArrayLike) -> bool:
    """All roots strictly in the open left half-plane.

    Parameters
    ----------
    poly : array_like of float
        Coefficients, descending powers.

    Returns
    -------
    bool
        True when every root has Re < 0 (a constant is Hurwitz).
    """
    p = trim(poly)
    if p.size == 1:
        return True
    return bool(np.all(np.roots(p).real < 0))


def origin_poles(den: ArrayLike) -> int:
    """Number of roots at s = 0 (trailing zero coefficients).

    Parameters
    ----------
    den : array_like of float
        Denominator coefficients, descending powers.

    Returns
    -------
    int
        The multiplicity of the root at the origin (integrators).
    """
    d = trim(den)
    n = 0
    while n < d.size - 1 and d[d.size - 1 - n] == 0.0:
        n += 1
    return n


def rhp_poles(den: ArrayLike) -> int:
    """Number of roots with Re > 0 (relative tolerance 1e-9).

    Parameters
    ----------
    den : array_like of float
        Denominator coefficients, descending powers.

    Returns
    -------
    int
        Roots p with Re p > 1e-9 max(1, |p|).
    """
    d = trim(den)
    if d.size <= 1:
        return 0
    r = np.roots(d)
    return int(np.sum(r.real > 1e-9 * np.maximum(1.0, np.abs(r))))


def _conj_sorted(roots: ArrayLike) -> CArray:
    r = np.asarray(roots, dtype=complex).ravel()
    return r[np.lexsort((r.imag, r.real))] if r.size else r


def _coefficients(p: ArrayLike, name: str) -> Array:
    """Polynomial coefficients checked: at least one, every one a finite real number."""
    try:
        if isinstance(p, str | bytes):  # "1" would be read as the number 1
            raise TypeError
        a = np.atleast_1d(np.asarray(p, dtype=float))
    except (TypeError, ValueError):
        raise InputError(f"expected real coefficients, found {p!r}"[:200],
                         where=f"transfer function: {name}") from None
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        what = ("no coefficients" if a.size == 0 else f"shape {a.shape}" if a.ndim != 1
                else "a NaN or infinite coefficient")
        raise InputError(f"expected a 1-D array of finite coefficients, found {what}",
                         where=f"transfer function: {name}")
    return trim(a)


def _delay(delay_s: float) -> float:
    """A delay checked: finite and >= 0 (a negative delay would be a prediction)."""
    if isinstance(delay_s, bool | np.bool_ | str) or not isinstance(delay_s, numbers.Real):
        raise InputError(f"expected a delay in s, found {delay_s!r}",
                         where="transfer function: delay_s")
    t = float(delay_s)
    if not (math.isfinite(t) and t >= 0):
        raise InputError(f"expected a finite delay >= 0 s, found {t:g} s",
                         where="transfer function: delay_s")
    return t


class Tf:
    """G(s) = N(s)/D(s) exp(-s T), or k prod(s - z_i)/prod(s - p_i) exp(-s T).

    Parameters
    ----------
    num, den : array_like
        Coefficients in descending powers of s; ``den`` must not be zero.
    delay_s : float
        Pure delay T (s), >= 0.
    """

    __slots__ = ("_num", "_den", "_z", "_p", "_k", "_form", "delay_s")

    def __init__(self, num: ArrayLike, den: ArrayLike, delay_s: float = 0.0):
        n, d = _coefficients(num, "num"), _coefficients(den, "den")
        if d.size == 1 and d[0] == 0.0:
            raise InputError("expected a non-zero denominator, found 0", where="transfer function")
        self._num: Array | None = n
        self._den: Array | None = d
        self._z: CArray | None = None
        self._p: CArray | None = None
        self._k: float | None = None
        self._form = "poly"
        self.delay_s = _delay(delay_s)

    @classmethod
    def from_zpk(cls, zeros: ArrayLike, poles: ArrayLike, gain: float,
                 delay_s: float = 0.0) -> Tf:
        """Build from zeros and poles (rad/s; complex ones in conjugate pairs) and gain k."""
        self = cls.__new__(cls)
        self._z = _conj_sorted(zeros)
        self._p = _conj_sorted(poles)
        self._k = float(gain)
        self._num = self._den = None
        self._form = "zpk"
        self.delay_s = _delay(delay_s)
        return self

    @classmethod
    def gain(cls, k: float) -> Tf:
        """The constant k."""
        return cls([k], [1.0])

    # --- the two forms ------------------------------------------------------------------------
    @property
    def form(self) -> str:
        """``"poly"`` or ``"zpk"``: the form the response is evaluated in."""
        return self._form

    @property
    def num(self) -> Array:
        """Numerator coefficients, descending powers of s."""
        if self._num is None:
            assert self._z is not None and self._k is not None
            self._num = trim(self._k * np.real(np.poly(self._z))) if self._z.size else \
                np.array([self._k])
        return self._num

    @property
    def den(self) -> Array:
        """Denominator coefficients, descending powers of s (monic for the zpk form)."""
        if self._den is None:
            assert self._p is not None
            self._den = np.real(np.poly(self._p)) if self._p.size else np.ones(1)
        return self._den

    def _zpk(self) -> tuple[CArray, CArray, float]:
        if self._z is None or self._p is None or self._k is None:
            n, d = self.num, self.den
            self._z = _conj_sorted(np.roots(n)) if n.size > 1 else np.zeros(0, complex)
            self._p = _conj_sorted(np.roots(d)) if d.size > 1 else np.zeros(0, complex)
            self._k = float(n[0] / d[0])
        return self._z, self._p, self._k

    @property
    def zeros(self) -> CArray:
        """Finite zeros, rad/s."""
        return self._zpk()[0]

    @property
    def poles(self) -> CArray:
        """Poles, rad/s."""
        return self._zpk()[1]

    @property
    def k(self) -> float:
        """Gain of the product form (ratio of the leading coefficients)."""
        return self._zpk()[2]

    @property
    def order(self) -> int:
        """Number of poles."""
        return int(self.poles.size) if self._form == "zpk" else int(self.den.size - 1)

    @property
    def relative_degree(self) -> int:
        """Poles minus zeros."""
        if self._form == "zpk":
            return int(self.poles.size - self.zeros.size)
        return int(self.den.size - self.num.size)

    # --- evaluation ---------------------------------------------------------------------------
    def at(self, s: ArrayLike) -> CArray:
        """G(s) at complex points ``s`` (delay included)."""
        x = np.asarray(s, dtype=complex)
        if self._form == "poly":
            g = np.polyval(self.num, x) / np.polyval(self.den, x)
        else:
            z, p, k = self._zpk()
            g = np.full(x.shape, k, dtype=complex)
            for zz in z:
                g = g * (x - zz)
            for pp in p:
                g = g / (x - pp)
        if self.delay_s:
            g = g * np.exp(-x * self.delay_s)
        return np.asarray(g, dtype=complex)

    def response(self, omega: ArrayLike) -> CArray:
        """G(j omega).

        Parameters
        ----------
        omega : (n,) array_like, rad/s
        """
        return self.at(1j * np.asarray(omega, dtype=float))

    def response_hz(self, freq_hz: ArrayLike) -> CArray:
        """G(j 2 pi f), ``freq_hz`` in Hz."""
        return self.response(2 * np.pi * np.asarray(freq_hz, dtype=float))

    def dc_gain(self) -> float:
        """G(0) (``inf`` with a pole at the origin)."""
        n, d = self.num, self.den
        return float(n[-1] / d[-1]) if d[-1] != 0 else float("inf")

    def hf_gain(self) -> float:
        """lim G(s) for s -> inf: non-zero only for a biproper G."""
        return float(self.num[0] / self.den[0]) if self.relative_degree == 0 else 0.0

    # --- algebra ------------------------------------------------------------------------------
    def __mul__(self, other: Tf | float) -> Tf:
        if not isinstance(other, Tf):
            other = Tf.gain(float(other))
        delay = self.delay_s + other.delay_s
        if self._form == "zpk" or other._form == "zpk":
            z1, p1, k1 = self._zpk()
            z2, p2, k2 = other._zpk()
            return Tf.from_zpk(np.concatenate([z1, z2]), np.concatenate([p1, p2]), k1 * k2,
                               delay)
        return Tf(poly_mul(self.num, other.num), poly_mul(self.den, other.den), delay)

    __rmul__ = __mul__

    def __add__(self, other: Tf | float) -> Tf:
        if not isinstance(other, Tf):
            other = Tf.gain(float(other))
        if self.delay_s != other.delay_s:
            raise InputError("cannot add transfer functions with different delays",
                             where="transfer function")
        num = poly_add(poly_mul(self.num, other.den), poly_mul(other.num, self.den))
        return Tf(num, poly_mul(self.den, other.den), self.delay_s)

    __radd__ = __add__

    def __neg__(self) -> Tf:
        return self * -1.0

    def __sub__(self, other: Tf | float) -> Tf:
        return self + (-other if isinstance(other, Tf) else -float(other))

    def __rsub__(self, other: float) -> Tf:
        return (-self) + float(other)

    def inv(self) -> Tf:
        """1/G (the delay must be zero: a negative delay is not causal)."""
        if self.delay_s:
            raise InputError("cannot invert a transfer function with a delay",
                             where="transfer function")
        if self._form == "zpk":
            z, p, k = self._zpk()
            return Tf.from_zpk(p, z, 1.0 / k)
        return Tf(self.den, self.num)

    def without_delay(self) -> Tf:
        """The rational part (delay 0)."""
        out = Tf.from_zpk(*self._zpk()) if self._form == "zpk" else Tf(self.num, self.den)
        return out

    def with_delay(self, delay_s: float) -> Tf:
        """The same rational part with delay ``delay_s``."""
        out = self.without_delay()
        out.delay_s = float(delay_s)
        return out

    def is_stable(self) -> bool:
        """All poles in the open left half-plane."""
        return bool(np.all(self.poles.real < 0)) if self.poles.size else True

    def to_control(self) -> control.TransferFunction:
        """The rational part as ``control.TransferFunction`` (the delay is dropped)."""
        import control

        return control.tf(self.num, self.den)

    def tolists(self) -> tuple[list[float], list[float]]:
        """(num, den) as lists, for artefacts."""
        return self.num.tolist(), self.den.tolist()

    def __repr__(self) -> str:
        d = f", delay_s={self.delay_s:g}" if self.delay_s else ""
        if self._form == "zpk":
            return f"Tf.from_zpk(order={self.order}, k={self.k:.4g}{d})"
        return f"Tf(num={self.num.tolist()}, den={self.den.tolist()}{d})"


def butterworth(order: int, cutoff_rad_s: float) -> Tf:
    """Butterworth low-pass with unit DC gain (FTS paper Eq. 12 for order 3).

    Eq. 12 writes (tau s + 1)((tau s)^2 + tau s + 1) with tau = 1/omega_c: the third-order
    Butterworth. (The paper's "tau = 2 pi / omega" is a typo; see docs/reproduction.md.)

    Parameters
    ----------
    order : int
        Filter order, >= 1.
    cutoff_rad_s : float
        The -3 dB frequency omega_c, rad/s.

    Returns
    -------
    Tf
        1 / B(s / omega_c) with B the normalised Butterworth polynomial.

    Raises
    ------
    InputError
        ``order`` is below 1.
    """
    if order < 1:
        raise InputError(f"expected a filter order >= 1, found {order}", where="filter")
    k = np.arange(1, order + 1)
    poles = np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order))
    den = np.real(np.poly(poles))  # normalised: cutoff 1 rad/s, den[-1] = 1
    tau = 1.0 / cutoff_rad_s
    return Tf(np.ones(1), den * tau ** np.arange(order, -1, -1))


def closed_loop_den(c: Tf, p: Tf) -> Array:
    """Characteristic polynomial D_c D_p + N_c N_p of the unity-feedback loop C P.

    Parameters
    ----------
    c, p : Tf
        Controller and plant (their delays are not included).

    Returns
    -------
    ndarray of float
        Coefficients, descending powers of s.
    """
    return poly_add(poly_mul(c.den, p.den), poly_mul(c.num, p.num))

