"""Independent constructions of the sampled loop with python-control alone (no fts_tool code).

The plant's ZOH equivalent with a fractional delay is the *lifted* model: the continuous plant
discretised with a ZOH at T/q, the delay as whole fine samples, and the input held for q fine
steps per controller sample. This is exact (not an approximation) when the delay is a whole
number of fine samples; only the matrix power loses digits.
"""

from __future__ import annotations

import control
import numpy as np


def _balanced_ss(num, den) -> control.StateSpace:
    """python-control's realisation, diagonally scaled (SI coefficients span many decades:
    unscaled, the matrix power below loses ~1e-5)."""
    from scipy.linalg import matrix_balance

    ss = control.ss(control.tf(num, den))
    a, t = matrix_balance(np.asarray(ss.A), permute=False)
    return control.ss(a, np.linalg.solve(t, np.asarray(ss.B)), np.asarray(ss.C) @ t,
                      np.asarray(ss.D))


def lifted_plant(num, den, delay_s: float, fs: float, q: int) -> control.StateSpace:
    """Slow-rate (fs) model of num/den e^{-s delay} behind a ZOH, built at T/q."""
    T = 1.0 / fs
    fine_dt = T / q
    d = int(round(delay_s / fine_dt))
    assert abs(d * fine_dt - delay_s) < 1e-12 * max(1.0, delay_s) + 1e-15, "delay not on grid"
    fine = control.c2d(_balanced_ss(num, den), fine_dt, "zoh")
    if d:
        fine = fine * control.ss(control.tf([1.0], [1.0] + [0.0] * d, fine_dt))
    ss = control.ss(fine)
    A, B, C, D = (np.asarray(m) for m in (ss.A, ss.B, ss.C, ss.D))
    As = np.linalg.matrix_power(A, q)
    Bs = sum(np.linalg.matrix_power(A, i) @ B for i in range(q))
    return control.ss(As, Bs, C, D, T)


def discrete_loop(c_num, c_den, plant: control.StateSpace, m: int) -> control.StateSpace:
    """C_d(z) z^-m P_d(z) as one python-control system."""
    T = plant.dt
    loop = control.ss(control.tf(c_num, c_den, T)) * plant
    if m:
        loop = control.ss(control.tf([1.0], [1.0] + [0.0] * m, T)) * loop
    return loop


def margins_of(L: np.ndarray, nyquist_endpoint: bool = False) -> tuple[float, float]:
    """(GM nearest 0 dB, PM nearest 0 deg) of loop values L on an increasing dense grid, each
    crossing interpolated linearly between its two grid points; with ``nyquist_endpoint`` the
    last value is L at the Nyquist frequency, a phase crossing when it is negative real."""
    lm, ph = np.log(np.abs(L)), np.unwrap(np.angle(L))
    pms = []
    for i in np.flatnonzero(np.diff(np.sign(lm))):
        p = ph[i] + (ph[i + 1] - ph[i]) * lm[i] / (lm[i] - lm[i + 1])
        pms.append((np.degrees(p) + 180 + 180) % 360 - 180)
    gms = []
    branch = np.floor((ph + np.pi) / (2 * np.pi))
    for i in np.flatnonzero(np.diff(branch)):
        level = 2 * np.pi * max(branch[i], branch[i + 1]) - np.pi
        m = lm[i] + (lm[i + 1] - lm[i]) * (ph[i] - level) / (ph[i] - ph[i + 1])
        gms.append(float(np.exp(-m)))
    if nyquist_endpoint and L[-1].real < 0 and abs(L[-1].imag) < 1e-9 * abs(L[-1]):
        gms.append(1 / abs(L[-1]))
    gm = min(gms, key=lambda g: abs(np.log(g))) if gms else np.inf
    pm = min(pms, key=abs) if pms else np.inf
    return float(gm), float(pm)


