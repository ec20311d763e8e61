"""Calibration of the FTS template's unstated dimensions against Table II (analytical column).

The FTS paper gives the six Table I dimensions but not the out-of-plane thickness b, the
linkage-bar thickness, the end-effector size or the input-arm length. Those five were fitted,
by least squares on the log-ratios, to the four numbers of Table II's analytical column
(k_in, k_out, f_o, A_r) within :data:`BOUNDS`, and the result was written once, rounded, into
``templates/fts_zhu2019.toml`` as its defaults. So k_in, k_out, f_o and A_r at Table I are a
*fit*, not a prediction: ``docs/reproduction.md`` says so, and this module lets the table and
the tests re-run the fit (``benchmarks/calibrate_mechanism.py`` prints it).

Five parameters for four numbers: with wider bounds (:data:`RELAXED_BOUNDS`) the fit is exact
and not unique (the end-effector enters only through its mass, h_e * w_e): pin w_e at any
value and the other four fit exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .model import Mechanism
from .optimize import OptimizeConfig
from .performance import Performance, evaluate

__all__ = ["TARGETS", "NAMES", "BOUNDS", "RELAXED_BOUNDS", "Calibration", "calibrate"]

# Table II, analytical column (SI)
TARGETS = {"k_in_n_per_m": 28.32e6, "k_out_n_per_m": 4.63e6, "f1_hz": 2949.0,
           "amplification": 1.91}
# b, linkage-bar thickness, end-effector height and length, input-arm length (m)
NAMES = ("b", "t_bar", "h_e", "l_arm", "w_e")
BOUNDS = {"b": (5e-3, 40e-3), "t_bar": (0.8e-3, 4e-3), "h_e": (2e-3, 15e-3),
          "l_arm": (2e-3, 15e-3), "w_e": (8e-3, 20e-3)}
RELAXED_BOUNDS = {"b": (1e-3, 100e-3), "t_bar": (0.3e-3, 10e-3), "h_e": (0.3e-3, 30e-3),
                  "l_arm": (0.5e-3, 60e-3), "w_e": (2e-3, 60e-3)}


@dataclass(frozen=True)
class Calibration:
    """A least-squares fit of :data:`NAMES` to :data:`TARGETS` at a design.

    Attributes
    ----------
    values : dict of str to float
        The five :data:`NAMES`, fitted or pinned (m), in that order.
    residuals : dict of str to float
        Per target of :data:`TARGETS`: fitted / target - 1 (relative).
    at_bounds : tuple of str
        The fitted names within 1e-6 of their bound range from a bound.
    performance : Performance
        The mechanism's performance at the design with the fitted values.
    """

    values: dict[str, float]
    residuals: dict[str, float]  # relative, fitted / target - 1
    at_bounds: tuple[str, ...]  # parameters within 1e-6 (relative) of a bound
    performance: Performance


def _residual(mech: Mechanism, cfg: OptimizeConfig, names: tuple[str, ...],
              fixed: dict[str, float], x: NDArray) -> NDArray:
    p = evaluate(mech, {**cfg.design, **fixed, **dict(zip(names, x, strict=True))},
                 cfg.actuator, cfg.fatigue)
    return np.array([np.log(float(p.first(k)) / v) for k, v in TARGETS.items()])


def calibrate(cfg: OptimizeConfig | None = None, *,
              bounds: dict[str, tuple[float, float]] | None = None,
              start: dict[str, float] | None = None,
              pinned: dict[str, float] | None = None) -> Calibration:
    """Fit :data:`NAMES` (less the ``pinned`` ones, held at their value) to :data:`TARGETS` at
    ``cfg.design`` (default: Table I), within ``bounds`` (default :data:`BOUNDS`).

    ``start`` defaults to the template's values. Pinning one parameter makes the problem
    square (four numbers, four unknowns): with :data:`RELAXED_BOUNDS` it then fits exactly,
    and tighter solver tolerances are used.

    The residuals are the log-ratios log(computed / target) of k_in, k_out, f1 and A_r, solved
    by ``scipy.optimize.least_squares`` (trust-region reflective, variables scaled by the
    template's values, relative finite-difference step 1e-4). Tolerances of 1e-12 are used
    whenever anything is pinned, scipy's defaults otherwise.

    Parameters
    ----------
    cfg : OptimizeConfig or None, optional
        Mechanism, design point, actuator and fatigue data. ``None`` (default):
        ``OptimizeConfig()``, the FTS template at Table I.
    bounds : dict of str to (float, float), or None, optional
        Lower and upper bound (m) of each fitted name; it must hold every name of :data:`NAMES`
        that is not pinned. ``None`` (or empty): :data:`BOUNDS`.
    start : dict of str to float, or None, optional
        Initial values (m) of some fitted names; the others start from the template's
        parameters. Starts are clipped into the bounds.
    pinned : dict of str to float, or None, optional
        Names held at the given value (m) and not fitted; they override ``cfg.design``.
        ``None``: all five are fitted.

    Returns
    -------
    Calibration
        ``values`` of all five :data:`NAMES` (fitted and pinned, m), ``residuals`` as
        fitted / target - 1 per target, ``at_bounds`` the fitted names within 1e-6 of the bound
        range of a bound, and the :class:`Performance` at the fit.
    """
    from scipy.optimize import least_squares

    cfg = cfg or OptimizeConfig()
    mech = cfg.mechanism()
    b = bounds or BOUNDS
    fixed = dict(pinned or {})
    names = tuple(n for n in NAMES if n not in fixed)
    lo = np.array([b[n][0] for n in names])
    hi = np.array([b[n][1] for n in names])
    x0 = np.array([(start or {}).get(n, mech.parameters[n]) for n in names])
    scale = np.array([mech.parameters[n] for n in names])
    tol = dict(xtol=1e-12, ftol=1e-12, gtol=1e-12) if fixed else {}
    sol = least_squares(lambda x: _residual(mech, cfg, names, fixed, x), np.clip(x0, lo, hi),
                        bounds=(lo, hi), x_scale=scale, diff_step=1e-4, **tol)
    values = {**fixed, **{n: float(v) for n, v in zip(names, sol.x, strict=True)}}
    perf = evaluate(mech, {**cfg.design, **values}, cfg.actuator, cfg.fatigue)
    res = {k: float(perf.first(k)) / v - 1 for k, v in TARGETS.items()}
    near = [n for n, v, a, c in zip(names, sol.x, lo, hi, strict=True)
            if min(v - a, c - v) <= 1e-6 * (c - a)]
    return Calibration({n: values[n] for n in NAMES}, res, tuple(near), perf)
