"""Verification requirements: from ``requirements.toml``, options, or the controller's specs.

TOML layout::

    [requirements]
    gain_margin_min = 1.5            # absolute
    phase_margin_min_deg = 50
    bandwidth_min_hz = 500
    tracking_error_max_m = 0.5e-6    # max |r - y| of the full configuration, every scenario
    stability_margin_min = 0.5       # min |1 + L| = 1/Ms
    overshoot_max_pct = 10           # step scenario
    settling_time_max_s = 2e-3       # step scenario, to within settling_band_pct (default 2)

    [requirements.scenarios.step]    # per-scenario overrides
    tracking_error_max_m = 1e-6

    [requirements.scenarios.periodic]   # steady state of the periodic scenario
    tracking_error_max_m = 20e-9     # max |r - y| over the last tenth of the revolutions
    form_error_pv_max_m = 40e-9      # machined surface y - r: max - min there
    form_error_rms_max_m = 10e-9     # and its RMS
    convergence_revolutions_max = 50 # error within 1.25 x the steady state's from here on
    error_ratio_max = 0.1            # with the repetitive controller / without it

Every loop that runs is held to the margins: with a DOB the loop broken at the plant input, and
the IFF damping loop, must meet ``gain_margin_min``/``phase_margin_min_deg`` too unless their
own limits are given (``dob_gain_margin_min`` ...) or ``inner_loop_margins = false`` opts out.
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from .._args import expect_path
from ..artefacts import IffSpecs, PidSpecs
from ..errors import InputError
from ..io import read_toml

__all__ = ["Requirements", "load_requirements", "requirements_from_specs", "only_table",
           "SCENARIO_KEYS",
           "STEP_KEYS", "PERIODIC_KEYS", "DEFAULT_SETTLING_BAND_PCT"]

SCENARIO_KEYS = ("tracking_error_max_m", "rms_error_max_m")
STEP_KEYS = ("overshoot_max_pct", "rise_time_max_s", "settling_time_max_s",
             "settling_band_pct", "steady_state_error_max")
PERIODIC_KEYS = ("form_error_pv_max_m", "form_error_rms_max_m", "convergence_revolutions_max",
                 "error_ratio_max")
DEFAULT_SETTLING_BAND_PCT = 2.0
_SCENARIOS = ("sine", "triangle", "step", "cutting", "periodic")


@dataclass(frozen=True)
class Requirements:
    """Limits to check; ``None`` = not checked.

    ``dob_*`` and ``damping_loop_*`` limits default to the loop's own (``gain_margin_min``,
    ``phase_margin_min_deg``) while ``inner_loop_margins`` is True (the default); the step keys
    apply to the ``step`` scenario (``settling_band_pct`` is the band of the settling time,
    % of the step; ``steady_state_error_max`` is in plant output units); the periodic keys
    (:data:`PERIODIC_KEYS`) apply to the ``periodic`` scenario's steady state.

    Attributes
    ----------
    gain_margin_min : float, optional
        Minimum gain margin, absolute (>= 1): |log gm| >= log of it.
    gain_margin_min_db : float, optional
        Minimum gain margin, dB (on |gain margin in dB|).
    phase_margin_min_deg : float, optional
        Minimum |phase margin|, deg (at most 180).
    crossover_min_hz : float, optional
        Minimum lowest gain crossover, Hz.
    bandwidth_min_hz : float, optional
        Minimum -3 dB bandwidth of the full configuration, Hz.
    delay_margin_min_s : float, optional
        Minimum delay margin, s.
    stability_margin_min : float, optional
        Minimum of min |1 + L| = 1/Ms, in (0, 1].
    tracking_error_max_m, rms_error_max_m : float, optional
        Maximum max |r - y| and RMS error of the full configuration in every scenario, plant
        output units (m for a length).
    dob_gain_margin_min, dob_phase_margin_min_deg : float, optional
        The margins of the loop broken at the plant input with the DOB (absolute, deg).
    damping_loop_gain_margin_min, damping_loop_phase_margin_min_deg : float, optional
        The margins of the IFF damping loop (absolute, deg).
    inner_loop_margins : bool
        Hold the inner loops to the feedback loop's margins when their own are not given.
    damping_min : float, optional
        Minimum damping ratio of the IFF damping loop's first mode.
    monte_carlo_stable_fraction_min : float, optional
        Minimum fraction of stable Monte-Carlo samples, in (0, 1].
    overshoot_max_pct, rise_time_max_s, settling_time_max_s : float, optional
        Step scenario: maximum overshoot (%), 10-90 % rise time (s) and settling time (s).
    settling_band_pct : float
        Band of the settling time, % of the step, in (0, 100) (default 2).
    steady_state_error_max : float, optional
        Step scenario: maximum steady-state error, plant output units.
    form_error_pv_max_m, form_error_rms_max_m : float, optional
        Periodic scenario: maximum PV and RMS of the form error y - r, plant output units.
    convergence_revolutions_max : float, optional
        Periodic scenario: latest revolution from which the error must stay converged.
    error_ratio_max : float, optional
        Periodic scenario: maximum steady-state max |error| with the repetitive controller /
        without it.
    scenarios : dict of str to dict of str to float
        Per-scenario overrides (``[requirements.scenarios.<name>]``) of the tracking, step and
        periodic keys.
    source : str
        Where the limits came from: the file's path, ``"controller specs"``, ``"options"``
        (or ``"<source>+options"``), or ``"none"``.
    """

    gain_margin_min: float | None = None
    gain_margin_min_db: float | None = None
    phase_margin_min_deg: float | None = None
    crossover_min_hz: float | None = None
    bandwidth_min_hz: float | None = None
    delay_margin_min_s: float | None = None
    stability_margin_min: float | None = None
    tracking_error_max_m: float | None = None
    rms_error_max_m: float | None = None
    dob_gain_margin_min: float | None = None
    dob_phase_margin_min_deg: float | None = None
    damping_loop_gain_margin_min: float | None = None
    damping_loop_phase_margin_min_deg: float | None = None
    inner_loop_margins: bool = True
    damping_min: float | None = None
    monte_carlo_stable_fraction_min: float | None = None
    overshoot_max_pct: float | None = None
    rise_time_max_s: float | None = None
    settling_time_max_s: float | None = None
    settling_band_pct: float = DEFAULT_SETTLING_BAND_PCT
    steady_state_error_max: float | None = None
    form_error_pv_max_m: float | None = None
    form_error_rms_max_m: float | None = None
    convergence_revolutions_max: float | None = None
    error_ratio_max: float | None = None
    scenarios: dict[str, dict[str, float]] = field(default_factory=dict)
    source: str = "none"

    def __post_init__(self) -> None:
        # built in Python, the limits obey the same bounds as from a file: a gain margin of
        # 0.5 or -1 had passed here and met a math domain error in the check
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("scenarios", "source") or value is None:
                continue
            checked = _value(f.name, value, "Requirements." + f.name)
            if checked is not value:
                object.__setattr__(self, f.name, checked)
        if self.scenarios:
            object.__setattr__(self, "scenarios",
                               _scenario_tables(self.scenarios, "Requirements"))

    def merged(self, **overrides: Any) -> Requirements:
        """These requirements with the non-None ``overrides`` (e.g. command-line options)."""
        given = {k: v for k, v in overrides.items() if v is not None}
        if not given:
            return self
        for k, v in given.items():
            if k == "inner_loop_margins":
                continue
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InputError(f"expected a positive, finite limit, found {v}",
                                 where="${" + k + "}")
            _limit(k, float(v), "${" + k + "}")
        return replace(self, **given, source=f"{self.source}+options" if self.source != "none"
                       else "options")

    def scenario_limit(self, scenario: str, key: str) -> float | None:
        """A scenario's own limit for ``key``, else the general one."""
        value = self.scenarios.get(scenario, {}).get(key, getattr(self, key))
        return None if value is None else float(value)

    def inner_limits(self, prefix: str) -> tuple[float | None, float | None]:
        """(gain margin, phase margin) an inner loop (``"dob"``, ``"damping_loop"``) must
        meet: its own limits, else the loop's while ``inner_loop_margins``."""
        gm = getattr(self, f"{prefix}_gain_margin_min")
        pm = getattr(self, f"{prefix}_phase_margin_min_deg")
        if self.inner_loop_margins:
            if gm is None:
                gm = self.gain_margin_min
                if gm is None and self.gain_margin_min_db is not None:
                    gm = 10 ** (self.gain_margin_min_db / 20)
            pm = self.phase_margin_min_deg if pm is None else pm
        return gm, pm


