"""Shared CLI plumbing: the one error boundary, output conventions, rich console on stderr.

The boundary is the only place where library errors become text: the library names its
parameters as ``${name}`` and its subjects (``${plant}``, ``${data}`` ...) the same way, and
the boundary renders parameters as the command's flags and subjects as the files the user
gave (:func:`fts_tool.errors.render_names`).
"""

from __future__ import annotations

import functools
import inspect
import math
import os
import re
import signal
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, TypeVar

import typer
from typer.models import ArgumentInfo, OptionInfo

if TYPE_CHECKING:
    from pydantic import BaseModel
    from rich.console import Console

    from .._files import OutputSet, Target
    from ..progress import Progress

F = TypeVar("F", bound=Callable[..., Any])

_console: Console | None = None

EXIT_OK, EXIT_FAILED, EXIT_ERROR, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 130, 143

# whether the running command was given -o (:func:`declare_outputs`), set by :func:`boundary`
_OUTPUT_GIVEN: ContextVar[bool] = ContextVar("fts_output_given", default=True)


class Terminated(BaseException):
    """SIGTERM (what CI runners send on cancel), raised where the process is, so every
    ``finally`` and temporary-file cleanup runs."""


def console() -> Console:
    """Rich console on stderr; plain text without a TTY or with NO_COLOR (rich honours both).

    Made on the first call and shared by the whole process afterwards: summaries, warnings and
    progress bars all print through it, never on standard output (which is the artefact's).

    Returns
    -------
    rich.console.Console
        The process-wide console on standard error (whatever ``sys.stderr`` is when it writes,
        so :class:`SafeStream` inside :func:`boundary`), without syntax highlighting.
    """
    global _console
    if _console is None:
        from rich.console import Console

        _console = Console(stderr=True, highlight=False)
    return _console


