"""The gearbox housing as a flexible body: geometry, Tet10 mesh, Craig-Bampton reduction.

:mod:`~flexgear.housing.geometry` (a parametric box housing), :mod:`~flexgear.housing.mesh`
(its gmsh Tet10 mesh), :mod:`~flexgear.housing.imported` (any meshio mesh with named
node sets), :mod:`~flexgear.housing.housing_mesh` (the mesh type both give) and
:mod:`~flexgear.housing.reduction` (K, M and the reduced model with one 6-DOF master
per bearing seat and per mount). No Exudyn here.
"""
