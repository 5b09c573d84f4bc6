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
