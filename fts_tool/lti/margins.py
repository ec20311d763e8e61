"""Stability margins of a loop transfer function L(j omega), MATLAB ``margin``/``allmargin`` style.

Conventions (as MATLAB's Control System Toolbox):

- gain margin: at every phase crossing (L on the negative real axis) gm = 1/|L|; the reported
  margin is the one nearest 0 dB; no phase crossing -> ``inf``.
- phase margin: at every gain crossing (|L| = 1) pm = 180 deg + angle(L), wrapped to (-180, 180];
  the reported margin is the one nearest 0 deg; no gain crossing -> ``inf``. A phase-margin
  spec holds at every crossing in absolute value (|pm| is the phase change that reaches -1).
- delay margin: at every gain crossing pm_rad/omega_c (pm + 2 pi when pm < 0); the minimum.
- stability margin: min |1 + L| = 1/Ms over the grid.

Crossings found on the grid are refined to machine precision with ``scipy.optimize.brentq``
when L is given as a function (phase crossings where |L| < 1e-3, i.e. gain margins above
60 dB, are interpolated); with a measured FRF they are interpolated (log-frequency, linear
in log|L| and in unwrapped phase).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..units import rad_s_to_hz

__all__ = ["Margins", "loop_margins", "nyquist_unstable_closed_loop_poles", "bandwidth_hz"]

LoopFn = Callable[[NDArray[np.float64]], NDArray[np.complex128]]


@dataclass(frozen=True)
class Margins:
    """Margins of one loop. Frequencies in rad/s (``*_rad_s``) with Hz properties.

    ``crossover_hz`` is the *lowest* gain crossover (what a crossover spec constrains);
    ``pm_frequency_hz`` is the crossover where the reported phase margin is measured and
    ``gm_frequency_hz`` the phase crossover of the reported gain margin (MATLAB's Wcp, Wcg).
    """

    gain_margin: float
    phase_margin_deg: float
    gm_frequency_rad_s: float
    pm_frequency_rad_s: float
    delay_margin_s: float
    stability_margin: float
    peak_sensitivity: float
    peak_complementary: float
    gain_margins: NDArray[np.float64] = field(repr=False)
    phase_crossovers_rad_s: NDArray[np.float64] = field(repr=False)
    phase_margins_deg: NDArray[np.float64] = field(repr=False)
    gain_crossovers_rad_s: NDArray[np.float64] = field(repr=False)
    delay_margins_s: NDArray[np.float64] = field(repr=False)

    @property
    def gain_margin_db(self) -> float:
        """Gain margin in dB: 20 log10 of ``gain_margin``, ``inf`` without a phase crossing;
        ``-inf`` when ``gain_margin`` is not positive (0, negative or NaN), which
        :func:`loop_margins` never gives (its margins are 1/|L| > 0)."""
        return float(20 * np.log10(self.gain_margin)) if self.gain_margin > 0 else -np.inf

    @property
    def crossover_hz(self) -> float:
        """Lowest gain-crossover frequency, Hz (``nan`` when |L| never crosses 1)."""
        w = self.gain_crossovers_rad_s
        return rad_s_to_hz(float(np.min(w))) if w.size else float("nan")

    @property
    def pm_frequency_hz(self) -> float:
        """Gain crossover of the reported phase margin, Hz."""
        return rad_s_to_hz(self.pm_frequency_rad_s)

    @property
    def gm_frequency_hz(self) -> float:
        """Phase crossover of the reported gain margin, Hz."""
        return rad_s_to_hz(self.gm_frequency_rad_s)

    @property
    def min_phase_margin_deg(self) -> float:
        """Smallest phase margin over every gain crossover, in absolute value: the phase
        change, lag or lead, that brings L to -1 there (``inf`` without a crossover). A
        crossover in the upper half-plane, e.g. on the circle a resonance draws, has a
        negative MATLAB phase margin (-102 deg at angle +78 deg) but needs 102 deg of lead."""
        pms = np.abs(self.phase_margins_deg)
        return float(np.min(pms)) if pms.size else float("inf")


_FAR = float(np.log(1e-3))


def _refine(fn: Callable[[float], float], a: float, b: float) -> float:
    from scipy.optimize import brentq

    fa, fb = fn(a), fn(b)
    if fa == 0:
        return a
    if fb == 0 or np.sign(fa) == np.sign(fb):
        return b
    return float(brentq(fn, a, b, xtol=1e-14 * b, rtol=4 * np.finfo(float).eps))


def _refine_all(g: Callable[[NDArray[np.float64], NDArray[np.bool_]], NDArray[np.float64]],
                a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Roots of many brackets at once (Illinois false position in log-frequency).

    ``g(x, which)`` returns the function values of the brackets ``which`` at ``x``; every
    iteration is one vectorised call, so a loop with many crossings costs a few evaluations
    of the loop instead of ~10 per crossing. Converges to 1e-13 relative.
    """
    every = np.ones(a.size, dtype=bool)
    a, b = a.astype(float).copy(), b.astype(float).copy()
    fa, fb = g(a, every), g(b, every)
    x = np.where(fa == 0, a, b)
    done = (fa == 0) | (fb == 0) | (np.sign(fa) == np.sign(fb))
    for it in range(80):
        act = np.flatnonzero(~done)
        if act.size == 0:
            break
        la, lb = np.log(a[act]), np.log(b[act])
        den = fb[act] - fa[act]
        lx = np.where(den != 0, lb - fb[act] * (lb - la) / np.where(den != 0, den, 1), 0)
        # false position while it converges fast; bisection once rounding noise in g (near the
        # root) stalls it, which still shrinks the bracket to the tolerance in ~40 halvings
        inside = (lx > np.minimum(la, lb)) & (lx < np.maximum(la, lb)) & (it < 10)
        lx = np.where(inside, lx, (la + lb) / 2)
        xc = np.exp(lx)
        which = np.zeros(a.size, dtype=bool)
        which[act] = True
        fc = g(xc, which)
        flip = np.sign(fc) != np.sign(fb[act])
        a[act] = np.where(flip, b[act], a[act])
        fa[act] = np.where(flip, fb[act], fa[act] / 2)  # Illinois: halve the stale end
        b[act], fb[act], x[act] = xc, fc, xc
        # g is dimensionless (log|L|, or the sine of the angle to the negative real axis), so
        # |g| < 1e-13 is the rounding floor: the root is found
        done[act] = (np.abs(fc) < 1e-13) | (np.abs(b[act] - a[act]) <= 1e-13 * xc)
    return x


def _interp_root(x0: float, x1: float, y0: float, y1: float) -> float:
    # linear in log(omega)
    t = y0 / (y0 - y1)
    return float(np.exp(np.log(x0) + t * (np.log(x1) - np.log(x0))))


def _response_fn(loop: Any) -> LoopFn | None:
    """``loop`` as a function of omega (rad/s), or None for values on the grid.

    An object with a ``response(omega)`` method (fts's ``Tf``, ``DTf``, plant views) is
    evaluated through it. A python-control system is callable too, but at the complex
    frequency s (or z), not at omega: called with omega it would give L(omega), not
    L(j omega) (a 1000/s loop had a phase margin of 180 deg); it is evaluated at
    s = j omega, or z = e^{j omega dt} for a discrete one.
    """
    if hasattr(loop, "dt") and hasattr(loop, "frequency_response") and callable(loop):
        dt = loop.dt
        if dt is None or dt is False or dt == 0:
            return lambda w: np.asarray(loop(1j * np.asarray(w)), dtype=complex).ravel()
        if dt is True:
            raise InputError("expected a python-control system with a sample time, found "
                             "dt=True (unspecified)", where="loop")
        return lambda w: np.asarray(loop(np.exp(1j * np.asarray(w) * float(dt))),
                                    dtype=complex).ravel()
    method = getattr(loop, "response", None)
    if callable(method):
        return cast(LoopFn, method)
    return cast(LoopFn, loop) if callable(loop) else None


def _grid(omega: ArrayLike) -> NDArray[np.float64]:
    """``omega`` as floats, checked: 1-D, at least two points, positive and increasing."""
    w = np.asarray(omega, dtype=float)
    if w.ndim != 1 or w.size < 2 or np.any(np.diff(w) <= 0) or w[0] <= 0:
        raise InputError("expected an increasing grid of positive frequencies",
                         where="omega")
    return w


def _on_grid(fn: LoopFn | None, values: LoopFn | ArrayLike, w: NDArray[np.float64],
             name: str) -> NDArray[np.complex128]:
    """The response on the grid (``fn(w)`` or the values given), checked: one finite value
    per frequency."""
    try:
        v = fn(w) if fn is not None else np.asarray(values, dtype=complex)
    except (TypeError, ValueError):
        raise InputError(f"expected a response function of omega (rad/s), a transfer "
                         f"function or complex values, found {type(values).__name__}",
                         where=name) from None
    if v.shape != w.shape:
        raise InputError(f"expected {name} of shape {w.shape}, found {v.shape}", where=name)
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} response is not finite on the grid", where=name)
    return v


