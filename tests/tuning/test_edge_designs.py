"""Issues 24 and 29, end to end: fts tune on plants of the edge cases, each exit-0 design
re-checked on the loop its artefact exports by tests/verify/independent.py (the exact ZOH of
the true plant's sections with its delay, the artefact's second-order sections, crossings
refined with brentq, stability from the closed loop's state matrix), and where the issue says
so against fts verify. The plants are this file's own. Slow: each is a design run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.errors import InfeasibleError
from fts_tool.tuning.pid import tune_pid
from fts_tool.verify import check
from fts_tool.verify.common import VerifyOptions

from ..conftest import run_fts, run_fts_process, write_json
from ..verify.independent import recheck

pytestmark = pytest.mark.slow
TWO_PI = 2 * np.pi
SEARCH = json.loads((Path(__file__).parents[1] / "reference" /
                     "sampled_pid_search.json").read_text())


def mode(f_hz, zeta, k=1.0):
    w = TWO_PI * f_hz
    return ([k * w * w], [1.0, 2 * zeta * w, w * w])


def lag(f_hz):
    w = TWO_PI * f_hz
    return ([w], [1.0, w])


def plant_of(sections, delay=0.0, units=("V", "m"), frf=None):
    num, den = np.ones(1), np.ones(1)
    for n, d in sections:
        num, den = np.polymul(num, n), np.polymul(den, d)
    u = {"input": units[0], "output": units[1]}
    if frf is None:
        return {"schema": "fts.plant/1", "units": u, "model": {
            "structure": "rational", "num": num.tolist(), "den": den.tolist(),
            "delay_s": delay}}
    f = np.geomspace(*frf)
    s = TWO_PI * 1j * f
    h = np.polyval(num, s) / np.polyval(den, s) * np.exp(-s * delay)
    return {"schema": "fts.plant/1", "units": u,
            "frf": {"freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}}


def meets(c, sections, delay=0.0, modes=()):
    """The design's specs on the independent re-check of its exported loop."""
    a = json.loads(c.model_dump_json(by_alias=True))
    spec = a["design"]["plants"][0]
    chk = recheck(sections, delay, a, hold_delay_s=a["design"]["hold_delay_s"],
                  f_lo=spec["crossover_hz"] / 500, mode_hz=modes)
    loops = [chk["feedback"]] + ([chk["dob"]] if "dob" in chk else [])
    for lp in loops:
        assert lp["radius"] < 1
        assert lp["phase_margin_deg"] >= spec["phase_margin_deg"] - 0.01
        assert abs(np.log(lp["gain_margin"])) >= np.log(spec["gain_margin"]) * (1 - 1e-4)
    assert chk["feedback"]["crossover_hz"] >= spec["crossover_hz"] * (1 - 1e-4)
    ms = a["design"]["max_sensitivity"]
    assert ms is None or chk["feedback"]["peak_sensitivity"] <= ms * (1 + 1e-4)
    return chk


VC = [([2.5 / 0.012], [1.0, 0.0, 0.0]), mode(3400, 0.02), mode(5600, 0.015), mode(7900, 0.03)]
VC_MODES = (3400, 5600, 7900)


def test_voice_coil_at_the_default_specs():
    """The voice coil of tests/reference/sampled_pid_search.py (1/(m s^2), modes at 3.4, 5.6
    and 7.9 kHz, 50 kHz) at GM 1.5 / PM 50 / 500 Hz. The independent search finds no PID
    of Eq. 9 (65 025 candidates, none within 2 deg / 0.05 of the specs) and PIDs with
    notches at the modes: tune refuses the PID, says the notched one meets the specs, and
    designs it with at least the search's integral gain, re-checked independently."""
    ref = SEARCH["voice_coil"]
    assert ref["pid"]["approx_survivors"] == 0 and ref["pid_notches"]["best"] is not None
    p = parse_artefact(plant_of(VC, units=("A", "m")), "plant")
    with pytest.raises(InfeasibleError, match="notches at the plant's modes.*meets them"):
        tune_pid(p)
    d = tune_pid(p, auto_notch=True).artefact
    meets(d, VC, modes=VC_MODES)
    assert d.structure.parameters[1] >= ref["pid_notches"]["best"]["ki"]


