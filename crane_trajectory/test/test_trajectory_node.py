"""trajectory_node in-process, closed over the crane_sim plant: accept, feedback, result,
rejection reasons, cancel, replacement."""

from __future__ import annotations

import math

import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from crane_common.ros import ACTION_SERVICE_QOS, CONTROL_QOS
from crane_common.stamps import ns_to_sec_nsec, seconds_to_ns
from crane_interfaces.action import MoveTo
from crane_interfaces.msg import SwayAngle, TrolleyState, VelocityReference
from crane_sim.model import CraneParams, CranePlant
from crane_trajectory.trajectory_node import TrajectoryNode

pytestmark = pytest.mark.integration

DT = 0.01
M, m = 25_000.0, 30_000.0


class Rig:
    """The node, and a test node playing plant + stiff speed loop from the node's references.

    The plant is crane_sim's, driven by F = (M+m) a_ref + K (v_ref - v): a stiff speed loop,
    so what arrives is what the trajectory node planned.
    """

    def __init__(self, context, spin_until, **params) -> None:
        self.spin_until = spin_until
        self.node_under_test = TrajectoryNode(
            context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]
        )
        self.rig = Node("rig", namespace="crane", context=context)
        self.state_pub = self.rig.create_publisher(TrolleyState, "trolley_state", CONTROL_QOS)
        self.sway_pub = self.rig.create_publisher(SwayAngle, "sway_angle", CONTROL_QOS)
        self.refs: list[VelocityReference] = []
        self.rig.create_subscription(
            VelocityReference, "trajectory/velocity_reference", self.refs.append, CONTROL_QOS
        )
        self.client = ActionClient(
            self.rig,
            MoveTo,
            "move_to",
            goal_service_qos_profile=ACTION_SERVICE_QOS,
            cancel_service_qos_profile=ACTION_SERVICE_QOS,
            result_service_qos_profile=ACTION_SERVICE_QOS,
        )
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node_under_test)
        self.executor.add_node(self.rig)
        self.plant = CranePlant(CraneParams())
        self.out = self.plant.output()
        assert spin_until(
            self.executor,
            lambda: (
                self.client.server_is_ready()
                and self.state_pub.get_subscription_count() > 0
                and self.sway_pub.get_subscription_count() > 0
            ),
        )

    def step(self) -> VelocityReference:
        out = self.out
        stamp = TrolleyState().header.stamp
        stamp.sec, stamp.nanosec = ns_to_sec_nsec(seconds_to_ns(out.time))
        st = TrolleyState(
            trolley_position=out.trolley_position,
            trolley_velocity=out.trolley_velocity,
            gantry_position=out.gantry_position,
            gantry_velocity=out.gantry_velocity,
            rope_length=out.rope_length,
            rope_rate=out.rope_rate,
        )
        sw = SwayAngle(trolley_angle=out.trolley_angle, gantry_angle=out.gantry_angle)
        st.header.stamp = sw.header.stamp = stamp
        want = len(self.refs) + 1
        self.state_pub.publish(st)
        self.sway_pub.publish(sw)
        assert self.spin_until(self.executor, lambda: len(self.refs) >= want, 5.0)
        ref = self.refs[-1]
        force = (M + m) * ref.trolley_acceleration + (M + m) * 20.0 * (
            ref.trolley_velocity - out.trolley_velocity
        )
        self.out = self.plant.advance(force, 0.0, ref.rope_rate, DT)
        return ref

    def send(self, feedback=None, **goal):
        g = MoveTo.Goal(**goal)  # as `ros2 action send_goal` builds it: left out = keep
        future = self.client.send_goal_async(g, feedback_callback=feedback)
        assert self.spin_until(self.executor, future.done, 5.0)
        handle = future.result()
        assert handle.accepted
        return handle

    def run_until(self, future, max_steps: int) -> None:
        for _ in range(max_steps):
            if future.done():
                return
            self.step()
        assert self.spin_until(self.executor, future.done, 5.0)

    def close(self) -> None:
        self.client.destroy()
        self.executor.shutdown()
        self.node_under_test.destroy_node()
        self.rig.destroy_node()


@pytest.fixture
def rig(ros_context, spin_until, closing):
    return lambda **params: closing(Rig(ros_context, spin_until, **params))


