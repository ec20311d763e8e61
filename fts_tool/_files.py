"""Safe file I/O for every output and input of fts.

Outputs are written as one transaction (:class:`OutputSet`): every target is validated when it
is declared (before the work), every payload is produced before anything touches the disk,
and :meth:`OutputSet.commit` then

1. opens the targets that are written in place (a FIFO without a reader fails here, before
   anything else is written);
2. writes every regular file to an unpredictable temporary file (``mkstemp``) in its
   directory;
3. keeps the old content of every file it is about to replace (a hard link, else a copy) and
   renames the temporaries over their targets;
4. writes the targets in place and standard output, last (nothing that follows can fail);
5. removes the kept old contents and fsyncs the directories.

A failure (or Ctrl-C, SIGTERM) at any step undoes the earlier ones: the renamed targets get
their old content back (or are removed if they are new), the temporary files and the
directories the commit created are removed. A run therefore produces all its outputs or leaves
every file as it was; only bytes already given to standard output or a FIFO cannot be taken
back, which is why they come last.

Targets that are not regular files are never replaced: ``-`` is standard output, a character
device or a FIFO is written in place, and a symlink is followed to the file it names. Inputs
must be regular files (a FIFO with no writer would block forever) of bounded size.
"""

from __future__ import annotations

import errno
import os
import secrets
import shutil
import signal
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError

__all__ = ["OutputSet", "Target", "resolve_target", "write_atomic", "write_stdout",
           "check_input_file", "read_input_bytes", "inputs_guarded", "note_inputs",
           "commits_watched", "committed",
           "MAX_INPUT_BYTES", "STDOUT"]

STDOUT = "-"
MAX_INPUT_BYTES = 4 * 1024**3  # 4 GiB: far above any measurement we expect, below harm

Payload = str | bytes | Callable[[], str | bytes]

# The files one command has read, by (device, inode), while :func:`inputs_guarded` is active
# (a CLI run): an output that is one of them would replace the run's own input.
_INPUTS: ContextVar[dict[tuple[int, int], str] | None] = ContextVar("fts_inputs", default=None)


@dataclass
class _Watch:
    done: bool = False
    veto: Callable[[], None] | None = None


# set while :func:`commits_watched` is active (a CLI run)
_COMMITTED: ContextVar[_Watch | None] = ContextVar("fts_committed", default=None)


@contextmanager
def commits_watched(veto: Callable[[], None] | None = None) -> Iterator[None]:
    """Until the block ends, note when an :class:`OutputSet` has committed (:func:`committed`;
    the CLI counts a run whose outputs are written as done), and call ``veto`` before each
    commit touches the disk: an exception it raises stops the commit with nothing written."""
    token = _COMMITTED.set(_Watch(veto=veto))
    try:
        yield
    finally:
        _COMMITTED.reset(token)


def committed() -> bool:
    """Whether an :class:`OutputSet` has committed inside the active :func:`commits_watched`
    block."""
    watch = _COMMITTED.get()
    return watch is not None and watch.done


@contextmanager
def inputs_guarded() -> Iterator[None]:
    """Refuse, until the block ends, any output that is a file read as an input (by path,
    symlink or hard link). Library calls outside it may rewrite what they read."""
    token = _INPUTS.set({})
    try:
        yield
    finally:
        _INPUTS.reset(token)


def note_inputs(paths: list[str]) -> None:
    """Count ``paths`` (those that are regular files) as inputs before they are read, so an
    output naming one is refused when it is declared, before the work."""
    seen = _INPUTS.get()
    if seen is None:
        return
    for p in paths:
        try:
            st = os.stat(p)
        except (OSError, ValueError):
            continue
        if stat.S_ISREG(st.st_mode):
            seen.setdefault((st.st_dev, st.st_ino), p)


