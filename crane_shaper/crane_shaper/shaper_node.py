"""shaper_node: shapes the operator's joystick demand into a sway-free velocity reference.

Subscribes ``joystick`` (crane_interfaces/JoystickCommand), ``/joy`` (sensor_msgs/Joy, mapped
by the ``joy.*`` parameters so a real joy node drives it) and ``trolley_state`` (rope length,
and the step to answer). Publishes ``shaper/velocity_reference`` once per state step, stamped
with that state's stamp. All the logic is :class:`crane_shaper.stage.ShaperStage`.

With ``lockstep`` true the answer to step k also waits for the JoystickCommand stamped t_k
(the scenario player's), so a lockstep run repeats exactly; a missing one is not waited for
past ``lockstep_timeout`` (the latest demand is used, and the miss counted).
"""

from __future__ import annotations

import time
from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import Joy

from crane_common import crane as crane_desc
from crane_common.lockstep import AnswerCache, StepBarrier
from crane_common.ros import (
    COMMAND_QOS,
    CONTROL_PUB_QOS,
    CONTROL_QOS,
    ERROR,
    OK,
    WARN,
    WATCH_PERIOD_S,
    Diagnostics,
    RecentIncrease,
    ValidatedParameters,
    WriterGuard,
    barrier_report,
    declare_trusted_nodes,
    run,
    wall_now,
    wall_timer,
)
from crane_common.stamps import NS_PER_S, stamp_ns
from crane_interfaces.msg import JoystickCommand, TrolleyState, VelocityReference
from crane_shaper.config import NODE_SPECS, build_config, map_joy
from crane_shaper.stage import Demand, ShaperConfig, ShaperStage


def _demand(msg: JoystickCommand) -> Demand:
    return Demand(msg.trolley, msg.gantry, msg.hoist, msg.enable)


REJECT_WARN_S = 5.0
# The nodes whose operator demands are taken, by default: the scenario player, crane-teleop
# (both in this namespace) and a joy node (`ros2 run joy joy_node`) on /joy.
OPERATOR_SOURCES = ("scenario_player", "teleop", "/joy_node")


class ShaperNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("shaper", namespace="crane", **kwargs)
        self.stage: ShaperStage  # made by the parameter gate's first commit (below)
        self._rope = crane_desc.CraneDescription().rope_min
        self._state_time_s = 0.0
        self._gate = ValidatedParameters(
            self, crane_desc.SPECS + NODE_SPECS, self._build, self._commit
        )
        values = self._gate.values
        self._lockstep = values["lockstep"]
        required = {"state", "joystick"} if self._lockstep else {"state"}
        self._barrier = StepBarrier(required, values["lockstep_timeout"])
        self._answers = AnswerCache()
        self._pub = self.create_publisher(
            VelocityReference, "shaper/velocity_reference", CONTROL_PUB_QOS
        )
        self.create_subscription(TrolleyState, "trolley_state", self._on_state, CONTROL_QOS)
        trusted = declare_trusted_nodes(
            self,
            "operator_sources",
            OPERATOR_SOURCES,
            "Nodes (relative names are in this namespace) whose joystick and /joy demands are "
            "taken. While any other node publishes on one of the two, every demand on it is "
            "refused (a zero demand: sway-free stop), named on /diagnostics.",
        )
        joystick = self.create_subscription(
            JoystickCommand, "joystick", self._on_joystick, COMMAND_QOS
        )
        joy = self.create_subscription(Joy, "/joy", self._on_joy, 10)
        self._joystick_guard = WriterGuard(self, joystick, trusted, max_writers=len(trusted))
        self._joy_guard = WriterGuard(self, joy, trusted, max_writers=len(trusted))
        wall_timer(self, WATCH_PERIOD_S, self._on_watch)
        # a rejected demand warns on /diagnostics for this long after the last one [s, wall]
        self._rejections = RecentIncrease(REJECT_WARN_S)
        self._operator_sources: list[str] = []  # nodes publishing joystick (seen at 1 Hz)
        Diagnostics(self, self._report)

    def _build(self, values: dict[str, Any]) -> ShaperConfig:
        config = build_config(values)
        if getattr(self, "stage", None) is not None:  # None: the first build
            # reconfigure validates everything first and raises before changing anything;
            # only a valid configuration is swapped in.
            self.stage.reconfigure(config, self._rope)
        return config

    def _commit(self, config: ShaperConfig) -> None:
        if getattr(self, "stage", None) is None:
            self.stage = ShaperStage(config, self._rope)

    def _now_s(self) -> float:
        # The time base of the stage is the stamps of the states it answers (simulated time
        # in simulation), so the joystick timeout means the same in lockstep and real time.
        return self._state_time_s

    def _take(self, demand: Demand | str) -> None:
        reason: str | None
        if isinstance(demand, str):
            reason = demand
            self.stage.reject(reason, self._now_s())
        else:
            reason = self.stage.command(demand, self._now_s())
        if reason:
            self.get_logger().warn(
                f"joystick demand rejected ({reason}); demand set to zero (sway-free stop)",
                throttle_duration_sec=1.0,
            )

    def _take_guarded(self, guard: WriterGuard, demand: Demand | str) -> None:
        self._take(demand if guard.accepts() else "foreign_publisher")

    def _on_joystick(self, msg: JoystickCommand) -> None:
        if not self._lockstep:
            self._take_guarded(self._joystick_guard, _demand(msg))
        self._answer(self._barrier.offer("joystick", stamp_ns(msg.header.stamp), msg, wall_now()))

    def _check_operator_sources(self) -> list[str]:
        """The nodes publishing ``joystick``; warns once each time there are two or more.

        Two operator sources on one topic (the scenario player's joystick and a
        crane-teleop, or a second teleop) fight: the newest message wins, so neither drives
        the crane as meant. This rclpy's MessageInfo names no publisher (and the events
        executor fails on message-info callbacks), so the graph is what tells them apart.
        """
        names = self._joystick_guard.publishers  # as the guard last read the graph
        if len(names) > 1 and names != self._operator_sources:
            self.get_logger().warn(
                f"{len(names)} operator sources publish joystick: {', '.join(names)}; the "
                "newest message wins, so neither drives the crane as meant"
            )
        self._operator_sources = names
        return names

    def _on_joy(self, msg: Joy) -> None:
        self._take_guarded(self._joy_guard, map_joy(msg, self._gate.values))

    def _on_state(self, msg: TrolleyState) -> None:
        stamp = stamp_ns(msg.header.stamp)
        if self._lockstep and self._answers.answered(stamp):
            self._answers.resend(stamp)  # the plant sent this step again
            return
        self._answer(self._barrier.offer("state", stamp, msg, wall_now()))

    def _on_watch(self) -> None:
        now = wall_now()
        self._joystick_guard.watch(now)
        self._joy_guard.watch(now)
        self._answer(self._barrier.expire(now))

    def _answer(self, steps) -> None:
        for step in steps:
            state: TrolleyState = step.inputs["state"]
            self._rope = state.rope_length
            self._state_time_s = step.stamp_ns / NS_PER_S
            joy = step.inputs.get("joystick")
            if self._lockstep and joy is not None and stamp_ns(joy.header.stamp) == step.stamp_ns:
                # In lockstep a step takes its own joystick, not the newest one: the player
                # sends the next step's joystick ahead, and it may come before this step's
                # state (taking it on arrival made a run differ from the last). A step that
                # timed out holds the demand taken last (and the joystick timeout runs).
                self._take_guarded(self._joystick_guard, _demand(joy))
            ref = self.stage.step(step.stamp_ns / NS_PER_S, state.rope_length)
            # stamped with the state's own stamp: the answer matches its step exactly
            msg = ref.to_msg("shaper", state.header.stamp, state.header.frame_id)
            self._pub.publish(msg)
            self._answers.store(step.stamp_ns, (self._pub, msg))

    def _report(self):
        c = self.stage.counters
        lockstep, lost = barrier_report(self._barrier)
        values = {
            "kind": self.stage.config.kind,
            "accepted": c.accepted,
            "timeouts": c.timeouts,
            **lockstep,
            "answers_resent": self._answers.resent,
            **{f"rejected_{k}": v for k, v in sorted(c.rejected.items())},
        }
        sources = self._check_operator_sources()
        values["joystick_publishers"] = ",".join(sources)
        refused = "; ".join(
            r for r in (self._joystick_guard.report(), self._joy_guard.report()) if r
        )
        values["foreign_publishers"] = refused
        values["refused_demands"] = self._joystick_guard.refused + self._joy_guard.refused
        if refused:
            return ERROR, f"operator demands refused, foreign publishers: {refused}", values
        if lost:
            return WARN, lost, values
        if len(sources) > 1:
            warning = f"{len(sources)} operator sources on joystick: {', '.join(sources)}"
            return WARN, warning, values
        if self._rejections.update(sum(c.rejected.values()), time.monotonic()):
            return WARN, "joystick demands rejected (set to zero: sway-free stop)", values
        return OK, "shaping", values


def main(args: list[str] | None = None) -> None:
    run(ShaperNode, args)


if __name__ == "__main__":
    main()
