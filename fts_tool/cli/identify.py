"""``fts identify``, ``fts excite``, ``fts simulate``: model identification and its helpers."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import JsonOpt, OutputOpt, QuietOpt, boundary, console, emit_artefact, fmt


@app.command("identify")
@boundary
def identify_cmd(
    data_path: Path = typer.Argument(..., metavar="DATA", help="Time series (CSV, .npz, .mat) "
                                     "or measured FRF (CSV with freq_hz)."),
    output: Path = OutputOpt,
    time_col: str = typer.Option("t", "--time-col", help="Time column, s."),
    fs: float = typer.Option(None, "--fs", help="Sample rate, Hz (when there is no time "
                             "column)."),
    input_col: str = typer.Option("u", "--input-col"),
    output_col: str = typer.Option("y", "--output-col"),
    force_col: str = typer.Option(None, "--force-col", help="Second output: collocated force "
                                  "sensor (IFF)."),
    input_unit: str = typer.Option("V", "--input-unit"),
    output_unit: str = typer.Option("m", "--output-unit", help="e.g. m, um, nm, rad, N."),
    force_unit: str = typer.Option("N", "--force-unit"),
    fmin: float = typer.Option(None, "--fmin", help="Band start, Hz."),
    fmax: float = typer.Option(None, "--fmax", help="Band end, Hz."),
    period_samples: int = typer.Option(None, "--period-samples", help="Period of a periodic "
                                       "excitation (detected when omitted)."),
    skip_periods: int = typer.Option(0, "--skip-periods", help="Leading transient periods to "
                                     "drop."),
    model: str = typer.Option("fts3", "--model", help="fts3 (FTS paper Eq. 8) or rational."),
    poles: int = typer.Option(None, "--poles", help="Rational: number of poles."),
    zeros: int = typer.Option(None, "--zeros", help="Rational: number of zeros."),
    order: str = typer.Option(None, "--order", help="'auto': choose the rational order by "
                              "validation."),
    no_delay: bool = typer.Option(False, "--no-delay", help="Fix the pure delay at 0."),
    plot: Path = typer.Option(None, "--plot", help="Bode figure: measured vs model, coherence."),
    json_out: bool = JsonOpt,
    quiet: bool = QuietOpt,
) -> None:
    """Identify a plant model from DATA and write plant.json."""
    import numpy as np

    from ..artefacts import make_provenance, with_provenance
    from ..artefacts.models import SignalUnits
    from ..errors import InputError
    from ..ident.identify import IdentifyOptions, identify
    from ..io.readers import FrfTable, read_measurement
    from ..units import si_unit, to_si

    if order not in (None, "auto"):
        raise InputError(f"expected --order auto, found {order!r}", where="--order")
    output = output or Path("plant.json")
    data = read_measurement(data_path, time_col=time_col, input_col=input_col,
                            output_col=output_col, force_col=force_col, fs=fs)
    k_in, k_out = to_si(1.0, input_unit), to_si(1.0, output_unit)
    if isinstance(data, FrfTable):
        data.h = data.h * (k_out / k_in)
    else:
        data.u = data.u * k_in
        data.y = data.y * k_out
        if data.force is not None:
            data.force = data.force * to_si(1.0, force_unit)
    units = SignalUnits(input=si_unit(input_unit), output=si_unit(output_unit))
    opts = IdentifyOptions(model=model, n_poles=poles, n_zeros=zeros,
                           order_auto=order == "auto", estimate_delay=not no_delay, fmin=fmin,
                           fmax=fmax, period_samples=period_samples,
                           skip_periods=skip_periods, units=units)
    result = identify(data, opts, where=str(data_path))
    plant = with_provenance(result.plant, make_provenance(sys.argv, {"data": data_path}))
    emit_artefact(plant, output, json_out=json_out)
    if plot is not None:
        from ..plots.ident import save_ident_bode

        save_ident_bode(plant, plot)
    if not (quiet or json_out):
        _summary(plant, output, np)


def _summary(plant: Any, output: Path, np: Any) -> None:
    from rich.table import Table

    out = console()
    m, fit = plant.model, plant.fit
    t = Table(title=f"fts identify ({m.structure})", header_style="bold")
    for col in ("parameter", "value", "± std", "unit"):
        t.add_column(col, justify="left" if col in ("parameter", "unit") else "right")
    sd = fit.param_std
    u = plant.units
    if m.params is not None:
        p = m.params
        t.add_row("gain ε", fmt(p.gain), fmt(sd.get("gain")), f"{u.output}/{u.input}")
        t.add_row("f0", fmt(p.f0_hz, ".6g"), fmt(sd.get("f0_hz")), "Hz")
        t.add_row("ζ", fmt(p.zeta), fmt(sd.get("zeta")), "")
        t.add_row("τ", fmt(p.tau_s), fmt(sd.get("tau_s")), "s")
    else:
        poles = np.roots(m.den)
        for r in sorted(poles[poles.imag >= 0], key=abs):
            z = -r.real / abs(r) if abs(r) > 0 else 0.0
            t.add_row("pole", f"{abs(r) / (2 * np.pi):.5g} Hz", "", f"ζ = {z:.4f}")
        zs = np.roots(m.num) if len(m.num) > 1 else []
        for r in sorted([z for z in zs if z.imag >= 0], key=abs):
            t.add_row("zero", f"{abs(r) / (2 * np.pi):.5g} Hz", "",
                      f"ζ = {-r.real / abs(r):.4f}" if abs(r) else "")
    t.add_row("delay", fmt(m.delay_s * 1e6, ".4g"), fmt(sd["delay_s"] * 1e6 if "delay_s" in sd
                                                        else None, ".2g"), "µs")
    t.add_row("NRMSE", f"{100 * fit.nrmse:.3f} %", "", f"{fit.fmin_hz:.4g}-{fit.fmax_hz:.5g} Hz")
    t.add_row("max error", f"{fit.max_mag_error_db:.2f} dB / {fit.max_phase_error_deg:.2f}°",
              "", "")
    if fit.coherence_min is not None:
        t.add_row("coherence min", f"{fit.coherence_min:.3f}", "", "")
    out.print(t)
    out.print(f"method: {fit.method}")
    for w in fit.warnings:
        out.print(f"warning: {w}")
    out.print(f"wrote {output}")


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
    quiet: bool = QuietOpt,
) -> None:
    """Write an excitation signal (columns t, u) for a measurement or fts simulate."""
    import numpy as np

    from ..artefacts import write_text_atomic
    from ..errors import InputError
    from ..ident.excite import chirp, multisine

    if kind == "chirp":
        t, u = chirp(f_start, f_stop, duration, fs, amplitude)
        extra = ""
    elif kind == "multisine":
        t, u, p = multisine(f_start, f_stop, duration, fs, amplitude, periods=periods,
                            seed=seed)
        extra = f", period {p} samples"
    else:
        raise InputError(f"unknown kind {kind!r}; expected chirp or multisine", where="--kind")
    write_text_atomic(output, lambda: _csv(["t", "u"], np.column_stack([t, u])))
    if not quiet:
        console().print(f"wrote {output}: {kind} {f_start:g}-{f_stop:g} Hz, {t.size} samples "
                        f"at {fs:g} Hz{extra}")


def _csv(names: list[str], data: Any) -> str:
    import io

    import numpy as np

    buf = io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.10g")
    return buf.getvalue()


@app.command("simulate")
@boundary
def simulate_cmd(
    plant_path: Path = typer.Argument(..., metavar="PLANT"),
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

    from ..artefacts import load_artefact, write_text_atomic
    from ..errors import InputError
    from ..ident.excite import simulate_measurement
    from ..io.readers import read_timeseries

    plant = load_artefact(plant_path, "plant")
    ts = read_timeseries(excitation, output_col="u")
    text = noise.strip()
    try:
        level = float(text.rstrip("%")) / (100 if text.endswith("%") else 1)
    except ValueError:
        raise InputError(f"expected a number or a percentage, found {noise!r}",
                         where="--noise") from None
    y, force = simulate_measurement(plant, ts.u, ts.fs, noise=level,  # type: ignore[arg-type]
                                    noise_relative=text.endswith("%"), hysteresis=hysteresis,
                                    seed=seed)
    t = np.arange(ts.u.size) / ts.fs
    cols, names = [t, ts.u, y], ["t", "u", "y"]
    if force is not None:
        cols.append(force)
        names.append("f")
    write_text_atomic(output, lambda: _csv(names, np.column_stack(cols)))
    if not quiet:
        console().print(f"wrote {output}: {t.size} samples, noise {noise}, hysteresis "
                        f"{hysteresis:g}")
