"""Gaps the mutation run (tools/mutation.py) found in the trajectory cores: the harmonic
law's closed forms (HarmonicShape.evaluate, the hold of SpeedChangeDesign.unit_at, reached
only by designs without a break table), jerk_rate_factor, and Trajectory.report() on a
move whose rope changes length."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_common.shapers import sway_frequency
from crane_trajectory import AxisState, MoveInput, Planner, Result
from crane_trajectory.bounds import sway_free_bound
from crane_trajectory.laws import (
    HarmonicShape,
    JerkLimitedShape,
    acceleration_channel,
    jerk_rate_factor,
)
from crane_trajectory.presets import PAPER_GANTRY, PAPER_HOIST, PAPER_TROLLEY
from crane_trajectory.speed_change import design_speed_change

G = 9.81


def test_harmonic_shape_evaluate_is_the_cosine_rise_and_its_derivatives() -> None:
    shape = HarmonicShape(0.8)
    w, tr = 1.0 / 0.8, shape.duration
    assert tr == pytest.approx(math.pi * 0.8)
    tau = np.linspace(-0.5, tr + 0.5, 2001)
    r, r1, r2, r3 = shape.evaluate(tau)
    inside = (tau > 0.0) & (tau < tr)
    ph = np.clip(tau, 0.0, tr) * w
    np.testing.assert_allclose(r, np.where(tau <= 0.0, 0.0, 0.5 * (1.0 - np.cos(ph))), atol=1e-15)
    assert np.all(r[tau <= 0.0] == 0.0) and np.all(r[tau >= tr] == 1.0)
    for d in (r1, r2, r3):
        assert np.all(d[~inside] == 0.0)  # at rest before and after the rise
    # each derivative is the slope of the one before it (central differences inside)
    h = 1e-5
    t = np.linspace(0.05, tr - 0.05, 41)
    for lower, upper in ((0, 1), (1, 2), (2, 3)):
        plus, minus = shape.evaluate(t + h)[lower], shape.evaluate(t - h)[lower]
        np.testing.assert_allclose((plus - minus) / (2 * h), shape.evaluate(t)[upper], atol=1e-5)
    assert r1.max() == pytest.approx(0.5 * w, rel=1e-5)  # the steepest point, mid-rise


def test_harmonic_unit_at_agrees_with_unit_through_rise_hold_and_fall() -> None:
    ch = acceleration_channel(10.0, G, 0.5)
    design = design_speed_change(2.0, (ch,), G, law="harmonic")
    assert design.cubic_pieces is None  # the closed-form branch of unit_at
    tr, hold, total = design.shape.duration, design.hold, design.duration
    assert hold > 0.5 and total == pytest.approx(2 * tr + hold)
    taus = np.concatenate([np.linspace(-0.1, total + 0.1, 301), [tr + 0.5 * hold]])
    ref = design.unit(taus)
    for k, tau in enumerate(taus):
        got = design.unit_at(float(tau))
        for i in range(4):
            assert got[i] == pytest.approx(float(ref[i][k]), abs=1e-12), (tau, i)
    # in the hold: the peak, at rest
    assert design.unit_at(tr + 0.5 * hold) == (1.0, 0.0, 0.0, 0.0)
    # the rise is the shape's own rise; the fall its mirror
    for tau in (0.2 * tr, 0.5 * tr, 0.9 * tr):
        rise = [float(x[0]) for x in design.shape.evaluate(np.array([tau]))]
        fall = design.unit_at(total - tau)
        assert design.unit_at(tau) == pytest.approx(tuple(rise), abs=1e-12)
        assert fall == pytest.approx((rise[0], -rise[1], rise[2], -rise[3]), abs=1e-12)


def _rate_factor_by_sampling(t11: float, t12: float, lam: float) -> float:
    """max |r'/J + lam r'''/J| over the rise, sampled inside every piece up to its ends."""
    shape = JerkLimitedShape(t11, t12)
    edges = shape.breaks()
    eps = 1e-9 * shape.duration
    best = 0.0
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b - a <= 2 * eps:
            continue
        tau = np.linspace(a + eps, b - eps, 201)
        _, r1, _, r3 = shape.evaluate(tau)
        best = max(best, float(np.max(np.abs(r1 / shape.jerk + lam * r3 / shape.jerk))))
    return best


@pytest.mark.parametrize(
    ("t11", "t12", "lam"),
    [
        (1.0, 0.5, 2.0),  # lam + t11^2/2 is the largest (the end of the first jerk piece)
        (1.0, 2.0, 1.0),  # t11^2/2 + t11 t12 (the end of the constant-acceleration piece)
        (1.0, 2.0, 0.1),  # t11^2 + t11 t12 - lam (the middle of the rise)
        (0.7, 0.0, 0.3),  # no constant-acceleration pieces
    ],
)
def test_jerk_rate_factor_is_the_largest_rate_term_on_the_rise(t11, t12, lam) -> None:
    assert jerk_rate_factor(t11, t12, lam) == pytest.approx(
        _rate_factor_by_sampling(t11, t12, lam), rel=1e-6
    )


def test_report_uses_the_rope_length_at_each_speed_change() -> None:
    inp = MoveInput(
        trolley=AxisState(-15.0),
        trolley_target=35.0,
        rope_length=5.0,
        rope_target=25.0,
        trolley_limits=PAPER_TROLLEY,
        gantry_limits=PAPER_GANTRY,
        hoist_limits=PAPER_HOIST,
    )
    calc = Planner().calculate(inp)
    assert calc.result is Result.Finished and calc.trajectory is not None, calc.reason
    tr = calc.trajectory
    ax = tr.axes["trolley"]
    lim, payload = ax.limits, inp.crane.payload_mass
    changes = tr.report()["axes"]["trolley"]["changes"]
    assert len(changes) == len(ax.changes) >= 2
    ropes = []
    for ch, rep in zip(ax.changes, changes, strict=True):
        rope = float(tr.sample(np.array([ch.start]))["rope_length"][0])
        ropes.append(rope)
        dv = abs(ch.v_after - ch.v_before)
        omega = sway_frequency(rope, G, axis_mass_kg=ax.m1, payload_mass_kg=payload)
        bound = sway_free_bound((ax.m1 + payload) * dv / lim.max_force, omega)
        if math.isfinite(lim.max_acceleration):
            bound = max(bound, sway_free_bound(dv / lim.max_acceleration, sway_frequency(rope, G)))
        assert rep["sway_free_bound"] == pytest.approx(bound, rel=1e-12)
        assert rep["duration"] >= rep["sway_free_bound"] >= rep["impulse_bound"]
    # the hoist moved between the first and the last change: the bounds differ
    assert ropes[-1] - ropes[0] > 5.0
    assert changes[-1]["sway_free_bound"] != pytest.approx(changes[0]["sway_free_bound"])
