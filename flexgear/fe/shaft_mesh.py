"""Quadratic tetrahedral (Tet10) meshes of stepped, hollow shafts, with node rings.

The first step of the Craig-Bampton shaft model (docs/exudyn-notes.md §4): gmsh's
OpenCASCADE kernel builds one cylinder (a tube when the section is bored) per axial
interval between consecutive *break points* — both shaft ends, every section change,
every station and every extra plane (the edges of the seats the modal model ties its
stations to) — and ``fragment`` glues them into one conforming volume. Every break
point is therefore a plane of the mesh, and the outer circle of each station's plane
is a geometric curve whose mesh nodes are the station's *node ring*.

What a station is tied to is chosen from the mesh's faces (section 7,
:func:`seat_nodes`, :func:`end_face_nodes`, :func:`section_nodes`): a seat's outer
surface between two planes, an end face, a cross-section — with each node's share
of the area, the weights of a distributing (RBE3) tie. A ring alone is a line on a
solid: a rigid body tied to it is too soft, and softer as the mesh is refined
(docs/exudyn-notes.md §4; builders/modal.py).

Elements are second-order tetrahedra (``gmsh.model.mesh.setOrder(2)``; linear tets
are far too stiff in bending). Mid-side nodes on curved boundaries are placed on the
geometry (gmsh's default, ``Mesh.SecondOrderLinear = 0``), so the cylinder is
represented closely (volume −6.5e-5 at h = d/4) and the ring's mid-side nodes lie
on the circle too. The few elements that curving inverts (all corners on a bore)
are straightened (:func:`_untangle`).

Read top to bottom: :class:`FeMesh` → :func:`mesh_key` → :func:`estimate_mesh` /
:func:`scale_problem` (what a mesh would cost, whether gmsh can make it; no gmsh) →
:func:`mesh_shaft` (cache, then :func:`_run_gmsh`) → the interface node sets
(:class:`InterfaceNodes`).

Tet10 node ordering (gmsh's, used unchanged by :mod:`flexgear.fe.assembly`)
---------------------------------------------------------------------------
Columns 0–3 of ``FeMesh.elements`` are the corners, 4–9 the mid-side nodes of the
edges::

    4: (0, 1)   5: (1, 2)   6: (0, 2)   7: (0, 3)   8: (2, 3)   9: (1, 3)

Verified against ``gmsh.model.mesh.getElementProperties(11)`` (local coordinates of
node 4 = (½, 0, 0), 5 = (½, ½, 0), 6 = (0, ½, 0), 7 = (0, 0, ½), 8 = (0, ½, ½),
9 = (½, 0, ½) with corners 0 = origin, 1 = e_ξ, 2 = e_η, 3 = e_ζ). Every build
checks it again: against gmsh's element definition
(:func:`_check_gmsh_tet10_definition`) and geometrically
(:func:`_check_tet10_ordering`: mid-side nodes sit at their edges' midpoints, which
a wrong permutation misses by about half an edge). Corner order gives positive
volume (right-handed), checked by the assembler.

Units: SI (m). Nodes are in global coordinates: the shaft axis is the line
(x, y) = ``shaft.position``, z runs from ``shaft.start`` to ``shaft.end``.
"""
from __future__ import annotations

import functools
import hashlib
import itertools
import json
import logging
import math
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexgear.atomic import staged
from flexgear.fe.craig_bampton import cache_file
from flexgear.model.gearbox import Shaft

__all__ = [
    "DEFAULT_CACHE_DIR",
    "DEFAULT_MESH_SIZE_FRACTION",
    "MESHABLE_LENGTH",
    "MESH_FORMAT_VERSION",
    "TET10_EDGES",
    "TET10_FACES",
    "FeMesh",
    "InterfaceNodes",
    "MeshEstimate",
    "default_mesh_size",
    "end_face_nodes",
    "estimate_mesh",
    "mesh_key",
    "mesh_shaft",
    "scale_problem",
    "seat_nodes",
    "section_nodes",
]

#: Corner pair of each mid-side node 4..9 (gmsh Tet10 ordering, see module docstring).
TET10_EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (1, 3))
#: Mid-side edges of VTK_QUADRATIC_TETRA (meshio "tetra10"), nodes 4..9.
VTK_TET10_EDGES = ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))
#: ``vtk_cell = project_cell[TET10_TO_VTK]``: the project's (gmsh) Tet10 node order
#: to VTK's / meshio's; (0, 1, 2, 3, 4, 5, 6, 7, 9, 8).
TET10_TO_VTK = (0, 1, 2, 3) + tuple(4 + [frozenset(e) for e in TET10_EDGES].index(frozenset(e))
                                    for e in VTK_TET10_EDGES)
#: The four Tri6 faces of a Tet10: corners (c0, c1, c2), then the mid-side nodes of
#: the edges (c0, c1), (c1, c2), (c0, c2) (from :data:`TET10_EDGES`).
TET10_FACES = ((0, 1, 2, 4, 5, 6), (0, 1, 3, 4, 9, 7), (0, 2, 3, 6, 8, 7), (1, 2, 3, 5, 8, 9))

#: Bumped whenever the mesh or the cache layout changes; part of the key.
#: 2: the cache file stores the content hash of its arrays and is checked against it.
MESH_FORMAT_VERSION = 2

#: Cache directory for callers in a source checkout (``meshes/cache/``, gitignored).
DEFAULT_CACHE_DIR = Path(__file__).resolve().parents[2] / "meshes" / "cache"

#: Default element size = this fraction of the smallest outer diameter.
DEFAULT_MESH_SIZE_FRACTION = 0.25

_log = logging.getLogger(__name__)

_GMSH_TET10 = 11  # gmsh element type "Tetrahedron 10"
# Break points (stations, section changes) closer than this fraction of the shaft
# length are merged into one plane (avoids sliver layers the kernel cannot mesh).
_MERGE_TOL = 1e-6


