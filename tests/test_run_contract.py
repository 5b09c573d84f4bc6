"""The contract of `flexgear run` / `flexgear validate` (cli.py docstring, README
"Command line"): bad input exits 2 with one line before anything is built; each
model of ``--model all`` succeeds or fails on its own (exit code = the worst);
every model folder gets summary.json with a status, also when the solver produced
no sample; an interrupted run keeps exactly the samples computed so far.
"""
from __future__ import annotations

import json
import math
import os
import signal
import time
from pathlib import Path

import exudyn
import numpy as np
import pytest

from flexgear import cli
from flexgear.builders.assembly import LumpedBuilder
from flexgear.builders.registry import get_builder
from flexgear.errors import OutputError, SimulationError, SimulationInterrupted
from flexgear.model.case import load_case
from flexgear.results.result import load_result
from flexgear.simulation import pipeline, runner

CASES = Path(__file__).resolve().parents[1] / "cases"
PAIR = CASES / "single_pair_rattle.toml"
SHORT = "0.005"  # s
OUTPUT_PERIOD = 1e-4  # s, single_pair_rattle's output_period_s


def _pair_with(tmp_path: Path, name: str, after: str, line: str) -> Path:
    """single_pair_rattle with ``line`` inserted after ``after``, written as ``name``."""
    text = PAIR.read_text()
    assert after in text
    path = tmp_path / name
    path.write_text(text.replace(after, after + line, 1))
    return path


def _clearance_case(tmp_path: Path) -> Path:
    """single_pair_rattle with a radial clearance in its second bearing (input_rear)."""
    return _pair_with(tmp_path, "clearance.toml", 'name = "input_rear"\n', "radial_clearance_mm = 0.05\n")


def _fine_mesh_case(tmp_path: Path) -> Path:
    """single_pair_rattle with a 0.05 mm Tet10 element size: a valid case that the
    modal model refuses (its mesh would not fit in memory), the others run."""
    return _pair_with(tmp_path, "fine_mesh.toml", "[solver]\n", "mesh_size_mm = 0.05\n")


class _FailingSolver(exudyn.MainSolverImplicitSecondOrder):
    """Exudyn's implicit solver whose every SolveSteps fails at once (Newton)."""

    def SolveSteps(self, mbs, ss):
        raise RuntimeError("Newton failed to converge at the first step")


def _fail_model(monkeypatch, model: str) -> None:
    """Make the solver of ``model`` fail on its first step (the others run as usual)."""
    real = runner._solve

    def solve(built, *args):
        if built.model != model:
            return real(built, *args)
        with monkeypatch.context() as m:
            m.setattr(exudyn, "MainSolverImplicitSecondOrder", _FailingSolver)
            return real(built, *args)
    monkeypatch.setattr(runner, "_solve", solve)


def _stop_at(monkeypatch, t_stop: float, signum: int, seen_handlers: list | None = None) -> None:
    """Deliver ``signum`` to the run's stop request once the solver reaches ``t_stop``
    (what the signal handler does, without a real signal)."""
    real = runner._pre_step

    def pre_step(stop, bar, n_steps, chunks):
        keep_going = real(stop, bar, n_steps, chunks)

        def wrapped(mbs, t):
            if t >= t_stop and not stop.requested:
                if seen_handlers is not None:
                    seen_handlers.append((signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)))
                stop(signum)
            return keep_going(mbs, t)
        return wrapped
    monkeypatch.setattr(runner, "_pre_step", pre_step)


def _no_build(monkeypatch) -> None:
    def refuse(self, case):
        raise AssertionError("a model was built despite bad input")
    monkeypatch.setattr(LumpedBuilder, "build", refuse)


