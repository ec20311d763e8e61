"""Meshing of a mechanism's 2D body (gmsh, OCC kernel) for the FE check.

Geometry: every element of the mechanism becomes a planar region around its axis, and
gmsh's OCC kernel fuses them:
- a notch hinge is a block 2R long and 2R + t wide with its two circular notches (radius R,
  centres R + t/2 off the axis) cut out;
- a beam is a strip of its thickness;
- a "rigid" link is a steel rectangle of its height, so here it is *not* rigid.
The mesh is refined in the hinges, across thin leaves and in the load discs.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError

__all__ = ["gmsh_session", "mesh_to_arrays", "element_width", "physical_layout",
           "mesh_mechanism", "MechanismMesh", "GMSH_LOCK"]

# gmsh keeps one global model per process, so threads (a Dask worker's) must take turns
GMSH_LOCK = threading.Lock()


def gmsh_session() -> Any:
    """A fresh gmsh session with one empty model.

    A session still open is finalized first, so that no option (mesh sizes) of an earlier
    model carries over; terminal output is off and the model is named ``"fts"``.

    Returns
    -------
    module
        The initialized ``gmsh`` module.
    """
    import gmsh

    # a fresh session per mesh: gmsh options (mesh sizes) persist across models otherwise
    if gmsh.isInitialized():
        gmsh.finalize()
    gmsh.initialize(interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("fts")
    return gmsh


def mesh_to_arrays(gmsh: Any) -> tuple[NDArray, NDArray]:
    """Mesh the current model; points (2, n) and triangles (3, m) of the used nodes.

    Generates the 2D mesh, reads its first-order triangles, finalizes the gmsh session and
    drops the nodes that no triangle uses (renumbering the rest).

    Parameters
    ----------
    gmsh : module
        The ``gmsh`` module with the current model's geometry (from :func:`gmsh_session`).

    Returns
    -------
    tuple of (numpy.ndarray, numpy.ndarray)
        Vertex coordinates (m), float shape (2, n), and the triangles' vertex indices into
        them, int64 shape (3, m).
    """
    gmsh.model.mesh.generate(2)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    p = coords.reshape(-1, 3)[:, :2].T
    _, etags, enodes = gmsh.model.mesh.getElements(2)
    tri = np.concatenate([np.asarray(n).reshape(-1, 3) for n in enodes]).T
    lookup = np.zeros(int(tags.max()) + 1, dtype=np.int64)
    lookup[tags.astype(np.int64)] = np.arange(tags.size)
    t = lookup[tri.astype(np.int64)]
    gmsh.finalize()
    # keep only the nodes used by triangles
    used = np.unique(t)
    remap = -np.ones(p.shape[1], dtype=np.int64)
    remap[used] = np.arange(used.size)
    return np.ascontiguousarray(p[:, used]), np.ascontiguousarray(remap[t])


def element_width(e: Any, p: dict[str, Any]) -> float:
    """Width of an element's body: 2R + t (hinge), thickness (beam), height (link).

    Parameters
    ----------
    e : Element
        A mechanism element (:class:`~fts_tool.mechanism.model.Element`).
    p : dict of str to Any
        The resolved parameter values of one design (scalars, SI).

    Returns
    -------
    float
        The body's width across its axis (m).
    """
    if e.kind == "hinge":
        return 2 * float(e.sizes["radius"](p)) + float(e.sizes["thickness"](p))
    return float(e.sizes["thickness" if e.kind == "beam" else "height"](p))


def physical_layout(mech: Any, p: dict[str, Any]) -> tuple[dict[int, NDArray], dict[Any, Any]]:
    """FE positions of the nodes and the segment of every element.

    The matrix model joins elements at points; a 2D body needs finite joints. Where a flexure
    meets a thick element (link or bar) at an angle, it starts at that element's surface, and
    the whole branch beyond moves outward by the half-thickness, so every flexure keeps its
    matrix-model length. The mechanism is a tree rooted at the output body (ground nodes are
    separate nodes), so the offsets propagate from the root outward.

    Parameters
    ----------
    mech : Mechanism
        The mechanism (:class:`~fts_tool.mechanism.model.Mechanism`).
    p : dict of str to Any
        The resolved parameter values of one design (scalars, SI).

    Returns
    -------
    tuple of (dict, dict)
        The shifted position (m, shape (2,)) of every node id, and for every element (keyed by
        ``id(element)``) its end points ``(at i, at j)`` as two arrays of shape (2,).
    """
    xy = {n: np.array([float(x(p)), float(y(p))]) for n, (x, y) in mech.nodes.items()}
    adj: dict[int, list[Any]] = {n: [] for n in xy}
    for e in mech.elements:
        adj[e.i].append(e)
        adj[e.j].append(e)

    def direction(e: Any, frm: int) -> NDArray:
        to = e.j if frm == e.i else e.i
        d = xy[to] - xy[frm]
        return d / np.linalg.norm(d)

    root = mech.output_node
    offset = {root: np.zeros(2)}
    seg: dict[Any, Any] = {}
    stack, seen = [root], {root}
    while stack:
        n = stack.pop()
        for e in adj[n]:
            c = e.j if n == e.i else e.i
            if c in seen:
                continue
            d = direction(e, n)
            # half-thickness of the thick elements at n that e meets at an angle
            shift = 0.0
            for f in adj[n]:
                if f is e or f.kind == "hinge":
                    continue
                if abs(float(np.dot(direction(f, n), d))) < 0.99:
                    shift = max(shift, element_width(f, p) / 2)
            if e.kind == "rigid":
                shift = 0.0
            start = xy[n] + offset[n] + shift * d
            offset[c] = offset[n] + shift * d
            seg[id(e)] = (start, xy[c] + offset[c]) if n == e.i else (xy[c] + offset[c], start)
            seen.add(c)
            stack.append(c)
    pos = {n: xy[n] + offset[n] for n in xy}
    return pos, seg


def _rect(occ: Any, c: NDArray, axis: NDArray, length: float, width: float) -> int:
    tag = occ.addRectangle(-length / 2, -width / 2, 0, length, width)
    ang = math.atan2(axis[1], axis[0])
    occ.rotate([(2, tag)], 0, 0, 0, 0, 0, 1, ang)
    occ.translate([(2, tag)], c[0], c[1], 0)
    return tag


def _hinge(occ: Any, c: NDArray, axis: NDArray, R: float, t: float) -> tuple[int, list[int]]:
    block = _rect(occ, c, axis, 2 * R, 2 * R + t)
    n = np.array([-axis[1], axis[0]])
    disks = [occ.addDisk(*(c + s * (R + t / 2) * n), 0, R, R) for s in (1, -1)]
    return block, disks


class MechanismMesh:
    """Triangle mesh of a mechanism's body with the layout the loads and clamps refer to."""

    def __init__(self, points: NDArray, triangles: NDArray, xy: dict[int, NDArray],
                 seg: dict[Any, Any], load_radius: float):
        self.points = points
        self.triangles = triangles
        self.xy = xy
        self.seg = seg
        self.load_radius = load_radius


