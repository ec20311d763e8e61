"""Plug-in repetitive control (issue 26): the filters, the runner, the design, the export.

Expected values come from closed forms (Lagrange interpolation is exact for cubics; a
windowed sinc's bands), from separate numpy/scipy computations in the tests (the DTFT of the
taps, scipy's lfilter of the transfer function), and from tests/reference/repetitive_check.py
(the stability condition rebuilt with python-control alone).
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import lfilter

from fts_tool.artefacts import dumps_artefact, parse_artefact
from fts_tool.errors import InfeasibleError, InputError
from fts_tool.lti import RepetitiveFilters, lagrange_fractional_delay
from fts_tool.sim import RepetitiveLoop
from fts_tool.systems import repetitive_filters, repetitive_tf
from fts_tool.tuning.export_c import controller_c_header
from fts_tool.tuning.pid import tune_pid
from fts_tool.tuning.repetitive import design_repetitive, q_filter_taps

from ..conftest import FTS_PLANT, one_line_error, run_fts
from ..reference import repetitive_check as ref

FS = 50e3
FAST = ["--no-dob", "--no-ff", "--method", "lp"]  # a quick design, for the CLI's refusals


@pytest.fixture(scope="module")
def eq19():
    """The FTS paper's Eq. 19 plant and fts's default design on it (sampled at 50 kHz)."""
    plant = parse_artefact(FTS_PLANT, "plant")
    return plant, tune_pid(plant).artefact


@pytest.fixture(scope="module")
def eq19_rc(eq19):
    plant, c = eq19
    return design_repetitive(c, plant, repetitive_hz=100.0, plant_labels=["eq19"])


def _dtft(taps, first_power, f_hz, fs=FS):
    """Independent of fts: sum_i taps[i] e^{-j 2 pi f (first_power + i) / fs}."""
    k = first_power + np.arange(len(taps))
    return np.exp(-2j * np.pi * np.outer(f_hz / fs, k)) @ np.asarray(taps)


@pytest.mark.parametrize("mu", [0.0, 0.25, 0.5, 0.9])
def test_lagrange_delay_is_exact_for_cubics(mu):
    """A cubic Lagrange interpolator reproduces any cubic: delaying x(n) = cubic by 1 + mu
    samples over four taps gives x(n - 1 - mu) exactly."""
    h = lagrange_fractional_delay(mu)
    n = np.arange(3.0, 20.0)
    x = lambda t: 0.3 * t**3 - 2 * t**2 + t - 5  # noqa: E731
    y = sum(h[i] * x(n - i) for i in range(4))
    np.testing.assert_allclose(y, x(n - 1 - mu), rtol=1e-12, atol=1e-9)
    assert np.sum(h) == pytest.approx(1.0, abs=1e-14)


def test_q_filter_is_zero_phase_with_its_bands():
    """Q at 2 kHz, 50 kHz: symmetric taps (zero phase), unit DC gain, |Q| = 1/2 at the cut-off
    (windowed sinc), |1 - Q| <= 0.3 % below f_Q/2 and |Q| <= 0.3 % above 1.5 f_Q, by a DTFT
    computed here."""
    q = q_filter_taps(2000.0, FS)
    m = (q.size - 1) // 2
    np.testing.assert_allclose(q, q[::-1], rtol=0, atol=1e-15)
    f = np.linspace(0, FS / 2, 5001)
    qf = _dtft(q, -m, f)
    assert np.max(np.abs(qf.imag)) < 1e-12
    assert qf[0].real == pytest.approx(1.0, abs=1e-12)
    assert abs(_dtft(q, -m, np.array([2000.0]))[0]) == pytest.approx(0.5, abs=0.01)
    assert np.max(np.abs(1 - qf[f <= 1000])) < 3e-3
    assert np.max(np.abs(qf[f >= 3000])) < 3e-3


def _filters(n: float) -> RepetitiveFilters:
    """A small repetitive controller with arbitrary (seeded) L taps and a 1 kHz Q."""
    rng = np.random.default_rng(3)
    frac = n - np.floor(n)
    h = np.ones(1) if frac == 0 else lagrange_fractional_delay(frac)
    return RepetitiveFilters(FS, n, q_filter_taps(3000.0, FS), h, rng.normal(0.1, 0.3, 9), 4,
                             0.7)


@pytest.mark.parametrize("n", [120.0, 97.37])
def test_runner_is_the_transfer_function(n):
    """The ring-buffer runner, W(z) = k L G/(1 - G) by scipy's lfilter, and W's frequency
    response against the DTFTs of the taps (computed here) are one controller."""
    f = _filters(n)
    rng = np.random.default_rng(0)
    e = rng.standard_normal(1500)
    w = RepetitiveLoop(f.delay_taps, f.delay_offset, f.learning_taps, f.learning_lead,
                       f.learning_gain).run(e)
    wz = f.transfer()
    np.testing.assert_allclose(w, lfilter(wz.num, wz.den, e), rtol=1e-9, atol=1e-12)
    freq = np.linspace(10.0, FS / 2 * 0.99, 300)
    m = f.q_half_length
    g = _dtft(f.q_taps, -m, freq) * (
        np.exp(-2j * np.pi * freq * n / FS) if f.interpolation_taps.size == 1
        else _dtft(f.interpolation_taps, int(np.floor(n)) - 1, freq))
    lq = _dtft(f.learning_taps, -f.learning_lead, freq)
    expected = 0.7 * lq * g / (1 - g)
    np.testing.assert_allclose(wz.response(2 * np.pi * freq), expected, rtol=1e-7)
    # the first output is the first error learned one period later (nothing before)
    assert np.all(w[:f.delay_offset - f.learning_lead] == 0.0)


def test_eq19_design_and_its_independent_recheck(eq19, eq19_rc):
    """Default design on the Eq. 19 rig at 100 Hz (N = 500): Q from the loop's -3 dB
    bandwidth down, the condition within the margin; python-control's T (tests/reference)
    gives the same condition on fts's grid and the same worst value on its own dense grid."""
    plant, _ = eq19
    rec = eq19_rc.artefact.repetitive
    assert rec.period_samples == pytest.approx(500.0) and rec.interpolation == "none"
    assert rec.q_cutoff_from == "auto" and rec.learning_from == "model"
    assert rec.worst_condition <= 1 - rec.margin and rec.margin == 0.2
    data = json.loads(dumps_artefact(eq19_rc.artefact))
    pdata = json.loads(dumps_artefact(plant))
    loop = eq19_rc.loops[0]
    t_ref, rounding = ref.model_closed_loop(pdata, data, loop.omega)
    assert rounding == 0.0
    np.testing.assert_allclose(loop.closed_loop, t_ref, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(eq19_rc.conditions[0], ref.condition(data, loop.omega, t_ref),
                               rtol=1e-6, atol=1e-9)
    w = ref.dense_grid(FS, [3215.0])
    t, _ = ref.model_closed_loop(pdata, data, w)
    assert np.max(ref.condition(data, w, t)) == pytest.approx(rec.worst_condition, abs=2e-3)
    # the search started at the designed loop's -3 dB bandwidth, found here from T
    bw = w[np.flatnonzero(np.abs(t) < abs(t[0]) / np.sqrt(2))[0]] / (2 * np.pi)
    assert rec.q_cutoff_hz == pytest.approx(bw, rel=2e-3)
    assert rec.memory_doubles == (rec.delay_offset_samples + len(rec.q_taps)
                                  - rec.learning_lead_samples - 1 + len(rec.learning_taps)
                                  + rec.learning_lead_samples + 1)


def test_cutoff_above_the_limit_is_refused_and_the_value_rechecked(eq19):
    """Q at 10 kHz breaks |Q H (1 - k L T)| <= 0.8 near the resonance: exit 1 from the
    library; with the margin at 0 it is designed, and python-control finds the same value."""
    plant, c = eq19
    with pytest.raises(InfeasibleError, match=r"fails with Q at 10000 Hz: 0\.8\d+ at 3\d{3}"):
        design_repetitive(c, plant, repetitive_hz=100.0, repetitive_q_cutoff_hz=10e3)
    r = design_repetitive(c, plant, repetitive_hz=100.0, repetitive_q_cutoff_hz=10e3,
                          repetitive_margin=0.0)
    worst, at = ref.worst(json.loads(dumps_artefact(plant)),
                          json.loads(dumps_artefact(r.artefact)), [3215.0])["model"]
    assert worst > 0.8 and 3000 < at < 3400
    assert worst == pytest.approx(r.artefact.repetitive.worst_condition, abs=5e-3)


def test_cli_cutoff_above_the_limit_exits_1(fts_plant_file: Path, tmp_path: Path):
    out = tmp_path / "c.json"
    r = run_fts("tune", str(fts_plant_file), "-o", str(out), *FAST, "--repetitive-hz", "100",
                "--repetitive-q-cutoff-hz", "10000")
    assert r.code == 1 and one_line_error(r) and not out.exists()
    assert "stability condition" in r.stderr and "--repetitive-q-cutoff-hz" in r.stderr


@pytest.mark.parametrize(("args", "needle"), [
    (["--repetitive-gain", "0.7"], "--repetitive-gain: has no effect without --repetitive-hz"),
    ([*FAST, "--repetitive-hz", "5000"], "--repetitive-hz"),  # 10 samples per period
    ([*FAST, "--repetitive-hz", "100", "--repetitive-gain", "2"], "--repetitive-gain"),
    ([*FAST, "--repetitive-hz", "-3"], "--repetitive-hz"),
    (["--strategy", "iff", "--repetitive-hz", "100"], "--repetitive-hz: has no effect"),
])
def test_cli_bad_repetitive_options_exit_2(fts_plant_file, tmp_path, args, needle):
    out = tmp_path / "c.json"
    r = run_fts("tune", str(fts_plant_file), "-o", str(out), *args)
    assert r.code == 2 and one_line_error(r) and needle in r.stderr, r.stderr
    assert not out.exists()


def test_library_refusals(eq19):
    plant, c = eq19
    with pytest.raises(InputError, match="period of 32"):
        design_repetitive(c, plant, repetitive_hz=2000.0)
    with pytest.raises(InputError, match="Q cut-off from"):
        design_repetitive(c, plant, repetitive_hz=100.0, repetitive_q_cutoff_hz=50.0)
    with pytest.raises(InputError, match="revolution frequency"):
        design_repetitive(c, plant)
    bare = c.model_copy(update={"discrete": None})
    with pytest.raises(InputError, match="discrete blocks"):
        design_repetitive(bare, plant, repetitive_hz=100.0)


def test_artefact_round_trip_and_python_control(eq19_rc):
    """The record survives JSON; repetitive_tf is W(z) as python-control evaluates it."""
    c = eq19_rc.artefact
    back = parse_artefact(json.loads(dumps_artefact(c)), "controller")
    assert back.repetitive == c.repetitive and back.schema_ == "fts.controller/4"
    w = repetitive_tf(back)
    f = repetitive_filters(back)
    z = np.exp(2j * np.pi * np.array([100.0, 250.0, 1234.0]) / FS)
    got = np.array([complex(w(x)) for x in z])
    np.testing.assert_allclose(got, f.transfer().response(2 * np.pi * np.array(
        [100.0, 250.0, 1234.0])), rtol=1e-6)


def test_controller_v3_is_upgraded(eq19):
    _, c = eq19
    data = json.loads(dumps_artefact(c))
    data["schema"] = "fts.controller/3"
    back = parse_artefact(data, "controller")
    assert back.schema_ == "fts.controller/4" and back.repetitive is None


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_c_header_repetitive_step_is_the_runner(eq19_rc, tmp_path: Path):
    """fts_rc_step() of the exported header gives the runner's samples (and lfilter's)."""
    c = eq19_rc.artefact
    (tmp_path / "controller.h").write_text(controller_c_header(c))
    src = tmp_path / "main.c"
    src.write_text('#include <stdio.h>\n#include "controller.h"\nint main(void){\n'
                   "static fts_rc_state s;\n"
                   "for (int k = 0; k < 2000; ++k) { double e = (k % 37) * 1e-7 - 1e-6 + "
                   '(k == 5 ? 1e-6 : 0.0);\nprintf("%.17g\\n", fts_rc_step(&s, e)); }\n'
                   "return 0; }\n")
    exe = tmp_path / "main"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", "-O1", "-o", str(exe), str(src),
                    f"-I{tmp_path}"], check=True)
    got = np.loadtxt(subprocess.run([str(exe)], capture_output=True, text=True,
                                    check=True).stdout.splitlines())
    k = np.arange(2000)
    e = (k % 37) * 1e-7 - 1e-6 + np.where(k == 5, 1e-6, 0.0)
    f = repetitive_filters(c)
    py = RepetitiveLoop(f.delay_taps, f.delay_offset, f.learning_taps, f.learning_lead,
                        f.learning_gain).run(e)
    wz = f.transfer()
    np.testing.assert_allclose(got, py, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(got, lfilter(wz.num, wz.den, e), rtol=1e-9, atol=1e-15)
    assert np.max(np.abs(got)) > 0  # it learned something within the record


# ---- three plants, the condition re-checked independently (slow: three designs) ----------

ISSUE15 = {"gain": 1e-6, "f0_hz": 2400.0, "zeta": 0.02, "tau_s": 5e-5}


def _frf_only_plant():
    """A 'measured' FRF only: Eq. 8 with the resonance 3 % above Eq. 19's and a 5 us delay,
    2000 lines from 10 Hz to 5 kHz (computed here; 10 Hz apart at the resonance, whose
    half-power band is 53 Hz: 400 lines had been 51 Hz apart, a resonance tune refuses to
    certify a loop on since issue 24)."""
    f = np.geomspace(10.0, 5000.0, 2000)
    w0 = 2 * np.pi * 3215.0 * 1.03
    s = 2j * np.pi * f
    h = 1.1013e-6 * w0**2 / ((1 + 1.5e-4 * s) * (s**2 + 2 * 0.008 * w0 * s + w0**2)) \
        * np.exp(-s * 5e-6)
    return {"schema": "fts.plant/2", "units": {"input": "V", "output": "m"},
            "frf": {"freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}}


@pytest.mark.slow
def test_three_plants_rechecked_independently(eq19_rc):
    """Eq. 19 (model, N = 500), the issue-15 plant (30 us delay and a 12.5 us hold at
    40 kHz, 75 Hz: N = 533.33, a fractional delay) and an FRF-only plant: on each, the
    worst value of the condition from python-control (tests/reference) is the one fts wrote,
    and within the margin."""
    issue15 = parse_artefact({"schema": "fts.plant/1", "units": {"input": "V", "output": "m"},
                              "model": {"structure": "fts3", "params": ISSUE15,
                                        "delay_s": 42.5e-6}}, "plant")
    c15 = tune_pid(issue15, gain_margin=2.0, phase_margin_deg=45.0, crossover_hz=300.0,
                   sample_rate_hz=40e3, hold_delay_s=12.5e-6).artefact
    r15 = design_repetitive(c15, issue15, repetitive_hz=75.0)
    assert r15.artefact.repetitive.interpolation == "lagrange3"
    frf = parse_artefact(_frf_only_plant(), "plant")
    cf = tune_pid(frf, use_frf=True).artefact
    rf = design_repetitive(cf, frf, repetitive_hz=100.0)
    cases = [(eq19_rc, FTS_PLANT, [3215.0], "model"), (r15, issue15, [2400.0], "model"),
             (rf, frf, [], "frf")]
    for r, p, res, data in cases:
        pdata = p if isinstance(p, dict) else json.loads(dumps_artefact(p))
        cdata = json.loads(dumps_artefact(r.artefact))
        worst, _ = ref.worst(pdata, cdata, res)[data]
        rec = r.artefact.repetitive
        mine = next(ch for ch in rec.checks if ch.data == data)
        assert worst == pytest.approx(mine.worst, abs=3e-3), (data, worst, mine)
        assert worst <= 1 - rec.margin
    assert rf.artefact.repetitive.learning_from == "frf"
    bound = rf.artefact.repetitive.checks[0].above_band_bound
    assert bound is not None and bound < 0.8
