"""Identification does not depend on the units' scale (a response in m/V of 1e-6, in m/Pa of
1e-12, in nm/V of 1e3): the fits' stopping tests and least-squares cut-offs are relative.

The expected values are the closed-form responses the data are made from, or the same fit at
unit scale (the scaling law H -> k H, model -> k model)."""

from __future__ import annotations

import numpy as np
import pytest

from fts_tool.ident.fts3 import fit_fts3, fts3_response
from fts_tool.ident.identify import IdentifyOptions, identify
from fts_tool.ident.vectfit import vector_fit
from fts_tool.io import FrfTable

TRUE = {"gain": 1.1013e-6, "f0_hz": 3215.0, "zeta": 0.008, "tau_s": 1.5e-4}
F = np.geomspace(100.0, 1e4, 400)


def _eq8(f=F):
    return fts3_response(f, TRUE["gain"], TRUE["f0_hz"], TRUE["zeta"], TRUE["tau_s"], 0.0)


def _two_modes(f):
    """Two modes and a real pole, partial fractions with known poles."""
    s = 2j * np.pi * f
    poles = np.array([-150 + 2e4j, -150 - 2e4j, -900 + 4.5e4j, -900 - 4.5e4j, -3e3 + 0j])
    res = np.array([2e3 - 1e3j, 2e3 + 1e3j, -5e2 + 4e2j, -5e2 - 4e2j, 1e3 + 0j])
    return sum(r / (s - p) for r, p in zip(res, poles, strict=True)), poles


@pytest.mark.parametrize("k", [1e-30, 1e-10, 1.0, 1e10, 1e30])
def test_vector_fit_poles_whatever_the_scale(k):
    """The relaxation row of the pole relocation had its weight grow as 1/|H|: at |H| ~ 1e-10
    lstsq's cut-off dropped sigma's information (NRMSE 92 %), at 1e30 the relaxation vanished;
    the zeros' pencil lost its accuracy with residues 1e-10 against poles 1e9 rad/s."""
    f = np.linspace(500, 1e4, 300)
    h, poles = _two_modes(f)
    fit = vector_fit(f, k * h, n_poles=5)
    got = np.sort_complex(fit.poles)
    assert np.allclose(got, np.sort_complex(poles), rtol=1e-7), got
    assert fit.quality.nrmse < 1e-8


def test_eq8_fit_without_delay_converges():
    """Without the delay its parameter is left out: boxed in [-1e-12, 1e-12] it distorted the
    trust region (200 steps ended 1.5e-4 short, with a 'did not converge' warning)."""
    fit = fit_fts3(F, _eq8(), estimate_delay=False, max_nfev=200)
    assert not fit.warnings
    for name in ("gain", "f0_hz", "zeta", "tau_s"):
        assert getattr(fit, name) == pytest.approx(TRUE[name], rel=1e-7), name
    assert fit.delay_s == 0.0 and "delay_s" not in fit.std


def test_eq8_fit_with_weights_of_the_response_size():
    """Weights |H| ~ 1e-6 (the absolute error's) had least_squares' absolute gtol stop it at
    its first step."""
    h = _eq8()
    fit = fit_fts3(F, h, np.abs(h), estimate_delay=False, max_nfev=200)
    for name in ("gain", "f0_hz", "zeta", "tau_s"):
        assert getattr(fit, name) == pytest.approx(TRUE[name], rel=1e-7), name


def test_noise_free_eq8_is_identified_as_eq8():
    """Noise-free Eq. 8 lines: the default (structure by held-out error, the fewest
    parameters within 2 %) gives Eq. 8 with its own parameters (had been an 8-parameter
    rational model, Eq. 8's fit stopped early by the scale of its weights)."""
    r = identify(FrfTable(F, _eq8()), IdentifyOptions())
    m = r.artefact.model
    assert m.structure == "fts3"
    for name in ("gain", "f0_hz", "zeta", "tau_s"):
        assert getattr(m.params, name) == pytest.approx(TRUE[name], rel=1e-6), name
    assert m.delay_s < 1e-9


@pytest.mark.parametrize("k", [1e-12, 1e12])
def test_identify_scales_with_the_data(k):
    """A noisy two-mode FRF and the same FRF times k: the same structure, order and score,
    and the model times k."""
    rng = np.random.default_rng(3)
    f = np.linspace(500, 1e4, 240)
    h, _ = _two_modes(f)
    h = h * 1e-6 * (1 + 0.01 * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)))
    base = identify(FrfTable(f, h), IdentifyOptions()).artefact
    got = identify(FrfTable(f, k * h), IdentifyOptions()).artefact
    assert got.model.structure == base.model.structure
    assert (len(got.model.num), len(got.model.den)) == (len(base.model.num), len(base.model.den))
    assert got.fit.validation_nrmse == pytest.approx(base.fit.validation_nrmse, rel=1e-6)
    from fts_tool.systems import model_tf

    def resp(p):
        return model_tf(p.model).response_hz(f)

    assert np.allclose(resp(got) / k, resp(base), rtol=1e-6)


def test_fixed_high_order_written_model_fits_like_its_held_out_score():
    """A fixed order far above the data's (60 poles on a 3-pole response): the support rules
    reduce it, and the model written (refitted on every line) must fit as its held-out score
    says. The relocation from the validated poles had run away (poles decades above the band):
    held-out 1e-10, the written model 99.6 %."""
    r = identify(FrfTable(F, _eq8()), IdentifyOptions(model="rational", n_poles=60))
    fit = r.artefact.fit
    assert fit.validation_nrmse < 1e-6
    assert fit.nrmse < 1e-6
