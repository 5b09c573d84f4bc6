"""flexgear fatigue on a result with a known section stress: the life is the hand value
of Miner's rule on the Shigley estimate of the S-N curve."""
import json
import math

import numpy as np
import pytest

from flexgear import cli
from flexgear.analysis.fatigue import SNCurve
from flexgear.results.result import Result, save_result


def _result(tmp_path, amplitude, mean=0.0, cycles=200, period=0.01):
    t = np.arange(0.0, cycles * period + 1e-12, period / 100)
    stress = mean + amplitude * np.cos(2 * np.pi * t / period)
    ch = {"section/root/von_mises": stress, "section/root/shear_stress": 0.5 * stress}
    r = Result(model="equivalent", time=t, channels=ch, units={k: "Pa" for k in ch}, info={"status": "completed"})
    save_result(r, tmp_path / "equivalent")
    return tmp_path / "equivalent", t[-1] - t[0]


def test_life_of_a_constant_amplitude_history(tmp_path, capsys):
    """600 MPa amplitude, zero mean, 200 cycles in 2 s, S_ut = 1000 MPa: N from the
    estimate N = 10³ (S / 900 MPa)^(−k), k = 3 / log10(900 / 500); life = 2 s / (200 / N)."""
    folder, duration = _result(tmp_path, 600e6)
    assert cli.main(["fatigue", str(folder), "--section", "root", "--ultimate-MPa", "1000", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    k = 3.0 / math.log10(900.0 / 500.0)
    n = 1e3 * (600.0 / 900.0) ** (-k)
    assert out["cycles"] == pytest.approx(200.0, abs=0.5)
    assert out["damage"] == pytest.approx(200.0 / n, rel=5e-3)
    assert out["life_s"] == pytest.approx(duration * n / 200.0, rel=5e-3)
    assert json.loads((folder / "fatigue_root.json").read_text())["damage"] == out["damage"]
    assert SNCurve.from_ultimate(1000e6).cycles_to_failure(600e6) == pytest.approx(n, rel=1e-12)


def test_below_the_endurance_limit_the_life_is_infinite(tmp_path, capsys):
    folder, _ = _result(tmp_path, 400e6)
    assert cli.main(["fatigue", str(folder), "--section", "root", "--ultimate-MPa", "1000", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["damage"] == 0.0 and math.isinf(out["life_s"])


def test_bad_section_and_strength_are_exit_2(tmp_path, capsys):
    folder, _ = _result(tmp_path, 600e6)
    assert cli.main(["fatigue", str(folder), "--section", "shoulder", "--ultimate-MPa", "1000"]) == 2
    assert "--section" in capsys.readouterr().err
    assert cli.main(["fatigue", str(folder), "--section", "root", "--ultimate-MPa", "-5"]) == 2
    assert "tensile strength must be > 0" in capsys.readouterr().err


def _two_block_result(tmp_path, info):
    """0 … 1 s at 600 MPa amplitude, 1 … 2 s at 700 MPa (100 cycles each), the vehicle
    at a constant 50 rad/s."""
    period = 0.01
    t = np.arange(0.0, 2.0 + 1e-12, period / 100)
    amp = np.where(t < 1.0 - 1e-12, 600e6, 700e6)
    stress = amp * np.cos(2 * np.pi * t / period)
    ch = {"section/root/von_mises": stress, "vehicle/speed": np.full_like(t, 50.0)}
    r = Result(model="equivalent", time=t, channels=ch, units={"section/root/von_mises": "Pa", "vehicle/speed": "rad/s"},
               info={"status": "completed", **info})
    save_result(r, tmp_path / "equivalent")
    return tmp_path / "equivalent"


_INFO = {"sections": {"root": {"tensile_strength_Pa": 1000e6}},
         "duty": {"shifts": [{"time_s": 0.0, "engaged": ["first"]}, {"time_s": 1.0, "engaged": ["second"]}],
                  "wheel_radius_m": 0.3}}


def test_damage_per_load_block_and_life_in_km_from_the_case(tmp_path, capsys):
    """Blocks from the shift events, the strength from the material, the distance from
    the wheel radius. The ranges never shrink, so ASTM E1049-85 counts every reversal
    as a half cycle: 199 halves of 600 MPa and the half from −600 to +700 MPa (amplitude
    650, mean 50 MPa: Goodman 650 / 0.95) begin in the first block, 200 halves of
    700 MPa in the second. The distance r ω T = 0.3 · 50 · 2 = 30 m, the life 30 m / D."""
    folder = _two_block_result(tmp_path, _INFO)
    assert cli.main(["fatigue", str(folder), "--section", "root", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    curve = SNCurve.from_ultimate(1000e6)
    d1 = 99.5 / curve.cycles_to_failure(600e6) + 0.5 / curve.cycles_to_failure(650e6 / 0.95)
    d2 = 100 / curve.cycles_to_failure(700e6)
    blocks = {b["block"]: b for b in out["blocks"]}
    assert list(blocks) == ["first", "second"]
    assert blocks["first"]["damage"] == pytest.approx(d1, rel=1e-9)
    assert blocks["second"]["damage"] == pytest.approx(d2, rel=1e-9)
    assert blocks["first"]["share"] + blocks["second"]["share"] == pytest.approx(1.0, abs=1e-12)
    assert out["ultimate_Pa"] == 1000e6
    assert out["distance_m"] == pytest.approx(30.0, rel=1e-9)
    assert out["km"] == pytest.approx(30.0 / out["damage"] / 1000.0, rel=1e-12)


def test_haibach_below_the_knee(tmp_path, capsys):
    """400 MPa < S_e = 500 MPa: no damage with the knee, and with Haibach's slope
    k₂ = 2k − 1 the damage 200 / (10⁶ (400/500)^−k₂)."""
    folder, _ = _result(tmp_path, 400e6)
    assert cli.main(["fatigue", str(folder), "--section", "root", "--ultimate-MPa", "1000", "--below-knee", "haibach",
                     "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    k = 3.0 / math.log10(900.0 / 500.0)
    assert out["damage"] == pytest.approx(200.0 / (1e6 * (400.0 / 500.0) ** (-(2 * k - 1))), rel=5e-3)


def test_without_a_strength_the_error_says_where_to_give_it(tmp_path, capsys):
    folder, _ = _result(tmp_path, 600e6)
    assert cli.main(["fatigue", str(folder), "--section", "root"]) == 2
    assert "tensile_strength_MPa" in capsys.readouterr().err


def test_the_run_summary_holds_each_sections_life(tmp_path):
    """flexgear run writes the life of every [[section]] into summary.json: the hand
    value of Miner's rule of the test above for a 600 MPa history, none for a section
    whose material has no tensile strength."""
    from flexgear.analysis.section_fatigue import section_lives
    t = np.arange(0.0, 2.0 + 1e-12, 1e-4)
    stress = 600e6 * np.cos(2 * np.pi * t / 0.01)
    ch = {"section/root/von_mises": stress, "section/weak/von_mises": stress}
    info = {"sections": {"root": {"tensile_strength_Pa": 1000e6}, "weak": {"tensile_strength_Pa": None}}}
    r = Result(model="equivalent", time=t, channels=ch, units={k: "Pa" for k in ch}, info=info)
    lives = section_lives(r)
    k = 3.0 / math.log10(900.0 / 500.0)
    assert lives["root"]["damage"] == pytest.approx(200.0 / (1e3 * (600.0 / 900.0) ** (-k)), rel=5e-3)
    assert "tensile_strength_MPa" in lives["weak"]["skipped"]
