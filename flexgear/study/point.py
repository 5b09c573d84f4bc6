"""One study point on a worker: build, simulate, reduce to rattle metrics.

:func:`run_point` is what a Dask worker runs. It takes the point as data (the
changed case data, the model, the times: no file and no flexgear object travel),
and returns a JSON-ready summary: status, times and one metrics row per unloaded
pair (:func:`flexgear.model.train.unloaded_pairs`: every loose gear not engaged at
t = 0, and the pairs of fixed gears off the power path). A run that diverges or is interrupted still reports its metrics over the
samples it computed after the settle time (``status`` says so); a point that
cannot be built or reduced reports ``error: <type>: <message>``. A run with a housing
surface also returns the housing's radiated-noise columns over the settled window
(:mod:`flexgear.study.housing`).
"""
from __future__ import annotations

import math
import time
import traceback

__all__ = ["run_point", "METRICS", "metrics_rows"]

#: Table column -> (RattleStats field, unit). The impulse of an impact is ∫|F_n| dt
#: over its contact episode; the rattle index is Σ J |Δω| per second
#: (:mod:`flexgear.analysis.rattle_metrics`).
METRICS = {
    "impacts_per_s": ("impacts_per_s", "1/s"),
    "mean_impulse_Ns": ("mean_impulse", "N·s"),
    "max_impulse_Ns": ("max_impulse", "N·s"),
    "peak_impact_force_N": ("peak_force", "N"),
    "rms_normal_force_N": ("rms_force", "N"),
    "contact_fraction": ("contact_fraction", "-"),
    "rattle_index_Nm": ("rattle_index", "N·m"),
}


def metrics_rows(case, result, settle_time: float) -> list[dict]:
    """One dict per unloaded pair: ``mesh``, ``gear`` and the :data:`METRICS`
    columns over the samples of ``result`` at t ≥ ``settle_time`` [s] (NaN when
    fewer than two samples are left, e.g. a run that diverged before it)."""
    from flexgear.analysis.rattle_metrics import rattle_stats
    from flexgear.model.train import unloaded_pairs
    rows = []
    after = result.samples >= 2 and float(result.time[-1]) > settle_time
    window = result.window(settle_time, None) if after else None
    for mesh, gear in unloaded_pairs(case).items():
        row = {"mesh": mesh, "gear": gear}
        force, speed = f"mesh/{mesh}/normal", f"gear/{gear}/speed"
        if window is not None and window.samples >= 2 and force in window.channels and speed in window.channels:
            st = rattle_stats(window.time, window.channel(force), window.channel(speed),
                              case.gearbox.gear(gear).polar_inertia)
            row.update({col: getattr(st, name) for col, (name, _) in METRICS.items()})
        else:
            row.update(dict.fromkeys(METRICS, math.nan))
        rows.append(row)
    return rows


def run_point(payload: dict) -> dict:
    """Run one point (see module docstring).

    Parameters
    ----------
    payload : ``case_data`` (parsed case TOML), ``source`` (name for messages),
        ``model``, ``end_time`` [s] or None (the case's), ``settle_time`` [s],
        ``keep_result`` (return the :class:`~flexgear.results.result.Result` too),
        ``fatigue`` (the study's ``[fatigue]`` table, or None), ``spectra`` (channels
        whose spectra the point returns, :func:`flexgear.study.spectra.point_spectra`)

    Returns
    -------
    dict
        ``status``, ``error`` (None when completed), ``wall_s`` (build + solve +
        metrics, on the worker), ``solve_s``, ``rows`` (:func:`metrics_rows`),
        with ``fatigue`` its columns (:func:`flexgear.study.fatigue.fatigue_metrics`), with a
        housing surface ``housing`` (:func:`flexgear.study.housing.housing_metrics`) and,
        with ``keep_result``, ``result``
    """
    t0 = time.perf_counter()
    out = {"status": "completed", "error": None, "solve_s": 0.0, "rows": [], "result": None}
    try:
        from flexgear.builders.registry import get_builder
        from flexgear.errors import SimulationError
        from flexgear.model.case import case_from_data
        from flexgear.simulation.runner import run
        case = case_from_data(payload["case_data"], source=payload.get("source", "<point>"))
        builder = get_builder(payload["model"])
        builder.check(case)
        built = builder.build(case)
        from flexgear.study.housing import add_settled_bands, housing_metrics
        add_settled_bands(built, payload.get("settle_time", 0.0))  # the housing's bands over t >= settle time
        t1 = time.perf_counter()
        try:
            result = run(built, case.solver, end_time=payload.get("end_time"), progress=False,
                         catch_signals=False)
        except SimulationError as err:
            result = err.partial
            out["status"] = str(result.info.get("status")) if result is not None else f"diverged: {err}"
            out["error"] = str(err)
        out["solve_s"] = time.perf_counter() - t1
        if result is not None:
            out["rows"] = metrics_rows(case, result, payload.get("settle_time", 0.0))
            housing = housing_metrics(result, payload.get("settle_time", 0.0))
            if housing is not None:
                out["housing"] = housing
            if payload.get("spectra"):
                from flexgear.study.spectra import point_spectra
                out["spectra"] = point_spectra(result, payload["spectra"], payload.get("settle_time", 0.0))
            if payload.get("fatigue") is not None:
                from flexgear.study.fatigue import fatigue_metrics
                out["fatigue"] = fatigue_metrics(case, result, payload.get("settle_time", 0.0), payload["fatigue"])
            if payload.get("keep_result"):
                out["result"] = result
    except Exception as exc:  # a point never takes the study down: record it
        out["status"] = f"error: {type(exc).__name__}: {exc}"
        out["error"] = traceback.format_exc(limit=6)
    out["wall_s"] = time.perf_counter() - t0
    return out
