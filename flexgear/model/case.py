"""Case files: TOML in engineering units → a validated, frozen :class:`Case` in SI.

    case = load_case("cases/three_speed_gearbox.toml")
    case = loads_case(text, source="my_case.toml")

Every dimensional key carries its unit in its name (``face_width_mm``,
``mean_speed_rpm``, ``torque_Nm`` ...); the conversion to SI happens here and only
here. The full schema, with every field, unit, default and rule, is in
``docs/case-format.md``; ``_SCHEMA`` (the keys of every table), ``_UNITS`` (unit
suffixes) and the ``_read_*`` methods below are its implementation. Keep them and the
document in step.

Everything is checked before anything runs: missing, mistyped or unknown keys,
signs and ranges, references between items (materials, shafts, gears,
synchronizers), gear-pair compatibility (module, pressure angle, helix hand and
angle), gear and bearing positions on their shafts, the centre distance of every
mesh against the shaft positions (working centre distance with profile shift,
physics.md §4), the shift schedule and the solver steps. The first problem found
raises :class:`flexgear.errors.CaseError` with the file, a dotted field path such as
``gear[3] (third_wheel).teeth`` (indices count from 0 in file order) and the reason.
"""
from __future__ import annotations

import dataclasses
import difflib
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from flexgear.errors import CaseError
from flexgear.housing.geometry import HousingGeometryError
from flexgear.model.gearbox import (
    Bearing,
    Bushing,
    Disc,
    Gear,
    Gearbox,
    GearMesh,
    ImpactParameters,
    Material,
    Shaft,
    ShaftSection,
    StressSection,
    Synchronizer,
)
from flexgear.model.housing_box import DEFAULT_BAND_HZ, DEFAULT_BORE_RATIO, FootSpec, box_geometry, check_mesh_size
from flexgear.model.housing import (
    HOUSING_KINDS,
    MeshFileHousing,
    Housing,
    HousingMount,
    free_directions,
    on_housing,
)
from flexgear.model.manoeuvre import (
    Clutch,
    DragTorque,
    EngineExcitation,
    LoadTorque,
    Manoeuvre,
    ShiftEvent,
    SolverSettings,
    Vehicle,
)
from flexgear.physics.gear_geometry import GearGeometry, working_centre_distance

__all__ = ["Case", "load_case", "loads_case", "case_from_data", "schema", "CENTRE_DISTANCE_TOLERANCE"]


@dataclass(frozen=True)
class Case:
    name: str
    description: str
    gearbox: Gearbox
    manoeuvre: Manoeuvre
    solver: SolverSettings
    source: Path | None = None
    housing: Housing | None = None  # None: every bearing on ground (model/housing.py)


#: Largest allowed difference between the distance of two meshing gears' shaft axes
#: and the pair's working centre distance a_w [m].
CENTRE_DISTANCE_TOLERANCE = 0.01e-3

MESH_STIFFNESS_MODELS = ("castigliano", "iso6336", "hertz")
INTEGRATORS = ("generalized_alpha", "trapezoidal")

# Unit suffix of a key → (factor to SI, unit as printed in messages). The longest
# matching suffix wins. Keys without a suffix here are dimensionless.
_UNITS: dict[str, tuple[float, str]] = {
    "_mm": (1e-3, "mm"),
    "_deg": (math.pi / 180.0, "°"),
    "_GPa": (1e9, "GPa"),
    "_MPa": (1e6, "MPa"),
    "_kg_m3": (1.0, "kg/m³"),
    "_kg": (1.0, "kg"),
    "_kg_m2": (1.0, "kg·m²"),
    "_N_per_m": (1.0, "N/m"),
    "_Nm_per_rad": (1.0, "N·m/rad"),
    "_N_s_per_m": (1.0, "N·s/m"),
    "_Nm_s_per_rad": (1.0, "N·m·s/rad"),
    "_N_s_per_mm": (1e3, "N·s/mm"),
    "_rpm": (2.0 * math.pi / 60.0, "rpm"),
    "_rad_s": (1.0, "rad/s"),
    "_rad_s2": (1.0, "rad/s²"),
    "_Nm": (1.0, "N·m"),
    "_s": (1.0, "s"),
    "_hz": (1.0, "Hz"),
    # N/mm^e: the factor depends on the exponent e, applied by the caller.
    "_N_per_mm_e": (1.0, "N/mm^e"),
}

_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_\-]{0,127}")  # used with fullmatch: no trailing newline
_BARE_KEY_RE = re.compile(r"[A-Za-z0-9_\-]+")
MAX_FILE_BYTES = 10_000_000
_LENGTH_TOL = 1e-9  # m, round-off allowance for positions read from mm

_TOP_LEVEL_ARRAYS = ("material", "shaft", "gear", "disc", "mesh", "bearing", "synchronizer", "drag", "shift",
                     "section")
_TOP_LEVEL_TABLES = ("case", "engine", "load", "clutch", "vehicle", "solver", "housing")

_MISSING = object()

# Plausibility ranges, in the unit of the key: (table kind, key) -> (lowest, highest).
# A value outside is refused at load time ("implausible"): it is not a gearbox, and
# such numbers overflow formulas or diverge the solver later (a 1e12 rpm engine, a
# 1e308 mm module). They are wide on purpose (a plastic gear to a wind-turbine
# stage); docs/case-format.md lists each one beside its field, and
# tests/validation/test_plausibility.py checks that the two agree.
PLAUSIBLE: dict[tuple[str, str], tuple[float, float]] = {
    ("material", "youngs_modulus_GPa"): (0.1, 1000.0),
    ("material", "poisson_ratio"): (0.0, 0.49),
    ("material", "density_kg_m3"): (100.0, 30000.0),
    ("material", "tensile_strength_MPa"): (10.0, 5000.0),
    ("shaft", "position_mm"): (-1e4, 1e4),
    ("shaft", "start_mm"): (-1e4, 1e4),
    ("shaft", "damping_beta_s"): (0.0, 1e-2),
    ("shaft", "max_segment_length_mm"): (0.0, 1e4),
    ("shaft_section", "length_mm"): (0.01, 1e4),
    ("shaft_section", "outer_d_mm"): (0.5, 2000.0),
    ("shaft_section", "inner_d_mm"): (0.0, 2000.0),
    ("section", "torsion_factor"): (1.0, 10.0),
    ("section", "bending_factor"): (1.0, 10.0),
    ("gear", "z_mm"): (-1e4, 1e4),
    ("gear", "teeth"): (5, 1000),
    ("gear", "normal_module_mm"): (0.1, 100.0),
    ("gear", "face_width_mm"): (0.1, 2000.0),
    ("gear", "normal_pressure_angle_deg"): (5.0, 40.0),
    ("gear", "mass_kg"): (1e-4, 1e5),
    ("gear", "polar_inertia_kg_m2"): (1e-10, 1e5),
    ("gear", "diametral_inertia_kg_m2"): (1e-10, 1e5),
    ("disc", "z_mm"): (-1e4, 1e4),
    ("disc", "outer_d_mm"): (0.5, 5000.0),
    ("disc", "inner_d_mm"): (0.0, 5000.0),
    ("disc", "width_mm"): (0.1, 2000.0),
    ("disc", "mass_kg"): (1e-4, 1e5),
    ("disc", "polar_inertia_kg_m2"): (1e-10, 1e5),
    ("disc", "diametral_inertia_kg_m2"): (1e-10, 1e5),
    ("bushing", "radial_stiffness_N_per_m"): (1e3, 1e13),
    ("bushing", "axial_stiffness_N_per_m"): (1e3, 1e13),
    ("bushing", "tilt_stiffness_Nm_per_rad"): (0.0, 1e10),
    ("bushing", "radial_damping_N_s_per_m"): (0.0, 1e7),
    ("bushing", "axial_damping_N_s_per_m"): (0.0, 1e7),
    ("bushing", "tilt_damping_Nm_s_per_rad"): (0.0, 1e5),
    ("mesh", "backlash_mm"): (0.0, 5.0),
    ("mesh", "stiffness_N_per_m"): (1e5, 1e12),
    ("mesh", "damping_N_s_per_m"): (0.0, 1e7),
    ("mesh", "transmission_error_um"): (0.0, 1000.0),
    ("impact", "stiffness_N_per_mm_e"): (1.0, 1e10),
    ("impact", "max_damping_N_s_per_mm"): (0.0, 1e5),
    ("impact", "penetration_depth_mm"): (1e-6, 1.0),
    ("bearing", "z_mm"): (-1e4, 1e4),
    ("bearing", "radial_stiffness_N_per_m"): (1e3, 1e13),
    ("bearing", "axial_stiffness_N_per_m"): (0.0, 1e13),
    ("bearing", "tilt_stiffness_Nm_per_rad"): (0.0, 1e10),
    ("bearing", "radial_damping_N_s_per_m"): (0.0, 1e7),
    ("bearing", "axial_damping_N_s_per_m"): (0.0, 1e7),
    ("bearing", "tilt_damping_Nm_s_per_rad"): (0.0, 1e5),
    ("bearing", "radial_clearance_mm"): (0.0, 1.0),
    ("bearing", "width_mm"): (0.1, 1000.0),
    ("synchronizer", "stiffness_Nm_per_rad"): (1.0, 1e10),
    ("synchronizer", "damping_Nm_s_per_rad"): (0.0, 1e6),
    ("synchronizer", "capacity_Nm"): (1e-3, 1e5),
    ("synchronizer", "slip_speed_rad_s"): (1e-4, 100.0),
    ("synchronizer", "engage_time_s"): (0.0, 10.0),
    ("engine", "mean_speed_rpm"): (0.0, 1e5),
    ("engine", "speed_profile_rpm"): (0.0, 1e5),
    ("engine", "order"): (0.01, 100.0),
    ("engine", "acceleration_amplitude_rad_s2"): (0.0, 1e7),
    ("engine", "mean_torque_Nm"): (-1e5, 1e5),
    ("engine", "torque_amplitude_Nm"): (0.0, 1e5),
    ("engine", "inertia_kg_m2"): (0.0, 1e4),
    ("load", "torque_Nm"): (-1e6, 1e6),
    ("load", "ramp_time_s"): (0.0, 1e4),
    ("load", "inertia_kg_m2"): (0.0, 1e6),
    ("clutch", "capacity_Nm"): (1e-3, 1e5),
    ("clutch", "slip_speed_rad_s"): (1e-4, 100.0),
    ("clutch", "disc_inertia_kg_m2"): (1e-6, 10.0),
    ("clutch", "damper_stiffness_Nm_per_rad"): (1.0, 1e8),
    ("clutch", "damper_damping_Nm_s_per_rad"): (0.0, 1e5),
    ("clutch", "open_time_s"): (1e-4, 10.0),
    ("clutch", "hold_time_s"): (0.0, 10.0),
    ("clutch", "close_time_s"): (1e-4, 10.0),
    ("vehicle", "inertia_kg_m2"): (1e-3, 1e6),
    ("vehicle", "driveshaft_stiffness_Nm_per_rad"): (1.0, 1e9),
    ("vehicle", "driveshaft_damping_Nm_s_per_rad"): (0.0, 1e6),
    ("vehicle", "rolling_torque_Nm"): (0.0, 1e5),
    ("vehicle", "smoothing_speed_rad_s"): (1e-4, 1e3),
    ("vehicle", "viscous_Nm_s_per_rad"): (0.0, 1e4),
    ("vehicle", "wheel_radius_mm"): (50.0, 2000.0),
    ("drag", "constant_Nm"): (0.0, 1e4),
    ("drag", "smoothing_speed_rad_s"): (1e-4, 1e3),
    ("drag", "viscous_Nm_s_per_rad"): (0.0, 1e3),
    ("housing", "mass_kg"): (0.1, 1e6),
    ("housing", "inertia_kg_m2"): (1e-6, 1e7),
    ("housing", "centre_mm"): (-1e4, 1e4),
    ("housing", "size_mm"): (1.0, 1e4),
    ("housing", "wall_thickness_mm"): (0.5, 500.0),
    ("housing", "mesh_size_mm"): (0.05, 1000.0),
    ("housing", "band_hz"): (1.0, 1e5),
    ("housing", "max_modes"): (1, 2000),
    ("housing", "damping_beta_s"): (0.0, 1e-2),
    ("housing", "boss_bore_ratio"): (1.05, 5.0),
    ("housing", "boss_wall_mm"): (0.5, 500.0),
    ("housing", "mesh_unit_mm"): (1e-3, 1e4),
    ("housing_mount", "position_mm"): (-1e4, 1e4),
    ("housing_mount", "pad_mm"): (0.1, 1e4),
    ("housing_mount", "height_mm"): (0.01, 1e3),
    ("housing_mount", "stiffness_N_per_m"): (0.0, 1e13),
    ("housing_mount", "damping_N_s_per_m"): (0.0, 1e7),
    ("housing_mount", "rotational_stiffness_Nm_per_rad"): (0.0, 1e10),
    ("housing_mount", "rotational_damping_Nm_s_per_rad"): (0.0, 1e5),
    ("solver", "end_time_s"): (1e-6, 1e4),
    ("solver", "step_size_s"): (1e-9, 1e-2),
    ("solver", "output_period_s"): (1e-9, 1e3),
    ("solver", "mesh_size_mm"): (0.05, 1000.0),
    ("solver", "fixed_interface_modes"): (0, 500),
    ("solver", "fixed_interface_cutoff_hz"): (1.0, 1e7),
    ("solver", "max_segment_length_mm"): (0.0, 1e4),
}

