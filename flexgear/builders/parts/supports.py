"""Supports: what a bearing connects a shaft to.

A bearing is a linear spring-damper (k, c: 6 × 6 at the bearing point, over
[u; θ]) between the shaft's motion at the bearing point, ``m q`` (``m`` the
discretization's bearing map over the shaft's coordinates), and the support's
motion there. :class:`GroundSupport` is the housing as ground: the spring then acts
on the shaft alone and is part of the shaft's own matrices (the discretization puts
it there, condensed where the shaft is condensed). Any other support — a flexible
housing, a test frame — is :class:`Support`: it adds its own Exudyn items and the
coupling k [m, −S]ᵀ[m, −S] (and c) between the shaft and its own coordinates, and
reports the force through the bearing for the ``bearing/<name>/x|y|z`` channels.

A case names a bearing's support by ``Bearing.support`` ("ground" by default); a
builder maps names to supports (``LumpedBuilder(supports={...})``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np


@dataclass(frozen=True)
class BearingConnection:
    """What the assembly keeps of one bearing: its force on the support [N] from
    recorded states, ``force(r) -> (n_samples, 3)``."""

    bearing: str
    force: Callable


class Support(Protocol):
    """Something bearings connect shafts to.

    grounded : True if the bearing's spring acts against a fixed point, so the
    discretization builds it into the shaft's matrices and :meth:`connect` adds
    nothing to the system.
    """

    grounded: bool

    def connect(self, mbs, bearing, k: np.ndarray, c: np.ndarray, shaft_nodes: list[int],
                point_map: np.ndarray) -> BearingConnection:
        """Connect ``bearing`` (k, c 6 × 6 at its point) to the shaft whose
        coordinates (those of ``shaft_nodes``, in order) give the bearing point's
        [u; θ] as ``point_map @ q``."""
        ...


def _stacked(r, nodes, key):
    return np.hstack([(r.q if key == "q" else r.v)[n] for n in nodes])


def coupling_force(nodes: list[int], g: np.ndarray, k: np.ndarray, c: np.ndarray) -> Callable:
    """force(r) -> (n_samples, 3): the translational part of k g q + c g q̇ [N], q the
    stacked recorded coordinates of ``nodes`` (g: 6 × their coordinates)."""
    kp, dp = (k @ g)[:3], (c @ g)[:3]
    nodes = list(nodes)

    def force(r):
        q, v = _stacked(r, nodes, "q"), _stacked(r, nodes, "v")
        return np.column_stack([q @ kp[a] + v @ dp[a] for a in range(3)])
    return force


def add_linear_coupling(mbs, name: str, nodes: list[int], g: np.ndarray, k: np.ndarray,
                        c: np.ndarray) -> Callable:
    """A spring-damper k, c (6 × 6) on the relative motion g q ([u; θ], g: 6 × the
    stacked coordinates of ``nodes``) as one constant massless ObjectGenericODE2,
    stiffness gᵀ k g and damping gᵀ c g (the virtual work of the spring force
    k g q over the virtual displacement g δq); returns :func:`coupling_force`."""
    from exudyn.itemInterface import ObjectGenericODE2
    nodes, g = touched(mbs, nodes, np.asarray(g, float), np.asarray(k, float), np.asarray(c, float))
    # no massMatrix: Exudyn rebuilds the system mass matrix every Newton iteration, and a
    # dense n × n zero block costs as much there as a real one (benchmarks/README.md "Housing")
    mbs.AddObject(ObjectGenericODE2(name=name, nodeNumbers=nodes, stiffnessMatrix=g.T @ k @ g,
                                    dampingMatrix=g.T @ c @ g))
    return coupling_force(nodes, g, k, c)


def node_sizes(mbs, nodes) -> list[int]:
    """Number of coordinates of each of ``nodes``."""
    import exudyn
    return [len(mbs.GetNodeOutput(n, exudyn.OutputVariableType.Coordinates,
                                  configuration=exudyn.ConfigurationType.Reference)) for n in nodes]


def touched(mbs, nodes, g: np.ndarray, k: np.ndarray | None = None,
            c: np.ndarray | None = None) -> tuple[list[int], np.ndarray]:
    """``nodes`` and the columns of ``g`` without the nodes whose columns carry no
    force (a bearing map touches one or two of a shaft's stations: a smaller object):
    all zero in ``g``, or, with the spring-damper k, c, in k g and c g (a row of g the
    spring does not load, e.g. a seat's rotation under a bearing without tilt
    stiffness, does not tie its columns in)."""
    sizes = node_sizes(mbs, nodes)
    starts = np.cumsum([0] + sizes[:-1])
    act = g if k is None else np.vstack([k @ g, c @ g])
    keep = [j for j, (s, n) in enumerate(zip(starts, sizes)) if np.any(act[:, s:s + n])]
    cols = np.concatenate([np.arange(starts[j], starts[j] + sizes[j]) for j in keep]) if keep else np.zeros(0, int)
    return [int(nodes[j]) for j in keep], g[:, cols]


class GroundSupport:
    """The housing as ground: the spring is in the shaft's matrices; the force on
    the housing is k m q + c m q̇ (translations)."""

    grounded = True

    def connect(self, mbs, bearing, k, c, shaft_nodes, point_map) -> BearingConnection:
        return BearingConnection(bearing.name, coupling_force(shaft_nodes, point_map, k, c))


GROUND = GroundSupport()
