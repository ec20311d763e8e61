"""A streaming reader of numeric CSV columns with bounded memory.

The file is read in blocks of a few MiB that end at a line break and parsed block by block
(``numpy.loadtxt``), keeping only the columns asked for; a line may be at most
:data:`MAX_LINE_BYTES` long, so a file without line breaks (a sparse file, a binary) is refused
instead of read whole. Peak memory is about twice the numbers kept, whatever the file size.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._files import check_input_file
from ..errors import InputError

__all__ = ["CsvHeader", "read_header", "read_columns", "MAX_LINE_BYTES", "BLOCK_BYTES"]

MAX_LINE_BYTES = 64 * 1024
BLOCK_BYTES = 8 * 1024 * 1024
_DELIMS = [",", ";", "\t"]


@dataclass(frozen=True)
class CsvHeader:
    """Column names, the delimiter (None = whitespace) and where the data starts."""

    names: list[str]
    delimiter: str | None
    data_offset: int
    preamble: tuple[str, ...] = ()


def _decode(raw: bytes, where: str, offset: int = 0) -> str:
    nul = raw.find(b"\x00")
    if nul >= 0:
        # NUL is valid UTF-8, but no text export holds it: UTF-16 (every other byte NUL for
        # ASCII) read as UTF-8 would be a header of strange names and no numeric row
        at = f"a NUL byte at offset {offset + nul}"
        kind = f"UTF-16 or UTF-32 text ({at})" if raw.count(b"\x00") * 4 >= len(raw) else at
        raise InputError(f"expected UTF-8 text, found {kind}", where=where,
                         hint="save the file as UTF-8")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"expected UTF-8 text, found a byte 0x{raw[err.start]:02x} at offset "
                         f"{offset + err.start}", where=where) from None


_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|[-+]?(inf|nan)",
                     re.IGNORECASE)
# a row of numbers with decimal commas, fields apart by ';' or a tab (European exports)
_DECIMAL_COMMA = re.compile(r"^\s*[-+]?\d+,\d+([eE][-+]?\d+)?\s*([;\t]\s*[-+]?\d+(,\d+)?"
                            r"([eE][-+]?\d+)?\s*)+$")
MAX_PREAMBLE_LINES = 200  # metadata lines an instrument may write above the header


def _split(line: str, delim: str | None) -> list[str]:
    return [n.strip().strip('"').strip("'") for n in
            (line.split(delim) if delim else line.split())]


def _delimiter(line: str) -> str | None:
    return next((d for d in _DELIMS if d in line), None)


def _is_numeric(line: str) -> bool:
    fields = _split(line, _delimiter(line))
    return bool(fields) and all(_NUMBER.fullmatch(f) for f in fields)


def read_header(path: str | os.PathLike[str]) -> CsvHeader:
    """The header row of a CSV file (a regular file).

    The header is the row of column names just above the first row of numbers. Metadata lines
    an instrument writes above it (its name, a date, channel settings: up to
    ``MAX_PREAMBLE_LINES``) are kept in ``preamble``.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file (comma, semicolon, tab or whitespace delimited; UTF-8).

    Returns
    -------
    CsvHeader
        The column names, the delimiter, the preamble lines and the byte offset of the data.

    Raises
    ------
    InputError
        The file is unreadable or empty, a line is too long, there is no header row or no
        numeric row, or the header does not name every field of the data rows.
    """
    where = os.fspath(path)
    check_input_file(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(4 * MAX_LINE_BYTES)
    except OSError as err:
        raise InputError(f"cannot read file ({err.strerror})", where=where) from None
    bom = 3 if head.startswith(b"\xef\xbb\xbf") else 0
    raw_lines = head[bom:].split(b"\n")
    if len(raw_lines[0].rstrip(b"\r")) > MAX_LINE_BYTES:
        raise InputError(f"expected a header line of at most {MAX_LINE_BYTES} bytes, found a "
                         "longer one (is this a CSV file?)", where=where)
    offsets = np.cumsum([0] + [len(x) + 1 for x in raw_lines]) + bom
    complete = raw_lines[:-1] if len(raw_lines) > 1 else raw_lines
    lines = [_decode(x, where, int(o)).strip("\r") for x, o in
             zip(complete[:MAX_PREAMBLE_LINES + 2], offsets, strict=False)]
    if not lines or not lines[0].strip() and len([x for x in lines if x.strip()]) == 0:
        raise InputError("expected a header row, found an empty file", where=where)
    long = [i for i, x in enumerate(raw_lines[:len(lines)]) if len(x.rstrip(b"\r")) >
            MAX_LINE_BYTES]
    if long:
        raise InputError(f"expected lines of at most {MAX_LINE_BYTES} bytes, found a longer one "
                         f"(line {long[0] + 1})", where=where)
    first = next((i for i, x in enumerate(lines) if x.strip() and _is_numeric(x)), None)
    if first is None:
        if len(lines) < 2 or not any(x.strip() for x in lines[1:]):
            raise InputError("expected data rows after the header, found none", where=where)
        comma = [x for x in lines if _DECIMAL_COMMA.search(x)]
        raise InputError("expected a header row of column names above rows of numbers, found "
                         f"no numeric row in the first {len(lines)} lines"
                         + (f" (rows like {comma[0][:40]!r} have decimal commas: fts reads "
                            "a point as the decimal mark, and a comma, a semicolon or a tab "
                            "between columns; export with a decimal point)" if comma else ""),
                         where=where)
    above = [i for i in range(first) if lines[i].strip() and not lines[i].lstrip()
             .startswith(("#", "%", "//", "!"))]
    if not above:
        raise InputError(f"expected a header row of column names, found "
                         f"{lines[first].strip()!r}", where=where)
    k = above[-1]
    header = lines[k]
    delim = _delimiter(header)
    names = _split(header, delim)
    n_data = len(_split(lines[first], _delimiter(lines[first])))
    if len(names) != n_data and delim == _delimiter(lines[first]):
        raise InputError(f"expected the header row {header.strip()!r} to name the {n_data} "
                         f"fields of the data rows, found {len(names)} names", where=where)
    return CsvHeader(names, delim, int(offsets[first]),
                     tuple(lines[i].strip() for i in range(k) if lines[i].strip()))


def _blocks(fh: io.BufferedReader, where: str) -> Iterator[tuple[bytes, int]]:
    """Blocks of whole lines and the file offset of each."""
    rest, offset = b"", fh.tell()
    while True:
        chunk = fh.read(BLOCK_BYTES)
        if not chunk:
            if rest.strip():
                _check_line_lengths(rest, offset, where)
                yield rest, offset
            return
        data = rest + chunk
        cut = data.rfind(b"\n")
        if cut < 0:
            if len(data) > MAX_LINE_BYTES:
                raise InputError(f"expected lines of at most {MAX_LINE_BYTES} bytes, found a "
                                 f"longer one at offset {offset}", where=where)
            rest = data
            continue
        _check_line_lengths(data[:cut + 1], offset, where)
        yield data[:cut + 1], offset
        offset += cut + 1
        rest = data[cut + 1:]


def _check_line_lengths(block: bytes, offset: int, where: str) -> None:
    """Every line of a block of whole lines is at most :data:`MAX_LINE_BYTES` long (a block
    ends at a line break, so one line may be as long as the block)."""
    b = np.frombuffer(block, dtype=np.uint8)
    ends = np.flatnonzero(b == 10)
    if block and block[-1:] != b"\n":  # the last line of a file without a final line break
        ends = np.append(ends, b.size)
    starts = np.concatenate([[0], ends[:-1] + 1])
    long = np.flatnonzero(ends - starts > MAX_LINE_BYTES)
    if long.size:
        i = int(long[0])
        raise InputError(f"expected lines of at most {MAX_LINE_BYTES} bytes, found one of "
                         f"{int(ends[i] - starts[i])} bytes at offset {offset + int(starts[i])}",
                         where=where)


def _check_fields(raw: bytes, header: CsvHeader, where: str, row0: int) -> None:
    """Every data row has the header's number of fields (loadtxt reads only the columns it
    is asked for, so a ragged row would pass with its other fields dropped)."""
    if not header.delimiter or len(header.delimiter) != 1:
        return
    b = np.frombuffer(raw if raw.endswith(b"\n") else raw + b"\n", dtype=np.uint8)
    ends = np.flatnonzero(b == 10)
    starts = np.concatenate([[0], ends[:-1] + 1])
    # delimiters per line (each line holds at least its newline, so no segment is empty)
    fields = np.add.reduceat(b == ord(header.delimiter), starts, dtype=np.int64) + 1
    # blank and comment lines carry no row
    empty = (ends - starts) <= np.where(b[np.maximum(ends - 1, 0)] == 13, 1, 0)
    comment = b[np.minimum(starts, b.size - 1)] == ord("#")
    bad = np.flatnonzero((fields != len(header.names)) & ~empty & ~comment)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"expected {len(header.names)} fields in every row (as the header), "
                         f"found {int(fields[i])} in row {row0 + i}", where=where)


def _parse(text: str, header: CsvHeader, cols: list[int], where: str, row0: int
           ) -> NDArray[np.float64]:
    try:
        block = np.loadtxt(io.StringIO(text), delimiter=header.delimiter, usecols=cols,
                           dtype=float, ndmin=2, comments="#")
    except ValueError as err:
        line = str(err).splitlines()[0]
        m = re.search(r"row (\d+)|line (\d+)", line)
        row = f" near row {row0 + int(next(g for g in m.groups() if g))}" if m else ""
        raise InputError(f"cannot parse the numbers{row} ({line})", where=where) from None
    first = text.split("\n", 1)[0]
    n_found = len(first.split(header.delimiter) if header.delimiter else first.split())
    if row0 == 1 and n_found != len(header.names):
        raise InputError(f"expected {len(header.names)} columns (as the header), found "
                         f"{n_found}", where=where)
    return np.asarray(block, dtype=float)


def read_columns(path: str | os.PathLike[str], header: CsvHeader, cols: list[int]
                 ) -> list[NDArray[np.float64]]:
    """The columns ``cols`` (indices into the header) as float arrays.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file whose header is ``header``.
    header : CsvHeader
        From :func:`read_header`.
    cols : list of int
        Column indices to read.

    Returns
    -------
    list of ndarray of float
        One array per index in ``cols``, in the file's units (no conversion here).

    Raises
    ------
    InputError
        The file is unreadable, a row has the wrong number of fields or a non-number, or there
        are no data rows.
    """
    where = os.fspath(path)
    parts: list[list[NDArray[np.float64]]] = [[] for _ in cols]
    row0 = 1
    try:
        with open(path, "rb") as fh:
            fh.seek(header.data_offset)
            for raw, offset in _blocks(fh, where):
                text = _decode(raw, where, offset)
                _check_fields(raw, header, where, row0)
                block = _parse(text, header, cols, where, row0)
                row0 += text.count("\n")
                for k in range(len(cols)):
                    parts[k].append(block[:, k])
    except OSError as err:
        raise InputError(f"cannot read file ({err.strerror})", where=where) from None
    out = []
    for k in range(len(cols)):
        col = np.concatenate(parts[k]) if parts[k] else np.zeros(0)
        parts[k] = []  # free the blocks before the next concatenation
        out.append(col)
    if out and out[0].size == 0:
        raise InputError("expected data rows, found none", where=where)
    return out
