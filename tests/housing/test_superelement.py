"""The Craig-Bampton housing as a ReducedHousing (flexgear/housing/superelement.py):
its interfaces, its radiating surface, and ERP of a rigid translation against the
closed form ρ c A_⊥ v² (Fritze, Marburg & Hardtke 2009; the housing moves as a rigid
body when all its masters translate together and the modal coordinates are zero:
tests/housing/test_reduction.py)."""
import numpy as np
import pytest

pytest.importorskip("gmsh")

from flexgear.builders.parts.housing_support import RHO_C_AIR  # noqa: E402
from flexgear.builders.parts.supports import GROUND  # noqa: E402
from flexgear.housing.geometry import Boss, BoxHousing, Foot  # noqa: E402
from flexgear.housing.mesh import mesh_housing  # noqa: E402
from flexgear.housing.reduction import reduce_housing  # noqa: E402
from flexgear.housing.superelement import fe_housing  # noqa: E402

from housing_fixtures import STEEL  # noqa: E402

LX, LY, LZ = 0.2, 0.16, 0.12


@pytest.fixture(scope="module")
def reduced():
    """A box with flush bores on the z walls (no protrusion) and two feet on y−: the
    outer faces normal to x are two whole Ly × Lz rectangles."""
    h = BoxHousing((LX, LY, LZ), 0.006, STEEL,
                   (Boss("a", "z-", (0.0, 0.01), 0.04, 0.07, 0.02), Boss("b", "z+", (0.0, 0.01), 0.04, 0.07, 0.02)),
                   (Foot("f1", "y-", (-0.06, 0.0), (0.05, 0.08), 0.01), Foot("f2", "y-", (0.06, 0.0), (0.05, 0.08), 0.01)))
    mesh = mesh_housing(h, 0.03)
    basis, shapes = reduce_housing(mesh, STEEL, max_modes=6, return_shapes=True)
    k6 = np.diag([1e8] * 3 + [1e5] * 3)
    return h, fe_housing(mesh, basis, shapes, mounts={"f1": (k6, 0.0 * k6), "f2": (k6, 0.0 * k6)})


def test_interfaces_are_the_masters(reduced):
    h, r = reduced
    assert set(r.interfaces) == {"a", "b", "f1", "f2"}
    assert r.mass.shape == (4 * 6 + 6, 4 * 6 + 6)
    for name, S in r.interfaces.items():
        assert np.count_nonzero(S) == 6 and np.allclose(S @ S.T, np.eye(6))
    assert r.points["f1"] == pytest.approx(h.pad_centre(h.feet[0]), abs=1e-6)


def test_erp_of_a_rigid_translation(reduced):
    """Every master moving at v = 1 mm/s, modes at rest: ERP = ρ c A_⊥ v² with A_⊥ the
    outer area normal to v — along x the two Ly × Lz walls and the feet's x faces
    (2 × 0.08 × 0.01 m each), along y the two Lx × Lz walls (the pads replace their
    footprint), along z the end walls minus their bores and the feet's z faces.
    Measured: x, y to 3e-13; z +5.2e-5 (the bore circles as quadratic triangle edges
    at 30 mm elements)."""
    h, r = reduced
    v = 1e-3
    cases = ((0, 2 * LY * LZ + 2 * 2 * 0.08 * 0.01, 1e-9), (1, 2 * LX * LZ, 1e-9),
             (2, 2 * (LX * LY - np.pi * 0.02 ** 2) + 2 * 2 * 0.05 * 0.01, 2e-4))
    for axis, area, tol in cases:
        qd = np.zeros(r.n)
        for S in r.interfaces.values():
            qd += S[axis] * v
        vn = r.surface @ qd
        erp = RHO_C_AIR * np.sum(r.areas * vn ** 2)
        assert erp == pytest.approx(RHO_C_AIR * area * v ** 2, rel=tol), axis


