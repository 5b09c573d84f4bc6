"""Craig-Bampton reduction of a shaft FE model to rigid-body interfaces + modes.

Pure numpy/scipy (no Exudyn). The reduced matrices feed both ways of putting a
flexible shaft into Exudyn (docs/exudyn-notes.md §4): the linear CB superelement
(one ``ObjectGenericODE2`` on one rigid-body node per station plus one node for
the modal coordinates) and the FFRF object (builders/ffrf.py), which takes the
same basis as nodal mode shapes (:func:`reduce_with_interfaces` with
``keep_shapes=True``).

Read top to bottom:

1. :class:`Interface` and :func:`interface_transformation` — how each station's
   6-DOF master is tied to the FE nodes of its physical interface: rigidly
   (RBE2: every node follows the master) or as a weighted average (RBE3: the
   master is the weighted least-squares rigid motion of the nodes, which stay
   free to deform); :func:`rbe2_transformation` is the all-rigid special case,
   :func:`resultant_rows` the nodal forces' resultant about a point;
2. :func:`craig_bampton` — the generic fixed-interface reduction of any
   (K, M) to given boundary DOFs (static constraint modes + normal modes);
3. :class:`ModalBasis` — the reduced model of one shaft, with ``save`` /
   ``load`` (npz, checked against a key and a checksum),
   :func:`cached_basis` (rebuild when stale or corrupt, atomic write),
   :func:`cache_file` (where a cache file goes when a directory is in the way)
   and :func:`load_arrays` / :func:`save_arrays` (other arrays derived from a
   basis, checked the same way);
4. :func:`reduce_with_interfaces` / :func:`reduce_with_rings` — the ties, then CB
   with the masters as boundary, for a 3D solid mesh (3 DOF/node) or a beam model
   (6 DOF/node, single-node "rings", see :func:`beam_rings`).

Degree-of-freedom conventions
-----------------------------
*FE models*: node-interleaved, DOF ``d·i + c`` is component c of node i, with
``d = 3`` (solid: u_x, u_y, u_z) or ``d = 6`` (beam: u_x, u_y, u_z, θ_x, θ_y,
θ_z, as in :mod:`flexgear.fe.beam`).

*Masters*: 6 per station, ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` of the station
centre, in m and rad (small rotation vector, right-handed) — the coordinates of
an Exudyn rigid-body node placed at the centre.

*Reduced model* (:class:`ModalBasis`): ``[station 0 (6), station 1 (6), …,
q_1 … q_n_modes]``; station k occupies DOFs ``6k … 6k+5``; the modal
coordinates q are amplitudes of mass-normalised fixed-interface modes (units
√kg·m, so their block of M is the identity and their block of K is diag(ω_j²)).
(The reduced model still calls the stations "rings": ``ring_names``,
``ring_centres``.)

Units: SI throughout; frequencies in Hz.
"""
from __future__ import annotations

import hashlib
import logging
import math
import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flexgear.atomic import staged
from flexgear.errors import FlexgearError

__all__ = [
    "BasisCacheError",
    "Interface",
    "ModalBasis",
    "RingSet",
    "beam_rings",
    "cache_file",
    "cached_basis",
    "craig_bampton",
    "interface_transformation",
    "load_arrays",
    "make_key",
    "rbe2_transformation",
    "rbe3_average",
    "reduce_with_interfaces",
    "reduce_with_rings",
    "resultant_rows",
    "save_arrays",
]

_log = logging.getLogger(__name__)

#: Problems at most this size (interior DOFs) use dense eigensolvers.
_DENSE_LIMIT = 1500

#: Version tag written into every saved basis; a different tag is not trusted.
# SuperLU for symmetric positive definite FE matrices: symmetric ordering, no
# pivoting. 30k-DOF Tet10 shaft: factor 1.3 s / solve 28 ms, against 3.7 s / 39 ms
# with pivoting and 1.5 s / 50 ms with the default COLAMD ordering.
_SPD_LU = {"permc_spec": "MMD_AT_PLUS_A", "diag_pivot_thresh": 0.0, "options": {"SymmetricMode": True}}
# Saddle-point matrices of constrained interiors (_Interior): the same ordering,
# threshold pivoting that keeps a diagonal pivot down to 1e-3 of its column (the
# multiplier rows have a zero diagonal). Three-speed shafts, 14k–26k DOF: factor
# 0.6–2.4 s, relative residual ≤ 2e-13 before refinement.
_SADDLE_LU = {"permc_spec": "MMD_AT_PLUS_A", "diag_pivot_thresh": 1e-3, "options": {"SymmetricMode": True}}
_FORMAT = "flexgear.ModalBasis/2"  # 2: mode_shares


class BasisCacheError(FlexgearError):
    """A saved :class:`ModalBasis` is corrupt, of another format, or stale (key mismatch)."""


# --------------------------------------------------------------------------- #
# 1. Interfaces: rigid (RBE2) and distributing (RBE3) ties
# --------------------------------------------------------------------------- #
#: Interface kinds (see :class:`Interface`).
RBE2, RBE3 = "rbe2", "rbe3"


@dataclass(frozen=True, eq=False)
class Interface:
    """The FE nodes a station's 6-DOF master is tied to, and how.

    Attributes
    ----------
    nodes : (k,) node indices of the interface (a seat surface, an end face, a
        cross-section, a ring)
    kind : ``"rbe2"`` — every node moves rigidly with the master (a rigid hub
        bonded to the surface; the nodes lose their own DOFs), or ``"rbe3"`` —
        the master is the weighted least-squares rigid motion of the nodes, which
        keep their DOFs (a force or a mass on the master is spread over the
        nodes as a traction and adds no stiffness)
    weights : (k,) positive RBE3 weights (e.g. the nodes' shares of the
        interface area); ignored for RBE2. They need not sum to 1.

    RBE2 and RBE3 are the names of the NASTRAN rigid and interpolation elements
    (MSC Nastran Quick Reference Guide, "RBE2", "RBE3"); the RBE3 average here is
    the weighted least-squares fit of a rigid motion to the nodal displacements,
    which is also what Exudyn's ``MarkerSuperElementRigid`` computes (its
    "alternative approach", docs of Exudyn 1.13).
    """

    nodes: np.ndarray
    kind: str = RBE2
    weights: np.ndarray | None = None

    def __post_init__(self):
        nodes = np.asarray(self.nodes, dtype=np.int64).ravel()
        if self.kind not in (RBE2, RBE3):
            raise ValueError(f"interface kind must be {RBE2!r} or {RBE3!r}, got {self.kind!r}")
        w = None
        if self.kind == RBE3:
            if self.weights is None:
                raise ValueError("an RBE3 interface needs weights (one per node)")
            w = np.asarray(self.weights, dtype=float).ravel()
            if w.shape != nodes.shape or not np.all(np.isfinite(w)) or not np.all(w > 0.0):
                raise ValueError(f"RBE3 weights must be {nodes.size} finite positive numbers")
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "weights", w)


@dataclass(frozen=True, eq=False)
class RingSet:
    """Anything :func:`reduce_with_rings` accepts as ``mesh_like`` (duck type).

    nodes : (n, 3) node coordinates [m]
    rings : name -> node indices of the ring (1 node for a beam station)
    ring_centres : name -> (3,) master point of the ring [m]
    key : hash of the geometry/mesh the nodes come from
    """

    nodes: np.ndarray
    rings: Mapping[str, np.ndarray]
    ring_centres: Mapping[str, np.ndarray]
    key: str = ""


def _check_rings(n_nodes: int, ring_nodes, ring_centres) -> tuple[tuple[str, ...], list[np.ndarray], np.ndarray]:
    names = tuple(ring_nodes)
    if not names:
        raise ValueError("need at least one ring")
    idx = []
    seen = np.zeros(n_nodes, dtype=bool)
    for name in names:
        if name not in ring_centres:
            raise ValueError(f"ring {name!r} has no centre in ring_centres")
        r = np.asarray(ring_nodes[name], dtype=int).ravel()
        if r.size == 0:
            raise ValueError(f"ring {name!r} has no nodes")
        if r.min() < 0 or r.max() >= n_nodes:
            raise ValueError(f"ring {name!r} has node indices outside 0..{n_nodes - 1}")
        if np.unique(r).size != r.size:
            raise ValueError(f"ring {name!r} lists a node twice")
        if np.any(seen[r]):
            raise ValueError(f"ring {name!r} shares nodes with another ring")
        seen[r] = True
        idx.append(r)
    centres = np.array([np.asarray(ring_centres[n], dtype=float).reshape(3) for n in names])
    return names, idx, centres


