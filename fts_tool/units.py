"""Unit parsing and conversion at the edges of the tool.

Everything inside fts is SI. Units written by users ("um", "µm", "kHz", "mV") are converted here,
once, when a value enters or leaves the tool.
"""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING, overload

from .errors import InputError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["UNITS", "SIGNAL_UNITS", "parse_unit", "to_si", "from_si", "si_unit", "parse_quantity",
           "parse_level", "hz_to_rad_s", "rad_s_to_hz"]

# unit -> (SI unit, factor to SI)
UNITS: dict[str, tuple[str, float]] = {
    "m": ("m", 1.0),
    "mm": ("m", 1e-3),
    "um": ("m", 1e-6),
    "nm": ("m", 1e-9),
    "V": ("V", 1.0),
    "mV": ("V", 1e-3),
    "kV": ("V", 1e3),
    "A": ("A", 1.0),
    "mA": ("A", 1e-3),
    "N": ("N", 1.0),
    "mN": ("N", 1e-3),
    "rad": ("rad", 1.0),
    "mrad": ("rad", 1e-3),
    "urad": ("rad", 1e-6),
    # further signal units of actuators and sensors beyond a positioning stage (a heater in W
    # to a temperature in K, a pressure loop, a velocity or an angular-rate sensor, a torque)
    "W": ("W", 1.0),
    "mW": ("W", 1e-3),
    "kW": ("W", 1e3),
    "K": ("K", 1.0),
    "mK": ("K", 1e-3),
    "Pa": ("Pa", 1.0),
    "kPa": ("Pa", 1e3),
    "MPa": ("Pa", 1e6),
    "m/s": ("m/s", 1.0),
    "mm/s": ("m/s", 1e-3),
    "um/s": ("m/s", 1e-6),
    "m/s^2": ("m/s^2", 1.0),
    "rad/s": ("rad/s", 1.0),
    "mrad/s": ("rad/s", 1e-3),
    "N*m": ("N*m", 1.0),
    "mN*m": ("N*m", 1e-3),
    # an encoder's or a DAC's unit: dimensionless, kept as its own unit so a plant in
    # counts/V is never read as m/V
    "counts": ("counts", 1.0),
    "Hz": ("Hz", 1.0),
    "kHz": ("Hz", 1e3),
    "s": ("s", 1.0),
    "ms": ("s", 1e-3),
    "us": ("s", 1e-6),
}

_ALIASES = {"µm": "um", "μm": "um", "micron": "um", "µrad": "urad", "μrad": "urad",
            "µs": "us", "μs": "us", "hz": "Hz", "khz": "kHz", "v": "V", "mv": "mV",
            "µm/s": "um/s", "μm/s": "um/s", "m/s2": "m/s^2", "m/s²": "m/s^2", "Nm": "N*m",
            "N.m": "N*m", "N·m": "N*m", "mNm": "mN*m",
            "count": "counts", "cnt": "counts", "cts": "counts"}


_KINDS = {"m": "a length", "V": "a voltage", "A": "a current", "N": "a force",
          "rad": "an angle", "Hz": "a frequency", "s": "a time", "W": "a power",
          "K": "a temperature difference", "Pa": "a pressure", "m/s": "a velocity",
          "m/s^2": "an acceleration", "rad/s": "an angular rate", "N*m": "a torque",
          "counts": "a count"}


def parse_unit(unit: str, *, where: str = "unit", like: str | tuple[str, ...] | None = None
               ) -> str:
    """Return the canonical spelling of ``unit`` or raise :class:`InputError` listing known
    ones: only those of ``like``'s dimension(s) when given ("m" -> m, mm, um, nm).

    Surrounding blanks are stripped and aliases are resolved ("µm", "micron" -> "um",
    "hz" -> "Hz", "Nm" -> "N*m", "cnt" -> "counts"); the result is a key of :data:`UNITS`.

    Parameters
    ----------
    unit : str
        The unit as written by the user, e.g. ``"um"``, ``"µm"``, ``"kHz"``.
    where : str, optional
        Location put in front of the error message (the field or option the unit came from).
    like : str or tuple of str, optional
        Unit(s) whose SI dimension(s) ``unit`` must have: ``"m"`` accepts m, mm, um, nm;
        ``SIGNAL_UNITS`` accepts any signal unit. Aliases are accepted here too. None (default)
        accepts every known unit.

    Returns
    -------
    str
        The canonical unit name, a key of :data:`UNITS` (e.g. ``"um"`` for ``" µm "``).

    Raises
    ------
    InputError
        ``unit`` is not a known unit or alias, or it is known but its SI unit is not one of
        those of ``like``; the message lists the admissible units.
    """
    name = unit.strip()
    name = _ALIASES.get(name, name)
    wanted = None if like is None else {UNITS[_ALIASES.get(u, u)][0] for u in
                                        ((like,) if isinstance(like, str) else like)}
    if name in UNITS and (wanted is None or UNITS[name][0] in wanted):
        return name
    known = ", ".join(k for k, (b, _) in UNITS.items() if wanted is None or b in wanted)
    kind = "" if not wanted else (_KINDS[next(iter(wanted))] if len(wanted) == 1
                                  else "a signal unit")
    if name not in UNITS:
        lead = f"unknown unit {unit!r}; expected " + (f"{kind}: " if kind else "one of: ")
    else:
        lead = f"unit {unit!r} is not {kind}; expected one of: "
    raise InputError(lead + known, where=where)


# what a measured input or output can be in (SI; temperatures in K, as differences: no
# offset unit such as degC, whose conversion is not a factor)
SIGNAL_UNITS = ("m", "V", "A", "N", "rad", "W", "K", "Pa", "m/s", "m/s^2", "rad/s", "N*m",
                "counts")


