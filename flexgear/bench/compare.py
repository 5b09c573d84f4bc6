"""Run several models of one case side by side and compare them, as the source
papers do (seed 000 Fig. 9–12 and Table 2; seed 002's peak mesh force; seed 003's
spectra).

    run_models(case_file, models, out, end_time, jobs) -> ModelRuns (folders, wall, jobs, timings)
    compare(case, results, reference, window=, settle_time=) -> comparison (comparison.json)
    write_report(case, results, comparison, out) -> report.md (+ PNG figures)

Steady window. Every statistic of the comparison — per channel peak (max |x|), RMS,
peak-to-peak and mean, the force-peak counts and the rattle statistics — is taken
over one steady window [t0, t1], the same for every model: by default the second
half of the run (meant to leave out the start-up transient: first contact, load
ramp, shaft wind-up), or from ``settle_time`` to the end, or an explicit
``window=(t0, t1)``. The window is in comparison.json (``window``) and report.md.
Only ``startup_peak`` (max |x| over the whole run, start-up included) looks at the
whole run; it is an extra field, never used for a difference or a finding.

Force peaks: local maxima of |F| of a force channel inside the window above a
threshold of twice the reference model's RMS of that channel in the window (the
same threshold for every model, so the counts compare). Rattle statistics per
rattling pair (a mesh with a loose gear that is not engaged at t = 0):
analysis/rattle_metrics.py, over the window.

Timings. Each model runs in a worker process (``jobs`` at a time). ``wall_time_s``
is the solver's wall time (result.info); ``cpu_time_s`` the CPU time of the same
solve, measured in the worker (:func:`time.process_time`); ``run_cpu_time_s`` /
``run_wall_time_s`` the whole model run (build, solve, save, plots). Models that
share the cores (with each other or with other jobs) wait for them, which adds to
their wall time, not to their CPU time, so ``ratio_to_reference`` divides CPU
times: it means what the wall-time ratio of serial runs (seed 000 Table 2) means
(``ratio_basis``; wall times when a CPU time is missing). ``jobs`` is the number
of models run at a time, ``cores`` the cores available. ``wall_ratio_to_reference``
is the raw wall ratio.

Each model run follows :mod:`flexgear.simulation.pipeline`: the output folder and
every model's ``check`` are tried before any run; a diverged model is compared
over the samples it has in the window (its ``status`` is in comparison.json), one
with no sample is left out (``excluded``); an interrupted model run (SIGINT /
SIGTERM, or the bench itself interrupted: the other workers get SIGTERM and save
what they have) raises :class:`SimulationInterrupted`.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import NamedTuple

import numpy as np

from flexgear.analysis.rattle_metrics import RattleStats, rattle_stats
from flexgear.atomic import staged
from flexgear.errors import SimulationError, SimulationInterrupted
from flexgear.model.case import Case, load_case
from flexgear.model.train import rattling_pairs
from flexgear.results.result import Result, load_result, window_indices

PEAK_THRESHOLD_RMS = 2.0
COST_RANK = {"modal": 0, "equivalent": 1, "rigid": 2, "torsional": 3}  # µs/step: 86, 31, 27 (three-speed case)
#: The default steady window: this fraction of the run at its end.
DEFAULT_STEADY_FRACTION = 0.5
#: A force channel whose largest |F| (whole run, every model) is at most this
#: fraction of the largest force of the comparison counts as zero (report.md
#: leaves it out).
ZERO_FORCE_FRACTION = 1e-9
#: Findings: a model "predicts far fewer impacts" below this fraction of the reference's.
FEW_IMPACTS_FRACTION = 0.5
#: Findings: "loaded" force channels carry at least this fraction of the largest force RMS.
LOADED_FRACTION = 0.1


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity, else the core count)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1


# --------------------------------------------------------------------------- #
# running
# --------------------------------------------------------------------------- #
@contextlib.contextmanager
def _solve_cpu_clock():
    """Measure the CPU time of the solver's time integration in this process: wraps
    :func:`flexgear.simulation.runner._solve` (the span whose wall time is
    ``info["wall_time_s"]``) while the block runs; yields the list of CPU times
    [s] of the solves (empty if the runner has no such function)."""
    from flexgear.simulation import runner
    spent: list[float] = []
    real = getattr(runner, "_solve", None)
    if real is None:
        yield spent
        return

    def timed(*args, **kwargs):
        c0 = time.process_time()
        try:
            return real(*args, **kwargs)
        finally:
            spent.append(time.process_time() - c0)

    runner._solve = timed
    try:
        yield spent
    finally:
        runner._solve = real


def _run_one(case_file: str, model: str, out: str, end_time: float | None) -> tuple[str, int, dict]:
    """One model run (in a worker process): (folder, exit code, timings) with
    timings ``cpu_time_s`` (the solve), ``run_cpu_time_s`` and ``run_wall_time_s``
    (load, build, solve, save, plots)."""
    from flexgear.simulation.pipeline import run_model
    w0, c0 = time.perf_counter(), time.process_time()
    with _solve_cpu_clock() as solves:
        run = run_model(load_case(case_file), model, Path(out), end_time, progress=False)
    timings = {"cpu_time_s": sum(solves) if solves else None,
               "run_cpu_time_s": time.process_time() - c0, "run_wall_time_s": time.perf_counter() - w0}
    return str(run.folder), run.exit_code, timings


class ModelRuns(NamedTuple):
    """What :func:`run_models` returns."""

    folders: dict[str, Path]  #: {model: result folder}
    wall_s: float  #: wall time of the whole bench run [s]
    jobs: int  #: models run at a time (worker processes)
    timings: dict[str, dict]  #: {model: {cpu_time_s, run_cpu_time_s, run_wall_time_s}}


def run_models(case_file: str | Path, models: list[str], out: str | Path, end_time: float | None = None,
               jobs: int | None = None) -> ModelRuns:
    """Simulate each model in its own process (up to ``jobs`` at once, default the
    core count); returns :class:`ModelRuns` (folders, wall time of the whole run
    [s], the number of models run at a time, per-model CPU and wall timings).

    Raises :class:`SimulationInterrupted` if a model run was interrupted (the
    others are still saved)."""
    jobs = jobs or available_cores()
    t0 = time.perf_counter()
    folders, codes, timings = {}, {}, {}
    if jobs == 1:
        for m in models:
            folder, codes[m], timings[m] = _run_one(str(case_file), m, str(out), end_time)
            folders[m] = Path(folder)
            if codes[m] > 128:
                break
    else:
        # the costliest first, so that the pool stays balanced (benchmarks/README.md)
        order = sorted(models, key=lambda m: COST_RANK.get(m, 0))
        with ProcessPoolExecutor(max_workers=min(jobs, len(models))) as pool:
            try:
                futures = {m: pool.submit(_run_one, str(case_file), m, str(out), end_time) for m in order}
                for m in models:
                    folder, codes[m], timings[m] = futures[m].result()
                    folders[m] = Path(folder)
            except BaseException:  # Ctrl-C / SIGTERM of the bench: the workers stop and save too
                _stop_workers(pool)
                raise
    stopped = {m: c for m, c in codes.items() if c > 128}
    if stopped:
        raise SimulationInterrupted(f"bench: {', '.join(stopped)} interrupted; results in {Path(out)}",
                                    signum=next(iter(stopped.values())) - 128)
    return ModelRuns(folders, time.perf_counter() - t0, min(jobs, len(models)), timings)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """SIGTERM to every live worker of ``pool`` (each stops after its current step
    and saves its samples; see simulation/runner.py)."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        if proc.is_alive() and proc.pid:
            try:
                os.kill(proc.pid, signal.SIGTERM)
            except OSError:
                pass


