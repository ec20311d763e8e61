"""What a reader says when a file is not laid out as the defaults expect (issue 23's
fresh-eyes review): a missing time column names --fs and --time-col, missing input and output
columns or arrays name --input-col and --output-col, and a unit taken by default is said."""

from __future__ import annotations

import numpy as np

from ..conftest import one_line_error, run_fts


def test_a_file_without_a_time_column_points_to_fs(tmp_path):
    p = tmp_path / "arm.csv"
    p.write_text("u_torque,y_acc\n" + "\n".join(f"{np.sin(k)},{np.cos(k)}" for k in range(64)))
    r = run_fts("identify", str(p), "-o", str(tmp_path / "p.json"))
    assert r.code == 2 and one_line_error(r)
    assert "missing column 't'" in r.stderr and "--fs" in r.stderr and "--time-col" in r.stderr


def test_arrays_without_u_and_y_point_to_the_column_options(tmp_path):
    p = tmp_path / "bench.npz"
    np.savez(p, fs=np.array(1000.0), iq_A=np.zeros(64), theta_rad=np.zeros(64))
    r = run_fts("identify", str(p), "-o", str(tmp_path / "p.json"))
    assert r.code == 2 and one_line_error(r)
    assert "missing array 'u'" in r.stderr
    assert "--input-col" in r.stderr and "--output-col" in r.stderr


def test_units_taken_by_default_are_said(tmp_path):
    from fts_tool import read_measurement

    k = np.arange(2000)
    p = tmp_path / "rec.csv"
    p.write_text("t,u,y\n" + "\n".join(f"{i / 1e4},{np.sin(i / 7)},{1e-6 * np.sin(i / 7 - 0.1)}"
                                        for i in k))
    notes = read_measurement(p).notes
    assert "no unit in the name of column 'u': taken as V (${input_unit})" in notes
    assert "no unit in the name of column 'y': taken as m (${output_unit})" in notes
    f = tmp_path / "frf.csv"
    f.write_text("Frequency (Hz),Magnitude (dB),Phase (deg)\n"
                 + "\n".join(f"{10 + i},{-100 - i / 50},{-i / 10}" for i in range(400)))
    notes = read_measurement(f).notes
    assert any(n.startswith("no unit of H named in the file: taken as m/V") for n in notes)


def test_decimal_commas_are_named(tmp_path):
    p = tmp_path / "eu.csv"
    p.write_text("t;u;y\n" + "\n".join(f"{i / 1e4:.5f};{np.sin(i / 7):.6f};{np.cos(i / 7):.6f}"
                                       .replace(".", ",") for i in range(100)))
    r = run_fts("identify", str(p), "-o", str(tmp_path / "p.json"))
    assert r.code == 2 and one_line_error(r)
    assert "decimal commas" in r.stderr and "export with a decimal point" in r.stderr


def test_too_few_lines_for_the_order_scan_name_the_order_options(tmp_path):
    f = np.geomspace(10, 1000, 25)
    h = 1 / (1 + 1j * f / 100)
    p = tmp_path / "stepped.csv"
    rows = (f"{a},{b.real},{b.imag}" for a, b in zip(f, h, strict=True))
    p.write_text("freq_hz,re,im\n" + "\n".join(rows))
    r = run_fts("identify", str(p), "--model", "rational", "-o", str(tmp_path / "p.json"))
    assert r.code == 2 and one_line_error(r)
    assert "too few for an automatic order choice" in r.stderr and "--poles" in r.stderr
    assert "--order" not in r.stderr  # an option the user never gave
