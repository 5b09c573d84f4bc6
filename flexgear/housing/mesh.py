"""Tet10 mesh of a parametric box housing (gmsh OpenCASCADE), with its node sets.

Geometry (:func:`_box_geometry`): the outer box minus the cavity box, fused with
one cylinder per boss (its wall's outer face ``protrusion`` outward to ``depth``
inward) and one block per foot (reaching half a wall thickness into its wall, so
that no two faces of the union coincide), then cut by one cylinder per bore,
longer than its boss at both ends. The result must be one volume.

Mesh (:func:`occ_tet10`): gmsh's Delaunay tetrahedra of element size ``h``
(``Mesh.MeshSizeMax``; no curvature or point sizes, so the size is uniform),
raised to second order with mid-side nodes on the geometry, curved elements
that this inverts straightened, node and element ordering checked — exactly as
for the shafts (:mod:`flexgear.fe.shaft_mesh`: its element definition check,
ordering check and ``_untangle`` are reused).

Node sets (:func:`_node_sets`), found from the geometry's surfaces after meshing:

* ``seat:<boss>`` — the bore surface: every cylindrical surface whose sample
  points lie at the bore radius from the boss's axis, within the bore's length;
* ``mount:<foot>`` — the pad: the plane surface at the pad's height whose
  bounding box lies in the pad's footprint;
* ``surface:outer`` — every boundary surface except the bores and those inside
  the cavity (the walls' inner faces, inward parts of bosses): what radiates
  into the surroundings.

Each set holds every node of its surfaces (corners and mid-side nodes, including
their boundary curves). The masters' points are the seat centres and pad centres
of :class:`~flexgear.housing.geometry.BoxHousing`; the outer surface's is the box
centre.

Cost before meshing (:func:`estimate_housing_mesh`) and caching by a key of the
inputs (:func:`housing_mesh_key`, :func:`mesh_housing`) follow the shafts.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import math
import uuid
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from flexgear.fe.craig_bampton import cache_file
from flexgear.fe.shaft_mesh import _GMSH_TET10, MESHABLE_LENGTH, MeshEstimate
from flexgear.fe.shaft_mesh import _check_gmsh_tet10_definition, _check_tet10_ordering, _untangle
from flexgear.housing.geometry import AXIS_OF_WALL, IN_PLANE, BoxHousing, HousingGeometryError
from flexgear.housing.housing_mesh import MOUNT, SEAT, SURFACE, HousingMesh

__all__ = [
    "DEFAULT_SIZE_PER_WALL",
    "HOUSING_MESH_FORMAT",
    "default_mesh_size",
    "estimate_housing_mesh",
    "housing_mesh_key",
    "mesh_housing",
    "occ_tet10",
    "write_housing_msh",
]

_log = logging.getLogger(__name__)

#: Part of every mesh key; bumped when the geometry or the node sets change.
HOUSING_MESH_FORMAT = "flexgear.housing-mesh/1"

#: Default element size = wall thickness × this (see :func:`default_mesh_size`).
DEFAULT_SIZE_PER_WALL = 1.5

_GMSH_OPTIONS = {
    "General.Terminal": 0,
    "General.Verbosity": 0,
    "Mesh.MeshSizeMin": 0.0,
    "Mesh.MeshSizeFromPoints": 0,
    "Mesh.MeshSizeFromCurvature": 0,
    "Mesh.MeshSizeExtendFromBoundary": 1,
    "Mesh.SecondOrderLinear": 0,  # mid-side nodes on the geometry
    "Mesh.HighOrderOptimize": 0,
    "Mesh.RandomSeed": 1,
    "Mesh.ElementOrder": 1,
}


# --------------------------------------------------------------------------- #
# 1. gmsh: a session, a Tet10 mesh of whatever OCC geometry a callback builds
# --------------------------------------------------------------------------- #
@contextlib.contextmanager
def _gmsh_model(label: str):
    """gmsh with a fresh current model; the caller's session, current model and
    options are left as they were (gmsh is initialised and finalised here if the
    caller had not initialised it)."""
    import gmsh  # heavy, optional: only to build a mesh

    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        saved, previous = {}, None
    else:
        saved = {name: gmsh.option.getNumber(name) for name in [*_GMSH_OPTIONS, "Mesh.MeshSizeMax"]}
        previous = gmsh.model.getCurrent()
    gmsh.model.add(f"flexgear-{label}-{uuid.uuid4().hex}")
    try:
        for name, value in _GMSH_OPTIONS.items():
            gmsh.option.setNumber(name, value)
        yield gmsh
    finally:
        if own:
            gmsh.finalize()
        else:
            with contextlib.suppress(Exception):  # cleanup must not mask the real error
                gmsh.model.remove()
            for name, value in saved.items():
                gmsh.option.setNumber(name, value)
            if previous:
                gmsh.model.setCurrent(previous)


def _read_tet10(gmsh) -> tuple[np.ndarray, np.ndarray, Callable[[np.ndarray], np.ndarray]]:
    """Nodes used by the Tet10 elements (compact, 0-based), the elements, and the
    map of gmsh node tags to those indices (−1: not used)."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    tags = np.asarray(tags, dtype=np.int64)
    coords = np.asarray(coords, dtype=float).reshape(-1, 3)
    etags, enodes = gmsh.model.mesh.getElementsByType(_GMSH_TET10)
    if len(etags) == 0:
        raise RuntimeError("gmsh produced no Tet10 elements")
    enodes = np.asarray(enodes, dtype=np.int64).reshape(-1, 10)
    used = np.unique(enodes)
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[used] = np.arange(used.size)
    row = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    row[tags] = np.arange(tags.size)
    return np.ascontiguousarray(coords[row[used]]), index[enodes], lambda t: index[np.asarray(t, dtype=np.int64)]


