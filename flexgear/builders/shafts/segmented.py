"""Shafts of the equivalent model: rigid segments between stations, joined by the
shaft's Timoshenko beam stiffness condensed to the stations (fe/beam.py), bearings
condensed into it (seed 000 §2; docs/physics.md §10).
"""
from __future__ import annotations

import math

import numpy as np

from flexgear.builders.shafts.interface import (Lump, ShaftStiffness, bearing_stiffness, is_grounded, nearest,
                                        station_attachments)
from flexgear.fe.beam import condense_to_stations, lumped_station_masses, shaft_beam_model
from flexgear.model.case import Case
from flexgear.model.gearbox import Shaft

MERGE_TOLERANCE = 1.0e-6  # m

# Convergence of the equivalent model's free-free frequencies of cases/uniform_shaft.toml
# (d = 40 mm, L = 400 mm, steel) with the longest segment (the shaft's ends included as
# stations), measured with flexgear.analysis.modes.shaft_modes; closed form for torsion
# c / (2L) = 4009.6 Hz, Timoshenko bending 1 / 2 ≈ 1122.3 / 2964.7 Hz:
#   segment [mm]   bending 1   bending 2   torsion 1   axial 1   [Hz]
#   gear seats       1040.9      2321.5      3728.3     6011.7   (stations 50/200/350 only: −7 … −22 %)
#   100              1087.9      2657.0      3907.3     6300.3
#    50              1113.8      2886.2      3983.9     6423.8
#    25              1120.2      2945.0      4003.1     6454.9   (−0.19 / −0.66 / −0.16 / −0.16 %)
#    20              1120.9      2952.1      4005.5     6458.6
#    10              1122.0      2961.6      4008.5     6463.6
#     5              1122.2      2963.9      4009.3     6464.8
# The error falls as (segment / wavelength)²; 25 mm (SolverSettings.max_segment_length)
# keeps the first mode of each kind within 0.2 % for shafts of this size.


