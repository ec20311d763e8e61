"""Readers of older artefact versions: each upgrades the decoded JSON to the current schema.

``fts.plant/1`` is ``fts.plant/2`` without its optional additions, ``fts.controller/2``
differs from version 3 only by optional records, and ``fts.report/2`` held one plant's metrics
where version 3 holds a list of plants; version 4 of both only adds optional records (the
repetitive controller, the periodic scenario), and ``fts.mechanism/2`` only adds the FE
check of each Pareto design. ``fts.controller/1`` and
``fts.report/1`` stored their specs, metrics and settings as free
dictionaries; version 2 types them. The upgrade maps the old keys onto the typed records and
drops what version 2 no longer carries, so an old file loads as the current model.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

__all__ = ["UPGRADES", "upgrade_controller_v1", "upgrade_controller_v2",
           "upgrade_controller_v3", "upgrade_report_v1", "upgrade_report_v2", "upgrade_report_v3",
           "upgrade_plant_v1", "upgrade_plant_v2", "upgrade_mechanism_v1"]

_PID_SPECS = ("gain_margin", "phase_margin_deg", "crossover_hz", "derivative_pole_rad_s",
              "dob_cutoff_hz", "ff_cutoff_hz", "sample_rate_hz", "grid_points", "design_on",
              "discretization")
_IFF_SPECS = ("damping", "classical", "beta", "phase_margin_deg", "gain_margin_db",
              "sample_rate_hz", "discretization")
_LOOP_KEYS = ("gain_margin", "gain_margin_db", "phase_margin_deg", "crossover_hz",
              "phase_crossover_hz", "delay_margin_s", "stability_margin", "peak_sensitivity",
              "peak_complementary")
_SETTINGS = ("strategy", "requirements_source", "use_frf", "sample_rate_hz", "scenarios",
             "frequency_hz", "amplitude", "duration_s", "saturation", "noise_rms",
             "computation_delay", "delay_samples", "hysteresis", "iff_inner_rate_hz",
             "damped_dc_gain")


def _pick(d: dict[str, Any], keys: tuple[str, ...]) -> dict[str, Any]:
    return {k: d[k] for k in keys if k in d}


def upgrade_controller_v1(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.controller/1`` -> ``fts.controller/2`` (typed specs and sub-records).

    The free ``specs`` dictionary becomes a typed record of the known PID or IFF keys (its
    ``strategy`` taken from the top-level ``strategy``; other keys are dropped), or ``None`` when
    the strategy is neither or the specs are empty. ``predicted.damping`` is renamed
    ``predicted.closed_loop_damping``, and an empty ``iff.closed_form``, ``iff.numerical`` or
    ``tracking.integral`` becomes ``None``.

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.controller/1`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        The same artefact as ``fts.controller/2`` JSON, ``schema`` set to ``"fts.controller/2"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.controller/2"
    specs = d.get("specs") or {}
    strategy = d.get("strategy")
    if strategy == "pid" and specs:
        d["specs"] = {"strategy": "pid", **_pick(specs, _PID_SPECS)}
    elif strategy == "iff" and specs:
        d["specs"] = {"strategy": "iff", **_pick(specs, _IFF_SPECS)}
    else:
        d["specs"] = None
    pred = d.get("predicted")
    if isinstance(pred, dict) and "damping" in pred:
        pred["closed_loop_damping"] = pred.pop("damping")
    for block, key in (("iff", "closed_form"), ("iff", "numerical"), ("tracking", "integral")):
        sub = d.get(block)
        if isinstance(sub, dict) and not sub.get(key):
            sub[key] = None
    return d


def upgrade_controller_v2(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.controller/2`` -> ``fts.controller/3``: version 3 only adds optional records
    (structure, design, the computation delay and the method in the specs, as the paper's
    LP on the continuous loop, which is what version 2 designed).

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.controller/2`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        A copy of `data` whose only change is ``schema`` set to ``"fts.controller/3"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.controller/3"
    return d


def upgrade_controller_v3(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.controller/3`` -> ``fts.controller/4``: version 4 only adds the optional
    repetitive controller (issue 26).

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.controller/3`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        A copy of `data` whose only change is ``schema`` set to ``"fts.controller/4"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.controller/4"
    return d


def _loop(m: dict[str, Any]) -> dict[str, Any]:
    out = _pick(m, _LOOP_KEYS)
    out["crossings"] = m.get("all_crossings", {"gain_crossovers_hz": [], "phase_margins_deg": [],
                                               "phase_crossovers_hz": [], "gain_margins": []})
    out["closed_loop_stable"] = bool(m.get("closed_loop_stable", False))
    if "closed_loop_unstable_poles" in m:
        out["unstable_closed_loop_poles"] = m["closed_loop_unstable_poles"]
    return out


def upgrade_report_v1(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.report/1`` -> ``fts.report/2`` (typed metrics and settings).

    The free ``metrics`` dictionary is mapped onto the typed record: the loop keys become
    ``metrics.loop`` (``all_crossings`` renamed ``crossings``, ``closed_loop_unstable_poles``
    renamed ``unstable_closed_loop_poles``, ``closed_loop_stable`` defaulting to ``False``), a
    ``dob_loop`` is mapped the same way, ``full_configuration`` defaults to ``"pid"``, and the
    known optional metrics are kept. ``settings`` keeps its known keys, with ``strategy``
    defaulting to ``"custom"`` and ``requirements_source`` to ``"none"``. Other keys are dropped.

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.report/1`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        The same report as ``fts.report/2`` JSON, ``schema`` set to ``"fts.report/2"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.report/2"
    m = d.get("metrics") or {}
    metrics: dict[str, Any] = {"loop": _loop(m),
                               "closed_loop": m.get("closed_loop", {}),
                               "full_configuration": m.get("full_configuration", "pid")}
    if isinstance(m.get("dob_loop"), dict):
        metrics["dob_loop"] = _loop(m["dob_loop"])
    metrics.update(_pick(m, ("bandwidth_hz", "tracking", "continuous", "monte_carlo",
                             "damping", "damping_loop_stable", "iff_min_actuator_gain")))
    d["metrics"] = metrics
    s = d.get("settings") or {}
    settings = _pick(s, _SETTINGS)
    settings.setdefault("strategy", "custom")
    settings.setdefault("requirements_source", "none")
    d["settings"] = settings
    return d


def upgrade_report_v2(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.report/2`` -> ``fts.report/3``: the one plant's metrics become ``plants[0]``;
    version 2 checked the continuous loop (``loop`` stays continuous) and applied its
    computation delay (a flag) only in the simulation, as one sample.

    The top-level ``metrics`` move to ``plants = [{"name": "plant", "passed": passed,
    "metrics": metrics}]``; in ``settings`` the boolean ``computation_delay`` becomes
    ``computation_delay_samples`` (1 or 0), ``delay_samples`` is dropped and ``loop`` is set to
    ``"continuous"``.

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.report/2`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        The same report as ``fts.report/3`` JSON, ``schema`` set to ``"fts.report/3"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.report/3"
    metrics = d.pop("metrics", None) or {}
    d["plants"] = [{"name": "plant", "passed": bool(d.get("passed", False)), "metrics": metrics}]
    s = d.get("settings") or {}
    s["computation_delay_samples"] = 1 if s.pop("computation_delay", False) else 0
    s.pop("delay_samples", None)
    s["loop"] = "continuous"
    d["settings"] = s
    return d


def upgrade_report_v3(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.report/3`` -> ``fts.report/4``: version 4 only adds the optional periodic
    scenario's metrics (issue 26).

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.report/3`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        A copy of `data` whose only change is ``schema`` set to ``"fts.report/4"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.report/4"
    return d


def upgrade_plant_v1(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.plant/1`` -> ``fts.plant/2``: every version-2 addition (``model.zpk`` and the
    identification record in ``fit``) is optional, so a version-1 file keeps its meaning: its
    polynomials are its model.

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.plant/1`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        A copy of `data` whose only change is ``schema`` set to ``"fts.plant/2"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.plant/2"
    return d


def upgrade_plant_v2(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.plant/2`` -> ``fts.plant/3``: version 3 adds optional records only (the
    identification's structure scan, weighting, estimator and flags, and ``channels`` of a
    multi-channel plant), so a version-2 file keeps its meaning.

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.plant/2`` file. Not modified (a deep copy is upgraded).

    Returns
    -------
    dict of str to Any
        A copy of `data` whose only change is ``schema`` set to ``"fts.plant/3"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.plant/3"
    return d


def upgrade_mechanism_v1(data: dict[str, Any]) -> dict[str, Any]:
    """``fts.mechanism/1`` -> ``fts.mechanism/2``: version 2 only adds the optional FE check
    of each Pareto design (``pareto[i].fe_check``, issue 27), so a version-1 file keeps its
    meaning.

    Parameters
    ----------
    data : dict of str to Any
        The decoded JSON of a ``fts.mechanism/1`` file. Not modified (a deep copy is
        upgraded).

    Returns
    -------
    dict of str to Any
        A copy of `data` whose only change is ``schema`` set to ``"fts.mechanism/2"``.
    """
    d = copy.deepcopy(data)
    d["schema"] = "fts.mechanism/2"
    return d


# (kind, version) -> upgrade to the next version
UPGRADES: dict[tuple[str, int], Callable[[dict[str, Any]], dict[str, Any]]] = {
    ("controller", 1): upgrade_controller_v1,
    ("controller", 2): upgrade_controller_v2,
    ("controller", 3): upgrade_controller_v3,
    ("report", 1): upgrade_report_v1,
    ("report", 2): upgrade_report_v2,
    ("report", 3): upgrade_report_v3,
    ("plant", 1): upgrade_plant_v1,
    ("plant", 2): upgrade_plant_v2,
    ("mechanism", 1): upgrade_mechanism_v1,
}
