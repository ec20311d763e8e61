"""Plug-in repetitive control for periodic tracking (issue 26): ``design_repetitive``.

On a designed loop (feedback, DOB and feedforward as they run, sampled), a repetitive
controller learns the periodic error of a reference that repeats every revolution (the tool
path of a non-rotationally-symmetric surface): w = Q z^{-N} (w + k L e) is added to the
reference the loop sees (:mod:`fts_tool.lti.repetitive` has the structure, the convention
of the taps and the stability condition). Its parts:

- **N = fs/F** samples per period: an integer delay line, or its integer part and a cubic
  Lagrange fractional delay (stated in the design notes, its magnitude in the condition);
- **Q**, a zero-phase low-pass FIR: a Hamming-windowed sinc with |Q| = 1/2 at the cut-off,
  a transition as wide as the cut-off (half-length m = ceil(3.3 fs / (2 f_Q))), so it passes
  to f_Q/2 (|1 - Q| <= 0.2 %) and stops above 1.5 f_Q;
- **L**, the learning filter: a stable inverse of the closed loop T (reference -> output of
  the designed loop, computed from the plant's model as the loop runs, or from its measured
  FRF), as a non-causal FIR of 2M + 1 taps with M samples of lead (paid for by the delay
  line). Like Tomizuka's zero-phase-error tracking controller it inverts the phase of T
  without cancelling its unstable zeros; it is the least-squares fit of L T = 1 weighted by
  |Q|^2 over the grid up to the Nyquist frequency (the mean square of what the condition
  bounds), with a ridge term that keeps |L| small where T is not worth inverting;
- **k**, the learning gain (default 0.5: the error of a harmonic where L T = 1 halves every
  period, and L T may be off by a factor up to 4 before the condition breaks there).

The stability condition |Q H (1 - k L T)| < 1 (H the fractional delay) is sufficient when the
designed loop is stable (which its design checked). It is checked on every plant given, on
its model (a dense grid to the Nyquist frequency: 8192 linear points and a log grid refined at
the lightly damped modes) and on its measured FRF (its lines); an FRF that stops below the
Nyquist frequency says nothing above it, so there the check assumes |T| no larger than its
largest measured value and requires |Q H| (1 + k |L| max|T|) < 1 - margin (stated in the
notes). The design requires the worst value to stay at or below 1 - ``repetitive_margin``.
The Q cut-off is given (and refused, exit 1, when it breaks the condition), or (default) the
highest that meets it on a geometric ladder from the designed loop's -3 dB bandwidth (above
it L would have to amplify; at most 0.2 fs) down, refined by bisection.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._args import checked_fields, expect_artefact, expect_instance, expect_instances
from ..artefacts import Controller, Plant, RepetitiveCheck, RepetitiveDesign
from ..errors import InfeasibleError, InputError
from ..lti import (
    DTf,
    PlantView,
    RepetitiveFilters,
    bandwidth_hz,
    lagrange_fractional_delay,
    tracking_closed_loop,
)
from ..systems import plant_model

__all__ = ["RepetitiveOptions", "RepetitiveResult", "LoopData", "design_repetitive",
           "q_filter_taps", "DEFAULT_GAIN", "DEFAULT_MARGIN"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

DEFAULT_GAIN = 0.5
DEFAULT_MARGIN = 0.2
Q_TOP_FRACTION = 0.2  # the auto search starts at 0.2 fs (a stop band from 0.3 fs)
Q_STEP = 0.85
Q_BISECTIONS = 6
HAMMING_WIDTH = 3.3  # transition width of a Hamming-windowed sinc, x fs / taps
PASSBAND_TOLERANCE = 0.01  # |1 - Q| of the reported pass band
RIDGE = 1e-3
MIN_PERIOD_SAMPLES = 32
MAX_PERIOD_SAMPLES = 1_000_000
LINEAR_POINTS = 8192
ABOVE_FRF_POINTS = 2048


@dataclass(frozen=True)
class RepetitiveOptions:
    """Every option of :func:`design_repetitive` (SI, Hz where a name says ``_hz``).

    Attributes
    ----------
    repetitive_hz : float
        The revolution frequency F (the spindle's revolutions per second), Hz.
    repetitive_q_cutoff_hz : float or None
        The cut-off of Q, Hz; None: the highest that meets the condition with the margin, from
        the designed loop's -3 dB bandwidth down.
    repetitive_gain : float
        The learning gain k, in (0, 2).
    repetitive_margin : float
        In [0, 0.9]: the stability condition must stay at or below 1 - margin.
    learning_half_taps : int
        M: the learning filter L has 2M + 1 taps, M of them lead (at most N/8).
    use_frf : bool
        Design L on the first plant's measured FRF (also when it has no model).
    plant_labels : sequence of str or None
        Names of the plants in messages and records.
    """

    repetitive_hz: float
    repetitive_q_cutoff_hz: float | None = None
    repetitive_gain: float = DEFAULT_GAIN
    repetitive_margin: float = DEFAULT_MARGIN
    learning_half_taps: int = 16
    use_frf: bool = False
    plant_labels: Sequence[str] | None = None


@dataclass(frozen=True)
class LoopData:
    """One plant's designed closed loop T on a grid (rad/s), from its model or its FRF.

    ``top_rad_s`` is where the data stop (the Nyquist frequency for a model); ``frf_only``
    marks an FRF of a plant without a model (the check above ``top_rad_s`` is a bound).
    """

    label: str
    data: Literal["model", "frf"]
    omega: Array
    closed_loop: CArray
    top_rad_s: float
    frf_only: bool = False


@dataclass(frozen=True)
class RepetitiveResult:
    """Result of :func:`design_repetitive`.

    Attributes
    ----------
    artefact : Controller
        The controller with its ``repetitive`` record.
    filters : RepetitiveFilters
        The filters that run (Q, interpolation, learning filter).
    loops : list of LoopData
        Every closed loop checked.
    conditions : list of ndarray
        The stability condition on each loop's grid (for plots).
    """

    artefact: Controller
    filters: RepetitiveFilters
    loops: list[LoopData]
    conditions: list[Array]


@dataclass(frozen=True)
class _Eval:
    worst: float
    at_hz: float
    per_loop: list[tuple[float, float, Array, float | None]]  # worst, at, values, above


def q_filter_taps(cutoff_hz: float, sample_rate_hz: float) -> Array:
    """Q's taps: Hamming-windowed sinc, |Q| = 1/2 at ``cutoff_hz``, unit DC gain, 2m + 1
    taps with m = ceil(3.3 fs / (2 f_Q)) (a transition band as wide as the cut-off).

    Parameters
    ----------
    cutoff_hz : float
        f_Q, where |Q| = 1/2, Hz (positive, below the Nyquist frequency).
    sample_rate_hz : float
        fs, Hz.

    Returns
    -------
    (2m + 1,) ndarray of float
        The symmetric (zero-phase) taps, centre tap at index m, summing to 1.
    """
    m = int(np.ceil(HAMMING_WIDTH * sample_rate_hz / (2 * cutoff_hz)))
    i = np.arange(-m, m + 1)
    c = 2 * cutoff_hz / sample_rate_hz
    taps = c * np.sinc(c * i) * np.hamming(2 * m + 1)
    return np.asarray(taps / taps.sum(), dtype=float)


def _check_options(o: RepetitiveOptions) -> None:
    def bad(name: str, message: str) -> InputError:
        return InputError(message, where="${" + name + "}")

    if not (np.isfinite(o.repetitive_hz) and o.repetitive_hz > 0):
        raise bad("repetitive_hz", f"expected a positive, finite revolution frequency, found "
                  f"{o.repetitive_hz} Hz")
    if not (np.isfinite(o.repetitive_gain) and 0 < o.repetitive_gain < 2):
        raise bad("repetitive_gain", f"expected a learning gain in (0, 2), found "
                  f"{o.repetitive_gain}")
    if not (np.isfinite(o.repetitive_margin) and 0 <= o.repetitive_margin <= 0.9):
        raise InputError(f"expected a margin in [0, 0.9], found {o.repetitive_margin}",
                         where="repetitive_margin")
    fq = o.repetitive_q_cutoff_hz
    if fq is not None and not (np.isfinite(fq) and fq > 0):
        raise bad("repetitive_q_cutoff_hz", f"expected a positive, finite Q cut-off, found "
                  f"{fq} Hz")
    if o.learning_half_taps < 0:
        raise InputError(f"expected a non-negative learning half-length, found "
                         f"{o.learning_half_taps}", where="learning_half_taps")


def _loop_blocks(c: Controller) -> tuple[float, int, float, dict[str, DTf]]:
    """(fs, computation delay, hold delay, discrete blocks) of the loop the controller runs."""
    if c.strategy == "iff" or c.discrete is None:
        what = "an IFF controller" if c.strategy == "iff" else "no discrete blocks"
        raise InputError(f"expected a feedback controller with its discrete blocks (PID, DOB, "
                         f"feedforward), found {what}", where="${controller}")
    fs = float(c.discrete.sample_rate_hz)
    dt = 1.0 / fs
    blocks = {k: DTf(np.asarray(b.num, float) / b.den[0], np.asarray(b.den, float) / b.den[0],
                     dt) for k, b in c.discrete.blocks.items()}
    m = (c.design.computation_delay_samples if c.design is not None
         else getattr(c.specs, "computation_delay_samples", 0) or 0)
    hold = c.design.hold_delay_s if c.design is not None else 0.0
    return fs, int(m), float(hold), blocks


def _model_loop(plant: Plant, label: str, fs: float, m: int, hold: float,
                blocks: dict[str, DTf], low_hz: float) -> LoopData:
    model = plant_model(plant)
    if model.delay_s < hold - 1e-15:
        raise InputError(f"expected a hold delay no larger than the model's delay "
                         f"{model.delay_s:g} s, found {hold:g} s", where=f"{label}: model")
    view = PlantView.of_model(model, fs, m, hold)
    nyq = np.pi * fs
    lin = np.linspace(nyq / LINEAR_POINTS, nyq * (1 - 1e-6), LINEAR_POINTS)
    w = np.unique(np.concatenate([lin, view.grid(low_hz, fs / 2, 2000, per_mode=400)]))
    return LoopData(label, "model", w, tracking_closed_loop(blocks, view.response(w), w), nyq)


def _frf_loop(plant: Plant, label: str, fs: float, m: int, hold: float,
              blocks: dict[str, DTf]) -> LoopData:
    assert plant.frf is not None
    f = np.asarray(plant.frf.freq_hz, float)
    h = np.asarray(plant.frf.re) + 1j * np.asarray(plant.frf.im)
    keep = (f > 0) & (f < 0.999 * fs / 2)
    if np.count_nonzero(keep) < 2:
        raise InputError(f"expected FRF lines below the Nyquist frequency {fs / 2:g} Hz, found "
                         f"{np.count_nonzero(keep)}", where=f"{label}: frf")
    # the hold already in the measurement is removed before the hold's response is added
    view = PlantView.of_frf(f[keep], h[keep] * np.exp(2j * np.pi * f[keep] * hold), fs, m)
    w = 2 * np.pi * f[keep]
    return LoopData(label, "frf", w, tracking_closed_loop(blocks, view.response(w), w),
                    float(w[-1]), frf_only=plant.model is None)


def _loops(plants: list[Plant], labels: list[str], c: Controller, low_hz: float
           ) -> list[LoopData]:
    fs, m, hold, blocks = _loop_blocks(c)
    out = []
    for p, label in zip(plants, labels, strict=True):
        if p.model is None and p.frf is None:
            raise InputError("expected a model or a measured FRF in the plant", where=label)
        if p.model is not None:
            out.append(_model_loop(p, label, fs, m, hold, blocks, low_hz))
        if p.frf is not None:
            out.append(_frf_loop(p, label, fs, m, hold, blocks))
    return out


def _trapezoid(w: Array) -> Array:
    d = np.diff(w)
    return np.concatenate([[d[0] / 2], (d[:-1] + d[1:]) / 2, [d[-1] / 2]])


@dataclass(frozen=True)
class _Basis:
    """What every trial of the search reuses on one loop's grid: the learning filter's
    basis e^{j omega T (M - i)}, |H| and, above an FRF-only band, the same on a linear grid."""

    loop: LoopData
    learning: CArray
    interp: Array
    above_omega: Array | None
    above_learning: CArray | None
    above_interp: Array | None


def _basis(d: LoopData, f: RepetitiveFilters) -> _Basis:
    shifts = f.learning_lead - np.arange(np.asarray(f.learning_taps).size)
    nyq = np.pi * f.sample_rate_hz * (1 - 1e-6)

    def at(w: Array) -> tuple[CArray, Array]:
        return (np.exp(1j * np.outer(w * f.dt, shifts)),
                np.abs(f.interpolation_response(w)))

    lb, ih = at(d.omega)
    if d.frf_only and d.top_rad_s < nyq:
        wa = np.linspace(d.top_rad_s, nyq, ABOVE_FRF_POINTS)
        la, ia = at(wa)
        return _Basis(d, lb, ih, wa, la, ia)
    return _Basis(d, lb, ih, None, None, None)


def _learning_taps(b: _Basis, q: Array) -> Array:
    """L's taps: least squares of |Q|^2-weighted |1 - L T|^2 (quadrature over the grid) plus
    RIDGE |l|^2, the weights normalised to a unit sum (module docstring); by the normal
    equations of the real taps."""
    a = b.learning * b.loop.closed_loop[:, None]
    weight = _trapezoid(b.loop.omega) * np.asarray(q, float) ** 2
    weight = weight / weight.sum()
    ar, ai = a.real, a.imag
    gram = (ar.T * weight) @ ar + (ai.T * weight) @ ai + RIDGE * np.eye(a.shape[1])
    return np.asarray(np.linalg.solve(gram, ar.T @ weight), dtype=float)


def _filters(fq: float, o: RepetitiveOptions, fs: float, design: _Basis, half: int
             ) -> RepetitiveFilters:
    base = _template(o, fs, half)
    q = q_filter_taps(fq, fs)
    base = replace(base, q_taps=q)
    return replace(base, learning_taps=_learning_taps(design, base.q_response(
        design.loop.omega)))


def _template(o: RepetitiveOptions, fs: float, half: int) -> RepetitiveFilters:
    """The filters without Q and L (the period, the fractional delay, the gain)."""
    n = fs / o.repetitive_hz
    frac = n - np.floor(n + 1e-9)
    interp = np.ones(1) if frac < 1e-9 else lagrange_fractional_delay(float(frac))
    return RepetitiveFilters(fs, n, np.ones(1), interp, np.zeros(2 * half + 1), half,
                             o.repetitive_gain)


def _evaluate(f: RepetitiveFilters, bases: list[_Basis]) -> _Eval:
    """The condition on every loop (with the bound above an FRF-only band)."""
    per: list[tuple[float, float, Array, float | None]] = []
    k, taps = f.learning_gain, np.asarray(f.learning_taps, float)
    for b in bases:
        d = b.loop
        qh = np.abs(f.q_response(d.omega)) * b.interp
        values = qh * np.abs(1.0 - k * (b.learning @ taps) * d.closed_loop)
        i = int(np.argmax(values))
        worst, at = float(values[i]), float(d.omega[i] / (2 * np.pi))
        above = None
        if b.above_omega is not None and b.above_learning is not None:
            t_max = float(np.max(np.abs(d.closed_loop)))
            qa = np.abs(f.q_response(b.above_omega)) * b.above_interp
            bound = qa * (1 + k * np.abs(b.above_learning @ taps) * t_max)
            j = int(np.argmax(bound))
            above = float(bound[j])
            if above > worst:
                worst, at = above, float(b.above_omega[j] / (2 * np.pi))
        per.append((worst, at, values, above))
    j = int(np.argmax([p[0] for p in per]))
    return _Eval(per[j][0], per[j][1], per)


def _period(o: RepetitiveOptions, fs: float) -> tuple[float, int]:
    """N and the learning half-length that fits it."""
    n = fs / o.repetitive_hz
    if not MIN_PERIOD_SAMPLES <= n <= MAX_PERIOD_SAMPLES:
        raise InputError(f"expected a period of {MIN_PERIOD_SAMPLES} to {MAX_PERIOD_SAMPLES} "
                         f"samples at {fs:g} Hz, found {n:.4g} ({o.repetitive_hz:g} Hz)",
                         where="${repetitive_hz}")
    return n, min(o.learning_half_taps, int(n) // 8)


def _lowest_cutoff(n: float, half: int, fs: float, f_rev: float) -> float:
    """The lowest Q cut-off whose FIR fits in the period (d_0 > p) and passes the
    fundamental (f_Q / 2 >= F)."""
    whole = int(np.floor(n + 1e-9))
    m_max = whole - 1 - half - 2  # one sample for the fractional delay, d_0 >= p + 1
    return max(HAMMING_WIDTH * fs / (2 * m_max), 2.0 * f_rev)


@dataclass(frozen=True)
class _Search:
    """One design's fixed parts: the options, the loops (their bases) and the limit."""

    o: RepetitiveOptions
    fs: float
    half: int
    bases: list[_Basis]
    design: _Basis

    @property
    def limit(self) -> float:
        return 1.0 - self.o.repetitive_margin

    @property
    def rule(self) -> str:
        return (f"|Q H (1 - k L T)| <= {self.limit:.3g} (margin "
                f"{self.o.repetitive_margin:g})")

    def trial(self, fq: float) -> tuple[RepetitiveFilters, _Eval]:
        f = _filters(fq, self.o, self.fs, self.design, self.half)
        return f, _evaluate(f, self.bases)

    def where(self, e: _Eval) -> str:
        k = int(np.argmax([p[0] for p in e.per_loop]))
        d = self.bases[k].loop
        return f"{e.worst:.3f} at {e.at_hz:.4g} Hz on {d.label} ({d.data})"


def _given(sr: _Search, low: float) -> tuple[RepetitiveFilters, _Eval, float]:
    """The cut-off asked for: checked, refused (exit 1) when the condition fails."""
    fq = float(sr.o.repetitive_q_cutoff_hz or 0.0)
    if not low <= fq < sr.fs / 2:
        raise InputError(f"expected a Q cut-off from {low:.4g} Hz (its FIR must fit in the "
                         f"period and pass the fundamental) to the Nyquist frequency "
                         f"{sr.fs / 2:g} Hz, found {fq:g} Hz", where="${repetitive_q_cutoff_hz}")
    f, e = sr.trial(fq)
    if e.worst > sr.limit:
        raise InfeasibleError(f"the repetitive controller's stability condition {sr.rule} "
                              f"fails with Q at {fq:g} Hz: {sr.where(e)}", where="repetitive",
                              hint="lower ${repetitive_q_cutoff_hz} (or leave it out: the "
                              "highest that meets it), or lower ${repetitive_gain}")
    return f, e, fq


def _auto(sr: _Search, low: float, top: float, why_top: str, notes: list[str]
          ) -> tuple[RepetitiveFilters, _Eval, float]:
    """The highest cut-off from ``top`` down that meets the condition: a geometric ladder,
    then bisection (in log) between the passing and the failing rung."""
    ladder = [x for x in top * Q_STEP ** np.arange(60) if x >= low] or [low]
    failed, why = None, ""
    for fq in ladder:
        f, e = sr.trial(float(fq))
        if e.worst <= sr.limit:
            break
        failed, why = float(fq), sr.where(e)
    else:
        raise InfeasibleError(f"no Q cut-off from {top:.4g} Hz down to {ladder[-1]:.4g} Hz "
                              f"meets the repetitive controller's stability condition "
                              f"{sr.rule} (at {ladder[-1]:.4g} Hz: {why})", where="repetitive",
                              hint="lower ${repetitive_gain} or the margin")
    lo = float(fq)
    if failed is None:
        notes.append(f"Q cut-off {lo:.4g} Hz: the top of the search ({why_top}) meets "
                     f"{sr.rule} on every plant")
        return f, e, lo
    for _ in range(Q_BISECTIONS):
        mid = float(np.sqrt(lo * failed))
        fm, em = sr.trial(mid)
        if em.worst <= sr.limit:
            lo, f, e = mid, fm, em
        else:
            failed, why = mid, sr.where(em)
    notes.append(f"Q cut-off {lo:.4g} Hz: the highest from {top:.4g} Hz ({why_top}) down that "
                 f"keeps {sr.rule} on every plant (above it: {why})")
    return f, e, lo


def _search_top(design: LoopData, fs: float) -> tuple[float, str]:
    """Where the automatic search starts: the designed loop's -3 dB bandwidth (above it L
    would have to amplify, which is where the inverse is least trustworthy), at most
    Q_TOP_FRACTION of the sample rate."""
    bw = bandwidth_hz(design.closed_loop, design.omega)
    cap = Q_TOP_FRACTION * fs
    if np.isfinite(bw) and bw < cap:
        return float(bw), (f"the -3 dB bandwidth of the designed loop on {design.label} "
                           f"({design.data})")
    return cap, f"{Q_TOP_FRACTION:g} of the sample rate"


def _passband_hz(f: RepetitiveFilters) -> float:
    """The highest frequency up to which |1 - Q| <= PASSBAND_TOLERANCE."""
    w = np.linspace(0.0, np.pi * f.sample_rate_hz, 20001)
    bad = np.flatnonzero(np.abs(1 - f.q_response(w)) > PASSBAND_TOLERANCE)
    return float(w[bad[0] - 1] / (2 * np.pi)) if bad.size and bad[0] > 0 else 0.0


def _period_note(f: RepetitiveFilters, fq: float) -> str:
    n = f.period_samples
    if np.asarray(f.interpolation_taps).size == 1:
        return f"period N = fs/F = {n:.6g} samples: an integer delay line"
    w = np.array([2 * np.pi * fq])
    mag = float(np.abs(f.interpolation_response(w))[0])
    return (f"period N = fs/F = {n:.6g} samples: {f.whole_samples - 1} whole samples and a "
            f"cubic Lagrange fractional delay of {n - f.whole_samples + 1:.4f} samples "
            f"(4 taps; |H| = {mag:.4f} at the Q cut-off, in the condition)")


def _frf_notes(loops: list[LoopData], e: _Eval) -> list[str]:
    out = []
    for d, (_, _, _, above) in zip(loops, e.per_loop, strict=True):
        if above is not None:
            out.append(f"{d.label}: FRF only, checked on its lines up to "
                       f"{d.top_rad_s / (2 * np.pi):.4g} Hz; above, |T| is taken as at most "
                       f"its largest measured value {np.max(np.abs(d.closed_loop)):.3g} (the "
                       f"FRF says nothing there): worst {above:.3f}")
    return out


def _record(f: RepetitiveFilters, fq: float, source: Literal["given", "auto"], e: _Eval,
            o: RepetitiveOptions, loops: list[LoopData], design: LoopData, notes: list[str]
            ) -> RepetitiveDesign:
    checks = [RepetitiveCheck(plant=d.label, data=d.data, worst=worst, worst_hz=at,
                              points=int(d.omega.size), up_to_hz=d.top_rad_s / (2 * np.pi),
                              above_band_bound=above,
                              passed=worst <= 1.0 - o.repetitive_margin)
              for d, (worst, at, _, above) in zip(loops, e.per_loop, strict=True)]
    return RepetitiveDesign(
        frequency_hz=o.repetitive_hz, period_samples=f.period_samples,
        delay_offset_samples=f.delay_offset,
        interpolation="none" if f.interpolation_taps.size == 1 else "lagrange3",
        interpolation_taps=[float(x) for x in f.interpolation_taps],
        q_cutoff_hz=fq, q_cutoff_from=source, q_passband_hz=_passband_hz(f),
        q_taps=[float(x) for x in f.q_taps], learning_gain=f.learning_gain,
        learning_lead_samples=f.learning_lead,
        learning_taps=[float(x) for x in f.learning_taps], learning_from=design.data,
        learning_plant=design.label, margin=o.repetitive_margin, worst_condition=e.worst,
        worst_hz=e.at_hz, checks=checks, memory_doubles=f.memory_doubles,
        notes=notes)


def design_repetitive(controller: Controller, plant: Plant | Sequence[Plant],
                      options: RepetitiveOptions | None = None, **kwargs: Any
                      ) -> RepetitiveResult:
    """A plug-in repetitive controller on a designed loop (module docstring).

    Parameters
    ----------
    controller : Controller
        The designed loop (``fts tune``'s PID with its DOB and feedforward, discrete blocks).
    plant : Plant or sequence of Plant
        Every plant the loop must work on; the learning filter comes from the first one's
        model (or its FRF with ``use_frf``, or when it has no model); the condition is
        checked on every plant's model and FRF.
    options : RepetitiveOptions, optional
        Keyword arguments override its fields (``repetitive_hz`` is required).
    **kwargs
        Fields of :class:`RepetitiveOptions` by name (e.g. ``repetitive_hz``, the period's
        fundamental in Hz); an unknown name is an ``InputError``.

    Returns
    -------
    RepetitiveResult
        ``artefact`` is ``controller`` with its ``repetitive`` record.

    Raises
    ------
    InputError
        A bad option, a period too short or too long, a controller without discrete blocks.
    InfeasibleError
        The stability condition with its margin cannot be met (at the Q cut-off given, or at
        any on the search ladder): the message names the plant, the data and the frequency.
    """
    known = {f.name for f in fields(RepetitiveOptions)}
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise InputError(f"unknown option {unknown[0]!r}", where="design_repetitive")
    if options is None and "repetitive_hz" not in kwargs:
        raise InputError("expected the revolution frequency", where="${repetitive_hz}")
    expect_artefact(controller, "controller")
    if options is not None:
        expect_instance(options, RepetitiveOptions, "options")
    o = checked_fields(replace(options, **kwargs) if options is not None
                       else RepetitiveOptions(**kwargs))
    _check_options(o)
    plants = expect_instances(plant, Plant, "plant")
    labels = [o.plant_labels[i] if o.plant_labels and i < len(o.plant_labels)
              else f"plant {i + 1}" for i in range(len(plants))]
    fs = _loop_blocks(controller)[0]
    n, half = _period(o, fs)
    loops = _loops(plants, labels, controller, o.repetitive_hz / 10)
    first = [d for d in loops if d.label == labels[0]]
    want = "frf" if o.use_frf or plants[0].model is None else "model"
    design = next((d for d in first if d.data == want), None)
    if design is None:
        raise InputError("${use_frf} given but the plant has no 'frf'", where=labels[0])
    notes: list[str] = []
    low = _lowest_cutoff(n, half, fs, o.repetitive_hz)
    template = _template(o, fs, half)
    bases = [_basis(d, template) for d in loops]
    sr = _Search(o, fs, half, bases, bases[loops.index(design)])
    source: Literal["given", "auto"] = "auto" if o.repetitive_q_cutoff_hz is None else "given"
    if source == "given":
        f, e, fq = _given(sr, low)
    else:
        top, why_top = _search_top(design, fs)
        f, e, fq = _auto(sr, low, max(top, low), why_top, notes)
    notes = [_period_note(f, fq), *notes, *_frf_notes(loops, e),
             "the condition is sufficient for stability with the designed loop stable (its "
             "design checked it); the correction is added to the reference of the feedback "
             "and the feedforward"]
    record = _record(f, fq, source, e, o, loops, design, notes)
    art = controller.model_copy(update={"repetitive": record})
    return RepetitiveResult(art, f, loops, [p[2] for p in e.per_loop])