def test_move_arrives_sway_free_with_feedback_and_result(rig):
    r = rig(settle_time=3.0)
    feedback = []
    rope = r.out.rope_length
    # the natural goal: only the trolley given, the gantry and the rope left out (kept)
    handle = r.send(feedback=feedback.append, trolley_position=20.0)
    result_future = handle.get_result_async()
    for _ in range(100):
        r.step()
    # EXECUTING while it moves (the execute callback itself runs only at the end)
    [server_handle] = r.node_under_test._handles.values()
    assert server_handle.status == GoalStatus.STATUS_EXECUTING
    assert r.spin_until(r.executor, lambda: handle.status == GoalStatus.STATUS_EXECUTING, 5.0)
    r.run_until(result_future, 6000)
    assert handle.status == GoalStatus.STATUS_SUCCEEDED
    result = result_future.result().result
    assert result.success, result.message
    assert abs(r.out.trolley_position - 20.0) < 0.01
    assert r.out.rope_length == pytest.approx(rope, abs=1e-9)
    assert r.out.gantry_position == pytest.approx(0.0, abs=1e-9)
    assert result.residual_sway < 1e-3
    assert 10.0 < result.duration < 40.0
    assert any(refs.active for refs in r.refs) and not r.refs[-1].active
    progress = [f.feedback.progress for f in feedback]
    assert progress and progress == sorted(progress) and progress[-1] == pytest.approx(1.0)


@pytest.mark.parametrize(
    "goal, reason",
    [
        ({"trolley_position": 80.0}, "trolley_position = 80 m is outside the limits"),
        ({"rope_length": 0.5}, "rope_length = 0.5 m is outside the limits"),
        ({"trolley_position": math.inf}, "is not finite"),
        ({}, "no target"),
        ({"trolley_position": math.nan, "rope_length": math.nan}, "no target"),
        ({"trolley_position": 1e300}, "trolley_position = 1e+300 m is outside the limits"),
    ],
)
def test_bad_goals_end_at_once_with_the_reason(rig, goal, reason):
    r = rig()
    handle = r.send(**goal)
    future = handle.get_result_async()
    r.run_until(future, 5)
    result = future.result()
    assert not result.result.success
    assert reason in result.result.message
    assert result.status == 6  # GoalStatus.STATUS_ABORTED


def test_cancel_stops_sway_free(rig):
    r = rig(settle_time=3.0)
    handle = r.send(trolley_position=30.0)
    result_future = handle.get_result_async()
    for _ in range(1200):  # 12 s: moving at speed
        r.step()
    assert abs(r.out.trolley_velocity) > 1.0
    cancel = handle.cancel_goal_async()
    assert r.spin_until(r.executor, cancel.done, 5.0)
    r.run_until(result_future, 6000)
    result = result_future.result()
    assert result.status == 5  # GoalStatus.STATUS_CANCELED
    assert "stopped sway-free" in result.result.message
    assert abs(r.out.trolley_velocity) < 1e-3
    assert r.out.trolley_position < 30.0 - 0.5  # it stopped short of the target
    assert result.result.residual_sway < 1e-3


def test_cancel_storm_and_goal_replacement_stay_sway_free(rig):
    r = rig(settle_time=2.0)
    first = r.send(trolley_position=30.0)
    first_result = first.get_result_async()
    for _ in range(700):
        r.step()
    # A new goal replaces the running one: the first ends as aborted, "replaced".
    second = r.send(trolley_position=10.0)
    second_result = second.get_result_async()
    r.run_until(first_result, 50)
    assert first_result.result().status == 6
    assert "replaced" in first_result.result().result.message
    for _ in range(300):
        r.step()
    # A storm of cancels for the running goal, and for the one already gone.
    storm = [second.cancel_goal_async() for _ in range(25)]
    storm += [first.cancel_goal_async() for _ in range(5)]
    ok = r.spin_until(r.executor, lambda: all(f.done() for f in storm), 10.0)
    assert ok, f"{sum(f.done() for f in storm)} of {len(storm)} cancels answered"
    r.run_until(second_result, 6000)
    result = second_result.result()
    assert result.status == 5, result.result.message  # canceled
    assert abs(r.out.trolley_velocity) < 1e-3
    assert result.result.residual_sway < 2e-3
    # The node is still serving: the next goal runs normally.
    third = r.send(trolley_position=r.out.trolley_position + 2.0)
    third_result = third.get_result_async()
    r.run_until(third_result, 3000)
    assert third_result.result().result.success
