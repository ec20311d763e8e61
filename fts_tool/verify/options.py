"""Bounds of the verification options: every value a user can give is checked here."""

from __future__ import annotations

import math
from typing import Any

from ..errors import InputError
from ..sim import PERIODIC, SCENARIOS
from ..sim.periodic import MAX_HARMONICS
from .common import DEFAULT_VARIATIONS, VerifyOptions

__all__ = ["validate_options", "MAX_MONTE_CARLO", "MAX_DURATION_S", "MAX_RATE_HZ",
           "MAX_DELAY_SAMPLES"]

MAX_MONTE_CARLO = 10_000
MAX_DURATION_S = 10.0  # simulated seconds; at 50 kHz that is 500 000 samples per run
MAX_RATE_HZ = 1e8
MAX_DELAY_SAMPLES = 100
MAX_REVOLUTIONS = 100_000
MAX_FEED_M = 1.0  # a feed per revolution is micrometres; a metre is no machining
ALL_SCENARIOS = (*SCENARIOS, PERIODIC)


def _real(x: object) -> bool:
    """A real number (not a bool): the bounds below may compare it without a TypeError."""
    return isinstance(x, int | float) and not isinstance(x, bool)


def _finite(x: object) -> bool:
    return _real(x) and math.isfinite(x)  # type: ignore[arg-type]


def _within(x: object, lo: float, hi: float) -> bool:
    """``lo <= x <= hi`` for a real number, False for anything else (a str, None, a list)."""
    return _real(x) and lo <= x <= hi  # type: ignore[operator]


def _show(x: object) -> str:
    """The value as a message shows it: ``:g`` for a number, ``repr`` for anything else (every
    message is built before the checks run, so formatting must not fail on a bad value)."""
    return format(x, "g") if _real(x) else repr(x)


# VerifyOptions fields fts verify has no flag for
_PYTHON_ONLY = ("variations", "disturbance_amplitude")


def _variation_checks(var: Any) -> list[tuple[bool, str, str]]:
    """The Monte-Carlo half-ranges: known keys, relative ones in [0, 1), the payload mass
    a pair 0 < lo <= hi (a KeyError deep in the Monte-Carlo had been the message)."""
    if not isinstance(var, dict):
        return [(False, "variations", f"expected a mapping of variations, found "
                 f"{type(var).__name__}")]
    unknown = sorted(set(var) - set(DEFAULT_VARIATIONS))
    out = [(not unknown, "variations", f"unknown variation(s) {unknown}; expected: "
            f"{', '.join(DEFAULT_VARIATIONS)}")]
    for k, v in var.items():
        if k == "mass_kg":
            ok = (isinstance(v, list | tuple) and len(v) == 2 and all(_finite(x) for x in v)
                  and 0 < v[0] <= v[1])
            out.append((ok, "variations", f"expected mass_kg as (lo, hi) factors, 0 < lo <= "
                        f"hi, found {v!r}"))
        elif k in DEFAULT_VARIATIONS:
            out.append((_finite(v) and 0 <= v < 1, "variations",
                        f"expected {k} as a relative half-range in [0, 1), found {_show(v)}"))
    return out


