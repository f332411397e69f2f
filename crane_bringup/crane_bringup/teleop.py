"""crane-teleop: drive the crane from a terminal keyboard (publishes ``joystick``).

    crane-teleop [--namespace /crane] [--rate 20] [--step 0.25]

Arrow keys: left/right trolley, up/down gantry (each press one ``--step`` of demand, up to
+-1); Page Up / Page Down: hoist up / down; space: hold or release the dead-man (enable);
0: all demands to zero; q: quit (sends enable false first, so the crane stops sway-free).
A demand is held until changed; the message goes out at ``--rate`` Hz, so the shaper's
joystick timeout only fires if this program dies.
"""

from __future__ import annotations

import argparse
import curses
import sys
from dataclasses import dataclass, replace

KEY_ACTIONS = {
    curses.KEY_RIGHT: ("trolley", +1),
    curses.KEY_LEFT: ("trolley", -1),
    curses.KEY_UP: ("gantry", +1),
    curses.KEY_DOWN: ("gantry", -1),
    curses.KEY_PPAGE: ("hoist", -1),
    curses.KEY_NPAGE: ("hoist", +1),
}


@dataclass(frozen=True)
class TeleopState:
    trolley: float = 0.0
    gantry: float = 0.0
    hoist: float = 0.0
    enable: bool = False
    quit: bool = False


def on_key(state: TeleopState, key: int, step: float) -> TeleopState:
    """The state after one key press (pure, so it is tested without a terminal)."""
    if key in KEY_ACTIONS:
        axis, sign = KEY_ACTIONS[key]
        value = round(getattr(state, axis) + sign * step, 6)
        return replace(state, **{axis: max(-1.0, min(1.0, value))})
    if key == ord(" "):
        return replace(state, enable=not state.enable)
    if key == ord("0"):
        return replace(state, trolley=0.0, gantry=0.0, hoist=0.0)
    if key in (ord("q"), ord("Q")):
        return replace(state, enable=False, quit=True)
    return state


class JoystickSender:
    """Publishes a :class:`TeleopState` as the operator's ``JoystickCommand`` on ``joystick``
    (COMMAND_QOS: reliable, volatile), stamped with the node's clock."""

    def __init__(self, node) -> None:
        from crane_common.ros import COMMAND_QOS
        from crane_interfaces.msg import JoystickCommand

        self._node = node
        self._msg_type = JoystickCommand
        self.publisher = node.create_publisher(JoystickCommand, "joystick", COMMAND_QOS)

    def send(self, s: TeleopState) -> None:
        msg = self._msg_type(trolley=s.trolley, gantry=s.gantry, hoist=s.hoist, enable=s.enable)
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self.publisher.publish(msg)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="crane-teleop",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--namespace", default="/crane", help="the crane's namespace (default /crane)")
    p.add_argument(
        "--rate",
        type=float,
        default=20.0,
        help="joystick messages per second [Hz] (default 20; the shaper's joystick_timeout "
        "stops the crane if they stop coming)",
    )
    p.add_argument(
        "--step",
        type=float,
        default=0.25,
        help="demand added per arrow key press, as a fraction of full speed, in (0, 1] "
        "(default 0.25)",
    )
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    if not (0 < args.step <= 1) or not args.rate > 0:
        p.error("--step must be in (0, 1] and --rate > 0")
    import rclpy
    from rclpy.node import Node

    rclpy.init()
    node = Node("teleop", namespace=args.namespace)
    send = JoystickSender(node).send

    def loop(screen) -> None:
        screen.timeout(int(1000 / args.rate))
        state = TeleopState()
        while not state.quit:
            screen.erase()
            screen.addstr(
                0,
                0,
                "crane-teleop: arrows trolley/gantry, PgUp/PgDn hoist, "
                "space dead-man, 0 zero, q quit",
            )
            screen.addstr(
                2,
                0,
                f"trolley {state.trolley:+.2f}  gantry {state.gantry:+.2f}  "
                f"hoist {state.hoist:+.2f}  enable {'ON ' if state.enable else 'off'}",
            )
            screen.refresh()
            key = screen.getch()
            if key != -1:
                state = on_key(state, key, args.step)
            send(state)
            rclpy.spin_once(node, timeout_sec=0.0)
        send(state)  # enable false: the shaper stops the crane sway-free

    try:
        curses.wrapper(loop)
    except KeyboardInterrupt:
        send(TeleopState())
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
