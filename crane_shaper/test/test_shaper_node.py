"""shaper_node in-process: Joy mapping, timeout stop, NaN rejection, live kind change."""

from __future__ import annotations

import math

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Joy

from crane_common.ros import CONTROL_QOS
from crane_common.stamps import ns_to_sec_nsec
from crane_interfaces.msg import JoystickCommand, TrolleyState, VelocityReference
from crane_shaper.shaper_node import ShaperNode

pytestmark = pytest.mark.integration

DT = 0.01
A_MAX, V_MAX = 0.3, 2.0


class Rig:
    """The shaper node plus a test node that plays the plant (states) and the operator."""

    def __init__(self, context, spin_until, **params) -> None:
        self.spin_until = spin_until
        # the rig is the operator (as the scenario player is in a run), the teleop a second one
        params.setdefault("operator_sources", ["rig", "teleop"])
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.shaper = ShaperNode(context=context, parameter_overrides=overrides)
        self.node = Node("rig", namespace="crane", context=context)
        self.state_pub = self.node.create_publisher(TrolleyState, "trolley_state", CONTROL_QOS)
        self.joy_pub = self.node.create_publisher(Joy, "/joy", 10)
        self.cmd_pub = self.node.create_publisher(JoystickCommand, "joystick", CONTROL_QOS)
        self.refs: list[VelocityReference] = []
        self.node.create_subscription(
            VelocityReference, "shaper/velocity_reference", self.refs.append, CONTROL_QOS
        )
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.shaper)
        self.executor.add_node(self.node)
        self.k = 0
        assert spin_until(
            self.executor,
            lambda: (
                self.state_pub.get_subscription_count() > 0
                and self.cmd_pub.get_subscription_count() > 0
                and self.joy_pub.get_subscription_count() > 0
                and len(self.node.get_publishers_info_by_topic("/crane/shaper/velocity_reference"))
                > 0
            ),
        )

    def stamp(self):
        msg = TrolleyState(rope_length=10.0)
        msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_sec_nsec(self.k * 10_000_000)
        return msg.header.stamp

    def command(self, trolley=0.0, enable=True, **axes) -> None:
        msg = JoystickCommand(trolley=trolley, enable=enable, **axes)
        msg.header.stamp = self.stamp()
        counters = self.shaper.stage.counters

        def taken() -> int:
            return counters.accepted + sum(counters.rejected.values())

        before = taken()
        self.cmd_pub.publish(msg)
        assert self.spin_until(self.executor, lambda: taken() > before, 5.0)

    def steps(self, n: int) -> list[VelocityReference]:
        start = len(self.refs)
        for _ in range(n):
            msg = TrolleyState(rope_length=10.0)
            msg.header.stamp = self.stamp()
            self.state_pub.publish(msg)
            want = len(self.refs) + 1
            assert self.spin_until(self.executor, lambda want=want: len(self.refs) >= want, 5.0)
            self.k += 1
        return self.refs[start:]

    def close(self) -> None:
        self.executor.shutdown()
        self.shaper.destroy_node()
        self.node.destroy_node()


@pytest.fixture
def rig(ros_context, spin_until, closing):
    return lambda **params: closing(Rig(ros_context, spin_until, **params))


def _max_step(refs) -> float:
    v = [r.trolley_velocity for r in refs]
    return max(abs(b - a) for a, b in zip(v, v[1:], strict=False))


def test_joystick_drives_a_shaped_ramp_to_full_speed(rig):
    r = rig(**{"shaper.kind": "zv"}, joystick_timeout=30.0)
    r.command(trolley=1.0)
    refs = r.steps(1000)
    assert refs[-1].trolley_velocity == pytest.approx(V_MAX, rel=1e-9)
    assert refs[-1].active and refs[-1].source == "shaper"
    # Never faster than the acceleration limit allows (ZV splits the ramp in two halves).
    assert _max_step(refs) <= A_MAX * DT * (1 + 1e-9)
    # The feed-forward is the slope of the reference.
    k = 300
    slope = (refs[k + 1].trolley_velocity - refs[k].trolley_velocity) / DT
    assert refs[k].trolley_acceleration == pytest.approx(slope, rel=1e-6, abs=1e-9)


