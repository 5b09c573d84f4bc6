"""Tet10 walls against closed forms: what a housing is made of (thin plates and
thin-walled boxes), meshed by flexgear.housing.mesh.occ_tet10 and assembled by
flexgear.fe.assembly.tet10_matrices.

A solid-element plate bends correctly only with at least two linear elements
through the thickness or quadratic ones with enough resolution in the plane;
these use one layer of quadratic tetrahedra (gmsh's Delaunay mesh of a 3 mm or
2 mm wall at 3.3 … 6 times that element size), as the housing meshes do.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla

pytest.importorskip("gmsh")

from flexgear.fe.assembly import tet10_matrices
from flexgear.fe.shaft_mesh import FeMesh
from flexgear.housing.mesh import occ_tet10

from housing_fixtures import STEEL  # noqa: E402

E, NU, RHO = STEEL.youngs_modulus, STEEL.poisson_ratio, STEEL.density


def _box(lo, size, hole=None):
    """An OCC box (minus an inner box ``hole`` = (lo, size)) for occ_tet10."""
    def build(gmsh):
        occ = gmsh.model.occ
        body = [(3, occ.addBox(*lo, *size))]
        if hole is not None:
            occ.cut(body, [(3, occ.addBox(*hole[0], *hole[1]))])
        occ.synchronize()
    return build


def _lowest(K, M, n: int, free=None) -> tuple[np.ndarray, np.ndarray]:
    """Lowest n frequencies [Hz] (and vectors) of K, M restricted to the DOFs ``free``."""
    if free is not None:
        K, M = K[free][:, free], M[free][:, free]
    lam, vec = spla.eigsh(K.tocsc(), n, M.tocsc(), sigma=-(2 * math.pi * 10.0) ** 2, which="LM")
    order = np.argsort(lam)
    return np.sqrt(np.abs(lam[order])) / (2 * math.pi), vec[:, order]


def kirchhoff_ss_plate_hz(a: float, b: float, h: float, m: int, n: int) -> float:
    """f_mn = (π/2)(m²/a² + n²/b²) √(D/(ρh)), D = E h³/(12(1 − ν²)): the simply
    supported rectangular Kirchhoff plate (Leissa, "Vibration of Plates", NASA
    SP-160, 1969, ch. 4 (rectangular plates), all edges simply supported; Navier's
    solution w = sin(mπx/a) sin(nπy/b))."""
    D = E * h**3 / (12 * (1 - NU**2))
    return 0.5 * math.pi * (m * m / a**2 + n * n / b**2) * math.sqrt(D / (RHO * h))


def test_simply_supported_thin_plate_against_kirchhoff():
    """0.30 × 0.20 × 0.003 m steel plate (a/h = 100), u_z = 0 on its four side faces
    (the faces may rotate about the edges and slide in their plane: simple
    support), element size 10 mm (26.5k DOF).

    Measured against Kirchhoff, modes (1,1) (2,1) (1,2) (3,1) (2,2) (3,2) at
    266.4 … 1475 Hz: −0.178 / −0.153 / +0.054 / −0.014 / −0.024 / +0.002 %. Shear
    deformation and rotary inertia (Mindlin, "Influence of rotatory inertia and
    shear on flexural motions of isotropic, elastic plates", J. Appl. Mech. 18,
    1951, 31–38, shear factor π²/12) lower these modes by 0.06 … 0.33 %, so the
    mesh is 0.06 … 0.33 % stiff of the thick plate; at 20 mm elements it is
    +0.7 … +3.6 % above Kirchhoff, at 7.5 mm −0.15 … −0.38 % (the in-plane
    resolution matters: a (3,2) half-wave is 67 mm). Tolerance 0.6 %, about three
    times the largest measured deviation.
    """
    a, b, h = 0.3, 0.2, 0.003
    X, elements, _ = occ_tet10(_box((0, 0, 0), (a, b, h)), 0.010, "plate")
    K, M = tet10_matrices(FeMesh(X, elements, {}, {}, ""), E, NU, RHO)
    tol = 1e-9
    edge = (X[:, 0] < tol) | (X[:, 0] > a - tol) | (X[:, 1] < tol) | (X[:, 1] > b - tol)
    free = np.setdiff1d(np.arange(K.shape[0]), 3 * np.flatnonzero(edge) + 2)
    hz, _ = _lowest(K, M, 9, free)
    elastic = hz[hz > 1.0]  # the three in-plane rigid motions stay free
    assert hz.size - elastic.size == 3
    ref = sorted(kirchhoff_ss_plate_hz(a, b, h, m, n) for m in range(1, 5) for n in range(1, 5))[:6]
    err = elastic[:6] / np.array(ref) - 1.0
    assert np.all(np.abs(err) < 0.006), np.round(100 * err, 3)


def test_thin_walled_box_beam_bending_against_euler_bernoulli():
    """Free-free hollow rectangular tube, 30 × 20 mm outside, 2 mm walls, 1.5 m long
    (L/h = 50 and 75), element size 12 mm (45.7k DOF).

    Euler-Bernoulli, free-free (Blevins, "Formulas for Natural Frequency and Mode
    Shape", 1979, the single-span beams): f = (βL)²/(2π L²) √(EI/(ρA)), βL = 4.7300, with
    I = (b d³ − (b − 2t)(d − 2t)³)/12 for bending across d. Measured: 63.53 Hz
    (bending across the 20 mm side) and 88.38 Hz (across 30 mm), −0.19 % and
    −0.27 % below Euler-Bernoulli (63.65 / 88.62 Hz), the same at 8 and 16 mm
    elements. The deficit is shear deformation and rotary inertia: the
    first-order Timoshenko correction (Timoshenko, "On the correction for shear
    of the differential equation for transverse vibrations of prismatic bars",
    Phil. Mag. 41, 1921, 744–746), −½ (βr)² (1 + E/(κG)) with r² = I/A and the
    webs' share of the area as κ, is −0.21 % / −0.29 %. Tolerance 0.8 %, three
    times the largest deviation; the mode must lie below Euler-Bernoulli.
    """
    B, H, t, L = 0.03, 0.02, 0.002, 1.5
    X, elements, _ = occ_tet10(_box((0, 0, 0), (B, H, L), ((t, t, -0.1 * L), (B - 2 * t, H - 2 * t, 1.2 * L))),
                               0.012, "tube")
    K, M = tet10_matrices(FeMesh(X, elements, {}, {}, ""), E, NU, RHO)
    hz, vec = _lowest(K, M, 8)
    assert np.all(hz[:6] < 1e-3 * hz[6])  # six rigid-body modes
    A = B * H - (B - 2 * t) * (H - 2 * t)
    for j, (b, d, across) in zip((6, 7), ((B, H, 1), (H, B, 0))):
        u = vec[:, j].reshape(-1, 3)
        assert np.argmax((u ** 2).sum(axis=0)) == across  # bending across the thinner side first
        I = (b * d**3 - (b - 2 * t) * (d - 2 * t) ** 3) / 12
        euler = 4.7300**2 / (2 * math.pi * L**2) * math.sqrt(E * I / (RHO * A))
        err = hz[j] / euler - 1.0
        assert -0.008 < err < 0.0, (hz[j], euler)
