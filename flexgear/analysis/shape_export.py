"""Mode shapes of the shafts: station motions along z, PNG plots, VTU files for ParaView.

What a mode shape is here
-------------------------
The system modes of :mod:`flexgear.analysis.modes` are eigenvectors φ of the
undamped, linearised K φ = ω² M φ on the built model's global coordinates
(:func:`~flexgear.analysis.modes.system_mode_vectors`). Each shaft's part of φ is

* the motion of its *stations* (the shaft's Exudyn body nodes, on its axis):
  ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` — lateral displacements, axial
  displacement, tilts and spin (small rotation vector, right-handed, rad),
  for every model: the rigid model's one node at the shaft's centre of mass,
  the equivalent model's segment nodes, the modal model's Craig-Bampton
  masters (:class:`ShaftShapes`);
* for the modal model also the amplitudes q of its fixed-interface modes. The
  displacement of every node of the shaft's Tet10 mesh is then
  u = Φ [x_stations; q] with Φ the Craig-Bampton shape matrix — the constraint
  modes of the station masters and the fixed-interface normal modes as nodal
  fields (Craig & Bampton, "Coupling of substructures for dynamic analyses",
  AIAA J. 6(7), 1968, 1313–1319; :func:`~flexgear.fe.craig_bampton.reduce_with_interfaces`).
  That is "mode expansion" of the reduced model to the full mesh: exact within
  the reduced basis, no further approximation.

Every mode is scaled so that its largest *surface displacement* at a station,
over all shafts — the largest of |u_x|, |u_y|, |u_z| and r·|θ_x|, r·|θ_y|,
r·|θ_z| with r the shaft's largest outer radius (:attr:`ShaftShapes.radius`);
for a shaft of one station (the rigid model) at its two ends too — is 1, and
that entry is positive. The stored numbers are therefore dimensionless for
translations (metres per metre of that largest displacement) and rad per metre
of it for rotations; :attr:`ModeShapes.scale` is the factor from the
mass-normalised eigenvector (φᵀ M φ = 1).

Files (:meth:`ModeShapes.write`)
--------------------------------
``modes_<model>_<shaft>.png``
    one figure per shaft (:func:`plot_shaft_shapes`): lateral (in the mode's
    plane on the shaft, and across it), torsion r·θ_z and axial u_z of every
    mode against z [mm], labelled with frequency and kind; drawn through the
    stations (equivalent), as the rigid motion over the shaft (rigid), or
    through slices of the expanded mesh (modal, :func:`section_motion`).
``modes_modal_<shaft>.vtu`` (modal model only)
    the shaft's Tet10 mesh as meshio ``"tetra10"`` cells with one point-data
    vector per system mode, ``mode_<k>_<hz>Hz`` (k from 1, zero-padded; hz with
    one decimal), the nodal displacement [u_x, u_y, u_z] on the scale above
    (the stations' surface moves by at most 1; points between stations may
    move more). In ParaView: open the file, *Warp By Vector* with the mode's
    array and a scale factor of a few % of the shaft length to see the shape;
    animate it by animating the warp's *Scale Factor* (Animation View) from
    −s to s.

Tet10 node order. The project's Tet10 (gmsh order, :data:`flexgear.fe.shaft_mesh.TET10_EDGES`)
has corners 0–3, then the mid-side nodes of the edges (0,1), (1,2), (0,2),
(0,3), (2,3), (1,3). meshio's ``"tetra10"`` is VTK's ``VTK_QUADRATIC_TETRA``
(cell type 24): corners 0–3, then edges (0,1), (1,2), (2,0), (0,3), (1,3),
(2,3) (VTK file formats, "VTK_QUADRATIC_TETRA"; meshio/gmsh/common.py converts
gmsh's tetra10 with the permutation [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]). The last
two mid-side nodes swap: :data:`TET10_TO_VTK` (derived from the two edge tables).

Every file is written atomically (:func:`flexgear.atomic.staged`).

Cost. The station motions come from the same eigensolution as the frequencies
(free). The VTU of a modal shaft needs Φ, which the cached Craig-Bampton basis
does not keep: :func:`fe_shapes` reassembles the shaft's Tet10 K, M and redoes
the reduction with ``return_shapes=True`` — about as long as building the basis
the first time (measured: the uniform 40 × 400 mm shaft at h = 20 mm, 3.6k DOF,
0.8 s; the three-speed gearbox's shafts at their default size, 12k / 12k / 23k
DOF, 12 / 12 / 20 s) — and holds a dense Φ of 3 n_nodes × (6 n_stations +
n_modes) floats (39k DOF, 80 columns: 25 MB). It is done once per shaft and
kept (:meth:`ModeShapes.fe`); the PNG of a modal shaft uses it too. The
recomputed basis is checked against the one the system modes were computed
with (reduced M and K equal to 1e-6, mode signs aligned), so the expansion uses
the very coordinates of the eigenvectors.

Condensed stations. With a fixed-interface cutoff (``[solver]
fixed_interface_cutoff_hz``) the modal builder condenses the bearing-only
stations and keeps only the fixed-interface modes below the cutoff
(:func:`~flexgear.builders.shafts.modal.condense_rings`); the eigenvector then has no
coordinates of those stations. Mode shapes of the modal model are therefore
computed with the uncondensed superelement (:func:`shape_builder`:
``ModalBuilder(cutoff_hz=None)``, the same mesh and basis): their frequencies
are those of the full Craig-Bampton basis and may differ slightly (the
condensation's error, tests/builders/test_modal_cutoff.py) from
:attr:`flexgear.api.Modes.system` of a case with a cutoff; every
:class:`ModeShapes` carries its own :class:`~flexgear.analysis.modes.Mode` list.
"""
from __future__ import annotations

import importlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexgear.analysis.modes import Mode, system_mode_vectors
from flexgear.atomic import staged
from flexgear.fe.shaft_mesh import TET10_EDGES, TET10_TO_VTK, VTK_TET10_EDGES  # noqa: F401 (re-exported)
from flexgear.model.case import Case
from flexgear.model.gearbox import Shaft

__all__ = ["COMPONENTS", "TET10_TO_VTK", "FeShapes", "ModeShapes", "ShaftShapes", "fe_shapes", "lateral_plane",
           "mode_shapes", "plot_shaft_shapes", "section_motion", "shape_builder", "vtu_mesh"]

#: The six station coordinates, in their order in :attr:`ShaftShapes.motion`.
COMPONENTS = ("u_x", "u_y", "u_z", "theta_x", "theta_y", "theta_z")


#: Relative agreement required between the recomputed and the cached reduced M, K.
BASIS_RTOL = 1e-6
DPI = 110


# --------------------------------------------------------------------------- #
# station shapes
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class ShaftShapes:
    """The stations of one shaft in every mode of a :class:`ModeShapes`.

    Attributes
    ----------
    shaft : the shaft's name
    z : (n,) station positions along the shaft axis [m]
    radius : the shaft's largest outer radius [m]: rotations times it are
        surface displacements (r θ_z of the spin, r θ_x, r θ_y of the tilts)
    span : (start, end) of the shaft [m]
    motion : (n_modes, n, 6) ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` of each station
        in each mode (translations [-], rotations [rad/m]: on the scale of the
        module docstring, the mode's largest station surface displacement = 1)
    modal : (n_modes, n_modal) the amplitudes of the shaft's fixed-interface
        modes on the same scale (modal model), else ``None``
    """

    shaft: str
    z: np.ndarray
    radius: float
    span: tuple[float, float]
    motion: np.ndarray
    modal: np.ndarray | None = None

    def __post_init__(self):
        for name in ("z", "motion", "modal"):
            value = getattr(self, name)
            if value is not None:
                value = np.array(value, dtype=float)
                value.setflags(write=False)
                object.__setattr__(self, name, value)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "span", (float(self.span[0]), float(self.span[1])))

    def component(self, name: str) -> np.ndarray:
        """(n_modes, n) one of :data:`COMPONENTS` at every station and mode."""
        return self.motion[:, :, COMPONENTS.index(name)]

    @property
    def lateral(self) -> np.ndarray:
        """(n_modes, n, 2) lateral displacements u_x, u_y."""
        return self.motion[:, :, 0:2]

    @property
    def axial(self) -> np.ndarray:
        """(n_modes, n) axial displacement u_z."""
        return self.motion[:, :, 2]

    @property
    def tilt(self) -> np.ndarray:
        """(n_modes, n, 2) tilts θ_x, θ_y [rad/m]."""
        return self.motion[:, :, 3:5]

    @property
    def spin(self) -> np.ndarray:
        """(n_modes, n) spin (torsion angle) θ_z [rad/m]."""
        return self.motion[:, :, 5]

    def surface(self, motion: np.ndarray | None = None) -> np.ndarray:
        """``motion`` (default :attr:`motion`; any (..., 6) array) as surface
        displacements: translations as they are, rotations times :attr:`radius`."""
        out = np.array(self.motion if motion is None else motion, dtype=float)
        out[..., 3:] *= self.radius
        return out

    def along(self, k: int, z: np.ndarray) -> np.ndarray:
        """(len(z), 6) mode k's motion at axial positions ``z`` [m]: the rigid
        motion u(z) = u_c + θ × (z − z_c) e_z of the one station of a rigid
        shaft, else interpolated linearly between stations (and constant past
        the outer ones)."""
        z = np.atleast_1d(np.asarray(z, dtype=float))
        m = self.motion[k]
        if self.z.size == 1:
            dz = z - self.z[0]
            out = np.tile(m[0], (z.size, 1))
            out[:, 0] += m[0, 4] * dz
            out[:, 1] -= m[0, 3] * dz
            return out
        return np.column_stack([np.interp(z, self.z, m[:, c]) for c in range(6)])

    def reference_motion(self) -> np.ndarray:
        """(n_modes, p, 6) the motion at the points that set the scale: the
        stations, and for a shaft of one station also its two ends."""
        if self.z.size != 1:
            return self.motion
        z = np.array([self.span[0], self.z[0], self.span[1]])
        out = np.zeros((self.motion.shape[0], z.size, 6))
        for k in range(out.shape[0]):
            out[k] = self.along(k, z)
        return out


