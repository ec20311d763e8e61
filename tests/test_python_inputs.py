"""Arguments given from Python are checked at the entry (issue 27, the new-user trial).

The command line builds every object itself; from Python a path where a Plant is expected,
1.5 samples of delay, a str where a list is expected or a gain margin of -1 had surfaced deep
inside as AttributeError / TypeError / "math domain error", or passed silently (a negative
hold delay added 10 us of delay; ``scenarios="sine"`` was read letter by letter). Each case
here must raise an :class:`~fts_tool.InputError` naming the argument, and the nearest valid
input must still work.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import fts_tool as fts
from fts_tool import lti
from fts_tool._args import checked_fields, whole_number
from fts_tool.tuning.pid import PidOptions

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "fts_zhu2019"


@pytest.fixture(scope="module")
def plant() -> fts.Plant:
    return fts.load_artefact(EXAMPLE / "plant.json", "plant")


@pytest.fixture(scope="module")
def controller(plant: fts.Plant) -> fts.Controller:
    return fts.tune_pid(plant, method="lp", dob_cutoff_hz=None, ff_cutoff_hz=None).artefact


def _raises(fn, name: str, cls: type = fts.InputError) -> str:
    with pytest.raises(cls) as info:
        fn()
    text = str(info.value)
    assert name in text, text
    assert "\n" not in text
    return text


# --- wrong types: one line that names the argument and how to get the right thing ---------

def test_a_path_for_the_plant(controller: fts.Controller) -> None:
    path = str(EXAMPLE / "plant.json")
    for fn in (lambda: fts.tune_pid(path), lambda: fts.check(path, controller),
               lambda: fts.plant_tf(path), lambda: fts.sampled_plant(path, 50e3),
               lambda: fts.frf_frd(path), lambda: fts.tune_iff(path)):
        text = _raises(fn, "plant", fts.InputTypeError)
        assert "expected a Plant, found str" in text
        assert "load_artefact(path, 'plant')" in text


def test_input_type_error_is_also_a_type_error(plant: fts.Plant) -> None:
    with pytest.raises(TypeError):
        fts.tune_pid(None)
    with pytest.raises(TypeError, match="item 1"):
        fts.tune_pid([plant, "plant2.json"])


def test_a_plant_for_the_controller(plant: fts.Plant) -> None:
    for fn in (lambda: fts.check(plant, plant), lambda: fts.controller_tf(plant),
               lambda: fts.loop_systems(plant, plant), lambda: fts.controller_blocks(plant)):
        _raises(fn, "controller: expected a Controller, found Plant", fts.InputTypeError)


def test_identify_data_of_another_type() -> None:
    text = _raises(lambda: fts.identify([1.0, 2.0]), "data", fts.InputTypeError)
    assert "read_measurement" in text


# --- option fields checked against their annotations ---------------------------------------

@pytest.mark.parametrize("field,value,expected", [
    ("computation_delay_samples", 1.5, "expected a whole number, found float 1.5"),
    ("sample_rate_hz", "50k", "expected a number or None, found str '50k'"),
    ("notch_hz", "100", "expected a sequence of numbers, found str '100'"),
    ("notch_hz", [100.0, "x"], "expected a sequence of numbers, found list"),
    ("use_frf", 1, "expected True/False, found int 1"),
    ("dob_cutoff_hz", "fast", "expected a number or 'auto' or None, found str 'fast'"),
    ("plant_labels", "rig A", "give a list, e.g. ['rig A']"),
])
def test_pid_option_of_another_kind(plant: fts.Plant, field: str, value: object,
                                    expected: str) -> None:
    text = _raises(lambda: fts.tune_pid(plant, **{field: value}), field, fts.InputTypeError)
    assert expected in text


def test_the_nearest_valid_options_still_work() -> None:
    o = checked_fields(PidOptions(computation_delay_samples=2.0, grid_points=np.int64(800),
                                  notch_hz=np.array([1e3, 2e3]), use_frf=np.True_))
    assert o.computation_delay_samples == 2 and isinstance(o.computation_delay_samples, int)
    assert o.grid_points == 800
    assert checked_fields(PidOptions()) == PidOptions()
    for cls in (fts.VerifyOptions, fts.IdentifyOptions):
        assert checked_fields(cls()) == cls()


def test_a_str_for_the_scenarios(plant: fts.Plant, controller: fts.Controller) -> None:
    text = _raises(lambda: fts.check(plant, controller, options=fts.VerifyOptions(
        scenarios="sine")), "scenarios", fts.InputTypeError)
    assert "give a list, e.g. ['sine']" in text


def test_fractional_samples_of_delay(plant: fts.Plant, controller: fts.Controller) -> None:
    _raises(lambda: fts.sampled_plant(plant, 50e3, computation_delay_samples=1.5),
            "computation_delay_samples: expected a whole number of samples, found float 1.5")
    _raises(lambda: fts.tune_pid(plant, computation_delay_samples=1.5),
            "computation_delay_samples")
    # 2.0 is two samples: the same system as 2
    a = fts.sampled_plant(plant, 50e3, computation_delay_samples=2.0)
    b = fts.sampled_plant(plant, 50e3, computation_delay_samples=2)
    assert a.nstates == b.nstates
    np.testing.assert_array_equal(a.A, b.A)


def test_a_negative_hold_delay(plant: fts.Plant, controller: fts.Controller) -> None:
    # it had passed and added 10 us of delay (3.6 deg at 1 kHz)
    _raises(lambda: fts.sampled_plant(plant, 50e3, hold_delay_s=-1e-5),
            "hold_delay_s: expected at least 0 s, found -1e-05 s")
    _raises(lambda: fts.loop_systems(plant, controller, hold_delay_s=-1e-5), "hold_delay_s")


# --- requirements built in Python obey the file's bounds -----------------------------------

@pytest.mark.parametrize("kwargs,expected", [
    ({"gain_margin_min": 0.5}, "expected a gain margin of at least 1"),
    ({"gain_margin_min": -1.0}, "expected a positive limit, found -1"),
    ({"gain_margin_min": "1.5"}, "expected a finite number, found '1.5'"),
    ({"phase_margin_min_deg": -400}, "expected a positive limit, found -400"),
    ({"phase_margin_min_deg": 200}, "expected a phase margin of at most 180 deg"),
    ({"monte_carlo_stable_fraction_min": 2}, "expected a value in (0, 1]"),
    ({"inner_loop_margins": "yes"}, "expected true or false"),
    ({"scenarios": {"sine": {"bogus": 1.0}}}, "unknown key 'bogus'"),
])
def test_requirements_in_python(kwargs: dict, expected: str) -> None:
    text = _raises(lambda: fts.Requirements(**kwargs), "Requirements")
    assert expected in text


def test_requirements_in_python_equal_the_file(tmp_path: Path) -> None:
    toml = tmp_path / "req.toml"
    toml.write_text("[requirements]\ngain_margin_min = 2\nphase_margin_min_deg = 45\n"
                    "[requirements.scenarios.sine]\ntracking_error_max_m = 1e-7\n")
    loaded = fts.load_requirements(toml)
    built = fts.Requirements(gain_margin_min=2, phase_margin_min_deg=45,
                             scenarios={"sine": {"tracking_error_max_m": 1e-7}})
    assert built.gain_margin_min == loaded.gain_margin_min == 2.0
    assert built.scenarios == loaded.scenarios


# --- transfer functions, grids, bandwidth --------------------------------------------------

@pytest.mark.parametrize("num,den,delay,expected", [
    ([1.0], [1.0, 1.0], -1e-3, "delay_s: expected a finite delay >= 0 s"),
    ([np.nan], [1.0, 1.0], 0.0, "num: expected a 1-D array of finite coefficients"),
    ([], [1.0, 1.0], 0.0, "num: expected a 1-D array of finite coefficients, found no"),
    (["abc"], [1.0, 1.0], 0.0, "num: expected real coefficients"),
    ([1.0], [1.0, np.inf], 0.0, "den: expected a 1-D array of finite coefficients"),
])
def test_tf_coefficients(num: list, den: list, delay: float, expected: str) -> None:
    _raises(lambda: lti.Tf(num, den, delay), expected)


def test_tf_zpk_delay() -> None:
    _raises(lambda: lti.Tf.from_zpk([], [-1.0], 1.0, delay_s=float("nan")), "delay_s")


def test_frequency_grid_counts() -> None:
    _raises(lambda: lti.frequency_grid(1, 10, 0), "n: expected at least 2 grid points")
    _raises(lambda: lti.frequency_grid(1, 10, -5), "n: expected at least 2")
    _raises(lambda: lti.frequency_grid(1, 10, 10.5), "n: expected a whole number")
    _raises(lambda: lti.frequency_grid(1, 10, 10, per_mode=-1), "per_mode")
    assert lti.frequency_grid(1, 10, 10.0).size == 10


def test_margins_grid_counts(plant: fts.Plant) -> None:
    _raises(lambda: fts.margins_grid(plant, 50e3, n=0), "n: expected at least 2")
    _raises(lambda: fts.margins_grid(plant, 50e3, per_mode=-1), "per_mode")


def _first_order(w: np.ndarray) -> np.ndarray:
    return 1 / (1 + 1j * w / 100.0)


def test_bandwidth_grid_and_level() -> None:
    good = np.geomspace(1, 1e4, 100)
    # 1/(1 + s/100): -3.01 dB at 100 rad/s = 15.915 Hz (closed form); -3 dB a hair below
    assert lti.bandwidth_hz(_first_order, good) == pytest.approx(
        np.sqrt(10 ** 0.3 - 1) * 100 / (2 * np.pi), rel=1e-6)
    _raises(lambda: lti.bandwidth_hz(_first_order, good[::-1]), "omega")
    _raises(lambda: lti.bandwidth_hz(_first_order, np.linspace(-1e4, 1e4, 100)), "omega")
    _raises(lambda: lti.bandwidth_hz(np.array([]), np.array([])), "omega")
    _raises(lambda: lti.bandwidth_hz(_first_order(good[:50]), good), "T: expected T of shape")
    _raises(lambda: lti.bandwidth_hz(_first_order, good, drop_db=3), "drop_db")


def test_unknown_artefact_kind() -> None:
    text = _raises(lambda: fts.load_artefact(EXAMPLE / "plant.json", "plnt"), "kind")
    assert "unknown artefact kind 'plnt'; expected one of:" in text
    assert "plant.json" not in text  # the argument is wrong, not the file


def test_whole_number_bounds() -> None:
    assert whole_number(np.int32(3), "m", lo=0) == 3
    for bad in (True, "3", 3.5, float("inf"), None):
        with pytest.raises(fts.InputError, match="m: expected a whole number"):
            whole_number(bad, "m")
    with pytest.raises(fts.InputError, match="m: expected 0 to 100 samples, found 101"):
        whole_number(101, "m", lo=0, hi=100, what="samples")


# --- second trial: python-control systems, numpy scalars, the loop options ----------------

def test_margins_of_a_python_control_system() -> None:
    import control

    w = np.geomspace(1.0, 1e6, 2000)
    # L = 1000/s: |L| = 1 at 1000 rad/s, phase -90 deg there: PM 90 deg (closed form); it
    # had been called at the real omega (L(omega), not L(j omega)): PM 180 deg
    for loop in (control.tf([1e3], [1, 0]), lti.Tf([1e3], [1.0, 0.0])):
        m = fts.loop_margins(loop, w)
        assert m.phase_margin_deg == pytest.approx(90.0, abs=1e-9)
        assert m.pm_frequency_rad_s == pytest.approx(1e3, rel=1e-9)
    # a discrete system at z = e^{j omega dt}: python-control's own margin
    d = control.c2d(control.tf([1e3], [1, 0]), 1e-4)
    wd = np.geomspace(1.0, 0.99 * np.pi / 1e-4, 2000)
    with warnings.catch_warnings():  # python-control evaluates at its pole z = 1
        warnings.simplefilter("ignore", RuntimeWarning)
        ref = control.stability_margins(d)
    assert fts.loop_margins(d, wd).phase_margin_deg == pytest.approx(ref[1], rel=1e-6)


def test_bandwidth_of_a_python_control_system() -> None:
    import control

    w = np.geomspace(1.0, 1e6, 2000)
    # 1/(1 + s/wb), wb = 2 pi 100: -3 dB at sqrt(10^0.3 - 1) wb (closed form), 99.76 Hz
    expected = np.sqrt(10 ** 0.3 - 1) * 100.0
    assert lti.bandwidth_hz(control.tf([1], [1 / (2 * np.pi * 100), 1]), w) == \
        pytest.approx(expected, rel=1e-6)


def test_numpy_scalars_are_python_numbers(plant: fts.Plant, controller: fts.Controller
                                          ) -> None:
    req = fts.Requirements(gain_margin_min=np.int64(2), inner_loop_margins=np.True_)
    assert req.gain_margin_min == 2.0 and req.inner_loop_margins is True
    a = fts.tune_pid(plant, method="lp", crossover_hz=np.int64(500), dob_cutoff_hz=None,
                     ff_cutoff_hz=None).artefact
    b = fts.tune_pid(plant, method="lp", crossover_hz=500.0, dob_cutoff_hz=None,
                     ff_cutoff_hz=None).artefact
    assert a.pid == b.pid
    opts = fts.VerifyOptions(monte_carlo=np.int64(3), seed=np.int64(0), scenarios=("sine",))
    r = fts.check(plant, controller, options=opts, workers=np.int64(1))
    assert r.artefact.metrics.monte_carlo.samples == 3
    assert fts.sampled_plant(plant, np.float32(5e4)).dt == pytest.approx(2e-5)


def test_loop_options_checked_as_verify_checks_them(plant: fts.Plant,
                                                    controller: fts.Controller) -> None:
    # 0.5 samples had become 0 silently
    _raises(lambda: fts.loop_systems(plant, controller, computation_delay_samples=0.5),
            "computation_delay_samples")
    _raises(lambda: fts.loop_systems(plant, controller, hold_delay_s="0"), "hold_delay_s")
    _raises(lambda: fts.controller_blocks(controller, sample_rate_hz="50k"), "sample_rate_hz")
    _raises(lambda: fts.sampled_plant(plant, True), "sample_rate_hz")
    # a billion samples of delay had been a MemoryError
    _raises(lambda: fts.sampled_plant(plant, 5e4, computation_delay_samples=10**9),
            "computation_delay_samples: expected 0 to 100 samples")


def test_infinite_and_odd_grid_inputs() -> None:
    _raises(lambda: lti.frequency_grid(1, np.inf, 100), "f_max < inf")
    _raises(lambda: lti.frequency_grid(1, 10, 10, extra_hz=[np.nan]), "extra_hz")
    _raises(lambda: lti.frequency_grid(1, 10, 10, extra_hz="5"), "extra_hz")
    for delay in (True, None, "1e-3"):
        _raises(lambda d=delay: lti.Tf([1.0], [1.0, 1.0], delay_s=d), "delay_s")
    _raises(lambda: lti.Tf("1", [1.0, 1.0]), "num: expected real coefficients")


def test_monte_carlo_variations(plant: fts.Plant, controller: fts.Controller) -> None:
    def run(**kw: object) -> fts.VerifyResult:
        return fts.check(plant, controller, options=fts.VerifyOptions(
            scenarios=("sine",), monte_carlo=3, **kw))

    _raises(lambda: run(variations={"bogus": 1.0}), "unknown variation(s) ['bogus']")
    _raises(lambda: run(variations={"gain": 2.0}), "relative half-range in [0, 1)")
    # one key given: the others keep their defaults (it had been a KeyError)
    assert fts.VerifyOptions(variations={"gain": 0.2}).variations["f0_hz"] == 0.10
    assert run(variations={"gain": 0.2}).artefact.metrics.monte_carlo.samples == 3
    _raises(lambda: fts.check(plant, controller, options=fts.VerifyOptions(
        disturbance_amplitude=float("nan"))), "disturbance_amplitude")


def test_file_functions_take_paths(plant: fts.Plant) -> None:
    for fn in (lambda: fts.load_artefact(plant), lambda: fts.load_artefact(None),
               lambda: fts.load_requirements(123)):
        _raises(fn, "path: expected a path (str or os.PathLike)", fts.InputTypeError)
    _raises(lambda: fts.save_artefact("plant.json", plant), "model: expected an artefact",
            fts.InputTypeError)


def test_tls_scheduler_is_refused_in_one_line(plant: fts.Plant,
                                              controller: fts.Controller) -> None:
    text = _raises(lambda: fts.check(plant, controller, options=fts.VerifyOptions(
        monte_carlo=2), workers="tls://127.0.0.1:1"), "workers")
    assert "tls:// is not supported" in text


def test_a_path_for_the_validation_record() -> None:
    f = np.linspace(10.0, 4000.0, 400)
    data = fts.FrfTable(f, 1 / (1 + 1j * f / 500.0))
    # it had been "expected a single-channel validation record, found a multi-channel one"
    text = _raises(lambda: fts.identify(data, validation="held_out.csv"), "validation",
                   fts.InputTypeError)
    assert "found str" in text


def test_no_scenario(plant: fts.Plant, controller: fts.Controller) -> None:
    _raises(lambda: fts.check(plant, controller, options=fts.VerifyOptions(scenarios=[])),
            "scenario: expected at least one scenario of sine")


def test_verify_fields_named_by_their_python_names() -> None:
    # from Python the field the user set is named (it had been the CLI's "noise", "feed",
    # "spindle_rpm"); the command line still renders each as the flag that sets it
    from fts_tool.cli.common import flag_names
    from fts_tool.cli.verify import verify_cmd
    from fts_tool.verify.options import validate_options

    flags = flag_names(verify_cmd)
    for field, value, flag in (("noise_rms", -1.0, "--noise"), ("feed_m", -1.0, "--feed"),
                               ("spindle_hz", -1.0, "--spindle-rpm")):
        with pytest.raises(fts.InputError) as info:
            validate_options(fts.VerifyOptions(scenarios=("periodic",), **{field: value}))
        assert info.value.one_line().startswith(f"{field}: ")
        assert info.value.render(flags).startswith(f"{flag}: ")
