"""Artefact models and the JSON boundary (issue #2)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fts_tool._files import write_atomic
from fts_tool.artefacts import (
    Controller,
    Plant,
    dumps_artefact,
    load_artefact,
    parse_artefact,
    save_artefact,
)
from fts_tool.errors import InputError, SchemaError

from .conftest import FTS_PLANT, write_json


def test_minimal_hand_written_plant_and_controller(tmp_path: Path):
    plant = load_artefact(write_json(tmp_path / "p.json", {
        "schema": "fts.plant/1", "units": {"input": "V", "output": "m"},
        "model": {"structure": "rational", "num": [1.0], "den": [1.0, 2.0, 3.0],
                  "delay_s": 0.0}}), "plant")
    assert isinstance(plant, Plant) and plant.model is not None
    assert plant.model.den == [1.0, 2.0, 3.0]
    ctrl = load_artefact(write_json(tmp_path / "c.json", {
        "schema": "fts.controller/1", "feedback": {"num": [1.0, 2.0], "den": [1.0, 0.0]}}))
    assert isinstance(ctrl, Controller) and ctrl.strategy == "custom"


def test_fts3_derives_eq19_coefficients():
    """Eq. 8 with the identified parameters gives Eq. 19's coefficients (FTS paper, Sec. IV-A):
    4.5e8 / ((1 + 1.5e-4 s)(s^2 + 323.2 s + 4.08e8)) in um/V; the paper rounds to 2-4 digits."""
    plant = parse_artefact(FTS_PLANT, "plant")
    num, den = np.array(plant.model.num), np.array(plant.model.den)
    tau = 1.5e-4
    expected_den = np.polymul([tau, 1.0], [1.0, 323.2, 4.08e8])
    np.testing.assert_allclose(den, expected_den, rtol=2e-3)
    assert num[0] * 1e6 == pytest.approx(4.5e8, rel=2e-3)  # m -> um


def test_fts3_contradicting_coefficients_refused():
    bad = json.loads(json.dumps(FTS_PLANT))
    bad["model"]["den"] = [1.0, 2.0, 3.0]
    with pytest.raises(InputError, match="contradicts"):
        parse_artefact(bad, "plant")


@pytest.mark.parametrize("mutate, needle", [
    (lambda d: d.update(schema="fts.plant/9"), "unsupported version"),
    (lambda d: d.update(schema="fts.gizmo/1"), "unknown kind"),
    (lambda d: d.update(schema="plant"), "expected 'fts.<kind>/<version>'"),
    (lambda d: d.pop("schema"), "missing field 'schema'"),
    (lambda d: d.update(colour="red"), "field 'colour': unknown field"),
    (lambda d: d["model"]["params"].update(f0_hz="fast"), "model.params.f0_hz"),
    (lambda d: d["model"]["params"].update(f0_hz=-3.0), "greater than 0"),
    (lambda d: d["units"].update(output="um"), "expected an SI unit"),
    (lambda d: d["units"].update(output="parsec"), "expected an SI signal unit (m, V, A, N, "),
])
def test_invalid_plants_refused_with_one_line(mutate, needle):
    data = json.loads(json.dumps(FTS_PLANT))
    mutate(data)
    with pytest.raises(InputError) as e:
        parse_artefact(data, "plant", where="plant.json")
    msg = str(e.value)
    assert needle in msg
    assert "\n" not in msg and msg.startswith("plant.json")


def test_schema_errors_are_schema_errors():
    with pytest.raises(SchemaError):
        parse_artefact({"schema": "fts.plant/9"}, "plant")
    with pytest.raises(SchemaError, match="expected a controller"):
        parse_artefact(FTS_PLANT, "controller")


def test_nan_and_infinity_refused(tmp_path: Path):
    text = json.dumps(FTS_PLANT).replace("3215.0", "NaN")
    p = tmp_path / "nan.json"
    p.write_text(text)
    with pytest.raises(InputError, match="finite number"):
        load_artefact(p)
    p.write_text(json.dumps(FTS_PLANT).replace("3215.0", "Infinity"))
    with pytest.raises(InputError, match="finite number"):
        load_artefact(p)


def test_empty_missing_and_garbage_files(tmp_path: Path):
    with pytest.raises(InputError, match="file not found"):
        load_artefact(tmp_path / "none.json")
    (tmp_path / "e.json").write_text("")
    with pytest.raises(InputError, match="empty file"):
        load_artefact(tmp_path / "e.json")
    (tmp_path / "g.json").write_text("{not json")
    with pytest.raises(InputError, match="invalid JSON"):
        load_artefact(tmp_path / "g.json")
    (tmp_path / "l.json").write_text("[1, 2]")
    with pytest.raises(InputError, match="JSON object"):
        load_artefact(tmp_path / "l.json")


def test_improper_transfer_function_refused():
    with pytest.raises(InputError, match="proper"):
        parse_artefact({"schema": "fts.controller/1",
                        "feedback": {"num": [1.0, 0.0, 0.0], "den": [1.0, 1.0]}})


def test_frf_shapes_checked():
    with pytest.raises(InputError, match="length 3"):
        parse_artefact({"schema": "fts.plant/1", "frf": {
            "freq_hz": [1.0, 2.0, 3.0], "re": [1.0, 2.0], "im": [0.0, 0.0, 0.0]}})
    with pytest.raises(InputError, match="increasing"):
        parse_artefact({"schema": "fts.plant/1", "frf": {
            "freq_hz": [1.0, 3.0, 2.0], "re": [1.0] * 3, "im": [0.0] * 3}})


def test_atomic_write_leaves_no_file_when_serialisation_fails(tmp_path: Path):
    target = tmp_path / "out.json"

    def explode() -> str:
        raise RuntimeError("serialisation failed")

    with pytest.raises(RuntimeError):
        write_atomic(target, explode)
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_keeps_old_file_on_failure(tmp_path: Path, monkeypatch):
    target = tmp_path / "out.json"
    target.write_text("old")

    def fail_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr("fts_tool._files.os.replace", fail_replace)
    with pytest.raises(InputError, match="disk full"):  # the one-line error, naming the file
        write_atomic(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


finite = st.floats(min_value=-1e12, max_value=1e12, allow_nan=False, allow_infinity=False)
nonzero = finite.filter(lambda x: abs(x) > 1e-30)


@st.composite
def plants(draw):
    order = draw(st.integers(1, 6))
    den = [draw(nonzero)] + draw(st.lists(finite, min_size=order, max_size=order))
    num = draw(st.lists(finite, min_size=1, max_size=order + 1))
    data = {"schema": "fts.plant/1",
            "units": {"input": draw(st.sampled_from(["V", "A", "m"])),
                      "output": draw(st.sampled_from(["m", "rad", "N"]))},
            "model": {"structure": "rational", "num": num, "den": den,
                      "delay_s": draw(st.floats(0, 1e-3))}}
    if draw(st.booleans()):
        n = draw(st.integers(2, 20))
        f = sorted(set(draw(st.lists(st.floats(1e-2, 1e6), min_size=n, max_size=n))))
        if len(f) >= 2:
            data["frf"] = {"freq_hz": f, "re": draw(st.lists(finite, min_size=len(f),
                                                             max_size=len(f))),
                           "im": draw(st.lists(finite, min_size=len(f), max_size=len(f)))}
    return data


@settings(max_examples=150, deadline=None)
@given(plants())
def test_round_trip_identical(data):
    model = parse_artefact(data, "plant")
    again = parse_artefact(json.loads(dumps_artefact(model)), "plant")
    assert again == model
    assert dumps_artefact(again) == dumps_artefact(model)


def test_save_and_load(tmp_path: Path):
    model = parse_artefact(FTS_PLANT, "plant")
    save_artefact(model, tmp_path / "p.json")
    assert load_artefact(tmp_path / "p.json", "plant") == model
    assert json.loads((tmp_path / "p.json").read_text())["schema"] == "fts.plant/3"


def test_controller_v1_is_upgraded_on_reading():
    """fts.controller/1 (free-form specs) loads as the current typed model."""
    c = parse_artefact({"schema": "fts.controller/1", "strategy": "pid",
                        "feedback": {"num": [1.0, 2.0], "den": [1.0, 0.0]},
                        "specs": {"gain_margin": 1.5, "phase_margin_deg": 50.0,
                                  "crossover_hz": 500.0, "derivative_pole_rad_s": 5e4,
                                  "dob_cutoff_hz": None, "ff_cutoff_hz": None,
                                  "sample_rate_hz": 5e4, "grid_points": 4000,
                                  "design_on": "model", "discretization": "tustin"},
                        "predicted": {"damping": 0.4}}, "controller")
    assert c.schema_ == "fts.controller/4"
    assert c.specs is not None and c.specs.strategy == "pid" and c.specs.crossover_hz == 500.0
    assert c.predicted is not None and c.predicted.closed_loop_damping == 0.4


def test_controller_v2_is_read_as_the_paper_lp_on_the_continuous_loop():
    c = parse_artefact({"schema": "fts.controller/2", "strategy": "pid",
                        "feedback": {"num": [1.0, 2.0], "den": [1.0, 0.0]},
                        "specs": {"strategy": "pid", "gain_margin": 1.5,
                                  "phase_margin_deg": 50.0, "crossover_hz": 500.0,
                                  "derivative_pole_rad_s": 5e4, "sample_rate_hz": 5e4,
                                  "grid_points": 4000, "design_on": "model",
                                  "discretization": "tustin"}}, "controller")
    assert c.schema_ == "fts.controller/4" and c.design is None and c.structure is None
    assert c.specs is not None and c.specs.strategy == "pid"
    assert c.specs.method == "lp" and c.specs.computation_delay_samples == 0


def test_report_v1_is_upgraded_on_reading():
    r = parse_artefact({"schema": "fts.report/1", "passed": True, "checks": [],
                        "metrics": {"gain_margin": 2.0, "phase_margin_deg": 45.0,
                                    "closed_loop_stable": True,
                                    "all_crossings": {"gain_crossovers_hz": [100.0],
                                                      "phase_margins_deg": [45.0],
                                                      "phase_crossovers_hz": [300.0],
                                                      "gain_margins": [2.0]},
                                    "closed_loop": {"pid": {"bandwidth_hz": 150.0}},
                                    "full_configuration": "pid"},
                        "settings": {"strategy": "pid", "requirements_source": "none"}},
                       "report")
    assert r.schema_ == "fts.report/4"
    assert r.metrics.loop.gain_margin == 2.0 and r.metrics.loop.crossings.gain_margins == [2.0]
    assert r.metrics.closed_loop["pid"].bandwidth_hz == 150.0


def test_strict_types_at_the_boundary():
    """A JSON boolean is not a number, a string is not a list (no silent coercion)."""
    bad = json.loads(json.dumps(FTS_PLANT))
    bad["model"]["params"]["gain"] = True
    with pytest.raises(InputError, match="model.params.gain"):
        parse_artefact(bad, "plant")
    with pytest.raises(InputError, match="feedback.num"):
        parse_artefact({"schema": "fts.controller/3", "feedback": {"num": "1", "den": [1.0]}})


def test_deeply_nested_and_non_utf8_json(tmp_path: Path):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    with pytest.raises(InputError, match="nested too deeply"):
        load_artefact(deep)
    utf16 = tmp_path / "u16.json"
    utf16.write_bytes(json.dumps(FTS_PLANT).encode("utf-16"))
    with pytest.raises(InputError, match="UTF-8"):
        load_artefact(utf16)


def test_mechanism_v1_loads_as_v2():
    """``fts.mechanism/2`` only adds the Pareto designs' FE checks (issue 27): a version-1
    file loads unchanged, as version 2."""
    from fts_tool.mechanism.optimize import OptimizeConfig, pareto_designs
    from fts_tool.mechanism.run import optimize

    art = optimize(OptimizeConfig(), evaluate_only=True).artefact
    front = pareto_designs(OptimizeConfig(), 2, samples=64)
    data = json.loads(art.model_copy(update={"pareto": front}).model_dump_json(by_alias=True))
    assert data["schema"] == "fts.mechanism/2"
    data["schema"] = "fts.mechanism/1"
    for p in data["pareto"]:
        del p["fe_check"]
    old = parse_artefact(data, "mechanism")
    assert old.schema_ == "fts.mechanism/2" and old.pareto == front
    assert old.model_dump(exclude={"pareto"}) == art.model_dump(exclude={"pareto"})
