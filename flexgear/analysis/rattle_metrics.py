"""Rattle statistics of a gear pair from its mesh-force and speed channels
(docs/physics.md §7).

An *impact* is a contact onset: the normal force (either flank) goes from zero to
nonzero between two samples. Rattle is chaotic (docs/exudyn-notes.md): compare these
statistics between models and runs, not time histories.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RattleStats:
    """impacts_per_s [1/s], rattle_index [N·m·s/s = N·m: Σ J |Δω| per second,
    kg·m²·rad/s per s, the angular impulse of the impacts per second],
    mean_impulse [N·s] (normal-force impulse per impact),
    contact_fraction [-], back_flank_fraction [-] (share of contact time on the
    back flank), rms_acceleration [rad/s²] of the rattling gear, max_impulse [N·s]
    (the largest impulse of one impact), peak_force [N] (the largest |normal force|
    in the samples) and rms_force [N] (r.m.s. of the normal force over the samples,
    contact or not)."""

    impacts_per_s: float
    rattle_index: float
    mean_impulse: float
    contact_fraction: float
    back_flank_fraction: float
    rms_acceleration: float
    max_impulse: float = 0.0
    peak_force: float = 0.0
    rms_force: float = 0.0

    def as_dict(self) -> dict:
        return {k: float(v) for k, v in self.__dict__.items()}


def contact_onsets(force: np.ndarray) -> np.ndarray:
    """Sample indices where contact begins (|F| from 0 to > 0)."""
    c = np.abs(np.asarray(force)) > 0.0
    return np.flatnonzero(c[1:] & ~c[:-1]) + 1


def rattle_stats(time: np.ndarray, normal_force: np.ndarray, gear_speed: np.ndarray,
                 inertia: float) -> RattleStats:
    """Statistics of one pair over the samples given.

    normal_force : signed normal force [N] (positive on the load flank, negative on
    the back flank); gear_speed : spin speed of the rattling (loose or idle) gear
    [rad/s]; inertia : its polar inertia J [kg·m²]. The speed change of an impact is
    taken across its contact episode (last sample before it to first sample after it).
    """
    t = np.asarray(time, float)
    f = np.asarray(normal_force, float)
    w = np.asarray(gear_speed, float)
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    if duration <= 0.0:
        return RattleStats(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    contact = np.abs(f) > 0.0
    onsets = contact_onsets(f)
    ends = np.flatnonzero(contact[:-1] & ~contact[1:]) + 1
    dt = np.gradient(t)
    dw = []
    impulses = []
    for i in onsets:
        after = ends[ends > i]
        j = int(after[0]) if after.size else len(t) - 1
        dw.append(abs(w[min(j, len(w) - 1)] - w[i - 1]))
        impulses.append(float(np.sum(np.abs(f[i:j]) * dt[i:j])))
    acc = np.gradient(w, t)
    in_contact = float(np.mean(contact))
    back = float(np.sum(contact & (f < 0)) / max(1, np.sum(contact)))
    return RattleStats(
        impacts_per_s=len(onsets) / duration,
        rattle_index=float(inertia * np.sum(dw)) / duration,
        mean_impulse=float(np.mean(impulses)) if impulses else 0.0,
        contact_fraction=in_contact,
        back_flank_fraction=back,
        rms_acceleration=float(np.sqrt(np.mean(acc ** 2))),
        max_impulse=float(np.max(impulses)) if impulses else 0.0,
        peak_force=float(np.max(np.abs(f))),
        rms_force=float(np.sqrt(np.mean(f ** 2))),
    )
