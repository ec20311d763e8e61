"""Independent 2D finite-element check of the matrix model (issue #7).

Optional: needs ``pip install 'fts-tool[fe]'`` (gmsh to mesh, scikit-fem for P2 elasticity).

Geometry: every element of the mechanism becomes a planar region around its axis, and
gmsh's OCC kernel fuses them:
- a notch hinge is a block 2R long and 2R + t wide with its two circular notches (radius R,
  centres R + t/2 off the axis) cut out;
- a beam is a strip of its thickness;
- a "rigid" link is a steel rectangle of its height, so here it is *not* rigid.
The mesh is refined in the hinges. Quadratic (P2) displacement triangles are used, in plane
stress or plane strain, per unit out-of-plane width; stiffnesses are scaled by b.

Boundary conditions and loads mirror the matrix model. A grounded node clamps the end face of
its element. The input and output loads are area densities over a disc of ``node_radius``
(1.5 mm, the same on every mesh) around the input / output node: a unit x-force plus, at the
input, the PEA's moment arm as a linear density (an RBE3-like coupling). Their displacement
is the area mean over the same disc. Natural frequencies come from the generalised
eigenproblem with the consistent mass (``eigsh``, shift-invert).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["fe_available", "require_fe", "FeResult", "mechanism_fe", "hinge_stiffness_fe",
           "cantilever_fe", "check_fe"]

INSTALL_HINT = "pip install 'fts-tool[fe]'  (scikit-fem and gmsh wheels)"


def fe_available() -> bool:
    try:
        import gmsh  # noqa: F401
        import skfem  # noqa: F401
    except ImportError:
        return False
    return True


def require_fe() -> None:
    if not fe_available():
        raise InputError("the 2D finite-element check needs the optional extra 'fe'",
                         where="--check-fe", hint=INSTALL_HINT)


# --- meshing -------------------------------------------------------------------------------------

def _gmsh_session() -> Any:
    import gmsh

    # a fresh session per mesh: gmsh options (mesh sizes) persist across models otherwise
    if gmsh.isInitialized():
        gmsh.finalize()
    gmsh.initialize(interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("fts")
    return gmsh


def _mesh_to_arrays(gmsh: Any) -> tuple[NDArray, NDArray]:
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


def _width(e: Any, p: dict[str, Any]) -> float:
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
                    shift = max(shift, _width(f, p) / 2)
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


# --- FE solve ------------------------------------------------------------------------------------

@dataclass
class FeResult:
    k_in_n_per_m: float
    k_out_n_per_m: float
    amplification: float
    f1_hz: float
    f2_hz: float
    max_von_mises_pa: float
    max_von_mises_at: str
    nodes: int
    triangles: int
    plane: str
    seconds: float
    mesh: tuple[NDArray, NDArray] | None = field(default=None, repr=False)
    mode_shape: NDArray | None = field(default=None, repr=False)


def _materials(E: float, nu: float, plane: str) -> tuple[float, float]:
    from skfem.models.elasticity import lame_parameters

    lam, mu = lame_parameters(E, nu)
    if plane == "stress":
        lam = 2 * lam * mu / (lam + 2 * mu)
    elif plane != "strain":
        raise InputError(f"unknown plane model {plane!r}; expected stress or strain",
                         where="--fe-plane")
    return lam, mu


def _elastic(gmsh: Any, E: float, nu: float, plane: str) -> tuple[Any, Any]:
    """Mesh the current gmsh model; P2 vector basis and its elasticity stiffness."""
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri
    from skfem.models.elasticity import linear_elasticity

    pts, tri = _mesh_to_arrays(gmsh)
    basis = Basis(MeshTri(pts, tri), ElementVector(ElementTriP2()))
    lam, mu = _materials(E, nu, plane)
    return basis, linear_elasticity(lam, mu).assemble(basis)


def _solve_static(K: Any, f: NDArray, fixed: NDArray) -> NDArray:
    from skfem import condense, solve

    return solve(*condense(K, f, D=fixed))


def mechanism_fe(mech: Any, values: dict[str, float], *, plane: str = "stress",
                 hinge_size: float | None = None, global_size: float | None = None,
                 node_radius: float | None = None, keep_mesh: bool = False) -> FeResult:
    """2D FE of a mechanism design (see the module docstring)."""
    require_fe()
    from scipy.sparse.linalg import eigsh
    from skfem import Basis, BilinearForm, ElementTriP2, ElementVector, MeshTri
    from skfem.helpers import dot
    from skfem.models.elasticity import linear_elasticity

    t0 = time.perf_counter()
    p = mech.resolve(values)
    E, nu, rho = mech.material["E"], mech.material["nu"], mech.material["rho"]
    xy, seg = physical_layout(mech, p)
    t_min = min(float(e.sizes["thickness"](p)) for e in mech.elements if e.kind == "hinge")
    hs = hinge_size or t_min / 5
    gs = global_size or 4 * t_min
    rad = node_radius or 1.5e-3  # a fixed physical region: the same "node" on every mesh
    gmsh = _gmsh_session()
    occ = gmsh.model.occ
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
        else:
            # a link or bar covers the flexures' bases at its ends
            ext = 0.0
            for n in (e.i, e.j):
                for f in mech.elements:
                    if f is not e and n in (f.i, f.j):
                        ext = max(ext, _width(f, p) / 2)
            if e.kind == "rigid":
                L, c = L + 2 * ext, c
            pieces.append((2, _rect(occ, c, axis, L, _width(e, p))))
    occ.fuse(pieces[:1], pieces[1:])
    occ.synchronize()
    # refine: small elements inside a ball of 1.5 R around each hinge centre
    fields = []
    fm = gmsh.model.mesh.field
    for c, R in hinge_centres:
        f_id = fm.add("Ball")
        fm.setNumber(f_id, "XCenter", c[0])
        fm.setNumber(f_id, "YCenter", c[1])
        fm.setNumber(f_id, "Radius", 1.5 * R)
        fm.setNumber(f_id, "VIn", hs)
        fm.setNumber(f_id, "VOut", gs)
        fields.append(f_id)
    for e in mech.elements:  # thin beams (leaves): at least three P2 elements across
        if e.kind != "beam":
            continue
        t_b = _width(e, p)
        if t_b >= gs * 3:
            continue
        a, bb = seg[id(e)]
        f_id = fm.add("Box")
        for key, val in (("VIn", t_b / 3), ("VOut", gs), ("XMin", min(a[0], bb[0]) - t_b),
                         ("XMax", max(a[0], bb[0]) + t_b), ("YMin", min(a[1], bb[1]) - t_b),
                         ("YMax", max(a[1], bb[1]) + t_b)):
            fm.setNumber(f_id, key, val)
        fields.append(f_id)
    for node in (mech.input_node, mech.output_node):  # resolve the load discs
        f_id = fm.add("Ball")
        fm.setNumber(f_id, "XCenter", xy[node][0])
        fm.setNumber(f_id, "YCenter", xy[node][1])
        fm.setNumber(f_id, "Radius", 1.3 * rad)
        fm.setNumber(f_id, "VIn", min(rad / 6, gs))
        fm.setNumber(f_id, "VOut", gs)
        fields.append(f_id)
    mn = fm.add("Min")
    fm.setNumbers(mn, "FieldsList", fields)
    fm.setAsBackgroundMesh(mn)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    pts, tri = _mesh_to_arrays(gmsh)
    mesh = MeshTri(pts, tri)
    basis = Basis(mesh, ElementVector(ElementTriP2()))
    lam, mu = _materials(E, nu, plane)
    K = linear_elasticity(lam, mu).assemble(basis)

    @BilinearForm
    def mass(u: Any, v: Any, w: Any) -> Any:
        return rho * dot(u, v)

    M = mass.assemble(basis)
    X = basis.doflocs  # (2, ndofs): location of every DOF; x DOFs are even, y odd
    xdof = np.arange(0, basis.N, 2)
    ydof = np.arange(1, basis.N, 2)
    # clamp the end faces at grounded nodes
    fixed = []
    for n in mech.ground:
        for e in mech.elements:
            if n not in (e.i, e.j):
                continue
            a, b = seg[id(e)]
            face = a if np.linalg.norm(a - xy[n]) < np.linalg.norm(b - xy[n]) else b
            axis = (b - a) / np.linalg.norm(b - a)
            normal = np.array([-axis[1], axis[0]])
            d = X - face[:, None]
            on_face = (np.abs(axis @ d) < 1e-9) & (np.abs(normal @ d) <= _width(e, p) / 2
                                                    + 1e-9)
            fixed.append(np.flatnonzero(on_face))
    fixed_dofs = np.unique(np.concatenate(fixed)) if fixed else np.array([], int)
    if fixed_dofs.size == 0:
        raise InputError("no FE node lies on a grounded face", where="fe")

    arm = float(mech.input_moment_arm(p))
    b = float(p["b"])
    from skfem import Functional, LinearForm

    def load(node: int, moment_arm: float) -> tuple[NDArray, NDArray]:
        """Area density over the disc of radius ``rad`` around the node (mesh-independent,
        like an RBE3 coupling): a unit x-force plus the moment arm as a linear density.
        Returns the load vector and the unit-force vector (its dot product with u is the
        area-mean x displacement of the region)."""
        xn, yn = xy[node]

        def chi(w: Any) -> Any:
            return ((w.x[0] - xn) ** 2 + (w.x[1] - yn) ** 2 <= rad**2).astype(float)

        area = Functional(lambda w: chi(w)).assemble(basis.with_element(ElementTriP2()))
        second = Functional(lambda w: chi(w) * (w.x[1] - yn) ** 2).assemble(
            basis.with_element(ElementTriP2()))
        if area <= 0:
            raise InputError(f"no material within {rad * 1e3:.2g} mm of node {node}",
                             where="fe")

        @LinearForm
        def unit(v: Any, w: Any) -> Any:
            return chi(w) / area * v[0]

        @LinearForm
        def with_moment(v: Any, w: Any) -> Any:
            # M_z = -int y f_x dA = moment_arm  (F_18 = [1, 0, l18] of the matrix model)
            return chi(w) * (1 / area - moment_arm * (w.x[1] - yn) / second) * v[0]

        fu = unit.assemble(basis)
        return (with_moment.assemble(basis) if moment_arm else fu), fu

    f_in, m_in = load(mech.input_node, arm)
    f_out, m_out = load(mech.output_node, 0.0)
    u_in = _solve_static(K, f_in, fixed_dofs)
    u_out = _solve_static(K, f_out, fixed_dofs)
    x_in = float(m_in @ u_in)
    x4 = float(m_out @ u_in)
    x4_out = float(m_out @ u_out)
    free = np.setdiff1d(np.arange(basis.N), fixed_dofs)
    vals, vecs = eigsh(K[free][:, free], k=2, M=M[free][:, free], sigma=0.0, which="LM")
    order = np.argsort(vals)
    freqs = np.sqrt(np.maximum(vals[order], 0)) / (2 * np.pi)
    # von Mises at full stroke (the PEA's free stroke at the input, as the matrix model)
    d0 = 15e-6
    u_s = u_in * (d0 / x_in)
    vm, at = _von_mises(basis, u_s, lam, mu, plane, mech, xy)
    shape = np.zeros(basis.N)
    shape[free] = vecs[:, order[0]]
    n_p = mesh.p.shape[1]  # P2: the first n_p x/y DOFs sit on the mesh vertices
    return FeResult(
        k_in_n_per_m=b / x_in, k_out_n_per_m=b / x4_out, amplification=x4 / x_in,
        f1_hz=float(freqs[0]), f2_hz=float(freqs[1]), max_von_mises_pa=vm,
        max_von_mises_at=at, nodes=int(n_p), triangles=int(mesh.t.shape[1]), plane=plane,
        seconds=time.perf_counter() - t0, mesh=(mesh.p, mesh.t) if keep_mesh else None,
        mode_shape=np.vstack([shape[xdof[:n_p]], shape[ydof[:n_p]]]) if keep_mesh else None)


def _von_mises(basis: Any, u: NDArray, lam: float, mu: float, plane: str, mech: Any,
               xy: dict[int, NDArray]) -> tuple[float, str]:
    from skfem.helpers import grad

    du = basis.interpolate(u)
    G = grad(du)  # (2, 2, n_elements, n_qp)
    exx, eyy = G[0, 0], G[1, 1]
    exy = 0.5 * (G[0, 1] + G[1, 0])
    sxx = lam * (exx + eyy) + 2 * mu * exx
    syy = lam * (exx + eyy) + 2 * mu * eyy
    sxy = 2 * mu * exy
    szz = 0.0 if plane == "stress" else lam * (exx + eyy) * 0 + (lam / (2 * (lam + mu))) * (
        sxx + syy)
    vm = np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * sxy**2)
    k = np.unravel_index(int(np.argmax(vm)), vm.shape)
    qp = basis.mapping.F(basis.X)[:, k[0], k[1]]
    best, name = np.inf, ""
    for e in mech.elements:
        c = (xy[e.i] + xy[e.j]) / 2
        dd = float(np.linalg.norm(qp - c))
        if dd < best:
            best, name = dd, e.name
    return float(vm[k]), f"{name} at ({qp[0] * 1e3:.2f}, {qp[1] * 1e3:.2f}) mm"


# --- reference cases -----------------------------------------------------------------------------

def hinge_stiffness_fe(R: float, t: float, E: float, nu: float, *, plane: str = "stress",
                       block: float = 1e-3, size: float | None = None) -> float:
    """Rotational stiffness (N m/rad per metre of width) of a right-circular notch hinge
    between two end blocks; the rotation is the rigid fit of the sections at x = +/- R."""
    require_fe()
    from skfem import condense, solve

    gmsh = _gmsh_session()
    occ = gmsh.model.occ
    w = 2 * R + t
    rect = occ.addRectangle(-R - block, -w / 2, 0, 2 * (R + block), w)
    disks = [occ.addDisk(0, s * (R + t / 2), 0, R, R) for s in (1, -1)]
    occ.cut([(2, rect)], [(2, d) for d in disks])
    occ.synchronize()
    h = size or t / 8
    fm = gmsh.model.mesh.field
    f_id = fm.add("Box")
    for k, v in (("VIn", h), ("VOut", 4 * h), ("XMin", -1.2 * R), ("XMax", 1.2 * R),
                 ("YMin", -w), ("YMax", w)):
        fm.setNumber(f_id, k, v)
    fm.setAsBackgroundMesh(f_id)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    basis, K = _elastic(gmsh, E, nu, plane)
    X = basis.doflocs
    left = np.flatnonzero(np.abs(X[0] + R + block) < 1e-12)
    right_x = np.flatnonzero((np.abs(X[0] - R - block) < 1e-12) & (np.arange(basis.N) % 2 == 0))
    f = np.zeros(basis.N)
    y = X[1, right_x]
    f[right_x] = -y / np.sum(y**2)  # unit pure moment: M = -sum y F_x = 1
    u = solve(*condense(K, f, D=left))

    def section_rotation(x0: float) -> float:
        # at x = +/- R the section spans the full block width (the notches are tangent there)
        ys = np.linspace(-0.9 * w / 2, 0.9 * w / 2, 21)
        P = basis.probes(np.vstack([np.full_like(ys, x0), ys]))
        ux = (P @ u)[: ys.size]  # probes stack the components: [u_x(points), u_y(points)]
        slope = np.polyfit(ys, ux, 1)[0]  # u_x = c - theta y
        return -slope

    theta = section_rotation(R) - section_rotation(-R)
    return 1.0 / theta


def cantilever_fe(L: float, t: float, E: float, nu: float, *, plane: str = "strain",
                  size: float | None = None) -> float:
    """Tip stiffness (N/m per metre of width) of a clamped leaf under a uniform tip shear."""
    require_fe()
    from skfem import condense, solve

    gmsh = _gmsh_session()
    gmsh.model.occ.addRectangle(0, -t / 2, 0, L, t)
    gmsh.model.occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMax", size or t / 6)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    basis, K = _elastic(gmsh, E, nu, plane)
    X = basis.doflocs
    left = np.flatnonzero(np.abs(X[0]) < 1e-12)
    tip_y = np.flatnonzero((np.abs(X[0] - L) < 1e-12) & (np.arange(basis.N) % 2 == 1))
    f = np.zeros(basis.N)
    f[tip_y] = 1.0 / tip_y.size
    u = solve(*condense(K, f, D=left))
    return 1.0 / float(np.mean(u[tip_y]))


def check_fe(cfg: Any, design: dict[str, float], *, plane: str = "stress",
             levels: tuple[float, ...] = (1.0, 0.5), with_correction: bool = True
             ) -> tuple[dict[str, Any], FeResult]:
    """Matrix model vs 2D FE at the design, Table II layout, with a mesh-convergence pair
    (hinge element size t/5 and t/10) and the FE-calibrated hinge option."""
    from .performance import evaluate

    mech = cfg.mechanism()
    t_c = design["t_c"]
    runs = [mechanism_fe(mech, design, plane=plane, hinge_size=t_c / 5 * lv,
                         global_size=4 * t_c * lv, keep_mesh=(k == len(levels) - 1))
            for k, lv in enumerate(levels)]
    fe = runs[-1]
    keys = ("k_in_n_per_m", "k_out_n_per_m", "f1_hz", "f2_hz", "amplification")
    mat = evaluate(mech, design, cfg.actuator, cfg.fatigue)
    rows = {k: {"matrix": float(np.asarray(mat[k]).ravel()[0]), "fe": getattr(fe, k)}
            for k in keys}
    if with_correction:
        corr = evaluate(mech, {**design, "hinge_correction": 1.0}, cfg.actuator, cfg.fatigue)
        for k in keys:
            rows[k]["matrix_fe_corrected"] = float(np.asarray(corr[k]).ravel()[0])
    for r in rows.values():
        r["error"] = r["matrix"] / r["fe"] - 1
        if "matrix_fe_corrected" in r:
            r["error_corrected"] = r["matrix_fe_corrected"] / r["fe"] - 1
    conv = {k: getattr(runs[-1], k) / getattr(runs[0], k) - 1 for k in keys}
    return {"plane": plane, "rows": rows, "convergence": conv,
            "mesh": [{"hinge_size_m": t_c / 5 * lv, "nodes": r.nodes, "triangles": r.triangles,
                      "seconds": r.seconds} for lv, r in zip(levels, runs, strict=True)],
            "max_von_mises_pa": fe.max_von_mises_pa, "max_von_mises_at": fe.max_von_mises_at,
            "note": "k_in/k_out scale with b; the peak von Mises stress sits at a re-entrant "
                    "corner (a singularity that grows with refinement)"}, fe
