"""Issues 24 and 29: fts tune on 30+ plants of its edge cases, every exit-0 design re-checked
independently on the loop its artefact exports.

Each case is a true plant (its sections, known to this script only), the artefact tune is
given (its model, or only an FRF of it), and tune's options. The run is the CLI (``fts tune``,
a subprocess: the wall time is what a user waits). An exit-0 design is re-checked on the
true plant by tests/verify/independent.py (numpy/scipy/python-control, no fts code): the
artefact's exported second-order sections, the exact ZOH plant with its delay (two augmented
matrix exponentials per period), crossings refined with brentq, stability from the spectral
radius of the closed loop's state matrix, for the feedback loop and the DOB's loop at the
plant input. It must meet the design's specs (GM, PM, lowest crossover, and |S| <= Ms when
the design bounded it): a design that exits 0 and breaks them is a failure of this benchmark.
Designs of the continuous loop are listed apart: tune warns when their exported loop breaks
the specs (issue 24), which this script checks it did.

Run: python benchmarks/tune_edge.py [--only NAME,...] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.verify.independent import recheck  # noqa: E402

TWO_PI = 2 * np.pi


def mode(f_hz: float, zeta: float, k: float = 1.0):
    w = TWO_PI * f_hz
    return ([k * w * w], [1.0, 2 * zeta * w, w * w])


def lag(f_hz: float):
    w = TWO_PI * f_hz
    return ([w], [1.0, w])


def expand(sections):
    num, den = np.ones(1), np.ones(1)
    for n, d in sections:
        num, den = np.polymul(num, n), np.polymul(den, d)
    return num.tolist(), den.tolist()


def collocated(freqs, gains, zeta, k):
    """sum_i k g_i w_1^2/(s^2 + 2 zeta w_i s + w_i^2) as one section (num, den)."""
    w1 = TWO_PI * freqs[0]
    num, den = np.zeros(1), np.ones(1)
    for f, g in zip(freqs, gains, strict=True):
        w = TWO_PI * f
        d = np.array([1.0, 2 * zeta * w, w * w])
        num = np.polyadd(np.polymul(num, d), np.polymul([k * g * w1 * w1], den))
        den = np.polymul(den, d)
    return [(num.tolist(), den.tolist())]


@dataclass
class Case:
    name: str
    sections: list
    options: list[str]
    delay_s: float = 0.0
    units: tuple[str, str] = ("V", "m")
    frf: tuple[float, float, int] | None = None  # FRF-only: (f_lo, f_hi, lines)
    modes_hz: tuple[float, ...] = ()
    expect: str = "any"  # "design", "refuse" (exit 1): what a correct tool does
    extra_plants: list = field(default_factory=list)  # (sections, delay) of a plant set


def _plant_json(c: Case, sections, delay: float) -> dict:
    units = {"input": c.units[0], "output": c.units[1]}
    if c.frf is None:
        num, den = expand(sections)
        return {"schema": "fts.plant/1", "units": units,
                "model": {"structure": "rational", "num": num, "den": den, "delay_s": delay}}
    f = np.geomspace(*c.frf[:2], int(c.frf[2]))
    s = TWO_PI * 1j * f
    h = np.ones(f.size, complex)
    for n, d in sections:
        h *= np.polyval(n, s) / np.polyval(d, s)
    h *= np.exp(-s * delay)
    return {"schema": "fts.plant/1", "units": units,
            "frf": {"freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}}


VC = [([2.5 / 0.012], [1.0, 0.0, 0.0]), mode(3400, 0.02), mode(5600, 0.015), mode(7900, 0.03)]
HDD = [([8.0 / 2.2e-6], [1.0, 0.0, 0.0]), mode(4200, 0.03), mode(6800, 0.02)]  # rad per A
NANO = [mode(700, 0.015, 1e-6), mode(2600, 0.01)]
PIEZO = [mode(2400, 0.012, 0.8e-6), lag(2500)]  # Eq. 8 form, tau = 64 us
FTS = [mode(3900, 0.006, 1.6e-6), lag(1200)]
FOPDT3 = [([1.0], np.poly([-1.0, -1.0, -1.0]).tolist())]

CASES = [
    # piezo stages and fast tool servos (Eq. 8 form) with delays, rates, options
    Case("piezo_zaxis_delay7", PIEZO, ["--sample-rate-hz", "20000", "--crossover-hz", "120"],
         delay_s=7 / 20e3, modes_hz=(2400,), expect="design"),
    Case("piezo_zaxis_m1", PIEZO, ["--sample-rate-hz", "20000", "--computation-delay-samples",
                                   "1", "--crossover-hz", "200"], modes_hz=(2400,),
         expect="design"),
    Case("fts_default", FTS, [], delay_s=2e-5, modes_hz=(3900,), expect="design"),
    Case("fts_zoh", FTS, ["--discretization", "zoh"], delay_s=2e-5, modes_hz=(3900,),
         expect="design"),
    Case("fts_two_notches", FTS, ["--notch-hz", "3900", "--notch-hz", "7000"], delay_s=2e-5,
         modes_hz=(3900, 7000), expect="design"),
    Case("fts_notch_at_mode", FTS, ["--notch-hz", "3900", "--crossover-hz", "700"],
         delay_s=2e-5, modes_hz=(3900,), expect="design"),
    Case("fts_dob_explicit_high", FTS, ["--dob-cutoff-hz", "2500"], delay_s=2e-5,
         modes_hz=(3900,), expect="refuse"),
    Case("fts_dob_explicit_ok", FTS, ["--dob-cutoff-hz", "150"], delay_s=2e-5,
         modes_hz=(3900,), expect="design"),
    Case("fts_continuous", FTS, ["--loop", "continuous", "--sample-rate-hz", "20000"],
         delay_s=2e-5, modes_hz=(3900,)),
    # nanopositioners
    Case("nano_crossover_autonotch", NANO, ["--objective", "crossover", "--auto-notch",
                                            "--crossover-hz", "100"], delay_s=1e-5,
         modes_hz=(700, 2600), expect="design"),
    Case("nano_two_notches", NANO, ["--notch-hz", "700", "--notch-hz", "2600",
                                    "--crossover-hz", "150"], delay_s=1e-5,
         modes_hz=(700, 2600), expect="design"),
    Case("nano_pid_infeasible", NANO, ["--crossover-hz", "300"], delay_s=1e-5,
         modes_hz=(700, 2600), expect="refuse"),
    Case("collocated2_25k_continuous", collocated((400, 1800), (1.0, 0.4), 0.01, 2e-6),
         ["--loop", "continuous", "--sample-rate-hz", "25000", "--no-dob", "--no-ff"],
         delay_s=1.5e-5, modes_hz=(400, 1800)),
    Case("collocated2_25k", collocated((400, 1800), (1.0, 0.4), 0.01, 2e-6),
         ["--sample-rate-hz", "25000"], delay_s=1.5e-5, modes_hz=(400, 1800),
         expect="design"),
    Case("collocated3_10hz", collocated((500, 2000, 6000), (1.0, 0.5, 0.25), 0.005, 1e-6),
         ["--crossover-hz", "10"], modes_hz=(500, 2000, 6000), expect="design"),
    Case("collocated3_10hz_b", collocated((300, 1500, 4500), (1.0, 0.5, 0.25), 0.002, 1e-6),
         ["--crossover-hz", "10"], modes_hz=(300, 1500, 4500), expect="design"),
    # voice coils and a hard-disk arm: double integrators with flexible modes
    Case("voice_coil_autonotch", VC, ["--auto-notch"], units=("A", "m"),
         modes_hz=(3400, 5600, 7900), expect="design"),
    Case("voice_coil_pid_500", VC, [], units=("A", "m"), modes_hz=(3400, 5600, 7900),
         expect="refuse"),
    Case("voice_coil_pid_50", VC, ["--crossover-hz", "50"], units=("A", "m"),
         modes_hz=(3400, 5600, 7900), expect="design"),
    Case("hdd_arm_autonotch", HDD, ["--auto-notch", "--sample-rate-hz", "40000",
                                    "--crossover-hz", "400"], units=("A", "rad"),
         modes_hz=(4200, 6800), expect="design"),
    # other plants
    Case("rhp_zero", [([-1e-6 / 1500, 1e-6 * TWO_PI], [1.0 / 3000, TWO_PI]), lag(3000)],
         ["--crossover-hz", "150"], expect="design"),
    Case("integrator", [([1e-3], [1.0, 0.0]), lag(200)], ["--crossover-hz", "50"],
         expect="design"),
    Case("mode_below_crossover", [mode(80, 0.02, 1e-6), lag(4000)], ["--crossover-hz", "300"],
         modes_hz=(80,), expect="design"),
    Case("thermal_w_to_k", [([0.08], [900.0, 1.0])], ["--crossover-hz", "0.01",
                                                      "--sample-rate-hz", "10"],
         delay_s=4.0, units=("W", "K"), expect="design"),
    Case("fopdt_1000_samples", FOPDT3, ["--crossover-hz", "0.05", "--sample-rate-hz", "1000",
                                        "--gain-margin", "2", "--phase-margin", "60"],
         delay_s=1.0, expect="design"),
    Case("fopdt_10hz", FOPDT3, ["--crossover-hz", "0.05", "--sample-rate-hz", "10",
                                "--gain-margin", "2", "--phase-margin", "60"], delay_s=1.0,
         expect="design"),
    Case("motor_velocity_rad_s", [([120.0], [0.02, 1.0]), lag(800)],
         ["--crossover-hz", "40", "--sample-rate-hz", "5000"], units=("V", "rad/s"),
         expect="design"),
    Case("torque_n_m", [([0.6], [1.0]), lag(300), lag(2500)],
         ["--crossover-hz", "60", "--sample-rate-hz", "10000"], units=("A", "N*m"),
         expect="design"),
    Case("pressure_pa", [([3.0e4], [0.5, 1.0]), lag(20)],
         ["--crossover-hz", "1", "--sample-rate-hz", "500"], delay_s=0.02,
         units=("V", "Pa"), expect="design"),
    Case("payload_set", PIEZO, ["--sample-rate-hz", "20000", "--crossover-hz", "250"],
         modes_hz=(2400,), expect="design",
         extra_plants=[([mode(2000, 0.012, 0.8e-6), lag(2500)], 0.0),
                       ([mode(2900, 0.015, 0.7e-6), lag(2500)], 0.0)]),
    # FRF-only plants
    Case("frf_piezo_fine", PIEZO, ["--use-frf", "--sample-rate-hz", "20000",
                                   "--crossover-hz", "200"], frf=(5.0, 9900.0, 1500),
         modes_hz=(2400,), expect="design"),
    Case("frf_fts_fine", FTS, ["--use-frf"], delay_s=2e-5, frf=(10.0, 24000.0, 2500),
         modes_hz=(3900,), expect="design"),
    Case("frf_fts_coarse", FTS, ["--use-frf"], delay_s=2e-5, frf=(10.0, 24000.0, 120),
         modes_hz=(3900,), expect="refuse"),
    Case("frf_nano_coarse", NANO, ["--use-frf", "--crossover-hz", "100", "--notch-hz",
                                   "700", "--notch-hz", "2600"], delay_s=1e-5,
         frf=(10.0, 20000.0, 60), modes_hz=(700, 2600), expect="refuse"),
    Case("frf_voice_coil_50", VC, ["--use-frf", "--open-loop-integrators", "2",
                                   "--crossover-hz", "50"], units=("A", "m"),
         frf=(5.0, 20000.0, 2400), modes_hz=(3400, 5600, 7900), expect="design"),
    Case("frf_integrator", [([1e-3], [1.0, 0.0]), lag(200)],
         ["--use-frf", "--open-loop-integrators", "1", "--crossover-hz", "50"],
         frf=(0.5, 20000.0, 1500), expect="design"),
    Case("frf_thermal", [([0.08], [900.0, 1.0])], ["--use-frf", "--crossover-hz", "0.01",
                                                   "--sample-rate-hz", "10"],
         delay_s=4.0, units=("W", "K"), frf=(1e-5, 4.9, 1500), expect="design"),
]


def _run(case: Case, tmp: Path) -> dict:
    plants = [(case.sections, case.delay_s)] + list(case.extra_plants)
    files = []
    for i, (secs, delay) in enumerate(plants):
        p = tmp / f"{case.name}_{i}.json"
        p.write_text(json.dumps(_plant_json(case, secs, delay)))
        files.append(str(p))
    out = tmp / f"{case.name}_c.json"
    cmd = [str(Path(sys.executable).parent / "fts"), "tune", *files, "-o", str(out), "-q",
           *case.options]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ,
                                                                 "OPENBLAS_NUM_THREADS": "1"})
    wall = time.perf_counter() - t0
    res = {"case": case.name, "exit": r.returncode, "wall_s": round(wall, 2),
           "expect": case.expect, "stderr": r.stderr.strip()[:400]}
    if r.returncode != 0:
        return res
    c = json.loads(out.read_text())
    res["warnings"] = c.get("warnings", [])
    d = c["design"]
    ms = d.get("max_sensitivity")
    checks = []
    for (secs, delay), spec in zip(plants, d["plants"], strict=True):
        chk = recheck(secs, delay, c, hold_delay_s=d.get("hold_delay_s", 0.0),
                      f_lo=max(spec["crossover_hz"], 1e-3) / 500, mode_hz=case.modes_hz)
        checks.append(_judge(chk, spec, ms))
    res["checks"] = checks
    res["meets"] = all(ch["meets"] for ch in checks)
    res["verify"] = _verify_agreement(files, out, checks, case)
    return res


def _verify_agreement(files: list[str], controller: Path, checks: list[dict], case: Case
                      ) -> dict:
    """fts verify's margins of the loop that runs (the library call; a 20-sample step, the
    simulation is not compared) against the independent re-check: the largest differences."""
    from fts_tool.artefacts import load_artefact
    from fts_tool.verify import check
    from fts_tool.verify.common import VerifyOptions

    c = load_artefact(controller, "controller")
    fs = c.discrete.sample_rate_hz
    opts = VerifyOptions(use_frf=case.frf is not None, scenarios=("step",),
                         duration_s=25 / fs, hysteresis=0.0)
    rep = check([load_artefact(f, "plant") for f in files], c, options=opts,
                plant_source=files).artefact
    diff = {"pm_deg": 0.0, "gm_rel": 0.0, "fc_rel": 0.0, "stable_agrees": True}
    for pv, ch in zip(rep.plants, checks, strict=True):
        for loop, ref in ((pv.metrics.loop, ch["feedback"]), (pv.metrics.dob_loop, ch.get("dob"))):
            if loop is None or ref is None:
                continue
            worst_pm = min((abs(x) for x in loop.crossings.phase_margins_deg), default=np.inf)
            gms = [g for g in loop.crossings.gain_margins if g]
            worst_gm = min(gms, key=lambda g: abs(np.log(g))) if gms else np.inf
            if np.isfinite(worst_pm):
                diff["pm_deg"] = max(diff["pm_deg"], abs(worst_pm - ref["phase_margin_deg"]))
            if np.isfinite(worst_gm) and np.isfinite(ref["gain_margin"]):
                diff["gm_rel"] = max(diff["gm_rel"], abs(worst_gm / ref["gain_margin"] - 1))
            if loop.crossover_hz:
                diff["fc_rel"] = max(diff["fc_rel"], abs(loop.crossover_hz / ref["crossover_hz"]
                                                         - 1))
            diff["stable_agrees"] &= bool(loop.closed_loop_stable == (ref["radius"] < 1))
    return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in diff.items()}


def _judge(chk: dict, spec: dict, ms: float | None) -> dict:
    """The design's specs against the independent re-check (GM/PM/crossover 1e-4 relative,
    PM 0.01 deg; the DOB loop held to the same margins; |S| <= Ms to 1e-4)."""
    gm, pm, fc = spec["gain_margin"], spec["phase_margin_deg"], spec["crossover_hz"]
    out = {"feedback": _short(chk["feedback"])}
    broken = []
    f = chk["feedback"]
    if not f["radius"] < 1:
        broken.append(f"unstable (radius {f['radius']:.6f})")
    if f["phase_margin_deg"] < pm - 0.01:
        broken.append(f"PM {f['phase_margin_deg']:.3f} < {pm}")
    if abs(np.log(f["gain_margin"])) < np.log(gm) * (1 - 1e-4):
        broken.append(f"GM {f['gain_margin']:.4f} < {gm}")
    if not f["crossover_hz"] >= fc * (1 - 1e-4):
        broken.append(f"crossover {f['crossover_hz']:.5g} < {fc}")
    if ms is not None and f["peak_sensitivity"] > ms * (1 + 1e-4):
        broken.append(f"Ms {f['peak_sensitivity']:.4f} > {ms:.4f}")
    if "dob" in chk:
        g = chk["dob"]
        out["dob"] = _short(g)
        if not g["radius"] < 1:
            broken.append(f"DOB loop unstable (radius {g['radius']:.6f})")
        if g["phase_margin_deg"] < pm - 0.01:
            broken.append(f"DOB PM {g['phase_margin_deg']:.3f} < {pm}")
        if abs(np.log(g["gain_margin"])) < np.log(gm) * (1 - 1e-4):
            broken.append(f"DOB GM {g['gain_margin']:.4f} < {gm}")
    if chk.get("feedforward_radius", 0.0) >= 1:
        broken.append("feedforward unstable")
    out["broken"], out["meets"] = broken, not broken
    return out


def _short(m: dict) -> dict:
    return {k: round(float(m[k]), 5) for k in ("gain_margin", "phase_margin_deg",
                                                "crossover_hz", "peak_sensitivity", "radius")}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", help="comma-separated case names")
    ap.add_argument("--json", help="write every result to this file")
    args = ap.parse_args()
    cases = [c for c in CASES if not args.only or c.name in args.only.split(",")]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            res = _run(case, Path(tmp))
            results.append(res)
            _print(res)
    _totals(results)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")


def _print(res: dict) -> None:
    tag = {0: "exit 0", 1: "exit 1", 2: "exit 2"}.get(res["exit"], f"exit {res['exit']}")
    line = f"{res['case']:28s} {tag} {res['wall_s']:6.1f} s  expect {res['expect']:6s}"
    if res["exit"] == 0:
        f = res["checks"][0]["feedback"]
        line += (f"  GM {f['gain_margin']:.3f} PM {f['phase_margin_deg']:.2f} "
                 f"fc {f['crossover_hz']:.4g} Ms {f['peak_sensitivity']:.3f}")
        bad = [b for ch in res["checks"] for b in ch["broken"]]
        line += "  OK" if not bad else "  BROKEN: " + "; ".join(bad)
        v = res["verify"]
        line += (f"  | verify: dPM {v['pm_deg']:.3g} deg, dGM {v['gm_rel']:.2g}, "
                 f"dfc {v['fc_rel']:.2g}{'' if v['stable_agrees'] else ', STABILITY DIFFERS'}")
        if any("breaks the specs" in w for w in res["warnings"]):
            line += "  (warned: exported loop breaks the specs)"
    else:
        line += "  " + res["stderr"].replace("\n", " ")[:150]
    print(line, flush=True)


def _totals(results: list[dict]) -> None:
    ok = [r for r in results if r["exit"] == 0]
    continuous = [r for r in ok if r["case"].endswith("continuous")]
    sampled = [r for r in ok if r not in continuous]
    silent_broken = [r for r in sampled if not r["meets"]]
    unwarned = [r for r in continuous if not r["meets"]
                and not any("breaks the specs" in w for w in r["warnings"])]
    wrong = [r for r in results if (r["expect"] == "design" and r["exit"] != 0)
             or (r["expect"] == "refuse" and r["exit"] != 1)]
    print(f"\n{len(results)} cases ({sum(r['case'].startswith('frf') for r in results)} FRF-only)"
          f": {len(ok)} exit 0, {sum(r['exit'] == 1 for r in results)} exit 1, "
          f"{sum(r['exit'] == 2 for r in results)} exit 2")
    print(f"exit-0 designs of the sampled loop breaking their specs when re-checked: "
          f"{len(silent_broken)} of {len(sampled)}")
    print(f"continuous designs whose exported loop breaks the specs without a warning: "
          f"{len(unwarned)} of {len(continuous)}")
    print(f"cases against their expectation: {len(wrong)} "
          f"({', '.join(r['case'] for r in wrong) or 'none'})")
    model = [r for r in ok if not r["case"].startswith("frf")]
    frf = [r for r in ok if r["case"].startswith("frf")]
    for label, group in (("model plants", model), ("FRF-only plants (verify on the FRF)", frf)):
        if group:
            print(f"verify vs the independent re-check, {label}: "
                  f"max |dPM| {max(r['verify']['pm_deg'] for r in group):.3g} deg, "
                  f"max |dGM|/GM {max(r['verify']['gm_rel'] for r in group):.2g}, "
                  f"max |dfc|/fc {max(r['verify']['fc_rel'] for r in group):.2g}, stability "
                  f"disagrees on {sum(not r['verify']['stable_agrees'] for r in group)}")
    print(f"longest tune: {max(r['wall_s'] for r in results):.1f} s "
          f"({max(results, key=lambda r: r['wall_s'])['case']}); load average "
          f"{os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
