"""Nyquist figure of the LP-PID design with the constraint lines l1 and l2 (FTS paper Fig. 4)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..tuning.pid import PidDesign
from . import new_figure

__all__ = ["pid_nyquist"]


def pid_nyquist(design: PidDesign) -> Any:
    """The Nyquist curve of L with the unit circle, l1, l2 and -1/g_m.

    L is drawn in two colours, up to and above the crossover spec; l1 passes through -1/g_m
    (marked with a red dot on the real axis) and the unit-circle point at -180 deg + phi_m,
    l2 is the tangent to the unit circle at its tangent point; the view is fixed to
    Re in [-2.5, 1.5], Im in [-3, 1].

    Parameters
    ----------
    design : PidDesign
        A result of :func:`fts_tool.tuning.tune_pid`: its loop on the design grid, its
        constraint lines, crossover spec and margins.

    Returns
    -------
    matplotlib.figure.Figure
        The Nyquist plane with the title giving GM (absolute and dB), PM (deg) and the lowest
        gain crossover (Hz).
    """
    L = design.loop()
    low = design.omega <= design.crossover_rad_s
    lines = design.lines
    fig = new_figure(figsize=(6.4, 6.0))
    ax = fig.subplots()
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8, label="unit circle")
    ax.plot(L[low].real, L[low].imag, color="C0", lw=1.4, label="L(jω), ω ≤ ω_c")
    ax.plot(L[~low].real, L[~low].imag, color="C1", lw=1.4, label="L(jω), ω > ω_c")
    # l1 through -1/g_m and the unit-circle point at -180 deg + phi_m
    a, b = lines.l1_point, lines.l1_through
    d = (b - a) / abs(b - a)
    seg = np.array([a - 3 * d, a + 3 * d])
    ax.plot(seg.real, seg.imag, "r--", lw=1, label="l1 (gain/phase margin)")
    tp = lines.l2_tangent
    seg2 = np.array([tp - 3j * tp, tp + 3j * tp])
    ax.plot(seg2.real, seg2.imag, "g--", lw=1, label="l2 (crossover)")
    ax.plot([-1], [0], "kx")
    ax.plot([a.real], [0], "r.")
    ax.set_xlim(-2.5, 1.5)
    ax.set_ylim(-3.0, 1.0)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3)
    ax.set_xlabel("Re L(jω)")
    ax.set_ylabel("Im L(jω)")
    m = design.margins
    ax.set_title(f"LP-PID: GM {m.gain_margin:.2f} ({m.gain_margin_db:.1f} dB), "
                 f"PM {m.phase_margin_deg:.1f}°, f_c {m.crossover_hz:.0f} Hz", fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig
