"""``fts optimize``: flexure-mechanism model and dimension optimisation of the FTS."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import JsonOpt, OutputOpt, QuietOpt, boundary, console, emit_artefact, fmt


@app.command("optimize")
@boundary
def optimize_cmd(
    config: Path = typer.Argument(None, metavar="[CONFIG]", help="TOML config; default: the "
                                  "paper's FTS, targets and weights."),
    output: Path = OutputOpt,
    evaluate_only: bool = typer.Option(False, "--evaluate", help="Evaluate the config's "
                                       "design (default Table I) without optimising."),
    seed: int = typer.Option(0, "--seed"),
    maxiter: int = typer.Option(300, "--maxiter", help="DE generations."),
    popsize: int = typer.Option(15, "--popsize"),
    workers: int = typer.Option(1, "--workers", help="1 = one vectorised batch per "
                                "generation; >1 = process pool."),
    tolerance: str = typer.Option(None, "--tolerance", help="Machining tolerance Monte-Carlo "
                                  "of the result, e.g. 0.01mm."),
    pareto: int = typer.Option(0, "--pareto", help="Also return N non-dominated designs "
                               "(stroke vs f1 vs k_out)."),
    plot: Path = typer.Option(None, "--plot", help="Convergence history figure."),
    plot_mode: Path = typer.Option(None, "--plot-mode", help="Deformed shape and first mode."),
    plant_out: Path = typer.Option(None, "--plant-out", help="Also write the predicted plant "
                                   "(fts.plant/1)."),
    check_fe: bool = typer.Option(False, "--check-fe", help="Independent 2D FE of the result "
                                  "beside the matrix model (needs fts-tool[fe])."),
    fe_plane: str = typer.Option("stress", "--fe-plane", help="stress or strain (2D FE)."),
    plot_fe: Path = typer.Option(None, "--plot-fe", help="Directory for the FE mesh and mode "
                                 "figures."),
    json_out: bool = JsonOpt,
    quiet: bool = QuietOpt,
) -> None:
    """Model (and optimise) the FTS flexure mechanism; write mechanism.json."""
    from ..artefacts import make_provenance, with_provenance
    from ..errors import InputError
    from ..units import parse_quantity

    if maxiter < 1 or popsize < 4:
        raise InputError("expected --maxiter >= 1 and --popsize >= 4", where="--maxiter")
    if plot is not None and evaluate_only:
        raise InputError("--plot draws the optimiser's convergence: not with --evaluate",
                         where="--plot")
    output = output or Path("mechanism.json")
    if (check_fe or plot_fe is not None):
        from ..mechanism.fe import require_fe

        require_fe()
        if fe_plane not in ("stress", "strain"):
            raise InputError(f"unknown plane model {fe_plane!r}; expected stress or strain",
                             where="--fe-plane")
    from ..mechanism.optimize import load_config

    cfg = load_config(config)
    tol = None if tolerance is None else parse_quantity(tolerance, default_unit="m",
                                                        where="--tolerance")
    progress_cb, done = _progress(quiet or json_out or evaluate_only, maxiter)
    try:
        from ..mechanism.run import run_optimize

        result = run_optimize(cfg, evaluate_only=evaluate_only, seed=seed, maxiter=maxiter,
                              popsize=popsize, workers=workers, tolerance_m=tol,
                              pareto=pareto, progress=progress_cb)
    finally:
        done()
    fe_result = None
    if check_fe or plot_fe is not None:
        from ..mechanism.fe import check_fe as run_fe_check

        if not (quiet or json_out):
            console().print("2D FE check (two meshes) ...")
        fe_summary, fe_result = run_fe_check(cfg, result.artefact.design.model_dump(),
                                             plane=fe_plane)
        result.artefact = result.artefact.model_copy(update={"fe_check": fe_summary})
    art = with_provenance(result.artefact, make_provenance(
        sys.argv, {"config": config} if config else {}))
    emit_artefact(art, output, json_out=json_out)
    if plant_out is not None:
        emit_artefact(with_provenance(art.predicted_plant, art.provenance), plant_out,
                      json_out=False)
    if plot is not None:
        from ..plots.mechanism import save_convergence

        save_convergence(result.history, plot)
    if plot_mode is not None:
        from ..plots.mechanism import save_mode_shape

        save_mode_shape(result.mechanism, result.shapes, plot_mode)
    if plot_fe is not None and fe_result is not None:
        from ..plots.fe import save_fe_plots

        save_fe_plots(fe_result, plot_fe)
    if not (quiet or json_out):
        _summary(art, output)


def _progress(silent: bool, total: int) -> tuple[Any, Any]:
    if silent or not sys.stderr.isatty():
        return None, lambda: None
    from rich.progress import Progress

    prog = Progress(console=console(), transient=True)
    task = prog.add_task("differential evolution", total=total)
    prog.start()

    def cb(gen: int, best: float) -> None:
        prog.update(task, completed=gen, description=f"DE, best O = {best:.4f}")

    return cb, prog.stop


def _summary(art: Any, output: Path) -> None:
    from rich.table import Table

    out = console()
    d, p = art.design, art.performance
    t = Table(title="fts optimize", header_style="bold")
    for c in ("quantity", "value", "unit"):
        t.add_column(c, justify="right" if c == "value" else "left")
    for k in ("R", "l_s", "l_p", "t_c", "t_s"):
        t.add_row(k, f"{getattr(d, k) * 1e3:.3f}", "mm")
    t.add_row("alpha", f"{d.alpha:.3f}", "")
    t.add_row("k_in", f"{p.k_in_n_per_m / 1e6:.2f}", "N/µm")
    t.add_row("k_out", f"{p.k_out_n_per_m / 1e6:.2f}", "N/µm")
    t.add_row("amplification A_r", f"{p.amplification:.3f}", "")
    t.add_row("f1 / f2", f"{p.f1_hz:.0f} / {p.f2_hz:.0f}", "Hz")
    t.add_row("stroke", f"{p.stroke_m * 1e6:.2f}", "µm")
    t.add_row("max stress (at)", f"{p.max_stress_pa / 1e6:.0f} ({p.max_stress_element})", "MPa")
    t.add_row("fatigue safety S_f", f"{p.fatigue_safety_factor:.3f}", "")
    t.add_row("objective O (Eq. 3)", fmt(art.objective.value, ".4f"), "")
    if art.optimizer is not None:
        o = art.optimizer
        t.add_row("DE", f"{o.generations} gen, {o.evaluations} evals, {o.wall_s:.1f} s", "")
    pl = art.predicted_plant.model.params
    t.add_row("predicted plant", f"ε {pl.gain * 1e6:.3f} µm/V, f0 {pl.f0_hz:.0f} Hz, "
              f"τ {pl.tau_s:.2e} s", "")
    if art.tolerance:
        for k in ("k_in_n_per_m", "f1_hz", "stroke_m"):
            t.add_row(f"tolerance spread {k}", f"±{100 * art.tolerance[k]['rel_std']:.2f} %",
                      "(1σ)")
    out.print(t)
    if art.fe_check:
        fe = art.fe_check
        ft = Table(title=f"matrix model vs 2D FE (plane {fe['plane']}; Table II layout)",
                   header_style="bold")
        for c in ("", "matrix", "2D FE", "error", "matrix (FE-calibrated hinges)", "error",
                  "mesh change"):
            ft.add_column(c, justify="right")
        units = {"k_in_n_per_m": ("k_in N/µm", 1e-6), "k_out_n_per_m": ("k_out N/µm", 1e-6),
                 "f1_hz": ("f1 Hz", 1.0), "f2_hz": ("f2 Hz", 1.0),
                 "amplification": ("A_r", 1.0)}
        for k, r in fe["rows"].items():
            name, sc = units[k]
            ft.add_row(name, f"{r['matrix'] * sc:.4g}", f"{r['fe'] * sc:.4g}",
                       f"{100 * r['error']:+.1f} %",
                       f"{r.get('matrix_fe_corrected', float('nan')) * sc:.4g}",
                       f"{100 * r.get('error_corrected', float('nan')):+.1f} %",
                       f"{100 * fe['convergence'][k]:+.2f} %")
        out.print(ft)
        out.print(f"peak von Mises (FE): {fe['max_von_mises_pa'] / 1e6:.0f} MPa at "
                  f"{fe['max_von_mises_at']}; meshes: "
                  + ", ".join(f"{m['nodes']} nodes ({m['seconds']:.1f} s)" for m in fe["mesh"]))
    if art.pareto:
        out.print(f"{len(art.pareto)} Pareto designs written to {output}")
    out.print(f"wrote {output}")
