"""Rational model structure: the order asked for or chosen by validation, a pure delay
compared against right-half-plane zeros, and only the poles and zeros the data support.

Validation: on a separate data set when one is given, else on the odd lines with the model
fitted on the even ones (isolated outlier lines have been screened out before, so the odd
lines are a fair held-out set). Every choice here is made on one figure, the **held-out
NRMSE** ||w (H_val - M)|| / ||w H_val|| with w = 1/sigma of the held-out lines (their noise
as measured, or estimated from their fourth differences; at least 1 % of |H|; floored:
:func:`~fts_tool.ident.quality.score_nrmse`), so that candidates fitted with different
weightings, orders and delays are compared on the same scale (the noise of the held-out
lines adds the same amount to every candidate's figure) and as maximum likelihood would:
an unweighted NRMSE of a double integrator whose noise scales with it sees only its lowest
lines, and one of noisy data is ruled by its noisiest.

Order: 2, 4, 6 ... poles (one zero fewer), until the held-out error has not improved by 1 %
for 4 steps, the real parameters reach half of the fitting lines' real equations
(n_p <= lines / 2), or ``max_poles``; then the candidate with the fewest parameters among
those within ``ORDER_TOLERANCE`` of the best held-out error is chosen (the parsimony rule of
FDIDENT users and MATLAB's ``tfest`` order scans: past that point extra poles fit the
noise). A scan stopped by ``max_poles`` while still improving is said in a warning.

Delay: searched over [0, tau_max], tau_max from the data's phase slope (all of the phase lag
over the band taken as delay, x1.5; at least 2/fmax), on a grid of at most a quarter cycle at
fmax, then a bounded scalar refinement; each point a warm-started refit. A rational model can
mimic a delay with right-half-plane zero pairs and extra poles, so with a delay found the
orders below the chosen one are scanned again with it, and the delayed and delay-free
candidates compete on held-out error and parsimony together (a delay is one parameter, a zero
pair two): a 4-pole model with its delay wins over 12 poles with two right-half-plane zero
pairs that validate no better. A delay of many cycles across the band defeats that: no
delay-free order of the scan fits (a 2 ms delay turns the phase 8 times over 20-4000 Hz),
so the search starts from a 2-pole fit that validates at 100 %. When the delay-free scan's
best held-out error is above ``DELAY_RESCUE_HOLDOUT``, the orders are scanned again with
the delay the phase's straight-line slope implies (:func:`phase_slope_delay`) taken out,
and both scans' candidates compete.

Support (:func:`supported_model`): a pole or zero whose -3 dB bandwidth 2 zeta f is below
the line spacing describes a peak or notch narrower than anything the lines resolve, and a
pole-zero doublet (a zero pair within three lines of a pole pair) next to nothing; each is
removed (a zero with its pole pair, or widened to the line spacing) unless that raises the
error by more than ``SUPPORT_TOLERANCE`` (``UNRESOLVED_TOLERANCE`` for a doublet closer and
narrower than one line): only a feature the data themselves show survives.
The validated structure is judged on the held-out lines, the final fit on all lines.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..progress import Progress
from ._filters import running_mean
from .quality import fit_quality, score_nrmse, weighted_nrmse
from .rational import RationalFit, eval_zpk, fit_rational
from .vectfit import fit_from_poles, vector_fit

__all__ = ["RationalOptions", "FitLines", "fit_rational_model", "probe_holdout", "ORDER_TOLERANCE",
           "DELAY_MARGIN", "MAX_POLES", "SCORE_FLOOR", "SUPPORT_TOLERANCE", "holdout_nrmse",
           "delay_bound", "phase_slope_delay", "supported_model", "n_parameters",
           "line_spacing", "DELAY_RESCUE_HOLDOUT"]

ORDER_TOLERANCE = 0.02
SCORE_FLOOR = 1e-6  # a held-out NRMSE below this is rounding: the data are noise-free
DELAY_MARGIN = 0.02
SUPPORT_TOLERANCE = 0.005  # a removal raising the held-out error by less is no loss
UNRESOLVED_TOLERANCE = 0.5  # a doublet no line resolves goes unless the error rises by more
MAX_POLES = 60
_DELAY_GRID_MAX = 21
# the delay-free scan's best held-out error above which a scan with the phase-slope delay
# is tried: the default validation limit (a model this bad would be flagged anyway, so the
# extra scan costs time only where the delay-free candidates have already failed)
DELAY_RESCUE_HOLDOUT = 0.15
# a phase-slope delay shorter than this many cycles at fmax is what the delay-free scan and
# the delay search handle (right-half-plane zeros mimic it, the search then finds it)
_RESCUE_MIN_CYCLES = 0.25


@dataclass(frozen=True)
class RationalOptions:
    """Order and delay settings of a rational fit."""

    n_poles: int | None = None
    n_zeros: int | None = None
    order_auto: bool = False
    estimate_delay: bool = True
    max_poles: int | None = None
    progress: Progress | None = field(default=None, compare=False)


@dataclass(frozen=True)
class FitLines:
    """Lines to fit or validate on: Hz, H, the fit's weights, and the lines' noise sigma
    when it is known (else the score estimates it)."""

    f: NDArray[np.float64]
    h: NDArray[np.complex128]
    w: NDArray[np.float64]
    s: NDArray[np.float64] | None = None

    def take(self, sel: slice | NDArray[np.bool_]) -> FitLines:
        """A subset of the lines."""
        return FitLines(self.f[sel], self.h[sel], self.w[sel],
                        None if self.s is None else self.s[sel])


def holdout_nrmse(fit: RationalFit, val: FitLines) -> float:
    """The score of ``fit`` (delay included) on the lines of ``val``:
    :func:`~fts_tool.ident.quality.score_nrmse`, the NRMSE weighted by the held-out lines'
    noise (the plain NRMSE for a response of constant noise and modest range).

    Parameters
    ----------
    fit : RationalFit
        The model, its delay ``delay_s`` included in the response.
    val : FitLines
        The held-out lines (Hz, H) and their noise ``s`` (None: estimated from the lines);
        their fit weights ``w`` are not used.

    Returns
    -------
    float
        The larger of the plain and the noise-weighted NRMSE, a fraction.
    """
    return score_nrmse(val.h, fit.response(val.f), val.s)


def n_parameters(n_poles: int, n_zeros: int, delay: bool) -> int:
    """Real parameters of a rational model: its poles, zeros, gain and delay.

    Parameters
    ----------
    n_poles : int
        Number of poles.
    n_zeros : int
        Number of zeros.
    delay : bool
        Whether the model has a delay (one more parameter).

    Returns
    -------
    int
        ``n_poles + n_zeros + 1 + delay``.
    """
    return n_poles + n_zeros + 1 + int(delay)


def line_spacing(f: NDArray[np.float64]) -> float:
    """The median spacing of the lines, Hz (the resolution of the data).

    Parameters
    ----------
    f : ndarray, shape (n,)
        Frequency lines, Hz, increasing.

    Returns
    -------
    float
        The median of ``diff(f)``, Hz; inf with fewer than 2 lines.
    """
    return float(np.median(np.diff(f))) if f.size > 1 else float("inf")


SCAN_ITERATIONS = 6  # relocations per order of the scan, each warm-started from the last


def _fit_order(d: FitLines, n_p: int, n_z: int, delay: float = 0.0,
               poles0: NDArray[np.complex128] | None = None, quick: bool = False,
               vf: bool = False, iterations: int = 20) -> RationalFit:
    """One fit of the given order with the delay removed from the data; the quality is
    against the data with the delay in the model. Vector fitting above 6 poles (or with
    ``vf``), Sanathanan-Koerner + NLS below."""
    hd = d.h * np.exp(2j * np.pi * d.f * delay)
    if (vf or n_p > 6) and n_p - 1 - n_z <= 4:
        fit = vector_fit(d.f, hd, d.w, n_poles=n_p, n_zeros=n_z, poles0=poles0,
                         iterations=4 if quick and poles0 is not None else iterations)
    else:
        fit = fit_rational(d.f, hd, d.w, n_poles=n_p, n_zeros=n_z, refine=not quick,
                           rel_weights=d.w * np.abs(d.h))
        if not quick and n_p - 1 - n_z <= 4:
            # SK + NLS can settle in a local minimum (a spurious pole-zero pair) that vector
            # fitting, which the order scan used, avoids: the better of the two is kept
            alt = vector_fit(d.f, hd, d.w, n_poles=n_p, n_zeros=n_z)
            if weighted_nrmse(hd, alt.response(d.f), d.w) < weighted_nrmse(
                    hd, fit.response(d.f), d.w):
                fit = alt
    return _with_delay(fit, d, delay)


def _with_delay(fit: RationalFit, d: FitLines, delay: float) -> RationalFit:
    fit.delay_s = delay
    fit.quality = fit_quality(d.h, fit.response(d.f))
    return fit


@dataclass
class _Trial:
    """A candidate fitted on the fitting lines and its held-out error."""

    fit: RationalFit
    n_poles: int
    n_zeros: int
    delay: float
    holdout: float

    @property
    def params(self) -> int:
        return n_parameters(self.n_poles, self.n_zeros, self.delay > 0)

    @property
    def rhp_zeros(self) -> int:
        return int(np.count_nonzero(self.fit.zeros.real > 0))


def _trial(d: FitLines, val: FitLines, n_p: int, n_z: int, delay: float = 0.0,
           poles0: NDArray[np.complex128] | None = None, vf: bool = False,
           iterations: int = 20) -> _Trial:
    fit = _fit_order(d, n_p, n_z, delay, poles0, vf=vf, iterations=iterations)
    return _Trial(fit, n_p, n_z, delay, holdout_nrmse(fit, val))


def _split(train: FitLines, val: FitLines | None) -> tuple[FitLines, FitLines, str]:
    if val is not None:
        return train, val, "the validation data"
    return train.take(slice(0, None, 2)), train.take(slice(1, None, 2)), \
        "the odd lines (model fitted on the even ones)"


def _scan_limit(fit_set: FitLines, max_poles: int) -> tuple[int, bool]:
    # about 2 n_p real parameters against 2 real equations per line: at most half of them
    # (held-out validation, not this bound, is what stops an order that fits the noise)
    by_lines = max(2, 2 * (fit_set.f.size // 4))
    return (by_lines, False) if by_lines < max_poles else (max_poles, True)


def _next_poles(prev: _Trial, d: FitLines) -> NDArray[np.complex128]:
    """The previous order's poles and a new pair (1 % damping) where its weighted residual,
    smoothed over a fiftieth of the lines, is largest: a warm start for two more poles."""
    r = np.abs(d.w * (d.h - prev.fit.response(d.f) * 1.0))
    r = running_mean(r, max(3, d.f.size // 50), "nearest")
    wk = 2 * np.pi * float(d.f[int(np.argmax(r))])
    return np.concatenate([prev.fit.poles, [-0.01 * wk + 1j * wk, -0.01 * wk - 1j * wk]])


def _scan(fit_set: FitLines, val: FitLines, max_poles: int, progress: Progress | None,
          delay: float = 0.0, orders: range | None = None
          ) -> tuple[list[_Trial], list[str]]:
    """Fits of increasing order (each warm-started from the one before, SCAN_ITERATIONS
    relocations); stops after 4 steps without a 1 % gain."""
    trials: list[_Trial] = []
    warnings: list[str] = []
    limit, by_max = _scan_limit(fit_set, max_poles)
    steps = orders if orders is not None else range(2, limit + 1, 2)
    best, since = np.inf, 0
    stage = "order scan" if delay == 0 else "order scan with the delay"
    up = steps.step > 0
    for i, n_p in enumerate(steps):
        if progress is not None:
            progress(stage, i, len(steps))
        prev = trials[-1] if trials else None
        if up and prev is not None and prev.n_poles == n_p - 2:
            t = _trial(fit_set, val, n_p, n_p - 1, delay, _next_poles(prev, fit_set),
                       vf=True, iterations=SCAN_ITERATIONS)
        else:
            t = _trial(fit_set, val, n_p, n_p - 1, delay, vf=True,
                       iterations=SCAN_ITERATIONS + 6)
        if not (np.isfinite(t.holdout) and np.isfinite(t.fit.quality.nrmse)):
            warnings.append(f"the {n_p}-pole fit of the order scan failed (its response is "
                            "not finite); left out of the scan")
            continue
        trials.append(t)
        if t.holdout < best * (1 - 0.01) and best > SCORE_FLOOR:  # rounding is no gain
            best, since = t.holdout, 0
        else:
            since += 1
        if since >= 4 and n_p >= 6:
            break
    else:
        if orders is None and since == 0 and len(trials) > 1:
            why = ("the maximum order: raise ${max_order}" if by_max
                   else "half of the lines: more lines are needed for more poles")
            warnings.append(f"the order scan stopped at {limit} poles ({why}) while the "
                            "held-out error was still falling")
    if progress is not None:
        progress(stage, len(steps), len(steps))
    return trials, warnings


def _choose(trials: list[_Trial]) -> _Trial:
    """The fewest parameters (a right-half-plane zero counting as one more) within
    ORDER_TOLERANCE of the best held-out error (ties: fewer right-half-plane zeros, then the
    lower error)."""
    if not trials:
        raise InputError("every fit of the order scan failed (no finite model response); "
                         "give the order (${n_poles})", where="${order}")
    # below SCORE_FLOOR the errors are rounding (noise-free data): every such order is best
    best = max(min(t.holdout for t in trials), SCORE_FLOOR)
    ok = [t for t in trials if t.holdout <= (1 + ORDER_TOLERANCE) * best]
    # a right-half-plane zero counts as one more parameter: a pair that only mimics a
    # delay's phase (validating no better than the delay) loses to the delay
    return min(ok, key=lambda t: (t.params + t.rhp_zeros, t.rhp_zeros, t.holdout))


def delay_bound(d: FitLines) -> float:
    """The longest delay the data's phase allows: all of the unwrapped phase lag across the
    band taken as delay, x1.5, and at least 2/fmax (seconds).

    The phase lag is the sum of the phase steps between neighbouring lines (each wrapped to
    (-pi, pi]), so the lines must be dense enough that no step exceeds half a cycle.

    Parameters
    ----------
    d : FitLines
        The lines (Hz, increasing, at least one) and H on them.

    Returns
    -------
    float
        The upper bound of the delay search, s: ``max(2 / f[-1], 1.5 lag / (2 pi (f[-1] -
        f[0])))`` with ``lag`` the phase lag in rad (a net phase lead counts as none);
        ``2 / f[-1]`` for a single line.
    """
    if d.f.size < 2:
        return 2.0 / float(d.f[-1])
    # the unwrapped phase from the wrapped steps between neighbouring lines
    steps = np.angle(d.h[1:] / d.h[:-1])
    lag = -float(np.sum(steps))
    slope = 1.5 * max(lag, 0.0) / (2 * np.pi * (d.f[-1] - d.f[0]))
    return max(2.0 / float(d.f[-1]), slope)


def phase_slope_delay(d: FitLines) -> float:
    """The delay of the straight line through the unwrapped phase: the least-squares slope
    of phi(f) = phi_0 - 2 pi f tau over the band (0 for a net phase lead).

    A rational part adds a phase that tends to a constant (a multiple of 90 deg per excess
    pole) at high frequency, so over a band many times wider than its modes the slope is
    the delay's; across a mode it is biased by the mode's 180 deg, which the delay search
    started from it corrects.

    Parameters
    ----------
    d : FitLines
        The lines (Hz, increasing) and H on them; the phase steps between neighbouring lines
        must be below half a cycle (as for :func:`delay_bound`).

    Returns
    -------
    float
        tau, s (>= 0; 0 for fewer than 3 lines).
    """
    if d.f.size < 3:
        return 0.0
    phase = np.concatenate([[0.0], np.cumsum(np.angle(d.h[1:] / d.h[:-1]))])
    a = np.column_stack([np.ones_like(d.f), -2 * np.pi * d.f])
    coef = np.linalg.lstsq(a, phase, rcond=None)[0]
    return max(float(coef[1]), 0.0)


def minimum_phase(fit: RationalFit, d: FitLines) -> RationalFit:
    """``fit`` with its right-half-plane zeros reflected into the left half-plane (the same
    magnitude, less phase lag) and its gain refitted on ``d``: the model a delay, not zero
    pairs, would have to account for the phase.

    Parameters
    ----------
    fit : RationalFit
        A rational fit, its delay included.
    d : FitLines
        The lines the gain is refitted on (weighted least squares with weights ``d.w``, delay
        included) and the quality computed on.

    Returns
    -------
    RationalFit
        ``fit`` itself when it has no zero with Re > 0; else a new fit with the reflected
        zeros, the same poles, denominator, delay and method, the refitted gain and numerator,
        and the quality on ``d`` (the other fields, e.g. notes and the order scan, are not
        carried over).
    """
    if not np.any(fit.zeros.real > 0):
        return fit
    zeros = np.where(fit.zeros.real > 0, -fit.zeros.real + 1j * fit.zeros.imag, fit.zeros)
    s = 2j * np.pi * d.f
    shape = eval_zpk(zeros, fit.poles, 1.0, s) * np.exp(-s * fit.delay_s)
    w2 = d.w**2
    k = float(np.real(np.sum(w2 * d.h * np.conj(shape)) / np.sum(w2 * np.abs(shape) ** 2)))
    num = k * np.real(np.poly(zeros))
    new = RationalFit(num, fit.den, fit.delay_s, fit.poles, zeros, fit.quality, fit.method,
                      gain=k)
    return _with_delay(new, d, fit.delay_s)


def _delay_search(d: FitLines, base: _Trial, t_max: float) -> tuple[float, bool]:
    """The delay of ``base``'s order, and whether its model is taken minimum phase.

    The band cannot tell a delay from right-half-plane zero pairs (and extra poles) that
    mimic its phase: at any delay the free fit's error is the same. The minimum-phase fit
    (its right-half-plane zeros reflected) fits only at the delay the data hold. So: over a
    grid of at most a quarter cycle at fmax (then a bounded refinement), the delay that
    minimises the minimum-phase fit's error, when that error comes within
    ``ORDER_TOLERANCE`` of the free fits' best; else the free fit's best delay."""
    from scipy.optimize import minimize_scalar

    cache: dict[float, tuple[float, float]] = {}

    def fit_at(t: float) -> tuple[float, float]:
        if t not in cache:
            # the residues of the delay-free fit's poles, refitted to the data with the
            # delay taken out: one linear solve per delay (a delay moves the zeros, which
            # the residues set, far more than the poles)
            if base.n_poles > 6:
                hd = d.h * np.exp(2j * np.pi * d.f * t)
                fit = _with_delay(fit_from_poles(d.f, hd, d.w, base.fit.poles, base.n_zeros),
                                  d, t)
            else:
                fit = _fit_order(d, base.n_poles, base.n_zeros, t, base.fit.poles,
                                 quick=True)
            mp = minimum_phase(fit, d)
            cache[t] = (weighted_nrmse(d.h, fit.response(d.f), d.w),
                        weighted_nrmse(d.h, mp.response(d.f), d.w))
        return cache[t]

    n_grid = int(np.clip(np.ceil(4 * t_max * d.f[-1]) + 1, 11, _DELAY_GRID_MAX))
    grid = np.linspace(0.0, t_max, n_grid)
    found = np.array([fit_at(float(t)) for t in grid])

    def refined(col: int) -> tuple[float, float]:
        i = int(np.argmin(found[:, col]))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = minimize_scalar(lambda t: fit_at(float(t))[col], bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-2 / d.f[-1],
                                                         "maxiter": 6})
        return (float(res.x), float(res.fun)) if res.fun < found[i, col] else \
            (float(grid[i]), float(found[i, col]))

    t_free, c_free = refined(0)
    t_mp, c_mp = refined(1)
    if c_mp <= (1 + ORDER_TOLERANCE) * c_free:
        return t_mp, True
    return t_free, False


def _orders(opts: RationalOptions) -> tuple[int, int]:
    if opts.n_poles is None:
        raise InputError("a rational model needs a number of poles (${n_poles}, and "
                         "${n_zeros}) or an automatic order (${order})", where="${n_poles}")
    n_p = opts.n_poles
    n_z = opts.n_zeros if opts.n_zeros is not None else n_p - 1
    if n_z > n_p:
        raise InputError(f"expected no more zeros than poles, found {n_z} > {n_p}",
                         where="${n_zeros}")
    return n_p, n_z


def _describe(t: _Trial) -> str:
    rhp = f", {t.rhp_zeros} right-half-plane zero(s)" if t.rhp_zeros else ""
    delay = f" + delay {t.delay * 1e6:.4g} us" if t.delay > 0 else ""
    return f"{t.n_poles} poles{delay}{rhp}: held-out {100 * t.holdout:.3g} %"


def _with_delay_candidates(fit_set: FitLines, val: FitLines, chosen: _Trial,
                           trials: list[_Trial], order_auto: bool, t_max: float,
                           progress: Progress | None) -> tuple[_Trial, list[_Trial], str]:
    """The delay against the delay-free fits (and their right-half-plane zeros)."""
    if progress is not None:
        progress("delay search", 0, 1)
    t, mp = _delay_search(fit_set, chosen, t_max)
    if progress is not None:
        progress("delay search", 1, 1)
    if t <= 0:
        return chosen, [], (f"delay search over 0-{t_max * 1e6:.4g} us: none improves the "
                            "fit")
    delayed = [_trial(fit_set, val, chosen.n_poles, chosen.n_zeros, t, chosen.fit.poles)]
    if order_auto:
        # with the delay, fewer poles may do what the right-half-plane zeros did; down to
        # the first order that validates worse than the parsimony rule could take
        best = min(chosen.holdout, delayed[0].holdout)
        for n_p in range(chosen.n_poles - 2, 1, -2):
            x = _trial(fit_set, val, n_p, n_p - 1, t, vf=True,
                       iterations=SCAN_ITERATIONS + 6)
            if not np.isfinite(x.holdout):
                break
            delayed.append(x)
            best = min(best, x.holdout)
            if x.holdout > (1 + ORDER_TOLERANCE) * best:
                break
    if mp:  # the delay the minimum-phase fit needs: its zeros in the left half-plane
        delayed = [_minimum_phase_trial(x, fit_set, val) for x in delayed]
    top = min(delayed, key=lambda x: x.holdout)
    if order_auto and top.n_poles <= 12:
        # zeros far out of the band trade phase with the delay: fewer of them (each with its
        # own delay), if they validate as well, are the simpler model
        for n_z in range(top.n_zeros - 2, max(top.n_poles - 6, -1), -2):
            base = _trial(fit_set, val, top.n_poles, n_z)
            t_z, mp_z = _delay_search(fit_set, base, t_max)
            x = _trial(fit_set, val, top.n_poles, n_z, t_z, base.fit.poles)
            delayed.append(_minimum_phase_trial(x, fit_set, val) if mp_z else x)
    if order_auto:
        pick = _choose(trials + delayed)
    else:
        d = delayed[0]
        gain = d.holdout < (1 - DELAY_MARGIN) * chosen.holdout
        tie = d.holdout <= (1 + ORDER_TOLERANCE) * chosen.holdout and \
            d.rhp_zeros < chosen.rhp_zeros
        pick = d if gain or tie else chosen
    best_delayed = min(delayed, key=lambda x: x.holdout)
    note = (f"delay search over 0-{t_max * 1e6:.4g} us found {t * 1e6:.4g} us; "
            f"without it {_describe(chosen)}, with it {_describe(best_delayed)}: "
            + (f"delay kept ({pick.n_poles} poles)" if pick.delay > 0
               else "delay not kept (no better on held-out data)"))
    return pick, delayed, note


def _minimum_phase_trial(t: _Trial, fit_set: FitLines, val: FitLines) -> _Trial:
    """``t`` with its right-half-plane zeros reflected, when that validates as well."""
    fit = minimum_phase(t.fit, fit_set)
    held = holdout_nrmse(fit, val)
    if fit is t.fit or held > (1 + ORDER_TOLERANCE) * t.holdout:
        return t
    return _Trial(fit, t.n_poles, t.n_zeros, t.delay, held)


def _remove_poles(fit: RationalFit, d: FitLines, drop: NDArray[np.bool_]) -> RationalFit:
    """``fit`` without the poles ``drop`` (pairs), its residues refitted on ``d``, one zero
    fewer per pole removed (the relative degree kept)."""
    poles = fit.poles[~drop]
    n_z = max(fit.zeros.size - int(np.count_nonzero(drop)), 0)
    n_z = min(n_z, poles.size)
    hd = d.h * np.exp(2j * np.pi * d.f * fit.delay_s)
    new = fit_from_poles(d.f, hd, d.w, poles, n_z)
    new.method = fit.method
    return _with_delay(new, d, fit.delay_s)


def _bandwidth_hz(r: complex) -> float:
    """-3 dB bandwidth 2 zeta f of a root's resonance (or notch), Hz."""
    return abs(r.real) / np.pi


