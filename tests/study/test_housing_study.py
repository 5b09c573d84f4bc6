"""The housing's radiated-noise columns, figure and report section of a study
(flexgear.study.housing, flexgear.study.housing_report).

1. A rigid box housing translating along x at v(t) = V sin(2π f t) after the settle
   time (and 10 V before it, a start-up the columns must leave out): its ERP is
   ρ c A⊥ v² (A⊥ = the two x faces, the other faces slide in their planes), so over
   whole periods the mean ERP is ρ c A⊥ V² / 2 and the band sum equals it (Parseval,
   a bin-centred sine); the mean-square surface velocity is A⊥ V² / (2 A).
2. A point of the box case of tests/housing/test_box_case.py run by the study's point
   function equals the same run's settled-window bands computed directly with
   flexgear.analysis.acoustics (reduced_surface_power with t0 = settle time).
3. A 2 speeds × 2 excitation levels study of that case end to end: the table and
   housing.csv carry the columns, one row per point (the loaded pair has no rattling
   pair), the figure's lines hold the table's levels, report.md has the section, and
   the level rises with the excitation level at both speeds (the bearing forces'
   ripple grows with the acceleration amplitude: measured +10.3 and +10.6 dB for ×3.5).
"""
import math
import sys
import tomllib
from pathlib import Path
from types import SimpleNamespace

import cloudpickle
import numpy as np
import pytest

from flexgear.analysis.acoustics import RHO_C_AIR, V_REF, W_REF
from flexgear.builders.base import RecordedStates
from flexgear.builders.parts.housing_support import HousingSupport, rigid_housing, rigid_surface
from flexgear.study.housing import (BANDS_KEY, HOUSING_COLUMNS, SETTLED_KEY, add_settled_bands,
                                    housing_metrics)

cloudpickle.register_pickle_by_value(sys.modules[__name__])

SIZE = (0.4, 0.3, 0.2)   # box edges along x, y, z [m]
V, F, DT = 2e-3, 250.0, 1e-4   # amplitude [m/s], frequency [Hz], sample spacing [s]
SETTLE, N_END = 0.01, 499      # settle time [s]; samples 0 … 499: 400 after it, 10 periods


def _translating_box(settle_index: int = 100):
    """(built, states): a rigid box housing on one mount, its centre translating along
    x (start-up 10 V, then V), as a built model's channels and summaries see it."""
    a, b, c = SIZE
    faces = [((a / 2, 0, 0), (1, 0, 0), b * c), ((-a / 2, 0, 0), (-1, 0, 0), b * c),
             ((0, b / 2, 0), (0, 1, 0), a * c), ((0, -b / 2, 0), (0, -1, 0), a * c),
             ((0, 0, c / 2), (0, 0, 1), a * b), ((0, 0, -c / 2), (0, 0, -1), a * b)]
    centre = np.zeros(3)
    surface = rigid_surface(centre, [p for p, _, _ in faces], [n for _, n, _ in faces])
    k6 = np.eye(6) * 1e6
    red = rigid_housing(10.0, (0.1, 0.1, 0.1), centre, {}, {"m": (0.0, 0.0, -c / 2)}, mounts={"m": (k6, 0 * k6)},
                        surface=surface, areas=np.array([f[2] for f in faces]))
    support = HousingSupport(red)
    support.bind([7])  # as if connected to a system: the recorded states of node 7 are the housing's
    t = DT * np.arange(N_END + 1)
    vx = V * np.sin(2 * np.pi * F * t) * np.where(np.arange(t.size) < settle_index, 10.0, 1.0)
    v = np.zeros((t.size, 6))
    v[:, 0] = vx
    states = RecordedStates(time=t, q={7: np.zeros_like(v)}, v={7: v})
    built = SimpleNamespace(model="rigid", channels=support.channels(), summaries=support.summaries(), info={})
    return built, states


def _result(built, states):
    from flexgear.simulation.runner import _result as runner_result
    return runner_result(built, states, 0.0, states.time.size, SimpleNamespace(step_size=DT), "completed")