# --------------------------------------------------------------------------- #
# the steady window
# --------------------------------------------------------------------------- #
def _check_window(window, settle_time) -> tuple[tuple[float | None, float | None] | None, float | None]:
    """The arguments, checked: ``window`` a pair (t0, t1) of times [s] or None each,
    finite, t0 >= 0, t0 < t1; ``settle_time`` a finite time >= 0 [s]. ValueError if not."""
    if window is not None and settle_time is not None:
        raise ValueError("give either window=(t0, t1) or settle_time, not both")
    if window is not None:
        try:
            t0, t1 = window
        except (TypeError, ValueError):
            raise ValueError(f"window must be a pair (t0, t1) of times [s], got {window!r}") from None
        bounds = []
        for name, v in (("t0", t0), ("t1", t1)):
            if v is None:
                bounds.append(None)
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(float(v)):
                raise ValueError(f"window {name} must be a finite time [s] or None, got {v!r}")
            bounds.append(float(v))
        t0, t1 = bounds
        if t0 is not None and t0 < 0.0:
            raise ValueError(f"window t0 = {t0} s is before the start of the run (0 s)")
        if t0 is not None and t1 is not None and not t0 < t1:
            raise ValueError(f"window t0 = {t0} s must be before t1 = {t1} s")
        return (t0, t1), None
    if settle_time is not None:
        if isinstance(settle_time, bool) or not isinstance(settle_time, (int, float, np.floating, np.integer)) \
                or not math.isfinite(float(settle_time)) or float(settle_time) < 0.0:
            raise ValueError(f"settle_time must be a finite time >= 0 s, got {settle_time!r}")
        return None, float(settle_time)
    return None, None


