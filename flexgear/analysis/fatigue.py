"""Fatigue life of a shaft section from a stress history: rainflow counting, mean-stress
correction, a (P-)S-N curve and Palmgren-Miner damage, extrapolated over a duty cycle.

Context: the rigid-flex gear-transmission study "Analysis on fatigue life of a
certain gear transmission system" (Craig-Bampton drive shaft in torsion; material
20Cr2Ni4A: shear yield 1363 MPa, tensile strength 1483 MPa, E = 207 GPa, ν = 0.29;
P-S-N curve and Miner's rule). The module is pure numpy / scipy plus the ``rainflow``
package; it takes a stress channel (shear or von Mises stress of a section) in Pa
and knows nothing of the multibody model. Units are SI throughout: stresses in Pa,
times in s, lives in cycles (loading cycles, not reversals) unless a name says
otherwise (``hours``, ``km``).

Pipeline and formulas
---------------------
1. **Cycle counting** (:func:`rainflow_cycles`): rainflow counting after ASTM
   E1049-85 (reapproved 2017), "Standard Practices for Cycle Counting in Fatigue
   Analysis", §5.4.4, done by ``rainflow.extract_cycles`` (the ``rainflow``
   package, version 3.x). Each counted cycle has a full range Δσ, a mean σ_m and a
   count of 1 (full cycle) or 0.5 (half cycle; the residue, and every range that
   contains the start point of the history, is counted as half cycles as the
   standard prescribes). The amplitude is σ_a = Δσ / 2.
2. **Mean-stress correction** (:func:`equivalent_amplitude`) to the fully reversed
   amplitude σ_ar that gives the same life at zero mean, as in R. G. Budynas and
   J. K. Nisbett, "Shigley's Mechanical Engineering Design" (McGraw-Hill, 10th ed.
   2015, §6-12 "Characterizing Fluctuating Stresses" / §6-13):

   * Goodman (J. Goodman, "Mechanics Applied to Engineering", 1899):
     σ_ar = σ_a / (1 − σ_m/σ_u);
   * Gerber (W. Gerber, "Bestimmung der zulässigen Spannungen in Eisen-
     constructionen", 1874): σ_ar = σ_a / (1 − (σ_m/σ_u)²);
   * ``"none"``: σ_ar = σ_a.

   Conventions: a compressive mean (σ_m < 0) is treated as σ_m = 0 by both
   corrections, i.e. it gives neither benefit nor penalty (Shigley's recommendation
   for compressive means: σ_a alone governs). A tensile mean at or above the
   ultimate strength (σ_m ≥ σ_u) is a static failure: σ_ar = inf, hence N = 0 and
   the damage of that cycle is inf (so the total damage is inf and the life 0).
   For a shear-stress channel pass the ultimate *shear* strength (Shigley
   eq. 6-54 estimates S_su ≈ 0.67 S_ut).
3. **S-N curve** (:class:`SNCurve`), Basquin's power law (O. H. Basquin, "The
   exponential law of endurance tests", Proc. ASTM 10, 1910) in the form

       N(S) = N_ref · (S / S_ref)^(−k)          for S ≥ S_e   (median curve)

   with S the fully reversed stress *amplitude* [Pa], (S_ref, N_ref) one point of
   the median (50 % survival) curve and k > 0 the slope (the textbook form
   σ_a = σ_f' (2N)^b is the same line with S_ref = σ_f', N_ref = 1/2, k = −1/b; see
   :meth:`SNCurve.from_basquin`). The knee is at the endurance limit S_e, reached at
   N_e = N_ref (S_e/S_ref)^(−k). Below the knee (S < S_e):

   * ``knee=True, k2=None``: no damage (N = inf; the classical endurance limit);
   * ``knee=True, k2=k₂``: Haibach's modified line N = N_e (S/S_e)^(−k₂)
     (E. Haibach, "Betriebsfestigkeit", 1970/2006; k₂ = 2k − 1 is his usual choice);
   * ``knee=False``: the Basquin line continues ("Miner elementary").
4. **P-S-N scatter**: log10 N at a given S is normally distributed (log-normal
   life) with standard deviation ``log10_std`` = s, as in J. Schijve, "Fatigue of
   Structures and Materials", 2nd ed., Springer 2009, ch. 7. The life with survival
   probability p is log10 N_p = log10 N_50 + z_p · s with z_p = Φ⁻¹(1 − p)
   (``scipy.stats.norm.ppf``): p = 0.5 gives the median curve exactly, p = 0.9 gives
   N_50 · 10^(−1.2816 s). The scatter shifts the curve along log N only; the knee
   stays at S_e.
5. **Damage** (:func:`miner_damage`), the Palmgren-Miner linear rule (M. A. Miner,
   "Cumulative damage in fatigue", J. Appl. Mech. 12, 1945):
   D = Σ n_i / N_i(σ_ar,i); the history can be repeated 1/D times before failure
   (D = 1).
6. **Duty cycle** (:func:`extrapolate_life`): blocks i (e.g. one per engaged gear)
   with damage D_i accumulated over a simulated duration T_i and a share q_i of the
   operating time; the damage rate is d = Σ q_i D_i / T_i [1/s] and the life
   1/d [s], 1/(3600 d) [h]; at a mean vehicle speed v [m/s] the distance is
   life_s · v / 1000 [km]. Each block's share of the damage is q_i D_i / T_i / d.

Estimated curve (:meth:`SNCurve.from_ultimate`): the textbook *estimate* of Shigley
§6-7/§6-8 for steel — S(10³) = f · S_ut with f = 0.9, rotating-beam endurance limit
S_e' = 0.5 S_ut (capped at 700 MPa for S_ut > 1400 MPa, Shigley eq. 6-8) at
N_e = 10⁶, optionally times the Marin factors; for torsion both points are scaled by
the distortion-energy factor 1/√3 ≈ 0.577. It is an estimate for lack of test data,
not a measured curve.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import rainflow
from scipy.stats import norm

__all__ = [
    "Cycles",
    "DamageBins",
    "DamageResult",
    "LifeEstimate",
    "MeanCorrection",
    "SNCurve",
    "equivalent_amplitude",
    "extrapolate_life",
    "miner_damage",
    "rainflow_cycles",
    "survival_quantile",
]

MeanCorrection = Literal["goodman", "gerber", "none"]
_MEAN_CORRECTIONS = ("goodman", "gerber", "none")

SHEAR_FACTOR = 1.0 / math.sqrt(3.0)
"""Distortion-energy (von Mises) ratio of shear to tensile strength, ≈ 0.577."""


def _frozen_array(values) -> np.ndarray:
    """Return a read-only float64 1-D copy of ``values``."""
    arr = np.array(values, dtype=float).reshape(-1)
    arr.setflags(write=False)
    return arr


# --------------------------------------------------------------------------- cycles
@dataclass(frozen=True, eq=False)
class Cycles:
    """Rainflow-counted cycles of a stress history.

    Attributes
    ----------
    range_ : numpy.ndarray
        Full stress range Δσ = σ_max − σ_min of each cycle [Pa].
    mean : numpy.ndarray
        Mean stress (σ_max + σ_min)/2 of each cycle [Pa].
    count : numpy.ndarray
        1.0 for a full cycle, 0.5 for a half cycle [cycles].
    start : numpy.ndarray or None
        Index of the sample where each cycle begins (None: not known), to assign
        the cycles of a history to its load blocks.
    """

    range_: np.ndarray
    mean: np.ndarray
    count: np.ndarray
    start: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("range_", "mean", "count"):
            object.__setattr__(self, name, _frozen_array(getattr(self, name)))
        if not (self.range_.shape == self.mean.shape == self.count.shape):
            raise ValueError("range_, mean and count must have the same length")
        if self.start is not None:
            start = np.asarray(self.start, dtype=np.int64).reshape(-1)
            start.setflags(write=False)
            object.__setattr__(self, "start", start)
            if start.shape != self.count.shape:
                raise ValueError("start must have one index per cycle")
        if np.any(self.range_ < 0) or np.any(self.count < 0):
            raise ValueError("ranges and counts must be non-negative")

    @property
    def amplitude(self) -> np.ndarray:
        """Stress amplitude σ_a = Δσ / 2 of each cycle [Pa]."""
        return 0.5 * self.range_

    @property
    def total(self) -> float:
        """Total number of cycles Σ count [cycles] (half cycles count 0.5)."""
        return float(self.count.sum())

    def __len__(self) -> int:
        return int(self.count.size)


def rainflow_cycles(stress) -> Cycles:
    """Rainflow-count a stress history (ASTM E1049-85 §5.4.4).

    The counting is done by ``rainflow.extract_cycles``; half cycles (residue and
    ranges containing the first point) have count 0.5.

    Parameters
    ----------
    stress : array_like, shape (n,)
        Stress history [Pa] (shear or von Mises stress of a section); the sampling
        times do not matter, only the sequence of values.

    Returns
    -------
    Cycles
        Ranges [Pa], means [Pa], counts [cycles] and start indices; zero-range half cycles (the
        package reports one for a constant history) are dropped, so the result is
        empty for fewer than two samples or a constant history.

    Examples
    --------
    >>> c = rainflow_cycles(np.array([-2, 1, -3, 5, -1, 3, -4, 4, -2]) * 1e6)
    >>> c.total  # the ASTM example: ranges 3, 4, 8, 9, 8, 6 MPa as halves, 4 MPa full
    4.0
    """
    values = np.asarray(stress, dtype=float).reshape(-1)
    if not np.all(np.isfinite(values)):
        raise ValueError("the stress history must be finite")
    rows = [(rng, mean, count, i) for rng, mean, count, i, _j in rainflow.extract_cycles(values.tolist())]
    table = np.array(rows, dtype=float).reshape(-1, 4)
    table = table[table[:, 0] > 0.0]  # zero-range "cycles" (a constant history) do no damage
    return Cycles(range_=table[:, 0], mean=table[:, 1], count=table[:, 2], start=table[:, 3].astype(np.int64))


# ----------------------------------------------------------- mean-stress correction
def equivalent_amplitude(amplitude, mean, ultimate: float, method: MeanCorrection = "goodman") -> np.ndarray:
    """Fully reversed amplitude equivalent to (σ_a, σ_m) by a mean-stress correction.

    Goodman σ_ar = σ_a / (1 − σ_m/σ_u); Gerber σ_ar = σ_a / (1 − (σ_m/σ_u)²);
    ``"none"`` σ_ar = σ_a. A compressive mean is treated as zero (no benefit, no
    penalty); σ_m ≥ σ_u gives σ_ar = inf (static failure).

    Parameters
    ----------
    amplitude : array_like
        Stress amplitude σ_a ≥ 0 [Pa].
    mean : array_like
        Mean stress σ_m [Pa], broadcast against ``amplitude``.
    ultimate : float
        Ultimate strength σ_u > 0 [Pa] in the same stress measure (the ultimate
        shear strength for a shear-stress channel). Unused for ``"none"``.
    method : {"goodman", "gerber", "none"}
        Mean-stress correction.

    Returns
    -------
    numpy.ndarray
        Equivalent fully reversed amplitude σ_ar [Pa] (inf where σ_m ≥ σ_u and
        σ_a > 0; 0 where σ_a = 0).

    Examples
    --------
    σ_a = 200 MPa, σ_m = 300 MPa, σ_u = 1000 MPa: Goodman 285.7 MPa, Gerber 219.8 MPa.
    """
    if method not in _MEAN_CORRECTIONS:
        raise ValueError(f"method must be one of {_MEAN_CORRECTIONS}, got {method!r}")
    amp, sm = np.broadcast_arrays(np.asarray(amplitude, dtype=float), np.asarray(mean, dtype=float))
    if method == "none":
        return amp.astype(float, copy=True)
    if not ultimate > 0:
        raise ValueError("ultimate must be > 0 Pa")
    ratio = np.maximum(sm, 0.0) / ultimate
    factor = 1.0 - (ratio if method == "goodman" else ratio**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(ratio >= 1.0, np.inf, amp / np.where(ratio >= 1.0, 1.0, factor))
    return np.where(amp == 0.0, 0.0, out)


def survival_quantile(survival: float) -> float:
    """Standard-normal quantile z_p = Φ⁻¹(1 − p) of a survival probability p.

    Parameters
    ----------
    survival : float
        Survival probability p, 0 < p < 1 [-].

    Returns
    -------
    float
        z_p [-]: 0 for p = 0.5, −1.2816 for p = 0.9.
    """
    if not 0.0 < survival < 1.0:
        raise ValueError(f"survival must be in (0, 1), got {survival!r}")
    return float(norm.ppf(1.0 - survival))


# ------------------------------------------------------------------------ S-N curve
@dataclass(frozen=True)
class SNCurve:
    """Basquin S-N curve with an endurance knee and log-normal life scatter.

    Median curve N = n_ref (S/s_ref)^(−k) for S ≥ endurance, S the fully reversed
    stress amplitude; below the knee see ``knee`` / ``k2``.

    Attributes
    ----------
    s_ref : float
        Stress amplitude of the reference point of the median curve [Pa].
    n_ref : float
        Cycles to failure at ``s_ref`` on the median curve [cycles].
    k : float
        Basquin slope k > 0 (N ∝ S^−k) [-].
    endurance : float
        Endurance limit S_e, the stress amplitude of the knee [Pa].
    knee : bool
        True: below S_e no damage (or Haibach slope ``k2``); False: the Basquin line
        continues below S_e (Miner elementary).
    k2 : float or None
        Haibach slope below the knee (only with ``knee=True``); None: no damage.
    log10_std : float
        Standard deviation of log10 N (log-normal life scatter) [-].
    """

    s_ref: float
    n_ref: float
    k: float
    endurance: float
    knee: bool = True
    k2: float | None = None
    log10_std: float = 0.0

    def __post_init__(self) -> None:
        if not (self.s_ref > 0 and self.n_ref > 0 and self.k > 0 and self.endurance > 0):
            raise ValueError("s_ref, n_ref, k and endurance must be > 0")
        if self.k2 is not None and (not self.knee or not self.k2 > 0):
            raise ValueError("k2 needs knee=True and k2 > 0")
        if not self.log10_std >= 0:
            raise ValueError("log10_std must be >= 0")

    @property
    def n_knee(self) -> float:
        """Cycles N_e at the knee on the median curve [cycles]."""
        return self.n_ref * (self.endurance / self.s_ref) ** (-self.k)

    def cycles_to_failure(self, amplitude, survival: float = 0.5) -> np.ndarray:
        """Cycles to failure N_p at a fully reversed amplitude and survival probability.

        Parameters
        ----------
        amplitude : array_like
            Fully reversed stress amplitude S [Pa] (inf allowed: N = 0).
        survival : float
            Survival probability p, 0 < p < 1; 0.5 is the median curve.

        Returns
        -------
        numpy.ndarray
            N_p = N_50(S) · 10^(z_p · log10_std), z_p = Φ⁻¹(1 − p) [cycles];
            inf for S ≤ 0 and, with the plain knee, for S < S_e.
        """
        s = np.asarray(amplitude, dtype=float)
        shift = 10.0 ** (survival_quantile(survival) * self.log10_std)  # exactly 1 at p = 0.5
        with np.errstate(divide="ignore", over="ignore"):
            n = self.n_ref * (s / self.s_ref) ** (-self.k)
            if self.knee:
                below = s < self.endurance
                if self.k2 is None:
                    n = np.where(below, np.inf, n)
                else:
                    n = np.where(below, self.n_knee * (s / self.endurance) ** (-self.k2), n)
        return np.where(s <= 0.0, np.inf, n * shift)

    @classmethod
    def from_basquin(cls, fatigue_strength_coefficient: float, exponent: float, endurance: float, **kwargs) -> SNCurve:
        """Curve from Basquin's σ_a = σ_f' (2N)^b.

        Parameters
        ----------
        fatigue_strength_coefficient : float
            σ_f' [Pa].
        exponent : float
            Basquin exponent b < 0 [-].
        endurance : float
            Endurance limit S_e [Pa].
        **kwargs
            ``knee``, ``k2``, ``log10_std`` as for :class:`SNCurve`.

        Returns
        -------
        SNCurve
            s_ref = σ_f', n_ref = 0.5 cycles (one reversal), k = −1/b.
        """
        if not exponent < 0:
            raise ValueError("the Basquin exponent b must be < 0")
        return cls(s_ref=fatigue_strength_coefficient, n_ref=0.5, k=-1.0 / exponent, endurance=endurance, **kwargs)

    @classmethod
    def from_ultimate(
        cls,
        ultimate: float,
        *,
        shear: bool = False,
        f: float = 0.9,
        endurance_ratio: float = 0.5,
        endurance_cap: float | None = 700e6,
        marin: float = 1.0,
        **kwargs,
    ) -> SNCurve:
        """Textbook ESTIMATE of a steel S-N curve from the tensile strength (Shigley).

        S(10³) = f · S_ut and S_e = min(endurance_ratio · S_ut, endurance_cap) · marin
        at N_e = 10⁶ (Budynas & Nisbett, "Shigley's Mechanical Engineering Design",
        §6-7 eq. 6-8, §6-8); with ``shear=True`` both points are multiplied by
        1/√3 ≈ 0.577 (distortion energy) for a shear-stress channel. Not a measured
        curve.

        Parameters
        ----------
        ultimate : float
            Tensile strength S_ut [Pa] (1483e6 for 20Cr2Ni4A).
        shear : bool
            Scale to shear stress amplitudes by 1/√3.
        f : float
            Fatigue strength fraction at 10³ cycles [-].
        endurance_ratio : float
            S_e' / S_ut [-] (0.5 for steel).
        endurance_cap : float or None
            Upper bound of S_e' [Pa] (700 MPa for S_ut > 1400 MPa); None: no cap.
        marin : float
            Product of the Marin factors k_a k_b k_d k_e k_f applied to S_e
            (leave out k_c for torsion when ``shear=True``) [-].
        **kwargs
            ``knee``, ``k2``, ``log10_std`` as for :class:`SNCurve`.

        Returns
        -------
        SNCurve
            Median curve through (10³, f S_ut) and (10⁶, S_e).

        Examples
        --------
        S_ut = 1483 MPa: S(10³) = 1334.7 MPa, S_e = 700 MPa (cap), k ≈ 10.70.
        """
        if not ultimate > 0:
            raise ValueError("ultimate must be > 0 Pa")
        scale = SHEAR_FACTOR if shear else 1.0
        s_e_prime = endurance_ratio * ultimate
        if endurance_cap is not None:
            s_e_prime = min(s_e_prime, endurance_cap)
        s_1e3 = f * ultimate * scale
        s_e = s_e_prime * marin * scale
        if not s_1e3 > s_e:
            raise ValueError("S(1e3) must exceed the endurance limit")
        k = 3.0 / math.log10(s_1e3 / s_e)
        return cls(s_ref=s_1e3, n_ref=1e3, k=k, endurance=s_e, **kwargs)


# --------------------------------------------------------------------------- damage
@dataclass(frozen=True, eq=False)
class DamageBins:
    """Damage of a counted history binned by equivalent amplitude.

    Attributes
    ----------
    lower, upper : numpy.ndarray
        Bin edges of the equivalent fully reversed amplitude [Pa] (a last bin up to
        inf holds static-failure cycles if there are any).
    count : numpy.ndarray
        Cycles in each bin [cycles].
    damage : numpy.ndarray
        Miner damage of each bin [-].
    share : numpy.ndarray
        damage / total damage [-] (0 when the total is 0; nan for an inf bin).
    """

    lower: np.ndarray
    upper: np.ndarray
    count: np.ndarray
    damage: np.ndarray
    share: np.ndarray


@dataclass(frozen=True, eq=False)
class DamageResult:
    """Palmgren-Miner damage of one stress history.

    Attributes
    ----------
    damage : float
        Total damage D = Σ n_i / N_i [-].
    life_repeats : float
        1 / D: how many times the history can be repeated (inf when D = 0).
    bins : DamageBins
        Per-bin table.
    equivalent_amplitude : numpy.ndarray
        σ_ar of each counted cycle [Pa].
    cycle_damage : numpy.ndarray
        n_i / N_i of each counted cycle [-].
    mean_correction : str
        The correction actually applied ("none" when no ultimate was given).
    survival : float
        Survival probability of the curve used [-].
    """

    damage: float
    life_repeats: float
    bins: DamageBins
    equivalent_amplitude: np.ndarray
    cycle_damage: np.ndarray
    mean_correction: str
    survival: float


def _bin_damage(amp: np.ndarray, count: np.ndarray, damage: np.ndarray, total: float, nbins: int) -> DamageBins:
    """Sum counts and damage into ``nbins`` equal bins of amplitude on [0, max]."""
    finite = np.isfinite(amp)
    top = float(amp[finite].max()) if finite.any() and amp[finite].max() > 0 else 1.0
    edges = np.linspace(0.0, top, nbins + 1)
    if not finite.all():
        edges = np.append(edges, np.inf)
    index = np.clip(np.searchsorted(edges[: nbins + 1], amp, side="right") - 1, 0, nbins - 1)
    index = np.where(finite, index, nbins)  # static failures: the [top, inf) bin
    n_bins = edges.size - 1
    bin_count = np.bincount(index, weights=count, minlength=n_bins)
    bin_damage = np.zeros(n_bins)
    np.add.at(bin_damage, index, damage)
    with np.errstate(invalid="ignore"):
        share = bin_damage / total if total > 0 else np.zeros(n_bins)
    return DamageBins(
        lower=_frozen_array(edges[:-1]),
        upper=_frozen_array(edges[1:]),
        count=_frozen_array(bin_count),
        damage=_frozen_array(bin_damage),
        share=_frozen_array(share),
    )


def miner_damage(
    cycles: Cycles,
    curve: SNCurve,
    survival: float = 0.5,
    ultimate: float | None = None,
    mean_correction: MeanCorrection = "goodman",
    *,
    nbins: int = 20,
) -> DamageResult:
    """Palmgren-Miner damage D = Σ n_i / N_i of rainflow-counted cycles.

    Parameters
    ----------
    cycles : Cycles
        Counted cycles (:func:`rainflow_cycles`) [Pa, cycles].
    curve : SNCurve
        S-N curve in the same stress measure [Pa].
    survival : float
        Survival probability of the P-S-N curve, 0 < p < 1; 0.5 median.
    ultimate : float or None
        Ultimate strength for the mean-stress correction [Pa]; None: no correction
        is applied (whatever ``mean_correction`` says; the result records "none").
    mean_correction : {"goodman", "gerber", "none"}
        Mean-stress correction of :func:`equivalent_amplitude`.
    nbins : int
        Number of equal amplitude bins of the summary table.

    Returns
    -------
    DamageResult
        Total damage, life in repeats of the history (1/D), per-bin table.
    """
    if mean_correction not in _MEAN_CORRECTIONS:
        raise ValueError(f"mean_correction must be one of {_MEAN_CORRECTIONS}, got {mean_correction!r}")
    if nbins < 1:
        raise ValueError("nbins must be >= 1")
    applied = "none" if ultimate is None else mean_correction
    amp = equivalent_amplitude(cycles.amplitude, cycles.mean, ultimate if ultimate is not None else 1.0, applied)
    n_fail = curve.cycles_to_failure(amp, survival)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_cycle = np.where(cycles.count > 0, cycles.count / n_fail, 0.0)
    total = float(per_cycle.sum())
    life = math.inf if total == 0.0 else 1.0 / total
    return DamageResult(
        damage=total,
        life_repeats=life,
        bins=_bin_damage(amp, cycles.count, per_cycle, total, nbins),
        equivalent_amplitude=_frozen_array(amp),
        cycle_damage=_frozen_array(per_cycle),
        mean_correction=applied,
        survival=float(survival),
    )


# ----------------------------------------------------------------------- duty cycle
@dataclass(frozen=True)
class LifeEstimate:
    """Fatigue life over a duty cycle of load blocks.

    Attributes
    ----------
    damage_rate : float
        Σ q_i D_i / T_i, damage per second of operation [1/s].
    seconds : float
        Life 1 / damage_rate [s] (inf for no damage).
    hours : float
        Life [h].
    block_share : dict[str, float]
        Each block's share of the damage [-] (sums to 1; 0 each when no damage).
    km : float or None
        Distance at the given vehicle speed [km]; None without a speed.
    """

    damage_rate: float
    seconds: float
    hours: float
    block_share: dict[str, float] = field(default_factory=dict)
    km: float | None = None


def extrapolate_life(
    damage_per_block: Mapping[str, float],
    block_duration_s: Mapping[str, float],
    duty_share: Mapping[str, float],
    vehicle_speed_m_s: float | None = None,
) -> LifeEstimate:
    """Life of a duty cycle of load blocks: hours = 1 / (3600 Σ q_i D_i / T_i).

    Parameters
    ----------
    damage_per_block : mapping str -> float
        Miner damage D_i ≥ 0 accumulated over one simulated run of block i [-].
    block_duration_s : mapping str -> float
        Duration T_i > 0 of that run [s].
    duty_share : mapping str -> float
        Share q_i of the operating time spent in block i, 0 ≤ q_i, Σ q_i ≤ 1 [-]
        (time outside the blocks is taken as damage-free).
    vehicle_speed_m_s : float or None
        Mean vehicle speed over the operating time [m/s] for the life in km.

    Returns
    -------
    LifeEstimate
        Damage rate [1/s], life [s, h, km] and each block's damage share.

    Examples
    --------
    D = 1e-6 in 10 s (q = 0.75) and 4e-6 in 20 s (q = 0.25): rate 1.25e-7 /s,
    life 2222.2 h, shares 0.6 / 0.4.
    """
    keys = set(damage_per_block)
    if keys != set(block_duration_s) or keys != set(duty_share):
        raise ValueError("damage_per_block, block_duration_s and duty_share need the same blocks")
    if not keys:
        raise ValueError("at least one block is needed")
    names = sorted(keys)
    damage = np.array([damage_per_block[k] for k in names], dtype=float)
    duration = np.array([block_duration_s[k] for k in names], dtype=float)
    share = np.array([duty_share[k] for k in names], dtype=float)
    if np.any(~(damage >= 0)) or np.any(~(duration > 0)) or np.any(~(share >= 0)):
        raise ValueError("damages must be >= 0, durations > 0 and shares >= 0")
    if share.sum() > 1.0 + 1e-9:
        raise ValueError(f"duty shares sum to {share.sum()} > 1")
    with np.errstate(invalid="ignore"):
        rates = np.where(share > 0, share * damage / duration, 0.0)
    rate = float(rates.sum())
    seconds = math.inf if rate == 0.0 else 1.0 / rate
    with np.errstate(invalid="ignore"):
        block = rates / rate if rate > 0 else np.zeros_like(rates)
    km = None
    if vehicle_speed_m_s is not None:
        if not vehicle_speed_m_s >= 0:
            raise ValueError("vehicle_speed_m_s must be >= 0")
        km = seconds * vehicle_speed_m_s / 1000.0 if vehicle_speed_m_s > 0 else 0.0
    return LifeEstimate(
        damage_rate=rate,
        seconds=seconds,
        hours=seconds / 3600.0,
        block_share={k: float(v) for k, v in zip(names, block)},
        km=km,
    )
