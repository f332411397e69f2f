"""The plant stage: drive forces in, plant steps out (pure, no rclpy).

What ``plant_node`` and the offline runner both run around :class:`~crane_sim.model.CranePlant`:
which force the plant integrates each control period, and when it steps.

* **Force acceptance.** A NaN, infinite or out-of-range force
  (:func:`~crane_sim.config.force_rejection`) is never applied: it is counted by reason and
  the last valid force is held (zero until the drive first answers).
* **Lockstep** (``clock_mode`` lockstep): step k is published and opens the
  :class:`~crane_common.lockstep.StepBarrier`; the force stamped t_k answers it and the plant
  integrates to t_{k+1}. A force that does not come within ``lockstep_timeout_s`` [s, wall]
  is not waited for (:meth:`PlantStage.watch`): the last valid force is held and the miss
  counted; three misses in a row and the barrier declares the force lost. A force for a step
  already answered (the drive answering a re-sent step) is counted and changes nothing; a
  drive coming back after the loss resumes lockstep only with a force for the current step.
  A step left unanswered for ``RESEND_AFTER_S`` is due to be sent again (the node re-sends
  its messages).
* **Real time**: every :meth:`PlantStage.tick` steps with the latest valid force; a step
  whose force has not come by the next tick is counted late.
* **Offline** (the offline runner's loop, no wall clock): :meth:`PlantStage.answer` takes
  the force of the current step and steps at once. That is lockstep with a drive that is
  never late, so it needs no barrier (nothing can time out, the drive is never lost); the
  force check, the drive-loss path and the step are the ones above.
* **Drive loss.** The drive is lost when the lockstep barrier has declared the force lost,
  or (real time) when no valid force has come for ``drive_timeout_s`` simulated seconds.
  The plant then does what the drives of a real crane do when their master goes silent: a
  quick stop on their own ramps (:mod:`crane_sim.quick_stop`), never the last force held.
  In lockstep the plant then steps on its own at ``FREE_RUN_FACTOR`` x real time so that
  the stop plays out. A valid force releases the quick stop.
* **Holding.** While ``paused``, or once the step at ``pause_at_s`` (> 0) is published,
  nothing is stepped; in lockstep a force that answers the current step meanwhile is kept
  and the step is taken when the plant no longer holds.

Wall time is always an argument (``now_s``, the node passes ``crane_common.ros.wall_now()``),
never read here, so the stage steps the same way in a test, offline and live.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from crane_common.crane import CraneDescription
from crane_common.levels import ERROR as ERROR  # re-exported with OK and WARN
from crane_common.levels import OK as OK
from crane_common.levels import WARN as WARN
from crane_common.lockstep import RESEND_AFTER_S, StepBarrier
from crane_common.stamps import seconds_to_ns
from crane_sim.config import force_rejection
from crane_sim.model import CranePlant, PlantOutput
from crane_sim.quick_stop import AxisStop, QuickStop

# Simulated seconds per wall second while a lockstep plant steps without its drive.
FREE_RUN_FACTOR = 4.0

# how simulated time advances; the node's clock_mode is one of the first two
CLOCK_MODES = ("lockstep", "real_time", "offline")


@dataclass(frozen=True)
class PlantConfig:
    """How the stage steps the plant (the plant node's parameters, SI units)."""

    clock_mode: str = "lockstep"
    control_period_s: float = 0.01  # 1 / publish_rate
    lockstep_timeout_s: float = 2.5  # wall time a step waits for its force
    drive_timeout_s: float = 0.1  # real time: simulated time without a valid force
    paused: bool = False
    pause_at_s: float = 0.0  # > 0: hold once the step at this time is published

    def __post_init__(self) -> None:
        if self.clock_mode not in CLOCK_MODES:
            raise ValueError(
                f"clock_mode must be one of {', '.join(CLOCK_MODES)}, got {self.clock_mode!r}"
            )
        for name in ("control_period_s", "lockstep_timeout_s", "drive_timeout_s"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"{name} must be > 0, got {value!r}")
        if not self.pause_at_s >= 0.0:
            raise ValueError(f"pause_at_s must be >= 0, got {self.pause_at_s!r}")

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> PlantConfig:
        """The stage's share of the plant node's parameter values (``crane_sim.config``)."""
        return cls(
            clock_mode=values["clock_mode"],
            control_period_s=1.0 / values["publish_rate"],
            lockstep_timeout_s=values["lockstep_timeout"],
            drive_timeout_s=values["drive_timeout"],
            paused=values["paused"],
            pause_at_s=values["pause_at"],
        )


# Force, PlantStep and ForceAnswer are named tuples: one of each per step, and the offline
# runner's loop is what they cost (a frozen dataclass takes several times as long to make).


class Force(NamedTuple):
    """A drive force as DriveForce carries it: [N], [N], [m/s], and its stamp [ns]."""

    trolley: float = 0.0
    gantry: float = 0.0
    hoist_rate: float = 0.0
    stamp_ns: int = 0


class PlantStep(NamedTuple):
    """A step to publish: the plant's output at its start, and what happened taking it."""

    output: PlantOutput  # as the sensors report it
    true_sway: tuple[float, float, float, float]  # CranePlant.true_sway()
    stamp_ns: int
    number: int  # steps taken before this one was published (0 for the first)
    at_end: bool  # the step at pause_at: the plant holds from here
    timed_out: bool = False  # taken without the previous step's force (lockstep_timeout)
    drive_lost_at: PlantOutput | None = None  # the quick stop engaged from this output
    released: bool = False  # a valid force came back: the quick stop released


class ForceAnswer(NamedTuple):
    """What a force did: why it was rejected (or None), and the steps it let the plant take."""

    rejection: str | None
    steps: list[PlantStep]


@dataclass(frozen=True)
class Watch:
    """A lockstep watch: the steps taken, and whether the current step is due to be re-sent."""

    steps: list[PlantStep] = field(default_factory=list)
    resend: bool = False


@dataclass
class PlantCounters:
    steps: int = 0
    drive_lost_events: int = 0
    late_steps: int = 0  # real time: steps without a valid force by the next tick
    forces_received: int = 0  # valid or not
    resent_steps: int = 0  # lockstep: steps due again, unanswered for RESEND_AFTER_S
    repeated_forces: int = 0  # forces for a step already answered (answers to a re-send)
    rejected: dict[str, int] = field(default_factory=dict)


class PlantStage:
    """Force acceptance, the lockstep barrier, drive loss and holding (module docstring)."""

    def __init__(self, plant: CranePlant, crane: CraneDescription, config: PlantConfig) -> None:
        self.plant = plant
        self.crane = crane
        self.config = config
        self.counters = PlantCounters()
        self.barrier = StepBarrier({"force"}, config.lockstep_timeout_s)
        self.quick_stop: QuickStop | None = None  # engaged while the drive is lost
        self._force = Force()  # last valid force: zero until the drive answers
        self._force_time: float | None = None  # sim time the last valid force came [s]
        self._held = False  # lockstep: the current step was answered while holding
        self.published_ns: int | None = None  # stamp of the step awaiting its force
        self._published_wall = 0.0  # when it was last sent [s, wall]
        self._answered_ns: int | None = None  # the last step its force answered

    # --- configuration ----------------------------------------------------------------
    @property
    def started(self) -> bool:
        """The plant has integrated (its physics and initial state are fixed from here)."""
        return self.plant.steps > 0

    def configure(
        self,
        config: PlantConfig,
        crane: CraneDescription,
        plant: CranePlant | None,
        now_s: float,
    ) -> list[PlantStep]:
        """Swap in a new configuration (and ``plant``, if given: one not started yet).

        Returns the step taken if this ends a hold during which the current step was
        answered (that step's force is applied now).
        """
        if plant is not None:
            if self.started:
                raise ValueError("the plant cannot be replaced once it has started")
            self.plant = plant
        self.crane = crane
        self.barrier.timeout_s = config.lockstep_timeout_s
        was_holding = self.holding
        self.config = config
        if was_holding and not self.holding and self._held:
            self._held = False
            return [self._advance(now_s)]  # the step its force answered while holding
        return []

    @property
    def at_end(self) -> bool:
        """The step at pause_at is published (the plant's time is that of its last step)."""
        return 0.0 < self.config.pause_at_s <= self.plant.time + 1e-9

    @property
    def holding(self) -> bool:
        """Not stepping: paused, or at pause_at."""
        return self.config.paused or self.at_end

    # --- stepping ---------------------------------------------------------------------
    def on_force(self, force: Force, now_s: float) -> ForceAnswer:
        """Take a drive force (any, valid or not) that came at wall time ``now_s``."""
        reason = self._accept(force)
        if self.config.clock_mode != "lockstep":
            return ForceAnswer(reason, [])
        stamp = force.stamp_ns
        if stamp == self._answered_ns:
            self.counters.repeated_forces += 1  # the drive answered a re-sent step again
            return ForceAnswer(reason, [])
        if "force" in self.barrier.lost and stamp != self.published_ns:
            # a drive coming back answers an old step; lockstep resumes on the current one
            return ForceAnswer(reason, [])
        steps: list[PlantStep] = []
        # A rejected force still answers its step: the plant holds the last valid force.
        for _step in self.barrier.offer("force", stamp, force, now_s):
            self._answered_ns = stamp
            if self.holding:
                self._held = True  # answered: taken when no longer holding
                continue
            steps.append(self._advance(now_s))
        return ForceAnswer(reason, steps)

    def _accept(self, force: Force) -> str | None:
        """Count the force; keep it if valid. Returns why it was rejected, or None."""
        self.counters.forces_received += 1
        reason = force_rejection(force, self.crane)
        if reason:
            rejected = self.counters.rejected
            rejected[reason] = rejected.get(reason, 0) + 1
        else:
            self._force = force
            self._force_time = self.plant.time
        return reason

    def answer(self, force: Force) -> PlantStep:
        """Offline: ``force`` (valid or not) answers the current step; the next one is taken.

        A rejected force still answers its step: the plant holds the last valid force.
        """
        if self.config.clock_mode != "offline":
            raise RuntimeError("answer() is the offline clock mode's step")
        if force.stamp_ns != self.published_ns or self.holding:
            raise RuntimeError(
                f"a force stamped {force.stamp_ns} ns does not answer the current step "
                f"({self.published_ns} ns{', holding' if self.holding else ''})"
            )
        self._accept(force)
        return self._advance(0.0)

    def start(self, now_s: float) -> PlantStep:
        """The first step (lockstep: it awaits its force from here)."""
        if self.published_ns is not None:
            raise RuntimeError("the plant stage has started already")
        return self._publish(now_s)

    def watch(self, now_s: float, period_s: float) -> Watch:
        """Lockstep, every ``period_s`` wall seconds: the first step, timed-out steps, the
        free run while the drive is lost, or a re-send of a step left unanswered."""
        if self.config.clock_mode != "lockstep" or self.holding:
            return Watch()
        if self.published_ns is None:
            return Watch([self.start(now_s)])  # the first step
        steps = [self._advance(now_s, timed_out=True) for _ in self.barrier.expire(now_s)]
        if "force" in self.barrier.lost:
            free_run = max(1, round(FREE_RUN_FACTOR * period_s / self.config.control_period_s))
            steps += [self._advance(now_s) for _ in range(free_run)]
            return Watch(steps)
        if now_s - self._published_wall >= RESEND_AFTER_S:
            # Unanswered this long: a reader DDS had not matched yet may have missed it (the
            # control topics are volatile); the node sends the same messages again.
            self.counters.resent_steps += 1
            self._published_wall = now_s
            return Watch(steps, resend=True)
        return Watch(steps)

    def tick(self, now_s: float) -> list[PlantStep]:
        """Real time, every control period / real_time_factor wall seconds: one step."""
        if self.config.clock_mode != "real_time" or self.holding:
            return []
        # A real-time step whose force has not come by the next tick missed its deadline
        # (the previous step's force is applied for one more period).
        if self.published_ns is not None and self._force_time is not None:
            if self._force.stamp_ns != self.published_ns:
                self.counters.late_steps += 1
        return [self._advance(now_s)]

    @property
    def drive_lost(self) -> bool:
        if self.config.clock_mode != "real_time":
            return "force" in self.barrier.lost  # offline: never (every step is answered)
        # Never answered yet is not lost: the crane is at rest until the drive first speaks.
        if self._force_time is None:
            return False
        return self.plant.time - self._force_time > self.config.drive_timeout_s + 1e-9

    def _advance(self, now_s: float, timed_out: bool = False) -> PlantStep:
        lost_at = None
        released = False
        if self.drive_lost:
            out = self.plant.output()
            if self.quick_stop is None:
                self.quick_stop = self._engage_quick_stop(out)
                lost_at = out
            ft, fg, hr = self.quick_stop.command(
                out.time, out.trolley_velocity, out.gantry_velocity
            )
        else:
            if self.quick_stop is not None:
                self.quick_stop = None
                released = True
            force = self._force
            ft, fg, hr = force.trolley, force.gantry, force.hoist_rate
        self.plant.advance(ft, fg, hr, self.config.control_period_s)
        self.counters.steps += 1
        step = self._publish(now_s)
        if timed_out or lost_at is not None or released:
            step = step._replace(timed_out=timed_out, drive_lost_at=lost_at, released=released)
        return step

    def _engage_quick_stop(self, out: PlantOutput) -> QuickStop:
        self.counters.drive_lost_events += 1
        p, c = self.plant.params, self.crane
        return QuickStop(
            trolley=AxisStop(
                p.trolley_mass + p.payload_mass, c.trolley_max_accel, c.trolley_max_force
            ),
            gantry=AxisStop(
                p.trolley_mass + p.gantry_mass + p.payload_mass,
                c.gantry_max_accel,
                c.gantry_max_force,
            ),
            hoist_deceleration=c.hoist_max_accel,
            t0=out.time,
            trolley_v0=out.trolley_velocity,
            gantry_v0=out.gantry_velocity,
            hoist_v0=out.rope_rate,
        )

    def _publish(self, now_s: float) -> PlantStep:
        """The current step, as it is to be published; in lockstep it now awaits its force."""
        out = self.plant.output()
        ns = seconds_to_ns(out.time)
        self.published_ns = ns
        self._published_wall = now_s
        if self.config.clock_mode == "lockstep":
            self.barrier.open(ns, now_s)
        return PlantStep(out, self.plant.true_sway(), ns, self.counters.steps, self.at_end)

    # --- diagnostics ------------------------------------------------------------------
    def counter_values(self) -> dict[str, int]:
        """The counters by their /diagnostics names."""
        c, b = self.counters, self.barrier.counters
        return {
            "steps": c.steps,
            "lockstep_timeouts": b.timed_out,
            "late_forces": b.late,
            "drive_lost_events": c.drive_lost_events,
            "late_steps": c.late_steps,
            "forces_received": c.forces_received,
            "resent_steps": c.resent_steps,
            "repeated_forces": c.repeated_forces,
            **{f"rejected_{k}": v for k, v in sorted(c.rejected.items())},
        }

    def report(self) -> tuple[int, str, dict[str, Any]]:
        """(level, message, key values) for /diagnostics."""
        paused = self.config.paused
        values: dict[str, Any] = {
            **self.counter_values(),
            "clock_mode": self.config.clock_mode,
            "paused": paused,
        }
        values["at_pause_at"] = self.at_end
        values["sim_time_s"] = f"{self.plant.time:.3f}"
        if self.quick_stop is not None:
            return ERROR, "drive lost: quick stop on the drives' own ramps", values
        if self.counters.rejected:
            return WARN, "drive forces rejected (held the last valid one)", values
        if self.barrier.counters.timed_out:
            return WARN, "lockstep steps timed out waiting for the drive force", values
        state = "paused" if paused else "holding at pause_at" if self.at_end else "running"
        return OK, state, values
