"""The only place fts reads and writes JSON artefacts.

Loading checks the ``schema`` tag first (kind and version), then validates with the pydantic
model, and turns any problem into a one-line :class:`~fts_tool.errors.InputError` that names the
file and the field. Writing is atomic: the text is produced completely before a temporary file in
the target directory is written and renamed over the target.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import sys
import tempfile
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from .._version import __version__
from ..errors import FtsError, InputError, SchemaError
from .models import SCHEMAS, Provenance

__all__ = [
    "load_artefact",
    "parse_artefact",
    "dumps_artefact",
    "save_artefact",
    "write_text_atomic",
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

    Parameters
    ----------
    data : object
        The decoded JSON (must be an object with a ``schema`` key).
    kind : str, optional
        Expected kind ("plant", "controller", ...); any known kind when omitted.
    where : str
        Name used in error messages (usually the file path).
    """
    if not isinstance(data, dict):
        raise InputError(f"expected a JSON object, found {type(data).__name__}", where=where)
    tag = data.get("schema")
    if tag is None:
        expected = f"'fts.{kind}/1'" if kind else "'fts.<kind>/<version>'"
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
    versions = SCHEMAS[found_kind]
    if version not in versions:
        known = ", ".join(f"fts.{found_kind}/{v}" for v in versions)
        raise SchemaError(f"field 'schema': unsupported version {tag!r}; this fts "
                          f"({__version__}) reads {known}", where=where,
                          hint="upgrade fts or re-create the file")
    try:
        return versions[version].model_validate(data)
    except ValidationError as err:
        raise InputError(_format_validation_error(err), where=where) from None
    except FtsError as err:  # raised by validators (e.g. unknown unit)
        raise err.at(where) from None


def load_artefact(path: str | os.PathLike[str], kind: str | None = None) -> BaseModel:
    """Read and validate an artefact file; see :func:`parse_artefact`."""
    p = Path(path)
    where = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("file not found", where=where) from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read file ({err.__class__.__name__}: {err})",
                         where=where) from None
    if not text.strip():
        raise InputError("expected a JSON artefact, found an empty file", where=where)
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except ValueError as err:
        raise InputError(f"invalid JSON ({err})", where=where) from None
    return parse_artefact(data, kind, where=where)


def dumps_artefact(model: BaseModel) -> str:
    """Serialise an artefact to JSON text (schema tag first, ``None`` fields kept)."""
    data = model.model_dump(mode="json", by_alias=True)
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def write_text_atomic(path: str | os.PathLike[str], produce: Callable[[], str] | str) -> None:
    """Write text to ``path`` atomically.

    ``produce`` (a string, or a function returning one) is evaluated before anything touches the
    disk, so a failure while serialising leaves no file; the text goes to a temporary file in the
    same directory that is then renamed over ``path``.
    """
    text = produce() if callable(produce) else produce
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise InputError("output directory does not exist", where=str(directory))
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def save_artefact(model: BaseModel, path: str | os.PathLike[str]) -> None:
    """Validate-by-construction and write an artefact atomically."""
    write_text_atomic(path, lambda: dumps_artefact(model))


def file_sha256(path: str | os.PathLike[str]) -> str:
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
                    inputs: Mapping[str, str | os.PathLike[str]] | None = None) -> Provenance:
    """Provenance for an artefact written now, with sha256 of each input file."""
    hashes = {str(p): file_sha256(p) for p in (inputs or {}).values()}
    return Provenance(
        tool_version=__version__,
        created_utc=datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        command=list(command if command is not None else sys.argv),
        inputs=hashes,
        libraries=_library_versions(),
    )


def with_provenance(model: M, provenance: Provenance) -> M:
    """Return a copy of ``model`` carrying ``provenance``."""
    return model.model_copy(update={"provenance": provenance})


def json_schema(kind: str, version: int | None = None) -> dict[str, Any]:
    """JSON Schema of an artefact kind (latest version by default)."""
    if kind not in SCHEMAS:
        raise InputError(f"unknown artefact kind {kind!r}; expected one of: "
                         f"{', '.join(SCHEMAS)}", where="schema")
    versions = SCHEMAS[kind]
    v = max(versions) if version is None else version
    return versions[v].model_json_schema(by_alias=True)
