"""Controller structures that stay linear in their parameters, so the design stays an LP.

C(s) = F(s) * sum_i rho_i phi_i(s): a basis phi (PID of the FTS paper's Eq. 9, or a Laguerre
basis of order n as in Karimi's frequency-domain toolbox) times fixed filters F (notches, a
low-pass roll-off). L(jw) = C(jw) P(jw) is then linear in rho at every frequency, which is all
the margin and crossover lines of Eq. 11 need. Every structure has an integrator, and its
integral gain ki = lim_{s->0} s C(s) is one parameter (F has unit DC gain), the one the design
maximises (the FTS paper's rho2).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..artefacts import FilterRecord, StructureRecord
from ..errors import InputError
from ..lti import Tf, butterworth, poly_add, poly_mul

__all__ = ["Filter", "Structure", "notch", "lowpass", "auto_notches", "STRUCTURES"]

STRUCTURES = ("pid", "laguerre")

CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class Filter:
    """A fixed filter with unit DC gain: a notch or a Butterworth low-pass."""

    kind: Literal["notch", "lowpass"]
    frequency_hz: float
    zeta_zero: float = 0.0
    zeta_pole: float = 0.5
    order: int = 2
    placed: Literal["given", "auto"] = "given"

    def tf(self) -> Tf:
        """The filter as a transfer function."""
        w = 2 * np.pi * self.frequency_hz
        if self.kind == "lowpass":
            return butterworth(self.order, w)
        return Tf([1.0, 2 * self.zeta_zero * w, w * w], [1.0, 2 * self.zeta_pole * w, w * w])

    def record(self) -> FilterRecord:
        """The artefact record."""
        if self.kind == "lowpass":
            return FilterRecord(kind="lowpass", frequency_hz=self.frequency_hz,
                                order=self.order, placed=self.placed)
        return FilterRecord(kind="notch", frequency_hz=self.frequency_hz,
                            zeta_zero=self.zeta_zero, zeta_pole=self.zeta_pole,
                            placed=self.placed)


def notch(frequency_hz: float, zeta_zero: float = 0.0, zeta_pole: float = 0.5,
          placed: Literal["given", "auto"] = "given") -> Filter:
    """(s^2 + 2 zeta_zero w s + w^2)/(s^2 + 2 zeta_pole w s + w^2): depth zeta_zero/zeta_pole
    at w, width set by zeta_pole.

    Parameters
    ----------
    frequency_hz : float
        The notch frequency w/(2 pi), Hz, positive and finite.
    zeta_zero : float
        The zeros' damping (0: infinitely deep), dimensionless.
    zeta_pole : float
        The poles' damping, which sets the width, dimensionless; zeta_zero < zeta_pole <= 2.
    placed : {"given", "auto"}
        Whether the user gave the notch or :func:`auto_notches` placed it (recorded only).

    Returns
    -------
    Filter
        The notch, unit gain at DC and at high frequency.

    Raises
    ------
    InputError
        A frequency that is not positive and finite, or dampings outside
        0 <= zeta_zero < zeta_pole <= 2.
    """
    if not (0 < frequency_hz < np.inf):
        raise InputError(f"expected a positive notch frequency, found {frequency_hz} Hz",
                         where="${notch_hz}")
    if not (0 <= zeta_zero < zeta_pole <= 2):
        raise InputError(f"expected 0 <= notch zero damping < pole damping <= 2, found "
                         f"{zeta_zero} and {zeta_pole}", where="${notch_width}")
    return Filter("notch", float(frequency_hz), float(zeta_zero), float(zeta_pole),
                  placed=placed)


def lowpass(frequency_hz: float, order: int = 2) -> Filter:
    """Butterworth roll-off of ``order`` at ``frequency_hz``.

    Parameters
    ----------
    frequency_hz : float
        The -3 dB cut-off, Hz, positive and finite.
    order : int
        The filter's order, 1 to 8.

    Returns
    -------
    Filter
        The low-pass, unit DC gain.

    Raises
    ------
    InputError
        A cut-off that is not positive and finite, or an order outside 1-8.
    """
    if not (0 < frequency_hz < np.inf):
        raise InputError(f"expected a positive low-pass cut-off, found {frequency_hz} Hz",
                         where="${lowpass_hz}")
    if not 1 <= order <= 8:
        raise InputError(f"expected a low-pass order of 1 to 8, found {order}",
                         where="${lowpass_order}")
    return Filter("lowpass", float(frequency_hz), order=int(order))


def auto_notches(model: Tf, above_hz: float, zeta_pole: float = 0.5, max_zeta: float = 0.05,
                 max_count: int = 3) -> list[Filter]:
    """Notches at the plant's lightly damped modes above ``above_hz`` (the crossover).

    The notch zeros sit at the mode (its natural frequency, its damping), so the notch's depth
    is the mode's peak; ``zeta_pole`` sets how wide it is, i.e. how far the mode may move.

    Parameters
    ----------
    model : Tf
        The plant model; its complex pole pairs are the candidate modes.
    above_hz : float
        Only modes with a natural frequency above this, Hz, get a notch.
    zeta_pole : float
        The notches' pole damping (their width); must exceed the modes' damping.
    max_zeta : float
        Only modes damped less than this are notched.
    max_count : int
        The most notches, the lowest modes first.

    Returns
    -------
    list of Filter
        Notches at the modes' natural frequencies (Hz) with zero damping the mode's
        (clipped at 0 for an unstable mode), ``placed="auto"``, in increasing frequency;
        empty when no mode qualifies.

    Raises
    ------
    InputError
        A qualifying mode's damping is not below ``zeta_pole`` (only possible with
        ``zeta_pole <= max_zeta``; named ``${notch_width}``), or ``zeta_pole`` above 2
        (:func:`notch`).
    """
    out: list[Filter] = []
    poles = sorted((p for p in model.poles if p.imag > 0), key=abs)
    for p in poles:
        wn = abs(p)
        zeta = -p.real / wn
        if zeta < max_zeta and wn / (2 * np.pi) > above_hz and len(out) < max_count:
            if not zeta < zeta_pole:
                # said here, about the mode, not as notch()'s dampings the user never gave
                raise InputError(f"expected a notch width above the damping {zeta:.3g} of the "
                                 f"plant's mode at {wn / (2 * np.pi):.4g} Hz that ${{auto_notch}} "
                                 f"notches, found {zeta_pole:g}", where="${notch_width}")
            out.append(notch(wn / (2 * np.pi), max(zeta, 0.0), zeta_pole, placed="auto"))
    return out


@dataclass(frozen=True)
class Structure:
    """C(s) = F(s) sum_i rho_i phi_i(s) (see the module docstring).

    Attributes
    ----------
    kind : {"pid", "laguerre"}
    derivative_pole_rad_s : float
        W of Eq. 9 (pid).
    order : int
        Number of Laguerre terms besides the integrator (laguerre).
    laguerre_pole_rad_s : float
        a of the Laguerre basis (laguerre).
    filters : tuple of Filter
    sign : float
        +1, or -1 for a plant of negative gain: C(s) = sign F(s) sum_i rho_i phi_i(s), so the
        parameters rho of the design stay those of the positive plant -P.
    """

    kind: Literal["pid", "laguerre"] = "pid"
    derivative_pole_rad_s: float = 5e4
    order: int = 4
    laguerre_pole_rad_s: float = 2 * np.pi * 1000.0
    filters: tuple[Filter, ...] = field(default_factory=tuple)
    sign: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in STRUCTURES:
            raise InputError(f"unknown controller structure {self.kind!r}; expected one of: "
                             f"{', '.join(STRUCTURES)}", where="${structure}")
        if self.kind == "pid" and not 0 < self.derivative_pole_rad_s < np.inf:
            raise InputError(f"expected a positive derivative-filter pole, found "
                             f"{self.derivative_pole_rad_s} rad/s",
                             where="${derivative_pole_rad_s}")
        if self.kind == "laguerre":
            if not 1 <= self.order <= 12:
                raise InputError(f"expected a Laguerre order of 1 to 12, found {self.order}",
                                 where="${laguerre_order}")
            if not 0 < self.laguerre_pole_rad_s < np.inf:
                raise InputError(f"expected a positive Laguerre pole, found "
                                 f"{self.laguerre_pole_rad_s} rad/s", where="${laguerre_pole_hz}")

    @property
    def names(self) -> list[str]:
        """Parameter names, in basis order."""
        if self.kind == "pid":
            return ["kp", "ki", "kd"]
        return ["ki"] + [f"r{i}" for i in range(self.order)]

    @property
    def size(self) -> int:
        """Number of parameters."""
        return len(self.names)

    @property
    def integral_index(self) -> int:
        """Position of ki in the parameters."""
        return 1 if self.kind == "pid" else 0

    def with_filters(self, filters: list[Filter]) -> Structure:
        """The same basis with other fixed filters."""
        return replace(self, filters=tuple(filters))

    def filter_tf(self) -> Tf:
        """F(s), the product of the fixed filters (1 without any)."""
        f = Tf([1.0], [1.0])
        for x in self.filters:
            f = f * x.tf()
        return f

    def basis(self, s: ArrayLike) -> CArray:
        """F(s) phi_i(s) at complex points ``s``: shape (len(s), size); C(s) = basis @ rho."""
        x = np.asarray(s, dtype=complex)
        if self.kind == "pid":
            w = self.derivative_pole_rad_s
            cols = [np.ones_like(x), 1 / x, w * x / (x + w)]
        else:
            a = self.laguerre_pole_rad_s
            g = (x - a) / (x + a)
            cols = [1 / x] + [g**i for i in range(self.order)]
        f = self.sign * (self.filter_tf().at(x) if self.filters else 1.0)
        return np.asarray(np.stack(cols, axis=-1) * np.asarray(f)[..., None], dtype=complex)

    def basis_tfs(self) -> list[Tf]:
        """F(s) phi_i(s) as transfer functions (to discretise the basis one by one)."""
        if self.kind == "pid":
            w = self.derivative_pole_rad_s
            phis = [Tf([1.0], [1.0]), Tf([1.0], [1.0, 0.0]), Tf([w, 0.0], [1.0, w])]
        else:
            a = self.laguerre_pole_rad_s
            g = Tf([1.0, -a], [1.0, a])
            phis = [Tf([1.0], [1.0, 0.0]), Tf([1.0], [1.0])]
            for _ in range(1, self.order):
                phis.append(phis[-1] * g)
        f = self.filter_tf() * self.sign
        return [p * f for p in phis] if self.filters or self.sign != 1.0 else phis

    def tf(self, rho: ArrayLike) -> Tf:
        """C(s) as one transfer function."""
        r = np.asarray(rho, dtype=float)
        if r.shape != (self.size,):
            raise InputError(f"expected {self.size} parameters, found {r.shape}",
                             where="${controller}")
        if self.kind == "pid":
            kp, ki, kd = r
            w = self.derivative_pole_rad_s
            c = Tf(np.array([kp + kd * w, kp * w + ki, ki * w]), np.array([1.0, w, 0.0]))
        else:
            c = self._laguerre_tf(r)
        c = c * self.filter_tf() if self.filters else c
        return c * self.sign if self.sign != 1.0 else c

    def _laguerre_tf(self, r: NDArray[np.float64]) -> Tf:
        # common denominator s (s + a)^(n-1):
        # ki (s + a)^(n-1) + s sum_i r_i (s - a)^i (s + a)^(n-1-i)
        a, n = self.laguerre_pole_rad_s, self.order
        plus, minus = np.array([1.0, a]), np.array([1.0, -a])

        def power(p: NDArray[np.float64], k: int) -> NDArray[np.float64]:
            out = np.ones(1)
            for _ in range(k):
                out = poly_mul(out, p)
            return out

        num = r[0] * power(plus, n - 1)
        for i in range(n):
            term = poly_mul(np.array([r[i + 1], 0.0]),
                            poly_mul(power(minus, i), power(plus, n - 1 - i)))
            num = poly_add(num, term)
        return Tf(num, poly_mul(np.array([1.0, 0.0]), power(plus, n - 1)))

    def record(self, rho: ArrayLike) -> StructureRecord:
        """The artefact record of this structure with parameters ``rho``."""
        r = [float(v) for v in np.asarray(rho, dtype=float)]
        return StructureRecord(
            kind=self.kind, names=self.names, parameters=r,
            derivative_pole_rad_s=self.derivative_pole_rad_s if self.kind == "pid" else None,
            laguerre_pole_rad_s=self.laguerre_pole_rad_s if self.kind == "laguerre" else None,
            order=self.order if self.kind == "laguerre" else None,
            filters=[f.record() for f in self.filters], sign=int(self.sign))
