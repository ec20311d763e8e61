"""Measurement readers. Every error names the file and, where it applies, the column.

Time series come from CSV (a header row of column names), ``.npz`` or MATLAB ``.mat``; a
measured FRF from a CSV with a ``freq_hz`` column. Units are applied here, once: from the
options when given, else from the column names (``y_um``, ``y [um]``, ``t_ms``), else V for
the input, m for the output, N for a force and s for time.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._files import check_input_file
from ..errors import InputError
from ..units import si_unit, to_si
from .columns import ColumnRef, find_column, resolve_unit
from .csvfile import read_columns, read_header
from .frf_formats import (
    FrfMatrix,
    frf_from_arrays,
    frf_from_columns,
    frf_layout,
    is_frf_header,
    read_uff58,
)
from .multi import MultiSeries, numbered, signal_columns

__all__ = ["TimeSeries", "FrfTable", "FrfMatrix", "MultiSeries", "read_timeseries",
           "read_series", "read_frf_csv",
           "read_frf_arrays", "read_uff", "read_measurement", "read_toml", "csv_text",
           "MAX_ARRAY_BYTES"]

MAX_ARRAY_BYTES = 2 * 1024**3  # decompressed size bound of .npz / .mat contents
MAX_TOML_BYTES = 16 * 1024**2


def read_toml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A TOML file as a dict; a missing, special, oversized or malformed file is an InputError
    naming it.

    Parameters
    ----------
    path : str or os.PathLike
        A regular UTF-8 TOML file.

    Returns
    -------
    dict
        The parsed tables (``tomllib``'s types: str, int, float, bool, datetime, list, dict).

    Raises
    ------
    InputError
        The file is missing, not a regular file, too large, unreadable, not UTF-8, not TOML, or
        nested too deeply.
    """
    import tomllib

    where = str(path)
    check_input_file(path, max_bytes=MAX_TOML_BYTES)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as err:
        raise InputError(f"cannot read file ({err.strerror})", where=where) from None
    except UnicodeDecodeError as err:
        raise InputError(f"expected UTF-8 text, found a byte 0x{err.object[err.start]:02x} at "
                         f"offset {err.start}", where=where) from None
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"invalid TOML ({err})", where=where) from None
    except RecursionError:
        raise InputError("invalid TOML (nested too deeply)", where=where) from None


@dataclass(frozen=True)
class TimeSeries:
    """Sampled input/output record in SI units (``input_unit``/``output_unit`` name them).

    Attributes
    ----------
    fs : float
        Sample rate, Hz.
    u : (n,) ndarray of float
        The input (the plant's command), in ``input_unit``.
    y : (n,) ndarray of float
        The measured output, in ``output_unit``.
    force : (n,) ndarray of float or None
        A collocated force signal (IFF), N.
    input_unit, output_unit : str
        The SI units of ``u`` and ``y`` (e.g. ``"V"``, ``"m"``).
    notes : tuple of str
        What the reader assumed (units taken by default, columns chosen).
    """

    fs: float
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    force: NDArray[np.float64] | None = None
    input_unit: str = "V"
    output_unit: str = "m"
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        # built in Python as well as by the readers: the same one-line errors as a file's
        # (a 2-D input had made identify allocate 18.6 GiB; unequal lengths an IndexError)
        if isinstance(self.fs, bool) or not isinstance(self.fs, int | float | np.number) \
                or not math.isfinite(float(self.fs)) or not float(self.fs) > 0:
            raise InputError(f"expected a sample rate above 0 Hz, found {self.fs!r}",
                             where="TimeSeries.fs")
        n = None
        for name in ("u", "y", "force"):
            a = getattr(self, name)
            if a is None:
                continue
            try:
                arr = np.asarray(a, dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"expected an array of numbers, found {type(a).__name__}",
                                 where=f"TimeSeries.{name}") from None
            if arr.ndim != 1:
                raise InputError(f"expected a 1-D array (one signal; several inputs or "
                                 f"outputs are a MultiSeries), found shape {arr.shape}",
                                 where=f"TimeSeries.{name}")
            if arr.size < 2:
                raise InputError(f"expected at least 2 samples, found {arr.size}",
                                 where=f"TimeSeries.{name}")
            bad = ~np.isfinite(arr)
            if np.any(bad):
                i = int(np.flatnonzero(bad)[0])
                raise InputError(f"expected finite numbers, found {arr[i]} at sample {i}",
                                 where=f"TimeSeries.{name}")
            if n is not None and arr.size != n:
                raise InputError(f"expected {n} samples like 'u', found {arr.size}",
                                 where=f"TimeSeries.{name}")
            n = arr.size
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "fs", float(self.fs))


