"""Planar flexure elements: compliance, stiffness and consistent mass (3 DOF per node).

Every function is vectorised: sizes may be arrays of shape (B,) for a batch of designs and
the matrices come out (B, n, n).

Compliance of a segment clamped at i and loaded at its free end j (local x from i to j),
loads [F_x, F_y, M_z] and displacements [u_x, u_y, theta] at j, for a thickness profile h(x),
width b (out of plane):

    c_xx = int dx/(E b h)            c_tt = int 12 dx/(E b h^3)
    c_yt = int 12 (l - x) dx/(E b h^3)
    c_yy = int 12 (l - x)^2 dx/(E b h^3) + a_s int dx/(G b h)     (a_s = 6/5: Timoshenko)

For the right-circular notch h = t + 2R - 2 sqrt(R^2 - u^2), u = x - R in [-R, R], the
substitution u = R sin(phi) makes the integrands smooth, so Gauss-Legendre quadrature is
accurate to ~1e-12 with 64 points; by symmetry c_yt = R c_tt and
c_yy = 12 (R^2 I3 + J3)/(E b) + shear, with I3 = int du/h^3, J3 = int u^2 du/h^3.

Stiffness from compliance: K_jj = C^-1 and, with T the transfer of a wrench at j to i
(T = [[1,0,0],[0,1,0],[0,l,1]] in local axes),
    K_e = [[T K_jj T^T, -T K_jj], [-K_jj T^T, K_jj]],
which for a uniform Euler-Bernoulli beam is the classical frame element.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["hinge_compliance", "beam_compliance", "stiffness_from_compliance",
           "beam_mass", "hinge_mass", "rotation", "circular_notch_kt"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(64)
_GL24_X, _GL24_W = np.polynomial.legendre.leggauss(24)


def hinge_compliance(R: NDArray, t: NDArray, b: NDArray, E: float, nu: float, *,
                     shear: bool = True, correction: NDArray | None = None) -> NDArray:
    """3x3 compliance (B, 3, 3) of right-circular notch hinges (length 2R).

    ``correction`` multiplies (c_xx, c_yy, c_tt) (and c_yt with c_tt) by FE-calibration
    factors, shape (3,) or (B, 3).

    The integrals of the module docstring are taken with 64-point Gauss-Legendre quadrature in
    phi (u = R sin(phi)); the result is the free-end compliance of the hinge clamped at i and
    loaded at j, loads [F_x, F_y, M_z], displacements [u_x, u_y, theta], in local axes.

    Parameters
    ----------
    R : array_like
        Notch radius (m); scalar or shape (B,). The hinge is 2R long.
    t : array_like
        Minimum thickness at the notch centre (m); scalar or shape (B,).
    b : array_like
        Out-of-plane width (m); scalar or shape (B,). `R`, `t` and `b` are broadcast together.
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson's ratio; it enters only the shear modulus G = E / (2 (1 + nu)).
    shear : bool, optional
        Add the Timoshenko shear compliance 6/5 int dx/(G b h) to c_yy (default). ``False``:
        Euler-Bernoulli.
    correction : array_like or None, optional
        Multiplicative factors (k_xx, k_yy, k_tt), shape (3,) or (B, 3); k_tt also scales c_yt.
        ``None`` (default): the analytical compliance unscaled.

    Returns
    -------
    numpy.ndarray
        Compliance matrices of shape ``broadcast(R, t, b).shape + (3, 3)`` (m/N, 1/N, rad/(N m)):
        [[c_xx, 0, 0], [0, c_yy, c_yt], [0, c_yt, c_tt]].
    """
    R, t, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (R, t, b)))
    phi = 0.5 * np.pi * _GL_X  # [-pi/2, pi/2]
    w = 0.5 * np.pi * _GL_W
    u = R[..., None] * np.sin(phi)
    du = R[..., None] * np.cos(phi)
    h = t[..., None] + 2 * R[..., None] * (1 - np.cos(phi))
    i1 = np.sum(w * du / h, axis=-1)
    i3 = np.sum(w * du / h**3, axis=-1)
    j3 = np.sum(w * du * u**2 / h**3, axis=-1)
    G = E / (2 * (1 + nu))
    cxx = i1 / (E * b)
    ctt = 12 * i3 / (E * b)
    cyt = R * ctt
    cyy = 12 * (R**2 * i3 + j3) / (E * b) + (1.2 * i1 / (G * b) if shear else 0.0)
    if correction is not None:
        k = np.asarray(correction, float)
        cxx, cyy, ctt, cyt = cxx * k[..., 0], cyy * k[..., 1], ctt * k[..., 2], cyt * k[..., 2]
    return _pack(cxx, cyy, cyt, ctt)


def beam_compliance(L: NDArray, h: NDArray, b: NDArray, E: float, nu: float, *,
                    shear: bool = False) -> NDArray:
    """Uniform beam: c_xx = L/EA, c_yy = L^3/3EI (+ 6/5 L/GA), c_yt = L^2/2EI, c_tt = L/EI.

    Free-end compliance of a rectangular section b x h clamped at i and loaded at j, in local
    axes (loads [F_x, F_y, M_z], displacements [u_x, u_y, theta]); A = b h, I = b h^3 / 12.

    Parameters
    ----------
    L : array_like
        Beam length (m); scalar or shape (B,) (or any shape broadcastable with `h`, `b`).
    h : array_like
        In-plane thickness (m), the bending direction.
    b : array_like
        Out-of-plane width (m).
    E : float
        Young's modulus (Pa). Rigid links pass E times ``RIGID_FACTOR``.
    nu : float
        Poisson's ratio, used only for the shear term (G = E / (2 (1 + nu))).
    shear : bool, optional
        Add the Timoshenko shear term 6/5 L/(G A) to c_yy. Default ``False`` (Euler-Bernoulli).

    Returns
    -------
    numpy.ndarray
        Compliance matrices of shape ``broadcast(L, h, b).shape + (3, 3)``:
        [[c_xx, 0, 0], [0, c_yy, c_yt], [0, c_yt, c_tt]].
    """
    L, h, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (L, h, b)))
    A, I = b * h, b * h**3 / 12
    G = E / (2 * (1 + nu))
    cyy = L**3 / (3 * E * I) + (1.2 * L / (G * A) if shear else 0.0)
    return _pack(L / (E * A), cyy, L**2 / (2 * E * I), L / (E * I))


def _pack(cxx: NDArray, cyy: NDArray, cyt: NDArray, ctt: NDArray) -> NDArray:
    C = np.zeros(np.shape(cxx) + (3, 3))
    C[..., 0, 0] = cxx
    C[..., 1, 1] = cyy
    C[..., 1, 2] = C[..., 2, 1] = cyt
    C[..., 2, 2] = ctt
    return C


def stiffness_from_compliance(C: NDArray, L: NDArray) -> NDArray:
    """Local 6x6 element stiffness (order [q_i; q_j]) from the free-end compliance.

    K_jj = C^-1 (inverted in closed form for the block structure of `C`), and with the wrench
    transfer T = [[1, 0, 0], [0, 1, 0], [0, L, 1]],
    K_e = [[T K_jj T^T, -T K_jj], [-K_jj T^T, K_jj]] (see the module docstring).

    Parameters
    ----------
    C : numpy.ndarray
        Free-end compliances, shape (..., 3, 3), of the form [[c_xx, 0, 0], [0, c_yy, c_yt],
        [0, c_yt, c_tt]] as made by :func:`hinge_compliance` or :func:`beam_compliance`; the
        zero entries are assumed, not read.
    L : array_like
        Element length (m), the i-to-j distance used in T; shape ``C.shape[:-2]``.

    Returns
    -------
    numpy.ndarray
        Local element stiffness, shape ``L.shape + (6, 6)``, DOF order
        [u_x,i, u_y,i, theta_i, u_x,j, u_y,j, theta_j] (N/m, N, N m/rad).
    """
    # C = [[cxx, 0, 0], [0, cyy, cyt], [0, cyt, ctt]]: invert the blocks in closed form
    det = C[..., 1, 1] * C[..., 2, 2] - C[..., 1, 2] ** 2
    K = np.zeros_like(C)
    K[..., 0, 0] = 1.0 / C[..., 0, 0]
    K[..., 1, 1] = C[..., 2, 2] / det
    K[..., 2, 2] = C[..., 1, 1] / det
    K[..., 1, 2] = K[..., 2, 1] = -C[..., 1, 2] / det
    L = np.asarray(L, float)
    T = np.zeros(np.shape(L) + (3, 3))
    T[..., 0, 0] = T[..., 1, 1] = T[..., 2, 2] = 1.0
    T[..., 2, 1] = L
    TK = T @ K
    Ke = np.zeros(np.shape(L) + (6, 6))
    Ke[..., :3, :3] = TK @ np.swapaxes(T, -1, -2)
    Ke[..., :3, 3:] = -TK
    Ke[..., 3:, :3] = -np.swapaxes(TK, -1, -2)
    Ke[..., 3:, 3:] = K
    return Ke


# consistent beam mass = rho A L / 420 * (M0 + L M1 + L^2 M2), local order u1 v1 t1 u2 v2 t2
_M0 = np.zeros((6, 6))
_M1 = np.zeros((6, 6))
_M2 = np.zeros((6, 6))
_M0[np.ix_([0, 3], [0, 3])] = [[140, 70], [70, 140]]
_BEND = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]],
                 float)
_LPOW = np.array([0, 1, 0, 1])
for _a, _ia in enumerate((1, 2, 4, 5)):
    for _c, _ic in enumerate((1, 2, 4, 5)):
        (_M0, _M1, _M2)[_LPOW[_a] + _LPOW[_c]][_ia, _ic] = _BEND[_a, _c]


def beam_mass(L: NDArray, h: NDArray, b: NDArray, rho: float) -> NDArray:
    """Consistent mass of a uniform beam (axial linear, bending Hermite), 6x6 local.

    M = rho b h L / 420 (M0 + L M1 + L^2 M2): the classical consistent mass matrix of a plane
    frame element (140/70 axial, 156/22/54/13/4/3 bending terms).

    Parameters
    ----------
    L : array_like
        Beam length (m); scalar or shape (B,) (or any shape broadcastable with `h`, `b`).
    h : array_like
        In-plane thickness (m).
    b : array_like
        Out-of-plane width (m).
    rho : float
        Density (kg/m^3).

    Returns
    -------
    numpy.ndarray
        Mass matrices of shape ``broadcast(L, h, b).shape + (6, 6)`` (kg, kg m, kg m^2), local
        DOF order [u_x,i, u_y,i, theta_i, u_x,j, u_y,j, theta_j].
    """
    L, h, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (L, h, b)))
    m = (rho * b * h * L / 420.0)[..., None, None]
    Lx = L[..., None, None]
    return m * (_M0 + Lx * _M1 + Lx**2 * _M2)


_XI = 0.5 * (_GL24_X + 1)
_WQ = 0.5 * _GL24_W


def hinge_mass(R: NDArray, t: NDArray, b: NDArray, rho: float) -> NDArray:
    """Consistent mass of a notch hinge, M_ab = int rho b h N_a N_b dx (24-point Gauss), with
    linear axial and Hermite bending shape functions.

    The profile is h(x) = t + 2R - 2 sqrt(R^2 - (x - R)^2) over x in [0, 2R]; the axial-bending
    cross terms are set to zero (separate fields).

    Parameters
    ----------
    R : array_like
        Notch radius (m); scalar or shape (B,). The hinge is 2R long.
    t : array_like
        Minimum thickness at the notch centre (m).
    b : array_like
        Out-of-plane width (m). `R`, `t` and `b` are broadcast together.
    rho : float
        Density (kg/m^3).

    Returns
    -------
    numpy.ndarray
        Mass matrices of shape ``broadcast(R, t, b).shape + (6, 6)``, local DOF order
        [u_x,i, u_y,i, theta_i, u_x,j, u_y,j, theta_j].
    """
    R, t, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (R, t, b)))
    L = 2 * R
    xi = _XI
    x = L[..., None] * xi
    h = t[..., None] + 2 * R[..., None] - 2 * np.sqrt(np.maximum(R[..., None] ** 2
                                                                 - (x - R[..., None]) ** 2, 0))
    dens = rho * b[..., None] * h * L[..., None] * _WQ  # quadrature weight included
    Lx = L[..., None]
    N = np.zeros(x.shape + (6,))
    N[..., 0], N[..., 3] = 1 - xi, xi
    N[..., 1] = 1 - 3 * xi**2 + 2 * xi**3
    N[..., 2] = Lx * (xi - 2 * xi**2 + xi**3)
    N[..., 4] = 3 * xi**2 - 2 * xi**3
    N[..., 5] = Lx * (-(xi**2) + xi**3)
    M = np.einsum("...q,...qa,...qb->...ab", dens, N, N)
    # axial and bending shape functions are separate fields: no cross terms
    M[..., [0, 0, 0, 0, 3, 3, 3, 3], [1, 2, 4, 5, 1, 2, 4, 5]] = 0.0
    M[..., [1, 2, 4, 5, 1, 2, 4, 5], [0, 0, 0, 0, 3, 3, 3, 3]] = 0.0
    return M


def rotation(angle: NDArray) -> NDArray:
    """Lambda = diag(lambda, lambda), lambda = [[c, s, 0], [-s, c, 0], [0, 0, 1]].

    The global-to-local transformation of a plane frame element, q_local = Lambda q_global, with
    c = cos(angle), s = sin(angle); the assembly rotates with Lambda^T K Lambda.

    Parameters
    ----------
    angle : array_like
        Angle of the element's local x axis (from node i to node j) to the global x axis (rad),
        any shape, e.g. (B, n_e).

    Returns
    -------
    numpy.ndarray
        Shape ``angle.shape + (6, 6)``.
    """
    c, s = np.cos(angle), np.sin(angle)
    lam = np.zeros(np.shape(angle) + (6, 6))
    for k in (0, 3):
        lam[..., k, k] = c
        lam[..., k, k + 1] = s
        lam[..., k + 1, k] = -s
        lam[..., k + 1, k + 1] = c
        lam[..., k + 2, k + 2] = 1.0
    return lam


def circular_notch_kt(R: NDArray, t: NDArray) -> NDArray:
    """Stress concentration of a right-circular notch in bending, K_t = (1 + t/(2R))^(9/20)
    (Pilkey/Peterson fit as used by Lobontiu); 1.0665 at t/R = 0.3077.

    Parameters
    ----------
    R : array_like
        Notch radius (m).
    t : array_like
        Minimum thickness at the notch centre (m), broadcastable with `R`.

    Returns
    -------
    numpy.ndarray
        The dimensionless factor K_t (>= 1 for positive sizes), shape ``broadcast(R, t).shape``.
    """
    return (1 + np.asarray(t) / (2 * np.asarray(R))) ** 0.45
