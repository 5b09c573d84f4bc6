"""cases/six_speed_transaxle_housing.toml: the six-speed transaxle of
cases/six_speed_transaxle.toml on a finite-element box housing. Its gearbox, load and
solver data must stay those of the base case (the file is a copy plus ``[housing]``
and the housing's material), and the housing the header describes must be the one
the loader builds: the box encloses every gear's tip circle, each boss sits at its
bearing, the bores keep a wall-thickness ligament, and the mesh stays below the
loader's limit."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from flexgear.model.case import load_case

CASES = Path(__file__).resolve().parents[2] / "cases"


@pytest.fixture(scope="module")
def cases():
    return load_case(CASES / "six_speed_transaxle.toml"), load_case(CASES / "six_speed_transaxle_housing.toml")


def test_the_gearbox_is_the_base_case_s(cases):
    base, housed = cases
    gb, gh = base.gearbox, housed.gearbox
    on_housing = {b.name for b in gh.bearings if b.support == "housing"}
    assert on_housing == set(housed.housing.bearings)
    assert on_housing == {b.name for b in gb.bearings} - {"diff_right"}
    bearings = tuple(dataclasses.replace(b, support="ground") for b in gh.bearings)
    materials = tuple(m for m in gh.materials if m.name != "aluminium")
    assert dataclasses.replace(gh, bearings=bearings, materials=materials) == gb
    for field in ("engine", "load", "drags", "shifts", "solver"):
        if hasattr(base, field):
            assert getattr(housed, field) == getattr(base, field), field


def test_the_box_encloses_the_gears_and_seats_the_bearings(cases):
    _, housed = cases
    gb, box = housed.gearbox, housed.housing.box
    lo = np.subtract(box.centre, 0.5 * np.asarray(box.size)) + box.wall_thickness  # the cavity
    hi = np.add(box.centre, 0.5 * np.asarray(box.size)) - box.wall_thickness
    for g in gb.gears:
        x, y = gb.shaft(g.shaft).position
        r = g.geometry.tip_radius
        assert lo[0] < x - r and x + r < hi[0] and lo[1] < y - r and y + r < hi[1], g.name
        assert lo[2] <= g.z_position <= hi[2]
    for boss in box.bosses:
        bearing = next(b for b in gb.bearings if b.name == boss.name)
        shaft = gb.shaft(bearing.shaft)
        np.testing.assert_allclose(box.seat_centre(boss), [*shaft.position, bearing.z_position], atol=1e-12)
        assert boss.bore_diameter == pytest.approx(1.7 * shaft.section_at(bearing.z_position).outer_diameter)
    for j, b in enumerate(box.bosses):
        for a in box.bosses[:j]:
            if a.wall == b.wall:
                ligament = math.dist(a.centre, b.centre) - 0.5 * (a.bore_diameter + b.bore_diameter)
                assert ligament >= box.wall_thickness, (a.name, b.name)


def test_the_mesh_estimate_is_below_the_limit(cases):
    from flexgear.housing.mesh import estimate_housing_mesh
    from flexgear.model.housing_box import MAX_DOFS

    _, housed = cases
    est = estimate_housing_mesh(housed.housing.box, housed.housing.mesh_size)
    assert 1e5 < est.n_dofs < MAX_DOFS
