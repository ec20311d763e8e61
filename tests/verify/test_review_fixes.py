"""Regression tests of reviewed defects in fts_tool.verify (one test or group per finding)."""

from __future__ import annotations

import math

import pytest

from fts_tool.verify.common import spread

INF = math.inf


# --- spread: the worst of min/max is taken over the measured values -----------------------

def test_spread_min_skips_an_unmeasured_sample():
    # one unmeasurable bandwidth (None -> NaN) must not hide the lowest one
    s = spread([100.0, None, 200.0], "min")
    assert s.worst == 100.0
    assert s.p50 == 150.0


def test_spread_min_an_infinite_best_is_never_the_worst():
    # an infinite bandwidth (|T| never drops below -3 dB) is the best, not the worst
    assert spread([100.0, INF, 200.0], "min").worst == 100.0


def test_spread_max_skips_an_unmeasured_sample():
    assert spread([1e-6, float("nan"), 3e-6], "max").worst == 3e-6


def test_spread_max_an_infinite_worst_stays_unbounded():
    # an unstable Monte-Carlo sample's error is recorded as inf: the worst is unbounded (None)
    s = spread([1e-6, INF, 3e-6], "max")
    assert s.worst is None
    assert s.p50 == 2e-6


def test_spread_only_unmeasured_values():
    assert spread([None, float("nan")], "min").worst is None


# --- validate_options: a non-number is an InputError naming the option --------------------

_NOT_NUMBERS = [
    ("noise_rms", "abc", "noise_rms"), ("noise_rms", None, "noise_rms"),
    ("hysteresis", "0.1", "hysteresis"), ("monte_carlo", "3", "monte_carlo"),
    ("seed", "1", "seed"), ("open_loop_unstable_poles", "1", "open_loop_unstable_poles"),
    ("open_loop_integrators", [1], "open_loop_integrators"),
    ("computation_delay_samples", "2", "computation_delay_samples"),
    ("revolutions", "10", "revolutions"), ("harmonics", None, "harmonics"),
    ("feed_m", "5um", "feed_m"), ("spindle_hz", "x", "spindle_hz"),
]


@pytest.mark.parametrize(("field", "value", "name"), _NOT_NUMBERS)
def test_validate_options_non_number_is_an_input_error(field, value, name):
    from fts_tool.errors import InputError
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.options import validate_options

    opts = VerifyOptions(scenarios=("periodic",), **{field: value})
    with pytest.raises(InputError) as info:
        validate_options(opts)
    assert info.value.where == "${" + name + "}"
    assert "expected" in info.value.message and "found" in info.value.message
    assert "\n" not in info.value.one_line()


# --- validate_options: every ${name} renders as an `fts verify` flag -----------------------

_OUT_OF_BOUNDS = [
    dict(scenarios=("nope",)), dict(frequency_hz=-1.0), dict(amplitude=0.0),
    dict(duration_s=100.0), dict(hysteresis=0.7), dict(saturation=-1.0),
    dict(noise_rms=-1e-9), dict(monte_carlo=-1), dict(seed=-1),
    dict(open_loop_unstable_poles=-1), dict(open_loop_integrators=9),
    dict(sample_rate_hz=0.0), dict(computation_delay_samples=-1), dict(hold_delay_s=-1.0),
    dict(scenarios=("periodic",), spindle_hz=-5 / 60), dict(scenarios=("periodic",),
                                                            revolutions=2),
    dict(scenarios=("periodic",), harmonics=0), dict(scenarios=("periodic",), feed_m=2.0),
    dict(scenarios=("periodic",), monte_carlo=3),
]


@pytest.mark.parametrize("kw", _OUT_OF_BOUNDS)
def test_validate_options_names_render_as_cli_flags(kw):
    import re

    from fts_tool.cli.common import flag_names
    from fts_tool.cli.verify import verify_cmd
    from fts_tool.errors import InputError
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.options import validate_options

    flags = flag_names(verify_cmd)
    with pytest.raises(InputError) as info:
        validate_options(VerifyOptions(**kw))
    err = info.value
    tokens = re.findall(r"\$\{(\w+)\}", f"{err.where} {err.message} {err.hint or ''}")
    assert tokens, err.one_line()
    assert all(t in flags for t in tokens), (tokens, err.one_line())
    assert err.render(flags).startswith("--")


def test_spindle_message_gives_the_speed_in_rpm_too():
    # the CLI gives --spindle-rpm (divided by 60 into spindle_hz): -5 rpm is -0.0833 Hz
    from fts_tool.errors import InputError
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.options import validate_options

    with pytest.raises(InputError) as info:
        validate_options(VerifyOptions(scenarios=("periodic",), spindle_hz=-5 / 60))
    assert "-5 rpm" in info.value.message
    assert "-0.0833333 Hz" in info.value.message


# --- the IFF report records the half-span its hysteresis was calibrated to -----------------

