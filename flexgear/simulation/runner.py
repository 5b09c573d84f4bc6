"""The only caller of the Exudyn solver.

One implicit solver is initialised once and advanced to each shift event
(``SolveSteps``), where the synchronizer parameters change, and on to the end.
Restarting ``SolveDynamic`` per piece instead re-initialises the accelerations
without the prescribed engine acceleration (a 19 % engine-torque error after each
restart) and each extra solver stop shifts the sensors' write grid by a step, so
the run is not cut for progress or for signals: one pre-step callback, installed
for every run, counts steps for the progress report and ends the solve once a
stop signal has arrived. If the solver fails, every sample recorded before the
failure is returned inside :class:`SimulationError`.

Stop signals. Exudyn's C++ step loop holds the GIL and lets Python run no signal
handler: without a Python callback a SIGINT is handled only when the whole solve
is over (or not at all), and a SIGTERM kills the process. During :func:`run`
SIGINT and SIGTERM therefore only record the signal (:class:`StopRequest`); the
pre-step callback, which runs Python every step and so lets the handler run,
then returns False and Exudyn ends the solve after that step. The run raises
:class:`SimulationInterrupted` with every sample so far (status
``"interrupted"``); the previous handlers are restored.

Cost of the callback (Exudyn 1.13.6, CPython 3.11): 0.27 µs of CPU time per step
on a 1-DOF system whose step costs 1.35 µs; in single_pair_rattle (equivalent
model, 0.2 s, the cheapest shipped case at 17-22 µs per step) 1540 of 170 000
instructions per step (0.9 %, valgrind), i.e. 1-2 %; less in the other cases. A
user-function sensor, evaluated only at the output samples, would cost 0.11 µs
per step (1.1 µs per call, every 10th step) but needs the system re-assembled
and stops only at the next sample: not worth it.
"""
from __future__ import annotations

import contextlib
import math
import signal
import threading
import time as _time
from collections.abc import Iterator

import numpy as np

import exudyn

from flexgear.builders.base import BuiltModel, RecordedStates
from flexgear.errors import SimulationError, SimulationInterrupted
from flexgear.model.manoeuvre import SolverSettings
from flexgear.results.result import Result

DEFAULT_CHUNKS = 40
MAX_SPEED = 1.0e5  # rad/s or m/s: beyond this a run has diverged
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
STATUS_COMPLETED = "completed"
STATUS_INTERRUPTED = "interrupted"
STATUS_DIVERGED = "diverged"


def simulation_settings(solver: SolverSettings) -> exudyn.SimulationSettings:
    """Exudyn settings for the case's [solver] table (generalized-alpha by default)."""
    ss = exudyn.SimulationSettings()
    ti = ss.timeIntegration
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = solver.spectral_radius
    if solver.integrator == "trapezoidal":
        ti.generalizedAlpha.useNewmark = True
        ti.generalizedAlpha.newmarkBeta = 0.25
        ti.generalizedAlpha.newmarkGamma = 0.5
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = solver.newton_tolerance
    ti.newton.absoluteTolerance = 1e-10
    # sparse LU: 1.5-2x faster than the dense default at 80-140 DOF (benchmarks/README.md)
    ss.linearSolver.solverType = exudyn.LinearSolverType.EigenSparse
    ti.newton.maximumSolutionNorm = 1e12
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = solver.output_period
    return ss


#: Explicit integrators a builder may ask for (``info["integrator"]``), with automatic step size.
EXPLICIT_SOLVERS = {"dopri5": "DOPRI5", "ode23": "ODE23", "rk44": "RK44"}
#: Their default settings (benchmarks/README.md, "Torsional model": the integrator study).
EXPLICIT_DEFAULTS = {"timeIntegration.relativeTolerance": 1e-5, "timeIntegration.absoluteTolerance": 1e-7,
                     "timeIntegration.minimumStepSize": 1e-12}
#: Longest explicit step [s] (the automatic step size control grows steps up to it;
#: the sensors still sample every output period). 1 ms: single_pair_rattle with its
#: stiff segment condensed runs 2 622 steps per simulated second instead of 10 427 at
#: 0.1 ms (benchmarks/README.md, "Torsional model").
EXPLICIT_MAX_STEP = 1.0e-3


def explicit_settings(ss, name: str, end: float) -> None:
    """Switch ``ss`` to Exudyn's explicit solver ``name`` (a key of
    :data:`EXPLICIT_SOLVERS`) with automatic step size up to
    :data:`EXPLICIT_MAX_STEP`."""
    ti = ss.timeIntegration
    ti.solverType = getattr(exudyn.DynamicSolverType, EXPLICIT_SOLVERS[name])
    ti.automaticStepSize = name != "rk44"
    ti.numberOfSteps = max(1, math.ceil(end / EXPLICIT_MAX_STEP - 1e-9))
    apply_settings(ss, EXPLICIT_DEFAULTS)


