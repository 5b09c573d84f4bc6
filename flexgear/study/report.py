"""report.md of a parameter study: set-up, findings computed from the table, the
comparison with the paper the study reproduces, figures, per-gear means, failures.

    findings(df, roles) -> list[str]
    paper_comparison(df, roles) -> [(claim, verdict, evidence)]
    write_report(df, meta, out_dir, figures) -> report.md

The table has one row per study point × rattling (loose, unloaded) gear pair
(:mod:`flexgear.study.figures` describes its columns and the axis roles ``x``,
``lines``, ``panels``). Statistics use the completed rows only. Every rattle
statistic was taken after the study's settle time; rattle is chaotic, so these
statistics (rates, means), not time histories, are what is compared.

Derived quantity: **impulse per second** = impacts/s [1/s] × mean normal-force
impulse per impact [N·s] = the normal-force impulse the impacts deliver per second
[N·s/s]. The **rattle index** [N·m] is Σ J |Δω| per second of the impacts (rattle
index as defined in flexgear.analysis.rattle_metrics).

Comparisons along one axis ("from the lowest to the highest excitation") are
*paired*: the metric is averaged over the combinations of the other axes (and
pairs) that have a completed row at every value of that axis, so a failed point
does not tilt them (the unpaired mean when no combination is complete).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from flexgear.atomic import staged
from flexgear.study.figures import (COMPLETED, axis_label, axis_order, completed, pair_labels, panel_text,
                                    resolve_roles, split_unit, unit_of, value_label)

PAPER = "Sensitivity analyses of gear rattle noise in a six-speed manual transaxle"
IMPACTS = "impacts_per_s"
IMPULSE = "mean_impulse_Ns"
RATTLE = "rattle_index_Nm"
#: Derived column: impacts/s × mean impulse [N·s/s].
IMPULSE_PER_S = "impulse_per_s"
#: Claim (d): the backlash changes the impacts "only slightly" when the spread
#: (max − min) / mean of the per-variant mean impacts/s is at most this.
SLIGHT_CHANGE = 0.2
#: Relative tolerance of "does not fall" (non-decreasing) sequences.
MONOTONE_RTOL = 1e-9
#: Loose gears of claim (b): mesh names, or parts of gear names.
PAPER_GEARS = ("fifth", "sixth")
#: Engaged-gear labels of claim (b) (1st and 2nd gear engaged), when the study has them.
PAPER_ENGAGED = ("1st", "2nd", "first", "second")
VERDICTS = ("agrees", "does not agree", "not tested")


# --------------------------------------------------------------------------- #
# formatting
# --------------------------------------------------------------------------- #
def _fmt(v, digits: int = 4) -> str:
    return "–" if v is None or not np.isfinite(v) else f"{float(v):.{digits}g}"


def _q(v, unit: str) -> str:
    return f"{_fmt(v)} {unit}".rstrip()


def _share(k: int, n: int) -> str:
    return f"{100.0 * k / n:.0f} %" if n else "–"


def _at(axis: str, value) -> str:
    unit = unit_of(axis)
    return f"{value_label(value)} {unit}".rstrip()


def _ratio(new, old) -> str:
    return f" (×{new / old:.3g})" if old and np.isfinite(old) and np.isfinite(new) and old > 0 else ""


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


# --------------------------------------------------------------------------- #
# statistics
# --------------------------------------------------------------------------- #
def with_impulse_per_s(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the column ``impulse_per_s`` = impacts_per_s [1/s] × mean_impulse_Ns
    [N·s], the normal-force impulse of the impacts per second [N·s/s]."""
    return df.assign(**{IMPULSE_PER_S: df[IMPACTS] * df[IMPULSE]})


def _all_axes(roles: dict) -> list[str]:
    return [a for a in [roles["x"], roles["lines"], *roles["panels"], *roles["others"]] if a]


def _group_axis(roles: dict) -> str | None:
    """The axis the findings are split by: the first panel axis (engaged gear)."""
    return roles["panels"][0] if roles["panels"] else None


def _groups(c: pd.DataFrame, axis: str | None) -> list[tuple]:
    """[(value, rows)] per value of ``axis`` in study order; [(None, c)] without one."""
    if axis is None:
        return [(None, c)]
    return [(v, c[c[axis] == v]) for v in axis_order(c[axis])]


