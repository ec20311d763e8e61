"""Plant models of integral force feedback (IFF paper, Teo et al. 2014, Secs. 2-3).

A :class:`ForceLoopPlant` is the pair G_d = d/v (position) and G_f = F_s/v (collocated force)
sharing the actuator input v. The damping loop (Eq. 15) is

    v = C_d2 (u - F_s - beta v),   C_d2 = K / ((g_inf + beta) s),

with g_inf = G_f(inf) (= K_a for the model of Sec. 2), whose closed-loop poles are the roots of
s D_f (g_inf + beta) + K (N_f + beta D_f); the tracking loop sees u -> d,
C_d2 G_d / (1 + C_d2 (G_f + beta)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .tf import Tf, poly_add, poly_mul, roots

__all__ = [
    "SingleDof",
    "ForceLoopPlant",
    "single_dof_plant",
    "damping_loop_poly",
    "damping_loop_poles",
    "damping_loop_poles_batch",
    "first_mode_damping",
    "damped_plant",
    "check_interlacing",
]


@dataclass(frozen=True)
class SingleDof:
    """Single-DOF positioner of the IFF paper, Sec. 2 (SI units)."""

    mass_kg: float
    flexure_stiffness_n_per_m: float
    actuator_stiffness_n_per_m: float
    damping_n_s_per_m: float

    @property
    def stiffness_n_per_m(self) -> float:
        """k = K_a + k_f."""
        return self.actuator_stiffness_n_per_m + self.flexure_stiffness_n_per_m


@dataclass(frozen=True)
class ForceLoopPlant:
    """G_d = d/v (position) and G_f = F_s/v (collocated force), sharing the input v."""

    position: Tf
    force: Tf
    physical: SingleDof | None = None

    @property
    def force_hf_gain(self) -> float:
        """g_inf = lim G_f(s), s -> inf (K_a for the model of Sec. 2)."""
        return self.force.hf_gain()

    @property
    def force_dc_gain(self) -> float:
        """G_f(0)."""
        return self.force.dc_gain()


def single_dof_plant(p: SingleDof) -> ForceLoopPlant:
    """The IFF paper's single-DOF plant, Eqs. 3-7.

    G_dFa = 1/(M s^2 + c s + k), G_FsFa = 1 - K_a G_dFa, and with F_a = K_a delta (Eq. 6)
    G_d = K_a G_dFa and G_Fsdelta = K_a G_FsFa.

    Parameters
    ----------
    p : SingleDof
        Mass (kg), flexure and actuator stiffness (N/m), damping (N s/m).

    Returns
    -------
    ForceLoopPlant
        Position G_d (m per m of actuator elongation) and force G_f (N per m) with ``physical``
        set to ``p``.
    """
    m, kf, ka, c = (p.mass_kg, p.flexure_stiffness_n_per_m, p.actuator_stiffness_n_per_m,
                    p.damping_n_s_per_m)
    den = np.array([m, c, ka + kf])
    return ForceLoopPlant(position=Tf([ka], den), force=Tf(ka * np.array([m, c, kf]), den),
                          physical=p)


def damping_loop_poly(plant: ForceLoopPlant, gain: float, beta: float) -> NDArray[np.float64]:
    """s D_f (g_inf + beta) + K (N_f + beta D_f): closed-loop poles of the damping loop (Eq. 15).

    Parameters
    ----------
    plant : ForceLoopPlant
        G_f = N_f / D_f is its force channel.
    gain : float
        K of the damping controller C_d2 = K / ((g_inf + beta) s).
    beta : float
        The feed-through beta of the damping loop.

    Returns
    -------
    (n,) ndarray of float
        The characteristic polynomial, descending powers of s (rad/s).
    """
    nf, df = plant.force.num, plant.force.den
    g = plant.force_hf_gain
    return poly_add(poly_mul([1.0, 0.0], df) * (g + beta), gain * poly_add(nf, beta * df))


def damping_loop_poles(plant: ForceLoopPlant, gain: float, beta: float
                       ) -> NDArray[np.complex128]:
    """Roots of :func:`damping_loop_poly`, rad/s.

    Parameters
    ----------
    plant : ForceLoopPlant
        The position and force channels.
    gain : float
        K of the damping controller.
    beta : float
        The feed-through beta.

    Returns
    -------
    ndarray of complex
        The damping loop's closed-loop poles, rad/s.
    """
    return roots(damping_loop_poly(plant, gain, beta))


def damping_loop_poles_batch(plant: ForceLoopPlant, gains: NDArray[np.float64], beta: float
                             ) -> NDArray[np.complex128]:
    """The damping loop's poles for every gain of ``gains`` at once, (m, n), rad/s.

    The characteristic polynomial is a (g_inf + beta) + K b with a = s D_f and
    b = N_f + beta D_f; its companion matrices (as :func:`numpy.roots` builds them) are
    solved in one batched eigenvalue call.

    Parameters
    ----------
    plant : ForceLoopPlant
        The position and force channels.
    gains : (m,) ndarray of float
        Values of K.
    beta : float
        The feed-through beta.

    Returns
    -------
    (m, n) ndarray of complex
        Row i: the poles for ``gains[i]``, rad/s (unsorted).
    """
    nf, df = plant.force.num, plant.force.den
    a = poly_mul([1.0, 0.0], df) * (plant.force_hf_gain + beta)
    b = poly_add(nf, beta * df)
    b = np.pad(b, (a.size - b.size, 0))
    k = np.asarray(gains, float)[:, None]
    p = a[None, :] + k * b[None, :]
    n = p.shape[1] - 1
    comp = np.zeros((k.shape[0], n, n))
    comp[:, 0, :] = -p[:, 1:] / p[:, :1]
    comp[:, np.arange(1, n), np.arange(n - 1)] = 1.0
    return np.asarray(np.linalg.eigvals(comp), dtype=complex)


def first_mode_damping(poles: NDArray[np.complex128]) -> float:
    """Damping of the first (lowest-frequency) complex pole pair: the mode IFF is tuned for.

    Higher modes keep their zero-pole interlacing and are damped too (Sec. 5.1), but less; the
    design target is the first resonance, as in the paper's Tables 1-2.

    Parameters
    ----------
    poles : ndarray of complex
        Closed-loop poles, rad/s.

    Returns
    -------
    float
        zeta = -Re(p)/|p| of the lowest complex pole; 1 when every pole is real, -1 when a pole
        is not in the open left half-plane.
    """
    if np.any(poles.real >= 0):
        return -1.0
    cx = poles[(poles.imag > 1e-9 * np.abs(poles))]
    if cx.size == 0:
        return 1.0
    first = cx[np.argmin(np.abs(cx))]
    return float(-first.real / abs(first))


def damped_plant(fp: ForceLoopPlant, gain: float, beta: float) -> Tf:
    """u -> d with the damping loop closed: C_d2 G_d / (1 + C_d2 (G_f + beta)).

    Parameters
    ----------
    fp : ForceLoopPlant
        The position and force channels.
    gain : float
        K of the damping controller C_d2 = K / ((g_inf + beta) s).
    beta : float
        The feed-through beta.

    Returns
    -------
    Tf
        The plant the tracking loop sees (common factors cancelled), s in rad/s.
    """
    nd, dd = fp.position.num, fp.position.den
    df = fp.force.den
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
    return Tf(np.real(kn * np.poly(zn)) if zn else np.array([kn]), np.real(np.poly(keep_d)))


def check_interlacing(force: Tf) -> None:
    """Refuse a force channel without zero-pole interlacing.

    Collocated force channels have alternating zeros and poles, zero first (IFF paper
    Sec. 5.1, [22]); without it IFF is not guaranteed stable.

    Parameters
    ----------
    force : Tf
        The collocated force channel G_f.

    Returns
    -------
    None

    Raises
    ------
    InputError
        The zeros and poles (by frequency) do not alternate zero first, one is unstable, or the
        DC gain is not positive.
    """
    zeros, poles = force.zeros, force.poles
    zw = np.sort(np.abs(zeros[zeros.imag > 0]))
    pw = np.sort(np.abs(poles[poles.imag > 0]))
    seq = sorted([(w, "z") for w in zw] + [(w, "p") for w in pw])
    kinds = "".join(k for _, k in seq)
    ok = len(zw) == len(pw) and all(kinds[i:i + 2] == "zp" for i in range(0, len(kinds), 2))
    if not ok or np.any(poles.real > 0) or np.any(zeros.real > 0):
        shown = " < ".join(f"{k}{w / (2 * math.pi):.4g} Hz" for w, k in seq)
        raise InputError("the force channel lacks zero-pole interlacing (expected zero, pole, "
                         f"zero, pole, ... by frequency, all stable); found {shown or 'none'}",
                         where="${plant}: force_model",
                         hint="IFF needs a collocated force sensor")
    if force.dc_gain() <= 0:
        raise InputError("the force channel's DC gain must be positive",
                         where="${plant}: force_model")
