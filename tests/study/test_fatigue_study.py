"""A bore study through the study runner ([fatigue], flexgear.study.fatigue): the
life columns, the shaft mass, the series at fixed D and fixed d, and the life ratio
against the closed form of the nominal stress.

The shaft (tests/builders/test_sections.py's: 200 mm, a 100 mm disc at mid-span, two
bearings) is driven by an engine torque 100 + 50 cos(2Ω t) N·m against a 100 N·m load
with a 1 kg·m² driven inertia. The cut at 60 mm carries T_e − J_left θ̈ with θ̈ ≈
(T_e − T_L) / J_total, and J_left / J_total < 1e-4 here (without the driven inertia the
shaft's share of 2 % changes with D and moves the life ratio by 16 %); the 33 Hz
fluctuation lies far below the torsion mode. So the cut carries the same torque
history at every bore and its shear stress scales with
D / (D⁴ − d⁴) (τ = T (D/2) / J_p, Shigley). On Basquin's line without a mean
correction the damage scales as τ^k, so the life ratio of two points is
(τ_1 / τ_2)^k, k the slope of the S-N estimate (flexgear.analysis.fatigue).
"""
import math
import sys

import numpy as np
from pathlib import Path

import cloudpickle
import pytest

pytest.importorskip("exudyn")

from flexgear.analysis.fatigue import SNCurve  # noqa: E402
from flexgear.study.execute import sweep  # noqa: E402
from flexgear.study.spec import StudyError, load_study, loads_study  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "builders"))
from test_sections import CASE  # noqa: E402

cloudpickle.register_pickle_by_value(sys.modules[__name__])

D0, L = 30.0, 200.0   # mm
RATIOS = {"base": (30.0, 10.5), "bore_048": (30.0, 14.4), "outer_048": (21.875, 10.5)}  # (D, d) mm

BASE = CASE.replace("density_kg_m3 = 7850.0\n", "density_kg_m3 = 7850.0\ntensile_strength_MPa = 1483.0\n") + (
    '[engine]\nshaft = "s"\nmode = "torque"\nmean_torque_Nm = 100.0\ntorque_amplitude_Nm = 50.0\norder = 2\n'
    'mean_speed_rpm = 1000.0\n[load]\nshaft = "s"\ntorque_Nm = 100.0\ninertia_kg_m2 = 1.0\n')


def _study(tmp_path, fatigue: str, models: str = '["equivalent"]') -> str:
    (tmp_path / "shaft.toml").write_text(BASE)
    variants = "\n".join(f'variants.{k} = {{ "shaft[s].sections[0].outer_d_mm" = {D}, '
                         f'"shaft[s].sections[0].inner_d_mm" = {d} }}' for k, (D, d) in RATIOS.items())
    return (f'[study]\nname = "bore"\ncase = "shaft.toml"\nmodels = {models}\nend_time_s = 0.3\n'
            f'settle_time_s = 0.1\n[[axis]]\nname = "geometry"\n{variants}\n{fatigue}')


FATIGUE = ('[fatigue]\nsection = "cut"\nstress = "shear"\nbelow_knee = "basquin"\nmean_correction = "none"\n'
           '[report]\nspectra = ["section/cut/torque", "bearing/left/y"]\n')


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    out = tmp_path_factory.mktemp("bore")
    study = loads_study(_study(out, FATIGUE), source=out / "bore_study.toml")
    return sweep(study, out / "run", workers=1, progress=False), out / "run", study


def _tau_scale(D, d):
    return D / (D ** 4 - d ** 4)


def test_mass_and_bore_ratio_columns(table):
    df = table[0]
    rows = df.drop_duplicates("point").set_index("geometry")
    for name, (D, d) in RATIOS.items():
        assert rows.loc[name, "bore_ratio"] == pytest.approx(d / D, rel=1e-12)
        assert rows.loc[name, "shaft_mass_kg"] == pytest.approx(7850 * math.pi * (D ** 2 - d ** 2) / 4 * L * 1e-9,
                                                                rel=1e-12)
        assert rows.loc[name, "status"] == "completed"


