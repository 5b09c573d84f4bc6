"""Case files: the shipped cases load with the right SI values, and malformed
variants (made by editing the shipped text) raise CaseError naming file and field.

Schema: docs/case-format.md. Geometry checks cite physics.md §4.
"""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from flexgear.errors import CaseError
from flexgear.model.case import CENTRE_DISTANCE_TOLERANCE, Case, load_case, loads_case
from flexgear.model.manoeuvre import ShiftEvent
from flexgear.physics.gear_geometry import GearGeometry, working_centre_distance

CASES = Path(__file__).resolve().parents[2] / "cases"
PAIR = CASES / "single_pair_rattle.toml"
BOX = CASES / "three_speed_gearbox.toml"


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def _edit(text: str, old: str, new: str, after: str | None = None) -> str:
    """Replace the first ``old`` (after the first ``after``, if given); fail loudly if
    the shipped file changed so that the edit no longer applies."""
    start = text.index(after) if after else 0
    i = text.index(old, start)
    return text[:i] + new + text[i + len(old):]


def _error(text: str, source: str) -> CaseError:
    with pytest.raises(CaseError) as info:
        loads_case(text, source=source)
    err = info.value
    assert source in str(err), "the message must name the case file"
    return err


# ============================================================================ shipped cases
@pytest.fixture(scope="module")
def pair() -> Case:
    return load_case(PAIR)


@pytest.fixture(scope="module")
def box() -> Case:
    return load_case(BOX)


def test_single_pair_converted_values(pair):
    assert pair.name == "single_pair_rattle"
    assert pair.source == PAIR
    e = pair.manoeuvre.engine
    assert e.mode == "speed" and e.shaft == "input"
    assert e.mean_speed == pytest.approx(157.0796, abs=1e-4)          # 1500 rpm
    assert e.order == 2.0 and e.acceleration_amplitude == 1000.0
    g = pair.gearbox.gear("pinion")
    assert g.normal_module == pytest.approx(2.037e-3, rel=1e-12)
    assert g.normal_pressure_angle == pytest.approx(math.radians(21.0), rel=1e-12)
    assert g.helix_angle == 0.0 and g.hand == "spur"
    assert g.z_position == pytest.approx(0.040)
    m = pair.gearbox.mesh("pair")
    assert m.backlash == pytest.approx(0.106e-3, rel=1e-12)
    assert m.damping == 5240.0 and m.stiffness == "iso6336" and m.time_varying
    steel = pair.gearbox.materials[0]
    assert steel.youngs_modulus == pytest.approx(210e9) and steel.density == 7850.0
    assert pair.gearbox.shaft("output").position == pytest.approx((0.075369, 0.0))
    assert pair.manoeuvre.load is None
    (drag,) = pair.manoeuvre.drags
    assert drag.gear == "wheel" and drag.constant == 0.0354 and drag.reference == "ground"
    # no [[shift]]: starts (and stays) in neutral
    assert pair.manoeuvre.shifts == (ShiftEvent(time=0.0, engaged=()),)
    assert pair.solver.step_size == 1e-5 and pair.solver.end_time == pytest.approx(0.2)


def test_single_pair_gear_mass_is_a_bored_disc(pair):
    # wheel: pitch diameter 2.037 * 59 mm, face 15 mm, bore = 25 mm shaft seat
    g = pair.gearbox.gear("wheel")
    D, d, b = 2.037e-3 * 59, 25e-3, 15e-3
    m = 7850.0 * math.pi / 4 * (D ** 2 - d ** 2) * b
    assert g.mass == pytest.approx(m, rel=1e-12)
    assert g.polar_inertia == pytest.approx(m * (D ** 2 + d ** 2) / 8, rel=1e-12)
    assert g.diametral_inertia == pytest.approx(m * (3 * (D ** 2 + d ** 2) / 4 + b ** 2) / 12, rel=1e-12)