# --------------------------------------------------------------------------- #
# 1. The mesh
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class FeMesh:
    """A Tet10 mesh of one shaft, with a node ring at every station.

    Attributes
    ----------
    nodes : (n, 3) float, node coordinates [m], global frame (read-only)
    elements : (m, 10) int, node indices of each Tet10 in gmsh order: corners
        0–3, then mid-side nodes of edges (0,1), (1,2), (0,2), (0,3), (2,3), (1,3)
        (:data:`TET10_EDGES`) (read-only)
    rings : station name -> (k,) int, indices of the nodes (corner and mid-side,
        alternating) on the outer circle of the shaft at the station's z, ordered
        by angle atan2(y − y0, x − x0) ascending in [−π, π]; k is even. gmsh
        meshes each circle uniformly (equal angular steps, to ~1e-14), so every
        m-th node, m dividing k, is a subset whose centroid stays on the axis. At a
        shoulder the circle of the smaller outer diameter is used; at a shaft end,
        the end face's outer circle.
    ring_centres : station name -> (3,) float, the station point on the shaft axis
        (x0, y0, z_station) [m]
    key : sha256 hex digest of the geometry, stations, mesh size and format
        version (:func:`mesh_key`), i.e. of what the mesh is built *from*; the
        cache file name
    mesh_size : target element size used [m]

    ``content_hash`` (property) is the sha256 of what the mesh *is* (its
    arrays): key a result derived from the mesh (a Craig-Bampton basis) by it,
    so that a different mesh for the same inputs (another gmsh version, an
    edited file) never meets a result of the old one.
    """

    nodes: np.ndarray
    elements: np.ndarray
    rings: dict[str, np.ndarray]
    ring_centres: dict[str, np.ndarray]
    key: str
    mesh_size: float = math.nan

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def n_elements(self) -> int:
        return int(self.elements.shape[0])

    @property
    def n_dofs(self) -> int:
        """3 DOF per node, interleaved (x, y, z) (the assembler's convention)."""
        return 3 * self.n_nodes

    @functools.cached_property
    def content_hash(self) -> str:
        """sha256 hex digest of nodes, elements, rings, ring centres and mesh size."""
        return _content_hash(self.nodes, self.elements, self.rings, self.ring_centres, self.mesh_size)

    def ring_dofs(self, name: str) -> np.ndarray:
        """(3k,) global DOF indices of ring ``name``, node by node (x, y, z)."""
        idx = self.rings[name]
        return (3 * idx[:, None] + np.arange(3)).ravel()

    @functools.cached_property
    def faces(self) -> tuple[np.ndarray, np.ndarray]:
        """Every distinct Tri6 face of the mesh and whether it is on the boundary.

        Returns ``(faces, boundary)``: (f, 6) node indices, corners first, then
        the mid-side nodes of the corner edges (0,1), (1,2), (0,2)
        (:data:`TET10_FACES`), and (f,) bool, True for a face of one element
        only (the mesh's surface).
        """
        every = self.elements[:, np.asarray(TET10_FACES)].reshape(-1, 6)
        _, first, count = np.unique(np.sort(every[:, :3], axis=1), axis=0, return_index=True,
                                    return_counts=True)
        return _frozen(every[first]), _frozen(count == 1)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _content_hash(nodes, elements, rings: Mapping[str, np.ndarray], centres: Mapping[str, np.ndarray],
                  mesh_size: float) -> str:
    """sha256 of the mesh arrays in a canonical form (little-endian float64 / int64,
    rings by sorted name), independent of how they were stored or ordered in memory."""
    h = hashlib.sha256()

    def feed(a, dtype):
        a = np.ascontiguousarray(a, dtype=dtype)
        h.update(f"{a.shape}".encode())
        h.update(a.tobytes())

    feed(nodes, "<f8")
    feed(elements, "<i8")
    for name in sorted(rings):
        h.update(name.encode("utf-8") + b"\x00")
        feed(rings[name], "<i8")
        feed(centres[name], "<f8")
    h.update(repr(float(mesh_size)).encode())
    return h.hexdigest()


# --------------------------------------------------------------------------- #
# 2. Geometry description, key
# --------------------------------------------------------------------------- #
def default_mesh_size(shaft: Shaft) -> float:
    """Default element size [m]: :data:`DEFAULT_MESH_SIZE_FRACTION` × smallest outer d.

    For the uniform d = 40 mm, L = 400 mm shaft (h = 10 mm, ~16k DOF) the free-free
    bending 1 / bending 2 / torsion frequencies are 0.004 / 0.011 / 0.007 % above
    the values at h = 5 mm (95k DOF), themselves within 0.01 % of the Timoshenko and
    torsion formulas (tests/fe/test_tet10.py). One size for the whole shaft: a long
    shaft with one thin neck gets many elements, and a thin-walled tube needs an
    explicit, smaller size (a few elements across the wall).
    """
    return DEFAULT_MESH_SIZE_FRACTION * min(s.outer_diameter for s in shaft.sections)


def _validate(shaft: Shaft, stations: Mapping[str, float], mesh_size: float) -> dict[str, float]:
    if not shaft.sections:
        raise ValueError(f"shaft {shaft.name!r} has no sections")
    for s in shaft.sections:
        if not (s.length > 0.0 and s.outer_diameter > 0.0 and 0.0 <= s.inner_diameter < s.outer_diameter):
            raise ValueError(
                f"shaft {shaft.name!r}: invalid section {s!r} "
                "(need length > 0, outer_diameter > inner_diameter >= 0)"
            )
    if not (math.isfinite(mesh_size) and mesh_size > 0.0):
        raise ValueError(f"mesh_size must be a finite length > 0 [m], got {mesh_size!r}")
    tol = _MERGE_TOL * shaft.length
    out: dict[str, float] = {}
    for name, z in stations.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"station names must be non-empty strings, got {name!r}")
        z = float(z)
        if not (shaft.start - tol <= z <= shaft.end + tol):
            raise ValueError(
                f"station {name!r} at z={z!r} m lies outside shaft {shaft.name!r} "
                f"[{shaft.start!r}, {shaft.end!r}] m"
            )
        out[name] = min(max(z, shaft.start), shaft.end)
    return out


