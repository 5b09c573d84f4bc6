"""A parametric gearbox housing: a closed, thin-walled box with bearing bosses and feet.

Plain frozen data in SI units (m, Pa, kg/m³, N/m, N·m/rad), validated on
construction. Every rule that fails raises :class:`HousingGeometryError`, a
``ValueError`` that names the field at fault (``bosses[1].bore_diameter``) so that a
case loader can report it as its own field.

Frame and walls
---------------
The box is axis-aligned in the gearbox's global frame (shaft axes parallel to z,
:mod:`flexgear.model.gearbox`): ``centre`` is the centre of the box, ``size`` its
outer dimensions (L_x, L_y, L_z). A wall is named by the axis of its outward
normal and the side: ``"x-"``, ``"x+"``, ``"y-"``, ``"y+"``, ``"z-"``, ``"z+"``.
A position *on* a wall is given by the two global coordinates along the wall's
in-plane axes, in ascending axis order (:data:`IN_PLANE`): (y, z) on an x wall,
(x, z) on a y wall, (x, y) on a z wall — for a bearing on a shaft, the boss on
a z wall sits at the shaft's (x, y) position.

Bosses and feet
---------------
A :class:`Boss` is a cylinder coaxial with its bore, normal to its wall: it
reaches ``depth`` inward from the wall's outer face (at least the wall
thickness: ``depth`` equal to it is a plain bore in the wall) and
``protrusion`` outward beyond it; the bore runs through the whole boss. Its
bore surface, ``depth + protrusion`` long, is the bearing seat.

A :class:`Foot` is a rectangular pad block on the outside of a wall, ``height``
proud of it; its outer face (the pad) rests on the foundation through the
mount's springs and dampers (``stiffness``, ``damping``: six values each,
translations along x, y, z [N/m, N·s/m], then rotations about x, y, z [N·m/rad,
N·m·s/rad], at the pad centre) — data for the builders; the FE model of the
housing does not use them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexgear.model.gearbox import Material

__all__ = [
    "AXIS_OF_WALL",
    "IN_PLANE",
    "WALLS",
    "Boss",
    "BoxHousing",
    "Foot",
    "HousingGeometryError",
]

WALLS = ("x-", "x+", "y-", "y+", "z-", "z+")
#: wall name -> index of its normal axis (0, 1, 2)
AXIS_OF_WALL = {w: "xyz".index(w[0]) for w in WALLS}
#: normal axis -> the two in-plane axes, ascending
IN_PLANE = {0: (1, 2), 1: (0, 2), 2: (0, 1)}


class HousingGeometryError(ValueError):
    """An invalid housing description: ``field`` (dotted path) and ``reason``."""

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")


def _finite_positive(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise HousingGeometryError(name, f"must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise HousingGeometryError(name, f"must be a finite length > 0 [m], got {value!r}")
    return v


def _vector(value, n: int, name: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise HousingGeometryError(name, f"must be {n} numbers, got {value!r}") from None
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise HousingGeometryError(name, f"must be {n} finite numbers, got {value!r}")
    return out


@dataclass(frozen=True)
class Boss:
    """A bearing boss with its bore (module docstring).

    name : the seat's name (unique in the housing); wall : one of :data:`WALLS`;
    centre : the bore axis's two in-plane global coordinates on the wall [m];
    bore_diameter, outer_diameter : [m]; depth : reach inward from the wall's
    outer face [m], >= the wall thickness; protrusion : reach outward [m], >= 0.
    """

    name: str
    wall: str
    centre: tuple[float, float]
    bore_diameter: float
    outer_diameter: float
    depth: float
    protrusion: float = 0.0

    @property
    def length(self) -> float:
        """Bore (seat) length depth + protrusion [m]."""
        return self.depth + self.protrusion


@dataclass(frozen=True)
class Foot:
    """A mounting foot (module docstring).

    name : the mount's name (unique in the housing); wall : one of :data:`WALLS`;
    centre : the pad centre's two in-plane global coordinates [m]; size : the
    pad's extent along the two in-plane axes [m]; height : how far the pad
    stands proud of the wall [m]; stiffness, damping : six values each
    (x, y, z translations, then rotations; SI), >= 0.
    """

    name: str
    wall: str
    centre: tuple[float, float]
    size: tuple[float, float]
    height: float
    stiffness: tuple[float, ...] = (0.0,) * 6
    damping: tuple[float, ...] = (0.0,) * 6


@dataclass(frozen=True)
class BoxHousing:
    """A closed box housing of wall thickness ``wall_thickness`` (module docstring).

    Attributes
    ----------
    size : (L_x, L_y, L_z) outer dimensions [m]
    wall_thickness : [m], less than half of every outer dimension
    material : linear-elastic isotropic material
    bosses : the bearing bosses (one seat each)
    feet : the mounting feet (one mount each)
    centre : the box's centre in the global frame [m]
    name : used in messages and file names
    """

    size: tuple[float, float, float]
    wall_thickness: float
    material: Material
    bosses: tuple[Boss, ...] = ()
    feet: tuple[Foot, ...] = ()
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "housing"

    def __post_init__(self):
        size = _vector(self.size, 3, "size")
        for k, v in enumerate(size):
            _finite_positive(v, f"size[{k}]")
        centre = _vector(self.centre, 3, "centre")
        t = _finite_positive(self.wall_thickness, "wall_thickness")
        if not 2.0 * t < min(size):
            raise HousingGeometryError("wall_thickness", f"{t!r} m leaves no cavity: it must be less than half "
                                       f"of the smallest outer dimension {min(size)!r} m")
        _check_material(self.material)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "centre", centre)
        object.__setattr__(self, "wall_thickness", t)
        bosses = tuple(_checked_boss(self, b, i) for i, b in enumerate(self.bosses))
        feet = tuple(_checked_foot(self, f, i) for i, f in enumerate(self.feet))
        object.__setattr__(self, "bosses", bosses)
        object.__setattr__(self, "feet", feet)
        names: dict[str, str] = {}
        for label, items in (("bosses", bosses), ("feet", feet)):
            for i, item in enumerate(items):
                if item.name in names:
                    raise HousingGeometryError(f"{label}[{i}].name", f"{item.name!r} is also {names[item.name]}: "
                                               "seat and mount names must be unique")
                names[item.name] = f"{label}[{i}]"
        _check_boss_clearances(self, bosses)
        _check_feet_clearances(self, bosses, feet)

    # -- frames ----------------------------------------------------------- #
    def outer_face(self, wall: str) -> float:
        """Global coordinate of the wall's outer face along its normal axis [m]."""
        k = AXIS_OF_WALL[wall]
        return self.centre[k] + (0.5 if wall[1] == "+" else -0.5) * self.size[k]

    @staticmethod
    def outward(wall: str) -> np.ndarray:
        """Unit outward normal of the wall."""
        n = np.zeros(3)
        n[AXIS_OF_WALL[wall]] = 1.0 if wall[1] == "+" else -1.0
        return n

    def on_wall(self, wall: str, centre, offset: float) -> np.ndarray:
        """The point with in-plane coordinates ``centre`` at ``offset`` [m] outward
        of the wall's outer face (negative: inward)."""
        k = AXIS_OF_WALL[wall]
        p = np.zeros(3)
        a, b = IN_PLANE[k]
        p[a], p[b] = centre
        p[k] = self.outer_face(wall)
        return p + offset * self.outward(wall)

    def seat_centre(self, boss: Boss) -> np.ndarray:
        """The bore's centre: on its axis, half-way along the seat [m]."""
        return self.on_wall(boss.wall, boss.centre, 0.5 * (boss.protrusion - boss.depth))

    def pad_centre(self, foot: Foot) -> np.ndarray:
        """The centre of the foot's pad face [m]."""
        return self.on_wall(foot.wall, foot.centre, foot.height)

    @property
    def inner_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners of the cavity [m]."""
        c, half = np.asarray(self.centre), 0.5 * np.asarray(self.size)
        return c - half + self.wall_thickness, c + half - self.wall_thickness

    @property
    def outer_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners of the box without feet and protrusions [m]."""
        c, half = np.asarray(self.centre), 0.5 * np.asarray(self.size)
        return c - half, c + half

    @property
    def interface_names(self) -> tuple[str, ...]:
        """The seats (bosses), then the mounts (feet), in their order."""
        return tuple(b.name for b in self.bosses) + tuple(f.name for f in self.feet)


