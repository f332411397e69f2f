"""The trajectory stage as the node and the offline runner drive it (stage.py's docstring).

Before the mutation run (tools/mutation.py) no unit test reached TrajectoryStage: only the
node tests and the cross-package runs did. Here it drives an ideal plant (each axis follows
the velocity reference exactly, no sway), on the default crane (Koper: trolley 2 m/s,
0.3 m/s^2; hoist 2 m/s, 1 m/s^2).
"""

from __future__ import annotations

import math

import pytest

from crane_common.crane import CraneDescription
from crane_trajectory.stage import (
    Goal,
    StepState,
    TrajectoryConfig,
    TrajectoryStage,
    goal_rejection,
)

DT = 0.01
CRANE = CraneDescription()


class IdealPlant:
    """Integrates the reference velocities: perfect tracking, no sway."""

    def __init__(self, x: float = 0.0, y: float = 0.0, rope: float = 20.0) -> None:
        self.t, self.x, self.y, self.rope = 0.0, x, y, rope
        self.vx = self.vy = self.rate = 0.0

    def state(self) -> StepState:
        return StepState(self.t, self.x, self.vx, self.y, self.vy, self.rope, self.rate)

    def follow(self, ref) -> None:
        self.vx, self.vy, self.rate = ref.trolley_velocity, ref.gantry_velocity, ref.rope_rate
        self.x += self.vx * DT
        self.y += self.vy * DT
        self.rope += self.rate * DT
        self.t += DT


def run(stage: TrajectoryStage, plant: IdealPlant, seconds: float) -> list:
    refs = []
    for _ in range(round(seconds / DT)):
        ref = stage.step(plant.state())
        plant.follow(ref)
        refs.append(ref)
        if not stage.busy:
            break
    return refs


def config(**kw) -> TrajectoryConfig:
    return TrajectoryConfig(control_period_s=DT, settle_time_s=0.5, **kw)


@pytest.mark.parametrize(
    "goal, reason",
    [
        (Goal(trolley_position=40.0), "trolley_position = 40 m is outside the limits [-17, 37] m"),
        (Goal(gantry_position=-60.0), "gantry_position = -60 m is outside the limits [-50, 50] m"),
        (Goal(rope_length=1.0), "rope_length = 1 m is outside the limits [2, 50] m"),
        (Goal(rope_length=math.inf), "rope_length = inf is not finite (NaN keeps the axis)"),
        (Goal(), "no target: every field is NaN"),
        (Goal(trolley_position=37.0, rope_length=2.0), None),
    ],
)
def test_a_goal_is_checked_against_the_crane_limits(goal, reason):
    assert goal_rejection(goal, CRANE) == reason


@pytest.mark.parametrize("profile", ["jerk_limited", "harmonic", "plain"])
def test_a_move_arrives_within_the_limits_and_reports_success(profile):
    stage, plant = TrajectoryStage(config(profile=profile)), IdealPlant()
    assert stage.request("g1", Goal(trolley_position=10.0, rope_length=15.0)) is None
    assert stage.busy
    refs = run(stage, plant, 60.0)
    [outcome] = stage.outcomes
    assert (outcome.goal_id, outcome.status) == ("g1", "succeeded")
    assert plant.x == pytest.approx(10.0, abs=1e-3) and plant.rope == pytest.approx(15.0, abs=1e-3)
    assert plant.y == 0.0  # NaN keeps the gantry
    # No faster than the bang-bang bound 2 sqrt(d / a_max) for 10 m at 0.3 m/s^2.
    assert outcome.duration >= 2.0 * math.sqrt(10.0 / CRANE.trolley_max_accel) - 0.02
    assert outcome.duration < 40.0
    assert f"arrived in {outcome.duration:.2f} s" in outcome.message
    assert max(abs(r.trolley_velocity) for r in refs) <= CRANE.trolley_max_speed + 1e-9
    assert max(abs(r.rope_rate) for r in refs) <= CRANE.hoist_max_rate + 1e-9
    moving = [r for r in refs if r.active]
    assert moving and not refs[-1].active and stage.progress == 1.0
    for prev, ref in zip(moving, moving[1:], strict=False):
        # the acceleration feed-forward is the velocity's slope over the coming period
        assert prev.trolley_acceleration == pytest.approx(
            (ref.trolley_velocity - prev.trolley_velocity) / DT, abs=1e-6
        )
        assert abs(prev.trolley_acceleration) <= CRANE.trolley_max_accel + 1e-6


