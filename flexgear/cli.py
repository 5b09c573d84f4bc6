"""Command line: ``flexgear run | validate | modes | interference | plot-layout | bench | sweep | fatigue | diagnose``.

    flexgear --version
    flexgear [-v | -vv] COMMAND ...
    flexgear validate CASE [--model rigid|equivalent|modal|torsional|all]
    flexgear run CASE [--model rigid|equivalent|modal|torsional|all] [--formulation superelement|ffrf] [--out DIR]
                 [--end-time T] [--quiet]
    flexgear modes CASE [--model rigid|equivalent|modal|torsional] [--count N] [--json] [--shapes DIR]
    flexgear interference CASE [--model rigid|equivalent|modal|torsional] [--out FILE.png] [--json]
    flexgear plot-layout CASE [--out FILE.png]
    flexgear bench CASE [--models torsional,rigid,equivalent,modal] [--reference modal] [--out DIR] [--end-time T] [--jobs N]
    flexgear sweep STUDY [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume] [--keep-results] [--quiet]
    flexgear fatigue RESULT --section S [--ultimate-MPa X] [--stress von_mises|shear] [--settle T] [--survival P]
                     [--log10-std S] [--mean-correction goodman|gerber|none] [--below-knee none|haibach|basquin]
                     [--vehicle-speed-kmh V] [--json]
    flexgear diagnose RESULT --channel CH --shaft S [--teeth Z] [--modulating-order M] [--harmonics H]
                      [--sidebands K] [--window blackmanharris|hann|hamming|rectangular] [--settle T] [--json]

``sweep`` runs a parameter study (docs/study-format.md) on dask.distributed: every
point is resolved and validated first (exit 2 naming axis, value and field), then
run on a LocalCluster of N single-threaded worker processes or on the cluster at
ADDRESS; each finished point is kept, a failed point is recorded (exit 3 at the
end), Ctrl-C keeps what finished (exit 130) and ``--resume`` runs only what is
missing.

``-v`` / ``--verbose`` (before or after the command; twice for DEBUG) sets the
``flexgear`` logger to INFO: diagnostics that are not results (what is being
built, how many modes were computed) go to stderr as ``flexgear: LEVEL: ...``.

``validate`` loads the case and asks each chosen model (default: all) whether it
can run it. ``run`` checks the same, and that the output folder can be written,
before anything is built; it then writes DIR/<model>/result.h5 and summary.json
(default DIR: ``results/<case name>``) for every model, whatever the outcome, plus
PNG plots unless interrupted, and prints the folder. With ``--model all`` each
model succeeds or fails on its own; an interrupt stops the remaining ones.

Exit codes (the worst over the models of a run):

    0    done
    2    bad input: case file, option value (argparse usage errors included),
         a case a model cannot run, an output folder that cannot be written;
         one line ``error: ...`` on stderr, nothing simulated
    3    the solver failed (status "diverged: ..."; the samples before the
         failure are kept)
    130  interrupted by SIGINT (Ctrl-C), 143 by SIGTERM: the run stops after the
         current step, keeps every sample so far (status "interrupted") and
         draws no plots
"""
from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
from pathlib import Path

from flexgear.errors import CaseError, OutputError, SimulationError, SimulationInterrupted

EXIT_BAD_INPUT = 2
EXIT_FAILED = 3

log = logging.getLogger("flexgear")


def _plural(n: int, word: str, plural: str | None = None) -> str:
    """``"1 mesh"``, ``"2 meshes"``, ``"0 shafts"``."""
    return f"{n} {word if n == 1 else (plural or word + 's')}"


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is at the time of the record (so that a
    redirected or captured stderr gets it)."""

    def __init__(self):
        super().__init__()

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ sets it; the property always reads sys.stderr
        pass


def configure_logging(verbosity: int) -> None:
    """The ``flexgear`` logger's level: WARNING, INFO (``-v``), DEBUG (``-vv``),
    with one stderr handler ``flexgear: LEVEL: message`` (replaced, not added, on
    every call)."""
    logger = logging.getLogger("flexgear")
    for h in list(logger.handlers):
        if isinstance(h, _StderrHandler):
            logger.removeHandler(h)
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("flexgear: %(levelname)s: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(logging.DEBUG if verbosity >= 2 else logging.INFO if verbosity == 1 else logging.WARNING)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (exit 2, like every bad input)."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends ``(default: X)`` to an option's help when it has a real default;
    options whose default is ``None`` (taken from the case) or a flag say their
    default in their own help text."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "(default" in text or action.default in (None, False, argparse.SUPPRESS):
            return text
        return super()._get_help_string(action)


def version() -> str:
    """The installed distribution's version (importlib.metadata), or
    ``flexgear.__version__`` when flexgear runs from a source tree that is not
    installed."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version
    try:
        return dist_version("flexgear")
    except PackageNotFoundError:
        from flexgear import __version__
        return __version__


def _end_time(text: str) -> float:
    """``--end-time``: a finite time > 0 [s]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite time > 0 s, got {text}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


class _Terminated(BaseException):
    """SIGTERM outside a solve (while loading or building): unwinds like Ctrl-C."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signum)