def test_columns_of_a_translating_box_are_its_closed_form():
    """Measured: mean ERP and r.m.s. velocity within 2.2e-16 (relative) of the closed
    form, the sum levels within 1e-15 dB; the whole-run bands (the start-up in) lie
    13.2 dB higher and are not used."""
    built, states = _translating_box()
    assert add_settled_bands(built, SETTLE)
    r = _result(built, states)
    h = housing_metrics(r, SETTLE)
    a, b, c = SIZE
    a_perp, area = 2 * b * c, 2 * (a * b + b * c + a * c)
    erp = RHO_C_AIR * a_perp * V ** 2 / 2                     # ρ c A⊥ ⟨v²⟩_t
    ms = a_perp * V ** 2 / (2 * area)                          # area-weighted ⟨v_n²⟩
    assert set(h) == set(HOUSING_COLUMNS)
    print(f"\nrelative errors: mean ERP {h['mean_erp_W'] / erp - 1:.1e}, "
          f"v rms {h['surface_velocity_rms_m_s'] / math.sqrt(ms) - 1:.1e}; level errors: "
          f"ERP {h['erp_sum_dB'] - 10 * math.log10(erp / W_REF):.1e} dB, "
          f"velocity {h['velocity_sum_dB'] - 10 * math.log10(ms / V_REF ** 2):.1e} dB")
    assert h["mean_erp_W"] == pytest.approx(erp, rel=1e-12)
    assert h["surface_velocity_rms_m_s"] == pytest.approx(math.sqrt(ms), rel=1e-12)
    assert h["erp_sum_dB"] == pytest.approx(10 * math.log10(erp / W_REF), abs=1e-9)
    assert h["velocity_sum_dB"] == pytest.approx(10 * math.log10(ms / V_REF ** 2), abs=1e-9)
    # ERP_b = ρ c A ⟨v²⟩_b: the two sums differ by 10 log10(ρ c A v₀² / W₀)
    assert h["erp_sum_dB"] - h["velocity_sum_dB"] == pytest.approx(
        10 * math.log10(RHO_C_AIR * area * V_REF ** 2 / W_REF), abs=1e-9)
    settled, whole = r.info[SETTLED_KEY], r.info[BANDS_KEY]
    assert settled["t0_s"] == pytest.approx(SETTLE) and whole["t0_s"] == 0.0
    print(f"whole run {whole['erp_sum_dB']:.2f} dB, settled {settled['erp_sum_dB']:.2f} dB re 1 pW")
    assert whole["erp_sum_dB"] > h["erp_sum_dB"] + 10.0


def test_a_run_that_ends_before_the_settle_time_keeps_nan_columns():
    """A point that diverged before the settle time still has its housing columns (NaN),
    and a run without a housing surface has none."""
    built, states = _translating_box()
    add_settled_bands(built, 1.0)  # after the last sample (0.0499 s)
    r = _result(built, states)
    h = housing_metrics(r, 1.0)
    assert set(h) == set(HOUSING_COLUMNS) and all(math.isnan(v) for v in h.values())
    assert "error" in r.info[SETTLED_KEY]
    bare = SimpleNamespace(model="rigid", channels={}, summaries={}, info={})
    assert not add_settled_bands(bare, 0.0)
    assert housing_metrics(_result(bare, states), 0.0) is None


