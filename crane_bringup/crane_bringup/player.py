"""The scenario player: the operator and the dispatcher of a scripted crane cycle (a node).

Runs in the bringup process. It waits until the graph is connected, unpauses the plant, and
then answers every state step k (stamped t_k) with the operator's JoystickCommand stamped
t_k, taken from the scenario's timeline. Move goals and cancels due at step k are sent
through the MoveTo action first and, in lockstep, the joystick of step k is published only
once the server has answered them: the shaper and the trajectory node wait for that joystick
before they answer step k, so a goal always starts at the same step and a lockstep run
repeats exactly.

It also keeps what the summary needs (states, sway, forces, goal results) in memory.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from action_msgs.msg import GoalStatus
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.action import ActionClient
from rclpy.node import Node

from crane_bringup.graph import CONTROL_TOPICS, CONTROL_WRITERS
from crane_bringup.scenario import (
    CancelAction,
    JoystickAction,
    MoveAction,
    Scenario,
    TimelineCursor,
)
from crane_common.ros import ACTION_SERVICE_QOS, CONTROL_PUB_QOS, CONTROL_QOS, wall_timer
from crane_common.stamps import NS_PER_S, stamp_ns
from crane_interfaces.action import MoveTo
from crane_interfaces.msg import DriveForce, JoystickCommand, SwayAngle, TrolleyState

GOAL_RESPONSE_TIMEOUT_S = 2.0  # wall seconds before an unanswered goal is sent again


@dataclass
class RunLog:
    """What the summary is computed from; one row per state step, SI units."""

    t: list[float] = field(default_factory=list)
    trolley_position: list[float] = field(default_factory=list)
    trolley_velocity: list[float] = field(default_factory=list)
    gantry_position: list[float] = field(default_factory=list)
    gantry_velocity: list[float] = field(default_factory=list)
    rope_length: list[float] = field(default_factory=list)
    trolley_angle: dict[int, float] = field(default_factory=dict)  # by stamp ns
    gantry_angle: dict[int, float] = field(default_factory=dict)
    trolley_force: dict[int, float] = field(default_factory=dict)
    gantry_force: dict[int, float] = field(default_factory=dict)
    goals: list[dict[str, Any]] = field(default_factory=list)


class ScenarioPlayer(Node):
    def __init__(
        self,
        scenario: Scenario,
        lockstep: bool,
        namespace: str = "/crane",
        record: bool = False,
        operator: bool = True,
        **kwargs: Any,
    ) -> None:
        super().__init__("scenario_player", namespace=namespace, **kwargs)
        self.scenario = scenario
        self.lockstep = lockstep
        self.record = record
        # False in interactive mode: the joystick is someone else's (crane-teleop, a joy
        # node), and the player publishes none, not even a zero one.
        self.operator = operator
        self.log = RunLog()
        self.done = False
        self.started = False
        self.fault = False  # a node died: only answer steps, with the joystick released
        self._timeline = TimelineCursor(scenario)
        self._demand = JoystickAction(enable=False)
        self._goal_handle = None
        self._pending: list[Any] = []  # futures the joystick of this step waits for
        self._held_stamp: Time | None = None  # of the last state logged
        self._ahead_ns: int | None = None  # stamp of the next step's joystick, sent ahead
        self._period_ns = round(NS_PER_S / scenario.control_rate)
        self._joy_pub = (
            self.create_publisher(JoystickCommand, "joystick", CONTROL_PUB_QOS)
            if operator
            else None
        )
        self.create_subscription(TrolleyState, "trolley_state", self._on_state, CONTROL_QOS)
        # the summary judges the true sway (the sensor's reading may be held, late or lost)
        self.create_subscription(SwayAngle, "sway_angle_true", self._on_sway, CONTROL_QOS)
        self.create_subscription(DriveForce, "drive_force", self._on_force, CONTROL_QOS)
        self.move_client = ActionClient(
            self,
            MoveTo,
            "move_to",
            goal_service_qos_profile=ACTION_SERVICE_QOS,
            cancel_service_qos_profile=ACTION_SERVICE_QOS,
            result_service_qos_profile=ACTION_SERVICE_QOS,
        )
        self._plant_params = self.create_client(SetParameters, "plant/set_parameters")
        # The plant's own step counters (late steps), read from its /diagnostics status once
        # it is paused at the end (it reports at once on pausing).
        self._plant_status_name = f"{namespace.rstrip('/')}/plant"
        self.plant_counters: dict[str, str] | None = None
        # Per stage, each of its writers' count of DDS-matched readers ("matched <topic>"
        # on its /diagnostics status, sent at once when it changes).
        self._ns = namespace.rstrip("/")
        self.writer_matched: dict[str, dict[str, int]] = {}
        self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self._sent: dict[int, tuple[MoveTo.Goal, dict[str, Any], float]] = {}
        wall_timer(self, 0.5, self._resend_unanswered_goals)

    # --- start ------------------------------------------------------------------------
    def _unmatched_writers(self, ns: str) -> list[str]:
        """The graph's writers that DDS has not yet matched to every reader of the graph.

        The control topics are volatile: a message sent before the writer has matched a
        reader is lost to it (the reader side's own match can come first, so a reader that
        says it is matched is not enough). Each stage reports its writers' matched counts
        on /diagnostics; the readers are the graph's own nodes that the graph shows
        subscribed (a user's tool with an incompatible QoS never holds the start up).
        """
        ours = {*CONTROL_WRITERS.values(), "recorder", self.get_name()}
        missing = []
        for topic, writer in CONTROL_WRITERS.items():
            full = self.resolve_topic_name(topic)
            readers = sum(
                1
                for i in self.get_subscriptions_info_by_topic(full)
                if i.node_name in ours and i.node_namespace.rstrip("/") == ns
            )
            matched = self.writer_matched.get(writer, {}).get(full, 0)
            if matched < readers:
                missing.append(f"{writer}'s {topic} matched by DDS to {matched} of {readers}")
        return missing

    def missing_connections(self) -> list[str]:
        """What the graph still lacks before the scenario clock may start (empty: ready)."""
        ns = self.get_namespace().rstrip("/")
        missing = []
        for topic, who in CONTROL_WRITERS.items():
            full = self.resolve_topic_name(topic)
            if self.count_publishers(full) < 1:
                missing.append(f"{who} publishing {topic}")
        subscribers = {
            "trolley_state": {"shaper", "trajectory", "drive"},
            "sway_angle": {"trajectory", "drive"},
            "joystick": {"shaper", "trajectory"} if self.lockstep else {"shaper"},
            "drive_force": {"plant"},
            "shaper/velocity_reference": {"drive"},
            "trajectory/velocity_reference": {"drive"},
        }
        if self.record:
            for topic in (*CONTROL_TOPICS, *(["joystick"] if self._joy_pub else [])):
                subscribers.setdefault(topic, set()).add("recorder")
        missing += self._unmatched_writers(ns)
        for topic, nodes in subscribers.items():
            have = {i.node_name for i in self.get_subscriptions_info_by_topic(f"{ns}/{topic}")}
            missing += [f"{n} subscribed to {topic}" for n in sorted(nodes - have)]
        # The joystick's readers are volatile (COMMAND_QOS): a message sent before DDS has
        # matched a reader is lost to it, so wait for the match itself (counted by DDS,
        # not by the graph, which can show a reader a little earlier).
        matched = self._joy_pub.get_subscription_count() if self._joy_pub else 0
        if self._joy_pub and matched < len(subscribers["joystick"]):
            missing.append(
                f"joystick matched by DDS to {matched} of {len(subscribers['joystick'])} readers"
            )
        if not self.move_client.server_is_ready():
            missing.append("trajectory's move_to action server")
        if not self._plant_params.service_is_ready():
            missing.append("plant's parameter service")
        return missing

    def start(self) -> Any:
        """Unpause the plant: the scenario clock starts. Returns the service future."""
        self.started = True
        return self._set_plant_paused(False)

    def last_step_answered(self) -> bool:
        """Whether the drive's force for the last state step seen has come (the run's last
        step is then complete on every topic)."""
        held = self._held_stamp  # the stamp of the last state logged
        return held is not None and stamp_ns(held) in self.log.trolley_force

    def pause_plant(self) -> Any:
        self.plant_counters = None  # the counters of a paused plant are awaited afresh
        return self._set_plant_paused(True)

    def paused_plant_counters(self) -> dict[str, str] | None:
        """The paused plant's counters (its /diagnostics key values), once they came."""
        c = self.plant_counters
        return c if c is not None and c.get("paused") == "True" else None

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == self._plant_status_name:
                self.plant_counters = {kv.key: kv.value for kv in status.values}
            node = status.name.removeprefix(f"{self._ns}/")
            if node in CONTROL_WRITERS.values():
                self.writer_matched[node] = {
                    kv.key.removeprefix("matched "): int(kv.value)
                    for kv in status.values
                    if kv.key.startswith("matched ")
                }

    def _set_plant_paused(self, paused: bool) -> Any:
        value = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=paused)
        return self._set_plant_parameter("paused", value)

    def _set_plant_parameter(self, name: str, value: ParameterValue) -> Any:
        request = SetParameters.Request(parameters=[ParameterMsg(name=name, value=value)])
        return self._plant_params.call_async(request)

    # --- every step -------------------------------------------------------------------
    def _on_sway(self, msg: SwayAngle) -> None:
        k = stamp_ns(msg.header.stamp)
        self.log.trolley_angle[k] = msg.trolley_angle
        self.log.gantry_angle[k] = msg.gantry_angle

    def _on_force(self, msg: DriveForce) -> None:
        k = stamp_ns(msg.header.stamp)
        self.log.trolley_force[k] = msg.trolley
        self.log.gantry_force[k] = msg.gantry

    def _on_state(self, msg: TrolleyState) -> None:
        if self.done or not self.started:
            return
        t = stamp_ns(msg.header.stamp) / NS_PER_S
        if self.log.t and t <= self.log.t[-1]:
            return  # a step the plant sent again: it is logged once
        log = self.log
        log.t.append(t)
        log.trolley_position.append(msg.trolley_position)
        log.trolley_velocity.append(msg.trolley_velocity)
        log.gantry_position.append(msg.gantry_position)
        log.gantry_velocity.append(msg.gantry_velocity)
        log.rope_length.append(msg.rope_length)
        if t >= self.scenario.duration - 1e-9 and not self.fault:
            self.done = True
        stamp = stamp_ns(msg.header.stamp)
        self._held_stamp = msg.header.stamp
        if stamp == self._ahead_ns:
            self._publish_ahead(stamp)  # this step's joystick went out with the last step
            return
        if not self.fault:
            for action in self._timeline.due(t):
                self._dispatch(action, t)
        if self.lockstep and self._pending:
            self._release()  # publishes once every pending answer is in (now or later)
        else:
            self._publish_joystick()
            self._publish_ahead(stamp)

    def _publish_ahead(self, stamp: int) -> None:
        """In lockstep, publish the joystick of the next step now, unless a goal is due then.

        The shaper and the trajectory node then have it before the plant's next state, which
        takes the player off the ring's critical path (plant -> stages -> drive -> plant). A
        step with a goal or a cancel keeps the order above: its joystick only after the
        server's answer. Were the predicted stamp wrong (a control period that is not a
        whole number of the plant's steps), the step's own joystick still goes out when its
        state comes, and the stray one is dropped by the stages' barriers.
        """
        if not self.lockstep or self.fault or self.done:
            return
        nxt = stamp + self._period_ns
        t = nxt / NS_PER_S
        if any(not isinstance(a, JoystickAction) for a in self._timeline.peek(t)):
            return
        for action in self._timeline.due(t):
            if isinstance(action, JoystickAction):  # all are (peeked above)
                self._demand = action
        sec, nanosec = divmod(nxt, NS_PER_S)
        self._publish_joystick(Time(sec=sec, nanosec=nanosec))
        self._ahead_ns = nxt

    def _dispatch(self, action, t: float) -> None:
        if isinstance(action, JoystickAction):
            self._demand = action
        elif isinstance(action, MoveAction):
            goal = MoveTo.Goal(
                trolley_position=action.trolley_position,
                gantry_position=action.gantry_position,
                rope_length=action.rope_length,
            )
            record = {"t_sent": t, "goal": vars(action).copy(), "accepted": None}
            self.log.goals.append(record)
            self._pending.append(self._send_goal(goal, record))
        elif isinstance(action, CancelAction) and self._goal_handle is not None:
            future = self._goal_handle.cancel_goal_async()
            if self.lockstep:
                future.add_done_callback(lambda _f: self._release())
            self._pending.append(future)

    def _send_goal(self, goal: MoveTo.Goal, record: dict[str, Any]):
        future = self.move_client.send_goal_async(goal)
        future.add_done_callback(lambda f, record=record: self._on_goal_response(f, record))
        if self.lockstep:
            future.add_done_callback(lambda _f: self._release())
        self._sent[id(future)] = (goal, record, time.monotonic())
        return future

    def _resend_unanswered_goals(self) -> None:
        """Send again a goal whose response has not come within GOAL_RESPONSE_TIMEOUT_S.

        The graph can show the action server before DDS has matched its response writer to
        this client; a request sent in that gap is answered into the void.
        """
        now = time.monotonic()
        for i, future in enumerate(self._pending):
            sent = self._sent.get(id(future))
            if sent is None or future.done() or now - sent[2] < GOAL_RESPONSE_TIMEOUT_S:
                continue
            goal, record, _ = sent
            record["resent"] = record.get("resent", 0) + 1
            self.get_logger().warn("no response to a move goal; sending it again")
            del self._sent[id(future)]
            self._pending[i] = self._send_goal(goal, record)
        if not self.lockstep:  # nothing waits on them in real time
            self._pending = [f for f in self._pending if not f.done()]

    def _on_goal_response(self, future, record: dict[str, Any]) -> None:
        handle = future.result()
        record["accepted"] = bool(handle.accepted)
        if not handle.accepted:
            return
        self._goal_handle = handle
        handle.get_result_async().add_done_callback(
            lambda f, record=record: self._on_result(f, record)
        )

    def _on_result(self, future, record: dict[str, Any]) -> None:
        response = future.result()
        result = response.result
        record.update(
            status={
                GoalStatus.STATUS_SUCCEEDED: "succeeded",
                GoalStatus.STATUS_CANCELED: "canceled",
                GoalStatus.STATUS_ABORTED: "aborted",
            }.get(response.status, "unknown"),
            success=result.success,
            message=result.message,
            duration=result.duration,
            residual_sway=result.residual_sway,
        )

    def end_now(self) -> None:
        """End the run at the step seen last (interactive mode: the operator's Ctrl-C)."""
        self.done = True

    def enter_fault(self) -> None:
        """A node died: stop the scenario and keep answering steps while the crane stops.

        The operator lets go of the joystick (dead-man released), no more goals or cancels
        are sent (an answer from a dead server would never come), and the run goes on past
        the scenario's end until bringup has seen the crane come to rest (the plant's
        ``pause_at`` is lifted; a dead plant does not answer, and needs no answer).
        """
        self.fault = True
        self.done = False
        # the plant would hold at the scenario's end (pause_at) with the crane still moving
        never = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.0)
        self._set_plant_parameter("pause_at", never)
        self._demand = JoystickAction(trolley=0.0, gantry=0.0, hoist=0.0, enable=False)
        held = self.lockstep and bool(self._pending)
        self._pending.clear()
        self._sent.clear()
        if held:
            self._publish_joystick()  # the step held back for an answer is released

    def _release(self) -> None:
        held = self._held_stamp  # set: a step is pending only once its state has come
        if held is not None and self._pending and all(f.done() for f in self._pending):
            self._pending.clear()
            self._publish_joystick()
            self._publish_ahead(stamp_ns(held))

    def _publish_joystick(self, stamp=None) -> None:
        if self._joy_pub is None:
            return
        d = self._demand
        msg = JoystickCommand(trolley=d.trolley, gantry=d.gantry, hoist=d.hoist, enable=d.enable)
        msg.header.stamp = self._held_stamp if stamp is None else stamp
        self._joy_pub.publish(msg)
