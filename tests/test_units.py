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


def test_counts_is_a_dimensionless_signal_unit_of_its_own():
    """An encoder's output in counts (issue 27 item 5): accepted as a plant's unit, spelled
    count/cnt/cts too, never converted to or from a length."""
    from fts_tool.artefacts import parse_artefact
    from fts_tool.units import parse_unit, si_unit

    assert parse_unit("cnt") == parse_unit("count") == "counts" and si_unit("cts") == "counts"
    assert to_si(4096.0, "counts") == 4096.0
    p = parse_artefact({"schema": "fts.plant/1", "units": {"input": "V", "output": "counts"},
                        "model": {"structure": "rational", "num": [800.0], "den": [1.0, 1.0]}},
                       "plant")
    assert p.units.output == "counts"
    with pytest.raises(ValueError, match="not a length"):
        parse_unit("counts", like="m")


@pytest.mark.parametrize(("text", "si"), [
    ("3 m/s^2", 3.0), ("3 m/s2", 3.0), ("3m/s^2", 3.0), ("2.5 m/s²", 2.5), ("-1e-3 m/s2", -1e-3),
    ("4", 4.0)])
def test_quantity_with_a_unit_ending_in_a_digit(text, si):
    """A unit whose spelling ends in a digit ('m/s^2', 'm/s2') after the number (the last
    digit was taken as the number's end: 'expected a number')."""
    assert parse_quantity(text, default_unit="m/s^2") == pytest.approx(si, rel=1e-15)


@pytest.mark.parametrize(("text", "si"), [("5e-3mm", 5e-6), (".5 um", 5e-7), ("2. mm", 2e-3),
                                         ("+7nm", 7e-9), ("1E2 um", 1e-4)])
def test_quantity_number_forms(text, si):
    assert parse_quantity(text, default_unit="m") == pytest.approx(si, rel=1e-15)


@pytest.mark.parametrize("text", ["mm", "", "x3 mm", "3 4 mm", "1e mm"])
def test_quantity_without_a_number_names_the_text(text):
    with pytest.raises(InputError, match="feed"):
        parse_quantity(text, default_unit="m", where="feed")
