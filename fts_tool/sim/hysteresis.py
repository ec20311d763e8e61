"""Rate-independent Bouc-Wen hysteresis on the actuator input.

    dh = alpha dv - beta |dv| h - gamma dv |h|         (n = 1; v = command, h in v's units)

The plant is driven by v - h. The update uses only increments dv, so the loop does not depend
on the rate (as for piezo stacks below their dynamics). ``beta = gamma = shape / U`` for an input
half-span U, and ``alpha`` is calibrated so that the hysteresis *strength* equals the requested
fraction: the widest gap between the descending and ascending branches of v - h over a
steady-state full-span cycle, divided by the span of v - h. Piezo stacks are 0.10-0.15.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["BoucWen", "calibrate_bouc_wen", "hysteresis_strength"]

# (beta + gamma)|dv| of one explicit update at most: above it an increment is integrated
# exactly
MAX_STEP_DECAY = 0.1


@dataclass(frozen=True)
class BoucWen:
    """Bouc-Wen parameters (see the module docstring)."""

    alpha: float
    beta: float
    gamma: float
    n: int = 1

    def _explicit(self, h: Any, dv: Any) -> Any:
        """The explicit update h + alpha dv - beta |dv| h - gamma dv |h| (module docstring,
        n = 1), on floats or arrays alike: the one formula :meth:`step` and :meth:`run`
        share."""
        return h + self.alpha * dv - self.beta * abs(dv) * h - self.gamma * dv * abs(h)

    def _too_big(self, dv: Any) -> Any:
        """Whether an increment is integrated exactly instead (floats or arrays)."""
        return (self.beta + self.gamma) * abs(dv) > MAX_STEP_DECAY

    def step(self, h: NDArray[np.float64], dv: NDArray[np.float64]) -> NDArray[np.float64]:
        """One increment of the state (vectorised over a batch).

        Parameters
        ----------
        h : ndarray
            The state before the increment (the input's units).
        dv : ndarray
            The increment of the input v (broadcast against ``h``).

        Returns
        -------
        ndarray
            The state after it.
        """
        # the explicit update is the model while (beta + gamma)|dv| is small; a larger
        # increment (a command step, a fast transient) is integrated exactly instead: one
        # explicit update would overshoot and can grow without bound (it had made stable
        # loops "diverge")
        ha, da = np.asarray(h), np.asarray(dv)
        if ha.size == 1 and da.size == 1:
            # one loop sample by sample (the periodic scenario: 100 000 calls): float
            # arithmetic, the same two updates, ~5x faster than one-element arrays
            hf, df = float(ha.reshape(-1)[0]), float(da.reshape(-1)[0])
            one = self._exact(hf, df) if self._too_big(df) else self._explicit(hf, df)
            return np.full(np.broadcast_shapes(ha.shape, da.shape), one)
        big = self._too_big(da)
        out = self._explicit(ha, da)
        if np.any(big):
            out = np.array(out, dtype=float, copy=True)
            hh, dd = np.broadcast_to(h, out.shape), np.broadcast_to(dv, out.shape)
            for i in np.flatnonzero(np.broadcast_to(big, out.shape)):
                out.flat[i] = self._exact(float(hh.flat[i]), float(dd.flat[i]))
        return np.asarray(out, dtype=float)

    def _exact(self, h: float, dv: float) -> float:
        """h after the increment dv, integrating dh/dx = s alpha - (beta + gamma s sgn h) h
        (x = |v| travelled, s = sign of dv) exactly: linear in h while sgn h is fixed, so
        exponential, and h changes sign at most once on the way."""
        s = 1.0 if dv > 0 else -1.0
        x = abs(dv)
        while x > 0:
            k = self.beta + self.gamma * s * (1.0 if h > 0 else -1.0 if h < 0 else s)
            if k <= 0:  # no decay: dh/dx = s alpha until h reaches 0 (then k changes)
                if h * s < 0 and self.alpha > 0:
                    to_zero = -h * s / self.alpha
                    if to_zero < x:
                        h, x = 0.0, x - to_zero
                        continue
                return h + s * self.alpha * x
            target = s * self.alpha / k
            new = target + (h - target) * math.exp(-k * x)
            if h != 0 and (new > 0) != (h > 0) and target != h:  # crosses 0: split there
                to_zero = math.log((h - target) / (0.0 - target)) / k
                h, x = 0.0, x - to_zero
                continue
            return new
        return h

    def run(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """The state h along the input path ``v`` (h = 0 at the first sample).

        The increments of :meth:`step` one after the other, on Python floats (a scalar loop
        is ~5x faster than one-element arrays): the same :meth:`_explicit` update and the
        same exact integration of a large increment.

        Parameters
        ----------
        v : (n,) ndarray
            The input path.

        Returns
        -------
        (n,) ndarray
            h at every sample.
        """
        vs = np.asarray(v, float).tolist()
        out = [0.0] * len(vs)
        hk = 0.0
        for k in range(1, len(vs)):
            dv = vs[k] - vs[k - 1]
            hk = self._exact(hk, dv) if self._too_big(dv) else float(self._explicit(hk, dv))
            out[k] = hk
        return np.array(out) if vs else np.zeros_like(v)

    def as_dict(self) -> dict[str, float]:
        """The parameters by name."""
        return {k: float(x) for k, x in asdict(self).items()}


def hysteresis_strength(model: BoucWen, half_span: float, n: int = 2000) -> float:
    """Widest branch gap of v - h over a full-span cycle, relative to the span of v - h.

    The third of three sine cycles of amplitude ``half_span`` (the steady state) is compared
    on its rising and falling branches.

    Parameters
    ----------
    model : BoucWen
        The hysteresis model (h is its output).
    half_span : float
        Amplitude of the input cycle, in the model's input units.
    n : int
        Samples per cycle.

    Returns
    -------
    float
        The strength as a fraction of the span (0: no hysteresis).
    """
    t = np.linspace(0, 3, 3 * n + 1)
    v = half_span * np.sin(2 * np.pi * t)
    out = v - model.run(v)
    last = slice(2 * n, 3 * n + 1)  # third cycle: steady state
    vv, oo = v[last], out[last]
    dv = np.gradient(vv)
    grid = np.linspace(-0.999 * half_span, 0.999 * half_span, 201)
    up, down = dv > 0, dv < 0
    iu, idn = np.argsort(vv[up]), np.argsort(vv[down])
    o_up = np.interp(grid, vv[up][iu], oo[up][iu])
    o_dn = np.interp(grid, vv[down][idn], oo[down][idn])
    return float(np.max(np.abs(o_dn - o_up)) / (np.max(oo) - np.min(oo)))


@functools.lru_cache(maxsize=64)
def calibrate_bouc_wen(strength: float, half_span: float, shape: float = 1.0) -> BoucWen:
    """Bouc-Wen parameters giving ``strength`` for an input half-span ``half_span``.

    The bisection runs the model over full cycles 40 times, so the result is cached (the
    model is frozen and the inputs are numbers).
    """
    if not (math.isfinite(strength) and 0 <= strength < 0.5):
        raise InputError(f"expected a hysteresis strength in [0, 0.5), found {strength}",
                         where="${hysteresis}")
    if not (math.isfinite(half_span) and half_span > 0):
        raise InputError("expected a positive input span for the hysteresis", where="hysteresis")
    b = shape / half_span
    if strength == 0:
        return BoucWen(0.0, b, b)
    lo, hi = 0.0, 2.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if hysteresis_strength(BoucWen(mid, b, b), half_span, 1000) < strength:
            lo = mid
        else:
            hi = mid
    return BoucWen(0.5 * (lo + hi), b, b)