@dataclass(frozen=True)
class FrfTable:
    """A measured FRF (output per input, SI units) on increasing frequencies (Hz), with the
    optional coherence and standard deviation (``sigma``, same units as H) per line.

    Attributes
    ----------
    freq_hz : (n,) ndarray of float
        Increasing, positive frequencies, Hz.
    h : (n,) ndarray of complex
        The response, ``output_unit`` per ``input_unit``.
    coherence : (n,) ndarray of float or None
        Coherence per line, in [0, 1].
    input_unit, output_unit : str
        The SI units of the input and the output (H is output per input).
    sigma : (n,) ndarray of float or None
        Standard deviation of H per line, in H's units.
    notes : tuple of str
        What the reader assumed (units, columns, instrument preamble).
    """

    freq_hz: NDArray[np.float64]
    h: NDArray[np.complex128]
    coherence: NDArray[np.float64] | None = None
    input_unit: str = "V"
    output_unit: str = "m"
    sigma: NDArray[np.float64] | None = None
    notes: tuple[str, ...] = field(default=())


def _finite(a: NDArray[np.float64], name: str, where: str) -> NDArray[np.float64]:
    bad = ~np.isfinite(a)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"column {name!r}: expected finite numbers, found {a[i]} at row "
                         f"{i + 1}", where=where)
    return a


MAX_VALUE = 1e150  # SI values beyond 1e+-150 are no measurement: their squares leave the range
MAX_FREQ_HZ = 1e9


def _in_range(a: NDArray[Any], name: str, where: str) -> NDArray[Any]:
    """``a`` (SI) with magnitudes at most 1e150 and, unless all zero, some of at least 1e-150:
    beyond, the squares of an FRF estimate or a fit overflow or vanish."""
    big = float(np.nanmax(np.abs(a))) if np.any(np.isfinite(a)) else 0.0
    if big > MAX_VALUE:
        raise InputError(f"{name}: expected magnitudes of at most {MAX_VALUE:g} (SI), found "
                         f"{big:.3g}", where=where, hint="check the column's unit")
    if 0 < big < 1 / MAX_VALUE:
        raise InputError(f"{name}: expected magnitudes of at least {1 / MAX_VALUE:g} (SI), "
                         f"found at most {big:.3g}", where=where, hint="check the column's unit")
    return a


def _fs_from_time(t: NDArray[np.float64], where: str, col: str) -> float:
    if t.size < 2:
        raise InputError("expected at least 2 samples", where=where)
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise InputError(f"column {col!r}: expected increasing time, found {t[i + 1]} after "
                         f"{t[i]} (row {i + 2})", where=where)
    mean = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(dt - mean)) > 1e-3 * mean + 1e-12:
        raise InputError(f"column {col!r}: expected uniform sampling, found steps from "
                         f"{dt.min():.6g} to {dt.max():.6g} s", where=where,
                         hint="resample, or give the sample rate (${fs}) for sample-index data")
    return 1.0 / mean


def _check_fs(fs: float, where: str) -> float:
    if not (isinstance(fs, int | float) and math.isfinite(fs) and 0 < fs <= 1e9):
        raise InputError(f"expected a sample rate in (0, 1e9] Hz, found {fs}", where=where)
    return float(fs)


def _npz_arrays(path: str | os.PathLike[str], where: str) -> dict[str, NDArray[Any]]:
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            total = sum(i.file_size for i in z.infolist())
        if total > MAX_ARRAY_BYTES:
            raise InputError(f"the archive expands to {total / 1024**2:.0f} MiB; at most "
                             f"{MAX_ARRAY_BYTES / 1024**2:.0f} MiB are read", where=where)
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except InputError:
        raise
    except Exception as err:  # corrupt archives raise many types
        raise InputError(f"cannot read .npz file ({err.__class__.__name__}: {err})",
                         where=where) from None


def _mat_arrays(path: str | os.PathLike[str], where: str) -> dict[str, NDArray[Any]]:
    from scipy.io import loadmat, whosmat

    try:
        info = whosmat(path)
        total = sum(8 * math.prod(shape) for _, shape, _ in info)
        if total > MAX_ARRAY_BYTES:
            raise InputError(f"the file holds {total / 1024**2:.0f} MiB of arrays; at most "
                             f"{MAX_ARRAY_BYTES / 1024**2:.0f} MiB are read", where=where)
        m = loadmat(path)
    except InputError:
        raise
    except Exception as err:
        raise InputError(f"cannot read .mat file ({err.__class__.__name__}: {err})",
                         where=where) from None
    return {k: v for k, v in m.items() if not k.startswith("__")}


