"""Gear-fault diagnostics of a sampled channel: order tracking, synchronous average,
order spectrum, sidebands and the condition indicators FM0, FM4 and NA4.

A gear on a shaft that turns through the angle θ(t) repeats its tooth pattern once
per revolution, whatever the speed does. Resampled at uniform angle increments, its
mesh force or vibration becomes periodic in θ: the mesh lines sit at orders (events
per revolution) h·z of the tooth count z, a tooth fault modulates them once per
revolution (sidebands at h·z ± k), and averaging whole revolutions keeps what is
synchronous with the shaft and cancels the rest. This module gives

:func:`shaft_angle`
    θ(t) [rad] from a sampled speed ω(t) [rad/s] (trapezoidal integral);
:func:`angle_resample`
    computed order tracking: y at N uniform angle steps per revolution;
:func:`time_synchronous_average`
    the mean revolution of the angle-domain signal;
:func:`order_spectrum`
    the amplitude spectrum against order, windowed and amplitude-corrected as
    :func:`flexgear.analysis.spectrum.amplitude_spectrum` (whose windows it uses);
:func:`sideband_families`
    carrier and sideband amplitudes at h·z ± k·m and the sideband energy ratio;
:func:`regular_signal`, :func:`fm0`, :func:`fm4`, :func:`na4`
    Stewart's and Zakrajsek's condition indicators from the average;
:func:`diagnose`
    all of it at once, as a :class:`Diagnosis` (``to_dict()`` for JSON).

Units: time [s], angle [rad], speed [rad/s]; orders are per revolution of the
tracked shaft [-]; amplitudes are in the unit of the signal.

Orders and bins. The resampled record holds R whole revolutions of N samples, so the
order spectrum has bins at multiples of 1/R order and every integer order lies on a
bin: a synchronous tone of amplitude A reads A there for every window (the on-bin
reading of :mod:`flexgear.analysis.spectrum`). The synchronous average is one
revolution of N samples; its discrete Fourier transform has its bins at the integer
orders 0 … N/2, so a synchronous component is read exactly there, without a window.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.interpolate

from flexgear.analysis.spectrum import _window, _window_name, amplitude_spectrum

__all__ = [
    "AngleSignal",
    "OrderSpectrum",
    "SidebandFamily",
    "Diagnosis",
    "shaft_angle",
    "angle_resample",
    "default_samples_per_rev",
    "time_synchronous_average",
    "order_spectrum",
    "sideband_families",
    "regular_signal",
    "fm0",
    "fm4",
    "na4",
    "dominant_order",
    "difference_signal",
    "residual_signal",
    "mesh_harmonic_amplitudes",
    "diagnose",
]

TWO_PI = 2.0 * math.pi
#: Fewest whole revolutions an average (and a diagnosis) accepts.
MIN_REVOLUTIONS = 2
#: Sidebands counted on each side of a mesh harmonic by default (Hanna et al. 2011 use six).
DEFAULT_SIDEBANDS = 6


# --------------------------------------------------------------------------- #
# argument checks
# --------------------------------------------------------------------------- #
def _positive_integer(value, name: str) -> int:
    """``value`` as an int ≥ 1 (an integral float such as 23.0 is accepted)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v >= 1.0 and abs(v - round(v)) <= 1e-9 * max(1.0, abs(v))):
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(round(v))


def _vector(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values (a diverged run?)")
    return a


# --------------------------------------------------------------------------- #
# order tracking
# --------------------------------------------------------------------------- #
class AngleSignal(NamedTuple):
    """A signal sampled at uniform angle steps over whole revolutions.

    angle : angle turned since the first time sample [rad], k·2π/N for
        k = 0 … R·N − 1 (non-negative, whichever way the shaft turns)
    y : the signal at those angles [unit of the signal]
    samples_per_rev : N
    revolutions : R, whole revolutions covered
    """

    angle: np.ndarray
    y: np.ndarray
    samples_per_rev: int
    revolutions: int


def shaft_angle(t, speed) -> np.ndarray:
    """Shaft angle θ(t) = ∫ ω dt [rad] from its speed ω(t) [rad/s], θ(t[0]) = 0.

    The trapezoidal rule on the samples (exact for a speed linear between samples).
    """
    t = _vector(t, "t")
    w = _vector(speed, "speed")
    if t.shape != w.shape:
        raise ValueError(f"t and speed must have equal length, got {t.size} and {w.size}")
    return np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])


