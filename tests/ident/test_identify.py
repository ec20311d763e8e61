"""Identification (issue #9): round trips on the FTS plant, real measured data, formats."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.ident.frf import detect_period, estimate_frf, mimo_periodic_frf
from fts_tool.ident.identify import IdentifyOptions, identify
from fts_tool.ident.measure import simulate_plant_measurement as simulate_measurement
from fts_tool.io import FrfTable, TimeSeries, read_frf_csv, read_timeseries
from fts_tool.sim import chirp, multisine

from ..conftest import FTS_PLANT, require_data

TRUE = {"gain": 1.1013e-6, "f0_hz": 3215.0, "zeta": 0.008, "tau_s": 1.5e-4}
FS = 50e3


@pytest.fixture(scope="module")
def plant():
    return parse_artefact(FTS_PLANT, "plant")


@pytest.fixture(scope="module")
def sweep():
    # the FTS paper's sweep: 1 V, linear 10 Hz -> 5 kHz (Sec. IV-A), sampled at 50 kHz
    return chirp(10, 5000, 2.0, FS, 1.0, tail_s=0.1)


def _fit(plant, u, seed, hysteresis=0.0, **kw):
    y, _ = simulate_measurement(plant, u, FS, noise=0.005, noise_relative=True,
                                hysteresis=hysteresis, seed=seed)
    kw.setdefault("model", "fts3")  # these tests are of the Eq. 8 fit itself
    return identify(TimeSeries(FS, u, y), IdentifyOptions(fmin=10, fmax=5000, **kw))


@pytest.mark.parametrize("seed", [0, 1])
def test_round_trip_eq19_noise(plant, sweep, seed):
    """0.5 % output noise, ZOH: f0 within 0.2 %, zeta 5 %, tau 5 %, eps 2 %, delay ~ half a
    sample (the ZOH's delay)."""
    r = _fit(plant, sweep[1], seed)
    p = r.artefact.model.params
    assert p.f0_hz == pytest.approx(TRUE["f0_hz"], rel=0.002)
    assert p.zeta == pytest.approx(TRUE["zeta"], rel=0.05)
    assert p.tau_s == pytest.approx(TRUE["tau_s"], rel=0.05)
    assert p.gain == pytest.approx(TRUE["gain"], rel=0.02)
    assert r.artefact.model.delay_s * FS == pytest.approx(0.5, abs=0.05)
    assert r.artefact.fit.nrmse < 0.05


@pytest.mark.slow
def test_reported_std_matches_scatter_over_seeds(plant, sweep):
    """The Jacobian std describes the noise-induced scatter: over 5 seeds the sample std of
    each parameter is within a factor 3 of the mean reported std. (The small systematic
    offset from the ZOH's sinc droop, which no pure delay models, is not in the std: see
    docs/reproduction.md.)"""
    fits = [_fit(plant, sweep[1], s) for s in range(5)]
    for key in ("f0_hz", "zeta", "tau_s", "gain"):
        vals = np.array([getattr(r.artefact.model.params, key) for r in fits])
        stds = np.array([r.artefact.fit.param_std[key] for r in fits])
        assert np.std(vals, ddof=1) < 3 * np.mean(stds), key


def test_round_trip_with_hysteresis(plant, sweep):
    """With ~10 % Bouc-Wen hysteresis on the input: f0 within 0.5 %, zeta 20 %, tau 15 %; the
    gain is the best linear approximation's, lower than the small-signal one, and the fit
    warns."""
    r = _fit(plant, sweep[1], 0, hysteresis=0.10)
    p = r.artefact.model.params
    assert p.f0_hz == pytest.approx(TRUE["f0_hz"], rel=0.005)
    assert p.zeta == pytest.approx(TRUE["zeta"], rel=0.20)
    assert p.tau_s == pytest.approx(TRUE["tau_s"], rel=0.15)
    assert p.gain < TRUE["gain"]
    assert any("best linear approximation" in w for w in r.artefact.fit.warnings)


def test_no_delay_option(plant, sweep):
    """The plant's own delay fixed at 0: the model's delay is the DAQ hold's half sample."""
    r = _fit(plant, sweep[1], 0, estimate_delay=False)
    assert r.artefact.model.delay_s == r.artefact.model.hold_delay_s == 0.5 / FS


def test_periodic_multisine_detected_and_averaged(plant):
    t, u, p = multisine(20, 5000, 0.04, FS, 1.0, periods=6, seed=2)
    assert detect_period(u) == p
    y, _ = simulate_measurement(plant, u, FS, noise=0.01, noise_relative=True, seed=3)
    est = estimate_frf(u, y, FS, skip_periods=1)
    assert est.method == "periodic" and est.n_averages == 5 and est.variance is not None
    r = identify(TimeSeries(FS, u, y), IdentifyOptions(model="fts3", skip_periods=1))
    assert r.artefact.model.params.f0_hz == pytest.approx(3215, rel=0.002)


def test_force_channel_shares_poles():
    """Two outputs (--force-col): the force model (collocated, biproper) shares the position
    model's denominator and reproduces Eq. 34's force channel."""
    lens = parse_artefact({"schema": "fts.plant/1", "model": {
        "num": [1.0], "den": [1 / 5.606e6, 214 / 5.606e6, 1.0]},
        "force_model": {"num": [2.141, 736.4, 6.072e6], "den": [1.0, 214.0, 5.606e6]}}, "plant")
    fs = 10e3
    t, u, p = multisine(5, 2000, 0.5, fs, 1.0, periods=4, seed=1)
    y, force = simulate_measurement(lens, u, fs, seed=0)
    r = identify(TimeSeries(fs, u, y, force),
                 IdentifyOptions(model="rational", n_poles=2, n_zeros=0, skip_periods=1,
                                 estimate_delay=False, fmax=1000))
    fm = r.artefact.force_model
    assert fm.den == r.artefact.model.den
    # delay-independent checks (the ZOH adds half a sample of phase): Eq. 34's feed-through
    # 2.141 and DC gain 6.072e6 / 5.606e6, and the shared resonance sqrt(5.606e6) rad/s
    assert fm.num[0] / fm.den[0] == pytest.approx(2.141, rel=0.02)
    assert fm.num[-1] / fm.den[-1] == pytest.approx(6.072e6 / 5.606e6, rel=0.01)
    wn = np.abs(np.roots(fm.den))
    assert wn == pytest.approx(np.sqrt(5.606e6), rel=0.01)


def test_motor_bench_two_mass():
    """Real data (Beauduin 2014, FdiTools, MIT): current -> motor angle, multisine 11-250 Hz,
    20 periods of 2500 samples at 2.5 kHz. 4 poles (rigid-body pair near the origin + the
    coupling resonance ~77 Hz) and 2 zeros (anti-resonance ~53 Hz), each within 3 %."""
    d = np.load(require_data("motorbench", "motorbench_multisineA.npz"))
    ts = TimeSeries(float(d["fs"]), d["iq_A"], d["theta_motor_rad"])
    r = identify(ts, IdentifyOptions(model="rational", n_poles=4, n_zeros=2, skip_periods=1,
                                     fmin=10, fmax=250))
    poles = np.roots(r.artefact.model.den)
    zeros = np.roots(r.artefact.model.num)
    pf = np.sort(np.abs(poles)) / (2 * np.pi)
    assert pf[2] == pytest.approx(77, rel=0.03) and pf[3] == pytest.approx(77, rel=0.03)
    assert pf[1] < 10  # the rigid-body pair: at or near the origin, below the band
    assert np.sort(np.abs(zeros))[0] / (2 * np.pi) == pytest.approx(53, rel=0.03)
    assert np.all(poles.real <= 0)
    assert r.artefact.fit.nrmse < 0.15


def _fsm_frf(level: str):
    base = require_data("fsm")
    u = np.load(base / "data" / f"u_{level}_train.npy")
    y = np.load(base / "data" / f"y_{level}_train.npy")
    fs, groups = 6400.0, []
    for g in range(2):
        groups.append(mimo_periodic_frf(u[:, :, 3 * g:3 * g + 3], y[:, :, 3 * g:3 * g + 3], fs))
    common = np.intersect1d(groups[0][0], groups[1][0])
    g11 = np.mean([G[np.isin(f, common), 0, 0] for f, G in groups], axis=0)
    return common, g11


def _bla_modes(level: str) -> np.ndarray:
    """Natural frequencies of the published 28th-order discrete-time BLA (Floren 2026)."""
    with zipfile.ZipFile(require_data("fsm", "baseline_models", f"bla_{level}.zip")) as z:
        raw = z.read("weights.eqx")
    stream = io.BytesIO(raw)
    A = np.load(stream).astype(float)
    for _ in range(3):
        np.load(stream)
    ts = float(np.load(stream))
    s = np.log(np.linalg.eigvals(A).astype(complex)) / ts
    return np.sort(np.abs(s[s.imag > 0])) / (2 * np.pi)


@pytest.mark.slow
def test_fsm_channel_11_rational(tmp_path: Path):
    """Real data (CubeSpec FSM, Floren et al. 2024, CC BY 4.0), 100 mV, channel 1 -> 1 FRF
    from the MIMO multisines: 20 poles (10 pairs) over 1-3000 Hz reach NRMSE <= 7 %, and the
    modes near 641, 814, 924, 1002 Hz lie within 0.5 % of the published BLA's."""
    f, h = _fsm_frf("100mV")
    path = tmp_path / "frf.csv"
    np.savetxt(path, np.column_stack([f, h.real, h.imag]), delimiter=",", header="freq_hz,re,im",
               comments="")
    table = read_frf_csv(path)
    r = identify(table, IdentifyOptions(model="rational", n_poles=20, n_zeros=20, fmin=1,
                                        fmax=3000, estimate_delay=False))
    assert r.artefact.fit.nrmse <= 0.07
    poles = np.roots(r.artefact.model.den)
    fitted = np.abs(poles[poles.imag > 0]) / (2 * np.pi)
    bla = _bla_modes("100mV")
    for target in (641, 814, 924, 1002):
        ref = bla[np.argmin(np.abs(bla - target))]
        got = fitted[np.argmin(np.abs(fitted - ref))]
        assert got == pytest.approx(ref, rel=0.005), (target, ref, got)


def test_frf_csv_formats(tmp_path: Path):
    f = np.linspace(10, 100, 10)
    h = 1 / (1 + 1j * f / 30)
    p1 = tmp_path / "a.csv"
    pairs = list(zip(f, h, strict=True))
    p1.write_text("freq_hz;re;im\n" + "\n".join(f"{a};{b.real};{b.imag}" for a, b in pairs))
    p2 = tmp_path / "b.csv"
    p2.write_text("freq_hz mag_db phase_deg coherence\n" + "\n".join(
        f"{a} {20 * np.log10(abs(b))} {np.degrees(np.angle(b))} 0.99" for a, b in pairs))
    for p in (p1, p2):
        t = read_frf_csv(p)
        assert isinstance(t, FrfTable)
        np.testing.assert_allclose(t.h, h, rtol=1e-9)
    assert read_frf_csv(p2).coherence is not None


def test_npz_and_mat_inputs(tmp_path: Path):
    from scipy.io import savemat

    t = np.arange(1000) / 1e3
    u, y = np.sin(2 * np.pi * 7 * t), np.cos(2 * np.pi * 7 * t)
    np.savez(tmp_path / "d.npz", t=t, u=u, y=y)
    savemat(tmp_path / "d.mat", {"t": t, "u": u, "y": y})
    for name in ("d.npz", "d.mat"):
        ts = read_timeseries(tmp_path / name)
        assert ts.fs == pytest.approx(1e3) and np.allclose(ts.y, y)


@pytest.mark.slow
def test_order_auto_finds_three_modes():
    """--order auto on a synthetic three-mode FRF (pairs at 300, 800, 1500 Hz, zeta 1 %):
    the validation scan settles on 6 poles and the fit recovers the modes."""
    f = np.linspace(50, 2500, 1500)
    s = 2j * np.pi * f
    h = sum(g / (s**2 + 2 * 0.01 * (2 * np.pi * fn) * s + (2 * np.pi * fn) ** 2)
            for fn, g in ((300, 1e3), (800, -2e3), (1500, 5e3)))
    r = identify(FrfTable(f, h), IdentifyOptions(model="rational", order_auto=True,
                                                 estimate_delay=False))
    assert "order auto: 6 poles" in r.artefact.fit.method
    poles = np.roots(r.artefact.model.den)
    got = np.sort(np.abs(poles[poles.imag > 0])) / (2 * np.pi)
    np.testing.assert_allclose(got, [300, 800, 1500], rtol=1e-3)
