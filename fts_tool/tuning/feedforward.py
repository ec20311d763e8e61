"""Dynamics-inversion feedforward of the FTS paper (Eq. 14): F_c = Q_c / P_m."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..artefacts import FeedforwardDesign
from ..lti import Tf, butterworth
from .dob import q_over

__all__ = ["FeedforwardParts", "design_feedforward"]


@dataclass(frozen=True)
class FeedforwardParts:
    """Q_c and F_c as transfer functions, with the artefact record."""

    qc: Tf
    f: Tf
    record: FeedforwardDesign


def design_feedforward(pm: Tf, cutoff_hz: float) -> FeedforwardParts:
    """Q_c a Butterworth of order = relative degree of P_m (at least 1), so F_c is proper.

    Parameters
    ----------
    pm : Tf
        The nominal plant P_m(s) that F_c inverts (minimum phase for a stable F_c; not
        checked here).
    cutoff_hz : float
        Q_c's -3 dB frequency, Hz.

    Returns
    -------
    FeedforwardParts
        Q_c(s) (unit DC gain), F_c = Q_c/P_m in product form (:func:`fts_tool.tuning.dob.q_over`;
        reference units to plant input units, e.g. V/m), and the artefact record with F_c's
        expanded num/den.
    """
    order = max(pm.relative_degree, 1)
    qc = butterworth(order, 2 * np.pi * cutoff_hz)
    f = q_over(qc, pm)  # Q_c/P_m in product form
    return FeedforwardParts(qc, f, FeedforwardDesign(cutoff_hz=cutoff_hz, order=order,
                                                     num=f.num.tolist(), den=f.den.tolist()))
