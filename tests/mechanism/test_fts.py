"""FTS template at Table I and the optimisation (issue #6; FTS paper Sec. II, Tables I-II)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fts_tool.errors import InputError
from fts_tool.mechanism.optimize import (
    EQ3_PRINTED_UNITS,
    OptimizeConfig,
    load_config,
    objective,
    optimize_design,
    predicted_plant,
    tolerance_study,
)
from fts_tool.mechanism.performance import (
    eq3_stroke,
    evaluate,
    goodman_safety_factor,
    pea_spring_stroke,
)

from ..conftest import run_fts


@pytest.fixture(scope="module")
def cfg():
    return OptimizeConfig()


@pytest.fixture(scope="module")
def table1(cfg):
    return evaluate(cfg.mechanism(), cfg.design, cfg.actuator, cfg.fatigue)


def test_second_mode_far_above_first(table1):
    """Sec. II-B calls the second mode 'much higher' than the first: f2 > 3 f1 holds. (Its
    17 kHz does not reproduce: tests/mechanism/test_calibration.py says why.)"""
    assert table1.first("f2_hz") > 3 * table1.first("f1_hz")


def test_goodman_eq4():
    """Eq. 4 with sigma_m = 340 MPa, K_f = 1.4, sigma_u = 1274, sigma_e = 700 MPa: 1.898."""
    assert float(goodman_safety_factor(340e6)) == pytest.approx(1.898, abs=5e-4)


def _pea_spring_solve(cfg, along_pea_axis: bool):
    """Independent static solve of the assembled mechanism with the PEA as a spring k_p of
    free stroke d_o acting along d (its line of action x + l18 theta at node 18, or x only):
    (K + k_p d d^T) u = k_p d_o d. Returns (output x displacement, d^T K^-1 d, u_x4 per unit
    load along d)."""
    mech = cfg.mechanism()
    asm = mech.assemble(cfg.design)
    free, kff, _ = asm.reduced()
    arm = float(np.asarray(mech.input_moment_arm(asm.params)).ravel()[0])
    d = np.zeros(asm.K.shape[1])
    d[mech.dof(mech.input_node, 0)] = 1.0
    if along_pea_axis:
        d[mech.dof(mech.input_node, 2)] = arm
    kp, d0 = cfg.actuator.stiffness_n_per_m, cfg.actuator.free_stroke_m
    df = d[free]
    u = np.zeros(asm.K.shape[1])
    u[free] = np.linalg.solve(kff[0] + kp * np.outer(df, df), kp * d0 * df)
    unit = np.zeros(asm.K.shape[1])
    unit[free] = np.linalg.solve(kff[0], df)
    out = mech.dof(mech.output_node, 0)
    return u[out], float(d @ unit), unit[out]


def test_eq3_stroke_is_the_pea_spring_in_series(cfg):
    """Eq. 3's stroke term s = k_p d_o A_r/(k_p + k_in) is exactly the static solve with the
    PEA as a spring in series with the mechanism when k_in and A_r are taken along the PEA's
    line of action (Sherman-Morrison); checked to 1e-9 against a direct solve."""
    s_solve, compliance, u4 = _pea_spring_solve(cfg, along_pea_axis=True)
    kp, d0 = cfg.actuator.stiffness_n_per_m, cfg.actuator.free_stroke_m
    k_line, a_line = 1 / compliance, u4 / compliance
    assert kp * d0 * a_line / (kp + k_line) == pytest.approx(s_solve, rel=1e-9)


def test_stroke_uses_the_papers_k_in_and_a_r(table1, cfg):
    """fts evaluates Eq. 3 with the paper's definitions (k_in = 1/u_x,18 and A_r = u_x,4/u_x,18
    under F_18 = [1, 0, l18]), computed here by an independent solve; that 1-DOF reading is
    5 % below the PEA-spring solve above (the PEA works along x + l18 theta, not x): the gap
    is reported in docs/reproduction.md, not hidden."""
    mech = cfg.mechanism()
    asm = mech.assemble(cfg.design)
    free, kff, _ = asm.reduced()
    arm = float(np.asarray(mech.input_moment_arm(asm.params)).ravel()[0])
    f = np.zeros(asm.K.shape[1])
    f[mech.dof(mech.input_node, 0)] = 1.0
    f[mech.dof(mech.input_node, 2)] = arm
    u = np.zeros(asm.K.shape[1])
    u[free] = np.linalg.solve(kff[0], f[free])
    x_in, x4 = u[mech.dof(mech.input_node, 0)], u[mech.dof(mech.output_node, 0)]
    kp, d0 = cfg.actuator.stiffness_n_per_m, cfg.actuator.free_stroke_m
    expected = kp * d0 * (x4 / x_in) / (kp + 1 / x_in)
    assert float(table1.first("stroke_m")) == pytest.approx(expected, rel=1e-9)
    s_solve, _, _ = _pea_spring_solve(cfg, along_pea_axis=True)
    assert 0.93 < float(table1.first("stroke_m")) / s_solve < 0.96


def test_eq3_stroke_closed_form():
    """Eq. 3's stroke term on Table II's analytical k_in, A_r: 100 * 15 * 1.91 / (100 + 28.32)
    um = 22.33 um, and on its FEA column 100 * 15 * 1.81 / 129.12 = 21.03 um; with the paper's
    eps = 1.1013 um/V the stroke at 10 V is 11 um, and the paper measured 18 um: its own
    figures disagree (docs/reproduction.md)."""
    assert float(eq3_stroke(28.32e6, 1.91)) == pytest.approx(100 * 15 * 1.91 / 128.32 * 1e-6,
                                                             rel=1e-12)
    assert float(eq3_stroke(29.12e6, 1.81)) == pytest.approx(21.03e-6, rel=1e-3)
    assert 1.1013e-6 * 10 < 18e-6 < float(eq3_stroke(29.12e6, 1.81))


def test_pea_spring_stroke_is_the_independent_solve(cfg):
    """The library's PEA-spring solve equals this file's independent one, and is 5-7 % above
    Eq. 3's one-DOF reading at Table I."""
    s_solve, _, _ = _pea_spring_solve(cfg, along_pea_axis=True)
    s = pea_spring_stroke(cfg.mechanism(), cfg.design, cfg.actuator)
    assert s == pytest.approx(s_solve, rel=1e-12)


