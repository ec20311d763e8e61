"""``fts verify``: closed-loop verification with pass/fail for CI."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import (
    ChannelOpt,
    JsonOpt,
    OutputOpt,
    QuietOpt,
    artefact_json,
    boundary,
    console,
    declare_outputs,
    fmt,
    fmt_duration,
    fmt_sig,
    parse_workers,
    pick_channels,
    progress_bar,
    show,
    with_flags,
)

_O = typer.Option
FILES = typer.Argument(..., metavar="PLANT... CONTROLLER",
                       help="One or more plant.json, then controller.json (the last file).")
SPEC = _O(None, "--spec", help="requirements.toml ([requirements] table).")
GM_MIN = _O(None, "--gain-margin-min", help="Absolute.")
GM_MIN_DB = _O(None, "--gain-margin-min-db", help="dB.")
PM_MIN = _O(None, "--phase-margin-min-deg", help="deg.")
CROSSOVER_MIN = _O(None, "--crossover-min-hz", help="Hz.")
BANDWIDTH_MIN = _O(None, "--bandwidth-min-hz", help="Hz.")
SM_MIN = _O(None, "--stability-margin-min", help="min |1+L| (= 1/Ms).")
ERR_MAX = _O(None, "--tracking-error-max", help="Max |error|, e.g. 0.5um (default unit m).")
DOB_GM = _O(None, "--dob-gain-margin-min", help="Loop at the plant input with the DOB "
            "(default: --gain-margin-min).")
DOB_PM = _O(None, "--dob-phase-margin-min-deg", help="Loop at the plant input with the DOB, "
            "deg (default: --phase-margin-min-deg).")
NO_INNER = _O(False, "--no-inner-loop-margins", help="Do not hold the DOB loop and the IFF "
              "damping loop to the margins (their stability is still checked).")
OVERSHOOT = _O(None, "--overshoot-max-pct", help="Step overshoot, % of the step.")
RISE = _O(None, "--rise-time-max-s", help="Step 10-90 % rise time, s.")
SETTLING = _O(None, "--settling-time-max-s", help="Step settling time, s (to the band).")
BAND = _O(None, "--settling-band-pct", help="Band of the settling time, % of the step "
          "(default 2).")
SSE = _O(None, "--steady-state-error-max", help="Step steady-state error, e.g. 10nm.")
USE_FRF = _O(False, "--use-frf", help="Analyse on the plant's measured FRF.")
OL_UNSTABLE = _O(None, "--open-loop-unstable-poles", help="Unstable plant poles (FRF-only "
                 "plants; default: what the controller was designed for, else 0).")
OL_INTEGRATORS = _O(None, "--open-loop-integrators", help="Poles at s = 0 (FRF-only plants; "
                    "default: what the controller was designed for, else 0).")
RATE = _O(None, "--sample-rate-hz", help="Rate of the sampled loop, Hz (default: the "
          "controller's).")
COMP_DELAY = _O(None, "--computation-delay-samples", help="Samples from measurement to "
                "command (default: the controller's design, else 0).")
HOLD_DELAY = _O(None, "--hold-delay-s", help="Delay the plant model carries for the hold it "
                "was identified through, s (default: the controller's design, else 0).")
SCENARIO = _O(["sine"], "--scenario", help="sine, triangle, step, cutting, periodic "
              "(repeatable).")
SPINDLE_RPM = _O(None, "--spindle-rpm", help="Periodic scenario: spindle speed, rpm (default: "
                 "the controller's repetitive controller's, else --frequency-hz).")
REVOLUTIONS = _O(100, "--revolutions", help="Periodic scenario: revolutions simulated.")
HARMONICS = _O(1, "--harmonics", help="Periodic scenario: harmonics of the revolution in the "
               "reference (amplitudes 1/n, peak --amplitude).")
SURFACE = _O(None, "--surface", help="Periodic scenario: surface.toml whose tool path is the "
             "reference (see docs/repetitive.md).")
FEED = _O("5um", "--feed", help="Periodic scenario with --surface: radial feed per "
          "revolution, e.g. 5um.")
FREQUENCY = _O(None, "--frequency-hz", help="Scenario frequency, Hz (default: 100, at most a "
               "fifth of the crossover).")
AMPLITUDE = _O(None, "--amplitude", help="Scenario amplitude in the plant's output unit, e.g. "
               "5um (default: 5um for a length, else what one input unit gives; at most what "
               "half the command limit gives).")
DURATION = _O(None, "--duration-s", help="Simulated time, s (at most 10).")
HYSTERESIS = _O(0.12, "--hysteresis", help="Bouc-Wen strength, fraction of span (0 = none).")
SATURATION = _O(None, "--saturation", help="Command limit, plant input units (default 10 for V "
                "inputs; 0 = none).")
NOISE = _O("0", "--noise", help="Sensor noise RMS, e.g. 2nm.")
MONTE_CARLO = _O(0, "--monte-carlo", help="Number of plant samples (at most 10000).")
SEED = _O(0, "--seed", help="Random seed (Monte-Carlo, noise).")
WORKERS = _O("1", "--workers", help="With --monte-carlo: processes (1-64), or a Dask scheduler "
             "tcp://host:port (extra 'dask'), analysing the samples (margins, bandwidth, "
             "stability); the batch simulation stays in this process. Same report for any "
             "value.")
JUNIT = _O(None, "--junit", help="Write JUnit XML, one case per check.")
PLOTS = _O(None, "--plots", help="Directory for figures, report.md and report.html.")
PLOT_FORMAT = _O("png", "--plot-format", help="png or svg.")


@app.command("verify")
@boundary
def verify_cmd(
    ctx: typer.Context, files: list[Path] = FILES, output: Path = OutputOpt,
    spec: Path = SPEC, gain_margin_min: float = GM_MIN, gain_margin_min_db: float = GM_MIN_DB,
    phase_margin_min_deg: float = PM_MIN, crossover_min_hz: float = CROSSOVER_MIN,
    bandwidth_min_hz: float = BANDWIDTH_MIN, stability_margin_min: float = SM_MIN,
    tracking_error_max: str = ERR_MAX, dob_gain_margin_min: float = DOB_GM,
    dob_phase_margin_min_deg: float = DOB_PM, no_inner_loop_margins: bool = NO_INNER,
    overshoot_max_pct: float = OVERSHOOT, rise_time_max_s: float = RISE,
    settling_time_max_s: float = SETTLING, settling_band_pct: float = BAND,
    steady_state_error_max: str = SSE, use_frf: bool = USE_FRF,
    open_loop_unstable_poles: int = OL_UNSTABLE, open_loop_integrators: int = OL_INTEGRATORS,
    sample_rate_hz: float = RATE,
    computation_delay_samples: int = COMP_DELAY, hold_delay_s: float = HOLD_DELAY,
    scenario: list[str] = SCENARIO, frequency_hz: float = FREQUENCY, amplitude: str = AMPLITUDE,
    duration_s: float = DURATION, hysteresis: float = HYSTERESIS, saturation: float = SATURATION,
    noise: str = NOISE, monte_carlo: int = MONTE_CARLO, seed: int = SEED,
    workers: str = WORKERS,
    junit: Path = JUNIT, plots: Path = PLOTS, plot_format: str = PLOT_FORMAT,
    spindle_rpm: float = SPINDLE_RPM, revolutions: int = REVOLUTIONS,
    harmonics: int = HARMONICS, surface: Path = SURFACE, feed: str = FEED,
    channel: list[str] = ChannelOpt, json_out: bool = JsonOpt, quiet: bool = QuietOpt,
) -> None:
    """Verify CONTROLLER on every PLANT; exit 0 if every check passes, 1 if one fails."""
    from .._pool import check_workers
    from ..errors import FtsError

    plants, controller = _split(files)
    _periodic_unused(ctx, scenario, surface)
    if not monte_carlo:
        from .common import refuse_unused

        refuse_unused(ctx, {"workers": "without --monte-carlo (it distributes the samples)"})
    check_workers(parse_workers(workers))  # before any file is read
    try:
        _verify(locals(), plants, controller)
    except FtsError as err:  # name the files behind the subjects before the boundary renders
        _name_subjects(err, plants, controller)
        raise


PERIODIC_ONLY = ("spindle_rpm", "revolutions", "harmonics", "surface", "feed")


def _periodic_unused(ctx: typer.Context, scenario: list[str], surface: Path | None) -> None:
    """The periodic scenario's options without it, and the options it would ignore."""
    from .common import refuse_unused

    if "periodic" not in scenario:
        refuse_unused(ctx, {k: "without --scenario periodic" for k in PERIODIC_ONLY})
        return
    if surface is None:
        refuse_unused(ctx, {"feed": "without --surface (a harmonic reference has no feed)"})
    if scenario == ["periodic"]:
        refuse_unused(ctx, {"duration_s": "with --scenario periodic alone (it runs "
                            "--revolutions)"})
        if surface is not None:
            refuse_unused(ctx, {"amplitude": "with --surface (its heights are the reference)"})


