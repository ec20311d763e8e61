"""Frequency grids that resolve lightly damped modes (the harold habit)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._args import whole_number
from ..errors import InputError
from ..units import hz_to_rad_s
from .tf import Tf, trim

__all__ = ["frequency_grid"]


def frequency_grid(f_min_hz: float, f_max_hz: float, n: int,
                   systems: Iterable[Tf | ArrayLike] | None = None, *, per_mode: int = 200,
                   extra_hz: ArrayLike | None = None) -> NDArray[np.float64]:
    """Log-spaced grid in rad/s, densified around lightly damped poles.

    A mode with natural frequency wn and damping zeta gets ``per_mode`` extra points spread
    over wn*(1 +/- 8 zeta) (its half-power band is wn*(1 +/- zeta)), so a high-Q piezo
    resonance is resolved whatever ``n`` is.

    Parameters
    ----------
    f_min_hz, f_max_hz : float, Hz
        The band, 0 < f_min_hz < f_max_hz.
    n : int
        Number of log-spaced points.
    systems : iterable of Tf or denominator coefficients, optional
        Their lightly damped poles (zeta < 0.2) inside the band are refined.
    per_mode : int
        Extra points per lightly damped mode.
    extra_hz : array_like, Hz, optional
        Frequencies added as they are.

    Returns
    -------
    omega : (m,) ndarray, rad/s, sorted and unique

    Raises
    ------
    InputError
        The band is empty, not positive or not finite, fewer than 2 log-spaced points, a
        negative ``per_mode``, or ``extra_hz`` not positive, finite frequencies.
    """
    if not (f_min_hz > 0 and f_max_hz > f_min_hz and np.isfinite(f_max_hz)):
        raise InputError(f"expected 0 < f_min < f_max < inf, found {f_min_hz} and {f_max_hz} Hz",
                         where="frequency grid")
    n = whole_number(n, "n", lo=2, what="grid points")
    per_mode = whole_number(per_mode, "per_mode", lo=0, what="points per mode")
    parts = [hz_to_rad_s(np.geomspace(f_min_hz, f_max_hz, n))]
    for item in systems or []:
        roots = item.poles if isinstance(item, Tf) else np.roots(trim(item))
        for r in roots:
            wn = abs(r)
            if wn == 0 or r.imag <= 0:
                continue
            zeta = -r.real / wn
            if zeta < 0.2 and hz_to_rad_s(f_min_hz) < wn < hz_to_rad_s(f_max_hz):
                half = max(8 * zeta, 1e-4) * wn
                # quadratic spacing puts most points at the peak
                u = np.linspace(-1, 1, per_mode)
                parts.append(wn + half * np.sign(u) * u**2)
    if extra_hz is not None:
        if isinstance(extra_hz, str | bytes):
            raise InputError(f"expected frequencies in Hz, found {extra_hz!r}", where="extra_hz")
        extra = np.atleast_1d(np.asarray(extra_hz, float))
        if not np.all(np.isfinite(extra) & (extra > 0)):
            raise InputError("expected positive, finite frequencies in Hz", where="extra_hz")
        parts.append(hz_to_rad_s(extra))
    omega = np.unique(np.concatenate(parts))
    return omega[(omega > 0)]
