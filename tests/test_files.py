"""Safe outputs (fts_tool._files): special files, symlinks, modes, one transaction."""

from __future__ import annotations

import errno
import io
import json
import os
import stat
import sys
from collections.abc import Iterator
from contextlib import contextmanager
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


# --- the third sweep (issue 25): several outputs as one transaction -------------------------

def _names(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir())


@contextmanager
def _file_size_limit(n: int) -> Iterator[None]:
    """``ulimit -f``: a write beyond ``n`` bytes fails with EFBIG (Python ignores SIGXFSZ)."""
    import resource

    old = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (n, old[1]))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, old)


@pytest.mark.parametrize("failing", [1, 2, 3])
def test_a_failed_write_leaves_no_temporary_file(tmp_path: Path, failing: int):
    """The ``failing``-th of three outputs is too large for the file-size limit: the ones
    before it were written to temporary files, which must all go."""
    (tmp_path / "b.txt").write_bytes(b"old b")
    outs = OutputSet()
    for i, name in enumerate(("a.txt", "b.txt", "c.txt"), start=1):
        outs.add(tmp_path / name, b"x" * (10 if i < failing else 5000))
    with _file_size_limit(1000), pytest.raises(InputError, match="File too large"):
        outs.commit()
    assert _names(tmp_path) == ["b.txt"] and (tmp_path / "b.txt").read_bytes() == b"old b"


def _replace_fails(monkeypatch: pytest.MonkeyPatch, nth: int, code: int) -> None:
    """``os.replace`` fails with ``code`` at its ``nth`` call."""
    real_replace, calls = os.replace, []

    def replace(src, dst):  # noqa: ANN001, ANN202
        calls.append(dst)
        if len(calls) == nth:
            raise OSError(code, os.strerror(code))
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)


def test_a_failed_rename_puts_back_what_was_renamed(tmp_path: Path, monkeypatch):
    """The second rename fails: the first target gets its old file back (the same inode, so
    the same bytes, mode and owner), a new one is removed, nothing else is left."""
    old = tmp_path / "old.json"
    old.write_text("old content")
    os.chmod(old, 0o640)
    inode = os.stat(old).st_ino
    outs = OutputSet()
    outs.add(old, "new content")
    outs.add(tmp_path / "new.json", "new")
    outs.add(tmp_path / "third.json", "third")
    _replace_fails(monkeypatch, 3, errno.EPERM)
    with pytest.raises(InputError, match="cannot replace the output"):
        outs.commit()
    monkeypatch.undo()
    assert _names(tmp_path) == ["old.json"]
    assert old.read_text() == "old content" and os.stat(old).st_ino == inode
    assert stat.S_IMODE(os.stat(old).st_mode) == 0o640


def test_a_failed_standard_output_takes_the_renamed_files_back(tmp_path: Path, monkeypatch):
    """Standard output is written after the renames (nothing can be taken back from it):
    when it fails, the files are put back."""
    (tmp_path / "a.json").write_text("old a")
    outs = OutputSet()
    outs.add(tmp_path / "a.json", "new a")
    outs.add(tmp_path / "b.json", "new b")
    outs.add("-", "on stdout")
    written: list[str] = []

    def broken(data: bytes) -> None:
        # the files are in place when stdout is written (the old a.json kept beside)
        written.append([n for n in _names(tmp_path) if not n.startswith(".")])
        raise InputError("cannot write to standard output (Broken pipe)", where="stdout")

    monkeypatch.setattr("fts_tool._files.write_stdout", broken)
    with pytest.raises(InputError, match="Broken pipe"):
        outs.commit()
    assert written == [["a.json", "b.json"]]
    assert _names(tmp_path) == ["a.json"] and (tmp_path / "a.json").read_text() == "old a"


def test_ctrl_c_during_the_commit_undoes_it(tmp_path: Path, monkeypatch):
    (tmp_path / "a.json").write_text("old a")
    outs = OutputSet()
    outs.add(tmp_path / "a.json", "new a")
    outs.add("-", "x")

    def interrupted(data: bytes) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("fts_tool._files.write_stdout", interrupted)
    with pytest.raises(KeyboardInterrupt):
        outs.commit()
    assert _names(tmp_path) == ["a.json"] and (tmp_path / "a.json").read_text() == "old a"


