"""The Nyquist-frequency edge of a sampled loop's margins.

A discrete loop with real coefficients is real at z = e^{j pi} (omega = pi/T): when
L(e^{j pi}) < 0 the Nyquist curve meets the negative real axis exactly at the Nyquist
frequency. Grids of a sampled loop stop just below pi/T (the response repeats beyond it), so
that phase crossing, and the gain margin 1/|L(e^{j pi})| it gives, is missed unless added.
A Tustin-discretised derivative has its largest gain there, which makes it the crossing
that decides the gain margin of many sampled PID loops.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .margins import Margins

__all__ = ["with_nyquist_crossing"]


def with_nyquist_crossing(margins: Margins, loop_at_nyquist: complex, nyquist_rad_s: float,
                          *, rtol: float = 1e-6) -> Margins:
    """``margins`` with the phase crossing at the Nyquist frequency when L(e^{j pi}) < 0,
    and the point's |1 + L| in the stability margin and sensitivity peaks.

    The reported gain margin is re-chosen among all crossings (the one nearest 0 dB, as
    :func:`fts_tool.lti.loop_margins` chooses it). A crossing already found within ``rtol``
    of ``nyquist_rad_s`` is not added twice.

    The edge point always enters the stability margin min |1 + L| (and so the peak
    sensitivity 1/min |1 + L|) and the peak complementary sensitivity |L|/|1 + L| when it is
    worse than the grid's; it is added as a phase crossing only when L(e^{j pi}) is finite,
    non-zero, negative real (imaginary part within 1e-6 of its magnitude).

    Parameters
    ----------
    margins : Margins
        The margins found on a grid that stops below the Nyquist frequency
        (:func:`fts_tool.lti.loop_margins`).
    loop_at_nyquist : complex
        The sampled loop's value L(e^{j pi}) at the Nyquist frequency (real for real
        coefficients up to rounding). A non-finite value leaves ``margins`` unchanged.
    nyquist_rad_s : float
        The Nyquist frequency pi/T, rad/s.
    rtol : float
        Relative tolerance on ``nyquist_rad_s`` within which an existing phase crossover is
        taken to be this one.

    Returns
    -------
    Margins
        A copy of ``margins`` with the edge point's ``stability_margin``,
        ``peak_sensitivity`` and ``peak_complementary`` where they are worse, and, for a
        negative real L(e^{j pi}), the gain margin 1/|L(e^{j pi})| appended to
        ``gain_margins`` (its frequency to ``phase_crossovers_rad_s``) and ``gain_margin``,
        ``gm_frequency_rad_s`` re-chosen as the crossing with |log gm| smallest.
    """
    val = complex(loop_at_nyquist)
    mag = abs(val)
    if not np.isfinite(mag):
        return margins
    # the edge point belongs to the sensitivity peaks too (|1 + L| is smallest there when a
    # derivative's gain peaks at the Nyquist frequency)
    one_plus = abs(1.0 + val)
    if one_plus < margins.stability_margin:
        margins = dataclasses.replace(
            margins, stability_margin=one_plus,
            peak_sensitivity=1.0 / one_plus if one_plus > 0 else np.inf)
    if mag / max(one_plus, 1e-300) > margins.peak_complementary:
        margins = dataclasses.replace(margins, peak_complementary=mag / max(one_plus, 1e-300))
    if not (mag > 0 and val.real < 0 and abs(val.imag) <= 1e-6 * mag):
        return margins
    wp = margins.phase_crossovers_rad_s
    if wp.size and np.any(np.abs(wp - nyquist_rad_s) <= rtol * nyquist_rad_s):
        return margins
    gms = np.append(margins.gain_margins, 1.0 / mag)
    wps = np.append(wp, nyquist_rad_s)
    j = int(np.argmin(np.abs(np.log(gms))))
    return dataclasses.replace(margins, gain_margin=float(gms[j]),
                               gm_frequency_rad_s=float(wps[j]), gain_margins=gms,
                               phase_crossovers_rad_s=wps)