def test_voice_coil_at_50_hz_is_a_pid():
    """At a 50 Hz crossover the search finds a PID (the modes stay below 1/g): tune designs
    one (the paper's LP has none with integral action on a double integrator: a
    loop-shaping start) with at least the search's integral gain."""
    ref = SEARCH["voice_coil_50"]["pid"]["best"]
    assert ref is not None
    d = tune_pid(parse_artefact(plant_of(VC, units=("A", "m")), "plant"), crossover_hz=50.0,
                 max_sensitivity=np.inf).artefact
    meets(d, VC, modes=VC_MODES)
    assert d.pid.ki >= ref["ki"]


def test_frf_only_voice_coil():
    """The same voice coil as an FRF alone (2400 lines, 5 Hz-20 kHz), two integrators
    declared: designed at 50 Hz and re-checked on the true plant."""
    p = parse_artefact(plant_of(VC, units=("A", "m"), frf=(5.0, 20e3, 2400)), "plant")
    d = tune_pid(p, use_frf=True, open_loop_integrators=2, crossover_hz=50.0).artefact
    meets(d, VC, modes=VC_MODES)


NANO = [mode(700, 0.015, 1e-6), mode(2600, 0.01)]


def test_nanopositioner_crossover_auto_notch_tune_and_verify_agree():
    """A two-mode nanopositioner, --objective crossover --auto-notch: the DOB's loop is
    stable for tune, for verify and for the independent state matrix (verify had failed
    the closed_loop_stable gate of this kind of design)."""
    p = parse_artefact(plant_of(NANO, 1e-5), "plant")
    d = tune_pid(p, objective="crossover", auto_notch=True, crossover_hz=100.0).artefact
    chk = meets(d, NANO, 1e-5, (700, 2600))
    rep = check(p, d, options=VerifyOptions(hysteresis=0.0)).artefact
    for name, cl in rep.metrics.closed_loop.items():
        assert cl.closed_loop_stable, name
    assert rep.metrics.dob_loop.closed_loop_stable == (chk["dob"]["radius"] < 1)
    assert rep.metrics.loop.phase_margin_deg == pytest.approx(
        chk["feedback"]["phase_margin_deg"], abs=1e-3)


def test_two_explicit_notches():
    """--notch-hz 700 --notch-hz 2600 on the nanopositioner (it was a ZeroDivisionError)."""
    p = parse_artefact(plant_of(NANO, 1e-5), "plant")
    meets(tune_pid(p, notch_hz=(700.0, 2600.0), crossover_hz=150.0).artefact, NANO, 1e-5,
          (700, 2600))


FTS = [mode(3900, 0.006, 1.6e-6), lag(1200)]


def test_notch_at_a_plant_mode_with_one_and_two_blas_threads(tmp_path: Path):
    """fts tune --notch-hz at the plant's mode in a subprocess with OPENBLAS_NUM_THREADS 1
    and 2: both exit 0 (the crash depended on the thread count), with the same integral
    gain to 1e-5 (the optimum; kp and kd along its flat ridge to 1e-3)."""
    plant = write_json(tmp_path / "p.json", plant_of(FTS, 2e-5))
    gains = []
    for threads in ("1", "2"):
        out = tmp_path / f"c{threads}.json"
        r = run_fts_process("tune", str(plant), "--notch-hz", "3900", "--crossover-hz", "700",
                            "-o", str(out), "-q", env={"OPENBLAS_NUM_THREADS": threads})
        assert r.code == 0, r.stderr
        gains.append(json.loads(out.read_text())["structure"]["parameters"])
    np.testing.assert_allclose(gains[0][1], gains[1][1], rtol=1e-5)
    np.testing.assert_allclose(gains[0], gains[1], rtol=1e-3)


