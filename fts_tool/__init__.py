"""fts: design, identify, tune and verify piezo-actuated fast tool servos.

The public API is importable from here; heavy modules (numpy, scipy, control, cvxpy) load only
when one of their names is first used, so ``import fts_tool`` and ``fts --help`` stay fast.
"""

from __future__ import annotations

import importlib
from typing import Any

from ._version import __version__

# public name -> module that defines it
_LAZY = {
    "load_artefact": "fts_tool.artefacts",
    "save_artefact": "fts_tool.artefacts",
    "Plant": "fts_tool.artefacts",
    "Controller": "fts_tool.artefacts",
    "Report": "fts_tool.artefacts",
    "plant_tf": "fts_tool.systems",
    "controller_tf": "fts_tool.systems",
    "tune_pid": "fts_tool.tuning.pid",
    "tune_iff": "fts_tool.tuning.iff",
    "loop_margins": "fts_tool.verify.margins",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'fts_tool' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
