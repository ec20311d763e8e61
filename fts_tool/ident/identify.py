"""``identify``: plant model from sweep data or a measured FRF (issue #9)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..artefacts.models import FitReport, FrfData, Fts3Params, Plant, PlantModel, SignalUnits
from ..errors import InputError
from ..io.readers import FrfTable, TimeSeries
from .fit import (
    Fts3Fit,
    RationalFit,
    fit_fts3,
    fit_quality,
    fit_rational,
    line_weights,
    vector_fit,
)
from .frf import FrfEstimate, estimate_frf

__all__ = ["IdentifyOptions", "IdentifyResult", "identify", "MODELS"]

MODELS = ("fts3", "rational")


@dataclass
class IdentifyOptions:
    model: str = "fts3"
    n_poles: int | None = None
    n_zeros: int | None = None
    order_auto: bool = False
    estimate_delay: bool = True
    fmin: float | None = None
    fmax: float | None = None
    period_samples: int | None = None
    skip_periods: int = 0
    units: SignalUnits = field(default_factory=SignalUnits)
    max_auto_pairs: int = 12


@dataclass
class IdentifyResult:
    plant: Plant
    estimate: FrfEstimate
    fit: Fts3Fit | RationalFit
    force_fit: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None


def _fit_force(f: NDArray[np.float64], hf: NDArray[np.complex128], den: NDArray[np.float64],
               delay: float, w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Numerator (degree = denominator degree: collocated force is biproper) for the shared
    poles, by weighted linear least squares in the normalised variable s/w_n."""
    wn = 2 * np.pi * math.sqrt(f[0] * f[-1])
    x = 2j * np.pi * f / wn
    n = den.size - 1
    d_scaled = den * wn ** np.arange(n, -1, -1)  # den(s) = sum a_k s^k -> in x
    dx = np.polyval(d_scaled, x)
    target = hf * np.exp(2j * np.pi * f * delay) * dx
    V = np.vander(x, n + 1) * w[:, None]
    A = np.vstack([V.real, V.imag])
    b = np.concatenate([(target * w).real, (target * w).imag])
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    return coef / wn ** np.arange(n, -1, -1)


def _rational(f: NDArray[np.float64], h: NDArray[np.complex128], w: NDArray[np.float64],
              opts: IdentifyOptions) -> RationalFit:
    """Rational fit; with ``estimate_delay`` the pure delay is taken from the slope of the
    phase residual (weighted LS through the origin) and the fit repeated on H e^{s T}."""
    fit = _rational_once(f, h, w, opts)
    if not opts.estimate_delay:
        return fit
    delay = 0.0
    for _ in range(3):
        resid = np.unwrap(np.angle(fit.response(f) / h * np.exp(-2j * np.pi * f * delay)))
        resid -= 2 * np.pi * np.round(np.median(resid) / (2 * np.pi))
        om = 2 * np.pi * f
        step = float(np.sum(w**2 * om * resid) / np.sum(w**2 * om**2))
        new = max(delay + step, 0.0)
        if abs(new - delay) < 1e-3 / (2 * np.pi * f[-1]):
            break
        delay = new
        fit = _rational_once(f, h * np.exp(2j * np.pi * f * delay), w, opts)
    fit.delay_s = delay
    fit.quality = fit_quality(h, fit.response(f))
    return fit


