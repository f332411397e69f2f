"""The real-time graph under a probe: latency, period jitter, lost messages, memory.

Shared by ``bench_realtime.py`` (20 s a rate) and ``soak.py`` (10 min). Starts plant, shaper,
trajectory and drive as processes (as crane-bringup does) in real-time mode at
``rate_hz``, crane at rest with a 20 m rope, and runs a probe node in this process that is
the operator:

* joystick -> force latency: the probe toggles a tiny hoist demand (0 <-> 1 mm/s; the
  hoist is rate limited, not shaped, and 1 mm/s is inside one step's rate limit) and times
  from publishing the joystick to receiving the first ``drive_force`` whose ``hoist_rate``
  is the new value; the next toggle follows 5-15 ms (random) after the answer, or after
  ``TOGGLE_TIMEOUT_S`` without one (counted unanswered). This includes waiting for the next
  state step (the loop samples the joystick once per period, up to 1/rate_hz), the shaping
  filter's one period (its output is the value at the start of the period) and the
  shaper -> drive chain.
* state -> force latency (the loop delay), two ways: as the plant times it, from publishing
  ``trolley_state`` k to receiving the ``drive_force`` stamped k (its /diagnostics
  ``loop_delay_*_ms``, over every step since it started, warm-up included); and from
  receiving both in the probe, which adds the probe's own wake-ups (a process beside
  the graph, as a recorder is).
* plant period jitter: intervals between the probe's receptions of consecutive states.
* the control path, from the nodes' own counters once the plant is paused at the end: the
  plant's steps, the shaper's and the drive's answered steps and the forces the plant
  received must all be equal (nothing lost between the processes), and so must the
  joystick messages the probe sent and the shaper accepted; ``late_steps`` counts
  steps whose force was not in by the plant's next tick (the plant then holds the last
  force for one more period).
* what the probe itself saw (a consumer off the control path, like a recorder): states
  missing between the first and the last received, and states without their force.
* RSS of every process (VmRSS from /proc) after warm-up and at the end; the probe's own
  grows with what it stores.
"""

from __future__ import annotations

import os
import random
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

HOIST_STEP = 0.0005  # joystick fraction: 1 mm/s of a 2 m/s hoist
WARMUP_S = 3.0
TOGGLE_TIMEOUT_S = 0.5  # far above the ~3 periods a toggle takes, above a scheduling stall
NODES = ("plant", "shaper", "trajectory", "drive")


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def percentile_ms(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q) * 1e3) if values else None


@dataclass
class Probe:
    """What the probe saw (wall times from time.perf_counter, seconds)."""

    state_rx: dict[int, float] = field(default_factory=dict)  # stamp ns -> rx time
    force_rx: dict[int, float] = field(default_factory=dict)
    joy_latency: list[float] = field(default_factory=list)
    diagnostics: dict[str, dict[str, str]] = field(default_factory=dict)
    target: float = 0.0
    toggled_at: float | None = None
    joysticks_sent: int = 0


def _params_file(
    path: Path, rate_hz: float, executor: str, plant: dict[str, Any] | None = None
) -> Path:
    lines = [
        "/**:",
        "  ros__parameters:",
        "    use_sim_time: true",
        f"    executor: {executor}",
        "/**/plant:",
        "  ros__parameters:",
        "    clock_mode: real_time",
        f"    publish_rate: {rate_hz}",
        "    paused: true",
        "    initial.rope_length: 20.0",
        *(f"    {k}: {v}" for k, v in (plant or {}).items()),
    ]
    for node in ("shaper", "trajectory", "drive"):
        lines += [
            f"/**/{node}:",
            "  ros__parameters:",
            f"    control_rate: {rate_hz}",
            "    lockstep: false",
        ]
        if node == "shaper":  # the probe is the operator
            lines.append("    operator_sources: [realtime_probe]")
    path.write_text("\n".join(lines) + "\n")
    return path