def _narrow(fit: RationalFit, df: float) -> list[complex]:
    """Upper-half-plane poles and zeros narrower than the line spacing, narrowest first."""
    roots = np.concatenate([fit.poles[fit.poles.imag > 0], fit.zeros[fit.zeros.imag > 0]])
    return sorted((complex(r) for r in roots if _bandwidth_hz(r) < df), key=_bandwidth_hz)


def _doublets(fit: RationalFit, df: float) -> list[complex]:
    """Upper-half-plane poles with a zero within three lines of them, narrowest first."""
    z = fit.zeros[fit.zeros.imag > 0]
    if not z.size:
        return []
    return sorted((complex(p) for p in fit.poles
                   if p.imag > 0 and np.min(np.abs(z - p)) / (2 * np.pi) < 3 * df),
                  key=_bandwidth_hz)


def _pair_mask(roots: NDArray[np.complex128], r: complex) -> NDArray[np.bool_]:
    tol = 1e-12 * max(abs(r), 1.0)
    return (np.abs(roots - r) < tol) | (np.abs(roots - np.conj(r)) < tol)


def _is_pole(fit: RationalFit, r: complex) -> bool:
    return bool(np.any(_pair_mask(fit.poles, r)))


def _nearest_pole_pair(fit: RationalFit, z: complex) -> complex | None:
    up = fit.poles[fit.poles.imag > 0]
    return complex(up[np.argmin(np.abs(up - z))]) if up.size else None