def _numeric(a: NDArray[Any], name: str, where: str) -> NDArray[np.float64]:
    """A real numeric array (refusing strings, objects, cells, structs and complex data)."""
    arr = np.asarray(a)
    if arr.dtype.kind == "c":
        raise InputError(f"array {name!r}: expected real numbers, found complex values "
                         "(give an FRF as freq_hz,re,im columns instead)", where=where)
    if arr.dtype.kind not in "iuf" or arr.dtype.kind == "b":
        raise InputError(f"array {name!r}: expected real numbers, found {arr.dtype.kind!r} "
                         f"data ({arr.dtype})", where=where)
    return np.asarray(arr, dtype=float).ravel()


_TIME_HINT = "give the sample rate with ${fs}, or name the time column with ${time_col}"
_COLUMNS_HINT = "name the input and output with ${input_col} and ${output_col}"


class _Source:
    """Named columns of a CSV file or the arrays of an .npz/.mat file."""

    def __init__(self, path: str | os.PathLike[str]):
        self.where = os.fspath(path)
        self.suffix = Path(path).suffix.lower()
        check_input_file(path)
        self.arrays: dict[str, NDArray[Any]] | None = None
        if self.suffix == ".npz":
            self.arrays = _npz_arrays(path, self.where)
        elif self.suffix == ".mat":
            self.arrays = _mat_arrays(path, self.where)
        else:
            self.header = read_header(path)
        self.path = path
        self.names = sorted(self.arrays) if self.arrays is not None else self.header.names

    def find(self, wanted: str, hint: str | None = None) -> ColumnRef:
        what = "array" if self.arrays is not None else "column"
        try:
            return find_column(self.names, wanted, self.where, what=what)
        except InputError as err:
            if hint is None or err.hint is not None:
                raise
            raise InputError(err.message, where=err.where, hint=hint) from None

    def load(self, refs: list[ColumnRef]) -> list[NDArray[np.float64]]:
        if self.arrays is not None:
            return [_numeric(self.arrays[r.name], r.name, self.where) for r in refs]
        return read_columns(self.path, self.header, [r.index for r in refs])

    def preamble_notes(self) -> tuple[str, ...]:
        """The metadata lines above a CSV header, as notes (at most 5, each cut at 120
        characters)."""
        pre = getattr(self, "header", None)
        lines = pre.preamble if pre is not None else ()
        return tuple(f"file header line: {x[:120]}" for x in lines[:5])

    def stored_fs(self) -> float | None:
        """A sample rate stored as the scalar array ``fs`` of an .npz/.mat file."""
        if self.arrays is None or "fs" not in self.arrays:
            return None
        a = _numeric(self.arrays["fs"], "fs", self.where)
        if a.size != 1:
            raise InputError(f"array 'fs': expected one number (the sample rate, Hz), found "
                             f"{a.size} values", where=self.where)
        return _check_fs(float(a[0]), f"{self.where}: array 'fs'")


