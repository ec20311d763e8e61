"""Integral force feedback with feed-through beta and structured PI tracking (IFF paper).

Loop structure (Teo, Russell, Aphale & Fleming 2014, Figs. 3 and 6). The actuator command v
(the unconstrained expansion delta for a physical plant, or a voltage for identified models) is

    v = C_d2 (u - F_s - beta v),   C_d2 = K_d2 / ((g_inf + beta) s)          (Eq. 15)

with F_s = G_f v the collocated force and g_inf = G_f(inf) (= K_a for the physical model of
Sec. 2). Equivalently v = C_hat (u - F_s) with C_hat = C_d2/(1 + beta C_d2) (Eq. 18). The
tracking controller C_t drives u from the position error r - d, with d = G_d v.

The damping-loop characteristic polynomial is s D_f (g_inf + beta) + K (N_f + beta D_f); for the
single-DOF model it is the cubic of Eq. 27, whose real root is the extra pole p that the
structured PI of Eq. 27 cancels. The plant models live in :mod:`fts_tool.lti.iff`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, cast

import numpy as np
from numpy.typing import NDArray

from .._args import expect_instance, finite_number
from ..artefacts import (
    Controller,
    IffClassical,
    IffClosedForm,
    IffDesign,
    IffNumerical,
    IffSpecs,
    IntegralComparison,
    Plant,
    Predicted,
    TrackingDesign,
    TransferFunctionData,
)
from ..errors import InfeasibleError, InputError, InputTypeError
from ..lti import (
    METHODS,
    DTf,
    ForceLoopPlant,
    Margins,
    PlantView,
    Tf,
    bandwidth_hz,
    closed_loop_den,
    damped_plant,
    damping_loop_poles,
    damping_loop_poles_batch,
    discretize,
    first_mode_damping,
    frequency_grid,
    loop_margins,
    poly_add,
    tustin_dtf,
)
from ..notices import records_warnings
from ..systems import force_loop_plant
from .blocks import discretize_blocks
from .design import BACK_OFF
from .iff_closed_form import (
    beta_for_damping,
    ciff_closed_form,
    extra_pole_cardano,
    oiff_closed_form,
)

__all__ = ["IffResult", "max_damping_gain", "tune_iff"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class IffResult:
    """Result of :func:`tune_iff`: the controller artefact and the loops behind it.

    Attributes
    ----------
    artefact : Controller
    plant : ForceLoopPlant
        Position and force channels.
    damped : Tf
        u -> d with the damping loop closed (the tracking loop's plant).
    margins : Margins
        Of the tracking loop C_t * damped.
    omega : (n,) ndarray, rad/s
        Grid of the tracking-loop analysis.
    """

    artefact: Controller
    plant: ForceLoopPlant
    damped: Tf
    margins: Margins
    omega: Array

    def loop(self) -> NDArray[np.complex128]:
        """Tracking loop C_t(j omega) * damped(j omega)."""
        c = Tf(np.asarray(self.artefact.feedback.num), np.asarray(self.artefact.feedback.den))
        return (c * self.damped).response(self.omega)


def max_damping_gain(plant: ForceLoopPlant, beta: float) -> tuple[float, float]:
    """Root-locus optimum: the gain K maximising the damping of the first mode of the damping
    loop, for a given beta. Returns (K, damping).

    K is first searched on 241 log-spaced gains from 1e-3 to 1e3 times w_n =
    |D_f(0)/d_0|^(1/n), d_0 the leading coefficient of the force channel's denominator of
    degree n (the geometric mean of the magnitudes of its poles: the natural frequency for
    one mode, the geometric mean of the natural frequencies for several), then refined by a
    bounded scalar search between the neighbours of the best grid gain.

    Parameters
    ----------
    plant : ForceLoopPlant
        The position and collocated force channels.
    beta : float
        The damping loop's feed-through beta (units of the force channel's gain, e.g. N/m
        for the physical model).

    Returns
    -------
    K : float
        The damping gain of maximum first-mode damping, rad/s.
    damping : float
        That damping zeta of the first mode (:func:`fts_tool.lti.first_mode_damping`).
    """
    from scipy.optimize import minimize_scalar

    df = plant.force.den
    # the geometric mean of |poles| (n-th root of their product), a frequency that scales K;
    # the square root was the product of the natural frequencies for several modes, rad^m/s^m,
    # which put the grid decades above the optimum at kHz modes
    wn = abs(df[-1] / df[0]) ** (1.0 / (df.size - 1))
    grid = wn * np.geomspace(1e-3, 1e3, 241)
    vals = [first_mode_damping(p) for p in damping_loop_poles_batch(plant, grid, beta)]
    i = int(np.argmax(vals))
    lo, hi = np.log(grid[max(i - 1, 0)]), np.log(grid[min(i + 1, grid.size - 1)])
    res = minimize_scalar(lambda lk: -first_mode_damping(damping_loop_poles(plant, math.exp(lk),
                                                                            beta)),
                          bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    k = math.exp(float(res.x))
    return k, first_mode_damping(damping_loop_poles(plant, k, beta))


def _refine_beta(fp: ForceLoopPlant, damping: float, beta_lo: float
                 ) -> tuple[float, float, float]:
    """beta in (beta_lo, 0) whose root-locus maximum damping equals the target."""
    from scipy.optimize import brentq

    def gap(b: float) -> float:
        return max_damping_gain(fp, b)[1] - damping

    lo = beta_lo * (1 - 1e-6)
    if gap(lo) < 0:
        raise InfeasibleError(f"damping {damping} is not reachable with beta > {beta_lo:.4g}",
                              where="${damping}")
    b = float(brentq(gap, lo, 0.0, xtol=1e-12 * abs(beta_lo)))
    k, z = max_damping_gain(fp, b)
    return b, k, z


def _max_gain_for_margins(ct_unit: Tf, damped: Tf, omega: Array, pm_deg: float,
                          gm_db: float, unit_response: Callable[[Array], CArray] | None = None
                          ) -> tuple[float, Margins]:
    """Largest gain k of k*ct_unit meeting PM >= pm_deg and GM >= gm_db (bisection in log k;
    both margins fall monotonically with k for these type-1 loops). ``unit_response``: the
    loop at k = 1 on ``omega`` when it is not ct_unit * damped (the sampled loop)."""
    def loop_unit(w: Array) -> NDArray[np.complex128]:
        if unit_response is not None:
            return unit_response(w)
        return ct_unit.response(w) * damped.response(w)

    def ok(k: float) -> tuple[bool, Margins]:
        m = loop_margins(lambda w: k * loop_unit(w), omega)
        # a hair inside both margins (as the PID designs, design.BACK_OFF), so that a re-check
        # on another grid does not find the touching design short by rounding
        good = m.min_phase_margin_deg >= pm_deg + BACK_OFF["phase_margin_deg"] and \
            (not np.isfinite(m.gain_margin)
             or m.gain_margin_db >= gm_db + 20 * np.log10(1 + BACK_OFF["gain_margin"]))
        return good, m

    # scale: the gain that puts |L| = 1 at the damped plant's corner
    mag = np.abs(damped.response(omega))
    w_ref = omega[np.argmin(np.abs(mag - 0.5 * abs(damped.response(omega[:1])[0])))]
    k0 = 1.0 / abs(loop_unit(np.array([w_ref]))[0])
    lo, hi = k0 * 1e-6, k0 * 1e3
    good_lo, best = ok(lo)
    if not good_lo:
        raise InfeasibleError(f"no tracking gain meets PM >= {pm_deg:g} deg and GM >= "
                              f"{gm_db:g} dB", where="tracking", hint="relax the margins")
    if ok(hi)[0]:
        raise InfeasibleError("the tracking gain is not limited by the margins", where="tracking")
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        good, m = ok(mid)
        if good:
            lo, best = mid, m
        else:
            hi = mid
        if hi / lo < 1 + 1e-9:
            break
    return lo, best


def _sampled_gain(pi_unit: Tf, damped: Tf, omega: Array, specs: IffSpecs, prewarp_hz: float
                  ) -> tuple[float, Margins, float]:
    """The tracking gain on the loop that runs: the discrete PI block (pre-warped at the
    crossover) on the ZOH equivalent of the damped plant (the damping loop is analog, as in
    the paper), below the Nyquist frequency. The pre-warp follows the crossover (twice)."""
    fs = specs.sample_rate_hz
    view = PlantView.of_model(damped, fs)
    ws = view.grid(float(omega[0]) / (2 * np.pi), 0.999 * fs / 2, 4000, per_mode=1500)
    plant = view.response(ws)
    kt2, m = 0.0, None
    for _ in range(2):
        block = (tustin_dtf(pi_unit, fs, prewarp_hz) if specs.discretization == "tustin"
                 else discretize(pi_unit, fs, "zoh"))
        on_grid = block.response(ws) * plant

        def unit(w: Array, block: DTf = block, on_grid: CArray = on_grid) -> CArray:
            if w is ws:
                return on_grid
            return np.asarray(block.response(w) * view.response(w))

        kt2, m = _max_gain_for_margins(pi_unit, damped, ws, specs.phase_margin_deg,
                                       specs.gain_margin_db, unit)
        if np.isfinite(m.pm_frequency_hz):
            prewarp_hz = float(m.pm_frequency_hz)
    assert m is not None
    return kt2, m, prewarp_hz


def _validate(damping: float, phase_margin_deg: float, gain_margin_db: float,
              sample_rate_hz: float, discretization: str) -> None:
    checks = [
        (0.0 < damping < 1.0, "damping",
         f"expected a target damping ratio in (0, 1), found {damping}"),
        (0.0 < phase_margin_deg < 90.0, "phase_margin_deg",
         f"expected a phase margin in (0, 90) deg, found {phase_margin_deg}"),
        (0.0 < gain_margin_db < np.inf, "gain_margin_db",
         f"expected a positive gain margin in dB, found {gain_margin_db}"),
        (0.0 < sample_rate_hz < np.inf, "sample_rate_hz",
         f"expected a positive, finite sample rate, found {sample_rate_hz} Hz"),
        (discretization in METHODS, "discretization",
         f"unknown discretisation {discretization!r}; expected one of: {', '.join(METHODS)}"),
    ]
    for ok, name, message in checks:
        if not ok:
            raise InputError(message, where="${" + name + "}")


@dataclass(frozen=True)
class _DampingLoop:
    beta: float
    gain: float
    classical: IffClassical
    closed_form: IffClosedForm | None
    numerical: IffNumerical | None


def _classical(fp: ForceLoopPlant) -> tuple[IffClassical, dict[str, float], float]:
    """Classical IFF (beta = 0): Eqs. 11-12 and the numerical root-locus optimum.

    Eqs. 11-12 neglect the structural damping c_f; without it they are the root-locus optimum
    exactly (tests/tuning/test_iff.py::test_eq11_is_the_root_locus_optimum_without_c_f). The
    record keeps the closed form (the paper's design); the root-locus optimum of the model, c_f
    included, is returned as the reachable maximum.
    """
    g_inf = fp.force_hf_gain
    k_num, z_num = max_damping_gain(fp, 0.0)
    if fp.physical is None:
        return IffClassical(gain=k_num, damping_max=z_num, integrator_gain=k_num / g_inf), {}, \
            z_num
    cf = ciff_closed_form(fp.physical)
    rec = IffClassical(gain=cf["gain"], damping_max=cf["damping_max"],
                       integrator_gain=cf["gain"] / g_inf)
    closed = {"ciff_gain": cf["gain"], "ciff_damping_max": cf["damping_max"],
              "ciff_gain_numerical": k_num, "ciff_damping_numerical": z_num}
    return rec, closed, z_num


def _damping_loop(fp: ForceLoopPlant, damping: float, classical: bool,
                  beta: float | None) -> _DampingLoop:
    """beta and K_d2 (Eqs. 13-17, numerically refined), or the classical loop."""
    rec, closed, z_c = _classical(fp)
    if classical:
        return _DampingLoop(0.0, rec.gain, rec, IffClosedForm(**closed) if closed else None,
                            None)
    beta_lo = -fp.force_dc_gain  # K_a (v - 1) < beta < 0 (physical); -G_f(0) < beta in general
    if beta is None and damping <= z_c:
        raise InputError(f"damping {damping} is reachable by classical IFF (its root-locus "
                         f"optimum on this model is zeta = {z_c:.4f}); OIFF is for more "
                         "(beta < 0)", where="${damping}",
                         hint="use the classical loop (${classical})")
    beta_cf = beta if beta is not None else (
        beta_for_damping(fp.physical, damping) if fp.physical is not None else None)
    if beta_cf is not None and not beta_lo < beta_cf < 0:
        raise InputError(f"expected beta in ({beta_lo:.4g}, 0) (K_a(v-1) < beta < 0), found "
                         f"{beta_cf:.4g}", where="${beta}" if beta is not None else "${damping}")
    b_num, k_num, z_num = _refine_beta(fp, damping, beta_lo) if beta is None else \
        (beta, *max_damping_gain(fp, beta))
    numerical = IffNumerical(beta=b_num, gain=k_num, damping=z_num)
    if fp.physical is None or beta_cf is None:
        return _DampingLoop(b_num, k_num, rec, None, numerical)
    oc = oiff_closed_form(fp.physical, beta_cf)
    z_cf = first_mode_damping(damping_loop_poles(fp, oc["gain"], beta_cf))
    closed.update(beta=beta_cf, gain=oc["gain"], zero_rad_s=oc["zero_rad_s"],
                  damping_max=oc["damping_max"], damping_of_poles=z_cf)
    # use the closed form where it is accurate (it is the paper's design), else refine
    if beta is not None or abs(z_cf - damping) <= 0.005:
        return _DampingLoop(beta_cf, oc["gain"], rec, IffClosedForm(**closed), numerical)
    return _DampingLoop(b_num, k_num, rec, IffClosedForm(**closed), numerical)


def _fin(x: float | None) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def _closed_bandwidth(ct: Tf, damped: Tf, omega: Array) -> float:
    def t(w: Array) -> NDArray[np.complex128]:
        lw = ct.response(w) * damped.response(w)
        return np.asarray(lw / (1 + lw), dtype=complex)

    return bandwidth_hz(t, omega)


def _integral(fp: ForceLoopPlant, damped: Tf, omega: Array, dl: _DampingLoop,
              integral_gain: float | None, pm_deg: float, gm_db: float) -> IntegralComparison:
    """The plain integral tracking loop of Eq. 19 and the bound of Eq. 25, for comparison."""
    unit = Tf([1.0], [1.0, 0.0])
    if integral_gain is None:
        kt1, m_i = _max_gain_for_margins(unit, damped, omega, pm_deg, gm_db)
    else:
        kt1 = integral_gain
        ct1 = unit * kt1
        m_i = loop_margins(lambda w: ct1.response(w) * damped.response(w), omega)
    bound = stability = None
    if fp.physical is not None:
        ph = fp.physical
        ka, kk = ph.actuator_stiffness_n_per_m, ph.stiffness_n_per_m
        # Eq. 25 as printed: K_d1 K_t1 < K_a^2 (-K_a^2 + k (K_a + beta)) / (M (K_a + beta)).
        # It is the Routh limit of Eq. 20 as printed, whose numerator K_t1 K_d1 omits the K_a
        # of F_a = K_a delta; the loop here carries it (and reproduces the paper's 20.9 dB),
        # so its limit is the printed bound divided by K_a: K_d K_t1 < K_a (k (K_a + beta) -
        # K_a^2) / (M (K_a + beta)). Both are reported: eq25_bound_product (printed) and
        # stability_bound_gain (K_t1 x GM, the loop's own limit on K_t1); docs/reproduction.md,
        # row "Eq. 25 stability bound", and tests/tuning/test_iff.py::
        # test_eq25_bound_is_too_large_by_k_a
        bound = ka**2 * (-(ka**2) + kk * (ka + dl.beta)) / (ph.mass_kg * (ka + dl.beta))
        stability = kt1 * m_i.gain_margin if np.isfinite(m_i.gain_margin) else None
    return IntegralComparison(gain=kt1, gain_margin_db=_fin(m_i.gain_margin_db),
                              phase_margin_deg=_fin(m_i.phase_margin_deg),
                              bandwidth_hz=_closed_bandwidth(unit * kt1, damped, omega),
                              eq25_bound_product=bound, stability_bound_gain=stability)


def _predicted(ct: Tf, damped: Tf, omega: Array, m: Margins) -> Predicted:
    cl_poles = np.roots(closed_loop_den(ct, damped))
    cx = cl_poles[np.abs(cl_poles.imag) > 1e-9 * np.abs(cl_poles)]
    dom = float(-cx[np.argmin(np.abs(cx))].real / np.abs(cx[np.argmin(np.abs(cx))])) \
        if cx.size else 1.0
    return Predicted(
        gain_margin=_fin(m.gain_margin), gain_margin_db=_fin(m.gain_margin_db),
        phase_margin_deg=_fin(m.phase_margin_deg), crossover_hz=_fin(m.crossover_hz),
        phase_margin_hz=_fin(m.pm_frequency_hz), phase_crossover_hz=_fin(m.gm_frequency_hz),
        delay_margin_s=_fin(m.delay_margin_s),
        bandwidth_hz=_fin(_closed_bandwidth(ct, damped, omega)),
        peak_sensitivity=_fin(m.peak_sensitivity),
        closed_loop_stable=bool(np.all(cl_poles.real < 0)), closed_loop_damping=dom)


def _iff_record(fp: ForceLoopPlant, dl: _DampingLoop, damping: float | None, p_extra: float
                ) -> IffDesign:
    g_inf = fp.force_hf_gain
    poles = damping_loop_poles(fp, dl.gain, dl.beta)
    closed = dl.closed_form
    if closed is not None and fp.physical is not None:
        closed = closed.model_copy(update={"extra_pole_cardano_rad_s": extra_pole_cardano(
            fp.physical, dl.gain, dl.beta)})
    zeros_f = np.roots(poly_add(fp.force.num, dl.beta * fp.force.den))
    c_hat = (np.array([dl.gain]), np.array([g_inf + dl.beta, dl.gain * dl.beta]))  # Eq. 18
    return IffDesign(
        beta=dl.beta, gain=dl.gain, integrator_gain=dl.gain / (g_inf + dl.beta),
        damping_target=damping, damping_achieved=first_mode_damping(poles),
        zero_rad_s=float(np.min(np.abs(zeros_f))) if zeros_f.size else float("nan"),
        pole_rad_s=float(np.min(np.abs(fp.force.poles))), extra_pole_rad_s=p_extra,
        classical=dl.classical, closed_form=closed, numerical=dl.numerical,
        force_hf_gain=g_inf,
        controller=TransferFunctionData(num=c_hat[0].tolist(), den=c_hat[1].tolist()))


@records_warnings
def tune_iff(
    plant: Plant,
    *,
    damping: float = 0.707,
    classical: bool = False,
    beta: float | None = None,
    phase_margin_deg: float = 60.0,
    gain_margin_db: float = 6.0,
    integral_gain: float | None = None,
    sample_rate_hz: float = 50e3,
    discretization: str = "tustin",
    loop: str = "sampled",
) -> IffResult:
    """Optimal IFF damping loop (Eqs. 13-18) and structured PI tracking loop (Eq. 27).

    Parameters
    ----------
    plant : Plant
        ``physical`` single-DOF parameters (Sec. 2), or ``model`` (position) plus
        ``force_model`` (collocated force) from the same input.
    damping : float
        Target damping ratio zeta_d of the damped mode, 0 < zeta_d < 1.
    classical : bool
        Classical IFF (beta = 0, Eqs. 10-12) instead of OIFF.
    beta : float, optional
        Use this feed-through instead of the one from ``damping``.
    phase_margin_deg, gain_margin_db : float
        Margins the tracking gain must meet; the largest gain that meets both is chosen
        (that maximises the bandwidth).
    integral_gain : float, optional
        K_t1 of the plain integral tracking controller (Eq. 19) reported for comparison;
        default: the largest one meeting the same margins.
    sample_rate_hz : float
        Sample rate of the discrete blocks.
    discretization : {"tustin", "zoh"}
        How the blocks are discretised.
    loop : {"sampled", "continuous"}
        The loop the tracking gain is held to the margins on: the one that runs (the
        discrete PI block on the ZOH damped plant at ``sample_rate_hz``; the damping loop is
        analog, as in the paper) or the paper's continuous loop.

    Returns
    -------
    IffResult
        ``artefact`` is the ``fts.controller`` record (damping loop, tracking PI and their
        discrete blocks).

    Raises
    ------
    InputError
        A bad option, a plant without collocated force channel (or one without
        feed-through or zero-pole interlacing), or a beta outside its range.
    InfeasibleError
        The damping is not reachable, the damping loop is unstable, or no tracking gain
        meets the margins.
    """
    expect_instance(plant, Plant, "plant")
    damping, phase_margin_deg, gain_margin_db, sample_rate_hz = (
        finite_number(v, name) for v, name in ((damping, "damping"),
                                               (phase_margin_deg, "phase_margin_deg"),
                                               (gain_margin_db, "gain_margin_db"),
                                               (sample_rate_hz, "sample_rate_hz")))
    beta = None if beta is None else finite_number(beta, "beta")
    integral_gain = None if integral_gain is None else finite_number(integral_gain,
                                                                     "integral_gain")
    if not isinstance(classical, bool | np.bool_):
        raise InputTypeError(f"expected True/False, found {classical!r}", where="${classical}")
    _validate(damping, phase_margin_deg, gain_margin_db, sample_rate_hz, discretization)
    if integral_gain is not None and not (math.isfinite(integral_gain) and integral_gain > 0):
        raise InputError(f"expected a positive, finite integral gain K_t1, found "
                         f"{integral_gain:g}", where="${integral_gain}")
    if loop not in ("sampled", "continuous"):
        raise InputError(f"unknown loop {loop!r}; expected one of: sampled, continuous",
                         where="${loop}")
    fp = force_loop_plant(plant)
    if fp.force_hf_gain <= 0:
        raise InputError("IFF needs a force channel with a feed-through (biproper, positive "
                         "high-frequency gain, as Eq. 7 and Eq. 34)", where="${plant}: force")
    dl = _damping_loop(fp, damping, classical, beta)
    specs = IffSpecs(damping=damping, classical=classical, beta=beta,
                     phase_margin_deg=phase_margin_deg, gain_margin_db=gain_margin_db,
                     sample_rate_hz=sample_rate_hz,
                     discretization=cast(Literal["tustin", "zoh"], discretization),
                     loop=cast(Literal["continuous", "sampled"], loop))
    return _tracking_design(plant, fp, dl, specs, integral_gain)


def _tracking_design(plant: Plant, fp: ForceLoopPlant, dl: _DampingLoop, specs: IffSpecs,
                     integral_gain: float | None) -> IffResult:
    """Structured PI (Eq. 27) around the damped plant, the artefact and its blocks."""
    poles = damping_loop_poles(fp, dl.gain, dl.beta)
    if np.any(poles.real >= 0):
        raise InfeasibleError("the damping loop is unstable", where="iff")
    real = np.sort(-poles[np.abs(poles.imag) <= 1e-9 * np.abs(poles)].real)
    if real.size == 0:
        raise InfeasibleError("the damping loop has no real pole to cancel", where="iff")
    p_extra = float(real[0])  # the dominant (slowest) real pole
    damped = damped_plant(fp, dl.gain, dl.beta)
    f_hi = max(abs(r) for r in damped.poles) / (2 * np.pi) * 50
    omega = frequency_grid(f_hi / 1e7, f_hi, 6000, [damped], per_mode=1000)
    pi_unit = Tf(np.array([1.0, p_extra]) / p_extra, np.array([1.0, 0.0]))  # (s + p)/(s p)
    kt2, m_pi = _max_gain_for_margins(pi_unit, damped, omega, specs.phase_margin_deg,
                                      specs.gain_margin_db)
    prewarp = m_pi.pm_frequency_hz
    if specs.loop == "sampled":
        kt2, m_pi, prewarp = _sampled_gain(pi_unit, damped, omega, specs, prewarp)
    ct2 = pi_unit * kt2
    integral = _integral(fp, damped, omega, dl, integral_gain, specs.phase_margin_deg,
                         specs.gain_margin_db)
    predicted = _predicted(ct2, damped, omega, m_pi)
    iff = _iff_record(fp, dl, None if specs.classical else specs.damping, p_extra)
    fastest = float(np.max(np.abs(poles)))
    warnings = []
    if fastest > 2 * np.pi * specs.sample_rate_hz / 10:
        warnings.append(f"the damping loop's fastest pole ({fastest / (2 * np.pi):.3g} Hz) is "
                        f"above a tenth of the {specs.sample_rate_hz:g} Hz sample rate: "
                        "implement the IFF loop in analog electronics (as the paper does) or "
                        "sample it faster; the discrete 'iff' block is only valid at a higher "
                        "rate")
    c_hat = Tf(iff.controller.num, iff.controller.den)
    discrete = discretize_blocks({"feedback": ct2, "iff": c_hat}, specs.sample_rate_hz,
                                 specs.discretization, prewarp_hz=prewarp)
    controller = Controller(
        strategy="iff", plant_units=plant.units,
        feedback=TransferFunctionData(num=ct2.num.tolist(), den=ct2.den.tolist()),
        iff=iff, tracking=TrackingDesign(kind="structured_pi", gain=kt2, zero_rad_s=p_extra,
                                         num=ct2.num.tolist(), den=ct2.den.tolist(),
                                         integral=integral),
        discrete=discrete, predicted=predicted, specs=specs, warnings=warnings)
    return IffResult(controller, fp, damped, m_pi, omega)
