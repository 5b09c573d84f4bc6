"""Study figures and report.md on synthetic study tables whose rankings, trend
counts and paper verdicts are known by construction (no simulation)."""
from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

from flexgear.study import figures as sf
from flexgear.study import report as sr

ENGAGED = ("1st", "2nd")
SPEEDS = (1000.0, 2000.0, 3000.0)
EXCITATIONS = (100.0, 200.0, 300.0)
BACKLASH = ("max", "min")
GEARS = ("first", "fifth", "sixth")
AXES = ["engaged", "speed_rpm", "excitation_rad_s2", "backlash"]
ROLES = {"x": "speed_rpm", "lines": "excitation_rad_s2", "panels": ["engaged", "backlash"]}
#: the failed point: its gear rows have NaN metrics
FAILED = ("2nd", 2000.0, 200.0, "min")
WALL = 2.0


class Law:
    """impacts/s = G[gear] · S[speed] · E(gear, speed, excitation) · B[backlash] · P[engaged];
    mean impulse = I[gear]; rattle index = impacts/s · R[gear]."""

    def __init__(self, reverse: bool = False):
        self.reverse = reverse
        self.G = {"first": 20.0 if reverse else 1.0, "fifth": 10.0, "sixth": 8.0}
        self.S = dict(zip(SPEEDS, (1.0, 2.0, 3.0) if reverse else (3.0, 2.0, 1.0)))
        self.B = {"max": 2.0, "min": 1.0} if reverse else {"max": 1.1, "min": 1.0}
        self.P = {"1st": 1.0, "2nd": 0.5}
        self.I = {"first": 1e-3, "fifth": 2e-3, "sixth": 1.5e-3}
        self.R = {"first": 0.01, "fifth": 0.02, "sixth": 0.03}

    def E(self, gear, speed, exc):
        rising = exc / 100.0
        falling = 4.0 - exc / 100.0
        if self.reverse:
            return falling
        # the first gear's impacts fall with the excitation at the highest speed only
        return falling if (gear == "first" and speed == SPEEDS[-1]) else rising

    def impacts(self, engaged, speed, exc, backlash, gear):
        return self.G[gear] * self.S[speed] * self.E(gear, speed, exc) * self.B[backlash] * self.P[engaged]


def make_table(law: Law) -> pd.DataFrame:
    rows = []
    for point, (eng, spd, exc, bl) in enumerate(itertools.product(ENGAGED, SPEEDS, EXCITATIONS, BACKLASH)):
        base = {"point": point, "key": f"k{point:04d}", "wall_s": WALL, "model": "torsional",
                "engaged": eng, "speed_rpm": spd, "excitation_rad_s2": exc, "backlash": bl}
        for gear in GEARS:
            if (eng, spd, exc, bl) == FAILED:   # as flexgear.study.table writes it: pairs, NaN metrics
                rows.append({**base, "status": "diverged: step size below minimum", "mesh": gear,
                             "gear": f"{gear}_wheel", **dict.fromkeys(sf.METRICS, np.nan)})
                continue
            imp = law.impacts(eng, spd, exc, bl, gear)
            rows.append({**base, "status": "completed", "mesh": gear, "gear": f"{gear}_wheel",
                         "impacts_per_s": imp, "mean_impulse_Ns": law.I[gear], "max_impulse_Ns": 2 * law.I[gear],
                         "peak_impact_force_N": 100.0, "rms_normal_force_N": 10.0, "contact_fraction": 0.1,
                         "rattle_index_Nm": imp * law.R[gear]})
    return pd.DataFrame(rows)


def grid(engaged=None, speed=None):
    """Completed grid points (not the failed one), optionally one engaged / speed."""
    for eng, spd, exc, bl in itertools.product(ENGAGED, SPEEDS, EXCITATIONS, BACKLASH):
        if (eng, spd, exc, bl) != FAILED and engaged in (None, eng) and speed in (None, spd):
            yield eng, spd, exc, bl


def impulse_per_s(law, gear, engaged, speed=None):
    """Expected mean over the completed rows of impacts/s × mean impulse [N·s/s]."""
    vals = [law.impacts(*p, gear) * law.I[gear] for p in grid(engaged, speed)]
    return float(np.mean(vals))


META = {"name": "rattle-study", "description": "Synthetic rattle study.", "base_case": "cases/six.toml",
        "models": ["torsional"], "end_time_s": 1.0, "settle_time_s": 0.3, "axes": AXES, "report": ROLES,
        "axis_values": {"engaged": list(ENGAGED), "speed_rpm": ["1000", "2000", "3000"],
                        "excitation_rad_s2": ["100", "200", "300"], "backlash": list(BACKLASH)},
        "wall_s": 50.0}


@pytest.fixture(scope="module")
def table():
    return make_table(Law())


@pytest.fixture(scope="module")
def reversed_table():
    return make_table(Law(reverse=True))


def test_roles_defaults(table):
    roles = sf.resolve_roles(table, {}, AXES)
    assert roles["x"] == "speed_rpm"                      # first numeric axis
    assert roles["lines"] == "excitation_rad_s2"           # next axis
    assert roles["panels"] == ["engaged", "backlash"]      # the rest
    assert sf.axis_label("excitation_rad_s2") == "excitation [rad/s²]"
    assert sf.axis_label("speed_rpm") == "speed [rpm]"
    assert sf.axis_label("mean_impulse_Ns") == "mean impulse [N·s]"


