"""Identification of multi-input/multi-output data: every channel of the FRF matrix with
common poles (:mod:`~fts_tool.ident.common_poles`) into a multi-channel plant artefact, or
one named channel of it as a single-channel plant."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..artefacts import (
    Estimator,
    FitReport,
    FrfData,
    ModeEstimate,
    OrderScanRow,
    Plant,
    PlantChannel,
    PlantModel,
    ScreenedLines,
    SignalUnits,
    StructureRow,
    ZpkData,
)
from ..errors import InputError
from ..io import FrfMatrix, FrfTable, MultiSeries, parse_channel
from .common_poles import CommonFit, fit_common_poles
from .matrix import MatrixLines, estimate_frf_matrix, matrix_lines
from .quality import (
    beyond_noise,
    fit_quality,
    noise_floor,
    within_noise,
    within_noise_warning,
)
from .select import MAX_POLES

if TYPE_CHECKING:
    from .identify import IdentifyOptions

__all__ = ["matrix_of", "channel_table", "identify_channels"]


def matrix_of(data: MultiSeries | FrfMatrix, opts: IdentifyOptions) -> MatrixLines:
    """The FRF matrix of the data, on the options' band; a record's DAQ hold taken out
    (``opts.hold``: :func:`~fts_tool.ident.frf.without_hold`).

    Unlike :func:`~fts_tool.ident.frf.without_hold`, every output is divided by the hold.

    Parameters
    ----------
    data : MultiSeries or FrfMatrix
        A multi-input/multi-output record (SI) or a measured FRF matrix.
    opts : IdentifyOptions
        Uses ``fmin``, ``fmax`` (Hz), ``period_samples``, ``skip_periods`` and ``hold``; the
        hold is taken out of a record only when ``hold == "zoh"`` (``"auto"`` must have been
        decided before: here it leaves the estimate as is). A measured matrix is never
        corrected.

    Returns
    -------
    MatrixLines
        ``h[k, o, i]`` on the excited lines of the band (Hz), its noise variance when known,
        and the estimate's description.

    Raises
    ------
    InputError
        From :func:`~fts_tool.ident.matrix.estimate_frf_matrix` or
        :func:`~fts_tool.ident.matrix.matrix_lines`: no excited line, no line in the band, too
        few experiments for the inputs.
    """
    if isinstance(data, FrfMatrix):
        return matrix_lines(data, opts.fmin, opts.fmax)
    m = estimate_frf_matrix(data, fmin=opts.fmin, fmax=opts.fmax,
                            period_samples=opts.period_samples,
                            skip_periods=opts.skip_periods)
    if opts.hold != "zoh":
        return m
    g = np.sinc(m.freq_hz / data.fs) * np.exp(-1j * np.pi * m.freq_hz / data.fs)
    var = None if m.variance is None else m.variance / np.abs(g[:, None, None]) ** 2
    return replace(m, h=m.h / g[:, None, None], variance=var,
                   description=m.description + "; the zero-order hold taken out (half a "
                   f"sample, {0.5e6 / data.fs:.4g} us, and a droop of "
                   f"{100 * (1 - float(np.abs(g).min())):.2g} % at {m.freq_hz[-1]:.5g} Hz)")


def _names(data: MultiSeries | FrfMatrix) -> tuple[tuple[str, ...], tuple[str, ...]]:
    return data.output_names, data.input_names


def channel_table(data: MultiSeries | FrfMatrix, opts: IdentifyOptions
                  ) -> tuple[FrfTable, Estimator]:
    """One channel (``opts.channel``, ``OUT,IN``) of the FRF matrix estimated from every
    input, as a single-channel FRF with its noise (a single-input estimate from one input of
    several excited together would take the others' response for noise).

    Parameters
    ----------
    data : MultiSeries or FrfMatrix
        A multi-input/multi-output record (SI) or a measured FRF matrix.
    opts : IdentifyOptions
        ``channel`` must be set (names or 1-based numbers, ``"y2,u1"``); band, period and hold
        settings as for :func:`matrix_of`.

    Returns
    -------
    table : FrfTable
        The channel's finite lines (Hz), H (SI), its coherence (clipped to [0, 1]) and sigma
        (the square root of the matrix's variance; None when unknown or not all positive),
        with the data's notes and one on the channel.
    estimator : Estimator
        How the matrix was estimated (method, resolution in Hz, averages, description).

    Raises
    ------
    InputError
        ``opts.channel`` is malformed or names an output or input the data do not have, the
        matrix cannot be estimated, or the channel has fewer than 4 finite lines.
    """
    assert opts.channel is not None
    outs, ins = _names(data)
    o, i = parse_channel(opts.channel, outs, ins)
    m = matrix_of(data, opts)
    h = m.h[:, o, i]
    ok = np.isfinite(h)
    if np.count_nonzero(ok) < 4:
        raise InputError(f"channel {outs[o]},{ins[i]} has fewer than 4 measured lines",
                         where="${channel}")
    sigma = None if m.variance is None else np.sqrt(np.maximum(m.variance[ok, o, i], 0))
    if sigma is not None and not np.all(sigma > 0):
        sigma = None
    coh = None if m.coherence is None else np.clip(m.coherence[ok, o, i], 0, 1)
    note = (f"channel {outs[o]} <- {ins[i]} of the {len(outs)}x{len(ins)} FRF matrix "
            f"estimated from every input: {m.description}")
    est = Estimator(method=m.method, resolution_hz=m.resolution_hz or float(
        np.median(np.diff(m.freq_hz))), averages=max(m.averages, 1), description=m.description)
    return FrfTable(m.freq_hz[ok], h[ok], coh, data.input_unit, data.output_unit, sigma,
                    (*data.notes, note)), est


def _zpk(fit: object, delay: float, hold: float) -> PlantModel:
    """The channel's model: the plant's own delay and the hold's half sample on top (the
    fit was of the plant alone, the hold taken out of the estimate)."""
    z, p = fit.zeros, fit.poles  # type: ignore[attr-defined]
    return PlantModel(structure="rational", zpk=ZpkData(
        zeros_re=z.real.tolist(), zeros_im=z.imag.tolist(), poles_re=p.real.tolist(),
        poles_im=p.imag.tolist(), gain=fit.k),  # type: ignore[attr-defined]
        delay_s=delay + hold, hold_delay_s=hold)


def _modes(poles: NDArray[np.complex128]) -> list[ModeEstimate]:
    up = poles[poles.imag > 0]
    return [ModeEstimate(f_hz=float(abs(p) / (2 * np.pi)), zeta=float(-p.real / abs(p)))
            for p in sorted(up, key=abs)]


def _floor(m: MatrixLines, pairs: list[tuple[int, int]]) -> float:
    """What the odd lines' own noise gives as a held-out score, RMS over channels like the
    score (the noise as measured, else estimated from the lines)."""
    per = []
    for o, i in pairs:
        h = m.h[1::2, o, i]
        sig = None if m.variance is None else np.sqrt(m.variance[1::2, o, i])
        per.append(noise_floor(h, sig))
    return float(np.sqrt(np.mean(np.square(per))))


def _verdict(held: float, limit: float, m: MatrixLines, pairs: list[tuple[int, int]],
             odd_lines: bool) -> tuple[float | None, list[str], list[str]]:
    """The noise floor of the held-out lines (the odd ones; None for a validation record),
    the flags and the warning of :func:`_flags`."""
    floor = _floor(m, pairs) if odd_lines else None
    return (floor, *_flags(held, limit, floor))


def _flags(held: float, limit: float, floor: float | None) -> tuple[list[str], list[str]]:
    """The flags, and the warning of a score the data's noise accounts for."""
    if held <= limit:
        return [], []
    excess = beyond_noise(held, floor)
    if within_noise(held, limit, floor):
        assert floor is not None
        return [], [within_noise_warning(held, limit, floor, " (RMS over channels)")]
    noise = "" if floor is None else (f" (the data's noise accounts for {100 * floor:.3g} %, "
                                      f"the model is off by {100 * excess:.3g} % beyond it)")
    return [f"the held-out NRMSE {100 * held:.3g} % (RMS over channels) exceeds the limit "
            f"{100 * limit:.3g} % (${{max_validation_error}}){noise}: the model is not "
            "validated by these data; try a band with only excited lines (${fmin}/${fmax}), a "
            "higher order (${max_order}), or a validation record (${validate})"], []


def _channel(m: MatrixLines, j: int, o: int, i: int, fit: CommonFit, names: tuple, units,
             hold: float, val_what: str) -> PlantChannel:
    f = m.freq_hz
    h = m.h[:, o, i] * np.exp(-2j * np.pi * f * hold)  # the record's response, hold's delay in
    rf = fit.fits[j]
    model = _zpk(rf, fit.delay, hold)
    q = fit_quality(h, rf.response(f) * np.exp(-2j * np.pi * f * hold))
    rep = FitReport(nrmse=q.nrmse, fmin_hz=float(f[0]), fmax_hz=float(f[-1]),
                    max_mag_error_db=q.max_mag_error_db,
                    max_phase_error_deg=q.max_phase_error_deg, lines_used=int(f.size),
                    validation_nrmse=fit.holdout_channels[j], validation=val_what,
                    modes=_modes(rf.poles), method="vector fitting, common poles",
                    weighting="noise")
    return PlantChannel(output=names[0][o], input=names[1][i], units=units, model=model,
                        frf=FrfData(freq_hz=f.tolist(), re=h.real.tolist(),
                                    im=h.imag.tolist()), fit=rep)


def identify_channels(data: MultiSeries | FrfMatrix, opts: IdentifyOptions,
                      validation: MultiSeries | FrfMatrix | None = None) -> Plant:
    """Every channel of a multi-input/multi-output record with common poles, as a plant
    artefact with ``channels`` (one per output and input pair).

    Parameters
    ----------
    data : MultiSeries or FrfMatrix
    opts : IdentifyOptions
        Band, period, order and delay settings (the structure is rational).
    validation : MultiSeries or FrfMatrix, optional
        A validation record of the same channels.

    Returns
    -------
    Plant

    Raises
    ------
    InputError
        A structure other than rational asked for, too few lines, or no fit.
    """
    if opts.model == "fts3":
        raise InputError("Eq. 8 (fts3) describes one channel: a multi-channel record is fitted "
                         "with common poles (rational), or give one channel (${channel})",
                         where="${model}")
    progress = opts.progress
    if progress is not None:
        progress("FRF estimate", 0, 1)
    m = matrix_of(data, opts)
    outs, ins = _names(data)
    pairs = [(o, i) for o in range(m.h.shape[1]) for i in range(m.h.shape[2])
             if np.all(np.isfinite(m.h[:, o, i]))]
    if not pairs:
        raise InputError("no channel of the FRF matrix is measured on every line",
                         where="${data}")
    H = np.column_stack([m.h[:, o, i] for o, i in pairs])
    val = None
    if validation is not None:
        mv = matrix_of(validation, opts)
        common, ia, ib = np.intersect1d(m.freq_hz, mv.freq_hz, return_indices=True)
        val = (common, np.column_stack([mv.h[ib, o, i] for o, i in pairs]))
    if progress is not None:
        progress("FRF estimate", 1, 1)
    fit = fit_common_poles(m.freq_hz, H, None, n_poles=opts.n_poles,
                           estimate_delay=opts.estimate_delay,
                           max_poles=opts.max_order or MAX_POLES, validation=val,
                           progress=progress)
    hold = 0.5 / data.fs if isinstance(data, MultiSeries) and opts.hold == "zoh" else 0.0
    units = SignalUnits(input=data.input_unit, output=data.output_unit)
    val_what = ("the validation data" if validation is not None else
                "the odd lines, the same structure fitted on the even ones")
    channels = [_channel(m, j, o, i, fit, (outs, ins), units, hold, val_what)
                for j, (o, i) in enumerate(pairs)]
    nrmse = float(np.sqrt(np.mean([c.fit.nrmse ** 2 for c in channels if c.fit is not None])))
    scan = [OrderScanRow(poles=int(r["poles"]), zeros=int(r["zeros"]),
                         fit_nrmse=float(r["fit_nrmse"]),
                         validation_nrmse=float(r["validation_nrmse"]),
                         delay_s=float(r["delay_s"])) for r in fit.scan]
    n_p = fit.poles.size
    floor, flags, held_warn = _verdict(fit.holdout, opts.max_validation_error, m, pairs,
                                       validation is None)
    est = Estimator(method=m.method, resolution_hz=m.resolution_hz or float(
        np.median(np.diff(m.freq_hz))), averages=max(m.averages, 1), description=m.description)
    report = FitReport(
        nrmse=nrmse, fmin_hz=float(m.freq_hz[0]), fmax_hz=float(m.freq_hz[-1]),
        sample_rate_hz=float(data.fs) if isinstance(data, MultiSeries) else None,
        method=f"{m.method} FRF matrix; vector fitting of {len(pairs)} channels with "
               f"{n_p} common poles", lines_used=int(m.freq_hz.size),
        validation_nrmse=fit.holdout, validation=val_what + ", RMS over channels",
        screened=[ScreenedLines(reason=why, count=int(x.size),
                                freq_hz=[float(v) for v in x[:100]])
                  for why, x in m.screened if x.size],
        order_scan=scan, modes=_modes(fit.poles), notes=list(data.notes) + fit.notes,
        warnings=fit.warnings + held_warn, weighting="noise", estimator=est,
        structure_scan=[StructureRow(structure="rational", weighting="noise", poles=n_p,
                                     zeros=n_p - 1, delay_s=fit.delay,
                                     parameters=n_p * (1 + len(pairs)) + int(fit.delay > 0),
                                     validation_nrmse=fit.holdout, chosen=True)],
        max_validation_error=opts.max_validation_error, flags=flags,
        validation_noise_nrmse=floor)
    return Plant(units=units, fit=report, channels=channels)
