"""crane-offline: run a scenario through the very same cores, without a ROS graph.

    crane-offline [SCENARIO] [--record DIR] [--params FILE] [--shaper KIND] [--duration S]
                  [--sway-control MODE] [--namespace NS] [--no-compare] [--json FILE]

Each control step k does in one loop what the lockstep graph does across processes: the
plant's output at t_k, the scenario's actions due at t_k (joystick, goals, cancels), the
shaper stage, the trajectory stage, the drive bridge, and the plant integrated to t_{k+1}
with the force of step k, through the plant node's own stage (``crane_sim.stage``, in its
offline clock mode: the node's force check, drive-loss path and step). The cores are
configured from the same params files, resolved as the nodes resolve them, and the bag
holds the same topics with the same stamps, so ``crane-bag report`` reads either and the
metrics agree with a live lockstep run.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from crane_bringup import graph, paths
from crane_bringup.bag import CRANE_TOPICS, BagWriter, full_topic
from crane_bringup.bringup import add_run_arguments, scenario_from_args
from crane_bringup.metrics import RunArrays, format_goal, format_summary, run_metrics, to_json
from crane_bringup.scenario import (
    CancelAction,
    JoystickAction,
    MoveAction,
    Scenario,
    ScenarioError,
    TimelineCursor,
    dump,
)
from crane_common.stamps import NS_PER_S


def _stamp(msg, ns: int):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.header.frame_id = "crane"
    return msg


def run_offline(
    scenario: Scenario,
    files: list[Path],
    record: Path | None,
    namespace: str = "/crane",
    trace: dict[str, list[float]] | None = None,
    timing: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Run the scenario; return metrics and goal outcomes (and write the bag if asked).

    ``trace``, if given, receives per step the true state (and the sensor's reading, the
    loop's estimate and weight, the forces) by name: what benchmarks and tests judge a
    controller on, never its own estimate.

    ``timing``, if given, receives the wall time of the stepping loop [s] (``"stepping"``,
    without the set-up of the cores and the metrics) and its split by stage (``"plant"``:
    outputs and integration, ``"shaper"``, ``"trajectory"``, ``"drive"``, ``"rest"``: the
    scenario's actions, messages and bag, the log). Without a bag no message is built: the
    cores see the same inputs either way.
    """
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock

    from crane_common.crane import CraneDescription
    from crane_drive.arbitration import Reference as DriveReference
    from crane_drive.arbitration import Source
    from crane_drive.bridge import DriveBridge, DriveState, SwayReading
    from crane_drive.config import build_params as drive_params
    from crane_drive.messages import estimate_message
    from crane_drive.sway_estimator import MeasurementStatus
    from crane_interfaces.msg import (
        DriveForce,
        JoystickCommand,
    )
    from crane_shaper.config import build_config as shaper_config
    from crane_shaper.stage import Demand, ShaperStage
    from crane_sim.config import build_params as plant_params
    from crane_sim.config import initial_state
    from crane_sim.messages import output_messages, true_sway_message
    from crane_sim.model import CranePlant
    from crane_sim.stage import Force, PlantConfig, PlantStage
    from crane_trajectory.config import build_config as trajectory_config
    from crane_trajectory.stage import Goal, StepState, TrajectoryStage

    nodes = {n.name: n for n in graph.graph_nodes()}
    values = {name: graph.resolve_values(node, files) for name, node in nodes.items()}
    pv = values["plant"]
    plant = CranePlant(plant_params(pv), **initial_state(pv))
    # The plant node's stage: lockstep with every force at once (no wall clock), never
    # holding (this loop ends the run).
    stage = PlantStage(
        plant,
        CraneDescription.from_parameters(pv),
        dataclasses.replace(
            PlantConfig.from_values(pv), clock_mode="offline", paused=False, pause_at_s=0.0
        ),
    )
    out = plant.output()
    shaper = ShaperStage(shaper_config(values["shaper"]), out.rope_length)
    trajectory = TrajectoryStage(trajectory_config(values["trajectory"]))
    bridge = DriveBridge(drive_params(values["drive"]))
    bag = BagWriter(record) if record is not None else None
    if bag is not None:
        bag.set_metadata("crane.scenario", dump(scenario))
    timeline = TimelineCursor(scenario)
    demand = JoystickAction(enable=False)
    goal_ids: list[dict[str, Any]] = []
    goal_by_id: dict[int, dict[str, Any]] = {}
    running_goal = None
    log: dict[str, list[float]] = {
        k: [] for k in ("t", "x", "v", "y", "rope", "ax", "ay", "ft", "fg")
    }
    prev_t = 0.0

    def write(topic: str, msg, ns: int) -> None:
        """Write ``msg`` on a CRANE_TOPICS topic (relative to the namespace, or absolute)."""
        if bag is not None:
            bag.write_raw(
                full_topic(namespace, topic), CRANE_TOPICS[topic], ns, serialize_message(msg)
            )

    recording = bag is not None
    perf = time.perf_counter
    split = dict.fromkeys(("plant", "shaper", "trajectory", "drive"), 0.0)
    log_t, log_x, log_v, log_y, log_rope = (log[k] for k in ("t", "x", "v", "y", "rope"))
    log_ax, log_ay, log_ft, log_fg = (log[k] for k in ("ax", "ay", "ft", "fg"))
    started = perf()
    step = stage.start(0.0)  # the plant's output at t_0, and its exact sway
    split["plant"] += perf() - started
    for k in range(scenario.steps + 1):
        out = step.output
        # Time as the nodes see it: the plant node's stamp (its time to the nanosecond),
        # back in seconds. k * dt differs from it in the last bit now and then, and the
        # bridge's rate limits and ramps would carry that difference on.
        ns = step.stamp_ns
        t = ns / NS_PER_S
        # The exact sway (what true_output holds, "+ 0.0" as its zero noise is added there)
        # without true_output's accelerations, which only the trace needs.
        true_sway = step.true_sway
        if recording:
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = divmod(ns, 1_000_000_000)
            write("/clock", clock, ns)
            state, sway = output_messages(out, clock.clock, "crane")
            write("sway_angle", sway, ns)
            write("trolley_state", state, ns)
            write("sway_angle_true", true_sway_message(true_sway, clock.clock, "crane"), ns)
        # The operator and the dispatcher (what the player node does).
        for action in timeline.due(t):
            if isinstance(action, JoystickAction):
                demand = action
            elif isinstance(action, MoveAction):
                record_goal = {"t_sent": t, "goal": vars(action).copy(), "accepted": True}
                gid = len(goal_ids)
                goal_ids.append(record_goal)
                goal_by_id[gid] = record_goal
                trajectory.request(
                    gid, Goal(action.trolley_position, action.gantry_position, action.rope_length)
                )
                running_goal = gid
            elif isinstance(action, CancelAction) and running_goal is not None:
                trajectory.cancel(running_goal)
        if recording:
            joy = _stamp(
                JoystickCommand(
                    trolley=demand.trolley,
                    gantry=demand.gantry,
                    hoist=demand.hoist,
                    enable=demand.enable,
                ),
                ns,
            )
            write("joystick", joy, ns)
        if timing is not None:
            t2 = perf()
        # Shaper: the demand arrives before the step, timed by the last answered state.
        shaper.command(Demand(demand.trolley, demand.gantry, demand.hoist, demand.enable), prev_t)
        sref = shaper.step(t, out.rope_length)
        if timing is not None:
            t3 = perf()
            split["shaper"] += t3 - t2
        tref = trajectory.step(
            StepState(
                t,
                out.trolley_position,
                out.trolley_velocity,
                out.gantry_position,
                out.gantry_velocity,
                out.rope_length,
                out.rope_rate,
                out.trolley_angle,
                out.gantry_angle,
            )
        )
        for outcome in trajectory.outcomes:
            goal_by_id[outcome.goal_id].update(
                status=outcome.status,
                success=outcome.status == "succeeded",
                message=outcome.message,
                duration=outcome.duration,
                residual_sway=outcome.residual_sway,
            )
        trajectory.outcomes.clear()
        if timing is not None:
            t4 = perf()
            split["trajectory"] += t4 - t3
        for source, ref, name in (
            (Source.SHAPER, sref, "shaper"),
            (Source.TRAJECTORY, tref, "trajectory"),
        ):
            if recording:
                msg = _stamp(ref.to_msg(name), ns)
                write(f"{name}/velocity_reference", msg, ns)
            bridge.on_reference(
                source,
                DriveReference(
                    t,
                    ref.trolley_velocity,
                    ref.trolley_acceleration,
                    ref.gantry_velocity,
                    ref.gantry_acceleration,
                    ref.rope_rate,
                    active=ref.active,
                ),
            )
        bridge.on_state(
            DriveState(
                t,
                out.trolley_position,
                out.trolley_velocity,
                out.gantry_position,
                out.gantry_velocity,
                out.rope_length,
                out.rope_rate,
            )
        )
        bridge.on_sway(
            SwayReading(
                t,
                out.trolley_angle,
                out.gantry_angle,
                MeasurementStatus(out.sway_status),
                out.sway_age,
            )
        )
        cmd = bridge.step(t)
        if timing is not None:
            t5 = perf()
            split["drive"] += t5 - t4
        if recording:
            estimate = estimate_message(cmd, clock.clock, "crane")
            if estimate is not None:
                write("sway_angle_estimate", estimate, ns)
        if "abort_move" in cmd.events and running_goal is not None:
            trajectory.cancel(running_goal)
        if recording:
            force = _stamp(
                DriveForce(
                    trolley=cmd.trolley_force_n,
                    gantry=cmd.gantry_force_n,
                    hoist_rate=cmd.hoist_rate_m_s,
                ),
                ns,
            )
            write("drive_force", force, ns)
        log_t.append(t)
        log_x.append(out.trolley_position)
        log_v.append(out.trolley_velocity)
        log_y.append(out.gantry_position)
        log_rope.append(out.rope_length)
        log_ax.append(true_sway[0] + 0.0)
        log_ay.append(true_sway[2] + 0.0)
        log_ft.append(cmd.trolley_force_n)
        log_fg.append(cmd.gantry_force_n)
        if trace is not None:
            # the plant's state and inputs are those of the step's start until advance()
            truth = plant.true_output()
            est = cmd.sway[0]
            for key, value in (
                ("t", t),
                ("trolley_position", truth.trolley_position),
                ("trolley_velocity", truth.trolley_velocity),
                ("rope_length", truth.rope_length),
                ("trolley_angle", truth.trolley_angle),
                ("gantry_angle", truth.gantry_angle),
                (
                    "load_position",
                    truth.trolley_position + truth.rope_length * math.sin(truth.trolley_angle),
                ),
                ("measured_angle", out.trolley_angle),
                ("estimated_angle", est.estimated_angle_rad if est else math.nan),
                ("loop_weight", est.weight if est else math.nan),
                ("trolley_force", cmd.trolley_force_n),
                ("gantry_force", cmd.gantry_force_n),
                ("wind_force", plant.wind_force()[0]),
            ):
                trace.setdefault(key, []).append(value)
        prev_t = t
        if k < scenario.steps:
            if timing is not None:
                t6 = perf()
            # The force answers step k: the plant integrates to t_{k+1} and gives its output.
            step = stage.answer(
                Force(cmd.trolley_force_n, cmd.gantry_force_n, cmd.hoist_rate_m_s, ns)
            )
            if timing is not None:
                split["plant"] += perf() - t6
    if timing is not None:
        timing["stepping"] = perf() - started
        timing.update(split)
        timing["rest"] = timing["stepping"] - sum(split.values())
    if bag is not None:
        bag.close()
    arr = {k: np.array(v) for k, v in log.items()}
    run = RunArrays(
        arr["t"],
        arr["x"],
        arr["v"],
        arr["y"],
        arr["rope"],
        arr["ax"],
        arr["ay"],
        arr["ft"],
        arr["fg"],
    )
    goals = {e.t: vars(e.action) for e in scenario.timeline if isinstance(e.action, MoveAction)}
    return {"metrics": run_metrics(run, scenario.phases(), goals), "goals": goal_ids}


