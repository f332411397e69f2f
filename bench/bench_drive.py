"""Drive bridge latency: from the reference that completes a step to the resulting force.

The drive node runs in lockstep mode, so it answers step k once the state and both
references stamped t_k are in. The bench publishes the state and the shaper reference of
step k, then the trajectory reference, and times from that last publish to the arrival of
the DriveForce stamped t_k. Measured with the node in this process (one executor) and in its
own process (DDS over loopback), side by side in one run.

Prints median and p99 and writes bench/results/bench_drive.json.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

STEPS = 2000


def _measure(context, executor, nodes_to_add, steps: int) -> np.ndarray:
    from rclpy.node import Node

    from crane_common.ros import CONTROL_QOS
    from crane_interfaces.msg import DriveForce, SwayAngle, TrolleyState, VelocityReference

    rig = Node("bench_rig", namespace="crane", context=context)
    for n in nodes_to_add:
        executor.add_node(n)
    executor.add_node(rig)
    state_pub = rig.create_publisher(TrolleyState, "trolley_state", CONTROL_QOS)
    # the drive's lockstep step waits for the sway measurement too (the closed loop's input)
    sway_pub = rig.create_publisher(SwayAngle, "sway_angle", CONTROL_QOS)
    shaper_pub = rig.create_publisher(VelocityReference, "shaper/velocity_reference", CONTROL_QOS)
    traj_pub = rig.create_publisher(VelocityReference, "trajectory/velocity_reference", CONTROL_QOS)
    arrived: dict[int, float] = {}

    def on_force(msg: DriveForce) -> None:
        arrived[msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec] = (
            time.perf_counter()
        )

    rig.create_subscription(DriveForce, "drive_force", on_force, CONTROL_QOS)
    deadline = time.monotonic() + 30
    while not (
        state_pub.get_subscription_count()
        and sway_pub.get_subscription_count()
        and shaper_pub.get_subscription_count()
        and traj_pub.get_subscription_count()
        and rig.count_publishers("/crane/drive_force")
    ):
        executor.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise RuntimeError("drive node never connected")
    lat = []
    for k in range(steps + 50):
        ns = k * 10_000_000
        st = TrolleyState(rope_length=10.0)
        st.header.stamp.sec, st.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        ref = VelocityReference(trolley_velocity=0.5, source="shaper", active=True)
        ref.header.stamp = st.header.stamp
        idle = VelocityReference(source="trajectory")
        idle.header.stamp = st.header.stamp
        sway = SwayAngle(status=SwayAngle.STATUS_FRESH)
        sway.header.stamp = st.header.stamp
        state_pub.publish(st)
        sway_pub.publish(sway)
        shaper_pub.publish(ref)
        executor.spin_once(timeout_sec=0.0)
        t0 = time.perf_counter()
        traj_pub.publish(idle)
        limit = time.monotonic() + 5
        while ns not in arrived:
            executor.spin_once(timeout_sec=0.01)
            if time.monotonic() > limit:
                raise RuntimeError(f"no force for step {k}")
        if k >= 50:  # warm-up excluded
            lat.append(arrived[ns] - t0)
    rig.destroy_node()
    return np.array(lat) * 1e3


def main() -> None:
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 100)))
    from crane_bringup.paths import use_dds_defaults

    use_dds_defaults()
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from crane_drive.drive_node import DriveNode

    results = {}
    ctx = Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    drive = DriveNode(
        context=ctx,
        parameter_overrides=[
            Parameter("lockstep", value=True),
            Parameter("lockstep_timeout", value=10.0),
            Parameter("reference_writers", value=["bench_rig"]),
        ],
    )
    results["one_process_ms"] = _measure(ctx, ex, [drive], STEPS)
    ex.shutdown()
    drive.destroy_node()
    ctx.try_shutdown()

    proc = subprocess.Popen(
        [
            str(Path(sys.executable).parent / "drive_node"),
            "--ros-args",
            "-p",
            "lockstep:=true",
            "-p",
            "lockstep_timeout:=10.0",
            "-p",
            "reference_writers:=[bench_rig]",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        ctx = Context()
        rclpy.init(context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        results["two_processes_ms"] = _measure(ctx, ex, [], STEPS)
        ex.shutdown()
        ctx.try_shutdown()
    finally:
        proc.terminate()
        proc.wait(timeout=10)

    figures = {}
    for name, lat in results.items():
        figures[name] = {
            "median": float(np.median(lat)),
            "p99": float(np.percentile(lat, 99)),
            "samples": int(len(lat)),
        }
        print(
            f"drive latency, {name.replace('_ms', '').replace('_', ' ')}: median "
            f"{figures[name]['median']:.3f} ms, p99 {figures[name]['p99']:.3f} ms "
            f"({len(lat)} steps)"
        )
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "bench_drive.json").write_text(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
