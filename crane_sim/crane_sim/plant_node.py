"""plant_node: the nonlinear crane plant as a ROS 2 node (a thin adapter on crane_sim.stage).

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

The loop delay, from publishing ``trolley_state`` k to receiving the ``drive_force`` that
answers it (the first one stamped k, late or not), is counted for every answered step
and reported on /diagnostics as ``loop_delay_median_ms``, ``loop_delay_p99_ms`` and
``loop_delay_max_ms`` since the plant started (:class:`crane_common.latency.DelayHistogram`):
what the crane's own loop sees, which a tool subscribing both topics cannot time without
its own wake-ups.

All of that is :class:`crane_sim.stage.PlantStage` (which the offline runner steps too); the
node holds the parameters, the topics and timers, the messages and markers, the logs and
/diagnostics.
"""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import Point
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import Marker, MarkerArray

from crane_common import crane as crane_desc
from crane_common.latency import DelayHistogram
from crane_common.ros import (
    CONTROL_PUB_QOS,
    CONTROL_QOS,
    WATCH_PERIOD_S,
    Diagnostics,
    ValidatedParameters,
    run,
    wall_now,
    wall_timer,
)
from crane_common.stamps import ns_to_sec_nsec, stamp_ns
from crane_interfaces.msg import DriveForce, SwayAngle, TrolleyState
from crane_sim.config import NODE_SPECS, build_params, initial_state, sim_specs
from crane_sim.messages import output_messages, true_sway_message
from crane_sim.model import CranePlant, PlantOutput
from crane_sim.stage import FREE_RUN_FACTOR as FREE_RUN_FACTOR  # re-exported
from crane_sim.stage import Force, PlantConfig, PlantStage, PlantStep

#: Steps whose send time is kept for a force to come (the loop delay): 0.25 s at 500 Hz
UNANSWERED_KEPT = 128


