"""Arbitration and watchdog state machine, in process (no plant, no ROS)."""

from __future__ import annotations

import math

import pytest

from crane_drive.arbitration import (
    DIAG_ERROR,
    DIAG_OK,
    DIAG_WARN,
    Arbiter,
    ArbiterParams,
    DriveStatus,
    Reference,
    Source,
    StopReason,
    diagnostic_level,
)

DT = 0.01


def _ref(t: float, v: float = 0.0, a: float = 0.0, **kw: object) -> Reference:
    return Reference(stamp_s=t, trolley_velocity=v, trolley_acceleration=a, **kw)  # type: ignore[arg-type]


def _run(arb: Arbiter, t0: float, t1: float, feed) -> list:
    """Step from t0 to t1 feeding ``feed(t)`` (state always fresh); return the decisions."""
    out = []
    n = int(round((t1 - t0) / DT))
    for k in range(n):
        t = t0 + k * DT
        arb.on_state(t)
        for source, ref in feed(t):
            arb.on_reference(source, ref)
        out.append(arb.decide(t))
    return out


def test_waiting_until_state_then_operator() -> None:
    arb = Arbiter()
    arb.on_reference(Source.SHAPER, _ref(0.0))
    d = arb.decide(0.0)
    assert d.status is DriveStatus.WAITING_FOR_STATE and d.source is None
    assert diagnostic_level(d.status, d.reason) == DIAG_ERROR
    arb.on_state(0.01)
    arb.on_reference(Source.SHAPER, _ref(0.01))
    d = arb.decide(0.01)
    assert d.status is DriveStatus.OPERATOR and d.source is Source.SHAPER
    assert diagnostic_level(d.status, d.reason) == DIAG_OK


def test_move_then_operator_override_aborts_the_move() -> None:
    arb = Arbiter()

    def idle_operator_and_move(t: float):
        return [(Source.SHAPER, _ref(t)), (Source.TRAJECTORY, _ref(t, v=1.0, a=0.1))]

    ds = _run(arb, 0.0, 1.0, idle_operator_and_move)
    assert ds[-1].source is Source.TRAJECTORY and ds[-1].status is DriveStatus.MOVE
    assert sum("move_started" in d.events for d in ds) == 1

    def operator_pushes(t: float):
        return [(Source.SHAPER, _ref(t, v=0.0, a=0.05)), (Source.TRAJECTORY, _ref(t, v=1.0))]

    ds = _run(arb, 1.0, 1.5, operator_pushes)
    assert ds[0].source is Source.SHAPER  # at once, on the first step
    assert "abort_move" in ds[0].events
    assert ds[0].handover
    assert all(d.source is Source.SHAPER for d in ds)
    assert arb.counters.moves_aborted == 1

    # the operator lets go but the aborted move keeps publishing: it must not take over
    def move_continues(t: float):
        return [(Source.SHAPER, _ref(t)), (Source.TRAJECTORY, _ref(t, v=1.0, a=0.0))]

    ds = _run(arb, 1.5, 2.0, move_continues)
    assert all(d.source is Source.SHAPER for d in ds)
    # after the trajectory publishes rest, a new move may start again
    ds = _run(arb, 2.0, 2.05, lambda t: [(Source.SHAPER, _ref(t)), (Source.TRAJECTORY, _ref(t))])
    ds = _run(
        arb, 2.05, 2.2, lambda t: [(Source.SHAPER, _ref(t)), (Source.TRAJECTORY, _ref(t, a=0.3))]
    )
    assert ds[-1].source is Source.TRAJECTORY


def test_move_end_passes_drive_to_operator() -> None:
    arb = Arbiter()
    _run(arb, 0.0, 0.5, lambda t: [(Source.SHAPER, _ref(t)), (Source.TRAJECTORY, _ref(t, v=0.5))])
    ds = _run(arb, 0.5, 0.7, lambda t: [(Source.SHAPER, _ref(t)), (Source.TRAJECTORY, _ref(t))])
    assert "move_ended" in ds[0].events and "abort_move" not in ds[0].events
    assert ds[-1].source is Source.SHAPER
    assert arb.counters.moves_ended == 1 and arb.counters.moves_aborted == 0


def test_stale_source_ignored() -> None:
    arb = Arbiter(ArbiterParams(command_timeout_s=0.2))
    arb.on_state(0.0)
    # a trajectory reference stamped 0.0 s, then only the shaper keeps publishing
    arb.on_reference(Source.TRAJECTORY, _ref(0.0, v=1.0))
    for k in range(40):
        t = k * DT
        arb.on_state(t)
        arb.on_reference(Source.SHAPER, _ref(t))
        d = arb.decide(t)
        if t <= 0.2 + 1e-12:
            assert d.source is Source.TRAJECTORY
        else:
            assert d.source is Source.SHAPER  # the stale move reference is ignored
    # arriving already stale (caller knows now): rejected and counted
    assert not arb.on_reference(Source.TRAJECTORY, _ref(0.1, v=1.0), now_s=0.39)
    assert arb.counters.rejected_stale == 1
    # older than the newest of its source: rejected
    assert not arb.on_reference(Source.SHAPER, _ref(0.1))
    assert arb.counters.rejected_out_of_order == 1