def steady_window(results: dict[str, Result], window: tuple[float | None, float | None] | None = None,
                  settle_time: float | None = None, reference: str | None = None) -> dict:
    """The steady window every statistic of :func:`compare` is taken over.

    Parameters
    ----------
    results : the results compared (the run spans from the earliest first sample
        to the latest last sample of any of them)
    window : (t0, t1) [s], either None for the run's start / end
    settle_time : the window is [settle_time, end of the run] (e.g. the case's
        ``[solver] settle_time_s``); None: the default
    reference : the reference model; an explicit window or settle time that holds
        fewer than two of its samples falls back to the default (with a ``note``)

    With neither ``window`` nor ``settle_time`` the window is the second half of
    the run.

    Returns
    -------
    dict
        ``t0_s``, ``t1_s`` [s], ``source`` (``"default"``, ``"settle_time"`` or
        ``"window"``), ``description`` (one line for report.md), ``run_s``
        ([first, last] sample time of the run [s]) and, after a fallback, ``note``

    Raises
    ------
    ValueError
        for a window that is not a pair of finite times with t0 < t1, t0 >= 0, or
        a negative / non-finite settle time
    """
    window, settle_time = _check_window(window, settle_time)
    start = min(float(r.time[0]) for r in results.values() if r.samples)
    end = max(float(r.time[-1]) for r in results.values() if r.samples)
    default = {"t0_s": start + DEFAULT_STEADY_FRACTION * (end - start), "t1_s": end, "source": "default",
               "description": "the second half of the run (the default)"}
    if window is None and settle_time is None:
        return {**default, "run_s": [start, end]}
    if window is not None:
        t0 = start if window[0] is None else window[0]
        t1 = end if window[1] is None else min(window[1], end)
        chosen = {"t0_s": t0, "t1_s": t1, "source": "window",
                  "description": "as given (window)"}
        asked = f"window ({window[0]}, {window[1]}) s"
    else:
        t0, t1 = settle_time, end
        chosen = {"t0_s": t0, "t1_s": t1, "source": "settle_time",
                  "description": f"from the settle time {settle_time:.4g} s to the end of the run"}
        asked = f"settle time {settle_time} s"
    ref = results.get(reference) if reference else None
    ref = ref if ref is not None else next(r for r in results.values() if r.samples)
    i0, i1, _, _ = window_indices(ref.time, t0, t1) if t0 < t1 else (0, 0, 0, 0)
    if i1 - i0 < 2:
        return {**default, "run_s": [start, end],
                "note": f"the {asked} holds fewer than two samples of the {ref.model} run "
                        f"({start:.4g}–{end:.4g} s); the default window is used"}
    return {**chosen, "run_s": [start, end]}


def _in_window(r: Result, t0: float, t1: float) -> Result | None:
    """``r`` restricted to [t0, t1], or None when that holds fewer than two samples."""
    if r.samples == 0:
        return None
    i0, i1, _, _ = window_indices(r.time, t0, t1)
    return r.window(t0, t1) if i1 - i0 >= 2 else None


# --------------------------------------------------------------------------- #
# statistics
# --------------------------------------------------------------------------- #
def _peaks(y: np.ndarray, threshold: float) -> int:
    a = np.abs(y)
    if a.size < 3:
        return 0
    mid = (a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]) & (a[1:-1] > threshold)
    return int(np.count_nonzero(mid))


_STAT_KEYS = ("peak", "rms", "peak_to_peak", "mean")


def _stats(y: np.ndarray | None) -> dict:
    if y is None or np.size(y) == 0:
        return dict.fromkeys(_STAT_KEYS)
    return {"peak": float(np.max(np.abs(y))), "rms": float(np.sqrt(np.mean(y ** 2))),
            "peak_to_peak": float(np.ptp(y)), "mean": float(np.mean(y))}


def _rel(value: float | None, ref: float | None) -> float | None:
    """(value - ref) / ref; 0 when both are 0; None when only ref is 0 or either is missing."""
    if value is None or ref is None:
        return None
    if ref == 0.0:
        return 0.0 if value == 0.0 else None
    return (value - ref) / ref


def _is_force(ch: str, unit: str) -> bool:
    return ch.startswith(("mesh/", "bearing/")) and unit == "N"


