"""``fts identify``, ``fts excite``, ``fts simulate``: model identification and its helpers."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import (
    JsonOpt,
    OutputOpt,
    QuietOpt,
    artefact_json,
    boundary,
    console,
    declare_figure,
    declare_outputs,
    figure_format,
    flag_names,
    fmt,
    fmt_duration,
    fmt_sig,
    no_effect,
    progress_bar,
    show,
    with_flags,
)

_DATA = typer.Argument(..., metavar="DATA", help="Time series (CSV, .npz, "
    ".mat; or an input and an output .npy file), or a "
    "measured FRF (CSV with a frequency column, .npz/.mat "
    "with a frequency array, universal file .uff/.unv).")

_CHANNEL = typer.Option(None, "--channel", metavar="OUT,IN", help="Multi-input data: "
    "identify this channel only (e.g. y2,u1 or 2,1), estimated "
    "from every input.")

_MODEL = typer.Option("auto", "--model", help="auto (default: chosen by held-out "
    "validation), fts3 (FTS paper Eq. 8) or rational.")

_WEIGHTING = typer.Option("auto", "--weighting", help="auto (chosen by validation), "
    "noise (the data's noise, measured or estimated), none (plain), coherence or variance.")

_HOLD = typer.Option("auto", "--hold", help="How a time series' input reached the "
    "plant: zoh (a DAQ held each sample: the hold is taken out), "
    "none (the input was measured as it acted, e.g. a force or "
    "torque sensor) or auto (zoh for an input in V or of no named "
    "unit, none for any other unit).")

_MAX_VALIDATION_ERROR = typer.Option("15%", "--max-validation-error",
    help="Held-out NRMSE above which the model is "
    "flagged and the run exits 1 (e.g. 15% or "
    "0.15).")

_VALIDATE = typer.Option(None, "--validate", metavar="OTHER", help="Held-out data "
    "in the same format (another record or period set): "
    "structure, order and delay are chosen on it.")

_SKIP_PERIODS = typer.Option(None, "--skip-periods", help="Leading transient periods "
    "to drop (default: a transient first period is found "
    "and dropped).")

_INPUT_COL = typer.Option(None, "--input-col", help="Input column(s), comma-"
    "separated (default: u, else u1, u2 ...).")

_OUTPUT_COL = typer.Option(None, "--output-col", help="Output column(s), comma-"
    "separated (default: y, else y1, y2 ...).")


_FS = typer.Option(None, "--fs", help="Sample rate, Hz (when there is no time "
    "column).")


_FORCE_COL = typer.Option(None, "--force-col", help="Second output: collocated force "
    "sensor (IFF).")


_OUTPUT_UNIT = typer.Option(None, "--output-unit", help="e.g. m, um, nm, rad, N; "
    "default: from the column name (y_um), else m.")


_FORCE_UNIT = typer.Option(None, "--force-unit", help="Default: from the column "
    "name, else N.")


_INPUT_UNIT = typer.Option(None, "--input-unit", help="Default: from the column name "
    "(u_mV, u [mV]), else V.")


@app.command("identify")
@boundary
def identify_cmd(
    data: list[Path] = _DATA,
    output: Path = OutputOpt,
    time_col: str = typer.Option("t", "--time-col", help="Time column, s."),
    fs: float = _FS,
    input_col: str = _INPUT_COL,
    output_col: str = _OUTPUT_COL,
    force_col: str = _FORCE_COL,
    input_unit: str = _INPUT_UNIT,
    output_unit: str = _OUTPUT_UNIT,
    force_unit: str = _FORCE_UNIT,
    channel: str = _CHANNEL,
    fmin: float = typer.Option(None, "--fmin", help="Band start, Hz."),
    fmax: float = typer.Option(None, "--fmax", help="Band end, Hz."),
    period_samples: int = typer.Option(None, "--period-samples", help="Period of a periodic "
                                       "excitation (detected when omitted)."),
    skip_periods: int = _SKIP_PERIODS,
    model: str = _MODEL,
    weighting: str = _WEIGHTING,
    hold: str = _HOLD,
    n_poles: int = typer.Option(None, "--poles", help="Rational: number of poles."),
    n_zeros: int = typer.Option(None, "--zeros", help="Rational: number of zeros."),
    order: str = typer.Option(None, "--order", help="'auto': choose the rational order by "
                              "validation (the default without --poles)."),
    max_order: int = typer.Option(None, "--max-order", help="Bound of the automatic order "
                                  "scan, poles (default 60)."),
    max_validation_error: str = _MAX_VALIDATION_ERROR,
    validate: Path = _VALIDATE,
    no_delay: bool = typer.Option(False, "--no-delay", help="Fix the pure delay at 0 (else "
                                  "it is kept only when it lowers the validation error)."),
    plot: Path = typer.Option(None, "--plot", help="Bode figure: measured vs model, coherence."),
    json_out: bool = JsonOpt,
    quiet: bool = QuietOpt,
) -> None:
    """Identify a plant model from DATA and write plant.json (exit 1: not validated)."""
    from .._files import OutputSet
    from ..artefacts import make_provenance, with_provenance
    from ..ident.identify import IdentifyOptions, identify
    from ..io import read_measurement

    limit = _checked(data, model, order, max_validation_error, n_poles=n_poles,
                     n_zeros=n_zeros, max_order=max_order)
    outs = OutputSet()
    art_t, json_t = declare_outputs(outs, output or "plant.json", json_out=json_out)
    plot_t = declare_figure(outs, plot) if plot is not None else None

    def read(path: list[Path]) -> Any:
        return read_measurement([*path], time_col=time_col, input_col=_cols(input_col),
                                output_col=_cols(output_col), force_col=force_col, fs=fs,
                                input_unit=input_unit, output_unit=output_unit,
                                force_unit=force_unit, channel=channel)

    measured = read(data)
    other = read([validate]) if validate is not None else None
    with progress_bar(quiet, json_out) as progress:
        opts = IdentifyOptions(model=model, weighting=weighting, hold=hold, n_poles=n_poles,
                               n_zeros=n_zeros, order_auto=order == "auto",
                               estimate_delay=not no_delay, fmin=fmin, fmax=fmax,
                               period_samples=period_samples, skip_periods=skip_periods,
                               max_order=max_order, max_validation_error=limit,
                               channel=channel, progress=progress,
                               names=flag_names(identify_cmd))
        result = identify(measured, opts, validation=other)
    inputs = {f"data{i + 1}" if len(data) > 1 else "data": p for i, p in enumerate(data)}
    if validate is not None:
        inputs["validate"] = validate
    plant = with_provenance(result.artefact, make_provenance(sys.argv, inputs))
    text = artefact_json(plant)
    outs.set(art_t, text)
    if json_t is not None:
        outs.set(json_t, text)
    if plot_t is not None:
        _plot(outs, plot_t, plant)
    outs.commit()
    if show(quiet, json_out):
        _summary(plant, output or Path("plant.json"))
    if plant.fit is not None and plant.fit.flags:
        raise typer.Exit(1)


def _checked(data: list[Path], model: str, order: str | None, max_validation_error: str,
             **rational: Any) -> float:
    """The options checked before the work; the held-out error limit as a fraction."""
    from ..errors import InputError
    from ..units import parse_level

    if order not in (None, "auto"):
        raise InputError(f"expected 'auto', found {order!r}", where="${order}")
    if not 1 <= len(data) <= 2:
        raise InputError(f"expected one data file, or an input and an output .npy file, found "
                         f"{len(data)} paths", where="${data}")
    _rational_only(model, order=order, **rational)
    return parse_level(max_validation_error, where="${max_validation_error}")[0]


def _cols(text: str | None) -> list[str] | None:
    """Comma-separated column names."""
    if text is None:
        return None
    return [c.strip() for c in text.split(",") if c.strip()]


def _rational_only(model: str, **given: Any) -> None:
    """The rational model's options are an error with the fts3 model (they would be
    ignored)."""
    if model == "fts3":
        for name, value in given.items():
            if value is not None:
                raise no_effect(name, "with the fts3 model (a rational-model option; give "
                                "${model} rational)")


def _plot(outs: Any, target: Any, plant: Any) -> None:
    from ..plots import figure_bytes
    from ..plots.ident import ident_bode

    outs.set(target, figure_bytes(ident_bode(plant), figure_format(target)))


def _summary(plant: Any, output: Path) -> None:
    from rich.table import Table

    out = console()
    fit = plant.fit
    if plant.channels:
        _channels_table(plant)
    else:
        m = plant.model
        t = Table(title=f"fts identify ({m.structure})", header_style="bold")
        for col in ("parameter", "value", "± std", "unit"):
            t.add_column(col, justify="left" if col in ("parameter", "unit") else "right")
        sd = fit.param_std
        for row in _parameter_rows(plant):
            t.add_row(*row)
        value, unit = fmt_duration(m.delay_s)
        scale = {"µs": 1e6, "ms": 1e3, "s": 1.0}[unit]
        t.add_row("delay", value, _std(sd["delay_s"] * scale if "delay_s" in sd else None,
                                       ".2g"), unit)
        if m.hold_delay_s:  # the summary's delay and the notes' fitted one differ by it
            t.add_row("  of it, DAQ hold", fmt_sig(m.hold_delay_s * scale, 4), "", unit)
        band = f"{fit.fmin_hz:.4g}-{fit.fmax_hz:.5g} Hz"
        used = f", {fit.lines_used} lines" if fit.lines_used is not None else ""
        t.add_row("fit NRMSE (unweighted, lines fitted)", f"{100 * fit.nrmse:.3f} %", "",
                  band + used)
        if fit.nrmse_coherent is not None:
            t.add_row("fit NRMSE (coherence ≥ 0.9 only)", f"{100 * fit.nrmse_coherent:.3f} %",
                      "", "")
        t.add_row("max error", f"{fit.max_mag_error_db:.2f} dB / "
                  f"{fit.max_phase_error_deg:.2f}°", "", "")
        if fit.coherence_min is not None:
            t.add_row("coherence min", f"{fit.coherence_min:.3f}", "", "")
        out.print(t)
    if fit.estimator is not None:
        out.print(f"FRF estimate: {fit.estimator.description}", markup=False)
    if fit.validation_nrmse is not None:
        floor = (f"; the data's own noise accounts for {100 * fit.validation_noise_nrmse:.3g} %"
                 if fit.validation_noise_nrmse is not None else "")
        out.print(f"held-out NRMSE (the larger of the plain and the noise-weighted figure): "
                  f"{100 * fit.validation_nrmse:.3f} % on {fit.validation} (limit "
                  f"{100 * (fit.max_validation_error or 0):.3g} %{floor})", markup=False)
    if fit.order_scan:
        _scan_table(fit)
    out.print(f"method: {fit.method}", markup=False)
    for s in fit.screened:
        shown = ", ".join(f"{x:g}" for x in s.freq_hz[:5]) + (" ..." if s.count > 5 else "")
        out.print(f"dropped {s.count} line(s): {s.reason} ({shown} Hz)", markup=False)
    for n in fit.notes:
        out.print(f"note: {with_flags(n, identify_cmd)}", markup=False)
    for w in fit.warnings:
        out.print(f"warning: {with_flags(w, identify_cmd)}", markup=False)
    for fl in fit.flags:
        out.print(f"NOT VALIDATED: {with_flags(fl, identify_cmd)}", markup=False)
    out.print(f"wrote {output}")


def _channels_table(plant: Any) -> None:
    import numpy as np
    from rich.table import Table

    t = Table(title=f"fts identify ({len(plant.channels)} channels, common poles)",
              header_style="bold")
    for col in ("output <- input", "fit NRMSE", "held-out NRMSE", "zeros", "delay"):
        t.add_column(col, justify="left" if col.startswith("output") else "right")
    for c in plant.channels:
        z = c.model.zpk
        t.add_row(f"{c.output} <- {c.input}", f"{100 * c.fit.nrmse:.2f} %",
                  fmt(None if c.fit.validation_nrmse is None else 100 * c.fit.validation_nrmse,
                      ".3g") + " %", str(len(z.zeros_re) if z is not None else 0),
                  f"{c.model.delay_s * 1e6:.4g} µs")
    console().print(t)
    modes = ", ".join(f"{md.f_hz:.5g} Hz (ζ {md.zeta:.3g})" for md in plant.fit.modes[:12])
    n_p = len(plant.channels[0].model.zpk.poles_re) if plant.channels[0].model.zpk else 0
    more = " ..." if len(plant.fit.modes) > 12 else ""
    console().print(f"{n_p} common poles; modes: {modes}{more}", markup=False)
    del np


def _scan_table(fit: Any) -> None:
    from rich.table import Table

    t = Table(title="order scan (fit NRMSE: plain, on the fitting lines; held-out: the score)",
              header_style="bold")
    for col in ("poles", "zeros", "delay", "fit NRMSE", "held-out NRMSE"):
        t.add_column(col, justify="right")
    n_chosen = None
    if fit.structure_scan:
        chosen = [r for r in fit.structure_scan if r.chosen]
        if chosen and chosen[0].structure == "rational":
            n_chosen = chosen[0].poles
    for r in fit.order_scan:
        t.add_row(str(r.poles), str(r.zeros), f"{r.delay_s * 1e6:.4g} µs" if r.delay_s else "-",
                  f"{100 * r.fit_nrmse:.2f} %", f"{100 * r.validation_nrmse:.2f} %")
    console().print(t)
    if n_chosen is not None:
        console().print(f"written: {n_chosen} poles (after removing those the data do not "
                        "support)", markup=False)


def _std(value: float | None, spec: str = ".4g") -> str:
    """A standard deviation; '-' where none was estimated (a parameter held fixed)."""
    return "-" if value is None else fmt(value, spec)


def _parameter_rows(plant: Any) -> list[tuple[str, str, str, str]]:
    import numpy as np

    from ..systems import plant_model

    m, sd, u = plant.model, plant.fit.param_std, plant.units
    if m.params is not None:
        p = m.params
        return [("gain ε", fmt(p.gain), _std(sd.get("gain")), f"{u.output}/{u.input}"),
                ("f0", fmt(p.f0_hz, ".6g"), _std(sd.get("f0_hz")), "Hz"),
                ("ζ", fmt(p.zeta), _std(sd.get("zeta")), ""),
                ("τ", fmt(p.tau_s), _std(sd.get("tau_s")), "s")]
    rows = []
    if plant.fit.modes:
        for md in plant.fit.modes:
            rows.append(("mode f", f"{md.f_hz:.5g}", _std(md.f_std_hz, ".2g"), "Hz"))
            rows.append(("  ζ", f"{md.zeta:.4f}", _std(md.zeta_std, ".2g"), ""))
    tf = plant_model(plant)
    for kind, roots in (("pole", tf.poles), ("zero", tf.zeros)):
        if kind == "pole" and plant.fit.modes:
            roots = roots[roots.imag == 0]
        for r in sorted(roots[roots.imag >= 0], key=abs):
            z = f"ζ = {-r.real / abs(r):.4f}" if abs(r) > 0 else ""
            rows.append((kind, f"{abs(r) / (2 * np.pi):.5g} Hz", "", z))
    return rows


@app.command("excite")
@boundary
def excite_cmd(
    output: Path = typer.Option(Path("excitation.csv"), "-o", "--output"),
    kind: str = typer.Option("chirp", "--kind", help="chirp (linear) or multisine."),
    f_start: float = typer.Option(10.0, "--f-start", help="Hz."),
    f_stop: float = typer.Option(5000.0, "--f-stop", help="Hz."),
    duration: float = typer.Option(1.0, "--duration", help="s (one period for multisine)."),
    fs: float = typer.Option(50e3, "--fs", help="Sample rate, Hz."),
    amplitude: float = typer.Option(1.0, "--amplitude", help="Peak, input units."),
    periods: int = typer.Option(1, "--periods", help="Multisine periods."),
    seed: int = typer.Option(0, "--seed"),
    tail_s: float = typer.Option(0.0, "--tail-s", help="Chirp: silence after the sweep, s "
                                 "(as long as the plant's delay and its modes' decay)."),
    quiet: bool = QuietOpt,
) -> None:
    """Write an excitation signal (columns t, u) for a measurement or fts simulate."""
    import numpy as np

    from .._files import OutputSet
    from ..errors import InputError
    from ..io import csv_text
    from ..sim import chirp, multisine

    if kind not in ("chirp", "multisine"):
        raise InputError(f"unknown kind {kind!r}; expected chirp or multisine", where="${kind}")
    if kind == "chirp":  # a chirp has no random phases and one period
        for name, value, default in (("seed", seed, 0), ("periods", periods, 1)):
            if value != default:
                raise no_effect(name, "with a chirp (a multisine option)")
    elif tail_s:
        raise no_effect("tail_s", "with a multisine (a periodic signal has no tail)")
    outs = OutputSet()
    target = outs.declare(output, what="excitation")
    if kind == "chirp":
        t, u = chirp(f_start, f_stop, duration, fs, amplitude, tail_s=tail_s)
        extra = f", then {tail_s:g} s of silence" if tail_s else ""
    else:
        t, u, p = multisine(f_start, f_stop, duration, fs, amplitude, periods=periods,
                            seed=seed)
        extra = f", period {p} samples"
    outs.set(target, lambda: csv_text(["t", "u"], np.column_stack([t, u])))
    outs.commit()
    if not quiet:
        console().print(f"wrote {output}: {kind} {f_start:g}-{f_stop:g} Hz, {t.size} samples "
                        f"at {fs:g} Hz{extra}")


@app.command("simulate")
@boundary
def simulate_cmd(
    plant: Path = typer.Argument(..., metavar="PLANT"),
    excitation: Path = typer.Argument(..., metavar="EXCITATION", help="CSV with t, u."),
    output: Path = typer.Option(Path("sweep.csv"), "-o", "--output"),
    noise: str = typer.Option("0", "--noise", help="Output noise RMS in output units, or a "
                              "percentage of the output RMS (e.g. 0.5%)."),
    hysteresis: float = typer.Option(0.0, "--hysteresis", help="Bouc-Wen strength on the "
                                     "input, fraction of span (piezo: 0.10-0.15)."),
    seed: int = typer.Option(0, "--seed"),
    quiet: bool = QuietOpt,
) -> None:
    """Simulate a measurement of PLANT (ZOH input, noise, hysteresis): CSV with t, u, y[, f]."""
    import numpy as np

    from .._files import OutputSet
    from ..artefacts import load_artefact
    from ..ident.measure import simulate_plant_measurement
    from ..io import csv_text, read_timeseries
    from ..units import parse_level

    outs = OutputSet()
    target = outs.declare(output, what="measurement")
    p = load_artefact(plant, "plant")
    ts = read_timeseries(excitation, output_col="u")
    level, relative = parse_level(noise, where="${noise}")
    y, force = simulate_plant_measurement(p, ts.u, ts.fs, noise=level, noise_relative=relative,
                                          hysteresis=hysteresis, seed=seed)
    t = np.arange(ts.u.size) / ts.fs
    cols, names = [t, ts.u, y], ["t", "u", "y"]
    if force is not None:
        cols.append(force)
        names.append("f")
    outs.set(target, lambda: csv_text(names, np.column_stack(cols)))
    outs.commit()
    if not quiet:
        console().print(f"wrote {output}: {t.size} samples, noise {noise}, hysteresis "
                        f"{hysteresis:g}")