def test_old_content_is_copied_where_no_hard_link_can_be_made(tmp_path: Path, monkeypatch):
    """A file system without hard links (or protected_hardlinks): the old content is kept as
    a copy, and put back byte for byte when a later rename fails."""
    (tmp_path / "a.json").write_bytes(b"old a\x00\xff")
    outs = OutputSet()
    outs.add(tmp_path / "a.json", "new a")
    outs.add(tmp_path / "b.json", "new b")

    def no_link(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise OSError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "link", no_link)
    _replace_fails(monkeypatch, 2, errno.EIO)
    with pytest.raises(InputError, match="Input/output error"):
        outs.commit()
    monkeypatch.undo()
    assert _names(tmp_path) == ["a.json"] and (tmp_path / "a.json").read_bytes() == \
        b"old a\x00\xff"


def test_a_fifo_without_a_reader_fails_before_standard_output(tmp_path: Path, monkeypatch):
    os.mkfifo(tmp_path / "pipe")
    outs = OutputSet()
    outs.add("-", "json")
    outs.add(tmp_path / "pipe", "header")
    outs.add(tmp_path / "a.json", "a")
    written: list[bytes] = []
    monkeypatch.setattr("fts_tool._files.write_stdout", written.append)
    with pytest.raises(InputError, match="FIFO with no reader"):
        outs.commit()
    assert written == [] and _names(tmp_path) == ["pipe"]


def test_one_standard_output_per_run():
    outs = OutputSet()
    outs.declare("-", what="artefact")
    with pytest.raises(InputError, match="standard output is already the artefact"):
        outs.declare("-", what="C header")


@pytest.mark.parametrize("given, message", [
    ("out.json/", "directory path"), ("out.json/.", "directory path"),
    ("out.json/..", "directory path"), ("newdir/", "directory path"),
    ("nosuchdir/../c.json", "directory does not exist"),
    ("afile/x.json", "not a directory"), ("", "empty string"), ("a\0b", "NUL"),
])
def test_paths_are_checked_as_the_os_reads_them(tmp_path: Path, given: str, message: str,
                                                monkeypatch):
    """``os.path.realpath`` would make each of these a writable file name; the OS would not
    (or would read another file)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("a file")
    with pytest.raises(InputError, match=message):
        resolve_target(given)
    assert _names(tmp_path) == ["afile"]


def test_a_symlink_loop_as_a_directory_is_refused(tmp_path: Path):
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    with pytest.raises(InputError, match="symbolic links"):
        OutputSet().declare_dir(tmp_path / "loop", what="plots directory")
    with pytest.raises(InputError, match="symbolic links"):
        resolve_target(tmp_path / "loop" / "x.png")


@pytest.mark.parametrize("first", ["file", "directory"])
def test_an_output_the_directory_would_overwrite_is_refused(tmp_path: Path, first: str):
    """Whichever is declared first: ``-o pl/report.md --plots pl`` would lose the report."""
    pl = tmp_path / "pl"
    pl.mkdir()
    outs = OutputSet()

    def directory() -> None:
        outs.declare_dir(pl, what="plots directory", names=("report.md",),
                         suffixes=(".png",))

    if first == "directory":
        directory()
        with pytest.raises(InputError, match="a file the plots directory receives"):
            outs.declare(pl / "report.md", what="artefact")
        outs.declare(pl / "report.json", what="artefact")  # a name it does not take
        with pytest.raises(InputError, match="a file the plots directory receives"):
            outs.declare(pl / "Figure.PNG", what="JUnit report")
        new = outs.declare_dir(tmp_path / "new", what="plots directory")  # made at commit
        with pytest.raises(InputError, match="a file the plots directory receives"):
            outs.declare(new, what="C header")  # the directory itself
    else:
        outs.declare(pl / "report.md", what="artefact")
        with pytest.raises(InputError, match="the artefact is a file the plots directory"):
            directory()
