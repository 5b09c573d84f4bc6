"""The Craig-Bampton housing of a case (``[housing] kind = "box"`` or
``"mesh_file"``) as a :class:`~flexgear.builders.parts.housing_support.ReducedHousing`.

    reduced = box_housing_from_case(case)      # via housing_from_case(case)
    mesh, reduced, shapes = box_housing_with_shapes(case)   # + the nodal shapes (reduces again)

The case's :class:`~flexgear.housing.geometry.BoxHousing` (built and checked by the
loader, flexgear/model/housing_box.py) → :func:`~flexgear.housing.mesh.mesh_housing`
(Tet10, cached in ``cache_dir``), or the case's mesh file →
:func:`~flexgear.housing.imported.read_housing` (seats at the bearings' points) → :func:`~flexgear.housing.reduction.reduce_housing`
with the cutoff :func:`~flexgear.housing.reduction.cutoff_for_band` of the case's
band and the nodal shapes → :func:`~flexgear.housing.superelement.fe_housing` with
the mounts' 6 × 6 springs and dampers. ``reduce_housing`` does not cache a basis
with its shapes, so the finished ReducedHousing's arrays (M, K, the interface maps
in their order, the interface points, the surface map B and the areas) are cached
here (:func:`~flexgear.fe.craig_bampton.save_arrays`), keyed by the mesh's content
hash, the material, the cutoff, the mode cap, the mounts and β
(:func:`~flexgear.fe.craig_bampton.make_key`).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flexgear.builders.parts.housing_support import ReducedHousing
from flexgear.fe.craig_bampton import load_arrays, make_key, save_arrays
from flexgear.fe.shaft_mesh import DEFAULT_CACHE_DIR
from flexgear.model.housing import FE_KINDS, mount_matrices
from flexgear.model.housing_box import MAX_DOFS

__all__ = ["box_housing_from_case", "box_housing_with_shapes", "reduced_cache_path"]

_FORMAT = "flexgear-box-housing-reduced-1"


def _key(mesh, housing, cutoff: float, mounts: dict, max_modes: int) -> str:
    m = housing_material(housing)
    return make_key(_FORMAT, mesh.content_hash, m.youngs_modulus, m.poisson_ratio, m.density, cutoff, max_modes,
                    {k: np.stack(v) for k, v in sorted(mounts.items())}, housing.damping_beta, "outer")


def _arrays(r: ReducedHousing) -> dict[str, np.ndarray]:
    names = list(r.interfaces)
    out = {"mass": r.mass, "stiffness": r.stiffness, "names": np.array(names),
           "interfaces": np.stack([r.interfaces[n] for n in names]),
           "points": np.stack([r.points[n] for n in names])}
    if r.surface is not None:
        out.update(surface=r.surface, areas=r.areas)
    return out


def _from_arrays(a: dict, mounts: dict, beta: float | None) -> ReducedHousing:
    names = [str(n) for n in a["names"]]
    kw = {} if beta is None else {"damping_beta": float(beta)}
    return ReducedHousing(mass=a["mass"], stiffness=a["stiffness"],
                          interfaces={n: a["interfaces"][i] for i, n in enumerate(names)},
                          points={n: a["points"][i] for i, n in enumerate(names)}, mounts=mounts,
                          surface=a.get("surface"), areas=a.get("areas"), **kw)


def reduced_cache_path(cache_dir: str | os.PathLike, key: str) -> Path:
    """Where the reduced housing of ``key`` is cached."""
    return Path(cache_dir) / f"housing_reduced_{key[:24]}.npz"


def housing_material(housing):
    """The :class:`~flexgear.model.gearbox.Material` of a finite-element housing."""
    return housing.box.material if housing.kind == "box" else housing.mesh_file.material


def _mesh(case, cache_dir):
    """The case's housing mesh: the box meshed by gmsh (cached), or the mesh file
    read with its seats (at the bearings' points), mounts and radiating surface."""
    from flexgear.housing.imported import WHOLE_BOUNDARY, read_housing
    from flexgear.housing.mesh import mesh_housing
    h = case.housing
    if h.kind == "box":
        return mesh_housing(h.box, h.mesh_size, cache_dir=cache_dir, max_dofs=MAX_DOFS)
    f, gb = h.mesh_file, case.gearbox
    by_name = {b.name: b for b in gb.bearings}
    centres = {b: (*gb.shaft(by_name[b].shaft).position, by_name[b].z_position) for b, _ in f.seats}
    centres.update({m.name: m.position for m in h.mounts})
    return read_housing(f.path, dict(f.seats), dict(f.mounts), scale=f.scale, centres=centres,
                        surface=WHOLE_BOUNDARY if f.surface is None else f.surface)


def _prepared(case, cache_dir):
    """(mesh, cutoff [Hz], mounts, cache key, cache path or None) of the case's
    finite-element housing."""
    from flexgear.housing.reduction import DEFAULT_MAX_MODES, cutoff_for_band
    h = case.housing
    if h is None or h.kind not in FE_KINDS:
        raise ValueError(f"housing.kind {getattr(h, 'kind', None)!r}: not a finite-element housing")
    mesh = _mesh(case, cache_dir)
    cutoff = cutoff_for_band(h.band)
    mounts = {m.name: mount_matrices(m) for m in h.mounts}
    key = _key(mesh, h, cutoff, mounts, h.max_modes or DEFAULT_MAX_MODES)
    path = None if cache_dir is None else reduced_cache_path(cache_dir, key)
    return mesh, cutoff, mounts, key, path


def _reduced(case, mesh, cutoff: float, mounts: dict, key: str, path):
    """(ReducedHousing, nodal shapes): the reduction run, the arrays cached at ``path``."""
    from flexgear.housing.reduction import DEFAULT_MAX_MODES, reduce_housing
    from flexgear.housing.superelement import fe_housing
    h = case.housing
    basis, shapes = reduce_housing(mesh, housing_material(h), cutoff_hz=cutoff,
                                   max_modes=h.max_modes or DEFAULT_MAX_MODES, return_shapes=True)
    reduced = fe_housing(mesh, basis, shapes, mounts=mounts, damping_beta=h.damping_beta)
    if path is not None:
        save_arrays(path, key, _arrays(reduced))
    return reduced, shapes


def box_housing_from_case(case, cache_dir: str | os.PathLike | None = DEFAULT_CACHE_DIR) -> ReducedHousing:
    """The ReducedHousing of the case's box housing (module docstring); ``cache_dir``
    None: no cache (mesh nor reduced housing)."""
    mesh, cutoff, mounts, key, path = _prepared(case, cache_dir)
    cached = None if path is None else load_arrays(path, key)
    if cached is not None:
        return _from_arrays(cached, mounts, case.housing.damping_beta)
    return _reduced(case, mesh, cutoff, mounts, key, path)[0]


def box_housing_with_shapes(case, cache_dir: str | os.PathLike | None = DEFAULT_CACHE_DIR):
    """(mesh, ReducedHousing, nodal shapes (3 n_nodes, n)) of the case's box housing:
    column j of the shapes is the displacement field of reduced coordinate j
    (``u = shapes @ q_h``, DOF ``3 i + c``). The shapes are not cached, so this
    always runs the reduction (the mesh comes from the cache), and refreshes the
    cached reduced housing of :func:`box_housing_from_case`."""
    mesh, cutoff, mounts, key, path = _prepared(case, cache_dir)
    reduced, shapes = _reduced(case, mesh, cutoff, mounts, key, path)
    return mesh, reduced, shapes
