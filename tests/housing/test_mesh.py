"""Tests of flexgear.housing.mesh: the parametric housing's Tet10 mesh, its node
sets (bore seats, pads, outer surface), the size estimate and the cache."""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("gmsh")

from flexgear.housing import mesh as housing_mesh_module
from flexgear.housing.geometry import AXIS_OF_WALL, IN_PLANE, HousingGeometryError
from flexgear.housing.mesh import estimate_housing_mesh, housing_mesh_key, mesh_housing
from flexgear.housing.reduction import housing_matrices

from housing_fixtures import STEEL, WALL, exact_volume, small_housing  # noqa: E402
from flexgear.housing.geometry import Boss, BoxHousing  # noqa: E402

H = 0.015  # element size [m], 2.5 wall thicknesses


@pytest.fixture(scope="module")
def housing():
    return small_housing()


@pytest.fixture(scope="module")
def mesh(housing):
    return mesh_housing(housing, H)


def test_volume_of_the_mesh_is_the_solid_s(housing, mesh):
    """Σ M / (3 ρ) is the mesh's volume: the curved Tet10 follow the bores (flat faces
    are exact). Measured +1.3e-5 relative (+4.0e-4 at 20 mm elements)."""
    _, M = housing_matrices(mesh, STEEL)
    volume = M.sum() / (3.0 * STEEL.density)
    assert volume == pytest.approx(exact_volume(housing), rel=4e-5)


def test_seats_are_the_bore_surfaces(housing, mesh):
    for boss in housing.bosses:
        nodes = mesh.nodes[mesh.node_set(boss.name, "seat")]
        k = AXIS_OF_WALL[boss.wall]
        c = housing.seat_centre(boss)
        np.testing.assert_allclose(mesh.centre(boss.name), c, rtol=0, atol=1e-15)
        a, b = IN_PLANE[k]
        r = np.hypot(nodes[:, a] - c[a], nodes[:, b] - c[b])
        R = 0.5 * boss.bore_diameter
        sagitta = H**2 / (8 * R)  # a straightened element's mid-side node lies on the chord
        assert r.max() < R * (1 + 1e-9) and r.min() > R - 2 * sagitta
        assert np.mean(np.abs(r - R) < 1e-9 * R) > 0.95  # all but the few straightened ones on the bore
        along = nodes[:, k] - c[k]
        assert along.max() == pytest.approx(0.5 * boss.length, abs=1e-12)
        assert along.min() == pytest.approx(-0.5 * boss.length, abs=1e-12)
        faces = mesh.interface_nodes(boss.name, "seat")
        # flat facets between the bore's corner nodes: their area is near 2πRL, above
        # it where a coarse short bore's facets twist across it (a Schwarz lantern):
        # measured 0.986 / 0.987 / 1.035 (the last a 6 mm bore at 15 mm elements)
        assert faces.area / (2 * math.pi * R * boss.length) == pytest.approx(1.0, abs=0.05)
        assert faces.weights.sum() == pytest.approx(faces.area, rel=1e-12)


def test_mounts_are_the_pad_faces(housing, mesh):
    for foot in housing.feet:
        faces = mesh.interface_nodes(foot.name, "mount")
        assert faces.area == pytest.approx(foot.size[0] * foot.size[1], rel=1e-12)
        assert faces.weights.sum() == pytest.approx(faces.area, rel=1e-12)
        nodes = mesh.nodes[faces.nodes]
        pad = housing.pad_centre(foot)
        k = AXIS_OF_WALL[foot.wall]
        assert np.all(np.abs(nodes[:, k] - pad[k]) < 1e-12)
        for j, axis in enumerate(IN_PLANE[k]):
            assert np.ptp(nodes[:, axis]) == pytest.approx(foot.size[j], abs=1e-12)
        np.testing.assert_allclose(mesh.centre(foot.name), pad, rtol=0, atol=1e-15)


def test_outer_surface_has_the_outer_faces_and_nothing_of_the_cavity(housing, mesh):
    outer = np.zeros(mesh.n_nodes, dtype=bool)
    outer[mesh.node_set("outer", "surface")] = True
    X = mesh.nodes
    lo, hi = housing.outer_bounds
    on_face = np.any(np.isclose(X, lo, rtol=0, atol=1e-12) | np.isclose(X, hi, rtol=0, atol=1e-12), axis=1)
    for foot in housing.feet:  # under a foot (or a protruding boss) the wall's outer plane is inside the solid
        k = AXIS_OF_WALL[foot.wall]
        (a, b), (ca, cb) = IN_PLANE[k], foot.centre
        under = (np.abs(X[:, a] - ca) < 0.5 * foot.size[0] - 1e-9) & (np.abs(X[:, b] - cb) < 0.5 * foot.size[1] - 1e-9)
        on_face &= ~under
    for boss in housing.bosses:
        if boss.protrusion > 0:
            a, b = IN_PLANE[AXIS_OF_WALL[boss.wall]]
            on_face &= np.hypot(X[:, a] - boss.centre[0], X[:, b] - boss.centre[1]) > 0.5 * boss.outer_diameter - 1e-9
    assert np.all(outer[on_face])
    for foot in housing.feet:
        assert np.all(outer[mesh.node_set(foot.name, "mount")])
    ilo, ihi = housing.inner_bounds
    in_cavity = np.all((X > ilo + 1e-9) & (X < ihi - 1e-9), axis=1)
    assert in_cavity.any() and not np.any(outer & in_cavity)
    for boss in housing.bosses:  # the bore is no outer surface (its rims are)
        seat = mesh.node_set(boss.name, "seat")
        assert np.mean(outer[seat]) < 0.5


