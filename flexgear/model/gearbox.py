"""The gearbox description: plain, frozen data in SI units (m, kg, s, rad, N).

No Exudyn here. Objects are built by :func:`flexgear.model.case.load_case`, which
validates them; builders only read them. Angles in rad, lengths in m, stiffness in
N/m (translational) or N·m/rad (rotational), damping in N·s/m or N·m·s/rad.

Geometry convention: every shaft axis is parallel to the global z axis; a shaft is
placed by the (x, y) position of its axis and the z coordinate of its left end;
gears and bearings are placed by the z coordinate of their centre plane.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from flexgear.physics.gear_geometry import GearGeometry


@dataclass(frozen=True)
class Material:
    """Linear-elastic isotropic material. E [Pa], nu [-], rho [kg/m³]; optionally the
    ultimate tensile strength S_ut [Pa], from which ``flexgear fatigue`` estimates an
    S-N curve (analysis/section_fatigue.py)."""

    name: str
    youngs_modulus: float
    poisson_ratio: float
    density: float
    tensile_strength: float | None = None

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + ν)) [Pa]."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class ShaftSection:
    """One cylindrical (optionally hollow) piece of a stepped shaft [m]."""

    length: float
    outer_diameter: float
    inner_diameter: float = 0.0


@dataclass(frozen=True)
class Shaft:
    """A stepped shaft along z.

    position : (x, y) of the axis [m]; start : z of the left end [m];
    sections : from left to right; extra_stations : further z [m] at which the
    equivalent model splits the shaft into rigid segments (besides gear seats);
    damping_beta : β [s] of the shaft's stiffness-proportional material damping;
    max_segment_length : longest rigid segment of the equivalent model [m] (None:
    the case's ``SolverSettings.max_segment_length``; 0: no subdivision).
    """

    name: str
    position: tuple[float, float]
    start: float
    sections: tuple[ShaftSection, ...]
    material: Material
    extra_stations: tuple[float, ...] = ()  # z [m] where the equivalent model also splits
    damping_beta: float = 1.0e-6  # s: stiffness-proportional material damping D = β K (ζ = β ω / 2)
    max_segment_length: float | None = None  # m: equivalent model's longest rigid segment (None: [solver]'s)

    @property
    def length(self) -> float:
        return sum(s.length for s in self.sections)

    @property
    def end(self) -> float:
        return self.start + self.length

    def section_at(self, z: float) -> ShaftSection:
        """Section that contains axial coordinate z (the last one at the right end)."""
        zi = self.start
        for s in self.sections:
            if z <= zi + s.length:
                return s
            zi += s.length
        return self.sections[-1]


@dataclass(frozen=True)
class Bushing:
    """Stiffness of a loose gear's needle bearing on its shaft (no torsion)."""

    radial_stiffness: float = 5.0e8  # N/m
    axial_stiffness: float = 5.0e8  # N/m
    tilt_stiffness: float = 1.0e6  # N·m/rad
    radial_damping: float = 2.0e3  # N·s/m
    axial_damping: float = 2.0e3  # N·s/m
    tilt_damping: float = 10.0  # N·m·s/rad


@dataclass(frozen=True)
class Gear:
    """A spur or helical involute gear on a shaft.

    z_position : axial coordinate of the face-width centre [m].
    normal_module [m], face_width [m], normal_pressure_angle [rad],
    helix_angle [rad] (≥ 0; 0 = spur), hand: "right" | "left" | "spur",
    profile_shift x [-]. mount "fixed" (on the shaft) or "loose" (on a needle
    bearing, locked by a synchronizer). mass [kg], polar_inertia and
    diametral_inertia [kg·m²] are those of the gear body alone (shaft excluded).
    """

    name: str
    shaft: str
    z_position: float
    teeth: int
    normal_module: float
    face_width: float
    normal_pressure_angle: float
    helix_angle: float
    hand: Literal["right", "left", "spur"]
    profile_shift: float
    mount: Literal["fixed", "loose"]
    material: Material
    mass: float
    polar_inertia: float
    diametral_inertia: float
    bushing: Bushing = field(default_factory=Bushing)

    @property
    def hand_sign(self) -> int:
        """+1 right hand, −1 left hand, 0 spur (physics.md §4, h)."""
        return {"right": 1, "left": -1, "spur": 0}[self.hand]

    @property
    def geometry(self) -> GearGeometry:
        """The gear's involute geometry (base radius, base helix angle, virtual teeth ...)."""
        return GearGeometry(teeth=self.teeth, normal_module=self.normal_module,
                            normal_pressure_angle=self.normal_pressure_angle,
                            helix_angle=self.helix_angle, profile_shift=self.profile_shift)

    @property
    def pitch_radius(self) -> float:
        """r = m_n z / (2 cos β) [m] (physics.md §4)."""
        return self.normal_module * self.teeth / (2.0 * math.cos(self.helix_angle))


@dataclass(frozen=True)
class ImpactParameters:
    """IMPACT contact law of seed 003 (physics.md §3).

    stiffness K [N/m^e] (None = from the geometry), exponent e [-],
    max_damping C_max [N·s/m], penetration_depth d_max [m].
    """

    stiffness: float | None = None
    exponent: float = 1.5
    max_damping: float = 3.0e6
    penetration_depth: float = 1.0e-4


@dataclass(frozen=True)
class GearMesh:
    """Two gears in contact (teeth of ``pinion`` and ``wheel``).

    backlash : total normal backlash j_bn [m] (≥ 0), split equally on both flanks.
    stiffness : "castigliano" | "iso6336" | "hertz" | a number [N/m] (linear; the
    mean mesh stiffness along the transverse base tangent, like ISO 6336-1's c_γα b),
    used by the equivalent model; the rigid model always uses ``impact``.
    damping_ratio ζ [-]: the pair's torsional damping ratio (physics.md §5).
    time_varying: k follows the mesh phase.
    damping : mesh damping coefficient c [N·s/m] along the transverse base tangent
    (like the number stiffness; builders/contact.py converts both to the tooth normal
    by 1 / cos² β_b); when not None it replaces c = 2 ζ √(k m_e) (seed 001 Table 1
    gives c per gear pair).
    transmission_error : peak amplitudes e_n [m] of the static transmission error at
    n × the mesh frequency, e(φ) = Σ e_n cos(n z_p φ_pinion) (seed 001 eq. 1;
    manufacturing deviations, not modelled by the stiffness law).
    """

    name: str
    pinion: str
    wheel: str
    backlash: float
    stiffness: str | float = "castigliano"
    damping_ratio: float = 0.05
    time_varying: bool = True
    impact: ImpactParameters = field(default_factory=ImpactParameters)
    damping: float | None = None
    transmission_error: tuple[float, ...] = ()


@dataclass(frozen=True)
class Bearing:
    """A bearing from a shaft to the housing (ground), linear spring-damper.

    radial [N/m], axial [N/m], tilt [N·m/rad] stiffness and the matching damping.
    radial_clearance [m]: radial gap before the radial spring engages (0 = none;
    seed 002 compares 0 and 0.3 mm). width [m]: axial width of the bearing seat, the
    interface over which the modal model ties the bearing to the shaft (None: the
    modal model's default). support: what the bearing connects the shaft to, a
    name the builder maps to a support (builders/parts/supports.py; "ground": the
    housing as ground; "housing": the case's ``[housing]``, model/housing.py).
    """

    name: str
    shaft: str
    z_position: float
    radial_stiffness: float
    axial_stiffness: float
    tilt_stiffness: float = 0.0
    radial_damping: float = 0.0
    axial_damping: float = 0.0
    tilt_damping: float = 0.0
    radial_clearance: float = 0.0
    width: float | None = None
    support: str = "ground"


@dataclass(frozen=True)
class Synchronizer:
    """Locks one of ``gears`` (loose gears on ``shaft``) to the shaft.

    model "spring": a stiff torsional spring-damper [N·m/rad, N·m·s/rad], engaged
    with its offset at the relative angle of that moment (for gears already turning
    together, e.g. engaged at t = 0). model "friction": a cone clutch,
    T = capacity · tanh(Δω / slip_speed) [N·m] — it brings a gear to its shaft's speed
    at a limited torque and then holds it with a slip of slip_speed·atanh(T/capacity)
    (for shifts); its capacity rises linearly over engage_time [s] from the moment
    of engagement (0: at once) — the build-up of the shift force on the cone.
    Not an ideal constraint either way, so the lock torque is a channel.
    """

    name: str
    shaft: str
    gears: tuple[str, ...]
    stiffness: float = 1.0e6
    damping: float = 50.0
    model: Literal["spring", "friction"] = "spring"
    capacity: float = 1000.0  # N·m, friction model: torque it can transmit
    slip_speed: float = 0.05  # rad/s, friction model: regularisation speed ω_s
    engage_time: float = 0.0  # s, friction model: capacity ramp after engagement


@dataclass(frozen=True)
class Disc:
    """A rigid disc (flywheel, coupling, rotor, brake disc, a mass at a shaft end)
    fixed to a shaft at z_position [m]: mass [kg], polar inertia about the shaft axis
    and diametral inertia about a diameter through its centre [kg·m²]. It adds
    inertia only (no teeth); every model puts it on the station at its z."""

    name: str
    shaft: str
    z_position: float
    mass: float
    polar_inertia: float
    diametral_inertia: float


@dataclass(frozen=True)
class StressSection:
    """A cut through a shaft where flexgear reports the internal forces and nominal
    stresses (``[[section]]``; builders/sections.py): ``z_position`` [m] on
    ``shaft``, stress-concentration factors ``torsion_factor`` K_t,τ and
    ``bending_factor`` K_t,σ [-] (≥ 1; e.g. a spline root or a shoulder fillet, from
    Peterson's tables)."""

    name: str
    shaft: str
    z_position: float
    torsion_factor: float = 1.0
    bending_factor: float = 1.0


@dataclass(frozen=True)
class Gearbox:
    materials: tuple[Material, ...]
    shafts: tuple[Shaft, ...]
    gears: tuple[Gear, ...]
    meshes: tuple[GearMesh, ...]
    bearings: tuple[Bearing, ...]
    synchronizers: tuple[Synchronizer, ...] = ()
    discs: tuple[Disc, ...] = ()
    sections: tuple["StressSection", ...] = ()

    def discs_on(self, shaft: str) -> tuple[Disc, ...]:
        return tuple(d for d in self.discs if d.shaft == shaft)

    def shaft(self, name: str) -> Shaft:
        return _by_name(self.shafts, name)

    def gear(self, name: str) -> Gear:
        return _by_name(self.gears, name)

    def mesh(self, name: str) -> GearMesh:
        return _by_name(self.meshes, name)

    def gears_on(self, shaft: str) -> tuple[Gear, ...]:
        return tuple(g for g in self.gears if g.shaft == shaft)

    def bearings_on(self, shaft: str) -> tuple[Bearing, ...]:
        return tuple(b for b in self.bearings if b.shaft == shaft)

    def synchronizer_of(self, gear: str) -> Synchronizer | None:
        for s in self.synchronizers:
            if gear in s.gears:
                return s
        return None


def _by_name(items, name):
    for it in items:
        if it.name == name:
            return it
    raise KeyError(name)
