"""Relaxed vector fitting (Gustavsen & Semlyen 1999; Gustavsen 2006) in pole-residue form.

The model is M(s) = sum_i c_i phi_i(s) + d with the real-coefficient basis ``vf_basis`` of
conjugate pole pairs and real poles; it is also the real block state space
c^T (sI - A)^-1 b + d (``block_realisation``), from which the zeros come as eigenvalues
(eig(A - b c^T / d), or the finite generalised eigenvalues of the system pencil when d = 0)
and never as roots of a polynomial: identified models of order 20-40 have SI polynomial
coefficients spanning 70 decades. A relative degree r >= 2 (fewer zeros than poles - 1) is
imposed as the linear constraints c^T A^k b = 0, k = 0 .. r - 2 (the first Markov parameters).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .quality import fit_quality
from .rational import RationalFit, eval_zpk, reflect

__all__ = ["vector_fit", "vector_fit_multi", "fit_from_poles", "vf_basis", "block_realisation",
           "PoleResidue", "start_poles", "residues", "pole_residue_zpk", "conj_pairs_fast"]


@dataclass(frozen=True)
class PoleResidue:
    """M(s) = vf_basis(s, poles) @ c + d, with ``constraints`` the Markov-parameter rows
    (relative degree) the residues satisfy."""

    poles: NDArray[np.complex128]
    c: NDArray[np.float64]
    d: float
    proper: bool
    n_constraints: int = 0

    def response(self, s: ArrayLike) -> NDArray[np.complex128]:
        """M at the complex points ``s``."""
        return vf_basis(s, self.poles) @ self.c + self.d


def _sorted_poles(poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Upper-half-plane poles of the pairs, then the real ones (the basis order)."""
    up = poles[poles.imag > 0]
    re = poles[poles.imag == 0]
    up = up[np.argsort(np.abs(up))]
    re = re[np.argsort(np.abs(re))]
    return np.concatenate([up, np.conj(up), re])