_VALID = [f.name for f in fields(Requirements) if f.name not in ("scenarios", "source")]


def _number(value: Any, where: str) -> float:
    # any real number (numpy's too), not a bool
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real) \
            or not math.isfinite(float(value)):
        raise InputError(f"expected a finite number, found {value!r}", where=where)
    return float(value)


def _limit(key: str, x: float, where: str) -> float:
    """The bounds every limit obeys, from a file or an option alike."""
    if not x > 0:
        raise InputError(f"expected a positive limit, found {x:g}", where=where)
    if key == "settling_band_pct" and not x < 100:
        raise InputError(f"expected a band in (0, 100) %, found {x:g}", where=where)
    if key.endswith("gain_margin_min") and x < 1:
        raise InputError(f"expected a gain margin of at least 1 (absolute; 0 dB), found {x:g}",
                         where=where)
    if key.endswith("phase_margin_min_deg") and x > 180:
        raise InputError(f"expected a phase margin of at most 180 deg, found {x:g}",
                         where=where)
    if key in ("monte_carlo_stable_fraction_min", "stability_margin_min") and x > 1:
        raise InputError(f"expected a value in (0, 1], found {x:g}", where=where)
    return x


def _value(key: str, value: Any, where: str) -> float | bool:
    if key == "inner_loop_margins":
        if not isinstance(value, bool | np.bool_):
            raise InputError(f"expected true or false, found {value!r}", where=where)
        return bool(value)
    return _limit(key, _number(value, where), where)


