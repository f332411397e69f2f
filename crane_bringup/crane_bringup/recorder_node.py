"""crane-record: record the crane topics into a rosbag2 MCAP bag (a node in its own process).

    crane-record DIR [--namespace /crane] [--flush-interval 1.0] [--ros-args ...]

Subscribes to every crane topic (docs/design.md §4) with the QoS its publisher uses, takes the
serialized messages as they come (no deserialize/serialize round trip) and writes them with
their header stamps as log times. Every ``--flush-interval`` wall seconds the pending chunk is
written out, so a SIGKILL loses at most that much; SIGINT or SIGTERM closes the bag properly
(summary, footer, metadata.yaml).
"""

from __future__ import annotations

import argparse
import functools
import struct
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from crane_bringup.bag import BagWriter, crane_topics
from crane_bringup.graph import CONTROL_TOPICS
from crane_common.ros import (
    COMMAND_QOS,
    CONTROL_QOS,
    OK,
    Diagnostics,
    make_executor,
    profiled,
    signals_deferred,
    spin_until_stopped,
    stop_on_signals,
    wall_timer,
)

# The recorder is not in the lockstep ring and must never drop what reached it: KEEP_ALL.
# A KEEP_LAST reader that falls behind by its depth drops the oldest samples it has already
# acknowledged (a replay at --rate 50 under load lost 19 of 24 thousand messages with
# depth 1000); a KEEP_ALL reader acknowledges only what it keeps, so the writer holds and
# resends the rest (the writer's own history is then the limit).
_RECORD_CONTROL_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=CONTROL_QOS.reliability,
    durability=CONTROL_QOS.durability,
)

# The operator's commands: volatile, as the stages read them (COMMAND_QOS).
_RECORD_COMMAND_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=COMMAND_QOS.reliability,
    durability=COMMAND_QOS.durability,
)

# Topics not on the control path: volatile, as their publishers offer them.
_OTHER_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)

#: on a stop, keep taking what has already arrived until nothing came for this long [s]
DRAIN_QUIET_S = 0.3
DRAIN_MAX_S = 4.0  # inside the 5 s a supervisor gives a SIGINT before its SIGTERM
_CONTROL = {*CONTROL_TOPICS, "clock"}


def message_class(msgtype: str):
    pkg, _, name = msgtype.split("/")
    module = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(module, name)


def stamp_of(cdr: bytes, msgtype: str) -> int:
    """Log time [ns] of a serialized message: its header stamp (or /clock's clock).

    Every recorded type starts with a builtin_interfaces/Time (the header's stamp, or the
    clock itself), right after the 4-byte CDR encapsulation header: two 32-bit ints, sec and
    nanosec, little-endian in the encapsulation rclpy uses. MarkerArray and DiagnosticArray
    start with other fields, so their stamps come from a deserialized copy instead.
    """
    sec, nanosec = struct.unpack_from("<iI", cdr, 4)
    return sec * 1_000_000_000 + nanosec


