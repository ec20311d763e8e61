"""``fts verify --monte-carlo N --workers N|tcp://host:port`` (issue 27, item 7).

The samples are drawn in this process; their per-sample analysis (margins, bandwidth,
stability on each sample's own grid) is done by 2 local processes or a Dask cluster (the
``scheduler`` fixture of tests/conftest.py) and must come back complete and in order: the
figures sample by sample, the Monte-Carlo metrics and the whole report equal those of
``--workers 1`` to the last bit. A bad ``--workers`` is a one-line error naming it.
"""

from __future__ import annotations

import json
import socket

import pytest

from fts_tool import _dask
from fts_tool.artefacts import parse_artefact
from fts_tool.errors import InputError
from fts_tool.tuning.iff import tune_iff
from fts_tool.tuning.pid import tune_pid
from fts_tool.verify import montecarlo as mc
from fts_tool.verify.common import VerifyOptions, scenario_options
from fts_tool.verify.run import check
from fts_tool.verify.sampling import resolve_loop

from ..conftest import FTS_PLANT, IFF_PLANT, PAPER_TUNE, one_line_error, run_fts, write_json


@pytest.fixture(scope="module")
def fts():
    plant = parse_artefact(FTS_PLANT, "plant")
    return plant, tune_pid(plant, **PAPER_TUNE).artefact


@pytest.fixture(params=["2", "dask"])
def workers(request, scheduler):
    return scheduler if request.param == "dask" else 2


def _setup(plant, c, samples):
    opts = VerifyOptions(monte_carlo=samples, seed=3)
    opts, _ = scenario_options(plant, opts, c.specs.crossover_hz if c.specs else None)
    return resolve_loop(c, opts), opts


def _rows(figs):
    """Each sample's figures, and its exact ZOH plant, in order (bit-exact comparison)."""
    return [(f.gain_margin, f.phase_margin_deg, f.bandwidth_hz, f.stable,
             f.zoh.phi.tobytes() if f.zoh is not None else None) for f in figs]


def test_feedback_monte_carlo_is_the_same_on_workers(fts, workers):
    plant, c = fts
    loop, opts = _setup(plant, c, 8)
    seen = {}
    each = mc._each

    def spy(items, task, payload, o, w):  # keep the per-sample figures of both runs
        seen[w] = each(items, task, payload, o, w)
        return seen[w]

    mp = pytest.MonkeyPatch()
    mp.setattr(mc, "_each", spy)
    try:
        one = mc.monte_carlo_feedback(plant, c, loop, opts, [])
        many = mc.monte_carlo_feedback(plant, c, loop, opts, [], workers=workers)
    finally:
        mp.undo()
    assert len(seen[1]) == 8 and _rows(seen[workers]) == _rows(seen[1])
    assert many == one and one.samples == 8


@pytest.mark.slow  # the IFF design alone takes 2-4 s
def test_iff_monte_carlo_is_the_same_on_two_processes():
    plant = parse_artefact(IFF_PLANT, "plant")
    c = tune_iff(plant, damping=0.707).artefact
    opts = VerifyOptions(monte_carlo=4, seed=2, scenarios=("triangle",), frequency_hz=200,
                         amplitude=1e-6, hysteresis=0.0)
    loop = resolve_loop(c, opts)
    one = mc.monte_carlo_iff(plant, c, loop, opts, [])
    assert mc.monte_carlo_iff(plant, c, loop, opts, [], workers=2) == one
    assert one.samples == 4 and one.damping is not None


def test_progress_reaches_its_total_on_workers(fts):
    plant, c = fts
    loop, opts = _setup(plant, c, 5)
    calls = []
    opts.progress = lambda stage, done, total: calls.append((stage, done, total))
    mc.monte_carlo_feedback(plant, c, loop, opts, [], workers=2)
    steps = [d for s, d, t in calls if s == "Monte-Carlo"]
    assert steps == sorted(steps) and steps[-1] == 5 and calls[-1][1:] == (6, 6)


@pytest.mark.slow  # two verify runs of the FTS paper's design (about 4 s each)
def test_cli_report_is_the_same_on_two_processes(fts, tmp_path):
    plant = write_json(tmp_path / "plant.json", FTS_PLANT)
    ctrl = write_json(tmp_path / "c.json", json.loads(fts[1].model_dump_json(by_alias=True)))
    args = ["verify", str(plant), str(ctrl), "--monte-carlo", "10", "--seed", "5", "-q"]
    r1 = run_fts(*args, "-o", str(tmp_path / "one.json"))
    r2 = run_fts(*args, "--workers", "2", "-o", str(tmp_path / "two.json"))
    assert r1.code in (0, 1) and r2.code == r1.code, (r1.stderr, r2.stderr)
    one, two = (json.loads((tmp_path / f).read_text()) for f in ("one.json", "two.json"))
    for art in (one, two):
        art.pop("provenance")
    assert one["plants"][0]["metrics"]["monte_carlo"]["samples"] == 10
    assert two == one


@pytest.mark.parametrize("value, expected", [
    ("tcp://host", "Dask scheduler address tcp://host:port, found 'tcp://host'"),
    ("http://h:1", "Dask scheduler address tcp://host:port"),
    ("0", "expected 1 to 64 worker processes, found 0"),
    ("65", "expected 1 to 64 worker processes, found 65"),
])
def test_cli_bad_workers(value, expected, fts_plant_file, tmp_path):
    # refused before any file is read (the second file is no controller)
    r = run_fts("verify", str(fts_plant_file), str(fts_plant_file), "--monte-carlo", "4",
                "--workers", value, "-o", str(tmp_path / "r.json"))
    assert r.code == 2 and one_line_error(r), r.stderr
    assert "--workers" in r.stderr and expected in r.stderr
    assert not (tmp_path / "r.json").exists()


def test_cli_workers_without_monte_carlo_is_refused(fts_plant_file, tmp_path):
    r = run_fts("verify", str(fts_plant_file), str(fts_plant_file), "--workers", "2", "-o",
                str(tmp_path / "r.json"))
    assert r.code == 2 and one_line_error(r), r.stderr
    assert "--workers" in r.stderr and "--monte-carlo" in r.stderr


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_unreachable_scheduler_is_one_line(fts, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(_dask, "CONNECT_TIMEOUT_S", 0.5)
    plant, c = fts
    loop, opts = _setup(plant, c, 2)
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(InputError, match="cannot reach the Dask scheduler at " + address) as e:
        mc.monte_carlo_feedback(plant, c, loop, opts, [], workers=address)
    assert e.value.where == "${workers}"


def test_check_refuses_bad_workers_before_the_work(fts):
    with pytest.raises(InputError, match="worker processes") as e:
        check(*fts, options=VerifyOptions(monte_carlo=4), workers=0)
    assert e.value.where == "${workers}"
