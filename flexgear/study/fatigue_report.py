"""The fatigue study's figure and report rows (:mod:`flexgear.study.fatigue` computes
the columns): life and shaft mass against the bore ratio d/D, and the comparison with
"Analysis on fatigue life of a certain gear transmission system", Tables 3–4."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from flexgear.study.fatigue import PAPER_LIFE_KM

__all__ = ["life_figure", "bore_series", "report_rows"]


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
