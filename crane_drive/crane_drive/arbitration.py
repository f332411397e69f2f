"""Source arbitration and watchdog: which reference drives the crane, and when to stop.

A pure state machine: it is fed timestamped references (:meth:`Arbiter.on_reference`) and
state stamps (:meth:`Arbiter.on_state`) and, each control step, :meth:`Arbiter.decide`
returns the active source, its reference, the status and the events of that step. Time is
whatever clock the stamps use (sim time in lockstep); nothing here reads a clock.

Rules
-----
Freshness. A reference is *fresh* at time ``now`` when ``now - stamp <= command_timeout_s``
(default 0.2 s); a stale one is ignored. State feedback is fresh when its stamp is within
``state_timeout_s``. References that are not finite (NaN, inf) are rejected and counted;
so are references older than the newest one of the same source (out of order) and, if the
caller passes its ``now_s``, references already stale on arrival.

Operator active. The operator is taken to be demanding motion when the shaper reference is
fresh, not explicitly inactive (``Reference.active is not False``; None: the sender does not
say) and *moving*: any of ``|v|`` (trolley, gantry, rope rate) above
``velocity_threshold_m_s`` or ``|a|`` (trolley, gantry) above
``acceleration_threshold_m_s2``. The shaper says ``active`` from the joystick's dead-man and
its own motion (:class:`crane_common.reference.Reference`).

Ownership.
1. An active operator takes over at once. If a move owned the drive and was moving, the
   step reports ``abort_move`` and the trajectory source is locked out until it publishes
   a reference at rest (``|v|`` below threshold) or goes stale, so the aborted move can
   never take the drive back.
2. Otherwise a fresh, moving, not locked-out trajectory reference owns the drive
   (``move_started`` on the change). A move owns the drive until it ends, i.e. its
   reference comes to rest (``move_ended``, the drive passes to the shaper if fresh), or it
   is cancelled/lost: its reference goes stale while moving (``move_reference_lost`` and
   ``abort_move``).
3. Otherwise a fresh shaper reference owns the drive (operator idle or moving).
4. Otherwise a fresh trajectory reference at rest (no shaper running).
5. Otherwise no source: the watchdog.

Watchdog. With no owner (rule 5) or stale state feedback (once any state was seen) the
arbiter enters a stop (``watchdog_stop``, reason ``no_reference`` or ``no_state``; state
loss takes precedence). The bridge executes a sway-free stop and calls
:meth:`Arbiter.mark_stop_complete` when at rest, turning ``stopping`` into ``stopped``. The
stop ends (``resume``) only on a *fresh, enabled command*: state feedback fresh, and a
reference from the candidate owner stamped strictly after the stop began and not
explicitly disabled. A reference sent before the stop (however fresh by stamp) does not
resume the drive.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, fields
from typing import Any

# the one reference type (crane_common.reference), re-exported for the drive's users
from crane_common.levels import ERROR as DIAG_ERROR  # diagnostic levels, by these names
from crane_common.levels import OK as DIAG_OK
from crane_common.levels import WARN as DIAG_WARN
from crane_common.reference import Reference as Reference
from crane_common.validation import check_range, replace_checked


class Source(enum.StrEnum):
    """Reference sources, named as the ``source`` field of VelocityReference."""

    TRAJECTORY = "trajectory"
    SHAPER = "shaper"


class DriveStatus(enum.StrEnum):
    """Bridge status for /diagnostics."""

    WAITING_FOR_STATE = "waiting_for_state"  #: no state feedback seen yet; zero force
    OPERATOR = "operator"  #: the shaper (operator) reference drives
    MOVE = "move"  #: a trajectory (move) reference drives
    STOPPING = "stopping"  #: watchdog: sway-free stop in progress
    STOPPED = "stopped"  #: watchdog: at rest, waiting for a fresh, enabled command


class StopReason(enum.StrEnum):
    """Why the watchdog stopped the crane."""

    NONE = ""
    NO_REFERENCE = "no_reference"
    NO_STATE = "no_state"


@dataclass(frozen=True)
class ArbiterParams:
    """Timeouts and the thresholds that define 'moving'."""

    command_timeout_s: float = 0.2
    state_timeout_s: float = 0.2
    velocity_threshold_m_s: float = 1e-3
    acceleration_threshold_m_s2: float = 1e-3

    def __post_init__(self) -> None:
        check_range("command_timeout_s", self.command_timeout_s, 0.0, 60.0, low_open=True)
        check_range("state_timeout_s", self.state_timeout_s, 0.0, 60.0, low_open=True)
        check_range("velocity_threshold_m_s", self.velocity_threshold_m_s, 0.0, 1.0)
        check_range("acceleration_threshold_m_s2", self.acceleration_threshold_m_s2, 0.0, 1.0)

    def replace_checked(self, **changes: Any) -> ArbiterParams:
        """Validated copy with ``changes``."""
        return replace_checked(self, **changes)


@dataclass
class Counters:
    """Event counters, reported on /diagnostics."""

    rejected_nonfinite_trajectory: int = 0
    rejected_nonfinite_shaper: int = 0
    rejected_nonfinite_state: int = 0
    rejected_stale: int = 0
    rejected_out_of_order: int = 0
    moves_started: int = 0
    moves_ended: int = 0
    moves_aborted: int = 0
    watchdog_stops: int = 0
    state_losses: int = 0
    resumes: int = 0
    soft_limit_stops: int = 0

    def as_dict(self) -> dict[str, int]:
        """Counters by name (for diagnostic key/values)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class ArbiterDecision:
    """The outcome of one :meth:`Arbiter.decide`."""

    time_s: float
    source: Source | None  #: owner of the drive, None while waiting or stopping/stopped
    reference: Reference | None  #: the owner's reference
    status: DriveStatus
    reason: StopReason
    state_fresh: bool
    events: tuple[str, ...] = field(default=())
    #: True when the owner changed this step (or a stop began / the drive resumed): the
    #: bridge makes the hand-over bumpless
    handover: bool = False