def vf_basis(s: ArrayLike, poles: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Real-coefficient basis of the pole-residue form on the points ``s``: for each upper
    pole a, 1/(s-a) + 1/(s-a*) and j/(s-a) - j/(s-a*); for each real pole 1/(s-a).

    Parameters
    ----------
    s : array_like of complex, shape (m,)
        Points of the Laplace variable, rad/s (``2j * pi * f``).
    poles : ndarray of complex
        Conjugate-symmetric poles, rad/s; the upper-half-plane ones (in their given order) and
        the real ones are used, the lower ones are implied.

    Returns
    -------
    ndarray of complex, shape (m, 2 n_upper + n_real)
        Two columns per upper pole (interleaved as above), then one per real pole.
    """
    s = np.asarray(s, dtype=complex)
    up = poles[poles.imag > 0]
    re = poles[poles.imag == 0]
    m = s.size
    out = np.empty((m, 2 * up.size + re.size), complex)
    if up.size:
        g1 = 1 / (s[:, None] - up[None, :])
        g2 = 1 / (s[:, None] - np.conj(up)[None, :])
        out[:, 0:2 * up.size:2] = g1 + g2
        out[:, 1:2 * up.size:2] = 1j * (g1 - g2)
    if re.size:
        out[:, 2 * up.size:] = 1 / (s[:, None] - re[None, :])
    return out


def block_realisation(poles: NDArray[np.complex128]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(A, b) of the real block realisation with c^T (sI - A)^-1 b = vf_basis(s) @ c.

    Parameters
    ----------
    poles : ndarray of complex
        Conjugate-symmetric poles, rad/s (upper-half-plane ones and real ones read, in the
        order :func:`vf_basis` uses).

    Returns
    -------
    A : ndarray, shape (n, n)
        Block-diagonal: ``[[Re a, Im a], [-Im a, Re a]]`` per upper pole a, then the real poles.
    b : ndarray, shape (n,)
        2, 0 per pair block and 1 per real pole.
    """
    up = poles[poles.imag > 0]
    re = poles[poles.imag == 0]
    n = 2 * up.size + re.size
    A = np.zeros((n, n))
    b = np.zeros(n)
    for i, a in enumerate(up):
        j = 2 * i
        A[j:j + 2, j:j + 2] = [[a.real, a.imag], [-a.imag, a.real]]
        b[j] = 2.0
    for i, a in enumerate(re):
        j = 2 * up.size + i
        A[j, j] = a.real
        b[j] = 1.0
    return A, b


def _check_orders(n_poles: int, n_zeros: int, poles_name: str = "n_poles", *,
                  strict: bool = True) -> None:
    """Refuse a model order vector fitting cannot give: n_zeros above n_poles (it had
    silently become n_poles - 1 zeros); with ``strict`` also no pole or negative n_zeros
    (fit_from_poles takes 0 poles when every pole was pruned, a constant)."""
    if n_zeros > n_poles:
        raise InputError(f"expected at most {n_poles} zeros (the number of poles), found "
                         f"{n_zeros}", where="${n_zeros}")
    if not strict:
        return
    if n_poles < 1:
        # n_pairs is a library-only parameter: named bare (a ${...} token names a CLI one)
        raise InputError(f"expected at least 1 pole, found {n_poles}",
                         where="${n_poles}" if poles_name == "n_poles" else poles_name)
    if n_zeros < 0:
        raise InputError(f"expected 0 to {n_poles} zeros, found {n_zeros}",
                         where="${n_zeros}")


def start_poles(f: NDArray[np.float64], n_poles: int, spacing: str = "linear"
                ) -> NDArray[np.complex128]:
    """Gustavsen's starting poles: pairs spread over the band with 1 % damping, and a real
    pole at the band's geometric centre when ``n_poles`` is odd.

    Parameters
    ----------
    f : ndarray, shape (n,)
        Frequency lines, Hz, increasing (only f[0] and f[-1] are used).
    n_poles : int
        Number of poles: ``n_poles // 2`` pairs, plus a real pole when odd.
    spacing : {"linear", "log"}, optional
        ``"linear"``: the pairs' frequencies from f[0] + 1 % of the band to f[-1]; ``"log"``:
        logarithmic, from 1.05 f[0] (or the linear start if higher) to f[-1] / 1.05.

    Returns
    -------
    ndarray of complex, shape (n_poles,)
        Poles in rad/s, -0.01 w_k +/- j w_k: the upper ones, then their conjugates, then the
        real pole -2 pi sqrt(max(f[0], 1e-3 f[-1]) f[-1]) if any.

    Raises
    ------
    InputError
        ``spacing`` is neither ``"linear"`` nor ``"log"``.
    """
    # any other value than "linear" was taken for logarithmic, a typo included
    if spacing not in ("linear", "log"):
        # a library-only parameter: named bare (a ${...} token names a CLI one)
        raise InputError(f"expected the starting poles' spacing 'linear' or 'log', found "
                         f"{spacing!r}", where="spacing")
    n_pairs = n_poles // 2
    lo, hi = f[0] + 0.01 * (f[-1] - f[0]), f[-1]
    grid = np.linspace(lo, hi, n_pairs) if spacing == "linear" else np.geomspace(
        max(lo, f[0] * 1.05), hi / 1.05, n_pairs)
    wk = 2 * np.pi * grid
    poles = np.concatenate([-0.01 * wk + 1j * wk, -0.01 * wk - 1j * wk])
    if n_poles % 2:
        poles = np.concatenate([poles, [-2 * np.pi * np.sqrt(max(f[0], 1e-3 * f[-1]) * f[-1])
                                        + 0j]])
    return poles


def _constraint_basis(poles: NDArray[np.complex128], n_constraints: int, wn: float
                      ) -> NDArray[np.float64] | None:
    """Columns spanning the residues c with c^T (A/wn)^k b = 0, k < n_constraints."""
    if n_constraints <= 0:
        return None
    A, b = block_realisation(poles)
    rows, v = [], b.copy()
    for _ in range(n_constraints):
        rows.append(v / np.linalg.norm(v))
        v = (A / wn) @ v
    _, _, vt = np.linalg.svd(np.array(rows))
    return np.asarray(vt[n_constraints:].T)


def _relocate(s: NDArray[np.complex128], H: NDArray[np.complex128], W: NDArray[np.float64],
              poles: NDArray[np.complex128], n_const: int) -> NDArray[np.complex128]:
    """One pole relocation: the zeros of the relaxed sigma function common to every column
    of ``H`` (m lines x c responses; ``W`` their weights). Each column's residue unknowns
    are eliminated by a QR factorisation (Deschrijver et al. 2008, fast VF), leaving one small
    least-squares problem in sigma's coefficients: the stacked R22 blocks of the columns and
    the relaxation row."""
    H = H.reshape(H.shape[0], -1)
    W = W.reshape(W.shape[0], -1)
    phi = vf_basis(s, poles)
    m, nb = phi.shape
    n1 = nb + n_const
    sig = np.hstack([phi, np.ones((m, 1))])  # sigma's basis (and its constant)
    # one scaling of sigma's unknowns for every column (they are shared)
    a2 = [-(H[:, j, None] * sig) * W[:, j, None] for j in range(H.shape[1])]
    col2 = np.sqrt(sum(np.sum(np.abs(a) ** 2, axis=0) for a in a2))
    col2[col2 == 0] = 1
    blocks = []
    for j in range(H.shape[1]):
        a1 = np.hstack([phi, np.ones((m, n_const))]) * W[:, j, None]
        A = np.hstack([a1, a2[j] / col2])
        Ar = np.vstack([A.real, A.imag])
        col1 = np.linalg.norm(Ar[:, :n1], axis=0)
        col1[col1 == 0] = 1
        Ar[:, :n1] /= col1
        R = np.asarray(np.linalg.qr(Ar, mode="r"))
        blocks.append(R[n1:, n1:])
    R22 = np.vstack(blocks)
    # relaxation: Re sum(sigma) = m  (sum of sigma's basis + dt over lines)
    rel = np.concatenate([np.real(phi.sum(axis=0)), [m]]) / col2
    # the row weighted like the blocks whatever H's scale (rel grows as 1/|H| through col2;
    # left as it was, lstsq's cut-off dropped sigma's information at |H| ~ 1e-10 and the
    # relaxation vanished at 1e30)
    scale = float(np.linalg.norm(R22)) / float(np.linalg.norm(rel))
    M = np.vstack([R22, rel * scale])
    rhs = np.zeros(M.shape[0])
    rhs[-1] = m * scale
    sol, *_ = np.linalg.lstsq(M, rhs, rcond=None)
    sol /= col2
    ct = sol[:nb]
    dt = sol[-1]
    if abs(dt) < 1e-8:
        dt = 1e-8
    Ab, bb = block_realisation(poles)
    z = np.asarray(np.linalg.eigvals(Ab - np.outer(bb, ct) / dt), dtype=complex)
    return _sorted_poles(reflect(conj_pairs_fast(z)))


def conj_pairs_fast(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Eigenvalues of a real matrix made exactly conjugate-symmetric (pairs by rounding).

    Parameters
    ----------
    z : ndarray of complex
        Eigenvalues of a real matrix (conjugate-symmetric up to rounding).

    Returns
    -------
    ndarray of complex
        The upper-half-plane values (Im above 1e-9 of the magnitude), their exact conjugates,
        then the real ones (smaller imaginary parts set to 0). The lower-half-plane values
        given are dropped, so the size changes when ``z`` was not symmetric.
    """
    tol = 1e-9 * np.maximum(np.abs(z), 1e-300)
    re = z[np.abs(z.imag) <= tol].real
    up = z[z.imag > tol]
    return np.concatenate([up, np.conj(up), re + 0j])


def residues(s: NDArray[np.complex128], h: NDArray[np.complex128], w: NDArray[np.float64],
             poles: NDArray[np.complex128], proper: bool, n_constraints: int = 0
             ) -> PoleResidue:
    """Weighted least-squares residues (and constant) for fixed poles.

    Parameters
    ----------
    s : ndarray of complex, shape (m,)
        Points of the Laplace variable, rad/s (``2j * pi * f``, increasing).
    h : ndarray of complex, shape (m,)
        The response on those points.
    w : ndarray, shape (m,)
        Weight of the absolute error per point.
    poles : ndarray of complex
        Fixed, conjugate-symmetric poles, rad/s, in the basis order (upper ones, their
        conjugates, real ones).
    proper : bool
        Whether the model has a constant term d (as many zeros as poles).
    n_constraints : int, optional
        For a strictly proper model, the number of Markov-parameter constraints
        c^T A^k b = 0, k < ``n_constraints`` (relative degree ``n_constraints + 1``), with A
        scaled by sqrt(|s[0] s[-1]|); ignored when ``proper``.

    Returns
    -------
    PoleResidue
        ``poles``, the real coefficients ``c`` on :func:`vf_basis`, ``d`` (0 unless ``proper``)
        and the constraints applied.
    """
    phi = vf_basis(s, poles)
    wn = float(np.sqrt(np.abs(s[0] * s[-1]))) or 1.0
    N = _constraint_basis(poles, n_constraints, wn) if not proper else None
    basis = phi if N is None else phi @ N
    A = np.hstack([basis, np.ones((s.size, 1))]) if proper else basis
    A = A * w[:, None]
    Ar = np.vstack([A.real, A.imag])
    col = np.linalg.norm(Ar, axis=0)
    col[col == 0] = 1
    sol, *_ = np.linalg.lstsq(Ar / col, np.concatenate([(h * w).real, (h * w).imag]),
                              rcond=None)
    sol /= col
    nb = basis.shape[1]
    c = sol[:nb] if N is None else N @ sol[:nb]
    d = float(sol[-1]) if proper else 0.0
    return PoleResidue(poles, np.asarray(c, float), d, proper,
                       0 if proper else n_constraints)


def pole_residue_zpk(pr: PoleResidue, s_ref: NDArray[np.complex128]
                     ) -> tuple[NDArray[np.complex128], float]:
    """Zeros (eigenvalues of the block realisation) and the gain k of the same model.

    The zeros are the finite generalised eigenvalues of the system pencil, the smallest in
    magnitude kept (n for a proper model, n - 1 - ``n_constraints`` otherwise).

    Parameters
    ----------
    pr : PoleResidue
        The pole-residue model.
    s_ref : ndarray of complex
        Points of the Laplace variable, rad/s, on which the gain is fitted.

    Returns
    -------
    zeros : ndarray of complex
        The zeros, rad/s, conjugate-symmetric (:func:`conj_pairs_fast`).
    k : float
        The real gain that makes ``k prod(s - z) / prod(s - p)`` the least-squares
        (unweighted) match of ``pr.response`` on ``s_ref``.
    """
    from scipy.linalg import eigvals

    A, b = block_realisation(pr.poles)
    n = A.shape[0]
    n_zeros = n if pr.proper else n - 1 - pr.n_constraints
    # the system pencil: d ~ 0 (a biproper fit of a strictly proper response) stays exact
    # the zeros do not change with the output's scale: c and d normalised (the pencil's
    # eigenvalues lost their accuracy with |H| ~ 1e-10 against poles ~ 1e9 rad/s)
    cs = float(np.linalg.norm(np.append(pr.c, pr.d))) or 1.0
    M = np.block([[A, b[:, None]], [pr.c[None, :] / cs, np.full((1, 1), pr.d / cs)]])
    E = np.zeros((n + 1, n + 1))
    E[:n, :n] = np.eye(n)
    with np.errstate(all="ignore"):
        z = eigvals(M, E)
    z = z[np.isfinite(z)]
    z = np.asarray(z, complex)
    z = z[np.argsort(np.abs(z))][:max(n_zeros, 0)]
    z = conj_pairs_fast(z) if z.size else z
    target = pr.response(s_ref)
    shape = eval_zpk(z, pr.poles, 1.0, s_ref)
    k = float(np.real(np.vdot(shape, target) / np.vdot(shape, shape)))
    return z, k


def _relocated_poles(s: NDArray[np.complex128], H: NDArray[np.complex128],
                     W: NDArray[np.float64], poles: NDArray[np.complex128], n_const: int,
                     iterations: int) -> NDArray[np.complex128]:
    """Relocations until the poles move by less than 1e-7 of their size (or ``iterations``)."""
    for _ in range(iterations):
        new = _relocate(s, H, W, poles, n_const)
        converged = new.size == poles.size and bool(
            np.max(np.abs(new - poles) / np.maximum(np.abs(new), 1e-300)) < 1e-7)
        poles = new
        if converged:
            break
    return poles


def fit_from_poles(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
                   w: NDArray[np.float64], poles: NDArray[np.complex128], n_zeros: int
                   ) -> RationalFit:
    """The weighted least-squares residues of fixed ``poles`` (no relocation) and the model's
    zero-pole-gain form, with ``n_zeros`` zeros (``len(poles)`` for a constant term).

    Parameters
    ----------
    freq_hz : ndarray, shape (m,)
        Frequency lines, Hz, increasing.
    h : ndarray of complex, shape (m,)
        The response on those lines (its delay, if any, already taken out).
    w : ndarray, shape (m,)
        Weight of the absolute error per line (1/sigma; normalised to a largest of 1).
    poles : ndarray of complex
        Fixed poles, rad/s, conjugate-symmetric (a lower-half-plane pole is taken as the
        conjugate of an upper one).
    n_zeros : int
        Number of zeros: ``len(poles)`` gives a constant term, fewer impose the relative
        degree ``len(poles) - n_zeros``.

    Returns
    -------
    RationalFit
        Zeros, poles (rad/s), gain, polynomials, no delay, the quality of the zero-pole-gain
        form against ``h``, method ``"vector-fitting"``, and the pole-residue form.

    Raises
    ------
    InputError
        ``n_zeros`` above ``len(poles)``.
    """
    f = np.asarray(freq_hz, float)
    s = 2j * np.pi * f
    n_p = poles.size
    _check_orders(n_p, n_zeros, strict=False)
    is_proper = n_zeros == n_p
    pr = residues(s, h, w / np.max(w), _sorted_poles(poles), is_proper,
                  max(n_p - 1 - n_zeros, 0))
    zeros, k = pole_residue_zpk(pr, s)
    num = k * np.real(np.poly(zeros)) if zeros.size else np.array([k])
    den = np.real(np.poly(pr.poles))
    model = eval_zpk(zeros, pr.poles, k, s)
    return RationalFit(num, den, 0.0, pr.poles, zeros, fit_quality(h, model), "vector-fitting",
                       residues=(pr.poles, pr.c, pr.d), gain=k, pole_residue=pr)


def vector_fit_multi(freq_hz: NDArray[np.float64], H: NDArray[np.complex128],
                     W: NDArray[np.float64] | None = None, *, n_poles: int,
                     n_zeros: int | None = None, iterations: int = 20,
                     poles0: NDArray[np.complex128] | None = None) -> list[RationalFit]:
    """Relaxed vector fitting of several responses with common poles (a common-denominator
    model, as MIMO identification fits every channel of an FRF matrix).

    Parameters
    ----------
    freq_hz : (m,) ndarray, Hz
    H : (m, c) ndarray
        One response per column (e.g. the channels of an FRF matrix), in their own units.
    W : (m, c) ndarray, optional
        Weights 1/sigma per line and column (ones when omitted); each column is normalised
        by the norm of its weighted response, so that every channel counts alike whatever
        its units.
    n_poles, n_zeros : int
        Poles shared by every column and zeros of each (default ``n_poles - 1``).
    iterations : int
        At most this many pole relocations.
    poles0 : ndarray, optional
        Starting poles (default: Gustavsen's, spread linearly over the band).

    Returns
    -------
    list of RationalFit
        One per column, all with the same poles.

    Raises
    ------
    InputError
        ``n_zeros`` above ``n_poles``.
    """
    f = np.asarray(freq_hz, float)
    s = 2j * np.pi * f
    H = np.asarray(H, complex).reshape(f.size, -1)
    W = np.ones(H.shape, float) if W is None else np.asarray(W, float).reshape(H.shape)
    W = W / np.linalg.norm(W * H, axis=0, keepdims=True)
    n_z = n_poles - 1 if n_zeros is None else n_zeros
    _check_orders(n_poles, n_z, strict=False)
    poles = _sorted_poles(start_poles(f, n_poles) if poles0 is None else poles0)
    poles = _relocated_poles(s, H, W, poles, 1 if n_z == n_poles else 0, iterations)
    return [fit_from_poles(f, H[:, j], W[:, j], poles, n_z) for j in range(H.shape[1])]


def vector_fit(freq_hz: NDArray[np.float64], h: NDArray[np.complex128],
               weights: NDArray[np.float64] | None = None, *, n_pairs: int | None = None,
               n_poles: int | None = None, n_zeros: int | None = None, iterations: int = 20,
               proper: bool | None = None, relative: bool = False, spacing: str = "linear",
               poles0: NDArray[np.complex128] | None = None) -> RationalFit:
    """Relaxed vector fitting with ``n_poles`` poles (or ``n_pairs`` complex pairs) and
    ``n_zeros`` zeros (default ``n_poles - 1``; ``n_poles`` gives a constant term).

    The least-squares error is absolute (|H - M|, what NRMSE measures), times ``weights``
    (1/sigma per line) when given; ``relative`` divides by |H| instead. Starting poles are
    spread linearly over the band (Gustavsen's advice for lightly damped responses) or
    logarithmically, with 1 % damping, or are ``poles0`` (a warm start); the relocation stops
    early once the poles move by less than 1e-7 of their size.

    Parameters
    ----------
    freq_hz : ndarray, shape (m,)
        Frequency lines, Hz, increasing.
    h : ndarray of complex, shape (m,)
        The response on those lines (no delay is fitted).
    weights : ndarray, shape (m,), optional
        Weight of the absolute error per line (1/sigma); None: ones. Normalised to a largest
        of 1.
    n_pairs : int, optional
        Number of complex pole pairs (at least 1), used when ``n_poles`` is None
        (2 ``n_pairs`` poles).
    n_poles : int, optional
        Number of poles (at least 1); takes precedence over ``n_pairs``. With neither: 2.
    n_zeros : int, optional
        Number of zeros, from 0 to the number of poles; default from ``proper``, else
        ``n_poles - 1``.
    iterations : int, optional
        Most pole relocations.
    proper : bool, optional
        Used only when ``n_zeros`` is None: True gives as many zeros as poles (a constant
        term), False one fewer.
    relative : bool, optional
        Divide the weights by |H| (a relative error); |H| must then be non-zero on every line.
    spacing : {"linear", "log"}, optional
        Spacing of the starting poles (see :func:`start_poles`). Ignored with ``poles0``.
    poles0 : ndarray of complex, optional
        Starting poles, rad/s, conjugate-symmetric (a warm start).

    Returns
    -------
    RationalFit
        Zeros, poles (rad/s; each relocation reflects unstable ones into the left
        half-plane), gain, polynomials, no delay, the quality of the zero-pole-gain form
        against ``h``, method ``"vector-fitting"``, and the pole-residue form.

    Raises
    ------
    InputError
        Fewer than 1 pole (``n_poles`` or ``n_pairs``), ``n_zeros`` below 0 or above the
        number of poles, or an unknown ``spacing`` (without ``poles0``).
    """
    f = np.asarray(freq_hz, float)
    s = 2j * np.pi * f
    # 0 poles (n_poles or n_pairs) had silently become 2: only "neither given" means 2
    if n_poles is None and n_pairs is not None:
        n_p, poles_name = 2 * n_pairs, "n_pairs"
    else:
        n_p, poles_name = (2 if n_poles is None else int(n_poles)), "n_poles"
    if proper is not None and n_zeros is None:
        n_zeros = n_p if proper else n_p - 1
    n_z = n_p - 1 if n_zeros is None else n_zeros
    _check_orders(n_p, n_z, poles_name)
    is_proper = n_z == n_p
    w = np.ones(f.size) if weights is None else np.asarray(weights, float)
    if relative:
        w = w / np.abs(h)
    w = w / np.max(w)
    poles = _sorted_poles(start_poles(f, n_p, spacing) if poles0 is None else poles0)
    n_const = 1 if is_proper else 0
    poles = _relocated_poles(s, h, w, poles, n_const, iterations)
    pr = residues(s, h, w, poles, is_proper, max(n_p - 1 - n_z, 0))
    zeros, k = pole_residue_zpk(pr, s)
    num = k * np.real(np.poly(zeros)) if zeros.size else np.array([k])
    den = np.real(np.poly(poles))
    # quality from the zero-pole-gain form: the form that is stored and evaluated
    model = eval_zpk(zeros, poles, k, s)
    return RationalFit(num, den, 0.0, poles, zeros, fit_quality(h, model), "vector-fitting",
                       residues=(poles, pr.c, pr.d), gain=k, pole_residue=pr)

