"""crane-bag: look at, replay and report recorded crane runs.

    crane-bag info DIR                 topics, types, counts, duration (also of a killed bag)
    crane-bag play DIR [--rate R] [--clock] [--namespace NS] [--wait-for N]
                   [--wait-timeout S] [--ack-timeout S]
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


#: the player's publishers: reliable and volatile like the graph's (a `ros2 topic echo`
#: sees what is played now), with a history deep enough that a slow subscriber (a recorder
#: on a loaded machine) is never overtaken (a reliable writer drops its oldest
#: unacknowledged message when the history is full); --wait-for holds the first message
#: until DDS has matched the subscribers
PLAY_QOS_DEPTH = 20_000


def _play(args) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from crane_bringup.recorder_node import message_class

    if not args.rate > 0:
        raise BagError(f"--rate must be > 0, got {args.rate}")
    if args.wait_for < 0 or not args.wait_timeout >= 0:
        raise BagError("--wait-for and --wait-timeout must be >= 0")
    messages = list(read_messages(args.bag, raw=True))
    if not messages:
        raise BagError(f"{args.bag}: no messages to play")
    qos = QoSProfile(
        depth=PLAY_QOS_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )

    def target(topic: str) -> str:
        if args.namespace and topic.startswith("/crane/"):
            return args.namespace.rstrip("/") + topic[len("/crane") :]
        return topic

    rclpy.init()
    node = Node("crane_bag_play")
    code = 0
    sent: dict[str, int] = {}
    try:
        # every publisher first, so that subscribers can match before the first message
        pubs = {}
        for m in messages:
            topic = target(m.topic)
            if topic == "/clock" and args.clock:
                continue  # generated from the log times instead
            if topic not in pubs:
                pubs[topic] = node.create_publisher(message_class(m.msgtype), topic, qos)
        clock_pub = node.create_publisher(Clock, "/clock", qos) if args.clock else None
        every = list(pubs.values()) + ([clock_pub] if clock_pub is not None else [])
        deadline = time.monotonic() + args.wait_timeout
        while args.wait_for and time.monotonic() < deadline:
            if all(p.get_subscription_count() >= args.wait_for for p in every):
                break
            time.sleep(0.02)
        short = sorted(p.topic_name for p in every if p.get_subscription_count() < args.wait_for)
        if short:
            print(
                f"crane-bag: warning: after {args.wait_timeout:g} s fewer than "
                f"{args.wait_for} subscriber(s) matched on {', '.join(short)}; playing anyway",
                file=sys.stderr,
            )
        t0_bag = messages[0].log_time_ns
        t0_wall = time.monotonic()
        for m in messages:
            topic = target(m.topic)
            pub = pubs.get(topic)
            if pub is None:
                continue
            due = t0_wall + (m.log_time_ns - t0_bag) / 1e9 / args.rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if clock_pub is not None:
                clock = Clock()
                clock.clock.sec, clock.clock.nanosec = divmod(m.log_time_ns, 1_000_000_000)
                clock_pub.publish(clock)
            pub.publish(m.msg)
            sent[topic] = sent.get(topic, 0) + 1
        # never end before the subscribers have everything: the last messages were lost
        # when the process exited right after its last publish
        unacked = [
            p.topic_name
            for p in every
            if not p.wait_for_all_acked(Duration(seconds=args.ack_timeout))
        ]
        total = sum(sent.values())
        print(f"crane-bag: played {total} messages on {len(sent)} topics")
        for topic, n in sorted(sent.items()):
            print(f"  {topic:<40} {n:>8}")
        if unacked:
            print(
                f"crane-bag: NOT acknowledged within {args.ack_timeout:g} s on "
                f"{', '.join(sorted(unacked))}: a subscriber may have lost messages",
                file=sys.stderr,
            )
            code = 1
    except KeyboardInterrupt:
        code = 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code


def _report(args) -> int:
    from crane_bringup.metrics import format_summary
    from crane_bringup.report import report

    out = args.out or Path(args.bags[0]).with_name(Path(args.bags[0]).name + "-report")
    metrics = report(args.bags, out)
    for label, m in metrics.items():
        if not args.quiet:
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
    s.add_argument("bag", type=Path, help="bag directory (or a killed recording's .mcap)")
    s.add_argument("--json", action="store_true", help="print the info as JSON")
    s.set_defaults(func=_info)
    s = sub.add_parser("play", help="publish the recorded messages with their timing")
    s.add_argument("bag", type=Path, help="bag directory to play")
    s.add_argument(
        "--rate", type=float, default=1.0, help="speed-up over the recorded timing (default 1)"
    )
    s.add_argument("--clock", action="store_true", help="publish /clock from the log times")
    s.add_argument("--namespace", help="replay /crane/* topics under this namespace")
    s.add_argument(
        "--wait-for",
        type=int,
        default=1,
        metavar="N",
        help="before playing, wait until N subscribers have matched every topic (default 1)",
    )
    s.add_argument(
        "--wait-timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="give up waiting for subscribers after S seconds and play (default 10)",
    )
    s.add_argument(
        "--ack-timeout",
        type=float,
        default=30.0,
        metavar="S",
        help="at the end, wait up to S seconds for every subscriber's acknowledgement",
    )
    s.set_defaults(func=_play)
    s = sub.add_parser("report", help="metrics JSON and plots")
    s.add_argument("bags", type=Path, nargs="+", metavar="DIR", help="one bag, or two to overlay")
    s.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="where metrics.json and report.png go (default: FIRST-BAG-report beside it)",
    )
    s.add_argument(
        "--quiet", action="store_true", help="print only where the files went, not the tables"
    )
    s.set_defaults(func=_report)
    s = sub.add_parser("recover", help="rewrite a killed recording as a clean bag")
    s.add_argument("bag", type=Path, help="the killed recording's bag directory")
    s.add_argument("out", type=Path, help="new bag directory to write (must not exist)")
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
