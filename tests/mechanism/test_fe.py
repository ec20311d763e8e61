"""2D finite-element check of the matrix model (issue #7). Skipped without the extra 'fe'."""

from __future__ import annotations

import numpy as np
import pytest

from fts_tool.errors import InputError
from fts_tool.mechanism import fe as fe_mod

needs_fe = pytest.mark.skipif(not fe_mod.fe_available(), reason="needs the extra 'fe'")
E, NU = 206e9, 0.26


@needs_fe
@pytest.mark.parametrize("plane, expected", [("stress", 1208.0), ("strain", 1296.0)])
def test_single_hinge_rotational_stiffness(plane, expected):
    """R = 1.3 mm, t = 0.4 mm, per metre of width: independent 2D FE values of
    shared/notes/mechanism-model.md (1208 plane stress, 1296 plane strain), within 2 %."""
    k = fe_mod.hinge_stiffness_fe(1.3e-3, 0.4e-3, E, NU, plane=plane)
    assert k == pytest.approx(expected, rel=0.02)


@needs_fe
def test_cantilever_leaf_plane_strain():
    """Leaf 4.6 x 0.4 mm, plane strain: within 1 % of 3 E' I / L^3 with E' = E/(1 - nu^2)
    (per metre of width). Shear softening and root fixity nearly cancel at L/t = 11.5."""
    k = fe_mod.cantilever_fe(4.6e-3, 0.4e-3, E, NU, plane="strain")
    I = 0.4e-3**3 / 12
    assert k == pytest.approx(3 * E / (1 - NU**2) * I / 4.6e-3**3, rel=0.01)


@needs_fe
@pytest.mark.slow
def test_template_fe_beside_matrix_model():
    """FTS template at Table I: FE and matrix model side by side. The two meshes agree to 1 %
    on every quantity; k_in, f2 and A_r agree with the matrix model to 3 %, k_out and f1 to
    12 %, the matrix model above: its Euler-Bernoulli hinges are stiffer than the 2D FE's
    (shared/notes/mechanism-model.md Sec. 1.2), and the FE-calibrated hinges shrink those two
    gaps (docs/fe.md)."""
    from fts_tool.mechanism.optimize import OptimizeConfig

    cfg = OptimizeConfig()
    calls: list[tuple[str, int, int]] = []
    summary, result = fe_mod.check_fe(cfg, cfg.design,
                                      progress=lambda s, d, n: calls.append((s, d, n)))
    # progress (issue 18): one step per mesh, counts rising to the number of meshes
    assert [(s.split(":")[0], d, n) for s, d, n in calls] == [
        ("FE check", 0, 2), ("FE check", 1, 2), ("FE check", 2, 2)]
    rows, conv = summary.rows, summary.convergence
    for key in ("k_in_n_per_m", "k_out_n_per_m", "f1_hz", "f2_hz", "amplification"):
        assert abs(conv[key]) < 0.01, key
    for key in ("k_in_n_per_m", "f2_hz", "amplification"):
        assert abs(rows[key].error) < 0.03, key
    for key in ("k_out_n_per_m", "f1_hz"):
        assert 0 < rows[key].error < 0.12, key
        assert abs(rows[key].error_corrected) < abs(rows[key].error), key
    assert result.f2_hz > 3 * result.f1_hz
    assert summary.max_von_mises_pa > 0 and "at (" in summary.max_von_mises_at


def test_input_load_is_a_unit_force_with_the_moment_arm():
    """The input load of the FE (an area density over a disc) has resultant [1, 0] and moment
    l18 about the node, to rounding, on any mesh: a moment density taken about the node rather
    than the disc's quadrature centroid added a spurious net force of several % (k_in moved
    by +-6 % between meshes)."""
    if not fe_mod.fe_available():
        pytest.skip("needs the extra 'fe'")
    from fts_tool.mechanism.fe.measure import _disc_load
    from fts_tool.mechanism.fe.mesh import mesh_mechanism
    from fts_tool.mechanism.fe.solve import elastic_basis
    from fts_tool.mechanism.optimize import OptimizeConfig

    cfg = OptimizeConfig()
    mech = cfg.mechanism()
    p = mech.resolve(cfg.design)
    t_c = cfg.design["t_c"]
    m = mesh_mechanism(mech, p, hinge_size=t_c / 3, global_size=8 * t_c)
    basis, _ = elastic_basis(m.points, m.triangles, E, NU, "stress")
    xn, yn = m.xy[mech.input_node]
    arm = float(mech.input_moment_arm(p))
    f, _ = _disc_load(basis, m.xy[mech.input_node], m.load_radius, arm, mech.input_node)
    ux = basis.project(lambda x: np.array([np.ones_like(x[0]), np.zeros_like(x[0])]))
    uy = basis.project(lambda x: np.array([np.zeros_like(x[0]), np.ones_like(x[0])]))
    rot = basis.project(lambda x: np.array([-(x[1] - yn), x[0] - xn]))
    assert float(f @ ux) == pytest.approx(1.0, abs=1e-9)
    assert float(f @ uy) == pytest.approx(0.0, abs=1e-9)
    assert float(f @ rot) == pytest.approx(arm, rel=1e-9)


