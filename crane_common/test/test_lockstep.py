import pytest

from crane_common.lockstep import AnswerCache, StepBarrier


def test_step_completes_only_when_every_required_input_has_its_stamp():
    barrier = StepBarrier({"state", "joystick"}, timeout_s=1.0, warmup_steps=0)
    assert barrier.offer("state", 10, "s10", now_s=0.0) == []
    assert barrier.offer("joystick", 9, "j9", now_s=0.0) == []  # older stamp: other step
    [step] = barrier.offer("joystick", 10, "j10", now_s=0.0)
    assert step.stamp_ns == 10 and step.inputs == {"state": "s10", "joystick": "j10"}
    assert step.missing == ()
    # The incomplete step 9 was overtaken and counted.
    assert barrier.counters.skipped == 1 and barrier.counters.completed == 1


def test_missing_input_times_out_with_latest_value_and_is_counted():
    barrier = StepBarrier({"state", "joystick"}, timeout_s=0.5, warmup_steps=0)
    barrier.offer("joystick", 1, "j1", now_s=0.0)
    barrier.offer("state", 1, "s1", now_s=0.0)
    barrier.offer("state", 2, "s2", now_s=1.0)
    assert barrier.expire(now_s=1.2) == []
    [step] = barrier.expire(now_s=1.5)
    assert step.stamp_ns == 2 and step.missing == ("joystick",)
    assert step.inputs["joystick"] == "j1"  # held, not invented
    assert barrier.counters.timed_out == 1 and barrier.counters.missing == {"joystick": 1}


def test_late_input_is_dropped_and_counted():
    barrier = StepBarrier({"force"}, timeout_s=1.0, warmup_steps=0)
    assert len(barrier.offer("force", 5, "f5", now_s=0.0)) == 1
    assert barrier.offer("force", 5, "again", now_s=0.0) == []
    assert barrier.offer("force", 3, "old", now_s=0.0) == []
    assert barrier.counters.late == 2


def test_optional_inputs_only_update_latest():
    barrier = StepBarrier({"state"}, timeout_s=1.0, warmup_steps=0)
    assert barrier.offer("joystick", 99, "j", now_s=0.0) == []
    [step] = barrier.offer("state", 1, "s", now_s=0.0)
    assert step.inputs == {"state": "s", "joystick": "j"}


@pytest.mark.parametrize("required, timeout", [((), 1.0), (("a",), 0.0)])
def test_invalid_barrier_is_refused(required, timeout):
    with pytest.raises(ValueError):
        StepBarrier(required, timeout_s=timeout)


def test_a_step_missing_an_input_never_seen_is_dropped_not_answered():
    barrier = StepBarrier({"state", "joystick"}, timeout_s=0.5, warmup_steps=0)
    barrier.offer("joystick", 1, "j1", now_s=0.0)  # no state has ever arrived
    assert barrier.expire(now_s=1.0) == []
    assert barrier.counters.skipped == 1 and not barrier.waiting


def test_input_missing_from_lost_after_timeouts_in_a_row_is_no_longer_waited_for():
    barrier = StepBarrier({"state", "trajectory"}, timeout_s=0.5, lost_after=3, warmup_steps=0)
    barrier.offer("trajectory", 0, "t0", now_s=0.0)
    barrier.offer("state", 0, "s0", now_s=0.0)
    now = 0.0
    for k in range(1, 4):  # the trajectory stage died after step 0
        now += 1.0
        assert barrier.offer("state", k, f"s{k}", now_s=now) == []
        [step] = barrier.expire(now_s=now + 0.6)
        assert step.missing == ("trajectory",)
    assert barrier.lost == {"trajectory"} and barrier.counters.lost == {"trajectory": 1}
    # From now on a step completes on the state alone, at once, with the stale reference.
    [step] = barrier.offer("state", 4, "s4", now_s=now + 1.0)
    assert step.inputs["trajectory"] == "t0" and step.missing == ()
    assert barrier.counters.timed_out == 3 and barrier.counters.missing == {"trajectory": 3}
    # The stage comes back: its input is waited for again.
    assert barrier.offer("trajectory", 5, "t5", now_s=now + 2.0) == []
    assert barrier.lost == set()
    [step] = barrier.offer("state", 5, "s5", now_s=now + 2.0)
    assert step.inputs["trajectory"] == "t5"


def test_a_miss_between_good_steps_does_not_count_towards_lost():
    barrier = StepBarrier({"state", "joystick"}, timeout_s=0.5, lost_after=2, warmup_steps=0)
    for k in range(6):
        barrier.offer("state", k, "s", now_s=float(k))
        if k % 2 == 0:
            barrier.offer("joystick", k, "j", now_s=float(k))
        else:
            assert len(barrier.expire(now_s=k + 0.6)) == 1
    assert barrier.lost == set() and barrier.counters.timed_out == 3


