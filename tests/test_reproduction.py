"""docs/reproduction.md: it must be current, every row must carry a kind, and the rows whose
test is this file are checked here against closed forms or independent computations
(python-control, numpy), never against the table itself."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from fts_tool.cli.reproduce import WRITE_COMMAND
from fts_tool.mechanism import fe as fe_mod
from fts_tool.workflows.reproduce import DOC, compute_sections, render
from fts_tool.workflows.reproduction import KINDS, Row, Section
from fts_tool.workflows.reproduction import control as ctl
from fts_tool.workflows.reproduction.iff import eq34_closed_form
from fts_tool.workflows.reproduction.plant import eq19_coefficients, eq19_plant

needs_fe = pytest.mark.skipif(not fe_mod.fe_available(), reason="the table needs the extra 'fe'")

# Eq. 19 (V -> um) and Eq. 20 (V/um), written out independently of fts
W0 = 2 * math.pi * 3215.0
EQ19_TF = control.tf([1.1013 * W0**2], np.polymul([1.5e-4, 1.0], [1.0, 2 * 0.008 * W0, W0**2]))
EQ20_TF = control.tf(0.28 * np.array([1.0, -3.4e4, 5.3e8]), [1.0, 5e4, 0.0])


@needs_fe
@pytest.mark.slow
def test_reproduction_table_is_current():
    assert DOC.read_text(encoding="utf-8") == render(compute_sections(), WRITE_COMMAND), \
        "stale: run fts reproduce --write"


# --- every row has a kind ---------------------------------------------------------------------

def test_a_row_without_a_kind_cannot_be_built():
    with pytest.raises(TypeError):
        Row("q", "1", "1")  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="expected a kind"):
        Row("q", "1", "1", "agrees")
    with pytest.raises(ValueError, match="expected a kind"):
        Row("q", "1", "1", "")


@pytest.mark.parametrize("kind", [k for k in KINDS if k != "reproduced"])
def test_a_non_reproduction_must_say_why(kind):
    with pytest.raises(ValueError, match="must say why"):
        Row("q", "1", "2", kind)
    Row("q", "1", "2", kind, "because")


def test_a_cell_cannot_break_the_table():
    with pytest.raises(ValueError, match="break the table"):
        Row("q", "|x|", "1", "reproduced")


def test_render_refuses_anything_but_rows_and_counts_the_kinds():
    ok = Section("s", [Row("a", "1", "1", "reproduced"),
                       Row("b", "1", "2", "does not reproduce", "why")])
    text = render([ok], "cmd")
    assert "Of the 2 rows, 1 are reproduced, 0 calibrated, 0 round trips and 1 do not " \
           "reproduce" in text
    assert "| b | 1 | 2 | **does not reproduce** | why |" in text
    bad = Section("s", [("a", "1", "1", "", "")])  # type: ignore[list-item]
    with pytest.raises(TypeError, match="expected Row"):
        render([bad], "cmd")


def test_the_committed_table_has_a_kind_in_every_row():
    """Every row of every comparison table in the committed file has one of the four kinds in
    its kind column, and the file opens with how to read it."""
    kinds = set(KINDS) | {f"**{k}**" for k in KINDS}
    header = "| quantity | paper | fts | kind | why | test |"
    rows, in_table = 0, False
    for line in DOC.read_text(encoding="utf-8").splitlines():
        if line == header:
            in_table = True
            continue
        if not line.startswith("|"):
            in_table = False
            continue
        if in_table and not set(line) <= set("|-"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            assert len(cells) == 6 and cells[3] in kinds, line
            rows += 1
    assert rows > 30
    assert "## How to read this table" in DOC.read_text(encoding="utf-8").split("## FTS paper")[0]


# --- FTS paper: Eq. 19, Eq. 20, Eqs. 12 and 18 -------------------------------------------------

def test_eq19_coefficients_from_the_parameters():
    """Eq. 19: 2 xi w0 = 323.2, w0^2 = 4.08e8, eps w0^2 = 4.5e8 (closed forms of Eq. 8)."""
    a1, a0, k = eq19_coefficients(eq19_plant())
    assert a1 == pytest.approx(2 * 0.008 * W0, rel=1e-9)
    assert a0 == pytest.approx(W0**2, rel=1e-9)
    assert k == pytest.approx(1.1013 * W0**2, rel=1e-9)
    assert (a1, a0, k) == pytest.approx((323.2, 4.08e8, 4.5e8), rel=2e-3)  # the paper rounds


def test_eq20_in_eq9_form():
    """rho1 + rho2/s + rho3 W s/(s + W) equals Eq. 20's printed numerator over s (s + W): the
    paper's -0.25, 2968 and 1.06e-5 (REFERENCE.md), and the same response."""
    kp, ki, kd, w = ctl.eq20_gains()
    assert (kp * 1e-6, ki * 1e-6, kd * 1e-6) == pytest.approx((-0.25, 2968, 1.06e-5), rel=0.01)
    s = 1j * 2 * math.pi * np.array([10.0, 300.0, 3000.0])
    pid = kp + ki / s + kd * w * s / (s + w)
    printed = 0.28e6 * (s**2 - 3.4e4 * s + 5.3e8) / (s * (s + 5e4))
    assert pid == pytest.approx(printed, rel=1e-12)


