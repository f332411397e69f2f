"""crane-bringup --interactive driven by crane-teleop's own key handling and publisher."""

from __future__ import annotations

import curses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# Whole graphs as processes (four to six each): under pytest-xdist they run one at a time on
# one worker (the group), as two at once on two cores missed bringup's connect timeout.
pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("process-graphs")]

BIN = Path(sys.executable).parent
MAX_SPEED = 1.0  # the scenario's crane.trolley_max_speed [m/s]

SCENARIO = """\
name: yard
description: an empty speed-mode crane for the operator (interactive test)
duration: 60.0
drive_mode: speed
shaper: {kind: zvd}
params:  # a short rope (sway period 2.2 s) and a brisk trolley: each ramp takes about 4.5 s
  crane.trolley_max_speed: 1.0
  crane.trolley_max_accel: 0.4  # the load's lean while accelerating: a / g = 0.04 rad
  crane.rope_min: 1.0
initial: {trolley_position: -15.0, rope_length: 1.2}
timeline:
  - {t: 0.0, joystick: {trolley: 1.0, enable: true}}   # ignored by --interactive
"""


def _start_session(tmp_path: Path, *extra: str) -> subprocess.Popen:
    """crane-bringup --interactive on SCENARIO, in its own process group as a terminal's
    job is."""
    scenario = tmp_path / "yard.yaml"
    scenario.write_text(SCENARIO)
    return subprocess.Popen(
        [str(BIN / "crane-bringup"), str(scenario), "--interactive", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ.copy(),
        start_new_session=True,
    )


def _ctrl_c(proc: subprocess.Popen) -> str:
    """Ctrl-C to the session's process group; its output once it has ended with exit 0."""
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, out + err
    return out


def test_the_teleop_drives_an_interactive_session_and_stops_it_sway_free(
    tmp_path, ros_context, spin_until
):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from crane_bringup.teleop import JoystickSender, TeleopState, on_key
    from crane_common.ros import CONTROL_QOS
    from crane_interfaces.msg import SwayAngle, TrolleyState

    summary = tmp_path / "s.json"
    proc = _start_session(tmp_path, "--json", str(summary))
    node = Node("teleop", namespace="/crane", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    sender = JoystickSender(node)
    seen: dict[str, float] = {"v": 0.0, "x": 0.0, "sway": 0.0, "t": 0.0}

    def on_state(m: TrolleyState) -> None:
        seen.update(v=m.trolley_velocity, x=m.trolley_position, t=m.header.stamp.sec)

    def on_sway(m: SwayAngle) -> None:
        seen["sway"] = abs(m.trolley_angle)

    node.create_subscription(TrolleyState, "trolley_state", on_state, CONTROL_QOS)
    node.create_subscription(SwayAngle, "sway_angle_true", on_sway, CONTROL_QOS)
    state = TeleopState()

    def press(*keys: int) -> None:
        nonlocal state
        for key in keys:
            state = on_key(state, key, step=0.25)
        sender.send(state)

    def hold(predicate, timeout_s: float) -> bool:
        """Spin, re-sending the held demand at the teleop's 20 Hz, until predicate()."""
        deadline = time.monotonic() + timeout_s
        last = 0.0
        while not predicate():
            if time.monotonic() > deadline:
                return False
            if time.monotonic() - last > 0.05:
                sender.send(state)
                last = time.monotonic()
            executor.spin_once(timeout_sec=0.01)
        return True

    try:
        assert spin_until(executor, lambda: sender.publisher.get_subscription_count() >= 1, 60.0)
        assert hold(lambda: seen["t"] > 0.0, 30.0), "the plant never ran"
        # nothing scripted: the scenario's full-speed joystick at t = 0 is not played
        assert abs(seen["v"]) < 1e-6 and seen["sway"] < 1e-9
        press(ord(" "), *[curses.KEY_RIGHT] * 4)  # dead-man, full right
        assert hold(lambda: seen["v"] > 0.99 * MAX_SPEED, 20.0), seen
        press(ord("0"))  # the key let go: demands to zero, the dead-man still held
        assert hold(lambda: abs(seen["v"]) < 1e-3, 20.0), seen
        assert hold(lambda: True, 0.5)
        assert seen["sway"] < 0.01, seen  # the shaped stop leaves (next to) no sway
        stopped_at = seen["x"]
        press(curses.KEY_LEFT, curses.KEY_LEFT)  # half speed back
        assert hold(lambda: seen["v"] < -0.4 * MAX_SPEED, 20.0), seen
        press(ord(" "))  # dead-man released: the shaper stops the crane
        assert not state.enable
        assert hold(lambda: abs(seen["v"]) < 1e-3, 20.0), seen
        assert seen["x"] < stopped_at
        out = _ctrl_c(proc)  # Ctrl-C ends the session
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        node.destroy_node()
    assert "interactive" in out and "whole run" in out
    run = json.loads(summary.read_text())["yard"]
    assert run["metrics"]["run"]["peak_sway_rad"] < 0.05
    assert run["timing"]["late_steps"] is not None


def test_a_foreign_process_cannot_move_a_running_crane_and_is_named(
    tmp_path, ros_context, spin_until
):
    """This test's process publishes full joystick demands and moving velocity references
    into a running (interactive, real-time) graph as /crane/intruder: the trolley stays at
    rest, and the shaper and the drive name the intruder at ERROR on /diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from crane_common.ros import COMMAND_QOS, CONTROL_QOS, ERROR
    from crane_interfaces.msg import JoystickCommand, TrolleyState, VelocityReference

    proc = _start_session(tmp_path)
    node = Node("intruder", namespace="/crane", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    joystick = node.create_publisher(JoystickCommand, "joystick", COMMAND_QOS)
    references = {
        name: node.create_publisher(VelocityReference, f"{name}/velocity_reference", CONTROL_QOS)
        for name in ("shaper", "trajectory")
    }
    seen: dict[str, object] = {"state": None, "max_v": 0.0}
    status: dict[str, tuple[int, str]] = {}

    def on_state(m: TrolleyState) -> None:
        seen["state"] = m
        seen["max_v"] = max(float(seen["max_v"]), abs(m.trolley_velocity))

    def on_diagnostics(m: DiagnosticArray) -> None:
        for s in m.status:
            status[s.name] = (s.level[0], s.message)

    node.create_subscription(TrolleyState, "trolley_state", on_state, CONTROL_QOS)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 50)

    def intrude() -> None:
        state = seen["state"]
        if state is None:
            return
        joystick.publish(JoystickCommand(trolley=1.0, enable=True, header=state.header))
        for name, pub in references.items():
            pub.publish(
                VelocityReference(
                    trolley_velocity=1.0,
                    trolley_acceleration=0.5,
                    source=name,
                    active=True,
                    header=state.header,  # fresh: the plant's own newest stamp
                )
            )

    def named(name: str) -> bool:
        level, message = status.get(f"/crane/{name}", (0, ""))
        return level == ERROR[0] and "/crane/intruder" in message

    try:
        assert spin_until(executor, lambda: seen["state"] is not None, 60.0), "no plant"
        node.create_timer(0.01, intrude)
        assert spin_until(executor, lambda: named("drive") and named("shaper"), 20.0), status
        t0 = seen["state"].header.stamp.sec
        assert spin_until(executor, lambda: seen["state"].header.stamp.sec >= t0 + 3, 20.0)
        assert float(seen["max_v"]) < 1e-6, seen  # 3 s of full demands: not moved
        _ctrl_c(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        node.destroy_node()
