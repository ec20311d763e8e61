"""The process entry point of the command line (the ``fts`` console script and
``python -m fts_tool``), kept apart from :mod:`fts_tool.cli` so that it runs before the heavy
imports do.

Before anything else it

- puts ``/dev/null`` on standard input, output or error if the process was started with one
  of them closed (``2>&-``): the next file opened would otherwise take that descriptor, and a
  library writing to "standard error" would write into an fts output. Python has already seen
  them closed (``sys.stderr is None``), so fts still reports a closed standard output as one;
- runs the linear algebra on one thread (``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``,
  ``MKL_NUM_THREADS`` default to 1; a value in the environment is kept). fts's matrices are
  small (a few hundred rows): a second BLAS thread gains nothing on an idle machine (the demo
  20.3 s on one, 19.9 s on two) and, on a busy one, its threads spin against the other
  work: ``fts identify`` of a 3840-line FRF took 38-59 s at load average 5 on two cores,
  4.1 s on one thread. optimize's worker processes inherit it;
- makes Ctrl-C and SIGTERM during the start-up (the imports, the parsing of the command line)
  one line and the documented exit code (130, 143), not a traceback or a silent death.
  Nothing has been written then, so the process just ends; the command's error boundary
  takes the signals over while it works, where they unwind and clean up.
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["main", "one_blas_thread", "startup_signal_handlers"]

_EXIT = {signal.SIGINT: (130, b"fts: error: interrupted\n"),
         signal.SIGTERM: (143, b"fts: error: terminated\n")}


def _startup_signal(signum: int, frame: object) -> None:
    code, line = _EXIT[signal.Signals(signum)]
    try:
        os.write(2, line)
    except OSError:
        pass
    os._exit(code)


def startup_signal_handlers() -> None:
    """Install the start-up handlers of SIGINT and SIGTERM (see the module docstring)."""
    for sig in _EXIT:
        signal.signal(sig, _startup_signal)


def _occupy_closed_standard_descriptors() -> None:
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            try:
                null = os.open(os.devnull, os.O_RDWR)
            except OSError:
                return
            if null != fd:  # the lowest free descriptor is the closed one
                os.dup2(null, fd)
                os.close(null)


BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread() -> None:
    """Default the BLAS and OpenMP thread counts to 1, before numpy is imported (see the
    module docstring); a count the environment sets is kept."""
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


def main() -> None:
    """Run the command line (console-script entry point)."""
    one_blas_thread()
    startup_signal_handlers()
    _occupy_closed_standard_descriptors()
    from .cli import main as cli_main

    try:
        cli_main()
    except SystemExit as done:
        if done.code in (130, 143):
            # interrupted or terminated: everything is cleaned up, the line printed. Python
            # would end the process by SIGINT instead of exit 130 if a KeyboardInterrupt
            # ever crossed code run by PyRun_* (a C extension's), even one caught later
            for stream in (sys.stdout, sys.stderr):
                try:
                    if stream is not None:
                        stream.flush()
                except (OSError, ValueError):
                    pass
            os._exit(int(done.code))
        raise
    finally:
        # the run is over (its outputs written or not): a signal now could only kill the
        # interpreter's finalisation, which puts back the default handlers (not an ignored
        # one), without a word and with the signal's status for the run's own exit code
        for sig in _EXIT:
            signal.signal(sig, signal.SIG_IGN)
