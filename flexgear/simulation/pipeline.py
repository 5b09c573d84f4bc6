"""One model run from a loaded case to its result folder, without printing or
exiting: the contract that ``flexgear run`` and ``flexgear bench`` share.

    prepare_output(out, models)          the output folder, created and writable
    check_models(case, models)           {model: builder}, after builder.check(case)
    run_model(case, model, out, ...)     -> ModelRun (status, exit code, result, folder)

Bad input is found before anything is built: an output folder that cannot be
written raises :class:`OutputError`, a case a model cannot run :class:`CaseError`.
After that each model ends in one of three ways, and its folder
``out/<model>`` always holds ``summary.json`` (with ``status``) and ``result.h5``
(possibly with zero samples):

``completed``
    exit code 0, with the standard PNG plots;
``diverged: <reason>``
    the solver failed; every sample before the failure is kept (plots of them
    too); exit code 3;
``interrupted``
    SIGINT or SIGTERM arrived during the solve; every sample so far is kept, no
    plots; exit code 128 + the signal number (130, 143).

Standard plots left in ``out/<model>`` by an earlier run are removed when the new
result is saved, so that the plots in a folder always belong to its result.
"""
from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from flexgear.errors import OutputError, SimulationError, SimulationInterrupted
from flexgear.model.case import Case
from flexgear.results.result import Result

EXIT_OK = 0
EXIT_FAILED = 3
#: The files of :func:`flexgear.results.plots.save_standard_plots`.
STANDARD_PLOTS = ("shaft_speeds.png", "mesh_forces.png", "mesh_forces_*.png", "bearing_forces.png",
                  "drivetrain.png")


@dataclass(frozen=True)
class ModelRun:
    """What one model run produced.

    Attributes
    ----------
    model : the model name
    folder : ``out/<model>``, holding result.h5 and summary.json
    result : the saved result (zero samples if the run produced none)
    exit_code : 0 completed, 3 diverged, 128 + signal number interrupted
    message : the error message of a failed or interrupted run, else None
    plots : the PNG files written
    """

    model: str
    folder: Path
    result: Result
    exit_code: int
    message: str | None = None
    plots: list[Path] = field(default_factory=list)

    @property
    def status(self) -> str:
        """``"completed"``, ``"interrupted"`` or ``"diverged: <reason>"``."""
        return str(self.result.info.get("status"))

    @property
    def interrupted(self) -> bool:
        """True if a signal stopped the run."""
        return self.exit_code > 128


def prepare_output(out: str | Path, models: Sequence[str] = ()) -> Path:
    """Create ``out`` (with parents) and prove it writable, before anything is built.

    Parameters
    ----------
    out : the output folder
    models : the model subfolders ``out/<model>`` that will be written

    Returns
    -------
    Path
        ``out``

    Raises
    ------
    OutputError
        if ``out`` or a model subfolder is a file, cannot be created, or a
        file cannot be created in it
    """
    out = Path(out)
    for folder in [out] + [out / m for m in models]:
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"output folder {folder} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the output folder {out}: {exc.strerror or exc}") from None
    for folder in [out] + [out / m for m in models if (out / m).is_dir()]:
        _check_writable(folder)
    return out


