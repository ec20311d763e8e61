"""The FE check's measurements: k_in, k_out, A_r, modes and stress of a mechanism design,
the hinge and leaf reference cases, and the matrix-model comparison.

Boundary conditions and loads mirror the matrix model. A grounded node clamps the end face of
its element. The input and output loads are area densities over a disc of ``node_radius``
(1.5 mm, the same on every mesh) around the input / output node: a unit x-force plus, at the
input, the PEA's moment arm as a linear density (an RBE3-like coupling). Their displacement
is the area mean over the same disc. Natural frequencies come from the generalised
eigenproblem with the consistent mass (``eigsh``, shift-invert). Quadratic (P2) displacement
triangles are used, in plane stress or plane strain, per unit out-of-plane width;
stiffnesses are scaled by b.

Stress at full stroke (the input driven through the PEA's free stroke, the actuator's
``free_stroke_m``, as the matrix model):
the peak von Mises stress anywhere (it sits at a re-entrant corner, such as a leaf's root,
where the elastic stress is singular, so it is a mesh-dependent value) and, per notch hinge,
the peak in its throat (within R/2 of the notch centre along the hinge, inside the notch
surface there), which is mesh-converged and is what the matrix model's
K_t (6M/(b t^2) + N/(b t)) at the notch centre estimates.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...artefacts import FeCheck, FeMesh, FeRow
from ...errors import InputError
from ...progress import Progress
from ..performance import Actuator
from .mesh import MechanismMesh, element_width, gmsh_session, mesh_mechanism
from .solve import elastic, elastic_basis, lowest_modes, mass_matrix, materials, solve_static

__all__ = ["fe_available", "require_fe", "FeResult", "mechanism_fe", "hinge_stiffness_fe",
           "cantilever_fe", "check_fe", "INSTALL_HINT"]

INSTALL_HINT = ("pip install '.[fe]' from the fts checkout (scikit-fem and gmsh wheels)")
FREE_STROKE_M = Actuator().free_stroke_m  # mechanism_fe's default: the P-887.51's 15 um


def fe_available() -> bool:
    """Whether the optional extra ``fe`` (gmsh, scikit-fem) is installed.

    Returns
    -------
    bool
        ``True`` when both ``gmsh`` and ``skfem`` import.
    """
    try:
        import gmsh  # noqa: F401
        import skfem  # noqa: F401
    except ImportError:
        return False
    return True


def require_fe() -> None:
    """An InputError with the install hint when the extra ``fe`` is missing.

    Raises
    ------
    InputError
        ``gmsh`` or ``skfem`` cannot be imported (:func:`fe_available` is false); the hint is
        :data:`INSTALL_HINT`.
    """
    if not fe_available():
        raise InputError("the 2D finite-element check needs the optional extra 'fe'",
                         where="${check_fe}", hint=INSTALL_HINT)


@dataclass
class FeResult:
    """Figures of one FE run (and the mesh and mode shape when kept).

    Attributes
    ----------
    k_in_n_per_m, k_out_n_per_m : float
        Input and output stiffness (N/m), scaled by the out-of-plane width b.
    amplification : float
        Displacement amplification A_r (output over input, area means over the discs).
    f1_hz, f2_hz : float
        The two lowest natural frequencies (Hz).
    max_von_mises_pa : float
        Peak von Mises stress anywhere at full stroke (the input moved by the free stroke, Pa);
        mesh-dependent (see the module docstring).
    max_von_mises_at : str
        The nearest element's name and the position of that peak (mm).
    nodes, triangles : int
        Mesh vertex and triangle counts.
    plane : str
        ``"stress"`` or ``"strain"``.
    seconds : float
        Wall time of the run (s).
    hinge_stress_pa : dict of str to float
        Peak von Mises stress in each notch hinge's throat (Pa), by element name.
    mesh : tuple of (numpy.ndarray, numpy.ndarray) or None
        Points (2, n) and triangles (3, m) when kept.
    mode_shape : numpy.ndarray or None
        First mode's (x, y) displacement at the vertices, shape (2, n), when kept.
    """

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
    hinge_stress_pa: dict[str, float] = field(default_factory=dict)  # throat von Mises
    mesh: tuple[NDArray, NDArray] | None = field(default=None, repr=False)
    mode_shape: NDArray | None = field(default=None, repr=False)


def _clamped_dofs(mech: Any, m: MechanismMesh, X: NDArray, p: dict[str, Any]) -> NDArray:
    """DOFs on the end faces of the elements at grounded nodes."""
    fixed = []
    for n in mech.ground:
        for e in mech.elements:
            if n not in (e.i, e.j):
                continue
            a, b = m.seg[id(e)]
            face = a if np.linalg.norm(a - m.xy[n]) < np.linalg.norm(b - m.xy[n]) else b
            axis = (b - a) / np.linalg.norm(b - a)
            normal = np.array([-axis[1], axis[0]])
            d = X - face[:, None]
            on_face = (np.abs(axis @ d) < 1e-9) & (np.abs(normal @ d) <=
                                                    element_width(e, p) / 2 + 1e-9)
            fixed.append(np.flatnonzero(on_face))
    dofs = np.unique(np.concatenate(fixed)) if fixed else np.array([], int)
    if dofs.size == 0:
        raise InputError("no FE node lies on a grounded face", where="fe")
    return dofs


def _disc_load(basis: Any, centre: NDArray, rad: float, moment_arm: float, node: int
               ) -> tuple[NDArray, NDArray]:
    """Area density over the disc of radius ``rad`` around ``centre`` (mesh-independent,
    like an RBE3 coupling): a unit x-force plus the moment arm as a linear density.
    Returns the load vector and the unit-force vector (its dot product with u is the
    area-mean x displacement of the region)."""
    from skfem import ElementTriP2, Functional, LinearForm

    xn, yn = centre

    def chi(w: Any) -> Any:
        return ((w.x[0] - xn) ** 2 + (w.x[1] - yn) ** 2 <= rad**2).astype(float)

    scalar = basis.with_element(ElementTriP2())
    area = Functional(lambda w: chi(w)).assemble(scalar)
    if area <= 0:
        raise InputError(f"no material within {rad * 1e3:.2g} mm of node {node}", where="fe")
    # the couple is a linear density about the region's centroid y_c *as the quadrature sees
    # it*, so that it adds no net force (about y_n a quadrature-level asymmetry of the disc,
    # times moment_arm / second moment ~ 1e9, would); its moment about the node is then
    # moment_arm + (y_c - y_n) * 1, hence the correction of the arm
    yc = Functional(lambda w: chi(w) * w.x[1]).assemble(scalar) / area
    second = Functional(lambda w: chi(w) * (w.x[1] - yc) ** 2).assemble(scalar)
    arm_c = moment_arm + (yc - yn)

    @LinearForm
    def unit(v: Any, w: Any) -> Any:
        return chi(w) / area * v[0]

    @LinearForm
    def with_moment(v: Any, w: Any) -> Any:
        # M_z = -int (y - y_n) f_x dA = moment_arm  (F_18 = [1, 0, l18] of the matrix model)
        return chi(w) * (1 / area - arm_c * (w.x[1] - yc) / second) * v[0]

    fu = unit.assemble(basis)
    return (with_moment.assemble(basis) if moment_arm else fu), fu


def mechanism_fe(mech: Any, values: dict[str, float], *, plane: str = "stress",
                 hinge_size: float | None = None, global_size: float | None = None,
                 node_radius: float | None = None, keep_mesh: bool = False,
                 free_stroke_m: float = FREE_STROKE_M) -> FeResult:
    """2D FE of a mechanism design (see the module docstring).

    The design is meshed (:func:`~fts_tool.mechanism.fe.mesh.mesh_mechanism`), the end faces at
    the grounded nodes are clamped, and two static cases are solved: the unit PEA load (with
    its moment arm) on the input disc, giving k_in, A_r and, scaled so that the input moves by
    `free_stroke_m`, the von Mises stresses; and a unit x force on the output disc, giving
    k_out. The two lowest modes come from the consistent-mass eigenproblem.

    Parameters
    ----------
    mech : Mechanism
        The mechanism (:class:`~fts_tool.mechanism.model.Mechanism`); it needs a parameter
        ``b`` (out-of-plane width, m) and at least one hinge unless `hinge_size` and
        `global_size` are both given.
    values : dict of str to float
        Parameter values overriding the mechanism's defaults (scalars, SI).
    plane : str, optional
        ``"stress"`` (default) or ``"strain"``.
    hinge_size : float or None, optional
        Element size in the hinges (m); ``None``: the smallest hinge thickness / 5.
    global_size : float or None, optional
        Element size elsewhere (m); ``None``: 4 times the smallest hinge thickness.
    node_radius : float or None, optional
        Radius (m) of the load and measurement discs around the input and output nodes;
        ``None``: 1.5e-3 m.
    keep_mesh : bool, optional
        Keep the mesh (points, triangles) and the first mode shape (x and y at the vertices,
        shape (2, n)) in the result. Default ``False``.
    free_stroke_m : float, optional
        The PEA's free stroke d_o (m) through which the input is driven for the stresses, as
        the matrix model's (``Actuator.free_stroke_m``); default 15e-6, the
        :class:`~fts_tool.mechanism.performance.Actuator` default.

    Returns
    -------
    FeResult
        k_in and k_out (N/m, scaled by b), A_r, f1 and f2 (Hz), the peak von Mises stress (Pa)
        and where it is, the throat stress of every hinge (Pa), the vertex and triangle counts,
        the plane model and the wall time (s).

    Raises
    ------
    InputError
        The extra ``fe`` is missing; an unknown parameter name; `plane` is neither
        ``"stress"`` nor ``"strain"``; no hinge to take the default mesh sizes from; no mesh
        node lies on a grounded face; no material lies within `node_radius` of the input or
        output node.
    """
    require_fe()
    t0 = time.perf_counter()
    p = mech.resolve(values)
    E, nu, rho = mech.material["E"], mech.material["nu"], mech.material["rho"]
    m = mesh_mechanism(mech, p, hinge_size=hinge_size, global_size=global_size,
                       node_radius=node_radius)
    basis, K = elastic_basis(m.points, m.triangles, E, nu, plane)
    fixed = _clamped_dofs(mech, m, basis.doflocs, p)
    f_in, m_in = _disc_load(basis, m.xy[mech.input_node], m.load_radius,
                            float(mech.input_moment_arm(p)), mech.input_node)
    _, m_out = _disc_load(basis, m.xy[mech.output_node], m.load_radius, 0.0, mech.output_node)
    u_in = solve_static(K, f_in, fixed)
    u_out = solve_static(K, m_out, fixed)
    x_in, x4, x4_out = float(m_in @ u_in), float(m_out @ u_in), float(m_out @ u_out)
    free = np.setdiff1d(np.arange(basis.N), fixed)
    freqs, vecs = lowest_modes(K, mass_matrix(basis, rho), free)
    # von Mises at full stroke (the PEA's free stroke at the input, as the matrix model: the
    # caller's actuator, not a fixed 15 um, so a changed free stroke moves both alike)
    lam, mu = materials(E, nu, plane)
    vm_field, qp = _von_mises_field(basis, u_in * (free_stroke_m / x_in), lam, mu, plane)
    vm, at = _peak(vm_field, qp, mech, m.xy)
    throat = _throat_stress(vm_field, qp, mech, m.seg, p)
    shape = np.zeros(basis.N)
    shape[free] = vecs[:, 0]
    n_p = m.points.shape[1]  # P2: the first n_p x/y DOFs sit on the mesh vertices
    b = float(p["b"])
    return FeResult(
        k_in_n_per_m=b / x_in, k_out_n_per_m=b / x4_out, amplification=x4 / x_in,
        f1_hz=float(freqs[0]), f2_hz=float(freqs[1]), max_von_mises_pa=vm,
        max_von_mises_at=at, nodes=int(n_p), triangles=int(m.triangles.shape[1]), plane=plane,
        seconds=time.perf_counter() - t0, hinge_stress_pa=throat,
        mesh=(m.points, m.triangles) if keep_mesh else None,
        mode_shape=np.vstack([shape[0:2 * n_p:2], shape[1:2 * n_p:2]]) if keep_mesh else None)


def _von_mises_field(basis: Any, u: NDArray, lam: float, mu: float, plane: str
                     ) -> tuple[NDArray, NDArray]:
    """Von Mises stress at the quadrature points (n_elements, n_qp) and their positions
    (2, n_elements, n_qp); sigma_zz is 0 in plane stress and lam (e_xx + e_yy) in plane
    strain."""
    from skfem.helpers import grad

    du = basis.interpolate(u)
    G = grad(du)  # (2, 2, n_elements, n_qp)
    exx, eyy = G[0, 0], G[1, 1]
    exy = 0.5 * (G[0, 1] + G[1, 0])
    sxx = lam * (exx + eyy) + 2 * mu * exx
    syy = lam * (exx + eyy) + 2 * mu * eyy
    sxy = 2 * mu * exy
    # plane stress: sigma_zz = 0. Plane strain (e_zz = 0, lam the 3D value, see materials):
    # sigma_zz = lam (e_xx + e_yy), which equals nu (sigma_xx + sigma_yy)
    szz = 0.0 if plane == "stress" else lam * (exx + eyy)
    vm = np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * sxy**2)
    return np.asarray(vm), np.asarray(basis.mapping.F(basis.X))


def _peak(vm: NDArray, qp_all: NDArray, mech: Any, xy: dict[int, NDArray]
          ) -> tuple[float, str]:
    k = np.unravel_index(int(np.argmax(vm)), vm.shape)
    qp = qp_all[:, k[0], k[1]]
    best, name = np.inf, ""
    for e in mech.elements:
        c = (xy[e.i] + xy[e.j]) / 2
        dd = float(np.linalg.norm(qp - c))
        if dd < best:
            best, name = dd, e.name
    return float(vm[k]), f"{name} at ({qp[0] * 1e3:.2f}, {qp[1] * 1e3:.2f}) mm"


def _throat_stress(vm: NDArray, qp: NDArray, mech: Any, seg: dict[Any, Any],
                   p: dict[str, Any]) -> dict[str, float]:
    """Peak von Mises in each notch hinge's throat: |s| <= R/2 from the notch centre along the
    hinge and |r| inside the notch surface there (t/2 + R (1 - cos 30 deg)), which keeps out
    the re-entrant corners where the hinge meets other bodies."""
    out = {}
    for e in mech.elements:
        if e.kind != "hinge":
            continue
        a, b = seg[id(e)]
        axis = (b - a) / np.linalg.norm(b - a)
        normal = np.array([-axis[1], axis[0]])
        c = (a + b) / 2
        R, t = float(e.sizes["radius"](p)), float(e.sizes["thickness"](p))
        d0, d1 = qp[0] - c[0], qp[1] - c[1]
        s_ax = axis[0] * d0 + axis[1] * d1
        r = normal[0] * d0 + normal[1] * d1
        mask = (np.abs(s_ax) <= R / 2) & (np.abs(r) <= t / 2 + R * (1 - np.sqrt(3) / 2) + 1e-9)
        if np.any(mask):
            out[e.name] = float(np.max(vm[mask]))
    return out


# --- reference cases -----------------------------------------------------------------------------

def hinge_stiffness_fe(R: float, t: float, E: float, nu: float, *, plane: str = "stress",
                       block: float = 1e-3, size: float | None = None) -> float:
    """Rotational stiffness (N m/rad per metre of width) of a right-circular notch hinge
    between two end blocks; the rotation is the rigid fit of the sections at x = +/- R.

    The body is a 2R + t wide strip, 2 (R + block) long, with the two notches cut out; its left
    end is clamped and a unit pure moment (a linear x-force distribution) loads its right end.
    Each section's rotation is the slope of a straight-line fit of u_x over 90 % of its width.

    Parameters
    ----------
    R : float
        Notch radius (m).
    t : float
        Minimum thickness at the notch centre (m).
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson's ratio.
    plane : str, optional
        ``"stress"`` (default) or ``"strain"``.
    block : float, optional
        Length (m) of the solid block on each side of the notch (default 1 mm).
    size : float or None, optional
        Element size (m) within |x| <= 1.2 R, 4 times it elsewhere; ``None``: t / 8.

    Returns
    -------
    float
        M / (theta(+R) - theta(-R)) for a unit moment, per metre of out-of-plane width
        (multiply by b for the hinge's stiffness).

    Raises
    ------
    InputError
        The extra ``fe`` is missing, or `plane` is neither ``"stress"`` nor ``"strain"``.
    """
    require_fe()
    from skfem import condense, solve

    gmsh = gmsh_session()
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
    basis, K = elastic(gmsh, E, nu, plane)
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
    """Tip stiffness (N/m per metre of width) of a clamped leaf under a tip shear force
    spread equally over the tip face's nodes.

    The leaf is an L x t rectangle clamped on its x = 0 face; the unit y force is split
    equally over the y DOFs of the tip face's P2 nodes (vertices and mid-side nodes alike),
    and the deflection is their mean. That is not the consistent nodal load of a uniform
    traction (1/6, 2/3, 1/6 of each quadratic edge's share), but only the distribution
    over the tip face differs, so by Saint-Venant the stiffness does not notice: the
    consistent load changes it by 1e-5 at L/t = 11.5 and 5e-4 at L/t = 3, far inside the
    1 % of the closed-form checks (3 E' I / L^3; Timoshenko's L^3/(3 E' I) + L/(kappa G t)
    with kappa = 5/6 is 0.2 % softer at L/t = 11.5, the fully clamped root face being stiffer
    than beam theory's).

    Parameters
    ----------
    L : float
        Leaf length (m).
    t : float
        Leaf thickness (m).
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson's ratio.
    plane : str, optional
        ``"strain"`` (default) or ``"stress"``.
    size : float or None, optional
        Maximum element size (m); ``None``: t / 6.

    Returns
    -------
    float
        1 / (mean tip deflection) for a unit tip force, per metre of out-of-plane width
        (multiply by b for the leaf's stiffness).

    Raises
    ------
    InputError
        The extra ``fe`` is missing, or `plane` is neither ``"stress"`` nor ``"strain"``.
    """
    require_fe()
    from skfem import condense, solve

    gmsh = gmsh_session()
    gmsh.model.occ.addRectangle(0, -t / 2, 0, L, t)
    gmsh.model.occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMax", size or t / 6)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    basis, K = elastic(gmsh, E, nu, plane)
    X = basis.doflocs
    left = np.flatnonzero(np.abs(X[0]) < 1e-12)
    tip_y = np.flatnonzero((np.abs(X[0] - L) < 1e-12) & (np.arange(basis.N) % 2 == 1))
    f = np.zeros(basis.N)
    f[tip_y] = 1.0 / tip_y.size
    u = solve(*condense(K, f, D=left))
    return 1.0 / float(np.mean(u[tip_y]))


def check_fe(cfg: Any, design: dict[str, float], *, plane: str = "stress",
             levels: tuple[float, ...] = (1.0, 0.5), with_correction: bool = True,
             progress: Progress | None = None) -> tuple[FeCheck, FeResult]:
    """Matrix model vs 2D FE at the design, Table II layout, with a mesh-convergence pair
    (hinge element size t/5 and t/10) and the FE-calibrated hinge option.

    One FE run per entry of `levels`, with hinge element size t_c / 5 * level and global size
    4 t_c * level (t_c = ``design["t_c"]``); the last run is the one compared, and the
    convergence figure is last / first - 1. The matrix model is evaluated at the design as it
    is and, with `with_correction`, with ``hinge_correction = 1``. Both take their stresses
    with the input driven through ``cfg.actuator.free_stroke_m``.

    Parameters
    ----------
    cfg : OptimizeConfig
        Supplies the mechanism (``cfg.mechanism()``), actuator and fatigue data.
    design : dict of str to float
        The design's parameter values (SI); it must hold ``t_c``, the hinge thickness (m).
    plane : str, optional
        ``"stress"`` (default) or ``"strain"``.
    levels : tuple of float, optional
        Mesh-size factors, coarse to fine; default (1.0, 0.5): hinge elements t_c/5, t_c/10.
    with_correction : bool, optional
        Also compare the FE-calibrated hinge compliances (default ``True``).
    progress : Progress or None, optional
        Called as ``progress("FE check: mesh k of n", k - 1, n)`` before mesh k is solved and
        ``progress("FE check: n meshes solved", n, n)`` at the end; ``None``: silent.

    Returns
    -------
    tuple of (FeCheck, FeResult)
        The summary record (per quantity: matrix value, FE value, relative error matrix / FE - 1,
        and the corrected ones; the convergence; each mesh's size, counts and time; the peak
        von Mises stress) and the last run's :class:`FeResult`, with its mesh and first mode
        shape kept.

    Raises
    ------
    InputError
        From :func:`mechanism_fe` or the matrix model (see there).
    """
    from ..performance import evaluate

    mech = cfg.mechanism()
    t_c = design["t_c"]
    runs = []
    for i, lv in enumerate(levels):
        if progress is not None:
            progress(f"FE check: mesh {i + 1} of {len(levels)}", i, len(levels))
        runs.append(mechanism_fe(mech, design, plane=plane, hinge_size=t_c / 5 * lv,
                                 global_size=4 * t_c * lv, keep_mesh=(i == len(levels) - 1),
                                 free_stroke_m=cfg.actuator.free_stroke_m))
    if progress is not None:
        progress(f"FE check: {len(levels)} meshes solved", len(levels), len(levels))
    fe = runs[-1]
    keys = ("k_in_n_per_m", "k_out_n_per_m", "f1_hz", "f2_hz", "amplification")
    mat = evaluate(mech, design, cfg.actuator, cfg.fatigue)
    corr = evaluate(mech, {**design, "hinge_correction": 1.0}, cfg.actuator, cfg.fatigue) \
        if with_correction else None
    rows = {}
    for k in keys:
        matrix, value = float(mat.first(k)), float(getattr(fe, k))
        cval = float(corr.first(k)) if corr is not None else None
        rows[k] = FeRow(matrix=matrix, fe=value, error=matrix / value - 1,
                        matrix_fe_corrected=cval,
                        error_corrected=cval / value - 1 if cval is not None else None)
    summary = FeCheck(
        plane="strain" if plane == "strain" else "stress", rows=rows,
        convergence={k: getattr(runs[-1], k) / getattr(runs[0], k) - 1 for k in keys},
        mesh=[FeMesh(hinge_size_m=t_c / 5 * lv, nodes=r.nodes, triangles=r.triangles,
                     seconds=r.seconds) for lv, r in zip(levels, runs, strict=True)],
        max_von_mises_pa=fe.max_von_mises_pa, max_von_mises_at=fe.max_von_mises_at,
        note="k_in/k_out scale with b; the peak von Mises stress sits at a re-entrant corner "
             "(singular, so mesh-dependent); the notch throats' stresses are in "
             "hinge_stress_pa of the FE result")
    return summary, fe