class SegmentedShafts:
    """Stations at gear seats, the engine end and the load end (seed 000 splits
    at gear seats; bearings are condensed into the stiffness, see ``stiffness``).

    subdivide : also add the shaft's ends and split every gap between stations
    into equal segments no longer than the shaft's ``max_segment_length`` (or the
    case's ``[solver] max_segment_length_mm``); the modal model uses the stations
    without subdivision as its rings (its modes carry the flexibility between them).
    """

    def __init__(self, subdivide: bool = False, clearance_stations: bool = True):
        self.subdivide = subdivide
        #: a bearing with radial clearance gets a station (its dead zone acts on one node;
        #: builders/parts/bearing_clearance.py); False for spin-only models, where it has no effect
        self.clearance_stations = clearance_stations

    def stations(self, case: Case, shaft: Shaft) -> list[float]:
        attached = self.attached_stations(case, shaft)
        longest = shaft.max_segment_length
        if longest is None:
            longest = case.solver.max_segment_length
        if not self.subdivide or not longest:
            return attached
        return subdivided(sorted(set(attached) | {shaft.start, shaft.end}), longest)

    def attached_stations(self, case: Case, shaft: Shaft) -> list[float]:
        gb, man = case.gearbox, case.manoeuvre
        zs = [g.z_position for g in gb.gears_on(shaft.name)]
        zs += [d.z_position for d in gb.discs_on(shaft.name)]
        zs += list(shaft.extra_stations)
        # a bearing on a support other than ground, or with clearance, is a station: its
        # coupling acts on a node
        zs += [b.z_position for b in gb.bearings_on(shaft.name)
               if b.support != "ground" or (self.clearance_stations and b.radial_clearance > 0.0)]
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
        for lump in station_attachments(case, shaft):
            parts[nearest(stations, lump.com_z)].append(lump)
        return [Lump.combine(p) for p in parts]

    def stiffness(self, case: Case, shaft: Shaft, stations: list[float],
                  grounded: frozenset[str] | None = None) -> ShaftStiffness:
        """Beam of the whole shaft with its bearing springs at their own nodes,
        condensed statically to the stations: exact for loads at the stations,
        and a bearing between two stations sits where it is. The bearing maps are
        the condensation's rows for the bearing nodes."""
        beam, _, D, cond, node_at = self._condensed_beam(case, shaft, stations, grounded)
        T = cond.T
        maps = {b.name: T[beam.node_dofs(node_at(b.z_position))] for b in case.gearbox.bearings_on(shaft.name)}
        Dc = T.T @ D @ T
        return ShaftStiffness(cond.K, 0.5 * (Dc + Dc.T), maps)

    def section_map(self, case: Case, shaft: Shaft, stations: list[float], z: float,
                    grounded: frozenset[str] | None = None) -> np.ndarray:
        """(6, 6 n_stations) matrix R: the internal force resultants at the cut z,
        [F_x, F_y, F_z, M_x, M_y, M_z] [N, N·m] that the part of the shaft beyond z
        exerts on the part before it, = R @ (station coordinates). From the beam's
        quasi-static interior (the same condensation as :meth:`stiffness`, with z a
        node) and the Timoshenko element left of z: its end force at z is
        k_e[6:12] u_e (Przemieniecki, "Theory of Matrix Structural Analysis", 1968;
        the element is exact for end loads). At the shaft's start the element right of
        z gives −k_e[0:6] u_e. A point load at z itself (a gear on the cut) counts
        to the part beyond it."""
        from flexgear.fe.beam import timoshenko_element
        beam, _, _, cond, node_at = self._condensed_beam(case, shaft, stations, grounded, extra=(z,))
        T = cond.T
        j = node_at(z)
        e0, right_end = (j - 1, True) if j > 0 else (0, False)
        za, zb = beam.z[e0], beam.z[e0 + 1]
        sec = shaft.section_at(0.5 * (za + zb))
        mat = shaft.material
        ke, _ = timoshenko_element(mat.youngs_modulus, mat.shear_modulus, mat.density, zb - za,
                                   sec.outer_diameter, sec.inner_diameter, case.solver.shear_coefficient)
        rows = np.concatenate([beam.node_dofs(e0), beam.node_dofs(e0 + 1)])
        u = T[rows]
        return ke[6:12] @ u if right_end else -(ke[0:6] @ u)

    def _condensed_beam(self, case: Case, shaft: Shaft, stations: list[float],
                        grounded: frozenset[str] | None, extra: tuple[float, ...] = ()):
        """(beam, K with the grounded bearings' springs, D, condensation, node_at):
        the shaft's beam with nodes at the stations, the bearings and ``extra``
        points, and its static condensation to the stations (``.K``, ``.T``)."""
        bearings = case.gearbox.bearings_on(shaft.name)
        points = list(stations)
        for z in sorted([b.z_position for b in bearings] + list(extra)):  # within 1 µm of a point: on it
            if min(abs(z - p) for p in points) > MERGE_TOLERANCE:
                points.append(z)
        points.sort()
        beam = shaft_beam_model(shaft, points, shear_factor=case.solver.shear_coefficient)

        def node_at(z):
            return beam.station_nodes[nearest(beam.station_z, z)]

        K = np.array(beam.K, dtype=float)
        D = shaft.damping_beta * K
        for b in bearings:
            if not is_grounded(b, grounded):  # on another support: coupled by the assembly at its station
                continue
            k, c = bearing_stiffness(b)
            dofs = beam.node_dofs(node_at(b.z_position))
            K[np.ix_(dofs, dofs)] += k
            D[np.ix_(dofs, dofs)] += c
        masters = np.concatenate([beam.node_dofs(node_at(z)) for z in stations])
        return beam, K, D, condense_to_stations(K, None, masters), node_at


def subdivided(points: list[float], longest: float) -> list[float]:
    """``points`` (ascending) with each gap split into the fewest equal parts no
    longer than ``longest`` [m]."""
    out = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        if b - a <= MERGE_TOLERANCE:
            continue
        n = max(1, math.ceil((b - a) / longest - 1e-9))
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    return out
