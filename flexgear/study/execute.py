"""Run a study's points on dask.distributed and keep every finished point.

    table = sweep(study, out="results/my_study", workers=2)            # a LocalCluster
    table = sweep(study, out=..., scheduler="tcp://10.0.0.5:8786")      # an existing cluster

The points (:meth:`flexgear.study.spec.Study.points`, all validated first) go to
the workers as data (:func:`flexgear.study.point.run_point`). By default a
``LocalCluster`` of ``workers`` single-threaded worker processes runs them
(``workers`` defaults to the cores this process may use); ``scheduler`` connects
to a running cluster instead (docs/study-format.md: ``dask scheduler`` /
``dask worker``, dask-jobqueue; flexgear must be installed on the workers).

As each point completes, in any order, its summary is written atomically to
``out/points/<key>/summary.json`` (``--keep-results``: its ``result.h5`` beside
it) and the progress bar moves. ``resume`` skips every point whose summary already
says completed or diverged (the key hashes the resolved case, the model, the times
and the flexgear version, so a changed point is a new point). A failed point is
recorded and the study goes on. On Ctrl-C the pending points are cancelled, the
table of what finished is written and :class:`SweepInterrupted` is raised.
At the end the table (``study.parquet``, ``study.csv``; with a housing surface also
``housing.csv``, one row per point), figures and report are written
(:mod:`flexgear.study.table`, :mod:`flexgear.study.housing`, :mod:`flexgear.study.report`).
"""
from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

from flexgear.atomic import staged
from flexgear.errors import FlexgearError
from flexgear.study.point import run_point
from flexgear.study.spec import Point, Study

__all__ = ["sweep", "SweepInterrupted", "DONE_STATUSES", "point_folder"]

log = logging.getLogger("flexgear")

#: Statuses ``resume`` does not run again: a diverged point diverges again.
DONE_STATUSES = ("completed", "diverged")


class SweepInterrupted(FlexgearError):
    """Ctrl-C (or SIGTERM) stopped a sweep; ``table`` holds the points finished,
    ``signum`` the signal (2 for Ctrl-C)."""

    def __init__(self, message: str, table=None, signum: int = 2):
        super().__init__(message)
        self.table = table
        self.signum = signum


def point_folder(out: Path, point: Point) -> Path:
    return Path(out) / "points" / point.key


def _done(out: Path, point: Point) -> dict | None:
    """The stored summary of ``point`` if it is done (see :data:`DONE_STATUSES`)."""
    path = point_folder(out, point) / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    status = str(summary.get("status", ""))
    return summary if any(status.startswith(s) for s in DONE_STATUSES) else None


def _payload(study: Study, point: Point, keep_result: bool) -> dict:
    return {"case_data": point.case_data, "source": f"{study.source} [point {point.index}]",
            "model": point.model, "end_time": study.end_time, "settle_time": study.settle_time,
            "keep_result": keep_result, "fatigue": study.fatigue, "spectra": study.report.get("spectra") or []}


def _store(out: Path, study: Study, point: Point, outcome: dict) -> dict:
    """Write the point's summary.json (and result.h5) atomically; return the summary."""
    from flexgear import __version__
    folder = point_folder(out, point)
    folder.mkdir(parents=True, exist_ok=True)
    result = outcome.pop("result", None)
    if result is not None:
        from flexgear.results.result import save_result
        save_result(result, folder)
    summary = {"point": point.index, "key": point.key, "model": point.model, "labels": point.labels,
               "study": study.name, "flexgear": __version__, "settle_time_s": study.settle_time,
               "end_time_s": study.end_time, **outcome}
    with staged(folder / "summary.json") as (tmp,):
        tmp.write_text(json.dumps(summary, indent=2, default=float))
    return summary


def _cluster(workers: int | None, scheduler: str | None):
    """(client, cluster or None)."""
    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    from flexgear.bench.compare import available_cores
    n = workers or max(1, available_cores())
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