def _widen_zero(fit: RationalFit, d: FitLines, z: complex, df: float) -> RationalFit:
    """The zero pair at ``z`` widened to the line spacing (its side of the axis kept), the
    gain refitted: the narrowest notch the lines resolve."""
    re = float(np.sign(z.real) or -1.0) * np.pi * df * (1 + 1e-9)
    zeros = fit.zeros.copy()
    zeros[_pair_mask(zeros, z)] = [complex(re, x.imag) for x in zeros[_pair_mask(zeros, z)]]
    s = 2j * np.pi * d.f
    shape = eval_zpk(zeros, fit.poles, 1.0, s) * np.exp(-s * fit.delay_s)
    w2 = d.w**2
    k = float(np.real(np.sum(w2 * d.h * np.conj(shape)) / np.sum(w2 * np.abs(shape) ** 2)))
    num = k * np.real(np.poly(zeros)) if zeros.size else np.array([k])
    new = RationalFit(num, fit.den, fit.delay_s, fit.poles, zeros, fit.quality, fit.method,
                      gain=k)
    return _with_delay(new, d, fit.delay_s)


def _without_root(fit: RationalFit, d: FitLines, r: complex, df: float
                  ) -> tuple[RationalFit, str]:
    """``fit`` without the root pair ``r`` (a zero goes with the pole pair within three
    lines of it, or is widened to the line spacing when there is none), and what was done."""
    if _is_pole(fit, r):
        return _remove_poles(fit, d, _pair_mask(fit.poles, r)), "removed"
    p = _nearest_pole_pair(fit, r)
    if p is not None and abs(p - r) / (2 * np.pi) < 3 * df:
        return _remove_poles(fit, d, _pair_mask(fit.poles, p)), "removed (with its pole pair)"
    return _widen_zero(fit, d, r, df), "widened to the line spacing"