def run_case(scenario: Scenario) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Run ``scenario`` offline with the installed defaults; return its true trace
    (``run_offline``'s ``trace`` as arrays) and its result. For benchmarks and tests."""
    import tempfile

    graph.check_inputs(scenario, None, paths.default_params_file())
    trace: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="crane-case-") as work:
        run_file = graph.write_run_params(Path(work) / "run.yaml", scenario, lockstep=True)
        result = run_offline(scenario, [paths.default_params_file(), run_file], None, trace=trace)
    return {k: np.asarray(v) for k, v in trace.items()}, result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="crane-offline", description=__doc__.split("\n\n")[0])
    add_run_arguments(p)  # the same as crane-bringup's; --namespace names the bag's topics
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    import tempfile

    try:
        scenario = scenario_from_args(args)
        for target in (args.record, Path(f"{args.record}-baseline") if args.record else None):
            if target is not None and target.exists():
                raise ScenarioError(f"--record {target} exists already")
        graph.check_inputs(scenario, args.params, paths.default_params_file())
    except (ScenarioError, FileNotFoundError) as exc:
        print(f"crane-offline: {exc}", file=sys.stderr)
        return 2
    runs = [(scenario, args.record)]
    baseline = None if args.no_compare else scenario.baseline()
    if baseline is not None:
        runs.append((baseline, Path(f"{args.record}-baseline") if args.record else None))
    summary = {}
    with tempfile.TemporaryDirectory(prefix="crane-offline-") as work:
        for sc, record in runs:
            run_file = graph.write_run_params(Path(work) / f"{sc.name}.yaml", sc, lockstep=True)
            files = [paths.default_params_file(), *([args.params] if args.params else []), run_file]
            started = time.monotonic()
            try:
                result = run_offline(sc, files, record, args.namespace)
            except ScenarioError as exc:
                print(f"crane-offline: {exc}", file=sys.stderr)
                return 2
            wall = time.monotonic() - started
            print(format_summary(f"{sc.name} offline ({wall:.1f} s wall)", result["metrics"]))
            for g in result["goals"]:
                print(format_goal(g))
            summary[sc.name] = result
    if args.json:
        args.json.write_text(to_json(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