def si_unit(unit: str) -> str:
    """The SI unit a unit converts to ("um" -> "m").

    Parameters
    ----------
    unit : str
        A known unit or alias (see :func:`parse_unit`).

    Returns
    -------
    str
        Its SI unit, e.g. ``"m"`` for ``"um"``, ``"Hz"`` for ``"kHz"``.

    Raises
    ------
    InputError
        ``unit`` is unknown (raised by :func:`parse_unit`).
    """
    return UNITS[parse_unit(unit)][0]


def to_si(value: float, unit: str) -> float:
    """Convert ``value`` given in ``unit`` to SI.

    Parameters
    ----------
    value : float
        The value in ``unit`` (a numpy array also works: the conversion is one product).
    unit : str
        A known unit or alias (see :func:`parse_unit`), e.g. ``"um"``.

    Returns
    -------
    float
        ``value`` in the SI unit of ``unit`` (``to_si(5, "um")`` is 5e-6, m).

    Raises
    ------
    InputError
        ``unit`` is unknown (raised by :func:`parse_unit`).
    """
    return value * UNITS[parse_unit(unit)][1]


def from_si(value: float, unit: str) -> float:
    """Convert an SI ``value`` to ``unit``.

    Parameters
    ----------
    value : float
        The value in the SI unit of ``unit`` (a numpy array also works).
    unit : str
        The target unit, a known unit or alias (see :func:`parse_unit`), e.g. ``"um"``.

    Returns
    -------
    float
        ``value`` expressed in ``unit`` (``from_si(5e-6, "um")`` is 5.0).

    Raises
    ------
    InputError
        ``unit`` is unknown (raised by :func:`parse_unit`).
    """
    return value / UNITS[parse_unit(unit)][1]


_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def parse_quantity(text: str, *, default_unit: str, where: str = "value") -> float:
    """Parse "0.01mm", "5 um" or "3.2" (in ``default_unit``) into an SI float.

    The number is the leading decimal (sign, digits, ``.``, an exponent such as ``e-3``); the
    rest, blanks stripped, is the unit (which may end in a digit: "3 m/s2"); a bare number is
    read in ``default_unit``.

    Parameters
    ----------
    text : str
        A number optionally followed by a unit, with or without a blank between them.
    default_unit : str
        Unit of a bare number; a written unit must have the same SI dimension (it is passed as
        ``like`` to :func:`parse_unit`).
    where : str, optional
        Location put in front of an error message (the field or option being parsed).

    Returns
    -------
    float
        The value in the SI unit of ``default_unit`` (``"5 um"`` -> 5e-6, m).

    Raises
    ------
    InputError
        The text does not start with a number, or what follows it is not a known unit of
        the dimension of ``default_unit``.
    """
    # the number is read from the front (a decimal, optionally with an exponent), so that a
    # unit may end in a digit ("m/s^2", "m/s2"; reading the unit from the back took its
    # final digit for the number's)
    s = text.strip()
    m = _NUMBER.match(s)
    if m is None:
        raise InputError(f"expected a number with an optional unit, found {text!r}",
                         where=where)
    unit = s[m.end():].strip() or default_unit
    return to_si(float(m.group()), parse_unit(unit, where=where, like=default_unit))


def parse_level(text: str, *, where: str = "value") -> tuple[float, bool]:
    """A non-negative level "0.5%" (relative: 0.005, True) or "2e-9" (absolute, False).

    Parameters
    ----------
    text : str
        A number, or a number followed directly by ``%`` (a percentage, divided by 100).
        No unit is read: an absolute level is taken as already in SI.
    where : str, optional
        Location put in front of an error message (the field or option being parsed).

    Returns
    -------
    value : float
        The level: a fraction when relative (``"0.5%"`` -> 0.005), else the number as given.
    relative : bool
        True when ``text`` ended in ``%``.

    Raises
    ------
    InputError
        ``text`` is not a number or a percentage, or the level is negative, NaN or infinite.
    """
    s = text.strip()
    relative = s.endswith("%")
    try:
        value = float(s[:-1] if relative else s) / (100 if relative else 1)
    except ValueError:
        raise InputError(f"expected a number or a percentage, found {text!r}",
                         where=where) from None
    if not (value >= 0 and math.isfinite(value)):
        raise InputError(f"expected a finite, non-negative level, found {text!r}", where=where)
    return value, relative


_TWO_PI = 2.0 * math.pi


@overload
def hz_to_rad_s(f_hz: float) -> float: ...
@overload
def hz_to_rad_s(f_hz: NDArray[np.float64]) -> NDArray[np.float64]: ...


def hz_to_rad_s(f_hz: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
    """A frequency in Hz as an angular frequency in rad/s (omega = 2 pi f).

    The one Hz -> rad/s conversion of fts: a ``*_hz`` value becomes an ``omega`` /
    ``*_rad_s`` one here, never by a hand-written ``2 * pi`` (where 2 pi is physics, e.g. a
    phase 2 pi f t, it stays).

    Parameters
    ----------
    f_hz : float or ndarray
        Frequency, Hz.

    Returns
    -------
    float or ndarray
        Angular frequency, rad/s (same shape).
    """
    return f_hz * _TWO_PI


@overload
def rad_s_to_hz(omega: float) -> float: ...
@overload
def rad_s_to_hz(omega: NDArray[np.float64]) -> NDArray[np.float64]: ...


def rad_s_to_hz(omega: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
    """An angular frequency in rad/s as a frequency in Hz (f = omega / (2 pi)).

    Parameters
    ----------
    omega : float or ndarray
        Angular frequency, rad/s.

    Returns
    -------
    float or ndarray
        Frequency, Hz (same shape).
    """
    return omega / _TWO_PI
