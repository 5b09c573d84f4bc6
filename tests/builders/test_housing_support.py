"""Bearings on a housing (builders/parts/housing_support.py, the case's [housing]).

Reference values: the loaded helical pair of tests/builders/pair_case.py (z 20 / 30,
m 3 mm, β 20°, 50 N·m at the output, input speed held; shafts on two bearings
each, 5e8 N/m) on a rigid housing (10 kg, centre between the shafts) on four
mounts below its centre. Closed forms: the statics of a rigid body (the forces and
moments on it balance at rest) and the small vibrations of a rigid body on springs
(Den Hartog, *Mechanical Vibrations*, 4th ed., 1956, §4.5, the bounce, rocking and
yaw of a machine on springs: with the mounts symmetric about the centre, vertical
bounce and yaw decouple, each horizontal translation couples with one rocking
rotation, a 2-DOF problem with the characteristic equation det(K − ω² M) = 0).
Equivalent radiated power: ERP = ρ c Σ A_i v_i² (Fritze, Marburg, Hardtke, Acta
Acustica united with Acustica, 2009); a box translating at v along x radiates from
its two faces normal to x only, ERP = ρ c A_x v².
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("exudyn")

from flexgear.builders.base import RecordedStates  # noqa: E402
from flexgear.builders.equivalent import EquivalentBuilder  # noqa: E402
from flexgear.builders.parts.housing_support import (RHO_C_AIR, HousingSupport, rigid_housing,  # noqa: E402
                                                     rigid_surface)
from flexgear.errors import CaseError  # noqa: E402
from flexgear.model.case import loads_case  # noqa: E402
from flexgear.model.housing import Housing, HousingMount, mount_matrices, on_housing  # noqa: E402
from flexgear.simulation.runner import run  # noqa: E402

from pair_case import pair_case  # noqa: E402

LOAD = 50.0  # N·m
MASS = 10.0  # kg
INERTIA = (0.05, 0.08, 0.06)  # kg·m², about the centre
DX, DY, DZ = 0.08, -0.06, 0.06  # m, mount offsets from the centre: (±DX, DY, ±DZ)
END = 0.06  # s
LATE = 0.055  # s: the mean over the last 5 ms (the start-up transient, time constant ~7 ms, has decayed)


def _housing(case, k=(1e8, 1e8, 1e8), c=(2e3, 2e3, 2e3)) -> Housing:
    a_w = case.gearbox.shaft("output").position[0]
    centre = (a_w / 2, 0.0, 0.05)
    mounts = tuple(HousingMount(f"m{i}", (centre[0] + sx * DX, centre[1] + DY, centre[2] + sz * DZ), k, c)
                   for i, (sx, sz) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]))
    return Housing("rigid", MASS, INERTIA, centre, mounts, tuple(b.name for b in case.gearbox.bearings))


def _case():
    return pair_case(load=LOAD, helix=math.radians(20.0), end_time=END)


def _run(case):
    case = replace(case, solver=replace(case.solver, output_period=case.solver.step_size))
    built = EquivalentBuilder().build(case)
    result = run(built, case.solver, progress=False, chunks=1)
    return built, result, result.time >= LATE


def _mean(result, late, name):
    return np.array([result.channel(f"{name}/{a}")[late].mean() for a in "xyz"])


def test_bearing_forces_on_the_housing_balance_the_mount_reactions():
    """At rest the housing is in equilibrium: the bearings' forces on it and their
    moments about its centre equal the mounts' forces on the ground and their
    moments (the mesh force is internal to the gearbox, so the forces nearly cancel;
    the moments carry the reaction torque of the pair). Measured (55–60 ms): forces
    agree to 9.6e-6 of the largest bearing force, moments to 3.6e-6 of the moment;
    tolerance 1e-3 (0.1 %). The housing's mean inertia force m ü over the window is
    9.4e-6 of that force (negligible: below 1e-3), and it is what is left of the
    force balance: Σ bearings − Σ mounts − m ü = 2.3e-7 (finite-differenced ü),
    tolerance 1e-6."""
    case = _case()
    housing = _housing(case)
    built, result, late = _run(on_housing(case, housing))
    c = np.array(housing.centre)
    gb = case.gearbox
    f_b = m_b = f_m = m_m = 0.0
    for b in gb.bearings:
        f = _mean(result, late, f"bearing/{b.name}")
        p = np.array([*gb.shaft(b.shaft).position, b.z_position])
        f_b, m_b = f_b + f, m_b + np.cross(p - c, f)
    for m in housing.mounts:
        f = _mean(result, late, f"housing/mount/{m.name}")
        f_m, m_m = f_m + f, m_m + np.cross(np.array(m.position) - c, f)
    scale = max(np.linalg.norm(_mean(result, late, f"bearing/{b.name}")) for b in gb.bearings)
    assert scale > 500.0  # N: loaded
    assert np.linalg.norm(f_b - f_m) < 1e-3 * scale
    assert np.linalg.norm(m_m) > 0.2 * LOAD  # N·m: the housing reacts the pair's torque
    assert np.linalg.norm(m_b - m_m) < 1e-3 * np.linalg.norm(m_m)
    # the housing's inertia force is negligible at rest
    node = built.handles.bearings[gb.bearings[0].name].nodes[0]
    v = built.system.GetSensorStoredData(built.sensors[node][1])[:, 1:]
    t = built.system.GetSensorStoredData(built.sensors[node][1])[:, 0]
    w = t >= LATE
    inertia = MASS * (v[w][-1, :3] - v[w][0, :3]) / (t[w][-1] - t[w][0])  # m ü averaged over the window
    assert np.linalg.norm(inertia) < 1e-3 * scale
    # and what is left of the balance is that inertia force (Newton's law on the housing)
    assert np.linalg.norm(f_b - f_m - inertia) < 1e-6 * scale


def test_a_very_stiff_mounting_is_rigid_ground():
    """Mounts 1e4 × the bearings' stiffness (5e12 N/m): the mean mesh normal force
    and every bearing force as on rigid ground. Measured: bearing forces 2.0e-4 of
    the largest (≈ k_bearing / k_mount, the mounting's remaining compliance), normal
    force 1.5e-4; tolerance 5e-3 (0.5 %)."""
    case = _case()
    _, ground, late = _run(case)
    _, stiff, _ = _run(on_housing(case, _housing(case, k=(5e12,) * 3, c=(2e5,) * 3)))
    normal = ground.channel("mesh/pair/normal")[late].mean()
    assert stiff.channel("mesh/pair/normal")[late].mean() == pytest.approx(normal, rel=5e-3)
    scale = max(np.linalg.norm(_mean(ground, late, f"bearing/{b.name}")) for b in case.gearbox.bearings)
    for b in case.gearbox.bearings:
        diff = _mean(stiff, late, f"bearing/{b.name}") - _mean(ground, late, f"bearing/{b.name}")
        assert np.linalg.norm(diff) < 5e-3 * scale, b.name


def _two_dof_hz(k11, k12, k22, m1, m2):
    """The two frequencies [Hz] of det([[k11, k12], [k12, k22]] − ω² diag(m1, m2)) = 0:
    m1 m2 ω⁴ − (k11 m2 + k22 m1) ω² + k11 k22 − k12² = 0."""
    a, b, c = m1 * m2, -(k11 * m2 + k22 * m1), k11 * k22 - k12 ** 2
    root = math.sqrt(b * b - 4 * a * c)
    return sorted(math.sqrt(w2) / (2 * math.pi) for w2 in ((-b - root) / (2 * a), (-b + root) / (2 * a)))


def test_mount_modes_of_the_rigid_housing():
    """Six mount modes of the housing on soft mounts (k_x, k_y, k_z = 1, 2, 3 × 1e6
    N/m) from the eigen-analysis of its reduced matrices (the housing's M and
    K + Σ S_mᵀ k_m S_m), against the closed forms (module docstring; r = mount
    offset from the centre): bounce along y ω² = 4 k_y / m; yaw about y
    ω² = 4 (k_x DZ² + k_z DX²) / I_yy; (x, θ_z): K = 4 [[k_x, −k_x DY], [−k_x DY,
    k_x DY² + k_y DX²]]; (z, θ_x): K = 4 [[k_z, k_z DY], [k_z DY, k_z DY² + k_y DZ²]].
    Measured: 1.3e-15 (both exact); tolerance 5e-3 (0.5 %)."""
    import scipy.linalg
    kx, ky, kz = 1e6, 2e6, 3e6
    case = _case()
    h = _housing(case, k=(kx, ky, kz), c=(0.0,) * 3)
    red = rigid_housing(h.mass, h.inertia, h.centre, {}, {m.name: m.position for m in h.mounts},
                        mounts={m.name: mount_matrices(m) for m in h.mounts})
    M, K, _ = red.matrices()
    hz = np.sort(np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * math.pi))
    ixx, iyy, izz = INERTIA
    expected = [math.sqrt(4 * ky / MASS) / (2 * math.pi),
                math.sqrt(4 * (kx * DZ ** 2 + kz * DX ** 2) / iyy) / (2 * math.pi),
                *_two_dof_hz(4 * kx, -4 * kx * DY, 4 * (kx * DY ** 2 + ky * DX ** 2), MASS, izz),
                *_two_dof_hz(4 * kz, 4 * kz * DY, 4 * (kz * DY ** 2 + ky * DZ ** 2), MASS, ixx)]
    assert hz == pytest.approx(sorted(expected), rel=5e-3)


def test_radiated_power_of_a_translating_box():
    """The six faces of a 0.3 × 0.2 × 0.25 m box lumped at their centres with their
    outward normals and areas; the housing translating at (v_x, v_y) = (0.01, 0.004)
    m/s: ERP = ρ c (A_x v_x² + A_y v_y²), RMS = √((A_x v_x² + A_y v_y²) / ΣA), and
    a translation along x alone ρ c A_x v_x². Measured: round-off (exact); tolerance 5e-3."""
    c = np.array([0.1, 0.0, 0.05])
    size = np.array([0.3, 0.2, 0.25])
    points, normals, areas = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            points.append(c + n * size / 2)
            normals.append(n)
            areas.append(np.prod(np.delete(size, axis)))
    b = rigid_surface(c, points, normals)
    mount = HousingMount("m", tuple(c - [0.0, 0.1, 0.0]), (1e6,) * 3, rotational_stiffness=(1e4,) * 3)
    red = rigid_housing(MASS, INERTIA, c, {}, {"m": mount.position}, mounts={"m": mount_matrices(mount)},
                        surface=b, areas=np.array(areas))
    support = HousingSupport(red)
    support.bind([7])  # as if connected: the channels read this node's recorded states
    ch = support.channels()
    a_x, a_y = 2 * size[1] * size[2], 2 * size[0] * size[2]
    for vx, vy in ((0.01, 0.0), (0.01, 0.004)):
        v = np.zeros((2, 6))
        v[:, 0], v[:, 1] = vx, vy
        r = RecordedStates(time=np.array([0.0, 1.0]), q={7: np.zeros((2, 6))}, v={7: v})
        power = a_x * vx ** 2 + a_y * vy ** 2
        assert ch["housing/erp"].compute(r) == pytest.approx([RHO_C_AIR * power] * 2, rel=5e-3)
        assert ch["housing/surface_velocity_rms"].compute(r) == pytest.approx(
            [math.sqrt(power / sum(areas))] * 2, rel=5e-3)
    assert RHO_C_AIR == pytest.approx(413.2, rel=1e-3)  # kg/(m²·s), air at 20 °C


# ============================================================================ the case file
_HOUSING = """
[housing]
kind = "rigid"
mass_kg = 12.0
inertia_kg_m2 = [0.05, 0.08, 0.06]
centre_mm = [37.7, 0.0, 40.0]
{extra}
[[housing.mount]]
name = "front_left"
position_mm = [-50.0, -60.0, -20.0]
stiffness_N_per_m = {k}
damping_N_s_per_m = [1e3, 1e3, 1e3]
[[housing.mount]]
name = "front_right"
position_mm = [125.0, -60.0, -20.0]
stiffness_N_per_m = [1e7, 1e7, 1e7]
[[housing.mount]]
name = "rear_left"
position_mm = [-50.0, -60.0, 100.0]
stiffness_N_per_m = [1e7, 1e7, 1e7]
[[housing.mount]]
name = "rear_right"
position_mm = [125.0, -60.0, 100.0]
stiffness_N_per_m = [1e7, 1e7, 1e7]
"""


def _text(extra="", k="[1e7, 1e7, 1e7]", mounts=True):
    from pathlib import Path
    base = (Path(__file__).resolve().parents[2] / "cases" / "single_pair_rattle.toml").read_text(encoding="utf-8")
    housing = _HOUSING.format(extra=extra, k=k)
    if not mounts:
        housing = housing.split("[[housing.mount]]")[0]
    return base + housing


def test_the_case_puts_the_bearings_on_the_housing():
    case = loads_case(_text())
    assert case.housing.mass == 12.0 and case.housing.centre == pytest.approx((0.0377, 0.0, 0.04))
    assert case.housing.mounts[0].stiffness == (1e7,) * 3 and case.housing.mounts[0].damping == (1e3,) * 3
    assert all(b.support == "housing" for b in case.gearbox.bearings)
    first = case.gearbox.bearings[0].name
    some = loads_case(_text(extra=f'bearings = ["{first}"]'))
    assert [b.support for b in some.gearbox.bearings] == ["housing"] + ["ground"] * (len(some.gearbox.bearings) - 1)


@pytest.mark.parametrize("text, field, reason", [
    (_text(extra='bearings = ["nowhere"]'), "housing.bearings[0]", "unknown bearing"),
    (_text(k="[1e7, -1.0, 1e7]"), "housing.mount[0] (front_left).stiffness_N_per_m[1]", "≥ 0"),
    (_text(k="[1e7, nan, 1e7]"), "housing.mount[0] (front_left).stiffness_N_per_m[1]", "finite"),
    (_text(mounts=False), "housing.mount", "floats free"),
    (_text(extra='kind = "mesh_file"').replace('kind = "rigid"\n', "", 1), "housing.mass_kg", 'not a key of kind = "mesh_file"'),
])
def test_case_errors_name_the_field(text, field, reason):
    with pytest.raises(CaseError) as info:
        loads_case(text)
    assert info.value.field == field and reason in info.value.reason


def test_mounts_that_leave_a_motion_free_are_refused():
    """Four mounts stiff along y only: x, z and the yaw about y are free."""
    text = _text(k="[0.0, 1e7, 0.0]").replace("[1e7, 1e7, 1e7]", "[0.0, 1e7, 0.0]")
    with pytest.raises(CaseError) as info:
        loads_case(text)
    assert info.value.field == "housing.mount" and "translation along x" in info.value.reason


def test_the_builders_put_the_case_housing_in_or_keep_ground():
    """The rigid model builds the case's housing (one 6-coordinate node, recorded,
    its mount channels); the torsional model keeps the bearings on rigid ground (no
    housing node, no mount channels, the quasi-static bearing channels)."""
    from flexgear.builders.rigid import RigidBuilder
    from flexgear.builders.torsional import TorsionalBuilder
    case = _case()
    case = on_housing(case, _housing(case))
    rigid = RigidBuilder().build(case)
    node = rigid.handles.bearings["input_0"].nodes[0]
    assert node in rigid.sensors and rigid.info["housing"]["coordinates"] == 6
    assert {f"housing/mount/m{i}/{a}" for i in range(4) for a in "xyz"} <= set(rigid.channels)
    torsional = TorsionalBuilder().build(case)
    assert "housing" not in torsional.info and not any(k.startswith("housing/") for k in torsional.channels)
    assert "bearing/input_0/x" in torsional.channels


def test_a_craig_bampton_housing_is_split_into_one_node_per_interface():
    """coordinate_groups: a Craig-Bampton housing's coordinates are each master's six
    (the columns its interface map selects) and then the modes, so that a bearing's
    coupling spans its seat's node only; a rigid housing (every map over the same six
    coordinates) stays one group. The coordinates() of recorded per-node states undo
    the grouping exactly."""
    from flexgear.builders.parts.housing_support import ReducedHousing, coordinate_groups
    n = 6 * 3 + 4
    rng = np.random.default_rng(0)
    a = rng.normal(size=(n, n))
    mass, stiffness = a @ a.T + n * np.eye(n), np.eye(n)
    order = [2, 0, 1]  # the masters' blocks not in the interfaces' order
    interfaces = {name: np.eye(6, n, 6 * j) for name, j in zip(("s1", "s2", "m"), order)}
    red = ReducedHousing(mass=mass, stiffness=stiffness, interfaces=interfaces,
                         points={k: np.zeros(3) for k in interfaces})
    groups = coordinate_groups(red)
    assert [list(g) for g in groups] == [list(range(12, 18)), list(range(0, 6)), list(range(6, 12)),
                                         list(range(18, 22))]
    support = HousingSupport(red)
    support.bind([10, 11, 12, 13])
    q = rng.normal(size=(3, n))
    per_node = {10 + j: q[:, g] for j, g in enumerate(groups)}
    np.testing.assert_array_equal(support.coordinates(per_node), q)
    mount = HousingMount("m", (0.0, -0.1, 0.0), (1e6,) * 3, rotational_stiffness=(1e4,) * 3)
    rigid = rigid_housing(MASS, INERTIA, np.zeros(3), {"s": (0.0, 0.0, 0.05)}, {"m": mount.position},
                          mounts={"m": mount_matrices(mount)})
    assert [list(g) for g in coordinate_groups(rigid)] == [list(range(6))]
