"""Overlaid figures of several models' results (the paper figures a bench draws).

Files (:func:`save_comparison_figures`):

``shaft_speeds.png``, ``mesh_<mesh>.png``, ``bearing_forces.png``, ``transmission_error.png``
    time plots: per row the whole run (the steady window's start dotted, the zoom
    shaded) and beside it a zoom on the last :data:`~flexgear.results.plots.ZOOM_PERIODS`
    mesh periods of the run at full resolution, short enough to see the
    mesh-frequency ripple (a mesh's own GMF for its forces and its deflection; the
    lowest GMF of the loaded meshes for speeds and bearings). Each model has its
    own colour and dash pattern (:func:`~flexgear.results.plots.model_style`: the
    rigid trace is drawn thin and dashed on top of the modal one, so it cannot hide
    under it), one legend above the axes, outside the data. The transmission-error
    figure is each mesh's ``mesh/<name>/deflection`` (load-flank penetration beyond
    half the backlash, along the tooth normal) in µm.
``spectrum_bearing_<bearing>.png``
    the radial force spectrum of each bearing with clearance (:func:`bearing_spectrum_figure`)
``spectrum_<mesh>.png``
    amplitude spectrum of each mesh's normal force over the steady window
    (Blackman-Harris), log amplitude, against frequency [Hz] or order of the input
    shaft, with labelled markers: the mesh's GMF and harmonics, the other meshes'
    GMF, the shafts' rotation orders (from the reference model's mean speeds in the
    window, :func:`flexgear.analysis.spectrum.case_markers`). A model whose mesh law
    has no stiffness ripple (``info["mesh_laws"][mesh]`` with ``harmonics == 0``,
    or the IMPACT law of the rigid model) gets a note in the figure: nothing
    excites it at the GMF, which is why its spectrum lies decades lower.
``rattle.png``
    bar charts per rattling pair and model: impacts per second, rattle index, mean
    impulse (cases with rattling pairs).
``drivetrain.png``, ``spectrogram_<mesh>.png``
    engine / clutch / vehicle channels; order maps of runs whose speed changes.

Every figure is also available as a function returning the
:class:`~matplotlib.figure.Figure` (``*_figure``), so that its data can be checked.
"""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory

from flexgear.atomic import staged
from flexgear.model.case import Case
from flexgear.model.train import loaded_meshes, rattling_pairs
from flexgear.results.plots import TimeRow, draw_time_rows, model_style, steady_zoom
from flexgear.results.result import Result, window_indices

RPM = 60.0 / (2.0 * np.pi)
M_TO_UM = 1e6
#: GMF orders marked in the spectra (fundamental included); the spectrum spans
#: 0 … (SPECTRUM_HARMONICS + 1) × the mesh's GMF.
SPECTRUM_HARMONICS = 5
#: gid of the note on a spectrum that explains a model without stiffness ripple.
NOTE_GID = "flexgear-note"
MARKER_GID = "flexgear-marker"


def _save(fig: Figure, path: Path) -> Path:
    with staged(path) as (tmp,):
        fig.savefig(tmp, dpi=110, format="png")
    return path


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


# --------------------------------------------------------------------------- #
# window, reference, mesh frequencies
# --------------------------------------------------------------------------- #
def steady_window_of(results: dict[str, Result], comparison: dict | None = None) -> tuple[float, float]:
    """(t0, t1) [s]: the comparison's steady window, else the second half of the run."""
    win = (comparison or {}).get("window")
    if win:
        return float(win["t0_s"]), float(win["t1_s"])
    start = min(float(r.time[0]) for r in results.values())
    end = max(float(r.time[-1]) for r in results.values())
    return start + 0.5 * (end - start), end


def _reference(results: dict[str, Result], comparison: dict | None) -> str:
    ref = (comparison or {}).get("reference")
    if ref in results:
        return ref
    return next((m for m in ("modal", "equivalent", "rigid") if m in results), next(iter(results)))


def _part(r: Result, window: tuple[float, float]) -> Result | None:
    i0, i1, _, _ = window_indices(r.time, *window)
    return r.window(*window) if i1 - i0 >= 2 else None


