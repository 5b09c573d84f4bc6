"""Fatigue life of a shaft section from a saved result (``flexgear fatigue``).

    life = section_life(result, "spline_root", ultimate=1483e6)   # a SectionLife

Takes a ``[[section]]``'s stress channel (``section/<name>/von_mises`` or
``shear_stress``; builders/sections.py) over the window after ``settle`` [s], counts it
by rainflow, corrects the mean stress, and sums Miner's damage on an S-N curve
(:mod:`flexgear.analysis.fatigue`). The window is taken as one block of a duty
cycle repeated without end: life [s] = window length / damage. Without a measured
curve the S-N curve is Shigley's estimate from the tensile strength
(:meth:`~flexgear.analysis.fatigue.SNCurve.from_ultimate`; for a shear channel scaled
by 1/√3, and the mean corrected against the ultimate shear strength ≈ 0.67 S_ut,
Shigley eq. 6-54).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexgear.analysis.fatigue import SNCurve, miner_damage, rainflow_cycles

__all__ = ["SectionLife", "section_life", "STRESS_CHANNELS"]

#: ``--stress`` choice -> the section channel
STRESS_CHANNELS = {"von_mises": "von_mises", "shear": "shear_stress"}
#: ultimate shear strength / tensile strength (Shigley eq. 6-54)
SHEAR_ULTIMATE_RATIO = 0.67


@dataclass(frozen=True)
class SectionLife:
    """Miner damage of a section over one window and the life it gives.

    Attributes: section, channel, window (t0, t1) [s], damage [-] over the window,
    life_s / life_hours (inf when no cycle damages), cycles (counted, full-cycle
    equivalents), max_amplitude [Pa], bins (lower, upper [Pa], count, damage share
    per bin), curve (the S-N curve used), survival [-], mean_correction, km (life at
    ``vehicle_speed`` [m/s] if one was given)."""

    section: str
    channel: str
    window: tuple[float, float]
    damage: float
    life_s: float
    cycles: float
    max_amplitude: float
    bins: list[dict]
    curve: SNCurve
    survival: float
    mean_correction: str
    km: float | None = None

    @property
    def life_hours(self) -> float:
        return self.life_s / 3600.0

    def as_dict(self) -> dict:
        return {"section": self.section, "channel": self.channel, "window_s": list(self.window),
                "damage": self.damage, "life_s": self.life_s, "life_hours": self.life_hours, "km": self.km,
                "cycles": self.cycles, "max_amplitude_Pa": self.max_amplitude, "survival": self.survival,
                "mean_correction": self.mean_correction, "bins": self.bins,
                "sn_curve": {"s_ref_Pa": self.curve.s_ref, "n_ref": self.curve.n_ref, "k": self.curve.k,
                             "endurance_Pa": self.curve.endurance, "knee": self.curve.knee,
                             "log10_std": self.curve.log10_std}}


def section_life(result, section: str, ultimate: float, stress: str = "von_mises", settle: float = 0.0,
                 survival: float = 0.5, mean_correction: str = "goodman", log10_std: float = 0.0,
                 curve: SNCurve | None = None, vehicle_speed: float | None = None, nbins: int = 10) -> SectionLife:
    """Life of ``section`` from ``result`` (see module docstring).

    Parameters
    ----------
    result : a :class:`~flexgear.results.result.Result` with the section's channels
    section : the ``[[section]]`` name
    ultimate : tensile strength S_ut [Pa] (> 0)
    stress : ``"von_mises"`` or ``"shear"``
    settle : statistics from this time [s]
    survival : survival probability of the P-S-N curve (0.5: the median)
    mean_correction : ``"goodman"``, ``"gerber"`` or ``"none"``
    log10_std : scatter of log10 N (0: none)
    curve : an S-N curve to use instead of the estimate
    vehicle_speed : [m/s]; gives ``km``
    """
    if stress not in STRESS_CHANNELS:
        raise ValueError(f"stress must be one of {', '.join(STRESS_CHANNELS)}, got {stress!r}")
    if not ultimate > 0:
        raise ValueError(f"the tensile strength must be > 0 Pa, got {ultimate!r}")
    channel = f"section/{section}/{STRESS_CHANNELS[stress]}"
    if channel not in result.channels:
        names = sorted({c.split("/")[1] for c in result.channels if c.startswith("section/")})
        raise KeyError(f"the result has no channel {channel!r} (sections: {', '.join(names) or 'none'}; "
                       "only the equivalent model writes section channels)")
    w = result.window(settle, None)
    t0, t1 = float(w.time[0]), float(w.time[-1])
    shear = stress == "shear"
    curve = curve or SNCurve.from_ultimate(ultimate, shear=shear, log10_std=log10_std)
    limit = ultimate * (SHEAR_ULTIMATE_RATIO if shear else 1.0)
    cycles = rainflow_cycles(w.channel(channel))
    dmg = miner_damage(cycles, curve, survival=survival, ultimate=limit, mean_correction=mean_correction,
                       nbins=nbins)
    duration = t1 - t0
    life = duration / dmg.damage if dmg.damage > 0 else float("inf")
    b = dmg.bins
    bins = [{"lower_Pa": float(lo), "upper_Pa": float(hi), "cycles": float(n), "damage": float(d), "share": float(s)}
            for lo, hi, n, d, s in zip(b.lower, b.upper, b.count, b.damage, b.share) if n > 0]
    km = life * vehicle_speed / 1000.0 if vehicle_speed is not None else None
    return SectionLife(section=section, channel=channel, window=(t0, t1), damage=float(dmg.damage), life_s=life,
                       cycles=float(cycles.total), max_amplitude=float(np.max(cycles.amplitude, initial=0.0)),
                       bins=bins, curve=curve, survival=survival, mean_correction=dmg.mean_correction, km=km)