@dataclass(frozen=True, eq=False)
class ModeShapes:
    """Mode shapes of a case's shafts (:func:`mode_shapes`).

    Attributes
    ----------
    model : the model the modes come from
    case : the case name
    modes : the system modes, lowest first (frequency, kind, energy shares)
    shafts : shaft name -> :class:`ShaftShapes`
    scale : (n_modes,) motion = scale · mass-normalised eigenvector

    ``shapes[k]`` is mode k's ``{shaft: (n_stations, 6) motion}``; ``len(shapes)``
    the number of modes.
    """

    model: str
    case: str
    modes: tuple[Mode, ...]
    shafts: dict[str, ShaftShapes]
    scale: np.ndarray
    _case: Case | None = field(default=None, repr=False)
    _builder: object = field(default=None, repr=False)
    _fe: dict = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return len(self.modes)

    def __getitem__(self, k: int) -> dict[str, np.ndarray]:
        return {name: s.motion[k] for name, s in self.shafts.items()}

    def labels(self) -> list[str]:
        """``"<k>: <hz> Hz <kind>"`` of every mode (k from 1)."""
        return [f"{k}: {m.hz:.1f} Hz {m.kind}" for k, m in enumerate(self.modes, 1)]

    def array_names(self) -> list[str]:
        """The VTU point-data name of every mode, ``mode_<k>_<hz>Hz``."""
        width = len(str(len(self.modes)))
        return [f"mode_{k:0{width}d}_{m.hz:.1f}Hz" for k, m in enumerate(self.modes, 1)]

    # -- along the shaft --------------------------------------------------- #
    def line_source(self, shaft: str) -> str:
        """What :meth:`along_shaft` draws for ``shaft``: ``"sections"`` (the
        modal model, uncondensed), ``"rigid"`` (a shaft of one station) or
        ``"stations"``."""
        if self.model == "modal" and self._builder is not None and _uncondensed(self._builder):
            return "sections"
        return "rigid" if self.shafts[shaft].z.size == 1 else "stations"

    def along_shaft(self, shaft: str) -> tuple[np.ndarray, np.ndarray]:
        """Every mode's motion along a shaft, densely where the model allows.

        Returns
        -------
        (z, motion)
            z (m,) [m]; motion (n_modes, m, 6) [u_x, u_y, u_z, θ_x, θ_y, θ_z]
            on the scale of :attr:`ShaftShapes.motion`. By :meth:`line_source`:
            the modal model's mesh cut in slices about half an element thick,
            each slice's least-squares rigid motion (:func:`section_motion`;
            the mesh is expanded with :func:`fe_shapes`, whose cost is in the
            module docstring); a rigid shaft's motion u_c + θ × (z − z_c) e_z
            at its two ends and its station; else the stations.
        """
        s = self.shafts[shaft]
        source = self.line_source(shaft)
        if source == "stations":
            return s.z, s.motion
        if source == "rigid":
            z = np.array(sorted({s.span[0], float(s.z[0]), s.span[1]}))
            motion = np.zeros((len(self), z.size, 6))
            for k in range(len(self)):
                motion[k] = s.along(k, z)
            return z, motion
        fe = self.fe(shaft)
        u = np.zeros((len(self), fe.mesh.n_nodes, 3))
        for k in range(len(self)):
            u[k] = self.displacement(shaft, k)
        axis = np.asarray(next(iter(fe.centres.values())), dtype=float)[:2]
        return section_motion(fe.mesh, u, axis)

    # -- files ------------------------------------------------------------- #
    def write_png(self, folder: str | Path) -> list[Path]:
        """One PNG per shaft, ``modes_<model>_<shaft>.png`` (:func:`plot_shaft_shapes`),
        written atomically into the existing ``folder``; returns the paths."""
        folder = Path(folder)
        paths = []
        for name in self.shafts:
            fig = plot_shaft_shapes(self, name)
            path = folder / f"modes_{self.model}_{_safe(name)}.png"
            with staged(path) as (tmp,):
                fig.savefig(tmp, format="png", dpi=DPI)
            paths.append(path)
        return paths

    def write_vtu(self, folder: str | Path) -> list[Path]:
        """One VTU per shaft of the modal model, ``modes_modal_<shaft>.vtu``
        (:func:`vtu_mesh`), written atomically into the existing ``folder``;
        returns the paths. Recomputes each shaft's Craig-Bampton shapes
        (:func:`fe_shapes`; the cost is in the module docstring).

        Raises
        ------
        ValueError
            the model is not the modal one, or its stations were condensed
            (a fixed-interface cutoff: use :func:`shape_builder`)
        """
        import meshio

        if self.model != "modal":
            raise ValueError(f"VTU mode shapes need the modal model's Tet10 meshes; these are {self.model!r}")
        folder = Path(folder)
        paths = []
        for name in self.shafts:
            mesh = vtu_mesh(self, name)
            path = folder / f"modes_modal_{_safe(name)}.vtu"
            with staged(path) as (tmp,):
                meshio.write(tmp, mesh, file_format="vtu")
            paths.append(path)
        return paths

    def write(self, folder: str | Path) -> list[Path]:
        """:meth:`write_png`, and for the modal model :meth:`write_vtu`; ``folder``
        is created if needed. Returns every path written."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        paths = self.write_png(folder)
        if self.model == "modal":
            paths += self.write_vtu(folder)
        return paths

    # -- the modal model's meshes ------------------------------------------ #
    def fe(self, shaft: str) -> FeShapes:
        """The shaft's :class:`FeShapes` (computed once, then kept)."""
        if self._case is None or self._builder is None:
            raise ValueError("these mode shapes keep no case and builder to expand them with")
        if shaft not in self._fe:
            self._fe[shaft] = fe_shapes(self._case, self._builder, self._case.gearbox.shaft(shaft))
        return self._fe[shaft]

    def displacement(self, shaft: str, k: int) -> np.ndarray:
        """(n_nodes, 3) displacement of every node of the shaft's Tet10 mesh in
        mode k (modal model), on the scale of :attr:`ShaftShapes.motion`:
        u = Φ [x_stations; q]."""
        s, fe = self.shafts[shaft], self.fe(shaft)
        x = np.concatenate([s.motion[k].ravel(), s.modal[k] if s.modal is not None else []])
        if x.size != fe.shapes.shape[1]:
            raise ValueError(f"shaft {shaft!r}: {x.size} superelement coordinates, but its Craig-Bampton "
                             f"basis has {fe.shapes.shape[1]}")
        return (fe.shapes @ x).reshape(-1, 3)


