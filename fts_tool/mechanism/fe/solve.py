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
    """Lame parameters (lambda, mu); plane stress uses the reduced lambda."""
    from skfem.models.elasticity import lame_parameters

    lam, mu = lame_parameters(E, nu)
    if plane == "stress":
        lam = 2 * lam * mu / (lam + 2 * mu)
    elif plane != "strain":
        raise InputError(f"unknown plane model {plane!r}; expected stress or strain",
                         where="${fe_plane}")
    return lam, mu


def elastic(gmsh: Any, E: float, nu: float, plane: str) -> tuple[Any, Any]:
    """Mesh the current gmsh model; P2 vector basis and its elasticity stiffness."""
    pts, tri = mesh_to_arrays(gmsh)
    return elastic_basis(pts, tri, E, nu, plane)


def solve_static(K: Any, f: NDArray, fixed: NDArray) -> NDArray:
    """K u = f with the ``fixed`` DOFs clamped."""
    from skfem import condense, solve

    return solve(*condense(K, f, D=fixed))


def elastic_basis(points: NDArray, triangles: NDArray, E: float, nu: float, plane: str
                  ) -> tuple[Any, Any]:
    """P2 vector basis on a triangle mesh and its elasticity stiffness."""
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri
    from skfem.models.elasticity import linear_elasticity

    basis = Basis(MeshTri(points, triangles), ElementVector(ElementTriP2()))
    lam, mu = materials(E, nu, plane)
    return basis, linear_elasticity(lam, mu).assemble(basis)


def mass_matrix(basis: Any, rho: float) -> Any:
    """Consistent mass matrix of density ``rho``."""
    from skfem import BilinearForm
    from skfem.helpers import dot

    @BilinearForm
    def mass(u: Any, v: Any, w: Any) -> Any:
        return rho * dot(u, v)

    return mass.assemble(basis)


def lowest_modes(K: Any, M: Any, free: NDArray, k: int = 2) -> tuple[NDArray, NDArray]:
    """The ``k`` lowest natural frequencies (Hz) and their shapes on the free DOFs."""
    from scipy.sparse.linalg import eigsh

    # a fixed starting vector: ARPACK's own is drawn from a generator whose state persists
    # across calls, so the last digits of a design's modes would depend on what this process
    # solved before it (and differ between a serial sweep and one over workers)
    v0 = np.random.default_rng(0).uniform(-1.0, 1.0, free.size)
    vals, vecs = eigsh(K[free][:, free], k=k, M=M[free][:, free], sigma=0.0, which="LM",
                       v0=v0)
    order = np.argsort(vals)
    return np.sqrt(np.maximum(vals[order], 0)) / (2 * np.pi), vecs[:, order]
