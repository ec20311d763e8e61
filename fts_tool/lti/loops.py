"""One loop, analysed the same way by tuning and verification.

A :class:`PlantView` is a plant as a loop sees it: continuous (its model with the delay, or a
measured FRF) or sampled (the exact ZOH equivalent of the model with its fractional delay, or
the FRF times the hold, and the computation delay). :func:`analyse_loop` gives the margins of
C P on a grid that resolves the plant, the exact closed-loop stability and the specs each
margin breaks (:class:`LoopSpecs`), with the frequencies where they break, so a designer can
refine its grid there.

Specs, read as a control engineer reads them (MATLAB ``allmargin``): every gain crossover has a
phase margin of at least ``phase_margin_deg`` in absolute value (the phase lag or lead that
brings L to -1 there); every crossing of the negative real axis keeps
|L| <= 1/g (or |L| >= g for the low-frequency crossings of a conditionally stable loop), i.e.
|log |L|| >= log g; the lowest gain crossover is at least ``crossover_hz``; optionally
max |S| <= ``max_sensitivity``; and the closed loop is stable.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..units import hz_to_rad_s, rad_s_to_hz
from .discrete import DTf, StateSpace, cascade_realise, discretize
from .grid import frequency_grid
from .margins import Margins, loop_margins, nyquist_unstable_closed_loop_poles
from .sampled import (
    ZohPlant,
    closed_loop_eigenvalues,
    controller_state_space,
    feedback_matrix,
    frf_zoh,
    tustin_dtf,
    zoh_plant,
)
from .tf import Tf, origin_poles, rhp_poles

__all__ = ["PlantView", "LoopSpecs", "Violation", "LoopResult", "analyse_loop",
           "nyquist_count", "InputLoop", "input_loop_controller", "controller_as_run",
           "check_frf_asymptote", "sampled_nyquist_count"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class PlantView:
    """A plant as a loop sees it.

    Attributes
    ----------
    model : Tf or None
        Continuous model with its delay (None when only an FRF is known).
    freq_hz, h : arrays or None
        A measured FRF (used when ``model`` is None or ``use_frf``).
    sample_rate_hz : float or None
        Rate of the sampled loop; None for the continuous loop.
    computation_delay_samples : int
        Whole samples between measuring and applying a command (sampled loops).
    integrators : int
        Poles at s = 0 of the plant (from the model, or declared for an FRF).
    unstable_poles : int
        Poles with Re > 0 (from the model, or declared for an FRF).
    """

    model: Tf | None = None
    freq_hz: Array | None = None
    h: CArray | None = None
    sample_rate_hz: float | None = None
    computation_delay_samples: int = 0
    integrators: int = 0
    unstable_poles: int = 0
    use_frf: bool = False
    zoh: ZohPlant | None = field(default=None, repr=False)

    @classmethod
    def of_model(cls, model: Tf, sample_rate_hz: float | None = None,
                 computation_delay_samples: int = 0, hold_delay_s: float = 0.0) -> PlantView:
        """A parametric plant; ``hold_delay_s`` is delay the model already carries for a hold
        it was identified through (removed before the exact ZOH equivalent adds its own)."""
        zp = None
        if sample_rate_hz is not None:
            zp = zoh_plant(model, sample_rate_hz, max(model.delay_s - hold_delay_s, 0.0))
        return cls(model=model, sample_rate_hz=sample_rate_hz,
                   computation_delay_samples=computation_delay_samples,
                   integrators=origin_poles(model.den), unstable_poles=rhp_poles(model.den),
                   zoh=zp)

    @classmethod
    def of_frf(cls, freq_hz: Array, h: CArray, sample_rate_hz: float | None = None,
               computation_delay_samples: int = 0, integrators: int = 0,
               unstable_poles: int = 0, model: Tf | None = None) -> PlantView:
        """A measured FRF (``model``, when given, only informs the grid and the counts).
        Without a model the declared integrators must be the FRF's low-frequency asymptote
        (:func:`check_frf_asymptote`)."""
        view = cls(model=model, freq_hz=np.asarray(freq_hz, float),
                   h=np.asarray(h, complex), sample_rate_hz=sample_rate_hz,
                   computation_delay_samples=computation_delay_samples,
                   integrators=integrators, unstable_poles=unstable_poles, use_frf=True)
        if model is None:
            check_frf_asymptote(view)
        return view

    @cached_property
    def model_view(self) -> PlantView:
        """The view of ``model`` alone (same loop), for the stability of an FRF plant."""
        assert self.model is not None
        return PlantView.of_model(self.model, self.sample_rate_hz,
                                  self.computation_delay_samples)

    @property
    def sampled(self) -> bool:
        """True for the sampled-data loop."""
        return self.sample_rate_hz is not None

    @property
    def nyquist_rad_s(self) -> float:
        """pi fs for a sampled loop, inf for a continuous one."""
        return np.pi * self.sample_rate_hz if self.sample_rate_hz else np.inf

    def response(self, omega: Array) -> CArray:
        """The plant on ``omega`` (sampled: P_d z^{-m}). An FRF is interpolated between its
        lines (log-frequency, log-magnitude and unwrapped phase), never extrapolated."""
        w = np.asarray(omega, float)
        m = self.computation_delay_samples
        if self.use_frf:
            h = self._frf_at(w)
            if not self.sampled:
                return h
            assert self.sample_rate_hz is not None
            return frf_zoh(rad_s_to_hz(w), h, self.sample_rate_hz, m / self.sample_rate_hz)
        assert self.model is not None
        if not self.sampled:
            return self.model.response(w)
        assert self.zoh is not None
        return np.asarray(self.zoh.response(w) * np.exp(-1j * w * self.zoh.dt * m),
                          dtype=complex)

    def _frf_at(self, w: Array) -> CArray:
        assert self.freq_hz is not None and self.h is not None
        lines = hz_to_rad_s(self.freq_hz)
        lo, hi = lines[0] * (1 - 1e-12), lines[-1] * (1 + 1e-12)
        if np.any(w < lo) or np.any(w > hi):
            raise InputError(f"expected frequencies inside the FRF's band {self.freq_hz[0]:g}-"
                             f"{self.freq_hz[-1]:g} Hz", where="${plant}: frf")
        lx = np.log(lines)
        mag = np.interp(np.log(w), lx, np.log(np.maximum(np.abs(self.h), 1e-300)))
        ph = np.interp(np.log(w), lx, np.unwrap(np.angle(self.h)))
        exact = np.searchsorted(lines, w)
        out = np.exp(mag + 1j * ph)
        out = _resonant_interpolation(lines, self.h, w, out)
        hit = (exact < lines.size) & np.isclose(lines[np.minimum(exact, lines.size - 1)], w,
                                                rtol=1e-12, atol=0.0)
        out[hit] = self.h[exact[hit]]
        return np.asarray(out, dtype=complex)

    def grid(self, f_lo_hz: float, f_hi_hz: float, n: int, *, per_mode: int = 200,
             extra_hz: list[float] | None = None) -> Array:
        """A grid resolving the plant's lightly damped modes (the FRF's own lines for an FRF),
        clipped below the Nyquist frequency of a sampled loop."""
        if self.use_frf:
            assert self.freq_hz is not None
            return hz_to_rad_s(self.freq_hz)
        hi = min(f_hi_hz, rad_s_to_hz(0.999 * self.nyquist_rad_s))
        lo = min(f_lo_hz, hi / 10)
        systems = [self.model] if self.model is not None else []
        return frequency_grid(lo, hi, n, systems, per_mode=per_mode, extra_hz=[
            x for x in (extra_hz or []) if lo < x < hi])


FAST_TURN_DEG = 1.0  # phase turn between lines beyond which a resonance is interpolated


def _cubic(x: Array, y: CArray, at: Array) -> CArray:
    """Lagrange cubics through the four points of each row of (x, y), at ``at``."""
    out = np.zeros(at.size, complex)
    for j in range(4):
        lj = np.ones(at.size)
        for m in range(4):
            if m != j:
                lj = lj * (at - x[:, m]) / (x[:, j] - x[:, m])
        out += lj * y[:, j]
    return out


def _resonant_interpolation(lines: Array, h: CArray, w: Array, out: CArray) -> CArray:
    """``out`` (log-linear interpolation of the FRF ``h`` on ``lines``) with every point
    between two lines whose phase turns by more than :data:`FAST_TURN_DEG` re-interpolated
    by a cubic through the four lines around it, in linear frequency, of 1/H or of H:
    near a lightly damped pole 1/H ~ (s^2 + 2 zeta w s + w^2)/k is a polynomial in s, which
    the cubic holds exactly, and near a zero H is. Of the two, the one that predicts the
    next line (or the one before) better. Log-linear interpolation misses a mode resolved
    by four lines per half-power band by 3 %, which moved a crossover on the mode's circle
    by 2 deg of phase margin."""
    n = lines.size
    if n < 5:
        return out
    turn = np.abs(np.angle(h[1:] / np.where(h[:-1] == 0, 1, h[:-1])))
    i = np.clip(np.searchsorted(lines, w) - 1, 0, n - 2)  # interval of each point
    sel = np.flatnonzero((turn[i] > np.radians(FAST_TURN_DEG)) & (i >= 1) & (i <= n - 3))
    if sel.size == 0:
        return out
    k = i[sel]
    idx = k[:, None] + np.arange(-1, 3)[None, :]  # the four lines i-1 .. i+2
    probe = np.where(k + 3 <= n - 1, k + 3, k - 2)  # a fifth line, to choose by
    x = lines[idx]
    safe = np.where(h == 0, 1, h)
    err = []
    for y in (h, 1 / safe):
        guess = _cubic(x, y[idx], lines[probe])
        err.append(np.abs(guess - y[probe]) / np.maximum(np.abs(y[probe]), 1e-300))
    inverse = err[1] < err[0]
    y = np.where(inverse[:, None], 1 / safe[idx], h[idx])
    est = _cubic(x, y, w[sel])
    est = np.where(inverse, 1 / np.where(est == 0, 1, est), est)
    res = out.copy()
    res[sel] = est
    return res


@dataclass(frozen=True)
class LoopSpecs:
    """What the loop must meet (None = not required)."""

    gain_margin: float | None = None
    phase_margin_deg: float | None = None
    crossover_hz: float | None = None
    max_sensitivity: float | None = None


@dataclass(frozen=True)
class Violation:
    """One broken spec: its name, the value found, the limit, and where (rad/s)."""

    spec: str
    value: float
    limit: float
    omega_rad_s: float

    def describe(self) -> str:
        """'phase margin 43.2 deg < 50 deg at 612 Hz'."""
        unit = {"phase_margin_deg": " deg", "crossover_hz": " Hz"}.get(self.spec, "")
        at = f" at {rad_s_to_hz(self.omega_rad_s):.4g} Hz" if np.isfinite(
            self.omega_rad_s) else ""
        rel = ">" if self.spec == "max_sensitivity" else "<"
        if self.spec == "gain_margin" and self.value > 0:  # abs and dB, as every summary
            return (f"gain margin {self.value:.4g} ({20 * np.log10(self.value):.3g} dB) "
                    f"{rel} {self.limit:.4g} ({20 * np.log10(self.limit):.3g} dB){at}")
        return (f"{self.spec.replace('_deg', '').replace('_', ' ')} {self.value:.4g}{unit} "
                f"{rel} {self.limit:.4g}{unit}{at}")


@dataclass
class LoopResult:
    """Margins, stability and the specs the loop breaks."""

    omega: Array
    loop: CArray
    margins: Margins
    stable: bool
    unstable_closed_loop_poles: int | None
    violations: list[Violation] = field(default_factory=list)
    undecided: str = ""  # why the stability could not be decided (then stable is False)

    @property
    def meets_specs(self) -> bool:
        """Stable and no spec broken."""
        return self.stable and not self.violations


def nyquist_count(loop_fn: Callable[[Array], CArray], omega: Array, *,
                  open_loop_unstable: int = 0, origin_poles: int = 0,
                  max_points: int = 400_000) -> int:
    """Closed-loop right-half-plane poles by the Nyquist criterion, on a grid refined until every
    step of arg(1 + L) is below pi/8 and extended until |L| is small at the top and the
    integrators dominate at the bottom (so the count is an integer by construction).

    Parameters
    ----------
    loop_fn : callable
        L(j omega) for an array of omega (rad/s).
    omega : (n,) ndarray of float
        The starting grid, rad/s, increasing.
    open_loop_unstable : int
        Open-loop poles in the open right half-plane.
    origin_poles : int
        Open-loop poles at s = 0.
    max_points : int
        The refinement stops at this many grid points.

    Returns
    -------
    int
        The number of unstable closed-loop poles (0: stable).

    Raises
    ------
    InputError
        The loop passes through -1, or the count is still not an integer (see
        :func:`nyquist_unstable_closed_loop_poles`).
    """
    w = np.asarray(omega, float)
    lo, hi = w[0], w[-1]
    for _ in range(12):  # extend the ends
        edge = loop_fn(np.array([lo, hi]))
        grow = False
        if origin_poles and abs(edge[0]) < 1e4:
            lo, grow = lo / 10, True
        if abs(edge[1]) > 1e-3:
            hi, grow = hi * 10, True
        if not grow:
            break
    w = np.unique(np.concatenate([w, np.geomspace(lo, hi, 200)]))
    values = loop_fn(w)
    for _ in range(30):
        g = 1.0 + values
        step = np.abs(np.angle(g[1:] / g[:-1]))
        bad = np.flatnonzero(step > np.pi / 8)
        if bad.size == 0 or w.size > max_points:
            break
        mids = np.sqrt(w[bad] * w[bad + 1])
        w = np.concatenate([w, mids])
        order = np.argsort(w)
        w = w[order]
        values = np.concatenate([values, loop_fn(mids)])[order]
    return nyquist_unstable_closed_loop_poles(values, w, open_loop_unstable=open_loop_unstable,
                                              origin_poles=origin_poles)


SMALL_LOOP = 0.3  # |L| below which 1 + L cannot wind around the origin
LONG_DELAY_SAMPLES = 60  # beyond it, a sampled loop's stability by the Nyquist count


def sampled_nyquist_count(loop_fn: Callable[[Array], CArray], omega: Array,
                          nyquist_rad_s: float, *, open_loop_unstable: int = 0,
                          origin_poles: int = 0, max_points: int = 400_000) -> int:
    """Closed-loop poles outside the unit circle of a sampled loop by the Nyquist criterion
    on z = e^{j w T}, 0 < w < pi/T, for a loop with a long delay (z^-d is exact in z; its
    d states make the eigenvalues of the closed loop's state matrix cost O(d^3)).

    The grid is refined until every step of arg(1 + L) is below pi/8 wherever |L| reaches
    0.3 at either end, and |L| changes by less than a factor 2 per step wherever it reaches
    0.05: where |L| < 0.3 on both sides (and, resolved, in between) 1 + L stays in the disc
    |1 + L - 1| < 1 and its angle step is the principal one, however fast the delay's phase
    winds there (a 1000-sample delay winds 500 times up to pi/T).

    Parameters
    ----------
    loop_fn : callable
        L_d(e^{j w T}) for an array of w (rad/s), e.g. the loop of a controller and a
        :class:`PlantView` with its computation delay.
    omega : (n,) ndarray of float
        The starting grid, rad/s, increasing; points at or above the Nyquist frequency are
        dropped, and 400 log-spaced points up to just below it are added.
    nyquist_rad_s : float
        pi/T, rad/s: the contour runs up to (1 - 1e-9) of it.
    open_loop_unstable : int
        Open-loop poles outside the unit circle (plant and controller).
    origin_poles : int
        Open-loop poles at z = 1 (integrators); the grid is extended downwards (by decades,
        up to 12) until |L| >= 1e4 at its bottom.
    max_points : int
        The refinement stops once the grid has more points than this.

    Returns
    -------
    int
        The number of closed-loop poles outside the unit circle (0: stable).

    Raises
    ------
    InputError
        The count is not an integer (the grid does not resolve the loop).
    """
    top = nyquist_rad_s * (1 - 1e-9)
    w = np.asarray(omega, float)
    w = w[w < top]
    lo = float(w[0])
    for _ in range(12):  # the integrators dominate at the bottom
        if not origin_poles or abs(loop_fn(np.array([lo]))[0]) >= 1e4:
            break
        lo /= 10
    w = np.unique(np.concatenate([w, np.geomspace(lo, top, 400), [top]]))
    values = loop_fn(w)
    for _ in range(40):
        mag = np.abs(values)
        g = 1.0 + values
        big = np.maximum(mag[1:], mag[:-1])
        turn = (np.abs(np.angle(g[1:] / g[:-1])) > np.pi / 8) & (big >= SMALL_LOOP)
        jump = (np.abs(np.log(mag[1:] / np.maximum(mag[:-1], 1e-300))) > np.log(2.0)) & (
            big >= 0.05)
        bad = np.flatnonzero(turn | jump)
        if bad.size == 0 or w.size > max_points:
            break
        mids = np.sqrt(w[bad] * w[bad + 1])
        w = np.concatenate([w, mids])
        order = np.argsort(w)
        w = w[order]
        values = np.concatenate([values, loop_fn(mids)])[order]
    return nyquist_unstable_closed_loop_poles(values, w, open_loop_unstable=open_loop_unstable,
                                              origin_poles=origin_poles)


def _controller_ss(k: Tf | DTf | InputLoop) -> StateSpace:
    """The controller (or the controller seen at the plant input with a DOB) as the state
    space of its blocks (:func:`fts_tool.lti.sampled.controller_state_space`)."""
    if isinstance(k, InputLoop):
        return controller_state_space(k.c, k.q, k.q_inverse_plant)
    return controller_state_space(k)


def _open_loop_counts(k: Tf | DTf | InputLoop) -> tuple[int, int]:
    """(unstable poles, poles at the origin or z = 1) of the controller, counted on its
    state space (for a DOB: the blocks' own poles and the zeros of 1 - Q)."""
    ss = _controller_ss(k)
    ev = np.linalg.eigvals(ss.A) if ss.A.size else np.zeros(0, complex)
    if ss.dt:
        return (int(np.sum(np.abs(ev) > 1 + 1e-12)), int(np.sum(np.abs(ev - 1.0) < 1e-9)))
    scale = np.maximum(1.0, np.abs(ev))
    return (int(np.sum(ev.real > 1e-9 * scale)), int(np.sum(np.abs(ev) < 1e-9 * scale)))


def _stability(k: Tf | DTf | InputLoop, view: PlantView,
               loop_fn: Callable[[Array], CArray] | None, w: Array, values: CArray
               ) -> tuple[bool, int | None]:
    """Closed-loop stability: the eigenvalues of the interconnected state space (the
    plant's exact ZOH equivalent, or its continuous realisation without a delay, and the
    controller's blocks), else the Nyquist count (an FRF, a continuous delay)."""
    if view.use_frf and view.model is not None:
        # margins come from the measurement, stability from the model (the FRF's band
        # rarely reaches where |L| is small, which the Nyquist count needs)
        mv = view.model_view

        def model_loop(x: Array) -> CArray:
            return np.asarray(k.response(x) * mv.response(x), dtype=complex)

        return _stability(k, mv, model_loop, w, model_loop(w))
    discrete = isinstance(k.c if isinstance(k, InputLoop) else k, DTf)
    if view.sampled and not view.use_frf and discrete:
        assert view.zoh is not None
        delay = view.zoh.delay_samples + view.computation_delay_samples
        if delay > LONG_DELAY_SAMPLES and loop_fn is not None:
            try:
                c_unstable, c_origin = _open_loop_counts(k)
                n = sampled_nyquist_count(loop_fn, w, view.nyquist_rad_s,
                                          open_loop_unstable=view.unstable_poles + c_unstable,
                                          origin_poles=view.integrators + c_origin)
                return n == 0, n
            except InputError:  # the grid did not resolve it: the eigenvalues decide
                pass
        ev = closed_loop_eigenvalues(_controller_ss(k), view.zoh,
                                     view.computation_delay_samples)
        n = int(np.sum(np.abs(ev) >= 1.0 - 1e-12))
        return n == 0, n
    if (not view.sampled and not view.use_frf and not discrete and view.model is not None
            and view.model.delay_s == 0.0):
        p = cascade_realise(view.model)
        poles = np.linalg.eigvals(feedback_matrix(p.A, p.B, p.C, p.D, _controller_ss(k)))
        n = int(np.sum(poles.real >= 0.0))
        return n == 0, n
    c_unstable, c_origin = _open_loop_counts(k)
    p_unstable = view.unstable_poles + c_unstable
    n_origin = view.integrators + c_origin
    if view.use_frf:
        w, values = _frf_closed_contour(k, view, w, values)
    if loop_fn is not None and not view.sampled:
        z = nyquist_count(loop_fn, w, open_loop_unstable=p_unstable, origin_poles=n_origin)
    else:
        z = nyquist_unstable_closed_loop_poles(values, w, open_loop_unstable=p_unstable,
                                               origin_poles=n_origin)
    return z == 0, z


class _Undecided(Exception):
    """The closed-loop stability cannot be decided from the data (an FRF's band)."""


FRF_LOW_DECADES = 4  # how far below its first line an FRF's loop is extended for the count
FRF_TOP_GAIN = 1.0  # |L| below which nothing above the last line can encircle -1
FRF_ASYMPTOTE_DEG = 45.0  # how far the lowest line's phase may be from the integrators' one
FRF_SLOPE_TOL = 0.5  # and its magnitude slope from theirs


def _frf_closed_contour(k: Tf | DTf | InputLoop, view: PlantView, w: Array, values: CArray
                        ) -> tuple[Array, CArray]:
    """The Nyquist contour of a loop on a measured FRF, closed at both ends.

    Below the first line the plant follows the asymptote its declared integrators give,
    P(j w) = |P(j w0)| (w0/w)^n with the phase turning from the measured one to
    -n 90 deg (mod 180) over two decades; the controller is known everywhere. That is the
    plant the declared counts describe, and its count is an integer. Above the last line,
    with |L| < 1 there, 1 + L stays in the right half-plane and returns to the positive real
    axis the short way (L is real at the Nyquist frequency, 0 at infinity). Undecided
    (:class:`_Undecided`) when |L| >= 1 at the last line. The asymptote itself is checked
    against the lowest lines by :func:`check_frf_asymptote`."""
    lines = np.asarray(w, float)
    top = abs(values[-1])
    if top >= FRF_TOP_GAIN:
        raise _Undecided(f"the loop gain at the FRF's highest line ({rad_s_to_hz(lines[-1]):.4g}"
                         f" Hz) is {top:.3g}: a Nyquist count on a measured FRF needs |L| < "
                         f"{FRF_TOP_GAIN:g} there (what the loop does above it is not measured)")
    w0 = float(lines[0])
    ext = w0 * np.logspace(-FRF_LOW_DECADES, 0, 40 * FRF_LOW_DECADES, endpoint=False)
    p0 = complex(view.response(np.array([w0]))[0])
    n = view.integrators
    dev = _asymptote_deviation(view)
    ramp = np.clip(np.log10(ext / w0) / 2 + 1, 0.0, 1.0)  # 0 two decades down, 1 at w0
    p_ext = abs(p0) * (w0 / ext) ** n * np.exp(1j * (np.angle(p0) - dev * (1 - ramp)))
    l_ext = np.asarray(k.response(ext) * p_ext, dtype=complex)
    # above the last line, with |L| < 1, 1 + L returns to the positive real axis (L real at
    # the Nyquist frequency, or 0 at infinity) the short way: close it with L = 0
    return (np.concatenate([ext, lines, [lines[-1] * (1 + 1e-9)]]),
            np.concatenate([l_ext, values, [0.0]]))


def _asymptote_deviation(view: PlantView) -> float:
    """The phase (rad) between an FRF's lowest line and the asymptote its declared
    integrators give (real times (j w)^-n: -n 90 deg, or 180 deg more for a negative gain,
    e.g. a pole in the right half-plane), reduced to (-90, 90] deg."""
    assert view.freq_hz is not None
    p0 = complex(view.response(np.array([hz_to_rad_s(view.freq_hz[0])]))[0])
    n = view.integrators
    return float((np.angle(p0) + n * np.pi / 2 + np.pi / 2) % np.pi - np.pi / 2)


def check_frf_asymptote(view: PlantView) -> None:
    """Refuse an FRF whose lowest lines are not where its declared integrators dominate:
    their magnitude slope more than 0.5 from -n (over a quarter decade at most), or their
    phase more than 45 deg from -n 90 deg (mod 180). The Nyquist count closes the contour
    below the lowest line with that asymptote (:func:`_frf_closed_contour`).

    Parameters
    ----------
    view : PlantView
        A view of a measured FRF (``freq_hz`` set, increasing); its ``integrators`` are the
        declared poles at s = 0, n. Its ``response`` is read at the lowest line and at the
        last line within a quarter decade of it (the second line at least).

    Raises
    ------
    InputError
        Fewer than 2 lines (no slope to check; named ``${plant}: frf``), or lines off the
        asymptote (named ``${open_loop_integrators}``).
    """
    assert view.freq_hz is not None
    if view.freq_hz.size < 2:  # lines[[0, last]] below needs a second line
        raise InputError(f"expected at least 2 FRF lines to check the asymptote of the "
                         f"declared integrators on, found {view.freq_hz.size}",
                         where="${plant}: frf")
    lines = hz_to_rad_s(view.freq_hz)
    n = view.integrators
    last = max(1, int(np.searchsorted(lines, lines[0] * 10**0.25)) - 1)
    pl = view.response(lines[[0, last]])
    slope = float(np.log(abs(pl[1]) / abs(pl[0])) / np.log(lines[last] / lines[0]))
    dev = np.degrees(_asymptote_deviation(view))
    band = f"{view.freq_hz[0]:.4g}-{view.freq_hz[last]:.4g} Hz"
    if abs(slope + n) > FRF_SLOPE_TOL:
        found = f"|P| ~ f^{slope:.2f} over {band}"
    elif abs(dev) > FRF_ASYMPTOTE_DEG:
        found = (f"a phase of {np.degrees(np.angle(pl[0])):.0f} deg at "
                 f"{view.freq_hz[0]:.4g} Hz, {abs(dev):.0f} deg from it")
    else:
        return
    raise InputError(f"expected the FRF's lowest lines on the asymptote of the {n} pole(s) at "
                     f"the origin declared (|P| ~ f^-{n}, phase {-90 * n} deg or 180 deg more), "
                     f"with which the Nyquist count closes the loop below them; found {found}",
                     where="${open_loop_integrators}",
                     hint="give the FRF's integrators, or measure down to where they dominate")


def _violations(m: Margins, specs: LoopSpecs) -> list[Violation]:
    out: list[Violation] = []
    if specs.phase_margin_deg is not None:
        for pm, wc in zip(m.phase_margins_deg, m.gain_crossovers_rad_s, strict=True):
            if abs(pm) < specs.phase_margin_deg:
                out.append(Violation("phase_margin_deg", float(pm), specs.phase_margin_deg,
                                     float(wc)))
    if specs.gain_margin is not None:
        for gm, wp in zip(m.gain_margins, m.phase_crossovers_rad_s, strict=True):
            if abs(np.log(gm)) < np.log(specs.gain_margin):
                out.append(Violation("gain_margin", float(gm), specs.gain_margin, float(wp)))
    if specs.crossover_hz is not None:
        wc = m.gain_crossovers_rad_s
        lowest = float(np.min(wc)) if wc.size else np.nan
        if not (rad_s_to_hz(lowest) >= specs.crossover_hz):
            out.append(Violation("crossover_hz", rad_s_to_hz(lowest), specs.crossover_hz,
                                 lowest if np.isfinite(lowest) else 2 * np.pi *
                                 specs.crossover_hz))
    if specs.max_sensitivity is not None and m.peak_sensitivity > specs.max_sensitivity:
        out.append(Violation("max_sensitivity", float(m.peak_sensitivity),
                             specs.max_sensitivity, np.nan))
    return out


def analyse_loop(c: Tf | DTf | InputLoop, view: PlantView, omega: Array,
                 specs: LoopSpecs | None = None, plant_values: CArray | None = None
                 ) -> LoopResult:
    """Margins, closed-loop stability and broken specs of the loop C P on ``omega``.

    Crossings are refined on the exact loop (an FRF is interpolated between its lines); the
    stability is exact for a sampled model or a delay-free continuous one, else the Nyquist
    count.

    Parameters
    ----------
    c : Tf or DTf or InputLoop
        The continuous controller for a continuous loop, the discrete one for a sampled loop,
        or the input loop of a controller with a DOB.
    view : PlantView
        The plant as the loop sees it (model, FRF, sample rate, computation delay).
    omega : (n,) ndarray of float
        The grid, rad/s; it must resolve the plant's modes (:func:`frequency_grid`).
    specs : LoopSpecs, optional
        The specs to check; none when omitted.
    plant_values : (n,) ndarray of complex, optional
        ``view.response(omega)`` when already computed.

    Returns
    -------
    LoopResult
        The loop's values, its :class:`Margins`, its stability (``undecided`` says why when it
        could not be decided) and the broken specs.
    """
    w = np.asarray(omega, float)
    pw = view.response(w) if plant_values is None else np.asarray(plant_values, complex)

    def loop_fn(x: Array) -> CArray:
        return np.asarray(c.response(x) * view.response(x), dtype=complex)

    values = np.asarray(c.response(w) * pw, dtype=complex)
    m = loop_margins(_Cached(loop_fn, w, values), w)
    if view.sampled and not view.use_frf:
        # grids stop below pi/T; the loop is real there and may cross -1's axis exactly at it
        from .edge import with_nyquist_crossing

        wn = np.array([view.nyquist_rad_s])
        m = with_nyquist_crossing(m, complex(loop_fn(wn)[0]), float(wn[0]))
    undecided = ""
    try:
        stable, n_unstable = _stability(c, view, None if view.use_frf else loop_fn, w, values)
    except _Undecided as why:
        stable, n_unstable, undecided = False, None, str(why)
    return LoopResult(w, values, m, stable, n_unstable, _violations(m, specs or LoopSpecs()),
                      undecided)


class _Cached:
    """A loop function that answers the grid from values already computed."""

    def __init__(self, fn: Callable[[Array], CArray], w: Array, values: CArray):
        self.fn, self.w, self.values = fn, w, values

    def __call__(self, x: Array) -> CArray:
        x = np.asarray(x, float)
        if x.shape == self.w.shape and np.array_equal(x, self.w):
            return self.values
        return self.fn(x)


@dataclass(frozen=True)
class InputLoop:
    """The controller seen by the loop broken at the plant input with a DOB (FTS paper
    Fig. 3): u = -(C + Q/P_m) y / (1 - Q), so the input loop is this block times P.

    Its response is evaluated block by block (1 - Q vanishes at DC, and a product polynomial
    loses digits there); :meth:`combined` is the single transfer function, for the
    closed-loop poles.
    """

    c: Tf | DTf
    q: Tf | DTf
    q_inverse_plant: Tf | DTf

    def response(self, omega: Array) -> CArray:
        """K(j omega) or K(e^{j omega T})."""
        qw = self.q.response(omega)
        return np.asarray((self.c.response(omega) + self.q_inverse_plant.response(omega))
                          / (1 - qw), dtype=complex)

    def combined(self) -> Tf | DTf:
        """(C + Q/P_m) (1 - Q)^{-1} as one transfer function."""
        return (self.c + self.q_inverse_plant) * (1 - self.q).inv()  # type: ignore[operator]


def input_loop_controller(c: Tf | DTf, q: Tf | DTf, q_inverse_plant: Tf | DTf) -> InputLoop:
    """The :class:`InputLoop` of a feedback controller with a DOB (Q, Q/P_m).

    Parameters
    ----------
    c : Tf or DTf
        The feedback controller C.
    q : Tf or DTf
        The DOB's low-pass filter Q.
    q_inverse_plant : Tf or DTf
        Q/P_m, the filter times the inverse of the nominal model.

    Returns
    -------
    InputLoop
        The block u = -(C + Q/P_m) y / (1 - Q) (FTS paper Fig. 3).
    """
    return InputLoop(c, q, q_inverse_plant)


def controller_as_run(c: Tf, view: PlantView, method: str = "tustin",
                      prewarp_hz: float | None = None) -> Tf | DTf:
    """``c`` for a continuous loop; its discretisation at the loop's rate for a sampled one.

    Parameters
    ----------
    c : Tf
        The continuous controller.
    view : PlantView
        The plant view; its ``sample_rate_hz`` decides continuous or sampled.
    method : {"tustin", "zoh"}
        The discretisation of a sampled loop.
    prewarp_hz : float, optional
        Tustin pre-warp frequency, Hz.

    Returns
    -------
    Tf or DTf
        ``c`` itself, or its discrete form at ``view.sample_rate_hz``.

    Raises
    ------
    InputError
        An invalid discretisation method or pre-warp frequency.
    """
    if not view.sampled:
        return c
    assert view.sample_rate_hz is not None
    if method == "tustin":
        return tustin_dtf(c, view.sample_rate_hz, prewarp_hz)
    return discretize(c, view.sample_rate_hz, method, prewarp_hz)
