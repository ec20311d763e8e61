"""``fts demo``: the whole chain on the bundled FTS example."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import QuietOpt, boundary, console, progress_bar


@app.command("demo")
@boundary
def demo_cmd(
    out_given: str = typer.Option("fts-demo", "--out", help="Directory for every artefact, "
                                  "plot and report.md."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON on stdout."),
    quiet: bool = QuietOpt,
) -> None:
    """Run optimize -> identify -> tune -> verify on the FTS paper's system (no network)."""
    from ..errors import InputError
    from ..workflows.demo import run_demo

    if not out_given.strip():  # Path("") is the current directory: never that by accident
        raise InputError("expected a directory name for the demo's outputs, found an empty "
                         "string", where="${out_given}")
    out = Path(out_given)
    show = not (quiet or json_out)
    with progress_bar(quiet, json_out) as bar:
        # the summary on stdout is part of the run's outputs: a closed stdout is refused
        # before the work, a broken one takes the directory's files back with it
        summary = run_demo(out, command=sys.argv, progress=bar or (
            _steps_printed if show else None), summary_to="-" if json_out else None)
    if show:
        _table(summary, out)
    if not summary.passed:
        raise typer.Exit(1)


def _steps_printed(stage: str, done: int, total: int) -> None:
    """Without a terminal: one line per demo step (not per DE generation)."""
    if stage.startswith("fts demo: ") and done < total:
        console().print(f"... {stage.removeprefix('fts demo: ')}", markup=False)


def _table(s: Any, out: Path) -> None:
    from rich.table import Table

    t = Table(title="fts demo — FTS paper (Zhu et al.), end to end", header_style="bold")
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_row("stroke / f1 / k_out (optimised flexure)",
              f"{s.stroke_um:.2f} µm / {s.f1_hz:.0f} Hz / {s.k_out_n_per_um:.2f} N/µm")
    t.add_row("identified f0 / ζ / ε", f"{s.identified_f0_hz:.1f} Hz / "
              f"{s.identified_zeta:.5f} / {s.identified_gain_um_per_v:.4f} µm/V")
    t.add_row("PID ρ1 / ρ2 / ρ3", f"{s.kp_v_per_um:.3f} V/µm / {s.ki_v_per_um_s:.0f} "
              f"V/(µm·s) / {s.kd_v_s_per_um:.3e} V·s/µm")
    t.add_row("gain margin / phase margin (at its crossover)", f"{s.gain_margin:.2f} "
              f"({s.gain_margin_db:.1f} dB) / {s.phase_margin_deg:.1f}° at "
              f"{s.phase_margin_hz:.0f} Hz")
    t.add_row("lowest crossover / bandwidth PID / PID+FF", f"{s.crossover_hz:.0f} / "
              f"{s.bandwidth_pid_hz:.0f} / {s.bandwidth_full_hz:.0f} Hz")
    t.add_row("max error 100 Hz 5 µm: PID / +FF / +FF+DOB",
              f"{s.error_pid_um:.3f} / {s.error_pid_ff_um:.3f} / "
              f"{s.error_pid_ff_dob_um:.3f} µm")
    t.add_row("verification", "PASSED" if s.passed else "FAILED")
    t.add_row("time", f"{s.seconds:.1f} s")
    console().print(t)
    console().print(f"wrote {out}/ (report.md, artefacts, plots)")
