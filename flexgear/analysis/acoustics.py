"""Radiated-noise measures of a vibrating surface: ERP, surface velocity, 1/3-octave bands.

The inputs are normal velocities v_n,i(t) of surface points with areas A_i
(:class:`flexgear.fe.surface.Surface`: ``normal_velocity`` of the nodal velocities,
``areas``), sampled uniformly in time as arrays (samples, points). This module gives

:func:`surface_velocity_rms`, :func:`erp`
    the area-weighted spatial RMS of the normal velocity and the equivalent radiated
    power at every sample (the channels ``housing/surface_velocity_rms`` [m/s] and
    ``housing/erp`` [W]);
:func:`power_spectrum`, :func:`surface_spectrum`, :func:`erp_spectrum`
    one-sided power spectra whose bins add up to the mean square (Parseval), of a
    signal, of the surface's normal velocity (area-weighted mean over the points)
    and of its ERP;
:func:`third_octave_bands`, :func:`band_levels`, :func:`velocity_band_levels`, :func:`erp_band_levels`
    IEC 61260-1 base-10 one-third-octave bands and the band levels of a spectrum,
    with the overall (energetic sum) level;
:func:`erp_level`, :func:`velocity_level`, :func:`energetic_sum`
    levels in dB re the references below.

Equivalent radiated power
-------------------------
The sound power of a surface S vibrating with normal velocity v_n is
P = ρ c σ ∫_S ⟨v_n²⟩ dA with σ the radiation efficiency (Cremer, Heckl & Petersson,
"Structure-Borne Sound", 3rd ed., Springer, 2005, on sound radiation). The ERP sets
σ = 1, every surface element radiating as a piece of a plane wave of impedance ρc:

    ERP(t) = ρ c Σ_i A_i v_n,i(t)²

an upper-bound-like estimate, close to the radiated power above the coincidence
frequency, too high well below it (Fritze, Marburg & Hardtke, "Estimation of
radiated sound power: a case study on common approximation methods", Acta
Acustica united with Acustica 95(5), 833–842, 2009). Its time mean is the
ERP of the run; its spectrum is ρ c Σ_i A_i |V_n,i(f)|², computed from the
points' spectra (:func:`surface_spectrum`) — not from the ERP time series, which
is quadratic in v_n (its FFT shows sum and difference frequencies).

Air: ρ = 1.204 kg/m³ and c = 343.2 m/s, dry air at 20 °C (293.15 K) and
101.325 kPa as an ideal gas, ρ = p / (R T), c = √(γ R T) with R = 287.05287
J/(kg·K) and γ = 1.4 (ISO 2533:1975, "Standard Atmosphere"); ρ c = 413.2 Pa·s/m.

Levels and references
---------------------
* ERP (sound power) level L_W = 10 log10(ERP / W₀), W₀ = 1 pW = 1e-12 W (ISO
  80000-8:2020, "Quantities and units — Part 8: Acoustics", and ISO 1683:2015,
  the reference used by the sound power standards such as ISO 3744:2010).
* Velocity level L_v = 20 log10(v_rms / v₀) = 10 log10(v² / v₀²), v₀ = 1 nm/s =
  1e-9 m/s (ISO 1683:2015, "Acoustics — Preferred reference values for acoustical
  and vibratory levels"), the default. :data:`V_REF_AIR` = 5e-8 m/s is an
  alternative in use for surface velocities: ρ c v₀² = 1.03 pW/m², so a surface of
  area A with uniform velocity level L_v re 5e-8 m/s has the ERP level
  L_W = L_v + 10 log10(A / 1 m²) + 0.14 dB. Always state the reference.

Power spectrum (Parseval)
-------------------------
With N samples y_n (detrended), window w_n and X_k = Σ w_n y_n e^{-2πi kn/N}, the
power in bin k = 0 … N//2 is

    P_k = c_k |X_k|² / (N Σ w_n²),     c_k = 2 for 0 < k < N/2, else 1

(Heinzel, Rüdiger & Schilling, "Spectrum and spectral density estimation by the
Discrete Fourier transform (DFT), including a comprehensive list of window
functions and some new flat-top windows", Max-Planck-Institut für
Gravitationsphysik, 2002, on scaling: P_k is the PSD times the bin width f_s/N),
so that by Parseval's relation for the DFT, Σ_n |y_n|² = (1/N) Σ_k |X_k|²
(Oppenheim & Schafer, "Discrete-Time Signal Processing", 3rd ed., 2010, properties
of the DFT)::

    Σ_k P_k = Σ_n (w_n y_n)² / Σ_n w_n²

— for the rectangular window (the default) exactly the mean square of the
samples, for a taper its window-weighted mean square (the same in expectation for
a stationary signal). P_k is computed from the amplitude spectrum of
:mod:`flexgear.analysis.spectrum` (same windows, detrending, time window).

One-third-octave bands
----------------------
IEC 61260-1:2014, "Electroacoustics — Octave-band and fractional-octave-band
filters — Part 1: Specifications", base-10 system: octave ratio G = 10^(3/10),
reference frequency f_r = 1000 Hz, bandwidth designator b = 3 (odd), so the exact
mid-band frequencies and band edges are

    f_m = f_r G^(x/3) = 1000 · 10^(x/10) Hz,    f_1,2 = f_m G^(∓1/6) = f_m · 10^(∓1/20)

for integer band numbers x (x = 0: 1000 Hz; x = −16: 25 Hz; x = 13: 20 kHz).
Adjacent bands share their edges. The nominal mid-band frequencies that label
them are the exact ones rounded to the ISO 266:1997 ("Acoustics — Preferred
frequencies") R10 series 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8 × 10^k, as in
IEC 61260-1's table of nominal frequencies (:func:`nominal_frequency`).

Band power from a spectrum: bin k ≥ 1 stands for the frequency interval
[(k − ½) df, (k + ½) df] (the last one ends at f_s/2), its power spread uniformly
over it; a band gets the power of the bins inside it and, with
``split="proportional"`` (default), the share of an edge bin that lies inside it
(by frequency overlap); ``split="centre"`` gives every bin wholly to the band that
contains its centre frequency k df. Either way every bin's power goes to exactly
one band or is split between two, so the band powers of bands that cover
(df/2, f_s/2] add up to the spectrum's total less its DC bin: the band levels
summed energetically equal the broadband level (with the mean removed, the
default, the DC bin is zero). The DC bin (a line at 0 Hz) belongs to no band.
A band needs several bins to be resolved: df well below its width 0.23 f_m.

Units: SI — time [s], frequency [Hz], velocity [m/s], area [m²], power [W],
levels [dB].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexgear.analysis.spectrum import (
    _amplitudes,
    _detrended,
    _spacing,
    _window,
    _window_name,
    window_samples,
)
from flexgear.results.result import _readonly as readonly_view

__all__ = [
    "reduced_surface_power",
    "AIR_GAMMA",
    "AIR_GAS_CONSTANT",
    "AIR_PRESSURE",
    "AIR_TEMPERATURE",
    "BAND_REFERENCE_HZ",
    "C_AIR",
    "RHO_AIR",
    "RHO_C_AIR",
    "R10_SERIES",
    "SPLITS",
    "V_REF",
    "V_REF_AIR",
    "W_REF",
    "BandLevels",
    "PowerSpectrum",
    "ThirdOctaveBands",
    "band_centre",
    "band_index",
    "band_levels",
    "energetic_sum",
    "erp",
    "erp_band_levels",
    "erp_spectrum",
    "erp_level",
    "nominal_frequency",
    "power_spectrum",
    "surface_spectrum",
    "surface_velocity_rms",
    "third_octave_bands",
    "velocity_band_levels",
    "velocity_level",
]

# --------------------------------------------------------------------------- #
# constants
# --------------------------------------------------------------------------- #
#: Reference state of the air: 20 °C [K] and standard pressure [Pa].
AIR_TEMPERATURE = 293.15
AIR_PRESSURE = 101325.0
#: Specific gas constant of dry air [J/(kg·K)] and its ratio of specific heats [-]
#: (ISO 2533:1975).
AIR_GAS_CONSTANT = 287.05287
AIR_GAMMA = 1.4
#: Density of air [kg/m³] at 20 °C, 101.325 kPa: p / (R T) = 1.2041.
RHO_AIR = 1.204
#: Speed of sound in air [m/s] at 20 °C: √(γ R T) = 343.23.
C_AIR = 343.2
#: Characteristic impedance of air ρ c [Pa·s/m = kg/(m²·s)], 413.2.
RHO_C_AIR = RHO_AIR * C_AIR

#: Reference sound power W₀ [W] (ISO 80000-8:2020, ISO 1683:2015).
W_REF = 1e-12
#: Reference vibration velocity v₀ [m/s] (ISO 1683:2015).
V_REF = 1e-9
#: Alternative velocity reference [m/s]: ρ c (5e-8 m/s)² ≈ 1 pW/m² (module docstring).
V_REF_AIR = 5e-8

#: ISO 266 R10 preferred numbers, the mantissas of the nominal band frequencies.
R10_SERIES = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)
#: IEC 61260-1 base-10 reference frequency [Hz] and one-third-octave step 10^(1/10).
BAND_REFERENCE_HZ = 1000.0
#: How the power of a bin that straddles a band edge is shared.
SPLITS = ("proportional", "centre")

_MAX_CHUNK_VALUES = 1 << 22  # samples × points transformed at once by surface_spectrum


def _readonly(a) -> np.ndarray:
    return readonly_view(np.asarray(a))


# --------------------------------------------------------------------------- #
# 1. Surface measures over time
# --------------------------------------------------------------------------- #
def _surface_arrays(v_n, areas) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(v_n, dtype=float)
    a = np.asarray(areas, dtype=float)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"areas must be a non-empty 1-D array, got shape {a.shape}")
    if not (np.all(np.isfinite(a)) and np.all(a >= 0.0) and a.sum() > 0.0):
        raise ValueError("areas must be finite, >= 0 and not all zero [m²]")
    if v.shape[-1:] != a.shape:
        raise ValueError(f"v_n must have the points on its last axis, shape (..., {a.size}); got {v.shape}")
    return v, a


def surface_velocity_rms(v_n, areas) -> np.ndarray:
    """Area-weighted spatial RMS of the normal velocity at every sample [m/s].

    v_rms(t) = √( Σ_i A_i v_n,i(t)² / Σ_i A_i ), the surface-averaged mean square
    ⟨v_n²⟩ of Cremer, Heckl & Petersson (2005) over the points.

    Parameters
    ----------
    v_n : (..., k) normal velocities [m/s], e.g. (samples, points)
    areas : (k,) point areas [m²]

    Returns
    -------
    (...,) e.g. (samples,)
    """
    v, a = _surface_arrays(v_n, areas)
    return np.sqrt((v * v) @ a / a.sum())


def erp(v_n, areas, rho_c: float = RHO_C_AIR) -> np.ndarray:
    """Equivalent radiated power at every sample [W]: ρ c Σ_i A_i v_n,i(t)².

    Radiation efficiency 1 (Fritze, Marburg & Hardtke 2009; module docstring).

    Parameters
    ----------
    v_n : (..., k) normal velocities [m/s], e.g. (samples, points)
    areas : (k,) point areas [m²]
    rho_c : characteristic impedance of the fluid [Pa·s/m]; default air at 20 °C,
        101.325 kPa, :data:`RHO_C_AIR`

    Returns
    -------
    (...,) e.g. (samples,)
    """
    if not (math.isfinite(rho_c) and rho_c > 0.0):
        raise ValueError(f"rho_c must be a positive impedance [Pa·s/m], got {rho_c!r}")
    v, a = _surface_arrays(v_n, areas)
    return rho_c * ((v * v) @ a)


# --------------------------------------------------------------------------- #
# 2. Levels
# --------------------------------------------------------------------------- #
def _db(ratio) -> np.ndarray | float:
    with np.errstate(divide="ignore"):
        out = 10.0 * np.log10(np.asarray(ratio, dtype=float))
    return float(out) if out.ndim == 0 else out


def erp_level(power_w, w_ref: float = W_REF):
    """Sound power level L_W = 10 log10(P / W₀) [dB re W₀], W₀ = 1 pW by default
    (ISO 80000-8:2020); −inf for zero power."""
    return _db(np.asarray(power_w, dtype=float) / w_ref)


def velocity_level(v_rms, v_ref: float = V_REF):
    """Velocity level L_v = 20 log10(v_rms / v₀) [dB re v₀], v₀ = 1 nm/s by default
    (ISO 1683:2015); −inf for zero velocity."""
    v = np.asarray(v_rms, dtype=float)
    return _db((v / v_ref) ** 2)


def energetic_sum(levels, axis=None):
    """10 log10 Σ 10^(L/10) [dB]: the level of the summed powers (or mean squares)."""
    L = np.asarray(levels, dtype=float)
    return _db(np.sum(10.0 ** (L / 10.0), axis=axis))


# --------------------------------------------------------------------------- #
# 3. One-third-octave bands (IEC 61260-1:2014, base 10)
# --------------------------------------------------------------------------- #
def band_centre(x) -> np.ndarray:
    """Exact mid-band frequency f_m = 1000 · 10^(x/10) [Hz] of band number x."""
    return BAND_REFERENCE_HZ * 10.0 ** (np.asarray(x, dtype=float) / 10.0)


def band_index(freq_hz) -> np.ndarray:
    """Number x of the band with f_1 <= f < f_2 (int array), f > 0 [Hz]."""
    f = np.asarray(freq_hz, dtype=float)
    if np.any(~(f > 0.0)):
        raise ValueError("band_index needs frequencies > 0 Hz")
    return np.floor(10.0 * np.log10(f / BAND_REFERENCE_HZ) + 0.5).astype(np.int64)


def nominal_frequency(freq_hz) -> np.ndarray:
    """The ISO 266 R10 preferred frequency nearest (on a log scale) to ``freq_hz``
    [Hz]: the nominal label of an exact one-third-octave mid-band frequency
    (1000 · 10^(−5/10) = 316.2 Hz → 315 Hz)."""
    f = np.asarray(freq_hz, dtype=float)
    if np.any(~(f > 0.0)):
        raise ValueError("nominal_frequency needs frequencies > 0 Hz")
    decade = np.floor(np.log10(f))
    mantissa = np.log10(f) - decade  # in [0, 1)
    candidates = np.log10(np.append(R10_SERIES, 10.0))
    k = np.argmin(np.abs(mantissa[..., None] - candidates), axis=-1)
    decade = decade + (k == len(R10_SERIES))
    k = k % len(R10_SERIES)
    centi = np.rint(np.asarray(R10_SERIES)[k] * 100.0)  # 100 … 800, exact integers
    exponent = decade - 2.0
    # divide by a positive power of ten rather than multiply by a negative one: 3.15, not 3.1500000000000004
    return np.where(exponent >= 0, centi * 10.0 ** np.maximum(exponent, 0.0),
                    centi / 10.0 ** np.maximum(-exponent, 0.0))


@dataclass(frozen=True, eq=False)
class ThirdOctaveBands:
    """Contiguous one-third-octave bands (IEC 61260-1 base 10), ascending.

    Attributes
    ----------
    index : (n,) band numbers x
    centre : (n,) exact mid-band frequencies 1000 · 10^(x/10) [Hz]
    lower, upper : (n,) band edges centre · 10^(∓1/20) [Hz]
    nominal : (n,) nominal mid-band frequencies (labels) [Hz]
    """

    index: np.ndarray
    centre: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    nominal: np.ndarray

    def __len__(self) -> int:
        return int(self.index.size)

    @property
    def labels(self) -> list[str]:
        """Nominal frequencies as text: '25', '31.5', …, '1000', '12500'."""
        return [f"{f:g}" for f in self.nominal]


def _bands_from_index(lo: int, hi: int) -> ThirdOctaveBands:
    if hi < lo:
        raise ValueError(f"no band between band numbers {lo} and {hi}")
    x = np.arange(int(lo), int(hi) + 1)
    fm = band_centre(x)
    return ThirdOctaveBands(index=_readonly(x), centre=_readonly(fm),
                            lower=_readonly(band_centre(x - 0.5)), upper=_readonly(band_centre(x + 0.5)),
                            nominal=_readonly(nominal_frequency(fm)))


def third_octave_bands(fmin: float = 25.0, fmax: float = 20000.0) -> ThirdOctaveBands:
    """The bands whose mid-band frequencies run from the band nearest ``fmin`` to
    the band nearest ``fmax`` [Hz] (nominal or exact values; default the 30 bands
    25 Hz … 20 kHz).

    f_m = 1000 · 10^(x/10) Hz, edges f_m · 10^(∓1/20) (IEC 61260-1:2014, base 10).
    """
    if not (0.0 < fmin <= fmax < math.inf):
        raise ValueError(f"need 0 < fmin <= fmax < inf [Hz], got fmin={fmin!r}, fmax={fmax!r}")
    lo, hi = (int(np.rint(10.0 * math.log10(f / BAND_REFERENCE_HZ))) for f in (fmin, fmax))
    return _bands_from_index(lo, hi)


# --------------------------------------------------------------------------- #
# 4. Power spectra
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class PowerSpectrum:
    """A one-sided power spectrum: the mean square of a signal bin by bin.

    Attributes
    ----------
    freq : (nb,) bin frequencies k·df, k = 0 … N//2 [Hz]
    power : (..., nb) power in each bin [unit²], or for an ERP spectrum the ERP in
        each bin [W]; summed over the bins it is the (window-weighted) mean square
        (module docstring, "Parseval")
    df : bin spacing 1/(N Δt) [Hz]
    n : number of samples N
    window : canonical window name (:data:`flexgear.analysis.spectrum.WINDOWS`)
    unit : unit of ``power`` ("" when unknown)
    """

    freq: np.ndarray
    power: np.ndarray
    df: float
    n: int
    window: str
    unit: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "freq", _readonly(np.asarray(self.freq, dtype=float)))
        object.__setattr__(self, "power", _readonly(np.asarray(self.power, dtype=float)))
        if self.freq.ndim != 1 or self.power.shape[-1:] != self.freq.shape:
            raise ValueError(f"PowerSpectrum.power {self.power.shape} must end with the "
                             f"{self.freq.size} bins of freq")

    @property
    def psd(self) -> np.ndarray:
        """Power spectral density power / df [unit²/Hz]."""
        return self.power / self.df

    @property
    def total(self) -> np.ndarray | float:
        """Σ of all bins (DC included): the mean square [unit²]."""
        out = np.sum(self.power, axis=-1)
        return float(out) if np.ndim(out) == 0 else out

    @property
    def f_top(self) -> float:
        """Upper end of the last bin, f_s / 2 = N df / 2 [Hz]."""
        return 0.5 * self.n * self.df


def _uniform_samples(t, y, t0, t1) -> tuple[np.ndarray, float]:
    """The samples of y (first axis = time) in [t0, t1] and their spacing Δt [s]."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.ndim not in (1, 2) or y.shape[0] != t.size:
        raise ValueError(f"t must be 1-D and y (samples,) or (samples, points) with as many samples; "
                         f"got shapes {t.shape} and {y.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t contains non-finite values")
    sel = window_samples(t, t0, t1)
    dt = _spacing(t[sel])
    y = y[sel]
    if not np.all(np.isfinite(y)):
        raise ValueError("the signal contains non-finite samples in the window (a diverged run?)")
    return y, dt


