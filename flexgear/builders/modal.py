"""Modal builder, superelement formulation (seed 000's frequency-based model,
seed 002's rigid-flex shaft): each shaft a gmsh Tet10 mesh reduced by Craig-Bampton
to one 6-DOF master per station plus fixed-interface modes, put into Exudyn as a
linear superelement (docs/exudyn-notes.md §4). The shafts: builders/shafts/modal.py.
"""
from __future__ import annotations

from pathlib import Path

import exudyn
from exudyn.itemInterface import SensorNode

from flexgear.builders.assembly import LumpedBuilder
from flexgear.builders.contact import linear_law
from flexgear.builders.sections import section_channels
from flexgear.builders.shafts.modal import (_FROM_CASE, DEFAULT_CACHE, DEFAULT_MAX_MESH_DOF, DEFAULT_MODES,  # noqa: F401
                                            MAX_MESH_DOF_ENV, ModalShafts, _rounded, check_shaft_meshes,
                                            mesh_size_and_origin, resolve_max_mesh_dof)
from flexgear.model.case import Case


class ModalBuilder(LumpedBuilder):
    """The modal model's superelement formulation: Craig-Bampton shafts as linear
    superelements; the equivalent model's tooth contact (Castigliano + Hertz,
    time-varying). ``flexgear.builders.registry.get_builder("modal")`` picks this
    or :class:`~flexgear.builders.ffrf.FfrfBuilder` by the case's
    ``solver.modal_formulation``.

    max_mesh_dof : largest estimated Tet10 mesh per shaft [DOF] that
    :meth:`check` lets through; None: ``$FLEXGEAR_MAX_MESH_DOF``, else
    :data:`DEFAULT_MAX_MESH_DOF`.
    """

    name = "modal"
    contact_law = staticmethod(linear_law)

    def __init__(self, linear_twin: bool = False, exact_bodies: bool = False, n_modes: int | None = None,
                 mesh_size: float | None = None, cache_dir: str | Path | None = DEFAULT_CACHE,
                 cutoff_hz=_FROM_CASE, max_mesh_dof: int | None = None):
        super().__init__(linear_twin=linear_twin, exact_bodies=exact_bodies)
        self.cutoff_hz = cutoff_hz
        if max_mesh_dof is not None:
            resolve_max_mesh_dof(max_mesh_dof)  # validate now
        self.n_modes, self.mesh_size, self.cache_dir = n_modes, mesh_size, cache_dir
        self.max_mesh_dof = max_mesh_dof
        self._discretizations: dict = {}

    def check(self, case: Case) -> None:
        """LumpedBuilder's checks (bearing clearance), then every shaft's mesh:
        a geometry gmsh cannot mesh, or an estimated Tet10 mesh above the DOF
        limit, is a :class:`CaseError` naming the shaft field (or
        ``solver.mesh_size_mm``), the estimate, its memory and how to raise the
        limit (:func:`check_shaft_meshes`). Cheap: no gmsh."""
        super().check(case)
        h, origin = mesh_size_and_origin(self.mesh_size, case)
        check_shaft_meshes(case, h, resolve_max_mesh_dof(self.max_mesh_dof), origin)

    def build(self, case: Case):
        """Mesh size, mode count and cutoff from the arguments, else from the
        case's [solver] (mesh_size_mm, fixed_interface_modes,
        fixed_interface_cutoff_hz). :meth:`check` first, before anything is meshed.
        Adds the channels of the case's ``[[section]]`` cuts (builders/sections.py,
        from the recovered displacements: ModalShafts.section_map) and records the
        modal coordinates they need."""
        self.check(case)
        n = self.n_modes if self.n_modes is not None else case.solver.fixed_interface_modes
        h = self.mesh_size if self.mesh_size is not None else case.solver.mesh_size
        cut = self.cutoff_hz if self.cutoff_hz is not _FROM_CASE else case.solver.fixed_interface_cutoff
        if (n, h, cut) not in self._discretizations:
            self._discretizations[n, h, cut] = ModalShafts(n, h, self.cache_dir, cut)
        self.discretization = d = self._discretizations[n, h, cut]
        built = super().build(case)
        bases = {}
        for shaft in case.gearbox.shafts:
            ties = d.ties(case, shaft)
            b = d.basis(shaft, ties)
            bases[shaft.name] = {"rings_z_m": [float(z) for z in b.ring_z], "modes": b.n_modes,
                                 "ties": [t.as_dict() for t in ties],
                                 "fixed_interface_hz": [round(float(f), 1) for f in b.fixed_interface_hz],
                                 "full_fe_free_free_hz": _rounded(b.full_hz),
                                 "reduced_free_free_hz": _rounded(b.reduced_hz)}
            if cut is not None:
                kept = d.kept_hz[shaft.name]
                bases[shaft.name].update(modes=int(kept.size), kept_hz=[round(float(f), 1) for f in kept],
                                         stations_z_m=[float(z) for z in d.stations(case, shaft)])
        built.info.update(formulation="superelement", fixed_interface_modes=n, fixed_interface_cutoff_hz=cut,
                          mesh_size_m=h, shafts=bases,
                          dof=built.info["dof"] + sum(v["modes"] for v in bases.values()))
        built.channels.update(section_channels(case, built, d))
        _record(built, [built.handles.shafts[s.shaft].modal_node for s in case.gearbox.sections])
        return built


def _record(built, nodes) -> None:
    """Sensors of the coordinates and velocities of ``nodes`` that are not recorded
    yet (a section's map spans its shaft's modal coordinates, which the assembly
    records only for the bearing channels of a cutoff), then assemble again."""
    new = [n for n in dict.fromkeys(nodes) if n is not None and n not in built.sensors]
    mbs = built.system
    for n in new:
        built.sensors[n] = tuple(int(mbs.AddSensor(SensorNode(nodeNumber=n, outputVariableType=v, storeInternal=True,
                                                              writeToFile=False)))
                                 for v in (exudyn.OutputVariableType.Coordinates,
                                           exudyn.OutputVariableType.Coordinates_t))
    if new:
        mbs.Assemble()
