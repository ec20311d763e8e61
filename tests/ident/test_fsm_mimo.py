"""The three-input CubeSpec mirror in one run (issue 23): `fts identify u_train.npy
y_train.npy --fs 6400` with no modelling option writes all 9 channels with common poles; on
the held-out test record its time-domain NRMSE per output is no worse than the published
BLA's (Floren 2026: a 28th-order discrete-time state space), both computed here, the BLA
simulated sample by sample with numpy from its stored matrices and fts's model in the
periodic steady state from its channels' frequency responses (with the DAQ hold's droop that
identify took out of the record)."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fts_tool.artefacts import load_artefact
from fts_tool.systems import model_tf

from ..conftest import require_data, run_fts


def _bla(path: Path) -> list[np.ndarray]:
    with zipfile.ZipFile(path) as z:
        raw = z.read([n for n in z.namelist() if n.endswith(".eqx")][0])
    s = io.BytesIO(raw)
    out = []
    while s.tell() < len(raw):
        out.append(np.asarray(np.load(s), float))
    return out


def _nrmse(y: np.ndarray, m: np.ndarray) -> np.ndarray:
    y, m = y - y.mean(0), m - m.mean(0)
    return np.sqrt(np.mean((y - m) ** 2, 0)) / np.std(y, 0)


@pytest.mark.slow
def test_mirror_nine_channels_common_poles_beat_the_published_bla(tmp_path: Path):
    level = "300mV"  # the level whose BLA test NRMSE the notebook publishes
    base = require_data("fsm")
    out = tmp_path / "plant.json"
    r = run_fts("identify", str(base / "data" / f"u_{level}_train.npy"),
                str(base / "data" / f"y_{level}_train.npy"), "--fs", "6400", "-o", str(out))
    assert r.code == 0, r.stderr
    plant = load_artefact(out, "plant")
    assert len(plant.channels) == 9
    poles = {tuple(np.round(c.model.zpk.poles_re, 6)) for c in plant.channels}
    assert len(poles) == 1  # one denominator for every channel
    ut = np.load(base / "data" / f"u_{level}_test.npy")
    yt = np.load(base / "data" / f"y_{level}_test.npy")
    n = ut.shape[0]
    A, B, C, D, _, um, us, ym, ys = _bla(base / "baseline_models" / f"bla_{level}.zip")[:9]
    f = np.fft.rfftfreq(n, 1 / 6400.0)
    M = np.zeros((f.size, 3, 3), complex)
    for c in plant.channels:
        o, i = int(c.output[1:]) - 1, int(c.input[1:]) - 1
        # the model is the plant behind the DAQ's hold (its half sample in the delay):
        # the sampled record sees it times the hold's droop sinc(f/fs)
        M[1:, o, i] = model_tf(c.model).response_hz(f[1:]) * np.sinc(f[1:] / 6400.0)
    ys_bla, ys_fts, ys_meas = [], [], []
    for rr in range(ut.shape[2]):
        u = np.concatenate([ut[:, :, rr, 0], ut[:, :, rr, 1]])
        un = (u - um) / us
        x = np.zeros(A.shape[0])
        sim = np.zeros((u.shape[0], 3))
        for k in range(u.shape[0]):  # the BLA from rest; period 2 is its steady state
            sim[k] = ys * (C @ x + D @ un[k]) + ym
            x = A @ x + B @ un[k]
        ys_bla.append(sim[n:])
        ys_meas.append(yt[:, :, rr, 1])
        U = np.fft.rfft(ut[:, :, rr, 1], axis=0)
        ys_fts.append(np.fft.irfft(np.einsum("koi,ki->ko", M, U), n, axis=0))
    y = np.concatenate(ys_meas)
    e_bla = _nrmse(y, np.concatenate(ys_bla))
    e_fts = _nrmse(y, np.concatenate(ys_fts))
    # the published figures (4.54 / 7.02 / 5.35 %) reproduce from the stored BLA
    np.testing.assert_allclose(e_bla, [0.0454, 0.0702, 0.0535], atol=0.002)
    assert np.all(e_fts <= e_bla), (e_fts, e_bla)
