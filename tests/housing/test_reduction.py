"""Tests of flexgear.housing.reduction: the housing's Craig-Bampton model against its
full Tet10 model, the seat masters' rigid-body motion, the ties, the cache and the
VTU export — on the 0.20 × 0.16 × 0.12 m test housing (6 mm walls, three bosses,
two feet) at 18 mm elements (25k DOF)."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.sparse.linalg as spla

pytest.importorskip("gmsh")

from flexgear.fe import craig_bampton
from flexgear.fe.craig_bampton import Interface, interface_transformation
from flexgear.housing import reduction
from flexgear.housing.mesh import mesh_housing
from flexgear.housing.reduction import (BAND_FRACTION, cutoff_for_band, housing_interfaces, housing_matrices,
                                        kept_modes, mode_fields, reduce_housing, reduced_modes, write_modes_vtu)
from flexgear.model.gearbox import Material

from housing_fixtures import STEEL, exact_volume, small_housing  # noqa: E402

H = 0.018
CUTOFF = 12_000.0  # Hz: 52 fixed-interface modes
N_CHECK = 14


@pytest.fixture(scope="module")
def housing():
    return small_housing()


@pytest.fixture(scope="module")
def model(housing):
    mesh = mesh_housing(housing, H)
    K, M = housing_matrices(mesh, STEEL)
    basis, shapes = reduce_housing(mesh, STEEL, cutoff_hz=CUTOFF, max_modes=56, n_check=N_CHECK,
                                   return_shapes=True, matrices=(K, M))
    return mesh, K, M, basis, shapes


def test_reduced_free_free_frequencies_against_the_full_model(model):
    """Rayleigh-Ritz: every reduced frequency lies above the full model's; below a
    quarter of the cutoff (3 kHz: the six lowest elastic modes, 1.40 … 2.70 kHz)
    within 0.5 %. Measured +0.072 / +0.274 / +0.160 / +0.099 / +0.109 / +0.329 %;
    closer to the cutoff the reduced model is further off (flexgear.housing.reduction's
    docstring: up to +1.9 % below half of it)."""
    mesh, K, M, basis, shapes = model
    assert basis.n_modes == kept_modes(basis.fixed_interface_hz, CUTOFF) >= 50
    assert basis.fixed_interface_hz[-1] < CUTOFF * (1 + reduction.GROUP_RTOL)
    assert basis.ring_names == ("a", "b", "c", "f1", "f2") and basis.mode_shares is None
    full, red = basis.full_hz, basis.reduced_hz
    assert np.all(full[:6] < 1e-3 * full[6]) and np.all(red[:6] < 1e-3 * red[6])
    assert np.all(red[6:] >= full[6:] * (1 - 1e-9))
    band = full[6:] < BAND_FRACTION * CUTOFF
    assert band.sum() >= 6 and cutoff_for_band(BAND_FRACTION * CUTOFF) == CUTOFF
    err = red[6:][band] / full[6:][band] - 1
    assert np.all(err < 0.005), np.round(100 * err, 3)


def _rigid_field(nodes, point, j):
    """Unit translation (j < 3) or unit small rotation about axis j − 3 through ``point``."""
    e = np.eye(3)[j % 3]
    return np.tile(e, (nodes.shape[0], 1)) if j < 3 else np.cross(e, nodes - point)


def test_masters_moving_rigidly_move_the_whole_housing_rigidly(housing, model):
    """Each master set to the rigid motion of its point (modal coordinates 0) gives the
    rigid motion of every node: the RBE3 average of a rigid motion is that motion,
    and its static field has no strain energy (to round-off). The reduced mass of
    the rigid motions is the full model's (mass, first moments, inertia)."""
    mesh, K, M, basis, shapes = model
    p = np.array([0.03, -0.02, 0.01])
    V = basis.rigid_body_vectors(p)
    R = np.column_stack([_rigid_field(mesh.nodes, p, j).ravel() for j in range(6)])
    u = shapes @ V
    assert np.abs(u - R).max() <= 1e-9 * np.abs(R).max()
    assert np.abs(basis.K @ V).max() <= 1e-9 * np.abs(basis.K).max() * np.abs(V).max()
    M_rigid = R.T @ (M @ R)
    np.testing.assert_allclose(V.T @ basis.M @ V, M_rigid, rtol=0, atol=1e-9 * np.abs(M_rigid).max())
    # the mass: the 18 mm mesh holds +5.1e-4 more volume than the solid (curved Tet10 on the bores)
    assert M_rigid[0, 0] == pytest.approx(STEEL.density * exact_volume(housing), rel=1e-3)