def compare(case: Case, results: dict[str, Result], reference: str, bench_wall_s: float | None = None, *,
            window: tuple[float | None, float | None] | None = None, settle_time: float | None = None,
            timings: dict[str, dict] | None = None, jobs: int | None = None) -> dict:
    """Run times, per-channel statistics with relative differences to ``reference``,
    force-peak counts and rattle statistics, all over one steady window (module
    docstring).

    Parameters
    ----------
    case : the case run
    results : {model: Result}, each with at least one sample
    reference : the model the others are compared with (a key of ``results``)
    bench_wall_s : wall time of the whole bench [s]
    window : (t0, t1) [s] of the steady window (None for the run's start / end)
    settle_time : or: the window starts here and ends at the end of the run [s]
        (e.g. the case's ``[solver] settle_time_s``); None and ``window`` None:
        the second half of the run
    timings : {model: {"cpu_time_s", "run_cpu_time_s", "run_wall_time_s"}} from
        :func:`run_models` (None: CPU times unknown, ratios use wall times)
    jobs : models that ran at a time (None: unknown)

    Returns
    -------
    dict
        the content of comparison.json: ``window`` (:func:`steady_window`),
        ``models`` (timings: ``wall_time_s``, ``cpu_time_s``,
        ``ratio_to_reference`` of CPU times — wall times when a CPU time is
        missing, see ``ratio_basis`` —, ``wall_ratio_to_reference``, status),
        ``jobs``, ``cores``, ``channels`` ({channel: {"unit", model: stats}};
        stats over the window ``peak``, ``rms``, ``peak_to_peak``, ``mean``,
        ``peak_rel_diff``, ``rms_rel_diff``, force channels
        ``peaks_above_threshold``; over the whole run ``startup_peak``),
        ``rattle`` ({mesh: {model: RattleStats over the window}}),
        ``zero_force_channels``

    Raises
    ------
    ValueError
        for a malformed ``window`` or ``settle_time``
    """
    win = steady_window(results, window, settle_time, reference)
    t0, t1 = win["t0_s"], win["t1_s"]
    steady = {name: _in_window(r, t0, t1) for name, r in results.items()}
    win["samples"] = {name: (0 if w is None else w.samples) for name, w in steady.items()}
    ref = results[reference]
    timings = timings or {}
    models = {}
    for name, r in results.items():
        info = r.info
        tm = timings.get(name, {})
        models[name] = {"wall_time_s": info.get("wall_time_s"), "cpu_time_s": tm.get("cpu_time_s"),
                        "run_wall_time_s": tm.get("run_wall_time_s"), "run_cpu_time_s": tm.get("run_cpu_time_s"),
                        "steps": info.get("steps"), "dof": info.get("dof"),
                        "us_per_step": info.get("us_per_step"), "formulation": info.get("formulation"),
                        "status": info.get("status")}
    use_cpu = all(m["cpu_time_s"] for m in models.values())
    basis = "cpu_time_s" if use_cpu else "wall_time_s"
    for m in models.values():
        m["ratio_to_reference"] = (m[basis] or 0) / (models[reference][basis] or 1)
        m["wall_ratio_to_reference"] = (m["wall_time_s"] or 0) / (models[reference]["wall_time_s"] or 1)

    channels = {}
    ref_w = steady[reference]
    for ch in ref.names():
        row = {"unit": ref.unit(ch)}
        ref_stats = _stats(None if ref_w is None else ref_w.channel(ch))
        threshold = PEAK_THRESHOLD_RMS * (ref_stats["rms"] or 0.0)
        for name, r in results.items():
            if ch not in r.channels:
                continue
            w = steady[name]
            y = None if w is None else w.channel(ch)
            st = _stats(y)
            if _is_force(ch, row["unit"]):
                st["peaks_above_threshold"] = None if y is None else _peaks(y, threshold)
            for key in ("peak", "rms"):
                st[f"{key}_rel_diff"] = _rel(st[key], ref_stats[key])
            st["startup_peak"] = float(np.max(np.abs(r.channel(ch))))
            row[name] = st
        channels[ch] = row

    largest = max((s["startup_peak"] for ch, row in channels.items() if _is_force(ch, row["unit"])
                   for k, s in row.items() if k != "unit"), default=0.0)
    zero = [ch for ch, row in channels.items() if _is_force(ch, row["unit"])
            and all(s["startup_peak"] <= ZERO_FORCE_FRACTION * largest for k, s in row.items() if k != "unit")]

    rattle = {}
    for mesh, gear in rattling_pairs(case).items():
        j = case.gearbox.gear(gear).polar_inertia
        per = {}
        for name, w in steady.items():
            if w is None or f"mesh/{mesh}/normal" not in w.channels or f"gear/{gear}/speed" not in w.channels:
                per[name] = dict.fromkeys(RattleStats.__dataclass_fields__)
                continue
            per[name] = rattle_stats(w.time, w.channel(f"mesh/{mesh}/normal"),
                                     w.channel(f"gear/{gear}/speed"), j).as_dict()
        rattle[mesh] = per
    serial = sum((m["wall_time_s"] or 0) for m in models.values())
    serial_cpu = sum((m["cpu_time_s"] or 0) for m in models.values()) if use_cpu else None
    return {"case": case.name, "reference": reference, "window": win, "models": models,
            "ratio_basis": basis, "jobs": jobs, "cores": available_cores(), "bench_wall_s": bench_wall_s,
            "serial_model_wall_s": serial, "serial_model_cpu_s": serial_cpu,
            "peak_threshold": f"{PEAK_THRESHOLD_RMS} x RMS of the reference in the window",
            "channels": channels, "zero_force_channels": zero, "rattle": rattle}