def _find_axis(roles: dict, words: tuple[str, ...]) -> str | None:
    """The first study axis whose name contains one of ``words``."""
    return next((a for a in _all_axes(roles) if any(w in a.lower() for w in words)), None)


def paired_means(c: pd.DataFrame, axis: str, metric: str, keys: list[str]) -> pd.Series:
    """Mean of ``metric`` per value of ``axis`` (study order) over the combinations of
    ``keys`` that have a value at every ``axis`` value (all combinations when none is
    complete). Units: those of ``metric``."""
    order = axis_order(c[axis])
    if not keys:
        return c.groupby(axis)[metric].mean().reindex(order)
    pivot = c.pivot_table(index=keys, columns=axis, values=metric, aggfunc="mean")
    pivot = pivot.reindex(columns=order)
    full = pivot.dropna()
    return (full if len(full) else pivot).mean()


def monotone_count(df: pd.DataFrame, roles: dict | None, metric: str, axis: str | None = None) -> tuple[int, int]:
    """(k, n): of the n sequences of ``metric`` along ``axis`` (default the lines axis,
    in study order), one per combination of pair and the other axes with at least two
    completed values, k do not fall (non-decreasing within :data:`MONOTONE_RTOL`)."""
    roles = resolve_roles(df, roles)
    axis = axis or roles["lines"]
    c = completed(df)
    if axis is None or c.empty:
        return 0, 0
    keys = ["mesh"] + [a for a in _all_axes(roles) if a != axis]
    pivot = c.pivot_table(index=keys, columns=axis, values=metric, aggfunc="mean")
    pivot = pivot.reindex(columns=axis_order(c[axis]))
    k = n = 0
    for row in pivot.to_numpy(float):
        y = row[np.isfinite(row)]
        if len(y) < 2:
            continue
        n += 1
        k += bool(np.all(np.diff(y) >= -MONOTONE_RTOL * np.max(np.abs(y))))
    return k, n


def _fall_count(c: pd.DataFrame, roles: dict, metric: str, axis: str) -> tuple[int, int]:
    """(k, n): of the n combinations of pair and other axes with a value at the lowest
    and the highest ``axis`` value, k are lower at the highest."""
    order = axis_order(c[axis])
    keys = ["mesh"] + [a for a in _all_axes(roles) if a != axis]
    pivot = c.pivot_table(index=keys, columns=axis, values=metric, aggfunc="mean")
    pivot = pivot.reindex(columns=[order[0], order[-1]]).dropna()
    return int((pivot[order[-1]] < pivot[order[0]]).sum()), len(pivot)


def rank_gears(df: pd.DataFrame, roles: dict | None, *, lowest_x: bool = False) -> dict:
    """{first panel value (None without panels): Series pair label → mean impulse per
    second [N·s/s] (impacts/s × mean impulse, mean over the completed rows), largest
    first}; ``lowest_x``: only the rows at the lowest ``x`` value (low speed)."""
    roles = resolve_roles(df, roles)
    c = with_impulse_per_s(completed(df))
    if c.empty:
        return {}
    if lowest_x:
        c = c[c[roles["x"]] == axis_order(c[roles["x"]])[0]]
    labels = pair_labels(c)
    out = {}
    for value, rows in _groups(c, _group_axis(roles)):
        mean = rows.groupby("mesh", sort=False)[IMPULSE_PER_S].mean().sort_values(ascending=False, kind="stable")
        out[value] = mean.rename(index=labels)
    return out


def gear_means(df: pd.DataFrame, roles: dict | None) -> pd.DataFrame:
    """Per value of the first panel axis (engaged gear) and rattling pair, the means
    over the completed rows of impacts/s [1/s], mean impulse [N·s], rattle index
    [N·m] and impulse per second [N·s/s], and the number of rows (``points``)."""
    roles = resolve_roles(df, roles)
    c = with_impulse_per_s(completed(df))
    labels = pair_labels(c)
    frames = []
    for value, rows in _groups(c, _group_axis(roles)):
        g = rows.groupby("mesh", sort=False)
        t = g[[IMPACTS, IMPULSE, RATTLE, IMPULSE_PER_S]].mean()
        t["points"] = g.size()
        t.insert(0, "gear", [labels[m] for m in t.index])
        t.insert(0, "group", value)
        frames.append(t.reset_index())
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


