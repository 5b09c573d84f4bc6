"""Section channels of the modal model, superelement formulation (builders/shafts/modal.py
``section_map``, builders/sections.py): internal forces at a cut from the recovered
Tet10 displacements, against statics, the closed-form stresses and the equivalent model.

The shaft of tests/builders/test_sections.py (steel, d 30 / 15 mm × 200 mm, a disc at
100 mm, bearings at 20 and 180 mm) with cuts at 60 mm and 140 mm (between element
faces: no plane of the mesh), 0 and 200 mm (the end faces). References: a lateral
force F at the disc is carried by the bearings as by a simply supported beam, R_a =
R_b = F/2, so the part before a cut at z between 20 and 100 mm carries the moment
M = R_a (z − 20 mm) and the shear R_a (statics of the free body); a shaft driven at
constant speed at its start against a load torque T at its end carries T through
every cut; τ = K_t T (D/2) / J_p and σ = K_t M (D/2) / I (Shigley), as in
builders/sections.py.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from flexgear.builders.modal import ModalBuilder  # noqa: E402
from flexgear.builders.registry import get_builder  # noqa: E402
from flexgear.builders.shafts.modal import ModalShafts  # noqa: E402
from flexgear.model.case import loads_case  # noqa: E402
from flexgear.simulation.runner import run  # noqa: E402

from test_sections import BORE, CASE, D  # noqa: E402

FORCE = 5000.0  # N, along y at the disc (100 mm)
TORQUE = 100.0  # N·m, the load torque at the shaft's end
RAMP, END = 0.05, 0.1  # s: both loads ramp up over RAMP, then hold; means over the last quarter
SECTIONS = "".join(f'[[section]]\nname = "{name}"\nshaft = "s"\nz_mm = {z}\n'
                   for name, z in (("far", 140.0), ("start", 0.0), ("end", 200.0)))
RUNNING = (CASE.replace("end_time_s = 0.2", f"end_time_s = {END}") + SECTIONS
           + '[engine]\nshaft = "s"\nmode = "speed"\nmean_speed_rpm = 1000.0\n'
           + f'[load]\nshaft = "s"\ntorque_Nm = {TORQUE}\nramp_time_s = {RAMP}\n')
J_P = math.pi * (D ** 4 - BORE ** 4) / 32


@pytest.fixture(scope="module")
def case():
    return loads_case(RUNNING)


@pytest.fixture(scope="module")
def modal(case):
    """The superelement builder after building the case (its discretization holds
    the basis and the section maps)."""
    builder = ModalBuilder()
    builder.build(case)
    return builder


def _with_disc_force(built):
    """FORCE along y on the disc's station node, ramped over RAMP."""
    from exudyn.itemInterface import LoadForceVector, MarkerNodePosition

    sn = built.handles.shafts["s"]
    disc = sn.nodes[int(np.argmin(np.abs(np.asarray(sn.stations) - 0.1)))]
    mbs = built.system
    marker = mbs.AddMarker(MarkerNodePosition(nodeNumber=disc))
    mbs.AddLoad(LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0],
                                loadVectorUserFunction=lambda mbs, t, v: [0.0, FORCE * min(t / RAMP, 1.0), 0.0]))
    mbs.Assemble()  # the builder assembled the system without the test's load
    return built


@pytest.fixture(scope="module")
def steady(case, modal):
    """Mean of every section channel over the last quarter of the run (loads held),
    per model: {"modal": {channel: mean}, "equivalent": ...}, and the modal run."""
    out, runs = {}, {}
    for name, builder in (("modal", modal), ("equivalent", get_builder("equivalent"))):
        r = run(_with_disc_force(builder.build(case)), case.solver, progress=False).window(END - 0.25 * END, END)
        runs[name] = r
        out[name] = {ch: float(np.mean(r.channel(ch))) for ch in r.channels if ch.startswith("section/")}
    return out, runs["modal"]


