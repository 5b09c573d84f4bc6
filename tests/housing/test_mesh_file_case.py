"""``[housing] kind = "mesh_file"`` in the case file: the box housing of
tests/housing/test_box_case.py written as a Gmsh file (flexgear.housing.mesh.
write_housing_msh: the same mesh, with a physical group per seat and mount and
``outer``) and read back through the case. The housing is then the same finite-element
model, so its reduced matrices, modes and a run's forces and radiated power must be
the box's to round-off; and the loader must refuse a missing file or node set before
anything runs."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gmsh")
pytest.importorskip("meshio")

from flexgear.errors import CaseError  # noqa: E402
from flexgear.housing.from_case import box_housing_from_case  # noqa: E402
from flexgear.housing.mesh import write_housing_msh  # noqa: E402
from flexgear.model.case import loads_case  # noqa: E402
from test_box_case import _text  # noqa: E402  (tests/housing/test_box_case.py)

_BOX_KEYS = ('size_mm = [200.0, 120.0, 120.0]\n', 'wall_thickness_mm = 5.0\n', 'mesh_size_mm = 25.0\n')


def _mesh_file_text(path, surface=True, seats="") -> str:
    """The box case with its [housing] a mesh file: the box's keys out, the file in;
    the mounts' feet become their node sets (named like the mounts)."""
    text = _text().replace('kind = "box"', f'kind = "mesh_file"\nmesh_file = "{path}"\nmesh_unit_mm = 1000.0'
                           + ('\nsurface_set = "outer"' if surface else "") + seats)
    for key in _BOX_KEYS:
        text = text.replace(key, "")
    text = text.replace('centre_mm = [37.5, 0.0, 50.0]\n', "")
    for key in ('wall = "y-"\n', 'pad_mm = [40.0, 60.0]\n'):
        text = text.replace(key, "")
    return text


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """(box case, mesh-file case): the same housing two ways."""
    box_case = loads_case(_text())
    path = write_housing_msh(box_case.housing.box, tmp_path_factory.mktemp("msh") / "pair_box.msh",
                             box_case.housing.mesh_size)
    return box_case, loads_case(_mesh_file_text(path.as_posix()))


def test_the_mesh_file_housing_is_the_box(pair):
    """Same mesh, same seats and mounts: the reduced mass and stiffness match the
    box's (the node numbering may differ, the reduced coordinates do not: interface
    masters then fixed-interface modes up to sign). Compared through invariants of the
    reduced model: the mounted eigenfrequencies, the interface points and the
    radiating area. Measured: frequencies 3.2e-12 relative, area equal."""
    from scipy.linalg import eigh
    box_case, file_case = pair
    assert file_case.housing.kind == "mesh_file" and file_case.housing.mesh_file.scale == pytest.approx(1.0)
    a = box_housing_from_case(box_case, cache_dir=None)
    b = box_housing_from_case(file_case, cache_dir=None)
    assert a.n == b.n
    for name in a.interfaces:
        np.testing.assert_allclose(b.points[name], a.points[name], rtol=0, atol=1e-12)
    assert float(np.sum(b.areas)) == pytest.approx(float(np.sum(a.areas)), rel=1e-12)
    fa = np.sqrt(np.abs(eigh(a.matrices()[1], a.matrices()[0], eigvals_only=True)))
    fb = np.sqrt(np.abs(eigh(b.matrices()[1], b.matrices()[0], eigvals_only=True)))
    np.testing.assert_allclose(fb, fa, rtol=1e-10)


def test_a_run_on_the_mesh_file_matches_the_box(pair):
    """Equivalent model, 0–30 ms: bearing forces and ERP of the two cases agree to
    round-off (measured 3.0e-11 of the largest bearing force, ERP 1.4e-12 of its peak)."""
    from flexgear.builders.registry import get_builder
    from flexgear.simulation.runner import run
    box_case = pair[0]
    results = [run(get_builder("equivalent").build(case), case.solver, end_time=0.03, progress=False)
               for case in pair]
    ra, rb = results
    names = [b.name for b in box_case.gearbox.bearings]
    scale = max(float(np.max(np.abs(ra.channel(f"bearing/{n}/{x}")))) for n in names for x in "xyz")
    for n in names:
        for x in "xyz":
            np.testing.assert_allclose(rb.channel(f"bearing/{n}/{x}"), ra.channel(f"bearing/{n}/{x}"),
                                       rtol=0, atol=1e-9 * scale)
    erp_a, erp_b = ra.channel("housing/erp"), rb.channel("housing/erp")
    np.testing.assert_allclose(erp_b, erp_a, rtol=0, atol=1e-10 * float(np.max(erp_a)))


