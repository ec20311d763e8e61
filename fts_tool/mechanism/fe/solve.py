"""P2 plane elasticity (scikit-fem) for the FE check: materials, stiffness, mass, solves."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import InputError
from .mesh import mesh_to_arrays

__all__ = ["materials", "elastic_basis", "elastic", "mass_matrix", "solve_static",
           "lowest_modes"]


def materials(E: float, nu: float, plane: str) -> tuple[float, float]:
    """Lame parameters (lambda, mu); plane stress uses the reduced lambda.

    Plane stress replaces lambda by 2 lambda mu / (lambda + 2 mu) (= E nu / (1 - nu^2)); plane
    strain keeps the 3D value.

    Parameters
    ----------
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson's ratio.
    plane : str
        ``"stress"`` or ``"strain"``.

    Returns
    -------
    tuple of (float, float)
        (lambda, mu) in Pa.

    Raises
    ------
    InputError
        `plane` is neither ``"stress"`` nor ``"strain"``.
    """
    from skfem.models.elasticity import lame_parameters

    lam, mu = lame_parameters(E, nu)
    if plane == "stress":
        lam = 2 * lam * mu / (lam + 2 * mu)
    elif plane != "strain":
        raise InputError(f"unknown plane model {plane!r}; expected stress or strain",
                         where="${fe_plane}")
    return lam, mu


def elastic(gmsh: Any, E: float, nu: float, plane: str) -> tuple[Any, Any]:
    """Mesh the current gmsh model; P2 vector basis and its elasticity stiffness.

    Parameters
    ----------
    gmsh : module
        The ``gmsh`` module with the geometry (and mesh size fields) of the current model, as
        returned by :func:`~fts_tool.mechanism.fe.mesh.gmsh_session`. The session is finalized
        after meshing (by :func:`~fts_tool.mechanism.fe.mesh.mesh_to_arrays`).
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson's ratio.
    plane : str
        ``"stress"`` or ``"strain"``.

    Returns
    -------
    tuple of (skfem.Basis, scipy.sparse.csr_matrix)
        The P2 vector basis on the triangle mesh and the stiffness matrix per unit out-of-plane
        width (N/m per m), of size ``basis.N`` square (DOFs interleaved x, y).

    Raises
    ------
    InputError
        From :func:`materials`: `plane` is neither ``"stress"`` nor ``"strain"``.
    """
    pts, tri = mesh_to_arrays(gmsh)
    return elastic_basis(pts, tri, E, nu, plane)


def solve_static(K: Any, f: NDArray, fixed: NDArray) -> NDArray:
    """K u = f with the ``fixed`` DOFs clamped.

    Parameters
    ----------
    K : scipy.sparse matrix
        Stiffness, (N, N).
    f : numpy.ndarray
        Load vector, shape (N,).
    fixed : numpy.ndarray of int
        Indices of the DOFs held at zero displacement.

    Returns
    -------
    numpy.ndarray
        The displacement u, shape (N,), zero on the `fixed` DOFs (``skfem.condense`` and
        ``skfem.solve``: a sparse direct solve of the condensed system).
    """
    from skfem import condense, solve

    return solve(*condense(K, f, D=fixed))


def elastic_basis(points: NDArray, triangles: NDArray, E: float, nu: float, plane: str
                  ) -> tuple[Any, Any]:
    """P2 vector basis on a triangle mesh and its elasticity stiffness.

    Parameters
    ----------
    points : numpy.ndarray
        Vertex coordinates (m), shape (2, n).
    triangles : numpy.ndarray of int
        Vertex indices of the triangles, shape (3, m).
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson's ratio.
    plane : str
        ``"stress"`` or ``"strain"``.

    Returns
    -------
    tuple of (skfem.Basis, scipy.sparse.csr_matrix)
        The quadratic-triangle vector basis (``ElementVector(ElementTriP2())``) and its linear
        elasticity stiffness per unit out-of-plane width.

    Raises
    ------
    InputError
        From :func:`materials`: `plane` is neither ``"stress"`` nor ``"strain"``.
    """
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri
    from skfem.models.elasticity import linear_elasticity

    basis = Basis(MeshTri(points, triangles), ElementVector(ElementTriP2()))
    lam, mu = materials(E, nu, plane)
    return basis, linear_elasticity(lam, mu).assemble(basis)


def mass_matrix(basis: Any, rho: float) -> Any:
    """Consistent mass matrix of density ``rho``.

    Parameters
    ----------
    basis : skfem.Basis
        The vector basis, e.g. from :func:`elastic_basis`.
    rho : float
        Density (kg/m^3).

    Returns
    -------
    scipy.sparse.csr_matrix
        M_ij = int rho phi_i . phi_j dA, size ``basis.N`` square, per unit out-of-plane width.
    """
    from skfem import BilinearForm
    from skfem.helpers import dot

    @BilinearForm
    def mass(u: Any, v: Any, w: Any) -> Any:
        return rho * dot(u, v)

    return mass.assemble(basis)


def lowest_modes(K: Any, M: Any, free: NDArray, k: int = 2) -> tuple[NDArray, NDArray]:
    """The ``k`` lowest natural frequencies (Hz) and their shapes on the free DOFs.

    Solves K phi = w^2 M phi restricted to the `free` DOFs with ``scipy.sparse.linalg.eigsh``
    in shift-invert mode about 0.

    Parameters
    ----------
    K : scipy.sparse matrix
        Stiffness, (N, N).
    M : scipy.sparse matrix
        Mass, (N, N).
    free : numpy.ndarray of int
        Indices of the unconstrained DOFs (n_free of them).
    k : int, optional
        Number of modes (default 2).

    Returns
    -------
    tuple of (numpy.ndarray, numpy.ndarray)
        The frequencies w / (2 pi) in Hz, ascending, shape (k,) (a negative eigenvalue counts
        as 0), and the mode shapes on the free DOFs, shape (n_free, k), as eigsh returns them.
    """
    from scipy.sparse.linalg import eigsh

    # a fixed starting vector: ARPACK's own is drawn from a generator whose state persists
    # across calls, so the last digits of a design's modes would depend on what this process
    # solved before it (and differ between a serial sweep and one over workers)
    v0 = np.random.default_rng(0).uniform(-1.0, 1.0, free.size)
    vals, vecs = eigsh(K[free][:, free], k=k, M=M[free][:, free], sigma=0.0, which="LM",
                       v0=v0)
    order = np.argsort(vals)
    return np.sqrt(np.maximum(vals[order], 0)) / (2 * np.pi), vecs[:, order]
