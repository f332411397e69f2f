"""A joystick flood of NaN, infinities, 1e9 and malformed Joy messages: nothing reaches the
drive, and the counts are on /diagnostics. The shaper and drive nodes run in-process with a
rig that plays the plant (crane_sim's core) and the flooder."""

from __future__ import annotations

import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Joy

from crane_common.ros import CONTROL_QOS
from crane_common.stamps import ns_to_sec_nsec, seconds_to_ns
from crane_drive.drive_node import DriveNode
from crane_interfaces.msg import (
    DriveForce,
    JoystickCommand,
    TrolleyState,
    VelocityReference,
)
from crane_shaper.shaper_node import ShaperNode
from crane_sim.messages import output_messages
from crane_sim.model import CraneParams, CranePlant

pytestmark = pytest.mark.integration

BAD = [math.nan, math.inf, -math.inf, 1e9, -2.0]


def test_flood_of_bad_demands_never_reaches_the_drive(ros_context, spin_until):
    # the rig plays the operator and the trajectory stage
    shaper = ShaperNode(
        context=ros_context,
        parameter_overrides=[
            Parameter("joystick_timeout", value=30.0),
            Parameter("operator_sources", value=["rig"]),
        ],
    )
    drive = DriveNode(
        context=ros_context,
        parameter_overrides=[Parameter("reference_writers", value=["shaper", "rig"])],
    )
    rig = Node("rig", namespace="crane", context=ros_context)
    state_pub = rig.create_publisher(TrolleyState, "trolley_state", CONTROL_QOS)
    traj_pub = rig.create_publisher(VelocityReference, "trajectory/velocity_reference", CONTROL_QOS)
    joy_cmd = rig.create_publisher(JoystickCommand, "joystick", CONTROL_QOS)
    joy = rig.create_publisher(Joy, "/joy", 10)
    forces: list[DriveForce] = []
    refs: list[VelocityReference] = []
    diagnostics: dict[str, dict[str, str]] = {}
    rig.create_subscription(DriveForce, "drive_force", forces.append, CONTROL_QOS)
    rig.create_subscription(
        VelocityReference, "shaper/velocity_reference", refs.append, CONTROL_QOS
    )

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            diagnostics[status.name] = {kv.key: kv.value for kv in status.values}

    rig.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (shaper, drive, rig):
        executor.add_node(n)
    plant = CranePlant(CraneParams())
    try:
        assert spin_until(
            executor,
            lambda: (
                all(p.get_subscription_count() for p in (state_pub, traj_pub, joy_cmd, joy))
                and len(rig.get_publishers_info_by_topic("/crane/drive_force")) > 0
            ),
        )
        for k in range(400):
            out = plant.output()
            stamp = TrolleyState().header.stamp
            stamp.sec, stamp.nanosec = ns_to_sec_nsec(seconds_to_ns(out.time))
            # The flood: every step a bad JoystickCommand and a malformed Joy.
            bad = JoystickCommand(
                trolley=BAD[k % len(BAD)], gantry=BAD[(k + 1) % len(BAD)], hoist=0.0, enable=True
            )
            bad.header.stamp = stamp
            joy_cmd.publish(bad)
            joy.publish(Joy(axes=[math.nan], buttons=[1]))
            state, _ = output_messages(out, stamp, "crane")
            idle = VelocityReference(source="trajectory")
            idle.header.stamp = stamp
            state_pub.publish(state)
            traj_pub.publish(idle)
            want = k + 1
            assert spin_until(executor, lambda want=want: len(forces) >= want, 5.0)
            f = forces[-1]
            plant.advance(f.trolley, f.gantry, f.hoist_rate, 0.01)

        # Diagnostics come once a second (wall): wait for one that has seen the flood.
        def counted() -> bool:
            s = diagnostics.get("/crane/shaper", {})
            return int(s.get("rejected_non_finite_trolley", 0)) > 100

        assert spin_until(executor, counted, 10.0)
    finally:
        executor.shutdown()
        for n in (shaper, drive, rig):
            n.destroy_node()
    assert all(math.isfinite(f.trolley) and math.isfinite(f.gantry) for f in forces)
    # Every demand was refused, so the reference never moved and the crane stayed put.
    assert max(abs(r.trolley_velocity) + abs(r.gantry_velocity) for r in refs) == 0.0
    assert abs(plant.output().trolley_position) < 1e-9
    shaper_diag = diagnostics["/crane/shaper"]
    for reason in ("non_finite_trolley", "out_of_range_trolley", "malformed_joy"):
        assert int(shaper_diag.get(f"rejected_{reason}", 0)) > 0, (reason, shaper_diag)
    assert int(shaper_diag.get("accepted", 0)) == 0