class SafeStream:
    """Standard error for fts's own messages: when it is closed (``2>&-``) or its reader has
    gone (a dead pipe), what cannot be written is dropped, since there is nowhere left to say
    so, and the exit code stays the run's own (a CI gate must not read "failed" for "could
    not print the summary"). Everything else is the wrapped stream's."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream
        self._dead = stream is None

    def write(self, text: str) -> int:
        """Write and flush ``text``; nothing if the stream is gone."""
        if not self._dead:
            try:
                self._stream.write(text)
                self._stream.flush()
            except (OSError, ValueError) as err:
                self._gone(err)
        return len(text)

    def flush(self) -> None:
        """Flush the stream, if it is still there."""
        if not self._dead:
            try:
                self._stream.flush()
            except (OSError, ValueError) as err:
                self._gone(err)

    def isatty(self) -> bool:
        """Whether the stream is a terminal (never when it is gone)."""
        try:
            return not self._dead and bool(self._stream.isatty())
        except (OSError, ValueError, AttributeError):
            return False

    def _gone(self, err: BaseException) -> None:
        self._dead = True
        if isinstance(err, BrokenPipeError):
            # the reader went away: /dev/null takes the descriptor, so that the interpreter's
            # final flush of the buffered rest does not fail (and print) at exit
            try:
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null, self._stream.fileno())
                os.close(null)
            except (OSError, ValueError, AttributeError):
                pass

    def __getattr__(self, name: str) -> Any:
        if self._stream is None:
            raise AttributeError(name)
        return getattr(self._stream, name)


def error_line(message: str) -> None:
    """The one line of a failed run (dropped if standard error is gone).

    Written as ``fts: error: <message>`` through :class:`SafeStream`, so a closed standard error
    or a dead pipe does not change the exit code.

    Parameters
    ----------
    message : str
        The error text, without the ``fts: error:`` prefix; every run of whitespace (newlines
        included) becomes one space, so it stays one line.
    """
    stream = sys.stderr if isinstance(sys.stderr, SafeStream) else SafeStream(sys.stderr)
    stream.write(f"fts: error: {' '.join(message.split())}\n")


# command -> {library field: the flag that sets it}, for fields whose option has another
# name (the library names its fields in messages; the user typed the flag)
FIELD_FLAGS: dict[str, dict[str, str]] = {
    "verify_cmd": {"noise_rms": "--noise", "feed_m": "--feed", "spindle_hz": "--spindle-rpm"},
}


def _flag_names(fn: Callable[..., Any]) -> tuple[dict[str, str], list[str]]:
    """Python parameter name -> its long flag, and the names of the positional arguments."""
    flags: dict[str, str] = {}
    args: list[str] = []
    for name, p in inspect.signature(fn).parameters.items():
        d = p.default
        if isinstance(d, OptionInfo):
            decls = [x for x in (d.param_decls or ()) if x.startswith("--")]
            flags[name] = decls[0].split("/")[0] if decls else "--" + name.replace("_", "-")
        elif isinstance(d, ArgumentInfo):
            args.append(name)
    # library fields a command sets under another name (verify's --noise sets noise_rms)
    for field, flag in FIELD_FLAGS.get(fn.__name__, {}).items():
        flags.setdefault(field, flag)
    return flags, args


# the signal that stopped the running command, if one did: a library may catch the
# KeyboardInterrupt or Terminated raised inside it and raise its own error instead (pydantic
# turns one raised while it builds a validator into a SchemaError), which is still that signal
_STOPPED_BY: list[int] = []


def committed_run() -> bool:
    """Whether the running command has written its outputs
    (:func:`fts_tool._files.commits_watched`).

    Once it has, a signal no longer stops the command (its summary and exit code stay its own).

    Returns
    -------
    bool
        True once an :class:`~fts_tool._files.OutputSet` has committed inside the active
        ``commits_watched`` block (the one :func:`boundary` opens); False before that, and
        outside any command run.
    """
    from .._files import committed

    return committed()


def _stop(signum: int) -> bool:
    """Whether the signal stops the command: not once its outputs are written (the run is
    done, and its summary and exit code are still its own)."""
    if committed_run():
        return False
    _STOPPED_BY.append(signum)
    return True


def _on_sigterm(signum: int, frame: Any) -> None:
    if _stop(signal.SIGTERM):
        raise Terminated()


def _on_sigint(signum: int, frame: Any) -> None:
    if _stop(signal.SIGINT):
        raise KeyboardInterrupt


@contextmanager
def _signals() -> Iterator[None]:
    """While the command works, Ctrl-C raises KeyboardInterrupt and SIGTERM
    :class:`Terminated` where the process is, so that every cleanup runs (an ignored SIGINT,
    as under ``nohup``, stays ignored); the start-up handlers come back afterwards."""
    try:
        previous = {signal.SIGTERM: signal.signal(signal.SIGTERM, _on_sigterm)}
    except ValueError:  # not the main thread (e.g. an embedding test runner)
        yield
        return
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _on_sigint)
    hook = sys.unraisablehook
    sys.unraisablehook = functools.partial(_unraisable, hook)
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _unraisable(previous: Callable[[Any], Any], unraisable: Any) -> None:
    """KeyboardInterrupt or :class:`Terminated` raised where it cannot propagate (in code
    called from a C or Cython function that ignores exceptions, as scipy's Sobol
    initialisation does) would be printed and lost: it is raised again, silently, at the
    next Python function call (a one-shot trace function), and at the latest the outputs are
    not committed (:func:`_veto`). Anything else goes to the previous hook."""
    exc = unraisable.exc_value
    if isinstance(exc, KeyboardInterrupt | Terminated):
        if not committed_run():
            _STOPPED_BY.append(signal.SIGINT if isinstance(exc, KeyboardInterrupt)
                               else signal.SIGTERM)
            sys.settrace(_resurface)
        return
    previous(unraisable)


def _resurface(frame: Any, event: str, arg: Any) -> None:
    sys.settrace(None)
    _veto()


def _veto() -> None:
    """Raise the exception of a signal that stopped the command (before its commit)."""
    if _STOPPED_BY:
        raise Terminated() if _STOPPED_BY[0] == signal.SIGTERM else KeyboardInterrupt


def boundary(fn: F) -> F:
    """The single user-error boundary of a command.

    FtsError -> one line on stderr + its exit code (2, or 1 for an unacceptable result);
    MemoryError -> one line "out of memory", exit 2; any other exception -> one line
    "internal error ... (please report)", exit 2; Ctrl-C -> 130; SIGTERM -> 143 (a library
    error raised while a signal is pending counts as that signal). Python warnings are captured
    (:func:`_warnings_shown`): numerical noise is dropped, a warning that says something is
    printed after the summary as ``warning: ...``; with ``-q``/``--json`` or on an error, none
    reaches stderr. ``${name}`` tokens in an error are rendered as the command's flags, and its
    input files (the positional arguments) as the paths the user gave.

    Parameters
    ----------
    fn : callable
        The typer command function. Its ``typer.Option`` defaults give the flag of each
        parameter (see :func:`flag_names`), its ``typer.Argument`` parameters are the input
        files (guarded against being overwritten by an output); read once, at decoration.

    Returns
    -------
    callable
        ``fn`` wrapped (name, docstring and signature kept by :func:`functools.wraps`, so typer
        sees the same command). The wrapper returns what ``fn`` returns; every failure ends in
        ``typer.Exit`` with the code above. While it runs, ``sys.stderr`` is a
        :class:`SafeStream` and the signal handlers are the command's.
    """
    flags, arguments = _flag_names(fn)

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        names = dict(flags)
        given: list[str] = []  # the positional arguments are the command's input files
        for a in arguments:
            v = kwargs.get(a)
            if v is not None:  # a variadic argument (several plants) names them all
                names[a] = ", ".join(map(str, v)) if isinstance(v, list | tuple) else str(v)
                given += [str(x) for x in v] if isinstance(v, list | tuple) else [str(v)]
        stderr = sys.stderr
        sys.stderr = SafeStream(stderr)
        token = _OUTPUT_GIVEN.set(kwargs.get("output") is not None)
        try:
            return _guarded(fn, args, kwargs, names, given)
        finally:
            _OUTPUT_GIVEN.reset(token)
            sys.stderr = stderr

    return wrapper  # type: ignore[return-value]


def _guarded(fn: Callable[..., Any], args: Any, kwargs: dict[str, Any], names: dict[str, str],
             given: list[str]) -> Any:
    """The body of :func:`boundary`'s wrapper."""
    from .._files import commits_watched, inputs_guarded, note_inputs

    caught: list[warnings.WarningMessage] = []
    _STOPPED_BY.clear()
    try:
        with commits_watched(veto=_veto), _signals(), inputs_guarded(), \
                warnings.catch_warnings(record=True) as caught:
            note_inputs(given)
            warnings.simplefilter("default")
            rv = fn(*args, **kwargs)
    except typer.Exit as done:
        if done.exit_code == EXIT_FAILED:  # the run finished: its warnings still count
            _warnings_shown(caught, kwargs)
        raise
    except KeyboardInterrupt:
        error_line("interrupted")
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except Terminated:
        error_line("terminated")
        raise typer.Exit(EXIT_TERMINATED) from None
    except Exception as err:
        if _STOPPED_BY:  # the signal, whatever a library made of it
            term = _STOPPED_BY[0] == signal.SIGTERM
            error_line("terminated" if term else "interrupted")
            raise typer.Exit(EXIT_TERMINATED if term else EXIT_INTERRUPTED) from None
        _failed(err, names)
    _warnings_shown(caught, kwargs)
    return rv


