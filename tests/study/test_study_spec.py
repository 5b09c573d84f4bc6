"""Study files: every point is resolved and validated before anything runs, and a bad
one names the axis, the value and the case field (docs/study-format.md)."""
from pathlib import Path

import pytest

from flexgear.study.fieldpath import PathError, Target, overlaps, resolve
from flexgear.study.spec import StudyError, loads_study

ROOT = Path(__file__).resolve().parents[2]
PAIR = ROOT / "cases" / "single_pair_rattle.toml"
SIX = ROOT / "cases" / "six_speed_transaxle.toml"


def study(axes: str, head: str = "", case: Path = PAIR, extra: str = ""):
    text = f'[study]\nname = "s"\ncase = "{case}"\nend_time_s = 0.1\nsettle_time_s = 0.02\n{head}\n{extra}\n{axes}'
    return loads_study(text, source=ROOT / "cases" / "test_study.toml")


def error(axes: str, **kw) -> StudyError:
    with pytest.raises(StudyError) as info:
        study(axes, **kw).points()
    return info.value


def test_paths_resolve_to_the_named_items():
    import tomllib
    data = tomllib.loads(SIX.read_text())
    names = [m["name"] for m in data["mesh"]]
    assert resolve("mesh[fifth].backlash_mm", data) == [Target("mesh", names.index("fifth"), "backlash_mm")]
    assert resolve("mesh[*].backlash_mm", data) == [Target("mesh", i, "backlash_mm") for i in range(len(names))]
    assert resolve("mesh[2].backlash_mm", data) == [Target("mesh", 2, "backlash_mm")]
    drags = [d["gear"] for d in data["drag"]]
    assert resolve("drag[sixth_wheel].constant_Nm", data) == [Target("drag", drags.index("sixth_wheel"),
                                                                     "constant_Nm")]
    assert resolve("engine.mean_speed_rpm", data) == [Target("engine", None, "mean_speed_rpm")]
    for bad, words in [("mesh[seventh].backlash_mm", "no [[mesh]] item has name = 'seventh'"),
                       ("mesh[first].backlash", "mesh has no key 'backlash'"),
                       ("engin.mean_speed_rpm", "unknown table 'engin'"),
                       ("engine[0].order", "single table"),
                       ("mesh.backlash_mm", "say which item"),
                       ("mesh[40].backlash_mm", "8 [[mesh]] items")]:
        with pytest.raises(PathError, match=r".*" + __import__("re").escape(words)):
            resolve(bad, data)
    assert overlaps(Target("mesh", None, "backlash_mm"), Target("mesh", 3, "backlash_mm"))
    assert not overlaps(Target("mesh", 2, "backlash_mm"), Target("mesh", 3, "backlash_mm"))
    assert overlaps(Target("shift", None, None), Target("shift", 0, "engaged"))


def test_full_factorial_and_zip_give_the_points_in_order():
    axes = ('[[axis]]\nname = "speed_rpm"\nfield = "engine.mean_speed_rpm"\nvalues = [1500.0, 2000.0, 2500.0]\n'
            '[[axis]]\nname = "excitation"\nfield = "engine.acceleration_amplitude_rad_s2"\n'
            'values = [100.0, 200.0, 300.0]\n'
            '[[axis]]\nname = "backlash"\nvariants.max = { "mesh[pair].backlash_mm" = 0.18 }\n'
            'variants.min = { "mesh[*].backlash_mm" = 0.089 }\n')
    pts = study(axes).points()
    assert len(pts) == 18
    assert [p.labels for p in pts[:3]] == [{"speed_rpm": 1500.0, "excitation": 100.0, "backlash": "max"},
                                           {"speed_rpm": 1500.0, "excitation": 100.0, "backlash": "min"},
                                           {"speed_rpm": 1500.0, "excitation": 200.0, "backlash": "max"}]
    p = pts[17]
    assert p.case.manoeuvre.engine.mean_speed == pytest.approx(2500.0 * 3.141592653589793 / 30.0, rel=1e-12)
    assert p.case.manoeuvre.engine.acceleration_amplitude == 300.0
    assert p.case.gearbox.meshes[0].backlash == pytest.approx(0.089e-3, rel=1e-12)  # mm -> m
    assert len({x.key for x in pts}) == 18
    zipped = study(axes, head='zip = [["speed_rpm", "excitation"]]').points()
    assert [(x.labels["speed_rpm"], x.labels["excitation"]) for x in zipped[::2]] == \
        [(1500.0, 100.0), (2000.0, 200.0), (2500.0, 300.0)]
    assert len(zipped) == 6
    # the key is a hash of the resolved case: the same point in another study keeps it
    assert zipped[0].key == pts[0].key