def dense_margins(loop: control.StateSpace, fs: float, n: int = 20_000
                  ) -> tuple[float, float]:
    """Margins of a discrete python-control loop from its own frequency response on a dense
    log grid over (0, pi/T], the Nyquist frequency included."""
    w = 2 * np.pi * np.concatenate([np.geomspace(0.1, fs / 2, n, endpoint=False), [fs / 2]])
    return margins_of(np.asarray(loop(np.exp(1j * w / fs))).ravel(), nyquist_endpoint=True)


def closed_loop_output(c_num, c_den, plant: control.StateSpace, m: int,
                       r: np.ndarray) -> np.ndarray:
    """y of the unity-feedback loop u = C_d z^-m (r - y), y = P_d u, for the reference r."""
    T = plant.dt
    forward = discrete_loop(c_num, c_den, plant, m)
    closed = control.feedback(forward, 1)
    t = np.arange(r.size) * T
    return np.asarray(control.forced_response(closed, t, r).outputs).ravel()


# --- The exact sampled loop of an exported controller (issues 24 and 29) ---------------------
#
# Written from the textbook constructions with numpy/scipy/python-control only: the plant as a
# series of its own low-order sections, its ZOH equivalent with a fractional delay from two
# augmented matrix exponentials per sample period, the artefact's discrete blocks from their
# z-domain coefficients, the interconnection by python-control's block algebra, stability
# from the eigenvalues of the closed loop's state matrix, margins from crossings refined with
# brentq on the loop's own frequency response.


def sections_ss(sections) -> control.StateSpace:
    """The series connection of (num, den) sections, each in python-control's realisation:
    a high-order plant as a cascade, never as one expanded polynomial."""
    out = control.ss([], [], [], [[1.0]])
    for num, den in sections:
        out = control.ss(control.tf(num, den)) * out
    return out


def _augmented(a: np.ndarray, b: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """e^{A t} and int_0^t e^{A s} ds B from expm([[A, B], [0, 0]] t) (Van Loan)."""
    from scipy.linalg import expm

    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n:] = a, b
    e = expm(m * t)
    return e[:n, :n], e[:n, n:]


def exact_zoh(plant: control.StateSpace, delay_s: float, fs: float) -> control.StateSpace:
    """P(s) e^{-s delay} behind a ZOH at fs, exactly, as a discrete state space.

    delay = d T + theta: over each period the held input is u[k-d-1] during [0, theta) and
    u[k-d] during [theta, T), so x[k+1] = E2 E1 x[k] + E2 F1 u[k-d-1] + F2 u[k-d] with
    (E1, F1), (E2, F2) the augmented exponentials over theta and T - theta; the d whole
    samples are a shift register in front. The output y[k] = C x[k] (+ D u[k-d] held)."""
    T = 1.0 / fs
    a, b = np.asarray(plant.A), np.asarray(plant.B)
    c, dd = np.asarray(plant.C), float(np.asarray(plant.D).ravel()[0])
    n = a.shape[0]
    d = int(np.floor(delay_s / T + 1e-9))
    theta = delay_s - d * T
    if theta < 1e-9 * T:
        theta = 0.0
    e1, f1 = _augmented(a, b, theta)
    e2, f2 = _augmented(a, b, T - theta)
    # states: x, then the register v_1 = u[k-1], ..., v_{d+1} = u[k-d-1]
    q = d + 1
    A = np.zeros((n + q, n + q))
    B = np.zeros((n + q, 1))
    C = np.zeros((1, n + q))
    A[:n, :n] = e2 @ e1
    A[:n, n + d:n + d + 1] = e2 @ f1  # u[k-d-1]
    if d == 0:
        B[:n] = f2  # u[k]
    else:
        A[:n, n + d - 1:n + d] = f2  # u[k-d]
    B[n, 0] = 1.0
    for i in range(1, q):
        A[n + i, n + i - 1] = 1.0
    C[0, :n] = c.ravel()
    D = np.zeros((1, 1))
    if dd:  # the feed-through sees the input held at the sampling instant
        if theta > 0:
            C[0, n + d] += dd
        elif d == 0:
            D[0, 0] = dd
        else:
            C[0, n + d - 1] += dd
    return control.ss(A, B, C, D, T)


