"""A time column's unit (issue 27 item 3): ``t_ms`` at 10 kHz is 0.1 ms a sample, so fs =
10 kHz, not 0.01 Hz (the inverted conversion survived 522 tests). The times are written
here as k / fs in the column's unit; the expected rate is the one they were written at."""

from __future__ import annotations

import numpy as np
import pytest

from fts_tool import read_measurement
from fts_tool.io.readers import read_series

FS = 10e3
N = 400


def _write(path, header, t, cols):
    rows = np.column_stack([t, *cols])
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(f"{x:.12g}" for x in r)
                                                        for r in rows) + "\n")
    return path


@pytest.mark.parametrize(("name", "per_second"), [("t_ms", 1e3), ("t [ms]", 1e3),
                                                   ("t_us", 1e6), ("t_s", 1.0), ("t", 1.0)])
def test_a_time_column_in_ms_or_us_reads_at_its_rate(tmp_path, name, per_second):
    k = np.arange(N)
    u = np.sin(2 * np.pi * 50 * k / FS)
    y = 2e-6 * u
    data = read_measurement(_write(tmp_path / "rec.csv", [name, "u_V", "y_um"],
                                   k / FS * per_second, [u, y * 1e6]))
    assert data.fs == pytest.approx(FS, rel=1e-9)
    np.testing.assert_allclose(data.y, y, rtol=1e-9)


def test_a_multi_input_record_in_ms_reads_at_its_rate(tmp_path):
    k = np.arange(N)
    u1, u2 = np.sin(2 * np.pi * 50 * k / FS), np.cos(2 * np.pi * 70 * k / FS)
    path = _write(tmp_path / "mimo.csv", ["t_ms", "u1", "u2", "y1", "y2"], k / FS * 1e3,
                  [u1, u2, 1e-6 * u1, 1e-6 * u2])
    data = read_series(path)
    assert data.fs == pytest.approx(FS, rel=1e-9)
