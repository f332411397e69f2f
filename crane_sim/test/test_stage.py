"""The plant stage without ROS: force acceptance, the lockstep barrier, drive loss and the
quick stop, holding (paused, pause_at), late steps, the counters and the status."""

from __future__ import annotations

import math
from typing import Any

import pytest

from crane_common.crane import CraneDescription
from crane_sim.model import CraneParams, CranePlant
from crane_sim.stage import ERROR, OK, WARN, Force, PlantConfig, PlantStage, PlantStep

DT = 0.01
DT_NS = 10_000_000
CRANE = CraneDescription()


def _stage(**config: Any) -> PlantStage:
    return PlantStage(CranePlant(CraneParams()), CRANE, PlantConfig(**config))


def _force(step: PlantStep, trolley: float = 0.0, **kw: float) -> Force:
    """A drive force answering ``step`` (stamped like it)."""
    return Force(trolley=trolley, stamp_ns=step.stamp_ns, **kw)


def _lockstep(stage: PlantStage, forces: list[float], now: float = 0.0) -> PlantStep:
    """Start the stage (if needed) and answer one step per force; return the last step."""
    step = stage.start(now) if stage.published_ns is None else None
    assert step is not None
    for f in forces:
        [step] = stage.on_force(_force(step, f), now).steps
    return step


def _reference_plant(forces: list[float]) -> CranePlant:
    plant = CranePlant(CraneParams())
    for f in forces:
        plant.advance(f, 0.0, 0.0, DT)
    return plant


# --- force acceptance -----------------------------------------------------------------------


def test_rejected_forces_are_counted_and_the_last_valid_one_is_held():
    stage = _stage()
    step = stage.start(0.0)
    [step] = stage.on_force(_force(step, 1_000.0), 0.0).steps
    answer = stage.on_force(_force(step, math.nan), 0.0)
    assert answer.rejection == "non_finite_trolley"
    [step] = answer.steps  # a rejected force still answers its step
    answer = stage.on_force(_force(step, 1e9), 0.0)  # 60 kN is the limit
    assert answer.rejection == "out_of_range_trolley"
    [step] = answer.steps
    answer = stage.on_force(_force(step, 0.0, hoist_rate=math.inf), 0.0)
    assert answer.rejection == "non_finite_hoist_rate"
    [step] = answer.steps
    assert stage.counters.rejected == {
        "non_finite_trolley": 1,
        "out_of_range_trolley": 1,
        "non_finite_hoist_rate": 1,
    }
    assert stage.counters.forces_received == 4
    assert stage.counters.steps == 4
    # Every rejected force was replaced by the last valid one, 1 kN: bit for bit.
    assert stage.plant.state.tolist() == _reference_plant([1_000.0] * 4).state.tolist()
    level, message, values = stage.report()
    assert (level, message) == (WARN, "drive forces rejected (held the last valid one)")
    assert values["rejected_non_finite_trolley"] == 1
    assert values["rejected_out_of_range_trolley"] == 1


def test_a_force_just_inside_the_tolerance_is_applied():
    stage = _stage()
    step = stage.start(0.0)
    answer = stage.on_force(_force(step, 1.04 * CRANE.trolley_max_force), 0.0)
    assert answer.rejection is None and stage.counters.rejected == {}
    ref = _reference_plant([1.04 * CRANE.trolley_max_force])
    assert stage.plant.state.tolist() == ref.state.tolist()


# --- lockstep -------------------------------------------------------------------------------


def test_lockstep_a_force_answers_its_step_and_a_repeat_is_counted():
    stage = _stage()
    [first] = stage.watch(0.0, 0.05).steps  # the first step
    assert (first.stamp_ns, first.number, stage.published_ns) == (0, 0, 0)
    [step] = stage.on_force(_force(first, 2_000.0), 0.1).steps
    assert (step.stamp_ns, step.number, stage.counters.steps) == (DT_NS, 1, 1)
    # The drive answers the same step again (a re-sent step): counted, nothing taken.
    again = stage.on_force(_force(first, 5_000.0), 0.2)
    assert again.steps == [] and stage.counters.repeated_forces == 1
    assert stage.counters.forces_received == 2
    assert stage.plant.state.tolist() == _reference_plant([2_000.0]).state.tolist()


