"""The housing's own modes (flexgear/analysis/housing_modes.py) and their section in
``flexgear modes``.

Closed forms: a rigid body on springs (J. P. Den Hartog, *Mechanical Vibrations*,
4th ed., 1956, §4.5): four mounts at (±DX, DY, ±DZ) from the centre of mass, each
with k_x, k_y, k_z. With DY = 0 every motion decouples: translations
ω² = 4 k_i / m; rotations about x: 4 k_y DZ² / I_xx, about y: 4 (k_x DZ² + k_z DX²)
/ I_yy, about z: 4 k_y DX² / I_zz (the spring elongations of a small rotation θ are
θ × r). With DY ≠ 0 the bounce along y and the rotation about y stay single, and x
couples with θ_z, z with θ_x (2-DOF, det(K − ω² M) = 0).

The box: the 200 × 120 × 120 mm steel box of tests/housing/test_box_case.py (5 mm
walls, 25 mm Tet10 elements, 14 202 DOF), its band raised to 3 kHz (cutoff 12 kHz,
38 fixed-interface modes) so that nine elastic free-free modes lie in the band,
against the unreduced Tet10 model (shift-invert Lanczos, scipy.sparse.linalg.eigsh).
"""
from __future__ import annotations

import importlib.util
import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from flexgear.analysis.housing_modes import (FREE_VTU, MOUNTED_VTU, RIGID_BODY_MODES, housing_modes,
                                             reduced_housing_modes, write_housing_mode_shapes)
from flexgear.model.case import loads_case

ROOT = Path(__file__).resolve().parents[2]
PAIR = ROOT / "cases" / "single_pair_rattle.toml"

MASS = 12.0  # kg
INERTIA = (0.05, 0.08, 0.06)  # kg·m², principal, about the centre
CENTRE = (37.7e-3, 0.0, 40e-3)  # m
DX, DZ = 0.09, 0.07  # m: mount offsets from the centre
K_MOUNT = (1e6, 2e6, 3e6)  # N/m along x, y, z


def _rigid_text(dy: float) -> str:
    mounts = "".join(f"""
[[housing.mount]]
name = "m{i}"
position_mm = [{1e3 * (CENTRE[0] + sx * DX)!r}, {1e3 * (CENTRE[1] + dy)!r}, {1e3 * (CENTRE[2] + sz * DZ)!r}]
stiffness_N_per_m = [{K_MOUNT[0]!r}, {K_MOUNT[1]!r}, {K_MOUNT[2]!r}]
""" for i, (sx, sz) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]))
    return PAIR.read_text(encoding="utf-8") + f"""
[housing]
kind = "rigid"
mass_kg = {MASS!r}
inertia_kg_m2 = {list(INERTIA)!r}
centre_mm = [{1e3 * CENTRE[0]!r}, {1e3 * CENTRE[1]!r}, {1e3 * CENTRE[2]!r}]
""" + mounts


def _hz(w2: float) -> float:
    return math.sqrt(w2) / (2 * math.pi)


def _two_dof_hz(k11, k12, k22, m1, m2):
    """The two roots [Hz] of m1 m2 ω⁴ − (k11 m2 + k22 m1) ω² + k11 k22 − k12² = 0."""
    a, b, c = m1 * m2, -(k11 * m2 + k22 * m1), k11 * k22 - k12 ** 2
    root = math.sqrt(b * b - 4 * a * c)
    return [_hz((-b - root) / (2 * a)), _hz((-b + root) / (2 * a))]


def _rigid_expected(dy: float) -> list[float]:
    (kx, ky, kz), (ixx, iyy, izz) = K_MOUNT, INERTIA
    bounce, yaw = _hz(4 * ky / MASS), _hz(4 * (kx * DZ ** 2 + kz * DX ** 2) / iyy)
    if dy == 0.0:
        return sorted([_hz(4 * kx / MASS), bounce, _hz(4 * kz / MASS), _hz(4 * ky * DZ ** 2 / ixx), yaw,
                       _hz(4 * ky * DX ** 2 / izz)])
    # x with θ_z: u_x = x − dy θ_z; z with θ_x: u_z = z + dy θ_x (u = θ × r, r = (±DX, dy, ±DZ))
    return sorted([bounce, yaw, *_two_dof_hz(4 * kx, -4 * kx * dy, 4 * (kx * dy ** 2 + ky * DX ** 2), MASS, izz),
                   *_two_dof_hz(4 * kz, 4 * kz * dy, 4 * (kz * dy ** 2 + ky * DZ ** 2), MASS, ixx)])


