"""Surfaces for diamond turning and the FTS command that cuts them.

A part turns at F revolutions per second while the tool moves in along a radius by the feed
per revolution; at time t the tool is at radius rho(t) = R_0 - feed F t and angle
theta(t) = 2 pi F t, i.e. at x = rho cos theta, y = rho sin theta. The slide that carries the
FTS cuts the rotationally symmetric part of the surface (its mean over theta at each radius);
the FTS cuts the rest:

    r(t) = z(x(t), y(t)) - mean_theta z(rho(t) cos theta, rho(t) sin theta).

A surface is a sum of standard terms and/or a height map on a polar grid (all SI):

- ``grid``: A (cos(2 pi x / P_x) + sin(2 pi y / P_y)), the micro-grid of the FTS paper's
  Sec. V (A_s = 1.25 um, 250 um period);
- ``tilt``: s_x x + s_y y;
- ``sphere``: the sag R - sqrt(R^2 - (x - x_0)^2 - (y - y_0)^2) of a sphere of radius R
  centred off the axis at (x_0, y_0);
- a polar height map z(rho_i, theta_j), bilinear in (rho, theta), periodic in theta.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["SurfaceTerm", "PolarMap", "Surface", "tool_path", "TERM_KINDS"]

Array = NDArray[np.float64]
TERM_KINDS = ("grid", "tilt", "sphere")
ROTATIONAL_MEAN_POINTS = 720


@dataclass(frozen=True)
class SurfaceTerm:
    """One standard term (see the module docstring); unused fields stay 0."""

    kind: str
    amplitude_m: float = 0.0
    period_x_m: float = 0.0
    period_y_m: float = 0.0
    slope_x: float = 0.0
    slope_y: float = 0.0
    radius_m: float = 0.0
    center_x_m: float = 0.0
    center_y_m: float = 0.0

    def height(self, x: Array, y: Array) -> Array:
        """z at the points (x, y), m."""
        if self.kind == "grid":
            return np.asarray(self.amplitude_m * (np.cos(2 * np.pi * x / self.period_x_m)
                                                  + np.sin(2 * np.pi * y / self.period_y_m)))
        if self.kind == "tilt":
            return np.asarray(self.slope_x * x + self.slope_y * y)
        d2 = (x - self.center_x_m) ** 2 + (y - self.center_y_m) ** 2
        if np.any(d2 >= self.radius_m**2):
            raise InputError(f"the tool path leaves the sphere of radius {self.radius_m:g} m "
                             f"centred at ({self.center_x_m:g}, {self.center_y_m:g}) m",
                             where="${surface}: sphere")
        return np.asarray(self.radius_m - np.sqrt(self.radius_m**2 - d2))


@dataclass(frozen=True)
class PolarMap:
    """Heights ``height_m[i, j]`` at radius ``radius_m[i]`` (increasing) and angle
    ``angle_rad[j]`` (increasing, within one turn)."""

    radius_m: Array
    angle_rad: Array
    height_m: Array

    def height(self, rho: Array, theta: Array) -> Array:
        """Bilinear in (rho, theta), periodic in theta."""
        r, a, z = self.radius_m, self.angle_rad, self.height_m
        lo, hi = float(r[0]), float(r[-1])
        if np.any(rho < lo - 1e-12) or np.any(rho > hi + 1e-12):
            raise InputError(f"the tool path (radius {float(np.min(rho)):.4g} to "
                             f"{float(np.max(rho)):.4g} m) leaves the height map's radii "
                             f"{lo:.4g} to {hi:.4g} m", where="${surface}: grid.radius_m")
        i = np.clip(np.searchsorted(r, rho, side="right") - 1, 0, r.size - 2)
        fr = np.clip((rho - r[i]) / (r[i + 1] - r[i]), 0.0, 1.0)
        ang = np.mod(theta - a[0], 2 * np.pi) + a[0]
        ext = np.append(a, a[0] + 2 * np.pi)
        j = np.clip(np.searchsorted(ext, ang, side="right") - 1, 0, a.size - 1)
        fa = (ang - ext[j]) / (ext[j + 1] - ext[j])
        j1 = (j + 1) % a.size
        row0 = z[i, j] * (1 - fa) + z[i, j1] * fa
        row1 = z[i + 1, j] * (1 - fa) + z[i + 1, j1] * fa
        return np.asarray(row0 * (1 - fr) + row1 * fr)


@dataclass(frozen=True)
class Surface:
    """A surface: the cut starts at ``aperture_radius_m``; ``terms`` and ``polar`` add up."""

    aperture_radius_m: float
    terms: tuple[SurfaceTerm, ...] = ()
    polar: PolarMap | None = None
    name: str = "surface"
    notes: tuple[str, ...] = field(default=())

    def height(self, rho: Array, theta: Array) -> Array:
        """z at polar coordinates (rho, theta), m."""
        x, y = rho * np.cos(theta), rho * np.sin(theta)
        z = np.zeros(np.broadcast(rho, theta).shape)
        for term in self.terms:
            z = z + term.height(x, y)
        if self.polar is not None:
            z = z + self.polar.height(rho, theta)
        return z


def tool_path(surface: Surface, t: Array, frequency_hz: float, feed_m: float
              ) -> tuple[Array, Array, Array]:
    """(r, rho, theta): the FTS command at the times ``t`` (module docstring), the radius and the
    angle of the tool there.

    The rotational mean is computed on 720 angles at 4 radii per revolution and interpolated
    linearly in radius between them (for a sphere of radius R the interpolation error is at
    most feed^2 / (128 R)).

    Parameters
    ----------
    surface : Surface
        The surface to cut; the tool starts at its aperture radius.
    t : ndarray of float
        Times, s.
    frequency_hz : float
        Spindle revolutions per second, Hz.
    feed_m : float
        Radial feed per revolution, m (>= 0).

    Returns
    -------
    r : ndarray of float
        The FTS command (surface height minus its rotational mean), m.
    rho : ndarray of float
        The tool's radius, m.
    theta : ndarray of float
        The spindle angle, rad.

    Raises
    ------
    InputError
        A negative or non-finite feed, or a cut that reaches the centre within ``t``.
    """
    if not (math.isfinite(feed_m) and feed_m >= 0):
        raise InputError(f"expected a non-negative feed per revolution, found {feed_m} m",
                         where="${feed_m}")
    r0 = surface.aperture_radius_m
    revs = frequency_hz * float(t[-1]) if t.size else 0.0
    inner = r0 - feed_m * revs
    if inner <= 0:
        raise InputError(f"the cut reaches the centre after {r0 / feed_m:.4g} revolutions "
                         f"(aperture radius {r0:g} m, feed {feed_m:g} m per revolution)",
                         where="${revolutions}")
    rho = r0 - feed_m * frequency_hz * t
    theta = 2 * np.pi * frequency_hz * t
    z = surface.height(rho, theta)
    # the rotational mean at a set of radii across the cut, interpolated (it varies slowly)
    radii = np.linspace(inner, r0, max(2, int(math.ceil(4 * revs)) + 2))
    ring = np.linspace(0.0, 2 * np.pi, ROTATIONAL_MEAN_POINTS, endpoint=False)
    means = surface.height(radii[:, None], ring[None, :]).mean(axis=1)
    r = z - np.interp(rho, radii, means)
    return np.asarray(r, dtype=float), rho, theta