def _unresolved_doublets(fit: RationalFit, df: float) -> list[complex]:
    """Upper poles with a zero closer than one line spacing and one of the two narrower than
    it: a pole-zero pair whose feature no line of the data resolves."""
    z = fit.zeros[fit.zeros.imag > 0]
    out = []
    for p in fit.poles[fit.poles.imag > 0]:
        if not z.size:
            break
        zz = z[int(np.argmin(np.abs(z - p)))]
        if abs(zz - p) / (2 * np.pi) < df and min(_bandwidth_hz(p), _bandwidth_hz(zz)) < df:
            out.append(complex(p))
    return sorted(out, key=_bandwidth_hz)


def supported_model(fit: RationalFit, d: FitLines, df: float, val: FitLines | None = None
                    ) -> tuple[RationalFit, list[str]]:
    """``fit`` reduced to the poles and zeros the data support (module docstring).

    - A pole-zero doublet closer than one line spacing with a bandwidth below it describes
      a feature no line resolves: its pole pair is removed (the residues refitted) unless
      the error would rise by more than ``UNRESOLVED_TOLERANCE`` (half) without it: then the
      data lean on it (a narrow resonance with a zero beside it).
    - Every other complex pole or zero narrower than the line spacing, and every doublet
      within three lines, is tried without: the change is kept when the error on the judging
      lines (``val``, or ``d`` itself) rises by no more than ``SUPPORT_TOLERANCE``. A narrow
      root whose removal costs more is a feature the lines show (an undersampled resonance)
      and stays.

    Parameters
    ----------
    fit : RationalFit
        A fit to the lines ``d`` (delay included).
    d : FitLines
        The lines it was fitted to (residues are refitted on them).
    df : float
        The data's line spacing, Hz.
    val : FitLines, optional
        Held-out lines to judge on (default ``d``).

    Returns
    -------
    (RationalFit, list of str)
        The reduced fit and a note per change.
    """
    ref = val if val is not None else d
    base = holdout_nrmse(fit, ref)
    notes: list[str] = []
    tried: list[complex] = []
    for _ in range(fit.poles.size):
        bad = [p for p in _unresolved_doublets(fit, df)
               if not any(abs(p - t) < 1e-9 * abs(p) for t in tried)]
        if not bad:
            break
        p = bad[0]
        tried.append(p)
        if fit.poles.size <= 2:  # a model keeps at least one pole pair
            break
        alt = _remove_poles(fit, d, _pair_mask(fit.poles, p))
        e = holdout_nrmse(alt, ref)
        what = (f"pole-zero doublet at {abs(p) / (2 * np.pi):.5g} Hz (closer and narrower "
                f"than the line spacing {df:.3g} Hz: no line resolves it)")
        if e <= (1 + UNRESOLVED_TOLERANCE) * max(base, SCORE_FLOOR):
            notes.append(f"{what} removed: error {100 * base:.3g} % -> {100 * e:.3g} %")
            fit, base = alt, e
        else:  # the data lean on it: a narrow resonance with a zero beside it
            notes.append(f"kept the {what}: the error would rise from {100 * base:.3g} % "
                         f"to {100 * e:.3g} % without it")

    def untried(roots: list[complex]) -> list[complex]:
        return [r for r in roots if not any(abs(r - t) < 1e-9 * abs(r) for t in tried)]

    for _ in range(2 * (fit.poles.size + fit.zeros.size)):
        narrow = untried(_narrow(fit, df))
        cands = narrow or untried(_doublets(fit, df))
        if not cands:
            break
        r = cands[0]
        tried.append(r)
        kind = "pole" if _is_pole(fit, r) else "zero"
        alt, how = _without_root(fit, d, r, df)
        if alt.poles.size == 0:  # a model keeps at least one pole pair
            continue
        e = holdout_nrmse(alt, ref)
        what = (f"{kind} pair at {abs(r) / (2 * np.pi):.5g} Hz (bandwidth "
                f"{_bandwidth_hz(r):.2g} Hz" + (f", below the line spacing {df:.3g} Hz)"
                                                if narrow else ", a pole-zero doublet)"))
        if e <= (1 + SUPPORT_TOLERANCE) * max(base, SCORE_FLOOR):
            notes.append(f"{what} {how}: error {100 * base:.3g} % -> {100 * e:.3g} %")
            fit, base = alt, min(base, e)
        elif narrow:
            notes.append(f"kept the {what}: the data show it (error {100 * base:.3g} % -> "
                         f"{100 * e:.3g} % without it)")
    return fit, notes


