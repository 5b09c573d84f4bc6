"""The gear train as pure data and functions: which gears are engaged at the start,
the speeds that keep every mesh rolling, the kinematics of each mesh, which pairs
rattle.

Every builder, the modal analysis, the bench and the spectrum take these facts from
here (no Exudyn, no builder imports): one definition each.

Units: SI (m, rad, rad/s).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from flexgear.model.gearbox import Gear, GearMesh
from flexgear.physics.gear_geometry import (GearGeometry, base_tangent_point, line_of_action,
                                            working_centre_distance)

__all__ = ["MeshKinematics", "engaged_at_start", "engine_initial_speed", "gear_geometry", "initial_speeds",
           "loaded_meshes", "mesh_kinematics", "nominal_gear_speed", "rattling_pairs",
           "unloaded_pairs"]


def gear_geometry(gear: Gear) -> GearGeometry:
    """The involute geometry of ``gear`` (:class:`~flexgear.physics.gear_geometry.GearGeometry`);
    the same as ``gear.geometry``."""
    return gear.geometry


def engaged_at_start(case) -> frozenset[str]:
    """Loose gears locked to their shafts at t = 0: the first shift event's
    ``engaged`` list when it is at t ≤ 0, else none."""
    shifts = case.manoeuvre.shifts
    return frozenset(shifts[0].engaged) if shifts and shifts[0].time <= 0.0 else frozenset()


def turns_with_shaft(case, gear: Gear) -> bool:
    """A fixed gear, or a loose gear engaged at t = 0."""
    return gear.mount == "fixed" or gear.name in engaged_at_start(case)


def rattling_pairs(case) -> dict[str, str]:
    """mesh name -> its loose gear that is not engaged at t = 0 (the one that rattles)."""
    gb = case.gearbox
    out = {}
    for m in gb.meshes:
        for g in (gb.gear(m.pinion), gb.gear(m.wheel)):
            if not turns_with_shaft(case, g):
                out[m.name] = g.name
    return out


def _shaft_graph(case) -> dict[str, list[tuple[str, str]]]:
    """shaft -> [(neighbour shaft, mesh name)] through meshes whose two gears turn
    with their shafts at t = 0."""
    gb = case.gearbox
    graph: dict[str, list[tuple[str, str]]] = {s.name: [] for s in gb.shafts}
    for m in gb.meshes:
        p, w = gb.gear(m.pinion), gb.gear(m.wheel)
        if turns_with_shaft(case, p) and turns_with_shaft(case, w) and p.shaft != w.shaft:
            graph[p.shaft].append((w.shaft, m.name))
            graph[w.shaft].append((p.shaft, m.name))
    return graph


def unloaded_pairs(case) -> dict[str, str]:
    """mesh name -> the gear that rattles, for every mesh that carries no load at
    t = 0: the pairs of :func:`rattling_pairs` (a loose gear not engaged), and the
    meshes of gears that turn with their shafts but lie off the power path from
    the engine's shaft to the load's (or vehicle's) shaft — with neither a load nor
    a vehicle, every mesh. Of such a pair the gear farther from the engine (in
    meshes, through gears that turn with their shafts) rattles: the driven gear of
    an idling pair (e.g. a free output shaft against its drag, or the final-drive
    pinion of an output shaft that no engaged gear drives)."""
    gb, man = case.gearbox, case.manoeuvre
    out = dict(rattling_pairs(case))
    if man.engine is None:
        return out
    graph = _shaft_graph(case)
    dist = {man.engine.shaft: 0}
    parent: dict[str, tuple[str, str]] = {}
    queue = deque([man.engine.shaft])
    while queue:
        s = queue.popleft()
        for other, mesh in graph[s]:
            if other not in dist:
                dist[other] = dist[s] + 1
                parent[other] = (s, mesh)
                queue.append(other)
    on_path = set()
    s = man.output_shaft  # the load's or the vehicle's shaft (None: neither)
    while s in parent:
        s, mesh = parent[s]
        on_path.add(mesh)
    for m in gb.meshes:
        if m.name in out or m.name in on_path:
            continue
        p, w = gb.gear(m.pinion), gb.gear(m.wheel)
        if not (turns_with_shaft(case, p) and turns_with_shaft(case, w)):
            continue
        dp, dw = dist.get(p.shaft, 10 ** 6), dist.get(w.shaft, 10 ** 6)
        out[m.name] = w.name if dw >= dp else p.name
    return out


def loaded_meshes(case) -> list[GearMesh]:
    """Meshes whose two gears both turn with their shafts at t = 0 (they carry the load)."""
    gb = case.gearbox
    return [m for m in gb.meshes if turns_with_shaft(case, gb.gear(m.pinion)) and
            turns_with_shaft(case, gb.gear(m.wheel))]


def engine_initial_speed(engine) -> float:
    """θ̇(0) = Ω − a/(nΩ) [rad/s] for the speed mode (the derivative of the
    prescribed angle θ_m − a/(nΩ)² sin(nθ_m) at t = 0); Ω for the torque mode."""
    if engine.mode == "speed" and engine.acceleration_amplitude != 0.0:
        return engine.mean_speed - engine.acceleration_amplitude / (engine.order * engine.mean_speed)
    return engine.mean_speed


def initial_speeds(case) -> tuple[dict[str, float], dict[str, float]]:
    """Rigid-body speeds [rad/s] of shafts and gears that keep every mesh rolling:
    from the engine through fixed gears, meshes (ω_w = −ω_p z_p / z_w) and the loose
    gears engaged at t = 0. Parts not reached start at rest."""
    gb, man = case.gearbox, case.manoeuvre
    engaged0 = engaged_at_start(case)
    shaft_w: dict[str, float] = {}
    gear_w: dict[str, float] = {}
    queue = deque()
    if man.engine is not None:
        shaft_w[man.engine.shaft] = engine_initial_speed(man.engine)
        queue.append(("shaft", man.engine.shaft))
    while queue:
        kind, name = queue.popleft()
        if kind == "shaft":
            for g in gb.gears_on(name):
                if (g.mount == "fixed" or g.name in engaged0) and g.name not in gear_w:
                    gear_w[g.name] = shaft_w[name]
                    queue.append(("gear", g.name))
            continue
        g = gb.gear(name)
        if (g.mount == "fixed" or name in engaged0) and g.shaft not in shaft_w:
            shaft_w[g.shaft] = gear_w[name]
            queue.append(("shaft", g.shaft))
        for m in gb.meshes:
            if name in (m.pinion, m.wheel):
                other = m.wheel if name == m.pinion else m.pinion
                if other not in gear_w:
                    gear_w[other] = -gear_w[name] * g.teeth / gb.gear(other).teeth
                    queue.append(("gear", other))
    for s in gb.shafts:
        shaft_w.setdefault(s.name, 0.0)
    for g in gb.gears:
        gear_w.setdefault(g.name, shaft_w[g.shaft] if g.mount == "fixed" else 0.0)
    return shaft_w, gear_w


def nominal_gear_speed(case, gear_name: str, speeds=None) -> float:
    """Initial spin [rad/s] of the body a gear's teeth move with: its own (loose
    gear) or its shaft's (fixed gear). ``speeds``: :func:`initial_speeds` (computed
    when None)."""
    shaft_w, gear_w = speeds if speeds is not None else initial_speeds(case)
    g = case.gearbox.gear(gear_name)
    return gear_w[gear_name] if g.mount == "loose" else shaft_w[g.shaft]


@dataclass(frozen=True)
class MeshKinematics:
    """Lines of action and G rows of both flanks, index 0 drive, 1 coast.

    normals : (2, 3) unit directions of the force on the wheel.
    g_pinion, g_wheel : (2, 6) rows G_i,s = [n_s, r_i,s × n_s] over a rigid-body
    node's coordinates [u_x, u_y, u_z, θ_x, θ_y, θ_z].
    e_c, e_t, e_z : mesh frame for the channels: e_c pinion → wheel centre, e_t the
    direction in which a driving pinion pushes the wheel (= drive_sign · e_z × e_c),
    e_z the global axis.
    drive_sign : +1 if the pinion's nominal spin is about +z (its drive flank then
    carries the load), −1 if about −z (the coast flank of docs/physics.md §4 carries it).
    """

    normals: np.ndarray
    g_pinion: np.ndarray
    g_wheel: np.ndarray
    e_c: np.ndarray
    e_t: np.ndarray
    e_z: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    drive_sign: int = 1


def mesh_kinematics(case, mesh: GearMesh, pinion_origin, wheel_origin,
                    pinion_speed: float = 1.0) -> MeshKinematics:
    """Lines of action and G rows of both flanks (docs/physics.md §4) for gear nodes
    at ``pinion_origin`` / ``wheel_origin`` [m]; ``pinion_speed`` [rad/s] (its sign)
    sets the channels' drive direction."""
    gb = case.gearbox
    gp, gw = gb.gear(mesh.pinion), gb.gear(mesh.wheel)
    geo_p, geo_w = gp.geometry, gw.geometry
    _, alpha_wt = working_centre_distance(geo_p, geo_w)
    cp = np.array([*gb.shaft(gp.shaft).position, 0.0])
    cw = np.array([*gb.shaft(gw.shaft).position, 0.0])
    e_c = (cw - cp) / np.linalg.norm(cw - cp)
    e_t = np.cross([0.0, 0.0, 1.0], e_c)
    normals, g_p, g_w = [], [], []
    for flank in (1, -1):
        n = line_of_action(e_c, alpha_wt, geo_p.base_helix_angle, gp.hand_sign, flank)
        point_p = cp + base_tangent_point(e_c, geo_p.base_radius, alpha_wt, flank, "pinion") \
            + np.array([0.0, 0.0, gp.z_position])
        point_w = cw + base_tangent_point(e_c, geo_w.base_radius, alpha_wt, flank, "wheel") \
            + np.array([0.0, 0.0, gw.z_position])
        r_p = point_p - np.asarray(pinion_origin, float)
        r_w = point_w - np.asarray(wheel_origin, float)
        normals.append(n)
        g_p.append(np.hstack([n, np.cross(r_p, n)]))
        g_w.append(np.hstack([n, np.cross(r_w, n)]))
    sign = -1 if pinion_speed < 0 else 1
    return MeshKinematics(normals=np.array(normals), g_pinion=np.array(g_p), g_wheel=np.array(g_w),
                          e_c=e_c, e_t=sign * e_t, drive_sign=sign)
