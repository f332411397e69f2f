"""Barrier behaviour the mutation run (tools/mutation.py) found unpinned.

Each test states a rule of the lockstep protocol (crane_common/lockstep.py's docstring,
docs/design.md §2) that a small change to the barrier broke without any test noticing.
"""

from __future__ import annotations

import pytest

from crane_common.lockstep import StepBarrier


def test_by_default_an_input_missing_three_timed_out_steps_in_a_row_is_lost():
    # docs/design.md: "one missing three steps in a row is *lost*"; the nodes rely on the
    # default (they pass only the timeout).
    barrier = StepBarrier({"force"}, timeout_s=0.5, warmup_steps=0)
    barrier.offer("force", 0, "f0", now_s=0.0)
    for k in range(1, 4):
        assert barrier.lost == set()
        barrier.open(k, now_s=float(k))
        [step] = barrier.expire(now_s=k + 0.6)
        assert step.missing == ("force",)
    assert barrier.lost == {"force"}


def test_every_overtaken_step_is_counted_as_skipped():
    barrier = StepBarrier({"state", "joystick"}, timeout_s=1.0, warmup_steps=0)
    for k in (1, 2, 3):
        barrier.offer("state", k, f"s{k}", now_s=0.0)  # no joystick for steps 1..3
    barrier.offer("joystick", 4, "j4", now_s=0.0)
    [step] = barrier.offer("state", 4, "s4", now_s=0.0)
    assert step.stamp_ns == 4
    assert barrier.counters.skipped == 3 and not barrier.waiting


def test_every_unanswerable_step_is_dropped_when_it_expires():
    barrier = StepBarrier({"state", "joystick"}, timeout_s=0.5, warmup_steps=0)
    barrier.offer("state", 1, "s1", now_s=0.0)  # the joystick has never been seen
    barrier.offer("state", 2, "s2", now_s=0.1)
    assert barrier.expire(now_s=1.0) == []
    assert barrier.counters.skipped == 2 and not barrier.waiting


def test_expiry_does_not_depend_on_the_order_the_steps_started_in():
    # Step 2's first input came before step 1's; step 2 has waited past the timeout and
    # step 1 has not: step 2 is answered (and step 1, older, can no longer be).
    barrier = StepBarrier({"state", "joystick"}, timeout_s=0.5, warmup_steps=0)
    barrier.offer("joystick", 0, "j0", now_s=0.0)
    barrier.offer("state", 0, "s0", now_s=0.0)
    barrier.offer("state", 2, "s2", now_s=1.0)
    barrier.offer("state", 1, "s1", now_s=1.4)
    [step] = barrier.expire(now_s=1.6)
    assert step.stamp_ns == 2 and step.missing == ("joystick",)
    assert not barrier.waiting and barrier.counters.skipped == 1


def test_when_an_input_is_lost_the_newest_ready_step_completes_and_older_ones_are_skipped():
    barrier = StepBarrier({"state", "shaper"}, timeout_s=0.5, lost_after=1, warmup_steps=0)
    barrier.offer("shaper", 0, "h0", now_s=0.0)
    barrier.offer("state", 0, "s0", now_s=0.0)
    barrier.offer("state", 1, "s1", now_s=1.0)
    barrier.offer("state", 2, "s2", now_s=1.3)
    barrier.offer("state", 3, "s3", now_s=1.4)
    steps = barrier.expire(now_s=1.6)  # step 1 times out and the shaper is lost
    # Steps 2 and 3 waited only for the shaper; only the newest is answered, in order.
    assert [s.stamp_ns for s in steps] == [1, 3] and steps[1].inputs["state"] == "s3"
    assert barrier.counters.skipped == 1 and not barrier.waiting


def test_an_input_lost_twice_is_counted_twice():
    barrier = StepBarrier({"state", "joystick"}, timeout_s=0.5, lost_after=1, warmup_steps=0)
    barrier.offer("joystick", 0, "j0", now_s=0.0)
    barrier.offer("state", 0, "s0", now_s=0.0)
    barrier.offer("state", 1, "s1", now_s=1.0)
    barrier.expire(now_s=1.6)
    assert barrier.counters.lost == {"joystick": 1}
    barrier.offer("joystick", 2, "j2", now_s=2.0)  # back ...
    barrier.offer("state", 2, "s2", now_s=2.0)
    barrier.offer("state", 3, "s3", now_s=3.0)  # ... and gone again
    barrier.expire(now_s=3.6)
    assert barrier.counters.lost == {"joystick": 2}


@pytest.mark.parametrize(
    "required, timeout, reason",
    [((), 1.0, "at least one required input"), (("a",), 0.0, "timeout_s")],
)
def test_an_invalid_barrier_is_refused_with_the_reason(required, timeout, reason):
    with pytest.raises(ValueError, match=reason.replace(".", r"\.")):
        StepBarrier(required, timeout_s=timeout)