def test_joy_mapping_axis_sign_and_deadman(rig):
    r = rig(
        **{"joy.axis_trolley": 3, "joy.sign_trolley": -1.0, "joy.deadman_button": 2},
        joystick_timeout=30.0,
    )
    joy = Joy(axes=[0.0, 0.0, 0.0, 0.5, 0.0], buttons=[0, 0, 1])
    r.joy_pub.publish(joy)
    counters = r.shaper.stage.counters
    assert r.spin_until(r.executor, lambda: counters.accepted == 1, 5.0)
    refs = r.steps(1200)
    assert refs[-1].trolley_velocity == pytest.approx(-0.5 * V_MAX, rel=1e-9)
    # Releasing the dead-man stops the crane through the shaper.
    r.joy_pub.publish(Joy(axes=[0.0, 0.0, 0.0, 0.5, 0.0], buttons=[0, 0, 0]))
    assert r.spin_until(r.executor, lambda: counters.accepted == 2, 5.0)
    refs = r.steps(1200)
    assert refs[-1].trolley_velocity == pytest.approx(0.0, abs=1e-12)
    assert _max_step(refs) <= A_MAX * DT * (1 + 1e-9)
    # Too few axes for the mapping: rejected as malformed, not an index error.
    r.joy_pub.publish(Joy(axes=[0.1], buttons=[1, 1, 1]))
    assert r.spin_until(r.executor, lambda: counters.rejected.get("malformed_joy") == 1, 5.0)


def test_no_joystick_for_the_timeout_stops_sway_free(rig):
    r = rig(joystick_timeout=0.5)
    moving = []
    for _ in range(80):  # a joystick that sends every 0.2 s, for 16 s
        r.command(trolley=1.0)
        moving += r.steps(20)
    assert moving[-1].trolley_velocity == pytest.approx(V_MAX)
    stopping = r.steps(1500)  # no joystick message any more
    assert stopping[-1].trolley_velocity == pytest.approx(0.0, abs=1e-12)
    assert not stopping[-1].active
    assert _max_step(moving[-1:] + stopping) <= A_MAX * DT * (1 + 1e-9)
    assert r.shaper.stage.counters.timeouts == 1


def test_nan_and_out_of_range_demands_are_rejected_and_counted(rig):
    r = rig(joystick_timeout=30.0)
    r.command(trolley=0.5)
    r.steps(600)
    for bad in (math.nan, math.inf, 1e9, -1.5):
        r.command(trolley=bad)
    refs = r.steps(1500)
    rejected = r.shaper.stage.counters.rejected
    assert rejected == {"non_finite_trolley": 2, "out_of_range_trolley": 2}
    # Rejected means zero demand: a sway-free stop, never a jump and never a NaN.
    assert all(math.isfinite(x.trolley_velocity) for x in refs)
    assert refs[-1].trolley_velocity == pytest.approx(0.0, abs=1e-12)
    assert _max_step(refs) <= A_MAX * DT * (1 + 1e-9)


def test_a_rejected_demand_warns_on_diagnostics_and_the_warning_clears(rig):
    from crane_common.ros import OK, WARN

    r = rig(joystick_timeout=30.0)
    r.shaper._rejections.window_s = 0.3  # the node's 5 s, shortened for the test
    r.command(trolley=0.5)
    assert r.shaper._report()[0] == OK
    r.command(trolley=math.nan)
    level, message, values = r.shaper._report()
    assert level == WARN and "rejected" in message
    assert values["rejected_non_finite_trolley"] == 1
    # no new rejection: OK again once the window has passed, the count kept
    assert r.spin_until(r.executor, lambda: r.shaper._report()[0] == OK, 5.0)
    assert r.shaper._report()[2]["rejected_non_finite_trolley"] == 1


def test_live_kind_change_never_jumps_and_bad_kind_is_refused(rig):
    r = rig(**{"shaper.kind": "zvd"}, joystick_timeout=30.0)
    r.command(trolley=1.0)
    before = r.steps(250)  # mid-ramp
    [result] = r.shaper.set_parameters([Parameter("shaper.kind", value="zv")])
    assert result.successful
    after = r.steps(800)
    assert r.shaper.stage.config.kind == "zv"
    # Superposition of the old and new shaper: the rate may reach twice the limit during
    # the overlap, never a step.
    assert _max_step(before[-1:] + after) <= 2 * A_MAX * DT * (1 + 1e-9)
    assert after[-1].trolley_velocity == pytest.approx(V_MAX)
    [bad] = r.shaper.set_parameters([Parameter("shaper.kind", value="zz")])
    assert not bad.successful and "zz" in bad.reason
    assert r.shaper.stage.config.kind == "zv"


def test_in_lockstep_a_step_takes_its_own_joystick_even_if_the_next_came_first(rig):
    r = rig(**{"shaper.kind": "none"}, lockstep=True, joystick_timeout=30.0)
    # The scenario player sends step k+1's joystick ahead: it may come before state k.
    for k, demand in ((0, 0.0), (1, 1.0)):
        msg = JoystickCommand(trolley=demand, enable=True)
        msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_sec_nsec(k * 10_000_000)
        r.cmd_pub.publish(msg)
    latest = r.shaper._barrier.latest  # both in (one publisher, reliable: in order)
    assert r.spin_until(r.executor, lambda: latest.get("joystick", JoystickCommand()).trolley, 5.0)
    [first] = r.steps(1)
    # step 0's demand, not step 1's (the output is the value at the start of the period and
    # the rate over it)
    assert first.trolley_velocity == 0.0 and first.trolley_acceleration == 0.0
    [second] = r.steps(1)
    assert second.trolley_acceleration == pytest.approx(A_MAX)  # step 1 takes its own


