"""The finite-element box housing of a case (``[housing] kind = "box"``), SI.

:func:`box_geometry` makes the :class:`~flexgear.housing.geometry.BoxHousing` from
what the case gives: the box (size, centre, wall thickness, material), the bearings
on it and the mounts. The loader (flexgear/model/case.py) calls it so that every
geometry rule of the box is checked when the case is read, before gmsh runs; a
:class:`~flexgear.housing.geometry.HousingGeometryError` comes out with its field
renamed to the case's (``bearings[1]``, ``mount[0].position_mm``, ``size_mm`` ...,
relative to ``[housing]``).

Generated bosses, one per bearing on the housing, named like it, on the z wall
(z− or z+) nearer the bearing's z, coaxial with the shaft (at its (x, y)):

* the seat centre (half-way along the bore) is the bearing point: with d the
  distance from the wall's outer face inward to the bearing's z, the boss reaches
  depth = max(2 d, t) inward and protrusion = max(0, t − 2 d) outward, so the bore's
  middle, (depth − protrusion) / 2 = d inward of the face, is at the bearing's z
  (t: the wall thickness; a boss reaches at least through the wall);
* bore diameter = ``bore_ratio`` × the shaft's outer diameter at the bearing
  (default :data:`DEFAULT_BORE_RATIO` = 2). Assumption: the case gives no bearing
  outer diameter; a rolling bearing's outer diameter is about twice its bore in
  the 62 series of ISO 15's boundary dimensions (6208: 40 × 80 mm), 1.7 times in
  the 60 series (6008: 40 × 68 mm);
* boss outer diameter = bore + 2 × ``boss_wall`` (default 2 t: a boss wall twice
  the housing wall).

Bosses on one wall may overlap: the solid fuses them, as the bosses of
neighbouring shafts merge in a cast housing; their bores must keep a ligament of at
least t (flexgear/housing/geometry.py).

Feet, one per ``[[housing.mount]]``: a pad block of ``pad`` (the two in-plane
extents, :data:`~flexgear.housing.geometry.IN_PLANE` order) and ``height`` on the
mount's ``wall``, whose pad centre is the mount's position: its in-plane
coordinates are the position's, and the position's normal coordinate must lie on
the pad face (checked to :data:`POSITION_TOL`).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from flexgear.housing.geometry import AXIS_OF_WALL, IN_PLANE, Boss, BoxHousing, Foot, HousingGeometryError
from flexgear.model.housing import HousingMount

__all__ = ["FootSpec", "box_geometry", "generated_boss", "check_mesh_size", "MAX_DOFS", "DEFAULT_BAND_HZ",
           "DEFAULT_PAD", "POSITION_TOL", "DEFAULT_BORE_RATIO"]

#: The largest housing mesh the loader accepts [DOF] (estimate_housing_mesh): about
#: 6.3 GB of memory to mesh, assemble and reduce (21 kB per DOF, flexgear/housing/mesh.py).
MAX_DOFS = 300_000
#: The frequency band of interest without ``band_hz`` [Hz].
DEFAULT_BAND_HZ = 2000.0
#: Bore diameter / shaft outer diameter of a generated boss without ``boss_bore_ratio``.
DEFAULT_BORE_RATIO = 2.0
#: A foot's pad without ``pad_mm`` [m].
DEFAULT_PAD = (0.05, 0.05)
#: How far a mount position may lie off its pad face [m] (round-off of values read in mm).
POSITION_TOL = 1e-9


@dataclass(frozen=True)
class FootSpec:
    """A mount's foot as the case gives it: wall, pad (two extents [m]), height [m]
    (None: the wall thickness)."""

    wall: str
    pad: tuple[float, float] = DEFAULT_PAD
    height: float | None = None


def generated_boss(name: str, shaft_xy, z: float, shaft_diameter: float, centre, size, t: float,
                   bore_ratio: float = DEFAULT_BORE_RATIO, boss_wall: float | None = None) -> Boss:
    """The boss of the bearing ``name`` at ``z`` [m] on a shaft at ``shaft_xy`` of outer
    diameter ``shaft_diameter`` [m], in the box ``centre``, ``size`` of wall ``t``;
    bore = ``bore_ratio`` × the shaft diameter, outer diameter = bore + 2 ``boss_wall``
    [m] (None: 2 t) (module docstring)."""
    lo, hi = centre[2] - 0.5 * size[2], centre[2] + 0.5 * size[2]
    wall, d = ("z-", z - lo) if z - lo <= hi - z else ("z+", hi - z)
    bore = bore_ratio * shaft_diameter
    rim = 2.0 * t if boss_wall is None else boss_wall
    return Boss(name, wall, (float(shaft_xy[0]), float(shaft_xy[1])), bore, bore + 2.0 * rim,
                max(2.0 * d, t), max(0.0, t - 2.0 * d))


def _foot(m: HousingMount, spec: FootSpec, i: int, centre, size, t: float) -> Foot:
    k = AXIS_OF_WALL[spec.wall]
    height = t if spec.height is None else spec.height
    face = centre[k] + (0.5 if spec.wall[1] == "+" else -0.5) * size[k]
    pad = face + (height if spec.wall[1] == "+" else -height)
    if abs(m.position[k] - pad) > POSITION_TOL:
        raise HousingGeometryError(f"mount[{i}].position_mm", f"{'xyz'[k]} = {m.position[k] * 1e3:g} mm is not on "
                                   f"the pad face of its foot on wall {spec.wall}: that face is at "
                                   f"{'xyz'[k]} = {pad * 1e3:g} mm (the wall's outer face "
                                   f"{face * 1e3:g} mm, the foot {height * 1e3:g} mm high)")
    a, b = IN_PLANE[k]
    return Foot(m.name, spec.wall, (m.position[a], m.position[b]), tuple(spec.pad), height,
                tuple(m.stiffness) + tuple(m.rotational_stiffness), tuple(m.damping) + tuple(m.rotational_damping))


_RENAME = (  # BoxHousing's fields -> the case's keys in [housing] / [[housing.mount]]
    (re.compile(r"size(\[\d\])?$"), "size_mm"),
    (re.compile(r"centre$"), "centre_mm"),
    (re.compile(r"wall_thickness$"), "wall_thickness_mm"),
    (re.compile(r"material(\..*)?$"), "material"),
    (re.compile(r"mesh_size$"), "mesh_size_mm"),
)
_FOOT_KEYS = {"centre": "position_mm", "size": "pad_mm", "height": "height_mm", "wall": "wall", "name": "name"}


def _case_error(err: HousingGeometryError, bosses: tuple[Boss, ...]) -> HousingGeometryError:
    """``err`` with its field a case field relative to ``[housing]``."""
    m = re.match(r"bosses\[(\d+)\]", err.field)
    if m:
        j = int(m.group(1))
        return HousingGeometryError(f"bearings[{j}]", f"the boss generated for bearing {bosses[j].name!r} "
                                    f"({err.field.split('.', 1)[-1]}): {err.reason} (boss_bore_ratio and "
                                    f"boss_wall_mm size the generated bosses)")
    m = re.match(r"feet\[(\d+)\](?:\.(\w+))?", err.field)
    if m:
        key = _FOOT_KEYS.get((m.group(2) or "").split("[")[0])
        return HousingGeometryError(f"mount[{m.group(1)}]" + (f".{key}" if key else ""),
                                    f"its foot ({err.field}): {err.reason}")
    for pattern, key in _RENAME:
        if pattern.match(err.field):
            return HousingGeometryError(key, err.reason)
    return err


def box_geometry(material, size, centre, t: float, bearings, mounts, feet, name: str = "housing",
                 bore_ratio: float = DEFAULT_BORE_RATIO, boss_wall: float | None = None) -> BoxHousing:
    """The :class:`BoxHousing` of the case (module docstring).

    bearings : (name, shaft (x, y), z, shaft outer diameter) of each bearing on the
    housing [m]; mounts : the :class:`HousingMount` items; feet : one
    :class:`FootSpec` per mount; bore_ratio, boss_wall [m]: the generated bosses'
    (:func:`generated_boss`). Raises HousingGeometryError with the case's field
    (relative to ``[housing]``)."""
    bosses = tuple(generated_boss(n, xy, z, d, centre, size, t, bore_ratio, boss_wall) for n, xy, z, d in bearings)
    try:
        built = tuple(_foot(m, s, i, centre, size, t) for i, (m, s) in enumerate(zip(mounts, feet)))
        return BoxHousing(tuple(size), t, material, bosses, built, tuple(centre), name)
    except HousingGeometryError as err:
        raise _case_error(err, bosses) from None


def check_mesh_size(box: BoxHousing, mesh_size: float | None, max_dofs: float = MAX_DOFS) -> None:
    """Refuse (HousingGeometryError, field ``mesh_size_mm``) a mesh whose estimated
    size (:func:`~flexgear.housing.mesh.estimate_housing_mesh`) exceeds ``max_dofs``."""
    from flexgear.housing.mesh import estimate_housing_mesh
    try:
        est = estimate_housing_mesh(box, mesh_size)
    except HousingGeometryError as err:
        raise _case_error(err, box.bosses) from None
    if not est.n_dofs <= max_dofs:
        raise HousingGeometryError("mesh_size_mm", f"an element size of {est.mesh_size * 1e3:.4g} mm gives about "
                                   f"{est.n_dofs:,.0f} DOF ({est.memory_bytes / 2**30:.1f} GiB to reduce), above "
                                   f"the limit of {max_dofs:,.0f}: choose a coarser mesh_size_mm")
