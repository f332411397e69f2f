"""The drive bridge closed around crane_sim's nonlinear CranePlant (lockstep, in process).

Each control step k: the plant's output at t_k goes to the bridge, the references stamped
t_k go to the bridge, the bridge answers with the force stamped t_k, the plant integrates
to t_k+1 with that force held (the graph's lockstep, docs/design.md §2).

F_max for speed mode is 60 kN on the trolley: the feed-forward alone needs
(M + m) a_max = 55 t * 0.3 m/s^2 = 16.5 kN, and the loop needs headroom to correct errors
and to hold the swinging load (paper 000's 20 kN is a force-mode drive, always +-F).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_drive.arbitration import DriveStatus, Reference, Source, StopReason
from crane_drive.bridge import BridgeParams, DriveBridge, DriveState
from crane_drive.speed_loop import AxisDrive, AxisParams, DriveMode
from crane_sim.model import CraneParams, CranePlant

G = 9.81
DT = 0.01  # control period [s]
V_MAX, A_MAX = 2.0, 0.3
ROPE = 10.0
OMEGA = math.sqrt(G / ROPE)  # speed-mode sway frequency
T_ZV = math.pi / OMEGA  # ZV duration (second impulse time)

Feed = Callable[[float, object], Iterable[tuple[Source, Reference]]]


def zv_ramp(t: float, v_final: float = V_MAX, accel: float = A_MAX) -> tuple[float, float]:
    """ZV-shaped rate-limited ramp 0 -> v_final: v(t) = (r(t) + r(t - T_zv)) / 2 (closed form)."""
    t_ramp = abs(v_final) / accel
    v = a = 0.0
    for tau in (t, t - T_ZV):
        s = min(max(tau, 0.0), t_ramp)
        v += 0.5 * math.copysign(accel * s, v_final)
        if 0.0 <= tau < t_ramp:
            a += 0.5 * math.copysign(accel, v_final)
    return v, a


@dataclass
class Log:
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    theta: np.ndarray
    rope: np.ndarray
    force: np.ndarray
    hoist: np.ndarray
    status: list
    events: list
    source: list
    v_ref: np.ndarray


def run(
    bridge: DriveBridge,
    plant: CranePlant,
    t_end: float,
    feed: Feed,
    t0: float = 0.0,
    state_until: float = math.inf,
) -> Log:
    rows, status, events, source = [], [], [], []
    n = int(round((t_end - t0) / DT))
    for k in range(n):
        t = t0 + k * DT
        out = plant.output()
        assert out.time == pytest.approx(t, abs=1e-9)
        if t < state_until:
            bridge.on_state(DriveState.from_plant(out))
        for src, ref in feed(t, out):
            bridge.on_reference(src, ref)
        cmd = bridge.step(t)
        plant.advance(cmd.trolley_force_n, cmd.gantry_force_n, cmd.hoist_rate_m_s, DT)
        rows.append(
            (
                t,
                out.trolley_position,
                out.trolley_velocity,
                out.trolley_acceleration,
                out.trolley_angle,
                out.rope_length,
                cmd.trolley_force_n,
                cmd.hoist_rate_m_s,
                cmd.trolley_reference[0],
            )
        )
        status.append(cmd.status)
        events.append(cmd.events)
        source.append(cmd.source)
    a = np.array(rows)
    return Log(
        a[:, 0],
        a[:, 1],
        a[:, 2],
        a[:, 3],
        a[:, 4],
        a[:, 5],
        a[:, 6],
        a[:, 7],
        status,
        events,
        source,
        a[:, 8],
    )


def steady(v: float) -> Feed:
    return lambda t, out: [(Source.SHAPER, Reference(t, trolley_velocity=v))]


def silent(t: float, out: object) -> list:
    return []


def residual_sway(plant: CranePlant, bridge: DriveBridge, seconds: float = 8.0) -> float:
    """Hold the crane (bridge keeps running, nothing commanded) and return max |theta|."""
    t0 = plant.time
    log = run(bridge, plant, t0 + seconds, lambda t, out: [], t0=t0)
    return float(np.max(np.abs(log.theta)))


# --------------------------------------------------------------------------- speed loop
def test_speed_loop_tracks_zv_shaped_step_within_limits() -> None:
    params = AxisParams()  # trolley of paper 000, F_max 60 kN, F'_max 200 kN/s
    drive = AxisDrive(params)
    plant = CranePlant(CraneParams(rope_length=ROPE))
    t_end = V_MAX / A_MAX + T_ZV + 6.0
    ts, vs, vrefs, forces, thetas = [], [], [], [], []
    for k in range(int(round(t_end / DT))):
        t = k * DT
        out = plant.output()
        v_ref, a_ref = zv_ramp(t)
        force = drive.step(v_ref, a_ref, out.trolley_velocity, DT)
        plant.advance(force, 0.0, 0.0, DT)
        ts.append(t)
        vs.append(out.trolley_velocity)
        vrefs.append(v_ref)
        forces.append(force)
        thetas.append(out.trolley_angle)
    t, v, v_ref, f, th = map(np.array, (ts, vs, vrefs, forces, thetas))
    after = t >= T_ZV
    # tracked within 2 % of the step after the shaper's duration (and in fact throughout)
    assert np.max(np.abs(v - v_ref)[after]) < 0.02 * V_MAX
    settled = t >= V_MAX / A_MAX + T_ZV
    assert np.max(np.abs(v[settled] - V_MAX)) < 0.02 * V_MAX
    # force within F_max and its rate within F'_max
    assert np.max(np.abs(f)) <= params.force_max_n
    assert np.max(np.abs(np.diff(f))) / DT <= params.force_rate_max_n_s * (1 + 1e-9)
    # the feed-forward is the bulk of the force: (M+m) a at the ramp's middle
    mid = (t > T_ZV + 0.5) & (t < V_MAX / A_MAX - 0.5)
    assert_allclose(np.median(f[mid]), params.total_mass_kg * A_MAX, rtol=0.05)
    # and the shaped step leaves (almost) no sway: the stiff loop makes sqrt(g/L) right
    assert np.max(np.abs(th[settled])) < 0.005


# ------------------------------------------------------------------- watchdog and stops
def unshaped_residual(omega: float, speed: float = V_MAX, accel: float = A_MAX) -> float:
    """Residual sway of an *unshaped* ramp stop (closed form, linear pendulum).

    Each acceleration edge of size ``accel`` excites an amplitude ``accel / g``; the two
    edges, ``speed / accel`` apart, add to ``2 (a/g) |sin(omega T / 2)|``.
    """
    return 2.0 * accel / G * abs(math.sin(omega * speed / accel / 2.0))


def _bridge(rope: float = ROPE, **crane_kw: object) -> tuple[DriveBridge, CranePlant, CraneParams]:
    crane = CraneParams(rope_length=rope, **crane_kw)  # type: ignore[arg-type]
    return (
        DriveBridge(BridgeParams.from_crane(crane, control_period_s=DT)),
        CranePlant(crane, trolley_velocity=V_MAX),
        crane,
    )


@pytest.mark.parametrize("rope", [10.0, 20.0])
def test_lost_reference_at_full_speed_stops_sway_free(rope: float) -> None:
    bridge, plant, _ = _bridge(rope)
    omega, t_zv = math.sqrt(G / rope), math.pi / math.sqrt(G / rope)
    log = run(bridge, plant, 3.0, steady(V_MAX))
    assert log.status[-1] is DriveStatus.OPERATOR
    assert np.max(np.abs(log.theta)) < 1e-3  # steady at full speed
    x_lost = plant.output().trolley_position
    log = run(bridge, plant, 25.0, silent, t0=3.0)
    first = next(i for i, s in enumerate(log.status) if s is DriveStatus.STOPPING)
    assert "watchdog_stop" in log.events[first]
    # the last reference is stamped 2.99 s; it times out after command_timeout = 0.2 s
    assert log.t[first] == pytest.approx(2.99 + 0.2 + DT, abs=1e-6)
    assert log.status[-1] is DriveStatus.STOPPED
    assert abs(log.v[-1]) < 0.01
    # a shaped deceleration, never a hard brake: the reference decelerates at the limit,
    # the stop lasts the ramp plus the shaper, the trolley's peak deceleration stays far
    # below a hard brake's F_max / M = 2.4 m/s^2 (a force edge first moves the trolley
    # mass alone, hence the brief peak above (M+m)-based a_max)
    assert np.max(np.abs(np.diff(log.v_ref[first:]))) / DT <= A_MAX * (1 + 1e-9)
    moving = np.abs(log.v[first:]) > 0.01
    assert np.count_nonzero(moving) * DT > V_MAX / A_MAX + t_zv - 0.5
    assert np.max(np.abs(log.acc)) < 2.0 * A_MAX
    # the stop covers the shaped-ramp distance v^2/(2a) + v T_zv/2 from where it began
    x_start = log.x[first]
    expected = V_MAX**2 / (2 * A_MAX) + V_MAX * t_zv / 2
    assert log.x[-1] - x_start == pytest.approx(expected, abs=0.15)
    assert log.x[-1] > x_lost
    # under 0.01 rad, and well under what an unshaped ramp stop would leave (0.005 rad at
    # 10 m, where the ramp happens to nearly cancel itself; 0.044 rad at 20 m)
    residual = residual_sway(plant, bridge)
    assert residual < 0.01
    assert residual < 0.25 * unshaped_residual(omega)


def test_state_loss_at_full_speed_stops_open_loop_sway_free() -> None:
    bridge, plant, crane = _bridge()
    run(bridge, plant, 3.0, steady(V_MAX))
    # state feedback stops at 3 s; the shaper keeps asking for full speed
    log = run(bridge, plant, 25.0, steady(V_MAX), t0=3.0, state_until=3.0)
    stopping = [i for i, s in enumerate(log.status) if s is not DriveStatus.OPERATOR]
    assert stopping and log.t[stopping[0]] == pytest.approx(2.99 + 0.2 + DT, abs=1e-6)
    assert log.status[-1] is DriveStatus.STOPPED
    out = plant.output()
    assert abs(out.trolley_velocity) < 0.02
    assert np.max(np.abs(log.acc)) < 2.0 * A_MAX
    # sway after the open-loop stop, with the plant left alone (forces zero)
    th = []
    for _ in range(800):
        o = plant.advance(0.0, 0.0, 0.0, DT)
        th.append(o.trolley_angle)
    # the open-loop stop is shaped at the force-driven frequency sqrt((M+m) g / (M L)),
    # where an unshaped stop would leave 0.06 rad
    omega_f = math.sqrt((crane.trolley_mass + crane.payload_mass) * G / (crane.trolley_mass * ROPE))
    assert unshaped_residual(omega_f) > 0.05
    assert np.max(np.abs(th)) < 0.01
    assert bridge.counters.state_losses == 1


def test_resume_only_on_a_fresh_command_after_the_stop() -> None:
    bridge, plant, _ = _bridge()
    run(bridge, plant, 1.0, steady(V_MAX))
    run(bridge, plant, 15.0, silent, t0=1.0)
    # a message stamped before the stop began shows up late: the crane stays stopped
    stop_start = bridge.arbiter.stop_start_s
    late = Reference(stop_start - 0.05, trolley_velocity=V_MAX)
    log = run(bridge, plant, 15.5, lambda t, out: [(Source.SHAPER, late)], t0=15.0)
    assert all(s is DriveStatus.STOPPED for s in log.status)
    assert np.max(np.abs(log.v)) < 0.01
    # the shaper comes back: the drive resumes
    log = run(bridge, plant, 16.0, steady(0.0), t0=15.5)
    assert "resume" in log.events[0] and log.status[-1] is DriveStatus.OPERATOR


def test_operator_override_aborts_move_and_hands_over_sway_free() -> None:
    # the move runs at 1.5 m/s: an unshaped 1.5 m/s hand-over ramp would leave 0.038 rad
    v_move = 1.5
    assert unshaped_residual(OMEGA, v_move) > 0.03
    bridge, _, crane = _bridge()
    plant = CranePlant(crane, trolley_velocity=v_move)  # in steady motion, no sway

    def move_only(t: float, out: object):
        return [
            (Source.SHAPER, Reference(t)),
            (Source.TRAJECTORY, Reference(t, trolley_velocity=v_move)),
        ]

    log = run(bridge, plant, 2.0, move_only)
    assert log.source[-1] is Source.TRAJECTORY

    def operator_takes_over(t: float, out: object):
        v, a = zv_ramp(t - 2.0, v_final=-0.5)  # the operator pushes the other way
        return [
            (Source.SHAPER, Reference(t, trolley_velocity=v, trolley_acceleration=a)),
            (Source.TRAJECTORY, Reference(t, trolley_velocity=v_move)),  # still publishing
        ]

    log = run(bridge, plant, 20.0, operator_takes_over, t0=2.0)
    taken = next(i for i, s in enumerate(log.source) if s is Source.SHAPER)
    assert "abort_move" in log.events[taken]
    assert log.t[taken] <= 2.0 + 2 * DT  # at once: the first non-zero shaper reference
    assert all(s is Source.SHAPER for s in log.source[taken:])
    assert bridge.counters.moves_aborted == 1
    # bumpless: the reference is continuous across the hand-over (no jump to the shaper's 0)
    assert np.max(np.abs(np.diff(log.v_ref))) < 2 * A_MAX * DT
    assert log.v[-1] == pytest.approx(-0.5, abs=0.01)
    assert np.max(np.abs(log.theta[-300:])) < 0.01


def test_stale_source_ignored_on_the_plant() -> None:
    crane = CraneParams(rope_length=ROPE)
    bridge = DriveBridge(BridgeParams.from_crane(crane, control_period_s=DT))
    plant = CranePlant(crane)

    def stale_move(t: float, out: object):
        return [
            (Source.SHAPER, Reference(t)),
            (Source.TRAJECTORY, Reference(t - 0.25, trolley_velocity=1.0)),  # 0.25 s old
        ]

    log = run(bridge, plant, 3.0, stale_move)
    assert all(s is Source.SHAPER for s in log.source)
    assert np.max(np.abs(log.x)) < 1e-6


def test_nonfinite_reference_rejected_on_the_plant() -> None:
    bridge, plant, _ = _bridge()

    def some_nan(t: float, out: object):
        k = int(round(t / DT))
        v = math.nan if k % 7 == 3 else V_MAX
        a = math.inf if k % 11 == 5 else 0.0
        return [(Source.SHAPER, Reference(t, trolley_velocity=v, trolley_acceleration=a))]

    log = run(bridge, plant, 2.0, some_nan)
    assert np.all(np.isfinite(log.force))
    assert bridge.counters.rejected_nonfinite_shaper == sum(
        1 for k in range(200) if k % 7 == 3 or k % 11 == 5
    )
    assert np.max(np.abs(log.v - V_MAX)) < 0.01  # the good references still drive


# --------------------------------------------------------------------------- soft limit
def test_soft_limit_full_speed_toward_end_stops_before_it() -> None:
    # 20 m of rope: there an unshaped stop would leave 0.044 rad (see unshaped_residual)
    bridge, plant, crane = _bridge(20.0, end_stops=True)
    # the operator holds full speed toward +x (trolley_max = 37 m) all the way
    log = run(bridge, plant, 35.0, steady(V_MAX))
    assert plant.trolley_stop_contacts == 0
    margin = bridge.params.trolley_limits.margin_m
    assert np.max(log.x) < crane.trolley_max - 0.5 * margin
    assert np.max(log.x) > crane.trolley_max - 2.0 * margin  # and not far short
    assert abs(log.v[-1]) < 0.01
    events = [e for ev in log.events for e in ev]
    assert events.count("trolley:soft_limit_max") == 1
    # the stop was shaped: no residual sway at the end of travel
    assert np.max(np.abs(log.theta[-500:])) < 0.01
    # reversing the joystick drives away from the limit again
    log = run(bridge, plant, 40.0, steady(-0.5), t0=35.0)
    assert log.v[-1] < -0.4


def test_soft_limit_force_mode_stops_before_the_end() -> None:
    crane = CraneParams(rope_length=ROPE, end_stops=True)
    params = BridgeParams.from_crane(
        crane,
        trolley={"mode": DriveMode.FORCE, "force_max_n": 20_000.0},
        control_period_s=DT,
    )
    bridge = DriveBridge(params)
    plant = CranePlant(crane, trolley_position=20.0, trolley_velocity=V_MAX)
    # demand 0: force mode coasts at 2 m/s (no friction) toward the end
    log = run(bridge, plant, 25.0, steady(0.0))
    assert plant.trolley_stop_contacts == 0
    assert np.max(log.x) < crane.trolley_max
    assert abs(log.v[-1]) < 0.02
    assert np.max(np.abs(log.theta[-500:])) < 0.01


# -------------------------------------------------------------------------- force, hoist
def test_force_mode_on_the_plant() -> None:
    crane = CraneParams(rope_length=ROPE)
    params = BridgeParams.from_crane(
        crane,
        trolley={
            "mode": DriveMode.FORCE,
            "force_max_n": 20_000.0,
            "force_rate_max_n_s": math.inf,
        },
        control_period_s=DT,
    )
    bridge = DriveBridge(params)
    plant = CranePlant(crane)
    log = run(bridge, plant, 2.0, steady(0.5 * V_MAX))  # demand 0.5
    assert_allclose(log.force, 10_000.0)
    # a force-driven cart: the centre of mass accelerates at F / (M + m)
    m, big_m = crane.payload_mass, crane.trolley_mass
    out = plant.output()
    v_cm = out.trolley_velocity + m / (big_m + m) * ROPE * out.trolley_rate * math.cos(
        out.trolley_angle
    )
    assert v_cm == pytest.approx(10_000.0 * 2.0 / (big_m + m), rel=1e-3)


def test_hoist_never_beyond_rope_max_on_the_plant() -> None:
    crane = CraneParams(rope_length=40.0)  # rope_limits off: only the bridge protects
    bridge = DriveBridge(BridgeParams.from_crane(crane, control_period_s=DT))
    plant = CranePlant(crane)

    def lower(t: float, out: object):
        return [(Source.SHAPER, Reference(t, rope_rate=5.0))]

    log = run(bridge, plant, 15.0, lower)
    assert np.max(log.rope) <= crane.rope_max + 1e-6
    assert log.rope[-1] == pytest.approx(crane.rope_max, abs=0.05)
    assert np.max(np.abs(log.hoist)) <= crane.hoist_max_rate + 1e-12
    assert np.max(np.abs(np.diff(log.hoist))) <= crane.hoist_max_accel * DT * (1 + 1e-9)


def test_waiting_for_state_gives_zero_force() -> None:
    bridge = DriveBridge()
    bridge.on_reference(Source.SHAPER, Reference(0.0, trolley_velocity=1.0))
    cmd = bridge.step(0.0)
    assert cmd.status is DriveStatus.WAITING_FOR_STATE
    assert (cmd.trolley_force_n, cmd.gantry_force_n, cmd.hoist_rate_m_s) == (0.0, 0.0, 0.0)
    assert cmd.level == 2 and "waiting_for_state" in cmd.message
    bridge.on_state(DriveState(0.01))
    cmd = bridge.step(0.01)
    assert cmd.source is Source.SHAPER and cmd.reason is StopReason.NONE


def test_gantry_axis_lost_reference_stops_sway_free() -> None:
    rope = 20.0  # at 20 m an unshaped stop from 1.5 m/s would leave 0.06 rad
    crane = CraneParams(rope_length=rope)
    bridge = DriveBridge(BridgeParams.from_crane(crane, control_period_s=DT))
    plant = CranePlant(crane, gantry_velocity=1.5)
    omega = math.sqrt(G / rope)
    assert unshaped_residual(omega, 1.5) > 0.02
    angles, speeds = [], []
    for k in range(int(round(30.0 / DT))):
        t = k * DT
        out = plant.output()
        bridge.on_state(DriveState.from_plant(out))
        if t < 2.0:
            bridge.on_reference(Source.SHAPER, Reference(t, gantry_velocity=1.5))
        cmd = bridge.step(t)
        plant.advance(cmd.trolley_force_n, cmd.gantry_force_n, cmd.hoist_rate_m_s, DT)
        angles.append(out.gantry_angle)
        speeds.append(out.gantry_velocity)
    assert cmd.status is DriveStatus.STOPPED
    assert abs(speeds[-1]) < 0.01
    assert np.max(np.abs(angles[-800:])) < 0.01


def test_live_parameter_change_and_validation() -> None:
    bridge, plant, _ = _bridge()
    run(bridge, plant, 1.0, steady(V_MAX))
    tighter = bridge.params.replace_checked(
        trolley=bridge.params.trolley.replace_checked(force_max_n=5_000.0)
    )
    bridge.update_params(tighter)

    def brake(t: float, out: object):
        return [(Source.SHAPER, Reference(t, trolley_velocity=0.0, trolley_acceleration=-1.0))]

    log = run(bridge, plant, 2.0, brake, t0=1.0)
    assert np.max(np.abs(log.force)) <= 5_000.0
    with pytest.raises(ValueError, match="control_period_s=0"):
        bridge.params.replace_checked(control_period_s=0.0)
    with pytest.raises(ValueError, match="trolley=.*AxisParams"):
        BridgeParams(trolley=None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown parameter"):
        bridge.params.replace_checked(command_timeout=0.5)


def _brake_to(target: float, start: float, v0: float) -> Feed:
    """A planned move's reference: v0 toward +x, braking at A_MAX to stop exactly at target
    (the shaped-ramp braking envelope of the soft limit is longer than this)."""
    t_brake = (target - start - v0 * v0 / (2 * A_MAX)) / v0  # cruise until then

    def feed(t: float, out: object) -> list:
        if t < t_brake:
            v, a = v0, 0.0
        else:
            v, a = max(v0 - A_MAX * (t - t_brake), 0.0), -A_MAX if t < t_brake + v0 / A_MAX else 0.0
        return [(Source.TRAJECTORY, Reference(t, trolley_velocity=v, trolley_acceleration=a))]

    return feed


def test_soft_limit_leaves_a_planned_move_to_near_the_limit_alone() -> None:
    # A move that stops 1.5 m before trolley_max: inside the guard's braking envelope, and
    # within the travel limits the planner checks. The guard must not bend it...
    bridge, plant, crane = _bridge(10.0, end_stops=True)
    target = crane.trolley_max - 1.5
    plant = CranePlant(crane, trolley_position=target - 20.0, trolley_velocity=1.0)
    log = run(bridge, plant, 40.0, _brake_to(target, target - 20.0, 1.0))
    assert not any("soft_limit" in e for ev in log.events for e in ev)
    assert abs(log.x[-1] - target) < 0.05
    # ...while the same reference from the operator's shaper is capped by it.
    bridge, _, _ = _bridge(10.0, end_stops=True)
    plant = CranePlant(crane, trolley_position=target - 20.0, trolley_velocity=1.0)

    def as_operator(t: float, out: object) -> list:
        return [(Source.SHAPER, ref) for _, ref in _brake_to(target, target - 20.0, 1.0)(t, out)]

    log = run(bridge, plant, 40.0, as_operator)
    assert any("soft_limit" in e for ev in log.events for e in ev)
