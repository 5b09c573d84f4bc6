"""A housing mesh from a file: any format meshio reads, with named or located interfaces.

:func:`read_housing` turns a volume mesh of quadratic tetrahedra — Gmsh ``.msh``,
Abaqus ``.inp`` (C3D10), Nastran ``.bdf`` (CTETRA with 10 grids), VTK ``.vtu``, … —
into a :class:`~flexgear.housing.housing_mesh.HousingMesh` with one node set per
bearing seat and per mount.

Elements
--------
Only ``tetra10`` cells are used (flexgear's solid element is the Tet10,
:mod:`flexgear.fe.assembly`). Each element's mid-side nodes are matched to its
edges geometrically (the nearest edge midpoint), so any Tet10 node convention
(meshio's = VTK's = Abaqus's = Nastran's, gmsh's) is read correctly; left-handed
elements are turned right-handed. A mesh of linear ``tetra`` cells is refused
(linear tetrahedra are far too stiff in bending, docs/exudyn-notes.md §4) unless
``promote_linear=True``: then every edge gets a mid-side node at its midpoint
(straight-sided Tet10 — exact on flat faces, a polygon on a bore). Other volume
cells (hexahedra, wedges, pyramids) are refused. Points that no tetrahedron uses
are dropped. ``scale`` converts the file's length unit to metres (1e-3 for mm).

Interfaces
----------
Each seat or mount is given as

* a name (``str``): a node set of the file — meshio's ``point_sets`` (Abaqus
  ``*NSET``), ``cell_sets`` (Abaqus ``*ELSET``, Gmsh physical groups, e.g. the
  bore's surface triangles: the nodes of those cells), a Gmsh 2.2 physical
  name, or a point-data array of that name (non-zero = in the set; VTU);
* a :class:`Cylinder` (a bore by its axis, radius and length), a :class:`Box`
  (a pad by its footprint) or a :class:`Ball` (a patch by a point and a radius):
  the boundary faces whose three corners lie on the cylinder / in the box / in
  the ball, and all their nodes.

The master point is the selector's centre, ``centres[name]`` when given, else
the area-weighted centroid of the set's boundary faces: exact for a flat pad, on
a bore's axis only to the facets' asymmetry (0.8 % of the radius measured on a
coarse mesh) — give a seat's centre (the bearing's) when it is known.
"""
from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexgear.fe.shaft_mesh import TET10_EDGES, FeMesh
from flexgear.fe.shaft_mesh import _check_tet10_ordering
from flexgear.housing.housing_mesh import MOUNT, SEAT, SURFACE, HousingMesh

__all__ = ["Ball", "Box", "Cylinder", "WHOLE_BOUNDARY", "read_housing", "tet10_from_cells"]

#: ``read_housing(surface=WHOLE_BOUNDARY)``: the radiating surface is every boundary
#: node that is not a seat's or a mount's (a closed housing's inner faces included).
WHOLE_BOUNDARY = "<the whole boundary but the interfaces>"

_VOLUME_CELLS = ("tetra", "tetra10", "hexahedron", "hexahedron20", "hexahedron27", "wedge", "wedge15",
                 "wedge18", "pyramid", "pyramid13", "pyramid14", "tetra4", "tetra14", "tetra20")


@dataclass(frozen=True)
class Cylinder:
    """A bore: the surface at ``radius`` [m] from the axis through ``centre`` along
    ``axis``, over ``length`` [m] centred on ``centre``. ``tol`` [m]: how far a
    face corner may lie off it (None: 1e-4 radius + 1e-6 of the mesh's size)."""

    centre: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius: float
    length: float
    tol: float | None = None