def test_life_ratios_follow_the_nominal_stress(table):
    """Measured: the life ratios agree with (τ_1/τ_2)^k to 0.12 % (bore) and 0.51 %
    (outer diameter; the torque history changes a little with the shaft's stiffness)."""
    df = table[0]
    rows = df.drop_duplicates("point").set_index("geometry")
    k = SNCurve.from_ultimate(1483e6, shear=True).k
    for name, tol in (("bore_048", 5e-3), ("outer_048", 1.5e-2)):
        expected = (_tau_scale(*RATIOS["base"]) / _tau_scale(*RATIOS[name])) ** k
        assert rows.loc[name, "life_h"] / rows.loc["base", "life_h"] == pytest.approx(expected, rel=tol)


def test_figure_and_report_name_both_series(table):
    out = table[1]
    assert (out / "life_vs_bore_ratio.png").stat().st_size > 10_000
    report = (out / "report.md").read_text()
    assert "| D fixed | 0.48 |" in report and "| d fixed | 0.48 |" in report
    assert "D fixed: life falls monotonically" in report


def test_point_spectra_show_the_engine_order(table):
    """[report] spectra: the cut's torque spectrum peaks at the engine's 2nd order,
    2 × 1000 rpm = 33.3 Hz, with the 50 N·m fluctuation. Over the 0.2 s window (df ≈
    5 Hz) the tone lies δ = 1/3 bin from the nearest one, where a Hann window reads
    A sinc(δ) / (1 − δ²) = 0.930 A (Harris, "On the use of windows for harmonic
    analysis with the discrete Fourier transform", 1978); measured 0.9318 A (the
    negative-frequency image adds 0.2 %). The figure is written."""
    import json
    out, study = table[1], table[2]
    point = study.points()[0]
    spec = json.loads((out / "points" / point.key / "summary.json").read_text())["spectra"]["section/cut/torque"]
    f, a = np.array(spec["freq_hz"]), np.array(spec["amplitude"])
    i = int(np.argmax(a))
    delta = abs(f[i] - 100.0 / 3.0) / spec["df_hz"]
    assert delta < 0.5
    assert a[i] == pytest.approx(50.0 * np.sinc(delta) / (1.0 - delta ** 2), rel=5e-3)
    assert spec["unit"] == "N*m" and (out / "spectra.png").stat().st_size > 10_000


def test_peak_hold_keeps_every_line_height():
    from flexgear.study.spectra import _peak_hold
    rng = np.random.default_rng(1)
    f, a = np.arange(10_001) * 0.5, rng.random(10_001)
    a[7777] = 10.0
    fk, ak = _peak_hold(f, a, 2000)
    assert fk.size <= 2000 and ak.max() == 10.0 and fk[np.argmax(ak)] == f[7777]


@pytest.mark.parametrize("fatigue, models, field", [
    ('[fatigue]\nsection = "nowhere"\n', '["equivalent"]', "fatigue.section"),
    ('[fatigue]\nsection = "cut"\nstres = "shear"\n', '["equivalent"]', "fatigue"),
    ('[fatigue]\nsection = "cut"\nsurvival = 1.0\n', '["equivalent"]', "fatigue.survival"),
    ('[fatigue]\nsection = "cut"\n', '["torsional"]', "study.models"),
])
def test_bad_fatigue_tables_fail_before_anything_runs(tmp_path, fatigue, models, field):
    with pytest.raises(StudyError) as err:
        loads_study(_study(tmp_path, fatigue, models), source=tmp_path / "bore_study.toml").points()
    assert err.value.field.startswith(field)


def test_the_shipped_bore_study_has_the_papers_ratios():
    """cases/drive_shaft_bore_study.toml: seven points, d/D = 0.35, 0.40, 0.44, 0.48 at
    D = 25 mm and at d = 8.75 mm (the paper's Tables 3–4), to the 0.001 mm of the file."""
    from flexgear.study.fatigue import check_point
    study = load_study(Path(__file__).resolve().parents[2] / "cases" / "drive_shaft_bore_study.toml")
    points = study.points()
    cuts = {p.labels["geometry"]: p.case.gearbox.shaft("input").section_at(0.03) for p in points}
    assert len(points) == 7
    for label, cut in cuts.items():
        ratio = float(label[-3:]) / 100
        assert cut.inner_diameter / cut.outer_diameter == pytest.approx(ratio, abs=1e-4), label
        fixed = cut.outer_diameter == 0.025 if label.startswith(("base", "D_")) else cut.inner_diameter == 0.00875
        assert fixed, label
    check_point(points[0].case, study.fatigue, study.models, lambda f, r: pytest.fail(f"{f}: {r}"))