def block(num, den, dt: float) -> control.StateSpace:
    """A discrete block of the artefact from its coefficients (descending powers of z);
    the numerator is scaled to unit size first, as scipy's tf2ss (which python-control
    calls) drops leading coefficients below 1e-14."""
    num = np.asarray(num, float)
    k = float(np.max(np.abs(num))) or 1.0
    return k * control.ss(control.tf(num / k, np.asarray(den, float), dt))


def delay_line(m: int, dt: float) -> control.StateSpace:
    """z^-m."""
    return control.ss(control.tf([1.0], [1.0] + [0.0] * m, dt)) if m else control.ss(
        [], [], [], [[1.0]], dt)


def feedback_controller(blocks: dict, dt: float, dob: bool = True) -> control.StateSpace:
    """From e = r - y (r = 0) to the computed command u: u = C e + Qi e + Q u with the DOB
    (d_hat = Qi y - Q u, Q fed the computed command), so u = (1 - Q)^-1 (C + Qi) e, built
    as the feedback interconnection of the blocks' own realisations."""
    c = block(blocks["feedback"]["num"], blocks["feedback"]["den"], dt)
    if not dob or "dob_q" not in blocks:
        return c
    q = block(blocks["dob_q"]["num"], blocks["dob_q"]["den"], dt)
    qi = block(blocks["dob_q_inverse_plant"]["num"], blocks["dob_q_inverse_plant"]["den"], dt)
    return control.feedback(control.ss([], [], [], [[1.0]], dt), q, sign=1) * (c + qi)


def closed_loop_matrix(plant_d: control.StateSpace, k: control.StateSpace, m: int
                       ) -> np.ndarray:
    """The state matrix of the unity-feedback loop u = z^-m K (-y), y = P_d u."""
    forward = plant_d * delay_line(m, plant_d.dt) * k
    return np.asarray(control.feedback(forward, 1).A)


def spectral_radius(a: np.ndarray) -> float:
    """max |eigenvalue| (0 for an empty matrix)."""
    return float(np.max(np.abs(np.linalg.eigvals(a)))) if a.size else 0.0


def frequency_values(sys: control.StateSpace, omega: np.ndarray) -> np.ndarray:
    """A discrete state space at z = e^{j omega T}, by one linear solve per frequency."""
    a, b = np.asarray(sys.A), np.asarray(sys.B)[:, 0]
    c, d = np.asarray(sys.C)[0], float(np.asarray(sys.D).ravel()[0])
    z = np.exp(1j * np.asarray(omega, float) * sys.dt)
    n = a.shape[0]
    if n == 0:
        return np.full(z.shape, d, dtype=complex)
    out = np.empty(z.shape, dtype=complex)
    for i in range(0, z.size, 2000):
        zz = z[i:i + 2000]
        mat = zz[:, None, None] * np.eye(n)[None] - a[None]
        out[i:i + 2000] = np.linalg.solve(mat, np.broadcast_to(b, (zz.size, n))[..., None]
                                          )[..., 0] @ c + d
    return out


def poly_values(num, den, omega: np.ndarray, dt: float) -> np.ndarray:
    """num(z)/den(z) at z = e^{j omega T}."""
    z = np.exp(1j * np.asarray(omega, float) * dt)
    return np.polyval(np.asarray(num, float), z) / np.polyval(np.asarray(den, float), z)