def test_in_lockstep_a_repeated_step_gets_the_same_answer_again(rig):
    """The plant sends a step again when it stays unanswered (a reader may have missed it):
    the shaper answers a repeat of its last step with the very reference it sent, and does
    not step its shaper again (which would change the run)."""
    r = rig(**{"shaper.kind": "zv"}, lockstep=True, joystick_timeout=30.0)
    for k in range(3):
        msg = JoystickCommand(trolley=1.0, enable=True)
        msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_sec_nsec(k * 10_000_000)
        r.cmd_pub.publish(msg)
    answered = r.steps(2)  # steps 0 and 1
    r.k -= 1  # step 1 again
    [again] = r.steps(1)
    assert again == answered[-1]  # the same message, stamp and values
    assert r.shaper._answers.resent == 1
    [third] = r.steps(1)  # step 2: new, shaped on from step 1 (not from a second step 1)
    assert third.header.stamp.nanosec == 20_000_000
    assert third.trolley_velocity == pytest.approx(
        answered[-1].trolley_velocity + answered[-1].trolley_acceleration * DT
    )


def test_a_default_qos_publisher_drives_the_shaper(rig):
    """What ``ros2 topic pub /crane/joystick ...`` and joystick bridges make: reliable,
    volatile, depth 10. It matched nothing while the subscription was TRANSIENT_LOCAL."""
    r = rig(joystick_timeout=30.0)
    pub = r.node.create_publisher(JoystickCommand, "joystick", 10)
    assert r.spin_until(r.executor, lambda: pub.get_subscription_count() > 0, 5.0)
    counters = r.shaper.stage.counters
    before = counters.accepted
    msg = JoystickCommand(trolley=0.5, enable=True)
    msg.header.stamp = r.stamp()
    pub.publish(msg)
    assert r.spin_until(r.executor, lambda: counters.accepted > before, 5.0)
    v = [ref.trolley_velocity for ref in r.steps(300)]  # 3 s into the shaped ramp to 1 m/s
    assert 0.1 < v[-1] < 0.5 * V_MAX
    assert all(b >= a - 1e-12 for a, b in zip(v, v[1:], strict=False))


def test_two_operator_sources_on_joystick_are_named_on_diagnostics(rig, ros_context):
    """The scenario player and a crane-teleop both on joystick: the newest message wins."""
    from crane_common.ros import OK, WARN

    r = rig(joystick_timeout=30.0)
    assert r.shaper._report()[:2] == (OK, "shaping")  # one source: the rig
    teleop = Node("teleop", namespace="crane", context=ros_context)
    try:
        teleop.create_publisher(JoystickCommand, "joystick", 10)
        r.executor.add_node(teleop)
        assert r.spin_until(r.executor, lambda: r.shaper._report()[0] == WARN, 5.0)
        level, message, values = r.shaper._report()
        assert message == "2 operator sources on joystick: /crane/rig, /crane/teleop"
        assert values["joystick_publishers"] == "/crane/rig,/crane/teleop"
    finally:
        r.executor.remove_node(teleop)
        teleop.destroy_node()
    assert r.spin_until(r.executor, lambda: r.shaper._report()[0] == OK, 5.0)


def test_a_foreign_joystick_publisher_is_refused_and_named(rig, ros_context):
    """An intruder publishing full demands on joystick: every demand on the topic is refused
    (a zero demand), so the trolley is not driven, and the intruder is named. Once it is
    gone, the rig's demand drives again."""
    from crane_common.ros import ERROR

    r = rig(joystick_timeout=30.0)
    intruder = Node("intruder", namespace="crane", context=ros_context)
    pub = intruder.create_publisher(JoystickCommand, "joystick", 10)
    r.executor.add_node(intruder)
    try:
        assert r.spin_until(r.executor, lambda: r.shaper._report()[0] == ERROR, 5.0)
        for _ in range(20):
            msg = JoystickCommand(trolley=1.0, enable=True)
            msg.header.stamp = r.stamp()
            pub.publish(msg)
            r.command(trolley=1.0)
            r.steps(5)
        assert max(abs(ref.trolley_velocity) for ref in r.refs) < 1e-12
        level, message, values = r.shaper._report()
        assert (
            message
            == "operator demands refused, foreign publishers: /crane/joystick: /crane/intruder"
        )
        assert values["refused_demands"] >= 20
        assert r.shaper.stage.counters.rejected["foreign_publisher"] >= 20
    finally:
        r.executor.remove_node(intruder)
        intruder.destroy_node()
    assert r.spin_until(r.executor, lambda: r.shaper._report()[0] != ERROR, 5.0)
    r.command(trolley=1.0)
    assert r.steps(50)[-1].trolley_velocity > 0.01