def occ_tet10(build: Callable, mesh_size: float, label: str = "solid", collect: Callable | None = None):
    """Tet10 mesh of the OpenCASCADE geometry that ``build(gmsh)`` creates.

    Parameters
    ----------
    build : called with the gmsh module in a fresh model; adds the OCC solid(s)
        and synchronises
    mesh_size : element size h [m] (uniform)
    label : for the model's name and messages
    collect : optional ``collect(gmsh, index)``, called after meshing with the
        map ``index`` of gmsh node tags to the returned node indices; its
        result is returned as the third value (node sets from gmsh entities)

    Returns
    -------
    (nodes (n, 3) [m], elements (m, 10) gmsh Tet10 order, collected or None)
    """
    with _gmsh_model(label) as gmsh:
        build(gmsh)
        gmsh.option.setNumber("Mesh.MeshSizeMax", float(mesh_size))
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        _check_gmsh_tet10_definition(gmsh)
        _untangle(gmsh, SimpleNamespace(name=label), float(mesh_size))  # only its name is used, in messages
        nodes, elements, index = _read_tet10(gmsh)
        extra = collect(gmsh, index) if collect is not None else None
    _check_tet10_ordering(nodes, elements)
    return nodes, elements, extra


# --------------------------------------------------------------------------- #
# 2. The housing's geometry and node sets
# --------------------------------------------------------------------------- #
def _box_geometry(gmsh, h: BoxHousing) -> int:
    """Build the housing solid (module docstring); returns its volume tag."""
    occ = gmsh.model.occ
    t = h.wall_thickness
    lo, hi = h.outer_bounds
    shell, _ = occ.cut([(3, occ.addBox(*lo, *(hi - lo)))], [(3, occ.addBox(*(lo + t), *(hi - lo - 2 * t)))])
    parts = []
    for b in h.bosses:
        if b.depth > t or b.protrusion > 0.0:
            start = h.on_wall(b.wall, b.centre, b.protrusion)
            parts.append((3, occ.addCylinder(*start, *(-b.length * h.outward(b.wall)), 0.5 * b.outer_diameter)))
    for f in h.feet:
        k = AXIS_OF_WALL[f.wall]
        corner = h.on_wall(f.wall, f.centre, -0.5 * t)
        pad = h.on_wall(f.wall, f.centre, f.height)
        lo_f, hi_f = np.minimum(corner, pad), np.maximum(corner, pad)
        for j, axis in enumerate(IN_PLANE[k]):
            lo_f[axis] -= 0.5 * f.size[j]
            hi_f[axis] += 0.5 * f.size[j]
        parts.append((3, occ.addBox(*lo_f, *(hi_f - lo_f))))
    solid = shell
    if parts:
        solid, _ = occ.fuse(shell, parts)
    # the bores only now: gmsh 4.14 fuses overlapping bosses into nothing when other
    # solids (the bore cylinders) already exist in the model (4.15 does not)
    bores = []
    for b in h.bosses:
        n = h.outward(b.wall)
        extra = 0.5 * b.length + t
        start = h.on_wall(b.wall, b.centre, b.protrusion + extra)
        bores.append((3, occ.addCylinder(*start, *(-(b.length + 2 * extra) * n), 0.5 * b.bore_diameter)))
    if bores:
        solid, _ = occ.cut(solid, bores)
    occ.synchronize()
    vols = [tag for dim, tag in solid if dim == 3]
    if len(vols) != 1:
        raise RuntimeError(f"housing {h.name!r}: the geometry came out as {len(vols)} volumes, not one")
    return vols[0]


