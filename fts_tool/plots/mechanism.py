"""Mechanism figures: DE convergence (FTS paper Fig. 1c) and deformed / mode shapes."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..mechanism.run import OptimizeRun
from . import new_figure

__all__ = ["convergence", "mode_shape"]


def convergence(history: list[float]) -> Any:
    """Best objective per generation.

    Parameters
    ----------
    history : list of float
        The best (normalised) objective O of Eq. 3 after each generation of the differential
        evolution (:attr:`fts_tool.mechanism.run.OptimizeRun.history`).

    Returns
    -------
    matplotlib.figure.Figure
        The objective against the generation number (from 1).
    """
    fig = new_figure(figsize=(6, 3.6))
    ax = fig.subplots()
    ax.plot(np.arange(1, len(history) + 1), history, color="C0")
    ax.set_xlabel("generation")
    ax.set_ylabel("best objective O (Eq. 3, normalised)")
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    return fig


def mode_shape(run: OptimizeRun, *, mode: int = 0) -> Any:
    """Undeformed outline, static deflection under the PEA, and mode ``mode`` (scaled).

    Two panels, in mm: the static deflection at full stroke and the mode shape, each drawn
    over the undeformed elements (grey) with hinges red, beams blue and rigid links black,
    scaled to 12 % of the mechanism's extent; grounded nodes are squares.

    Parameters
    ----------
    run : OptimizeRun
        An optimisation result whose performance has the shapes and node coordinates (first
        design of the batch).
    mode : int
        Index of the mode, 0 for the first; the title gives the frequency (Hz) only for mode 0.

    Returns
    -------
    matplotlib.figure.Figure
        The two panels side by side.
    """
    mech, perf = run.mechanism, run.performance
    assert perf.coordinates is not None and perf.mode_shapes is not None
    assert perf.static_shape is not None
    xy = perf.coordinates
    shapes = perf.mode_shapes[0, :, mode]
    static = perf.static_shape[0]
    span = max(float(np.ptp([v[0][0] for v in xy.values()])),
               float(np.ptp([v[1][0] for v in xy.values()])))
    fig = new_figure(figsize=(9, 4.6))
    axes = fig.subplots(1, 2)
    title = f"mode {mode + 1}: {perf.first('f1_hz'):.0f} Hz" if mode == 0 else f"mode {mode + 1}"
    for ax, u, name in ((axes[0], static, "static, full stroke"), (axes[1], shapes, title)):
        scale = 0.12 * span / max(np.max(np.abs(u[0::3])), np.max(np.abs(u[1::3])), 1e-30)
        for e in mech.elements:
            (xi, yi), (xj, yj) = (xy[e.i][0][0], xy[e.i][1][0]), (xy[e.j][0][0], xy[e.j][1][0])
            style = {"hinge": "C3", "beam": "C0", "rigid": "k"}[e.kind]
            ax.plot([xi * 1e3, xj * 1e3], [yi * 1e3, yj * 1e3], color="0.8", lw=2)
            di, dj = mech.dof(e.i, 0), mech.dof(e.j, 0)
            ax.plot([(xi + scale * u[di]) * 1e3, (xj + scale * u[dj]) * 1e3],
                    [(yi + scale * u[di + 1]) * 1e3, (yj + scale * u[dj + 1]) * 1e3],
                    color=style, lw=2)
        for n in mech.ground:
            ax.plot(xy[n][0][0] * 1e3, xy[n][1][0] * 1e3, "ks", ms=4)
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("x (mm)")
        ax.grid(True, lw=0.3)
    axes[0].set_ylabel("y (mm)")
    fig.tight_layout()
    return fig