def default_samples_per_rev(theta) -> int:
    """The smallest power of two ≥ 2π / min Δθ: samples per revolution that keep
    at least the angular density of the time sampling at the slowest speed, so the
    resampled signal's Nyquist order N/2 covers every order the time samples can
    carry (Fyfe and Munck 1997, §2: the resampling rate must follow the lowest
    shaft speed to avoid aliasing)."""
    d = np.abs(np.diff(_vector(theta, "theta")))
    if d.size == 0 or not np.min(d) > 0.0:
        raise ValueError("theta must change strictly between samples")
    return int(2 ** math.ceil(math.log2(TWO_PI / float(np.min(d)) - 1e-9)))


def angle_resample(t, y, theta, samples_per_rev: int | None = None) -> AngleSignal:
    """Resample y(t) at uniform increments of the shaft angle θ(t) (computed order tracking).

    K. R. Fyfe and E. D. S. Munck, "Analysis of computed order tracking",
    Mechanical Systems and Signal Processing 11(2), 187–205, 1997: the angle of
    every time sample is known (here given, e.g. :func:`shaft_angle` of the speed);
    the signal is interpolated at the times of equal angle increments Δθ = 2π/N. As
    they recommend, the interpolation is of higher order than linear: a cubic spline
    of y against θ (not-a-knot ends, :class:`scipy.interpolate.CubicSpline`), whose
    error falls as (Δθ_time · order)⁴.

    Parameters
    ----------
    t : sample times [s], strictly increasing
    y : the signal at those times (any unit)
    theta : shaft angle at those times [rad], strictly monotonic (either direction;
        a decreasing angle is a shaft turning backwards)
    samples_per_rev : N, samples per revolution, an integer ≥ 4; default
        :func:`default_samples_per_rev` (a power of two)

    Returns
    -------
    AngleSignal
        the R = ⌊|θ_end − θ_0| / 2π⌋ whole revolutions from the first sample, R·N samples.

    Raises
    ------
    ValueError
        naming the argument: arrays of unequal length or non-finite, time not
        increasing, θ not strictly monotonic, fewer than 2 revolutions, N < 4.
    """
    t = _vector(t, "t")
    y = _vector(y, "y")
    theta = _vector(theta, "theta")
    if not (t.shape == y.shape == theta.shape):
        raise ValueError(f"t, y and theta must have equal length, got {t.size}, {y.size} and {theta.size}")
    if t.size < 4:
        raise ValueError(f"t: order tracking needs at least 4 samples, got {t.size}")
    if not np.all(np.diff(t) > 0.0):
        i = int(np.argmax(~(np.diff(t) > 0.0)))
        raise ValueError(f"t must increase strictly: t[{i}] = {t[i]} s, t[{i + 1}] = {t[i + 1]} s")
    d = np.diff(theta)
    if np.all(d < 0.0):
        theta = -theta
    elif not np.all(d > 0.0):
        i = int(np.argmax(d <= 0.0) if d[0] > 0.0 else np.argmax(d >= 0.0))
        raise ValueError(f"theta must be strictly monotonic (a turning shaft): theta[{i}] = {theta[i]:.6g} rad, "
                         f"theta[{i + 1}] = {theta[i + 1]:.6g} rad")
    angle = theta - theta[0]
    revs = int(math.floor(angle[-1] / TWO_PI + 1e-9))
    if revs < MIN_REVOLUTIONS:
        raise ValueError(f"theta covers {angle[-1] / TWO_PI:.4g} revolutions; order tracking needs at least "
                         f"{MIN_REVOLUTIONS} whole revolutions")
    n = default_samples_per_rev(angle) if samples_per_rev is None else _positive_integer(samples_per_rev,
                                                                                         "samples_per_rev")
    if n < 4:
        raise ValueError(f"samples_per_rev must be >= 4, got {samples_per_rev!r}")
    grid = np.arange(revs * n) * (TWO_PI / n)
    grid = np.minimum(grid, angle[-1])  # round-off at the last revolution's end
    values = scipy.interpolate.CubicSpline(angle, y, bc_type="not-a-knot")(grid)
    return AngleSignal(angle=grid, y=values, samples_per_rev=n, revolutions=revs)