def _validate_planes(shaft: Shaft, planes) -> tuple[float, ...]:
    tol = _MERGE_TOL * shaft.length
    out = []
    for z in planes:
        z = float(z)
        if not (math.isfinite(z) and shaft.start - tol <= z <= shaft.end + tol):
            raise ValueError(f"plane z={z!r} m lies outside shaft {shaft.name!r} [{shaft.start!r}, {shaft.end!r}] m")
        out.append(min(max(z, shaft.start), shaft.end))
    return tuple(sorted(out))


def mesh_key(shaft: Shaft, stations: Mapping[str, float], mesh_size: float | None = None,
             planes: Sequence[float] = ()) -> str:
    """sha256 hex digest identifying a mesh: what :func:`mesh_shaft` would build.

    Canonical JSON of: format version, gmsh-independent geometry (axis position,
    start, every section's length / outer / inner diameter, exact float reprs),
    stations sorted by name, the mesh size (``None`` = :func:`default_mesh_size`) and,
    when there are any, the extra planes (sorted). Material and shaft name are not
    part of it (the mesh does not depend on them).
    """
    h = default_mesh_size(shaft) if mesh_size is None else float(mesh_size)
    st = _validate(shaft, stations, h)
    extra = _validate_planes(shaft, planes)
    desc = {
        "format": MESH_FORMAT_VERSION,
        "element": "tet10-gmsh-occ",
        "position": [repr(float(c)) for c in shaft.position],
        "start": repr(float(shaft.start)),
        "sections": [
            [repr(float(s.length)), repr(float(s.outer_diameter)), repr(float(s.inner_diameter))]
            for s in shaft.sections
        ],
        "stations": [[n, repr(st[n])] for n in sorted(st)],
        "mesh_size": repr(h),
    }
    if extra:
        desc["planes"] = [repr(z) for z in extra]
    text = json.dumps(desc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _section_edges(shaft: Shaft) -> np.ndarray:
    return np.cumsum([shaft.start] + [s.length for s in shaft.sections])


def _break_points(shaft: Shaft, stations: dict[str, float], planes: Sequence[float] = ()) -> np.ndarray:
    """Sorted z of shaft ends, section changes, stations and extra planes, merged
    within tolerance."""
    tol = _MERGE_TOL * shaft.length
    edges = _section_edges(shaft)
    pts = np.sort(np.concatenate([edges, np.fromiter(stations.values(), float, len(stations)),
                                  np.asarray(planes, dtype=float).reshape(-1)]))
    out = [pts[0]]
    for p in pts[1:]:
        if p - out[-1] > tol:
            out.append(p)
    out[0], out[-1] = shaft.start, shaft.end
    return np.array(out)


def _ring_radius(shaft: Shaft, z: float) -> float:
    """Outer radius of the ring at z: the smaller one at a shoulder [m]."""
    tol = _MERGE_TOL * shaft.length
    edges = _section_edges(shaft)
    radii = [
        0.5 * s.outer_diameter
        for s, a, b in zip(shaft.sections, edges[:-1], edges[1:])
        if a - tol <= z <= b + tol
    ]
    return min(radii)


# --------------------------------------------------------------------------- #
# 3. Cost and feasibility, before meshing (no gmsh)
# --------------------------------------------------------------------------- #
#: Lengths gmsh / OpenCASCADE meshes reliably [m]: every section length, outer
#: diameter, wall thickness and the element size within, every coordinate at most
#: the upper bound in magnitude. Measured on the 40 × 400 mm shaft (h = d/4) scaled
#: by s: s = 1e-5 … 1e5 mesh alike (5300–5630 nodes, 26-node rings); s = 1e7 had not
#: finished after 2 min, s = 1e10 fails ("Impossible to mesh periodic surface"),
#: s = 1e300 too (OpenCASCADE "gp_Dir() zero norm"). The bounds stay a factor of 10
#: inside the range that works, and far outside any gearbox shaft.
MESHABLE_LENGTH = (1e-6, 1e4)

# Node count of a gmsh Tet10 mesh (see estimate_mesh): nodes per h³ of volume, per
# h² of surface (shaft surface and every break plane) and per h of circle (every
# circle of every break plane). Least-squares fit of n_est / n_actual = 1 over 25
# meshes (uniform 40 × 400 mm at h = 40 … 5 mm, a 40/20 mm tube at h = 10 … 3 mm, a
# 10 × 400 mm shaft, a 100 × 100 mm disc, a stepped shaft, every shaft of the shipped
# cases at its default size, 1.3k – 116k nodes): n_est / n_actual = 0.93 … 1.12 for
# h <= d/2; 0.46 for the uniform shaft at h = d (gmsh's minimum circle subdivision).
_NODES_PER_VOLUME = 4.44
_NODES_PER_AREA = 5.00
_NODES_PER_LENGTH = 7.28

# Peak memory of mesh + assembly + Craig-Bampton reduction (20 modes, 12 check
# frequencies) ≈ 24 kB/DOF · (n_dof / 1e5)^0.25 (sparse LU fill grows faster than n):
# measured peak RSS above the interpreter's 16.9k / 32.5k / 96.9k / 180k DOF:
# 0.27 / 0.51 / 1.94 / 5.16 GiB, the fit 0.92 … 1.11 of it; 180k DOF took 12 min.
_BYTES_PER_DOF = 24.0e3
_MEMORY_EXPONENT = 1.25


@dataclass(frozen=True)
class MeshEstimate:
    """What a Tet10 mesh of a shaft would cost (:func:`estimate_mesh`).

    Attributes
    ----------
    mesh_size : element size [m]
    n_nodes : estimated node count (float; ``inf`` when it overflows)
    n_dofs : 3 · n_nodes
    memory_bytes : estimated peak memory of meshing, assembling and reducing it [B]
    """

    mesh_size: float
    n_nodes: float
    n_dofs: float
    memory_bytes: float


def _plane_sections(shaft: Shaft, z: float):
    """The (one or two) sections meeting at the plane z."""
    tol = _MERGE_TOL * shaft.length
    edges = _section_edges(shaft)
    return [s for s, a, b in zip(shaft.sections, edges[:-1], edges[1:]) if a - tol <= z <= b + tol]


def estimate_mesh(shaft: Shaft, stations: Mapping[str, float] | None = None,
                  mesh_size: float | None = None, planes: Sequence[float] = ()) -> MeshEstimate:
    """Node, DOF and memory estimate of :func:`mesh_shaft`'s mesh, without gmsh.

    A tetrahedral mesh of element size h has nodes in proportion to the volume
    in units of h³, plus the extra nodes of the surface triangulations (in
    proportion to the area in h²) and of the curve subdivisions (length in h)::

        n_nodes ≈ 4.44 V / h³ + 5.00 S / h² + 7.28 C / h

    V: solid volume; S: lateral outer and bore surfaces plus, at every break
    plane (shaft ends, section changes, stations), the largest annulus there;
    C: the circumferences of every circle of every break plane. Calibrated on
    25 real meshes (1.3k – 116k nodes): estimate / actual = 0.93 … 1.12 for
    h <= d/2 (tests/fe/test_mesh_estimate.py). Memory: about
    24 kB · n_dof · (n_dof / 1e5)^0.25 (measured peak of meshing, assembling
    and reducing). The result is finite or ``inf`` for any valid shaft, however
    absurd its size (no OverflowError).

    Parameters
    ----------
    shaft : the shaft [m]
    stations : station name -> z [m], as for :func:`mesh_shaft` (each adds a plane)
    mesh_size : element size [m]; ``None`` = :func:`default_mesh_size`
    planes : extra break planes [m], as for :func:`mesh_shaft`

    Raises
    ------
    ValueError
        invalid sections, a station outside the shaft, or a mesh size that is
        not a finite positive length
    """
    h = default_mesh_size(shaft) if mesh_size is None else float(mesh_size)
    st = _validate(shaft, dict(stations or {}), h)
    extra = _validate_planes(shaft, planes)
    with np.errstate(over="ignore", invalid="ignore"):
        cuts = _break_points(shaft, st, extra)
        vol = area = circles = np.float64(0.0)
        for a, b in itertools.pairwise(cuts):
            sec = shaft.section_at(0.5 * (a + b))
            ro, ri = np.float64(0.5 * sec.outer_diameter) / h, np.float64(0.5 * sec.inner_diameter) / h
            length = np.float64(b - a) / h
            vol += math.pi * (ro * ro - ri * ri) * length
            area += 2.0 * math.pi * (ro + ri) * length
        for z in cuts:
            secs = _plane_sections(shaft, float(z))
            area += max(math.pi * (np.float64(s.outer_diameter / 2) ** 2 - np.float64(s.inner_diameter / 2) ** 2)
                        for s in secs) / (np.float64(h) * h)
            circles += sum(math.pi * (s.outer_diameter + s.inner_diameter) for s in set(secs)) / np.float64(h)
        n = _NODES_PER_VOLUME * vol + _NODES_PER_AREA * area + _NODES_PER_LENGTH * circles
        n_dof = 3.0 * n
        memory = _BYTES_PER_DOF * n_dof * (n_dof / 1e5) ** (_MEMORY_EXPONENT - 1.0)
    n = float(n) if np.isfinite(n) else math.inf
    return MeshEstimate(mesh_size=h, n_nodes=n, n_dofs=3.0 * n,
                        memory_bytes=float(memory) if np.isfinite(memory) else math.inf)


def scale_problem(shaft: Shaft, mesh_size: float | None = None) -> tuple[str, str] | None:
    """Why gmsh could not mesh ``shaft`` at ``mesh_size``: ``(what, reason)``, or None.

    ``what`` names the offending input: ``"sections"``, ``"position"``,
    ``"start"`` or ``"mesh_size"``. Checked: every length finite and within
    :data:`MESHABLE_LENGTH` (section lengths, outer diameters, wall thickness of
    bored sections, the element size ``mesh_size`` or the default
    :func:`default_mesh_size`), every coordinate (axis position, both ends) at
    most its upper bound in magnitude. Cheap; no gmsh.
    """
    lo, hi = MESHABLE_LENGTH

    def bad(x: float) -> bool:
        return not (math.isfinite(x) and lo <= x <= hi)

    rng = f"the lengths gmsh meshes reliably, {lo:g} … {hi:g} m"
    for j, s in enumerate(shaft.sections):
        for label, x in (("length", s.length), ("outer diameter", s.outer_diameter)):
            if bad(float(x)):
                return "sections", f"section {j}: {label} {x!r} m is outside {rng}"
        if s.inner_diameter > 0.0 and bad(0.5 * (s.outer_diameter - s.inner_diameter)):
            return "sections", (f"section {j}: wall thickness {0.5 * (s.outer_diameter - s.inner_diameter)!r} m "
                                f"is outside {rng}")
    for what, values in (("position", shaft.position), ("start", (shaft.start, shaft.end))):
        for x in values:
            if not (math.isfinite(x) and abs(x) <= hi):
                return what, f"coordinate {x!r} m is beyond ±{hi:g} m, where gmsh's geometry kernel loses precision"
    h = default_mesh_size(shaft) if mesh_size is None else float(mesh_size)
    if bad(h):
        origin = "a quarter of the smallest outer diameter" if mesh_size is None else "given"
        return "mesh_size", f"element size {h!r} m ({origin}) is outside {rng}"
    return None


# --------------------------------------------------------------------------- #
# 4. Public entry point (with cache)
# --------------------------------------------------------------------------- #
def mesh_shaft(
    shaft: Shaft,
    stations: Mapping[str, float],
    mesh_size: float | None = None,
    cache_dir: str | Path | None = None,
    planes: Sequence[float] = (),
) -> FeMesh:
    """Tet10 mesh of a stepped, hollow shaft with a node ring at every station.

    Parameters
    ----------
    shaft : the shaft (axis parallel to global z, SI units)
    stations : station name -> global z [m] (gear seats, bearings, ...), inside
        [shaft.start, shaft.end]; stations closer than 1e-6 L share a plane (and
        the same ring nodes)
    mesh_size : target element edge length [m]; ``None`` = :func:`default_mesh_size`
        (a quarter of the smallest outer diameter)
    cache_dir : if given, the mesh is stored there as ``tet10-<key>.npz`` and
        reused when a file with the same key exists and its arrays still hash
        to the content hash stored with them; an unreadable, inconsistent or
        edited file is rebuilt (and overwritten), never trusted. A directory in
        the way is removed when empty, else bypassed
        (:func:`~flexgear.fe.craig_bampton.cache_file`); a cache that cannot be
        written is logged, not fatal. ``None`` = no cache. Callers in a source
        checkout use :data:`DEFAULT_CACHE_DIR`.
    planes : further z [m] at which the mesh gets a plane (the edges of the seats
        over which the modal model ties its stations, :func:`seat_nodes`); part
        of the key

    Returns
    -------
    FeMesh

    Raises
    ------
    ValueError
        invalid sections or stations, or a geometry gmsh cannot mesh
        (:func:`scale_problem`)

    Notes
    -----
    Needs the ``gmsh`` Python package (imported only when a mesh is built). gmsh runs
    quietly (``General.Terminal = 0``). If gmsh is not yet initialised, this function
    initialises it and always finalises it; if the caller already has a gmsh
    session, it works in a fresh model of that session, then removes that model and
    restores the caller's current model and the options it touched.
    """
    h = default_mesh_size(shaft) if mesh_size is None else float(mesh_size)
    st = _validate(shaft, stations, h)
    extra = _validate_planes(shaft, planes)
    problem = scale_problem(shaft, h)
    if problem is not None:
        raise ValueError(f"shaft {shaft.name!r}: {problem[1]}")
    key = mesh_key(shaft, st, h, extra)
    path = None
    if cache_dir is not None:
        path = cache_file(Path(cache_dir) / f"tet10-{key}.npz")
        try:
            if path is not None and path.is_file():
                return _load(path, key, st)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is rebuilt
            _log.warning("mesh cache %s unusable (%s: %s); rebuilding", path, type(exc).__name__, exc)
    mesh = _build(shaft, st, h, key, extra)
    if path is not None:
        try:
            _save(mesh, path)
        except OSError as exc:  # a cache that cannot be written costs time, not the result
            _log.warning("could not write mesh cache %s (%s); continuing without it", path, exc)
    return mesh


def _build(shaft: Shaft, stations: dict[str, float], h: float, key: str, planes: Sequence[float] = ()) -> FeMesh:
    cuts = _break_points(shaft, stations, planes)
    names = list(stations)
    radii = [_ring_radius(shaft, stations[n]) for n in names]
    nodes, elements, ring_nodes = _run_gmsh(shaft, cuts, h, [stations[n] for n in names], radii)
    _check_tet10_ordering(nodes, elements)
    x0, y0 = (float(c) for c in shaft.position)
    rings = {}
    for n, r in zip(names, ring_nodes):
        r = np.asarray(r, dtype=np.int64)
        angle = np.arctan2(nodes[r, 1] - y0, nodes[r, 0] - x0)
        rings[n] = _frozen(r[np.argsort(angle, kind="stable")])
    centres = {n: _frozen(np.array([x0, y0, stations[n]])) for n in names}
    return FeMesh(
        nodes=_frozen(nodes), elements=_frozen(elements), rings=rings,
        ring_centres=centres, key=key, mesh_size=h,
    )


def _check_tet10_ordering(nodes: np.ndarray, elements: np.ndarray) -> None:
    """Mid-side nodes must sit at their edges' midpoints (catches a wrong ordering).

    Straight (interior, flat-face) elements have them exactly there; curved boundary
    edges deviate by their sagitta, ≈ ℓ/(8R) of the edge length ℓ. A permuted
    ordering puts a mid-side node about half an edge away in every element, so the
    median deviation over the elements is the test.
    """
    X = nodes[elements]
    dev = np.zeros(elements.shape[0])
    for k, (a, b) in enumerate(TET10_EDGES):
        mid = 0.5 * (X[:, a] + X[:, b])
        ell = np.linalg.norm(X[:, a] - X[:, b], axis=1)
        dev = np.maximum(dev, np.linalg.norm(X[:, 4 + k] - mid, axis=1) / ell)
    if not (np.median(dev) < 0.25 and dev.max() < 0.5 + 1e-6):
        raise RuntimeError(
            "gmsh Tet10 node ordering is not the expected one: mid-side nodes are "
            f"{np.median(dev):.2f} (median) / {dev.max():.2f} (max) edge lengths "
            f"from their edges' midpoints for edges {TET10_EDGES}"
        )


def _check_gmsh_tet10_definition(gmsh) -> None:
    """gmsh's own Tet10 reference node coordinates must match :data:`TET10_EDGES`."""
    name, dim, order, n, local, n_primary = gmsh.model.mesh.getElementProperties(_GMSH_TET10)
    local = np.asarray(local, dtype=float).reshape(-1, 3)
    corners = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    expected = np.vstack([corners] + [0.5 * (corners[a] + corners[b]) for a, b in TET10_EDGES])
    if (dim, order, n, n_primary) != (3, 2, 10, 4) or not np.allclose(local, expected):
        raise RuntimeError(
            f"gmsh element type {_GMSH_TET10} ({name}) does not have the Tet10 node "
            f"ordering flexgear assumes (corners, then edges {TET10_EDGES}); got "
            f"reference coordinates {local.tolist()}"
        )


# --------------------------------------------------------------------------- #
# 5. gmsh
# --------------------------------------------------------------------------- #
_OPTIONS = (
    "General.Terminal",
    "General.Verbosity",
    "Mesh.MeshSizeMax",
    "Mesh.MeshSizeMin",
    "Mesh.MeshSizeFromPoints",
    "Mesh.MeshSizeFromCurvature",
    "Mesh.MeshSizeExtendFromBoundary",
    "Mesh.ElementOrder",
    "Mesh.SecondOrderLinear",
    "Mesh.HighOrderOptimize",
    "Mesh.RandomSeed",
)

# Curving a linear tet whose corners all lie on a concave surface (a bore) can
# invert it. A curved element whose scaled Jacobian (gmsh "minSJ": 1 for a straight
# tet, <= 0 inverted) is below this is straightened (_untangle). Kept small: the
# valid but strongly curved boundary elements of a coarse solid shaft must stay
# curved (straightening all below 0.1 at h = d/2 made the section polygonal and
# bending 1 fell by 2.9 %).
_MIN_SCALED_JACOBIAN = 0.01


def _run_gmsh(shaft: Shaft, cuts: np.ndarray, h: float, ring_z: list[float], ring_r: list[float]):
    """Build, mesh and read back; returns (nodes, elements, [ring node indices])."""
    import gmsh  # optional heavy dependency, only needed to build a mesh

    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        saved, previous = {}, None
    else:
        saved = {name: gmsh.option.getNumber(name) for name in _OPTIONS}
        previous = gmsh.model.getCurrent()
    model = f"flexgear-shaft-{uuid.uuid4().hex}"
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 0)
        gmsh.model.add(model)
        _geometry(gmsh, shaft, cuts)
        curves = [_ring_curves(gmsh, shaft, z, r) for z, r in zip(ring_z, ring_r)]

        gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)  # curved boundary nodes
        gmsh.option.setNumber("Mesh.HighOrderOptimize", 0)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.option.setNumber("Mesh.ElementOrder", 1)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        _check_gmsh_tet10_definition(gmsh)
        _untangle(gmsh, shaft, h)

        tags, coords, _ = gmsh.model.mesh.getNodes()
        tags = np.asarray(tags, dtype=np.int64)
        coords = np.asarray(coords, dtype=float).reshape(-1, 3)
        etags, enodes = gmsh.model.mesh.getElementsByType(_GMSH_TET10)
        if len(etags) == 0:
            raise RuntimeError(f"gmsh produced no Tet10 elements for shaft {shaft.name!r}")
        enodes = np.asarray(enodes, dtype=np.int64).reshape(-1, 10)

        # gmsh tags -> compact 0-based indices of the nodes the tets use
        lookup = np.full(tags.max() + 1, -1, dtype=np.int64)
        lookup[tags] = np.arange(tags.size)
        used = np.unique(enodes)
        new = np.full(tags.size, -1, dtype=np.int64)
        new[lookup[used]] = np.arange(used.size)
        nodes = np.ascontiguousarray(coords[lookup[used]])
        elements = np.ascontiguousarray(new[lookup[enodes]])

        rings = []
        for z, r, cs in zip(ring_z, ring_r, curves):
            ring_tags = np.unique(np.concatenate([
                np.asarray(gmsh.model.mesh.getNodes(1, c, includeBoundary=True)[0], dtype=np.int64)
                for c in cs
            ]))
            idx = new[lookup[ring_tags]]
            if np.any(idx < 0):
                raise RuntimeError(f"ring at z={z!r} m has nodes that belong to no element")
            rings.append(np.sort(idx))
        return nodes, elements, rings
    finally:
        if own:
            gmsh.finalize()
        else:
            try:
                gmsh.model.setCurrent(model)
                gmsh.model.remove()
            except Exception as exc:  # noqa: BLE001 - cleanup must not mask the real error
                _log.debug("could not remove gmsh model %s: %s", model, exc)
            for name, value in saved.items():
                gmsh.option.setNumber(name, value)
            if previous:
                gmsh.model.setCurrent(previous)


