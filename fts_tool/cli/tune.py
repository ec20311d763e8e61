"""``fts tune``: controller synthesis (LP-PID + DOB + feedforward, or IFF)."""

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
    declare_figure,
    declare_outputs,
    fmt,
    fmt_duration,
    fmt_sig,
    pick_channels,
    refuse_unused,
    show,
    with_flags,
)

STRATEGIES = ("pid", "iff")


_O = typer.Option
PLANTS = typer.Argument(..., metavar="PLANT...", help="plant.json (fts.plant), or "
                        "mechanism.json for its predicted plant; several plants get one "
                        "controller meeting the specs on every one.")
STRATEGY = _O("pid", "--strategy", help="pid (FTS paper) or iff (IFF paper).")
GAIN_MARGIN = _O([1.5], "--gain-margin", help="Minimum gain margin (absolute; PID); once, "
                 "or once per plant.")
PHASE_MARGIN = _O(None, "--phase-margin", help="Minimum phase margin, deg (default 50 for pid, "
                  "60 for iff); once, or once per plant.")
CROSSOVER = _O([500.0], "--crossover-hz", help="Minimum (lowest) gain crossover, Hz (PID); "
               "once, or once per plant. --method lp holds the loop at it (Eq. 11's l2 on "
               "both sides), so its crossover lands at or just above it.")
DERIVATIVE_POLE = _O(5e4, "--derivative-pole-rad-s", help="Pole of the derivative filter, "
                     "rad/s (Eq. 9).")
METHOD = _O("refine", "--method", help="refine: the LP, then a local optimum of the true "
            "specs; lp: the FTS paper's linear programme as published.")
OBJECTIVE = _O("integral", "--objective", help="integral (max ki) or crossover (highest "
               "crossover meeting the margins).")
MAX_SENS = _O(None, "--max-sensitivity", help="Bound on max |S| (refine default: the LP "
              "design's, at least 2 = 6 dB; 'inf' for none).")
MAX_GAIN = _O(None, "--max-controller-gain", help="Bound on |C| above "
              "--controller-gain-above-hz (noise, saturation).")
GAIN_ABOVE = _O(None, "--controller-gain-above-hz", help="Where the |C| bound starts, Hz "
                "(default 10x the crossover).")
STRUCTURE = _O("pid", "--structure", help="pid (Eq. 9) or laguerre (an integrator and "
               "--laguerre-order Laguerre terms).")
LAG_ORDER = _O(4, "--laguerre-order", help="Laguerre terms besides the integrator.")
LAG_POLE = _O(None, "--laguerre-pole-hz", help="Laguerre pole, Hz (default the crossover).")
NOTCH = _O([], "--notch-hz", help="Notch filter at this frequency, Hz (repeatable).")
AUTO_NOTCH = _O(False, "--auto-notch", help="Notches at the plant's lightly damped modes "
                "above the crossover.")
NOTCH_WIDTH = _O(0.5, "--notch-width", help="Damping of the notch poles (its width).")
LOWPASS = _O(None, "--lowpass-hz", help="Butterworth roll-off of the controller, Hz.")
LOWPASS_ORDER = _O(2, "--lowpass-order", help="Order of the roll-off.")
LOOP = _O("sampled", "--loop", help="sampled: design the loop that runs (ZOH plant, delays, "
          "the discrete controller); continuous: the paper's continuous loop.")
RATE = _O(None, "--sample-rate-hz", help="Sample rate of the loop and the discrete "
          "controller, Hz (default: the rate of the plant's identification data, else 50000).")
COMP_DELAY = _O(0, "--computation-delay-samples", help="Samples between measuring and "
                "applying a command (sampled loop).")
HOLD_DELAY = _O(None, "--hold-delay-s", help="Part of the model's delay due to the hold it "
                "was identified through, s (replaced by the exact hold; default the plant's "
                "model.hold_delay_s).")
INTEGRATORS = _O(0, "--open-loop-integrators", help="Poles at s = 0 of an FRF-only plant.")
OL_UNSTABLE = _O(0, "--open-loop-unstable-poles", help="Right-half-plane poles of an FRF-only "
                 "plant (its Nyquist count needs them; a model gives its own).")
