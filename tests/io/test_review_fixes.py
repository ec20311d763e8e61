"""Findings of the io/ident code review: each test failed before its fix."""

from __future__ import annotations

import numpy as np
import pytest

from fts_tool.errors import InputError
from fts_tool.io.frf_formats import frf_layout
from fts_tool.io.readers import read_frf_csv


@pytest.mark.parametrize(("name", "scale"), [
    ("f (mHz)", 1e-3), ("f (MHz)", 1e6), ("Frequency (kHz)", 1e3), ("Frequency (KHz)", 1e3),
    ("f [Hz]", 1.0), ("f [HZ]", 1.0), ("freq (mhz)", 1e-3)])
def test_frequency_unit_prefix_keeps_its_case(name, scale):
    """SI prefixes are case-sensitive: m is milli (1e-3), M mega (1e6); lowercasing the
    unit read 'f (mHz)' as megahertz, 1e9 too large."""
    assert frf_layout([name, "re", "im"], "x").freq_scale == scale


def test_a_millihertz_column_is_read_in_hz(tmp_path):
    p = tmp_path / "slow.csv"
    p.write_text("f (mHz),re,im\n" + "\n".join(f"{k * 100},1,0" for k in range(1, 11)))
    f = read_frf_csv(p).freq_hz
    np.testing.assert_allclose(f, 0.1 * np.arange(1, 11), rtol=1e-12)


def test_an_unknown_frequency_unit_lists_the_known_ones():
    with pytest.raises(InputError, match=r"'f \(GHz\)'.*mHz.*MHz"):
        frf_layout(["f (GHz)", "re", "im"], "x")