def loop_function(plant_d: control.StateSpace, blocks: dict, m: int, dob: bool):
    """L(omega) = z^-m P_d K: the feedback loop (dob=False) or the loop broken at the plant
    input with the DOB, K = (C + Qi)/(1 - Q). ``plant_d`` is the exact ZOH plant; a long
    delay may be left out of it and put into ``m`` (z^-d is exact in z)."""
    dt = plant_d.dt

    def fn(omega: np.ndarray) -> np.ndarray:
        w = np.asarray(omega, float)
        fb = blocks["feedback"]
        k = poly_values(fb["num"], fb["den"], w, dt)
        if dob and "dob_q" in blocks:
            q, qi = blocks["dob_q"], blocks["dob_q_inverse_plant"]
            k = (k + poly_values(qi["num"], qi["den"], w, dt)) / (
                1 - poly_values(q["num"], q["den"], w, dt))
        return k * frequency_values(plant_d, w) * np.exp(-1j * w * dt * m)

    return fn


def refined_margins(fn, fs: float, f_lo: float, mode_hz=(), n: int = 40_000) -> dict:
    """Every gain crossover (|L| = 1) and every phase crossing (L on the negative real axis)
    of fn over (f_lo, fs/2], each refined with brentq: the smallest |PM| (deg), the gain
    margin nearest 0 dB, the lowest crossover (Hz). The grid is log-spaced with 4000 extra
    points around each frequency of ``mode_hz``; the Nyquist frequency is an end point (a
    discrete loop is real there)."""
    from scipy.optimize import brentq

    f = np.geomspace(f_lo, fs / 2, n)
    for fm in mode_hz:
        if f_lo < fm < fs / 2:
            f = np.concatenate([f, fm * (1 + np.linspace(-0.1, 0.1, 4000) ** 3 * 100)])
    f = np.unique(f[(f >= f_lo) & (f <= fs / 2)])
    w = 2 * np.pi * f
    L = fn(w)
    lm = np.log(np.abs(L))
    one = lambda x: float(np.log(abs(fn(np.array([x]))[0])))  # noqa: E731
    wc = [brentq(one, w[i], w[i + 1], xtol=1e-12 * w[i])
          for i in np.flatnonzero(np.sign(lm[:-1]) != np.sign(lm[1:]))]
    pms = [float(np.degrees(np.angle(-fn(np.array([x]))[0]))) for x in wc]
    im = L.imag / np.abs(L)
    gms = []
    for i in np.flatnonzero((np.sign(im[:-1]) != np.sign(im[1:]))
                            & ((L.real[:-1] < 0) | (L.real[1:] < 0))):
        x = brentq(lambda x: float(np.imag(fn(np.array([x]))[0])), w[i], w[i + 1],
                   xtol=1e-12 * w[i])
        at = complex(fn(np.array([x]))[0])
        if at.real < 0:
            gms.append(1.0 / abs(at))
    if L[-1].real < 0:  # at the Nyquist frequency
        gms.append(1.0 / abs(L[-1]))
    return {"phase_margin_deg": min((abs(p) for p in pms), default=np.inf),
            "gain_margin": min(gms, key=lambda g: abs(np.log(g))) if gms else np.inf,
            "crossover_hz": min(wc) / (2 * np.pi) if wc else np.nan,
            "crossovers_hz": [x / (2 * np.pi) for x in wc],
            "peak_sensitivity": float(1 / np.min(np.abs(1 + L)))}


