"""cases/six_speed_transaxle.toml: the six-speed FF transaxle of seeds 000/001 in 3rd gear.

The case validates; its tooth counts reproduce seed 001 Table 2 (individual ratios of
gears 1–6 and of the final drives GFD1/GFD2, and the total ratios) within 1 %; the
layout is the one the seed's total ratios imply (1st–4th and GFD1 on output shaft 1,
5th–6th and GFD2 on output shaft 2, one ring gear). A 0.1 s run of the equivalent model
(engine in speed mode at 1500 rpm with the 2nd-order 1000 rad/s² fluctuation of seed
001, load ramped over 20 ms on the differential) gives, in steady running 0.06–0.1 s
(two full excitation periods of 50 Hz):

- input speed / differential speed = (z_3w / z_3d)(z_ring / z_fd1) within 1 %
  (measured 1e-6);
- mean engine torque x that ratio = load torque within 1 % (measured +0.2 %: the drag
  torques of seed 001 Table 1 on the idling gears take ~55 W of the 23.6 kW);
- 3rd gear and the GFD1 final drive carry the torque (in contact at every sample),
  while the unengaged pairs 1st, 2nd, 4th, 5th, 6th and the idle GFD2 rattle: their
  normal force is zero for most samples (measured 86–97 %) with repeated impacts.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from flexgear import cli
from flexgear.builders.registry import get_builder
from flexgear.model.case import load_case
from flexgear.simulation.runner import run

from six_speed_layout import FINAL_DRIVE, OUTPUT_SHAFT, SPEED_PAIRS, tooth_ratio  # tests/six_speed_layout.py

CASE_FILE = Path(__file__).resolve().parents[1] / "cases" / "six_speed_transaxle.toml"
END_TIME = 0.1  # s
STEADY = (0.06, 0.1)  # s: after the 20 ms load ramp and its transient

# seed 001 Table 2: mesh -> (normal module [mm], individual ratio, total ratio,
# pressure angle [deg], nominal backlash [mm]); Table 1: damping [N·s/m], drag factor
SEED = {
    "first": (2.037, 3.93, 17.08, 21.0, 0.106, 5240.0, 0.0354),
    "second": (2.788, 2.16, 9.39, 23.0, 0.097, 589.0, 0.0519),
    "third": (2.330, 1.34, 5.83, 21.0, 0.088, 1551.0, 0.0743),
    "fourth": (2.150, 0.92, 4.00, 21.0, 0.089, 913.0, 0.1014),
    "fifth": (2.150, 0.86, 3.08, 22.0, 0.081, 486.5, 0.1070),
    "sixth": (2.150, 0.736, 2.63, 21.0, 0.085, 913.0, 0.1230),
    "fd1": (3.325, 4.35, None, 21.0, 0.132, 1350.0, 0.1016),
    "fd2": (3.325, 3.58, None, 21.0, 0.137, 1661.0, 0.1010),
}
IDLE_PAIRS = ("first", "second", "fourth", "fifth", "sixth", "fd2")  # no torque in 3rd


@pytest.fixture(scope="module")
def case():
    return load_case(CASE_FILE)


def _overall_third(case):
    return tooth_ratio(case, "third") * tooth_ratio(case, "fd1")


def test_case_validates(capsys):
    assert cli.main(["validate", str(CASE_FILE)]) == 0
    out = capsys.readouterr()
    assert "ok" in out.out and out.err == ""


@pytest.mark.parametrize("mesh", list(SEED))
def test_tooth_counts_give_the_seed_ratios(case, mesh):
    """Tooth-count ratio z_wheel / z_pinion vs seed 001 Table 2 within 1 %, and for the
    speed gears the total ratio (individual x final drive) too; module, pressure angle,
    nominal backlash (Table 2) and mesh damping (Table 1) are the seed's."""
    module, ratio, total, alpha, backlash, damping, _ = SEED[mesh]
    assert tooth_ratio(case, mesh) == pytest.approx(ratio, rel=0.01)
    if total is not None:
        assert tooth_ratio(case, mesh) * tooth_ratio(case, FINAL_DRIVE[mesh]) == pytest.approx(total, rel=0.01)
    m = case.gearbox.mesh(mesh)
    for g in (case.gearbox.gear(m.pinion), case.gearbox.gear(m.wheel)):
        assert g.normal_module == pytest.approx(module * 1e-3, rel=1e-12)
        assert math.degrees(g.normal_pressure_angle) == pytest.approx(alpha, rel=1e-12)
    assert m.backlash == pytest.approx(backlash * 1e-3, rel=1e-12)
    assert m.damping == pytest.approx(damping, rel=1e-12)


