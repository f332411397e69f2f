"""crane_interfaces: every message and the action, in process and across processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from msg_samples import (
    MESSAGE_TYPES,
    as_dict,
    filled,
    move_to_feedback,
    move_to_goal,
    move_to_result,
)
from rclpy.serialization import deserialize_message, serialize_message

from crane_interfaces.action import MoveTo

PROCS = Path(__file__).parent / "procs"
VENV_PYTHON = Path(sys.executable)


@pytest.mark.parametrize("name", sorted(MESSAGE_TYPES))
def test_message_round_trips_through_cdr(name):
    kind = MESSAGE_TYPES[name]
    sent = filled(kind, seed=2)
    received = deserialize_message(serialize_message(sent), kind)
    assert as_dict(received) == as_dict(sent)
    # The sample must not be the default message, or the comparison proves nothing.
    assert as_dict(sent) != as_dict(kind())


@pytest.mark.parametrize("part", [MoveTo.Goal, MoveTo.Result, MoveTo.Feedback])
def test_action_parts_round_trip_through_cdr(part):
    sent = filled(part, seed=2)
    assert as_dict(deserialize_message(serialize_message(sent), part)) == as_dict(sent)


def test_every_message_starts_with_a_header():
    for name, kind in MESSAGE_TYPES.items():
        first = next(iter(kind.get_fields_and_field_types().items()))
        assert first == ("header", "std_msgs/Header"), name


def test_contract_fields_exist():
    """The field names of docs/design.md §4, which users' tools depend on."""
    expected = {
        "JoystickCommand": {"trolley", "gantry", "hoist", "enable"},
        "TrolleyState": {
            "trolley_position",
            "trolley_velocity",
            "trolley_acceleration",
            "gantry_position",
            "gantry_velocity",
            "gantry_acceleration",
            "rope_length",
            "rope_rate",
        },
        "SwayAngle": {
            "trolley_angle",
            "trolley_rate",
            "gantry_angle",
            "gantry_rate",
            "status",
            "age",
        },
        "DriveForce": {"trolley", "gantry", "hoist_rate"},
        "VelocityReference": {
            "trolley_velocity",
            "trolley_acceleration",
            "gantry_velocity",
            "gantry_acceleration",
            "rope_rate",
            "source",
            "active",
        },
    }
    for name, fields in expected.items():
        assert set(MESSAGE_TYPES[name].get_fields_and_field_types()) == fields | {"header"}
    assert set(MoveTo.Goal.get_fields_and_field_types()) == {
        "trolley_position",
        "gantry_position",
        "rope_length",
    }
    assert set(MoveTo.Result.get_fields_and_field_types()) == {
        "success",
        "message",
        "duration",
        "residual_sway",
    }
    assert set(MoveTo.Feedback.get_fields_and_field_types()) == {
        "progress",
        "trolley_position",
        "trolley_angle",
    }


def test_import_works_with_an_empty_environment():
    """No sourcing, no AMENT_PREFIX_PATH: the venv alone makes the messages importable."""
    code = (
        "from crane_interfaces.msg import TrolleyState; "
        "from crane_interfaces.action import MoveTo; "
        "print(TrolleyState().rope_length, MoveTo.Goal().rope_length)"
    )
    out = subprocess.run(
        ["env", "-i", "PATH=/usr/bin:/bin", str(VENV_PYTHON), "-c", code],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["0.0", "1e+308"]  # the goal's "keep this axis" default


def _start(script: str) -> subprocess.Popen:
    return subprocess.Popen(
        [str(VENV_PYTHON), str(PROCS / script)],
        env=os.environ.copy(),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _stop(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out


@pytest.mark.integration
def test_every_message_crosses_processes(ros_context, spin_until):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    node = Node("iface_test_subscriber", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received: dict[str, object] = {}
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    for name, kind in MESSAGE_TYPES.items():
        node.create_subscription(
            kind, f"/iface_test/{name}", lambda msg, name=name: received.setdefault(name, msg), qos
        )
    proc = _start("sample_publisher.py")
    try:
        got_all = spin_until(executor, lambda: len(received) == len(MESSAGE_TYPES), 30.0)
    finally:
        log = _stop(proc)
        executor.shutdown()
        node.destroy_node()
    assert got_all, f"received only {sorted(received)}; publisher said:\n{log}"
    for name, kind in MESSAGE_TYPES.items():
        assert as_dict(received[name]) == as_dict(filled(kind, seed=7)), name


@pytest.mark.integration
def test_action_round_trip_across_processes(ros_context, spin_until):
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    node = Node("iface_test_action_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    client = ActionClient(node, MoveTo, "/iface_test/move_to")
    feedback = []
    proc = _start("move_to_server.py")
    try:
        assert spin_until(executor, client.server_is_ready, 30.0), "server never appeared"
        # The graph can show the server before DDS has matched its response writer to this
        # client; a goal sent in that gap gets no response, so it is sent again.
        for _attempt in range(5):
            send = client.send_goal_async(move_to_goal(), feedback_callback=feedback.append)
            if spin_until(executor, send.done, 2.0):
                break
        assert send.done(), "no goal response after 5 attempts"
        handle = send.result()
        assert handle.accepted
        result_future = handle.get_result_async()
        assert spin_until(executor, result_future.done, 10.0)
        result = result_future.result().result
    finally:
        log = _stop(proc)
        client.destroy()
        executor.shutdown()
        node.destroy_node()
    assert result.message == "goal matched", log
    expected = as_dict(move_to_result())
    got = as_dict(result)
    expected.pop("message"), got.pop("message")
    assert got == expected
    assert feedback, "no feedback arrived"
    assert as_dict(feedback[0].feedback) == as_dict(move_to_feedback())