def test_rbe2_seats_stiffen_the_housing_rbe3_do_not(model):
    """The full model with its three bores tied rigidly (RBE2) to their masters,
    free-free: its four lowest elastic modes lie +2.30 / +2.74 / +0.72 / +2.97 %
    above the plain FE model's (measured) — the rigid rings stiffen the walls
    around them. With RBE3 ties the full model is the plain FE model (no added
    stiffness), which the reduced model of the first test approaches from above."""
    mesh, K, M, basis, _ = model
    rigid = {k: Interface(v.nodes) for k, v in housing_interfaces(mesh, "rbe2", "rbe3").items() if k in mesh.seats}
    T, _, _ = interface_transformation(mesh.nodes, rigid, {k: mesh.centre(k) for k in rigid})
    Kt, Mt = (T.T @ K @ T).tocsc(), (T.T @ M @ T).tocsc()
    shift = -(2 * math.pi * 100.0) ** 2  # K − σM is positive definite: no pivoting, a symmetric ordering
    lu = spla.splu((Kt - shift * Mt).tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    op = spla.LinearOperator(Kt.shape, matvec=lu.solve, dtype=float)
    lam = spla.eigsh(Kt, 10, Mt, sigma=shift, which="LM", OPinv=op, return_eigenvectors=False)
    tied = np.sort(np.sqrt(np.abs(lam)) / (2 * math.pi))[6:]
    rise = tied / basis.full_hz[6:10] - 1
    assert rise[0] > 0.01 and rise.max() > 0.02, np.round(100 * rise, 2)


def test_cutoff_keeps_the_modes_below_it_and_whole_groups():
    f = np.array([100.0, 200.0, 200.2, 300.0])
    assert kept_modes(f, None) == 4
    assert kept_modes(f, 200.1) == 3  # 200.2 is within 2e-3 of 200: its pair is kept
    assert kept_modes(f, 250.0) == 3 and kept_modes(f, 100.0) == 0 and kept_modes(f, 1e6) == 4
    with pytest.raises(ValueError):
        cutoff_for_band(-1.0)


@pytest.fixture(scope="module")
def coarse(housing):
    return mesh_housing(housing, 0.03)


def test_cache_round_trip_and_key(coarse, tmp_path, monkeypatch):
    first = reduce_housing(coarse, STEEL, max_modes=8, n_check=8, cache_dir=tmp_path)
    files = list(tmp_path.glob("housing_basis_*.npz"))
    assert len(files) == 1

    def no_reduction(*args, **kwargs):
        raise AssertionError("the cached basis must be used")

    monkeypatch.setattr(reduction, "reduce_with_interfaces", no_reduction)
    again = reduce_housing(coarse, STEEL, max_modes=8, n_check=8, cache_dir=tmp_path)
    for name in ("K", "M", "fixed_interface_hz", "full_hz", "reduced_hz", "ring_centres"):
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name))
    assert again.ring_names == first.ring_names and again.source_key == first.source_key
    monkeypatch.setattr(reduction, "reduce_with_interfaces", craig_bampton.reduce_with_interfaces)
    softer = Material("steel", 200e9, 0.3, 7850.0)
    other = reduce_housing(coarse, softer, max_modes=8, cache_dir=tmp_path)
    assert other.source_key != first.source_key and len(list(tmp_path.glob("housing_basis_*.npz"))) == 2
    ratio = other.fixed_interface_hz / first.fixed_interface_hz
    np.testing.assert_allclose(ratio, math.sqrt(200 / 210), rtol=1e-9)  # f ∝ √E


def test_cutoff_above_every_computed_mode_warns(coarse):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        basis = reduce_housing(coarse, STEEL, cutoff_hz=1e9, max_modes=4)
    assert basis.n_modes == 4 and any("raise max_modes" in str(w.message) for w in caught)


def test_mode_shapes_to_vtu(model, tmp_path):
    meshio = pytest.importorskip("meshio")
    from flexgear.analysis.shape_export import TET10_TO_VTK

    mesh, K, M, basis, shapes = model
    hz, u = reduced_modes(basis, shapes, 10)
    np.testing.assert_allclose(hz[6:], basis.reduced_hz[6:10], rtol=1e-9)
    assert np.allclose(np.linalg.norm(u, axis=2).max(axis=1), 1.0)
    fields = mode_fields(hz[6:], u[6:])
    assert list(fields)[0] == f"mode_1_{hz[6]:.1f}Hz"
    path = write_modes_vtu(tmp_path / "housing_modes.vtu", mesh, fields)
    back = meshio.read(path)
    cells = back.cells_dict["tetra10"]
    inverse = np.argsort(TET10_TO_VTK)
    np.testing.assert_array_equal(cells[:, inverse], mesh.elements)
    for name, field in fields.items():
        np.testing.assert_allclose(back.point_data[name], field, rtol=0, atol=1e-12)

