"""The Ruckig-style planner API and the properties of whole planned moves."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from crane_trajectory import (
    AxisLimits,
    AxisState,
    Calculation,
    CraneMasses,
    HoistLimits,
    MoveInput,
    OnlineTrajectory,
    Planner,
    Result,
    SpeedChange,
    Trajectory,
)
from crane_trajectory import _axis as axis_mod
from crane_trajectory import planner as planner_mod
from crane_trajectory.presets import PAPER_GANTRY, PAPER_HOIST, PAPER_TROLLEY

TROLLEY, GANTRY, HOIST = PAPER_TROLLEY, PAPER_GANTRY, PAPER_HOIST


def move(**kw) -> MoveInput:
    base = {"trolley_limits": TROLLEY, "gantry_limits": GANTRY, "hoist_limits": HOIST}
    base.update(kw)
    return MoveInput(**base)


def plan(inp: MoveInput) -> Trajectory:
    calc = Planner().calculate(inp)
    assert calc.result is Result.Finished, calc.reason
    assert calc.trajectory is not None
    return calc.trajectory


def dense(tr: Trajectory, n: int = 20001) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    t = np.linspace(0.0, tr.duration, n)
    return t, tr.sample(t)


def check_move(tr: Trajectory, inp: MoveInput) -> None:
    """Targets reached at rest, speed limits, and per speed change 0 <= sF <= F_max."""
    t, d = dense(tr)
    for name, lim, tgt in (
        ("trolley", inp.trolley_limits, inp.trolley_target),
        ("gantry", inp.gantry_limits, inp.gantry_target),
    ):
        if tgt is not None:
            assert d[f"{name}_position"][-1] == pytest.approx(tgt, abs=1e-7)
        assert abs(d[f"{name}_velocity"][-1]) < 1e-9
        assert np.abs(d[f"{name}_velocity"]).max() <= lim.max_velocity * (1 + 1e-9)
        assert abs(d[f"{name}_angle"][-1]) < 1e-12
        force = d[f"{name}_force"]
        for ch in tr.axes[name].changes:
            sel = (t > ch.start) & (t < ch.end)
            f = force[sel] * ch.sign
            assert f.min() >= -1e-7 * lim.max_force, (name, ch.start)
            assert f.max() <= lim.max_force * (1 + 1e-7), (name, ch.start)
        outside = np.ones_like(t, dtype=bool)
        for ch in tr.axes[name].changes:
            outside &= ~((t >= ch.start) & (t <= ch.end))
        assert np.abs(force[outside]).max(initial=0.0) < 1e-6  # cruising needs no force
        if inp.law == "jerk_limited":
            rate = np.abs(np.diff(force)) / np.diff(t)
            assert rate.max() <= lim.max_force_rate * (1 + 2e-3)  # finite differences
    if inp.rope_target is not None:
        assert d["rope_length"][-1] == pytest.approx(inp.rope_target, abs=1e-9)


# ----------------------------------------------------------------------------- inputs


def test_input_validation_names_the_field() -> None:
    with pytest.raises(ValueError, match="AxisState.position"):
        AxisState(float("nan"))
    with pytest.raises(ValueError, match="max_force_rate"):
        AxisLimits(max_force_rate=-1.0)
    with pytest.raises(ValueError, match="law"):
        move(law="bang_bang")
    with pytest.raises(ValueError, match="robust"):
        move(robust="zvdd")
    with pytest.raises(ValueError, match="payload_mass"):
        CraneMasses(payload_mass=0.0)
    with pytest.raises(ValueError, match="min_length"):
        HoistLimits(min_length=60.0)
    # NaN target means "keep the axis", like the MoveTo action
    assert move(trolley_target=float("nan")).trolley_target is None


@pytest.mark.parametrize(
    ("kw", "result", "word"),
    [
        ({"trolley_target": 40.0}, Result.ErrorTargetOutsideLimits, "trolley target"),
        ({"gantry_target": -60.0}, Result.ErrorTargetOutsideLimits, "gantry target"),
        ({"rope_target": 1.0}, Result.ErrorTargetOutsideLimits, "rope target"),
        ({"trolley": AxisState(0.0, 3.0)}, Result.ErrorInvalidInput, "velocity"),
        ({"trolley": AxisState(-20.0)}, Result.ErrorStartOutsideLimits, "start position"),
        ({"rope_length": 60.0}, Result.ErrorStartOutsideLimits, "rope length"),
        # moving fast at the end of the rail cannot stop in time
        (
            {"trolley": AxisState(35.0, 2.0), "trolley_target": 30.0},
            Result.ErrorTrajectoryOutsideLimits,
            "cannot stop",
        ),
    ],
)
def test_infeasible_inputs_return_a_status_with_the_reason(kw, result, word) -> None:
    calc = Planner().calculate(
        move(trolley=AxisState(0.0), **kw) if "trolley" not in kw else move(**kw)
    )
    assert isinstance(calc, Calculation)
    res, traj = calc  # unpacks like Ruckig
    assert res is result and res.is_error
    assert traj is None
    assert word in calc.reason


def test_at_time_gives_every_axis_quantity() -> None:
    tr = plan(move(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0))
    s = tr.at_time(0.3 * tr.duration)
    for field in ("position", "velocity", "acceleration", "jerk", "angle", "angle_rate", "force"):
        assert math.isfinite(getattr(s.trolley, field))
    assert s.rope_length == pytest.approx(10.0)
    end = tr.at_time(tr.duration + 5.0)
    assert end.trolley.position == pytest.approx(35.0, abs=1e-9)
    assert end.trolley.velocity == 0.0
    # the predicted sway has the contract sign: accelerating toward +x the load lags (-x)
    first = tr.axes["trolley"].changes[0]
    mid = tr.at_time(first.start + 0.5 * first.duration)
    assert mid.trolley.acceleration > 0.0 and mid.trolley.angle < 0.0
    # velocity is the derivative of position (finite difference of the exact plan)
    h = 1e-4
    a, b = tr.at_time(5.0 - h), tr.at_time(5.0 + h)
    assert (b.trolley.position - a.trolley.position) / (2 * h) == pytest.approx(
        tr.at_time(5.0).trolley.velocity, abs=1e-7
    )


# ----------------------------------------------------------------------------- moves


@pytest.mark.parametrize(
    ("rope", "m2", "rate", "law"),
    [
        (r, m, f, law)
        for r, m, f, law in itertools.product(
            (5.0, 20.0, 50.0),
            (5_000.0, 30_000.0, 60_000.0),
            (10_000.0, 100_000.0),
            ("jerk_limited", "harmonic"),
        )
    ],
)
def test_full_moves_keep_force_bounds_and_sign(rope, m2, rate, law) -> None:
    lim = AxisLimits(max_velocity=2.0, max_force=20_000.0, max_force_rate=rate)
    inp = move(
        trolley=AxisState(-15.0),
        trolley_target=35.0,
        rope_length=rope,
        crane=CraneMasses(payload_mass=m2),
        trolley_limits=lim,
        law=law,
    )
    check_move(plan(inp), inp)


@pytest.mark.parametrize(
    ("start", "target"),
    [
        (AxisState(-10.0), -9.0),  # short: never reaches full speed
        (AxisState(-10.0), -9.999),  # tiny
        (AxisState(-10.0, 1.5), -9.0),  # moving: brakes, reverses, comes back
        (AxisState(0.0, -1.0), 20.0),  # moving away from the target
        (AxisState(0.0, 2.0), 30.0),  # already at full speed
    ],
)
def test_short_and_moving_starts(start: AxisState, target: float) -> None:
    inp = move(trolley=start, trolley_target=target, rope_length=15.0)
    tr = plan(inp)
    check_move(tr, inp)
    t, d = dense(tr)
    if start.velocity == 0.0 and abs(target - start.position) <= 1.0:
        assert np.abs(d["trolley_velocity"]).max() < 0.9 * TROLLEY.max_velocity
        assert len(tr.axes["trolley"].changes) == 2
    if start.velocity == 2.0:
        assert len(tr.axes["trolley"].changes) == 1  # cruise on, then one braking change


def test_stop_when_target_is_none() -> None:
    inp = move(trolley=AxisState(0.0, 1.5), rope_length=20.0)
    tr = plan(inp)
    assert len(tr.axes["trolley"].changes) == 1
    check_move(tr, inp)
    # rest with no target: nothing moves
    tr0 = plan(move(trolley=AxisState(3.0), rope_length=20.0))
    assert tr0.duration == 0.0 and tr0.at_time(1.0).trolley.position == 3.0


@pytest.mark.parametrize(("l0", "l1"), [(35.0, 20.0), (20.0, 45.0), (40.0, 5.0)])
def test_hoisting_during_travel_keeps_the_sign(l0: float, l1: float) -> None:
    inp = move(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=l0, rope_target=l1)
    tr = plan(inp)
    check_move(tr, inp)
    t, d = dense(tr)
    assert np.abs(d["rope_rate"]).max() <= HOIST.max_rate * (1 + 1e-12)
    assert np.abs(d["rope_accel"]).max() <= HOIST.max_accel * (1 + 1e-12)
    # the hoist overlaps the speed changes (the case the design has to cover)
    assert tr.hoist.duration > tr.axes["trolley"].changes[0].duration


def _spy_plan(monkeypatch: pytest.MonkeyPatch, inp: MoveInput) -> tuple[Trajectory, dict]:
    """Plan ``inp``; return the plan and the planner's working state (first-guess kappas
    before and after :meth:`_Axis.hoist_guess`, and the arguments of the exact loop)."""
    seen: dict = {"guess": []}
    guess, loop = axis_mod._Axis.hoist_guess, planner_mod.Planner._exact_loop

    def spy_guess(self, rope_nodes):
        before = list(self.kappa)
        guess(self, rope_nodes)
        seen["guess"].append((self, before, list(self.kappa)))

    def spy_loop(self, axes, rope_nodes, inp):
        seen["loop"] = (self, axes, rope_nodes, inp)
        return loop(self, axes, rope_nodes, inp)

    monkeypatch.setattr(axis_mod._Axis, "hoist_guess", spy_guess)
    monkeypatch.setattr(planner_mod.Planner, "_exact_loop", spy_loop)
    return plan(inp), seen


@pytest.mark.parametrize(("l0", "l1"), [(35.0, 20.0), (20.0, 45.0), (40.0, 5.0)])
def test_hoist_first_guess_of_kappa(monkeypatch: pytest.MonkeyPatch, l0: float, l1: float) -> None:
    """The rope's acceleration takes about 0.6 % of the first change's gain (the linear term
    of _Axis.hoist_guess); with it the first guess is as close as the hold model's own
    error (a few 1e-4), and the plan needs 3 sweeps (5 without it)."""
    inp = move(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=l0, rope_target=l1)
    tr, seen = _spy_plan(monkeypatch, inp)
    ((ax, plain, guess),) = seen["guess"]
    final = ax.kappa  # converged in place by the sweeps
    assert abs(plain[0] / final[0] - 1.0) > 3e-3
    assert abs(guess[0] / final[0] - 1.0) < 6e-4
    assert tr.iterations <= 3


def test_fall_rate_is_the_gain_slope_of_the_hold(monkeypatch: pytest.MonkeyPatch) -> None:
    """The hoist-aware slope of _Axis._kappa_slope against a central difference of the
    exact speed gain in kappa (the hold, then a later fall, meet a different rope)."""
    inp = move(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=35.0, rope_target=20.0)
    _, seen = _spy_plan(monkeypatch, inp)
    planner, axes, rope_nodes, inp = seen["loop"]
    ax = axes["trolley"]

    def gain(kappa: float) -> tuple[float, SpeedChange]:
        ax.kappa[0] = kappa
        ax.assemble()
        motion = planner._build(axes, rope_nodes, inp)["trolley"]
        ch = ax.changes[0]
        return motion.knot(ch.end)[1] - motion.knot(ch.start)[1], ch

    k, dk = ax.kappa[0], 1e-5
    numeric = (gain(k + dk)[0] - gain(k - dk)[0]) / (2.0 * dk)
    ch = gain(k)[1]
    planner._fall_rates(axes)
    want, peak, g = ch.v_after - ch.v_before, ch.design.peak, inp.crane.gravity
    hold_only = want * math.tan(peak) / peak
    slope = hold_only + ax.fall_rate[0] * abs(want) / (g * peak)
    assert slope == pytest.approx(numeric, rel=1e-7)
    assert abs(hold_only / numeric - 1.0) > 1e-2  # the hold model alone is 1.7 % off


def test_two_axes_synchronized_or_each_at_its_limits() -> None:
    kw = {
        "trolley": AxisState(-10.0),
        "trolley_target": 30.0,
        "gantry": AxisState(-20.0),
        "gantry_target": 10.0,
        "rope_length": 15.0,
    }
    sync = plan(move(synchronize=True, **kw))
    free = plan(move(synchronize=False, **kw))
    ts, tg = sync.axes["trolley"].end_time, sync.axes["gantry"].end_time
    assert ts == pytest.approx(tg, abs=5e-3)
    ft, fg = free.axes["trolley"].end_time, free.axes["gantry"].end_time
    assert ft < fg - 1.0  # the trolley alone is faster
    assert fg == pytest.approx(tg, abs=1e-2)  # the slow axis sets the pace either way
    check_move(sync, move(synchronize=True, **kw))
    check_move(free, move(synchronize=False, **kw))
    # synchronized: the trolley cruises slower than its limit
    _, d = dense(sync)
    assert np.abs(d["trolley_velocity"]).max() < 0.95 * TROLLEY.max_velocity


def test_report_durations_over_bounds() -> None:
    tr = plan(move(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0))
    rep = tr.report()["axes"]["trolley"]
    for ch in rep["changes"]:
        assert ch["duration"] >= ch["sway_free_bound"] >= ch["impulse_bound"]
        assert ch["impulse_bound"] == pytest.approx(55_000.0 * 2.0 / 20_000.0)
    assert rep["duration"] >= rep["sway_free_reference"] >= rep["rigid_bound"]
    # rigid time-optimal move: D / v + v / a with a = F / (M + m)
    assert rep["rigid_bound"] == pytest.approx(50.0 / 2.0 + 2.0 / (20_000.0 / 55_000.0))


def test_robust_option_costs_half_a_period_per_move() -> None:
    """Each change grows by tau but covers tau (va + vb)/2 more: a cruising move costs tau."""
    kw = {"trolley": AxisState(-15.0), "trolley_target": 35.0, "rope_length": 10.0}
    plain = plan(move(**kw))
    zv = plan(move(robust="zv", **kw))
    zvd = plan(move(robust="zvd", **kw))
    half = math.pi * math.sqrt(10.0 / 9.81)
    for a, b in zip(plain.axes["trolley"].changes, zv.axes["trolley"].changes, strict=True):
        assert b.duration - a.duration == pytest.approx(half, rel=1e-3)
    assert zv.duration - plain.duration == pytest.approx(half, rel=1e-3)
    assert zvd.duration - plain.duration == pytest.approx(2 * half, rel=1e-3)
    check_move(zv, move(robust="zv", **kw))
    check_move(zvd, move(robust="zvd", **kw))


# ----------------------------------------------------------------------------- online


def test_online_matches_offline_and_retargets_at_a_junction() -> None:
    inp = move(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0)
    tr = plan(inp)
    dt = 0.02
    online = OnlineTrajectory(Planner(), tr, dt)
    for _ in range(150):  # 3 s
        res, s = online.update()
        assert res is Result.Working
    assert s.trolley.velocity == pytest.approx(tr.at_time(3.0).trolley.velocity, abs=1e-12)
    calc = online.set_target(trolley=0.0)
    assert calc.result is Result.Finished
    switch = online._segments[-1][0]
    assert switch == pytest.approx(tr.axes["trolley"].changes[0].end, abs=1e-9)
    last = None
    while True:
        res, s = online.update()
        if res is Result.Finished:
            break
        if last is not None:  # continuous through the switch
            assert abs(s.trolley.velocity - last.trolley.velocity) < 0.5 * dt
        last = s
    assert s.trolley.position == pytest.approx(0.0, abs=1e-7)
    assert s.trolley.velocity == 0.0
    # a stop from mid-move is sway-free and ends at rest
    online2 = OnlineTrajectory(Planner(), tr, dt)
    for _ in range(600):  # 12 s: cruising
        online2.update()
    assert online2.stop().result is Result.Finished
    while online2.update()[0] is Result.Working:
        pass
    end = online2.sample_at(online2.time)
    assert end.trolley.velocity == 0.0 and end.trolley.angle == 0.0
    # an infeasible new target keeps the current plan
    bad = online2.set_target(trolley=99.0)
    assert bad.result is Result.ErrorTargetOutsideLimits


def test_scalar_at_time_equals_the_vectorized_sample() -> None:
    inp = move(
        trolley=AxisState(-15.0),
        trolley_target=35.0,
        gantry=AxisState(0.0),
        gantry_target=10.0,
        rope_length=10.0,
        rope_target=30.0,
        robust="zv",
    )
    tr = plan(inp)
    t = np.linspace(-1.0, tr.duration + 1.0, 397)
    d = tr.sample(t)
    for k, tk in enumerate(t):
        s = tr.at_time(float(tk))
        for name in ("trolley", "gantry"):
            ax = getattr(s, name)
            for f in (
                "position",
                "velocity",
                "acceleration",
                "jerk",
                "angle",
                "angle_rate",
                "force",
            ):
                assert getattr(ax, f) == pytest.approx(d[f"{name}_{f}"][k], rel=1e-9, abs=1e-9)
        assert s.rope_length == pytest.approx(d["rope_length"][k], abs=1e-12)