def recheck(sections, delay_s: float, controller: dict, *, hold_delay_s: float = 0.0,
            m: int | None = None, f_lo: float | None = None, mode_hz=()) -> dict:
    """The exported loop of a controller artefact (plain JSON) on the true plant (its
    sections and delay): margins of the feedback loop and of the DOB's input loop, and
    the closed-loop stability of each configuration (spectral radius of its state
    matrix; the feedforward, outside the loop, by its own poles)."""
    disc = controller["discrete"]
    fs = float(disc["sample_rate_hz"])
    blocks = disc["blocks"]
    design = controller.get("design") or {}
    if m is None:
        m = int(design.get("computation_delay_samples", 0))
    cont = sections_ss(sections)
    delay = max(delay_s - hold_delay_s, 0.0)
    pd = exact_zoh(cont, delay, fs)
    # for the frequency response the whole samples of the delay are z^-d, outside the
    # state space (a 1000-sample register would make every solve 1000 x 1000)
    whole = int(np.floor(delay * fs + 1e-9))
    pf = exact_zoh(cont, delay - whole / fs, fs)
    lo = f_lo or fs * 1e-6
    out = {"feedback": refined_margins(loop_function(pf, blocks, m + whole, False), fs, lo,
                                       mode_hz)}
    out["feedback"]["radius"] = spectral_radius(
        closed_loop_matrix(pd, feedback_controller(blocks, pd.dt, dob=False), m))
    if "dob_q" in blocks:
        out["dob"] = refined_margins(loop_function(pf, blocks, m + whole, True), fs, lo,
                                     mode_hz)
        out["dob"]["radius"] = spectral_radius(
            closed_loop_matrix(pd, feedback_controller(blocks, pd.dt), m))
    if "feedforward" in blocks:
        ff = np.roots(blocks["feedforward"]["den"])
        out["feedforward_radius"] = float(np.max(np.abs(ff), initial=0.0))
    return out


def meets(check: dict, gain_margin: float, phase_margin_deg: float,
          crossover_hz: float | None = None, tol: float = 1e-3) -> bool:
    """Stable and every margin met (to a relative ``tol``, 1e-3 deg for the phase)."""
    ok = check["radius"] < 1.0
    ok &= check["phase_margin_deg"] >= phase_margin_deg - 1e-3
    ok &= abs(np.log(check["gain_margin"])) >= np.log(gain_margin) * (1 - tol)
    if crossover_hz is not None:
        ok &= bool(check["crossover_hz"] >= crossover_hz * (1 - tol))
    return bool(ok)


def bilinear_section(num, den, fs: float, prewarp_hz: float | None = None):
    """A continuous section num/den (degree <= 2) under s = k (z - 1)/(z + 1), k = 2 fs or
    w1/tan(w1/(2 fs)) pre-warped at w1: (num_z, den_z), descending powers of z."""
    k = (2 * np.pi * prewarp_hz / np.tan(np.pi * prewarp_hz / fs) if prewarp_hz
         else 2.0 * fs)
    num, den = np.atleast_1d(np.asarray(num, float)), np.atleast_1d(np.asarray(den, float))
    n = max(num.size, den.size) - 1

    def sub(p):
        out = np.zeros(n + 1)
        for i, a in enumerate(p[::-1]):  # a s^i = a k^i (z - 1)^i (z + 1)^(n - i)
            term = np.array([a * k**i])
            for _ in range(i):
                term = np.polymul(term, [1.0, -1.0])
            for _ in range(n - i):
                term = np.polymul(term, [1.0, 1.0])
            out += np.pad(term, (n + 1 - term.size, 0))  # polymul trims a zero term
        return out

    zn, zd = sub(num), sub(den)
    return zn / zd[0], zd / zd[0]


def tustin_controller(sections, fs: float, prewarp_hz: float | None) -> control.StateSpace:
    """A controller given as continuous sections, each mapped by Tustin, in series."""
    out = control.ss([], [], [], [[1.0]], 1.0 / fs)
    for num, den in sections:
        zn, zd = bilinear_section(num, den, fs, prewarp_hz)
        out = block(zn, zd, 1.0 / fs) * out
    return out


def pid_sections(kp: float, ki: float, kd: float, pole_rad_s: float, notches=()):
    """C(s) = kp + ki/s + kd W s/(s + W) (FTS paper Eq. 9) and notches (f_hz, zeta_zero,
    zeta_pole), as continuous sections."""
    w = pole_rad_s
    out = [([kp + kd * w, kp * w + ki, ki * w], [1.0, w, 0.0])]
    for f, zz, zp in notches:
        wn = 2 * np.pi * f
        out.append(([1.0, 2 * zz * wn, wn * wn], [1.0, 2 * zp * wn, wn * wn]))
    return out