def test_lockstep_a_step_left_unanswered_is_due_again_after_the_resend_delay():
    from crane_common.lockstep import RESEND_AFTER_S

    stage = _stage()
    stage.start(10.0)
    assert stage.watch(10.0 + RESEND_AFTER_S - 0.01, 0.05).resend is False
    assert stage.watch(10.0 + RESEND_AFTER_S, 0.05).resend is True
    assert stage.watch(10.0 + RESEND_AFTER_S + 0.01, 0.05).resend is False  # from the re-send
    assert stage.counters.resent_steps == 1
    assert stage.counters.steps == 0


def _lose_the_drive(stage: PlantStage, now: float) -> tuple[PlantStep, float, list[PlantStep]]:
    """Answer 20 steps at 2 kN (past the barrier's warm-up), then let three time out."""
    step = _lockstep(stage, [2_000.0] * 20, now)
    taken: list[PlantStep] = []
    for _ in range(3):
        now += 0.06  # past lockstep_timeout 0.05
        taken += stage.watch(now, 0.05).steps
    return step, now, taken


def test_lockstep_the_lost_drive_engages_the_quick_stop_and_a_current_force_resumes():
    stage = _stage(lockstep_timeout_s=0.05)
    last, now, taken = _lose_the_drive(stage, 0.0)
    assert stage.barrier.counters.timed_out == 3
    assert [s.timed_out for s in taken[:3]] == [True, True, True]
    # The third miss declares the force lost: that step already takes the quick stop, and
    # the plant then free-runs 4 x real time (20 steps of 10 ms per 50 ms watch).
    assert [s.drive_lost_at is not None for s in taken[:3]] == [False, False, True]
    assert len(taken) == 3 + 20
    assert stage.drive_lost and stage.quick_stop is not None
    assert stage.counters.drive_lost_events == 1
    assert taken[2].drive_lost_at is not None
    assert taken[2].drive_lost_at.time == pytest.approx(0.22)
    assert stage.report()[:2] == (ERROR, "drive lost: quick stop on the drives' own ramps")
    # The first two timed-out steps held 2 kN: the state is that of 22 steps at 2 kN.
    held = _reference_plant([2_000.0] * 22).state.tolist()
    assert taken[1].output.trolley_position == held[0]

    # A drive coming back answers an old step: ignored, lockstep resumes on the current one.
    steps_before = stage.counters.steps
    late = stage.on_force(_force(last, 2_000.0), now)
    assert late.steps == [] and stage.counters.steps == steps_before
    assert stage.quick_stop is not None
    current = taken[-1]
    [resumed] = stage.on_force(_force(current, 0.0), now).steps
    assert resumed.released and resumed.stamp_ns == current.stamp_ns + DT_NS
    assert stage.quick_stop is None and not stage.drive_lost
    assert stage.counters.drive_lost_events == 1
    assert stage.report()[0] == WARN  # the timeouts stay reported
    assert stage.counter_values()["lockstep_timeouts"] == 3


def test_lockstep_a_late_force_is_counted_by_the_barrier():
    stage = _stage(lockstep_timeout_s=0.05)
    step = _lockstep(stage, [0.0] * 12)
    old = Force(0.0, stamp_ns=step.stamp_ns - 2 * DT_NS)  # already answered, not the last
    assert stage.on_force(old, 0.0).steps == []
    assert stage.counter_values()["late_forces"] == 1
    assert stage.counters.repeated_forces == 0


# --- offline ---------------------------------------------------------------------------------


def test_offline_each_force_answers_the_current_step_at_once_through_the_same_checks():
    stage = _stage(clock_mode="offline")
    step = stage.start(0.0)
    for f in (2_000.0, math.nan, 2_000.0, 1e9):
        step = stage.answer(_force(step, f))
        assert step.stamp_ns == stage.published_ns
    assert stage.counters.steps == 4 and stage.counters.forces_received == 4
    assert stage.counters.rejected == {"non_finite_trolley": 1, "out_of_range_trolley": 1}
    assert stage.plant.state.tolist() == _reference_plant([2_000.0] * 4).state.tolist()
    assert stage.barrier.counters.completed == 0 and not stage.barrier.waiting  # no barrier
    assert not stage.drive_lost
    with pytest.raises(RuntimeError, match="does not answer the current step"):
        stage.answer(Force(0.0, stamp_ns=step.stamp_ns - DT_NS))
    assert stage.counters.forces_received == 4  # refused before it was counted
    with pytest.raises(RuntimeError, match="offline"):
        _stage().answer(Force())


