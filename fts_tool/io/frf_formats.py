"""Measured FRFs as instruments and scripts write them.

- **CSV** (any of , ; tab or whitespace, metadata lines above the header): a frequency column
  (``freq_hz``, ``f [Hz]``, ``Frequency (kHz)``, ``freq_rad_s``, ``w (rad/s)``) and either
  real/imaginary parts (``re``/``im``, ``Real``/``Imag``, ``H_re``/``H_im``) or magnitude and
  phase (``mag_db``, ``Magnitude (dB)``, ``|H| [um/V]``, ``Phase (deg)``, ``phase_rad``); an
  optional coherence (``coherence``, ``Coh``) and standard deviation (``sigma``, ``std``).
  The unit in a column's name is used: Hz, mHz, kHz, MHz (the prefix's case matters) or
  rad/s; dB or linear; deg or rad; a ratio unit such as ``um/V`` on the magnitude (or the real
  and imaginary parts) gives H's units.
  A name without a unit is read by convention (frequency in Hz, ``w``/``omega`` in rad/s,
  ``mag_db``/``phase_deg`` as named) where its values allow only one reading (a negative
  magnitude is in dB, one without 'dB' in its name and no negative value linear; a phase
  beyond 2 pi is in degrees); where they allow two, the error names the column and asks for
  its unit.
- **.npz / .mat**: a frequency array (``freq_hz``, ``f``, ``freq``, ``frequency``; ``w`` or
  ``omega`` in rad/s) and the response as one complex array (``H``, ``frf``, ``G``, ``h``),
  real and imaginary arrays (``re``/``im``) or ``mag_db``/``phase_deg`` (``mag``/``phase_rad``);
  shape (n,) for one channel, (n, outputs, inputs) or MATLAB's frd layout (outputs, inputs,
  n) for several; an optional ``coherence`` of the same shape.
- **Universal file format, dataset 58** (what modal and vibration analysers export; read with
  pyuff): every function record of type FRF (4) is one channel, named by its response and
  reference node and direction; coherence records (type 6) of the same channel are attached.

A one-channel file gives a :class:`~fts_tool.io.readers.FrfTable`, several channels a
:class:`FrfMatrix`. H is converted to SI from the units found (or given).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..units import SIGNAL_UNITS, parse_unit, si_unit, to_si

__all__ = ["FrfMatrix", "FrfLayout", "frf_layout", "frf_from_columns", "frf_from_arrays",
           "read_uff58", "is_frf_header"]


@dataclass(frozen=True)
class FrfMatrix:
    """Measured FRFs of several channels on common frequencies (Hz): ``h[k, o, i]`` is output
    ``o`` per input ``i`` at line ``k`` (SI); a channel not measured is NaN."""

    freq_hz: NDArray[np.float64]
    h: NDArray[np.complex128]
    coherence: NDArray[np.float64] | None = None
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    input_unit: str = "V"
    output_unit: str = "m"
    notes: tuple[str, ...] = field(default=())


_UNIT = re.compile(r"^(?P<base>.*?)\s*[\[(](?P<unit>[^\])]*)[\])]\s*$")
_FREQ = re.compile(r"^(f|freq\.?|frequency|frequenz|fr[eé]quence|freq_?hz|frequency_?hz)$")
_OMEGA = re.compile(r"^(w|omega|ω|angular frequency)$")
_RE = re.compile(r"^(re|real|real part|re\s*\(.*\)|real\s*\(.*\)|[a-z0-9]+_re|re_[a-z0-9]+)$")
_IM = re.compile(r"^(im|imag|imaginary|imaginary part|im\s*\(.*\)|imag\s*\(.*\)|"
                 r"[a-z0-9]+_im|im_[a-z0-9]+)$")
_MAG = re.compile(r"^(mag|magnitude|amplitude|amp|gain|abs|\|h\||\|.*\||mag_db|magnitude_db|"
                  r"[a-z0-9]+_mag|mag_[a-z0-9]+)$")
_PHASE = re.compile(r"^(phase|ph|phi|arg|angle|phase_deg|phase_rad|[a-z0-9]+_phase|"
                    r"phase_[a-z0-9]+)$")
_COH = re.compile(r"^(coh|coherence|gamma2|γ²|γ2|coh\.?|mscoh|coherence_?\w*)$")
_SIGMA = re.compile(r"^(sigma|std|stdev|std\.?\s*dev\.?|standard deviation)$")

_TAILS = {"hz": "Hz", "khz": "kHz", "rad_s": "rad/s", "rads": "rad/s", "db": "dB",
          "deg": "deg", "rad": "rad", "degrees": "deg"}


def _name_unit(name: str) -> tuple[str, str | None]:
    """(lowercase base name, unit text or None): ``Frequency (Hz)``, ``f [Hz]``, ``freq_hz``,
    ``freq_rad_s``, ``Magnitude (dB)``, ``mag_db``, ``|H| [um/V]``."""
    n = name.strip()
    m = _UNIT.match(n)
    if m and m.group("unit").strip():
        return m.group("base").strip().lower(), m.group("unit").strip()
    low = n.lower()
    for tail, unit in sorted(_TAILS.items(), key=lambda t: -len(t[0])):
        if low.endswith("_" + tail):
            return low[: -len(tail) - 1], unit
    return low, None


def is_frf_header(names: list[str]) -> bool:
    """The columns are a measured FRF's: a frequency column and either a response (re/im
    or magnitude/phase) or no input and output signal columns (then the FRF reader says
    what is missing).

    Parameters
    ----------
    names : list of str
        A CSV header's column names.

    Returns
    -------
    bool
        True when a column's base name is a frequency (``f``, ``freq_hz``, ``Frequency (Hz)``,
        ``w``/``omega``) and either :func:`frf_layout` finds the response columns or no column
        looks like a time series' ``t``/``time``/``u``/``y`` (possibly numbered or with a
        suffix). False without a frequency column. A layout error (e.g. a frequency column in
        V) is not raised here: it only makes the answer depend on the signal columns.
    """
    bases = [_name_unit(n)[0] for n in names]
    has_freq = any(_FREQ.match(b) or _OMEGA.match(b) for b in bases)
    if not has_freq:
        return False
    try:
        frf_layout(names, "")
        return True
    except InputError:
        pass
    signals = [b for b in bases if re.match(r"^(t|time|u|y)(\b|[ _\d])", b)]
    return not signals


@dataclass(frozen=True)
class FrfLayout:
    """Which columns hold what, and in which unit."""

    freq: int
    freq_scale: float  # to Hz
    kind: str  # "reim" or "magphase"
    a: int
    b: int
    mag: str | None  # "dB", "linear" or None (decided from the values)
    phase: str | None  # "deg", "rad" or None (decided from the values)
    ratio: tuple[str, str] | None  # (output, input) units named in the response's columns
    coherence: int | None
    sigma: int | None
    names: tuple[str, ...]


_HZ_PREFIXES = {"": 1.0, "m": 1e-3, "k": 1e3, "K": 1e3, "M": 1e6}


def _freq_scale(base: str, unit: str | None, name: str, where: str) -> float | None:
    if _OMEGA.match(base):
        if unit not in (None, "rad/s", "rad/sec"):
            raise InputError(f"column {name!r}: expected an angular frequency in rad/s, found "
                             f"the unit {unit!r}", where=where)
        return 1 / (2 * math.pi)
    if not _FREQ.match(base):
        return None
    if unit is None:
        return 1.0
    u = unit.replace(" ", "")
    if u.lower() in ("rad/s", "rad/sec", "rad_s", "rads"):
        return 1 / (2 * math.pi)
    # 'Hz' in any case, but the prefix keeps its case: m is milli and M mega (lowercasing the
    # whole unit read 'mHz' as MHz, 1e9 too large); k and K are both kilo
    if u[-2:].lower() == "hz" and u[:-2] in _HZ_PREFIXES:
        return _HZ_PREFIXES[u[:-2]]
    raise InputError(f"column {name!r}: expected a frequency unit (Hz, mHz, kHz, MHz or "
                     f"rad/s), found {unit!r}", where=where)


def _ratio(unit: str | None) -> tuple[str, str] | None:
    """(output, input) of a ratio unit such as ``um/V`` (None if it is not one we know)."""
    if not unit or "/" not in unit:
        return None
    out, _, inp = unit.strip("()[] ").rpartition("/")  # m/s^2/N: the last slash
    out = out.strip("()[] ")
    try:
        return parse_unit(out.strip(), like=SIGNAL_UNITS), parse_unit(inp.strip(),
                                                                       like=SIGNAL_UNITS)
    except InputError:
        return None


def _mag_unit(unit: str | None, base: str) -> str | None:
    if unit is not None:
        u = unit.lower().replace(" ", "")
        if u.startswith("db"):
            return "dB"
        return "linear"
    return "dB" if base.endswith("db") else None


def _phase_unit(unit: str | None, base: str, name: str, where: str) -> str | None:
    if unit is not None:
        u = unit.lower().replace(" ", "")
        if u in ("deg", "°", "degree", "degrees", "grad"):
            return "deg"
        if u in ("rad", "radian", "radians"):
            return "rad"
        raise InputError(f"column {name!r}: expected a phase in deg or rad, found the unit "
                         f"{unit!r}", where=where)
    if base.endswith("deg"):
        return "deg"
    if base.endswith("rad"):
        return "rad"
    return None


def _pick(names: list[str], pattern: re.Pattern[str]) -> int | None:
    for i, n in enumerate(names):
        base, _ = _name_unit(n)
        if pattern.match(base):
            return i
    return None


def frf_layout(names: list[str], where: str) -> FrfLayout:
    """The FRF columns among ``names`` (see the module docstring).

    The frequency column is the first whose base name is a frequency; the response is the
    first re/im pair if there is one, else the first magnitude/phase pair; coherence and
    standard deviation are the first matching columns, when present.

    Parameters
    ----------
    names : list of str
        A CSV header's column names, units in the names as written (``f [Hz]``, ``mag_db``).
    where : str
        Location put in front of an error message (the file).

    Returns
    -------
    FrfLayout
        Column indices into ``names`` and how to read them: the factor from the frequency
        column's unit to Hz, ``"reim"`` or ``"magphase"``, the magnitude's and phase's units
        when their names say them (None: decided from the values), the (output, input) units of
        a ratio unit such as ``um/V`` on the magnitude or real part, and the names.

    Raises
    ------
    InputError
        No frequency column, or no response columns beside it (naming what was found); a
        frequency column whose unit is not Hz, mHz, kHz, MHz or rad/s (a ``w``/``omega``
        column not in rad/s); a magnitude/phase layout whose phase column names a unit other than
        deg or rad.
    """
    freq, scale = None, None
    for i, n in enumerate(names):
        base, unit = _name_unit(n)
        s = _freq_scale(base, unit, n, where)
        if s is not None:
            freq, scale = i, s
            break
    if freq is None or scale is None:
        raise InputError("expected a frequency column (e.g. 'freq_hz', 'Frequency (Hz)', "
                         f"'w (rad/s)'); columns found: {', '.join(names)}", where=where)
    re_i, im_i = _pick(names, _RE), _pick(names, _IM)
    mag_i, ph_i = _pick(names, _MAG), _pick(names, _PHASE)
    coh, sig = _pick(names, _COH), _pick(names, _SIGMA)
    if re_i is not None and im_i is not None:
        ratio = _ratio(_name_unit(names[re_i])[1])
        return FrfLayout(freq, scale, "reim", re_i, im_i, None, None, ratio, coh, sig,
                         tuple(names))
    if mag_i is not None and ph_i is not None:
        mb, mu = _name_unit(names[mag_i])
        pb, pu = _name_unit(names[ph_i])
        return FrfLayout(freq, scale, "magphase", mag_i, ph_i, _mag_unit(mu, mb),
                         _phase_unit(pu, pb, names[ph_i], where), _ratio(mu), coh, sig,
                         tuple(names))
    raise InputError("expected the response as real and imaginary parts ('re', 'im') or as "
                     "magnitude and phase ('Magnitude (dB)', 'Phase (deg)') beside the "
                     f"frequency column; columns found: {', '.join(names)}", where=where)


def _magnitude(a: NDArray[np.float64], unit: str | None, name: str, where: str,
               notes: list[str]) -> NDArray[np.float64]:
    if unit == "dB":
        return 10 ** (a / 20)
    if unit == "linear":
        if np.any(a < 0):
            raise InputError(f"column {name!r}: a linear magnitude cannot be negative, found "
                             f"{a[a < 0][0]:g} (is it in dB?)", where=where)
        return a
    if np.any(a < 0):
        notes.append(f"column {name!r} (no unit) read in dB: it holds negative values")
        return 10 ** (a / 20)
    # instruments and scripts label dB; an unlabelled magnitude of positive values is linear
    notes.append(f"column {name!r} (no unit) read as a linear magnitude: no 'dB' in its name "
                 "and no negative value")
    return a


def _phase(a: NDArray[np.float64], unit: str | None, name: str, where: str,
           notes: list[str]) -> NDArray[np.float64]:
    if unit == "deg":
        return np.radians(a)
    if unit == "rad":
        return a
    top = float(np.max(np.abs(a)))
    if top > 2 * math.pi + 0.1:
        notes.append(f"column {name!r} (no unit) read in degrees: it reaches {top:.4g}")
        return np.radians(a)
    raise InputError(f"column {name!r}: expected its unit in the name, '(deg)' or '(rad)': "
                     f"its values (within +-{top:.3g}) could be either", where=where)


def _response_units(ratio: tuple[str, str] | None, input_unit: str | None,
                    output_unit: str | None, where: str, notes: list[str]
                    ) -> tuple[str, str, float]:
    """(input unit, output unit, factor to SI) of H."""
    out, inp = output_unit, input_unit
    if ratio is not None:
        for given, found, what in ((output_unit, ratio[0], "output"),
                                   (input_unit, ratio[1], "input")):
            if given is not None and parse_unit(given, like=SIGNAL_UNITS) != found:
                raise InputError(f"the response's columns declare the {what} unit "
                                 f"{found!r}, but {given!r} was given", where=where)
        out, inp = ratio
        notes.append(f"H's units taken from its column name: {out}/{inp}")
    if out is None or inp is None:
        # an analyser's "Magnitude (dB)" of Ch2/Ch1 is often V/V: say what is assumed
        notes.append(f"no unit of H named in the file: taken as {out or 'm'}/{inp or 'V'} "
                     "(${output_unit}, ${input_unit})")
    out, inp = out or "m", inp or "V"
    return si_unit(inp), si_unit(out), to_si(1.0, out) / to_si(1.0, inp)


def frf_from_columns(layout: FrfLayout, cols: dict[int, NDArray[np.float64]], where: str, *,
                     input_unit: str | None = None, output_unit: str | None = None
                     ) -> tuple[NDArray[np.float64], NDArray[np.complex128],
                                NDArray[np.float64] | None, NDArray[np.float64] | None,
                                str, str, list[str]]:
    """(freq_hz, H in SI, coherence, sigma in SI, input unit, output unit, notes) from the
    columns of ``layout`` (values by column index).

    A magnitude whose unit is not known from the names is read in dB when it has a negative
    value, else as linear; such a phase is read in degrees when it exceeds 2 pi + 0.1 in
    magnitude. A coherence column whose largest value is in (1, 100] is read in percent.

    Parameters
    ----------
    layout : FrfLayout
        The columns' roles and units, from :func:`frf_layout`.
    cols : dict of int to ndarray
        The values of (at least) the columns the layout uses, keyed by column index; each 1-D
        of the same length n (one entry per frequency line).
    where : str
        Location put in front of an error message (the file).
    input_unit, output_unit : str, optional
        Units of H's input and output as given by the caller; they must agree with a ratio
        unit named in the response's columns. None: the ratio unit if named, else V and m
        (with a note).

    Returns
    -------
    freq_hz : ndarray, shape (n,)
        Frequencies, Hz.
    h : ndarray of complex, shape (n,)
        The response in SI units (output SI unit per input SI unit).
    coherence : ndarray, shape (n,), or None
        Coherence as a fraction (not checked to lie in [0, 1] here); None without the column.
    sigma : ndarray, shape (n,), or None
        Standard deviation of H, converted by the same factor as H; None without the column.
    input_unit, output_unit : str
        SI units of H's input and output (e.g. ``"V"``, ``"m"``).
    notes : list of str
        What was assumed or converted (frequency unit, magnitude or phase reading, H's units).

    Raises
    ------
    InputError
        A linear magnitude with a negative value; a phase without a unit whose values (all
        within 2 pi + 0.1) could be degrees or radians; a given unit that is unknown or
        contradicts the ratio unit in the response's columns.
    """
    notes: list[str] = []
    names = layout.names
    f = cols[layout.freq] * layout.freq_scale
    if layout.freq_scale != 1.0:
        unit = "rad/s" if abs(layout.freq_scale - 1 / (2 * math.pi)) < 1e-12 else \
            f"x{layout.freq_scale:g} Hz"
        notes.append(f"frequencies of column {names[layout.freq]!r} converted from {unit} to "
                     "Hz")
    a, b = cols[layout.a], cols[layout.b]
    if layout.kind == "reim":
        h = a + 1j * b
    else:
        h = _magnitude(a, layout.mag, names[layout.a], where, notes) * np.exp(
            1j * _phase(b, layout.phase, names[layout.b], where, notes))
    inp, out, k = _response_units(layout.ratio, input_unit, output_unit, where, notes)
    coh = cols[layout.coherence] if layout.coherence is not None else None
    if coh is not None and np.nanmax(coh) > 1.0 + 1e-9 and np.nanmax(coh) <= 100.0:
        notes.append(f"column {names[layout.coherence]!r} read in percent")  # type: ignore[index]
        coh = coh / 100.0
    sig = cols[layout.sigma] * k if layout.sigma is not None else None
    return f, np.asarray(h * k, complex), coh, sig, inp, out, notes


_F_ARRAYS = ("freq_hz", "f_hz", "f", "freq", "frequency", "frequencies", "Freq", "F")
_W_ARRAYS = ("w", "omega", "freq_rad_s", "w_rad_s")
_H_ARRAYS = ("H", "h", "frf", "FRF", "G", "g", "response")


def _array(arrays: dict[str, Any], names: tuple[str, ...]) -> tuple[str, Any] | None:
    for n in names:
        if n in arrays:
            return n, arrays[n]
    return None


def frf_from_arrays(arrays: dict[str, Any], where: str) -> tuple[
        NDArray[np.float64], NDArray[np.complex128], NDArray[np.float64] | None,
        list[str]] | None:
    """(freq_hz, H of shape (n,) or (n, outputs, inputs), coherence, notes) from the arrays
    of an .npz/.mat file, or None when they hold no FRF (no frequency array).

    The frequency array is the first of ``freq_hz``, ``f_hz``, ``f``, ``freq``, ``frequency``,
    ``frequencies``, ``Freq``, ``F`` (Hz), else of ``w``, ``omega``, ``freq_rad_s``,
    ``w_rad_s`` (rad/s, converted to Hz), flattened. The response is the first of ``H``,
    ``h``, ``frf``, ``FRF``, ``G``, ``g``, ``response``, else ``re`` + ``im``, else
    ``mag_db`` + ``phase_deg``, else ``mag`` + ``phase_rad``. No unit is applied to H here.

    Parameters
    ----------
    arrays : dict of str to array_like
        The file's arrays by name.
    where : str
        Location put in front of an error message (the file).

    Returns
    -------
    tuple or None
        ``(freq_hz, h, coherence, notes)``: frequencies in Hz, shape (n,); H as complex, in the
        file's units, frequency first: (n,) or (n, outputs, inputs) (MATLAB's (outputs, inputs,
        n) moved; a single row or column squeezed to (n,)); the ``coherence`` array in the
        same layout and shape (float), or None; notes on conversions. None when no frequency
        array is present.

    Raises
    ------
    InputError
        The response array is not numeric (e.g. strings, booleans, objects); no response
        array is found beside the frequency array; the response or coherence has no axis with
        one value per frequency, or is 2-D with several channels (outputs or inputs: not
        said); the coherence's shape is not the response's.
    """
    notes: list[str] = []
    fa = _array(arrays, _F_ARRAYS)
    scale = 1.0
    if fa is None:
        fa = _array(arrays, _W_ARRAYS)
        scale = 1 / (2 * math.pi)
    if fa is None:
        return None
    f = np.asarray(fa[1], float).ravel() * scale
    if scale != 1.0:
        notes.append(f"frequencies of array {fa[0]!r} converted from rad/s to Hz")
    n = f.size
    ha = _array(arrays, _H_ARRAYS)
    hname = "re/im"
    if ha is not None:
        hname = ha[0]
        h = np.asarray(ha[1])
        if h.dtype.kind not in "fc" and h.dtype.kind not in "iu":
            raise InputError(f"array {ha[0]!r}: expected numbers, found {h.dtype}", where=where)
    elif "re" in arrays and "im" in arrays:
        h = np.asarray(arrays["re"], float) + 1j * np.asarray(arrays["im"], float)
    elif "mag_db" in arrays and "phase_deg" in arrays:
        hname = "mag_db/phase_deg"
        h = 10 ** (np.asarray(arrays["mag_db"], float) / 20) * np.exp(
            1j * np.radians(np.asarray(arrays["phase_deg"], float)))
    elif "mag" in arrays and "phase_rad" in arrays:
        hname = "mag/phase_rad"
        h = np.asarray(arrays["mag"], float) * np.exp(1j * np.asarray(arrays["phase_rad"],
                                                                        float))
    else:
        raise InputError(f"expected the response beside the frequency array {fa[0]!r}: a "
                         "complex array 'H' (or 'frf', 'G'), 're' and 'im', or 'mag_db' and "
                         f"'phase_deg'; arrays found: {', '.join(sorted(arrays))}", where=where)
    h = _frequency_first(np.asarray(h, complex), n, hname, where)
    coh = arrays.get("coherence")
    c = None if coh is None else _frequency_first(np.asarray(coh, float), n, "coherence",
                                                  where).real
    if c is not None and c.shape != h.shape:
        # a coherence per line beside a matrix (or the reverse) cannot be matched to channels
        raise InputError(f"array 'coherence': expected the shape of the response {h.shape} "
                         f"(frequency first), found {c.shape}", where=where)
    return f, h, c, notes


def _frequency_first(a: NDArray[Any], n: int, name: str, where: str) -> NDArray[Any]:
    """(n,) or (n, outputs, inputs), from (n,), (n, o, i), (o, i, n) or a 2-D single row or
    column."""
    a = np.squeeze(a) if a.ndim > 1 and a.size == n else a
    if a.ndim == 1 and a.size == n:
        return a
    if a.ndim == 3 and a.shape[0] == n:
        return a
    if a.ndim == 3 and a.shape[2] == n:
        return np.moveaxis(a, 2, 0)
    if a.ndim == 2 and n in a.shape:
        # several channels, but not whether they are outputs or inputs: the readers took
        # (n, m) on to an IndexError; ask for the 3-D layout that says it
        m = a.shape[1] if a.shape[0] == n else a.shape[0]
        raise InputError(f"array {name!r}: expected (n,), (n, outputs, inputs) or (outputs, "
                         f"inputs, n), found the 2-D shape {a.shape}, which does not say "
                         f"whether its {m} channels are outputs or inputs; save it as "
                         f"({n}, {m}, 1) for {m} outputs of one input or ({n}, 1, {m}) for "
                         f"one output of {m} inputs", where=where)
    raise InputError(f"array {name!r}: expected one value per frequency ({n}), as (n,), "
                     f"(n, outputs, inputs) or (outputs, inputs, n), found shape {a.shape}",
                     where=where)


_UFF_UNITS = {"m": "m", "mm": "mm", "um": "um", "µm": "um", "v": "V", "volt": "V", "n": "N",
              "a": "A", "rad": "rad", "mv": "mV"}


def read_uff58(path: str | os.PathLike[str]) -> tuple[
        NDArray[np.float64], dict[tuple[str, str], NDArray[np.complex128]],
        dict[tuple[str, str], NDArray[np.float64]], tuple[str, str] | None, list[str]]:
    """FRF records of a universal file (dataset 58): (freq_hz, H per (output, input) name,
    coherence per channel, (output, input) unit labels if the records name them, notes).

    Records of function type 4 are FRFs, type 6 coherences; others are skipped. A channel is
    named by node and direction, e.g. ``("3+Z", "1+X")`` for response node 3 in +Z per
    reference node 1 in +X. The records' abscissa is taken as Hz as stored (its unit label is
    not read).

    Parameters
    ----------
    path : str or os.PathLike
        The universal file (``.uff``/``.unv``), read with pyuff.

    Returns
    -------
    freq_hz : ndarray, shape (n,)
        The records' common abscissa (frequencies, Hz).
    frfs : dict of (str, str) to ndarray of complex, shape (n,)
        H of each (output, input) channel, in the file's units (not converted to SI).
    cohs : dict of (str, str) to ndarray, shape (n,)
        Magnitude of each coherence record, by channel (empty when there are none).
    units : tuple of (str, str) or None
        (output, input) units of the first FRF record whose ordinate and denominator labels
        are among those known (m, mm, um, V, mV, N, A, rad); None otherwise.
    notes : list of str
        How many FRF and coherence records were read.

    Raises
    ------
    InputError
        The file is not a readable universal file (or pyuff is not installed), holds no FRF
        record, or its records do not share their frequencies.
    """
    where = os.fspath(path)
    try:
        import pyuff
    except ImportError:  # pragma: no cover (a declared dependency)
        raise InputError("reading universal files needs the 'pyuff' package",
                         where=where) from None
    try:
        sets = pyuff.UFF(os.fspath(path)).read_sets()
    except Exception as err:  # pyuff raises many types on a malformed file
        raise InputError(f"cannot read the universal file ({err.__class__.__name__}: {err})",
                         where=where) from None
    if isinstance(sets, dict):
        sets = [sets]
    frfs: dict[tuple[str, str], NDArray[np.complex128]] = {}
    cohs: dict[tuple[str, str], NDArray[np.float64]] = {}
    freq: NDArray[np.float64] | None = None
    units: tuple[str, str] | None = None
    notes: list[str] = []
    for rec in sets:
        if int(rec.get("type", 0)) != 58:
            continue
        kind = int(rec.get("func_type", 0))
        if kind not in (4, 6):
            continue
        key = (f"{rec.get('rsp_node', 0)}{_dir(rec.get('rsp_dir', 0))}",
               f"{rec.get('ref_node', 0)}{_dir(rec.get('ref_dir', 0))}")
        x = np.asarray(rec["x"], float)
        if freq is None:
            freq = x
        elif x.size != freq.size or not np.allclose(x, freq, rtol=1e-9, atol=0):
            raise InputError("expected every FRF record on the same frequencies, found "
                             f"records with {freq.size} and {x.size} lines", where=where)
        data = np.asarray(rec["data"])
        if kind == 4:
            frfs[key] = data.astype(complex)
            units = units or _uff_units(rec)
        else:
            cohs[key] = np.abs(data).astype(float)
    if freq is None or not frfs:
        raise InputError("expected FRF records (dataset 58, function type 4) in the universal "
                         "file, found none", where=where)
    notes.append(f"universal file: {len(frfs)} FRF record(s)"
                 + (f", {len(cohs)} coherence record(s)" if cohs else ""))
    return freq, frfs, cohs, units, notes


def _dir(d: Any) -> str:
    names = {1: "+X", 2: "+Y", 3: "+Z", -1: "-X", -2: "-Y", -3: "-Z"}
    try:
        return names.get(int(d), "")
    except (TypeError, ValueError):
        return ""


def _uff_units(rec: dict[str, Any]) -> tuple[str, str] | None:
    out = str(rec.get("ordinate_axis_units_lab", "")).strip().lower()
    inp = str(rec.get("orddenom_axis_units_lab", "")).strip().lower()
    if out in _UFF_UNITS and inp in _UFF_UNITS:
        return _UFF_UNITS[out], _UFF_UNITS[inp]
    return None
