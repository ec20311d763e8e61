"""Which loop runs: the sample rate, the computation delay, the hold already in the model, and
the discrete blocks, resolved once from the options and the controller artefact.

Precedence (issue 15): an explicit option, else the controller's design record (the loop it
was designed for), else its specs, else a stated default. The discrete blocks are the ones
the controller exports; a rate other than theirs is refused (they would not be the blocks that
run). A controller without discrete blocks (a hand-written C(s)) is discretised with Tustin at
the resolved rate, and the report says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..artefacts import Controller, DiscreteBlock, PidSpecs
from ..errors import InputError
from ..lti import DTf, SosDTf, Tf, discretize
from ..systems import block_model, feedback_model
from .common import VerifyOptions

__all__ = ["LoopSettings", "resolve_loop", "DEFAULT_SAMPLE_RATE_HZ", "hold_delay_for",
           "plant_delay_after_hold", "exported_block"]

DEFAULT_SAMPLE_RATE_HZ = 50e3


@dataclass(frozen=True)
class LoopSettings:
    """The sampled loop every analysis and simulation of a verification uses.

    Attributes
    ----------
    sample_rate_hz : float
        Rate of the sampled loop, Hz.
    computation_delay_samples : int
        m: the command computed from sample k is applied at sample k + m.
    hold_delay_s : float
        Delay the plant model already carries for the hold it was identified through, s.
    blocks : dict of str to DTf
        The discrete blocks that run ("feedback", "dob_q", "dob_q_inverse_plant",
        "feedforward", "iff").
    continuous : dict of str to Tf
        The continuous blocks they were designed as (for the continuous design loop).
    notes : list of str
        What was assumed (reported as warnings).
    hold_from : str
        Where ``hold_delay_s`` came from (the option or the controller's design record), for
        messages.
    """

    sample_rate_hz: float
    computation_delay_samples: int
    hold_delay_s: float
    blocks: dict[str, DTf]
    continuous: dict[str, Tf]
    notes: list[str] = field(default_factory=list)
    hold_from: str = "${hold_delay_s}"

    @property
    def dt(self) -> float:
        """Sample period, s."""
        return 1.0 / self.sample_rate_hz


def _continuous_blocks(c: Controller) -> dict[str, Tf]:
    out = {"feedback": feedback_model(c)}
    if c.dob is not None:
        out["dob_q"] = block_model(c.dob.q)
        out["dob_q_inverse_plant"] = block_model(c.dob.q_inverse_plant)
    if c.feedforward is not None:
        out["feedforward"] = block_model(c.feedforward)
    return out


def _rate(c: Controller, opts: VerifyOptions, notes: list[str]) -> float:
    given = opts.sample_rate_hz
    if c.discrete is not None:
        fs = float(c.discrete.sample_rate_hz)
        if given is not None and not math.isclose(given, fs, rel_tol=1e-9):
            raise InputError(f"expected the rate of the controller's discrete blocks, "
                             f"{fs:g} Hz, found {given:g} Hz: the exported blocks run at "
                             "their own rate", where="${sample_rate_hz}",
                             hint="re-tune the controller at that rate")
        return fs
    if given is not None:
        return float(given)
    if c.specs is not None:
        notes.append(f"the controller has no discrete blocks: its continuous blocks were "
                     f"discretised (Tustin) at its specs' {c.specs.sample_rate_hz:g} Hz")
        return float(c.specs.sample_rate_hz)
    notes.append(f"the controller has no discrete blocks and no sample rate: its continuous "
                 f"blocks were discretised (Tustin) at {DEFAULT_SAMPLE_RATE_HZ:g} Hz; give the "
                 "rate it runs at (sample_rate_hz)")
    return DEFAULT_SAMPLE_RATE_HZ


def _delay_samples(c: Controller, opts: VerifyOptions) -> int:
    if opts.computation_delay_samples is not None:
        return int(opts.computation_delay_samples)
    if c.design is not None:
        return int(c.design.computation_delay_samples)
    if isinstance(c.specs, PidSpecs):
        return int(c.specs.computation_delay_samples)
    return 0


def hold_delay_for(c: Controller, opts: VerifyOptions) -> float:
    """The hold delay: the option, else the controller's design record, else 0.

    Parameters
    ----------
    c : Controller
        The controller; ``c.design.hold_delay_s`` is the first default.
    opts : VerifyOptions
        ``hold_delay_s`` (s); None for the default.

    Returns
    -------
    float
        The delay the plant model already carries for the hold it was identified through, s.
    """
    if opts.hold_delay_s is not None:
        return float(opts.hold_delay_s)
    if c.design is not None:
        return float(c.design.hold_delay_s)
    return 0.0


def _as_dtf(num: list[float], den: list[float], dt: float) -> DTf:
    d = np.asarray(den, float)
    return DTf(np.asarray(num, float) / d[0], d / d[0], dt)


SECTIONS_RTOL = 1e-6  # num/den and second-order sections of one block agree this well


def exported_block(name: str, block: DiscreteBlock, dt: float, notes: list[str]) -> DTf:
    """A discrete block as it runs: its second-order sections (what the exported C header
    and the simulation run), else (none given) its num/den. A num/den that departs from
    the sections is said in ``notes``: an expanded polynomial of high order with roots
    clustered near z = 1 does not hold them in double precision (and before issue 29 a
    strictly proper block's sections were one sample early).

    The two are compared at 400 log-spaced frequencies from 1e-5 to 0.4999 of the sample rate;
    a relative difference above :data:`SECTIONS_RTOL` adds the note.

    Parameters
    ----------
    name : str
        The block's name (``"feedback"``, ``"dob_q"``, ...), for the note.
    block : DiscreteBlock
        The exported block: ``num``/``den`` (descending powers of z, normalised here by the
        leading denominator coefficient) and optional ``sos``.
    dt : float
        Sample period, s.
    notes : list of str
        Appended to in place when num/den and sections disagree.

    Returns
    -------
    DTf
        The sections (an :class:`~fts_tool.lti.SosDTf`) when the block has them, else the
        normalised num/den.
    """
    poly = _as_dtf(block.num, block.den, dt)
    if not block.sos:
        return poly
    sections = SosDTf.from_sections(block.sos, dt)
    w = 2 * np.pi * np.geomspace(1e-5, 0.4999, 400) / dt
    ref = sections.response(w)
    with np.errstate(all="ignore"):
        rel = np.abs(poly.response(w) - ref) / np.maximum(np.abs(ref), 1e-300)
    rel = np.where(np.isfinite(rel), rel, np.inf)
    if np.max(rel) > SECTIONS_RTOL:
        i = int(np.argmax(rel))
        notes.append(f"block '{name}': its num/den differ from its second-order sections by "
                     f"{100 * min(rel[i], 1e6):.3g} % at {w[i] / (2 * np.pi):.4g} Hz; the "
                     "sections (what the exported C header runs) are what is verified and "
                     "simulated")
    return sections


def _discretised(t: Tf, fs: float) -> DTf:
    """Tustin; a static gain stays a static gain (``discretize`` returns it as (z-1)/(z-1),
    whose cancelled pole at z = 1 would count as an integrator)."""
    if t.num.size == 1 and t.den.size == 1:
        return DTf(np.array([t.num[0] / t.den[0]]), np.ones(1), 1.0 / fs)
    return discretize(t, fs, "tustin")


def resolve_loop(c: Controller, opts: VerifyOptions) -> LoopSettings:
    """The :class:`LoopSettings` of ``c`` under ``opts`` (see the module docstring).

    Parameters
    ----------
    c : Controller
        The controller artefact: discrete blocks, design record, specs, continuous blocks.
    opts : VerifyOptions
        ``sample_rate_hz``, ``computation_delay_samples`` and ``hold_delay_s``; each None for
        the controller's (design record, else specs, else the default).

    Returns
    -------
    LoopSettings
        Rate (Hz), computation delay (samples), hold delay (s) and where it came from, the
        discrete blocks that run (exported, or Tustin at the rate when the controller has
        none), the continuous blocks (only the feedback for IFF) and the notes on what was
        assumed.

    Raises
    ------
    InputError
        ``opts.sample_rate_hz`` differs from the rate of the controller's discrete blocks, or
        the discrete blocks lack one of the controller's DOB or feedforward blocks.
    """
    notes: list[str] = []
    fs = _rate(c, opts, notes)
    cont = _continuous_blocks(c) if c.strategy != "iff" else {"feedback": feedback_model(c)}
    if c.discrete is not None:
        blocks = {k: exported_block(k, b, 1.0 / fs, notes)
                  for k, b in c.discrete.blocks.items()}
    else:
        blocks = {k: _discretised(t, fs) for k, t in cont.items()}
    missing = {"dob_q", "dob_q_inverse_plant", "feedforward"} & set(cont) - set(blocks)
    if missing:
        raise InputError(f"expected discrete blocks for every block of the controller, "
                         f"found none for {sorted(missing)}", where="${controller}: discrete")
    hold_from = ("${controller}: design.hold_delay_s"
                 if opts.hold_delay_s is None and c.design is not None else "${hold_delay_s}")
    return LoopSettings(fs, _delay_samples(c, opts), hold_delay_for(c, opts), blocks, cont,
                        notes, hold_from)


def plant_delay_after_hold(model: Tf, hold_delay_s: float,
                           where: str = "${hold_delay_s}") -> float:
    """The plant delay the exact hold adds to: the model's delay minus the hold delay
    (``where`` names where the hold delay came from).

    Parameters
    ----------
    model : Tf
        The plant's continuous model, with its delay (``delay_s``, s).
    hold_delay_s : float
        The delay the model carries for the hold it was identified through, s.
    where : str
        The error's ``where`` (the option, or the controller's design record).

    Returns
    -------
    float
        model.delay_s - hold_delay_s, s, clipped at 0 (a rounding below zero).

    Raises
    ------
    InputError
        The hold delay exceeds the model's delay by more than 1e-12 max(1, hold_delay_s) s.
    """
    rest = model.delay_s - hold_delay_s
    if rest < -1e-12 * max(1.0, hold_delay_s):
        raise InputError(f"expected a hold delay no larger than the plant's delay "
                         f"{model.delay_s:.4g} s, found {hold_delay_s:.4g} s", where=where,
                         hint="set ${hold_delay_s} to 0 when the plant's model holds no hold "
                         "delay (it was not identified from sampled data)")
    return max(rest, 0.0)