def test_engaged_axis_and_fixed_settings():
    axes = ('[[axis]]\nname = "engaged"\nengaged = ["first_wheel", "second_wheel"]\nlabels = ["1st", "2nd"]\n')
    pts = study(axes, case=SIX, extra='[set]\n"load.torque_Nm" = 150.0\n').points()
    assert [p.labels["engaged"] for p in pts] == ["1st", "2nd"]
    assert [p.case.manoeuvre.shifts[0].engaged for p in pts] == [("first_wheel",), ("second_wheel",)]
    assert all(p.case.manoeuvre.load.torque == 150.0 for p in pts)


@pytest.mark.parametrize("axes, words", [
    ('[[axis]]\nname = "speed_rpm"\nfield = "engine.mean_speed_rpm"\nvalues = [1500.0, 200000.0]\n',
     ["axis[speed_rpm] = 200000.0", "engine.mean_speed_rpm", "plausible range"]),
    ('[[axis]]\nname = "b"\nfield = "mesh[wheel].backlash_mm"\nvalues = [0.1]\n',
     ["axis[b].field", "no [[mesh]] item has name = 'wheel'", "pair"]),
    ('[[axis]]\nname = "b"\nfield = "mesh[pair].backlash_mm"\nvalues = [-0.1]\n',
     ["axis[b] = -0.1", "mesh[0] (pair).backlash_mm", "must be ≥ 0 mm"]),
    ('[[axis]]\nname = "b"\nfield = "mesh[pair].backlash_mm"\nvalues = [0.1]\n'
     '[[axis]]\nname = "c"\nvariants.x = { "mesh[*].backlash_mm" = 0.2 }\n',
     ["axis[c] = x", "sets mesh[0].backlash_mm, which axis[b] = 0.1 sets too"]),
    ('[[axis]]\nname = "c"\nvariants.x = { "mesh[*].backlash_mm" = 0.2, "mesh[pair].backlash_mm" = 0.1 }\n',
     ["axis[c] = x", "sets mesh[0].backlash_mm twice"]),
    ('[[axis]]\nname = "e"\nengaged = ["wheel"]\n', ["axis[e].engaged", "'wheel' is not a loose gear"]),
    ('[[axis]]\nname = "s"\nfield = "engine.mean_speed_rpm"\nvalues = [1500.0, 1500.0]\n',
     ["axis[s].values", "listed twice"]),
    ('[[axis]]\nname = "s"\nfeild = "engine.mean_speed_rpm"\nvalues = [1.0]\n',
     ["axis[s].feild", "did you mean 'field'"]),
    ('[[axis]]\nname = "status"\nfield = "engine.order"\nvalues = [2.0]\n', ["status names a table column"]),
])
def test_bad_points_are_rejected_before_anything_runs(axes, words):
    err = error(axes)
    text = str(err)
    assert text.startswith(str(ROOT / "cases" / "test_study.toml"))
    for w in words:
        assert w in text, text


def test_bad_study_tables():
    with pytest.raises(StudyError, match="study.models: unknown model 'rigidd'"):
        study("", head='models = ["rigidd"]')
    with pytest.raises(StudyError, match="zipped axes need equal lengths: a has 2, b has 1"):
        study('[[axis]]\nname = "a"\nfield = "engine.order"\nvalues = [2.0, 3.0]\n'
              '[[axis]]\nname = "b"\nfield = "engine.mean_speed_rpm"\nvalues = [1500.0]\n',
              head='zip = [["a", "b"]]')
    with pytest.raises(StudyError, match=r"study.settle_time_s: 0.5 s is not before the end time 0.1 s"):
        loads_study(f'[study]\ncase = "{PAIR}"\nend_time_s = 0.1\nsettle_time_s = 0.5\n', source="s.toml").points()
    with pytest.raises(StudyError, match="report.x: no axis is named 'rpm'"):
        study('[[axis]]\nname = "a"\nfield = "engine.order"\nvalues = [2.0, 3.0]\n', extra='[report]\nx = "rpm"\n')


