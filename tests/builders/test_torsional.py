"""The torsional model (builders/torsional.py) against closed-form references and
the equivalent model.

References derived here, independently of flexgear's assembly: (1) two gears on a
mesh spring, ω² = k_t (r_b,1² / J_1 + r_b,2² / J_2) (k_t the mesh stiffness along
the transverse base tangent = k_n cos² β_b of the element's normal stiffness);
(2) a motor – shaft – pair – shaft – load chain with massless shafts, the 4 × 4
eigenproblem of its kinetic and potential energies; (3) a loaded pair at constant
speed: F_n = T / (r_b,wheel cos β_b) (torque balance of the output shaft).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

pytest.importorskip("exudyn")

from flexgear.analysis.modes import system_modes  # noqa: E402
from flexgear.analysis.rattle_metrics import rattle_stats  # noqa: E402
from flexgear.builders.registry import get_builder  # noqa: E402
from flexgear.model.case import load_case  # noqa: E402
from flexgear.model.gearbox import Material  # noqa: E402
from flexgear.simulation.runner import run  # noqa: E402

from pair_case import pair_case  # noqa: E402

LIGHT = Material("light", 210e9, 0.3, 1e-3)  # steel's stiffness, (almost) no mass: massless shafts


def _free_pair(helix=0.0):
    """The pair with no engine and no load, one station per shaft (its gear)."""
    case = pair_case(helix=helix, load=0.0)
    case = replace(case, manoeuvre=replace(case.manoeuvre, engine=None, load=None),
                   solver=replace(case.solver, max_segment_length=0.0))
    return case


def _shaft_polar_inertia(shaft) -> float:
    return sum(shaft.material.density * math.pi / 32 * (s.outer_diameter ** 4 - s.inner_diameter ** 4) * s.length
               for s in shaft.sections)


@pytest.mark.parametrize("helix_deg", [0.0, 20.0])
def test_two_gears_on_a_mesh_spring(helix_deg):
    """Within 1e-9 (the same linear algebra, independent inertias and geometry)."""
    case = _free_pair(math.radians(helix_deg))
    builder = get_builder("torsional")
    built = builder.build(case)
    assert built.info["stations"] == {"input": [0.05], "output": [0.05]} and built.info["dof"] == 2
    gb = case.gearbox
    gp, gw = gb.gear("pinion"), gb.gear("wheel")
    j1 = gp.polar_inertia + _shaft_polar_inertia(gb.shaft("input"))
    j2 = gw.polar_inertia + _shaft_polar_inertia(gb.shaft("output"))
    k_n = built.handles.meshes[0].law.stiffness
    k_t = k_n * math.cos(gp.geometry.base_helix_angle) ** 2
    hz = math.sqrt(k_t * (gp.geometry.base_radius ** 2 / j1 + gw.geometry.base_radius ** 2 / j2)) / (2 * math.pi)
    (mode,) = system_modes(case, builder, n=5)
    assert mode.kind == "torsion" and mode.hz == pytest.approx(hz, rel=1e-9)


def test_motor_shaft_pair_shaft_load_chain():
    """Motor 0.05 kg·m² at the input's end, load 0.2 kg·m² at the output's end,
    massless 30 mm shafts (50 mm from motor to pinion, wheel to load): the three
    elastic modes within 1e-6."""
    case = pair_case(engine_mode="torque", load=0.0)
    man = case.manoeuvre
    case = replace(case, gearbox=replace(case.gearbox, shafts=tuple(replace(s, material=LIGHT)
                                                                      for s in case.gearbox.shafts)),
                   manoeuvre=replace(man, engine=replace(man.engine, inertia=0.05),
                                     load=replace(pair_case().manoeuvre.load, torque=0.0, inertia=0.2)),
                   solver=replace(case.solver, max_segment_length=0.0))
    builder = get_builder("torsional")
    got = [m.hz for m in system_modes(case, builder, n=10)]
    gb = case.gearbox
    gp, gw = gb.gear("pinion"), gb.gear("wheel")
    g_mod = 210e9 / (2 * 1.3)
    k_shaft = g_mod * math.pi * 0.03 ** 4 / 32 / 0.05
    k_t = builder.build(case).handles.meshes[0].law.stiffness  # spur: k_t = k_n
    rp, rw = gp.geometry.base_radius, gw.geometry.base_radius
    # coordinates (θ_motor, θ_pinion, θ_wheel, θ_load); mesh deflection r_p θ_p + r_w θ_w
    M = np.diag([0.05, gp.polar_inertia, gw.polar_inertia, 0.2])
    K = np.zeros((4, 4))
    K[np.ix_([0, 1], [0, 1])] += k_shaft * np.array([[1, -1], [-1, 1]])
    K[np.ix_([2, 3], [2, 3])] += k_shaft * np.array([[1, -1], [-1, 1]])
    g = np.array([0.0, rp, rw, 0.0])
    K += k_t * np.outer(g, g)
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    ref = np.sqrt(lam[1:]) / (2 * math.pi)
    # the near-massless shaft material adds stations of ~1e-13 kg·m² only at the gears / ends
    assert got == pytest.approx(list(ref), rel=1e-6)


def _chain_case():
    """The motor – shaft – pair – shaft – load chain of the test above."""
    case = pair_case(engine_mode="torque", load=0.0)
    man = case.manoeuvre
    return replace(case, gearbox=replace(case.gearbox, shafts=tuple(replace(s, material=LIGHT)
                                                                      for s in case.gearbox.shafts)),
                   manoeuvre=replace(man, engine=replace(man.engine, inertia=0.05),
                                     load=replace(pair_case().manoeuvre.load, torque=0.0, inertia=0.2)),
                   solver=replace(case.solver, max_segment_length=0.0))


def test_stiff_segments_condense_to_rigid_stations():
    """rigid_above_hz: each shaft segment of the chain (a light gear on 50 mm of 30 mm
    shaft against the motor or the load: f = √(k (1/J_a + 1/J_b)) / 2π of several kHz)
    becomes rigid below its frequency, and the system is then two inertias on the mesh
    spring, ω² = k_t (r_p² / J_1 + r_w² / J_2) with J_1 = J_motor + J_pinion and
    J_2 = J_wheel + J_load (within 1e-6). Above both frequencies nothing is merged."""
    from flexgear.builders.torsional import TorsionalBuilder
    case = _chain_case()
    gb = case.gearbox
    gp, gw = gb.gear("pinion"), gb.gear("wheel")
    k_shaft = 210e9 / (2 * 1.3) * math.pi * 0.03 ** 4 / 32 / 0.05
    f_seg = [math.sqrt(k_shaft * (1 / 0.05 + 1 / gp.polar_inertia)) / (2 * math.pi),
             math.sqrt(k_shaft * (1 / 0.2 + 1 / gw.polar_inertia)) / (2 * math.pi)]
    full = TorsionalBuilder(rigid_above_hz=1.01 * max(f_seg))
    kept = full.build(case)
    assert kept.info["dof"] == 4
    assert [m.hz for m in system_modes(case, full, n=10)] == \
        pytest.approx([m.hz for m in system_modes(case, get_builder("torsional"), n=10)], rel=1e-12)
    rigid = TorsionalBuilder(rigid_above_hz=0.5 * min(f_seg))
    built = rigid.build(case)
    assert built.info["dof"] == 2
    # each merged pair keeps the heavier station (both carry parts): the motor's and the load's ends
    assert built.info["stations"] == {"input": [gb.shaft("input").start], "output": [gb.shaft("output").end]}
    j1, j2 = 0.05 + gp.polar_inertia, 0.2 + gw.polar_inertia
    k_t = built.handles.meshes[0].law.stiffness  # spur
    rp, rw = gp.geometry.base_radius, gw.geometry.base_radius
    hz = math.sqrt(k_t * (rp ** 2 / j1 + rw ** 2 / j2)) / (2 * math.pi)
    (mode,) = [m.hz for m in system_modes(case, rigid, n=10)]
    assert mode == pytest.approx(hz, rel=1e-6)
    # between the two segment frequencies only the stiffer one is merged
    between = TorsionalBuilder(rigid_above_hz=0.5 * (f_seg[0] + f_seg[1]))
    assert between.build(case).info["dof"] == 3


def test_loaded_pair_normal_force_and_its_torque_balance():
    """Helical pair (β = 20°), input speed held, 50 N·m on the output's end, DOPRI5:
    F_n = T / (r_b,w cos β_b) within 2e-5 over 90–100 ms. Measured 2.5e-6 (the
    start-up transient, a step load at t = 0, has rung down to an r.m.s. of 1e-3
    of F_n there; 6 % at 35–40 ms)."""
    case = pair_case(helix=math.radians(20.0), load=50.0, end_time=0.1)
    # every station kept (rigid_above_hz=None): the 2e-5 below is a steady-state balance, and
    # the condensed model's start-up transient has not rung down that far by 90 ms (1.3e-4)
    built = get_builder("torsional", integrator="dopri5", rigid_above_hz=None).build(case)
    assert built.info["integrator"] == "dopri5"
    r = run(built, case.solver, progress=False).window(0.09, 0.1)
    wheel = case.gearbox.gear("wheel").geometry
    expected = 50.0 / (wheel.base_radius * math.cos(wheel.base_helix_angle))
    assert np.mean(r.channel("mesh/pair/normal")) == pytest.approx(expected, rel=2e-5)
    # the quasi-static bearing reactions balance the mesh force on the output shaft
    f = sum(np.column_stack([r.channel(f"bearing/output_{i}/{a}") for a in "xyz"]) for i in (0, 1)).mean(axis=0)
    tan, rad, ax = (np.mean(r.channel(f"mesh/pair/{k}")) for k in ("tangential", "radial", "axial"))
    assert np.linalg.norm(f) == pytest.approx(math.sqrt(tan ** 2 + rad ** 2 + ax ** 2), rel=1e-9)
    assert abs(ax) > 0.2 * abs(tan)  # a helical pair's axial force reaches the bearings
    # each bearing: the equivalent model's (flexible shafts, elastic bearings; statically
    # determinate, so the same split). Measured: within 3e-5 of the force.
    eq = run(get_builder("equivalent").build(case), case.solver, progress=False).window(0.09, 0.1)
    for b in case.gearbox.bearings:
        mine = np.array([np.mean(r.channel(f"bearing/{b.name}/{a}")) for a in "xyz"])
        ref = np.array([np.mean(eq.channel(f"bearing/{b.name}/{a}")) for a in "xyz"])
        assert np.linalg.norm(mine - ref) < 2e-4 * np.linalg.norm(ref), b.name


def test_single_pair_rattle_against_the_equivalent_model():
    """cases/single_pair_rattle.toml, 0.1–1 s. Measured (benchmarks/README.md,
    "Torsional model"): mean impulse 0.04689 against the equivalent model's 0.0449
    N·s (+4.5 %, checked within 10 %); impacts per second 200.0 against 173.2 and
    rattle index 0.530 against 0.440 — the torsional model settles on a periodic
    orbit of 4 impacts per 50 Hz excitation period (200 /s, checked exactly), the
    3-D model's lateral and tilt freedoms keep it on a chaotic one with fewer
    (the 3-D model's own statistics move by 4 % between 0.1–0.5 s and 0.1–2 s)."""
    case = load_case("cases/single_pair_rattle.toml")
    J = case.gearbox.gear("wheel").polar_inertia
    stats = {}
    for model in ("torsional", "equivalent"):
        r = run(get_builder(model).build(case), case.solver, end_time=1.0, progress=False).window(0.1, 1.0)
        stats[model] = rattle_stats(r.time, r.channel("mesh/pair/normal"), r.channel("gear/wheel/speed"), J)
    assert stats["torsional"].mean_impulse == pytest.approx(stats["equivalent"].mean_impulse, rel=0.10)
    assert stats["torsional"].impacts_per_s == pytest.approx(200.0, abs=1.2)  # one impact more or less in 0.9 s