def _raise_terminated(signum, frame):
    raise _Terminated(signum)


def _load(path: str):
    from flexgear.model.case import load_case
    return load_case(path)


def _models(choice: str) -> list[str]:
    from flexgear.builders.registry import BUILDERS
    return list(BUILDERS) if choice == "all" else [choice]


def cmd_validate(args) -> int:
    from flexgear.builders.registry import get_builder
    case = _load(args.case)
    models = _models(args.model)
    refused = {}
    for model in models:
        try:
            get_builder(model).check(case)
        except CaseError as err:
            refused[model] = err
    if refused:
        for err in refused.values():
            print(f"error: {err}", file=sys.stderr)
        fine = [m for m in models if m not in refused]
        print(f"{args.case}: cannot run with {', '.join(refused)}"
              + (f"; ok for {', '.join(fine)}" if fine else ""), file=sys.stderr)
        return EXIT_BAD_INPUT
    gb = case.gearbox
    print(f"{args.case}: ok for {', '.join(models)} — case {case.name!r}: {_plural(len(gb.shafts), 'shaft')}, "
          f"{_plural(len(gb.gears), 'gear')}, {_plural(len(gb.meshes), 'mesh', 'meshes')}, "
          f"{_plural(len(gb.bearings), 'bearing')}, {_plural(len(gb.synchronizers), 'synchronizer')}; "
          f"{case.solver.end_time:g} s at h = {case.solver.step_size:g} s")
    return 0


def _fmt(value, spec: str, none: str = "–") -> str:
    return none if value is None else format(value, spec)


def _report(run) -> None:
    """One line per model run on stdout; the error of a failed one on stderr."""
    info, r = run.result.info, run.result
    if run.message:
        print(f"{'interrupted' if run.interrupted else 'error'}: {run.message}", file=sys.stderr)
    if run.exit_code == 0:
        print(f"{run.model}: {_fmt(info.get('simulated_time_s'), '.4g')} s simulated in "
              f"{_fmt(info.get('wall_time_s'), '.2f')} s wall ({_fmt(info.get('us_per_step'), '.1f')} µs/step, "
              f"{info.get('dof')} DOF) -> {run.folder}")
    elif r.samples:
        print(f"{run.model}: {run.status.split(':')[0]}; kept {_plural(r.samples, 'sample')} up to t = {r.time[-1]:.6g} s "
              f"-> {run.folder}")
    else:
        print(f"{run.model}: {run.status.split(':')[0]} before the first sample; status in "
              f"{run.folder / 'summary.json'}")


def cmd_run(args) -> int:
    from flexgear.simulation.pipeline import check_models, prepare_output, run_model
    case = _load(args.case)
    models = _models(args.model)
    out = Path(args.out) if args.out else Path("results") / case.name
    # bad input is found before anything is built (and before the folder is made)
    builders = check_models(case, models, args.formulation)
    prepare_output(out, models)
    code = 0
    for i, model in enumerate(models):
        run = run_model(case, model, out, args.end_time, progress=not args.quiet, builder=builders[model])
        _report(run)
        code = max(code, run.exit_code)
        if run.interrupted:
            if models[i + 1:]:
                print(f"not run: {', '.join(models[i + 1:])}", file=sys.stderr)
            break
    print(f"results in {out.resolve()}")
    return code


#: The rigid model's shafts do not bend: its "bending" modes are rigid shafts (and
#: loose gears on their bushings) translating and tilting on their bearings.
RIGID_NOTE = ("rigid model: shafts do not bend; 'lateral' = a rigid shaft (or a loose gear on its bushing) "
              "translating / tilting on its bearings, reported as kind 'bending' in --json")


def _kind_label(model: str, kind: str) -> str:
    return "lateral" if model == "rigid" and kind == "bending" else kind


def _modes_builder(model: str):
    from flexgear.builders.registry import get_builder
    builder = get_builder(model)
    if hasattr(builder, "formulation"):
        builder.formulation = "superelement"  # the same basis; the linear matrices are its own
    return builder


def _interference(case, builder):
    """The interference diagram, or None for a case whose engine does not turn."""
    from flexgear.analysis.interference import has_speed_range, interference
    if not has_speed_range(case):
        log.info("no interference diagram: the engine does not turn")
        return None
    return interference(case, builder)


def _crossing_lines(diagram, model: str, loaded_only: bool) -> list[str]:
    """One line per crossing inside the operating range (loaded meshes and engine
    orders only with ``loaded_only``)."""
    lines = []
    for st in diagram.states:
        lo, hi = st.rpm_range
        mine = [c for c in diagram.inside() if c.state == st.label and (c.loaded or not loaded_only)]
        lines.append(f"    {st.label}: {lo:.0f}-{hi:.0f} rpm, {_plural(len(mine), 'crossing')}")
        for c in mine:
            lines.append(f"      {c.rpm:7.0f} rpm  {c.mode_hz:8.1f} Hz  {_kind_label(model, c.mode_kind):<8} "
                         f"{c.excitation}{'' if c.loaded else ' (idle pair)'}")
    return lines