def test_links_do_not_fill_a_collinear_hinge():
    """A link extends past its end node to cover the base of a flexure meeting it at an angle
    (half that flexure's width) but not into a flexure continuing along its axis: the input
    arm used to extend 1.5 mm into the connector hinge, filling half its notches and leaving a
    re-entrant corner in its throat (the 'peak stress at the connector' of the FE check)."""
    from fts_tool.mechanism.fe.mesh import _base_cover, physical_layout
    from fts_tool.mechanism.optimize import OptimizeConfig

    cfg = OptimizeConfig()
    mech = cfg.mechanism()
    p = mech.resolve(cfg.design)
    _, seg = physical_layout(mech, p)
    by_name = {e.name: e for e in mech.elements}

    def cover(name, node):
        e = by_name[name]
        a, b = seg[id(e)]
        return _base_cover(mech, p, seg, e, node, (b - a) / np.linalg.norm(b - a))

    R, t_c, t_s = p["R"], p["t_c"], p["t_s"]
    assert cover("input arm", 16) == 0.0  # the connector continues along the arm
    assert cover("input arm", 18) == pytest.approx(t_s / 2)  # the leaves meet it at 90 deg
    assert cover("end-effector", 4) == pytest.approx((2 * R + t_c) / 2)  # hinges at 90 deg
    assert cover("end-effector", 12) == pytest.approx((2 * R + t_c) / 2)


@pytest.fixture(scope="module")
def witness():
    """The 2D FE of the template at Table I in plane stress and plane strain (default mesh,
    converged to < 1 % on these quantities: test_template_fe_beside_matrix_model)."""
    from fts_tool.mechanism.optimize import OptimizeConfig
    from fts_tool.mechanism.performance import evaluate

    cfg = OptimizeConfig()
    mech = cfg.mechanism()
    mat = evaluate(mech, cfg.design, cfg.actuator, cfg.fatigue)
    return mat, {pl: fe_mod.mechanism_fe(mech, cfg.design, plane=pl)
                 for pl in ("stress", "strain")}


# Table II's FEA column and Sec. II-B of the FTS paper
FEA = {"k_in_n_per_m": 29.12e6, "k_out_n_per_m": 6.06e6, "f1_hz": 3321.0, "amplification": 1.81}


@needs_fe
@pytest.mark.slow
def test_fe_witness_sits_with_the_matrix_model_not_the_papers_fea(witness):
    """The unfitted comparisons of docs/reproduction.md: an independent 2D FE of fts's geometry
    agrees with the matrix model (to 12 %) while k_out is >= 20 % and f_o >= 15 % below the
    paper's FEA (6.06 N/um, 3321 Hz) and f2 >= 30 % below its 17 kHz, in plane stress and plane
    strain: the gap to the paper's FEA is the geometry, not the matrix method."""
    mat, fe = witness
    for plane, r in fe.items():
        for key in FEA:
            assert abs(getattr(r, key) / float(mat.first(key)) - 1) < 0.12, (plane, key)
        assert r.k_out_n_per_m < 0.80 * FEA["k_out_n_per_m"], plane
        assert r.f1_hz < 0.85 * FEA["f1_hz"], plane
        assert r.f2_hz < 0.70 * 17e3, plane
        assert abs(r.f2_hz / float(mat.first("f2_hz")) - 1) < 0.05, plane


@needs_fe
@pytest.mark.slow
def test_fe_witness_of_the_stress(witness):
    """Sec. II-B's 340 MPa at 15 um input: the matrix model's peak (a notch, beam theory with
    K_t) is within 15 % of the 2D FE's stress in the same notch throat, where the FE resolves
    the notch surface; no throat, and no point anywhere, reaches 340 MPa in either plane."""
    mat, fe = witness
    where = str(mat.first("max_stress_element"))
    sigma = float(mat.first("max_stress_pa"))
    assert where.startswith("hinge")
    for plane, r in fe.items():
        assert r.hinge_stress_pa[where] == pytest.approx(sigma, rel=0.15), plane
        assert max(r.hinge_stress_pa.values()) < 0.75 * 340e6, plane
        assert r.max_von_mises_pa < 340e6, plane


def test_missing_extra_is_a_clear_error(monkeypatch):
    from fts_tool.mechanism.fe import measure

    monkeypatch.setattr(measure, "fe_available", lambda: False)
    with pytest.raises(InputError, match=r"pip install '\.\[fe\]'"):
        fe_mod.require_fe()


