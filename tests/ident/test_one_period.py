"""A record that is one period of a multisine (issue 14): detected by its leakage-free DFT, and
its lines screened without a noise estimate (the DaISy robot arm, a measured input)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fts_tool.artefacts import load_artefact
from fts_tool.ident.frf import detect_period, estimate_frf, is_one_period
from fts_tool.sim import chirp
from fts_tool.systems import model_tf

from ..conftest import require_data, run_fts


def _odd_multisine(n: int, lines: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    spec = np.zeros(n // 2 + 1, complex)
    spec[lines] = np.exp(2j * np.pi * rng.random(lines.size))
    return np.fft.irfft(spec, n)


def test_one_period_is_told_from_noise_chirps_and_a_cut_period():
    rng = np.random.default_rng(3)
    n = 1024
    x = _odd_multisine(n, np.arange(1, 200, 2), rng)
    assert detect_period(x) is None and is_one_period(x)
    assert not is_one_period(rng.standard_normal(n))
    assert not is_one_period(chirp(10.0, 300.0, n / 1000.0, 1000.0, 1.0)[1])
    assert not is_one_period(np.tile(x, 2)[:1500])  # one and a half periods: it leaks


def test_one_period_lines_below_the_excited_cluster_are_dropped():
    """One period of an odd multisine whose measured input also carries even-line content 25 dB
    down (distortion, noise): only the odd lines are kept; a flat multisine keeps them all."""
    rng = np.random.default_rng(4)
    n, fs = 1024, 1000.0
    odd = np.arange(1, 200, 2)
    u = _odd_multisine(n, odd, rng)
    even = _odd_multisine(n, np.arange(2, 200, 2), rng) * 10 ** (-25 / 20)
    # y: a first-order plant's exact periodic response, from the DFT
    k = np.arange(n // 2 + 1)
    g = 1 / (1 + 1j * k * fs / n / 50.0)
    y = np.fft.irfft(np.fft.rfft(u + even) * g, n)
    est = estimate_frf(u + even, y, fs)
    assert est.period_samples == n and est.n_averages == 1
    assert np.array_equal(np.rint(est.freq_hz * n / fs).astype(int), odd)
    assert est.h == pytest.approx(g[odd], rel=1e-9)
    assert any("separate cluster" in why and lines.size == 99 for why, lines in est.screened)
    flat = estimate_frf(u, np.fft.irfft(np.fft.rfft(u) * g, n), fs)
    assert flat.freq_hz.size == odd.size
    assert not any("separate cluster" in why for why, _ in flat.screened)


def test_daisy_robot_arm_with_defaults(tmp_path: Path):
    """Real data (DaISy 96-009: flexible robot arm, measured reaction torque -> arm
    acceleration, 1024 samples = one period of an odd multisine, normalised sample rate) with
    only --model rational --order auto: the record is read as one period, the even lines
    (measured-input content 15-40 dB below the multisine's) are screened out, the held-out
    validation NRMSE is <= 5.5 %, the stored model's error recomputed from numpy's DFT of the
    raw columns equals the reported one, and its two lowest modes sit at the peaks of the raw
    |Y/U| (within 3 lines of the odd grid)."""
    raw = np.loadtxt(require_data("daisy", "robot_arm.csv"), delimiter=",", skiprows=1)
    u, y = raw[:, 0], raw[:, 1]
    n = u.size
    csv = tmp_path / "robot.csv"
    np.savetxt(csv, np.column_stack([np.arange(n), u, y]), delimiter=",", header="t,u,y",
               comments="")
    out = tmp_path / "plant.json"
    # the input is a measured reaction torque, not a DAQ's held command: no hold to take out
    r = run_fts("identify", str(csv), "--model", "rational", "--order", "auto",
                "--output-unit", "m", "--hold", "none", "-o", str(out))
    assert r.code == 0, r.stderr
    assert "periodic FRF (1 averages)" in r.stderr and "separate cluster" in r.stderr
    plant = load_artefact(out, "plant")
    assert plant.fit.validation_nrmse is not None and plant.fit.validation_nrmse <= 0.055
    used = np.asarray(plant.frf.freq_hz)
    lines = np.rint(used * n).astype(int)
    assert np.all(lines % 2 == 1) and lines.size >= 90
    U, Y = np.fft.rfft(u), np.fft.rfft(y)
    h = Y[lines] / U[lines]
    m = model_tf(plant.model).response_hz(used)
    nrmse = float(np.linalg.norm(m - h) / np.linalg.norm(h))
    assert plant.fit.nrmse == pytest.approx(nrmse, abs=1e-3) and nrmse <= 0.03
    mag = np.abs(h)
    peaks = [used[i] for i in range(1, mag.size - 1) if mag[i] > max(mag[i - 1], mag[i + 1])
             and mag[i] > 0.1 * mag.max()]
    tf = model_tf(plant.model)
    modes = np.sort(np.abs(tf.poles[tf.poles.imag > 0])) / (2 * np.pi)
    assert len(peaks) == 2
    for pk, mode in zip(peaks, modes[:2], strict=True):
        assert abs(mode - pk) <= 3 * 2 / n, (pk, mode)


def test_nls_jacobian_equals_finite_differences():
    """The exact d log M / d(root parameters) of the rational NLS against central differences
    of log eval_zpk (a complex pair and a real root, as zeros and as poles)."""
    from fts_tool.ident.rational import _dlog_droots, _from_params, _to_params, eval_zpk

    s = 2j * np.pi * np.geomspace(1, 1e4, 50)
    roots = np.array([-300 + 2000j, -300 - 2000j, -5000.0 + 0j])
    v = _to_params(roots)
    for sign in (-1.0, 1.0):
        cols = _dlog_droots(v, roots, s, sign)

        def logm(x, sign=sign):
            r = _from_params(x, roots)
            return np.log(eval_zpk(r, [], 1.0, s)) if sign < 0 else \
                np.log(eval_zpk([], r, 1.0, s))
        for j in range(v.size):
            e = np.zeros(v.size)
            e[j] = 1e-4 * max(1.0, abs(v[j]))
            fd = (logm(v + e) - logm(v - e)) / (2 * e[j])
            assert cols[j] == pytest.approx(fd, rel=1e-6, abs=1e-12)


def _plant(f):
    """A 1 kHz mode (zeta 0.02) with a 3 kHz pole, 1 um/V: the true response at f (Hz)."""
    s = 2j * np.pi * np.asarray(f, float)
    w0, tau = 2 * np.pi * 1000.0, 1 / (2 * np.pi * 3000.0)
    return 1e-6 * w0**2 / ((tau * s + 1) * (s**2 + 2 * 0.02 * w0 * s + w0**2))


def _periodic_record(u: np.ndarray, fs: float) -> np.ndarray:
    k = np.arange(u.size // 2 + 1)
    return np.fft.irfft(np.fft.rfft(u) * _plant(k * fs / u.size), u.size)


def test_filtered_noise_and_slow_inputs_are_not_periodic():
    """Low-pass filtered noise has empty lines above its band but is no multisine; a step or
    a slowly varying input nearly repeats at a lag of one sample but has no period."""
    from scipy.signal import butter, lfilter

    rng = np.random.default_rng(5)
    noise = lfilter(*butter(8, 0.1), rng.standard_normal(3 * 8192))[-8192:]
    assert not is_one_period(noise)
    step = np.r_[np.zeros(4000), np.ones(4192)] + 1e-3 * rng.standard_normal(8192)
    assert detect_period(step) is None
    slow = np.tile(_odd_multisine(4096, np.arange(1, 25, 2), rng), 5)
    assert detect_period(slow) == 4096


def test_noise_free_one_period_and_an_input_offset(tmp_path: Path):
    """Noise-free data: every order from 4 poles fits to rounding, and the smallest is chosen
    (it took 10 poles, one at 2e16 rad/s, 99.8 % off). A DC offset ten times the RMS on the
    input is not excitation: the lines are still found."""
    rng = np.random.default_rng(6)
    n, fs = 2048, 10e3
    u = _odd_multisine(n, np.arange(1, n // 4, 2), rng)
    y = _periodic_record(u, fs)
    for name, uu in (("clean", u), ("offset", u + 10 * np.std(u))):
        csv = tmp_path / f"{name}.csv"
        np.savetxt(csv, np.column_stack([np.arange(n) / fs, uu, y]), delimiter=",",
                   header="t,u,y", comments="")
        r = run_fts("identify", str(csv), "--model", "rational", "--order", "auto",
                    "--hold", "none", "-o", str(tmp_path / f"{name}.json"))
        assert r.code == 0, r.stderr
        plant = load_artefact(tmp_path / f"{name}.json", "plant")
        f = np.asarray(plant.frf.freq_hz)
        m = model_tf(plant.model).response_hz(f)
        assert np.linalg.norm(m - _plant(f)) / np.linalg.norm(_plant(f)) < 1e-4
        assert len(model_tf(plant.model).poles) == 4


def test_lines_without_output_are_screened():
    """Input content the plant never received (on the measured input only) gives lines with
    Y = 0 (one period, given): they are dropped and named, and the fit uses the others."""
    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.io import TimeSeries

    rng = np.random.default_rng(7)
    n, fs = 2048, 10e3
    u = _odd_multisine(n, np.arange(1, n // 4, 2), rng)
    y = _periodic_record(u, fs)
    measured = u + 10 ** (-15 / 20) * _odd_multisine(n, np.arange(2, n // 4, 2), rng)
    r = identify(TimeSeries(fs, measured, y), IdentifyOptions(model="rational", n_poles=4,
                                                              period_samples=n))
    reasons = [s.reason for s in r.artefact.fit.screened]
    assert any("no output response" in why for why in reasons)
    f = np.asarray(r.artefact.frf.freq_hz)
    assert np.all(np.rint(f * n / fs).astype(int) % 2 == 1)


@pytest.mark.slow  # 4 s; the noise-free case above also fails without the better-of-two rule
def test_rational_default_not_stuck_in_a_local_minimum():
    """One period of an odd multisine with 1 % output noise: the order scan's vector fits
    reach the noise (0.5 %), but SK + NLS at the chosen order settled on a spurious
    pole-zero pair near 3 Hz (2.5 % off the true plant); the better fit of the two is kept,
    and the model is within 0.3 % of the true plant."""
    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.io import TimeSeries

    rng = np.random.default_rng(8)
    n, fs = 4096, 10e3
    u = _odd_multisine(n, np.arange(1, n // 4, 2), rng)
    y = _periodic_record(u, fs)
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    r = identify(TimeSeries(fs, u, y), IdentifyOptions(model="rational", order_auto=True,
                                                       hold="none"))
    f = np.asarray(r.artefact.frf.freq_hz)
    m = model_tf(r.artefact.model).response_hz(f)
    assert np.linalg.norm(m - _plant(f)) / np.linalg.norm(_plant(f)) < 0.003


@pytest.mark.parametrize("model", ["rational", "fts3"])
def test_high_snr_chirp_uses_only_its_swept_band(model):
    """A 10 Hz-2 kHz linear chirp at 10 kHz through the plant's exact ZOH equivalent, output
    noise 1e-4 of its RMS: the lines above the sweep's end (input from the record's edges
    only, H biased by 30-60 %) are screened, and the merged lines' noise comes from their own
    differences; the fit is within 0.3 % of the true sampled response (it was 11 % for fts3,
    and 187 % / 608 % on noise-free data)."""
    from scipy.signal import cont2discrete, dlsim, tf2ss

    from fts_tool.ident.identify import IdentifyOptions, identify
    from fts_tool.io import TimeSeries

    fs = 10e3
    _, u = chirp(10.0, 2000.0, 2.0, fs, 1.0)
    w0, tau = 2 * np.pi * 1000.0, 1 / (2 * np.pi * 3000.0)
    num, den = [1e-6 * w0**2], np.polymul([tau, 1], [1, 2 * 0.02 * w0, w0**2])
    A, B, C, D, _ = cont2discrete(tf2ss(num, den), 1 / fs, method="zoh")
    y = dlsim((A, B, C, D, 1 / fs), u)[1][:, 0]
    y = y + 1e-4 * np.std(y) * np.random.default_rng(9).standard_normal(y.size)
    opts = IdentifyOptions(model=model, order_auto=model == "rational")
    r = identify(TimeSeries(fs, u, y), opts)
    assert any("outside the band the sweep ran through" in s.reason
               for s in r.artefact.fit.screened)
    f = np.asarray(r.artefact.frf.freq_hz)
    assert f.max() < 2100
    # the record is the plant behind a zero-order hold (dlsim of its exact ZOH equivalent):
    # identify takes the hold out, so the model is the continuous plant with the hold's
    # half sample of delay
    s = 2j * np.pi * f
    true = np.polyval(num, s) / np.polyval(den, s) * np.exp(-s * 0.5 / fs)
    m = model_tf(r.artefact.model).response_hz(f)
    assert np.linalg.norm(m - true) / np.linalg.norm(true) < 0.003


def test_fts3_outside_the_data_band_names_the_data_not_the_band_flags(tmp_path: Path):
    """fts3 on a band that misses the resonance: with no band given, the error names the
    data and points at the rational model; with --fmax it names the band flags."""
    f = np.geomspace(10, 500, 200)
    h = _plant(f)
    csv = tmp_path / "low.csv"
    np.savetxt(csv, np.column_stack([f, h.real, h.imag]), delimiter=",",
               header="freq_hz,re,im", comments="")
    r = run_fts("identify", str(csv), "--model", "fts3", "-o", str(tmp_path / "p.json"))
    assert r.code == 2 and r.stderr.count("\n") == 1
    assert r.stderr.startswith(f"fts: error: {csv}: the data's excited band")
    assert "--model rational" in r.stderr and not (tmp_path / "p.json").exists()
    r = run_fts("identify", str(csv), "--model", "fts3", "--fmax", "400", "-o",
                str(tmp_path / "p.json"))
    assert r.code == 2 and "--fmin/--fmax" in r.stderr
    # the default does not need the resonance in the band: it says why fts3 was not fitted
    r = run_fts("identify", str(csv), "-o", str(tmp_path / "p.json"))
    assert r.code == 0, r.stderr
    assert "fts3 (Eq. 8) not fitted" in " ".join(r.stderr.split())
