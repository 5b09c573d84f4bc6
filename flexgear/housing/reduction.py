"""Craig-Bampton model of a housing: one 6-DOF master per bearing seat and per mount.

The housing's Tet10 K and M (:func:`~flexgear.fe.assembly.tet10_matrices`), its
interfaces tied over their surfaces (:func:`housing_interfaces`) and the
fixed-interface reduction of the shafts
(:func:`~flexgear.fe.craig_bampton.reduce_with_interfaces`): static constraint
modes of the masters plus the fixed-interface modes below a cutoff frequency
and/or up to a count (:func:`reduce_housing`), cached on disk by the mesh's
content hash (:func:`~flexgear.fe.craig_bampton.cached_basis`). The reduced model
is a :class:`~flexgear.fe.craig_bampton.ModalBasis`: coordinates
``[master 0 (u_x, u_y, u_z, θ_x, θ_y, θ_z), master 1, …, q_1 … q_m]``, seats
first (the mesh's order), then mounts, SI units, modal coordinates
mass-normalised. Its ``mode_shares`` (a shaft's bending/torsion/axial split) are
left empty: they mean nothing for a housing.

How a seat is tied: RBE3
------------------------
A bearing's outer ring sits in the bore. Tying the seat master rigidly to every
node of the bore surface (RBE2) makes the bore a rigid ring bonded to the
housing: it cannot ovalise, which stiffens the wall around it (for the shafts an
RBE2 over whole seats stiffened a bare shaft by 16–20 %, docs/exudyn-notes.md §4).
The
distributing tie (RBE3) makes the master the area-weighted least-squares rigid
motion of the bore nodes, which stay free to deform; a bearing force on the
master reaches the bore as a statically equivalent traction, and the tie adds no
stiffness at all — the reduced model's free-free frequencies converge to those of
the plain FE model. Measured on the test housing (tests/housing/test_reduction.py):
its three bores tied by RBE2 raise the four lowest free-free modes of the full
model by +2.3 / +2.7 / +0.7 / +3.0 %; with RBE3 the full model is unchanged.
The real outer ring lies between the two (a ring of finite stiffness, with
clearance); the housing model leaves that to the bearing element. Mounts are RBE3 too by default (the pad rests on the foundation
through the mount's springs); ``mount_tie="rbe2"`` makes a pad rigid (a pad bolted
to a stiff block). RBE2 and RBE3 are the NASTRAN rigid and interpolation elements
(MSC Nastran Quick Reference Guide, "RBE2", "RBE3").

Reduction
---------
Craig & Bampton, "Coupling of substructures for dynamic analyses", AIAA J. 6(7),
1968, 1313–1319, with the RBE3 averages as constraint coordinates
(:func:`~flexgear.fe.craig_bampton.craig_bampton`): the fixed-interface modes are
those of the housing with every master held at zero. They are computed up to
``max_modes``; with ``cutoff_hz`` the ones at or above it are dropped, except
those within :data:`GROUP_RTOL` of the last one kept (a pair of a symmetric
housing is not split). Every reduced frequency is an upper bound of the full
model's (Rayleigh-Ritz); ``n_check`` free-free frequencies of both are stored in
the basis (``full_hz``, ``reduced_hz``).

How far below the cutoff the reduced model is right. A housing is a free body
tied to the rest at a few small interfaces; its lowest free-free modes (the box
distorting, the interfaces moving against each other) lie below its lowest
fixed-interface mode and are built from the static modes plus many
fixed-interface modes, so the basis converges slowly. Measured on the
housing of tests/housing/test_reduction.py (0.20 × 0.16 × 0.12 m, 6 mm walls,
three bosses, two feet; free-free modes from 1.38 kHz) at h = 15 mm (34k DOF)
and 11 mm (60k DOF), cutoffs 6 / 9 / 12 kHz (13–55 fixed-interface modes): the
reduced free-free frequencies below a quarter of the cutoff are at most
+0.38 % above the full model's, below a third +0.80 %, below half +1.9 %, just
below the cutoff up to +12 %. :data:`BAND_FRACTION` is that quarter:
:func:`cutoff_for_band` gives the cutoff for a band of interest.
"""
from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np

