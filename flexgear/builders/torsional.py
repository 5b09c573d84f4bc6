"""Torsional builder: one rotational coordinate per inertia, for fast rattle studies.

Shafts are the equivalent model's stations on their spins joined by G J / L
(builders/shafts/torsional.py), loose gears spin on their own coordinates with
their synchronizers, and the meshes use the same two-flank law as the 3-D models
(backlash, k(φ) from the same stiffness sources, transmission error, damping only
in contact; builders/contact.py) along the transverse line of action, without
auxiliary coordinates or constraints (builders/parts/spin_mesh.py) — the torsional
lumped models of the rattle literature (e.g. the torsional pair with a dead-zone
mesh law of the six-speed transaxle sensitivity study, its eqs. 1–5). A speed-mode
engine is a driven flywheel, so the model can also run with Exudyn's explicit
integrators with automatic step size (docs/exudyn-notes.md: they take no
constraints and ignore prescribed-motion offset functions); the default is the
case's implicit integrator (:data:`DEFAULT_INTEGRATOR`).

Channels: the 3-D models' names where they exist. Mesh forces come from the normal
force and the pair's geometry (tangential, radial and axial components of the force
on the wheel along the flank's line of action). Bearings: the quasi-static
reactions of the mesh forces on a shaft with exactly two bearings (moment balance
about the bearings' points, the axial force shared in proportion to the bearings'
axial stiffness, which is what a statically indeterminate axial pair does); a shaft
with another number of bearings has no bearing channels. Lateral and tilt dynamics
(bearing and shaft bending compliance, gyroscopic terms) are left out: where they
matter is in benchmarks/README.md.
"""
from __future__ import annotations

import numpy as np

from flexgear.builders.assembly import LumpedBuilder
from flexgear.builders.base import BuiltModel, ChannelSpec
from flexgear.builders.contact import linear_law
from flexgear.builders.parts.gear_mesh import contact_forces
from flexgear.builders.shafts.torsional import TorsionalShafts
from flexgear.model.case import Case

#: Integration of the torsional model: the case's implicit integrator (generalized-α,
#: h from [solver]) by default — the cheapest at equal rattle statistics in the
#: integrator study (benchmarks/README.md, "Torsional model": single_pair_rattle
#: 9.8 F against 16 F for DOPRI5 at rtol 1e-5 / atol 1e-7 and 86–150 F at tighter
#: absolute tolerances; a clutch's or friction synchronizer's tanh slip law makes
#: DOPRI5's steps collapse altogether: six_speed_shifts 1.05 million steps for 0.3 s).
#: "dopri5", "ode23", "rk44": Exudyn's explicit solvers with automatic step size
#: (the runner's info["integrator"]).
DEFAULT_INTEGRATOR = "implicit"
#: With an explicit integrator, segments whose two-inertia frequency is above this
#: [Hz] are condensed to rigid (builders/shafts/torsional.py, ``rigid_above_hz``): they
#: would bound the automatic step in free flight. The implicit default keeps them (None).
EXPLICIT_RIGID_ABOVE_HZ = 5000.0


class TorsionalBuilder(LumpedBuilder):
    """One spin per inertia (see module docstring). integrator: "implicit" (default:
    the case's generalized-α / trapezoidal, see :data:`DEFAULT_INTEGRATOR`) or
    "dopri5", "ode23", "rk44" (explicit, automatic step size). rigid_above_hz [Hz]:
    stiff shaft segments condensed to rigid (builders/shafts/torsional.py); "auto":
    :data:`EXPLICIT_RIGID_ABOVE_HZ` for an explicit integrator, none for the implicit."""

    name = "torsional"
    contact_law = staticmethod(linear_law)

    def __init__(self, integrator: str = DEFAULT_INTEGRATOR, supports=None, rigid_above_hz="auto"):
        super().__init__(supports=supports)
        if integrator not in ("dopri5", "ode23", "rk44", "implicit"):
            raise ValueError(f"unknown integrator {integrator!r}; choose implicit, dopri5, ode23 or rk44")
        self.integrator = integrator
        if rigid_above_hz == "auto":
            rigid_above_hz = None if integrator == "implicit" else EXPLICIT_RIGID_ABOVE_HZ
        self.discretization = TorsionalShafts(rigid_above_hz=rigid_above_hz)

    def build(self, case: Case) -> BuiltModel:
        self.check(case)
        built = super().build(case)
        _replace_bearing_channels(case, built)
        if self.integrator != "implicit":
            built.info["integrator"] = self.integrator
        return built


def _replace_bearing_channels(case: Case, built: BuiltModel) -> None:
    """The bearing channels of the torsional model (module docstring)."""
    gb = case.gearbox
    handles = {h.name: h for h in built.handles.meshes}
    for name in [k for k in built.channels if k.startswith("bearing/")]:
        del built.channels[name]
    for shaft in gb.shafts:
        bearings = gb.bearings_on(shaft.name)
        if (len(bearings) != 2 or abs(bearings[0].z_position - bearings[1].z_position) < 1e-9
                or any(b.tilt_stiffness > 0.0 for b in bearings)):
            continue
        b1, b2 = sorted(bearings, key=lambda b: b.z_position)
        loads = []  # (mesh handle, which gear: "pinion" | "wheel", the gear's z)
        for m in gb.meshes:
            for role, gear in (("pinion", m.pinion), ("wheel", m.wheel)):
                if gb.gear(gear).shaft == shaft.name:
                    loads.append((handles[m.name], role, gb.gear(gear).z_position))
        ka = np.array([b1.axial_stiffness, b2.axial_stiffness])
        share = ka / ka.sum() if ka.sum() > 0 else np.array([0.5, 0.5])

        def housing_forces(r, loads=loads, z1=b1.z_position, z2=b2.z_position, share=share):
            total = np.zeros((r.time.size, 3))
            moment = np.zeros((r.time.size, 3))  # about the axis point at bearing 1
            for h, role, z_gear in loads:
                fd, fc = contact_forces(h.law, *(a.T for a in h.auxiliary_states(r)))
                kin = h.kinematics
                g = kin.g_pinion if role == "pinion" else kin.g_wheel
                sign = -1.0 if role == "pinion" else 1.0  # the element's −F G_p on the pinion, +F G_w on the wheel
                f = sign * (np.outer(fd, g[0, :3]) + np.outer(fc, g[1, :3]))
                m_node = sign * (np.outer(fd, g[0, 3:]) + np.outer(fc, g[1, 3:]))  # about the gear's axis point
                total += f
                moment += m_node + np.cross(np.array([0.0, 0.0, z_gear - z1]), f)
            length = z2 - z1
            r2 = np.column_stack([-moment[:, 1] / length, moment[:, 0] / length, -share[1] * total[:, 2]])
            r1 = np.column_stack([-total[:, 0] - r2[:, 0], -total[:, 1] - r2[:, 1], -share[0] * total[:, 2]])
            return -r1, -r2  # the force from the shaft on the housing is minus the reaction

        for index, b in enumerate((b1, b2)):
            for axis, key in enumerate("xyz"):
                built.channels[f"bearing/{b.name}/{key}"] = ChannelSpec(
                    "N", lambda r, f=housing_forces, i=index, a=axis: f(r)[i][:, a],
                    "quasi-static force from the shaft on the housing (torsional model: from the mesh forces)")
