"""The bench's bearing-force spectrum (flexgear.bench.figures.bearing_spectrum_figure):
its plotted line is the amplitude spectrum of the radial force |F_xy|, checked on a
synthetic result with a known line."""
from pathlib import Path

import numpy as np
import pytest

from flexgear.bench.figures import bearing_spectrum_figure
from flexgear.model.case import loads_case
from flexgear.results.result import Result

PAIR = Path(__file__).resolve().parents[2] / "cases" / "single_pair_rattle.toml"


def test_the_line_is_the_radial_force_spectrum():
    """F_x = 30 N, F_y = 40 N + 5 N sin(2π 500 t): |F_xy| = 50 N + 4 N sin(...) to first
    order (the x part adds 3 N·(…)² / 2·50 terms, below 1 %); the plotted amplitude at
    500 Hz is 4 N (on a bin of the 0.2 s window; Blackman-Harris amplitude scaling)."""
    case = loads_case(PAIR.read_text().replace('name = "input_front"\n',
                                               'name = "input_front"\nradial_clearance_mm = 0.05\n', 1))
    t = np.arange(0.0, 0.4, 1e-4)
    fy = 40.0 + 5.0 * np.sin(2 * np.pi * 500.0 * t)
    channels = {"bearing/input_front/x": np.full_like(t, 30.0), "bearing/input_front/y": fy}
    r = Result(model="rigid", time=t, channels=channels, units={k: "N" for k in channels}, info={})
    fig = bearing_spectrum_figure(case, {"rigid": r}, "input_front", window=(0.2, 0.4), markers=[])
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "rigid"]
    f, a = line.get_xdata(), line.get_ydata()
    k = int(np.argmin(np.abs(f - 500.0)))
    exact = np.hypot(30.0, fy) - np.mean(np.hypot(30.0, fy))
    amp = 0.5 * (exact.max() - exact.min())  # 4.0 N to 1 %: the line's amplitude
    assert a[k] == pytest.approx(amp, rel=0.01)
    assert amp == pytest.approx(4.0, rel=0.01)
    assert np.max(a[np.abs(f - 500.0) > 40.0]) < 0.02 * a[k]  # one line, nothing elsewhere
    assert "clearance 0.05 mm" in fig.axes[0].get_title()
