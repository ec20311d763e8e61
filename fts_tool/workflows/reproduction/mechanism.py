"""Mechanism rows (FTS paper Sec. II, Tables I-II, Eqs. 3-4): the calibration they rest on,
what it fitted, the comparisons it did not fit (with the 2D FE as an independent witness),
the stroke, the stress and the optimum of Eq. 3."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from .table import Row, Section, pct, sci

__all__ = ["mechanism_sections", "TABLE2_ANALYTIC", "TABLE2_FEA"]

# Table II of the FTS paper (SI)
TABLE2_ANALYTIC = {"k_in_n_per_m": 28.32e6, "k_out_n_per_m": 4.63e6, "f1_hz": 2949.0,
                   "amplification": 1.91}
TABLE2_FEA = {"k_in_n_per_m": 29.12e6, "k_out_n_per_m": 6.06e6, "f1_hz": 3321.0,
              "amplification": 1.81}
F2_FEA_HZ = 17e3  # Sec. II-B
SIGMA_FEA_PA = 340e6  # Sec. II-B, 15 um at the input
STROKE_MEASURED_M = 18e-6  # Sec. IV-A, 0-10 V
EPS_IDENTIFIED_M_PER_V = 1.1013e-6  # Eq. 19
F0_IDENTIFIED_HZ = 3215.0
TAU_IDENTIFIED_S, ZETA_IDENTIFIED = 1.5e-4, 0.008
T_CAL = "`tests/mechanism/test_calibration.py`"
T_FTS = "`tests/mechanism/test_fts.py`"
T_FE = "`tests/mechanism/test_fe.py` (slow)"
KEYS = ("k_in_n_per_m", "k_out_n_per_m", "f1_hz", "amplification")
LABELS = {"k_in_n_per_m": "k_in", "k_out_n_per_m": "k_out", "f1_hz": "f_o",
          "amplification": "A_r"}


def _mm(x: float) -> str:
    return f"{x * 1e3:.4g}"


def _res(r: float) -> str:
    return "0.00 %" if abs(100 * r) < 0.005 else f"{100 * r:+.2f} %".replace("-", "−")


def _fmt4(v: dict[str, float]) -> str:
    return (f"{v['k_in_n_per_m'] / 1e6:.2f} N/µm, {v['k_out_n_per_m'] / 1e6:.2f} N/µm, "
            f"{v['f1_hz']:.0f} Hz, {v['amplification']:.3f}")


def _calibration(cfg: Any) -> dict[str, Any]:
    """The bounded fit, two exact fits with the bounds relaxed (w_e pinned), the template."""
    from ...mechanism.calibration import RELAXED_BOUNDS, calibrate
    from ...mechanism.performance import evaluate

    mech = cfg.mechanism()
    template = {n: float(mech.parameters[n]) for n in ("b", "t_bar", "h_e", "l_arm", "w_e")}
    tp = evaluate(mech, cfg.design, cfg.actuator, cfg.fatigue)
    fits = {"bounded": calibrate(cfg)}
    for w_e in (4e-3, 12e-3):
        fits[f"w_e = {w_e * 1e3:g} mm"] = calibrate(cfg, bounds=RELAXED_BOUNDS,
                                                    pinned={"w_e": w_e})
    return {"template": template, "template_perf": tp, "fits": fits}


def _calibration_text(cal: dict[str, Any]) -> str:
    from ...mechanism.calibration import BOUNDS, NAMES, RELAXED_BOUNDS

    fits = cal["fits"]
    heads = ["template default", "least-squares fit within the bounds"] + [
        f"exact fit, bounds relaxed, {k}" for k in fits if k != "bounded"]
    lines = ["| parameter | bounds (mm) | " + " | ".join(heads) + " |",
             "|---" * (2 + len(heads)) + "|"]
    for n in NAMES:
        lo, hi = BOUNDS[n]
        cells = [_mm(cal["template"][n])]
        for k, c in fits.items():
            mark = " (at its bound)" if n in c.at_bounds else ""
            pinned = " (pinned)" if k != "bounded" and n == "w_e" else ""
            cells.append(_mm(c.values[n]) + mark + pinned)
        lines.append(f"| {n} (mm) | {_mm(lo)}–{_mm(hi)} | " + " | ".join(cells) + " |")
    tp = cal["template_perf"]
    res = [", ".join(pct(float(tp.first(k)), v, 2) for k, v in TABLE2_ANALYTIC.items())]
    res += [", ".join(_res(c.residuals[k]) for k in TABLE2_ANALYTIC) for c in fits.values()]
    lines.append("| residual on k_in, k_out, f_o, A_r | | " + " | ".join(res) + " |")
    nf = [f"{float(tp.first('f2_hz')) / 1e3:.2f} kHz, {float(tp.first('max_stress_pa')) / 1e6:.0f}"
          " MPa"] + [f"{float(c.performance.first('f2_hz')) / 1e3:.2f} kHz, "
                     f"{float(c.performance.first('max_stress_pa')) / 1e6:.0f} MPa"
                     for c in fits.values()]
    lines.append("| not fitted: f2, max stress | | " + " | ".join(nf) + " |")
    relaxed = [c for k, c in fits.items() if k != "bounded"]
    mass = [c.values["h_e"] * c.values["w_e"] * 1e6 for c in relaxed]
    wide = ", ".join(f"{n} {_mm(RELAXED_BOUNDS[n][0])}–{_mm(RELAXED_BOUNDS[n][1])}"
                     for n in NAMES)
    at = ", ".join(fits["bounded"].at_bounds)
    return f"""### The calibration these rows rest on

