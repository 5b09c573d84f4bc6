"""The fatigue life of a shaft section at every study point (``[fatigue]`` of a study
file, docs/study-format.md): the columns it adds to the table, the life and mass
figure against the bore ratio d/D, and the report's comparison with the d/D study of
"Analysis on fatigue life of a certain gear transmission system" (Tables 3–4).

    [fatigue]
    section = "clutch_spline"      # a [[section]] of the base case
    stress = "shear"               # "von_mises" (default) | "shear"
    below_knee = "haibach"         # "none" (default) | "haibach" | "basquin"
    survival = 0.5                 # P-S-N survival probability (default 0.5)
    log10_std = 0.0                # scatter of log10 N (default 0)
    mean_correction = "goodman"    # "goodman" (default) | "gerber" | "none"

The life of a point is :func:`flexgear.analysis.section_fatigue.section_life` of its
run after the settle time (the window repeated without end; km from the vehicle's
wheel radius), with the tensile strength of the shaft's material. The figure and the
report's comparison: :mod:`flexgear.study.fatigue_report`.
"""
from __future__ import annotations

import math

from flexgear.analysis.section_fatigue import BELOW_KNEE, STRESS_CHANNELS
from flexgear.builders.sections import SECTION_MODELS

__all__ = ["FATIGUE_KEYS", "FATIGUE_COLUMNS", "SECTION_MODELS", "check_fatigue", "check_point", "fatigue_metrics",
           "shaft_mass", "PAPER_LIFE_KM"]

FATIGUE_KEYS = ("section", "stress", "below_knee", "survival", "log10_std", "mean_correction")
#: column -> unit; one value per point (repeated on each of its rows)
FATIGUE_COLUMNS = {
    "section": "",
    "outer_d_m": "m",            # shaft diameter D at the section
    "inner_d_m": "m",            # bore d at the section
    "bore_ratio": "-",           # d / D
    "shaft_mass_kg": "kg",       # the section's shaft alone (no gears)
    "damage": "-",               # Miner damage over the window
    "life_h": "h",
    "life_km": "km",             # NaN without a wheel radius
    "max_amplitude_Pa": "Pa",    # largest counted stress amplitude
    "cycles": "cycles",
}
#: "Analysis on fatigue life of a certain gear transmission system", Tables 3 and 4:
#: d/D -> life [km] of the drive shaft, at fixed D and at fixed d.
PAPER_LIFE_KM = {"D": {0.35: 105000.0, 0.40: 92530.0, 0.44: 65760.0, 0.48: 13500.0},
                 "d": {0.35: 105000.0, 0.40: 50880.0, 0.44: 25760.0, 0.48: 6890.0}}
_MEAN = ("goodman", "gerber", "none")


def check_fatigue(raw, fail) -> dict:
    """The ``[fatigue]`` table with defaults, or ``fail(field, reason)``."""
    if not isinstance(raw, dict):
        fail("fatigue", "must be a table")
    spec = {"stress": "von_mises", "below_knee": "none", "survival": 0.5, "log10_std": 0.0,
            "mean_correction": "goodman", **raw}
    if not isinstance(spec.get("section"), str):
        fail("fatigue.section", "give the [[section]] of the base case whose life is computed")
    for key, choices in (("stress", tuple(STRESS_CHANNELS)), ("below_knee", BELOW_KNEE), ("mean_correction", _MEAN)):
        if spec[key] not in choices:
            fail(f"fatigue.{key}", f"must be one of {', '.join(choices)}, got {spec[key]!r}")
    p = spec["survival"]
    if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0.0 < p < 1.0:
        fail("fatigue.survival", f"must be a probability strictly between 0 and 1, got {p!r}")
    s = spec["log10_std"]
    if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0.0 <= s < 5.0:
        fail("fatigue.log10_std", f"must be a number in [0, 5), got {s!r}")
    return spec


def check_point(case, spec: dict, models, fail) -> None:
    """A point can give the life: the section exists, its shaft's material has a
    tensile strength, and every model writes section channels."""
    names = [s.name for s in case.gearbox.sections]
    if spec["section"] not in names:
        fail("fatigue.section", f"the case has no [[section]] {spec['section']!r} "
                                f"(sections: {', '.join(names) or 'none'})")
    sec = next(s for s in case.gearbox.sections if s.name == spec["section"])
    material = case.gearbox.shaft(sec.shaft).material
    if material.tensile_strength is None:
        fail("fatigue.section", f"the material {material.name!r} of shaft {sec.shaft!r} has no tensile_strength_MPa")
    bad = [m for m in models if m not in SECTION_MODELS]
    if bad:
        fail("study.models", f"{', '.join(bad)} writes no section channels; a fatigue study runs "
                             f"{' or '.join(SECTION_MODELS)}")
    if "modal" in models and case.solver.modal_formulation == "ffrf":
        fail("study.models", "the modal model's ffrf formulation writes no section channels "
                             "(solver.modal_formulation = \"superelement\" does)")


def shaft_mass(shaft) -> float:
    """Mass of a stepped, hollow shaft [kg]: Σ ρ π (D² − d²) L / 4 over its sections."""
    rho = shaft.material.density
    return float(sum(rho * math.pi * (s.outer_diameter ** 2 - s.inner_diameter ** 2) * s.length / 4.0
                     for s in shaft.sections))


def fatigue_metrics(case, result, settle_time: float, spec: dict) -> dict:
    """The :data:`FATIGUE_COLUMNS` of one point from its run (NaN life when the run
    left fewer than two samples after the settle time)."""
    from flexgear.analysis.section_fatigue import duty_info, section_life, sections_info
    from flexgear.results.result import Result
    sec = next(s for s in case.gearbox.sections if s.name == spec["section"])
    shaft = case.gearbox.shaft(sec.shaft)
    cut = shaft.section_at(sec.z_position)
    row = {"section": sec.name, "outer_d_m": cut.outer_diameter, "inner_d_m": cut.inner_diameter,
           "bore_ratio": cut.inner_diameter / cut.outer_diameter, "shaft_mass_kg": shaft_mass(shaft)}
    row.update(dict.fromkeys(("damage", "life_h", "life_km", "max_amplitude_Pa", "cycles"), math.nan))
    if result.samples < 2 or float(result.time[-1]) <= settle_time:
        return row
    info = {**result.info, "sections": sections_info(case), "duty": duty_info(case)}
    r = Result(model=result.model, time=result.time, channels=result.channels, units=result.units, info=info)
    life = section_life(r, sec.name, stress=spec["stress"], settle=settle_time, survival=spec["survival"],
                        mean_correction=spec["mean_correction"], log10_std=spec["log10_std"],
                        below_knee=spec["below_knee"])
    row.update(damage=life.damage, life_h=life.life_hours, life_km=math.nan if life.km is None else life.km,
               max_amplitude_Pa=life.max_amplitude, cycles=life.cycles)
    return row
