"""flexgear sweep on a LocalCluster: the rows, a diverging point, --resume, the table
against single runs, and the rattle physics across the sweep.

The study is the single pair (cases/single_pair_rattle.toml, torsional model) at three
excitation levels chosen by the rattle ratio RR = J (r_b,drive / r_b,loose) a / T_drag
(flexgear.physics.rattle; Brosey et al. 1986): RR = 0.25 (below the onset: the wheel
settles onto its flank and stays there), RR = 3 and RR = 17.5 (the shipped 1000 rad/s²), at
two backlash values.

Below the onset the start matters: the wheel starts in mid-backlash and falls onto its
flank. At RR = 0.1 and 0.25 it comes to rest there (measured, both backlash values). At
RR = 0.5 (nominal backlash) and 0.8 (both) it does not: it keeps one impact per
excitation period (50 /s) — a periodic impact orbit that coexists with resting contact
below RR = 1, as the period-1 orbits of a ball bouncing on a vibrating table exist below
one g (Holmes, "The dynamics of repeated impacts with a sinusoidally vibrating table",
1982). RR > 1 is where resting contact is lost, not where every rattle stops.
"""
import json
import sys
from functools import lru_cache
from pathlib import Path

import cloudpickle
import numpy as np
import pandas as pd
import pytest

from flexgear.model.case import load_case
from flexgear.physics.rattle import rattle_ratio
from flexgear.study.execute import sweep
from flexgear.study.point import METRICS, metrics_rows
from flexgear.study.spec import loads_study

ROOT = Path(__file__).resolve().parents[2]
PAIR = ROOT / "cases" / "single_pair_rattle.toml"
END, SETTLE = 0.6, 0.4  # s: the wheel settles onto its flank (at RR = 0.25 it still bounces at 0.3 s), then 10 periods of 50 Hz

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module


def onset_acceleration() -> float:
    """The input acceleration amplitude [rad/s²] at which RR = 1 for the shipped pair
    (the rattling body: the wheel and its free output shaft)."""
    from flexgear.builders.registry import get_builder
    case = load_case(PAIR)
    built = get_builder("equivalent").build(case)
    J = built.handles.node_inertia[built.handles.gear_node["wheel"]].polar_inertia
    g = case.gearbox
    rb_p, rb_w = g.gear("pinion").geometry.base_radius, g.gear("wheel").geometry.base_radius
    return 1.0 / rattle_ratio(J, rb_p, rb_w, 1.0, case.manoeuvre.drags[0].constant)


def study_text(levels) -> str:
    return (f'[study]\nname = "pair_sweep"\ncase = "{PAIR}"\nmodels = ["torsional"]\nend_time_s = {END}\n'
            f'settle_time_s = {SETTLE}\n'
            '[[axis]]\nname = "excitation_rad_s2"\nfield = "engine.acceleration_amplitude_rad_s2"\n'
            f'values = [{", ".join(repr(float(v)) for v in levels)}]\n'
            '[[axis]]\nname = "backlash"\nvariants.nominal = { "mesh[pair].backlash_mm" = 0.106 }\n'
            'variants.max = { "mesh[pair].backlash_mm" = 0.180 }\n')


@lru_cache(maxsize=None)
def levels():
    a1 = onset_acceleration()
    return (0.25 * a1, 3.0 * a1, 1000.0)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    study = loads_study(study_text(levels()), source=out / "pair_sweep.toml")
    table = sweep(study, out, workers=2, progress=False)
    return study, out, table


def test_the_onset_level_is_the_rattle_ratio():
    """RR of the shipped case (1000 rad/s²) is 17.46 (tests/builders/test_rattle.py):
    the onset is 1000 / 17.46 rad/s²."""
    assert 1000.0 / onset_acceleration() == pytest.approx(17.46, abs=0.01)


def test_six_points_give_one_row_each_with_their_axes(swept):
    study, out, table = swept
    assert len(table) == 6 and list(table["point"]) == list(range(6))
    assert list(table["backlash"]) == ["nominal", "max"] * 3
    assert np.allclose(table["excitation_rad_s2"], np.repeat(levels(), 2))
    assert set(table["mesh"]) == {"pair"} and set(table["gear"]) == {"wheel"}
    assert (table["status"] == "completed").all()
    for name in ("study.parquet", "study.csv", "report.md", "study.json"):
        assert (out / name).is_file()
    assert pd.read_parquet(out / "study.parquet").equals(table)
    csv = pd.read_csv(out / "study.csv")
    assert np.allclose(csv["rattle_index_Nm"], table["rattle_index_Nm"], rtol=1e-12, atol=0)
    for key in table["key"]:
        summary = json.loads((out / "points" / key / "summary.json").read_text())
        assert summary["status"] == "completed" and summary["key"] == key


def test_the_table_matches_single_runs(swept):
    """Each row equals the metrics of the same point run on its own (fg.simulate in
    this process): the workers compute the same numbers."""
    import flexgear as fg
    study, out, table = swept
    for p in study.points():
        result = fg.simulate(p.case, model="torsional", end_time=END)
        (expected,) = metrics_rows(p.case, result, SETTLE)
        row = table.loc[table["point"] == p.index].iloc[0]
        for col in METRICS:
            assert row[col] == pytest.approx(expected[col], rel=1e-9, abs=1e-12), (p.labels, col)