def test_eq20_margins_on_eq19():
    """REFERENCE.md: Eq. 20 on Eq. 19 has GM ~3.2, PM ~50.6 deg and crosses at ~485 Hz, below
    the 500 Hz spec (python-control)."""
    gm, pm, _, wc = control.margin(EQ20_TF * EQ19_TF)[:4]
    assert gm == pytest.approx(3.2, rel=0.02)
    assert pm == pytest.approx(50.6, abs=0.3)
    assert wc / (2 * math.pi) == pytest.approx(485, rel=0.01)
    assert wc / (2 * math.pi) < 500


@pytest.fixture(scope="module")
def paper_loop():
    """Eq. 19, fts's LP on it (the paper's method and loop) and the paper's Eq. 20 with
    fts's DOB and feedforward."""
    from fts_tool.systems import plant_model
    from fts_tool.tuning.pid import tune_pid

    plant = eq19_plant()
    lp = tune_pid(plant, method="lp", loop="continuous").artefact
    return plant_model(plant), lp, ctl.eq20_controller(plant, lp)


def test_eq20_controller_says_its_specs_are_not_its_design(paper_loop):
    """The Eq. 20 artefact carries the LP design's specs (check reads their sample rate and
    delay) but was not designed from them: its warning says so, with the crossover that
    python-control gives for Eq. 20 on Eq. 19 (~485 Hz, test_eq20_margins_on_eq19; to the
    Hz shown) against the specs' 500 Hz."""
    _, lp, eq20 = paper_loop
    assert eq20.specs == lp.specs
    assert lp.specs.crossover_hz == 500.0
    (warning,) = eq20.warnings
    assert "not designed from these specs" in warning
    import re

    found = re.search(r"crosses at (\d+) Hz against their 500 Hz", warning)
    assert found is not None, warning
    wc = control.margin(EQ20_TF * EQ19_TF)[3]
    assert float(found.group(1)) == pytest.approx(wc / (2 * math.pi), abs=1.0)


@pytest.fixture(scope="module")
def designs():
    return ctl._designs()


def test_linear_tracking_of_both_controllers(paper_loop):
    """100 Hz 5 um sine, linear and continuous: |S| A = 0.974 um for the paper's Eq. 20 on
    Eq. 19 (above the measured 0.85) and |1 - Q_c| |S| A with feedforward (python-control);
    fts's LP controller gives the |S| A its own gains give (python-control) and its artefact
    predicts."""
    from fts_tool.systems import feedback_model
    from fts_tool.tuning.feedforward import design_feedforward

    model, lp, eq20 = paper_loop
    w = 2 * math.pi * 100.0
    qc = control.tf([1.0], [1 / (2 * math.pi * 2000) ** 3, 2 / (2 * math.pi * 2000) ** 2,
                            2 / (2 * math.pi * 2000), 1.0])
    fc = design_feedforward(model.without_delay(), 2000.0).qc
    sens = abs(1 / (1 + (EQ20_TF * EQ19_TF)(1j * w)))
    e_pid, e_ff = ctl.sine_errors(feedback_model(eq20), model, fc, 100.0, 5e-6)
    assert e_pid == pytest.approx(sens * 5e-6, rel=1e-6)
    assert e_pid == pytest.approx(0.974e-6, rel=2e-3)
    assert e_pid > 0.85e-6
    assert e_ff == pytest.approx(abs(1 - qc(1j * w)) * sens * 5e-6, rel=1e-6)
    g = lp.pid
    c_lp = control.tf([g.kp * 1e-6 + g.kd * 1e-6 * 5e4, g.kp * 1e-6 * 5e4 + g.ki * 1e-6,
                       g.ki * 1e-6 * 5e4], [1.0, 5e4, 0.0])
    sens_lp = abs(1 / (1 + (c_lp * EQ19_TF)(1j * w)))
    e_lp, _ = ctl.sine_errors(feedback_model(lp), model, fc, 100.0, 5e-6)
    assert e_lp == pytest.approx(sens_lp * 5e-6, rel=1e-6)
    assert e_lp == pytest.approx(lp.predicted.tracking_sine.pid_error_amplitude, rel=1e-6)


@pytest.mark.slow
def test_fig7_band_is_a_calibration_of_the_hysteresis_strength(designs):
    """Without hysteresis no controller is within x1.6 of Fig. 7 (PID+FC is far below 0.35
    um), with fts verify's default 12 % both are, and the strengths that pass form a range: the
    band tests a fitted parameter, not a reproduction."""
    for name in ("eq20", "lp"):
        sw = designs.sweep[name]
        assert sw[0.0]["pid+ff"] < 0.35e-6 / 1.6
        assert ctl._in_band(sw[0.12])
        lo, hi = ctl.band_range(sw)
        assert lo < 0.12 < hi
        assert not ctl._in_band(sw[max(ctl.HYSTERESIS_GRID)])
        errors = [sw[h]["pid"] for h in ctl.HYSTERESIS_GRID]
        assert errors == sorted(errors)  # more hysteresis, more error
    assert designs.sweep["eq20"][0.0]["pid"] == pytest.approx(0.974e-6, rel=0.02)