def spectrum_markers(case: Case, results: dict[str, Result], window: tuple[float, float],
                     reference: str | None = None, harmonics: int = SPECTRUM_HARMONICS) -> list:
    """The case's GMF (with harmonics) and shaft-frequency markers at the mean
    speeds of the reference model in ``window`` (else the case's initial speeds)."""
    from flexgear.analysis.spectrum import case_markers, mean_speeds
    ref = results.get(reference or _reference(results, None))
    part = None if ref is None else _part(ref, window)
    if part is not None:
        try:
            return case_markers(case, speeds=mean_speeds(part), harmonics=harmonics)
        except (ValueError, KeyError, TypeError):
            pass
    try:
        return case_markers(case, harmonics=harmonics)
    except (ValueError, KeyError, TypeError):
        return []


def mesh_frequencies(markers) -> dict[str, float]:
    """{mesh: GMF [Hz]} of the fundamental markers."""
    return {m.source: m.freq_hz for m in markers if m.kind == "gmf" and m.order == 1}


def _zoom(results: dict[str, Result], reference: str, freq_hz: float | None) -> tuple[float, float] | None:
    return steady_zoom(results[reference].time, None if not freq_hz else 1.0 / freq_hz)


def _global_zoom(case: Case, results: dict[str, Result], reference: str, gmf: dict[str, float]):
    loaded = [gmf[m.name] for m in loaded_meshes(case) if gmf.get(m.name)]
    pool = loaded or [f for f in gmf.values() if f]
    return _zoom(results, reference, min(pool) if pool else None)


# --------------------------------------------------------------------------- #
# time plots
# --------------------------------------------------------------------------- #
def _lines(results: dict[str, Result], channel: str, scale: float = 1.0, fn=None) -> list[tuple]:
    out = []
    for i, (name, r) in enumerate(results.items()):
        if fn is not None:
            y = fn(r)
        elif channel in r.channels:
            y = scale * np.asarray(r.channel(channel), float)
        else:
            y = None
        if y is not None:
            out.append((name, r.time, y, model_style(name, i)))
    return out


def _time_figure(rows: list[TimeRow], title: str, zoom, window, row_height: float = 2.0) -> Figure:
    fig = _figure(12.0, row_height * len(rows) + 1.0)
    draw_time_rows(fig, rows, zoom=zoom, legend="figure", window=window)
    fig.suptitle(title)
    return fig


def shaft_speed_figure(case: Case, results: dict[str, Result], window: tuple[float, float] | None = None,
                       zoom: tuple[float, float] | None = None) -> Figure:
    """Speed of every shaft [rpm], models overlaid, whole run and zoom."""
    rows = [TimeRow(f"{s.name} [rpm]", _lines(results, f"shaft/{s.name}/speed", RPM)) for s in case.gearbox.shafts]
    return _time_figure(rows, f"{case.name}: shaft speeds", zoom, window)


def mesh_force_figure(case: Case, results: dict[str, Result], mesh: str, window: tuple[float, float] | None = None,
                      zoom: tuple[float, float] | None = None) -> Figure:
    """Tangential, radial and axial force of ``mesh`` on the wheel [N], models overlaid."""
    rows = [TimeRow(f"{comp} [N]", _lines(results, f"mesh/{mesh}/{comp}"))
            for comp in ("tangential", "radial", "axial")]
    return _time_figure(rows, f"{case.name}: mesh {mesh} forces on the wheel", zoom, window, 2.2)


def bearing_force_figure(case: Case, results: dict[str, Result], window: tuple[float, float] | None = None,
                         zoom: tuple[float, float] | None = None) -> Figure | None:
    """Radial force |(x, y)| of every bearing [N], models overlaid; None without bearings."""
    rows = []
    for b in case.gearbox.bearings:
        def radial(r, b=b.name):
            if f"bearing/{b}/x" not in r.channels or f"bearing/{b}/y" not in r.channels:
                return None
            return np.hypot(r.channel(f"bearing/{b}/x"), r.channel(f"bearing/{b}/y"))
        rows.append(TimeRow(f"{b.name}\nradial [N]", _lines(results, "", fn=radial)))
    if not rows:
        return None
    return _time_figure(rows, f"{case.name}: bearing radial forces", zoom, window, 1.7)