ACCEPT_DOB = _O(False, "--accept-dob-margins/--strict", help="Keep an explicit "
                "--dob-cutoff-hz whose loop at the plant input breaks the margins (fts verify "
                "fails it), with a warning; by default (--strict) it is refused, exit 1.")
DOB = _O(None, "--dob-cutoff-hz", help="DOB Q cut-off, Hz (default: the highest up to "
         "800 Hz whose loop at the plant input keeps the margins).")
NO_DOB = _O(False, "--no-dob", help="No disturbance observer.")
FF = _O(None, "--ff-cutoff-hz", help="Feedforward Q_c cut-off, Hz (default: the paper's "
        "2000 Hz, at most 0.2 x the sample rate; none on a non-minimum-phase P_m).")
NO_FF = _O(False, "--no-ff", help="No feedforward.")
GRID = _O(4000, "--grid-points", help="Log-spaced design grid size (refined around "
          "resonances; 50-200000).")
USE_FRF = _O(False, "--use-frf", help="Design on the plants' measured FRFs.")
DISCRETIZATION = _O("tustin", "--discretization", help="tustin (pre-warped at crossover) or "
                    "zoh.")
DAMPING = _O(0.707, "--damping", help="Target damping ratio (IFF).")
CLASSICAL = _O(False, "--classical", help="Classical IFF, beta = 0 (IFF).")
BETA = _O(None, "--beta", help="Feed-through beta instead of the one from --damping (IFF; "
          "K_a(v-1) < beta < 0).")
INTEGRAL = _O(None, "--integral-gain", help="K_t1 of the plain integral tracking loop reported "
              "for comparison (IFF).")
GAIN_MARGIN_DB = _O(6.0, "--gain-margin-db", help="Minimum gain margin of the tracking loop, "
                    "dB (IFF).")
PLOT = _O(None, "--plot", help="Write the Nyquist (PID) or Bode (IFF) figure (PNG/SVG/PDF by "
          "suffix).")
EXPORT_C = _O(None, "--export-c", help="Write a C header with the discrete blocks as "
              "second-order sections.")
RCF = _O(None, "--repetitive-hz", help="Add a plug-in repetitive controller for a reference "
         "that repeats at this frequency, Hz (the spindle speed in revolutions per second; "
         "PID).")
RCQ = _O(None, "--repetitive-q-cutoff-hz", help="Cut-off of its robustness filter Q, Hz "
         "(default: the highest that keeps max |Q (1 - k L T)| <= 0.8, from the loop's "
         "bandwidth down).")
RCK = _O(0.5, "--repetitive-gain", help="Its learning gain k, in (0, 2).")