def test_the_other_axes_and_the_models_are_panels(tmp_path):
    """A table of 2 speeds × 2 excitations × 2 backlash variants × 2 models (levels
    made up, one per point, repeated on two pair rows): four panels, each with a line
    per excitation through its points' levels; a failed point is left out."""
    import itertools
    import pandas as pd
    from flexgear.study.housing_report import housing_curves, housing_figure, housing_figures, housing_roles
    rows = []
    grid = itertools.product(("torsional", "equivalent"), ("max", "min"), (1500.0, 3000.0), (400.0, 1400.0))
    for i, (model, backlash, rpm, acc) in enumerate(grid):
        level = 60.0 + rpm / 100.0 + acc / 100.0 + (5.0 if backlash == "max" else 0.0) \
            + (1.0 if model == "equivalent" else 0.0)
        for mesh in ("fifth", "sixth"):
            rows.append({"point": i, "key": f"k{i}", "model": model, "speed_rpm": rpm, "excitation_rad_s2": acc,
                         "backlash": backlash, "mesh": mesh, "gear": mesh + "_wheel", "velocity_sum_dB": level,
                         "erp_sum_dB": level - 40.0, "mean_erp_W": 1e-9, "surface_velocity_rms_m_s": 1e-5,
                         "status": "diverged: x" if i == 0 else "completed"})
    df = pd.DataFrame(rows)
    report = {"housing_x": "speed_rpm", "housing_lines": "excitation_rad_s2"}
    roles = housing_roles(df, report, ["speed_rpm", "excitation_rad_s2", "backlash"])
    assert roles["panels"] == ["backlash", "model"]
    curves = housing_curves(df, roles, {"backlash": "min", "model": "equivalent"})
    assert curves[400.0][0].tolist() == [1500.0, 3000.0]
    assert curves[400.0][1].tolist() == pytest.approx([60 + 15 + 4 + 1, 60 + 30 + 4 + 1])
    first = housing_curves(df, roles, {"backlash": "max", "model": "torsional"})   # point 0 failed
    assert first[400.0][0].tolist() == [3000.0] and first[1400.0][0].tolist() == [1500.0, 3000.0]
    fig = housing_figure(df, roles)
    shown = [a for a in fig.axes if a.get_visible()]
    assert len(shown) == 4 and all(len(a.lines) == 2 for a in shown)
    assert [p.name for p in housing_figures(df, report, roles["axes"], tmp_path)] == [
        "housing_sum_level_vs_speed_rpm.png"]


# --------------------------------------------------------------------------- #
# the box case (tests/housing/test_box_case.py) through the study runner
# --------------------------------------------------------------------------- #
pytest.importorskip("gmsh")
pytest.importorskip("exudyn")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "housing"))
from test_box_case import _text as _box_text  # noqa: E402

END, BOX_SETTLE = 0.07, 0.05   # the housing's start-up ringing has decayed 1000-fold by 50 ms
SPEEDS, EXCITATIONS = (3000.0, 4500.0), (400.0, 1400.0)


def _box_case_data() -> dict:
    data = tomllib.loads(_box_text())
    data["load"]["ramp_time_s"] = 0.01
    return data


