"""Two lab forms a fresh-eyes review of the defaults found wrong (issue 23), each judged
against a truth written here (numpy and scipy only):

- a shaker test whose input is a measured force (`force [N]`): the DAQ's zero-order hold
  must not be taken out of a signal no DAQ held (the default had dropped the first mode of
  such a record: 45 % off the truth);
- a noisy FRF whose held-out score is mostly the data's own noise: the model is right (a
  fraction of a percent off the truth) and must not be called "not validated", while a model
  that misses a mode in the same data still is.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from fts_tool.ident.identify import IdentifyOptions, identify
from fts_tool.ident.quality import beyond_noise
from fts_tool.io import FrfTable, TimeSeries
from fts_tool.systems import model_tf

MODES = ((180.0, 0.02, 2e-6), (650.0, 0.01, 0.5e-6))  # f Hz, zeta, static gain (m/N)


def _truth_tf() -> tuple[np.ndarray, np.ndarray]:
    num, den = np.zeros(1), np.ones(1)
    for f, z, g in MODES:
        w = 2 * np.pi * f
        d = np.array([1.0, 2 * z * w, w * w])
        num = np.polyadd(np.polymul(num, d), g * w * w * den)
        den = np.polymul(den, d)
    return num, den


def _truth(f: np.ndarray) -> np.ndarray:
    num, den = _truth_tf()
    s = 2j * np.pi * f
    return np.polyval(num, s) / np.polyval(den, s)


def _error(model, f: np.ndarray) -> float:
    """Complex relative RMS error against the truth of the model as a sampled loop takes it:
    without the hold's half sample (the loop puts its own exact hold in)."""
    m = model_tf(model).response_hz(f) * np.exp(2j * np.pi * f * model.hold_delay_s)
    h = _truth(f)
    return float(np.linalg.norm(m - h) / np.linalg.norm(h))


@pytest.fixture(scope="module")
def shaker() -> TimeSeries:
    """2 s of band-limited random force (no hold: a continuous signal, simulated at 10x the
    record's rate and sampled), displacement and force both measured with 1 % noise."""
    fs, over = 5000.0, 10
    rng = np.random.default_rng(7)
    n = int(2 * fs)
    b, a = signal.butter(4, 1500, fs=fs * over)
    force = signal.lfilter(b, a, rng.standard_normal(n * over))
    force /= np.std(force)
    num, den = _truth_tf()
    t = np.arange(n * over) / (fs * over)
    _, y, _ = signal.lsim((num, den), force, t)  # linear between the fine samples
    y, force = y[::over], force[::over]
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    force = force + 0.01 * rng.standard_normal(n)
    return TimeSeries(fs=fs, u=force, y=y, input_unit="N", output_unit="m")


def test_a_measured_force_is_not_taken_as_a_daq_output(shaker: TimeSeries):
    r = identify(shaker)
    model, fit = r.artefact.model, r.artefact.fit
    assert model is not None and fit is not None
    assert model.hold_delay_s == 0.0
    assert any("input (in N) taken as measured" in n for n in fit.notes)
    f = np.linspace(20, 1200, 600)
    assert _error(model, f) < 0.06  # Welch's 2 Hz lines across a 7 Hz wide mode: leakage
    for f0, _, _ in MODES:  # both modes, where they are
        assert min(abs(m.f_hz - f0) for m in fit.modes) < 0.01 * f0


def test_a_voltage_input_and_the_options_keep_the_daq_hold(shaker: TimeSeries):
    v = TimeSeries(fs=shaker.fs, u=shaker.u, y=shaker.y, input_unit="V", output_unit="m")
    r = identify(v, IdentifyOptions(model="rational", n_poles=4))
    assert r.artefact.model is not None and r.artefact.fit is not None
    assert r.artefact.model.hold_delay_s == pytest.approx(0.5 / shaker.fs)
    assert any("taken as a DAQ's output" in n for n in r.artefact.fit.notes)
    r = identify(shaker, IdentifyOptions(hold="zoh"))
    assert r.artefact.model is not None
    assert r.artefact.model.hold_delay_s == pytest.approx(0.5 / shaker.fs)
    # what taking a hold out of a measured force does: a half sample of phase that is not
    # there (100 us: 43 deg at 1.2 kHz) for the loop to put back
    assert _error(r.artefact.model, np.linspace(20, 1200, 600)) > 0.15


