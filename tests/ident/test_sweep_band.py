"""The band a swept sine runs through, from the input alone (fts_tool.ident.frf.sweep_band),
against the start and end frequencies the sweep was generated with (scipy's chirp); and a
log sweep with a drifting output: no dynamics from lines below the sweep's start (they had
given a pole pair at 1.9 Hz and a right-half-plane zero at 3 Hz, exit 0)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from fts_tool.ident.frf import sweep_band
from fts_tool.ident.identify import identify
from fts_tool.io import TimeSeries
from fts_tool.systems import model_tf

FS = 25000.0


def _chirp(f0: float, f1: float, method: str, noise: float = 0.0, pad: int = 0) -> np.ndarray:
    t = np.arange(int(2.05 * FS)) / FS
    u = np.where(t < 2.0, signal.chirp(t, f0, 2.0, f1, method=method), 0.0)
    u = np.concatenate([np.zeros(pad), u])
    return u + noise * np.random.default_rng(0).standard_normal(u.size)


@pytest.mark.parametrize("method", ["linear", "logarithmic"])
@pytest.mark.parametrize("f0, f1", [(20, 8000), (5, 8000), (100, 8000), (8000, 20),
                                    (1, 2000)])
@pytest.mark.parametrize("noisy", [False, True])
def test_the_band_starts_a_fifth_below_the_sweeps_lowest_frequency(method, f0, f1, noisy):
    u = _chirp(f0, f1, method, noise=0.01 if noisy else 0.0, pad=5000 if noisy else 0)
    lo, hi = sweep_band(u, FS)
    # a 1 Hz start: 8 half periods span 0.6 s of the sweep, a coarser extrapolation
    assert lo == pytest.approx(0.8 * min(f0, f1), rel=0.2 if min(f0, f1) < 2 else 0.1)
    assert hi >= 0.95 * max(f0, f1)  # the end pieces' peaks, two of their lines up


def test_a_drifting_output_on_a_log_sweep_gives_no_dynamics_below_the_sweep():
    fs, n = 10000.0, 20000
    w0, z = 2 * np.pi * 800, 0.02
    # the plant behind a DAQ's hold, exactly: its state space discretised with the ZOH
    a, b, c, d = signal.tf2ss([1e-6 * w0**2], [1, 2 * z * w0, w0**2])
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), 1 / fs, "zoh")
    t = np.arange(n) / fs
    u = signal.chirp(t, 20, t[-1], 4000, method="logarithmic")
    y = signal.dlsim((ad, bd, cd, dd, 1 / fs), u)[1].ravel()
    rng = np.random.default_rng(1)
    y = y + 0.2e-6 * t + 0.005 * np.std(y) * rng.standard_normal(n)  # 0.2 um/s of drift
    r = identify(TimeSeries(fs=fs, u=u, y=y))
    fit, model = r.artefact.fit, r.artefact.model
    assert fit is not None and model is not None
    assert 15 < fit.fmin_hz < 20  # from the sweep's start, a fifth of margin
    tf = model_tf(model)
    assert all(abs(p) > 2 * np.pi * 15 for p in tf.poles)
    assert not any(zr.real > 0 and abs(zr) < 2 * np.pi * 1000 for zr in tf.zeros)
    f = np.geomspace(20, 3000, 300)
    s = 2j * np.pi * f
    true = 1e-6 * w0**2 / (s**2 + 2 * z * w0 * s + w0**2)
    m = tf.response_hz(f) * np.exp(2j * np.pi * f * model.hold_delay_s)
    assert np.linalg.norm(m - true) / np.linalg.norm(true) < 0.02


def test_a_sweep_that_runs_to_the_records_end_is_said_and_one_with_a_tail_is_not():
    from fts_tool.ident.frf import _no_tail
    from fts_tool.sim import chirp

    _, u = chirp(20, 4000, 1.0, 10e3, 1.0)
    (warning,) = _no_tail(u, 10e3, 4000.0)
    assert "runs to the end of the record" in warning and "${fmax}" in warning
    t, u = chirp(20, 4000, 1.0, 10e3, 1.0, tail_s=0.1)
    assert t.size == 11000 and np.all(u[10000:] == 0) and np.any(u[9990:10000] != 0)
    assert _no_tail(u, 10e3, 4000.0) == ()