def sweep(study: Study, out: str | os.PathLike, workers: int | None = None, scheduler: str | None = None,
          resume: bool = False, keep_results: bool = False, progress: bool = True,
          point_function=run_point, report: bool = True, points=None):
    """Run ``study`` (see module docstring) and return its table (a pandas
    DataFrame, :func:`flexgear.study.table.study_table`).

    Parameters
    ----------
    study : a loaded :class:`~flexgear.study.spec.Study`
    out : output folder (created)
    workers : LocalCluster worker processes (default: the usable cores)
    scheduler : address of an existing Dask scheduler (``tcp://host:8786``)
    resume : skip points already done in ``out``
    keep_results : keep each point's result.h5
    progress : progress bar with ETA on stderr
    point_function : what runs one point on a worker (default
        :func:`~flexgear.study.point.run_point`; same payload and summary)
    report : write figures and report.md at the end
    points : ``study.points()`` if already resolved
    """
    from flexgear.study.table import study_table, write_table
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    points = study.points() if points is None else points
    summaries: dict[int, dict] = {}
    todo = []
    for p in points:
        done = _done(out, p) if resume else None
        if done is not None:
            summaries[p.index] = done
        else:
            todo.append(p)
    log.info("study %s: %d points, %d to run", study.name, len(points), len(todo))
    t0 = time.perf_counter()
    interrupted = None
    if todo:
        interrupted = _run(study, out, todo, summaries, workers, scheduler, keep_results, progress,
                           point_function)
    wall = time.perf_counter() - t0
    table = study_table(study, points, summaries)
    write_table(table, out)
    from flexgear.study.housing import write_housing_table
    write_housing_table(table, out)
    meta = _meta(study, points, summaries, wall, len(todo))
    with staged(out / "study.json") as (tmp,):
        tmp.write_text(json.dumps(meta, indent=2, default=str))
    if interrupted is not None:
        raise SweepInterrupted(f"study {study.name}: interrupted; {len(summaries)} of {len(points)} points "
                               f"done, kept in {out}", table=table,
                               signum=getattr(interrupted, "signum", 2))
    if report:
        from flexgear.study.figures import impulse_figures, rattle_index_heatmaps
        from flexgear.study.report import write_report
        roles = study.report
        figures = []
        if roles.get("x"):
            figures = impulse_figures(table, roles, out, metric=roles.get("metric", "mean_impulse_Ns")) \
                + rattle_index_heatmaps(table, roles, out)
        if study.fatigue is not None:
            from flexgear.study.fatigue_report import life_figure
            life = life_figure(table, out, study=study.name)
            figures += [life] if life is not None else []
        if roles.get("spectra"):
            from flexgear.study.figures import spectra_figure
            spectra = spectra_figure(summaries, points, roles["spectra"], out, study=study.name)
            figures += [spectra] if spectra is not None else []
        from flexgear.study.housing_report import housing_figures
        figures += housing_figures(table, roles, study.axis_names(), out, study=study.name)
        write_report(table, meta, out, figures)
    return table


def _run(study, out, todo, summaries, workers, scheduler, keep_results, progress, point_function):
    """Submit ``todo``; store each point as it completes. Returns the
    KeyboardInterrupt if one stopped it, else None."""
    from distributed import as_completed
    client, cluster = _cluster(workers, scheduler)
    bar = _PointProgress(len(todo), f"study {study.name}", progress)
    failed = 0
    try:
        futures = {}
        for p in todo:
            fut = client.submit(point_function, _payload(study, p, keep_results), key=f"point-{p.key}-{p.index}",
                                pure=False)
            futures[fut] = p
        try:
            for fut in as_completed(futures):
                p = futures[fut]
                try:
                    outcome = fut.result()
                except Exception as exc:  # the worker died, or point_function raised
                    outcome = {"status": f"error: {type(exc).__name__}: {exc}", "error": repr(exc),
                               "wall_s": float("nan"), "solve_s": float("nan"), "rows": []}
                summaries[p.index] = _store(out, study, p, outcome)
                if summaries[p.index]["status"] != "completed":
                    failed += 1
                    log.warning("point %d (%s): %s", p.index, p.labels, summaries[p.index]["status"])
                bar.update(failed)
        except BaseException as exc:  # Ctrl-C, or SIGTERM as the command line raises it (it has .signum)
            if not (isinstance(exc, KeyboardInterrupt) or hasattr(exc, "signum")):
                raise
            for fut in futures:
                fut.cancel()
            return exc
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return None


class _PointProgress:
    """Points done, ETA and failures: a tqdm bar on a terminal; elsewhere (a log, CI)
    at most four lines, at 25, 50, 75 and 100 % of the points, to the ``flexgear``
    logger at INFO, or to stderr when logging is not configured (as
    :class:`flexgear.simulation.progress.Progress` does for one run)."""

    def __init__(self, total: int, label: str, enabled: bool):
        import sys
        from flexgear.simulation.progress import LOG_FRACTIONS
        self.total, self.label, self.enabled = total, label, enabled
        self.fractions = list(LOG_FRACTIONS)
        self.done = 0
        self.start = time.perf_counter()
        self.bar = None
        try:
            tty = bool(sys.stderr.isatty())
        except (AttributeError, OSError, ValueError):
            tty = False
        if enabled and tty:
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc=label, unit="point", dynamic_ncols=True)

    def update(self, failed: int) -> None:
        self.done += 1
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix(failed=failed, refresh=False)
            self.bar.update(1)
            return
        frac = self.done / self.total
        if not self.fractions or frac + 1e-9 < self.fractions[0]:
            return
        while self.fractions and frac + 1e-9 >= self.fractions[0]:
            self.fractions.pop(0)
        import sys
        wall = time.perf_counter() - self.start
        eta = wall / self.done * (self.total - self.done)
        line = (f"{self.label}: {self.done}/{self.total} points ({100 * frac:.0f} %), {failed} failed, "
                f"wall {wall:.1f} s, eta {eta:.1f} s")
        log.info("%s", line)
        if not log.hasHandlers():
            sys.stderr.write(line + "\n")
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _meta(study: Study, points, summaries, wall: float, ran: int) -> dict:
    walls = [s.get("wall_s") for s in summaries.values() if isinstance(s.get("wall_s"), (int, float))]
    return {"name": study.name, "description": study.description, "study_file": str(study.source),
            "base_case": str(study.base_case), "models": list(study.models), "end_time_s": study.end_time,
            "settle_time_s": study.settle_time, "axes": study.axis_names(),
            "axis_values": {a.name: list(a.labels) for a in study.axes}, "report": study.report,
            "fatigue": study.fatigue,
            "points": len(points), "done": len(summaries), "ran": ran,
            "failed": sum(1 for s in summaries.values() if s.get("status") != "completed"),
            "wall_s": wall, "sum_point_wall_s": float(sum(walls))}