def _rigid_rows(rel: np.ndarray) -> np.ndarray:
    """(3k, 6) map of a master [u_c; θ_c] to the small rigid motion u_c + θ_c × rel of k points."""
    k = rel.shape[0]
    R = np.zeros((3 * k, 6))
    rx, ry, rz = rel.T
    R[0::3, 0] = R[1::3, 1] = R[2::3, 2] = 1.0
    R[0::3, 4], R[0::3, 5] = rz, -ry
    R[1::3, 5], R[1::3, 3] = rx, -rz
    R[2::3, 3], R[2::3, 4] = ry, -rx
    return R


def resultant_rows(rel: np.ndarray) -> np.ndarray:
    """(6, 3k) map of the forces f_i on k points (interleaved x, y, z) at ``rel``
    [m] from a point c to their resultant [F; M] = [Σ f_i; Σ rel_i × f_i] about c
    [N, N·m]: the transpose of the rigid map of :func:`_rigid_rows`, by virtual
    work (Σ f_i · (u_c + θ × rel_i) = F · u_c + M · θ)."""
    return _rigid_rows(np.asarray(rel, dtype=float).reshape(-1, 3)).T


def _check_spans_rigid_motion(R: np.ndarray, name: str, count: int, d: int) -> None:
    sv = np.linalg.svd(R, compute_uv=False)
    if sv.size < 6 or sv[5] <= 1e-10 * sv[0]:
        raise ValueError(
            f"interface {name!r}: its {count} node(s) do not fix a rigid motion "
            f"(need 3 non-collinear nodes for {d}-DOF nodes)"
        )


