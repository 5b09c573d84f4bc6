"""How the modal model ties its stations to the shaft's Tet10 mesh (builders/modal.py
``plan_ties``), against closed-form references at two mesh sizes each.

A rigid body or a stiff support tied to one circle of nodes is a line load on a
solid: too soft, and softer as the mesh is refined (docs/exudyn-notes.md §4). Tied
over its physical interface it converges from the right side:

* a clamp (a stiff bearing at the end: RBE3 over the end face) — Timoshenko
  clamped-free bending, modes 1 and 2;
* a prescribed rotation at an end (engine in speed mode: RBE3 over the end face) —
  fixed-free torsion;
* two rigid discs on the end faces (RBE2 over each) — the exact two-disc torsion;
* gears on their seats (RBE3 over face width × circumference), meshing — a geared
  torsion chain, bracketed by two 1D models.

Mesh sizes: d/2 and d/3 of the shaft (20 / 13.3 mm for d = 40 mm; 15 / 10 mm for
d = 30 mm): a few seconds each. Errors measured before the change (stations tied to
their outer circle, rings RBE2) are quoted as "ring ties".
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from flexgear.analysis.modes import loaded_meshes, shaft_modes, system_modes
from flexgear.builders.modal import ModalBuilder
from flexgear.builders.registry import get_builder
from flexgear.fe import beam
from flexgear.fe.beam import _entire_cs, shear_factor_circular
from flexgear.model.case import Case, loads_case
from flexgear.model.gearbox import Bearing, Gear, Gearbox, GearMesh, Shaft, ShaftSection
from flexgear.model.manoeuvre import EngineExcitation, LoadTorque, Manoeuvre, SolverSettings
from flexgear.physics.gear_geometry import GearGeometry, working_centre_distance

sys.path.insert(0, str(Path(__file__).parent))
from pair_case import STEEL, disc  # noqa: E402
from test_discs import DISCS  # noqa: E402  (the two end discs of the disc tests)
from shaft_case import steel_shaft  # noqa: E402

pytest.importorskip("gmsh")

E, NU, RHO, L, D = 210e9, 0.3, 7850.0, 0.4, 0.04
G = E / (2 * (1 + NU))
H_COARSE, H_FINE = D / 2, D / 3

SHAFT = """
[case]
name = "interfaces"
description = "uniform steel shaft d 40 x L 400 mm"

""" + steel_shaft("shaft", 400.0, 40.0) + """EXTRA
BODIES

[engine]
shaft = "shaft"
ENGINE

