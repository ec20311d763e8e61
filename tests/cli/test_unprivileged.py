"""Permissions (issue 25): read-only directories, another user's file in a sticky directory,
a read-only HOME. Root writes into read-only directories and replaces anyone's files, so when
the tests run as root (as in CI) fts runs as an unprivileged user: ``FTS_UNPRIVILEGED_USER``
(default ``nobody``). Root sets the scene, the user runs fts.

Without root, a read-only directory is read-only to the current user already; a file of
another user in a sticky directory cannot be made, and that test is skipped. CI sets
``FTS_REQUIRE_UNPRIVILEGED=1``, which turns every skip here into a failure.
"""

from __future__ import annotations

import functools
import json
import os
import pwd
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from ..conftest import FTS_PLANT, Run

IS_ROOT = os.geteuid() == 0
LP = ["--method", "lp", "--loop", "continuous", "--no-dob", "--no-ff"]
OLD = b"old artefact\n"


def _unavailable(reason: str) -> None:
    if os.environ.get("FTS_REQUIRE_UNPRIVILEGED") == "1":
        pytest.fail(f"{reason} (FTS_REQUIRE_UNPRIVILEGED=1)")
    pytest.skip(reason)


def _user() -> tuple[int, int]:
    """The unprivileged user's (uid, gid) fts runs as (the current user unless root)."""
    if not IS_ROOT:
        return os.geteuid(), os.getegid()
    name = os.environ.get("FTS_UNPRIVILEGED_USER", "nobody")
    try:
        pw = pwd.getpwnam(name)
    except KeyError:
        _unavailable(f"no user {name!r} to run fts as (set FTS_UNPRIVILEGED_USER)")
        raise AssertionError("unreachable") from None
    return pw.pw_uid, pw.pw_gid


@pytest.fixture
def scene() -> Iterator[Path]:
    """A directory in /tmp that the user may enter and write (not pytest's, which is the
    root's own), removed afterwards."""
    d = Path(tempfile.mkdtemp(prefix="fts-unprivileged-", dir="/tmp"))
    try:
        uid, gid = _user()
        os.chown(d, uid, gid)
        d.chmod(0o755)
        (d / "plant.json").write_text(json.dumps(FTS_PLANT))
        (d / "plant.json").chmod(0o644)
        yield d
    finally:
        for p in d.rglob("*"):  # read-only directories: make them removable
            if p.is_dir() and not p.is_symlink():
                p.chmod(0o755)
        shutil.rmtree(d)


@functools.cache
def _cannot_run(uid: int, gid: int) -> str:
    """Why the user cannot import fts with this interpreter ('' if it can)."""
    drop = {"user": uid, "group": gid, "extra_groups": []} if IS_ROOT else {}
    try:
        probe = subprocess.run([sys.executable, "-c", "import fts_tool.cli"], cwd="/",
                               env={"PATH": os.environ.get("PATH", "/usr/bin:/bin")},
                               capture_output=True, text=True, timeout=120, **drop)
    except OSError as err:  # the interpreter itself is out of reach
        return str(err)
    return "" if probe.returncode == 0 else probe.stderr[-200:]


def run_as_user(*args: str, cwd: Path, env: dict[str, str] | None = None) -> Run:
    """``fts args`` as the unprivileged user, in ``cwd``."""
    uid, gid = _user()
    drop = {"user": uid, "group": gid, "extra_groups": []} if IS_ROOT else {}
    full_env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "NO_COLOR": "1",
                "HOME": str(cwd), **(env or {})}
    problem = _cannot_run(uid, gid)
    if problem:
        _unavailable(f"uid {uid} cannot run {sys.executable} and fts_tool (make the "
                     f"interpreter and the virtual environment reachable; .ci/run does): "
                     f"{problem}")
    proc = subprocess.run([sys.executable, "-m", "fts_tool", *args], cwd=cwd, env=full_env,
                          capture_output=True, text=True, timeout=300, **drop)
    return Run(proc.returncode, proc.stdout, proc.stderr)


