"""Ctrl-C during `flexgear sweep` keeps every finished point (exit 130), and `--resume`
runs only the rest."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
PAIR = ROOT / "cases" / "single_pair_rattle.toml"


def test_ctrl_c_keeps_the_finished_points_and_resume_runs_the_rest(tmp_path):
    # 3 s per point (~1 s of wall each): on a loaded host the sweep's main process can
    # lag its worker, and with 1 s points all six had finished before the first
    # summary was seen (the interrupt then came too late: exit 0)
    study = tmp_path / "pair_study.toml"
    study.write_text(f'[study]\nname = "pair"\ncase = "{PAIR}"\nend_time_s = 3.0\nsettle_time_s = 0.1\n'
                     '[[axis]]\nname = "speed_rpm"\nfield = "engine.mean_speed_rpm"\n'
                     'values = [1500.0, 1750.0, 2000.0, 2250.0, 2500.0, 2750.0]\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "flexgear.cli", "sweep", str(study), "--out", str(out), "--workers", "1", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    deadline = time.monotonic() + 120
    while not list(out.glob("points/*/summary.json")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, (stdout, stderr)
    assert "interrupted" in stderr
    done = sorted(p.parent.name for p in out.glob("points/*/summary.json"))
    assert 1 <= len(done) < 6
    kept = pd.read_parquet(out / "study.parquet")
    assert sorted(kept["key"]) == done and (kept["status"] == "completed").all()
    meta = json.loads((out / "study.json").read_text())
    assert meta["done"] == len(done) and meta["points"] == 6
    again = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    meta = json.loads((out / "study.json").read_text())
    assert meta["ran"] == 6 - len(done) and meta["done"] == 6
    table = pd.read_parquet(out / "study.parquet")
    assert len(table) == 6 and (table["status"] == "completed").all()
    # the points finished before the interrupt are the same rows, not run again
    pd.testing.assert_frame_equal(table[table["key"].isin(done)].reset_index(drop=True), kept)
