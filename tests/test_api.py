"""The Python API (flexgear/api.py, docs/api.md): the same runs as the command line,
outcomes as exceptions, and the quickstart example."""
from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import flexgear as fg
from flexgear import cli
from flexgear.builders.assembly import LumpedBuilder
from flexgear.errors import CaseError, OutputError, SimulationError, SimulationInterrupted
from flexgear.model.case import loads_case
from flexgear.results.plots import RAD_S_TO_RPM
from flexgear.simulation import runner

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
PAIR = CASES / "single_pair_rattle.toml"
END = 0.01  # s
OUTPUT_PERIOD = 1e-4  # s, single_pair_rattle's output_period_s
TIMING_KEYS = ("wall_time_s", "us_per_step")


def _no_build(monkeypatch) -> None:
    def refuse(self, case):
        raise AssertionError("a model was built despite bad input")
    monkeypatch.setattr(LumpedBuilder, "build", refuse)


def _fail_after(monkeypatch, t_fail: float) -> None:
    """The solver fails once it reaches ``t_fail`` (an error raised in the pre-step
    callback, which Exudyn reports as a failed step)."""
    def pre_step(stop, bar, n_steps, chunks):
        def failing(mbs, t):
            if t >= t_fail:
                raise RuntimeError("Newton did not converge")
            return True
        return failing
    monkeypatch.setattr(runner, "_pre_step", pre_step)