def _scenario_tables(value: Any, where: str) -> dict[str, dict[str, float]]:
    if not isinstance(value, dict):
        raise InputError("expected [requirements.scenarios.<name>] tables",
                         where=f"{where}: requirements.scenarios")
    out: dict[str, dict[str, float]] = {}
    for name, sub in value.items():
        if name not in _SCENARIOS or not isinstance(sub, dict):
            raise InputError(f"unknown scenario {name!r}; expected sine, triangle, step, "
                             "cutting or periodic", where=f"{where}: requirements.scenarios")
        valid = SCENARIO_KEYS + (STEP_KEYS if name == "step" else ()) + (
            PERIODIC_KEYS if name == "periodic" else ())
        for k, v in sub.items():
            if k not in valid:
                raise InputError(f"unknown key {k!r}; valid keys: {', '.join(valid)}",
                                 where=f"{where}: requirements.scenarios.{name}")
            out.setdefault(name, {})[k] = float(_value(
                k, v, f"{where}: requirements.scenarios.{name}.{k}"))
    return out


def only_table(data: dict[str, Any], name: str, where: str) -> dict[str, Any]:
    """The one top-level table ``[name]`` of a decoded TOML file (any other is an error).

    Parameters
    ----------
    data : dict
        The decoded TOML document.
    name : str
        The expected table (``"requirements"``, ``"surface"``).
    where : str
        Where the data came from (the file's path), for the error messages.

    Returns
    -------
    dict
        The table ``data[name]``.

    Raises
    ------
    InputError
        The document has another top-level key, or ``[name]`` is missing or not a table.
    """
    unknown_top = set(data) - {name}
    if unknown_top:
        raise InputError(f"unknown table(s) {sorted(unknown_top)}; expected [{name}]",
                         where=where)
    table = data.get(name)
    if not isinstance(table, dict):
        raise InputError(f"expected a [{name}] table", where=where)
    return table


def load_requirements(path: str | os.PathLike[str]) -> Requirements:
    """Read the ``[requirements]`` table of a TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML file whose only table is ``[requirements]`` (keys as the fields of
        :class:`Requirements`, SI units: Hz, m, s, deg where a key says so), with optional
        ``[requirements.scenarios.<name>]`` tables.

    Returns
    -------
    Requirements
        The limits given (``source`` = the path); keys left out are not checked.

    Raises
    ------
    InputError
        The file is missing or not TOML, a key is unknown (the valid keys are listed) or a value
        is of the wrong type or range; ``path`` is not a path (an InputTypeError).
    """
    expect_path(path)
    where = str(path)
    table = only_table(read_toml(path), "requirements", where)
    values: dict[str, Any] = {}
    scenarios: dict[str, dict[str, float]] = {}
    for key, value in table.items():
        if key == "scenarios":
            scenarios = _scenario_tables(value, where)
            continue
        if key not in _VALID:
            raise InputError(f"unknown key {key!r}; valid keys: {', '.join(_VALID)}",
                             where=f"{where}: requirements")
        values[key] = _value(key, value, f"{where}: requirements.{key}")
    return Requirements(**values, scenarios=scenarios, source=where)


def requirements_from_specs(specs: PidSpecs | IffSpecs | None) -> Requirements:
    """The controller artefact's own design specs as requirements.

    A PID's specs give the gain margin (absolute), phase margin (deg), crossover (as the
    minimum crossover, Hz) and, with a max sensitivity Ms, the stability margin 1/Ms. An IFF's
    specs give the phase margin (deg), the gain margin (dB) and, unless the design is
    classical, the damping target less 0.01 as the minimum damping.

    Parameters
    ----------
    specs : PidSpecs or IffSpecs or None
        The controller's ``specs``.

    Returns
    -------
    Requirements
        With ``source="controller specs"``; no limits (``source="none"``) for None or another
        kind of specs.
    """
    if isinstance(specs, PidSpecs):
        return Requirements(gain_margin_min=specs.gain_margin,
                            phase_margin_min_deg=specs.phase_margin_deg,
                            crossover_min_hz=specs.crossover_hz,
                            stability_margin_min=None if specs.max_sensitivity is None
                            else 1.0 / specs.max_sensitivity, source="controller specs")
    if isinstance(specs, IffSpecs):
        return Requirements(phase_margin_min_deg=specs.phase_margin_deg,
                            gain_margin_min_db=specs.gain_margin_db,
                            damping_min=None if specs.classical else specs.damping - 0.01,
                            source="controller specs")
    return Requirements(source="none")
