"""Issue 27 item 1: the loop fts checks as python-control objects agrees with fts.

The systems come from :mod:`fts_tool.interop`; what they are checked against is computed
independently: the plant's ZOH equivalent against the lifted model of
``tests/verify/independent.py`` (python-control alone), the margins against the numbers
``fts verify`` wrote in its report (to 1e-6), the closed loops against the textbook formulas
of the blocks' own responses.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from fts_tool import check, loop_margins
from fts_tool.artefacts import parse_artefact
from fts_tool.interop import (
    controller_blocks,
    frf_frd,
    loop_systems,
    margins_grid,
    sampled_plant,
)
from fts_tool.tuning.pid import tune_pid
from fts_tool.verify.common import VerifyOptions

from ..conftest import FTS_PLANT, PAPER_TUNE
from ..verify.independent import lifted_plant

QUICK = VerifyOptions(hysteresis=0.0, scenarios=("sine",))

# a plant with a delay of 1.2 samples at 40 kHz (30 us), the 2.4 kHz mode of issue 15
FS = 40e3
DELAYED = {"schema": "fts.plant/1", "model": {"structure": "fts3", "params": {
    "gain": 1e-6, "f0_hz": 2400.0, "zeta": 0.02, "tau_s": 5e-5}, "delay_s": 30e-6}}


def _resp(sys: control.StateSpace, w: np.ndarray) -> np.ndarray:
    return np.asarray(sys(np.exp(1j * w * sys.dt))).ravel()


@pytest.fixture(scope="module")
def paper():
    plant = parse_artefact(FTS_PLANT, "plant")
    c = tune_pid(plant, **PAPER_TUNE).artefact  # with the paper's DOB and feedforward
    return plant, c, check(plant, c, options=QUICK).artefact


@pytest.fixture(scope="module")
def delayed():
    plant = parse_artefact(DELAYED, "plant")
    c = tune_pid(plant, gain_margin=2.0, phase_margin_deg=45.0, crossover_hz=300.0,
                 sample_rate_hz=FS, computation_delay_samples=1, ff_cutoff_hz=None).artefact
    return plant, c, check(plant, c, options=QUICK).artefact


def _margins(sys: control.StateSpace, plant) -> tuple[float, float, float, float]:
    """python-control's margins on the loop's response on a dense grid (docs/api.md)."""
    gm, pm, _, wg, wp, _ = control.stability_margins(
        control.frd(sys, margins_grid(plant, 1 / sys.dt)))
    return float(gm), float(pm), float(wg), float(wp)


@pytest.mark.parametrize("case", ["paper", "delayed"])
def test_python_control_margins_of_the_loop_equal_the_reports(case, request):
    plant, c, report = request.getfixturevalue(case)
    ls = loop_systems(plant, c)
    loops = [(ls.open_loop, report.metrics.loop)]
    if ls.input_loop is not None:
        loops.append((ls.input_loop, report.metrics.dob_loop))
    for sys, rec in loops:
        gm, pm, wg, wp = _margins(sys, plant)
        assert gm == pytest.approx(rec.gain_margin, rel=1e-6)
        assert pm == pytest.approx(rec.phase_margin_deg, abs=1e-6)
        assert wp / (2 * np.pi) == pytest.approx(rec.phase_margin_hz, rel=1e-6)
        assert wg / (2 * np.pi) == pytest.approx(rec.phase_crossover_hz, rel=1e-6)
    assert ls.input_loop is not None and len(loops) == 2  # both designs have a DOB


def test_the_sampled_plant_with_a_fractional_delay_is_the_lifted_model(delayed):
    """30 us = 1.2 samples: z^-1 times the modified z-transform of 0.2 T, against the plant
    discretised at T/20 with the delay as 24 fine samples (python-control only)."""
    plant, c, _ = delayed
    m = plant.model
    num, den = m.num, m.den
    ref = lifted_plant(num, den, 30e-6, FS, 20)
    w = 2 * np.pi * np.geomspace(10, 0.49 * FS, 300)
    for k in (0, 2):
        got = _resp(sampled_plant(plant, FS, computation_delay_samples=k), w)
        expect = _resp(ref, w) * np.exp(-1j * w * k / FS)
        np.testing.assert_allclose(got, expect, rtol=1e-6)
    # the hold delay is taken out before the exact hold adds its own
    held = parse_artefact({**DELAYED, "model": {**DELAYED["model"], "delay_s": 42.5e-6}},
                          "plant")
    np.testing.assert_allclose(_resp(sampled_plant(held, FS, hold_delay_s=12.5e-6), w),
                               _resp(ref, w), rtol=1e-6)


def test_closed_loops_are_the_textbook_formulas(paper):
    """r -> y from the blocks' own responses: L/(1 + L), (C + F) P/(1 + L),
    (C + F) P/(1 - Q + P (C + Q/P_m)); and their -3 dB bandwidths are the report's."""
    plant, c, report = paper
    ls = loop_systems(plant, c)
    w = margins_grid(plant, ls.sample_rate_hz)
    p = _resp(ls.plant, w)
    b = {k: _resp(v, w) for k, v in ls.blocks.items()}
    cp = b["feedback"] * p
    expect = {"pid": cp / (1 + cp), "pid+ff": (b["feedback"] + b["feedforward"]) * p / (1 + cp),
              "pid+ff+dob": (b["feedback"] + b["feedforward"]) * p
              / (1 - b["dob_q"] + p * (b["feedback"] + b["dob_q_inverse_plant"]))}
    assert set(ls.closed_loops) == set(expect)
    for k, t in expect.items():
        np.testing.assert_allclose(_resp(ls.closed_loops[k], w), t, rtol=1e-7, atol=1e-12)
        # the first -3 dB point below the gain at the grid's 1 Hz (z = 1 is a pole of the
        # blocks), by bisection on the python-control system itself
        t_sys = ls.closed_loops[k]
        level = abs(t[0]) * 10 ** (-3 / 20)  # MATLAB's 3 dB exactly
        mag = np.abs(t)
        i = int(np.flatnonzero(mag < level)[0])
        lo, hi = w[i - 1], w[i]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if abs(_resp(t_sys, np.array([mid]))[0]) >= level else (lo, mid)
        bw = report.metrics.closed_loop[k].bandwidth_hz
        assert lo / (2 * np.pi) == pytest.approx(bw, rel=1e-6), k
    assert set(controller_blocks(c)) == set(ls.blocks)


