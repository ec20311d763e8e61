"""`fts identify` with no modelling option (issue 23): the structure, order, delay and
weighting the data call for, judged against the true plant (evaluated here with numpy), or
a flagged model and exit 1; no nonlinearity alarm on linear data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fts_tool.ident.identify import IdentifyOptions, identify
from fts_tool.ident.measure import nonlinear_distortion_db
from fts_tool.io import FrfTable, TimeSeries
from fts_tool.lti import Tf
from fts_tool.systems import model_tf

from ..conftest import run_fts


def _nrmse(m: np.ndarray, p: np.ndarray) -> float:
    return float(np.linalg.norm(m - p) / np.linalg.norm(p))


def _rel(m: np.ndarray, p: np.ndarray) -> float:
    """RMS relative error, |M/P - 1|: every decade of the response alike."""
    return float(np.sqrt(np.mean(np.abs(m / p - 1) ** 2)))


def _noisy(h: np.ndarray, rel: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return h * (1 + rel * (rng.standard_normal(h.size) + 1j * rng.standard_normal(h.size))
                / np.sqrt(2))


def _voice_coil(f: np.ndarray) -> np.ndarray:
    """1/(m s^2) with flexible modes at 3 and 6.5 kHz and an anti-resonance at 3.5 kHz."""
    s = 2j * np.pi * f
    w1, w2, wz = 2 * np.pi * 3000, 2 * np.pi * 6500, 2 * np.pi * 3500
    return (s**2 / wz**2 + 2 * 0.01 * s / wz + 1) / (0.05 * s**2) / (
        (s**2 / w1**2 + 2 * 0.02 * s / w1 + 1) * (s**2 / w2**2 + 2 * 0.015 * s / w2 + 1))


def test_double_integrator_keeps_its_modes_three_decades_down():
    """The plain NRMSE of a 1/s^2 stage sees its lowest lines only: a 2-pole model scores
    0.6 % on it. The default finds both modes and is within 1.5 % (relative) of the truth."""
    f = np.linspace(10, 10e3, 1500)
    h = _noisy(_voice_coil(f), 0.01, 0)
    r = identify(FrfTable(f, h, input_unit="A", output_unit="m"))
    tf = model_tf(r.artefact.model)
    assert _rel(tf.response_hz(f), _voice_coil(f)) < 0.015
    modes = np.sort(np.abs(tf.poles[tf.poles.imag > 0])) / (2 * np.pi)
    for target in (3000, 6500):
        assert np.min(np.abs(modes - target)) < 0.01 * target
    chosen = [row for row in r.artefact.fit.structure_scan if row.chosen]
    assert chosen and chosen[0].weighting == "noise"


def test_delay_is_a_delay_not_right_half_plane_zeros():
    """Two modes and a 20 us delay (no hold: a measured FRF), 0.3 % noise: the default keeps
    the delay and no right-half-plane zero; a model that mimics the delay's phase with
    zero pairs validates no better and has more parameters."""
    f = np.linspace(20, 4000, 1600)
    s = 2j * np.pi * f
    w1, w2 = 2 * np.pi * 900, 2 * np.pi * 2600
    p = 1e-6 / ((s**2 / w1**2 + 2 * 0.02 * s / w1 + 1) * (s**2 / w2**2 + 2 * 0.01 * s / w2 + 1))
    true = p * np.exp(-s * 20e-6)
    r = identify(FrfTable(f, _noisy(true, 0.003, 1)))
    tf = model_tf(r.artefact.model)
    assert r.artefact.model.delay_s == pytest.approx(20e-6, abs=3e-6)
    assert not np.any(tf.zeros.real > 0)
    assert _nrmse(tf.response_hz(f), true) < 0.01


def test_analyser_coherence_dip_at_the_dominant_mode_does_not_drop_it(tmp_path: Path):
    """An analyser FRF whose coherence falls to 0.3 over the dominant resonance (an H1
    estimate's leakage bias, not noise): weighting by that coherence would ignore the mode;
    the default keeps it within 1 % of its frequency and 2 % of the truth."""
    f = np.linspace(50, 5000, 1000)
    s = 2j * np.pi * f
    w0, w1 = 2 * np.pi * 1800, 2 * np.pi * 4200
    true = 2e-6 / ((s**2 / w0**2 + 2 * 0.01 * s / w0 + 1) * (s**2 / w1**2 + 2 * 0.02 * s / w1 + 1))
    coh = np.clip(0.995 - 0.7 * np.exp(-(((f - 1800) / 60) ** 2)), 0, 1)
    h = _noisy(true, 0.002, 2)
    path = tmp_path / "analyser.csv"
    with open(path, "w") as fh:
        fh.write("Analyzer export\nAverages: 10\nFrequency (Hz),Magnitude (dB),Phase (deg),"
                 "Coherence\n")
        np.savetxt(fh, np.column_stack([f, 20 * np.log10(np.abs(h)), np.degrees(np.angle(h)),
                                        coh]), delimiter=",", fmt="%.10g")
    out = tmp_path / "p.json"
    r = run_fts("identify", str(path), "-o", str(out))
    assert r.code == 0, r.stderr
    plant = json.loads(out.read_text())
    z = plant["model"]["zpk"]
    poles = np.asarray(z["poles_re"]) + 1j * np.asarray(z["poles_im"])
    modes = np.abs(poles[poles.imag > 0]) / (2 * np.pi)
    assert np.min(np.abs(modes - 1800)) < 18
    from fts_tool.artefacts import load_artefact

    m = model_tf(load_artefact(out, "plant").model).response_hz(f)
    assert _nrmse(m, true) < 0.02


def test_unresolved_doublets_are_removed_at_a_fixed_order():
    """One mode and 1 % noise fitted with 20 poles: the extra poles the noise would take are
    removed where no line resolves them (closer and narrower than the line spacing) or the
    error does not need them; none of that kind is left."""
    f = np.linspace(100, 3000, 600)
    s = 2j * np.pi * f
    w0 = 2 * np.pi * 1500
    true = 1 / (s**2 / w0**2 + 2 * 0.02 * s / w0 + 1)
    r = identify(FrfTable(f, _noisy(true, 0.01, 3)), IdentifyOptions(model="rational",
                                                                     n_poles=20))
    tf = model_tf(r.artefact.model)
    df = float(np.median(np.diff(f)))
    up_p = tf.poles[tf.poles.imag > 0]
    up_z = tf.zeros[tf.zeros.imag > 0]
    for p in up_p:
        close = up_z[np.abs(up_z - p) / (2 * np.pi) < df] if up_z.size else up_z
        narrow = abs(p.real) / np.pi < df
        assert not (close.size and narrow), p
    assert _nrmse(tf.response_hz(f), true) < 0.01


def test_noise_only_is_flagged_and_exits_1(tmp_path: Path):
    """An output that is noise, unrelated to the input: the artefact is written and flagged,
    the summary says NOT VALIDATED and what to try, the exit code is 1."""
    rng = np.random.default_rng(4)
    n, fs = 8192, 10e3
    u = rng.standard_normal(n)
    y = 1e-6 * rng.standard_normal(n)
    path = tmp_path / "noise.csv"
    np.savetxt(path, np.column_stack([np.arange(n) / fs, u, y]), delimiter=",",
               header="t,u,y", comments="")
    out = tmp_path / "p.json"
    r = run_fts("identify", str(path), "-o", str(out))
    assert r.code == 1, r.stderr
    text = " ".join(r.stderr.split())
    assert "NOT VALIDATED" in text and "--max-validation-error" in text
    fit = json.loads(out.read_text())["fit"]
    assert fit["flags"] and fit["validation_nrmse"] > fit["max_validation_error"] == 0.15
    assert "${" not in json.dumps(fit)  # no unfilled placeholder in the artefact


def _records(n_records: int):
    """Linear records of three plants and four excitations (a sweep, an odd-random
    multisine, band-limited noise, a multisine on every line), with 0.3-3 % output noise."""
    from scipy.signal import cont2discrete, dlsim, tf2ss

    from fts_tool.sim import chirp

    fs = 20e3
    rng = np.random.default_rng(11)
    plants = [([4e-6], np.polymul([1 / 6000, 1], [1 / (2 * np.pi * 2500) ** 2,
                                                   2 * 0.01 / (2 * np.pi * 2500), 1])),
              ([1e-6, 0, 1e-6 * (2 * np.pi * 1200) ** 2],
               np.polymul([1, 2 * 0.02 * 2 * np.pi * 900, (2 * np.pi * 900) ** 2],
                          [1, 2 * 0.01 * 2 * np.pi * 3000, (2 * np.pi * 3000) ** 2])),
              ([1.0], [1 / (2 * np.pi * 400), 1])]
    out = []
    for i in range(n_records):
        num, den = plants[i % 3]
        kind = i % 4
        if kind == 0:
            u = chirp(10, 6000, 0.5, fs, 1.0)[1]
            period = None
        elif kind in (1, 3):
            period = 2000
            k = np.arange(period // 2 + 1)
            lines = (k % 2 == 1) & (k * fs / period < 6000) if kind == 1 else \
                (k > 0) & (k * fs / period < 6000)
            if kind == 1:
                lines &= rng.random(k.size) > 1 / 3
            spec = np.where(lines, np.exp(2j * np.pi * rng.random(k.size)), 0)
            u = np.tile(np.fft.irfft(spec, period), 6)
            u /= np.max(np.abs(u))
        else:
            u = rng.standard_normal(10_000)
            period = None
        A, B, C, D, _ = cont2discrete(tf2ss(num, den), 1 / fs, method="zoh")
        y = dlsim((A, B, C, D, 1 / fs), u)[1][:, 0]
        y += (0.003 + 0.009 * (i % 4)) * np.std(y) * rng.standard_normal(y.size)
        model = Tf(np.asarray(num, float), np.asarray(den, float), 0.5 / fs)
        out.append((u, y, fs, model, period, kind == 0))
    return out


def test_no_nonlinearity_alarm_on_twenty_linear_records():
    """The distortion tests on 20 linear records (exact ZOH responses plus noise): no excess
    over the noise reaches the alarm's 10 dB (the old check fired on model error)."""
    for u, y, fs, model, period, sweep in _records(20):
        found = nonlinear_distortion_db(u, y, fs, model, 10.0, 6000.0, period=period,
                                        skip_periods=1 if period else 0, sweep=sweep,
                                        hold_s=0.5 / fs)
        assert found is None or found[0] <= 10.0, found


def test_hysteresis_is_detected_in_a_sweep_and_an_odd_multisine():
    """The same tests see 10 % Bouc-Wen hysteresis at the input of the FTS plant: in a 2 s
    sweep (its harmonics) and in an odd-random multisine (its idle lines)."""
    from fts_tool.artefacts import parse_artefact
    from fts_tool.ident.measure import simulate_plant_measurement
    from fts_tool.sim import chirp

    from ..conftest import FTS_PLANT

    plant = parse_artefact(FTS_PLANT, "plant")
    fs = 50e3
    model = model_tf(plant.model).with_delay(0.5 / fs)
    u = chirp(10, 5000, 2.0, fs, 1.0)[1]
    y, _ = simulate_plant_measurement(plant, u, fs, noise=0.005, noise_relative=True,
                                      hysteresis=0.1, seed=0)
    excess, level = nonlinear_distortion_db(u, y, fs, model, 10, 5000, sweep=True,
                                            hold_s=0.5 / fs)
    assert excess > 15 and level > -40
    rng = np.random.default_rng(3)
    n = 5000
    k = np.arange(n // 2 + 1)
    lines = (k % 2 == 1) & (k * fs / n <= 5000) & (rng.random(k.size) > 1 / 3)
    u = np.tile(np.fft.irfft(np.where(lines, np.exp(2j * np.pi * rng.random(k.size)), 0), n), 6)
    u /= np.max(np.abs(u))
    y, _ = simulate_plant_measurement(plant, u, fs, noise=0.005, noise_relative=True,
                                      hysteresis=0.1, seed=0)
    excess, _ = nonlinear_distortion_db(u, y, fs, model, 10, 5000, period=n, skip_periods=1)
    assert excess > 20


@pytest.mark.slow
def test_no_nonlinearity_warning_from_identify_on_linear_records():
    """The whole command on the 20 linear records: no 'responds nonlinearly' warning."""
    for u, y, fs, _, _, _ in _records(20):
        r = identify(TimeSeries(fs, u, y), IdentifyOptions(fmax=6000))
        assert not any("nonlinearly" in w for w in r.artefact.fit.warnings)


def _sweep_record(silence_s: float = 0.3):
    """A logarithmic sweep 20 Hz - 6 kHz, 3 s at 25 kHz, with silence before and after (the
    DAQ starts first), through a two-mode stage behind a zero-order hold (its exact ZOH
    equivalent), 0.5 % output noise."""
    from scipy.signal import cont2discrete, dlsim, tf2ss

    fs, dur = 25e3, 3.0
    t = np.arange(int(dur * fs)) / fs
    k = np.log(6000 / 20) / dur
    sweep = np.sin(2 * np.pi * 20 * (np.exp(k * t) - 1) / k)
    z = np.zeros(int(silence_s * fs))
    u = np.concatenate([z, sweep, z])
    w1, w2, wz = 2 * np.pi * 1300, 2 * np.pi * 4100, 2 * np.pi * 3200
    num = 1e-6 * np.polymul([1 / wz**2, 2 * 0.01 / wz, 1], [1.0])
    den = np.polymul([1 / w1**2, 2 * 0.015 / w1, 1], [1 / w2**2, 2 * 0.01 / w2, 1])
    A, B, C, D, _ = cont2discrete(tf2ss(num, den), 1 / fs, method="zoh")
    y = dlsim((A, B, C, D, 1 / fs), u)[1][:, 0]
    y = y + 0.005 * np.std(y) * np.random.default_rng(12).standard_normal(y.size)
    return fs, u, y, num, den, (A, B, C, D)


@pytest.mark.slow
def test_a_sweep_as_a_time_series_is_within_1_5x_of_its_own_frf(tmp_path: Path):
    """The same swept sine given as a time series (silence before and after it) and as the
    FRF an analyser computes from it (the full-record ratio Y/U on the swept lines, written
    here with numpy): the time series is estimated from the sweep's own lines (no Welch
    smoothing) and its model is within 1.5x of the FRF's model's error, each against what it
    describes (the plant with the hold's half sample; the exact sampled response)."""
    fs, u, y, num, den, (A, B, C, D) = _sweep_record()
    r_ts = identify(TimeSeries(fs, u, y))
    est = r_ts.artefact.fit.estimator
    # the sweep's own lines (0.28 Hz), merged to at most 4096 in the band (1.7 Hz): not a
    # Welch average's 6-12 Hz
    assert est.method == "sweep-ratio" and est.resolution_hz <= 6 * fs / u.size + 1e-9
    assert "full-record ratio" in est.description
    U, Y = np.fft.rfft(u), np.fft.rfft(y)
    f = np.fft.rfftfreq(u.size, 1 / fs)
    lines = (f >= 25) & (f <= 5800)
    path = tmp_path / "sweep_frf.csv"
    np.savetxt(path, np.column_stack([f[lines], (Y / U)[lines].real, (Y / U)[lines].imag]),
               delimiter=",", header="freq_hz,re,im", comments="")
    from fts_tool.io import read_measurement

    r_frf = identify(read_measurement(path))
    fg = np.linspace(30, 5500, 3000)
    s = 2j * np.pi * fg
    cont = np.polyval(num, s) / np.polyval(den, s) * np.exp(-s * 0.5 / fs)
    zz = np.exp(s / fs)
    sampled = np.array([(C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B))[0, 0] + D[0, 0]
                        for z in zz])
    e_ts = _nrmse(model_tf(r_ts.artefact.model).response_hz(fg), cont)
    e_frf = _nrmse(model_tf(r_frf.artefact.model).response_hz(fg), sampled)
    assert e_ts <= 1.5 * e_frf, (e_ts, e_frf)
    assert e_ts < 0.02
