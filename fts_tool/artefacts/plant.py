"""The plant artefact ``fts.plant/3``: a parametric model and/or a measured FRF.

Units are SI; the signal units are declared in ``units`` (e.g. V -> m) and a field whose name
ends in ``_hz``, ``_s``, ``_kg`` or ``_n_per_m`` is in that unit.

Version 2 adds the zero-pole-gain form of a rational model (``model.zpk``: what every
evaluation uses when present; the polynomials of an identified model of order 20-40 span 70
decades and are kept for information only) and the identification record (``fit``: the lines
screened out, the order scan, the validation error, the modes with their standard deviations).
Version 3 adds the identification's structure scan, weighting, estimator and flags
(``fit``), and ``channels``: the models of a multi-input/multi-output plant, one per
(output, input) pair, with common poles when identified together. ``fts.plant/1`` and
``fts.plant/2`` files load unchanged (:mod:`~fts_tool.artefacts.legacy`).
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from .base import Artefact, Frozen

__all__ = ["SignalUnits", "TransferFunctionData", "Fts3Params", "fts3_coefficients", "ZpkData",
           "PlantModel", "FrfData", "ScreenedLines", "OrderScanRow", "ModeEstimate", "FitReport",
           "PhysicalParams", "Plant", "StructureRow", "Estimator", "PlantChannel"]


class SignalUnits(Frozen):
    """Units of a plant's input and output signals (SI, e.g. "V" and "m")."""

    input: str = "V"
    output: str = "m"

    @field_validator("input", "output")
    @classmethod
    def _known(cls, value: str) -> str:
        from ..errors import InputError
        from ..units import SIGNAL_UNITS, UNITS, parse_unit, si_unit

        try:
            canonical = parse_unit(value, like=SIGNAL_UNITS)
        except InputError:
            known = ", ".join(k for k, (b, _) in UNITS.items() if b == k and b in SIGNAL_UNITS)
            raise ValueError(f"expected an SI signal unit ({known})") from None
        if si_unit(canonical) != canonical:
            raise ValueError(f"expected an SI unit such as {si_unit(canonical)!r}, "
                             f"found {value!r} (artefacts store SI values)")
        return canonical


def _check_coefficients(values: list[float], name: str) -> list[float]:
    if len(values) == 0:
        raise ValueError(f"expected at least one {name} coefficient, found an empty list")
    return values


class TransferFunctionData(Frozen):
    """Continuous-time transfer function, coefficients in descending powers of s."""

    num: list[float]
    den: list[float]

    @field_validator("num")
    @classmethod
    def _num(cls, v: list[float]) -> list[float]:
        return _check_coefficients(v, "numerator")

    @field_validator("den")
    @classmethod
    def _den(cls, v: list[float]) -> list[float]:
        _check_coefficients(v, "denominator")
        if v[0] == 0.0:
            raise ValueError("expected a non-zero leading denominator coefficient, found 0")
        return v

    @model_validator(mode="after")
    def _proper(self) -> TransferFunctionData:
        num = list(self.num)
        while len(num) > 1 and num[0] == 0.0:
            num.pop(0)
        if len(num) > len(self.den):
            raise ValueError(f"expected a proper transfer function (numerator degree <= "
                             f"denominator degree {len(self.den) - 1}), found numerator degree "
                             f"{len(num) - 1}")
        return self


class Fts3Params(Frozen):
    """Parameters of the FTS paper's Eq. 8: eps*w0^2 / ((1 + tau s)(s^2 + 2 zeta w0 s + w0^2))."""

    gain: float = Field(description="static gain epsilon, output units per input unit")
    f0_hz: float = Field(gt=0)
    zeta: float = Field(ge=0)
    tau_s: float = Field(ge=0)

    @field_validator("gain")
    @classmethod
    def _nonzero(cls, v: float) -> float:
        if v == 0.0:
            raise ValueError("expected a non-zero gain, found 0")
        return v