def write_json(data: dict, path: Path) -> Path:
    with staged(path) as (tmp,):
        tmp.write_text(json.dumps(data, indent=2, default=float))
    return path


# --------------------------------------------------------------------------- #
# report.md
# --------------------------------------------------------------------------- #
def _fmt(v, digits=4):
    return "–" if v is None else f"{v:.{digits}g}"


def _pct(v):
    return "–" if v is None else f"{100 * v:+.1f} %"


def _times(ratio: float) -> str:
    return f"{ratio:.2g}×" if ratio < 0.095 else f"{ratio:.2f}×"


def _speed_finding(comparison: dict) -> str | None:
    ref = comparison["reference"]
    models = comparison["models"]
    others = {n: m["ratio_to_reference"] for n, m in models.items() if n != ref and m["ratio_to_reference"]}
    if not others:
        return None
    what = "CPU time" if comparison.get("ratio_basis") == "cpu_time_s" else "wall time"
    fastest = min(others, key=others.get)
    parts = ", ".join(f"{n} {_times(r)}" for n, r in sorted(others.items(), key=lambda kv: kv[1]))
    if others[fastest] < 1.0:
        head = f"**{fastest}** is the fastest relative to {ref}: {_times(others[fastest])} its {what}"
    else:
        head = f"no model is faster than {ref}; the least slow is {fastest} at {_times(others[fastest])} its {what}"
    tail = f" (serial-equivalent ratios: {parts})" if len(others) > 1 else " (serial-equivalent)"
    return f"Run time: {head}{tail}."


def _force_finding(comparison: dict) -> str | None:
    ref = comparison["reference"]
    rows = [(ch, row) for ch, row in comparison["channels"].items()
            if _is_force(ch, row["unit"]) and ch not in comparison.get("zero_force_channels", [])]
    ref_rms = {ch: (row.get(ref) or {}).get("rms") or 0.0 for ch, row in rows}
    top = max(ref_rms.values(), default=0.0)
    if top <= 0.0:
        return None
    worst, loaded_worst = None, None
    for ch, row in rows:
        for name, st in row.items():
            if name in ("unit", ref) or st.get("rms_rel_diff") is None:
                continue
            d = abs(st["rms_rel_diff"])
            cand = (d, ch, name, st["rms_rel_diff"], st["rms"], ref_rms[ch])
            if ref_rms[ch] > ZERO_FORCE_FRACTION * top and (worst is None or d > worst[0]):
                worst = cand
            if ref_rms[ch] >= LOADED_FRACTION * top and (loaded_worst is None or d > loaded_worst[0]):
                loaded_worst = cand
    if worst is None:
        return None
    _, ch, name, rel, rms, rrms = worst
    text = (f"Forces: the largest RMS difference is **{ch}**, {name} {_pct(rel)} against {ref} "
            f"(RMS {_fmt(rms)} N vs {_fmt(rrms)} N).")
    if loaded_worst is not None and loaded_worst[1:3] != worst[1:3]:
        text += (f" On the loaded channels (RMS ≥ {100 * LOADED_FRACTION:.0f} % of the largest, "
                 f"{_fmt(top)} N) every model is within {100 * loaded_worst[0]:.2g} % of {ref} "
                 f"(largest: {loaded_worst[1]}, {loaded_worst[2]}).")
    return text


def _impact_law(results: dict[str, Result] | None, model: str, mesh: str) -> bool:
    if not results or model not in results:
        return False
    law = (results[model].info.get("mesh_laws") or {}).get(mesh) or {}
    return law.get("kind") == "impact"


def _rattle_findings(case: Case, comparison: dict, results: dict[str, Result] | None) -> list[str]:
    ref = comparison["reference"]
    out = []
    explained: set[str] = set()  # models whose IMPACT-law reason was given already
    for mesh, per in comparison["rattle"].items():
        r_st = per.get(ref) or {}
        r_imp = r_st.get("impacts_per_s")
        if r_imp is None:
            continue
        parts = [f"{ref} {_fmt(r_imp, 3)} /s (reference)"]
        fewer = []
        for name, st in per.items():
            imp = st.get("impacts_per_s")
            if name == ref or imp is None:
                continue
            rel = f"{_times(imp / r_imp)}" if r_imp > 0 else "–"
            parts.append(f"{name} {_fmt(imp, 3)} /s ({rel})")
            if r_imp > 0 and imp < FEW_IMPACTS_FRACTION * r_imp:
                fewer.append((name, imp, st))
        text = f"Rattle, mesh {mesh}: impacts per second {', '.join(parts)}."
        for name, imp, st in fewer:
            text += f" {name} predicts far fewer idle-gear impacts ({_times(imp / r_imp)} {ref})"
            if _impact_law(results, name, mesh) and not _impact_law(results, ref, mesh):
                cf, r_cf = st.get("contact_fraction"), r_st.get("contact_fraction")
                if name in explained:
                    text += (f", for the same reason (IMPACT law; contact fraction {_fmt(cf, 2)} "
                             f"against {_fmt(r_cf, 2)}).")
                    continue
                explained.add(name)
                gm = next((m for m in case.gearbox.meshes if m.name == mesh), None)
                law = ("" if gm is None else
                       f" with up to C_max = {gm.impact.max_damping / 1e3:.4g} N·s/mm, reached at "
                       f"{1e3 * gm.impact.penetration_depth:.3g} mm of penetration")
                stays = cf is not None and r_cf is not None and cf > r_cf
                text += (f": its IMPACT contact law (docs/physics.md §3) damps every contact{law}"
                         + (", so the idle gear stays on the flank instead of bouncing off" if stays else "")
                         + f" (contact fraction {_fmt(cf, 2)} against {_fmt(r_cf, 2)})")
            text += "."
        out.append(text)
    return out


