"""``check``: verify a controller on one or more plants against requirements (issue 15).

For each plant: the loop that runs and the continuous design loop
(:mod:`~fts_tool.verify.feedback`, :mod:`~fts_tool.verify.iff`), the sampled simulations
(:mod:`~fts_tool.verify.timedomain`), optionally Monte-Carlo robustness
(:mod:`~fts_tool.verify.montecarlo`); then the requirements and the default gates
(:mod:`~fts_tool.verify.checks`), each check naming its plant, and the open-loop stability of
every exported block (:mod:`~fts_tool.verify.blocks`); the periodic scenario, with the
controller's repetitive controller (:mod:`~fts_tool.verify.periodic`). Everything lands in
one ``fts.report/4``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace

from .._args import checked_fields, expect_instance, expect_instances
from .._pool import check_workers
from ..artefacts import (
    Controller,
    PidSpecs,
    Plant,
    Report,
    VerifyMetrics,
    VerifySettings,
    file_sha256,
)
from ..artefacts.report import PlantVerification
from ..errors import InputError
from ..notices import records_warnings
from .blocks import block_stability
from .checks import plant_checks
from .common import PlantResult, VerifyOptions, VerifyResult, scenario_options
from .feedback import analyse_feedback
from .iff import analyse_iff
from .montecarlo import monte_carlo_feedback, monte_carlo_iff
from .options import validate_options
from .periodic import (
    PERIODIC,
    periodic_checks,
    repetitive_checks,
    repetitive_recheck,
    simulate_periodic,
)
from .requirements import Requirements, requirements_from_specs
from .sampling import LoopSettings, resolve_loop
from .timedomain import hysteresis_settings, iff_oversampling, simulate_feedback

__all__ = ["check"]

PathLike = str | os.PathLike[str]


def _check_units(plant: Plant, controller: Controller, where: str) -> None:
    if controller.plant_units is not None and controller.plant_units != plant.units:
        pu, cu = plant.units, controller.plant_units
        raise InputError(f"units mismatch: the plant {where} is {pu.input} -> {pu.output} but "
                         f"the controller was designed for {cu.input} -> {cu.output}",
                         where="${controller}")


def _provenance_warning(controller: Controller, plant_source: PathLike | None) -> list[str]:
    prov = controller.provenance
    if plant_source is None or prov is None or not prov.inputs:
        return []
    if file_sha256(plant_source) in prov.inputs.values():
        return []
    return [f"the controller was designed for another plant (its provenance does not hold "
            f"the hash of {os.fspath(plant_source)})"]


@dataclass
class _PlantRun:
    name: str
    metrics: VerifyMetrics
    spans: dict[str, float]
    settings: dict[str, object]
    result: PlantResult
    warnings: list[str]
    requirements: Requirements
    options: VerifyOptions  # with the scenario resolved for this plant
    unit: str = "m"  # the plant's output unit


def _names(n: int, sources: Sequence[PathLike | None], names: Sequence[str] | None
           ) -> list[str]:
    if names is not None:
        if len(names) != n or len(set(names)) != n:
            raise InputError(f"expected {n} distinct plant names, found {list(names)}",
                             where="${plant}")
        return list(names)
    if n == 1:
        return [os.fspath(sources[0]) if sources[0] is not None else "plant"]
    out = [os.fspath(s) if s is not None else f"plant {i + 1}" for i, s in enumerate(sources)]
    return out if len(set(out)) == n else [f"plant {i + 1}" for i in range(n)]


@records_warnings
def check(plant: Plant | Sequence[Plant], controller: Controller,
          requirements: Requirements | None = None, options: VerifyOptions | None = None, *,
          plant_source: PathLike | Sequence[PathLike] | None = None,
          plant_names: Sequence[str] | None = None, workers: int | str = 1) -> VerifyResult:
    """Verify ``controller`` on ``plant`` (or on each of a set of plants).

    Parameters
    ----------
    plant : Plant or sequence of Plant
        The plant, or every plant the controller must work on (each is checked; the report
        has one record per plant and every check names its plant).
    controller : Controller
    requirements : Requirements, optional
        Limits to check; default: the controller's own design specs. The default gates
        (stability of every configuration, no divergence, error within the span, no
        saturation, no growth over periods) are made whatever the requirements.
    options : VerifyOptions, optional
        The loop (sample rate, computation delay, hold delay), scenarios, nonlinearities,
        Monte-Carlo and frequency-data options.
    plant_source : path or sequence of paths, optional
        The plants' files: they name the plants, and a warning is added when the controller's
        provenance says it was designed on other files.
    plant_names : sequence of str, optional
        Names for the plants (default: their files, else "plant 1", "plant 2", ...).
    workers : int or str
        With ``options.monte_carlo``: 1 (this process), 2 to 64 local processes, or a Dask
        scheduler address ``tcp://host:port`` (the optional extra ``dask``, and fts on its
        workers) that analyse the Monte-Carlo samples (margins, bandwidth, stability). The
        samples are drawn here and the batch simulation runs here, so the report does not
        depend on it.

    Returns
    -------
    VerifyResult
        ``artefact`` is the ``fts.report/4`` (without provenance).

    Raises
    ------
    InputError
        No plant, a source list of another length, invalid options, units of the plant
        and the controller that do not match, the periodic scenario with an IFF
        controller, invalid ``workers``, or a Dask scheduler that cannot be used; an
        argument of the wrong type (e.g. a path for ``plant``) is an
        :class:`~fts_tool.errors.InputTypeError`, also a ``TypeError``.
    """
    plants = expect_instances(plant, Plant, "plant")
    expect_instance(controller, Controller, "controller")
    if requirements is not None:
        expect_instance(requirements, Requirements, "requirements")
    if options is not None:
        expect_instance(options, VerifyOptions, "options")
    sources: list[PathLike | None] = (
        [None] * len(plants) if plant_source is None
        else [plant_source] if isinstance(plant_source, str | os.PathLike)
        else list(plant_source))
    if len(sources) != len(plants):
        raise InputError(f"expected one source per plant, found {len(sources)} for "
                         f"{len(plants)} plants", where="${plant}")
    opts = checked_fields(options or VerifyOptions())
    validate_options(opts)
    workers = check_workers(workers)
    if controller.strategy == "iff" and PERIODIC in opts.scenarios:
        raise InputError("the periodic scenario runs the feedback loop (PID, DOB, feedforward "
                         "and a repetitive controller); found an IFF controller",
                         where="${scenario}")
    req = requirements or requirements_from_specs(controller.specs)
    names = _names(len(plants), sources, plant_names)
    for p, name in zip(plants, names, strict=True):
        _check_units(p, controller, name)
    loop = resolve_loop(controller, opts)
    runs = [_one_plant(p, name, controller, _plant_requirements(req, controller, name), opts,
                       loop, workers) for p, name in zip(plants, names, strict=True)]
    return _assemble(runs, controller, req, opts, loop, sources)


def _plant_requirements(req: Requirements, c: Controller, name: str) -> Requirements:
    """With the controller's own specs as requirements, a plant the design record names is
    held to the specs it was designed for (``design.plants``; matched by file or file name)."""
    if req.source != "controller specs" or c.design is None:
        return req
    base = os.path.basename(name)
    for ps in c.design.plants:
        if ps.plant == name or os.path.basename(ps.plant) == base:
            return replace(req, gain_margin_min=ps.gain_margin,
                           phase_margin_min_deg=ps.phase_margin_deg,
                           crossover_min_hz=ps.crossover_hz)
    return req


def _one_plant(plant: Plant, name: str, c: Controller, req: Requirements,
               opts: VerifyOptions, loop: LoopSettings, workers: int | str) -> _PlantRun:
    try:
        if c.strategy == "iff":
            return _iff_plant(plant, name, c, req, opts, loop, workers)
        return _feedback_plant(plant, name, c, req, opts, loop, workers)
    except InputError as err:
        # an error about "the plant" names which plant of the set
        if err.where and "${plant}" in err.where:
            err.where = err.where.replace("${plant}", name)
            err.args = (err.one_line(),)
        raise


def _feedback_plant(plant: Plant, name: str, c: Controller, req: Requirements,
                    opts: VerifyOptions, loop: LoopSettings, workers: int | str) -> _PlantRun:
    fa = analyse_feedback(plant, c, loop, opts, name)
    spec_fc = c.specs.crossover_hz if isinstance(c.specs, PidSpecs) else None
    opts, notes = scenario_options(plant, opts, spec_fc or None)
    warnings = list(notes)
    run = periodic = None
    others = replace(opts, scenarios=tuple(s for s in opts.scenarios if s != PERIODIC))
    if opts.use_frf or plant.model is None:
        warnings.append("no parametric plant model: time-domain simulation skipped")
    else:
        if others.scenarios:
            run = simulate_feedback(plant, c, loop, others, req.scenario_limit(
                "step", "settling_band_pct") or 2.0, fa.continuous_stable)
        if PERIODIC in opts.scenarios:
            periodic = simulate_periodic(plant, c, loop, opts)
    mc = monte_carlo_feedback(plant, c, loop, opts, warnings, workers=workers) \
        if opts.monte_carlo else None
    metrics = VerifyMetrics(
        loop=fa.loop_record, continuous_loop=fa.continuous_record, dob_loop=fa.dob_record,
        dob_continuous_loop=fa.dob_continuous_record, closed_loop=fa.closed_records,
        full_configuration=fa.full, bandwidth_hz=fa.closed_records[fa.full].bandwidth_hz,
        tracking=run.tracking if run else {},
        continuous=(run.continuous or None) if run else None, monte_carlo=mc,
        periodic=periodic.metrics if periodic else None,
        repetitive=repetitive_recheck(plant, c, loop, opts, name) if c.repetitive else None)
    if c.repetitive is not None and not periodic:
        warnings.append("the controller's repetitive controller is simulated in the periodic "
                        "scenario only; the other scenarios run the loop without it")
    ran = run or periodic
    settings: dict[str, object] = {} if ran is None else dict(
        saturation=ran.saturation, hysteresis=ran.hysteresis)
    result = PlantResult(name, fa.omega, fa.loop, fa.margins, fa.closed,
                         run.traces if run else {}, fa.continuous_omega, fa.continuous_loop,
                         periodic=periodic.traces if periodic else {},
                         output_unit=plant.units.output)
    spans = dict(run.spans) if run else {}
    if periodic:
        spans[PERIODIC] = next(iter(periodic.traces.values())).scenario.span
    return _PlantRun(name, metrics, spans, settings, result, warnings, req, opts,
                     plant.units.output)


def _iff_plant(plant: Plant, name: str, c: Controller, req: Requirements,
               opts: VerifyOptions, loop: LoopSettings, workers: int | str) -> _PlantRun:
    opts, notes = scenario_options(plant, opts, None)
    ia = analyse_iff(plant, c, loop, opts,
                     req.scenario_limit("step", "settling_band_pct") or 2.0)
    warnings = list(ia.warnings) + notes
    mc = monte_carlo_iff(plant, c, loop, opts, warnings, workers=workers) \
        if opts.monte_carlo else None
    metrics = VerifyMetrics(
        loop=ia.loop_record, continuous_loop=ia.continuous_record,
        damping_loop=ia.damping_record, closed_loop={"iff+pi": ia.closed_record},
        full_configuration="iff+pi", bandwidth_hz=ia.closed_record.bandwidth_hz,
        tracking={"iff+pi": ia.tracking}, monte_carlo=mc, damping=ia.damping,
        damping_loop_stable=ia.damping_loop_stable, iff_min_actuator_gain=ia.min_actuator_gain)
    settings: dict[str, object] = dict(
        saturation=ia.saturation,
        hysteresis=hysteresis_settings(opts, ia.hysteresis, ia.input_half_span),
        iff_inner_rate_hz=loop.sample_rate_hz * iff_oversampling(c, ia.fp,
                                                                 loop.sample_rate_hz),
        damped_dc_gain=ia.damped_dc_gain)
    result = PlantResult(name, ia.omega, ia.loop, ia.margins, ia.closed,
                         {"iff+pi": ia.traces}, ia.continuous_omega, ia.continuous_loop,
                         output_unit=plant.units.output)
    return _PlantRun(name, metrics, ia.spans, settings, result, warnings, req, opts,
                     plant.units.output)


def _assemble(runs: list[_PlantRun], c: Controller, req: Requirements, opts: VerifyOptions,
              loop: LoopSettings, sources: list[PathLike | None]) -> VerifyResult:
    many = len(runs) > 1
    checks, plants, warnings = [], [], list(loop.notes)
    for src in sources:
        warnings += _provenance_warning(c, src)
    blocks, block_warnings = block_stability(loop.blocks)
    warnings += block_warnings
    for r in runs:
        own = plant_checks(r.requirements, r.metrics, r.spans, r.name, r.unit) + \
            periodic_checks(r.requirements, r.metrics.periodic, r.spans.get(PERIODIC),
                            r.name, r.unit) + repetitive_checks(
                r.metrics.repetitive, c.repetitive.margin if c.repetitive else None, r.name)
        checks += own
        plants.append(PlantVerification(name=r.name, passed=all(ch.passed for ch in own),
                                        metrics=r.metrics))
        warnings += [f"{r.name}: {w}" if many else w for w in r.warnings]
    simulated = any(r.metrics.tracking or r.metrics.periodic for r in runs)
    settings = VerifySettings(
        strategy=c.strategy, requirements_source=req.source, use_frf=opts.use_frf,
        loop="sampled", sample_rate_hz=loop.sample_rate_hz,
        computation_delay_samples=loop.computation_delay_samples,
        hold_delay_s=loop.hold_delay_s, noise_rms=opts.noise_rms,
        **({} if not simulated else dict(
            scenarios=list(opts.scenarios), frequency_hz=runs[0].options.frequency_hz,
            amplitude=runs[0].options.amplitude, duration_s=opts.duration_s,
            **next(r.settings for r in runs if r.metrics.tracking or r.metrics.periodic))))
    report = Report(passed=all(ch.passed for ch in checks), checks=checks, plants=plants,
                    blocks=blocks, settings=settings, warnings=warnings)
    return VerifyResult(report, [r.result for r in runs])
