"""Plant artefacts as the loop sees them, with their specs and grids, for the design."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..artefacts import Plant
from ..errors import InfeasibleError, InputError
from ..lti import LoopSpecs, PlantView, Tf, frequency_grid, origin_poles, rhp_poles
from ..systems import one_channel, plant_model
from .design import DesignPlant

__all__ = ["LoopOptions", "design_plant", "plant_label", "frf_resolution_warnings",
           "unresolved_lines"]


@dataclass(frozen=True)
class LoopOptions:
    """Which loop the design is for.

    ``sample_rate_hz`` None is the continuous loop; otherwise the sampled loop with the exact
    ZOH plant, ``computation_delay_samples`` whole samples of delay and the model's
    ``hold_delay_s`` (delay due to the hold it was identified through) replaced by the exact
    hold. ``prewarp_hz`` is where the Tustin controller matches the continuous one.
    """

    sample_rate_hz: float | None
    computation_delay_samples: int = 0
    hold_delay_s: float = 0.0
    prewarp_hz: float | None = None
    grid_points: int = 4000
    use_frf: bool = False
    open_loop_integrators: int = 0
    open_loop_unstable_poles: int = 0


def plant_label(i: int, labels: Sequence[str] | None) -> str:
    """The name a plant goes by in messages and records.

    Parameters
    ----------
    i : int
        The plant's index in the set, from 0.
    labels : sequence of str, optional
        The labels given; None, or fewer than ``i + 1``: the default name.

    Returns
    -------
    str
        ``labels[i]``, else ``"plant {i + 1}"``.
    """
    return labels[i] if labels is not None and i < len(labels) else f"plant {i + 1}"


def _check_model(model: Tf, label: str) -> None:
    if not np.any(model.num) or not np.all(np.isfinite(model.num)):
        raise InputError("the plant has no frequency content (P(jw) = 0 or not finite)",
                         where=f"{label}: model.num")
    if rhp_poles(model.den):
        bad = model.poles[model.poles.real > 0]
        shown = ", ".join(f"{z:.4g}" for z in bad[:3])
        raise InputError(f"expected a plant without right-half-plane poles (integrators are "
                         f"fine), found poles {shown} rad/s", where=f"{label}: model.den")


def _model_grids(model: Tf, view: PlantView, crossover_hz: float, n: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    modes = [abs(r) / (2 * np.pi) for r in model.poles if r.imag > 0]
    f_lo = crossover_hz / 500.0
    f_hi = max(40.0 * crossover_hz, 6.0 * max(modes, default=0.0))
    design = view.grid(f_lo, f_hi, n, extra_hz=[crossover_hz])
    hi = design[-1] / (2 * np.pi) * (10.0 if not view.sampled else 1.0)
    check = frequency_grid(f_lo / 10, hi, 4 * n, [model], per_mode=2000,
                           extra_hz=[crossover_hz])
    return design, np.unique(np.concatenate([design, check]))


def _frf_grids(plant: Plant, crossover_hz: float, label: str
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    assert plant.frf is not None
    f = np.asarray(plant.frf.freq_hz)
    h = np.asarray(plant.frf.re) + 1j * np.asarray(plant.frf.im)
    if not f[0] < crossover_hz < f[-1]:
        raise InputError(f"expected the crossover inside the FRF's band {f[0]:g}-{f[-1]:g} Hz, "
                         f"found {crossover_hz:g} Hz", where="${crossover_hz}")
    if not np.all(np.isfinite(h)) or np.max(np.abs(h)) == 0.0:
        raise InputError("expected a finite, non-zero FRF", where=f"{label}: frf")
    w = 2 * np.pi * f
    mids = np.sqrt(w[:-1] * w[1:])
    return f, h, np.unique(np.concatenate([w, mids]))


def design_plant(plant: Plant, label: str, specs: LoopSpecs, opts: LoopOptions
                 ) -> DesignPlant:
    """One plant of the set as a :class:`DesignPlant`.

    With ``opts.use_frf`` the plant is its measured FRF (lines at or above 0.999 of the
    Nyquist frequency of a sampled loop dropped; a model, if any, informs only the grid and
    the stability count); the design grid is the FRF's lines, the check grid those lines and
    their geometric midpoints. Otherwise its parametric model, with a design grid from
    f_c/500 to max(40 f_c, 6 times the highest mode) (clipped below Nyquist) and a denser
    check grid reaching a decade lower (and a decade higher for a continuous loop).

    Parameters
    ----------
    plant : Plant
        A single-channel plant artefact.
    label : str
        Its name in messages (:func:`plant_label`).
    specs : LoopSpecs
        The loop's specs; ``crossover_hz`` must be set (it places the grids).
    opts : LoopOptions
        The loop (continuous or sampled, delays, pre-warp) and the design grid's size.

    Returns
    -------
    DesignPlant
        The plant's view, specs, design grid and check grid (rad/s), with
        ``opts.prewarp_hz``; its ``method`` is the default ``"tustin"`` (the caller sets it).

    Raises
    ------
    InputError
        The plant has several channels; ``use_frf`` without an FRF, or a crossover outside
        the FRF's band, or an FRF that is not finite or all zero, or with fewer than 2
        lines below 0.999 of the Nyquist frequency (sampled loop); no model without
        ``use_frf``; a model with no finite frequency content or with right-half-plane
        poles; a hold delay larger than the model's delay (sampled loop); a sampled model
        that cannot be built (:func:`fts_tool.lti.zoh_plant`); or an FRF's lowest lines off
        the declared integrators' asymptote (:func:`fts_tool.lti.check_frf_asymptote`).
    """
    assert specs.crossover_hz is not None
    fs, m = opts.sample_rate_hz, opts.computation_delay_samples
    one_channel(plant, label)
    if opts.use_frf:
        if plant.frf is None:
            raise InputError("${use_frf} given but the plant has no 'frf'", where=label)
        f, h, check = _frf_grids(plant, specs.crossover_hz, label)
        if fs is not None and f[-1] >= fs / 2:
            keep = f < 0.999 * fs / 2
            if np.count_nonzero(keep) < 2:  # nothing to design on (nor to interpolate)
                raise InputError(f"expected at least 2 FRF lines below 0.999 of the Nyquist "
                                 f"frequency {fs / 2:g} Hz of ${{sample_rate_hz}} {fs:g} Hz, "
                                 f"found {np.count_nonzero(keep)}", where=f"{label}: frf",
                                 hint="sample faster or measure the FRF at lower frequencies")
            f, h = f[keep], h[keep]
            check = check[check < 2 * np.pi * f[-1]]
        model = plant_model(plant) if plant.model is not None else None
        view = PlantView.of_frf(f, h, fs, m, integrators=opts.open_loop_integrators,
                                unstable_poles=opts.open_loop_unstable_poles, model=model)
        return DesignPlant(label, view, specs, 2 * np.pi * f, check, opts.prewarp_hz)
    if plant.model is None:
        raise InputError("expected a parametric 'model' in the plant (or design on its FRF "
                         "with ${use_frf})", where=label)
    model = plant_model(plant)
    _check_model(model, label)
    if fs is not None and opts.hold_delay_s > model.delay_s + 1e-15:
        raise InputError(f"expected a hold delay no larger than the model's delay "
                         f"{model.delay_s:g} s, found {opts.hold_delay_s:g} s",
                         where="${hold_delay_s}")
    view = PlantView.of_model(model, fs, m, opts.hold_delay_s)
    design, check = _model_grids(model, view, specs.crossover_hz, opts.grid_points)
    return DesignPlant(label, view, specs, design, check, opts.prewarp_hz)


def integrators(dp: DesignPlant) -> int:
    """Poles at the origin of the plant (from its model or as declared for an FRF).

    Parameters
    ----------
    dp : DesignPlant
        A plant of the design set.

    Returns
    -------
    int
        The model's poles at s = 0, or, for an FRF view or a view without a model, the
        view's declared ``integrators``.
    """
    v = dp.view
    return v.integrators if v.use_frf or v.model is None else origin_poles(v.model.den)


def low_frequency_sign(dp: DesignPlant) -> float:
    """The sign of the plant's gain at low frequency, its poles at the origin taken out:
    +1 or -1. A PID of positive gains stabilises only a plant of positive gain.

    The sign of Re(P(j w0) (j w0)^n) at the lowest design frequency w0, n =
    :func:`integrators` (a sampled view is read on its continuous model, without the hold's
    and the delays' phase, when it has one).

    Parameters
    ----------
    dp : DesignPlant
        A plant of the design set.

    Returns
    -------
    float
        -1.0 when that real part is negative, else +1.0.
    """
    v = dp.view
    w = np.array([float(dp.omega[0])])
    # a sampled view's response carries the hold's and the delays' phase: read the model
    source = v.model if v.sampled and v.model is not None else v
    h = complex(source.response(w)[0]) * (1j * w[0]) ** integrators(dp)
    return -1.0 if h.real < 0 else 1.0


FRF_STEP_DEG = 45.0  # a phase turn between adjacent lines beyond which a resonance is missed
FRF_UNRESOLVED_GAIN = 0.01  # |L| at such lines beyond which the missed peak can matter


def unresolved_lines(plant: Plant) -> list[tuple[int, float]]:
    """(index of the lower line, phase turn in deg) of every pair of adjacent FRF lines
    whose phase turns by more than :data:`FRF_STEP_DEG`, and by three times what the pairs
    around it turn: a resonance narrower than the line spacing, whose peak between them the
    FRF does not show (a delay turns the phase as fast between every pair, evenly).

    "Around" is the pairs two to four lines below and above (the pair's immediate
    neighbours are left out); with none around, the 45 deg turn alone decides.

    Parameters
    ----------
    plant : Plant
        A plant artefact; without an FRF there is nothing to find.

    Returns
    -------
    list of (int, float)
        The index i of the lower line (the pair is i, i + 1) and the absolute phase turn,
        deg, in increasing i; empty for no FRF or no such pair.
    """
    if plant.frf is None:
        return []
    h = np.asarray(plant.frf.re) + 1j * np.asarray(plant.frf.im)
    step = np.degrees(np.abs(np.angle(h[1:] / np.where(h[:-1] == 0, 1, h[:-1]))))
    out = []
    for i in np.flatnonzero(step > FRF_STEP_DEG):
        around = np.concatenate([step[max(0, i - 4):max(0, i - 1)], step[i + 2:i + 5]])
        if around.size == 0 or step[i] > 3 * float(np.median(around)):
            out.append((int(i), float(step[i])))
    return out


def frf_resolution_warnings(plant: Plant, label: str,
                            loop_at: Callable[[np.ndarray], np.ndarray] | None = None
                            ) -> list[str]:
    """An FRF-only plant whose phase turns by more than 45 deg between adjacent lines has a
    resonance narrower than its line spacing: how high it peaks between them is not
    measured. Where the designed loop's gain there (``loop_at``, a function of rad/s) is
    at least 0.01 (a missed 40 dB peak brings it to 1), no loop can be certified on the
    FRF: refused; elsewhere a warning.

    Parameters
    ----------
    plant : Plant
        A plant artefact; only an FRF-only plant (an FRF, no model) is checked.
    label : str
        The plant's name in the messages.
    loop_at : callable, optional
        The designed loop L as a function of an array of rad/s; None: no refusal, only the
        warning.

    Returns
    -------
    list of str
        One warning naming the pair of lines that turns the most, when there are
        unresolved pairs; empty otherwise (or for a plant with a model or no FRF).

    Raises
    ------
    InfeasibleError
        The loop gain at an unresolved resonance is not negligible.
    """
    if plant.frf is None or plant.model is not None:
        return []
    bad = unresolved_lines(plant)
    if not bad:
        return []
    f = np.asarray(plant.frf.freq_hz)
    if loop_at is not None:
        for i, step in bad:
            pair = f[[i, i + 1]]
            gain = float(np.max(np.abs(loop_at(2 * np.pi * pair))))
            if gain >= FRF_UNRESOLVED_GAIN:
                raise InfeasibleError(
                    f"the FRF's phase turns by {step:.0f} deg between its lines at "
                    f"{pair[0]:.4g} and {pair[1]:.4g} Hz, a resonance narrower than the line "
                    f"spacing, and the designed loop's gain there is {gain:.3g}: how high the "
                    "resonance peaks between the lines is not measured, so no loop can be "
                    "certified on this FRF", where=f"{label}: frf",
                    hint="measure more lines there (three or more per half-power band) or "
                         "give the plant a model")
    i, step = max(bad, key=lambda b: b[1])
    return [f"{label}: the FRF's phase turns by {step:.0f} deg between its lines at "
            f"{f[i]:.4g} and {f[i + 1]:.4g} Hz: a resonance narrower than the line spacing, "
            "where the loop gain is below 0.01; measure more lines there or give the plant "
            "a model"]
