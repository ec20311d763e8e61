"""Disturbance observer of the FTS paper (Sec. III-B, Eqs. 12-13, Proposition 1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..artefacts import DobDesign, DobRobustness, TransferFunctionData
from ..errors import InfeasibleError, InputError
from ..lti import (
    PlantView,
    Tf,
    analyse_loop,
    butterworth,
    input_loop_controller,
    is_hurwitz,
)

__all__ = ["DobParts", "design_dob", "dob_loop_stable", "dob_input_loop", "q_over"]


def q_over(q: Tf, pm: Tf) -> Tf:
    """Q/P_m in product form (the poles of P_m its zeros): the expanded polynomial of a high
    relative degree spans tens of decades (34 for a voice coil with three modes), and its
    realisation, truncated to double precision, is another filter.

    Parameters
    ----------
    q : Tf
        The DOB's (or the feedforward's) low-pass Q(s), of relative degree at least that of
        ``pm``.
    pm : Tf
        The nominal plant P_m(s), minimum phase (its zeros become poles); its delay is not
        used.

    Returns
    -------
    Tf
        Q/P_m in zero-pole-gain form: zeros those of Q and the poles of P_m, poles those of
        Q and the zeros of P_m, gain k_Q/k_Pm; no delay. Proper when the relative degree of
        Q is at least that of P_m.
    """
    return Tf.from_zpk(np.concatenate([q.zeros, pm.poles]),
                       np.concatenate([q.poles, pm.zeros]), q.k / pm.k)


@dataclass(frozen=True)
class DobParts:
    """Q and Q/P_m as transfer functions, with the artefact record."""

    q: Tf
    q_inverse_plant: Tf
    record: DobDesign


def dob_input_loop(c: Tf, pm: Tf, q: Tf, plant: Tf, omega: NDArray[np.float64]
                   ) -> NDArray[np.complex128]:
    """L_u(jw) = (C + Q/P_m) P / (1 - Q): the loop broken at the plant input with the DOB.

    With u = (C e - (Q/P_m) y + ...)/(1 - Q), this is the loop the plant P sees.

    Parameters
    ----------
    c : Tf
        The feedback controller C(s).
    pm : Tf
        The nominal plant P_m(s) that the DOB inverts (through Q/P_m).
    q : Tf
        The DOB's low-pass Q(s).
    plant : Tf
        The plant P(s) the loop is closed on (with its delay, if any).
    omega : (n,) ndarray of float
        Frequencies, rad/s.

    Returns
    -------
    (n,) ndarray of complex
        L_u(j omega), dimensionless.
    """
    k = input_loop_controller(c, q, q_over(q, pm))
    return np.asarray(k.response(omega) * plant.response(omega), dtype=complex)


def dob_loop_stable(c: Tf, pm: Tf, q: Tf, delay_s: float, omega: NDArray[np.float64]) -> bool:
    """Closed-loop stability of the feedback + DOB on the plant P_m(s) exp(-s T).

    1 - Q has one zero at s = 0 and C one pole there; the count (closed-loop poles without a
    delay, the Nyquist criterion on a grid it extends itself with one) is that of
    :func:`fts_tool.lti.analyse_loop`.

    Parameters
    ----------
    c : Tf
        The feedback controller C(s).
    pm : Tf
        The nominal plant P_m(s), both inverted by the DOB and the plant of the loop (its
        own delay replaced by ``delay_s``).
    q : Tf
        The DOB's low-pass Q(s).
    delay_s : float
        The plant's delay T, s, which the DOB does not invert.
    omega : (n,) ndarray of float
        The analysis grid, rad/s.

    Returns
    -------
    bool
        True when the continuous closed loop with C, the DOB and P_m(s) e^{-s T} is stable.
    """
    view = PlantView.of_model(pm.with_delay(delay_s))
    return analyse_loop(input_loop_controller(c, q, q_over(q, pm)), view, omega).stable


def design_dob(pm: Tf, c: Tf, delay_s: float, cutoff_hz: float, uncertainty: float,
               omega: NDArray[np.float64]) -> DobParts:
    """Q (Eq. 12) of order = relative degree of P_m, and the checks of Proposition 1.

    Q is the unit-DC-gain Butterworth low-pass of that order at ``cutoff_hz``. Checked: P_m
    strictly proper and minimum phase, Eq. 16 (P_f = D_q(s, 1) + R_d N_q(s, 1) Hurwitz on
    41 values of R_d in [-``uncertainty``, ``uncertainty``]), and the stability of the loop
    with C and the DOB on P_m(s) e^{-s T} (:func:`dob_loop_stable`). The stability of P_m
    itself is recorded, not required.

    Parameters
    ----------
    pm : Tf
        The nominal plant P_m(s) the DOB inverts (delay-free part used).
    c : Tf
        The feedback controller C(s) the DOB is added to.
    delay_s : float
        The plant's delay T, s, for the stability check.
    cutoff_hz : float
        Q's -3 dB frequency, Hz.
    uncertainty : float
        r, the bound on |R_d| (the normalised plant uncertainty of Proposition 1) for which
        P_f must stay Hurwitz.
    omega : (n,) ndarray of float
        The analysis grid for the stability check, rad/s.

    Returns
    -------
    DobParts
        Q(s), Q/P_m in product form (:func:`q_over`) and the artefact record
        (:class:`~fts_tool.artefacts.DobDesign`, with the robustness checks).

    Raises
    ------
    InputError
        P_m is not strictly proper, or has zeros with Re >= 0 (not minimum phase).
    InfeasibleError
        P_f of Eq. 16 is not Hurwitz for some |R_d| <= ``uncertainty``, or the loop with the
        DOB is unstable with the plant's delay.
    """
    order = pm.relative_degree
    if order < 1:
        raise InputError("the DOB needs a strictly proper P_m (Q/P_m must be proper)",
                         where="${plant}", hint="turn the DOB off (${dob_cutoff_hz})")
    zeros = pm.zeros
    if zeros.size and np.any(zeros.real >= 0):
        shown = ", ".join(f"{z:.4g}" for z in zeros[zeros.real >= 0][:3])
        raise InputError(f"the DOB inverts P_m, which must be minimum phase (Proposition 1); "
                         f"found zeros with Re >= 0: {shown}", where="${plant}: model.num",
                         hint="turn the DOB off (${dob_cutoff_hz})")
    # Proposition 1, condition 3 (Eq. 16): P_f = D_q(s,1) + R_d N_q(s,1) Hurwitz for |R_d|<=r.
    dq1 = butterworth(order, 1.0).den
    rds = np.linspace(-uncertainty, uncertainty, 41)
    hurwitz = all(is_hurwitz(np.polyadd(dq1, [rd])) for rd in rds)
    if not hurwitz:
        raise InfeasibleError(f"P_f(s) of Eq. 16 is not Hurwitz for |R_d| <= {uncertainty}",
                              where="dob")
    q = butterworth(order, 2 * np.pi * cutoff_hz)
    stable = dob_loop_stable(c, pm, q, delay_s, omega)
    if not stable:
        raise InfeasibleError(f"the loop with the DOB at {cutoff_hz:g} Hz is unstable with the "
                              f"plant's {delay_s:.3g} s delay, which the DOB does not invert",
                              where="dob", hint="lower ${dob_cutoff_hz} or turn the DOB off")
    qinv = q_over(q, pm)
    record = DobDesign(
        cutoff_hz=cutoff_hz, order=order,
        q=TransferFunctionData(num=q.num.tolist(), den=q.den.tolist()),
        q_inverse_plant=TransferFunctionData(num=qinv.num.tolist(), den=qinv.den.tolist()),
        robust_stability=DobRobustness(pf_hurwitz=hurwitz, rd_bound=uncertainty,
                                       plant_minimum_phase=True,
                                       plant_stable=bool(np.all(pm.poles.real < 0)),
                                       stable_with_delay=stable, delay_s=delay_s))
    return DobParts(q, qinv, record)