def _bin_powers(y: np.ndarray, window: str, detrend) -> np.ndarray:
    """Power per bin (points, nb) of the columns of y (samples, points)."""
    n = y.shape[0]
    w = _window(window, n)
    amp = _amplitudes(_detrended(y.T, detrend, axis=-1), w)  # |X_k| / Σw, doubled for 0 < k < N/2
    power = amp * amp * (np.sum(w) ** 2 / (n * np.sum(w * w)))
    stop = amp.shape[-1] - 1 if n % 2 == 0 else amp.shape[-1]
    power[..., 1:stop] *= 0.5  # amplitude doubling is 4 × |X|², the one-sided power 2 × |X|²
    return power


def power_spectrum(t, y, window: str = "rectangular", t0: float | None = None,
                   t1: float | None = None, detrend: str | None = "mean", unit: str = "") -> PowerSpectrum:
    """One-sided power spectrum P_k of a uniformly sampled signal over [t0, t1].

    P_k = c_k |X_k|² / (N Σ w²) (Heinzel, Rüdiger & Schilling 2002), so Σ_k P_k is
    the mean square of the detrended samples for the rectangular window
    (Parseval) and their window-weighted mean square otherwise.

    Parameters
    ----------
    t : sample times [s], uniform within 0.1 %
    y : (samples,) or (samples, points) samples
    window : as :func:`flexgear.analysis.spectrum.amplitude_spectrum`; default
        ``"rectangular"`` (exact Parseval). Its leakage falls off slowly: a strong
        tone between bins puts up to 0.2 % of its power more than 100 bins away, which
        can swamp a weak neighbouring band; ``"hann"`` keeps that below 1e-6, and
        Parseval then holds in expectation
    t0, t1 : time window [s], inclusive
    detrend : ``"mean"`` (default), ``"linear"`` or None, before windowing
    unit : unit of ``power`` (the signal's unit squared), stored

    Returns
    -------
    PowerSpectrum
        ``power`` of shape (nb,) for 1-D y, (points, nb) for 2-D y.
    """
    name = _window_name(window)
    y, dt = _uniform_samples(t, y, t0, t1)
    n = y.shape[0]
    power = _bin_powers(y.reshape(n, -1), name, detrend)
    if y.ndim == 1:
        power = power[0]
    return PowerSpectrum(freq=np.fft.rfftfreq(n, dt), power=power, df=1.0 / (n * dt), n=n,
                         window=name, unit=unit)