#: Further limits across fields (docs/case-format.md, "Plausibility"):
MAX_SECTION_SLENDERNESS = 200.0   # length / outer diameter of one shaft section
MAX_SHAFT_SLENDERNESS = 500.0     # shaft length / its largest outer diameter
MIN_WALL_MM = 0.1                 # (outer - inner diameter) / 2 of a hollow section
MAX_STEPS = 1e9                   # end_time / step_size
MAX_SAMPLES = 5e6                 # end_time / output_period (memory of the result)


#: The [housing] keys that only some kinds take (the loader refuses them with the others).
_HOUSING_KEY_KINDS = {
    "mass_kg": ("rigid",), "inertia_kg_m2": ("rigid",),
    "material": ("box", "mesh_file"), "band_hz": ("box", "mesh_file"), "damping_beta_s": ("box", "mesh_file"),
    "max_modes": ("box", "mesh_file"),
    "size_mm": ("box",), "wall_thickness_mm": ("box",), "mesh_size_mm": ("box",), "boss_bore_ratio": ("box",),
    "boss_wall_mm": ("box",),
    "mesh_file": ("mesh_file",), "mesh_unit_mm": ("mesh_file",), "seats": ("mesh_file",),
    "surface_set": ("mesh_file",),
}
#: The [[housing.mount]] keys that only some kinds take.
_MOUNT_KEY_KINDS = {"wall": ("box",), "pad_mm": ("box",), "height_mm": ("box",), "set": ("mesh_file",)}


def plausible_text(kind: str, key: str) -> str:
    """The range of (kind, key) as docs/case-format.md writes it: ``plausible 0.1 … 100``."""
    lo, hi = PLAUSIBLE[(kind, key)]
    return f"plausible {lo:g} … {hi:g}"

# The keys each table accepts (docs/case-format.md documents each one). A key that is
# not listed is rejected before any value is read, so a typo never goes unnoticed.
_SCHEMA: dict[str, tuple[str, ...]] = {
    "case": ("name", "description"),
    "material": ("name", "youngs_modulus_GPa", "poisson_ratio", "density_kg_m3", "tensile_strength_MPa"),
    "shaft": ("name", "position_mm", "start_mm", "material", "sections", "extra_stations_mm",
              "damping_beta_s", "max_segment_length_mm"),
    "shaft_section": ("length_mm", "outer_d_mm", "inner_d_mm"),
    "section": ("name", "shaft", "z_mm", "torsion_factor", "bending_factor"),
    "gear": ("name", "shaft", "z_mm", "teeth", "normal_module_mm", "face_width_mm",
             "normal_pressure_angle_deg", "helix_angle_deg", "hand", "profile_shift", "mount",
             "material", "mass_kg", "polar_inertia_kg_m2", "diametral_inertia_kg_m2", "bushing"),
    "disc": ("name", "shaft", "z_mm", "outer_d_mm", "inner_d_mm", "width_mm", "material", "mass_kg",
             "polar_inertia_kg_m2", "diametral_inertia_kg_m2"),
    "bushing": ("radial_stiffness_N_per_m", "axial_stiffness_N_per_m", "tilt_stiffness_Nm_per_rad",
                "radial_damping_N_s_per_m", "axial_damping_N_s_per_m", "tilt_damping_Nm_s_per_rad"),
    "mesh": ("name", "gears", "backlash_mm", "stiffness", "stiffness_N_per_m", "damping_ratio",
             "damping_N_s_per_m", "time_varying", "impact", "transmission_error_um"),
    "impact": ("stiffness_N_per_mm_e", "exponent", "max_damping_N_s_per_mm", "penetration_depth_mm"),
    "bearing": ("name", "shaft", "z_mm", "radial_stiffness_N_per_m", "axial_stiffness_N_per_m",
                "tilt_stiffness_Nm_per_rad", "radial_damping_N_s_per_m", "axial_damping_N_s_per_m",
                "tilt_damping_Nm_s_per_rad", "radial_clearance_mm", "width_mm"),
    "synchronizer": ("name", "shaft", "gears", "stiffness_Nm_per_rad", "damping_Nm_s_per_rad", "model",
                     "capacity_Nm", "slip_speed_rad_s", "engage_time_s"),
    "engine": ("shaft", "mode", "mean_speed_rpm", "order", "acceleration_amplitude_rad_s2",
               "mean_torque_Nm", "torque_amplitude_Nm", "speed_profile_rpm", "inertia_kg_m2"),
    "load": ("shaft", "torque_Nm", "ramp_time_s", "inertia_kg_m2"),
    "clutch": ("capacity_Nm", "slip_speed_rad_s", "disc_inertia_kg_m2", "damper_stiffness_Nm_per_rad",
               "damper_damping_Nm_s_per_rad", "open_time_s", "hold_time_s", "close_time_s"),
    "vehicle": ("shaft", "inertia_kg_m2", "driveshaft_stiffness_Nm_per_rad", "driveshaft_damping_Nm_s_per_rad",
                "rolling_torque_Nm", "smoothing_speed_rad_s", "viscous_Nm_s_per_rad", "wheel_radius_mm"),
    "drag": ("gear", "constant_Nm", "smoothing_speed_rad_s", "viscous_Nm_s_per_rad", "reference"),
    "shift": ("time_s", "engaged"),
    "housing": ("kind", "bearings", "mass_kg", "inertia_kg_m2", "centre_mm", "mount", "material", "size_mm",
                "wall_thickness_mm", "mesh_size_mm", "band_hz", "damping_beta_s", "boss_bore_ratio", "boss_wall_mm",
                "mesh_file", "mesh_unit_mm", "seats", "surface_set", "max_modes"),
    "housing_mount": ("name", "position_mm", "stiffness_N_per_m", "damping_N_s_per_m",
                      "rotational_stiffness_Nm_per_rad", "rotational_damping_Nm_s_per_rad", "wall", "pad_mm",
                      "height_mm", "set"),
    "solver": ("end_time_s", "step_size_s", "output_period_s", "integrator", "spectral_radius",
               "newton_tolerance", "mesh_size_mm", "fixed_interface_modes", "fixed_interface_cutoff_hz",
               "modal_formulation", "max_segment_length_mm", "shear_coefficient"),
}


def schema() -> dict[str, Any]:
    """The loader's own key lists, read-only copies for documentation and tools
    (``python -m flexgear.model.case_fields`` writes docs/case-format.md's field
    tables from them): ``keys`` (table kind -> the keys it accepts, in order),
    ``arrays`` / ``tables`` (the top-level ``[[x]]`` / ``[x]``), ``units`` (key suffix
    -> (factor to SI, the unit as messages print it)) and ``plausible`` (``PLAUSIBLE``)."""
    return {"keys": dict(_SCHEMA), "arrays": _TOP_LEVEL_ARRAYS, "tables": _TOP_LEVEL_TABLES,
            "units": dict(_UNITS), "plausible": dict(PLAUSIBLE)}