@app.command("tune")
@boundary
def tune_cmd(
    ctx: typer.Context, plant: list[Path] = PLANTS, output: Path = OutputOpt,
    strategy: str = STRATEGY, gain_margin: list[float] = GAIN_MARGIN,
    phase_margin_deg: list[float] = PHASE_MARGIN,
    crossover_hz: list[float] = CROSSOVER, derivative_pole_rad_s: float = DERIVATIVE_POLE,
    method: str = METHOD, objective: str = OBJECTIVE, max_sensitivity: float = MAX_SENS,
    max_controller_gain: float = MAX_GAIN, controller_gain_above_hz: float = GAIN_ABOVE,
    structure: str = STRUCTURE, laguerre_order: int = LAG_ORDER,
    laguerre_pole_hz: float = LAG_POLE, notch_hz: list[float] = NOTCH,
    auto_notch: bool = AUTO_NOTCH, notch_width: float = NOTCH_WIDTH,
    lowpass_hz: float = LOWPASS, lowpass_order: int = LOWPASS_ORDER, loop: str = LOOP,
    sample_rate_hz: float = RATE, computation_delay_samples: int = COMP_DELAY,
    hold_delay_s: float = HOLD_DELAY, open_loop_integrators: int = INTEGRATORS,
    open_loop_unstable_poles: int = OL_UNSTABLE, accept_dob_margins: bool = ACCEPT_DOB,
    dob_cutoff_hz: float | None = DOB, no_dob: bool = NO_DOB,
    ff_cutoff_hz: float | None = FF, no_ff: bool = NO_FF, grid_points: int = GRID,
    use_frf: bool = USE_FRF, discretization: str = DISCRETIZATION, damping: float = DAMPING,
    classical: bool = CLASSICAL, beta: float = BETA, integral_gain: float = INTEGRAL,
    gain_margin_db: float = GAIN_MARGIN_DB, plot: Path = PLOT, export_c: Path = EXPORT_C,
    repetitive_hz: float = RCF, repetitive_q_cutoff_hz: float = RCQ, repetitive_gain: float = RCK,
    channel: list[str] = ChannelOpt, json_out: bool = JsonOpt, quiet: bool = QuietOpt,
) -> None:
    """Synthesise a controller for PLANT (or one for several plants) and write
    controller.json."""
    from .._files import OutputSet
    from ..artefacts import make_provenance, with_provenance
    from ..errors import InputError

    if strategy not in STRATEGIES:
        raise InputError(f"unknown strategy {strategy!r}; expected one of: "
                         f"{', '.join(STRATEGIES)}", where="${strategy}")
    refuse_unused(ctx, _unused(strategy, no_dob, no_ff, classical, use_frf,
                          bool(notch_hz) or auto_notch, repetitive_hz))
    outs = OutputSet()
    art_t, json_t = declare_outputs(outs, output or "controller.json", json_out=json_out)
    plot_t = declare_figure(outs, plot) if plot is not None else None
    c_t = outs.declare(export_c, what="C header") if export_c is not None else None
    targets, labels = _targets(plant, channel)
    if strategy == "pid":
        from ..tuning.pid import tune_pid

        design: Any = tune_pid(
            targets, gain_margin=gain_margin, phase_margin_deg=phase_margin_deg or [50.0],
            crossover_hz=crossover_hz, derivative_pole_rad_s=derivative_pole_rad_s,
            method=method, objective=objective, max_sensitivity=max_sensitivity,
            max_controller_gain=max_controller_gain,
            controller_gain_above_hz=controller_gain_above_hz, structure=structure,
            laguerre_order=laguerre_order, laguerre_pole_hz=laguerre_pole_hz,
            notch_hz=tuple(notch_hz), auto_notch=auto_notch, notch_width=notch_width,
            lowpass_hz=lowpass_hz, lowpass_order=lowpass_order, loop=loop,
            sample_rate_hz=sample_rate_hz, computation_delay_samples=computation_delay_samples,
            hold_delay_s=hold_delay_s, open_loop_integrators=open_loop_integrators,
            open_loop_unstable_poles=open_loop_unstable_poles,
            accept_dob_margins=accept_dob_margins,
            dob_cutoff_hz=None if no_dob else "auto" if dob_cutoff_hz is None else dob_cutoff_hz,
            ff_cutoff_hz=(None if no_ff else "auto" if ff_cutoff_hz is None else ff_cutoff_hz),
            grid_points=grid_points, use_frf=use_frf, discretization=discretization,
            plant_labels=tuple(labels))
    else:
        design = _iff_design(targets, dict(
            damping=damping, classical=classical, beta=beta,
            phase_margin_deg=60.0 if not phase_margin_deg else phase_margin_deg[0],
            gain_margin_db=gain_margin_db, integral_gain=integral_gain,
            sample_rate_hz=50e3 if sample_rate_hz is None else sample_rate_hz,
            discretization=discretization, loop=loop))
    inputs = {"plant" if i == 0 else f"plant_{i + 1}": p for i, p in enumerate(plant)}
    controller = with_provenance(_with_rc(ctx, design, targets, labels),
                                 make_provenance(sys.argv, inputs))
    text = artefact_json(controller)
    outs.set(art_t, text)
    if json_t is not None:
        outs.set(json_t, text)
    if c_t is not None:
        from ..tuning.export_c import controller_c_header

        outs.set(c_t, controller_c_header(controller))
    if plot_t is not None:
        outs.set(plot_t, _figure(design, plot_t.given))
    outs.commit()
    if show(quiet, json_out):
        _summary(controller, [output or Path("controller.json"), export_c, plot])