def read_timeseries(path: str | os.PathLike[str], *, time_col: str = "t",
                    input_col: str = "u", output_col: str = "y", force_col: str | None = None,
                    fs: float | None = None, input_unit: str | None = None,
                    output_unit: str | None = None, force_unit: str | None = None
                    ) -> TimeSeries:
    """A time series in SI units from CSV (header row), ``.npz`` or MATLAB ``.mat``.

    The sample rate is ``fs`` when given, else 1/dt of the (uniform) ``time_col``, else a
    scalar array ``fs`` of an .npz/.mat file. Units: see the module docstring.

    Parameters
    ----------
    path : str or os.PathLike
        The file (``.csv``, ``.npz`` or ``.mat``).
    time_col : str
        The time column (its unit from its name, e.g. ``t_ms``; default s); read only when
        ``fs`` is not given and the file stores none.
    input_col, output_col : str
        The input and output columns (or arrays).
    force_col : str, optional
        A collocated force column (IFF), read as ``TimeSeries.force``.
    fs : float, optional
        The sample rate, Hz.
    input_unit, output_unit, force_unit : str, optional
        Units of the values, overriding those the column names carry (default V, m, N).

    Returns
    -------
    TimeSeries
        The signals in SI units (V, m, N, ...) and the sample rate in Hz; ``notes`` say which
        units were assumed.

    Raises
    ------
    InputError
        A missing or ambiguous column, an unknown or non-time unit, a non-finite value, or a
        time column that is not uniform.
    """
    src = _Source(path)
    where = src.where
    notes: list[str] = []
    refs = [src.find(input_col, _COLUMNS_HINT), src.find(output_col, _COLUMNS_HINT)]
    if force_col:
        refs.append(src.find(force_col))
    def flag(name: str, given: str | None) -> str:  # an explicit unit is the option's
        return where if given is None else "${" + name + "}"

    units = [resolve_unit(refs[0], input_unit, "V", flag("input_unit", input_unit), notes,
                          "input_unit"),
             resolve_unit(refs[1], output_unit, "m", flag("output_unit", output_unit), notes,
                          "output_unit")]
    if force_col:
        units.append(resolve_unit(refs[2], force_unit, "N", flag("force_unit", force_unit),
                                  notes))
    rate = _check_fs(fs, "${fs}") if fs is not None else src.stored_fs()
    t_ref = None
    if rate is None:
        t_ref = src.find(time_col, _TIME_HINT)
        t_unit = resolve_unit(t_ref, None, "s", where, notes)  # refuses a non-time unit
        refs.append(t_ref)
    cols = src.load(refs)
    for c, r in zip(cols, refs, strict=True):
        _finite(c, r.name, where)
    if t_ref is not None:
        t = cols.pop()
        t *= to_si(1.0, t_unit)
        rate = _fs_from_time(t, where, t_ref.name)
        del t
    assert rate is not None
    for c, unit in zip(cols, units, strict=True):
        k = to_si(1.0, unit)
        if k != 1.0:
            c *= k  # in place: the record may be large
    for c, r in zip(cols, refs, strict=False):
        _in_range(c, f"column {r.name!r}", where)
    u, y = cols[0], cols[1]
    force = cols[2] if force_col else None
    if not (u.size == y.size and (force is None or force.size == u.size)):
        raise InputError("expected input and output columns of equal length", where=where)
    if u.size < 16:
        raise InputError(f"expected a record of at least 16 samples, found {u.size}",
                         where=where)
    if np.all(u == u[0]):
        raise InputError(f"column {refs[0].name!r}: the input is constant (no excitation)",
                         where=where)
    return TimeSeries(rate, u, y, force, si_unit(units[0]), si_unit(units[1]), tuple(notes))


def _npy_pair(paths: list[str | os.PathLike[str]]) -> dict[str, NDArray[Any]]:
    """The input and output arrays of two .npy files (as 'u' and 'y')."""
    out = {}
    for key, p in zip(("u", "y"), paths, strict=True):
        check_input_file(p, max_bytes=MAX_ARRAY_BYTES)
        try:
            out[key] = np.load(p, allow_pickle=False)
        except Exception as err:  # corrupt files raise many types
            raise InputError(f"cannot read .npy file ({err.__class__.__name__}: {err})",
                             where=os.fspath(p)) from None
    return out


def _as_experiments(a: NDArray[Any], name: str, where: str
                    ) -> tuple[NDArray[np.float64], int | None]:
    """(experiments, samples, signals) and the period from (N,), (N, n), (N, n, R) or the
    multi-experiment periodic layout (N, n, R, P)."""
    arr = np.asarray(a)
    if arr.dtype.kind not in "iuf" or arr.dtype.kind == "b":
        raise InputError(f"array {name!r}: expected real numbers, found {arr.dtype}",
                         where=where)
    arr = arr.astype(float)
    if arr.ndim == 1:
        return arr[None, :, None], None
    if arr.ndim == 2:
        return arr[None, :, :], None
    if arr.ndim == 3:  # (N, n, R): one record per experiment
        return np.moveaxis(arr, 2, 0), None
    if arr.ndim == 4:  # (N, n, R, P): periods of N samples after one another
        n, k, r, p = arr.shape
        return np.transpose(arr, (2, 3, 0, 1)).reshape(r, p * n, k), n
    raise InputError(f"array {name!r}: expected 1 to 4 dimensions ((N,), (N, signals), (N, "
                     f"signals, experiments, periods)), found shape {arr.shape}", where=where)