class Recorder(Node):
    def __init__(
        self,
        out: Path,
        namespace: str,
        flush_interval_s: float,
        scenario: Path | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__("recorder", namespace=namespace, **kwargs)
        self.bag = BagWriter(out)
        if scenario is not None:
            # The report reads the cycle's phases and goals from here.
            self.bag.set_metadata("crane.scenario", scenario.read_text())
        self.topics = crane_topics(namespace)
        self.counts: dict[str, int] = dict.fromkeys(self.topics, 0)
        self.repeats = 0  # re-sent lockstep steps, recorded once
        self._last: dict[str, bytes] = {}  # per control topic, the last message taken
        self._recorded_subs: dict[str, Any] = {}
        self._repeatable: set[str] = set()
        for topic, msgtype in self.topics.items():
            name = topic.rsplit(f"{namespace}/", 1)[-1].lstrip("/")
            qos = (
                _RECORD_COMMAND_QOS
                if name == "joystick"
                else _RECORD_CONTROL_QOS
                if name in _CONTROL
                else _OTHER_QOS
            )
            self._recorded_subs[topic] = self.create_subscription(
                message_class(msgtype),
                topic,
                functools.partial(self._on_message, topic, msgtype),  # called with the CDR
                qos,
                raw=True,
            )
            if name in _CONTROL:
                self._repeatable.add(topic)
        wall_timer(self, flush_interval_s, self.bag.flush)
        # Its own status on /diagnostics (what it has written); bringup starts the scenario
        # clock only once every writer of the graph has matched it (the topics are volatile).
        self._status_name = f"{self.get_namespace().rstrip('/')}/{self.get_name()}"
        self.own_statuses = 0  # its own /diagnostics statuses heard and left out of the bag
        self.diagnostics = Diagnostics(self, self._report)

    def _report(self):
        writers = {
            f"writers {t}": sub.get_publisher_count() for t, sub in self._recorded_subs.items()
        }
        values = {"messages": sum(self.counts.values()), "repeats_dropped": self.repeats}
        return OK, "recording", {**values, **dict(sorted(writers.items()))}

    def _on_message(self, topic: str, msgtype: str, cdr: bytes) -> None:
        if topic in self._repeatable:
            # A lockstep step re-sent (crane_common.lockstep.AnswerCache) comes again byte
            # for byte, stamp included; a bag holds each step once.
            if cdr == self._last.get(topic):
                self.repeats += 1
                return
            self._last[topic] = bytes(cdr)
        if msgtype.endswith(("MarkerArray", "DiagnosticArray")):
            from rclpy.serialization import deserialize_message

            msg = deserialize_message(cdr, message_class(msgtype))
            if hasattr(msg, "status") and all(s.name == self._status_name for s in msg.status):
                self.own_statuses += 1
                return  # its own status: the bag holds the graph's, not the recorder's
            stamp = (
                msg.header.stamp
                if hasattr(msg, "header")
                else msg.markers[0].header.stamp
                if msg.markers
                else None
            )
            log_ns = stamp.sec * 1_000_000_000 + stamp.nanosec if stamp else 0
        else:
            log_ns = stamp_of(cdr, msgtype)
        self.counts[topic] += 1
        self.bag.write_raw(topic, msgtype, log_ns, bytes(cdr))


def _drain(executor: Executor, node: Recorder) -> None:
    """Write what is already queued when told to stop (a recorder behind its publishers
    would otherwise drop the tail of a run), until nothing has come for DRAIN_QUIET_S."""
    start = quiet_since = time.monotonic()
    seen = sum(node.counts.values())
    while rclpy.ok() and time.monotonic() - start < DRAIN_MAX_S:
        executor.spin_once(timeout_sec=0.05)
        now, total = time.monotonic(), sum(node.counts.values())
        if total != seen:
            seen, quiet_since = total, now
        elif now - quiet_since >= DRAIN_QUIET_S:
            return


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(prog="crane-record", description=__doc__.split("\n")[0])
    parser.add_argument("out", type=Path, help="bag directory to create (must not exist)")
    parser.add_argument("--namespace", default="/crane")
    parser.add_argument("--scenario", type=Path, help="scenario file to keep in the bag")
    parser.add_argument(
        "--flush-interval",
        type=float,
        default=1.0,
        help="wall seconds between flushes to disk (default 1.0)",
    )
    args = parser.parse_args(remove_ros_args(argv)[1:])
    if args.out.exists():
        parser.error(f"{args.out} exists already; a bag is never overwritten")
    stop = stop_on_signals()
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = Recorder(args.out, args.namespace, args.flush_interval, args.scenario)
        # The events executor, as the nodes use: with rclpy's SingleThreadedExecutor the
        # recorder's per-message overhead took a core's share from the lockstep ring
        # (paper-001 recorded: 1.16-1.38x real time against 1.53-1.57x, side by side).
        executor = make_executor("events")
        executor.add_node(node)
        with profiled("recorder"):
            spin_until_stopped(executor, stop)
        _drain(executor, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            with signals_deferred():  # a second Ctrl-C must not cut the metadata short
                node.bag.close()
            print(f"crane-record: wrote {sum(node.counts.values())} messages to {args.out}")
            for topic, n in sorted(node.counts.items()):
                print(f"  {topic:<40} {n:>8}")
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
