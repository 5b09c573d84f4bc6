"""Figures of a parameter study's table (one row per point × rattling gear pair).

The table (:mod:`flexgear.study.table`) holds per row a study point's axis values,
its ``status`` and the rattle statistics of one rattling (loose, unloaded) pair
``mesh`` / ``gear`` (flexgear.analysis.rattle_metrics, taken after the settle
time). Only ``status == "completed"`` rows are drawn. The axes play *roles*
(:func:`resolve_roles`): ``x`` (numeric, the abscissa), ``lines`` (one line per
value) and ``panels`` (one figure per combination of their values).

Files:

``impulse_<panel values>.png`` (:func:`impulse_figures`)
    one subplot per rattling pair, the metric (by default the mean normal-force
    impulse per impact [N·s]) against ``x``, one line per ``lines`` value, like the
    impulse figures of "Sensitivity analyses of gear rattle noise in a six-speed
    manual transaxle" (impulse of every unloaded gear against input speed, one
    line per excitation level). One y scale for every subplot and every panel
    figure, so that gears and panels compare.
``rattle_index_<first panel value>.png`` (:func:`rattle_index_heatmaps`)
    per value of the first panel axis, the rattle index [N·m] (Σ J |Δω| per second,
    rattle index as defined in flexgear.analysis.rattle_metrics) as a heat map,
    rows = rattling pairs, columns = ``x`` values, averaged over the other axes,
    with the numbers in the cells.

Every figure is also available as a function returning the
:class:`~matplotlib.figure.Figure` (``impulse_figure``, ``rattle_index_heatmap``),
so that its data can be checked.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from flexgear.atomic import staged
from flexgear.study.point import METRICS as POINT_METRICS
from flexgear.study.table import RESERVED

DPI = 110
COMPLETED = "completed"
#: Metric columns of the study table (SI units, the suffix names the unit).
METRICS = tuple(POINT_METRICS)
#: Column-name suffix → unit, longest suffix first.
UNITS = (("_rad_s2", "rad/s²"), ("_rad_s", "rad/s"), ("_per_s", "1/s"), ("_m_s", "m/s"), ("_rpm", "rpm"),
         ("_Nm", "N·m"), ("_Ns", "N·s"), ("_mm", "mm"), ("_um", "µm"), ("_Hz", "Hz"),
         ("_hz", "Hz"), ("_deg", "°"), ("_dB", "dB"), ("_N", "N"), ("_W", "W"), ("_s", "s"), ("_m", "m"))
#: Dimensionless metrics: labelled with [–].
DIMENSIONLESS = ("contact_fraction",)


# --------------------------------------------------------------------------- #
# table helpers (shared with flexgear.study.report)
# --------------------------------------------------------------------------- #
def split_unit(name: str) -> tuple[str, str | None]:
    """(quantity, unit) of a column name from its suffix (:data:`UNITS`):
    ``"speed_rpm"`` → ``("speed", "rpm")``, ``"excitation_rad_s2"`` →
    ``("excitation", "rad/s²")``; ``(name with spaces, None)`` without a known suffix."""
    for suffix, unit in UNITS:
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)].replace("_", " "), unit
    if name in DIMENSIONLESS:
        return name.replace("_", " "), "–"
    return name.replace("_", " "), None


def axis_label(name: str) -> str:
    """Axis or metric label with its unit: ``"speed [rpm]"``; the bare name when
    the column has no unit suffix (a label axis such as ``backlash``)."""
    quantity, unit = split_unit(name)
    return quantity if unit is None else f"{quantity} [{unit}]"


def unit_of(name: str) -> str:
    """The unit of a column (:func:`split_unit`), ``""`` when it has none."""
    unit = split_unit(name)[1]
    return "" if unit in (None, "–") else unit


def value_label(value) -> str:
    """A compact label of an axis value: ``1000.0`` → ``"1000"``, ``"1st"`` → ``"1st"``."""
    if isinstance(value, (float, np.floating)):
        return f"{float(value):g}"
    return str(value)


def completed(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of completed points (``status == "completed"``) with a rattling pair."""
    ok = df["status"] == COMPLETED
    if "mesh" in df:
        ok &= df["mesh"].notna()
    return df[ok]


