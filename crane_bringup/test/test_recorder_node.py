"""The recorder in-process: its writers reported, a re-sent lockstep step recorded once."""

from __future__ import annotations

from pathlib import Path

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from crane_bringup.bag import read_messages
from crane_bringup.recorder_node import Recorder
from crane_common.ros import COMMAND_QOS, CONTROL_PUB_QOS
from crane_common.stamps import ns_to_sec_nsec, stamp_ns
from crane_interfaces.msg import JoystickCommand, TrolleyState

pytestmark = pytest.mark.integration


def _state(k: int, position: float) -> TrolleyState:
    msg = TrolleyState(trolley_position=position, rope_length=10.0)
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_sec_nsec(k * 10_000_000)
    return msg


def test_the_recorder_reports_its_matches_and_records_a_resent_step_once(
    ros_context, spin_until, tmp_path: Path
):
    recorder = Recorder(tmp_path / "bag", "/crane", 1.0, context=ros_context)
    plant = Node("plant", namespace="crane", context=ros_context)
    states = plant.create_publisher(TrolleyState, "trolley_state", CONTROL_PUB_QOS)
    joystick = plant.create_publisher(JoystickCommand, "joystick", COMMAND_QOS)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(plant)
    try:
        # What bringup waits for before it starts the clock: the writers' own match.
        assert spin_until(
            executor,
            lambda: states.get_subscription_count() >= 1 and joystick.get_subscription_count() >= 1,
            10.0,
        )
        _level, _message, values = recorder._report()
        assert values["writers /crane/trolley_state"] == 1
        assert values["writers /crane/drive_force"] == 0  # nobody publishes it here
        for msg in (_state(0, 0.0), _state(1, 0.5), _state(1, 0.5), _state(2, 1.0)):
            states.publish(msg)  # step 1 twice: the plant re-sent it
        # Two equal joystick commands are two commands (not re-sent steps): both kept.
        for _ in range(2):
            joystick.publish(JoystickCommand(trolley=0.2, enable=True))
        topic = "/crane/trolley_state"
        assert spin_until(
            executor,
            lambda: (
                recorder.counts[topic] + recorder.repeats >= 4
                and recorder.counts["/crane/joystick"] >= 2
            ),
            10.0,
        )
        assert recorder.counts[topic] == 3 and recorder.repeats == 1
        recorder.diagnostics.publish()  # its own status, which it hears too
        assert spin_until(executor, lambda: recorder.own_statuses >= 1, 10.0)
    finally:
        executor.shutdown()
        recorder.bag.close()
        recorder.destroy_node()
        plant.destroy_node()
    recorded = [m for m in read_messages(tmp_path / "bag") if m.topic == "/crane/trolley_state"]
    assert [stamp_ns(m.msg.header.stamp) for m in recorded] == [0, 10_000_000, 20_000_000]
    assert [m.msg.trolley_position for m in recorded] == pytest.approx([0.0, 0.5, 1.0])
    # Its own status on /diagnostics (it hears itself) is not part of the bag.
    own = [
        m
        for m in read_messages(tmp_path / "bag")
        if m.topic == "/diagnostics" and any(s.name == "/crane/recorder" for s in m.msg.status)
    ]
    assert own == []