def test_offline_steps_bit_equal_to_the_plant_driven_directly():
    forces = [20_000.0 * math.sin(0.05 * k) for k in range(200)]
    stage = _stage(clock_mode="offline")
    step = stage.start(0.0)
    plant = CranePlant(CraneParams())
    for f in forces:
        assert step.output == plant.output() and step.true_sway == plant.true_sway()
        step = stage.answer(_force(step, f))
        plant.advance(f, 0.0, 0.0, DT)
    assert stage.plant.state.tolist() == plant.state.tolist()


# --- real time: drive loss, quick stop, late steps --------------------------------------------


def test_real_time_drive_loss_after_drive_timeout_quick_stops_to_rest_and_a_force_releases():
    stage = _stage(clock_mode="real_time", drive_timeout_s=0.1)
    steps: list[PlantStep] = []
    # 20 kN for 3 s, answered in time, then the drive falls silent.
    for _ in range(300):
        published = stage.published_ns
        if published is not None:
            assert stage.on_force(Force(20_000.0, stamp_ns=published), 0.0).steps == []
        steps += stage.tick(0.0)
    silent_from = stage.plant.time  # the last force came at this simulated time
    v0 = stage.plant.output().trolley_velocity
    assert v0 > 0.5
    for _ in range(900):
        steps += stage.tick(0.0)
    engaged = [s for s in steps if s.drive_lost_at is not None]
    assert len(engaged) == 1 and stage.counters.drive_lost_events == 1
    lost_at = engaged[0].drive_lost_at
    assert lost_at is not None
    # Lost once more than drive_timeout has passed without a valid force: 0.11 s later.
    assert lost_at.time == pytest.approx(silent_from - DT + 0.11)
    assert stage.counters.late_steps == 900
    # The quick stop ramps the trolley down at its 0.3 m/s^2 and never speeds it up; once the
    # ramp is at zero only the load's swing moves the trolley (the stop is not sway-free).
    v_lost = lost_at.trolley_velocity
    velocity = {round(s.output.time / DT): s.output.trolley_velocity for s in steps}
    k_lost = round(lost_at.time / DT)
    assert velocity[k_lost + 100] == pytest.approx(v_lost - CRANE.trolley_max_accel, abs=0.1)
    assert max(abs(v) for k, v in velocity.items() if k >= k_lost) <= v_lost + 0.01
    ramp_s = v_lost / CRANE.trolley_max_accel
    assert stage.quick_stop is not None and stage.quick_stop.ramp_done(lost_at.time + ramp_s)
    settled = [v for k, v in velocity.items() if k >= k_lost + round(ramp_s / DT) + 100]
    assert len(settled) > 300 and max(abs(v) for v in settled) < 0.15 * v_lost
    assert stage.report()[0] == ERROR
    # A valid force releases the stop; a rejected one would not.
    published = stage.published_ns
    assert published is not None
    stage.on_force(Force(math.nan, stamp_ns=published), 0.0)
    [still] = stage.tick(0.0)
    assert not still.released and stage.quick_stop is not None
    stage.on_force(Force(1_000.0, stamp_ns=still.stamp_ns), 0.0)
    [back] = stage.tick(0.0)
    assert back.released and stage.quick_stop is None
    assert stage.plant.params == CraneParams()
    assert stage.counters.late_steps == 901  # the NaN's step: its force never came valid
    level, message, _ = stage.report()
    assert (level, message) == (WARN, "drive forces rejected (held the last valid one)")


def test_real_time_before_the_first_force_the_drive_is_not_lost_and_no_step_is_late():
    stage = _stage(clock_mode="real_time", drive_timeout_s=0.05)
    for _ in range(50):
        [step] = stage.tick(0.0)
        assert step.drive_lost_at is None
    assert not stage.drive_lost and stage.counters.late_steps == 0
    assert stage.report()[:2] == (OK, "running")
    assert stage.watch(5.0, 0.05).steps == []  # the lockstep watch does nothing in real time


def test_real_time_counts_a_step_whose_force_missed_the_next_tick():
    stage = _stage(clock_mode="real_time")
    [step] = stage.tick(0.0)
    for k in range(10):
        if k not in (3, 4, 7):
            stage.on_force(_force(step, 500.0), 0.0)
        [step] = stage.tick(0.0)
    assert stage.counters.late_steps == 3
    assert stage.counters.forces_received == 7
    assert stage.counters.steps == 11


