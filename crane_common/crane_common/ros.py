"""rclpy glue shared by the crane nodes: declared parameters, diagnostics, main()."""

from __future__ import annotations

import contextlib
import gc
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any, TypeVar

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.timer import Timer

from crane_common.params import ParamSpec

T = TypeVar("T")

# Control-path topics (states, sway, references, forces, /clock): a reliable, volatile
# stream, ROS's default apart from the depth, so that a default-QoS subscriber (`ros2 topic
# echo`, a user's node) matches and sees the current step, never a replay of old ones (a
# TRANSIENT_LOCAL writer made the CLI copy its durability and print messages up to 10 s
# old). RELIABLE: every step matters and a stage waits for it in lockstep. What
# TRANSIENT_LOCAL used to cover, a step published before DDS had matched a reader, lockstep
# covers by other means (docs/design.md §2): the plant re-sends a step that stays unanswered
# and each stage re-sends its answer to a repeated step; every node reports its writers'
# DDS matches (Diagnostics), and the scenario clock starts only once all are matched.
# Depth 100 for subscriptions: a stage keeps at most that many unread steps.
CONTROL_QOS = QoSProfile(
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# The control-path publishers keep a deeper history. A reliable reader that falls behind by
# more than the writer's history loses messages (KEEP_LAST drops the oldest even when a
# reader has not acknowledged it), and the recorder (and a user's tools) are outside the
# lockstep ring, which runs at ~450 steps/s. Measured on paper-000: a recorder stopped for
# 1 s lost ~280 of every topic's 3001 messages with a history of 100, none with 1000 (2 s).
# Volatile, this history serves only readers already matched (resends), not late joiners.
CONTROL_PUB_QOS = QoSProfile(
    depth=1000,
    reliability=CONTROL_QOS.reliability,
    durability=CONTROL_QOS.durability,
)

# Operator commands (``joystick``). VOLATILE, so that any publisher matches: ``ros2 topic
# pub`` and joystick bridges publish with ROS's default QoS (reliable, volatile), which a
# TRANSIENT_LOCAL subscription refuses (incompatible durability; only the node's log said
# why). Volatile also means a stage that joins late never acts on a stale, latched command.
# RELIABLE: the lockstep player sends one per step and each is waited for; bringup starts
# the clock only once DDS has matched the player's joystick writer to every such reader.
COMMAND_QOS = QoSProfile(
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# The MoveTo action's services (server side, and our clients): deep queues, so that a burst
# of requests in flight (a cancel storm) is answered, not dropped past the default depth 10.
ACTION_SERVICE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)

# How often a node checks its lockstep barrier for a step that waited past its timeout [s,
# wall]. The timeouts are around a second; checking faster only wakes the executor for
# nothing on every step.
WATCH_PERIOD_S = 0.05

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    unit = f" [{spec.unit}]" if spec.unit else ""
    choices = f" One of: {', '.join(spec.choices)}." if spec.choices else ""
    desc = ParameterDescriptor(
        description=f"{spec.description}{unit}.{choices}",
        read_only=spec.read_only,
        # where `ros2 param describe` prints "Constraints:" (ranges have their own fields)
        additional_constraints=f"one of: {', '.join(spec.choices)}" if spec.choices else "",
    )
    if isinstance(spec.default, float) and (spec.min is not None or spec.max is not None):
        desc.floating_point_range = [
            FloatingPointRange(
                from_value=float(spec.min if spec.min is not None else -1e300),
                to_value=float(spec.max if spec.max is not None else 1e300),
            )
        ]
    elif isinstance(spec.default, int) and not isinstance(spec.default, bool):
        if spec.min is not None or spec.max is not None:
            desc.integer_range = [
                IntegerRange(
                    from_value=int(spec.min if spec.min is not None else -(2**62)),
                    to_value=int(spec.max if spec.max is not None else 2**62),
                )
            ]
    return desc


class ValidatedParameters:
    """Declare parameters from specs; validate every change, then commit it.

    ``build(values)`` turns the full set of values into whatever the node runs on (a core's
    frozen dataclass, a new shaper, ...) and raises ValueError with the reason when they do
    not make one; ``commit(built)`` swaps it in. A change is accepted only if both the
    per-parameter checks and ``build`` pass, so a refused value leaves the node as it was.
    """

    def __init__(
        self,
        node: Node,
        specs: Iterable[ParamSpec],
        build: Callable[[dict[str, Any]], T],
        commit: Callable[[T], None],
    ) -> None:
        self._specs = {spec.name: spec for spec in specs}
        self._build = build
        self._commit = commit
        self.values: dict[str, Any] = {}
        for spec in self._specs.values():
            value = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
            reason = spec.check(value)
            if reason:
                raise ValueError(f"parameter {reason}")
            self.values[spec.name] = value
        # Initial values (defaults, params file, --ros-args -p) go through the same gate.
        commit(build(dict(self.values)))
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        candidate = dict(self.values)
        for param in params:
            spec = self._specs.get(param.name)
            if spec is None:
                continue  # use_sim_time and other parameters not ours
            reason = spec.check(param.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            candidate[param.name] = param.value
        try:
            built = self._build(candidate)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._commit(built)
        self.values = candidate
        return SetParametersResult(successful=True)


def level_byte(level: int | bytes) -> bytes:
    """A diagnostic level (0 OK, 1 WARN, 2 ERROR, 3 STALE) as the ``byte`` the field holds.

    The cores speak ints; DiagnosticStatus.level is a ``byte`` field, which takes ``bytes``
    (an int there went out as garbage levels such as 45 or 129).
    """
    value = level[0] if isinstance(level, bytes | bytearray) else int(level)
    if not 0 <= value <= 3:
        raise ValueError(f"diagnostic level {level!r} is not 0 (OK) .. 3 (STALE)")
    return bytes([value])


# ROS's own topics, not the graph's: their matches are not reported
_UNWATCHED_TOPICS = frozenset({"/diagnostics", "/rosout", "/parameter_events"})


class Diagnostics:
    """Publishes this node's status on /diagnostics (diagnostic_msgs) once a second.

    ``report()`` returns (level, message, key values); counters of rejected inputs and
    missed steps go in the key values so a user sees them with their usual tools.
    """

    def __init__(
        self,
        node: Node,
        report: Callable[[], tuple[int, str, Mapping[str, Any]]],
        period_s: float = 1.0,
    ) -> None:
        self._node = node
        self._report = report
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._name = f"{node.get_namespace().rstrip('/')}/{node.get_name()}"
        # Wall clock: diagnostics keep coming while a lockstep simulation is paused.
        node.create_timer(period_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))
        # Each publisher's count of readers DDS has matched (``matched <topic>``), said at
        # once when it changes: the control topics are volatile, and bringup starts the
        # scenario clock only once every writer has matched every reader of the graph.
        self.matched: dict[str, int] = {}
        wall_timer(node, WATCH_PERIOD_S, self._check_matched)

    def _check_matched(self) -> None:
        matched = {
            pub.topic_name: pub.get_subscription_count()
            for pub in self._node.publishers
            if pub.topic_name not in _UNWATCHED_TOPICS
        }
        if matched != self.matched:
            self.matched = matched
            self.publish()

    def publish(self) -> None:
        level, message, values = self._report()
        values = {**values, **{f"matched {t}": n for t, n in sorted(self.matched.items())}}
        status = DiagnosticStatus(
            level=level_byte(level),
            name=self._name,
            message=message,
            hardware_id=self._name,
            values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()],
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(array)


class RecentIncrease:
    """Whether a running count went up within the last ``window_s`` seconds.

    For /diagnostics: a count of rejected inputs only grows, and a WARN for it must clear
    once the rejections stop (a single bad joystick message warned forever before).

    >>> r = RecentIncrease(window_s=5.0)
    >>> r.update(0, now_s=0.0), r.update(1, now_s=1.0), r.update(1, now_s=5.9), r.update(1, 6.1)
    (False, True, True, False)
    """

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self._count = 0
        self._changed_s: float | None = None

    def update(self, count: int, now_s: float) -> bool:
        if count > self._count:
            self._count, self._changed_s = count, now_s
        return self._changed_s is not None and now_s - self._changed_s < self.window_s


# What rmw reports as a writer's node name before discovery has named its node.
UNNAMED_NODE = "_NODE_NAME_UNKNOWN_"


def publisher_names(node: Node, topic: str) -> list[str]:
    """The nodes publishing on ``topic`` (relative names resolved as the node resolves
    them), as sorted ``/namespace/name`` strings, from the graph."""
    return sorted(
        f"{i.node_namespace.rstrip('/')}/{i.node_name}"
        for i in node.get_publishers_info_by_topic(node.resolve_topic_name(topic))
    )


def declare_trusted_nodes(
    node: Node, name: str, default: Iterable[str], description: str
) -> frozenset[str]:
    """A read-only string-array parameter of node names, resolved to ``/namespace/name``.

    A relative name (``shaper``) is in the node's own namespace, an absolute one
    (``/joy_node``) as written. Read-only: only the launch sets it, not a running peer's
    ``ros2 param set`` (whoever could set it could let themselves in).
    """
    desc = ParameterDescriptor(
        description=description,
        type=ParameterType.PARAMETER_STRING_ARRAY,
        read_only=True,
    )
    names = node.declare_parameter(name, list(default), desc).value
    ns = node.get_namespace().rstrip("/")
    resolved = set()
    for entry in names:
        bare = entry.strip("/")
        if not bare or any(not (c.isalnum() or c in "_/") for c in bare):
            raise ValueError(f"parameter {name}: {entry!r} is not a node name")
        resolved.add(entry if entry.startswith("/") else f"{ns}/{entry}")
    return frozenset(resolved)


class WriterGuard:
    """Takes a command topic's messages only while no untrusted node publishes on it.

    This rclpy's MessageInfo names no publisher, so one message cannot be told from
    another (docs/design.md §5): while a foreign writer is on the topic, every message on it
    is refused (the stage takes a refused command as no command, so the crane stops rather
    than follow someone it cannot tell from its own source). Two views decide:

    - DDS's own count of writers matched to this subscription, read with every message: a
      new writer is counted before any of its data arrives, and a change of the count
      re-reads the graph there and then; a writer beyond ``max_writers`` is refused even
      if the graph cannot name it yet;
    - the graph's names of the topic's publishers (re-read on a count change and by
      :meth:`refresh` on a timer), which name the intruder. A writer whose node the graph
      does not know yet counts as foreign.

    So an intruder is refused from its first message on. The stages' own writers are in
    the graph long before a run starts (bringup waits for them), so start-up is not
    disturbed.
    """

    def __init__(
        self, node: Node, subscription: Any, trusted: frozenset[str], max_writers: int
    ) -> None:
        self._node = node
        self._subscription = subscription
        self.topic = subscription.topic_name
        self.trusted = trusted
        self.max_writers = max_writers
        self.publishers: list[str] = []  # every publisher the graph names, at the last read
        self.foreign: list[str] = []  # the untrusted ones among them
        self.refused = 0
        self._matched: int | None = None  # DDS's count when the graph was last read
        self._read_at: float | None = None  # when the graph was last read (watch's now) [s]

    def watch(self, now_s: float, every_s: float = 1.0) -> list[str]:
        """A timer's check: re-read the graph if it may say something new; the untrusted.

        That is: DDS's count of writers changed since the last read, a writer is not named
        yet, or ``every_s`` has passed (an intruder replaced by another between two
        messages keeps the count). A graph read costs the node's thread about 0.33 ms a
        topic: the drive's watch runs every 50 ms, and re-reading its two topics there each
        time took 1.4 % of its thread, in which the 500-Hz states waited (cProfile).
        """
        due = (
            self._read_at is None
            or now_s - self._read_at >= every_s
            or self._subscription.get_publisher_count() != self._matched
            or any(UNNAMED_NODE in name for name in self.foreign)
        )
        if due:
            self._read_at = now_s
            return self.refresh()
        return self.foreign

    def refresh(self) -> list[str]:
        """Re-read the graph; return the untrusted publishers (logged when they change)."""
        self._matched = self._subscription.get_publisher_count()
        self.publishers = publisher_names(self._node, self.topic)
        foreign = [n for n in self.publishers if n not in self.trusted]
        if foreign != self.foreign:
            logger = self._node.get_logger()
            named = [n for n in foreign if UNNAMED_NODE not in n]
            if named:
                logger.error(
                    f"refusing {self.topic}: published by {', '.join(named)}, not by "
                    f"{', '.join(sorted(self.trusted))}; its commands are ignored (the crane "
                    "stops) while they publish"
                )
            elif foreign:
                # Discovery has matched a writer before the graph knows its node (every
                # start-up shows it for a moment): refused all the same, but no intruder.
                logger.info(
                    f"refusing {self.topic} until the graph names its new writer "
                    f"({len(foreign)} not yet named)"
                )
            elif self.foreign:
                logger.info(f"accepting {self.topic} again: every writer is trusted")
        self.foreign = foreign
        return foreign

    def accepts(self) -> bool:
        """Whether the message just received may be acted on; counts it when not."""
        matched = self._subscription.get_publisher_count()
        if matched != self._matched:
            self.refresh()  # a writer came or went since the graph was read
        if self.foreign or matched > self.max_writers:
            self.refused += 1
            return False
        return True

    def report(self) -> str:
        """``/topic: /ns/node, ...`` while foreign writers are there, else empty."""
        return f"{self.topic}: {', '.join(self.foreign)}" if self.foreign else ""


def barrier_report(barrier: Any) -> tuple[dict[str, Any], str]:
    """A lockstep barrier's counters for /diagnostics, and a warning while an input is lost."""
    c = barrier.counters
    values = {
        "steps": c.completed,
        "lockstep_timeouts": c.timed_out,
        "lost_inputs": ",".join(sorted(barrier.lost)),
        **{f"lost_{name}": n for name, n in sorted(c.lost.items())},
    }
    warning = (
        f"lockstep input lost, not waited for: {values['lost_inputs']}" if barrier.lost else ""
    )
    return values, warning


def wall_timer(node: Node, period_s: float, callback: Callable[[], None]) -> Timer:
    """A timer on the steady clock, independent of use_sim_time."""
    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def wall_now() -> float:
    return time.monotonic()


def make_executor(kind: str, context: Context | None = None) -> Executor:
    """``single_threaded`` (rclpy's default) or ``events`` (rclpy.experimental)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def stop_on_signals() -> threading.Event:
    """Make SIGINT (Ctrl-C) and SIGTERM set the returned flag, and nothing else.

    Pair with ``rclpy.init(..., signal_handler_options=SignalHandlerOptions.NO)`` and spin in
    short ``spin_once`` steps that check the flag. Why not rclpy's handlers: a terminal sends
    SIGINT to the whole process group and the bringup sends its own after it, so a node sees
    two. Python raised ``KeyboardInterrupt`` wherever the main thread was: inside an
    EventsExecutor callback that is C++ code, and the exception thrown through it aborted
    the process ("Fatal Python error: Aborted"), or inside ``bag.close()``, which left a bag
    without its metadata. rclpy's handler shuts the context down at once, so a callback
    half way through its step failed to publish ("publisher's context is invalid"). With
    the flag the node finishes its step, leaves the spin and shuts down in order. A node
    stuck in a callback is ended by the bringup's SIGKILL (or Ctrl-\\).
    """
    stop = threading.Event()
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda _signum, _frame: stop.set())
    return stop


def spin_until_stopped(executor: Executor, stop: threading.Event) -> None:
    """Spin in 0.1 s ``spin_once`` steps until ``stop`` is set or the context shuts down.

    Steps rather than ``spin()``: the flag is seen within 0.1 s, and this rclpy's
    EventsExecutor.spin() ignored shutdown and SIGTERM at 100 % CPU with a 2 ms timer
    (spin_once serves 50 ms, 1 s and 2 ms timers on time, measured over 5 s).

    Every crane process spins here once its nodes are made, so this is where start-up's
    objects are frozen out of the garbage collector (:func:`freeze_start_up`).
    """
    freeze_start_up()
    while rclpy.ok(context=executor.context) and not stop.is_set():
        executor.spin_once(timeout_sec=0.1)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends (they are delivered then), so that
    closing a file is never cut short."""
    held = {signal.SIGINT, signal.SIGTERM}
    signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, held)


