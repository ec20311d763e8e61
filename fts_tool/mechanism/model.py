"""A mechanism as data: nodes (coordinates as parameter expressions), elements, grounds,
input and output; batched assembly, statics and modal analysis.

Assembly follows the compliance-derived matrix method: each element's local 6x6 stiffness
(``elements.stiffness_from_compliance``) and consistent mass are rotated by
Lambda^T K Lambda and scattered into the global (B, 3N, 3N) matrices; grounded nodes' DOFs
are removed; statics solve K_ff u = F and modes solve the generalised symmetric problem
K_ff phi = w^2 M_ff phi (via Cholesky of M_ff).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..io import read_toml
from . import elements as el
from .expr import Expr, compile_expr

__all__ = ["Element", "Mechanism", "Assembled", "load_mechanism", "RIGID_FACTOR"]

RIGID_FACTOR = 1e3  # penalty: rigid links are beams E x 1e3 stiffer (conditioning stays fine)
ELEMENT_TYPES = {"hinge": ("radius", "thickness"), "beam": ("thickness",),
                 "rigid": ("height",)}
DOF_NAMES = ("x", "y", "theta")


@dataclass
class Element:
    """One element: kind, end nodes and size expressions.

    Attributes
    ----------
    kind : str
        ``"hinge"``, ``"beam"`` or ``"rigid"``.
    i, j : int
        Node ids of its ends; its local x axis runs from i to j.
    sizes : dict of str to Expr
        ``radius`` and ``thickness`` (hinge), ``thickness`` (beam) or ``height`` (rigid), as
        expressions of the parameters (m).
    name : str
        Its name in messages and stress results (default: ``"<kind> <i>-<j>"`` when loaded).
    """

    kind: str
    i: int
    j: int
    sizes: dict[str, Expr]
    name: str = ""


@dataclass
class Mechanism:
    """Topology + parametrised geometry of a planar flexure mechanism."""

    name: str
    parameters: dict[str, float]
    nodes: dict[int, tuple[Expr, Expr]]
    elements: list[Element]
    ground: list[int]
    input_node: int
    input_moment_arm: Expr
    output_node: int
    point_masses: dict[int, Expr] = field(default_factory=dict)
    material: dict[str, float] = field(default_factory=dict)
    timoshenko: bool = True

    def __post_init__(self) -> None:
        ids = set(self.nodes)
        for e in self.elements:
            for n in (e.i, e.j):
                if n not in ids:
                    raise InputError(f"element {e.name or (e.i, e.j)} references node {n}, "
                                     f"which is not defined", where=f"{self.name}: elements")
        for n in [*self.ground, self.input_node, self.output_node, *self.point_masses]:
            if n not in ids:
                raise InputError(f"node {n} is referenced but not defined",
                                 where=f"{self.name}: nodes")
        self.order = sorted(ids)
        self.index = {n: k for k, n in enumerate(self.order)}
        # topology is fixed: group elements by kind and precompute their global DOF indices
        n_dof = 3 * len(self.order)
        self._groups = []
        for kind in ELEMENT_TYPES:
            group = [e for e in self.elements if e.kind == kind]
            if group:
                idx = np.array([np.r_[3 * self.index[e.i]:3 * self.index[e.i] + 3,
                                      3 * self.index[e.j]:3 * self.index[e.j] + 3]
                                for e in group])
                flat = (idx[:, :, None] * n_dof + idx[:, None, :]).reshape(len(group), 36)
                self._groups.append((kind, group, idx, flat))

    def dof(self, node: int, k: int) -> int:
        """Global index of DOF ``k`` (0 x, 1 y, 2 theta) of ``node``."""
        return 3 * self.index[node] + k

    def free_dofs(self) -> NDArray[np.int64]:
        """Indices of the DOFs not grounded."""
        fixed = {self.dof(n, k) for n in self.ground for k in range(3)}
        return np.array([d for d in range(3 * len(self.order)) if d not in fixed])

    def resolve(self, values: dict[str, Any]) -> dict[str, Any]:
        """Parameters with defaults filled in; unknown names are an error listing the valid."""
        unknown = set(values) - set(self.parameters)
        if unknown:
            raise InputError(f"unknown parameter(s) {sorted(unknown)}; valid: "
                             f"{', '.join(sorted(self.parameters))}", where=self.name)
        return {**self.parameters, **values}

    def assemble(self, values: dict[str, Any]) -> Assembled:
        """Global K and M for a batch (parameters may be arrays of shape (B,)).

        Elements of one kind are evaluated together, (B, n_e) at a time, so one design costs
        a fixed number of numpy calls whatever the element count.

        A parameter ``hinge_correction``, when the mechanism has one, is a per-design flag:
        0 gives the analytical (Euler-Bernoulli + shear) hinge compliances, 1 multiplies them
        by the plane-stress 2D-FE calibration factors (:func:`_hinge_fe_factors`); in a batch
        each design gets its own.

        Parameters
        ----------
        values : dict of str to Any
            Parameter values overriding the defaults (SI), scalars or arrays of shape (B,).

        Returns
        -------
        Assembled
            K and M of shape (B, 3N, 3N) with what statics and modes need.

        Raises
        ------
        InputError
            An unknown parameter name; ``hinge_correction`` other than 0 or 1; a non-positive
            element size; a zero-length element; a hinge whose nodes are not 2R apart.
        """
        p = self.resolve(values)
        batch = int(max(np.size(v) for v in p.values()))
        # hinge_correction is a flag per design (0: analytical hinges, 1: FE-calibrated); a
        # fraction has no meaning (the factors are not a weight), so it is refused
        hc = np.broadcast_to(np.asarray(p.get("hinge_correction", 0.0), float), (batch,))
        if not np.all((hc == 0.0) | (hc == 1.0)):
            bad = hc[(hc != 0.0) & (hc != 1.0)][0]
            raise InputError(f"hinge_correction: expected 0 (analytical hinges) or 1 "
                             f"(FE-calibrated), found {bad:g}", where=self.name)
        E, nu, rho = self.material["E"], self.material["nu"], self.material["rho"]

        memo: dict[str, NDArray[np.float64]] = {}

        def ev(expr: Expr) -> NDArray[np.float64]:
            v = memo.get(expr.text)
            if v is None:
                a = np.asarray(expr(p), float)
                v = a if a.shape == (batch,) else np.full(batch, a) if a.ndim == 0 else \
                    np.broadcast_to(a, (batch,))
                memo[expr.text] = v
            return v

        xy = {n: (ev(x), ev(y)) for n, (x, y) in self.nodes.items()}
        n_dof = 3 * len(self.order)
        K = np.zeros((batch, n_dof * n_dof))
        M = np.zeros((batch, n_dof * n_dof))
        b = ev(compile_expr("b", self.name))
        info = []
        for kind, group, idx, flat in self._groups:
            dx = np.stack([xy[e.j][0] - xy[e.i][0] for e in group], axis=1)  # (B, n_e)
            dy = np.stack([xy[e.j][1] - xy[e.i][1] for e in group], axis=1)
            L = np.hypot(dx, dy)
            sz = {k: np.stack([ev(e.sizes[k]) for e in group], axis=1)
                  for k in ELEMENT_TYPES[kind]}
            for k, v in sz.items():
                if np.any(v <= 0):
                    j = int(np.argmin(np.min(v, axis=0)))
                    raise InputError(f"element {group[j].name}: {k} must be positive, found "
                                     f"{float(np.min(v)):.4g}", where=self.name)
            if np.any(L <= 0):
                raise InputError(f"a {kind} element has zero length", where=self.name)
            bb = b[:, None]
            if kind == "hinge":
                R, t = sz["radius"], sz["thickness"]
                if np.any(np.abs(L - 2 * R) > 1e-9 + 1e-6 * L):
                    raise InputError("hinge nodes must be 2R apart", where=self.name)
                # per design: the factors where its flag is 1, ones (unscaled) where it is 0
                corr = np.where(hc[:, None, None] == 1.0, _hinge_fe_factors(R, t), 1.0) \
                    if np.any(hc) else None
                C = el.hinge_compliance(R, t, bb, E, nu, shear=self.timoshenko,
                                        correction=corr)
                Me = el.hinge_mass(R, t, bb, rho)
            elif kind == "beam":
                C = el.beam_compliance(L, sz["thickness"], bb, E, nu, shear=self.timoshenko)
                Me = el.beam_mass(L, sz["thickness"], bb, rho)
            else:
                C = el.beam_compliance(L, sz["height"], bb, E * RIGID_FACTOR, nu)
                Me = el.beam_mass(L, sz["height"], bb, rho)
            Ke = el.stiffness_from_compliance(C, L)
            lam = el.rotation(np.arctan2(dy, dx))
            lamT = np.swapaxes(lam, -1, -2)
            Kg, Mg = lamT @ Ke @ lam, lamT @ Me @ lam
            Kg2, Mg2 = Kg.reshape(batch, len(group), 36), Mg.reshape(batch, len(group), 36)
            for j in range(len(group)):  # no index repeats within one element
                K[:, flat[j]] += Kg2[:, j]
                M[:, flat[j]] += Mg2[:, j]
            info.append((kind, group, Ke, lam, idx, sz))
        K3 = K.reshape(batch, n_dof, n_dof)
        M3 = M.reshape(batch, n_dof, n_dof)
        for n, m in self.point_masses.items():
            mv = ev(m)
            d = self.dof(n, 0)
            M3[:, d, d] += mv
            M3[:, d + 1, d + 1] += mv
        return Assembled(self, p, K3, M3, info, xy)


def _hinge_fe_factors(R: NDArray, t: NDArray) -> NDArray:
    """FE-calibrated hinge compliance factors (c_xx, c_yy, c_tt) from plane-stress 2D FE of
    the notch (shared/notes/mechanism-model.md, Sec. 1.2): K_FE/K_EB = 0.9973 - 0.3693 (t/R)
    + 0.1490 (t/R)^2 for the rotation; the axial and shear factors at t/R = 0.3077 (1.264,
    1.116) are used as constants."""
    r = np.asarray(t) / np.asarray(R)
    k_rot = 1.0 / (0.9973 - 0.3693 * r + 0.1490 * r**2)
    return np.stack([np.full_like(r, 1.264), np.full_like(r, 1.116), k_rot], axis=-1)


@dataclass
class Assembled:
    """Global stiffness and mass of a batch of designs, with what statics need."""

    mech: Mechanism
    params: dict[str, Any]
    K: NDArray[np.float64]
    M: NDArray[np.float64]
    info: list[Any]
    xy: dict[int, tuple[NDArray, NDArray]]

    def reduced(self) -> tuple[NDArray, NDArray, NDArray]:
        """Free DOFs and the stiffness and mass restricted to them."""
        if not hasattr(self, "_reduced"):
            f = self.mech.free_dofs()
            self._reduced = (f, self.K[:, f[:, None], f[None, :]], self.M[:, f[:, None],
                                                                          f[None, :]])
        return self._reduced

    def solve(self, *loads: dict[tuple[int, int], NDArray | float]) -> list[NDArray]:
        """Static displacements (B, 3N) for each load case {(node, dof): value}."""
        f, Kff, _ = self.reduced()
        batch = self.K.shape[0]
        F = np.zeros((batch, self.K.shape[1], len(loads)))
        for c, case in enumerate(loads):
            for (n, k), v in case.items():
                F[:, self.mech.dof(n, k), c] += v
        try:
            uf = np.linalg.solve(Kff, F[:, f, :])
        except np.linalg.LinAlgError:
            raise self._singular(Kff, f) from None
        # a mechanism mode shows as a huge displacement against the stiffest element's scale
        ref = np.max(np.abs(np.diagonal(Kff, axis1=1, axis2=2)), axis=1)
        if not np.all(np.isfinite(uf)) or np.any(np.max(np.abs(uf), axis=(1, 2)) * ref > 1e12):
            raise self._singular(Kff, f)
        out = []
        for c in range(len(loads)):
            u = np.zeros((batch, self.K.shape[1]))
            u[:, f] = uf[..., c]
            out.append(u)
        return out

    def _singular(self, Kff: NDArray, f: NDArray) -> InputError:
        w, v = np.linalg.eigh(Kff[0])
        d = int(f[int(np.argmax(np.abs(v[:, 0])))])
        node = self.mech.order[d // 3]
        return InputError(f"singular stiffness: the mechanism has a free motion (mechanism "
                          f"mode) at node {node} DOF {DOF_NAMES[d % 3]}",
                          where=self.mech.name, hint="ground or connect that node")

    def modes(self, n: int = 2, *, shapes: bool = False
              ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """First ``n`` natural frequencies (B, n) in Hz and, on request, mode shapes
        (B, 3N, n)."""
        f, Kff, Mff = self.reduced()
        Lc = np.linalg.cholesky(Mff)
        Li = np.linalg.inv(Lc)
        A = Li @ Kff @ np.swapaxes(Li, -1, -2)
        A = 0.5 * (A + np.swapaxes(A, -1, -2))
        if not shapes:
            lam = np.linalg.eigvalsh(A)
            return np.sqrt(np.maximum(lam[..., :n], 0)) / (2 * np.pi), None
        lam, vec = np.linalg.eigh(A)
        phi = np.swapaxes(Li, -1, -2) @ vec[..., :n]
        out = np.zeros((self.K.shape[0], self.K.shape[1], n))
        out[:, f, :] = phi
        return np.sqrt(np.maximum(lam[..., :n], 0)) / (2 * np.pi), out


def _number(v: Any, where: str) -> float:
    """A finite number (int or float; a numeric string as before) or an InputError at where."""
    if not isinstance(v, bool):
        try:
            x = float(v)
        except (TypeError, ValueError):
            pass
        else:
            if np.isfinite(x):
                return x
    raise InputError(f"expected a finite number, found {v!r}", where=where)


def _node_id(v: Any, where: str) -> int:
    """A node id: an integer (a TOML key is a string of one) or an InputError at where."""
    if isinstance(v, int) and not isinstance(v, bool):
        return v
    if isinstance(v, str) and v.strip().lstrip("+-").isdigit():
        return int(v)
    raise InputError(f"expected an integer node id, found {v!r}", where=where)


def _table(d: Any, key: str, where: str) -> dict[str, Any]:
    """``d[key]`` as a TOML table (missing: KeyError, reported as a missing key)."""
    v = d[key]
    if not isinstance(v, dict):
        raise InputError(f"expected a table [{key}], found {v!r}", where=f"{where}: {key}")
    return v


def _list(v: Any, where: str, n: int | None = None) -> list[Any]:
    """``v`` as a list (of ``n`` items when given) or an InputError at where."""
    if not isinstance(v, list) or (n is not None and len(v) != n):
        what = f"a list of {n} items" if n is not None else "a list"
        raise InputError(f"expected {what}, found {v!r}", where=where)
    return v


def load_mechanism(path: str | os.PathLike[str]) -> Mechanism:
    """Read a mechanism definition (TOML).

    The file has ``[parameters]`` (name = number, SI), ``[nodes]`` (node id = [x, y], each a
    number or an expression of the parameters, m), ``[[elements]]`` (``type`` = ``"hinge"``
    with ``radius`` and ``thickness``, ``"beam"`` with ``thickness`` or ``"rigid"`` with
    ``height``; ``nodes`` = [i, j]; optional ``name``), ``[ground] nodes``, ``[input]`` (``node``
    and optional ``moment_arm``, default 0), ``[output] node``, ``[material]`` (``E``, ``nu``,
    ``rho``), and optionally ``[masses]`` (node id = point mass, kg), ``name`` (default: the
    file's stem) and ``timoshenko`` (default true). The out-of-plane width is the parameter
    ``b``, which :meth:`Mechanism.assemble` requires.

    Everything is checked here, before anything is assembled: every value's type, and every
    expression (node coordinates, element sizes, point masses, the moment arm) against the
    parameters defined; each error names the file and the field.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file, e.g. ``fts_tool/mechanism/templates/fts_zhu2019.toml``.

    Returns
    -------
    Mechanism
        The parsed mechanism, with its parameter defaults; nothing is assembled yet.

    Raises
    ------
    InputError
        The file cannot be read as TOML (from :func:`~fts_tool.io.read_toml`); a required key is
        missing (the parameter ``b`` and the material's ``E``, ``nu``, ``rho`` included); a
        parameter or material value is not a finite number; a node id is not an integer; a
        section is not a table, or a coordinate pair, an element's ``nodes`` or the ground
        ``nodes`` not a list (of two items for the first two); an element's type is unknown;
        an expression is invalid or uses a parameter that is not defined; an element or a
        ground, input, output or mass references an undefined node (from :class:`Mechanism`).
    """
    where = str(path)
    d = read_toml(path)
    try:
        params = {k: _number(v, f"{where}: parameters.{k}")
                  for k, v in _table(d, "parameters", where).items()}
        nodes = {}
        for key, v in _table(d, "nodes", where).items():
            at = f"{where}: nodes.{key}"
            x, y = _list(v, at, 2)
            nodes[_node_id(key, at)] = (compile_expr(x, at), compile_expr(y, at))
        elems = []
        for k, e in enumerate(_list(d["elements"], f"{where}: elements")):
            at = f"{where}: elements[{k}]"
            if not isinstance(e, dict):
                raise InputError(f"expected a table, found {e!r}", where=at)
            kind = e["type"]
            if kind not in ELEMENT_TYPES:
                raise InputError(f"unknown element type {kind!r}; expected one of: "
                                 f"{', '.join(ELEMENT_TYPES)}", where=at)
            sizes = {s: compile_expr(e[s], f"{at}.{s}") for s in ELEMENT_TYPES[kind]}
            i, j = (_node_id(n, f"{at}.nodes") for n in _list(e["nodes"], f"{at}.nodes", 2))
            elems.append(Element(kind, i, j, sizes, str(e.get("name", f"{kind} {i}-{j}"))))
        masses = {_node_id(k, f"{where}: masses.{k}"): compile_expr(v, f"{where}: masses.{k}")
                  for k, v in (_table(d, "masses", where) if "masses" in d else {}).items()}
        inp = _table(d, "input", where)
        material = {k: _number(v, f"{where}: material.{k}")
                    for k, v in _table(d, "material", where).items()}
        for name in ("E", "nu", "rho"):  # what assemble reads: a KeyError there otherwise
            if name not in material:
                raise InputError(f"missing key '{name}'", where=f"{where}: material")
        mech = Mechanism(
            name=str(d.get("name", Path(path).stem)), parameters=params, nodes=nodes,
            elements=elems,
            ground=[_node_id(n, f"{where}: ground.nodes")
                    for n in _list(_table(d, "ground", where)["nodes"], f"{where}: ground.nodes")],
            input_node=_node_id(inp["node"], f"{where}: input.node"),
            input_moment_arm=compile_expr(inp.get("moment_arm", 0.0),
                                          f"{where}: input.moment_arm"),
            output_node=_node_id(_table(d, "output", where)["node"], f"{where}: output.node"),
            point_masses=masses, material=material,
            timoshenko=bool(d.get("timoshenko", True)))
    except KeyError as err:
        raise InputError(f"missing key {err}", where=where) from None
    if "b" not in params:  # the out-of-plane width, which every assembly reads
        raise InputError("missing key 'b' (the out-of-plane width, m)",
                         where=f"{where}: parameters")
    # every expression, not only the coordinates: a size, mass or moment arm naming an
    # undefined parameter would otherwise fail only when first assembled
    exprs = [ex for xy in nodes.values() for ex in xy]
    exprs += [ex for e in elems for ex in e.sizes.values()]
    exprs += [*masses.values(), mech.input_moment_arm]
    for ex in exprs:
        bad = ex.names - set(params)
        if bad:
            raise InputError(f"expression {ex.text!r} uses unknown parameter(s) "
                             f"{sorted(bad)}; known: {', '.join(sorted(params))}",
                             where=ex.where)
    return mech