def transmission_error_figure(case: Case, results: dict[str, Result], window: tuple[float, float] | None = None,
                              zooms: dict[str, tuple[float, float] | None] | None = None) -> Figure | None:
    """``mesh/<name>/deflection`` of every mesh in µm (× 1e6 of the channel in m),
    models overlaid; per mesh a zoom on its own last mesh periods showing each
    model's ripple about its mean there (the models' static deflections differ by
    far more than their ripple; the means are in the zoom's legend). None when no
    result has a deflection channel."""
    zooms = zooms or {}
    rows = []
    for m in case.gearbox.meshes:
        lines = _lines(results, f"mesh/{m.name}/deflection", M_TO_UM)
        if lines:
            rows.append(TimeRow(f"{m.name} [µm]", lines, zoom=zooms.get(m.name), about_mean=True, unit="µm"))
    if not rows:
        return None
    return _time_figure(rows, f"{case.name}: transmission error — mesh deflection along the tooth normal "
                              "(load flank, beyond half the backlash; < 0: open)", None, window, 1.8)


# --------------------------------------------------------------------------- #
# spectra
# --------------------------------------------------------------------------- #
def no_ripple_reason(result: Result, mesh: str) -> str | None:
    """Why ``result``'s mesh law has no stiffness ripple at the mesh frequency, or
    None when it has one (or the law is not recorded)."""
    law = (result.info.get("mesh_laws") or {}).get(mesh)
    if not law:
        return None
    if law.get("kind") == "impact":
        return "IMPACT contact law (Hertz K·δ^e, constant in the mesh phase)"
    if law.get("harmonics") == 0:
        return "constant mesh stiffness (no time-varying harmonics)"
    return None


def _order_base(case: Case, markers) -> tuple[str, float] | None:
    shaft = case.manoeuvre.engine.shaft if case.manoeuvre.engine is not None else case.gearbox.shafts[0].name
    for m in markers:
        if m.kind == "shaft" and m.source == shaft and m.freq_hz > 0:
            return shaft, m.freq_hz
    return None


def _ripple_note(name: str, why: str, at_gmf: dict[str, float], reasons: dict[str, str]) -> str:
    """The note of a model without stiffness ripple, with its GMF line against the
    strongest GMF line of the models that have ripple (in decades, measured)."""
    text = f"{name}: {why}: no stiffness ripple excites the mesh at its GMF"
    others = {m: a for m, a in at_gmf.items() if m not in reasons and a > 0.0}
    own = at_gmf.get(name)
    if own is None or not others:
        return textwrap.fill(text + ".", 95)
    other = max(others, key=others.get)
    if own > 0.0 and others[other] / own >= 10 ** 0.5:
        text += (f"; which is why its spectrum lies lower: at the GMF {own:.3g} N, "
                 f"{math.log10(others[other] / own):.1f} decades below {other} ({others[other]:.3g} N)")
    else:
        text += f"; at the GMF {own:.3g} N against {other}'s {others[other]:.3g} N"
    return textwrap.fill(text + ".", 95)