# --------------------------------------------------------------------------- #
# averaging and spectra
# --------------------------------------------------------------------------- #
def _revolutions(y_angle, samples_per_rev: int) -> np.ndarray:
    """The whole revolutions of an angle-domain signal as rows (R, N)."""
    y = _vector(y_angle, "y_angle")
    n = _positive_integer(samples_per_rev, "samples_per_rev")
    revs = y.size // n
    if revs < MIN_REVOLUTIONS:
        raise ValueError(f"y_angle holds {y.size / n:.4g} revolutions of {n} samples; "
                         f"a synchronous average needs at least {MIN_REVOLUTIONS}")
    return y[: revs * n].reshape(revs, n)


def time_synchronous_average(y_angle, samples_per_rev: int) -> np.ndarray:
    """The mean revolution ȳ_j = (1/R) Σ_r y_{rN + j}, j = 0 … N − 1.

    P. D. McFadden, "A revised model for the extraction of periodic waveforms by
    time domain averaging", Mechanical Systems and Signal Processing 1(1), 83–95,
    1987 (after S. Braun, "The extraction of periodic waveforms by time domain
    averaging", Acustica 32, 69–77, 1975): averaging R revolutions of a signal
    resampled in the shaft angle keeps every component periodic in one revolution
    and reduces uncorrelated noise of standard deviation σ to σ/√R. The comb filter
    passes the integer orders; a non-synchronous order q is attenuated to
    |sin(πRq) / (R sin(πq))|.

    Parameters
    ----------
    y_angle : angle-domain samples, N per revolution from angle 0
        (:attr:`AngleSignal.y`); a trailing part revolution is left out
    samples_per_rev : N

    Returns
    -------
    numpy.ndarray
        the average revolution, N samples.

    Raises
    ------
    ValueError
        with fewer than 2 whole revolutions (naming ``y_angle``).
    """
    return np.mean(_revolutions(y_angle, samples_per_rev), axis=0)


@dataclass(frozen=True, eq=False)
class OrderSpectrum:
    """Single-sided amplitude spectrum against order.

    Attributes
    ----------
    order : bin orders k / R [-] (events per revolution), k = 0 … RN/2
    amplitude : window-corrected amplitude of each bin [unit of the signal]
    window : canonical window name
    d_order : bin spacing 1/R [-]
    revolutions : R
    samples_per_rev : N
    """

    order: np.ndarray
    amplitude: np.ndarray
    window: str
    d_order: float
    revolutions: int
    samples_per_rev: int

    def bin_of(self, order: float) -> int:
        """Index of the bin nearest to ``order`` (clipped to the range)."""
        return int(np.clip(round(float(order) / self.d_order), 0, self.order.size - 1))

    def at(self, order: float) -> float:
        """Amplitude of the bin nearest to ``order``."""
        return float(self.amplitude[self.bin_of(order)])