@dataclass(frozen=True)
class Ball:
    """A patch: the boundary within ``radius`` [m] of ``centre`` [m] — every part of
    it (around a pad, the inside of a wall thinner than the radius too)."""

    centre: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class Box:
    """A patch: the boundary inside the axis-aligned box ``lower`` … ``upper`` [m]
    (a pad: its footprint, a little above and below its plane). The master
    point is the box's centre."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    @property
    def centre(self) -> tuple[float, float, float]:
        return tuple(0.5 * (a + b) for a, b in zip(self.lower, self.upper))


# --------------------------------------------------------------------------- #
# Elements
# --------------------------------------------------------------------------- #
def _edge_midpoints(X: np.ndarray) -> np.ndarray:
    """(e, 6, 3) midpoints of the corner edges in :data:`TET10_EDGES` order."""
    return np.stack([0.5 * (X[:, a] + X[:, b]) for a, b in TET10_EDGES], axis=1)


def _to_gmsh_order(nodes: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Tet10 cells of any mid-side convention in gmsh order, right-handed."""
    X = nodes[cells]
    d = np.linalg.norm(X[:, 4:, None, :] - _edge_midpoints(X[:, :4])[:, None, :, :], axis=3)  # (e, node, edge)
    slot = np.argmin(d, axis=2)  # the edge each mid-side node sits on
    if np.any(np.sort(slot, axis=1) != np.arange(6)):
        bad = int(np.nonzero(np.any(np.sort(slot, axis=1) != np.arange(6), axis=1))[0][0])
        raise ValueError(f"element {bad}: its mid-side nodes do not sit one on each edge (not a Tet10)")
    ordered = np.empty_like(cells)
    ordered[:, :4] = cells[:, :4]
    rows = np.arange(cells.shape[0])[:, None]
    ordered[rows, 4 + slot] = cells[:, 4:]
    X = nodes[ordered[:, :4]]
    vol = np.einsum("ij,ij->i", np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), X[:, 3] - X[:, 0])
    flip = vol < 0.0
    if np.any(flip):  # swap corners 1 and 2: edges (0,1)<->(0,2) and (1,3)<->(2,3) swap, (1,2) stays
        swap = [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]
        ordered[flip] = ordered[flip][:, swap]
    return ordered


