"""The builder contract: one Case in, one BuiltModel out (README.md, "Results": every builder writes the same channels).

Every builder produces the same channel names for the same case, so results compare
channel by channel. Channels are computed after (or during) the run from the
recorded node states (:class:`RecordedStates`), with the same formulas the solver
used, so nothing is measured twice and every channel has a unit.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from flexgear.model.case import Case


@dataclass
class RecordedStates:
    """Sampled node states: time [s] and per node the coordinates and velocities.

    q[node], v[node] : arrays (n_samples, n_coordinates) of the node's displacement
    coordinates and their time derivatives; extra[name] : other sampled outputs
    (e.g. a constraint force).
    """

    time: np.ndarray
    q: dict[int, np.ndarray]
    v: dict[int, np.ndarray]
    extra: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class ChannelSpec:
    """One output channel: unit and how to compute it from recorded states."""

    unit: str
    compute: Callable[[RecordedStates], np.ndarray]
    description: str = ""


@dataclass(frozen=True)
class Action:
    """Something the runner does at ``time`` between solver segments (a shift)."""

    time: float
    apply: Callable[[Any, float], None]  # (mbs, t) -> None
    label: str = ""


@dataclass
class BuiltModel:
    """An Exudyn system ready to run, with named channels.

    system_container must stay alive as long as ``system`` is used (it owns it).
    sensors : node -> (coordinates sensor, velocities sensor); extra_sensors :
    name -> sensor. info : dof count and builder-specific facts (JSON-serialisable).
    summaries : outputs of the whole run that are not time series (see the field).
    handles : typed handles of the built system (nodes of shafts and gears, mesh
    elements, synchronizers, bearings), for analysis and tests.
    """

    model: str
    system_container: Any
    system: Any
    channels: dict[str, ChannelSpec]
    sensors: dict[int, tuple[int, int]]
    extra_sensors: dict[str, int]
    actions: tuple[Action, ...]
    info: dict[str, Any]
    keep_alive: list = field(default_factory=list)  # compiled user functions
    handles: Any = None  # the builder's typed handles (builders/assembly.ModelHandles for the lumped builders)
    #: name -> f(RecordedStates) -> JSON-ready dict, evaluated after the run into
    #: ``result.info[name]`` (outputs that are not time series, e.g. a housing's bands)
    summaries: dict[str, Callable[[RecordedStates], dict]] = field(default_factory=dict)

    @property
    def internals(self) -> dict[str, Any]:
        """The handles as a dict (``vars(handles)``), for older callers; prefer :attr:`handles`."""
        return vars(self.handles) if self.handles is not None else {}


class ModelBuilder(Protocol):
    name: str

    def check(self, case: Case) -> None:
        """Raise CaseError (file, field, reason) for anything in a valid case this
        model cannot run; cheap (no meshing, no Exudyn system)."""
        ...

    def build(self, case: Case) -> BuiltModel: ...
