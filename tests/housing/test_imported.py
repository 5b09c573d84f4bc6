"""Tests of flexgear.housing.imported: a housing mesh read from Gmsh, Abaqus, Nastran
and VTU files, with interfaces by name or by location, against the parametric
mesh the files were written from (flexgear.housing.mesh.write_housing_msh and
meshio's writers, into a temporary folder)."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gmsh")
meshio = pytest.importorskip("meshio")

from flexgear.analysis.shape_export import TET10_TO_VTK
from flexgear.housing.geometry import AXIS_OF_WALL
from flexgear.housing.imported import Ball, Box, Cylinder, read_housing
from flexgear.housing.mesh import mesh_housing, write_housing_msh
from flexgear.housing.reduction import housing_matrices

from housing_fixtures import STEEL, small_housing  # noqa: E402

H = 0.02
SEATS = ("a", "b", "c")
MOUNTS = ("f1", "f2")


@pytest.fixture(scope="module")
def housing():
    return small_housing()


@pytest.fixture(scope="module")
def reference(housing):
    mesh = mesh_housing(housing, H)
    return mesh, housing_matrices(mesh, STEEL)


def _order_by_coordinates(nodes: np.ndarray) -> np.ndarray:
    return np.lexsort(np.round(nodes, 12).T[::-1])


def _same_matrices(mesh, reference, rtol=1e-12):
    """The read mesh is the reference up to node numbering: same K and M."""
    ref_mesh, (K0, M0) = reference
    K, M = housing_matrices(mesh, STEEL)
    assert mesh.n_nodes == ref_mesh.n_nodes and mesh.elements.shape == ref_mesh.elements.shape
    p, q = _order_by_coordinates(mesh.nodes), _order_by_coordinates(ref_mesh.nodes)
    np.testing.assert_allclose(mesh.nodes[p], ref_mesh.nodes[q], rtol=0, atol=1e-12)
    dofs = lambda order: (3 * order[:, None] + np.arange(3)).ravel()  # noqa: E731
    for A, A0 in ((K, K0), (M, M0)):
        diff = A[dofs(p)][:, dofs(p)] - A0[dofs(q)][:, dofs(q)]
        assert abs(diff).max() <= rtol * abs(A0).max()


def _same_sets(mesh, ref_mesh, names, kind):
    for name in names:
        a = mesh.nodes[mesh.node_set(name, kind)]
        b = ref_mesh.nodes[ref_mesh.node_set(name, kind)]
        np.testing.assert_allclose(a[_order_by_coordinates(a)], b[_order_by_coordinates(b)], rtol=0, atol=1e-9)


def test_gmsh_file_with_physical_groups(housing, reference, tmp_path):
    path = write_housing_msh(housing, tmp_path / "housing.msh", H)
    centres = {b.name: housing.seat_centre(b) for b in housing.bosses}
    mesh = read_housing(path, {n: n for n in SEATS}, {n: n for n in MOUNTS}, centres=centres)
    _same_matrices(mesh, reference)  # gmsh's Tet10 order read through meshio's (VTK's) and back
    _same_sets(mesh, reference[0], SEATS, "seat")
    _same_sets(mesh, reference[0], MOUNTS, "mount")
    assert mesh.seats == SEATS and mesh.mounts == MOUNTS
    for b in housing.bosses:
        np.testing.assert_array_equal(mesh.centre(b.name), housing.seat_centre(b))
    for f in housing.feet:  # default master: the pad's area centroid, exact for a rectangle
        np.testing.assert_allclose(mesh.centre(f.name), housing.pad_centre(f), rtol=0, atol=1e-12)
    again = read_housing(path, {n: n for n in SEATS}, {n: n for n in MOUNTS}, centres=centres)
    assert again.content_hash == mesh.content_hash and again.fe.key == mesh.fe.key
    old_format = _as_msh22(path, tmp_path / "housing22.msh")  # physical names, no cell sets in meshio
    legacy = read_housing(old_format, {n: n for n in SEATS}, {n: n for n in MOUNTS}, centres=centres)
    _same_sets(legacy, reference[0], SEATS + MOUNTS, None)
    with pytest.raises(ValueError, match="no node set 'nope'"):
        read_housing(path, {"a": "nope"})


def _as_msh22(path, out):
    """The .msh file rewritten by gmsh in the legacy format 2.2."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
        gmsh.write(str(out))
    finally:
        gmsh.finalize()
    return out


def _meshio_copy(reference, **sets):
    """The reference mesh in mm, VTK node order; coordinates rounded to 1e-9 mm (meshio's
    Nastran writer cannot write 16-character fields such as -1.2e-17)."""
    mesh = reference[0]
    return meshio.Mesh(np.round(np.asarray(mesh.nodes) * 1e3, 9),
                       [("tetra10", np.asarray(mesh.elements)[:, list(TET10_TO_VTK)])], **sets)


def test_abaqus_file_with_node_sets_in_mm(reference, tmp_path):
    ref_mesh = reference[0]
    sets = {n: ref_mesh.node_set(n) for n in SEATS + MOUNTS}
    path = tmp_path / "housing.inp"
    meshio.write(path, _meshio_copy(reference, point_sets=sets))
    mesh = read_housing(path, {n: n for n in SEATS}, {n: n for n in MOUNTS}, scale=1e-3)
    _same_matrices(mesh, reference, rtol=1e-9)
    _same_sets(mesh, ref_mesh, SEATS, "seat")
    _same_sets(mesh, ref_mesh, MOUNTS, "mount")


