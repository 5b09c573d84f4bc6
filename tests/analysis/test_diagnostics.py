"""Tests of flexgear.analysis.diagnostics on synthetic signals with analytic answers.

- order tracking: a tone at order 23 of a shaft whose speed swings ±10 % reads its
  amplitude at order 23 after resampling, while its time spectrum is smeared
  (frequency modulation: Carson's band 2(Δf + f_mod) ≈ 48 Hz around 230 Hz);
- averaging: uncorrelated noise σ falls to σ/√R over R revolutions;
- sidebands: A (1 + μ cos θ) cos(zθ) = A cos zθ + (Aμ/2)[cos(z−1)θ + cos(z+1)θ],
  so each first sideband is Aμ/2 and SER = μ;
- FM4: the normalised kurtosis of a Gaussian is 3; an impulse per revolution raises it;
- FM0: a mesh tone A cos(zθ) sampled through its crests and troughs: 2A / A = 2;
- NA4: its definition on residuals of known variance.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flexgear.analysis.diagnostics import (
    AngleSignal,
    angle_resample,
    default_samples_per_rev,
    diagnose,
    difference_signal,
    fm0,
    fm4,
    mesh_harmonic_amplitudes,
    na4,
    order_spectrum,
    regular_signal,
    residual_signal,
    shaft_angle,
    sideband_families,
    time_synchronous_average,
)
from flexgear.analysis.spectrum import amplitude_spectrum

FS = 10_000.0  # Hz
F_SHAFT = 10.0  # mean shaft speed [rev/s]
Z = 23


def _varying_speed(duration: float = 8.0, swing: float = 0.1, f_mod: float = 1.0):
    """t [s] and θ = Ω t + a sin(ω t) [rad]: the speed Ω (1 + swing cos ωt)."""
    t = np.arange(round(duration * FS) + 1) / FS
    omega = 2 * math.pi * F_SHAFT
    w = 2 * math.pi * f_mod
    return t, omega * t + swing * omega / w * np.sin(w * t)


# --------------------------------------------------------------------------- #
# order tracking
# --------------------------------------------------------------------------- #
def test_resampling_puts_a_tone_on_its_order_while_the_time_spectrum_smears():
    t, theta = _varying_speed()
    amp = 2.0
    y = amp * np.cos(Z * theta)
    sig = angle_resample(t, y, theta)
    # 2π / min Δθ = FS / (0.9 F_SHAFT) = 1111 samples per rev at the slowest speed -> 2048
    assert sig.samples_per_rev == 2048 and sig.revolutions == 80
    assert sig.y.size == 80 * 2048 and sig.angle[1] == pytest.approx(2 * math.pi / 2048)
    orders = order_spectrum(sig)  # Blackman-Harris
    assert orders.d_order == pytest.approx(1 / 80)
    peak = orders.order[np.argmax(orders.amplitude)]
    assert peak == pytest.approx(Z)
    err = abs(orders.at(Z) / amp - 1)
    assert err < 0.005  # measured 6e-7 (cubic-spline interpolation error)
    # the main lobe only: 7 bins of the 4-term Blackman-Harris window above 1 % of A
    assert np.count_nonzero(orders.amplitude > 0.01 * amp) <= 7

    plain = amplitude_spectrum(t, y, window="blackmanharris")
    # frequency modulation 230 Hz ± 23 Hz: the largest line reads under a quarter of
    # A (measured 0.24 A), spread over hundreds of bins (measured 243 above 1 % of A)
    assert np.max(plain.amplitude) < 0.25 * amp
    assert np.count_nonzero(plain.amplitude > 0.01 * amp) > 200
    assert abs(plain.at(Z * F_SHAFT) / amp - 1) > 0.5


def test_resampling_given_samples_per_rev_and_a_backwards_shaft():
    t, theta = _varying_speed(duration=2.0)
    y = np.cos(5 * theta)
    fwd = angle_resample(t, y, theta, samples_per_rev=256)
    back = angle_resample(t, y, -theta, samples_per_rev=256)
    assert fwd.samples_per_rev == 256 and fwd.revolutions == 20
    np.testing.assert_allclose(back.y, fwd.y, atol=1e-12)
    np.testing.assert_allclose(fwd.y, np.cos(5 * fwd.angle), atol=1e-6)


def test_shaft_angle_integrates_the_speed():
    t, theta = _varying_speed(duration=1.0)
    speed = np.gradient(theta, t, edge_order=2)
    # trapezoid error of a speed with curvature Ω a ω³: far below a degree
    np.testing.assert_allclose(shaft_angle(t, speed), theta - theta[0], atol=1e-5)
    assert default_samples_per_rev(theta) == 2048


# --------------------------------------------------------------------------- #
# synchronous average
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("revolutions", [4, 16, 64, 256])
def test_average_reduces_noise_as_one_over_root_r(revolutions):
    n, sigma = 1024, 0.5
    phi = np.arange(n) * 2 * math.pi / n
    periodic = np.cos(Z * phi) + 0.3 * np.sin(3 * phi)
    rng = np.random.default_rng(20240611 + revolutions)
    y = np.tile(periodic, revolutions) + rng.normal(0.0, sigma, n * revolutions)
    tsa = time_synchronous_average(y, n)
    ratio = np.std(tsa - periodic) / (sigma / math.sqrt(revolutions))
    assert abs(ratio - 1) < 0.10  # measured 0.945, 1.006, 0.977, 0.986 (a std over 1024 samples: ±2.2 %)


def test_average_drops_a_trailing_part_revolution():
    y = np.concatenate([np.tile(np.arange(8.0), 3), [100.0, 100.0]])
    np.testing.assert_array_equal(time_synchronous_average(y, 8), np.arange(8.0))


# --------------------------------------------------------------------------- #
# sidebands
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("sidebands", [1, 6])
def test_amplitude_modulation_gives_its_analytic_sidebands_and_ser(sidebands):
    t, theta = _varying_speed(duration=4.0)
    amp, mu = 2.0, 0.3
    y = amp * (1 + mu * np.cos(theta)) * np.cos(Z * theta)
    sig = angle_resample(t, y, theta)
    fam = sideband_families(order_spectrum(sig), Z, 1, harmonics=1, sidebands=sidebands)
    assert len(fam) == 1 and fam[0].order == Z and len(fam[0].lower) == sidebands
    assert fam[0].carrier == pytest.approx(amp, rel=0.01)
    assert fam[0].lower[0] == pytest.approx(amp * mu / 2, rel=0.01)  # measured error 5e-7
    assert fam[0].upper[0] == pytest.approx(amp * mu / 2, rel=0.01)
    assert fam[0].ser == pytest.approx(mu, rel=0.01)  # measured error 4e-9
    assert max(fam[0].lower[1:] + fam[0].upper[1:], default=0.0) < 1e-6


def test_sideband_count_is_limited_to_half_way_to_the_next_harmonic():
    phi = np.arange(64 * 256) * 2 * math.pi / 256
    sig = AngleSignal(phi, np.cos(7 * phi), 256, 64)
    fams = sideband_families(order_spectrum(sig), 7, harmonics=3, sidebands=6)
    assert [f.harmonic for f in fams] == [1, 2, 3]
    assert all(len(f.lower) == 3 for f in fams)  # ⌊(7 − 1) / 2⌋
    assert [f.carrier for f in fams] == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)


def test_sidebands_need_revolutions_enough_for_the_window():
    phi = np.arange(3 * 256) * 2 * math.pi / 256
    sig = AngleSignal(phi, np.cos(20 * phi), 256, 3)
    with pytest.raises(ValueError, match="main lobe"):
        sideband_families(order_spectrum(sig), 20)  # Blackman-Harris: 4 bins
    assert sideband_families(order_spectrum(sig, window="hann"), 20)[0].carrier == pytest.approx(1.0)


# --------------------------------------------------------------------------- #
# condition indicators
# --------------------------------------------------------------------------- #
def test_fm0_of_a_pure_mesh_tone_is_two():
    n, z, amp = 256, 16, 1.7  # z divides N/2: the samples hit crests and troughs
    phi = np.arange(n) * 2 * math.pi / n
    tsa = amp * np.cos(z * phi)
    assert mesh_harmonic_amplitudes(tsa, z) == pytest.approx([amp] + [0.0] * 7, abs=1e-12)
    assert fm0(tsa, z) == pytest.approx(2.0, rel=1e-12)


def test_fm4_of_gaussian_noise_is_three():
    rng = np.random.default_rng(7)
    assert fm4(rng.normal(0.0, 2.0, 200_000)) == pytest.approx(3.0, rel=0.10)  # measured 3.00


def _faulty_gear(impulse: float, revolutions: int = 32, n: int = 1024, noise: float = 0.05, seed: int = 3):
    """Angle-domain mesh tone with one narrow impulse per revolution (a broken tooth)
    and Gaussian noise; returns (t, y, θ) at constant speed."""
    rng = np.random.default_rng(seed)
    theta = np.arange(revolutions * n + 1) * 2 * math.pi / n
    phase = np.mod(theta, 2 * math.pi) - math.pi
    width = 2 * math.pi / 200
    y = np.cos(Z * theta) + impulse * np.exp(-0.5 * (phase / width) ** 2) + rng.normal(0.0, noise, theta.size)
    t = theta / (2 * math.pi * F_SHAFT)
    return t, y, theta


def test_fm4_rises_monotonically_with_a_broken_tooth():
    values = []
    for b in (0.0, 0.05, 0.1, 0.2, 0.4, 0.8):
        t, y, theta = _faulty_gear(b)
        values.append(diagnose(t, y, theta, Z, samples_per_rev=1024).fm4)
    assert values[0] == pytest.approx(3.0, rel=0.10)  # healthy: the TSA's noise only; measured 3.02 … 53
    assert all(b > a for a, b in zip(values, values[1:]))
    assert values[-1] > 10 * values[0]


def test_regular_difference_and_residual_signals_split_the_orders():
    n = 512
    phi = np.arange(n) * 2 * math.pi / n
    parts = {"mean": 0.7 + 0 * phi, "shaft": 0.4 * np.cos(2 * phi), "mesh": np.cos(Z * phi) + 0.5 * np.sin(2 * Z * phi),
             "side": 0.2 * np.cos((Z + 1) * phi), "other": 0.1 * np.cos(50 * phi)}
    tsa = sum(parts.values())
    np.testing.assert_allclose(regular_signal(tsa, Z), parts["shaft"] + parts["mesh"] + parts["side"], atol=1e-12)
    np.testing.assert_allclose(difference_signal(tsa, Z), parts["other"], atol=1e-12)
    np.testing.assert_allclose(residual_signal(tsa, Z), parts["side"] + parts["other"], atol=1e-12)


def test_na4_is_the_current_kurtosis_over_the_mean_variance_squared():
    rng = np.random.default_rng(11)
    r = rng.normal(0.0, 1.0, 4096)
    k = fm4(r)
    assert na4([r, r, r]) == pytest.approx(k, rel=1e-12)
    # earlier variance v, current 4v: NA4 = K (4v)² / ((2v + 4v) / 3)² = 4 K
    assert na4([r, r, 2 * r]) == pytest.approx(4 * k, rel=1e-12)


def test_diagnosis_bundles_everything_and_serialises():
    t, y, theta = _faulty_gear(0.4)
    d = diagnose(t, y, theta, Z, samples_per_rev=1024, unit="N")
    assert d.revolutions == 32 and d.na4_blocks == 4 and d.tsa.shape == (1024,)
    assert d.ser == d.families[0].ser and d.fm4 > 3 and d.na4 > 3 and d.fm0 > 2
    data = json.loads(json.dumps(d.to_dict()))
    assert data["unit"] == "N" and data["window"] == "blackmanharris" and data["mesh_order"] == Z
    assert set(data) >= {"ser", "fm0", "fm4", "na4", "families"}
    assert len(json.loads(json.dumps(d.to_dict(arrays=True)))["tsa"]) == 1024


# --------------------------------------------------------------------------- #
# bad input
# --------------------------------------------------------------------------- #
def test_bad_input_names_the_argument():
    t, theta = _varying_speed(duration=1.0)
    y = np.cos(Z * theta)
    wobbly = theta.copy()
    wobbly[500] = wobbly[498]
    with pytest.raises(ValueError, match="theta must be strictly monotonic"):
        angle_resample(t, y, wobbly)
    with pytest.raises(ValueError, match="theta covers 1.5 revolutions"):
        angle_resample(t[:1501], y[:1501], theta[:1501] * (2 * math.pi * 1.5) / theta[1500])
    with pytest.raises(ValueError, match="y_angle"):
        time_synchronous_average(np.ones(300), 256)
    for bad in (22.5, 0, -3, True, "23", math.nan):
        with pytest.raises(ValueError, match="mesh_order"):
            diagnose(t, y, theta, bad)
    with pytest.raises(ValueError, match="modulating_order"):
        regular_signal(np.ones(64), 8, modulating_order=0)
    with pytest.raises(ValueError, match="t, y and theta"):
        angle_resample(t, y[:-1], theta)


# --------------------------------------------------------------------------- #
# flexgear diagnose
# --------------------------------------------------------------------------- #
@pytest.fixture()
def modulated_result(tmp_path):
    """A saved result: shaft "input" at 10 rev/s ± 5 %, mesh force 100 N + 20 N (1 + 0.2 cos θ) cos 23θ."""
    from flexgear.results.result import Result, save_result
    fs, duration, omega, eps, w = 5000.0, 4.0, 2 * math.pi * F_SHAFT, 0.05, 2 * math.pi * 0.5
    t = np.arange(round(duration * fs) + 1) / fs
    theta = omega * t + eps * omega / w * (1 - np.cos(w * t))
    speed = omega * (1 + eps * np.sin(w * t))
    force = 100.0 + 20.0 * (1 + 0.2 * np.cos(theta)) * np.cos(Z * theta)
    channels = {"shaft/input/speed": speed, "mesh/pair/normal": force}
    save_result(Result(model="torsional", time=t, channels=channels,
                       units={"shaft/input/speed": "rad/s", "mesh/pair/normal": "N"},
                       info={"status": "completed"}), tmp_path / "run")
    return tmp_path / "run"


def test_cli_diagnose_json(modulated_result, capsys):
    from flexgear import cli
    args = ["diagnose", str(modulated_result), "--channel", "mesh/pair/normal", "--shaft", "input"]
    assert cli.main(args + ["--teeth", "23", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mesh_order"] == Z and out["unit"] == "N" and out["revolutions"] == 40
    assert out["ser"] == pytest.approx(0.2, rel=0.01)
    assert out["families"][0]["lower"][0] == pytest.approx(2.0, rel=0.01)  # 20 N · 0.2 / 2
    # without --teeth the strongest synchronous order is taken: the same mesh order
    assert cli.main(args + ["--json"]) == 0
    guessed = json.loads(capsys.readouterr().out)
    assert guessed["mesh_order"] == Z and guessed["teeth_given"] is False


def test_cli_diagnose_table_and_errors(modulated_result, capsys):
    from flexgear import cli
    args = ["diagnose", str(modulated_result), "--channel", "mesh/pair/normal", "--shaft", "input"]
    assert cli.main(args + ["--teeth", "23", "--settle", "1.0"]) == 0
    text = capsys.readouterr().out
    assert "29 revolutions" in text and "FM0" in text and "FM4" in text and "NA4" in text and "SER 0.2" in text
    table = text.splitlines()
    first = table.index(next(ln for ln in table if ln.strip().startswith("harmonic"))) + 1
    assert table[first].split()[:2] == ["1", "23"]  # the modulated harmonic first
    assert "order 22: 2 N" in table[first] or "order 24: 2 N" in table[first]
    assert cli.main(["diagnose", str(modulated_result), "--channel", "mesh/pair/tangential", "--shaft", "input"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "--channel" in err
    assert cli.main(["diagnose", str(modulated_result), "--channel", "mesh/pair/normal", "--shaft", "output"]) == 2
    assert "--shaft" in capsys.readouterr().err
    assert cli.main(args + ["--teeth", "23", "--settle", "3.85"]) == 2
    assert "--settle" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        cli.main(args + ["--teeth", "0"])
    assert exc.value.code == 2
