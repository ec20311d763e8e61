"""Linear-system helpers shared by tuning and verification.

Transfer functions are kept as ``(num, den)`` coefficient arrays in descending powers of s
(SI units); python-control objects are made on request. Frequency responses are evaluated
directly with ``numpy.polyval`` so that any grid, including a pure delay, costs one vector op.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError

if TYPE_CHECKING:
    import control

    from .artefacts.models import Controller, Plant

__all__ = [
    "Tf",
    "freq_response",
    "frequency_grid",
    "poly_mul",
    "poly_add",
    "tf_mul",
    "tf_add",
    "tf_inv",
    "plant_tf",
    "controller_tf",
    "plant_model_parts",
    "to_control",
    "butterworth",
    "closed_loop_den",
    "is_hurwitz",
    "relative_degree",
]

Tf = tuple[NDArray[np.float64], NDArray[np.float64]]


def _trim(p: ArrayLike) -> NDArray[np.float64]:
    a = np.atleast_1d(np.asarray(p, dtype=float))
    nz = np.flatnonzero(a)
    return a[nz[0]:] if nz.size else np.zeros(1)


def poly_mul(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    return np.convolve(_trim(a), _trim(b))


def poly_add(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    a, b = _trim(a), _trim(b)
    n = max(a.size, b.size)
    return _trim(np.pad(a, (n - a.size, 0)) + np.pad(b, (n - b.size, 0)))


def tf_mul(*tfs: Tf) -> Tf:
    num, den = np.ones(1), np.ones(1)
    for n, d in tfs:
        num, den = poly_mul(num, n), poly_mul(den, d)
    return num, den


def tf_add(a: Tf, b: Tf) -> Tf:
    return poly_add(poly_mul(a[0], b[1]), poly_mul(b[0], a[1])), poly_mul(a[1], b[1])


def tf_inv(a: Tf) -> Tf:
    return _trim(a[1]), _trim(a[0])


def relative_degree(num: ArrayLike, den: ArrayLike) -> int:
    return _trim(den).size - _trim(num).size


def freq_response(num: ArrayLike, den: ArrayLike, omega: ArrayLike,
                  delay_s: float = 0.0) -> NDArray[np.complex128]:
    """G(j omega) of num/den * exp(-s delay).

    Parameters
    ----------
    omega : (n,) array_like, rad/s
    """
    s = 1j * np.asarray(omega, dtype=float)
    g = np.polyval(np.asarray(num, float), s) / np.polyval(np.asarray(den, float), s)
    if delay_s:
        g = g * np.exp(-s * delay_s)
    return g


def frequency_grid(f_min_hz: float, f_max_hz: float, n: int,
                   dens: list[ArrayLike] | None = None, *, per_mode: int = 200,
                   extra_hz: ArrayLike | None = None) -> NDArray[np.float64]:
    """Log-spaced grid in rad/s, densified around lightly damped poles.

    A mode with natural frequency wn and damping zeta gets ``per_mode`` extra points spread
    over wn*(1 +/- 8 zeta) (its half-power band is wn*(1 +/- zeta)), so a high-Q piezo
    resonance is resolved whatever ``n`` is (the harold habit).

    Returns
    -------
    omega : (m,) ndarray, rad/s, sorted and unique
    """
    if not (f_min_hz > 0 and f_max_hz > f_min_hz):
        raise InputError(f"expected 0 < f_min < f_max, found {f_min_hz} and {f_max_hz} Hz",
                         where="frequency grid")
    parts = [2 * np.pi * np.geomspace(f_min_hz, f_max_hz, n)]
    for den in dens or []:
        roots = np.roots(_trim(den))
        for r in roots:
            wn = abs(r)
            if wn == 0 or r.imag <= 0:
                continue
            zeta = -r.real / wn
            if zeta < 0.2 and 2 * np.pi * f_min_hz < wn < 2 * np.pi * f_max_hz:
                half = max(8 * zeta, 1e-4) * wn
                # cosine spacing puts most points at the peak
                u = np.linspace(-1, 1, per_mode)
                parts.append(wn + half * np.sign(u) * u**2)
    if extra_hz is not None:
        parts.append(2 * np.pi * np.atleast_1d(np.asarray(extra_hz, float)))
    omega = np.unique(np.concatenate(parts))
    return omega[(omega > 0)]


def plant_model_parts(plant: Plant, *, where: str = "plant") -> tuple[Tf, float]:
    """(num, den), delay_s of a plant's parametric model; error if it has none."""
    if plant.model is None:
        raise InputError("expected a parametric 'model' in the plant, found only "
                         + ("'frf'" if plant.frf is not None else "'physical'"), where=where,
                         hint="use --use-frf to design on the measured FRF")
    m = plant.model
    return (np.asarray(m.num, float), np.asarray(m.den, float)), float(m.delay_s)


def to_control(num: ArrayLike, den: ArrayLike) -> control.TransferFunction:
    import control

    return control.tf(np.asarray(num, float), np.asarray(den, float))


def plant_tf(plant: Plant) -> control.TransferFunction:
    """Delay-free part of the plant model as ``control.TransferFunction``.

    The delay (``plant.model.delay_s``) is not included; combine it with ``control.pade`` if a
    rational approximation is needed.
    """
    (num, den), _ = plant_model_parts(plant)
    return to_control(num, den)


def controller_tf(controller: Controller) -> control.TransferFunction:
    """Feedback controller C(s) as ``control.TransferFunction``."""
    return to_control(controller.feedback.num, controller.feedback.den)


def butterworth(order: int, cutoff_rad_s: float) -> Tf:
    """Butterworth low-pass with unit DC gain (FTS paper Eq. 12 for order 3).

    Eq. 12 writes (tau s + 1)((tau s)^2 + tau s + 1) with tau = 1/omega_c: the third-order
    Butterworth. (The paper's "tau = 2 pi / omega" is a typo; see docs/reproduction.md.)
    """
    if order < 1:
        raise InputError(f"expected a filter order >= 1, found {order}", where="filter")
    k = np.arange(1, order + 1)
    poles = np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order))
    den = np.real(np.poly(poles))  # normalised: cutoff 1 rad/s, den[-1] = 1
    tau = 1.0 / cutoff_rad_s
    den_scaled = den * tau ** np.arange(order, -1, -1)
    return np.ones(1), den_scaled


def closed_loop_den(c: Tf, p: Tf) -> NDArray[np.float64]:
    """Characteristic polynomial D_c D_p + N_c N_p of the unity-feedback loop C P."""
    return poly_add(poly_mul(c[1], p[1]), poly_mul(c[0], p[0]))


def is_hurwitz(poly: ArrayLike) -> bool:
    """All roots strictly in the open left half-plane."""
    p = _trim(poly)
    if p.size == 1:
        return True
    return bool(np.all(np.roots(p).real < 0))