def _draw_spectrum_markers(ax, markers, mesh: str, fmax: float, scale: float) -> None:
    """Labelled vertical lines (gid :data:`MARKER_GID`): ``mesh``'s GMF and harmonics,
    the other meshes' GMF, the shafts' rotation frequencies; labels of lines closer
    than 2 % of the span share one text."""
    trans = blended_transform_factory(ax.transData, ax.transAxes)
    drawn = []
    for m in markers:
        if not (0.0 < m.freq_hz <= fmax):
            continue
        if m.kind == "gmf" and m.source == mesh:
            style = {"color": "tab:red", "ls": "--", "lw": 0.9}
            label = f"{mesh} " + ("GMF" if m.order == 1 else f"{m.order}×GMF")
        elif m.kind == "gmf" and m.order == 1:
            style, label = {"color": "0.45", "ls": "-.", "lw": 0.6}, m.label
        elif m.kind == "shaft":
            style, label = {"color": "tab:green", "ls": ":", "lw": 0.8}, f"{m.source} 1×"
        else:
            continue
        x = m.freq_hz * scale
        ax.axvline(x, alpha=0.8, gid=MARKER_GID, zorder=1, **style)
        drawn.append((x, label, style["color"]))
    drawn.sort()
    groups: list[list] = []
    for x, label, colour in drawn:
        if groups and x - groups[-1][-1][0] < 0.02 * fmax * scale:
            groups[-1].append((x, label, colour))
        else:
            groups.append([(x, label, colour)])
    for g in groups:
        x = g[-1][0]
        ax.text(x, 0.985, " " + " / ".join(lab for _, lab, _ in g), transform=trans, rotation=90, va="top",
                ha="right", fontsize=6.5, color=g[0][2], gid=MARKER_GID)


def spectrum_figure(case: Case, results: dict[str, Result], mesh: str, window: tuple[float, float] | None = None,
                    axis: str = "frequency", reference: str | None = None, markers=None) -> Figure:
    """Amplitude spectrum of ``mesh``'s normal force over ``window`` (default the
    second half of the run), every model, Blackman-Harris, log amplitude [N].

    axis : ``"frequency"`` (x in Hz) or ``"order"`` (x in orders of the input
        shaft: frequency / its rotation frequency in the window)

    Markers (gid :data:`MARKER_GID`, each labelled): the mesh's GMF and its
    harmonics (red dashed), the other meshes' GMF (grey dash-dot), the shafts'
    rotation frequencies (green dotted). A model without stiffness ripple
    (:func:`no_ripple_reason`) gets a note (gid :data:`NOTE_GID`).
    """
    from flexgear.analysis.spectrum import spectrum_of
    if axis not in ("frequency", "order"):
        raise ValueError(f"axis must be 'frequency' or 'order', got {axis!r}")
    window = window or steady_window_of(results)
    reference = reference or _reference(results, None)
    markers = spectrum_markers(case, results, window, reference) if markers is None else markers
    base = _order_base(case, markers) if axis == "order" else None
    if axis == "order" and base is None:
        raise ValueError("no rotation frequency of the input shaft to give orders against")
    scale = 1.0 / base[1] if base else 1.0
    gmf = mesh_frequencies(markers)
    own = gmf.get(mesh) or max(gmf.values(), default=1000.0)
    fmax = (SPECTRUM_HARMONICS + 1) * own
    fig = _figure(11.0, 5.0)
    ax = fig.subplots()
    ch = f"mesh/{mesh}/normal"
    at_gmf, reasons, top, lows = {}, {}, 0.0, []
    for i, (name, r) in enumerate(results.items()):
        part = _part(r, window) if ch in r.channels else None
        if part is None or part.samples < 64 or part.time[-1] - part.time[0] <= 0.0:
            continue
        sp = spectrum_of(part, ch, window="blackmanharris")
        ax.plot(sp.freq[1:] * scale, sp.amplitude[1:], label=name, **model_style(name, i))
        positive = sp.amplitude[1:][sp.amplitude[1:] > 0.0]
        if positive.size:
            top = max(top, float(np.max(positive)))
            lows.append(float(np.percentile(positive, 1)))
        if gmf.get(mesh):
            k = sp.bin_of(gmf[mesh])
            at_gmf[name] = float(np.max(sp.amplitude[max(1, k - 1):k + 2]))
        why = no_ripple_reason(r, mesh)
        if why:
            reasons[name] = why
    notes = [_ripple_note(name, why, at_gmf, reasons) for name, why in reasons.items()]
    _draw_spectrum_markers(ax, markers, mesh, fmax, scale)
    ax.set_xlim(0.0, fmax * scale)
    ax.set_yscale("log", nonpositive="mask")
    if top > 0.0:  # every model's lines, however many decades apart
        ax.set_ylim(max(0.5 * min(lows), top * 1e-12), top * 5.0)
    ax.set_xlabel("frequency [Hz]" if base is None else f"order of the {base[0]} shaft "
                  f"(1 = {base[1]:.4g} Hz) [–]")
    ax.set_ylabel("normal force amplitude [N]")
    ax.grid(True, alpha=0.3, which="both", lw=0.3)
    if ax.get_lines():
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    if notes:
        ax.text(0.01, 0.02, "\n".join(notes), transform=ax.transAxes, fontsize=7, va="bottom", ha="left",
                gid=NOTE_GID, bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.9})
    ax.set_title(f"{case.name}: spectrum of mesh {mesh} normal force, steady window "
                 f"{window[0]:.4g}–{window[1]:.4g} s (Blackman-Harris)", fontsize=10)
    return fig


