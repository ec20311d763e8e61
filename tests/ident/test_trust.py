"""`fts identify` with defaults on real and synthetic data (issue 14): line screening, noise
weighting, order choice by validation, the delay only when it helps, the stored zero-pole-gain
model, calibrated uncertainty, the single-sweep estimator, units from the header."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from fts_tool.artefacts import load_artefact, parse_artefact
from fts_tool.ident.fts3 import fit_fts3, fts3_response
from fts_tool.ident.identify import IdentifyOptions, identify
from fts_tool.ident.measure import simulate_plant_measurement
from fts_tool.ident.rational import eval_zpk
from fts_tool.ident.uncertainty import rational_uncertainty
from fts_tool.ident.vectfit import vector_fit
from fts_tool.io import FrfTable, TimeSeries
from fts_tool.sim import chirp, multisine
from fts_tool.systems import model_tf

from ..conftest import FTS_PLANT, run_fts
from .test_identify import _bla_modes, _fsm_frf


def _recomputed_nrmse(plant, f, h):
    m = model_tf(plant.model).response_hz(f)
    return float(np.linalg.norm(m - h) / np.linalg.norm(h))


def _write_frf(path: Path, f, h):
    np.savetxt(path, np.column_stack([f, h.real, h.imag]), delimiter=",",
               header="freq_hz,re,im", comments="")


@pytest.mark.slow
def test_fsm_11_defaults_with_the_unexcited_line(tmp_path: Path):
    """Acceptance 1: the FSM 1->1 100 mV FRF written as freq_hz,re,im up to 3000 Hz, the
    unexcited 3000 Hz line included, with only --model rational --order auto: NRMSE from the
    stored model over the excited lines 5-3000 Hz <= 7 %, the four modes within 0.5 % of the
    published BLA (Floren 2026), no pole with zeta < 1e-4, a delay within two samples; the
    3000 Hz line is reported as screened out; the stored NRMSE equals the one recomputed
    from the file."""
    f, h = _fsm_frf("100mV")
    keep = f <= 3000
    f, h = f[keep], h[keep]
    assert f[-1] == 3000.0
    _write_frf(tmp_path / "frf.csv", f, h)
    out = tmp_path / "plant.json"
    r = run_fts("identify", str(tmp_path / "frf.csv"), "--model", "rational", "--order", "auto",
                "-o", str(out))
    assert r.code == 0, r.stderr
    assert "order scan" in r.stderr and "dropped 1 line" in r.stderr
    plant = load_artefact(out, "plant")
    assert plant.schema_ == "fts.plant/3" and plant.model.zpk is not None
    excited = (f >= 5) & (f < 3000)
    assert _recomputed_nrmse(plant, f[excited], h[excited]) <= 0.07
    assert [s.freq_hz for s in plant.fit.screened] == [[3000.0]]
    # since issue 23 a delay is weighed against right-half-plane zeros: the mirror's DAQ
    # (its hold and latency) gives one, within two samples at 6400 Hz
    assert 0 <= plant.model.delay_s < 2 / 6400
    tf = model_tf(plant.model)
    zeta = -tf.poles.real / np.abs(tf.poles)
    assert np.min(zeta) >= 1e-4
    fitted = np.abs(tf.poles[tf.poles.imag > 0]) / (2 * np.pi)
    bla = _bla_modes("100mV")
    for target in (641.1, 814.3, 924.3, 1002.5):
        ref = bla[np.argmin(np.abs(bla - target))]
        assert ref == pytest.approx(target, rel=1e-3)
        got = fitted[np.argmin(np.abs(fitted - ref))]
        assert got == pytest.approx(ref, rel=0.005), (target, got)
    used = np.asarray(plant.frf.freq_hz)
    h_used = np.asarray(plant.frf.re) + 1j * np.asarray(plant.frf.im)
    assert plant.fit.nrmse == pytest.approx(_recomputed_nrmse(plant, used, h_used), abs=1e-3)
    assert len(plant.fit.order_scan) >= 5 and plant.fit.validation_nrmse is not None
    assert all(m.f_std_hz is not None and m.f_std_hz > 0 for m in plant.fit.modes)


def test_stored_model_matches_report_narrow_band_high_order():
    """The quality written equals the error recomputed from the artefact's own model (to 0.1 %
    NRMSE) for 20 poles over 600-700 Hz of the FSM (where num/den polynomials gave 110 %)."""
    f, h = _fsm_frf("100mV")
    band = (f >= 600) & (f <= 700)
    r = identify(FrfTable(f[band], h[band]), IdentifyOptions(model="rational", n_poles=20,
                                                             n_zeros=19, estimate_delay=False))
    again = parse_artefact(json.loads(r.artefact.model_dump_json(by_alias=True)), "plant")
    assert again.fit.nrmse == pytest.approx(_recomputed_nrmse(again, f[band], h[band]), abs=1e-3)
    assert again.fit.nrmse < 0.1


def _forty():
    rng = np.random.default_rng(0)
    fn = np.geomspace(100, 5000, 20)
    zeta = 0.01 + 0.02 * rng.random(20)
    p = -zeta * 2 * np.pi * fn + 1j * 2 * np.pi * fn * np.sqrt(1 - zeta**2)
    z = -0.011 * 2 * np.pi * fn[:19] + 1j * 2 * np.pi * fn[:19] * 1.1
    return np.concatenate([z, z.conj()]), np.concatenate([p, p.conj()])


@pytest.mark.parametrize("n_zeros", [38, pytest.param(39, marks=pytest.mark.slow)])
def test_forty_poles_fast_and_consistent(n_zeros):
    """40 poles on a 40th-order system (38 true zeros) in <= 10 s of CPU (process time: the
    wall clock of a shared CI machine says little); the artefact's model reproduces the
    reported quality; the exact system is recovered."""
    z, p = _forty()
    f = np.linspace(20, 8000, 4000)
    h = eval_zpk(z, p, 1e3, 2j * np.pi * f)
    t0 = time.process_time()
    r = identify(FrfTable(f, h), IdentifyOptions(model="rational", n_poles=40, n_zeros=n_zeros,
                                                 estimate_delay=False))
    assert time.process_time() - t0 <= 10
    q = _recomputed_nrmse(r.artefact, f, h)
    assert q < 1e-6 and r.artefact.fit.nrmse == pytest.approx(q, abs=1e-3)
    got = np.sort(np.abs(model_tf(r.artefact.model).poles))
    np.testing.assert_allclose(got, np.sort(np.abs(p)), rtol=1e-6)


def _two_mode(f):
    s = 2j * np.pi * f
    return (4e6 / (s**2 + 2 * 0.02 * 2000 * s + 2000**2)
            + 3e7 / (s**2 + 2 * 0.01 * 6000 * s + 6000**2)) / (1 + s / 20000)


def test_delay_recovered_and_zero_delay_kept_at_zero():
    """Continuous FRF: a 50 us delay is recovered within 2 %; without a delay none is kept."""
    f = np.linspace(10, 2000, 800)
    h0 = _two_mode(f)
    opts = IdentifyOptions(model="rational", n_poles=5, n_zeros=2)
    r = identify(FrfTable(f, h0 * np.exp(-2j * np.pi * f * 50e-6)), opts)
    assert r.artefact.model.delay_s == pytest.approx(50e-6, rel=0.02)
    r0 = identify(FrfTable(f, h0), opts)
    assert r0.artefact.model.delay_s == 0.0
    assert any("not kept" in n or "none improves" in n for n in r0.artefact.fit.notes)


def test_fractional_sample_delay_no_false_nonlinearity_warning():
    """A linear plant with a delay of 1.5 samples (simulated as 2 samples + the ZOH's half):
    the fitted delay is fractional, and the nonlinearity check, which simulates it exactly,
    gives no warning; the identified delay is the plant's sampled delay + T/2."""
    fs = 50e3
    plant = parse_artefact({**FTS_PLANT, "model": {**FTS_PLANT["model"], "delay_s": 30e-6}},
                           "plant")
    _, u = chirp(10, 5000, 0.4, fs, 1.0)
    y, _ = simulate_plant_measurement(plant, u, fs, noise=0.002, noise_relative=True)
    r = identify(TimeSeries(fs, u, y), IdentifyOptions(fmin=10, fmax=5000))
    assert r.artefact.model.delay_s * fs == pytest.approx(2.5, abs=0.1)
    assert not any("nonlinearly" in w for w in r.artefact.fit.warnings)


@pytest.mark.slow
def test_fts3_std_calibrated_over_seeds():
    """Synthetic FRF with known complex noise, 40 seeds: the reported std of f0, zeta, tau and
    the gain is within 1.5x of the scatter of the estimates."""
    f = np.linspace(50, 6000, 1200)
    h0 = fts3_response(f, 1.1e-6, 3215.0, 0.008, 1.5e-4, 0.0)
    sigma = 0.02 * np.abs(h0)
    rng = np.random.default_rng(7)
    est, std = [], []
    for _ in range(40):
        h = h0 + sigma * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) / 2**.5
        fit = fit_fts3(f, h, np.abs(h) / sigma, estimate_delay=False)
        est.append([fit.f0_hz, fit.zeta, fit.tau_s, fit.gain])
        std.append([fit.std[k] for k in ("f0_hz", "zeta", "tau_s", "gain")])
    ratio = np.std(est, axis=0, ddof=1) / np.mean(std, axis=0)
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio


@pytest.mark.slow
def test_rational_mode_std_calibrated_over_seeds():
    """The mode std propagated from the weighted-Jacobian covariance of a rational fit is
    within 1.5x of the scatter over 40 seeds (frequency and damping of both modes)."""
    f = np.linspace(100, 8000, 600)
    h0 = _two_mode(f)
    sigma = 0.01 * np.median(np.abs(h0))
    rng = np.random.default_rng(3)
    est, std = [], []
    for _ in range(40):
        h = h0 + sigma * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
        w = np.full(f.size, 1 / sigma)
        fit = vector_fit(f, h, w, n_poles=5, n_zeros=2)
        u = rational_uncertainty(f, h, w, fit.response(f), fit.zeros, fit.poles)
        assert u is not None
        est.append([m[k] for m in u.modes for k in ("f_hz", "zeta")])
        std.append([m[k] for m in u.modes for k in ("f_std_hz", "zeta_std")])
    ratio = np.std(est, axis=0, ddof=1) / np.mean(std, axis=0)
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio


@pytest.mark.slow
def test_single_chirp_keeps_only_trusted_lines():
    """One 10 Hz-10 kHz chirp at 50 kHz, clean: the estimate is the full-record ratio, every
    stored line has a high coherence (the Hann-tapered Welch estimate read ~0 above 5 kHz),
    and zeta does not depend on the band start."""
    fs = 50e3
    plant = parse_artefact(FTS_PLANT, "plant")
    _, u = chirp(10, 10000, 0.5, fs, 1.0)
    y, _ = simulate_plant_measurement(plant, u, fs, noise=1e-4, noise_relative=True)
    r1 = identify(TimeSeries(fs, u, y), IdentifyOptions(fmin=10))
    r2 = identify(TimeSeries(fs, u, y), IdentifyOptions(fmin=200))
    assert r1.estimate.method.startswith("sweep-ratio")
    coh = np.asarray(r1.artefact.frf.coherence)
    fk = np.asarray(r1.artefact.frf.freq_hz)
    hi = (fk > 5000) & (fk < 9500)
    assert np.any(hi) and np.min(coh[hi]) > 0.9
    def zeta(r):  # the default chooses the structure: the mode's damping, either way
        return min(r.artefact.fit.modes, key=lambda m: abs(m.f_hz - 3215.0)).zeta

    assert zeta(r1) == pytest.approx(zeta(r2), rel=0.01)
    assert zeta(r1) == pytest.approx(0.008, rel=0.05)
    assert any(s.count > 0 for s in r1.artefact.fit.screened)  # the lines above the sweep