def _refuse_input(target: Target, what: str) -> None:
    seen = _INPUTS.get()
    if not seen or target.path is None:
        return
    try:
        st = os.stat(target.path)
    except OSError:
        return
    given = seen.get((st.st_dev, st.st_ino))
    if given is not None:
        raise InputError(f"the {what} is the input {given}: give another file (writing it "
                         "would replace the input)", where=target.given)


@dataclass(frozen=True)
class Target:
    """A validated output: ``kind`` is "stdout", "special" (device/FIFO, written in place) or
    "file" (a regular file or a new path: temp file + rename); ``path`` is the resolved one."""

    given: str
    path: Path | None
    kind: str


def _reason(err: OSError) -> str:
    """The system's words for an OSError (an OSError raised without an errno has none)."""
    return err.strerror or str(err) or type(err).__name__


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _os_stat(path: str, what: str, where: str) -> os.stat_result | None:
    """``os.stat`` of ``path`` as the OS resolves it; None if it does not exist."""
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        raise InputError(f"cannot use it as the {what}: a file on its path is not a directory",
                         where=where) from None
    except OSError as err:
        raise InputError(f"cannot use it as the {what} ({_reason(err)})", where=where) from None


def _check_name(given: str, what: str, *, directory: bool = False,
                parent_made: bool = False) -> None:
    """A path the OS would refuse or read as something else is refused as given, before any
    normalisation hides it (``out.json/`` names a directory; ``nosuchdir/../c.json`` does
    not exist for the OS although it normalises to ``c.json``)."""
    kind = "a directory name" if directory else "a file name"
    if not given:
        raise InputError(f"expected {kind} for the {what}, found an empty string", where=what)
    if "\0" in given:
        raise InputError(f"expected {kind} for the {what}, found a NUL character",
                         where=repr(given))
    tail = os.path.basename(given)
    if not directory and (tail in ("", ".", "..")):
        ending = "'/'" if not tail else repr(tail)
        raise InputError(f"expected a file name for the {what}, found a directory path (it "
                         f"ends in {ending})", where=given)
    if parent_made:  # a directory this run creates
        return
    parent = os.path.dirname(given.rstrip("/")) or ("/" if given.startswith("/") else ".")
    st = _os_stat(parent, what, given)
    if st is None:
        raise InputError(f"the {what}'s directory does not exist", where=parent)
    if not stat.S_ISDIR(st.st_mode):
        raise InputError(f"the {what}'s directory is not a directory", where=parent)


def _replaceable(real: Path, st: os.stat_result, given: str, what: str) -> None:
    """In a sticky directory (/tmp, a shared drop box) only a file's owner, the directory's
    owner or root may replace it: refused now, not after the other outputs were renamed."""
    try:
        dst = os.stat(real.parent)
    except OSError:
        return
    uid = os.geteuid()
    if dst.st_mode & stat.S_ISVTX and uid not in (0, st.st_uid, dst.st_uid):
        raise InputError(f"cannot replace the {what}: it belongs to another user (uid "
                         f"{st.st_uid}) in a sticky directory, where only its owner may "
                         "replace it", where=given)


