"""The linear-systems kernel: transfer functions, grids, margins, discretisation, sampled loops.

Everything here takes and returns arrays and :class:`Tf` objects (SI units, rad/s where a name
says ``omega`` or ``_rad_s``, Hz where it says ``_hz``); it imports nothing from fts but
:mod:`fts_tool.errors` and :mod:`fts_tool.units`.
"""

from .discrete import METHODS, DTf, SosDTf, StateSpace, c2d_ss, discretize, realise, sos
from .grid import frequency_grid
from .iff import (
    ForceLoopPlant,
    SingleDof,
    check_interlacing,
    damped_plant,
    damping_loop_poles,
    damping_loop_poles_batch,
    damping_loop_poly,
    first_mode_damping,
    single_dof_plant,
)
from .loops import (
    InputLoop,
    LoopResult,
    LoopSpecs,
    PlantView,
    Violation,
    analyse_loop,
    controller_as_run,
    input_loop_controller,
    nyquist_count,
)
from .margins import Margins, bandwidth_hz, loop_margins, nyquist_unstable_closed_loop_poles
from .repetitive import (
    RepetitiveFilters,
    fir_response,
    lagrange_fractional_delay,
    tracking_closed_loop,
)
from .sampled import (
    TustinDTf,
    ZohPlant,
    closed_loop_eigenvalues,
    frf_zoh,
    loop_response,
    tustin_dtf,
    tustin_s,
    zoh_plant,
)
from .tf import (
    Tf,
    butterworth,
    closed_loop_den,
    is_hurwitz,
    origin_poles,
    poly_add,
    poly_mul,
    rhp_poles,
    roots,
    trim,
)

__all__ = [
    "METHODS", "DTf", "SosDTf", "StateSpace", "c2d_ss", "discretize", "realise", "sos",
    "frequency_grid",
    "ForceLoopPlant", "SingleDof", "check_interlacing", "damped_plant", "damping_loop_poles",
    "damping_loop_poles_batch", "damping_loop_poly", "first_mode_damping", "single_dof_plant",
    "InputLoop", "LoopResult", "LoopSpecs", "PlantView", "Violation", "analyse_loop",
    "controller_as_run",
    "input_loop_controller", "nyquist_count",
    "TustinDTf", "ZohPlant", "closed_loop_eigenvalues", "frf_zoh", "loop_response",
    "tustin_dtf", "tustin_s", "zoh_plant",
    "RepetitiveFilters", "fir_response", "lagrange_fractional_delay", "tracking_closed_loop",
    "Margins", "bandwidth_hz", "loop_margins", "nyquist_unstable_closed_loop_poles",
    "Tf", "butterworth", "closed_loop_den", "is_hurwitz", "origin_poles", "poly_add",
    "poly_mul", "rhp_poles", "roots", "trim",
]