The paper's Fig. 1(b) is not in the text we have, and the paper does not state the out-of-plane
thickness b, the linkage-bar thickness t_bar, the end-effector's height h_e and length w_e or
the input-arm length l_arm. The template reads the topology from the description
(shared/notes/mechanism-model.md Sec. 4) and its five unstated dimensions were **fitted** by
least squares on the log-ratios to the four numbers of Table II's analytical column (28.32
N/µm, 4.63 N/µm, 2949 Hz, 1.91), then rounded into the template
(`fts_tool/mechanism/calibration.py`; `benchmarks/calibrate_mechanism.py` prints it):

{chr(10).join(lines)}

- Within the bounds, {at} end at a bound, and the bounds set the residual: relaxed
  ({wide} mm), the fit is exact.
- The fit is not unique: the end-effector enters through its mass only (h_e · w_e =
  {mass[0]:.2f} and {mass[1]:.2f} mm² in the two exact fits), so w_e can be pinned anywhere and
  the other four fit Table II exactly.
- So k_in, k_out, f_o and A_r at Table I agree with Table II by construction (rows marked
  *calibrated*). The comparisons below that were not fitted disagree. f2 and the stress, which
  were not fitted, barely move across the fits: they are what this topology reading predicts,
  not an accident of the non-unique parameters.