def test_a_newer_step_that_waited_only_for_the_lost_input_completes_when_it_is_lost():
    barrier = StepBarrier({"state", "shaper"}, timeout_s=0.5, lost_after=1, warmup_steps=0)
    barrier.offer("shaper", 0, "h0", now_s=0.0)
    barrier.offer("state", 0, "s0", now_s=0.0)
    barrier.offer("state", 1, "s1", now_s=1.0)
    barrier.offer("state", 2, "s2", now_s=1.4)  # the next state is already here
    steps = barrier.expire(now_s=1.6)  # step 1 times out, the shaper is declared lost
    assert [s.stamp_ns for s in steps] == [1, 2] and barrier.lost == {"shaper"}
    assert barrier.counters.skipped == 0


def test_lost_after_below_one_is_refused():
    with pytest.raises(ValueError, match="lost_after"):
        StepBarrier({"a"}, timeout_s=1.0, lost_after=0, warmup_steps=0)


def test_an_opened_step_times_out_even_if_no_input_for_it_ever_comes():
    barrier = StepBarrier({"force"}, timeout_s=0.5, lost_after=2, warmup_steps=0)
    assert len(barrier.offer("force", 1, "f1", now_s=0.0)) == 1
    barrier.open(2, now_s=1.0)  # the plant published step 2; the drive is silent
    assert barrier.expire(now_s=1.2) == []
    [step] = barrier.expire(now_s=1.6)
    assert step.stamp_ns == 2 and step.inputs["force"] == "f1" and step.missing == ("force",)
    barrier.open(3, now_s=2.0)
    [step] = barrier.expire(now_s=2.6)
    assert barrier.lost == {"force"}
    barrier.open(4, now_s=3.0)  # the only input is lost: nothing to wait for
    assert not barrier.waiting


def test_an_answered_step_is_not_opened_again():
    barrier = StepBarrier({"force"}, timeout_s=0.5, warmup_steps=0)
    barrier.offer("force", 5, "f5", now_s=0.0)
    barrier.open(5, now_s=0.0)
    barrier.open(4, now_s=0.0)
    assert not barrier.waiting


def test_the_first_steps_wait_longer_but_not_forever():
    barrier = StepBarrier({"force"}, timeout_s=0.5, warmup_steps=2)
    barrier.offer("force", 1, "f1", now_s=0.0)
    barrier.open(2, now_s=0.0)
    warm = 0.5 * StepBarrier.WARMUP_FACTOR
    assert barrier.expire(now_s=0.9 * warm) == []  # one step done: still warming up
    assert [s.stamp_ns for s in barrier.expire(now_s=1.1 * warm)] == [2]
    barrier.open(3, now_s=100.0)  # two steps done: the plain timeout from now on
    assert barrier.expire(now_s=100.4) == []
    assert [s.stamp_ns for s in barrier.expire(now_s=100.6)] == [3]


def test_an_answer_cache_repeats_only_the_last_answered_step():
    cache = AnswerCache()
    assert not cache.answered(0) and cache.repeat(0) == ()
    cache.store(10, "force_10", "estimate_10")
    assert cache.answered(10) and cache.answered(9) and not cache.answered(11)
    assert cache.repeat(10) == ("force_10", "estimate_10")
    assert cache.repeat(9) == ()  # older than the last answer: nothing to send
    cache.store(20, "force_20")
    assert cache.repeat(20) == ("force_20",) and cache.repeat(10) == ()
    assert cache.resent == 2


def test_a_step_gets_its_own_inputs_not_the_newest():
    """The scenario player sends step k+1's joystick ahead of step k's state: step k must
    still be answered with the joystick stamped t_k."""
    barrier = StepBarrier({"state", "joystick"}, timeout_s=1.0, warmup_steps=0)
    barrier.offer("joystick", 0, "j0", now_s=0.0)
    barrier.offer("joystick", 1, "j1", now_s=0.0)  # the next step's, ahead
    [step0] = barrier.offer("state", 0, "s0", now_s=0.0)
    assert step0.inputs == {"state": "s0", "joystick": "j0"}
    assert barrier.latest["joystick"] == "j1"
    [step1] = barrier.offer("state", 1, "s1", now_s=0.0)
    assert step1.inputs == {"state": "s1", "joystick": "j1"}


def test_an_answer_cache_resends_its_pairs_for_a_repeat_only():
    class Publisher:
        def __init__(self) -> None:
            self.sent: list[str] = []

        def publish(self, message: str) -> None:
            self.sent.append(message)

    force, estimate = Publisher(), Publisher()
    cache = AnswerCache()
    cache.store(10, (force, "force_10"), (estimate, "estimate_10"))
    cache.resend(9)  # older: nothing
    assert force.sent == [] and estimate.sent == []
    cache.resend(10)
    assert force.sent == ["force_10"] and estimate.sent == ["estimate_10"]