def _rational_once(f: NDArray[np.float64], h: NDArray[np.complex128], w: NDArray[np.float64],
                   opts: IdentifyOptions) -> RationalFit:
    if opts.order_auto:
        return _auto_order(f, h, w, opts)
    if opts.n_poles is None:
        raise InputError("--model rational needs --poles N (and --zeros M) or --order auto",
                         where="--poles")
    n_p = opts.n_poles
    n_z = opts.n_zeros if opts.n_zeros is not None else n_p - 1
    if n_z > n_p:
        raise InputError(f"expected --zeros <= --poles, found {n_z} > {n_p}", where="--zeros")
    if n_p > 8 and n_p % 2 == 0 and n_z >= n_p - 1:
        return vector_fit(f, h, w, n_pairs=n_p // 2, proper=n_z == n_p)
    return fit_rational(f, h, w, n_poles=n_p, n_zeros=n_z)


def _auto_order(f: NDArray[np.float64], h: NDArray[np.complex128], w: NDArray[np.float64],
                opts: IdentifyOptions) -> RationalFit:
    """Validation-based order choice: fit on even lines, score NRMSE on odd lines; the
    smallest number of pole pairs within 5 % of the best validation error."""
    tr, va = slice(0, None, 2), slice(1, None, 2)
    scan = []
    for k in range(1, opts.max_auto_pairs + 1):
        if 4 * k + 2 > f.size // 2:
            break
        fit = vector_fit(f[tr], h[tr], w[tr], n_pairs=k)
        from .fit import _vf_basis

        poles, c, d = fit._residues  # type: ignore[attr-defined]
        val = _vf_basis(2j * np.pi * f[va], poles) @ c + d
        scan.append({"poles": 2 * k, "train_nrmse": fit.quality["nrmse"],
                     "validation_nrmse": float(np.linalg.norm(val - h[va])
                                               / np.linalg.norm(h[va]))})
    if not scan:
        raise InputError("too few lines for an automatic order choice", where="--order")
    best = min(s["validation_nrmse"] for s in scan)
    chosen = next(s for s in scan if s["validation_nrmse"] <= 1.05 * best)
    fit = vector_fit(f, h, w, n_pairs=int(chosen["poles"]) // 2)
    fit.order_scan = scan
    fit.method += f" (order auto: {int(chosen['poles'])} poles by validation)"
    return fit


def nonlinearity_excess_db(ts: TimeSeries, model: PlantModel, fmin: float, fmax: float
                           ) -> float | None:
    """In-band excess of the time-domain residual over its out-of-band floor, dB.

    The fitted linear model is simulated on the measured input (ZOH, as the measurement); the
    residual y - y_model is white sensor noise for a linear plant (flat spectrum), while an
    actuator nonlinearity such as hysteresis leaves distortion where the plant is excited.
    ``None`` when the data has no band above the excitation to measure the floor.
    """
    from scipy.signal import welch

    from .excite import simulate_measurement

    lo, hi = max(1.5 * fmax, fmax + 1), 0.45 * ts.fs
    if hi <= lo:
        return None
    y_model, _ = simulate_measurement(Plant(model=model), ts.u, ts.fs)
    f, p = welch(ts.y - y_model, ts.fs, nperseg=min(ts.u.size, 4096))
    inband = (f >= max(fmin, f[1])) & (f <= fmax)
    floor = (f >= lo) & (f <= hi)
    if not np.any(inband) or not np.any(floor):
        return None
    return float(10 * np.log10(np.median(p[inband]) / max(np.median(p[floor]), 1e-300)))


def identify(data: TimeSeries | FrfTable, options: IdentifyOptions | None = None, *,
             where: str = "data") -> IdentifyResult:
    """Identify a plant model from a time series (FRF estimated first) or a measured FRF.

    Parameters
    ----------
    data : TimeSeries or FrfTable
        SI units (the CLI converts ``--input-unit``/``--output-unit``).
    options : IdentifyOptions
        Model structure, band, periodic-data settings.
    """
    opts = options or IdentifyOptions()
    if opts.model not in MODELS:
        raise InputError(f"unknown model {opts.model!r}; expected one of: {', '.join(MODELS)}",
                         where="--model")
    warnings: list[str] = []
    force_h = None
    if isinstance(data, TimeSeries):
        if not np.any(data.u != 0):
            raise InputError("the input is all zeros", where=where)
        y = data.y if data.force is None else np.column_stack([data.y, data.force])
        est = estimate_frf(data.u, y, data.fs, fmin=opts.fmin, fmax=opts.fmax,
                           period_samples=opts.period_samples, skip_periods=opts.skip_periods)
        if data.force is not None:
            h, force_h = est.h[:, 0], est.h[:, 1]
            coh = est.coherence[:, 0] if est.coherence is not None else None
            var = est.variance[:, 0] if est.variance is not None else None
            coh_f = est.coherence[:, 1] if est.coherence is not None else None
            var_f = est.variance[:, 1] if est.variance is not None else None
        else:
            h, coh, var, coh_f, var_f = est.h, est.coherence, est.variance, None, None
    else:
        keep = np.ones(data.freq_hz.size, bool)
        if opts.fmin is not None:
            keep &= data.freq_hz >= opts.fmin
        if opts.fmax is not None:
            keep &= data.freq_hz <= opts.fmax
        if not np.any(keep):
            raise InputError(f"no line of the FRF lies in the band {opts.fmin}-{opts.fmax} Hz "
                             f"(data: {data.freq_hz[0]:g}-{data.freq_hz[-1]:g} Hz)",
                             where="--fmin/--fmax")
        coh = data.coherence[keep] if data.coherence is not None else None
        est = FrfEstimate(data.freq_hz[keep], data.h[keep], coh, None, "measured-frf", 1)
        h, var, coh_f, var_f = est.h, None, None, None
    f = est.freq_hz
    if not np.all(np.isfinite(h)) or np.all(h == 0):
        raise InputError("the FRF estimate is zero or not finite: no output response",
                         where=where)
    w = line_weights(h, coh, var)
    if coh is not None:
        if np.median(coh) < 0.98:
            warnings.append(f"median coherence {np.median(coh):.3f} < 0.98 over the band: "
                            "noise or a nonlinearity (e.g. piezo hysteresis); the model is the "
                            "best linear approximation, whose gain is lower than the "
                            "small-signal gain when the actuator is hysteretic")
    if opts.model == "fts3":
        fit: Fts3Fit | RationalFit = fit_fts3(f, h, w, estimate_delay=opts.estimate_delay)
        assert isinstance(fit, Fts3Fit)
        warnings += fit.warnings
        i0 = int(np.argmin(np.abs(f - fit.f0_hz)))
        if coh is not None and coh[max(i0 - 2, 0):i0 + 3].min() < 0.9:
            warnings.append(f"low coherence ({coh[max(i0 - 2, 0):i0 + 3].min():.2f}) at the "
                            f"resonance {fit.f0_hz:.1f} Hz: zeta is poorly determined")
        if isinstance(data, TimeSeries) and est.method != "periodic":
            df = f[1] - f[0]
            half_power = 2 * fit.zeta * fit.f0_hz
            if df > half_power / 2:
                warnings.append(f"frequency resolution {df:.3g} Hz is coarse against the "
                                f"resonance's half-power width {half_power:.3g} Hz: record "
                                "longer or use periodic excitation")
        params = Fts3Params(gain=fit.gain, f0_hz=fit.f0_hz, zeta=fit.zeta, tau_s=fit.tau_s)
        model = PlantModel(structure="fts3", params=params, delay_s=fit.delay_s)
        param_std = {k: float(v) for k, v in fit.std.items() if np.isfinite(v)}
        den = np.asarray(model.den)
        delay = fit.delay_s
        method = "fts3 peak-picking + weighted NLS (log-complex error)"
    else:
        fit = _rational(f, h, w, opts)
        assert isinstance(fit, RationalFit)
        warnings += fit.warnings
        model = PlantModel(structure="rational", num=fit.num.tolist(), den=fit.den.tolist(),
                           delay_s=fit.delay_s)
        param_std = {}
        den = fit.den
        delay = fit.delay_s
        method = fit.method
    if isinstance(data, TimeSeries) and data.force is None:
        excess = nonlinearity_excess_db(data, model, float(f[0]), float(f[-1]))
        if excess is not None and excess > 10:
            warnings.append(f"the residual of the linear model is {excess:.0f} dB above the "
                            "noise floor inside the band: the plant responds nonlinearly "
                            "(e.g. piezo hysteresis); the model is the best linear "
                            "approximation, whose gain is lower than the small-signal gain")
    q = fit.quality
    reliable = "all lines"
    if coh is not None and np.count_nonzero(coh >= 0.9) >= 8:
        ok = coh >= 0.9  # quality over the lines the data supports
        q = fit_quality(h[ok], fit.response(f[ok]))
        reliable = f"{int(np.count_nonzero(ok))} of {f.size} lines with coherence >= 0.9"
    force_model = None
    force_fit = None
    if force_h is not None:
        wf = line_weights(force_h, coh_f, var_f)
        num_f = _fit_force(f, force_h, den, delay, wf)
        force_model = PlantModel(structure="rational", num=num_f.tolist(), den=den.tolist(),
                                 delay_s=delay)
        force_fit = (num_f, den)
        qf = fit_quality(force_h, np.polyval(num_f, 2j * np.pi * f) / np.polyval(
            den, 2j * np.pi * f) * np.exp(-2j * np.pi * f * delay))
        param_std["force_nrmse"] = qf["nrmse"]
    report = FitReport(nrmse=q["nrmse"], fmin_hz=float(f[0]), fmax_hz=float(f[-1]),
                       param_std=param_std, max_mag_error_db=q["max_mag_error_db"],
                       max_phase_error_deg=q["max_phase_error_deg"],
                       coherence_min=float(np.min(coh)) if coh is not None else None,
                       method=f"{est.method} FRF ({est.n_averages} averages); {method}; "
                              f"quality over {reliable}",
                       warnings=warnings)
    frf = FrfData(freq_hz=f.tolist(), re=h.real.tolist(), im=h.imag.tolist(),
                  coherence=None if coh is None else np.clip(coh, 0, 1).tolist())
    plant = Plant(units=opts.units, model=model, frf=frf, force_model=force_model, fit=report)
    return IdentifyResult(plant, est, fit, force_fit)

