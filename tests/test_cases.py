"""The shipped case files, end to end through the command line.

Every ``cases/*.toml`` validates (exit 0) and runs a short window with every model of
the registry, writing result.h5, summary.json and the standard PNGs; the summary
lists exactly the built model's channels, every model gives the same channel names,
and the numbers are right where kinematics fixes them: the prescribed input speed of
the rattle pair (physics.md §6, seed 001), and the 3rd-speed ratio of the gearbox
(physics.md §8: input 15/32 constant mesh, 3rd gear 27/20). Broken copies of a case
fail ``flexgear validate`` with exit code 2 and a message naming file, field and
reason (docs/case-format.md, "Errors").
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from flexgear import cli
from flexgear.builders.registry import BUILDERS, get_builder
from flexgear.model.case import load_case
from flexgear.results.result import load_result
from flexgear.builders.sections import SECTION_MODELS

CASES_DIR = Path(__file__).resolve().parents[1] / "cases"
CASE_FILES = sorted(p for p in CASES_DIR.glob("*.toml") if not p.name.endswith("_study.toml"))  # studies: tests/study
MODELS = sorted(BUILDERS)
BOX = CASES_DIR / "three_speed_gearbox.toml"
PAIR = CASES_DIR / "single_pair_rattle.toml"

SHORT = 0.005  # s
# The gearbox starts with every mesh centred in its backlash and ramps its load over
# 20 ms: over the first 5 ms the output lags by the backlash take-up (mean ratio 1.0 %
# (rigid) / 1.3 % (equivalent) low) and during the ramp by the mesh wind-up (0.3 % /
# 0.6 %). It runs 30 ms so that the ratio can be read over a loaded, steady 25–30 ms.
END_TIME = {"three_speed_gearbox": 0.03}
RATIO_WINDOW = (0.025, 0.03)


def test_shipped_cases_exist():
    assert {p.name for p in CASE_FILES} >= {"single_pair_rattle.toml", "three_speed_gearbox.toml"}


@pytest.mark.parametrize("path", CASE_FILES, ids=lambda p: p.stem)
def test_shipped_case_validates(path, capsys):
    assert cli.main(["validate", str(path)]) == 0
    out = capsys.readouterr()
    assert "ok" in out.out and str(path) in out.out
    assert out.err == ""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(case stem, model) -> (exit code, output folder); one CLI run each."""
    root = tmp_path_factory.mktemp("cli_runs")
    done = {}
    for path in CASE_FILES:
        out = root / path.stem
        for model in MODELS:
            end = END_TIME.get(path.stem, SHORT)
            code = cli.main(["run", str(path), "--model", model, "--end-time", str(end), "--out", str(out),
                             "--quiet"])
            done[path.stem, model] = (code, out / model, end)
    return done


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("path", CASE_FILES, ids=lambda p: p.stem)
def test_cli_run_writes_results(runs, path, model):
    code, folder, end = runs[path.stem, model]
    assert code == 0
    assert (folder / "result.h5").is_file() and (folder / "summary.json").is_file()
    pngs = sorted(p.name for p in folder.glob("*.png"))
    case = load_case(path)
    assert "shaft_speeds.png" in pngs
    # a plot for every kind of part the case has, and none for parts it lacks
    assert ("bearing_forces.png" in pngs) == bool(case.gearbox.bearings), pngs
    assert any(n.startswith("mesh_forces") for n in pngs) == bool(case.gearbox.meshes), pngs
    for png in folder.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000

    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    built = get_builder(model).build(load_case(path))
    assert set(summary["channels"]) == set(built.channels)
    assert summary["model"] == model and summary["status"] == "completed"
    assert summary["simulated_time_s"] == pytest.approx(end, rel=1e-9)
    result = load_result(folder)
    assert set(result.channels) == set(built.channels)
    assert result.time[0] == 0.0 and result.time[-1] == pytest.approx(end, rel=1e-9)
    step = load_case(path).solver.output_period
    np.testing.assert_allclose(np.diff(result.time), step, rtol=1e-6)
    for name, stats in summary["channels"].items():  # the summary describes the stored data
        x = result.channel(name)
        assert np.all(np.isfinite(x)), name
        assert stats["mean"] == pytest.approx(float(np.mean(x)), rel=1e-12, abs=1e-12), name
        assert stats["max"] == pytest.approx(float(np.max(x)), rel=1e-12, abs=1e-12), name


@pytest.mark.parametrize("path", CASE_FILES, ids=lambda p: p.stem)
def test_every_model_gives_the_same_channel_names(runs, path):
    names = {}
    for model in MODELS:
        _, folder, _ = runs[path.stem, model]
        names[model] = set(json.loads((folder / "summary.json").read_text(encoding="utf-8"))["channels"])
    first = names[MODELS[0]]
    assert len(MODELS) >= 2
    for model in MODELS[1:]:
        if model not in SECTION_MODELS:
            # section stresses come from the shaft's elastic forces (builders/sections.py):
            # the rigid and torsional models write none
            assert not {n for n in names[model] if n.startswith("section/")}
            names[model] |= {n for n in first if n.startswith("section/")}
        if model == "torsional":
            # builders/torsional.py: bearing channels only where the shaft is statically
            # determinate (two bearings, no tilt stiffness); and its bearings stay on rigid
            # ground (builders/assembly.py case_supports): no housing/ channels; every other
            # channel the same
            assert not {n for n in names[model] if n.startswith("housing/")}
            others = {n for n in first if not n.startswith(("bearing/", "housing/"))}
            assert {n for n in names[model] if not n.startswith("bearing/")} == others
            assert {n for n in names[model] if n.startswith("bearing/")} <= first
            continue
        assert names[model] == first, f"{model} vs {MODELS[0]}: {names[model] ^ first}"


