"""FRF matrices of multi-input / multi-output records.

- **Several experiments, periodic** (the layout of orthogonal multisine experiments, e.g. the
  CubeSpec mirror's: experiments in groups of as many as there are inputs): per experiment,
  the periods are averaged (a transient first period left out, as for one input); per group
  and excited line, G = Y U^-1 (U: inputs x experiments, invertible when the group's
  excitations are independent); the groups' estimates are averaged and their noise variance
  comes from the spread between groups (and periods), averaged over 9 neighbouring lines
  when there are few of them (Pintelon & Schoukens, the multi-experiment FRF).
- **One experiment, several inputs excited together** (independent noise, e.g. two
  shakers): the matrix H1 = S_yu S_uu^-1 from Welch-averaged spectra, the variance of each
  element from the multiple coherence of its output (Bendat & Piersol, Sec. 7).
- **One input, several outputs**: the single-input estimators (:mod:`~fts_tool.ident.frf`)
  on every output at once.

Lines whose input is 40 dB or more below the largest (the unexcited lines), or where a
group's input matrix is near-singular, are left out and counted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..io import FrfMatrix, MultiSeries
from ._filters import running_mean
from .frf import EXCITED_DB, _segment_spectra, _transient_periods, detect_period, estimate_frf

__all__ = ["MatrixLines", "estimate_frf_matrix", "matrix_lines"]

_EXCITED = 10 ** (-EXCITED_DB / 20)


@dataclass
class MatrixLines:
    """An FRF matrix on its lines: ``h[k, o, i]`` (SI), its noise variance (same shape) when
    known, and how it was estimated."""

    freq_hz: NDArray[np.float64]
    h: NDArray[np.complex128]
    variance: NDArray[np.float64] | None
    method: str
    description: str
    resolution_hz: float | None
    averages: int
    screened: list[tuple[str, NDArray[np.float64]]] = field(default_factory=list)
    coherence: NDArray[np.float64] | None = None


def _band(f: NDArray[np.float64], fmin: float | None, fmax: float | None) -> NDArray[np.bool_]:
    keep = f > 0
    if fmin is not None:
        keep &= f >= fmin
    if fmax is not None:
        keep &= f <= fmax
    return keep


def _smooth(var: NDArray[np.float64], dof: int) -> NDArray[np.float64]:
    """A variance from few degrees of freedom, averaged over 9 neighbouring lines."""
    if dof >= 8:
        return var
    return running_mean(var, 9, "nearest", axis=0)


def _period(ms: MultiSeries, period: int | None) -> int | None:
    if period is not None:
        return period
    if ms.period_samples is not None:
        return ms.period_samples
    return detect_period(ms.u[0].sum(axis=1))


def _experiments(ms: MultiSeries, p: int, skip: int | None
                 ) -> tuple[NDArray[np.complex128], NDArray[np.complex128],
                            NDArray[Any], int, int]:
    """Per experiment and period: U (R, P, lines, inputs), Y (R, P, lines, outputs), the
    lines (Hz), the periods kept and the periods skipped."""
    n_per = ms.u.shape[1] // p
    if n_per < 1:
        raise InputError(f"the records are shorter than one period ({p} samples)",
                         where="${data}")
    u = ms.u[:, :n_per * p].reshape(ms.u.shape[0], n_per, p, -1)
    y = ms.y[:, :n_per * p].reshape(ms.y.shape[0], n_per, p, -1)
    U = np.fft.rfft(u, axis=2)
    Y = np.fft.rfft(y, axis=2)
    f = np.fft.rfftfreq(p, 1 / ms.fs)
    if skip is None:
        power = np.sum(np.abs(U.mean(axis=1)) ** 2, axis=(0, 2))
        strong = power >= _EXCITED**2 * np.max(power[1:], initial=0.0)
        strong[0] = False
        # the transient of each experiment's output (outputs stacked as channels)
        yy = np.moveaxis(Y, (0, 3), (0, 1)).reshape(-1, n_per, f.size)
        uu = np.moveaxis(U, (0, 3), (0, 1)).reshape(-1, n_per, f.size)
        skip = _transient_periods(uu, yy, strong) if n_per >= 4 else 0
    if n_per - skip < 1:
        raise InputError(f"the records hold {n_per} period(s); cannot skip {skip}",
                         where="${skip_periods}")
    return U[:, skip:], Y[:, skip:], f, n_per - skip, skip


def _grouped(ms: MultiSeries, fmin: float | None, fmax: float | None, p: int,
             skip: int | None) -> MatrixLines:
    n_in = ms.u.shape[2]
    U, Y, f, n_per, skipped = _experiments(ms, p, skip)
    groups = ms.u.shape[0] // n_in
    power = np.sum(np.abs(U.mean(axis=1)) ** 2, axis=(0, 2))
    excited = power >= _EXCITED**2 * np.max(power[1:], initial=0.0)
    excited &= _band(f, fmin, fmax)
    screened = [(f"not excited (input {EXCITED_DB:g} dB or more below the largest line)",
                 f[~excited & _band(f, fmin, fmax)])]
    est = []  # one G per group and period: (lines, outputs, inputs)
    for g in range(groups):
        sl = slice(g * n_in, (g + 1) * n_in)
        for q in range(n_per + 1):  # the periods, then their mean (q == n_per)
            Uq = U[sl, q] if q < n_per else U[sl].mean(axis=1)
            Yq = Y[sl, q] if q < n_per else Y[sl].mean(axis=1)
            um = np.transpose(Uq[:, excited], (1, 2, 0))  # (lines, inputs, experiments)
            ym = np.transpose(Yq[:, excited], (1, 2, 0))  # (lines, outputs, experiments)
            cond = np.linalg.cond(um)
            ok = np.isfinite(cond) & (cond < 1e8)
            G = np.full((um.shape[0], ym.shape[1], n_in), np.nan, complex)
            G[ok] = np.einsum("koe,kei->koi", ym[ok], np.linalg.inv(um[ok]))
            est.append((q == n_per, G))
    periods = np.array([G for is_mean, G in est if not is_mean])
    if skip is None and skipped == 0 and groups >= 2 and n_per in (2, 3):
        # too few periods to test the first against the later ones' spread: against the
        # spread between groups instead (the noise of the same estimate)
        per = periods.reshape(groups, n_per, *periods.shape[1:])
        d_first = np.nanmean(np.abs(per[:, 0] - per[:, 1:].mean(axis=1)) ** 2)
        d_groups = np.nanmean(np.abs(per[:, 1:].mean(axis=1) - np.nanmean(
            per[:, 1:].mean(axis=1), axis=0)) ** 2) * groups / (groups - 1)
        if d_first > 4 * d_groups * (1 + 1 / max(n_per - 1, 1)):
            ms2 = MultiSeries(ms.fs, ms.u, ms.y, ms.input_names, ms.output_names,
                              ms.input_unit, ms.output_unit, ms.period_samples, ms.notes)
            out = _grouped(ms2, fmin, fmax, p, 1)
            out.description = out.description.replace("(first 1 skipped", "(first 1 skipped"
                                                      ": a transient, against the spread "
                                                      "between groups")
            return out
    means = np.array([G for is_mean, G in est if is_mean])
    h = np.nanmean(means, axis=0)
    var = None
    dof = periods.shape[0] - 1
    if dof >= 1:
        spread = np.nanvar(periods, axis=0, ddof=1) if periods.shape[0] > 1 else None
        if spread is not None:
            var = _smooth(np.real(spread) / periods.shape[0], dof)
    good = np.all(np.isfinite(h), axis=(1, 2))
    lines = f[excited]
    if not np.all(good):
        screened.append(("the input matrix of a group of experiments is singular there",
                         lines[~good]))
    text = (f"{ms.u.shape[0]} experiments ({groups} group(s) of {n_in}), {n_per} period(s) of "
            f"{p} samples each" + (f" (first {skipped} skipped" + (": a transient" if skip
                                                                   is None else "") + ")"
                                   if skipped else "")
            + f": G = Y U^-1 per excited line ({ms.fs / p:.4g} Hz spacing), averaged over the "
            "groups; noise from the spread between groups and periods")
    return MatrixLines(lines[good], h[good], None if var is None else var[good],
                       "mimo-periodic", text, ms.fs / p, max(groups * n_per, 1), screened)


def _welch_matrix(ms: MultiSeries, fmin: float | None, fmax: float | None) -> MatrixLines:
    u, y = ms.u[0], ms.y[0]
    n, n_in = u.shape
    n_out = y.shape[1]
    low = max(fmin or 0.0, ms.fs / n)
    nperseg = int(min(n, 2 ** np.ceil(np.log2(max(ms.fs / max(low / 4, ms.fs / n), 64))),
                      max(n // 8, 256)))
    f = np.asarray(np.fft.rfftfreq(nperseg, 1 / ms.fs), dtype=float)
    suu = np.zeros((f.size, n_in, n_in), complex)
    syu = np.zeros((f.size, n_out, n_in), complex)
    syy = np.zeros((f.size, n_out))
    segs = 0
    for i in range(n_in):
        for j in range(n_in):
            a, b, c, segs = _segment_spectra(u[:, i], u[:, [j]], nperseg)
            suu[:, j, i] = c[:, 0]  # sum conj(U_i) U_j = S_uu[j, i]
        a, syy_i, c, segs = _segment_spectra(u[:, i], y, nperseg)
        syu[:, :, i] = c
        syy = syy_i
    keep = _band(f, fmin, fmax)
    power = np.real(np.einsum("kii->k", suu))
    keep &= power > _EXCITED**2 * np.max(power)
    cond = np.linalg.cond(suu[keep])
    ok = np.zeros(f.size, bool)
    ok[np.flatnonzero(keep)[cond < 1e8]] = True
    inv = np.linalg.inv(suu[ok])
    G = np.einsum("koi,kij->koj", syu[ok], inv)
    # multiple coherence of each output, and the variance of G (Bendat & Piersol)
    explained = np.real(np.einsum("koi,kij,koj->ko", syu[ok], inv, np.conj(syu[ok])))
    coh = np.clip(explained / np.maximum(syy[ok], 1e-300), 0, 1)
    diag = np.real(np.einsum("kii->ki", inv))
    var = ((1 - coh)[:, :, None] * syy[ok][:, :, None] * diag[:, None, :]) / max(segs, 1)
    text = (f"H1 = S_yu S_uu^-1, Welch: {segs} Hann segments of {nperseg} samples (50 % "
            f"overlap), {ms.fs / nperseg:.4g} Hz lines; noise from the multiple coherence")
    return MatrixLines(f[ok], G, var, "mimo-h1-welch", text, ms.fs / nperseg, segs,
                       [("input power 40 dB below the largest, or inputs not independent",
                         f[_band(f, fmin, fmax) & ~ok])],
                       coherence=np.repeat(coh[:, :, None], n_in, axis=2))


def _single_input(ms: MultiSeries, fmin: float | None, fmax: float | None,
                  period: int | None, skip: int | None) -> MatrixLines:
    per = []
    for r in range(ms.u.shape[0]):
        est = estimate_frf(ms.u[r, :, 0], ms.y[r], ms.fs, fmin=fmin, fmax=fmax,
                           period_samples=period or ms.period_samples, skip_periods=skip)
        per.append(est)
    f = per[0].freq_hz
    for e in per[1:]:
        f = np.intersect1d(f, e.freq_hz)
    h = np.mean([e.h[np.isin(e.freq_hz, f)] for e in per], axis=0)
    var = None
    if all(e.variance is not None for e in per):
        var = np.mean([np.asarray(e.variance)[np.isin(e.freq_hz, f)] for e in per],
                      axis=0) / len(per)
    h = h.reshape(f.size, -1)[:, :, None]
    var = None if var is None else np.asarray(var).reshape(f.size, -1)[:, :, None]
    return MatrixLines(f, h, var, per[0].method.split(" ")[0] if per[0].method != "h1-welch"
                       else "h1-welch", per[0].description, per[0].resolution_hz,
                       per[0].n_averages, list(per[0].screened or []))


def estimate_frf_matrix(ms: MultiSeries, *, fmin: float | None = None,
                        fmax: float | None = None, period_samples: int | None = None,
                        skip_periods: int | None = None) -> MatrixLines:
    """The FRF matrix of a multi-input/multi-output record (module docstring).

    Parameters
    ----------
    ms : MultiSeries
    fmin, fmax : float, Hz, optional
        The band kept.
    period_samples : int, optional
        The excitation's period (default: the file's, or detected).
    skip_periods : int, optional
        Leading periods left out (default: a transient one is found).

    Returns
    -------
    MatrixLines

    Raises
    ------
    InputError
        Fewer experiments than inputs without simultaneous independent excitation, or no
        excited line.
    """
    n_exp, n_in = ms.u.shape[0], ms.u.shape[2]
    if n_in == 1:
        return _single_input(ms, fmin, fmax, period_samples, skip_periods)
    p = _period(ms, period_samples)
    if n_exp >= n_in and p is not None:
        out = _grouped(ms, fmin, fmax, p, skip_periods)
    elif n_exp == 1:
        out = _welch_matrix(ms, fmin, fmax)
    else:
        raise InputError(f"{n_exp} experiments of {n_in} inputs: expected one experiment "
                         f"with every input excited (independently) or {n_in} or more "
                         "periodic experiments", where="${data}")
    if out.freq_hz.size < 4:
        raise InputError("fewer than 4 lines of the FRF matrix are excited", where="${data}")
    return out


def matrix_lines(fm: FrfMatrix, fmin: float | None, fmax: float | None) -> MatrixLines:
    """A measured FRF matrix on the band, channels not measured left as NaN.

    Parameters
    ----------
    fm : FrfMatrix
        The measured matrix: ``h`` of shape (n, outputs, inputs), SI, lines in Hz.
    fmin, fmax : float or None
        Band kept, Hz (inclusive); None: no bound on that side. The DC line is always left out.

    Returns
    -------
    MatrixLines
        The lines in the band with ``h`` (and the coherence, when measured) as given, no noise
        variance, method ``"measured-frf"``, the median line spacing as the resolution (None
        with a single line) and one average.

    Raises
    ------
    InputError
        No line of the FRF lies in the band.
    """
    keep = _band(fm.freq_hz, fmin, fmax)
    if not np.any(keep):
        # an open side is said as such (it read "None-None Hz")
        band = ("above 0 Hz" if fmax is None else f"up to {fmax:g} Hz") if fmin is None else \
            (f"from {fmin:g} Hz" if fmax is None else f"{fmin:g}-{fmax:g} Hz")
        raise InputError(f"no line of the FRF lies in the band {band}", where="${fmin}/${fmax}")
    f = fm.freq_hz[keep]
    # one line has no spacing (the median of no difference was NaN, with a warning)
    res = float(np.median(np.diff(f))) if f.size > 1 else None
    return MatrixLines(f, fm.h[keep], None, "measured-frf",
                       f"measured FRF matrix: {f.size} lines, {fm.h.shape[1]} outputs x "
                       f"{fm.h.shape[2]} inputs", res, 1, [],
                       None if fm.coherence is None else fm.coherence[keep])
