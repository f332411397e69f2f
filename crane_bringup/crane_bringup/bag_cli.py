"""crane-bag: look at, replay and report recorded crane runs.

    crane-bag info DIR                 topics, types, counts, duration (also of a killed bag)
    crane-bag play DIR [--rate R] [--clock] [--namespace NS]
                                       publish the messages with their original timing
    crane-bag report DIR [DIR2] [--out OUT]
                                       metrics.json and report.png (two runs overlaid)
    crane-bag recover DIR OUT          rewrite what a killed recording holds as a clean bag

Errors (a missing, truncated-beyond-repair or corrupt bag) are one line naming the file and
what is wrong, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from crane_bringup.bag import BagError, info, read_messages, recover
from crane_bringup.metrics import to_json


def _info(args) -> int:
    data = info(args.bag)
    if not data["closed_cleanly"]:
        print(
            f"crane-bag: warning: {data['path']} was not closed cleanly (no metadata.yaml; "
            "a killed or truncated recording): showing the messages that can be read",
            file=sys.stderr,
        )
    if args.json:
        print(to_json(data))
        return 0
    state = (
        "closed cleanly"
        if data["closed_cleanly"]
        else (
            "NOT closed cleanly (no metadata.yaml): showing what was flushed; "
            "`crane-bag recover` rewrites it as a clean bag"
        )
    )
    print(f"bag:      {data['path']} ({state})")
    print(f"duration: {data['duration_s']:.3f} s from t = {data['start_s']:.3f} s")
    print(f"messages: {data['messages']}")
    for topic, t in data["topics"].items():
        print(f"  {topic:<40} {t['msgtype']:<45} {t['count']:>8}")
    return 0


def _play(args) -> int:
    import rclpy
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from crane_bringup.recorder_node import _message_class
    from crane_common.ros import CONTROL_PUB_QOS

    if not args.rate > 0:
        raise BagError(f"--rate must be > 0, got {args.rate}")
    messages = list(read_messages(args.bag, raw=True))
    if not messages:
        raise BagError(f"{args.bag}: no messages to play")
    rclpy.init()
    node = Node("crane_bag_play")
    pubs = {}
    clock_pub = node.create_publisher(Clock, "/clock", CONTROL_PUB_QOS) if args.clock else None
    try:
        t0_bag = messages[0].log_time_ns
        t0_wall = time.monotonic()
        for m in messages:
            topic = m.topic
            if args.namespace and topic.startswith("/crane/"):
                topic = args.namespace.rstrip("/") + topic[len("/crane") :]
            if topic == "/clock" and clock_pub is not None:
                continue  # generated below from the log times instead
            pub = pubs.get(topic)
            if pub is None:
                pub = pubs[topic] = node.create_publisher(
                    _message_class(m.msgtype), topic, CONTROL_PUB_QOS
                )
            due = t0_wall + (m.log_time_ns - t0_bag) / 1e9 / args.rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if clock_pub is not None:
                clock = Clock()
                clock.clock.sec, clock.clock.nanosec = divmod(m.log_time_ns, 1_000_000_000)
                clock_pub.publish(clock)
            pub.publish(m.msg)
        print(f"crane-bag: played {len(messages)} messages")
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _report(args) -> int:
    from crane_bringup.metrics import format_summary
    from crane_bringup.report import report

    out = args.out or Path(args.bags[0]).with_name(Path(args.bags[0]).name + "-report")
    metrics = report(args.bags, out)
    for label, m in metrics.items():
        print(format_summary(label, m))
    print(f"crane-bag: wrote {out / 'metrics.json'} and {out / 'report.png'}")
    return 0


def _recover(args) -> int:
    n = recover(args.bag, args.out)
    print(f"crane-bag: recovered {n} messages into {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="crane-bag", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("info", help="topics, types, counts, duration")
    s.add_argument("bag", type=Path)
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_info)
    s = sub.add_parser("play", help="publish the recorded messages with their timing")
    s.add_argument("bag", type=Path)
    s.add_argument("--rate", type=float, default=1.0)
    s.add_argument("--clock", action="store_true", help="publish /clock from the log times")
    s.add_argument("--namespace", help="replay /crane/* topics under this namespace")
    s.set_defaults(func=_play)
    s = sub.add_parser("report", help="metrics JSON and plots")
    s.add_argument("bags", type=Path, nargs="+", metavar="DIR")
    s.add_argument("--out", type=Path)
    s.set_defaults(func=_report)
    s = sub.add_parser("recover", help="rewrite a killed recording as a clean bag")
    s.add_argument("bag", type=Path)
    s.add_argument("out", type=Path)
    s.set_defaults(func=_recover)
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    if args.command == "report" and len(args.bags) > 2:
        p.error("report takes one bag or two to overlay")
    try:
        return args.func(args)
    except BagError as exc:
        print(f"crane-bag: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"crane-bag: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
