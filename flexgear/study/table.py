"""The study table: one row per point × rattling gear pair.

Columns, in order: ``point``, ``key``, ``model``, one column per axis (its label:
the value, or the variant's name), ``mesh``, ``gear`` (the loose gear that rattles),
the rattle metrics of :data:`flexgear.study.point.METRICS` (SI units, in the
column names), with a ``[fatigue]`` the life columns of
:data:`flexgear.study.fatigue.FATIGUE_COLUMNS`, when a point's run has a housing surface
the radiated-noise columns of :data:`flexgear.study.housing.HOUSING_COLUMNS` (one value
per point, repeated on its pair rows; NaN for a point without them), then ``status``,
``wall_s`` (build + solve + metrics on the worker, s), ``solve_s``. A point that failed
before it computed anything has NaN metrics. ``study.parquet`` and ``study.csv`` hold the same table (written atomically):

    import pandas as pd; df = pd.read_parquet("results/six_speed_rattle_study/study.parquet")
"""
from __future__ import annotations

import math
from pathlib import Path

from flexgear.atomic import staged
from flexgear.study.fatigue import FATIGUE_COLUMNS
from flexgear.study.housing import HOUSING_COLUMNS
from flexgear.study.point import METRICS

__all__ = ["study_table", "write_table", "COLUMNS_AFTER_AXES", "RESERVED"]

COLUMNS_AFTER_AXES = ("mesh", "gear", *METRICS, "status", "wall_s", "solve_s")
#: The table's columns that are not study axes (an axis may not take one of these names).
RESERVED = ("point", "key", "model", *COLUMNS_AFTER_AXES, *HOUSING_COLUMNS)  # and FATIGUE_COLUMNS with [fatigue]


def study_table(study, points, summaries: dict):
    """The table of every point in ``summaries`` (point index -> summary dict of
    :func:`flexgear.study.execute.sweep`), in point order."""
    import pandas as pd
    from flexgear.model.train import unloaded_pairs
    axes = study.axis_names()
    fatigue = tuple(FATIGUE_COLUMNS) if study.fatigue is not None else ()
    housing = tuple(HOUSING_COLUMNS) if any("housing" in s for s in summaries.values()) else ()
    rows = []
    for p in points:
        s = summaries.get(p.index)
        if s is None:
            continue
        pairs = s.get("rows") or [{"mesh": m, "gear": g, **dict.fromkeys(METRICS, math.nan)}
                                  for m, g in unloaded_pairs(p.case).items()]
        if (fatigue or housing) and not pairs:  # a loaded case without a rattling pair still has its life, noise
            pairs = [{"mesh": None, "gear": None, **dict.fromkeys(METRICS, math.nan)}]
        for pair in pairs:
            row = {"point": p.index, "key": p.key, "model": p.model}
            row.update({a: _scalar(p.labels[a]) for a in axes})
            row.update({k: pair.get(k, math.nan) for k in ("mesh", "gear", *METRICS)})
            row.update({k: (s.get("fatigue") or {}).get(k, math.nan) for k in fatigue})
            row.update({k: (s.get("housing") or {}).get(k, math.nan) for k in housing})
            row.update({"status": s.get("status"), "wall_s": s.get("wall_s"), "solve_s": s.get("solve_s")})
            rows.append(row)
    columns = ["point", "key", "model", *axes, *COLUMNS_AFTER_AXES[:-3], *fatigue, *housing,
               *COLUMNS_AFTER_AXES[-3:]]
    df = pd.DataFrame(rows, columns=columns)
    for col in (*METRICS, *(c for c in fatigue if c != "section"), *housing, "wall_s", "solve_s"):
        df[col] = pd.to_numeric(df[col], errors="coerce")
    return df


def _scalar(label):
    """A table cell for an axis label: lists and tables (e.g. a ``sections`` value)
    as their JSON text."""
    import json
    return json.dumps(label) if isinstance(label, (list, dict)) else label


def write_table(df, out: str | Path) -> tuple[Path, Path]:
    """``out/study.parquet`` and ``out/study.csv``, atomically."""
    out = Path(out)
    parquet, csv = out / "study.parquet", out / "study.csv"
    with staged(parquet, csv) as (tp, tc):
        df.to_parquet(tp, index=False)
        df.to_csv(tc, index=False)
    return parquet, csv