# --------------------------------------------------------------------------- #
# the loaded pair of tests/builders/pair_case.py on a Craig-Bampton box housing
# --------------------------------------------------------------------------- #
def _pair_on_fe_housing(youngs_scale: float = 1.0):
    import dataclasses
    import sys
    from pathlib import Path

    from flexgear.builders.parts.housing_support import HousingSupport
    from flexgear.model.gearbox import Material
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "builders"))
    from pair_case import pair_case
    case = pair_case(end_time=0.06)
    a_w = case.gearbox.shaft("output").position[0]
    bearings = tuple(dataclasses.replace(b, support="housing") for b in case.gearbox.bearings)
    case = dataclasses.replace(case, gearbox=dataclasses.replace(case.gearbox, bearings=bearings))
    # a 0.20 × 0.12 × 0.14 m steel box around the pair, z from −0.02 to 0.12: every
    # bearing in a boss whose seat centre is the bearing point (depth = 2 × its
    # distance from the wall's outer face); feet on y−
    steel = Material("steel", 210e9 * youngs_scale, 0.3, 7850.0)
    cx = 0.5 * a_w
    bosses = tuple(Boss(b.name, "z-" if b.z_position < 0.05 else "z+",
                        (case.gearbox.shaft(b.shaft).position[0], 0.0), 0.04, 0.06,
                        2 * (b.z_position + 0.02) if b.z_position < 0.05 else 2 * (0.12 - b.z_position))
                   for b in bearings)
    feet = (Foot("left", "y-", (cx - 0.06, 0.05), (0.04, 0.06), 0.01),
            Foot("right", "y-", (cx + 0.06, 0.05), (0.04, 0.06), 0.01))
    h = BoxHousing((0.2, 0.12, 0.14), 0.006, steel, bosses, feet, centre=(cx, 0.0, 0.05))
    mesh = mesh_housing(h, 0.025)
    basis, shapes = reduce_housing(mesh, steel, max_modes=12, return_shapes=True)
    k6 = np.diag([1e9] * 3 + [1e6] * 3)
    reduced = fe_housing(mesh, basis, shapes, mounts={"left": (k6, 1e-4 * k6), "right": (k6, 1e-4 * k6)})
    return case, HousingSupport(reduced)


def _run(case, supports):
    from flexgear.builders.equivalent import EquivalentBuilder
    from flexgear.simulation.runner import run
    return run(EquivalentBuilder(supports=supports).build(case), case.solver, progress=False).window(0.05, 0.06)


def test_bearing_forces_on_the_fe_housing_balance_its_mounts():
    """Quasi-static (50–60 ms, after the start-up): the bearings' forces on the housing
    sum to the mounts' forces on the ground (Newton on the housing: its inertia force
    is small once the start-up has decayed). Measured: 7.6e-7 of the largest bearing
    force."""
    case, support = _pair_on_fe_housing()
    r = _run(case, {"housing": support})
    for axis in "xyz":
        bearings = sum(np.mean(r.channel(f"bearing/{b.name}/{axis}")) for b in case.gearbox.bearings)
        mounts = sum(np.mean(r.channel(f"housing/mount/{m}/{axis}")) for m in ("left", "right"))
        scale = max(abs(np.mean(r.channel(f"bearing/{b.name}/{a}"))) for b in case.gearbox.bearings for a in "xyz")
        assert abs(bearings - mounts) <= 1e-5 * scale, axis


def test_a_stiff_fe_housing_gives_the_rigid_ground_results():
    """E × 1000 for the housing and mounts of 1e9 N/m: the mean mesh normal force and
    bearing forces equal the grounded model's within 0.5 % (the target; measured
    9e-5 and 1.2e-4: the bearings on a support get stations of their own), and the
    bearing force is the statics of the spur pair, F_n cos α / 2 per bearing."""
    import math
    case, support = _pair_on_fe_housing(1e3)
    on_housing = _run(case, {"housing": support})
    grounded = _run(case, {"housing": GROUND})
    fn = np.mean(on_housing.channel("mesh/pair/normal"))
    assert fn == pytest.approx(np.mean(grounded.channel("mesh/pair/normal")), rel=5e-3)
    for b in case.gearbox.bearings:
        f = np.mean(on_housing.channel(f"bearing/{b.name}/y"))
        assert f == pytest.approx(np.mean(grounded.channel(f"bearing/{b.name}/y")), rel=5e-3)
        assert abs(f) == pytest.approx(fn * math.cos(math.radians(20.0)) / 2, rel=1e-4)  # measured 1.3e-6