def _multi_from_arrays(arrays: dict[str, NDArray[Any]], where: str, input_col: list[str],
                       output_col: list[str], fs: float | None, input_unit: str | None,
                       output_unit: str | None, stored_fs: float | None) -> MultiSeries:
    for n in (input_col[0], output_col[0]):
        if n not in arrays:
            raise InputError(f"missing array {n!r}; arrays found: {', '.join(sorted(arrays))}",
                             where=where)
    u, pu = _as_experiments(arrays[input_col[0]], input_col[0], where)
    y, py = _as_experiments(arrays[output_col[0]], output_col[0], where)
    if u.shape[:2] != y.shape[:2]:
        raise InputError(f"expected the input and output arrays with the same experiments and "
                         f"samples, found {u.shape[:2]} and {y.shape[:2]} "
                         "(experiments, samples)", where=where)
    rate = _check_fs(fs, "${fs}") if fs is not None else stored_fs
    if rate is None:
        raise InputError("expected the sample rate: an array 'fs' in the file, or ${fs}",
                         where=where)
    for a, n in ((u, input_col[0]), (y, output_col[0])):
        if not np.all(np.isfinite(a)):
            raise InputError(f"array {n!r}: expected finite numbers", where=where)
    ku = to_si(1.0, input_unit or "V")
    ky = to_si(1.0, output_unit or "m")
    _in_range(u * ku, f"array {input_col[0]!r}", where)
    _in_range(y * ky, f"array {output_col[0]!r}", where)
    return MultiSeries(rate, u * ku, y * ky, tuple(f"u{i + 1}" for i in range(u.shape[2])),
                       tuple(f"y{i + 1}" for i in range(y.shape[2])),
                       si_unit(input_unit or "V"), si_unit(output_unit or "m"), pu or py)


def read_series(path: str | os.PathLike[str] | list[str | os.PathLike[str]], *,
                time_col: str = "t", input_col: list[str] | None = None,
                output_col: list[str] | None = None, force_col: str | None = None,
                fs: float | None = None, input_unit: str | None = None,
                output_unit: str | None = None, force_unit: str | None = None,
                channel: str | None = None) -> TimeSeries | MultiSeries:
    """A record of one or several inputs and outputs (:mod:`~fts_tool.io.multi`): one of each is a
    :class:`TimeSeries`, more a :class:`MultiSeries`.

    ``path`` may be two .npy files (the input and the output arrays). A single input column
    named among several numbered ones (``u1`` of ``u1, u2, u3``) is refused unless ``channel``
    names the channel to take from the FRF matrix of all of them.

    Parameters
    ----------
    path : str or os.PathLike or list of them
        The file (``.csv``, ``.npz``, ``.mat``), or an input and an output ``.npy`` file.
    time_col : str
        The time column (used when ``fs`` is not given and the file stores none).
    input_col, output_col : list of str, optional
        The input and output columns (default ``u``/``y``, or every ``u1``, ``u2`` ...).
    force_col : str, optional
        A collocated force column (one input and one output only).
    fs : float, optional
        The sample rate, Hz.
    input_unit, output_unit, force_unit : str, optional
        Units of the values (default: from the column names, else V, m, N).
    channel : str, optional
        ``OUT,IN``: the one channel to take from multi-input data.

    Returns
    -------
    TimeSeries or MultiSeries
        The signals in SI units with the sample rate in Hz.

    Raises
    ------
    InputError
        Missing or ambiguous columns, inconsistent shapes, or a single channel of a
        multi-input record asked for without ``channel``.
    """
    if isinstance(path, list):
        if len(path) == 1:
            path = path[0]
        else:
            where = f"{os.fspath(path[0])}, {os.fspath(path[1])}"
            return _multi_from_arrays(_npy_pair(path), where, input_col or ["u"],
                                      output_col or ["y"], fs, input_unit, output_unit, None)
    src = _Source(path)
    names = src.names
    if src.arrays is not None:
        ins, outs = input_col or ["u"], output_col or ["y"]
        # MATLAB saves vectors as (N, 1) or (1, N): one signal each
        shapes = [np.ndim(np.squeeze(src.arrays[n])) for n in (ins[0], outs[0])
                  if n in src.arrays]
        if len(ins) == 1 and len(outs) == 1 and (not shapes or max(shapes) == 1):
            return read_timeseries(path, time_col=time_col, input_col=ins[0],
                                   output_col=outs[0], force_col=force_col, fs=fs,
                                   input_unit=input_unit, output_unit=output_unit,
                                   force_unit=force_unit)
        if force_col:
            raise InputError("a force column is read with one input and one output only",
                             where="${force_col}")
        return _multi_from_arrays(src.arrays, src.where, ins, outs, fs, input_unit,
                                  output_unit, src.stored_fs())
    ins = signal_columns(names, input_col, "u", src.where, "input")
    outs = signal_columns(names, output_col, "y", src.where, "output")
    others = [n for n in numbered(names, "u") if n not in ins]
    if len(ins) == 1 and others and channel is None:
        raise InputError(f"the file holds the input columns {', '.join(numbered(names, 'u'))}: "
                         f"a single-input estimate from {ins[0]!r} would take the others' "
                         "response for noise", where=src.where,
                         hint="leave out ${input_col} to identify every channel from all "
                         "inputs, or name one with ${channel}")
    if channel is not None and len(ins) == 1 and others:
        ins = numbered(names, "u")
        outs = outs if len(outs) > 1 or output_col else outs
    if len(ins) == 1 and len(outs) == 1:
        return read_timeseries(path, time_col=time_col, input_col=ins[0], output_col=outs[0],
                               force_col=force_col, fs=fs, input_unit=input_unit,
                               output_unit=output_unit, force_unit=force_unit)
    if force_col:
        raise InputError("a force column is read with one input and one output only",
                         where="${force_col}")
    return _multi_from_columns(src, ins, outs, time_col, fs, input_unit, output_unit)