def _tolerance(h: BoxHousing) -> float:
    """Geometric tolerance [m]: OCC pads bounding boxes by 1e-7 m."""
    return 1e-6 * max(h.size) + 2e-7


def _samples(gmsh, tag: int, n: int = 5) -> np.ndarray:
    lo, hi = gmsh.model.getParametrizationBounds(2, tag)
    u, v = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
    return np.asarray(gmsh.model.getValue(2, tag, np.column_stack([u.ravel(), v.ravel()]).ravel())).reshape(-1, 3)


def _is_bore(gmsh, tag: int, h: BoxHousing, b, tol: float) -> bool:
    k = AXIS_OF_WALL[b.wall]
    axis_point = h.on_wall(b.wall, b.centre, 0.0)
    p = _samples(gmsh, tag)
    a, c = IN_PLANE[k]
    r = np.hypot(p[:, a] - axis_point[a], p[:, c] - axis_point[c])
    along = (p - axis_point) @ h.outward(b.wall)
    return bool(np.all(np.abs(r - 0.5 * b.bore_diameter) < tol)
                and np.all((along > -b.depth - tol) & (along < b.protrusion + tol)))


def _is_pad(gmsh, tag: int, h: BoxHousing, f, tol: float) -> bool:
    k = AXIS_OF_WALL[f.wall]
    box = np.asarray(gmsh.model.getBoundingBox(2, tag), dtype=float)
    lo, hi = box[:3], box[3:]
    pad = h.pad_centre(f)
    if not (abs(lo[k] - pad[k]) < tol and abs(hi[k] - pad[k]) < tol):
        return False
    return all(lo[axis] > pad[axis] - 0.5 * f.size[j] - tol and hi[axis] < pad[axis] + 0.5 * f.size[j] + tol
               for j, axis in enumerate(IN_PLANE[k]))


def _in_cavity(gmsh, tag: int, h: BoxHousing, tol: float) -> bool:
    box = np.asarray(gmsh.model.getBoundingBox(2, tag), dtype=float)
    lo, hi = h.inner_bounds
    return bool(np.all(box[:3] > lo - tol) and np.all(box[3:] < hi + tol))


