"""The housing-noise figure and report section of a study (:mod:`flexgear.study.housing`
computes the columns): the sum level of the housing's surface velocity against input
speed, one line per excitation level, as Fig. 6 of "Sensitivity analyses of gear
rattle noise in a six-speed manual transaxle" draws its rattle noise.

Roles (``[report] housing_x`` / ``housing_lines``, resolved by
:func:`flexgear.study.spec.loads_study`): ``x`` the speed axis, ``lines`` the
excitation axis; every other axis (engaged gear, backlash variant; ``model`` when
the study runs several) is a panel, one subplot per combination of their values.
Only completed points with a finite level are drawn; a line is the mean over the
points that share its value and x (there are none to average over with every other
axis a panel).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

__all__ = ["LEVEL", "LEVEL_LABEL", "housing_roles", "point_rows", "housing_curves", "housing_figure",
           "housing_figures", "rises_with_lines", "report_rows"]

#: The level the figure draws (the paper's Fig. 6: surface velocity).
LEVEL = "velocity_sum_dB"
LEVEL_LABEL = "surface velocity sum level [dB re 1 nm/s]"


def housing_roles(df, report: dict | None, axes: list[str] | None) -> dict | None:
    """The figure's roles (:func:`flexgear.study.figures.resolve_roles` with
    ``x = report["housing_x"]``, ``lines = report["housing_lines"]``, the other axes
    as panels); None without a numeric speed axis."""
    from flexgear.study.figures import resolve_roles
    report = report or {}
    if report.get("housing_x") is None:
        return None
    return resolve_roles(df, {"x": report["housing_x"], "lines": report.get("housing_lines")}, axes)


def point_rows(df):
    """One row per completed point with a finite :data:`LEVEL` (the housing columns
    repeat on a point's pair rows)."""
    if LEVEL not in df:
        return df.iloc[0:0]
    c = df[(df["status"] == "completed") & np.isfinite(df[LEVEL].astype(float))]
    return c.drop_duplicates("point")


def housing_curves(df, roles: dict, where: dict, level: str = LEVEL) -> dict:
    """{lines value (None without a lines axis): (x values, levels [dB])} of the panel
    ``where`` ({panel axis: value}), x ascending."""
    from flexgear.study.figures import _curves, select
    return _curves(select(point_rows(df), where), roles["x"], roles["lines"], level)


def housing_figure(df, roles: dict, *, study: str | None = None, level: str = LEVEL):
    """The figure of :func:`housing_figures` (None without a point to draw): a subplot
    per panel combination, :data:`LEVEL` against x, a line per lines value (legend:
    the value and its unit), one y scale."""
    from flexgear.study.figures import (_figure, _line_colours, _title, axis_label, axis_order,
                                        panel_combinations, panel_text, value_label)
    rows = point_rows(df)
    if rows.empty:
        return None
    x, lines = roles["x"], roles["lines"]
    panels = panel_combinations(rows, roles["panels"])
    ncols = min(len(panels), 3)
    nrows = math.ceil(len(panels) / ncols)
    fig = _figure(max(6.4, 4.6 * ncols), 3.4 * nrows + 0.8)
    axes = fig.subplots(nrows, ncols, sharey=True, squeeze=False)
    line_values = axis_order(rows[lines]) if lines else [None]
    colours = _line_colours(len(line_values))
    for ax, where in zip(axes.flat, panels):
        for value, (xs, ys) in housing_curves(df, roles, where, level).items():
            ax.plot(xs, ys, marker="o", ms=4, lw=1.4, color=colours[line_values.index(value)],
                    label=None if value is None else value_label(value))
        ax.set_title(panel_text(where) or "all points", fontsize=10)
        ax.set_xlabel(axis_label(x))
        ax.grid(True, alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel(LEVEL_LABEL if level == LEVEL else f"{level} (dB)")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    if lines:
        axes[0, 0].legend(title=axis_label(lines), fontsize="small", title_fontsize="small", frameon=False)
    fig.suptitle(_title(study, "housing surface velocity sum level"), fontsize=11)
    fig.tight_layout()
    return fig


def housing_figures(df, report: dict | None, axes: list[str] | None, out_dir: str | Path, *,
                    study: str | None = None) -> list[Path]:
    """Write ``housing_sum_level_vs_<x>.png`` (atomically); [] without a speed axis
    or a point with housing levels."""
    from flexgear.study.figures import _save
    roles = housing_roles(df, report, axes)
    if roles is None:
        return []
    fig = housing_figure(df, roles, study=study)
    if fig is None:
        return []
    return [_save(fig, Path(out_dir) / f"housing_sum_level_vs_{roles['x']}.png")]


def rises_with_lines(df, roles: dict, level: str = LEVEL) -> tuple[int, int]:
    """(rising, compared): of the (x, panel) combinations with a level at two or more
    lines values, how many have the level rising strictly from each lines value to
    the next (e.g. with the excitation level at fixed speed)."""
    from flexgear.study.figures import axis_order
    rows = point_rows(df)
    if not roles.get("lines") or rows.empty:
        return 0, 0
    keys = [roles["x"], *roles["panels"]]
    order = axis_order(rows[roles["lines"]])
    rising = compared = 0
    for _, group in rows.groupby(keys, sort=False):
        means = group.groupby(roles["lines"])[level].mean().reindex(order).dropna().to_numpy()
        if means.size >= 2:
            compared += 1
            rising += bool(np.all(np.diff(means) > 0.0))
    return rising, compared


def _fmt(v, digits: int = 4) -> str:
    return "–" if v is None or not np.isfinite(v) else f"{float(v):.{digits}g}"


def report_rows(df, meta: dict, figures: list, out_dir: str | Path) -> list[str]:
    """Markdown of the "Housing noise" section: the definitions and references, the
    levels per point, the trend with the lines axis, the figure."""
    from flexgear.analysis.acoustics import C_AIR, RHO_AIR, RHO_C_AIR
    from flexgear.study.figures import axis_label, value_label
    from flexgear.study.housing import housing_points
    points = housing_points(df)
    if points.empty:
        return []
    settle = meta.get("settle_time_s") or 0.0
    axes = [a for a in (meta.get("axes") or []) if a in points]
    lines = ["## Housing noise", "",
             f"Over the run after the settle time (t ≥ {settle:g} s): the energetic sums of the one-third-octave "
             "band levels (IEC 61260-1 base 10; rectangular window, mean removed) of the housing's equivalent "
             "radiated power, ERP = ρ c Σ A_i v_n,i² (radiation efficiency 1), in dB re 1 pW, and of its "
             "area-weighted mean-square surface normal velocity in dB re 1 nm/s; the mean ERP [W] and the "
             "r.m.s. surface velocity [m/s] of the channels housing/erp and housing/surface_velocity_rms "
             f"over the same window. Air: ρ c = {RHO_AIR:g} kg/m³ × {C_AIR:g} m/s = {RHO_C_AIR:.1f} Pa·s/m "
             "(20 °C, 101.325 kPa; flexgear.analysis.acoustics). The ERP sum level is the velocity sum level "
             "+ 10 log10(ρ c A v₀² / W₀), A the housing's surface area. One value per point "
             "(housing.csv).", "",
             "| point | " + " | ".join(axis_label(a) for a in axes) + " | model | velocity sum [dB re 1 nm/s] | "
             "ERP sum [dB re 1 pW] | mean ERP [W] | r.m.s. surface velocity [m/s] | status |",
             "| --- |" + " --- |" * (len(axes) + 6)]
    for r in points.to_dict("records"):
        lines.append(f"| {r['point']} | " + " | ".join(value_label(r[a]) for a in axes)
                     + f" | {r['model']} | {_fmt(r['velocity_sum_dB'])} | {_fmt(r['erp_sum_dB'])} | "
                       f"{_fmt(r['mean_erp_W'])} | {_fmt(r['surface_velocity_rms_m_s'])} | {r['status']} |")
    roles = housing_roles(df, meta.get("report"), meta.get("axes"))
    if roles is not None and roles["lines"]:
        rising, compared = rises_with_lines(df, roles)
        at = ", ".join([axis_label(roles["x"]), *(axis_label(p) for p in roles["panels"])])
        lines += ["", f"- The velocity sum level rises with {axis_label(roles['lines'])} at {rising} of {compared} "
                      f"combinations of {at} held fixed (the paper's Fig. 6: the rattle noise rises with the "
                      "excitation level)."]
    for path in figures:
        path = Path(path)
        if path.stem.startswith("housing_sum_level_vs_"):
            link = Path(os.path.relpath(path, out_dir)).as_posix()
            lines += ["", f"![housing surface velocity sum level]({link})"]
    return lines + [""]

