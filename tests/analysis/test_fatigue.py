"""Tests of flexgear.analysis.fatigue: rainflow counting, mean-stress corrections,
(P-)S-N curve, Palmgren-Miner damage and the duty-cycle life.

Reference numbers:

* rainflow: the worked example of ASTM E1049-85 (reapproved 2017), "Standard
  Practices for Cycle Counting in Fatigue Analysis", §5.4.4 (rainflow counting):
  the history -2, 1, -3, 5, -1, 3, -4, 4, -2 counts ranges 3 (0.5), 4 (1.5), 6 (0.5),
  8 (1.0), 9 (0.5) cycles. The same series and counts are the reference of the
  ``rainflow`` package's own test suite (iamlikeme/rainflow, tests/test_rainflow.py:
  "series and corresponding cycle counts from ASTM E1049-85").
* every other expected value is computed by hand below from the closed forms
  N = N_ref (S/S_ref)^(−k) (Basquin), D = Σ n/N (Miner), σ_a/(1 − σ_m/σ_u)
  (Goodman), σ_a/(1 − (σ_m/σ_u)²) (Gerber) and z_0.1 = Φ⁻¹(0.1) = −1.2815515655446004
  (standard normal table).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from flexgear.analysis.fatigue import (
    Cycles,
    SNCurve,
    equivalent_amplitude,
    extrapolate_life,
    miner_damage,
    rainflow_cycles,
)

MPA = 1e6
# median curve through (400 MPa, 2e6 cycles), slope 8, knee at 300 MPa
S_REF, N_REF, K, S_E = 400 * MPA, 2e6, 8.0, 300 * MPA


def basquin(s: float) -> float:
    """Hand value N = N_ref (S/S_ref)^(−k) [cycles]."""
    return N_REF * (s / S_REF) ** (-K)


def constant_amplitude(amplitude: float, n: float, mean: float = 0.0) -> Cycles:
    return Cycles(range_=[2 * amplitude], mean=[mean], count=[n])


def counts_by_range(cycles: Cycles) -> dict[float, float]:
    out: dict[float, float] = {}
    for rng, cnt in zip(np.round(cycles.range_, 9), cycles.count):
        out[float(rng)] = out.get(float(rng), 0.0) + float(cnt)
    return out


def test_astm_e1049_rainflow_example():
    cycles = rainflow_cycles(np.array([-2, 1, -3, 5, -1, 3, -4, 4, -2], dtype=float) * MPA)
    expected = {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}  # ASTM E1049-85 §5.4.4
    assert counts_by_range(Cycles(cycles.range_ / MPA, cycles.mean, cycles.count)) == expected
    assert cycles.total == 4.0
    np.testing.assert_array_equal(cycles.amplitude, cycles.range_ / 2)
    # the one full cycle is -1 -> 3 (range 4, mean +1)
    full = cycles.count == 1.0
    assert cycles.range_[full].tolist() == [4 * MPA] and cycles.mean[full].tolist() == [1 * MPA]


def test_short_or_constant_history_has_no_cycles():
    for history in ([], [5.0], [3.0, 3.0, 3.0]):
        cycles = rainflow_cycles(history)
        assert len(cycles) == 0
        result = miner_damage(cycles, SNCurve(S_REF, N_REF, K, S_E))
        assert result.damage == 0.0 and result.life_repeats == math.inf


def test_miner_constant_amplitude_equals_n_over_n():
    curve = SNCurve(S_REF, N_REF, K, S_E)
    s, n = 450 * MPA, 12345.0
    result = miner_damage(constant_amplitude(s, n), curve)
    hand = n / (2e6 * (450 / 400) ** -8)
    assert result.damage == pytest.approx(hand, rel=1e-12)
    assert result.life_repeats == pytest.approx(1 / hand, rel=1e-12)
    assert result.bins.count.sum() == n
    assert result.bins.share.sum() == pytest.approx(1.0, rel=1e-12)


def test_below_endurance_knee_vs_elementary_miner_vs_haibach():
    s, n = 250 * MPA, 1e5  # below S_e = 300 MPa
    with_knee = miner_damage(constant_amplitude(s, n), SNCurve(S_REF, N_REF, K, S_E, knee=True))
    assert with_knee.damage == 0.0 and with_knee.life_repeats == math.inf
    elementary = miner_damage(constant_amplitude(s, n), SNCurve(S_REF, N_REF, K, S_E, knee=False))
    assert elementary.damage == pytest.approx(n / (2e6 * (250 / 400) ** -8), rel=1e-12)
    # Haibach: N = N_e (S/S_e)^(−k2) with N_e = N(S_e) on the Basquin line
    haibach = SNCurve(S_REF, N_REF, K, S_E, k2=2 * K - 1)
    n_e = 2e6 * (300 / 400) ** -8
    assert haibach.n_knee == pytest.approx(n_e, rel=1e-12)
    assert haibach.cycles_to_failure(s) == pytest.approx(n_e * (250 / 300) ** -15, rel=1e-12)
    # at and above the knee all three variants are the Basquin line
    assert SNCurve(S_REF, N_REF, K, S_E).cycles_to_failure(S_E) == pytest.approx(n_e, rel=1e-12)


def test_psn_survival_shift():
    sigma = 0.25
    curve = SNCurve(S_REF, N_REF, K, S_E, log10_std=sigma)
    s = 420 * MPA
    median = basquin(s)
    assert curve.cycles_to_failure(s, survival=0.5) == median  # exactly the median curve
    assert curve.cycles_to_failure(s, survival=0.9) == pytest.approx(
        median * 10 ** (-1.2815515655446004 * sigma), rel=1e-12
    )
    # survival 0.1 mirrors it
    assert curve.cycles_to_failure(s, survival=0.1) == pytest.approx(
        median * 10 ** (1.2815515655446004 * sigma), rel=1e-12
    )
    d90 = miner_damage(constant_amplitude(s, 1000.0), curve, survival=0.9).damage
    assert d90 == pytest.approx(1000.0 / (median * 10 ** (-1.2815515655446004 * sigma)), rel=1e-12)
    with pytest.raises(ValueError):
        curve.cycles_to_failure(s, survival=1.0)


def test_goodman_gerber_hand_values():
    amp, mean, su = 200 * MPA, 300 * MPA, 1000 * MPA
    goodman = float(equivalent_amplitude(amp, mean, su, "goodman"))
    gerber = float(equivalent_amplitude(amp, mean, su, "gerber"))
    assert goodman == pytest.approx(200 / 0.7 * MPA, rel=1e-12)  # 285.714 MPa
    assert gerber == pytest.approx(200 / 0.91 * MPA, rel=1e-12)  # 219.780 MPa
    assert goodman >= gerber
    means = np.linspace(1, 999, 50) * MPA
    assert np.all(equivalent_amplitude(amp, means, su, "goodman") >= equivalent_amplitude(amp, means, su, "gerber"))
    # conventions: compressive mean -> no correction; mean >= ultimate -> static failure
    assert float(equivalent_amplitude(amp, -300 * MPA, su, "goodman")) == amp
    assert float(equivalent_amplitude(amp, -300 * MPA, su, "gerber")) == amp
    assert float(equivalent_amplitude(amp, su, su, "goodman")) == math.inf
    assert float(equivalent_amplitude(amp, mean, su, "none")) == amp


def test_miner_uses_mean_correction():
    curve = SNCurve(S_REF, N_REF, K, S_E)
    cyc = constant_amplitude(250 * MPA, 10.0, mean=300 * MPA)
    goodman = miner_damage(cyc, curve, ultimate=1000 * MPA, mean_correction="goodman")
    # Goodman: 250 / (1 - 0.3) = 357.1 MPa, above the 300 MPa knee
    assert goodman.damage == pytest.approx(10.0 / basquin(250 / 0.7 * MPA), rel=1e-12)
    assert goodman.mean_correction == "goodman"
    # no ultimate -> no correction: 250 MPa is below the knee
    plain = miner_damage(cyc, curve)
    assert plain.damage == 0.0 and plain.mean_correction == "none"
    failed = miner_damage(constant_amplitude(200 * MPA, 1.0, mean=1000 * MPA), curve, ultimate=1000 * MPA)
    assert failed.damage == math.inf and failed.life_repeats == 0.0


def test_duty_cycle_life():
    life = extrapolate_life(
        damage_per_block={"gear1": 1e-6, "gear2": 4e-6},
        block_duration_s={"gear1": 10.0, "gear2": 20.0},
        duty_share={"gear1": 0.75, "gear2": 0.25},
        vehicle_speed_m_s=20.0,
    )
    rate = 0.75 * 1e-6 / 10 + 0.25 * 4e-6 / 20  # 1.25e-7 per second
    assert life.damage_rate == pytest.approx(rate, rel=1e-12)
    assert life.hours == pytest.approx(1 / rate / 3600, rel=1e-12)  # 2222.2 h
    assert life.block_share == pytest.approx({"gear1": 0.6, "gear2": 0.4}, rel=1e-12)
    assert life.km == pytest.approx(life.hours * 3600 * 20.0 / 1000, rel=1e-12)  # 160 000 km
    none = extrapolate_life({"a": 0.0}, {"a": 1.0}, {"a": 1.0})
    assert none.hours == math.inf and none.km is None
    with pytest.raises(ValueError):
        extrapolate_life({"a": 1.0}, {"b": 1.0}, {"a": 1.0})


def test_sine_history_counts_and_damage():
    amp, n, per = 450 * MPA, 50, 40
    j = np.arange(n * per + 1)
    curve = SNCurve(S_REF, N_REF, K, S_E)
    # starting at a peak: 2n half cycles of range 2A = n cycles exactly
    cos = rainflow_cycles(amp * np.cos(2 * np.pi * j / per))
    np.testing.assert_allclose(cos.range_, 2 * amp, rtol=1e-12)
    assert np.all(cos.count == 0.5) and cos.total == n
    d_cos = miner_damage(cos, curve, ultimate=1483 * MPA)
    assert d_cos.damage == pytest.approx(n / basquin(amp), rel=1e-12)
    # starting at zero: the package counts n - 0.5 cycles of range 2A plus two half
    # cycles of range A (0 -> +A at the start, -A -> 0 at the end, means ±A/2)
    sin = rainflow_cycles(amp * np.sin(2 * np.pi * j / per))
    big = np.isclose(sin.range_, 2 * amp, rtol=1e-9)
    assert sin.count[big].sum() == n - 0.5
    np.testing.assert_allclose(sin.range_[~big], amp, rtol=1e-9)
    np.testing.assert_allclose(np.sort(sin.mean[~big]), [-amp / 2, amp / 2], rtol=1e-9)
    assert sin.count[~big].tolist() == [0.5, 0.5]
    # the small halves (amplitude 225 MPa, Goodman 225/(1-225/1483) = 265 MPa) are below the knee
    d_sin = miner_damage(sin, curve, ultimate=1483 * MPA)
    assert d_sin.damage == pytest.approx((n - 0.5) / basquin(amp), rel=1e-12)


def test_from_ultimate_estimate_20cr2ni4a():
    su = 1483 * MPA
    curve = SNCurve.from_ultimate(su)
    assert curve.s_ref == pytest.approx(0.9 * su) and curve.n_ref == 1e3
    assert curve.endurance == pytest.approx(700 * MPA)  # Shigley eq. 6-8 cap for S_ut > 1400 MPa
    assert curve.n_knee == pytest.approx(1e6, rel=1e-12)
    assert curve.k == pytest.approx(3 / math.log10(0.9 * 1483 / 700), rel=1e-12)
    shear = SNCurve.from_ultimate(su, shear=True)
    assert shear.s_ref == pytest.approx(0.9 * su / math.sqrt(3), rel=1e-12)
    assert shear.endurance == pytest.approx(700 * MPA / math.sqrt(3), rel=1e-12)
    assert shear.k == pytest.approx(curve.k, rel=1e-12)
    # uncapped: 0.5 S_ut
    assert SNCurve.from_ultimate(1000 * MPA).endurance == pytest.approx(500 * MPA)


def test_from_basquin():
    sf, b = 1800 * MPA, -0.09
    curve = SNCurve.from_basquin(sf, b, endurance=300 * MPA)
    s = 600 * MPA
    assert curve.cycles_to_failure(s) == pytest.approx(0.5 * (600 / 1800) ** (1 / b), rel=1e-12)