def run(
    duration_s: float,
    rate_hz: float = 500.0,
    executor: str = "events",
    plant: dict[str, Any] | None = None,
    rt_priority: int = 0,
    composed: bool = False,
) -> dict:
    """Run the real-time graph for ``duration_s`` wall seconds after warm-up; the figures.

    ``rt_priority`` (1-99): the stages run SCHED_FIFO as crane-bringup's ``--rt-priority``
    starts them (``crane_bringup.graph.fifo_priority``). The probe stays at the normal
    priority, as an operator's tools do: the loop delay checked is the plant's own, and a
    probe at or near the stages' priority delayed them (1.44 % late once at theirs).
    ``composed``: the four stages in one process on one executor (crane-composed, as
    ``crane-bringup --composed`` starts them) instead of four.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.signals import SignalHandlerOptions

    from crane_bringup import graph, paths
    from crane_bringup.bringup import COMPOSED
    from crane_bringup.supervisor import Supervisor, runs_fifo
    from crane_common.ros import CONTROL_QOS
    from crane_common.stamps import stamp_ns
    from crane_interfaces.msg import DriveForce, JoystickCommand, TrolleyState

    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 100)))
    paths.use_dds_defaults()
    paths.use_math_defaults()  # the nodes start as crane-bringup starts them
    rng = random.Random(7)
    work = Path(tempfile.mkdtemp(prefix="crane-realtime-"))
    params = _params_file(work / "realtime.yaml", rate_hz, executor, plant)
    ros_args = ["--ros-args", "-r", "__ns:=/crane"]
    for f in (paths.default_params_file(), params):
        ros_args += ["--params-file", str(f)]
    sup = Supervisor(work / "logs")
    bin_dir = Path(sys.executable).parent
    nodes = graph.graph_nodes()
    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    probe = Probe()
    node = Node("realtime_probe", namespace="/crane", context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    clock = time.perf_counter
    measuring = [False]

    def on_state(msg: TrolleyState) -> None:
        if measuring[0]:
            probe.state_rx[stamp_ns(msg.header.stamp)] = clock()

    def on_force(msg: DriveForce) -> None:
        now = clock()
        if not measuring[0]:
            return
        k = stamp_ns(msg.header.stamp)
        probe.force_rx[k] = now
        if probe.toggled_at is not None and abs(msg.hoist_rate - probe.target) < 1e-7:
            probe.joy_latency.append(now - probe.toggled_at)
            probe.toggled_at = None

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            probe.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}

    joy_pub = node.create_publisher(JoystickCommand, "joystick", CONTROL_QOS)
    node.create_subscription(TrolleyState, "trolley_state", on_state, CONTROL_QOS)
    node.create_subscription(DriveForce, "drive_force", on_force, CONTROL_QOS)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)

    def publish_joystick(hoist_rate: float) -> None:
        msg = JoystickCommand(trolley=0.0, gantry=0.0, hoist=hoist_rate, enable=True)
        msg.header.stamp = node.get_clock().now().to_msg()
        joy_pub.publish(msg)
        probe.joysticks_sent += 1

    def set_paused(client: AsyncParameterClient, paused: bool) -> None:
        end = time.monotonic() + 10.0
        while not client.services_are_ready():
            if time.monotonic() > end:
                raise RuntimeError("the plant's parameter service never came up")
            ex.spin_once(timeout_sec=0.05)
        future = client.set_parameters([Parameter("paused", value=paused)])
        while not future.done():
            if time.monotonic() > end:
                raise RuntimeError(f"setting paused={paused} on the plant got no answer")
            ex.spin_once(timeout_sec=0.05)

    rss: dict[str, dict[str, float | None]] = {}
    try:
        if composed:
            argv = [str(bin_dir / "crane-composed"), *ros_args]
            sup.start(COMPOSED, argv, dict(os.environ), fifo_priority=rt_priority)
        else:
            for n in nodes:
                argv = [str(bin_dir / n.executable), *ros_args]
                priority = graph.fifo_priority(n.name, rt_priority)
                sup.start(n.name, argv, dict(os.environ), fifo_priority=priority)
        deadline = time.monotonic() + 60.0
        while not (
            node.count_publishers("/crane/drive_force") >= 1
            and {"shaper"}
            <= {i.node_name for i in node.get_subscriptions_info_by_topic("/crane/joystick")}
            # matched with this publisher too, so that no joystick message of the count is
            # sent before the shaper can get it
            and joy_pub.get_subscription_count()
            >= len(node.get_subscriptions_info_by_topic("/crane/joystick"))
            and len(probe.diagnostics) >= 4
        ):
            if sup.dead() or time.monotonic() > deadline:
                raise RuntimeError(f"graph did not come up: {sup.dead()}")
            ex.spin_once(timeout_sec=0.01)
        # Start the clock only now, so that every step the plant takes has its answer
        # counted (as crane-bringup does).
        plant_params = AsyncParameterClient(node, "/crane/plant")
        set_paused(plant_params, False)
        # Warm-up: the joystick is published so the shaper sees an operator, then measure.
        end = time.monotonic() + WARMUP_S
        while time.monotonic() < end:
            publish_joystick(0.0)
            ex.spin_once(timeout_sec=0.01)
        pids = sup.pids()
        # what the system granted (crane-bringup's check): a refused run is no FIFO figure
        fifo = {name: runs_fifo(pid) for name, pid in pids.items()}
        rss["start"] = {name: rss_mb(pid) for name, pid in pids.items()}
        rss["start"]["probe"] = rss_mb(os.getpid())
        measuring[0] = True
        answered = 0
        start = time.monotonic()
        next_toggle = start
        while time.monotonic() - start < duration_s:
            now = time.monotonic()
            if probe.toggled_at is not None and clock() - probe.toggled_at > TOGGLE_TIMEOUT_S:
                probe.joy_latency.append(float("inf"))  # never answered
                probe.toggled_at = None
                next_toggle = now
            if probe.toggled_at is None and now >= next_toggle:
                probe.target = HOIST_STEP * 2.0 if probe.target == 0.0 else 0.0
                publish_joystick(probe.target / 2.0)
                probe.toggled_at = clock()
                answered = len(probe.joy_latency)
            elif probe.toggled_at is None and len(probe.joy_latency) != answered:
                answered = len(probe.joy_latency)
                next_toggle = now + rng.uniform(0.005, 0.015)
            ex.spin_once(timeout_sec=0.002)
            if sup.dead():
                raise RuntimeError(f"a node died during the run: {sup.dead()}")
        measuring[0] = False
        # Pause the plant, then wait for two diagnostics rounds (1 s each) so that every
        # node's counters are final and comparable.
        set_paused(plant_params, True)
        probe.diagnostics.clear()
        end = time.monotonic() + 2.5
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        rss["end"] = {name: rss_mb(pid) for name, pid in pids.items()}
        rss["end"]["probe"] = rss_mb(os.getpid())
    finally:
        sup.stop([n for n in (*(n.name for n in nodes), COMPOSED) if n in sup.children])
        node.destroy_node()
        ex.shutdown()
        context.try_shutdown()
    figures = _figures(probe, rate_hz, duration_s, rss)
    figures["rt_priority"] = rt_priority
    figures["sched_fifo"] = fifo  # per process, whether it ran SCHED_FIFO
    figures["composed"] = composed
    return figures


def _figures(probe: Probe, rate_hz: float, duration_s: float, rss: dict) -> dict[str, Any]:
    period_ns = round(1e9 / rate_hz)
    stamps = sorted(probe.state_rx)
    expected = (stamps[-1] - stamps[0]) // period_ns + 1 if stamps else 0
    # The last few steps may still be in flight when measuring stops.
    answered = [k for k in stamps[:-5] if k in probe.force_rx]
    chain = [probe.force_rx[k] - probe.state_rx[k] for k in answered]
    rx = [probe.state_rx[k] for k in stamps]
    intervals = np.diff(rx) if len(rx) > 1 else np.array([])
    joy = [x for x in probe.joy_latency if x != float("inf")]
    counters = {
        name: next((v for k, v in probe.diagnostics.items() if k == f"/crane/{name}"), {})
        for name in NODES
    }

    def count(node: str, key: str) -> int | None:
        value = counters[node].get(key)
        return None if value is None else int(value)

    def ms(key: str) -> float | None:
        value = counters["plant"].get(key)
        return float(value) if value else None

    return {
        "rate_hz": rate_hz,
        "duration_s": duration_s,
        "control_path": {
            "plant_steps": count("plant", "steps"),
            "shaper_steps": count("shaper", "steps"),
            "trajectory_steps": count("trajectory", "steps"),
            "drive_steps": count("drive", "steps"),
            "plant_forces_received": count("plant", "forces_received"),
            "late_steps": count("plant", "late_steps"),
            "drive_lost_events": count("plant", "drive_lost_events"),
            "joysticks_sent": probe.joysticks_sent,
            "shaper_joysticks_accepted": count("shaper", "accepted"),
        },
        "probe_states_received": len(stamps),
        "probe_states_missing": int(expected - len(stamps)),
        "probe_forces_missing": int(len(stamps[:-5]) - len(answered)),
        "joystick_to_force_ms": {
            "n": len(joy),
            "unanswered_toggles": len(probe.joy_latency) - len(joy),
            "median": percentile_ms(joy, 50),
            "p99": percentile_ms(joy, 99),
            "max": percentile_ms(joy, 100),
        },
        "plant_loop_delay_ms": {
            "n": count("plant", "loop_delay_steps"),
            "median": ms("loop_delay_median_ms"),
            "p99": ms("loop_delay_p99_ms"),
            "max": ms("loop_delay_max_ms"),
        },
        "state_to_force_ms": {
            "n": len(chain),
            "median": percentile_ms(chain, 50),
            "p99": percentile_ms(chain, 99),
            "max": percentile_ms(chain, 100),
        },
        "plant_period_ms": {
            "nominal": 1e3 / rate_hz,
            "mean": float(np.mean(intervals) * 1e3) if len(intervals) else None,
            "std": float(np.std(intervals) * 1e3) if len(intervals) else None,
            "p99_abs_deviation": float(np.percentile(np.abs(intervals - 1.0 / rate_hz), 99) * 1e3)
            if len(intervals)
            else None,
            "max": float(np.max(intervals) * 1e3) if len(intervals) else None,
        },
        "rss_mb": rss,
    }


def print_figures(title: str, f: dict[str, Any]) -> None:
    j, c, p = f["joystick_to_force_ms"], f["state_to_force_ms"], f["plant_period_ms"]
    print(f"{title}: {f['duration_s']:.0f} s at {f['rate_hz']:.0f} Hz real time")
    refused = [name for name, on in f["sched_fifo"].items() if not on]
    if f["rt_priority"] and refused:
        print(f"  SCHED_FIFO refused to {', '.join(refused)}: these are normal-priority figures")
    print(
        f"  joystick -> force: median {j['median']:.2f} ms, p99 {j['p99']:.2f} ms, max "
        f"{j['max']:.2f} ms over {j['n']} toggles ({j['unanswered_toggles']} unanswered); "
        "target p99 < 2 ms"
    )
    d = {k: float("nan") if v is None else v for k, v in f["plant_loop_delay_ms"].items()}
    print(
        f"  state -> force (loop delay) as the plant times it: median {d['median']:.2f} ms, "
        f"p99 {d['p99']:.2f} ms, max {d['max']:.2f} ms over {d['n']} steps; as the probe "
        f"sees it: median {c['median']:.2f} ms, p99 {c['p99']:.2f} ms, max {c['max']:.2f} ms "
        f"over {c['n']} steps"
    )
    print(
        f"  plant period: mean {p['mean']:.3f} ms (nominal {p['nominal']:.3f}), std "
        f"{p['std']:.3f} ms, p99 |deviation| {p['p99_abs_deviation']:.3f} ms, max "
        f"{p['max']:.2f} ms"
    )
    cp = f["control_path"]
    print(
        f"  control path: plant steps {cp['plant_steps']}, answered by shaper "
        f"{cp['shaper_steps']}, trajectory {cp['trajectory_steps']}, drive "
        f"{cp['drive_steps']}; forces received by the plant {cp['plant_forces_received']}; "
        f"late steps {cp['late_steps']}; drive lost {cp['drive_lost_events']}; joystick "
        f"messages sent {cp['joysticks_sent']}, accepted by the shaper "
        f"{cp['shaper_joysticks_accepted']}"
    )
    print(
        f"  probe (off the control path): {f['probe_states_missing']} of "
        f"{f['probe_states_received'] + f['probe_states_missing']} states and "
        f"{f['probe_forces_missing']} forces missing"
    )
    start, end = f["rss_mb"]["start"], f["rss_mb"]["end"]
    rows = ", ".join(f"{n} {start[n]:.1f}->{end[n]:.1f}" for n in start if end.get(n))
    print(f"  RSS [MB] start->end: {rows}")
