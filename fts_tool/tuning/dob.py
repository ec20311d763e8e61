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
    realisation, truncated to double precision, is another filter."""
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
    """
    k = input_loop_controller(c, q, q_over(q, pm))
    return np.asarray(k.response(omega) * plant.response(omega), dtype=complex)


def dob_loop_stable(c: Tf, pm: Tf, q: Tf, delay_s: float, omega: NDArray[np.float64]) -> bool:
    """Closed-loop stability of the feedback + DOB on the plant P_m(s) exp(-s T).

    1 - Q has one zero at s = 0 and C one pole there; the count (closed-loop poles without a
    delay, the Nyquist criterion on a grid it extends itself with one) is that of
    :func:`fts_tool.lti.analyse_loop`.
    """
    view = PlantView.of_model(pm.with_delay(delay_s))
    return analyse_loop(input_loop_controller(c, q, q_over(q, pm)), view, omega).stable


def design_dob(pm: Tf, c: Tf, delay_s: float, cutoff_hz: float, uncertainty: float,
               omega: NDArray[np.float64]) -> DobParts:
    """Q (Eq. 12) of order = relative degree of P_m, and the checks of Proposition 1."""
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