# --------------------------------------------------------------------------- #
# findings
# --------------------------------------------------------------------------- #
def _top(ranking: pd.Series, count: int = 2) -> str:
    parts = [f"{name} ({_q(v, 'N·s/s')})" for name, v in ranking.head(count).items()]
    return " and ".join(parts)


def _ranking_findings(df: pd.DataFrame, roles: dict) -> list[str]:
    overall, low = rank_gears(df, roles), rank_gears(df, roles, lowest_x=True)
    x = roles["x"]
    x0 = axis_order(completed(df)[x])[0]
    axis = _group_axis(roles)
    out = []
    for value, ranking in overall.items():
        head = f"With {panel_text({axis: value})}" if axis else "Over the whole study"
        text = (f"{head}, the unloaded gears with the most impulse per second (impacts/s × mean impulse, "
                f"mean over the completed points) are {_top(ranking)} of {len(ranking)} rattling gears")
        if value in low and not low[value].empty:
            text += f"; at the lowest {split_unit(x)[0]} ({_at(x, x0)}): {_top(low[value])}"
        out.append(text + ".")
    return out


def _lines_findings(df: pd.DataFrame, roles: dict) -> list[str]:
    axis = roles["lines"]
    c = completed(df)
    if axis is None:
        return ["The study has no lines axis: no trend along it."]
    order = axis_order(c[axis])
    if len(order) < 2:
        return [f"{axis} has a single completed value ({value_label(order[0])}): no trend along it."]
    lo, hi = order[0], order[-1]
    keys = [a for a in _all_axes(roles) if a != axis]
    labels = pair_labels(c)
    parts = []
    for mesh, label in labels.items():
        rows = c[c["mesh"] == mesh]
        imp, rat = paired_means(rows, axis, IMPACTS, keys), paired_means(rows, axis, RATTLE, keys)
        if lo not in imp.index or hi not in imp.index:
            continue
        parts.append(f"{label} {_fmt(imp[lo])} → {_q(imp[hi], '1/s')}{_ratio(imp[hi], imp[lo])}, "
                     f"{_fmt(rat[lo])} → {_q(rat[hi], 'N·m')}")
    name = split_unit(axis)[0]
    out = [f"From {name} = {_at(axis, lo)} to {_at(axis, hi)} (paired means over the other axes), "
           f"impacts/s and rattle index per unloaded gear: " + "; ".join(parts) + "."]
    combo = ", ".join(["gear", *(split_unit(a)[0] for a in keys)])
    counts = []
    for metric, what in ((IMPACTS, "impacts/s"), (RATTLE, "the rattle index")):
        k, n = monotone_count(df, roles, metric, axis)
        counts.append(f"{what} in {k} of {n} ({_share(k, n)})")
    out.append(f"As {name} grows, " + " and ".join(counts)
               + f" of the ({combo}) combinations do not fall (non-decreasing sequences).")
    return out


def _variant_findings(df: pd.DataFrame, roles: dict) -> list[str]:
    axis = _find_axis(roles, ("backlash",)) or (roles["panels"][1] if len(roles["panels"]) > 1 else None)
    if axis is None:
        return []
    c = completed(df)
    keys = ["mesh"] + [a for a in _all_axes(roles) if a != axis]
    means = paired_means(c, axis, RATTLE, keys).dropna()
    if len(means) < 2:
        return [f"{axis}: fewer than two variants with completed points, no comparison."]
    spread = (means.max() - means.min()) / means.mean() if means.mean() > 0 else np.nan
    per = ", ".join(f"{value_label(v)} {_q(m, 'N·m')}" for v, m in means.items())
    return [f"Mean rattle index per {split_unit(axis)[0]} variant (paired over the other axes): {per}; "
            f"spread (max − min) / mean {_fmt(100 * spread, 3)} %."]


def _x_findings(df: pd.DataFrame, roles: dict) -> list[str]:
    x = roles["x"]
    c = completed(df)
    order = axis_order(c[x])
    if len(order) < 2:
        return [f"{x} has a single completed value: no trend along it."]
    keys = ["mesh"] + [a for a in _all_axes(roles) if a != x]
    means = paired_means(c, x, RATTLE, keys)
    lo, hi = order[0], order[-1]
    k, n = _fall_count(c, roles, RATTLE, x)
    name = split_unit(x)[0]
    return [f"Mean rattle index at the lowest {name} ({_at(x, lo)}) {_q(means[lo], 'N·m')}, at the highest "
            f"({_at(x, hi)}) {_q(means[hi], 'N·m')}{_ratio(means[hi], means[lo])}; it is lower at the highest "
            f"{name} in {k} of {n} combinations ({_share(k, n)})."]