def _safe(name: str) -> str:
    """A shaft name as part of a file name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _largest_radius(shaft: Shaft) -> float:
    """The shaft's largest outer radius [m]."""
    return 0.5 * max(sec.outer_diameter for sec in shaft.sections)


def shape_builder(model: str):
    """The builder mode shapes are computed with: ``get_builder(model)``; for
    the modal model its superelement formulation without condensation,
    ``ModalBuilder(cutoff_hz=None)`` (module docstring, "Condensed stations")."""
    if model != "modal":
        from flexgear.builders.registry import get_builder
        return get_builder(model)
    from flexgear.builders.modal import ModalBuilder
    builder = ModalBuilder(cutoff_hz=None)
    if hasattr(builder, "formulation"):
        builder.formulation = "superelement"  # the basis is the same; its linear matrices are its own
    return builder


def _uncondensed(builder) -> bool:
    d = getattr(builder, "discretization", None)
    return d is not None and getattr(d, "cutoff_hz", None) is None


def mode_shapes(case: Case, builder, n: int = 20) -> ModeShapes:
    """The lowest ``n`` system modes of ``case`` with every shaft's station motion.

    Parameters
    ----------
    case : the case
    builder : a builder of any model (rigid, equivalent, modal); for a modal
        builder with a fixed-interface cutoff the stations it condensed have no
        motion and no VTU can be written: use :func:`shape_builder`
    n : number of modes

    Returns
    -------
    ModeShapes
        the modes (the numbers of :func:`~flexgear.analysis.modes.system_modes`
        with this builder), per shaft the station positions and motions
        [u_x, u_y, u_z, θ_x, θ_y, θ_z] and, for a modal shaft, its modal
        amplitudes; each mode scaled as in the module docstring
    """
    sv = system_mode_vectors(case, builder, n)
    V = sv.vectors
    raw = {}
    for name, sn in sv.built.handles.shafts.items():
        shaft = case.gearbox.shaft(name)
        rows = np.array([[sv.index[node] + c for c in range(6)] for node in sn.nodes], dtype=int).reshape(-1, 6)
        motion = np.transpose(V[rows], (2, 0, 1))  # (n_modes, n_stations, 6)
        modal = None
        if sn.modal_node is not None:
            n_modal = sn.K.shape[0] - 6 * (len(sn.all_nodes) - 1)  # as system_matrices sizes it
            start = sv.index[sn.modal_node]
            modal = V[start:start + n_modal].T
        raw[name] = ShaftShapes(shaft=name, z=np.array(sn.stations, float), radius=_largest_radius(shaft),
                                span=(shaft.start, shaft.end), motion=motion, modal=modal)
    # one scale per mode over all shafts: largest reference surface displacement = +1
    peak, signed = np.zeros(V.shape[1]), np.ones(V.shape[1])
    for s in raw.values():
        flat = s.surface(s.reference_motion()).reshape(V.shape[1], -1)
        if flat.shape[1] == 0:
            continue
        value = flat[np.arange(flat.shape[0]), np.argmax(np.abs(flat), axis=1)]
        larger = np.abs(value) > peak
        peak[larger], signed[larger] = np.abs(value[larger]), np.sign(value[larger])
    scale = np.where(peak > 0, signed / np.where(peak > 0, peak, 1.0), 1.0)
    shafts = {name: ShaftShapes(shaft=name, z=s.z, radius=s.radius, span=s.span,
                                motion=s.motion * scale[:, None, None],
                                modal=None if s.modal is None else s.modal * scale[:, None])
              for name, s in raw.items()}
    return ModeShapes(model=getattr(builder, "name", type(builder).__name__), case=case.name,
                      modes=tuple(sv.modes), shafts=shafts, scale=scale, _case=case, _builder=builder)