def _surface_tags(gmsh, h: BoxHousing, volume: int) -> dict[tuple[str, str], list[int]]:
    """(kind, name) -> the gmsh surfaces of every seat, mount and the outer surface."""
    tol = _tolerance(h)
    surfaces = [tag for _, tag in gmsh.model.getBoundary([(3, volume)], oriented=False)]
    out, claimed = {}, set()
    for b in h.bosses:
        tags = [t for t in surfaces if gmsh.model.getType(2, t) != "Plane" and _is_bore(gmsh, t, h, b, tol)]
        if not tags:
            raise RuntimeError(f"housing {h.name!r}: no bore surface found for boss {b.name!r}")
        out[(SEAT, b.name)] = tags
        claimed.update(tags)
    for f in h.feet:
        tags = [t for t in surfaces if gmsh.model.getType(2, t) == "Plane" and _is_pad(gmsh, t, h, f, tol)]
        if not tags:
            raise RuntimeError(f"housing {h.name!r}: no pad face found for foot {f.name!r}")
        out[(MOUNT, f.name)] = tags
    out[(SURFACE, "outer")] = [t for t in surfaces if t not in claimed and not _in_cavity(gmsh, t, h, tol)]
    return out


def _node_sets(gmsh, index, tags: dict[tuple[str, str], list[int]]) -> dict[tuple[str, str], np.ndarray]:
    """(kind, name) -> indices of every node (corner and mid-side) on the surfaces."""
    out = {}
    for key, surfaces in tags.items():
        parts = [np.asarray(gmsh.model.mesh.getNodes(2, t, includeBoundary=True)[0], dtype=np.int64)
                 for t in surfaces]
        idx = index(np.unique(np.concatenate(parts)))
        if np.any(idx < 0):
            raise RuntimeError(f"a node of {key[0]} {key[1]!r} belongs to no Tet10 element")
        out[key] = idx
    return out


# --------------------------------------------------------------------------- #
# 3. Size, cost, key
# --------------------------------------------------------------------------- #
def default_mesh_size(h: BoxHousing) -> float:
    """Default element size [m]: :data:`DEFAULT_SIZE_PER_WALL` × the wall thickness.

    A housing converges more slowly than a plain plate (the walls' joints and the
    bosses' edges are re-entrant corners). Measured on the test housing of
    tests/housing (6 mm walls), lowest free-free mode at h = 3 / 2 / 1.5 / 1 wall
    thicknesses (25k / 50k / 87k / 190k DOF): 1395.4 / 1361.4 / 1347.8 / 1337.4 Hz,
    the next nine alike (+4.3 / +1.8 / +0.8 % above h = 1 wall); a fit
    f(h) = f₀ + C h^p through the four gives p = 1.7 and f₀ = 1326.6 Hz, i.e.
    +1.6 % at the default, +0.8 % at one wall thickness, +5.2 % at three. Choose the size for the band of interest and
    the DOF the reduction can afford (benchmarks/housing_reduction.py).
    """
    return DEFAULT_SIZE_PER_WALL * h.wall_thickness


def _resolve_size(h: BoxHousing, mesh_size: float | None) -> float:
    size = default_mesh_size(h) if mesh_size is None else mesh_size
    try:
        size = float(size)
    except (TypeError, ValueError):
        raise HousingGeometryError("mesh_size", f"must be a length [m], got {mesh_size!r}") from None
    lo, hi = MESHABLE_LENGTH
    if not (math.isfinite(size) and lo <= size <= hi):
        raise HousingGeometryError("mesh_size", f"{size!r} m is outside the lengths gmsh meshes reliably, "
                                   f"{lo:g} … {hi:g} m")
    return size