def validate_options(opts: VerifyOptions) -> None:
    """One InputError naming the option for the first value out of bounds.

    Checked: the scenarios are known and not empty; frequency and amplitude positive and
    finite; duration in (0, :data:`MAX_DURATION_S`] s; hysteresis in [0, 0.5); saturation and
    noise non-negative; 0 to :data:`MAX_MONTE_CARLO` Monte-Carlo samples; a seed in
    [0, 2^32); 0 to 100 unstable poles and 0 to 3 integrators; a rate in
    (0, :data:`MAX_RATE_HZ`] Hz; 0 to :data:`MAX_DELAY_SAMPLES` samples of computation delay;
    a non-negative hold delay; and for the periodic scenario a positive spindle frequency,
    3 to 100 000 revolutions, 1 to ``MAX_HARMONICS`` harmonics (and 1 with a surface), a feed
    in [0, 1] m, and Monte-Carlo samples only when the first scenario is not the periodic one.

    Parameters
    ----------
    opts : VerifyOptions
        The options as given (before :func:`~fts_tool.verify.common.scenario_options`).

    Returns
    -------
    None

    Raises
    ------
    InputError
        The first value out of bounds or not a number, with ``where`` naming the field
        (``${frequency_hz}``, ``${noise_rms}``, ...; the CLI renders each as the flag that
        sets it, the spindle's message giving the speed in Hz and rpm); the fields only
        Python sets (``variations``, ``disturbance_amplitude``) bare.
    """
    checks = [
        (all(s in ALL_SCENARIOS for s in opts.scenarios) and len(opts.scenarios) > 0,
         "scenario", (f"unknown scenario in {list(opts.scenarios)}; expected "
                      f"{', '.join(ALL_SCENARIOS)}" if opts.scenarios else
                      f"expected at least one scenario of {', '.join(ALL_SCENARIOS)}, "
                      "found none")),
        (opts.frequency_hz is None or (_finite(opts.frequency_hz) and opts.frequency_hz > 0),
         "frequency_hz",
         f"expected a positive, finite frequency, found {_show(opts.frequency_hz)} Hz"),
        (opts.amplitude is None or (_finite(opts.amplitude) and 0 < opts.amplitude),
         "amplitude", f"expected a positive, finite amplitude (output units), found "
         f"{_show(opts.amplitude)}"),
        (opts.duration_s is None or (_finite(opts.duration_s)
                                     and 0 < opts.duration_s <= MAX_DURATION_S),
         "duration_s", f"expected a duration in (0, {MAX_DURATION_S:g}] s, found "
         f"{_show(opts.duration_s)}"),
        (_finite(opts.hysteresis) and 0 <= opts.hysteresis < 0.5, "hysteresis",
         f"expected a hysteresis strength in [0, 0.5), found {_show(opts.hysteresis)}"),
        (opts.saturation is None or (_finite(opts.saturation) and opts.saturation >= 0),
         "saturation", f"expected a non-negative command limit, found "
         f"{_show(opts.saturation)}"),
        (_finite(opts.noise_rms) and 0 <= opts.noise_rms, "noise_rms",
         f"expected a finite, non-negative noise RMS (output units), found "
         f"{_show(opts.noise_rms)}"),
        (_within(opts.monte_carlo, 0, MAX_MONTE_CARLO), "monte_carlo",
         f"expected 0 to {MAX_MONTE_CARLO} Monte-Carlo samples, found "
         f"{_show(opts.monte_carlo)}"),
        (_within(opts.seed, 0, 2**32 - 1), "seed",
         f"expected a seed in [0, 2^32), found {_show(opts.seed)}"),
        (opts.open_loop_unstable_poles is None or _within(opts.open_loop_unstable_poles, 0, 100),
         "open_loop_unstable_poles",
         f"expected 0 to 100 unstable poles, found {_show(opts.open_loop_unstable_poles)}"),
        (opts.open_loop_integrators is None or _within(opts.open_loop_integrators, 0, 3),
         "open_loop_integrators",
         f"expected 0 to 3 integrators, found {_show(opts.open_loop_integrators)}"),
        (opts.sample_rate_hz is None or (_finite(opts.sample_rate_hz)
                                         and 0 < opts.sample_rate_hz <= MAX_RATE_HZ),
         "sample_rate_hz", f"expected a sample rate in (0, {MAX_RATE_HZ:g}] Hz, found "
         f"{_show(opts.sample_rate_hz)}"),
        (opts.computation_delay_samples is None
         or _within(opts.computation_delay_samples, 0, MAX_DELAY_SAMPLES),
         "computation_delay_samples", f"expected 0 to {MAX_DELAY_SAMPLES} samples of "
         f"computation delay, found {_show(opts.computation_delay_samples)}"),
        (opts.hold_delay_s is None or (_finite(opts.hold_delay_s) and opts.hold_delay_s >= 0),
         "hold_delay_s", f"expected a non-negative, finite hold delay, found "
         f"{_show(opts.hold_delay_s)} s"),
        (_finite(opts.disturbance_amplitude) and opts.disturbance_amplitude >= 0,
         "disturbance_amplitude", f"expected a non-negative, finite disturbance, found "
         f"{_show(opts.disturbance_amplitude)}"),
        *_variation_checks(opts.variations),
    ]
    for ok, name, message in checks + _periodic_checks(opts):
        if not ok:
            # options only Python sets are named bare (the CLI has no flag to render)
            where = name if name in _PYTHON_ONLY else "${" + name + "}"
            raise InputError(message, where=where)


def _periodic_checks(opts: VerifyOptions) -> list[tuple[bool, str, str]]:
    """The periodic scenario's options (issue 26)."""
    hz = opts.spindle_hz
    # given as spindle_hz from Python and in rpm (/ 60) from the CLI: show both
    spindle = (f"{hz:g} Hz ({60 * hz:g} rpm)"
               if isinstance(hz, int | float) and not isinstance(hz, bool) else _show(hz))
    return [
        (opts.spindle_hz is None or (_finite(opts.spindle_hz) and opts.spindle_hz > 0),
         "spindle_hz", f"expected a positive, finite spindle speed, found {spindle}"),
        (_within(opts.revolutions, 3, MAX_REVOLUTIONS), "revolutions",
         f"expected 3 to {MAX_REVOLUTIONS} revolutions, found {_show(opts.revolutions)}"),
        (_within(opts.harmonics, 1, MAX_HARMONICS), "harmonics",
         f"expected 1 to {MAX_HARMONICS} harmonics, found {_show(opts.harmonics)}"),
        (opts.surface is None or opts.harmonics == 1, "harmonics",
         "expected harmonics or a surface, found both (a surface's tool path has its own)"),
        (_finite(opts.feed_m) and 0 <= opts.feed_m <= MAX_FEED_M, "feed_m",
         f"expected a feed per revolution in [0, {MAX_FEED_M:g}] m, found "
         f"{_show(opts.feed_m)} m"),
        (not opts.monte_carlo or not opts.scenarios or opts.scenarios[0] != PERIODIC, "monte_carlo",
         "the Monte-Carlo runs simulate the first scenario, which cannot be the periodic one; "
         "list another scenario first"),
    ]
