"""The sampled-data loop that runs: ZOH plant with its fractional delay, discrete controller,
computation delay. One implementation, used by tuning (the LP designs against it) and by
verification (the margins are checked on it).

Plant. A continuous plant P(s) e^{-s tau} driven through a zero-order hold of period T is,
at the sampling instants, exactly the discrete system (modified z-transform; Franklin, Powell
& Workman, *Digital Control of Dynamic Systems*, Sec. 4.3.4). With tau = d T + theta,
d integer and 0 <= theta < T, and the realisation (A, B, C, D) of P:

    x[k+1] = Phi x[k] + Gamma1 u[k-d-1] + Gamma0 u[k-d],
    Phi = e^{A T},  Gamma0 = int_0^{T-theta} e^{A s} ds B,
    Gamma1 = e^{A (T-theta)} int_0^{theta} e^{A s} ds B,
    y[k] = C x[k] + D u[k-d-1 if theta > 0 else k-d].

Its frequency response at z = e^{j w T} is P_d = z^{-d} (C (zI - Phi)^{-1} (Gamma0 + Gamma1 z^{-1})
+ D z^{-[theta>0]}); no aliasing sum, no Pade. A measured FRF cannot be discretised exactly:
it is multiplied by the hold's response (1 - e^{-j w T})/(j w T) and its delay, which ignores
aliasing (valid well below the Nyquist frequency).

Loop. L_d(e^{j w T}) = C_d(e^{j w T}) z^{-m} P_d(e^{j w T}) for 0 < w < pi/T, with m samples of
computation delay (the command computed from sample k is applied at sample k + m). Closed-loop
stability is decided exactly from the eigenvalues of the interconnected state space.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..units import hz_to_rad_s
from .discrete import DTf, SosDTf, StateSpace, cascade_realise
from .tf import Tf, trim

__all__ = ["ZohPlant", "zoh_plant", "frf_zoh", "tustin_s", "tustin_dtf", "TustinDTf",
           "loop_response", "closed_loop_eigenvalues", "controller_state_space",
           "feedback_matrix", "dtf_state_space", "zoh_state_space"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

MAX_DELAY_SAMPLES = 2000  # each sample of delay is a state of the sampled loop


@dataclass(frozen=True)
class ZohPlant:
    """The exact discrete equivalent of P(s) e^{-s tau} behind a zero-order hold.

    ``delay_samples`` is d, ``theta_s`` the fractional part of the delay; ``gamma0``/``gamma1``
    multiply u[k-d] and u[k-d-1].
    """

    phi: Array
    gamma0: Array
    gamma1: Array
    c: Array
    d_direct: float
    delay_samples: int
    theta_s: float
    dt: float

    @property
    def order(self) -> int:
        """Number of states of the plant (without the delay line)."""
        return int(self.phi.shape[0])

    def _blocks(self) -> list[tuple[int, int]]:
        """The diagonal blocks of Phi, which is block lower triangular for the cascade
        realisation (one 1x1 or 2x2 block per section; e^{A T} keeps A's zeros exactly):
        (start, stop) of each, one block for a dense Phi. Cached."""
        cache = self.__dict__.get("_blocks_cache")
        if cache is None:
            n = self.order
            nz = self.phi != 0.0
            last = np.where(nz.any(axis=1), n - 1 - np.argmax(nz[:, ::-1], axis=1), -1)
            reach = np.maximum.accumulate(np.maximum(last, np.arange(n)))
            starts = [0] + [i for i in range(1, n) if reach[i - 1] < i]
            cache = list(zip(starts, starts[1:] + [n], strict=True))
            object.__setattr__(self, "_blocks_cache", cache)
        return cast(list[tuple[int, int]], cache)

    def response(self, omega: ArrayLike, chunk: int = 16384) -> CArray:
        """P_d(e^{j omega T}), ``omega`` in rad/s (0 < omega < pi/T).

        (zI - Phi) x = Gamma0 + Gamma1/z is solved at every frequency by block forward
        substitution over the diagonal blocks of Phi (:meth:`_blocks`), n^2 per frequency
        and exact wherever Phi's eigenvalues sit. A modal sum is not: a double integrator's
        double pole at z = 1 is a Jordan block, whose split eigenvectors turned 1/(z - 1)^2
        into a difference of two huge residues (17 times too small at 1 kHz)."""
        w = np.asarray(omega, dtype=float)
        z = np.exp(1j * w * self.dt).reshape(-1)
        out = np.zeros(z.shape, dtype=complex)
        n = self.order
        for i in range(0, z.size, chunk) if n else []:
            zz = z[i:i + chunk]
            x = np.empty((zz.size, n), dtype=complex)
            rhs = self.gamma0[None, :] + self.gamma1[None, :] / zz[:, None]
            for a, b in self._blocks():
                r = rhs[:, a:b]
                if b - a == 1:
                    x[:, a] = r[:, 0] / (zz - self.phi[a, a])
                elif b - a == 2:  # Cramer's rule on [[z - p00, -p01], [-p10, z - p11]]
                    (p00, p01), (p10, p11) = self.phi[a:b, a:b]
                    det = (zz - p00) * (zz - p11) - p01 * p10
                    x[:, a] = ((zz - p11) * r[:, 0] + p01 * r[:, 1]) / det
                    x[:, a + 1] = (p10 * r[:, 0] + (zz - p00) * r[:, 1]) / det
                else:
                    m = zz[:, None, None] * np.eye(b - a)[None] - self.phi[None, a:b, a:b]
                    x[:, a:b] = np.linalg.solve(m, r[..., None])[..., 0]
                if b < n:  # the block's states drive the later ones (real and imaginary
                    # parts apart: a real product is a plain BLAS call)
                    xb = x[:, a:b]
                    low = self.phi[b:, a:b].T
                    rhs[:, b:] += xb.real @ low + 1j * (xb.imag @ low)
            out[i:i + chunk] = x @ self.c
        if self.d_direct:
            out += self.d_direct * (z ** -1 if self.theta_s > 0 else 1.0)
        return np.asarray((out * z ** (-self.delay_samples)).reshape(w.shape), dtype=complex)


def _phi_gamma(ss: StateSpace, t1: float, t2: float) -> tuple[Array, Array]:
    """e^{A t1} and int_0^{t2} e^{A s} ds B (one augmented matrix exponential each)."""
    from scipy.linalg import expm

    n = ss.A.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = ss.A
    aug[:n, n] = ss.B
    e2 = expm(aug * t2)
    return expm(ss.A * t1), e2[:n, n]


def zoh_plant(tf: Tf, sample_rate_hz: float, delay_s: float | None = None) -> ZohPlant:
    """The exact ZOH equivalent of ``tf`` (its delay, or ``delay_s`` when given) at a rate.

    The delay is split into d whole samples and a fraction theta; the fraction enters through
    two input matrices (``gamma0``, ``gamma1``), so no Pade approximation is made.

    Parameters
    ----------
    tf : Tf
        The continuous plant P(s) (its rational part is realised as a cascade).
    sample_rate_hz : float
        The loop's sample rate, Hz.
    delay_s : float, optional
        The delay, s, instead of ``tf.delay_s``.

    Returns
    -------
    ZohPlant
        x[k+1] = Phi x[k] + Gamma0 u[k-d] + Gamma1 u[k-d-1], y = c x + d_direct u[k-d].

    Raises
    ------
    InputError
        A non-positive sample rate, a negative delay, a delay longer than the sampled model
        holds, or a matrix exponential that overflows.
    """
    if not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise InputError(f"expected a positive sample rate, found {sample_rate_hz} Hz",
                         where="${sample_rate_hz}")
    tau = tf.delay_s if delay_s is None else float(delay_s)
    if tau < 0:
        raise InputError(f"expected a non-negative delay, found {tau} s", where="${plant}")
    T = 1.0 / sample_rate_hz
    d = int(np.floor(tau / T + 1e-9))
    if d > MAX_DELAY_SAMPLES:
        raise InputError(f"the plant's {tau:.4g} s delay is {d} samples at "
                         f"{sample_rate_hz:g} Hz, more than the {MAX_DELAY_SAMPLES} a sampled "
                         "loop model holds", where="${plant}",
                         hint="give the loop's real ${sample_rate_hz}, or analyse the "
                              "continuous ${loop}")
    theta = max(tau - d * T, 0.0)
    if theta < 1e-9 * T:
        theta = 0.0
    ss = cascade_realise(tf.without_delay())
    n = ss.A.shape[0]
    if n == 0:
        return ZohPlant(np.zeros((0, 0)), np.zeros(0), np.zeros(0), np.zeros(0), ss.D, d,
                        theta, T)
    phi = _phi_gamma(ss, T, 0.0)[0]
    e_rest, g0 = _phi_gamma(ss, T - theta, T - theta)
    _, g_theta = _phi_gamma(ss, 0.0, theta)
    g1 = e_rest @ g_theta
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(g0)) and np.all(np.isfinite(g1))):
        raise InputError(f"the plant cannot be discretised at {sample_rate_hz:g} Hz: its "
                         "matrix exponential overflows", where="${plant}")
    return ZohPlant(phi, g0, g1, ss.C, ss.D, d, theta, T)


def frf_zoh(freq_hz: ArrayLike, h: ArrayLike, sample_rate_hz: float,
            extra_delay_s: float = 0.0) -> CArray:
    """A measured FRF seen through a ZOH (and a delay): H(jw) (1 - e^{-jwT})/(jwT) e^{-jw t}.

    Aliasing is ignored: valid well below the Nyquist frequency.

    Parameters
    ----------
    freq_hz : (n,) array_like
        The FRF's frequencies, Hz.
    h : (n,) array_like of complex
        H on ``freq_hz``.
    sample_rate_hz : float
        The rate of the hold, Hz (T = 1/sample_rate_hz).
    extra_delay_s : float
        A further delay t, s.

    Returns
    -------
    (n,) ndarray of complex
        The response of hold, plant and delay on ``freq_hz``.
    """
    w = hz_to_rad_s(np.asarray(freq_hz, dtype=float))
    T = 1.0 / sample_rate_hz
    hold = (1 - np.exp(-1j * w * T)) / (1j * w * T)
    return np.asarray(np.asarray(h, dtype=complex) * hold * np.exp(-1j * w * extra_delay_s),
                      dtype=complex)


def tustin_s(omega: ArrayLike, sample_rate_hz: float, prewarp_hz: float | None) -> CArray:
    """The s that Tustin (pre-warped at ``prewarp_hz``) maps e^{j omega T} to.

    s = j c tan(omega T/2), c = 2/T or w1/tan(w1 T/2). A continuous controller C(s)
    discretised that way has C_d(e^{j omega T}) = C(tustin_s(omega)) exactly.

    Parameters
    ----------
    omega : array_like
        Frequencies, rad/s.
    sample_rate_hz : float
        The sample rate, Hz.
    prewarp_hz : float or None
        The pre-warp frequency, Hz; None or 0 for the plain bilinear map.

    Returns
    -------
    ndarray of complex
        Purely imaginary s, rad/s, of the shape of ``omega``.
    """
    w = np.asarray(omega, dtype=float)
    T = 1.0 / sample_rate_hz
    if prewarp_hz:
        w1 = hz_to_rad_s(prewarp_hz)
        c = w1 / np.tan(w1 * T / 2)
    else:
        c = 2.0 / T
    return np.asarray(1j * c * np.tan(w * T / 2), dtype=complex)


@dataclass(frozen=True)
class TustinDTf(DTf):
    """A continuous controller discretised by (pre-warped) Tustin: its z-domain coefficients,
    and its response evaluated exactly as C(tustin_s(omega)) (no rounding of the product
    polynomials)."""

    continuous: Tf | None = None
    prewarp_hz: float | None = None

    def response(self, omega: ArrayLike) -> CArray:
        """C_d(e^{j omega T}) = C(tustin_s(omega))."""
        assert self.continuous is not None
        return self.continuous.at(tustin_s(omega, 1 / self.dt, self.prewarp_hz))


def tustin_dtf(c: Tf, sample_rate_hz: float, prewarp_hz: float | None = None) -> TustinDTf:
    """The Tustin image of ``c``: s = k (z - 1)/(z + 1) substituted in its polynomials.

    k = 2/T, or w1/tan(w1 T/2) pre-warped; meant for the few-pole controllers of a design; the
    deployed blocks go through :func:`fts_tool.lti.discretize` (second-order sections).

    Parameters
    ----------
    c : Tf
        The continuous controller (its delay, if any, is dropped).
    sample_rate_hz : float
        The sample rate, Hz.
    prewarp_hz : float, optional
        The pre-warp frequency, Hz.

    Returns
    -------
    TustinDTf
        z-domain coefficients (den[0] = 1) whose response is evaluated exactly as
        C(tustin_s(omega)).
    """
    from .tf import poly_add, poly_mul

    T = 1.0 / sample_rate_hz
    k = (2 * np.pi * prewarp_hz / np.tan(np.pi * prewarp_hz * T) if prewarp_hz
         else 2.0 / T)
    num, den = c.num, c.den
    n = max(num.size, den.size) - 1

    def substitute(p: Array) -> Array:
        out = np.zeros(1)
        deg = p.size - 1
        for i, a in enumerate(p):  # a s^(deg - i)
            j = deg - i
            term = np.array([a * k**j])
            for _ in range(j):
                term = poly_mul(term, np.array([1.0, -1.0]))
            for _ in range(n - j):
                term = poly_mul(term, np.array([1.0, 1.0]))
            out = poly_add(out, term)
        return out

    zn, zd = substitute(num), substitute(den)
    return TustinDTf(zn / zd[0], zd / zd[0], T, c.without_delay(), prewarp_hz)


def loop_response(controller: DTf, plant: ZohPlant | CArray, omega: ArrayLike,
                  computation_delay_samples: int = 0) -> CArray:
    """L_d = C_d z^{-m} P_d on ``omega`` (rad/s); ``plant`` a ZohPlant or P_d values.

    Parameters
    ----------
    controller : DTf
        The discrete controller C_d (its ``dt`` is the loop's sample period).
    plant : ZohPlant or (n,) ndarray of complex
        The exact ZOH plant, or its values P_d on ``omega``.
    omega : (n,) array_like
        Frequencies, rad/s.
    computation_delay_samples : int
        m, whole samples between measuring and applying the command.

    Returns
    -------
    (n,) ndarray of complex
        The sampled loop's response on ``omega``.
    """
    w = np.asarray(omega, dtype=float)
    pd = plant.response(w) if isinstance(plant, ZohPlant) else np.asarray(plant, dtype=complex)
    z = np.exp(1j * w * controller.dt)
    return np.asarray(controller.response(w) * pd * z ** (-computation_delay_samples),
                      dtype=complex)


def dtf_state_space(block: DTf) -> StateSpace:
    """A discrete transfer function as a state space: controllable canonical form, or for
    second-order sections (:class:`~fts_tool.lti.discrete.SosDTf`) the series connection of
    the sections' own forms.

    Parameters
    ----------
    block : DTf
        A proper discrete block (an :class:`~fts_tool.lti.discrete.SosDTf` is realised
        section by section).

    Returns
    -------
    StateSpace
        Discrete A (n, n), B (n,), C (n,), D with the block's ``dt``; no states for a
        static gain.

    Raises
    ------
    InputError
        The block (or one of its sections) is improper: its numerator, leading zeros
        trimmed, is longer than its denominator.
    """
    from scipy.signal import tf2ss

    if isinstance(block, SosDTf):
        out = StateSpace(np.zeros((0, 0)), np.zeros(0), np.zeros(0), 1.0, block.dt)
        for b, a in block.section_tfs():
            out = _series(out, dtf_state_space(DTf(b, a, block.dt)))
        return out
    num = trim(np.atleast_1d(np.asarray(block.num, float)))  # leading zeros: scipy warns
    den = np.atleast_1d(np.asarray(block.den, float))
    if num.size > den.size:
        raise InputError("expected a proper discrete block", where="${controller}")
    if den.size == 1:  # a static gain (tf2ss would give it a dummy state)
        return StateSpace(np.zeros((0, 0)), np.zeros(0), np.zeros(0), float(num[-1] / den[0]),
                          block.dt)
    # tf2ss drops leading numerator coefficients below 1e-14 in absolute value (a DOB's
    # Q/P_m of a plant in m/V has them all that small): realise num/max|num|, rescale C, D
    k = float(np.max(np.abs(num))) or 1.0
    a, b, c, d = tf2ss(num / k, den)
    return StateSpace(np.asarray(a, float), np.asarray(b, float).reshape(-1),
                      k * np.asarray(c, float).reshape(-1), k * float(np.asarray(d).ravel()[0]),
                      block.dt)


def _series(first: StateSpace, second: StateSpace) -> StateSpace:
    """``first`` then ``second``: x = (x1, x2), y = C2 x2 + D2 (C1 x1 + D1 u)."""
    n1, n2 = first.A.shape[0], second.A.shape[0]
    A = np.zeros((n1 + n2, n1 + n2))
    A[:n1, :n1], A[n1:, n1:] = first.A, second.A
    A[n1:, :n1] = np.outer(second.B, first.C)
    B = np.concatenate([first.B, second.B * first.D])
    C = np.concatenate([second.D * first.C, second.C])
    return StateSpace(A, B, C, second.D * first.D, first.dt)


def zoh_state_space(p: ZohPlant) -> tuple[Array, Array, Array, float]:
    """The plant with its delay line as one state space: input u[k], output y[k].

    States: the plant's x and the delayed inputs u[k-1] ... u[k-d-1]. Returns (A, B, C, D).

    Parameters
    ----------
    p : ZohPlant
        The exact ZOH plant, of ``p.order`` = n states and ``p.delay_samples`` = d.

    Returns
    -------
    A : (n + d + 1, n + d + 1) ndarray of float
        The state matrix: Phi on the plant's states, Gamma0/Gamma1 from the buffered
        inputs u[k-d]/u[k-d-1], and a shift register for the buffer.
    B : (n + d + 1,) ndarray of float
        The input vector: u[k] enters the first buffer entry (and Gamma0 the plant's states
        directly when d = 0).
    C : (n + d + 1,) ndarray of float
        The output row: ``p.c`` on the plant's states, plus ``p.d_direct`` on the buffered
        input it multiplies.
    D : float
        The direct feed-through: ``p.d_direct`` when there is no delay at all (d = 0 and
        theta = 0), else 0.
    """
    n, d = p.order, p.delay_samples
    q = d + 1  # buffer of u[k-1] .. u[k-d-1]
    A = np.zeros((n + q, n + q))
    B = np.zeros(n + q)
    C = np.zeros(n + q)
    A[:n, :n] = p.phi
    # u[k-d] is buffer entry d-1 when d >= 1, else the current input (direct term)
    D = 0.0
    if d == 0:
        B[:n] = p.gamma0
    else:
        A[:n, n + d - 1] = p.gamma0
    A[:n, n + d] = p.gamma1  # u[k-d-1]
    B[n] = 1.0
    for i in range(1, q):
        A[n + i, n + i - 1] = 1.0
    C[:n] = p.c
    if p.d_direct:
        if p.theta_s > 0:
            C[n + d] += p.d_direct
        elif d == 0:
            D = p.d_direct
        else:
            C[n + d - 1] += p.d_direct
    return A, B, C, D


def controller_state_space(c: DTf | Tf, q: DTf | Tf | None = None,
                           q_inverse_plant: DTf | Tf | None = None) -> StateSpace:
    """The controller from the error e = r - y to the command u as one state space of its
    blocks' own realisations (never one merged polynomial).

    Without a DOB, C alone. With one (FTS paper Fig. 3: d_hat = (Q/P_m) y - Q u,
    u = C e - d_hat, Q fed the computed command): u = C e + (Q/P_m) e + Q u, so with states
    (x_C, x_Qi, x_Q) and the feed-throughs D: u (1 - D_Q) = C_C x_C + C_Qi x_Qi + C_Q x_Q +
    (D_C + D_Qi) e. Merging the blocks into (C + Q/P_m)/(1 - Q) would multiply their
    polynomials to a high order whose roots, rounded, may leave the unit circle.

    Blocks are discrete (:class:`DTf`) or continuous (:class:`Tf`); all of one kind.

    Parameters
    ----------
    c : DTf or Tf
        The feedback controller C (a continuous one is realised without its delay).
    q : DTf or Tf, optional
        The DOB's low-pass Q, fed the computed command u. None (or ``q_inverse_plant``
        None): no DOB, the state space of ``c`` alone.
    q_inverse_plant : DTf or Tf, optional
        The DOB's Q/P_m, fed the measured output (here -e); None: no DOB.

    Returns
    -------
    StateSpace
        From e to u: states (x_C, x_Qi, x_Q) in that order, with the ``dt`` of ``c``'s
        realisation (0 for continuous blocks).

    Raises
    ------
    InputError
        Q has unit feed-through (|1 - D_Q| < 1e-12), so u is undefined; or a block is
        improper (:func:`dtf_state_space`, :func:`~fts_tool.lti.discrete.cascade_realise`).
    """
    parts = [c] if q is None or q_inverse_plant is None else [c, q_inverse_plant, q]
    sss = [dtf_state_space(b) if isinstance(b, DTf) else cascade_realise(b.without_delay())
           for b in parts]
    dt = sss[0].dt
    if len(sss) == 1:
        return sss[0]
    (ac, bc, cc, dc), (ai, bi, ci, di), (aq, bq, cq, dq) = (
        (x.A, x.B, x.C, x.D) for x in sss)
    if abs(1.0 - dq) < 1e-12:
        raise InputError("the DOB's Q has unit feed-through: 1 - Q(inf) = 0 makes the command "
                         "undefined", where="${controller}: dob_q")
    sizes = [ac.shape[0], ai.shape[0], aq.shape[0]]
    n = sum(sizes)
    o1, o2 = sizes[0], sizes[0] + sizes[1]
    u_x = np.concatenate([cc, ci, cq]) / (1.0 - dq)  # u = u_x . x + u_e e
    u_e = (dc + di) / (1.0 - dq)
    A = np.zeros((n, n))
    A[:o1, :o1], A[o1:o2, o1:o2], A[o2:, o2:] = ac, ai, aq
    A[o2:, :] += np.outer(bq, u_x)
    B = np.concatenate([bc, bi, bq * u_e])
    return StateSpace(A, B, u_x, float(u_e), dt)


def feedback_matrix(ap: Array, bp: Array, cp: Array, dp: float, k: StateSpace,
                    computation_delay_samples: int = 0) -> Array:
    """The state matrix of the unity-feedback loop u = K z^{-m} (r - y), y = P u (r = 0):
    discrete with m samples of delay, or continuous (m = 0) for continuous matrices.

    With m = 0 the algebraic loop through the feed-throughs, u = C_K x_K - D_K (C_P x + D_P u),
    is solved for u (the same matrix serves a discrete loop without computation delay); with
    m > 0 the delay line w_1 ... w_m holds the controller's past outputs and u[k] = w_m[k].

    Parameters
    ----------
    ap : (n, n) ndarray of float
        The plant's state matrix (e.g. :func:`zoh_state_space`'s A).
    bp : (n,) ndarray of float
        The plant's input vector.
    cp : (n,) ndarray of float
        The plant's output row.
    dp : float
        The plant's direct feed-through.
    k : StateSpace
        The controller from e = r - y to u (:func:`controller_state_space`), of nc states.
    computation_delay_samples : int
        m, whole samples between computing the command and applying it (0 for a continuous
        loop).

    Returns
    -------
    (n + nc + m, n + nc + m) ndarray of float
        The closed loop's state matrix, states (plant, controller, delay line); the loop is
        stable when its eigenvalues are inside the unit circle (discrete) or in the open
        left half-plane (continuous).

    Raises
    ------
    InputError
        m = 0 and 1 + D_K D_P = 0 (|.| < 1e-12): the algebraic loop has no solution.
    """
    m = computation_delay_samples
    nc, npl = k.A.shape[0], ap.shape[0]
    A = np.zeros((npl + nc + m, npl + nc + m))
    if m == 0:
        # algebraic loop u = Ck xk - Dk (cp x + dp u)
        denom = 1.0 + k.D * dp
        if abs(denom) < 1e-12:
            raise InputError("the loop has an algebraic loop with no solution "
                             "(1 + D_c D_p = 0)", where="${controller}")
        ux = -k.D * cp / denom
        uc = k.C / denom
        A[:npl, :npl] = ap + np.outer(bp, ux)
        A[:npl, npl:] = np.outer(bp, uc)
        A[npl:, :npl] = -np.outer(k.B, cp + dp * ux)
        A[npl:, npl:] = k.A - np.outer(k.B, dp * uc)
        return A
    # delay states w1..wm: w1[k+1] = c[k], w_{i+1}[k+1] = w_i[k]; u[k] = w_m[k]
    iw = npl + nc
    A[:npl, :npl] = ap
    A[:npl, iw + m - 1] = bp
    A[npl:iw, :npl] = -np.outer(k.B, cp)
    A[npl:iw, npl:iw] = k.A
    A[npl:iw, iw + m - 1] += -k.B * dp
    A[iw, :npl] = -k.D * cp
    A[iw, npl:iw] = k.C
    A[iw, iw + m - 1] += -k.D * dp
    for i in range(1, m):
        A[iw + i, iw + i - 1] = 1.0
    return A


def closed_loop_eigenvalues(controller: DTf | StateSpace, plant: ZohPlant,
                            computation_delay_samples: int = 0) -> CArray:
    """Eigenvalues of the sampled unity-feedback loop u = C_d z^-m (r - y).

    The loop is stable when every one lies strictly inside the unit circle.

    Parameters
    ----------
    controller : DTf or StateSpace
        One block, or the discrete state space of several (:func:`controller_state_space`).
    plant : ZohPlant
        The exact ZOH equivalent of the plant with its delay line.
    computation_delay_samples : int
        m, the computation delay in samples.

    Returns
    -------
    ndarray of complex
        The eigenvalues in the z-plane (plant, delay line and controller states).
    """
    ap, bp, cp, dp = zoh_state_space(plant)
    k = controller if isinstance(controller, StateSpace) else dtf_state_space(controller)
    a = feedback_matrix(ap, bp, cp, dp, k, computation_delay_samples)
    return np.asarray(np.linalg.eigvals(a), dtype=complex)