def _measures(h: BoxHousing) -> tuple[float, float, float]:
    """(volume [m³], surface area [m²], length of the geometry's edges [m]) of the
    housing, approximately (overlaps of bosses with walls counted once)."""
    t = h.wall_thickness
    L = np.asarray(h.size)
    inner = L - 2 * t
    vol = float(np.prod(L) - np.prod(inner))
    area = 2.0 * float(L[0] * L[1] + L[1] * L[2] + L[0] * L[2] + inner[0] * inner[1] + inner[1] * inner[2]
                       + inner[0] * inner[2])
    edges = 4.0 * float(L.sum() + inner.sum())
    for b in h.bosses:
        R, r = 0.5 * b.outer_diameter, 0.5 * b.bore_diameter
        inside = b.depth - t
        vol += math.pi * (R * R - r * r) * (inside + b.protrusion) - math.pi * r * r * t
        area += 2 * math.pi * r * b.length + 2 * math.pi * R * (inside + b.protrusion) - 2 * math.pi * r * r
        ends = (inside > 0) + (b.protrusion > 0)
        area += ends * math.pi * (R * R - r * r)
        edges += 2 * math.pi * (2 * r + (1 + ends) * R)
    for f in h.feet:
        a, c = f.size
        vol += a * c * f.height
        area += 2 * (a + c) * f.height
        edges += 2 * 2 * (a + c) + 4 * f.height
    return vol, area, edges


# Nodes of a gmsh Tet10 housing mesh per h³ of volume, per h² of surface and per h
# of edge length, fitted (least squares of estimate / actual = 1, the volume term
# held at 1: thin walls make it nearly collinear with the surface term) on 30
# meshes — a plain box, the benchmark's box with four bosses and four feet, a small
# box with a protruding boss, a side-wall boss and a foot; walls 3, 6 and 12 mm;
# h = 0.75 … 3 wall thicknesses; 2.5k … 125k nodes: estimate / actual = 0.93 … 1.05
# (tests/housing/test_mesh.py checks two of them).
_NODES_PER_VOLUME = 1.0
_NODES_PER_AREA = 6.3
_NODES_PER_LENGTH = 7.0
# Peak memory of meshing, assembling and reducing, per DOF, interpreter included:
# 0.61 GiB at 31.7k DOF (39 modes), 3.97 GiB at 196.5k DOF (49 modes), i.e. 20.6 and
# 21.2 kB/DOF (benchmarks/housing_reduction.py).
_BYTES_PER_DOF = 21.0e3


def estimate_housing_mesh(h: BoxHousing, mesh_size: float | None = None) -> MeshEstimate:
    """Node, DOF and memory estimate of :func:`mesh_housing`'s mesh, without gmsh.

    ``n_nodes ≈ a V/h³ + b S/h² + c C/h`` with the housing's volume V, surface
    S and edge length C (:func:`_measures`) and the constants above; memory
    ≈ 21 kB per DOF (meshing, assembling and reducing). Raises
    :class:`~flexgear.housing.geometry.HousingGeometryError` (field
    ``mesh_size``) for a size gmsh cannot mesh.
    """
    size = _resolve_size(h, mesh_size)
    vol, area, edges = _measures(h)
    n = _NODES_PER_VOLUME * vol / size**3 + _NODES_PER_AREA * area / size**2 + _NODES_PER_LENGTH * edges / size
    return MeshEstimate(mesh_size=size, n_nodes=n, n_dofs=3.0 * n, memory_bytes=_BYTES_PER_DOF * 3.0 * n)