def test_rattle_is_zero_below_the_onset_and_does_not_fall_with_excitation(swept):
    """Below RR = 1 (0.25) the drag keeps the wheel on its flank: no impact, no rattle index.
    Above, impacts per second and rattle index do not fall as the excitation grows."""
    _, _, table = swept
    for backlash, rows in table.groupby("backlash"):
        rows = rows.sort_values("excitation_rad_s2")
        impacts, ri = rows["impacts_per_s"].to_numpy(), rows["rattle_index_Nm"].to_numpy()
        assert impacts[0] == 0.0 and ri[0] == 0.0, backlash
        assert rows["contact_fraction"].iloc[0] == 1.0
        assert impacts[1] > 0.0 and ri[1] > 0.0
        assert np.all(np.diff(impacts) >= 0.0) and np.all(np.diff(ri) >= 0.0), (backlash, impacts, ri)


def test_resume_runs_nothing_then_only_the_missing_point(swept):
    study, out, table = swept
    before = {k: (out / "points" / k / "summary.json").stat().st_mtime_ns for k in table["key"]}
    again = sweep(study, out, workers=2, resume=True, progress=False, report=False)
    assert json.loads((out / "study.json").read_text())["ran"] == 0
    assert {k: (out / "points" / k / "summary.json").stat().st_mtime_ns for k in table["key"]} == before
    pd.testing.assert_frame_equal(again, table)
    missing = table["key"].iloc[3]
    (out / "points" / missing / "summary.json").unlink()
    third = sweep(study, out, workers=2, resume=True, progress=False, report=False)
    meta = json.loads((out / "study.json").read_text())
    assert meta["ran"] == 1 and meta["done"] == 6
    changed = [k for k in table["key"] if (out / "points" / k / "summary.json").stat().st_mtime_ns != before[k]]
    assert changed == [missing]
    cols = ["point", "key", *METRICS]
    pd.testing.assert_frame_equal(third[cols], table[cols])


def diverge_at_the_second_level(payload):
    """run_point, except that the solver of the points at the second excitation level
    fails at 80 % of the end time (as a diverging run does: SimulationError with the samples so far)."""
    import flexgear.simulation.runner as runner
    from flexgear.errors import SimulationError
    from flexgear.results.result import Result
    from flexgear.study.point import run_point
    if payload["case_data"]["engine"]["acceleration_amplitude_rad_s2"] != levels()[1]:
        return run_point(payload)
    real = runner.run

    def failing(built, solver, end_time=None, **kw):
        r = real(built, solver, end_time=0.8 * end_time, **kw)
        partial = Result(model=r.model, time=r.time, channels=r.channels, units=r.units,
                         info={**r.info, "status": "diverged: Newton did not converge (forced by the test)"})
        raise SimulationError("forced divergence", partial=partial)
    runner.run = failing
    try:
        return run_point(payload)
    finally:
        runner.run = real


def test_a_diverging_point_is_recorded_and_the_others_complete(tmp_path):
    study = loads_study(study_text(levels()), source=tmp_path / "pair_sweep.toml")
    table = sweep(study, tmp_path, workers=2, progress=False, point_function=diverge_at_the_second_level,
                  report=False)
    bad = table["excitation_rad_s2"] == levels()[1]
    assert bad.sum() == 2
    assert table.loc[bad, "status"].str.startswith("diverged: Newton did not converge").all()
    assert (table.loc[~bad, "status"] == "completed").all()
    # the diverged points keep the metrics of what they computed (after the settle time, to 0.8 END)
    assert table.loc[bad, "impacts_per_s"].notna().all()
    # resume does not run a diverged point again (it would diverge again)
    sweep(study, tmp_path, workers=2, resume=True, progress=False, report=False)
    assert json.loads((tmp_path / "study.json").read_text())["ran"] == 0


def test_an_existing_cluster_by_its_address_gives_the_same_rows(swept, tmp_path):
    """--scheduler: the points of a running cluster (here a LocalCluster started apart)
    are the same numbers as the study's own local cluster gave."""
    from distributed import LocalCluster
    study, _, table = swept
    points = study.points()[4:6]
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        rows = sweep(study, tmp_path, scheduler=cluster.scheduler_address, progress=False, report=False,
                     points=points)
    cols = ["point", "key", *METRICS]
    pd.testing.assert_frame_equal(rows[cols].reset_index(drop=True),
                                  table[table["point"].isin([4, 5])][cols].reset_index(drop=True))


def test_a_row_equals_flexgear_run_of_the_same_point(swept, tmp_path):
    """The point written out as a case file and run by `flexgear run` gives the row's
    numbers (result.h5 read back; the same pipeline, another process layout)."""
    import tomli_w

    import flexgear as fg
    from flexgear.cli import main
    study, _, table = swept
    p = study.points()[3]
    case_file = tmp_path / "point.toml"
    case_file.write_bytes(tomli_w.dumps(p.case_data).encode())
    assert main(["run", str(case_file), "--model", "torsional", "--end-time", str(END), "--out",
                 str(tmp_path / "run"), "--quiet"]) == 0
    result = fg.load_result(tmp_path / "run" / "torsional")
    (expected,) = metrics_rows(fg.load_case(case_file), result, SETTLE)
    row = table.loc[table["point"] == p.index].iloc[0]
    for col in METRICS:
        assert row[col] == pytest.approx(expected[col], rel=1e-9, abs=1e-12), col
