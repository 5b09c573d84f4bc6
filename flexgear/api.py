"""The Python API, for notebooks and scripts (docs/api.md).

    import flexgear as fg
    case = fg.load_case("cases/three_speed_gearbox.toml")
    res = fg.simulate(case, model="equivalent", end_time=0.5)   # a Result, in memory
    res["mesh/third/normal"]; res.time; res.to_dataframe(); res.plot_speeds()
    modes = fg.modes(case)                                       # Modes: .system, .shafts
    cmp = fg.bench(case, models=["rigid", "equivalent"])         # BenchResult
    table = fg.sweep("cases/six_speed_rattle_study.toml", workers=2)  # a pandas DataFrame

The functions run the same pipeline as the command line
(:mod:`flexgear.simulation.pipeline`, :mod:`flexgear.bench.compare`,
:mod:`flexgear.analysis.modes`) and report its outcomes as exceptions instead of
exit codes:

- bad input (a case file that does not load, an unknown model, a case a model
  cannot run, an end time that is not a finite time > 0 s) raises
  :class:`~flexgear.errors.CaseError` before anything is built;
- an output folder that cannot be written raises
  :class:`~flexgear.errors.OutputError`, also before anything is built;
- a solver failure raises :class:`~flexgear.errors.SimulationError` whose
  ``partial`` is the :class:`~flexgear.results.result.Result` of every sample
  before the failure (status ``"diverged: <reason>"``);
- SIGINT (Ctrl-C, a notebook's "interrupt kernel") or SIGTERM during a solve
  raises :class:`~flexgear.errors.SimulationInterrupted` (a SimulationError)
  with ``partial`` (status ``"interrupted"``) and ``signum``.

Everything heavy (numpy, Exudyn, matplotlib, h5py) is imported inside the
functions: ``import flexgear`` stays cheap.
"""
from __future__ import annotations

import math
import numbers
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from flexgear.errors import CaseError, SimulationError, SimulationInterrupted

if TYPE_CHECKING:  # pragma: no cover - for type checkers only
    from flexgear.analysis.modes import Mode
    from flexgear.model.case import Case
    from flexgear.results.result import Result

__all__ = ["load_case", "load_result", "simulate", "modes", "bench", "sweep", "Modes", "BenchResult"]

#: Models from the most detailed to the cheapest: the default bench reference is
#: the first of these that is benched.
DETAIL_ORDER = ("modal", "equivalent", "rigid", "torsional")
FORMULATIONS = ("superelement", "ffrf")


# --------------------------------------------------------------------------- #
# input checks
# --------------------------------------------------------------------------- #
def load_case(path: str | os.PathLike) -> Case:
    """Read and validate a TOML case file (docs/case-format.md).

    Parameters
    ----------
    path : path of the case file

    Returns
    -------
    Case
        frozen, SI units, ``source`` set to ``Path(path)``

    Raises
    ------
    CaseError
        the file cannot be read, is not TOML or breaks a rule of the schema
        (``file: field: reason``)
    """
    from flexgear.model.case import load_case as _load
    return _load(path)


def load_result(path: str | os.PathLike) -> Result:
    """Read a saved result (``result.h5`` or the folder holding it); see
    :func:`flexgear.results.result.load_result`."""
    from flexgear.results.result import load_result as _load
    return _load(path)


def _case(case: Case | str | os.PathLike) -> Case:
    """``case`` itself, or the case loaded from a path."""
    from flexgear.model.case import Case
    if isinstance(case, Case):
        return case
    if isinstance(case, (str, os.PathLike)):
        return load_case(case)
    raise TypeError(f"case must be a Case or the path of a case file, got {type(case).__name__}")


def _file(case: Case) -> str:
    return str(case.source) if case.source is not None else "<case>"


def _model(case: Case, model: Any, field_name: str = "model") -> str:
    from flexgear.builders.registry import BUILDERS
    if not isinstance(model, str) or model not in BUILDERS:
        raise CaseError(_file(case), field_name, f"unknown model {model!r}; choose from {', '.join(BUILDERS)}")
    return model


