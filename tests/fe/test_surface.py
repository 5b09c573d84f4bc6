"""Tests of flexgear.fe.surface: boundary faces of a Tet10 mesh, outward normals,
lumped nodal areas.

Exact references: the area 2(ab + bc + ca) of an a × b × c box; the divergence
theorem (∮ n dA = 0, and ∮ v·n dA = ∫ div v dV for a linear field v, integrated
exactly by any face rule exact for linear functions on flat faces); a box
translating along x radiates only from its two x faces, ERP = ρ c (2bc) v²; a flat
Tri6 of area A has consistent nodal areas 0 (corners) and A/3 (mid-sides), and the
sub-triangle split gives A/12 and A/4. Curved faces: a gmsh sphere, against 4πR²
and the radial direction.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

gmsh = pytest.importorskip("gmsh")

from flexgear.analysis.acoustics import RHO_C_AIR, erp, surface_velocity_rms
from flexgear.fe.surface import boundary_faces, face_integrals, outer_surface

A, B, C = 0.10, 0.06, 0.04          # box edges along x, y, z [m]
ORIGIN = np.array([0.3, -0.1, 0.05])  # off the origin, so no coordinate is trivially 0
H = 0.02                              # element size [m] (~1.8k nodes)
R_SPHERE = 0.05


def _gmsh_tet10(add_geometry, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and Tet10 elements (gmsh order) of one OpenCASCADE solid
    (flexgear.housing.mesh.occ_tet10)."""
    from flexgear.housing.mesh import occ_tet10

    def build(g):
        add_geometry(g.model.occ)
        g.model.occ.synchronize()
    nodes, elements, _ = occ_tet10(build, h, "surface-test")
    return nodes, elements


@pytest.fixture(scope="module")
def box():
    return _gmsh_tet10(lambda occ: occ.addBox(*ORIGIN, A, B, C), H)


@pytest.fixture(scope="module")
def box_surface(box):
    return outer_surface(*box)


@pytest.fixture(scope="module")
def sphere():
    return _gmsh_tet10(lambda occ: occ.addSphere(0.0, 0.0, 0.0, R_SPHERE), R_SPHERE / 4)


def _planes(X: np.ndarray) -> np.ndarray:
    """(q, 6) bool: X on the box side -x, +x, -y, +y, -z, +z (to 1e-12 of the size)."""
    lo, hi = ORIGIN, ORIGIN + np.array([A, B, C])
    tol = 1e-12 * A
    out = []
    for k in range(3):
        out += [np.abs(X[:, k] - lo[k]) < tol, np.abs(X[:, k] - hi[k]) < tol]
    return np.column_stack(out)


_OUTWARD = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], dtype=float)


# --------------------------------------------------------------------------- #
# the box: areas, divergence theorem, orientation
# --------------------------------------------------------------------------- #
def test_box_total_area_is_exact(box_surface):
    exact = 2.0 * (A * B + B * C + C * A)
    assert box_surface.total_area == pytest.approx(exact, rel=1e-10)
    assert float(np.sum(box_surface.face_areas)) == pytest.approx(exact, rel=1e-10)


def test_area_vectors_of_the_closed_box_sum_to_zero(box_surface):
    s = box_surface
    scale = s.total_area
    assert np.max(np.abs(s.area_vectors.sum(axis=0))) < 1e-13 * scale
    # flat sheets: the unit normals weighted by the areas are the same vectors
    assert np.max(np.abs((s.areas[:, None] * s.normals).sum(axis=0))) < 1e-13 * scale


def test_face_normals_point_out_of_the_box(box, box_surface):
    X, _ = box
    s = box_surface
    on = _planes(X[s.faces].reshape(-1, 3)).reshape(-1, 6, 6).all(axis=1)  # (faces, sides)
    assert np.all(on.sum(axis=1) == 1)  # every face lies on exactly one side
    expected = _OUTWARD[np.argmax(on, axis=1)]
    assert np.max(np.abs(s.face_normals - expected)) < 1e-12


def test_faces_point_away_from_their_elements(box, box_surface):
    """Independent of the box: the owning element's centroid lies behind its face."""
    X, E = box
    s = box_surface
    behind = np.einsum("fi,fi->f", X[E[s.owners]].mean(axis=1) - X[s.faces].mean(axis=1), s.face_normals)
    assert np.all(behind < 0.0)


