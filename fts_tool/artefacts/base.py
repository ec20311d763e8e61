"""Base of every artefact model: frozen, closed (``extra="forbid"``), finite numbers only."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field
from pydantic.json_schema import JsonDict

__all__ = ["Frozen", "Artefact", "Provenance", "unit"]


class Frozen(BaseModel):
    """A frozen record that refuses unknown fields and non-finite numbers."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def unit(symbol: str) -> JsonDict:
    """``json_schema_extra`` declaring a field's unit in the JSON Schema.

    Parameters
    ----------
    symbol : str
        The unit's symbol as written in the schema, e.g. ``"Hz"``, ``"rad/s"``, ``"s"``.

    Returns
    -------
    JsonDict
        ``{"unit": symbol}``, to pass as ``Field(json_schema_extra=...)``; the field's schema then
        carries a ``"unit"`` key.
    """
    return {"unit": symbol}


class Provenance(Frozen):
    """Who made an artefact, from what, with which libraries."""

    tool: Literal["fts"] = "fts"
    tool_version: str
    created_utc: str
    command: list[str]
    inputs: dict[str, str] = Field(default_factory=dict, description="path -> sha256 hex digest")
    libraries: dict[str, str] = Field(default_factory=dict)


class Artefact(Frozen):
    """A top-level artefact: a ``schema`` tag (set by each subclass) and its provenance."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              populate_by_name=True)

    provenance: Provenance | None = None

    @property
    def schema_tag(self) -> str:
        """``fts.<kind>/<version>`` (the default of each subclass's ``schema`` field)."""
        return str(type(self).model_fields["schema_"].default)
