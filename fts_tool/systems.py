"""Artefacts as linear systems: the bridge between :mod:`fts_tool.artefacts` and
:mod:`fts_tool.lti`.

``plant_tf`` and ``controller_tf`` give python-control transfer functions for users;
the ``*_model`` functions give :class:`fts_tool.lti.Tf` objects (with the plant's delay and
its numerically safe form) for the library.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ._args import expect_artefact
from .errors import InputError
from .lti import (
    ForceLoopPlant,
    RepetitiveFilters,
    SingleDof,
    Tf,
    check_interlacing,
    single_dof_plant,
)

if TYPE_CHECKING:
    import control

    from .artefacts.models import Controller, PhysicalParams, Plant, PlantModel

__all__ = [
    "plant_tf",
    "controller_tf",
    "model_tf",
    "one_channel",
    "plant_model",
    "feedback_model",
    "block_model",
    "force_loop_plant",
    "single_dof",
    "repetitive_filters",
    "repetitive_tf",
]


def model_tf(model: PlantModel) -> Tf:
    """A parametric plant model (rational, fts3 or zero-pole-gain) with its delay.

    Parameters
    ----------
    model : PlantModel
        The plant artefact's ``model``. When it has a ``zpk`` form, that form is used (its
        ``num``/``den`` are then for information only); otherwise ``num``/``den``, descending
        powers of s (for ``fts3`` they are derived from its Eq. 8 parameters).

    Returns
    -------
    Tf
        P(s), s in rad/s, SI units of the plant's signals, with the delay ``model.delay_s``
        (s; the hold's ``hold_delay_s`` included).
    """
    zpk = getattr(model, "zpk", None)
    if zpk is not None:
        zeros = np.asarray(zpk.zeros_re) + 1j * np.asarray(zpk.zeros_im)
        poles = np.asarray(zpk.poles_re) + 1j * np.asarray(zpk.poles_im)
        return Tf.from_zpk(zeros, poles, zpk.gain, model.delay_s)
    return Tf(np.asarray(model.num, float), np.asarray(model.den, float), model.delay_s)


def one_channel(plant: Plant, where: str = "${plant}") -> None:
    """An error naming the channels of a multi-channel plant, where one is needed.

    Parameters
    ----------
    plant : Plant
        A plant artefact.
    where : str
        What the message names as the plant (its file).

    Raises
    ------
    InputError
        ``plant`` has channels (multi-input identification): the message lists them and
        asks for one by ``${channel}``.
    InputTypeError
        ``plant`` is not a Plant (e.g. a path: load it first).
    """
    expect_artefact(plant, "plant")
    if plant.model is None and plant.channels:
        names = ", ".join(f"{c.output},{c.input}" for c in plant.channels[:9])
        raise InputError(f"the plant has {len(plant.channels)} channels ({names}"
                         + (" ..." if len(plant.channels) > 9 else "") + "): a design takes one",
                         where=where, hint="name it with ${channel}")


def plant_model(plant: Plant) -> Tf:
    """P(s) of a plant artefact (delay included); an error if it has no parametric model.

    Parameters
    ----------
    plant : Plant
        A single-channel plant artefact with a ``model`` (rational, fts3 or zero-pole-gain).

    Returns
    -------
    Tf
        The model with its delay ``model.delay_s`` (s); s in rad/s, SI units of the plant's
        signals.

    Raises
    ------
    InputError
        The plant has several channels, or only a measured FRF or physical parameters.
    """
    one_channel(plant)
    if plant.model is None:
        found = "'frf'" if plant.frf is not None else "'physical'"
        raise InputError(f"expected a parametric 'model' in the plant, found only {found}",
                         where="${plant}", hint="set ${use_frf} to work on the measured FRF")
    return model_tf(plant.model)


def block_model(block: Any) -> Tf:
    """Any artefact block with ``num``/``den`` lists as a delay-free :class:`Tf`.

    Parameters
    ----------
    block : Any
        An object with ``num`` and ``den`` sequences of float, descending powers of s (a
        controller artefact's ``feedback``, ``feedforward``, or its DOB's ``q`` or
        ``q_inverse_plant``).

    Returns
    -------
    Tf
        num(s)/den(s) with no delay.
    """
    return Tf(np.asarray(block.num, float), np.asarray(block.den, float))


def feedback_model(controller: Controller) -> Tf:
    """The feedback controller C(s) of a controller artefact.

    Parameters
    ----------
    controller : Controller
        A controller artefact; its ``feedback`` block is used (a DOB, feedforward or
        discrete blocks are not included).

    Returns
    -------
    Tf
        The continuous, delay-free C(s), plant input units per plant output unit (e.g. V/m).
    """
    return block_model(controller.feedback)


def plant_tf(plant: Plant) -> control.TransferFunction:
    """Delay-free part of the plant model as ``control.TransferFunction``.

    The delay (``plant.model.delay_s``) is not included; combine it with ``control.pade`` if a
    rational approximation is needed.

    Parameters
    ----------
    plant : Plant
        A single-channel plant artefact with a parametric ``model``.

    Returns
    -------
    control.TransferFunction
        Continuous-time P(s) without its delay (s in rad/s, SI units).

    Raises
    ------
    InputError
        As :func:`plant_model`: no parametric model, or several channels.
    """
    return plant_model(plant).to_control()


def controller_tf(controller: Controller) -> control.TransferFunction:
    """Feedback controller C(s) as ``control.TransferFunction``.

    Parameters
    ----------
    controller : Controller
        A controller artefact; its ``feedback`` block (num/den in descending powers of s) is
        used.

    Returns
    -------
    control.TransferFunction
        Continuous-time C(s), plant input units per plant output unit (e.g. V/m).

    Raises
    ------
    InputTypeError
        ``controller`` is not a Controller (e.g. a path or a Plant).
    """
    expect_artefact(controller, "controller")
    return feedback_model(controller).to_control()


def single_dof(p: PhysicalParams) -> SingleDof:
    """The artefact's physical parameters as :class:`fts_tool.lti.SingleDof`.

    Parameters
    ----------
    p : PhysicalParams
        The plant artefact's ``physical`` section (IFF paper Sec. 2).

    Returns
    -------
    SingleDof
        Mass (kg), flexure and actuator stiffness (N/m), damping (N s/m).
    """
    return SingleDof(p.mass_kg, p.flexure_stiffness_n_per_m, p.actuator_stiffness_n_per_m,
                     p.damping_n_s_per_m)


def force_loop_plant(plant: Plant) -> ForceLoopPlant:
    """Position and force channels of an IFF plant (physical, or model + force_model).

    Physical parameters, when present, take precedence (the single-DOF plant of
    :func:`fts_tool.lti.single_dof_plant`); otherwise the position ``model`` and the
    collocated ``force_model``, whose zeros and poles must interlace.

    Parameters
    ----------
    plant : Plant
        A plant artefact with ``physical`` parameters, or both ``model`` and ``force_model``.

    Returns
    -------
    ForceLoopPlant
        The position channel G_d and the collocated force channel G_f, sharing the input;
        ``physical`` set only when it came from physical parameters.

    Raises
    ------
    InputError
        No physical parameters and not both models; either model has a non-zero delay; or
        the force channel's zeros and poles do not interlace
        (:func:`fts_tool.lti.check_interlacing`).
    """
    if plant.physical is not None:
        return single_dof_plant(single_dof(plant.physical))
    if plant.model is None or plant.force_model is None:
        raise InputError("the IFF strategy needs 'physical' parameters, or both 'model' "
                         "(position) and 'force_model' (collocated force)", where="${plant}")
    if plant.model.delay_s or plant.force_model.delay_s:
        raise InputError("IFF design needs delay-free models",
                         where="${plant}: model.delay_s")
    frc = model_tf(plant.force_model)
    check_interlacing(frc)
    return ForceLoopPlant(model_tf(plant.model), frc)


def repetitive_filters(controller: Controller) -> RepetitiveFilters:
    """The plug-in repetitive controller of a controller artefact as
    :class:`fts_tool.lti.RepetitiveFilters` (an error if it has none).

    Parameters
    ----------
    controller : Controller
        A controller artefact with a ``repetitive`` design and ``discrete`` blocks (whose
        ``sample_rate_hz`` is the repetitive controller's rate).

    Returns
    -------
    RepetitiveFilters
        The sample rate (Hz), period N (samples), Q, interpolation and learning taps, the
        learning filter's lead (samples) and gain k.

    Raises
    ------
    InputError
        The controller has no ``repetitive`` design or no ``discrete`` blocks.
    InputTypeError
        ``controller`` is not a Controller.
    """
    expect_artefact(controller, "controller")
    rc = controller.repetitive
    if rc is None or controller.discrete is None:
        raise InputError("expected a repetitive controller ('repetitive') and discrete blocks",
                         where="${controller}")
    return RepetitiveFilters(float(controller.discrete.sample_rate_hz), rc.period_samples,
                             np.asarray(rc.q_taps, float),
                             np.asarray(rc.interpolation_taps, float),
                             np.asarray(rc.learning_taps, float), rc.learning_lead_samples,
                             rc.learning_gain)


def repetitive_tf(controller: Controller) -> control.TransferFunction:
    """The plug-in repetitive controller as a discrete ``control.TransferFunction``.

    W(z) = k L G / (1 - G) maps the measured error e = r - y to the correction w added to the
    reference; ``dt`` is the sample period and the order is about N, the period in samples.

    Parameters
    ----------
    controller : Controller
        A controller artefact with a ``repetitive`` design and ``discrete`` blocks.

    Returns
    -------
    control.TransferFunction
        W(z) with ``dt = 1 / sample_rate_hz`` (s).

    Raises
    ------
    InputError
        The controller has no repetitive design or no discrete blocks.
    """
    import control

    w = repetitive_filters(controller).transfer()
    return control.tf(w.num, w.den, w.dt)