"""


def _table2_rows(p: Any) -> list[Row]:
    fit = "fitted: b, t_bar, h_e, l_arm, w_e to Table II's analytical column (calibration above)"
    names = {"k_in_n_per_m": ("k_in (Table II, analytical)", 1e-6, "N/µm", 2),
             "k_out_n_per_m": ("k_out (Table II, analytical)", 1e-6, "N/µm", 2),
             "f1_hz": ("f_o (Table II, analytical)", 1.0, "Hz", 0),
             "amplification": ("A_r (Table II, analytical)", 1.0, "", 3)}
    rows = []
    for k, (q, sc, unit, d) in names.items():
        v = float(p.first(k))
        note = "; the mechanism alone (no tool or PEA mass), as Table II" if k == "f1_hz" else ""
        rows.append(Row(q, f"{TABLE2_ANALYTIC[k] * sc:.{d}f} {unit}".strip(),
                        f"{v * sc:.{d}f} {unit} ({pct(v, TABLE2_ANALYTIC[k])})".strip(),
                        "calibrated", fit + note, T_CAL))
    return rows


def _fe_witness(cfg: Any) -> dict[str, Any]:
    from ...mechanism.fe import mechanism_fe, require_fe

    require_fe()
    mech = cfg.mechanism()
    return {plane: mechanism_fe(mech, cfg.design, plane=plane,
                                free_stroke_m=cfg.actuator.free_stroke_m)
            for plane in ("stress", "strain")}


def _unfitted_rows(p: Any, fe: dict[str, Any]) -> list[Row]:
    mat = {k: float(p.first(k)) for k in KEYS}
    own = ", ".join(pct(TABLE2_ANALYTIC[k], TABLE2_FEA[k]) for k in KEYS)
    kin_a, kin_f = TABLE2_ANALYTIC["k_in_n_per_m"], TABLE2_FEA["k_in_n_per_m"]
    gaps = ", ".join(f"{LABELS[k]} {pct(mat[k], TABLE2_FEA[k], 0)}" for k in KEYS)
    fs, fn = fe["stress"], fe["strain"]

    def two(k: str, sc: float, d: int) -> str:
        return f"{getattr(fs, k) * sc:.{d}f} / {getattr(fn, k) * sc:.{d}f}"

    fe_vs_mat = max(abs(getattr(f, k) / mat[k] - 1) for f in (fs, fn) for k in KEYS)
    fe_fea = ", ".join(f"{pct(getattr(fs, k), TABLE2_FEA[k], 0)} / "
                       f"{pct(getattr(fn, k), TABLE2_FEA[k], 0)}"
                       for k in ("k_out_n_per_m", "f1_hz"))
    return [
        Row("Table II, FEA column: k_in, k_out, f_o, A_r", "29.12 N/µm, 6.06 N/µm, 3321 Hz, "
            "1.81", f"{_fmt4(mat)} ({gaps})", "does not reproduce",
            f"not fitted: the model was fitted to the analytical column, which the paper's own "
            f"Table II puts {own} from its FEA (its error row prints 3.06 % for k_in, where the "
            f"two columns give {pct(kin_f, kin_a)} or {pct(kin_a, kin_f)}); the 2D FE of the "
            "same geometry (next row) sits with the matrix model, not with the paper's FEA, so "
            "the gap is the geometry (Fig. 1(b) is not in the text), not the matrix method",
            T_FE),
        Row("2D FE of fts's geometry (plane stress / plane strain): k_in, k_out, f_o, A_r",
            "FEA: 29.12 N/µm, 6.06 N/µm, 3321 Hz, 1.81",
            f"{two('k_in_n_per_m', 1e-6, 1)} N/µm, {two('k_out_n_per_m', 1e-6, 2)} N/µm, "
            f"{two('f1_hz', 1, 0)} Hz, {two('amplification', 1, 3)}", "does not reproduce",
            f"an independent method (gmsh + scikit-fem, P2, {fs.nodes} nodes) on the same "
            f"geometry: within {100 * fe_vs_mat:.0f} % of the matrix model on all four, while "
            f"k_out and f_o stay {fe_fea} off the paper's FEA; the paper's FEA is of another "
            "geometry", T_FE),
    ]


def _bar_through(mech: Any, node: int) -> list[str]:
    """The chain of beams (a bar) that reaches ``node``: the beams there and the beams joined
    to them beam to beam."""
    names: list[str] = []
    frontier = [node]
    seen = {node}
    while frontier:
        n = frontier.pop()
        for e in mech.elements:
            if e.kind == "beam" and n in (e.i, e.j) and e.name not in names:
                names.append(e.name)
                other = e.j if n == e.i else e.i
                if other not in seen:
                    seen.add(other)
                    frontier.append(other)
    return sorted(names)


def _mode2_row(cfg: Any, p: Any, fe: dict[str, Any]) -> Row:
    from ...mechanism.performance import evaluate

    mech = cfg.mechanism()
    ps = evaluate(mech, cfg.design, cfg.actuator, cfg.fatigue, with_shapes=True)
    assert ps.mode_shapes is not None
    theta = np.abs(ps.mode_shapes[0][2::3, 1])
    node = mech.order[int(np.argmax(theta))]
    bar = _bar_through(mech, node)
    d = cfg.design
    thick = {**d, "t_bar": 2 * d["R"] + d["t_c"]}
    pt = evaluate(mech, thick, cfg.actuator, cfg.fatigue)
    f2 = float(p.first("f2_hz"))
    return Row(
        "second mode", "17 kHz (FEA)", f"{f2 / 1e3:.1f} kHz ({pct(f2, F2_FEA_HZ, 0)}); 2D FE "
        f"{fe['stress'].f2_hz / 1e3:.1f} / {fe['strain'].f2_hz / 1e3:.1f} kHz",
        "does not reproduce",
        f"mode 2 bends the lever bar ({' and '.join(bar)}; its largest rotation is at node "
        f"{node}); the calibration reaches A_r = 1.91 by thinning that bar to "
        f"{mech.parameters['t_bar'] * 1e3:.2f} mm; with the bar as thick as the hinge blocks "
        f"(2R + t_c = {thick['t_bar'] * 1e3:.1f} mm) f2 = "
        f"{float(pt.first('f2_hz')) / 1e3:.1f} kHz, near the paper's 17 kHz, but A_r = "
        f"{float(pt.first('amplification')):.2f}: in this topology reading A_r and f2 cannot "
        "both match", T_CAL)


def _stroke_rows(cfg: Any, p: Any) -> list[Row]:
    from ...mechanism.performance import eq3_stroke, pea_spring_stroke

    s = float(p.first("stroke_m"))
    s_an = float(eq3_stroke(TABLE2_ANALYTIC["k_in_n_per_m"], TABLE2_ANALYTIC["amplification"],
                            cfg.actuator))
    s_fea = float(eq3_stroke(TABLE2_FEA["k_in_n_per_m"], TABLE2_FEA["amplification"],
                             cfg.actuator))
    volts = cfg.actuator.max_voltage_v / cfg.actuator.amplifier_gain
    s_pea = pea_spring_stroke(cfg.mechanism(), cfg.design, cfg.actuator)
    kp, d0 = cfg.actuator.stiffness_n_per_m, cfg.actuator.free_stroke_m
    return [
        Row("stroke, Eq. 3 term at Table I", f"Eq. 3 on Table II: {s_an * 1e6:.1f} µm "
            f"(analytical), {s_fea * 1e6:.1f} µm (FEA)", f"{s * 1e6:.1f} µm", "calibrated",
            f"follows from the fitted k_in and A_r (k_p = {kp / 1e6:.0f} N/µm, d_o = "
            f"{d0 * 1e6:.0f} µm)", T_FTS),
        Row("stroke, measured (0–10 V)", "18 µm", f"{s * 1e6:.1f} µm "
            f"({pct(s, STROKE_MEASURED_M, 0)})", "does not reproduce",
            f"the paper's own figures disagree: Eq. 3 on its Table II gives {s_an * 1e6:.1f} / "
            f"{s_fea * 1e6:.1f} µm and its identified ε = 1.1013 µm/V gives "
            f"{EPS_IDENTIFIED_M_PER_V * volts * 1e6:.1f} µm at {volts:.0f} V; neither predicts "
            "the measured 18 µm, and fts found no reading that does", T_FTS),
        Row("Eq. 3's one-DOF stroke vs a static solve of Eq. 1 with the PEA as a spring",
            "Eq. 3 with k_in = 1/δ_x,18, A_r = δ_x,4/δ_x,18 under F_18 = [1, 0, l18]",
            f"{s * 1e6:.1f} µm (Eq. 3) vs {s_pea * 1e6:.1f} µm (solve), {pct(s, s_pea)}",
            "does not reproduce", "the PEA works along its line of action, x + l18·θ at node "
            "18, while Eq. 3's k_in and A_r are taken along x; taken along that line, Eq. 3 "
            "equals the solve to 1e-9 (Sherman–Morrison), so the gap is the moment arm of "
            "F_18 (l18 from fts's reading of the geometry)", T_FTS),
    ]


def _stress_rows(p: Any, fe: dict[str, Any], cal: dict[str, Any]) -> list[Row]:
    from ...mechanism.performance import goodman_safety_factor

    sig = float(p.first("max_stress_pa"))
    where = str(p.first("max_stress_element"))
    th = {pl: fe[pl].hinge_stress_pa[where] for pl in ("stress", "strain")}
    fam = [float(c.performance.first("max_stress_pa")) for c in cal["fits"].values()]
    peak = fe["stress"]
    return [
        Row("max stress, 15 µm at the input", "340 MPa (FEA)",
            f"{sig / 1e6:.0f} MPa ({where}, {pct(sig, SIGMA_FEA_PA, 0)}); 2D FE in the same "
            f"notch: {th['stress'] / 1e6:.0f} / {th['strain'] / 1e6:.0f} MPa",
            "does not reproduce",
            f"not a beam-theory artefact: the 2D FE resolves the notch and gives "
            f"{pct(th['stress'], sig, 0)} on the beam theory in the same throat, its peak "
            f"anywhere is {peak.max_von_mises_pa / 1e6:.0f} MPa (at the root of "
            f"{peak.max_von_mises_at.split(' at ')[0]}), "
            f"and across the calibrations the stress stays {min(fam) / 1e6:.0f}–"
            f"{max(fam) / 1e6:.0f} MPa; stress is linear in the imposed 15 µm, so 340 MPa needs "
            f"{SIGMA_FEA_PA / th['stress']:.1f}× the strain this geometry gives: another "
            "geometry or load case (the paper gives neither its FEA geometry nor its mesh)",
            T_FE),
        Row("S_f (Eq. 4) from σ_m = 340 MPa", "≈ 1.9",
            f"{float(goodman_safety_factor(SIGMA_FEA_PA)):.3f}", "reproduced",
            f"with fts's own {sig / 1e6:.0f} MPa, S_f = "
            f"{float(p.first('fatigue_safety_factor')):.2f}",
            T_FTS),
    ]


def _at_bounds(design: dict[str, float], cfg: Any) -> str:
    out = []
    for k, v in design.items():
        lo, hi = cfg.bounds[k]
        if (v - lo) <= 0.01 * (hi - lo):
            out.append(f"{k} lower")
        elif (hi - v) <= 0.01 * (hi - lo):
            out.append(f"{k} upper")
    return ", ".join(out)


def _design_text(d: dict[str, float]) -> str:
    return ", ".join(f"α = {v:.3f}" if k == "alpha" else f"{k} = {v * 1e3:.2f} mm"
                     for k, v in d.items())


def _optimum_rows(cfg: Any, p: Any) -> list[Row]:
    from ...mechanism.optimize import EQ3_PRINTED_UNITS, objective, optimize_design

    rows = []
    readings = {"fts's reading (normalised terms, S_f ≥ 1.5, fts's bounds)": cfg,
                "Eq. 3 as printed: un-normalised, in µm, N/µm and kHz (fts's constraints and "
                "bounds)": replace(cfg, term_scales=dict(EQ3_PRINTED_UNITS))}
    for title, c in readings.items():
        opt = optimize_design(c, seed=0)
        o_t1 = float(objective(p, c)[0][0])
        sf = float(opt.performance.first("fatigue_safety_factor"))
        rows.append(Row(
            f"DE optimum of Eq. 3, {title}", "Table I is the paper's optimum",
            f"O = {opt.objective:.3f} at {_design_text(opt.design)} (S_f = {sf:.2f}); Table I "
            f"gives O = {o_t1:.3f}", "does not reproduce",
            f"the optimum sits on the bounds ({_at_bounds(opt.design, c)}), so the bounds choose "
            "it; the template matches Table II at Table I only because it was calibrated there, "
            "and nothing in it makes Table I optimal", T_FTS))
    return rows


def _eq3_differences(cfg: Any) -> str:
    b = ", ".join(f"{k} {cfg.bounds[k][0] * 1e3:g}–{cfg.bounds[k][1] * 1e3:g} mm"
                  if k != "alpha" else f"α {cfg.bounds[k][0]:g}–{cfg.bounds[k][1]:g}"
                  for k in cfg.bounds)
    c = cfg.constraints
    return f"""How fts's objective differs from Eq. 3 (each difference is fts's, not the paper's):