def _untangle(gmsh, shaft: Shaft, h: float) -> int:
    """Straighten the curved Tet10s that curving distorted too much; return their count.

    Placing the mid-side nodes on the geometry can invert a tet whose corners all lie
    on a concave surface (two faces on a bore). Every element whose scaled Jacobian
    (gmsh "minSJ", 1 for a straight tet) is below :data:`_MIN_SCALED_JACOBIAN` gets
    its mid-side nodes put back at its edges' midpoints; neighbours that share those
    edges are re-checked, until none is left (elements only ever become straight, so
    this ends; a straight element is as valid as gmsh's linear mesh). This is
    deterministic, unlike gmsh's high-order optimiser (``optimize("HighOrder")``
    moved the nodes differently on every run), so a rebuilt mesh equals the cached
    one. The few straightened boundary faces are chords of the curved surface: their
    mid-side nodes lie up to the sagitta ≈ ℓ²/(8R) inside it.
    """
    straightened = 0
    for _ in range(1000):  # each pass straightens >= 1 more element; never reached
        tags, enodes = gmsh.model.mesh.getElementsByType(_GMSH_TET10)
        q = np.asarray(gmsh.model.mesh.getElementQualities(tags, "minSJ"))
        bad = np.nonzero(q < _MIN_SCALED_JACOBIAN)[0]
        if bad.size == 0:
            break
        conn = np.asarray(enodes, dtype=np.int64).reshape(-1, 10)[bad]
        ntags, coords, _ = gmsh.model.mesh.getNodes()
        lookup = np.full(int(np.max(ntags)) + 1, -1, dtype=np.int64)
        lookup[np.asarray(ntags, dtype=np.int64)] = np.arange(len(ntags))
        X = np.asarray(coords, dtype=float).reshape(-1, 3)[lookup[conn]]
        for e in range(conn.shape[0]):
            for k, (i, j) in enumerate(TET10_EDGES):
                gmsh.model.mesh.setNode(int(conn[e, 4 + k]), list(0.5 * (X[e, i] + X[e, j])), [])
        straightened += bad.size
    else:
        raise RuntimeError(f"shaft {shaft.name!r}: could not straighten the distorted Tet10s")
    if straightened:
        _log.debug("shaft %r, h=%g m: %d curved Tet10 straightened", shaft.name, h, straightened)
    return straightened