def summary_findings(case: Case, comparison: dict, results: dict[str, Result] | None = None) -> list[str]:
    """The findings of report.md's summary, computed from ``comparison``: the
    fastest model relative to the reference (serial-equivalent ratios), the force
    channel with the largest RMS difference to the reference (and how far the
    loaded channels agree), per rattling pair each model's impacts per second
    against the reference's, naming a model with far fewer impacts (below
    :data:`FEW_IMPACTS_FRACTION` of the reference) and, when its mesh law is the
    IMPACT law (``results[m].info["mesh_laws"]``), why."""
    found = [_speed_finding(comparison), _force_finding(comparison)]
    found += _rattle_findings(case, comparison, results)
    return [f for f in found if f]


RATTLE_DEFINITIONS = (
    "An *impact* is a contact onset: the normal force of the pair (either flank) goes from 0 to "
    "nonzero between two samples. **impacts/s** = impacts in the window / window length [1/s]. "
    "**Rattle index** = Σ J |Δω| / window length [N·m·s/s = N·m]: J is the polar inertia of the "
    "rattling (loose) gear [kg·m²], Δω its speed change across each contact episode (last sample "
    "before the contact to the first after it) [rad/s]; the angular impulse the impacts deliver per "
    "second. **Mean impulse** = ∫|F_n| dt per impact [N·s]. **Contact fraction** = share of samples "
    "in contact [–]; **back flank** = share of the contact time on the back flank [–]; **RMS accel.** "
    "= RMS angular acceleration of the loose gear [rad/s²] (flexgear/analysis/rattle_metrics.py, "
    "docs/physics.md §7).")


def _timing_note(comparison: dict) -> str:
    jobs, cores = comparison.get("jobs"), comparison.get("cores")
    cpu = comparison.get("ratio_basis") == "cpu_time_s"
    if jobs is None:
        ran = "The models' concurrency is not recorded"
    elif jobs == 1:
        ran = f"Models ran one at a time on {cores} cores"
    else:
        ran = f"Models ran {jobs} at a time on {cores} cores"
    if cpu:
        why = ("; ratios use CPU time (of the solve, the span of the wall time), which waiting for a shared "
               "core does not add to, so they mean what the wall-time ratio of serial runs means "
               "(Table 2 of Han et al., 2009 [S0]; README, \"Where the numbers come from\")")
    elif jobs == 1:
        why = "; ratios use the wall time of these serial runs"
    else:
        why = ("; ratios use wall time (CPU time not measured), inflated where the runs competed for the cores")
    return ran + why + "."


def _force_rows(comparison: dict) -> list[str]:
    names = list(comparison["models"])
    lines = []
    zero = set(comparison.get("zero_force_channels", []))
    for ch, row in comparison["channels"].items():
        if not _is_force(ch, row["unit"]) or ch in zero:
            continue
        for name in names:
            if name in row:
                s = row[name]
                n = s.get("peaks_above_threshold")
                lines.append(f"| {ch} | {name} | {_fmt(s['peak'])} | {_fmt(s['rms'])} | {_fmt(s['peak_to_peak'])} | "
                             f"{_fmt(s['mean'])} | {_pct(s['peak_rel_diff'])} | {_pct(s['rms_rel_diff'])} | "
                             f"{'–' if n is None else n} | {_fmt(s['startup_peak'])} |")
    return lines