class _Loop:
    """L on the grid, and L at any frequency: exact (function) or interpolated (FRF)."""

    def __init__(self, loop: LoopFn | ArrayLike, omega: ArrayLike):
        w = _grid(omega)
        self.fn: LoopFn | None = _response_fn(loop)
        L = _on_grid(self.fn, loop, w, "loop")
        self.w, self.L = w, L
        self.logmag = np.log(np.maximum(np.abs(L), 1e-300))
        self.phase = np.unwrap(np.angle(L))

    def at(self, x: float) -> complex:
        if self.fn is not None:
            return complex(self.fn(np.array([x]))[0])
        lx = np.log(x)
        lm = np.interp(lx, np.log(self.w), self.logmag)
        ph = np.interp(lx, np.log(self.w), self.phase)
        return complex(np.exp(lm) * np.exp(1j * ph))

    def near_magnitude(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """max |L| of the two grid points around each frequency of ``x``."""
        i = np.clip(np.searchsorted(self.w, x), 1, self.w.size - 1)
        return np.asarray(np.maximum(np.abs(self.L[i - 1]), np.abs(self.L[i])), dtype=float)

    def gain_crossings(self) -> NDArray[np.float64]:
        """Sign changes of log|L|, refined."""
        w, lm = self.w, self.logmag
        idx = np.flatnonzero(np.sign(lm[:-1]) != np.sign(lm[1:]))
        if self.fn is None or idx.size == 0:
            return np.array([_interp_root(w[i], w[i + 1], lm[i], lm[i + 1]) for i in idx])
        fn = self.fn
        return _refine_all(lambda x, _: np.log(np.abs(fn(x))), w[idx], w[idx + 1])

    def phase_crossings(self) -> NDArray[np.float64]:
        """Where the unwrapped phase crosses an odd multiple of -180 deg, refined."""
        w, ph = self.w, self.phase
        k = np.floor((ph + np.pi) / (2 * np.pi))  # branch index of phase + pi
        idx = np.flatnonzero(k[:-1] != k[1:])
        levels = 2 * np.pi * np.maximum(k[idx], k[idx + 1]) - np.pi
        out = np.array([_interp_root(w[i], w[i + 1], ph[i] - lev, ph[i + 1] - lev)
                        for i, lev in zip(idx, levels, strict=True)])
        # a crossing where |L| < 1e-3 (a gain margin above 60 dB, e.g. the phase of a delay
        # wrapping at high frequency) keeps its interpolated frequency: refining changes nothing
        near = np.maximum(self.logmag[idx], self.logmag[idx + 1]) > _FAR
        if self.fn is not None and np.any(near):
            fn = self.fn
            rot = np.exp(-1j * (levels[near] + np.pi))

            def imag_rot(x: NDArray[np.float64], which: NDArray[np.bool_]
                         ) -> NDArray[np.float64]:
                # Im L changes sign exactly where L crosses the negative real axis
                v = fn(x) * rot[which]
                return np.asarray(np.imag(v) / np.maximum(np.abs(v), 1e-300), dtype=float)

            out[near] = _refine_all(imag_rot, w[idx[near]], w[idx[near] + 1])
        return out


def loop_margins(loop: LoopFn | ArrayLike, omega: ArrayLike) -> Margins:
    """Gain, phase and delay margins and peak sensitivities of a loop L.

    Parameters
    ----------
    loop : callable, Tf, python-control system or (n,) array_like of complex
        L(j omega) as a function of omega (rad/s; crossings then refined exactly), an object
        with a ``response(omega)`` method (fts's ``Tf``), a python-control system (evaluated
        at s = j omega, or z = e^{j omega dt}), or its values on ``omega`` (a measured FRF;
        crossings interpolated).
    omega : (n,) array_like, rad/s
        Increasing grid; it must resolve every lightly damped mode
        (see :func:`fts_tool.lti.frequency_grid`).

    Returns
    -------
    Margins
        The reported margins (MATLAB conventions above) and every crossing; frequencies in
        rad/s (``*_rad_s``), with Hz properties.

    Raises
    ------
    InputError
        ``omega`` is not an increasing grid of positive frequencies, or the loop's values
        are not one finite complex number per frequency.
    """
    lp = _Loop(loop, omega)
    wc = lp.gain_crossings()
    pm = np.array([(np.degrees(np.angle(lp.at(x))) + 180.0 + 180.0) % 360.0 - 180.0
                   for x in wc])
    pm = np.where(pm == -180.0, 180.0, pm)
    wp = lp.phase_crossings()
    mags = np.array([abs(lp.at(x)) for x in wp])
    # a zero on the axis (a notch with undamped zeros, placed at a plant mode) turns the
    # phase by 180 deg as L passes through the origin: no crossing of the negative real axis
    # (refined onto the zero, |L| may even round to exactly 0)
    through_origin = mags <= 1e-9 * lp.near_magnitude(wp)
    wp, mags = wp[~through_origin], mags[~through_origin]
    gms = 1.0 / mags
    if gms.size:
        j = int(np.argmin(np.abs(np.log(gms))))
        gm, wgm = float(gms[j]), float(wp[j])
    else:
        gm, wgm = np.inf, np.nan
    if pm.size:
        j = int(np.argmin(np.abs(pm)))
        pmr, wpm = float(pm[j]), float(wc[j])
        dms = np.where(pm >= 0, np.radians(pm), np.radians(pm) + 2 * np.pi) / wc
        dm = float(np.min(dms))
    else:
        pmr, wpm, dm = np.inf, np.nan, np.inf
        dms = np.array([])
    one_plus = np.abs(1.0 + lp.L)
    sm = float(np.min(one_plus))
    mt = float(np.max(np.abs(lp.L) / np.maximum(one_plus, 1e-300)))
    return Margins(
        gain_margin=gm, phase_margin_deg=pmr, gm_frequency_rad_s=wgm,
        pm_frequency_rad_s=wpm, delay_margin_s=dm, stability_margin=sm,
        peak_sensitivity=1.0 / sm if sm > 0 else np.inf, peak_complementary=mt,
        gain_margins=gms, phase_crossovers_rad_s=wp, phase_margins_deg=pm,
        gain_crossovers_rad_s=wc, delay_margins_s=dms,
    )


def nyquist_unstable_closed_loop_poles(L: ArrayLike, omega: ArrayLike, *,
                                       open_loop_unstable: int = 0,
                                       origin_poles: int = 0) -> int:
    """Number of closed-loop poles in the right half-plane from the Nyquist criterion.

    Z = P - Phi/(2 pi), with Phi the phase change of 1 + L along the Nyquist contour:
    twice the change over omega in (0, inf) (conjugate symmetry) minus ``origin_poles``*pi for
    the indentation to the right of the poles at s = 0. The grid must start well below and end
    well above crossover (|L| << 1 at the top), and resolve every resonance.

    Parameters
    ----------
    L : (n,) array_like of complex
        Loop response on ``omega``.
    omega : (n,) array_like, rad/s
        Increasing grid on which ``L`` is given.
    open_loop_unstable : int
        P, the number of open-loop poles in the open right half-plane.
    origin_poles : int
        Number of open-loop poles at s = 0 (integrators).

    Returns
    -------
    int
        Z, the number of closed-loop poles in the open right half-plane (0: stable).

    Raises
    ------
    InputError
        1 + L is zero on the grid (marginally stable), or the count is not within 0.1 of an
        integer (the grid does not resolve the loop).
    """
    g = 1.0 + np.asarray(L, dtype=complex)
    if np.any(np.abs(g) == 0):
        raise InputError("the loop passes through -1: marginally stable", where="loop")
    delta = float(np.sum(np.angle(g[1:] / g[:-1])))
    phi = 2 * delta - origin_poles * np.pi
    z = open_loop_unstable - phi / (2 * np.pi)
    zi = int(round(z))
    if abs(z - zi) > 0.1:
        raise InputError(f"Nyquist count is not an integer ({z:.2f}); the grid does not resolve "
                         "the loop", where="loop", hint="use a denser or wider grid; for a "
                         "measured FRF, give the plant's poles at the origin "
                         "(${open_loop_integrators}) and in the right half-plane "
                         "(${open_loop_unstable_poles})")
    return zi


def bandwidth_hz(T: LoopFn | ArrayLike, omega: ArrayLike, *, drop_db: float = -3.0) -> float:
    """First frequency (Hz) where |T| falls ``drop_db`` below its low-frequency value.

    As MATLAB ``bandwidth``: relative to the DC gain, evaluated at s = j 1e-6 omega[0] when T is
    a function (at the lowest grid frequency for sampled data); ``inf`` when the response never
    drops that far on the grid.

    Parameters
    ----------
    T : callable, Tf, python-control system or (n,) array_like of complex
        The closed loop T(j omega) as a function of omega (rad/s; the crossing is then
        refined), an object with a ``response(omega)`` method, a python-control system
        (evaluated at s = j omega), or its values on ``omega``.
    omega : (n,) array_like, rad/s
        Increasing grid.
    drop_db : float
        The level below the low-frequency gain, dB (negative; -3 dB as MATLAB).

    Returns
    -------
    float
        The bandwidth in Hz (``inf`` when |T| stays above the level on the grid).

    Raises
    ------
    InputError
        ``omega`` is not an increasing grid of positive frequencies, the values are not one
        finite number per frequency, or ``drop_db`` is not negative.
    """
    if not (isinstance(drop_db, int | float) and drop_db < 0):
        raise InputError(f"expected a negative level in dB (MATLAB's -3), found {drop_db!r}",
                         where="drop_db")
    w = _grid(omega)
    fn = _response_fn(T)
    values = _on_grid(fn, T, w, "T")
    db = 20 * np.log10(np.abs(values))
    dc = 20 * np.log10(abs(fn(np.array([w[0] * 1e-6]))[0])) if fn is not None else db[0]
    level = dc + drop_db
    below = np.flatnonzero(db < level)
    if below.size == 0:
        return float("inf")
    i = int(below[0])
    if i == 0:
        return rad_s_to_hz(float(w[0]))
    if fn is not None:
        x = _refine(lambda x: float(20 * np.log10(abs(fn(np.array([x]))[0])) - level),
                    w[i - 1], w[i])
    else:
        x = _interp_root(w[i - 1], w[i], db[i - 1] - level, db[i] - level)
    return rad_s_to_hz(x)