def _targets(plant: list[Path], channel: list[str]) -> tuple[list[Any], list[str]]:
    """The plants the files hold (a mechanism's predicted plant; the channel ``--channel``
    names), and their labels."""
    from ..artefacts import load_artefact

    return pick_channels([_plant_of(load_artefact(p), p) for p in plant], channel,
                         [str(p) for p in plant])


def _iff_design(targets: list[Any], options: dict[str, Any]) -> Any:
    from ..errors import InputError
    from ..tuning.iff import tune_iff

    if len(targets) > 1:
        raise InputError(f"IFF designs for one plant, found {len(targets)}", where="${plant}")
    return tune_iff(targets[0], **options)


RC_OPTIONS = ("repetitive_q_cutoff_hz", "repetitive_gain")


def _with_rc(ctx: typer.Context, design: Any, targets: list[Any], labels: list[str]) -> Any:
    """The designed controller, with the plug-in repetitive controller ``--repetitive-hz``
    asks for (:func:`fts_tool.tuning.repetitive.design_repetitive`)."""
    a = ctx.params
    if a["repetitive_hz"] is None:
        return design.artefact
    from ..tuning.repetitive import design_repetitive

    return design_repetitive(
        design.artefact, targets, repetitive_hz=a["repetitive_hz"],
        repetitive_q_cutoff_hz=a["repetitive_q_cutoff_hz"], repetitive_gain=a["repetitive_gain"],
        use_frf=a["use_frf"], plant_labels=tuple(labels)).artefact


IFF_ONLY = ("damping", "classical", "beta", "integral_gain", "gain_margin_db")
PID_ONLY = ("gain_margin", "crossover_hz", "derivative_pole_rad_s", "method", "objective",
            "max_sensitivity", "max_controller_gain", "controller_gain_above_hz", "structure",
            "laguerre_order", "laguerre_pole_hz", "notch_hz", "auto_notch", "notch_width",
            "lowpass_hz", "lowpass_order", "computation_delay_samples", "hold_delay_s",
            "open_loop_integrators", "open_loop_unstable_poles", "accept_dob_margins",
            "dob_cutoff_hz", "no_dob", "ff_cutoff_hz", "no_ff", "grid_points", "use_frf",
            "repetitive_hz", *RC_OPTIONS)


def _unused(strategy: str, no_dob: bool, no_ff: bool, classical: bool, use_frf: bool,
            notches: bool, repetitive_hz: float | None = None) -> dict[str, str]:
    """The options this run would ignore, and why."""
    if strategy == "iff":
        out = {k: "with --strategy iff (a PID option)" for k in PID_ONLY}
        out["gain_margin"] = "with --strategy iff (its tracking loop takes --gain-margin-db)"
        if classical:
            out["beta"] = "with --classical (beta = 0)"
        return out
    out = {k: "with --strategy pid (an IFF option)" for k in IFF_ONLY}
    if no_dob:
        out["dob_cutoff_hz"] = "with --no-dob"
        out["accept_dob_margins"] = ("with --no-dob (it and --strict decide on keeping an "
                                     "explicit DOB)")
    if no_ff:
        out["ff_cutoff_hz"] = "with --no-ff"
    if not use_frf:
        for k in ("open_loop_integrators", "open_loop_unstable_poles"):
            out[k] = "without --use-frf (the model gives its own poles)"
    if not notches:
        out["notch_width"] = "without a notch (--notch-hz or --auto-notch)"
    if repetitive_hz is None:
        out.update({k: "without --repetitive-hz" for k in RC_OPTIONS})
    return out


def _plant_of(loaded: Any, path: Path) -> Any:
    from ..artefacts import Mechanism, Plant
    from ..errors import InputError

    if isinstance(loaded, Mechanism):
        return loaded.predicted_plant  # design before the hardware exists
    if isinstance(loaded, Plant):
        return loaded
    raise InputError(f"expected a plant or mechanism artefact, found {loaded.schema_tag!r}",
                     where=str(path))


