"""Natural frequencies: of each shaft alone and of the assembled gearbox, linearised.

The built model's shaft superelements already hold constant M and K over the body
nodes (builders/assembly.py); the system matrices are those blocks placed on one
global coordinate vector, plus, for every *loaded* mesh, its linear twin
k g gᵀ (g = [G_p, −G_w] of the flank that carries the load; docs/exudyn-notes.md: the
massless auxiliary coordinates of the mesh element make the mass matrix singular,
so they are not used here). A mesh with a disengaged loose gear is left open (that
gear is free), as in seed 004's "natural frequencies of the torsional linear
system" per engaged gear. A speed-driven engine holds its input station's spin
(a prescribed angle); a torque-driven one leaves it free. Gyroscopic terms are left
out (undamped eigenproblem K φ = ω² M φ).

Each mode is classified by the split of its kinetic energy ½ ω² φᵀMφ over the body
coordinates: spin θ_z → "torsion", axial u_z → "axial", lateral u_x, u_y and tilts
θ_x, θ_y → "bending"; modal coordinates of flexible shafts are attributed by their
coupling to these (M-weighted). The largest share names the mode; the shares are
reported too.

The eigenvectors themselves (mass-normalised, on the global coordinates) come
from :func:`system_mode_vectors` (or ``solve_modes(..., return_vectors=True)``);
:mod:`flexgear.analysis.shape_export` turns them into shaft mode shapes.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg

from flexgear.model.case import Case
from flexgear.model.train import gear_geometry, initial_speeds, turns_with_shaft

KINDS = ("bending", "torsion", "axial")
RIGID_HZ = 1.0  # Hz: below this a mode is a rigid-body motion (no gearbox mode is that low)


@dataclass(frozen=True)
class Mode:
    """One natural mode: frequency [Hz], kind and kinetic-energy shares."""

    hz: float
    kind: str
    shares: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"hz": self.hz, "kind": self.kind, "shares": self.shares}


def system_matrices(case: Case, built, loaded_meshes: dict[str, float]):
    """Global (M, K, kinds) of a built lumped/modal model.

    loaded_meshes : mesh name -> linearised stiffness [N/m] of its twin.
    kinds : per global coordinate "bending" | "torsion" | "axial", or for a modal
    coordinate its (bending, torsion, axial) shares ("modal" when unknown).
    """
    sh = built.handles.shafts
    index: dict[int, int] = {}
    sizes: dict[int, int] = {}
    kinds: list[str] = []
    for sn in sh.values():
        kind = sn.node_kind  # coordinates per body node (builders/parts/nodes.py)
        n_modal = sn.K.shape[0] - kind.size * (len(sn.all_nodes) - (sn.modal_node is not None))
        for n in sn.all_nodes:
            size = n_modal if n == sn.modal_node else kind.size
            index[n], sizes[n] = len(kinds), size
            if n != sn.modal_node:
                kinds += list(kind.coordinate_kinds)
            elif sn.modal_shares is not None:
                kinds += [tuple(row) for row in sn.modal_shares]
            else:
                kinds += ["modal"] * size
    n_total = len(kinds)
    M, K = np.zeros((n_total, n_total)), np.zeros((n_total, n_total))
    for sn in sh.values():
        dofs = np.concatenate([np.arange(index[n], index[n] + sizes[n]) for n in sn.all_nodes])
        M[np.ix_(dofs, dofs)] += sn.M
        K[np.ix_(dofs, dofs)] += sn.K
    for conn in getattr(built.handles, "bearings", {}).values():
        # a bearing whose spring is not in the shaft's matrices but which asks to count as
        # its linear spring here (a clearance bearing: the journal on its race)
        nodes, m, k = getattr(conn, "linearised", ()) or (None, None, None)
        if nodes is None:
            continue
        dofs = np.concatenate([np.arange(index[n], index[n] + sizes[n]) for n in nodes])
        K[np.ix_(dofs, dofs)] += m.T @ k @ m
    for h in built.handles.meshes:
        if h.name not in loaded_meshes:
            continue
        flank = 0 if h.kinematics.drive_sign > 0 else 1
        mesh = case.gearbox.mesh(h.name)
        pn, wn = built.handles.gear_node[mesh.pinion], built.handles.gear_node[mesh.wheel]
        kind = built.handles.node_kind
        g = np.zeros(n_total)
        g[index[pn]:index[pn] + kind.size] += kind.rows(h.kinematics.g_pinion[flank])
        g[index[wn]:index[wn] + kind.size] -= kind.rows(h.kinematics.g_wheel[flank])
        K += loaded_meshes[h.name] * np.outer(g, g)
    return M, K, kinds, index


def loaded_meshes(case: Case, built) -> dict[str, float]:
    """Meshes whose two gears both turn with their shafts (fixed or engaged at
    t = 0), with the stiffness of their linear twin [N/m]: the mean mesh stiffness
    of the linear law, or for IMPACT the tangent stiffness e K δ^(e−1) at the static
    deflection under the nominal load (power balance from the initial speeds)."""
    gb, man = case.gearbox, case.manoeuvre
    shaft_w, gear_w = initial_speeds(case)
    out = {}
    for h in built.handles.meshes:
        m = gb.mesh(h.name)
        gears = [gb.gear(m.pinion), gb.gear(m.wheel)]
        if not all(turns_with_shaft(case, g) for g in gears):
            continue
        law = h.law
        if law.kind == "linear":
            out[h.name] = law.stiffness
            continue
        wheel = gears[1]
        torque = 0.0
        if man.load is not None and gear_w[wheel.name] != 0.0:
            torque = abs(man.load.torque * shaft_w[man.load.shaft] / gear_w[wheel.name])
        geo = gear_geometry(wheel)
        force = torque / (geo.base_radius * np.cos(geo.base_helix_angle))
        delta = max((force / law.stiffness) ** (1.0 / law.exponent), 1e-7)
        out[h.name] = law.exponent * law.stiffness * delta ** (law.exponent - 1.0)
    return out


def solve_modes(M, K, kinds, fixed: list[int] = (), n: int = 20, return_vectors: bool = False):
    """Undamped modes of K φ = ω² M φ with the coordinates ``fixed`` held; the
    first n elastic modes (rigid-body modes dropped).

    Returns the list of :class:`Mode`; with ``return_vectors`` the tuple
    ``(modes, vectors)``, ``vectors`` (n_coordinates, len(modes)): column j is
    mode j's eigenvector φ_j on every global coordinate (the held ones 0),
    mass-normalised (φ_jᵀ M φ_j = 1) as :func:`scipy.linalg.eigh` returns it.
    """
    keep = np.setdiff1d(np.arange(M.shape[0]), np.asarray(fixed, int))
    Mk, Kk = M[np.ix_(keep, keep)], K[np.ix_(keep, keep)]
    massless = np.diag(Mk) <= 0.0
    if massless.any():  # coordinates without inertia: condense statically
        raise ValueError("a coordinate has no mass: the model cannot be analysed for modes")
    lam, vecs = scipy.linalg.eigh(0.5 * (Kk + Kk.T), 0.5 * (Mk + Mk.T))
    kinds_k = [kinds[i] for i in keep]
    modes, columns = [], []
    for j, (lam_i, v) in enumerate(zip(lam, vecs.T)):
        hz = float(np.sqrt(max(lam_i, 0.0)) / (2 * np.pi))
        if hz < RIGID_HZ:
            continue
        modes.append(_classify(hz, v, Mk, kinds_k))
        columns.append(j)
        if len(modes) == n:
            break
    if not return_vectors:
        return modes
    vectors = np.zeros((M.shape[0], len(columns)))
    vectors[keep] = vecs[:, columns]
    return modes, vectors


def _classify(hz, v, M, kinds) -> Mode:
    """Kinetic-energy shares: e_i = v_i (M v)_i summed per kind. A modal coordinate
    of a flexible shaft carries its fixed-interface mode's own (bending, torsion,
    axial) shares (fe/mode_shapes.py); one without them ("modal") is split like the
    physical coordinates."""
    mv = M @ v
    e = v * mv
    shares = {k: 0.0 for k in KINDS}
    modal = 0.0
    for ei, k in zip(e, kinds):
        if isinstance(k, tuple):
            for kind, frac in zip(KINDS, k):
                shares[kind] += ei * frac
        elif k == "modal":
            modal += ei
        else:
            shares[k] += ei
    phys = sum(shares.values())
    if modal and phys > 0:
        for k in KINDS:
            shares[k] += modal * shares[k] / phys
    total = sum(shares.values()) or 1.0
    shares = {k: round(float(val / total), 4) for k, val in shares.items()}
    return Mode(hz=hz, kind=max(shares, key=shares.get), shares=shares)


def engine_fixed_dofs(case: Case, built, index) -> list[int]:
    """The input station's spin when the engine prescribes the speed."""
    if case.manoeuvre.engine is None or case.manoeuvre.engine.mode != "speed":
        return []
    sn = built.handles.shafts[case.manoeuvre.engine.shaft]
    return [index[sn.nodes[0]] + sn.node_kind.spin]