def resolve_target(path: str | os.PathLike[str], *, what: str = "output") -> Target:
    """Validate an output path without touching it.

    Raises
    ------
    InputError
        A directory or a path that names one (``out.json/``), a missing or non-writable
        directory, another user's file in a sticky directory, a name too long for the file
        system.
    """
    given = os.fspath(path)
    if given == STDOUT:
        if sys.stdout is None:  # refused before the work, not after it
            raise InputError(f"cannot write the {what}: standard output is closed",
                             where="stdout")
        return Target(given, None, "stdout")
    _check_name(given, what)
    real = Path(os.path.realpath(given))  # follows every symlink, dangling ones too
    st = _os_stat(str(real), what, given)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(f"expected a file for the {what}, found a directory", where=given)
    if st is not None and not stat.S_ISREG(st.st_mode):
        if not os.access(real, os.W_OK):
            raise InputError(f"the {what} is not writable", where=given)
        return Target(given, real, "special")
    directory = real.parent
    if not directory.is_dir():
        raise InputError(f"the {what}'s directory does not exist", where=str(directory))
    if not os.access(directory, os.W_OK | os.X_OK):
        raise InputError(f"the {what}'s directory is not writable", where=str(directory))
    if st is not None:
        _replaceable(real, st, given, what)
    try:
        name_max = os.pathconf(directory, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    # the temporary and the kept old file are the target's name with a prefix and a suffix
    if len(os.fsencode(real.name)) + 16 > name_max:
        raise InputError(f"the file name is too long ({len(real.name)} characters; the file "
                         f"system allows {name_max - 16} for an fts output)", where=given)
    return Target(given, real, "file")


def _write_fd(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _open_special(target: Target) -> int:
    """The target written in place, opened now (before anything else is written)."""
    assert target.path is not None
    try:
        # O_NONBLOCK: a FIFO without a reader fails at once (ENXIO) instead of hanging
        fd = os.open(target.path, os.O_WRONLY | os.O_NONBLOCK)
    except OSError as err:
        reason = "a FIFO with no reader" if err.errno == errno.ENXIO else _reason(err)
        raise InputError(f"cannot write the output ({reason})", where=target.given) from None
    try:
        os.set_blocking(fd, True)
    except OSError:
        os.close(fd)
        raise
    return fd


def _write_special(target: Target, fd: int, data: bytes) -> None:
    try:
        _write_fd(fd, data)
    except OSError as err:
        raise InputError(f"cannot write the output ({_reason(err)})",
                         where=target.given) from None


def write_stdout(data: bytes) -> None:
    """Write ``data`` to standard output; a closed or broken one is an :class:`InputError`."""
    if sys.stdout is None:  # started with standard output closed (>&-)
        raise InputError("cannot write to standard output: it is closed", where="stdout")
    try:
        sys.stdout.flush()
        buffer = getattr(sys.stdout, "buffer", None)
        if buffer is not None:
            # an unbuffered stdout (PYTHONUNBUFFERED) is a raw FileIO whose write may take
            # only part of the data (a pipe's 64 KiB): write until all of it is taken
            view = memoryview(data)
            while view:
                n = buffer.write(view)
                if not n:  # a non-blocking stream that takes nothing
                    raise InputError("cannot write to standard output (it would block)",
                                     where="stdout")
                view = view[n:]
            buffer.flush()
        else:
            sys.stdout.write(data.decode("utf-8"))
            sys.stdout.flush()
    except OSError as err:
        if isinstance(err, BrokenPipeError):
            # the reader went away: point stdout at /dev/null so that the interpreter's
            # final flush does not print a second error
            try:
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null, sys.stdout.fileno())
                os.close(null)
            except (OSError, ValueError):
                pass
        raise InputError(f"cannot write to standard output ({_reason(err)})",
                         where="stdout") from None


def _temp_for(target: Target, data: bytes) -> str:
    assert target.path is not None
    fd, tmp = tempfile.mkstemp(prefix=f".{target.path.name}.", suffix=".tmp",
                               dir=target.path.parent)
    try:
        _write_fd(fd, data)
        os.fsync(fd)
        try:
            mode = stat.S_IMODE(os.stat(target.path).st_mode)
        except FileNotFoundError:
            mode = _umask_mode()
        os.fchmod(fd, mode)
    except BaseException:
        os.close(fd)
        os.unlink(tmp)
        raise
    os.close(fd)
    return tmp


def _keep_old(path: Path) -> str | None:
    """The old content of ``path`` under a hidden name beside it, to restore if the commit
    fails: a hard link (the same file, mode and owner), else a copy; None when the path does
    not exist (or neither can be made: then the file is renamed over last)."""
    if not path.exists():
        return None
    for _ in range(8):
        keep = path.parent / f".{path.name}.{secrets.token_hex(4)}.old"
        try:
            os.link(path, keep, follow_symlinks=False)
            return str(keep)
        except FileExistsError:
            continue
        except OSError:  # no hard links here (a file system, protected_hardlinks)
            break
    try:
        fd, keep_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".old",
                                         dir=path.parent)
    except OSError:
        return None
    try:
        with open(path, "rb") as src, os.fdopen(fd, "wb") as dst:
            shutil.copyfileobj(src, dst)
        shutil.copymode(path, keep_name)
    except OSError:
        os.unlink(keep_name)
        return None
    return keep_name


@contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done (the renames and their undoing are
    short and must not stop half-way)."""
    held = {signal.SIGINT, signal.SIGTERM}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    except (AttributeError, ValueError, OSError):  # not POSIX, or not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@dataclass
class _Renamed:
    target: Path
    old: str | None  # the kept old content, or None for a new file
    inode: tuple[int, int]  # the file the commit put there


class _Commit:
    """The steps of :meth:`OutputSet.commit` and what each did, to undo them."""

    def __init__(self) -> None:
        self.fds: dict[int, int] = {}  # item index -> open special target
        self.created: list[Path] = []
        self.temps: list[tuple[str, Target]] = []
        self.kept: dict[str, str | None] = {}  # target path -> kept old content
        self.renamed: list[_Renamed] = []

    def open_specials(self, produced: list[tuple[Target, bytes]]) -> None:
        for i, (target, _) in enumerate(produced):
            if target.kind == "special":
                self.fds[i] = _open_special(target)

    def make_dirs(self, dirs: list[Path]) -> None:
        for d in dirs:
            if not d.exists():
                try:
                    d.mkdir()
                except OSError as err:
                    raise InputError(f"cannot create the directory ({_reason(err)})",
                                     where=str(d)) from None
                self.created.append(d)

    def write_temps(self, produced: list[tuple[Target, bytes]]) -> None:
        for target, data in produced:
            if target.kind == "file":
                try:
                    self.temps.append((_temp_for(target, data), target))
                except OSError as err:
                    raise InputError(f"cannot write the output ({_reason(err)})",
                                     where=target.given) from None

    def rename(self) -> None:
        for _, target in self.temps:
            assert target.path is not None
            self.kept[str(target.path)] = _keep_old(target.path)
        # the files whose old content could not be kept go last: fewest steps after them
        order = sorted(self.temps, key=lambda tt: (
            tt[1].path is not None and tt[1].path.exists()
            and self.kept[str(tt[1].path)] is None))
        with _signals_held():
            for tmp, target in order:
                assert target.path is not None
                st = os.stat(tmp)
                try:
                    os.replace(tmp, target.path)
                except OSError as err:
                    raise InputError(f"cannot replace the output ({_reason(err)})",
                                     where=target.given) from None
                self.renamed.append(_Renamed(target.path, self.kept.pop(str(target.path)),
                                             (st.st_dev, st.st_ino)))

    def write_streams(self, produced: list[tuple[Target, bytes]]) -> None:
        for i, (target, data) in enumerate(produced):
            if target.kind == "special":
                _write_special(target, self.fds[i], data)
        for target, data in produced:
            if target.kind == "stdout":
                write_stdout(data)

    def undo(self) -> None:
        """Put every file back as it was (best effort: each step is tried)."""
        with _signals_held():
            for r in reversed(self.renamed):
                try:
                    if r.old is not None:
                        os.replace(r.old, r.target)
                    else:
                        st = os.stat(r.target)
                        if (st.st_dev, st.st_ino) == r.inode:  # still the one we put there
                            os.unlink(r.target)
                except OSError:
                    pass
            self.renamed.clear()
            for tmp, _ in self.temps:
                _unlink_quietly(tmp)
            for keep in self.kept.values():
                if keep is not None:
                    _unlink_quietly(keep)
            for d in reversed(self.created):
                try:
                    d.rmdir()
                except OSError:
                    pass
            self.close()

    def finish(self) -> None:
        for r in self.renamed:
            if r.old is not None:
                _unlink_quietly(r.old)
        self.close()
        for directory in {r.target.parent for r in self.renamed}:
            _fsync_dir(directory)

    def close(self) -> None:
        for fd in self.fds.values():
            try:
                os.close(fd)
            except OSError:
                pass
        self.fds.clear()


def _unlink_quietly(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@dataclass(frozen=True)
class _Dir:
    """A declared output directory and the names its files may take."""

    path: Path
    what: str
    names: frozenset[str]
    suffixes: frozenset[str]

    def holds(self, path: Path) -> bool:
        """Whether ``path`` is a name this directory's files may take."""
        return path.parent == self.path and (
            path.name in self.names or path.suffix.lower() in self.suffixes)