def _split(files: list[Path]) -> tuple[list[Path], Path]:
    from ..errors import InputError

    if len(files) < 2:
        raise InputError(f"expected one or more plants and then the controller (PLANT... "
                         f"CONTROLLER), found {len(files)} file", where="verify",
                         hint="see fts verify --help")
    return list(files[:-1]), files[-1]


def _name_subjects(err: Any, plants: list[Path], controller: Path) -> None:
    from ..errors import render_names

    names = {"controller": str(controller)}
    if len(plants) == 1:
        names["plant"] = str(plants[0])
    for attr in ("where", "message", "hint"):
        text = getattr(err, attr)
        if text:
            setattr(err, attr, render_names(text, {**names, **_passthrough(text, names)}))
    err.args = (err.one_line(),)


def _passthrough(text: str, names: dict[str, str]) -> dict[str, str]:
    """Keep every other ``${name}`` token for the boundary (which renders it as a flag)."""
    import re

    return {t: "${" + t + "}" for t in re.findall(r"\$\{(\w+)\}", text) if t not in names}


def _verify(a: dict[str, Any], plants: list[Path], controller: Path) -> None:
    from .._files import OutputSet
    from ..artefacts import load_artefact, make_provenance, with_provenance
    from ..verify.run import check

    outs = OutputSet()
    art_t, json_t = declare_outputs(outs, a["output"] or "report.json", json_out=a["json_out"])
    junit_t = outs.declare(a["junit"], what="JUnit report") if a["junit"] is not None else None
    plot_dir = _declare_plots(outs, a["plots"], a["plot_format"])
    ps, names = pick_channels([load_artefact(p, "plant") for p in plants], a["channel"],
                              [str(p) for p in plants])
    opts = _options(a, ps[0].units.output)
    c = load_artefact(controller, "controller")
    req = _requirements(a, c, ps[0].units.output)
    if show(a["quiet"], a["json_out"]) and a["monte_carlo"]:
        console().print(f"verifying with {a['monte_carlo']} Monte-Carlo samples ...")
    with progress_bar(a["quiet"], a["json_out"]) as opts.progress:
        result = check(ps, c, req, opts, plant_source=plants,
                       plant_names=names if a["channel"] else None,
                       workers=parse_workers(a["workers"]))
    inputs = {f"plant{i + 1}" if len(plants) > 1 else "plant": p for i, p in enumerate(plants)}
    report = with_provenance(result.artefact, make_provenance(
        sys.argv, {**inputs, "controller": controller,
                   **({"spec": a["spec"]} if a["spec"] else {})}))
    result.artefact = report
    text = artefact_json(report)
    outs.set(art_t, text)
    if json_t is not None:
        outs.set(json_t, text)
    if junit_t is not None:
        from ..verify.junit import report_junit_xml

        outs.set(junit_t, report_junit_xml(report))
    if plot_dir is not None:
        _set_plots(outs, plot_dir, result, a["plot_format"])
    outs.commit()
    if show(a["quiet"], a["json_out"]):
        _summary(report, a["output"] or Path("report.json"), ps[0].units.output)
    if not report.passed:
        _failures(report)
        raise typer.Exit(1)