def _geometry(gmsh, shaft: Shaft, cuts: np.ndarray) -> None:
    """One cylinder (tube if bored) per interval between break points, fragmented."""
    occ = gmsh.model.occ
    x0, y0 = (float(c) for c in shaft.position)
    vols = []
    for a, b in itertools.pairwise(cuts):
        sec = shaft.section_at(0.5 * (a + b))
        length = float(b - a)
        tag = occ.addCylinder(x0, y0, float(a), 0.0, 0.0, length, 0.5 * sec.outer_diameter)
        if sec.inner_diameter > 0.0:
            # a longer bore cylinder avoids coplanar end faces in the boolean
            bore = occ.addCylinder(
                x0, y0, float(a) - length, 0.0, 0.0, 3.0 * length, 0.5 * sec.inner_diameter
            )
            out, _ = occ.cut([(3, tag)], [(3, bore)])
            if len(out) != 1:
                raise RuntimeError(f"bore cut of interval [{a}, {b}] m gave {len(out)} volumes")
            tag = out[0][1]
        vols.append((3, tag))
    if len(vols) > 1:
        occ.fragment(vols[:1], vols[1:])
    occ.synchronize()


def _ring_curves(gmsh, shaft: Shaft, z: float, r: float) -> list[int]:
    """Tags of the geometric curves forming the circle of radius r at z on the axis."""
    x0, y0 = (float(c) for c in shaft.position)
    tol_z = 1e-6 * max(shaft.length, r)
    tol_r = 1e-6 * r
    found = []
    for _, c in gmsh.model.getEntities(1):
        zmin, zmax = gmsh.model.getBoundingBox(1, c)[2::3]
        if zmin < z - 10 * tol_z - 1e-7 or zmax > z + 10 * tol_z + 1e-7:
            continue
        lo, hi = gmsh.model.getParametrizationBounds(1, c)
        t = np.linspace(lo[0], hi[0], 5)
        p = np.asarray(gmsh.model.getValue(1, c, t)).reshape(-1, 3)
        rad = np.hypot(p[:, 0] - x0, p[:, 1] - y0)
        if np.all(np.abs(rad - r) < tol_r) and np.all(np.abs(p[:, 2] - z) < tol_z):
            found.append(c)
    if not found:
        raise RuntimeError(f"no circle of radius {r!r} m at z={z!r} m in the shaft geometry")
    return found


