"""FTS dimension optimisation (FTS paper Eq. 3) by differential evolution, with the config,
tolerance Monte-Carlo, Pareto set and the predicted plant."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts import FeCheck, MechanismDesign, ParetoDesign, SpreadStats, ToleranceStudy
from ..errors import InputError
from ..io import read_toml
from ..progress import Progress, chunks
from .model import Mechanism, load_mechanism
from .performance import Actuator, Fatigue, Performance, evaluate

if TYPE_CHECKING:
    from .fe import FeResult

__all__ = ["OptimizeConfig", "DESIGN_VARS", "EQ3_PRINTED_UNITS", "load_config", "objective",
           "optimize_design", "tolerance_study", "pareto_designs", "fe_checks",
           "predicted_plant", "template_path"]

DESIGN_VARS = ("R", "l_s", "l_p", "t_c", "t_s", "alpha")
# Eq. 3 as printed: each |term| in the unit the paper states its target in (s^ = 30 um,
# k^ = 10 N/um, f^ = 3.5 kHz), un-normalised; the value of OptimizeConfig.term_scales that
# gives that reading (the default, None, divides each term by its target instead)
EQ3_PRINTED_UNITS = {"stroke": 1e-6, "k_out": 1e6, "f": 1e3}
TEMPLATES = Path(__file__).with_name("templates")


def template_path(name: str) -> Path:
    """The packaged template ``name`` (a name, never a path).

    Parameters
    ----------
    name : str
        A template's name, e.g. ``"fts_zhu2019"``.

    Returns
    -------
    Path
        Its TOML file inside the package.

    Raises
    ------
    InputError
        ``name`` is not a packaged template (the message lists those available).
    """
    known = sorted(q.stem for q in TEMPLATES.glob("*.toml"))
    if name not in known:
        raise InputError(f"unknown template {name!r}; available: {', '.join(known)} (templates "
                         "are packaged names, not paths)", where="${config}: template.name")
    return TEMPLATES / f"{name}.toml"


@dataclass(frozen=True)
class OptimizeConfig:
    """Defaults = the FTS paper: Table I design, Eq. 3 targets and weights.

    Attributes
    ----------
    design : dict of str to float
        The six Table I variables (R, l_s, l_p, t_c, t_s in m; alpha = l_g/l_p).
    bounds : dict of str to (float, float)
        Search bounds of each design variable (m; alpha dimensionless).
    targets : dict of str to float
        Eq. 3 targets: ``stroke_m`` (m), ``k_out_n_per_m`` (N/m), ``f_hz`` (Hz).
    weights : dict of str to float
        Eq. 3 weights of the stroke, k_out and f terms.
    constraints : dict of str to float
        ``fatigue_safety_factor_min`` and ``min_feature_m`` (m).
    material : dict of str to float
        Overrides of the template's material (SI: Pa, kg/m^3, ...).
    actuator : Actuator
        The piezo actuator and its amplifier (stiffness, free stroke, voltage, gain,
        capacitance; SI).
    fatigue : Fatigue
        Fatigue data of the spring steel for Eq. 4 (Pa).
    template : str
        The packaged mechanism template's name.
    fixed : dict of str to float
        Template parameters held at other values than the template's.
    source : str
        Where the configuration came from (the TOML file, or the defaults).
    term_scales : dict of str to float or None
        What each term of Eq. 3 is divided by (stroke in m, k_out in N/m, f in Hz); None: its
        target.
    """

    design: dict[str, float] = field(default_factory=lambda: {
        "R": 1.3e-3, "l_s": 4.6e-3, "l_p": 8e-3, "t_c": 0.4e-3, "t_s": 0.4e-3, "alpha": 0.37})
    bounds: dict[str, tuple[float, float]] = field(default_factory=lambda: {
        "R": (0.8e-3, 2.0e-3), "l_s": (3e-3, 8e-3), "l_p": (5e-3, 12e-3),
        "t_c": (0.3e-3, 0.8e-3), "t_s": (0.3e-3, 0.8e-3), "alpha": (0.2, 0.6)})
    targets: dict[str, float] = field(default_factory=lambda: {
        "stroke_m": 30e-6, "k_out_n_per_m": 10e6, "f_hz": 3500.0})
    weights: dict[str, float] = field(default_factory=lambda: {
        "stroke": 2.8, "k_out": 1.0, "f": 2.0})
    constraints: dict[str, float] = field(default_factory=lambda: {
        "fatigue_safety_factor_min": 1.5, "min_feature_m": 0.2e-3})
    material: dict[str, float] = field(default_factory=dict)
    actuator: Actuator = field(default_factory=Actuator)
    fatigue: Fatigue = field(default_factory=Fatigue)
    template: str = "fts_zhu2019"
    fixed: dict[str, float] = field(default_factory=dict)
    source: str = "defaults (FTS paper)"
    # what each |term| of Eq. 3 is divided by (stroke in m, k_out in N/m, f in Hz); None = its
    # target (fts's normalised reading); EQ3_PRINTED_UNITS = the paper's units, un-normalised
    term_scales: dict[str, float] | None = None

    def mechanism(self) -> Mechanism:
        """The template with this config's material and fixed parameters."""
        mech = load_mechanism(template_path(self.template))
        if self.material:
            mech.material = {**mech.material, **self.material}
        unknown = set(self.fixed) - set(mech.parameters)
        if unknown:
            raise InputError(f"unknown template parameter(s) {sorted(unknown)}; valid: "
                             f"{', '.join(sorted(set(mech.parameters) - set(DESIGN_VARS)))}",
                             where="${config}: template")
        mech.parameters = {**mech.parameters, **self.fixed}
        return mech


