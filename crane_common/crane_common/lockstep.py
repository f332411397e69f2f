"""The step barrier: answer step k only once every required input stamped t_k is here.

In a lockstep run each stage answers the inputs of step k (all stamped t_k) with its output
stamped t_k, and the plant integrates to t_{k+1} only when the drive force of step k has
arrived. A stage therefore waits, per step, for a set of *required* inputs that carry that
stamp; for the other inputs it uses the latest value. In real time the required set is just
the trigger (the plant's state), so the same code serves both modes.

An input that does not come within the timeout is not waited for forever: the step completes
with the latest value of the missing input, and the miss is counted. An input missing from
``lost_after`` timed-out steps in a row is *lost* (its publisher died, most likely): later
steps no longer wait for it, so the rest of the graph runs on at full speed and each stage's
own watchdog sees the stale value and reacts (the drive stops sway-free). The input is
required again as soon as a message for a new step arrives. An input stamped older than the
last completed step is late; it is dropped and counted.

Plain Python, no rclpy: the nodes feed it messages and wall-clock times.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any


@dataclass
class BarrierCounters:
    completed: int = 0  # steps answered
    timed_out: int = 0  # steps answered after the timeout, with a stale input
    late: int = 0  # inputs that arrived for a step already answered (dropped)
    skipped: int = 0  # steps overtaken by a newer complete step before completing
    missing: dict[str, int] = field(default_factory=dict)  # per input, steps it was missing
    lost: dict[str, int] = field(default_factory=dict)  # per input, times it was declared lost


@dataclass(frozen=True)
class Step:
    """A completed step: its stamp, the inputs (latest values for any missing) and misses."""

    stamp_ns: int
    inputs: dict[str, Any]
    missing: tuple[str, ...]


class StepBarrier:
    """Groups inputs by stamp and releases a step once its required inputs are all present.

    Parameters
    ----------
    required:
        Input names that must carry the step's stamp before the step is answered.
    timeout_s:
        Wall-clock seconds a started step waits for its missing inputs.
    lost_after:
        Timed-out steps in a row, each missing the same input, after which that input is lost
        and no longer waited for.
    warmup_steps:
        Until this many steps are done, a step waits ``WARMUP_FACTOR`` times longer: the
        nodes take their first steps slowly (lazy imports, the first plan, DDS matching
        under load), and a timeout there would only make a lockstep run differ from the
        last one. Still bounded, so a stage that dies that early is timed out too.
    """

    WARMUP_FACTOR = 30.0

    def __init__(
        self,
        required: Iterable[str],
        timeout_s: float,
        lost_after: int = 3,
        warmup_steps: int = 10,
    ) -> None:
        self.required = frozenset(required)
        if not self.required:
            raise ValueError("a step barrier needs at least one required input")
        if not timeout_s > 0.0:
            raise ValueError(f"timeout_s must be > 0, got {timeout_s}")
        if lost_after < 1:
            raise ValueError(f"lost_after must be >= 1, got {lost_after}")
        self.timeout_s = timeout_s
        self.lost_after = lost_after
        self.warmup_steps = warmup_steps
        self.latest: dict[str, Any] = {}
        self.lost: set[str] = set()  # required inputs currently not waited for
        self.counters = BarrierCounters()
        self._pending: dict[int, dict[str, Any]] = {}
        self._started: dict[int, float] = {}
        self._last_done: int | None = None
        self._miss_run: dict[str, int] = {}  # timed-out steps in a row missing each input

    @property
    def waited_for(self) -> frozenset[str]:
        """The required inputs a step waits for now (the required ones not lost)."""
        return self.required - self.lost

    def open(self, stamp_ns: int, now_s: float) -> None:
        """Start waiting for step ``stamp_ns`` before any of its inputs has come.

        A stage's step starts with its first input; the plant's step starts when the plant
        publishes it, and without this a drive that never answers would never time out.
        """
        if not self.waited_for:
            return  # everything required is lost: there is nothing to wait for
        if self._last_done is None or stamp_ns > self._last_done:
            self._pending.setdefault(stamp_ns, {})
            self._started.setdefault(stamp_ns, now_s)

    def offer(self, name: str, stamp_ns: int, msg: Any, now_s: float) -> list[Step]:
        """Take one input; return the steps (oldest first) that this input completes."""
        self.latest[name] = msg
        if name not in self.required:
            return []
        if self._last_done is not None and stamp_ns <= self._last_done:
            self.counters.late += 1
            return []
        self.lost.discard(name)  # a new step's input: its publisher is back
        self._miss_run[name] = 0
        got = self._pending.setdefault(stamp_ns, {})
        got[name] = msg
        self._started.setdefault(stamp_ns, now_s)
        if self.waited_for <= got.keys():
            return [self._complete(stamp_ns)]
        return []

    def _complete_ready(self) -> list[Step]:
        # The newest step that has everything waited for completes (older ones are skipped).
        wanted = self.waited_for
        for stamp in sorted(self._pending, reverse=True):
            if wanted and wanted <= self._pending[stamp].keys():
                return [self._complete(stamp)]
        return []

    def expire(self, now_s: float) -> list[Step]:
        """Complete, with stale inputs, every pending step that has waited past the timeout.

        A step whose missing input has never been seen at all cannot be answered (there is
        no value to hold): it is dropped and counted as skipped.
        """
        steps: list[Step] = []
        limit = self.timeout_s
        if self.counters.completed < self.warmup_steps:
            limit *= self.WARMUP_FACTOR
        for stamp in sorted(self._pending):
            if now_s - self._started[stamp] < limit:
                continue
            if not self.required <= self.latest.keys():
                self.counters.skipped += 1
                del self._pending[stamp], self._started[stamp]
                continue
            self.counters.timed_out += 1
            step = self._complete(stamp)
            steps.append(step)
            for name in step.missing:
                self._miss_run[name] = self._miss_run.get(name, 0) + 1
                if self._miss_run[name] >= self.lost_after and name not in self.lost:
                    self.lost.add(name)
                    self.counters.lost[name] = self.counters.lost.get(name, 0) + 1
        if self.lost:
            steps += self._complete_ready()  # steps that waited only for what is now lost
        return steps

    @property
    def waiting(self) -> bool:
        return bool(self._pending)

    def _complete(self, stamp_ns: int) -> Step:
        # Older incomplete steps can no longer be answered in order: they are skipped.
        for older in [s for s in self._pending if s < stamp_ns]:
            self.counters.skipped += 1
            del self._pending[older], self._started[older]
        got = self._pending.pop(stamp_ns)
        del self._started[stamp_ns]
        missing = tuple(sorted(self.waited_for - got.keys()))
        for name in missing:
            self.counters.missing[name] = self.counters.missing.get(name, 0) + 1
        inputs = dict(self.latest)
        inputs.update(got)
        self._last_done = stamp_ns
        self.counters.completed += 1
        return Step(stamp_ns, inputs, missing)


#: wall seconds a lockstep step may stay unanswered before the plant sends it again
RESEND_AFTER_S = 0.25


class AnswerCache:
    """A stage's answer to its last completed step, sent again when that step comes again.

    The control topics are volatile (docs/design.md §2): a step published before DDS has
    matched a reader is lost to that reader, and in lockstep the ring would stall on it
    until a timeout changed the run. So the plant re-sends a step that stays unanswered for
    :data:`RESEND_AFTER_S`, and each stage answers a repeat of its last completed step with
    the very messages it sent for it: whichever hop lost the step, the step then completes,
    with the values it would have had. Older repeats are ignored.

    >>> cache = AnswerCache()
    >>> cache.repeat(5)
    ()
    >>> cache.store(5, "force_5", "estimate_5")
    >>> cache.repeat(5), cache.answered(4), cache.answered(6), cache.resent
    (('force_5', 'estimate_5'), True, False, 1)
    """

    def __init__(self) -> None:
        self.stamp_ns: int | None = None
        self.messages: tuple[Any, ...] = ()
        self.resent = 0  # repeats answered again

    def store(self, stamp_ns: int, *messages: Any) -> None:
        """Keep what answered step ``stamp_ns`` (the newest step answered); for
        :meth:`resend`, ``(publisher, message)`` pairs."""
        self.stamp_ns, self.messages = stamp_ns, messages

    def answered(self, stamp_ns: int) -> bool:
        """Whether step ``stamp_ns`` is already answered (a repeat, or older)."""
        return self.stamp_ns is not None and stamp_ns <= self.stamp_ns

    def repeat(self, stamp_ns: int) -> tuple[Any, ...]:
        """The messages to send again for a repeat of the last step; none for other steps."""
        if self.stamp_ns is None or stamp_ns != self.stamp_ns:
            return ()
        self.resent += 1
        return self.messages

    def resend(self, stamp_ns: int) -> None:
        """Publish again the ``(publisher, message)`` pairs that answered a repeat of the
        last step; nothing for any other step."""
        for publisher, message in self.repeat(stamp_ns):
            publisher.publish(message)
