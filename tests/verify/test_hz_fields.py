"""Issue 27 item 3: the ``*_hz`` fields of the PID and verify artefacts against independent
computations on the FTS paper's plant (Eq. 19), and the Hz <-> rad/s helper they use.

Every expected frequency comes from numpy on the loop rebuilt here from the artefacts'
coefficients and Eq. 19 written out (continuous), or python-control's lifted ZOH model
(``independent.lifted_plant``, sampled): the crossing found as a sign change on a dense
grid and bisected on the function itself. A field written in rad/s instead of Hz is 2 pi
off, which these tests see (the mutant of the issue: ``Margins.pm_frequency_hz`` in rad/s,
then a controller pre-warped at 3279 Hz instead of 522 Hz).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.lti import loop_margins
from fts_tool.tuning.pid import tune_pid
from fts_tool.units import hz_to_rad_s, rad_s_to_hz
from fts_tool.verify import check
from fts_tool.verify.common import VerifyOptions

from ..conftest import EQ19_PARAMS, FTS_PLANT, PAPER_TUNE
from .independent import lifted_plant

W0 = 2 * math.pi * EQ19_PARAMS["f0_hz"]
NUM = [EQ19_PARAMS["gain"] * W0**2]
DEN = np.polymul([EQ19_PARAMS["tau_s"], 1.0], [1.0, 2 * EQ19_PARAMS["zeta"] * W0, W0**2])
DROP = 10 ** (-3 / 20)  # MATLAB bandwidth: 3 dB exactly (not 1/sqrt(2), 3.0103 dB)


@pytest.fixture(scope="module")
def paper():
    plant = parse_artefact(FTS_PLANT, "plant")
    c = tune_pid(plant, **PAPER_TUNE).artefact  # the paper's LP on the continuous loop
    report = check(plant, c, options=VerifyOptions(hysteresis=0.0, scenarios=("sine",)))
    return c, report.artefact


def _crossings(fn, lo_hz, hi_hz, level_fn, n=40_000):
    """Frequencies (Hz) where level_fn(fn(omega)) changes sign on a log grid, every bracket
    bisected (all at once) to 1e-15 relative."""
    w = 2 * np.pi * np.geomspace(lo_hz, hi_hz, n)
    g = level_fn(fn(w))
    i = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    a, b, ga = w[i], w[i + 1], g[i]
    for _ in range(55):
        m = 0.5 * (a + b)
        gm = level_fn(fn(m))
        same = np.sign(gm) == np.sign(ga)
        a, ga, b = np.where(same, m, a), np.where(same, gm, ga), np.where(same, b, m)
    return 0.5 * (a + b) / (2 * np.pi)


def _gain(values):
    return np.log(np.abs(values))


def _negative_axis(values):
    # Im L changes sign on the real axis; keep the crossings of the negative half only
    return np.where(values.real < 0, np.imag(values), np.nan)


def _continuous(c):
    fb = c.feedback
    return lambda w: (np.polyval(fb.num, 1j * w) / np.polyval(fb.den, 1j * w)
                      * np.polyval(NUM, 1j * w) / np.polyval(DEN, 1j * w))


def _sampled(c):
    fs = c.discrete.sample_rate_hz
    plant = lifted_plant(NUM, DEN, 0.0, fs, 4)
    a, b, cc, d = (np.asarray(x, float) for x in (plant.A, plant.B, plant.C, plant.D))
    sec = np.asarray(c.discrete.blocks["feedback"].sos, float)

    def loop(w):
        z = np.exp(1j * w / fs)
        cz = np.prod([np.polyval(r[:3], z) / np.polyval(r[3:], z) for r in sec], axis=0)
        # C (zI - A)^-1 B + D, batched (python-control's __call__ is per point)
        m = z[:, None, None] * np.eye(a.shape[0]) - a
        pz = (cc @ np.linalg.solve(m, np.broadcast_to(b, (z.size, *b.shape))))[:, 0, 0]
        return cz * (pz + d[0, 0])

    return loop, fs


def _real_crossings(fn, lo, hi):
    """Phase crossings: sign changes of Im L where Re L < 0 (nan elsewhere is skipped)."""
    found = _crossings(fn, lo, hi, lambda v: np.nan_to_num(_negative_axis(v), nan=1.0))
    return found[fn(2 * np.pi * found).real < 0]


def test_the_controllers_hz_fields_are_its_continuous_loops(paper):
    """The paper's design is on the continuous loop: its lowest crossover, the crossover of
    its phase margin (the one nearest 0 deg of three: two more on the 3215 Hz mode's circle),
    its phase crossover, and the Tustin pre-warp at the PM's crossover (522 Hz)."""
    c, _ = paper
    loop = _continuous(c)
    wc = _crossings(loop, 10, 20e3, _gain)
    assert wc.size == 3 and 400 < wc[0] < 700
    pms = (np.degrees(np.angle(loop(2 * np.pi * wc))) + 360) % 360 - 180
    f_pm = wc[int(np.argmin(np.abs(pms)))]
    wp = _real_crossings(loop, 10, 20e3)
    pred = c.predicted
    assert pred.crossover_hz == pytest.approx(wc[0], rel=1e-7)
    assert pred.phase_margin_hz == pytest.approx(f_pm, rel=1e-7)
    assert pred.phase_margin_deg == pytest.approx(pms[int(np.argmin(np.abs(pms)))], abs=1e-6)
    assert c.discrete.prewarp_hz == pytest.approx(f_pm, rel=1e-7)
    assert c.design.stages[-1].loops[0].crossover_hz == pytest.approx(wc[0], rel=1e-7)
    # the gain margin nearest 0 dB is at the phase crossing whose 1/|L| is nearest 1
    gms = [1 / abs(loop(np.array([2 * np.pi * f]))[0]) for f in wp]
    j = int(np.argmin(np.abs(np.log(gms))))
    assert pred.phase_crossover_hz == pytest.approx(wp[j], rel=1e-7)
    assert pred.gain_margin == pytest.approx(gms[j], rel=1e-7)
    # the DOB's Q and the feedforward's Q_c = F_c P_m are Butterworth low-passes: -3 dB at
    # their cut-offs
    q, ff = c.dob.q, c.feedforward
    wq, wf = 2 * np.pi * c.dob.cutoff_hz, 2 * np.pi * ff.cutoff_hz
    assert abs(np.polyval(q.num, 1j * wq) / np.polyval(q.den, 1j * wq)) == pytest.approx(
        1 / math.sqrt(2), rel=1e-9)
    qc = np.polyval(ff.num, 1j * wf) / np.polyval(ff.den, 1j * wf) * np.polyval(
        NUM, 1j * wf) / np.polyval(DEN, 1j * wf)
    assert abs(qc) == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    # closed-loop -3 dB bandwidths of r -> y, without and with the feedforward F_c
    t = lambda w: loop(w) / (1 + loop(w))  # noqa: E731
    t_ff = lambda w: (loop(w) + np.polyval(ff.num, 1j * w) / np.polyval(ff.den, 1j * w)  # noqa: E731
                      * np.polyval(NUM, 1j * w) / np.polyval(DEN, 1j * w)) / (1 + loop(w))
    for fn, field in ((t, pred.bandwidth_hz), (t_ff, pred.bandwidth_with_ff_hz)):
        level = abs(fn(np.array([2 * np.pi * 1e-3]))[0]) * DROP
        bw = _crossings(fn, 1e-3, 20e3, lambda v, lv=level: np.abs(v) - lv)[0]
        assert field == pytest.approx(bw, rel=1e-6)


def test_the_reports_hz_fields_are_its_loops(paper):
    """verify's sampled loop (the exported sections on the lifted ZOH model) and continuous
    loop: every crossover, the frequency of the PM and GM, and the closed loop's bandwidth."""
    c, report = paper
    loop, fs = _sampled(c)
    top = 0.999 * fs / 2
    wc = _crossings(loop, 10, top, _gain)
    wp = _real_crossings(loop, 10, top)
    rec = report.metrics.loop
    np.testing.assert_allclose(rec.crossings.gain_crossovers_hz, wc, rtol=1e-6)
    assert rec.crossover_hz == pytest.approx(wc.min(), rel=1e-6)
    pms = (np.degrees(np.angle(loop(2 * np.pi * wc))) + 360) % 360 - 180
    assert rec.phase_margin_hz == pytest.approx(wc[int(np.argmin(np.abs(pms)))], rel=1e-6)
    np.testing.assert_allclose(sorted(rec.crossings.phase_crossovers_hz)[:wp.size], wp,
                               rtol=1e-6)
    gms = [1 / abs(loop(np.array([2 * np.pi * f]))[0]) for f in wp]
    assert rec.phase_crossover_hz == pytest.approx(wp[int(np.argmin(np.abs(np.log(gms))))],
                                                   rel=1e-6)
    cont = report.metrics.continuous_loop
    assert cont.crossover_hz == pytest.approx(_crossings(_continuous(c), 10, 20e3,
                                                         _gain)[0], rel=1e-6)
    # closed loop r -> y of the PID: the first -3 dB point below its 1 Hz gain
    t = lambda w: loop(w) / (1 + loop(w))  # noqa: E731
    level = abs(t(np.array([2 * np.pi * 1.0]))[0]) * DROP
    bw = _crossings(t, 1.0, top, lambda v: np.abs(v) - level)
    assert report.metrics.closed_loop["pid"].bandwidth_hz == pytest.approx(bw[0], rel=1e-6)


def test_margins_frequencies_are_hz_of_the_closed_forms():
    """k/s: |L| = 1 at omega = k, so crossover_hz = pm_frequency_hz = k/(2 pi);
    25/(s^3 + 10 s^2 + 10 s + 10) (MATLAB allmargin): phase crossing at sqrt(10) rad/s."""
    k = 2 * np.pi * 700.0
    w = np.geomspace(1, 1e6, 2000)
    m = loop_margins(lambda x: k / (1j * x), w)
    assert m.pm_frequency_hz == pytest.approx(700.0, rel=1e-12)
    assert m.crossover_hz == pytest.approx(700.0, rel=1e-12)
    m = loop_margins(lambda x: 25 / np.polyval([1.0, 10, 10, 10], 1j * x),
                     np.geomspace(1e-3, 1e3, 3000))
    assert m.gm_frequency_hz == pytest.approx(math.sqrt(10) / (2 * math.pi), rel=1e-9)
    assert m.gm_frequency_rad_s == pytest.approx(math.sqrt(10), rel=1e-9)


def test_hz_rad_s_helpers():
    assert hz_to_rad_s(1.0) == 2 * math.pi
    assert rad_s_to_hz(2 * math.pi * 705.5) == pytest.approx(705.5, rel=1e-15)
    f = np.array([0.5, 50.0, 5e4])
    np.testing.assert_array_equal(rad_s_to_hz(hz_to_rad_s(f)), f)
    assert isinstance(hz_to_rad_s(np.ones(3)), np.ndarray)