def _failed(err: Exception, names: dict[str, str]) -> NoReturn:
    """The one line and the exit code of a command that raised ``err``."""
    from ..errors import FtsError

    if isinstance(err, FtsError):
        error_line(err.render(names))
        raise typer.Exit(err.exit_code) from None
    if isinstance(err, MemoryError):
        error_line("out of memory: the input or an option asks for more than this machine has")
        raise typer.Exit(EXIT_ERROR) from None
    text = str(err).splitlines()[0] if str(err) else ""  # an fts bug: one line, never exit 1
    error_line(f"internal error: {type(err).__name__}: {text[:300]} (please report)")
    raise typer.Exit(EXIT_ERROR) from None


def _warnings_shown(caught: list[warnings.WarningMessage], kwargs: dict[str, Any]) -> None:
    if not show(bool(kwargs.get("quiet")), bool(kwargs.get("json_out"))):
        return
    from ..notices import warning_texts

    for text in warning_texts(caught):
        console().print(f"warning: {text}", markup=False)


@contextmanager
def progress_bar(quiet: bool, json_out: bool = False) -> Iterator[Progress | None]:
    """The renderer of the library's ``progress(stage, done, total)`` callbacks.

    See :mod:`fts_tool.progress`: a rich bar per stage on stderr with elapsed time and ETA,
    removed when the command ends. ``None`` (nothing drawn) with ``-q``, ``--json`` or when
    stderr is not a terminal.

    Parameters
    ----------
    quiet : bool
        The command's ``-q``: no bar.
    json_out : bool, default False
        The command's ``--json``: no bar.

    Yields
    ------
    callable or None
        ``update(stage, done, total)``, a :data:`fts_tool.progress.Progress` to pass to the
        library: stages sharing the text before their first ``:`` share one bar (its
        description becomes the latest stage text), ``done`` of ``total`` steps (a total below
        1 counts as 1). None when nothing is drawn.
    """
    if not show(quiet, json_out) or not sys.stderr.isatty():
        yield None
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.progress import Progress as Bar

    bar = Bar(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
              TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
              console=console(), transient=True)
    tasks: dict[str, Any] = {}

    def update(stage: str, done: int, total: int) -> None:
        key = stage.split(":", 1)[0]
        if key not in tasks:
            tasks[key] = bar.add_task(stage, total=max(total, 1))
        bar.update(tasks[key], completed=done, total=max(total, 1), description=stage)

    with bar:
        yield update