def findings(df: pd.DataFrame, roles: dict | None) -> list[str]:
    """Sentences computed from the table's completed rows (no conclusion is fixed):

    - per value of the first panel axis, the two loose gears with the largest mean
      impulse per second [N·s/s] (impacts/s × mean impulse), overall and at the
      lowest ``x`` value (low speed);
    - per gear, impacts/s [1/s] and rattle index [N·m] at the lowest and the highest
      ``lines`` value (excitation), and in how many (gear, other axes) combinations
      each does not fall as the ``lines`` value grows;
    - the mean rattle index per variant of the backlash axis (an axis named
      ``backlash``, else the second panel axis);
    - the mean rattle index at the lowest and the highest ``x`` value (speed).

    The rattle index is Σ J |Δω| per second (rattle index as defined in
    flexgear.analysis.rattle_metrics).
    """
    roles = resolve_roles(df, roles)
    c = completed(df)
    points = df["point"].nunique()
    ok_points = c["point"].nunique()
    head = [f"{ok_points} of {points} points completed with rattle statistics"
            + (f"; {points - ok_points} without (failed or no rattling pair)." if points > ok_points else ".")]
    if c.empty:
        return head + ["No completed point: no statistics."]
    return (head + _ranking_findings(df, roles) + _lines_findings(df, roles) + _variant_findings(df, roles)
            + _x_findings(df, roles))


# --------------------------------------------------------------------------- #
# the paper's conclusions
# --------------------------------------------------------------------------- #
CLAIMS = (
    "(a) Rattle (structure-borne noise, impact impulse) grows with the second-order excitation.",
    "(b) The repeated impacts of the 5th and 6th gears dominate, with 1st and with 2nd gear engaged, "
    "especially at low speed.",
    "(c) Rattle falls as the speed rises.",
    "(d) Changing the backlash changes the repeated impacts only slightly.",
)


def _trend_claim(c: pd.DataFrame, roles: dict, axis: str | None, rises: bool, what: str) -> tuple[str, str]:
    """Verdict and evidence of "the rattle index rises (falls) along ``axis``": the
    paired mean rattle index at the highest against the lowest value."""
    if axis is None:
        return "not tested", f"the study has no {what} axis"
    order = axis_order(c[axis])
    if len(order) < 2:
        return "not tested", f"fewer than two completed {axis} values"
    lo, hi = order[0], order[-1]
    keys = ["mesh"] + [a for a in _all_axes(roles) if a != axis]
    rat, imp = paired_means(c, axis, RATTLE, keys), paired_means(c, axis, IMPACTS, keys)
    ok = rat[hi] > rat[lo] if rises else rat[hi] < rat[lo]
    evidence = (f"mean rattle index {_q(rat[lo], 'N·m')} at {_at(axis, lo)} → {_q(rat[hi], 'N·m')} at "
                f"{_at(axis, hi)}{_ratio(rat[hi], rat[lo])}; impacts/s {_fmt(imp[lo])} → {_q(imp[hi], '1/s')}")
    if rises:
        k, n = monotone_count(c, roles, RATTLE, axis)
        evidence += f"; the rattle index does not fall in {k} of {n} combinations ({_share(k, n)})"
    else:
        k, n = _fall_count(c, roles, RATTLE, axis)
        evidence += f"; it is lower at the highest {split_unit(axis)[0]} in {k} of {n} combinations ({_share(k, n)})"
    return ("agrees" if ok else "does not agree"), evidence


def paper_meshes(df: pd.DataFrame) -> list[str]:
    """The rattling pairs of claim (b): mesh named ``fifth`` / ``sixth`` (or containing
    it), or a loose gear whose name contains it."""
    c = completed(df).drop_duplicates("mesh")
    out = []
    for mesh, gear in zip(c["mesh"], c["gear"]):
        names = (str(mesh).lower(), str(gear).lower() if isinstance(gear, str) else "")
        if any(word in name for word in PAPER_GEARS for name in names):
            out.append(mesh)
    return out


