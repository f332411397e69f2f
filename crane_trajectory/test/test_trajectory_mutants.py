"""Gaps the mutation run (tools/mutation.py) found in the trajectory cores: the harmonic
law's closed forms (HarmonicShape.evaluate, the hold of SpeedChangeDesign.unit_at, reached
only by designs without a break table), jerk_rate_factor, force_linear, choose_cruise's
edges, a gantry move with a hold while hoisting, the force-rate correction of a two-axis
move, the hoist envelope of a profile that reverses, the refusals' texts, and
Trajectory.report() on a move whose rope changes length."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from crane_common.shapers import sway_frequency
from crane_trajectory import AxisState, HoistLimits, MoveInput, Planner, Result, exact
from crane_trajectory import planner as planner_mod
from crane_trajectory.bounds import sway_free_bound
from crane_trajectory.laws import (
    HarmonicShape,
    JerkLimitedShape,
    acceleration_channel,
    force_channel,
    force_linear,
    jerk_rate_factor,
)
from crane_trajectory.presets import PAPER_GANTRY, PAPER_HOIST, PAPER_TROLLEY
from crane_trajectory.profiles import choose_cruise, plan_hoist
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


def test_force_linear_is_the_small_angle_force_on_a_hoisting_load() -> None:
    """F = m1 s1'' + m2 s2'' with s1 = s2 + L phi and s2'' = (g - L'') phi, differentiated
    numerically on phi(t) = 0.05 sin(1.3 t), L(t) = 10 + 0.4 t^2."""
    m1, m2 = 5_000.0, 50_000.0
    t = np.linspace(0.5, 3.0, 11)
    h = 1e-4

    def phi(x):
        return 0.05 * np.sin(1.3 * x)

    def rope(x):
        return 10.0 + 0.4 * x * x

    def d2(f, x):
        return (f(x + h) - 2.0 * f(x) + f(x - h)) / (h * h)

    s2_dd = (G - 0.8) * phi(t)
    s1_dd = s2_dd + d2(lambda x: rope(x) * phi(x), t)
    expected = m1 * s1_dd + m2 * s2_dd
    phi_d = 0.05 * 1.3 * np.cos(1.3 * t)
    phi_dd = -0.05 * 1.3**2 * np.sin(1.3 * t)
    got = np.array(
        [
            force_linear(phi(x), p_dd, m1, m2, rope(x), G, p_d, 0.8 * x, 0.8)
            for x, p_d, p_dd in zip(t, phi_d, phi_dd, strict=True)
        ]
    )
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1.0)
    # a still rope: the force channel's c (phi + lambda phi'')
    ch = force_channel(m1, m2, 10.0, G, 1e5, 1e5)
    still = force_linear(phi(t), phi_dd, m1, m2, 10.0, G)
    np.testing.assert_allclose(still, ch.gain * (phi(t) + ch.lam * phi_dd), rtol=1e-12)


def _linear_duration(dv):
    return 2.0 * np.abs(dv)  # T(|dv|) = 2 |dv| s: f(V) = 2 V^2 from rest


def test_choose_cruise_a_distance_covered_by_reaching_full_speed_has_no_cruise() -> None:
    # D = f(vmax) = 2 vmax^2 = 8 m: up to 2 m/s and straight back down, 4 s + 4 s
    speed, cruise, total = choose_cruise(0.0, 8.0, 2.0, _linear_duration)
    assert speed == pytest.approx(2.0, abs=1e-12)
    assert cruise == pytest.approx(0.0, abs=1e-9)
    assert total == pytest.approx(8.0, abs=1e-9)
    # one metre more: 0.5 s at full speed
    speed, cruise, total = choose_cruise(0.0, 9.0, 2.0, _linear_duration)
    assert (speed, cruise, total) == pytest.approx((2.0, 0.5, 8.5), abs=1e-9)


@pytest.mark.parametrize("dist", [1.0, -3.0, 0.37])
def test_choose_cruise_a_short_move_is_the_root_of_f_equal_d(dist: float) -> None:
    # never cruising: 2 V^2 = |D|, V = sqrt(|D| / 2), total 2 T(V) = 4 V
    v = math.copysign(math.sqrt(abs(dist) / 2.0), dist)
    speed, cruise, total = choose_cruise(0.0, dist, 2.0, _linear_duration)
    assert speed == pytest.approx(v, rel=1e-9)
    assert cruise == 0.0
    assert total == pytest.approx(4.0 * abs(v), rel=1e-9)


def test_a_gantry_move_long_enough_to_hold_while_hoisting() -> None:
    """The fall-rate correction of a hold (Planner._fall_rates) on the gantry's plane: with
    the trolley's 20 kN force limit the gantry's speed-up holds its angle while the rope
    still lengthens."""
    limits = dataclasses.replace(PAPER_GANTRY, max_force=20_000.0)
    inp = MoveInput(
        gantry=AxisState(0.0),
        gantry_target=30.0,
        rope_length=5.0,
        rope_target=25.0,
        trolley_limits=PAPER_TROLLEY,
        gantry_limits=limits,
        hoist_limits=PAPER_HOIST,
    )
    calc = Planner().calculate(inp)
    assert calc.result is Result.Finished and calc.trajectory is not None, calc.reason
    tr = calc.trajectory
    first = tr.axes["gantry"].changes[0]
    fall = first.start + first.design.shape.duration + first.design.hold
    assert first.design.hold > 1.0 and fall < tr.hoist.duration  # the fall meets a moving rope
    t = np.linspace(0.0, tr.duration, 4001)
    d = tr.sample(t)
    assert d["gantry_position"][-1] == pytest.approx(30.0, abs=1e-7)
    assert abs(d["gantry_velocity"][-1]) < 1e-9
    assert np.abs(d["gantry_velocity"]).max() <= limits.max_velocity * (1 + 1e-9)
    assert abs(d["gantry_angle"][-1]) < 1e-9 and abs(d["gantry_angle_rate"][-1]) < 1e-9
    assert d["rope_length"][-1] == pytest.approx(25.0, abs=1e-9)


def test_a_two_axis_move_whose_force_rate_the_verification_corrects() -> None:
    """The coupled sway planes push the gantry's exact force rate past what its design
    assumed: Planner._verify scales the rate down until the plan meets the limit."""
    gantry = dataclasses.replace(PAPER_GANTRY, max_force_rate=20_000.0)
    inp = MoveInput(
        trolley=AxisState(0.0),
        trolley_target=10.0,
        gantry=AxisState(0.0),
        gantry_target=8.0,
        rope_length=20.0,
        trolley_limits=PAPER_TROLLEY,
        gantry_limits=gantry,
        hoist_limits=PAPER_HOIST,
    )
    calc = Planner().calculate(inp)
    assert calc.result is Result.Finished and calc.trajectory is not None, calc.reason
    tr = calc.trajectory
    assert tr.iterations > 1
    t = np.linspace(0.0, tr.duration, 100_001)
    d = tr.sample(t)
    for name, lim, target in (("trolley", PAPER_TROLLEY, 10.0), ("gantry", gantry, 8.0)):
        assert d[f"{name}_position"][-1] == pytest.approx(target, abs=1e-7)
        rate = np.abs(np.diff(d[f"{name}_force"]) / np.diff(t)).max()
        assert rate <= lim.max_force_rate * (1 + 1e-4)
        assert np.abs(d[f"{name}_force"]).max() <= lim.max_force * (1 + 1e-9)


def test_the_envelope_of_a_hoist_profile_that_reverses() -> None:
    """Lengthening at 1.5 m/s with a target 10 m shorter: the rope runs on, turns and
    comes back, so the envelope is not at a piece boundary (the reversal is inside one)."""
    hoist = plan_hoist(20.0, 1.5, 10.0, 1.8, 0.8, 1.6)
    l_min, l_max, rate_max, acc_max = hoist.envelope()
    edges = hoist.breaks()
    t = np.concatenate([np.linspace(a, b, 9) for a, b in zip(edges[:-1], edges[1:], strict=True)])
    x, v, a, _ = hoist.evaluate(t)
    # nine samples a piece find the turn 1.4 cm low; the envelope has the turn itself
    assert x.max() + 0.01 < l_max
    assert (rate_max, acc_max) == pytest.approx((np.abs(v).max(), np.abs(a).max()), rel=1e-12)
    # against a dense sampling: the turn above the start, from below and to its resolution
    # (the rate is zero there, so a sample 0.3 ms off is 1e-8 m low), the target below
    td = np.linspace(0.0, hoist.duration, 200_001)
    xd, vd, _, _ = hoist.evaluate(td)
    assert l_max > 20.5 and xd.max() <= l_max < xd.max() + 1e-6
    k = int(np.argmax(xd))
    assert vd[k - 1] > 0.0 > vd[k + 1]  # the rope turns there
    assert l_min == pytest.approx(10.0, abs=1e-9)
    assert rate_max == pytest.approx(1.8, rel=1e-9) and acc_max == pytest.approx(0.8, rel=1e-9)


def test_a_reversing_rope_that_turns_past_its_limit_is_refused() -> None:
    """The turn of a reversing rope is inside a piece: a turn 1 cm past the limit, which
    nine samples a piece saw 0.4 cm short of it, is refused."""
    hoist = plan_hoist(20.0, 1.5, 10.0, 1.8, 0.8, 1.6)
    top = float(hoist.evaluate(np.linspace(0.0, hoist.duration, 200_001))[0].max())
    limits = HoistLimits(max_rate=1.8, max_accel=0.8, max_jerk=1.6, max_length=top - 0.01)
    inp = MoveInput(rope_length=20.0, rope_rate=1.5, rope_target=10.0, hoist_limits=limits)
    calc = Planner().calculate(inp)
    assert calc.result is Result.ErrorTrajectoryOutsideLimits
    assert f"[10.000, {top:.3f}] m" in calc.reason
    ok = MoveInput(
        rope_length=20.0,
        rope_rate=1.5,
        rope_target=10.0,
        hoist_limits=HoistLimits(max_rate=1.8, max_accel=0.8, max_jerk=1.6, max_length=top + 0.01),
    )
    assert Planner().calculate(ok).result is Result.Finished


def test_a_rope_that_would_overrun_its_limit_is_refused_with_the_range() -> None:
    # 49.5 m and lengthening at 1.8 m/s: stopping takes it past the 50 m limit
    inp = MoveInput(rope_length=49.5, rope_rate=1.8, hoist_limits=PAPER_HOIST)
    calc = Planner().calculate(inp)
    assert calc.result is Result.ErrorTrajectoryOutsideLimits
    hl = PAPER_HOIST
    l_hi = plan_hoist(49.5, 1.8, None, hl.max_rate, hl.max_accel, hl.max_jerk).envelope()[1]
    assert l_hi > 50.0
    assert calc.reason == (
        f"the rope would run to [49.500, {l_hi:.3f}] m, outside "
        f"[{hl.min_length!r}, {hl.max_length!r}] m"
    )


@pytest.mark.parametrize("name", ["trolley_limits", "gantry_limits", "crane", "hoist_limits"])
def test_a_move_input_of_the_wrong_type_is_named(name: str) -> None:
    kinds = {"trolley_limits": "AxisLimits", "gantry_limits": "AxisLimits"}
    kinds |= {"crane": "CraneMasses", "hoist_limits": "HoistLimits"}
    with pytest.raises(ValueError, match=rf"^MoveInput\.{name} must be a {kinds[name]}$"):
        MoveInput(**{name: object()})


@pytest.fixture
def fresh_caches(monkeypatch: pytest.MonkeyPatch) -> None:
    """Empty the bases' module caches: the values are computed here, in this test, not
    taken from whichever test (or mutmut's stats run, in the process it forks each mutant
    from) filled them first."""
    monkeypatch.setattr(exact, "_BASES", {})
    monkeypatch.setattr(exact, "_WEIGHTS", {})
    monkeypatch.setattr(planner_mod, "_SAMPLE_BASES", {})


@pytest.mark.usefixtures("fresh_caches")
@pytest.mark.parametrize("n", [10, 14])
def test_piece_integration_from_freshly_built_bases(n: int) -> None:
    # a(t) = 0.3 - 0.2 t + 0.05 t^3 + sin t on two pieces (smooth, not a polynomial)
    breaks = np.array([0.0, 1.5, 4.0])
    tn = exact.node_times(breaks, n)
    acc = 0.3 - 0.2 * tn + 0.05 * tn**3 + np.sin(tn)
    x0, v0 = -1.0, 0.25
    xc, xk, vk = exact.integrate_pieces(breaks, exact.fit_pieces(acc, n), x0, v0)
    b = breaks
    v_true = v0 + 0.3 * b - 0.1 * b**2 + 0.0125 * b**4 + 1.0 - np.cos(b)
    x_true = x0 + v0 * b + 0.15 * b**2 - b**3 / 30 + 0.0025 * b**5 + b - np.sin(b)
    tol = 1e-9 if n == 10 else 1e-12
    np.testing.assert_allclose(vk, v_true, atol=tol)
    np.testing.assert_allclose(xk, x_true, atol=tol)
    t = np.linspace(0.0, 4.0, 97)
    x, v, a, _ = exact.PiecewiseMotion(breaks, xc, xk, vk).evaluate(t)
    np.testing.assert_allclose(a, 0.3 - 0.2 * t + 0.05 * t**3 + np.sin(t), atol=1e-7)
    np.testing.assert_allclose(
        x, x0 + v0 * t + 0.15 * t**2 - t**3 / 30 + 0.0025 * t**5 + t - np.sin(t), atol=tol
    )


@pytest.mark.usefixtures("fresh_caches")
def test_the_verification_sample_basis_from_a_fresh_cache() -> None:
    """_sample_basis(n): node values of a piece -> its polynomial and s-derivative at 17
    evenly spaced points of [-1, 1]; exact for a polynomial of degree < n."""
    n = 10
    s_nodes = exact.node_times(np.array([-1.0, 1.0]), n)[0]

    def p(s):
        return 1.0 + 2.0 * s - s**3 + 0.5 * s**7 - 0.25 * s**9

    def dp(s):
        return 2.0 - 3.0 * s**2 + 3.5 * s**6 - 2.25 * s**8

    value, slope = planner_mod._sample_basis(n)
    s = np.linspace(-1.0, 1.0, 17)
    np.testing.assert_allclose(p(s_nodes) @ value, p(s), atol=1e-12)
    np.testing.assert_allclose(p(s_nodes) @ slope, dp(s), atol=1e-10)