def _multi_from_columns(src: _Source, ins: list[str], outs: list[str], time_col: str,
                        fs: float | None, input_unit: str | None, output_unit: str | None
                        ) -> MultiSeries:
    where = src.where
    notes: list[str] = list(src.preamble_notes())
    refs_u = [src.find(n, _COLUMNS_HINT) for n in ins]
    refs_y = [src.find(n, _COLUMNS_HINT) for n in outs]

    def flag(name: str, given: str | None) -> str:
        return where if given is None else "${" + name + "}"

    units_u = {resolve_unit(r, input_unit, "V", flag("input_unit", input_unit), notes,
                              "input_unit")
               for r in refs_u}
    units_y = {resolve_unit(r, output_unit, "m", flag("output_unit", output_unit), notes,
                              "output_unit")
               for r in refs_y}
    if len(units_u) > 1 or len(units_y) > 1:
        raise InputError(f"expected the inputs in one unit and the outputs in one unit, found "
                         f"{sorted(units_u)} and {sorted(units_y)}", where=where)
    uu, yu = units_u.pop(), units_y.pop()
    rate = _check_fs(fs, "${fs}") if fs is not None else None
    refs = refs_u + refs_y
    t_ref = None
    if rate is None:
        t_ref = src.find(time_col, _TIME_HINT)
        refs.append(t_ref)
    cols = src.load(refs)
    for c, r in zip(cols, refs, strict=True):
        _finite(c, r.name, where)
    if t_ref is not None:
        t_unit = resolve_unit(t_ref, None, "s", where, notes)  # refuses a non-time unit
        rate = _fs_from_time(cols.pop() * to_si(1.0, t_unit), where, t_ref.name)
    assert rate is not None
    u = np.column_stack(cols[:len(ins)]) * to_si(1.0, uu)
    y = np.column_stack(cols[len(ins):len(ins) + len(outs)]) * to_si(1.0, yu)
    for j, n in enumerate(ins):
        _in_range(u[:, j], f"column {n!r}", where)
    for j, n in enumerate(outs):
        _in_range(y[:, j], f"column {n!r}", where)
    if u.shape[0] < 16:
        raise InputError(f"expected a record of at least 16 samples, found {u.shape[0]}",
                         where=where)
    return MultiSeries(rate, u[None], y[None], tuple(ins), tuple(outs), si_unit(uu),
                       si_unit(yu), None, tuple(notes))


def read_frf_csv(path: str | os.PathLike[str], *, input_unit: str | None = None,
                 output_unit: str | None = None) -> FrfTable:
    """A measured FRF from a CSV file.

    The file has a frequency column and real/imaginary parts or magnitude and phase, with an
    optional coherence (in [0, 1], or percent) and ``sigma`` (the standard deviation of H per
    line, in H's units); the column names' units are used (:mod:`~fts_tool.io.frf_formats`).
    H is converted to SI from the units its columns name, or ``input_unit``/``output_unit``
    (default V, m).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    input_unit, output_unit : str, optional
        Units of H's input and output when the column names carry none.

    Returns
    -------
    FrfTable
        Frequencies in Hz, H in SI output per input units (e.g. m/V).

    Raises
    ------
    InputError
        No frequency or response columns, non-finite values, frequencies that are not
        increasing and positive, or magnitudes out of range.
    """
    src = _Source(path)
    where, names = src.where, src.names
    layout = frf_layout(names, where)
    wanted = sorted({layout.freq, layout.a, layout.b} | {i for i in (layout.coherence,
                                                                     layout.sigma)
                                                         if i is not None})
    cols = dict(zip(wanted, src.load([ColumnRef(i, names[i], None) for i in wanted]),
                    strict=True))
    for i, a in cols.items():
        _finite(a, names[i], where)
    f, h, coh, sigma, inp, out, notes = frf_from_columns(layout, cols, where,
                                                         input_unit=input_unit,
                                                         output_unit=output_unit)
    return _frf_table(f, h, coh, sigma, inp, out, where, f"column {names[layout.freq]!r}",
                      list(src.preamble_notes()) + notes)


