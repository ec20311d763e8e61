"""Closed forms of the IFF paper for the single-DOF positioner of Sec. 2 (Eqs. 8-17, 27)."""

from __future__ import annotations

import math

from ..errors import InputError
from ..lti import SingleDof

__all__ = ["ciff_closed_form", "oiff_closed_form", "beta_for_damping", "extra_pole_cardano"]


def ciff_closed_form(p: SingleDof) -> dict[str, float]:
    """Eq. 8 pole/zero, Eq. 11 maximum damping and Eq. 12 optimal gain (c_f neglected).

    (The tracking loop's stability bound, Eq. 25, is evaluated in ``tuning.iff._integral``: as
    printed it is K_a times too large; see the comment there and docs/reproduction.md.)

    Parameters
    ----------
    p : SingleDof
        Mass (kg), flexure and actuator stiffness (N/m); the damping c_f is not used.

    Returns
    -------
    dict of str to float
        ``pole_rad_s`` w_1 = sqrt((K_a + k_f)/M) and ``zero_rad_s`` z_1 = sqrt(k_f/M), rad/s;
        ``damping_max`` (w_1 - z_1)/(2 z_1), dimensionless; ``gain`` w_1 sqrt(w_1/z_1), the
        integral-force-feedback gain that reaches it, rad/s.
    """
    w1 = math.sqrt(p.stiffness_n_per_m / p.mass_kg)
    z1 = math.sqrt(p.flexure_stiffness_n_per_m / p.mass_kg)
    return {"pole_rad_s": w1, "zero_rad_s": z1, "damping_max": (w1 - z1) / (2 * z1),
            "gain": w1 * math.sqrt(w1 / z1)}


def beta_for_damping(p: SingleDof, damping: float) -> float:
    """Eq. 17: beta = -K_a + K_a v (2 zeta_d + 1)^2 / (4 zeta_d (1 + zeta_d)), v = K_a/k.

    Parameters
    ----------
    p : SingleDof
        Flexure and actuator stiffness, N/m (k = K_a + k_f).
    damping : float
        zeta_d, the maximum damping wanted (> 0), dimensionless.

    Returns
    -------
    float
        beta, N/m: the high-pass parameter of the modified IFF whose maximum damping
        (Eq. 14) is ``damping``.
    """
    ka = p.actuator_stiffness_n_per_m
    v = ka / p.stiffness_n_per_m
    return -ka + ka * v * (2 * damping + 1) ** 2 / (4 * damping * (1 + damping))


def oiff_closed_form(p: SingleDof, beta: float) -> dict[str, float]:
    """Eq. 13 zero, Eq. 14 maximum damping and Eq. 16 gain for a given beta.

    Parameters
    ----------
    p : SingleDof
        Mass (kg), flexure and actuator stiffness (N/m); the damping c_f is not used.
    beta : float
        The modified IFF's parameter beta, N/m (K_a + beta > 0).

    Returns
    -------
    dict of str to float
        ``beta`` as given; ``zero_rad_s`` the zero z_h = w_1 sqrt(1 - K_a^2/((K_a + beta) k))
        and ``pole_rad_s`` w_1 = sqrt(k/M), rad/s; ``damping_max`` (w_1 - z_h)/(2 z_h);
        ``gain`` w_1 sqrt(w_1/z_h), rad/s.
    """
    ka = p.actuator_stiffness_n_per_m
    k = p.stiffness_n_per_m
    w1 = math.sqrt(k / p.mass_kg)
    zh = math.sqrt(w1**2 * (1 - ka / (ka + beta) * ka / k))
    return {"beta": beta, "zero_rad_s": zh, "damping_max": (w1 - zh) / (2 * zh),
            "gain": w1 * math.sqrt(w1 / zh), "pole_rad_s": w1}


def extra_pole_cardano(p: SingleDof, gain: float, beta: float) -> float:
    """Eq. 27: the real root -p of the damping loop's cubic by Cardano's method; returns p > 0.

    a = K + c/M, b = (k + c K)/M, c' = K (k (K_a + beta) - K_a^2) / (M (K_a + beta)).

    Parameters
    ----------
    p : SingleDof
        Mass (kg), stiffnesses (N/m) and damping c (N s/m) of the positioner.
    gain : float
        K, the IFF gain, rad/s.
    beta : float
        The modified IFF's parameter beta, N/m.

    Returns
    -------
    float
        p, rad/s: minus the cubic's real root (positive for a stable extra pole).

    Raises
    ------
    InputError
        The cubic's discriminant is negative: three real roots, so no single extra pole.
    """
    m, ka, cf = p.mass_kg, p.actuator_stiffness_n_per_m, p.damping_n_s_per_m
    k = p.stiffness_n_per_m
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
