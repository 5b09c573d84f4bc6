"""A bearing with radial clearance: the journal moves freely inside a circle of
radius c, then the radial spring-damper engages along the contact direction.

Law (a radial dead zone; e.g. the clearance bearing of the rigid-flex transmission
study "Analysis on fatigue life of a certain gear transmission system", and the
classical clearance-bearing rotor model of Childs, "Fractional-frequency rotor
motion due to nonsymmetric clearance effects", 1982): with e = (e_x, e_y) the
journal's radial displacement at the bearing (its centre relative to the housing)
and r = |e|,

    F = max(k (r − c) + d ṙ, 0) · e / r    for r > c,    F = 0 otherwise,

the force from the shaft on the housing [N]; ṙ = e · ė / r; damping only in
contact and no tension (the max). k, d are the bearing's radial stiffness and
damping. The axial and tilt parts of the bearing stay linear (the rows of k and c
other than the radial ones); an axial clearance is not modelled.

How it sits in the system: the clearance bearing is a :class:`~flexgear.builders.
parts.supports.Support` on ground that is not ``grounded`` (its spring is not in the
shaft's matrices). ``connect`` adds (1) the linear axial / tilt part as a constant
ObjectGenericODE2 over the shaft's nodes, mᵀ k_lin m; (2) for each node the radial
rows of the bearing map m touch, a massless auxiliary node (e_x, e_y)_j tied to
m_j q_j by an ObjectConnectorCoordinateVector (the mesh element's recipe,
docs/exudyn-notes.md), e = Σ_j (e_x, e_y)_j; (3) the law above as a compiled
forceUserFunction on those auxiliary nodes (at most 3 nodes: 6 symbolic entries,
under Exudyn 1.13.6's limit of 7). The equivalent model gives a clearance bearing
its own station (builders/shafts/segmented.py), so m touches one node; the rigid
model's one body node; the modal model's ring station. Implicit integrators only
(the constraints); the torsional model ignores clearance (no lateral motion).
For natural frequencies (``flexgear modes``) the bearing counts as its linear spring
(the journal on its race): :attr:`ClearanceConnection.linearised`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexgear.builders.parts.supports import BearingConnection, add_linear_coupling, node_sizes
from flexgear.builders.parts.symbolic import compile_user_function, esym

__all__ = ["ClearanceSupport", "ClearanceConnection", "clearance_force", "CLEARANCE"]

#: Added to r² under the square root [m²] (1 nm)²: keeps e / r finite at the centre.
_R_EPS2 = 1e-18
#: At most this many nodes under one bearing point (2 entries each, ≤ 7 per vector).
MAX_NODES = 3


def clearance_force(ex, ey, ex_t, ey_t, clearance: float, stiffness: float, damping: float,
                    sqrt=np.sqrt, where=np.where, maximum=np.maximum):
    """(F_x, F_y) [N] of the law in the module docstring from the journal's radial
    displacement (e_x, e_y) [m] and velocity [m/s] (numpy arrays, or symbolic
    scalars with Exudyn's sqrt / IfThenElse / max)."""
    r = sqrt(ex * ex + ey * ey + _R_EPS2)
    r_t = (ex * ex_t + ey * ey_t) / r
    gap = r - clearance
    zero = 0.0 if where is np.where else esym.Real(0.0)
    magnitude = where(gap > zero, maximum(stiffness * gap + damping * r_t, zero), zero)
    return magnitude * ex / r, magnitude * ey / r


@dataclass(frozen=True)
class ClearanceConnection(BearingConnection):
    """A clearance bearing's connection: its force, and ``linearised`` = (nodes,
    map m, k) for the modal analysis (the bearing as its full linear spring)."""

    linearised: tuple = ()
    nodes: tuple = ()  # the auxiliary nodes: the assembly records them (support_nodes)
    keep: tuple = ()  # the compiled law (its expression tree must stay alive)


class ClearanceSupport:
    """Ground, through a radial clearance (module docstring)."""

    grounded = False

    def connect(self, mbs, bearing, k, c, shaft_nodes, point_map) -> ClearanceConnection:
        from exudyn.itemInterface import MarkerNodeCoordinates, NodeGenericODE2, ObjectConnectorCoordinateVector
        from exudyn.itemInterface import ObjectGenericODE2
        nodes = list(shaft_nodes)
        sizes = node_sizes(mbs, nodes)
        m = np.asarray(point_map, float)
        starts = np.cumsum([0] + sizes[:-1])
        blocks = [m[:, s:s + n] for s, n in zip(starts, sizes)]
        # (1) the linear axial / tilt part: the bearing's k and c without the radial rows
        radial = [0, 1]
        k_lin, c_lin = np.array(k, float), np.array(c, float)
        k_lin[radial, :] = k_lin[:, radial] = 0.0
        c_lin[radial, :] = c_lin[:, radial] = 0.0
        # (2) auxiliary (e_x, e_y) per node that the radial rows touch
        touched = [j for j, b in enumerate(blocks) if np.any(b[radial])]
        if len(touched) > MAX_NODES:
            raise ValueError(f"bearing {bearing.name}: its point moves with {len(touched)} nodes; a clearance "
                             f"bearing needs at most {MAX_NODES} (give it a station of its own)")
        aux_nodes = []
        for j in touched:
            node, rows = nodes[j], blocks[j][radial]
            ref = np.asarray(mbs.GetNodeParameter(node, "referenceCoordinates"), float)
            q0 = np.asarray(mbs.GetNodeParameter(node, "initialCoordinates"), float) \
                if _has(mbs, node, "initialCoordinates") else np.zeros(len(ref))
            v0 = _initial_velocities(mbs, node, len(ref))
            aux = mbs.AddNode(NodeGenericODE2(name=f"{bearing.name}_aux{j}", numberOfODE2Coordinates=2,
                                              referenceCoordinates=[0.0, 0.0],
                                              initialCoordinates=(rows @ q0).tolist(),
                                              initialCoordinates_t=(rows @ v0).tolist()))
            m_n = mbs.AddMarker(MarkerNodeCoordinates(nodeNumber=node))
            m_a = mbs.AddMarker(MarkerNodeCoordinates(nodeNumber=aux))
            # Exudyn solves S1·q_aux = S0·(q_ref + q) + offset (the markers include the
            # reference coordinates; gear_mesh.py): S1 = I picks, offset = −S0·q_ref
            mbs.AddObject(ObjectConnectorCoordinateVector(
                name=f"{bearing.name}_rows{j}", markerNumbers=[m_n, m_a], scalingMarker0=rows.tolist(),
                scalingMarker1=np.eye(2).tolist(), offset=(-(rows @ ref)).tolist()))
            aux_nodes.append(int(aux))
        kr, dr, gap = float(k[0, 0]), float(c[0, 0]), float(bearing.radial_clearance)
        n_aux = 2 * len(aux_nodes)

        def law(mbs, t, itemNumber, q, q_t):
            ex = sum(q[2 * i] for i in range(len(aux_nodes)))
            ey = sum(q[2 * i + 1] for i in range(len(aux_nodes)))
            ex_t = sum(q_t[2 * i] for i in range(len(aux_nodes)))
            ey_t = sum(q_t[2 * i + 1] for i in range(len(aux_nodes)))
            fx, fy = clearance_force(ex, ey, ex_t, ey_t, gap, kr, dr, esym.sqrt, esym.IfThenElse, esym.max)
            return [-fx, -fy] * len(aux_nodes)  # the housing pushes the journal back

        func = None
        if aux_nodes:
            func = compile_user_function(mbs, law, "forceUserFunction", "ObjectGenericODE2",
                                         {"q": n_aux, "q_t": n_aux})
            zeros = np.zeros((n_aux, n_aux))
            mbs.AddObject(ObjectGenericODE2(name=f"{bearing.name}_clearance", nodeNumbers=aux_nodes,
                                            massMatrix=zeros, stiffnessMatrix=zeros, dampingMatrix=zeros,
                                            forceUserFunction=func))
        linear_force = (add_linear_coupling(mbs, f"{bearing.name}_linear", nodes, m, k_lin, c_lin)
                        if np.any(k_lin) or np.any(c_lin) else lambda r: np.zeros((r.time.size, 3)))
        aux_t = tuple(aux_nodes)

        def force(r):
            out = linear_force(r)
            if aux_t:
                ex = sum(r.q[a][:, 0] for a in aux_t)
                ey = sum(r.q[a][:, 1] for a in aux_t)
                ex_t = sum(r.v[a][:, 0] for a in aux_t)
                ey_t = sum(r.v[a][:, 1] for a in aux_t)
                fx, fy = clearance_force(ex, ey, ex_t, ey_t, gap, kr, dr)
                out[:, 0] += fx
                out[:, 1] += fy
            return out

        return ClearanceConnection(bearing.name, force, linearised=(tuple(nodes), m, np.asarray(k, float)),
                                   nodes=aux_t, keep=(func,) if func is not None else ())


def _has(mbs, node, name: str) -> bool:
    try:
        mbs.GetNodeParameter(node, name)
        return True
    except Exception:  # noqa: BLE001 - Exudyn raises a plain RuntimeError / ValueError
        return False


def _initial_velocities(mbs, node, n: int) -> np.ndarray:
    for name in ("initialVelocities", "initialCoordinates_t"):
        if _has(mbs, node, name):
            return np.asarray(mbs.GetNodeParameter(node, name), float)
    return np.zeros(n)


CLEARANCE = ClearanceSupport()
