"""crane-bringup: start the crane graph, run a scenario, record it, print the summary.

    crane-bringup [SCENARIO] [--params FILE] [--record DIR] [--duration S] [--shaper KIND]
                  [--real-time | --lockstep | --interactive] [--namespace NS] [--no-compare]
                  [--json FILE] [--foxglove [PORT]] [--rt-priority N]

Starts plant, shaper, trajectory and drive bridge each as its own process in the namespace
(default ``/crane``) with parameters from the installed defaults, ``--params`` and the
scenario; waits until the graph is connected (every expected publisher, subscriber and the
action server matched); then starts the scenario clock. Lockstep by default: a 60 s cycle
runs in seconds and repeats exactly. If the scenario has a ``compare`` section the same
cycle runs again without anti-sway (``--no-compare`` skips it); its bag is ``DIR-baseline``.

Exit codes: 0 done; 1 a node died or the graph never connected (the node is named with its
last log lines); 2 bad arguments or scenario; 130 interrupted (Ctrl-C / SIGTERM).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from crane_bringup import graph, paths
from crane_bringup.metrics import (
    FallingBehind,
    FaultStopWatch,
    RunArrays,
    StepTiming,
    fault_stop_metrics,
    format_fault_stop,
    format_goal,
    format_summary,
    format_timing,
    run_metrics,
    step_timing,
    to_json,
)
from crane_bringup.scenario import (
    SWAY_CONTROL_MODES,
    MoveAction,
    Scenario,
    ScenarioError,
    dump,
    load,
)
from crane_bringup.supervisor import Supervisor, runs_fifo

CONNECT_TIMEOUT_S = 30.0
CONNECT_POLL_S = 0.05  # how often the graph is asked whether it is connected [s, wall]
FOXGLOVE_PORT = 8765  # crane-foxglove's default, the Foxglove app's default too
INTERACTIVE_MAX_S = 3600.0  # an interactive session without --duration ends after this [s]
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class Interrupted(Exception):
    pass


@dataclass
class RunOutcome:
    exit_code: int
    metrics: dict[str, Any] | None
    message: str
    goals: list[dict[str, Any]]
    fault_stop: dict[str, Any] | None = None
    stepping_s: float | None = None  # wall time from the scenario clock's start to its end
    timing: StepTiming | None = None


# The nodes whose death leaves a crane that can still be brought to rest: the plant goes on
# simulating, the drive stops sway-free on a lost reference, the plant's drives quick-stop
# on a lost drive bridge. A dead plant is the crane itself gone; a dead recorder is a lost
# recording, and the run stops there.
CAN_STOP_WITHOUT = {"shaper", "trajectory", "drive"}
# Processes that only watch (the Foxglove bridge): their death is reported, nothing stops.
VIEWERS = {"foxglove"}
# The supervisor's name for the one process of --composed (all four stages)
COMPOSED = "graph"
FAULT_STOP_WALL_S = 120.0


def _at_most_every(period_s: float, pred: Callable[[], bool]) -> Callable[[], bool]:
    """``pred``, asked at most once per ``period_s`` [s, wall]; False in between."""
    due = [time.monotonic()]

    def throttled() -> bool:
        now = time.monotonic()
        if now < due[0]:
            return False
        due[0] = now + period_s
        return pred()

    return throttled


def fault_stop(player, spin_until) -> dict[str, Any]:
    """Keep the rest of the graph running after a node died until the crane is at rest.

    The player lets go of the joystick and sends nothing more; each surviving stage's
    lockstep barrier stops waiting for the dead one after three timeouts, and the stop is
    the survivors' own (see CAN_STOP_WITHOUT). Returns :func:`fault_stop_metrics`.
    """
    log = player.log
    watch = FaultStopWatch(t_fault=log.t[-1] if log.t else 0.0)
    player.enter_fault()
    spin_until(
        lambda: watch.update(log.t, log.trolley_velocity, log.gantry_velocity), FAULT_STOP_WALL_S
    )
    return fault_stop_metrics(_arrays(log), watch)


def _arrays(log) -> RunArrays:
    keys = [round(t * 1e9) for t in log.t]

    def by_stamp(d: dict[int, float]) -> np.ndarray:
        return np.array([d.get(k, math.nan) for k in keys])

    return RunArrays(
        t=np.array(log.t),
        trolley_position=np.array(log.trolley_position),
        trolley_velocity=np.array(log.trolley_velocity),
        gantry_position=np.array(log.gantry_position),
        rope_length=np.array(log.rope_length),
        trolley_angle=np.nan_to_num(by_stamp(log.trolley_angle)),
        gantry_angle=np.nan_to_num(by_stamp(log.gantry_angle)),
        trolley_force=np.nan_to_num(by_stamp(log.trolley_force)),
        gantry_force=np.nan_to_num(by_stamp(log.gantry_force)),
    )


def _timing(log, counters: dict[str, str] | None, lockstep: bool, stepping_s: float):
    answered = [round(t * 1e9) in log.trolley_force for t in log.t]
    late = None
    delay_p99_ms = None
    if counters is not None:
        late = int(counters["lockstep_timeouts" if lockstep else "late_steps"])
        if counters.get("loop_delay_p99_ms"):  # empty before the first answered step
            delay_p99_ms = float(counters["loop_delay_p99_ms"])
    return step_timing(np.array(log.t), np.array(answered), late, stepping_s, delay_p99_ms)


def goals_by_time(scenario: Scenario) -> dict[float, dict[str, float]]:
    return {e.t: vars(e.action) for e in scenario.timeline if isinstance(e.action, MoveAction)}


def run_graph(
    scenario: Scenario,
    *,
    lockstep: bool,
    user_params: Path | None,
    record: Path | None,
    namespace: str,
    work: Path,
    stop_flag: threading.Event,
    interactive: bool = False,
    foxglove_port: int | None = None,
    composed: bool = False,
    rt_priority: int = 0,
) -> RunOutcome:
    """Run one scenario on a freshly started graph; always stops every process it started.

    ``interactive``: the player publishes no joystick, and the first Ctrl-C (``stop_flag``)
    ends the run as its end would (summary and all); a second one interrupts.
    ``rt_priority`` (1-99; 0: off): the stages run SCHED_FIFO at that priority.
    """
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from crane_bringup.player import ScenarioPlayer
    from crane_common.ros import make_executor, profiled

    run_params = graph.write_run_params(work / f"{scenario.name}.params.yaml", scenario, lockstep)
    files = [paths.default_params_file(), *([user_params] if user_params else []), run_params]
    ros_args = ["--ros-args", "-r", f"__ns:={namespace}"]
    for f in files:
        ros_args += ["--params-file", str(f)]
    bin_dir = Path(sys.executable).parent
    sup = Supervisor(work / f"{scenario.name}-logs")
    env = dict(os.environ)
    nodes = graph.graph_nodes()
    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    player = None
    # The events executor, as the nodes use: the player is in the lockstep ring (paper-001:
    # 2.34-2.43x real time against 1.97-2.11x with rclpy's SingleThreadedExecutor, side by side)
    executor = make_executor("events", context=context)
    try:
        if record is not None:
            scenario_file = work / f"{scenario.name}.scenario.yaml"
            scenario_file.write_text(dump(scenario))
            sup.start(
                "recorder",
                [
                    str(bin_dir / "crane-record"),
                    str(record),
                    "--namespace",
                    namespace,
                    "--scenario",
                    str(scenario_file),
                ],
            )
        if foxglove_port is not None:
            sup.start(
                "foxglove",
                [
                    str(bin_dir / "crane-foxglove"),
                    "--namespace",
                    namespace,
                    "--port",
                    str(foxglove_port),
                ],
            )
        # The stages (not the recorder or the Foxglove bridge, outside the control path)
        if composed:  # the four stages in one process (crane_bringup.composed)
            stages = [
                sup.start(COMPOSED, [str(bin_dir / "crane-composed"), *ros_args], env, rt_priority)
            ]
        else:
            stages = [
                sup.start(
                    node.name,
                    [str(bin_dir / node.executable), *ros_args],
                    env,
                    graph.fifo_priority(node.name, rt_priority),
                )
                for node in nodes
            ]
        refused = [c.name for c in stages if rt_priority and not runs_fifo(c.process.pid)]
        if refused:
            print(
                f"crane-bringup: WARNING: --rt-priority {rt_priority}: the system refused "
                f"SCHED_FIFO to {', '.join(refused)} (it needs CAP_SYS_NICE or an rtprio "
                "limit, limits.conf); they run at the normal priority",
                file=sys.stderr,
            )
        player = ScenarioPlayer(
            scenario,
            lockstep,
            namespace,
            record=record is not None,
            operator=not interactive,
            context=context,
        )
        executor.add_node(player)

        dead_seen: dict[str, int] = {}

        def spin_until(pred, timeout: float, what: str) -> str | None:
            deadline = time.monotonic() + timeout
            while not pred():
                if stop_flag.is_set():
                    raise Interrupted
                died = [(n, c) for n, c in sup.dead() if n not in dead_seen]
                for name, code in [d for d in died if d[0] in VIEWERS]:
                    dead_seen[name] = code  # a viewer gone is said, and the run goes on
                    print(
                        f"crane-bringup: {name} died (exit code {code}); the run goes on; its "
                        f"last log lines:\n{sup.last_lines(name)}",
                        file=sys.stderr,
                    )
                died = [d for d in died if d[0] not in VIEWERS]
                if died:
                    name, code = died[0]
                    dead_seen[name] = code
                    return (
                        f"{name} died (exit code {code}) while {what}; its last log "
                        f"lines:\n{sup.last_lines(name)}"
                    )
                if time.monotonic() > deadline:
                    return None if what == "finishing" else f"timed out while {what}"
                executor.spin_once(timeout_sec=0.01)
            return ""

        # The graph query costs about 3 ms; asked every 10 ms spin it would take a third of a
        # core from the nodes starting beside it, so it is asked at most every 50 ms.
        connected = _at_most_every(CONNECT_POLL_S, lambda: not player.missing_connections())
        failure = spin_until(connected, CONNECT_TIMEOUT_S, "connecting the graph")
        if failure:
            missing = ", ".join(player.missing_connections())
            return RunOutcome(EXIT_FAILED, None, f"{failure}; missing: {missing}", [])
        started = player.start()
        failure = spin_until(started.done, 10.0, "starting the plant")
        if failure:
            return RunOutcome(EXIT_FAILED, None, failure, [])
        pids = " ".join(f"{name}={pid}" for name, pid in sup.pids().items())
        print(f"crane-bringup: graph connected, scenario clock started ({pids})", flush=True)
        budget = scenario.duration * (1.5 if not lockstep else 20.0) + 60.0
        stepping_from = time.monotonic()
        if interactive:
            print(
                "crane-bringup: interactive: drive the crane with crane-teleop (or a joy "
                "node); Ctrl-C ends the session",
                flush=True,
            )
        behind = None if lockstep else FallingBehind(scenario.control_rate)

        def scenario_over() -> bool:
            if behind is not None:
                warning = behind.check(player.plant_counters, time.monotonic())
                if warning:
                    hint = "" if rt_priority else " (--rt-priority runs the stages SCHED_FIFO)"
                    print(f"crane-bringup: WARNING: {warning}{hint}", file=sys.stderr, flush=True)
            return player.done or (interactive and stop_flag.is_set())

        with profiled("scenario_player"):  # the player is in the lockstep ring
            failure = spin_until(scenario_over, budget, "running the scenario")
        stepping_s = time.monotonic() - stepping_from
        if interactive and stop_flag.is_set():
            stop_flag.clear()  # the session's end; a second Ctrl-C interrupts the finishing
            player.end_now()
        if failure:
            fault = None
            if set(dead_seen) & CAN_STOP_WITHOUT:
                fault = fault_stop(player, lambda pred, wall: spin_until(pred, wall, "stopping"))
                failure += f"\n{format_fault_stop(fault)}"
            return RunOutcome(EXIT_FAILED, None, failure, player.log.goals, fault)
        # The plant holds at the scenario's end (pause_at); its last step is complete once
        # the drive has answered it. Then the plant is paused for good.
        spin_until(player.last_step_answered, 5.0, "finishing")
        paused = player.pause_plant()
        spin_until(paused.done, 5.0, "finishing")
        spin_until(lambda: player.paused_plant_counters() is not None, 3.0, "finishing")
        timing = _timing(player.log, player.paused_plant_counters(), lockstep, stepping_s)
        metrics = run_metrics(_arrays(player.log), scenario.phases(), goals_by_time(scenario))
        return RunOutcome(
            EXIT_OK, metrics, "done", player.log.goals, stepping_s=stepping_s, timing=timing
        )
    finally:
        # Nodes first, the recorder last so that it has every message the nodes sent.
        sup.stop([n for n in (*(n.name for n in nodes), COMPOSED, *VIEWERS) if n in sup.children])
        if "recorder" in sup.children:
            sup.stop(["recorder"])
        if player is not None:
            player.destroy_node()
        executor.shutdown()
        context.try_shutdown()


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments crane-bringup and crane-offline share (one meaning, one help text)."""
    p.add_argument(
        "scenario",
        nargs="?",
        default="koper-demo",
        help="installed scenario name (crane_bringup/scenarios) or a YAML file "
        "(default: koper-demo)",
    )
    p.add_argument(
        "--params",
        type=Path,
        metavar="FILE",
        help="ROS 2 params file (/**: ros__parameters: ...) applied over the installed "
        "defaults and under the scenario's params",
    )
    p.add_argument(
        "--record",
        type=Path,
        metavar="DIR",
        help="write a rosbag2 MCAP bag to this directory (must not exist; the baseline "
        "run goes to DIR-baseline)",
    )
    p.add_argument("--duration", type=float, metavar="S", help="override the scenario duration [s]")
    p.add_argument(
        "--shaper",
        metavar="KIND",
        help="override the shaper kind (none, zv, zvd, zvdd, mzv, ei, ei2, ei3)",
    )
    p.add_argument(
        "--sway-control",
        choices=SWAY_CONTROL_MODES,
        help="override sway_control.mode of the drive's closed loop (off, damping, positioning)",
    )
    p.add_argument(
        "--namespace",
        default="/crane",
        metavar="NS",
        help="namespace of the crane's nodes and topics (default /crane; /crane2 for a "
        "second crane)",
    )
    p.add_argument(
        "--no-compare", action="store_true", help="skip the scenario's baseline run (compare)"
    )
    p.add_argument(
        "--json",
        type=Path,
        metavar="FILE",
        help="also write the summary as strict JSON (NaN as null)",
    )


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="crane-bringup", description=__doc__.split("\n\n")[0])
    add_run_arguments(p)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--real-time", action="store_true", help="run on the wall clock")
    mode.add_argument("--lockstep", action="store_true", help="run as fast as possible (default)")
    mode.add_argument(
        "--interactive",
        action="store_true",
        help="real time with nothing scripted: the scenario's crane and start only, driven "
        "by crane-teleop or a joy node; ends on Ctrl-C (or after --duration, default "
        f"{INTERACTIVE_MAX_S:g} s) with the summary",
    )
    p.add_argument(
        "--keep-logs", type=Path, metavar="DIR", help="keep the node logs in this directory"
    )
    p.add_argument(
        "--composed",
        action="store_true",
        help="run the four stages in one process on one executor (crane-composed): faster, "
        "but a stage that dies takes the others with it",
    )
    p.add_argument(
        "--rt-priority",
        type=_rt_priority,
        default=0,
        metavar="N",
        help="real time: run the stages SCHED_FIFO at priority N (1-99), as Linux real-time "
        "control loops run, so that other work on the machine does not delay a step "
        "(needs CAP_SYS_NICE or an rtprio limit; warns and goes on at the normal priority "
        "without); not with --lockstep",
    )
    p.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=FOXGLOVE_PORT,
        metavar="PORT",
        help="also serve the crane's topics to the Foxglove app (crane-foxglove, read-only, "
        f"127.0.0.1; default port {FOXGLOVE_PORT})",
    )
    args = p.parse_args(argv)
    if args.rt_priority and not (args.real_time or args.interactive):
        # a lockstep ring runs flat out: under SCHED_FIFO it would starve the recorder and
        # everything else on the machine of CPU
        p.error("--rt-priority is for --real-time and --interactive runs, not lockstep")
    return args