def test_ranking_names_top_two_with_numbers(table):
    law = Law()
    found = sr.findings(table, ROLES)
    for eng in ENGAGED:
        sentence = next(f for f in found if f"engaged = {eng}," in f and "impulse per second" in f)
        top = f"fifth_wheel ({impulse_per_s(law, 'fifth', eng):.4g} N·s/s) and " \
              f"sixth_wheel ({impulse_per_s(law, 'sixth', eng):.4g} N·s/s) of 3"
        low = f"(1000 rpm): fifth_wheel ({impulse_per_s(law, 'fifth', eng, 1000.0):.4g} N·s/s) and " \
              f"sixth_wheel ({impulse_per_s(law, 'sixth', eng, 1000.0):.4g} N·s/s)"
        assert top in sentence and low in sentence
    ranking = sr.rank_gears(table, ROLES)["2nd"]
    assert list(ranking.index) == ["fifth_wheel", "sixth_wheel", "first_wheel"]
    assert ranking["first_wheel"] == pytest.approx(impulse_per_s(law, "first", "2nd"), rel=1e-12)


def test_reversed_ranking(reversed_table):
    assert sr.rank_gears(reversed_table, ROLES)["1st"].index[0] == "first_wheel"


def test_monotone_share(table, reversed_table):
    # 3 gears × 3 speeds × 4 panels = 36 sequences; the first gear falls at 3000 rpm in 4 panels
    assert sr.monotone_count(table, ROLES, "impacts_per_s") == (32, 36)
    assert sr.monotone_count(table, ROLES, "rattle_index_Nm") == (32, 36)
    sentence = next(f for f in sr.findings(table, ROLES) if "do not fall" in f)
    assert "impacts/s in 32 of 36 (89 %)" in sentence and "rattle index in 32 of 36 (89 %)" in sentence
    assert sr.monotone_count(reversed_table, ROLES, "impacts_per_s") == (0, 36)


def test_paper_verdicts(table, reversed_table):
    verdicts = [v for _, v, _ in sr.paper_comparison(table, ROLES)]
    assert verdicts == ["agrees", "agrees", "agrees", "agrees"]
    verdicts = [v for _, v, _ in sr.paper_comparison(reversed_table, ROLES)]
    assert verdicts == ["does not agree"] * 4
    # backlash evidence: impacts ×1.1 → spread 0.1 / 1.05
    _, _, evidence = sr.paper_comparison(table, ROLES)[3]
    assert f"{100 * 0.1 / 1.05:.3g} %" in evidence


def test_paper_not_tested_without_axes_or_gears(table):
    renamed = table.assign(mesh=table["mesh"].replace({"fifth": "third", "sixth": "fourth"}),
                           gear=table["gear"].replace({"fifth_wheel": "third_wheel", "sixth_wheel": "fourth_wheel"}))
    assert sr.paper_comparison(renamed, ROLES)[1][1] == "not tested"
    no_backlash = table[table["backlash"] == "max"].drop(columns="backlash")
    roles = {"x": "speed_rpm", "lines": "excitation_rad_s2", "panels": ["engaged"]}
    assert sr.paper_comparison(no_backlash, roles)[3][1] == "not tested"


@pytest.fixture(scope="module")
def written(table, tmp_path_factory):
    """The study's figures and report.md, written once: (folder, figure paths, report path)."""
    out = tmp_path_factory.mktemp("study")
    figs = sf.study_figures(table, META, out)
    return out, figs, sr.write_report(table, META, out, figs)


def test_figure_files(written):
    out, paths, report = written
    names = sorted(p.name for p in paths)
    assert names == sorted([f"impulse_{e}_{b}.png" for e in ENGAGED for b in BACKLASH]
                           + [f"rattle_index_{e}.png" for e in ENGAGED])
    assert sorted(p.name for p in out.iterdir()) == sorted(names + [report.name])   # no temporary files left
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_figure_data(table):
    law = Law()
    fig = sf.impulse_figure(table, ROLES, {"engaged": "1st", "backlash": "max"}, study="s")
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == [f"{g}_wheel (mesh {g})" for g in GEARS]
    assert len({ax.get_ylim() for ax in axes}) == 1                      # shared y scale
    assert axes[0].get_ylim()[1] == pytest.approx(1.05 * law.I["fifth"])   # the whole table's maximum
    line = next(ln for ln in axes[1].get_lines() if ln.get_label() == "300")
    assert list(line.get_xdata()) == list(SPEEDS)
    assert list(line.get_ydata()) == [law.I["fifth"]] * 3
    heat = sf.rattle_index_table(table, ROLES, {"engaged": "1st"})
    assert list(heat.index) == [f"{g}_wheel" for g in GEARS] and list(heat.columns) == list(SPEEDS)
    expected = np.mean([law.impacts("1st", 1000.0, e, b, "sixth") * law.R["sixth"]
                        for e in EXCITATIONS for b in BACKLASH])
    assert heat.loc["sixth_wheel", 1000.0] == pytest.approx(expected, rel=1e-12)


def test_report(written):
    out, figs, path = written
    text = path.read_text()
    assert text.startswith("# rattle-study")
    assert "| 27 | 2nd | 2000 | 200 | min | diverged: step size below minimum |" in text
    assert "| failed points | 1 |" in text and "| points | 36 |" in text
    assert f"| sum of point walls [s] | {36 * WALL:.1f} |" in text
    assert sr.PAPER in text
    assert text.count("**agrees**") == 4
    assert "[impulse_1st_max.png](impulse_1st_max.png)" in text
    assert "settle time (0.3 s)" in text
