"""plant_node in-process: lockstep determinism, parameter refusal, bad-force rejection."""

from __future__ import annotations

import math
import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile
from rosgraph_msgs.msg import Clock

from crane_common.ros import CONTROL_QOS
from crane_common.stamps import stamp_ns
from crane_interfaces.msg import DriveForce, SwayAngle, TrolleyState
from crane_sim.plant_node import PlantNode

pytestmark = pytest.mark.integration


# The driver's readers keep every state: once its drive goes silent the plant free-runs at
# several hundred steps a second, and a depth-100 reader on a loaded machine dropped some,
# which shifted every later index of ``states`` (the silent-drive test then read the
# wrong step's speed).
_KEEP_ALL = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=CONTROL_QOS.reliability,
    durability=CONTROL_QOS.durability,
)


class Driver(Node):
    """Answers every state with a force stamped like it: +20 kN for 1 s, then nothing.

    As a stage does, it answers a repeat of the step it answered last with the same force
    (the plant re-sends a step left unanswered); ``drop`` makes it miss the first arrivals
    of some steps, as a reader not yet matched by DDS would.
    """

    def __init__(
        self,
        context,
        force_of_step=None,
        drop: dict[int, int] | None = None,
        compute_s: float = 0.0,
        lag_steps: int = 0,
    ) -> None:
        super().__init__("driver", namespace="crane", context=context)
        self._compute_s = compute_s  # how long it takes to answer, as a drive's step does
        self._lag = lag_steps  # answers state k only once state k + lag has come
        self.states: list[TrolleyState] = []
        self.arrivals: dict[int, int] = {}  # per step index, how many times its state came
        self._drop = dict(drop or {})
        self._last_force: DriveForce | None = None
        self.sways: list[SwayAngle] = []
        self.force_of_step = force_of_step or (lambda k: 20_000.0 if k < 100 else 0.0)
        self.pub = self.create_publisher(DriveForce, "drive_force", CONTROL_QOS)
        self.create_subscription(TrolleyState, "trolley_state", self._on_state, _KEEP_ALL)
        self.create_subscription(SwayAngle, "sway_angle", self.sways.append, _KEEP_ALL)
        self.clocks: list[int] = []
        self.create_subscription(
            Clock, "/clock", lambda m: self.clocks.append(stamp_ns(m.clock)), CONTROL_QOS
        )

    def _on_state(self, msg: TrolleyState) -> None:
        k = round(stamp_ns(msg.header.stamp) / 10_000_000)
        self.arrivals[k] = self.arrivals.get(k, 0) + 1
        if self._drop.get(k, 0) > 0:
            self._drop[k] -= 1
            return  # lost to this reader
        if self.states and msg.header.stamp == self.states[-1].header.stamp:
            if self._last_force is not None:
                self.pub.publish(self._last_force)  # a re-sent step: the same answer
            return
        self.states.append(msg)
        if len(self.states) <= self._lag:
            return
        answered = self.states[-1 - self._lag]
        value = self.force_of_step(len(self.states) - 1 - self._lag)
        if value is None:
            return  # the drive is gone
        force = DriveForce(trolley=value)
        force.header.stamp = answered.header.stamp
        if self._compute_s:
            time.sleep(self._compute_s)  # the step's computation, not a wait on a condition
        self.pub.publish(force)
        self._last_force = force


def _run_lockstep(
    context,
    spin_until,
    steps: int,
    force_of_step=None,
    drop=None,
    compute_s=0.0,
    lag_steps=0,
    **params,
):
    overrides = [Parameter("paused", value=True)] + [
        Parameter(k, value=v) for k, v in params.items()
    ]
    plant = PlantNode(context=context, parameter_overrides=overrides)
    driver = Driver(context, force_of_step, drop, compute_s, lag_steps)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(plant)
    executor.add_node(driver)
    try:
        # Unpause only once the driver is matched, as bringup does.
        assert spin_until(executor, lambda: driver.pub.get_subscription_count() > 0, 10.0)
        plant.set_parameters([Parameter("paused", value=False)])
        assert spin_until(executor, lambda: len(driver.states) >= steps, 60.0)
        counters = plant.counters()
        counters.update(plant._report()[2])  # as /diagnostics carries them
        counters["loop_delay"] = plant.loop_delay
    finally:
        executor.shutdown()
        plant.destroy_node()
        driver.destroy_node()
    counters["clocks"] = sorted(set(driver.clocks))
    counters["arrivals"] = driver.arrivals
    return driver.states[:steps], driver.sways[:steps], counters