def axis_order(series: pd.Series) -> list:
    """The distinct values of an axis column in study order: sorted when numeric,
    else in order of first appearance (the table lists the points in axis order)."""
    values = pd.unique(series.dropna())
    if pd.api.types.is_numeric_dtype(series):
        return sorted(values.tolist())
    return list(values)


def pair_labels(df: pd.DataFrame) -> dict[str, str]:
    """{mesh: label} of the rattling pairs in order of appearance: the loose gear's
    name (``gear`` column), or ``"gear (mesh)"`` when a gear name is not unique,
    or the mesh name when the gear is unknown."""
    rows = df.dropna(subset=["mesh"]).drop_duplicates("mesh")
    gears = {m: (g if isinstance(g, str) and g else None)
             for m, g in zip(rows["mesh"], rows["gear"] if "gear" in rows else [None] * len(rows))}
    counts = pd.Series([g for g in gears.values() if g]).value_counts()
    out = {}
    for mesh, gear in gears.items():
        if gear is None:
            out[mesh] = str(mesh)
        else:
            out[mesh] = gear if counts.get(gear, 0) == 1 else f"{gear} ({mesh})"
    return out


def infer_axes(df: pd.DataFrame) -> list[str]:
    """The study axes of a table without ``meta["axes"]``: every column that is not
    :data:`RESERVED`, in column order."""
    return [c for c in df.columns if c not in RESERVED]


def resolve_roles(df: pd.DataFrame, roles: dict | None = None, axes: list[str] | None = None) -> dict:
    """Complete the axis roles of a study (``meta["report"]``).

    Parameters
    ----------
    df : the study table
    roles : ``{"x": axis, "lines": axis, "panels": [axes]}``; any key may be absent
    axes : the study axes in order (``meta["axes"]``); None: ``roles["axes"]`` (a
        resolved roles dict resolves to itself), else :func:`infer_axes`

    Returns
    -------
    ``{"x", "lines", "panels", "others", "axes"}``: ``x`` defaults to the first numeric
    axis, ``lines`` to the next unused axis after it (None if there is none), ``panels`` to
    the remaining axes; ``others`` are axes in no role (averaged over in every
    figure and statistic). When the table holds several models and ``model`` is
    no axis, ``model`` is added as the last panel axis.

    Raises
    ------
    ValueError : no numeric axis for ``x``, or a role names a column the table lacks
    """
    roles = dict(roles or {})
    if axes is None:
        axes = roles.get("axes") or infer_axes(df)
    axes = list(axes)
    x = roles.get("x")
    if x is None:
        x = next((a for a in axes if a in df and pd.api.types.is_numeric_dtype(df[a])), None)
        if x is None:
            raise ValueError(f"the study has no numeric axis for the x role (axes: {axes})")
    given_panels = roles.get("panels")
    if isinstance(given_panels, str):
        given_panels = [given_panels]
    lines = roles.get("lines")
    if "lines" not in roles:
        taken = {x, *(given_panels or [])}
        start = axes.index(x) + 1 if x in axes else 0
        lines = next((a for a in axes[start:] + axes[:start] if a not in taken), None)
    panels = list(given_panels) if given_panels is not None else [a for a in axes if a not in (x, lines)]
    if "model" in df and "model" not in axes and "model" not in panels and df["model"].nunique() > 1:
        panels.append("model")
    used = {x, lines, *panels}
    others = [a for a in axes if a not in used]
    for name in [x, lines, *panels, *others]:
        if name is not None and name not in df:
            raise ValueError(f"the study table has no column {name!r}")
    return {"x": x, "lines": lines, "panels": panels, "others": others, "axes": axes}


def panel_combinations(df: pd.DataFrame, panels: list[str]) -> list[dict]:
    """Every combination of the panel axes' values present in ``df`` (study order),
    as ``{axis: value}``; ``[{}]`` without panel axes."""
    if not panels:
        return [{}]
    combos = df[panels].drop_duplicates()
    orders = {p: axis_order(df[p]) for p in panels}
    keys = sorted((tuple(orders[p].index(v) for p, v in zip(panels, row)), tuple(row))
                  for row in combos.itertuples(index=False))
    return [dict(zip(panels, row)) for _, row in keys]


