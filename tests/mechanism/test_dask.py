"""``--workers tcp://host:port``: DE generations on a Dask cluster (issue 27, item 7).

The cluster here is a LocalCluster in this process (one worker, two threads, TCP so that its
address is one a user would give); the run must give the optimum of ``--workers 1`` to the
last bit, and the failures (no dask, no scheduler, a malformed address) must be one-line
errors naming ``--workers``.
"""

from __future__ import annotations

import json
import socket
import sys

import pytest

from fts_tool.errors import InputError
from fts_tool.mechanism.optimize import OptimizeConfig, optimize_design

from ..conftest import one_line_error, run_fts, run_fts_process


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def scheduler():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        yield cluster.scheduler_address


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