def artefact_json(model: BaseModel) -> str:
    """The artefact's JSON text.

    Parameters
    ----------
    model : pydantic.BaseModel
        An artefact model (``Plant``, ``Controller``, ``Report``, ``Mechanism``).

    Returns
    -------
    str
        Indented JSON ending in a newline, schema tag first
        (:func:`fts_tool.artefacts.dumps_artefact`).
    """
    from ..artefacts import dumps_artefact

    return dumps_artefact(model)


def declare_outputs(outs: OutputSet, output: Path | str, *, json_out: bool
                    ) -> tuple[Target, Target | None]:
    """The artefact's target and, with ``--json``, standard output (validated now).

    With ``--json`` and no ``-o`` the artefact goes to standard output only: the default file
    name is not written (it would silently replace a file the user did not name).

    Parameters
    ----------
    outs : OutputSet
        The run's outputs (:class:`fts_tool._files.OutputSet`): both targets are declared in
        it, so they are checked before the work and written together at its commit.
    output : pathlib.Path or str
        The artefact file: the ``-o`` value, or the command's default file name when ``-o`` was
        not given; ``"-"`` is standard output. Whether ``-o`` was given is what
        :func:`boundary` recorded (outside it, it counts as given).
    json_out : bool
        The command's ``--json``.

    Returns
    -------
    artefact : Target
        Where the artefact is written: standard output with ``--json`` and no ``-o``.
    json : Target or None
        Standard output for the JSON copy with ``--json`` and an artefact file; None without
        ``--json`` or when the artefact itself already goes to standard output.

    Raises
    ------
    InputError
        From :meth:`~fts_tool._files.OutputSet.declare`: a target that cannot be written, is
        an input of the run, or is already another output.
    """
    if json_out and not _OUTPUT_GIVEN.get():
        return outs.declare("-", what="artefact (JSON on stdout)"), None
    t = outs.declare(output, what="artefact")
    return t, (outs.declare("-", what="JSON on stdout") if json_out and str(output) != "-"
               else None)