# --------------------------------------------------------------------------- #
# import cost
# --------------------------------------------------------------------------- #
def test_import_flexgear_imports_nothing_heavy():
    code = ("import sys, flexgear as fg\n"
            "names = (fg.simulate, fg.modes, fg.bench, fg.load_case, fg.CaseError, fg.__version__)\n"
            "heavy = ('exudyn', 'numpy', 'scipy', 'matplotlib', 'h5py', 'gmsh', 'pandas', 'xarray')\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_bench_stays_the_function_after_the_bench_package_is_imported():
    """``flexgear.bench`` is also a subpackage; importing it must not rebind ``fg.bench``."""
    code = ("import flexgear as fg\n"
            "from flexgear.bench.compare import compare\n"
            "import flexgear.bench.figures\n"
            "from flexgear import api\n"
            "print(fg.bench is api.bench, callable(compare))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "True True"


def test_lazy_names_are_the_real_objects():
    from flexgear import api, errors, results
    assert fg.simulate is api.simulate and fg.CaseError is errors.CaseError
    assert fg.Result is results.Result
    assert {"simulate", "modes", "bench", "load_case", "Result"} <= set(dir(fg))
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        fg.simulat


# --------------------------------------------------------------------------- #
# simulate
# --------------------------------------------------------------------------- #
@pytest.fixture(scope="module")
def pair_runs(tmp_path_factory):
    """The same 10 ms run in memory and into a folder."""
    out = tmp_path_factory.mktemp("api_out")
    memory = fg.simulate(fg.load_case(PAIR), model="equivalent", end_time=END)
    disk = fg.simulate(str(PAIR), end_time=END, out=out)  # the default model, a path for the case
    return memory, disk, out


def test_simulate_returns_the_requested_window(pair_runs):
    res, _, _ = pair_runs
    assert res.model == "equivalent" and res.info["status"] == "completed"
    assert res.info["case"] == "single_pair_rattle" and res.info["case_file"] == str(PAIR)
    assert res.samples == round(END / OUTPUT_PERIOD) + 1
    np.testing.assert_allclose(res.time, np.arange(res.samples) * OUTPUT_PERIOD, rtol=0, atol=1e-12)
    assert res.info["steps"] == round(END / 1e-5)
    np.testing.assert_array_equal(res["mesh/pair/normal"], res.channel("mesh/pair/normal"))
    assert np.ptp(res["gear/wheel/speed"]) > 0.0  # the rattling gear moves


def test_simulate_in_memory_equals_what_out_holds(pair_runs):
    memory, disk, out = pair_runs
    folder = out / "equivalent"
    for name in ("result.h5", "summary.json", "shaft_speeds.png", "mesh_forces.png"):
        assert (folder / name).is_file(), name
    assert fg.load_result(folder) == disk
    assert list(memory.channels) == list(disk.channels)
    for name in memory.channels:
        np.testing.assert_array_equal(memory[name], disk[name], err_msg=name)
    strip = lambda info: {k: v for k, v in info.items() if k not in TIMING_KEYS}  # noqa: E731
    assert strip(memory.info) == strip(disk.info)
    summary = json.loads((folder / "summary.json").read_text())
    peak = float(np.max(disk["mesh/pair/normal"]))
    assert summary["channels"]["mesh/pair/normal"]["max"] == peak


@pytest.mark.parametrize("end_time", [0, -1.0, math.nan, math.inf, "0.5", True])
def test_bad_end_time_is_a_case_error_before_anything(end_time, tmp_path, monkeypatch):
    _no_build(monkeypatch)
    with pytest.raises(CaseError) as err:
        fg.simulate(PAIR, end_time=end_time, out=tmp_path / "out")
    assert err.value.field == "end_time" and err.value.file == str(PAIR)
    assert not (tmp_path / "out").exists()


def test_bad_model_case_and_formulation_are_case_errors(tmp_path, monkeypatch):
    _no_build(monkeypatch)
    out = tmp_path / "out"
    with pytest.raises(CaseError, match="unknown model 'stiff'; choose from rigid, equivalent, modal"):
        fg.simulate(PAIR, model="stiff", out=out)
    with pytest.raises(CaseError, match="formulation"):
        fg.simulate(PAIR, model="modal", formulation="beam", out=out)
    with pytest.raises(CaseError, match="cannot read the case file"):
        fg.simulate(tmp_path / "missing.toml", out=out)
    fine = tmp_path / "fine_mesh.toml"  # valid, but the modal model's mesh would not fit in memory
    fine.write_text(PAIR.read_text().replace("[solver]\n", "[solver]\nmesh_size_mm = 0.05\n", 1))
    with pytest.raises(CaseError) as err:
        fg.simulate(fine, model="modal", out=out)
    assert err.value.field == "solver.mesh_size_mm"
    with pytest.raises(TypeError, match="Case or the path"):
        fg.simulate(42)
    assert not out.exists()


def test_out_that_is_a_file_is_an_output_error(tmp_path, monkeypatch):
    _no_build(monkeypatch)
    target = tmp_path / "file"
    target.write_text("keep")
    with pytest.raises(OutputError, match="is a file"):
        fg.simulate(PAIR, end_time=END, out=target)
    assert target.read_text() == "keep"


def test_solver_failure_raises_with_the_samples_before_it(monkeypatch, tmp_path):
    _fail_after(monkeypatch, 0.002)
    with pytest.raises(SimulationError) as info:
        fg.simulate(PAIR, model="rigid", end_time=END)
    err = info.value
    assert not isinstance(err, SimulationInterrupted)
    part = err.partial
    assert part.info["status"].startswith("diverged: ") and "Newton did not converge" in part.info["status"]
    assert part.info["case"] == "single_pair_rattle"
    assert 0.0015 < part.time[-1] <= 0.002 and part.samples == round(part.time[-1] / OUTPUT_PERIOD) + 1
    # with out: the same error, after the folder got the partial result and its status
    with pytest.raises(SimulationError) as info:
        fg.simulate(PAIR, model="rigid", end_time=END, out=tmp_path)
    saved = fg.load_result(tmp_path / "rigid")
    assert saved == info.value.partial
    status = json.loads((tmp_path / "rigid" / "summary.json").read_text())["status"]
    assert status == saved.info["status"] and status.startswith("diverged: ")
    assert "Newton did not converge" in status and 0.0015 < saved.time[-1] <= 0.002


def test_interrupt_raises_simulation_interrupted_with_partial(monkeypatch):
    real = runner._pre_step

    def pre_step(stop, bar, n_steps, chunks):
        keep_going = real(stop, bar, n_steps, chunks)

        def wrapped(mbs, t):
            if t >= 0.00205 and not stop.requested:
                stop(signal.SIGINT)  # what the SIGINT handler does
            return keep_going(mbs, t)
        return wrapped
    monkeypatch.setattr(runner, "_pre_step", pre_step)
    with pytest.raises(SimulationInterrupted) as info:
        fg.simulate(PAIR, model="rigid", end_time=END)
    assert info.value.signum == signal.SIGINT and info.value.exit_code == 130
    part = info.value.partial
    assert part.info["status"] == "interrupted" and part.info["case"] == "single_pair_rattle"
    assert part.samples == 21  # 0 … 2 ms


def test_plot_speeds_draws_the_speeds_in_rpm(pair_runs):
    res, _, _ = pair_runs
    ax = res.plot_speeds()
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) == {"input", "output"}
    np.testing.assert_allclose(lines["output"].get_ydata(), res["shaft/output/speed"] * RAD_S_TO_RPM, rtol=1e-15)
    np.testing.assert_array_equal(lines["output"].get_xdata(), res.time)
    from matplotlib.figure import Figure
    other = Figure().add_subplot()
    assert res.plot_speeds(ax=other) is other and len(other.get_lines()) == 2


# --------------------------------------------------------------------------- #
# modes
# --------------------------------------------------------------------------- #
def test_modes_of_the_uniform_shaft_against_the_continuum():
    """Free-free steel shaft L = 0.4 m: torsion f_n = n √(G/ρ) / 2L, axial
    f_n = n √(E/ρ) / 2L; the 25 mm segments of the equivalent model are 0.16 %
    low at n = 1 (measured), the tolerance is three times that."""
    case = fg.load_case(CASES / "uniform_shaft.toml")
    m = fg.modes(case, model="equivalent", count=12)
    shaft = case.gearbox.shafts[0]
    mat, length = shaft.material, shaft.length
    torsion = m.shafts[shaft.name]["free_free"]["torsion_hz"]
    axial = m.shafts[shaft.name]["free_free"]["axial_hz"]
    assert torsion[0] == pytest.approx(math.sqrt(mat.shear_modulus / mat.density) / (2 * length), rel=5e-3)
    assert axial[0] == pytest.approx(math.sqrt(mat.youngs_modulus / mat.density) / (2 * length), rel=5e-3)
    assert len(m.system) == 12 and [x.hz for x in m.system] == sorted(x.hz for x in m.system)
    first_torsion = next(x for x in m.system if x.kind == "torsion")
    assert first_torsion.hz == pytest.approx(torsion[0], rel=1e-9)  # a lone shaft: system = shaft
    assert first_torsion.shares["torsion"] > 0.99

    df = m.to_dataframe()
    system = df[df["part"] == "system"]
    np.testing.assert_array_equal(system["hz"].to_numpy(), [x.hz for x in m.system])
    assert list(system["kind"]) == [x.kind for x in m.system]
    rows = df[(df["part"] == shaft.name) & (df["condition"] == "free_free") & (df["kind"] == "torsion")]
    np.testing.assert_array_equal(rows["hz"].to_numpy(), torsion)
    assert json.loads(json.dumps(m.as_dict()))["system"][0]["hz"] == m.system[0].hz


def test_modes_bad_input():
    with pytest.raises(CaseError, match="count"):
        fg.modes(PAIR, count=0)
    with pytest.raises(CaseError, match="unknown model"):
        fg.modes(PAIR, model="beam")


# --------------------------------------------------------------------------- #
# bench
# --------------------------------------------------------------------------- #
def test_bench_in_a_temporary_folder(monkeypatch, tmp_path):
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where the temporary folder goes
    cmp = fg.bench(fg.load_case(PAIR), models=["rigid", "equivalent"], end_time=END, jobs=1)
    assert list(tmp_path.iterdir()) == []  # removed after reading back
    assert cmp.folder is None and cmp.reference == "equivalent"  # the more detailed one
    assert set(cmp.results) == {"rigid", "equivalent"}
    for model, res in cmp.results.items():
        # statistics over the steady window (default: the second half), start-up peak over the run
        y = res.window(cmp["window"]["t0_s"], None)["mesh/pair/normal"]
        row = cmp["channels"]["mesh/pair/normal"][model]
        assert row["rms"] == pytest.approx(float(np.sqrt(np.mean(y ** 2))), rel=1e-12)
        assert row["peak"] == float(np.max(np.abs(y)))
        assert row["startup_peak"] == float(np.max(np.abs(res["mesh/pair/normal"])))
    assert cmp["window"]["t0_s"] == pytest.approx(0.5 * END, rel=1e-9)
    df = cmp.to_dataframe()
    assert df.loc[("mesh/pair/normal", "rigid"), "rms"] == cmp["channels"]["mesh/pair/normal"]["rigid"]["rms"]
    assert df.loc[("mesh/pair/normal", "equivalent"), "rms_rel_diff"] == 0.0
    assert df.loc[("mesh/pair/normal", "rigid"), "unit"] == "N"
    assert cmp.report.count("| mesh/pair/normal |") == 2


def test_bench_into_out_writes_the_cli_files(tmp_path):
    cmp = fg.bench(PAIR, models="rigid,equivalent", reference="rigid", out=tmp_path, end_time=0.003, jobs=1)
    assert cmp.folder == tmp_path and cmp.reference == "rigid"
    on_disk = json.loads((tmp_path / "comparison.json").read_text())
    assert on_disk == json.loads(json.dumps(cmp.comparison, default=float))
    assert (tmp_path / "report.md").read_text() == cmp.report
    assert fg.load_result(tmp_path / "equivalent") == cmp.results["equivalent"]


def test_bench_bad_input(tmp_path, monkeypatch):
    _no_build(monkeypatch)
    case = fg.load_case(PAIR)
    with pytest.raises(CaseError, match="has none"):
        fg.bench(loads_case(PAIR.read_text()), models=["rigid"])
    with pytest.raises(CaseError, match="differs from its file"):
        fg.bench(replace(case, solver=replace(case.solver, end_time=0.123)), models=["rigid"])
    with pytest.raises(CaseError, match="not one of the benched models"):
        fg.bench(case, models=["rigid", "equivalent"], reference="modal")
    with pytest.raises(CaseError, match="more than once"):
        fg.bench(case, models=["rigid", "rigid"])
    with pytest.raises(CaseError, match="unknown model 'stiff'"):
        fg.bench(case, models=["rigid", "stiff"])
    with pytest.raises(CaseError, match="jobs"):
        fg.bench(case, models=["rigid"], jobs=0)
    with pytest.raises(CaseError, match="end_time"):
        fg.bench(case, models=["rigid"], end_time=-1)


# --------------------------------------------------------------------------- #
# command line: --version, defaults in --help
# --------------------------------------------------------------------------- #
def _project_version() -> str:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_version_is_the_project_version(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"flexgear {_project_version()}\n"
    assert fg.__version__ == _project_version()


def test_version_falls_back_to_the_package_attribute(monkeypatch):
    import importlib.metadata as md

    def missing(name):
        raise md.PackageNotFoundError(name)
    monkeypatch.setattr(md, "version", missing)
    monkeypatch.setattr(fg, "__version__", "9.8.7")
    assert cli.version() == "9.8.7"


def _subparsers(parser):
    import argparse
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_help_shows_every_default(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "100")
    parser = cli.build_parser()
    for name, sub in _subparsers(parser).items():
        with pytest.raises(SystemExit):
            cli.main([name, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        for action in sub._actions:
            if not action.option_strings or action.dest == "help":
                continue
            if action.default in (None, False):
                assert re.search(r"\(default: [^)]+\)", action.help), (name, action.dest)
            else:
                assert f"(default: {action.default})" in text, (name, action.dest)
    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: equivalent)" in text and "(default: the case's solver.end_time_s)" in text
    with pytest.raises(SystemExit):
        cli.main(["bench", "--help"])
    assert "(default: rigid,equivalent,modal)" in " ".join(capsys.readouterr().out.split())


# --------------------------------------------------------------------------- #
# the example
# --------------------------------------------------------------------------- #
def test_quickstart_example_prints_what_its_result_holds(tmp_path):
    """examples/quickstart.py, run as a user would: its printed peak force and
    rattle statistics are those of the result.h5 it wrote."""
    from flexgear.analysis.rattle_metrics import rattle_stats
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "quickstart.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    res = fg.load_result(tmp_path / "equivalent")
    assert res.info["status"] == "completed" and res.time[-1] == pytest.approx(0.05, abs=1e-12)
    peak = float(re.search(r"peak normal mesh force: (\S+) N", out).group(1))
    assert peak == pytest.approx(float(np.max(np.abs(res["mesh/pair/normal"]))), rel=1e-6)
    case = fg.load_case(PAIR)
    expected = rattle_stats(res.time, res["mesh/pair/normal"], res["gear/wheel/speed"],
                            case.gearbox.gear("wheel").polar_inertia).as_dict()
    assert expected["impacts_per_s"] > 0  # the pair does rattle in 50 ms
    for key, value in expected.items():
        printed = float(re.search(rf"rattle {key}: (\S+)", out).group(1))
        assert printed == pytest.approx(value, rel=1e-6, abs=1e-12), key
    png = tmp_path / "quickstart_speeds.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_interference_and_layout_through_the_api(tmp_path):
    """fg.interference gives the diagram of analysis/interference.py for the case's
    model; fg.save_layout_figure writes a PNG; a case without an engine speed is a
    CaseError naming the engine."""
    from flexgear.analysis.interference import interference as direct
    from flexgear.builders.registry import get_builder
    case = fg.load_case(CASES / "three_speed_gearbox.toml")
    d = fg.interference(case, model="rigid")
    assert d.as_dict() == direct(case, get_builder("rigid")).as_dict()
    assert len(d.states) >= 1
    png = fg.save_layout_figure(case, tmp_path / "layout.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(fg.layout_figure(case).axes) >= 2  # the x-y view and the side view
    still = replace(case, manoeuvre=replace(case.manoeuvre, engine=None, clutch=None,
                                            shifts=()))
    with pytest.raises(CaseError, match="engine"):
        fg.interference(still)