def test_points_split_at_the_box_edges_with_axis_normals(box, box_surface):
    """A node gets one surface point per box side it lies on (1 on a side, 2 on an
    edge, 3 at a corner), each with that side's outward normal."""
    X, _ = box
    s = box_surface
    sides = _planes(X[s.nodes])
    # each point's normal is the outward normal of one side its node lies on
    side = np.argmin(np.linalg.norm(s.normals[:, None, :] - _OUTWARD[None], axis=2), axis=1)
    assert np.max(np.abs(s.normals - _OUTWARD[side])) < 1e-12
    assert np.all(sides[np.arange(s.n_points), side])
    nodes, count = np.unique(s.nodes, return_counts=True)
    assert np.array_equal(count, _planes(X[nodes]).sum(axis=1))
    assert int(np.sum(count == 3)) == 8  # the box corners


def test_element_orientation_does_not_matter(box, box_surface):
    """Every other element renumbered left-handed (corners 1 and 2 swapped, with
    their edges): the same faces, areas and normals."""
    X, E = box
    E2 = E.copy()
    E2[::2] = E[::2][:, [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]]
    s2 = outer_surface(X, E2)
    assert np.array_equal(s2.nodes, box_surface.nodes)
    assert np.allclose(s2.areas, box_surface.areas, rtol=1e-12, atol=0.0)
    assert np.max(np.abs(s2.normals - box_surface.normals)) < 1e-12


def test_linear_velocity_field_flux_is_the_divergence_times_the_volume(box, box_surface):
    """∮ v·n dA = ∫ div v dV = (α + β + γ) abc for v = (αx, βy, γz) + v0, exact for
    the lumping on flat faces (it integrates linear functions exactly)."""
    X, _ = box
    s = box_surface
    alpha, beta, gamma = 0.7, -1.3, 2.1  # [1/s]
    v = X * np.array([alpha, beta, gamma]) + np.array([0.4, -0.2, 0.9])
    flux = float(np.sum(s.areas * s.normal_velocity(v)))
    assert flux == pytest.approx((alpha + beta + gamma) * A * B * C, rel=1e-12)


# --------------------------------------------------------------------------- #
# rigid translation: ERP of the two faces normal to the motion only
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("axis, a_perp", [(0, 2 * B * C), (1, 2 * A * C), (2, 2 * A * B)])
def test_rigid_translation_erp(box, box_surface, axis, a_perp):
    X, _ = box
    s = box_surface
    speed = 1.7e-3  # [m/s]
    t = np.linspace(0.0, 1.0, 5)
    v = np.zeros((t.size, X.shape[0], 3))
    v[:, :, axis] = speed * np.cos(2 * np.pi * t)[:, None]
    v_n = s.normal_velocity(v)
    expected = RHO_C_AIR * a_perp * (speed * np.cos(2 * np.pi * t)) ** 2
    assert np.allclose(erp(v_n, s.areas), expected, rtol=5e-3, atol=0.0)  # the brief's 0.5 %
    assert np.allclose(erp(v_n, s.areas), expected, rtol=1e-12, atol=1e-30)  # exact with the crease split
    rms = surface_velocity_rms(v_n, s.areas)
    assert np.allclose(rms, speed * np.abs(np.cos(2 * np.pi * t)) * math.sqrt(a_perp / s.total_area),
                       rtol=1e-12, atol=1e-20)


def test_one_point_per_node_without_crease_splitting(box, box_surface):
    X, E = box
    s = outer_surface(X, E, feature_angle=None)
    assert np.array_equal(s.nodes, np.unique(box_surface.nodes))
    assert s.total_area == pytest.approx(box_surface.total_area, rel=1e-14)
    assert np.max(np.abs(s.area_vectors.sum(axis=0))) < 1e-13 * s.total_area


# --------------------------------------------------------------------------- #
# one flat face: the consistent integrals and the lumping
# --------------------------------------------------------------------------- #
def test_flat_tri6_consistent_and_lumped_node_areas():
    corners = np.array([[0.1, 0.2, -0.3], [0.9, 0.35, 0.1], [0.25, 1.1, 0.4]])
    mids = 0.5 * (corners[[0, 1, 0]] + corners[[1, 2, 2]])
    X = np.vstack([corners, mids])[None]
    cross = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    area = 0.5 * np.linalg.norm(cross)
    fi = face_integrals(X)
    assert fi.area[0] == pytest.approx(area, rel=1e-14)
    assert np.allclose(fi.area_vector[0], 0.5 * cross, rtol=1e-14, atol=1e-16)
    assert np.max(np.abs(fi.consistent[0, :3])) < 1e-15 * area
    assert np.allclose(fi.consistent[0, 3:], area / 3.0, rtol=1e-14)
    assert np.allclose(fi.node_area[0, :3], area / 12.0, rtol=1e-14)
    assert np.allclose(fi.node_area[0, 3:], area / 4.0, rtol=1e-14)
    assert np.allclose(fi.node_area_vector[0], fi.node_area[0][:, None] * cross / np.linalg.norm(cross),
                       rtol=1e-13, atol=1e-16)


