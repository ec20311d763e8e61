"""The model identify writes by default: structure, weighting and order chosen by held-out
validation, and the reasons.

Candidates: the FTS paper's Eq. 8 (``fts3``, with its delay kept only when it helps) and a
rational model (order scan, delay against right-half-plane zeros, supported poles and zeros:
:mod:`~fts_tool.ident.select`), each fitted with two weightings:

- ``noise`` (:func:`~fts_tool.ident.quality.noise_weights`): 1/sigma with sigma the lines'
  noise as the data give it (the spread between periods, the sweep's differences, a
  ``sigma`` column, the coherence) or as estimated from the lines' fourth differences, never
  below 1 % of |H| and no line weighing less than a tenth of the median weight: a coherence
  that dips at the dominant resonance (an H1 estimate's leakage bias) cannot drop that mode,
  and a double integrator whose modes lie three decades below its low-frequency lines is
  fitted over its whole band;
- ``none``: the plain absolute error, what the plain NRMSE measures.

Every candidate is scored on the same figure, its held-out NRMSE weighted by the held-out
lines' noise (:func:`~fts_tool.ident.quality.score_nrmse`; on the odd lines with the
structure fitted on the even ones, or on a validation record), and the one with the fewest
parameters within ``ORDER_TOLERANCE`` of the best is written; ties go to the noise-weighted
fit. The fits written are refitted on every line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .fts3 import Fts3Fit, fit_fts3
from .quality import noise_weights, score_nrmse
from .rational import RationalFit
from .select import (
    DELAY_MARGIN,
    ORDER_TOLERANCE,
    SCORE_FLOOR,
    FitLines,
    RationalOptions,
    fit_rational_model,
    n_parameters,
)

__all__ = ["Candidate", "WEIGHTINGS", "STRUCTURES", "fts3_candidate", "rational_candidate",
           "choose", "weights"]

WEIGHTINGS = ("auto", "noise", "none", "coherence", "variance")
STRUCTURES = ("auto", "fts3", "rational")


@dataclass
class Candidate:
    """One structure fitted with one weighting: the fit on every line, its held-out error
    and its parameter count."""

    structure: Literal["fts3", "rational"]
    weighting: Literal["none", "noise", "coherence", "variance"]
    fit: Fts3Fit | RationalFit
    holdout: float
    params: int
    notes: list[str] = field(default_factory=list)

    @property
    def label(self) -> str:
        """'fts3' or 'rational, N poles', with the delay when kept."""
        if isinstance(self.fit, RationalFit):
            s = f"rational, {self.fit.poles.size} poles / {self.fit.zeros.size} zeros"
        else:
            s = "fts3 (Eq. 8)"
        return s + (f" + delay {self.fit.delay_s * 1e6:.4g} us" if self.fit.delay_s > 0 else "")


def weights(h: NDArray[np.complex128], sigma: NDArray[np.float64] | None,
            plain: bool = False) -> NDArray[np.float64]:
    """The fit's weights: ones (``plain``) or :func:`~fts_tool.ident.quality.noise_weights`
    (with the lines' measured sigma, or estimated from them).

    Parameters
    ----------
    h : ndarray of complex, shape (n,)
        The measured FRF on the fitting lines (SI units).
    sigma : ndarray, shape (n,), or None
        Standard deviation of H per line, in H's units; None: estimated from the lines'
        fourth differences (:func:`~fts_tool.ident.quality.estimated_sigma`). Ignored when
        ``plain``.
    plain : bool, optional
        True for the unweighted fit (weighting ``"none"``).

    Returns
    -------
    ndarray, shape (n,)
        Ones when ``plain``; else 1/sigma with sigma floored at 1 % of the smoothed |H|,
        normalised to a largest weight of 1.
    """
    return np.ones(h.size) if plain else noise_weights(h, sigma)


def _split(d: FitLines, val: FitLines | None) -> tuple[FitLines, FitLines]:
    if val is not None:
        return d, val
    return d.take(slice(0, None, 2)), d.take(slice(1, None, 2))


def _score(d: FitLines, m: NDArray[np.complex128]) -> float:
    return score_nrmse(d.h, m, d.s)


def fts3_candidate(d: FitLines, weighting: Any, val: FitLines | None,
                   estimate_delay: bool, beat: float | None = None) -> Candidate:
    """Eq. 8 fitted on the fitting lines (with and without its delay when asked), scored on
    the held-out lines, refitted on every line.

    Parameters
    ----------
    d : FitLines
        Every line, weights 1/sigma (ones for the unweighted fit).
    weighting : str
        The weighting's name, for the record.
    val : FitLines, optional
        A validation record (default: the odd lines, fitted on the even ones).
    estimate_delay : bool
        Whether the delay is a parameter (then kept only if it lowers the held-out error
        by ``DELAY_MARGIN``).
    beat : float, optional
        The best held-out error of the other candidates: when Eq. 8 with its delay does not
        come within twice of it, it cannot be chosen, and the rest of its fits are skipped.

    Returns
    -------
    Candidate
        Its ``fit`` refitted on every line (the held-out fit when skipped).

    Raises
    ------
    InputError
        The band does not contain the resonance (fts3 cannot be fitted).
    """
    wl = d.w * np.abs(d.h)  # the log error's weights: |H|/sigma
    fit_set, vset = _split(d, val)
    wl_fit = fit_set.w * np.abs(fit_set.h)
    notes = []
    first = fit_fts3(fit_set.f, fit_set.h, wl_fit, estimate_delay=estimate_delay,
                     max_nfev=200)
    v_first = _score(vset, first.response(vset.f))
    if beat is not None and v_first > 2 * max(beat, SCORE_FLOOR):
        notes.append(f"fts3: held-out error {100 * v_first:.3g} %, more than twice the best "
                     "of the other structures: not refitted")
        return Candidate("fts3", weighting, first, v_first, 4 + int(estimate_delay), notes)
    held, keep = v_first, estimate_delay and first.delay_s > 0
    if estimate_delay:
        without = fit_fts3(fit_set.f, fit_set.h, wl_fit, estimate_delay=False, max_nfev=200)
        v0 = _score(vset, without.response(vset.f))
        keep = first.delay_s > 0 and v_first < (1 - DELAY_MARGIN) * v0
        notes.append(f"fts3: delay {first.delay_s * 1e6:.4g} us changes the held-out error "
                     f"from {100 * v0:.3g} % (without) to {100 * v_first:.3g} % (with): "
                     + ("kept" if keep else
                        f"not kept (needs a {100 * DELAY_MARGIN:g} % reduction)"))
        held = v_first if keep else v0
    fit = fit_fts3(d.f, d.h, wl, estimate_delay=keep)
    return Candidate("fts3", weighting, fit, held, 4 + int(keep), notes)


def rational_candidate(d: FitLines, weighting: Any, val: FitLines | None,
                       opts: RationalOptions) -> Candidate:
    """A rational model by :func:`~fts_tool.ident.select.fit_rational_model`.

    Parameters
    ----------
    d : FitLines
        Every line, weights 1/sigma (ones for the unweighted fit).
    weighting : str
        The weighting's name, for the record.
    val : FitLines, optional
        A validation record.
    opts : RationalOptions
        Order and delay settings.

    Returns
    -------
    Candidate
    """
    fit = fit_rational_model(d, opts, val)
    held = fit.validation_nrmse if fit.validation_nrmse is not None else float("inf")
    return Candidate("rational", weighting, fit, held,
                     n_parameters(fit.poles.size, fit.zeros.size, fit.delay_s > 0))


def choose(cands: list[Candidate]) -> Candidate:
    """The fewest parameters within ``ORDER_TOLERANCE`` of the best held-out error; ties go
    to the noise-weighted fit, then the lower error.

    The best error is floored at ``SCORE_FLOOR``, so candidates all below it compete on
    their parameter count only. "Noise-weighted" here is any weighting other than ``"none"``.

    Parameters
    ----------
    cands : list of Candidate
        The fitted candidates (structure x weighting), with their held-out errors (``holdout``,
        a fraction) and parameter counts.

    Returns
    -------
    Candidate
        The chosen one (the same object, not a copy).

    Raises
    ------
    InputError
        No candidate could be fitted (``cands`` is empty).
    """
    if not cands:
        raise InputError("no model structure could be fitted to the data", where="${data}")
    from .select import SCORE_FLOOR

    best = max(min(c.holdout for c in cands), SCORE_FLOOR)
    ok = [c for c in cands if c.holdout <= (1 + ORDER_TOLERANCE) * best]
    return min(ok, key=lambda c: (c.params, c.weighting == "none", c.holdout))
