import pytest

from fts_tool.errors import InputError
from fts_tool.units import parse_quantity, parse_unit, to_si


def test_micrometre_spellings():
    assert parse_unit("µm") == parse_unit("um") == "um"
    assert to_si(5, "um") == pytest.approx(5e-6, rel=1e-15)
    assert to_si(2, "kHz") == 2000.0
    assert to_si(3, "mV") == pytest.approx(3e-3)


def test_unknown_unit_lists_known():
    with pytest.raises(InputError) as e:
        parse_unit("furlong")
    assert "furlong" in str(e.value) and "um" in str(e.value) and "kHz" in str(e.value)


def test_quantity():
    assert parse_quantity("0.01mm", default_unit="m") == pytest.approx(1e-5)
    assert parse_quantity("3", default_unit="um") == pytest.approx(3e-6)
    with pytest.raises(InputError):
        parse_quantity("3 V", default_unit="m")