def _key(state: TrolleyState):
    return (
        state.header.stamp.sec,
        state.header.stamp.nanosec,
        state.trolley_position,
        state.trolley_velocity,
        state.rope_length,
    )


def test_lockstep_runs_are_identical_and_advance_one_period_per_force(ros_context, spin_until):
    first, sway1, c1 = _run_lockstep(ros_context, spin_until, 300)
    second, sway2, c2 = _run_lockstep(ros_context, spin_until, 300)
    assert [_key(s) for s in first] == [_key(s) for s in second]
    assert [s.trolley_angle for s in sway1] == [s.trolley_angle for s in sway2]
    stamps = [s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in first]
    assert stamps[0] == pytest.approx(0.0)
    assert [b - a for a, b in zip(stamps, stamps[1:], strict=False)] == pytest.approx(
        [0.01] * (len(stamps) - 1)
    )
    assert c1["lockstep_timeouts"] == 0 and c2["lockstep_timeouts"] == 0
    # 20 kN on 55 t for 1 s: the centre of mass moves at 0.364 m/s afterwards; the trolley
    # itself swings about it, but it must be moving forward.
    assert first[-1].trolley_position > 0.3
    # The load swings against the push (angle negative at first: load lags behind).
    assert min(s.trolley_angle for s in sway1[:100]) < -0.005


def test_a_step_left_unanswered_is_sent_again_and_the_run_is_unchanged(ros_context, spin_until):
    """The control topics are volatile, so a reader that DDS had not matched yet misses a
    step, and the ring would wait for a timeout (which changes the run). The plant sends a
    step again once it stays unanswered for RESEND_AFTER_S: the same message, and the run is
    the one without losses."""
    from crane_common.lockstep import RESEND_AFTER_S

    plain, _, c0 = _run_lockstep(ros_context, spin_until, 40)
    lossy, _, c1 = _run_lockstep(ros_context, spin_until, 40, drop={0: 1, 5: 2})
    assert [_key(s) for s in lossy] == [_key(s) for s in plain]
    # (more re-sends than the drops only if this machine stalls a step for RESEND_AFTER_S)
    assert c1["arrivals"][0] >= 2 and c1["arrivals"][5] >= 3
    assert c1["resent_steps"] >= 3 > c0["resent_steps"]
    assert c1["lockstep_timeouts"] == 0
    assert 0.1 < RESEND_AFTER_S < 1.0  # well inside the drive's 1 s lockstep_timeout
    # The loop delay counts each step once, from its first send: step 5 waited for two
    # re-sends, and a repeated answer is not a step of its own.
    assert c1["loop_delay_steps"] == c1["forces_received"] - c1["repeated_forces"]
    assert c1["loop_delay"].max_s >= 2 * RESEND_AFTER_S