def _requirements(a: dict[str, Any], c: Any, unit: str) -> Any:
    from ..errors import InputError
    from ..units import parse_quantity
    from ..verify.requirements import load_requirements, requirements_from_specs

    def length(name: str) -> float | None:
        v = a[name]
        if v is None:
            return None
        x = parse_quantity(v, default_unit=unit, where="${" + name + "}")
        if not x > 0:  # named by its flag here (the limit's key carries a unit suffix)
            raise InputError(f"expected a positive, finite limit, found {v}",
                             where="${" + name + "}")
        return x

    req = load_requirements(a["spec"]) if a["spec"] is not None else \
        requirements_from_specs(c.specs)
    keys = ("gain_margin_min", "gain_margin_min_db", "phase_margin_min_deg",
            "crossover_min_hz", "bandwidth_min_hz", "stability_margin_min",
            "dob_gain_margin_min", "dob_phase_margin_min_deg", "overshoot_max_pct",
            "rise_time_max_s", "settling_time_max_s", "settling_band_pct")
    return req.merged(**{k: a[k] for k in keys},
                      tracking_error_max_m=length("tracking_error_max"),
                      steady_state_error_max=length("steady_state_error_max"),
                      inner_loop_margins=False if a["no_inner_loop_margins"] else None)


def _options(a: dict[str, Any], unit: str) -> Any:
    """The verification options; amplitude and noise in the plant's output ``unit``."""
    from ..units import parse_quantity
    from ..verify.common import VerifyOptions
    from ..verify.options import validate_options

    opts = VerifyOptions(
        use_frf=a["use_frf"], open_loop_unstable_poles=a["open_loop_unstable_poles"],
        open_loop_integrators=a["open_loop_integrators"],
        scenarios=tuple(a["scenario"]), frequency_hz=a["frequency_hz"],
        amplitude=None if a["amplitude"] is None else parse_quantity(
            a["amplitude"], default_unit=unit, where="${amplitude}"),
        duration_s=a["duration_s"], hysteresis=a["hysteresis"], saturation=a["saturation"],
        noise_rms=parse_quantity(a["noise"], default_unit=unit, where="${noise}"),
        sample_rate_hz=a["sample_rate_hz"],
        computation_delay_samples=a["computation_delay_samples"],
        hold_delay_s=a["hold_delay_s"], monte_carlo=a["monte_carlo"], seed=a["seed"],
        **_periodic_options(a))
    validate_options(opts)
    return opts