class OutputSet:
    """The outputs of one run, written together by :meth:`commit`."""

    def __init__(self) -> None:
        self._items: list[tuple[Target, Payload]] = []
        self._seen: dict[str, tuple[str, str]] = {}  # resolved path -> (what, as given)
        self._dirs: list[Path] = []  # the ones to create at commit
        self._declared_dirs: list[_Dir] = []

    def declare_dir(self, path: str | os.PathLike[str], *, what: str = "output directory",
                    names: tuple[str, ...] = (), suffixes: tuple[str, ...] = ()) -> Path:
        """A directory for several outputs, created at :meth:`commit` if it does not exist
        (and removed again if the commit fails). ``names`` and ``suffixes`` (".png") are the
        files it may receive: another output of the run with one of them is refused now,
        before the work (it would be overwritten by the directory's file)."""
        given = os.fspath(path)
        real = Path(os.path.realpath(given))
        _check_name(given, what, directory=True, parent_made=real.parent in self._dirs)
        st = _os_stat(str(real), what, given)
        if st is not None:
            if not stat.S_ISDIR(st.st_mode):
                raise InputError(f"expected a directory for the {what}, found a file",
                                 where=given)
            if not os.access(real, os.W_OK | os.X_OK):
                raise InputError(f"the {what} is not writable", where=given)
        elif real.parent not in self._dirs:
            if not real.parent.is_dir():
                raise InputError(f"the {what}'s parent directory does not exist", where=given)
            if not os.access(real.parent, os.W_OK | os.X_OK):
                raise InputError(f"the {what}'s parent directory is not writable",
                                 where=given)
        if st is None:
            self._dirs.append(real)
        if str(real) in self._seen:
            raise InputError(f"the {what} is also the {self._seen[str(real)][0]}: give another "
                             "directory", where=given)
        d = _Dir(real, what, frozenset(names), frozenset(s.lower() for s in suffixes))
        for key, (other, other_given) in self._seen.items():
            if key != STDOUT and d.holds(Path(key)):
                raise InputError(f"the {other} is a file the {what} receives: give a file "
                                 "outside it or another name", where=other_given)
        self._declared_dirs.append(d)
        return real

    def add_in(self, directory: Path, name: str, payload: Payload, *,
               what: str = "output") -> None:
        """A file ``name`` inside a directory from :meth:`declare_dir`."""
        path = directory / name
        declared = [d for d in self._declared_dirs if d.path == directory]
        # a name the directory did not reserve could not be checked against the other outputs
        assert all(d.holds(path) for d in declared if d.names or d.suffixes), path
        if str(path) in self._seen:
            raise InputError(f"the {self._seen[str(path)][0]} is also the {what} of the "
                             "directory: give another file", where=str(path))
        if directory in self._dirs:
            target = Target(str(path), path, "file")
        else:
            target = resolve_target(path, what=what)
        self._seen[str(target.path)] = (what, target.given)
        self._items.append((target, payload))

    def declare(self, path: str | os.PathLike[str], *, what: str = "output") -> Target:
        """Validate ``path`` now (before the work); :meth:`set` gives its content later."""
        target = resolve_target(path, what=what)
        _refuse_input(target, what)
        key = STDOUT if target.path is None else str(target.path)
        if key in self._seen:
            other = self._seen[key][0]
            if key == STDOUT:
                raise InputError(f"standard output is already the {other}: give a file for "
                                 f"the {what}", where=target.given)
            raise InputError(f"the {what} is also the {other}: give two different "
                             "files", where=target.given)
        if target.path is not None:
            for d in self._declared_dirs:
                if target.path == d.path or d.holds(target.path):
                    raise InputError(f"the {what} is a file the {d.what} receives: give a "
                                     "file outside it or another name", where=target.given)
        self._seen[key] = (what, target.given)
        return target

    def set(self, target: Target, payload: Payload) -> None:
        """The content of a declared target: text, bytes or a function producing them."""
        self._items.append((target, payload))

    def add(self, path: str | os.PathLike[str], payload: Payload, *,
            what: str = "output") -> None:
        """Declare and set in one step."""
        self.set(self.declare(path, what=what), payload)

    def commit(self) -> None:
        """Produce every payload, then write everything or nothing (see the module's
        docstring for the steps).

        Raises
        ------
        InputError
            An output cannot be written (its name and the system's reason); every file is
            then as it was before the commit.
        """
        for target, _ in self._items:  # inputs read after the outputs were declared
            _refuse_input(target, self._seen.get(str(target.path), ("output", ""))[0])
        produced: list[tuple[Target, bytes]] = []
        for target, payload in self._items:
            data = payload() if callable(payload) else payload
            produced.append((target, data.encode("utf-8") if isinstance(data, str) else data))
        watch = _COMMITTED.get()
        if watch is not None and watch.veto is not None:
            watch.veto()
        step = _Commit()
        try:
            step.open_specials(produced)
            step.make_dirs(self._dirs)
            step.write_temps(produced)
            step.rename()
            step.write_streams(produced)
        except BaseException:
            step.undo()
            raise
        with _signals_held():  # written: from here on the run's outputs are final
            step.finish()
            if watch is not None:
                watch.done = True
        self._items.clear()
        self._dirs.clear()