def test_nastran_file_with_interfaces_by_location(housing, reference, tmp_path):
    ref_mesh = reference[0]
    path = tmp_path / "housing.bdf"
    meshio.write(path, _meshio_copy(reference))
    seats = {}
    for b in housing.bosses:
        axis = np.zeros(3)
        axis[AXIS_OF_WALL[b.wall]] = 1.0
        seats[b.name] = Cylinder(tuple(housing.seat_centre(b)), tuple(axis), 0.5 * b.bore_diameter, b.length)
    f1, f2 = housing.feet
    pad1, pad2 = housing.pad_centre(f1), housing.pad_centre(f2)
    half = np.array([0.5 * f1.size[0], 1e-4, 0.5 * f1.size[1]])
    footprint = Box(tuple(pad1 - half - 1e-9), tuple(pad1 + half + 1e-9))
    disc = Ball(tuple(pad2), 0.02)
    mesh = read_housing(path, seats, {"f1": footprint, "f2": disc}, scale=1e-3)
    _same_matrices(mesh, reference, rtol=1e-9)  # CTETRA order through meshio's and back
    _same_sets(mesh, ref_mesh, SEATS, "seat")  # the bore's faces, rims included, nothing else
    _same_sets(mesh, ref_mesh, ("f1",), "mount")  # the whole pad
    np.testing.assert_allclose(mesh.centre("f1"), pad1, rtol=0, atol=1e-12)
    # the ball: every boundary face with its three corners in it and their nodes (a ball takes
    # any surface: the wall's inside is 16 mm above the pad, but no face of it fits in here)
    faces, boundary = ref_mesh.fe.faces
    faces = faces[boundary]
    inside = faces[np.all(np.linalg.norm(ref_mesh.nodes[faces[:, :3]] - pad2, axis=2) <= 0.02, axis=1)]
    expected = ref_mesh.nodes[np.unique(inside)]
    assert expected.shape[0] >= 6 and np.all(np.abs(expected[:, 1] - pad2[1]) < 1e-12)
    patch = mesh.nodes[mesh.node_set("f2", "mount")]
    np.testing.assert_allclose(patch[_order_by_coordinates(patch)], expected[_order_by_coordinates(expected)],
                               rtol=0, atol=1e-9)
    np.testing.assert_array_equal(mesh.centre("f2"), pad2)


def test_vtu_file_with_point_data_masks(reference, tmp_path):
    ref_mesh = reference[0]
    masks = {}
    for n in SEATS:
        m = np.zeros(ref_mesh.n_nodes, dtype=np.uint8)
        m[ref_mesh.node_set(n)] = 1
        masks[n] = m
    path = tmp_path / "housing.vtu"
    meshio.write(path, _meshio_copy(reference, point_data=masks))
    mesh = read_housing(path, {n: n for n in SEATS}, scale=1e-3)
    _same_sets(mesh, ref_mesh, SEATS, "seat")
    assert mesh.mounts == ()
    for n in SEATS:  # default master: the bore faces' area centroid, on the axis to the facets'
        # asymmetry (measured up to 0.17 mm = 0.8 % of the 20 mm radius at 20 mm elements)
        assert np.linalg.norm(mesh.centre(n) - ref_mesh.centre(n)) < 0.02 * 0.015


def _plain_box_msh(path, order: int):
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("box")
        gmsh.model.occ.addBox(0, 0, 0, 0.1, 0.06, 0.04)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.015)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.model.mesh.generate(3)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        bottom = [t for _, t in gmsh.model.getEntities(2) if abs(gmsh.model.getBoundingBox(2, t)[4]) < 1e-6]
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, bottom), "pad")
        gmsh.model.addPhysicalGroup(3, [1])
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


def test_linear_tetrahedra_refused_or_promoted(tmp_path):
    _plain_box_msh(tmp_path / "linear.msh", 1)
    _plain_box_msh(tmp_path / "quadratic.msh", 2)
    with pytest.raises(ValueError, match="linear tetrahedra"):
        read_housing(tmp_path / "linear.msh", {}, {"pad": "pad"})
    promoted = read_housing(tmp_path / "linear.msh", {}, {"pad": "pad"}, promote_linear=True)
    gmsh_own = read_housing(tmp_path / "quadratic.msh", {}, {"pad": "pad"})
    # flat faces only: straight-sided Tet10 from the same corners are gmsh's second-order mesh
    assert promoted.n_nodes == gmsh_own.n_nodes
    K1, M1 = housing_matrices(promoted, STEEL)
    K2, M2 = housing_matrices(gmsh_own, STEEL)
    p, q = _order_by_coordinates(promoted.nodes), _order_by_coordinates(gmsh_own.nodes)
    dofs = lambda order: (3 * order[:, None] + np.arange(3)).ravel()  # noqa: E731
    assert abs(K1[dofs(p)][:, dofs(p)] - K2[dofs(q)][:, dofs(q)]).max() <= 1e-12 * abs(K2).max()
    assert M1.sum() == pytest.approx(3 * STEEL.density * 0.1 * 0.06 * 0.04, rel=1e-12)
    assert promoted.interface_nodes("pad").area == pytest.approx(0.1 * 0.04, rel=1e-12)
