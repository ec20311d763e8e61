"""The demo's summary table (fts_tool.workflows.demo): figures that the verification could not
give (None: infinite or not measurable) are shown as "none", as report.html shows them."""

from __future__ import annotations

from types import SimpleNamespace

from fts_tool.workflows.demo import DemoSummary, _rows, markdown


def _summary(**optional):
    figures = dict(stroke_um=30.0, f1_hz=3500.0, k_out_n_per_um=10.0, identified_f0_hz=3215.0,
                   identified_zeta=0.008, identified_gain_um_per_v=1.1013, kp_v_per_um=-0.25,
                   ki_v_per_um_s=2968.0, kd_v_s_per_um=1.06e-5, gain_margin=1.5,
                   gain_margin_db=3.52, phase_margin_deg=50.0, crossover_hz=500.0,
                   bandwidth_pid_hz=900.0, bandwidth_full_hz=1700.0, error_pid_um=0.8,
                   error_pid_ff_um=0.3, error_pid_ff_dob_um=0.2, passed=True, seconds=1.0,
                   phase_margin_hz=500.0)
    return DemoSummary(**{**figures, **optional})


def test_missing_optional_figures_read_none():
    """gain_margin, phase_margin_hz, crossover and bandwidths are Optional in DemoSummary: with
    each None, markdown (report.md) and _rows (report.html's summary) used to raise TypeError
    from a :.2f format of None."""
    s = _summary(gain_margin=None, gain_margin_db=None, phase_margin_deg=None,
                 phase_margin_hz=None, crossover_hz=None, bandwidth_pid_hz=None,
                 bandwidth_full_hz=None, error_pid_um=float("nan"))
    rows = dict(_rows(s))
    assert rows["gain margin"] == "none"
    assert rows["phase margin"] == "none"
    assert rows["gain crossover (lowest)"] == "none"
    assert rows["−3 dB bandwidth PID / PID+FF"] == "none / none"
    assert rows["100 Hz, 5 µm tracking, max error PID / +FF / +FF+DOB"] == \
        "none / 0.300 / 0.200 µm"
    text = markdown(s, SimpleNamespace(checks=[]))
    assert "| gain margin | none |" in text
    assert "none = infinite" in text


def test_present_figures_keep_their_format():
    rows = dict(_rows(_summary(phase_margin_hz=None)))
    assert rows["gain margin"] == "1.50 (3.5 dB)"
    assert rows["phase margin"] == "50.0°"  # at an unknown frequency: no "at none Hz"
    assert dict(_rows(_summary()))["phase margin"] == "50.0° at 500 Hz"
    assert rows["−3 dB bandwidth PID / PID+FF"] == "900 / 1700 Hz"


def test_eq19_is_defined_once():
    """The demo's true plant is the reproduction's Eq. 19 (one definition of the paper's
    identified parameters)."""
    from fts_tool.workflows import demo
    from fts_tool.workflows.reproduction import plant

    assert demo.EQ19 is plant.EQ19
    assert demo.EQ19 == {"gain": 1.1013e-6, "f0_hz": 3215.0, "zeta": 0.008, "tau_s": 1.5e-4}
