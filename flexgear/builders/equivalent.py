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

from flexgear.builders.assembly import LumpedBuilder
from flexgear.builders.contact import linear_law
from flexgear.builders.sections import section_channels
from flexgear.builders.shafts.segmented import SegmentedShafts


class EquivalentBuilder(LumpedBuilder):
    name = "equivalent"
    discretization = SegmentedShafts(subdivide=True)
    contact_law = staticmethod(linear_law)

    def build(self, case):
        """The lumped assembly, plus the channels of the case's ``[[section]]`` cuts
        (builders/sections.py: internal forces and nominal stresses)."""
        built = super().build(case)
        built.channels.update(section_channels(case, built, self.discretization))
        return built
