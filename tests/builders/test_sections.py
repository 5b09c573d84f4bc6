"""Section channels of the equivalent model (builders/sections.py): internal forces at
a cut against statics, and the nominal stresses against the closed forms.

References: a shaft spinning freely between an engine torque T at its start and the
same load torque at its end carries T through every cut between them (torque
balance of either part; the mean over the run, the start-up twist oscillating about
it); a shaft on two bearings with a radial load F midway carries M(z) = F/2 (z − z_1)
between the first bearing and the load (a simply supported beam; at rest after a slow
ramp); τ = T (D/2) / J_p and σ = M (D/2) / I (Shigley) for the hollow section.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from flexgear.builders.registry import get_builder  # noqa: E402
from flexgear.builders.sections import section_stresses  # noqa: E402
from flexgear.model.case import loads_case  # noqa: E402
from flexgear.simulation.runner import run  # noqa: E402

from shaft_case import steel_shaft  # noqa: E402

D, BORE = 30e-3, 15e-3

CASE = """
[case]
name = "section_shaft"
""" + steel_shaft("s", 200.0, 30.0, 15.0) + """[[disc]]
name = "rotor"
shaft = "s"
z_mm = 100.0
outer_d_mm = 100.0
width_mm = 20.0
[[bearing]]
name = "left"
shaft = "s"
z_mm = 20.0
radial_stiffness_N_per_m = 1.0e9
axial_stiffness_N_per_m = 1.0e8
radial_damping_N_s_per_m = 5.0e3
axial_damping_N_s_per_m = 1.0e3
[[bearing]]
name = "right"
shaft = "s"
z_mm = 180.0
radial_stiffness_N_per_m = 1.0e9
axial_stiffness_N_per_m = 0.0
radial_damping_N_s_per_m = 5.0e3
[[section]]
name = "cut"
shaft = "s"
z_mm = 60.0
torsion_factor = 1.5
bending_factor = 2.0
[solver]
end_time_s = 0.2
step_size_s = 1.0e-5
output_period_s = 1.0e-4
"""


def test_stress_closed_forms():
    """The hollow section's τ, σ_b and σ_vm from T, M, N by hand (Shigley)."""
    jp = math.pi * (D ** 4 - BORE ** 4) / 32
    area = math.pi * (D ** 2 - BORE ** 2) / 4
    out = section_stresses(np.array([100.0]), np.array([50.0]), np.array([-2000.0]), D, BORE, 1.5, 2.0)
    tau, sig = 1.5 * 100.0 * 0.015 / jp, 2.0 * 50.0 * 0.015 / (jp / 2)
    assert out["shear_stress"][0] == pytest.approx(tau, rel=1e-12)
    assert out["bending_stress"][0] == pytest.approx(sig, rel=1e-12)
    assert out["von_mises"][0] == pytest.approx(math.sqrt((sig + 2000.0 / area) ** 2 + 3 * tau ** 2), rel=1e-12)


def test_internal_torque_is_the_transmitted_torque():
    """Engine torque 100 N·m at the start, load 100 N·m at the end: the cut carries
    100 N·m on the mean over the run within 0.5 %, and the shear stress channel is
    K_t τ of it exactly."""
    text = CASE + ('[engine]\nshaft = "s"\nmode = "torque"\nmean_torque_Nm = 100.0\nmean_speed_rpm = 1000.0\n'
                   '[load]\nshaft = "s"\ntorque_Nm = 100.0\n')
    case = loads_case(text)
    r = run(get_builder("equivalent").build(case), case.solver, progress=False)
    torque = r.channel("section/cut/torque")
    assert abs(np.mean(torque)) == pytest.approx(100.0, rel=5e-3)
    jp = math.pi * (D ** 4 - BORE ** 4) / 32
    assert np.allclose(r.channel("section/cut/shear_stress"), 1.5 * torque * (D / 2) / jp, rtol=1e-12, atol=0)
    assert r.unit("section/cut/von_mises") == "Pa"


def test_bending_moment_of_a_simply_supported_shaft():
    """F = 5 kN (y) at the disc, ramped over 0.1 s and held: at rest M(60 mm) =
    F/2 · (60 − 20) mm = 100 N·m within 0.5 %, σ_b = K_t M (D/2) / I."""
    from exudyn.itemInterface import LoadForceVector, MarkerNodePosition
    text = CASE + '[engine]\nshaft = "s"\nmode = "speed"\nmean_speed_rpm = 1.0\n'
    case = loads_case(text)
    built = get_builder("equivalent").build(case)
    sn = built.handles.shafts["s"]
    disc = sn.nodes[int(np.argmin(np.abs(np.asarray(sn.stations) - 0.1)))]
    mbs = built.system
    marker = mbs.AddMarker(MarkerNodePosition(nodeNumber=disc))
    mbs.AddLoad(LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0],
                                loadVectorUserFunction=lambda mbs, t, v: [0.0, 5000.0 * min(t / 0.1, 1.0), 0.0]))
    mbs.Assemble()  # the builder assembled the system without the test's load
    r = run(built, case.solver, progress=False).window(0.18, 0.2)
    m = np.mean(r.channel("section/cut/bending_moment"))
    assert m == pytest.approx(2500.0 * 0.04, rel=5e-3)
    jp = math.pi * (D ** 4 - BORE ** 4) / 32
    assert np.mean(r.channel("section/cut/bending_stress")) == pytest.approx(2.0 * m * (D / 2) / (jp / 2), rel=1e-9)