def test_multisine_unexcited_lines_reported():
    """A multisine whose lines stop at 2 kHz: the lines above are dropped (input >= 40 dB
    below), and the report counts them."""
    fs = 20e3
    plant = parse_artefact(FTS_PLANT, "plant")
    _, u, _ = multisine(20, 2000, 0.05, fs, 1.0, periods=4, seed=1)
    y, _ = simulate_plant_measurement(plant, u, fs, noise=0.002, noise_relative=True, seed=1)
    r = identify(TimeSeries(fs, u, y), IdentifyOptions(model="rational", n_poles=2, n_zeros=0,
                                                       skip_periods=1, fmax=5000))
    sc = r.artefact.fit.screened
    assert sc and sc[0].count > 0 and min(sc[0].freq_hz) > 2000
    assert r.artefact.fit.lines_used == len(r.artefact.frf.freq_hz)


def test_validate_option_and_units_from_header(tmp_path: Path):
    """--validate OTHER reports the validation NRMSE; a y_um column is read as um (said in the
    summary and stored in the notes); a um column read as metres draws the implausible-gain
    warning naming --output-unit."""
    fs = 50e3
    plant = parse_artefact(FTS_PLANT, "plant")
    t, u = chirp(10, 5000, 0.4, fs, 1.0)
    for seed, name in ((0, "a.csv"), (1, "b.csv")):
        y, _ = simulate_plant_measurement(plant, u, fs, noise=0.005, noise_relative=True,
                                          seed=seed)
        np.savetxt(tmp_path / name, np.column_stack([t, u, y * 1e6]), delimiter=",",
                   header="t,u,y_um", comments="", fmt="%.10g")
    out = tmp_path / "p.json"
    r = run_fts("identify", str(tmp_path / "a.csv"), "--validate", str(tmp_path / "b.csv"),
                "--model", "fts3", "--fmin", "10", "--fmax", "5000", "-o", str(out))
    assert r.code == 0, r.stderr
    assert "taken from its name" in r.stderr and "held-out NRMSE" in r.stderr
    assert "the validation data" in " ".join(r.stderr.split())
    p = load_artefact(out, "plant")
    assert p.model.params.gain == pytest.approx(1.1013e-6, rel=0.02)
    assert any("um" in n for n in p.fit.notes)
    data = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=1)
    np.savetxt(tmp_path / "c.csv", data, delimiter=",", header="t,u,y", comments="",
               fmt="%.10g")
    r = run_fts("identify", str(tmp_path / "c.csv"), "--fmin", "10", "--fmax", "5000", "-o",
                str(tmp_path / "q.json"))
    assert r.code == 0 and "is the output in um? give the output unit (--output-unit)" in \
        " ".join(r.stderr.split())


@pytest.mark.parametrize("args, needle", [
    (("--validate", "missing.csv"), "missing.csv"),
    (("--model", "rational", "--order", "auto", "--max-order", "1"), "--max-order"),
    (("--model", "rational", "--poles", "0"), "--poles"),
])
def test_bad_identify_options_one_line(tmp_path: Path, args, needle):
    f = np.linspace(10, 1000, 100)
    _write_frf(tmp_path / "frf.csv", f, _two_mode(f))
    out = tmp_path / "plant.json"
    r = run_fts("identify", str(tmp_path / "frf.csv"), "-o", str(out), *args, cwd=tmp_path)
    assert r.code == 2 and r.stderr.count("\n") == 1 and needle in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not out.exists()