@pytest.fixture(scope="module")
def noisy_frf() -> FrfTable:
    """The two modes on 1 Hz lines with complex noise of 30 % of the RMS |H|: a held-out
    score of about 30 % for a perfect model."""
    f = np.arange(20.0, 1500.0, 1.0)
    h = _truth(f)
    rng = np.random.default_rng(3)
    sigma = 0.3 * np.sqrt(np.mean(np.abs(h) ** 2))
    noise = sigma * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) / np.sqrt(2)
    return FrfTable(f, h + noise, input_unit="N", output_unit="m")


def test_a_score_the_noise_accounts_for_is_a_warning_not_a_flag(noisy_frf: FrfTable):
    r = identify(noisy_frf)
    model, fit = r.artefact.model, r.artefact.fit
    assert model is not None and fit is not None
    assert _error(model, noisy_frf.freq_hz) < 0.05  # the model is right
    held, floor = fit.validation_nrmse, fit.validation_noise_nrmse
    assert held is not None and floor is not None
    assert held > fit.max_validation_error  # the score alone would call it not validated
    assert fit.flags == []
    excess = beyond_noise(held, floor)
    assert excess == pytest.approx(np.sqrt(max(held**2 - floor**2, 0.0))) and excess < 0.15
    assert any("(the noise estimated from the scatter of neighbouring lines) is above" in w
               for w in fit.warnings)


def test_a_model_that_misses_a_mode_in_the_same_noise_is_still_flagged(noisy_frf: FrfTable):
    r = identify(noisy_frf, IdentifyOptions(model="rational", n_poles=2))
    fit = r.artefact.fit
    assert fit is not None and r.artefact.model is not None
    assert _error(r.artefact.model, noisy_frf.freq_hz) > 0.2
    assert len(fit.flags) == 1 and "not validated" in fit.flags[0]


def test_beyond_noise_is_the_quadrature_difference():
    assert beyond_noise(0.5, 0.3) == pytest.approx(0.4)
    assert beyond_noise(0.2, 0.3) == 0.0
    assert beyond_noise(0.2, None) == 0.2
    assert beyond_noise(0.2, 0.0) == 0.2


def test_data_that_are_mostly_noise_check_no_model():
    """An output unrelated to the input has a noise floor of about 1: "within the noise"
    would pass any model; such data validate none."""
    from fts_tool.ident.quality import MAX_CHECKING_FLOOR, within_noise

    assert within_noise(0.35, 0.15, 0.344)
    assert not within_noise(0.65, 0.15, 0.344)  # beyond the noise by 56 %
    assert not within_noise(1.0, 0.15, 1.01)  # noise only
    assert not within_noise(0.6, 0.15, MAX_CHECKING_FLOOR + 0.01)
    assert not within_noise(0.1, 0.15, 0.05)  # within the limit: nothing to excuse


def test_a_clipped_output_is_said(shaker: TimeSeries):
    from fts_tool.ident.identify import clipping_warning

    assert clipping_warning(shaker.y, "m") == []  # a response reaches its extremes once
    rail = 0.6 * np.max(np.abs(shaker.y))
    clipped = np.clip(shaker.y, -rail, rail)
    (warning,) = clipping_warning(clipped, "m")
    at = int(np.count_nonzero(np.abs(clipped) == rail))
    assert f"in {at} samples" in warning and "clipped" in warning
    # identify flags it (the CLI exits 1): a clipped record validates no linear model
    fit = identify(TimeSeries(fs=shaker.fs, u=shaker.u, y=clipped, input_unit="N",
                              output_unit="m")).artefact.fit
    assert fit is not None and warning in fit.flags
    assert identify(shaker).artefact.fit.flags == []  # type: ignore[union-attr]


def test_a_time_series_built_in_python_is_checked():
    from fts_tool.errors import InputError

    good = np.sin(np.arange(100.0))
    for kwargs, expected in [
        ({"fs": -1.0}, "TimeSeries.fs: expected a sample rate above 0 Hz"),
        ({"u": np.ones((100, 2))}, "TimeSeries.u: expected a 1-D array"),
        ({"y": good[:99]}, "TimeSeries.y: expected 100 samples like 'u', found 99"),
        ({"u": np.r_[good[:50], np.nan, good[51:]]}, "found nan at sample 50"),
    ]:
        args = {"fs": 1e3, "u": good, "y": good, **kwargs}
        with pytest.raises(InputError, match=expected.replace("(", r"\(")):
            TimeSeries(**args)
