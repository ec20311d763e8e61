"""Which artefact kinds and versions this fts reads and writes."""

from __future__ import annotations

from pydantic import BaseModel

from .controller import Controller
from .legacy import UPGRADES
from .mechanism import Mechanism
from .plant import Plant
from .report import Report

__all__ = ["SCHEMAS", "readable_versions"]

# kind -> (current version, model); older versions are read through legacy.UPGRADES
SCHEMAS: dict[str, tuple[int, type[BaseModel]]] = {
    "mechanism": (2, Mechanism),
    "plant": (3, Plant),
    "controller": (4, Controller),
    "report": (4, Report),
}


def readable_versions(kind: str) -> list[int]:
    """Every version of ``kind`` that loads (the current one and those with an upgrade).

    Parameters
    ----------
    kind : str
        A known artefact kind (a key of ``SCHEMAS``).

    Returns
    -------
    list of int
        The versions in increasing order, the current one last.

    Raises
    ------
    KeyError
        ``kind`` is not a known artefact kind.
    """
    current = SCHEMAS[kind][0]
    older = sorted(v for k, v in UPGRADES if k == kind)
    return [*older, current]