def test_timeout_stop_and_resume_only_on_a_command_sent_after_the_stop() -> None:
    arb = Arbiter()
    ds = _run(arb, 0.0, 0.5, lambda t: [(Source.SHAPER, _ref(t, v=2.0))])
    assert ds[-1].source is Source.SHAPER
    last_stamp = 0.49
    # the shaper goes silent: fresh until 0.69 s, then the watchdog
    ds = _run(arb, 0.5, 1.0, lambda t: [])
    times = [d.time_s for d in ds]
    first_stop = next(i for i, d in enumerate(ds) if d.status is DriveStatus.STOPPING)
    assert times[first_stop] == pytest.approx(last_stamp + 0.2 + DT, abs=1e-9)
    assert "watchdog_stop" in ds[first_stop].events
    assert ds[first_stop].reason is StopReason.NO_REFERENCE
    assert diagnostic_level(ds[first_stop].status, ds[first_stop].reason) == DIAG_WARN
    assert arb.counters.watchdog_stops == 1
    stop_start = arb.stop_start_s
    arb.mark_stop_complete()
    assert arb.decide(1.0).status is DriveStatus.STOPPED
    # a delayed message sent before the stop began is fresh by its stamp but no resume
    arb.on_state(1.0)
    arb.on_reference(Source.SHAPER, _ref(stop_start - 0.001, v=2.0))
    assert arb.decide(stop_start + 0.15).status is DriveStatus.STOPPED
    # nor one stamped the very instant the stop began: "after" is strict
    arb.on_reference(Source.SHAPER, _ref(stop_start, v=2.0))
    assert arb.decide(stop_start + 0.15).status is DriveStatus.STOPPED
    # an explicitly disabled command does not resume either
    arb.on_state(1.01)
    arb.on_reference(Source.SHAPER, _ref(1.01, active=False))
    assert arb.decide(1.01).status is DriveStatus.STOPPED
    # a fresh, enabled command does
    arb.on_state(1.02)
    arb.on_reference(Source.SHAPER, _ref(1.02))
    d = arb.decide(1.02)
    assert d.status is DriveStatus.OPERATOR and "resume" in d.events and d.handover
    assert arb.counters.resumes == 1


def test_lost_move_reference_aborts_and_stops() -> None:
    arb = Arbiter()
    _run(arb, 0.0, 0.3, lambda t: [(Source.TRAJECTORY, _ref(t, v=2.0))])
    ds = _run(arb, 0.3, 0.8, lambda t: [])
    events = [e for d in ds for e in d.events]
    assert "move_reference_lost" in events and "abort_move" in events
    assert "watchdog_stop" in events
    assert ds[-1].status is DriveStatus.STOPPING


def test_state_loss_stops_with_no_state_reason() -> None:
    arb = Arbiter(ArbiterParams(state_timeout_s=0.1))
    arb.on_state(0.0)
    for k in range(30):
        t = k * DT
        arb.on_reference(Source.SHAPER, _ref(t, v=1.0))
        d = arb.decide(t)
    assert d.status is DriveStatus.STOPPING and d.reason is StopReason.NO_STATE
    assert not d.state_fresh
    assert diagnostic_level(d.status, d.reason) == DIAG_ERROR
    assert arb.counters.state_losses == 1
    # feedback returns; the shaper's next reference (sent after the stop began) resumes
    arb.on_state(0.3)
    arb.on_reference(Source.SHAPER, _ref(0.3, v=1.0))
    d = arb.decide(0.3)
    assert d.status is DriveStatus.OPERATOR and "resume" in d.events


def test_nonfinite_references_rejected_and_counted() -> None:
    arb = Arbiter()
    arb.on_state(0.0)
    assert not arb.on_reference(Source.SHAPER, _ref(0.0, v=math.nan))
    assert not arb.on_reference(Source.TRAJECTORY, _ref(0.0, a=math.inf))
    assert not arb.on_reference("shaper", Reference(stamp_s=math.nan))
    assert arb.counters.rejected_nonfinite_shaper == 2
    assert arb.counters.rejected_nonfinite_trajectory == 1
    d = arb.decide(0.0)
    assert d.source is None  # nothing valid arrived
    assert "rejected_nonfinite:shaper" in d.events
    assert arb.counters.as_dict()["rejected_nonfinite_shaper"] == 2
    with pytest.raises(ValueError):
        arb.on_reference("joystick", _ref(0.0))


def test_explicit_enable_flag_defines_operator_activity() -> None:
    arb = Arbiter()
    _run(arb, 0.0, 0.2, lambda t: [(Source.TRAJECTORY, _ref(t, v=1.0))])
    # a moving but explicitly disabled shaper reference does not take over
    ds = _run(
        arb,
        0.2,
        0.3,
        lambda t: [
            (Source.TRAJECTORY, _ref(t, v=1.0)),
            (Source.SHAPER, _ref(t, v=0.5, active=False)),
        ],
    )
    assert all(d.source is Source.TRAJECTORY for d in ds)


def test_arbiter_params_validation() -> None:
    with pytest.raises(ValueError, match=r"command_timeout_s=0.*\(0, 60\]"):
        ArbiterParams(command_timeout_s=0.0)
    with pytest.raises(ValueError, match="state_timeout_s"):
        ArbiterParams().replace_checked(state_timeout_s=-1.0)
