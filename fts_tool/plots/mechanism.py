"""Mechanism figures: DE convergence (FTS paper Fig. 1c) and deformed / mode shapes."""

from __future__ import annotations

from typing import Any

import numpy as np

from .bode import save_figure


def save_convergence(history: list[float], path: Any) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(np.arange(1, len(history) + 1), history, color="C0")
    ax.set_xlabel("generation")
    ax.set_ylabel("best objective O (Eq. 3, normalised)")
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    save_figure(fig, path)


def save_mode_shape(mech: Any, perf: dict[str, Any], path: Any, *, mode: int = 0) -> None:
    """Undeformed outline, static deflection under the PEA, and mode ``mode`` (scaled)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xy = perf["coordinates"]
    shapes = perf["mode_shapes"][0, :, mode]
    static = perf["static_shape"][0]
    span = max(float(np.ptp([v[0][0] for v in xy.values()])),
               float(np.ptp([v[1][0] for v in xy.values()])))
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.6))
    for ax, u, title in ((axes[0], static, "static, full stroke"),
                         (axes[1], shapes, f"mode {mode + 1}: {perf['f1_hz'][0]:.0f} Hz"
                          if mode == 0 else f"mode {mode + 1}")):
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
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x (mm)")
        ax.grid(True, lw=0.3)
    axes[0].set_ylabel("y (mm)")
    fig.tight_layout()
    save_figure(fig, path)