def _final_fit(train: FitLines, n_p: int, n_z: int, delay: float,
               poles0: NDArray[np.complex128] | None, chosen: _Trial | None) -> RationalFit:
    """The validated structure fitted on every line; minimum phase when the validated one
    is and that fits as well."""
    fit = _fit_order(train, n_p, n_z, delay, poles0)
    if poles0 is not None and poles0.size == n_p:
        # the relocation from the validated poles can run away (poles decades above the
        # band make it ill-conditioned: a 1e-10 held-out fit became 99.6 % on every line);
        # the validated poles with their residues refitted on every line are the fallback
        kept = _with_delay(fit_from_poles(train.f, train.h * np.exp(2j * np.pi * train.f
                                                                    * delay),
                                          train.w, poles0, n_z), train, delay)
        if holdout_nrmse(kept, train) < holdout_nrmse(fit, train):
            fit = kept
    if chosen is not None and chosen.rhp_zeros == 0 and np.any(fit.zeros.real > 0):
        mp = minimum_phase(fit, train)
        if holdout_nrmse(mp, train) <= (1 + ORDER_TOLERANCE) * holdout_nrmse(fit, train):
            fit = mp
    return fit


def probe_holdout(train: FitLines, fit: RationalFit, validation: FitLines | None = None
                  ) -> float:
    """The held-out score of ``fit``'s structure (order, zeros, delay; warm-started from its
    poles) refitted on the fitting lines of ``train`` with ``train``'s weights: how another
    weighting does at a structure already chosen, without a scan of its own.

    Parameters
    ----------
    train : FitLines
        The lines and the weighting to probe; without ``validation`` the structure is refitted
        on its even lines and scored on its odd ones.
    fit : RationalFit
        The chosen model whose numbers of poles and zeros, delay and poles (as the start) are
        reused.
    validation : FitLines, optional
        Held-out lines of another record: then the refit uses every line of ``train``.

    Returns
    -------
    float
        The refit's held-out score (:func:`holdout_nrmse`), a fraction; inf when ``fit`` has
        no poles or the fitting lines are fewer than its poles + zeros + 2.
    """
    fit_set, val, _ = _split(train, validation)
    if fit.poles.size == 0 or fit_set.f.size < fit.poles.size + fit.zeros.size + 2:
        return float("inf")
    trial = _fit_order(fit_set, fit.poles.size, fit.zeros.size, fit.delay_s, fit.poles)
    return holdout_nrmse(trial, val)