def fts3_coefficients(p: Fts3Params) -> tuple[list[float], list[float]]:
    """num/den of the FTS paper's Eq. 8 in descending powers of s.

    G(s) = gain w0^2 / ((1 + tau s)(s^2 + 2 zeta w0 s + w0^2)) with w0 = 2 pi f0_hz; with
    ``tau_s = 0`` the first-order factor is left out (a second-order denominator).

    Parameters
    ----------
    p : Fts3Params
        Static gain (output per input unit), ``f0_hz`` (Hz), ``zeta`` and ``tau_s`` (s).

    Returns
    -------
    num : list of float
        ``[gain * w0**2]``.
    den : list of float
        Four coefficients (three with ``tau_s = 0``), s in rad/s.
    """
    w0 = 2.0 * math.pi * p.f0_hz
    second = [1.0, 2.0 * p.zeta * w0, w0 * w0]
    if p.tau_s > 0:
        den = [p.tau_s * second[0], p.tau_s * second[1] + second[0],
               p.tau_s * second[2] + second[1], second[2]]
    else:
        den = second
    return [p.gain * w0 * w0], den


def _conjugate_symmetric(re: list[float], im: list[float]) -> bool:
    """Every complex root has its conjugate (to a relative 1e-9): a real polynomial."""
    upper = sorted((r, i) for r, i in zip(re, im, strict=True) if i > 0)
    lower = sorted((r, -i) for r, i in zip(re, im, strict=True) if i < 0)
    return len(upper) == len(lower) and all(
        math.isclose(a[0], b[0], rel_tol=1e-9, abs_tol=1e-12 * max(1.0, abs(a[1])))
        and math.isclose(a[1], b[1], rel_tol=1e-9) for a, b in zip(upper, lower, strict=True))


class ZpkData(Frozen):
    """k prod(s - z_i) / prod(s - p_i): zeros and poles in rad/s (complex ones in conjugate
    pairs), gain k in output per input units times (rad/s)^(poles - zeros)."""

    zeros_re: list[float] = Field(default_factory=list)
    zeros_im: list[float] = Field(default_factory=list)
    poles_re: list[float]
    poles_im: list[float]
    gain: float

    @model_validator(mode="after")
    def _pairs(self) -> ZpkData:
        for name in ("zeros", "poles"):
            re, im = getattr(self, f"{name}_re"), getattr(self, f"{name}_im")
            if len(re) != len(im):
                raise ValueError(f"expected '{name}_re' and '{name}_im' of equal length, found "
                                 f"{len(re)} and {len(im)}")
            if not _conjugate_symmetric(re, im):
                raise ValueError(f"expected the {name} in conjugate pairs (a real system)")
        if len(self.zeros_re) > len(self.poles_re):
            raise ValueError(f"expected no more zeros than poles, found {len(self.zeros_re)} > "
                             f"{len(self.poles_re)}")
        if self.gain == 0.0:
            raise ValueError("expected a non-zero gain, found 0")
        return self

    def polynomials(self) -> tuple[list[float], list[float]]:
        """num/den in descending powers of s (for information: exact only at low order)."""
        import numpy as np

        z = np.asarray(self.zeros_re) + 1j * np.asarray(self.zeros_im)
        p = np.asarray(self.poles_re) + 1j * np.asarray(self.poles_im)
        num = (self.gain * np.real(np.poly(z))) if z.size else np.array([self.gain])
        den = np.real(np.poly(p)) if p.size else np.ones(1)
        return [float(x) for x in num], [float(x) for x in den]


MAX_MODEL_POLES = 60  # as identify's order cap (fts_tool.ident.select.MAX_POLES)