# --------------------------------------------------------------------------- #
# bad input: exit 2, one line, nothing built
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("value", ["-1", "nan", "inf", "0", "-0.0", "1e400", "abc"])
def test_bad_end_time_is_bad_input(value, capsys, monkeypatch, tmp_path):
    _no_build(monkeypatch)
    with pytest.raises(SystemExit) as exc:
        cli.main(["run", str(PAIR), "--end-time", value, "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: flexgear run: argument --end-time:")
    assert not (tmp_path / "out").exists()


def test_every_usage_error_is_one_line_exit_2(capsys):
    for argv in (["run"], ["run", str(PAIR), "--model", "stiff"], ["modes", str(PAIR), "--count", "0"],
                 ["bench", str(PAIR), "--jobs", "-2"]):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("error: flexgear"), (argv, err)


def test_runner_refuses_end_times_that_are_not_finite_and_positive():
    case = load_case(PAIR)
    built = get_builder("rigid").build(case)
    for end in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="finite and > 0"):
            runner.run(built, case.solver, end_time=end, progress=False)


def test_out_naming_a_file_is_bad_input_before_building(tmp_path, capsys, monkeypatch):
    _no_build(monkeypatch)
    target = tmp_path / "results.txt"
    target.write_text("not a folder")
    t0 = time.perf_counter()
    for out in (target, target / "below"):
        assert cli.main(["run", str(PAIR), "--model", "all", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("error: ") and str(target) in err
    assert time.perf_counter() - t0 < 5.0  # nothing simulated
    assert target.read_text() == "not a folder"


def test_model_subfolder_that_is_a_file_is_bad_input(tmp_path, capsys, monkeypatch):
    _no_build(monkeypatch)
    (tmp_path / "rigid").write_text("")
    assert cli.main(["run", str(PAIR), "--model", "all", "--out", str(tmp_path)]) == 2
    assert "rigid is a file" in capsys.readouterr().err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_out_is_bad_input(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="cannot write"):
            pipeline.prepare_output(locked)
        with pytest.raises(OutputError, match="cannot create"):
            pipeline.prepare_output(locked / "sub")
    finally:
        locked.chmod(0o700)


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_out_on_a_read_only_file_system_is_bad_input(capsys, monkeypatch):
    """/proc takes no new files, not even from root."""
    _no_build(monkeypatch)
    with pytest.raises(OutputError, match="cannot write into the output folder /proc"):
        pipeline.prepare_output("/proc")
    assert cli.main(["run", str(PAIR), "--out", "/proc/flexgear-results"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: cannot create the output folder /proc/flexgear-results")


def test_prepare_output_creates_and_leaves_no_trace(tmp_path):
    out = pipeline.prepare_output(tmp_path / "a" / "b", ["rigid"])
    assert out.is_dir() and list(out.iterdir()) == []


def test_validate_model_names_the_field_a_model_cannot_run(tmp_path, capsys):
    case = _fine_mesh_case(tmp_path)
    assert cli.main(["validate", str(case), "--model", "modal"]) == 2
    err = capsys.readouterr().err
    assert "solver.mesh_size_mm" in err and "Tet10 mesh at element size 0.05 mm" in err
    assert cli.main(["validate", str(case)]) == 2  # default: every model must be able to run it
    out, err = capsys.readouterr()
    assert "cannot run with modal; ok for rigid, equivalent, torsional" in out + err
    assert cli.main(["validate", str(case), "--model", "rigid"]) == 0


def test_validate_and_run_accept_bearing_clearance(tmp_path, capsys):
    """Every model runs a bearing clearance (builders/parts/bearing_clearance.py)."""
    case = _clearance_case(tmp_path)
    assert cli.main(["validate", str(case)]) == 0
    assert "ok for rigid, equivalent, modal, torsional" in capsys.readouterr().out


def test_validate_says_which_models_can_run_the_case(capsys):
    assert cli.main(["validate", str(PAIR)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{PAIR}: ok for rigid, equivalent, modal")
    assert cli.main(["validate", str(PAIR), "--model", "modal"]) == 0
    assert f"{PAIR}: ok for modal —" in capsys.readouterr().out


def test_run_checks_the_model_before_building(tmp_path, capsys, monkeypatch):
    _no_build(monkeypatch)
    case = _fine_mesh_case(tmp_path)
    assert cli.main(["run", str(case), "--model", "all", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "solver.mesh_size_mm" in err
    assert not (tmp_path / "out").exists()  # the case is refused before the folder is made


# --------------------------------------------------------------------------- #
# solver failures: each model on its own, a status in every folder
# --------------------------------------------------------------------------- #
def test_a_failing_model_does_not_stop_the_others(tmp_path, capsys, monkeypatch):
    _fail_model(monkeypatch, "rigid")
    code = cli.main(["run", str(PAIR), "--model", "all", "--end-time", SHORT, "--out", str(tmp_path), "--quiet"])
    assert code == 3
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    assert "error: rigid: simulation failed after t = 0 s: RuntimeError: Newton failed" in err
    rigid = json.loads((tmp_path / "rigid" / "summary.json").read_text())
    assert rigid["status"] == "diverged: RuntimeError: Newton failed to converge at the first step"
    assert rigid["samples"] == 0 and rigid["steps"] == 0 and rigid["us_per_step"] is None
    assert not list((tmp_path / "rigid").glob("*.png"))
    for model in ("equivalent", "modal"):
        folder = tmp_path / model
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["status"] == "completed", model
        assert summary["samples"] == round(float(SHORT) / OUTPUT_PERIOD) + 1
        assert (folder / "shaft_speeds.png").is_file()
        assert f"{model}: 0.005 s simulated" in out
    assert f"results in {tmp_path.resolve()}" in out


def test_divergence_before_the_first_sample_still_writes_the_status(tmp_path, capsys, monkeypatch):
    _fail_model(monkeypatch, "equivalent")
    assert cli.main(["run", str(PAIR), "--end-time", SHORT, "--out", str(tmp_path), "--quiet"]) == 3
    out = capsys.readouterr().out
    folder = tmp_path / "equivalent"
    assert f"equivalent: diverged before the first sample; status in {folder / 'summary.json'}" in out
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"].startswith("diverged: RuntimeError")
    assert summary["case"] == "single_pair_rattle" and summary["case_file"] == str(PAIR)
    result = load_result(folder)  # a result with zero samples, every channel present
    assert result.samples == 0 and "mesh/pair/normal" in result.channels
    assert summary["channels"]["mesh/pair/normal"] == {"min": None, "max": None, "rms": None, "mean": None,
                                                       "unit": "N"}


def test_runner_returns_an_empty_partial_when_nothing_was_computed(monkeypatch):
    _fail_model(monkeypatch, "rigid")
    case = load_case(PAIR)
    with pytest.raises(SimulationError) as info:
        runner.run(get_builder("rigid").build(case), case.solver, end_time=0.005, progress=False)
    part = info.value.partial
    assert not isinstance(info.value, SimulationInterrupted)
    assert part.samples == 0 and part.info["steps"] == 0 and part.info["us_per_step"] is None
    assert set(part.channels) == set(get_builder("rigid").build(case).channels)


# --------------------------------------------------------------------------- #
# interrupts (the signal delivered at a known time; real signals: test_cli_signals.py)
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupt_keeps_exactly_the_samples_so_far(signum, monkeypatch):
    """Stopped at 12.34 ms of a 50 ms run: the partial result is the clean run to its
    last sample, sample for sample; handlers are the runner's during the run and
    the previous ones after it."""
    case = load_case(PAIR)
    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    seen = []
    _stop_at(monkeypatch, 0.01234, signum, seen)
    with pytest.raises(SimulationInterrupted) as info:
        runner.run(get_builder("equivalent").build(case), case.solver, end_time=0.05, progress=False)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert all(isinstance(h, runner.StopRequest) for h in seen[0])
    err = info.value
    assert err.signum == signum and err.exit_code == 128 + signum
    part = err.partial
    assert part.info["status"] == "interrupted" and part.info["signal"] == signal.Signals(signum).name
    t = part.time
    assert t[-1] == pytest.approx(0.0123, abs=1e-12)  # the last output sample before the stop
    assert part.samples == 124
    np.testing.assert_allclose(t, np.arange(124) * OUTPUT_PERIOD, rtol=0, atol=1e-12)
    assert part.info["steps"] == 1230
    monkeypatch.undo()
    clean = runner.run(get_builder("equivalent").build(case), case.solver, end_time=float(t[-1]), progress=False)
    assert clean.samples == part.samples
    for name in ("mesh/pair/normal", "gear/wheel/speed", "bearing/input_front/x"):
        np.testing.assert_allclose(part.channel(name), clean.channel(name), rtol=1e-12, atol=1e-9)
    assert np.ptp(part.channel("gear/wheel/speed")) > 0.0  # a moving result, not a constant


def test_interrupted_model_run_replaces_old_plots_and_reports_the_exit_code(tmp_path, monkeypatch):
    """A folder that held a completed run: after an interrupted one it holds the new
    result, its summary, and no plots (the old ones would describe another run)."""
    case = load_case(PAIR)
    done = pipeline.run_model(case, "rigid", tmp_path, end_time=0.003, progress=False)
    assert done.exit_code == 0 and done.status == "completed" and done.plots
    assert (tmp_path / "rigid" / "shaft_speeds.png").is_file()
    _stop_at(monkeypatch, 0.00205, signal.SIGTERM)
    stopped = pipeline.run_model(case, "rigid", tmp_path, end_time=0.01, progress=False)
    assert stopped.exit_code == 143 and stopped.interrupted and stopped.plots == []
    assert "interrupted by SIGTERM" in stopped.message
    assert not list((tmp_path / "rigid").glob("*.png"))
    saved = load_result(tmp_path / "rigid")
    assert saved.info["status"] == "interrupted" and saved.samples == stopped.result.samples == 21  # 0 … 2 ms


def test_keyboard_interrupt_inside_a_callback_counts_as_sigint(monkeypatch):
    """With the runner's handlers off (catch_signals=False), Python's own Ctrl-C
    handler raises KeyboardInterrupt inside the pre-step callback, which Exudyn
    turns into its own error: the run is still "interrupted", not "diverged"."""
    def pre_step(stop, bar, n_steps, chunks):
        def raising(mbs, t):
            if t >= 0.002:
                raise KeyboardInterrupt
            return True
        return raising
    monkeypatch.setattr(runner, "_pre_step", pre_step)
    case = load_case(PAIR)
    with pytest.raises(SimulationInterrupted) as info:
        runner.run(get_builder("rigid").build(case), case.solver, end_time=0.01, progress=False,
                   catch_signals=False)
    assert info.value.signum == signal.SIGINT
    assert info.value.partial.info["status"] == "interrupted"
    assert 0.0015 < info.value.partial.time[-1] <= 0.002


def test_bench_out_naming_a_file_is_bad_input(tmp_path, capsys, monkeypatch):
    _no_build(monkeypatch)
    target = tmp_path / "file"
    target.write_text("")
    assert cli.main(["bench", str(PAIR), "--models", "rigid,equivalent", "--reference", "rigid",
                     "--out", str(target), "--jobs", "1"]) == 2
    assert capsys.readouterr().err.startswith(f"error: output folder {target} is a file")
    assert cli.main(["bench", str(PAIR), "--models", "rigid,stiff", "--out", str(tmp_path / "b")]) == 2
    assert "unknown model(s) stiff" in capsys.readouterr().err


def test_bench_leaves_out_a_model_without_samples_and_exits_3(tmp_path, capsys, monkeypatch):
    _fail_model(monkeypatch, "rigid")
    code = cli.main(["bench", str(PAIR), "--models", "rigid,equivalent", "--reference", "rigid",
                     "--end-time", SHORT, "--out", str(tmp_path), "--jobs", "1"])
    assert code == 3
    err = capsys.readouterr().err
    assert "rigid       not compared: diverged: RuntimeError" in err and "Traceback" not in err
    comp = json.loads((tmp_path / "comparison.json").read_text())
    assert list(comp["models"]) == ["equivalent"] and comp["reference"] == "equivalent"
    assert comp["excluded"]["rigid"].startswith("diverged: RuntimeError")
    assert comp["models"]["equivalent"]["status"] == "completed"
    assert json.loads((tmp_path / "rigid" / "summary.json").read_text())["samples"] == 0
    assert (tmp_path / "report.md").is_file()