- **Normalisation.** fts divides each |term| by its target; Eq. 3 as printed adds a stroke in
  µm, a stiffness in N/µm and a frequency in Hz or kHz (the paper does not say which). The
  second optimum row above is the un-normalised reading in the units the targets are stated in
  (µm, N/µm, kHz); read in Hz, the frequency term would weigh 1000 times more.
- **Constraints.** fts penalises S_f < {c['fatigue_safety_factor_min']:g} (Eq. 4), notches
  with t_c/R > 0.9 and features thinner than {c['min_feature_m'] * 1e3:g} mm; the paper states
  no constraint and computes S_f ≈ 1.9 after the optimisation.
- **Bounds.** fts searches {b}; the paper gives none.
- **Solver and model.** scipy's differential evolution (seeded), not the paper's "improved
  DE"; fts's template, calibrated at Table I, not the prototype's model.
"""


def mechanism_sections() -> list[Section]:
    """The mechanism section (its calibration first) and the predicted-plant section.

    Evaluates the FTS template at Table I (``OptimizeConfig()``), re-runs the calibration fits
    and the 2D FE witness in plane stress and plane strain (this needs the extra ``fe``).

    Returns
    -------
    list of Section
        Two sections: "FTS paper (Zhu et al. 2019) — mechanism (Sec. II, Tables I–II)", with
        the calibration text before its rows (Table II, the unfitted comparisons, the second
        mode, the stroke, the stress, the optimum) and the Eq. 3 differences after them; and
        "FTS paper — plant predicted from the mechanism (Eq. 8)" (f0, gain, tau and zeta).

    Raises
    ------
    InputError
        From the FE witness: the optional extra ``fe`` (gmsh, scikit-fem) is missing.
    """
    from ...mechanism.optimize import OptimizeConfig
    from ...mechanism.performance import evaluate

    cfg = OptimizeConfig()
    p = evaluate(cfg.mechanism(), cfg.design, cfg.actuator, cfg.fatigue)
    cal = _calibration(cfg)
    fe = _fe_witness(cfg)
    rows = (_table2_rows(p) + _unfitted_rows(p, fe) + [_mode2_row(cfg, p, fe)]
            + _stroke_rows(cfg, p) + _stress_rows(p, fe, cal) + _optimum_rows(cfg, p))
    return [Section("FTS paper (Zhu et al. 2019) — mechanism (Sec. II, Tables I–II)", rows,
                    before=_calibration_text(cal), after=_eq3_differences(cfg)),
            Section("FTS paper — plant predicted from the mechanism (Eq. 8)",
                    _predicted_rows(cfg, p))]


def _predicted_rows(cfg: Any, p: Any) -> list[Row]:
    from ...mechanism.optimize import predicted_plant

    pp = predicted_plant(p, cfg.actuator)
    a = cfg.actuator
    volts = a.max_voltage_v / a.amplifier_gain
    return [
        Row("f0", "3215 Hz (identified)", f"{pp['f0_hz']:.0f} Hz "
            f"({pct(pp['f0_hz'], F0_IDENTIFIED_HZ)})", "does not reproduce",
            f"f0 is f1 of the calibrated mechanism, fitted to Table II's 2949 Hz, which the "
            f"paper itself puts {pct(TABLE2_ANALYTIC['f1_hz'], F0_IDENTIFIED_HZ)} from its "
            "measured 3215 Hz; tool and PEA masses (zero here, as in Table II) would lower it",
            "`tests/mechanism/test_fts.py`"),
        Row("ε (gain)", "1.1013 µm/V (identified)", f"{pp['gain'] * 1e6:.2f} µm/V "
            f"(×{pp['gain'] / EPS_IDENTIFIED_M_PER_V:.2f})", "does not reproduce",
            f"the Eq. 3 stroke per {volts:.0f} V command; the paper's own figures disagree: "
            f"{STROKE_MEASURED_M / volts * 1e6:.1f} µm/V from its measured 18 µm at "
            f"{volts:.0f} V, 1.10 from the 1 V identification sweep",
            "`tests/mechanism/test_fts.py`"),
        Row("τ, ζ", "1.5e-4 s, 0.008 (identified)", f"{sci(pp['tau_s'])} s, {pp['zeta']:g}",
            "calibrated", f"inputs taken from the identification, not predictions: R_a = "
            f"{a.amplifier_resistance_ohm:g} Ω is not in the paper and was chosen so that "
            f"R_a C_p (C_p = {a.capacitance_f * 1e6:g} µF, the PEA's datasheet value) matches "
            "the identified τ; ζ is set to the identified 0.008", T_FTS),
    ]