def test_three_speed_converted_values(box):
    gb = box.gearbox
    assert {s.name for s in gb.shafts} == {"input", "output", "counter"}
    g = gb.gear("third_pinion")
    assert g.teeth == 27 and g.normal_module == pytest.approx(3e-3)
    assert g.helix_angle == pytest.approx(0.5035275, abs=1e-7)         # 28.85°
    assert g.hand == "left" and gb.gear("third_wheel").hand == "right"
    assert gb.gear("first_pinion").normal_module == pytest.approx(3.5e-3)
    assert gb.gear("first_wheel").profile_shift == 0.596
    assert [g.name for g in gb.gears if g.mount == "loose"] == ["third_wheel", "second_wheel", "first_wheel"]
    assert box.manoeuvre.engine.mean_speed == pytest.approx(1500 * 2 * math.pi / 60)
    assert box.manoeuvre.load.shaft == "output" and box.manoeuvre.load.torque == 263.386
    assert box.manoeuvre.shifts[0].time == 0.0
    assert box.manoeuvre.shifts[0].engaged == ("third_wheel",)
    assert gb.synchronizer_of("third_wheel").name == "sync_23"
    # IMPACT stiffness of seed 003 Table II: 6.48e5 N/mm^1.5 -> N/m^1.5
    imp = gb.mesh("constant").impact
    assert imp.stiffness == pytest.approx(6.48e5 * 1000 ** 1.5, rel=1e-12)
    assert imp.max_damping == pytest.approx(3.0e6) and imp.penetration_depth == pytest.approx(1e-4)
    assert box.solver.end_time == 1.0 and box.solver.step_size == 1e-5
    assert all(m.time_varying for m in gb.meshes)


def test_three_speed_all_countershaft_pairs_share_the_centre_distance(box):
    # input and output shafts are coaxial, so every pair's a_w (physics.md §4) must be
    # the countershaft's distance from that axis
    gb = box.gearbox
    assert gb.shaft("input").position == gb.shaft("output").position
    dist = math.dist(gb.shaft("counter").position, gb.shaft("output").position)
    assert len(gb.meshes) == 4
    for m in gb.meshes:
        geo = [GearGeometry(g.teeth, g.normal_module, g.normal_pressure_angle, g.helix_angle, g.profile_shift)
               for g in (gb.gear(m.pinion), gb.gear(m.wheel))]
        a_w, _ = working_centre_distance(*geo)
        assert abs(a_w - dist) <= CENTRE_DISTANCE_TOLERANCE, m.name


