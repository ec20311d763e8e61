"""Bode figure of a loop transfer function with its margins marked (frequency in Hz)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..lti import Margins
from . import new_figure

__all__ = ["loop_bode"]


def loop_bode(omega: NDArray[np.float64], L: NDArray[np.complex128], margins: Margins,
              title: str = "loop") -> Any:
    """|L| (dB) and phase (deg) over frequency (Hz), crossovers marked.

    The phase is unwrapped; dashed vertical lines mark the gain crossover of the reported
    phase margin (C1) and the phase crossover of the reported gain margin (C3) when finite;
    the title gives GM (dB, ``inf`` without a phase crossing), PM (deg) and the lowest gain
    crossover (Hz).

    Parameters
    ----------
    omega : (n,) ndarray of float
        The grid, rad/s (shown in Hz).
    L : (n,) ndarray of complex
        The loop on ``omega``.
    margins : Margins
        The loop's margins (:func:`fts_tool.lti.loop_margins`).
    title : str
        Start of the figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes sharing a log frequency axis: magnitude (dB, 0 dB line) and phase (deg,
        -180 deg line).
    """
    f = omega / (2 * np.pi)
    fig = new_figure(figsize=(7, 6))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    a1.semilogx(f, 20 * np.log10(np.abs(L)), color="C0")
    a1.axhline(0, color="0.5", lw=0.8)
    a1.set_ylabel("|L| (dB)")
    a2.semilogx(f, np.degrees(np.unwrap(np.angle(L))), color="C0")
    a2.axhline(-180, color="0.5", lw=0.8)
    a2.set_ylabel("phase (deg)")
    a2.set_xlabel("frequency (Hz)")
    for x, colour in ((margins.pm_frequency_hz, "C1"), (margins.gm_frequency_hz, "C3")):
        if np.isfinite(x):
            for ax in (a1, a2):
                ax.axvline(x, color=colour, lw=0.8, ls="--")
    gm = "inf" if not np.isfinite(margins.gain_margin) else f"{margins.gain_margin_db:.1f} dB"
    a1.set_title(f"{title}: GM {gm}, PM {margins.phase_margin_deg:.1f}°, "
                 f"f_c {margins.crossover_hz:.0f} Hz", fontsize=10)
    for ax in (a1, a2):
        ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    return fig