def test_lockstep_plant_holds_at_pause_at_and_when_paused(ros_context, spin_until):
    """pause_at ends a run on the step at that time, and paused holds a running lockstep
    plant too (it used to step on every force); both resume one period on, no step lost.

    "Holds" is checked as: the plant has the force for its last step, and for 0.3 s more of
    spinning it takes no further step.
    """
    overrides = [Parameter("paused", value=True), Parameter("pause_at", value=0.5)]
    plant = PlantNode(context=ros_context, parameter_overrides=overrides)
    driver = Driver(ros_context, lambda k: 1000.0)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(plant)
    executor.add_node(driver)

    def holds() -> bool:
        answered = spin_until(executor, lambda: plant.forces_received >= plant.steps + 1, 10.0)
        steps = plant.steps
        return answered and not spin_until(executor, lambda: plant.steps > steps, 0.3)

    try:
        assert spin_until(executor, lambda: driver.pub.get_subscription_count() > 0, 10.0)
        plant.set_parameters([Parameter("paused", value=False)])
        assert spin_until(executor, lambda: plant.steps >= 50, 30.0)
        assert holds()
        assert plant.steps == 50 and len(driver.states) == 51  # t = 0.00 .. 0.50
        assert driver.states[-1].header.stamp.nanosec == 500_000_000
        plant.set_parameters([Parameter("pause_at", value=0.0)])  # 0: never; resumes
        assert spin_until(executor, lambda: plant.steps >= 80, 30.0)
        plant.set_parameters([Parameter("paused", value=True)])
        assert holds()
        held = plant.steps
        plant.set_parameters([Parameter("paused", value=False)])
        assert spin_until(executor, lambda: len(driver.states) >= held + 20, 30.0)
    finally:
        executor.shutdown()
        plant.destroy_node()
        driver.destroy_node()
    stamps = [stamp_ns(s.header.stamp) for s in driver.states]
    assert [b - a for a, b in zip(stamps, stamps[1:], strict=False)] == [10_000_000] * (
        len(stamps) - 1
    )


def test_nan_and_out_of_range_forces_are_not_applied(ros_context, spin_until):
    bad = {10: math.nan, 11: math.inf, 12: 1e9}
    states, _, counters = _run_lockstep(ros_context, spin_until, 60, lambda k: bad.get(k, 0.0))
    assert counters["rejected_non_finite_trolley"] == 2
    assert counters["rejected_out_of_range_trolley"] == 1
    # The last valid force (zero) was held: the crane never moved.
    assert max(abs(s.trolley_position) for s in states) < 1e-12
    assert all(math.isfinite(s.trolley_velocity) for s in states)


def test_invalid_parameters_are_refused_with_a_reason(ros_context):
    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("paused", value=True)])
    try:
        results = plant.set_parameters(
            [
                Parameter("crane.payload_mass", value=0.0),
                Parameter("crane.rope_min", value=80.0),
                Parameter("clock_mode", value="warp"),
            ]
        )
        assert [r.successful for r in results] == [False, False, False]
        assert "payload_mass" in results[0].reason
        assert "rope_min" in results[1].reason
        assert "warp" in results[2].reason
        ok = plant.set_parameters([Parameter("crane.payload_mass", value=20_000.0)])
        assert ok[0].successful
        assert plant.get_parameter("crane.payload_mass").value == pytest.approx(20_000.0)
    finally:
        plant.destroy_node()


def test_a_lockstep_plant_whose_drive_goes_silent_quick_stops_and_runs_on(ros_context, spin_until):
    # 20 kN for 3 s, then the drive answers no more. A timeout of 0.5 s, ten times the
    # 0.05 s this test had: under a loaded make test an answer of the steps before the
    # silence once took longer than 0.05 s, and those timeouts were counted too (6, not 3).
    states, _sway, counters = _run_lockstep(
        ros_context,
        spin_until,
        1800,
        force_of_step=lambda k: 20_000.0 if k < 300 else None,
        lockstep_timeout=0.5,
    )
    v = [s.trolley_velocity for s in states]
    assert v[299] > 0.5  # moving when the drive went silent
    # Three timed-out steps held the last force, then the drives' quick stop took over.
    assert counters["lockstep_timeouts"] == 3 and counters["drive_lost_events"] == 1
    stop_s = v[303] / 0.3  # the crane's trolley_max_accel ramp
    assert abs(v[303 + round(stop_s * 100) + 200]) < 0.05
    assert max(abs(x) for x in v[310:]) <= v[303] + 0.05  # never sped up


def test_clock_is_published_at_clock_rate_not_every_step(ros_context, spin_until):
    _states, _sway, counters = _run_lockstep(
        ros_context, spin_until, 200, publish_rate=100.0, clock_rate=10.0
    )
    clocks = counters["clocks"]
    assert len(clocks) >= 19
    assert all(b - a == 100_000_000 for a, b in zip(clocks, clocks[1:], strict=False))