def _frf_table(f: NDArray[np.float64], h: NDArray[np.complex128],
               coh: NDArray[np.float64] | None, sigma: NDArray[np.float64] | None, inp: str,
               out: str, where: str, fname: str, notes: list[str]) -> FrfTable:
    _check_freq(f, where, fname)
    if not np.all(np.isfinite(h)):
        raise InputError("expected a finite response on every line", where=where)
    _in_range(h, "the response", where)
    if coh is not None and np.any((coh < 0) | (coh > 1)):
        i = int(np.flatnonzero((coh < 0) | (coh > 1))[0])
        raise InputError(f"coherence: expected values in [0, 1], found {coh[i]} at row "
                         f"{i + 1}", where=where)
    if sigma is not None and np.any(sigma <= 0):
        raise InputError("sigma: expected positive standard deviations", where=where)
    return FrfTable(f, h, coh, inp, out, sigma, tuple(notes))


def _check_freq(f: NDArray[np.float64], where: str, fname: str) -> None:
    if f.size < 2:
        raise InputError(f"expected at least 2 frequency lines, found {f.size}", where=where)
    if not np.all(np.isfinite(f)):
        raise InputError(f"{fname}: expected finite frequencies", where=where)
    if np.max(f) > MAX_FREQ_HZ:
        raise InputError(f"{fname}: expected frequencies of at most {MAX_FREQ_HZ:g} Hz, found "
                         f"{np.max(f):.3g} Hz", where=where, hint="check the column's unit")
    if np.any(np.diff(f) <= 0) or f[0] <= 0:
        bad = int(np.flatnonzero(np.diff(f) <= 0)[0]) + 2 if np.any(np.diff(f) <= 0) else 1
        raise InputError(f"{fname}: expected positive, strictly increasing frequencies, found "
                         f"{f[bad - 1]:g} Hz at row {bad}", where=where)


def read_frf_arrays(path: str | os.PathLike[str], *, input_unit: str | None = None,
                    output_unit: str | None = None) -> FrfTable | FrfMatrix | None:
    """A measured FRF from the arrays of an .npz/.mat file (or None when they hold none).

    Parameters
    ----------
    path : str or os.PathLike
        An ``.npz`` or ``.mat`` file with a frequency array (Hz) and a complex response
        (shape (n,) or (n, outputs, inputs)), optionally a coherence.
    input_unit, output_unit : str, optional
        Units of H's input and output (default V, m).

    Returns
    -------
    FrfTable or FrfMatrix or None
        One channel as :class:`FrfTable`, several as :class:`FrfMatrix` (H in SI units,
        frequencies in Hz); None when the file holds no FRF.

    Raises
    ------
    InputError
        Frequencies that are not increasing and positive, or responses out of range; a
        response not laid out as above (a 2-D one with several channels included) or a
        coherence of another shape (raised by
        :func:`~fts_tool.io.frf_formats.frf_from_arrays`).
    """
    src = _Source(path)
    assert src.arrays is not None
    found = frf_from_arrays(src.arrays, src.where)
    if found is None:
        return None
    f, h, coh, notes = found
    inp, out, k = si_unit(input_unit or "V"), si_unit(output_unit or "m"), \
        to_si(1.0, output_unit or "m") / to_si(1.0, input_unit or "V")
    if h.ndim == 1:
        return _frf_table(f, h * k, coh, None, inp, out, src.where, "frequency", notes)
    n_out, n_in = h.shape[1], h.shape[2]
    if n_out == n_in == 1:
        return _frf_table(f, h[:, 0, 0] * k, None if coh is None else coh[:, 0, 0], None, inp,
                          out, src.where, "frequency", notes)
    _check_freq(f, src.where, "frequency")
    _in_range(h * k, "the response", src.where)
    return FrfMatrix(f, h * k, coh, tuple(f"u{i + 1}" for i in range(n_in)),
                     tuple(f"y{o + 1}" for o in range(n_out)), inp, out, tuple(notes))