def _layout_and_interference(case: Case, comparison: dict, out: Path) -> list[str]:
    """report.md sections: the layout sketch of the case (results/layout.py) and the
    interference diagram (analysis/interference.py) with the crossings of loaded
    meshes and engine orders inside the operating range. The diagram linearises the
    equivalent model when it was benched (within about 1 % of the modal model's
    modes at a fraction of the cost), else the reference model."""
    import logging

    from flexgear.results.layout import save_layout_figure
    lines = ["", "## Layout", "", "![layout](layout.png)"]
    save_layout_figure(case, out / "layout.png")
    from flexgear.analysis.interference import has_speed_range, interference, save_interference_figure
    if not has_speed_range(case):
        return lines
    model = "equivalent" if "equivalent" in comparison["models"] else comparison["reference"]
    try:
        from flexgear.builders.registry import get_builder
        builder = get_builder(model)
        if hasattr(builder, "formulation"):
            builder.formulation = "superelement"
        diagram = interference(case, builder)
        save_interference_figure(diagram, out / "interference.png")
    except Exception as exc:  # noqa: BLE001 - the comparison stands without the diagram
        logging.getLogger("flexgear").warning("interference diagram left out: %s", exc)
        return lines + ["", f"Interference diagram left out: {exc}."]
    loaded = [c for c in diagram.inside() if c.loaded]
    lines += ["", f"## Interference ({model} model, modes of each engaged-gear state)", "",
              "Mesh frequencies (1×, 2×, 3× GMF of loaded meshes) and engine orders that meet a system mode "
              "inside the state's operating speed range (a mode within ±5 % counts as near):", ""]
    if loaded:
        lines += ["| state | engine speed [rpm] | mode [Hz] | mode kind | excitation | crossing |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for c in loaded:
            d = c.as_dict()
            lines.append(f"| {d.get('state')} | {_fmt(d.get('rpm'))} | {_fmt(d.get('mode_hz'))} | "
                         f"{d.get('mode_kind')} | {d.get('excitation')} | {d.get('kind', 'crossing')} |")
    else:
        lines += ["None."]
    return lines + ["", "![interference](interference.png)"]


def _housing_rows(results: dict[str, Result]) -> list[str]:
    """The housing's radiated-noise outputs per model (``housing_bands`` of its run:
    builders/parts/housing_support.py), when a model has them."""
    rows = [(name, r.info.get("housing_bands")) for name, r in results.items()]
    rows = [(name, b) for name, b in rows if isinstance(b, dict) and "erp_sum_dB" in b]
    if not rows:
        return []
    lines = ["", "## Housing noise (whole run; one-third-octave bands in each model's housing_bands.csv)", "",
             "Equivalent radiated power ERP = ρ c Σ A v_n² (air at 20 °C, radiation efficiency 1) and the "
             "area-weighted mean-square surface normal velocity, energetic sums of the IEC 61260-1 bands.", "",
             "| model | mean ERP [W] | ERP level [dB re 1 pW] | velocity level [dB re 1 nm/s] | "
             "loudest band [Hz] | its ERP level [dB re 1 pW] |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, b in rows:
        levels = [(lv, f) for lv, f in zip(b["erp_dB"], b["nominal_hz"]) if lv is not None]
        top_level, top_f = max(levels) if levels else (None, None)
        lines.append(f"| {name} | {_fmt(b['mean_erp_W'])} | {_fmt(b['erp_sum_dB'])} | {_fmt(b['velocity_sum_dB'])} | "
                     f"{_fmt(top_f)} | {_fmt(top_level)} |")
    return lines


def write_report(case: Case, results: dict[str, Result], comparison: dict, out: Path) -> Path:
    """report.md: a summary of findings computed from ``comparison``
    (:func:`summary_findings`), the steady window, the timing table
    (serial-equivalent ratios), the force table (window statistics, start-up peak
    as an extra column; channels zero in every model left out), the rattle table
    with its definitions, and the figures (PNG next to it,
    :func:`flexgear.bench.figures.save_comparison_figures`)."""
    from flexgear.bench.figures import save_comparison_figures
    figures = save_comparison_figures(case, results, out, comparison=comparison)
    ref = comparison["reference"]
    win = comparison.get("window") or {}
    lines = [f"# {case.name}: model comparison", "", case.description, ""]
    findings = summary_findings(case, comparison, results)
    if findings:
        lines += ["## Summary", "", " ".join(findings), ""]
    lines += [f"Reference model: **{ref}**. Simulated {results[ref].time[-1]:.4g} s."]
    if win:
        lines += ["", f"Steady window: **{win['t0_s']:.4g}–{win['t1_s']:.4g} s**, {win['description']}. "
                      "Every statistic below (peak, RMS, peak-to-peak, mean, peak counts, rattle) is taken over "
                      "it; only the *start-up peak* column is over the whole run, start-up transient included."]
        if win.get("note"):
            lines += ["", f"Note: {win['note']}."]
    lines += ["", "## Run times", "", _timing_note(comparison), "",
              "| model | formulation | DOF [–] | steps [–] | wall [s] | CPU [s] | µs/step (wall) [µs] | "
              "CPU / reference [–] | wall / reference [–] |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    cpu = comparison.get("ratio_basis") == "cpu_time_s"
    for name, m in comparison["models"].items():
        ratio = _fmt(m["ratio_to_reference"], 3) if cpu else "–"
        lines.append(f"| {name} | {m['formulation'] or '–'} | {m['dof']} | {m['steps']} | {_fmt(m['wall_time_s'])} | "
                     f"{_fmt(m.get('cpu_time_s'))} | {_fmt(m['us_per_step'])} | {ratio} | "
                     f"{_fmt(m.get('wall_ratio_to_reference'), 3)} |")
    if comparison.get("bench_wall_s") is not None:
        cpu_sum = comparison.get("serial_model_cpu_s")
        lines += ["", f"Bench wall time {comparison['bench_wall_s']:.1f} s for "
                      f"{comparison['serial_model_wall_s']:.1f} s of model solves (wall"
                  + (f"; {cpu_sum:.1f} s CPU)." if cpu_sum is not None else ").")]
    lines += ["", "## Forces (steady window; relative difference to the reference)", "",
              f"Peak = max |F|; peaks > threshold: local maxima of |F| above {comparison['peak_threshold']}.", "",
              "| channel | model | peak [N] | RMS [N] | peak-to-peak [N] | mean [N] | peak diff [%] | RMS diff [%] | "
              "peaks > threshold [count] | start-up peak, whole run [N] |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    lines += _force_rows(comparison)
    zero = comparison.get("zero_force_channels", [])
    if zero:
        lines += ["", f"Left out, zero in every model (|F| ≤ {ZERO_FORCE_FRACTION:g} × the largest force): "
                      + ", ".join(zero) + "."]
    if comparison["rattle"]:
        lines += ["", "## Rattle (per rattling pair, steady window)", "", RATTLE_DEFINITIONS, "",
                  "| mesh | model | impacts/s [1/s] | rattle index [N·m] | mean impulse [N·s] | "
                  "contact fraction [–] | back flank [–] | RMS accel. [rad/s²] |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for mesh, per in comparison["rattle"].items():
            for name, st in per.items():
                lines.append(f"| {mesh} | {name} | {_fmt(st['impacts_per_s'])} | {_fmt(st['rattle_index'])} | "
                             f"{_fmt(st['mean_impulse'])} | {_fmt(st['contact_fraction'], 3)} | "
                             f"{_fmt(st['back_flank_fraction'], 3)} | {_fmt(st['rms_acceleration'])} |")
    lines += _housing_rows(results)
    lines += _layout_and_interference(case, comparison, out)
    lines += ["", "## Figures", ""] + [f"![{p.stem}]({p.name})" for p in figures]
    path = out / "report.md"
    with staged(path) as (tmp,):
        tmp.write_text("\n".join(lines) + "\n")
    return path


def bench(case_file: str | Path, models: list[str], reference: str, out: str | Path,
          end_time: float | None = None, jobs: int | None = None, *,
          window: tuple[float | None, float | None] | None = None, settle_time: float | None = None) -> dict:
    """The whole `flexgear bench`: check, run, load, compare, write comparison.json
    and report.md into ``out``; returns the comparison.

    Every statistic is taken over the steady window (module docstring): by
    default the second half of the run; ``settle_time`` [s] (e.g. the case's
    ``[solver] settle_time_s``; None = the default) starts it there, ``window =
    (t0, t1)`` [s] gives it. A settle time at or after the end of the run falls
    back to the default (noted in the report).

    Raises
    ------
    ValueError
        before any run: a malformed ``window`` / ``settle_time``, or a window
        that starts at or after the end time
    OutputError, CaseError
        before any run: ``out`` cannot be written, or a model cannot run the case
    SimulationInterrupted
        if a model run was interrupted
    SimulationError
        if no model produced a sample
    """
    from flexgear.simulation.pipeline import check_models, prepare_output
    out = Path(out)
    case = load_case(case_file)
    checked, _ = _check_window(window, settle_time)
    end = case.solver.end_time if end_time is None else float(end_time)
    if checked is not None and checked[0] is not None and checked[0] >= end:
        raise ValueError(f"window t0 = {checked[0]} s is not before the end of the run ({end} s)")
    check_models(case, models)
    prepare_output(out, models)
    runs = run_models(case_file, models, out, end_time, jobs)
    loaded = {m: load_result(f) for m, f in runs.folders.items()}
    results = {m: r for m, r in loaded.items() if r.samples > 0}
    excluded = {m: r.info.get("status") for m, r in loaded.items() if r.samples == 0}
    if not results:
        raise SimulationError(f"bench: no model produced a sample ({excluded})")
    comparison = compare(case, results, reference if reference in results else next(iter(results)),
                         bench_wall_s=runs.wall_s, window=window, settle_time=settle_time,
                         timings=runs.timings, jobs=runs.jobs)
    if excluded:
        comparison["excluded"] = excluded
    write_json(comparison, out / "comparison.json")
    write_report(case, results, comparison, out)
    return comparison
