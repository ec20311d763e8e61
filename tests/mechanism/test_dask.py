"""``--workers N|tcp://host:port`` of ``fts optimize`` (issue 27, item 7): DE generations,
the tolerance Monte-Carlo, the Pareto candidates and the FE checks on 2 local processes and
on a Dask cluster.

The cluster is a LocalCluster in this process (the ``scheduler`` fixture of tests/conftest.py:
one worker, two threads, TCP so that its address is one a user would give); every run must
give the results of ``--workers 1`` to the last bit, and the failures (no dask, no scheduler,
a malformed address) must be one-line errors naming ``--workers``.
"""

from __future__ import annotations

import json
import socket
import sys

import pytest

from fts_tool import _pool
from fts_tool.errors import InputError
from fts_tool.mechanism import optimize as opt
from fts_tool.mechanism.optimize import (
    OptimizeConfig,
    fe_checks,
    optimize_design,
    pareto_designs,
    tolerance_study,
)

from ..conftest import one_line_error, run_fts, run_fts_process


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_cluster_gives_the_optimum_of_one_process(scheduler):
    assert scheduler.startswith("tcp://127.0.0.1:")
    cfg = OptimizeConfig()
    one = optimize_design(cfg, seed=3, maxiter=12, workers=1)
    many = optimize_design(cfg, seed=3, maxiter=12, workers=scheduler)
    assert many.design == one.design and many.objective == one.objective
    assert many.history == one.history and many.evaluations == one.evaluations


def test_cli_workers_address(scheduler, tmp_path):
    args = ["optimize", "--maxiter", "8", "--seed", "2", "-q"]
    r1 = run_fts(*args, "--workers", "1", "-o", str(tmp_path / "one.json"))
    r2 = run_fts(*args, "--workers", scheduler, "-o", str(tmp_path / "dask.json"))
    assert r1.code == 0 and r2.code == 0, (r1.stderr, r2.stderr)
    one = json.loads((tmp_path / "one.json").read_text())
    two = json.loads((tmp_path / "dask.json").read_text())
    assert two["design"] == one["design"] and two["objective"] == one["objective"]


def test_unreachable_scheduler_is_one_line(monkeypatch, tmp_path):
    pytest.importorskip("distributed")
    from fts_tool import _dask

    monkeypatch.setattr(_dask, "CONNECT_TIMEOUT_S", 0.5)
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(InputError, match="cannot reach the Dask scheduler at " + address):
        optimize_design(OptimizeConfig(), maxiter=2, workers=address)