def bearing_spectrum_figure(case: Case, results: dict[str, Result], bearing: str,
                            window: tuple[float, float] | None = None, reference: str | None = None,
                            markers=None) -> Figure:
    """Amplitude spectrum of ``bearing``'s radial force |F_xy| (the force on the
    housing, mean removed) over ``window``, every model, Blackman-Harris, log
    amplitude [N], with the meshes' GMFs and the shafts' rotation frequencies marked:
    the figure of the rigid-flex transmission study's clearance comparison (at zero
    clearance the mesh frequency and its multiples; with clearance a continuous
    low-frequency spectrum and sidebands)."""
    from flexgear.analysis.spectrum import amplitude_spectrum
    window = window or steady_window_of(results)
    reference = reference or _reference(results, None)
    markers = spectrum_markers(case, results, window, reference) if markers is None else markers
    gmf = mesh_frequencies(markers)
    fmax = (SPECTRUM_HARMONICS + 1) * max(gmf.values(), default=1000.0)
    fig = _figure(11.0, 5.0)
    ax = fig.subplots()
    top, lows = 0.0, []
    keys = (f"bearing/{bearing}/x", f"bearing/{bearing}/y")
    for i, (name, r) in enumerate(results.items()):
        part = _part(r, window) if all(k in r.channels for k in keys) else None
        if part is None or part.samples < 64 or part.time[-1] - part.time[0] <= 0.0:
            continue
        radial = np.hypot(part.channel(keys[0]), part.channel(keys[1]))
        sp = amplitude_spectrum(part.time, radial, window="blackmanharris", unit="N")
        ax.plot(sp.freq[1:], sp.amplitude[1:], label=name, **model_style(name, i))
        positive = sp.amplitude[1:][sp.amplitude[1:] > 0.0]
        if positive.size:
            top = max(top, float(np.max(positive)))
            lows.append(float(np.percentile(positive, 1)))
    _draw_spectrum_markers(ax, markers, "", fmax, 1.0)
    ax.set_xlim(0.0, fmax)
    ax.set_yscale("log", nonpositive="mask")
    if top > 0.0:
        ax.set_ylim(max(0.5 * min(lows), top * 1e-12), top * 5.0)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("radial force amplitude [N]")
    ax.grid(True, alpha=0.3, which="both", lw=0.3)
    if ax.get_lines():
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    clearance = next(b.radial_clearance for b in case.gearbox.bearings if b.name == bearing)
    ax.set_title(f"{case.name}: spectrum of bearing {bearing}'s radial force (clearance {clearance * 1e3:g} mm), "
                 f"steady window {window[0]:.4g}–{window[1]:.4g} s (Blackman-Harris)", fontsize=10)
    return fig


# --------------------------------------------------------------------------- #
# rattle
# --------------------------------------------------------------------------- #
RATTLE_PANELS = (("impacts_per_s", "impacts per second [1/s]"),
                 ("rattle_index", "rattle index Σ J|Δω| / s [N·m]"),
                 ("mean_impulse", "mean impulse per impact [N·s]"))


