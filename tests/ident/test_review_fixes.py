"""Findings of the io/ident code review: each test failed before its fix."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fts_tool.errors import InputError
from fts_tool.ident.quality import fit_quality


def test_fit_quality_phase_error_skips_a_line_with_h_zero():
    """A line with H = 0 has no phase error (M/H is not finite): it is left out as for the
    magnitude error, not allowed to make the maximum NaN."""
    h = np.array([1.0, 0.0, 1 + 1j])
    model = np.array([1.1, 0.1, (1 + 1j) * np.exp(1j * np.radians(10.0))])
    q = fit_quality(h, model)
    assert q.max_phase_error_deg == pytest.approx(10.0, rel=1e-12)
    assert q.max_mag_error_db == pytest.approx(20 * np.log10(1.1), rel=1e-12)


def test_fit_quality_phase_error_of_no_finite_line_is_nan():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # 0/0 in the NRMSE
        q = fit_quality(np.zeros(3, complex), np.ones(3, complex))
    assert np.isnan(q.max_phase_error_deg) and q.max_mag_error_db == np.inf


def _matrix(f):
    from fts_tool.io.frf_formats import FrfMatrix

    return FrfMatrix(np.asarray(f, float), np.ones((len(f), 2, 2), complex))


def test_matrix_lines_with_one_line_has_no_resolution():
    """The median spacing of a single line was the median of nothing: NaN and a warning."""
    from fts_tool.ident.matrix import matrix_lines

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = matrix_lines(_matrix([1.0, 2.0, 3.0]), 1.5, 2.5)
    assert m.freq_hz.tolist() == [2.0] and m.resolution_hz is None
    assert matrix_lines(_matrix([1.0, 2.0, 4.0, 8.0]), None, None).resolution_hz == 2.0


@pytest.mark.parametrize(("fmin", "fmax", "band"), [
    (None, 0.5, "band up to 0.5 Hz"), (10.0, None, "band from 10 Hz"),
    (5.0, 6.0, "band 5-6 Hz")])
def test_matrix_lines_names_the_band_without_none(fmin, fmax, band):
    from fts_tool.ident.matrix import matrix_lines

    with pytest.raises(InputError) as e:
        matrix_lines(_matrix([1.0, 2.0, 3.0]), fmin, fmax)
    assert band in str(e.value) and "None" not in str(e.value)


def test_partial_fractions_by_hand():
    """2 (s + 3) / ((s + 1)(s + 2)) = 4 / (s + 1) - 2 / (s + 2); (s + 3)/(s + 1) = 1 + 2/(s + 1)."""
    from fts_tool.ident.uncertainty import partial_fractions

    pr = partial_fractions(np.array([-3.0 + 0j]), np.array([-1.0 + 0j, -2.0 + 0j]), 2.0, False)
    assert pr is not None and pr.d == 0.0
    np.testing.assert_allclose(pr.poles, [-2.0, -1.0])
    np.testing.assert_allclose(pr.c, [-2.0, 4.0], rtol=1e-14)
    pr = partial_fractions(np.array([-3.0 + 0j]), np.array([-1.0 + 0j]), 1.0, True)
    assert pr is not None and pr.d == 1.0
    np.testing.assert_allclose(pr.c, [2.0], rtol=1e-14)


def test_partial_fractions_refuses_poles_that_are_not_conjugate_pairs():
    """One upper and one lower pole that are not conjugates: the lower one was only counted,
    and the model silently taken with -1-2j instead of -3-5j."""
    from fts_tool.ident.uncertainty import partial_fractions

    assert partial_fractions(np.array([], complex), np.array([-1 + 2j, -3 - 5j]), 1.0,
                             False) is None
    ok = partial_fractions(np.array([], complex), np.array([-1 - 2j, -1 + 2j]), 5.0, False)
    # 5 / ((s + 1)^2 + 4): residue 5 / (4j) = -1.25j at -1 + 2j
    assert ok is not None
    np.testing.assert_allclose(ok.c, [0.0, -1.25], atol=1e-15)


def test_partial_fractions_does_not_drop_the_constant():
    """proper=False with as many zeros as poles lost the constant term k without a word."""
    from fts_tool.ident.uncertainty import partial_fractions

    z, p = np.array([-3.0 + 0j]), np.array([-1.0 + 0j])
    assert partial_fractions(z, p, 1.0, False) is None
    assert partial_fractions(np.array([-3.0, -4.0]) + 0j, p, 1.0, True) is None  # improper


_F = np.linspace(10.0, 1000.0, 100)


def test_start_poles_spacings():
    from fts_tool.ident.vectfit import start_poles

    # log: from max(f0 + 1 % of the band, 1.05 f0) = 19.9 Hz to 1000 / 1.05 Hz
    p = start_poles(_F, 4, "log")
    np.testing.assert_allclose(p[:2].imag, 2 * np.pi * np.array([19.9, 1000 / 1.05]),
                               rtol=1e-12)
    np.testing.assert_allclose(p[:2].real, -0.01 * p[:2].imag, rtol=1e-12)
    lin = start_poles(_F, 4)
    np.testing.assert_allclose(lin[:2].imag, 2 * np.pi * np.array([19.9, 1000.0]), rtol=1e-12)


def test_start_poles_refuse_an_unknown_spacing():
    """A typo ('linaer') silently meant logarithmic."""
    from fts_tool.ident.vectfit import start_poles

    with pytest.raises(InputError, match=r"spacing.*'linear' or 'log'.*'linaer'"):
        start_poles(_F, 4, "linaer")


def _h():
    s = 2j * np.pi * _F
    w0 = 2 * np.pi * 600  # a mode at 600 Hz
    return 1 / ((s / w0) ** 2 + 0.02 * s / w0 + 1)


@pytest.mark.parametrize(("kw", "name"), [
    (dict(n_poles=2, n_zeros=5), "n_zeros"), (dict(n_poles=2, n_zeros=-1), "n_zeros"),
    (dict(n_poles=0), "n_poles"), (dict(n_poles=-2), "n_poles"), (dict(n_pairs=0), "n_pairs")])
def test_vector_fit_refuses_orders_it_cannot_fit(kw, name):
    """n_zeros > n_poles silently gave n_poles - 1 zeros; n_poles=0 silently became 2."""
    from fts_tool.ident.vectfit import vector_fit

    with pytest.raises(InputError, match=name):
        vector_fit(_F, _h(), **kw)


def test_vector_fit_orders_as_asked():
    from fts_tool.ident.vectfit import vector_fit

    fit = vector_fit(_F, _h(), n_poles=2, n_zeros=0)
    assert fit.poles.size == 2 and fit.zeros.size == 0
    np.testing.assert_allclose(np.sort(np.abs(fit.poles)), [2 * np.pi * 600] * 2, rtol=1e-6)
    assert vector_fit(_F, _h()).poles.size == 2  # neither n_poles nor n_pairs: 2


def test_the_common_pole_fits_refuse_more_zeros_than_poles():
    from fts_tool.ident.vectfit import fit_from_poles, start_poles, vector_fit_multi

    with pytest.raises(InputError, match="n_zeros"):
        vector_fit_multi(_F, _h()[:, None], n_poles=2, n_zeros=3)
    with pytest.raises(InputError, match="n_zeros"):
        fit_from_poles(_F, _h(), np.ones(_F.size), start_poles(_F, 2), 3)
