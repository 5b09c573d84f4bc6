"""The housing's radiated-noise outputs at every study point: the columns they add to
the table (docs/study-format.md, "Housing noise"). The figure and the report section:
:mod:`flexgear.study.housing_report`.

A point whose run has a housing with a surface (``[housing] kind = "box"`` or
``"mesh_file"``; the
channels ``housing/erp`` [W] and ``housing/surface_velocity_rms`` [m/s] and
``result.info["housing_bands"]``) gets, over the window t ≥ the study's settle time:

``erp_sum_dB``
    the energetic sum of the one-third-octave ERP band levels [dB re W₀ = 1 pW],
    10 log10(Σ_b ERP_b / W₀);
``velocity_sum_dB``
    the energetic sum of the band levels of the area-weighted mean-square normal
    surface velocity [dB re v₀ = 1 nm/s], 10 log10(Σ_b ⟨v²⟩_b / v₀²);
``mean_erp_W``
    the time mean of the channel ``housing/erp`` = ρ c Σ_i A_i v_n,i(t)² [W];
``surface_velocity_rms_m_s``
    √(mean_t v_rms(t)²) of the channel ``housing/surface_velocity_rms`` [m/s], the
    r.m.s. over the surface (area-weighted) and over the window.

The bands of ``housing_bands`` cover the whole run, start-up included
(flexgear/builders/parts/housing_support.py ``HousingSupport.summaries``). The sum
levels here are that same summary evaluated over the settled window:
:func:`add_settled_bands` registers it on the built model as ``housing_bands_settled``
(a second ``BuiltModel.summaries`` entry, evaluated by the runner on the recorded
states from the settle time on), so the bands, the references and ρ c are those of
:mod:`flexgear.analysis.acoustics` (IEC 61260-1 base-10 bands; rectangular window,
mean removed: Parseval, the bands add up to the mean ERP of the fluctuating
velocities). ``mean_erp_W`` keeps the mean velocity in, so
10 log10(mean_erp_W / W₀) ≥ ``erp_sum_dB``, equal when the housing's mean velocity
over the window is zero (a housing on mounts in steady state). As ERP_b = ρ c A ⟨v²⟩_b
(A the surface's area), ``erp_sum_dB`` − ``velocity_sum_dB`` = 10 log10(ρ c A v₀² / W₀)
at every point of one housing.

Air: ρ c = 1.204 kg/m³ × 343.2 m/s = 413.2 Pa·s/m (:data:`flexgear.analysis.acoustics.
RHO_C_AIR`, dry air at 20 °C and 101.325 kPa, ISO 2533). A point whose run diverged
keeps the values over the samples it computed after the settle time (NaN when fewer
than two).
"""
from __future__ import annotations

import math
from pathlib import Path

__all__ = ["HOUSING_COLUMNS", "BANDS_KEY", "SETTLED_KEY", "ERP_CHANNEL", "VELOCITY_CHANNEL",
           "add_settled_bands", "windowed_states", "housing_metrics", "housing_points", "write_housing_table"]

#: column -> (unit, meaning); one value per point (repeated on each of its rows)
HOUSING_COLUMNS = {
    "erp_sum_dB": ("dB re 1 pW", "energetic sum of the one-third-octave ERP band levels, t ≥ settle time"),
    "velocity_sum_dB": ("dB re 1 nm/s", "energetic sum of the one-third-octave band levels of the area-weighted "
                                        "mean-square surface normal velocity, t ≥ settle time"),
    "mean_erp_W": ("W", "time mean of housing/erp = ρ c Σ A_i v_n,i², t ≥ settle time"),
    "surface_velocity_rms_m_s": ("m/s", "r.m.s. of housing/surface_velocity_rms over t ≥ settle time"),
}
#: The housing's whole-run bands in ``result.info`` (HousingSupport.summaries) and the
#: same summary over the settled window (:func:`add_settled_bands`).
BANDS_KEY = "housing_bands"
SETTLED_KEY = "housing_bands_settled"
ERP_CHANNEL = "housing/erp"
VELOCITY_CHANNEL = "housing/surface_velocity_rms"


