"""The loop fts checks, as python-control objects.

``fts verify`` checks the loop that runs: the exact zero-order-hold equivalent of the plant
with its delay, the discrete blocks the controller exports (second-order sections where it
has them), and the computation delay z^-m (:mod:`fts_tool.lti.sampled`). The functions here
build that same loop from the same pieces as ``control.StateSpace`` systems with ``dt`` = the
sample period, so a python-control user analyses what fts analysed, not the continuous
``controller_tf * plant_tf`` (which leaves out the delay, the hold and the sampling):

- :func:`sampled_plant`: P_d(z) z^-m, exact (the plant's delay d T + theta is z^-d times the
  modified z-transform of its fraction theta; no Pade, no aliasing sum);
- :func:`controller_blocks`: the discrete feedback, DOB (Q, Q/P_m) and feedforward blocks;
- :func:`loop_systems`: the open loop, the loop broken at the plant input with the DOB and
  the closed loops r -> y of every configuration (``pid``, ``pid+ff``, ``pid+ff+dob``);
- :func:`frf_frd`: a measured FRF as ``control.FrequencyResponseData``.

Margins of a sampled loop from python-control agree with fts's when the crossings are found
on the loop's frequency response (``control.stability_margins`` of ``control.frd(L, omega)``
on a grid that resolves the plant's modes, :func:`margins_grid`); its default ``poly`` method
for a discrete system roots polynomials in z whose SI coefficients it cannot hold
(docs/api.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ._args import (
    checked_fields,
    expect_artefact,
    finite_number,
    whole_number,
)
from .errors import InputError
from .lti import DTf, StateSpace, frequency_grid, zoh_plant
from .lti.sampled import dtf_state_space, zoh_state_space
from .systems import plant_model
from .units import hz_to_rad_s

if TYPE_CHECKING:
    import control

    from .artefacts import Controller, Plant

__all__ = ["LoopSystems", "sampled_plant", "controller_blocks", "loop_systems", "frf_frd",
           "margins_grid"]

Array = NDArray[np.float64]


def _ss(a: Array, b: Array, c: Array, d: float, dt: float) -> control.StateSpace:
    """A SISO ``control.StateSpace`` from fts's vector B, C (a static gain keeps no state)."""
    import control

    n = a.shape[0]
    if n == 0:
        return control.ss([], [], [], [[d]], dt)
    return control.ss(a, b.reshape(n, 1), c.reshape(1, n), [[d]], dt)


def _delay_line(m: int, dt: float) -> control.StateSpace:
    """z^-m as m states (the identity for m = 0)."""
    a = np.eye(m, k=-1)
    b = np.zeros(m)
    c = np.zeros(m)
    if m:
        b[0], c[-1] = 1.0, 1.0
    return _ss(a, b, c, 0.0 if m else 1.0, dt)


def sampled_plant(plant: Plant, sample_rate_hz: float, *, hold_delay_s: float = 0.0,
                  computation_delay_samples: int = 0) -> control.StateSpace:
    """The plant as a sampled loop sees it: the exact ZOH equivalent of P(s) e^{-s tau},
    times z^-m.

    Parameters
    ----------
    plant : Plant
        A plant artefact with a parametric model (its ``delay_s`` included).
    sample_rate_hz : float
        Rate of the loop, Hz.
    hold_delay_s : float
        Delay the model already carries for the hold it was identified through, s (removed
        before the exact hold adds its own; a controller's ``design.hold_delay_s``).
    computation_delay_samples : int
        m: the command computed from sample k is applied at sample k + m.

    Returns
    -------
    control.StateSpace
        Discrete (``dt`` = 1/``sample_rate_hz``), input in the plant's input unit, output in
        its output unit (SI). States: the plant's, its delay line, then m delay states. Its
        response equals fts's :meth:`fts_tool.lti.ZohPlant.response` times e^{-j omega m T}.

    Raises
    ------
    InputError
        No parametric model, a non-positive rate, a negative hold delay or one larger than
        the plant's delay, or a ``computation_delay_samples`` that is not a whole number
        >= 0.
    """
    import control

    from .verify.options import MAX_DELAY_SAMPLES

    model = plant_model(plant)
    sample_rate_hz = finite_number(sample_rate_hz, "sample_rate_hz", unit="Hz")
    computation_delay_samples = whole_number(computation_delay_samples,
                                             "computation_delay_samples", lo=0,
                                             hi=MAX_DELAY_SAMPLES, what="samples")
    hold_delay_s = finite_number(hold_delay_s, "hold_delay_s", minimum=0.0, unit="s")
    rest = model.delay_s - hold_delay_s
    if rest < -1e-12 * max(1.0, hold_delay_s):
        raise InputError(f"expected a hold delay no larger than the plant's delay "
                         f"{model.delay_s:.4g} s, found {hold_delay_s:.4g} s",
                         where="${hold_delay_s}")
    zp = zoh_plant(model, sample_rate_hz, max(rest, 0.0))
    a, b, c, d = zoh_state_space(zp)
    p = _ss(a, b, c, d, zp.dt)
    if computation_delay_samples:
        p = control.series(_delay_line(computation_delay_samples, zp.dt), p)
    return p


