"""Periodic tracking: the plug-in repetitive controller as it runs, and periodic references.

:class:`RepetitiveLoop` is the sample-by-sample realisation of w = G (w + k L e) (the filters
of :class:`fts_tool.lti.RepetitiveFilters`, handed in as arrays): each sample it takes the
measured error e[n] and returns the correction w[n] added to the reference, with

    w[n] = sum_j g_j v[n - d_0 - j],    v[n - p] = w[n - p] + k sum_i l_i e[n - i],

so the lead of p samples in L is paid for by the period's delay line (d_0 > p). It keeps the
delay line of v, the last errors and the last corrections, which is what the exported C code
keeps too.

:func:`make_periodic_scenario` builds the references the repetitive controller is for: a
sum of harmonics of the revolution frequency, or the tool path of a surface
(:mod:`fts_tool.sim.surface`); ``revolution_samples`` and, for a surface, the radius and angle
of the tool at every sample, say where each sample lands on the part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .scenarios import MAX_SIM_SAMPLES, Scenario
from .surface import Surface, tool_path

__all__ = ["RepetitiveLoop", "PeriodicScenario", "make_periodic_scenario",
           "harmonic_reference", "PERIODIC", "MAX_HARMONICS"]

PERIODIC = "periodic"
MAX_HARMONICS = 1000

Array = NDArray[np.float64]


class RepetitiveLoop:
    """The plug-in repetitive controller of a batch of loops (module docstring).

    Parameters
    ----------
    delay_taps : (n_g,) array_like
        g, the taps of Q times the fractional delay.
    delay_offset : int
        d_0, the whole samples before the first tap of g.
    learning_taps : (n_l,) array_like
        l, the learning filter, its first tap ``learning_lead`` samples ahead.
    learning_lead : int
        p >= 0, with d_0 > p.
    learning_gain : float
        k.
    batch : int
        Loops run side by side.
    """

    def __init__(self, delay_taps: ArrayLike, delay_offset: int, learning_taps: ArrayLike,
                 learning_lead: int, learning_gain: float, batch: int = 1):
        self.g = np.asarray(delay_taps, float)
        self.l = np.asarray(learning_taps, float)
        self.d0, self.p, self.k = int(delay_offset), int(learning_lead), float(learning_gain)
        if self.p < 0 or self.d0 <= self.p or not self.g.size or not self.l.size:
            raise InputError(f"expected 0 <= lead < delay offset and taps for Q and L, found "
                             f"lead {self.p}, offset {self.d0}", where="repetitive controller")
        self._g_rev, self._l_rev = self.g[::-1].copy(), self.l[::-1].copy()
        # ring buffers of v, e and w, each value written twice (``size`` apart) so that the
        # last ``size`` values, oldest first, are one contiguous slice after the write index
        self._nv = self.d0 + self.g.size - self.p - 1
        self._ne, self._nw = self.l.size, self.p + 1
        self._v = np.zeros((batch, 2 * self._nv))
        self._e = np.zeros((batch, 2 * self._ne))
        self._w = np.zeros((batch, 2 * self._nw))
        self._iv, self._ie, self._iw = self._nv - 1, self._ne - 1, self._nw - 1

    def step(self, error: Array) -> Array:
        """w[n] from e[n] (and the history); advances one sample."""
        ne, nv, nw = self._ne, self._nv, self._nw
        ie = self._ie + 1 if self._ie + 1 < ne else 0
        eb = self._e
        eb[:, ie] = error
        eb[:, ie + ne] = error
        # the newest v is v[n - 1 - p]: the window starts at v[n - d_0 - (n_g - 1)]
        iv = self._iv
        w = self._v[:, iv + 1:iv + 1 + self.g.size] @ self._g_rev
        iw = self._iw + 1 if self._iw + 1 < nw else 0
        wb = self._w
        wb[:, iw] = w
        wb[:, iw + nw] = w
        # v[n - p] = w[n - p] + k sum_i l_i e[n - i]; w[n - p] is the oldest of the w window
        v = wb[:, iw + 1] + self.k * (eb[:, ie + 1:ie + 1 + ne] @ self._l_rev)
        iv = iv + 1 if iv + 1 < nv else 0
        vb = self._v
        vb[:, iv] = v
        vb[:, iv + nv] = v
        self._ie, self._iv, self._iw = ie, iv, iw
        return np.asarray(w, dtype=float)

    def run(self, error: ArrayLike) -> Array:
        """w for a whole error record (one loop, open loop: for checks)."""
        e = np.asarray(error, float)
        return np.array([self.step(np.array([x]))[0] for x in e])


@dataclass(frozen=True)
class PeriodicScenario(Scenario):
    """A reference that repeats every revolution.

    ``revolution_samples`` is fs/F (not always an integer); ``revolutions`` the number
    simulated; ``steady_revolutions`` how many at the end the steady-state figures use;
    ``radius_m``/``angle_rad`` the tool's place on the part at every sample (a surface), else
    None (the angle of a harmonic reference is the revolution's phase).
    """

    revolution_samples: float = 0.0
    revolutions: int = 0
    steady_revolutions: int = 1
    reference: str = "harmonics"
    radius_m: Array | None = field(default=None, repr=False)
    angle_rad: Array | None = field(default=None, repr=False)

    def boundaries(self) -> NDArray[np.int64]:
        """Index of the first sample of each revolution and the end: round(k N)."""
        k = np.arange(self.revolutions + 1)
        return np.minimum(np.round(k * self.revolution_samples).astype(np.int64),
                          self.t.size)


def harmonic_reference(t: Array, frequency_hz: float, amplitude: float, harmonics: int
                       ) -> Array:
    """r(t) = c sum_{n=1}^{H} (1/n) sin(2 pi n F t + phi_n), scaled to a peak of ``amplitude``.

    The amplitudes fall as 1/n (the harmonics of a tool path fall off); Schroeder's phases
    phi_n = -pi n (n - 1)/H keep the peak low for a given power. H = 1 is the sine of the FTS
    paper's Fig. 7.

    Parameters
    ----------
    t : ndarray of float
        Times, s.
    frequency_hz : float
        F, the fundamental, Hz.
    amplitude : float
        The peak of r over a period, m.
    harmonics : int
        H, the number of harmonics.

    Returns
    -------
    ndarray of float
        r at ``t``, m.
    """
    n = np.arange(1, harmonics + 1, dtype=float)
    phases = -np.pi * n * (n - 1) / harmonics

    def series(tt: Array) -> Array:
        return np.asarray(np.sin(2 * np.pi * frequency_hz * np.outer(tt, n) + phases) @ (1 / n),
                          dtype=float)

    one = series(np.linspace(0.0, 1.0 / frequency_hz, 64 * harmonics + 1, endpoint=False))
    return amplitude * series(t) / float(np.max(np.abs(one)))


def _check_periodic(sample_rate_hz: float, frequency_hz: float, revolutions: int,
                    harmonics: int) -> int:
    if not (math.isfinite(frequency_hz) and frequency_hz > 0):
        raise InputError(f"expected a positive, finite revolution frequency, found "
                         f"{frequency_hz} Hz", where="${spindle_hz}")
    if not 1 <= harmonics <= MAX_HARMONICS:
        raise InputError(f"expected 1 to {MAX_HARMONICS} harmonics, found {harmonics}",
                         where="${harmonics}")
    top = harmonics * frequency_hz
    if top >= sample_rate_hz / 2:
        raise InputError(f"the highest harmonic, {top:g} Hz, is not below the Nyquist "
                         f"frequency {sample_rate_hz / 2:g} Hz", where="${harmonics}")
    if revolutions < 3:
        raise InputError(f"expected at least 3 revolutions, found {revolutions}",
                         where="${revolutions}")
    n = int(round(revolutions * sample_rate_hz / frequency_hz))
    if n > MAX_SIM_SAMPLES:
        raise InputError(f"{revolutions} revolutions at {frequency_hz:g} Hz sampled at "
                         f"{sample_rate_hz:g} Hz are {n} samples; at most {MAX_SIM_SAMPLES} "
                         "are simulated", where="${revolutions}")
    if sample_rate_hz / frequency_hz < 8:
        raise InputError(f"expected at least 8 samples per revolution, found "
                         f"{sample_rate_hz / frequency_hz:.3g}", where="${spindle_hz}")
    return n


def make_periodic_scenario(*, sample_rate_hz: float, frequency_hz: float, revolutions: int,
                           amplitude: float = 5e-6, harmonics: int = 1,
                           surface: Surface | None = None, feed_m: float = 0.0
                           ) -> PeriodicScenario:
    """The periodic scenario: ``revolutions`` revolutions at ``frequency_hz``, sampled at
    ``sample_rate_hz``.

    Without ``surface``: :func:`harmonic_reference` with ``harmonics`` harmonics and peak
    ``amplitude``. With one: the FTS command that cuts it (:func:`fts_tool.sim.surface.
    tool_path`), starting at its aperture radius and moving in by ``feed_m`` per revolution.
    Figures are taken after the first revolution; the steady state is the last tenth of the
    revolutions (at least one).

    Parameters
    ----------
    sample_rate_hz : float
        The loop's sample rate, Hz.
    frequency_hz : float
        The spindle's revolutions per second, Hz.
    revolutions : int
        Number of revolutions simulated.
    amplitude : float
        Peak of the harmonic reference, m (unused with ``surface``).
    harmonics : int
        Harmonics of the reference (unused with ``surface``).
    surface : Surface, optional
        A freeform surface to cut instead of the harmonic reference.
    feed_m : float
        Radial feed per revolution, m (with ``surface``).

    Returns
    -------
    PeriodicScenario
        The scenario with its revolution length in samples and its steady-state revolutions.

    Raises
    ------
    InputError
        An invalid rate, frequency, revolution or harmonic count, a cut that reaches the
        centre, or a reference that does not move.
    """
    n = _check_periodic(sample_rate_hz, frequency_hz, revolutions, harmonics)
    t = np.arange(n) / sample_rate_hz
    params = {"frequency_hz": frequency_hz, "duration_s": n / sample_rate_hz,
              "revolutions": float(revolutions)}
    radius = angle = None
    if surface is None:
        r = harmonic_reference(t, frequency_hz, amplitude, harmonics)
        params.update(amplitude=amplitude, harmonics=float(harmonics))
        kind = "harmonics"
    else:
        r, radius, angle = tool_path(surface, t, frequency_hz, feed_m)
        params.update(feed_m=feed_m, aperture_radius_m=surface.aperture_radius_m)
        kind = "surface"
    span = float(np.ptp(r))
    if not span > 0:
        raise InputError("the reference does not move (its span is 0)", where="${surface}")
    return PeriodicScenario(PERIODIC, t, r, np.zeros_like(t), 1.0 / frequency_hz, span, params,
                            revolution_samples=sample_rate_hz / frequency_hz,
                            revolutions=revolutions,
                            steady_revolutions=max(1, revolutions // 10), reference=kind,
                            radius_m=radius, angle_rad=angle)