def _end_time(case: Case, end_time: Any) -> float | None:
    """``end_time`` as a float [s], or None for the case's own."""
    if end_time is None:
        return None
    if isinstance(end_time, bool) or not isinstance(end_time, numbers.Real):
        raise CaseError(_file(case), "end_time", f"must be a time in s, got {end_time!r}")
    value = float(end_time)
    if not (math.isfinite(value) and value > 0.0):
        raise CaseError(_file(case), "end_time", f"must be a finite time > 0 s, got {end_time!r}")
    return value


def _positive_int(case: Case, value: Any, field_name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise CaseError(_file(case), field_name, f"must be an integer >= 1, got {value!r}")
    return int(value)


def _with_case(result: Result | None, case: Case) -> Result | None:
    """``result`` with ``info["case"]`` and ``info["case_file"]``, as the pipeline
    saves it."""
    if result is None:
        return None
    from flexgear.results.result import Result
    info = dict(result.info)
    info["case"] = case.name
    info["case_file"] = str(case.source) if case.source else None
    return Result(model=result.model, time=result.time, channels=result.channels, units=result.units, info=info)


# --------------------------------------------------------------------------- #
# simulate
# --------------------------------------------------------------------------- #
def simulate(case: Case | str | os.PathLike, model: str = "equivalent", end_time: float | None = None,
             out: str | os.PathLike | None = None, progress: bool = False,
             formulation: str | None = None) -> Result:
    """Build and simulate one model of a case.

    Parameters
    ----------
    case : a loaded :class:`~flexgear.model.case.Case`, or the path of a case file
    model : ``"rigid"``, ``"equivalent"`` or ``"modal"``
    end_time : simulated time [s], finite and > 0 (default: the case's
        ``solver.end_time_s``)
    out : if given, an output folder: like ``flexgear run --out DIR`` the run
        writes ``DIR/<model>/result.h5``, ``summary.json`` and the PNG plots
        (also when it fails: then the error is raised after the files are
        written); ``None`` keeps everything in memory
    progress : a progress bar on stderr
    formulation : the modal model's formulation, ``"superelement"`` or
        ``"ffrf"`` (default: the case's ``solver.modal_formulation``)

    Returns
    -------
    Result
        every channel (README "Results"), ``info["status"] == "completed"``,
        ``info["case"]`` the case name; equal to what ``out`` would hold.

    Raises
    ------
    CaseError
        before anything is built: an unknown model or formulation, a case
        the model cannot run, a bad ``end_time``, a case file that does not load
    OutputError
        before anything is built: ``out`` cannot be created or written
    SimulationInterrupted
        SIGINT / SIGTERM during the solve; ``.partial`` holds every sample so
        far (status ``"interrupted"``), ``.signum`` the signal
    SimulationError
        the solver failed; ``.partial`` holds every sample before the failure
        (status ``"diverged: <reason>"``; possibly zero samples)
    """
    case = _case(case)
    model = _model(case, model)
    end = _end_time(case, end_time)
    if formulation is not None and formulation not in FORMULATIONS:
        raise CaseError(_file(case), "formulation",
                        f"unknown formulation {formulation!r}; choose from {', '.join(FORMULATIONS)}")
    from flexgear.simulation.pipeline import check_models, prepare_output, run_model
    builder = check_models(case, [model], formulation)[model]
    if out is not None:
        prepare_output(out, [model])
        run = run_model(case, model, out, end, progress=progress, builder=builder)
        if run.interrupted:
            raise SimulationInterrupted(run.message, partial=run.result, signum=run.exit_code - 128)
        if run.exit_code:
            raise SimulationError(run.message, partial=run.result)
        return run.result
    from flexgear.simulation.runner import run
    built = builder.build(case)
    try:
        result = run(built, case.solver, end_time=end, progress=progress)
    except SimulationError as err:  # SimulationInterrupted too
        err.partial = _with_case(err.partial, case)
        raise
    return _with_case(result, case)


# --------------------------------------------------------------------------- #
# modes
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class Modes:
    """Natural frequencies of a case: each shaft alone and the whole gearbox.

    Attributes
    ----------
    model : the model whose matrices were used
    case : the case name
    system : the gearbox linearised about the engaged gear (loaded meshes as
        linear springs, disengaged loose gears free), lowest first: each
        :class:`~flexgear.analysis.modes.Mode` has ``hz`` [Hz], ``kind``
        (``"bending"``, ``"torsion"``, ``"axial"``: the largest share of its
        kinetic energy) and ``shares``
    shafts : ``{shaft: {"free_free": {kind_hz: [Hz, ...]}, "supported": {...}}}``,
        each shaft with its gears, without (free-free) and on its bearings;
        ``kind_hz`` is ``bending_hz``, ``torsion_hz``, ``axial_hz``; an x/y
        bending pair is listed once
    shapes : the system modes' shapes when asked for (``modes(...,
        shapes=True)`` or a folder), else ``None``: a
        :class:`~flexgear.analysis.shape_export.ModeShapes` —
        ``shapes.modes[k]`` (its own Mode: for the modal model computed
        without the fixed-interface cutoff, so it may differ slightly from
        ``system[k]``), ``shapes.shafts[name].z`` (stations [m]) and
        ``.motion`` ((n_modes, n_stations, 6): u_x, u_y, u_z, θ_x, θ_y, θ_z),
        ``shapes[k]`` (mode k's ``{shaft: (n_stations, 6)}``); not part of
        :meth:`as_dict` or :meth:`to_dataframe`
    """

    model: str
    case: str
    system: list[Mode] = field(default_factory=list)
    shafts: dict[str, dict[str, dict[str, list[float]]]] = field(default_factory=dict)
    shapes: Any = field(default=None, compare=False, repr=False)  # ModeShapes | None

    def write_shapes(self, folder: str | os.PathLike) -> list[Path]:
        """Write the mode-shape files into ``folder`` (created if needed):
        ``modes_<model>_<shaft>.png`` per shaft, and for the modal model
        ``modes_modal_<shaft>.vtu`` per shaft (Tet10 mesh, one displacement
        vector ``mode_<k>_<hz>Hz`` per mode, for ParaView's *Warp By Vector*);
        :mod:`flexgear.analysis.shape_export`. Each file is written atomically.

        Returns
        -------
        list of Path
            the files written

        Raises
        ------
        ValueError
            the modes were computed without shapes (``modes(..., shapes=True)``)
        OutputError
            ``folder`` is a file or cannot be created or written
        """
        if self.shapes is None:
            raise ValueError("these modes were computed without shapes: use fg.modes(case, ..., shapes=True)")
        from flexgear.simulation.pipeline import prepare_output
        return self.shapes.write(prepare_output(folder))

    def as_dict(self) -> dict:
        """Plain JSON types: ``{"model", "case", "system": [{hz, kind, shares}], "shafts"}``."""
        return {"model": self.model, "case": self.case, "system": [m.as_dict() for m in self.system],
                "shafts": self.shafts}

    def to_dataframe(self):
        """Every frequency as one row of a :class:`pandas.DataFrame` (needs pandas).

        Returns
        -------
        pandas.DataFrame
            columns ``part`` (``"system"`` or the shaft name), ``condition``
            (``"engaged"`` for the system, ``"free_free"`` or ``"supported"``
            for a shaft), ``kind``, ``hz`` [Hz] and the kinetic-energy shares
            ``bending``, ``torsion``, ``axial`` [-] (system modes; NaN for the
            shaft lists, which keep no shares); system modes first, lowest
            first, then per shaft and condition by kind and frequency.
        """
        from flexgear.results.result import _optional
        pd = _optional("pandas", "Modes.to_dataframe()")
        nan = float("nan")
        rows = [{"part": "system", "condition": "engaged", "kind": m.kind, "hz": m.hz,
                 **{k: m.shares.get(k, nan) for k in ("bending", "torsion", "axial")}} for m in self.system]
        for shaft, conditions in self.shafts.items():
            for condition, per_kind in conditions.items():
                for key, values in per_kind.items():
                    rows += [{"part": shaft, "condition": condition, "kind": key.removesuffix("_hz"), "hz": hz,
                              "bending": nan, "torsion": nan, "axial": nan} for hz in values]
        return pd.DataFrame(rows, columns=["part", "condition", "kind", "hz", "bending", "torsion", "axial"])


def modes(case: Case | str | os.PathLike, model: str = "equivalent", count: int = 20,
          shapes: bool | str | os.PathLike = False) -> Modes:
    """Natural frequencies of each shaft and of the linearised gearbox, and
    optionally the mode shapes (``flexgear modes [--shapes DIR]``; the method:
    :mod:`flexgear.analysis.modes`, :mod:`flexgear.analysis.shape_export`).

    Parameters
    ----------
    case : a loaded case, or the path of a case file
    model : the model whose mass and stiffness are used (``"rigid"``,
        ``"equivalent"``, ``"modal"``; the modal model's superelement matrices
        also for ``modal_formulation = "ffrf"``)
    count : number of system modes (the lowest)
    shapes : ``False`` (default): frequencies only; ``True``: also
        :attr:`Modes.shapes`, each shaft's station motion in each system mode;
        a folder: that too, and the files of :meth:`Modes.write_shapes`
        written there (PNG plots for every model, VTU meshes for the modal
        model). The modal model's shapes come from its superelement without
        the fixed-interface cutoff (every station kept), and its VTUs redo each
        shaft's Craig-Bampton reduction to get the nodal shapes (about as long
        as building the basis the first time)

    Returns
    -------
    Modes
        ``.system`` (list of modes), ``.shafts`` (dict), ``.shapes``,
        ``.to_dataframe()``, ``.write_shapes(folder)``

    Raises
    ------
    CaseError
        an unknown model, a ``count`` below 1, a case the model cannot build
    OutputError
        the ``shapes`` folder cannot be written; before anything is built
    """
    case = _case(case)
    model = _model(case, model)
    count = _positive_int(case, count, "count")
    folder = None
    if not isinstance(shapes, bool):
        if not isinstance(shapes, (str, os.PathLike)):
            raise TypeError(f"shapes must be True, False or a folder, got {type(shapes).__name__}")
        from flexgear.simulation.pipeline import prepare_output
        folder = prepare_output(shapes)
    from flexgear.analysis.modes import shaft_modes, system_modes
    from flexgear.builders.registry import get_builder
    builder = get_builder(model)
    builder.check(case)
    if hasattr(builder, "formulation"):
        builder.formulation = "superelement"  # the same basis; the linear matrices are its own
    system = list(system_modes(case, builder, n=count))
    per_shaft = shaft_modes(case, builder)
    found = None
    if shapes is not False:
        from flexgear.analysis.shape_export import mode_shapes, shape_builder
        found = mode_shapes(case, shape_builder(model) if model == "modal" else builder, n=count)
    result = Modes(model=model, case=case.name, system=system, shafts=per_shaft, shapes=found)
    if folder is not None:
        result.write_shapes(folder)
    return result


# --------------------------------------------------------------------------- #
# bench
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class BenchResult:
    """Several models of one case side by side (``flexgear bench``).

    Attributes
    ----------
    comparison : the content of ``comparison.json``: ``reference``,
        ``models`` (run times, status), ``channels`` (per channel and model
        peak / RMS / peak-to-peak / mean and the relative differences to the
        reference), ``rattle`` (per rattling pair and model), ``excluded``
        (models without any sample)
    results : ``{model: Result}`` of every model run (those without samples too)
    report : the text of ``report.md``
    folder : where the files are, or ``None`` when they were written into a
        temporary folder that is gone
    """

    comparison: dict
    results: dict[str, Result]
    report: str
    folder: Path | None = None

    def __getitem__(self, key: str) -> Any:
        """``cmp["channels"]``: a key of :attr:`comparison`."""
        return self.comparison[key]

    @property
    def reference(self) -> str:
        """The model the others are compared with."""
        return self.comparison["reference"]

    def to_dataframe(self):
        """Per channel and model statistics as a :class:`pandas.DataFrame`.

        Returns
        -------
        pandas.DataFrame
            index (``channel``, ``model``); columns ``unit``, ``peak``
            (max |x|), ``rms``, ``peak_to_peak``, ``mean`` in the channel's
            unit, ``peak_rel_diff`` and ``rms_rel_diff`` against the
            reference [-], ``peaks_above_threshold`` (force channels of meshes
            and bearings; NaN for the others)
        """
        from flexgear.results.result import _optional
        pd = _optional("pandas", "BenchResult.to_dataframe()")
        columns = ["unit", "peak", "rms", "peak_to_peak", "mean", "peak_rel_diff", "rms_rel_diff",
                   "peaks_above_threshold"]
        rows, index = [], []
        for channel, row in self.comparison["channels"].items():
            for model, st in row.items():
                if model == "unit":
                    continue
                index.append((channel, model))
                rows.append([row["unit"]] + [st.get(c, float("nan")) for c in columns[1:]])
        return pd.DataFrame(rows, columns=columns,
                            index=pd.MultiIndex.from_tuples(index, names=["channel", "model"]))


def _same_as_file(case: Case) -> bool:
    """True if ``case`` is what its source file holds (bench reruns the file)."""
    try:
        return load_case(case.source) == case
    except (CaseError, ValueError, TypeError):
        return False


def bench(case: Case | str | os.PathLike, models: Sequence[str] = ("rigid", "equivalent"),
          reference: str | None = None, out: str | os.PathLike | None = None,
          end_time: float | None = None, jobs: int | None = None,
          settle_time: float | None = None) -> BenchResult:
    """Run several models of a case in parallel processes and compare them
    (``flexgear bench``; :mod:`flexgear.bench.compare`).

    Parameters
    ----------
    case : the path of a case file, or a Case loaded from one and unchanged
        (each model runs in its own process, which loads the file)
    models : the models to run, each once
    reference : the model the others are compared with (default: the most
        detailed of ``models``: modal, then equivalent, then rigid)
    out : output folder for ``comparison.json``, ``report.md``, the figures and
        ``<model>/`` result folders; ``None`` writes them into a temporary
        folder that is removed once the results are read back
    end_time : simulated time [s], finite and > 0 (default: the case's)
    jobs : parallel processes (default: the core count)
    settle_time : start of the steady window every statistic is taken over [s]
        (default: the second half of the run; the window is in
        ``comparison["window"]``)

    Returns
    -------
    BenchResult
        ``.comparison`` (comparison.json), ``.results``, ``.report``,
        ``.to_dataframe()``

    Raises
    ------
    CaseError
        before any run: the case has no file or differs from it, an unknown or
        repeated model, a reference that is not benched, a bad ``end_time`` or
        ``jobs``, a case a model cannot run
    OutputError
        before any run: ``out`` cannot be written
    SimulationInterrupted
        a model run was interrupted (the others' folders are still written)
    SimulationError
        no model produced a sample
    """
    case = _case(case)
    if case.source is None:
        raise CaseError(_file(case), "<case>", "bench runs each model in its own process from the case file; "
                                               "this case has none: load it with load_case(path)")
    if not _same_as_file(case):
        raise CaseError(_file(case), "<case>", "this Case differs from its file, and bench runs each model "
                                               "from the file: write the changes into a case file")
    if isinstance(models, str):
        models = [m.strip() for m in models.split(",")]
    models = [_model(case, m, "models") for m in models]
    if not models:
        raise CaseError(_file(case), "models", "no model given")
    repeated = sorted({m for m in models if models.count(m) > 1})
    if repeated:
        raise CaseError(_file(case), "models", f"model(s) {', '.join(repeated)} given more than once")
    if reference is None:
        reference = next(m for m in DETAIL_ORDER + tuple(models) if m in models)
    elif reference not in models:
        raise CaseError(_file(case), "reference", f"reference {reference!r} is not one of the benched models "
                                                  f"{', '.join(models)}")
    end = _end_time(case, end_time)
    jobs = None if jobs is None else _positive_int(case, jobs, "jobs")
    if settle_time is not None and not (isinstance(settle_time, numbers.Real) and math.isfinite(settle_time)
                                        and settle_time >= 0.0):
        raise CaseError(_file(case), "settle_time", f"expected a finite time >= 0 s, got {settle_time!r}")
    if out is not None:
        return _bench_into(case, models, reference, Path(out), end, jobs, keep=True, settle_time=settle_time)
    with tempfile.TemporaryDirectory(prefix="flexgear-bench-") as tmp:
        return _bench_into(case, models, reference, Path(tmp), end, jobs, keep=False, settle_time=settle_time)


def _bench_into(case: Case, models: list[str], reference: str, out: Path, end_time: float | None,
                jobs: int | None, keep: bool, settle_time: float | None = None) -> BenchResult:
    from flexgear.bench.compare import bench as run_bench
    from flexgear.results.result import RESULT_FILE, load_result
    comparison = run_bench(case.source, models, reference, out, end_time=end_time, jobs=jobs,
                           settle_time=settle_time)
    results = {m: load_result(out / m) for m in models if (out / m / RESULT_FILE).is_file()}
    report = (out / "report.md").read_text(encoding="utf-8")
    return BenchResult(comparison=comparison, results=results, report=report, folder=out if keep else None)


# --------------------------------------------------------------------------- #
# interference and layout
# --------------------------------------------------------------------------- #
def interference(case: Case | str | os.PathLike, model: str = "equivalent", mesh_harmonics=(1, 2, 3),
                 engine_orders=None, near: float = 0.05):
    """The interference (Campbell-type) diagram of a case (``flexgear interference``;
    :mod:`flexgear.analysis.interference`): the system modes of every engaged-gear
    state against the mesh frequencies and engine orders over the case's speed range.

    Parameters
    ----------
    case : a loaded case, or the path of a case file
    model : the model whose linearised modes are used
    mesh_harmonics : multiples of each mesh frequency drawn
    engine_orders : engine orders drawn (default: 1, 2, 3 × the case's order)
    near : relative distance [-] within which a line counts as a near miss

    Returns
    -------
    Interference
        ``.states``, ``.crossings``, ``.inside()``, ``.as_dict()``, ``.figure()``,
        ``.save(path)``

    Raises
    ------
    CaseError
        an unknown model, a case without an engine speed range, a case the model
        cannot build
    """
    case = _case(case)
    model = _model(case, model)
    from flexgear.analysis.interference import has_speed_range
    from flexgear.analysis.interference import interference as diagram
    from flexgear.builders.registry import get_builder
    if not has_speed_range(case):
        raise CaseError(_file(case), "engine", "the interference diagram needs an engine with a speed above 0")
    builder = get_builder(model)
    builder.check(case)
    if hasattr(builder, "formulation"):
        builder.formulation = "superelement"
    return diagram(case, builder, mesh_harmonics=mesh_harmonics, engine_orders=engine_orders, near=near)


def layout_figure(case: Case | str | os.PathLike):
    """The gearbox layout sketch of a case (x–y view and side view along z;
    :mod:`flexgear.results.layout`) as a matplotlib Figure."""
    from flexgear.results.layout import layout_figure as figure
    return figure(_case(case))


def save_layout_figure(case: Case | str | os.PathLike, path: str | os.PathLike) -> Path:
    """Write the layout sketch of a case to ``path`` (PNG, SVG, PDF; atomic) and return the path."""
    from flexgear.results.layout import save_layout_figure as save
    return save(_case(case), path)



# --------------------------------------------------------------------------- #
# parameter studies
# --------------------------------------------------------------------------- #
def sweep(study, out: str | os.PathLike | None = None, workers: int | None = None, scheduler: str | None = None,
          resume: bool = False, keep_results: bool = False, progress: bool = False):
    """Run a parameter study on dask.distributed (docs/study-format.md) and return
    its table as a pandas DataFrame (one row per point × unloaded gear pair;
    :mod:`flexgear.study.table`).

    Parameters
    ----------
    study : the path of a study file, or a loaded :class:`~flexgear.study.spec.Study`
    out : output folder (default: ``results/<study name>``): study.parquet, study.csv,
        figures, report.md, points/<key>/summary.json
    workers : local worker processes, one thread each (default: the usable cores)
    scheduler : address of an existing Dask scheduler instead (``tcp://host:8786``)
    resume : skip the points already done in ``out``
    keep_results : keep each point's result.h5
    progress : progress bar on stderr

    Raises
    ------
    StudyError
        (a :class:`~flexgear.errors.CaseError`) for a bad study file or point, before anything runs
    flexgear.study.execute.SweepInterrupted
        on Ctrl-C, with ``table`` of the points finished
    """
    from flexgear.study.spec import Study, load_study
    from flexgear.study.execute import sweep as _sweep
    if not isinstance(study, Study):
        study = load_study(study)
    folder = Path(out) if out is not None else Path("results") / study.name
    return _sweep(study, folder, workers=workers, scheduler=scheduler, resume=resume,
                  keep_results=keep_results, progress=progress)
