"""Mechanism engine against closed forms (issue #6; shared/notes/mechanism-model.md Sec. 3)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fts_tool.errors import InputError
from fts_tool.mechanism.elements import hinge_compliance
from fts_tool.mechanism.model import load_mechanism

E, NU, RHO = 206e9, 0.26, 7860.0
B = 10e-3  # out-of-plane width of the check cases


def mech_from(tmp_path: Path, body: str, timoshenko: bool = False):
    text = (f"name = 'check'\ntimoshenko = {str(timoshenko).lower()}\n[material]\n"
            f"E = {E}\nnu = {NU}\nrho = {RHO}\n" + body)
    p = tmp_path / "m.toml"
    p.write_text(text)
    return load_mechanism(p)


def beam(i, j, t="t", name=None):
    return (f"[[elements]]\ntype = 'beam'\nnodes = [{i}, {j}]\nthickness = '{t}'\n"
            + (f"name = '{name}'\n" if name else ""))


def leaf_case(tmp_path, n_el=1, guided=False):
    """Leaf l = 4.6 mm, t = 0.4 mm, b = 10 mm along y; tip loaded in x."""
    nodes = "\n".join(f"{k + 1} = ['0', '{k}*L/{n_el}']" for k in range(n_el + 1))
    els = "".join(beam(k + 1, k + 2) for k in range(n_el))
    body = (f"[parameters]\nL = 4.6e-3\nt = 0.4e-3\nb = {B}\n[nodes]\n{nodes}\n{els}"
            f"[ground]\nnodes = [1]\n[input]\nnode = {n_el + 1}\n[output]\nnode = {n_el + 1}\n")
    return mech_from(tmp_path, body)


EI = E * B * 0.4e-3**3 / 12
L_LEAF = 4.6e-3


def test_cantilever_3EI_L3_exact_with_one_element(tmp_path):
    """Tip stiffness of a cantilever: 3EI/L^3 = 0.3386 N/um (EI = 0.0109867 N m^2)."""
    m = leaf_case(tmp_path)
    (u,) = m.assemble({}).solve({(2, 0): 1.0})
    assert EI == pytest.approx(0.0109867, rel=1e-5)
    assert 1 / u[0, m.dof(2, 0)] == pytest.approx(3 * EI / L_LEAF**3, rel=1e-12)


def test_guided_12EI_L3(tmp_path):
    m = leaf_case(tmp_path)
    asm = m.assemble({})
    # guided end: rotation held -> solve the 2x2 condensed system by hand
    f, Kff, _ = asm.reduced()
    kx = Kff[0][np.ix_([0, 1, 2], [0, 1, 2])]
    k_guided = kx[0, 0]  # force per unit x displacement with theta = 0 (and y free: decoupled)
    assert k_guided == pytest.approx(12 * EI / L_LEAF**3, rel=1e-12)


def test_two_leaf_parallelogram_24EI_L3(tmp_path):
    """Two leaves carrying a rigid stage: 24EI/L^3 (extensible leaves: -0.16 %, notes)."""
    body = (f"[parameters]\nL = 4.6e-3\nt = 0.4e-3\nb = {B}\nw = 10e-3\nh = 5e-3\n[nodes]\n"
            "1 = ['0', '0']\n2 = ['0', 'L']\n3 = ['w', '0']\n4 = ['w', 'L']\n"
            + beam(1, 2) + beam(3, 4) +
            "[[elements]]\ntype = 'rigid'\nnodes = [2, 4]\nheight = 'h'\n"
            "[ground]\nnodes = [1, 3]\n[input]\nnode = 2\n[output]\nnode = 2\n")
    m = mech_from(tmp_path, body)
    (u,) = m.assemble({}).solve({(2, 0): 1.0})
    assert 1 / u[0, m.dof(2, 0)] == pytest.approx(24 * EI / L_LEAF**3, rel=0.003)


def test_cantilever_first_mode_four_elements(tmp_path):
    """f1 = 1.8751^2/(2 pi) sqrt(EI/(rho A L^4)) = 15633.2 Hz, within 0.1 % with 4 elements."""
    m = leaf_case(tmp_path, n_el=4)
    f, _ = m.assemble({}).modes(1)
    A = B * 0.4e-3
    exact = 1.87510407**2 / (2 * math.pi) * math.sqrt(EI / (RHO * A * L_LEAF**4))
    assert exact == pytest.approx(15633.2, rel=1e-4)
    assert f[0, 0] == pytest.approx(exact, rel=1e-3)


def test_hinge_rotational_stiffness_exact_integral():
    """R = 1.3 mm, t = 0.4 mm, b = 10 mm: the exact-integral closed form (Paros-Weisbord full
    = Lobontiu = Wu-Zhou) gives 13.47 N m/rad; within 5 % of PW's simplified
    2 E b t^2.5/(9 pi R^0.5)."""
    R, t = 1.3e-3, 0.4e-3
    s = R / t
    ctt = 12 / (E * B * t**2) * (2 * s * (12 * s**3 + 14 * s**2 + 6 * s + 1)
                                 / ((2 * s + 1) ** 2 * (4 * s + 1) ** 2)
                                 + 12 * s**2 * (2 * s + 1) * math.atan(math.sqrt(4 * s + 1))
                                 / (4 * s + 1) ** 2.5)
    C = hinge_compliance(R, t, B, E, NU)
    k = 1 / C[2, 2]
    assert k == pytest.approx(1 / ctt, rel=1e-10)
    assert k == pytest.approx(13.47, abs=0.005)
    pw = 2 * E * B * t**2.5 / (9 * math.pi * R**0.5)
    assert abs(k / pw - 1) < 0.05
    # c_xx closed form: (1/(E b)) [2(2s+1)/sqrt(4s+1) atan sqrt(4s+1) - pi/2]
    cxx = (2 * (2 * s + 1) / math.sqrt(4 * s + 1) * math.atan(math.sqrt(4 * s + 1))
           - math.pi / 2) / (E * B)
    assert C[0, 0] == pytest.approx(cxx, rel=1e-10)
    assert C[1, 2] == pytest.approx(R * C[2, 2], rel=1e-12)


def test_lever_with_compliant_pivot(tmp_path):
    """Pivot hinge at the ground, rigid arm, input at a = 3 mm, output at L = 6 mm from the
    hinge centre: A = (c_yc + L a c_tt)/(c_yc + a^2 c_tt) with c_yc = c_yy - R^2 c_tt
    (notes Sec. 3: 1.9784)."""
    R, t = 1.3e-3, 0.4e-3
    body = (f"[parameters]\nR = {R}\nt = {t}\nb = {B}\nh = 4e-3\n[nodes]\n"
            "1 = ['0', '0']\n2 = ['0', '2*R']\n3 = ['0', 'R + 3e-3']\n4 = ['0', 'R + 6e-3']\n"
            "[[elements]]\ntype = 'hinge'\nnodes = [1, 2]\nradius = 'R'\nthickness = 't'\n"
            "[[elements]]\ntype = 'rigid'\nnodes = [2, 3]\nheight = 'h'\n"
            "[[elements]]\ntype = 'rigid'\nnodes = [3, 4]\nheight = 'h'\n"
            "[ground]\nnodes = [1]\n[input]\nnode = 3\n[output]\nnode = 4\n")
    m = mech_from(tmp_path, body, timoshenko=True)
    (u,) = m.assemble({}).solve({(3, 0): 1.0})
    C = hinge_compliance(R, t, B, E, NU)
    cyc = C[1, 1] - R**2 * C[2, 2]
    a, L = 3e-3, 6e-3
    expected = (cyc + L * a * C[2, 2]) / (cyc + a**2 * C[2, 2])
    assert expected == pytest.approx(1.9784, abs=2e-4)
    assert u[0, m.dof(4, 0)] / u[0, m.dof(3, 0)] == pytest.approx(expected, rel=2e-3)


def test_undefined_node_and_mechanism_mode_named(tmp_path):
    with pytest.raises(InputError, match="node 9"):
        mech_from(tmp_path, "[parameters]\nt = 1e-3\nb = 1e-2\n[nodes]\n1 = ['0', '0']\n"
                  "2 = ['0', '1e-2']\n" + beam(1, 9) + "[ground]\nnodes = [1]\n[input]\n"
                  "node = 2\n[output]\nnode = 2\n")
    # a beam whose far node also hangs on a hinge-free pin: node 3 is connected by nothing
    m = mech_from(tmp_path, "[parameters]\nt = 1e-3\nb = 1e-2\n[nodes]\n1 = ['0', '0']\n"
                  "2 = ['0', '1e-2']\n3 = ['1e-2', '1e-2']\n" + beam(1, 2) +
                  "[ground]\nnodes = [1]\n[input]\nnode = 2\n[output]\nnode = 2\n")
    with pytest.raises(InputError, match="node 3 DOF"):
        m.assemble({}).solve({(2, 0): 1.0})


def test_unknown_parameter_and_negative_dimension(tmp_path):
    m = leaf_case(tmp_path)
    with pytest.raises(InputError, match="unknown parameter"):
        m.assemble({"colour": 1.0})
    with pytest.raises(InputError, match="must be positive"):
        m.assemble({"t": -1e-3})


def test_batch_equals_single(tmp_path):
    m = leaf_case(tmp_path, n_el=2)
    ts = np.array([0.3e-3, 0.4e-3, 0.5e-3])
    (ub,) = m.assemble({"t": ts}).solve({(3, 0): 1.0})
    for k, t in enumerate(ts):
        (u1,) = m.assemble({"t": t}).solve({(3, 0): 1.0})
        assert ub[k] == pytest.approx(u1[0], rel=1e-12)


LEAF = ("[parameters]\nL = 4.6e-3\nt = 0.4e-3\nb = 1e-2\n[nodes]\n1 = ['0', '0']\n"
        "2 = ['0', 'L']\n" + beam(1, 2) + "[ground]\nnodes = [1]\n[input]\nnode = 2\n"
        "[output]\nnode = 2\n")


@pytest.mark.parametrize("old, new, field, found", [
    ("b = 1e-2", "b = 'abc'", "parameters.b", "expected a finite number, found 'abc'"),
    ("thickness = 't'", "thickness = 'tt'", r"elements\[0\]\.thickness", r"\['tt'\]"),
    ("[input]\nnode = 2", "[input]\nnode = 2\nmoment_arm = 'arm'", "input.moment_arm",
     r"\['arm'\]"),
    ("[output]", "[masses]\n2 = 'm_tool'\n[output]", "masses.2", r"\['m_tool'\]"),
    ("2 = ['0', 'L']", "two = ['0', 'L']", "nodes.two", "expected an integer node id"),
    ("2 = ['0', 'L']", "2 = ['0']", "nodes.2", "expected a list of 2 items"),
    ("nodes = [1, 2]", "nodes = [1, 'x']", r"elements\[0\]\.nodes", "integer node id"),
    ("nodes = [1]\n[input]", "nodes = 1\n[input]", "ground.nodes", "expected a list"),
    ("b = 1e-2\n", "", "parameters", "missing key 'b'"),
])
def test_load_checks_every_field(tmp_path, old, new, field, found):
    """Every bad value is an InputError at load time naming the file and the field: a
    non-numeric parameter was a bare ValueError, and unknown names in element sizes, masses
    and the moment arm surfaced only when the mechanism was first assembled."""
    assert old in LEAF
    with pytest.raises(InputError, match=rf"m\.toml: {field}: .*{found}"):
        mech_from(tmp_path, LEAF.replace(old, new, 1))


@pytest.mark.parametrize("old, new, field", [
    (f"E = {E}\n", "", "material: missing key 'E'"),
    (f"E = {E}", "E = 'steel'", "material.E: expected a finite number, found 'steel'"),
])
def test_load_checks_the_material(tmp_path, old, new, field):
    """The material is read at assembly: a missing E was a raw KeyError there."""
    p = tmp_path / "m.toml"
    text = (f"name = 'check'\n[material]\nE = {E}\nnu = {NU}\nrho = {RHO}\n" + LEAF)
    p.write_text(text.replace(old, new, 1))
    with pytest.raises(InputError, match=rf"m\.toml: {field}"):
        load_mechanism(p)


def test_hinge_correction_is_a_flag_per_design(tmp_path):
    """A grounded hinge under a unit tip moment rotates by c_tt: the analytical value for a
    design with hinge_correction = 0 and c_tt / (0.9973 - 0.3693 r + 0.1490 r^2), r = t/R (the
    FE calibration of shared/notes/mechanism-model.md Sec. 1.2), for one with 1, each in the
    same batch (one non-zero value used to switch every design to the correction). A fraction
    is refused: the parameter is a flag, not a weight."""
    R, t = 1.3e-3, 0.4e-3
    body = (f"[parameters]\nR = {R}\nt = {t}\nb = {B}\nhinge_correction = 0.0\n[nodes]\n"
            "1 = ['0', '0']\n2 = ['2*R', '0']\n[[elements]]\ntype = 'hinge'\nnodes = [1, 2]\n"
            "radius = 'R'\nthickness = 't'\n[ground]\nnodes = [1]\n[input]\nnode = 2\n"
            "[output]\nnode = 2\n")
    m = mech_from(tmp_path, body, timoshenko=True)
    ctt = hinge_compliance(R, t, B, E, NU)[2, 2]
    r = t / R
    factor = 1 / (0.9973 - 0.3693 * r + 0.1490 * r**2)
    (u,) = m.assemble({"hinge_correction": np.array([0.0, 1.0, 0.0])}).solve({(2, 2): 1.0})
    theta = u[:, m.dof(2, 2)]
    assert theta == pytest.approx([ctt, ctt * factor, ctt], rel=1e-9)
    with pytest.raises(InputError, match="hinge_correction: expected 0 .* or 1 .*found 0.5"):
        m.assemble({"hinge_correction": np.array([0.0, 0.5])})
