"""Simulation on arrays: hysteresis, reference scenarios, sampled closed loops, excitations.

Imports nothing from fts but :mod:`fts_tool.errors` and :mod:`fts_tool.units`: plants arrive as
discrete state spaces and controllers as z-domain coefficients.
"""

from .excite import chirp, multisine
from .hysteresis import BoucWen, calibrate_bouc_wen, hysteresis_strength
from .periodic import (
    PERIODIC,
    PeriodicScenario,
    RepetitiveLoop,
    harmonic_reference,
    make_periodic_scenario,
)
from .scenarios import SCENARIOS, Scenario, make_scenario
from .simulate import (
    Corrector,
    DiscreteFilter,
    DiscretePlant,
    SimResult,
    simulate_iff,
    simulate_pid,
    stack_plants,
)
from .surface import PolarMap, Surface, SurfaceTerm, tool_path

__all__ = ["chirp", "multisine", "BoucWen", "calibrate_bouc_wen", "hysteresis_strength",
           "SCENARIOS", "Scenario", "make_scenario", "DiscreteFilter", "DiscretePlant",
           "SimResult", "simulate_iff", "simulate_pid", "stack_plants", "PERIODIC",
           "PeriodicScenario", "RepetitiveLoop", "harmonic_reference", "make_periodic_scenario",
           "Corrector", "Surface", "SurfaceTerm", "PolarMap", "tool_path"]