def _loop_options(**given: Any) -> Any:
    """The loop options as ``fts verify`` takes them, checked as it checks them (kinds,
    then ranges)."""
    from .verify.common import VerifyOptions
    from .verify.options import validate_options

    opts = checked_fields(VerifyOptions(**given))
    validate_options(opts)
    return opts


def _block_ss(block: DTf) -> control.StateSpace:
    """A discrete block through its own realisation (its sections' for a SosDTf, never the
    expanded polynomial)."""
    s: StateSpace = dtf_state_space(block)
    return _ss(s.A, s.B, s.C, s.D, block.dt)


def controller_blocks(controller: Controller, *, sample_rate_hz: float | None = None
                      ) -> dict[str, control.StateSpace]:
    """The discrete blocks of a controller as fts verifies and simulates them.

    Parameters
    ----------
    controller : Controller
        A controller artefact. Its exported ``discrete`` blocks are taken as they run (second-
        order sections where given); without them its continuous blocks are discretised by
        Tustin at ``sample_rate_hz`` (else its specs' rate, else 50 kHz), as ``fts verify``.
    sample_rate_hz : float, optional
        Must equal the exported blocks' rate when the controller has them.

    Returns
    -------
    dict of str to control.StateSpace
        ``"feedback"`` (C, error -> command), and when present ``"dob_q"`` (Q),
        ``"dob_q_inverse_plant"`` (Q/P_m), ``"feedforward"`` (F, reference -> command),
        ``"iff"``; each discrete with ``dt`` = the sample period, in the plant's units.

    Raises
    ------
    InputError
        A rate that contradicts the exported blocks, or blocks missing for a part of the
        controller.
    """
    from .verify.sampling import resolve_loop

    expect_artefact(controller, "controller")
    loop = resolve_loop(controller, _loop_options(sample_rate_hz=sample_rate_hz))
    return {k: _block_ss(b) for k, b in loop.blocks.items()}


@dataclass(frozen=True)
class LoopSystems:
    """The sampled loop fts checks, as python-control systems (all discrete, ``dt`` = T).

    Attributes
    ----------
    plant : control.StateSpace
        P_d z^-m (:func:`sampled_plant`).
    blocks : dict of str to control.StateSpace
        The controller's discrete blocks (:func:`controller_blocks`).
    open_loop : control.StateSpace
        L = C P_d z^-m: the loop whose margins fts reports (``margins.loop`` of the report).
    input_loop : control.StateSpace or None
        With a DOB, the loop broken at the plant input, (C + Q/P_m) P_d z^-m / (1 - Q) (FTS
        paper Fig. 3; ``margins.dob_loop``); None without one.
    closed_loops : dict of str to control.StateSpace
        r -> y of every configuration: ``"pid"`` = L/(1 + L); ``"pid+ff"`` =
        (C + F) P/(1 + L); with the DOB ``"pid+ff+dob"`` (or ``"pid+dob"``) =
        (C + F) P/(1 - Q + P (C + Q/P_m)).
    sample_rate_hz : float
        The loop's rate, Hz (``dt`` = 1/``sample_rate_hz``).
    computation_delay_samples : int
        m: samples from measurement to the command's application.
    hold_delay_s : float
        The part of the plant model's delay that is the hold it was identified through, s
        (taken out before the exact hold adds its own).
    """

    plant: control.StateSpace
    blocks: dict[str, control.StateSpace]
    open_loop: control.StateSpace
    input_loop: control.StateSpace | None
    closed_loops: dict[str, control.StateSpace] = field(default_factory=dict)
    sample_rate_hz: float = 0.0
    computation_delay_samples: int = 0
    hold_delay_s: float = 0.0