def windowed_states(states, t0: float):
    """The :class:`~flexgear.builders.base.RecordedStates` at t ≥ ``t0`` [s] (the
    samples of :meth:`flexgear.results.result.Result.window`, views)."""
    from flexgear.builders.base import RecordedStates
    from flexgear.results.result import window_indices
    i0, i1, _, _ = window_indices(states.time, t0, None)
    if i1 - i0 < 2:
        raise ValueError(f"fewer than two samples at t >= {t0:g} s (the run ends at {float(states.time[-1]):g} s)")
    cut = slice(i0, i1)
    return RecordedStates(time=states.time[cut], q={n: a[cut] for n, a in states.q.items()},
                          v={n: a[cut] for n, a in states.v.items()},
                          extra={k: a[cut] for k, a in states.extra.items()})


def add_settled_bands(built, settle_time: float) -> bool:
    """Register ``housing_bands_settled``: the built model's own ``housing_bands``
    summary over the recorded states at t ≥ ``settle_time`` [s]. False (nothing
    added) when the model has no housing bands (no housing, or one without a surface)."""
    whole = built.summaries.get(BANDS_KEY)
    if whole is None:
        return False
    built.summaries[SETTLED_KEY] = lambda states: whole(windowed_states(states, settle_time))
    return True


def _mean_after(result, channel: str, settle_time: float, square: bool) -> float:
    """Mean of a channel (of its square) over t ≥ settle_time; NaN with fewer than two samples."""
    import numpy as np
    if channel not in result.channels or result.samples < 2 or float(result.time[-1]) <= settle_time:
        return math.nan
    w = result.window(settle_time, None)
    if w.samples < 2:
        return math.nan
    y = np.asarray(w.channel(channel), float)
    return float(np.mean(y * y) if square else np.mean(y))


def _level(bands, key: str) -> float:
    value = bands.get(key) if isinstance(bands, dict) else None  # a failed summary is {"error": ...}
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan


def housing_metrics(result, settle_time: float) -> dict | None:
    """The :data:`HOUSING_COLUMNS` of one point's run (module docstring), or None when
    the run has no housing surface (no ``housing/erp`` channel and no bands)."""
    info = result.info
    if ERP_CHANNEL not in result.channels and BANDS_KEY not in info and SETTLED_KEY not in info:
        return None
    bands = info.get(SETTLED_KEY)
    ms = _mean_after(result, VELOCITY_CHANNEL, settle_time, square=True)
    return {"erp_sum_dB": _level(bands, "erp_sum_dB"), "velocity_sum_dB": _level(bands, "velocity_sum_dB"),
            "mean_erp_W": _mean_after(result, ERP_CHANNEL, settle_time, square=False),
            "surface_velocity_rms_m_s": math.sqrt(ms) if ms >= 0.0 else math.nan}


def housing_points(df):
    """One row per point of a study table that has the housing columns: ``point``,
    ``key``, ``model``, the axes (every column before ``mesh``), the
    :data:`HOUSING_COLUMNS`, ``status``; empty when the table has none."""
    import pandas as pd
    if "erp_sum_dB" not in df:
        return pd.DataFrame()
    axes = list(df.columns[: list(df.columns).index("mesh")]) if "mesh" in df else ["point", "key", "model"]
    return df.drop_duplicates("point")[[*axes, *HOUSING_COLUMNS, "status"]].reset_index(drop=True)


def write_housing_table(df, out: str | Path) -> Path | None:
    """``out/housing.csv`` (atomically): :func:`housing_points` of the study table,
    one row per point; None when the table has no housing columns."""
    from flexgear.atomic import staged
    rows = housing_points(df)
    if rows.empty:
        return None
    path = Path(out) / "housing.csv"
    with staged(path) as (tmp,):
        rows.to_csv(tmp, index=False)
    return path
