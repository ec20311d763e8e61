"""Figures and the markdown report of ``fts verify --plots DIR``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .bode import save_figure, save_loop_bode


def write_verify_plots(result: Any, directory: str | Path, fmt: str = "png") -> list[Path]:
    """Bode of L, Nyquist with the stability-margin circle, closed-loop FRFs, tracking traces,
    and ``report.md`` embedding them. Returns the written paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    w, L, m = result.omega, result.loop, result.margins
    p = out / f"loop_bode.{fmt}"
    save_loop_bode(w, L, m, p, title="loop L = C P")
    written.append(p)

    fig, ax = plt.subplots(figsize=(6, 6))
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8, label="unit circle")
    sm = m.stability_margin
    ax.plot(-1 + sm * np.cos(t), sm * np.sin(t), "r--", lw=0.8,
            label=f"|1+L| = {sm:.2f} (Ms = {1 / sm:.2f})")
    ax.plot(L.real, L.imag, color="C0", lw=1.2, label="L(jω)")
    ax.plot([-1], [0], "kx")
    ax.set_xlim(-3, 2)
    ax.set_ylim(-3, 2)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3)
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.legend(fontsize=8, loc="lower right")
    p = out / f"nyquist.{fmt}"
    save_figure(fig, p)
    written.append(p)

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, T in result.closed_loop.items():
        ax.semilogx(w / (2 * np.pi), 20 * np.log10(np.abs(T) / np.abs(T[0])), label=name)
    ax.axhline(-3, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|T| r → y (dB)")
    ax.set_ylim(-40, 15)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    p = out / f"closed_loop.{fmt}"
    save_figure(fig, p)
    written.append(p)

    for name, by_scenario in result.traces.items():
        for sc, res in by_scenario.items():
            fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
            a1.plot(res.t * 1e3, res.r * 1e6, "k--", lw=0.8, label="reference")
            a1.plot(res.t * 1e3, res.y[0] * 1e6, lw=1, label="output")
            a1.set_ylabel("position (µm)")
            a1.legend(fontsize=8)
            a2.plot(res.t * 1e3, res.error[0] * 1e6, lw=1, color="C3")
            a2.set_ylabel("error (µm)")
            a2.set_xlabel("time (ms)")
            a1.set_title(f"{name}, {sc}", fontsize=10)
            for ax in (a1, a2):
                ax.grid(True, lw=0.3)
            p = out / f"tracking_{name.replace('+', '_')}_{sc}.{fmt}"
            save_figure(fig, p)
            written.append(p)

    rep = result.report
    lines = ["# fts verify report", "", f"**{'PASSED' if rep.passed else 'FAILED'}**", "",
             "| check | value | limit | unit | result |", "|---|---|---|---|---|"]
    for c in rep.checks:
        lines.append(f"| {c.name} | {c.value if c.value is not None else 'inf'} | {c.limit} | "
                     f"{c.unit} | {'pass' if c.passed else '**FAIL**'} |")
    if rep.warnings:
        lines += ["", "Warnings:", ""] + [f"- {x}" for x in rep.warnings]
    lines.append("")
    for p in written:
        lines += [f"![{p.stem}]({p.name})", ""]
    md = out / "report.md"
    md.write_text("\n".join(lines), encoding="utf-8")
    written.append(md)
    return written