@pytest.mark.parametrize("model", MODELS)
def test_three_speed_output_runs_at_third_gear_ratio(runs, model):
    """Mean output / input speed over the loaded window = (z_in / z_cm)(z_3p / z_3w)
    = (15/32)(27/20) = 0.63281, and counter / input = −15/32 (measured
    over 25–30 ms: output −0.037 % rigid / −0.032 % equivalent, counter −0.008 % /
    −0.014 %; the steady value is exact up to vibration)."""
    _, folder, _ = runs[BOX.stem, model]
    case = load_case(BOX)
    z = lambda g: case.gearbox.gear(g).teeth  # noqa: E731
    counter_ratio = -z("input_drive") / z("counter_driven")
    third_ratio = z("input_drive") / z("counter_driven") * z("third_pinion") / z("third_wheel")
    assert third_ratio == pytest.approx(15 / 32 * 27 / 20, rel=1e-12)
    w = load_result(folder).window(*RATIO_WINDOW)
    w_in = np.mean(w.channel("shaft/input/speed"))
    # prescribed 1500 rpm. The torsional model's input shaft still rings after the 20 ms
    # load ramp (±0.2 %: no lateral paths damp its torsion): its 5 ms mean is 1.43e-4 off
    # (measured; 9e-6 over 40–60 ms)
    assert w_in == pytest.approx(1500.0 * 2 * math.pi / 60, rel=3e-4 if model == "torsional" else 1e-4)
    # ~4x the measured errors (output −0.037 %, counter −0.014 %)
    assert np.mean(w.channel("shaft/output/speed")) / w_in == pytest.approx(third_ratio, rel=1.5e-3)
    assert np.mean(w.channel("gear/third_wheel/speed")) / w_in == pytest.approx(third_ratio, rel=1.5e-3)
    assert np.mean(w.channel("shaft/counter/speed")) / w_in == pytest.approx(counter_ratio, rel=6e-4)


@pytest.mark.parametrize("model", MODELS)
def test_rattle_pair_input_follows_the_engine(runs, model):
    """Speed mode: θ̇(t) = Ω − a/(nΩ) cos(nΩt) (1500 rpm, a = 1000 rad/s², n = 2)
    is prescribed at the input shaft's front station. Rigid model: the pinion is that
    node, so every sample matches to 1e-5 Ω (measured 1.3e-6). Equivalent: the pinion
    station twists against it (impacts ring the 20 mm shaft; RMS 0.15 % of Ω), so the
    window mean must match to 1e-3 Ω (measured 3e-5)."""
    _, folder, _ = runs[PAIR.stem, model]
    engine = load_case(PAIR).manoeuvre.engine
    r = load_result(folder)
    t = r.time
    omega, n, a = engine.mean_speed, engine.order, engine.acceleration_amplitude
    assert a > 0.0
    prescribed = omega - a / (n * omega) * np.cos(n * omega * t)
    speed = r.channel("gear/pinion/speed")
    if model == "rigid":
        assert np.max(np.abs(speed - prescribed)) <= 1e-5 * omega
    else:
        assert abs(np.mean(speed - prescribed)) <= 1e-3 * omega


# ----------------------------------------------------------------------------- broken files
def _edit(text: str, old: str, new: str) -> str:
    assert text.count(old) >= 1, f"the shipped case changed: {old!r} not found"
    return text.replace(old, new, 1)


BROKEN = {
    # variant: (old, new, field in the message, reason fragment)
    "teeth_not_integer": ("teeth = 15\n", "teeth = 15.5\n", "gear[0] (input_drive).teeth", "expected an integer"),
    "key_typo": ("face_width_mm = 20.0", "face_widht_mm = 20.0", "gear[0] (input_drive).face_widht_mm",
                 "did you mean 'face_width_mm'"),
    "negative_backlash": ("backlash_mm = 0.1", "backlash_mm = -0.1", "mesh[0] (constant).backlash_mm", "must be ≥ 0"),
    "unknown_gear": ('gears = ["third_pinion", "third_wheel"]', 'gears = ["third_pinion", "thrid_wheel"]',
                     "mesh[1] (third).gears[1]", "unknown gear 'thrid_wheel'"),
    "centre_distance": ("position_mm = [0.0, -80.490]", "position_mm = [0.0, -81.490]",
                        "mesh[0] (constant).gears", "centre distance"),
    "not_toml": ("[solver]", "[solver", "<toml>", "not valid TOML"),
}


@pytest.mark.parametrize("variant", sorted(BROKEN))
def test_validate_rejects_broken_copy(variant, tmp_path, capsys):
    old, new, field, reason = BROKEN[variant]
    broken = tmp_path / f"{variant}.toml"
    broken.write_text(_edit(BOX.read_text(encoding="utf-8"), old, new), encoding="utf-8")
    assert cli.main(["validate", str(broken)]) == 2
    err = capsys.readouterr().err
    assert str(broken) in err, err
    assert field in err, err
    assert reason in err, err


def test_run_rejects_broken_copy(tmp_path, capsys):
    old, new, field, reason = BROKEN["negative_backlash"]
    broken = tmp_path / "broken.toml"
    broken.write_text(_edit(BOX.read_text(encoding="utf-8"), old, new), encoding="utf-8")
    out = tmp_path / "out"
    assert cli.main(["run", str(broken), "--end-time", "0.001", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(broken) in err and field in err and reason in err
    assert not out.exists(), "nothing runs before the whole file is valid"