def apply_settings(ss, overrides: dict) -> None:
    """Set dotted-path attributes ("timeIntegration.newton.relativeTolerance": …)
    on Exudyn SimulationSettings ``ss`` (a builder's info["simulation_settings"])."""
    for path, value in overrides.items():
        obj = ss
        *head, last = path.split(".")
        for part in head:
            obj = getattr(obj, part)
        setattr(obj, last, value)


class StopRequest:
    """A signal handler that only records the first stop signal.

    Attributes
    ----------
    signum : int or None
        the first signal received (``signal.SIGINT`` or ``signal.SIGTERM``), or
        ``None`` while the run may go on
    """

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum: int, frame=None) -> None:
        if self.signum is None:
            self.signum = int(signum)

    @property
    def requested(self) -> bool:
        """True once a stop signal has arrived."""
        return self.signum is not None


@contextlib.contextmanager
def stop_on_signals(stop: StopRequest) -> Iterator[StopRequest]:
    """Route SIGINT and SIGTERM to ``stop`` inside the ``with`` block.

    The previous handlers are restored on exit. Python lets only the main thread
    install handlers; in any other thread nothing is installed (the signals reach
    the main thread's own handlers) and ``stop`` is only set by explicit calls.
    """
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = {}
    try:
        for sig in STOP_SIGNALS:
            previous[sig] = signal.signal(sig, stop)
        yield stop
    finally:
        for sig, handler in previous.items():
            # None: a handler not installed from Python; the default is the closest
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)


