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


def test_a_2d_frf_array_is_refused_with_the_layouts_it_could_be(tmp_path):
    """H of shape (n, 2) does not say whether its columns are outputs or inputs: an
    InputError naming the array and the 3-D layouts (read_frf_arrays raised IndexError)."""
    from fts_tool.io.readers import read_frf_arrays

    p = tmp_path / "two.npz"
    np.savez(p, freq_hz=np.arange(1.0, 51.0), H=np.ones((50, 2), complex))
    with pytest.raises(InputError) as e:
        read_frf_arrays(p)
    msg = str(e.value)
    assert "\n" not in msg and "'H'" in msg and "(50, 2)" in msg
    assert "(n, outputs, inputs)" in msg and "(50, 2, 1)" in msg and "(50, 1, 2)" in msg


def test_frf_arrays_in_the_documented_layouts_still_read(tmp_path):
    from fts_tool.io.readers import FrfMatrix, FrfTable, read_frf_arrays

    f = np.arange(1.0, 51.0)
    one = tmp_path / "one.npz"
    np.savez(one, freq_hz=f, H=np.full((50, 1), 2.0 + 0j))  # MATLAB's column vector
    t = read_frf_arrays(one)
    assert isinstance(t, FrfTable) and t.h.shape == (50,)
    mat = tmp_path / "mat.npz"
    np.savez(mat, freq_hz=f, H=np.ones((2, 3, 50), complex))  # frd layout (o, i, n)
    m = read_frf_arrays(mat)
    assert isinstance(m, FrfMatrix) and m.h.shape == (50, 2, 3)


def test_a_coherence_of_another_shape_than_the_response_is_refused(tmp_path):
    from fts_tool.io.readers import read_frf_arrays

    p = tmp_path / "coh.npz"
    np.savez(p, freq_hz=np.arange(1.0, 51.0), H=np.ones((50, 2, 2), complex),
             coherence=np.ones(50))
    with pytest.raises(InputError, match=r"'coherence'.*\(50, 2, 2\).*\(50,\)"):
        read_frf_arrays(p)


def _record(path, header):
    k = np.arange(200)
    path.write_text(header + "\n" + "\n".join(
        f"{i * 1e-3},{np.sin(i / 3)},{np.cos(i / 5)},{np.sin(i / 7)}" for i in k))
    return path


def test_a_multi_input_time_column_in_mm_is_refused(tmp_path):
    """The several-inputs path took 't_mm' as a time in mm, scaled by 1e-3 (fs 1e6 Hz
    instead of an error); the one-input path already refused it."""
    from fts_tool.io.readers import read_measurement

    p = _record(tmp_path / "m.csv", "t_mm,u1,u2,y")
    with pytest.raises(InputError) as e:
        read_measurement(p)
    assert "'t_mm'" in str(e.value) and "time" in str(e.value) and "'mm'" in str(e.value)


@pytest.mark.parametrize("header", ["t,u1,u2,y_ms", "t,u,y_ms,x"])
def test_a_signal_column_whose_name_says_a_time_unit_is_refused(tmp_path, header):
    """'y_ms' is no output in milliseconds: resolve_unit returned 'ms' as the output unit
    (and 's' as the record's output SI unit)."""
    from fts_tool.io.readers import read_measurement

    p = _record(tmp_path / "m.csv", header)
    with pytest.raises(InputError) as e:
        read_measurement(p)
    assert "'y_ms'" in str(e.value) and "'ms'" in str(e.value) and "signal unit" in str(e.value)


def test_time_and_signal_units_from_the_names_still_apply(tmp_path):
    from fts_tool.io.readers import read_measurement

    p = _record(tmp_path / "m.csv", "t_ms,u1_mV,u2_mV,y_um")
    ms = read_measurement(p)
    assert ms.fs == pytest.approx(1e6, rel=1e-9)  # steps of 1e-3 ms
    assert ms.input_unit == "V" and ms.output_unit == "m"
    np.testing.assert_allclose(ms.y[0, :, 0], 1e-6 * np.sin(np.arange(200) / 7), rtol=1e-9)


def test_signal_columns_asked_are_looked_up():
    """Asked columns were returned as given, unchecked: a missing one then met the
    'several inputs' refusal instead of 'missing column'; a base name now gives the column."""
    from fts_tool.io.multi import signal_columns

    names = ["t", "u1 [mV]", "u2 [mV]", "y_um"]
    assert signal_columns(names, ["u2", "y_um"], "u", "f", "input") == ["u2 [mV]", "y_um"]
    with pytest.raises(InputError, match=r"missing column 'nope'.*u1 \[mV\]"):
        signal_columns(names, ["nope"], "u", "f", "input")


def test_a_missing_input_column_is_said_to_be_missing(tmp_path):
    from fts_tool.io.readers import read_measurement

    p = _record(tmp_path / "m.csv", "t,u1,u2,y")
    with pytest.raises(InputError, match="missing column 'nope'"):
        read_measurement(p, input_col="nope")


def test_several_columns_with_the_base_name_u_are_ambiguous():
    """'u_V' and 'u_mV' both have the base name 'u': the last one won silently."""
    from fts_tool.io.multi import signal_columns

    with pytest.raises(InputError, match=r"'u' is ambiguous: u_V, u_mV"):
        signal_columns(["t", "u_V", "u_mV", "y"], None, "u", "f", "input")
    assert signal_columns(["t", "u", "u_mV", "y"], None, "u", "f", "input") == ["u"]