class PlantModel(Frozen):
    """A parametric plant model: rational transfer function (optionally Eq. 8, optionally in
    zero-pole-gain form) plus pure delay."""

    # params first: with an invalid 'params' the first error reported is about them
    structure: Literal["rational", "fts3"] = "rational"
    params: Fts3Params | None = None
    num: list[float] = Field(default_factory=list)
    den: list[float] = Field(default_factory=list)
    zpk: ZpkData | None = Field(default=None, description="the form every evaluation uses "
                                "when present; num/den are then for information")
    delay_s: float = Field(default=0.0, ge=0)
    hold_delay_s: float = Field(default=0.0, ge=0, description="the part of delay_s that is "
                                "the zero-order hold of the data it was identified from (half "
                                "a sample); a sampled loop replaces it by its own exact hold")

    @model_validator(mode="before")
    @classmethod
    def _derive(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("zpk") is not None and not data.get("den"):
            z = data["zpk"]
            try:
                zz = z if isinstance(z, ZpkData) else ZpkData.model_validate(z)
            except ValidationError:
                return data  # reported at model.zpk.<field>
            num, den = zz.polynomials()
            data = {**data, "num": num, "den": den}
        if isinstance(data, dict) and data.get("structure") == "fts3":
            params = data.get("params")
            if params is None:
                raise ValueError("structure 'fts3' needs 'params' {gain, f0_hz, zeta, tau_s}")
            try:
                p = params if isinstance(params, Fts3Params) else Fts3Params.model_validate(params)
            except ValidationError:
                return data  # field validation reports the error at model.params.<field>
            num, den = fts3_coefficients(p)
            for key, derived in (("num", num), ("den", den)):
                given = data.get(key)
                if given is not None and not _close(given, derived):
                    raise ValueError(f"'{key}' {given} contradicts 'params', which give {derived}; "
                                     f"drop '{key}' to derive it")
            data = {**data, "num": num, "den": den}
        return data

    @model_validator(mode="after")
    def _tf(self) -> PlantModel:
        TransferFunctionData(num=self.num, den=self.den)
        if len(self.den) - 1 > MAX_MODEL_POLES:
            raise ValueError(f"expected at most {MAX_MODEL_POLES} poles (the largest model fts "
                             f"fits or designs for), found {len(self.den) - 1}")
        if self.hold_delay_s > self.delay_s * (1 + 1e-12):
            raise ValueError(f"'hold_delay_s' {self.hold_delay_s} is part of 'delay_s' "
                             f"{self.delay_s}, so cannot exceed it")
        if self.structure == "rational" and self.params is not None:
            raise ValueError("'params' is only used with structure 'fts3'")
        if self.zpk is not None:
            if self.structure != "rational":
                raise ValueError("'zpk' is only used with structure 'rational'")
            if len(self.den) - 1 != len(self.zpk.poles_re):
                raise ValueError(f"'den' (degree {len(self.den) - 1}) contradicts 'zpk' "
                                 f"({len(self.zpk.poles_re)} poles); drop 'num'/'den' to "
                                 "derive them")
        return self


def _close(a: Any, b: list[float]) -> bool:
    try:
        return len(a) == len(b) and all(math.isclose(float(x), y, rel_tol=1e-6, abs_tol=0.0)
                                        for x, y in zip(a, b, strict=True))
    except (TypeError, ValueError):
        return False


class FrfData(Frozen):
    """A measured frequency response, one complex value per frequency."""

    freq_hz: list[float]
    re: list[float]
    im: list[float]
    coherence: list[float] | None = None

    @model_validator(mode="after")
    def _shape(self) -> FrfData:
        n = len(self.freq_hz)
        if n < 2:
            raise ValueError(f"expected at least 2 frequencies, found {n}")
        for name in ("re", "im", "coherence"):
            values = getattr(self, name)
            if values is not None and len(values) != n:
                raise ValueError(f"expected '{name}' of length {n} (as freq_hz), "
                                 f"found {len(values)}")
        if any(f <= 0 for f in self.freq_hz):
            raise ValueError("expected positive frequencies in freq_hz")
        if any(b <= a for a, b in zip(self.freq_hz, self.freq_hz[1:], strict=False)):
            raise ValueError("expected strictly increasing freq_hz")
        if self.coherence is not None and any(not 0 <= c <= 1 for c in self.coherence):
            raise ValueError("expected coherence values in [0, 1]")
        return self


class ScreenedLines(Frozen):
    """Lines of the data left out of the fit, and why."""

    reason: str
    count: int = Field(ge=0)
    freq_hz: list[float] = Field(default_factory=list, description="the first 100 of them")


class OrderScanRow(Frozen):
    """One order tried by the automatic order choice: its NRMSE on the lines it was fitted
    to and on the held-out lines, both unweighted."""

    poles: int
    zeros: int
    fit_nrmse: float
    validation_nrmse: float
    delay_s: float = Field(default=0.0, ge=0)


class StructureRow(Frozen):
    """One model structure and weighting tried by identify's default, with its held-out
    (unweighted) NRMSE and parameter count."""

    structure: Literal["fts3", "rational"]
    weighting: Literal["none", "noise", "coherence", "variance"]
    poles: int
    zeros: int
    delay_s: float = Field(ge=0)
    parameters: int
    validation_nrmse: float
    chosen: bool = False


class Estimator(Frozen):
    """How the FRF was estimated from a time series (or that it was read as measured)."""

    method: Literal["periodic", "one-period", "sweep-ratio", "h1-welch", "measured-frf",
                    "mimo-periodic", "mimo-h1-welch"]
    resolution_hz: float = Field(gt=0, description="the estimate's line spacing")
    averages: int = Field(ge=1, description="periods, Welch segments or merged lines")
    description: str = ""


class ModeEstimate(Frozen):
    """A complex pole pair as a mode: natural frequency and damping ratio with 1-sigma std
    (from the parameter covariance of the weighted fit)."""

    f_hz: float
    zeta: float
    f_std_hz: float | None = None
    zeta_std: float | None = None


class FitReport(Frozen):
    """Quality of an identified model (``nrmse`` over every line the fit used)."""

    nrmse: float
    fmin_hz: float
    fmax_hz: float
    sample_rate_hz: float | None = Field(default=None, gt=0, description="rate of the time "
                                         "series it was identified from (None for an FRF)")
    param_std: dict[str, float] = Field(default_factory=dict)
    max_mag_error_db: float | None = None
    max_phase_error_deg: float | None = None
    coherence_min: float | None = None
    method: str | None = None
    warnings: list[str] = Field(default_factory=list)
    lines_used: int | None = None
    nrmse_coherent: float | None = Field(default=None, description="NRMSE over the lines "
                                         "with coherence >= 0.9 only")
    validation_nrmse: float | None = None
    validation: str | None = Field(default=None, description="what the validation error "
                                   "was computed on")
    screened: list[ScreenedLines] = Field(default_factory=list)
    order_scan: list[OrderScanRow] = Field(default_factory=list)
    modes: list[ModeEstimate] = Field(default_factory=list)
    model_mag_std_db: list[float] | None = Field(default=None, description="1-sigma of the "
                                                 "model magnitude at each frf line, dB")
    notes: list[str] = Field(default_factory=list)
    structure_scan: list[StructureRow] = Field(default_factory=list)
    weighting: Literal["none", "noise", "coherence", "variance"] | None = Field(
        default=None, description="the weighting of the fit written")
    estimator: Estimator | None = None
    validation_noise_nrmse: float | None = Field(default=None, description="the held-out "
                                                 "NRMSE the data's own noise accounts for")
    max_validation_error: float | None = Field(default=None, gt=0, description="the limit "
                                               "on validation_nrmse the model was held to")
    flags: list[str] = Field(default_factory=list, description="why the model is not "
                             "validated (empty: it is)")


class PhysicalParams(Frozen):
    """Single-DOF positioner of the IFF paper, Sec. 2 (Eqs. 1-8)."""

    mass_kg: float = Field(gt=0)
    flexure_stiffness_n_per_m: float = Field(gt=0)
    actuator_stiffness_n_per_m: float = Field(gt=0)
    damping_n_s_per_m: float = Field(ge=0)


class PlantChannel(Frozen):
    """One (output, input) channel of a multi-channel plant: its model, measured FRF and
    identification record, in the units of that output and input."""

    output: str = Field(description="the output's name (e.g. its column)")
    input: str = Field(description="the input's name")
    units: SignalUnits = Field(default_factory=SignalUnits)
    model: PlantModel | None = None
    frf: FrfData | None = None
    fit: FitReport | None = None

    @model_validator(mode="after")
    def _something(self) -> PlantChannel:
        if self.model is None and self.frf is None:
            raise ValueError("expected a 'model' or an 'frf' in the channel, found neither")
        return self


class Plant(Artefact):
    """``fts.plant/3``: a plant model and/or a measured FRF; or, with ``channels``, the
    channels of a multi-input/multi-output plant (one of which a design takes)."""

    schema_: Literal["fts.plant/3"] = Field("fts.plant/3", alias="schema")
    units: SignalUnits = Field(default_factory=SignalUnits)
    model: PlantModel | None = None
    frf: FrfData | None = None
    force_model: PlantModel | None = None
    physical: PhysicalParams | None = None
    fit: FitReport | None = None
    channels: list[PlantChannel] = Field(default_factory=list, description="a multi-channel "
                                         "plant's channels (then 'model' and 'frf' are unset)")

    @model_validator(mode="before")
    @classmethod
    def _physical_units(cls, data: Any) -> Any:
        """A physical plant's signals are the piezo expansion and the displacement: both in m
        unless the file says otherwise (and then it is refused below)."""
        if isinstance(data, dict) and data.get("physical") is not None:
            units = data.get("units")
            if units is None or isinstance(units, dict):
                data = {**data, "units": {"input": "m", "output": "m", **(units or {})}}
        return data

    def channel(self, spec: str) -> Plant:
        """The single-channel plant of one channel of a multi-channel plant.

        Parameters
        ----------
        spec : str
            ``OUT,IN``: the output and input names (``y2,u1``) or 1-based numbers
            (``2,1``).

        Returns
        -------
        Plant
            The channel's model, FRF and identification record, its ``fit.notes`` saying
            which channel of how many it is.

        Raises
        ------
        InputError
            The plant has no channels, or none by that name.
        """
        from ..errors import InputError

        if not self.channels:
            raise InputError("the plant has one channel: there is none to choose",
                             where="${channel}")
        outs = tuple(dict.fromkeys(c.output for c in self.channels))
        ins = tuple(dict.fromkeys(c.input for c in self.channels))
        parts = [x.strip() for x in spec.split(",")]
        if len(parts) != 2:
            raise InputError(f"expected a channel as OUTPUT,INPUT (e.g. 'y1,u2' or '1,2'), "
                             f"found {spec!r}", where="${channel}")

        def pick(p: str, names: tuple[str, ...], what: str) -> str:
            if p in names:
                return p
            if p.isdigit() and 1 <= int(p) <= len(names):
                return names[int(p) - 1]
            raise InputError(f"no {what} {p!r}; the plant's {what}s are {', '.join(names)} "
                             f"(or 1 to {len(names)})", where="${channel}")

        o, i = pick(parts[0], outs, "output"), pick(parts[1], ins, "input")
        ch = next((c for c in self.channels if c.output == o and c.input == i), None)
        if ch is None:
            raise InputError(f"the plant has no channel {o} <- {i}", where="${channel}")
        fit = ch.fit
        if fit is not None:
            fit = fit.model_copy(update={"notes": [
                *fit.notes, f"channel {o} <- {i} of a {len(outs)}x{len(ins)} plant "
                "identified with common poles"]})
        return Plant(units=ch.units, model=ch.model, frf=ch.frf, fit=fit,
                     provenance=self.provenance)

    @model_validator(mode="after")
    def _something(self) -> Plant:
        if self.channels:
            if self.model is not None or self.frf is not None or self.physical is not None \
                    or self.force_model is not None:
                raise ValueError("a plant with 'channels' keeps its models there: expected no "
                                 "'model', 'frf', 'force_model' or 'physical' beside them")
            pairs = [(c.output, c.input) for c in self.channels]
            if len(set(pairs)) != len(pairs):
                raise ValueError("expected each (output, input) channel once, found a "
                                 "repeated one")
            return self
        if self.model is None and self.frf is None and self.physical is None:
            raise ValueError("expected at least one of 'model', 'frf' or 'physical', found none")
        if self.physical is not None:
            # Sec. 2 of the IFF paper: the input is the unconstrained piezo expansion delta and
            # the output the displacement d, both lengths (a voltage input would need the
            # actuator's m/V, which the model does not have)
            for name, what in (("input", "the piezo expansion"), ("output", "the displacement")):
                found = getattr(self.units, name)
                if found != "m":
                    raise ValueError(f"field 'units.{name}': expected 'm' for a 'physical' "
                                     f"plant (its {name} is {what}), found {found!r}")
        return self
