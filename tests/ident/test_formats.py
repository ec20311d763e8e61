"""Measured FRFs as instruments and scripts write them (issue 23): each export style read
back to the FRF it was written from (a two-mode plant evaluated here with numpy), units
converted to SI; errors that say what was found and what is expected."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fts_tool.io import FrfMatrix, FrfTable, MultiSeries, TimeSeries, read_measurement

from ..conftest import one_line_error, run_fts

F = np.linspace(20.0, 4000.0, 400)


def _plant(f: np.ndarray) -> np.ndarray:
    """A collocated two-mode piezo stage, m/V: 0.8 um/V static, modes at 1.1 and 2.9 kHz."""
    s = 2j * np.pi * f
    w1, w2, wz = 2 * np.pi * 1100, 2 * np.pi * 2900, 2 * np.pi * 2300
    return 0.8e-6 * (s**2 / wz**2 + 2 * 0.01 * s / wz + 1) / (
        (s**2 / w1**2 + 2 * 0.02 * s / w1 + 1) * (s**2 / w2**2 + 2 * 0.015 * s / w2 + 1))


H = _plant(F)
COH = np.clip(0.999 - 0.3 * np.exp(-(((F - 2300) / 40) ** 2)), 0, 1)


def _write(path: Path, header: str, cols: list[np.ndarray], delim: str = ",",
           preamble: str = "", fmt: str = "%.12g") -> Path:
    with open(path, "w") as fh:
        fh.write(preamble)
        fh.write(header + "\n")
        np.savetxt(fh, np.column_stack(cols), delimiter=delim, fmt=fmt)
    return path


def _check(table: FrfTable, h: np.ndarray = H, rel: float = 1e-9) -> None:
    assert isinstance(table, FrfTable)
    np.testing.assert_allclose(table.freq_hz, F, rtol=1e-9)
    assert np.max(np.abs(table.h - h)) <= rel * np.max(np.abs(h))


def test_analyser_export_with_metadata_db_deg_and_coherence(tmp_path: Path):
    pre = ("Instrument: Dynamic Signal Analyzer, Ch1/Ch2\n"
           "Date: 2026-12-01 10:15\n"
           "Averages: 32, Window: Hann\n\n")
    p = _write(tmp_path / "frf.csv", "Frequency (Hz),Magnitude (dB),Phase (deg),Coherence",
               [F, 20 * np.log10(np.abs(H)), np.degrees(np.angle(H)), COH], preamble=pre)
    t = read_measurement(p)
    _check(t)
    np.testing.assert_allclose(t.coherence, COH, rtol=1e-9)
    assert any("Averages: 32" in n for n in t.notes)


def test_semicolon_re_im_with_a_ratio_unit(tmp_path: Path):
    """f [Hz];Re [um/V];Im [um/V]: H read in um/V and stored in m/V."""
    p = _write(tmp_path / "frf.csv", "f [Hz];Re [um/V];Im [um/V]",
               [F, H.real * 1e6, H.imag * 1e6], delim=";")
    t = read_measurement(p)
    _check(t)
    assert (t.input_unit, t.output_unit) == ("V", "m")
    assert any("um/V" in n for n in t.notes)


def test_rad_per_s_linear_magnitude_phase_in_rad(tmp_path: Path):
    p = _write(tmp_path / "frf.csv", "freq_rad_s,mag,phase_rad",
               [2 * np.pi * F, np.abs(H), np.angle(H)])
    t = read_measurement(p)
    _check(t, rel=1e-8)
    assert any("linear" in n for n in t.notes) and any("rad/s" in n for n in t.notes)


def test_tab_separated_khz_in_a_txt_file(tmp_path: Path):
    p = _write(tmp_path / "frf.txt", "Freq (kHz)\tRe\tIm", [F / 1e3, H.real, H.imag],
               delim="\t")
    _check(read_measurement(p))


def test_npz_and_mat_arrays(tmp_path: Path):
    from scipy.io import savemat

    np.savez(tmp_path / "frf.npz", freq_hz=F, H=H)
    _check(read_measurement(tmp_path / "frf.npz"))
    # MATLAB row vectors of real and imaginary parts
    savemat(tmp_path / "frf.mat", {"f_hz": F[None, :], "re": H.real[None, :],
                                   "im": H.imag[None, :]})
    _check(read_measurement(tmp_path / "frf.mat"))


def test_matlab_frd_layout_is_a_matrix(tmp_path: Path):
    """ResponseData (outputs, inputs, n), as MATLAB's frd stores it: an FrfMatrix."""
    from scipy.io import savemat

    G = np.stack([[H, 2 * H], [0.5 * H, H]])  # (2, 2, n)
    savemat(tmp_path / "frd.mat", {"w": 2 * np.pi * F, "H": G})
    m = read_measurement(tmp_path / "frd.mat")
    assert isinstance(m, FrfMatrix) and m.h.shape == (F.size, 2, 2)
    np.testing.assert_allclose(m.freq_hz, F, rtol=1e-9)
    np.testing.assert_allclose(m.h[:, 0, 1], 2 * H, rtol=1e-9)
    np.testing.assert_allclose(m.h[:, 1, 0], 0.5 * H, rtol=1e-9)


