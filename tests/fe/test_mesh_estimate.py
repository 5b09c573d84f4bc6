"""Size estimate of a Tet10 shaft mesh before meshing (fe/shaft_mesh.py
estimate_mesh, scale_problem) and the modal builders' check (builders/modal.py
ModalBuilder.check, builders/ffrf.py FfrfBuilder.check).

The estimate is checked against real gmsh meshes (it must be within the factor
its docstring states); the check must refuse absurd geometry — a 0.01 mm shaft
(57 million DOF), a 1e308 m diameter, a shaft 1e12 times too long — as a CaseError
naming the shaft, before anything is meshed, and let the shipped cases through
with a wide margin.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from flexgear.builders.ffrf import FfrfBuilder
from flexgear.builders.modal import (DEFAULT_MAX_MESH_DOF, MAX_MESH_DOF_ENV, ModalBuilder, ModalShafts,
                                     resolve_max_mesh_dof)
from flexgear.errors import CaseError
from flexgear.fe import shaft_mesh
from flexgear.fe.shaft_mesh import MESHABLE_LENGTH, estimate_mesh, scale_problem
from flexgear.model.case import load_case
from flexgear.model.gearbox import Material, Shaft, ShaftSection

CASES = Path(__file__).resolve().parents[2] / "cases"
STEEL = Material("steel", youngs_modulus=210e9, poisson_ratio=0.3, density=7850.0)


def uniform(d=0.04, L=0.4, inner=0.0):
    return Shaft("u", (0.0, 0.0), 0.0, (ShaftSection(L, d, inner),), STEEL)


def stepped():
    secs = (ShaftSection(0.08, 0.030), ShaftSection(0.20, 0.045), ShaftSection(0.12, 0.035, 0.015))
    return Shaft("st", (0.05, -0.02), 0.1, secs, STEEL)


@pytest.fixture(scope="module")
def uniform_case():
    return load_case(CASES / "uniform_shaft.toml")


def with_section(case, **changes):
    """The case with its one shaft's section changed (bypassing the case loader's
    plausibility limits, as a script building a Case would)."""
    shaft = case.gearbox.shafts[0]
    s = replace(shaft, sections=(replace(shaft.sections[0], **changes),))
    return replace(case, gearbox=replace(case.gearbox, shafts=(s,)))


@pytest.fixture
def no_gmsh(monkeypatch):
    """Fail the test if anything is meshed."""
    def refuse(*a, **k):
        raise AssertionError("gmsh was called")

    monkeypatch.setattr(shaft_mesh, "_run_gmsh", refuse)


# --------------------------------------------------------------------------- #
# estimate against real meshes
# --------------------------------------------------------------------------- #
def _six_speed_input():
    case = load_case(CASES / "six_speed_transaxle.toml")
    shaft = case.gearbox.shafts[0]
    return shaft, {f"s{i}": z for i, z in enumerate(ModalShafts(cache_dir=None).rings(case, shaft))}


@pytest.mark.parametrize("which", ["uniform", "hollow", "stepped", "six-speed-input"])
def test_estimate_within_stated_factor_of_real_meshes(which):
    """Measured estimate / actual: uniform 40 × 400 mm at h = 10 mm 0.979 (5632
    nodes), 40/20 mm tube 1.003 (6347), stepped shaft at its default h = 7.5 mm
    1.028 (11096), the six-speed input shaft with its 9 rings at its default
    6.25 mm 0.971 (13129). The docstring states 0.93 … 1.12 for h <= d/2."""
    pytest.importorskip("gmsh")
    shaft, stations, h = {
        "uniform": (uniform(), {"a": 0.05, "b": 0.2, "c": 0.35}, 0.01),
        "hollow": (uniform(inner=0.02), {"a": 0.05, "b": 0.2, "c": 0.35}, 0.01),
        "stepped": (stepped(), {"a": 0.15, "b": 0.3}, None),
        "six-speed-input": _six_speed_input() + (None,),
    }[which]
    est = estimate_mesh(shaft, stations, h)
    mesh = shaft_mesh.mesh_shaft(shaft, stations, h)
    ratio = est.n_nodes / mesh.n_nodes
    assert 0.93 <= ratio <= 1.12, ratio
    assert est.n_dofs == 3 * est.n_nodes
    assert est.mesh_size == (h if h is not None else shaft_mesh.default_mesh_size(shaft))


def test_estimate_scales_as_the_volume_over_h_cubed():
    """Halving h multiplies the volume term by 8, the surface term by 4: the ratio
    goes to 8 as h falls (7.07 at h = 2.5 → 1.25 mm on the 40 × 400 mm shaft)."""
    coarse, fine = estimate_mesh(uniform(), None, 0.0025), estimate_mesh(uniform(), None, 0.00125)
    assert 6.9 < fine.n_nodes / coarse.n_nodes < 8.0
    assert fine.memory_bytes / coarse.memory_bytes == pytest.approx((fine.n_dofs / coarse.n_dofs) ** 1.25)
    # the documented memory law, 24 kB/DOF · (n_dof / 1e5)^0.25: 2.15 GiB at 96.9k DOF,
    # 4.7 GiB at 180k (measured peaks 1.94 and 5.16 GiB)
    est = estimate_mesh(uniform(), None, 0.0045)
    assert est.memory_bytes / est.n_dofs == pytest.approx(24e3 * (est.n_dofs / 1e5) ** 0.25)


@pytest.mark.parametrize("d, L", [(1e-5, 0.4), (1e308, 0.4), (0.04, 4e11), (1e308, 1e308)])
def test_estimate_never_overflows(d, L):
    est = estimate_mesh(uniform(d=d, L=L), None, None if d < 1e300 else 1.0)
    assert est.n_nodes > 0 and not math.isnan(est.n_nodes) and not math.isnan(est.memory_bytes)


# --------------------------------------------------------------------------- #
# what gmsh can mesh
# --------------------------------------------------------------------------- #
def test_scale_problem():
    lo, hi = MESHABLE_LENGTH
    assert scale_problem(uniform()) is None and scale_problem(stepped(), 0.005) is None
    assert scale_problem(uniform(d=1e308))[0] == "sections"
    assert scale_problem(uniform(L=4e11))[0] == "sections"
    assert scale_problem(uniform(d=0.04, inner=0.04 - 1e-7))[0] == "sections"  # 50 nm wall
    assert scale_problem(uniform(), 0.1 * lo)[0] == "mesh_size"
    assert scale_problem(uniform(), math.inf)[0] == "mesh_size"
    assert scale_problem(replace(uniform(), position=(2 * hi, 0.0)))[0] == "position"
    assert scale_problem(replace(uniform(), start=-2 * hi))[0] == "start"
    assert "1e-06 … 10000 m" in scale_problem(uniform(d=1e308))[1]


def test_mesh_shaft_refuses_what_gmsh_cannot_mesh(no_gmsh):
    with pytest.raises(ValueError, match="outer diameter 1e\\+308 m"):
        shaft_mesh.mesh_shaft(uniform(d=1e308), {"a": 0.1})


# --------------------------------------------------------------------------- #
# ModalBuilder.check / FfrfBuilder.check
# --------------------------------------------------------------------------- #
def test_shipped_cases_pass_with_margin(no_gmsh):
    """Every shaft of every shipped case is estimated at most 38.3k DOF (the
    six-speed input shaft; its real mesh has 39.4k): 7.8× below the default limit."""
    worst = 0.0
    rings = ModalShafts(cache_dir=None)
    for path in sorted(p for p in CASES.glob("*.toml") if not p.name.endswith("_study.toml")):
        case = load_case(path)
        ModalBuilder().check(case)
        FfrfBuilder().check(case)
        for shaft in case.gearbox.shafts:
            st = {f"s{i}": z for i, z in enumerate(rings.rings(case, shaft))}
            worst = max(worst, estimate_mesh(shaft, st, case.solver.mesh_size).n_dofs)
    assert 30e3 < worst < DEFAULT_MAX_MESH_DOF / 5


@pytest.mark.parametrize("builder", [ModalBuilder, FfrfBuilder])
def test_thin_shaft_is_refused_before_meshing(uniform_case, builder, no_gmsh, monkeypatch):
    """outer_d 0.01 mm: default h = 2.5 µm, about 5.7e7 DOF (the mesher asked for
    429 GiB). CaseError naming the shaft's sections, the estimate and the memory."""
    monkeypatch.delenv(MAX_MESH_DOF_ENV, raising=False)
    case = with_section(uniform_case, outer_diameter=1e-5)
    with pytest.raises(CaseError) as err:
        builder().check(case)
    e = err.value
    assert e.field == "shaft[0] (shaft).sections" and e.file.endswith("uniform_shaft.toml")
    assert "57,0" in e.reason or "56,9" in e.reason  # ≈ 5.7e7 DOF
    assert "GiB" in e.reason and MAX_MESH_DOF_ENV in e.reason and "max_mesh_dof" in e.reason
    with pytest.raises(CaseError):
        builder(cache_dir=None).build(case)  # build checks first: nothing meshed


