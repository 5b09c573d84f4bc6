"""Spectra of chosen channels at every study point (``[report] spectra``), and their
figure: one panel per channel, one line per point — e.g. a bearing force at bearing
clearances 0 and 0.3 mm, as "Analysis on fatigue life of a certain gear transmission
system" compares them (its Fig. 5).

On the worker (:func:`point_spectra`) each channel's single-sided Hann amplitude
spectrum over the run after the settle time (:func:`flexgear.analysis.spectrum.
amplitude_spectrum`) is reduced to at most :data:`MAX_BINS` values below
:data:`F_MAX` by peak hold — the largest amplitude of each run of adjacent bins — so
that a line keeps its height when it is thinned; it travels in the point's summary.
The figure: :func:`flexgear.study.figures.spectra_figure`.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["MAX_BINS", "F_MAX", "ITEM_KINDS", "check_channels", "point_spectra"]

MAX_BINS = 2000
F_MAX = 5000.0  # Hz: the mesh orders and sidebands of a vehicle gearbox
#: channel prefix -> the case items whose names follow it (checked before anything runs)
ITEM_KINDS = {"bearing": "bearings", "mesh": "meshes", "gear": "gears", "shaft": "shafts", "section": "sections"}


def check_channels(case, channels, fail) -> None:
    """``fail(field, reason)`` for a channel ``kind/name/...`` whose case item does not exist."""
    for i, ch in enumerate(channels):
        parts = ch.split("/")
        if len(parts) >= 3 and parts[0] in ITEM_KINDS:
            names = [it.name for it in getattr(case.gearbox, ITEM_KINDS[parts[0]])]
            if parts[1] not in names:
                fail(f"report.spectra[{i}]", f"{ch!r}: the case has no {parts[0]} {parts[1]!r} "
                                             f"(it has: {', '.join(names) or 'none'})")


def _peak_hold(freq: np.ndarray, amp: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    if freq.size <= n:
        return freq, amp
    k = math.ceil(freq.size / n)
    m = freq.size // k * k
    f = freq[:m].reshape(-1, k)
    a = amp[:m].reshape(-1, k)
    i = np.argmax(a, axis=1)
    rows = np.arange(a.shape[0])
    return f[rows, i], a[rows, i]


def point_spectra(result, channels, settle_time: float) -> dict:
    """channel -> ``{"unit", "freq_hz", "amplitude"}`` (lists), or ``{"missing": reason}``."""
    from flexgear.analysis.spectrum import amplitude_spectrum
    out = {}
    after = result.samples >= 2 and float(result.time[-1]) > settle_time
    w = result.window(settle_time, None) if after else None
    for ch in channels:
        if w is None or w.samples < 4:
            out[ch] = {"missing": "fewer than 4 samples after the settle time"}
            continue
        if ch not in w.channels:
            out[ch] = {"missing": f"the {result.model} model writes no channel {ch}"}
            continue
        s = amplitude_spectrum(w.time, w.channel(ch), window="hann", unit=w.unit(ch))
        keep = s.freq <= F_MAX
        f, a = _peak_hold(s.freq[keep], s.amplitude[keep], MAX_BINS)
        out[ch] = {"unit": s.unit, "df_hz": s.df, "freq_hz": f.tolist(), "amplitude": a.tolist()}
    return out