# --------------------------------------------------------------------------- #
# 6. Cache file
# --------------------------------------------------------------------------- #
def _save(mesh: FeMesh, path: Path) -> None:
    """Write atomically (temp file + rename) so a crash never leaves half a file,
    with the content hash of the arrays (checked by :func:`_load`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(mesh.rings)
    ring_sizes = np.array([mesh.rings[n].size for n in names], dtype=np.int64)
    with staged(path) as (tmp,):
        with open(tmp, "wb") as f:
            np.savez_compressed(
                f,
                format_version=np.array(MESH_FORMAT_VERSION),
                key=np.array(mesh.key),
                content_hash=np.array(mesh.content_hash),
                mesh_size=np.array(mesh.mesh_size),
                nodes=mesh.nodes,
                elements=mesh.elements,
                ring_names=np.array(names, dtype=str),
                ring_sizes=ring_sizes,
                ring_nodes=(np.concatenate([mesh.rings[n] for n in names]) if names
                            else np.zeros(0, dtype=np.int64)),
                ring_centres=(np.array([mesh.ring_centres[n] for n in names]) if names
                              else np.zeros((0, 3))),
            )


def _load(path: Path, key: str, stations: dict[str, float]) -> FeMesh:
    """Read a cache file; raise (any exception) if it is not exactly what was asked:
    another format or key, inconsistent arrays, or arrays that no longer hash to
    the stored content hash (a damaged or hand-edited file)."""
    with np.load(path, allow_pickle=False) as d:
        if int(d["format_version"]) != MESH_FORMAT_VERSION or str(d["key"]) != key:
            raise ValueError("cache key or format mismatch")
        stored_hash = str(d["content_hash"])
        nodes = np.array(d["nodes"], dtype=float)
        elements = np.array(d["elements"], dtype=np.int64)
        names = [str(n) for n in d["ring_names"]]
        sizes = np.array(d["ring_sizes"], dtype=np.int64)
        ring_nodes = np.array(d["ring_nodes"], dtype=np.int64)
        centres = np.array(d["ring_centres"], dtype=float)
        mesh_size = float(d["mesh_size"])
    n = nodes.shape[0]
    if nodes.ndim != 2 or nodes.shape[1] != 3 or n == 0 or not np.all(np.isfinite(nodes)):
        raise ValueError("bad nodes")
    if elements.ndim != 2 or elements.shape[1] != 10 or elements.shape[0] == 0:
        raise ValueError("bad elements")
    if elements.min() < 0 or elements.max() >= n:
        raise ValueError("element node index out of range")
    if sorted(names) != sorted(stations) or sizes.sum() != ring_nodes.size or centres.shape != (len(names), 3):
        raise ValueError("rings do not match the stations")
    if ring_nodes.size and (ring_nodes.min() < 0 or ring_nodes.max() >= n):
        raise ValueError("ring node index out of range")
    parts = np.split(ring_nodes, np.cumsum(sizes)[:-1]) if names else []
    rings = {nm: _frozen(p.copy()) for nm, p in zip(names, parts)}
    ring_centres = {nm: _frozen(c.copy()) for nm, c in zip(names, centres)}
    # keep the caller's station order
    rings = {nm: rings[nm] for nm in stations}
    ring_centres = {nm: ring_centres[nm] for nm in stations}
    mesh = FeMesh(
        nodes=_frozen(nodes), elements=_frozen(elements), rings=rings,
        ring_centres=ring_centres, key=key, mesh_size=mesh_size,
    )
    if mesh.content_hash != stored_hash:
        raise ValueError("content hash mismatch (damaged or edited file)")
    return mesh


# --------------------------------------------------------------------------- #
# 7. Interface node sets (what a station is tied to, fe/craig_bampton.Interface)
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class InterfaceNodes:
    """The nodes of a station's physical interface and their area weights.

    Attributes
    ----------
    nodes : (k,) node indices, ascending: every corner and mid-side node of the
        interface's Tri6 faces
    weights : (k,) share of the interface area of each node [m²]: the consistent
        nodal loads of a unit traction on the faces (a flat 6-node triangle of area A
        gives 0 to its corners and A/3 to each mid-side node; Zienkiewicz, Taylor &
        Zhu, "The Finite Element Method: Its Basis and Fundamentals", 7th ed.,
        2013, §6.6 / quadratic triangle), summed over the faces
    area : total area of the faces [m²] (flat triangles)
    """

    nodes: np.ndarray
    weights: np.ndarray
    area: float

    @property
    def weighted(self) -> tuple[np.ndarray, np.ndarray]:
        """(nodes, weights) of the nodes with a positive weight (an RBE3's nodes)."""
        keep = self.weights > 0.0
        return self.nodes[keep], self.weights[keep]


def _tolerances(mesh: FeMesh, shaft: Shaft) -> tuple[float, float]:
    """(z tolerance, radial tolerance) [m] for nodes that lie on the geometry:
    gmsh puts corner nodes on it to round-off (≪ 1e-9 of the size)."""
    r_min = 0.5 * min(s.outer_diameter for s in shaft.sections)
    return 1e-9 * max(shaft.length, r_min), 1e-9 * r_min


def _collect(mesh: FeMesh, faces: np.ndarray, what: str) -> InterfaceNodes:
    if faces.shape[0] == 0:
        raise ValueError(f"no mesh faces on {what}")
    X = mesh.nodes[faces[:, :3]]
    area = 0.5 * np.linalg.norm(np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), axis=1)
    weights = np.zeros(mesh.n_nodes)
    np.add.at(weights, faces[:, 3:].ravel(), np.repeat(area / 3.0, 3))
    nodes = np.unique(faces)
    return InterfaceNodes(_frozen(nodes), _frozen(weights[nodes]), float(area.sum()))