# --- holding ----------------------------------------------------------------------------------


def test_paused_holds_and_the_step_answered_meanwhile_is_taken_on_unpause():
    stage = _stage()
    step = _lockstep(stage, [3_000.0] * 5)
    stage.configure(PlantConfig(paused=True), CRANE, None, 0.0)
    assert stage.holding
    assert stage.on_force(_force(step, 3_000.0), 0.0).steps == []
    assert stage.watch(100.0, 0.05).steps == []  # no timeout, no free run while paused
    assert stage.counters.steps == 5
    assert stage.report()[:2] == (OK, "paused")
    [taken] = stage.configure(PlantConfig(), CRANE, None, 100.0)
    assert taken.stamp_ns == step.stamp_ns + DT_NS and stage.counters.steps == 6
    assert stage.barrier.counters.timed_out == 0
    assert stage.plant.state.tolist() == _reference_plant([3_000.0] * 6).state.tolist()
    # and lockstep goes on from there
    [nxt] = stage.on_force(_force(taken, 3_000.0), 100.0).steps
    assert nxt.stamp_ns == taken.stamp_ns + DT_NS


def test_unpausing_without_an_answer_takes_no_step():
    stage = _stage(paused=True)
    assert stage.watch(0.0, 0.05).steps == []  # paused: not even the first step
    assert stage.configure(PlantConfig(), CRANE, None, 0.0) == []
    assert stage.watch(0.0, 0.05).steps[0].stamp_ns == 0


def test_pause_at_holds_once_that_step_is_published():
    stage = _stage(pause_at_s=0.05)
    step = _lockstep(stage, [1_000.0] * 5)
    assert step.at_end and step.stamp_ns == 5 * DT_NS
    assert stage.holding and not stage.config.paused
    assert stage.on_force(_force(step, 1_000.0), 0.0).steps == []  # held
    assert stage.counters.steps == 5
    level, message, values = stage.report()
    assert (level, message) == (OK, "holding at pause_at")
    assert values["at_pause_at"] is True and values["sim_time_s"] == "0.050"
    [taken] = stage.configure(PlantConfig(pause_at_s=0.1), CRANE, None, 0.0)
    assert taken.stamp_ns == 6 * DT_NS and not taken.at_end


def test_the_plant_can_be_replaced_only_before_it_has_started():
    stage = _stage()
    other = CranePlant(CraneParams(), trolley_position=3.0)
    stage.configure(PlantConfig(), CRANE, other, 0.0)
    assert stage.plant is other
    _lockstep(stage, [0.0])
    assert stage.started
    with pytest.raises(ValueError, match="cannot be replaced"):
        stage.configure(PlantConfig(), CRANE, CranePlant(CraneParams()), 0.0)
    with pytest.raises(RuntimeError, match="started already"):
        stage.start(0.0)


# --- configuration, counters, status ----------------------------------------------------------


def test_config_from_values_and_its_checks():
    values = {
        "clock_mode": "real_time",
        "publish_rate": 50.0,
        "lockstep_timeout": 1.5,
        "drive_timeout": 0.2,
        "paused": True,
        "pause_at": 12.0,
    }
    assert PlantConfig.from_values(values) == PlantConfig("real_time", 0.02, 1.5, 0.2, True, 12.0)
    with pytest.raises(ValueError, match="clock_mode"):
        PlantConfig(clock_mode="warp")
    with pytest.raises(ValueError, match="drive_timeout_s"):
        PlantConfig(drive_timeout_s=0.0)
    with pytest.raises(ValueError, match="pause_at_s"):
        PlantConfig(pause_at_s=-1.0)


def test_counter_names_and_report_keys_are_the_diagnostics_ones():
    stage = _stage()
    step = stage.start(0.0)
    stage.on_force(_force(step, math.nan), 0.0)
    assert list(stage.counter_values()) == [
        "steps",
        "lockstep_timeouts",
        "late_forces",
        "drive_lost_events",
        "late_steps",
        "forces_received",
        "resent_steps",
        "repeated_forces",
        "rejected_non_finite_trolley",
    ]
    _, _, values = stage.report()
    assert list(values)[-4:] == ["clock_mode", "paused", "at_pause_at", "sim_time_s"]
    assert values["steps"] == 1 and values["forces_received"] == 1
    assert (values["clock_mode"], values["paused"], values["sim_time_s"]) == (
        "lockstep",
        False,
        "0.010",
    )