[solver]
end_time_s = 0.01
"""
TORQUE_ENGINE = 'mode = "torque"\nmean_speed_rpm = 0.0\nmean_torque_Nm = 0.0\ntorque_amplitude_Nm = 0.0'
SPEED_ENGINE = 'mode = "speed"\nmean_speed_rpm = 1.0'
# radial / axial 1e13 N/m, tilt 1e10 N·m/rad: the 1D Timoshenko beam FE on these
# springs is 1.3e-5 / 1.4e-5 below the clamped one (modes 1 / 2)
CLAMP = """
[[bearing]]
name = "clamp"
shaft = "shaft"
z_mm = 0.0
radial_stiffness_N_per_m = 1.0e13
axial_stiffness_N_per_m = 1.0e13
tilt_stiffness_Nm_per_rad = 1.0e10
"""


def _case(extra: str = "", bodies: str = "", engine: str = TORQUE_ENGINE) -> Case:
    text = SHAFT.replace("EXTRA", f"extra_stations_mm = [{extra}]" if extra else "")
    return loads_case(text.replace("BODIES", bodies).replace("ENGINE", engine), "interfaces.toml")


@pytest.fixture(scope="module")
def builders(tmp_path_factory):
    cache = tmp_path_factory.mktemp("bases")
    return {h: ModalBuilder(mesh_size=h, cache_dir=cache) for h in (H_COARSE, H_FINE)}


def _converges(errors: dict, tolerances: dict):
    """Each mesh within its tolerance, the finer one closer to the reference."""
    for h, e in errors.items():
        assert abs(e) < tolerances[h], (h, e)
    assert abs(errors[H_FINE]) < abs(errors[H_COARSE])


# --------------------------------------------------------------------------- #
# clamped-free bending
# --------------------------------------------------------------------------- #
def timoshenko_clamped_free_hz(n: int = 2) -> np.ndarray:
    """Bending frequencies [Hz] of the uniform clamped-free Timoshenko beam.

    Timoshenko's equations (w deflection, ψ section rotation, r² = I/A)::

        κGA (w'' − ψ') = ρA ẅ,    EI ψ'' + κGA (w' − ψ) = ρI ψ̈

    (Timoshenko, "On the correction for shear of the differential equation for
    transverse vibrations of prismatic bars", Phil. Mag. 41, 1921). With w ∝ e^{kz}
    e^{iωt}: k⁴ + ω²ρ(1/κG + 1/E) k² + (ρω²/(E r²))(ρ r² ω²/κG − 1) = 0, roots
    k₁² > 0 > k₂² below the cut-off, and ψ = (1 + c/k²) w', c = ρω²/κG (the
    derivation of fe/beam.py ``_timoshenko_determinants``). Write w = Σ_j a_j C_j +
    b_j S_j with C_j = cosh(√k_j² z), S_j = sinh(√k_j² z)/√k_j² (continued to
    k² < 0 as cos, sin/√), e_j = 1 + c/k_j². Clamped at z = 0 (w = ψ = 0):
    a₂ = −a₁, b₂ = −b₁ e₁/e₂. Free at z = L (moment EIψ' = 0, shear
    κGA(w' − ψ) = 0) leaves the 2 × 2 determinant at z = L::

        | (k₁²+c) C₁ − (k₂²+c) C₂     (k₁²+c) S₁ − e₁ k₂² S₂        |
        | S₁ − S₂                     C₁/k₁² − e₁ C₂/(k₂² + c)      |  = 0

    which for κG, ρr² → ∞, 0 is Euler–Bernoulli's 1 + cosh βL cos βL = 0. κ:
    Hutchinson's (fe/beam.py ``shear_factor_circular``, 0.9252 at ν = 0.3).
    """
    A, I = math.pi * D ** 2 / 4, math.pi * D ** 4 / 64
    r2 = I / A
    kG = shear_factor_circular(NU, D) * G

    def det(w):
        c = RHO * w * w / kG
        p = w * w * RHO * (1 / kG + 1 / E)
        q = (RHO * w * w / (E * r2)) * (RHO * r2 * w * w / kG - 1)
        root = math.sqrt(p * p - 4 * q)
        k1, k2 = -2 * q / (p + root), -0.5 * (p + root)
        C1, S1 = (float(x) for x in _entire_cs(np.array(k1), L))
        C2, S2 = (float(x) for x in _entire_cs(np.array(k2), L))
        e1 = (k1 + c) / k1
        a = ((k1 + c) * C1 - (k2 + c) * C2) * (C1 / k1 - e1 * C2 / (k2 + c))
        b = ((k1 + c) * S1 - e1 * k2 * S2) * (S1 - S2)
        return (a - b) / math.cosh(math.sqrt(k1) * L) ** 2

    euler = math.sqrt(E * r2 / RHO) / L ** 2  # ω per (βL)²
    grid = np.linspace(0.5 * 1.875 ** 2 * euler, (n * math.pi) ** 2 * euler, 4000)
    vals = [det(w) for w in grid]
    roots = [brentq(det, grid[i], grid[i + 1], xtol=1e-12) for i in range(grid.size - 1)
             if vals[i] * vals[i + 1] < 0]
    return np.array(roots[:n]) / (2 * math.pi)


def test_clamped_free_reference():
    """179.903 / 1092.416 Hz; the 1D Timoshenko beam FE (fe/beam.py, 80 elements,
    clamped node) agrees to 1e-5, Euler–Bernoulli (1.87510², 4.69409²) is 0.55 % /
    3.8 % higher."""
    ref = timoshenko_clamped_free_hz()
    np.testing.assert_allclose(ref, [179.903, 1092.416], atol=1e-3)
    shaft = Shaft("s", (0.0, 0.0), 0.0, (ShaftSection(L, D),), STEEL)
    model = beam.shaft_beam_model(shaft, [0.0], max_element_length=L / 80)
    fe = beam.natural_frequencies(model.K, model.M, 4, fixed_dofs=model.node_dofs(0))
    np.testing.assert_allclose(fe[[0, 2]], ref, rtol=1e-5)
    euler = np.array([1.8751040687, 4.6940911330]) ** 2 / (2 * math.pi * L ** 2) * math.sqrt(E * D ** 2 / (16 * RHO))
    assert np.all(euler > ref * 1.005)


def test_clamped_free_bending(builders):
    """A stiff bearing on the end face (RBE3: the face's weighted mean motion held,
    Timoshenko's clamp of the section's mean deflection and rotation): modes 1 / 2
    measured −0.187 % / −0.093 % at h = 20 mm, −0.044 % / −0.036 % at 13.3 mm
    (−0.020 % / −0.039 % at 10 mm, −0.010 % / −0.031 % at 6.7 mm). The ring tie gave
    −1.3 % / −0.7 % at 20 mm, −4.0 % / −2.9 % at 10 mm and −5.1 % / −3.7 % at
    6.7 mm; an RBE2 over the face (rigid clamp: the face can neither contract nor
    warp) +0.46 % / +0.38 % at 10 mm, +0.42 % / +0.34 % at 6.7 mm."""
    ref = timoshenko_clamped_free_hz()
    case = _case(extra="0.0", bodies=CLAMP)
    errors = {h: np.asarray(shaft_modes(case, b)["shaft"]["supported"]["bending_hz"][:2]) / ref - 1
              for h, b in builders.items()}
    _converges({h: e[0] for h, e in errors.items()}, {H_COARSE: 6e-3, H_FINE: 1.5e-3})
    _converges({h: e[1] for h, e in errors.items()}, {H_COARSE: 3e-3, H_FINE: 1.2e-3})


# --------------------------------------------------------------------------- #
# fixed-free torsion
# --------------------------------------------------------------------------- #
def test_fixed_free_torsion(builders):
    """The engine in speed mode holds its end's rotation (RBE3 over the end face),
    the other end is free: G J_p θ'' = ρ J_p θ̈ with θ(0) = 0, θ'(L) = 0 gives
    θ = sin(βz), cos(βL) = 0, f_n = (2n − 1) c / (4L), c = √(G/ρ) (Rao, "Vibration of
    Continuous Systems", 2007, torsional vibration of uniform shafts): 2004.79 and
    6014.36 Hz. Measured mode 1 / 2: +0.129 % / +0.148 % at h = 20 mm, +0.012 % /
    +0.027 % at 13.3 mm (+0.003 % / +0.006 % at 10 mm); ring tie −0.46 % at 20 mm,
    −1.31 % at 10 mm, −1.56 % at 6.7 mm."""
    c = math.sqrt(G / RHO)
    ref = np.array([1.0, 3.0]) * c / (4 * L)
    case = _case(engine=SPEED_ENGINE)
    errors = {}
    for h, b in builders.items():
        torsion = [m.hz for m in system_modes(case, b, n=30) if m.kind == "torsion"]
        errors[h] = np.asarray(torsion[:2]) / ref - 1
    _converges({h: e[0] for h, e in errors.items()}, {H_COARSE: 4e-3, H_FINE: 5e-4})
    _converges({h: e[1] for h, e in errors.items()}, {H_COARSE: 5e-3, H_FINE: 1e-3})


# --------------------------------------------------------------------------- #
# two discs on a free shaft
# --------------------------------------------------------------------------- #
def two_disc_hz(j1: float, j2: float, n: int = 2) -> np.ndarray:
    """Torsion frequencies [Hz] of a free shaft with rigid discs J_1, J_2 at its ends:
    (1 − r₁ r₂ γ²) tan γ + (r₁ + r₂) γ = 0, r_i = J_i / (ρ J_p L), γ = ωL/c (derived in
    tests/builders/test_discs.py); the first n roots γ > 0."""
    jp = math.pi * D ** 4 / 32
    js, c = RHO * jp * L, math.sqrt(G / RHO)
    r1, r2 = j1 / js, j2 / js

    def f(g):  # the determinant times cos γ (no poles)
        return (1 - r1 * r2 * g * g) * math.sin(g) + (r1 + r2) * g * math.cos(g)

    grid = np.linspace(1e-3, (n + 1) * math.pi, 20000)
    vals = [f(g) for g in grid]
    roots = [brentq(f, grid[i], grid[i + 1]) for i in range(grid.size - 1) if vals[i] * vals[i + 1] < 0]
    return np.array(roots[:n]) * c / L / (2 * math.pi)


def test_two_discs_on_a_free_shaft(builders):
    """The flywheel (0.0195 kg·m²) and the rotor (0.02 kg·m²) of test_discs.py on the
    end faces, each an RBE2 over its face (the exact solution turns the end section
    rigidly with the disc): 340.250 / 4038.42 Hz. Measured mode 1 / 2: +0.038 % /
    +0.151 % at h = 20 mm, −0.006 % / +0.023 % at 13.3 mm (−0.002 % / +0.007 % at
    10 mm); ring tie −0.56 % / −1.05 % at 20 mm, −1.26 % / −2.51 % at 10 mm,
    −1.55 % / −3.08 % at 6.7 mm."""
    case = _case(bodies=DISCS)
    fly, rotor = case.gearbox.discs
    ref = two_disc_hz(fly.polar_inertia, rotor.polar_inertia)
    np.testing.assert_allclose(ref, [340.250, 4038.42], atol=0.01)
    errors = {h: np.asarray(shaft_modes(case, b)["shaft"]["free_free"]["torsion_hz"][:2]) / ref - 1
              for h, b in builders.items()}
    _converges({h: e[0] for h, e in errors.items()}, {H_COARSE: 1.5e-3, H_FINE: 3e-4})
    _converges({h: e[1] for h, e in errors.items()}, {H_COARSE: 5e-3, H_FINE: 1e-3})


# --------------------------------------------------------------------------- #
# a geared torsion chain
# --------------------------------------------------------------------------- #
Z1, Z2, MODULE, WIDTH, D_CHAIN, L_CHAIN, Z_GEAR, J_LOAD = 20, 30, 3e-3, 20e-3, 0.03, 0.1, 0.05, 2e-3


def _chain() -> Case:
    """Input shaft held in rotation at z = 0 (engine, speed mode), pinion at mid-span;
    output shaft with the wheel at mid-span and a load inertia on its far end face;
    a stiff bearing (1e13 N/m, 1e10 N·m/rad) at each gear's station keeps the gears
    from moving sideways, so that the mesh deflection is r_b,p θ_p + r_b,w θ_w."""
    an = math.radians(20)
    a_w, _ = working_centre_distance(GearGeometry(Z1, MODULE, an, 0.0, 0.0), GearGeometry(Z2, MODULE, an, 0.0, 0.0))
    sec = (ShaftSection(L_CHAIN, D_CHAIN),)
    shafts = (Shaft("input", (0.0, 0.0), 0.0, sec, STEEL), Shaft("output", (a_w, 0.0), 0.0, sec, STEEL))
    gears = (Gear("pinion", "input", Z_GEAR, Z1, MODULE, WIDTH, an, 0.0, "spur", 0.0, "fixed", STEEL,
                  *disc(Z1, MODULE, WIDTH, D_CHAIN)),
             Gear("wheel", "output", Z_GEAR, Z2, MODULE, WIDTH, an, 0.0, "spur", 0.0, "fixed", STEEL,
                  *disc(Z2, MODULE, WIDTH, D_CHAIN)))
    mesh = GearMesh("pair", "pinion", "wheel", 1e-4, stiffness="castigliano", damping_ratio=0.05, time_varying=False)
    bearings = tuple(Bearing(f"{s}_b", s, Z_GEAR, 1e13, 1e13, 1e10) for s in ("input", "output"))
    man = Manoeuvre(EngineExcitation("input", "speed", 100.0, 2.0, 0.0), LoadTorque("output", 0.0, 0.0, inertia=J_LOAD),
                    (), ())
    return Case("chain", "geared torsion chain", Gearbox((STEEL,), shafts, gears, (mesh,), bearings), man,
                SolverSettings(0.01, 1e-5, 1e-4))


def chain_hz(k_mesh: float, seat: float, n: int = 2) -> np.ndarray:
    """Torsion frequencies [Hz] of the 1D chain, each gear on the mean twist of its
    seat [z_g ± seat/2] and its torque spread evenly over the seat (``seat`` = 0:
    the gear on the point z_g, evaluated as a 1e-6 m seat: 2e-6 from the point's
    own frequency equation).

    Per shaft, θ = A cos βz + B sin βz on [0, a] and [b, L], and on the seat [a, b]
    the same plus −q/(ρ J_p ω²) (G J_p θ'' + ρ J_p ω² θ = −q, q the gear's torque
    per unit length); β = ω/c. Conditions: θ(0) = 0 (input, held) or θ'(0) = 0
    (output, free); θ, θ' continuous at a and b; θ'(L) = 0 (input) or
    G J_p θ'(L) = J_L ω² θ(L) (load disc); the gear angle θ_g = (1/(b − a))∫_a^b θ dz;
    the gear −J_g ω² θ_g = −q (b − a) − k r_b,s (r_b,p θ_g,p + r_b,w θ_g,w) (mesh k along
    the line of action, base radii r_b). 16 unknowns, 16 linear equations: the
    frequencies are the zeros of its determinant. Without the seat's hub stiffening
    it bounds the 3D model from above (a plane-section subspace of it); the point
    gear is the seed's lumped chain, k = G J_p / ℓ between gear centres.
    """
    jp = math.pi * D_CHAIN ** 4 / 32
    GJ, c = G * jp, math.sqrt(G / RHO)
    an = math.radians(20)
    rb = [MODULE * z / 2 * math.cos(an) for z in (Z1, Z2)]
    jg = [disc(z, MODULE, WIDTH, D_CHAIN)[1] for z in (Z1, Z2)]
    seat = max(seat, 1e-6)
    a, b = Z_GEAR - seat / 2, Z_GEAR + seat / 2

    def matrix(w):
        beta = w / c
        cs = lambda z: (math.cos(beta * z), math.sin(beta * z))  # noqa: E731
        dcs = lambda z: (-beta * math.sin(beta * z), beta * math.cos(beta * z))  # noqa: E731
        pq = -1.0 / (GJ * beta ** 2)
        m = np.zeros((16, 16))
        for s in range(2):
            o = 8 * s  # columns A1 B1 A2 B2 A3 B3 q θ_g of shaft s; rows alike
            m[o, o + (0 if s == 0 else 1)] = 1.0  # θ(0) = 0, or θ'(0) ∝ B1 = 0
            for row, z, left, right, sign in ((o + 1, a, 0, 2, -1.0), (o + 3, b, 2, 4, 1.0)):
                (C, S), (dC, dS) = cs(z), dcs(z)
                m[row, [o + left, o + left + 1, o + right, o + right + 1]] = [C, S, -C, -S]
                m[row + 1, [o + left, o + left + 1, o + right, o + right + 1]] = [dC, dS, -dC, -dS]
                m[row, o + 6] = sign * pq
            (C, S), (dC, dS) = cs(L_CHAIN), dcs(L_CHAIN)
            if s == 0:
                m[o + 5, [o + 4, o + 5]] = [dC, dS]
            else:
                m[o + 5, [o + 4, o + 5]] = [GJ * dC - J_LOAD * w * w * C, GJ * dS - J_LOAD * w * w * S]
            (Ca, Sa), (Cb, Sb) = cs(a), cs(b)
            m[o + 6, [o + 2, o + 3, o + 6, o + 7]] = [(Sb - Sa) / (beta * (b - a)), -(Cb - Ca) / (beta * (b - a)),
                                                      pq, -1.0]
            m[o + 7, o + 7] = -jg[s] * w * w
            m[o + 7, o + 6] = b - a
            for t in range(2):
                m[o + 7, 8 * t + 7] += k_mesh * rb[s] * rb[t]
        return m

    def det(w):
        m = matrix(w)
        return np.linalg.det(m / np.abs(m).max(axis=1, keepdims=True))

    grid = np.linspace(2 * math.pi * 100.0, 2 * math.pi * 4000.0, 4000)
    vals = [det(w) for w in grid]
    roots = [brentq(det, grid[i], grid[i + 1]) for i in range(grid.size - 1) if vals[i] * vals[i + 1] < 0]
    return np.array(roots[:n]) / (2 * math.pi)


def test_geared_chain_between_its_1d_bounds(tmp_path):
    """Gears as RBE3 over their seats (face width 20 mm): measured modes 1 / 2 at
    h = 15 / 10 mm 1003.84 / 1002.57 Hz and 2750.63 / 2747.35 Hz (7.5 mm: 1002.10,
    2746.23): −0.22 / −0.34 % below the 1D seat model (1006.01, 2755.56 Hz) — a
    traction on the surface reaches the core later than plane sections do — and
    +3.0 / +2.9 % above the point gears (974.57, 2678.76 Hz; the equivalent model
    gives 974.40 Hz). Ring ties: 950.7 / 935.5 / 925.7 Hz at 15 / 10 / 7.5 mm
    (−2.4 / −4.0 / −5.0 % from the point gears, falling with h); RBE2 over the seats
    (rigid hubs bonded to the shaft): 1069.5 / 1063.8 / 1061.2 Hz, +9 % above the
    point gears, converging slowly (the edge of a rigid bonded sleeve)."""
    case = _chain()
    k = loaded_meshes(case, get_builder("equivalent").build(case))["pair"]
    point, seat = chain_hz(k, 0.0), chain_hz(k, WIDTH)
    assert np.all(seat > point * 1.02)
    got = {}
    for h in (D_CHAIN / 2, D_CHAIN / 3):
        modes = system_modes(case, ModalBuilder(mesh_size=h, cache_dir=tmp_path), n=40)
        got[h] = np.array([m.hz for m in modes if m.kind == "torsion"][:2])
        assert np.all(got[h] < seat * (1 + 1e-3)) and np.all(got[h] > seat * (1 - 1e-2)), (h, got[h] / seat - 1)
    np.testing.assert_allclose(got[D_CHAIN / 3], got[D_CHAIN / 2], rtol=3e-3)  # measured 1.3e-3, 1.2e-3
