"""`fts tune` and `fts verify` on one channel of a multi-channel plant (`--channel OUT,IN`):
the channel chosen is the one named, checked against the same model given as a
single-channel plant file (an independent path: no channel selection at all)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ..conftest import EQ19_PARAMS, one_line_error, run_fts, write_json

# Two channels of one input: y1 is the FTS paper's plant (Eq. 19), y2 the same dynamics at
# three times the gain, so a design on the wrong channel has a third of the gains.
Y2_PARAMS = {**EQ19_PARAMS, "gain": 3 * EQ19_PARAMS["gain"]}
TUNE = ("--method", "lp", "--no-dob", "--no-ff")


def _channel(output: str, params: dict) -> dict:
    return {"output": output, "input": "u1", "units": {"input": "V", "output": "m"},
            "model": {"structure": "fts3", "params": dict(params)}}


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    mimo = {"schema": "fts.plant/3",
            "channels": [_channel("y1", EQ19_PARAMS), _channel("y2", Y2_PARAMS)]}
    single = {"schema": "fts.plant/3", "units": {"input": "V", "output": "m"},
              "model": {"structure": "fts3", "params": dict(Y2_PARAMS)}}
    return {"mimo": write_json(tmp_path / "mimo.json", mimo),
            "y2": write_json(tmp_path / "y2.json", single)}


def _gains(path: Path) -> tuple[float, float, float]:
    pid = json.loads(path.read_text())["pid"]
    return pid["kp"], pid["ki"], pid["kd"]


def test_tune_on_a_named_channel_is_the_design_on_that_channel_alone(files, tmp_path):
    by_name, by_number, alone = (tmp_path / n for n in ("a.json", "b.json", "c.json"))
    r = run_fts("tune", str(files["mimo"]), "--channel", "y2,u1", *TUNE, "-o", str(by_name))
    assert r.code == 0, r.stderr
    assert run_fts("tune", str(files["mimo"]), "--channel", "2,1", *TUNE, "-o",
                   str(by_number)).code == 0
    assert run_fts("tune", str(files["y2"]), *TUNE, "-o", str(alone)).code == 0
    assert _gains(by_name) == pytest.approx(_gains(alone), rel=1e-9)
    # the channel is said: in the summary and in the design record, by name either way
    assert "mimo.json(y2,u1)" in "".join(r.stderr.split())  # the title may wrap
    for path in (by_name, by_number):
        design = json.loads(path.read_text())["design"]
        assert [p["plant"] for p in design["plants"]] == [f"{files['mimo']} (y2,u1)"]
    assert _gains(by_number) == pytest.approx(_gains(alone), rel=1e-9)
    y1 = tmp_path / "y1.json"
    assert run_fts("tune", str(files["mimo"]), "--channel", "y1,u1", *TUNE, "-o",
                   str(y1)).code == 0
    # the LP's gains scale as 1/|P|: y1 has a third of y2's gain, so three times the gains
    assert _gains(y1)[1] == pytest.approx(3 * _gains(alone)[1], rel=1e-3)


def test_verify_on_a_named_channel_checks_that_channel(files, tmp_path):
    c = tmp_path / "c.json"
    assert run_fts("tune", str(files["y2"]), *TUNE, "-o", str(c)).code == 0
    reports = {}
    for name, args in {"mimo": (str(files["mimo"]), "--channel", "y2,u1"),
                       "alone": (str(files["y2"]),)}.items():
        out = tmp_path / f"r_{name}.json"
        r = run_fts("verify", *args, str(c), "-o", str(out))
        assert r.code in (0, 1), r.stderr
        reports[name] = json.loads(out.read_text())
    assert reports["mimo"]["plants"][0]["name"] == f"{files['mimo']} (y2,u1)"
    a, b = (reports[k]["plants"][0]["metrics"]["loop"] for k in ("mimo", "alone"))
    assert a["gain_margin"] == pytest.approx(b["gain_margin"], rel=1e-12)
    assert a["phase_margin_deg"] == pytest.approx(b["phase_margin_deg"], rel=1e-12)
    # on the other channel (a third of the gain) the same controller has other margins
    out = tmp_path / "r_y1.json"
    run_fts("verify", str(files["mimo"]), "--channel", "1,1", str(c),
            "-o", str(out))
    y1 = json.loads(out.read_text())["plants"][0]["metrics"]["loop"]
    assert y1["gain_margin"] == pytest.approx(3 * a["gain_margin"], rel=1e-3)


@pytest.mark.parametrize("command", ["tune", "verify"])
def test_a_multi_channel_plant_without_a_channel_names_them_and_the_flag(files, tmp_path,
                                                                         command):
    c = tmp_path / "c.json"
    assert run_fts("tune", str(files["y2"]), *TUNE, "-o", str(c)).code == 0
    extra = (str(c),) if command == "verify" else (*TUNE, "-o", str(tmp_path / "x.json"))
    r = run_fts(command, str(files["mimo"]), *extra)
    assert r.code == 2 and one_line_error(r), r.stderr
    line = r.stderr
    assert "2 channels (y1,u1, y2,u1)" in line and "--channel" in line
    assert str(files["mimo"]) in line


@pytest.mark.parametrize("spec, expected", [
    ("y3,u1", "no output 'y3'; the plant's outputs are y1, y2 (or 1 to 2)"),
    ("1,2", "no input '2'"),
    ("y1", "expected a channel as OUTPUT,INPUT"),
])
def test_an_unknown_channel_is_refused_by_name(files, tmp_path, spec, expected):
    out = tmp_path / "c.json"
    out.write_text("keep")
    r = run_fts("tune", str(files["mimo"]), "--channel", spec, *TUNE, "-o", str(out))
    assert r.code == 2 and one_line_error(r), r.stderr
    line = r.stderr
    assert "--channel" in line and expected in line
    assert out.read_text() == "keep"


def test_a_channel_of_a_single_channel_plant_or_too_many_channels_are_refused(files,
                                                                             tmp_path):
    r = run_fts("tune", str(files["y2"]), "--channel", "1,1", *TUNE, "-o",
                str(tmp_path / "c.json"))
    assert r.code == 2 and one_line_error(r) and "the plant has one channel" in r.stderr
    r = run_fts("tune", str(files["mimo"]), "--channel", "1,1", "--channel", "2,1", "--channel",
                "1,1", *TUNE, "-o", str(tmp_path / "c.json"))
    assert r.code == 2 and one_line_error(r)
    assert "expected one channel, or one per plant (1), found 3" in r.stderr
