"""The blocks a design exports, checked as they will run.

Two checks after discretisation (:func:`~fts_tool.tuning.blocks.discretize_blocks`):

- a design of the continuous loop (``loop="continuous"``, the paper's) runs as its
  discrete blocks on the sampled plant: the exact ZOH equivalent with the delays. That loop is
  analysed as verification analyses it (:func:`fts_tool.lti.analyse_loop` on the blocks'
  second-order sections); unstable is refused, specs it breaks are said with its margins;
- a discretised feedforward is compared with the continuous F_c = Q_c/P_m at the tracking
  frequency: a ZOH block holds F_c's step response, and an F_c that inverts an integrating
  plant differentiates, so its fast content folds onto low frequencies (2.95 times F_c at
  100 Hz on 2e-4/(s (0.0025 s + 1)) at 50 kHz).
"""

from __future__ import annotations

import numpy as np

from ..artefacts import DiscreteController
from ..errors import InfeasibleError, InputError
from ..lti import (
    InputLoop,
    LoopSpecs,
    PlantView,
    SosDTf,
    Tf,
    analyse_loop,
    input_loop_controller,
)
from .design import Problem

__all__ = ["exported_loop_warnings", "feedforward_departure", "FF_DEPARTURE_TOL"]

FF_DEPARTURE_TOL = 0.05  # relative |F_d - F_c| / |F_c| at the tracking frequency


def _blocks(discrete: DiscreteController) -> dict[str, SosDTf]:
    dt = 1.0 / discrete.sample_rate_hz
    return {k: SosDTf.from_sections(b.sos, dt) for k, b in discrete.blocks.items()}


def _sampled_view(problem: Problem, i: int, rate: float, hold_s: float) -> PlantView | None:
    dp = problem.plants[i]
    v = dp.view
    if v.use_frf:
        assert v.freq_hz is not None and v.h is not None
        keep = v.freq_hz < 0.999 * rate / 2
        return PlantView.of_frf(v.freq_hz[keep], v.h[keep], rate, 0,
                                integrators=v.integrators, unstable_poles=v.unstable_poles,
                                model=v.model)
    if v.model is None:
        return None
    return PlantView.of_model(v.model, rate, 0, hold_delay_s=min(hold_s, v.model.delay_s))