def _periodic_options(a: dict[str, Any]) -> dict[str, Any]:
    """The periodic scenario's options (the surface file read here)."""
    from ..units import parse_quantity
    from ..verify.surface import load_surface
    from .common import given

    if "periodic" not in a["scenario"]:
        return {}
    rpm = a["spindle_rpm"]
    spindle = (rpm / 60.0 if rpm is not None
               else a["frequency_hz"] if given(a["ctx"], "frequency_hz") else None)
    return dict(spindle_hz=spindle, revolutions=a["revolutions"], harmonics=a["harmonics"],
        surface=load_surface(a["surface"]) if a["surface"] is not None else None,
        feed_m=parse_quantity(a["feed"], default_unit="m", where="${feed}"))


def _declare_plots(outs: Any, plots: Path | None, plot_format: str) -> Path | None:
    """The plot directory (created only when the run succeeds), validated now."""
    from ..errors import InputError

    if plot_format not in ("png", "svg"):
        raise InputError(f"unknown plot format {plot_format!r}; expected png or svg",
                         where="${plot_format}")
    return None if plots is None else outs.declare_dir(
        plots, what="plots directory", names=("report.md", "report.html"),
        suffixes=(f".{plot_format}",))


def _set_plots(outs: Any, directory: Path, result: Any, fmt_: str) -> None:
    from ..plots import figure_bytes
    from ..plots.html import report_html
    from ..plots.verify import report_markdown, verify_figures

    names = []
    figures = verify_figures(result)
    for name, fig in figures.items():
        fname = f"{name}.{fmt_}"
        outs.add_in(directory, fname, figure_bytes(fig, fmt_), what="plot")
        names.append(fname)
    outs.add_in(directory, "report.md", report_markdown(result.artefact, names), what="report")
    outs.add_in(directory, "report.html", report_html(result.artefact, figures), what="report")