_TABLES = {"design": DESIGN_VARS, "bounds": DESIGN_VARS,
           "targets": ("stroke_m", "k_out_n_per_m", "f_hz"),
           "weights": ("stroke", "k_out", "f"),
           "constraints": ("fatigue_safety_factor_min", "min_feature_m"),
           "material": ("E", "nu", "rho"),
           "actuator": tuple(f.name for f in fields(Actuator)),
           "fatigue": tuple(f.name for f in fields(Fatigue)), "template": None}


def _check_tables(data: dict[str, Any], where: str) -> None:
    for table, content in data.items():
        if table not in _TABLES:
            raise InputError(f"unknown table [{table}]; valid: {', '.join(_TABLES)}",
                             where=where)
        if not isinstance(content, dict):
            raise InputError(f"[{table}] must be a table", where=where)
        valid = _TABLES[table]
        bad = set(content) - set(valid) if valid is not None else set()
        if bad:
            raise InputError(f"unknown key(s) {sorted(bad)} in [{table}]; valid: "
                             f"{', '.join(valid or ())}", where=where)


def _bounds_table(cfg: OptimizeConfig, table: dict[str, Any], where: str
                  ) -> dict[str, tuple[float, float]]:
    b = dict(cfg.bounds)
    for k, v in table.items():
        if not (isinstance(v, list) and len(v) == 2):
            raise InputError(f"expected [lower, upper], found {v!r}",
                             where=f"{where}: bounds.{k}")
        lo, hi = (_num(x, f"{where}: bounds.{k}") for x in v)
        if not 0 < lo < hi:
            raise InputError(f"expected 0 < lower < upper, found {lo} and {hi}",
                             where=f"{where}: bounds.{k}")
        b[k] = (lo, hi)
    return b


# physical quantities that must be positive (a negative Young's modulus or zero density
# gives a matrix model without meaning)
_POSITIVE = {"material": ("E", "rho"), "targets": ("stroke_m", "k_out_n_per_m", "f_hz"),
             "actuator": tuple(f.name for f in fields(Actuator) if f.name != "damping_ratio"),
             "fatigue": tuple(f.name for f in fields(Fatigue))}


def _positive(table: str, key: str, value: float, where: str) -> float:
    if key in _POSITIVE.get(table, ()) and not value > 0:
        raise InputError(f"expected a positive value, found {value}",
                         where=f"{where}: {table}.{key}")
    if table == "material" and key == "nu" and not -1 < value < 0.5:
        raise InputError(f"expected a Poisson ratio in (-1, 0.5), found {value}",
                         where=f"{where}: material.nu")
    if table in ("weights", "constraints") and value < 0:
        raise InputError(f"expected a non-negative value, found {value}",
                         where=f"{where}: {table}.{key}")
    return value