LEVER = """name = "lever"
[material]
E = 206e9
nu = 0.26
rho = 7860.0
[parameters]
R = 1.3e-3
t_c = 0.4e-3
L = 6e-3
h = 4e-3
b = 10e-3
[nodes]
1 = ["0", "0"]
2 = ["0", "2*R"]
3 = ["0", "2*R + L"]
[[elements]]
type = "hinge"
nodes = [1, 2]
radius = "R"
thickness = "t_c"
[[elements]]
type = "beam"
nodes = [2, 3]
thickness = "h"
[ground]
nodes = [1]
[input]
node = 3
[output]
node = 3
"""


@pytest.fixture
def lever(tmp_path):
    """A grounded notch hinge (R = 1.3, t = 0.4 mm) carrying a 6 x 4 mm arm, driven in x at
    the arm's end: the smallest mechanism the FE check meshes (about 1 s)."""
    from fts_tool.mechanism.model import load_mechanism

    path = tmp_path / "lever.toml"
    path.write_text(LEVER)
    return load_mechanism(path)


@needs_fe
def test_fe_stress_follows_the_actuators_free_stroke(lever):
    """The FE stress is taken at the actuator's free stroke, as the matrix model's: with a
    30 um free stroke the FE throat stress agrees with the matrix model's K_t 6M/(b t^2) (an
    independent beam-theory computation, within 10 %; the two agreed within 15 % on the
    template) rather than being half of it, the FE having used a hard-coded 15 um."""
    from types import SimpleNamespace

    from fts_tool.mechanism.performance import Actuator, Fatigue

    cfg = SimpleNamespace(mechanism=lambda: lever, actuator=Actuator(free_stroke_m=30e-6),
                          fatigue=Fatigue())
    summary, fe = fe_mod.check_fe(cfg, {"t_c": 0.4e-3}, levels=(1.0,), with_correction=False)
    from fts_tool.mechanism.performance import evaluate

    matrix = float(evaluate(lever, {}, cfg.actuator).first("max_stress_pa"))
    assert fe.hinge_stress_pa["hinge 1-2"] == pytest.approx(matrix, rel=0.10)
    assert summary.max_von_mises_pa == fe.max_von_mises_pa


@needs_fe
def test_a_mechanism_without_hinges_needs_the_mesh_sizes(tmp_path):
    """The default mesh sizes follow the thinnest hinge: without one, min() of nothing was a
    bare ValueError; now an InputError that says which sizes to give, and with both given
    the hinge-free body meshes."""
    from fts_tool.mechanism.fe.mesh import mesh_mechanism
    from fts_tool.mechanism.model import load_mechanism

    path = tmp_path / "arm.toml"
    path.write_text(LEVER.replace('type = "hinge"\nnodes = [1, 2]\nradius = "R"\n'
                                  'thickness = "t_c"', 'type = "beam"\nnodes = [1, 2]\n'
                                  'thickness = "h"'))
    arm = load_mechanism(path)
    assert not any(e.kind == "hinge" for e in arm.elements)
    with pytest.raises(InputError, match=r"expected a hinge, found none.*hinge_size"):
        fe_mod.mechanism_fe(arm, {})
    m = mesh_mechanism(arm, arm.resolve({}), hinge_size=1e-3, global_size=1e-3)
    assert m.triangles.shape[0] == 3 and m.triangles.shape[1] > 10


@needs_fe
@pytest.mark.parametrize("plane", ["stress", "strain"])
def test_von_mises_of_a_uniform_strain(plane):
    """u = (e x, 0): plane strain has sigma = (E/((1 + nu)(1 - 2 nu))) e (1 - nu, nu, nu), so
    von Mises E e/(1 + nu) (sigma_zz = nu (sigma_xx + sigma_yy) included); plane stress has
    sigma = E e/(1 - nu^2) (1, nu, 0), von Mises E e sqrt(1 - nu + nu^2)/(1 - nu^2)."""
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri

    from fts_tool.mechanism.fe.measure import _von_mises_field
    from fts_tool.mechanism.fe.solve import materials

    e = 1e-3
    basis = Basis(MeshTri().refined(2), ElementVector(ElementTriP2()))
    u = basis.project(lambda x: np.array([e * x[0], 0 * x[0]]))
    lam, mu = materials(E, NU, plane)
    vm, _ = _von_mises_field(basis, u, lam, mu, plane)
    expected = E * e / (1 + NU) if plane == "strain" else \
        E * e * np.sqrt(1 - NU + NU**2) / (1 - NU**2)
    assert vm == pytest.approx(np.full(vm.shape, expected), rel=1e-9)