@pytest.mark.parametrize("cutoff_hz", [None, 3.0e4])
def test_static_cut_is_the_statics_of_the_part_before_it(case, modal, cutoff_hz):
    """The superelement (bearings grounded, the spin held at the engine end) under
    FORCE at the disc, solved statically: at 60 mm the part beyond exerts F_y = +F/2,
    M_x = +F/2 · 40 mm = 100 N·m on the part before it (the bearing reaction −F/2 at
    20 mm is its only load), at 140 mm F_y = −F/2, M_x = +100 N·m; the unloaded end
    faces carry nothing. The cut's resultant is the free body's statics on any mesh
    (cut_rows: the Tet10 discretisation error cancels), so only round-off is left:
    measured ≤ 3.0e-13 of F/2 and ≤ 4.5e-14 of 100 N·m, with and without a
    fixed-interface cutoff (bearing rings condensed); tolerance 1e-10. A rigid
    motion of the whole shaft gives no resultant: ≤ 2.6e-5 N, N·m per m or rad
    (round-off of K Φ; the spin ≤ 6e-11, projected out)."""
    shaft = case.gearbox.shafts[0]
    grounded = frozenset(b.name for b in case.gearbox.bearings)
    d = ModalShafts(case.solver.fixed_interface_modes, None, modal.cache_dir, cutoff_hz)
    stations = d.stations(case, shaft)
    K = d.stiffness(case, shaft, stations, grounded).K.copy()
    K[5, 5] += 1.0e6  # N·m/rad: the engine end's spin held
    f = np.zeros(K.shape[0])
    f[6 * int(np.argmin(np.abs(np.asarray(stations) - 0.1))) + 1] = FORCE
    x = np.linalg.solve(K, f)
    half = 0.5 * FORCE
    expected = {0.06: (half, half * 0.04), 0.14: (-half, half * 0.04), 0.0: (0.0, 0.0), 0.2: (0.0, 0.0)}
    rigid = np.zeros((K.shape[0], 6))
    for k, z in enumerate(stations):
        rigid[6 * k:6 * k + 6] = np.eye(6)
        rigid[6 * k:6 * k + 3, 3:] = -np.array([[0, -z, 0], [z, 0, 0], [0, 0, 0]])  # u = θ × (0, 0, z)
    for z, (fy, mx) in expected.items():
        R = d.section_map(case, shaft, stations, z, grounded)
        res = R @ x
        assert res[1] == pytest.approx(fy, abs=1e-10 * half)
        assert res[3] == pytest.approx(mx, abs=1e-10 * half * 0.04)
        assert np.abs(np.delete(res, [1, 3])).max() < 1e-10 * half
        if cutoff_hz is None:  # (with a cutoff the condensed bearing rings hold the shaft: no rigid motion)
            assert np.abs(R @ rigid).max() < 1e-4


def test_steady_running_torque_and_stresses(steady):
    """Driven at 1000 rpm against TORQUE (ramped, then held): the cut at 60 mm
    carries the load torque, −TORQUE as the part beyond acts on the part before it
    (measured −99.9984 N·m, 1.6e-5 from it: the start-up oscillation decays
    slowly; tolerance 1e-4), and the simply supported bending moment F/2 · 40 mm
    = 100 N·m (measured 100.00014, 1.4e-6; tolerance 1e-5), at 1000 rpm (the
    spin, ~10 rad, gives no torque). τ and σ_b are the closed forms of the
    recovered T and M with the section's K_t (1.5, 2.0) to round-off (measured:
    equal)."""
    means, r = steady
    m = means["modal"]
    assert m["section/cut/torque"] == pytest.approx(-TORQUE, rel=1e-4)
    assert m["section/cut/bending_moment"] == pytest.approx(0.5 * FORCE * 0.04, rel=1e-5)
    torque, moment = r.channel("section/cut/torque"), r.channel("section/cut/bending_moment")
    np.testing.assert_allclose(r.channel("section/cut/shear_stress"), 1.5 * torque * (D / 2) / J_P,
                               rtol=1e-12, atol=0)
    np.testing.assert_allclose(r.channel("section/cut/bending_stress"), 2.0 * moment * (D / 2) / (J_P / 2),
                               rtol=1e-12, atol=0)
    assert r.unit("section/cut/torque") == "N*m" and r.unit("section/cut/von_mises") == "Pa"


def test_agrees_with_the_equivalent_model(steady):
    """The same run in the equivalent model (Timoshenko beam, builders/shafts/segmented.py):
    mean torque and bending moment at 60 and 140 mm. Measured differences (modal −
    equivalent): torque +5.9e-4 / +1.4e-5 N·m, bending moment −2.5e-4 / −2.5e-4 N·m
    (both models within 2e-5 of the statics; what differs is the decaying start-up
    vibration); tolerances 2e-3 and 1e-3 N·m (3.4× and 4× the largest)."""
    means, _ = steady
    m, e = means["modal"], means["equivalent"]
    for cut in ("cut", "far"):
        assert m[f"section/{cut}/torque"] == pytest.approx(e[f"section/{cut}/torque"], abs=2e-3)
        assert m[f"section/{cut}/bending_moment"] == pytest.approx(e[f"section/{cut}/bending_moment"], abs=1e-3)


def test_ffrf_runs_a_case_with_sections_without_their_channels(case):
    """The floating-frame formulation builds and runs a case with [[section]] cuts
    and writes no section channels (only the superelement formulation has them)."""
    from dataclasses import replace

    short = replace(case, solver=replace(case.solver, end_time=1e-3))
    r = run(get_builder("modal", formulation="ffrf").build(short), short.solver, progress=False)
    assert r.info["status"] == "completed"
    assert not [c for c in r.channels if c.startswith("section/")]
    assert "shaft/s/speed" in r.channels


def test_section_map_cache_files_are_checked(tmp_path):
    """The section maps' cache (fe/craig_bampton.save_arrays / load_arrays): read back
    bit for bit for its key; another key, a flipped byte or a truncated file read as
    missing (the map is then rebuilt)."""
    from flexgear.fe.craig_bampton import load_arrays, save_arrays

    R = np.random.default_rng(1).normal(size=(6, 46))
    path = tmp_path / "section_x.npz"
    save_arrays(path, "key-a", {"R": R})
    assert np.array_equal(load_arrays(path, "key-a")["R"], R)
    assert load_arrays(path, "key-b") is None
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    path.write_bytes(bytes(raw))
    assert load_arrays(path, "key-a") is None
    path.write_bytes(bytes(raw[:100]))
    assert load_arrays(path, "key-a") is None
    assert load_arrays(tmp_path / "missing.npz", "key-a") is None