def _promote(cells: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Linear tetrahedra -> straight-sided Tet10: one new node at each edge's midpoint."""
    pairs = np.sort(cells[:, np.asarray(TET10_EDGES)].reshape(-1, 2), axis=1)
    edges, which = np.unique(pairs, axis=0, return_inverse=True)
    mids = 0.5 * (nodes[edges[:, 0]] + nodes[edges[:, 1]])
    tet10 = np.hstack([cells, nodes.shape[0] + which.reshape(-1, 6)])
    return tet10, np.vstack([nodes, mids])


def tet10_from_cells(mesh, scale: float = 1.0, promote_linear: bool = False, source: str = "mesh"):
    """(nodes [m], gmsh-ordered Tet10 elements, old point index -> new or −1) of a meshio.Mesh.

    Promoted linear meshes: a set of the file names corners only; :func:`_with_midsides`
    adds the new mid-side nodes of the edges between them."""
    kinds = {block.type for block in mesh.cells if block.type in _VOLUME_CELLS}
    other = kinds - {"tetra", "tetra10"}
    if other:
        raise ValueError(f"{source}: volume cells {sorted(other)} are not supported; flexgear meshes housings with "
                         "quadratic tetrahedra (tetra10) only")
    if "tetra10" not in kinds and "tetra" not in kinds:
        raise ValueError(f"{source}: no tetrahedra (tetra10) in the file; found cells "
                         f"{sorted({b.type for b in mesh.cells})}")
    if "tetra" in kinds and not promote_linear:
        raise ValueError(f"{source}: the mesh has linear tetrahedra (tetra, 4 nodes), which are far too stiff in "
                         "bending; export quadratic ones (tetra10: gmsh Mesh.ElementOrder = 2, Abaqus C3D10, Nastran "
                         "CTETRA with 10 grids), or pass promote_linear=True for straight-sided Tet10 from them")
    if "tetra" in kinds and "tetra10" in kinds:
        raise ValueError(f"{source}: the mesh mixes linear and quadratic tetrahedra")
    points = np.asarray(mesh.points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise ValueError(f"{source}: points must be finite 3D coordinates")
    s = float(scale)
    if not (math.isfinite(s) and s > 0.0):
        raise ValueError(f"scale must be a finite factor > 0 (file unit -> m), got {scale!r}")
    points = points * s
    kind = "tetra10" if "tetra10" in kinds else "tetra"
    cells = np.vstack([np.asarray(b.data, dtype=np.int64) for b in mesh.cells if b.type == kind])
    used = np.unique(cells)
    new = np.full(points.shape[0], -1, dtype=np.int64)
    new[used] = np.arange(used.size)
    nodes, cells = points[used], new[cells]
    if kind == "tetra":
        cells, nodes = _promote(cells, nodes)
    elements = _to_gmsh_order(nodes, cells)
    _check_tet10_ordering(nodes, elements)
    return np.ascontiguousarray(nodes), np.ascontiguousarray(elements), new


# --------------------------------------------------------------------------- #
# Node sets
# --------------------------------------------------------------------------- #
def _named_points(mesh, name: str, source: str) -> np.ndarray:
    """Point indices (of the file) of the set ``name``."""
    if name in mesh.point_sets:
        return np.asarray(mesh.point_sets[name], dtype=np.int64).ravel()
    if name in mesh.cell_sets:
        parts = [np.asarray(block.data)[np.asarray(idx, dtype=np.int64)].ravel()
                 for block, idx in zip(mesh.cells, mesh.cell_sets[name]) if idx is not None and len(idx)]
        return np.unique(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.int64)
    physical = mesh.cell_data.get("gmsh:physical")
    if name in mesh.field_data and physical is not None:
        tag, dim = (int(v) for v in np.asarray(mesh.field_data[name]).ravel()[:2])
        parts = [np.asarray(block.data)[np.asarray(p) == tag].ravel() for block, p in zip(mesh.cells, physical)
                 if block.dim == dim]
        return np.unique(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.int64)
    if name in mesh.point_data:
        values = np.asarray(mesh.point_data[name])
        if values.ndim == 1:
            return np.flatnonzero(values != 0)
    have = sorted(set(mesh.point_sets) | set(mesh.cell_sets) | set(mesh.field_data) | set(mesh.point_data))
    raise ValueError(f"{source}: no node set {name!r}; the file has {have}")


def _with_midsides(elements: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``idx`` and the mid-side node of every element edge whose corners are both in it."""
    member = np.zeros(int(elements.max()) + 1, dtype=bool)
    member[idx] = True
    pairs = np.asarray(TET10_EDGES)
    both = member[elements[:, pairs[:, 0]]] & member[elements[:, pairs[:, 1]]]
    return np.union1d(idx, elements[:, 4:][both])


def _selected(fe: FeMesh, spec, size: float) -> np.ndarray:
    """Nodes of the boundary faces whose corners the selector contains."""
    faces, boundary = fe.faces
    faces = faces[boundary]
    corners = fe.nodes[faces[:, :3]]  # (f, 3, 3)
    c = np.asarray(spec.centre, dtype=float)
    if isinstance(spec, Cylinder):
        axis = np.asarray(spec.axis, dtype=float)
        axis = axis / np.linalg.norm(axis)
        tol = spec.tol if spec.tol is not None else 1e-4 * spec.radius + 1e-6 * size
        rel = corners - c
        along = rel @ axis
        radial = np.linalg.norm(rel - along[..., None] * axis, axis=2)
        inside = np.all((np.abs(radial - spec.radius) <= tol) & (np.abs(along) <= 0.5 * spec.length + tol), axis=1)
    elif isinstance(spec, Box):
        inside = np.all((corners >= np.asarray(spec.lower, float)) & (corners <= np.asarray(spec.upper, float)),
                        axis=(1, 2))
    else:
        inside = np.all(np.linalg.norm(corners - c, axis=2) <= spec.radius, axis=1)
    return np.unique(faces[inside])


def _check_spec(spec, label: str):
    if isinstance(spec, str):
        return spec
    if isinstance(spec, Cylinder):
        for what in ("radius", "length"):
            v = float(getattr(spec, what))
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{label}: Cylinder.{what} must be > 0 [m], got {v!r}")
        if not np.linalg.norm(np.asarray(spec.axis, dtype=float)) > 0.0:
            raise ValueError(f"{label}: Cylinder.axis must be a non-zero vector")
        return spec
    if isinstance(spec, Box):
        lo, hi = np.asarray(spec.lower, float), np.asarray(spec.upper, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo) & np.isfinite(hi) & (hi > lo)):
            raise ValueError(f"{label}: Box needs finite lower < upper corners [m], got {spec!r}")
        return spec
    if isinstance(spec, Ball):
        if not (math.isfinite(float(spec.radius)) and spec.radius > 0.0):
            raise ValueError(f"{label}: Ball.radius must be > 0 [m], got {spec.radius!r}")
        return spec
    raise TypeError(f"{label}: a node set is a name (str), a Cylinder, a Box or a Ball, got {type(spec).__name__}")


def read_housing(path: str | os.PathLike, seats: Mapping[str, object], mounts: Mapping[str, object] | None = None,
                 *, scale: float = 1.0, centres: Mapping[str, object] | None = None, promote_linear: bool = False,
                 file_format: str | None = None, surface: object = None) -> HousingMesh:
    """Read a housing mesh and its seats' and mounts' node sets (module docstring).

    Parameters
    ----------
    path : any mesh file meshio reads
    seats, mounts : interface name -> a set name of the file, a :class:`Cylinder`,
        :class:`Box` or :class:`Ball` (coordinates in m, after ``scale``)
    scale : file length unit -> m
    centres : interface name -> master point [m] (default: see module docstring)
    promote_linear : accept linear tetrahedra as straight-sided Tet10
    file_format : meshio format name when the suffix does not tell
    surface : the radiating outer surface (node set ``surface:outer``, for the ERP and
        surface-velocity outputs): a set name or selector like the interfaces',
        :data:`WHOLE_BOUNDARY`, or None (no surface)

    Returns
    -------
    HousingMesh with the seats (given order), then the mounts; its key hashes the
    file's bytes and these arguments
    """
    import meshio

    path = Path(path)
    source = str(path)
    raw = meshio.read(path, file_format=file_format)
    nodes, elements, new = tet10_from_cells(raw, scale, promote_linear, source)
    fe = FeMesh(nodes=nodes, elements=elements, rings={}, ring_centres={}, key="")
    size = float(np.ptp(nodes, axis=0).max())
    centres = dict(centres or {})
    sets, points = {}, {}
    wanted = [(SEAT, n, s) for n, s in seats.items()] + [(MOUNT, n, s) for n, s in (mounts or {}).items()]
    if surface is not None and surface != WHOLE_BOUNDARY:
        wanted.append((SURFACE, "outer", surface))
    seen = set()
    for kind, name, spec in wanted:
        label = f"{kind} {name!r}"
        if name in seen:
            raise ValueError(f"{label}: the name is given twice")
        seen.add(name)
        spec = _check_spec(spec, label)
        if isinstance(spec, str):
            idx = new[_named_points(raw, spec, source)]
            if np.any(idx < 0):
                raise ValueError(f"{source}: node set {spec!r} ({label}) has nodes that no tetrahedron uses")
            if promote_linear:
                idx = _with_midsides(elements, idx)
        else:
            idx = _selected(fe, spec, size)
        if idx.size == 0:
            raise ValueError(f"{source}: {label} selects no boundary nodes")
        sets[(kind, name)] = idx
        if kind == SURFACE:
            continue
        if name in centres:
            points[(kind, name)] = np.asarray(centres[name], dtype=float).reshape(3)
        elif not isinstance(spec, str):
            points[(kind, name)] = np.asarray(spec.centre, dtype=float).reshape(3)
    if surface == WHOLE_BOUNDARY:
        faces, boundary = fe.faces
        taken = np.concatenate([v for v in sets.values()]) if sets else np.zeros(0, dtype=int)
        sets[(SURFACE, "outer")] = np.setdiff1d(np.unique(faces[boundary]), taken)
        wanted.append((SURFACE, "outer", surface))
    digest = hashlib.sha256(path.read_bytes())
    digest.update(repr((sorted((k, n, repr(s)) for k, n, s in wanted), float(scale), bool(promote_linear),
                        sorted((k, tuple(np.asarray(v, float).ravel())) for k, v in centres.items()))).encode())
    provisional = HousingMesh.from_sets(nodes, elements, sets, {k: points.get(k, np.zeros(3)) for k in sets},
                                        digest.hexdigest())
    for (kind, name) in sets:  # default master point: the faces' area centroid
        if kind == SURFACE:
            points[(kind, name)] = np.zeros(3)  # a surface has no master
        elif (kind, name) not in points:
            faces = provisional.interface_nodes(name, kind)
            points[(kind, name)] = faces.weights @ nodes[faces.nodes] / faces.weights.sum()
    return HousingMesh.from_sets(nodes, elements, sets, points, digest.hexdigest())