def housing_mesh_key(h: BoxHousing, mesh_size: float | None = None) -> str:
    """sha256 hex digest of what :func:`mesh_housing` builds from: the geometry
    (exact float reprs; not the material, name, or mount springs) and the size."""
    size = _resolve_size(h, mesh_size)
    r = lambda v: repr(float(v))  # noqa: E731
    desc = {
        "format": HOUSING_MESH_FORMAT,
        "size": [r(v) for v in h.size], "centre": [r(v) for v in h.centre], "wall": r(h.wall_thickness),
        "bosses": [[b.name, b.wall, [r(v) for v in b.centre], r(b.bore_diameter), r(b.outer_diameter), r(b.depth),
                    r(b.protrusion)] for b in h.bosses],
        "feet": [[f.name, f.wall, [r(v) for v in f.centre], [r(v) for v in f.size], r(f.height)] for f in h.feet],
        "mesh_size": r(size),
    }
    return hashlib.sha256(json.dumps(desc, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


# --------------------------------------------------------------------------- #
# 4. Entry point
# --------------------------------------------------------------------------- #
def mesh_housing(h: BoxHousing, mesh_size: float | None = None, cache_dir: str | Path | None = None,
                 max_dofs: float | None = None) -> HousingMesh:
    """Tet10 mesh of the housing with its seat, mount and outer-surface node sets.

    Parameters
    ----------
    h : the housing
    mesh_size : element size [m]; None = :func:`default_mesh_size`
    cache_dir : if given, the mesh is kept there as ``housing-tet10-<key>.npz``
        and reused while its key matches and its arrays hash to the stored
        content hash (else rebuilt); None = no cache
    max_dofs : refuse (HousingGeometryError, field ``mesh_size``) before gmsh
        runs when :func:`estimate_housing_mesh` exceeds it

    Returns
    -------
    HousingMesh, sets in the order: seats (bosses' order), mounts (feet's order),
    ``surface:outer``
    """
    size = _resolve_size(h, mesh_size)
    if max_dofs is not None:
        est = estimate_housing_mesh(h, size)
        if not est.n_dofs <= max_dofs:
            raise HousingGeometryError("mesh_size", f"element size {size:.4g} m gives about {est.n_dofs:,.0f} "
                                       f"DOF, above the limit of {max_dofs:,.0f}: choose a coarser mesh_size")
    key = housing_mesh_key(h, size)
    path = cache_file(Path(cache_dir) / f"housing-tet10-{key}.npz") if cache_dir is not None else None
    if path is not None and path.is_file():
        try:
            return HousingMesh.load(path, key)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is rebuilt
            _log.warning("housing mesh cache %s unusable (%s: %s); rebuilding", path, type(exc).__name__, exc)
    nodes, elements, sets = _mesh(h, size)
    centres = {(SEAT, b.name): h.seat_centre(b) for b in h.bosses}
    centres.update({(MOUNT, f.name): h.pad_centre(f) for f in h.feet})
    centres[(SURFACE, "outer")] = np.asarray(h.centre)
    mesh = HousingMesh.from_sets(nodes, elements, sets, centres, key, size)
    if path is not None:
        try:
            mesh.save(path)
        except OSError as exc:  # a cache that cannot be written costs time, not the result
            _log.warning("could not write housing mesh cache %s (%s)", path, exc)
    return mesh


def _mesh(h: BoxHousing, size: float, msh_path: Path | None = None):
    """Mesh the housing; return (nodes, elements, node sets); with ``msh_path``,
    also write the mesh there with physical groups (see :func:`write_housing_msh`)."""
    volume = []

    def build(gmsh):
        volume.append(_box_geometry(gmsh, h))

    def collect(gmsh, index):
        tags = _surface_tags(gmsh, h, volume[0])
        if msh_path is not None:
            for (kind, name), surfaces in tags.items():
                gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, surfaces), name)
            gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, volume), h.name)
            msh_path.parent.mkdir(parents=True, exist_ok=True)
            gmsh.write(str(msh_path))
        return _node_sets(gmsh, index, tags)

    return occ_tet10(build, size, h.name, collect)


def write_housing_msh(h: BoxHousing, path: str | Path, mesh_size: float | None = None) -> Path:
    """Write the housing's Tet10 mesh as a Gmsh ``.msh`` file (format 4.1) with
    physical groups: one surface group per seat and per mount, named after it,
    ``outer`` (the outer surface), and the volume, named ``h.name`` — a file
    :func:`~flexgear.housing.imported.read_housing` reads with the seats and mounts
    given by name, and a starting point for a mesh edited in a mesher. The same
    mesh as :func:`mesh_housing` (same geometry, size and gmsh options)."""
    path = Path(path)
    if path.suffix != ".msh":
        raise ValueError(f"{path}: a Gmsh mesh file ends in .msh")
    _mesh(h, _resolve_size(h, mesh_size), path)
    return path