def rattle_figure(case: Case, rattle: dict[str, dict[str, dict]], window: tuple[float, float] | None = None
                  ) -> Figure | None:
    """Bar charts per rattling pair (loose gear) and model of the comparison's
    ``rattle`` statistics (:data:`RATTLE_PANELS`); one bar container per model and
    panel, labelled by model; a missing value (no samples in the window) is no bar.
    None without rattling pairs."""
    if not rattle:
        return None
    meshes = list(rattle)
    models = list(dict.fromkeys(m for per in rattle.values() for m in per))
    gears = rattling_pairs(case)
    fig = _figure(12.0, 4.2)
    axes = fig.subplots(1, len(RATTLE_PANELS), squeeze=False)[0]
    x = np.arange(len(meshes))
    width = 0.8 / max(1, len(models))
    for ax, (key, label) in zip(axes, RATTLE_PANELS):
        for i, name in enumerate(models):
            vals = [rattle[m].get(name, {}).get(key) for m in meshes]
            y = np.array([np.nan if v is None else float(v) for v in vals])
            st = model_style(name, i)
            ax.bar(x - 0.4 + width * (i + 0.5), np.nan_to_num(y, nan=0.0), width, color=st["color"],
                   label=name, edgecolor="black", linewidth=0.4, hatch=("//" if i % 2 else None))
        ax.set_xticks(x, [f"{m}\n({gears.get(m, '?')})" for m in meshes], fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize="small", frameon=False)
    span = "" if window is None else f", steady window {window[0]:.4g}–{window[1]:.4g} s"
    fig.suptitle(f"{case.name}: rattle per loose gear{span}")
    return fig


# --------------------------------------------------------------------------- #
# all of them
# --------------------------------------------------------------------------- #
def save_comparison_figures(case: Case, results: dict[str, Result], out: Path, comparison: dict | None = None,
                            spectrum_axis: str = "frequency") -> list[Path]:
    """Write the bench figures (module docstring) into ``out``; returns the paths.

    comparison : the comparison (:func:`flexgear.bench.compare.compare`): its
        steady window, reference and rattle statistics; None: the second half
        of the run, the most detailed model, no rattle figure
    spectrum_axis : ``"frequency"`` or ``"order"`` (of the input shaft)
    """
    out = Path(out)
    window = steady_window_of(results, comparison)
    reference = _reference(results, comparison)
    markers = spectrum_markers(case, results, window, reference)
    gmf = mesh_frequencies(markers)
    zoom = _global_zoom(case, results, reference, gmf)
    mesh_zoom = {m.name: _zoom(results, reference, gmf.get(m.name)) or zoom for m in case.gearbox.meshes}
    paths = [_save(shaft_speed_figure(case, results, window, zoom), out / "shaft_speeds.png")]
    for mesh in case.gearbox.meshes:
        paths.append(_save(mesh_force_figure(case, results, mesh.name, window, mesh_zoom[mesh.name]),
                           out / f"mesh_{mesh.name}.png"))
    fig = bearing_force_figure(case, results, window, zoom)
    if fig is not None:
        paths.append(_save(fig, out / "bearing_forces.png"))
    fig = transmission_error_figure(case, results, window, mesh_zoom)
    if fig is not None:
        paths.append(_save(fig, out / "transmission_error.png"))
    if window[1] - window[0] > 0.01:
        axis = spectrum_axis if spectrum_axis == "frequency" or _order_base(case, markers) else "frequency"
        for mesh in case.gearbox.meshes:
            fig = spectrum_figure(case, results, mesh.name, window, axis, reference, markers)
            paths.append(_save(fig, out / f"spectrum_{mesh.name}.png"))
        for b in case.gearbox.bearings:  # the bearings with clearance (builders/parts/bearing_clearance.py)
            if b.radial_clearance > 0.0:
                fig = bearing_spectrum_figure(case, results, b.name, window, reference, markers)
                paths.append(_save(fig, out / f"spectrum_bearing_{b.name}.png"))
    fig = rattle_figure(case, (comparison or {}).get("rattle") or {}, window)
    if fig is not None:
        paths.append(_save(fig, out / "rattle.png"))
    paths += _drivetrain_figure(case, results, out)
    if _speed_changes(case):
        fmax = max((m.freq_hz for m in markers if m.kind == "gmf" and m.order <= 3), default=3000.0)
        paths += _spectrogram_figures(case, results, out, fmax=fmax)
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
