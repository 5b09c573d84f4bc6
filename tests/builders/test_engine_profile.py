"""The engine's prescribed motion (builders/parts/drivetrain.py): the mean speed of a
speed profile is the case's piecewise-linear table, its angle is the integral of that
speed, the fluctuation has the order-n acceleration amplitude a, and the compiled
(symbolic) functions the solver evaluates give the same numbers as the numpy ones."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import exudyn
from flexgear.builders.parts.drivetrain import (engine_angle, engine_initial_speed, engine_mean_angle,
                                                engine_mean_speed, engine_speed)
from flexgear.model.case import load_case

CASE = Path(__file__).resolve().parents[2] / "cases" / "six_speed_shifts.toml"


@pytest.fixture(scope="module")
def engine():
    return load_case(CASE).manoeuvre.engine


def test_mean_speed_is_the_profile_table(engine):
    t_pts = np.array([p[0] for p in engine.speed_profile])
    w_pts = np.array([p[1] for p in engine.speed_profile])
    np.testing.assert_allclose(engine_mean_speed(engine, t_pts), w_pts, rtol=1e-12)
    mid = 0.5 * (t_pts[1:] + t_pts[:-1])
    np.testing.assert_allclose(engine_mean_speed(engine, mid), 0.5 * (w_pts[1:] + w_pts[:-1]), rtol=1e-12)
    assert engine_mean_speed(engine, 20.0) == pytest.approx(w_pts[-1], rel=1e-12)  # constant after the table


def test_angle_is_the_integral_of_the_speed(engine):
    t = np.linspace(0.0, 15.0, 150001)
    w = engine_mean_speed(engine, t)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    np.testing.assert_allclose(engine_mean_angle(engine, t), integral, rtol=1e-9, atol=1e-9)


def test_fluctuation_and_speed(engine):
    """θ̈ = a sin(nθ_m) at constant speed (the 0–1.5 s plateau at 1500 rpm), and
    engine_speed is dθ/dt without its term 2aΩ'/(n²Ω³) sin(nθ_m): the difference is
    that term (up to 0.09 rad/s at the shift drops)."""
    a, n = engine.acceleration_amplitude, engine.order
    t = np.linspace(0.2, 0.3, 20001)
    h = t[1] - t[0]
    th = engine_angle(engine, t)
    acc = (th[2:] - 2 * th[1:-1] + th[:-2]) / h ** 2
    np.testing.assert_allclose(acc, a * np.sin(n * engine_mean_angle(engine, t[1:-1])), rtol=0, atol=1e-3 * a)
    t = np.linspace(0.0, 15.0, 300001)
    dth = np.gradient(engine_angle(engine, t), t)
    w = engine_mean_speed(engine, t)
    w_dot = np.gradient(w, t)
    term = 2 * a * w_dot / (n ** 2 * w ** 3) * np.sin(n * engine_mean_angle(engine, t))
    kinks = np.zeros(t.size, bool)  # the gradients straddle the profile's corners there
    for t_p, _ in engine.speed_profile:
        kinks |= np.abs(t - t_p) < 2e-4
    ok = ~kinks
    ok[:2] = ok[-2:] = False
    assert np.max(np.abs(term)) > 0.05  # a measurable term
    np.testing.assert_allclose((dth - engine_speed(engine, t))[ok], term[ok], rtol=0, atol=2e-3)
    assert engine_initial_speed(engine) == pytest.approx(float(engine_speed(engine, 0.0)), rel=1e-12)


@pytest.mark.parametrize("t", [0.0, 0.7, 2.2, 3.05, 8.95, 14.0, 16.0])
def test_symbolic_equals_numpy(engine, t):
    esym = exudyn.symbolic
    for f in (engine_mean_speed, engine_mean_angle, engine_angle, engine_speed):
        value = f(engine, esym.Real(t), lib=esym).Evaluate()
        assert value == pytest.approx(float(f(engine, t)), rel=1e-12, abs=1e-12), f.__name__
