"""Safe outputs (fts_tool._files): special files, symlinks, modes, one transaction."""

from __future__ import annotations

import io
import json
import os
import stat
import sys
from pathlib import Path

import pytest

from fts_tool._files import OutputSet, check_input_file, resolve_target, write_atomic
from fts_tool.errors import InputError

from .conftest import FTS_PLANT, one_line_error, run_fts, write_json

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def test_dash_means_stdout(tmp_path: Path):
    p = write_json(tmp_path / "plant.json", FTS_PLANT)
    r = run_fts("tune", str(p), "--no-dob", "--no-ff", "-q", "-o", "-")
    assert r.code == 0 and json.loads(r.stdout)["schema"] == "fts.controller/4"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["plant.json"]


def test_fifo_with_a_reader_is_written_in_place(tmp_path: Path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    rd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # the reader is there before the write
    try:
        write_atomic(fifo, "hello\n")
        assert os.read(rd, 100) == b"hello\n"
    finally:
        os.close(rd)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_fifo_without_a_reader_is_an_error_not_a_hang(tmp_path: Path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="FIFO with no reader"):
        write_atomic(fifo, "x")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_symlink_is_followed_and_kept(tmp_path: Path):
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_atomic(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(tmp_path / "created.json")
    write_atomic(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "created.json").read_text() == "made"


@pytest.mark.skipif(not IS_ROOT, reason="mknod of a character device needs root")
def test_character_device_is_written_in_place_not_replaced(tmp_path: Path):
    dev = tmp_path / "null"
    os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # our own /dev/null, in tmp_path
    p = write_json(tmp_path / "plant.json", FTS_PLANT)
    r = run_fts("tune", str(p), "--no-dob", "--no-ff", "-q", "-o", str(dev))
    assert r.code == 0, r.stderr
    assert stat.S_ISCHR(os.stat(dev).st_mode)


def test_mode_follows_umask_and_existing_files(tmp_path: Path):
    old = os.umask(0o022)
    try:
        write_atomic(tmp_path / "a.json", "x")
        assert stat.S_IMODE(os.stat(tmp_path / "a.json").st_mode) == 0o644
        (tmp_path / "b.json").write_text("y")
        os.chmod(tmp_path / "b.json", 0o600)
        write_atomic(tmp_path / "b.json", "z")
        assert stat.S_IMODE(os.stat(tmp_path / "b.json").st_mode) == 0o600
    finally:
        os.umask(old)


def test_transaction_all_or_nothing(tmp_path: Path, monkeypatch):
    """A failing output (here standard output, full) leaves every file untouched."""
    (tmp_path / "a.json").write_text("old a")
    outs = OutputSet()
    outs.add(tmp_path / "a.json", "new a")
    outs.add(tmp_path / "b.json", "new b")
    outs.add("-", "stdout")

    class Full(io.StringIO):
        buffer = property(lambda self: self)

        def write(self, s):  # type: ignore[override]
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(sys, "stdout", Full())
    with pytest.raises(InputError, match="No space left"):
        outs.commit()
    assert (tmp_path / "a.json").read_text() == "old a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_failed_producer_writes_nothing(tmp_path: Path):
    outs = OutputSet()
    outs.add(tmp_path / "a.json", "a")

    def boom() -> str:
        raise RuntimeError("serialisation failed")

    outs.add(tmp_path / "b.json", boom)
    with pytest.raises(RuntimeError):
        outs.commit()
    assert list(tmp_path.iterdir()) == []


def test_declared_directory_is_created_at_commit_only(tmp_path: Path):
    outs = OutputSet()
    d = outs.declare_dir(tmp_path / "plots")
    assert not d.exists()
    outs.add_in(d, "x.txt", "x")
    outs.commit()
    assert (d / "x.txt").read_text() == "x"


def test_targets_are_validated_before_the_work(tmp_path: Path):
    with pytest.raises(InputError, match="directory"):
        resolve_target(tmp_path)
    with pytest.raises(InputError, match="does not exist"):
        resolve_target(tmp_path / "no" / "x.json")
    with pytest.raises(InputError, match="too long"):
        resolve_target(tmp_path / ("y" * 300))


def test_inputs_must_be_regular_files(tmp_path: Path):
    os.mkfifo(tmp_path / "f")
    with pytest.raises(InputError, match="FIFO"):
        check_input_file(tmp_path / "f")
    with pytest.raises(InputError, match="directory"):
        check_input_file(tmp_path)


def test_demo_refuses_a_file_as_its_directory(tmp_path: Path):
    f = tmp_path / "demo"
    f.write_text("a file")
    r = run_fts("demo", "--out", str(f))
    assert r.code == 2 and one_line_error(r) and f.read_text() == "a file"