def read_uff(path: str | os.PathLike[str], *, input_unit: str | None = None,
             output_unit: str | None = None) -> FrfTable | FrfMatrix:
    """FRF records of a universal file (dataset 58).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.uff``/``.unv`` file.
    input_unit, output_unit : str, optional
        Units of H's input and output; default those the records name, else V and m.

    Returns
    -------
    FrfTable or FrfMatrix
        One channel as :class:`FrfTable`, several as :class:`FrfMatrix` (outputs and inputs
        named by node and direction); H in SI units, frequencies in Hz.

    Raises
    ------
    InputError
        The file is missing, holds no dataset 58 record, or its frequencies or responses are
        invalid.
    """
    check_input_file(path)
    where = os.fspath(path)
    f, frfs, cohs, units, notes = read_uff58(path)
    out_u = output_unit or (units[0] if units else "m")
    in_u = input_unit or (units[1] if units else "V")
    if units and not (output_unit or input_unit):
        notes.append(f"units taken from the records: {units[0]}/{units[1]}")
    k = to_si(1.0, out_u) / to_si(1.0, in_u)
    inp, out = si_unit(in_u), si_unit(out_u)
    if len(frfs) == 1:
        (key, h), = frfs.items()
        return _frf_table(f, h * k, cohs.get(key), None, inp, out, where, "frequency", notes)
    outs = tuple(dict.fromkeys(o for o, _ in frfs))
    ins = tuple(dict.fromkeys(i for _, i in frfs))
    H = np.full((f.size, len(outs), len(ins)), np.nan + 0j)
    C = np.full(H.shape, np.nan) if cohs else None
    for (o, i), h in frfs.items():
        H[:, outs.index(o), ins.index(i)] = h * k
        if C is not None and (o, i) in cohs:
            C[:, outs.index(o), ins.index(i)] = cohs[(o, i)]
    _check_freq(f, where, "frequency")
    _in_range(H, "the response", where)
    return FrfMatrix(f, H, C, ins, outs, inp, out, tuple(notes))


def read_measurement(path: str | os.PathLike[str] | list[str | os.PathLike[str]], *,
                     time_col: str = "t", input_col: str | list[str] | None = None,
                     output_col: str | list[str] | None = None, force_col: str | None = None,
                     fs: float | None = None, input_unit: str | None = None,
                     output_unit: str | None = None, force_unit: str | None = None,
                     channel: str | None = None
                     ) -> TimeSeries | MultiSeries | FrfTable | FrfMatrix:
    """A measurement in SI units: a measured FRF (a CSV whose header names a frequency and a
    response, an .npz/.mat with a frequency array, a universal file ``.uff``/``.unv``), else a
    record of one or several inputs and outputs (see :func:`read_series`,
    :func:`read_frf_csv`, :func:`read_frf_arrays` and :func:`read_uff`).

    Parameters
    ----------
    path : path or list of two paths
        The file, or an input and an output .npy file.
    time_col, force_col : str
        Column names.
    input_col, output_col : str or list of str, optional
        The input and output columns (default: ``u``/``y`` or ``u1``, ``u2`` ...).
    fs : float, optional, Hz
        The sample rate when there is no time column (or array ``fs``).
    input_unit, output_unit, force_unit : str, optional
        Units of the values (default: from the column names, else V, m, N).
    channel : str, optional
        ``OUT,IN``: the channel a single-channel run takes from multi-input data.

    Returns
    -------
    TimeSeries, MultiSeries, FrfTable or FrfMatrix

    Raises
    ------
    InputError
        A file that cannot be read as any of these (one line naming what was expected and
        what was found).
    """
    ins = [input_col] if isinstance(input_col, str) else input_col
    outs = [output_col] if isinstance(output_col, str) else output_col
    if not isinstance(path, list) or len(path) == 1:
        one = path[0] if isinstance(path, list) else path
        suffix = Path(one).suffix.lower()
        if suffix in (".uff", ".unv"):
            return read_uff(one, input_unit=input_unit, output_unit=output_unit)
        if suffix in (".npz", ".mat"):
            frf = read_frf_arrays(one, input_unit=input_unit, output_unit=output_unit)
            if frf is not None:
                return frf
        elif suffix != ".npy" and is_frf_header(read_header(one).names):
            return read_frf_csv(one, input_unit=input_unit, output_unit=output_unit)
        elif suffix == ".npy":
            raise InputError("a .npy file holds one array: give the input and the output "
                             "array files (two paths), or an .npz with arrays 'u' and 'y'",
                             where=os.fspath(one))
    return read_series(path, time_col=time_col, input_col=ins, output_col=outs,
                       force_col=force_col, fs=fs, input_unit=input_unit,
                       output_unit=output_unit, force_unit=force_unit, channel=channel)


def csv_text(names: list[str], data: NDArray[np.float64]) -> str:
    """A header row and the columns of ``data`` as CSV text (10 significant digits).

    Parameters
    ----------
    names : list of str
        Column names of the header row.
    data : (n, len(names)) ndarray of float
        The rows.

    Returns
    -------
    str
        Comma-separated text with a trailing newline.
    """
    import io

    buf = io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.10g")
    return buf.getvalue()