def order_spectrum(signal: AngleSignal, window: str = "blackmanharris", detrend: str | None = "mean") -> OrderSpectrum:
    """Amplitude spectrum of an angle-domain signal against order.

    :func:`flexgear.analysis.spectrum.amplitude_spectrum` with the revolution count
    as its abscissa: bins k/R orders apart, |X_k| / Σ w_n doubled for 0 < k < RN/2
    (the amplitude correction of that module: a tone A cos(q θ) with q on a bin
    reads A). Blackman-Harris (F. J. Harris, "On the use of windows for harmonic
    analysis with the discrete Fourier transform", Proc. IEEE 66(1), 1978) keeps
    leakage 92 dB down, so weak sidebands stay visible beside strong mesh lines.
    """
    n = signal.samples_per_rev
    revs_axis = np.arange(signal.y.size) / n
    sp = amplitude_spectrum(revs_axis, signal.y, window=window, detrend=detrend)
    return OrderSpectrum(order=sp.freq, amplitude=sp.amplitude, window=sp.window, d_order=sp.df,
                         revolutions=signal.revolutions, samples_per_rev=n)


def _main_lobe_bins(window: str) -> int:
    """Whole-bin half-width of a window's main lobe: its periodic form's DFT is
    zero (to 1e-9 of the peak) at this many bins off and beyond."""
    w = _window(_window_name(window), 256)
    mag = np.abs(np.fft.rfft(w))
    return int(np.max(np.flatnonzero(mag > 1e-9 * mag[0]))) + 1


# --------------------------------------------------------------------------- #
# sidebands
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class SidebandFamily:
    """A mesh harmonic and its sidebands, read from an order spectrum.

    Attributes
    ----------
    harmonic : h (1 for the mesh order itself)
    order : carrier order h·z
    carrier : amplitude at h·z [unit of the signal]
    lower, upper : amplitudes at h·z − k·m and h·z + k·m, k = 1 … K
    ser : sideband energy ratio Σ (lower + upper) / carrier [-]
    """

    harmonic: int
    order: float
    carrier: float
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    ser: float

    def to_dict(self) -> dict:
        return {"harmonic": self.harmonic, "order": self.order, "carrier": self.carrier,
                "lower": list(self.lower), "upper": list(self.upper), "ser": self.ser}