def select(df: pd.DataFrame, where: dict) -> pd.DataFrame:
    """The rows of ``df`` whose columns equal ``where``'s values."""
    mask = np.ones(len(df), dtype=bool)
    for col, value in where.items():
        mask &= (df[col] == value).to_numpy()
    return df[mask]


def panel_text(where: dict) -> str:
    """``"engaged = 1st, backlash = max"`` (with units)."""
    parts = []
    for axis, value in where.items():
        unit = unit_of(axis)
        parts.append(f"{split_unit(axis)[0]} = {value_label(value)}" + (f" {unit}" if unit else ""))
    return ", ".join(parts)


def _slug(values) -> str:
    text = "_".join(value_label(v) for v in values)
    return re.sub(r"[^A-Za-z0-9._+-]+", "-", text).strip("-") or "all"


def _title(study: str | None, text: str) -> str:
    return f"{study}: {text}" if study else text


# --------------------------------------------------------------------------- #
# matplotlib
# --------------------------------------------------------------------------- #
def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path: Path) -> Path:
    """Write ``fig`` as PNG atomically (:func:`flexgear.atomic.staged`) and release it."""
    with staged(path) as (tmp,):
        fig.savefig(tmp, dpi=DPI, format="png")
    fig.clear()
    return path


# --------------------------------------------------------------------------- #
# impulse against x, one line per lines value, one subplot per gear
# --------------------------------------------------------------------------- #
def metric_limits(df: pd.DataFrame, metric: str) -> tuple[float, float]:
    """(0, 1.05 × max) of ``metric`` over the completed rows (the shared y scale);
    (0, 1) without data."""
    top = completed(df)[metric].max()
    return (0.0, 1.05 * float(top)) if pd.notna(top) and top > 0 else (0.0, 1.0)


def _curves(part: pd.DataFrame, x: str, lines: str | None, metric: str) -> dict:
    """{line value: (x values, metric means)} of one pair's rows: the mean over the
    rows that share (line value, x) (the axes in no role)."""
    if lines is None:
        mean = part.groupby(x, sort=True)[metric].mean()
        return {None: (mean.index.to_numpy(), mean.to_numpy())}
    out = {}
    for value in axis_order(part[lines]):
        mean = part[part[lines] == value].groupby(x, sort=True)[metric].mean()
        out[value] = (mean.index.to_numpy(), mean.to_numpy())
    return out