def lock_engaged_synchronizers(case: Case, built, K: np.ndarray, index) -> None:
    """Add to ``K`` a torsional spring of the synchronizer's stiffness between every
    loose gear engaged at t = 0 and its shaft station (the spins): the coupling the
    engaged gear's torque goes through (without it the shaft behind an engaged gear
    is free to spin)."""
    from flexgear.model.train import engaged_at_start
    engaged = engaged_at_start(case)
    spin = built.handles.node_kind.spin  # the spin's place among a body node's coordinates
    for link in built.handles.syncs:
        if link.gear not in engaged or link.stiffness <= 0.0:
            continue
        g = np.zeros(K.shape[0])
        g[index[link.shaft_node] + spin] += 1.0
        g[index[link.gear_node] + spin] -= 1.0
        K += link.stiffness * np.outer(g, g)


def system_modes(case: Case, builder, n: int = 20) -> list[Mode]:
    """Modes of the whole gearbox linearised about its engaged-gear state (loaded
    meshes as their linear twins, engaged synchronizers as their torsional springs)."""
    built = builder.build(case)
    M, K, kinds, index = system_matrices(case, built, loaded_meshes(case, built))
    lock_engaged_synchronizers(case, built, K, index)
    return solve_modes(M, K, kinds, engine_fixed_dofs(case, built, index), n)


