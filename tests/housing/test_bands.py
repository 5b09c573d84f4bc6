"""One-third-octave bands of a reduced housing (builders/parts/housing_support.py
``summaries``, analysis/acoustics.py ``reduced_surface_power``): the quadratic form
in the reduced velocities equals the point-by-point spectra, and the bands of a run
add up to its mean ERP (Parseval; the issue's target 0.1 dB)."""
import numpy as np
import pytest

pytest.importorskip("exudyn")

from flexgear.analysis.acoustics import RHO_C_AIR, W_REF, erp_spectrum, reduced_surface_power  # noqa: E402
from flexgear.builders.registry import get_builder  # noqa: E402
from flexgear.model.case import loads_case  # noqa: E402
from flexgear.simulation.runner import run  # noqa: E402

from test_box_case import _text  # noqa: E402


def test_reduced_power_equals_the_point_spectra():
    """Random B (40 points × 6), areas and q̇ (1000 samples): ρ c Σ A_i P_k,i from
    the quadratic form equals erp_spectrum of v_n = q̇ Bᵀ bin by bin (round-off)."""
    rng = np.random.default_rng(3)
    B, areas = rng.normal(size=(40, 6)), rng.uniform(0.5, 2.0, 40)
    t = np.arange(1000) * 1e-4
    qd = rng.normal(size=(1000, 6))
    G = B.T @ np.diag(areas) @ B
    mine = RHO_C_AIR * reduced_surface_power(t, qd, G).power
    ref = erp_spectrum(t, qd @ B.T, areas).power
    assert np.allclose(mine, ref, rtol=1e-10, atol=1e-12 * ref.max())


def test_the_bands_of_a_run_add_up_to_its_mean_erp():
    """The pair in its box (tests/housing/test_box_case.py), 0.1 s: the energetic sum of
    the ERP band levels equals 10 log10(mean ERP / 1 pW) of the housing/erp channel
    within 0.1 dB, the issue's target (measured 7e-5 dB: the mean velocity and the DC
    bin are left out of the bands); flexgear run writes them as housing_bands.csv."""
    case = loads_case(_text())
    r = run(get_builder("equivalent").build(case), case.solver, progress=False)
    bands = r.info["housing_bands"]
    mean_level = 10.0 * np.log10(np.mean(r.channel("housing/erp")) / W_REF)
    assert bands["erp_sum_dB"] == pytest.approx(mean_level, abs=1e-3)
    assert bands["nominal_hz"][:3] and len(bands["erp_dB"]) == len(bands["centre_hz"])


def test_flexgear_run_writes_the_band_table(tmp_path):
    """The same case through `flexgear run`: housing_bands.csv has one row per band, its
    ERP levels those of summary.json."""
    import json

    from flexgear import cli
    path = tmp_path / "box.toml"
    path.write_text(_text())
    assert cli.main(["run", str(path), "--model", "equivalent", "--out", str(tmp_path / "out"), "--quiet",
                     "--end-time", "0.05"]) == 0
    folder = tmp_path / "out" / "equivalent"
    rows = (folder / "housing_bands.csv").read_text().splitlines()
    summary = json.loads((folder / "summary.json").read_text())["housing_bands"]
    assert rows[0].startswith("nominal_hz,") and len(rows) == 1 + len(summary["erp_dB"])
    first = rows[1].split(",")
    assert float(first[2]) == pytest.approx(summary["erp_dB"][0], abs=1e-4)


def test_the_bench_report_shows_the_housing_noise(tmp_path):
    """flexgear bench of the pair in its box (rigid and equivalent models): report.md has
    the housing-noise table with each model's summed ERP level from its summary."""
    import json

    from flexgear import cli
    path = tmp_path / "box.toml"
    path.write_text(_text())
    assert cli.main(["bench", str(path), "--models", "rigid,equivalent", "--reference", "equivalent",
                     "--out", str(tmp_path / "bench"), "--end-time", "0.03", "--jobs", "1"]) == 0
    report = (tmp_path / "bench" / "report.md").read_text()
    assert "## Housing noise" in report
    for model in ("rigid", "equivalent"):
        level = json.loads((tmp_path / "bench" / model / "summary.json").read_text())["housing_bands"]["erp_sum_dB"]
        assert f"| {model} | " in report and f"{level:.4g}" in report