def test_a_box_point_equals_the_acoustics_of_its_run():
    """The point's sum levels equal flexgear.analysis.acoustics on the same run's reduced
    housing velocities from the settle time on, and its mean ERP the channel's mean
    over the same samples (measured: identical, 0 dB and 0 relative; the mean ERP's
    level lies 1.6e-4 dB above the band sum, the mean velocity's share)."""
    from flexgear.analysis.acoustics import PowerSpectrum, band_levels, reduced_surface_power
    from flexgear.builders.registry import get_builder
    from flexgear.housing.from_case import box_housing_from_case
    from flexgear.model.case import case_from_data
    from flexgear.simulation.runner import run
    from flexgear.study.point import run_point
    data = _box_case_data()
    data["engine"]["acceleration_amplitude_rad_s2"] = 1000.0
    data["engine"]["mean_speed_rpm"] = 3000.0
    out = run_point({"case_data": data, "model": "equivalent", "end_time": END, "settle_time": BOX_SETTLE})
    assert out["status"] == "completed", out["error"]
    case = case_from_data(data)
    built = get_builder("equivalent").build(case)
    coordinates = built.handles.bearings["input_0"].coordinates   # the housing's reduced coordinates
    reduced = box_housing_from_case(case)                     # the same box (the reduction's cache)
    G, area = reduced.radiation_matrix(), float(np.sum(reduced.areas))
    direct = {}

    def acoustics(states):  # the settled window, straight from flexgear.analysis.acoustics
        p = reduced_surface_power(states.time, coordinates(states.v), G, t0=BOX_SETTLE)
        direct["erp"] = band_levels(PowerSpectrum(p.freq, RHO_C_AIR * p.power, p.df, p.n, p.window), W_REF)
        direct["vel"] = band_levels(PowerSpectrum(p.freq, p.power / area, p.df, p.n, p.window), V_REF ** 2)
        return {}
    built.summaries["direct"] = acoustics
    r = run(built, case.solver, end_time=END, progress=False)
    h = out["housing"]
    w = r.window(BOX_SETTLE, None)
    print(f"\n|Δ| ERP {abs(h['erp_sum_dB'] - direct['erp'].overall_level):.1e} dB, velocity "
          f"{abs(h['velocity_sum_dB'] - direct['vel'].overall_level):.1e} dB; mean ERP "
          f"{h['mean_erp_W'] / float(np.mean(w.channel('housing/erp'))) - 1:.1e}; 10 log10(mean ERP / W0) − sum "
          f"{10 * math.log10(h['mean_erp_W'] / W_REF) - h['erp_sum_dB']:.2e} dB")
    print(f"\npoint: ERP {h['erp_sum_dB']:.4f} dB re 1 pW, velocity {h['velocity_sum_dB']:.4f} dB re 1 nm/s; "
          f"direct: {direct['erp'].overall_level:.4f}, {direct['vel'].overall_level:.4f}")
    assert h["erp_sum_dB"] == pytest.approx(direct["erp"].overall_level, abs=1e-8)
    assert h["velocity_sum_dB"] == pytest.approx(direct["vel"].overall_level, abs=1e-8)
    assert h["mean_erp_W"] == pytest.approx(float(np.mean(w.channel("housing/erp"))), rel=1e-10)
    assert h["surface_velocity_rms_m_s"] == pytest.approx(
        math.sqrt(float(np.mean(w.channel("housing/surface_velocity_rms") ** 2))), rel=1e-10)
    # the housing on mounts has almost no mean velocity: the mean ERP is the band sum (+ the DC bin)
    assert 0.0 <= 10 * math.log10(h["mean_erp_W"] / W_REF) - h["erp_sum_dB"] <= 1e-3


def _study_text(report: str = "") -> str:
    return (f'[study]\nname = "box_noise"\ncase = "box.toml"\nmodels = ["equivalent"]\nend_time_s = {END}\n'
            f'settle_time_s = {BOX_SETTLE}\n[set]\n"load.ramp_time_s" = 0.01\n'
            f'[[axis]]\nname = "speed_rpm"\nfield = "engine.mean_speed_rpm"\nvalues = {list(SPEEDS)}\n'
            f'[[axis]]\nname = "excitation_rad_s2"\nfield = "engine.acceleration_amplitude_rad_s2"\n'
            f'values = {list(EXCITATIONS)}\n{report}')


@pytest.fixture(scope="module")
def box_study(tmp_path_factory):
    from flexgear.study.execute import sweep
    from flexgear.study.spec import loads_study
    folder = tmp_path_factory.mktemp("box_noise")
    (folder / "box.toml").write_text(_box_text())
    study = loads_study(_study_text(), source=folder / "box_noise_study.toml")
    table = sweep(study, folder / "run", workers=1, progress=False, keep_results=True)
    return table, folder / "run", study


def test_the_table_has_the_housing_columns_of_each_point(box_study):
    """One row per point (no rattling pair in the loaded pair), the columns equal what
    each point's kept result gives (housing_metrics of result.h5), housing.csv the same."""
    import pandas as pd
    from flexgear.results.result import load_result
    df, out, study = box_study
    assert len(df) == 4 and df["point"].is_unique and (df["status"] == "completed").all()
    assert list(df.columns[-7:-3]) == list(HOUSING_COLUMNS)
    for row in df.itertuples(index=False):
        r = load_result(out / "points" / row.key)
        expected = housing_metrics(r, BOX_SETTLE)
        for col in HOUSING_COLUMNS:
            assert getattr(row, col) == pytest.approx(expected[col], rel=1e-12), col
    csv = pd.read_csv(out / "housing.csv")
    assert len(csv) == 4 and csv["velocity_sum_dB"].to_numpy() == pytest.approx(df["velocity_sum_dB"].to_numpy())
    assert pd.read_csv(out / "study.csv")["erp_sum_dB"].to_numpy() == pytest.approx(df["erp_sum_dB"].to_numpy())


