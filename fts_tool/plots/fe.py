"""2D FE figures: the mesh and the first mode shape."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..mechanism.fe import FeResult
from . import new_figure, prepare_matplotlib

__all__ = ["fe_figures"]


def fe_figures(fe: FeResult) -> dict[str, Any]:
    """``{"fe_mesh": Figure, "fe_mode1": Figure}`` of a check run with ``keep_mesh``.

    Parameters
    ----------
    fe : FeResult
        A 2D FE run made with ``keep_mesh=True`` (its ``mesh`` (points (2, N) in m, triangles
        (3, M)) and ``mode_shape`` (2, N) are set).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        ``"fe_mesh"``: the triangulation in mm, titled with its vertex count, its P2 node
        count (vertices and mid-side nodes: one per edge) and its triangle count;
        ``"fe_mode1"``: the mesh deformed by the first mode shape (scaled to 8 % of the mesh's
        extent), coloured by the normalised displacement magnitude.
    """
    prepare_matplotlib()
    from matplotlib.tri import Triangulation

    assert fe.mesh is not None and fe.mode_shape is not None
    p, t = fe.mesh
    tri = Triangulation(p[0] * 1e3, p[1] * 1e3, t.T)
    mesh_fig = new_figure(figsize=(8, 6))
    ax = mesh_fig.subplots()
    ax.triplot(tri, lw=0.15, color="k")
    ax.set_aspect("equal")
    # fe.nodes counts the vertices; a P2 mesh also has a mid-side node on every edge
    edges = np.unique(np.sort(np.hstack([t[[0, 1]], t[[1, 2]], t[[2, 0]]]), axis=0), axis=1)
    ax.set_title(f"FE mesh: {fe.nodes} vertices, {fe.nodes + edges.shape[1]} P2 nodes, "
                 f"{fe.triangles} P2 triangles ({fe.plane})", fontsize=10)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    u = fe.mode_shape
    scale = 0.08 * float(np.ptp(p)) / max(float(np.max(np.abs(u))), 1e-30)
    tri2 = Triangulation((p[0] + scale * u[0]) * 1e3, (p[1] + scale * u[1]) * 1e3, t.T)
    mode_fig = new_figure(figsize=(8, 6))
    ax = mode_fig.subplots()
    mag = np.hypot(u[0], u[1])
    ax.tripcolor(tri2, mag / mag.max(), shading="gouraud", cmap="viridis")
    ax.set_aspect("equal")
    ax.set_title(f"FE mode 1: {fe.f1_hz:.0f} Hz (mode 2: {fe.f2_hz:.0f} Hz)", fontsize=10)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    return {"fe_mesh": mesh_fig, "fe_mode1": mode_fig}
