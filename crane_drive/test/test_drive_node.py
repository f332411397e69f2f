"""drive_node in-process: lockstep answers, NaN rejection, parameter refusal."""

from __future__ import annotations

import math

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from crane_common.ros import CONTROL_QOS
from crane_common.stamps import ns_to_sec_nsec
from crane_drive.drive_node import DriveNode
from crane_interfaces.msg import (
    DriveForce,
    SwayAngle,
    TrolleyState,
    VelocityReference,
)

pytestmark = pytest.mark.integration


class Rig:
    def __init__(self, context, spin_until, **params) -> None:
        self.spin_until = spin_until
        params.setdefault("reference_writers", ["rig"])  # the rig stands in for both stages
        self.drive = DriveNode(
            context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]
        )
        self.node = Node("rig", namespace="crane", context=context)
        self.state_pub = self.node.create_publisher(TrolleyState, "trolley_state", CONTROL_QOS)
        self.sway_pub = self.node.create_publisher(SwayAngle, "sway_angle", CONTROL_QOS)
        self.ref_pubs = {
            name: self.node.create_publisher(
                VelocityReference, f"{name}/velocity_reference", CONTROL_QOS
            )
            for name in ("shaper", "trajectory")
        }
        self.forces: list[DriveForce] = []
        self.node.create_subscription(DriveForce, "drive_force", self.forces.append, CONTROL_QOS)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.drive)
        self.executor.add_node(self.node)
        pubs = [self.state_pub, self.sway_pub, *self.ref_pubs.values()]
        assert spin_until(
            self.executor,
            lambda: (
                all(p.get_subscription_count() for p in pubs)
                and self.drive._pub.get_subscription_count() > 0
            ),
        )

    def stamp(self, k: int):
        msg = TrolleyState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_sec_nsec(k * 10_000_000)
        return msg.header.stamp

    def state(self, k: int, velocity: float = 0.0) -> None:
        msg = TrolleyState(rope_length=10.0, trolley_velocity=velocity)
        msg.header.stamp = self.stamp(k)
        self.state_pub.publish(msg)

    def sway(self, k: int, angle: float = 0.0) -> None:
        msg = SwayAngle(trolley_angle=angle, status=SwayAngle.STATUS_FRESH)
        msg.header.stamp = self.stamp(k)
        self.sway_pub.publish(msg)

    def ref(self, name: str, k: int, velocity: float = 0.0, active: bool = False) -> None:
        msg = VelocityReference(trolley_velocity=velocity, source=name, active=active)
        msg.header.stamp = self.stamp(k)
        self.ref_pubs[name].publish(msg)

    def close(self) -> None:
        self.executor.shutdown()
        self.drive.destroy_node()
        self.node.destroy_node()


@pytest.fixture
def rig(ros_context, spin_until, closing):
    return lambda **params: closing(Rig(ros_context, spin_until, **params))


def test_lockstep_answers_each_step_once_both_references_are_in(rig):
    r = rig(lockstep=True, lockstep_timeout=30.0)
    for k in range(50):
        r.state(k)
        r.ref("shaper", k, velocity=0.1 * min(k, 10) / 10, active=True)
        r.sway(k)
        # Without the trajectory's answer the step is not complete: no force yet.
        for _ in range(20):
            r.executor.spin_once(timeout_sec=0.001)
        assert len(r.forces) == k
        r.ref("trajectory", k)
        assert r.spin_until(r.executor, lambda k=k: len(r.forces) == k + 1, 5.0)
        assert (r.forces[-1].header.stamp.sec, r.forces[-1].header.stamp.nanosec) == ns_to_sec_nsec(
            k * 10_000_000
        )
    # The operator's reference accelerates the trolley forward.
    assert r.forces[-1].trolley > 0.0
    assert r.drive.last_command.source.value == "shaper"


