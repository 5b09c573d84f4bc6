"""Tests of flexgear.housing.geometry: the parametric box housing's frames and the
validation that names the field at fault (no gmsh)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flexgear.housing.geometry import Boss, BoxHousing, Foot, HousingGeometryError
from flexgear.model.gearbox import Material

from housing_fixtures import STEEL, small_housing  # noqa: E402


def test_seat_and_pad_centres_lie_where_the_walls_put_them():
    h = small_housing(centre=(1.0, 2.0, 3.0))
    a, b, c = h.bosses
    # z− outer face at z = 3 − 0.06; the bore runs from 5 mm outside to 20 mm inside
    np.testing.assert_allclose(h.seat_centre(a), [1.0, 2.01, 3.0 - 0.06 + 0.0075], rtol=0, atol=1e-15)
    np.testing.assert_allclose(h.seat_centre(b), [1.0, 2.01, 3.0 + 0.06 - 0.01], rtol=0, atol=1e-15)
    np.testing.assert_allclose(h.seat_centre(c), [1.1 - 0.003, 2.0, 3.0], rtol=0, atol=1e-15)
    f1 = h.feet[0]
    np.testing.assert_allclose(h.pad_centre(f1), [1.0 - 0.06, 2.0 - 0.08 - 0.01, 3.0], rtol=0, atol=1e-15)
    assert h.interface_names == ("a", "b", "c", "f1", "f2")
    assert h.feet[0].stiffness == (1e8,) * 3 + (1e5,) * 3 and h.feet[1].damping == (0.0,) * 6


def _with_boss(**changes) -> BoxHousing:
    h = small_housing()
    return dataclasses.replace(h, bosses=(dataclasses.replace(h.bosses[0], **changes),) + h.bosses[1:])


def _with_foot(**changes) -> BoxHousing:
    h = small_housing()
    return dataclasses.replace(h, feet=(dataclasses.replace(h.feet[0], **changes),) + h.feet[1:])


@pytest.mark.parametrize("make, field", [
    (lambda: dataclasses.replace(small_housing(), wall_thickness=0.061), "wall_thickness"),
    (lambda: dataclasses.replace(small_housing(), size=(0.2, -0.16, 0.12)), "size[1]"),
    (lambda: dataclasses.replace(small_housing(), material=Material("x", 210e9, 0.5, 7850.0)),
     "material.poisson_ratio"),
    (lambda: _with_boss(outer_diameter=0.04), "bosses[0].outer_diameter"),
    (lambda: _with_boss(depth=0.004), "bosses[0].depth"),
    (lambda: _with_boss(depth=0.115), "bosses[0].depth"),
    (lambda: _with_boss(centre=(0.07, 0.01)), "bosses[0].centre"),  # reaches into the x+ wall
    (lambda: _with_boss(wall="z"), "bosses[0].wall"),
    (lambda: _with_boss(protrusion=-0.001), "bosses[0].protrusion"),
    (lambda: _with_boss(name="f1"), "feet[0].name"),  # a foot of the same name
    (lambda: _with_foot(centre=(-0.08, 0.0)), "feet[0].centre"),  # past the box's edge
    (lambda: _with_foot(size=(0.05, 0.0)), "feet[0].size[1]"),
    (lambda: _with_foot(stiffness=(1e8, 1e8, -1.0, 0, 0, 0)), "feet[0].stiffness"),
    (lambda: _with_foot(centre=(0.04, 0.0)), "feet[1].centre"),  # overlaps f2
])
def test_invalid_geometry_names_the_field(make, field):
    with pytest.raises(HousingGeometryError) as err:
        make()
    assert err.value.field == field
    assert isinstance(err.value, ValueError) and str(err.value).startswith(field + ":")


def test_bosses_whose_bores_come_closer_than_a_wall_are_refused():
    """Bosses on one wall may overlap (the solid fuses them); their bores keep a
    ligament of at least the wall thickness (6 mm)."""
    h = small_housing()
    near = Boss("d", "z-", (0.0, -0.035), 0.05, 0.07, 0.02)  # 45 mm apart, bore radii 20 + 25 mm: no ligament
    with pytest.raises(HousingGeometryError, match="bore of boss 'a'") as err:
        dataclasses.replace(h, bosses=h.bosses + (near,))
    assert err.value.field == "bosses[3].centre"
    thin = Boss("d", "z-", (0.0, -0.035), 0.0381, 0.06, 0.02)  # ligament 45 − 20 − 19.05 = 5.95 mm < 6 mm
    with pytest.raises(HousingGeometryError, match="ligament"):
        dataclasses.replace(h, bosses=h.bosses + (thin,))
    fused = Boss("d", "z-", (0.0, -0.035), 0.02, 0.035, 0.02)  # outer circles overlap (52.5 > 45 mm), ligament 15 mm
    assert dataclasses.replace(h, bosses=h.bosses + (fused,)).bosses[-1].name == "d"
    deep = dataclasses.replace(h.bosses[1], depth=0.1)  # meets boss a (20 mm) from z+: 0.1 + 0.02 >= 0.12
    with pytest.raises(HousingGeometryError, match="opposite wall") as err:
        dataclasses.replace(h, bosses=(h.bosses[0], deep, h.bosses[2]))
    assert err.value.field == "bosses[1].depth"
    side = Boss("d", "x-", (0.01, -0.03), 0.02, 0.04, 0.07)  # reaches 70 mm in from x−, into boss a's box
    with pytest.raises(HousingGeometryError, match="too close"):
        dataclasses.replace(h, bosses=h.bosses + (side,))


def test_a_foot_over_a_bore_is_refused():
    h = BoxHousing((0.2, 0.16, 0.12), 0.006, STEEL, (Boss("s", "y-", (0.0, 0.0), 0.02, 0.04, 0.006),),
                   (Foot("f", "y-", (0.04, 0.0), (0.03, 0.03), 0.01),))  # foot edge at x = 25 mm > R = 20 mm
    assert h.feet[0].name == "f"
    with pytest.raises(HousingGeometryError, match="covers boss 's'") as err:
        dataclasses.replace(h, feet=(Foot("f", "y-", (0.03, 0.0), (0.03, 0.03), 0.01),))  # edge at 15 mm
    assert err.value.field == "feet[0].centre"
