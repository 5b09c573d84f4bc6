"""Modal model timings.

    .venv/bin/python benchmarks/modal_benchmarks.py [--end-time 0.1]

1. Mesh + assemble + reduce one ~30k-DOF shaft (d 40 × L 400 mm, rings at 0, 50,
   200, 350 mm, 20 fixed-interface modes), each stage timed, no cache.
2. Three-speed gearbox and six-speed transaxle: µs/step of the equivalent and the
   modal (superelement) model, with the case's fixed-interface cutoff and with all
   20 modes and every ring, over --end-time, after the build (bases cached as in
   normal use).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def stage_timings() -> None:
    from flexgear.fe.assembly import tet10_matrices
    from flexgear.fe.craig_bampton import reduce_with_rings
    from flexgear.fe.shaft_mesh import mesh_shaft
    from flexgear.model.case import load_case

    case = load_case(ROOT / "cases" / "uniform_shaft.toml")
    shaft = case.gearbox.shafts[0]
    stations = {"s0": 0.0, "s1": 0.05, "s2": 0.2, "s3": 0.35}
    for h in (0.0077,):  # ≈ 30k DOF
        t0 = time.perf_counter()
        mesh = mesh_shaft(shaft, stations, mesh_size=h, cache_dir=None)
        t1 = time.perf_counter()
        K, M = tet10_matrices(mesh, shaft.material.youngs_modulus, shaft.material.poisson_ratio,
                              shaft.material.density)
        t2 = time.perf_counter()
        basis = reduce_with_rings(K, M, mesh, 20)
        t3 = time.perf_counter()
        print(f"mesh size {1e3 * h:.1f} mm: {3 * mesh.nodes.shape[0]} DOF; mesh {t1 - t0:.2f} s, "
              f"assemble {t2 - t1:.2f} s, reduce {t3 - t2:.2f} s, total {t3 - t0:.2f} s; "
              f"reduced {basis.n_dofs} DOF", flush=True)


def gearbox_timings(end_time: float) -> None:
    from flexgear.builders.modal import ModalBuilder
    from flexgear.builders.registry import get_builder
    from flexgear.model.case import load_case
    from flexgear.simulation.runner import run

    for case_name in ("three_speed_gearbox", "six_speed_transaxle"):
        case = load_case(ROOT / "cases" / f"{case_name}.toml")
        walls = {}
        variants = (("equivalent", get_builder("equivalent")),
                    (f"modal, cutoff {case.solver.fixed_interface_cutoff:g} Hz", ModalBuilder()),
                    ("modal, all 20 modes", ModalBuilder(cutoff_hz=None)))
        for label, builder in variants:
            t0 = time.perf_counter()
            built = builder.build(case)
            t_build = time.perf_counter() - t0
            r = run(built, case.solver, end_time=end_time, progress=False)
            walls[label] = r.info["wall_time_s"]
            print(f"{case_name} {label:<26} build {t_build:5.1f} s  {r.info['us_per_step']:7.1f} µs/step  "
                  f"{r.info['wall_time_s'] / r.info['simulated_time_s']:6.2f} s/s  ({r.info['dof']} DOF)", flush=True)
        eq = walls.pop("equivalent")
        for label, w in walls.items():
            print(f"{case_name} {label} / equivalent wall time: {w / eq:.2f}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--end-time", type=float, default=0.1)
    args = p.parse_args(argv)
    stage_timings()
    gearbox_timings(args.end_time)
    return 0


if __name__ == "__main__":
    sys.exit(main())
