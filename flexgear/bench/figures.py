"""Overlaid figures of several models' results (the paper figures a bench draws):
shaft speeds, each mesh's tangential / radial / axial force, bearing forces, and
the spectra of each mesh's normal force with the case's mesh-frequency markers."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from flexgear.atomic import staged
from flexgear.model.case import Case
from flexgear.results.result import Result

RPM = 60.0 / (2.0 * np.pi)


def _save(fig: Figure, path: Path) -> Path:
    with staged(path) as (tmp,):
        fig.savefig(tmp, dpi=110, format="png")
    return path


def _overlay(ax, results: dict[str, Result], channel: str, scale: float = 1.0) -> None:
    for name, r in results.items():
        if channel in r.channels:
            ax.plot(r.time, scale * r.channel(channel), lw=0.8, label=name)


def save_comparison_figures(case: Case, results: dict[str, Result], out: Path) -> list[Path]:
    paths = []
    shafts = [s.name for s in case.gearbox.shafts]
    fig = Figure(figsize=(9, 2.2 * len(shafts) + 0.6))
    axes = fig.subplots(len(shafts), 1, sharex=True, squeeze=False)[:, 0]
    for ax, s in zip(axes, shafts):
        _overlay(ax, results, f"shaft/{s}/speed", RPM)
        ax.set_ylabel(f"{s} [rpm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{case.name}: shaft speeds")
    paths.append(_save(fig, out / "shaft_speeds.png"))

    for mesh in case.gearbox.meshes:
        fig = Figure(figsize=(9, 7))
        axes = fig.subplots(3, 1, sharex=True)
        for ax, comp in zip(axes, ("tangential", "radial", "axial")):
            _overlay(ax, results, f"mesh/{mesh.name}/{comp}")
            ax.set_ylabel(f"{comp} [N]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
        axes[-1].set_xlabel("time [s]")
        fig.suptitle(f"{case.name}: mesh {mesh.name} forces on the wheel")
        paths.append(_save(fig, out / f"mesh_{mesh.name}.png"))

    bearings = [b.name for b in case.gearbox.bearings]
    if bearings:
        fig = Figure(figsize=(9, 1.8 * len(bearings) + 0.6))
        axes = fig.subplots(len(bearings), 1, sharex=True, squeeze=False)[:, 0]
        for ax, b in zip(axes, bearings):
            for name, r in results.items():
                if f"bearing/{b}/x" in r.channels:
                    ax.plot(r.time, np.hypot(r.channel(f"bearing/{b}/x"), r.channel(f"bearing/{b}/y")),
                            lw=0.8, label=name)
            ax.set_ylabel(f"{b}\nradial [N]", fontsize=8)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
        axes[-1].set_xlabel("time [s]")
        fig.suptitle(f"{case.name}: bearing radial forces")
        paths.append(_save(fig, out / "bearing_forces.png"))

    from flexgear.analysis.spectrum import case_markers, spectrum_of
    markers = [m for m in case_markers(case) if m.kind == "gmf"]
    for mesh in case.gearbox.meshes:
        fig = Figure(figsize=(9, 4))
        ax = fig.subplots()
        for name, r in results.items():
            ch = f"mesh/{mesh.name}/normal"
            if ch in r.channels and r.time[-1] - r.time[0] > 0.02:
                t0 = r.time[0] + 0.5 * (r.time[-1] - r.time[0])  # the steady second half
                sp = spectrum_of(r, ch, window="blackmanharris", t0=t0)
                ax.plot(sp.freq, sp.amplitude, lw=0.8, label=name)
        fmax = 4 * max((m.freq_hz for m in markers), default=1000.0)
        for m in markers:
            if m.freq_hz <= fmax:
                ax.axvline(m.freq_hz, color="k", lw=0.4, alpha=0.4)
        ax.set_xlim(0, fmax)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("normal force amplitude [N]")
        ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{case.name}: spectrum of mesh {mesh.name} (second half, Blackman-Harris)")
        paths.append(_save(fig, out / f"spectrum_{mesh.name}.png"))
    paths += _drivetrain_figure(case, results, out)
    if _speed_changes(case):
        paths += _spectrogram_figures(case, results, out, fmax=max((m.freq_hz for m in markers), default=3000.0))
    return paths


def _speed_changes(case: Case) -> bool:
    """True when the run's speeds change (an engine speed profile or a shift)."""
    man = case.manoeuvre
    return bool(man.engine is not None and man.engine.speed_profile) or len(man.shifts) > 1


def _spectrogram_figures(case: Case, results: dict[str, Result], out: Path, fmax: float) -> list[Path]:
    """Order maps: spectrogram (0.1 s Hann segments, 50 % overlap) of every mesh's
    normal force of one model (modal, else equivalent, else the first)."""
    from flexgear.analysis.spectrum import plot_spectrogram, spectrogram
    name = next((m for m in ("modal", "equivalent") if m in results), next(iter(results)))
    r = results[name]
    paths = []
    for mesh in case.gearbox.meshes:
        ch = f"mesh/{mesh.name}/normal"
        if ch not in r.channels or r.time[-1] - r.time[0] < 0.2:
            continue
        fig = Figure(figsize=(9, 4.5))
        ax = fig.subplots()
        nyquist = 0.5 / float(r.time[1] - r.time[0])
        plot_spectrogram(spectrogram(r.time, r.channel(ch), window="hann", segment_s=0.1), ax=ax,
                         fmax=min(fmax, nyquist), scale="log", unit="N")
        ax.set_title(f"{case.name}: spectrogram of mesh {mesh.name} normal force ({name})")
        paths.append(_save(fig, out / f"spectrogram_{mesh.name}.png"))
    return paths


def _drivetrain_figure(case: Case, results: dict[str, Result], out: Path) -> list[Path]:
    """Engine, clutch and vehicle channels overlaid (cases with a clutch or a vehicle)."""
    from flexgear.results.plots import plot_drivetrain
    fig = plot_drivetrain(results, title=f"{case.name}: engine, clutch and vehicle")
    return [] if fig is None else [_save(fig, out / "drivetrain.png")]