def _dominance_claim(df: pd.DataFrame, roles: dict) -> tuple[str, str]:
    """Claim (b): in every tested engaged-gear group the fifth/sixth pairs are the
    top pairs by impulse per second [N·s/s], overall and at the lowest ``x``."""
    c = with_impulse_per_s(completed(df))
    targets = paper_meshes(df)
    if not targets:
        return "not tested", "no loose gear named fifth or sixth in the study"
    labels = pair_labels(c)
    names = {labels[m] for m in targets}
    axis = _group_axis(roles)
    groups = [(v, rows) for v, rows in _groups(c, axis)
              if set(targets) <= set(rows["mesh"]) and rows["mesh"].nunique() > len(targets)]
    paper = [g for g in groups if str(g[0]).lower() in PAPER_ENGAGED]
    groups = paper or groups
    if not groups:
        return "not tested", f"no panel in which {' and '.join(sorted(names))} rattle beside another gear"
    overall, low = rank_gears(c, roles), rank_gears(c, roles, lowest_x=True)
    x = roles["x"]
    x0 = axis_order(c[x])[0]
    ok, parts = True, []
    for value, _ in groups:
        for ranking, where in ((overall[value], "overall"), (low.get(value), f"at {_at(x, x0)}")):
            if ranking is None or ranking.empty:
                ok = False
                continue
            top = set(ranking.index[: len(names)])
            ok &= top == names
            share = ranking[list(names)].sum() / ranking.sum() if ranking.sum() > 0 else np.nan
            head = f"{panel_text({axis: value})}, {where}" if axis else where
            parts.append(f"{head}: top {_top(ranking, len(names))}, {_fmt(100 * share, 3)} % of the impulse "
                         f"per second of {len(ranking)} gears")
    return ("agrees" if ok else "does not agree"), "; ".join(parts)


def _backlash_claim(c: pd.DataFrame, roles: dict) -> tuple[str, str]:
    """Claim (d): the spread (max − min) / mean of the paired mean impacts/s [1/s] per
    backlash variant is at most :data:`SLIGHT_CHANGE`."""
    axis = _find_axis(roles, ("backlash",))
    if axis is None:
        return "not tested", "the study has no backlash axis"
    keys = ["mesh"] + [a for a in _all_axes(roles) if a != axis]
    imp = paired_means(c, axis, IMPACTS, keys).dropna()
    if len(imp) < 2:
        return "not tested", "fewer than two backlash variants with completed points"
    rat = paired_means(c, axis, RATTLE, keys).dropna()
    spread = (imp.max() - imp.min()) / imp.mean()
    r_spread = (rat.max() - rat.min()) / rat.mean() if rat.mean() > 0 else np.nan
    per = ", ".join(f"{value_label(v)} {_fmt(m)}" for v, m in imp.items())
    evidence = (f"mean impacts/s per {axis}: {per} 1/s, spread (max − min) / mean {_fmt(100 * spread, 3)} % "
                f"(slight: ≤ {100 * SLIGHT_CHANGE:g} %); rattle index spread {_fmt(100 * r_spread, 3)} %")
    return ("agrees" if spread <= SLIGHT_CHANGE else "does not agree"), evidence


def paper_comparison(df: pd.DataFrame, roles: dict | None) -> list[tuple[str, str, str]]:
    """The conclusions of "Sensitivity analyses of gear rattle noise in a six-speed
    manual transaxle" (AVL EXCITE study) checked against the table's completed rows:
    [(claim, verdict, evidence)] with verdict "agrees", "does not agree" or "not tested".

    (a) the paired mean rattle index [N·m] is larger at the highest excitation than
    at the lowest (axis named ``*excitation*``); (b) the fifth/sixth pairs
    (:func:`paper_meshes`) are the top pairs by mean impulse per second [N·s/s] in
    every engaged-gear panel (1st and 2nd when present), overall and at the lowest
    ``x``; (c) the paired mean rattle index is smaller at the highest speed than at
    the lowest (axis named ``*speed*`` or ``*_rpm``); (d) the per-variant mean
    impacts/s [1/s] of the backlash axis spread by at most :data:`SLIGHT_CHANGE`.
    An axis the study lacks makes its claim "not tested".
    """
    roles = resolve_roles(df, roles)
    c = completed(df)
    if c.empty:
        return [(claim, "not tested", "no completed point") for claim in CLAIMS]
    verdicts = [
        _trend_claim(c, roles, _find_axis(roles, ("excitation",)), True, "excitation"),
        _dominance_claim(df, roles),
        _trend_claim(c, roles, _find_axis(roles, ("speed", "_rpm")), False, "speed"),
        _backlash_claim(c, roles),
    ]
    return [(claim, verdict, evidence) for claim, (verdict, evidence) in zip(CLAIMS, verdicts)]


