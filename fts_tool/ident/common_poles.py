"""A common-denominator model of every channel of an FRF matrix.

Shared poles, each channel's own zeros and gain (vector fitting of all responses at once, as
MIMO identification toolboxes fit a multi-channel FRF), with the rules of
:mod:`~fts_tool.ident.select`:

- held-out validation on the odd lines (the structure fitted on the even ones) or on a
  validation record; the figure is the RMS over channels of each channel's score (the
  larger of its plain and noise-weighted NRMSE: :func:`~fts_tool.ident.quality.score_nrmse`),
  so every channel counts alike whatever its units;
- order scan 2, 4, 6 ... poles (warm-started), stopped after 4 steps without a 1 % gain,
  the fewest poles within ``ORDER_TOLERANCE`` of the best;
- one delay for every channel, searched up to what the phase slope implies and kept when it
  validates as well with fewer parameters or better;
- poles narrower than the line spacing removed unless that raises the held-out error by more
  than ``SUPPORT_TOLERANCE``; a channel's zero narrower than the line spacing widened to it
  under the same test.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..progress import Progress
from ._filters import running_mean
from .quality import noise_weights, score_nrmse
from .rational import RationalFit
from .select import (
    DELAY_MARGIN,
    ORDER_TOLERANCE,
    SCAN_ITERATIONS,
    SCORE_FLOOR,
    SUPPORT_TOLERANCE,
    FitLines,
    _bandwidth_hz,
    _widen_zero,
    delay_bound,
    line_spacing,
)
from .vectfit import fit_from_poles, start_poles, vector_fit_multi

__all__ = ["CommonFit", "fit_common_poles"]


@dataclass
class CommonFit:
    """Shared poles, one fit per channel (delay included), and the held-out record."""

    poles: NDArray[np.complex128]
    fits: list[RationalFit]
    delay: float
    holdout: float
    holdout_channels: list[float]
    scan: list[dict[str, float]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


@dataclass
class _Lines:
    f: NDArray[np.float64]
    H: NDArray[np.complex128]  # (lines, channels)
    W: NDArray[np.float64]  # (lines, channels)

    def take(self, sel: slice) -> _Lines:
        return _Lines(self.f[sel], self.H[sel], self.W[sel])


def _fit(d: _Lines, n_p: int, delay: float, poles0: NDArray[np.complex128] | None,
         iterations: int) -> list[RationalFit]:
    hd = d.H * np.exp(2j * np.pi * d.f * delay)[:, None]
    fits = vector_fit_multi(d.f, hd, d.W, n_poles=n_p, n_zeros=n_p - 1,
                            iterations=iterations, poles0=poles0)
    for fit in fits:
        fit.delay_s = delay
    return fits


def _refit(d: _Lines, poles: NDArray[np.complex128], delay: float) -> list[RationalFit]:
    hd = d.H * np.exp(2j * np.pi * d.f * delay)[:, None]
    w = d.W / np.linalg.norm(d.W * d.H, axis=0, keepdims=True)
    out = []
    for j in range(d.H.shape[1]):
        fit = fit_from_poles(d.f, hd[:, j], w[:, j], poles, max(poles.size - 1, 0))
        fit.delay_s = delay
        out.append(fit)
    return out


def _errors(fits: list[RationalFit], v: _Lines) -> list[float]:
    return [score_nrmse(v.H[:, j], fit.response(v.f)) for j, fit in enumerate(fits)]


def _rms(e: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(e))))


@dataclass
class _Trial:
    fits: list[RationalFit]
    n_poles: int
    delay: float
    holdout: float

    @property
    def params(self) -> int:  # shared poles, each channel's zeros and gain, the delay
        return self.n_poles + len(self.fits) * self.n_poles + int(self.delay > 0)


def _trial(d: _Lines, v: _Lines, n_p: int, delay: float,
           poles0: NDArray[np.complex128] | None, iterations: int) -> _Trial:
    fits = _fit(d, n_p, delay, poles0, iterations)
    return _Trial(fits, n_p, delay, _rms(_errors(fits, v)))


def _next(prev: _Trial, d: _Lines) -> NDArray[np.complex128]:
    r = sum(np.abs(d.W[:, j] * (d.H[:, j] - fit.response(d.f))) /
            np.linalg.norm(d.W[:, j] * d.H[:, j]) for j, fit in enumerate(prev.fits))
    r = running_mean(np.asarray(r, float), max(3, d.f.size // 50), "nearest")
    wk = 2 * np.pi * float(d.f[int(np.argmax(r))])
    return np.concatenate([prev.fits[0].poles, [-0.01 * wk + 1j * wk, -0.01 * wk - 1j * wk]])


def _orders(limit: int) -> list[int]:
    """2, 4, 6, 8, then every 4 poles: a multi-channel fit costs a QR per channel per
    relocation, and the order is refined around the best afterwards."""
    return [n for n in [2, 4, 6, 8, *range(12, limit + 1, 4)] if n <= limit]


def _scan(d: _Lines, v: _Lines, limit: int, delay: float, progress: Progress | None
          ) -> list[_Trial]:
    trials: list[_Trial] = []
    best, since = np.inf, 0
    steps = _orders(limit)
    for i, n_p in enumerate(steps):
        if progress is not None:
            progress("order scan (common poles)", i, len(steps))
        t = _grow(trials[-1], d, v, n_p, delay) if trials else _trial(
            d, v, n_p, delay, start_poles(d.f, n_p), SCAN_ITERATIONS + 6)
        if not np.isfinite(t.holdout):
            continue
        trials.append(t)
        if t.holdout < best * (1 - 0.01) and best > SCORE_FLOOR:
            best, since = t.holdout, 0
        else:
            since += 1
        if since >= (4 if n_p <= 8 else 3) and n_p >= 6:
            break
    if trials:  # the orders next to the best, for the parsimony rule's last step
        top = min(trials, key=lambda t: t.holdout)
        done = {t.n_poles for t in trials}
        for n_p in (top.n_poles - 2, top.n_poles + 2):
            if 2 <= n_p <= limit and n_p not in done:
                base = max((t for t in trials if t.n_poles < n_p), key=lambda t: t.n_poles)
                t = _grow(base, d, v, n_p, delay)
                if np.isfinite(t.holdout):
                    trials.append(t)
    if progress is not None:
        progress("order scan (common poles)", len(steps), len(steps))
    return sorted(trials, key=lambda t: t.n_poles)


def _grow(prev: _Trial, d: _Lines, v: _Lines, n_p: int, delay: float) -> _Trial:
    """A fit of ``n_p`` poles warm-started from ``prev`` with new pairs where its residual
    is largest, one pair at a time."""
    poles = prev.fits[0].poles
    t = prev
    while poles.size < n_p:
        poles = _next(t, d)
        t = _trial(d, v, poles.size, delay, poles, 2 if poles.size < n_p else
                   SCAN_ITERATIONS)
    return t


def _choose(trials: list[_Trial]) -> _Trial:
    if not trials:
        raise InputError("every fit of the order scan failed", where="${order}")
    best = max(min(t.holdout for t in trials), SCORE_FLOOR)
    return min((t for t in trials if t.holdout <= (1 + ORDER_TOLERANCE) * best),
               key=lambda t: (t.params, t.holdout))


def _delay(d: _Lines, base: _Trial, t_max: float) -> float:
    from scipy.optimize import minimize_scalar

    def cost(t: float) -> float:
        fits = _fit(d, base.n_poles, t, base.fits[0].poles, 2)
        return _rms([float(np.linalg.norm(d.W[:, j] * (d.H[:, j] - fit.response(d.f))) /
                           np.linalg.norm(d.W[:, j] * d.H[:, j])) for j, fit in enumerate(fits)])

    grid = np.linspace(0.0, t_max, int(np.clip(np.ceil(2 * t_max * d.f[-1]) + 1, 9, 15)))
    costs = [cost(float(t)) for t in grid]
    i = int(np.argmin(costs))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    res = minimize_scalar(cost, bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-3 / d.f[-1], "maxiter": 10})
    return float(res.x) if res.fun < costs[i] else float(grid[i])


def _with_delay(fit_set: _Lines, val: _Lines, chosen: _Trial, trials: list[_Trial],
                order_auto: bool) -> tuple[_Trial, list[_Trial], str]:
    """The common delay against the delay-free fits (and, with the order free, fewer poles
    with it)."""
    t_max = max(delay_bound(FitLines(fit_set.f, fit_set.H[:, j], fit_set.W[:, j]))
                for j in range(fit_set.H.shape[1]))
    t = _delay(fit_set, chosen, t_max)
    if t <= 0:
        return chosen, [], ""
    delayed = [_trial(fit_set, val, chosen.n_poles, t, chosen.fits[0].poles, 10)]
    if order_auto:
        for n_p in range(chosen.n_poles - 2, 1, -2):
            delayed.append(_trial(fit_set, val, n_p, t, None, SCAN_ITERATIONS + 6))
            if delayed[-1].holdout > (1 + 4 * ORDER_TOLERANCE) * min(
                    x.holdout for x in delayed):
                break
    pick = _choose(trials + delayed) if order_auto else (
        delayed[0] if delayed[0].holdout < (1 - DELAY_MARGIN) * chosen.holdout else chosen)
    note = (f"delay search over 0-{t_max * 1e6:.4g} us found {t * 1e6:.4g} us: without it "
            f"{chosen.n_poles} poles, held-out {100 * chosen.holdout:.3g} %; "
            + (f"kept with {pick.n_poles} poles, held-out {100 * pick.holdout:.3g} %"
               if pick.delay > 0 else "not kept"))
    return pick, delayed, note


def _supported(fits: list[RationalFit], d: _Lines, v: _Lines, df: float
               ) -> tuple[list[RationalFit], list[str]]:
    """Shared poles narrower than the line spacing removed, each channel's narrow zeros
    widened, when the held-out error allows (module docstring)."""
    notes: list[str] = []
    base = _rms(_errors(fits, v))
    tried: list[complex] = []
    poles = fits[0].poles
    for _ in range(poles.size):
        narrow = [complex(p) for p in poles if p.imag > 0 and _bandwidth_hz(p) < df
                  and not any(abs(p - t) < 1e-9 * abs(p) for t in tried)]
        if not narrow:
            break
        p = min(narrow, key=_bandwidth_hz)
        tried.append(p)
        keep = ~((np.abs(poles - p) < 1e-9 * abs(p)) | (np.abs(poles - np.conj(p)) <
                                                       1e-9 * abs(p)))
        alt = _refit(d, poles[keep], fits[0].delay_s)
        e = _rms(_errors(alt, v))
        if e <= (1 + SUPPORT_TOLERANCE) * max(base, SCORE_FLOOR):
            notes.append(f"pole pair at {abs(p) / (2 * np.pi):.5g} Hz (bandwidth "
                         f"{_bandwidth_hz(p):.2g} Hz, below the line spacing {df:.3g} Hz) "
                         f"removed: error {100 * base:.3g} % -> {100 * e:.3g} %")
            fits, poles, base = alt, poles[keep], min(base, e)
    out: list[RationalFit] = []
    for j, ch in enumerate(fits):
        dj = FitLines(d.f, d.H[:, j], d.W[:, j])
        vj = _Lines(v.f, v.H[:, j:j + 1], np.ones((v.f.size, 1)))
        for z in sorted((complex(z) for z in ch.zeros if z.imag > 0 and
                         _bandwidth_hz(z) < df), key=_bandwidth_hz):
            wide = _widen_zero(ch, dj, z, df)
            e0, e1 = _errors([ch], vj)[0], _errors([wide], vj)[0]
            if e1 <= (1 + SUPPORT_TOLERANCE) * max(e0, SCORE_FLOOR):
                notes.append(f"channel {j + 1}: zero pair at {abs(z) / (2 * np.pi):.5g} Hz "
                             f"(bandwidth {_bandwidth_hz(z):.2g} Hz) widened to the line "
                             "spacing")
                ch = wide
        out.append(ch)
    return out, notes


def _sets(train: _Lines, validation: tuple[NDArray[np.float64], NDArray[np.complex128]] | None
          ) -> tuple[_Lines, _Lines, str]:
    """The fitting and the held-out lines, and what they are."""
    if validation is not None:
        f, h = validation
        return train, _Lines(f, np.asarray(h).reshape(f.size, -1),
                             np.ones((f.size, train.H.shape[1]))), "the validation data"
    return (train.take(slice(0, None, 2)), train.take(slice(1, None, 2)),
            "the odd lines (model fitted on the even ones)")


def fit_common_poles(f: NDArray[np.float64], H: NDArray[np.complex128],
                     W: NDArray[np.float64] | None = None, *, n_poles: int | None = None,
                     estimate_delay: bool = True, max_poles: int = 60,
                     validation: tuple[NDArray[np.float64], NDArray[np.complex128]] | None
                     = None, progress: Progress | None = None) -> CommonFit:
    """A common-denominator rational model of the columns of ``H`` (module docstring).

    Parameters
    ----------
    f : (m,) ndarray, Hz
    H : (m, c) ndarray
        One channel per column (each in its own units).
    W : (m, c) ndarray, optional
        Weights 1/sigma (default: each channel's noise weights, the noise estimated from
        its lines: :func:`~fts_tool.ident.quality.noise_weights`).
    n_poles : int, optional
        The number of shared poles (default: chosen by the order scan).
    estimate_delay : bool
        Search one delay for every channel.
    max_poles : int
        Bound of the order scan.
    validation : (f, H), optional
        A validation record's lines and channels.
    progress : callable, optional
        ``progress(stage, done, total)``.

    Returns
    -------
    CommonFit
        Fitted on every line; ``holdout`` is the held-out RMS NRMSE of the same structure.

    Raises
    ------
    InputError
        Too few lines, or every fit failed.
    """
    H = np.asarray(H, complex).reshape(f.size, -1)
    W = np.column_stack([noise_weights(H[:, j]) for j in range(H.shape[1])]) \
        if W is None else np.asarray(W, float).reshape(H.shape)
    train = _Lines(np.asarray(f, float), H, W)
    fit_set, val, what = _sets(train, validation)
    if fit_set.f.size < 16:
        raise InputError(f"{fit_set.f.size} fitting lines are too few for a model",
                         where="${data}")
    # shared poles and each channel's zeros and gain, n_p (1 + c) parameters, against half of
    # the 2 c real equations per line
    c = H.shape[1]
    limit = min(max_poles, max(2, 2 * int(fit_set.f.size * c / (1 + c) // 2)))
    if n_poles is None:
        trials = _scan(fit_set, val, limit, 0.0, progress)
        chosen = _choose(trials)
    else:
        chosen = _trial(fit_set, val, n_poles, 0.0, None, 20)
        trials = [chosen]
    notes: list[str] = []
    rows = list(trials)
    if estimate_delay:
        chosen, delayed, note = _with_delay(fit_set, val, chosen, trials, n_poles is None)
        rows += delayed
        if note:
            notes.append(note)
    fits, prune = _supported(chosen.fits, fit_set, val, line_spacing(fit_set.f))
    notes += [f"held-out fit: {n}" for n in prune]
    poles0 = fits[0].poles
    held_ch = _errors(fits, val)
    final = _fit(train, poles0.size, chosen.delay, poles0, 10) if poles0.size else fits
    final, prune2 = _supported(final, train, train, line_spacing(train.f))
    notes += prune2
    notes.append(f"validation on {what}")
    scan = [{"poles": t.n_poles, "zeros": t.n_poles - 1,
             "fit_nrmse": _rms(_errors(t.fits, fit_set)), "validation_nrmse": t.holdout,
             "delay_s": t.delay} for t in rows]
    if validation is not None:
        held_ch = _errors(final, val)
    return CommonFit(final[0].poles, final, chosen.delay, _rms(held_ch), held_ch, scan, notes)
