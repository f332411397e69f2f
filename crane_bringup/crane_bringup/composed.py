"""crane-composed: the four stages of the graph in one process, on one executor.

    crane-composed [--ros-args -r __ns:=/crane --params-file FILE ...]

What a ROS 2 component container does for C++ nodes: the plant, the shaper, the trajectory
node and the drive bridge are made in one process and spun by one events executor, with
the same parameters (the params files' ``/**/plant:`` ... sections still address each by
name) and the same topics, so the graph looks the same to every tool. Fast DDS delivers
between endpoints of one process without the transport, which is where a lockstep step's
time went (bench/bench_profile.py: a publish cost the plant about 0.45 ms, mostly
delivery to the other processes). ``crane-bringup --composed`` starts it instead of the
four processes.

The price is isolation: one stage that dies takes the others with it, so the plant cannot
quick-stop on a lost drive as it does when the drive is a process of its own. That is why
the separate processes stay the default (README, "Time and lockstep").
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from crane_common.ros import (
    make_executor,
    profiled,
    spin_until_stopped,
    stop_on_signals,
)


def stage_factories() -> list[Callable[[], Node]]:
    """The graph's nodes, in the order the separate processes are started."""
    from crane_drive.drive_node import DriveNode
    from crane_shaper.shaper_node import ShaperNode
    from crane_sim.plant_node import PlantNode
    from crane_trajectory.trajectory_node import TrajectoryNode

    return [PlantNode, ShaperNode, TrajectoryNode, DriveNode]


def main(args: list[str] | None = None) -> int:
    stop = stop_on_signals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[Node] = []
    try:
        for factory in stage_factories():
            nodes.append(factory())
        # the plant's ``executor`` parameter chooses, as each process's own would
        executor = make_executor(nodes[0].get_parameter("executor").value)
        for node in nodes:
            executor.add_node(node)
        with profiled("composed"):
            spin_until_stopped(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
