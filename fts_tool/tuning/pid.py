"""LP-based PID synthesis in the Nyquist plane with DOB and feedforward (FTS paper Sec. III-B).

The PID of Eq. 9, C(s) = rho1 + rho2/s + rho3 * W s/(s + W), makes L(jw) = C(jw) P(jw) linear
in rho = (rho1, rho2, rho3) at every frequency, so the geometric margin and crossover
constraints of Eq. 11 are linear inequalities and maximising the integral gain rho2 (Eq. 10)
is a linear programme (after Sadeghpour, de Oliveira & Karimi 2012).

Geometry implemented (one consistent reading of Eq. 11 and Fig. 4, see docs/tune.md):

- l1 is the line through (-1/g_m, 0) and the unit-circle point at angle -180 deg + phi_m.
  For w > w_c, L(jw) must stay on the origin's side of l1: every later crossing of the unit
  circle has at least phi_m of phase margin and every crossing of the negative real axis is
  to the right of -1/g_m.
- l2 is the tangent to the unit circle at angle -(135 deg - phi_m/2) (gamma = pi/4 - phi_m/2
  below -90 deg, Sec. III-B). For w <= w_c, L(jw) must lie beyond l2 (which implies |L| >= 1,
  so the crossover is at least w_c); for w > w_c on the origin's side of l2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..artefacts.models import (
    Controller,
    DobDesign,
    FeedforwardDesign,
    PidGains,
    Plant,
    Predicted,
    SolverRecord,
    TransferFunctionData,
)
from ..errors import InfeasibleError, InputError, SolverError
from ..systems import (
    Tf,
    butterworth,
    closed_loop_den,
    freq_response,
    frequency_grid,
    is_hurwitz,
    relative_degree,
    tf_inv,
    tf_mul,
)
from ..verify.margins import (
    Margins,
    bandwidth_hz,
    loop_margins,
    nyquist_unstable_closed_loop_poles,
)
from .discretize import discretize_blocks
from .solver import solve_lp

__all__ = ["PidDesign", "pid_tf", "tune_pid", "constraint_lines", "dob_loop_stable"]


@dataclass(frozen=True)
class Lines:
    """The constraint lines in the Nyquist plane as n . z >= c (origin's side of l1) etc."""

    l1_point: complex
    l1_through: complex
    l1_normal: complex  # unit normal pointing to the origin's side
    l1_offset: float  # origin's side: Re(conj(n) z) >= offset
    l2_tangent: complex  # unit vector to the tangent point; beyond l2: Re(conj(t) z) >= 1


def constraint_lines(gain_margin: float, phase_margin_deg: float) -> Lines:
    """l1 and l2 of Eq. 11 for the given gain margin (absolute) and phase margin (deg)."""
    a = complex(-1.0 / gain_margin, 0.0)
    phm = math.radians(phase_margin_deg)
    b = complex(-math.cos(phm), -math.sin(phm))
    d = b - a
    n = complex(d.imag, -d.real)
    n /= abs(n)
    if (n.conjugate() * (0 - a)).real < 0:
        n = -n
    offset = (n.conjugate() * a).real
    theta = -math.radians(135.0 - phase_margin_deg / 2.0)
    return Lines(a, b, n, offset, complex(math.cos(theta), math.sin(theta)))


def pid_tf(kp: float, ki: float, kd: float, pole_rad_s: float) -> Tf:
    """Eq. 9 as one transfer function: ((kp + kd W) s^2 + (kp W + ki) s + ki W)/(s (s + W))."""
    w = pole_rad_s
    return (np.array([kp + kd * w, kp * w + ki, ki * w]), np.array([1.0, w, 0.0]))


@dataclass
class PidDesign:
    """Result of :func:`tune_pid`: the controller artefact plus what the plots need."""

    controller: Controller
    omega: NDArray[np.float64]
    plant_response: NDArray[np.complex128]
    lines: Lines
    crossover_rad_s: float
    margins: Margins

    def save_plot(self, path: Any) -> None:
        """Nyquist figure with the constraint lines l1, l2 (Fig. 4)."""
        from ..plots.nyquist import save_pid_nyquist

        save_pid_nyquist(self, path)

    def loop(self) -> NDArray[np.complex128]:
        p = self.controller.pid
        assert p is not None
        num, den = pid_tf(p.kp, p.ki, p.kd, p.derivative_pole_rad_s)
        return freq_response(num, den, self.omega) * self.plant_response


def _validate_specs(gain_margin: float, phase_margin_deg: float, crossover_hz: float,
                    derivative_pole_rad_s: float, sample_rate_hz: float,
                    grid_points: int) -> None:
    if not gain_margin > 1.0:
        raise InputError(f"expected a gain margin > 1 (absolute), found {gain_margin}",
                         where="--gain-margin", hint="1.5 is 3.5 dB")
    if not 0.0 < phase_margin_deg <= 90.0:
        raise InputError(f"expected a phase margin in (0, 90] deg, found {phase_margin_deg}",
                         where="--phase-margin")
    if not crossover_hz > 0:
        raise InputError(f"expected a positive crossover frequency, found {crossover_hz} Hz",
                         where="--crossover-hz")
    if not derivative_pole_rad_s > 0:
        raise InputError(f"expected a positive derivative-filter pole, found "
                         f"{derivative_pole_rad_s} rad/s", where="--derivative-pole-rad-s")
    if not sample_rate_hz > 0:
        raise InputError(f"expected a positive sample rate, found {sample_rate_hz} Hz",
                         where="--sample-rate-hz")
    if crossover_hz >= sample_rate_hz / 2:
        raise InputError(f"expected a crossover below the Nyquist frequency "
                         f"{sample_rate_hz / 2:g} Hz, found {crossover_hz:g} Hz",
                         where="--crossover-hz")
    if grid_points < 50:
        raise InputError(f"expected at least 50 grid points, found {grid_points}",
                         where="--grid-points")


def _check_stable_plant(den: NDArray[np.float64], where: str) -> None:
    poles = np.roots(den)
    bad = poles[poles.real >= -1e-12 * np.maximum(1.0, np.abs(poles))]
    if bad.size:
        shown = ", ".join(f"{p:.4g}" for p in bad[:3])
        raise InputError(f"expected a stable plant for LP-PID design, found poles with "
                         f"Re >= 0 rad/s: {shown}", where=where)


def _plant_on_grid(plant: Plant, use_frf: bool, crossover_hz: float, grid_points: int,
                   where: str) -> tuple[NDArray[np.float64], NDArray[np.complex128], str]:
    """Grid (rad/s) and P(jw) on it, from the model or from the measured FRF."""
    if use_frf:
        if plant.frf is None:
            raise InputError("--use-frf given but the plant has no 'frf'", where=where)
        f = np.asarray(plant.frf.freq_hz)
        p = np.asarray(plant.frf.re) + 1j * np.asarray(plant.frf.im)
        if not f[0] < crossover_hz < f[-1]:
            raise InputError(f"expected the crossover inside the FRF's band {f[0]:g}-"
                             f"{f[-1]:g} Hz, found {crossover_hz:g} Hz", where="--crossover-hz")
        return 2 * np.pi * f, p, "frf"
    if plant.model is None:
        raise InputError("expected a parametric 'model' in the plant, found none",
                         where=where, hint="use --use-frf to design on the measured FRF")
    num, den = np.asarray(plant.model.num, float), np.asarray(plant.model.den, float)
    _check_stable_plant(den, f"{where}: model.den")
    res_hz = [abs(r) / (2 * np.pi) for r in np.roots(den) if r.imag > 0]
    f_hi = max(40.0 * crossover_hz, 6.0 * max(res_hz, default=0.0))
    omega = frequency_grid(crossover_hz / 500.0, f_hi, grid_points, [den],
                           extra_hz=[crossover_hz])
    return omega, freq_response(num, den, omega, plant.model.delay_s), "model"


def _lp_rows(basis: NDArray[np.complex128], lines: Lines, low: NDArray[np.bool_]
             ) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Constraint families as A x <= b (x scaled gains); L = basis @ x."""

    def along(u: complex) -> NDArray[np.float64]:
        # Re(conj(u) * L) = sum_k Re(conj(u) * basis_k) x_k
        return (np.conj(u) * basis).real

    n1 = along(lines.l1_normal)
    t2 = along(lines.l2_tangent)
    high = ~low
    return {
        # origin's side of l1 for w > wc:  n.L >= offset  ->  -n.L <= -offset
        "margins (l1, above crossover)": (-n1[high], -np.full(high.sum(), lines.l1_offset)),
        # beyond l2 for w <= wc: t.L >= 1
        "crossover (l2, up to crossover)": (-t2[low], -np.ones(low.sum())),
        # origin's side of l2 for w > wc: t.L <= 1
        "crossover (l2, above crossover)": (t2[high], np.ones(high.sum())),
    }


def _solve(rows: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]], nvar: int,
           ki_index: int) -> Any:
    A = np.vstack([a for a, _ in rows.values()])
    b = np.concatenate([bb for _, bb in rows.values()])
    c = np.zeros(nvar)
    c[ki_index] = 1.0
    return solve_lp(c, A, b, maximize=True)


def _diagnose(rows: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]], nvar: int,
              ki_index: int) -> str:
    freeing = []
    for name in rows:
        rest = {k: v for k, v in rows.items() if k != name}
        if _solve(rest, nvar, ki_index).group != "error":
            freeing.append(name)
    if freeing:
        return ("the binding constraint family is " + " or ".join(freeing)
                + "; relax the margins (--gain-margin, --phase-margin) or lower --crossover-hz")
    return ("no single constraint family explains it; lower --crossover-hz and relax "
            "--gain-margin/--phase-margin")


def dob_loop_stable(c: Tf, pm: Tf, q: Tf, delay_s: float, omega: NDArray[np.float64]) -> bool:
    """Closed-loop stability of PID + DOB on the plant P_m(s) exp(-s T) (Nyquist).

    With u = (C e - (Q/P_m) y + ...)/(1 - Q), the loop seen by the plant is
    L = (C + Q/P_m) P /(1 - Q); 1 - Q has one zero at s = 0 and C one pole there, so L has two
    poles at the origin and, P_m being stable and minimum phase, no other unstable pole.
    """
    s_c = freq_response(*c, omega)
    s_q = freq_response(*q, omega)
    s_qinv = freq_response(*tf_mul(q, tf_inv(pm)), omega)
    s_p = freq_response(*pm, omega, delay_s)
    loop = (s_c + s_qinv) * s_p / (1.0 - s_q)
    return nyquist_unstable_closed_loop_poles(loop, omega, origin_poles=2) == 0


def tune_pid(
    plant: Plant,
    *,
    gain_margin: float = 1.5,
    phase_margin_deg: float = 50.0,
    crossover_hz: float = 500.0,
    derivative_pole_rad_s: float = 5e4,
    dob_cutoff_hz: float | None = 800.0,
    ff_cutoff_hz: float | None = 2000.0,
    sample_rate_hz: float = 50e3,
    grid_points: int = 4000,
    use_frf: bool = False,
    discretization: str = "tustin",
    dob_uncertainty: float = 0.2,
    tracking_frequency_hz: float = 100.0,
    tracking_amplitude: float = 5e-6,
    where: str = "plant",
) -> PidDesign:
    """Synthesise the FTS paper's PID (Eqs. 9-11) by LP, plus DOB (Eq. 12) and feedforward (14).

    Parameters
    ----------
    plant : Plant
        Plant artefact; its ``model`` (or ``frf`` with ``use_frf``) is P(s) from the command
        (plant input units) to the measured output (plant output units).
    gain_margin : float
        Required gain margin g_m (absolute, > 1).
    phase_margin_deg : float
        Required phase margin phi_m (deg).
    crossover_hz : float
        Minimum gain-crossover frequency (Hz).
    derivative_pole_rad_s : float
        Omega of Eq. 9 (rad/s).
    dob_cutoff_hz, ff_cutoff_hz : float or None
        Butterworth cut-offs of the DOB's Q and of the feedforward's Q_c; None = no block.
    sample_rate_hz : float
        Sample rate of the discrete controller blocks.
    grid_points : int
        Number of log-spaced frequencies (the grid is also refined around resonances).
    use_frf : bool
        Design on the plant's measured FRF instead of its model.
    dob_uncertainty : float
        Bound r on R_d of Eq. 17 for the robust-stability check (P_f Hurwitz for |R_d| <= r).
    tracking_frequency_hz, tracking_amplitude : float
        Sine used for the predicted steady-state tracking error (plant output units).

    Returns
    -------
    PidDesign
    """
    _validate_specs(gain_margin, phase_margin_deg, crossover_hz, derivative_pole_rad_s,
                    sample_rate_hz, grid_points)
    warnings: list[str] = []
    omega, p_resp, source = _plant_on_grid(plant, use_frf, crossover_hz, grid_points, where)
    if not np.all(np.isfinite(p_resp)) or np.max(np.abs(p_resp)) == 0.0:
        raise InputError("the plant has no frequency content on the design grid (P(jw) = 0)",
                         where=where)
    wc = 2 * np.pi * crossover_hz
    W = derivative_pole_rad_s
    s = 1j * omega
    basis = np.stack([p_resp, p_resp / s, p_resp * W * s / (s + W)], axis=1)
    # scale the variables so that each basis column is O(1) at crossover: rho = x / scale
    i_c = int(np.argmin(np.abs(omega - wc)))
    scale = np.abs(basis[i_c])
    if np.any(scale == 0):
        raise InputError("the plant response is zero at the crossover frequency", where=where)
    basis_x = basis / scale
    lines = constraint_lines(gain_margin, phase_margin_deg)
    low = omega <= wc * (1 + 1e-12)
    rows = _lp_rows(basis_x, lines, low)
    lp = _solve(rows, 3, 1)
    if lp.group == "error":
        if lp.status.startswith("infeasible"):
            raise InfeasibleError("specs infeasible for a PID of Eq. 9: "
                                  + _diagnose(rows, 3, 1), where="tune")
        if lp.status.startswith("unbounded"):
            raise SolverError("the LP is unbounded (the integral gain is not limited by any "
                              "constraint); extend the frequency grid", where="tune")
        raise SolverError(f"LP solver failed ({lp.status})", where="tune")
    if lp.group == "inaccurate":
        raise SolverError(f"the LP solve was numerically inaccurate ({lp.status}); the "
                          "result is not used", where="tune",
                          hint="change --grid-points or --derivative-pole-rad-s")
    rho = lp.x / scale
    kp, ki, kd = (float(v) for v in rho)
    if ki <= 0:
        raise InfeasibleError(f"the LP optimum has a non-positive integral gain ({ki:.3g}); "
                              "relax the specs", where="tune")
    c_tf = pid_tf(kp, ki, kd, W)

    # --- re-check on a much finer grid, with exact crossing refinement -------------------------
    if source == "model":
        assert plant.model is not None
        pm_num = np.asarray(plant.model.num, float)
        pm_den = np.asarray(plant.model.den, float)
        delay = float(plant.model.delay_s)
        fine = frequency_grid(omega[0] / (2 * np.pi) / 10, omega[-1] / (2 * np.pi) * 10,
                              8 * grid_points, [pm_den], per_mode=2000)

        def loop_fn(w: NDArray[np.float64]) -> NDArray[np.complex128]:
            return freq_response(*c_tf, w) * freq_response(pm_num, pm_den, w, delay)

        margins = loop_margins(loop_fn, fine)
        L_fine = loop_fn(fine)
        if delay == 0.0:
            stable = is_hurwitz(closed_loop_den(c_tf, (pm_num, pm_den)))
        else:
            stable = nyquist_unstable_closed_loop_poles(L_fine, fine, origin_poles=1) == 0
        T_fn = lambda w: loop_fn(w) / (1 + loop_fn(w))  # noqa: E731
        bw = bandwidth_hz(T_fn, fine)
    else:
        fine = omega
        L_fine = freq_response(*c_tf, omega) * p_resp
        margins = loop_margins(L_fine, omega)
        stable = nyquist_unstable_closed_loop_poles(L_fine, omega, origin_poles=1) == 0
        bw = bandwidth_hz(L_fine / (1 + L_fine), omega)
    if not stable:
        raise InfeasibleError("the LP optimum gives an unstable closed loop (the grid misses "
                              "a resonance or the plant needs more phase)", where="tune",
                              hint="increase --grid-points or relax the specs")
    tol = {"gm": 0.99, "pm": 0.5}
    if margins.gain_margin < gain_margin * tol["gm"] or \
            margins.phase_margin_deg < phase_margin_deg - tol["pm"]:
        warnings.append(f"re-checked margins (GM {margins.gain_margin:.3g}, PM "
                        f"{margins.phase_margin_deg:.3g} deg) fall short of the specs between "
                        "grid points; increase --grid-points")

    # --- DOB (Eqs. 12-13, Proposition 1) and feedforward (Eq. 14) --------------------------------
    dob = feedforward = None
    blocks: dict[str, Tf] = {"feedback": c_tf}
    pm_tf: Tf | None = None
    if plant.model is not None:
        pm_tf = (np.asarray(plant.model.num, float), np.asarray(plant.model.den, float))
    if (dob_cutoff_hz is not None or ff_cutoff_hz is not None) and pm_tf is None:
        warnings.append("no parametric model P_m in the plant: DOB and feedforward, which "
                        "invert P_m, were not designed")
        dob_cutoff_hz = ff_cutoff_hz = None
    q_tf: Tf | None = None
    if dob_cutoff_hz is not None:
        assert pm_tf is not None and plant.model is not None
        dob, q_tf = _design_dob(pm_tf, c_tf, float(plant.model.delay_s), dob_cutoff_hz,
                                dob_uncertainty, fine, where)
        blocks["dob_q"] = q_tf
        blocks["dob_q_inverse_plant"] = tf_mul(q_tf, tf_inv(pm_tf))
    qc_tf: Tf | None = None
    if ff_cutoff_hz is not None:
        assert pm_tf is not None
        order = max(relative_degree(*pm_tf), 1)
        qc_tf = butterworth(order, 2 * np.pi * ff_cutoff_hz)
        f_tf = tf_mul(qc_tf, tf_inv(pm_tf))
        feedforward = FeedforwardDesign(cutoff_hz=ff_cutoff_hz, order=order,
                                        num=f_tf[0].tolist(), den=f_tf[1].tolist())
        blocks["feedforward"] = f_tf

    # --- predicted closed-loop figures ---------------------------------------------------------
    w_tr = np.array([2 * np.pi * tracking_frequency_hz])
    if source == "model":
        L_tr = loop_fn(w_tr)
    else:
        L_tr = freq_response(*c_tf, w_tr) * np.interp(w_tr, omega, p_resp)
    tracking = {"frequency_hz": tracking_frequency_hz, "amplitude": tracking_amplitude,
                "pid_error_amplitude": float(np.abs(1 / (1 + L_tr[0])) * tracking_amplitude)}
    bw_ff = None
    if qc_tf is not None:
        qc_tr = freq_response(*qc_tf, w_tr)[0]
        tracking["pid_ff_error_amplitude"] = float(
            abs((1 - qc_tr) / (1 + L_tr[0])) * tracking_amplitude)
        qc_fine = freq_response(*qc_tf, fine)
        bw_ff = bandwidth_hz((L_fine + qc_fine) / (1 + L_fine), fine)
    predicted = Predicted(
        gain_margin=_finite(margins.gain_margin),
        gain_margin_db=_finite(margins.gain_margin_db),
        phase_margin_deg=_finite(margins.phase_margin_deg),
        crossover_hz=_finite(float(np.min(margins.gain_crossovers_rad_s)) / (2 * np.pi)
                             if margins.gain_crossovers_rad_s.size else None),
        phase_crossover_hz=_finite(margins.phase_crossover_hz),
        delay_margin_s=_finite(margins.delay_margin_s),
        bandwidth_hz=_finite(bw), bandwidth_with_ff_hz=_finite(bw_ff) if bw_ff else None,
        peak_sensitivity=_finite(margins.peak_sensitivity), closed_loop_stable=stable,
        tracking_sine=tracking,
    )
    discrete = discretize_blocks(blocks, sample_rate_hz, discretization,
                                 prewarp_hz=margins.crossover_hz
                                 if np.isfinite(margins.crossover_hz) else crossover_hz)
    controller = Controller(
        strategy="pid",
        plant_units=plant.units,
        feedback=TransferFunctionData(num=c_tf[0].tolist(), den=c_tf[1].tolist()),
        pid=PidGains(kp=kp, ki=ki, kd=kd, derivative_pole_rad_s=W),
        dob=dob,
        feedforward=feedforward,
        discrete=discrete,
        predicted=predicted,
        specs={"gain_margin": gain_margin, "phase_margin_deg": phase_margin_deg,
               "crossover_hz": crossover_hz, "derivative_pole_rad_s": W,
               "dob_cutoff_hz": dob_cutoff_hz, "ff_cutoff_hz": ff_cutoff_hz,
               "sample_rate_hz": sample_rate_hz, "grid_points": int(omega.size),
               "design_on": source, "discretization": discretization},
        solver=SolverRecord(name=lp.solver, status=lp.status, solve_time_s=lp.solve_time_s,
                            iterations=lp.iterations, objective=float(ki),
                            grid_points=int(omega.size)),
        warnings=warnings,
    )
    return PidDesign(controller, omega, p_resp, lines, wc, margins)


def _finite(x: float | None) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def _design_dob(pm_tf: Tf, c_tf: Tf, delay_s: float, cutoff_hz: float, uncertainty: float,
                omega: NDArray[np.float64], where: str) -> tuple[DobDesign, Tf]:
    """Q (Eq. 12) of order = relative degree of P_m, and the checks of Proposition 1."""
    num, den = pm_tf
    order = relative_degree(num, den)
    if order < 1:
        raise InputError("the DOB needs a strictly proper P_m (Q/P_m must be proper)",
                         where=where, hint="use --no-dob")
    zeros = np.roots(num) if np.count_nonzero(num) > 1 else np.array([])
    if zeros.size and np.any(zeros.real >= 0):
        shown = ", ".join(f"{z:.4g}" for z in zeros[zeros.real >= 0][:3])
        raise InputError(f"the DOB inverts P_m, which must be minimum phase (Proposition 1); "
                         f"found zeros with Re >= 0: {shown}", where=f"{where}: model.num",
                         hint="use --no-dob")
    # Proposition 1, condition 3 (Eq. 16): P_f = D_q(s,1) + R_d N_q(s,1) Hurwitz for |R_d|<=r.
    _, dq1 = butterworth(order, 1.0)
    rds = np.linspace(-uncertainty, uncertainty, 41)
    hurwitz = all(is_hurwitz(np.polyadd(dq1, [rd])) for rd in rds)
    if not hurwitz:
        raise InfeasibleError(f"P_f(s) of Eq. 16 is not Hurwitz for |R_d| <= {uncertainty}",
                              where="dob")
    q = butterworth(order, 2 * np.pi * cutoff_hz)
    stable_with_delay = dob_loop_stable(c_tf, pm_tf, q, delay_s, omega)
    if not stable_with_delay:
        raise InfeasibleError(f"the loop with the DOB at {cutoff_hz:g} Hz is unstable with the "
                              f"plant's {delay_s:.3g} s delay, which the DOB does not invert",
                              where="dob", hint="lower --dob-cutoff-hz or use --no-dob")
    qinv = tf_mul(q, tf_inv(pm_tf))
    design = DobDesign(
        cutoff_hz=cutoff_hz, order=order,
        q=TransferFunctionData(num=q[0].tolist(), den=q[1].tolist()),
        q_inverse_plant=TransferFunctionData(num=qinv[0].tolist(), den=qinv[1].tolist()),
        robust_stability={"pf_hurwitz": hurwitz, "rd_bound": uncertainty,
                          "plant_minimum_phase": True, "plant_stable": True,
                          "stable_with_delay": stable_with_delay, "delay_s": delay_s},
    )
    return design, q

