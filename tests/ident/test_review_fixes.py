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