def _housing_modes(case, count: int, folder):
    """The case's housing modes (None without a housing); with ``folder`` and a
    finite-element housing, its free and mounted mode shapes written there as VTU."""
    if case.housing is None:
        return None
    from flexgear.analysis.housing_modes import housing_modes, write_housing_mode_shapes
    from flexgear.model.housing import FE_KINDS
    log.info("housing modes (%s)", case.housing.kind)
    if folder is not None and case.housing.kind in FE_KINDS:
        return write_housing_mode_shapes(case, folder, n=count)
    return housing_modes(case, n=count)


def _housing_lines(h) -> list[str]:
    """The "housing" section of ``flexgear modes``."""
    hz = lambda values: ", ".join(f"{v:.1f}" for v in values) + " Hz" if values else "none"  # noqa: E731
    head = f"  housing ({h.kind}, {_plural(h.coordinates, 'coordinate')}"
    if h.cutoff_hz is not None:
        head += (f"; Craig-Bampton, modes below the cutoff {h.cutoff_hz:.0f} Hz, within 0.5 % of the full "
                 f"FE model below the band {h.band_hz:.0f} Hz, upper bounds above it")
    lines = [head + "):"]
    if h.free_hz or h.kind != "rigid":
        lines.append(f"    free-free ({_plural(h.rigid_body_modes, 'rigid-body mode')} at ~0 Hz left out): "
                     f"{hz(h.free_hz)}")
    else:
        lines.append(f"    free-free: a rigid body, {_plural(h.rigid_body_modes, 'rigid-body mode')} at 0 Hz only")
    lines.append(f"    on its mounts (springs to ground, gearbox not attached): {hz(h.mounted_hz)}")
    lines.append("    note: not coupled into the system modes above (there the bearings on the housing are "
                 "springs to ground)")
    return lines


def cmd_modes(args) -> int:
    import json

    from flexgear.analysis.modes import shaft_modes, system_modes
    case = _load(args.case)
    folder = None
    if args.shapes is not None:  # checked before anything is built
        from flexgear.simulation.pipeline import prepare_output
        folder = prepare_output(Path(args.shapes))
    builder = _modes_builder(args.model)
    log.info("building the %s model of %s", args.model, case.name)
    shafts = shaft_modes(case, builder)
    system = system_modes(case, builder, n=args.count)
    diagram = _interference(case, builder)
    written = []
    if folder is not None:
        from flexgear.analysis.shape_export import mode_shapes, shape_builder
        shapes = mode_shapes(case, shape_builder(args.model) if args.model == "modal" else builder, n=args.count)
        written = shapes.write(folder)
    housing = _housing_modes(case, args.count, folder)
    if housing is not None:
        written = list(written) + [Path(f) for f in housing.files]
    if args.json:
        out = {"model": args.model,
               "shafts": {name: {**d["free_free"], "supported": d["supported"]} for name, d in shafts.items()},
               "system": [m.as_dict() for m in system]}
        if args.model == "rigid":
            out["note"] = RIGID_NOTE
        if diagram is not None:
            out["interference"] = {
                "states": [{"label": st.label, "time_s": st.time, "engaged": list(st.engaged),
                            "rpm_range": list(st.rpm_range)} for st in diagram.states],
                "crossings": [c.as_dict() for c in diagram.inside()]}
        if housing is not None:
            out["housing"] = housing.as_dict()
        if folder is not None:
            out["shapes"] = {"folder": str(folder.resolve()), "files": [p.name for p in written]}
        print(json.dumps(out, indent=2))
        return 0
    print(f"{case.name}: natural frequencies, {args.model} model [Hz]")
    for name, d in shafts.items():
        for label in ("free_free", "supported"):
            parts = "; ".join(f"{_kind_label(args.model, k[:-3])} " + ", ".join(f"{v:.1f}" for v in vals[:4])
                              for k, vals in d[label].items() if vals)
            if parts:  # a rigid shaft has no free-free mode
                print(f"  shaft {name:<12} {label:<10} {parts}")
    if args.model == "modal":
        info = builder.build(case).info["shafts"]
        print("  Craig-Bampton check, free-free (rigid zeros dropped):")
        for name, d in info.items():
            full = [f for f in d["full_fe_free_free_hz"] or [] if f > 1.0]
            red = [f for f in d["reduced_free_free_hz"] or [] if f > 1.0]
            print(f"    {name:<12} full FE {', '.join(f'{f:.1f}' for f in full[:6])}")
            print(f"    {'':<12} reduced {', '.join(f'{f:.1f}' for f in red[:6])}")
    print("  system (engaged gear, loaded meshes linearised):")
    for i, m in enumerate(system, 1):
        print(f"    {i:2d}  {m.hz:9.1f} Hz  {_kind_label(args.model, m.kind):<8} " +
              " ".join(f"{_kind_label(args.model, k)} {v:.2f}" for k, v in m.shares.items()))
    if args.model == "rigid":
        print(f"  note: {RIGID_NOTE.split(', reported')[0]}")
    if diagram is not None:
        print("  interference: crossings inside the operating range, loaded meshes and engine orders "
              "(engaged synchronizers locked):")
        for line in _crossing_lines(diagram, args.model, loaded_only=True):
            print(line)
        idle = sum(not c.loaded for c in diagram.inside())
        near = sum(c.kind == "near" for c in diagram.crossings)
        if idle or near:
            print(f"    + {_plural(idle, 'crossing')} of idle pairs, {_plural(near, 'near miss', 'near misses')} "
                  f"(±{diagram.near:.0%}): flexgear interference {args.case} --model {args.model}")
    if housing is not None:
        for line in _housing_lines(housing):
            print(line)
    if folder is not None:
        kinds = "PNG plots and VTU meshes" if args.model == "modal" else "PNG plots"
        if housing is not None and housing.files:
            kinds += ", the housing's VTU meshes"
        print(f"mode shapes ({kinds}, {_plural(len(written), 'file')}) in {folder.resolve()}")
    return 0


