"""Housing timings: mesh, assemble and reduce a ~200k-DOF box housing, each stage timed.

    .venv/bin/python benchmarks/housing_reduction.py [--dofs 200000] [--band 1000] [--blas-threads 1]

The housing: 0.40 × 0.30 × 0.25 m steel box, 8 mm walls, four bearing bosses
(two shafts, bores 62 and 72 mm, one protruding 10 mm) and four feet; element
size chosen from :func:`~flexgear.housing.mesh.estimate_housing_mesh` for about
``--dofs`` DOF. Stages, no cache: mesh (gmsh Tet10 with node sets), assemble
(:func:`~flexgear.fe.assembly.tet10_matrices`), reduce
(:func:`~flexgear.housing.reduction.reduce_housing`: eight RBE3 masters,
fixed-interface modes below :func:`~flexgear.housing.reduction.cutoff_for_band`
of ``--band``) and, apart, the free-free check (12 frequencies of the full and
the reduced model: a second factorisation). Printed beside them: the DOF, the
modes kept, the peak memory, the machine's load average and Exudyn's 1-DOF
floor (benchmarks/floor.py), measured in the same run.

BLAS threads: the sparse LU (SuperLU) and ARPACK call BLAS on small blocks; on
a shared machine a multi-threaded BLAS competing for the cores makes them
slower, so this sets ``OPENBLAS_NUM_THREADS`` (default 1) before numpy loads.

Measured on the 2-core development machine (load average 2.4 → 2.8, others'
jobs running): element size 11.64 mm, 196,527 DOF (estimated 200,000), 32,863
Tet10; mesh 1.7 s, assemble 3.6 s, reduce 130.0 s (49 fixed-interface modes
below 4 kHz kept of 80 computed; reduced model 97 DOF), total 135.3 s — over the
60 s target; peak memory 3.97 GiB; free-free check 78.9 s (reduced +0.02 …
+0.19 % above the full model up to 875 Hz); Exudyn's 1-DOF floor 0.529 µs/step.
Where the reduction's time goes (cProfile, same housing): SuperLU's
factorisation of the constrained interior (the RBE3 averages as Lagrange
multipliers, threshold pivoting) 57 s, 215 SuperLU solves inside ARPACK's
shift-invert Lanczos 51 s (84 eigenpairs asked for 80 modes), ARPACK itself 8 s,
the shafts' mode-share fits 4.5 s.
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def benchmark_housing():
    from flexgear.housing.geometry import Boss, BoxHousing, Foot
    from flexgear.model.gearbox import Material

    steel = Material("steel", 210e9, 0.3, 7850.0)
    bosses = (Boss("input_a", "z-", (0.10, 0.15), 0.062, 0.10, 0.03),
              Boss("input_b", "z+", (0.10, 0.15), 0.062, 0.10, 0.03, 0.01),
              Boss("output_a", "z-", (0.28, 0.15), 0.072, 0.11, 0.03),
              Boss("output_b", "z+", (0.28, 0.15), 0.072, 0.11, 0.03))
    feet = tuple(Foot(f"foot_{i}", "y-", xz, (0.05, 0.04), 0.015, stiffness=(5e8,) * 3 + (1e6,) * 3)
                 for i, xz in enumerate([(0.04, -0.09), (0.34, -0.09), (0.04, 0.09), (0.34, 0.09)]))
    return BoxHousing((0.4, 0.3, 0.25), 0.008, steel, bosses, feet, centre=(0.19, 0.15, 0.0), name="benchmark")


def size_for(housing, dofs: float) -> float:
    """The element size whose estimated mesh has ``dofs`` DOF (bisection on the estimate)."""
    from flexgear.housing.mesh import estimate_housing_mesh

    lo, hi = 0.2 * housing.wall_thickness, 10.0 * housing.wall_thickness
    for _ in range(60):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if estimate_housing_mesh(housing, mid).n_dofs > dofs else (lo, mid)
    return hi


def peak_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # kB -> GiB (Linux)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dofs", type=float, default=200_000, help="target DOF of the mesh")
    parser.add_argument("--band", type=float, default=1000.0, help="band of interest [Hz]; cutoff = 4 × band")
    parser.add_argument("--max-modes", type=int, default=80, help="fixed-interface modes computed at most")
    parser.add_argument("--blas-threads", default="1", help="OPENBLAS_NUM_THREADS (set before numpy loads)")
    args = parser.parse_args()
    os.environ["OPENBLAS_NUM_THREADS"] = str(args.blas_threads)
    sys.path.insert(0, str(HERE))

    from floor import floor_us_per_step

    from flexgear.housing import reduction
    from flexgear.housing.mesh import estimate_housing_mesh, mesh_housing

    housing = benchmark_housing()
    h = size_for(housing, args.dofs)
    est = estimate_housing_mesh(housing, h)
    cutoff = reduction.cutoff_for_band(args.band)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} on {os.cpu_count()} cores; "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}", flush=True)
    t0 = time.perf_counter()
    mesh = mesh_housing(housing, h)
    t1 = time.perf_counter()
    K, M = reduction.housing_matrices(mesh, housing.material)
    t2 = time.perf_counter()
    basis = reduction.reduce_housing(mesh, housing.material, cutoff_hz=cutoff, max_modes=args.max_modes,
                                     matrices=(K, M))
    t3 = time.perf_counter()
    peak = peak_gib()
    checked = reduction.free_free_check(basis, K, M, 12)
    t4 = time.perf_counter()
    print(f"element size {1e3 * h:.2f} mm: {mesh.n_dofs:,} DOF (estimated {est.n_dofs:,.0f}), "
          f"{mesh.elements.shape[0]:,} Tet10; {basis.n_rings} masters, {basis.n_modes} fixed-interface modes "
          f"below {cutoff:.0f} Hz ({basis.fixed_interface_hz[0]:.0f} … {basis.fixed_interface_hz[-1]:.0f} Hz), "
          f"reduced {basis.n_dofs} DOF")
    print(f"mesh {t1 - t0:.1f} s, assemble {t2 - t1:.1f} s, reduce {t3 - t2:.1f} s: total {t3 - t0:.1f} s "
          f"(target 60 s); peak memory {peak:.2f} GiB")
    err = checked.reduced_hz[6:] / checked.full_hz[6:] - 1
    print(f"free-free check {t4 - t3:.1f} s: full {', '.join(f'{f:.0f}' for f in checked.full_hz[6:])} Hz; "
          f"reduced +{100 * err.min():.2f} … +{100 * err.max():.2f} %")
    load = os.getloadavg()
    print(f"Exudyn 1-DOF floor: {floor_us_per_step():.3f} µs/step; load average after {load[0]:.2f}")


if __name__ == "__main__":
    main()