def signal_name(signum: int) -> str:
    """``"SIGINT"`` for 2 etc. (the number as text if unknown)."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return str(signum)


# the progress reporter (a tqdm bar on a terminal, a few log lines elsewhere)
from flexgear.simulation.progress import Progress as _Progress  # noqa: E402


def run(built: BuiltModel, solver: SolverSettings, end_time: float | None = None,
        progress: bool = True, chunks: int = DEFAULT_CHUNKS, catch_signals: bool = True) -> Result:
    """Simulate ``built`` from t = 0 to ``end_time`` (default ``solver.end_time``).

    One Exudyn implicit solver is initialised once and advanced segment by segment
    (``SolveSteps``), the segments ending only at shift actions, so the integrator
    keeps its state (accelerations included) and the sensors their write grid.

    Parameters
    ----------
    built : the model of a builder
    solver : the case's solver settings
    end_time : simulated time [s], finite and > 0 (default ``solver.end_time``)
    progress : report progress on stderr
    chunks : number of progress updates (the pre-step callback only counts steps;
        no solver effect)
    catch_signals : during the run, SIGINT and SIGTERM stop the solver after its
        current step (see module docstring); False leaves the handlers alone

    Returns
    -------
    Result
        every channel of the built model, ``info["status"] == "completed"``.

    Raises
    ------
    ValueError
        if ``end_time`` is not finite and > 0
    SimulationInterrupted
        on SIGINT / SIGTERM, with ``.partial`` (every sample up to the stop,
        status ``"interrupted"``) and ``.signum``
    SimulationError
        when the solver fails, with ``.partial``: every sample recorded before the
        failure (possibly none), status ``"diverged: <reason>"``
    """
    end = solver.end_time if end_time is None else float(end_time)
    if not (math.isfinite(end) and end > 0.0):
        raise ValueError(f"end time must be finite and > 0 s, got {end!r}")
    stop = StopRequest()
    scope = stop_on_signals(stop) if catch_signals else contextlib.nullcontext(stop)
    with scope:
        wall, failure, t_reached, explicit_steps = _solve(built, solver, end, progress, chunks, stop)
    h = solver.step_size
    raw = _states(built, h)
    if stop.requested:
        # keep only what was computed: the grid up to the last recorded sample
        last = raw.time[-1] if raw.time.size else 0.0
        k = math.floor(last / solver.output_period + 1e-6)
        states = _finite_prefix(_on_output_grid(raw, solver.output_period, k * solver.output_period))
        status = STATUS_INTERRUPTED
    else:
        states = _on_output_grid(raw, solver.output_period, end)
        if failure is None and not _finite(states):
            failure = "states not finite or beyond 1e5 (diverged)"
        if failure is not None:
            states = _finite_prefix(states)
        status = STATUS_COMPLETED if failure is None else f"{STATUS_DIVERGED}: {failure}"
    steps = int(round(states.time[-1] / h)) if states is not None and states.time.size else 0
    if explicit_steps is not None:  # automatic step size: the accepted steps
        steps = explicit_steps
    extra = {"signal": signal_name(stop.signum)} if stop.requested else {}
    result = _result(built, states, wall, steps, solver, status, **extra)
    if stop.requested:
        raise SimulationInterrupted(
            f"{built.model}: interrupted by {signal_name(stop.signum)} at t = {t_reached:.6g} s "
            f"({result.samples} samples kept)", partial=result, signum=stop.signum)
    if failure is not None:
        t_fail = result.time[-1] if result.time.size else 0.0
        raise SimulationError(f"{built.model}: simulation failed after t = {t_fail:.6g} s: {failure}",
                              partial=result)
    return result


def _solve(built: BuiltModel, solver: SolverSettings, end: float, progress: bool, chunks: int,
           stop: StopRequest) -> tuple[float, str | None, float, int | None]:
    """Advance the solver to ``end`` (or to a stop request). Returns (wall time [s],
    failure reason or None, time reached [s], accepted steps of an explicit solver
    or None)."""
    mbs = built.system
    h = solver.step_size
    n_steps = max(1, round(end / h))
    ss = simulation_settings(solver)
    ss.timeIntegration.startTime = 0.0
    ss.timeIntegration.endTime = n_steps * h
    ss.timeIntegration.numberOfSteps = n_steps
    explicit = built.info.get("integrator") in EXPLICIT_SOLVERS
    if explicit:
        explicit_settings(ss, built.info["integrator"], n_steps * h)
    apply_settings(ss, built.info.get("simulation_settings", {}))  # a builder's own needs
    actions = sorted((a for a in built.actions if 0.0 < a.time < end), key=lambda a: a.time)
    bounds = sorted({0.0, n_steps * h} | {round(a.time / h) * h for a in actions})
    bar = _Progress(end, progress, built.model)
    mbs.SetPreStepUserFunction(_pre_step(stop, bar, n_steps, chunks))
    integrator = exudyn.MainSolverExplicit() if explicit else exudyn.MainSolverImplicitSecondOrder()
    wall0 = _time.perf_counter()
    failure = None
    steps = None
    next_action = 0
    try:
        try:
            integrator.InitializeSolver(mbs, ss)
        except Exception as exc:  # e.g. inconsistent initial accelerations
            failure = f"solver initialisation failed: {_reason(exc, stop)}"
        for t0, t1 in zip(bounds[:-1], bounds[1:]):
            if stop.requested or failure is not None:
                break
            while next_action < len(actions) and actions[next_action].time <= t0 + 0.5 * h:
                actions[next_action].apply(mbs, t0)
                next_action += 1
            integrator.it.endTime = t1
            try:
                ok = integrator.SolveSteps(mbs, ss)
            except Exception as exc:  # Exudyn raises on Newton failure / singular Jacobian
                ok, failure = False, _reason(exc, stop)
            if stop.requested:
                failure = None  # the callback stopped it (SolveSteps returns True then)
                break
            if not ok:
                failure = failure or "solver did not converge"
                break
            if integrator.it.currentTime < t1 - 0.5 * h:  # e.g. Exudyn's renderer stop flag
                failure = f"the solver stopped early at t = {integrator.it.currentTime:.6g} s"
                break
        t_reached = float(integrator.it.currentTime)
        steps = int(integrator.it.currentStepIndex) if explicit else None
        if failure is None and not stop.requested:
            bar.update(end)
    finally:
        try:
            integrator.FinalizeSolver(mbs, ss)
        except Exception:
            pass
        mbs.SetPreStepUserFunction(0)
        bar.close()
    return _time.perf_counter() - wall0, failure, t_reached, steps


def _reason(exc: Exception, stop: StopRequest) -> str:
    """The failure text of an exception out of Exudyn. A KeyboardInterrupt raised
    inside a Python callback (signals not caught by the runner) reaches here as an
    Exudyn error caused by it; it is a SIGINT, not a divergence, and sets ``stop``."""
    if isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
        stop(signal.SIGINT)
    return f"{type(exc).__name__}: {exc}"


def _pre_step(stop: StopRequest, bar: _Progress, n_steps: int, chunks: int):
    """The pre-step callback: False (end the solve after this step) once ``stop``
    is set.

    Without progress it is one attribute test (its cost is the Python call
    itself); with progress it also counts steps and updates ``bar`` every
    ``n_steps / chunks`` steps.
    """
    if not bar.enabled:
        def keep_going(mbs, t):
            return stop.signum is None
        return keep_going
    every = max(1, n_steps // max(1, chunks))
    counter = [0]

    def keep_going_with_progress(mbs, t):
        counter[0] += 1
        if counter[0] % every == 0:
            bar.update(t)
        return stop.signum is None
    return keep_going_with_progress


def _states(built: BuiltModel, h: float) -> RecordedStates:
    """Everything the sensors recorded (a sample repeated at a segment end, round-off
    apart, is kept once)."""
    mbs = built.system

    def read(sensor):
        data = mbs.GetSensorStoredData(sensor)
        if data.ndim < 2 or data.shape[0] == 0:
            return np.zeros(0), np.zeros((0, 0))
        t = data[:, 0]
        keep = np.concatenate([[True], np.diff(t) > 0.5 * h])
        return t[keep], data[keep, 1:]

    q, v, time = {}, {}, None
    for node, (sq, sv) in built.sensors.items():
        time, q[node] = read(sq)
        v[node] = read(sv)[1]
    extra = {name: read(s)[1] for name, s in built.extra_sensors.items()}
    return RecordedStates(time=time, q=q, v=v, extra=extra)


def _on_output_grid(states: RecordedStates, period: float, end: float | None = None) -> RecordedStates:
    """States on the uniform grid k · period. Exudyn writes a sample at the first
    step at or after each write time, so when it shortens steps (a Newton failure
    at an impact) later samples fall up to a step off the grid; such a record is
    interpolated linearly onto the grid (an error of at most one step's motion), so
    that every result has one uniform time base (spectra need it). A record already
    on the grid is returned unchanged."""
    t = states.time
    if t.size < 2:
        return states
    last = t[-1] if end is None else min(float(end), t[-1] + period)  # a failed run ends early
    n = int(np.floor(last / period + 1e-6))
    grid = np.arange(n + 1) * period
    if last - grid[-1] > 1e-6 * period:  # an end time off the grid keeps its last sample
        grid = np.append(grid, last)
    grid = grid[grid <= t[-1] + period]
    if t.size == grid.size and np.max(np.abs(t - grid)) <= 1e-9 * period:
        return states

    def resample(a):
        if a.size == 0:
            return a
        return np.column_stack([np.interp(grid, t, a[:, j]) for j in range(a.shape[1])])

    return RecordedStates(time=grid, q={k: resample(a) for k, a in states.q.items()},
                          v={k: resample(a) for k, a in states.v.items()},
                          extra={k: resample(a) for k, a in states.extra.items()})


def _finite_prefix(states: RecordedStates) -> RecordedStates | None:
    """The samples before the first non-finite or diverged one."""
    n = states.time.size
    for arr in list(states.q.values()) + list(states.v.values()):
        bad = ~np.all(np.isfinite(arr) & (np.abs(arr) <= MAX_SPEED), axis=1) if arr.size else np.zeros(0, bool)
        if bad.any():
            n = min(n, int(np.argmax(bad)))
    if n == 0:
        return None
    return RecordedStates(time=states.time[:n], q={k: a[:n] for k, a in states.q.items()},
                          v={k: a[:n] for k, a in states.v.items()},
                          extra={k: a[:n] for k, a in states.extra.items()})


def _finite(states: RecordedStates) -> bool:
    for arr in list(states.q.values()) + list(states.v.values()):
        if not np.all(np.isfinite(arr)) or (arr.size and np.max(np.abs(arr)) > MAX_SPEED):
            return False
    return True


def _result(built: BuiltModel, states: RecordedStates | None, wall: float, steps: int, solver: SolverSettings,
            status: str, **extra_info) -> Result:
    """The :class:`Result` of ``states`` (zero samples when ``states`` is None or
    empty, so that a run that produced nothing still has a status to save)."""
    units = {name: spec.unit for name, spec in built.channels.items()}
    if states is None or states.time.size == 0:
        time = np.zeros(0)
        channels = {name: np.zeros(0) for name in built.channels}
    else:
        time = states.time
        channels = {name: np.asarray(spec.compute(states), float) for name, spec in built.channels.items()}
    info = {k: v for k, v in built.info.items() if k != "model"}
    if states is not None and states.time.size >= 2:
        for name, summary in getattr(built, "summaries", {}).items():
            try:
                info[name] = summary(states)
            except Exception as exc:  # noqa: BLE001 - a summary never costs the run its samples
                info[name] = {"error": f"{type(exc).__name__}: {exc}"}
    info.update(wall_time_s=wall, simulated_time_s=float(time[-1] - time[0]) if time.size else 0.0,
                steps=steps, step_size_s=solver.step_size,
                us_per_step=1e6 * wall / steps if steps else None, status=status, **extra_info)
    return Result(model=built.model, time=time, channels=channels, units=units, info=info)
