"""Turn a Case into an Exudyn system, given a shaft discretization and a contact law.

The rigid and equivalent builders differ only in how a shaft becomes rigid bodies
(its *stations*, their inertias and the stiffness between them) and in the tooth
contact law; everything else — loose gears on bushings, bearings, gear meshes,
engine, load, drag, synchronizers, sensors, channels — is assembled here once.

Conventions: shafts along global z; each station is a ``NodeRigidBodyRxyz`` at
(x, y, z_station) with an ``ObjectRigidBody``; a loose gear is its own node and body
at its seat. All linear springs of a shaft (bearings, bushings of its loose gears,
shaft stiffness) form one constant K, D in one ``ObjectGenericODE2``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

import exudyn
from exudyn.itemInterface import (MarkerNodeCoordinate, NodeGenericODE2, NodePointGround,
                                  ObjectGenericODE2, ObjectRigidBody, SensorNode, SensorObject)

from flexgear.builders.base import Action, BuiltModel
from flexgear.builders.channels import drive_channels, model_channels
from flexgear.builders.shafts.interface import (Lump, ShaftDiscretization, ShaftStiffness,  # noqa: F401 (re-exported)
                                                bearing_stiffness, gear_lump, is_grounded, nearest, rigid_bearings,
                                                station_attachments)
from flexgear.builders.contact import choose_contact_law
from flexgear.builders.parts import drivetrain
from flexgear.builders.parts.nodes import RIGID_BODY, NodeKind
from flexgear.builders.parts.bearing_clearance import CLEARANCE
from flexgear.builders.parts.supports import GROUND, BearingConnection, Support
from flexgear.builders.parts.housing_support import HousingSupport, housing_from_case
from flexgear.model.housing import FE_KINDS, SUPPORT_NAME
from flexgear.builders.parts.gear_mesh import ContactLaw, add_gear_mesh, add_linear_twin
from flexgear.builders.parts.structure import coupling_matrix, gyroscopic_matrix, rigid_body_mass_matrix
from flexgear.errors import CaseError
from flexgear.model.case import Case
from flexgear.model.gearbox import GearMesh, Shaft
from flexgear.model.train import engaged_at_start, initial_speeds, mesh_kinematics, nominal_gear_speed

OVT = exudyn.OutputVariableType


@dataclass
class ShaftHandle:
    """What the assembly keeps of one shaft: its stations [m], their nodes and
    lumps, its loose gears' nodes, and (after the shaft's springs are added) the
    constant K, D, M over ``all_nodes`` = stations, modal node (flexible shafts),
    loose gears, with ``node_kind`` coordinates per body node."""

    shaft: Shaft
    stations: list[float]
    nodes: list[int]
    lumps: list[Lump]
    loose: dict[str, int] = field(default_factory=dict)  # gear name -> node
    # set by _add_shaft_springs: K, D over all_nodes (stations, then loose gears)
    K: np.ndarray | None = None
    D: np.ndarray | None = None
    M: np.ndarray | None = None
    all_nodes: list[int] = field(default_factory=list)
    modal_node: int | None = None  # flexible shafts: the node of the modal coordinates
    modal_shares: np.ndarray | None = None
    bearing_maps: dict[str, np.ndarray] = field(default_factory=dict)
    node_kind: NodeKind = RIGID_BODY
    grounded: frozenset[str] = frozenset()  # bearings whose springs are in K (the discretization's ``grounded``)


@dataclass
class ModelHandles:
    """The built model's own handles (analysis and tests read them).

    shafts : shaft name -> :class:`ShaftHandle`; gear_node : gear name -> the node
    its teeth move with; meshes : the mesh elements (GearMeshHandle); syncs : the
    synchronizer links; node_ref / node_inertia : every body node's reference
    coordinates and :class:`Lump`; ground : the ground node; drive : "clutch" /
    "vehicle" parts; bearings : bearing name -> its BearingConnection; node_kind :
    the body nodes' kind; ffrf : the FFRF bodies (modal model, ffrf formulation).
    """

    shafts: dict[str, ShaftHandle]
    gear_node: dict[str, int]
    meshes: list
    syncs: list
    node_ref: dict[int, np.ndarray]
    node_inertia: dict[int, Lump]
    ground: int
    drive: dict
    bearings: dict[str, BearingConnection]
    node_kind: NodeKind = RIGID_BODY
    ffrf: dict = field(default_factory=dict)


def check_supported(case: Case, model: str) -> None:
    """Features of a valid case that the 3-D models do not simulate yet (CaseError):
    a bearing with radial clearance on a support other than ground."""
    for i, b in enumerate(case.gearbox.bearings):
        if b.radial_clearance > 0.0 and b.support != "ground":
            raise CaseError(case.source or "<case>", f"bearing[{i}] ({b.name}).radial_clearance_mm",
                            f"the {model} model has bearing clearance on ground only, not on support "
                            f"{b.support!r}; set it to 0")


def case_supports(case: Case, kind: NodeKind) -> dict[str, Support]:
    """The supports the case itself defines: its ``[housing]`` as a
    :class:`~flexgear.builders.parts.housing_support.HousingSupport` (a new one per
    build), or — in a model without lateral motion (spin-only nodes, the torsional
    model) — as rigid ground: there the bearings carry nothing dynamically and
    their channels are the quasi-static reactions (builders/torsional.py)."""
    if case.housing is None:
        return {}
    if kind.size < RIGID_BODY.size:
        return {SUPPORT_NAME: GROUND}
    if case.housing.kind in FE_KINDS:
        from flexgear.housing.from_case import box_housing_from_case
        return {SUPPORT_NAME: HousingSupport(box_housing_from_case(case))}
    return {SUPPORT_NAME: HousingSupport(housing_from_case(case))}


def _bearing_support(b, supports: dict[str, Support], kind: NodeKind) -> Support:
    """The support a bearing connects to: a clearance bearing on ground goes through
    the radial dead zone (builders/parts/bearing_clearance.py), except in a model
    without lateral motion (spin-only nodes), where the clearance has no effect."""
    if b.radial_clearance > 0.0 and b.support == "ground" and kind.size > 1:
        return CLEARANCE
    return supports[b.support]


def assemble(case: Case, model: str, discretization: ShaftDiscretization,
             contact_law: Callable[[Case, GearMesh], ContactLaw], linear_twin: bool = False,
             compiled_meshes: bool = True, exact_bodies: bool = False,
             supports: dict[str, Support] | None = None) -> BuiltModel:
    """Build the Exudyn system of ``case`` (see module docstring).

    linear_twin : replace every mesh element by its linear built-in twin (same body
    DOFs; benchmarks only: the mesh channels are then absent).
    compiled_meshes=False: the mesh law as a Python callback (benchmarks only).
    exact_bodies : gears and shaft segments as Exudyn ``ObjectRigidBody`` (full
    nonlinear rigid-body equations; rigid-body nodes only). Default False: each
    body's constant small-tilt mass matrix and its gyroscopic matrix at its initial
    spin go into the shaft's ObjectGenericODE2 (structure.py); the tilts of gearbox
    shafts are ~1e-4 rad, so the two agree to round-off in loaded mesh forces
    (tests/builders/test_bodies.py) at about half the cost (benchmarks/README.md).
    supports : support name -> :class:`~flexgear.builders.parts.supports.Support`
    for the bearings' ``support`` (default: "ground" only).
    """
    gb, man = case.gearbox, case.manoeuvre
    check_supported(case, model)
    kind: NodeKind = getattr(discretization, "node_kind", RIGID_BODY)
    if exact_bodies and kind != RIGID_BODY:
        raise ValueError(f"exact_bodies needs rigid-body nodes; the {model} model's nodes are {kind.name!r}")
    supports = {"ground": GROUND, **case_supports(case, kind), **(supports or {})}
    for b in gb.bearings:
        if b.support not in supports:
            raise CaseError(case.source or "<case>", f"bearing {b.name}.support",
                            f"unknown support {b.support!r}; the {model} model has {sorted(supports)}")
    sc = exudyn.SystemContainer()
    mbs = sc.AddSystem()
    keep: list = []
    ground = mbs.AddNode(NodePointGround())
    ground_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    speeds = shaft_w, gear_w = initial_speeds(case)
    engaged0 = engaged_at_start(case)

    shafts: dict[str, ShaftHandle] = {}
    gear_node: dict[str, int] = {}
    node_ref: dict[int, np.ndarray] = {}
    node_inertia: dict[int, Lump] = {}
    for shaft in gb.shafts:
        stations = discretization.stations(case, shaft)
        lumps = discretization.lumps(case, shaft, stations)
        grounded = frozenset(b.name for b in gb.bearings_on(shaft.name) if _bearing_support(b, supports, kind).grounded)
        stiff = discretization.stiffness(case, shaft, stations, grounded=grounded)
        x, y = shaft.position
        nodes = []
        for z, lump in zip(stations, lumps):
            ref = np.array([x, y, z, 0.0, 0.0, 0.0])
            n = kind.add_node(mbs, ref, shaft_w[shaft.name])
            if exact_bodies and lump.mass > 0.0:
                _add_body(mbs, n, lump, z)
            nodes.append(n)
            node_ref[n] = ref
            node_inertia[n] = lump
        sn = ShaftHandle(shaft, stations, nodes, lumps, node_kind=kind, grounded=grounded)
        if stiff.n_modal:
            sn.modal_node = int(mbs.AddNode(NodeGenericODE2(
                name=f"{shaft.name}_modal", numberOfODE2Coordinates=stiff.n_modal,
                referenceCoordinates=[0.0] * stiff.n_modal, initialCoordinates=[0.0] * stiff.n_modal,
                initialCoordinates_t=[0.0] * stiff.n_modal)))
        for g in gb.gears_on(shaft.name):
            if g.mount == "fixed":
                gear_node[g.name] = nodes[nearest(stations, g.z_position)]
                continue
            ref = np.array([x, y, g.z_position, 0.0, 0.0, 0.0])
            n = kind.add_node(mbs, ref, gear_w[g.name])
            if exact_bodies:
                _add_body(mbs, n, gear_lump(g), g.z_position)
            sn.loose[g.name] = n
            gear_node[g.name] = n
            node_ref[n] = ref
            node_inertia[n] = gear_lump(g)
        shafts[shaft.name] = sn
        hook = getattr(discretization, "add_shaft_objects", None)
        if hook is not None:  # e.g. a floating-frame FE body tied to the station nodes
            keep.append(hook(mbs, case, shaft, stations, nodes, shaft_w[shaft.name]))
        spins = [shaft_w[shaft.name]] * len(nodes) + [gear_w[g] for g in sn.loose]
        _add_shaft_springs(mbs, case, sn, stiff, None if exact_bodies else spins)

    bearings: dict[str, BearingConnection] = {}
    used: dict[int, Support] = {}  # the supports this system's bearings connect to
    for b in gb.bearings:
        sn = shafts[b.shaft]
        m = sn.bearing_maps[b.name]
        shaft_nodes = list(sn.nodes) + ([sn.modal_node] if m.shape[1] > kind.size * len(sn.nodes) else [])
        k, c = bearing_stiffness(b)
        support = _bearing_support(b, supports, kind)
        used[id(support)] = support
        bearings[b.name] = support.connect(mbs, b, k, c, shaft_nodes, m)
        keep.append(bearings[b.name])

    meshes = []
    add_mesh = getattr(discretization, "add_mesh", add_gear_mesh)  # the mesh element of this discretization
    for mesh in gb.meshes:
        pn, wn = gear_node[mesh.pinion], gear_node[mesh.wheel]
        w_p, w_w = nominal_gear_speed(case, mesh.pinion, speeds), nominal_gear_speed(case, mesh.wheel, speeds)
        kin = mesh_kinematics(case, mesh, node_ref[pn][:3], node_ref[wn][:3], w_p)
        law = choose_contact_law(case, mesh, contact_law)
        if linear_twin:
            k = law.stiffness if law.kind == "linear" else 1.5 * law.stiffness * 1e-5 ** 0.5
            add_linear_twin(mbs, mesh.name, pn, wn, kin, k, law.damping, node_dofs=kind.dofs)
            continue
        v_p = np.zeros(6); v_p[5] = w_p
        v_w = np.zeros(6); v_w[5] = w_w
        h = add_mesh(mbs, mesh.name, pn, wn, kin, law, node_ref[pn], node_ref[wn],
                     pinion_v0=v_p, wheel_v0=v_w, compiled=compiled_meshes, node_dofs=kind.dofs)
        keep.append(h.user_function)
        meshes.append(h)

    # engine at the input shaft's front station, load at the output shaft's rear one
    engine_kind = None
    engine_item = None
    drive: dict = {}  # "clutch": ClutchParts, "vehicle": VehicleParts
    if man.engine is not None:
        engine_node = shafts[man.engine.shaft].nodes[0]
        if man.clutch is not None:
            drive["clutch"], funcs = drivetrain.add_clutch(mbs, ground_marker, engine_node, man.clutch, man.shifts,
                                                           man.engine, shaft_w[man.engine.shaft])
            keep += funcs
            engine_kind = "clutch"
        elif man.engine.mode == "speed" and getattr(discretization, "constraint_free", False):
            # explicit integrators take no prescribed-motion constraint: a driven flywheel
            engine_item, funcs = drivetrain.add_engine_flywheel(mbs, ground_marker, engine_node, man.engine,
                                                                _flywheel_inertia(node_inertia))
            keep += funcs
            engine_kind = "flywheel"
        else:
            engine_item, func, engine_kind = drivetrain.add_engine(mbs, ground_marker, engine_node, man.engine)
            keep.append(func)
    if man.vehicle is not None:
        drive["vehicle"], funcs = drivetrain.add_vehicle(mbs, ground_marker, shafts[man.vehicle.shaft].nodes[-1],
                                                         man.vehicle, shaft_w[man.vehicle.shaft])
        keep += funcs
    if man.load is not None:
        load_sn = shafts[man.load.shaft]
        load_node = load_sn.nodes[-1]
        direction = shaft_w[man.load.shaft] or 1.0
        _, func = drivetrain.add_load_torque(mbs, load_node, man.load.torque, direction,
                                             man.load.ramp_time)
        keep.append(func)

    for drag in man.drags:
        g = gb.gear(drag.gear)
        gn = gear_node[g.name]
        if drag.reference == "ground":
            ref_marker = ground_marker
        else:
            sn = shafts[g.shaft]
            ref_marker = drivetrain.spin_marker(mbs, sn.nodes[nearest(sn.stations, g.z_position)])
        _, func = drivetrain.add_drag(mbs, ref_marker, gn, drag)
        keep.append(func)

    syncs: list[drivetrain.SynchronizerLink] = []
    for sync in gb.synchronizers:
        sn = shafts[sync.shaft]
        for gname in sync.gears:
            g = gb.gear(gname)
            link, func = drivetrain.add_synchronizer(
                mbs, sync.name, gname, sn.nodes[nearest(sn.stations, g.z_position)], gear_node[gname],
                sync.stiffness, sync.damping, gname in engaged0, sync.model, sync.capacity, sync.slip_speed,
                drivetrain.effective_engage_time(sync.engage_time, case.solver.step_size))
            syncs.append(link)
            if func is not None:
                keep.append(func)

    actions = []
    for event in man.shifts:
        if event.time <= 0.0:
            continue
        actions.append(Action(event.time, _shift_action(syncs, set(event.engaged)),
                              label="engage " + (",".join(event.engaged) or "neutral")))

    # sensors: every body node, every mesh's auxiliary node, the drive's rotors, the
    # modal nodes whose coordinates the bearing channels need (rings condensed into
    # the superelement), and whatever node a support asks for
    sensors = {}
    rotors = [p.disc_node if k == "clutch" else p.node for k, p in drive.items()]
    modal_nodes = [sn.modal_node for sn in shafts.values() if sn.modal_node is not None
                   and any(m.shape[1] > kind.size * len(sn.nodes) for m in sn.bearing_maps.values())]
    support_nodes = [n for con in bearings.values() for n in getattr(con, "nodes", ())]
    for n in dict.fromkeys(list(node_ref) + [h.aux_node for h in meshes if h.aux_node is not None] + rotors + modal_nodes + support_nodes):
        sensors[n] = (int(mbs.AddSensor(SensorNode(nodeNumber=n, outputVariableType=OVT.Coordinates,
                                                   storeInternal=True, writeToFile=False))),
                      int(mbs.AddSensor(SensorNode(nodeNumber=n, outputVariableType=OVT.Coordinates_t,
                                                   storeInternal=True, writeToFile=False))))
    extra_sensors = {}
    if engine_kind == "constraint":
        extra_sensors["engine_torque"] = int(mbs.AddSensor(SensorObject(
            objectNumber=engine_item, outputVariableType=OVT.Force, storeInternal=True, writeToFile=False)))

    channels = model_channels(case, shafts, gear_node, meshes, syncs, engine_kind, bearings, kind)
    channels.update(drive_channels(case, drive, kind.spin))
    summaries = {}
    for support in used.values():  # a support's own outputs (a housing's mount forces, its bands, ...)
        hook = getattr(support, "channels", None)
        if hook is not None:
            channels.update(hook())
        hook = getattr(support, "summaries", None)
        if hook is not None:
            summaries.update(hook())
    mbs.Assemble()
    info = {
        "model": model,
        "dof": int(kind.size * len(node_ref)),
        "bodies": len(node_ref),
        "meshes": len(meshes),
        "stations": {name: [round(z, 6) for z in sn.stations] for name, sn in shafts.items()},
        "mesh_laws": {h.name: {"kind": h.law.kind, "stiffness": h.law.stiffness, "damping": h.law.damping,
                               "harmonics": len(h.law.harmonics)} for h in meshes},
        "initial_speeds_rad_s": shaft_w,
        "rotors": len(rotors),  # one-coordinate clutch disc / vehicle (not in "dof")
    }
    if kind != RIGID_BODY:
        info["node_kind"] = kind.name
    for support in used.values():
        hook = getattr(support, "info", None)
        if hook is not None:
            info.update(hook())
    handles = ModelHandles(shafts=shafts, gear_node=gear_node, meshes=meshes, syncs=syncs, node_ref=node_ref,
                           node_inertia=node_inertia, ground=ground, drive=drive, bearings=bearings,
                           node_kind=kind)
    return BuiltModel(model=model, system_container=sc, system=mbs, channels=channels, sensors=sensors,
                      extra_sensors=extra_sensors, actions=tuple(actions), info=info, keep_alive=keep,
                      handles=handles, summaries=summaries)


def _flywheel_inertia(node_inertia) -> float:
    """Polar inertia [kg·m²] of the flywheel that stands for a prescribed engine
    speed in a constraint-free model: 1e6 × the model's whole polar inertia, so the
    reaction torques move it by 1e-6 of what they would move the gearbox."""
    return 1.0e6 * max(sum(l.polar_inertia for l in node_inertia.values()), 1e-9)


def _add_body(mbs, node, lump: Lump, z_node: float) -> None:
    """Exudyn takes the inertia about the body's reference point (the node), not
    about the centre of mass: parallel-axis shift by the axial COM offset."""
    dz = lump.com_z - z_node
    idia = lump.diametral_inertia + lump.mass * dz ** 2
    inertia = [idia, idia, lump.polar_inertia, 0.0, 0.0, 0.0]
    mbs.AddObject(ObjectRigidBody(nodeNumber=node, mass=lump.mass, inertia=inertia,
                                  centerOfMass=[0.0, 0.0, dz]))


def _add_shaft_springs(mbs, case: Case, sn: ShaftHandle, stiff: ShaftStiffness,
                       spins: list[float] | None) -> None:
    """One ObjectGenericODE2 for the shaft: its stiffness (and, for a modal shaft,
    mass) with bearings, its loose gears' bushings, and with ``spins`` (one per
    body node [rad/s]) the bodies' constant mass and gyroscopic matrices (else the
    bodies are separate ObjectRigidBody). Coordinates: [stations, modal
    coordinates (flexible shafts), loose gears], ``sn.node_kind.size`` per body."""
    gb = case.gearbox
    kind = sn.node_kind
    nk = kind.size
    loose = list(sn.loose.items())
    n_shaft = nk * len(sn.nodes) + stiff.n_modal
    size = n_shaft + nk * len(loose)
    K, D, M = np.zeros((size, size)), np.zeros((size, size)), np.zeros((size, size))
    K[:n_shaft, :n_shaft] += stiff.K
    D[:n_shaft, :n_shaft] += stiff.D
    if stiff.M is not None:
        M[:n_shaft, :n_shaft] += stiff.M
    sn.bearing_maps = stiff.bearing_maps
    sn.modal_shares = stiff.modal_shares

    def dofs(i):  # body i: stations first, then loose gears after the modal block
        start = nk * i if i < len(sn.nodes) else n_shaft + nk * (i - len(sn.nodes))
        return np.arange(start, start + nk)

    for j, (gname, _) in enumerate(loose):
        g = gb.gear(gname)
        i = nearest(sn.stations, g.z_position)
        bu = g.bushing
        both = np.concatenate([dofs(i), dofs(len(sn.nodes) + j)])
        dz = g.z_position - sn.stations[i]
        K[np.ix_(both, both)] += kind.block(coupling_matrix(bu.radial_stiffness, bu.axial_stiffness,
                                                            bu.tilt_stiffness, dz, 0.0))
        D[np.ix_(both, both)] += kind.block(coupling_matrix(bu.radial_damping, bu.axial_damping,
                                                            bu.tilt_damping, dz, 0.0))
    if spins is not None:
        lumps = list(sn.lumps) + [gear_lump(gb.gear(gname)) for gname, _ in loose]
        zs = list(sn.stations) + [gb.gear(gname).z_position for gname, _ in loose]
        for i, (lump, z, w) in enumerate(zip(lumps, zs, spins)):
            dz = lump.com_z - z
            d = dofs(i)
            M[np.ix_(d, d)] += kind.block(rigid_body_mass_matrix(
                lump.mass, dz, lump.diametral_inertia + lump.mass * dz ** 2, lump.polar_inertia))
            D[np.ix_(d, d)] += kind.block(gyroscopic_matrix(lump.polar_inertia, w))
    nodes = list(sn.nodes) + ([sn.modal_node] if stiff.n_modal else []) + [n for _, n in loose]
    mbs.AddObject(ObjectGenericODE2(nodeNumbers=nodes, **_matrices(M, K, D)))
    sn.K, sn.D, sn.M, sn.all_nodes = K, D, M, nodes


def _matrices(M: np.ndarray, K: np.ndarray, D: np.ndarray) -> dict:
    """ObjectGenericODE2 matrix arguments: sparse triplets when the matrices are
    mostly zeros, dense otherwise. Measured (three-speed case, µs/step): equivalent
    22 with this rule, 24–30 all sparse, 27–33 all dense; a full Craig-Bampton
    superelement 61 dense against 171 as triplets."""
    import scipy.sparse
    density = max(np.count_nonzero(a) for a in (M, K, D)) / M.size
    if density > 0.25:
        return {"massMatrix": M, "stiffnessMatrix": K, "dampingMatrix": D}
    out = {}
    for key, a in (("massMatrix", M), ("stiffnessMatrix", K), ("dampingMatrix", D)):
        mc = exudyn.MatrixContainer()
        mc.SetWithSparseMatrix(scipy.sparse.csr_matrix(a))
        out[key] = mc
    return out


def _shift_action(syncs, engaged: set[str]):
    def apply(mbs, t):
        for link in syncs:
            link.set_engaged(mbs, t, link.gear in engaged)
    return apply


class LumpedBuilder:
    """A builder made of a shaft discretization and a tooth contact law (the rigid
    and equivalent models); subclasses set ``name``, ``discretization`` and
    ``contact_law``. linear_twin=True replaces every mesh by its linear twin
    (benchmarks only). supports: support name -> Support for bearings whose
    ``support`` is not "ground" (builders/parts/supports.py)."""

    name: str
    discretization: ShaftDiscretization
    contact_law: Callable[[Case, GearMesh], ContactLaw]

    def __init__(self, linear_twin: bool = False, exact_bodies: bool = False,
                 supports: dict[str, Support] | None = None):
        self.linear_twin = linear_twin
        self.exact_bodies = exact_bodies
        self.supports = dict(supports or {})

    def check(self, case: Case) -> None:
        """Raise :class:`CaseError` for what this model cannot simulate (``flexgear
        validate --model`` and ``build`` both call it, so validate catches it first)."""
        check_supported(case, self.name)

    def build(self, case: Case) -> BuiltModel:
        return assemble(case, self.name, self.discretization, self.contact_law,
                        linear_twin=self.linear_twin, exact_bodies=self.exact_bodies,
                        supports=getattr(self, "supports", None))