def _check_material(m: Material) -> None:
    E, nu, rho = m.youngs_modulus, m.poisson_ratio, m.density
    if not (math.isfinite(E) and E > 0.0):
        raise HousingGeometryError("material.youngs_modulus", f"must be > 0 [Pa], got {E!r}")
    if not (math.isfinite(nu) and -1.0 < nu < 0.5):
        raise HousingGeometryError("material.poisson_ratio", f"must lie in (-1, 0.5), got {nu!r}")
    if not (math.isfinite(rho) and rho > 0.0):
        raise HousingGeometryError("material.density", f"must be > 0 [kg/m³], got {rho!r}")


def _check_wall(wall, label: str) -> str:
    if wall not in WALLS:
        raise HousingGeometryError(f"{label}.wall", f"must be one of {', '.join(WALLS)}, got {wall!r}")
    return wall


def _check_name(name, label: str) -> str:
    if not isinstance(name, str) or not name or ":" in name:
        raise HousingGeometryError(f"{label}.name", f"must be a non-empty string without ':', got {name!r}")
    return name


def _in_plane_room(h: BoxHousing, wall: str, centre, half_extent, label: str, inner: bool) -> None:
    """The in-plane extent around ``centre`` lies within the wall's face (the cavity's
    face if ``inner``)."""
    k = AXIS_OF_WALL[wall]
    margin = h.wall_thickness if inner else 0.0
    where = "between the walls around it" if inner else "on the wall's outer face"
    for j, axis in enumerate(IN_PLANE[k]):
        room = 0.5 * h.size[axis] - margin - abs(centre[j] - h.centre[axis])
        if half_extent[j] > room * (1.0 + 1e-12):
            raise HousingGeometryError(f"{label}.centre", f"does not fit {where}: it reaches "
                                       f"{half_extent[j] - room:.6g} m beyond it along {'xyz'[axis]}")


