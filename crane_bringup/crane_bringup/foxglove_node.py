"""crane-foxglove: serve the crane's topics live to the Foxglove app (a node of its own).

    crane-foxglove [--namespace /crane] [--host 127.0.0.1] [--port 8765] [--ros-args ...]

A Foxglove WebSocket server (the Foxglove SDK's, ``foxglove-sdk``) with one channel per crane
topic, advertised with its ROS 2 schema (``ros2msg``: the message definition with its
dependencies, as MCAP files carry it) and CDR message encoding. The serialized messages are
forwarded as they come, with their header stamps as log times (simulated time in
simulation), so the app decodes them exactly as it decodes our bags.

Read-only: the server advertises no capability (no client publishing, no parameters, no
services), so a viewer cannot move the crane. It binds 127.0.0.1 unless ``--host`` says
otherwise. Its subscriptions are BEST_EFFORT with a short history: a slow viewer loses
frames, it never holds up the lockstep ring or the drive.
"""

from __future__ import annotations

import argparse
import functools
import sys

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from crane_bringup.bag import crane_topics, typestore
from crane_bringup.recorder_node import message_class, stamp_of
from crane_common.ros import run

DEFAULT_PORT = 8765
_VIEW_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
# Types whose first field is not a stamp (the recorder's rule): logged at receive time.
_NO_LEADING_STAMP = ("MarkerArray", "DiagnosticArray")


def ros2msg_schema(msgtype: str, store=None) -> bytes:
    """The ``ros2msg`` schema of a type: its definition, then each dependency's after a
    line of '=' and ``MSG: <type>`` (what Foxglove and MCAP decoders expect)."""
    text, _digest = (store or typestore()).generate_msgdef(msgtype, ros_version=2)
    return text.encode()


class FoxgloveBridge(Node):
    def __init__(self, namespace: str, host: str, port: int) -> None:
        super().__init__("foxglove_bridge", namespace=namespace)
        import foxglove

        store = typestore()
        self.channels = {}
        self.counts: dict[str, int] = {}
        for topic, msgtype in crane_topics(namespace).items():
            schema = foxglove.Schema(
                name=msgtype, encoding="ros2msg", data=ros2msg_schema(msgtype, store)
            )
            self.channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr")
            self.counts[topic] = 0
            self.create_subscription(
                message_class(msgtype),
                topic,
                functools.partial(self._forward, topic, msgtype),  # called with the CDR
                _VIEW_QOS,
                raw=True,
            )
        # The server only once every channel exists: a client that connected while they were
        # being made was sent a channel, subscribed to it at once and was told "Unknown
        # channel ID" (1 of 6 test runs), and then saw none of its messages.
        self.server = foxglove.start_server(name="crane", host=host, port=port, capabilities=[])
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{host}:{self.server.port} (read-only), "
            f"{len(self.channels)} channels"
        )

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()

    def _forward(self, topic: str, msgtype: str, cdr: bytes) -> None:
        self.counts[topic] += 1
        if msgtype.endswith(_NO_LEADING_STAMP):
            self.channels[topic].log(bytes(cdr))
        else:
            self.channels[topic].log(bytes(cdr), log_time=stamp_of(cdr, msgtype))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    p = argparse.ArgumentParser(prog="crane-foxglove", description=__doc__.split("\n\n")[0])
    p.add_argument("--namespace", default="/crane", help="the crane's namespace")
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1: this machine only; 0.0.0.0 for every "
        "interface, which lets anyone on the network watch)",
    )
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT})")
    args = p.parse_args(remove_ros_args(argv)[1:])
    run(lambda: FoxgloveBridge(args.namespace, args.host, args.port), argv, "events")
    return 0


if __name__ == "__main__":
    sys.exit(main())