def test_continuous_design_warned_about_its_exported_loop(tmp_path: Path):
    """A collocated two-mode plant designed on the continuous loop (--loop continuous) at
    25 kHz: its exported blocks break the specs on the loop that runs, which tune says
    with the margins; the independent re-check confirms them."""
    w1 = TWO_PI * 400
    num = np.polyadd(np.polymul([2e-6 * w1 * w1], [1, 2 * 0.01 * TWO_PI * 1800,
                                                   (TWO_PI * 1800) ** 2]),
                     np.polymul([0.8e-6 * w1 * w1], [1, 2 * 0.01 * w1, w1 * w1]))
    den = np.polymul([1, 2 * 0.01 * w1, w1 * w1], [1, 2 * 0.01 * TWO_PI * 1800,
                                                  (TWO_PI * 1800) ** 2])
    sections = [(num.tolist(), den.tolist())]
    plant = write_json(tmp_path / "p.json", plant_of(sections, 1.5e-5))
    out = tmp_path / "c.json"
    r = run_fts("tune", str(plant), "--loop", "continuous", "--sample-rate-hz", "25000",
                "--no-dob", "--no-ff", "-o", str(out))
    assert r.code == 0, r.stderr
    text = " ".join(r.stderr.split())
    assert "as exported, sampled at 25000 Hz, the feedback loop breaks the specs" in text
    chk = recheck(sections, 1.5e-5, json.loads(out.read_text()), mode_hz=(400, 1800))
    assert chk["feedback"]["phase_margin_deg"] < 50
    assert f"PM {chk['feedback']['phase_margin_deg']:.3g} deg" in text


def test_a_thousand_sample_delay():
    """e^{-s}/(s + 1)^3 at 1 kHz (a 1000-sample delay; it ran past 10 minutes): designed and
    re-checked (benchmarks/tune_edge.py times it)."""
    sections = [([1.0], [1.0, 3.0, 3.0, 1.0])]
    p = parse_artefact(plant_of(sections, 1.0), "plant")
    d = tune_pid(p, crossover_hz=0.05, sample_rate_hz=1000.0, gain_margin=2.0,
                 phase_margin_deg=60.0).artefact
    meets(d, sections, 1.0)


def test_collocated_plant_at_10_hz():
    """Three collocated modes (500, 2000, 6000 Hz, zeta 0.005) at a 10 Hz crossover spec."""
    ws = [TWO_PI * f for f in (500, 2000, 6000)]
    num, den = np.zeros(1), np.ones(1)
    for w, g in zip(ws, (1.0, 0.5, 0.25), strict=True):
        d = np.array([1.0, 2 * 0.005 * w, w * w])
        num = np.polyadd(np.polymul(num, d), np.polymul([1e-6 * g * ws[0] ** 2], den))
        den = np.polymul(den, d)
    sections = [(num.tolist(), den.tolist())]
    p = parse_artefact(plant_of(sections), "plant")
    meets(tune_pid(p, crossover_hz=10.0).artefact, sections, modes=(500, 2000, 6000))


def test_thermal_plant_in_watts_tuned_and_verified(tmp_path: Path):
    """0.08 K/W, 900 s, a 4 s delay at 10 Hz: tune designs it, verify passes it with its
    scenario scaled to the 0.01 Hz crossover, errors in kelvin."""
    sections = [([0.08], [900.0, 1.0])]
    plant = write_json(tmp_path / "p.json", plant_of(sections, 4.0, ("W", "K")))
    out = tmp_path / "c.json"
    r = run_fts("tune", str(plant), "--crossover-hz", "0.01", "--sample-rate-hz", "10", "-o",
                str(out), "-q")
    assert r.code == 0, r.stderr
    recheck(sections, 4.0, json.loads(out.read_text()))
    r = run_fts("verify", str(plant), str(out), "-o", str(tmp_path / "r.json"))
    assert r.code == 0, r.stderr
    assert "K (% span)" in r.stderr and "scenario frequency 0.002 Hz" in " ".join(
        r.stderr.split())


def test_zoh_feedforward_warning_through_tune(tmp_path: Path):
    """--discretization zoh on 2e-4/(s (0.0025 s + 1)): the design says its feedforward is
    2.95 times F_c at the tracking frequency."""
    plant = write_json(tmp_path / "p.json", plant_of([([2e-4], [0.0025, 1.0, 0.0])]))
    r = run_fts("tune", str(plant), "--discretization", "zoh", "--crossover-hz", "100",
                "-o", str(tmp_path / "c.json"))
    assert r.code == 0, r.stderr
    assert "the exported feedforward is" in " ".join(r.stderr.split())