@pytest.mark.parametrize("size", [H, 0.02])
def test_estimate_before_meshing(housing, mesh, size):
    """Calibrated on other housings to 0.93 … 1.05; this one measured 1.043 / 1.048."""
    actual = mesh.n_nodes if size == H else mesh_housing(housing, size).n_nodes
    est = estimate_housing_mesh(housing, size)
    assert 0.9 < est.n_nodes / actual < 1.1
    assert est.n_dofs == 3 * est.n_nodes and est.mesh_size == size


def test_too_large_a_mesh_is_refused_before_gmsh(housing, monkeypatch):
    def no_gmsh(*args, **kwargs):
        raise AssertionError("gmsh must not run")

    monkeypatch.setattr(housing_mesh_module, "occ_tet10", no_gmsh)
    with pytest.raises(HousingGeometryError, match="above the limit") as err:
        mesh_housing(housing, 0.002, max_dofs=300_000)
    assert err.value.field == "mesh_size"
    with pytest.raises(HousingGeometryError) as err:
        mesh_housing(housing, -1.0)
    assert err.value.field == "mesh_size"


def test_cache_reuses_checks_and_rebuilds(housing, mesh, tmp_path, monkeypatch):
    first = mesh_housing(housing, H, cache_dir=tmp_path)
    path = tmp_path / f"housing-tet10-{housing_mesh_key(housing, H)}.npz"
    assert path.is_file() and first.content_hash == mesh.content_hash  # gmsh is deterministic here
    real = housing_mesh_module.occ_tet10
    calls = []

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(housing_mesh_module, "occ_tet10", counting)
    again = mesh_housing(housing, H, cache_dir=tmp_path)
    assert not calls and again.content_hash == first.content_hash
    assert again.seats == ("a", "b", "c") and again.mounts == ("f1", "f2")
    np.testing.assert_array_equal(again.node_set("a"), first.node_set("a"))
    with np.load(path) as d:  # edit one coordinate: the stored content hash no longer matches
        arrays = dict(d)
    arrays["nodes"][0, 0] += 1e-6
    np.savez_compressed(path, **arrays)
    rebuilt = mesh_housing(housing, H, cache_dir=tmp_path)
    assert calls == [1] and rebuilt.content_hash == first.content_hash
    assert housing_mesh_key(housing, 0.016) != housing_mesh_key(housing, H)


def _lens_area(R1: float, R2: float, d: float) -> float:
    """Area common to two circles of radii R1, R2 whose centres are d apart (the
    circular-segment sum; E. W. Weisstein, "Circle-Circle Intersection", MathWorld)."""
    a1 = R1 * R1 * math.acos((d * d + R1 * R1 - R2 * R2) / (2 * d * R1))
    a2 = R2 * R2 * math.acos((d * d + R2 * R2 - R1 * R1) / (2 * d * R2))
    return a1 + a2 - 0.5 * math.sqrt((-d + R1 + R2) * (d + R1 - R2) * (d - R1 + R2) * (d + R1 + R2))


def test_overlapping_bosses_fuse_and_keep_both_seats():
    """Two bosses of equal depth on z− whose outer circles overlap (the bearing bosses
    of neighbouring shafts): the solid is their union, so the volume is the two bosses'
    minus the lens they share over the length inside the wall, and each bore is a seat
    of its own. Measured: volume +2.3e-5 relative (the lens is 5.6e-3 of the volume);
    seat areas 0.976 / 0.978 of 2πRL."""
    depth = 0.03
    a = Boss("p", "z-", (-0.03, 0.0), 0.03, 0.06, depth)
    b = Boss("q", "z-", (0.015, 0.0), 0.026, 0.05, depth)  # 45 mm apart: radii 30 + 25, bores 15 + 13 (17 mm ligament)
    h = BoxHousing((0.2, 0.16, 0.12), WALL, STEEL, (a, b), ())
    m = mesh_housing(h, H)
    _, M = housing_matrices(m, STEEL)
    lens = _lens_area(0.03, 0.025, 0.045) * (depth - WALL)
    assert M.sum() / (3.0 * STEEL.density) == pytest.approx(exact_volume(h) - lens, rel=5e-5)
    for boss in (a, b):
        faces = m.interface_nodes(boss.name, "seat")
        assert faces.area / (math.pi * boss.bore_diameter * boss.length) == pytest.approx(1.0, abs=0.05)