# --------------------------------------------------------------------------- #
# report.md
# --------------------------------------------------------------------------- #
def _setup_rows(df: pd.DataFrame, meta: dict, roles: dict) -> list[str]:
    points = df["point"].nunique()
    failed = df.loc[df["status"] != COMPLETED, "point"].nunique()
    models = meta.get("models", sorted(df["model"].dropna().unique()) if "model" in df else [])
    models = ", ".join(models) if isinstance(models, (list, tuple)) else str(models)
    values = meta.get("axis_values") or {}
    point_walls = df.drop_duplicates("point")["wall_s"].sum(min_count=1) if "wall_s" in df else np.nan
    wall = meta.get("wall_s")
    rows = [("base case", meta.get("base_case", "–")), ("model(s)", models or "–"),
            ("end time [s]", _fmt(meta.get("end_time_s"))), ("settle time [s]", _fmt(meta.get("settle_time_s")))]
    for axis in roles["axes"]:
        vals = values.get(axis) or [value_label(v) for v in axis_order(df[axis])]
        role = next((r for r in ("x", "lines") if roles[r] == axis), "panel" if axis in roles["panels"] else "–")
        rows.append((f"axis {axis_label(axis)} ({role})", ", ".join(value_label(v) for v in vals)))
    rows += [("points", str(points)), ("failed points", str(failed)),
             ("total wall time [s]", "–" if wall is None else f"{wall:.1f}"),
             ("sum of point walls [s]", "–" if pd.isna(point_walls) else f"{point_walls:.1f}")]
    return ["| item | value |", "| --- | --- |"] + [f"| {_cell(k)} | {_cell(v)} |" for k, v in rows]


def _figure_rows(figures: list, out_dir: Path, roles: dict) -> list[str]:
    if not figures:
        return ["No figures."]
    rows = ["| figure | shows |", "| --- | --- |"]
    for path in figures:
        path = Path(path)
        link = Path(os.path.relpath(path, out_dir)).as_posix()
        if path.stem.startswith("impulse"):
            per = f", one line per {axis_label(roles['lines'])}" if roles["lines"] else ""
            what = f"per unloaded gear, the metric against {axis_label(roles['x'])}{per}"
        elif path.stem.startswith("rattle_index"):
            what = f"rattle index heat map, unloaded gear × {axis_label(roles['x'])}"
        elif path.stem == "spectra":
            what = "amplitude spectra of the [report] spectra channels, one line per point"
        elif path.stem.startswith("housing_sum_level_vs_"):
            what = "the housing's surface velocity sum level [dB re 1 nm/s] against the speed axis, one line per " \
                   "excitation level, a panel per value of the other axes"
        elif path.stem == "life_vs_bore_ratio":
            what = "fatigue life of the section and shaft mass against d/D, at fixed D and at fixed d"
        else:
            what = path.stem
        rows.append(f"| [{path.name}]({link}) | {_cell(what)} |")
    return rows