def test_universal_file_dataset_58(tmp_path: Path):
    """An FRF record (function type 4) and its coherence (type 6), written with pyuff as a
    modal analyser exports them."""
    import pyuff

    path = tmp_path / "frf.uff"
    uff = pyuff.UFF(str(path))
    common = dict(rsp_node=1, rsp_dir=1, ref_node=1, ref_dir=1, x=F, abscissa_spacing=1,
                  abscissa_spec_data_type=18, ordinate_spec_data_type=8,
                  orddenom_spec_data_type=13, id1="fts test")
    sets = [pyuff.prepare_58(func_type=4, data=H, **common),
            pyuff.prepare_58(func_type=6, data=COH + 0j, **common)]
    uff.write_sets(sets, mode="add")
    t = read_measurement(path)  # the file holds single-precision values
    np.testing.assert_allclose(t.freq_hz, F, rtol=1e-6)
    assert np.max(np.abs(t.h - H)) <= 1e-6 * np.max(np.abs(H))
    np.testing.assert_allclose(t.coherence, COH, rtol=1e-6)


@pytest.mark.parametrize("header, cols, needle", [
    ("freq_hz,gain,delay", 3, "real and imaginary parts"),
    ("Frequency (Hz),Magnitude,Phase", 3, "'Phase'"),
    ("Frequency (furlongs),re,im", 3, "frequency unit"),
])
def test_unreadable_headers_say_what_was_found(tmp_path: Path, header, cols, needle):
    rows = [F, np.abs(H) * 1e6, np.full(F.size, 0.5)]
    p = _write(tmp_path / "frf.csv", header, rows[:cols])
    r = run_fts("identify", str(p), "-o", str(tmp_path / "p.json"))
    assert r.code == 2 and one_line_error(r) and needle in r.stderr, r.stderr
    assert not (tmp_path / "p.json").exists()


def test_multi_input_columns_and_the_refused_single_input(tmp_path: Path):
    """u1, u2, y1: a record of two inputs; one of them named alone is refused (it would take
    the other's response for noise) unless the channel is named."""
    rng = np.random.default_rng(1)
    n = 4096
    u = rng.standard_normal((n, 2))
    y = u[:, :1] + 0.5 * u[:, 1:]
    p = _write(tmp_path / "rec.csv", "t,u1,u2,y1",
               [np.arange(n) / 1e4, u[:, 0], u[:, 1], y[:, 0]])
    ms = read_measurement(p)
    assert isinstance(ms, MultiSeries) and ms.u.shape == (1, n, 2)
    r = run_fts("identify", str(p), "--input-col", "u1", "-o", str(tmp_path / "p.json"))
    assert r.code == 2 and one_line_error(r) and "--channel" in r.stderr
    assert isinstance(read_measurement(p, input_col="u1", channel="y1,u1"), MultiSeries)
    single = _write(tmp_path / "one.csv", "t,u,y", [np.arange(n) / 1e4, u[:, 0], y[:, 0]])
    assert isinstance(read_measurement(single), TimeSeries)