def _plane_faces(mesh: FeMesh, shaft: Shaft, z: float, boundary_only: bool) -> np.ndarray:
    faces, boundary = mesh.faces
    tol_z, _ = _tolerances(mesh, shaft)
    on = np.all(np.abs(mesh.nodes[faces, 2] - z) < tol_z, axis=1)  # corners and mid-sides: a flat face
    if boundary_only:
        on &= boundary
    return faces[on]


def end_face_nodes(mesh: FeMesh, shaft: Shaft, z: float) -> InterfaceNodes:
    """The end face of ``shaft`` at ``z`` (its start or end) [m]: every node of the
    boundary faces in that plane (a disc, or an annulus when bored)."""
    tol_z, _ = _tolerances(mesh, shaft)
    if min(abs(z - shaft.start), abs(z - shaft.end)) > tol_z:
        raise ValueError(f"z={z!r} m is not an end of shaft {shaft.name!r}")
    return _collect(mesh, _plane_faces(mesh, shaft, z, True), f"the end face z={z!r} m of {shaft.name!r}")


def section_nodes(mesh: FeMesh, shaft: Shaft, z: float) -> InterfaceNodes:
    """The whole cross-section of the mesh in the break plane ``z`` [m] (the solid,
    and at a shoulder the free annulus of the larger section too)."""
    return _collect(mesh, _plane_faces(mesh, shaft, z, False), f"the plane z={z!r} m of {shaft.name!r}")


