"""Integral force feedback with feed-through beta and structured PI tracking (IFF paper).

Loop structure (Teo, Russell, Aphale & Fleming 2014, Figs. 3 and 6). The actuator command v
(the unconstrained expansion delta for a physical plant, or a voltage for identified models) is

    v = C_d2 (u - F_s - beta v),   C_d2 = K_d2 / ((g_inf + beta) s)          (Eq. 15)

with F_s = G_f v the collocated force and g_inf = G_f(inf) (= K_a for the physical model of
Sec. 2). Equivalently v = C_hat (u - F_s) with C_hat = C_d2/(1 + beta C_d2) (Eq. 18). The
tracking controller C_t drives u from the position error r - d, with d = G_d v.

The damping-loop characteristic polynomial is s D_f (g_inf + beta) + K (N_f + beta D_f); for the
single-DOF model it is the cubic of Eq. 27, whose real root is the extra pole p that the
structured PI of Eq. 27 cancels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts.models import (
    Controller,
    IffClassical,
    IffDesign,
    PhysicalParams,
    Plant,
    Predicted,
    TrackingDesign,
    TransferFunctionData,
)
from ..errors import InfeasibleError, InputError
from ..systems import Tf, closed_loop_den, freq_response, frequency_grid, poly_add, poly_mul
from ..verify.margins import Margins, bandwidth_hz, loop_margins
from .discretize import discretize_blocks

__all__ = [
    "ForceLoopPlant",
    "IffResult",
    "physical_transfer_functions",
    "ciff_closed_form",
    "oiff_closed_form",
    "beta_for_damping",
    "extra_pole_cardano",
    "damping_loop_poles",
    "first_mode_damping",
    "max_damping_gain",
    "check_interlacing",
    "force_loop_plant",
    "damped_plant",
    "tune_iff",
]


@dataclass(frozen=True)
class ForceLoopPlant:
    """G_d = d/v (position) and G_f = F_s/v (collocated force), sharing the input v."""

    position: Tf
    force: Tf
    physical: PhysicalParams | None = None

    @property
    def force_hf_gain(self) -> float:
        """g_inf = lim G_f(s), s -> inf (K_a for the model of Sec. 2)."""
        num, den = self.force
        return float(num[0] / den[0]) if len(num) == len(den) else 0.0

    @property
    def force_dc_gain(self) -> float:
        num, den = self.force
        return float(num[-1] / den[-1])


def physical_transfer_functions(p: PhysicalParams) -> ForceLoopPlant:
    """Eqs. 3-7: G_dFa = 1/(M s^2 + c s + k), G_FsFa = 1 - K_a G_dFa, and with F_a = K_a delta
    (Eq. 6) G_d = K_a G_dFa and G_Fsdelta = K_a G_FsFa."""
    m, kf, ka, c = (p.mass_kg, p.flexure_stiffness_n_per_m, p.actuator_stiffness_n_per_m,
                    p.damping_n_s_per_m)
    den = np.array([m, c, ka + kf])
    return ForceLoopPlant(position=(np.array([ka]), den),
                          force=(ka * np.array([m, c, kf]), den), physical=p)


def ciff_closed_form(p: PhysicalParams) -> dict[str, float]:
    """Eq. 8 pole/zero, Eq. 11 maximum damping and Eq. 12 optimal gain (c_f neglected)."""
    k = p.actuator_stiffness_n_per_m + p.flexure_stiffness_n_per_m
    w1 = math.sqrt(k / p.mass_kg)
    z1 = math.sqrt(p.flexure_stiffness_n_per_m / p.mass_kg)
    return {"pole_rad_s": w1, "zero_rad_s": z1, "damping_max": (w1 - z1) / (2 * z1),
            "gain": w1 * math.sqrt(w1 / z1)}


def beta_for_damping(p: PhysicalParams, damping: float) -> float:
    """Eq. 17: beta = -K_a + K_a v (2 zeta_d + 1)^2 / (4 zeta_d (1 + zeta_d)), v = K_a/k."""
    ka = p.actuator_stiffness_n_per_m
    v = ka / (ka + p.flexure_stiffness_n_per_m)
    return -ka + ka * v * (2 * damping + 1) ** 2 / (4 * damping * (1 + damping))


def oiff_closed_form(p: PhysicalParams, beta: float) -> dict[str, float]:
    """Eq. 13 zero, Eq. 14 maximum damping and Eq. 16 gain for a given beta."""
    ka = p.actuator_stiffness_n_per_m
    k = ka + p.flexure_stiffness_n_per_m
    w1 = math.sqrt(k / p.mass_kg)
    zh = math.sqrt(w1**2 * (1 - ka / (ka + beta) * ka / k))
    return {"beta": beta, "zero_rad_s": zh, "damping_max": (w1 - zh) / (2 * zh),
            "gain": w1 * math.sqrt(w1 / zh), "pole_rad_s": w1}


def extra_pole_cardano(p: PhysicalParams, gain: float, beta: float) -> float:
    """Eq. 27: the real root -p of the damping loop's cubic by Cardano's method; returns p > 0.

    a = K + c/M, b = (k + c K)/M, c' = K (k (K_a + beta) - K_a^2) / (M (K_a + beta)).
    """
    m, ka, cf = p.mass_kg, p.actuator_stiffness_n_per_m, p.damping_n_s_per_m
    k = ka + p.flexure_stiffness_n_per_m
    a = gain + cf / m
    b = (k + cf * gain) / m
    c = gain * (-(ka**2) + k * (ka + beta)) / (m * (ka + beta))
    q = (a * a - 3 * b) / 9
    r = (2 * a**3 - 9 * a * b + 27 * c) / 54
    disc = r * r - q**3
    if disc < 0:
        raise InputError("the damping loop's cubic has three real roots: no single extra pole "
                         "(Eq. 27 assumes one real root)", where="iff")
    A = -math.copysign(abs(r + math.sqrt(disc)) ** (1 / 3), r + math.sqrt(disc))
    B = q / A if A != 0 else 0.0
    return -(A + B - a / 3)  # the real root is A + B - a/3 < 0


def damping_loop_poly(plant: ForceLoopPlant, gain: float, beta: float) -> NDArray[np.float64]:
    """s D_f (g_inf + beta) + K (N_f + beta D_f): closed-loop poles of the damping loop."""
    nf, df = plant.force
    g = plant.force_hf_gain
    return poly_add(poly_mul([1.0, 0.0], df) * (g + beta), gain * poly_add(nf, beta * df))


def damping_loop_poles(plant: ForceLoopPlant, gain: float, beta: float) -> NDArray[np.complex128]:
    return np.roots(damping_loop_poly(plant, gain, beta))


def first_mode_damping(poles: NDArray[np.complex128]) -> float:
    """Damping of the first (lowest-frequency) complex pole pair: the mode IFF is tuned for.

    Higher modes keep their zero-pole interlacing and are damped too (Sec. 5.1), but less; the
    design target is the first resonance, as in the paper's Tables 1-2.
    """
    if np.any(poles.real >= 0):
        return -1.0
    cx = poles[(poles.imag > 1e-9 * np.abs(poles))]
    if cx.size == 0:
        return 1.0
    first = cx[np.argmin(np.abs(cx))]
    return float(-first.real / abs(first))


def max_damping_gain(plant: ForceLoopPlant, beta: float) -> tuple[float, float]:
    """Root-locus optimum: the gain K maximising the minimum damping of the complex
    closed-loop poles of the damping loop, for a given beta. Returns (K, damping)."""
    from scipy.optimize import minimize_scalar

    nf, df = plant.force
    wn = math.sqrt(abs(df[-1] / df[0]))  # geometric-mean natural frequency: a scale for K
    grid = wn * np.geomspace(1e-3, 1e3, 241)
    vals = [first_mode_damping(damping_loop_poles(plant, k, beta)) for k in grid]
    i = int(np.argmax(vals))
    lo, hi = np.log(grid[max(i - 1, 0)]), np.log(grid[min(i + 1, grid.size - 1)])
    res = minimize_scalar(lambda lk: -first_mode_damping(damping_loop_poles(plant, math.exp(lk),
                                                                      beta)),
                          bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    k = math.exp(float(res.x))
    return k, first_mode_damping(damping_loop_poles(plant, k, beta))


def check_interlacing(force: Tf, *, where: str) -> None:
    """Collocated force channels have alternating zeros and poles, zero first (IFF paper
    Sec. 5.1, [22]); without it IFF is not guaranteed stable, so refuse."""
    num, den = force
    zeros = np.roots(num) if np.count_nonzero(num) > 1 else np.array([])
    poles = np.roots(den)
    zw = np.sort(np.abs(zeros[zeros.imag > 0]))
    pw = np.sort(np.abs(poles[poles.imag > 0]))
    seq = sorted([(w, "z") for w in zw] + [(w, "p") for w in pw])
    kinds = "".join(k for _, k in seq)
    ok = len(zw) == len(pw) and all(kinds[i:i + 2] == "zp" for i in range(0, len(kinds), 2))
    if not ok or np.any(poles.real > 0) or np.any(zeros.real > 0):
        shown = " < ".join(f"{k}{w / (2 * np.pi):.4g} Hz" for w, k in seq)
        raise InputError("the force channel lacks zero-pole interlacing (expected zero, pole, "
                         f"zero, pole, ... by frequency, all stable); found {shown or 'none'}",
                         where=where, hint="IFF needs a collocated force sensor")
    if float(num[-1] / den[-1]) <= 0:
        raise InputError("the force channel's DC gain must be positive", where=where)


@dataclass
class IffResult:
    controller: Controller
    plant: ForceLoopPlant
    damped: Tf
    loop_margins: Margins
    omega: NDArray[np.float64]

    def save_plot(self, path: Any) -> None:
        from ..plots.bode import save_loop_bode

        c = self.controller
        save_loop_bode(self.omega, _loop_fn((np.asarray(c.feedback.num), np.asarray(
            c.feedback.den)), self.damped)(self.omega), self.loop_margins, path,
            title="IFF + structured PI: tracking loop")


def force_loop_plant(plant: Plant, where: str = "plant") -> ForceLoopPlant:
    """Position and force channels of an IFF plant (physical, or model + force_model)."""
    if plant.physical is not None:
        return physical_transfer_functions(plant.physical)
    if plant.model is None or plant.force_model is None:
        raise InputError("the IFF strategy needs 'physical' parameters, or both 'model' "
                         "(position) and 'force_model' (collocated force)", where=where)
    if plant.model.delay_s or plant.force_model.delay_s:
        raise InputError("IFF design needs delay-free models", where=f"{where}: model.delay_s")
    pos = (np.asarray(plant.model.num, float), np.asarray(plant.model.den, float))
    frc = (np.asarray(plant.force_model.num, float), np.asarray(plant.force_model.den, float))
    check_interlacing(frc, where=f"{where}: force_model")
    return ForceLoopPlant(pos, frc)


def damped_plant(fp: ForceLoopPlant, gain: float, beta: float) -> Tf:
    """u -> d with the damping loop closed: C_d2 G_d / (1 + C_d2 (G_f + beta))."""
    nd, dd = fp.position
    nf, df = fp.force
    # C_d2 G_d / (1 + C_d2 (G_f + beta)) = K N_d D_f / (D_d * char), char on D_f's basis
    num = gain * poly_mul(nd, df)
    den = poly_mul(dd, damping_loop_poly(fp, gain, beta))
    return _cancel_common(num, den)


def _cancel_common(num: NDArray[np.float64], den: NDArray[np.float64]) -> Tf:
    """Remove root pairs common to num and den (D_f = D_d for a shared-pole model)."""
    zn, zd = list(np.roots(num)), list(np.roots(den))
    keep_d = []
    for r in zd:
        j = next((i for i, z in enumerate(zn) if abs(z - r) <= 1e-7 * max(1.0, abs(r))), None)
        if j is None:
            keep_d.append(r)
        else:
            zn.pop(j)
    kn = num[0] / den[0]
    return (np.real(kn * np.poly(zn)) if zn else np.array([kn]), np.real(np.poly(keep_d)))


def _loop_fn(ct: Tf, damped: Tf):  # type: ignore[no-untyped-def]
    def fn(w: NDArray[np.float64]) -> NDArray[np.complex128]:
        return freq_response(*ct, w) * freq_response(*damped, w)

    return fn


def _max_gain_for_margins(ct_unit: Tf, damped: Tf, omega: NDArray[np.float64], pm_deg: float,
                          gm_db: float) -> tuple[float, Margins]:
    """Largest gain k of k*ct_unit meeting PM >= pm_deg and GM >= gm_db (bisection in log k;
    both margins fall monotonically with k for these type-1 loops)."""

    def ok(k: float) -> tuple[bool, Margins]:
        m = loop_margins(_loop_fn((k * ct_unit[0], ct_unit[1]), damped), omega)
        pms = m.phase_margins_deg
        good = (pms.size == 0 or float(np.min(pms)) >= pm_deg) and \
            (not np.isfinite(m.gain_margin) or m.gain_margin_db >= gm_db)
        return good, m

    # scale: the gain that puts |L| = 1 at the damped plant's corner
    w_ref = omega[np.argmin(np.abs(np.abs(freq_response(*damped, omega))
                                   - 0.5 * abs(freq_response(*damped, omega[:1])[0])))]
    k0 = 1.0 / abs(_loop_fn(ct_unit, damped)(np.array([w_ref]))[0])
    lo, hi = k0 * 1e-6, k0 * 1e3
    good_lo, m_lo = ok(lo)
    if not good_lo:
        raise InfeasibleError(f"no tracking gain meets PM >= {pm_deg:g} deg and GM >= "
                              f"{gm_db:g} dB", where="tracking", hint="relax the margins")
    if ok(hi)[0]:
        raise InfeasibleError("the tracking gain is not limited by the margins", where="tracking")
    best = m_lo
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
    where: str = "plant",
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
    """
    if not 0.0 < damping < 1.0:
        raise InputError(f"expected a target damping ratio in (0, 1), found {damping}",
                         where="--damping")
    if not 0.0 < phase_margin_deg < 90.0:
        raise InputError(f"expected a phase margin in (0, 90) deg, found {phase_margin_deg}",
                         where="--phase-margin")
    if not gain_margin_db > 0:
        raise InputError(f"expected a positive gain margin in dB, found {gain_margin_db}",
                         where="--gain-margin-db")
    fp = force_loop_plant(plant, where)
    g_inf, g_0 = fp.force_hf_gain, fp.force_dc_gain
    if g_inf <= 0:
        raise InputError("IFF needs a force channel with a feed-through (biproper, positive "
                         "high-frequency gain, as Eq. 7 and Eq. 34)", where=f"{where}: force")

    # --- classical IFF (beta = 0): Eqs. 11-12 and the numerical root-locus optimum -----------
    k_c_num, z_c_num = max_damping_gain(fp, 0.0)
    closed: dict[str, float] = {}
    if fp.physical is not None:
        cf = ciff_closed_form(fp.physical)
        classical_rec = IffClassical(gain=cf["gain"], damping_max=cf["damping_max"],
                                     integrator_gain=cf["gain"] / g_inf)
        closed.update({"ciff_gain": cf["gain"], "ciff_damping_max": cf["damping_max"],
                       "ciff_gain_numerical": k_c_num, "ciff_damping_numerical": z_c_num})
    else:
        classical_rec = IffClassical(gain=k_c_num, damping_max=z_c_num,
                                     integrator_gain=k_c_num / g_inf)

    # --- optimal IFF: beta (Eq. 17) and K_d2 (Eq. 16), numerically refined -------------------
    beta_lo = -g_0  # K_a (v - 1) < beta < 0 (physical); -G_f(0) < beta in general
    numerical: dict[str, float] = {}
    if classical:
        b_used, k_used = 0.0, (classical_rec.gain if fp.physical is not None else k_c_num)
    else:
        if beta is None:
            if damping <= z_c_num:
                raise InputError(f"damping {damping} is reachable by classical IFF "
                                 f"(zeta_max = {z_c_num:.3g}); OIFF needs beta < 0",
                                 where="--damping", hint="use --classical")
            if fp.physical is not None:
                beta_cf = beta_for_damping(fp.physical, damping)
            else:
                beta_cf = None
        else:
            beta_cf = beta
        if beta_cf is not None and not beta_lo < beta_cf < 0:
            raise InputError(f"expected beta in ({beta_lo:.4g}, 0) (K_a(v-1) < beta < 0), "
                             f"found {beta_cf:.4g}", where="--beta" if beta is not None
                             else "--damping")
        b_num, k_num, z_num = _refine_beta(fp, damping, beta_lo) if beta is None else \
            (beta, *max_damping_gain(fp, beta))
        numerical = {"beta": b_num, "gain": k_num, "damping": z_num}
        if fp.physical is not None and beta_cf is not None:
            oc = oiff_closed_form(fp.physical, beta_cf)
            z_cf_poles = first_mode_damping(damping_loop_poles(fp, oc["gain"], beta_cf))
            closed.update({"beta": beta_cf, "gain": oc["gain"], "zero_rad_s": oc["zero_rad_s"],
                           "damping_max": oc["damping_max"], "damping_of_poles": z_cf_poles})
            # use the closed form where it is accurate (it is the paper's design), else refine
            if beta is not None or abs(z_cf_poles - damping) <= 0.005:
                b_used, k_used = beta_cf, oc["gain"]
            else:
                b_used, k_used = b_num, k_num
        else:
            b_used, k_used = b_num, k_num
    poles = damping_loop_poles(fp, k_used, b_used)
    achieved = first_mode_damping(poles)
    if np.any(poles.real >= 0):
        raise InfeasibleError("the damping loop is unstable", where="iff")
    real = np.sort(-poles[np.abs(poles.imag) <= 1e-9 * np.abs(poles)].real)
    if real.size == 0:
        raise InfeasibleError("the damping loop has no real pole to cancel", where="iff")
    p_extra = float(real[0])  # the dominant (slowest) real pole
    if fp.physical is not None:
        closed["extra_pole_cardano_rad_s"] = extra_pole_cardano(fp.physical, k_used, b_used)
    nf, df = fp.force
    zeros_f = np.roots(poly_add(nf, b_used * df))
    zero_w = float(np.min(np.abs(zeros_f))) if zeros_f.size else float("nan")
    pole_w = float(np.min(np.abs(np.roots(df))))

    # --- tracking: structured PI (Eq. 27) and plain integral (Eq. 19) ------------------------
    damped = damped_plant(fp, k_used, b_used)
    dens = [damped[1]]
    f_hi = max(abs(r) for r in np.roots(damped[1])) / (2 * np.pi) * 50
    omega = frequency_grid(f_hi / 1e7, f_hi, 6000, dens, per_mode=1000)
    pi_unit = (np.array([1.0, p_extra]) / p_extra, np.array([1.0, 0.0]))  # (s + p)/(s p)
    kt2, m_pi = _max_gain_for_margins(pi_unit, damped, omega, phase_margin_deg, gain_margin_db)
    ct2 = (kt2 * pi_unit[0], pi_unit[1])
    int_unit = (np.array([1.0]), np.array([1.0, 0.0]))
    if integral_gain is None:
        kt1, m_i = _max_gain_for_margins(int_unit, damped, omega, phase_margin_deg,
                                         gain_margin_db)
    else:
        kt1 = integral_gain
        m_i = loop_margins(_loop_fn((kt1 * int_unit[0], int_unit[1]), damped), omega)
    ct1 = (kt1 * int_unit[0], int_unit[1])

    def closed_bw(ct: Tf) -> float:
        fn = _loop_fn(ct, damped)
        return bandwidth_hz(lambda w: fn(w) / (1 + fn(w)), omega)

    bw2, bw1 = closed_bw(ct2), closed_bw(ct1)
    integral = {"gain": kt1, "gain_margin_db": _fin(m_i.gain_margin_db),
                "phase_margin_deg": _fin(m_i.phase_margin_deg), "bandwidth_hz": bw1}
    if fp.physical is not None:
        ph = fp.physical
        ka = ph.actuator_stiffness_n_per_m
        kk = ka + ph.flexure_stiffness_n_per_m
        # Eq. 25: K_d1 K_t1 < K_a^2 (-K_a^2 + k (K_a + beta)) / (M (K_a + beta)); our loop
        # carries the K_a of F_a = K_a delta in the plant, so the bound on K_t1 alone is
        # K_a (k (K_a + beta) - K_a^2) / (M (K_a + beta)) / K_d  (see docs/reproduction.md)
        integral["eq25_bound_product"] = ka**2 * (-(ka**2) + kk * (ka + b_used)) / (
            ph.mass_kg * (ka + b_used))
        integral["stability_bound_gain"] = kt1 * (m_i.gain_margin if np.isfinite(
            m_i.gain_margin) else np.inf)
    cl_poles = np.roots(closed_loop_den(ct2, damped))
    stable = bool(np.all(cl_poles.real < 0))
    cx = cl_poles[np.abs(cl_poles.imag) > 1e-9 * np.abs(cl_poles)]
    dom = float(-cx[np.argmin(np.abs(cx))].real / np.abs(cx[np.argmin(np.abs(cx))])) \
        if cx.size else 1.0
    c_hat = (np.array([k_used]), np.array([g_inf + b_used, k_used * b_used]))  # Eq. 18
    predicted = Predicted(
        gain_margin=_fin(m_pi.gain_margin), gain_margin_db=_fin(m_pi.gain_margin_db),
        phase_margin_deg=_fin(m_pi.phase_margin_deg),
        crossover_hz=_fin(float(np.min(m_pi.gain_crossovers_rad_s)) / (2 * np.pi))
        if m_pi.gain_crossovers_rad_s.size else None,
        phase_crossover_hz=_fin(m_pi.phase_crossover_hz),
        delay_margin_s=_fin(m_pi.delay_margin_s), bandwidth_hz=_fin(bw2),
        peak_sensitivity=_fin(m_pi.peak_sensitivity), closed_loop_stable=stable, damping=dom,
    )
    iff = IffDesign(
        beta=b_used, gain=k_used, integrator_gain=k_used / (g_inf + b_used),
        damping_target=None if classical else damping,
        damping_achieved=achieved, zero_rad_s=zero_w, pole_rad_s=pole_w,
        extra_pole_rad_s=p_extra, classical=classical_rec, closed_form=closed,
        numerical=numerical, force_hf_gain=g_inf,
        controller=TransferFunctionData(num=c_hat[0].tolist(), den=c_hat[1].tolist()),
    )
    tracking = TrackingDesign(kind="structured_pi", gain=kt2, zero_rad_s=p_extra,
                              num=ct2[0].tolist(), den=ct2[1].tolist(), integral=integral)
    fastest = float(np.max(np.abs(poles)))
    warnings = []
    if fastest > 2 * np.pi * sample_rate_hz / 10:
        warnings.append(f"the damping loop's fastest pole ({fastest / (2 * np.pi):.3g} Hz) is "
                        f"above a tenth of the {sample_rate_hz:g} Hz sample rate: implement the "
                        "IFF loop in analog electronics (as the paper does) or sample it faster; "
                        "the discrete 'iff' block is only valid at a higher rate")
    discrete = discretize_blocks({"feedback": ct2, "iff": c_hat}, sample_rate_hz,
                                 discretization, prewarp_hz=predicted.crossover_hz)
    controller = Controller(
        strategy="iff", plant_units=plant.units,
        feedback=TransferFunctionData(num=ct2[0].tolist(), den=ct2[1].tolist()),
        iff=iff, tracking=tracking, discrete=discrete, predicted=predicted,
        specs={"damping": damping, "classical": classical, "phase_margin_deg": phase_margin_deg,
               "gain_margin_db": gain_margin_db, "sample_rate_hz": sample_rate_hz,
               "discretization": discretization, "beta": beta},
        warnings=warnings,
    )
    return IffResult(controller, fp, damped, m_pi, omega)


def _refine_beta(fp: ForceLoopPlant, damping: float, beta_lo: float) -> tuple[float, float,
                                                                             float]:
    """beta in (beta_lo, 0) whose root-locus maximum damping equals the target."""
    from scipy.optimize import brentq

    def gap(b: float) -> float:
        return max_damping_gain(fp, b)[1] - damping

    hi = 0.0
    lo = beta_lo * (1 - 1e-6)
    if gap(lo) < 0:
        raise InfeasibleError(f"damping {damping} is not reachable with beta > {beta_lo:.4g}",
                              where="--damping")
    b = float(brentq(gap, lo, hi, xtol=1e-12 * abs(beta_lo)))
    k, z = max_damping_gain(fp, b)
    return b, k, z


def _fin(x: float | None) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)