# --------------------------------------------------------------------------- #
# plots
# --------------------------------------------------------------------------- #
def plot_shaft_shapes(shapes: ModeShapes, shaft: str, modes=None):
    """One figure of a shaft's mode shapes along z: lateral, torsion r·θ_z
    (the surface displacement of the spin), axial u_z.

    The lateral motion is drawn in the mode's plane on this shaft (the
    principal direction e of its (u_x, u_y) over z, angle from x in
    (−90°, 90°], in the legend): u_∥ = (u_x, u_y)·e solid, the component
    across it dashed (zero for a planar mode); an x/y pair of an axisymmetric
    shaft is so two equal curves in two planes.

    Parameters
    ----------
    shapes : the mode shapes
    shaft : the shaft's name
    modes : indices of the modes to draw (default: all)

    Returns
    -------
    matplotlib.figure.Figure
        three Axes (lateral, torsion, axial) on an Agg canvas (no pyplot); the
        values are on the scale of the module docstring (each mode's largest
        station surface displacement over *all* shafts is 1), so a mode of
        another shaft shows small here. The curves are
        :meth:`ModeShapes.along_shaft`: the modal model's mesh sections when it
        can be expanded, the rigid motion of a rigid shaft, else the stations;
        the markers are the stations.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    s = shapes.shafts[shaft]
    ks = list(range(len(shapes))) if modes is None else list(modes)
    z_line, line = shapes.along_shaft(shaft)
    fig = Figure(figsize=(9, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax_lat, ax_tor, ax_ax = fig.subplots(3, 1, sharex=True)
    labels = shapes.labels()
    mark = dict(ls="none", marker="o", ms=3.5)
    for c, k in zip(_colours(len(ks)), ks):
        e, angle = lateral_plane(line[k])
        across = np.array([-e[1], e[0]])
        label = labels[k] + ("" if angle is None else f", plane {round(angle)}°")
        ax_lat.plot(z_line * 1e3, line[k][:, :2] @ e, color=c, label=label)
        ax_lat.plot(z_line * 1e3, line[k][:, :2] @ across, color=c, ls="--", lw=0.8)
        ax_lat.plot(s.z * 1e3, s.motion[k][:, :2] @ e, color=c, **mark)
        ax_tor.plot(z_line * 1e3, s.radius * line[k][:, 5], color=c)
        ax_tor.plot(s.z * 1e3, s.radius * s.motion[k][:, 5], color=c, **mark)
        ax_ax.plot(z_line * 1e3, line[k][:, 2], color=c)
        ax_ax.plot(s.z * 1e3, s.motion[k][:, 2], color=c, **mark)
    ax_lat.set_ylabel("lateral u_∥ (—), u_⊥ (- -) [-]")
    ax_tor.set_ylabel(f"torsion r·θ_z [-]\n(r = {s.radius * 1e3:.4g} mm, largest outer radius)")
    ax_ax.set_ylabel("axial u_z [-]")
    ax_ax.set_xlabel("z [mm]")
    for ax in (ax_lat, ax_tor, ax_ax):
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.grid(True, lw=0.3)
        ax.set_xlim(s.span[0] * 1e3, s.span[1] * 1e3)
    if ks:
        ax_lat.legend(fontsize=7, ncol=2 if len(ks) > 12 else 1, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    source = {"sections": "mesh cross-sections (lines), stations (dots)",
              "rigid": "rigid motion of the shaft (lines), its station (dot)",
              "stations": "stations"}[shapes.line_source(shaft)]
    fig.suptitle(f"{shapes.case}, {shapes.model} model: mode shapes of shaft {shaft!r} — {source}\n"
                 "each mode scaled to a largest station surface displacement (all shafts) of 1", fontsize=10)
    return fig


def lateral_plane(motion: np.ndarray, tol: float = 1e-2) -> tuple[np.ndarray, float | None]:
    """The plane of a mode's lateral motion on a shaft.

    Parameters
    ----------
    motion : (n, 6) the motion at n points along the shaft, on the scale of
        :attr:`ShaftShapes.motion`
    tol : lateral motion up to this (absolute, on that scale) has no plane

    Returns
    -------
    (e, angle)
        e: (2,) unit principal direction of (u_x, u_y) over the points (the
        first right singular vector), turned to an angle from x in
        (−90°, 90°]; angle in degrees, or ``None`` (and e = x) when every
        |u_x|, |u_y| is at most ``tol``
    """
    lat = np.asarray(motion, dtype=float)[:, :2]
    if lat.size == 0 or not np.max(np.abs(lat)) > tol:
        return np.array([1.0, 0.0]), None
    e = np.linalg.svd(lat, full_matrices=False)[2][0]
    angle = float(np.degrees(np.arctan2(e[1], e[0])))
    if not -90.0 + 1e-9 < angle <= 90.0 + 1e-9:  # the same line, the other way round
        e, angle = -e, angle + (180.0 if angle <= -90.0 + 1e-9 else -180.0)
    return e, min(angle, 90.0)


def _colours(n: int):
    from matplotlib import colormaps
    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]


# --------------------------------------------------------------------------- #
# the modal model: Craig-Bampton shapes on the Tet10 mesh
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class FeShapes:
    """One modal shaft's Tet10 mesh with its Craig-Bampton shape matrix.

    Attributes
    ----------
    mesh : the :class:`~flexgear.fe.shaft_mesh.FeMesh` the basis was built on
    shapes : (3 n_nodes, 6 n_stations + n_modes) Φ: column j is the nodal
        displacement field (node-interleaved x, y, z) of the superelement's
        coordinate j, in the built model's order [station 0 (6), …, q_1 … q_m]
    interfaces : station name (``s0``, ``s1``, …) -> its
        :class:`~flexgear.fe.craig_bampton.Interface` (nodes, RBE2 / RBE3, weights)
    centres : station name -> (3,) master point on the axis [m]
    basis : the recomputed :class:`~flexgear.fe.craig_bampton.ModalBasis`
    """

    mesh: object
    shapes: np.ndarray
    interfaces: dict
    centres: dict
    basis: object


def fe_shapes(case: Case, builder, shaft: Shaft) -> FeShapes:
    """Recompute a modal shaft's Craig-Bampton basis with its nodal shapes.

    Reproduces :meth:`ModalShafts.basis <flexgear.builders.shafts.modal.ModalShafts.basis>`
    — the same mesh (from its cache), ties, element matrices
    (:func:`~flexgear.fe.assembly.tet10_matrices`) and reduction
    (:func:`~flexgear.fe.craig_bampton.reduce_with_interfaces`, now with
    ``return_shapes=True``) — and checks the result against the basis the
    built model holds: the fixed-interface modes' signs are aligned by their
    mass coupling to the masters, then the reduced M and K must agree to
    :data:`BASIS_RTOL`. Costs one reduction (module docstring, "Cost").

    Parameters
    ----------
    case : the case
    builder : the modal builder, built without a fixed-interface cutoff
    shaft : the shaft

    Raises
    ------
    ValueError
        the builder has no uncondensed modal discretization, or the
        recomputed basis differs from the built one (a basis cache from
        another mesh or solver: delete the cache folder)
    """
    from flexgear.fe.assembly import tet10_matrices
    from flexgear.fe.craig_bampton import reduce_with_interfaces
    from flexgear.fe.shaft_mesh import mesh_shaft

    d = getattr(builder, "discretization", None)
    if d is None or not hasattr(d, "basis") or not hasattr(d, "ties"):
        raise ValueError("fe_shapes needs a built modal builder (its discretization has the Craig-Bampton bases)")
    if not _uncondensed(builder):
        raise ValueError(f"the modal builder condensed stations (fixed-interface cutoff {d.cutoff_hz} Hz): the "
                         "eigenvectors cannot be expanded to the mesh; use shape_builder('modal') "
                         "(ModalBuilder(cutoff_hz=None))")
    # the helpers of the very module whose ModalShafts built the basis (ties -> interfaces, station
    # planes, seat planes, GROUP_RTOL): the expansion stays consistent if that module moves
    helpers = importlib.import_module(type(d).__module__)
    ties = d.ties(case, shaft)
    cached = d.basis(shaft, ties)
    names = {f"s{i}": t.z for i, t in enumerate(ties)}  # as ModalShafts.basis names them
    mesh = mesh_shaft(shaft, helpers.mesh_stations(names, ties), d.mesh_size,
                      cache_dir=d.cache_dir / "meshes" if d.cache_dir else None, planes=helpers.seat_planes(ties))
    mat = shaft.material
    K, M = tet10_matrices(mesh, mat.youngs_modulus, mat.poisson_ratio, mat.density)
    interfaces = helpers.tie_interfaces(mesh, shaft, list(names), ties)
    centres = helpers.station_centres(shaft, names)
    basis, shapes = reduce_with_interfaces(K, M, mesh.nodes, interfaces, centres, d.n_modes,
                                           group_rtol=getattr(helpers, "GROUP_RTOL", None), return_shapes=True)
    if basis.n_modes != cached.n_modes or basis.n_rings != cached.n_rings:
        raise ValueError(f"shaft {shaft.name!r}: the recomputed basis has {basis.n_rings} stations and "
                         f"{basis.n_modes} modes, the built one {cached.n_rings} and {cached.n_modes}")
    shapes, Mr, Kr = _align_modes(shapes, np.array(basis.M), np.array(basis.K), np.array(cached.M),
                                  6 * basis.n_rings)
    for what, new, old in (("mass", Mr, cached.M), ("stiffness", Kr, cached.K)):
        err = float(np.max(np.abs(new - old)) / max(np.max(np.abs(old)), 1e-300))
        if not err <= BASIS_RTOL:
            raise ValueError(f"shaft {shaft.name!r}: the recomputed Craig-Bampton {what} matrix differs from the "
                             f"built one by {err:.2e} (relative): a basis cache of another mesh or solver? Delete "
                             f"the cache folder ({d.cache_dir}) and run again")
    return FeShapes(mesh=mesh, shapes=shapes, interfaces=interfaces, centres=centres, basis=basis)


def _align_modes(shapes, M, K, M_ref, n_masters):
    """Flip the sign of every fixed-interface mode whose mass coupling to the
    masters opposes the reference's (eigenvectors are defined up to sign)."""
    dots = np.einsum("ij,ij->j", M[:n_masters, n_masters:], M_ref[:n_masters, n_masters:])
    flip = np.ones(M.shape[0])
    flip[n_masters:] = np.where(dots < 0.0, -1.0, 1.0)
    return shapes * flip[None, :], M * np.outer(flip, flip), K * np.outer(flip, flip)