def seat_nodes(mesh: FeMesh, shaft: Shaft, z0: float, z1: float) -> InterfaceNodes:
    """The outer cylindrical surface of ``shaft`` between z0 and z1 [m] (a seat).

    Selected by faces: boundary faces whose three corners lie on the outer
    cylinder of their section (radius to 1e-9 of the shaft's radius) within
    [z0, z1], and not all in one plane (a face of a break plane or end face
    whose corners happen to lie on the outer circle). Their mid-side nodes come
    with them, wherever they are: gmsh places them on the cylinder, but the
    elements straightened by :func:`_untangle` have them on the chord, up to the
    sagitta ℓ²/(8R) inside (ℓ the edge length) — checked, with a margin of 2.
    z0 and z1 should be planes of the mesh (``planes`` of :func:`mesh_shaft`);
    otherwise the seat's ends follow the faces.
    """
    if not z1 > z0:
        raise ValueError(f"seat [{z0!r}, {z1!r}] m is empty")
    faces, boundary = mesh.faces
    tol_z, tol_r = _tolerances(mesh, shaft)
    x0, y0 = (float(c) for c in shaft.position)
    f = faces[boundary]
    corners = mesh.nodes[f[:, :3]]
    zc = corners[:, :, 2]
    zm = zc.mean(axis=1)
    inside = (zm > z0) & (zm < z1) & (np.ptp(zc, axis=1) > tol_z)
    f, corners = f[inside], corners[inside]
    mid_z = corners[:, :, 2].mean(axis=1)
    radius = np.array([0.5 * shaft.section_at(float(z)).outer_diameter for z in mid_z])
    r = np.hypot(corners[:, :, 0] - x0, corners[:, :, 1] - y0)
    on = np.all(np.abs(r - radius[:, None]) < tol_r, axis=1)
    f, radius = f[on], radius[on]
    mids = mesh.nodes[f[:, 3:]]
    r_mid = np.hypot(mids[:, :, 0] - x0, mids[:, :, 1] - y0)
    edge = np.linalg.norm(mesh.nodes[f[:, [0, 1, 0]]] - mesh.nodes[f[:, [1, 2, 2]]], axis=2)
    sag = edge ** 2 / (8.0 * radius[:, None])
    depth = radius[:, None] - r_mid
    if np.any(depth < -tol_r - 1e-6 * radius[:, None]) or np.any(depth > 2.0 * sag + tol_r):
        raise RuntimeError(f"seat [{z0!r}, {z1!r}] m of {shaft.name!r}: mid-side nodes off the surface "
                           f"(depth {depth.min():.3g} … {depth.max():.3g} m)")
    return _collect(mesh, f, f"the seat [{z0!r}, {z1!r}] m of {shaft.name!r}")
