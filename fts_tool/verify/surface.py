"""The surface file of the periodic scenario (TOML, SI units).

Layout (every table but ``[surface]`` is optional; terms and the height map add up)::

    [surface]
    name = "micro-grid"
    aperture_radius_m = 2e-3          # the cut starts here and moves in by the feed

    [[surface.terms]]                 # the FTS paper's Sec. V micro-grid
    kind = "grid"                     # A (cos 2 pi x / P_x + sin 2 pi y / P_y)
    amplitude_m = 1.25e-6
    period_x_m = 250e-6
    period_y_m = 250e-6

    [[surface.terms]]
    kind = "tilt"                     # s_x x + s_y y
    slope_x = 1e-4

    [[surface.terms]]
    kind = "sphere"                   # sag of a sphere of radius R centred at (x_0, y_0)
    radius_m = 0.05
    center_x_m = 1e-3

    [surface.polar]                   # heights on a polar grid, bilinear, periodic in angle
    radius_m = [0.0, 1e-3, 2e-3]      # increasing
    angle_rad = [0.0, 1.5708, 3.1416, 4.7124]   # increasing, within one turn
    height_m = [[0, 0, 0, 0], [0, 1e-7, 0, -1e-7], [0, 2e-7, 0, -2e-7]]  # rows: radii
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..errors import InputError
from ..io import read_toml
from ..sim.surface import TERM_KINDS, PolarMap, Surface, SurfaceTerm
from .requirements import only_table

__all__ = ["load_surface", "surface_from_dict"]

_TERM_KEYS = {
    "grid": ("amplitude_m", "period_x_m", "period_y_m"),
    "tilt": ("slope_x", "slope_y"),
    "sphere": ("radius_m", "center_x_m", "center_y_m"),
}
_POSITIVE = ("period_x_m", "period_y_m", "radius_m")


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"expected a finite number, found {value!r}", where=where)
    return float(value)


def _term(item: Any, where: str) -> SurfaceTerm:
    if not isinstance(item, dict):
        raise InputError("expected a [[surface.terms]] table", where=where)
    kind = item.get("kind")
    if kind not in TERM_KINDS:
        raise InputError(f"unknown kind {kind!r}; expected one of: {', '.join(TERM_KINDS)}",
                         where=f"{where}.kind")
    valid = _TERM_KEYS[kind]
    values: dict[str, float] = {}
    for key, value in item.items():
        if key == "kind":
            continue
        if key not in valid:
            raise InputError(f"unknown key {key!r} for a {kind} term; valid keys: "
                             f"{', '.join(valid)}", where=where)
        values[key] = _number(value, f"{where}.{key}")
        if key in _POSITIVE and not values[key] > 0:
            raise InputError(f"expected a positive length, found {value!r}",
                             where=f"{where}.{key}")
    required = {"grid": valid, "sphere": ("radius_m",), "tilt": ()}[kind]
    missing = [k for k in required if k not in values]
    found = ", ".join(values) or "none of its keys"
    if missing:
        raise InputError(f"a {kind} term needs {', '.join(missing)}; expected "
                         f"{', '.join(required)}, found {found}", where=where)
    if not values:  # a tilt term: every key is optional, but one of them is needed
        raise InputError(f"a {kind} term needs {' or '.join(valid)}; expected at least one, "
                         f"found {found}", where=where)
    return SurfaceTerm(kind=kind, **values)


def _vector(value: Any, where: str, at_least: int) -> np.ndarray:
    if not isinstance(value, list) or len(value) < at_least:
        raise InputError(f"expected a list of at least {at_least} numbers", where=where)
    out = np.array([_number(v, where) for v in value])
    if np.any(np.diff(out) <= 0):
        raise InputError("expected increasing values", where=where)
    return out


def _polar(table: Any, where: str) -> PolarMap:
    if not isinstance(table, dict):
        raise InputError("expected a [surface.polar] table", where=where)
    unknown = set(table) - {"radius_m", "angle_rad", "height_m"}
    if unknown:
        raise InputError(f"unknown key(s) {sorted(unknown)}; valid keys: radius_m, angle_rad, "
                         "height_m", where=where)
    r = _vector(table.get("radius_m"), f"{where}.radius_m", 2)
    a = _vector(table.get("angle_rad"), f"{where}.angle_rad", 2)
    if r[0] < 0 or a[0] < 0 or a[-1] >= 2 * np.pi:
        raise InputError("expected radii >= 0 and angles in [0, 2 pi)", where=where)
    rows = table.get("height_m")
    if not isinstance(rows, list) or len(rows) != r.size or any(
            not isinstance(row, list) or len(row) != a.size for row in rows):
        raise InputError(f"expected {r.size} rows (one per radius) of {a.size} heights (one "
                         "per angle)", where=f"{where}.height_m")
    z = np.array([[_number(v, f"{where}.height_m") for v in row] for row in rows])
    return PolarMap(r, a, z)


def surface_from_dict(data: dict[str, Any], where: str = "${surface}") -> Surface:
    """A :class:`fts_tool.sim.Surface` from the decoded TOML (module docstring).

    Parameters
    ----------
    data : dict
        The decoded TOML document; its only top-level table is ``[surface]``.
    where : str
        Where it came from (the file's path), for the error messages.

    Returns
    -------
    Surface
        The aperture radius (m), the terms, the polar height map (or None) and the name
        (default ``"surface"``).

    Raises
    ------
    InputError
        Another top-level table or an unknown key; an aperture radius that is missing, not a
        finite number or not positive; terms that are not a list of tables, of an unknown kind,
        with an unknown or missing key (a tilt term: neither slope), a non-finite value or a
        non-positive period or radius; a polar map with an unknown key, fewer than two radii or
        angles, radii or angles not increasing, a negative one or an angle of 2 pi or more, or
        heights that are not one row per radius of one finite value per angle; neither terms nor
        a polar map; a name that is not a string.
    """
    table = only_table(data, "surface", where)
    unknown = set(table) - {"name", "aperture_radius_m", "terms", "polar"}
    if unknown:
        raise InputError(f"unknown key(s) {sorted(unknown)}; valid keys: name, "
                         "aperture_radius_m, terms, polar", where=f"{where}: surface")
    radius = _number(table.get("aperture_radius_m"), f"{where}: surface.aperture_radius_m")
    if not radius > 0:
        raise InputError(f"expected a positive aperture radius, found {radius:g} m",
                         where=f"{where}: surface.aperture_radius_m")
    raw_terms = table.get("terms", [])
    if not isinstance(raw_terms, list):
        raise InputError("expected [[surface.terms]] tables", where=f"{where}: surface.terms")
    terms = tuple(_term(t, f"{where}: surface.terms[{i}]") for i, t in enumerate(raw_terms))
    polar = _polar(table["polar"], f"{where}: surface.polar") if "polar" in table else None
    if not terms and polar is None:
        raise InputError("expected [[surface.terms]] or a [surface.polar] height map",
                         where=f"{where}: surface")
    name = table.get("name", "surface")
    if not isinstance(name, str):
        raise InputError(f"expected a string, found {name!r}", where=f"{where}: surface.name")
    return Surface(radius, terms, polar, name)


def load_surface(path: str | os.PathLike[str]) -> Surface:
    """Read a surface file (module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file, SI units (m, rad).

    Returns
    -------
    Surface
        The surface (:func:`surface_from_dict`).

    Raises
    ------
    InputError
        The file cannot be read or is not TOML (:func:`fts_tool.io.read_toml`), or its
        content is invalid (:func:`surface_from_dict`).
    """
    return surface_from_dict(read_toml(path), str(path))
