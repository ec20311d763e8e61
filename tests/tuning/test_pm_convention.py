"""Issue 27 item 4: one sign convention for the phase margin (MATLAB's, PM = 180 deg +
angle L at the crossover, wrapped to (-180, 180]) in every record, each margin with the
crossing it was taken at, the gain margin in abs and dB.

The loop: k/s on a 1 kHz mode (zeta 0.01), k = 2 pi 30 rad/s. |L| = 1 at 30 Hz and twice on
the mode's circle; the crossing of least |PM| is the one above the mode, in the upper
half-plane: a negative PM at another frequency than the lowest crossover. The expected
numbers are found here with numpy (crossings bisected on the loop itself).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fts_tool.lti import PlantView, Tf, analyse_loop, frequency_grid
from fts_tool.tuning.records import loop_check
from fts_tool.verify.common import loop_metrics, spread

W0, ZETA, K = 2 * math.pi * 1000.0, 0.01, 2 * math.pi * 30.0


def _loop(w):
    s = 1j * w
    return K / s * W0**2 / (s**2 + 2 * ZETA * W0 * s + W0**2)


def _expected():
    w = np.geomspace(2 * np.pi * 1, 2 * np.pi * 1e5, 200_000)
    g = np.log(np.abs(_loop(w)))
    i = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    a, b = w[i], w[i + 1]
    for _ in range(60):
        m = 0.5 * (a + b)
        same = np.sign(np.log(np.abs(_loop(m)))) == np.sign(np.log(np.abs(_loop(a))))
        a, b = np.where(same, m, a), np.where(same, b, m)
    wc = 0.5 * (a + b)
    pm = (np.degrees(np.angle(_loop(wc))) + 180 + 180) % 360 - 180
    j = int(np.argmin(np.abs(pm)))
    return wc / (2 * np.pi), pm, j


@pytest.fixture(scope="module")
def result():
    plant = Tf([W0**2], [1.0, 2 * ZETA * W0, W0**2])
    c = Tf([K], [1.0, 0.0])
    w = frequency_grid(1.0, 1e5, 3000, [plant], per_mode=400)
    return analyse_loop(c, PlantView.of_model(plant), w)


def test_the_tune_and_verify_records_sign_the_pm_alike_at_its_own_crossover(result):
    f, pm, j = _expected()
    assert f.size == 3 and pm[j] < 0 and j == 2  # above the mode, not the lowest crossover
    stage = loop_check("p", result)
    report = loop_metrics(result.margins, result.stable)
    for rec in (stage, report):
        assert rec.phase_margin_deg == pytest.approx(pm[j], abs=1e-6)
        assert rec.phase_margin_hz == pytest.approx(f[j], rel=1e-9)
        assert rec.crossover_hz == pytest.approx(f[0], rel=1e-9)
        assert rec.gain_margin_db == pytest.approx(20 * math.log10(rec.gain_margin), rel=1e-12)
    assert stage.phase_crossover_hz == report.phase_crossover_hz
    np.testing.assert_allclose(report.crossings.phase_margins_deg, pm, atol=1e-6)


def test_the_summaries_print_each_margin_beside_its_crossing(result):
    """verify's table: the PM with its own crossover (1010.8 Hz), not the lowest (30 Hz); the
    GM in abs and dB with its phase crossover."""
    from rich.console import Console
    from rich.table import Table

    from fts_tool.cli.verify import _loop_rows

    rec = loop_metrics(result.margins, result.stable)
    t = Table("quantity", "value", "unit")
    _loop_rows(t, "loop", rec)
    console = Console(width=200, record=True)
    console.print(t)
    text = console.export_text()
    pm_row = next(line for line in text.splitlines() if "loop: PM" in line)
    assert f"{rec.phase_margin_deg:.2f} at {rec.phase_margin_hz:.1f}" in pm_row
    gm_row = next(line for line in text.splitlines() if "loop: GM" in line)
    assert f"{rec.gain_margin:.3f} ({rec.gain_margin_db:.2f} dB)" in gm_row
    assert "abs (dB)" in gm_row


def test_the_worst_monte_carlo_margins_are_the_least_in_magnitude():
    """-47 deg is a worse phase margin than +60 deg (min would pick it too), +20 deg worse than
    -47 (min would not); a GM of 0.5 (-6 dB) is worse than 3 (+9.5 dB), 1.5 worse than 0.5."""
    assert spread([60.0, -47.0, 80.0], "min_abs").worst == -47.0
    assert spread([20.0, -47.0, np.inf], "min_abs").worst == 20.0
    assert spread([3.0, 0.5], "min_abs_log").worst == 0.5
    assert spread([1.5, 0.5, np.inf], "min_abs_log").worst == 1.5