def _value(v: Any) -> str:
    return str(v) if isinstance(v, bool) else fmt(v)


def _failures(report: Any) -> None:
    many = len(report.plants) > 1
    for ch in report.failed():
        on = f" on {ch.plant}" if many and ch.plant else ""
        detail = f"; {ch.detail}" if ch.detail else ""
        sys.stderr.write(f"FAILED {ch.name}{on}: {_value(ch.value)} (limit "
                         f"{_value(ch.limit)} {ch.unit}){detail}\n".replace(" )", ")"))


def _loop_rows(t: Any, label: str, lp: Any) -> None:
    if lp is None:
        return
    # GM in abs and dB, each margin beside the crossing it was taken at (MATLAB's
    # convention: the PM of least |PM|, signed, at its own crossover, not the lowest one)
    t.add_row(f"{label}: GM",
              f"{fmt(lp.gain_margin, '.3f')} ({fmt(lp.gain_margin_db, '.2f')} dB) at "
              f"{fmt_sig(lp.phase_crossover_hz)}", "abs (dB) at Hz")
    t.add_row(f"{label}: PM", f"{fmt(lp.phase_margin_deg, '.2f')} at "
              f"{fmt_sig(lp.phase_margin_hz)}", "deg at Hz")
    t.add_row(f"{label}: lowest crossover / 1/Ms", f"{fmt_sig(lp.crossover_hz)} / "
              f"{fmt(lp.stability_margin, '.3f')}", "Hz / -")
    dm, dm_unit = fmt_duration(lp.delay_margin_s)
    t.add_row(f"{label}: delay margin / stable", f"{dm} / {lp.closed_loop_stable}",
              f"{dm_unit} / -")


def _error_scale(unit: str) -> tuple[float, str]:
    """Tracking errors on the terminal: um for a length, else the output's SI unit."""
    return (1e6, "µm") if unit == "m" else (1.0, unit)


def _plant_table(pv: Any, title: str, unit: str = "m") -> Any:
    from rich.markup import escape
    from rich.table import Table

    m = pv.metrics
    t = Table(title=escape(title), header_style="bold")
    for col in ("quantity", "value", "unit"):
        t.add_column(col, justify="right" if col == "value" else "left")
    sampled = m.loop.loop == "sampled"
    _loop_rows(t, "loop (sampled)" if sampled else "loop", m.loop)
    _loop_rows(t, "loop (continuous design)", m.continuous_loop)
    _loop_rows(t, "with DOB at plant input" + (" (sampled)" if sampled else ""), m.dob_loop)
    _loop_rows(t, "IFF damping loop", m.damping_loop)
    for name, cl in m.closed_loop.items():
        t.add_row(f"-3 dB bandwidth ({name})", fmt_sig(cl.bandwidth_hz), "Hz")
    for name, by in m.tracking.items():
        for sc, v in by.items():
            _tracking_row(t, name, sc, v, unit)
    for name, v in (m.periodic or {}).items():
        _periodic_rows(t, name, v, unit)
    mc = m.monte_carlo
    if mc is not None:
        t.add_row("Monte-Carlo stable fraction", f"{mc.stable_fraction:.3f}", "")
        t.add_row("Monte-Carlo worst PM (least |PM|)", fmt(mc.phase_margin_deg.worst, ".2f"),
                  "deg")
        e = mc.tracking.max_abs_error_m.worst
        k, shown = _error_scale(unit)
        t.add_row("Monte-Carlo worst max |error|", fmt(e * k if e else None, ".3f"), shown)
    return t


