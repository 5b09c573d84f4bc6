"""Shafts of the torsional model: the equivalent model's stations, each one spin
coordinate, joined by the shafts' torsional stiffness.

The stations and their polar inertias are those of the equivalent model
(:class:`~flexgear.builders.shafts.segmented.SegmentedShafts`: gear seats, discs,
ends, subdivided to ``max_segment_length``). The stiffness is the spin block of the
equivalent model's condensed beam stiffness: in a straight shaft torsion is
decoupled from bending and axial motion, and bearings have no spin stiffness, so the
block is exactly the series torsion chain 1/k = Σ L_i / (G J_i) between stations
(seed 000's k = G J / L; docs/physics.md §10), with D = β K likewise. Bearings carry
nothing in torsion: their maps are zero (the torsional builder reports their
quasi-static reactions instead, builders/torsional.py).

``rigid_above_hz``: quasi-static condensation of stiff segments. Two neighbouring
stations whose segment, alone, would vibrate above this frequency — the two-inertia
frequency f = √(k (1/J_a + 1/J_b)) / 2π of the segment's stiffness k and the
stations' polar inertias — become one rigid station (the one carrying a gear, else
the heavier), merged pair by pair from the stiffest down. A mode far above the mesh
and engine frequencies only follows them quasi-statically; it is what bounds an
explicit integrator's step in free flight (single_pair_rattle: the pinion on 40 mm of
20 mm shaft, 9.4 kHz; benchmarks/README.md, "Torsional model"). None keeps every
station. A merge that would leave a gear, disc, engine or load nearer to another
station than to its own is not made.
"""
from __future__ import annotations

import numpy as np

from flexgear.builders.parts.nodes import SPIN
from flexgear.builders.parts.spin_mesh import add_spin_mesh
from flexgear.builders.shafts.interface import ShaftStiffness, nearest
from flexgear.builders.shafts.segmented import SegmentedShafts
from flexgear.model.case import Case
from flexgear.model.gearbox import Shaft


class TorsionalShafts:
    """Spin-only stations (node kind SPIN), the spin mesh element, and a speed-mode
    engine as a driven flywheel (``constraint_free``: explicit integrators)."""

    node_kind = SPIN
    add_mesh = staticmethod(add_spin_mesh)
    constraint_free = True

    def __init__(self, rigid_above_hz: float | None = None):
        self._segmented = SegmentedShafts(subdivide=True, clearance_stations=False)
        if rigid_above_hz is not None and not rigid_above_hz > 0:
            raise ValueError(f"rigid_above_hz must be > 0 Hz or None, got {rigid_above_hz!r}")
        self.rigid_above_hz = rigid_above_hz

    def stations(self, case: Case, shaft: Shaft) -> list[float]:
        stations = self._segmented.stations(case, shaft)
        if self.rigid_above_hz is None:
            return stations
        return self._condensed(case, shaft, stations)

    def _condensed(self, case: Case, shaft: Shaft, stations: list[float]) -> list[float]:
        """``stations`` after merging every segment stiffer than ``rigid_above_hz``
        (module docstring)."""
        attached = self._segmented.attached_stations(case, shaft)  # where gears, discs, engine, load sit
        skip: set[tuple[float, float]] = set()
        while len(stations) > 1:
            J = np.array([lump.polar_inertia for lump in self.lumps(case, shaft, stations)])
            K = self.stiffness(case, shaft, stations).K
            k = -np.diag(K, 1)
            with np.errstate(divide="ignore"):
                f = np.sqrt(np.maximum(k, 0.0) * (1.0 / J[:-1] + 1.0 / J[1:])) / (2.0 * np.pi)
            order = [i for i in np.argsort(-f) if f[i] > self.rigid_above_hz
                     and (stations[i], stations[i + 1]) not in skip]
            if not order:
                return stations
            i = int(order[0])
            a, b = stations[i], stations[i + 1]
            has_part = [any(abs(z - x) <= 1e-6 for z in attached) for x in (a, b)]
            keep = (a if J[i] >= J[i + 1] else b) if has_part[0] == has_part[1] else (a if has_part[0] else b)
            trial = [x for x in stations if x != (b if keep == a else a)]
            own = {x: keep if x in (a, b) else x for x in stations}
            if all(trial[nearest(trial, z)] == own[stations[nearest(stations, z)]] for z in attached):
                stations = trial
            else:
                skip.add((a, b))
        return stations

    def lumps(self, case: Case, shaft: Shaft, stations: list[float]):
        return self._segmented.lumps(case, shaft, stations)

    def stiffness(self, case: Case, shaft: Shaft, stations: list[float],
                  grounded: frozenset[str] | None = None) -> ShaftStiffness:
        full = self._segmented.stiffness(case, shaft, stations, grounded)
        spin = np.arange(len(stations)) * 6 + 5
        K = full.K[np.ix_(spin, spin)]
        D = full.D[np.ix_(spin, spin)]
        maps = {name: np.zeros((6, len(stations))) for name in full.bearing_maps}
        return ShaftStiffness(0.5 * (K + K.T), 0.5 * (D + D.T), maps)