def write_atomic(path: str | os.PathLike[str], payload: Payload) -> None:
    """Write one output safely (see :class:`OutputSet`)."""
    out = OutputSet()
    out.add(path, payload)
    out.commit()


def check_input_file(path: str | os.PathLike[str], *, max_bytes: int = MAX_INPUT_BYTES
                     ) -> int:
    """Refuse anything but an existing regular file of at most ``max_bytes``; its size."""
    where = os.fspath(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError("file not found", where=where) from None
    except OSError as err:
        raise InputError(f"cannot read file ({_reason(err)})", where=where) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError("expected a file, found a directory", where=where)
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device or special file"
        raise InputError(f"expected a regular file, found {kind}", where=where)
    if st.st_size > max_bytes:
        raise InputError(f"the file is {st.st_size / 1024**2:.0f} MiB; at most "
                         f"{max_bytes / 1024**2:.0f} MiB are read", where=where)
    seen = _INPUTS.get()
    if seen is not None:
        seen.setdefault((st.st_dev, st.st_ino), where)
    return int(st.st_size)


def read_input_bytes(path: str | os.PathLike[str], *, max_bytes: int = MAX_INPUT_BYTES
                     ) -> bytes:
    """The content of a regular input file of bounded size (see :func:`check_input_file`)."""
    check_input_file(path, max_bytes=max_bytes)
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as err:
        raise InputError(f"cannot read file ({_reason(err)})", where=os.fspath(path)) from None
    if len(data) > max_bytes:
        raise InputError(f"the file grew beyond {max_bytes} bytes while read",
                         where=os.fspath(path))
    return data
