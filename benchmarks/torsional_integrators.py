"""The torsional model's integrators on cases/single_pair_rattle.toml: cost and
rattle statistics against a converged reference, beside Exudyn's 1-DOF floor.

    .venv/bin/python benchmarks/torsional_integrators.py [--end-time 1.0]

Reference: the torsional model, generalized-α at h = 1e-6 (ten times the shipped
step). Each variant runs the same window; rattle is chaotic, so the statistics
(impacts per second, mean impulse, rattle index) are compared, not samples.
F = the floor's wall time per simulated second at h = 1e-5 (benchmarks/floor.py).
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    from flexgear.analysis.rattle_metrics import rattle_stats
    from flexgear.builders.torsional import TorsionalBuilder
    from flexgear.model.case import load_case
    from flexgear.simulation import runner

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--end-time", type=float, default=1.0)
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from floor import floor_us_per_step
    floor = floor_us_per_step()
    f_wall = floor * 1e-6 / 1e-5  # s wall per simulated s
    print(f"floor {floor:.3f} µs/step, F = {f_wall:.4f} s/s", flush=True)
    case = load_case(ROOT / "cases" / "single_pair_rattle.toml")
    J = case.gearbox.gear("wheel").polar_inertia
    defaults = dict(runner.EXPLICIT_DEFAULTS)

    def go(label, integrator, h=None, tol=None, max_step=None, rigid_above_hz=None):
        solver = case.solver if h is None else replace(case.solver, step_size=h)
        runner.EXPLICIT_DEFAULTS.clear()
        runner.EXPLICIT_DEFAULTS.update(defaults)
        if tol is not None:
            runner.EXPLICIT_DEFAULTS.update({"timeIntegration.relativeTolerance": tol[0],
                                             "timeIntegration.absoluteTolerance": tol[1]})
        runner.EXPLICIT_MAX_STEP = max_step or 1e-4
        built = TorsionalBuilder(integrator=integrator, rigid_above_hz=rigid_above_hz).build(case)
        t0 = time.perf_counter()
        r = runner.run(built, solver, end_time=args.end_time, progress=False)
        wall = time.perf_counter() - t0
        w = r.window(0.1, args.end_time)
        st = rattle_stats(w.time, w.channel("mesh/pair/normal"), w.channel("gear/wheel/speed"), J)
        return label, wall / args.end_time, r.info["steps"], st

    rows = [go("generalized-α h = 1e-6 (reference)", "implicit", h=1e-6)]
    rows += [go("generalized-α h = 1e-5 (the default)", "implicit"),
             go("DOPRI5 rtol 0, atol 1e-9", "dopri5", tol=(0.0, 1e-9)),
             go("DOPRI5 rtol 0, atol 1e-8", "dopri5", tol=(0.0, 1e-8)),
             go("DOPRI5 rtol 0, atol 1e-7", "dopri5", tol=(0.0, 1e-7)),
             go("DOPRI5 rtol 1e-5, atol 1e-7, max step 0.1 ms (the earlier explicit default)", "dopri5"),
             go("ODE23 rtol 0, atol 1e-8", "ode23", tol=(0.0, 1e-8)),
             # the input shaft's 9.4 kHz segment condensed to rigid (builders/shafts/torsional.py)
             go("generalized-α h = 1e-5, segments > 5 kHz rigid", "implicit", rigid_above_hz=5000.0),
             go("generalized-α h = 1e-6, segments > 5 kHz rigid", "implicit", h=1e-6, rigid_above_hz=5000.0),
             go("DOPRI5 rtol 1e-5, atol 1e-7, max step 0.1 ms, segments > 5 kHz rigid", "dopri5",
                rigid_above_hz=5000.0),
             go("DOPRI5 rtol 1e-5, atol 1e-7, max step 1 ms, segments > 5 kHz rigid (the explicit default)",
                "dopri5", max_step=1e-3, rigid_above_hz=5000.0),
             go("DOPRI5 rtol 0, atol 1e-7, max step 1 ms, segments > 5 kHz rigid", "dopri5", tol=(0.0, 1e-7),
                max_step=1e-3, rigid_above_hz=5000.0)]
    ref = rows[0][3]
    print("| variant | s wall / s simulated | × F | steps | impacts/s | mean impulse [N·s] | rattle index [N·m] |"
          " worst statistic vs reference |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for label, per_s, steps, st in rows:
        errs = [abs(getattr(st, k) / getattr(ref, k) - 1) for k in ("impacts_per_s", "mean_impulse", "rattle_index")]
        print(f"| {label} | {per_s:.3f} | {per_s / f_wall:.1f} | {steps} | {st.impacts_per_s:.1f} | "
              f"{st.mean_impulse:.5f} | {st.rattle_index:.4f} | {100 * max(errs):.2f} % |", flush=True)
    print(f"floor again {floor_us_per_step():.3f} µs/step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
