"""fts: design, identify, tune and verify piezo-actuated fast tool servos.

The public API (see ``docs/api.md``)::

    import fts_tool as fts

    data = fts.read_measurement("sweep.csv", output_unit="um")   # SI inside
    plant = fts.identify(data).artefact                           # fts.plant
    design = fts.tune_pid(plant, crossover_hz=500)                # .artefact: fts.controller
    result = fts.check(plant, design.artefact)                    # .artefact: fts.report
    fts.save_artefact(result.artefact, "report.json")

Names load on first use (numpy, scipy, python-control and cvxpy are heavy), so
``import fts_tool`` and the command line's start-up stay fast; type checkers and IDEs see the
eager imports below.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import DISTRIBUTION, __version__

if TYPE_CHECKING:
    from .artefacts import (
        Controller,
        Mechanism,
        Plant,
        Report,
        load_artefact,
        parse_artefact,
        save_artefact,
    )
    from .errors import (
        FtsError,
        InfeasibleError,
        InputError,
        InputTypeError,
        SchemaError,
        SolverError,
    )
    from .ident.identify import IdentifyOptions, IdentifyResult, identify
    from .interop import (
        LoopSystems,
        controller_blocks,
        frf_frd,
        loop_systems,
        margins_grid,
        sampled_plant,
    )
    from .io import FrfTable, TimeSeries, read_measurement
    from .lti import Margins, Tf, loop_margins
    from .mechanism.optimize import OptimizeConfig, load_config
    from .mechanism.run import OptimizeRun, optimize
    from .systems import controller_tf, plant_model, plant_tf, repetitive_tf
    from .tuning.iff import IffResult, tune_iff
    from .tuning.pid import PidDesign, tune_pid
    from .tuning.repetitive import RepetitiveOptions, RepetitiveResult, design_repetitive
    from .verify.common import VerifyOptions, VerifyResult
    from .verify.requirements import Requirements, load_requirements
    from .verify.run import check

# public name -> module that defines it
_LAZY = {
    "Controller": "fts_tool.artefacts",
    "Mechanism": "fts_tool.artefacts",
    "Plant": "fts_tool.artefacts",
    "Report": "fts_tool.artefacts",
    "load_artefact": "fts_tool.artefacts",
    "parse_artefact": "fts_tool.artefacts",
    "save_artefact": "fts_tool.artefacts",
    "FtsError": "fts_tool.errors",
    "InfeasibleError": "fts_tool.errors",
    "InputError": "fts_tool.errors",
    "InputTypeError": "fts_tool.errors",
    "SchemaError": "fts_tool.errors",
    "SolverError": "fts_tool.errors",
    "IdentifyOptions": "fts_tool.ident.identify",
    "IdentifyResult": "fts_tool.ident.identify",
    "identify": "fts_tool.ident.identify",
    "LoopSystems": "fts_tool.interop",
    "controller_blocks": "fts_tool.interop",
    "frf_frd": "fts_tool.interop",
    "loop_systems": "fts_tool.interop",
    "margins_grid": "fts_tool.interop",
    "sampled_plant": "fts_tool.interop",
    "FrfTable": "fts_tool.io",
    "TimeSeries": "fts_tool.io",
    "read_measurement": "fts_tool.io",
    "Margins": "fts_tool.lti",
    "Tf": "fts_tool.lti",
    "loop_margins": "fts_tool.lti",
    "OptimizeConfig": "fts_tool.mechanism.optimize",
    "load_config": "fts_tool.mechanism.optimize",
    "OptimizeRun": "fts_tool.mechanism.run",
    "optimize": "fts_tool.mechanism.run",
    "controller_tf": "fts_tool.systems",
    "plant_model": "fts_tool.systems",
    "plant_tf": "fts_tool.systems",
    "repetitive_tf": "fts_tool.systems",
    "IffResult": "fts_tool.tuning.iff",
    "tune_iff": "fts_tool.tuning.iff",
    "PidDesign": "fts_tool.tuning.pid",
    "tune_pid": "fts_tool.tuning.pid",
    "RepetitiveOptions": "fts_tool.tuning.repetitive",
    "RepetitiveResult": "fts_tool.tuning.repetitive",
    "design_repetitive": "fts_tool.tuning.repetitive",
    "VerifyOptions": "fts_tool.verify.common",
    "VerifyResult": "fts_tool.verify.common",
    "Requirements": "fts_tool.verify.requirements",
    "load_requirements": "fts_tool.verify.requirements",
    "check": "fts_tool.verify.run",
}

__all__ = ["__version__", "DISTRIBUTION", "Controller", "Mechanism", "Plant", "Report",
          "load_artefact", "parse_artefact", "save_artefact", "FtsError", "InfeasibleError",
          "InputError", "InputTypeError", "SchemaError", "SolverError", "IdentifyOptions",
          "IdentifyResult", "identify", "FrfTable", "TimeSeries", "read_measurement", "Margins",
          "Tf", "loop_margins", "OptimizeConfig", "load_config", "OptimizeRun", "optimize",
          "controller_tf", "plant_model", "plant_tf", "IffResult", "tune_iff", "PidDesign",
          "tune_pid", "VerifyOptions", "VerifyResult", "Requirements", "load_requirements",
          "check", "repetitive_tf", "RepetitiveOptions", "RepetitiveResult",
          "design_repetitive", "LoopSystems", "controller_blocks", "frf_frd", "loop_systems",
          "margins_grid", "sampled_plant"]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'fts_tool' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later lookups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
