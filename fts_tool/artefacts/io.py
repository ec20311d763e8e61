"""The only place fts reads and writes JSON artefacts.

Loading checks the ``schema`` tag first (kind and version), then validates with the pydantic
model, and turns any problem into a one-line :class:`~fts_tool.errors.InputError` that names the
file and the field. Writing goes through :mod:`fts_tool._files`: the text is produced
completely before a temporary file in the target directory is written and renamed over the
target (devices, FIFOs and symlinks are handled there).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import sys
from collections.abc import Mapping
from datetime import UTC, datetime
from typing import Any, Literal, TypeVar, overload

from pydantic import BaseModel, ValidationError

from .._args import expect_path
from .._files import check_input_file, read_input_bytes, write_atomic
from .._version import __version__
from ..errors import FtsError, InputError, InputTypeError, SchemaError
from .base import Provenance
from .controller import Controller
from .legacy import UPGRADES
from .mechanism import Mechanism
from .plant import Plant
from .registry import SCHEMAS, readable_versions
from .report import Report

__all__ = [
    "load_artefact",
    "parse_artefact",
    "dumps_artefact",
    "save_artefact",
    "decode_json",
    "file_sha256",
    "make_provenance",
    "json_schema",
    "with_provenance",
]

M = TypeVar("M", bound=BaseModel)

_SCHEMA_RE = re.compile(r"^fts\.([a-z]+)/(\d+)$")
_LIBRARIES = ("numpy", "scipy", "control", "cvxpy", "clarabel", "pydantic")


def _reject_constant(name: str) -> float:
    raise ValueError(f"expected a finite number, found {name}")


def _format_validation_error(err: ValidationError) -> str:
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first.get("loc", ()) if p != "schema_")
    msg = first.get("msg", "invalid value")
    msg = msg.removeprefix("Value error, ")
    found = first.get("input")
    text = f"field '{loc}': {msg}" if loc else msg
    if first.get("type") == "extra_forbidden":
        text = f"field '{loc}': unknown field (not part of the schema)"
    elif found is not None and not isinstance(found, dict | list) and "found" not in msg:
        shown = repr(found)
        text += f", found {shown[:60]}"
    more = len(err.errors()) - 1
    if more:
        text += f" (and {more} more error{'s' if more > 1 else ''})"
    return text


def parse_artefact(data: Any, kind: str | None = None, *, where: str = "artefact") -> BaseModel:
    """Validate a decoded JSON object as an artefact, checking its schema tag.

    Older versions of a kind are upgraded step by step to the current one before validation
    (strict: no type coercion).

    Parameters
    ----------
    data : object
        The decoded JSON (must be an object with a ``schema`` key).
    kind : str, optional
        Expected kind ("plant", "controller", "report", "mechanism"); any known kind when
        omitted.
    where : str
        Name used in error messages (usually the file path).

    Returns
    -------
    pydantic.BaseModel
        The artefact model of the current version (``Plant``, ``Controller``, ``Report`` or
        ``Mechanism``).

    Raises
    ------
    SchemaError
        The ``schema`` tag is missing, malformed, of another or unknown kind, or of a version
        this fts cannot read.
    InputError
        ``data`` is not an object, a field fails validation (the message names the field),
        or ``kind`` is not a known kind.
    """
    if kind is not None and kind not in SCHEMAS:
        # the caller's argument, not the file, is wrong: say so before reading the file
        raise InputError(f"unknown artefact kind {kind!r}; expected one of: "
                         f"{', '.join(SCHEMAS)}", where="kind")
    if not isinstance(data, dict):
        raise InputError(f"expected a JSON object, found {type(data).__name__}", where=where)
    tag = data.get("schema")
    if tag is None:
        expected = (f"'fts.{kind}/{SCHEMAS[kind][0]}'" if kind in SCHEMAS
                    else "'fts.<kind>/<version>'")
        raise SchemaError(f"missing field 'schema'; expected {expected}", where=where)
    m = _SCHEMA_RE.match(str(tag))
    if not m:
        raise SchemaError(f"field 'schema': expected 'fts.<kind>/<version>', found {tag!r}",
                          where=where)
    found_kind, version = m.group(1), int(m.group(2))
    if found_kind not in SCHEMAS:
        raise SchemaError(f"field 'schema': unknown kind {found_kind!r}; known kinds: "
                          f"{', '.join(SCHEMAS)}", where=where)
    if kind is not None and found_kind != kind:
        raise SchemaError(f"field 'schema': expected a {kind} artefact, found {tag!r}",
                          where=where)
    current, model = SCHEMAS[found_kind]
    if version not in readable_versions(found_kind):
        known = ", ".join(f"fts.{found_kind}/{v}" for v in readable_versions(found_kind))
        raise SchemaError(f"field 'schema': unsupported version {tag!r}; this fts "
                          f"({__version__}) reads {known}", where=where,
                          hint="upgrade fts or re-create the file")
    while version < current:
        data = UPGRADES[(found_kind, version)](data)
        version += 1
    try:
        return model.model_validate(data, strict=True)
    except ValidationError as err:
        raise InputError(_format_validation_error(err), where=where) from None
    except FtsError as err:  # raised by validators (e.g. unknown unit)
        raise err.at(where) from None


MAX_ARTEFACT_BYTES = 512 * 1024**2


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    # json keeps the last of two equal keys; which one the author meant is not knowable
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key {k!r} in one object")
        out[k] = v
    return out


def decode_json(data: bytes, where: str) -> Any:
    """UTF-8 JSON text as Python data; every failure is a one-line InputError.

    Parameters
    ----------
    data : bytes
        The file's bytes (a UTF-8 byte-order mark is allowed).
    where : str
        Name used in error messages (usually the file path).

    Returns
    -------
    object
        The decoded JSON value.

    Raises
    ------
    InputError
        The bytes are not UTF-8, the text is empty or not JSON, nests too deeply, contains
        ``NaN``/``Infinity`` or repeats a key within one object.
    """
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"expected UTF-8 text, found a byte 0x{data[err.start]:02x} at "
                         f"offset {err.start}", where=where) from None
    if not text.strip():
        raise InputError("expected a JSON artefact, found an empty file", where=where)
    try:
        return json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_unique_keys)
    except RecursionError:
        raise InputError("invalid JSON (nested too deeply)", where=where) from None
    except ValueError as err:
        raise InputError(f"invalid JSON ({err})", where=where) from None


@overload
def load_artefact(path: str | os.PathLike[str], kind: Literal["plant"]) -> Plant: ...
@overload
def load_artefact(path: str | os.PathLike[str], kind: Literal["controller"]) -> Controller: ...
@overload
def load_artefact(path: str | os.PathLike[str], kind: Literal["report"]) -> Report: ...
@overload
def load_artefact(path: str | os.PathLike[str], kind: Literal["mechanism"]) -> Mechanism: ...
@overload
def load_artefact(path: str | os.PathLike[str], kind: str | None = None) -> BaseModel: ...


def load_artefact(path: str | os.PathLike[str], kind: str | None = None) -> BaseModel:
    """Read and validate an artefact file; see :func:`parse_artefact`.

    Parameters
    ----------
    path : str or os.PathLike
        A regular file (at most 512 MiB) of UTF-8 JSON.
    kind : {"plant", "controller", "report", "mechanism"}, optional
        The kind expected; any when omitted.

    Returns
    -------
    Plant, Controller, Report or Mechanism
        The current version of the model (older files are upgraded on reading).

    Raises
    ------
    InputError
        The file cannot be read, is too large, is not JSON, or a field is invalid.
    SchemaError
        The schema tag is missing, of another kind or of an unreadable version.
    InputTypeError
        ``path`` is not a str or os.PathLike.
    """
    expect_path(path)
    where = os.fspath(path)
    data = decode_json(read_input_bytes(path, max_bytes=MAX_ARTEFACT_BYTES), where)
    return parse_artefact(data, kind, where=where)


def dumps_artefact(model: BaseModel) -> str:
    """Serialise an artefact to JSON text (schema tag first, ``None`` fields kept).

    Parameters
    ----------
    model : pydantic.BaseModel
        An artefact model (``Plant``, ``Controller``, ``Report``, ``Mechanism``).

    Returns
    -------
    str
        Indented JSON ending in a newline (non-finite numbers are refused by ``json``).
    """
    data = model.model_dump(mode="json", by_alias=True)
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def save_artefact(model: BaseModel, path: str | os.PathLike[str]) -> None:
    """Write an artefact safely (temporary file + rename; see :mod:`fts_tool._files`).

    Parameters
    ----------
    model : pydantic.BaseModel
        The artefact to write (serialised by :func:`dumps_artefact`).
    path : str or os.PathLike
        The file to write; an existing file is replaced only once the new text is complete.

    Returns
    -------
    None

    Raises
    ------
    InputError
        The path cannot be written (e.g. its directory is missing or not writable, or a
        directory is in its place).
    InputTypeError
        ``model`` is not an artefact or ``path`` not a path (e.g. the two swapped).
    """
    if not isinstance(model, BaseModel):
        raise InputTypeError(f"expected an artefact (a pydantic model), found "
                             f"{type(model).__name__}", where="model",
                             hint="save_artefact(model, path)")
    expect_path(path)
    write_atomic(path, lambda: dumps_artefact(model))


def file_sha256(path: str | os.PathLike[str]) -> str:
    """sha256 hex digest of a regular file.

    Parameters
    ----------
    path : str or os.PathLike
        The file to hash (read in 1 MiB chunks).

    Returns
    -------
    str
        64 lowercase hexadecimal characters.

    Raises
    ------
    InputError
        The path is missing, not a regular file or unreadable.
    """
    check_input_file(path)
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _library_versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": sys.version.split()[0]}
    for name in _LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def make_provenance(command: list[str] | None = None,
                    inputs: Mapping[str, str | os.PathLike[str]] | None = None, *,
                    digests: Mapping[str, str] | None = None) -> Provenance:
    """Provenance for an artefact written now, with the sha256 of each input file.

    Parameters
    ----------
    command : list of str, optional
        The command line recorded; ``sys.argv`` when omitted.
    inputs : mapping of str to path, optional
        Input name -> file; each file is hashed and recorded under its path as given.
    digests : mapping of str to str, optional
        Path -> hex digest for inputs that are not files yet (e.g. written in the same run).

    Returns
    -------
    Provenance
        Tool version, UTC creation time (to the second), command, input hashes and the versions
        of Python and the numerical libraries installed.

    Raises
    ------
    InputError
        An input file cannot be read.
    """
    hashes = {str(p): file_sha256(p) for p in (inputs or {}).values()}
    hashes.update(digests or {})
    return Provenance(
        tool_version=__version__,
        created_utc=datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        command=list(command if command is not None else sys.argv),
        inputs=hashes,
        libraries=_library_versions(),
    )


def with_provenance(model: M, provenance: Provenance) -> M:
    """Return a copy of ``model`` carrying ``provenance``.

    Parameters
    ----------
    model : pydantic.BaseModel
        An artefact model (it is not changed).
    provenance : Provenance
        The record to attach, e.g. from :func:`make_provenance`.

    Returns
    -------
    pydantic.BaseModel
        A copy of ``model`` of the same type with its ``provenance`` field replaced.
    """
    return model.model_copy(update={"provenance": provenance})


def json_schema(kind: str) -> dict[str, Any]:
    """JSON Schema of the current version of an artefact kind.

    Parameters
    ----------
    kind : {"plant", "controller", "report", "mechanism"}
        The artefact kind.

    Returns
    -------
    dict
        The JSON Schema (field aliases as written in the files; units in ``unit`` keys).

    Raises
    ------
    InputError
        ``kind`` is not a known artefact kind.
    """
    if kind not in SCHEMAS:
        raise InputError(f"unknown artefact kind {kind!r}; expected one of: "
                         f"{', '.join(SCHEMAS)}", where="schema")
    return SCHEMAS[kind][1].model_json_schema(by_alias=True)