@dataclass(frozen=True, eq=False)
class SystemModeVectors:
    """The system modes of :func:`system_mode_vectors` with their eigenvectors.

    Attributes
    ----------
    modes : the modes, lowest first (as :func:`system_modes` returns them)
    vectors : (n_coordinates, len(modes)) mass-normalised eigenvectors
        (:func:`solve_modes`), on the global coordinates of ``index``
    index : Exudyn node number -> its first global coordinate
        (:func:`system_matrices`); a body node has 6 coordinates
        [u_x, u_y, u_z, θ_x, θ_y, θ_z], a modal node its modal coordinates
    built : the built model whose matrices were used (``handles.shafts``
        maps each shaft to its station nodes)
    """

    modes: list[Mode]
    vectors: np.ndarray
    index: dict[int, int]
    built: object


def system_mode_vectors(case: Case, builder, n: int = 20) -> SystemModeVectors:
    """:func:`system_modes` with the eigenvectors, the coordinate index and the
    built model (same numbers: the same matrices and eigensolver)."""
    built = builder.build(case)
    M, K, kinds, index = system_matrices(case, built, loaded_meshes(case, built))
    modes, vectors = solve_modes(M, K, kinds, engine_fixed_dofs(case, built, index), n, return_vectors=True)
    return SystemModeVectors(modes=modes, vectors=vectors, index=index, built=built)


def _distinct(values: list[float], rel: float = 2e-3) -> list[float]:
    """Frequencies with repeated ones (the x/y pairs of an axisymmetric shaft,
    split by up to ~1e-4 on an unstructured mesh) once."""
    out: list[float] = []
    for v in sorted(values):
        if not out or v - out[-1] > rel * max(v, 1.0):
            out.append(v)
    return out


def shaft_modes(case: Case, builder, n: int = 24) -> dict[str, dict[str, list[float]]]:
    """Each shaft alone (with its gears; loose ones free to turn), free-free (no bearings) and
    supported (its bearings): {shaft: {"free_free": {kind_hz: [...]}, "supported":
    {...}}}; repeated frequencies (x/y bending pairs) are listed once."""
    out = {}
    gb = case.gearbox
    for shaft in gb.shafts:
        alone = {}
        for label, bearings in (("free_free", ()), ("supported", gb.bearings_on(shaft.name))):
            sub = replace(gb, shafts=(shaft,), gears=gb.gears_on(shaft.name), meshes=(),
                          bearings=tuple(bearings), synchronizers=())
            man = replace(case.manoeuvre, engine=None, load=None, drags=(), shifts=(), clutch=None,
                          vehicle=None)
            sub_case = replace(case, gearbox=sub, manoeuvre=man)
            M, K, kinds, _ = system_matrices(sub_case, builder.build(sub_case), {})
            modes = solve_modes(M, K, kinds, (), n)
            alone[label] = {f"{k}_hz": _distinct([m.hz for m in modes if m.kind == k]) for k in KINDS}
        out[shaft.name] = alone
    return out