def test_layout(case):
    """Six fixed drive gears on the input; the loose wheels of 1st–4th with the GFD1
    pinion on output 1, of 5th–6th with the GFD2 pinion on output 2; one ring gear on
    the differential meshing with both pinions; synchronizers 1-2, 3-4, 5-6; drag
    factors of seed 001 Table 1; 3rd engaged from t = 0 for the whole run; load =
    150 N·m at the input x the 3rd-gear ratio."""
    gb = case.gearbox
    for pair in SPEED_PAIRS:
        m = gb.mesh(pair)
        drive, wheel = gb.gear(m.pinion), gb.gear(m.wheel)
        assert drive.shaft == "input" and drive.mount == "fixed"
        assert wheel.mount == "loose"
        fd = gb.mesh(FINAL_DRIVE[pair])
        assert wheel.shaft == gb.gear(fd.pinion).shaft == OUTPUT_SHAFT[FINAL_DRIVE[pair]]
    assert gb.mesh("fd1").wheel == gb.mesh("fd2").wheel == "ring"
    assert gb.gear("ring").shaft == "diff"
    syncs = {s.name: set(s.gears) for s in gb.synchronizers}
    assert syncs == {"sync_12": {"first_wheel", "second_wheel"}, "sync_34": {"third_wheel", "fourth_wheel"},
                     "sync_56": {"fifth_wheel", "sixth_wheel"}}
    drags = {d.gear: d.constant for d in case.manoeuvre.drags}
    for pair in SPEED_PAIRS:
        assert drags[gb.mesh(pair).wheel] == pytest.approx(SEED[pair][6], rel=1e-12)
    for fd in ("fd1", "fd2"):
        assert drags[gb.mesh(fd).pinion] == pytest.approx(SEED[fd][6], rel=1e-12)
    shifts = case.manoeuvre.shifts
    assert len(shifts) == 1 and shifts[0].time == 0.0 and shifts[0].engaged == ("third_wheel",)
    engine, load = case.manoeuvre.engine, case.manoeuvre.load
    assert engine.mode == "speed" and engine.order == 2 and engine.acceleration_amplitude == 1000.0
    assert load.shaft == "diff" and load.ramp_time > 0.0
    assert load.torque == pytest.approx(150.0 * _overall_third(case), rel=1e-5)


@pytest.fixture(scope="module")
def steady(case):
    built = get_builder("equivalent").build(case)
    result = run(built, case.solver, end_time=END_TIME, progress=False)
    assert result.info["status"] == "completed"
    assert result.time[-1] == pytest.approx(END_TIME, rel=1e-9)
    return result.window(*STEADY)


def test_speed_ratio_is_third_times_final_drive(case, steady):
    w_in = np.mean(steady.channel("shaft/input/speed"))
    w_diff = np.mean(steady.channel("shaft/diff/speed"))
    # tolerances ~4x the errors measured (equivalent model, 25 mm segments, 60-100 ms):
    # input -6.1e-5 (the 2nd-order ripple over a window of non-whole periods),
    # input / diff +9.0e-7 (numpy 2.4) and +1.19e-5 (numpy 1.26 / scipy 1.11: the idle
    # pairs' rattle is chaotic, so round-off moves the windowed mean), output 1 +2.4e-6 /
    # -4.0e-6 / +2.55e-5 (OPENBLAS_NUM_THREADS=1: another round-off), output 2 (through
    # the rattling GFD2) -4.0e-5 / -9.2e-5
    assert w_in == pytest.approx(case.manoeuvre.engine.mean_speed, rel=3e-4)  # 1500 rpm prescribed
    assert w_in / w_diff == pytest.approx(_overall_third(case), rel=5e-5)
    # output 1 turns with 3rd gear, output 2 with the ring through GFD2 (both reversed)
    w_out1 = np.mean(steady.channel("shaft/output1/speed"))
    w_out2 = np.mean(steady.channel("shaft/output2/speed"))
    assert w_out1 / w_in == pytest.approx(-1.0 / tooth_ratio(case, "third"), rel=1e-4)
    assert w_out2 / w_diff == pytest.approx(-tooth_ratio(case, "fd2"), rel=3e-4)


def test_engine_torque_times_ratio_is_the_load(case, steady):
    torque = np.mean(steady.channel("engine/torque"))
    assert torque > 0.0
    assert torque * _overall_third(case) == pytest.approx(case.manoeuvre.load.torque, rel=0.01)


def test_third_carries_the_torque(steady):
    for pair in ("third", "fd1"):
        n = steady.channel(f"mesh/{pair}/normal")
        assert np.all(n > 0.0), pair  # never leaves the drive flank
        assert np.mean(n) > 1000.0, pair


@pytest.mark.parametrize("pair", IDLE_PAIRS)
def test_unengaged_pairs_rattle(steady, pair):
    """Normal force zero (inside the backlash) for a clear fraction of the samples, with
    repeated contact onsets (impacts), and no mean torque compared with 3rd gear."""
    n = steady.channel(f"mesh/{pair}/normal")
    contact = np.abs(n) > 1e-9
    assert np.mean(~contact) > 0.3, f"{pair}: in the gap for only {np.mean(~contact):.0%} of the samples"
    onsets = int(np.sum(contact[1:] & ~contact[:-1]))
    assert onsets >= 5, f"{pair}: {onsets} impacts in {STEADY[1] - STEADY[0]:g} s"
    loaded = np.mean(steady.channel("mesh/third/normal"))
    assert abs(np.mean(n)) < 0.01 * loaded