def _base_cover(mech: Any, p: dict[str, Any], seg: dict[Any, Any], e: Any, n: int,
                axis: NDArray) -> float:
    """How far a link extends beyond its end node ``n``: half the width of the widest other
    element meeting it there at an angle (so the link covers that flexure's base). A flexure
    continuing along the link's axis starts at the link's end and is not covered: extending
    into it would fill its notches and leave a re-entrant corner in its throat."""
    out = 0.0
    for f in mech.elements:
        if f is e or n not in (f.i, f.j):
            continue
        a, b = seg[id(f)]
        d = (b - a) / np.linalg.norm(b - a)
        if abs(float(np.dot(d, axis))) < 0.99:
            out = max(out, element_width(f, p) / 2)
    return out


def _add_pieces(occ: Any, mech: Any, p: dict[str, Any], seg: dict[Any, Any]
                ) -> list[tuple[NDArray, float]]:
    """Every element as an OCC surface, fused into one body; returns the hinge centres."""
    pieces: list[tuple[int, int]] = []
    hinge_centres = []
    for e in mech.elements:
        a, b = seg[id(e)]
        L = float(np.linalg.norm(b - a))
        axis = (b - a) / L
        c = (a + b) / 2
        if e.kind == "hinge":
            R, t = float(e.sizes["radius"](p)), float(e.sizes["thickness"](p))
            blk, dks = _hinge(occ, c, axis, R, t)
            cut, _ = occ.cut([(2, blk)], [(2, d) for d in dks])  # its own notches only
            pieces += cut
            hinge_centres.append((c, R))
            continue
        if e.kind == "rigid":  # a link covers the bases of the flexures it meets at an angle
            ext_a, ext_b = (_base_cover(mech, p, seg, e, n, axis) for n in (e.i, e.j))
            c = c + (ext_b - ext_a) / 2 * axis
            L = L + ext_a + ext_b
        pieces.append((2, _rect(occ, c, axis, L, element_width(e, p))))
    occ.fuse(pieces[:1], pieces[1:])
    occ.synchronize()
    return hinge_centres