def _figure_file(path: Path) -> Path:
    """An output figure file: its suffix a format matplotlib writes, its folder
    created and writable (OutputError otherwise), before anything is computed."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from flexgear.simulation.pipeline import prepare_output
    formats = FigureCanvasAgg(Figure()).get_supported_filetypes()
    suffix = path.suffix.lstrip(".").lower()
    if suffix not in formats:
        raise OutputError(f"{path}: the file name must end in an image format matplotlib writes "
                          f"({', '.join('.' + f for f in ('png', 'pdf', 'svg'))}, ...), got "
                          f"{path.suffix or 'no suffix'!r}")
    if path.is_dir():
        raise OutputError(f"{path} is a folder, not a file")
    prepare_output(path.parent if str(path.parent) else Path("."))
    return path


def cmd_interference(args) -> int:
    import json

    from flexgear.analysis.interference import save_interference_figure
    from flexgear.analysis.interference import has_speed_range
    case = _load(args.case)
    if not has_speed_range(case):
        raise CaseError(args.case, "engine.mean_speed_rpm", "an interference diagram needs an engine that turns")
    out = _figure_file(Path(args.out) if args.out else Path("results") / case.name / f"interference_{args.model}.png")
    builder = _modes_builder(args.model)
    builder.check(case)
    diagram = _interference(case, builder)
    save_interference_figure(diagram, out)
    if args.json:
        print(json.dumps({**diagram.as_dict(), "figure": str(out.resolve())}, indent=2))
        return 0
    print(f"{case.name}: interference diagram, {args.model} model (engaged synchronizers locked): "
          f"{_plural(len(diagram.states), 'state')}, modes up to {diagram.max_hz:.0f} Hz")
    for line in _crossing_lines(diagram, args.model, loaded_only=False):
        print(line)
    near = [c for c in diagram.crossings if c.kind == "near"]
    if near:
        print(f"  near misses (within ±{diagram.near:.0%} of a mode in range):")
        for c in near:
            print(f"    {c.state}: {c.excitation} meets {c.mode_hz:.1f} Hz at {c.rpm:.0f} rpm "
                  f"(outside; {c.separation:.1%} away in range)")
    if args.model == "rigid":
        print(f"  note: {RIGID_NOTE.split(', reported')[0]}")
    print(f"figure: {out.resolve()}")
    return 0


def cmd_plot_layout(args) -> int:
    from flexgear.results.layout import save_layout_figure
    case = _load(args.case)
    out = _figure_file(Path(args.out) if args.out else Path("results") / case.name / "layout.png")
    save_layout_figure(case, out)
    gb = case.gearbox
    print(f"{case.name}: layout of {_plural(len(gb.shafts), 'shaft')}, {_plural(len(gb.gears), 'gear')}, "
          f"{_plural(len(gb.meshes), 'mesh', 'meshes')} -> {out.resolve()}")
    return 0


def cmd_bench(args) -> int:
    from flexgear.bench.compare import bench
    from flexgear.builders.registry import BUILDERS
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    unknown = [m for m in models + [args.reference] if m not in BUILDERS]
    if unknown or not models:
        print(f"error: flexgear bench: unknown model(s) {', '.join(unknown) or '(none given)'}; "
              f"choose from {', '.join(BUILDERS)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out) if args.out else Path("results") / (_load(args.case).name + "_bench")
    comp = bench(args.case, models, args.reference, out, end_time=args.end_time, jobs=args.jobs)
    for name, m in comp["models"].items():
        print(f"{name:<11} {_fmt(m['wall_time_s'], '.2f')} s wall, {_fmt(m['us_per_step'], '.1f')} µs/step, "
              f"{m['ratio_to_reference']:.2f} x {comp['reference']}"
              + ("" if m.get("status") == "completed" else f"  ({m.get('status')})"))
    for name, status in comp.get("excluded", {}).items():
        print(f"{name:<11} not compared: {status} before the first sample", file=sys.stderr)
    print(f"bench {comp['bench_wall_s']:.1f} s wall for {comp['serial_model_wall_s']:.1f} s of model runs")
    print(f"report: {(out / 'report.md').resolve()}")
    statuses = [m.get("status") for m in comp["models"].values()] + list(comp.get("excluded", {}).values())
    return 0 if all(s == "completed" for s in statuses) else EXIT_FAILED


def cmd_sweep(args) -> int:
    from flexgear.study.spec import load_study
    from flexgear.study.execute import SweepInterrupted, sweep
    study = load_study(args.study)
    out = Path(args.out) if args.out else Path("results") / study.name
    points = study.points()  # every point validated before anything starts
    from flexgear.simulation.pipeline import prepare_output
    prepare_output(out)
    print(f"study {study.name}: {_plural(len(points), 'point')} ({' x '.join(str(len(a)) for a in study.axes)}"
          f"{' zipped' if study.zip_groups else ''}, {', '.join(study.models)}) -> {out.resolve()}")
    try:
        table = sweep(study, out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                      keep_results=args.keep_results, progress=not args.quiet, points=points)
    except SweepInterrupted as err:
        print(f"interrupted: {err}", file=sys.stderr)
        return 128 + err.signum
    failed = sorted(set(table.loc[table["status"] != "completed", "point"]))
    print(f"table: {(out / 'study.parquet').resolve()} ({len(table)} rows), study.csv beside it")
    print(f"report: {(out / 'report.md').resolve()}")
    if failed:
        print(f"{_plural(len(failed), 'point')} failed: {', '.join(map(str, failed))} (status in the table)",
              file=sys.stderr)
        return EXIT_FAILED
    return 0


def _load_result_arg(path: str):
    """(folder, Result) of a RESULT argument; an unreadable one is an OutputError."""
    from flexgear.results.result import load_result
    folder = Path(path)
    try:
        return folder, load_result(folder)
    except (OSError, ValueError, KeyError) as exc:
        raise OutputError(f"cannot read the result {folder}: {exc}") from None


def cmd_fatigue(args) -> int:
    import json

    from flexgear.analysis.section_fatigue import section_life
    from flexgear.atomic import staged
    folder, result = _load_result_arg(args.result)
    src = str(folder)
    if args.ultimate_MPa is not None and not (args.ultimate_MPa > 0):
        raise CaseError(src, "--ultimate-MPa", f"the tensile strength must be > 0 MPa, got {args.ultimate_MPa}")
    if not (0.0 < args.survival < 1.0):
        raise CaseError(src, "--survival", f"must be a probability strictly between 0 and 1, got {args.survival}")
    try:
        life = section_life(result, args.section, None if args.ultimate_MPa is None else args.ultimate_MPa * 1e6,
                            stress=args.stress, settle=args.settle, survival=args.survival,
                            mean_correction=args.mean_correction, log10_std=args.log10_std,
                            below_knee=args.below_knee,
                            vehicle_speed=None if args.vehicle_speed_kmh is None else args.vehicle_speed_kmh / 3.6)
    except KeyError as exc:
        raise CaseError(src, "--section", str(exc.args[0])) from None
    except ValueError as exc:
        raise CaseError(src, "--ultimate-MPa", str(exc)) from None
    data = life.as_dict()
    target = (folder if folder.is_dir() else folder.parent) / f"fatigue_{args.section}.json"
    with staged(target) as (tmp,):
        tmp.write_text(json.dumps(data, indent=2, default=float))
    if args.json:
        print(json.dumps(data, indent=2, default=float))
        return 0
    _print_life(life)
    print(f"written: {target.resolve()}")
    return 0


def _print_life(life) -> None:
    """The ``flexgear fatigue`` table of a :class:`~flexgear.analysis.section_fatigue.SectionLife`."""
    t0, t1 = life.window
    print(f"{life.channel}: {life.cycles:.1f} cycles in {t1 - t0:.4g} s (t = {t0:.4g} … {t1:.4g} s), "
          f"largest amplitude {life.max_amplitude / 1e6:.4g} MPa")
    c = life.curve
    below = {"none": "no damage", "haibach": f"Haibach slope {c.k2:.3g}" if c.k2 else "",
             "basquin": "Basquin line continued"}[life.below_knee]
    print(f"  S-N: N = {c.n_ref:.3g} (S / {c.s_ref / 1e6:.4g} MPa)^-{c.k:.3g}, endurance {c.endurance / 1e6:.4g} MPa"
          f" (estimate from S_ut = {life.ultimate / 1e6:g} MPa), below it {below}; survival {life.survival:g}, "
          f"mean correction {life.mean_correction}")
    print("  amplitude bin [MPa]      cycles     damage share")
    for b in life.bins:
        print(f"  {b['lower_Pa'] / 1e6:9.4g} … {b['upper_Pa'] / 1e6:<9.4g} {b['cycles']:10.1f} {b['damage']:10.3g} "
              f"{100 * b['share']:5.1f} %")
    if len(life.blocks) > 1:
        print("  load block              t [s]          cycles     damage share")
        for b in life.blocks:
            print(f"  {b['block']:<20} {b['t0_s']:6.3g} … {b['t1_s']:<6.3g} {b['cycles']:10.1f} {b['damage']:10.3g} "
                  f"{100 * b['share']:5.1f} %")
    km = f", {life.km:.4g} km" if life.km is not None else ""
    driven = f", {life.distance_m / 1000:.4g} km driven in the window" if life.distance_m is not None else ""
    print(f"  damage {life.damage:.4g} per window{driven}: life {life.life_hours:.4g} h{km} "
          "(the window repeated without end)")


def _diagnose_field(message: str) -> str:
    """The option a diagnostics ValueError is about (its message names the argument)."""
    for word, option in (("mesh_order", "--teeth"), ("modulating_order", "--modulating-order"),
                         ("sidebands", "--sidebands"), ("harmonics", "--harmonics"),
                         ("revolutions", "--settle"), ("theta", "--shaft")):
        if word in message:
            return option
    return "--channel"


def cmd_diagnose(args) -> int:
    import json

    import numpy as np

    from flexgear.analysis.diagnostics import (
        angle_resample,
        diagnose,
        dominant_order,
        shaft_angle,
        time_synchronous_average,
    )
    folder, result = _load_result_arg(args.result)
    src = str(folder)
    if args.channel not in result:
        raise CaseError(src, "--channel", f"no channel {args.channel!r}; the result has e.g. "
                        f"{', '.join(result.names('mesh')[:6]) or ', '.join(result.names()[:6])}")
    speed_name = f"shaft/{args.shaft}/speed"
    if speed_name not in result:
        raise CaseError(src, "--shaft", f"no channel {speed_name!r}; shafts: "
                        f"{', '.join(result.objects('shaft', 'speed')) or 'none'}")
    if args.settle:
        try:
            result = result.window(args.settle)
        except ValueError as exc:
            raise CaseError(src, "--settle", str(exc)) from None
    t, y = np.asarray(result.time), np.asarray(result.channel(args.channel))
    theta = shaft_angle(t, result.channel(speed_name))
    try:
        teeth = args.teeth
        if teeth is None:
            sig = angle_resample(t, y, theta)
            teeth = dominant_order(time_synchronous_average(sig.y, sig.samples_per_rev))
            log.info("no --teeth: taking the strongest synchronous order %d as the mesh order", teeth)
        diag = diagnose(t, y, theta, teeth, args.modulating_order, window=args.window,
                        harmonics=args.harmonics, sidebands=args.sidebands, unit=result.unit(args.channel))
    except ValueError as exc:
        raise CaseError(src, _diagnose_field(str(exc)), str(exc)) from None
    data = {"channel": args.channel, "shaft": args.shaft, "teeth_given": args.teeth is not None,
            "t0_s": float(t[0]), "t1_s": float(t[-1]), **diag.to_dict()}
    if args.json:
        print(json.dumps(data, indent=2, default=float))
        return 0
    unit = f" {diag.unit}" if diag.unit else ""
    guessed = "" if args.teeth is not None else " (the strongest order: no --teeth given)"
    print(f"{args.channel} on shaft {args.shaft}: {diag.revolutions} revolutions in t = {t[0]:.4g} … {t[-1]:.4g} s, "
          f"{diag.samples_per_rev} samples per revolution; mesh order {diag.mesh_order}{guessed}, "
          f"modulation order {diag.modulating_order}")
    print(f"  FM0 {diag.fm0:.4g}   FM4 {diag.fm4:.4g} (3 for a Gaussian difference signal)   "
          f"NA4 {diag.na4:.4g} (over {_plural(diag.na4_blocks, 'average')})   SER {diag.ser:.4g}")
    print(f"  sideband families ({diag.spectrum.window} window, orders of shaft {args.shaft}), largest sidebands first:")
    print(f"  {'harmonic':>8} {'order':>7} {'carrier' + unit:>14} {'sidebands' + unit:>14} {'SER':>9}   "
          "largest sideband")
    for f in sorted(diag.families, key=lambda f: -(sum(f.lower) + sum(f.upper))):
        sides = [(f.order - (k + 1) * diag.modulating_order, a) for k, a in enumerate(f.lower)]
        sides += [(f.order + (k + 1) * diag.modulating_order, a) for k, a in enumerate(f.upper)]
        o, a = max(sides, key=lambda s: s[1])
        print(f"  {f.harmonic:>8} {f.order:>7g} {f.carrier:>14.4g} {sum(f.lower) + sum(f.upper):>14.4g} "
              f"{f.ser:>9.4g}   order {o:g}: {a:.4g}{unit}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``flexgear`` argument parser: ``--version``, ``-v`` and the commands,
    each option's default shown in ``--help``."""
    from flexgear.builders.registry import BUILDERS
    fmt = _HelpFormatter
    parser = _Parser(prog="flexgear", description="Gearbox dynamics on Exudyn.", formatter_class=fmt)
    parser.add_argument("--version", action="version", version=f"flexgear {version()}")
    verbose_help = "log diagnostics on stderr: -v INFO, -vv DEBUG (default: warnings only)"
    parser.add_argument("-v", "--verbose", action="count", default=0, help=verbose_help)
    # -v also after the command (its own dest: a subparser's default would overwrite the count before it)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", dest="verbose_after", action="count", default=None, help=verbose_help)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def add(name, **kw):
        return sub.add_parser(name, parents=[common], formatter_class=fmt, **kw)
    case_help = "the TOML case file (docs/case-format.md)"
    p = add("validate",
                       help="check a case file, and that the models can run it; exit 2 with "
                            "file, field and reason if not")
    p.add_argument("case", help=case_help)
    p.add_argument("--model", default="all", choices=sorted(BUILDERS) + ["all"],
                   help="the model(s) that must be able to run the case")
    p.set_defaults(func=cmd_validate)
    p = add("run", help="simulate a case and write results and plots")
    p.add_argument("case", help=case_help)
    p.add_argument("--model", default="equivalent", choices=sorted(BUILDERS) + ["all"],
                   help="the model to run; all: each model on its own")
    p.add_argument("--out", help="output folder (default: results/<case name>)")
    p.add_argument("--end-time", type=_end_time,
                   help="simulated time [s], finite and > 0 (default: the case's solver.end_time_s)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (default: a progress bar on stderr)")
    p.add_argument("--formulation", choices=("superelement", "ffrf"),
                   help="modal model: superelement or floating frame (ffrf) "
                        "(default: the case's solver.modal_formulation)")
    p.set_defaults(func=cmd_run)
    p = add("modes",
                       help="natural frequencies of each shaft and of the linearised gearbox, the "
                            "interference crossings inside the operating speed range, and with a [housing] "
                            "the housing's own modes: free-free (rigid-body modes left out) and on its "
                            "mounts (gearbox not attached), in Hz")
    p.add_argument("case", help=case_help)
    p.add_argument("--model", default="equivalent", choices=sorted(BUILDERS),
                   help="the model whose mass and stiffness are used")
    p.add_argument("--count", type=_positive_int, default=20,
                   help="number of system modes (and at most as many of each housing list)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table (default: a table)")
    p.add_argument("--shapes", metavar="DIR",
                   help="write the system modes' shapes into DIR: modes_<model>_<shaft>.png per shaft, and for "
                        "the modal model modes_modal_<shaft>.vtu (Tet10 mesh, one displacement vector per mode, "
                        "for ParaView; the modal model's shapes are computed without the fixed-interface "
                        "cutoff); with a box housing also modes_housing_free.vtu and modes_housing_mounted.vtu "
                        "(its free and mounted modes on its mesh; runs the housing's reduction again) "
                        "(default: none)")
    p.set_defaults(func=cmd_modes)
    p = add("interference",
            help="interference (Campbell) diagram: every engaged-gear state's modes against the mesh "
                 "frequencies (1x, 2x, 3x) and engine orders over the engine speed; writes the figure and "
                 "prints the crossings")
    p.add_argument("case", help=case_help)
    p.add_argument("--model", default="equivalent", choices=sorted(BUILDERS),
                   help="the model whose mass and stiffness are used")
    p.add_argument("--out", metavar="FILE",
                   help="the figure (.png, .pdf, .svg, ...) (default: results/<case name>/interference_<model>.png)")
    p.add_argument("--json", action="store_true",
                   help="print the diagram's data as JSON (states, modes, excitations, crossings) "
                        "(default: a table)")
    p.set_defaults(func=cmd_interference)
    p = add("plot-layout", help="draw the gearbox layout (x-y view with pitch circles and meshes, side view "
                                "with shafts, gears, bearings, synchronizers) from the case alone")
    p.add_argument("case", help=case_help)
    p.add_argument("--out", metavar="FILE",
                   help="the figure (.png, .pdf, .svg, ...) (default: results/<case name>/layout.png)")
    p.set_defaults(func=cmd_plot_layout)
    p = add("bench",
                       help="run several models of a case and compare them (comparison.json, report.md)")
    p.add_argument("case", help=case_help)
    p.add_argument("--models", default="rigid,equivalent,modal", help="comma-separated models")
    p.add_argument("--reference", default="modal", help="model the others are compared with")
    p.add_argument("--out", help="output folder (default: results/<case name>_bench)")
    p.add_argument("--end-time", type=_end_time,
                   help="simulated time [s], finite and > 0 (default: the case's solver.end_time_s)")
    p.add_argument("--jobs", type=_positive_int, help="parallel processes (default: the core count)")
    p.set_defaults(func=cmd_bench)
    p = add("sweep", help="run a parameter study (docs/study-format.md) on dask.distributed: table "
                          "(study.parquet, study.csv), figures and report.md")
    p.add_argument("study", help="the TOML study file")
    p.add_argument("--out", help="output folder (default: results/<study name>)")
    p.add_argument("--workers", type=_positive_int,
                   help="worker processes of the local cluster, one thread each (default: the usable cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on an existing Dask cluster, e.g. tcp://host:8786 (default: a local cluster)")
    p.add_argument("--resume", action="store_true", help="skip the points already done in the output folder (default: run every point)")
    p.add_argument("--keep-results", action="store_true", help="keep each point's result.h5 (default: summaries only)")
    p.add_argument("--quiet", action="store_true", help="no progress (default: a bar on a terminal, log lines with -v elsewhere)")
    p.set_defaults(func=cmd_sweep)
    p = add("fatigue", help="fatigue life of a [[section]] from a result: rainflow, mean-stress correction, "
                            "S-N curve, Miner damage (writes fatigue_<section>.json beside the result)")
    p.add_argument("result", help="a result folder (or its result.h5) with section channels (equivalent or modal model)")
    p.add_argument("--section", required=True, help="the [[section]] name (default: none, required)")
    p.add_argument("--ultimate-MPa", dest="ultimate_MPa", type=float,
                   help="tensile strength of the shaft material [MPa], e.g. 1483 for 20Cr2Ni4A "
                        "(default: the material's tensile_strength_MPa in the case)")
    p.add_argument("--stress", choices=("von_mises", "shear"), default="von_mises",
                   help="the stress channel counted")
    p.add_argument("--settle", type=float, default=0.0, help="count from this time [s] (default: 0 s, the whole run)")
    p.add_argument("--survival", type=float, default=0.5, help="survival probability of the P-S-N curve")
    p.add_argument("--log10-std", dest="log10_std", type=float, default=0.0,
                   help="scatter of log10 N for the P-S-N curve (default: 0, no scatter)")
    p.add_argument("--mean-correction", dest="mean_correction", choices=("goodman", "gerber", "none"),
                   default="goodman", help="mean-stress correction")
    p.add_argument("--below-knee", dest="below_knee", choices=("none", "haibach", "basquin"), default="none",
                   help="the S-N curve below the endurance limit: no damage, Haibach's slope 2k-1, or Basquin's line")
    p.add_argument("--vehicle-speed-kmh", dest="vehicle_speed_kmh", type=float,
                   help="also give the life in km at this mean speed (default: the distance driven, from the case's "
                        "[vehicle] wheel_radius_mm, else hours only)")
    p.add_argument("--json", action="store_true", help="print JSON (default: a table)")
    p.set_defaults(func=cmd_fatigue)
    from flexgear.analysis.spectrum import WINDOWS
    p = add("diagnose", help="gear-fault diagnostics of a result channel: order tracking on a shaft, "
                             "synchronous average, order spectrum, sideband families and SER, FM0, FM4, NA4 "
                             "(docs/diagnostics.md)")
    p.add_argument("result", help="a result folder (or its result.h5)")
    p.add_argument("--channel", required=True,
                   help="the channel diagnosed, e.g. mesh/<mesh>/normal (default: none, required)")
    p.add_argument("--shaft", required=True,
                   help="the shaft tracked: its speed channel shaft/<shaft>/speed is integrated to its angle "
                        "(default: none, required)")
    p.add_argument("--teeth", type=_positive_int,
                   help="the mesh order on that shaft: the tooth count of its gear (default: the strongest "
                        "synchronous order above 3)")
    p.add_argument("--modulating-order", dest="modulating_order", type=_positive_int, default=1,
                   help="the sidebands' spacing in orders (1: the shaft's own rotation)")
    p.add_argument("--harmonics", type=_positive_int, default=3, help="mesh harmonics read")
    p.add_argument("--sidebands", type=_positive_int, default=6, help="sidebands on each side of a harmonic")
    p.add_argument("--window", choices=sorted(WINDOWS), default="blackmanharris", help="order spectrum window")
    p.add_argument("--settle", type=float, default=0.0, help="analyse from this time [s] (default: 0 s, the whole run)")
    p.add_argument("--json", action="store_true", help="print JSON (default: a table)")
    p.set_defaults(func=cmd_diagnose)
    return parser


def main(argv=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the
    exit code (module docstring). ``--help`` and ``--version`` print and raise
    ``SystemExit(0)``, as argparse does."""
    args = build_parser().parse_args(argv)
    configure_logging(getattr(args, "verbose", 0) + (getattr(args, "verbose_after", None) or 0))
    previous = _catch_sigterm()
    try:
        return args.func(args)
    except (CaseError, OutputError) as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationInterrupted as err:
        print(f"interrupted: {err}", file=sys.stderr)
        return err.exit_code
    except SimulationError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted (SIGINT)", file=sys.stderr)
        return 128 + signal.SIGINT
    except _Terminated as err:
        print("interrupted (SIGTERM)", file=sys.stderr)
        return 128 + err.signum
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _catch_sigterm():
    """SIGTERM raises :class:`_Terminated` for the rest of the command (the runner
    handles it itself during a solve). Returns the previous handler, or None when
    none could be installed (not the main thread)."""
    try:
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:
        return None
    return signal.SIG_DFL if previous is None else previous


if __name__ == "__main__":
    sys.exit(main())
