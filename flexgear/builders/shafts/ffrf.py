"""Shafts of the modal model, floating-frame formulation (docs/exudyn-notes.md §4, "Two ways
into Exudyn, same basis": ``ObjectFFRFreducedOrder``).

Same mesh, same stations and ties, the same fixed-interface modes and the same
tooth contact as the superelement formulation (builders/modal.py); only the way the
reduced shaft enters Exudyn differs:

* each shaft is one ``ObjectFFRFreducedOrder`` built through Exudyn's FEMinterface
  from the Tet10 nodes and matrices of :func:`flexgear.fe.shaft_mesh.mesh_shaft` /
  :func:`flexgear.fe.assembly.tet10_matrices`, with flexgear's own Craig-Bampton
  basis (:func:`flexgear.fe.craig_bampton.reduce_with_interfaces`, the stations
  tied as :func:`~flexgear.builders.shafts.modal.plan_ties` ties them) as its nodal mode
  shapes: station 0's motion is the floating frame, the other stations' motions
  relative to it are 6 (n_stations − 1) static modes, then the fixed-interface
  modes. Both formulations therefore span the same subspace and their free-free
  frequencies agree to round-off (≤ 4.7e-11 measured, tests/builders/test_ffrf.py).
  Exudyn's ``ComputeHurtyCraigBamptonModes`` is not used: it ties every boundary
  alike (all RBE2 or all RBE3, with its own weights), where the stations here mix
  RBE2 end faces and RBE3 seats, cross-sections and end faces;
* the frame node is a ``NodeRigidBodyRotVecLG`` (``NodeType.RotationRotationVector``,
  Lie-group rotation vector; an Rxyz frame loses angular momentum at speed,
  docs/exudyn-notes.md §4), at station 0 on the axis, starting with the shaft's
  spin about z; stiffness-proportional damping β K on the modal coordinates, β as
  the superelement's;
* every station keeps its ``NodeRigidBodyRxyz`` of builders/assembly.py (gears,
  bearings, engine, load, synchronizers and gear meshes act on it as in every
  other builder) and is tied to the body by an ideal ``ObjectJointGeneric`` (all
  6 axes) between a ``MarkerNodeRigid`` on the node and a
  ``MarkerSuperElementRigid`` on 4 *marker points* of the station
  (:func:`marker_points`: extra FFRF nodes on a circle about the axis, without
  mass or stiffness, whose mode shapes are the rigid motion of the station's
  master). 4 points give the master's motion exactly, for an RBE2 and an RBE3
  station alike (an RBE3's master is an average over hundreds of seat nodes, which
  a marker over the seat would have to repeat at every step); 4 ring nodes of the
  rigid rings used before cost 3.5 ms per step on the loaded pair, 8 / 26 nodes
  5.1 / 10.7 ms.

Ties measured (loaded pair, tests/builders/pair_case.py, 6 ms, mesh force RMS
difference to the superelement model / ms per step): ideal joint 1.4e-4 / 3.2;
``ObjectConnectorRigidBodySpringDamper`` with k = 1e11, 1e12, 1e13 N/m (and
k r² in rotation; hubs of 1e-6) 4.4e-2 / 3.2, 6.4e-3 / 4.6, 4.0e-2 / 6.9 — a
spring adds its compliance (the torsional one matters against the mesh
stiffness) and, stiffer, ill-conditioning and Newton iterations; with 1e-12 hubs
it does not start. The joint is exact, needs no hub mass and is the cheapest:
it is the default (``tie="spring"`` is kept for experiments).

Stations carry their fixed gears plus a *hub*: :data:`HUB_MASS_FRACTION`
(1e-12) of the shaft's mass per station, as a thin ring at the shaft's radius.
The shaft's own inertia is in the FFRF body; the hub is a regulariser only: it
gives a shaft without fixed gears (the output shaft) station inertias for its
polar-inertia-weighted speed channel and keeps the station mass matrix regular
for a spring tie. It moves the free-free frequencies by ≤ 4.7e-11 relative
(measured; the joint runs without it too).

What the FFRF body has that the superelement has not: the shaft's own
gyroscopic and centrifugal terms, no small-tilt assumption, a basis rotating
with the shaft. Its cost: no analytic Jacobian, its mass matrix rebuilt at every
Newton iteration, roughly quadratic in the modal coordinates (38–50 per shaft
here), and ~5 Newton iterations per step instead of ~2.5. Measured (three-speed
case, generalized-alpha, h = 1e-5, with the ring ties used before): 5.3–5.6 ms
per step against 90–155 µs for the superelement (≈ 35–60×); the loaded meshes'
forces agree to 0.3–0.5 % RMS, less than the superelement's own change when h is
halved (1–2.6 %).

Solver settings the FFRF body wants (the runner's are shared and not changed
here): ``timeIntegration.newton.numericalDifferentiation.jacobianConnectorDerivative
= False`` (docs/exudyn-notes.md §4), listed in ``info["simulation_settings"]`` as dotted
paths for the runner to apply (flexgear.simulation.runner.apply_settings). Results do not depend
on it; it saves 3–4 % per step here.

Not supported: ``analysis/modes.py`` builds its matrices from the station
springs and lumps (builders/assembly.py ``_ShaftNodes``), which here hold no
shaft elasticity — use the superelement builder for ``flexgear modes``, or
Exudyn's ``ComputeODE2Eigenvalues`` on the built FFRF system (as the tests do).
Reduced bodies are cached in ``cache_dir`` (``ffrf_<key>.npz``, key: the mesh's
content hash, the ties, material, modes; rebuilt when stale, corrupt or blocked by a
directory, as the superelement's bases): ~10 s to build the three shafts of the
three-speed case, 0.1 s to load. :meth:`FfrfBuilder.check` refuses a mesh that
is too large or cannot be made, as the superelement builder does
(builders/modal.py :func:`~flexgear.builders.shafts.modal.check_shaft_meshes`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexgear.builders.shafts.interface import (
    Lump,
    ShaftStiffness,
    station_attachments,
    nearest,
    rigid_bearings,
)
from flexgear.builders.shafts.modal import DEFAULT_CACHE, DEFAULT_MODES, ModalShafts
from flexgear.model.case import Case
from flexgear.model.gearbox import Shaft


#: Hub mass of a station / mass of the shaft (see module docstring).
HUB_MASS_FRACTION = 1.0e-12
#: The same with spring ties (tie="spring"): their stiff, nearly massless station
#: nodes make Newton fail at t = 0 with 1e-12 (measured); 1e-6 runs.
SPRING_TIE_HUB_MASS_FRACTION = 1.0e-6

#: Settings the FFRF model wants on top of runner.simulation_settings (dotted paths).
FFRF_SIMULATION_SETTINGS = {
    "timeIntegration.newton.numericalDifferentiation.jacobianConnectorDerivative": False,
}

#: Marker points per MarkerSuperElementRigid (see :func:`marker_points`).
MARKER_NODES = 4


def shaft_mass(shaft: Shaft) -> float:
    rho = shaft.material.density
    return sum(rho * math.pi / 4 * (s.outer_diameter ** 2 - s.inner_diameter ** 2) * s.length
               for s in shaft.sections)


def marker_points(centre: np.ndarray, radius: float, count: int = MARKER_NODES) -> np.ndarray:
    """(count, 3) points equally spaced on the circle of ``radius`` [m] about the
    axis (parallel to z) through ``centre`` [m], in its plane: their centroid is
    the centre (to round-off) and they are not collinear. ``count`` even, >= 4.

    They become extra nodes of the FFRF body with no mass or stiffness whose mode
    shapes are the rigid motion of their station's master (:func:`_reduce`): a
    MarkerSuperElementRigid on them gives the master's motion exactly, whatever
    the station's tie (RBE2 or RBE3), at the cost of a 4-node marker.
    """
    if count < 4 or count % 2:
        raise ValueError(f"marker points must be an even count >= 4, got {count!r}")
    a = 2.0 * math.pi * np.arange(count) / count
    c = np.asarray(centre, dtype=float).reshape(3)
    return c + radius * np.c_[np.cos(a), np.sin(a), np.zeros(count)]


@dataclass
class FfrfShaftHandle:
    """Exudyn items of one FFRF shaft (for tests and analysis)."""

    shaft: str
    frame_node: int
    modal_node: int
    body: int
    n_modal: int
    ring_markers: list[int] = field(default_factory=list)
    node_markers: list[int] = field(default_factory=list)
    ties: list[int] = field(default_factory=list)
    fixed_interface_hz: list[float] = field(default_factory=list)


class FfrfShafts(ModalShafts):
    """Shaft discretization of the FFRF formulation (see module docstring).

    tie : "joint" (ideal ObjectJointGeneric, default) or "spring"
    (ObjectConnectorRigidBodySpringDamper of stiffness ``tie_stiffness`` [N/m] in
    translation, ``tie_stiffness`` × r² [N·m/rad] in rotation, r the ring radius,
    damping 1e-5 s × stiffness).
    hub_fraction : hub mass per station / shaft mass; None: HUB_MASS_FRACTION for
    the joint, SPRING_TIE_HUB_MASS_FRACTION for the spring.
    marker_nodes : marker points per MarkerSuperElementRigid (even; 4 is the cheapest).
    """

    def __init__(self, n_modes: int = DEFAULT_MODES, mesh_size: float | None = None,
                 cache_dir: str | Path | None = DEFAULT_CACHE, tie: str = "joint",
                 tie_stiffness: float = 1.0e11, hub_fraction: float | None = None,
                 marker_nodes: int = MARKER_NODES):
        super().__init__(n_modes, mesh_size, cache_dir)
        if tie not in ("joint", "spring"):
            raise ValueError(f"tie must be 'joint' or 'spring', got {tie!r}")
        if hub_fraction is None:
            hub_fraction = HUB_MASS_FRACTION if tie == "joint" else SPRING_TIE_HUB_MASS_FRACTION
        if not hub_fraction >= 0.0:
            raise ValueError(f"hub_fraction must be >= 0, got {hub_fraction!r}")
        if marker_nodes < 4 or marker_nodes % 2:
            raise ValueError(f"marker_nodes must be even and >= 4, got {marker_nodes!r}")
        self.tie, self.tie_stiffness = tie, float(tie_stiffness)
        self.hub_fraction, self.marker_nodes = float(hub_fraction), int(marker_nodes)
        self._cms: dict = {}
        self.handles: dict[str, FfrfShaftHandle] = {}

    # -- the ShaftDiscretization protocol ------------------------------------ #
    def lumps(self, case: Case, shaft: Shaft, stations: list[float]) -> list[Lump]:
        """Fixed gears plus a hub of ``hub_fraction`` × shaft mass per station (a
        thin ring at the shaft's outer radius there): the shaft's inertia is in
        the FFRF body."""
        m_hub = self.hub_fraction * shaft_mass(shaft)
        parts = []
        for z in stations:
            r = 0.5 * shaft.section_at(z).outer_diameter
            parts.append([Lump(m_hub, z, m_hub * r ** 2, 0.5 * m_hub * r ** 2)])
        for lump in station_attachments(case, shaft):  # fixed gears, discs, end inertias
            parts[nearest(stations, lump.com_z)].append(lump)
        return [Lump.combine(p) for p in parts]

    def stiffness(self, case: Case, shaft: Shaft, stations: list[float],
                  grounded: frozenset[str] | None = None) -> ShaftStiffness:
        """Only the bearings (on their station nodes): the shaft's elasticity is
        in the FFRF body."""
        return rigid_bearings(case, shaft, stations, grounded)

    def add_shaft_objects(self, mbs, case: Case, shaft: Shaft, stations: list[float], station_nodes: list[int],
                          spin: float) -> FfrfShaftHandle:
        """The shaft's ObjectFFRFreducedOrder and the ties of its rings to the
        station nodes (module docstring)."""
        from exudyn.itemInterface import (
            MarkerNodeRigid,
            MarkerSuperElementRigid,
            ObjectConnectorRigidBodySpringDamper,
            ObjectJointGeneric,
        )

        rb = self.reduced_body(case, shaft)
        cms, names, origin = rb.cms, rb.names, rb.origin
        added = cms.AddObjectFFRFreducedOrder(
            mbs, positionRef=origin.tolist(), initialVelocity=[0.0, 0.0, 0.0],
            initialAngularVelocity=[0.0, 0.0, float(spin)],
            stiffnessProportionalDamping=shaft.damping_beta, name=f"{shaft.name}_ffrf")
        body = int(added["oFFRFreducedOrder"])
        h = FfrfShaftHandle(shaft.name, int(added["nRigidBody"]), int(added["nGenericODE2"]), body, int(cms.nModes),
                            fixed_interface_hz=[float(f) for f in rb.fixed_interface_hz])
        local = np.asarray(cms.xRef).reshape(-1, 3)
        for i, (name, node) in enumerate(zip(names, station_nodes)):
            centre = np.array([*shaft.position, stations[i]], dtype=float) - origin
            picks = rb.marker_nodes[i]
            offset = centre - local[picks].mean(axis=0)
            m_ring = mbs.AddMarker(MarkerSuperElementRigid(
                bodyNumber=body, meshNodeNumbers=[int(p) for p in picks],
                weightingFactors=[1.0 / len(picks)] * len(picks), offset=offset.tolist()))
            m_node = mbs.AddMarker(MarkerNodeRigid(nodeNumber=node))
            if self.tie == "joint":
                tie = mbs.AddObject(ObjectJointGeneric(markerNumbers=[m_node, m_ring], constrainedAxes=[1] * 6,
                                                       rotationMarker0=np.eye(3), rotationMarker1=np.eye(3)))
            else:
                r = 0.5 * shaft.section_at(stations[i]).outer_diameter
                k = np.diag([self.tie_stiffness] * 3 + [self.tie_stiffness * r ** 2] * 3)
                tie = mbs.AddObject(ObjectConnectorRigidBodySpringDamper(
                    markerNumbers=[m_node, m_ring], stiffness=k, damping=1e-5 * k,
                    rotationMarker0=np.eye(3), rotationMarker1=np.eye(3)))
            h.ring_markers.append(int(m_ring))
            h.node_markers.append(int(m_node))
            h.ties.append(int(tie))
        self.handles[shaft.name] = h
        return h

    # -- the reduced FFRF body ------------------------------------------------ #
    def reduced_body(self, case: Case, shaft: Shaft) -> ReducedBody:
        """The shaft's FFRF data (see :class:`ReducedBody`), kept in memory and in
        ``cache_dir`` (``ffrf_<key>.npz``, key: the mesh's content hash, the ties,
        material, modes; rebuilt when missing, stale, corrupt or blocked by a
        directory)."""
        from flexgear.builders.shafts.modal import GROUP_RTOL, mesh_stations, seat_planes
        from flexgear.fe.craig_bampton import cache_file, load_arrays, make_key, save_arrays
        from flexgear.fe.shaft_mesh import mesh_key, mesh_shaft

        ties = self.ties(case, shaft)
        names = {f"s{i}": t.z for i, t in enumerate(ties)}
        planar, planes = mesh_stations(names, ties), seat_planes(ties)
        mat = shaft.material
        inputs = (mat.youngs_modulus, mat.poisson_ratio, mat.density, self.n_modes, self.marker_nodes,
                  [t.as_dict() for t in ties], "groups", GROUP_RTOL)
        memo = make_key(mesh_key(shaft, planar, self.mesh_size, planes), *inputs)  # this process only
        if memo in self._cms:
            return self._cms[memo]
        mesh = mesh_shaft(shaft, planar, self.mesh_size,
                          cache_dir=self.cache_dir / "meshes" if self.cache_dir else None, planes=planes)
        key = make_key(_CACHE_FORMAT, mesh.content_hash, *inputs)
        path = cache_file(self.cache_dir / f"ffrf_{key[:24]}.npz") if self.cache_dir is not None else None
        data = load_arrays(path, key) if path is not None else None
        if data is None:
            data = _reduce(shaft, mesh, list(names), ties, self.n_modes, self.marker_nodes)
            if path is not None:
                save_arrays(path, key, data)
        first = mesh.n_nodes
        markers = [first + self.marker_nodes * i + np.arange(self.marker_nodes) for i in range(len(names))]
        origin = np.array([*shaft.position, ties[0].z], dtype=float)
        body = ReducedBody(_interface(data), mesh, list(names), origin,
                           np.asarray(data["fixed_interface_hz"], float), markers)
        self._cms[memo] = body
        return body


@dataclass(frozen=True, eq=False)
class ReducedBody:
    """One shaft as Exudyn's ObjectFFRFreducedOrderInterface ``cms`` (nodes relative
    to ``origin``, station 0 on the axis [m]), its FeMesh, station names in
    order, the fixed-interface frequencies [Hz] and, per station, the indices of
    its marker points among the body's nodes (after the mesh's own)."""

    cms: object
    mesh: object
    names: list
    origin: np.ndarray
    fixed_interface_hz: np.ndarray
    marker_nodes: list


_CACHE_FORMAT = "flexgear.ffrf/4"  # 2: keyed by the mesh content hash; 3: flexgear's basis, marker points; 4: fe.craig_bampton.save_arrays files
_ARRAYS = ("modeBasis", "massMatrixReduced", "stiffnessMatrixReduced", "xRef", "inertiaLocal", "Mtt", "totalMass",
           "chiU", "chiUtilde", "mPsiTildePsi", "mPsiTildePsiTilde", "mPhitTPsi", "mPhitTPsiTilde", "mXRefTildePsi",
           "mXRefTildePsiTilde", "infoList", "fixed_interface_hz")


def _reduce(shaft: Shaft, mesh, names: list[str], ties, n_modes: int, marker_nodes: int) -> dict:
    """The constant FFRF matrices (Exudyn's ObjectFFRFreducedOrderInterface) as
    plain arrays, from flexgear's own Craig-Bampton basis of the Tet10 mesh with
    the stations tied as the superelement ties them
    (:func:`~flexgear.builders.shafts.modal.tie_interfaces`,
    :func:`~flexgear.fe.craig_bampton.reduce_with_interfaces`).

    Exudyn's ``ComputeHurtyCraigBamptonModes`` ties every boundary alike (all
    RBE2 or all RBE3, with its own RBE3 weights), so the mode basis is handed to
    Exudyn's ``FEMinterface`` instead: the static modes of stations 1 … n−1 and
    the fixed-interface modes as nodal shapes (station 0's six static modes are
    left out: its motion is the floating frame, as with
    ``excludeRigidBodyMotion``), with ``marker_nodes`` massless marker points per
    station (:func:`marker_points`) whose shapes are the rigid motion of the
    station's master. Nodes are relative to station 0 on the axis."""
    import exudyn
    from exudyn.FEM import FEMinterface, ObjectFFRFreducedOrderInterface
    import scipy.sparse as sp

    from flexgear.builders.shafts.modal import GROUP_RTOL, station_centres, tie_interfaces
    from flexgear.fe.assembly import tet10_matrices
    from flexgear.fe.craig_bampton import _rigid_rows, reduce_with_interfaces

    mat = shaft.material
    K, M = tet10_matrices(mesh, mat.youngs_modulus, mat.poisson_ratio, mat.density)
    centres = station_centres(shaft, dict(zip(names, [t.z for t in ties])))
    basis, shapes = reduce_with_interfaces(K, M, mesh.nodes, tie_interfaces(mesh, shaft, names, ties), centres,
                                           n_modes, group_rtol=GROUP_RTOL, return_shapes=True)
    points, rows = [], []
    for i, (name, t) in enumerate(zip(names, ties)):
        p = marker_points(centres[name], 0.5 * shaft.section_at(t.z).outer_diameter, marker_nodes)
        r = np.zeros((3 * marker_nodes, shapes.shape[1]))
        r[:, 6 * i:6 * i + 6] = _rigid_rows(p - centres[name])
        points.append(p)
        rows.append(r)
    n_extra = 3 * marker_nodes * len(names)
    origin = centres[names[0]]
    fem = FEMinterface()
    fem.nodes = {"Position": np.vstack([mesh.nodes] + points) - origin}
    fem.massMatrix = sp.block_diag([M, sp.csr_matrix((n_extra, n_extra))], format="csr")
    fem.stiffnessMatrix = sp.block_diag([K, sp.csr_matrix((n_extra, n_extra))], format="csr")
    fem.modeBasis = {"matrix": np.vstack([shapes] + rows)[:, 6:], "type": "HurtyCraigBampton"}
    fem.eigenValues = (2.0 * np.pi * np.asarray(basis.fixed_interface_hz)) ** 2
    # no rounding of the reduced matrices (Exudyn's default zeroes entries below 1e-13 of
    # the largest: with unit static modes that drops torsional couplings, 2e-8 in frequency)
    cms = ObjectFFRFreducedOrderInterface(fem, rigidBodyNodeType=exudyn.NodeType.RotationRotationVector,
                                          roundMassMatrix=0.0, roundStiffnessMatrix=0.0)
    d = cms.GetDictionary()
    out = {k: np.asarray(d[k], float) for k in _ARRAYS if k in d}
    out["infoList"] = np.asarray(d["infoList"], np.int64)
    out["fixed_interface_hz"] = np.asarray(basis.fixed_interface_hz, float)
    return out


def _interface(data: dict):
    """ObjectFFRFreducedOrderInterface from the arrays of :func:`_reduce`."""
    import exudyn
    from exudyn.FEM import ObjectFFRFreducedOrderInterface

    d = {k: v for k, v in data.items() if k != "fixed_interface_hz"}
    d.update(trigList=np.zeros((0, 3), int), postProcessingModes={},
             rigidBodyNodeType=str(exudyn.NodeType.RotationRotationVector),
             totalMass=float(np.asarray(data["totalMass"])))
    cms = ObjectFFRFreducedOrderInterface()
    cms.SetWithDictionary(d)
    cms.nModes = int(cms.nModes)
    return cms