class PlantNode(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("plant", namespace="crane", **kwargs)
        self.stage: PlantStage  # made by the parameter gate's first commit (below)
        self._gate = ValidatedParameters(
            self, crane_desc.SPECS + sim_specs() + NODE_SPECS, self._build, self._commit
        )
        values = self._gate.values
        self._state_pub = self.create_publisher(TrolleyState, "trolley_state", CONTROL_PUB_QOS)
        self._sway_pub = self.create_publisher(SwayAngle, "sway_angle", CONTROL_PUB_QOS)
        self._true_pub = self.create_publisher(SwayAngle, "sway_angle_true", CONTROL_PUB_QOS)
        self._clock_pub = self.create_publisher(Clock, "/clock", CONTROL_PUB_QOS)
        self._marker_pub = self.create_publisher(MarkerArray, "markers", 1)
        self.create_subscription(DriveForce, "drive_force", self._on_force, CONTROL_QOS)
        self._step_messages: tuple = ()  # (sway, state, true sway) of the last step, to re-send
        self.loop_delay = DelayHistogram()  # trolley_state k published -> drive_force k in
        # stamp [ns] -> wall time [s] its state was sent, for the steps not answered yet: a
        # force that comes after the next state (a late step) is timed too
        self._unanswered: dict[int, float] = {}
        period = 1.0 / values["publish_rate"]
        self._rt_timer = wall_timer(self, period / values["real_time_factor"], self._on_rt_tick)
        self._lockstep_timer = wall_timer(self, WATCH_PERIOD_S, self._on_lockstep_watch)
        self._diagnostics = Diagnostics(self, self._report)

    # the stage's state, as tests and tools read it
    @property
    def _plant(self) -> CranePlant:
        return self.stage.plant

    @property
    def crane(self) -> crane_desc.CraneDescription:
        return self.stage.crane

    @property
    def steps(self) -> int:
        return self.stage.counters.steps

    @property
    def forces_received(self) -> int:
        return self.stage.counters.forces_received

    # --- parameters -------------------------------------------------------------------
    def _build(self, values: dict[str, Any]):
        params = build_params(values)
        crane = crane_desc.CraneDescription.from_parameters(values)
        stage: PlantStage | None = getattr(self, "stage", None)  # None: the first build
        if stage is not None and stage.started:
            # The integrator's state belongs to one set of physics: changing the crane under
            # a running simulation would make the recorded run mean nothing.
            if params != stage.plant.params:
                raise ValueError(
                    "crane and sim parameters are fixed once the simulation has started; "
                    "restart the plant to change them"
                )
            initial = tuple(f"initial.{k}" for k in initial_state(values))
            for name in ("publish_rate", "clock_mode", *initial):
                if values[name] != self._gate.values[name]:
                    raise ValueError(f"{name} cannot change once the simulation has started")
        return params, crane, PlantConfig.from_values(values), values

    def _commit(self, built) -> None:
        params, crane, config, values = built
        stage: PlantStage | None = getattr(self, "stage", None)
        plant = None
        if stage is None or not stage.started:
            plant = CranePlant(params, **initial_state(values))
        self._clock_every = max(1, round(values["publish_rate"] / values["clock_rate"]))
        self._frame = values["frame_id"]
        if hasattr(self, "_rt_timer"):
            self._rt_timer.timer_period_ns = round(
                1e9 * config.control_period_s / values["real_time_factor"]
            )
        if stage is None:
            assert plant is not None
            self.stage = PlantStage(plant, crane, config)
            return
        pausing = config.paused and not stage.config.paused
        steps = stage.configure(config, crane, plant, wall_now())
        if pausing and hasattr(self, "_diagnostics"):
            # The step counters as they are now, without waiting for the next period: this is
            # how bringup reads the late steps of a run it has just paused.
            self._diagnostics.publish()
        self._publish(steps)  # the step its force answered while holding

    # --- stepping ---------------------------------------------------------------------
    def _on_force(self, msg: DriveForce) -> None:
        now = wall_now()
        force = Force(msg.trolley, msg.gantry, msg.hoist_rate, stamp_ns(msg.header.stamp))
        sent = self._unanswered.pop(force.stamp_ns, None)
        if sent is not None:  # a repeated answer (to a re-send) is not a new delay
            self.loop_delay.add(now - sent)
        answer = self.stage.on_force(force, now)
        if answer.rejection:
            self.get_logger().warn(
                f"drive force rejected ({answer.rejection}); holding the last valid one",
                throttle_duration_sec=1.0,
            )
        self._publish(answer.steps)

    def _on_lockstep_watch(self) -> None:
        watch = self.stage.watch(wall_now(), WATCH_PERIOD_S)
        self._publish(watch.steps)
        if watch.resend:
            # Unanswered this long: a reader DDS had not matched yet may have missed it (the
            # control topics are volatile). The same messages again; a stage that answered
            # it already answers again with its own (crane_common.lockstep.AnswerCache).
            for publisher, msg in zip(
                (self._sway_pub, self._state_pub, self._true_pub), self._step_messages, strict=True
            ):
                publisher.publish(msg)

    def _on_rt_tick(self) -> None:
        self._publish(self.stage.tick(wall_now()))

    def _publish(self, steps: list[PlantStep]) -> None:
        for step in steps:
            self._log_events(step)
            self._publish_step(step)

    def _log_events(self, step: PlantStep) -> None:
        logger = self.get_logger()
        if step.timed_out:
            logger.warn(
                "no drive force for this step within lockstep_timeout; holding the last one",
                throttle_duration_sec=1.0,
            )
        if step.released:
            logger.info("drive force back: quick stop released")
        lost = step.drive_lost_at
        if lost is not None:
            logger.error(
                f"drive lost at t={lost.time:.3f} s: quick stop on the drives' own ramps "
                f"(trolley {lost.trolley_velocity:+.2f} m/s, "
                f"gantry {lost.gantry_velocity:+.2f} m/s)"
            )

    def _publish_step(self, step: PlantStep) -> None:
        out = step.output
        sec, nanosec = ns_to_sec_nsec(step.stamp_ns)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = sec, nanosec
        if step.number % self._clock_every == 0:
            self._clock_pub.publish(clock)
        state, sway = output_messages(out, clock.clock, self._frame)
        self._sway_pub.publish(sway)  # first: a real-time drive answers on the state
        # from the start of the state's publish: a reader may have it before publish returns
        self._unanswered[step.stamp_ns] = wall_now()
        if len(self._unanswered) > UNANSWERED_KEPT:
            del self._unanswered[next(iter(self._unanswered))]  # the oldest: never answered
        self._state_pub.publish(state)
        true_sway = true_sway_message(step.true_sway, clock.clock, self._frame)
        self._true_pub.publish(true_sway)
        self._step_messages = (sway, state, true_sway)
        if step.number % max(1, round(0.1 / self.stage.config.control_period_s)) == 0:
            self._marker_pub.publish(self._markers(out, clock.clock))
        if step.at_end:  # once per hold: nothing is published while holding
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
        return self.stage.counter_values()

    def _report(self):
        level, message, values = self.stage.report()
        delay = self.loop_delay
        for name, q in (("median", 0.5), ("p99", 0.99)):
            value = delay.quantile(q)
            values[f"loop_delay_{name}_ms"] = "" if value is None else f"{1e3 * value:.3f}"
        values["loop_delay_max_ms"] = f"{1e3 * delay.max_s:.3f}" if delay.count else ""
        values["loop_delay_steps"] = delay.count
        return level, message, values


def main(args: list[str] | None = None) -> None:
    run(PlantNode, args)


if __name__ == "__main__":
    main()