def _means_rows(df: pd.DataFrame, roles: dict) -> list[str]:
    t = gear_means(df, roles)
    if t.empty:
        return ["No completed point."]
    axis = _group_axis(roles) or "study"
    rows = [f"| {axis} | unloaded gear | mesh | impacts/s [1/s] | mean impulse [N·s] | rattle index [N·m] | "
            "impulse per second [N·s/s] | rows |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in t.itertuples(index=False):
        group = "all" if r.group is None else value_label(r.group)
        rows.append(f"| {_cell(group)} | {_cell(r.gear)} | {_cell(r.mesh)} | {_fmt(r.impacts_per_s)} | "
                    f"{_fmt(r.mean_impulse_Ns)} | {_fmt(r.rattle_index_Nm)} | {_fmt(r.impulse_per_s)} | {r.points} |")
    return rows


def failed_points(df: pd.DataFrame, axes: list[str]) -> pd.DataFrame:
    """One row per point whose status is not ``completed``: point, axis values, status."""
    bad = df[df["status"] != COMPLETED].drop_duplicates("point")
    return bad[["point", *axes, "status"]].sort_values("point")


def _failed_rows(df: pd.DataFrame, roles: dict) -> list[str]:
    bad = failed_points(df, roles["axes"])
    if bad.empty:
        return ["None: every point completed."]
    rows = ["| point | " + " | ".join(axis_label(a) for a in roles["axes"]) + " | status |",
            "| --- |" + " --- |" * (len(roles["axes"]) + 1)]
    for r in bad.itertuples(index=False):
        rows.append("| " + " | ".join(_cell(value_label(v)) for v in r) + " |")
    return rows


def write_report(df: pd.DataFrame, meta: dict, out_dir: str | Path, figures: list) -> Path:
    """Write ``out_dir/report.md`` atomically (:func:`flexgear.atomic.staged`).

    Parameters
    ----------
    df : the study table (SI units)
    meta : the study's metadata: ``name``, ``description``, ``base_case``, ``models``,
        ``end_time_s`` [s], ``settle_time_s`` [s], ``axes``, ``axis_values``,
        ``report`` (axis roles), ``wall_s`` [s] (each optional but ``name``)
    out_dir : an existing folder
    figures : the figure paths (:mod:`flexgear.study.figures`), linked relative to ``out_dir``

    Returns
    -------
    The path of report.md: title, description, set-up table, findings
    (:func:`findings`), the paper's conclusions against the numbers
    (:func:`paper_comparison`), with a housing surface the "Housing noise" section
    (:func:`flexgear.study.housing_report.report_rows`), figures, per-gear means per engaged gear
    (:func:`gear_means`), failed points.
    """
    from flexgear.bench.compare import RATTLE_DEFINITIONS
    out_dir = Path(out_dir)
    fatigue = meta.get("fatigue")
    try:
        roles = resolve_roles(df, meta.get("report"), meta.get("axes"))
    except ValueError:  # no numeric axis (e.g. named variants only): no rattle findings or figures
        axes = list(meta.get("axes") or [])
        roles = {"x": None, "lines": None, "panels": [], "others": axes, "axes": axes}
    settle = meta.get("settle_time_s")
    lines = [f"# {meta.get('name', 'study')}: parameter study", ""]
    if meta.get("description"):
        lines += [str(meta["description"]).strip(), ""]
    lines += ["## Set-up", ""] + _setup_rows(df, meta, roles)
    lines += ["", f"Every statistic is taken after the settle time ({_fmt(settle)} s) to the end of the run. "
                  "Rattle is chaotic: statistics (rates, means), not samples or time histories, are compared. "
                  "Statistics use the completed points only. **Impulse per second** = impacts/s × mean impulse "
                  "[N·s/s]; the rattle index as defined in flexgear.analysis.rattle_metrics.", "",
              RATTLE_DEFINITIONS, ""]
    if fatigue:
        from flexgear.study.fatigue_report import report_rows
        lines += [f"## Fatigue life of section {fatigue['section']}", "",
                  f"Rainflow count of its {fatigue['stress']} stress after the settle time, "
                  f"{fatigue['mean_correction']} mean-stress correction, Shigley's S-N estimate from the tensile "
                  f"strength (below the knee: {fatigue['below_knee']}), survival {fatigue['survival']:g}, Miner's "
                  "rule; the run repeated without end (flexgear.analysis.section_fatigue).", ""]
        lines += report_rows(df) + [""]
    from flexgear.study.housing_report import report_rows as housing_rows
    lines += housing_rows(df, meta, figures, out_dir)
    if roles["x"] is not None:
        lines += ["## Findings", ""] + [f"- {f}" for f in findings(df, roles)]
        lines += ["", "## Against the paper", "",
                  f"Conclusions of \"{PAPER}\" (AVL EXCITE study), checked against the numbers above "
                  f"(verdicts computed by flexgear.study.report.paper_comparison).", "",
                  "| claim | verdict | evidence |", "| --- | --- | --- |"]
        lines += [f"| {_cell(c)} | **{v}** | {_cell(e)} |" for c, v, e in paper_comparison(df, roles)]
    else:
        lines += ["The study has no numeric axis: no rattle findings or figures (the table holds each point's "
                  "rattle metrics)."]
    lines += ["", "## Figures", ""] + _figure_rows(figures, out_dir, roles)
    if roles["x"] is not None:
        lines += ["", "## Per-gear means", ""] + _means_rows(df, roles)
    lines += ["", "## Failed points", ""] + _failed_rows(df, roles)
    path = out_dir / "report.md"
    with staged(path) as (tmp,):
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