def test_load_case_error_names_the_file(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text(_edit(_text(PAIR), "teeth = 59", 'teeth = "59"'), encoding="utf-8")
    with pytest.raises(CaseError) as info:
        load_case(bad)
    assert info.value.file == str(bad) and str(bad) in str(info.value)
    assert info.value.field == "gear[1] (wheel).teeth"


# ============================================================================ malformed variants
def test_missing_field():
    text = _edit(_text(PAIR), "teeth = 59", "")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "gear[1] (wheel).teeth"
    assert "missing" in err.reason


def test_wrong_type_string_for_integer():
    err = _error(_edit(_text(PAIR), "teeth = 59", 'teeth = "59"'), "single_pair_rattle.toml")
    assert err.field == "gear[1] (wheel).teeth"
    assert "integer" in err.reason and "'59'" in err.reason


def test_bool_is_not_a_number():
    err = _error(_edit(_text(PAIR), "backlash_mm = 0.106", "backlash_mm = true"), "single_pair_rattle.toml")
    assert err.field == "mesh[0] (pair).backlash_mm"
    assert "boolean" in err.reason


def test_integer_accepted_where_a_float_is_expected():
    case = loads_case(_edit(_text(PAIR), "face_width_mm = 15.0", "face_width_mm = 15"))
    assert case.gearbox.gear("pinion").face_width == pytest.approx(0.015)


def test_negative_backlash():
    err = _error(_edit(_text(PAIR), "backlash_mm = 0.106", "backlash_mm = -0.05"), "single_pair_rattle.toml")
    assert err.field == "mesh[0] (pair).backlash_mm"
    assert "-0.05" in err.reason and "0" in err.reason


def test_inconsistent_centre_distance_shaft_moved():
    text = _edit(_text(PAIR), "position_mm = [75.369, 0.0]", "position_mm = [75.5, 0.0]")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "mesh[0] (pair).gears"
    assert "75.5000" in err.reason and "75.3690" in err.reason


def test_inconsistent_centre_distance_profile_shift():
    # first gear pair without its profile shift: a_w = 77 mm, countershaft at 80.49 mm
    text = _edit(_text(BOX), "profile_shift = 0.596", "profile_shift = 0.0")
    text = _edit(text, "profile_shift = 0.55", "profile_shift = 0.0")
    err = _error(text, "three_speed_gearbox.toml")
    assert err.field == "mesh[3] (first).gears"
    assert "77.0000" in err.reason and "80.4900" in err.reason


def test_within_tolerance_centre_distance_is_accepted():
    text = _edit(_text(PAIR), "position_mm = [75.369, 0.0]", "position_mm = [75.3755, 0.0]")
    assert loads_case(text).gearbox.shaft("output").position[0] == pytest.approx(0.0753755)


def test_unknown_gear_name_in_mesh():
    text = _edit(_text(PAIR), 'gears = ["pinion", "wheel"]', 'gears = ["pinion", "wheeel"]')
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "mesh[0] (pair).gears[1]"
    assert "'wheeel'" in err.reason and "did you mean 'wheel'" in err.reason


def test_unknown_key_typo_of_required_key():
    err = _error(_edit(_text(PAIR), "teeth = 15", "teth = 15"), "single_pair_rattle.toml")
    assert err.field == "gear[0] (pinion).teth"
    assert "unknown key 'teth'" in err.reason and "did you mean 'teeth'" in err.reason


def test_unknown_key_typo_of_optional_key():
    err = _error(_edit(_text(BOX), "profile_shift = 0.55", "profile_shfit = 0.55"), "three_speed_gearbox.toml")
    assert err.field == "gear[6] (first_pinion).profile_shfit"
    assert "profile_shift" in err.reason


def test_unknown_top_level_table():
    err = _error(_text(PAIR).replace("[solver]", "[solvr]"), "single_pair_rattle.toml")
    assert err.field == "solvr" and "did you mean 'solver'" in err.reason


def test_same_hand_helical_pair():
    text = _edit(_text(BOX), 'hand = "left"', 'hand = "right"', after='name = "counter_driven"')
    err = _error(text, "three_speed_gearbox.toml")
    assert err.field == "mesh[0] (constant).gears"
    assert "right-hand" in err.reason and "opposite" in err.reason


def test_different_helix_angles():
    text = _edit(_text(BOX), "helix_angle_deg = 28.85", "helix_angle_deg = 28.0", after='name = "third_wheel"')
    err = _error(text, "three_speed_gearbox.toml")
    assert err.field == "mesh[1] (third).gears" and "helix angle" in err.reason


def test_different_modules():
    text = _edit(_text(PAIR), "normal_module_mm = 2.037", "normal_module_mm = 2.0", after='name = "wheel"')
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "mesh[0] (pair).gears" and "module" in err.reason


def test_spur_hand_with_helix_angle():
    text = _edit(_text(PAIR), "helix_angle_deg = 0.0", "helix_angle_deg = 10.0")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "gear[0] (pinion).hand"


def test_meshing_gears_on_the_same_shaft():
    text = _edit(_text(PAIR), 'shaft = "output"', 'shaft = "input"', after='name = "wheel"')
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "mesh[0] (pair).gears" and "both on shaft 'input'" in err.reason


def test_gear_outside_its_shaft():
    text = _edit(_text(PAIR), "z_mm = 40.0", "z_mm = 75.0")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "gear[0] (pinion).z_mm" and "outside its shaft 'input'" in err.reason


def test_bearing_outside_its_shaft():
    text = _edit(_text(PAIR), "z_mm = 70.0", "z_mm = 90.0", after='name = "output_rear"')
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "bearing[3] (output_rear).z_mm"


def test_duplicate_gear_name():
    text = _edit(_text(BOX), 'name = "second_wheel"', 'name = "third_wheel"')
    err = _error(text, "three_speed_gearbox.toml")
    assert err.field == "gear[5] (third_wheel).name" and "duplicate" in err.reason


def test_unknown_material():
    text = _edit(_text(PAIR), 'material = "steel"', 'material = "steal"')
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "shaft[0] (input).material" and "did you mean 'steel'" in err.reason


def test_synchronizer_gear_must_be_loose():
    text = _edit(_text(BOX), 'gears = ["first_wheel"]', 'gears = ["first_pinion"]')
    err = _error(text, "three_speed_gearbox.toml")
    assert err.field == "synchronizer[1] (sync_1).gears[0]" and "loose" in err.reason


def test_two_gears_of_one_synchronizer_engaged():
    text = _edit(_text(BOX), 'engaged = ["third_wheel"]', 'engaged = ["third_wheel", "second_wheel"]')
    err = _error(text, "three_speed_gearbox.toml")
    assert err.field == "shift[0].engaged[1]" and "sync_23" in err.reason


def test_shift_times_ascending_and_within_end_time():
    base = _text(BOX) + '\n[[shift]]\ntime_s = 0.5\nengaged = ["second_wheel"]\n'
    case = loads_case(base)
    assert [s.time for s in case.manoeuvre.shifts] == [0.0, 0.5]
    err = _error(base + '\n[[shift]]\ntime_s = 0.4\nengaged = []\n', "three_speed_gearbox.toml")
    assert err.field == "shift[2].time_s" and "ascending" in err.reason
    err = _error(base + '\n[[shift]]\ntime_s = 1.5\nengaged = []\n', "three_speed_gearbox.toml")
    assert err.field == "shift[2].time_s"


def test_step_size_below_output_period():
    text = _edit(_text(PAIR), "step_size_s = 1.0e-5", "step_size_s = 1.0e-3")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "solver.step_size_s"


def test_key_of_the_other_engine_mode():
    text = _edit(_text(PAIR), "order = 2", "order = 2\nmean_torque_Nm = 100.0")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "engine.mean_torque_Nm" and 'mode = "torque"' in err.reason


def test_engine_on_unknown_shaft():
    text = _edit(_text(PAIR), 'shaft = "input"', 'shaft = "crank"', after="[engine]")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "engine.shaft"


def test_drag_on_fixed_gear_relative_to_shaft():
    text = _edit(_text(PAIR), 'reference = "ground"', 'reference = "shaft"')
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "drag[0] (wheel).reference"


def test_not_toml():
    err = _error(_text(PAIR) + "\nthis is = = not toml\n", "single_pair_rattle.toml")
    assert err.field == "<toml>"


def test_minimal_example_in_the_docs_loads():
    doc = (CASES.parent / "docs" / "case-format.md").read_text(encoding="utf-8")
    example = doc.split("```toml\n", 1)[1].split("```", 1)[0]
    case = loads_case(example, source="docs/case-format.md")
    assert case.name == "minimal_pair"
    assert case.gearbox.mesh("pair").stiffness == "castigliano"            # default
    assert case.manoeuvre.shifts == (ShiftEvent(time=0.0, engaged=()),)


# ============================================================================ clutch, vehicle, speed profile
SHIFTS_CASE = CASES / "six_speed_shifts.toml"


def test_six_speed_shifts_manoeuvre_values():
    """Speed profile in rpm → rad/s, clutch and vehicle in SI, idle (neutral) at t = 0."""
    man = load_case(SHIFTS_CASE).manoeuvre
    prof = man.engine.speed_profile
    assert prof[0] == (0.0, pytest.approx(1500.0 * math.pi / 30.0))
    assert prof[-1] == (15.0, pytest.approx(1594.8 * math.pi / 30.0))
    assert man.engine.mean_speed == prof[0][1]
    assert man.clutch.capacity == 400.0 and man.clutch.close_time == 0.3
    assert man.vehicle.shaft == "diff" and man.vehicle.inertia == 108.0
    assert man.load is None and man.output_shaft == "diff"
    assert man.shifts[0].engaged == () and [s.time for s in man.shifts[1:]] == [1.0, 3.0, 5.0, 7.0, 9.0, 11.0]


def test_speed_profile_errors():
    base = _text(PAIR)
    text = _edit(base, "mean_speed_rpm = 1500.0", "speed_profile_rpm = [[0.0, 1500.0], [0.5, 1400.0], [0.4, 1300.0]]")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "engine.speed_profile_rpm[2]" and "ascending" in err.reason
    text = _edit(base, "mean_speed_rpm = 1500.0", "speed_profile_rpm = [[0.1, 1500.0]]")
    assert _error(text, "single_pair_rattle.toml").field == "engine.speed_profile_rpm[0]"
    text = _edit(base, "mean_speed_rpm = 1500.0", "speed_profile_rpm = [[0.0, 1500.0], [1.0]]")
    assert _error(text, "single_pair_rattle.toml").field == "engine.speed_profile_rpm[1]"
    text = _edit(base, "mean_speed_rpm = 1500.0", "mean_speed_rpm = 1500.0\nspeed_profile_rpm = [[0.0, 1500.0]]")
    assert _error(text, "single_pair_rattle.toml").field == "engine.mean_speed_rpm"


def test_clutch_windows_must_not_overlap():
    text = _text(SHIFTS_CASE).replace("hold_time_s = 0.1 ", "hold_time_s = 1.7 ")
    err = _error(text, "six_speed_shifts.toml")
    assert err.field == "clutch.open_time_s" and "3 s" in err.reason


def test_clutch_needs_a_speed_engine_and_vehicle_excludes_load():
    clutch = "\n[clutch]\ncapacity_Nm = 100.0\n"
    text = _edit(_text(PAIR), 'mode = "speed"', 'mode = "torque"\nmean_torque_Nm = 10.0') + clutch
    text = text.replace("acceleration_amplitude_rad_s2 = 1000.0", "")
    err = _error(text, "single_pair_rattle.toml")
    assert err.field == "clutch" and 'mode = "speed"' in err.reason
    text = _text(BOX) + '\n[vehicle]\nshaft = "output"\ninertia_kg_m2 = 50.0\n'
    err = _error(text, "three_speed_gearbox.toml")
    assert err.field == "vehicle" and "[load]" in err.reason