def test_nan_reference_is_rejected_and_counted(rig):
    r = rig()
    for k in range(30):
        r.ref("shaper", k, velocity=math.nan if k == 10 else 0.05, active=True)
        r.state(k)
        assert r.spin_until(r.executor, lambda k=k: len(r.forces) == k + 1, 5.0)
    assert r.drive.bridge.counters.rejected_nonfinite_shaper == 1
    assert all(math.isfinite(f.trolley) for f in r.forces)


def test_invalid_parameters_are_refused_with_a_reason(rig):
    r = rig()
    results = r.drive.set_parameters(
        [
            Parameter("drive_mode", value="torque"),
            Parameter("command_timeout", value=-1.0),
            Parameter("crane.trolley_mass", value=0.0),
        ]
    )
    assert [x.successful for x in results] == [False, False, False]
    assert "torque" in results[0].reason
    ok = r.drive.set_parameters([Parameter("command_timeout", value=0.5)])
    assert ok[0].successful
    assert r.drive.bridge.params.arbiter.command_timeout_s == pytest.approx(0.5)


def test_a_foreign_writer_on_a_reference_topic_is_refused_and_named(rig, ros_context):
    """An intruder on shaper/velocity_reference: every reference on that topic is refused
    (the stage's cannot be told from the intruder's), so the trolley is not driven; the
    intruder is named on /diagnostics. Once it is gone, the stage drives again."""
    from crane_common.ros import ERROR

    r = rig()
    intruder = Node("intruder", namespace="crane", context=ros_context)
    pub = intruder.create_publisher(VelocityReference, "shaper/velocity_reference", CONTROL_QOS)
    r.executor.add_node(intruder)
    try:
        assert r.spin_until(
            r.executor,
            lambda: (
                r.drive.foreign_publishers() == {"shaper/velocity_reference": ["/crane/intruder"]}
            ),
            5.0,
        )
        for k in range(30):
            msg = VelocityReference(trolley_velocity=1.0, source="shaper", active=True)
            msg.header.stamp = r.stamp(k)
            pub.publish(msg)
            r.ref("shaper", k, velocity=1.0, active=True)
            r.state(k)
            assert r.spin_until(r.executor, lambda k=k: len(r.forces) == k + 1, 5.0)
        assert max(abs(f.trolley) for f in r.forces) < 1e-6
        level, message, values = r.drive._report()
        assert level == ERROR
        assert "refused, foreign publishers: shaper/velocity_reference: /crane/intruder" in message
        assert values["refused_references"] >= 30
    finally:
        r.executor.remove_node(intruder)
        intruder.destroy_node()
    assert r.spin_until(r.executor, lambda: r.drive.foreign_publishers() == {}, 5.0)
    for k in range(30, 60):
        r.ref("shaper", k, velocity=1.0, active=True)
        r.state(k)
        assert r.spin_until(r.executor, lambda k=k: len(r.forces) == k + 1, 5.0)
    assert r.forces[-1].trolley > 1000.0  # [N]: accelerating towards 1 m/s


def test_the_stages_are_the_default_writers_and_the_list_is_read_only(rig, ros_context):
    """By default only /crane/shaper and /crane/trajectory may write references: the rig
    is foreign on both topics, a node named like the stage is not."""
    r = rig(reference_writers=["shaper", "trajectory"])
    stage = Node("shaper", namespace="crane", context=ros_context)
    try:
        stage.create_publisher(VelocityReference, "shaper/velocity_reference", CONTROL_QOS)
        r.executor.add_node(stage)
        assert r.spin_until(
            r.executor,
            lambda: (
                len(r.drive.get_publishers_info_by_topic("/crane/shaper/velocity_reference")) == 2
            ),
            5.0,
        )
        assert r.drive.foreign_publishers() == {
            "shaper/velocity_reference": ["/crane/rig"],
            "trajectory/velocity_reference": ["/crane/rig"],
        }
        result = r.drive.set_parameters([Parameter("reference_writers", value=["rig"])])[0]
        assert not result.successful
        assert "read-only" in result.reason
    finally:
        r.executor.remove_node(stage)
        stage.destroy_node()