def test_real_time_counts_the_steps_whose_force_missed_the_next_tick(ros_context, spin_until):
    # The drive answers the first 20 steps, then no more: every later tick is a late step.
    _states, _sway, counters = _run_lockstep(
        ros_context,
        spin_until,
        60,
        force_of_step=lambda k: 1_000.0 if k < 20 else None,
        clock_mode="real_time",
    )
    assert counters["forces_received"] == 20
    assert counters["late_steps"] >= 60 - 20 - 1
    assert counters["lockstep_timeouts"] == 0  # real time: no barrier waits


def test_the_plant_times_each_steps_loop_delay_and_reports_it(ros_context, spin_until):
    """State k published -> force k received, as /diagnostics reports it: a drive that takes
    4 ms to answer shows a 4-ms loop delay, not the 10-ms period between states."""
    _states, _sway, counters = _run_lockstep(
        ros_context, spin_until, 40, force_of_step=lambda k: 1_000.0, compute_s=0.004,
        clock_mode="real_time",
    )  # fmt: skip
    delay = counters["loop_delay"]
    assert delay.count >= 38  # every answered step (the last may still be in flight)
    median, p99 = float(counters["loop_delay_median_ms"]), float(counters["loop_delay_p99_ms"])
    assert 4.0 <= median < 9.0
    assert median <= p99 <= float(counters["loop_delay_max_ms"])
    assert counters["loop_delay_steps"] == delay.count


def test_a_force_that_comes_after_the_next_state_is_timed_too(ros_context, spin_until):
    """A late step's delay is the one the loop's p99 is about: a drive one step behind shows
    a delay of about one 10-ms period on every step, not no delay at all."""
    _states, _sway, counters = _run_lockstep(
        ros_context, spin_until, 40, force_of_step=lambda k: 1_000.0, lag_steps=1,
        clock_mode="real_time",
    )  # fmt: skip
    delay = counters["loop_delay"]
    assert delay.count >= 37  # every step but the last, still awaiting its answer
    assert 9.0 <= float(counters["loop_delay_median_ms"]) < 30.0
    assert counters["late_steps"] >= 37


def test_a_default_qos_subscriber_gets_the_current_state_not_old_ones(ros_context, spin_until):
    """What ``ros2 topic echo`` and a user's node do: ROS's default QoS (depth 10), or the
    publisher's own (the CLI copies it). The first state such a late subscriber gets is the
    plant's current step, not a replay of old ones (a TRANSIENT_LOCAL writer with its
    1000-deep history gave it states 10 s old)."""
    from rclpy.qos import DurabilityPolicy

    overrides = [Parameter("clock_mode", value="real_time"), Parameter("paused", value=False)]
    plant = PlantNode(context=ros_context, parameter_overrides=overrides)
    driver = Driver(ros_context, lambda k: 0.0)
    user = Node("echo", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (plant, driver, user):
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: plant.steps >= 150, 30.0)  # 1.5 s of history
        for topic in ("/crane/trolley_state", "/crane/sway_angle", "/clock"):
            [info] = user.get_publishers_info_by_topic(topic)
            assert info.qos_profile.durability == DurabilityPolicy.VOLATILE, topic
        # as `ros2 topic echo` subscribes: the publisher's reliability and durability
        [info] = user.get_publishers_info_by_topic("/crane/trolley_state")
        qos = QoSProfile(
            depth=10,
            reliability=info.qos_profile.reliability,
            durability=info.qos_profile.durability,
        )
        got: list[TrolleyState] = []
        sub = user.create_subscription(TrolleyState, "/crane/trolley_state", got.append, qos)
        assert spin_until(executor, lambda: sub.get_publisher_count() > 0, 10.0)
        matched_at_s = plant._plant.time
        assert spin_until(executor, lambda: len(got) > 0, 5.0)
        first_s = stamp_ns(got[0].header.stamp) / 1e9
        assert first_s >= matched_at_s - 0.01 - 1e-9  # within one period of "now"
    finally:
        executor.shutdown()
        for node in (plant, driver, user):
            node.destroy_node()
