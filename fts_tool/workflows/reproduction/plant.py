"""Identification rows (FTS paper Sec. IV-A, Eqs. 8 and 19)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .table import Row, Section, sci

__all__ = ["EQ19", "eq19_plant", "eq19_coefficients", "identification_section"]

# Eq. 19's identified parameters (SI: gain in m/V)
EQ19 = {"gain": 1.1013e-6, "f0_hz": 3215.0, "zeta": 0.008, "tau_s": 1.5e-4}


def eq19_plant() -> Any:
    """The paper's identified plant (Eq. 19) as an fts3 plant artefact (V -> m).

    Returns
    -------
    Plant
        A plant artefact with the ``fts3`` model of :data:`EQ19`: epsilon = 1.1013e-6 m/V,
        f0 = 3215 Hz, xi = 0.008, tau = 1.5e-4 s, no delay.
    """
    from ...artefacts import Fts3Params, Plant, PlantModel

    return Plant(model=PlantModel(structure="fts3", params=Fts3Params(**EQ19)))


def eq19_coefficients(plant: Any) -> tuple[float, float, float]:
    """Eq. 19's printed coefficients (2 xi w0, w0^2, eps w0^2 in um/V) of fts's Eq. 8 transfer
    function: from its complex pole pair and its DC gain.

    Parameters
    ----------
    plant : Plant
        A single-channel plant artefact with a parametric model that has a complex pole pair;
        the pair with the largest imaginary part is used.

    Returns
    -------
    tuple of (float, float, float)
        2 xi w0 = -2 Re(p) (rad/s), w0^2 = abs(p)^2 ((rad/s)^2), and the DC gain times w0^2,
        scaled by 1e6 (um/V times (rad/s)^2).

    Raises
    ------
    InputError
        From :func:`~fts_tool.systems.plant_model`: the plant has several channels or no
        parametric model.
    """
    from ...systems import plant_model

    model = plant_model(plant)
    poles = model.poles
    pair = poles[np.argmax(np.abs(poles.imag))]
    a1, a0 = -2 * float(pair.real), float(abs(pair) ** 2)
    return a1, a0, float(model.dc_gain()) * a0 * 1e6


def _recovered(plant: Any, hysteresis: float) -> Any:
    from ...ident.identify import IdentifyOptions, identify
    from ...ident.measure import simulate_plant_measurement
    from ...io import TimeSeries
    from ...sim import chirp

    fs = 50e3
    _, u = chirp(10, 5000, 2.0, fs, 1.0, tail_s=0.1)
    y, _ = simulate_plant_measurement(plant, u, fs, noise=0.005, noise_relative=True,
                                      hysteresis=hysteresis, seed=0)
    r = identify(TimeSeries(fs, u, y), IdentifyOptions(model="fts3", fmin=10, fmax=5000))
    assert r.artefact.model is not None and r.artefact.model.params is not None
    return r.artefact.model


def identification_section() -> Section:
    """Eq. 19's coefficients from its parameters, and the identification round trips.

    The round trips simulate a 1 V chirp of 10 Hz to 5 kHz (2 s, then 0.1 s of silence) at
    50 kHz through the Eq. 19 plant, with 0.5 % relative noise (seed 0), without and with 10 %
    Bouc-Wen hysteresis, and identify an ``fts3`` model between 10 Hz and 5 kHz.

    Returns
    -------
    Section
        "FTS paper — identification (Sec. IV-A, Eq. 19)" with three rows: the coefficients
        (reproduced) and the two recoveries (round trips).
    """
    plant = eq19_plant()
    a1, a0, k = eq19_coefficients(plant)
    q = _recovered(plant, 0.0)
    qh = _recovered(plant, 0.10)
    p, ph = q.params, qh.params
    truth = ("the paper's identified f0, ξ, τ, ε are the truth of the simulated sweep (1 V "
             "chirp 10 Hz–5 kHz and 0.1 s of silence, 50 kHz, ZOH, 0.5 % noise): recovering "
             "them tests fts's identification on a sweep like the paper's, not the paper")
    rows = [
        Row("Eq. 19 coefficients from ξ, τ, ε, f0", "323.2, 4.08e8, 4.5e8",
            f"{a1:.1f}, {sci(a0)}, {sci(k)}", "reproduced",
            "from the poles and DC gain of fts's Eq. 8 model; the paper rounds",
            "`tests/test_reproduction.py`"),
        Row("Eq. 19 parameters recovered from a simulated sweep: f0, ξ, τ, ε",
            "3215 Hz, 0.008, 1.5e-4 s, 1.1013 µm/V",
            f"{p.f0_hz:.2f} Hz, {p.zeta:.5f}, {sci(p.tau_s)} s, {p.gain * 1e6:.4f} µm/V; delay "
            f"{q.delay_s * 50e3:.2f} samples", "round trip",
            truth + "; the DAQ hold's droop is taken out of the estimate and its half sample "
            "is the delay (docs/identify.md)",
            "`tests/ident/test_identify.py`"),
        Row("… with 10 % Bouc–Wen hysteresis on the input", "3215 Hz, 0.008, 1.5e-4 s, "
            "1.1013 µm/V (the truth)",
            f"{ph.f0_hz:.1f} Hz, {ph.zeta:.5f}, {sci(ph.tau_s)} s, {ph.gain * 1e6:.4f} µm/V",
            "round trip", "the same sweep through a hysteresis the paper does not quantify; "
            "ε is the best linear approximation's gain (lower), and the fit warns",
            "`tests/ident/test_identify.py`"),
    ]
    return Section("FTS paper — identification (Sec. IV-A, Eq. 19)", rows)
