"""Equivalent builder (seed 000 §2): each shaft split at its gear seats (and
bearings, and the engine / load end) into rigid segments joined by the shaft's
elastic stiffness; mesh stiffness from tooth bending (Castigliano) in series with
Hertz, time-varying with the mesh phase (physics.md §1, §5).

The stiffness between the segments is the Timoshenko beam stiffness of the stepped,
hollow shaft condensed statically to the stations (fe/beam.py): its torsional part
is exactly seed 000's k = G J / L (1/k = Σ L_i / (G J_i) over the sections between
two stations, physics.md §10); it adds the bending (E I, shear κ G A) and axial (E A)
stiffness of the same sections, which the seed's torsion-only springs leave out but
which carry the bearing loads. Each station carries the shaft material between the
midpoints to its neighbours plus its fixed gears. Shaft material damping is
stiffness-proportional, D = β K with the shaft's β (case: ``damping_beta_s``, default 1e-6 s:
ζ = β ω / 2 = 0.6 % at 2 kHz).
"""
from __future__ import annotations

import numpy as np

from flexgear.builders.assembly import (Lump, LumpedBuilder, ShaftStiffness, bearing_stiffness, gear_lump,
                                        nearest)
from flexgear.builders.contact import linear_law
from flexgear.fe.beam import condense_to_stations, lumped_station_masses, shaft_beam_model
from flexgear.model.case import Case
from flexgear.model.gearbox import Shaft

MERGE_TOLERANCE = 1.0e-6  # m


class SegmentedShafts:
    """Stations at gear seats, the engine end and the load end (seed 000 splits
    at gear seats; bearings are condensed into the stiffness, see ``stiffness``)."""

    def stations(self, case: Case, shaft: Shaft) -> list[float]:
        gb, man = case.gearbox, case.manoeuvre
        zs = [g.z_position for g in gb.gears_on(shaft.name)]
        zs += list(shaft.extra_stations)
        if man.engine is not None and man.engine.shaft == shaft.name:
            zs.append(shaft.start)
        if man.output_shaft == shaft.name:  # load or vehicle end
            zs.append(shaft.end)
        out: list[float] = []
        for z in sorted(zs):
            if not out or z - out[-1] > MERGE_TOLERANCE:
                out.append(float(z))
        return out or [0.5 * (shaft.start + shaft.end)]  # nothing attached: one segment

    def lumps(self, case: Case, shaft: Shaft, stations: list[float]) -> list[Lump]:
        pieces = lumped_station_masses(shaft, stations)
        parts = [[Lump(p.mass, p.com_z, p.polar_inertia, p.diametral_inertia_com)] for p in pieces]
        for g in case.gearbox.gears_on(shaft.name):
            if g.mount == "fixed":
                parts[nearest(stations, g.z_position)].append(gear_lump(g))
        return [Lump.combine(p) for p in parts]

    def stiffness(self, case: Case, shaft: Shaft, stations: list[float]) -> ShaftStiffness:
        """Beam of the whole shaft with its bearing springs at their own nodes,
        condensed statically to the stations: exact for loads at the stations,
        and a bearing between two stations sits where it is. The bearing maps are
        the condensation's rows for the bearing nodes."""
        bearings = case.gearbox.bearings_on(shaft.name)
        points = sorted(set(stations) | {b.z_position for b in bearings})
        beam = shaft_beam_model(shaft, points)
        node_of = dict(zip(beam.station_z, beam.station_nodes))
        K = np.array(beam.K, dtype=float)
        D = shaft.damping_beta * K
        for b in bearings:
            k, c = bearing_stiffness(b)
            dofs = beam.node_dofs(node_of[b.z_position])
            K[np.ix_(dofs, dofs)] += k
            D[np.ix_(dofs, dofs)] += c
        masters = np.concatenate([beam.node_dofs(node_of[z]) for z in stations])
        cond = condense_to_stations(K, None, masters)
        T = cond.T
        maps = {b.name: T[beam.node_dofs(node_of[b.z_position])] for b in bearings}
        Dc = T.T @ D @ T
        return ShaftStiffness(cond.K, 0.5 * (Dc + Dc.T), maps)


class EquivalentBuilder(LumpedBuilder):
    name = "equivalent"
    discretization = SegmentedShafts()
    contact_law = staticmethod(linear_law)