def test_iff_hysteresis_records_its_input_half_span():
    from fts_tool.artefacts import parse_artefact
    from fts_tool.sim import calibrate_bouc_wen
    from fts_tool.tuning.iff import tune_iff
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.requirements import Requirements
    from fts_tool.verify.run import check

    from ..conftest import IFF_PLANT, PHYS

    plant = parse_artefact(IFF_PLANT, "plant")
    c = tune_iff(plant, damping=0.707).artefact
    amplitude = 1e-6
    rep = check(plant, c, Requirements(), VerifyOptions(
        scenarios=("sine",), amplitude=amplitude, frequency_hz=200.0, hysteresis=0.1,
        duration_s=0.01)).artefact
    h = rep.settings.hysteresis
    # the actuator's expansion reaches the tool through the stiffness divider
    # k_a / (k_a + k_f) at DC: 100 / (100 + 300) = 0.25 (IFF paper, Sec. 5)
    ka, kf = PHYS["actuator_stiffness_n_per_m"], PHYS["flexure_stiffness_n_per_m"]
    half = amplitude / (ka / (ka + kf))
    assert h.input_half_span == pytest.approx(half, rel=1e-9)
    bw = calibrate_bouc_wen(0.1, half)
    assert (h.alpha, h.beta, h.gamma) == pytest.approx((bw.alpha, bw.beta, bw.gamma))


# --- periodic_record: a growth needs a measured last-but-one revolution --------------------

def _periodic_run(bad_revolution: int | None):
    import numpy as np

    from fts_tool.sim import SimResult
    from fts_tool.sim.periodic import make_periodic_scenario

    # 5 revolutions of 100 samples; the steady state is the last one (5 // 10 -> 1)
    sc = make_periodic_scenario(sample_rate_hz=10e3, frequency_hz=100.0, revolutions=5,
                                amplitude=1e-6)
    e = np.full(sc.t.size, 1e-8)
    e[-100:] = 2e-8  # the last revolution's max |error|
    if bad_revolution is not None:
        e[bad_revolution * 100 + 10] = np.nan
    res = SimResult(t=sc.t, r=sc.r, y=(sc.r - e)[None, :], u=np.zeros((1, sc.t.size)))
    return res, sc


def test_periodic_growth_without_a_measured_last_but_one_revolution():
    from fts_tool.verify.periodic import periodic_record

    res, sc = _periodic_run(bad_revolution=3)  # the 4th revolution is not finite
    rec = periodic_record(res, sc, None, repetitive=False)
    assert not rec.diverged
    assert rec.per_revolution_max_abs_error_m[3] is None
    assert rec.error_growth is None  # no measured revolution to compare the last one with
    assert rec.max_abs_error_m == pytest.approx(2e-8)


def test_periodic_growth_of_measured_revolutions():
    from fts_tool.verify.periodic import periodic_record

    res, sc = _periodic_run(bad_revolution=None)
    rec = periodic_record(res, sc, None, repetitive=False)
    # 2e-8 / 1e-8, both above the floor (GROWTH_FLOOR 1e-3 x the 2e-6 span = 2e-9)
    assert rec.error_growth == pytest.approx(2.0, rel=1e-6)


# --- surface: a tilt term needs either slope ------------------------------------------------

def _surface(term):
    return {"surface": {"name": "s", "aperture_radius_m": 1e-3, "terms": [term]}}


def test_tilt_term_without_slopes_asks_for_either():
    from fts_tool.errors import InputError
    from fts_tool.verify.surface import surface_from_dict

    with pytest.raises(InputError) as info:
        surface_from_dict(_surface({"kind": "tilt"}))
    assert "slope_x or slope_y" in info.value.message
    assert "expected" in info.value.message and "found" in info.value.message


@pytest.mark.parametrize("key", ["slope_x", "slope_y"])
def test_tilt_term_with_one_slope_is_enough(key):
    from fts_tool.verify.surface import surface_from_dict

    s = surface_from_dict(_surface({"kind": "tilt", key: 1e-4}))
    assert getattr(s.terms[0], key) == 1e-4


# --- the periodic scenario's error checks are in the plant's output unit --------------------

def test_periodic_checks_in_the_output_unit():
    from fts_tool.artefacts import parse_artefact
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.requirements import Requirements
    from fts_tool.verify.run import check

    # a heater (W) warming a part (K) under C = 1 at 40 kHz
    plant = parse_artefact({"schema": "fts.plant/1", "units": {"input": "W", "output": "K"},
                            "model": {"num": [2.0], "den": [0.01, 1.0]}}, "plant")
    block = {"num": [1.0], "den": [1.0], "sos": [[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]]}
    c = parse_artefact({"schema": "fts.controller/3", "feedback": {"num": [1.0], "den": [1.0]},
                        "discrete": {"sample_rate_hz": 40e3, "method": "tustin",
                                     "blocks": {"feedback": block}}}, "controller")
    rep = check(plant, c, Requirements(rms_error_max_m=10.0), VerifyOptions(
        scenarios=("periodic",), spindle_hz=10.0, revolutions=3, amplitude=0.5,
        hysteresis=0.0, saturation=0.0)).artefact
    errors = [ch for ch in rep.checks if ch.name.startswith(("error_within_span[", "rms_error["))]
    assert {ch.name.split("[")[0] for ch in errors} == {"error_within_span", "rms_error"}
    assert all(ch.unit == "K" for ch in errors), [(ch.name, ch.unit) for ch in errors]