def rbe3_average(rel: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(6, 3k) RBE3 map A: master [u_c; θ_c] = A · (nodal displacements of the k nodes).

    The weighted least-squares rigid motion: A = G⁻¹ [w_1 R_1ᵀ … w_k R_kᵀ] with
    R_i the (3, 6) rigid map of node i at ``rel[i]`` from the master point
    (u_i = u_c + θ_c × rel_i) and G = Σ w_i R_iᵀ R_i. A · R = I: a rigid motion
    of the nodes is reproduced exactly; the transpose spreads a master force /
    moment over the nodes as f_i = w_i R_i G⁻¹ [F; M] (statically equivalent to it).
    """
    R = _rigid_rows(rel)
    wr = R * np.repeat(weights, 3)[:, None]
    G = R.T @ wr
    return np.linalg.solve(G, wr.T)


def interface_transformation(
    nodes: np.ndarray,
    interfaces: Mapping[str, Interface],
    centres: Mapping[str, Sequence[float]],
    n_dof_per_node: int = 3,
) -> tuple[sp.csr_matrix, tuple[str, ...], np.ndarray]:
    """Sparse map from the free DOFs + the interfaces' masters to all FE DOFs.

    RBE2 interface k (nodes S_k) — every node follows the master at x_c::

        u_i = u_c + θ_c × (x_i − x_c)        (and θ_i = θ_c when d = 6)

    RBE3 interface k — the master is the weighted least-squares rigid motion of
    its nodes, m_k = A_k u_S (:func:`rbe3_average`). Six of the nodes' DOFs (the
    columns of A_k chosen by QR with column pivoting, Golub & Van Loan, "Matrix
    Computations", 4th ed., 2013, §5.4.2) become dependent,
    u_d = A_d⁻¹ (m_k − A_f u_f); the others stay free. Both are exact for the
    small rotations of a linear model.

    Parameters
    ----------
    nodes : (n, 3) node coordinates [m]
    interfaces : name -> :class:`Interface` (node sets disjoint between interfaces;
        RBE3 only with d = 3)
    centres : name -> (3,) master point [m]
    n_dof_per_node : d = 3 (solid) or 6 (nodes with rotations)

    Returns
    -------
    T : (d·n, n_free + 6·n_interfaces) CSR, ``u_full = T @ [u_free; masters]``.
        Columns: first the n_free free DOFs (every DOF of every node outside the
        RBE2 sets, except the six dependent DOFs of each RBE3 set, in ascending
        global DOF order; T is the identity on them), then 6 per interface,
        ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` of ``names[k]`` in columns
        ``n_free + 6k … n_free + 6k + 5``.
    names : the interface names in column order (the order of ``interfaces``)
    free : (n_free,) the global DOF index of each free column

    Raises
    ------
    ValueError
        bad indices, overlapping interfaces, or an interface whose nodes cannot
        define a rigid motion (fewer than 3 non-collinear nodes for d = 3: T
        would lose column rank)
    """
    nodes = np.asarray(nodes, dtype=float)
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise ValueError(f"nodes must have shape (n, 3), got {nodes.shape}")
    d = int(n_dof_per_node)
    if d not in (3, 6):
        raise ValueError(f"n_dof_per_node must be 3 or 6, got {n_dof_per_node!r}")
    n = nodes.shape[0]
    names, idx, centre_arr = _check_rings(n, {k: v.nodes for k, v in interfaces.items()}, centres)
    kinds = [interfaces[k].kind for k in names]
    if d == 6 and RBE3 in kinds:
        raise ValueError("RBE3 interfaces need 3-DOF (solid) nodes")

    # dependent DOFs and their rows (A_d⁻¹, −A_d⁻¹ A_f) of every RBE3 interface
    rigid = np.zeros(n * d, dtype=bool)
    dependent: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    for k, (name, r, c) in enumerate(zip(names, idx, centre_arr)):
        rel = nodes[r] - c
        R = _rigid_rows(rel)
        if kinds[k] == RBE2:
            if d == 6:  # the nodes' rotations follow θ_c too
                R = np.vstack([R, np.tile(np.eye(6)[3:], (r.size, 1))])
            _check_spans_rigid_motion(R, name, r.size, d)
            rigid[(d * r[:, None] + np.arange(d)).ravel()] = True
            continue
        w = interfaces[name].weights
        _check_spans_rigid_motion(R * np.sqrt(np.repeat(w, 3))[:, None], name, r.size, d)
        A = rbe3_average(rel, w)
        _, _, piv = scipy.linalg.qr(A, mode="economic", pivoting=True)
        dep = np.sort(piv[:6])
        rest = np.setdiff1d(np.arange(A.shape[1]), dep)
        Ad_inv = np.linalg.inv(A[:, dep])
        dofs = (3 * r[:, None] + np.arange(3)).ravel()
        dependent.append((k, dofs[dep], Ad_inv, dofs[rest], -Ad_inv @ A[:, rest]))
    is_dep = np.zeros(n * d, dtype=bool)
    for _, gd, _, _, _ in dependent:
        is_dep[gd] = True
    free = np.flatnonzero(~rigid & ~is_dep)
    n_free = free.size
    col_of = np.full(n * d, -1, dtype=np.int64)
    col_of[free] = np.arange(n_free)

    rows = [free]
    cols = [np.arange(n_free)]
    vals = [np.ones(n_free)]
    for k, (r, c) in enumerate(zip(idx, centre_arr)):
        if kinds[k] != RBE2:
            continue
        base = n_free + 6 * k
        R = _rigid_rows(nodes[r] - c)
        for comp in range(3):
            for col in range(6):
                v = R[comp::3, col]
                if np.any(v != 0.0):
                    rows.append(d * r + comp)
                    cols.append(np.full(r.size, base + col))
                    vals.append(v)
        if d == 6:
            for comp in range(3, 6):
                rows.append(d * r + comp)
                cols.append(np.full(r.size, base + comp))
                vals.append(np.ones(r.size))
    for k, gd, Ad_inv, gf, coupling in dependent:
        base = n_free + 6 * k
        rows.append(np.repeat(gd, 6))
        cols.append(np.tile(base + np.arange(6), 6))
        vals.append(Ad_inv.ravel())
        rows.append(np.repeat(gd, gf.size))
        cols.append(np.tile(col_of[gf], 6))
        vals.append(coupling.ravel())
    T = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(d * n, n_free + 6 * len(names)),
    ).tocsr()
    T.eliminate_zeros()
    return T, names, free


def rbe2_transformation(
    nodes: np.ndarray,
    ring_nodes: Mapping[str, Sequence[int]],
    ring_centres: Mapping[str, Sequence[float]],
    n_dof_per_node: int = 3,
) -> tuple[sp.csr_matrix, tuple[str, ...]]:
    """Sparse map from interior + ring-master DOFs to all FE DOFs (rigid rings, RBE2).

    Every node i of ring k moves rigidly with the ring's master at its centre
    x_c::

        u_i = u_c + θ_c × (x_i − x_c)         (and θ_i = θ_c when d = 6)

    exact for the small rotations of a linear model
    (:func:`interface_transformation` with every interface RBE2).

    Parameters
    ----------
    nodes : (n, 3) node coordinates [m]
    ring_nodes : ring name -> node indices (non-empty, disjoint between rings)
    ring_centres : ring name -> (3,) centre [m]
    n_dof_per_node : d = 3 (solid) or 6 (nodes with rotations)

    Returns
    -------
    T : (d·n, n_int + 6·n_rings) CSR, ``u_full = T @ [u_interior; masters]``.
        Columns: first the n_int interior DOFs (every DOF of every node in no
        ring, in ascending global DOF order; T is the identity on them), then 6
        per ring, ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` of ring ``master_names[k]``
        in columns ``n_int + 6k … n_int + 6k + 5``.
    master_names : the ring names in column order (the order of ``ring_nodes``)

    Raises
    ------
    ValueError
        bad indices, overlapping rings, or a ring whose nodes cannot define a
        rigid motion (with d = 3 fewer than 3 non-collinear nodes: T would lose
        column rank).
    """
    T, names, _ = interface_transformation(
        nodes, {k: Interface(v) for k, v in ring_nodes.items()}, ring_centres, n_dof_per_node)
    return T, names


# --------------------------------------------------------------------------- #
# 2. Generic Craig-Bampton
# --------------------------------------------------------------------------- #
def _as_csc(A, name: str) -> sp.csc_matrix:
    A = sp.csc_matrix(A, dtype=float)
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"{name} must be square, got shape {A.shape}")
    return A


def _symmetric(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + A.T)


def _fix_signs(V: np.ndarray) -> np.ndarray:
    """Make the largest-magnitude entry of each column positive (reproducible bases)."""
    if V.size:
        k = np.argmax(np.abs(V), axis=0)
        V = V * np.where(V[k, np.arange(V.shape[1])] < 0.0, -1.0, 1.0)
    return V


#: K_ii counts as singular when λ_min <= _SINGULAR_RTOL · λ_ref (see :func:`_check_restrained`).
_SINGULAR_RTOL = 1e-14


def _lowest_eigenpairs(Kii, Mii, solver, n_want: int):
    """Lowest ``n_want`` eigenpairs of K_ii φ = λ M_ii φ (with C φ = 0 when the
    interior is constrained), M-orthonormal, λ ascending."""
    n_i = Kii.shape[0]
    C = solver.C
    if n_i <= _DENSE_LIMIT or n_want >= n_i - 1 - (0 if C is None else C.shape[0]):
        if C is None:
            return scipy.linalg.eigh(Kii.toarray(), Mii.toarray(), subset_by_index=[0, n_want - 1])
        Z = scipy.linalg.null_space(C.toarray())
        lam, V = scipy.linalg.eigh(_symmetric(Z.T @ (Kii @ Z)), _symmetric(Z.T @ (Mii @ Z)),
                                   subset_by_index=[0, n_want - 1])
        return lam, Z @ V
    op = spla.LinearOperator((n_i, n_i), matvec=solver.solve, dtype=float)
    _, Q = spla.eigsh(Kii, k=n_want, M=Mii, sigma=0.0, which="LM", OPinv=op)
    # Rayleigh-Ritz on the Lanczos vectors: exact M-orthonormality and K-diagonality
    lam, V = scipy.linalg.eigh(_symmetric(Q.T @ (Kii @ Q)), _symmetric(Q.T @ (Mii @ Q)))
    return lam, Q @ V


class _Interior:
    """Solutions of the interior problem: K_ii x = f, or with linear constraints
    C x = g by Lagrange multipliers,

        [K_ii  s Cᵀ] [x]   [ f ]
        [s C   0   ] [μ] = [s g]        (s = max |K_ii|: rows of one scale)

    (e.g. Bathe, "Finite Element Procedures", 2nd ed., 2014, §3.4.1). The
    constraints here are the RBE3 averages of the interfaces: dense over an
    interface's nodes, so eliminating them would couple every pair of those nodes
    in K_ii (measured: 3× the non-zeros and 2–3× the factorisation time of
    K_ii with rings); as multipliers they cost six rows each. The saddle-point
    matrix is indefinite: factorised with threshold pivoting that prefers the
    diagonal (:data:`_SADDLE_LU`); its relative residual, ≤ 2e-13 on the
    three-speed shafts, needs no refinement: a static mode off by δ changes the
    reduced stiffness by O(δ²) (it is a minimum of the energy), and the Lanczos
    vectors go through a Rayleigh-Ritz step.
    """

    def __init__(self, Kii, C=None):
        self.n, self.C = Kii.shape[0], C
        try:
            if C is None:
                self.lu = spla.splu(Kii, **_SPD_LU)
                return
            self.scale = float(abs(Kii).max())
            Cs = sp.csr_matrix(C) * self.scale
            self.S = sp.bmat([[Kii, Cs.T], [Cs, None]], format="csc")
            self.lu = spla.splu(self.S, **_SADDLE_LU)
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise ValueError("K_ii is singular: the boundary DOFs do not restrain the interior") from exc

    def solve(self, f, g=None) -> np.ndarray:
        """x with K_ii x (+ Cᵀ μ) = f and C x = g (default 0); f, g: vectors or columns."""
        f = np.asarray(f, dtype=float)
        if self.C is None:
            return self.lu.solve(f)
        n_c = self.C.shape[0]
        tail = np.zeros((n_c,) + f.shape[1:]) if g is None else self.scale * np.asarray(g, dtype=float)
        return self.lu.solve(np.concatenate([f, tail]))[: self.n]


def _check_restrained(Kii, Mii, solver, phi0: np.ndarray) -> None:
    """Raise ValueError when K_ii is singular (the boundary leaves a rigid motion free).

    Criterion
    ---------
    K is positive semi-definite and, for one connected elastic body, K u = 0
    exactly for the six rigid motions u. Hence K_ii φ = 0 with φ ≠ 0 if and
    only if ``[φ; 0]`` (interior φ, boundary at rest) is a rigid motion: the
    boundary DOFs do not fix all six. Then the lowest eigenvalue λ_min of
    K_ii φ = λ M_ii φ is zero, and a backward-stable eigensolver returns it as
    round-off of *either sign*, |λ_min| = O(ε·λ_max) (Golub & Van Loan,
    "Matrix Computations", 4th ed., 2013, §8.1 and §8.7), ε = 2.2e-16. SuperLU
    factors such a K_ii without complaint (its smallest pivot is round-off, not
    an exact zero), so neither the factorisation nor the sign of λ_min is a
    test.

    The test is relative: ``λ_min <= _SINGULAR_RTOL · λ_ref`` with the cheap
    scale λ_ref = max_j K_jj / M_jj, the largest Rayleigh quotient of a unit
    vector, so λ_ref <= λ_max; by the element eigenvalue bound (Irons &
    Treharne, "A bound theorem in eigenvalues and its practical applications",
    1971) λ_max is at most the largest element eigenvalue, and measured
    λ_max / λ_ref = 1.3 … 4 (Tet10 shafts, Timoshenko beams). λ_min is the
    Rayleigh quotient of one inverse-iteration step ``x = K_ii⁻¹ M_ii φ_0``
    from the eigensolver's lowest vector φ_0: for a regular K_ii that is λ_0
    itself, for a singular one x is the null vector amplified by 1/round-off
    and its quotient is far below the eigensolver's round-off. Measured
    λ_min / λ_ref:

    ================================================  ==================  ==============
    model, boundary                                   eigensolver         after the step
    ================================================  ==================  ==============
    *under-restrained (singular K_ii)*
    beam d 40 × 400 mm, one node's translations       −3.5e-16 … 1.3e-16  ≤ 3.2e-18
    beam, translations of 3 stations (axis free)      −2.7e-16 … 3.2e-16  ≤ 2.7e-18
    beam, one station without u_z                     −3.5e-16 … 2.0e-16  ≤ 1.7e-17
    Tet10 h 15 / 10 mm, one ring's translations       −2.5e-20 / −2.6e-19
    Tet10, x-DOFs of one ring's nodes                 −5.6e-20 / −1.2e-19
    Tet10, translations of 2 nodes (a line)           7.2e-20 / 3.0e-20
    *restrained*
    Tet10 h 15 mm, 3 rings / 1 ring (clamped-free)    6.7e-6 / 9.5e-9
    beam 2 m × d 10 mm clamped-free, 5 mm elements    2.9e-11 (f_1 = 1.81 Hz)
    ================================================  ==================  ==============

    (dense ``eigh`` on the beams, shift-invert Lanczos on the Tet10 meshes;
    tests/fe/test_craig_bampton.py.) A physical fixed-interface mode of a
    gearbox shaft is never below ~1 Hz, λ >= (2π · 1 Hz)² = 39.5 s⁻², while
    λ_ref is 3.7e11 … 4.4e12 s⁻² on the beams and 8e13 … 2.3e14 s⁻² on the
    Tet10 meshes (h = 10 … 15 mm, it grows as 1/h²): a 1 Hz mode there is at
    λ_min / λ_ref >= 1.7e-13. ``_SINGULAR_RTOL = 1e-14`` sits 28× above the
    worst round-off of the eigensolver alone (600× above it after the
    inverse-iteration step) and 17× below a 1 Hz mode on the h = 15 mm mesh;
    it rejects fixed-interface frequencies below √(1e-14 λ_ref)/2π, 0.24 Hz on
    that mesh and 0.01 Hz on the beam.
    """
    d_m = np.asarray(Mii.diagonal()).ravel()
    d_k = np.asarray(Kii.diagonal()).ravel()
    if not np.all(d_m > 0.0):
        raise ValueError("M_ii is not positive definite: an interior DOF has no mass")
    lam_ref = float(np.max(d_k / d_m))
    x = solver.solve(np.asarray(Mii @ phi0).ravel())
    x_m_x = float(x @ (Mii @ x))
    lam_min = float(x @ (Kii @ x)) / x_m_x if np.all(np.isfinite(x)) and x_m_x > 0.0 else 0.0
    if not (lam_ref > 0.0 and lam_min > _SINGULAR_RTOL * lam_ref):
        ratio = lam_min / lam_ref if lam_ref > 0.0 else math.nan
        raise ValueError(
            f"K_ii is singular (lowest eigenvalue {lam_min:.3g} 1/s², {ratio:.2g} of the "
            f"scale {lam_ref:.3g} 1/s² of its spectrum): the boundary DOFs do not restrain every "
            "rigid-body motion of the interior"
        )


#: At most this many modes are added to complete a group (``group_rtol``).
_MAX_GROUP_EXTENSION = 3


def _fixed_interface_modes(Kii, Mii, solver, n_modes: int, cluster_rtol: float, group_rtol: float | None = None):
    """Lowest ``n_modes`` eigenpairs of K_ii φ = λ M_ii φ, M-orthonormal, λ ascending.

    Always computes at least the lowest pair (also with ``n_modes = 0``), from
    which :func:`_check_restrained` tells a singular K_ii (ValueError), and
    one pair more than asked, to see whether the cut splits a cluster. With
    ``group_rtol``, up to :data:`_MAX_GROUP_EXTENSION` more are kept until the
    next frequency is more than ``group_rtol`` above the last kept one.
    """
    n_i = Kii.shape[0] - (0 if solver.C is None else solver.C.shape[0])
    extra = _MAX_GROUP_EXTENSION if group_rtol is not None and n_modes > 0 else 0
    n_want = min(n_modes + 1 + extra, n_i)
    lam, Q = _lowest_eigenpairs(Kii, Mii, solver, n_want)
    _check_restrained(Kii, Mii, solver, Q[:, 0])
    if extra:
        f = np.sqrt(np.clip(lam, 0.0, None))
        n = n_modes
        while n < n_want - 1 and f[n] <= f[n - 1] * (1.0 + group_rtol):
            n += 1
        if f[n] <= f[n - 1] * (1.0 + group_rtol):
            warnings.warn(f"{n_modes} fixed-interface modes + {extra} do not complete the group at "
                          f"{f[n] / (2 * math.pi):.6g} Hz (group_rtol {group_rtol:g})", stacklevel=3)
        n_modes = n
    if 0 < n_modes < n_want and lam[n_modes] - lam[n_modes - 1] <= cluster_rtol * lam[n_modes]:
        warnings.warn(
            f"n_modes={n_modes} splits a group of equal fixed-interface frequencies "
            f"({math.sqrt(lam[n_modes]) / (2 * math.pi):.6g} Hz): the kept subspace is "
            "arbitrary and an axisymmetric shaft loses its symmetry; change n_modes",
            stacklevel=3,
        )
    return lam[:n_modes], _fix_signs(Q[:, :n_modes])


def craig_bampton(
    K,
    M,
    boundary_dofs: Sequence[int],
    n_modes: int,
    *,
    constraints=None,
    cluster_rtol: float = 1e-6,
    group_rtol: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fixed-interface (Craig-Bampton) reduction of K, M to boundary DOFs + modes.

    With b the boundary and i the interior DOFs (Craig & Bampton 1968, AIAA J.
    6, 1313)::

        Ψ = −K_ii⁻¹ K_ib          static constraint modes (one sparse LU of K_ii)
        K_ii Φ = M_ii Φ Ω²        lowest n_modes fixed-interface modes, Φᵀ M_ii Φ = I

        [u_i]   [Ψ  Φ] [u_b]
        [u_b] = [I  0] [ q ]  = T_cb [u_b; q]

        K_red = T_cbᵀ K T_cb,  M_red = T_cbᵀ M T_cb   (symmetrised)

    K_red has the Guyan-condensed stiffness in its boundary block and diag(Ω²)
    in its modal block (the coupling is zero up to round-off); M_red's modal
    block is I. Since the columns of T_cb span a subspace of the full space,
    every reduced frequency is an upper bound of the corresponding full one
    (Rayleigh-Ritz), and the bound tightens as n_modes grows. With n_modes = 0
    this is Guyan (static) condensation.

    ``constraints`` C (n_c × n, zero on the boundary columns) adds n_c further
    boundary coordinates c = C u that are linear combinations of interior DOFs
    (the RBE3 averages of :class:`Interface`): their static modes are the
    minimum-energy interior fields with C u_i = e_j (u_b = 0), the boundary
    modes keep C u_i = 0, and the fixed-interface modes are those of K_ii on
    C φ = 0 — the same reduction as eliminating six DOFs per constraint set
    (:func:`interface_transformation`), solved with Lagrange multipliers
    (:class:`_Interior`)::

        [K_ii Cᵀ] [Ψ_b Ψ_c]   [−K_ib  0]
        [C    0 ] [Λ_b Λ_c] = [  0    I]

    Parameters
    ----------
    K, M : (n, n) symmetric stiffness and mass, dense or scipy sparse [SI]
    boundary_dofs : distinct DOF indices kept physically; K_ii must be positive
        definite on C u_i = 0 (the boundary and the constraints restrain every
        rigid motion of the interior)
    n_modes : number of fixed-interface modes (0 … n_interior − n_c)
    constraints : optional (n_c, n) sparse or dense, full row rank
    cluster_rtol : warn (``UserWarning``) when mode n_modes + 1 has the same
        frequency as mode n_modes to this relative tolerance in ω²: cutting a
        degenerate group (the two bending planes of an axisymmetric shaft) makes
        the basis arbitrary and non-axisymmetric
    group_rtol : when given, keep up to :data:`_MAX_GROUP_EXTENSION` modes more
        than ``n_modes`` until the next fixed-interface frequency lies more than
        this relative amount above the last kept one: no group of nearly equal
        frequencies is cut (an unstructured mesh splits the two bending planes of
        an axisymmetric shaft by ~1e-4, far above ``cluster_rtol``). The kept
        count is ``fixed_interface_hz.size``.

    Returns
    -------
    K_red, M_red : (n_b + n_c + n_modes,) square dense, ordering [boundary in the
        given order; constraint coordinates in C's row order; modal coordinates]
    fixed_interface_hz : (n_modes,) fixed-interface frequencies [Hz], ascending
    T_cb : (n, n_b + n_c + n_modes) dense; its **rows** are ordered [interior
        DOFs (ascending); boundary DOFs (given order)], i.e. it maps [u_b; c; q]
        to [u_i; u_b] as above. The full vector is ``u[np.r_[i, b]] = T_cb @ x``
        with ``i = np.setdiff1d(np.arange(n), b)``.
    """
    K = _as_csc(K, "K")
    M = _as_csc(M, "M")
    n = K.shape[0]
    if M.shape != K.shape:
        raise ValueError(f"M must have the shape of K {K.shape}, got {M.shape}")
    b = np.asarray(boundary_dofs, dtype=int).ravel()
    if np.unique(b).size != b.size or (b.size and (b.min() < 0 or b.max() >= n)):
        raise ValueError("boundary_dofs must be distinct DOF indices of K")
    C = None if constraints is None else sp.csr_matrix(constraints, dtype=float)
    n_c = 0 if C is None else C.shape[0]
    if C is not None and (C.shape[1] != n or (b.size and abs(C[:, b]).sum() != 0.0)):
        raise ValueError(f"constraints must be (n_c, {n}) and zero on the boundary DOFs")
    if b.size + n_c == 0:
        raise ValueError("boundary_dofs must be distinct DOF indices of K, at least one")
    i = np.setdiff1d(np.arange(n), b)
    n_modes = int(n_modes)
    if not 0 <= n_modes <= i.size - n_c:
        raise ValueError(f"n_modes must be in 0..{i.size - n_c} (interior DOFs), got {n_modes!r}")

    perm = np.concatenate([i, b])
    Kp = K[perm][:, perm].tocsr()
    Mp = M[perm][:, perm].tocsr()
    n_i, n_b = i.size, b.size
    Psi = np.zeros((n_i, n_b + n_c))
    Phi = np.zeros((n_i, 0))
    lam = np.zeros(0)
    if n_i:
        Kii = Kp[:n_i, :n_i].tocsc()
        Mii = Mp[:n_i, :n_i].tocsc()
        solver = _Interior(Kii, None if C is None else C[:, i])
        lam, Phi = _fixed_interface_modes(Kii, Mii, solver, n_modes, cluster_rtol, group_rtol)
        n_modes = lam.size
        if n_b:
            Psi[:, :n_b] = solver.solve(-Kp[:n_i, n_i:].toarray())
        if n_c:
            Psi[:, n_b:] = solver.solve(np.zeros((n_i, n_c)), np.eye(n_c))
        if not np.all(np.isfinite(Psi)):
            raise ValueError("K_ii is singular: the boundary DOFs do not restrain the interior")
    T = np.block([[Psi, Phi], [np.eye(n_b, n_b + n_c), np.zeros((n_b, n_modes))]])
    K_red = _symmetric(T.T @ (Kp @ T))
    M_red = _symmetric(T.T @ (Mp @ T))
    return K_red, M_red, np.sqrt(lam) / (2.0 * math.pi), T


# --------------------------------------------------------------------------- #
# 3. The reduced model and its cache
# --------------------------------------------------------------------------- #
def make_key(*parts: Any) -> str:
    """SHA-256 hex digest of ``parts`` (arrays, sparse matrices, numbers, strings).

    Use it to build cache keys: e.g. ``make_key(mesh.key, E, nu, rho, n_modes)``.
    Arrays hash by dtype, shape and bytes; other objects by ``repr``.
    """
    h = hashlib.sha256()

    def feed(p):
        if sp.issparse(p):
            p = sp.csr_matrix(p)
            p.sort_indices()
            h.update(f"sparse{p.shape}".encode())
            for a in (p.data, p.indices, p.indptr):
                feed(a)
        elif isinstance(p, np.ndarray):
            a = np.ascontiguousarray(p)
            h.update(f"array{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        elif isinstance(p, Mapping):
            h.update(b"map")
            for k in p:
                feed(str(k))
                feed(p[k])
        elif isinstance(p, (list, tuple)):
            h.update(f"seq{len(p)}".encode())
            for q in p:
                feed(q)
        else:
            h.update(repr(p).encode())
        h.update(b"\x00")

    for part in parts:
        feed(part)
    return h.hexdigest()


def _opt_array(a) -> np.ndarray | None:
    if a is None:
        return None
    a = np.array(a, dtype=float).ravel()
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ModalBasis:
    """Craig-Bampton model of one shaft: station masters + fixed-interface modes.

    Attributes
    ----------
    K, M : (n, n) dense reduced stiffness and mass, n = 6·n_rings + n_modes,
        ordering ``[station 0 (u_x, u_y, u_z, θ_x, θ_y, θ_z), station 1, …, q_1 … q_m]``
        (read-only) [SI; modal coordinates mass-normalised]
    ring_names : names of the rings in DOF order
    ring_centres : (n_rings, 3) master points [m]; ring k's DOFs are the motion
        of ``ring_centres[k]``
    n_modes : number of fixed-interface modes m
    fixed_interface_hz : (m,) fixed-interface frequencies [Hz]
    source_key : hash of what the basis was built from (mesh, material, n_modes)
    full_hz, reduced_hz : lowest free-free frequencies of the full FE model and
        of (K, M) [Hz] (rigid zeros included), when computed, else ``None``

    ``ring_z`` (property) is ``ring_centres[:, 2]``.
    """

    K: np.ndarray
    M: np.ndarray
    ring_names: tuple[str, ...]
    ring_centres: np.ndarray
    n_modes: int
    fixed_interface_hz: np.ndarray
    source_key: str
    full_hz: np.ndarray | None = None
    reduced_hz: np.ndarray | None = None
    mode_shares: np.ndarray | None = None  # (n_modes, 3) bending/torsion/axial energy shares (fe/mode_shapes.py)

    def __post_init__(self):
        names = tuple(str(n) for n in self.ring_names)
        centres = np.array(self.ring_centres, dtype=float).reshape(len(names), 3)
        m = int(self.n_modes)
        n = 6 * len(names) + m
        K = np.array(self.K, dtype=float)
        M = np.array(self.M, dtype=float)
        if K.shape != (n, n) or M.shape != (n, n):
            raise ValueError(
                f"K and M must be {n} x {n} (6 x {len(names)} rings + {m} modes), "
                f"got {K.shape} and {M.shape}"
            )
        if len(set(names)) != len(names):
            raise ValueError("ring names must be distinct")
        hz = np.array(self.fixed_interface_hz, dtype=float).ravel()
        if hz.size != m:
            raise ValueError(f"fixed_interface_hz must have n_modes={m} entries, got {hz.size}")
        for a in (K, M, centres, hz):
            a.setflags(write=False)
        for name, value in (
            ("ring_names", names), ("ring_centres", centres), ("n_modes", m), ("K", K),
            ("M", M), ("fixed_interface_hz", hz), ("source_key", str(self.source_key)),
            ("full_hz", _opt_array(self.full_hz)), ("reduced_hz", _opt_array(self.reduced_hz)),
            ("mode_shares", None if self.mode_shares is None
             else np.array(self.mode_shares, dtype=float).reshape(m, 3)),
        ):
            object.__setattr__(self, name, value)

    # -- layout ------------------------------------------------------------ #
    @property
    def n_rings(self) -> int:
        return len(self.ring_names)

    @property
    def n_dofs(self) -> int:
        return 6 * self.n_rings + self.n_modes

    @property
    def ring_z(self) -> np.ndarray:
        """(n_rings,) axial positions of the ring centres [m]."""
        return self.ring_centres[:, 2]

    def ring_dofs(self, name: str) -> np.ndarray:
        """The 6 reduced DOF indices [u_x, u_y, u_z, θ_x, θ_y, θ_z] of ring ``name``."""
        k = self.ring_names.index(name)
        return 6 * k + np.arange(6)

    @property
    def modal_dofs(self) -> np.ndarray:
        """Reduced DOF indices of the modal coordinates."""
        return 6 * self.n_rings + np.arange(self.n_modes)

    def rigid_body_vectors(self, point: Sequence[float] | None = None) -> np.ndarray:
        """(n_dofs, 6) reduced vectors of the six rigid motions, modal coordinates zero.

        Column j is a unit translation along x, y, z (j = 0, 1, 2) or a unit
        rotation about the axis x, y, z through ``point`` (j = 3, 4, 5; default
        the mean ring centre): ring k gets u = θ × (c_k − point), θ.
        """
        p = np.mean(self.ring_centres, axis=0) if point is None else np.asarray(point, float)
        V = np.zeros((self.n_dofs, 6))
        for k, c in enumerate(self.ring_centres):
            r = c - p
            V[6 * k:6 * k + 3, 0:3] = np.eye(3)
            V[6 * k + 3:6 * k + 6, 3:6] = np.eye(3)
            for j in range(3):
                V[6 * k:6 * k + 3, 3 + j] = np.cross(np.eye(3)[j], r)
        return V

    def frequencies(self, n: int | None = None) -> np.ndarray:
        """Lowest ``n`` (default all) free-free frequencies of (K, M) [Hz]; rigid zeros first."""
        n = self.n_dofs if n is None else int(n)
        lam = scipy.linalg.eigh(self.K, self.M, eigvals_only=True, subset_by_index=[0, n - 1])
        return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * math.pi)

    # -- persistence --------------------------------------------------------- #
    def _arrays(self) -> dict[str, np.ndarray]:
        def opt(a):
            return np.zeros(0) if a is None else a

        return {
            "format": np.array(_FORMAT),
            "source_key": np.array(self.source_key),
            "K": self.K,
            "M": self.M,
            "ring_names": np.array(self.ring_names, dtype=str).reshape(-1),
            "ring_centres": self.ring_centres,
            "n_modes": np.array(self.n_modes, dtype=np.int64),
            "fixed_interface_hz": self.fixed_interface_hz,
            "full_hz": opt(self.full_hz),
            "has_full_hz": np.array(self.full_hz is not None),
            "reduced_hz": opt(self.reduced_hz),
            "has_reduced_hz": np.array(self.reduced_hz is not None),
            "mode_shares": opt(self.mode_shares),
            "has_mode_shares": np.array(self.mode_shares is not None),
        }

    @staticmethod
    def _checksum(arrays: Mapping[str, np.ndarray]) -> str:
        return make_key(*[(k, np.asarray(arrays[k])) for k in sorted(arrays) if k != "checksum"])

    def save(self, path: str | os.PathLike) -> Path:
        """Write the basis to ``path`` (npz) atomically; returns the path.

        The arrays go to a temporary file in the same directory, which is
        flushed, synced and then renamed over ``path`` (``os.replace``): a
        reader never sees a half-written file, and a failed write leaves the
        previous file untouched and no temporary file behind.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = self._arrays()
        arrays["checksum"] = np.array(self._checksum(arrays))
        with staged(path) as (tmp,):
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike, expected_key: str | None = None) -> ModalBasis:
        """Read a basis written by :meth:`save`.

        Parameters
        ----------
        path : the npz file
        expected_key : when given, the stored ``source_key`` must equal it

        Raises
        ------
        FileNotFoundError
            nothing at ``path``
        BasisCacheError
            unreadable or corrupt file (zip CRC, checksum, shapes), another
            format version, a key different from ``expected_key``, or something
            other than a file (a directory) at ``path``
        """
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(path)
        if not path.is_file():
            raise BasisCacheError(f"{path}: not a file")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except Exception as exc:  # zipfile.BadZipFile, ValueError, OSError, EOFError, ...
            raise BasisCacheError(f"{path}: unreadable basis file ({exc})") from exc
        try:
            fmt = str(arrays["format"])
            if fmt != _FORMAT:
                raise BasisCacheError(f"{path}: format {fmt!r}, expected {_FORMAT!r}")
            if str(arrays["checksum"]) != cls._checksum(arrays):
                raise BasisCacheError(f"{path}: checksum mismatch (corrupt file)")
            key = str(arrays["source_key"])
            if expected_key is not None and key != expected_key:
                raise BasisCacheError(f"{path}: stale basis (key {key[:12]}…, expected {expected_key[:12]}…)")
            return cls(
                K=arrays["K"],
                M=arrays["M"],
                ring_names=tuple(str(s) for s in arrays["ring_names"]),
                ring_centres=arrays["ring_centres"],
                n_modes=int(arrays["n_modes"]),
                fixed_interface_hz=arrays["fixed_interface_hz"],
                source_key=key,
                full_hz=arrays["full_hz"] if bool(arrays["has_full_hz"]) else None,
                reduced_hz=arrays["reduced_hz"] if bool(arrays["has_reduced_hz"]) else None,
                mode_shares=(arrays["mode_shares"].reshape(-1, 3)
                             if bool(arrays.get("has_mode_shares", False)) else None),
            )
        except BasisCacheError:
            raise
        except Exception as exc:  # missing entries, wrong shapes
            raise BasisCacheError(f"{path}: invalid basis file ({exc})") from exc


#: Alternative names :func:`cache_file` tries when directories are in the way.
_CACHE_ALTERNATIVES = 3


def cache_file(path: str | os.PathLike) -> Path | None:
    """Where to read and write the cache file ``path``: ``path`` itself, unless a
    directory is in the way.

    A directory at a cache file's name (made by hand, by a tool, by an unpacked
    archive) would make every load and every atomic rename fail. An *empty*
    directory is removed (nothing is lost); a non-empty one is left alone —
    it may hold someone's files — and the first of ``<stem>~1<suffix>``,
    ``<stem>~2<suffix>``, … that is not a directory is used instead, so reader
    and writer of the same key still agree on one name. Logged as a warning.
    Concurrent callers are safe: a directory another process has just removed
    is simply gone.

    Returns
    -------
    Path to use, or None when all :data:`_CACHE_ALTERNATIVES` alternatives are
    blocked too (then do not cache).
    """
    path = Path(path)
    for k in range(_CACHE_ALTERNATIVES + 1):
        p = path if k == 0 else path.with_name(f"{path.stem}~{k}{path.suffix}")
        if not p.is_dir():
            return p
        try:
            p.rmdir()
            _log.warning("removed the empty directory %s that stood where a cache file goes", p)
            return p
        except FileNotFoundError:  # removed by a concurrent caller
            return p
        except OSError:  # not empty, or not ours to remove
            _log.warning("a directory is in the way of the cache file %s; not touching it", p)
    _log.warning("cache file %s and its %d alternatives are all directories: not caching",
                 path, _CACHE_ALTERNATIVES)
    return None


def cached_basis(
    path: str | os.PathLike, key: str, build_fn: Callable[[], ModalBasis]
) -> ModalBasis:
    """The basis saved at ``path`` if it is valid for ``key``, else ``build_fn()`` saved there.

    A missing, corrupt, other-format or stale file (stored key ≠ ``key``) is
    rebuilt, never trusted; a directory in the way is handled by
    :func:`cache_file`. The new basis is stored with ``source_key = key``
    (written atomically, see :meth:`ModalBasis.save`) and returned; a file
    that cannot be written (permissions, full disk) is logged and the basis
    returned all the same. Concurrent callers with the same ``key`` each build
    and write the same file; the last rename wins and every reader sees one
    complete file.

    ``key`` must cover everything the basis depends on, e.g.
    ``make_key(mesh.content_hash, E, nu, rho, n_modes)``.
    """
    target = cache_file(path)
    if target is not None:
        try:
            return ModalBasis.load(target, key)
        except FileNotFoundError:
            _log.info("no cached basis at %s: building", target)
        except (BasisCacheError, OSError) as exc:
            _log.warning("rebuilding basis: %s", exc)
    basis = build_fn()
    if not isinstance(basis, ModalBasis):
        raise TypeError(f"build_fn must return a ModalBasis, got {type(basis).__name__}")
    if basis.source_key != key:
        basis = replace(basis, source_key=key)
    if target is not None:
        try:
            basis.save(target)
        except OSError as exc:  # a cache that cannot be written costs time, not the result
            _log.warning("could not write basis cache %s (%s); continuing without it", target, exc)
    return basis


_ARRAYS_FORMAT = "flexgear.arrays/1"


def load_arrays(path: str | os.PathLike, key: str) -> dict[str, np.ndarray] | None:
    """The arrays :func:`save_arrays` stored at ``path`` for ``key``; None when the
    file is missing, of another format or key, damaged (checksum) or unreadable."""
    try:
        path = Path(path)
        if not path.is_file():
            return None
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        if str(data.pop("format")) != _ARRAYS_FORMAT or str(data.pop("key")) != key:
            return None
        if str(data.pop("checksum")) != make_key(key, *sorted(data.items())):
            return None
        return data
    except Exception:  # noqa: BLE001 - any unreadable file is rebuilt
        return None


def save_arrays(path: str | os.PathLike, key: str, arrays: Mapping[str, np.ndarray]) -> None:
    """Store ``arrays`` at ``path`` (npz) for ``key``, with a checksum, atomically
    (flexgear.atomic: temporary file, then rename). A file that cannot be written
    is logged, not raised: a cache costs time, not the result."""
    data = {k: np.asarray(v) for k, v in arrays.items()}
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        with staged(Path(path)) as (tmp,):
            with open(tmp, "wb") as f:
                np.savez(f, format=np.array(_ARRAYS_FORMAT), key=np.array(key),
                         checksum=np.array(make_key(key, *sorted(data.items()))), **data)
    except OSError as exc:
        _log.warning("could not write cache file %s (%s); continuing without it", path, exc)


# --------------------------------------------------------------------------- #
# 4. Interfaces + Craig-Bampton
# --------------------------------------------------------------------------- #
def beam_rings(model, names: Sequence[str] | None = None) -> RingSet:
    """Single-node "rings" at the stations of a :class:`~flexgear.fe.beam.ShaftBeamModel`.

    Parameters
    ----------
    model : the beam model (6 DOF/node); its ``station_nodes`` become the rings
    names : one name per station (default ``"s0"``, ``"s1"``, …, station order)

    Returns
    -------
    RingSet whose key hashes the beam's nodes and matrices; reduce it with
    ``reduce_with_rings(model.K, model.M, rings, n_modes, n_dof_per_node=6)``.
    """
    stations = tuple(model.station_nodes)
    if names is None:
        names = [f"s{k}" for k in range(len(stations))]
    names = [str(n) for n in names]
    if len(names) != len(stations):
        raise ValueError(f"need {len(stations)} names (one per station), got {len(names)}")
    if len(set(stations)) != len(stations):
        raise ValueError("two stations share a beam node")
    xyz = model.node_positions
    return RingSet(
        nodes=xyz,
        rings={n: np.array([s]) for n, s in zip(names, stations)},
        ring_centres={n: xyz[s].copy() for n, s in zip(names, stations)},
        key=make_key("beam", xyz, model.K, model.M, stations),
    )


def _lowest_hz(K, M, n: int, shift: float) -> np.ndarray:
    """Lowest n frequencies [Hz] of a possibly free (singular K) model."""
    N = K.shape[0]
    n = min(n, N)
    if N <= 3000:
        A = K.toarray() if sp.issparse(K) else np.asarray(K)
        B = M.toarray() if sp.issparse(M) else np.asarray(M)
        lam = scipy.linalg.eigh(A, B, eigvals_only=True, subset_by_index=[0, n - 1])
    else:
        K = sp.csc_matrix(K)
        M = sp.csc_matrix(M)
        lu = spla.splu((K - shift * M).tocsc(), **_SPD_LU)
        op = spla.LinearOperator(K.shape, matvec=lu.solve, dtype=float)
        lam = spla.eigsh(K, k=n, M=M, sigma=shift, which="LM", OPinv=op, return_eigenvectors=False)
        lam = np.sort(lam)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * math.pi)


def _fixed_interface_mode_shares(nodes, M, shapes: np.ndarray, axis_xy) -> np.ndarray:
    """(n_modes, 3) bending/torsion/axial kinetic-energy shares of each
    fixed-interface mode, from its full-FE shape (columns of ``shapes``, 3n
    nodal displacements; fe/mode_shapes.py)."""
    from flexgear.fe.mode_shapes import section_energy_shares

    # HRZ lumping (diagonal scaled to the total mass): Tet10 row sums are negative at corners
    diag = np.asarray(M.diagonal()).ravel()[0::3]
    node_mass = diag * (float(M.sum()) / 3.0) / diag.sum()
    out = np.zeros((shapes.shape[1], 3))
    for j in range(shapes.shape[1]):
        out[j] = section_energy_shares(nodes, shapes[:, j].reshape(-1, 3), node_mass, axis_xy)
    return out


def reduce_with_interfaces(
    K,
    M,
    nodes: np.ndarray,
    interfaces: Mapping[str, Interface],
    centres: Mapping[str, Sequence[float]],
    n_modes: int,
    *,
    source_key: str = "",
    n_check: int = 0,
    cluster_rtol: float = 1e-6,
    group_rtol: float | None = None,
    return_shapes: bool = False,
):
    """Ties (:class:`Interface`) + Craig-Bampton with the 6 masters of every
    interface as boundary, for a solid mesh (3 DOF/node).

    RBE2 interfaces are eliminated (:func:`interface_transformation`: their nodes
    follow the masters), RBE3 interfaces enter :func:`craig_bampton` as
    constraints, m_k = A_k u (:func:`rbe3_average`; the same basis as their
    elimination, without its dense coupling).

    Parameters
    ----------
    K, M : full FE stiffness and mass (dense or sparse), node-interleaved DOFs
    nodes : (n, 3) node coordinates [m]
    interfaces : station name -> :class:`Interface`, in the reduced model's order
    centres : station name -> (3,) master point [m]
    n_modes : fixed-interface modes to keep
    source_key : stored as :attr:`ModalBasis.source_key`
    n_check : when > 0, also compute the lowest ``n_check`` free-free
        frequencies of the full model and of the reduced one
        (:attr:`ModalBasis.full_hz`, :attr:`ModalBasis.reduced_hz`)
    cluster_rtol, group_rtol : see :func:`craig_bampton` (with ``group_rtol``
        the basis may keep a few modes more than ``n_modes``: its ``n_modes``)
    return_shapes : also return the basis as nodal displacements

    Returns
    -------
    ModalBasis, or (ModalBasis, shapes) with ``shapes`` (3n, 6·n_interfaces +
    n_modes): column j is the full FE displacement field of reduced coordinate j
    (a unit master motion with the other masters and the modal coordinates at
    zero, or a fixed-interface mode), ``u = shapes @ x_reduced``.
    """
    nodes = np.asarray(nodes, dtype=float)
    names = tuple(interfaces)
    K = sp.csr_matrix(K, dtype=float)
    M = sp.csr_matrix(M, dtype=float)
    n = nodes.shape[0]
    if K.shape != (3 * n,) * 2 or M.shape != K.shape:
        raise ValueError(f"K, M must be {3 * n} square ({n} nodes x 3 DOF), got {K.shape}, {M.shape}")
    names, _, centre_arr = _check_rings(n, {k: interfaces[k].nodes for k in names}, centres)
    rigid = {k: interfaces[k] for k in names if interfaces[k].kind == RBE2}
    averaged = [k for k in names if interfaces[k].kind == RBE3]
    if rigid:
        T, rigid_names, free = interface_transformation(nodes, rigid, centres, 3)
    else:
        T, rigid_names, free = sp.identity(3 * n, format="csr"), (), np.arange(3 * n)
    n_free = free.size
    col_of = np.full(3 * n, -1, dtype=np.int64)
    col_of[free] = np.arange(n_free)
    C = None
    if averaged:
        rows, cols, vals = [], [], []
        for j, name in enumerate(averaged):
            it = interfaces[name]
            A = rbe3_average(nodes[it.nodes] - np.asarray(centres[name], float).reshape(3), it.weights)
            _check_spans_rigid_motion(_rigid_rows(nodes[it.nodes] - np.asarray(centres[name], float).reshape(3))
                                      * np.sqrt(np.repeat(it.weights, 3))[:, None], name, it.nodes.size, 3)
            dofs = col_of[(3 * it.nodes[:, None] + np.arange(3)).ravel()]
            rows.append(np.repeat(6 * j + np.arange(6), dofs.size))
            cols.append(np.tile(dofs, 6))
            vals.append(A.ravel())
        C = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(6 * len(averaged), T.shape[1]))
    Kt = (T.T @ K @ T).tocsr()
    Mt = (T.T @ M @ T).tocsr()
    boundary = n_free + np.arange(6 * len(rigid_names))
    K_red, M_red, fixed_hz, T_cb = craig_bampton(Kt, Mt, boundary, n_modes, constraints=C,
                                                 cluster_rtol=cluster_rtol, group_rtol=group_rtol)
    n_modes = fixed_hz.size
    # reduced coordinates from [rigid masters; averaged masters; modes] to the stations' order
    block = {k: 6 * i for i, k in enumerate(rigid_names)}
    block.update({k: 6 * (len(rigid_names) + i) for i, k in enumerate(averaged)})
    order = np.concatenate([block[k] + np.arange(6) for k in names] + [6 * len(names) + np.arange(n_modes)])
    K_red, M_red, T_cb = K_red[np.ix_(order, order)], M_red[np.ix_(order, order)], T_cb[:, order]

    def nodal(columns):  # T_cb rows are [free DOFs (ascending); rigid masters] = T's columns
        return np.asarray(T @ T_cb[:, columns])

    shares = None
    if n_modes > 0:
        shares = _fixed_interface_mode_shares(nodes, M, nodal(6 * len(names) + np.arange(n_modes)),
                                              centre_arr[0, :2])
    basis = ModalBasis(
        K=K_red, M=M_red, ring_names=names, ring_centres=centre_arr, n_modes=n_modes,
        fixed_interface_hz=fixed_hz, source_key=source_key, mode_shares=shares,
    )
    if n_check > 0:
        basis = _with_check(basis, K, M, n_check)
    if not return_shapes:
        return basis
    return basis, nodal(np.arange(T_cb.shape[1]))


def _with_check(basis: ModalBasis, K, M, n_check: int) -> ModalBasis:
    red = basis.frequencies(min(n_check, basis.n_dofs))
    elastic = red[red > 1e-6 * red[-1]] if red[-1] > 0 else red
    shift = -((2.0 * math.pi * elastic[0]) ** 2) if elastic.size else -1.0
    full = _lowest_hz(K, M, n_check, shift)
    return replace(basis, full_hz=full, reduced_hz=red)


def reduce_with_rings(
    K,
    M,
    mesh_like,
    n_modes: int,
    *,
    n_dof_per_node: int = 3,
    ring_names: Sequence[str] | None = None,
    source_key: str | None = None,
    n_check: int = 0,
    cluster_rtol: float = 1e-6,
) -> ModalBasis:
    """Rigid rings (RBE2) + Craig-Bampton with the 6·n_rings ring masters as boundary.

    Parameters
    ----------
    K, M : full FE stiffness and mass (dense or sparse), node-interleaved DOFs
    mesh_like : object with ``nodes`` (n, 3) [m], ``rings`` (name -> node
        indices), ``ring_centres`` (name -> (3,) [m]) and optionally ``key`` —
        a ``FeMesh`` of :mod:`flexgear.fe.shaft_mesh`, a :class:`RingSet`, or
        :func:`beam_rings` of a beam model
    n_modes : fixed-interface modes to keep
    n_dof_per_node : 3 (solid: RBE2 rings) or 6 (beam). With 6 and every ring
        a single node at its centre, the ring masters *are* that node's 6 DOFs
        (no RBE2, the beam path); otherwise RBE2 ties translations and rotations.
    ring_names : rings to use, in this order (default: all, in ``rings`` order)
    source_key : stored as :attr:`ModalBasis.source_key` (default ``mesh_like.key``)
    n_check : when > 0, also compute the lowest ``n_check`` free-free
        frequencies of the full model and of the reduced one
        (:attr:`ModalBasis.full_hz`, :attr:`ModalBasis.reduced_hz`)
    cluster_rtol : see :func:`craig_bampton`

    Returns
    -------
    ModalBasis

    A rigid body tied to one ring of a solid mesh is a line load on it:
    mesh-dependent and too soft (docs/exudyn-notes.md §4); the modal builder ties
    its stations over their physical interfaces instead
    (:func:`reduce_with_interfaces`, builders/modal.py).
    """
    d = int(n_dof_per_node)
    if d not in (3, 6):
        raise ValueError(f"n_dof_per_node must be 3 or 6, got {n_dof_per_node!r}")
    nodes = np.asarray(mesh_like.nodes, dtype=float)
    names = tuple(mesh_like.rings) if ring_names is None else tuple(ring_names)
    for n in names:
        if n not in mesh_like.rings:
            raise ValueError(f"unknown ring {n!r}; have {sorted(mesh_like.rings)}")
    rings = {n: np.asarray(mesh_like.rings[n], dtype=int).ravel() for n in names}
    centres = {n: np.asarray(mesh_like.ring_centres[n], dtype=float).reshape(3) for n in names}
    key = source_key if source_key is not None else str(getattr(mesh_like, "key", "") or "")
    K = sp.csr_matrix(K, dtype=float)
    M = sp.csr_matrix(M, dtype=float)
    if K.shape != (d * nodes.shape[0],) * 2 or M.shape != K.shape:
        raise ValueError(
            f"K, M must be {d * nodes.shape[0]} square ({nodes.shape[0]} nodes x {d} DOF), "
            f"got {K.shape}, {M.shape}"
        )
    names, _, centre_arr = _check_rings(nodes.shape[0], rings, centres)
    if d == 3:
        return reduce_with_interfaces(K, M, nodes, {n: Interface(rings[n]) for n in names}, centres, n_modes,
                                      source_key=key, n_check=n_check, cluster_rtol=cluster_rtol)

    scale = max(1.0, float(np.ptp(nodes, axis=0).max()) if nodes.size else 1.0)
    direct = all(
        rings[n].size == 1 and np.allclose(nodes[rings[n][0]], centres[n], rtol=0, atol=1e-12 * scale)
        for n in names
    )
    if direct:
        boundary = np.concatenate([6 * rings[n][0] + np.arange(6) for n in names])
        Kt, Mt = K, M
    else:
        T, _ = rbe2_transformation(nodes, rings, centres, d)
        Kt = (T.T @ K @ T).tocsr()
        Mt = (T.T @ M @ T).tocsr()
        n_int = T.shape[1] - 6 * len(names)
        boundary = n_int + np.arange(6 * len(names))
    K_red, M_red, fixed_hz, _ = craig_bampton(Kt, Mt, boundary, n_modes, cluster_rtol=cluster_rtol)
    basis = ModalBasis(
        K=K_red, M=M_red, ring_names=names, ring_centres=centre_arr, n_modes=n_modes,
        fixed_interface_hz=fixed_hz, source_key=key,
    )
    if n_check > 0:
        basis = _with_check(basis, K, M, n_check)
    return basis