def loop_systems(plant: Plant, controller: Controller, *, sample_rate_hz: float | None = None,
                 computation_delay_samples: int | None = None,
                 hold_delay_s: float | None = None) -> LoopSystems:
    """The open and closed loops ``fts verify`` checks, as python-control systems.

    Parameters
    ----------
    plant : Plant
        A plant artefact with a parametric model.
    controller : Controller
        A feedback (PID or custom) controller artefact.
    sample_rate_hz, computation_delay_samples, hold_delay_s : optional
        As :class:`fts_tool.VerifyOptions`: default the controller's own (its discrete
        blocks' rate, its design record's computation and hold delays).

    Returns
    -------
    LoopSystems

    Raises
    ------
    InputError
        As :func:`sampled_plant` and :func:`controller_blocks`.
    """
    import control

    from .verify.sampling import resolve_loop

    expect_artefact(plant, "plant")
    expect_artefact(controller, "controller")
    loop = resolve_loop(controller, _loop_options(
        sample_rate_hz=sample_rate_hz, computation_delay_samples=computation_delay_samples,
        hold_delay_s=hold_delay_s))
    p = sampled_plant(plant, loop.sample_rate_hz, hold_delay_s=loop.hold_delay_s,
                      computation_delay_samples=loop.computation_delay_samples)
    blocks = {k: _block_ss(b) for k, b in loop.blocks.items()}
    c = blocks["feedback"]
    open_loop = control.series(p, c)  # C then P: C P as a SISO product
    closed = {"pid": control.feedback(open_loop, 1)}
    f = blocks.get("feedforward")
    if f is not None:
        closed["pid+ff"] = control.series(control.parallel(c, f), control.feedback(p, c))
    input_loop = None
    if "dob_q" in blocks:
        q, qi = blocks["dob_q"], blocks["dob_q_inverse_plant"]
        one = _ss(np.zeros((0, 0)), np.zeros(0), np.zeros(0), 1.0, loop.dt)
        u = control.feedback(one, q, sign=1)  # u = v + Q u: 1/(1 - Q)
        k = control.parallel(c, qi)  # C + Q/P_m, on -y
        input_loop = control.series(u, p, k)
        ref = control.parallel(c, f) if f is not None else c
        name = "pid+ff+dob" if f is not None else "pid+dob"
        closed[name] = control.series(ref, control.feedback(control.series(u, p), k))
    return LoopSystems(p, blocks, open_loop, input_loop, closed, loop.sample_rate_hz,
                       loop.computation_delay_samples, loop.hold_delay_s)


def frf_frd(plant: Plant) -> control.FrequencyResponseData:
    """A plant's measured FRF as ``control.FrequencyResponseData``.

    Parameters
    ----------
    plant : Plant
        A plant artefact with an ``frf``.

    Returns
    -------
    control.FrequencyResponseData
        H on omega = 2 pi ``frf.freq_hz`` (rad/s), in the plant's SI units.

    Raises
    ------
    InputError
        The plant has no measured FRF, or is not a Plant.
    """
    import control

    expect_artefact(plant, "plant")
    if plant.frf is None:
        raise InputError("expected a measured 'frf' in the plant, found none", where="${plant}")
    f = np.asarray(plant.frf.freq_hz, float)
    h = np.asarray(plant.frf.re, float) + 1j * np.asarray(plant.frf.im, float)
    return control.frd(h, hz_to_rad_s(f))


def margins_grid(plant: Plant, sample_rate_hz: float, *, f_lo_hz: float = 1.0,
                 n: int = 4000, per_mode: int = 1000) -> Array:
    """A frequency grid (rad/s) for ``control.frd(L, omega)`` on which python-control's
    margins of a sampled loop match fts's: log-spaced from ``f_lo_hz`` to just below the
    Nyquist frequency, densified around the plant's lightly damped modes.

    Parameters
    ----------
    plant : Plant
        A plant artefact with a parametric model (its modes place the dense points).
    sample_rate_hz : float
        Rate of the loop, Hz.
    f_lo_hz : float
        Lowest frequency, Hz.
    n : int
        Number of log-spaced points.
    per_mode : int
        Points added across each lightly damped mode (:func:`fts_tool.lti.frequency_grid`);
        the defaults put python-control's GM and PM of the FTS paper's loop within 1e-10 of
        fts's.

    Returns
    -------
    (m,) ndarray, rad/s

    Raises
    ------
    InputError
        No parametric model.
    """
    top = 0.999 * sample_rate_hz / 2
    return frequency_grid(f_lo_hz, top, n, [plant_model(plant)], per_mode=per_mode)
