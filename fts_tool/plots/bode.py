"""Bode figure of a loop transfer function with its margins marked (frequency in Hz)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np


def save_figure(fig: Any, path: str | os.PathLike[str]) -> None:
    """Save a matplotlib figure atomically (temporary file + rename), format from suffix."""
    import matplotlib.pyplot as plt

    target = os.fspath(path)
    ext = os.path.splitext(target)[1].lstrip(".") or "png"
    tmp = f"{target}.tmp{os.getpid()}"
    try:
        fig.savefig(tmp, dpi=120, format=ext)
        os.replace(tmp, target)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)


def save_loop_bode(omega: np.ndarray, L: np.ndarray, margins: Any, path: Any,
                   title: str = "loop") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = omega / (2 * np.pi)
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    a1.semilogx(f, 20 * np.log10(np.abs(L)), color="C0")
    a1.axhline(0, color="0.5", lw=0.8)
    a1.set_ylabel("|L| (dB)")
    a2.semilogx(f, np.degrees(np.unwrap(np.angle(L))), color="C0")
    a2.axhline(-180, color="0.5", lw=0.8)
    a2.set_ylabel("phase (deg)")
    a2.set_xlabel("frequency (Hz)")
    if np.isfinite(margins.gain_crossover_rad_s):
        for ax in (a1, a2):
            ax.axvline(margins.crossover_hz, color="C1", lw=0.8, ls="--")
    if np.isfinite(margins.phase_crossover_rad_s):
        for ax in (a1, a2):
            ax.axvline(margins.phase_crossover_hz, color="C3", lw=0.8, ls="--")
    gm = "inf" if not np.isfinite(margins.gain_margin) else f"{margins.gain_margin_db:.1f} dB"
    a1.set_title(f"{title}: GM {gm}, PM {margins.phase_margin_deg:.1f}°, "
                 f"f_c {margins.crossover_hz:.0f} Hz", fontsize=10)
    for ax in (a1, a2):
        ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    save_figure(fig, path)
