"""Measured vs model Bode figure with coherence (FTS paper Fig. 6 layout)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..artefacts import Plant
from ..lti import frequency_grid
from ..systems import plant_model
from . import new_figure

__all__ = ["ident_bode"]


def ident_bode(plant: Plant) -> Any:
    """Magnitude and phase of the measured FRF and of the model, and the coherence.

    The model is drawn on a grid refined at its resonances over the FRF's band; a ±2σ band
    around it when the fit records the model's magnitude standard deviation at every line;
    a coherence axis when the FRF has one, and an axis of the order scan's fit and validation
    NRMSE against the number of poles when the fit made one.

    Parameters
    ----------
    plant : Plant
        An identified plant: its ``frf``, ``fit`` and ``model`` must all be set.

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude (dB re 1 output unit per input unit), phase (deg), optional coherence and
        optional order scan, over frequency in Hz; the title gives the model structure, the
        NRMSE (%) and the fitted band (Hz).
    """
    frf, fit = plant.frf, plant.fit
    assert frf is not None and fit is not None and plant.model is not None
    f = np.asarray(frf.freq_hz)
    h = np.asarray(frf.re) + 1j * np.asarray(frf.im)
    model = plant_model(plant)
    grid = frequency_grid(f[0], f[-1], 2000, [model]) / (2 * np.pi)  # refined at resonances
    hm = model.response_hz(grid)
    rows = 3 if frf.coherence is not None else 2
    scan = bool(fit.order_scan)
    fig = new_figure(figsize=(7, 2.4 * (rows + scan) + 0.6))
    axes = fig.subplots(rows + scan, 1)
    if scan:
        _scan_axes(axes[-1], fit)
        axes = axes[:-1]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    axes[0].semilogx(f, 20 * np.log10(np.abs(h)), ".", ms=2, color="0.4", label="measured")
    axes[0].semilogx(grid, 20 * np.log10(np.abs(hm)), color="C0", lw=1.2, label="model")
    if fit.model_mag_std_db is not None and len(fit.model_mag_std_db) == f.size:
        mdb = 20 * np.log10(np.abs(model.response_hz(f)))
        band = 2 * np.asarray(fit.model_mag_std_db)
        axes[0].fill_between(f, mdb - band, mdb + band, color="C0", alpha=0.25, lw=0,
                             label="model ±2σ")
    axes[0].set_ylabel(f"|P| (dB re 1 {plant.units.output}/{plant.units.input})")
    axes[0].legend(fontsize=8)
    axes[1].semilogx(f, np.degrees(np.unwrap(np.angle(h))), ".", ms=2, color="0.4")
    axes[1].semilogx(grid, np.degrees(np.unwrap(np.angle(hm))), color="C0", lw=1.2)
    axes[1].set_ylabel("phase (deg)")
    if rows == 3:
        axes[2].semilogx(f, frf.coherence, color="C2", lw=0.8)
        axes[2].set_ylim(0, 1.05)
        axes[2].set_ylabel("coherence")
    axes[-1].set_xlabel("frequency (Hz)")
    axes[0].set_title(f"{plant.model.structure} fit: NRMSE {100 * fit.nrmse:.2f} % over "
                      f"{fit.fmin_hz:.3g}-{fit.fmax_hz:.4g} Hz", fontsize=10)
    for ax in axes:
        ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    return fig


def _scan_axes(ax: Any, fit: Any) -> None:
    """Fit and validation NRMSE against the number of poles of the order scan."""
    n = [r.poles for r in fit.order_scan]
    ax.semilogy(n, [100 * r.fit_nrmse for r in fit.order_scan], "o-", ms=3, label="fit")
    ax.semilogy(n, [100 * r.validation_nrmse for r in fit.order_scan], "s-", ms=3,
                label="validation")
    ax.set_xlabel("poles")
    ax.set_ylabel("NRMSE (%)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3)