# ============================================================================ public API
def load_case(path: str | Path) -> Case:
    """Read and validate a case file.

    Parameters
    ----------
    path : path of a TOML case file (schema: docs/case-format.md)

    Returns
    -------
    Case
        Frozen, SI units, with ``source`` set to ``Path(path)``.

    Raises
    ------
    CaseError
        The file cannot be read, is not TOML, or breaks a rule of the schema.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise CaseError(p, "<file>", f"cannot read the case file ({exc.strerror or exc})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise CaseError(p, "<file>", f"{len(raw)} bytes is not a case file (limit {MAX_FILE_BYTES} bytes)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise CaseError(p, "<file>", f"not UTF-8 text: byte 0x{raw[exc.start]:02x} at line {line} "
                                     f"(offset {exc.start}); save the case file as UTF-8") from None
    case = loads_case(text, source=str(p))
    return dataclasses.replace(case, source=p)


def loads_case(text: str, source: str = "<string>") -> Case:
    """Parse and validate case-file text.

    Parameters
    ----------
    text : TOML text of a case
    source : name used for the file in error messages (``Case.source`` stays None;
        :func:`load_case` sets it)

    Raises
    ------
    CaseError
    """
    if text.startswith("\ufeff"):  # a UTF-8 byte-order mark (some Windows editors write one)
        text = text[1:]
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(source, "<toml>", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise CaseError(source, "<toml>", "not a case file: arrays or tables nested too deeply") from None
    return _Loader(source).load(data)


def case_from_data(data: dict, source: str = "<data>") -> Case:
    """Validate case data that are already parsed (a dict as :mod:`tomllib` returns
    it), e.g. a case changed field by field by a parameter study.

    Raises
    ------
    CaseError
        naming ``source`` and the field
    """
    return _Loader(source).load(data)


# ============================================================================ small helpers
def _z_on_shaft(t: "_Table", shaft: Shaft, label: str, what: str) -> float:
    """``z_mm`` of a part on ``shaft`` [m], refused outside the shaft (by more than
    the length tolerance)."""
    z = t.number("z_mm", what=what)
    if z < shaft.start - _LENGTH_TOL or z > shaft.end + _LENGTH_TOL:
        t.fail("z_mm", f"{label} at z = {z * 1e3:g} mm is outside its shaft {shaft.name!r}, which runs "
                       f"from {shaft.start * 1e3:g} to {shaft.end * 1e3:g} mm")
    return z


def _unit_of(key: str) -> tuple[float, str]:
    best = ""
    for suffix in _UNITS:
        if key.endswith(suffix) and len(suffix) > len(best):
            best = suffix
    return _UNITS[best] if best else (1.0, "")


def _key_text(key: str, quote: bool = False) -> str:
    """A TOML key as it appears in a field path: bare when it is a bare TOML key,
    else quoted with escapes (an empty key is ``""``, a newline ``"\\n"``)."""
    if _BARE_KEY_RE.fullmatch(key):
        return f"'{key}'" if quote else key
    return json.dumps(key, ensure_ascii=False)


def _fmt(v: Any) -> str:
    """A value as the user wrote it, for messages."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.10g}"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return "an array"
    return repr(v)


def _type_name(v: Any) -> str:
    if isinstance(v, bool):
        return f"a boolean ({_fmt(v)})"
    if isinstance(v, (int, float)):
        return f"a number ({_fmt(v)})"
    if isinstance(v, str):
        return f"a string ({v!r})"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return "an array"
    return type(v).__name__


def _with_unit(v: float, unit: str) -> str:
    s = f"{v:.10g}"
    if not unit:
        return s
    return s + ("" if unit == "°" else " ") + unit


# Checks on a raw (user-unit) number: return None if fine, else a reason fragment.
Check = Callable[[float, str], "str | None"]


def _gt(lo: float) -> Check:
    return lambda v, u: None if v > lo else f"must be > {_with_unit(lo, u)}, got {_with_unit(v, u)}"


def _ge(lo: float) -> Check:
    return lambda v, u: None if v >= lo else f"must be ≥ {_with_unit(lo, u)}, got {_with_unit(v, u)}"


def _within(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> Check:
    def check(v, u):
        ok_lo = v > lo if lo_open else v >= lo
        ok_hi = v < hi if hi_open else v <= hi
        if ok_lo and ok_hi:
            return None
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        return f"must be in {lb}{lo:g}, {hi:g}{rb}{' ' + u if u and u != '°' else u}, got {_with_unit(v, u)}"
    return check


def _item(kind: str, index: int, raw: Any = None, name_key: str = "name") -> str:
    """``gear[3] (third_wheel)``: index in file order (from 0) and, when the item has a
    valid name (for a drag: its gear), that name."""
    name = raw.get(name_key) if isinstance(raw, dict) else raw
    if isinstance(name, str) and _NAME_RE.fullmatch(name):
        return f"{kind}[{index}] ({name})"
    return f"{kind}[{index}]"


class _Table:
    """One TOML table being read: rejects keys outside its schema on construction,
    then typed getters that check values and convert units to SI."""

    def __init__(self, loader: "_Loader", data: dict, path: str, kind: str):
        self.loader = loader
        self.data = data
        self.path = path
        self.kind = kind
        self.known = _SCHEMA[kind]
        for key in data:
            if key not in self.known:
                close = difflib.get_close_matches(key, self.known, n=1, cutoff=0.6)
                hint = f"; did you mean '{close[0]}'?" if close else ""
                self.fail(key, f"unknown key {_key_text(key, quote=True)}{hint} (allowed here: {', '.join(self.known)})")

    # -- plumbing
    def field(self, key: str) -> str:
        key = _key_text(key)
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key: str | None, reason: str):
        self.loader.fail(self.field(key) if key else self.path, reason)

    def has(self, key: str) -> bool:
        if key not in self.known:  # a programming error in this module, not in the case
            raise KeyError(f"key {key!r} is not in the schema of [{self.kind}]")
        return key in self.data

    def _get(self, key: str, default: Any, what: str) -> tuple[bool, Any]:
        """(present, value): the raw value if the key is there, else the default
        (and a "missing" error if there is none)."""
        if self.has(key):
            return True, self.data[key]
        if default is _MISSING:
            self.fail(key, f"required field is missing ({what})")
        return False, default

    def _check(self, key: str, v: float, check: Check | None, unit: str = "") -> None:
        if check is not None:
            reason = check(v, unit)
            if reason:
                self.fail(key, reason)

    # -- getters
    def number(self, key: str, default: Any = _MISSING, check: Check | None = None,
               what: str = "a number") -> Any:
        """The number converted to SI by the key's unit suffix (``_mm`` → m, ...);
        when absent, ``default`` as it is (so give defaults in SI)."""
        present, v = self._get(key, default, what)
        if not present:
            return v
        v = self.loader.finite(self.field(key), v)
        factor, unit = _unit_of(key)
        self._check(key, v, check, unit)
        self.loader.plausible(self.field(key), self.kind, key, v)
        return v * factor

    def integer(self, key: str, default: Any = _MISSING, check: Check | None = None,
                what: str = "an integer") -> Any:
        present, v = self._get(key, default, what)
        if not present:
            return v
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(key, f"expected an integer, got {_type_name(v)}")
        self.loader.plausible(self.field(key), self.kind, key, v)
        self._check(key, v, check)
        return v

    def string(self, key: str, default: Any = _MISSING, choices: tuple[str, ...] | None = None,
               what: str = "a string") -> Any:
        present, v = self._get(key, default, what)
        if not present:
            return v
        if not isinstance(v, str):
            self.fail(key, f"expected a string, got {_type_name(v)}")
        if choices is not None and v not in choices:
            opts = " | ".join(f'"{c}"' for c in choices)
            self.fail(key, f"must be one of {opts}, got {v!r}")
        return v

    def name(self, key: str = "name") -> str:
        v = self.string(key, what="a name")
        if not _NAME_RE.fullmatch(v):
            self.fail(key, f"{v!r} is not a valid name: use letters, digits, '_' and '-' only "
                           "(names become channel paths such as gear/<name>/speed)")
        return v

    def number_item(self, key: str, j: int, v: Any, plausible: tuple[str, str] | None = None) -> float:
        """Entry ``j`` of the array of numbers ``key``, finite and in the plausible
        range of ``key`` (or of ``plausible`` = (kind, key)); in the key's unit."""
        field = f"{self.field(key)}[{j}]"
        x = self.loader.finite(field, v)
        self.loader.plausible(field, *(plausible or (self.kind, key)), x)
        return x

    def boolean(self, key: str, default: Any = _MISSING) -> Any:
        present, v = self._get(key, default, "true or false")
        if present and not isinstance(v, bool):
            self.fail(key, f"expected true or false, got {_type_name(v)}")
        return v

    def subtable(self, key: str, kind: str) -> "_Table | None":
        if not self.has(key):
            return None
        v = self.data[key]
        if not isinstance(v, dict):
            self.fail(key, f"expected a table, got {_type_name(v)}")
        return _Table(self.loader, v, self.field(key), kind)

    def array(self, key: str, default: Any = _MISSING, what: str = "an array") -> Any:
        present, v = self._get(key, default, what)
        if present and not isinstance(v, list):
            self.fail(key, f"expected an array, got {_type_name(v)}")
        return v

    def strings(self, key: str, default: Any = _MISSING, what: str = "an array of names") -> Any:
        v = self.array(key, default, what)
        if v is default:
            return v
        for i, s in enumerate(v):
            if not isinstance(s, str):
                self.loader.fail(f"{self.field(key)}[{i}]", f"expected a name (string), got {_type_name(s)}")
        return list(v)


def _disc_properties(density: float, outer_d: float, inner_d: float, width: float) -> tuple[float, float, float]:
    """Mass [kg], polar and diametral (about a diameter through the centroid) inertia
    [kg·m²] of a hollow cylinder: m = ρ π (D² − d²) b / 4, J_p = m (D² + d²) / 8,
    J_d = m [3 (D² + d²) / 4 + b²] / 12."""
    D2, d2 = outer_d ** 2, inner_d ** 2
    m = density * math.pi * (D2 - d2) * width / 4.0
    return m, m * (D2 + d2) / 8.0, m * (3.0 * (D2 + d2) / 4.0 + width ** 2) / 12.0


def _disc_inertias_for_mass(m: float, outer_d: float, inner_d: float, width: float) -> tuple[float, float]:
    D2, d2 = outer_d ** 2, inner_d ** 2
    return m * (D2 + d2) / 8.0, m * (3.0 * (D2 + d2) / 4.0 + width ** 2) / 12.0