def test_the_level_rises_with_the_excitation_level(box_study):
    """At each speed the sum levels at 1400 rad/s² exceed those at 400 rad/s² (measured:
    by 10.3 and 10.6 dB; a linear response would give 20 log10 3.5 = 10.9 dB)."""
    df = box_study[0].set_index(["speed_rpm", "excitation_rad_s2"])
    for rpm in SPEEDS:
        rise = df.loc[(rpm, 1400.0), "velocity_sum_dB"] - df.loc[(rpm, 400.0), "velocity_sum_dB"]
        rise_erp = df.loc[(rpm, 1400.0), "erp_sum_dB"] - df.loc[(rpm, 400.0), "erp_sum_dB"]
        print(f"\n{rpm:g} rpm: velocity sum level +{rise:.2f} dB, ERP +{rise_erp:.2f} dB from 400 to 1400 rad/s²")
        assert 6.0 < rise < 12.0 and rise_erp == pytest.approx(rise, abs=1e-9)


def test_the_figure_draws_a_line_per_excitation_level(box_study):
    from flexgear.study.housing_report import housing_figure, housing_roles
    df, out, study = box_study
    assert study.report["housing_x"] == "speed_rpm" and study.report["housing_lines"] == "excitation_rad_s2"
    assert (out / "housing_sum_level_vs_speed_rpm.png").stat().st_size > 0
    roles = housing_roles(df, study.report, study.axis_names())
    assert roles["panels"] == []
    fig = housing_figure(df, roles)
    (ax,) = [a for a in fig.axes if a.get_visible()]
    lines = {ln.get_label(): (list(ln.get_xdata()), list(ln.get_ydata())) for ln in ax.lines}
    assert set(lines) == {"400", "1400"}
    for label, (xs, ys) in lines.items():
        assert xs == list(SPEEDS)
        want = [df[(df["speed_rpm"] == x) & (df["excitation_rad_s2"] == float(label))]["velocity_sum_dB"].item()
                for x in SPEEDS]
        assert ys == pytest.approx(want, rel=1e-14)


def test_the_report_has_the_housing_noise_section(box_study):
    out = box_study[1]
    text = (out / "report.md").read_text()
    section = text.split("## Housing noise", 1)[1].split("\n## ", 1)[0]
    for needed in ("dB re 1 pW", "dB re 1 nm/s", "413.2 Pa·s/m", "t ≥ 0.05 s",
                   "at 2 of 2 combinations of speed [rpm] held fixed", "](housing_sum_level_vs_speed_rpm.png)"):
        assert needed in section, needed
    assert section.count("| completed |") == 4


@pytest.mark.parametrize("report, field, reason", [
    ('[report]\nhousing_x = "excitation"\n', "report.housing_x", "no axis is named 'excitation'"),
    ('[report]\nhousing_lines = "speed_rpm"\n', "report.housing_lines", "is the x axis"),
    ('[report]\nhousing_level = "erp"\n', "report.housing_level", "unknown key"),
])
def test_report_housing_roles_are_checked(tmp_path, report, field, reason):
    from flexgear.study.spec import StudyError, loads_study
    (tmp_path / "box.toml").write_text(_box_text())
    with pytest.raises(StudyError) as err:
        loads_study(_study_text(report), source=tmp_path / "s_study.toml")
    assert err.value.field == field and reason in err.value.reason


def test_report_housing_roles_can_be_named(tmp_path):
    from flexgear.study.spec import loads_study
    (tmp_path / "box.toml").write_text(_box_text())
    study = loads_study(_study_text('[report]\nhousing_x = "excitation_rad_s2"\nhousing_lines = "speed_rpm"\n'),
                        source=tmp_path / "s_study.toml")
    assert (study.report["housing_x"], study.report["housing_lines"]) == ("excitation_rad_s2", "speed_rpm")