def fmt(value: float | None, spec: str = ".4g", unit: str = "") -> str:
    """Human formatting; ``None`` margins are infinite.

    Parameters
    ----------
    value : float or None
        The number to show; None is a margin that is infinite (no crossover to measure it at).
    spec : str, default ".4g"
        Format specification for ``value`` (as in ``format(value, spec)``).
    unit : str, default ""
        Unit appended after a space; nothing when empty.

    Returns
    -------
    str
        ``value`` formatted by ``spec``, then the unit (``"0.1235 Hz"``); ``"inf"`` (without
        the unit) for None.
    """
    if value is None:
        return "inf"
    return f"{value:{spec}}{(' ' + unit) if unit else ''}"


def fmt_sig(value: float | None, digits: int = 5) -> str:
    """``digits`` significant digits in fixed point.

    A crossover of 0.02919 Hz is not "0.0", one of 1730.4 Hz not "1.73e+03"; exponent notation
    only outside [1e-3, 1e7).

    Parameters
    ----------
    value : float or None
        The number to show (any real, converted with ``float``); None means infinite.
    digits : int, default 5
        Number of significant digits.

    Returns
    -------
    str
        ``value`` in fixed point with ``digits`` significant digits when 1e-3 <= |value| < 1e7,
        in ``g`` format with ``digits`` significant digits otherwise; ``"0"``, ``"inf"``,
        ``"nan"`` (signed as the value is) for zero and non-finite values, ``"inf"`` for None.
    """
    if value is None:
        return "inf"
    v = float(value)
    if v == 0 or not math.isfinite(v):
        return f"{v:g}"
    if not 1e-3 <= abs(v) < 1e7:
        return f"{v:.{digits}g}"
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(v))))
    return f"{v:.{decimals}f}"


def fmt_duration(seconds: float | None) -> tuple[str, str]:
    """A duration as (value, unit) in µs, ms or s, whichever reads best.

    Parameters
    ----------
    seconds : float or None
        The duration in seconds (a delay margin, for instance); None means infinite.

    Returns
    -------
    value : str
        The duration in the unit, four significant digits (:func:`fmt_sig`); ``"inf"`` for
        None.
    unit : str
        ``"µs"`` below 1 ms, ``"ms"`` below 1 s, ``"s"`` otherwise and for None (by absolute
        value, so a negative duration is scaled the same way).
    """
    if seconds is None:
        return "inf", "s"
    if abs(seconds) < 1e-3:
        return fmt_sig(seconds * 1e6, 4), "µs"
    if abs(seconds) < 1.0:
        return fmt_sig(seconds * 1e3, 4), "ms"
    return fmt_sig(seconds, 4), "s"


def given(ctx: typer.Context, name: str) -> bool:
    """Whether the option of parameter ``name`` was given on the command line (not its default).

    Parameters
    ----------
    ctx : typer.Context
        The running command's context.
    name : str
        The Python parameter name of the option (``frequency_hz``), not its flag.

    Returns
    -------
    bool
        True when the value came from the command line or an environment variable; False when
        it is the default (or a default map's), or when the command has no such parameter.
    """
    src = ctx.get_parameter_source(name)
    return src is not None and src.name in ("COMMANDLINE", "ENVIRONMENT")