def sideband_families(spectrum: OrderSpectrum, mesh_order, modulating_order=1, harmonics: int = 3,
                      sidebands: int = DEFAULT_SIDEBANDS) -> list[SidebandFamily]:
    """Carrier and sideband amplitudes at h·z ± k·m, and the sideband energy ratio.

    For each mesh harmonic h = 1 … H with h·z + K·m below the Nyquist order, the
    amplitudes A(h·z ∓ k·m), k = 1 … K, are read at their bins of the order spectrum,
    and

        SER_h = Σ_{k=1}^{K} [A(h·z − k·m) + A(h·z + k·m)] / A(h·z)

    (J. Hanna, C. Hatch, M. Kalb, A. Weiss and H. Luo, "Detection of wind turbine
    gear tooth defects using sideband energy ratio", Orbit 31(2), 2011, with K = 6;
    it is 0 for a healthy gear and grows with a local tooth defect). An amplitude
    modulation A (1 + μ cos(mθ)) cos(zθ) puts A μ/2 at z ± m, so SER = μ.

    Parameters
    ----------
    spectrum : :func:`order_spectrum` of the angle-domain signal
    mesh_order : z, the mesh order on the tracked shaft (the tooth count of a gear
        on that shaft): an integer ≥ 1, so that the mesh is synchronous with it
    modulating_order : m, the order of the modulation (1: the tracked shaft's own
        rotation), an integer ≥ 1
    harmonics : H, mesh harmonics read, ≥ 1
    sidebands : K, sidebands on each side, ≥ 1; at most ⌊(z/m − 1)/2⌋ are read, so
        that a family does not reach half-way to the next harmonic (the K used is
        the length of ``lower``)

    Raises
    ------
    ValueError
        for a mesh order, modulating order, harmonic or sideband count that is not
        an integer ≥ 1 (naming it), a mesh order above the Nyquist order, or a record
        too short to resolve the sidebands with the spectrum's window (fewer whole
        revolutions R than the window's main-lobe half-width in bins).
    """
    z = _positive_integer(mesh_order, "mesh_order")
    m = _positive_integer(modulating_order, "modulating_order")
    h_max = _positive_integer(harmonics, "harmonics")
    k_req = _positive_integer(sidebands, "sidebands")
    nyquist = spectrum.order[-1]
    if z > nyquist:
        raise ValueError(f"mesh_order {z} is above the Nyquist order {nyquist:g} of the spectrum "
                         f"({spectrum.samples_per_rev} samples per revolution)")
    lobe = _main_lobe_bins(spectrum.window)
    if round(m / spectrum.d_order) < lobe:
        raise ValueError(f"{spectrum.revolutions} revolutions give {m / spectrum.d_order:.3g} bins between "
                         f"sidebands, fewer than the {spectrum.window} window's main lobe half-width {lobe}: "
                         f"record at least {math.ceil(lobe * spectrum.d_order * spectrum.revolutions / m)} "
                         "revolutions")
    k_use = max(1, min(k_req, int((z / m - 1) // 2)))
    out = []
    for h in range(1, h_max + 1):
        centre = h * z
        if centre + k_use * m > nyquist:
            break
        carrier = spectrum.at(centre)
        lower = tuple(spectrum.at(centre - k * m) for k in range(1, k_use + 1))
        upper = tuple(spectrum.at(centre + k * m) for k in range(1, k_use + 1))
        ser = (sum(lower) + sum(upper)) / carrier if carrier > 0.0 else math.inf
        out.append(SidebandFamily(h, float(centre), carrier, lower, upper, float(ser)))
    return out


# --------------------------------------------------------------------------- #
# condition indicators
# --------------------------------------------------------------------------- #
def _tsa_vector(tsa) -> np.ndarray:
    tsa = _vector(tsa, "tsa")
    if tsa.size < 4:
        raise ValueError(f"tsa must hold at least 4 samples (one revolution), got {tsa.size}")
    return tsa


def _mesh_harmonic_orders(n: int, z: int) -> np.ndarray:
    return np.arange(z, n // 2 + 1, z)


def regular_signal(tsa, mesh_order, modulating_order=1, shaft_orders: int = 3,
                   mesh_sidebands: bool = True) -> np.ndarray:
    """The regular meshing components of a synchronous average (one revolution).

    The average's DFT over its N samples has bin k at order k. The regular signal
    keeps, and nothing else:

    - the shaft orders 1 … S (S = ``shaft_orders``; 0 for none) — the rotation
      frequency of the shaft and its low harmonics;
    - every mesh harmonic h·z ≤ N/2;
    - with ``mesh_sidebands``, their first-order sidebands h·z ± m.

    The mean (order 0) is not part of it. Definitions after J. J. Zakrajsek,
    D. P. Townsend and H. J. Decker, "An analysis of gear fault detection methods as
    applied to pitting fatigue failure data", NASA TM-105950, 1993, §2:

    - *difference signal* d = TSA − mean − regular (with sidebands): what remains
      after the shaft orders, the mesh harmonics and their first-order sidebands
      are removed (used by FM4);
    - *residual signal* r = TSA − mean − regular (without sidebands): the shaft
      orders and mesh harmonics removed, the sidebands kept (used by NA4).
    """
    tsa = _tsa_vector(tsa)
    z = _positive_integer(mesh_order, "mesh_order")
    m = _positive_integer(modulating_order, "modulating_order")
    if isinstance(shaft_orders, bool) or not isinstance(shaft_orders, (int, np.integer)) or shaft_orders < 0:
        raise ValueError(f"shaft_orders must be an integer >= 0, got {shaft_orders!r}")
    n = tsa.size
    if z > n // 2:
        raise ValueError(f"mesh_order {z} is above the Nyquist order {n // 2} of a {n}-sample average")
    spec = np.fft.rfft(tsa)
    keep = np.zeros(spec.size, dtype=bool)
    keep[1: int(shaft_orders) + 1] = True
    mesh = _mesh_harmonic_orders(n, z)
    keep[mesh] = True
    if mesh_sidebands:
        for side in (mesh - m, mesh + m):
            side = side[(side >= 1) & (side < spec.size)]
            keep[side] = True
    return np.fft.irfft(np.where(keep, spec, 0.0), n)


def difference_signal(tsa, mesh_order, modulating_order=1, shaft_orders: int = 3) -> np.ndarray:
    """d = TSA − mean − regular components with first-order sidebands (:func:`regular_signal`)."""
    tsa = _tsa_vector(tsa)
    return tsa - np.mean(tsa) - regular_signal(tsa, mesh_order, modulating_order, shaft_orders, True)


def residual_signal(tsa, mesh_order, modulating_order=1, shaft_orders: int = 3) -> np.ndarray:
    """r = TSA − mean − shaft orders and mesh harmonics, sidebands kept (:func:`regular_signal`)."""
    tsa = _tsa_vector(tsa)
    return tsa - np.mean(tsa) - regular_signal(tsa, mesh_order, modulating_order, shaft_orders, False)


def mesh_harmonic_amplitudes(tsa, mesh_order) -> np.ndarray:
    """Amplitudes P_h of the mesh harmonics h·z ≤ N/2 of a synchronous average:
    2|X_{hz}|/N (|X|/N at the Nyquist order N/2), X its DFT (exact for a synchronous
    component: one revolution, bins at integer orders, no window)."""
    tsa = _tsa_vector(tsa)
    z = _positive_integer(mesh_order, "mesh_order")
    n = tsa.size
    if z > n // 2:
        raise ValueError(f"mesh_order {z} is above the Nyquist order {n // 2} of a {n}-sample average")
    orders = _mesh_harmonic_orders(n, z)
    amp = np.abs(np.fft.rfft(tsa))[orders] / n
    amp[orders != n / 2] *= 2.0
    return amp


def dominant_order(tsa, above: int = 3) -> int:
    """The integer order with the largest amplitude in a synchronous average, among
    the orders above ``above`` (the shaft orders) up to N/2: a guess at the mesh
    order when the tooth count is not given."""
    tsa = _tsa_vector(tsa)
    amp = np.abs(np.fft.rfft(tsa))
    lo = int(above) + 1
    if lo >= amp.size:
        raise ValueError(f"no order above {above} in a {tsa.size}-sample average")
    return lo + int(np.argmax(amp[lo:]))


def fm0(tsa, mesh_order) -> float:
    """FM0 = PP / Σ_h P_h: the synchronous average's peak-to-peak over the sum of
    its mesh-harmonic amplitudes (:func:`mesh_harmonic_amplitudes`, every h·z ≤ N/2).

    R. M. Stewart, "Some useful data analysis techniques for gearbox diagnostics",
    Report MHM/R/10/77, 1977. A pure mesh tone A cos(zθ) gives PP = 2A over A: FM0 = 2 (when
    the samples reach its crests and troughs). A broken tooth raises the peak-to-peak
    more than the mesh lines; heavy wear lowers the mesh lines.
    """
    tsa = _tsa_vector(tsa)
    total = float(np.sum(mesh_harmonic_amplitudes(tsa, mesh_order)))
    if not total > 0.0:
        raise ValueError("the synchronous average has no mesh-harmonic content: FM0 is undefined")
    return float(np.ptp(tsa)) / total


def _kurtosis(x: np.ndarray) -> float:
    d = x - np.mean(x)
    s2 = float(np.sum(d * d))
    if not s2 > 0.0:
        raise ValueError("the signal is constant: its normalised kurtosis is undefined")
    return float(x.size * np.sum(d ** 4) / s2 ** 2)


def fm4(difference) -> float:
    """FM4 = N Σ (d_i − d̄)⁴ / [Σ (d_i − d̄)²]², the normalised kurtosis of the
    difference signal d (:func:`difference_signal`) of N samples.

    R. M. Stewart, "Some useful data analysis techniques for gearbox diagnostics",
    1977 (as written by Zakrajsek, Townsend and Decker, NASA TM-105950, 1993, eq. 2).
    About 3 for a Gaussian difference signal (a healthy gear); a local fault on one
    or a few teeth (a crack, a broken tooth) puts a peak in d and raises it.
    """
    return _kurtosis(_vector(difference, "difference"))


def na4(residuals: Sequence) -> float:
    """NA4 of the last of M residual signals, normalised by the run's average variance:

        NA4 = N Σ_i (r_{Mi} − r̄_M)⁴ / [ (1/M) Σ_{j=1}^{M} Σ_i (r_{ji} − r̄_j)² ]²

    with r_j the residual signal (:func:`residual_signal`) of the j-th synchronous
    average of a run (N samples each), j = M the current one. Introduced by
    Zakrajsek, Townsend and Decker, "An analysis of gear fault detection methods as
    applied to pitting fatigue failure data", NASA TM-105950, 1993, eq. 5 (after
    P. D. McFadden's residual signal): the fourth moment is that of the current
    record, its normalisation the variance averaged over the run so far, so that a
    growing fault, which raises the variance as well, keeps NA4 rising. With M = 1 it
    is the normalised kurtosis of r (3 for Gaussian r).

    Raises
    ------
    ValueError
        without residuals, or of unequal length (naming ``residuals``).
    """
    rs = [_vector(r, "residuals") for r in residuals]
    if not rs:
        raise ValueError("residuals: NA4 needs at least one residual signal")
    n = rs[-1].size
    if any(r.size != n for r in rs):
        raise ValueError(f"residuals must have equal length, got {[r.size for r in rs]}")
    var = np.mean([np.sum((r - np.mean(r)) ** 2) for r in rs])
    if not var > 0.0:
        raise ValueError("residuals: the residual signals are constant; NA4 is undefined")
    d = rs[-1] - np.mean(rs[-1])
    return float(n * np.sum(d ** 4) / var ** 2)


# --------------------------------------------------------------------------- #
# all at once
# --------------------------------------------------------------------------- #
def _default_blocks(revolutions: int) -> int:
    """NA4's run: consecutive blocks of at least 8 revolutions, at most 8 blocks."""
    return max(1, min(8, revolutions // 8))


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Condition of a gear from one channel.

    Attributes
    ----------
    mesh_order, modulating_order : z and m (orders of the tracked shaft)
    samples_per_rev, revolutions : N and R of the angle-domain record
    tsa : synchronous average, N samples [unit of the signal]
    spectrum : order spectrum of the whole angle-domain record
    families : sideband families (:func:`sideband_families`)
    ser : SER of the first mesh harmonic (``families[0].ser``)
    fm0, fm4, na4 : condition indicators (:func:`fm0`, :func:`fm4`, :func:`na4`)
    na4_blocks : M, the synchronous averages NA4 was formed over
    shaft_orders : S, shaft orders in the regular signal
    unit : unit of the signal
    """

    mesh_order: int
    modulating_order: int
    samples_per_rev: int
    revolutions: int
    tsa: np.ndarray
    spectrum: OrderSpectrum
    families: list[SidebandFamily]
    ser: float
    fm0: float
    fm4: float
    na4: float
    na4_blocks: int
    shaft_orders: int
    unit: str = ""

    def to_dict(self, arrays: bool = False) -> dict:
        """JSON-ready dict of the indicators and sideband families; with ``arrays``
        also the synchronous average and the order spectrum (lists)."""
        out = {"mesh_order": self.mesh_order, "modulating_order": self.modulating_order,
               "samples_per_rev": self.samples_per_rev, "revolutions": self.revolutions,
               "window": self.spectrum.window, "unit": self.unit,
               "ser": self.ser, "fm0": self.fm0, "fm4": self.fm4, "na4": self.na4,
               "na4_blocks": self.na4_blocks, "shaft_orders": self.shaft_orders,
               "families": [f.to_dict() for f in self.families]}
        if arrays:
            out["tsa"] = self.tsa.tolist()
            out["spectrum"] = {"order": self.spectrum.order.tolist(),
                               "amplitude": self.spectrum.amplitude.tolist(),
                               "d_order": self.spectrum.d_order}
        return out


def diagnose(t, y, theta, mesh_order, modulating_order=1, samples_per_rev: int | None = None,
             window: str = "blackmanharris", harmonics: int = 3, sidebands: int = DEFAULT_SIDEBANDS,
             shaft_orders: int = 3, na4_blocks: int | None = None, unit: str = "") -> Diagnosis:
    """Resample, average, and compute the spectrum, sidebands and indicators.

    Parameters
    ----------
    t, y, theta : as :func:`angle_resample` (time [s], signal, shaft angle [rad])
    mesh_order : z on the tracked shaft, an integer ≥ 1 (:func:`sideband_families`)
    modulating_order : m, an integer ≥ 1 (1: the tracked shaft's rotation)
    samples_per_rev : N (default :func:`default_samples_per_rev`)
    window : window of the order spectrum (``"blackmanharris"``, ``"hann"``,
        ``"hamming"``, ``"rectangular"``)
    harmonics, sidebands : H and K of the sideband families
    shaft_orders : S of the regular signal
    na4_blocks : M, the record's whole revolutions cut into M consecutive blocks
        of ⌊R/M⌋ (the latest ones; the last is the "current" record of
        :func:`na4`); default at least 8
        revolutions per block and at most 8 blocks (1 block below 16 revolutions)
    unit : unit of ``y``

    FM0 and FM4 are of the synchronous average of all R revolutions.
    """
    z = _positive_integer(mesh_order, "mesh_order")
    m = _positive_integer(modulating_order, "modulating_order")
    sig = angle_resample(t, y, theta, samples_per_rev)
    n, revs = sig.samples_per_rev, sig.revolutions
    if z > n // 2:
        raise ValueError(f"mesh_order {z} is above the Nyquist order {n // 2} of {n} samples per revolution; "
                         "give more samples_per_rev")
    tsa = time_synchronous_average(sig.y, n)
    spectrum = order_spectrum(sig, window=window)
    families = sideband_families(spectrum, z, m, harmonics=harmonics, sidebands=sidebands)
    blocks = _default_blocks(revs) if na4_blocks is None else _positive_integer(na4_blocks, "na4_blocks")
    per_block = revs // blocks
    if per_block < MIN_REVOLUTIONS:
        raise ValueError(f"na4_blocks = {blocks} leaves {revs / blocks:.3g} revolutions per block; "
                         f"each needs at least {MIN_REVOLUTIONS}")
    rows = sig.y[(revs - blocks * per_block) * n: revs * n].reshape(blocks * per_block, n)  # the latest blocks
    residuals = [residual_signal(np.mean(rows[j * per_block:(j + 1) * per_block], axis=0), z, m, shaft_orders)
                 for j in range(blocks)]
    return Diagnosis(mesh_order=z, modulating_order=m, samples_per_rev=n, revolutions=revs, tsa=tsa,
                     spectrum=spectrum, families=families, ser=families[0].ser if families else math.nan,
                     fm0=fm0(tsa, z), fm4=fm4(difference_signal(tsa, z, m, shaft_orders)),
                     na4=na4(residuals), na4_blocks=blocks, shaft_orders=int(shaft_orders), unit=unit)