def test_the_plain_baseline_plans_only_from_rest():
    stage, plant = TrajectoryStage(config(profile="plain")), IdealPlant()
    plant.vx = 0.5
    stage.request("g1", Goal(trolley_position=5.0))
    assert stage.step(plant.state()).trolley_velocity == 0.0
    [outcome] = stage.outcomes
    assert outcome.status == "aborted" and "plans from rest" in outcome.message
    assert not stage.busy


def test_a_goal_queued_over_another_replaces_it_and_a_queued_goal_can_be_cancelled():
    stage = TrajectoryStage(config())
    stage.request("a", Goal(trolley_position=5.0))
    stage.request("b", Goal(trolley_position=6.0))
    assert [(o.goal_id, o.status, o.message) for o in stage.outcomes] == [
        ("a", "aborted", "replaced by a new goal")
    ]
    stage.cancel("b")
    assert stage.outcomes[-1].goal_id == "b" and stage.outcomes[-1].status == "canceled"
    assert not stage.busy


def test_a_new_goal_during_a_move_takes_over_from_the_running_plan():
    stage, plant = TrajectoryStage(config()), IdealPlant()
    stage.request("a", Goal(trolley_position=10.0))
    run(stage, plant, 3.0)
    stage.request("b", Goal(trolley_position=4.0))
    run(stage, plant, 60.0)
    assert [(o.goal_id, o.status) for o in stage.outcomes] == [
        ("a", "aborted"),
        ("b", "succeeded"),
    ]
    assert plant.x == pytest.approx(4.0, abs=1e-3)


def test_cancel_during_a_move_stops_it_short_of_the_target_and_ends_it_cancelled():
    stage, plant = TrajectoryStage(config()), IdealPlant()
    stage.request("a", Goal(trolley_position=30.0))
    run(stage, plant, 4.0)
    stage.cancel("a")
    refs = run(stage, plant, 60.0)
    [outcome] = stage.outcomes
    assert (outcome.status, outcome.message) == ("canceled", "cancelled: stopped sway-free")
    assert 0.5 < plant.x < 30.0 and refs[-1].trolley_velocity == 0.0


@pytest.mark.parametrize(
    "kw", [{"profile": "fastest"}, {"control_period_s": 0.0}, {"settle_time_s": -1.0}]
)
def test_an_invalid_stage_config_is_refused(kw):
    with pytest.raises(ValueError):
        TrajectoryConfig(**kw)


def test_progress_is_the_fraction_of_the_plan_elapsed():
    stage, plant = TrajectoryStage(config()), IdealPlant()
    stage.request("a", Goal(trolley_position=10.0))
    progress = []
    for _ in range(round(60.0 / DT)):
        plant.follow(stage.step(plant.state()))
        progress.append(stage.progress)
        if not stage.busy:
            break
    moving = progress[: progress.index(1.0)]
    assert all(0.0 <= p < 1.0 for p in moving)
    assert all(b >= a for a, b in zip(progress, progress[1:], strict=False))
    # time-proportional: half the plan's duration gone is half the progress
    assert moving[len(moving) // 2] == pytest.approx(0.5, abs=0.01)


def test_a_gantry_goal_moves_the_gantry_with_its_acceleration_feed_forward():
    stage, plant = TrajectoryStage(config()), IdealPlant()
    assert stage.request("g", Goal(trolley_position=6.0, gantry_position=-8.0)) is None
    refs = run(stage, plant, 90.0)
    [outcome] = stage.outcomes
    assert outcome.status == "succeeded"
    assert plant.y == pytest.approx(-8.0, abs=1e-3) and plant.x == pytest.approx(6.0, abs=1e-3)
    moving = [r for r in refs if r.active]
    assert min(r.gantry_velocity for r in moving) < -0.1  # the gantry did travel
    for prev, ref in zip(moving, moving[1:], strict=False):
        assert prev.gantry_acceleration == pytest.approx(
            (ref.gantry_velocity - prev.gantry_velocity) / DT, abs=1e-6
        )
