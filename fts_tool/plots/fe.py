"""2D FE figures: the mesh and the first mode shape."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .bode import save_figure


def save_fe_plots(fe: Any, directory: str | Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.tri import Triangulation

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    p, t = fe.mesh
    tri = Triangulation(p[0] * 1e3, p[1] * 1e3, t.T)
    fig, ax = plt.subplots(figsize=(8, 6))
    ax.triplot(tri, lw=0.15, color="k")
    ax.set_aspect("equal")
    ax.set_title(f"FE mesh: {fe.nodes} nodes, {fe.triangles} P2 triangles ({fe.plane})",
                 fontsize=10)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    mesh_path = out / "fe_mesh.png"
    save_figure(fig, mesh_path)
    u = fe.mode_shape
    scale = 0.08 * float(np.ptp(p)) / max(float(np.max(np.abs(u))), 1e-30)
    tri2 = Triangulation((p[0] + scale * u[0]) * 1e3, (p[1] + scale * u[1]) * 1e3, t.T)
    fig, ax = plt.subplots(figsize=(8, 6))
    mag = np.hypot(u[0], u[1])
    ax.tripcolor(tri2, mag / mag.max(), shading="gouraud", cmap="viridis")
    ax.set_aspect("equal")
    ax.set_title(f"FE mode 1: {fe.f1_hz:.0f} Hz (mode 2: {fe.f2_hz:.0f} Hz)", fontsize=10)
    ax.set_xlabel("x (mm)")
    mode_path = out / "fe_mode1.png"
    save_figure(fig, mode_path)
    return [mesh_path, mode_path]
