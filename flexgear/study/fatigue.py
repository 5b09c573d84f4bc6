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
wheel radius), with the tensile strength of the shaft's material.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from flexgear.analysis.section_fatigue import BELOW_KNEE, STRESS_CHANNELS
from flexgear.builders.sections import SECTION_MODELS

__all__ = ["FATIGUE_KEYS", "FATIGUE_COLUMNS", "SECTION_MODELS", "check_fatigue", "check_point", "fatigue_metrics",
           "shaft_mass", "life_figure", "bore_series", "report_rows", "PAPER_LIFE_KM"]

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


# ------------------------------------------------------------------ figure, report
def _points(df):
    """One row per completed point (the fatigue columns repeat on its pair rows)."""
    c = df[df["status"] == "completed"] if "status" in df else df
    return c.drop_duplicates(subset=["point"]).sort_values("bore_ratio")


def bore_series(df) -> dict[str, object]:
    """The points grouped by what stays fixed against the base point (the smallest
    bore ratio): ``"D"`` the points at its diameter D, ``"d"`` those at its bore d
    (the base point is in both); the others under ``"other"``."""
    p = _points(df)
    if p.empty:
        return {}
    base = p.iloc[0]
    same_d_outer = np.isclose(p["outer_d_m"], base["outer_d_m"], rtol=1e-9, atol=0.0)
    same_d_inner = np.isclose(p["inner_d_m"], base["inner_d_m"], rtol=1e-9, atol=0.0)
    out = {"D": p[same_d_outer], "d": p[same_d_inner], "other": p[~same_d_outer & ~same_d_inner]}
    return {k: v for k, v in out.items() if len(v) > (0 if k == "other" else 1)}


def _life_column(p) -> tuple[str, str]:
    return ("life_km", "life [km]") if p["life_km"].notna().any() else ("life_h", "life [h]")


def life_figure(df, out_dir: str | Path, study: str | None = None) -> Path | None:
    """``life_vs_bore_ratio.png``: the section's life (log scale) and the shaft mass
    against d/D, one line at fixed D and one at fixed d (the paper's Tables 3–4)."""
    from flexgear.study.figures import _figure, _save
    series = bore_series(df)
    if not series:
        return None
    col, label = _life_column(_points(df))
    fig = _figure(10.0, 4.2)
    ax_life, ax_mass = fig.subplots(1, 2)
    names = {"D": "D fixed", "d": "d fixed", "other": "other points"}
    for key, p in series.items():
        fixed = (f" = {1e3 * p['outer_d_m'].iloc[0]:.4g} mm" if key == "D" else
                 f" = {1e3 * p['inner_d_m'].iloc[0]:.4g} mm" if key == "d" else "")
        style = "o-" if key != "other" else "x"
        life = p[col].replace([np.inf], np.nan)
        ax_life.plot(p["bore_ratio"], life, style, label=names[key] + fixed)
        ax_mass.plot(p["bore_ratio"], p["shaft_mass_kg"], style, label=names[key] + fixed)
    ax_life.set_yscale("log")
    ax_life.set_xlabel("bore ratio d/D [-]")
    ax_life.set_ylabel(label)
    ax_mass.set_xlabel("bore ratio d/D [-]")
    ax_mass.set_ylabel("shaft mass [kg]")
    for ax in (ax_life, ax_mass):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    section = df["section"].dropna().iloc[0] if "section" in df and df["section"].notna().any() else "?"
    fig.suptitle(f"{study + ': ' if study else ''}fatigue life of section {section} against d/D")
    return _save(fig, Path(out_dir) / "life_vs_bore_ratio.png")


def _relative(p, col: str) -> dict[float, float]:
    base = float(p[col].iloc[0])
    return {round(float(r), 2): float(v) / base for r, v in zip(p["bore_ratio"], p[col])}


def report_rows(df) -> list[str]:
    """Markdown: the life and mass per point, and each series' life relative to the
    smallest d/D beside the paper's (Tables 3–4), with the verdict on the trend."""
    p = _points(df)
    if p.empty:
        return ["No completed point."]
    col, label = _life_column(p)
    rows = [f"| d/D | D [mm] | d [mm] | shaft mass [kg] | damage per window | {label} |",
            "| --- | --- | --- | --- | --- | --- |"]
    for r in p.itertuples(index=False):
        rows.append(f"| {r.bore_ratio:.3f} | {1e3 * r.outer_d_m:.4g} | {1e3 * r.inner_d_m:.4g} | "
                    f"{r.shaft_mass_kg:.4g} | {r.damage:.4g} | {getattr(r, col):.4g} |")
    rows += ["", "Life relative to the smallest d/D, against \"Analysis on fatigue life of a certain gear "
                 "transmission system\" (Tables 3–4):", "",
             "| series | d/D | flexgear | paper |", "| --- | --- | --- | --- |"]
    verdicts = []
    for key, p_s in bore_series(df).items():
        if key == "other":
            continue
        mine, paper = _relative(p_s, col), PAPER_LIFE_KM[key]
        for ratio, v in mine.items():
            ref = paper.get(ratio)
            ref_text = f"{ref / paper[0.35]:.3g}" if ref is not None and 0.35 in paper else "–"
            rows.append(f"| {key} fixed | {ratio:.2f} | {v:.3g} | {ref_text} |")
        values = list(mine.values())
        falls = all(b < a for a, b in zip(values, values[1:]))
        verdicts.append((key, falls, values[-1]))
    rows.append("")
    for key, falls, last in verdicts:
        rows.append(f"- {key} fixed: life {'falls monotonically' if falls else 'does not fall monotonically'} "
                    f"with d/D (paper: falls), to {last:.3g} of the base life at the largest d/D "
                    f"(paper at 0.48: {PAPER_LIFE_KM[key][0.48] / PAPER_LIFE_KM[key][0.35]:.3g}).")
    if {"D", "d"} <= {k for k, _, _ in verdicts}:
        last = {k: v for k, _, v in verdicts}
        faster = last["d"] < last["D"]
        rows.append(f"- Thinning the wall from outside (d fixed) {'costs more' if faster else 'does not cost more'} "
                    "life than boring it out (D fixed) (paper: it costs more, about 50 % of the life for 10 % "
                    "less D, against 10 % for a 10 % larger d/D).")
    return rows