from flexgear.fe.craig_bampton import RBE2, RBE3, Interface, ModalBasis, cached_basis, make_key, reduce_with_interfaces
from flexgear.fe.craig_bampton import _with_check as _with_free_free_check
from flexgear.fe.shaft_mesh import DEFAULT_CACHE_DIR
from flexgear.housing.housing_mesh import MOUNT, SEAT, HousingMesh
from flexgear.model.gearbox import Material

__all__ = [
    "BAND_FRACTION",
    "DEFAULT_CACHE_DIR",
    "DEFAULT_MAX_MODES",
    "GROUP_RTOL",
    "cutoff_for_band",
    "expanded_modes",
    "free_free_check",
    "housing_interfaces",
    "housing_matrices",
    "interface_centres",
    "kept_modes",
    "mode_fields",
    "reduce_housing",
    "reduced_modes",
    "write_modes_vtu",
]

#: Fixed-interface modes computed at most (the cutoff may keep fewer).
DEFAULT_MAX_MODES = 40
#: A mode this close (relative, in Hz) above the last kept one is kept too.
GROUP_RTOL = 2e-3
#: The free-free modes below this fraction of the cutoff are within 0.5 % of the
#: full model's (module docstring: measured ≤ 0.38 %).
BAND_FRACTION = 0.25
_BASIS_KEY = "flexgear.housing-basis/1"


def housing_matrices(mesh: HousingMesh, material: Material):
    """Stiffness K [N/m] and consistent mass M [kg] of the housing's Tet10 mesh
    (sparse CSR, DOF ``3 i + c`` = component c of node i)."""
    from flexgear.fe.assembly import tet10_matrices

    return tet10_matrices(mesh.fe, material.youngs_modulus, material.poisson_ratio, material.density)


def _check_tie(kind: str, what: str) -> str:
    if kind not in (RBE2, RBE3):
        raise ValueError(f"{what} must be {RBE2!r} or {RBE3!r}, got {kind!r}")
    return kind


def housing_interfaces(mesh: HousingMesh, seat_tie: str = RBE3, mount_tie: str = RBE3) -> dict[str, Interface]:
    """name -> :class:`~flexgear.fe.craig_bampton.Interface` of every seat, then every mount.

    Each is tied over the boundary faces of its node set
    (:meth:`~flexgear.housing.housing_mesh.HousingMesh.interface_nodes`): RBE3
    over the nodes with a positive area weight, RBE2 over all of the faces' nodes.
    """
    ties = {SEAT: _check_tie(seat_tie, "seat_tie"), MOUNT: _check_tie(mount_tie, "mount_tie")}
    out = {}
    for kind in (SEAT, MOUNT):
        for name in mesh.names(kind):
            if name in out:
                raise ValueError(f"{name!r} is both a seat and a mount")
            faces = mesh.interface_nodes(name, kind)
            if ties[kind] == RBE3:
                nodes, weights = faces.weighted
                out[name] = Interface(nodes, RBE3, weights)
            else:
                out[name] = Interface(faces.nodes, RBE2)
    if not out:
        raise ValueError("the housing mesh has no seats and no mounts: nothing to reduce to")
    return out


def interface_centres(mesh: HousingMesh, interfaces: Mapping[str, Interface]) -> dict[str, np.ndarray]:
    """name -> the master point of each interface (the set's reference point) [m]."""
    return {name: np.asarray(mesh.centre(name), dtype=float) for name in interfaces}


def cutoff_for_band(band_hz: float) -> float:
    """The fixed-interface cutoff [Hz] that keeps the reduced free-free modes below
    ``band_hz`` within 0.5 % of the full model's: ``band_hz /`` :data:`BAND_FRACTION`."""
    if not (math.isfinite(float(band_hz)) and band_hz > 0.0):
        raise ValueError(f"band_hz must be a frequency > 0 [Hz], got {band_hz!r}")
    return float(band_hz) / BAND_FRACTION


def kept_modes(fixed_interface_hz: np.ndarray, cutoff_hz: float | None) -> int:
    """How many of the (ascending) fixed-interface modes the cutoff keeps: those
    below ``cutoff_hz`` and any within :data:`GROUP_RTOL` above the last of them."""
    f = np.asarray(fixed_interface_hz, dtype=float)
    if cutoff_hz is None:
        return f.size
    n = int(np.searchsorted(f, cutoff_hz, side="left"))
    while 0 < n < f.size and f[n] <= f[n - 1] * (1.0 + GROUP_RTOL):
        n += 1
    return n


