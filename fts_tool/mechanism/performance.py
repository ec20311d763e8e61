"""Performance of a mechanism design: k_in, k_out, A_r, modes, stroke, stress, fatigue.

Definitions (FTS paper Sec. II-A):
- k_in = 1/u_x,18 under F_18 = [1, 0, l18] (unit PEA force with its moment arm);
- A_r = u_x,4 / u_x,18 for that load; parasitic ratio = |u_y,4 / u_x,4|;
- k_out = 1/u_x,4 under F_4 = [1, 0, 0] with the input free;
- f1, f2 from det(K - w^2 M) = 0;
- stroke s = k_p d_o A_r / (k_p + k_in) (Eq. 3), the PEA a spring k_p with free stroke d_o;
- hinge stress at full stroke sigma = K_t (6 M_c/(b t^2) + |N|/(b t)), M_c the bending moment
  at the notch centre; leaves 6 M/(b t^2) + |N|/(b t) at their roots;
- Goodman safety factor for the 0 -> sigma_max cycle (Eq. 4):
  S_f = (K_f sigma/(2 sigma_e) + K_f sigma/(2 sigma_u))^-1.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .elements import circular_notch_kt
from .model import Mechanism

__all__ = ["Actuator", "Fatigue", "Performance", "evaluate", "goodman_safety_factor",
           "eq3_stroke", "pea_spring_stroke"]


@dataclass(frozen=True)
class Actuator:
    """PEA and amplifier (FTS paper Sec. II-A, IV: PI P-887.51, amplifier gain 10).

    Attributes
    ----------
    stiffness_n_per_m : float
        PEA stiffness k_p (N/m), default 100e6.
    free_stroke_m : float
        PEA free stroke d_o (m) at `max_voltage_v`, default 15e-6.
    max_voltage_v : float
        Voltage at the PEA for the full free stroke (V), default 100.
    amplifier_gain : float
        Voltage gain of the amplifier (V/V), default 10.
    capacitance_f : float
        PEA capacitance C_p (F), default 3.1e-6 (datasheet).
    amplifier_resistance_ohm : float
        Amplifier output resistance R_a (ohm), default 48: not in the paper, chosen so that
        R_a C_p matches the identified tau of Eq. 19.
    damping_ratio : float
        Damping ratio of the predicted plant, default 0.008 (the identified xi of Eq. 19).
    """

    stiffness_n_per_m: float = 100e6
    free_stroke_m: float = 15e-6
    max_voltage_v: float = 100.0  # at the PEA for the full free stroke
    amplifier_gain: float = 10.0
    capacitance_f: float = 3.1e-6
    # R_a is not in the paper: 48 ohm was chosen so that R_a C_p = 1.49e-4 s matches the
    # *identified* tau of Eq. 19 (1.5e-4 s); C_p is the P-887.51 datasheet value
    amplifier_resistance_ohm: float = 48.0
    damping_ratio: float = 0.008  # the *identified* xi of Eq. 19, an input of the predicted plant


@dataclass(frozen=True)
class Fatigue:
    """Fatigue data of spring steel for Eq. 4 (FTS paper Sec. II-B).

    Attributes
    ----------
    k_f : float
        Fatigue notch factor K_f, default 1.4.
    ultimate_pa : float
        Ultimate tensile strength sigma_u (Pa), default 1274e6.
    endurance_pa : float
        Endurance limit sigma_e (Pa), default 700e6.
    """

    k_f: float = 1.4
    ultimate_pa: float = 1274e6
    endurance_pa: float = 700e6


def eq3_stroke(k_in: NDArray | float, amplification: NDArray | float,
               actuator: Actuator = Actuator()) -> NDArray:
    """The stroke term of Eq. 3, s = k_p d_o A_r / (k_p + k_in): the PEA a spring k_p with free
    stroke d_o working against the input stiffness (a one-DOF reading of the mechanism).

    Parameters
    ----------
    k_in : array_like
        Input stiffness (N/m), scalar or shape (B,).
    amplification : array_like
        Displacement amplification ratio A_r (output over input), broadcastable with `k_in`.
    actuator : Actuator, optional
        Supplies k_p (``stiffness_n_per_m``) and d_o (``free_stroke_m``); default the
        P-887.51 values of :class:`Actuator`.

    Returns
    -------
    numpy.ndarray
        The output stroke s (m), shape ``broadcast(k_in, amplification).shape``.
    """
    kp, d0 = actuator.stiffness_n_per_m, actuator.free_stroke_m
    return np.asarray(kp * d0 * np.asarray(amplification, float) / (kp + np.asarray(k_in,
                                                                                   float)))


def pea_spring_stroke(mech: Mechanism, values: dict[str, Any],
                      actuator: Actuator = Actuator()) -> float:
    """Output stroke of the assembled mechanism (Eq. 1) with the PEA as a spring along its line
    of action: (K + k_p d d^T) u = k_p d_o d, d = the unit x-force plus its moment arm l18 at
    the input node (the PEA's extension is d^T u = x_18 + l18 theta_18). One design.

    Eq. 3 equals this solve when its k_in and A_r are taken along d (Sherman-Morrison); with the
    paper's k_in = 1/u_x,18 and A_r = u_x,4/u_x,18 it differs by the moment arm's share.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    values : dict of str to Any
        Parameter values overriding the mechanism's defaults (SI), scalars (given arrays,
        only the batch's first design is solved).
    actuator : Actuator, optional
        Supplies k_p (``stiffness_n_per_m``) and d_o (``free_stroke_m``); default
        :class:`Actuator`.

    Returns
    -------
    float
        The x displacement of the output node (m).
    """
    asm = mech.assemble(values)
    free, kff, _ = asm.reduced()
    arm = float(np.asarray(mech.input_moment_arm(asm.params), float).ravel()[0])
    d = np.zeros(asm.K.shape[1])
    d[mech.dof(mech.input_node, 0)] = 1.0
    d[mech.dof(mech.input_node, 2)] = arm
    kp, d0 = actuator.stiffness_n_per_m, actuator.free_stroke_m
    df = d[free]
    u = np.zeros(asm.K.shape[1])
    u[free] = np.linalg.solve(kff[0] + kp * np.outer(df, df), kp * d0 * df)
    return float(u[mech.dof(mech.output_node, 0)])


def goodman_safety_factor(sigma_max: NDArray | float, f: Fatigue = Fatigue()) -> NDArray:
    """Eq. 4 for a 0 -> sigma_max cycle (alternating = mean = sigma_max/2).

    S_f = (K_f sigma_max / (2 sigma_e) + K_f sigma_max / (2 sigma_u))^-1.

    Parameters
    ----------
    sigma_max : array_like
        Peak stress of the cycle (Pa), any shape.
    f : Fatigue, optional
        Fatigue notch factor K_f, endurance limit sigma_e and ultimate strength sigma_u; default
        the spring-steel values of :class:`Fatigue`.

    Returns
    -------
    numpy.ndarray
        The safety factor (dimensionless), shape of `sigma_max`; ``inf`` where it is 0.
    """
    s = np.asarray(sigma_max, float)
    with np.errstate(divide="ignore"):
        return 1.0 / (f.k_f * s / (2 * f.endurance_pa) + f.k_f * s / (2 * f.ultimate_pa))


@dataclass(frozen=True)
class Performance:
    """Performance of a batch of B designs; every array has shape (B,).

    ``mode_shapes`` (B, 3N, n_modes), ``static_shape`` (B, 3N) and ``coordinates`` (node ->
    (x, y) arrays) are there when asked for.

    Attributes
    ----------
    k_in_n_per_m : numpy.ndarray
        Input stiffness 1/u_x,in under the unit PEA load (N/m).
    k_out_n_per_m : numpy.ndarray
        Output stiffness 1/u_x,out under a unit output force, the input free (N/m).
    amplification : numpy.ndarray
        Displacement amplification A_r = u_x,out / u_x,in under the PEA load.
    f1_hz : numpy.ndarray
        First natural frequency (Hz).
    f2_hz : numpy.ndarray or None
        Second natural frequency (Hz); ``None`` when only one mode was computed.
    stroke_m : numpy.ndarray
        Output stroke of Eq. 3 (m).
    parasitic_ratio : numpy.ndarray
        abs(u_y,out / u_x,out) under the PEA load.
    max_stress_pa : numpy.ndarray
        Peak stress over the flexures with the input driven through d_o (Pa).
    max_stress_element : numpy.ndarray
        Name of the element where that peak is (object array of str).
    fatigue_safety_factor : numpy.ndarray
        Goodman safety factor of Eq. 4 for that peak.
    mode_shapes : numpy.ndarray or None
        Mode shapes (B, 3N, n_modes) over all DOFs (zero on grounded ones).
    static_shape : numpy.ndarray or None
        Displacements (B, 3N) with the input driven through d_o.
    coordinates : dict of int to (numpy.ndarray, numpy.ndarray), or None
        Node id -> (x, y) coordinate arrays (m), each of shape (B,).
    """

    k_in_n_per_m: NDArray[np.float64]
    k_out_n_per_m: NDArray[np.float64]
    amplification: NDArray[np.float64]
    f1_hz: NDArray[np.float64]
    f2_hz: NDArray[np.float64] | None
    stroke_m: NDArray[np.float64]
    parasitic_ratio: NDArray[np.float64]
    max_stress_pa: NDArray[np.float64]
    max_stress_element: NDArray[Any]
    fatigue_safety_factor: NDArray[np.float64]
    mode_shapes: NDArray[np.float64] | None = None
    static_shape: NDArray[np.float64] | None = None
    coordinates: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] | None = None

    def first(self, name: str) -> Any:
        """The value of ``name`` for the first design, as a Python scalar."""
        v = np.asarray(getattr(self, name)).ravel()[0]
        return v.item() if hasattr(v, "item") else v

    def record(self) -> dict[str, Any]:
        """The first design's figures by name (the fields of MechanismPerformance)."""
        skip = {"mode_shapes", "static_shape", "coordinates"}
        return {f.name: self.first(f.name) for f in fields(self) if f.name not in skip}


def evaluate(mech: Mechanism, values: dict[str, Any], actuator: Actuator = Actuator(),
             fatigue: Fatigue = Fatigue(), *, n_modes: int = 2,
             with_shapes: bool = False) -> Performance:
    """Performance of one design or a batch (arrays of shape (B,) in ``values``).

    Two static load cases are solved: the unit PEA load [F_x = 1, M = l18] at the input node
    (giving k_in, A_r, the parasitic ratio and, scaled to the input displacement d_o, the
    stresses and the fatigue safety factor), and a unit x force at the output node with the
    input free (k_out). The stroke is Eq. 3 (:func:`eq3_stroke`); the modes come from the
    generalised eigenproblem of the assembled K and M.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    values : dict of str to Any
        Parameter values overriding the mechanism's defaults (SI: m, kg); each a scalar or an
        array of shape (B,) for a batch.
    actuator : Actuator, optional
        PEA stiffness and free stroke; default :class:`Actuator`.
    fatigue : Fatigue, optional
        Data of Eq. 4; default :class:`Fatigue`.
    n_modes : int, optional
        Number of natural frequencies computed (default 2); ``f2_hz`` is ``None`` when it is 1.
    with_shapes : bool, optional
        Also return the mode shapes, the static shape at full stroke and the node coordinates.
        Default ``False``.

    Returns
    -------
    Performance
        Every figure as an array of shape (B,) (B = 1 for scalar values): stiffnesses (N/m),
        amplification, f1 and f2 (Hz), stroke (m), parasitic ratio, peak stress (Pa) and the
        element where it occurs, fatigue safety factor.

    Raises
    ------
    InputError
        From the assembly and solve: an unknown parameter name, a non-positive element size, a
        hinge whose nodes are not 2R apart, a zero-length element, or a singular stiffness (a
        mechanism mode).
    """
    asm = mech.assemble(values)
    p = asm.params
    n_in, n_out = mech.input_node, mech.output_node
    arm = np.asarray(mech.input_moment_arm(p), float)
    u_in, u_out = asm.solve({(n_in, 0): 1.0, (n_in, 2): arm}, {(n_out, 0): 1.0})
    x_in = u_in[:, mech.dof(n_in, 0)]
    x4 = u_in[:, mech.dof(n_out, 0)]
    k_in = 1.0 / x_in
    amp = x4 / x_in
    k_out = 1.0 / u_out[:, mech.dof(n_out, 0)]
    freqs, shapes = asm.modes(n_modes, shapes=with_shapes)
    d0 = actuator.free_stroke_m
    stroke = eq3_stroke(k_in, amp, actuator)
    # stress at full stroke: the paper's load case (Sec. II-B), the input node displaced by
    # the PEA's free stroke d_o (conservative: the loaded stroke is d_o k_p/(k_p + k_in))
    scale = d0 / x_in
    sig = _max_stress(asm, u_in * scale[:, None])
    return Performance(
        k_in_n_per_m=k_in, k_out_n_per_m=k_out, amplification=amp, f1_hz=freqs[:, 0],
        f2_hz=freqs[:, 1] if n_modes > 1 else None, stroke_m=stroke,
        parasitic_ratio=np.abs(u_in[:, mech.dof(n_out, 1)] / x4),
        max_stress_pa=sig["max"], max_stress_element=sig["where"],
        fatigue_safety_factor=goodman_safety_factor(sig["max"], fatigue),
        mode_shapes=shapes if with_shapes else None,
        static_shape=u_in * scale[:, None] if with_shapes else None,
        coordinates=asm.xy if with_shapes else None)


def _max_stress(asm: Any, u: NDArray[np.float64]) -> dict[str, Any]:
    b = np.asarray(asm.params["b"], float).reshape(-1, 1) * np.ones((u.shape[0], 1))
    best = np.zeros(u.shape[0])
    where = np.full(u.shape[0], "", dtype=object)
    for kind, group, Ke, lam, idx, sz in asm.info:
        if kind == "rigid":
            continue
        ue = np.einsum("beij,bej->bei", lam, u[:, idx])  # local displacements (B, n_e, 6)
        fe = np.einsum("beij,bej->bei", Ke, ue)  # local end forces [i; j]
        fxj, fyj, mj = fe[..., 3], fe[..., 4], fe[..., 5]
        t = sz["thickness"]
        if kind == "hinge":
            R = sz["radius"]
            mc = np.abs(mj + fyj * R)  # M(x) = M_j + F_y,j (l - x), at the centre x = R
            s = circular_notch_kt(R, t) * (6 * mc / (b * t**2) + np.abs(fxj) / (b * t))
        else:
            s = 6 * np.maximum(np.abs(fe[..., 2]), np.abs(mj)) / (b * t**2) + np.abs(fxj) / (
                b * t)
        k = np.argmax(s, axis=1)
        smax = s[np.arange(s.shape[0]), k]
        better = smax > best
        best = np.where(better, smax, best)
        names = np.array([e.name for e in group], dtype=object)
        where = np.where(better, names[k], where)
    return {"max": best, "where": where}