def _rt_priority(text: str) -> int:
    """A SCHED_FIFO priority, 1 to 99 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= value <= 99:
        raise argparse.ArgumentTypeError(f"{value} is outside SCHED_FIFO's 1 to 99")
    return value


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario with the command line's overrides (crane-bringup and crane-offline)."""
    scenario = load(paths.scenario_path(args.scenario))
    if args.shaper:
        scenario = scenario.with_shaper(args.shaper)
    if args.duration is not None:
        scenario = scenario.with_duration(args.duration)
    if getattr(args, "sway_control", None):
        scenario = scenario.with_sway_control(args.sway_control)
    if args.params is not None and not args.params.is_file():
        raise ScenarioError(f"--params {args.params}: no such file")
    return scenario


def prepare(args: argparse.Namespace) -> Scenario:
    scenario = scenario_from_args(args)
    if args.interactive:
        scenario = scenario.interactive(args.duration or INTERACTIVE_MAX_S)
    if args.record is not None and args.record.exists():
        raise ScenarioError(f"--record {args.record} exists already; a bag is never overwritten")
    graph.check_inputs(scenario, args.params, paths.default_params_file())
    return scenario


def main(argv: list[str] | None = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        scenario = prepare(args)
    except (ScenarioError, FileNotFoundError) as exc:
        print(f"crane-bringup: {exc}", file=sys.stderr)
        return EXIT_USAGE
    paths.use_dds_defaults()  # before rclpy starts: the nodes inherit it
    paths.use_math_defaults()
    from crane_common.ros import stop_on_signals  # rclpy: loaded only once a run starts

    stop_flag = stop_on_signals()
    runs = [(scenario, args.record)]
    baseline = None if args.no_compare else scenario.baseline()
    if baseline is not None:
        runs.append((baseline, Path(f"{args.record}-baseline") if args.record else None))
    lockstep = not (args.real_time or args.interactive)
    work = Path(tempfile.mkdtemp(prefix="crane-bringup-"))
    summary: dict[str, Any] = {}
    code = EXIT_OK
    try:
        for sc, record in runs:
            mode = "interactive" if args.interactive else "lockstep" if lockstep else "real time"
            print(
                f"crane-bringup: {sc.name}: {sc.duration:g} s simulated, {mode}, shaper "
                f"{sc.shaper_kind}, planner {sc.planner_profile}",
                flush=True,
            )
            started = time.monotonic()
            outcome = run_graph(
                sc,
                lockstep=lockstep,
                user_params=args.params,
                record=record,
                namespace=args.namespace,
                work=work,
                stop_flag=stop_flag,
                interactive=args.interactive,
                foxglove_port=args.foxglove,
                composed=args.composed,
                rt_priority=args.rt_priority,
            )
            wall = time.monotonic() - started
            if outcome.exit_code != EXIT_OK:
                print(f"crane-bringup: {sc.name} FAILED: {outcome.message}", file=sys.stderr)
                code = outcome.exit_code
                if outcome.fault_stop is not None:
                    summary[sc.name] = {"fault_stop": outcome.fault_stop, "wall_s": wall}
                break
            assert outcome.metrics is not None
            assert outcome.stepping_s is not None and outcome.timing is not None
            head = f"{sc.name} ({wall:.1f} s wall, {outcome.stepping_s:.1f} s of it stepping)"
            print(format_summary(head, outcome.metrics))
            for g in outcome.goals:
                print(format_goal(g))
            print(format_timing(outcome.timing, real_time=not lockstep))
            if record:
                print(f"  bag: {record}")
            summary[sc.name] = {
                "metrics": outcome.metrics,
                "goals": outcome.goals,
                "wall_s": wall,
                "stepping_wall_s": outcome.stepping_s,
                "timing": outcome.timing.as_dict(),
            }
    except Interrupted:
        print("crane-bringup: interrupted; every node stopped", file=sys.stderr)
        code = EXIT_INTERRUPTED
    finally:
        if args.keep_logs:
            shutil.copytree(work, args.keep_logs, dirs_exist_ok=True)
        shutil.rmtree(work, ignore_errors=True)
    if args.json:
        args.json.write_text(to_json(summary))
    return code


if __name__ == "__main__":
    sys.exit(main())