def exported_loop_warnings(problem: Problem, discrete: DiscreteController, hold_s: float,
                           accept_dob: bool = False) -> list[str]:
    """For a continuous design: what its exported blocks break on every plant's sampled loop
    (module doc); ``[]`` when they meet the specs.

    Every plant with a model or an FRF is checked (an FRF's lines below 0.999 of the
    Nyquist frequency), on a grid from min(f_c, 1 Hz)/500 to the Nyquist frequency: the
    feedback loop against the plant's gain margin, phase margin and crossover specs, and,
    when the blocks have a DOB, the loop at the plant input with it against the margins.
    The sampled views carry no computation delay (a continuous design has none:
    :func:`~fts_tool.tuning.pid.tune_pid` refuses ``computation_delay_samples`` with
    ``loop="continuous"``).

    Parameters
    ----------
    problem : Problem
        The design problem (its plants, labels and specs).
    discrete : DiscreteController
        The exported blocks (``feedback``, and ``dob_q`` with ``dob_q_inverse_plant`` for a
        DOB), run as their second-order sections at ``discrete.sample_rate_hz``.
    hold_s : float
        The part of each model's delay that is the hold of the data it was identified from,
        s (at most the model's delay is taken out before the exact ZOH adds its own).
    accept_dob : bool
        True: an unstable DOB loop is a warning, not an error.

    Returns
    -------
    list of str
        One warning per loop that breaks its specs (or is unstable and accepted), and one per
        plant whose sampled model could not be built (e.g. a delay longer than a sampled
        model holds); empty when every checked loop meets its specs.

    Raises
    ------
    InfeasibleError
        The exported blocks make a plant's sampled feedback loop unstable, or its DOB loop
        (unless ``accept_dob``: an explicit DOB kept knowingly, ``accept_dob_margins``).
    """
    fs = discrete.sample_rate_hz
    blocks = _blocks(discrete)
    loops: list[tuple[str, SosDTf | InputLoop]] = [("feedback loop", blocks["feedback"])]
    if "dob_q" in blocks:
        loops.append(("loop at the plant input with the DOB", input_loop_controller(
            blocks["feedback"], blocks["dob_q"], blocks["dob_q_inverse_plant"])))
    out = []
    for i, dp in enumerate(problem.plants):
        try:
            view = _sampled_view(problem, i, fs, hold_s)
        except InputError as err:  # e.g. a delay of more samples than a sampled model holds
            out.append(f"{dp.label}: the exported blocks were not checked on the sampled loop "
                       f"at {fs:g} Hz: {err.message}")
            continue
        if view is None:
            continue
        fc = dp.specs.crossover_hz or 1.0
        grid = view.grid(min(fc, 1.0) / 500, fs / 2, 4000, per_mode=1500, extra_hz=[fc])
        tag = f"{dp.label}: " if len(problem.plants) > 1 else ""
        for what, k in loops:
            specs = LoopSpecs(dp.specs.gain_margin, dp.specs.phase_margin_deg,
                              dp.specs.crossover_hz if what == "feedback loop" else None)
            r = analyse_loop(k, view, grid, specs)
            m = r.margins
            have = (f"GM {m.gain_margin:.3g}, PM {m.phase_margin_deg:.3g} deg, lowest "
                    f"crossover {m.crossover_hz:.4g} Hz")
            if not r.stable and (what == "feedback loop" or not accept_dob):
                raise InfeasibleError(
                    f"{tag}the continuous design's exported blocks make the {what} unstable "
                    f"as it runs, sampled at {fs:g} Hz ({have}): the continuous loop has no "
                    "hold and no sampling delay", where="tune",
                    hint="design the loop that runs (${loop} sampled, the default) or sample "
                         "faster (${sample_rate_hz})")
            if r.violations or not r.stable:
                broken = "; ".join((["unstable"] if not r.stable else [])
                                   + [v.describe() for v in r.violations])
                out.append(f"{tag}as exported, sampled at {fs:g} Hz, the {what} breaks the specs "
                           f"the continuous design meets: {broken} ({have}); design the loop "
                           "that runs (${loop} sampled, the default) to meet them there")
    return out


def feedforward_departure(ff: Tf, discrete: DiscreteController, frequency_hz: float
                          ) -> str | None:
    """A warning when the exported feedforward departs from F_c at ``frequency_hz`` by more
    than :data:`FF_DEPARTURE_TOL` (module doc), else None.

    Parameters
    ----------
    ff : Tf
        The continuous feedforward F_c = Q_c/P_m.
    discrete : DiscreteController
        The exported blocks; without a ``feedforward`` block there is nothing to compare.
        Its ``method`` ``"zoh"`` adds the explanation of a held step response to the
        warning.
    frequency_hz : float
        The tracking frequency, Hz; outside (0, Nyquist) nothing is compared.

    Returns
    -------
    str or None
        The warning (the ratio F_d/F_c in magnitude and phase, deg), or None when
        |F_d - F_c|/|F_c| <= :data:`FF_DEPARTURE_TOL` or nothing is compared.
    """
    fs = discrete.sample_rate_hz
    if "feedforward" not in discrete.blocks or not 0 < frequency_hz < fs / 2:
        return None
    w = np.array([2 * np.pi * frequency_hz])
    fd = complex(_blocks(discrete)["feedforward"].response(w)[0])
    fc = complex(ff.response(w)[0])
    rel = abs(fd - fc) / abs(fc)
    if rel <= FF_DEPARTURE_TOL:
        return None
    why = (" (a ZOH block holds F_c's step response: an F_c that differentiates, as the "
           "inverse of an integrating plant does, folds its fast content onto low "
           "frequencies)" if discrete.method == "zoh" else "")  # the blocks' own method
    return (f"the exported feedforward is {abs(fd / fc):.3g} times F_c = Q_c/P_m at "
            f"{frequency_hz:g} Hz, {np.degrees(np.angle(fd / fc)):+.1f} deg, more than "
            f"{100 * FF_DEPARTURE_TOL:g} % from it{why}: the tracking it predicts is that "
            "block's; discretise by tustin (${discretization}) or lower ${ff_cutoff_hz}")