def no_effect(name: str, why: str) -> Exception:
    """The error for an option the run would ignore: never a silent no-op.

    Parameters
    ----------
    name : str
        The Python parameter name of the option; the error names it as ``${name}``, which
        :func:`boundary` renders as the command's flag.
    why : str
        When the option does nothing, completing "has no effect ..." (``"without
        --monte-carlo (it distributes the samples)"``).

    Returns
    -------
    Exception
        An :class:`fts_tool.errors.InputError` (exit code 2) for the caller to raise; it is
        not raised here.
    """
    from ..errors import InputError

    return InputError(f"has no effect {why}", where="${" + name + "}")


def refuse_unused(ctx: typer.Context, unused: dict[str, str]) -> None:
    """:func:`no_effect` for the first option given of ``unused``.

    Parameters
    ----------
    ctx : typer.Context
        The running command's context (what was given is decided by :func:`given`).
    unused : dict of str to str
        Parameter name -> why it has no effect in this run, checked in order; options left at
        their default are fine.

    Raises
    ------
    InputError
        For the first option of ``unused`` that was given on the command line or by an
        environment variable.
    """
    for name, why in unused.items():
        if given(ctx, name):
            raise no_effect(name, why)


FIGURE_FORMATS = ("png", "svg", "pdf")


def declare_figure(outs: OutputSet, path: Path | str, *, what: str = "plot") -> Target:
    """A figure output, its format from the suffix (none: PNG), checked before the work.

    Parameters
    ----------
    outs : OutputSet
        The run's outputs (:class:`fts_tool._files.OutputSet`); the figure is declared in it
        and written at its commit.
    path : pathlib.Path or str
        The figure file as the user gave it: ``.png``, ``.svg`` or ``.pdf`` (any case), or no
        suffix for PNG.
    what : str, default "plot"
        What the file is, in error messages (``"convergence figure"``).

    Returns
    -------
    Target
        The validated target; :func:`figure_format` gives its format.

    Raises
    ------
    InputError
        The suffix is another one; or (from :meth:`~fts_tool._files.OutputSet.declare`) the
        path cannot be written, is an input of the run, or is already another output.
    """
    from ..errors import InputError

    fmt_ = Path(path).suffix.lstrip(".").lower()
    if fmt_ and fmt_ not in FIGURE_FORMATS:
        raise InputError(f"expected a .png, .svg or .pdf file for the {what}, found "
                         f"'.{fmt_}'", where=str(path))
    return outs.declare(path, what=what)


ChannelOpt = typer.Option([], "--channel", metavar="OUT,IN", help="Channel of a multi-channel "
                         "plant (fts identify of multi-input data): output and input names "
                         "(y2,u1) or 1-based numbers (2,1); once, or once per plant.")


def pick_channels(plants: list[Any], channel: list[str], labels: list[str]
                  ) -> tuple[list[Any], list[str]]:
    """The single-channel plants ``channel`` names (:meth:`fts_tool.artefacts.Plant.channel`).

    One spec for every plant, or one per plant; the plants as given without one. With them
    their labels, each a channel's as ``file (y2,u1)`` (what tune records and verify names).

    Parameters
    ----------
    plants : list of Plant
        The loaded plants, in the order given.
    channel : list of str
        The ``--channel`` values, each ``OUT,IN`` by names (``y2,u1``) or 1-based numbers
        (``2,1``); empty to keep the plants as they are.
    labels : list of str
        One label per plant (the file it was read from), in the same order.

    Returns
    -------
    plants : list of Plant
        The chosen channel of each plant; ``plants`` itself when ``channel`` is empty.
    labels : list of str
        Each label followed by its channel by name, ``file (y2,u1)``; ``labels`` itself when
        ``channel`` is empty.

    Raises
    ------
    InputError
        ``channel`` holds neither one spec nor one per plant; or (from ``Plant.channel``) a
        plant has a single channel, or none that the spec names.
    """
    from ..errors import InputError

    if not channel:
        return plants, labels
    if len(channel) not in (1, len(plants)):
        raise InputError(f"expected one channel, or one per plant ({len(plants)}), found "
                         f"{len(channel)}", where="${channel}")
    specs = channel * len(plants) if len(channel) == 1 else channel
    picked = [p.channel(s) for p, s in zip(plants, specs, strict=True)]
    return picked, [f"{label} ({_channel_name(p, s)})"
                    for p, s, label in zip(plants, specs, labels, strict=True)]


