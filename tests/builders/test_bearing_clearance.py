"""Bearings with radial clearance (builders/parts/bearing_clearance.py): the dead zone
against the analytic law, and every 3-D model runs a case with clearance.

The reference is the law itself and a static balance, not flexgear's assembly: a rigid
shaft on two symmetric bearings of radial clearance c and stiffness k under a radial
load F that rises slowly carries no bearing force while the journal is inside the
clearance circle, and k (|e| − c) (+ damping) once it touches; at rest under F, each
bearing carries F / 2 and the journal sits at |e| = c + F / (2 k).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from flexgear.builders.parts.bearing_clearance import clearance_force  # noqa: E402
from flexgear.builders.registry import get_builder  # noqa: E402
from flexgear.model.case import loads_case  # noqa: E402
from flexgear.simulation.runner import run  # noqa: E402

from shaft_case import steel_shaft  # noqa: E402

C, K, D, F = 0.05e-3, 1.0e8, 2.0e3, 2000.0  # m, N/m, N·s/m, N

CASE = f"""
[case]
name = "clearance_rotor"
{steel_shaft("s", 100.0, 30.0)}[[disc]]
name = "rotor"
shaft = "s"
z_mm = 50.0
outer_d_mm = 120.0
width_mm = 20.0
material = "steel"
[[bearing]]
name = "left"
shaft = "s"
z_mm = 10.0
radial_stiffness_N_per_m = {K}
axial_stiffness_N_per_m = 1.0e8
radial_damping_N_s_per_m = {D}
axial_damping_N_s_per_m = 1.0e3
radial_clearance_mm = {C * 1e3}
[[bearing]]
name = "right"
shaft = "s"
z_mm = 90.0
radial_stiffness_N_per_m = {K}
axial_stiffness_N_per_m = 0.0
radial_damping_N_s_per_m = {D}
radial_clearance_mm = {C * 1e3}
[engine]
shaft = "s"
mode = "speed"
mean_speed_rpm = 1.0  # nearly at rest: no gyroscopic coupling to speak of
[solver]
end_time_s = 0.2
step_size_s = 1.0e-5
output_period_s = 1.0e-4
"""


def test_law_is_a_radial_dead_zone():
    """Analytic values of the law: none inside, k (r − c) along e outside, damping
    only in contact, no tension."""
    fx, fy = clearance_force(np.array([0.03e-3, 0.06e-3, 0.0]), np.array([0.0, 0.08e-3, 0.051e-3]),
                             np.zeros(3), np.array([0.0, 0.0, -1.0]), C, K, D)
    r = math.hypot(0.06e-3, 0.08e-3)
    assert fx[0] == 0.0 and fy[0] == 0.0
    assert math.hypot(fx[1], fy[1]) == pytest.approx(K * (r - C), rel=1e-9)
    assert fy[1] / fx[1] == pytest.approx(0.08 / 0.06, rel=1e-9)  # along e
    # 1 µm in contact, leaving at 1 m/s: k δ + d ṙ = 100 − 2000 < 0 -> no tension
    assert fy[2] == 0.0 and fx[2] == 0.0


@pytest.mark.parametrize("model", ["rigid", "equivalent"])
def test_rising_radial_load_on_a_shaft_with_clearance(model):
    """F ramps 0 -> 2 kN over 0.1 s at the disc (y), then holds to 0.2 s: no bearing
    force while the journal crosses the clearance (the first 2 ms), and at the end each
    bearing carries F / 2 and the journal (the shaft's node at the bearing, read from
    the system, not from the law's auxiliary coordinates) sits at c + F / (2 k), within
    0.5 %."""
    import exudyn
    from exudyn.itemInterface import LoadForceVector, MarkerNodePosition
    case = loads_case(CASE)
    built = get_builder(model).build(case)
    mbs = built.system
    sn = built.handles.shafts["s"]
    z = np.asarray(sn.stations)
    disc = sn.nodes[int(np.argmin(np.abs(z - 0.05)))]
    journal = sn.nodes[int(np.argmin(np.abs(z - 0.01)))]  # rigid: the one node (symmetric: no tilt)
    marker = mbs.AddMarker(MarkerNodePosition(nodeNumber=disc))

    def load(mbs, t, vector):
        return [0.0, F * min(t / 0.1, 1.0), 0.0]
    mbs.AddLoad(LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=load))
    mbs.Assemble()  # the builder assembled the system without the test's load
    r = run(built, case.solver, progress=False)
    t = r.time
    end = t >= 0.19
    for name in ("left", "right"):
        assert np.mean(r.channel(f"bearing/{name}/y")[end]) == pytest.approx(F / 2, rel=5e-3), name
        assert np.max(np.abs(r.channel(f"bearing/{name}/y")[t < 0.002])) == 0.0
    e = mbs.GetNodeOutput(journal, exudyn.OutputVariableType.Displacement)
    assert math.hypot(e[0], e[1]) == pytest.approx(C + F / (2 * K), rel=5e-3)


@pytest.mark.parametrize("model", ["rigid", "equivalent", "modal", "torsional"])
def test_every_model_runs_the_single_pair_with_clearance(model):
    """cases/single_pair_rattle.toml with 0.3 mm clearance on every bearing (the rigid-flex
    study's value) validates and runs 20 ms in every model; the torsional model, which
    has no lateral motion, gives the same result as without clearance."""
    import tomllib
    from pathlib import Path
    from flexgear.model.case import case_from_data
    data = tomllib.loads((Path(__file__).resolve().parents[2] / "cases" / "single_pair_rattle.toml").read_text())
    for b in data["bearing"]:
        b["radial_clearance_mm"] = 0.3
    case = case_from_data(data, "clearance")
    builder = get_builder(model)
    builder.check(case)
    r = run(builder.build(case), case.solver, end_time=0.02, progress=False)
    assert r.info["status"] == "completed"
    f = np.hypot(r.channel("bearing/input_front/x"), r.channel("bearing/input_front/y"))
    assert np.all(np.isfinite(f))
    if model == "torsional":
        for b in data["bearing"]:
            b["radial_clearance_mm"] = 0.0
        ref = run(get_builder(model).build(case_from_data(data, "no clearance")), case.solver, end_time=0.02,
                  progress=False)
        assert np.array_equal(ref.channel("mesh/pair/normal"), r.channel("mesh/pair/normal"))
    else:
        # the journal crosses 0.3 mm of clearance first: no bearing force in the first samples
        assert f[1] == 0.0


def test_clearance_on_a_loaded_shaft_adds_low_frequency_content():
    """three_speed_gearbox (263 N·m), equivalent model, 0.1–0.3 s: the input shaft's
    bearings at 0 and 0.3 mm clearance (the rigid-flex study's comparison). The mean
    bearing loads (statics: the journal rests on its race) agree within 0.1 %
    (measured 0.03 %); with clearance the fluctuation grows (r.m.s. of the radial force
    about its mean: measured 3.1× and 2.1×) and the spectrum below 200 Hz fills in
    (median amplitude of the 5–200 Hz bins: measured 2.3× and 2.2×) — the
    continuous low-frequency spectrum the study shows. Asserted: ≥ 1.5× each."""
    import tomllib
    from pathlib import Path
    from flexgear.analysis.spectrum import amplitude_spectrum
    from flexgear.model.case import case_from_data
    base = tomllib.loads((Path(__file__).resolve().parents[2] / "cases" / "three_speed_gearbox.toml").read_text())
    inputs = [b["name"] for b in base["bearing"] if b["shaft"] == base["engine"]["shaft"]]
    stats = {}
    for c in (0.0, 0.3):
        for b in base["bearing"]:
            if b["name"] in inputs:
                b["radial_clearance_mm"] = c
        case = case_from_data(base, f"clearance {c}")
        r = run(get_builder("equivalent").build(case), case.solver, end_time=0.3, progress=False).window(0.1, 0.3)
        for name in inputs:
            f = np.hypot(r.channel(f"bearing/{name}/x"), r.channel(f"bearing/{name}/y"))
            sp = amplitude_spectrum(r.time, f, window="blackmanharris")
            band = (sp.freq > 5.0) & (sp.freq < 200.0)
            stats[c, name] = (np.mean(f), np.std(f), np.median(sp.amplitude[band]))
    for name in inputs:
        (m0, s0, a0), (m3, s3, a3) = stats[0.0, name], stats[0.3, name]
        assert m3 == pytest.approx(m0, rel=1e-3), name
        assert s3 >= 1.5 * s0 and a3 >= 1.5 * a0, (name, s3 / s0, a3 / a0)