def test_the_shipped_study_has_the_papers_108_points():
    """2 engaged gears x 6 speeds x 3 excitation levels x 3 backlash variants; the
    backlash values of "Sensitivity analyses of gear rattle noise in a six-speed manual
    transaxle", Table 2 (max / nominal / min, mm)."""
    from flexgear.study.spec import load_study
    st = load_study(ROOT / "cases" / "six_speed_rattle_study.toml")
    pts = st.points()
    assert len(pts) == 108
    table2 = {"first": (0.180, 0.106, 0.089), "second": (0.161, 0.097, 0.078), "third": (0.146, 0.088, 0.070),
              "fourth": (0.149, 0.089, 0.072), "fifth": (0.138, 0.081, 0.064), "sixth": (0.145, 0.085, 0.068),
              "fd1": (0.200, 0.132, 0.114), "fd2": (0.209, 0.137, 0.119)}
    for p in pts[:3]:
        col = ("max", "nominal", "min").index(p.labels["backlash"])
        for m in p.case.gearbox.meshes:
            assert m.backlash == pytest.approx(table2[m.name][col] * 1e-3, rel=1e-12)
    assert {p.labels["speed_rpm"] for p in pts} == {1500.0, 2000.0, 2500.0, 3000.0, 3500.0, 4000.0}
    assert {p.labels["excitation_rad_s2"] for p in pts} == {400.0, 1000.0, 1400.0}
    assert all(p.case.manoeuvre.load.torque == 150.0 for p in pts)


def test_the_command_line_refuses_a_bad_study_with_exit_2(tmp_path, capsys):
    from flexgear.cli import main
    bad = tmp_path / "bad_study.toml"
    bad.write_text(f'[study]\ncase = "{PAIR}"\n[[axis]]\nname = "speed_rpm"\nfield = "engine.mean_speed_rpm"\n'
                   'values = [1500.0, -5.0]\n')
    assert main(["sweep", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {bad}: axis[speed_rpm] = -5.0") and "engine.mean_speed_rpm" in err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was written


def test_nested_paths_set_a_shaft_bore():
    """shaft[input].sections[0].inner_d_mm: a bore study (the hollow-shaft d/D study of
    the rigid-flex transmission paper) through the study runner's field paths."""
    import tomllib
    data = tomllib.loads(PAIR.read_text())
    assert resolve("shaft[input].sections[0].inner_d_mm", data) == [Target("shaft", 0, "sections", 0, "inner_d_mm")]
    for bad, words in [("shaft[input].sections[3].inner_d_mm", "has 1 nested tables"),
                       ("shaft[input].sections[0].bore_mm", "has no key 'bore_mm'"),
                       ("shaft[input].position_mm[0]", "holds no nested table")]:
        with pytest.raises(PathError, match=__import__("re").escape(words)):
            resolve(bad, data)
    axes = ('[[axis]]\nname = "bore_ratio"\nfield = "shaft[input].sections[0].inner_d_mm"\n'
            'values = [7.0, 8.0]\n')
    pts = study(axes).points()
    assert [p.case.gearbox.shaft("input").sections[0].inner_diameter for p in pts] == \
        pytest.approx([7.0e-3, 8.0e-3], rel=1e-12)
    # a whole-section setting and a key of it are one field
    assert overlaps(Target("shaft", 0, "sections", 0, None), Target("shaft", 0, "sections", 0, "inner_d_mm"))
    assert not overlaps(Target("shaft", 0, "sections", 0, "inner_d_mm"), Target("shaft", 0, "sections", 1,
                                                                                  "inner_d_mm"))
