"""The gearbox housing that bearings sit on (the case's optional ``[housing]``), SI.

Without a ``[housing]`` every bearing acts against ground (a rigid housing fixed in
space). With one, the bearings it lists (all by default) act against the housing
instead, and the housing sits on its mounts, spring-dampers to ground
(builders/parts/housing_support.py builds it). Kinds:

* ``"rigid"``: one rigid body (mass, principal inertias about its centre of mass
  along x, y, z) on elastic mounts — an elastically mounted housing whose own
  deformation is left out.
* ``"box"``: a parametric finite-element box with generated bosses and feet
  (flexgear/model/housing_box.py, flexgear/housing/).
* ``"mesh_file"``: a finite-element housing from a mesh file (any Tet10 mesh meshio
  reads, flexgear/housing/imported.py) with a named node set per bearing seat and
  per mount.

Both finite-element kinds are Craig-Bampton reduced and cached
(flexgear/housing/from_case.py).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from flexgear.housing.geometry import BoxHousing

HOUSING_KINDS = ("rigid", "box", "mesh_file")
#: the kinds that are a finite-element housing
FE_KINDS = ("box", "mesh_file")
#: the support name of the bearings on the housing (``Bearing.support``)
SUPPORT_NAME = "housing"


@dataclass(frozen=True)
class HousingMount:
    """One mount: a spring-damper from the housing at ``position`` [m] to ground.

    stiffness [N/m], damping [N·s/m]: along x, y, z; rotational_stiffness
    [N·m/rad], rotational_damping [N·m·s/rad]: about x, y, z (0: a point mount)."""

    name: str
    position: tuple[float, float, float]
    stiffness: tuple[float, float, float]
    damping: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotational_stiffness: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotational_damping: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Housing:
    """kind (:data:`HOUSING_KINDS`); mass [kg], inertia [kg·m²] (principal, about
    ``centre`` [m], the centre of mass, axes along x, y, z; kind "rigid", else None);
    mounts; bearings: the names of the bearings on the housing.

    Kind "mesh_file": ``mesh_file`` (:class:`MeshFileHousing`); ``centre`` is a
    reference point only (the mounts' mean position by default); ``band``,
    ``damping_beta`` as for the box.

    Kind "box": ``centre`` is the box's centre; ``box`` its geometry and material;
    ``mesh_size`` the element size [m] (None: 1.5 × the wall thickness);
    ``band`` the frequency band of interest [Hz] (the reduction keeps the
    fixed-interface modes below ``cutoff_for_band(band)``); ``damping_beta`` the
    stiffness-proportional damping β [s] (None: the support's default)."""

    kind: str
    mass: float | None
    inertia: tuple[float, float, float] | None
    centre: tuple[float, float, float]
    mounts: tuple[HousingMount, ...]
    bearings: tuple[str, ...]
    box: "BoxHousing | None" = None
    mesh_size: float | None = None
    band: float | None = None
    damping_beta: float | None = None
    mesh_file: "MeshFileHousing | None" = None
    max_modes: int | None = None  # FE kinds: fixed-interface modes computed at most (None: the reduction's default)


@dataclass(frozen=True)
class MeshFileHousing:
    """Kind "mesh_file": where the mesh is and how to read it.

    path : the mesh file (absolute); scale : its length unit in m (1e-3 for mm);
    material : the housing's :class:`~flexgear.model.gearbox.Material`;
    seats : (bearing, node-set name) per bearing on the housing; mounts : (mount,
    node-set name) per mount; surface : the node set of the radiating outer surface,
    or None for the whole boundary but the seats and mounts (a closed housing's
    inner faces then count as radiating too: name the outer set when the file has it)."""

    path: str
    scale: float
    material: object
    seats: tuple[tuple[str, str], ...]
    mounts: tuple[tuple[str, str], ...]
    surface: str | None = None


def on_housing(case, housing: Housing):
    """``case`` with ``housing`` and the bearings it lists on the support
    :data:`SUPPORT_NAME` (the others unchanged)."""
    gb = case.gearbox
    listed = set(housing.bearings)
    bearings = tuple(replace(b, support=SUPPORT_NAME) if b.name in listed else b for b in gb.bearings)
    return replace(case, gearbox=replace(gb, bearings=bearings), housing=housing)


def skew(a) -> np.ndarray:
    """The cross-product matrix: skew(a) @ b = a × b."""
    x, y, z = a
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rigid_point_map(point, centre) -> np.ndarray:
    """6 × 6 S: a rigid body's motion [u; θ] at ``point`` from its translation u_c and
    small rotation θ about ``centre`` (all global axes, [m], [rad]).

    u_p = u_c + θ × (p − c) = u_c − skew(p − c) θ, θ_p = θ, so
    S = [[I, −skew(p − c)], [0, I]] — the small-rotation limit of the rigid-body
    displacement field (A. A. Shabana, *Dynamics of Multibody Systems*, 3rd ed.,
    2005, ch. 2, the displacement of a point of a rigid body, r_p = R + A ū_p, with
    A ≈ I + skew(θ) for small θ).
    """
    s = np.eye(6)
    s[:3, 3:] = -skew(np.asarray(point, float) - np.asarray(centre, float))
    return s


def mount_matrices(mount: HousingMount) -> tuple[np.ndarray, np.ndarray]:
    """(6 × 6 stiffness, 6 × 6 damping) of ``mount`` at its point: diagonal,
    [k_x, k_y, k_z, k_θx, k_θy, k_θz] and likewise for the damping."""
    k = np.diag(np.concatenate([mount.stiffness, mount.rotational_stiffness]))
    c = np.diag(np.concatenate([mount.damping, mount.rotational_damping]))
    return k, c


_MOTIONS = ("translation along x", "translation along y", "translation along z",
            "rotation about x", "rotation about y", "rotation about z")


def free_directions(housing: Housing, rel: float = 1e-9) -> list[str]:
    """The rigid-body motions of ``housing`` that its mounts do not hold: the null
    space of K = Σ_m S_mᵀ k_m S_m (about the centre; S_m :func:`rigid_point_map`),
    each named by its largest coordinate (lengths scaled by the mounts' spread so
    rotations and translations compare). Empty when K is positive definite."""
    c = np.asarray(housing.centre, float)
    arm = max([np.linalg.norm(np.asarray(m.position) - c) for m in housing.mounts] + [1e-3])
    scale = np.diag([1.0, 1.0, 1.0, arm, arm, arm])  # θ in units of the arm: K's blocks comparable
    K = np.zeros((6, 6))
    for m in housing.mounts:
        s = rigid_point_map(m.position, c) @ np.linalg.inv(scale)
        K += s.T @ mount_matrices(m)[0] @ s
    w, v = np.linalg.eigh(K)
    top = max(w.max(), 0.0)
    free = [_MOTIONS[int(np.argmax(np.abs(v[:, i])))] for i in range(6) if w[i] <= rel * top]
    return list(dict.fromkeys(free))