@pytest.mark.parametrize("dy", [0.0, -0.06])
def test_rigid_housing_mounted_modes_against_the_closed_form(dy):
    """The rigid housing of a case file on four mounts (module docstring): its six
    mounted modes against the closed forms; no elastic free mode, six rigid-body
    ones. Measured: 2.2e-16 (DY = 0) and 2.2e-16 (DY = −60 mm) relative; tolerance 1e-6."""
    modes = housing_modes(loads_case(_rigid_text(dy)))
    expected = _rigid_expected(dy)
    err = max(abs(f / e - 1) for f, e in zip(modes.mounted_hz, expected))
    print(f"\nDY = {dy}: mounted {np.round(modes.mounted_hz, 3)} Hz, largest relative error {err:.1e}")
    assert modes.kind == "rigid" and modes.coordinates == 6 and modes.cutoff_hz is None
    assert modes.free_hz == () and modes.rigid_body_modes == RIGID_BODY_MODES
    assert len(modes.mounted_hz) == 6 and err <= 1e-6


def test_system_modes_do_not_include_the_housing():
    """What ``flexgear modes`` says in its note: the gearbox's system modes do not see
    the housing — the bearings on it count as their springs to ground, the housing's
    coordinates are not in the matrices: ten times the housing's mass and a
    hundredth of its mounts' stiffness leave them unchanged (measured: identical),
    though the housing's lowest mounted mode drops from 80.8 Hz to 2.62 Hz, far
    below the gearbox's lowest, 1.25 kHz. (The bearings' linearisation differs from a grounded
    bearing's: the grounded one is in the shaft's condensed stiffness, the one on
    the housing is added after condensation at its station map, measured 0.16 … 5.0 %
    apart on this case's six lowest system modes; not checked here.)"""
    pytest.importorskip("exudyn")
    from flexgear.analysis.modes import system_modes
    from flexgear.builders.registry import get_builder
    case = loads_case(_rigid_text(-0.06))
    h = case.housing
    other = replace(case, housing=replace(h, mass=10 * h.mass, mounts=tuple(
        replace(m, stiffness=tuple(0.01 * k for k in m.stiffness)) for m in h.mounts)))
    a = [m.hz for m in system_modes(case, get_builder("equivalent"), n=6)]
    b = [m.hz for m in system_modes(other, get_builder("equivalent"), n=6)]
    lowest = housing_modes(case).mounted_hz[0], housing_modes(other).mounted_hz[0]
    print(f"\nsystem {np.round(a, 1)} Hz; housing's lowest mounted mode {lowest[0]:.1f} -> {lowest[1]:.2f} Hz")
    assert a == pytest.approx(b, rel=1e-12)
    assert lowest[1] < 0.1 * lowest[0] and lowest[0] < 0.1 * min(a)