def _one_line(r: Run) -> bool:
    return r.stderr.count("\n") == 1 and r.stderr.startswith("fts: error: ")


def _read_only_dir(scene: Path, name: str) -> Path:
    d = scene / name
    d.mkdir()
    (d / "c.json").write_bytes(OLD)
    (d / "c.json").chmod(0o666)  # the file is writable; its directory is not
    os.chown(d, *_user())
    d.chmod(0o555)
    return d


@pytest.mark.parametrize("where", ["-o", pytest.param("--export-c", marks=pytest.mark.slow),
                                   pytest.param("--plot", marks=pytest.mark.slow)])
def test_an_output_in_a_read_only_directory_is_refused(scene: Path, where: str):
    """Refused before the work, naming the directory; nothing is created anywhere."""
    ro = _read_only_dir(scene, "ro")
    target = {"-o": "c.json", "--export-c": "c.h", "--plot": "n.png"}[where]
    others = [] if where == "-o" else ["-o", "new.json"]
    r = run_as_user("tune", "plant.json", *LP, "-q", *others, where, f"ro/{target}",
                    cwd=scene)
    assert r.code == 2, r.stderr
    assert _one_line(r) and "ro: the " in r.stderr and "not writable" in r.stderr, r.stderr
    assert sorted(p.name for p in ro.iterdir()) == ["c.json"]
    assert (ro / "c.json").read_bytes() == OLD
    assert sorted(p.name for p in scene.iterdir()) == ["plant.json", "ro"]


@pytest.mark.slow
def test_a_plots_directory_under_a_read_only_one_is_refused(scene: Path):
    _read_only_dir(scene, "ro")
    (scene / "c.json").write_text(json.dumps({
        "schema": "fts.controller/3", "strategy": "custom",
        "feedback": {"num": [1.0e6, 1.0e9], "den": [1.0, 0.0]}}))
    r = run_as_user("verify", "plant.json", "c.json", "-q", "-o", "r.json", "--plots",
                    "ro/plots", cwd=scene)
    assert r.code == 2 and _one_line(r) and "not writable" in r.stderr, r.stderr
    assert sorted(p.name for p in scene.iterdir()) == ["c.json", "plant.json", "ro"]


def test_another_users_file_in_a_sticky_directory_is_refused_before_the_work(scene: Path):
    """The user may create files in a sticky directory (like /tmp) but not replace another
    user's: ``-o new.json --export-c c.h`` with c.h root's wrote new.json, then failed on
    c.h with an internal error. Now nothing is written."""
    if not IS_ROOT:
        _unavailable("making another user's file needs root")
    sticky = scene / "shared"
    sticky.mkdir()
    sticky.chmod(0o1777)  # root's, writable by all, sticky
    (sticky / "c.h").write_bytes(OLD)
    (sticky / "c.h").chmod(0o666)  # even writable: replacing it is the owner's right
    r = run_as_user("tune", "plant.json", *LP, "-q", "-o", "shared/new.json", "--export-c",
                    "shared/c.h", cwd=scene)
    assert r.code == 2 and _one_line(r), r.stderr
    assert "belongs to another user" in r.stderr and "shared/c.h" in r.stderr
    assert sorted(p.name for p in sticky.iterdir()) == ["c.h"]
    assert (sticky / "c.h").read_bytes() == OLD


@pytest.mark.slow
def test_a_read_only_home_leaves_stderr_to_errors(scene: Path):
    """matplotlib cannot write its configuration or cache: no warning reaches stderr."""
    home = scene / "home"
    home.mkdir()
    os.chown(home, *_user())
    home.chmod(0o555)
    r = run_as_user("tune", "plant.json", *LP, "-q", "-o", "c.json", "--plot", "n.png",
                    cwd=scene, env={"HOME": str(home)})
    assert r.code == 0 and r.stderr == "", r.stderr
    assert (scene / "n.png").read_bytes().startswith(b"\x89PNG")