@pytest.mark.slow
def test_dob_leaves_the_nominal_reference_response_unchanged(designs):
    """With P = P_m the DOB's inner loop is invisible from r to y, so the PID+FC and
    PID+FC+DOB bandwidths are equal; with Eq. 20 and Q_c at 2 kHz the linear model gives
    ~2.3 kHz (REFERENCE.md), not the measured 1730 Hz. On the sampled loop that runs (50 kHz)
    the discrete Q P_m^-1 meets the ZOH plant, not P_m itself: equal to 1 %."""
    cl = designs.reports["eq20"].metrics.closed_loop
    assert cl["pid+ff+dob"].bandwidth_hz == pytest.approx(cl["pid+ff"].bandwidth_hz, rel=1e-2)
    assert cl["pid+ff"].bandwidth_hz == pytest.approx(2300, rel=0.05)
    assert cl["pid"].bandwidth_hz == pytest.approx(1000, rel=0.05)
    dob = designs.reports["eq20"].metrics.dob_loop
    assert dob.closed_loop_stable


def test_eq12_tau():
    """A third-order Butterworth (Eq. 12's form) with tau = 1/w is -3.01 dB at w; with the
    printed tau = 2 pi/w its -3 dB point is w/(2 pi) (closed form: the cut-off is 1/tau)."""
    w = 2 * math.pi * 800
    for tau, cutoff in ((1 / w, w), (2 * math.pi / w, w / (2 * math.pi))):
        q = control.tf([1.0], np.polymul([tau, 1.0], [tau**2, tau, 1.0]))
        assert 20 * math.log10(abs(q(1j * cutoff))) == pytest.approx(-3.0103, abs=1e-3)


def test_eq18_hurwitz_interval():
    """Routh on s^3 + 2 s^2 + 2 s + (1 + R_d): 1 + R_d > 0 and 2 * 2 > 1 + R_d, i.e.
    R_d in (-1, 3), which contains the paper's (-1, 1)."""
    lo, hi = ctl.hurwitz_interval(np.array([1.0, 2.0, 2.0, 1.0]), np.array([1.0]))
    assert (lo, hi) == pytest.approx((-1.0, 3.0), abs=1e-9)
    from fts_tool.lti import butterworth

    unit = butterworth(3, 1.0)
    assert ctl.hurwitz_interval(unit.den, unit.num) == pytest.approx((-1.0, 3.0), abs=1e-9)


def _within(seconds, f, *args):
    """f(*args) in a daemon thread, failing (not hanging) if it takes longer than seconds."""
    import threading

    out = []
    th = threading.Thread(target=lambda: out.append(f(*args)), daemon=True)
    th.start()
    th.join(seconds)
    assert not th.is_alive(), f"{f.__name__}{args} did not return within {seconds} s"
    return out[0]


def test_hurwitz_interval_far_edges_terminate():
    """Edges beyond ~4.5e3, where doubles are spaced more than 1e-12 apart, used to hang the
    bisection. Routh on s^3 + 100 s^2 + 100 s + (1 + R): 1 + R > 0 and 100 * 100 > 1 + R, i.e.
    R in (-1, 9999); s + 1e4 + R is Hurwitz for R > -1e4, with no upper edge (infinity, no
    longer +2^60)."""
    lo, hi = _within(10, ctl.hurwitz_interval, [1.0, 100.0, 100.0, 1.0], [1.0])
    assert (lo, hi) == pytest.approx((-1.0, 9999.0), rel=1e-12, abs=1e-12)
    lo, hi = _within(10, ctl.hurwitz_interval, [1.0, 1e4], [1.0])
    assert lo == pytest.approx(-1e4, rel=1e-12)
    assert hi == math.inf
    assert _within(10, ctl.hurwitz_interval, [1.0, 1.0], [1.0]) == pytest.approx(
        (-1.0, math.inf), abs=1e-12)


# --- IFF paper: Eq. 34 -------------------------------------------------------------------------

def test_eq34_by_eqs_11_12_gives_0_203():
    """Eqs. 11-12 on Eq. 34 as stated: w = sqrt(5.606e6), z = sqrt(6.072e6/2.141),
    zeta = (w - z)/(2 z) = 0.203, not the paper's 0.3; K = w sqrt(w/z)/2.141."""
    w, z = math.sqrt(5.606e6), math.sqrt(6.072e6 / 2.141)
    cf = eq34_closed_form()
    assert cf["pole_rad_s"] == pytest.approx(w, rel=1e-12)
    assert cf["zero_rad_s"] == pytest.approx(z, rel=1e-12)
    assert cf["damping_max"] == pytest.approx((w - z) / (2 * z), rel=1e-12)
    assert cf["damping_max"] == pytest.approx(0.203, abs=5e-4)
    assert cf["integrator_gain"] == pytest.approx(w * math.sqrt(w / z) / 2.141, rel=1e-12)
    assert abs(cf["damping_max"] - 0.3) > 0.09