def test_single_tet_boundary_is_its_four_faces():
    corners = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    edges = ((0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (1, 3))
    X = np.vstack([corners] + [0.5 * (corners[a] + corners[b]) for a, b in edges])
    faces, owners = boundary_faces(X, np.arange(10)[None])
    assert faces.shape == (4, 6) and np.all(owners == 0)
    s = outer_surface(X, np.arange(10)[None])
    assert s.total_area == pytest.approx(1.5 + math.sqrt(3.0) / 2.0, rel=1e-14)
    # the slanted face x + y + z = 1 has the outward normal (1, 1, 1)/√3
    slanted = np.argmax(s.face_normals.sum(axis=1))
    assert np.allclose(s.face_normals[slanted], np.full(3, 1.0 / math.sqrt(3.0)), rtol=1e-14)


# --------------------------------------------------------------------------- #
# a curved surface
# --------------------------------------------------------------------------- #
def test_sphere_curved_faces(sphere):
    X, E = sphere
    s = outer_surface(X, E)
    exact = 4.0 * math.pi * R_SPHERE ** 2
    c = X[s.faces[:, :3]]
    flat = 0.5 * np.linalg.norm(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]), axis=1).sum()
    # the quadratic faces hold the curvature: far closer to 4πR² than their corner triangles
    assert abs(s.total_area / exact - 1.0) < 0.02 * abs(flat / exact - 1.0)
    # closed surface: the area vectors cancel however curved the faces are
    assert np.max(np.abs(s.area_vectors.sum(axis=0))) < 1e-13 * exact
    # smooth: one point per node, every normal outward and close to radial
    assert s.n_points == np.unique(s.faces).size
    radial = X[s.nodes] / np.linalg.norm(X[s.nodes], axis=1, keepdims=True)
    assert np.min(np.einsum("pi,pi->p", radial, s.normals)) > math.cos(math.radians(5.0))
    assert np.all(np.einsum("fi,fi->f", X[s.faces].mean(axis=1), s.face_normals) > 0.0)


# --------------------------------------------------------------------------- #
# selecting faces, operators
# --------------------------------------------------------------------------- #
def test_exclude_the_bottom_face(box, box_surface):
    X, E = box
    z0 = ORIGIN[2]
    s = outer_surface(X, E, exclude=lambda P: np.abs(P[:, 2] - z0) < 1e-12)
    assert s.total_area == pytest.approx(box_surface.total_area - A * B, rel=1e-12)
    assert not np.any(np.all(np.abs(X[s.faces, 2] - z0) < 1e-12, axis=1))
    # the side faces meeting the bottom stay: every bottom-edge node still has a point
    rim = np.unique(box_surface.nodes[np.abs(X[box_surface.nodes, 2] - z0) < 1e-12])
    on_side = _planes(X[rim])[:, :4].any(axis=1)
    assert np.all(np.isin(rim[on_side], s.nodes))
    assert not np.any(np.isin(rim[~on_side], s.nodes))


def test_select_one_wall(box):
    """Only the faces wholly on the +x wall: its area b·c, all normals +x."""
    X, E = box
    x1 = ORIGIN[0] + A
    s = outer_surface(X, E, select=lambda P: np.abs(P[:, 0] - x1) < 1e-12)
    assert s.total_area == pytest.approx(B * C, rel=1e-12)
    assert np.max(np.abs(s.normals - np.array([1.0, 0.0, 0.0]))) < 1e-12
    assert np.all(np.abs(X[s.nodes, 0] - x1) < 1e-12)


def test_normal_operator_matches_normal_velocity(box, box_surface):
    X, _ = box
    s = box_surface
    rng = np.random.default_rng(3)
    v = rng.standard_normal((4, X.shape[0], 3))
    P = s.normal_operator()
    assert P.shape == (s.n_points, 3 * X.shape[0])
    direct = s.normal_velocity(v)
    assert np.allclose((P @ v.reshape(4, -1).T).T, direct, rtol=1e-14, atol=1e-14)
    assert np.allclose(s.normal_velocity(v.reshape(4, -1)), direct, rtol=0.0, atol=0.0)