def _table(data: dict[str, Any], table: str, where: str) -> dict[str, float]:
    return {k: _positive(table, k, _num(v, f"{where}: {table}.{k}"), where)
            for k, v in data[table].items()}


def load_config(path: str | os.PathLike[str] | None) -> OptimizeConfig:
    """Read an optimisation config (TOML); tables left out take the paper's values.

    Parameters
    ----------
    path : str or os.PathLike or None
        A TOML file with any of the tables ``design``, ``bounds``, ``targets``, ``weights``,
        ``constraints``, ``material``, ``actuator``, ``fatigue``, ``template`` (SI values:
        m, Pa, kg/m^3, Hz); ``None`` gives the FTS paper's configuration.

    Returns
    -------
    OptimizeConfig
        The paper's configuration updated with the file's tables (``source`` = the path).

    Raises
    ------
    InputError
        The file is missing or not TOML, a table or key is unknown, a value is not a number,
        the template is not a packaged name, or the design is outside its bounds.
    """
    cfg = OptimizeConfig()
    if path is None:
        return cfg
    where = str(path)
    data = read_toml(path)
    _check_tables(data, where)
    upd: dict[str, Any] = {"source": where}
    for table in ("design", "targets", "weights", "constraints", "material"):
        if table in data:
            upd[table] = {**getattr(cfg, table), **_table(data, table, where)}
    if "bounds" in data:
        upd["bounds"] = _bounds_table(cfg, data["bounds"], where)
    for table in ("actuator", "fatigue"):
        if table in data:
            upd[table] = replace(getattr(cfg, table), **_table(data, table, where))
    if "template" in data:
        t = dict(data["template"])
        name = t.pop("name", cfg.template)
        if not isinstance(name, str):
            raise InputError(f"expected a template name, found {name!r}",
                             where=f"{where}: template.name")
        template_path(name)  # a packaged name, never a path
        upd["template"] = name
        upd["fixed"] = {k: _num(v, f"{where}: template.{k}") for k, v in t.items()}
    cfg = replace(cfg, **upd)
    check_design(cfg.design, cfg, where=f"{where}: design")
    return cfg