#: set to a directory, every crane process writes a cProfile of its spin there on exit
#: (``<node name>.prof``; bench/bench_profile.py reads them)
PROFILE_DIR_ENV = "CRANE_PROFILE_DIR"


@contextlib.contextmanager
def profiled(name: str) -> Iterator[None]:
    """Profile the block with cProfile into ``$CRANE_PROFILE_DIR/<name>.prof``, if set."""
    import os

    out = os.environ.get(PROFILE_DIR_ENV)
    if not out:
        yield
        return
    import cProfile
    from pathlib import Path

    profiler = cProfile.Profile()
    profiler.enable()
    try:
        yield
    finally:
        profiler.disable()
        Path(out).mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(Path(out) / f"{name}.prof"))


def freeze_start_up() -> None:
    """Keep what start-up made out of every later garbage collection (``gc.freeze``).

    Called by :func:`spin_until_stopped`, once the nodes (their entities, tables and
    caches) are made and before they spin. The modules, classes and tables a node loads
    at start-up live as long as the process, yet CPython's full (oldest-generation)
    collection walked them all whenever it ran: 36,000 to 61,000 objects, 15 to 31 ms of
    the node's thread (timed with gc.callbacks in 500-Hz real-time runs; the plant had one
    11 s into a run), 8 to 15 periods of a 500-Hz loop in which that stage answers
    nothing. Start-up's own garbage is collected first, so nothing dead is kept.
    """
    gc.collect()
    gc.freeze()


def run(
    node_factory: Callable[[], Node], args: list[str] | None = None, executor_kind: str = ""
) -> None:
    """The ``main()`` of every crane node: init, spin, clean shutdown on Ctrl-C or SIGTERM.

    The executor is chosen by the node's ``executor`` parameter when it has one, else by
    ``executor_kind`` (:func:`make_executor`). Ctrl-C and SIGTERM stop the spin within
    0.1 s, after the step under way (:func:`stop_on_signals`).
    """
    stop = stop_on_signals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = node_factory()
        kind = (
            node.get_parameter("executor").value
            if node.has_parameter("executor")
            else executor_kind
        )
        executor = make_executor(kind)
        executor.add_node(node)
        with profiled(node.get_name()):
            spin_until_stopped(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
