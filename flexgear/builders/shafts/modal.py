"""Shafts of the modal model (seed 000's frequency-based model, seed 002's rigid-flex shaft):
each shaft a gmsh Tet10 mesh (fe/shaft_mesh.py), FE matrices (fe/assembly.py),
Craig-Bampton reduction to one 6-DOF master per station plus fixed-interface modes
(fe/craig_bampton.py), put into Exudyn as a linear superelement — the "linear CB
superelement" of docs/exudyn-notes.md §4.

The constant reduced M, K, D act on one 6-DOF node per station (placed on the axis,
so its [u, θ] are the CB interface coordinates) and one node of modal coordinates,
all in the shaft's one ObjectGenericODE2 (builders/assembly.py), with the gears as
bodies on their station nodes and the bearings as springs on theirs. This is exact
under large spin for an axisymmetric shaft: K is invariant to rotation about the
axis and a common spin of all stations is a null vector of K (enforced by
projection, :func:`project_out_spin`). Neglected: the shaft's own gyroscopic terms
(the gears' are kept, as bodies; docs/exudyn-notes.md §4 measured ≤ 0.1 % for such
shafts), damping rotating with the shaft, unbalance. Material damping is
stiffness-proportional, D = β K with the shaft's β (case: ``damping_beta_s``).

Stations: gear seats, discs, bearings, ``extra_stations_mm``, the engine end and
the load end (:meth:`ModalShafts.rings`).

How a station is tied to the mesh (:func:`plan_ties`)
------------------------------------------------------
Each station's master is tied over the station's physical interface: the end face
at a shaft end, else the seats of what it carries — a gear's face width × its
circumference, a bearing's ``width_mm`` (default :data:`DEFAULT_SEAT_FRACTION` of
the diameter), a disc's default seat —, and a station that carries nothing the
cross-section in its plane. The seat edges become planes of the mesh. The tie is

* **RBE2** (every node of the interface moves with the master) for a rigid body on
  an end face (a disc, the engine's or the driven machine's inertia): it holds the
  whole face, as the exact solutions do (their disc turns the end section rigidly);
* **RBE3** (the master is the nodes' area-weighted least-squares rigid motion;
  forces and inertia on it act as a traction on the interface, which stays free to
  deform) for everything else: bearings, supports and loose gears on their seats or
  end faces, gears and discs on seats, bare stations on their cross-sections.

Why (measured on the d 40 × L 400 mm steel shaft and a geared chain of two d 30 mm
shafts, at element sizes d/2 … d/6; tests/builders/test_modal_interfaces.py):

* a tie over one circle of nodes (the ring used before) is a line load on a solid:
  too soft and softer with every refinement — clamped-free bending 1 −1.3 / −4.0 /
  −5.1 % at h = 20 / 10 / 6.7 mm, two end discs in torsion −0.6 / −1.3 / −1.5 %,
  the geared chain −2.4 / −4.0 / −5.0 % (h = 15 / 10 / 7.5 mm);
* over the interface the errors fall with h (20 / 10 / 6.7 mm): clamped-free
  −0.19 / −0.02 / −0.01 % (RBE3 clamp; an RBE2 clamp converges to +0.4 % because
  the face can neither contract nor warp), fixed-free torsion +0.13 / +0.003 /
  +0.000 %, two discs +0.04 / −0.002 / −0.001 %;
* a gear as RBE2 over its seat is a rigid hub bonded to the shaft over the face
  width: the chain +9 % above point-attached gears, the three-speed gearbox's two
  lowest torsional modes +6 / +17 % above the equivalent model, converging slowly
  (the edge of a rigid bonded sleeve); as RBE3 it converges (0.17 % from h = 15 to
  7.5 mm), +2.8 % above point gears (its torque enters over the face width) and
  0.2–0.4 % below a 1D model of that, +0.7 % from the equivalent model's lowest
  torsion of the gearbox. A real hub is neither rigid nor bonded;
* bearings as RBE3 over their seats: the three supported shafts of the three-speed
  case (bending 1–3) move by ≤ 0.3 % from h = 7.5 to 5 mm; as RBE2 rings the output
  shaft's (bearings and loose gears only) moved by up to 1.0 % and lay up to 4.3 %
  below;
* a bare station as RBE2 ring stiffens the shaft where nothing is there (uniform
  shaft, rings at 50 / 200 / 350 mm: bending 1 +0.5 %, axial +0.7 %; RBE2 over
  whole seats 16–20 %, docs/exudyn-notes.md §4); as RBE3 over the cross-section
  +0.006 % / +0.06 %.

Section channels (``[[section]]``, builders/sections.py)
-------------------------------------------------------
The internal forces at a cut z come from the recovered displacements u = Φ x (Φ the
Craig-Bampton shapes on the mesh, x the superelement's coordinates: stations and
modal coordinates): the elastic forces the Tet10 elements before the cut exert on
the nodes of the cut surface, summed to a force and a moment about the axis at z
(:func:`cut_rows`). Linear in x, so :meth:`ModalShafts.section_map` precomputes the
6-row map once per section and the channels are a product with the recorded
coordinates. The cut surface is the boundary of the elements whose centroid lies
before z (no extra mesh plane: the model does not change with its sections); by the
equilibrium of the elements before it, its resultant is the statics of the part
before the cut on any mesh. The cached bases hold the reduced matrices only: the
first build with a section on a shaft runs the reduction again for Φ (about as long
as the basis itself), then the maps are cached too.

Meshes are cached in ``meshes/cache/meshes`` by a hash of their inputs (geometry,
station planes, seat planes, element size), bases in ``meshes/cache`` by a hash of
the mesh's *content* (:attr:`~flexgear.fe.shaft_mesh.FeMesh.content_hash`), the
ties, the material and the mode counts; each file carries a checksum of its arrays
and is rebuilt when it is missing, stale, damaged, edited or blocked by a directory
(fe/craig_bampton.py :func:`~flexgear.fe.craig_bampton.cache_file`). A rebuilt
mesh that differs from the old one gets a new basis.

Before anything is meshed, :meth:`ModalBuilder.check` estimates every shaft's
Tet10 size from its geometry (:func:`~flexgear.fe.shaft_mesh.estimate_mesh`, no
gmsh) and refuses, as a :class:`~flexgear.errors.CaseError`, a mesh above
:data:`DEFAULT_MAX_MESH_DOF` (override: ``FLEXGEAR_MAX_MESH_DOF`` or
``ModalBuilder(max_mesh_dof=...)``) or a geometry gmsh cannot mesh.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexgear.builders.shafts.interface import (Lump, ShaftStiffness, bearing_stiffness, is_grounded, nearest,
                                        station_attachments)
from flexgear.builders.shafts.segmented import MERGE_TOLERANCE, SegmentedShafts
from flexgear.errors import CaseError
from flexgear.model.case import Case
from flexgear.model.gearbox import Shaft

DEFAULT_CACHE = Path(__file__).resolve().parents[3] / "meshes" / "cache"
N_CHECK = 12  # free-free frequencies of the full FE and of the reduced model, stored with the basis
DEFAULT_MODES = 20  # 12 leaves the torsion of 50 mm overhangs out: +1.5 % (tests/fe)
#: A basis keeps a few fixed-interface modes more than asked rather than cut a group of
#: frequencies within this relative distance (fe/craig_bampton.craig_bampton
#: ``group_rtol``): the Tet10 meshes split the two planes of a bending pair by up to
#: 2.8e-4 (three-speed countershaft, 71.0 kHz), and a superelement with half a pair is
#: not axisymmetric — at speed, the three-speed case's loaded mesh forces then left the
#: FFRF model's by 1.25 % RMS instead of 0.5 % (20 modes on the countershaft: 19 + half
#: of the pair 70 989 / 71 009 Hz).
GROUP_RTOL = 2e-3
_FROM_CASE = object()  # ModalBuilder(cutoff_hz=...) default: the case's [solver] fixed_interface_cutoff_hz
_BASIS_KEY = "flexgear.modal-basis/3"  # 2: keyed by the mesh content hash; 3: stations tied over interfaces
_SECTION_KEY = "flexgear.modal-section/1"  # the section maps' cache (ModalShafts.section_map)
#: Largest relative difference (max |ΔA| / max |A|) allowed between the reduced M and K
#: of a recomputed basis (:meth:`ModalShafts.nodal_shapes`) and the basis in use
#: (measured on the same mesh: ≤ 5e-12).
SHAPES_RTOL = 1e-6

#: Largest estimated Tet10 shaft mesh the modal builders accept [DOF]. The shipped
#: cases' largest is the six-speed input shaft, 39.4k DOF (estimate 38.2k): 7.6×
#: margin. 300k DOF need about 9 GiB and tens of minutes to reduce
#: (fe/shaft_mesh.py: 180k DOF measured 5.2 GiB, 12 min).
DEFAULT_MAX_MESH_DOF = 300_000
#: Environment variable overriding :data:`DEFAULT_MAX_MESH_DOF` (a positive integer).
MAX_MESH_DOF_ENV = "FLEXGEAR_MAX_MESH_DOF"


def spin_projector(size: int, n_rings: int) -> np.ndarray:
    """P = I − v vᵀ / vᵀv over ``size`` superelement coordinates, v = unit spin of
    every ring (θ_z of the first ``n_rings`` 6-DOF blocks; modal coordinates 0)."""
    v = np.zeros(size)
    v[5:6 * n_rings:6] = 1.0
    return np.eye(size) - np.outer(v, v) / (v @ v)


def project_out_spin(K: np.ndarray, n_rings: int) -> np.ndarray:
    """P K P (:func:`spin_projector`): a rigid spin then costs no elastic force
    however large the angle (round-off of the FE and the reduction would otherwise
    give a torque proportional to the accumulated spin angle)."""
    P = spin_projector(K.shape[0], n_rings)
    Kp = P @ K @ P
    return 0.5 * (Kp + Kp.T)


def condense_rings(K: np.ndarray, M: np.ndarray, D: np.ndarray, boundary: np.ndarray,
                   cutoff_hz: float | None, shares: np.ndarray | None = None):
    """A second Craig-Bampton step on an assembled superelement (Craig & Bampton
    1968, the formulas of fe/craig_bampton.craig_bampton, dense): the coordinates
    ``boundary`` stay physical; the rest (rings that carry only a bearing — its
    springs already in K, D — and the fixed-interface coordinates) become
    Ψ = −K_ii⁻¹K_ib constraint modes plus the fixed-interface modes of
    (K_ii, M_ii) whose frequency lies below ``cutoff_hz`` (None: all of them, an
    exact change of coordinates). Returns (T, K', M', D', hz, shares') with x = T x',
    x' = [boundary in the given order; kept modes] and shares' the kinetic-energy
    weighted bending/torsion/axial shares of the kept modes (ring DOFs by their
    direction, old modal coordinates by ``shares``)."""
    import scipy.linalg

    n = K.shape[0]
    b = np.asarray(boundary, int)
    i = np.setdiff1d(np.arange(n), b)
    Kii, Kib, Mii = K[np.ix_(i, i)], K[np.ix_(i, b)], M[np.ix_(i, i)]
    psi = -scipy.linalg.solve(Kii, Kib, assume_a="pos")
    w2, phi = scipy.linalg.eigh(Kii, Mii)
    hz = np.sqrt(np.maximum(w2, 0.0)) / (2.0 * np.pi)
    keep = np.ones(hz.size, bool) if cutoff_hz is None else hz < cutoff_hz
    phi, hz = phi[:, keep], hz[keep]
    T = np.zeros((n, b.size + phi.shape[1]))
    T[b, np.arange(b.size)] = 1.0
    T[np.ix_(i, np.arange(b.size))] = psi
    T[np.ix_(i, b.size + np.arange(phi.shape[1]))] = phi

    def sym(A):
        A = T.T @ A @ T
        return 0.5 * (A + A.T)
    n_modal = 0 if shares is None else shares.shape[0]
    # (bending, torsion, axial) of a ring DOF [u_x, u_y, u_z, θ_x, θ_y, θ_z]; the old modal coordinates' shares
    ring_kind = np.array([[1, 0, 0], [1, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    kinds = np.vstack([np.tile(ring_kind, ((n - n_modal) // 6, 1))] + ([shares] if n_modal else []))
    weight = phi ** 2 * np.diag(Mii)[:, None]
    new_shares = (weight.T @ kinds[i]) / np.maximum(weight.sum(axis=0), 1e-300)[:, None]
    return T, sym(K), sym(M), sym(D), hz, new_shares


def _rounded(values):
    return None if values is None else [round(float(f), 1) for f in values]


def resolve_max_mesh_dof(value: int | None = None) -> int:
    """The mesh-size limit [DOF]: ``value`` if given, else ``$FLEXGEAR_MAX_MESH_DOF``,
    else :data:`DEFAULT_MAX_MESH_DOF`. ValueError unless a positive whole number."""
    origin = "max_mesh_dof"
    if value is None:
        text = os.environ.get(MAX_MESH_DOF_ENV, "").strip()
        if not text:
            return DEFAULT_MAX_MESH_DOF
        origin = f"environment variable {MAX_MESH_DOF_ENV}"
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"{origin}={text!r} is not a number of DOF") from None
    v = float(value)
    if not (math.isfinite(v) and v >= 1 and v == int(v)):
        raise ValueError(f"{origin} must be a positive whole number of DOF, got {value!r}")
    return int(v)


def _fmt(x: float) -> str:
    return f"{x:,.0f}" if math.isfinite(x) else "an unbounded number of"


_SIZE_ORIGIN = {"solver": "solver.mesh_size_mm", "builder": "the builder's mesh_size",
                "default": "default: a quarter of the smallest outer diameter"}


def _too_large(est, limit: int, size_origin: str) -> str:
    """The reason of the CaseError for an estimated mesh above the limit."""
    return (f"the shaft's Tet10 mesh at element size {est.mesh_size * 1e3:.4g} mm ({_SIZE_ORIGIN[size_origin]}) "
            f"would have about {_fmt(est.n_dofs)} DOF and need about {est.memory_bytes / 2 ** 30:.3g} GiB of "
            f"memory to build and reduce, above the limit of {limit:,} DOF. Check the geometry's units, choose "
            f"a coarser solver.mesh_size_mm, or raise the limit with the environment variable "
            f"{MAX_MESH_DOF_ENV} or ModalBuilder(max_mesh_dof=...)")


def check_shaft_meshes(case: Case, mesh_size: float | None, limit: int, size_origin: str) -> None:
    """Raise :class:`CaseError` before any meshing if a shaft's Tet10 mesh cannot be made.

    For every shaft, with its interface rings (:meth:`ModalShafts.rings`) and
    the element size ``mesh_size`` [m] (None: a quarter of its smallest outer
    diameter, :func:`~flexgear.fe.shaft_mesh.default_mesh_size`): the geometry
    must be one gmsh can mesh (:func:`~flexgear.fe.shaft_mesh.scale_problem`)
    and the estimated mesh (:func:`~flexgear.fe.shaft_mesh.estimate_mesh`,
    within 0.93 … 1.12 of real meshes) at most ``limit`` DOF. ``size_origin``
    says where ``mesh_size`` came from: ``"solver"`` (the case's
    ``solver.mesh_size_mm``, then named as the field at fault), ``"builder"``
    (a builder argument) or ``"default"``. The field is the shaft's
    (``shaft[0] (input).sections``) otherwise. Cheap: no gmsh, no matrices.
    """
    from flexgear.fe.shaft_mesh import default_mesh_size, estimate_mesh, scale_problem

    src = case.source or "<case>"
    rings = ModalShafts(cache_dir=None)
    for i, shaft in enumerate(case.gearbox.shafts):
        label = f"shaft[{i}] ({shaft.name})"
        fields = {"sections": f"{label}.sections", "position": f"{label}.position_mm",
                  "start": f"{label}.start_mm",
                  "mesh_size": "solver.mesh_size_mm" if size_origin == "solver" else f"{label}.sections"}

        def fail(what: str, reason: str):
            who = "" if fields[what].startswith(label) else f"{label}: "  # name the shaft once
            raise CaseError(src, fields[what], who + reason)

        problem = scale_problem(shaft, mesh_size)
        if problem is not None:
            fail(problem[0], f"{problem[1]}; the modal model cannot mesh this shaft")
        try:
            ties = plan_ties(case, shaft, rings.rings(case, shaft),
                             mesh_size if mesh_size is not None else default_mesh_size(shaft))
            est = estimate_mesh(shaft, mesh_stations({f"s{k}": t.z for k, t in enumerate(ties)}, ties), mesh_size,
                                seat_planes(ties))
        except ValueError as exc:
            fail("sections", str(exc))
        if not est.n_dofs <= limit:
            fail("mesh_size", _too_large(est, limit, size_origin))


# --------------------------------------------------------------------------- #
# How each station is tied to the mesh
# --------------------------------------------------------------------------- #
#: Seat width of a bearing without ``width_mm`` and of a disc, as a fraction of the
#: shaft's outer diameter there: rolling bearings of the light (02) and medium (03)
#: series are 0.45–0.9 bores wide (ISO 15:2017 boundary dimensions: 6208 40 × 18 mm,
#: 6305 25 × 17 mm, NU 2204 20 × 18 mm, 3207 35 × 27 mm).
DEFAULT_SEAT_FRACTION = 0.5
#: A seat edge this close to a plane the mesh has anyway (station, section change,
#: another seat's edge), in element sizes, is moved onto it: no sliver layers of
#: elements; the seat changes by at most a quarter element, which vanishes with h.
SNAP_FRACTION = 0.25

RIGID, SPRING, BARE = "rigid", "spring", "bare"


@dataclass(frozen=True)
class StationTie:
    """How one station's 6-DOF master is tied to its shaft's Tet10 mesh.

    z : the station [m]; kind : "rbe2" or "rbe3" (fe/craig_bampton.Interface);
    region : "end" (the end face in the plane z), "seat" (the outer surface
    z0 … z1 [m]), "section" (the cross-section in the plane z) or "ring" (the
    outer circle in the plane z); carries : what acts on the station
    ("rigid": a body is fixed to it, "spring": only springs act on it, "bare").
    """

    z: float
    kind: str
    region: str
    z0: float
    z1: float
    carries: str

    def as_dict(self) -> dict:
        return {"z_m": self.z, "tie": self.kind, "region": self.region, "z0_m": self.z0, "z1_m": self.z1,
                "carries": self.carries}


def _attachments(case: Case, shaft: Shaft, rings: list[float]) -> list[list[tuple[str, tuple | None]]]:
    """Per ring: (what, seat) of everything that acts on it — what is RIGID (fixed
    gear, disc, engine / load inertia) or SPRING (bearing, loose gear on its
    bushing); seat is (z0, z1) [m] or None (at the shaft's end: its end face)."""
    gb, man = case.gearbox, case.manoeuvre
    out: list[list] = [[] for _ in rings]

    def seat(z, width):
        return (z - 0.5 * width, z + 0.5 * width)

    def default_width(z):
        return DEFAULT_SEAT_FRACTION * shaft.section_at(z).outer_diameter

    for g in gb.gears_on(shaft.name):
        out[nearest(rings, g.z_position)].append((RIGID if g.mount == "fixed" else SPRING,
                                                  seat(g.z_position, g.face_width)))
    for d in gb.discs_on(shaft.name):
        out[nearest(rings, d.z_position)].append((RIGID, seat(d.z_position, default_width(d.z_position))))
    for b in gb.bearings_on(shaft.name):
        w = b.width if b.width is not None else default_width(b.z_position)
        out[nearest(rings, b.z_position)].append((SPRING, seat(b.z_position, w)))
    engine = man.engine
    if engine is not None and engine.shaft == shaft.name and engine.inertia > 0.0:
        out[nearest(rings, shaft.start)].append((RIGID, None))
    if man.load is not None and man.load.shaft == shaft.name and man.load.inertia > 0.0:
        out[nearest(rings, shaft.end)].append((RIGID, None))
    return out


def plan_ties(case: Case, shaft: Shaft, rings: list[float], mesh_size: float,
              spring_region: str = "seat", bare_region: str = "section") -> tuple[StationTie, ...]:
    """The tie of every ring (see the module docstring).

    Region: at a shaft end the end face; else the seats of what the station
    carries (the rigid bodies' seats if it carries one: a fixed gear's face width,
    a disc's default seat; else the bearings' and loose gears' seats), clipped to
    the shaft and, where two stations' seats would overlap or reach another
    station, to half-way between the stations; each edge then moves onto a plane
    of the mesh within :data:`SNAP_FRACTION` elements (if the seat keeps half its
    width); a bare station (extra station, engine / load end without inertia)
    inside the span: the cross-section in its plane. Kind: RBE2 for a rigid body
    on an end face, RBE3 for everything else. ``spring_region`` / ``bare_region``
    = "ring" tie springs / bare stations to the outer circle instead (RBE2; for
    measurements)."""
    tol = MERGE_TOLERANCE
    parts = _attachments(case, shaft, rings)
    plan = []
    for z, items in zip(rings, parts):
        rigid = [s for what, s in items if what == RIGID]
        carries = RIGID if rigid else (SPRING if items else BARE)
        at_end = abs(z - shaft.start) <= tol or abs(z - shaft.end) <= tol
        seats = [s for s in (rigid if rigid else [s for _, s in items]) if s is not None]
        if at_end:
            region, kind = "end", ("rbe2" if rigid else "rbe3")
        else:
            region, kind = ("seat" if seats else "section"), "rbe3"
            if (carries == SPRING and spring_region == "ring") or (carries == BARE and bare_region == "ring"):
                region = "ring"
        lo, hi = z, z
        if region == "seat":
            lo = max(min(s[0] for s in seats), shaft.start)
            hi = min(max(s[1] for s in seats), shaft.end)
        plan.append([z, kind, region, lo, hi, carries])
    for left, right in zip(plan[:-1], plan[1:]):  # no overlap, no seat over another station
        mid = 0.5 * (left[0] + right[0])
        if left[4] > right[3] or left[4] >= right[0] or right[3] <= left[0]:
            left[4], right[3] = (min(left[4], mid) if left[2] == "seat" else left[4],
                                 max(right[3], mid) if right[2] == "seat" else right[3])
    planes = [float(z) for z in rings] + [float(z) for z in np.cumsum([shaft.start] + [s.length for s in shaft.sections])]
    ties = []
    for z, kind, region, lo, hi, carries in plan:
        if region == "seat":
            width = hi - lo
            snapped = []
            for e in (lo, hi):
                p = min(planes, key=lambda q: abs(q - e))
                if abs(p - e) <= SNAP_FRACTION * mesh_size and abs(p - z) > tol:
                    e = p
                snapped.append(e)
            if snapped[1] - snapped[0] >= 0.5 * width and snapped[0] < z < snapped[1]:
                lo, hi = snapped
            planes += [lo, hi]
        ties.append(StationTie(float(z), kind, region, float(lo), float(hi), carries))
    return tuple(ties)


def seat_planes(ties) -> list[float]:
    """The seat edges, as planes for the mesh (a seat that ends mid-element would
    follow the element faces: measured on the geared chain, ±0.4 % scatter from
    h = 15 to 7.5 mm instead of a steady 0.17 % convergence)."""
    return sorted({z for t in ties if t.region == "seat" for z in (t.z0, t.z1)})


def mesh_stations(names: dict, ties) -> dict:
    """The stations that need a plane of their own in the mesh (section and ring ties)."""
    return {n: t.z for n, t in zip(names, ties) if t.region in ("section", "ring")}


def station_centres(shaft: Shaft, names: dict) -> dict:
    """name -> (3,) station point on the shaft's axis [m]."""
    x0, y0 = (float(c) for c in shaft.position)
    return {n: np.array([x0, y0, float(z)]) for n, z in names.items()}


def tie_interfaces(mesh, shaft: Shaft, names: list[str], ties) -> dict:
    """name -> fe/craig_bampton.Interface of every station (RBE2 sets claim their
    nodes first; a node already claimed is left out of a later set)."""
    from flexgear.fe.craig_bampton import Interface
    from flexgear.fe.shaft_mesh import end_face_nodes, seat_nodes, section_nodes

    sets = {}
    for name, t in zip(names, ties):
        if t.region == "end":
            sets[name] = end_face_nodes(mesh, shaft, t.z)
        elif t.region == "seat":
            sets[name] = seat_nodes(mesh, shaft, t.z0, t.z1)
        elif t.region == "section":
            sets[name] = section_nodes(mesh, shaft, t.z)
        else:
            sets[name] = None
    claimed = np.zeros(mesh.n_nodes, dtype=bool)
    out = {}
    order = sorted(range(len(names)), key=lambda i: (ties[i].kind != "rbe2", i))
    for i in order:
        name, t = names[i], ties[i]
        if sets[name] is None:  # the circle, as an RBE2 ring
            nodes = np.asarray(mesh.rings[name])
            weights = np.ones(nodes.size)
        elif t.kind == "rbe2":
            nodes, weights = sets[name].nodes, sets[name].weights
        else:
            nodes, weights = sets[name].weighted
        keep = ~claimed[nodes]
        nodes, weights = nodes[keep], weights[keep]
        claimed[nodes] = True
        out[name] = Interface(nodes, "rbe2" if sets[name] is None else t.kind, weights if t.kind == "rbe3" else None)
    return {n: out[n] for n in names}


# --------------------------------------------------------------------------- #
# Section cuts
# --------------------------------------------------------------------------- #
def cut_rows(mesh, shaft: Shaft, z: float) -> np.ndarray:
    """(6, 3 n_nodes) G: the internal force resultants [F_x, F_y, F_z, M_x, M_y,
    M_z] [N, N·m] that the part of ``shaft`` beyond the cut z [m] exerts on the
    part before it, about the point of the axis at z, = G @ u (u the nodal
    displacements of ``mesh``, interleaved x, y, z).

    The elements whose centroid lies before z are the part before the cut; the
    nodes they share with the others are the cut surface (the plane z when z is
    a plane of the mesh, else the element faces next to it: the mesh does not
    change with the sections). On a node of the cut the part beyond acts with the
    elastic force of the elements before it, f = K_before u (element nodal
    forces, Cook, Malkus, Plesha & Witt, "Concepts and Applications of Finite
    Element Analysis", 4th ed., 2002; summed over a cut they are the free-body
    load of the part, the grid point force balance of MSC Nastran's GPFORCE,
    MSC Nastran Quick Reference Guide), and the resultant is Σ f, Σ r × f
    (fe/craig_bampton.resultant_rows). A rigid motion is in the null space of
    K_before, so K_before u summed over all its nodes vanishes, and on a node
    that only elements before the cut touch K_before u is that node's load: the
    cut's resultant is the load on the nodes before the cut surface with the
    other sign — the statics of that free body, exact on any mesh and whether
    the cut surface is a plane or not (measured: ≤ 3e-13 of the load,
    tests/builders/test_sections_modal.py). Loads on the cut surface's own nodes
    count to the part beyond, as the equivalent model counts a load at z: a cut
    through a seat (or on a seat's edge) has the share of the seat's traction on
    the nodes before it. Only the elastic force: the material damping stress
    β K u̇ and the inertia of the cut surface's nodes are left out, as the
    equivalent model's section map leaves them out. With no element before z
    (z at the start) the cut is the start face, G = −(its nodes' rows of K u);
    with every element before z, the end face, G = its nodes' rows."""
    from dataclasses import replace

    from flexgear.fe.assembly import tet10_matrices
    from flexgear.fe.craig_bampton import resultant_rows
    from flexgear.fe.shaft_mesh import end_face_nodes

    elements = np.asarray(mesh.elements)
    before = mesh.nodes[elements[:, :4], 2].mean(axis=1) < z
    if before.all() or not before.any():
        nodes = end_face_nodes(mesh, shaft, shaft.end if before.all() else shaft.start).nodes
        sign = 1.0 if before.all() else -1.0
    else:
        of_before, of_beyond = np.zeros(mesh.n_nodes, bool), np.zeros(mesh.n_nodes, bool)
        of_before[elements[before]] = True
        of_beyond[elements[~before]] = True
        nodes, sign = np.flatnonzero(of_before & of_beyond), 1.0
    on_cut = np.zeros(mesh.n_nodes, bool)
    on_cut[nodes] = True
    side = (before if sign > 0.0 else ~before) & on_cut[elements].any(axis=1)  # the layer that touches the cut
    mat = shaft.material
    K, _ = tet10_matrices(replace(mesh, elements=elements[side]), mat.youngs_modulus, mat.poisson_ratio,
                          mat.density)
    dofs = (3 * nodes[:, None] + np.arange(3)).ravel()
    centre = np.array([*shaft.position, z], dtype=float)
    S = resultant_rows(mesh.nodes[nodes] - centre)
    return sign * np.asarray((K[dofs].T @ S.T).T)


class ModalShafts:
    """Shaft discretization of the modal model (see module docstring)."""

    def __init__(self, n_modes: int = DEFAULT_MODES, mesh_size: float | None = None,
                 cache_dir: str | Path | None = DEFAULT_CACHE, cutoff_hz: float | None = None,
                 spring_region: str = "seat", bare_region: str = "section"):
        self.n_modes = int(n_modes)
        self.spring_region, self.bare_region = spring_region, bare_region
        self.mesh_size = mesh_size
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        self.cutoff_hz = cutoff_hz
        self.kept_hz: dict[str, np.ndarray] = {}  # per shaft, with a cutoff: frequencies of the kept modes
        self._bases: dict = {}
        self._sections: dict = {}  # section-map key -> (6, basis DOFs) map, this process

    def rings(self, case: Case, shaft: Shaft) -> list[float]:
        """Ring positions of the Craig-Bampton basis: the equivalent model's
        stations (gear seats, engine / load end, extra stations) and the bearings."""
        zs = SegmentedShafts().stations(case, shaft)
        zs += [b.z_position for b in case.gearbox.bearings_on(shaft.name)]
        out: list[float] = []
        for z in sorted(zs):
            if not out or z - out[-1] > MERGE_TOLERANCE:
                out.append(float(z))
        return out

    def stations(self, case: Case, shaft: Shaft) -> list[float]:
        """The station nodes: every ring; with a cutoff, the rings that carry only a
        bearing are condensed into the superelement (:func:`condense_rings`)."""
        rings = self.rings(case, shaft)
        if self.cutoff_hz is None:
            return rings
        keep = SegmentedShafts().stations(case, shaft)
        return [rings[nearest(rings, z)] for z in keep]

    def lumps(self, case: Case, shaft: Shaft, stations: list[float]) -> list[Lump]:
        """The shaft's inertia is in the reduced mass matrix: stations carry only
        their fixed gears."""
        parts = [[Lump(0.0, z, 0.0, 0.0)] for z in stations]
        for lump in station_attachments(case, shaft):  # fixed gears, discs, end inertias
            parts[nearest(stations, lump.com_z)].append(lump)
        return [Lump.combine(p) for p in parts]

    def ties(self, case: Case, shaft: Shaft) -> tuple[StationTie, ...]:
        """The tie of every ring (:func:`plan_ties`)."""
        from flexgear.fe.shaft_mesh import default_mesh_size

        h = self.mesh_size if self.mesh_size is not None else default_mesh_size(shaft)
        return plan_ties(case, shaft, self.rings(case, shaft), h, self.spring_region, self.bare_region)

    def basis(self, shaft: Shaft, ties: tuple[StationTie, ...]):
        """The (cached) ModalBasis of the shaft with its stations tied as ``ties``.

        The mesh is always obtained first (from its cache, checked, or gmsh),
        and the basis file is keyed by the mesh's content hash with the
        material and mode counts: a damaged mesh file is noticed and rebuilt
        even while its basis file is intact, and a mesh that comes out
        different (edited file, other gmsh) never reuses the old basis.
        """
        from flexgear.fe.craig_bampton import cached_basis, make_key
        from flexgear.fe.shaft_mesh import mesh_key

        _, planar, planes, inputs = self._inputs(shaft, ties)
        memo = make_key(mesh_key(shaft, planar, self.mesh_size, planes), *inputs)  # this process only
        if memo in self._bases:
            return self._bases[memo]
        mesh = self._mesh(shaft, ties)
        key = make_key(_BASIS_KEY, mesh.content_hash, *inputs)

        def build():
            return self._reduce(mesh, shaft, ties, key)

        if self.cache_dir is None:
            basis = build()
        else:
            basis = cached_basis(self.cache_dir / f"basis_{key[:24]}.npz", key, build)
        self._bases[memo] = basis
        return basis

    def _inputs(self, shaft: Shaft, ties: tuple[StationTie, ...]):
        """(station names -> z, the stations with a plane of their own, the seat
        planes, what the basis depends on besides the mesh)."""
        names = {f"s{i}": t.z for i, t in enumerate(ties)}
        mat = shaft.material
        inputs = (mat.youngs_modulus, mat.poisson_ratio, mat.density, self.n_modes, "check", N_CHECK,
                  [t.as_dict() for t in ties], "groups", GROUP_RTOL)
        return names, mesh_stations(names, ties), seat_planes(ties), inputs

    def _mesh(self, shaft: Shaft, ties: tuple[StationTie, ...]):
        """The shaft's Tet10 mesh (fe/shaft_mesh.mesh_shaft, cached)."""
        from flexgear.fe.shaft_mesh import mesh_shaft

        _, planar, planes, _ = self._inputs(shaft, ties)
        return mesh_shaft(shaft, planar, self.mesh_size,
                          cache_dir=self.cache_dir / "meshes" if self.cache_dir else None, planes=planes)

    def _reduce(self, mesh, shaft: Shaft, ties: tuple[StationTie, ...], key: str, shapes: bool = False):
        """The Craig-Bampton reduction of ``mesh`` with the stations tied as ``ties``
        (fe/craig_bampton.reduce_with_interfaces); ``shapes``: (basis, nodal
        shapes), without the check frequencies."""
        from flexgear.fe.assembly import tet10_matrices
        from flexgear.fe.craig_bampton import reduce_with_interfaces

        names = self._inputs(shaft, ties)[0]
        mat = shaft.material
        K, M = tet10_matrices(mesh, mat.youngs_modulus, mat.poisson_ratio, mat.density)
        interfaces = tie_interfaces(mesh, shaft, list(names), ties)
        return reduce_with_interfaces(K, M, mesh.nodes, interfaces, station_centres(shaft, names), self.n_modes,
                                      source_key=key, n_check=0 if shapes else N_CHECK, group_rtol=GROUP_RTOL,
                                      return_shapes=shapes)

    def nodal_shapes(self, shaft: Shaft, ties: tuple[StationTie, ...]):
        """(mesh, Φ): the shaft's Tet10 mesh and its basis (:meth:`basis`) as nodal
        displacements, u = Φ x (3 n_nodes × basis.n_dofs; x the basis coordinates:
        Craig & Bampton, "Coupling of substructures for dynamic analyses", AIAA J.
        6, 1968).

        The basis cache holds the reduced matrices only, so the reduction is run
        again (about as long as building the basis) and checked against the basis
        in use: fixed-interface modes whose mass coupling to the masters has the
        other sign are flipped (an eigenvector's sign is arbitrary), then the
        reduced M and K must agree to :data:`SHAPES_RTOL`; else ValueError (a basis
        cache of another mesh or solver: delete it)."""
        basis = self.basis(shaft, ties)
        mesh = self._mesh(shaft, ties)
        new, shapes = self._reduce(mesh, shaft, ties, basis.source_key, shapes=True)
        if new.n_dofs != basis.n_dofs:
            raise ValueError(f"shaft {shaft.name!r}: the recomputed basis has {new.n_dofs} coordinates, the one in "
                             f"use {basis.n_dofs}: delete the cache folder ({self.cache_dir})")
        m = 6 * basis.n_rings
        flip = np.ones(new.n_dofs)
        flip[m:] = np.where(np.einsum("ij,ij->j", new.M[:m, m:], basis.M[:m, m:]) < 0.0, -1.0, 1.0)
        for what, A, ref in (("mass", new.M, basis.M), ("stiffness", new.K, basis.K)):
            err = float(np.max(np.abs(A * np.outer(flip, flip) - ref)) / max(np.max(np.abs(ref)), 1e-300))
            if not err <= SHAPES_RTOL:
                raise ValueError(f"shaft {shaft.name!r}: the recomputed Craig-Bampton {what} matrix differs from "
                                 f"the one in use by {err:.2e} (relative): delete the cache folder ({self.cache_dir})")
        return mesh, shapes * flip

    def stiffness(self, case: Case, shaft: Shaft, stations: list[float],
                  grounded: frozenset[str] | None = None) -> ShaftStiffness:
        """Reduced K (spin projected out), M, D = βK over the rings and modal
        coordinates, bearings added on their rings; with a cutoff, then
        :func:`condense_rings` to ``stations`` + the modes below the cutoff
        (bearing maps then span the modal coordinates too)."""
        return self._superelement(case, shaft, stations, grounded)[0]

    def _superelement(self, case: Case, shaft: Shaft, stations: list[float],
                      grounded: frozenset[str] | None) -> tuple[ShaftStiffness, np.ndarray | None]:
        """(:meth:`stiffness`, T): T maps the superelement's coordinates to the
        basis's, x_basis = T x (:func:`condense_rings`; None without a cutoff: the same)."""
        rings = self.rings(case, shaft)
        basis = self.basis(shaft, self.ties(case, shaft))
        n = len(rings)
        K = project_out_spin(np.array(basis.K, dtype=float), n)
        M = np.array(basis.M, dtype=float)
        D = shaft.damping_beta * K
        maps = {}
        for b in case.gearbox.bearings_on(shaft.name):
            i = nearest(rings, b.z_position)
            m = np.zeros((6, K.shape[0]))
            m[:, 6 * i:6 * i + 6] = np.eye(6)
            maps[b.name] = m
            if not is_grounded(b, grounded):  # on another support: coupled by the assembly on its ring
                continue
            k, c = bearing_stiffness(b)
            dofs = np.arange(6 * i, 6 * i + 6)
            K[np.ix_(dofs, dofs)] += k
            D[np.ix_(dofs, dofs)] += c
        if self.cutoff_hz is None:
            return ShaftStiffness(K, D, {k: m[:, :6 * n] for k, m in maps.items()}, M=M, n_modal=basis.n_modes,
                                  modal_shares=basis.mode_shares), None
        kept = [nearest(rings, z) for z in stations]
        boundary = np.concatenate([np.arange(6 * r, 6 * r + 6) for r in kept])
        T, K, M, D, hz, shares = condense_rings(K, M, D, boundary, self.cutoff_hz, basis.mode_shares)
        self.kept_hz[shaft.name] = hz
        return ShaftStiffness(K, D, {k: m @ T for k, m in maps.items()}, M=M, n_modal=hz.size,
                              modal_shares=shares), T

    def section_map(self, case: Case, shaft: Shaft, stations: list[float], z: float,
                    grounded: frozenset[str] | None = None) -> np.ndarray:
        """(6, 6 n_stations + n_modal) matrix R: the internal force resultants at the
        cut z, [F_x, F_y, F_z, M_x, M_y, M_z] [N, N·m] that the part of the shaft
        beyond z exerts on the part before it (about the point of the axis at z),
        = R @ [station coordinates; modal coordinates] of the superelement (the
        coordinates of :meth:`stiffness`). R = G Φ T P: the cut's rows G
        (:func:`cut_rows`: the elastic forces of the elements before the cut on the
        nodes of the cut surface), the nodal shapes Φ (:meth:`nodal_shapes`), the
        condensation T of a cutoff and the spin projector P (:func:`spin_projector`:
        a common spin of the stations gives no resultant, however large the angle;
        any rigid motion is in the null space of G up to round-off). Cached in
        ``cache_dir`` (``section_<key>.npz``, key: the basis and z), computed for
        every section of ``case`` on the shaft at once (one reduction)."""
        ties = self.ties(case, shaft)
        zs = [z] + [s.z_position for s in case.gearbox.sections if s.shaft == shaft.name]
        R = self._basis_section_maps(shaft, ties, zs)[float(z)]
        _, T = self._superelement(case, shaft, stations, grounded)
        if T is not None:
            R = R @ T
        return R @ spin_projector(R.shape[1], len(stations))

    def _basis_section_maps(self, shaft: Shaft, ties: tuple[StationTie, ...], zs) -> dict[float, np.ndarray]:
        """z -> (6, basis.n_dofs) G Φ of :meth:`section_map` over the basis
        coordinates, from this process's memo, the cache files, or (all missing
        ones with one :meth:`nodal_shapes`) computed and stored."""
        from flexgear.fe.craig_bampton import cache_file, load_arrays, make_key, save_arrays

        basis = self.basis(shaft, ties)
        out, missing = {}, []
        for z in dict.fromkeys(float(z) for z in zs):
            key = make_key(_SECTION_KEY, basis.source_key, repr(z))
            path = cache_file(self.cache_dir / f"section_{key[:24]}.npz") if self.cache_dir is not None else None
            if key not in self._sections and path is not None:
                data = load_arrays(path, key)
                if data is not None and data.get("R", np.zeros(0)).shape == (6, basis.n_dofs):
                    self._sections[key] = data["R"]
            if key in self._sections:
                out[z] = self._sections[key]
            else:
                missing.append((z, key, path))
        if missing:
            mesh, shapes = self.nodal_shapes(shaft, ties)
            for z, key, path in missing:
                out[z] = self._sections[key] = np.asarray(cut_rows(mesh, shaft, z) @ shapes)
                if path is not None:
                    save_arrays(path, key, {"R": out[z]})
        return out


def mesh_size_and_origin(builder_size: float | None, case: Case) -> tuple[float | None, str]:
    """The element size [m] a modal builder uses (its argument, else the case's
    ``solver.mesh_size_mm``, else None = per-shaft default) and where it came
    from, as :func:`check_shaft_meshes` wants it."""
    if builder_size is not None:
        return builder_size, "builder"
    if case.solver.mesh_size is not None:
        return case.solver.mesh_size, "solver"
    return None, "default"
