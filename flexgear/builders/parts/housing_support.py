"""Bearings on a housing: a linear reduced structure on mounts to ground.

The housing is any linear structure given by its reduced matrices over n
coordinates q_h (:class:`ReducedHousing`): a Craig-Bampton reduction of a
finite-element housing, or a rigid body (:func:`rigid_housing`, 6 coordinates). It
enters Exudyn as ``NodeGenericODE2`` nodes (one per interface's coordinates and one
for the rest, :func:`coordinate_groups`) and ONE constant ``ObjectGenericODE2`` over
them with M, K + Σ_m S_mᵀ k_m S_m and D + Σ_m S_mᵀ c_m S_m (its
mounts' springs and dampers to ground at the mount interfaces). Each bearing is the
spring-damper k, c (6 × 6) on the relative motion of the shaft and the housing at
the bearing point, g q = m q_s − S_seat q_h (m: the shaft discretization's bearing
map, S_seat: the housing's interface map of the seat named after the bearing): one
constant ``ObjectGenericODE2`` over [shaft nodes, the seat's housing node] with gᵀ k g and
gᵀ c g (builders/parts/supports.py :func:`add_linear_coupling`). No per-step Python.

Outputs (besides ``bearing/<name>/x|y|z``, the force from the shaft on the housing):
``housing/mount/<name>/x|y|z``, the mount's force on the ground
k_m S_m q_h + c_m S_m q̇_h [N]; with a ``surface``, ``housing/surface_velocity_rms``
and ``housing/erp`` (:class:`HousingSupport` ``channels``): with v_i the normal
velocity and A_i the area of surface point i, the area-weighted spatial RMS
√(Σ A_i v_i² / Σ A_i) [m/s] and the equivalent radiated power ERP = ρ c Σ A_i v_i²
[W] (radiation efficiency 1: an upper bound of the radiated sound power; e.g.
D. Fritze, S. Marburg, H.-J. Hardtke, "Estimation of radiated sound power: a case
study on common approximation methods", Acta Acustica united with Acustica, 2009),
both quadratic forms q̇_hᵀ G q̇_h of the recorded reduced velocities with
G = Bᵀ diag(A) B precomputed.

Damping: ``ReducedHousing.damping`` when given, else stiffness-proportional
(Rayleigh) D = β K with ``damping_beta`` β [s], modal damping ratio ζ = β ω / 2
(R. W. Clough, J. Penzien, *Dynamics of Structures*, 2nd ed., 1993, §12-4).
A rigid housing has K = 0: its only damping is its mounts'.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexgear.analysis.acoustics import RHO_C_AIR  # ρ c of air at 20 °C, 101.325 kPa (ISO 2533)
from flexgear.builders.base import ChannelSpec
from flexgear.builders.parts.supports import BearingConnection, add_linear_coupling
from flexgear.model.housing import SUPPORT_NAME, mount_matrices, rigid_point_map

__all__ = ["ReducedHousing", "rigid_housing", "rigid_surface", "housing_from_case", "HousingSupport",
           "HousingConnection", "RHO_C_AIR", "DEFAULT_BETA"]

#: Stiffness-proportional damping of a housing without its own damping matrix [s]:
#: ζ = β ω / 2 = 1.6 % at 1 kHz (a cast housing's modal damping, order of magnitude).
DEFAULT_BETA = 5.0e-6


@dataclass(frozen=True, eq=False)
class ReducedHousing:
    """A linear housing over n reduced coordinates q_h, SI.

    mass, stiffness : n × n (symmetric); damping : n × n, or None for D = β K with
    ``damping_beta`` β [s] (module docstring). interfaces : seat / mount name -> 6 × n S,
    the interface point's [u_x, u_y, u_z, θ_x, θ_y, θ_z] = S q_h (global axes; a
    bearing's seat carries the bearing's name). points : the same names -> the
    point's global position [m]. mounts : mount name (one of ``interfaces``) ->
    (6 × 6 stiffness, 6 × 6 damping) to ground at that interface. surface :
    n_surface × n B, the outward normal velocity at surface points v_n = B q̇_h
    [m/s], with ``areas`` [m²] the points' areas (radiated-noise outputs; optional).
    """

    mass: np.ndarray
    stiffness: np.ndarray
    interfaces: dict[str, np.ndarray]
    points: dict[str, np.ndarray]
    mounts: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    damping: np.ndarray | None = None
    damping_beta: float = DEFAULT_BETA
    surface: np.ndarray | None = None
    areas: np.ndarray | None = None

    def __post_init__(self):
        n = self.n
        for label, a in (("mass", self.mass), ("stiffness", self.stiffness), ("damping", self.damping)):
            if a is None:
                continue
            a = np.asarray(a, float)
            if a.shape != (n, n) or not np.all(np.isfinite(a)):
                raise ValueError(f"housing {label}: expected a finite {n} × {n} matrix, got shape {a.shape}")
            if not np.allclose(a, a.T, rtol=1e-9, atol=1e-12 * max(np.abs(a).max(), 1e-300)):
                raise ValueError(f"housing {label} matrix is not symmetric")
        for name, s in self.interfaces.items():
            if np.shape(s) != (6, n):
                raise ValueError(f"housing interface {name!r}: expected a 6 × {n} map, got {np.shape(s)}")
            if name not in self.points:
                raise ValueError(f"housing interface {name!r} has no point")
        for name, (k, c) in self.mounts.items():
            if name not in self.interfaces:
                raise ValueError(f"housing mount {name!r} is not one of the interfaces {sorted(self.interfaces)}")
            if np.shape(k) != (6, 6) or np.shape(c) != (6, 6) or not np.all(np.isfinite(k)) \
                    or not np.all(np.isfinite(c)):
                raise ValueError(f"housing mount {name!r}: expected finite 6 × 6 stiffness and damping")
        if (self.surface is None) != (self.areas is None):
            raise ValueError("housing surface: give both the velocity map B and the areas, or neither")
        if self.surface is not None:
            b, a = np.asarray(self.surface, float), np.asarray(self.areas, float)
            if b.ndim != 2 or b.shape[1] != n or a.shape != (b.shape[0],):
                raise ValueError(f"housing surface: B must be n_surface × {n} and areas n_surface long, "
                                 f"got {b.shape} and {a.shape}")
            if not np.all(a > 0.0) or not np.all(np.isfinite(b)):
                raise ValueError("housing surface: areas must be > 0 and B finite")

    @property
    def n(self) -> int:
        return int(np.shape(self.mass)[0])

    def mount_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(Σ_m S_mᵀ k_m S_m, Σ_m S_mᵀ c_m S_m), n × n: the mounts' springs and
        dampers to ground on the reduced coordinates (a spring k between the
        interface point's motion S_m q_h and the fixed ground stores
        ½ (S_m q_h)ᵀ k (S_m q_h): the congruence of k by S_m)."""
        n = self.n
        K, D = np.zeros((n, n)), np.zeros((n, n))
        for name, (k, c) in self.mounts.items():
            s = np.asarray(self.interfaces[name], float)
            K += s.T @ np.asarray(k, float) @ s
            D += s.T @ np.asarray(c, float) @ s
        return K, D

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, K, D) of the housing on its mounts: K + Σ_m S_mᵀ k_m S_m, D (or β K)
        + Σ_m S_mᵀ c_m S_m (:meth:`mount_matrices`)."""
        M, K = np.asarray(self.mass, float), np.asarray(self.stiffness, float)
        D = np.asarray(self.damping, float) if self.damping is not None else self.damping_beta * K
        k_mounts, c_mounts = self.mount_matrices()
        return M, K + k_mounts, D + c_mounts

    def radiation_matrix(self) -> np.ndarray | None:
        """G = Bᵀ diag(A) B (n × n): Σ_i A_i v_i² = q̇ᵀ G q̇; None without a surface."""
        if self.surface is None:
            return None
        b = np.asarray(self.surface, float)
        return b.T @ (np.asarray(self.areas, float)[:, None] * b)


def rigid_housing(mass: float, inertia_tensor, centre, seat_points: dict, mount_points: dict,
                  mounts: dict | None = None, surface=None, areas=None) -> ReducedHousing:
    """The :class:`ReducedHousing` of a rigid body: q_h = [u_c; θ] (translation of its
    centre of mass ``centre`` [m], small rotation [rad]); M = diag(m I, J_c)
    (Newton–Euler about the centre of mass; Shabana, *Dynamics of Multibody
    Systems*, 2005, ch. 3), K = 0; every seat and mount point p maps by
    S = [[I, −skew(p − c)], [0, I]] (:func:`~flexgear.model.housing.rigid_point_map`).

    inertia_tensor : 3 × 3 (or the 3 principal values) about the centre [kg·m²];
    seat_points / mount_points : name -> position [m]; mounts : mount name ->
    (6 × 6 k, 6 × 6 c) (default: none); surface, areas : see ReducedHousing
    (:func:`rigid_surface` makes B for points with normals)."""
    c = np.asarray(centre, float)
    j = np.asarray(inertia_tensor, float)
    j = np.diag(j) if j.ndim == 1 else j
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[3:, 3:] = j
    points = {**{k: np.asarray(p, float) for k, p in seat_points.items()},
              **{k: np.asarray(p, float) for k, p in mount_points.items()}}
    if len(points) != len(seat_points) + len(mount_points):
        raise ValueError("a seat and a mount share a name")
    return ReducedHousing(mass=M, stiffness=np.zeros((6, 6)), damping=np.zeros((6, 6)),
                          interfaces={k: rigid_point_map(p, c) for k, p in points.items()}, points=points,
                          mounts=dict(mounts or {}), surface=surface, areas=areas)


def rigid_surface(centre, points, normals) -> np.ndarray:
    """B (n_points × 6) of a rigid housing: v_n,i = n_iᵀ [I, −skew(p_i − c)] q̇_h, the
    normal velocity at surface point p_i with outward unit normal n_i."""
    return np.array([np.asarray(nv, float) @ rigid_point_map(p, centre)[:3]
                     for p, nv in zip(points, normals)])


def housing_from_case(case) -> ReducedHousing:
    """The ReducedHousing of the case's rigid ``[housing]``: its seats at the bearing
    points (shaft x, y, bearing z) of the bearings on it. (Kind "box", the
    Craig-Bampton box, is flexgear/housing/from_case.py; the assembly picks.) A case
    cut down to part of its gearbox (one shaft alone, as
    :func:`~flexgear.analysis.modes.shaft_modes` builds it) keeps the seats of the
    listed bearings it still has (the loader has checked the names of the whole case)."""
    h = case.housing
    if h.kind != "rigid":
        raise ValueError(f"housing.kind {h.kind!r}: only \"rigid\" is built")
    gb = case.gearbox
    present = {b.name: b for b in gb.bearings}
    seats = {}
    for name in h.bearings:
        b = present.get(name)
        if b is None:
            continue
        x, y = gb.shaft(b.shaft).position
        seats[name] = (x, y, b.z_position)
    return rigid_housing(h.mass, h.inertia, h.centre, seats, {m.name: m.position for m in h.mounts},
                         mounts={m.name: mount_matrices(m) for m in h.mounts})


@dataclass(frozen=True)
class HousingConnection(BearingConnection):
    """A bearing on the housing: its force, the housing's nodes (``nodes``; the
    reduced coordinates from recorded states: ``coordinates``), and ``linearised``
    = (shaft nodes, m, k) for ``flexgear modes``, which counts the bearing as its spring to ground (the housing's own modes are
    not in the system modes yet; ``flexgear modes`` lists them on their own,
    flexgear/analysis/housing_modes.py)."""

    nodes: tuple = ()
    linearised: tuple = ()
    coordinates: object = None  # HousingSupport.coordinates: q_h (samples, n) from recorded per-node states


def coordinate_groups(reduced: ReducedHousing) -> list[np.ndarray]:
    """The housing's coordinates split into groups: the columns each seat's or
    mount's interface map touches, when no two interfaces share one (a
    Craig-Bampton housing: each master's six coordinates), then the rest (the
    fixed-interface modes); else (a rigid housing: every map touches all six) one
    group of all n."""
    n = reduced.n
    used = np.zeros(n, dtype=bool)
    groups = []
    for name in reduced.interfaces:
        cols = np.flatnonzero(np.any(np.asarray(reduced.interfaces[name], float) != 0.0, axis=0))
        if cols.size == 0:
            continue
        if np.any(used[cols]):
            return [np.arange(n)]
        used[cols] = True
        groups.append(cols)
    rest = np.flatnonzero(~used)
    return groups + ([rest] if rest.size else [])


class HousingSupport:
    """The :class:`~flexgear.builders.parts.supports.Support` of bearings on a
    :class:`ReducedHousing` (module docstring). One instance per built system: the
    housing's node is added on the first ``connect`` to a system (a new system gets
    a new node)."""

    grounded = False

    def __init__(self, reduced: ReducedHousing, name: str = SUPPORT_NAME):
        self.reduced, self.name = reduced, name
        self._mbs = None
        self.node: int | None = None  # the first of ``nodes`` (None before the housing is in a system)
        self.nodes: list[int] = []

    def _housing_nodes(self, mbs) -> list[int]:
        """The housing's nodes in ``mbs`` (added on the first call for a system):
        one per group of :func:`coordinate_groups`, so that a bearing's coupling
        object spans its seat's coordinates only, not all n (measured on the
        six-speed case: benchmarks/README.md "Housing")."""
        if self._mbs is not mbs:
            from exudyn.itemInterface import NodeGenericODE2, ObjectGenericODE2
            nodes = []
            for j, cols in enumerate(coordinate_groups(self.reduced)):
                zeros = [0.0] * len(cols)
                nodes.append(int(mbs.AddNode(NodeGenericODE2(
                    name=f"{self.name}_coordinates_{j}", numberOfODE2Coordinates=len(cols),
                    referenceCoordinates=zeros, initialCoordinates=zeros, initialCoordinates_t=zeros))))
            self.bind(nodes)
            p = self.order
            M, K, D = (A[np.ix_(p, p)] for A in self.reduced.matrices())
            mbs.AddObject(ObjectGenericODE2(name=self.name, nodeNumbers=self.nodes, massMatrix=M,
                                            stiffnessMatrix=K, dampingMatrix=D))
            self._mbs = mbs
        return self.nodes

    def bind(self, nodes) -> None:
        """Read the housing's coordinates from ``nodes`` (one per group of
        :func:`coordinate_groups`, in order): what adding the housing to a system
        does, and what computing its channels from recorded states needs."""
        groups = coordinate_groups(self.reduced)
        if len(nodes) != len(groups):
            raise ValueError(f"the housing's coordinates are in {len(groups)} nodes, got {len(nodes)}")
        self.groups, self.order = groups, np.concatenate(groups)
        self.nodes, self.node = [int(n) for n in nodes], int(nodes[0])

    def coordinates(self, per_node: dict) -> np.ndarray:
        """The recorded reduced coordinates (or velocities) q_h in the housing's own
        order, (samples, n), from a result's per-node arrays (``r.q`` / ``r.v``)."""
        stacked = np.hstack([np.asarray(per_node[n]).reshape(len(per_node[n]), -1) for n in self.nodes])
        out = np.empty_like(stacked)
        out[:, self.order] = stacked
        return out

    def connect(self, mbs, bearing, k, c, shaft_nodes, point_map) -> HousingConnection:
        nodes = self._housing_nodes(mbs)
        seats = self.reduced.interfaces
        if bearing.name not in seats or bearing.name in self.reduced.mounts:
            raise ValueError(f"bearing {bearing.name}: the housing has no seat of that name "
                             f"(seats: {sorted(set(seats) - set(self.reduced.mounts))})")
        s = np.asarray(seats[bearing.name], float)[:, self.order]
        g = np.hstack([np.asarray(point_map, float), -s])
        force = add_linear_coupling(mbs, f"{bearing.name}_on_{self.name}", list(shaft_nodes) + nodes, g, k, c)
        return HousingConnection(bearing.name, force, nodes=tuple(nodes),
                                 linearised=(tuple(shaft_nodes), np.asarray(point_map, float), np.asarray(k, float)),
                                 coordinates=self.coordinates)

    def info(self) -> dict:
        """What the built model's ``info`` says of the housing."""
        red = self.reduced
        return {self.name: {"coordinates": red.n, "mounts": sorted(red.mounts),
                            "seats": sorted(set(red.interfaces) - set(red.mounts)),
                            "surface_points": 0 if red.surface is None else int(np.shape(red.surface)[0])}}

    def summaries(self) -> dict:
        """``housing_bands`` (with a surface): one-third-octave band levels of the ERP
        [dB re 1 pW] and of the area-weighted mean-square surface normal velocity
        [dB re 1 nm/s] over the whole run (rectangular window, mean removed, so the
        bands add up to the mean ERP: Parseval), with their energetic sums
        (flexgear.analysis.acoustics: IEC 61260-1 base-10 bands,
        :func:`~flexgear.analysis.acoustics.reduced_surface_power`)."""
        if self.node is None or self.reduced.surface is None:
            return {}
        G, area = self.reduced.radiation_matrix(), float(np.sum(self.reduced.areas))

        def bands(r) -> dict:
            from flexgear.analysis.acoustics import V_REF, W_REF, PowerSpectrum, band_levels, reduced_surface_power
            p = reduced_surface_power(r.time, self.coordinates(r.v), G)
            erp = band_levels(PowerSpectrum(p.freq, RHO_C_AIR * p.power, p.df, p.n, p.window, "W"), W_REF)
            vel = band_levels(PowerSpectrum(p.freq, p.power / area, p.df, p.n, p.window, "m2/s2"), V_REF ** 2)
            finite = lambda a: [float(x) if np.isfinite(x) else None for x in a]  # noqa: E731 (−inf: an empty band)
            return {"t0_s": float(r.time[0]), "t1_s": float(r.time[-1]), "window": p.window,
                    "references": {"erp": "1 pW (ISO 80000-8)", "velocity": "1 nm/s (ISO 1683)"},
                    "nominal_hz": [float(f) for f in erp.bands.nominal], "centre_hz": [float(f) for f in erp.bands.centre],
                    "complete": [bool(c) for c in erp.complete], "erp_dB": finite(erp.level),
                    "velocity_dB": finite(vel.level), "erp_sum_dB": float(erp.overall_level),
                    "velocity_sum_dB": float(vel.overall_level), "mean_erp_W": float(erp.total)}
        return {f"{self.name}_bands": bands}

    def channels(self) -> dict[str, ChannelSpec]:
        """``housing/mount/<name>/x|y|z`` and, with a surface, the radiated-noise
        channels; empty before the housing is in a system."""
        if self.node is None:
            return {}
        red, ch, coords = self.reduced, {}, self.coordinates
        for name, (k, c) in red.mounts.items():
            s = np.asarray(red.interfaces[name], float)
            kp, dp = (np.asarray(k, float) @ s)[:3], (np.asarray(c, float) @ s)[:3]
            for a, key in enumerate("xyz"):
                ch[f"{self.name}/mount/{name}/{key}"] = ChannelSpec(
                    "N", lambda r, kp=kp[a], dp=dp[a]: coords(r.q) @ kp + coords(r.v) @ dp,
                    "force of the mount on the ground (k_m S_m q_h + c_m S_m q̇_h)")
        G = red.radiation_matrix()
        if G is not None:
            area = float(np.sum(red.areas))

            def power(r):  # Σ A_i v_i² = q̇ᵀ G q̇ per sample, without the n_samples × n_surface velocities
                v = coords(r.v)
                return np.einsum("ij,ij->i", v @ G, v)
            ch[f"{self.name}/surface_velocity_rms"] = ChannelSpec(
                "m/s", lambda r: np.sqrt(np.maximum(power(r), 0.0) / area),
                "area-weighted spatial RMS of the surface normal velocity, √(Σ A_i v_i² / Σ A_i)")
            ch[f"{self.name}/erp"] = ChannelSpec(
                "W", lambda r: RHO_C_AIR * power(r),
                "equivalent radiated power ρ c Σ A_i v_i² (air at 20 °C, radiation efficiency 1)")
        return ch