def _ball(fm: Any, centre: NDArray, radius: float, v_in: float, v_out: float) -> int:
    f_id = fm.add("Ball")
    for key, val in (("XCenter", centre[0]), ("YCenter", centre[1]), ("Radius", radius),
                     ("VIn", v_in), ("VOut", v_out)):
        fm.setNumber(f_id, key, val)
    return int(f_id)


def _size_fields(gmsh: Any, mech: Any, p: dict[str, Any], xy: dict[int, NDArray],
                 seg: dict[Any, Any], hinge_centres: list[tuple[NDArray, float]], hs: float,
                 gs: float, rad: float) -> None:
    """Small elements in the hinges, three across every thin leaf, fine load discs."""
    fm = gmsh.model.mesh.field
    fields = [_ball(fm, c, 1.5 * R, hs, gs) for c, R in hinge_centres]
    for e in mech.elements:  # thin beams (leaves): at least three P2 elements across
        t_b = element_width(e, p)
        if e.kind != "beam" or t_b >= gs * 3:
            continue
        a, bb = seg[id(e)]
        f_id = fm.add("Box")
        for key, val in (("VIn", t_b / 3), ("VOut", gs), ("XMin", min(a[0], bb[0]) - t_b),
                         ("XMax", max(a[0], bb[0]) + t_b), ("YMin", min(a[1], bb[1]) - t_b),
                         ("YMax", max(a[1], bb[1]) + t_b)):
            fm.setNumber(f_id, key, val)
        fields.append(f_id)
    for node in (mech.input_node, mech.output_node):  # resolve the load discs
        fields.append(_ball(fm, xy[node], 1.3 * rad, min(rad / 6, gs), gs))
    mn = fm.add("Min")
    fm.setNumbers(mn, "FieldsList", fields)
    fm.setAsBackgroundMesh(mn)
    for opt, val in (("Mesh.MeshSizeExtendFromBoundary", 0), ("Mesh.MeshSizeFromPoints", 0),
                     ("Mesh.MeshSizeFromCurvature", 0), ("Mesh.Algorithm", 6)):
        gmsh.option.setNumber(opt, val)


def mesh_mechanism(mech: Any, p: dict[str, Any], *, hinge_size: float | None = None,
                   global_size: float | None = None, node_radius: float | None = None
                   ) -> MechanismMesh:
    """Mesh the design ``p`` of ``mech`` (sizes default to t_min/5 in hinges, 4 t_min
    elsewhere; load discs of 1.5 mm).

    t_min is the smallest hinge thickness of the design. The body is the fusion of every
    element's region (see the module docstring); leaves thinner than three global elements
    get at least three elements across, and the discs around the input and output nodes are
    meshed finer (radius/6 or the global size, whichever is smaller).

    Parameters
    ----------
    mech : Mechanism
        The mechanism (:class:`~fts_tool.mechanism.model.Mechanism`); it must have a hinge
        unless both sizes are given.
    p : dict of str to Any
        The resolved parameter values of one design (scalars, SI).
    hinge_size : float or None, optional
        Element size in the hinges (m); ``None``: t_min / 5.
    global_size : float or None, optional
        Element size elsewhere (m); ``None``: 4 t_min.
    node_radius : float or None, optional
        Radius (m) of the discs around the input and output nodes over which loads are spread
        and displacements averaged; ``None``: 1.5e-3 m.

    Returns
    -------
    MechanismMesh
        The vertices (2, n) and triangles (3, m), the node positions and element segments of
        :func:`physical_layout`, and the load-disc radius.

    Raises
    ------
    InputError
        The mechanism has no notch hinge and `hinge_size` or `global_size` is not given.
    """
    xy, seg = physical_layout(mech, p)
    if not (hinge_size and global_size):
        # the default sizes follow the thinnest hinge; without one they must be given
        hinges = [float(e.sizes["thickness"](p)) for e in mech.elements if e.kind == "hinge"]
        if not hinges:
            raise InputError("the default mesh sizes follow the thinnest notch hinge: expected "
                             "a hinge, found none", where=f"{mech.name}: elements",
                             hint="give hinge_size and global_size (m)")
        t_min = min(hinges)
    hs = hinge_size or t_min / 5
    gs = global_size or 4 * t_min
    rad = node_radius or 1.5e-3  # a fixed physical region: the same "node" on every mesh
    with GMSH_LOCK:  # one gmsh per process: a Dask worker's threads mesh one at a time
        gmsh = gmsh_session()
        centres = _add_pieces(gmsh.model.occ, mech, p, seg)
        _size_fields(gmsh, mech, p, xy, seg, centres, hs, gs, rad)
        pts, tri = mesh_to_arrays(gmsh)
    return MechanismMesh(pts, tri, xy, seg, rad)