def _channel_name(plant: Any, spec: str) -> str:
    """``OUT,IN`` by name for a spec :meth:`Plant.channel` accepted (names or numbers)."""
    parts = [x.strip() for x in spec.split(",")]
    out = []
    for part, names in zip(parts, (tuple(dict.fromkeys(c.output for c in plant.channels)),
                                   tuple(dict.fromkeys(c.input for c in plant.channels))),
                           strict=True):
        out.append(part if part in names else names[int(part) - 1])
    return ",".join(out)


def figure_format(target: Target) -> str:
    """The format of a figure declared by :func:`declare_figure`.

    Parameters
    ----------
    target : Target
        The figure's target, as :func:`declare_figure` returned it.

    Returns
    -------
    str
        ``"png"``, ``"svg"`` or ``"pdf"``: the lower-case suffix of the path as given, ``"png"``
        when it has none.
    """
    return Path(target.given).suffix.lstrip(".").lower() or "png"


def flag_names(command: Callable[..., Any]) -> dict[str, str]:
    """``command``'s parameter names and their long flags.

    How a library that stores texts naming its parameters (``${name}``) names them for this
    command's user.

    Parameters
    ----------
    command : callable
        The typer command function (bare or wrapped by :func:`boundary`).

    Returns
    -------
    dict of str to str
        Each option's parameter name -> its first long flag (``"--spindle-rpm"``; without a
        declared long flag, ``--`` and the name with hyphens for underscores), and the library
        fields the command sets under another flag (:data:`FIELD_FLAGS`). Positional arguments
        are not in it. A new dict, for the caller to keep.
    """
    return dict(_flag_names(command)[0])


def with_flags(text: str, command: Callable[..., Any]) -> str:
    """A library message for the terminal: its ``${name}`` tokens as ``command``'s flags, on one
    line.

    Parameters
    ----------
    text : str
        A message (a note or warning) from the library, which names parameters as ``${name}``.
    command : callable
        The typer command whose flags the names become (:func:`flag_names`).

    Returns
    -------
    str
        ``text`` with each token that is a parameter of ``command`` replaced by its flag and
        any other token by its bare name (:func:`fts_tool.errors.render_names`), every run of
        whitespace collapsed to one space.
    """
    from ..errors import render_names

    return " ".join(render_names(text, _flag_names(command)[0]).split())


def parse_workers(text: str) -> int | str:
    """``--workers`` of optimize and verify: a number of processes, or a Dask scheduler address.

    The value is checked by the library (:func:`fts_tool._pool.check_workers`, which names the
    option), not here.

    Parameters
    ----------
    text : str
        The option's text, as typed.

    Returns
    -------
    int or str
        The number when the stripped text is an optionally signed decimal integer, otherwise
        the stripped text itself (a scheduler address such as ``tcp://host:8786``).
    """
    t = text.strip()
    return int(t) if re.fullmatch(r"[+-]?[0-9]+", t) else t


def show(quiet: bool, json_out: bool) -> bool:
    """Whether the summary is printed (not with -q or --json).

    Parameters
    ----------
    quiet : bool
        The command's ``-q``.
    json_out : bool
        The command's ``--json`` (standard output carries the JSON instead).

    Returns
    -------
    bool
        True when neither is set; it also decides progress bars and shown warnings.
    """
    return not (quiet or json_out)


OutputOpt = typer.Option(None, "-o", "--output", help="Artefact file to write ('-' for "
                         "standard output).")
JsonOpt = typer.Option(False, "--json", help="Print the artefact as JSON on stdout "
                       "instead of the summary.")
QuietOpt = typer.Option(False, "-q", "--quiet", help="No summary or progress on stderr.")
