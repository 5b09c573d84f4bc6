"""The Craig-Bampton housing as the bearings' support: a
:class:`~flexgear.builders.parts.housing_support.ReducedHousing` from a reduced
housing (:func:`~flexgear.housing.reduction.reduce_housing`).

    basis, shapes = reduce_housing(mesh, material, cutoff_hz=..., return_shapes=True)
    reduced = fe_housing(mesh, basis, shapes, mounts={"f1": (k6, c6)})
    support = HousingSupport(reduced)       # builders/parts/housing_support.py

The reduced coordinates are the basis's: the 6-DOF masters of the seats and mounts
(their [u; θ] at the master points, global axes), then the fixed-interface modal
coordinates; so an interface's map S is the identity on its own six coordinates.
The radiating surface is the mesh's outer surface node set (``surface:outer``: the
outside of the walls, bosses and feet, not the cavity); its outward normal
velocities are v_n = P Φ q̇ with Φ the nodal shapes and P the normal operator of
:func:`~flexgear.fe.surface.outer_surface` (lumped nodal areas), so B = P Φ.
"""
from __future__ import annotations

import numpy as np

from flexgear.builders.parts.housing_support import ReducedHousing
from flexgear.fe.surface import outer_surface
from flexgear.housing.housing_mesh import SURFACE

__all__ = ["fe_housing", "radiating_surface"]


def radiating_surface(mesh, name: str = "outer"):
    """The :class:`~flexgear.fe.surface.Surface` of the mesh's surface node set
    ``name``: the boundary faces whose six nodes all lie in it."""
    from scipy.spatial import cKDTree
    member = mesh.nodes[mesh.node_set(name, SURFACE)]
    tree = cKDTree(member)
    tol = 1e-9 * float(np.ptp(mesh.nodes, axis=0).max())
    return outer_surface(mesh.nodes, mesh.elements, select=lambda X: tree.query(X)[0] <= tol)


def fe_housing(mesh, basis, shapes: np.ndarray | None = None, mounts: dict | None = None,
               damping_beta: float | None = None, surface: str | None = "outer") -> ReducedHousing:
    """The :class:`ReducedHousing` of a Craig-Bampton housing (module docstring).

    Parameters
    ----------
    mesh : the :class:`~flexgear.housing.housing_mesh.HousingMesh` the basis was reduced from
    basis : its :class:`~flexgear.fe.craig_bampton.ModalBasis` (masters, then modes)
    shapes : (3 n_nodes, n) nodal shapes (``reduce_housing(..., return_shapes=True)``);
        needed for the surface outputs, else None
    mounts : mount name -> (6 × 6 stiffness, 6 × 6 damping) to ground [SI]
    damping_beta : stiffness-proportional damping β [s] (None: the support's default)
    surface : the surface node set that radiates, or None for no surface outputs
    """
    n = basis.K.shape[0]
    interfaces, points = {}, {}
    for k, name in enumerate(basis.ring_names):
        S = np.zeros((6, n))
        S[:, 6 * k:6 * k + 6] = np.eye(6)
        interfaces[name] = S
        points[name] = np.asarray(basis.ring_centres[k], float)
    B = areas = None
    if surface is not None and shapes is not None:
        surf = radiating_surface(mesh, surface)
        B = np.asarray(surf.normal_operator() @ shapes)
        areas = np.asarray(surf.areas, float)
    kw = {} if damping_beta is None else {"damping_beta": float(damping_beta)}
    return ReducedHousing(mass=np.asarray(basis.M, float), stiffness=np.asarray(basis.K, float),
                          interfaces=interfaces, points=points, mounts=dict(mounts or {}),
                          surface=B, areas=areas, **kw)
