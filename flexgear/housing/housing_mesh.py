"""A housing's Tet10 mesh with its named node sets: bearing seats, mounts, surfaces.

The one type both ways of getting a housing mesh produce — the parametric box
(:mod:`flexgear.housing.mesh`, gmsh) and an imported file
(:mod:`flexgear.housing.imported`, meshio) — and that the reduction
(:mod:`flexgear.housing.reduction`) consumes.

It wraps the project's :class:`~flexgear.fe.shaft_mesh.FeMesh` (nodes, gmsh-ordered
Tet10 elements, content hash, cache file format) and keeps its node sets in the
FeMesh's named node lists: set ``name`` of kind ``seat`` / ``mount`` /
``surface`` is ``fe.rings["seat:name"]`` with its reference point (the
interface's master point) in ``fe.ring_centres``. So the content hash covers the
sets and their points, and the shafts' cache files hold housing meshes unchanged.
The node lists of a housing are sorted node indices, not circles.

What a master is tied to (:meth:`HousingMesh.interface_nodes`): the boundary
faces of the mesh whose six nodes all belong to the set, with each node's share of
the face area as its weight (:class:`~flexgear.fe.shaft_mesh.InterfaceNodes`, the
consistent nodal loads of a unit traction on Tri6 faces).
"""
from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexgear.fe.shaft_mesh import FeMesh, InterfaceNodes
from flexgear.fe.shaft_mesh import _collect as _area_weights
from flexgear.fe.shaft_mesh import _load as _load_fe_mesh
from flexgear.fe.shaft_mesh import _save as _save_fe_mesh

__all__ = ["KINDS", "MOUNT", "SEAT", "SURFACE", "HousingMesh"]

SEAT, MOUNT, SURFACE = "seat", "mount", "surface"
KINDS = (SEAT, MOUNT, SURFACE)


def _label(kind: str, name: str) -> str:
    return f"{kind}:{name}"


@dataclass(frozen=True, eq=False)
class HousingMesh:
    """Tet10 mesh of a housing with named node sets (module docstring).

    Attributes
    ----------
    fe : the mesh; ``fe.rings`` / ``fe.ring_centres`` hold the node sets as
        ``"<kind>:<name>"`` -> sorted node indices / (3,) reference point [m]
    """

    fe: FeMesh

    @classmethod
    def from_sets(cls, nodes: np.ndarray, elements: np.ndarray,
                  sets: Mapping[tuple[str, str], np.ndarray], centres: Mapping[tuple[str, str], np.ndarray],
                  key: str, mesh_size: float = float("nan")) -> HousingMesh:
        """Build from arrays and ``(kind, name)`` -> node indices / reference point."""
        rings, points = {}, {}
        for (kind, name), idx in sets.items():
            if kind not in KINDS:
                raise ValueError(f"node set kind must be one of {KINDS}, got {kind!r}")
            if not isinstance(name, str) or not name or ":" in name:
                raise ValueError(f"node set names must be non-empty strings without ':', got {name!r}")
            idx = np.unique(np.asarray(idx, dtype=np.int64))
            if idx.size == 0:
                raise ValueError(f"{kind} {name!r} has no nodes")
            if idx[0] < 0 or idx[-1] >= len(nodes):
                raise ValueError(f"{kind} {name!r} has node indices outside the mesh")
            idx.setflags(write=False)
            c = np.array(centres[(kind, name)], dtype=float).reshape(3)
            c.setflags(write=False)
            rings[_label(kind, name)] = idx
            points[_label(kind, name)] = c
        nodes = np.ascontiguousarray(nodes, dtype=float)
        elements = np.ascontiguousarray(elements, dtype=np.int64)
        nodes.setflags(write=False)
        elements.setflags(write=False)
        return cls(FeMesh(nodes=nodes, elements=elements, rings=rings, ring_centres=points, key=key,
                          mesh_size=float(mesh_size)))

    # -- the mesh ---------------------------------------------------------- #
    @property
    def nodes(self) -> np.ndarray:
        return self.fe.nodes

    @property
    def elements(self) -> np.ndarray:
        return self.fe.elements

    @property
    def n_nodes(self) -> int:
        return self.fe.n_nodes

    @property
    def n_dofs(self) -> int:
        return self.fe.n_dofs

    @property
    def content_hash(self) -> str:
        """sha256 of nodes, elements, node sets, their points and the mesh size."""
        return self.fe.content_hash

    # -- node sets --------------------------------------------------------- #
    def names(self, kind: str) -> tuple[str, ...]:
        """The names of the node sets of ``kind``, in their stored order."""
        prefix = f"{kind}:"
        return tuple(k[len(prefix):] for k in self.fe.rings if k.startswith(prefix))

    @property
    def seats(self) -> tuple[str, ...]:
        return self.names(SEAT)

    @property
    def mounts(self) -> tuple[str, ...]:
        return self.names(MOUNT)

    def _key(self, name: str, kind: str | None) -> str:
        kinds = (kind,) if kind else (SEAT, MOUNT, SURFACE)
        for k in kinds:
            if _label(k, name) in self.fe.rings:
                return _label(k, name)
        raise KeyError(f"no node set {name!r}; seats {self.seats}, mounts {self.mounts}, "
                       f"surfaces {self.names(SURFACE)}")

    def node_set(self, name: str, kind: str | None = None) -> np.ndarray:
        """Sorted node indices of the set ``name`` (of ``kind``, else the first kind that has it)."""
        return self.fe.rings[self._key(name, kind)]

    def centre(self, name: str, kind: str | None = None) -> np.ndarray:
        """The set's reference point [m] (a seat's or mount's master point)."""
        return self.fe.ring_centres[self._key(name, kind)]

    @functools.cached_property
    def _boundary_faces(self) -> np.ndarray:
        faces, boundary = self.fe.faces
        return faces[boundary]

    def interface_nodes(self, name: str, kind: str | None = None) -> InterfaceNodes:
        """The boundary faces whose six nodes all lie in the set, with area weights."""
        member = np.zeros(self.n_nodes, dtype=bool)
        member[self.node_set(name, kind)] = True
        faces = self._boundary_faces
        return _area_weights(self.fe, faces[np.all(member[faces], axis=1)], f"node set {name!r}")

    # -- cache ------------------------------------------------------------- #
    def save(self, path: str | Path) -> None:
        """Write atomically in the project's mesh cache format (with the content hash)."""
        _save_fe_mesh(self.fe, Path(path))

    @classmethod
    def load(cls, path: str | Path, key: str) -> HousingMesh:
        """Read a file written by :meth:`save`; raise if its key differs or its
        arrays no longer hash to the stored content hash."""
        with np.load(path, allow_pickle=False) as d:
            names = [str(n) for n in d["ring_names"]]
        return cls(_load_fe_mesh(Path(path), key, {n: 0.0 for n in names}))