def surface_spectrum(t, v_n, areas, window: str = "rectangular", t0: float | None = None,
                     t1: float | None = None, detrend: str | None = "mean",
                     chunk: int | None = None) -> PowerSpectrum:
    """Area-weighted mean power spectrum of the normal velocity of a surface.

    P_k = Σ_i A_i P_k,i / Σ_i A_i [(m/s)²] with P_k,i the power spectrum
    (:func:`power_spectrum`) of point i's v_n,i(t): summed over the bins it is the
    time mean of ``surface_velocity_rms(v_n, areas)²`` (rectangular window, no
    detrending). The ERP spectrum [W per bin] is ρ c Σ_i A_i P_k,i =
    ``rho_c * sum(areas) * power`` (:func:`erp_band_levels`).

    Parameters
    ----------
    t : (samples,) times [s]
    v_n : (samples, points) normal velocities [m/s]
    areas : (points,) areas [m²]
    window, t0, t1, detrend : as :func:`power_spectrum`
    chunk : points transformed at a time (default: about 4 M samples × points)

    Returns
    -------
    PowerSpectrum (unit "m2/s2")
    """
    name = _window_name(window)
    v = np.asarray(v_n, dtype=float)
    if v.ndim != 2:
        raise ValueError(f"v_n must be (samples, points), got shape {v.shape}")
    _, a = _surface_arrays(v, areas)
    y, dt = _uniform_samples(t, v, t0, t1)
    n = y.shape[0]
    step = int(chunk) if chunk is not None else max(1, _MAX_CHUNK_VALUES // n)
    if step < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk!r}")
    acc = np.zeros(n // 2 + 1)
    for start in range(0, y.shape[1], step):
        acc += a[start:start + step] @ _bin_powers(y[:, start:start + step], name, detrend)
    return PowerSpectrum(freq=np.fft.rfftfreq(n, dt), power=acc / a.sum(), df=1.0 / (n * dt), n=n,
                         window=name, unit="m2/s2")


def erp_spectrum(t, v_n, areas, rho_c: float = RHO_C_AIR, **kw) -> PowerSpectrum:
    """ERP spectrum ρ c Σ_i A_i P_k,i [W per bin] of a surface (unit "W").

    P_k,i is the power spectrum of point i's normal velocity (:func:`surface_spectrum`,
    whose ``kw`` — ``window``, ``t0``, ``t1``, ``detrend``, ``chunk`` — are passed
    on); summed over the bins it is the time-mean ERP (rectangular window, no
    detrending). Radiation efficiency 1 (module docstring).
    """
    if not (math.isfinite(rho_c) and rho_c > 0.0):
        raise ValueError(f"rho_c must be a positive impedance [Pa·s/m], got {rho_c!r}")
    spec = surface_spectrum(t, v_n, areas, **kw)
    total_area = float(np.sum(np.asarray(areas, dtype=float)))
    return PowerSpectrum(freq=spec.freq, power=rho_c * total_area * spec.power, df=spec.df, n=spec.n,
                         window=spec.window, unit="W")


# --------------------------------------------------------------------------- #
# 5. Band levels
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class BandLevels:
    """Band powers of a spectrum and their levels.

    Attributes
    ----------
    bands : the bands
    power : (n,) power in each band [unit of ``ref_power``]: mean square [(m/s)²]
        for a velocity, ERP [W] for an ERP spectrum
    ref_power : reference of the levels in the unit of ``power`` (v₀² or W₀)
    total : power of the whole spectrum, DC bin included
    complete : (n,) True where the band lies within the spectrum's bins
        (lower edge >= df/2, upper edge <= f_s/2); an incomplete band holds only
        the part of its range the spectrum covers
    unit : unit of ``power``
    """

    bands: ThirdOctaveBands
    power: np.ndarray
    ref_power: float
    total: float
    complete: np.ndarray
    unit: str = ""

    @property
    def level(self) -> np.ndarray:
        """Band levels 10 log10(power / ref_power) [dB] (−inf for an empty band)."""
        return _db(self.power / self.ref_power)

    @property
    def overall_level(self) -> float:
        """Energetic sum of the band levels, 10 log10(Σ power / ref_power) [dB]."""
        return _db(float(np.sum(self.power)) / self.ref_power)

    @property
    def broadband_level(self) -> float:
        """Level of the whole spectrum, 10 log10(total / ref_power) [dB]."""
        return _db(self.total / self.ref_power)

    @property
    def outside(self) -> float:
        """Power in no band: total − Σ power (the DC bin and what the bands miss)."""
        return float(self.total - np.sum(self.power))


def _cover(spectrum: PowerSpectrum) -> ThirdOctaveBands:
    """The bands from the one containing df/2 to the one containing f_s/2."""
    lo = int(band_index(0.5 * spectrum.df))
    hi = int(band_index(spectrum.f_top))
    return _bands_from_index(lo, hi)


def _band_powers(spectrum: PowerSpectrum, bands: ThirdOctaveBands, split: str) -> np.ndarray:
    """Power of each band (..., n): the bins k >= 1 with their intervals (module docstring)."""
    p = spectrum.power[..., 1:]
    cum = np.concatenate([np.zeros(p.shape[:-1] + (1,)), np.cumsum(p, axis=-1)], axis=-1)
    kk = np.arange(1, spectrum.freq.size)
    if split == "proportional":
        edges = np.append((kk - 0.5) * spectrum.df, spectrum.f_top)  # bin k−1 spans edges[k−1 … k]

        def at(f):  # cumulative power below f, linear within a bin
            f = np.clip(f, edges[0], edges[-1])
            i = np.clip(np.searchsorted(edges, f, side="right") - 1, 0, edges.size - 2)
            frac = (f - edges[i]) / (edges[i + 1] - edges[i])
            return cum[..., i] + frac * (cum[..., i + 1] - cum[..., i])
    else:  # centre: bins with lower <= k df < upper

        def at(f):
            return cum[..., np.searchsorted(kk * spectrum.df, f, side="left")]
    return at(bands.upper) - at(bands.lower)


def band_levels(spectrum: PowerSpectrum, ref_power: float, bands: ThirdOctaveBands | None = None,
                split: str = "proportional") -> BandLevels:
    """Band powers and levels of a power spectrum in one-third-octave bands.

    Parameters
    ----------
    spectrum : a 1-D :class:`PowerSpectrum` (:func:`power_spectrum`,
        :func:`surface_spectrum`)
    ref_power : reference of the levels in the unit of the power: v₀² for a
        velocity (``V_REF**2``), W₀ for an ERP spectrum (``W_REF``)
    bands : default: the bands from the one containing df/2 to the one containing
        f_s/2, which hold every bin but DC (:func:`third_octave_bands` for a fixed
        set, e.g. 25 Hz … 20 kHz)
    split : ``"proportional"`` (default) or ``"centre"`` (module docstring)

    Returns
    -------
    BandLevels
    """
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    if not (math.isfinite(ref_power) and ref_power > 0.0):
        raise ValueError(f"ref_power must be > 0, got {ref_power!r}")
    if spectrum.power.ndim != 1:
        raise ValueError("band_levels needs a 1-D spectrum (one signal); sum or pick the points first")
    bands = _cover(spectrum) if bands is None else bands
    power = _band_powers(spectrum, bands, split)
    complete = (bands.lower >= 0.5 * spectrum.df) & (bands.upper <= spectrum.f_top)
    return BandLevels(bands=bands, power=_readonly(power), ref_power=float(ref_power),
                      total=float(spectrum.total), complete=_readonly(complete), unit=spectrum.unit)


def velocity_band_levels(t, v_n, areas, v_ref: float = V_REF, bands: ThirdOctaveBands | None = None,
                         split: str = "proportional", **kw) -> BandLevels:
    """Band levels of the surface's area-weighted mean-square normal velocity.

    L_v,b = 10 log10(⟨v²⟩_b / v₀²) [dB re v₀], ⟨v²⟩_b the band power of
    :func:`surface_spectrum`; default v₀ = 1 nm/s (ISO 1683:2015). ``kw``:
    ``window``, ``t0``, ``t1``, ``detrend``, ``chunk`` of :func:`surface_spectrum`.
    """
    spec = surface_spectrum(t, v_n, areas, **kw)
    return band_levels(spec, float(v_ref) ** 2, bands, split)


def erp_band_levels(t, v_n, areas, rho_c: float = RHO_C_AIR, w_ref: float = W_REF,
                    bands: ThirdOctaveBands | None = None, split: str = "proportional", **kw) -> BandLevels:
    """Band ERP ρ c Σ_i A_i P_b,i [W] and levels L_W,b = 10 log10(ERP_b / W₀) [dB re W₀].

    P_b,i is the band power of point i's normal velocity, so the bands add up to
    the time-mean ERP (rectangular window, no detrending; module docstring).
    Default W₀ = 1 pW (ISO 80000-8:2020). ``kw`` as :func:`velocity_band_levels`.
    """
    return band_levels(erp_spectrum(t, v_n, areas, rho_c, **kw), float(w_ref), bands, split)


# --------------------------------------------------------------------------- #
# 6. A reduced structure: v_n = B q̇ without forming it
# --------------------------------------------------------------------------- #
def reduced_surface_power(t, qdot, G, window: str = "rectangular", t0: float | None = None,
                          t1: float | None = None, detrend: str | None = "mean") -> PowerSpectrum:
    """Σ_i A_i P_k,i [m²·(m/s)²] of the normal velocities v_n = B q̇ of a reduced structure,
    from its reduced velocities q̇ (samples × n) and G = Bᵀ diag(A) B (n × n).

    With X_k the DFT of the windowed, detrended columns of q̇, the point spectra of
    :func:`power_spectrum` are P_k,i = c_k |B_i X_k|² / (N Σ w²) (c_k = 2 between DC
    and Nyquist, 1 at them; Heinzel, Rüdiger & Schilling 2002), so
    Σ_i A_i P_k,i = c_k Re(X_kᴴ G X_k) / (N Σ w²): the surface's spectra without the
    samples × points velocities. Times ρ c it is :func:`erp_spectrum`; divided by
    Σ A it is :func:`surface_spectrum`.
    """
    name = _window_name(window)
    y, dt = _uniform_samples(t, np.asarray(qdot, dtype=float), t0, t1)
    y = y.reshape(y.shape[0], -1)
    n = y.shape[0]
    w = _window(name, n)
    X = np.fft.rfft(_detrended(y.T, detrend, axis=-1) * w, axis=-1)  # (n_q, nb)
    G = np.asarray(G, dtype=float)
    power = np.real(np.einsum("ik,ij,jk->k", np.conj(X), G, X)) / (n * np.sum(w * w))
    stop = power.size - 1 if n % 2 == 0 else power.size
    power[1:stop] *= 2.0
    return PowerSpectrum(freq=np.fft.rfftfreq(n, dt), power=power, df=1.0 / (n * dt), n=n, window=name,
                         unit="m4/s2")
