"""``fts optimize``: flexure-mechanism model and dimension optimisation of the FTS."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import (
    JsonOpt,
    OutputOpt,
    QuietOpt,
    artefact_json,
    boundary,
    console,
    declare_figure,
    declare_outputs,
    figure_format,
    fmt,
    parse_workers,
    progress_bar,
    show,
)


@app.command("optimize")
@boundary
def optimize_cmd(
    config: Path = typer.Argument(None, metavar="[CONFIG]", help="TOML config; default: the "
                                  "paper's FTS, targets and weights."),
    output: Path = OutputOpt,
    evaluate_only: bool = typer.Option(False, "--evaluate", help="Evaluate the config's "
                                       "design (default Table I) without optimising."),
    seed: int = typer.Option(0, "--seed"),
    maxiter: int = typer.Option(300, "--maxiter", help="DE generations (1-10000)."),
    popsize: int = typer.Option(15, "--popsize", help="DE population factor (4-200)."),
    workers: str = typer.Option("1", "--workers", help="Processes (1-64), or a Dask scheduler "
                                "tcp://host:port (extra 'dask'), evaluating the DE generations, "
                                "tolerance samples, Pareto candidates and FE checks; same "
                                "results for any value."),
    tolerance: str = typer.Option(None, "--tolerance", help="Machining tolerance Monte-Carlo "
                                  "of the result, e.g. 0.01mm."),
    pareto: int = typer.Option(0, "--pareto", help="Also return N non-dominated designs "
                               "(stroke vs f1 vs k_out)."),
    plot: Path = typer.Option(None, "--plot", help="Convergence history figure."),
    plot_mode: Path = typer.Option(None, "--plot-mode", help="Deformed shape and first mode."),
    plant_out: Path = typer.Option(None, "--plant-out", help="Also write the predicted plant "
                                   "(fts.plant)."),
    check_fe: bool = typer.Option(False, "--check-fe", help="Independent 2D FE of the result "
                                  "(and of each Pareto design) beside the matrix model (needs "
                                  "the extra 'fe')."),
    fe_plane: str = typer.Option("stress", "--fe-plane", help="stress or strain (2D FE)."),
    plot_fe: Path = typer.Option(None, "--plot-fe", help="Directory for the FE mesh and mode "
                                 "figures."),
    json_out: bool = JsonOpt,
    quiet: bool = QuietOpt,
) -> None:
    """Model (and optimise) the FTS flexure mechanism; write mechanism.json."""
    from .._files import OutputSet
    from ..artefacts import make_provenance, with_provenance
    from ..errors import InputError
    from ..mechanism.optimize import load_config
    from ..mechanism.run import optimize
    from ..units import parse_quantity

    if plot is not None and evaluate_only:
        raise InputError("the convergence figure needs an optimisation: not with ${evaluate_only}",
                         where="${plot}")
    outs = OutputSet()
    art_t, json_t = declare_outputs(outs, output or "mechanism.json", json_out=json_out)
    extra = {name: (declare_figure(outs, path, what=what) if name != "plant_out"
                    else outs.declare(path, what=what))
             for name, path, what in (("plot", plot, "convergence figure"),
                                      ("plot_mode", plot_mode, "mode-shape figure"),
                                      ("plant_out", plant_out, "predicted plant"))
             if path is not None}
    fe_dir = outs.declare_dir(plot_fe, what="FE plots directory", suffixes=(".png",)) \
        if plot_fe else None
    cfg = load_config(config)
    tol = None if tolerance is None else parse_quantity(tolerance, default_unit="m",
                                                        where="${tolerance}")
    with progress_bar(quiet, json_out) as progress:
        run = optimize(cfg, evaluate_only=evaluate_only, seed=seed, maxiter=maxiter,
                       popsize=popsize, workers=parse_workers(workers), tolerance_m=tol,
                       pareto=pareto,
                       check_fe=check_fe or fe_dir is not None, fe_plane=fe_plane,
                       progress=progress)
    art = with_provenance(run.artefact, make_provenance(sys.argv,
                                                       {"config": config} if config else {}))
    text = artefact_json(art)
    outs.set(art_t, text)
    if json_t is not None:
        outs.set(json_t, text)
    _figures(outs, extra, fe_dir, run, art)
    outs.commit()
    if show(quiet, json_out):
        _summary(art, output or Path("mechanism.json"))


def _figures(outs: Any, extra: dict[str, Any], fe_dir: Path | None, run: Any, art: Any) -> None:
    from ..artefacts import with_provenance

    if "plant_out" in extra:
        outs.set(extra["plant_out"],
                 artefact_json(with_provenance(art.predicted_plant, art.provenance)))
    if "plot" in extra or "plot_mode" in extra or fe_dir is not None:
        from ..plots import figure_bytes
        from ..plots.mechanism import convergence, mode_shape

        if "plot" in extra:
            outs.set(extra["plot"], figure_bytes(convergence(run.history),
                                                 figure_format(extra["plot"])))
        if "plot_mode" in extra:
            outs.set(extra["plot_mode"], figure_bytes(mode_shape(run),
                                                      figure_format(extra["plot_mode"])))
        if fe_dir is not None and run.fe is not None:
            from ..plots.fe import fe_figures

            for name, fig in fe_figures(run.fe).items():
                outs.add_in(fe_dir, f"{name}.png", figure_bytes(fig, "png"), what="FE plot")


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
            t.add_row(f"tolerance spread {k}",
                      f"±{100 * getattr(art.tolerance, k).rel_std:.2f} %", "(1σ)")
    out.print(t)
    if art.fe_check:
        _fe_table(art.fe_check)
    if art.pareto:
        out.print(f"{len(art.pareto)} Pareto designs written to {output}")
    out.print(f"wrote {output}")


def _fe_table(fe: Any) -> None:
    from rich.table import Table

    ft = Table(title=f"matrix model vs 2D FE (plane {fe.plane}; Table II layout)",
               header_style="bold")
    for c in ("", "matrix", "2D FE", "error", "matrix (FE-calibrated hinges)", "error",
              "mesh change"):
        ft.add_column(c, justify="right")
    units = {"k_in_n_per_m": ("k_in N/µm", 1e-6), "k_out_n_per_m": ("k_out N/µm", 1e-6),
             "f1_hz": ("f1 Hz", 1.0), "f2_hz": ("f2 Hz", 1.0), "amplification": ("A_r", 1.0)}
    for k, r in fe.rows.items():
        name, sc = units[k]
        corr = r.matrix_fe_corrected * sc if r.matrix_fe_corrected is not None else float("nan")
        err = 100 * r.error_corrected if r.error_corrected is not None else float("nan")
        ft.add_row(name, f"{r.matrix * sc:.4g}", f"{r.fe * sc:.4g}", f"{100 * r.error:+.1f} %",
                   f"{corr:.4g}", f"{err:+.1f} %", f"{100 * fe.convergence[k]:+.2f} %")
    out = console()
    out.print(ft)
    out.print(f"peak von Mises (FE): {fe.max_von_mises_pa / 1e6:.0f} MPa at "
              f"{fe.max_von_mises_at}; meshes: "
              + ", ".join(f"{m.nodes} nodes ({m.seconds:.1f} s)" for m in fe.mesh))