def test_absurd_geometry_is_refused_naming_the_shaft(uniform_case, no_gmsh):
    for changes, needle in (({"outer_diameter": 1e308}, "outer diameter"),
                            ({"length": 0.4e12}, "length"),
                            ({"outer_diameter": math.inf}, "outer diameter")):
        with pytest.raises(CaseError, match=needle) as err:
            ModalBuilder().check(with_section(uniform_case, **changes))
        assert err.value.field == "shaft[0] (shaft).sections"


def test_long_thin_shaft_is_refused(uniform_case, no_gmsh):
    """d 40 mm, 40 m long (still meshable lengths): 1.43 million DOF at h = 10 mm."""
    with pytest.raises(CaseError, match="DOF") as err:
        ModalBuilder().check(with_section(uniform_case, length=40.0))
    assert err.value.field == "shaft[0] (shaft).sections"


def test_small_solver_mesh_size_names_the_solver_field(uniform_case, no_gmsh):
    case = replace(uniform_case, solver=replace(uniform_case.solver, mesh_size=0.5e-3))
    with pytest.raises(CaseError, match="shaft\\[0\\] \\(shaft\\)") as err:
        ModalBuilder().check(case)
    assert err.value.field == "solver.mesh_size_mm"
    assert "0.5 mm (solver.mesh_size_mm)" in err.value.reason


