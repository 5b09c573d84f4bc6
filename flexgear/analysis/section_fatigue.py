"""Fatigue life of a shaft section from a saved result (``flexgear fatigue``).

    life = section_life(result, "clutch_spline")                   # a SectionLife
    life = section_life(result, "spline_root", ultimate=1483e6, below_knee="haibach")

Takes a ``[[section]]``'s stress channel (``section/<name>/von_mises`` or
``shear_stress``; builders/sections.py) over the window after ``settle`` [s], counts it
by rainflow, corrects the mean stress, and sums Miner's damage on an S-N curve
(:mod:`flexgear.analysis.fatigue`). The window is taken as one pass of a duty cycle
repeated without end: life [s] = window length / damage, and with the vehicle's
wheel radius (``[vehicle] wheel_radius_mm``) life [km] = distance driven in the
window / damage. The damage is split over the load blocks of the window — the
intervals between the case's shift events, named by the engaged gears — by the
sample where each counted cycle begins (the damage table per block).

Without a measured curve the S-N curve is Shigley's estimate from the tensile
strength (:meth:`~flexgear.analysis.fatigue.SNCurve.from_ultimate`; for a shear
channel scaled by 1/√3, and the mean corrected against the ultimate shear strength
≈ 0.67 S_ut, Shigley eq. 6-54); the strength is the shaft material's
``tensile_strength_MPa`` unless given. Below the endurance knee (``below_knee``): no
damage (``"none"``), Haibach's line of slope 2k − 1 (``"haibach"``; E. Haibach,
"Betriebsfestigkeit", 1970/2006: the choice when most cycles lie below the knee, as
in "Analysis on fatigue life of a certain gear transmission system"), or Basquin's
line continued (``"basquin"``, Miner elementary).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from flexgear.analysis.fatigue import SNCurve, miner_damage, rainflow_cycles

__all__ = ["SectionLife", "section_life", "section_lives", "sections_info", "duty_info", "STRESS_CHANNELS",
           "BELOW_KNEE"]

#: ``--stress`` choice -> the section channel
STRESS_CHANNELS = {"von_mises": "von_mises", "shear": "shear_stress"}
#: the S-N curve below its knee (module docstring)
BELOW_KNEE = ("none", "haibach", "basquin")
#: ultimate shear strength / tensile strength (Shigley eq. 6-54)
SHEAR_ULTIMATE_RATIO = 0.67


def sections_info(case) -> dict[str, dict]:
    """What a result keeps of each ``[[section]]`` of ``case`` (``result.info["sections"]``),
    so that ``flexgear fatigue`` needs only the result: shaft, z [m], outer and inner
    diameter of the shaft there [m], the stress-concentration factors, the shaft
    material and its tensile strength [Pa] (None when the case gives none)."""
    out = {}
    for s in case.gearbox.sections:
        shaft = case.gearbox.shaft(s.shaft)
        sec = shaft.section_at(s.z_position)
        out[s.name] = {"shaft": s.shaft, "z_m": s.z_position, "outer_d_m": sec.outer_diameter,
                       "inner_d_m": sec.inner_diameter, "torsion_factor": s.torsion_factor,
                       "bending_factor": s.bending_factor, "material": shaft.material.name,
                       "tensile_strength_Pa": shaft.material.tensile_strength}
    return out


def duty_info(case) -> dict:
    """What a result keeps of ``case``'s duty for a fatigue life: the shift schedule
    (``shifts``: time [s] and engaged gears, the load blocks of the damage table) and
    the vehicle's wheel radius [m] (``wheel_radius_m``, None without one) for the
    distance driven."""
    man = case.manoeuvre
    vehicle = man.vehicle
    return {"shifts": [{"time_s": e.time, "engaged": list(e.engaged)} for e in man.shifts],
            "wheel_radius_m": vehicle.wheel_radius if vehicle is not None else None}


@dataclass(frozen=True)
class SectionLife:
    """Miner damage of a section over one window and the life it gives.

    Attributes: section, channel, window (t0, t1) [s], damage [-] over the window,
    life_s / life_hours (inf when no cycle damages), cycles (counted, full-cycle
    equivalents), max_amplitude [Pa], bins (lower, upper [Pa], count, damage share
    per amplitude bin), blocks (name, t0, t1 [s], cycles, damage, share per load
    block), curve (the S-N curve used), ultimate [Pa], survival [-],
    mean_correction, below_knee, distance_m (driven in the window, None without a
    wheel radius or a vehicle speed), km (the life in km, or None)."""

    section: str
    channel: str
    window: tuple[float, float]
    damage: float
    life_s: float
    cycles: float
    max_amplitude: float
    bins: list[dict]
    blocks: list[dict]
    curve: SNCurve
    ultimate: float
    survival: float
    mean_correction: str
    below_knee: str
    distance_m: float | None = None
    km: float | None = None

    @property
    def life_hours(self) -> float:
        return self.life_s / 3600.0

    def as_dict(self) -> dict:
        return {"section": self.section, "channel": self.channel, "window_s": list(self.window),
                "damage": self.damage, "life_s": self.life_s, "life_hours": self.life_hours, "km": self.km,
                "distance_m": self.distance_m, "cycles": self.cycles, "max_amplitude_Pa": self.max_amplitude,
                "ultimate_Pa": self.ultimate, "survival": self.survival, "mean_correction": self.mean_correction,
                "below_knee": self.below_knee, "bins": self.bins, "blocks": self.blocks,
                "sn_curve": {"s_ref_Pa": self.curve.s_ref, "n_ref": self.curve.n_ref, "k": self.curve.k,
                             "endurance_Pa": self.curve.endurance, "knee": self.curve.knee, "k2": self.curve.k2,
                             "log10_std": self.curve.log10_std}}


def _ultimate(result, section: str, ultimate: float | None) -> float:
    if ultimate is None:
        ultimate = (result.info.get("sections") or {}).get(section, {}).get("tensile_strength_Pa")
        if ultimate is None:
            raise ValueError(f"no tensile strength for section {section!r}: give tensile_strength_MPa in the "
                             "[[material]] of its shaft, or the strength explicitly")
    if not ultimate > 0:
        raise ValueError(f"the tensile strength must be > 0 Pa, got {ultimate!r}")
    return float(ultimate)


def _curve(ultimate: float, shear: bool, log10_std: float, below_knee: str) -> SNCurve:
    curve = SNCurve.from_ultimate(ultimate, shear=shear, log10_std=log10_std)
    if below_knee == "haibach":
        return replace(curve, k2=2.0 * curve.k - 1.0)
    if below_knee == "basquin":
        return replace(curve, knee=False)
    return curve


def _blocks(shifts, t0: float, t1: float) -> list[tuple[str, float, float]]:
    """The load blocks (name, start, end) [s] of the window [t0, t1]: the intervals
    between shift events, named by the engaged gears (``neutral`` for none); the
    whole window as ``run`` without shift events."""
    events = sorted(((float(e["time_s"]), "+".join(e["engaged"]) or "neutral") for e in shifts or ()))
    if not events:
        return [("run", t0, t1)]
    out = []
    for i, (ts, name) in enumerate(events):
        te = events[i + 1][0] if i + 1 < len(events) else math.inf
        if i == 0 and ts > t0:
            out.append(("before " + name, t0, min(ts, t1)))
        a, b = max(ts, t0), min(te, t1)
        if b > a or (a == b == t1 and not out):
            out.append((name, a, b))
    return out


def _block_table(blocks, time: np.ndarray, cycles, cycle_damage: np.ndarray, total: float) -> list[dict]:
    start_t = time[cycles.start] if cycles.start is not None and len(cycles) else np.empty(0)
    rows = []
    for k, (name, a, b) in enumerate(blocks):
        last = k == len(blocks) - 1
        inside = (start_t >= a) & ((start_t <= b) if last else (start_t < b))
        d = float(cycle_damage[inside].sum())
        rows.append({"block": name, "t0_s": a, "t1_s": b, "cycles": float(cycles.count[inside].sum()),
                     "damage": d, "share": d / total if total > 0 else 0.0})
    return rows


def _distance(w, wheel_radius: float | None) -> float | None:
    """Distance driven [m] in the window: ∫ r |ω| dt of ``vehicle/speed``."""
    if wheel_radius is None or "vehicle/speed" not in w.channels:
        return None
    from scipy.integrate import trapezoid
    return float(wheel_radius * trapezoid(np.abs(w.channel("vehicle/speed")), w.time))


def section_life(result, section: str, ultimate: float | None = None, stress: str = "von_mises",
                 settle: float = 0.0, survival: float = 0.5, mean_correction: str = "goodman",
                 log10_std: float = 0.0, below_knee: str = "none", curve: SNCurve | None = None,
                 vehicle_speed: float | None = None, nbins: int = 10) -> SectionLife:
    """Life of ``section`` from ``result`` (see module docstring).

    Parameters
    ----------
    result : a :class:`~flexgear.results.result.Result` with the section's channels
    section : the ``[[section]]`` name
    ultimate : tensile strength S_ut [Pa] (> 0); None: the shaft material's, from
        ``result.info["sections"]``
    stress : ``"von_mises"`` or ``"shear"``
    settle : statistics from this time [s]
    survival : survival probability of the P-S-N curve (0.5: the median)
    mean_correction : ``"goodman"``, ``"gerber"`` or ``"none"``
    log10_std : scatter of log10 N (0: none)
    below_knee : ``"none"``, ``"haibach"`` or ``"basquin"`` (module docstring)
    curve : an S-N curve to use instead of the estimate
    vehicle_speed : mean road speed [m/s] for ``km``; None: the distance from
        ``vehicle/speed`` and the wheel radius in ``result.info["duty"]``, if any
    """
    if stress not in STRESS_CHANNELS:
        raise ValueError(f"stress must be one of {', '.join(STRESS_CHANNELS)}, got {stress!r}")
    if below_knee not in BELOW_KNEE:
        raise ValueError(f"below_knee must be one of {', '.join(BELOW_KNEE)}, got {below_knee!r}")
    channel = f"section/{section}/{STRESS_CHANNELS[stress]}"
    if channel not in result.channels:
        names = sorted({c.split("/")[1] for c in result.channels if c.startswith("section/")})
        raise KeyError(f"the result has no channel {channel!r} (sections: {', '.join(names) or 'none'}; "
                       "the equivalent and modal (superelement) models write section channels)")
    ultimate = _ultimate(result, section, ultimate)
    w = result.window(settle, None)
    t0, t1 = float(w.time[0]), float(w.time[-1])
    shear = stress == "shear"
    curve = curve or _curve(ultimate, shear, log10_std, below_knee)
    limit = ultimate * (SHEAR_ULTIMATE_RATIO if shear else 1.0)
    cycles = rainflow_cycles(w.channel(channel))
    dmg = miner_damage(cycles, curve, survival=survival, ultimate=limit, mean_correction=mean_correction,
                       nbins=nbins)
    duration = t1 - t0
    life = duration / dmg.damage if dmg.damage > 0 else math.inf
    b = dmg.bins
    bins = [{"lower_Pa": float(lo), "upper_Pa": float(hi), "cycles": float(n), "damage": float(d), "share": float(s)}
            for lo, hi, n, d, s in zip(b.lower, b.upper, b.count, b.damage, b.share) if n > 0]
    duty = result.info.get("duty") or {}
    blocks = _block_table(_blocks(duty.get("shifts"), t0, t1), w.time, cycles, dmg.cycle_damage, dmg.damage)
    distance = vehicle_speed * duration if vehicle_speed is not None else _distance(w, duty.get("wheel_radius_m"))
    km = None
    if distance is not None:
        km = distance / dmg.damage / 1000.0 if dmg.damage > 0 else math.inf
    return SectionLife(section=section, channel=channel, window=(t0, t1), damage=float(dmg.damage), life_s=life,
                       cycles=float(cycles.total), max_amplitude=float(np.max(cycles.amplitude, initial=0.0)),
                       bins=bins, blocks=blocks, curve=curve, ultimate=ultimate, survival=survival,
                       mean_correction=dmg.mean_correction, below_knee=below_knee, distance_m=distance, km=km)


def section_lives(result) -> dict[str, dict]:
    """The life of every section in ``result.info["sections"]`` with the defaults of
    :func:`section_life` (von Mises, Goodman, no damage below the knee, median curve,
    the whole run), for a run's summary: damage, life [h] and [km] (None when
    infinite or unknown), largest amplitude [Pa]; ``{"skipped": reason}`` for a section
    without a tensile strength or channels. ``flexgear fatigue`` gives the other options."""
    out = {}
    for name, sec in (result.info.get("sections") or {}).items():
        if sec.get("tensile_strength_Pa") is None:
            out[name] = {"skipped": "its shaft material has no tensile_strength_MPa"}
            continue
        if result.samples < 2 or f"section/{name}/von_mises" not in result.channels:
            out[name] = {"skipped": f"the {result.model} model writes no section channels"
                         if result.samples >= 2 else "fewer than two samples"}
            continue
        life = section_life(result, name)
        finite = math.isfinite(life.life_s)
        out[name] = {"channel": life.channel, "damage": life.damage, "max_amplitude_Pa": life.max_amplitude,
                     "life_h": life.life_hours if finite else None,
                     "km": life.km if finite and life.km is not None else None,
                     "infinite": not finite, "options": "von Mises, Goodman, knee (no damage below), median"}
    return out