def test_the_blocks_are_the_exported_ones(paper):
    """Each block's response equals its exported sections' (z-domain coefficients)."""
    _, c, _ = paper
    blocks = controller_blocks(c)
    dt = 1 / c.discrete.sample_rate_hz
    w = 2 * np.pi * np.geomspace(1, 0.49 / dt, 200)
    z = np.exp(1j * w * dt)
    for name, block in c.discrete.blocks.items():
        expect = np.ones(w.size, complex)
        for row in block.sos:
            expect *= np.polyval(row[:3], z) / np.polyval(row[3:], z)
        np.testing.assert_allclose(_resp(blocks[name], w), expect, rtol=1e-9)
        assert blocks[name].dt == pytest.approx(dt)


def test_frf_as_frd_keeps_the_lines(paper):
    plant, _, _ = paper
    f = np.geomspace(10, 5000, 50)
    h = 1e-6 / (1 + 1j * f / 800)
    with_frf = parse_artefact({**FTS_PLANT, "frf": {"freq_hz": f.tolist(), "re": h.real.tolist(),
                                                    "im": h.imag.tolist()}}, "plant")
    frd = frf_frd(with_frf)
    np.testing.assert_allclose(frd.omega, 2 * np.pi * f)
    np.testing.assert_allclose(np.asarray(frd.frdata).ravel(), h)
    with pytest.raises(ValueError, match="expected a measured 'frf'"):
        frf_frd(plant)
    # fts's margins of the FRF as python-control holds it are its margins of the array
    m = loop_margins(np.asarray(frd.frdata).ravel() * 5e6, frd.omega)
    assert m.gain_crossovers_rad_s.size == 1