def test_without_a_surface_set_the_whole_boundary_radiates(pair, tmp_path):
    """No ``surface_set``: every boundary face but the seats' and mounts' radiates —
    the box's inner (cavity) faces too, so the area is the outer surface's plus the
    cavity's, less the interfaces (bores and pads). Measured: −1.9 % against
    2 (L_x L_y + L_y L_z + L_z L_x) of the outer box plus the same of the (L − 2t)
    cavity; with ``surface_set = "outer"`` −2.4 % against the outer box's alone."""
    box_case = pair[0]
    path = write_housing_msh(box_case.housing.box, tmp_path / "b.msh", box_case.housing.mesh_size)
    case = loads_case(_mesh_file_text(path.as_posix(), surface=False))
    r = box_housing_from_case(case, cache_dir=None)
    L, t = np.array([0.2, 0.12, 0.12]), 0.005
    outer = 2 * (L[0] * L[1] + L[1] * L[2] + L[2] * L[0])
    Li = L - 2 * t
    inner = 2 * (Li[0] * Li[1] + Li[1] * Li[2] + Li[2] * Li[0])
    area = float(np.sum(r.areas))
    assert area == pytest.approx(outer + inner, rel=0.05)
    outer_only = float(np.sum(box_housing_from_case(pair[1], cache_dir=None).areas))  # surface_set = "outer"
    assert outer_only == pytest.approx(outer, rel=0.05) and area > 1.5 * outer_only


@pytest.mark.parametrize("make, field, reason", [
    (lambda p: _mesh_file_text("/nonexistent/h.msh"), "housing.mesh_file", "cannot use"),
    (lambda p: _mesh_file_text(p, seats='\nseats = { input_0 = "no_such_set" }'), "housing.mesh_file",
     "no_such_set"),
    (lambda p: _mesh_file_text(p, seats='\nseats = { nobody = "input_0" }'), "housing.seats.nobody",
     "not a bearing on the housing"),
    (lambda p: _mesh_file_text(p).replace('mesh_unit_mm = 1000.0', 'mesh_unit_mm = 1000.0\nsize_mm = [1.0, 1.0, 1.0]'),
     "housing.size_mm", "not a key"),
])
def test_bad_mesh_file_housings_are_refused_at_load(pair, tmp_path, make, field, reason):
    box_case = pair[0]
    path = write_housing_msh(box_case.housing.box, tmp_path / "c.msh", box_case.housing.mesh_size)
    with pytest.raises(CaseError) as err:
        loads_case(make(path.as_posix()))
    assert err.value.field == field and reason in str(err.value)


def test_the_shipped_example_mesh_is_the_box(pair):
    """meshes/pair_box_housing.msh, the example imported housing: the box of
    tests/housing/test_box_case.py written by write_housing_msh (gmsh 4.15.2, 25 mm
    elements, coordinates in m). Read through the case, its mounted modes are the box's
    (measured equal to 3e-12 with the gmsh that wrote it; a newer gmsh may mesh the
    box a little differently: within 1 %)."""
    from pathlib import Path
    from scipy.linalg import eigh
    shipped = Path(__file__).resolve().parents[2] / "meshes" / "pair_box_housing.msh"
    case = loads_case(_mesh_file_text(shipped.as_posix()))
    a = box_housing_from_case(pair[0], cache_dir=None)
    b = box_housing_from_case(case, cache_dir=None)
    fa = np.sqrt(np.abs(eigh(*a.matrices()[1::-1], eigvals_only=True)))[:12]
    fb = np.sqrt(np.abs(eigh(*b.matrices()[1::-1], eigvals_only=True)))[:12]
    np.testing.assert_allclose(fb, fa, rtol=1e-2)
