"""``[housing] kind = "box"`` in the case file (flexgear/model/housing_box.py,
flexgear/housing/from_case.py): the loaded spur pair of tests/builders/pair_case.py
(z 20 / 30, m 3 mm, 50 N·m at the output, input speed held; 20 mm shafts on two
bearings each) written as TOML, in a 200 × 120 × 120 mm steel box with 5 mm walls on
two feet on y−. The balance of the housing's forces is Newton's second law on the
housing (its inertia force is small once the start-up has decayed), as in
tests/housing/test_superelement.py."""
import time

import numpy as np
import pytest

pytest.importorskip("gmsh")
pytest.importorskip("exudyn")

from flexgear.housing.from_case import box_housing_from_case as housing_from_case  # noqa: E402
from flexgear.builders.registry import get_builder  # noqa: E402
from flexgear.errors import CaseError  # noqa: E402
from flexgear.fe.craig_bampton import load_arrays  # noqa: E402
from flexgear.model.case import loads_case  # noqa: E402

_PAIR = """
[case]
name = "pair_in_a_box"
[[material]]
name = "steel"
youngs_modulus_GPa = 210.0
poisson_ratio = 0.3
density_kg_m3 = 7850.0
[[shaft]]
name = "input"
position_mm = [0.0, 0.0]
material = "steel"
sections = [{ length_mm = 100.0, outer_d_mm = 20.0 }]
[[shaft]]
name = "output"
position_mm = [75.0, 0.0]
material = "steel"
sections = [{ length_mm = 100.0, outer_d_mm = 20.0 }]
[[gear]]
name = "pinion"
shaft = "input"
z_mm = 50.0
teeth = 20
normal_module_mm = 3.0
face_width_mm = 20.0
normal_pressure_angle_deg = 20.0
[[gear]]
name = "wheel"
shaft = "output"
z_mm = 50.0
teeth = 30
normal_module_mm = 3.0
face_width_mm = 20.0
normal_pressure_angle_deg = 20.0
[[mesh]]
name = "pair"
gears = ["pinion", "wheel"]
backlash_mm = 0.1
stiffness = "castigliano"
damping_ratio = 0.05
time_varying = false
""" + "".join(f"""[[bearing]]
name = "{s}_{i}"
shaft = "{s}"
z_mm = {{z_{s}_{i}}}
radial_stiffness_N_per_m = 5e8
axial_stiffness_N_per_m = 5e8
radial_damping_N_s_per_m = 2e3
axial_damping_N_s_per_m = 2e3
""" for s in ("input", "output") for i in (0, 1)) + """
[engine]
shaft = "input"
mode = "speed"
mean_speed_rpm = 954.93
order = 2
acceleration_amplitude_rad_s2 = 0.0
[load]
shaft = "output"
torque_Nm = 50.0
[solver]
end_time_s = 0.1
step_size_s = 1e-5
output_period_s = 1e-4
[housing]
kind = "box"
material = "steel"
size_mm = [200.0, 120.0, 120.0]
centre_mm = [37.5, 0.0, 50.0]
wall_thickness_mm = 5.0
mesh_size_mm = 25.0
band_hz = 500.0
[[housing.mount]]
name = "left"
wall = "y-"
pad_mm = [40.0, 60.0]
position_mm = [-20.0, {y_left}, 50.0]
stiffness_N_per_m = [1e9, 1e9, 1e9]
damping_N_s_per_m = [1e5, 1e5, 1e5]
rotational_stiffness_Nm_per_rad = [1e6, 1e6, 1e6]
rotational_damping_Nm_s_per_rad = [1e2, 1e2, 1e2]
[[housing.mount]]
name = "right"
wall = "y-"
pad_mm = [40.0, 60.0]
position_mm = [95.0, -65.0, 50.0]
stiffness_N_per_m = [1e9, 1e9, 1e9]
damping_N_s_per_m = [1e5, 1e5, 1e5]
rotational_stiffness_Nm_per_rad = [1e6, 1e6, 1e6]
rotational_damping_Nm_s_per_rad = [1e2, 1e2, 1e2]
"""


def _text(y_left=-65.0, z_input_1=90.0):
    z = {"z_input_0": 10.0, "z_input_1": z_input_1, "z_output_0": 10.0, "z_output_1": 90.0}
    text = _PAIR.replace("{y_left}", repr(y_left))
    for k, v in z.items():
        text = text.replace("{" + k + "}", repr(v))
    return text


@pytest.fixture(scope="module")
def built():
    """The case loaded, built by the equivalent model (which builds the box housing:
    mesh, reduction, or the cache) and simulated; then the housing built again (the
    cache)."""
    from flexgear.simulation.runner import run
    case = loads_case(_text())
    t0 = time.perf_counter()
    model = get_builder("equivalent").build(case)
    t_build = time.perf_counter() - t0
    result = run(model, case.solver, progress=False).window(0.09, 0.1)
    t0 = time.perf_counter()
    reduced = housing_from_case(case)
    t_again = time.perf_counter() - t0
    print(f"\nbox housing: model build {t_build:.2f} s, housing again {t_again:.3f} s, {reduced.n} coordinates")
    return case, result, reduced, t_again


