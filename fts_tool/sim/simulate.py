"""Sampled-data simulation of the closed loops, vectorised over a batch of plants.

Pure numerics on arrays: the caller hands in discrete plants (the exact ZOH equivalent with
its fractional delay, :func:`fts_tool.lti.zoh_state_space`, or a delay-free
:func:`fts_tool.lti.c2d_ss`) and controller blocks as z-domain coefficients, which run in
Direct Form II transposed. The plant's own delay belongs in its state space; the simulation
adds only the computation delay (``computation_delay_samples``: the command computed from
sample k is applied at sample k + m). Algebraic loops (a block with direct feed-through inside a
loop, e.g. the DOB's Q or the IFF controller with the force sensor's feed-through) are solved
exactly each sample.

A loop that diverges is stopped, not run into overflow: with ``divergence_limit`` set, a batch
member whose output leaves [-limit, limit] (or is not finite) is marked in
:attr:`SimResult.diverged_at`, its remaining samples are NaN and its state is no longer advanced.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .hysteresis import BoucWen

__all__ = ["DiscreteFilter", "DiscretePlant", "stack_plants", "simulate_pid",
           "simulate_iff", "SimResult"]


# a discrete block: (num, den), descending powers of z, or second-order sections, an (n, 6)
# array of rows [b0, b1, b2, 1, a1, a2] (run in series, as the exported C code runs them)
Polynomials = tuple[ArrayLike, ArrayLike]
Coefficients = Polynomials | NDArray[np.float64]


class DiscreteFilter:
    """DF-II-transposed filter b(z)/a(z), state per batch member."""

    def __init__(self, num: ArrayLike, den: ArrayLike, batch: int):
        b = np.asarray(num, float)
        a = np.asarray(den, float)
        n = max(a.size, b.size)
        self.b = np.pad(b, (n - b.size, 0)) / a[0]
        self.a = np.pad(a, (n - a.size, 0)) / a[0]
        self.z = np.zeros((batch, n - 1))
        self._b_mid, self._a_mid = self.b[1:n - 1], self.a[1:n - 1]
        self._b_end, self._a_end = float(self.b[-1]), float(self.a[-1])
        self._b0 = float(self.b[0])

    @property
    def b0(self) -> float:
        """The direct feed-through coefficient."""
        return float(self.b[0])

    def peek(self) -> NDArray[np.float64]:
        """Output contribution of the state: y = b0 x + peek()."""
        return self.z[:, 0] if self.z.shape[1] else np.zeros(self.z.shape[0])

    def step(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """One sample of every filter of the batch."""
        z = self.z
        if not z.shape[1]:
            return self._b0 * x
        y = self._b0 * x + z[:, 0]
        new = np.empty_like(z)
        new[:, :-1] = z[:, 1:] + x[:, None] * self._b_mid - y[:, None] * self._a_mid
        new[:, -1] = self._b_end * x - self._a_end * y
        self.z = new
        return y


@dataclass
class DiscretePlant:
    """x+ = A x + B v, y = C x + D v; arrays carry a leading batch axis.

    ``input_delay`` whole samples between the input and v (the same for the batch), run by
    :func:`simulate_pid` as a ring buffer: a long transport delay as states would make every
    sample cost (n + d)^2 (a 1000-sample delay, 500 000 samples: 5e11 flops).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    input_delay: int = 0

    def output(self, x: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """y = C x + D v for the batch."""
        return np.einsum("bn,bn->b", self.C, x) + self.D * v

    def advance(self, x: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """x[k+1] = A x + B v for the batch."""
        return np.einsum("bij,bj->bi", self.A, x) + self.B * v[:, None]


class Corrector(Protocol):
    """A block that corrects the reference from the measured error, one sample at a time
    (a plug-in repetitive controller, :class:`fts_tool.sim.periodic.RepetitiveLoop`)."""

    def step(self, error: NDArray[np.float64]) -> NDArray[np.float64]: ...  # noqa: D102


class StateSpaceLike(Protocol):
    """Anything with discrete state-space arrays A (n, n), B (n,), C (n,) and scalar D."""

    @property
    def A(self) -> NDArray[np.float64]: ...  # noqa: N802, D102
    @property
    def B(self) -> NDArray[np.float64]: ...  # noqa: N802, D102
    @property
    def C(self) -> NDArray[np.float64]: ...  # noqa: N802, D102
    @property
    def D(self) -> float: ...  # noqa: N802, D102


def stack_plants(models: Sequence[StateSpaceLike], input_delay: int = 0) -> DiscretePlant:
    """Batch of discrete SISO plants of equal order behind ``input_delay`` whole samples.

    Parameters
    ----------
    models : sequence of state-space-like
        Discrete systems with A (n, n), B (n,), C (n,) and scalar D (e.g. from
        :func:`fts_tool.lti.c2d_ss`), all of the same order n.
    input_delay : int
        Whole samples of delay at the plants' input.

    Returns
    -------
    DiscretePlant
        A (b, n, n), B (b, n), C (b, n), D (b,) for the b models.

    Raises
    ------
    InputError
        The models are not all of the same order.
    """
    orders = {np.asarray(m.A).shape[0] for m in models}
    if len(orders) != 1:
        raise InputError(f"expected plants of equal order in a batch, found orders "
                         f"{sorted(orders)}", where="simulation")
    return DiscretePlant(np.array([m.A for m in models], float),
                         np.array([np.ravel(m.B) for m in models], float),
                         np.array([np.ravel(m.C) for m in models], float),
                         np.array([float(m.D) for m in models]), int(input_delay))


@dataclass
class SimResult:
    """Time, reference and the batch's outputs and commands of a run.

    ``diverged_at`` is, per batch member, the first sample at which the output left the
    divergence limit (-1 = never); from there ``y`` and ``u`` are NaN.
    """

    t: NDArray[np.float64]
    r: NDArray[np.float64]
    y: NDArray[np.float64]  # (batch, n)
    u: NDArray[np.float64]  # (batch, n)
    diverged_at: NDArray[np.int64] | None = None

    @property
    def diverged(self) -> NDArray[np.bool_]:
        """Per batch member: the run was stopped because it diverged."""
        if self.diverged_at is None:
            return np.zeros(self.y.shape[0], dtype=bool)
        return np.asarray(self.diverged_at >= 0)

    @property
    def error(self) -> NDArray[np.float64]:
        """r - y, (batch, n)."""
        return self.r[None, :] - self.y


def _delay_line(delay_samples: int, batch: int) -> list[NDArray[np.float64]]:
    return [np.zeros(batch) for _ in range(delay_samples)]


def _apply(v: NDArray[np.float64], line: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    if not line:
        return v
    line.append(v)
    return line.pop(0)


class _Guard:
    """Stops batch members whose output leaves [-limit, limit] (see the module docstring)."""

    def __init__(self, limit: float | None, batch: int):
        self.limit = limit
        self.at = np.full(batch, -1, dtype=np.int64)
        self.alive = np.ones(batch, dtype=bool)

    def check(self, k: int, y: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mark the members that diverge at sample k; True where a member is still running."""
        if self.limit is None:
            return self.alive
        bad = self.alive & ~(np.abs(y) <= self.limit)
        if np.any(bad):
            self.at[bad] = k
            self.alive &= ~bad
        return self.alive


def _filter_ss(num: ArrayLike, den: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """(A, B, C, D) of b(z)/a(z) with the DF-II-transposed state of :class:`DiscreteFilter`.

    From y = b0 x + z0 and z+[i] = z[i+1] + b[i+1] x - a[i+1] y: A = shift - a[1:] e0',
    B = b[1:] - a[1:] b0, C = e0', D = b0.
    """
    f = DiscreteFilter(num, den, 1)
    m = f.b.size - 1
    A = np.eye(m, k=1)
    if m:
        A[:, 0] -= f.a[1:]
    B = f.b[1:] - f.a[1:] * f.b0
    C = np.zeros(m)
    if m:
        C[0] = 1.0
    return A, B, C, np.array(f.b0)


def _block_ss(block: Coefficients) -> tuple[NDArray[np.float64], ...]:
    """(A, B, C, D) of a block given as (num, den) (:func:`_filter_ss`) or as second-order
    sections, connected in series (the powers of z common to a section's numerator and
    denominator cancelled: a first-order section is written z (z - p))."""
    if not (isinstance(block, np.ndarray) and block.ndim == 2):
        num, den = block
        return _filter_ss(num, den)
    A, B, C, D = np.zeros((0, 0)), np.zeros(0), np.zeros(0), np.array(1.0)
    for row in block:
        b, a = np.asarray(row[:3], float), np.asarray(row[3:], float)
        while a.size > 1 and a[-1] == 0.0 and b[-1] == 0.0:
            a, b = a[:-1], b[:-1]
        a2, b2, c2, d2 = _filter_ss(b, a)
        n1, n2 = A.shape[0], a2.shape[0]
        big = np.zeros((n1 + n2, n1 + n2))
        big[:n1, :n1], big[n1:, n1:] = A, a2
        big[n1:, :n1] = np.outer(b2, C)
        A, B = big, np.concatenate([B, b2 * D])
        C, D = np.concatenate([d2 * C, c2]), d2 * D
    return A, B, C, np.asarray(D)


def _pid_controller_ss(feedback: Coefficients, feedforward: Coefficients | None,
                       dob: tuple[Coefficients, Coefficients] | None,
                       delay: int) -> tuple[NDArray[np.float64], ...]:
    """The linear controller of :func:`simulate_pid` as one state space, inputs (r, y_m).

    u_c = C (r - y_m) + F r; with the DOB, d = Q_i y_m - Q u and u = u_c - d (Fig. 3), solved
    for u with Q's feed-through; then ``delay`` samples of computation delay. Returns
    (A, B, Cu, Du): z+ = A z + B [r, y_m], u_applied = Cu z + Du [r, y_m].
    """
    blocks = [_block_ss(feedback)]
    blocks.append(_block_ss(feedforward) if feedforward is not None
                  else _filter_ss([0.0], [1.0]))
    if dob:
        blocks += [_block_ss(dob[0]), _block_ss(dob[1])]
    sizes = [b[0].shape[0] for b in blocks]
    offs = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    nk = int(offs[-1])
    n = nk + delay
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    for (a_, _, _, _), o, m in zip(blocks, offs, sizes, strict=False):
        A[o:o + m, o:o + m] = a_
    (_, bc, cc, dc), (_, bf, cf, df) = blocks[0], blocks[1]
    sc, sf = slice(offs[0], offs[1]), slice(offs[1], offs[2])
    # u_c = cc z_c + dc (r - y_m) + cf z_f + df r, as a row over (z, r, y_m)
    uc = np.zeros(n + 2)
    uc[sc], uc[sf] = cc, cf
    uc[n] += float(dc) + float(df)
    uc[n + 1] -= float(dc)
    B[sc, 0], B[sc, 1] = bc, -bc
    B[sf, 0] = bf
    if dob:
        (_, bq, cq, dq), (_, bi, ci, di) = blocks[2], blocks[3]
        sq, si = slice(offs[2], offs[3]), slice(offs[3], offs[4])
        # u (1 - dq) = u_c - (ci z_i + di y_m) + cq z_q
        u = uc.copy()
        u[si] -= ci
        u[n + 1] -= float(di)
        u[sq] += cq
        u /= 1.0 - float(dq)
        B[si, 1] = bi
        A[sq, :] += np.outer(bq, u[:n])
        B[sq, :] += np.outer(bq, u[n:])
    else:
        u = uc
    if delay:
        # shift register: the oldest command leaves first, the new one enters last
        d0 = nk
        A[d0:n - 1, d0 + 1:n] = np.eye(delay - 1)
        A[n - 1, :] += u[:n]
        B[n - 1, :] += u[n:]
        cu = np.zeros(n)
        cu[d0] = 1.0
        return A, B, cu, np.zeros(2)
    return A, B, u[:n], u[n:]


def _reference(rk: float, repetitive: Corrector | None, y: NDArray[np.float64],
               noise: NDArray[np.float64] | None, k: int, b_r: NDArray[np.float64]
               ) -> tuple[float | NDArray[np.float64], NDArray[np.float64]]:
    """The reference the controller sees at sample k and its term in the state update.

    A plug-in repetitive controller (:class:`fts_tool.sim.periodic.RepetitiveLoop`) takes the
    measured error r - (y + noise) and returns a correction added to the reference the
    feedback and the feedforward see (the tracking error stays r - y)."""
    if repetitive is None:
        return rk, b_r * rk
    rc = rk + repetitive.step(rk - (y if noise is None else y + noise[:, k]))
    return rc, np.multiply.outer(rc, b_r)


def _through_ring(ring: NDArray[np.float64], k: int, p: NDArray[np.float64]
                  ) -> NDArray[np.float64]:
    """The plant input of ``len(ring)`` samples ago (``p`` without a delay); ``p`` stored."""
    if not ring.shape[0]:
        return p
    slot = k % ring.shape[0]
    out = ring[slot].copy()
    ring[slot] = p
    return out


def simulate_pid(plant: DiscretePlant, r: NDArray[np.float64], disturbance: NDArray[np.float64],
                 *, feedback: Coefficients, feedforward: Coefficients | None = None,
                 dob: tuple[Coefficients, Coefficients] | None = None,
                 hysteresis: BoucWen | None = None,
                 saturation: float | None = None, noise: NDArray[np.float64] | None = None,
                 computation_delay_samples: int = 0, divergence_limit: float | None = None,
                 sample_rate_hz: float, repetitive: Corrector | None = None) -> SimResult:
    """PID (+ feedforward F_c r) (+ DOB: d = (Q/P_m) y - Q u, u = u_c - d), FTS paper Fig. 3.

    ``disturbance`` is added at the plant input (input units), ``noise`` to the measurement.
    The plant must be strictly causal (D = 0: its output at sample k does not depend on the
    input at sample k), as the exact ZOH equivalent of a strictly proper or delayed plant is.
    The linear part (plant, controller blocks, delay line) runs as one state space per batch
    member; only saturation and hysteresis act sample by sample between its output and input.
    ``repetitive`` corrects the reference from the measured error (:func:`_reference`).

    Parameters
    ----------
    plant : DiscretePlant
        The batch of plants (see :func:`stack_plants`), SI units.
    r : (n,) ndarray of float
        The reference, plant output units (m).
    disturbance : (n,) ndarray of float
        Added to the plant input, plant input units (V).
    feedback : (num, den) or (k, 6) ndarray
        The discrete feedback controller C (descending powers of z, or second-order sections).
    feedforward : (num, den) or (k, 6) ndarray, optional
        The feedforward block F_c acting on r.
    dob : pair of (num, den) or (k, 6) ndarray, optional
        The DOB's Q and Q/P_m.
    hysteresis : BoucWen, optional
        Bouc-Wen hysteresis h subtracted from the command at the plant input.
    saturation : float, optional
        The command is clipped to [-saturation, saturation] (plant input units).
    noise : (b, n) ndarray of float, optional
        Measurement noise per batch member (plant output units).
    computation_delay_samples : int
        Whole samples between measuring y and applying the command.
    divergence_limit : float, optional
        A member whose |y| exceeds it is stopped (``diverged_at``); none when omitted.
    sample_rate_hz : float
        The loop's sample rate, Hz (for the time axis).
    repetitive : Corrector, optional
        A plug-in repetitive controller correcting the reference.

    Returns
    -------
    SimResult
        Time (s), reference, outputs y (b, n) and commands u (b, n); NaN after a divergence.

    Raises
    ------
    InputError
        The plant has a direct feed-through, or the computation delay is negative.
    """
    if np.any(plant.D != 0.0):
        raise InputError("expected a plant without direct feed-through (D = 0)",
                         where="simulation")
    if computation_delay_samples < 0:
        raise InputError(f"expected a non-negative computation delay, found "
                         f"{computation_delay_samples} samples", where="simulation")
    batch, npl = plant.A.shape[0], plant.A.shape[1]
    n = r.size
    Ak, Bk, cu, du = _pid_controller_ss(feedback, feedforward, dob, computation_delay_samples)
    nk = Ak.shape[0]
    N = npl + nk
    # X = [plant state, controller state]; y = Cp x; u = cu z + du0 r + du1 (y + noise)
    M = np.zeros((batch, N, N))
    M[:, :npl, :npl] = plant.A
    M[:, npl:, npl:] = Ak
    M[:, npl:, :npl] = Bk[None, :, 1:2] * plant.C[:, None, :]
    out = np.zeros((batch, 2, N))
    out[:, 0, :npl] = plant.C
    out[:, 1, :npl] = du[1] * plant.C
    out[:, 1, npl:] = cu
    b_r = np.concatenate([np.zeros(npl), Bk[:, 0]])
    b_n = np.concatenate([np.zeros(npl), Bk[:, 1]])
    b_p = np.concatenate([plant.B, np.zeros((batch, nk))], axis=1)
    X = np.zeros((batch, N))
    h = np.zeros(batch)
    v_prev = np.zeros(batch)
    ring = np.zeros((plant.input_delay, batch))  # the plant's inputs of the last d samples
    guard = _Guard(divergence_limit, batch)
    ys, us = np.full((batch, n), np.nan), np.full((batch, n), np.nan)
    all_alive, limit = True, divergence_limit
    lo, hi = (-saturation, saturation) if saturation is not None else (-np.inf, np.inf)
    for k in range(n):
        yu = np.matmul(out, X[:, :, None])[:, :, 0]
        y = yu[:, 0]
        if all_alive and limit is not None and not (np.abs(y) <= limit).all():
            all_alive = False  # the first divergence: from here the guard tracks who runs
        if not all_alive:
            alive = guard.check(k, y)
            if not np.any(alive):
                break
            y = np.where(alive, y, 0.0)
        rk, r_in = _reference(r[k], repetitive, y, noise, k, b_r)
        ua = yu[:, 1] + du[0] * rk
        if noise is not None:
            ua = ua + du[1] * noise[:, k]
        if not all_alive:
            ua = np.where(alive, ua, 0.0)
        if saturation is not None:
            ua = np.minimum(np.maximum(ua, lo), hi)
        if hysteresis is not None:
            h = hysteresis.step(h, ua - v_prev)
        v_prev = ua
        p = _through_ring(ring, k, ua - h + disturbance[k])
        Xn = np.matmul(M, X[:, :, None])[:, :, 0] + b_p * p[:, None] + r_in
        if noise is not None:
            Xn += b_n * noise[:, k][:, None]
        if all_alive:
            ys[:, k], us[:, k] = y, ua
        else:
            ys[alive, k], us[alive, k] = y[alive], ua[alive]
            Xn[~alive] = 0.0
        X = Xn
    t = np.arange(n) / sample_rate_hz
    return SimResult(t, r, ys, us, guard.at)


def simulate_iff(position: DiscretePlant, force: DiscretePlant, r: NDArray[np.float64],
                 disturbance: NDArray[np.float64], *, tracking: Polynomials,
                 iff: Polynomials,
                 hysteresis: BoucWen | None = None, saturation: float | None = None,
                 noise: NDArray[np.float64] | None = None, oversample: int = 1,
                 computation_delay_samples: int = 0, divergence_limit: float | None = None,
                 sample_rate_hz: float) -> SimResult:
    """Structured PI u = C_t (r - d) around the IFF loop v = C_hat (u - F_s) (IFF paper Eq. 18).

    The damping loop runs ``oversample`` times faster than the tracking controller (which is
    held between its samples): the paper's damping loop is analog, and with beta < 0 its
    equivalent controller has a fast real pole that a slow sampled realisation cannot carry.
    ``position``/``force`` and ``iff`` must be discretised at ``oversample * sample_rate_hz``.
    The tracking command computed from sample k reaches the damping loop at sample
    k + ``computation_delay_samples``.
    The sensor force has a feed-through (F_s = ... + D delta), so v solves an algebraic loop
    each step; with hysteresis the Bouc-Wen increment is linear in dv for a given sign of dv,
    so the sign-consistent solution is exact.

    Parameters
    ----------
    position : DiscretePlant
        G_d, actuator elongation -> position, at the damping loop's rate.
    force : DiscretePlant
        G_f, actuator elongation -> sensor force (with its feed-through D), same rate.
    r : (n,) ndarray of float
        The reference at the tracking rate, m.
    disturbance : (n,) ndarray of float
        Added to the actuator elongation.
    tracking : (num, den)
        The discrete tracking controller C_t at ``sample_rate_hz``.
    iff : (num, den)
        The discrete damping controller C_hat at ``oversample * sample_rate_hz``.
    hysteresis : BoucWen, optional
        Bouc-Wen hysteresis of the actuator.
    saturation : float, optional
        The actuator command v is clipped to [-saturation, saturation].
    noise : (b, n) ndarray of float, optional
        Position measurement noise per batch member, m.
    oversample : int
        Damping-loop steps per tracking sample.
    computation_delay_samples : int
        Tracking samples before a command reaches the damping loop.
    divergence_limit : float, optional
        A member whose |y| exceeds it is stopped; none when omitted.
    sample_rate_hz : float
        The tracking loop's sample rate, Hz.

    Returns
    -------
    SimResult
        Time (s), reference, positions y (b, n) and actuator commands (b, n).
    """
    batch = position.A.shape[0]
    n = r.size
    xp = np.zeros((batch, position.A.shape[1]))
    xf = np.zeros((batch, force.A.shape[1]))
    Ct = DiscreteFilter(*tracking, batch)
    Ch = DiscreteFilter(*iff, batch)
    h = np.zeros(batch)
    v_prev = np.zeros(batch)
    D = force.D
    line = _delay_line(computation_delay_samples, batch)
    guard = _Guard(divergence_limit, batch)
    ys, us = np.full((batch, n), np.nan), np.full((batch, n), np.nan)
    for k in range(n):
        y = position.output(xp, np.zeros(batch))
        alive = guard.check(k, y)
        if not np.any(alive):
            break
        y = np.where(alive, y, 0.0)
        ym = y + (noise[:, k] if noise is not None else 0.0)
        u = _apply(Ct.step(r[k] - ym), line)
        for _ in range(oversample):
            fs0 = np.einsum("bn,bn->b", force.C, xf)  # force without the feed-through term
            b0, z0 = Ch.b0, Ch.peek()
            if hysteresis is None:
                v = (b0 * (u - fs0) + z0) / (1.0 + b0 * D)
                h_new = h
            else:
                hw = hysteresis
                # h_new = h + (v - v_prev) g_s, g_s = alpha - beta s h - gamma |h|
                v = np.empty(batch)
                h_new = np.empty(batch)
                done = np.zeros(batch, dtype=bool)
                for sgn in (1.0, -1.0):
                    g = hw.alpha - hw.beta * sgn * h - hw.gamma * np.abs(h)
                    cand = (b0 * (u - fs0 + D * h - D * v_prev * g) + z0) / (
                        1.0 + b0 * D - b0 * D * g)
                    ok = ~done & (np.sign(cand - v_prev) * sgn >= 0)
                    v[ok] = cand[ok]
                    h_new[ok] = h[ok] + (cand[ok] - v_prev[ok]) * g[ok]
                    done |= ok
                if not np.all(done):
                    v[~done], h_new[~done] = v_prev[~done], h[~done]
            if saturation is not None:
                v = np.clip(v, -saturation, saturation)
            delta = v - h_new + disturbance[k]
            Ch.step(u - (fs0 + D * delta))
            h, v_prev = h_new, v
            xp = position.advance(xp, np.where(alive, delta, 0.0))
            xf = force.advance(xf, np.where(alive, delta, 0.0))
            xp[~alive], xf[~alive] = 0.0, 0.0
        ys[alive, k], us[alive, k] = y[alive], v_prev[alive]
    t = np.arange(n) / sample_rate_hz
    return SimResult(t, r, ys, us, guard.at)