def _check_writable(folder: Path) -> None:
    """Create and remove a temporary file in ``folder`` (OutputError if that fails)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".flexgear-write-test-", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise OutputError(f"cannot write into the output folder {folder}: {exc.strerror or exc}") from None


def _remove_stale_plots(folder: Path) -> None:
    """Delete the standard plots of an earlier run in ``folder``, so that the plots
    beside a new result.h5 are always its own (none after an interrupt)."""
    for pattern in STANDARD_PLOTS:
        for png in folder.glob(pattern):
            png.unlink(missing_ok=True)


def _builder(model: str, formulation: str | None = None):
    from flexgear.builders.registry import get_builder
    builder = get_builder(model)
    if formulation and hasattr(builder, "formulation"):
        builder.formulation = formulation
    return builder


def check_models(case: Case, models: list[str], formulation: str | None = None) -> dict:
    """``builder.check(case)`` for every model (cheap: no mesh, no Exudyn system).

    Returns
    -------
    dict
        ``{model: builder}``, the builders to run with

    Raises
    ------
    CaseError
        for the first model that cannot run ``case`` (file, field, reason)
    ValueError
        for an unknown model name
    """
    builders = {m: _builder(m, formulation) for m in models}
    for builder in builders.values():
        builder.check(case)
    return builders


def run_model(case: Case, model: str, out: str | Path, end_time: float | None = None,
              progress: bool = True, formulation: str | None = None, builder=None) -> ModelRun:
    """Check, build, simulate and save one model of ``case`` into ``out/<model>``.

    Parameters
    ----------
    case : the loaded case
    model : builder name (``rigid``, ``equivalent``, ``modal``)
    out : output folder (see :func:`prepare_output`)
    end_time : simulated time [s], finite and > 0 (default: the case's)
    progress : progress bar on stderr
    formulation : the modal model's formulation (``superelement`` / ``ffrf``)
    builder : an already configured builder (from :func:`check_models`)

    Returns
    -------
    ModelRun
        completed, diverged or interrupted (see module docstring); the folder
        holds summary.json and result.h5 in every case.

    Raises
    ------
    CaseError
        if the model cannot run the case (raised before building)
    """
    from flexgear.results.plots import save_standard_plots
    from flexgear.results.result import save_result
    from flexgear.simulation.runner import STATUS_INTERRUPTED, run

    folder = Path(out) / model
    builder = builder or _builder(model, formulation)
    builder.check(case)
    built = builder.build(case)
    code, message = EXIT_OK, None
    try:
        result = run(built, case.solver, end_time=end_time, progress=progress)
    except SimulationInterrupted as err:
        result, code, message = err.partial, err.exit_code, str(err)
    except SimulationError as err:
        result, code, message = err.partial, EXIT_FAILED, str(err)
    info = dict(result.info)
    info["case"] = case.name
    info["case_file"] = str(case.source) if case.source else None
    if case.gearbox.sections:
        from flexgear.analysis.section_fatigue import duty_info, section_lives, sections_info
        info["sections"] = sections_info(case)
        info["duty"] = duty_info(case)
        info["fatigue"] = section_lives(Result(model=result.model, time=result.time, channels=result.channels,
                                               units=result.units, info=info))
    result = Result(model=result.model, time=result.time, channels=result.channels,
                    units=result.units, info=info)
    save_result(result, folder)
    _write_bands(result, folder)
    _remove_stale_plots(folder)
    plots = []
    if result.samples >= 2 and info.get("status") != STATUS_INTERRUPTED:
        plots = save_standard_plots(result, folder) or []
    return ModelRun(model=model, folder=folder, result=result, exit_code=code, message=message,
                    plots=list(plots))


def _write_bands(result: Result, folder: Path) -> None:
    """``housing_bands.csv`` beside the result when the run has a housing with a surface:
    band (nominal and exact centre [Hz]), ERP level [dB re 1 pW], velocity level [dB re
    1 nm/s], whether the band lies wholly within the spectrum (builders/parts/
    housing_support.py ``summaries``); the sums are in summary.json."""
    bands = result.info.get("housing_bands")
    if not isinstance(bands, dict) or "erp_dB" not in bands:
        return
    from flexgear.atomic import staged
    rows = ["nominal_hz,centre_hz,erp_dB_re_1pW,velocity_dB_re_1nm_s,complete"]
    for f, c, e, v, ok in zip(bands["nominal_hz"], bands["centre_hz"], bands["erp_dB"], bands["velocity_dB"],
                              bands["complete"]):
        rows.append(f"{f:g},{c:.6g},{'' if e is None else f'{e:.4f}'},{'' if v is None else f'{v:.4f}'},{int(ok)}")
    with staged(folder / "housing_bands.csv") as (tmp,):
        tmp.write_text("\n".join(rows) + "\n", encoding="utf-8")
