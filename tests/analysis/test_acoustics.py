"""Tests of flexgear.analysis.acoustics: ERP and surface velocity, power spectra,
IEC 61260-1 one-third-octave bands and levels.

References: the air constants from the ideal gas (ρ = p/(RT), c = √(γRT), ISO 2533
R and γ); the IEC 61260-1 nominal mid-band frequencies 25 Hz … 20 kHz typed from
the standard's table; Parseval (band powers add up to the time-domain mean square,
computed here from the samples, not from a spectrum); a tone of amplitude A has
the mean square A²/2; level definitions re 1 pW and 1 nm/s.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from flexgear.analysis import acoustics as ac
from flexgear.analysis.spectrum import amplitude_spectrum

FS = 48000.0   # Hz
N = 48000      # 1 s: df = 1 Hz

#: IEC 61260-1:2014 nominal one-third-octave mid-band frequencies [Hz], 25 Hz … 20 kHz.
IEC_NOMINAL = (25, 31.5, 40, 50, 63, 80, 100, 125, 160, 200, 250, 315, 400, 500, 630, 800,
               1000, 1250, 1600, 2000, 2500, 3150, 4000, 5000, 6300, 8000, 10000, 12500, 16000, 20000)


def _t(n=N, fs=FS):
    return np.arange(n) / fs


def _ms_db(y, ref=1.0):
    """Broadband level of samples from the time domain: 10 log10(mean(y²) / ref²)."""
    return 10.0 * math.log10(float(np.mean(np.asarray(y) ** 2)) / ref ** 2)


# --------------------------------------------------------------------------- #
# constants and levels
# --------------------------------------------------------------------------- #
def test_air_constants_are_the_ideal_gas_values_at_20_degrees():
    rho = ac.AIR_PRESSURE / (ac.AIR_GAS_CONSTANT * ac.AIR_TEMPERATURE)
    c = math.sqrt(ac.AIR_GAMMA * ac.AIR_GAS_CONSTANT * ac.AIR_TEMPERATURE)
    assert ac.RHO_AIR == pytest.approx(rho, rel=2e-4)  # 1.2041 kg/m³
    assert ac.C_AIR == pytest.approx(c, rel=2e-4)      # 343.23 m/s
    assert ac.RHO_C_AIR == pytest.approx(413.2, abs=0.05)


def test_levels_re_the_iso_references():
    assert ac.W_REF == 1e-12 and ac.V_REF == 1e-9
    assert ac.erp_level(1e-12) == pytest.approx(0.0, abs=1e-12)
    assert ac.erp_level(1.0) == pytest.approx(120.0, abs=1e-12)
    assert ac.velocity_level(1e-9) == pytest.approx(0.0, abs=1e-12)
    assert ac.velocity_level(1e-3) == pytest.approx(120.0, abs=1e-12)
    assert ac.velocity_level(1e-3, v_ref=ac.V_REF_AIR) == pytest.approx(20 * math.log10(1e-3 / 5e-8), abs=1e-12)
    assert ac.energetic_sum([80.0, 80.0]) == pytest.approx(80.0 + 10 * math.log10(2.0), abs=1e-12)
    assert ac.erp_level(0.0) == -math.inf


def test_erp_level_equals_velocity_level_re_5e8_plus_area_term():
    """Uniform v_n over area S: L_W = L_v(re 5e-8 m/s) + 10 log10(S/1 m²) + 0.14 dB."""
    v, areas = 3e-4, np.array([0.02, 0.05, 0.03])
    v_n = np.full((1, 3), v)
    lw = ac.erp_level(ac.erp(v_n, areas))[0]
    lv = ac.velocity_level(ac.surface_velocity_rms(v_n, areas), v_ref=ac.V_REF_AIR)[0]
    offset = 10 * math.log10(ac.RHO_C_AIR * ac.V_REF_AIR ** 2 / ac.W_REF)
    assert offset == pytest.approx(0.141, abs=0.001)
    assert lw - lv - 10 * math.log10(areas.sum()) == pytest.approx(offset, abs=1e-12)


def test_erp_and_surface_rms_of_two_points():
    v_n = np.array([[1e-3, 2e-3], [-3e-3, 0.0], [0.0, 0.0]])
    areas = np.array([0.5, 1.5])
    assert np.allclose(ac.erp(v_n, areas, rho_c=400.0),
                       [400.0 * (0.5e-6 + 6e-6), 400.0 * 4.5e-6, 0.0], rtol=1e-14, atol=0.0)
    assert np.allclose(ac.surface_velocity_rms(v_n, areas),
                       [math.sqrt(6.5e-6 / 2.0), math.sqrt(4.5e-6 / 2.0), 0.0], rtol=1e-14, atol=0.0)
    with pytest.raises(ValueError):
        ac.erp(v_n, areas[:1])


# --------------------------------------------------------------------------- #
# bands
# --------------------------------------------------------------------------- #
def test_band_centres_round_to_the_iec_nominal_frequencies():
    bands = ac.third_octave_bands(25.0, 20000.0)
    assert len(bands) == 30
    assert np.array_equal(bands.index, np.arange(-16, 14))
    assert np.allclose(bands.centre, 1000.0 * 10.0 ** (bands.index / 10.0), rtol=1e-15)
    assert np.array_equal(bands.nominal, np.array(IEC_NOMINAL, dtype=float))
    assert np.array_equal(ac.nominal_frequency(bands.centre), np.array(IEC_NOMINAL, dtype=float))
    assert bands.labels[:3] == ["25", "31.5", "40"] and bands.labels[-2:] == ["16000", "20000"]
    # base 10, not base 2: 31.5 Hz is 1000·10^(-1.5) = 31.62 Hz, not 1000·2^(-5) = 31.25 Hz
    assert bands.centre[1] == pytest.approx(31.6227766016838, rel=1e-14)


def test_nominal_frequencies_repeat_every_decade():
    x = np.arange(-40, -30)  # 0.1 … 0.8 Hz
    assert np.allclose(ac.nominal_frequency(ac.band_centre(x)), np.array(IEC_NOMINAL[6:16]) / 1000.0,
                       rtol=1e-15)


def test_band_edges():
    bands = ac.third_octave_bands(25.0, 20000.0)
    assert np.allclose(bands.upper / bands.centre, 10.0 ** 0.05, rtol=1e-14)
    assert np.allclose(bands.centre / bands.lower, 10.0 ** 0.05, rtol=1e-14)
    assert np.allclose(bands.upper[:-1], bands.lower[1:], rtol=1e-14)  # contiguous
    assert bands.lower[16] == pytest.approx(891.2509381337456, rel=1e-14)   # the 1 kHz band
    assert bands.upper[16] == pytest.approx(1122.018454301963, rel=1e-14)
    assert np.array_equal(ac.band_index(bands.centre), bands.index)
    assert np.array_equal(ac.band_index(bands.lower * (1 + 1e-9)), bands.index)
    assert np.array_equal(ac.band_index(bands.upper * (1 - 1e-9)), bands.index)


# --------------------------------------------------------------------------- #
# Parseval: band powers add up to the mean square
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("split", ac.SPLITS)
def test_random_signal_bands_sum_to_the_mean_square(split):
    rng = np.random.default_rng(11)
    y = 0.3 + 2e-3 * rng.standard_normal(N)  # [m/s], with a mean
    spec = ac.power_spectrum(_t(), y, detrend=None)
    assert spec.total == pytest.approx(float(np.mean(y ** 2)), rel=1e-12)  # DC included
    bl = ac.band_levels(spec, ac.V_REF ** 2, split=split)
    # the default bands take every bin but DC
    assert bl.outside == pytest.approx(spec.power[0], rel=1e-9)
    assert np.all(bl.complete[1:-1])
    ac_part = y - y.mean()
    assert np.sum(bl.power) == pytest.approx(float(np.mean(ac_part ** 2)), rel=1e-10)
    broadband = _ms_db(ac_part, ac.V_REF)
    assert abs(ac.energetic_sum(bl.level) - broadband) < 1e-9  # brief: 0.1 dB
    assert abs(bl.overall_level - broadband) < 1e-9
    # mean removed (the default): nothing outside the bands
    bl2 = ac.band_levels(ac.power_spectrum(_t(), y), ac.V_REF ** 2, split=split)
    assert abs(bl2.outside) < 1e-12 * bl2.total
    assert abs(bl2.broadband_level - broadband) < 1e-9


def test_random_signal_hann_bands_sum_to_the_mean_square_statistically():
    """A taper weights the samples: Σ P_k = Σ (w y)² / Σ w², the mean square only in
    expectation. White noise, N = 2^17: relative std √(2 Σw⁴ / (Σw²)²) = 0.54 %
    (0.024 dB); 0.1 dB is 4 of them."""
    rng = np.random.default_rng(5)
    n = 1 << 17
    y = rng.standard_normal(n)
    bl = ac.band_levels(ac.power_spectrum(_t(n), y, window="hann"), 1.0)
    assert abs(bl.overall_level - _ms_db(y - y.mean())) < 0.1


def test_pure_tone_at_1khz_is_in_the_1000_hz_band():
    amp = 2e-3  # [m/s]
    y = amp * np.sin(2 * np.pi * 1000.0 * _t() + 0.3)
    for window in ("rectangular", "hann", "blackmanharris"):
        spec = ac.power_spectrum(_t(), y, window=window)
        assert spec.total == pytest.approx(amp ** 2 / 2, rel=1e-12)  # on a bin: exact for every window
        bl = ac.band_levels(spec, ac.V_REF ** 2, bands=ac.third_octave_bands())
        k = list(bl.bands.nominal).index(1000.0)
        assert bl.power[k] == pytest.approx(amp ** 2 / 2, rel=1e-12)
        assert bl.level[k] == pytest.approx(20 * math.log10(amp / math.sqrt(2) / 1e-9), abs=1e-9)
        assert abs(ac.energetic_sum(bl.level) - _ms_db(y, ac.V_REF)) < 1e-9
    # between bins, Hann: its leakage 100 bins away is negligible
    y = amp * np.sin(2 * np.pi * 1003.37 * _t())
    bl = ac.band_levels(ac.power_spectrum(_t(), y, window="hann"), 1.0, bands=ac.third_octave_bands())
    k = list(bl.bands.nominal).index(1000.0)
    assert bl.power[k] / np.sum(bl.power) > 1.0 - 1e-6


def test_edge_bin_split():
    """A tone on the bin at 1122 Hz straddles the 1 kHz band's upper edge 1122.018 Hz:
    proportional gives the 1 kHz band the bin's share below the edge,
    (1122.018 − 1121.5) / 1 Hz; centre gives it the whole bin."""
    y = np.cos(2 * np.pi * 1122.0 * _t())
    spec = ac.power_spectrum(_t(), y)
    bands = ac.third_octave_bands()
    k = list(bands.nominal).index(1000.0)
    prop = ac.band_levels(spec, 1.0, bands, split="proportional")
    centre = ac.band_levels(spec, 1.0, bands, split="centre")
    share = bands.upper[k] - 1121.5
    assert prop.power[k] == pytest.approx(0.5 * share, rel=1e-9)
    assert prop.power[k + 1] == pytest.approx(0.5 * (1.0 - share), rel=1e-9)
    assert centre.power[k] == pytest.approx(0.5, rel=1e-12) and centre.power[k + 1] == 0.0


def test_power_spectrum_is_the_amplitude_spectrum_squared_over_two():
    """On-bin tones, rectangular: P_k = a_k² / 2 with a_k the amplitude spectrum
    (flexgear.analysis.spectrum); the 2-D form transforms each column the same."""
    t = _t(4800)
    y = 1.5 * np.cos(2 * np.pi * 250.0 * t) + 0.4 * np.sin(2 * np.pi * 3000.0 * t)
    spec = ac.power_spectrum(t, y)
    amp = amplitude_spectrum(t, y, window="rectangular")
    assert np.allclose(spec.power[1:-1], amp.amplitude[1:-1] ** 2 / 2, rtol=1e-12, atol=1e-28)
    both = ac.power_spectrum(t, np.column_stack([y, 2 * y]))
    assert np.allclose(both.power, [spec.power, 4 * spec.power], rtol=1e-12, atol=1e-28)
    assert spec.psd[250 // 10] == pytest.approx(1.5 ** 2 / 2 / spec.df, rel=1e-12)


# --------------------------------------------------------------------------- #
# surface spectra and band levels
# --------------------------------------------------------------------------- #
def _three_points():
    t = _t(9600)
    areas = np.array([0.02, 0.05, 0.01])  # [m²]
    amps = np.array([1e-3, 4e-4, 2e-3])   # [m/s]
    freqs = np.array([100.0, 1000.0, 4000.0])
    v_n = amps * np.sin(2 * np.pi * freqs * t[:, None])
    return t, v_n, areas, amps, freqs


def test_erp_bands_of_three_tones():
    t, v_n, areas, amps, freqs = _three_points()
    bands = ac.third_octave_bands()
    bl = ac.erp_band_levels(t, v_n, areas, bands=bands)
    assert bl.unit == "W" and bl.ref_power == 1e-12
    for a, amp, f in zip(areas, amps, freqs):
        k = list(bands.nominal).index(f)
        assert bl.power[k] == pytest.approx(ac.RHO_C_AIR * a * amp ** 2 / 2, rel=1e-12)
    # Parseval: the spectrum and the bands hold the time-mean ERP
    spec = ac.erp_spectrum(t, v_n, areas, detrend=None)
    assert spec.unit == "W" and spec.total == pytest.approx(float(np.mean(ac.erp(v_n, areas))), rel=1e-12)
    assert np.sum(bl.power) == pytest.approx(float(np.mean(ac.erp(v_n, areas))), rel=1e-12)
    assert abs(bl.overall_level - ac.erp_level(np.mean(ac.erp(v_n, areas)))) < 1e-9


def test_velocity_bands_of_three_tones_and_chunking():
    t, v_n, areas, amps, freqs = _three_points()
    bl = ac.velocity_band_levels(t, v_n, areas, bands=ac.third_octave_bands())
    rms = ac.surface_velocity_rms(v_n, areas)
    assert np.sum(bl.power) == pytest.approx(float(np.mean(rms ** 2)), rel=1e-12)
    assert abs(bl.overall_level - ac.velocity_level(math.sqrt(np.mean(rms ** 2)))) < 1e-9
    one = ac.surface_spectrum(t, v_n, areas, chunk=1)
    full = ac.surface_spectrum(t, v_n, areas)
    # bins with a tone agree to 1e-13; the others hold FFT round-off ~1e-30 of the tones
    assert np.allclose(one.power, full.power, rtol=1e-13, atol=1e-20 * full.total)
    with pytest.raises(ValueError):
        ac.band_levels(ac.power_spectrum(t, v_n), 1.0)  # one signal at a time