def section_motion(mesh, u: np.ndarray, axis_xy, thickness: float | None = None):
    """Least-squares rigid motion of slices of a mesh: the mode along the shaft.

    The nodes are binned in slices of ``thickness`` (default half the mesh's
    element size) along z; each slice's motion [u_c, θ] about its point on the
    axis c = (x0, y0, z̄) (z̄: the slice's mean node z) minimises
    Σ |u_j − (u_c + θ × (x_j − c))|² over its nodes — the RBE3 average with
    equal weights (:func:`~flexgear.fe.craig_bampton.rbe3_average`).

    Parameters
    ----------
    mesh : an object with ``nodes`` (n, 3) [m] and ``mesh_size`` [m]
    u : (n_modes, n, 3) nodal displacements
    axis_xy : (2,) the axis position (x0, y0) [m]
    thickness : slice thickness [m]

    Returns
    -------
    (z, motion)
        z (m,) slice positions [m]; motion (n_modes, m, 6). Slices whose
        nodes do not fix a rigid motion are left out.
    """
    from flexgear.fe.craig_bampton import rbe3_average

    x = np.asarray(mesh.nodes, dtype=float)
    u = np.asarray(u, dtype=float)
    z0, z1 = float(x[:, 2].min()), float(x[:, 2].max())
    h = thickness if thickness is not None else 0.5 * float(getattr(mesh, "mesh_size", (z1 - z0) / 40))
    if not (math.isfinite(h) and h > 0):
        h = (z1 - z0) / 40
    n_bins = max(int(math.ceil((z1 - z0) / h)), 1)
    which = np.minimum(((x[:, 2] - z0) / (z1 - z0) * n_bins).astype(int), n_bins - 1)
    zs, rows = [], []
    for b in range(n_bins):
        nodes = np.flatnonzero(which == b)
        if nodes.size < 3:
            continue
        c = np.array([axis_xy[0], axis_xy[1], x[nodes, 2].mean()])
        try:
            A = rbe3_average(x[nodes] - c, np.ones(nodes.size))
        except np.linalg.LinAlgError:
            continue
        if not np.all(np.isfinite(A)):
            continue
        zs.append(c[2])
        rows.append(np.einsum("ij,kj->ki", A, u[:, nodes, :].reshape(u.shape[0], -1)))
    motion = np.stack(rows, axis=1) if rows else np.zeros((u.shape[0], 0, 6))
    return np.array(zs), motion


def vtu_mesh(shapes: ModeShapes, shaft: str):
    """The meshio.Mesh of a modal shaft with its mode shapes.

    Returns
    -------
    meshio.Mesh
        points: the Tet10 nodes [m] (global frame); cells: one
        ``("tetra10", (n_elements, 10))`` block in VTK order
        (:data:`TET10_TO_VTK`); point data: ``mode_<k>_<hz>Hz`` (n_nodes, 3)
        displacement of mode k (:meth:`ModeShapes.displacement`) for every mode
    """
    import meshio

    fe = shapes.fe(shaft)
    point_data = {name: shapes.displacement(shaft, k) for k, name in enumerate(shapes.array_names())}
    cells = [("tetra10", np.asarray(fe.mesh.elements)[:, list(TET10_TO_VTK)])]
    return meshio.Mesh(np.asarray(fe.mesh.nodes, dtype=float), cells, point_data=point_data)