# ============================================================================ the loader
class _Loader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, reason: str):
        raise CaseError(self.source, field, reason)

    def finite(self, field: str, v: Any) -> float:
        """``v`` as a finite float, else a CaseError for ``field``."""
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(field, f"expected a number, got {_type_name(v)}")
        try:
            x = float(v)
        except OverflowError:
            self.fail(field, f"the integer {str(v)[:12]}… ({len(str(abs(v)))} digits) is too large for a number")
        if not math.isfinite(x):
            self.fail(field, f"must be a finite number, got {_fmt(x)}"
                             + (" (TOML reads a number beyond ±1.8e308 as infinite)" if math.isinf(x) else ""))
        return x

    def plausible(self, field: str, kind: str, key: str, v: float) -> None:
        """Refuse ``v`` (in the key's unit) outside ``PLAUSIBLE[(kind, key)]``."""
        bounds = PLAUSIBLE.get((kind, key))
        if bounds is None or bounds[0] <= v <= bounds[1]:
            return
        unit = _unit_of(key)[1]
        shown = f"{str(v)[:12]}… ({len(str(abs(v)))} digits)" if isinstance(v, int) and abs(v) > 10 ** 15 \
            else f"{v:.6g}"
        self.fail(field, f"{shown}{' ' + unit if unit else ''} is outside the plausible range "
                         f"{bounds[0]:g} … {bounds[1]:g}{' ' + unit if unit else ''} for this field "
                         "(docs/case-format.md); check the value and its unit")

    # -------------------------------------------------------------- top level
    def load(self, data: dict) -> Case:
        allowed = _TOP_LEVEL_TABLES + _TOP_LEVEL_ARRAYS
        for key, value in data.items():
            if key not in allowed:
                close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
                hint = f"; did you mean '{close[0]}'?" if close else ""
                self.fail(_key_text(key), f"unknown table {_key_text(key, quote=True)}{hint} "
                                          f"(allowed: {', '.join(allowed)})")
            if key in _TOP_LEVEL_ARRAYS and not (isinstance(value, list) and all(isinstance(x, dict) for x in value)):
                self.fail(key, f"must be an array of tables: write [[{key}]], not [{key}] or {key} = ...")
            if key in _TOP_LEVEL_TABLES and not isinstance(value, dict):
                self.fail(key, f"must be a single table: write [{key}], not [[{key}]] or {key} = ...")
        for key in ("case", "material", "shaft", "engine"):
            if key not in data:
                brackets = f"[[{key}]]" if key in _TOP_LEVEL_ARRAYS else f"[{key}]"
                self.fail(key, f"required table {brackets} is missing")

        name, description = self._read_case(_Table(self, data["case"], "case", "case"))
        materials = self._unique("material", [
            self._read_material(_Table(self, t, _item("material", i, t), "material"))
            for i, t in enumerate(data["material"])])
        mat_by = {m.name: m for m in materials}
        shafts = self._unique("shaft", [self._read_shaft(t, i, mat_by) for i, t in enumerate(data["shaft"])])
        shaft_by = {s.name: s for s in shafts}
        gears = self._unique("gear", [self._read_gear(t, i, shaft_by, mat_by)
                                      for i, t in enumerate(data.get("gear", []))])
        gear_by = {g.name: g for g in gears}
        discs = self._unique("disc", [self._read_disc(t, i, shaft_by, mat_by)
                                      for i, t in enumerate(data.get("disc", []))])
        meshes: list[GearMesh] = []
        for i, t in enumerate(data.get("mesh", [])):
            meshes.append(self._read_mesh(t, i, gear_by, shaft_by, meshes))
        self._unique("mesh", meshes)
        bearings = self._unique("bearing", [self._read_bearing(t, i, shaft_by)
                                            for i, t in enumerate(data.get("bearing", []))])
        syncs: list[Synchronizer] = []
        for i, t in enumerate(data.get("synchronizer", [])):
            syncs.append(self._read_synchronizer(t, i, shaft_by, gear_by, syncs))
        self._unique("synchronizer", syncs)
        sections = self._unique("section", [self._read_section(t, i, shaft_by)
                                            for i, t in enumerate(data.get("section", []))])
        gearbox = Gearbox(materials=tuple(materials), shafts=tuple(shafts), gears=tuple(gears),
                          meshes=tuple(meshes), bearings=tuple(bearings), synchronizers=tuple(syncs),
                          discs=tuple(discs), sections=tuple(sections))

        solver = self._read_solver(_Table(self, data.get("solver", {}), "solver", "solver"))
        engine = self._read_engine(_Table(self, data["engine"], "engine", "engine"), shaft_by)
        load = self._read_load(_Table(self, data["load"], "load", "load"), shaft_by) if "load" in data else None
        vehicle = (self._read_vehicle(_Table(self, data["vehicle"], "vehicle", "vehicle"), shaft_by, engine)
                   if "vehicle" in data else None)
        if load is not None and vehicle is not None:
            self.fail("vehicle", "a case has either a [load] torque or a [vehicle], not both "
                                 "(the vehicle's road load is its rolling_torque_Nm and viscous_Nm_s_per_rad)")
        drags = self._read_drags(data.get("drag", []), gear_by)
        shifts = self._read_shifts(data.get("shift", []), gearbox, solver)
        clutch = (self._read_clutch(_Table(self, data["clutch"], "clutch", "clutch"), engine, shifts, solver)
                  if "clutch" in data else None)
        manoeuvre = Manoeuvre(engine=engine, load=load, drags=drags, shifts=shifts, clutch=clutch,
                              vehicle=vehicle)
        case = Case(name=name, description=description, gearbox=gearbox, manoeuvre=manoeuvre,
                    solver=solver, source=None)
        if "housing" in data:
            case = on_housing(case, self._read_housing(_Table(self, data["housing"], "housing", "housing"), gearbox))
        return case

    def _unique(self, kind: str, items: list) -> list:
        seen: dict[str, int] = {}
        for i, it in enumerate(items):
            if it.name in seen:
                self.fail(_item(kind, i, it.name) + ".name",
                          f"duplicate {kind} name {it.name!r} (already used by {kind}[{seen[it.name]}])")
            seen[it.name] = i
        return items

    def _ref(self, t: _Table, key: str, pool: dict, kind: str) -> Any:
        v = t.string(key, what=f"the name of a {kind}")
        if v not in pool:
            known = ", ".join(repr(k) for k in pool) or "none defined"
            close = difflib.get_close_matches(v, list(pool), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            t.fail(key, f"unknown {kind} {v!r}{hint} (known: {known})")
        return pool[v]

    # -------------------------------------------------------------- [case]
    def _read_case(self, t: _Table) -> tuple[str, str]:
        name = t.name()
        description = t.string("description", "")
        return name, description

    # -------------------------------------------------------------- [[material]]
    def _read_material(self, t: _Table) -> Material:
        name = t.name()
        m = Material(
            name=name,
            youngs_modulus=t.number("youngs_modulus_GPa", check=_gt(0), what="Young's modulus [GPa]"),
            poisson_ratio=t.number("poisson_ratio", check=_within(-1, 0.5, True, True), what="Poisson ratio [-]"),
            density=t.number("density_kg_m3", check=_gt(0), what="density [kg/m³]"),
            tensile_strength=t.number("tensile_strength_MPa", None, check=_gt(0),
                                      what="ultimate tensile strength [MPa]"),
        )
        return m

    # -------------------------------------------------------------- [[shaft]]
    def _read_shaft(self, raw: dict, i: int, mat_by: dict) -> Shaft:
        t = _Table(self, raw, _item("shaft", i, raw), "shaft")
        name = t.name()
        pos = t.array("position_mm", what="[x, y] of the shaft axis in mm")
        if len(pos) != 2:
            t.fail("position_mm", f"expected two numbers [x, y] in mm, got {len(pos)} entries")
        pos = [t.number_item("position_mm", j, p) for j, p in enumerate(pos)]
        start = t.number("start_mm", 0.0)
        material = self._ref(t, "material", mat_by, "material")
        secs_raw = t.array("sections", what="array of {length_mm, outer_d_mm, inner_d_mm}")
        if not secs_raw:
            t.fail("sections", "a shaft needs at least one section")
        sections = []
        for j, s in enumerate(secs_raw):
            if not isinstance(s, dict):
                self.fail(f"{t.field('sections')}[{j}]",
                          f"expected a table {{length_mm = ..., outer_d_mm = ...}}, got {_type_name(s)}")
            st = _Table(self, s, f"{t.field('sections')}[{j}]", "shaft_section")
            length = st.number("length_mm", check=_gt(0), what="section length [mm]")
            outer = st.number("outer_d_mm", check=_gt(0), what="outer diameter [mm]")
            inner = st.number("inner_d_mm", 0.0, check=_ge(0))
            if inner >= outer:
                st.fail("inner_d_mm", f"inner diameter {inner * 1e3:g} mm must be smaller than the outer "
                                      f"diameter {outer * 1e3:g} mm")
            if inner > 0.0 and (outer - inner) / 2 < MIN_WALL_MM * 1e-3:
                st.fail("inner_d_mm", f"wall thickness {(outer - inner) / 2 * 1e3:g} mm of a hollow section is "
                                      f"below the plausible {MIN_WALL_MM:g} mm")
            if length / outer > MAX_SECTION_SLENDERNESS:
                st.fail("length_mm", f"a section {length * 1e3:g} mm long of {outer * 1e3:g} mm diameter is "
                                     f"{length / outer:.4g} diameters long; plausible ≤ {MAX_SECTION_SLENDERNESS:g} "
                                     "(split it or check the units)")
            sections.append(ShaftSection(length=length, outer_diameter=outer, inner_diameter=inner))
        extra = t.array("extra_stations_mm", [], what="array of axial positions in mm")
        stations = []
        total = sum(sec.length for sec in sections)
        widest = max(sec.outer_diameter for sec in sections)
        if total / widest > MAX_SHAFT_SLENDERNESS:
            t.fail("sections", f"the shaft is {total * 1e3:g} mm long and at most {widest * 1e3:g} mm thick: "
                               f"{total / widest:.4g} diameters; plausible ≤ {MAX_SHAFT_SLENDERNESS:g}")
        for j, z in enumerate(extra):
            z = t.number_item("extra_stations_mm", j, z, plausible=("shaft", "start_mm"))
            zm = z * 1e-3
            if not (start - _LENGTH_TOL <= zm <= start + total + _LENGTH_TOL):
                self.fail(f"{t.field('extra_stations_mm')}[{j}]",
                          f"{z:g} mm lies outside the shaft [{start * 1e3:g}, {(start + total) * 1e3:g}] mm")
            stations.append(zm)
        return Shaft(name=name, position=(float(pos[0]) * 1e-3, float(pos[1]) * 1e-3), start=start,
                     sections=tuple(sections), material=material, extra_stations=tuple(sorted(stations)),
                     damping_beta=t.number("damping_beta_s", 1.0e-6, check=_ge(0),
                                           what="stiffness-proportional damping β [s]"),
                     max_segment_length=t.number("max_segment_length_mm", None, check=_ge(0)))

    # -------------------------------------------------------------- [[gear]]
    def _read_gear(self, raw: dict, i: int, shaft_by: dict, mat_by: dict) -> Gear:
        t = _Table(self, raw, _item("gear", i, raw), "gear")
        name = t.name()
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        z = t.number("z_mm", what="axial position of the face-width centre [mm]")
        teeth = t.integer("teeth", check=_ge(5), what="number of teeth")
        module = t.number("normal_module_mm", check=_gt(0), what="normal module [mm]")
        width = t.number("face_width_mm", check=_gt(0), what="face width [mm]")
        alpha_n = t.number("normal_pressure_angle_deg", check=_within(0, 45, True, True),
                           what="normal pressure angle [°]")
        beta = t.number("helix_angle_deg", 0.0, check=_within(0, 45, False, False))
        hand = t.string("hand", "spur", choices=("right", "left", "spur"))
        if hand == "spur" and beta != 0.0:
            if t.has("hand"):
                t.fail("hand", f'"spur" needs helix_angle_deg = 0, got {beta * 180 / math.pi:g}°')
            t.fail("hand", f'required for a helical gear (helix_angle_deg = {beta * 180 / math.pi:g}°): '
                           'give "right" or "left"')
        if hand != "spur" and beta == 0.0:
            t.fail("helix_angle_deg", f'a {hand}-hand helical gear needs helix_angle_deg > 0 '
                                      '(use hand = "spur" for a spur gear)')
        shift = t.number("profile_shift", 0.0, check=_within(-2, 2))
        mount = t.string("mount", "fixed", choices=("fixed", "loose"))
        material = self._ref(t, "material", mat_by, "material") if t.has("material") else shaft.material

        # position on the shaft: the whole face width must sit on it
        lo, hi = z - width / 2, z + width / 2
        if lo < shaft.start - _LENGTH_TOL or hi > shaft.end + _LENGTH_TOL:
            t.fail("z_mm", f"gear face {lo * 1e3:g}…{hi * 1e3:g} mm (z = {z * 1e3:g} mm, face width "
                           f"{width * 1e3:g} mm) is outside its shaft {shaft.name!r}, which runs from "
                           f"{shaft.start * 1e3:g} to {shaft.end * 1e3:g} mm")

        # mass properties: given, or a disc of the pitch diameter with the seat as bore
        pitch_d = module * teeth / math.cos(beta)
        bore = shaft.section_at(z).outer_diameter
        mass = t.number("mass_kg", None, check=_gt(0))
        polar = t.number("polar_inertia_kg_m2", None, check=_gt(0))
        diametral = t.number("diametral_inertia_kg_m2", None, check=_gt(0))
        if mass is None or polar is None or diametral is None:
            if bore >= pitch_d:
                t.fail("mass_kg", f"cannot compute the gear body's mass: the shaft seat diameter "
                                  f"{bore * 1e3:g} mm is not smaller than the pitch diameter "
                                  f"{pitch_d * 1e3:.4g} mm; give mass_kg, polar_inertia_kg_m2 and "
                                  "diametral_inertia_kg_m2, or correct the shaft")
            if mass is None:
                m_disc, jp, jd = _disc_properties(material.density, pitch_d, bore, width)
                mass = m_disc
            else:
                jp, jd = _disc_inertias_for_mass(mass, pitch_d, bore, width)
            polar = jp if polar is None else polar
            diametral = jd if diametral is None else diametral

        bt = t.subtable("bushing", "bushing")
        if bt is None:
            bushing = Bushing()
        else:
            if mount != "loose":
                t.fail("bushing", 'only a loose gear (mount = "loose") runs on a bushing; '
                                  f'this gear is mount = "{mount}"')
            d = Bushing()
            bushing = Bushing(
                radial_stiffness=bt.number("radial_stiffness_N_per_m", d.radial_stiffness, check=_gt(0)),
                axial_stiffness=bt.number("axial_stiffness_N_per_m", d.axial_stiffness, check=_gt(0)),
                tilt_stiffness=bt.number("tilt_stiffness_Nm_per_rad", d.tilt_stiffness, check=_ge(0)),
                radial_damping=bt.number("radial_damping_N_s_per_m", d.radial_damping, check=_ge(0)),
                axial_damping=bt.number("axial_damping_N_s_per_m", d.axial_damping, check=_ge(0)),
                tilt_damping=bt.number("tilt_damping_Nm_s_per_rad", d.tilt_damping, check=_ge(0)),
            )
        return Gear(name=name, shaft=shaft.name, z_position=z, teeth=teeth, normal_module=module,
                    face_width=width, normal_pressure_angle=alpha_n, helix_angle=beta, hand=hand,
                    profile_shift=shift, mount=mount, material=material, mass=mass,
                    polar_inertia=polar, diametral_inertia=diametral, bushing=bushing)

    # -------------------------------------------------------------- [[disc]]
    def _read_disc(self, raw: dict, i: int, shaft_by: dict, mat_by: dict) -> Disc:
        """A disc by its geometry (outer_d_mm, width_mm, inner_d_mm = the seat's
        diameter, material = the shaft's) or by mass_kg, polar_inertia_kg_m2 and
        diametral_inertia_kg_m2 (all three)."""
        t = _Table(self, raw, _item("disc", i, raw), "disc")
        name = t.name()
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        z = _z_on_shaft(t, shaft, "disc", "axial position of the disc centre [mm]")
        given = [k for k in ("mass_kg", "polar_inertia_kg_m2", "diametral_inertia_kg_m2") if t.has(k)]
        shape = [k for k in ("outer_d_mm", "inner_d_mm", "width_mm", "material") if t.has(k)]
        if given and shape:
            t.fail(shape[0], f"give the disc either by its geometry or by {', '.join(given)}, not both")
        if given:
            mass = t.number("mass_kg", what="disc mass [kg] (with polar_ and diametral_inertia_kg_m2)",
                            check=_gt(0))
            polar = t.number("polar_inertia_kg_m2", what="polar inertia [kg·m²]", check=_gt(0))
            diametral = t.number("diametral_inertia_kg_m2", what="diametral inertia [kg·m²]", check=_gt(0))
        else:
            outer = t.number("outer_d_mm", what="outer diameter [mm] (or give mass_kg and the inertias)",
                             check=_gt(0))
            width = t.number("width_mm", what="axial width [mm]", check=_gt(0))
            inner = t.number("inner_d_mm", shaft.section_at(z).outer_diameter, check=_ge(0))
            if inner >= outer:
                t.fail("inner_d_mm" if t.has("inner_d_mm") else "outer_d_mm",
                       f"the disc's bore {inner * 1e3:g} mm (default: the shaft seat) must be smaller than its "
                       f"outer diameter {outer * 1e3:g} mm")
            material = self._ref(t, "material", mat_by, "material") if t.has("material") else shaft.material
            mass, polar, diametral = _disc_properties(material.density, outer, inner, width)
        return Disc(name=name, shaft=shaft.name, z_position=z, mass=mass, polar_inertia=polar,
                    diametral_inertia=diametral)

    # -------------------------------------------------------------- [[section]]
    def _read_section(self, raw: dict, i: int, shaft_by: dict) -> StressSection:
        """A shaft section whose internal forces and nominal stresses become channels
        (section/<name>/...), with its stress-concentration factors."""
        t = _Table(self, raw, _item("section", i, raw), "section")
        name = t.name()
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        z = _z_on_shaft(t, shaft, "section", "axial position of the section [mm]")
        kt = t.number("torsion_factor", 1.0, check=_ge(1), what="stress-concentration factor in torsion [-]")
        kb = t.number("bending_factor", 1.0, check=_ge(1), what="stress-concentration factor in bending [-]")
        return StressSection(name=name, shaft=shaft.name, z_position=min(max(z, shaft.start), shaft.end),
                             torsion_factor=kt, bending_factor=kb)

    # -------------------------------------------------------------- [[mesh]]
    def _read_mesh(self, raw: dict, i: int, gear_by: dict, shaft_by: dict, earlier: list) -> GearMesh:
        t = _Table(self, raw, _item("mesh", i, raw), "mesh")
        name = t.name()
        names = t.strings("gears", what="[pinion, wheel] gear names")
        if len(names) != 2:
            t.fail("gears", f"expected exactly two gear names [pinion, wheel], got {len(names)}: {names!r}")
        for j, gname in enumerate(names):
            if gname not in gear_by:
                close = difflib.get_close_matches(gname, list(gear_by), n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                self.fail(f"{t.field('gears')}[{j}]", f"unknown gear {gname!r}{hint} "
                                                       f"(known: {', '.join(map(repr, gear_by)) or 'none'})")
        if names[0] == names[1]:
            t.fail("gears", f"a gear cannot mesh with itself ({names[0]!r} twice)")
        g1, g2 = gear_by[names[0]], gear_by[names[1]]
        for other in earlier:
            if {other.pinion, other.wheel} == {g1.name, g2.name}:
                t.fail("gears", f"gears {g1.name!r} and {g2.name!r} already mesh in mesh {other.name!r}")
        self._check_pair(t, g1, g2, shaft_by)

        backlash = t.number("backlash_mm", check=_ge(0), what="normal backlash j_bn [mm]")
        model = None
        if t.has("stiffness"):
            if not isinstance(t.data["stiffness"], str):
                t.fail("stiffness", f'expected "castigliano" | "iso6336" | "hertz", got '
                                    f"{_type_name(t.data['stiffness'])}; give a number as stiffness_N_per_m")
            model = t.string("stiffness", choices=MESH_STIFFNESS_MODELS)
        k_number = t.number("stiffness_N_per_m", None, check=_gt(0))
        if model is not None and k_number is not None:
            t.fail("stiffness_N_per_m", f"give either stiffness = {model!r} or stiffness_N_per_m, not both")
        stiffness: str | float = k_number if k_number is not None else (model or "castigliano")
        ratio = t.number("damping_ratio", None, check=_within(0, 1))
        damping = t.number("damping_N_s_per_m", None, check=_ge(0))
        if ratio is not None and damping is not None:
            t.fail("damping_N_s_per_m", "give either damping_ratio or damping_N_s_per_m, not both")
        time_varying = t.boolean("time_varying", k_number is None)
        te = t.array("transmission_error_um", [], what="peak amplitudes [µm] at 1, 2, ... x the mesh frequency")
        transmission_error = tuple(1e-6 * t.number_item("transmission_error_um", j, v) for j, v in enumerate(te))

        it = t.subtable("impact", "impact")
        if it is None:
            impact = ImpactParameters()
        else:
            d = ImpactParameters()
            exponent = it.number("exponent", d.exponent, check=_within(1, 3))
            k_mm = it.number("stiffness_N_per_mm_e", None, check=_gt(0))
            impact = ImpactParameters(
                stiffness=None if k_mm is None else k_mm * 1e3 ** exponent,  # N/mm^e → N/m^e
                exponent=exponent,
                max_damping=it.number("max_damping_N_s_per_mm", d.max_damping, check=_ge(0)),
                penetration_depth=it.number("penetration_depth_mm", d.penetration_depth, check=_gt(0)),
            )
        return GearMesh(name=name, pinion=g1.name, wheel=g2.name, backlash=backlash, stiffness=stiffness,
                        damping_ratio=GearMesh.damping_ratio if ratio is None else ratio,
                        time_varying=time_varying, impact=impact, damping=damping,
                        transmission_error=transmission_error)

    def _check_pair(self, t: _Table, g1: Gear, g2: Gear, shaft_by: dict) -> None:
        deg = 180.0 / math.pi
        pair = f"gears {g1.name!r} and {g2.name!r}"
        if g1.shaft == g2.shaft:
            t.fail("gears", f"{pair} are both on shaft {g1.shaft!r}; meshing gears must be on two "
                            "different (parallel) shafts")
        if not math.isclose(g1.normal_module, g2.normal_module, rel_tol=1e-9):
            t.fail("gears", f"{pair} have different normal modules ({g1.normal_module * 1e3:g} mm and "
                            f"{g2.normal_module * 1e3:g} mm); meshing gears need the same normal module")
        if not math.isclose(g1.normal_pressure_angle, g2.normal_pressure_angle, rel_tol=1e-9):
            t.fail("gears", f"{pair} have different normal pressure angles "
                            f"({g1.normal_pressure_angle * deg:g}° and {g2.normal_pressure_angle * deg:g}°); "
                            "meshing gears need the same one")
        if (g1.hand == "spur") != (g2.hand == "spur"):
            t.fail("gears", f"{pair} cannot mesh: one is spur, the other helical "
                            f'(hand = "{g1.hand}" and "{g2.hand}")')
        if g1.hand != "spur":
            if g1.hand == g2.hand:
                t.fail("gears", f'{pair} are both {g1.hand}-hand; external helical gears must have opposite '
                                f'hands (one "right", one "left")')
            if not math.isclose(g1.helix_angle, g2.helix_angle, rel_tol=1e-9):
                t.fail("gears", f"{pair} have different helix angles ({g1.helix_angle * deg:g}° and "
                                f"{g2.helix_angle * deg:g}°); meshing helical gears need equal angles")
        if abs(g1.z_position - g2.z_position) >= (g1.face_width + g2.face_width) / 2 - _LENGTH_TOL:
            t.fail("gears", f"{pair} do not overlap axially: faces centred at z = {g1.z_position * 1e3:g} mm "
                            f"and {g2.z_position * 1e3:g} mm with widths {g1.face_width * 1e3:g} and "
                            f"{g2.face_width * 1e3:g} mm")
        geo = [GearGeometry(teeth=g.teeth, normal_module=g.normal_module,
                            normal_pressure_angle=g.normal_pressure_angle, helix_angle=g.helix_angle,
                            profile_shift=g.profile_shift) for g in (g1, g2)]
        try:
            a_w, alpha_wt = working_centre_distance(geo[0], geo[1])
        except ValueError as exc:
            t.fail("gears", f"{pair}: no working centre distance ({exc})")
        s1, s2 = shaft_by[g1.shaft], shaft_by[g2.shaft]
        dist = math.hypot(s2.position[0] - s1.position[0], s2.position[1] - s1.position[1])
        if abs(dist - a_w) > CENTRE_DISTANCE_TOLERANCE:
            t.fail("gears", f"centre distance mismatch: the axes of shafts {s1.name!r} "
                            f"({s1.position[0] * 1e3:g}, {s1.position[1] * 1e3:g}) mm and {s2.name!r} "
                            f"({s2.position[0] * 1e3:g}, {s2.position[1] * 1e3:g}) mm are {dist * 1e3:.4f} mm "
                            f"apart, but {pair} (z = {g1.teeth}/{g2.teeth}, x = {g1.profile_shift:g}/"
                            f"{g2.profile_shift:g}) have the working centre distance a_w = {a_w * 1e3:.4f} mm "
                            f"(α_wt = {alpha_wt * 180 / math.pi:.3f}°); they must agree within "
                            f"{CENTRE_DISTANCE_TOLERANCE * 1e3:g} mm (move a shaft or change the profile shifts)")

    # -------------------------------------------------------------- [[bearing]]
    def _read_bearing(self, raw: dict, i: int, shaft_by: dict) -> Bearing:
        t = _Table(self, raw, _item("bearing", i, raw), "bearing")
        name = t.name()
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        z = _z_on_shaft(t, shaft, "bearing", "axial position of the bearing centre [mm]")
        b = Bearing(
            name=name, shaft=shaft.name, z_position=z,
            radial_stiffness=t.number("radial_stiffness_N_per_m", check=_gt(0), what="radial stiffness [N/m]"),
            axial_stiffness=t.number("axial_stiffness_N_per_m", check=_ge(0),
                                     what="axial stiffness [N/m] (0 for a floating bearing)"),
            tilt_stiffness=t.number("tilt_stiffness_Nm_per_rad", 0.0, check=_ge(0)),
            radial_damping=t.number("radial_damping_N_s_per_m", 0.0, check=_ge(0)),
            axial_damping=t.number("axial_damping_N_s_per_m", 0.0, check=_ge(0)),
            tilt_damping=t.number("tilt_damping_Nm_s_per_rad", 0.0, check=_ge(0)),
            radial_clearance=t.number("radial_clearance_mm", 0.0, check=_ge(0)),
            width=t.number("width_mm", None, check=_gt(0), what="axial width of the bearing seat [mm]"),
        )
        if b.width is not None and (z - b.width / 2 < shaft.start - _LENGTH_TOL or z + b.width / 2 > shaft.end + _LENGTH_TOL):
            t.fail("width_mm", f"bearing seat {(z - b.width / 2) * 1e3:g}…{(z + b.width / 2) * 1e3:g} mm is not on its "
                               f"shaft {shaft.name!r} ({shaft.start * 1e3:g} to {shaft.end * 1e3:g} mm)")
        return b

    # -------------------------------------------------------------- [[synchronizer]]
    def _read_synchronizer(self, raw: dict, i: int, shaft_by: dict, gear_by: dict, earlier: list) -> Synchronizer:
        t = _Table(self, raw, _item("synchronizer", i, raw), "synchronizer")
        name = t.name()
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        names = t.strings("gears", what="names of the loose gears it can lock")
        if not names:
            t.fail("gears", "a synchronizer must be able to lock at least one gear")
        for j, gname in enumerate(names):
            f = f"{t.field('gears')}[{j}]"
            if gname not in gear_by:
                self.fail(f, f"unknown gear {gname!r} (known: {', '.join(map(repr, gear_by)) or 'none'})")
            g = gear_by[gname]
            if names.index(gname) != j:
                self.fail(f, f"gear {gname!r} is listed twice")
            if g.mount != "loose":
                self.fail(f, f'gear {gname!r} is mount = "{g.mount}"; a synchronizer locks loose gears only')
            if g.shaft != shaft.name:
                self.fail(f, f"gear {gname!r} is on shaft {g.shaft!r}, not on the synchronizer's shaft "
                             f"{shaft.name!r}")
            for other in earlier:
                if gname in other.gears:
                    self.fail(f, f"gear {gname!r} already belongs to synchronizer {other.name!r}")
        s = Synchronizer(
            name=name, shaft=shaft.name, gears=tuple(names),
            stiffness=t.number("stiffness_Nm_per_rad", Synchronizer.stiffness, check=_gt(0)),
            damping=t.number("damping_Nm_s_per_rad", Synchronizer.damping, check=_ge(0)),
            model=t.string("model", Synchronizer.model, choices=("spring", "friction")),
            capacity=t.number("capacity_Nm", Synchronizer.capacity, check=_gt(0)),
            slip_speed=t.number("slip_speed_rad_s", Synchronizer.slip_speed, check=_gt(0)),
            engage_time=t.number("engage_time_s", Synchronizer.engage_time, check=_ge(0)),
        )
        return s

    # -------------------------------------------------------------- [solver]
    def _read_solver(self, t: _Table) -> SolverSettings:
        d = SolverSettings()
        s = SolverSettings(
            end_time=t.number("end_time_s", d.end_time, check=_gt(0)),
            step_size=t.number("step_size_s", d.step_size, check=_gt(0)),
            output_period=t.number("output_period_s", d.output_period, check=_gt(0)),
            integrator=t.string("integrator", d.integrator, choices=INTEGRATORS),
            spectral_radius=t.number("spectral_radius", d.spectral_radius, check=_within(0, 1)),
            newton_tolerance=t.number("newton_tolerance", d.newton_tolerance, check=_within(0, 1e-2, True)),
            mesh_size=t.number("mesh_size_mm", None, check=_gt(0), what="Tet10 element size [mm]"),
            fixed_interface_modes=t.integer("fixed_interface_modes", d.fixed_interface_modes, check=_ge(0)),
            fixed_interface_cutoff=t.number("fixed_interface_cutoff_hz", None, check=_gt(0),
                                            what="modal superelement: highest kept mode [Hz]"),
            modal_formulation=t.string("modal_formulation", d.modal_formulation, choices=("superelement", "ffrf")),
            max_segment_length=t.number("max_segment_length_mm", d.max_segment_length, check=_ge(0)),
            shear_coefficient=t.string("shear_coefficient", d.shear_coefficient, choices=("hutchinson", "cowper")),
        )
        if not s.step_size < s.output_period:
            t.fail("step_size_s", f"step size {s.step_size:g} s must be smaller than the output period "
                                  f"{s.output_period:g} s")
        if not s.output_period <= s.end_time:
            t.fail("output_period_s", f"output period {s.output_period:g} s must not exceed the end time "
                                      f"{s.end_time:g} s")
        if s.end_time / s.step_size > MAX_STEPS:
            t.fail("step_size_s", f"{s.end_time:g} s at steps of {s.step_size:g} s is {s.end_time / s.step_size:.3g} "
                                  f"steps; plausible ≤ {MAX_STEPS:.0e}")
        if s.end_time / s.output_period > MAX_SAMPLES:
            t.fail("output_period_s", f"{s.end_time:g} s sampled every {s.output_period:g} s is "
                                      f"{s.end_time / s.output_period:.3g} samples per channel; plausible ≤ "
                                      f"{MAX_SAMPLES:.0e} (raise output_period_s)")
        return s

    # -------------------------------------------------------------- [engine]
    def _read_engine(self, t: _Table, shaft_by: dict) -> EngineExcitation:
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        mode = t.string("mode", choices=("speed", "torque"), what='"speed" or "torque"')
        profile = self._read_speed_profile(t, mode)
        if profile and t.has("mean_speed_rpm"):
            t.fail("mean_speed_rpm", "give either mean_speed_rpm or speed_profile_rpm, not both "
                                     "(the profile's first speed is the initial mean speed)")
        speed = profile[0][1] if profile else t.number(
            "mean_speed_rpm", check=_gt(0) if mode == "speed" else _ge(0),
            what="mean (speed mode) or initial (torque mode) speed [rpm]")
        order = t.number("order", 2.0, check=_gt(0))
        only = {"acceleration_amplitude_rad_s2": "speed", "mean_torque_Nm": "torque",
                "torque_amplitude_Nm": "torque"}
        for key, m in only.items():
            if t.has(key) and m != mode:
                t.fail(key, f'only used in mode = "{m}"; this engine is mode = "{mode}" (remove the key)')
        acc = t.number("acceleration_amplitude_rad_s2", 0.0, check=_ge(0))
        if mode == "torque":
            torque = t.number("mean_torque_Nm", what='mean engine torque [N·m] (mode = "torque")')
        else:
            torque = 0.0
        amp = t.number("torque_amplitude_Nm", 0.0, check=_ge(0))
        if t.has("inertia_kg_m2") and mode != "torque":
            t.fail("inertia_kg_m2", 'only used in mode = "torque": a speed-prescribed engine turns at its '
                                    "speed whatever its inertia (remove the key, or use mode = \"torque\")")
        inertia = t.number("inertia_kg_m2", 0.0, check=_ge(0), what="engine inertia [kg·m²]")
        slowest = min(w for _, w in profile) if profile else speed
        if mode == "speed" and acc > 0 and acc / (order * slowest) >= slowest:
            t.fail("acceleration_amplitude_rad_s2",
                   f"with a = {acc:g} rad/s² at order {order:g} and {slowest * 60 / (2 * math.pi):g} rpm the "
                   f"speed ripple a/(nΩ) = {acc / (order * slowest):.4g} rad/s exceeds the mean speed "
                   f"{slowest:.4g} rad/s: the shaft would turn backwards")
        return EngineExcitation(shaft=shaft.name, mode=mode, mean_speed=speed, order=order,
                                acceleration_amplitude=acc, mean_torque=torque, torque_amplitude=amp,
                                speed_profile=profile, inertia=inertia)

    def _read_speed_profile(self, t: _Table, mode: str) -> tuple[tuple[float, float], ...]:
        """[[t_s, rpm], ...]: times strictly ascending from 0, speeds > 0 → SI."""
        key = "speed_profile_rpm"
        if not t.has(key):
            return ()
        if mode != "speed":
            t.fail(key, f'only used in mode = "speed"; this engine is mode = "{mode}" (remove the key)')
        raw = t.array(key, what="[[time_s, rpm], ...]")
        if not raw:
            t.fail(key, "needs at least one point [time_s, rpm]")
        out: list[tuple[float, float]] = []
        for i, pt in enumerate(raw):
            f = f"{t.field(key)}[{i}]"
            if (not isinstance(pt, list) or len(pt) != 2
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pt)):
                self.fail(f, f"expected a point [time_s, rpm] (two numbers), got {pt!r}")
            ti = self.finite(f, pt[0])
            rpm = t.number_item(key, i, pt[1])
            if ti > 1e5:
                self.fail(f, f"time {ti:g} s is outside the plausible range 0 … 1e+05 s")
            if i == 0 and ti != 0.0:
                self.fail(f, f"the profile starts at time 0 s, got {ti:g} s")
            if out and not ti > out[-1][0]:
                self.fail(f, f"times must be strictly ascending: {ti:g} s follows {out[-1][0]:g} s")
            if not rpm > 0.0:
                self.fail(f, f"the engine speed must be > 0 rpm, got {rpm:g}")
            out.append((ti, rpm * 2.0 * math.pi / 60.0))
        return tuple(out)

    # -------------------------------------------------------------- [clutch]
    def _read_clutch(self, t: _Table, engine: EngineExcitation, shifts: tuple[ShiftEvent, ...],
                     solver: SolverSettings) -> Clutch:
        if engine.mode != "speed":
            t.fail(None, 'a clutch needs the engine in mode = "speed" (the clutch couples the '
                         'prescribed engine speed to the input shaft)')
        d = Clutch(capacity=1.0)
        c = Clutch(
            capacity=t.number("capacity_Nm", check=_gt(0), what="friction-torque capacity when closed [N·m]"),
            slip_speed=t.number("slip_speed_rad_s", d.slip_speed, check=_gt(0)),
            disc_inertia=t.number("disc_inertia_kg_m2", d.disc_inertia, check=_gt(0)),
            damper_stiffness=t.number("damper_stiffness_Nm_per_rad", d.damper_stiffness, check=_gt(0)),
            damper_damping=t.number("damper_damping_Nm_s_per_rad", d.damper_damping, check=_ge(0)),
            open_time=t.number("open_time_s", d.open_time, check=_gt(0)),
            hold_time=t.number("hold_time_s", d.hold_time, check=_ge(0)),
            close_time=t.number("close_time_s", d.close_time, check=_gt(0)),
        )
        # every shift at t > 0 runs open -> hold -> close; the windows must not overlap
        previous_end = 0.0
        for i, ev in enumerate(shifts):
            if ev.time <= 0.0:
                continue
            start = ev.time - c.open_time
            if start < previous_end - 1e-12:
                t.fail("open_time_s", f"the clutch opens {c.open_time:g} s before the shift at {ev.time:g} s, "
                                      f"i.e. at {start:g} s, before the previous shift's clutch is closed again "
                                      f"({previous_end:g} s): shorten open/hold/close times or space the shifts")
            previous_end = ev.time + c.hold_time + c.close_time
        return c

    # -------------------------------------------------------------- [vehicle]
    def _read_vehicle(self, t: _Table, shaft_by: dict, engine: EngineExcitation) -> Vehicle:
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        if shaft.name == engine.shaft:
            t.fail("shaft", f"shaft {shaft.name!r} is the engine's; the vehicle sits behind the output shaft")
        d = Vehicle(shaft="", inertia=1.0)
        return Vehicle(
            shaft=shaft.name,
            inertia=t.number("inertia_kg_m2", check=_gt(0),
                             what="vehicle mass x wheel radius², reflected to the shaft [kg·m²]"),
            driveshaft_stiffness=t.number("driveshaft_stiffness_Nm_per_rad", d.driveshaft_stiffness, check=_gt(0)),
            driveshaft_damping=t.number("driveshaft_damping_Nm_s_per_rad", d.driveshaft_damping, check=_ge(0)),
            rolling_torque=t.number("rolling_torque_Nm", d.rolling_torque, check=_ge(0)),
            smoothing_speed=t.number("smoothing_speed_rad_s", d.smoothing_speed, check=_gt(0)),
            viscous=t.number("viscous_Nm_s_per_rad", d.viscous, check=_ge(0)),
            wheel_radius=t.number("wheel_radius_mm", None, check=_gt(0), what="rolling radius of the wheels [mm]"),
        )

    # -------------------------------------------------------------- [housing]
    def _read_housing(self, t: _Table, gearbox: Gearbox) -> Housing:
        kind = t.string("kind", choices=HOUSING_KINDS,
                        what='the kind of housing: "rigid", "box" or "mesh_file"')
        for key, kinds in _HOUSING_KEY_KINDS.items():
            if t.has(key) and kind not in kinds:
                t.fail(key, f'not a key of kind = "{kind}" (it belongs to kind = '
                            + " / ".join(f'"{k}"' for k in kinds) + ")")
        names = [b.name for b in gearbox.bearings]
        listed = t.strings("bearings", names, what="names of the bearings on the housing")
        if not listed:
            t.fail("bearings", "the housing carries no bearing: list at least one, or leave out [housing]")
        for j, name in enumerate(listed):
            if name not in names:
                close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                self.fail(f"{t.field('bearings')}[{j}]", f"unknown bearing {name!r}{hint} "
                                                        f"(known: {', '.join(map(repr, names)) or 'none defined'})")
            if listed.index(name) != j:
                self.fail(f"{t.field('bearings')}[{j}]", f"bearing {name!r} is listed twice")
        mounts, feet, paths, sets = self._read_mounts(t, names, kind)
        if kind == "rigid":
            housing = Housing(
                kind=kind, mass=t.number("mass_kg", check=_gt(0), what="mass of the housing [kg]"),
                inertia=self._triple(t, "inertia_kg_m2", _MISSING, _gt(0),
                                     "[Ixx, Iyy, Izz] about the centre of mass [kg·m²]"),
                centre=self._triple(t, "centre_mm", _MISSING, None, "[x, y, z] of the centre of mass [mm]"),
                mounts=tuple(mounts), bearings=tuple(listed))
        elif kind == "box":
            housing = self._read_box(t, gearbox, tuple(listed), tuple(mounts), feet, paths)
        else:
            housing = self._read_mesh_file(t, gearbox, tuple(listed), tuple(mounts), sets)
        free = free_directions(housing)
        if free:
            t.fail("mount", f"the mounts leave the housing free to move ({', '.join(free)}): their "
                            "stiffness to ground must hold all six rigid-body motions")
        return housing

    def _read_mounts(self, t: _Table, names: list, kind: str):
        """The ``[[housing.mount]]`` items: (mounts, their feet (kind "box"), their field paths)."""
        raws = t.array("mount", [], what="[[housing.mount]] items: the housing's mounts to ground")
        if not raws:
            t.fail("mount", "a housing needs mounts: without any it floats free (its six rigid-body motions "
                            "have no stiffness to ground); add [[housing.mount]] items")
        mounts: list[HousingMount] = []
        feet: list[FootSpec] = []
        paths: list[str] = []
        sets: list[str | None] = []
        for i, raw in enumerate(raws):
            if not isinstance(raw, dict):
                self.fail(f"{t.field('mount')}[{i}]", f"expected a table ([[housing.mount]]), got {_type_name(raw)}")
            mt = _Table(self, raw, _item(t.field("mount"), i, raw), "housing_mount")
            paths.append(mt.path)
            mounts.append(HousingMount(
                name=mt.name(),
                position=self._triple(mt, "position_mm", _MISSING, None, "[x, y, z] of the mount [mm]"),
                stiffness=self._triple(mt, "stiffness_N_per_m", _MISSING, _ge(0), "[kx, ky, kz] to ground [N/m]"),
                damping=self._triple(mt, "damping_N_s_per_m", (0.0,) * 3, _ge(0), "[cx, cy, cz] [N·s/m]"),
                rotational_stiffness=self._triple(mt, "rotational_stiffness_Nm_per_rad", (0.0,) * 3, _ge(0),
                                                  "[about x, y, z] [N·m/rad]"),
                rotational_damping=self._triple(mt, "rotational_damping_Nm_s_per_rad", (0.0,) * 3, _ge(0),
                                                "[about x, y, z] [N·m·s/rad]")))
            if mounts[-1].name in names:
                mt.fail("name", f"mount name {mounts[-1].name!r} is also a bearing's; the housing's seats "
                                "and mounts share one name space (channels housing/mount/<name>)")
            for key, kinds in _MOUNT_KEY_KINDS.items():
                if mt.has(key) and kind not in kinds:
                    mt.fail(key, {"rigid": 'a foot on a wall is for kind = "box"; a rigid housing\'s mount is a '
                                           'point',
                                  "box": 'a node set of the mesh file is for kind = "mesh_file"; a box\'s mount '
                                         'is a foot on a wall',
                                  "mesh_file": 'a foot on a wall is for kind = "box"; a mesh file\'s mount is '
                                               'its node set'}[kind])
            if kind != "box":
                sets.append(mt.string("set", mounts[-1].name, what="the mesh file's node set of the mount")
                            if kind == "mesh_file" else None)
                continue
            wall = mt.string("wall", choices=("x-", "x+", "y-", "y+", "z-", "z+"))
            pad = mt.array("pad_mm", [50.0, 50.0], what="[a, b] of the foot's pad [mm]")
            if len(pad) != 2:
                mt.fail("pad_mm", f"expected two numbers [a, b] in mm (the pad along the wall's two in-plane "
                                  f"axes), got {len(pad)} entries")
            pad = [mt.number_item("pad_mm", j, p) for j, p in enumerate(pad)]
            for j, p in enumerate(pad):
                if not p > 0:
                    self.fail(f"{mt.field('pad_mm')}[{j}]", f"must be > 0 mm, got {p:g}")
            feet.append(FootSpec(wall, (pad[0] * 1e-3, pad[1] * 1e-3),
                                 mt.number("height_mm", None, check=_gt(0), what="height of the foot [mm]")))
        self._unique(t.field("mount"), mounts)
        return mounts, feet, paths, sets

    def _read_box(self, t: _Table, gearbox: Gearbox, listed: tuple, mounts: tuple, feet: list,
                  paths: list) -> Housing:
        """kind = "box": the box and its bosses and feet (flexgear/model/housing_box.py),
        built here so that every geometry rule is checked at load time."""
        material = self._ref(t, "material", {m.name: m for m in gearbox.materials}, "material")
        size = self._triple(t, "size_mm", _MISSING, _gt(0), "[Lx, Ly, Lz], the box's outer size [mm]")
        centre = self._triple(t, "centre_mm", _MISSING, None, "[x, y, z] of the box's centre [mm]")
        wall = t.number("wall_thickness_mm", check=_gt(0), what="wall thickness [mm]")
        mesh_size = t.number("mesh_size_mm", None, check=_gt(0))
        band = t.number("band_hz", DEFAULT_BAND_HZ, check=_gt(0), what="frequency band of interest [Hz]")
        beta = t.number("damping_beta_s", None, check=_ge(0))
        bore_ratio = t.number("boss_bore_ratio", DEFAULT_BORE_RATIO, check=_gt(1),
                              what="bore of a generated boss / the shaft's outer diameter at the bearing")
        boss_wall = t.number("boss_wall_mm", None, check=_gt(0), what="radial wall of a generated boss [mm]")
        on = []
        for name in listed:
            b = next(x for x in gearbox.bearings if x.name == name)
            shaft = gearbox.shaft(b.shaft)
            on.append((name, shaft.position, b.z_position, shaft.section_at(b.z_position).outer_diameter))

        def fail(err):
            m = re.match(r"mount\[(\d+)\](?:\.(.*))?$", err.field)
            if m:
                path = paths[int(m.group(1))]
                self.fail(path + (f".{m.group(2)}" if m.group(2) else ""), err.reason)
            self.fail(f"{t.path}.{err.field}", err.reason)

        try:
            box = box_geometry(material, size, centre, wall, on, mounts, feet, bore_ratio=bore_ratio,
                               boss_wall=boss_wall)
            check_mesh_size(box, mesh_size)
        except HousingGeometryError as err:
            fail(err)
        return Housing(kind="box", mass=None, inertia=None, centre=centre, mounts=mounts, bearings=listed, box=box,
                       mesh_size=mesh_size, band=band, damping_beta=beta, max_modes=self._max_modes(t))

    def _max_modes(self, t: _Table) -> int:
        """[housing] max_modes: the fixed-interface modes the reduction computes at most
        (None: flexgear.housing.reduction.DEFAULT_MAX_MODES)."""
        return t.integer("max_modes", None, check=_ge(1), what="fixed-interface modes computed at most")

    def _read_mesh_file(self, t: _Table, gearbox: Gearbox, listed: tuple, mounts: tuple, sets: list) -> Housing:
        """kind = "mesh_file": the file, its unit, the seats' and mounts' node sets; the
        file is read here (flexgear/housing/imported.py) so that a missing file or node
        set fails before any simulation."""
        from flexgear.housing.imported import WHOLE_BOUNDARY, read_housing
        material = self._ref(t, "material", {m.name: m for m in gearbox.materials}, "material")
        name = t.string("mesh_file", what="the housing's mesh file (Tet10; a path relative to the case file)")
        path = Path(name)
        if not path.is_absolute():
            src = Path(self.source)
            path = (src.parent if src.is_file() else Path.cwd()) / path
        unit = t.number("mesh_unit_mm", 1e-3, check=_gt(0), what="the mesh file's length unit [mm]")  # -> m
        given = t.data.get("seats", {})
        if not isinstance(given, dict):
            t.fail("seats", f"expected a table {{ bearing = \"node set\", ... }}, got {_type_name(given)}")
        for key, value in given.items():
            if key not in listed:
                self.fail(f"{t.field('seats')}.{key}", f"{key!r} is not a bearing on the housing (those are: "
                                                      f"{', '.join(map(repr, listed))})")
            if not isinstance(value, str):
                self.fail(f"{t.field('seats')}.{key}", f"expected the name of a node set, got {_type_name(value)}")
        seats = [(b, given.get(b, b)) for b in listed]
        surface = t.string("surface_set", None, what="the mesh file's node set of the radiating outer surface")
        spec = MeshFileHousing(path=str(path.resolve()), scale=unit, material=material, seats=tuple(seats),
                               mounts=tuple((m.name, s) for m, s in zip(mounts, sets)), surface=surface)
        by_name = {b.name: b for b in gearbox.bearings}
        centres = {b: (*gearbox.shaft(by_name[b].shaft).position, by_name[b].z_position) for b in listed}
        centres.update({m.name: m.position for m in mounts})
        if not path.is_file():
            t.fail("mesh_file", f"cannot use {name!r} as the housing mesh: no such file ({path})")
        try:
            read_housing(path, dict(spec.seats), dict(spec.mounts), scale=spec.scale, centres=centres,
                         surface=WHOLE_BOUNDARY if surface is None else surface)
        except Exception as exc:  # noqa: BLE001 — meshio's readers raise their own types; any is a bad file here
            t.fail("mesh_file", f"cannot use {name!r} as the housing mesh: {exc}")
        mean = tuple(sum(m.position[k] for m in mounts) / len(mounts) for k in range(3))
        centre = self._triple(t, "centre_mm", mean, None, "[x, y, z] of a reference point [mm]")
        return Housing(kind="mesh_file", mass=None, inertia=None, centre=centre, mounts=mounts, bearings=listed,
                       band=t.number("band_hz", DEFAULT_BAND_HZ, check=_gt(0), what="frequency band [Hz]"),
                       damping_beta=t.number("damping_beta_s", None, check=_ge(0)), mesh_file=spec,
                       max_modes=self._max_modes(t))

    def _triple(self, t: _Table, key: str, default: Any, check: Check | None, what: str):
        """Three numbers [a, b, c] in SI (the key's unit), each finite, checked and plausible."""
        raw = t.array(key, default, what=what)
        if raw is default and default is not _MISSING:
            return tuple(default)
        if len(raw) != 3:
            t.fail(key, f"expected three numbers {what}, got {len(raw)} entries")
        factor, unit = _unit_of(key)
        out = []
        for j, v in enumerate(raw):
            field = f"{t.field(key)}[{j}]"
            x = self.finite(field, v)
            reason = check(x, unit) if check is not None else None
            if reason:
                self.fail(field, reason)
            self.plausible(field, t.kind, key, x)
            out.append(x * factor)
        return tuple(out)

    # -------------------------------------------------------------- [load]
    def _read_load(self, t: _Table, shaft_by: dict) -> LoadTorque:
        shaft = self._ref(t, "shaft", shaft_by, "shaft")
        torque = t.number("torque_Nm", what="resisting torque [N·m]")
        ramp = t.number("ramp_time_s", 0.0, check=_ge(0), what="load ramp time [s]")
        inertia = t.number("inertia_kg_m2", 0.0, check=_ge(0), what="inertia of the driven machine [kg·m²]")
        return LoadTorque(shaft=shaft.name, torque=torque, ramp_time=ramp, inertia=inertia)

    # -------------------------------------------------------------- [[drag]]
    def _read_drags(self, raws: list, gear_by: dict) -> tuple[DragTorque, ...]:
        drags: list[DragTorque] = []
        for i, raw in enumerate(raws):
            t = _Table(self, raw, _item("drag", i, raw, "gear"), "drag")
            gear = self._ref(t, "gear", gear_by, "gear")
            for j, other in enumerate(drags):
                if other.gear == gear.name:
                    t.fail("gear", f"gear {gear.name!r} already has a drag torque (drag[{j}]); "
                                   "combine them into one")
            default_ref = "shaft" if gear.mount == "loose" else "ground"
            ref = t.string("reference", default_ref, choices=("shaft", "ground"))
            if ref == "shaft" and gear.mount == "fixed":
                t.fail("reference", f'gear {gear.name!r} is fixed to its shaft, so its speed relative to the '
                                    'shaft is always zero: use reference = "ground"')
            d = DragTorque(
                gear=gear.name,
                constant=t.number("constant_Nm", 0.0, check=_ge(0)),
                smoothing_speed=t.number("smoothing_speed_rad_s", 1.0, check=_gt(0)),
                viscous=t.number("viscous_Nm_s_per_rad", 0.0, check=_ge(0)),
                reference=ref,
            )
            drags.append(d)
        return tuple(drags)

    # -------------------------------------------------------------- [[shift]]
    def _read_shifts(self, raws: list, gearbox: Gearbox, solver: SolverSettings) -> tuple[ShiftEvent, ...]:
        events: list[ShiftEvent] = []
        gear_by = {g.name: g for g in gearbox.gears}
        for i, raw in enumerate(raws):
            t = _Table(self, raw, _item("shift", i, raw), "shift")
            time = t.number("time_s", check=_within(0, solver.end_time),
                            what="time from which this state holds [s]")
            if events and not time > events[-1].time:
                t.fail("time_s", f"shift times must be strictly ascending: {time:g} s follows "
                                 f"{events[-1].time:g} s (shift[{i - 1}])")
            engaged = t.strings("engaged", what="names of the loose gears locked from this time ([] = neutral)")
            used: dict[str, str] = {}
            for j, gname in enumerate(engaged):
                f = f"{t.field('engaged')}[{j}]"
                if gname not in gear_by:
                    self.fail(f, f"unknown gear {gname!r}")
                if engaged.index(gname) != j:
                    self.fail(f, f"gear {gname!r} is listed twice")
                g = gear_by[gname]
                if g.mount != "loose":
                    self.fail(f, f'gear {gname!r} is mount = "{g.mount}"; only loose gears are engaged')
                sync = gearbox.synchronizer_of(gname)
                if sync is None:
                    self.fail(f, f"gear {gname!r} has no synchronizer that could lock it")
                if sync.name in used:
                    self.fail(f, f"gears {used[sync.name]!r} and {gname!r} both belong to synchronizer "
                                 f"{sync.name!r}, which can lock only one gear at a time")
                used[sync.name] = gname
            events.append(ShiftEvent(time=time, engaged=tuple(engaged)))
        if not events or events[0].time > 0.0:
            events.insert(0, ShiftEvent(time=0.0, engaged=()))  # start in neutral
        return tuple(events)