def _truncated(basis: ModalBasis, n_keep: int) -> ModalBasis:
    """The basis with its first ``n_keep`` fixed-interface modes only (a subspace)."""
    keep = np.concatenate([np.arange(6 * basis.n_rings), basis.modal_dofs[:n_keep]])
    return replace(basis, K=basis.K[np.ix_(keep, keep)], M=basis.M[np.ix_(keep, keep)], n_modes=n_keep,
                   fixed_interface_hz=basis.fixed_interface_hz[:n_keep], mode_shares=None, full_hz=None,
                   reduced_hz=None)


def free_free_check(basis: ModalBasis, K, M, n_check: int) -> ModalBasis:
    """The basis with the lowest ``n_check`` free-free frequencies of the full model
    (K, M) and of the reduced one stored (``full_hz``, ``reduced_hz``, rigid zeros
    first); one sparse factorisation of the full model."""
    return _with_free_free_check(basis, K, M, int(n_check))


def _check_counts(cutoff_hz, max_modes, n_check) -> tuple[float | None, int, int]:
    if cutoff_hz is not None and not (math.isfinite(float(cutoff_hz)) and float(cutoff_hz) > 0.0):
        raise ValueError(f"cutoff_hz must be a frequency > 0 [Hz] or None, got {cutoff_hz!r}")
    for name, v in (("max_modes", max_modes), ("n_check", n_check)):
        if int(v) != v or v < 0:
            raise ValueError(f"{name} must be a whole number >= 0, got {v!r}")
    return (None if cutoff_hz is None else float(cutoff_hz)), int(max_modes), int(n_check)


def reduce_housing(
    mesh: HousingMesh,
    material: Material,
    *,
    cutoff_hz: float | None = None,
    max_modes: int = DEFAULT_MAX_MODES,
    n_check: int = 0,
    seat_tie: str = RBE3,
    mount_tie: str = RBE3,
    cache_dir: str | os.PathLike | None = None,
    return_shapes: bool = False,
    matrices=None,
):
    """Craig-Bampton model of the housing (module docstring).

    Parameters
    ----------
    mesh : the housing mesh with its seats and mounts
    material : E, ν, ρ
    cutoff_hz : keep the fixed-interface modes below this [Hz] (see
        :func:`kept_modes`); None: keep ``max_modes``
    max_modes : fixed-interface modes computed (the cap); a cutoff above all of
        them warns (raise ``max_modes``)
    n_check : free-free frequencies of the full FE model and of the reduced one
        to compute and store (``full_hz``, ``reduced_hz``); costs a second
        factorisation of the full model
    seat_tie, mount_tie : ``"rbe3"`` (default) or ``"rbe2"``
    cache_dir : directory of the basis cache (``housing_basis_<key>.npz``,
        keyed by the mesh's content hash, the material, the ties and the mode
        settings); None = no cache. :data:`DEFAULT_CACHE_DIR` is the checkout's
        ``meshes/cache``. Not used with ``return_shapes`` (the shapes are not cached).
    return_shapes : also return the nodal shapes (3n, n_reduced): column j is the
        displacement field of reduced coordinate j, ``u = shapes @ x``
    matrices : optional (K, M) already assembled for this mesh and material

    Returns
    -------
    ModalBasis, or (ModalBasis, shapes)
    """
    cutoff_hz, max_modes, n_check = _check_counts(cutoff_hz, max_modes, n_check)
    interfaces = housing_interfaces(mesh, seat_tie, mount_tie)
    centres = interface_centres(mesh, interfaces)
    mat = (material.youngs_modulus, material.poisson_ratio, material.density)
    key = make_key(_BASIS_KEY, mesh.content_hash, *mat, seat_tie, mount_tie, cutoff_hz, max_modes, n_check,
                   GROUP_RTOL)
    shapes: list[np.ndarray] = []

    def build() -> ModalBasis:
        K, M = matrices if matrices is not None else housing_matrices(mesh, material)
        out = reduce_with_interfaces(K, M, mesh.nodes, interfaces, centres, max_modes, source_key=key,
                                     group_rtol=GROUP_RTOL, return_shapes=return_shapes)
        basis, full_shapes = out if return_shapes else (out, None)
        n_keep = kept_modes(basis.fixed_interface_hz, cutoff_hz)
        if cutoff_hz is not None and n_keep == basis.n_modes and basis.n_modes > 0:
            warnings.warn(f"housing: all {basis.n_modes} fixed-interface modes computed lie below the cutoff "
                          f"{cutoff_hz:g} Hz (highest {basis.fixed_interface_hz[-1]:.1f} Hz): raise max_modes",
                          stacklevel=3)
        basis = _truncated(basis, n_keep)
        if full_shapes is not None:
            shapes.append(full_shapes[:, :basis.n_dofs])
        if n_check > 0:
            basis = free_free_check(basis, K, M, n_check)
        return basis

    if return_shapes or cache_dir is None:
        basis = build()
    else:
        basis = cached_basis(Path(cache_dir) / f"housing_basis_{key[:24]}.npz", key, build)
    return (basis, shapes[0]) if return_shapes else basis


