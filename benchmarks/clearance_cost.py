"""Per-step cost of bearing clearance (builders/parts/bearing_clearance.py), beside
Exudyn's 1-DOF floor.

    python benchmarks/clearance_cost.py [--end-time 0.1]

single_pair_rattle and three_speed_gearbox with every bearing at 0 and at 0.3 mm radial
clearance (the rigid-flex transmission study's values), rigid and equivalent models,
generalized-α at the cases' step.
"""
from __future__ import annotations

import argparse
import copy
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=0.1)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from floor import floor_us_per_step
    from flexgear.builders.registry import get_builder
    from flexgear.model.case import case_from_data
    from flexgear.simulation.runner import run
    print(f"floor {floor_us_per_step():.3f} µs/step", flush=True)
    print("| case | model | clearance [mm] | DOF | µs / step | × without |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name in ("single_pair_rattle", "three_speed_gearbox"):
        base = tomllib.loads((ROOT / "cases" / f"{name}.toml").read_text())
        for model in ("rigid", "equivalent"):
            ref = None
            for c in (0.0, 0.3):
                data = copy.deepcopy(base)
                for b in data["bearing"]:
                    b["radial_clearance_mm"] = c
                case = case_from_data(data, name)
                built = get_builder(model).build(case)
                t0 = time.perf_counter()
                r = run(built, case.solver, end_time=args.end_time, progress=False)
                us = (time.perf_counter() - t0) / r.info["steps"] * 1e6
                ref = ref or us
                print(f"| {name} | {model} | {c} | {built.info['dof']} | {us:.1f} | {us / ref:.2f} |", flush=True)
    print(f"floor again {floor_us_per_step():.3f} µs/step")


if __name__ == "__main__":
    main()