def _figure(design: Any, path: str) -> bytes:
    from ..plots import figure_bytes
    from ..tuning.pid import PidDesign

    suffix = Path(path).suffix.lstrip(".").lower() or "png"
    if isinstance(design, PidDesign):
        from ..plots.nyquist import pid_nyquist

        return figure_bytes(pid_nyquist(design), suffix)
    from ..plots.bode import loop_bode

    return figure_bytes(loop_bode(design.omega, design.loop(), design.margins,
                                  title="IFF + structured PI: tracking loop"), suffix)


def _summary(c: Any, written: list[Path | None]) -> None:
    from rich.table import Table

    out = console()
    table = Table(title=f"fts tune ({c.strategy})", show_header=True, header_style="bold")
    for col, justify in (("quantity", "left"), ("value", "right"), ("unit", "left")):
        table.add_column(col, justify=justify)  # type: ignore[arg-type]
    for row in [*_gain_rows(c), *_structure_rows(c), *_iff_rows(c), *_design_rows(c),
                *_predicted_rows(c), *_block_rows(c), *_repetitive_rows(c)]:
        table.add_row(*row)
    if c.dob is not None:
        table.add_row("DOB Q cut-off", fmt_sig(c.dob.cutoff_hz, 4), "Hz")
    if c.feedforward is not None:
        table.add_row("feedforward Q_c cut-off", fmt_sig(c.feedforward.cutoff_hz, 4), "Hz")
    if c.solver is not None:
        its = "" if c.solver.iterations is None else f"{c.solver.iterations} it, "
        table.add_row("LP solver", f"{c.solver.name} {c.solver.status}, {its}"
                      f"{c.solver.solve_time_s * 1e3:.1f} ms", "")
        for st in (c.design.stages if c.design else [])[1:]:
            table.add_row("refinement", f"{st.iterations} iterations, "
                          f"{st.solve_time_s:.2f} s", "")
    out.print(table)
    if c.design is not None:
        out.print(_stages_table(c))
    for note in [*(c.design.notes if c.design else []),
                 *(c.repetitive.notes if c.repetitive else [])]:
        out.print(f"note: {with_flags(note, tune_cmd)}", markup=False)
    for w in c.warnings:
        out.print(f"warning: {with_flags(w, tune_cmd)}", markup=False)
    out.print("wrote " + ", ".join(str(p) for p in written if p is not None))


def _gain_rows(c: Any) -> list[tuple[str, str, str]]:
    if c.pid is None:
        return []
    u_in = c.plant_units.input if c.plant_units else "in"
    u_out = c.plant_units.output if c.plant_units else "out"
    return [("kp (rho1)", fmt(c.pid.kp), f"{u_in}/{u_out}"),
            ("ki (rho2)", fmt(c.pid.ki), f"{u_in}/({u_out}·s)"),
            ("kd (rho3)", fmt(c.pid.kd), f"{u_in}·s/{u_out}"),
            ("derivative pole", fmt(c.pid.derivative_pole_rad_s), "rad/s")]


def _structure_rows(c: Any) -> list[tuple[str, str, str]]:
    s = c.structure
    if s is None or (s.kind == "pid" and not s.filters and c.pid is not None):
        return []
    rows = [("structure", ("-" if s.sign < 0 else "") + s.kind
             + "".join(f" x {f.kind} {f.frequency_hz:.4g} Hz"
                       + (" (auto)" if f.placed == "auto" else "") for f in s.filters), "")]
    # the controller's own gains: the basis parameters times the sign
    rows += [(f"  {name}", fmt(s.sign * v), "")
             for name, v in zip(s.names, s.parameters, strict=True)]
    return rows


def _design_rows(c: Any) -> list[tuple[str, str, str]]:
    d = c.design
    if d is None:
        return []
    where = (f"sampled {d.sample_rate_hz:g} Hz, {d.computation_delay_samples} sample(s) delay"
             if d.loop == "sampled" else "continuous")
    ms = "none" if d.max_sensitivity is None else f"{d.max_sensitivity:.3g}"
    return [("designed for (loop)", where, ""), ("objective; Ms bound", f"{d.objective}; {ms}",
                                                  "")]