# --------------------------------------------------------------------------- #
# Mode shapes on the mesh, VTU
# --------------------------------------------------------------------------- #
def reduced_modes(basis: ModalBasis, shapes: np.ndarray, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The reduced model's lowest ``n`` free-free modes expanded to the mesh.

    Returns (hz (n,), displacements (n, n_nodes, 3)), each mode scaled to a
    largest nodal displacement magnitude of 1 (rigid-body modes included: the
    first six frequencies are ~0).
    """
    return expanded_modes(basis.K, basis.M, shapes, n)


def expanded_modes(K: np.ndarray, M: np.ndarray, shapes: np.ndarray,
                   n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The lowest ``n`` modes of the reduced K φ = ω² M φ expanded to the mesh,
    u = shapes @ φ (as :func:`reduced_modes`; K may include the mounts' springs).

    Returns (hz (n,), displacements (n, n_nodes, 3)), each mode scaled to a
    largest nodal displacement magnitude of 1.
    """
    import scipy.linalg

    K, M = np.asarray(K, dtype=float), np.asarray(M, dtype=float)
    if K.shape != M.shape or K.shape[0] != np.shape(shapes)[1]:
        raise ValueError(f"K {K.shape}, M {M.shape} and shapes {np.shape(shapes)} do not match")
    n = K.shape[0] if n is None else min(int(n), K.shape[0])
    lam, vec = scipy.linalg.eigh(K, M, subset_by_index=[0, n - 1])
    u = (shapes @ vec).T.reshape(n, -1, 3)
    peak = np.linalg.norm(u, axis=2).max(axis=1)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * math.pi), u / np.where(peak > 0, peak, 1.0)[:, None, None]


def mode_fields(hz: np.ndarray, displacements: np.ndarray, prefix: str = "mode") -> dict[str, np.ndarray]:
    """``<prefix>_<k>_<hz>Hz`` -> (n_nodes, 3) arrays (k from 1, zero-padded), for VTU point data."""
    width = len(str(len(hz)))
    return {f"{prefix}_{k + 1:0{width}d}_{f:.1f}Hz": np.asarray(u, dtype=float)
            for k, (f, u) in enumerate(zip(hz, displacements))}


def write_modes_vtu(path: str | os.PathLike, mesh: HousingMesh, fields: Mapping[str, np.ndarray]) -> Path:
    """Write the mesh (meshio ``tetra10``, VTK node order) with point-data vectors, atomically.

    In ParaView, *Warp By Vector* with a mode's array shows its shape (the
    shafts' VTU files, :mod:`flexgear.analysis.shape_export`, are read the same way).
    """
    import meshio

    from flexgear.fe.shaft_mesh import TET10_TO_VTK
    from flexgear.atomic import staged

    path = Path(path)
    n = mesh.n_nodes
    data = {}
    for name, u in fields.items():
        u = np.asarray(u, dtype=float)
        if u.shape != (n, 3):
            raise ValueError(f"point data {name!r} must be ({n}, 3), got {u.shape}")
        data[name] = u
    out = meshio.Mesh(np.asarray(mesh.nodes), [("tetra10", np.asarray(mesh.elements)[:, list(TET10_TO_VTK)])],
                      point_data=data)
    path.parent.mkdir(parents=True, exist_ok=True)
    with staged(path) as (tmp,):
        meshio.write(tmp, out, file_format="vtu")
    return path

