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


def _decode(raw: bytes, where: str, offset: int = 0) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"expected UTF-8 text, found a byte 0x{raw[err.start]:02x} at offset "
                         f"{offset + err.start}", where=where) from None


def read_header(path: str | os.PathLike[str]) -> CsvHeader:
    """The header row of a CSV file (a regular file; the first line names the columns)."""
    where = os.fspath(path)
    check_input_file(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(2 * MAX_LINE_BYTES)
    except OSError as err:
        raise InputError(f"cannot read file ({err.strerror})", where=where) from None
    bom = 3 if head.startswith(b"\xef\xbb\xbf") else 0
    lines = head[bom:].split(b"\n", 2)
    if len(lines[0].rstrip(b"\r")) > MAX_LINE_BYTES:
        raise InputError(f"expected a header line of at most {MAX_LINE_BYTES} bytes, found a "
                         "longer one (is this a CSV file?)", where=where)
    header = _decode(lines[0], where).strip("\r")
    if not header.strip():
        raise InputError("expected a header row, found an empty file", where=where)
    if len(lines) < 2 or not lines[1].strip():
        raise InputError("expected data rows after the header, found none", where=where)
    delim = next((d for d in _DELIMS if d in header), None)
    names = [n.strip().strip('"').strip("'") for n in
             (header.split(delim) if delim else header.split())]
    if any(re.fullmatch(r"[-+0-9.eE]+", n) for n in names):
        raise InputError(f"expected a header row of column names, found {header.strip()!r}",
                         where=where)
    return CsvHeader(names, delim, bom + len(lines[0]) + 1)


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
    """The columns ``cols`` (indices into the header) as float arrays."""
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