def _stages_table(c: Any) -> Any:
    """The LP (the paper's) and the refined design side by side, per plant."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    labels = [lc.plant for lc in c.design.stages[0].loops] if c.design.stages else []
    short = {lb: Path(lb).name for lb in labels}
    if len(set(short.values())) < len(short):  # two plants of one name: the labels as given
        short = {lb: lb for lb in labels}
    several = len(labels) > 1
    rows = [("LP" if st.method == "lp" else "refined", *([short[lc.plant]] if several else []),
             f"{st.integral_gain:.4g}",
             f"{fmt(lc.gain_margin, '.3f')} ({fmt(lc.gain_margin_db, '.2f')})",
             f"{fmt(lc.phase_margin_deg, '.2f')} ({fmt_sig(lc.phase_margin_hz)})",
             fmt_sig(lc.crossover_hz),
             fmt(lc.peak_sensitivity, ".3f"),
             "met" if lc.meets_specs else "; ".join(lc.violations))
            for st in c.design.stages for lc in st.loops]
    title = "design stages (re-checked on the exact loop)"
    table = Table(title=title if several else f"{title}: {escape(labels[0]) if labels else ''}",
                  header_style="bold", box=box.SIMPLE_HEAD, show_edge=False,
                  caption="LP: the paper's LP (Eqs. 10-11); refined: the true specs' optimum; "
                  "PM at the crossover it is taken at, f_c the lowest crossover")
    cols = ("stage", *(["plant"] if several else []), "ki", "GM abs (dB)", "PM deg (Hz)",
            "f_c Hz", "Ms", "specs")
    for k, col in enumerate(cols):
        if col in ("plant", "specs"):  # text may wrap on a narrow terminal
            table.add_column(col, justify="left", overflow="fold",
                             min_width=min(16, max([len(col)] + [len(r[k]) for r in rows])))
        else:  # a number is never cut short
            table.add_column(col, justify="left" if k == 0 else "right", no_wrap=True,
                             min_width=max([len(col)] + [len(r[k]) for r in rows]))
    for r in rows:
        table.add_row(*r)
    return table


def _block_rows(c: Any) -> list[tuple[str, str, str]]:
    if c.discrete is None:
        return []
    import numpy as np

    rows = []
    for name, b in c.discrete.blocks.items():
        poles = np.roots(b.den) if len(b.den) > 1 else np.array([])
        mags = np.abs(poles)
        if np.any(mags > 1 + 1e-9):
            state = f"UNSTABLE (pole at |z| = {np.max(mags):.4g})"
        elif np.any(np.abs(poles - 1) < 1e-6):
            state = "integrator, otherwise stable"
        else:
            state = "stable"
        rows.append((f"block {name}", state, ""))
    return rows


def _iff_rows(c: Any) -> list[tuple[str, str, str]]:
    rows: list[tuple[str, str, str]] = []
    if c.iff is not None:
        i = c.iff
        # classical IFF has no target: its gain is the maximum-damping one
        target = "none (classical)" if i.damping_target is None else f"{i.damping_target:.4f}"
        rows += [("IFF beta", fmt(i.beta), "force/input"),
                 ("IFF gain K_d (K/s gain)", f"{fmt(i.gain)} ({fmt(i.integrator_gain)})",
                  "rad/s"),
                 ("extra real pole p", fmt(i.extra_pole_rad_s), "rad/s"),
                 ("damping loop ζ, first mode (target / achieved)",
                  f"{target} / {i.damping_achieved:.4f}", "")]
        rows += _classical_rows(i)
    if c.tracking is not None:
        rows.append((f"tracking gain ({c.tracking.kind})", fmt(c.tracking.gain), ""))
        g = c.tracking.integral
        if g is not None:
            gm_abs = 10 ** (g.gain_margin_db / 20) if g.gain_margin_db is not None else None
            rows.append(("  plain integral (Eq. 19): gain, GM, bandwidth",
                         f"{g.gain:.4g}, {fmt(gm_abs, '.3f')} ({fmt(g.gain_margin_db, '.1f')} "
                         f"dB), {g.bandwidth_hz:.0f} Hz", ""))
    return rows


def _classical_rows(i: Any) -> list[tuple[str, str, str]]:
    """Classical IFF's optimum, labelled by where it comes from: Eqs. 11-12 neglect the
    structural damping c_f (they are exact without it); the root locus is of the model."""
    cf = i.closed_form
    if cf is None:  # identified model: the root locus only
        return [("classical IFF, root-locus optimum: K_d1 / ζ_max",
                 f"{i.classical.gain:.4g} / {i.classical.damping_max:.4f}", "rad/s / -")]
    return [("classical IFF, Eqs. 11-12 (c_f neglected): K_d1 / ζ_max",
             f"{cf.ciff_gain:.4g} / {cf.ciff_damping_max:.4f}", "rad/s / -"),
            ("classical IFF, root-locus optimum (with c_f): K_d1 / ζ_max",
             f"{cf.ciff_gain_numerical:.4g} / {cf.ciff_damping_numerical:.4f}", "rad/s / -")]


def _predicted_rows(c: Any) -> list[tuple[str, str, str]]:
    p = c.predicted
    if p is None:
        return []
    # each margin beside the crossing it was taken at; the lowest crossover apart (the one
    # the crossover spec constrains)
    rows = [("gain margin (at phase crossover)",
             f"{fmt(p.gain_margin, '.3f')} ({fmt(p.gain_margin_db, '.2f')} dB) at "
             f"{fmt_sig(p.phase_crossover_hz)}", "abs (dB) at Hz"),
            ("phase margin (at its crossover)",
             f"{fmt(p.phase_margin_deg, '.2f')} at {fmt_sig(p.phase_margin_hz)}", "deg at Hz"),
            ("gain crossover (lowest)", fmt_sig(p.crossover_hz), "Hz"),
            ("delay margin", *fmt_duration(p.delay_margin_s or None)),
            ("closed-loop -3 dB bandwidth", fmt_sig(p.bandwidth_hz), "Hz")]
    if p.bandwidth_with_ff_hz:
        rows.append(("  with feedforward", fmt_sig(p.bandwidth_with_ff_hz), "Hz"))
    if p.closed_loop_damping is not None:
        rows.append(("tracking loop, dominant-pole ζ", fmt(p.closed_loop_damping, ".3f"), ""))
    rows.append(("closed loop stable", str(p.closed_loop_stable), ""))
    return rows


def _repetitive_rows(c: Any) -> list[tuple[str, str, str]]:
    """The plug-in repetitive controller: its period, Q, L and the stability condition."""
    rc = c.repetitive
    if rc is None:
        return []
    period = (f"{rc.period_samples:g} samples" if rc.interpolation == "none" else
              f"{rc.period_samples:.6g} samples (fractional: cubic Lagrange)")
    where = max(rc.checks, key=lambda ch: ch.worst)
    return [("repetitive controller: frequency", fmt_sig(rc.frequency_hz), "Hz"),
            ("  period N = fs/F", period, ""),
            (f"  Q cut-off ({rc.q_cutoff_from}) / pass band",
             f"{fmt_sig(rc.q_cutoff_hz, 4)} / {fmt_sig(rc.q_passband_hz, 4)}", "Hz"),
            ("  Q taps; L taps, lead", f"{len(rc.q_taps)}; {len(rc.learning_taps)}, "
             f"{rc.learning_lead_samples}", "samples"),
            ("  learning gain k (L from)", f"{rc.learning_gain:g} ({rc.learning_from})", ""),
            ("  max |Q (1 - k L T)| (limit)", f"{rc.worst_condition:.3f} "
             f"({1 - rc.margin:.3g}) at {fmt_sig(rc.worst_hz, 4)} Hz, {where.data}", ""),
            ("  memory", f"{rc.memory_doubles} doubles ({8 * rc.memory_doubles} bytes)", "")]