class Arbiter:
    """Arbitration and watchdog state machine (module docstring)."""

    def __init__(self, params: ArbiterParams | None = None) -> None:
        self.params = params or ArbiterParams()
        self.counters = Counters()
        self._latest: dict[Source, Reference] = {}
        self._state_stamp_s: float | None = None
        self._owner: Source | None = None
        self._traj_locked = False
        self._stop_active = False
        self._stop_complete = False
        self._stop_reason = StopReason.NONE
        self._stop_start_s = -math.inf
        self._state_was_fresh = False
        self._pending_events: list[str] = []

    # ----------------------------------------------------------------- inputs
    def on_reference(
        self, source: Source | str, ref: Reference, now_s: float | None = None
    ) -> bool:
        """Store ``ref`` as the newest reference of ``source``. Returns False if rejected."""
        source = Source(source)
        if not ref.is_finite():
            name = f"rejected_nonfinite_{source.value}"
            setattr(self.counters, name, getattr(self.counters, name) + 1)
            self._pending_events.append(f"rejected_nonfinite:{source.value}")
            return False
        previous = self._latest.get(source)
        if previous is not None and ref.stamp_s < previous.stamp_s:
            self.counters.rejected_out_of_order += 1
            return False
        if now_s is not None and now_s - ref.stamp_s > self.params.command_timeout_s:
            self.counters.rejected_stale += 1
            return False
        self._latest[source] = ref
        return True

    def on_state(self, stamp_s: float, finite: bool = True) -> bool:
        """Record a state-feedback stamp; ``finite=False`` counts and rejects it."""
        if not finite or not math.isfinite(stamp_s):
            self.counters.rejected_nonfinite_state += 1
            self._pending_events.append("rejected_nonfinite:state")
            return False
        if self._state_stamp_s is None or stamp_s >= self._state_stamp_s:
            self._state_stamp_s = stamp_s
        return True

    def mark_stop_complete(self) -> None:
        """Called by the bridge once the watchdog stop has brought the crane to rest."""
        if self._stop_active:
            self._stop_complete = True

    # ---------------------------------------------------------------- queries
    @property
    def owner(self) -> Source | None:
        """Current owner of the drive."""
        return self._owner

    @property
    def stop_start_s(self) -> float:
        """Time the current (or last) watchdog stop began [s]."""
        return self._stop_start_s

    def fresh(self, source: Source, now_s: float) -> Reference | None:
        """The newest reference of ``source`` if fresh at ``now_s``, else None."""
        ref = self._latest.get(source)
        if ref is None or now_s - ref.stamp_s > self.params.command_timeout_s:
            return None
        return ref

    # --------------------------------------------------------------- decision
    def _candidate(self, now_s: float, events: list[str]) -> Source | None:
        p = self.params
        vth, ath = p.velocity_threshold_m_s, p.acceleration_threshold_m_s2
        traj = self.fresh(Source.TRAJECTORY, now_s)
        op = self.fresh(Source.SHAPER, now_s)
        if self._traj_locked and (traj is None or traj.at_rest(vth)):
            self._traj_locked = False
        traj_ok = traj is not None and not self._traj_locked
        traj_moving = traj_ok and traj.moving(vth, ath)  # type: ignore[union-attr]
        op_active = op is not None and op.active is not False and op.moving(vth, ath)

        last_traj = self._latest.get(Source.TRAJECTORY)
        move_was_moving = (
            self._owner is Source.TRAJECTORY
            and last_traj is not None
            and last_traj.moving(vth, ath)
        )
        if op_active:
            if move_was_moving:
                events.append("abort_move")
                self.counters.moves_aborted += 1
                self._traj_locked = True
            return Source.SHAPER
        if traj_moving:
            return Source.TRAJECTORY
        if move_was_moving and traj is None:
            # the move's reference stopped while the move was under way
            events.extend(("move_reference_lost", "abort_move"))
            self.counters.moves_aborted += 1
            self._traj_locked = True
        if op is not None:
            return Source.SHAPER
        if traj_ok:
            return Source.TRAJECTORY
        return None

    def decide(self, now_s: float) -> ArbiterDecision:
        """Arbitrate at ``now_s`` (module docstring)."""
        events, self._pending_events = self._pending_events, []
        previous_owner = self._owner
        handover = False

        if self._state_stamp_s is None:
            return ArbiterDecision(
                now_s,
                None,
                None,
                DriveStatus.WAITING_FOR_STATE,
                StopReason.NONE,
                False,
                tuple(events),
            )
        state_fresh = now_s - self._state_stamp_s <= self.params.state_timeout_s
        if state_fresh != self._state_was_fresh and self._state_was_fresh:
            events.append("state_lost")
            self.counters.state_losses += 1
        elif state_fresh and not self._state_was_fresh and self._stop_reason is StopReason.NO_STATE:
            events.append("state_restored")
        self._state_was_fresh = state_fresh

        candidate = self._candidate(now_s, events)

        if self._stop_active:
            ref = self._latest.get(candidate) if candidate is not None else None
            if (
                state_fresh
                and ref is not None
                and ref.stamp_s > self._stop_start_s
                and ref.active is not False
            ):
                self._stop_active = False
                self._stop_complete = False
                self._stop_reason = StopReason.NONE
                self.counters.resumes += 1
                events.append("resume")
                handover = True
            else:
                if not state_fresh and self._stop_reason is not StopReason.NO_STATE:
                    self._stop_reason = StopReason.NO_STATE  # escalate: now open loop
                    self._stop_complete = False
                    handover = True
                self._owner = None
                return self._stopped_decision(now_s, state_fresh, events, handover)

        if not state_fresh or candidate is None:
            self._stop_active = True
            self._stop_complete = False
            self._stop_start_s = now_s
            self._stop_reason = StopReason.NO_STATE if not state_fresh else StopReason.NO_REFERENCE
            self.counters.watchdog_stops += 1
            events.append("watchdog_stop")
            self._owner = None
            return self._stopped_decision(now_s, state_fresh, events, True)

        self._owner = candidate
        if candidate is not previous_owner:
            handover = True
            if candidate is Source.TRAJECTORY:
                events.append("move_started")
                self.counters.moves_started += 1
            elif previous_owner is Source.TRAJECTORY and "abort_move" not in events:
                events.append("move_ended")
                self.counters.moves_ended += 1
        status = DriveStatus.MOVE if candidate is Source.TRAJECTORY else DriveStatus.OPERATOR
        return ArbiterDecision(
            now_s,
            candidate,
            self._latest[candidate],
            status,
            StopReason.NONE,
            True,
            tuple(events),
            handover,
        )

    def _stopped_decision(
        self, now_s: float, state_fresh: bool, events: list[str], handover: bool
    ) -> ArbiterDecision:
        status = DriveStatus.STOPPED if self._stop_complete else DriveStatus.STOPPING
        return ArbiterDecision(
            now_s, None, None, status, self._stop_reason, state_fresh, tuple(events), handover
        )


def diagnostic_level(status: DriveStatus, reason: StopReason) -> int:
    """diagnostic_msgs level for a status: OK while driven, WARN stopping, ERROR without state."""
    if status in (DriveStatus.OPERATOR, DriveStatus.MOVE):
        return DIAG_OK
    if reason is StopReason.NO_STATE or status is DriveStatus.WAITING_FOR_STATE:
        return DIAG_ERROR
    return DIAG_WARN