def test_limit_overrides(uniform_case, no_gmsh, monkeypatch):
    """The uniform shaft is estimated at 16.6k DOF (real: 16.8k)."""
    monkeypatch.delenv(MAX_MESH_DOF_ENV, raising=False)
    ModalBuilder().check(uniform_case)
    with pytest.raises(CaseError, match="above the limit of 10,000 DOF"):
        ModalBuilder(max_mesh_dof=10_000).check(uniform_case)
    ModalBuilder(max_mesh_dof=17_000).check(uniform_case)
    monkeypatch.setenv(MAX_MESH_DOF_ENV, "10000")
    with pytest.raises(CaseError):
        ModalBuilder().check(uniform_case)
    ModalBuilder(max_mesh_dof=20_000).check(uniform_case)  # the argument wins
    long = with_section(uniform_case, length=4.0)  # 145k DOF
    monkeypatch.setenv(MAX_MESH_DOF_ENV, "2e5")
    ModalBuilder().check(long)
    monkeypatch.setenv(MAX_MESH_DOF_ENV, "lots")
    with pytest.raises(ValueError, match=MAX_MESH_DOF_ENV):
        ModalBuilder().check(uniform_case)
    monkeypatch.delenv(MAX_MESH_DOF_ENV)
    assert resolve_max_mesh_dof() == DEFAULT_MAX_MESH_DOF == 300_000
    for bad in (0, -5, 1.5, math.inf):
        with pytest.raises(ValueError, match="max_mesh_dof"):
            ModalBuilder(max_mesh_dof=bad)


def test_lumped_checks_still_come_first(no_gmsh):
    """check() calls LumpedBuilder.check first: a bearing clearance on a support other
    than ground is a CaseError (builders/assembly.check_supported)."""
    case = load_case(CASES / "three_speed_gearbox.toml")
    b0 = case.gearbox.bearings[0]
    loose = replace(case, gearbox=replace(case.gearbox, bearings=(replace(b0, radial_clearance=1e-5, support="frame"),)
                                          + case.gearbox.bearings[1:]))
    with pytest.raises(CaseError, match="clearance") as err:
        ModalBuilder().check(loose)
    assert err.value.field.startswith("bearing[0]")
