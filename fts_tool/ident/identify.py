"""``identify``: plant model from sweep data or a measured FRF (the function behind
``fts identify``).

The steps: the lines (estimated from a time series by :mod:`~fts_tool.ident.frf`, or the
measured FRF with its isolated outliers screened out by :mod:`~fts_tool.ident.screen`), the
noise sigma per line (:mod:`~fts_tool.ident.quality`), the fit (:mod:`~fts_tool.ident.fts3`
or a rational model chosen by :mod:`~fts_tool.ident.select`), validated on held-out lines or
a second data set, the covariance (:mod:`~fts_tool.ident.uncertainty`), a nonlinearity check
against the time record (:mod:`~fts_tool.ident.measure`), the force channel of an IFF plant,
and the artefact, whose quality figures are recomputed from its own stored model.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from .._args import checked_fields, expect_instance
from ..artefacts import (
    Estimator,
    FitReport,
    FrfData,
    Fts3Params,
    ModeEstimate,
    OrderScanRow,
    Plant,
    PlantModel,
    ScreenedLines,
    SignalUnits,
    StructureRow,
    ZpkData,
)
from ..errors import InputError, InputTypeError, render_names
from ..io import FrfMatrix, FrfTable, MultiSeries, TimeSeries
from ..io.readers import MAX_VALUE
from ..notices import records_warnings
from ..progress import Progress
from ..systems import model_tf
from .auto import (
    STRUCTURES,
    WEIGHTINGS,
    Candidate,
    choose,
    fts3_candidate,
    rational_candidate,
    weights,
)
from .force import fit_force_numerator
from .frf import FrfEstimate, estimate_frf, without_hold
from .fts3 import Fts3Fit
from .measure import DISTORTION_EXCESS_DB, DISTORTION_LEVEL_DB, nonlinear_distortion_db
from .multichannel import channel_table, identify_channels
from .quality import (
    beyond_noise,
    fit_quality,
    line_sigma,
    line_weights,
    noise_floor,
    score_nrmse,
    within_noise,
    within_noise_warning,
)
from .rational import RationalFit
from .screen import isolated_outliers
from .select import MAX_POLES, ORDER_TOLERANCE, FitLines, RationalOptions, probe_holdout
from .uncertainty import rational_uncertainty

__all__ = ["IdentifyOptions", "IdentifyResult", "identify", "MODELS", "GAIN_PLAUSIBLE",
           "MAX_VALIDATION_ERROR"]

MODELS = STRUCTURES
MAX_VALIDATION_ERROR = 0.15  # held-out NRMSE above which the model is flagged (exit 1)
# |gain| above which a volts-to-metres plant is implausible (1 cm/V: piezo stages give um/V)
GAIN_PLAUSIBLE = {("V", "m"): 1e-2}


@dataclass(frozen=True)
class IdentifyOptions:
    """Model structure, band, periodic-data and order settings of :func:`identify`.

    Attributes
    ----------
    model : {"auto", "fts3", "rational"}
        ``auto`` (default): the structure chosen by held-out validation among Eq. 8 and
        rational models; ``fts3``: the FTS paper's Eq. 8; ``rational``: poles and zeros.
    weighting : {"auto", "noise", "none", "coherence", "variance"}
        Weights of the fit (``auto``: chosen by validation; ``noise``: by the measured FRF's
        standard deviation per line).
    hold : {"auto", "zoh", "none"}
        How a time series' input reached the plant: ``zoh`` (held for a sample by a DAQ's DAC;
        the hold's droop sinc(f/fs) is taken out of the estimate and its half sample is
        ``model.hold_delay_s``), ``none`` (the input was measured as it acted: a force or
        torque sensor, a measured current) or ``auto`` (default: ``zoh`` for an input in
        volts, what a DAQ puts out, or of no named unit; ``none`` for any other unit; a note
        says which).
    max_validation_error : float
        The held-out NRMSE (fraction, 0.15 = 15 %) above which the model is flagged as not
        validated (``fit.flags``).
    n_poles, n_zeros : int or None
        Rational model: the numbers of poles and zeros (None: chosen by the order scan).
    order_auto : bool
        Choose the rational order by validation (also when ``n_poles`` is None).
    estimate_delay : bool
        Fit a pure delay (False: the delay is held at 0).
    fmin, fmax : float or None
        The band fitted, Hz (default: the data's).
    period_samples : int or None
        The period of a periodic excitation, samples (default: detected).
    skip_periods : int or None
        Leading transient periods to drop (default: a transient first period is found and
        dropped).
    max_order : int or None
        Bound of the automatic order scan, poles (default the package maximum).
    progress : callable or None
        ``progress(stage, done, total)``, called as the work advances (the CLI's bar).
    channel : str or None
        ``OUT,IN`` (names or 1-based numbers): one channel of multi-input data (its FRF matrix
        estimated from every input) taken as a single-channel plant.
    names : mapping of str to str or None
        Parameter names -> the names the caller uses for them in the texts the artefact stores
        (the CLI gives its flags; default the Python names).
    """

    model: str = "auto"
    weighting: str = "auto"
    hold: str = "auto"
    max_validation_error: float = MAX_VALIDATION_ERROR
    n_poles: int | None = None
    n_zeros: int | None = None
    order_auto: bool = False
    estimate_delay: bool = True
    fmin: float | None = None
    fmax: float | None = None
    period_samples: int | None = None
    skip_periods: int | None = None
    max_order: int | None = None
    progress: Progress | None = field(default=None, compare=False)
    channel: str | None = None
    names: Mapping[str, str] | None = field(default=None, compare=False)


@dataclass(frozen=True)
class IdentifyResult:
    """The plant artefact, the FRF estimate it was fitted to and the fit itself (both None for a
    multi-channel plant, whose channels carry their own).

    Attributes
    ----------
    artefact : Plant
        The ``fts.plant`` record (without provenance).
    estimate : FrfEstimate or None
        The FRF the model was fitted to (Hz, SI units).
    fit : Fts3Fit or RationalFit or None
        The fitted model with its diagnostics.
    """

    artefact: Plant
    estimate: FrfEstimate | None
    fit: Fts3Fit | RationalFit | None


@dataclass(frozen=True)
class _Lines:
    est: FrfEstimate
    h: NDArray[np.complex128]
    coherence: NDArray[np.float64] | None
    sigma: NDArray[np.float64] | None
    screened: list[tuple[str, NDArray[np.float64]]]
    force: tuple[NDArray[np.complex128], NDArray[np.float64] | None,
                 NDArray[np.float64] | None] | None
    sigma_source: str | None = None  # "variance" or "coherence": where sigma comes from

    def fit_lines(self, sigma: NDArray[np.float64] | None = None, plain: bool = False
                  ) -> FitLines:
        """The lines with a fit's weights (plain, or from ``sigma``: estimated when None) and
        their own noise for scoring."""
        return FitLines(self.est.freq_hz, self.h, weights(self.h, sigma, plain),
                        self.measured_sigma)

    @property
    def measured_sigma(self) -> NDArray[np.float64] | None:
        """The lines' noise where the data measure it (periods, a sweep's differences, a
        sigma column), else None: the score then estimates it from the lines (a coherence
        that dips at a leaky resonance is bias, not noise)."""
        return self.sigma if self.sigma_source == "variance" else None


def _column(a: NDArray | None, j: int) -> NDArray | None:
    return None if a is None else a[:, j]


def _source(est: FrfEstimate) -> str | None:
    """Where an estimate's noise comes from: the coherence of Welch averaging, or a noise
    variance (the spread between periods, the sweep's differences)."""
    if est.variance is None:
        return "coherence" if est.coherence is not None else None
    return "coherence" if est.method == "h1-welch" else "variance"


def _series_lines(data: TimeSeries, opts: IdentifyOptions) -> _Lines:
    if not np.any(data.u != 0):
        raise InputError("the input is all zeros", where="${data}")
    y = data.y if data.force is None else np.column_stack([data.y, data.force])
    nyquist = data.fs / 2
    for name, f in (("fmin", opts.fmin), ("fmax", opts.fmax)):
        if f is not None and f > nyquist:
            raise InputError(f"expected a band edge up to the record's Nyquist frequency "
                             f"{nyquist:g} Hz, found {f:g} Hz", where="${" + name + "}")
    est = estimate_frf(data.u, y, data.fs, fmin=opts.fmin, fmax=opts.fmax,
                       period_samples=opts.period_samples, skip_periods=opts.skip_periods)
    if opts.hold == "zoh":
        est = without_hold(est, data.fs)
    screened = list(est.screened or [])
    src = _source(est)
    if data.force is None:
        sig = line_sigma(est.h, est.coherence, est.variance, est.n_averages)
        return _Lines(est, est.h, est.coherence, sig, screened, None, src)
    h, coh, var = est.h[:, 0], _column(est.coherence, 0), _column(est.variance, 0)
    return _Lines(est, h, coh, line_sigma(h, coh, var, est.n_averages), screened,
                  (est.h[:, 1], _column(est.coherence, 1), _column(est.variance, 1)), src)


def _table_lines(data: FrfTable, opts: IdentifyOptions) -> _Lines:
    keep = np.ones(data.freq_hz.size, bool)
    if opts.fmin is not None:
        keep &= data.freq_hz >= opts.fmin
    if opts.fmax is not None:
        keep &= data.freq_hz <= opts.fmax
    if not np.any(keep):
        raise InputError(f"no line of the FRF lies in the band {opts.fmin}-{opts.fmax} Hz "
                         f"(data: {data.freq_hz[0]:g}-{data.freq_hz[-1]:g} Hz)",
                         where="${fmin}/${fmax}")
    f, h = data.freq_hz[keep], data.h[keep]
    if not np.all(np.isfinite(h)):
        raise InputError("the FRF is not finite", where="${data}")
    bad = isolated_outliers(f, h)
    screened = [("isolated outlier (robust smoothness test on the FRF)", f[bad])] \
        if np.any(bad) else []
    good = ~bad
    coh = data.coherence[keep][good] if data.coherence is not None else None
    sig_col = data.sigma[keep][good] if data.sigma is not None else None
    est = FrfEstimate(f[good], h[good], coh, None, "measured-frf", 1,
                      resolution_hz=float(np.median(np.diff(f))) if f.size > 1 else None,
                      description=f"measured FRF: {int(np.count_nonzero(good))} lines read"
                      + (", with coherence" if coh is not None else "")
                      + (", with sigma" if sig_col is not None else ""))
    src = "variance" if sig_col is not None else ("coherence" if coh is not None else None)
    return _Lines(est, est.h, coh, line_sigma(est.h, coh, None, 1, sig_col), screened, None,
                  src)


def _lines(data: TimeSeries | FrfTable, opts: IdentifyOptions) -> _Lines:
    ln = _series_lines(data, opts) if isinstance(data, TimeSeries) else _table_lines(data, opts)
    h = ln.h
    if not np.all(np.isfinite(h)) or np.all(h == 0):
        raise InputError("the FRF estimate is zero or not finite: no output response",
                         where="${data}")
    big = float(np.max(np.abs(h)))
    if not 1 / MAX_VALUE <= big <= MAX_VALUE:
        # the output per input, each in range, can still be out of it (1e100 V in, 1e-100 m
        # out): the fit's squares would leave the floating-point range
        raise InputError(f"expected an FRF of magnitude {1 / MAX_VALUE:g} to {MAX_VALUE:g} "
                         f"{data.output_unit}/{data.input_unit}, found {big:.3g}",
                         where="${data}", hint="check the units of the input and output")
    # a line whose output is at rounding level (200 dB below the largest) carries no
    # response to fit (e.g. input content that only the measurement saw); a log-error fit
    # cannot take it, and a validation set of such lines has no norm
    dead = np.abs(h) <= 1e-10 * np.max(np.abs(h))
    return _without(ln, dead, "no output response (|H| 200 dB or more below the largest)") \
        if np.any(dead) else ln


def _without(ln: _Lines, drop: NDArray[np.bool_], reason: str) -> _Lines:
    keep = ~drop

    def cut(a: NDArray | None) -> NDArray | None:
        return None if a is None else a[keep]

    est = ln.est
    new_est = replace(est, freq_hz=est.freq_hz[keep], h=est.h[keep],
                      coherence=cut(est.coherence), variance=cut(est.variance))
    force = None if ln.force is None else (ln.force[0][keep], cut(ln.force[1]),
                                           cut(ln.force[2]))
    return _Lines(new_est, ln.h[keep], cut(ln.coherence), cut(ln.sigma),
                  [*ln.screened, (reason, est.freq_hz[drop])], force, ln.sigma_source)


def _fts3_warnings(fit: Fts3Fit, ln: _Lines, data: TimeSeries | FrfTable) -> list[str]:
    f, coh = ln.est.freq_hz, ln.coherence
    out = list(fit.warnings)
    i0 = int(np.argmin(np.abs(f - fit.f0_hz)))
    if coh is not None and coh[max(i0 - 2, 0):i0 + 3].min() < 0.9:
        out.append(f"low coherence ({coh[max(i0 - 2, 0):i0 + 3].min():.2f}) at the "
                   f"resonance {fit.f0_hz:.1f} Hz: zeta is poorly determined")
    if fit.zeta <= 1.01e-5 or fit.zeta >= 1.99:
        out.append(f"zeta {fit.zeta:.3g} is at its bound: Eq. 8's single resonance does not "
                   "describe these data")
    if isinstance(data, TimeSeries) and ln.est.method == "h1-welch":
        df = f[1] - f[0]
        half_power = 2 * fit.zeta * fit.f0_hz
        if df > half_power / 2:
            out.append(f"frequency resolution {df:.3g} Hz is coarse against the resonance's "
                       f"half-power width {half_power:.3g} Hz: record longer or use periodic "
                       "excitation")
    return out


def _zpk_model(fit: RationalFit) -> PlantModel:
    z, p = fit.zeros, fit.poles
    zpk = ZpkData(zeros_re=z.real.tolist(), zeros_im=z.imag.tolist(), poles_re=p.real.tolist(),
                  poles_im=p.imag.tolist(), gain=fit.k)
    return PlantModel(structure="rational", zpk=zpk, delay_s=fit.delay_s)


def _fts3_model(fit: Fts3Fit) -> PlantModel:
    params = Fts3Params(gain=fit.gain, f0_hz=fit.f0_hz, zeta=fit.zeta, tau_s=fit.tau_s)
    return PlantModel(structure="fts3", params=params, delay_s=fit.delay_s)


MAX_ORDER = MAX_POLES


HOLDS = ("auto", "zoh", "none")
DAQ_UNITS = ("V",)  # an input in these units is taken as a DAQ's held output


def resolved_hold(data: object, opts: IdentifyOptions) -> tuple[IdentifyOptions, list[str]]:
    """``opts`` with ``hold="auto"`` decided for ``data`` (see :class:`IdentifyOptions`),
    and the note that says how.

    Parameters
    ----------
    data : TimeSeries, FrfTable, MultiSeries or FrfMatrix
        The record; only a time series has a hold to take out.
    opts : IdentifyOptions
        The options; ``hold`` other than ``auto`` is kept as given.

    Returns
    -------
    tuple of IdentifyOptions and list of str
        The options with ``hold`` ``zoh`` or ``none``, and a note for ``auto`` on a time
        series (none otherwise).
    """
    if opts.hold != "auto":
        return opts, []
    if not isinstance(data, TimeSeries | MultiSeries):
        return replace(opts, hold="none"), []  # an FRF has no hold to take out
    unit = data.input_unit
    if unit in DAQ_UNITS:
        return replace(opts, hold="zoh"), [
            f"the input (in {unit}) taken as a DAQ's output, held for a sample: the hold's "
            "droop taken out of the estimate, its half sample kept as the model's delay "
            "(${hold} none if the input was measured as it acted)"]
    return replace(opts, hold="none"), [
        f"the input (in {unit}) taken as measured as it acted on the plant: no DAQ hold "
        "taken out (${hold} zoh if a DAQ held it for a sample)"]


def clipping_warning(y: NDArray[np.float64], unit: str) -> list[str]:
    """A flag when a record's output sits at its largest or smallest value in many
    samples: clipped by a sensor's or a DAQ's range (a plant's response reaches an extreme
    once per peak; a clipped one stays there). The fit then describes the distorted record
    (an invented pole pair beside a clipped mode, 13.9 % off the truth, had passed unnoticed).

    Parameters
    ----------
    y : ndarray
        The output record.
    unit : str
        Its unit, for the message.

    Returns
    -------
    list of str
        One message (a flag of the fit), or none: at least 20 samples and 0.2 % of the
        record at the extremes.
    """
    y = np.asarray(y, float)
    if y.size < 100:
        return []
    top, bottom = float(np.max(y)), float(np.min(y))
    at = int(np.count_nonzero(y == top)) + int(np.count_nonzero(y == bottom))
    if at < max(20, 0.002 * y.size) or top == bottom:
        return []
    return [f"the output sits at its extremes ({bottom:.4g} or {top:.4g} {unit}) in {at} "
            f"samples ({100 * at / y.size:.2g} % of the record): clipped by a sensor's or "
            "the DAQ's range? A clipped record is not linear: the model describes the "
            "distortion too; measure at a lower level or with a wider range"]


def _validate(opts: IdentifyOptions) -> None:
    def fin(x: float | None) -> bool:
        return x is None or (isinstance(x, int | float) and math.isfinite(x) and x >= 0)

    checks = [
        (opts.model in MODELS, "model",
         f"unknown model {opts.model!r}; expected one of: {', '.join(MODELS)}"),
        (opts.hold in HOLDS, "hold",
         f"unknown hold {opts.hold!r}; expected one of: {', '.join(HOLDS)}"),
        (opts.weighting in WEIGHTINGS, "weighting",
         f"unknown weighting {opts.weighting!r}; expected one of: {', '.join(WEIGHTINGS)}"),
        (isinstance(opts.max_validation_error, int | float)
         and 0 < opts.max_validation_error < math.inf, "max_validation_error",
         f"expected a positive, finite held-out error limit, found "
         f"{opts.max_validation_error}"),
        (fin(opts.fmin), "fmin", f"expected a non-negative, finite band start, found "
         f"{opts.fmin} Hz"),
        (fin(opts.fmax) and (opts.fmax is None or opts.fmax > 0), "fmax",
         f"expected a positive, finite band end, found {opts.fmax} Hz"),
        (opts.fmin is None or opts.fmax is None or opts.fmin < opts.fmax, "fmin",
         f"expected the band start below its end, found {opts.fmin} and {opts.fmax} Hz"),
        (opts.period_samples is None or 2 <= opts.period_samples <= 10**9, "period_samples",
         f"expected a period of 2 to 1e9 samples, found {opts.period_samples}"),
        (opts.skip_periods is None or 0 <= opts.skip_periods <= 10**6, "skip_periods",
         f"expected 0 or more periods to skip, found {opts.skip_periods}"),
        (opts.n_poles is None or 1 <= opts.n_poles <= MAX_POLES, "n_poles",
         f"expected 1 to {MAX_POLES} poles, found {opts.n_poles}"),
        (opts.n_zeros is None or 0 <= opts.n_zeros <= MAX_POLES, "n_zeros",
         f"expected 0 to {MAX_POLES} zeros, found {opts.n_zeros}"),
        (opts.max_order is None or 2 <= opts.max_order <= MAX_POLES, "max_order",
         f"expected a maximum order of 2 to {MAX_POLES} poles, found {opts.max_order}"),
    ]
    for ok, name, message in checks:
        if not ok:
            raise InputError(message, where="${" + name + "}")


def _plausibility(data: TimeSeries | FrfTable, ln: _Lines) -> list[str]:
    limit = GAIN_PLAUSIBLE.get((data.input_unit, data.output_unit))
    if limit is None:
        return []
    low = np.abs(ln.h[:max(3, ln.h.size // 20)])
    g = float(np.median(low))
    if g <= limit:
        return []
    return [f"the plant's low-frequency gain is {g:.3g} {data.output_unit}/{data.input_unit}, "
            f"implausible for a piezo stage (above {limit:g}): is the output in um? give "
            "the output unit (${output_unit})"]


def _nonlinearity(data: TimeSeries | FrfTable, model: PlantModel, ln: _Lines,
                  opts: IdentifyOptions) -> list[str]:
    if not isinstance(data, TimeSeries) or data.force is not None:
        return []
    f = ln.est.freq_hz
    period = ln.est.period_samples
    if period is None and ln.est.method != "h1-welch" and not ln.est.method.startswith("sweep"):
        return []
    found = nonlinear_distortion_db(data.u, data.y, data.fs, model_tf(model), float(f[0]),
                                    float(f[-1]), period=period,
                                    skip_periods=ln.est.skipped_periods,
                                    sweep=ln.est.method.startswith("sweep"),
                                    hold_s=model.hold_delay_s)
    if found is None:
        return []
    excess, level = found
    if excess <= DISTORTION_EXCESS_DB or level <= DISTORTION_LEVEL_DB:
        return []
    where = ("at the in-band lines the excitation leaves out" if period is not None
             else "at the sweep's harmonics" if ln.est.method.startswith("sweep")
             else "above the excited band, where its harmonics fall")
    return [f"the output holds distortion {where}, {excess:.0f} dB above the noise and "
            f"{level:.0f} dB below the response: the plant responds nonlinearly (e.g. piezo "
            "hysteresis); the model is the best linear approximation, whose gain is lower "
            "than the small-signal gain"]


def _screened(ln: _Lines) -> list[ScreenedLines]:
    return [ScreenedLines(reason=why, count=int(lines.size),
                          freq_hz=[float(x) for x in lines[:100]])
            for why, lines in ln.screened if lines.size]


def _weightings(ln: _Lines, asked: str) -> list[tuple[str, NDArray[np.float64] | None]]:
    """The weightings to try: (name, the lines' sigma or None: estimated from the lines)."""
    if asked == "none":
        return [("none", None)]
    if asked == "auto":
        return [("noise", ln.measured_sigma), ("none", None)]
    if asked == "noise":
        return [("noise", ln.measured_sigma)]
    if asked == "coherence":
        if ln.coherence is None:
            raise InputError("the data carry no coherence to weight by (expected a measured "
                             "FRF with a coherence column, or a noise-excited record)",
                             where="${weighting}", hint="weight by noise or none")
        return [("coherence", line_sigma(ln.h, ln.coherence, None, ln.est.n_averages))]
    if ln.sigma_source != "variance":
        raise InputError("the data carry no noise variance to weight by (expected several "
                         "periods of a periodic excitation, a single sweep, or a measured FRF "
                         "with a sigma column)", where="${weighting}",
                         hint="weight by noise (estimated from the lines) or none")
    return [("variance", ln.sigma)]


def _candidates(ln: _Lines, val: _Lines | None, opts: IdentifyOptions,
                explicit_fts3: bool) -> tuple[list[Candidate], list[str]]:
    """Every structure the options allow, with every weighting they allow."""
    out: list[Candidate] = []
    notes: list[str] = []
    ropts = RationalOptions(n_poles=opts.n_poles, n_zeros=opts.n_zeros,
                            order_auto=opts.order_auto or opts.n_poles is None,
                            estimate_delay=opts.estimate_delay, max_poles=opts.max_order,
                            progress=opts.progress)
    weightings = _weightings(ln, opts.weighting)
    for name, sigma in weightings:
        d = ln.fit_lines(sigma, plain=name == "none")
        vd = val.fit_lines(val.measured_sigma) if val is not None else None
        if opts.model in ("auto", "rational"):
            prog = opts.progress
            if prog is not None and len(weightings) > 1:  # a stage per weighting
                def prog(stage: str, done: int, total: int, _n: str = name,
                         _p: Progress = opts.progress) -> None:  # type: ignore[assignment]
                    _p(f"{stage} ({_n} weighting)", done, total)
            best = min((c for c in out if isinstance(c.fit, RationalFit)),
                       key=lambda c: c.holdout, default=None)
            if best is not None:
                # another weighting first at the structure already chosen: it gets a scan
                # of its own only when it does better there
                held = probe_holdout(d, best.fit, vd)  # type: ignore[arg-type]
                if not held < (1 - ORDER_TOLERANCE) * best.holdout:
                    notes.append(f"{name} weighting at the chosen structure: held-out "
                                 f"{100 * held:.3g} % against {100 * best.holdout:.3g} % "
                                 "(no better: not scanned)")
                    continue
            out.append(rational_candidate(d, name, vd, replace(ropts, progress=prog)))
        if opts.model in ("auto", "fts3"):
            beat = min((c.holdout for c in out), default=None) if not explicit_fts3 else None
            try:
                if d.f.size < 16 and vd is None:
                    raise InputError(f"{d.f.size} lines are too few to hold out half of "
                                     "them", where="${data}")
                out.append(fts3_candidate(d, name, vd, opts.estimate_delay, beat))
            except InputError as err:
                if explicit_fts3:
                    raise
                notes.append(f"fts3 (Eq. 8) not fitted with {name} weighting: {err.message}")
    return out, notes


def _model_of(c: Candidate, ln: _Lines) -> tuple[PlantModel, dict[str, float], list[str],
                                                  list[str]]:
    """The chosen candidate's model, parameter std, warnings and notes."""
    if isinstance(c.fit, RationalFit):
        model = _zpk_model(c.fit)
        sig = line_sigma(ln.h, ln.coherence, None, ln.est.n_averages) \
            if c.weighting == "coherence" else ln.measured_sigma
        d = ln.fit_lines(sig, plain=c.weighting == "none")
        unc = rational_uncertainty(d.f, d.h, d.w, model_tf(model).response_hz(d.f),
                                   c.fit.zeros, c.fit.poles)
        if unc is not None:
            c.fit.modes, c.fit.mag_std_db = unc.modes, unc.mag_std_db
        return model, {}, list(c.fit.warnings), list(c.fit.notes)
    std = {k: float(v) for k, v in c.fit.std.items() if np.isfinite(v)}
    return _fts3_model(c.fit), std, [], list(c.notes)


def _why(chosen: Candidate, cands: list[Candidate]) -> str:
    others = "; ".join(f"{c.label}, {c.weighting} weighting: {100 * c.holdout:.3g} %"
                       for c in cands if c is not chosen)
    return (f"model chosen by held-out NRMSE (the larger of the plain and the noise-weighted "
            f"figure): {chosen.label}, {chosen.weighting} "
            f"weighting: {100 * chosen.holdout:.3g} %, {chosen.params} parameters"
            + (f" (also tried: {others})" if others else ""))


def _noise_floor(val: _Lines | None, ln: _Lines) -> float:
    """The held-out score a perfect model would have (:func:`~.quality.noise_floor`) on the
    validation record, or on the odd lines."""
    if val is not None:
        return noise_floor(val.h, val.measured_sigma)
    s = None if ln.measured_sigma is None else ln.measured_sigma[1::2]
    return noise_floor(ln.h[1::2], s)


def _beyond_noise(held: float | None, floor: float | None, ln: _Lines) -> list[str]:
    """A held-out error well above what the data's measured noise accounts for: the model
    misses part of the response, or the plant is nonlinear (distortion at the excited lines
    of a periodic record is as repeatable as the response itself)."""
    if held is None or floor is None or ln.measured_sigma is None:
        return []
    if not (held > 3 * floor and held > 0.02):
        return []
    return [f"the held-out error ({100 * held:.3g} %) is {held / floor:.0f}x what the data's "
            f"noise accounts for ({100 * floor:.2g} %): the model misses part of the "
            "response (another mode, a delay: raise ${max_order}), or the plant is not "
            "linear (a hysteretic actuator: the model is then its best linear "
            "approximation)"]


def _within_noise(held: float | None, limit: float, floor: float | None,
                  ln: _Lines) -> list[str]:
    """A held-out score above the limit that the data's measured noise accounts for: the
    model is validated to the noise's level, no further (a warning, not a flag)."""
    if not within_noise(held, limit, floor):
        return []
    assert held is not None and floor is not None
    how = "measured" if ln.measured_sigma is not None else \
        "estimated from the scatter of neighbouring lines"
    return [within_noise_warning(held, limit, floor, f" (the noise {how})")]


def _flags(held: float | None, limit: float, floor: float | None, c: Candidate) -> list[str]:
    if held is not None and held <= limit:
        return []
    if within_noise(held, limit, floor):
        return []  # the score is the data's noise: said by _within_noise
    if held is None:
        return ["the model could not be validated (too few lines to hold any out); give a "
                "validation record (${validate})"]
    msg = (f"the held-out NRMSE {100 * held:.3g} % exceeds the limit {100 * limit:.3g} % "
           "(${max_validation_error}): the model is not validated by these data")
    if floor is not None and floor > 0.5 * held:
        msg += (f"; the data's own noise accounts for {100 * floor:.3g} %, and beyond it the "
                f"model is off by {100 * beyond_noise(held, floor):.3g} %: try a higher order "
                "(${max_order}) or a band with only excited lines (${fmin}/${fmax}), average "
                "more (more periods, a longer record) or measure at a higher level")
    else:
        msg += ("; try: a band with only excited lines (${fmin}/${fmax}), a higher order "
                "(${max_order}), a validation record (${validate}), and look at the Bode plot "
                "(${plot})")
    return [msg]
def _estimator(ln: _Lines) -> Estimator:
    est = ln.est
    kind = est.method.split(" ")[0]
    if kind == "periodic" and est.n_averages == 1:
        kind = "one-period"
    res = est.resolution_hz if est.resolution_hz is not None else \
        float(np.median(np.diff(est.freq_hz)))
    return Estimator(method=kind, resolution_hz=res, averages=max(est.n_averages, 1),
                     description=est.description or est.method)


def _report(ln: _Lines, chosen: Candidate, model: PlantModel, param_std: dict[str, float],
            warnings: list[str], notes: list[str], val: _Lines | None,
            cands: list[Candidate], opts: IdentifyOptions) -> FitReport:
    """The fit record, its figures computed from the stored model itself."""
    f, h, coh = ln.est.freq_hz, ln.h, ln.coherence
    m = model_tf(model).response_hz(f)
    if val is not None:
        vm = model_tf(model).response_hz(val.est.freq_hz)
        held: float | None = score_nrmse(val.h, vm, val.measured_sigma)
        val_note: str | None = "the validation data"
    else:
        held = chosen.holdout if np.isfinite(chosen.holdout) else None
        val_note = ("the odd lines, the same structure fitted on the even ones"
                    if held is not None else None)
    q = fit_quality(h, m)
    q_coh = None
    if coh is not None and np.count_nonzero(coh >= 0.9) >= 8:
        ok = coh >= 0.9
        q_coh = fit_quality(h[ok], m[ok]).nrmse
    rfit = chosen.fit if isinstance(chosen.fit, RationalFit) else None
    modes: list[dict[str, float | None]]
    if rfit is not None:
        modes = [dict(md) for md in rfit.modes]
    else:
        assert model.params is not None
        modes = [{"f_hz": model.params.f0_hz, "zeta": model.params.zeta,
                  "f_std_hz": param_std.get("f0_hz"), "zeta_std": param_std.get("zeta")}]
    scan = [OrderScanRow(poles=int(r["poles"]), zeros=int(r["zeros"]),
                         fit_nrmse=float(r["fit_nrmse"]),
                         validation_nrmse=float(r["validation_nrmse"]),
                         delay_s=float(r.get("delay_s", 0.0)))
            for r in (rfit.order_scan if rfit is not None else [])]
    rows = [StructureRow(structure=c.structure, weighting=c.weighting,
                         poles=_n_roots(c)[0], zeros=_n_roots(c)[1], delay_s=c.fit.delay_s,
                         parameters=c.params, validation_nrmse=c.holdout,
                         chosen=c is chosen) for c in cands if np.isfinite(c.holdout)]
    floor = _noise_floor(val, ln)
    band = rfit.mag_std_db if rfit is not None else None
    method = rfit.method if rfit is not None else \
        "fts3 peak-picking + weighted NLS (log-complex error)"
    return FitReport(
        nrmse=q.nrmse, fmin_hz=float(f[0]), fmax_hz=float(f[-1]), param_std=param_std,
        max_mag_error_db=q.max_mag_error_db, max_phase_error_deg=q.max_phase_error_deg,
        coherence_min=float(np.min(coh)) if coh is not None else None,
        method=f"{ln.est.method} FRF ({ln.est.n_averages} averages); {method}",
        warnings=warnings + _beyond_noise(held, floor, ln)
        + _within_noise(held, opts.max_validation_error, floor, ln), lines_used=int(f.size),
        nrmse_coherent=q_coh, validation_nrmse=held, validation=val_note,
        screened=_screened(ln), order_scan=scan,
        modes=[ModeEstimate(**{k: v for k, v in md.items() if v is not None}) for md in modes],
        model_mag_std_db=None if band is None else [float(x) for x in band], notes=notes,
        structure_scan=rows, weighting=chosen.weighting,
        estimator=_estimator(ln), validation_noise_nrmse=floor,
        max_validation_error=opts.max_validation_error,
        flags=_flags(held, opts.max_validation_error, floor, chosen))


def _n_roots(c: Candidate) -> tuple[int, int]:
    if isinstance(c.fit, RationalFit):
        return c.fit.poles.size, c.fit.zeros.size
    return (3 if c.fit.tau_s > 0 else 2), 0


def _force(ln: _Lines, model: PlantModel, param_std: dict[str, float]) -> PlantModel | None:
    if ln.force is None:
        return None
    f = ln.est.freq_hz
    hf, coh_f, var_f = ln.force
    num_f = fit_force_numerator(f, hf, model_tf(model), line_weights(hf, coh_f, var_f))
    param_std["force_nrmse"] = fit_quality(hf, num_f.response_hz(f)).nrmse
    return PlantModel(structure="rational", num=num_f.num.tolist(), den=num_f.den.tolist(),
                      delay_s=model.delay_s, hold_delay_s=model.hold_delay_s)


@records_warnings
def identify(data: TimeSeries | FrfTable | MultiSeries | FrfMatrix,
             options: IdentifyOptions | None = None,
             validation: TimeSeries | FrfTable | MultiSeries | FrfMatrix | None = None
             ) -> IdentifyResult:
    """Identify a plant model from a time series (FRF estimated first) or a measured FRF.

    By default the structure (Eq. 8 or rational), the order, the delay and the weighting are
    chosen by held-out validation (:mod:`~fts_tool.ident.auto`); a model whose held-out NRMSE
    exceeds ``options.max_validation_error`` is still returned, with the reasons in
    ``artefact.fit.flags`` (the CLI then exits 1).

    Multi-input/multi-output data (:class:`~fts_tool.io.MultiSeries`, a measured
    :class:`~fts_tool.io.FrfMatrix`) give a plant with ``channels`` and common poles, or, with
    ``options.channel``, the one channel named (estimated from every input).

    Parameters
    ----------
    data : TimeSeries, FrfTable, MultiSeries or FrfMatrix
        SI units (:func:`fts_tool.io.read_measurement` converts them).
    options : IdentifyOptions, optional
        Model structure, weighting, band, periodic-data and order settings.
    validation : TimeSeries or FrfTable, optional
        A second record of the same plant (another realisation, other periods): the
        structure, order and delay are chosen on it and its NRMSE is reported.

    Returns
    -------
    IdentifyResult

    Raises
    ------
    InputError
        Invalid options, data that cannot be estimated or fitted (one line naming why).
    InputTypeError
        ``data``, ``validation`` or ``options`` of the wrong type (also a ``TypeError``).
    """
    if not isinstance(data, TimeSeries | FrfTable | MultiSeries | FrfMatrix):
        raise InputTypeError(f"expected a TimeSeries, FrfTable, MultiSeries or FrfMatrix, "
                             f"found {type(data).__name__}", where="${data}",
                             hint="read one with fts_tool.read_measurement(path)")
    if validation is not None and not isinstance(
            validation, TimeSeries | FrfTable | MultiSeries | FrfMatrix):
        raise InputTypeError(f"expected a TimeSeries, FrfTable, MultiSeries or FrfMatrix, "
                             f"found {type(validation).__name__}", where="validation",
                             hint="read one with fts_tool.read_measurement(path)")
    if options is not None:
        expect_instance(options, IdentifyOptions, "options")
    opts = checked_fields(options or IdentifyOptions())
    _validate(opts)
    opts, hold_notes = resolved_hold(data, opts)
    if isinstance(data, MultiSeries | FrfMatrix):
        return _identify_multi(data, opts, validation, hold_notes)
    if opts.channel is not None:
        raise InputError("the data have one input and one output: there is no channel to "
                         "choose", where="${channel}")
    progress = opts.progress or (lambda stage, done, total: None)
    progress("FRF estimate", 0, 1)
    ln = _lines(data, opts)
    if validation is not None and not isinstance(validation, TimeSeries | FrfTable):
        raise InputError("expected a single-channel validation record like the data, found a "
                         "multi-channel one", where="${validate}")
    val = _lines(validation, opts) if validation is not None else None
    progress("FRF estimate", 1, 1)
    warnings = [*ln.est.warnings, *_coherence_warning(ln)]
    # a clipped record is not the plant's linear response: the model is not validated by
    # it, whatever its score (a flag: the CLI exits 1)
    clipped = clipping_warning(data.y, data.output_unit) if isinstance(data, TimeSeries) else []
    notes = [*data.notes, *hold_notes]
    progress("model fit", 0, 1)
    cands, cand_notes = _all_candidates(ln, val, opts)
    chosen = choose(cands)
    progress("model fit", 1, 1)
    model, param_std, fit_warn, fit_notes = _model_of(chosen, ln)
    if len(cands) > 1:
        fit_notes = [_why(chosen, cands), *fit_notes]
    if isinstance(chosen.fit, Fts3Fit):
        fit_warn = _fts3_warnings(chosen.fit, ln, data) + fit_warn
    hold = 0.5 / data.fs if isinstance(data, TimeSeries) and opts.hold == "zoh" else 0.0
    force_model = _force(ln, model, param_std)  # the force channel as measured
    if hold:
        # the fit was of the plant alone (the hold taken out of the estimate): the sampled
        # record's response is the plant's with the hold's half sample (docs/identify.md)
        model = model.model_copy(update={"delay_s": model.delay_s + hold,
                                         "hold_delay_s": hold})
        ln = _with_hold(ln, hold)
        val = _with_hold(val, hold) if val is not None else None
    warnings += fit_warn + _plausibility(data, ln)
    progress("nonlinearity check", 0, 1)
    warnings += _nonlinearity(data, model, ln, opts)
    progress("nonlinearity check", 1, 1)
    report = _report(ln, chosen, model, param_std, warnings, notes + cand_notes + fit_notes,
                     val, cands, opts)
    if clipped:
        report = report.model_copy(update={"flags": [*report.flags, *clipped]})
    plant = _plant(data, ln, model, force_model, report, opts)
    return IdentifyResult(plant, ln.est, chosen.fit)


def _plant(data: TimeSeries | FrfTable, ln: _Lines, model: PlantModel,
           force_model: PlantModel | None, report: FitReport, opts: IdentifyOptions) -> Plant:
    """The artefact: the model, the lines it was fitted to and the record."""
    if isinstance(data, TimeSeries):
        report = report.model_copy(update={"sample_rate_hz": float(data.fs)})
    report = _rendered(report, opts.names)
    f, h, coh = ln.est.freq_hz, ln.h, ln.coherence
    frf = FrfData(freq_hz=f.tolist(), re=h.real.tolist(), im=h.imag.tolist(),
                  coherence=None if coh is None else np.clip(coh, 0, 1).tolist())
    units = SignalUnits(input=data.input_unit, output=data.output_unit)
    return Plant(units=units, model=model, frf=frf, force_model=force_model, fit=report)


def _coherence_warning(ln: _Lines) -> list[str]:
    coh = ln.coherence
    if coh is None or np.median(coh) >= 0.98:
        return []
    return [f"median coherence {np.median(coh):.3f} < 0.98 over the band: noise or a "
            "nonlinearity (e.g. piezo hysteresis); the model is the best linear approximation, "
            "whose gain is lower than the small-signal gain when the actuator is hysteretic"]


def _all_candidates(ln: _Lines, val: _Lines | None, opts: IdentifyOptions
                    ) -> tuple[list[Candidate], list[str]]:
    """:func:`_candidates`, with an fts3 fit asked for on data whose own band misses the
    resonance named as such."""
    try:
        return _candidates(ln, val, opts, opts.model == "fts3")
    except InputError as err:
        if opts.model != "fts3" or err.where != "${fmin}/${fmax}" or opts.fmin is not None \
                or opts.fmax is not None:
            raise
        # no band was asked for: the data's own excited band misses the resonance
        raise InputError(err.message.replace("the band", "the data's excited band", 1),
                         where="${data}", hint="fts3 (Eq. 8) needs its resonance inside "
                         "the excited band: excite up to it, or fit ${model} rational"
                         ) from None


def _with_hold(ln: _Lines, hold: float) -> _Lines:
    """The lines with the hold's half sample of delay back in (what the stored model, whose
    delay holds it, reproduces)."""
    g = np.exp(-2j * np.pi * ln.est.freq_hz * hold)
    h = ln.est.h * g if ln.est.h.ndim == 1 else np.column_stack([ln.est.h[:, 0] * g,
                                                                  ln.est.h[:, 1:]])
    # a force channel was left as measured (frf.without_hold)
    return _Lines(replace(ln.est, h=h), ln.h * g, ln.coherence, ln.sigma, ln.screened,
                  ln.force, ln.sigma_source)


def _identify_multi(data: MultiSeries | FrfMatrix, opts: IdentifyOptions,
                    validation: TimeSeries | FrfTable | MultiSeries | FrfMatrix | None,
                    hold_notes: list[str]) -> IdentifyResult:
    """Every channel with common poles, or the one ``opts.channel`` names."""
    hold_notes = [render_names(t, opts.names) for t in hold_notes]
    if validation is not None and not isinstance(validation, MultiSeries | FrfMatrix):
        raise InputError("expected a validation record with the same inputs and outputs as the "
                         "data, found a single-channel one", where="${validate}")
    if opts.channel is None:
        plant = identify_channels(data, opts, validation)
        assert plant.fit is not None
        rendered = _rendered(plant.fit, opts.names)
        rendered = rendered.model_copy(update={"notes": [*rendered.notes, *hold_notes]})
        return IdentifyResult(plant.model_copy(update={"fit": rendered}), None, None)
    table, est = channel_table(data, opts)
    vt = channel_table(validation, opts)[0] if validation is not None else None
    r = identify(table, replace(opts, channel=None), vt)
    fit = r.artefact.fit
    assert fit is not None and r.artefact.model is not None
    update: dict[str, object] = {"fit": fit.model_copy(update={
        "estimator": est, "notes": [*fit.notes, *hold_notes]})}
    if isinstance(data, MultiSeries) and opts.hold == "zoh":
        # the channel's lines had the hold taken out: its half sample back into the delay,
        # and into the stored response
        hold = 0.5 / data.fs
        model = r.artefact.model
        update["model"] = model.model_copy(update={"delay_s": model.delay_s + hold,
                                                   "hold_delay_s": hold})
        frf = r.artefact.frf
        if frf is not None:
            f = np.asarray(frf.freq_hz)
            h = (np.asarray(frf.re) + 1j * np.asarray(frf.im)) * np.exp(-2j * np.pi * f * hold)
            update["frf"] = frf.model_copy(update={"re": h.real.tolist(),
                                                   "im": h.imag.tolist()})
        update["fit"] = update["fit"].model_copy(  # type: ignore[attr-defined]
            update={"sample_rate_hz": float(data.fs)})
    return replace(r, artefact=r.artefact.model_copy(update=update))


def _rendered(report: FitReport, names: Mapping[str, str] | None) -> FitReport:
    """The record's texts with their parameter tokens named as the caller names them (the
    Python parameter names by default): an artefact holds no unfilled placeholder."""
    def r(texts: list[str]) -> list[str]:
        return [render_names(t, names) for t in texts]

    return report.model_copy(update={"warnings": r(report.warnings), "notes": r(report.notes),
                                     "flags": r(report.flags)})