def test_the_case_loads_a_box(built):
    case = built[0]
    h = case.housing
    assert h.kind == "box" and h.box.wall_thickness == pytest.approx(0.005)
    assert [b.name for b in h.box.bosses] == [b.name for b in case.gearbox.bearings]
    assert all(b.support == "housing" for b in case.gearbox.bearings)
    assert [f.wall for f in h.box.feet] == ["y-", "y-"]


def test_bearing_forces_on_the_box_balance_its_mounts(built):
    """Quasi-static window 90–100 ms: Σ bearing forces on the housing = Σ mount forces
    on the ground within 1e-5 of the largest bearing force (test_superelement.py
    measured 7.6e-7 on its box)."""
    case, r = built[0], built[1]
    names = [b.name for b in case.gearbox.bearings]
    scale = max(abs(np.mean(r.channel(f"bearing/{b}/{a}"))) for b in names for a in "xyz")
    for axis in "xyz":
        bearings = sum(np.mean(r.channel(f"bearing/{b}/{axis}")) for b in names)
        mounts = sum(np.mean(r.channel(f"housing/mount/{m}/{axis}")) for m in ("left", "right"))
        print(f"{axis}: |Σ bearings − Σ mounts| / max bearing force = {abs(bearings - mounts) / scale:.2e}")
        assert abs(bearings - mounts) <= 1e-5 * scale, axis


def test_the_noise_channels_exist(built):
    r = built[1]
    assert r.units["housing/erp"] == "W" and r.units["housing/surface_velocity_rms"] == "m/s"
    assert np.all(np.isfinite(r.channel("housing/erp")))


def test_the_seats_are_at_the_bearing_points(built):
    case, reduced = built[0], built[2]
    gb = case.gearbox
    worst = 0.0
    for b in gb.bearings:
        x, y = gb.shaft(b.shaft).position
        worst = max(worst, float(np.max(np.abs(reduced.points[b.name] - (x, y, b.z_position)))))
    print(f"seat centres off the bearing points by at most {worst:.1e} m")
    assert worst <= 1e-9
    boss = case.housing.box.bosses[0]
    assert boss.bore_diameter == pytest.approx(0.04) and boss.outer_diameter == pytest.approx(0.06)


def test_the_second_build_hits_the_cache(built):
    from flexgear.fe.shaft_mesh import DEFAULT_CACHE_DIR
    from flexgear.housing.from_case import _key, reduced_cache_path
    from flexgear.housing.mesh import mesh_housing
    from flexgear.housing.reduction import DEFAULT_MAX_MODES, cutoff_for_band
    from flexgear.model.housing import mount_matrices
    case, reduced, t_again = built[0], built[2], built[3]
    h = case.housing
    mesh = mesh_housing(h.box, h.mesh_size, cache_dir=DEFAULT_CACHE_DIR)
    key = _key(mesh, h, cutoff_for_band(h.band), {m.name: mount_matrices(m) for m in h.mounts}, DEFAULT_MAX_MODES)
    arrays = load_arrays(reduced_cache_path(DEFAULT_CACHE_DIR, key), key)
    assert arrays is not None and np.array_equal(arrays["mass"], reduced.mass)
    assert t_again < 1.0


@pytest.mark.parametrize("text, field, reason", [
    (_text(z_input_1=15.0), "housing.bearings[1]", "'input_1' overlaps the bore of boss 'input_0'"),
    (_text(y_left=-64.0), "housing.mount[0] (left).position_mm", "not on the pad face"),
    (_text().replace('band_hz = 500.0', 'band_hz = 500.0\nmass_kg = 3.0'), "housing.mass_kg", "not a key"),
    (_text().replace('mesh_size_mm = 25.0', 'mesh_size_mm = 1.0'), "housing.mesh_size_mm", "above the limit"),
])
def test_bad_boxes_are_refused_at_load(text, field, reason):
    with pytest.raises(CaseError) as info:
        loads_case(text)
    print(f"{info.value.field}: {info.value.reason}")
    assert info.value.field == field and reason in info.value.reason


def test_max_modes_caps_the_fixed_interface_modes(tmp_path):
    """[housing] max_modes: the reduction computes at most that many fixed-interface
    modes (band 3 kHz: the cutoff 12 kHz keeps every one computed), so the reduced
    housing has 6 coordinates per seat and per mount (4 + 2) plus max_modes; each
    kept mode is an upper bound of the uncapped reduction's (the same modes, fewer
    of them above)."""
    import numpy as np
    from scipy.linalg import eigh
    text = _text().replace("band_hz = 500.0", "band_hz = 3000.0")
    sizes = {}
    freqs = {}
    for cap in (3, 8):
        case = loads_case(text.replace("band_hz = 3000.0", f"band_hz = 3000.0\nmax_modes = {cap}"))
        assert case.housing.max_modes == cap
        r = housing_from_case(case, cache_dir=tmp_path)
        sizes[cap] = r.n
        M, K, _ = r.matrices()
        freqs[cap] = np.sqrt(np.abs(eigh(K, M, eigvals_only=True)))
    assert sizes == {3: 36 + 3, 8: 36 + 8}
    assert np.all(freqs[3][:12] >= freqs[8][:12] * (1 - 1e-9))
    with pytest.raises(CaseError) as err:
        loads_case(text.replace("band_hz = 3000.0", "band_hz = 3000.0\nmax_modes = 0"))
    assert err.value.field == "housing.max_modes"