# ============================================================================ the box
def _box_module():
    spec = importlib.util.spec_from_file_location("box_case", ROOT / "tests" / "housing" / "test_box_case.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


BAND = 3000.0  # Hz


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    """The box case with band 3 kHz, its housing modes and reduced housing, its mesh
    and full Tet10 K, M (caches in a tmp dir)."""
    pytest.importorskip("gmsh")
    from flexgear.housing.from_case import box_housing_from_case
    from flexgear.housing.mesh import mesh_housing
    from flexgear.housing.reduction import housing_matrices
    cache = tmp_path_factory.mktemp("housing_cache")
    case = loads_case(_box_module()._text().replace("band_hz = 500.0", f"band_hz = {BAND!r}"))
    modes = housing_modes(case, n=40, cache_dir=cache)
    reduced = box_housing_from_case(case, cache_dir=cache)
    h = case.housing
    mesh = mesh_housing(h.box, h.mesh_size, cache_dir=cache)
    K, M = housing_matrices(mesh, h.box.material)
    return case, modes, reduced, mesh, K, M


def test_box_free_modes_against_the_full_fe_model(box):
    """Free-free: six rigid-body modes (reduced and full), then the elastic ones.
    Rayleigh-Ritz: each reduced frequency ≥ the full model's; in the band (below
    3 kHz, a quarter of the cutoff) within 0.5 %. Measured (1.41 … 2.97 kHz, nine
    modes): +0.037 / +0.105 / +0.043 / +0.212 / +0.173 / +0.123 / +0.066 / +0.247 /
    +0.046 %; above the band the error grows (+0.47 % at 3.5 kHz, the next five up
    to 4.1 kHz within 0.47 %; tests/housing/test_reduction.py and
    flexgear/housing/reduction.py: up to +12 % just below the cutoff), so the band,
    not the cutoff, is where 0.5 % holds."""
    import scipy.sparse.linalg as spla
    case, modes, reduced, mesh, K, M = box
    assert modes.rigid_body_modes == 6 and modes.cutoff_hz == 4 * BAND and modes.band_hz == BAND
    in_band = [f for f in modes.free_hz if f < BAND]
    n_full = RIGID_BODY_MODES + len(modes.free_hz[:len(in_band) + 5])
    w = spla.eigsh(K.tocsc(), k=n_full, M=M.tocsc(), sigma=-(2 * math.pi * 10.0) ** 2, which="LM",
                   return_eigenvectors=False)
    full = np.sqrt(np.clip(np.sort(w), 0.0, None)) / (2 * math.pi)
    assert np.all(full[:6] < 1e-3 * full[6])  # the full model's six rigid-body modes
    full_elastic = full[6:]
    red = np.array(modes.free_hz[:full_elastic.size])
    err = red / full_elastic - 1
    print(f"\nfull {np.round(full_elastic, 1)}\nreduced {np.round(red, 1)}\nerror % {np.round(100 * err, 3)}")
    assert len(in_band) >= 8
    assert np.all(err >= -1e-9)  # upper bounds
    assert np.all(err[:len(in_band)] < 0.005)


def test_box_mounted_modes_approach_the_fixed_at_mounts_modes(box):
    """The mounts as springs k_m to ground: adding a positive semi-definite stiffness
    raises every eigenvalue (Courant-Fischer), by at most as many places as its rank
    r (here 12, two 6 × 6 mounts): free_i ≤ mounted_i ≤ free_{i+r}; stiffening the
    mounts raises them monotonically towards the housing held at its mount masters
    (the reduced model without the mounts' 12 interface coordinates: the limit
    k → ∞ of a penalty, error O(1/k)), never above. The mount stiffnesses of the
    case (1e9 N/m, 1e6 N·m/rad) scaled by 1, 1e2, 1e4, 1e6. Measured: the twelve
    lowest mounted modes below the fixed ones by at most 18 % (1 ×), 3.7e-3 (1e2 ×),
    3.8e-5 (1e4 ×), 3.8e-7 (1e6 ×): O(1/k); tolerance 1e-4 at 1e6 ×."""
    case, modes, reduced, mesh, K, M = box
    fixed_dofs = np.unique(np.concatenate([np.flatnonzero(np.abs(reduced.interfaces[m]).sum(axis=0))
                                           for m in reduced.mounts]))
    assert fixed_dofs.size == 12
    keep = np.setdiff1d(np.arange(reduced.n), fixed_dofs)
    Kr, Mr = np.asarray(reduced.stiffness), np.asarray(reduced.mass)
    lam_fixed = scipy.linalg.eigh(Kr[np.ix_(keep, keep)], Mr[np.ix_(keep, keep)], eigvals_only=True)
    fixed = np.sqrt(lam_fixed) / (2 * math.pi)
    lam_free = np.clip(scipy.linalg.eigh(Kr, Mr, eigvals_only=True), 0.0, None)
    free_all = np.sqrt(lam_free) / (2 * math.pi)
    n = 12
    previous = None
    for scale in (1.0, 1e2, 1e4, 1e6):
        stiff = replace(reduced, mounts={k: (scale * a, b) for k, (a, b) in reduced.mounts.items()})
        free, n_rigid, mounted = reduced_housing_modes(stiff, n=n)
        assert n_rigid == 6 and len(mounted) == n
        assert np.all(mounted >= free_all[:n] * (1 - 1e-9)) and np.all(mounted <= free_all[12:12 + n] * (1 + 1e-9))
        assert np.all(mounted <= fixed[:n] * (1 + 1e-9))
        if previous is not None:
            assert np.all(mounted >= previous * (1 - 1e-9))
        previous = mounted
        print(f"k × {scale:g}: largest (fixed − mounted) / fixed = {np.max(1 - mounted / fixed[:n]):.2e}")
    assert np.all(1 - previous / fixed[:n] < 1e-4)
    # the case's own mounted list is the function's on the case's mounts
    assert modes.mounted_hz[:n] == pytest.approx(reduced_housing_modes(reduced, n=n)[2], rel=1e-12)


# ============================================================================ the command line
@pytest.fixture(autouse=True)
def _quiet_logger():
    yield
    from flexgear import cli
    cli.configure_logging(0)


def _section(text: str) -> dict[str, list[float]]:
    """The numbers of the "housing" section of ``flexgear modes``: {"free": [...], "mounted": [...]}."""
    lines = text.split("  housing (", 1)[1].splitlines()
    out = {}
    for key, start in (("free", "    free-free"), ("mounted", "    on its mounts")):
        line = next(x for x in lines if x.startswith(start))
        out[key] = [float(v) for v in re.findall(r"\d+\.\d", line.split("):", 1)[1] if "):" in line else "")]
    return out


def test_cli_prints_the_rigid_housing_section(tmp_path, capsys):
    """The table's housing section: the mounted modes are the function's (to the
    printed 0.1 Hz), the free-free line says rigid body only."""
    pytest.importorskip("exudyn")
    from flexgear import cli
    path = tmp_path / "rigid.toml"
    path.write_text(_rigid_text(-0.06), encoding="utf-8")
    assert cli.main(["modes", str(path), "--count", "3"]) == 0
    text = capsys.readouterr().out
    modes = housing_modes(loads_case(path.read_text(encoding="utf-8")), n=3)
    assert "housing (rigid, 6 coordinates):" in text and "a rigid body, 6 rigid-body modes at 0 Hz only" in text
    assert _section(text)["mounted"] == [round(f, 1) for f in modes.mounted_hz]
    assert len(modes.mounted_hz) == 3 and "not coupled into the system modes" in text


def test_cli_box_housing_json_and_vtu_shapes(tmp_path, capsys, monkeypatch):
    """``flexgear modes BOX --json --shapes DIR`` on the box case (band 500 Hz,
    cutoff 2 kHz, 36 coordinates; caches in tmp_path): the JSON's housing lists are
    the function's on the same case (to 1e-9 relative: the shapes run reduces again;
    measured 2e-13), the two VTU files are written, each mode's array named with its
    frequency, (n_nodes, 3), largest magnitude 1; the table's lines print the same numbers."""
    pytest.importorskip("gmsh")
    pytest.importorskip("exudyn")
    import meshio
    from flexgear import cli
    from flexgear.housing import from_case
    for f in (from_case.box_housing_from_case, from_case.box_housing_with_shapes):
        monkeypatch.setattr(f, "__defaults__", (tmp_path / "cache",))
    path = tmp_path / "box.toml"
    path.write_text(_box_module()._text(), encoding="utf-8")
    out = tmp_path / "shapes"
    assert cli.main(["modes", str(path), "--count", "4", "--json", "--shapes", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    h = data["housing"]
    modes = housing_modes(loads_case(path.read_text(encoding="utf-8")), n=4, cache_dir=tmp_path / "cache")
    assert h["kind"] == "box" and h["rigid_body_modes"] == 6 and h["coordinates"] == modes.coordinates
    assert h["free_hz"] == pytest.approx(list(modes.free_hz), rel=1e-9) and len(h["free_hz"]) >= 1
    assert h["mounted_hz"] == pytest.approx(list(modes.mounted_hz), rel=1e-9) and len(h["mounted_hz"]) == 4
    assert h["cutoff_hz"] == 2000.0 and h["band_hz"] == 500.0
    assert {FREE_VTU, MOUNTED_VTU} <= set(data["shapes"]["files"])
    for name, key in ((FREE_VTU, "free_hz"), (MOUNTED_VTU, "mounted_hz")):
        vtu = meshio.read(out / name)
        names = list(vtu.point_data)
        assert [float(re.search(r"_(\d+\.\d)Hz$", n).group(1)) for n in names] == [round(f, 1) for f in h[key]]
        for n in names:
            u = vtu.point_data[n]
            assert u.shape == (vtu.points.shape[0], 3)
            assert np.linalg.norm(u, axis=1).max() == pytest.approx(1.0, rel=1e-12)
    assert not list(out.glob(".*.tmp"))  # written atomically: no staged leftovers
    section = _section("\n".join(cli._housing_lines(modes)))  # the table's lines (the CLI: the rigid test)
    assert section == {"free": [round(f, 1) for f in modes.free_hz], "mounted": [round(f, 1) for f in modes.mounted_hz]}


def test_rigid_housing_has_no_vtu_shapes(tmp_path):
    with pytest.raises(ValueError, match="kind \"box\""):
        write_housing_mode_shapes(loads_case(_rigid_text(0.0)), tmp_path)
