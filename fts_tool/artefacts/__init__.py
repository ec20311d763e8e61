"""Versioned JSON artefacts: models and the only JSON reader/writer of fts."""

from .io import (
    dumps_artefact,
    file_sha256,
    json_schema,
    load_artefact,
    make_provenance,
    parse_artefact,
    save_artefact,
    with_provenance,
    write_text_atomic,
)
from .models import (
    SCHEMAS,
    Controller,
    FrfData,
    Plant,
    PlantModel,
    Provenance,
    Report,
    SignalUnits,
    TransferFunctionData,
)

__all__ = [
    "SCHEMAS",
    "Controller",
    "FrfData",
    "Plant",
    "PlantModel",
    "Provenance",
    "Report",
    "SignalUnits",
    "TransferFunctionData",
    "dumps_artefact",
    "file_sha256",
    "json_schema",
    "load_artefact",
    "make_provenance",
    "parse_artefact",
    "save_artefact",
    "with_provenance",
    "write_text_atomic",
]