@pytest.mark.slow  # the connection is given its full 10 s before the scheduler counts as gone
def test_unreachable_scheduler_cli_leaves_nothing(tmp_path):
    pytest.importorskip("distributed")
    r = run_fts_process("optimize", "--maxiter", "2", "--workers",
                        f"tcp://127.0.0.1:{_free_port()}", "-o", "m.json", cwd=tmp_path,
                        timeout=120)
    assert r.code == 2 and one_line_error(r), r.stderr
    assert "--workers" in r.stderr and "cannot reach the Dask scheduler" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_without_dask_installed(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if not installed
    with pytest.raises(InputError, match="needs the optional extra 'dask'") as err:
        optimize_design(OptimizeConfig(), maxiter=2, workers="tcp://127.0.0.1:8786")
    assert "fts-toolchain[dask]" in str(err.value.hint)


@pytest.mark.parametrize("value", ["tcp://host", "http://h:1", "abc", "tcp://h:1/x"])
def test_malformed_address(value, tmp_path):
    r = run_fts("optimize", "--maxiter", "2", "--workers", value, "-o",
                str(tmp_path / "m.json"))
    assert r.code == 2 and one_line_error(r), r.stderr
    assert "--workers" in r.stderr and "Dask scheduler address tcp://host:port" in r.stderr


def _probe(item: int, payload: int) -> tuple[int, int]:
    return item, item * payload


@pytest.mark.parametrize("kind", ["1", "2", "dask"])
def test_every_pool_keeps_the_order(kind, scheduler):
    workers = scheduler if kind == "dask" else int(kind)
    pool = _pool.open_pool(workers, 3)
    try:
        assert pool.map(_probe, range(40)) == [(i, 3 * i) for i in range(40)]
        assert list(pool.imap(_probe, [5, 1, 4])) == [(5, 15), (1, 3), (4, 12)]
    finally:
        pool.close()


@pytest.fixture(params=["2", "dask"])
def workers(request, scheduler):
    return scheduler if request.param == "dask" else 2


def test_tolerance_study_is_the_same_on_workers(workers, monkeypatch):
    monkeypatch.setattr(opt, "_TOLERANCE_CHUNK", 40)  # 8 pieces
    cfg = OptimizeConfig()
    one = tolerance_study(cfg, cfg.design, 1e-5, samples=300, seed=4)
    assert tolerance_study(cfg, cfg.design, 1e-5, samples=300, seed=4, workers=workers) == one


def test_pareto_designs_are_the_same_on_workers(workers, monkeypatch):
    # small pieces, so that both stages have several tasks to reorder or lose
    monkeypatch.setattr(opt, "_PARETO_CHUNK", 64)
    monkeypatch.setattr(opt, "_FILTER_BLOCK", 16)
    cfg = OptimizeConfig()
    one = pareto_designs(cfg, 6, samples=256, seed=2)
    assert len(one) == 6
    assert pareto_designs(cfg, 6, samples=256, seed=2, workers=workers) == one


def test_pareto_filter_blocks_change_nothing(monkeypatch):
    """The dominance test in blocks gives the kept set of the one-row-at-a-time filter."""
    cfg = OptimizeConfig()
    one = pareto_designs(cfg, 1000, samples=256, seed=5)
    monkeypatch.setattr(opt, "_FILTER_BLOCK", 1)
    assert pareto_designs(cfg, 1000, samples=256, seed=5) == one


@pytest.mark.parametrize("value", [0, 65, "tcp://h"])
def test_tolerance_and_pareto_refuse_bad_workers(value):
    cfg = OptimizeConfig()
    with pytest.raises(InputError, match="worker processes"):
        tolerance_study(cfg, cfg.design, 1e-5, workers=value)
    with pytest.raises(InputError, match="worker processes"):
        pareto_designs(cfg, 2, samples=64, workers=value)


@pytest.mark.slow  # three FE checks of two designs (about 8 s each)
def test_fe_checks_are_the_same_on_workers(scheduler):
    pytest.importorskip("skfem")
    pytest.importorskip("gmsh")
    cfg = OptimizeConfig()
    designs = [cfg.design, {**cfg.design, "t_c": 0.45e-3, "R": 1.2e-3}]

    def figures(res):  # the artefact's records without the meshes' wall times
        return [s.model_dump(exclude={"mesh": {"__all__": {"seconds"}}}) for s, _ in res]

    one = fe_checks(cfg, designs)
    assert one[0][1] is not None and one[1][1] is None
    for workers in (2, scheduler):
        many = fe_checks(cfg, designs, workers=workers)
        assert figures(many) == figures(one)
        assert many[0][1].f1_hz == one[0][1].f1_hz


@pytest.mark.slow  # the Pareto sample (16384 designs) and three FE checks, twice
def test_cli_pareto_with_fe_check_on_two_processes(tmp_path):
    pytest.importorskip("skfem")
    pytest.importorskip("gmsh")
    args = ["optimize", "--evaluate", "--pareto", "2", "--check-fe", "--tolerance", "0.01mm",
            "-q"]
    r1 = run_fts(*args, "--workers", "1", "-o", str(tmp_path / "one.json"))
    r2 = run_fts(*args, "--workers", "2", "-o", str(tmp_path / "two.json"))
    assert r1.code == 0 and r2.code == 0, (r1.stderr, r2.stderr)
    one, two = (_without_timings(json.loads((tmp_path / f).read_text()))
                for f in ("one.json", "two.json"))
    assert one["schema"] == "fts.mechanism/2"
    assert all(p["fe_check"]["rows"]["f1_hz"]["fe"] > 0 for p in one["pareto"])
    assert two == one


def _without_timings(art: dict) -> dict:
    """The artefact without what differs between any two runs (provenance, wall times)."""
    art.pop("provenance", None)
    for fe in [art.get("fe_check")] + [p.get("fe_check") for p in art.get("pareto") or []]:
        for m in (fe or {}).get("mesh", []):
            m.pop("seconds")
    if art.get("optimizer"):
        art["optimizer"].pop("wall_s")
    return art


def test_cli_tolerance_and_pareto_on_a_cluster(scheduler, tmp_path, monkeypatch):
    from fts_tool.mechanism import run

    monkeypatch.setattr(opt, "_PARETO_CHUNK", 64)  # the CLI's Pareto sample is 16384 designs:
    monkeypatch.setattr(run, "pareto_designs", _small_pareto)  # a smaller one here
    args = ["optimize", "--maxiter", "3", "--seed", "1", "--tolerance", "0.01mm", "--pareto",
            "3", "-q"]
    r1 = run_fts(*args, "--workers", "1", "-o", str(tmp_path / "one.json"))
    r2 = run_fts(*args, "--workers", scheduler, "-o", str(tmp_path / "dask.json"))
    assert r1.code == 0 and r2.code == 0, (r1.stderr, r2.stderr)
    one, two = (_without_timings(json.loads((tmp_path / f).read_text()))
                for f in ("one.json", "dask.json"))
    assert len(one["pareto"]) == 3 and one["tolerance"]["samples"] == 500
    assert two == one


_PARETO = pareto_designs


def _small_pareto(cfg, n, **kw):
    return _PARETO(cfg, n, samples=256, **kw)