def _delay_rescue(fit_set: FitLines, val: FitLines, train: FitLines, chosen: _Trial,
                  opts: RationalOptions) -> tuple[list[_Trial], str] | None:
    """The order scan again with the phase-slope delay taken out, when no delay-free order
    validated (the module docstring); None when it is not tried or finds nothing."""
    if not opts.estimate_delay or chosen.holdout <= DELAY_RESCUE_HOLDOUT:
        return None
    t0 = min(phase_slope_delay(train), delay_bound(train))
    if t0 * float(train.f[-1]) < _RESCUE_MIN_CYCLES:
        return None
    more, _ = _scan(fit_set, val, opts.max_poles or MAX_POLES, opts.progress, delay=t0)
    if not more:
        return None
    best = min(more, key=lambda t: t.holdout)
    return more, (f"no delay-free order validated (best: {_describe(chosen)}); scanned "
                  f"again with the phase slope's delay {t0 * 1e6:.4g} us taken out (best: "
                  f"{_describe(best)})")


def fit_rational_model(train: FitLines, opts: RationalOptions,
                       validation: FitLines | None = None) -> RationalFit:
    """Rational fit of ``train`` with the order, delay and support rules of the module
    docstring.

    Parameters
    ----------
    train : FitLines
        The lines to fit (and, without ``validation``, to split into even and odd lines).
    opts : RationalOptions
        The order (given or automatic) and whether to search a delay.
    validation : FitLines, optional
        Held-out lines of another record.

    Returns
    -------
    RationalFit
        Fitted on every line of ``train``; ``validation_nrmse`` is the held-out error of the
        same structure fitted on the fitting lines; ``order_scan``, ``notes`` and
        ``warnings`` say what was tried and why.

    Raises
    ------
    InputError
        Too few lines for the order, or every fit of the scan failed.
    """
    fit_set, val, val_what = _split(train, validation)
    warnings: list[str] = []
    notes: list[str] = []
    trials: list[_Trial] = []
    chosen: _Trial | None
    if opts.order_auto:
        if fit_set.f.size < 16:
            raise InputError(f"{fit_set.f.size} lines are too few for an automatic order "
                             "choice (at least 16 to fit, as many again held out)",
                             where="${data}", hint="give the order: ${n_poles} (and ${n_zeros})")
        trials, warnings = _scan(fit_set, val, opts.max_poles or MAX_POLES, opts.progress)
        chosen = _choose(trials)
        rescue = _delay_rescue(fit_set, val, train, chosen, opts)
        if rescue is not None:
            trials += rescue[0]
            chosen = _choose(trials)
            notes.append(rescue[1])
    else:
        n_p, n_z = _orders(opts)
        if train.f.size < n_p + n_z + 2:
            raise InputError(f"{train.f.size} lines cannot support {n_p} poles and {n_z} "
                             "zeros", where="${n_poles}")
        chosen = _trial(fit_set, val, n_p, n_z) if fit_set.f.size >= n_p + n_z + 2 else None
    scan_rows = list(trials)
    if chosen is not None and opts.estimate_delay:
        chosen, delayed, note = _with_delay_candidates(
            fit_set, val, chosen, trials, opts.order_auto, delay_bound(train), opts.progress)
        scan_rows += delayed
        notes.append(note)
    df = line_spacing(train.f)
    if chosen is not None:
        # the validated structure, reduced to what the (fitting) lines support
        pruned, prune_notes = supported_model(chosen.fit, fit_set, line_spacing(fit_set.f),
                                              val)
        notes += [f"held-out fit: {n}" for n in prune_notes]
        n_p, n_z, delay = pruned.poles.size, pruned.zeros.size, chosen.delay
        poles0: NDArray[np.complex128] | None = pruned.poles
        held_out = holdout_nrmse(pruned, val)
    else:
        delay, poles0, held_out = 0.0, None, None
    if n_p < 1:  # the support rules left nothing (data without a response): keep the order
        n_p, n_z, poles0 = chosen.n_poles, chosen.n_zeros, chosen.fit.poles  # type: ignore
    fit = _final_fit(train, n_p, n_z, delay, poles0, chosen)
    fit, final_notes = supported_model(fit, train, df)
    notes += final_notes
    fit.order_scan = [{"poles": t.n_poles, "zeros": t.n_zeros,
                       "fit_nrmse": t.fit.quality.nrmse, "validation_nrmse": t.holdout,
                       "delay_s": t.delay} for t in scan_rows]
    fit.warnings = warnings
    fit.notes = notes
    if validation is not None:
        fit.validation_nrmse = holdout_nrmse(fit, validation)
    else:
        fit.validation_nrmse = held_out
    fit.method += (f" (order auto: {chosen.n_poles if chosen else n_p} poles by validation "
                   f"on {val_what})" if opts.order_auto else "")
    fit.notes.append(f"validation on {val_what}")
    return fit