def impulse_figure(df: pd.DataFrame, roles: dict | None, where: dict, metric: str = "mean_impulse_Ns", *,
                   ylim: tuple[float, float] | None = None, study: str | None = None):
    """One panel of :func:`impulse_figures` as a Figure (None without completed rows).

    Parameters
    ----------
    df : the study table; only completed rows are drawn
    roles : axis roles (:func:`resolve_roles`)
    where : the panel, ``{panel axis: value}``
    metric : the column drawn on y (its unit from its suffix, e.g. ``_Ns`` → N·s)
    ylim : the y limits (default :func:`metric_limits` of the whole table)
    study : the study's name, for the title

    Each subplot is one rattling pair (title: its loose gear and mesh); each line
    the mean of ``metric`` over the rows with that ``lines`` value and ``x`` value
    (label: the value with the lines axis' unit, e.g. rad/s²).
    """
    roles = resolve_roles(df, roles)
    data = select(completed(df), where)
    if data.empty:
        return None
    x, lines = roles["x"], roles["lines"]
    labels = pair_labels(data)
    n = len(labels)
    ncols = min(n, 3)
    nrows = math.ceil(n / ncols)
    fig = _figure(4.3 * ncols, 3.2 * nrows + 0.7)
    axes = fig.subplots(nrows, ncols, sharey=True, squeeze=False)
    line_values = axis_order(completed(df)[lines]) if lines else [None]
    colours = _line_colours(len(line_values))
    for ax, (mesh, label) in zip(axes.flat, labels.items()):
        for value, (xs, ys) in _curves(data[data["mesh"] == mesh], x, lines, metric).items():
            text = None if value is None else value_label(value)
            ax.plot(xs, ys, marker="o", ms=4, lw=1.4, color=colours[line_values.index(value)], label=text)
        ax.set_title(label if label == mesh else f"{label} (mesh {mesh})", fontsize=10)
        ax.set_xlabel(axis_label(x))
        ax.grid(True, alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel(axis_label(metric))
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    axes[0, 0].set_ylim(*(ylim or metric_limits(df, metric)))
    if lines:
        axes[0, 0].legend(title=axis_label(lines), fontsize="small", title_fontsize="small", frameon=False)
    panel = panel_text(where)
    fig.suptitle(_title(study, f"{split_unit(metric)[0]} per unloaded gear" + (f", {panel}" if panel else "")))
    fig.tight_layout()
    return fig


def _line_colours(n: int) -> list:
    from matplotlib import colormaps
    cmap = colormaps["viridis"]
    return [cmap(0.85 * i / max(1, n - 1)) for i in range(n)]


def impulse_figures(df: pd.DataFrame, roles: dict | None, out_dir: str | Path, metric: str = "mean_impulse_Ns",
                    *, study: str | None = None) -> list[Path]:
    """Write ``impulse_<panel values>.png`` per combination of the panel axes.

    Parameters
    ----------
    df : the study table (completed rows are drawn)
    roles : axis roles, ``meta["report"]`` (completed by :func:`resolve_roles`)
    out_dir : an existing folder
    metric : the y column, by default the mean normal-force impulse per impact [N·s]
    study : the study's name, for the titles

    Returns
    -------
    The PNG paths, in panel order (none without completed rows). Every figure
    has the same y limits (:func:`metric_limits`).
    """
    roles = resolve_roles(df, roles)
    ok = completed(df)
    ylim = metric_limits(df, metric)
    paths = []
    for where in panel_combinations(ok, roles["panels"]):
        fig = impulse_figure(df, roles, where, metric, ylim=ylim, study=study)
        if fig is not None:
            name = f"impulse_{_slug(where.values())}.png" if where else "impulse.png"
            paths.append(_save(fig, Path(out_dir) / name))
    return paths


# --------------------------------------------------------------------------- #
# rattle index heat maps
# --------------------------------------------------------------------------- #
def rattle_index_table(df: pd.DataFrame, roles: dict | None, where: dict) -> pd.DataFrame:
    """Mean rattle index [N·m] of the completed rows matching ``where``: rows = pair
    labels (:func:`pair_labels`), columns = ``x`` values, averaged over every other
    axis; NaN where a pair has no completed row."""
    roles = resolve_roles(df, roles)
    data = select(completed(df), where)
    labels = pair_labels(data)
    table = data.groupby(["mesh", roles["x"]])["rattle_index_Nm"].mean().unstack(roles["x"])
    table = table.reindex(index=list(labels), columns=axis_order(data[roles["x"]]))
    table.index = [labels[m] for m in table.index]
    return table


def rattle_index_heatmap(df: pd.DataFrame, roles: dict | None, where: dict, *, study: str | None = None):
    """One heat map of :func:`rattle_index_heatmaps` as a Figure (None without
    completed rows); the title names the axes averaged over."""
    roles = resolve_roles(df, roles)
    table = rattle_index_table(df, roles, where)
    if table.empty:
        return None
    x = roles["x"]
    averaged = [a for a in [roles["lines"], *roles["panels"], *roles["others"]] if a and a not in where]
    values = table.to_numpy(float)
    fig = _figure(1.3 * values.shape[1] + 3.6, 0.55 * values.shape[0] + 2.2)
    ax = fig.subplots()
    image = ax.imshow(np.ma.masked_invalid(values), cmap="viridis", aspect="auto")
    ax.set_xticks(range(values.shape[1]), [value_label(v) for v in table.columns])
    ax.set_yticks(range(values.shape[0]), list(table.index))
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel("unloaded gear")
    _cell_numbers(ax, values, image)
    bar = fig.colorbar(image, ax=ax)
    bar.set_label("rattle index Σ J|Δω| / s [N·m]")
    mean_over = f" (mean over {', '.join(split_unit(a)[0] for a in averaged)})" if averaged else ""
    panel = panel_text(where)
    ax.set_title(_title(study, "rattle index" + (f", {panel}" if panel else "") + mean_over), fontsize=10)
    fig.tight_layout()
    return fig


def _cell_numbers(ax, values: np.ndarray, image) -> None:
    """Write each cell's value (``–`` where missing), dark on light cells."""
    norm = image.norm
    for (i, j), v in np.ndenumerate(values):
        if np.isnan(v):
            ax.text(j, i, "–", ha="center", va="center", fontsize=8, color="0.4")
            continue
        light = norm(v) > 0.6
        ax.text(j, i, f"{v:.3g}", ha="center", va="center", fontsize=8, color="black" if light else "white")


def rattle_index_heatmaps(df: pd.DataFrame, roles: dict | None, out_dir: str | Path, *,
                          study: str | None = None) -> list[Path]:
    """Write ``rattle_index_<value>.png`` per value of the first panel axis
    (``rattle_index.png`` without panel axes): the rattle index [N·m] (Σ J |Δω| per
    second, rattle index as defined in flexgear.analysis.rattle_metrics), rows =
    loose gears, columns = ``x`` values, averaged over the other axes, with the
    numbers in the cells and a colour bar in N·m.

    Returns
    -------
    The PNG paths (none without completed rows).
    """
    roles = resolve_roles(df, roles)
    ok = completed(df)
    first = roles["panels"][:1]
    paths = []
    for where in panel_combinations(ok, first):
        fig = rattle_index_heatmap(df, roles, where, study=study)
        if fig is not None:
            name = f"rattle_index_{_slug(where.values())}.png" if where else "rattle_index.png"
            paths.append(_save(fig, Path(out_dir) / name))
    return paths


def study_figures(df: pd.DataFrame, meta: dict, out_dir: str | Path) -> list[Path]:
    """Every figure of a study (:func:`impulse_figures`, :func:`rattle_index_heatmaps`)
    with the roles of ``meta["report"]`` and the axes of ``meta["axes"]``."""
    roles = resolve_roles(df, meta.get("report"), meta.get("axes"))
    study = meta.get("name")
    return (impulse_figures(df, roles, out_dir, study=study)
            + rattle_index_heatmaps(df, roles, out_dir, study=study))


# --------------------------------------------------------------------------- #
# per-point spectra ([report] spectra; flexgear/study/spectra.py)
# --------------------------------------------------------------------------- #
def spectra_figure(summaries: dict, points, channels, out_dir: str | Path, study: str | None = None) -> Path | None:
    """``spectra.png``: a panel per channel (log amplitude against frequency), a line
    per completed point labelled by its axis values (and model)."""
    fig = _figure(10.0, 3.2 * len(channels))
    axes = fig.subplots(len(channels), 1, squeeze=False)[:, 0]
    drawn = False
    models = {p.model for p in points}
    for ax, ch in zip(axes, channels):
        unit = ""
        for p in points:
            spec = (summaries.get(p.index) or {}).get("spectra", {}).get(ch)
            if not spec or "missing" in spec:
                continue
            label = ", ".join(f"{k} = {value_label(v)}" for k, v in p.labels.items())
            label += f" ({p.model})" if len(models) > 1 else ""
            ax.semilogy(spec["freq_hz"], np.maximum(spec["amplitude"], 1e-300), lw=0.8, label=label)
            unit, drawn = spec["unit"], True
        ax.set_title(ch, fontsize=9)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"amplitude [{unit}]")
        ax.grid(True, which="both", alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    if not drawn:
        fig.clear()
        return None
    fig.suptitle(f"{study + ': ' if study else ''}amplitude spectra after the settle time (Hann, peak hold)")
    fig.tight_layout()
    return _save(fig, Path(out_dir) / "spectra.png")