def _num(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InputError(f"expected a finite number, found {v!r}", where=where)
    return float(v)


def check_design(design: dict[str, float], cfg: OptimizeConfig, *, where: str) -> None:
    """Refuse a design without physical meaning under ``cfg``'s constraints.

    Parameters
    ----------
    design : dict of str to float
        The six :data:`DESIGN_VARS` (m; alpha dimensionless).
    cfg : OptimizeConfig
        Its ``constraints["min_feature_m"]`` is the thinnest hinge or leaf allowed.
    where : str
        What the error names (e.g. the config file's ``design`` table).

    Returns
    -------
    None

    Raises
    ------
    InputError
        A dimension is not positive, t_c or t_s is thinner than the minimum feature, or
        alpha = l_g/l_p is not below 1.
    """
    for k in DESIGN_VARS:
        v = design[k]
        if not v > 0:
            raise InputError(f"{k} must be positive, found {v}", where=where)
    for k in ("t_c", "t_s"):
        if design[k] < cfg.constraints["min_feature_m"]:
            raise InputError(f"{k} = {design[k] * 1e3:.3g} mm is thinner than the minimum "
                             f"feature {cfg.constraints['min_feature_m'] * 1e3:.3g} mm",
                             where=where)
    if not design["alpha"] < 1:
        raise InputError(f"alpha = l_g/l_p must be below 1, found {design['alpha']}",
                         where=where)


def objective(perf: Performance, cfg: OptimizeConfig) -> tuple[NDArray, dict[str, NDArray]]:
    """Eq. 3 with each term normalised by its target (fts's default reading).

    O = w1 |s - s^|/s^ + w2 |k_out - k^|/k^ + w3 |f - f^|/f^; with ``cfg.term_scales``
    each term is divided by that scale instead (EQ3_PRINTED_UNITS: Eq. 3 as printed, in um,
    N/um and kHz).

    Parameters
    ----------
    perf : Performance
        The matrix model's figures of one design or a batch (stroke, k_out, f1).
    cfg : OptimizeConfig
        Targets, weights and ``term_scales``.

    Returns
    -------
    O : (B,) ndarray
        The objective of each design.
    terms : dict of str to (B,) ndarray
        Its weighted ``stroke``, ``k_out`` and ``f`` terms.
    """
    t, w = cfg.targets, cfg.weights
    sc = cfg.term_scales or {"stroke": t["stroke_m"], "k_out": t["k_out_n_per_m"],
                             "f": t["f_hz"]}
    terms = {
        "stroke": w["stroke"] * np.abs(perf.stroke_m - t["stroke_m"]) / sc["stroke"],
        "k_out": w["k_out"] * np.abs(perf.k_out_n_per_m - t["k_out_n_per_m"]) / sc["k_out"],
        "f": w["f"] * np.abs(perf.f1_hz - t["f_hz"]) / sc["f"],
    }
    return terms["stroke"] + terms["k_out"] + terms["f"], terms


def _penalty(perf: Performance, x: dict[str, NDArray], cfg: OptimizeConfig) -> NDArray:
    sf_min = cfg.constraints["fatigue_safety_factor_min"]
    pen = 10.0 * np.maximum(0.0, sf_min - perf.fatigue_safety_factor)
    pen += 10.0 * np.maximum(0.0, x["t_c"] / x["R"] - 0.9)  # a notch, not a beam
    return pen


@dataclass
class OptimizeResult:
    """What :func:`optimize_design` found.

    Attributes
    ----------
    design : dict of str to float
        The best design (the six :data:`DESIGN_VARS`).
    performance : Performance
        Its matrix-model figures.
    objective : float
        Its Eq. 3 objective (without the constraint penalty).
    terms : dict of str to float
        The objective's weighted terms.
    history : list of float
        Best penalised objective per generation.
    evaluations : int
        Designs evaluated.
    generations : int
        Generations run.
    seed : int
        The DE's seed.
    message : str
        Why the DE stopped (SciPy's message).
    wall_s : float
        Wall time of the DE, s.
    """

    design: dict[str, float]
    performance: Performance
    objective: float
    terms: dict[str, float]
    history: list[float]
    evaluations: int
    generations: int
    seed: int
    message: str
    wall_s: float


def _batch_cost(mech: Mechanism, cfg: OptimizeConfig, X: NDArray) -> NDArray:
    """Penalised objective of the designs in the columns of ``X`` (6, B)."""
    vals = {k: X[i] for i, k in enumerate(DESIGN_VARS)}
    perf = evaluate(mech, vals, cfg.actuator, cfg.fatigue)
    o, _ = objective(perf, cfg)
    return np.asarray(o + _penalty(perf, vals, cfg))


# a worker's configuration and its mechanism, built once per configuration shipped (one
# tuple: a Dask worker's threads may read it while another replaces it)
_REMOTE: dict[str, tuple[OptimizeConfig, Mechanism]] = {}


def _mechanism_of(cfg: OptimizeConfig) -> Mechanism:
    """``cfg.mechanism()``, built once per configuration in each worker (and the parent)."""
    pair = _REMOTE.get("pair")
    if pair is None or pair[0] is not cfg:
        pair = (cfg, cfg.mechanism())
        _REMOTE["pair"] = pair
    return pair[1]


def _remote_cost(X: NDArray, payload: OptimizeConfig) -> NDArray:
    """A batch's costs in a worker (:func:`fts_tool._pool.open_pool`)."""
    return _batch_cost(_mechanism_of(payload), payload, X)


def _bounds(cfg: OptimizeConfig) -> tuple[NDArray, NDArray]:
    lo = np.array([cfg.bounds[k][0] for k in DESIGN_VARS])
    hi = np.array([cfg.bounds[k][1] for k in DESIGN_VARS])
    for k, a, b in zip(DESIGN_VARS, lo, hi, strict=True):
        if not a < b:
            raise InputError(f"bounds for {k}: expected lower < upper, found {a} >= {b}",
                             where="${config}: bounds")
        if k in ("t_c", "t_s") and a < cfg.constraints["min_feature_m"]:
            lo[DESIGN_VARS.index(k)] = cfg.constraints["min_feature_m"]
    return lo, hi


def optimize_design(cfg: OptimizeConfig, *, seed: int = 0, maxiter: int = 300,
                    popsize: int = 15, workers: int | str = 1, tol: float = 1e-3,
                    progress: Callable[[int, float], None] | None = None) -> OptimizeResult:
    """Minimise Eq. 3 over the six Table I variables by differential evolution.

    The population is evaluated as one batch per generation (``vectorized=True``); with
    ``workers > 1`` the batch is split over that many processes, with a Dask scheduler
    address (``tcp://host:port``) over the threads of that cluster's workers. A design's cost
    does not depend on the batch it is evaluated in, so the optimum is the same for any
    ``workers``.

    Parameters
    ----------
    cfg : OptimizeConfig
        Template, bounds, targets, weights and constraints.
    seed : int
        Seed of the DE (its Sobol initial population and its mutations).
    maxiter : int
        Most generations.
    popsize : int
        Population factor (the population is ``popsize`` times the 6 variables).
    workers : int or str
        1 (this process), 2 to 64 local processes, or a Dask scheduler address
        ``tcp://host:port``.
    tol : float
        Relative convergence tolerance of the population's objective spread.
    progress : callable, optional
        ``progress(generation, best objective)`` after every generation.

    Returns
    -------
    OptimizeResult
        The best design, its performance and objective, and the DE's record.

    Raises
    ------
    InputError
        The bounds are inverted, ``workers`` is invalid, or its Dask scheduler cannot be
        used.
    """
    from scipy.optimize import differential_evolution

    from .._pool import open_pool

    mech = cfg.mechanism()
    lo, hi = _bounds(cfg)
    history: list[float] = []
    count = [0]
    pool = open_pool(workers, cfg)

    def batch_cost(X: NDArray) -> NDArray:
        X = np.atleast_2d(X)
        if X.shape[0] != len(DESIGN_VARS):
            X = X.T
        count[0] += X.shape[1]
        if pool.slots == 1:
            return _batch_cost(mech, cfg, X)
        parts = [c for c in np.array_split(X, pool.slots, axis=1) if c.size]
        return np.concatenate(pool.map(_remote_cost, parts))

    def callback(intermediate_result: Any) -> None:
        history.append(float(intermediate_result.fun))
        if progress is not None:
            progress(len(history), float(intermediate_result.fun))

    t0 = time.perf_counter()
    try:
        res = differential_evolution(
            batch_cost, list(zip(lo, hi, strict=True)), seed=seed, maxiter=maxiter,
            popsize=popsize, tol=tol, mutation=(0.5, 1.0), recombination=0.8,
            updating="deferred", polish=False, callback=callback, init="sobol",
            vectorized=True)
    finally:
        pool.close()
    design = {k: float(v) for k, v in zip(DESIGN_VARS, res.x, strict=True)}
    perf = evaluate(mech, design, cfg.actuator, cfg.fatigue)
    o, terms = objective(perf, cfg)
    return OptimizeResult(design, perf, float(o[0]), {k: float(v[0]) for k, v in terms.items()},
                          history, count[0], int(res.nit), seed, str(res.message),
                          time.perf_counter() - t0)


# the pieces the evaluation is cut into (progress is reported between them, and they are the
# tasks of the workers); a piece's results do not depend on the others
_TOLERANCE_CHUNK = 100
_PARETO_CHUNK = 1024
_FILTER_BLOCK = 256
_TOLERANCE_KEYS = ("k_in_n_per_m", "k_out_n_per_m", "f1_hz", "amplification", "stroke_m",
                   "fatigue_safety_factor")


def _tolerance_chunk(vals: dict[str, NDArray], cfg: OptimizeConfig) -> dict[str, NDArray]:
    """The spread quantities of one chunk of tolerance samples (a task of the pool)."""
    perf = evaluate(_mechanism_of(cfg), vals, cfg.actuator, cfg.fatigue)
    return {k: np.asarray(getattr(perf, k), float) for k in _TOLERANCE_KEYS}


def tolerance_study(cfg: OptimizeConfig, design: dict[str, float], tolerance_m: float, *,
                    samples: int = 500, seed: int = 0, progress: Progress | None = None,
                    workers: int | str = 1) -> ToleranceStudy:
    """Machining tolerances: every length uniformly within +/- tol (l_g = alpha l_p too);
    spread of k_in, k_out, f1, A_r, stroke and the fatigue safety factor.

    Every sample is drawn here from ``default_rng(seed)``; the samples are then evaluated in
    chunks of 100 (vectorised), by ``workers``, and reassembled in order, so the study does
    not depend on ``workers``. It is a vectorised computation of a few hundredths of a second
    for the default 500 samples, which more processes cannot speed up: ``workers`` is
    accepted so that one value serves a whole ``fts optimize`` run.

    Parameters
    ----------
    cfg : OptimizeConfig
        Template, material, actuator and fatigue data.
    design : dict of str to float
        The nominal design (the six :data:`DESIGN_VARS`; m, alpha dimensionless).
    tolerance_m : float
        Half-width of the uniform machining tolerance of every length, m.
    samples : int
        Number of Monte-Carlo samples (2 or more).
    seed : int
        Seed of the random draws.
    progress : callable, optional
        ``progress("tolerance Monte-Carlo", done, samples)`` as the chunks are evaluated.
    workers : int or str
        1 (this process), 2 to 64 local processes, or a Dask scheduler address
        ``tcp://host:port``.

    Returns
    -------
    ToleranceStudy
        Mean, standard deviation, 5th and 95th percentiles and relative spread of each
        quantity.

    Raises
    ------
    InputError
        ``workers`` is invalid, or its Dask scheduler cannot be used.
    """
    from .._pool import open_pool

    rng = np.random.default_rng(seed)
    vals = {}
    for k in ("R", "l_s", "l_p", "t_c", "t_s"):
        vals[k] = design[k] + tolerance_m * rng.uniform(-1, 1, samples)
    lg = design["alpha"] * design["l_p"] + tolerance_m * rng.uniform(-1, 1, samples)
    vals["alpha"] = lg / vals["l_p"]
    slices = list(chunks(samples, _TOLERANCE_CHUNK))
    parts: dict[str, list[NDArray]] = {k: [] for k in _TOLERANCE_KEYS}
    pool = open_pool(workers, cfg)
    try:
        done = pool.imap(_tolerance_chunk, [{k: v[sl] for k, v in vals.items()}
                                            for sl in slices])
        for sl, part in zip(slices, done, strict=True):
            for k in _TOLERANCE_KEYS:
                parts[k].append(part[k])
            if progress is not None:
                progress("tolerance Monte-Carlo", sl.stop, samples)
    finally:
        pool.close()

    def stats(key: str) -> SpreadStats:
        v = np.concatenate(parts[key])
        return SpreadStats(mean=float(v.mean()), std=float(v.std(ddof=1)),
                           p5=float(np.percentile(v, 5)), p95=float(np.percentile(v, 95)),
                           rel_std=float(v.std(ddof=1) / v.mean()))

    return ToleranceStudy(tolerance_m=tolerance_m, samples=samples, seed=seed,
                          **{k: stats(k) for k in _TOLERANCE_KEYS})


def _pareto_chunk(vals: dict[str, NDArray], cfg: OptimizeConfig) -> tuple[NDArray, NDArray]:
    """Feasibility and (stroke, f1, k_out) of one chunk of Pareto candidates (a task)."""
    perf = evaluate(_mechanism_of(cfg), vals, cfg.actuator, cfg.fatigue)
    return (np.asarray(_penalty(perf, vals, cfg) == 0),
            np.column_stack([perf.stroke_m, perf.f1_hz, perf.k_out_n_per_m]))


def _dominated(rows: slice, F: NDArray) -> NDArray:
    """Whether each of ``F[rows]`` is dominated by a row of ``F`` (a task of the filter).

    Comparisons only, so the answer is exact whatever the blocks."""
    Fi = F[rows][:, None, :]
    return np.any(np.all(F[None] >= Fi, axis=2) & np.any(F[None] > Fi, axis=2), axis=1)


def pareto_designs(cfg: OptimizeConfig, n: int, *, samples: int = 2**14, seed: int = 0,
                   progress: Progress | None = None, workers: int | str = 1
                   ) -> list[ParetoDesign]:
    """Non-dominated designs (maximise stroke, f1 and k_out) among a Sobol sample of the
    bounds that meets the constraints; up to ``n`` spread along the stroke axis.

    The Sobol sample is drawn here; its chunks of 1024 candidates, then the dominance test
    in blocks of 256 feasible candidates, are evaluated by ``workers`` and reassembled in
    order, so the designs do not depend on ``workers``.

    Parameters
    ----------
    cfg : OptimizeConfig
        Template, bounds, material, actuator, fatigue data and constraints.
    n : int
        Most designs returned.
    samples : int
        Size of the Sobol sample, rounded up to a power of 2 (the balance of Sobol' points
        needs one).
    seed : int
        Seed of the scrambled Sobol sequence.
    progress : callable, optional
        ``progress(stage, done, total)`` through the two stages, "Pareto candidates" (the
        sample evaluated) and "Pareto filter" (the non-dominated ones kept).
    workers : int or str
        1 (this process), 2 to 64 local processes, or a Dask scheduler address
        ``tcp://host:port``.

    Returns
    -------
    list of ParetoDesign
        Up to ``n`` non-dominated feasible designs, by increasing stroke.

    Raises
    ------
    InputError
        ``workers`` is invalid, or its Dask scheduler cannot be used.
    """
    from scipy.stats import qmc

    from .._pool import open_pool

    lo = np.array([cfg.bounds[k][0] for k in DESIGN_VARS])
    hi = np.array([cfg.bounds[k][1] for k in DESIGN_VARS])
    m = max(int(samples) - 1, 1).bit_length()
    X = qmc.scale(qmc.Sobol(6, seed=seed).random_base2(m), lo, hi)
    report = progress or (lambda stage, done, total: None)
    cols: list[NDArray] = []
    oks: list[NDArray] = []
    slices = list(chunks(X.shape[0], _PARETO_CHUNK))
    pool = open_pool(workers, cfg)
    try:
        done = pool.imap(_pareto_chunk, [{k: X[sl, i] for i, k in enumerate(DESIGN_VARS)}
                                         for sl in slices])
        for sl, (ok_part, col) in zip(slices, done, strict=True):
            oks.append(ok_part)
            cols.append(col)
            report("Pareto candidates", sl.stop, X.shape[0])
    finally:
        pool.close()
    ok = np.concatenate(oks)
    F = np.concatenate(cols)[ok]
    Xo = X[ok]
    blocks = list(chunks(F.shape[0], _FILTER_BLOCK))
    keep = np.ones(F.shape[0], bool)
    pool = open_pool(workers, F)
    try:
        for sl, dominated in zip(blocks, pool.imap(_dominated, blocks), strict=True):
            keep[sl] = ~dominated
            report("Pareto filter", sl.stop, F.shape[0])
    finally:
        pool.close()
    idx = np.flatnonzero(keep)
    idx = idx[np.argsort(F[idx, 0])]
    if idx.size > n:
        idx = idx[np.linspace(0, idx.size - 1, n).round().astype(int)]
    return [ParetoDesign(design=MechanismDesign(**{k: float(Xo[i, j])
                                                   for j, k in enumerate(DESIGN_VARS)}),
                         stroke_m=float(F[i, 0]), f1_hz=float(F[i, 1]),
                         k_out_n_per_m=float(F[i, 2])) for i in idx]


def _fe_task(item: tuple[dict[str, float], bool],
             payload: tuple[OptimizeConfig, str, Progress | None]
             ) -> tuple[FeCheck, FeResult | None]:
    """One design's FE check (a task); the FE result (mesh, mode) only when asked for."""
    from .fe import check_fe

    design, keep = item
    cfg, plane, progress = payload
    summary, fe = check_fe(cfg, design, plane=plane, progress=progress)
    return summary, fe if keep else None


def fe_checks(cfg: OptimizeConfig, designs: list[dict[str, float]], *, plane: str = "stress",
              workers: int | str = 1, progress: Progress | None = None
              ) -> list[tuple[FeCheck, FeResult | None]]:
    """The 2D FE check (:func:`fts_tool.mechanism.fe.check_fe`) of several designs, each
    design a task of ``workers``.

    Each check is independent of the others and of where it runs (its eigenproblem starts
    from a fixed vector), so the results do not depend on ``workers``; they come back in
    the order of ``designs``.

    Parameters
    ----------
    cfg : OptimizeConfig
        Template, material, actuator and fatigue data.
    designs : list of dict of str to float
        The designs (the six :data:`DESIGN_VARS`).
    plane : {"stress", "strain"}
        Plane model of the FE.
    workers : int or str
        1 (this process), 2 to 64 local processes, or a Dask scheduler address
        ``tcp://host:port`` (its workers need the extra ``fe``).
    progress : callable, optional
        ``progress("FE check: design k of n", done, n)`` as the checks finish (one design
        in this process: ``"FE check: mesh k of n"`` as its meshes are solved).

    Returns
    -------
    list of (FeCheck, FeResult or None)
        Per design, the artefact's record and, for the first design only, the finer mesh's
        result (mesh and mode shape, for the figures).

    Raises
    ------
    InputError
        The extra ``fe`` is missing, ``plane`` is unknown, ``workers`` is invalid or its
        Dask scheduler cannot be used.
    """
    from .._pool import open_pool
    from .fe import require_fe

    require_fe()
    if plane not in ("stress", "strain"):
        raise InputError(f"unknown plane model {plane!r}; expected stress or strain",
                         where="${fe_plane}")
    n = len(designs)
    # one design in this process reports its meshes; otherwise the designs are the steps (a
    # callback cannot travel to other processes)
    inner = progress if n == 1 and workers == 1 else None
    out: list[tuple[FeCheck, FeResult | None]] = []
    pool = open_pool(workers, (cfg, plane, inner))
    try:
        if progress is not None and inner is None:
            progress(f"FE check: design 1 of {n}", 0, n)
        items = [(dict(d), i == 0) for i, d in enumerate(designs)]
        for res in pool.imap(_fe_task, items):
            out.append(res)
            if progress is not None and inner is None:
                progress(f"FE check: design {min(len(out) + 1, n)} of {n}", len(out), n)
    finally:
        pool.close()
    return out


def predicted_plant(perf: Performance, actuator: Actuator) -> dict[str, float]:
    """Eq. 8 parameters before hardware exists.

    f0 = f1 of the modal analysis, the gain the stroke per command volt (free stroke over
    max_voltage/amplifier_gain volts), tau = R_a C_p (Eq. 8 with R_p >> R_a), zeta as
    configured (R_a and zeta default to the paper's *identified* values: they are inputs,
    not predictions).

    Parameters
    ----------
    perf : Performance
        The design's matrix-model figures (its first f1 and stroke are used).
    actuator : Actuator
        The PEA and amplifier (voltage, gain, resistance, capacitance, damping ratio).

    Returns
    -------
    dict of str to float
        ``gain`` (m/V), ``f0_hz`` (Hz), ``zeta``, ``tau_s`` (s): an ``fts3`` plant's
        parameters.
    """
    volts = actuator.max_voltage_v / actuator.amplifier_gain
    return {"gain": float(perf.first("stroke_m")) / volts,
            "f0_hz": float(perf.first("f1_hz")),
            "zeta": actuator.damping_ratio,
            "tau_s": actuator.amplifier_resistance_ohm * actuator.capacitance_f}
