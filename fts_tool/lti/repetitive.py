"""A plug-in repetitive controller as filters, and its stability condition.

Structure (Tomizuka, Tsao & Chew, "Analysis and synthesis of discrete-time repetitive
controllers", ASME J. Dyn. Sys. Meas. Control 111, 1989; the plug-in form of Tomizuka's
prototype repetitive controller): a signal w is added to the reference that the feedback and
the feedforward of the designed loop see, and learned from the measured error e = r - y
over the previous period,

    w = Q z^{-N} (w + k L e),

with N = fs/F samples per period, Q a zero-phase low-pass FIR (robustness: no learning
where the model is not trusted), L a learning filter (a stable inverse of the closed loop
T: reference -> output of the designed loop) and k the learning gain. With T stable, the
error obeys e = S (1 - Q z^{-N}) / (1 - Q z^{-N} (1 - k L T)) r, so a sufficient condition for
stability is (small gain, every frequency up to Nyquist)

    |Q(e^{jwT}) (1 - k L(e^{jwT}) T(e^{jwT}))| < 1,

and a periodic error is removed at every harmonic where Q = 1.

Non-integer N. N = N_i + mu (0 < mu < 1): z^{-N} is z^{-(N_i - 1)} times a cubic Lagrange
fractional delay H of 1 + mu samples over four taps (exact for cubic signals; |H| <= 1, so
it lowers the learning a little at high frequency, and |H| is in the condition). For an
integer N, H = 1.

Convention of the taps (all in samples, ``omega`` in rad/s, T = 1/fs):

- Q(z) = sum_{i=-m}^{m} q_{i+m} z^{-i} (``q_taps``, symmetric, sum 1: zero phase, Q(1) = 1);
- H(z) = z^{-(N_i - 1)} sum_i h_i z^{-i} (``interpolation_taps``; H = z^{-N} for integer N);
- G(z) = Q(z) H(z) = sum_j g_j z^{-(d_0 + j)} (``delay_taps``, ``delay_offset``): what the
  period's delay line applies;
- L(z) = sum_i l_i z^{p - i} (``learning_taps``, ``learning_lead``: a lead of p samples,
  which the delay line makes causal).

The controller from e to w is W(z) = k L G / (1 - G) (:meth:`RepetitiveFilters.transfer`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .discrete import DTf
from .tf import Tf

__all__ = ["RepetitiveFilters", "lagrange_fractional_delay", "tracking_closed_loop",
           "fir_response"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


def fir_response(taps: ArrayLike, first_power: int, omega: ArrayLike, dt: float) -> CArray:
    """sum_i taps[i] z^{-(first_power + i)} at z = e^{j omega dt}.

    Parameters
    ----------
    taps : (k,) array_like of float
        FIR coefficients.
    first_power : int
        The delay (in samples) of the first tap; negative for a lead.
    omega : (n,) array_like
        Frequencies, rad/s.
    dt : float
        The sample period, s.

    Returns
    -------
    (n,) ndarray of complex
        The FIR's response on ``omega``.
    """
    c = np.asarray(taps, float)
    w = np.asarray(omega, float)
    powers = first_power + np.arange(c.size)
    return np.asarray(np.exp(-1j * np.outer(w * dt, powers)) @ c, dtype=complex)


def lagrange_fractional_delay(fraction: float) -> Array:
    """Taps h_0..h_3 of the cubic Lagrange interpolator delaying by 1 + ``fraction`` samples.

    h_i = prod_{j != i} (D - j)/(i - j), D = 1 + fraction (the delay centred on the four taps,
    where the interpolator's magnitude stays at or below 1).

    Parameters
    ----------
    fraction : float
        The fractional part of the delay, in [0, 1) samples.

    Returns
    -------
    (4,) ndarray of float
        The taps (they sum to 1).

    Raises
    ------
    InputError
        ``fraction`` is outside [0, 1).
    """
    if not 0.0 <= fraction < 1.0:
        raise InputError(f"expected a fraction of a sample in [0, 1), found {fraction}",
                         where="fractional delay")
    d = 1.0 + fraction
    out = np.ones(4)
    for i in range(4):
        for j in range(4):
            if j != i:
                out[i] *= (d - j) / (i - j)
    return out


@dataclass(frozen=True)
class RepetitiveFilters:
    """The filters of a plug-in repetitive controller (see the module docstring).

    Attributes
    ----------
    sample_rate_hz : float
    period_samples : float
        N = fs/F, possibly not an integer.
    q_taps : (2m+1,) ndarray
        Zero-phase robustness filter Q, centre tap at index m.
    interpolation_taps : (1,) or (4,) ndarray
        The fractional part of the delay (``[1.0]`` for an integer period).
    learning_taps : (n_l,) ndarray
        Learning filter L with ``learning_lead`` samples of lead on its first tap.
    learning_lead : int
    learning_gain : float
        k.
    """

    sample_rate_hz: float
    period_samples: float
    q_taps: Array
    interpolation_taps: Array
    learning_taps: Array
    learning_lead: int
    learning_gain: float

    @property
    def dt(self) -> float:
        """Sample period, s."""
        return 1.0 / self.sample_rate_hz

    @property
    def q_half_length(self) -> int:
        """m: Q has 2m + 1 taps."""
        return (int(np.asarray(self.q_taps).size) - 1) // 2

    @property
    def whole_samples(self) -> int:
        """N_i, the integer part of the period."""
        return int(np.floor(self.period_samples + 1e-9))

    @cached_property
    def delay_taps(self) -> Array:
        """g = q * h: the taps the period's delay line applies."""
        return np.convolve(np.asarray(self.q_taps, float),
                           np.asarray(self.interpolation_taps, float))

    @property
    def delay_offset(self) -> int:
        """d_0: G(z) = sum_j g_j z^{-(d_0 + j)}."""
        shift = 0 if np.asarray(self.interpolation_taps).size == 1 else 1
        return self.whole_samples - shift - self.q_half_length

    @property
    def memory_doubles(self) -> int:
        """Numbers the controller keeps between samples: the delay line of v = w + k L e,
        the last errors (for L) and the last outputs w (for the lead)."""
        line = self.delay_offset + self.delay_taps.size - self.learning_lead - 1
        return int(line + np.asarray(self.learning_taps).size + self.learning_lead + 1)

    def q_response(self, omega: ArrayLike) -> Array:
        """Q(e^{j omega T}) = q_m + sum_{i=1}^{m} (q_{m+i} + q_{m-i}) cos(i omega T): real
        (zero phase for symmetric taps)."""
        q = np.asarray(self.q_taps, float)
        m = self.q_half_length
        w = np.asarray(omega, float)
        pairs = q[m + 1:] + q[m - 1::-1][:m] if m else np.zeros(0)
        return np.asarray(q[m] + np.cos(np.outer(w * self.dt, np.arange(1, m + 1))) @ pairs,
                          dtype=float)

    def interpolation_response(self, omega: ArrayLike) -> CArray:
        """H(e^{j omega T}) e^{j omega T N}: 1 for an exact delay of N samples."""
        h = np.asarray(self.interpolation_taps, float)
        first = self.whole_samples - (0 if h.size == 1 else 1)
        w = np.asarray(omega, float)
        return fir_response(h, first, w, self.dt) * np.exp(1j * w * self.dt
                                                            * self.period_samples)

    def learning_response(self, omega: ArrayLike) -> CArray:
        """L(e^{j omega T})."""
        return fir_response(self.learning_taps, -self.learning_lead, omega, self.dt)

    def condition(self, closed_loop: ArrayLike, omega: ArrayLike) -> Array:
        """|Q H| |1 - k L T| on ``omega`` for the closed loop T given there (< 1: stable)."""
        w = np.asarray(omega, float)
        t = np.asarray(closed_loop, complex)
        qh = np.abs(self.q_response(w) * self.interpolation_response(w))
        return np.asarray(qh * np.abs(1.0 - self.learning_gain * self.learning_response(w) * t),
                          dtype=float)

    def bound(self, omega: ArrayLike, t_max: float) -> Array:
        """|Q H| (1 + k |L| t_max): the condition wherever only |T| <= t_max is known (above
        a measured FRF's band)."""
        w = np.asarray(omega, float)
        qh = np.abs(self.q_response(w) * self.interpolation_response(w))
        return np.asarray(qh * (1.0 + self.learning_gain * np.abs(self.learning_response(w))
                                * t_max), dtype=float)

    def transfer(self) -> DTf:
        """W(z) = k L G / (1 - G), error -> reference correction, descending powers of z.

        Both are multiplied by z^D, D the lowest power of z^-1 in G or in L G:
        D = d_0 + len(g) - 1 + max(0, len(l) - 1 - p). Causal because d_0 > p.
        """
        g, d0, p = self.delay_taps, self.delay_offset, self.learning_lead
        if d0 <= p:
            raise InputError(f"expected the delay line ({d0} samples before Q) to exceed the "
                             f"learning lead ({p} samples)", where="repetitive controller")
        taps = np.asarray(self.learning_taps, float)
        top = d0 + g.size - 1 + max(0, taps.size - 1 - p)
        den = np.zeros(top + 1)
        den[0] = 1.0
        den[d0:d0 + g.size] -= g  # z^D z^-(d0 + j) sits at index d0 + j
        lg = self.learning_gain * np.convolve(taps, g)
        num = np.zeros(top + 1)
        num[d0 - p:d0 - p + lg.size] = lg  # z^(p - i - d0 - j) at index d0 - p + i + j
        return DTf(num, den, self.dt)


def tracking_closed_loop(blocks: dict[str, DTf] | dict[str, Tf], plant_values: CArray,
                         omega: Array) -> CArray:
    """Reference -> output of the designed loop with every block it has (FTS paper Fig. 3).

    (C + F) P / (1 - Q_d + P (C + Q_d/P_m)) with the DOB (Q_d, Q_d/P_m), (C + F) P / (1 + C P)
    without; F = 0 without feedforward.

    Parameters
    ----------
    blocks : dict of str to DTf or Tf
        ``feedback`` and optionally ``feedforward``, ``dob_q`` and ``dob_q_inverse_plant``
        (discrete blocks for a sampled loop, continuous ones for a continuous loop).
    plant_values : (n,) ndarray of complex
        The plant's response on ``omega`` as the loop sees it.
    omega : (n,) ndarray of float
        Frequencies, rad/s.

    Returns
    -------
    (n,) ndarray of complex
        The closed loop r -> y on ``omega``.
    """
    w = np.asarray(omega, float)
    pw = np.asarray(plant_values, complex)
    cw = blocks["feedback"].response(w)
    fw = blocks["feedforward"].response(w) if "feedforward" in blocks else 0.0
    if "dob_q" in blocks:
        qw = blocks["dob_q"].response(w)
        qiw = blocks["dob_q_inverse_plant"].response(w)
        return np.asarray((cw + fw) * pw / (1 - qw + pw * (cw + qiw)), dtype=complex)
    return np.asarray((cw + fw) * pw / (1 + cw * pw), dtype=complex)
