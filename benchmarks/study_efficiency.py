"""Parallel efficiency and per-point overhead of `flexgear sweep` (benchmarks/README.md).

    python benchmarks/study_efficiency.py [--points 18] [--out benchmarks/results/six_speed_rattle_study]

Runs the first N points of cases/six_speed_rattle_study.toml (1st gear, max backlash,
all speeds and excitations for N = 18) on a LocalCluster with 1 worker and with 2
workers, from scratch each time, in the order 1, 2, 2, 1 (the host's speed drifts: each
figure is the mean of its two runs), and Exudyn's 1-DOF floor beside them. Reports:

- efficiency = wall(1 worker) / (2 × wall(2 workers)), and wall(2) / Σ serial point walls
  (the issue's criterion: ≤ 0.55);
- overhead per point beyond its solve: (workers × wall − Σ solve) / N, with and without the
  cluster's start-up (measured apart: LocalCluster + Client up, workers importing flexgear);
- on the worker: build + metrics = wall_s − solve_s per point.
Writes efficiency.json into --out.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def floor_us() -> float:
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "floor.py")], capture_output=True, text=True,
                         check=True).stdout
    return float(out.strip().split()[-2])


def startup_s(workers: int) -> float:
    """Cluster up and every worker has imported flexgear's point runner."""
    from distributed import Client, LocalCluster
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    client.run(lambda: __import__("flexgear.study.point") and None)
    dt = time.perf_counter() - t0
    client.close()
    cluster.close()
    return dt


def timed_sweep(study, points, workers: int) -> dict:
    from flexgear.study.execute import sweep
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        table = sweep(study, tmp, workers=workers, progress=False, report=False, points=points)
        wall = time.perf_counter() - t0
    per = table.drop_duplicates("point")
    return {"workers": workers, "points": len(per), "wall_s": wall, "sum_point_wall_s": float(per["wall_s"].sum()),
            "sum_solve_s": float(per["solve_s"].sum()),
            "worker_overhead_per_point_s": float((per["wall_s"] - per["solve_s"]).mean()),
            "failed": int((per["status"] != "completed").sum())}


def _mean(runs: list[dict]) -> dict:
    return {k: (sum(r[k] for r in runs) / len(runs) if isinstance(runs[0][k], float) else runs[0][k])
            for k in runs[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=18)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "six_speed_rattle_study"))
    args = ap.parse_args()
    from flexgear.study.spec import load_study
    study = load_study(ROOT / "cases" / "six_speed_rattle_study.toml")
    points = [p for p in study.points() if p.labels["engaged"] == "1st" and p.labels["backlash"] == "max"]
    points = points[:args.points]
    f0 = floor_us()
    up = {w: startup_s(w) for w in (1, 2)}
    runs = [timed_sweep(study, points, w) for w in (1, 2, 2, 1)]
    f1 = floor_us()
    one, two = (_mean([r for r in runs if r["workers"] == w]) for w in (1, 2))
    n = len(points)
    record = {
        "floor_us_per_step": [f0, f1], "points": n, "startup_s": up, "runs": runs,
        "one_worker": one, "two_workers": two,
        "efficiency": one["wall_s"] / (2.0 * two["wall_s"]),
        "wall2_over_serial_sum": two["wall_s"] / one["sum_point_wall_s"],
        "overhead_per_point_s": {
            str(w): (w * r["wall_s"] - r["sum_solve_s"]) / n for w, r in ((1, one), (2, two))},
        "overhead_per_point_without_startup_s": {
            str(w): (w * (r["wall_s"] - up[w]) - r["sum_solve_s"]) / n for w, r in ((1, one), (2, two))},
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "efficiency.json").write_text(json.dumps(record, indent=2))
    print(json.dumps(record, indent=2))


if __name__ == "__main__":
    main()
