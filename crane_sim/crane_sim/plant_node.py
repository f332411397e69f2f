"""plant_node: the nonlinear crane plant as a ROS 2 node (a thin adapter on crane_sim.model).

Subscribes ``drive_force``; publishes ``trolley_state``, ``sway_angle`` (as the sway sensor
reports it), ``sway_angle_true`` (the exact sway: ground truth for reports, never for
control), ``/clock`` and, at
10 Hz, ``markers`` (visualization_msgs/MarkerArray: trolley, rope, load) for RViz/Foxglove.

Clock modes (parameter ``clock_mode``):

* ``lockstep``: step k is published stamped t_k; the plant integrates to t_{k+1} only once
  the ``drive_force`` stamped t_k has arrived, so a graph runs as fast as it computes and
  repeats exactly. A force that does not come within ``lockstep_timeout`` [s, wall] is not
  waited for: the last valid force is held and the miss counted.
* ``real_time``: a wall timer steps the plant every 1/publish_rate / real_time_factor
  seconds with the latest valid force.

The drive is lost when no valid force has come for ``drive_timeout`` simulated seconds (real
time), or when the lockstep barrier has declared the force lost (three timeouts in a row).
The plant then does what the drives of a real crane do when their master goes silent: a
quick stop on their own ramps (:mod:`crane_sim.quick_stop`), never the last force held. In
lockstep the plant then steps on its own at ``FREE_RUN_FACTOR`` x real time so that the stop
plays out; a force for the current step resumes lockstep.

While ``paused`` is true nothing is stepped (bringup unpauses once the graph is connected);
in lockstep a force that answers the current step while paused is kept, and the step is taken
on unpause. With ``pause_at`` > 0 the plant also holds once it has published the step at that
simulated time, so a run ends on the same step whatever the wall clock does.
A NaN, infinite or out-of-range force is never applied: the last valid one is held and the
rejection counted and reported on /diagnostics.
"""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import Point
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import Marker, MarkerArray

from crane_common import crane as crane_desc
from crane_common.lockstep import RESEND_AFTER_S, StepBarrier
from crane_common.ros import (
    CONTROL_PUB_QOS,
    CONTROL_QOS,
    ERROR,
    OK,
    WARN,
    WATCH_PERIOD_S,
    Diagnostics,
    ValidatedParameters,
    run,
    wall_now,
    wall_timer,
)
from crane_common.stamps import ns_to_sec_nsec, seconds_to_ns, stamp_ns
from crane_interfaces.msg import DriveForce, SwayAngle, TrolleyState
from crane_sim.config import NODE_SPECS, build_params, force_rejection, initial_state, sim_specs
from crane_sim.messages import output_messages, true_sway_message
from crane_sim.model import CraneParams, CranePlant, PlantOutput
from crane_sim.quick_stop import AxisStop, QuickStop

# Simulated seconds per wall second while a lockstep plant steps without its drive.
FREE_RUN_FACTOR = 4.0


class PlantNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("plant", namespace="crane", **kwargs)
        # Both set by the parameter gate's first commit (in ValidatedParameters, below).
        self._plant: CranePlant
        self._params: CraneParams
        self.crane = crane_desc.CraneDescription()
        self.rejected: dict[str, int] = {}
        self.steps = 0
        self._force = DriveForce()  # last valid force: zero until the drive answers
        self._force_time: float | None = None  # sim time the last valid force came [s]
        self._quick_stop: QuickStop | None = None  # engaged while the drive is lost
        self.drive_lost_events = 0
        self.late_steps = 0  # real time: steps without a valid force by the next tick
        self.forces_received = 0  # valid or not
        self._held = False  # lockstep: the current step was answered while holding
        self._paused = True
        self._pause_at = 0.0
        self._gate = ValidatedParameters(
            self, crane_desc.SPECS + sim_specs() + NODE_SPECS, self._build, self._commit
        )
        values = self._gate.values
        self._barrier = StepBarrier({"force"}, values["lockstep_timeout"])
        self._state_pub = self.create_publisher(TrolleyState, "trolley_state", CONTROL_PUB_QOS)
        self._sway_pub = self.create_publisher(SwayAngle, "sway_angle", CONTROL_PUB_QOS)
        self._true_pub = self.create_publisher(SwayAngle, "sway_angle_true", CONTROL_PUB_QOS)
        self._clock_pub = self.create_publisher(Clock, "/clock", CONTROL_PUB_QOS)
        self._marker_pub = self.create_publisher(MarkerArray, "markers", 1)
        self.create_subscription(DriveForce, "drive_force", self._on_force, CONTROL_QOS)
        self._published_ns: int | None = None  # stamp of the step awaiting its force
        self._published_wall = 0.0  # when it was last sent [s, wall]
        self._step_messages: tuple = ()  # (sway, state, true sway) of that step, to re-send
        self._answered_ns: int | None = None  # the last step its force answered
        self.resent_steps = 0  # lockstep: steps sent again, unanswered for RESEND_AFTER_S
        self.repeated_forces = 0  # forces for a step already answered (answers to a re-send)
        period = 1.0 / values["publish_rate"]
        self._rt_timer = wall_timer(self, period / values["real_time_factor"], self._on_rt_tick)
        self._lockstep_timer = wall_timer(self, WATCH_PERIOD_S, self._on_lockstep_watch)
        self._diagnostics = Diagnostics(self, self._report)

    # --- parameters -------------------------------------------------------------------
    def _build(self, values: dict[str, Any]):
        params = build_params(values)
        crane = crane_desc.CraneDescription.from_parameters(values)
        plant: CranePlant | None = getattr(self, "_plant", None)  # None: the first build
        started = plant is not None and plant.steps > 0
        if started:
            # The integrator's state belongs to one set of physics: changing the crane under
            # a running simulation would make the recorded run mean nothing.
            if params != self._params:
                raise ValueError(
                    "crane and sim parameters are fixed once the simulation has started; "
                    "restart the plant to change them"
                )
            initial = tuple(f"initial.{k}" for k in initial_state(values))
            for name in ("publish_rate", "clock_mode", *initial):
                if values[name] != self._gate.values[name]:
                    raise ValueError(f"{name} cannot change once the simulation has started")
        return params, crane, values

    def _commit(self, built) -> None:
        params, crane, values = built
        self.crane = crane
        if getattr(self, "_plant", None) is None or self._plant.steps == 0:
            self._plant = CranePlant(params, **initial_state(values))
        self._params = params
        if hasattr(self, "_barrier"):
            self._barrier.timeout_s = values["lockstep_timeout"]
        was_holding = self._holding
        pausing = values["paused"] and not self._paused
        self._paused = values["paused"]
        self._pause_at = values["pause_at"]
        self._mode = values["clock_mode"]
        self._dt_control = 1.0 / values["publish_rate"]
        self._clock_every = max(1, round(values["publish_rate"] / values["clock_rate"]))
        self._drive_timeout = values["drive_timeout"]
        self._frame = values["frame_id"]
        if hasattr(self, "_rt_timer"):
            self._rt_timer.timer_period_ns = round(
                1e9 * self._dt_control / values["real_time_factor"]
            )
        if pausing and hasattr(self, "_diagnostics"):
            # The step counters as they are now, without waiting for the next period: this is
            # how bringup reads the late steps of a run it has just paused.
            self._diagnostics.publish()
        if was_holding and not self._holding and self._held:
            self._held = False
            self._advance_and_publish()  # the step its force answered while holding

    @property
    def _at_end(self) -> bool:
        """The step at pause_at is published (the plant's time is that of its last step)."""
        return 0.0 < self._pause_at <= self._plant.time + 1e-9

    @property
    def _holding(self) -> bool:
        """Not stepping: paused, or at pause_at."""
        return self._paused or self._at_end

    # --- stepping ---------------------------------------------------------------------
    def _on_force(self, msg: DriveForce) -> None:
        self.forces_received += 1
        reason = force_rejection(msg, self.crane)
        if reason:
            self.rejected[reason] = self.rejected.get(reason, 0) + 1
            self.get_logger().warn(
                f"drive force rejected ({reason}); holding the last valid one",
                throttle_duration_sec=1.0,
            )
        else:
            self._force = msg
            self._force_time = self._plant.time
        if self._mode != "lockstep":
            return
        stamp = stamp_ns(msg.header.stamp)
        if stamp == self._answered_ns:
            self.repeated_forces += 1  # the drive answered a re-sent step it had answered
            return
        if "force" in self._barrier.lost and stamp != self._published_ns:
            return  # a drive coming back answers an old step; lockstep resumes on the current
        # A rejected force still answers its step: the plant holds the last valid force.
        for _step in self._barrier.offer("force", stamp, msg, wall_now()):
            self._answered_ns = stamp
            if self._holding:
                self._held = True  # answered: taken when no longer holding
                continue
            self._advance_and_publish()

    def _on_lockstep_watch(self) -> None:
        if self._mode != "lockstep" or self._holding:
            return
        if self._published_ns is None:
            self._publish()  # first step after start or unpause
            return
        for _step in self._barrier.expire(wall_now()):
            self.get_logger().warn(
                "no drive force for this step within lockstep_timeout; holding the last one",
                throttle_duration_sec=1.0,
            )
            self._advance_and_publish()
        if "force" in self._barrier.lost:
            for _ in range(max(1, round(FREE_RUN_FACTOR * WATCH_PERIOD_S / self._dt_control))):
                self._advance_and_publish()
        elif wall_now() - self._published_wall >= RESEND_AFTER_S:
            # Unanswered this long: a reader DDS had not matched yet may have missed it (the
            # control topics are volatile). The same messages again; a stage that answered
            # it already answers again with its own (crane_common.lockstep.AnswerCache).
            for publisher, msg in zip(
                (self._sway_pub, self._state_pub, self._true_pub), self._step_messages, strict=True
            ):
                publisher.publish(msg)
            self.resent_steps += 1
            self._published_wall = wall_now()

    def _on_rt_tick(self) -> None:
        if self._mode == "real_time" and not self._holding:
            # A real-time step whose force has not come by the next tick missed its deadline
            # (the drive then applies the previous step's force for one more period).
            if self._published_ns is not None and self._force_time is not None:
                if stamp_ns(self._force.header.stamp) != self._published_ns:
                    self.late_steps += 1
            self._advance_and_publish()

    def _drive_lost(self) -> bool:
        if self._mode == "lockstep":
            return "force" in self._barrier.lost
        # Never answered yet is not lost: the crane is at rest until the drive first speaks.
        age = None if self._force_time is None else self._plant.time - self._force_time
        return age is not None and age > self._drive_timeout + 1e-9

    def _advance_and_publish(self) -> None:
        if self._drive_lost():
            out = self._plant.output()
            if self._quick_stop is None:
                self._quick_stop = self._engage_quick_stop(out)
            ft, fg, hr = self._quick_stop.command(
                out.time, out.trolley_velocity, out.gantry_velocity
            )
        else:
            if self._quick_stop is not None:
                self.get_logger().info("drive force back: quick stop released")
                self._quick_stop = None
            ft, fg, hr = self._force.trolley, self._force.gantry, self._force.hoist_rate
        self._plant.advance(ft, fg, hr, self._dt_control)
        self.steps += 1
        self._publish()

    def _engage_quick_stop(self, out: PlantOutput) -> QuickStop:
        self.drive_lost_events += 1
        self.get_logger().error(
            f"drive lost at t={out.time:.3f} s: quick stop on the drives' own ramps "
            f"(trolley {out.trolley_velocity:+.2f} m/s, gantry {out.gantry_velocity:+.2f} m/s)"
        )
        p, c = self._params, self.crane
        return QuickStop(
            trolley=AxisStop(
                p.trolley_mass + p.payload_mass, c.trolley_max_accel, c.trolley_max_force
            ),
            gantry=AxisStop(
                p.trolley_mass + p.gantry_mass + p.payload_mass,
                c.gantry_max_accel,
                c.gantry_max_force,
            ),
            hoist_deceleration=c.hoist_max_accel,
            t0=out.time,
            trolley_v0=out.trolley_velocity,
            gantry_v0=out.gantry_velocity,
            hoist_v0=out.rope_rate,
        )

    def _publish(self) -> None:
        out: PlantOutput = self._plant.output()
        ns = seconds_to_ns(out.time)
        sec, nanosec = ns_to_sec_nsec(ns)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = sec, nanosec
        if self.steps % self._clock_every == 0:
            self._clock_pub.publish(clock)
        state, sway = output_messages(out, clock.clock, self._frame)
        self._sway_pub.publish(sway)  # first: a real-time drive answers on the state
        self._state_pub.publish(state)
        true_sway = true_sway_message(self._plant.true_sway(), clock.clock, self._frame)
        self._true_pub.publish(true_sway)
        self._published_ns = ns
        self._published_wall = wall_now()
        self._step_messages = (sway, state, true_sway)
        if self._mode == "lockstep":
            self._barrier.open(ns, wall_now())
        if self.steps % max(1, round(0.1 / self._dt_control)) == 0:
            self._marker_pub.publish(self._markers(out, clock.clock))
        if self._at_end:  # once per hold: nothing is published while holding
            self.get_logger().info(f"holding at t={out.time:.3f} s (pause_at)")

    def _markers(self, out: PlantOutput, stamp) -> MarkerArray:
        height = self.crane.rope_max + 5.0  # suspension point above the rail level [m]
        top = Point(x=out.trolley_position, y=out.gantry_position, z=height)
        # Load position from the two plane angles: tan(a_x) = dx/(-dz), tan(a_y) = dy/(-dz).
        tx, ty = math.tan(out.trolley_angle), math.tan(out.gantry_angle)
        dz = out.rope_length / math.sqrt(1.0 + tx * tx + ty * ty)
        load = Point(x=top.x + dz * tx, y=top.y + dz * ty, z=height - dz)

        def marker(mid: int, kind: int, scale: float, rgb: tuple[float, float, float]) -> Marker:
            m = Marker(id=mid, type=kind, action=Marker.ADD, ns="crane")
            m.header.frame_id, m.header.stamp = self._frame, stamp
            m.scale.x = m.scale.y = m.scale.z = scale
            m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
            m.pose.orientation.w = 1.0
            return m

        trolley = marker(0, Marker.CUBE, 2.0, (0.9, 0.6, 0.1))
        trolley.pose.position = top
        rope = marker(1, Marker.LINE_STRIP, 0.1, (0.2, 0.2, 0.2))
        rope.points = [top, load]
        box = marker(2, Marker.CUBE, 2.5, (0.1, 0.4, 0.9))
        box.scale.x = 6.1  # a 20 ft container, 6.1 x 2.44 x 2.59 m
        box.scale.y, box.scale.z = 2.44, 2.59
        box.pose.position = load
        return MarkerArray(markers=[trolley, rope, box])

    # --- diagnostics ------------------------------------------------------------------
    def counters(self) -> dict[str, int]:
        c = self._barrier.counters
        return {
            "steps": self.steps,
            "lockstep_timeouts": c.timed_out,
            "late_forces": c.late,
            "drive_lost_events": self.drive_lost_events,
            "late_steps": self.late_steps,
            "forces_received": self.forces_received,
            "resent_steps": self.resent_steps,
            "repeated_forces": self.repeated_forces,
            **{f"rejected_{k}": v for k, v in sorted(self.rejected.items())},
        }

    def _report(self):
        values = {**self.counters(), "clock_mode": self._mode, "paused": self._paused}
        values["at_pause_at"] = self._at_end
        values["sim_time_s"] = f"{self._plant.time:.3f}"
        if self._quick_stop is not None:
            return ERROR, "drive lost: quick stop on the drives' own ramps", values
        if self.rejected:
            return WARN, "drive forces rejected (held the last valid one)", values
        if self._barrier.counters.timed_out:
            return WARN, "lockstep steps timed out waiting for the drive force", values
        state = "paused" if self._paused else "holding at pause_at" if self._at_end else "running"
        return OK, state, values


def main(args: list[str] | None = None) -> None:
    run(PlantNode, args)


if __name__ == "__main__":
    main()