def _tracking_row(t: Any, name: str, sc: str, v: Any, unit: str = "m") -> None:
    if v.diverged:
        t.add_row(f"max |error| ({name}, {sc})", "diverged", "")
        return
    k, shown = _error_scale(unit)
    err = v.max_abs_error_m * k if v.max_abs_error_m is not None else None
    t.add_row(f"max |error| ({name}, {sc})",
              f"{fmt(err, '.3f' if unit == 'm' else '.4g')} "
              f"({fmt(v.max_abs_error_pct, '.2f')} %)", f"{shown} (% span)")
    if v.step is not None:
        s = v.step
        ts = s.settling_time_s * 1e3 if s.settling_time_s is not None else None
        t.add_row(f"step overshoot / settling ({name})",
                  f"{fmt(s.overshoot_pct, '.2f')} / {fmt(ts, '.3f')}",
                  f"% / ms ({s.settling_band_pct:g} % band)")


def _periodic_rows(t: Any, name: str, v: Any, unit: str = "m") -> None:
    label = f"periodic ({name}, {v.revolutions} rev at {fmt_sig(v.frequency_hz, 4)} Hz)"
    if v.diverged:
        t.add_row(f"{label}: max |error|", "diverged", "")
        return
    # nm for a length (a diamond-turned surface's scale), else the output's own unit (the
    # record's fields are in the plant's output unit, whatever their _m names say)
    scale, shown = (1e9, "nm") if unit == "m" else (1.0, unit)

    def nm(x: float | None) -> str:
        return fmt(x * scale if x is not None else None, ".2f" if unit == "m" else ".4g")

    t.add_row(f"{label}: steady max |error| / RMS", f"{nm(v.max_abs_error_m)} / "
              f"{nm(v.rms_error_m)}", shown)
    t.add_row("  form error PV / RMS", f"{nm(v.form_error_pv_m)} / {nm(v.form_error_rms_m)}",
              shown)
    conv = "never" if v.converged_revolution is None else str(v.converged_revolution)
    ratio = "" if v.error_ratio is None else f"; {v.error_ratio:.4f} x without it"
    t.add_row("  converged from revolution" + ("; error ratio" if ratio else ""),
              conv + ratio, "")


def _summary(report: Any, output: Path, unit: str = "m") -> None:
    out = console()
    s = report.settings
    for pv in report.plants:
        out.print(_plant_table(pv, f"fts verify: {pv.name}", unit))
    out.print(f"loop: {s.loop}, {fmt(s.sample_rate_hz, 'g')} Hz, "
              f"{s.computation_delay_samples} sample(s) of computation delay, hold delay "
              f"{s.hold_delay_s:g} s", markup=False)
    for b in report.blocks:
        note = f" ({b.note})" if b.note else ""
        state = "stable" if b.stable else (
            "OPEN-LOOP UNSTABLE" if (b.max_pole_magnitude or 0.0) > 1 + 1e-12
            else "marginally stable")
        out.print(f"block {b.name}: {state}{note}", markup=False)
    many = len(report.plants) > 1
    for c in report.checks:
        on = f" on {c.plant}" if many and c.plant else ""
        gate = " [gate]" if c.kind == "gate" else ""
        out.print(f"{'PASS' if c.passed else 'FAIL'} {c.name}{on}{gate}: {_value(c.value)} "
                  f"(limit {_value(c.limit)} {c.unit})".replace(" )", ")"), markup=False)
    for w in report.warnings:
        out.print(f"warning: {with_flags(w, verify_cmd)}", markup=False)
    out.print(f"{'PASSED' if report.passed else 'FAILED'}; wrote {output}")