def _checked_boss(h: BoxHousing, b: Boss, i: int) -> Boss:
    label = f"bosses[{i}]"
    _check_name(b.name, label)
    wall = _check_wall(b.wall, label)
    centre = _vector(b.centre, 2, f"{label}.centre")
    bore = _finite_positive(b.bore_diameter, f"{label}.bore_diameter")
    outer = _finite_positive(b.outer_diameter, f"{label}.outer_diameter")
    depth = _finite_positive(b.depth, f"{label}.depth")
    try:
        protrusion = float(b.protrusion)
    except (TypeError, ValueError):
        raise HousingGeometryError(f"{label}.protrusion", f"must be a number, got {b.protrusion!r}") from None
    if not (math.isfinite(protrusion) and protrusion >= 0.0):
        raise HousingGeometryError(f"{label}.protrusion", f"must be a finite length >= 0 [m], got {b.protrusion!r}")
    if not outer > bore:
        raise HousingGeometryError(f"{label}.outer_diameter", f"{outer!r} m must exceed the bore diameter {bore!r} m")
    t = h.wall_thickness
    if depth < t * (1.0 - 1e-12):
        raise HousingGeometryError(f"{label}.depth", f"{depth!r} m is less than the wall thickness {t!r} m "
                                   "(the boss must reach through the wall)")
    span = h.size[AXIS_OF_WALL[wall]] - t
    if not depth < span:
        raise HousingGeometryError(f"{label}.depth", f"{depth!r} m reaches the opposite wall ({span!r} m inward "
                                   "of the outer face)")
    _in_plane_room(h, wall, centre, (0.5 * outer, 0.5 * outer), label, inner=True)
    return Boss(b.name, wall, centre, bore, outer, max(depth, t), protrusion)


def _checked_foot(h: BoxHousing, f: Foot, i: int) -> Foot:
    label = f"feet[{i}]"
    _check_name(f.name, label)
    wall = _check_wall(f.wall, label)
    centre = _vector(f.centre, 2, f"{label}.centre")
    size = _vector(f.size, 2, f"{label}.size")
    for j, s in enumerate(size):
        _finite_positive(s, f"{label}.size[{j}]")
    height = _finite_positive(f.height, f"{label}.height")
    values = {}
    for what in ("stiffness", "damping"):
        v = _vector(getattr(f, what), 6, f"{label}.{what}")
        if any(x < 0.0 for x in v):
            raise HousingGeometryError(f"{label}.{what}", f"must be >= 0, got {v!r}")
        values[what] = v
    _in_plane_room(h, wall, centre, (0.5 * size[0], 0.5 * size[1]), label, inner=False)
    return Foot(f.name, wall, centre, size, height, values["stiffness"], values["damping"])


