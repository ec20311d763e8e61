"""A delay of many cycles across the band, given as an FRF (second review of issue 23, S4).

A 2 ms delay turns the phase of a 20-4000 Hz FRF 8 times over: no delay-free order of the
scan fits it, and the delay search had started from a 2-pole fit that validated at 100 %
(exit 1, a 2-pole model). The truth here is written independently of fts: two modes as
k wn^2 / (s^2 + 2 zeta wn s + wn^2) and exp(-s tau), evaluated with numpy.
"""

from __future__ import annotations

import numpy as np
import pytest

import fts_tool as fts
from fts_tool.ident.select import FitLines, phase_slope_delay

TAU = 2e-3
MODES = ((1200.0, 0.03, 1e-6), (3800.0, 0.015, 1.5e-7))  # (Hz, zeta, static gain m/V)


def _truth(f: np.ndarray, tau: float = TAU) -> np.ndarray:
    s = 2j * np.pi * f
    h = np.zeros_like(s)
    for fn, zeta, k in MODES:
        wn = 2 * np.pi * fn
        h = h + k * wn**2 / (s**2 + 2 * zeta * wn * s + wn**2)
    return h * np.exp(-s * tau)


def _frf(noise: float = 3e-3, seed: int = 1) -> fts.FrfTable:
    f = np.linspace(20.0, 4000.0, 2000)
    h = _truth(f)
    rng = np.random.default_rng(seed)
    h = h * (1 + noise * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
             / np.sqrt(2))
    return fts.FrfTable(f, h, input_unit="V", output_unit="m")


def test_phase_slope_delay_of_a_pure_delay() -> None:
    f = np.linspace(10.0, 5000.0, 500)
    d = FitLines(f, np.exp(-2j * np.pi * f * 7.3e-4), np.ones_like(f))
    assert phase_slope_delay(d) == pytest.approx(7.3e-4, rel=1e-9)
    # a phase lead is no delay
    d = FitLines(f, np.exp(+2j * np.pi * f * 1e-4), np.ones_like(f))
    assert phase_slope_delay(d) == 0.0


def test_phase_slope_delay_of_the_two_modes_is_near_the_delay() -> None:
    f = np.linspace(20.0, 4000.0, 2000)
    d = FitLines(f, _truth(f), np.ones_like(f))
    # the two modes' 360 deg bias the straight line by a few per cent, no more
    assert phase_slope_delay(d) == pytest.approx(TAU, rel=0.05)


def test_defaults_find_the_long_delay_and_both_modes() -> None:
    data = _frf()
    res = fts.identify(data)
    plant = res.artefact
    assert not plant.fit.flags, plant.fit.flags
    assert plant.model.delay_s == pytest.approx(TAU, rel=0.01)
    model = fts.plant_model(plant)
    f = np.geomspace(20.0, 4000.0, 400)
    err = np.abs(model.response_hz(f) - _truth(f)) / np.abs(_truth(f))
    assert float(np.max(err)) < 0.01
    # both modes present: poles within 1 % of 1200 and 3800 Hz
    wn = np.sort(np.abs(model.poles[model.poles.imag > 0])) / (2 * np.pi)
    for fn, _, _ in MODES:
        assert np.min(np.abs(wn - fn)) / fn < 0.01
    assert any("phase slope's delay" in n for n in plant.fit.notes)


def test_a_short_delay_is_not_rescanned() -> None:
    # 50 us over 4 kHz is a fifth of a cycle: the delay search alone finds it, and the
    # extra scan (which would cost time) is not run
    f = np.linspace(20.0, 4000.0, 1000)
    data = fts.FrfTable(f, _truth(f, 5e-5), input_unit="V", output_unit="m")
    plant = fts.identify(data).artefact
    assert not any("phase slope's delay" in n for n in plant.fit.notes)
    assert plant.model.delay_s == pytest.approx(5e-5, rel=0.05)
