"""Per-step cost of the finite-element housing on the six-speed case, beside Exudyn's
1-DOF floor.

    python benchmarks/housing_cost.py [--end-time 0.05] [--models rigid,equivalent]

cases/six_speed_transaxle.toml (bearings on rigid ground) against
cases/six_speed_transaxle_housing.toml (the same gearbox on the Craig-Bampton box
housing), generalized-α at the cases' step. The housing's reduction is built (or
read from meshes/cache) before the clock starts: its cost is the build time column,
not the per-step one.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=0.05)
    ap.add_argument("--models", default="rigid,equivalent")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from floor import floor_us_per_step
    from flexgear.builders.registry import get_builder
    from flexgear.model.case import load_case
    from flexgear.simulation.runner import run
    print(f"floor {floor_us_per_step():.3f} µs/step", flush=True)
    print("| model | housing | DOF (housing) | build [s] | µs / step | × on ground |")
    print("| --- | --- | --- | --- | --- | --- |")
    for model in args.models.split(","):
        ref = None
        for name in ("six_speed_transaxle", "six_speed_transaxle_housing"):
            case = load_case(ROOT / "cases" / f"{name}.toml")
            t0 = time.perf_counter()
            built = get_builder(model).build(case)
            t_build = time.perf_counter() - t0
            t0 = time.perf_counter()
            r = run(built, case.solver, end_time=args.end_time, progress=False)
            us = (time.perf_counter() - t0) / r.info["steps"] * 1e6
            ref = ref or us
            where = "FE box" if case.housing is not None else "ground"
            extra = built.info.get("housing", {}).get("coordinates", 0)
            print(f"| {model} | {where} | {built.info['dof']} (+{extra}) | {t_build:.1f} | {us:.1f} | "
                  f"{us / ref:.2f} |", flush=True)
    print(f"floor again {floor_us_per_step():.3f} µs/step")


if __name__ == "__main__":
    main()