def _boss_box(h: BoxHousing, b: Boss) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounding box of a boss's cylinder [m]."""
    k = AXIS_OF_WALL[b.wall]
    ends = [h.on_wall(b.wall, b.centre, b.protrusion), h.on_wall(b.wall, b.centre, -b.depth)]
    lo, hi = np.minimum(*ends), np.maximum(*ends)
    for axis in IN_PLANE[k]:
        lo[axis] -= 0.5 * b.outer_diameter
        hi[axis] += 0.5 * b.outer_diameter
    return lo, hi


def _check_boss_clearances(h: BoxHousing, bosses: tuple[Boss, ...]) -> None:
    """Bosses on one wall may overlap (the solid fuses them, as the bearing bosses
    of neighbouring shafts merge in a cast housing) but their bores keep a ligament
    of at least the wall thickness between them; on opposite walls, where the
    circles overlap, the depths stay apart; on perpendicular walls the bounding
    boxes stay apart."""
    for j, b in enumerate(bosses):
        for i, a in enumerate(bosses[:j]):
            ka, kb = AXIS_OF_WALL[a.wall], AXIS_OF_WALL[b.wall]
            label = f"bosses[{j}].centre"
            gap = math.dist(a.centre, b.centre) - 0.5 * (a.outer_diameter + b.outer_diameter)
            if ka == kb:
                ligament = math.dist(a.centre, b.centre) - 0.5 * (a.bore_diameter + b.bore_diameter)
                if a.wall == b.wall and math.dist(a.centre, b.centre) < 0.5 * max(a.bore_diameter, b.bore_diameter):
                    raise HousingGeometryError(label, f"boss {b.name!r} overlaps the bore of boss {a.name!r} on "
                                               f"wall {a.wall} (their axes are "
                                               f"{math.dist(a.centre, b.centre) * 1e3:.4g} mm apart)")
                if a.wall == b.wall and ligament < h.wall_thickness * (1.0 - 1e-12):
                    raise HousingGeometryError(label, f"the bore of boss {b.name!r} comes within "
                                               f"{ligament * 1e3:.4g} mm of the bore of boss {a.name!r} on wall "
                                               f"{a.wall}: the ligament between them must be at least the wall "
                                               f"thickness, {h.wall_thickness * 1e3:.4g} mm")
                if a.wall != b.wall and gap <= 0.0 and a.depth + b.depth >= h.size[ka]:
                    raise HousingGeometryError(f"bosses[{j}].depth", f"boss {b.name!r} meets boss {a.name!r} "
                                               "from the opposite wall")
                continue
            (lo_a, hi_a), (lo_b, hi_b) = _boss_box(h, a), _boss_box(h, b)
            if np.all(lo_a < hi_b) and np.all(lo_b < hi_a):
                raise HousingGeometryError(label, f"boss {b.name!r} comes too close to boss {a.name!r} "
                                           f"(walls {a.wall} and {b.wall})")


def _check_feet_clearances(h: BoxHousing, bosses: tuple[Boss, ...], feet: tuple[Foot, ...]) -> None:
    """Feet on one wall do not overlap each other or a boss's outer circle."""
    for j, f in enumerate(feet):
        half = 0.5 * np.asarray(f.size)
        for i, g in enumerate(feet[:j]):
            if g.wall == f.wall and np.all(np.abs(np.subtract(f.centre, g.centre)) < half + 0.5 * np.asarray(g.size)):
                raise HousingGeometryError(f"feet[{j}].centre", f"foot {f.name!r} overlaps foot {g.name!r}")
        for b in bosses:
            if b.wall != f.wall:
                continue
            nearest = np.clip(b.centre, np.subtract(f.centre, half), np.add(f.centre, half))
            if math.dist(nearest, b.centre) < 0.5 * b.outer_diameter:
                raise HousingGeometryError(f"feet[{j}].centre", f"foot {f.name!r} covers boss {b.name!r}")