def test_predicted_plant_tau_and_zeta_are_inputs(table1, cfg):
    """Eq. 8 before hardware: f0 = f1 and eps = stroke / (10 V command) are computed, but
    tau = R_a C_p and zeta are whatever the actuator says (R_a = 48 Ohm was chosen to give the
    identified 1.5e-4 s; zeta is the identified 0.008): doubling R_a doubles tau."""
    from dataclasses import replace

    pp = predicted_plant(table1, cfg.actuator)
    a = cfg.actuator
    assert pp["f0_hz"] == pytest.approx(float(table1.first("f1_hz")), rel=1e-12)
    assert pp["gain"] == pytest.approx(float(table1.first("stroke_m")) / 10.0, rel=1e-12)
    assert pp["tau_s"] == pytest.approx(a.amplifier_resistance_ohm * a.capacitance_f, rel=1e-12)
    assert pp["zeta"] == a.damping_ratio
    a2 = replace(a, amplifier_resistance_ohm=2 * a.amplifier_resistance_ohm, damping_ratio=0.02)
    pp2 = predicted_plant(table1, a2)
    assert pp2["tau_s"] == pytest.approx(2 * pp["tau_s"]) and pp2["zeta"] == 0.02


def test_eq3_as_printed(table1, cfg):
    """The un-normalised reading of Eq. 3 in the units its targets are stated in:
    O = 2.8 |s/um - 30| + |k_out/(N/um) - 10| + 2 |f/kHz - 3.5|, computed here by hand."""
    from dataclasses import replace

    printed = replace(cfg, term_scales=dict(EQ3_PRINTED_UNITS))
    s = float(table1.first("stroke_m")) * 1e6
    k = float(table1.first("k_out_n_per_m")) * 1e-6
    f = float(table1.first("f1_hz")) * 1e-3
    expected = 2.8 * abs(s - 30) + abs(k - 10) + 2 * abs(f - 3.5)
    assert float(objective(table1, printed)[0][0]) == pytest.approx(expected, rel=1e-12)
    normalised = 2.8 * abs(s - 30) / 30 + abs(k - 10) / 10 + 2 * abs(f - 3.5) / 3.5
    assert float(objective(table1, cfg)[0][0]) == pytest.approx(normalised, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("printed", [False, True])
def test_eq3_optima_sit_on_the_bounds(cfg, printed):
    """docs/reproduction.md: the DE optimum of either reading of Eq. 3 is not Table I and
    sits on fts's bounds (R, t_c and t_s at their lower bounds, l_s at its upper one), so the
    bounds choose it; in fts's reading the S_f >= 1.5 constraint is active."""
    from dataclasses import replace

    c = replace(cfg, term_scales=dict(EQ3_PRINTED_UNITS)) if printed else cfg
    opt = optimize_design(c, seed=0)

    def frac(k):
        lo, hi = c.bounds[k]
        return (opt.design[k] - lo) / (hi - lo)

    assert all(frac(k) < 0.01 for k in ("R", "t_c", "t_s"))
    assert frac("l_s") > 0.99
    o_table1 = float(objective(evaluate(c.mechanism(), c.design, c.actuator, c.fatigue), c)[0][0])
    assert opt.objective < 0.6 * o_table1
    if not printed:
        assert float(opt.performance.first("fatigue_safety_factor")) == pytest.approx(1.5,
                                                                                      abs=0.01)


@pytest.mark.slow
def test_optimisation_is_reproducible(cfg):
    again = optimize_design(cfg, seed=0, maxiter=20)
    first = optimize_design(cfg, seed=0, maxiter=20)
    assert again.design == first.design


@pytest.mark.parametrize("printed", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_de_finds_the_optimum_of_a_reduced_problem(cfg, printed):
    """A test that can fail: with every dimension but R pinned (bounds of relative width
    1e-9), the DE optimum must equal the minimum of a dense, independent scan of the same
    penalised Eq. 3 objective over R, in fts's normalised reading and in the un-normalised one
    as printed."""
    from dataclasses import replace

    from fts_tool.mechanism.optimize import _penalty

    base = replace(cfg, term_scales=dict(EQ3_PRINTED_UNITS)) if printed else cfg
    pinned = {k: (v, v * (1 + 1e-9)) for k, v in base.design.items()}
    pinned["R"] = (0.8e-3, 2.0e-3)
    reduced = replace(base, bounds=pinned)
    res = optimize_design(reduced, seed=1, maxiter=80, popsize=6)
    R = np.linspace(0.8e-3, 2.0e-3, 4001)
    vals = {k: np.full(R.size, v) for k, v in base.design.items()}
    vals["R"] = R
    perf = evaluate(base.mechanism(), vals, base.actuator, base.fatigue)
    scan = objective(perf, base)[0] + _penalty(perf, vals, base)
    best = float(np.min(scan))
    assert res.objective == pytest.approx(best, rel=2e-3)
    assert res.design["R"] == pytest.approx(float(R[np.argmin(scan)]), rel=5e-3)


def test_tolerance_study(cfg):
    """Thin hinges: stiffness ~ t^2.5, so +/-10 um on a 0.4 mm hinge moves k_in by a few %."""
    t = tolerance_study(cfg, cfg.design, 10e-6, samples=300)
    assert 0.005 < t.k_in_n_per_m.rel_std < 0.1
    assert t.f1_hz.p5 < t.f1_hz.mean < t.f1_hz.p95


def test_config_errors(tmp_path: Path):
    p = tmp_path / "c.toml"
    p.write_text("[targets]\nstroke = 1\n")
    with pytest.raises(InputError, match="valid: stroke_m"):
        load_config(p)
    p.write_text("[bounds]\nR = [2e-3, 1e-3]\n")
    with pytest.raises(InputError, match="lower < upper"):
        load_config(p)
    p.write_text("[design]\nt_c = 0.1e-3\n")
    with pytest.raises(InputError, match="minimum feature"):
        load_config(p)
    p.write_text("[design]\nl_p = -1e-3\n")
    with pytest.raises(InputError, match="positive"):
        load_config(p)
    p.write_text("[template]\nname = 'fts_zhu2019'\nwidth = 1e-2\n")
    with pytest.raises(InputError, match="unknown template parameter"):
        load_config(p).mechanism()


def test_cli_evaluate_and_chain_to_tune(tmp_path: Path):
    out = tmp_path / "mechanism.json"
    r = run_fts("optimize", "--evaluate", "-o", str(out), "--plant-out",
                str(tmp_path / "plant.json"), "--plot-mode", str(tmp_path / "mode.png"))
    assert r.code == 0, r.stderr
    m = json.loads(out.read_text())
    assert m["schema"] == "fts.mechanism/2" and m["optimizer"] is None
    cfg = OptimizeConfig()
    lib = evaluate(cfg.mechanism(), cfg.design, cfg.actuator, cfg.fatigue)
    assert m["performance"]["k_in_n_per_m"] == pytest.approx(float(lib.first("k_in_n_per_m")),
                                                             rel=1e-12)
    assert m["predicted_plant"]["model"]["params"]["f0_hz"] == pytest.approx(
        m["performance"]["f1_hz"])
    r = run_fts("tune", str(out), "-q", "--no-dob", "--no-ff", "--crossover-hz", "300",
                "-o", str(tmp_path / "c.json"))
    assert r.code == 0, r.stderr
    r = run_fts("optimize", "--plot", str(tmp_path / "x.png"), "--evaluate", "-o",
                str(tmp_path / "m2.json"))
    assert r.code == 2 and "--evaluate" in r.stderr and not (tmp_path / "m2.json").exists()
    assert r.stderr.count("\n") == 1


def test_cli_bad_config_exit_2(tmp_path: Path):
    p = tmp_path / "c.toml"
    p.write_text("[weights]\nspeed = 1\n")
    r = run_fts("optimize", str(p), "-o", str(tmp_path / "m.json"))
    assert r.code == 2 and r.stderr.count("\n") == 1 and "stroke, k_out, f" in r.stderr
