"""The drive bridge core: arbitration, watchdog, bumpless hand-over, soft limits, drives.

:class:`DriveBridge` is what the ROS ``drive_node`` wraps: it is fed references
(:meth:`DriveBridge.on_reference`) and state feedback (:meth:`DriveBridge.on_state`) and,
each control step, :meth:`DriveBridge.step` returns a :class:`BridgeCommand` (the
DriveForce fields, the active source, a status for /diagnostics and the step's events).

Per horizontal axis and step, in speed mode:

1. The owner's reference :math:`(v_b, a_b)` (zero while the watchdog stops the crane).
2. Bumpless hand-over. On every change of owner (and when a stop begins or the drive
   resumes) the jump :math:`\\Delta = v_{prev} - v_b - \\sum_j o_j(t)` between the
   previous reference and the new one is added as an offset :math:`o(t)` that decays to
   zero along a shaped ramp (:class:`~crane_drive.shaped_ramp.ShapedRamp`, the axis's
   deceleration limit, a ZV (or the node's) shaper at :math:`\\sqrt{g/L}` for the current
   rope length). The sum of sway-free signals is sway-free, so a hand-over from a steady
   speed leaves no sway. A watchdog stop is exactly this with :math:`v_b = 0`: a shaped
   deceleration from the current speed, never a hard brake.
3. The soft travel limit (:class:`~crane_drive.soft_limits.SoftLimitGuard`).
4. The closed sway loop (:mod:`crane_drive.sway_control`, ``sway_mode``): the correction
   of the reference for what it did not plan, from the sway sensor through the estimator.
   In ``off`` it only supplies the rope force of the reference's own sway.
5. The PI speed loop (:mod:`crane_drive.speed_loop`), whose feed-forward carries the
   planned force: :math:`M_{axis} a - m\\,T\\sin\\theta/m` of the sway the loop reports.

Without fresh state feedback the speed loop cannot close; the bridge then stops open loop:
the force is :math:`(M+m)\\,\\bar{\\dot v}(t)` of a shaped ramp from the estimated
centre-of-mass speed, shaped at the force-driven frequency
:math:`\\sqrt{(M+m)g/(ML)}`. The total horizontal momentum obeys :math:`(M+m)\\dot v_{cm} =
F` exactly, so the ramp brings the centre of mass to rest, and the ZV shaping at that
frequency cancels the sway of the force-driven pendulum. The force of each step is the
ramp's mean acceleration over the coming control period, so a zero-order hold applies
exactly the ramp's impulse whatever the phase of its edges. Force-mode axes use the same
feed-forward stop for the watchdog and the soft limits (their demand sets the force, so a
speed reference cannot stop them).

The hoist's rope-rate reference passes through :class:`~crane_drive.hoist.HoistLimiter`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from crane_common.shapers import sway_frequency
from crane_common.validation import check_range, replace_checked
from crane_drive.arbitration import (
    Arbiter,
    ArbiterDecision,
    ArbiterParams,
    Counters,
    DriveStatus,
    Reference,
    Source,
    StopReason,
    diagnostic_level,
)
from crane_drive.hoist import HoistLimiter, HoistParams
from crane_drive.shaped_ramp import (
    ImpulseShaper,
    ShapedRamp,
    ShaperDesign,
    zv_shaper,
)
from crane_drive.soft_limits import BrakingModel, SoftLimitGuard, SoftLimitParams
from crane_drive.speed_loop import AxisDrive, AxisParams, DriveMode
from crane_drive.sway_control import (
    AxisCommand,
    SwayAxisLoop,
    SwayControlMode,
    SwayControlParams,
)
from crane_drive.sway_estimator import EstimatorHealth, MeasurementStatus

#: the two horizontal axes, in DriveForce order
AXES = ("trolley", "gantry")


@dataclass(frozen=True)
class DriveState:
    """State feedback (TrolleyState fields the bridge uses), stamped [s]."""

    stamp_s: float
    trolley_position: float = 0.0  #: [m]
    trolley_velocity: float = 0.0  #: [m/s]
    gantry_position: float = 0.0  #: [m]
    gantry_velocity: float = 0.0  #: [m/s]
    rope_length: float = 10.0  #: [m]
    rope_rate: float = 0.0  #: [m/s]

    def is_finite(self) -> bool:
        """True when no field is NaN or infinite."""
        isfinite = math.isfinite  # checked every step: no generator
        return (
            isfinite(self.stamp_s)
            and isfinite(self.trolley_position)
            and isfinite(self.trolley_velocity)
            and isfinite(self.gantry_position)
            and isfinite(self.gantry_velocity)
            and isfinite(self.rope_length)
            and isfinite(self.rope_rate)
        )

    def position(self, axis: str) -> float:
        """Position of ``axis`` [m]."""
        return self.trolley_position if axis == "trolley" else self.gantry_position

    def velocity(self, axis: str) -> float:
        """Velocity of ``axis`` [m/s]."""
        return self.trolley_velocity if axis == "trolley" else self.gantry_velocity

    @classmethod
    def from_plant(cls, out: Any) -> DriveState:
        """From a crane_sim ``PlantOutput`` (duck-typed)."""
        return cls(
            stamp_s=out.time,
            trolley_position=out.trolley_position,
            trolley_velocity=out.trolley_velocity,
            gantry_position=out.gantry_position,
            gantry_velocity=out.gantry_velocity,
            rope_length=out.rope_length,
            rope_rate=out.rope_rate,
        )


@dataclass(frozen=True)
class SwayReading:
    """A sway sensor reading (SwayAngle fields), stamped with its control step [s]."""

    stamp_s: float
    trolley_angle: float  #: [rad]
    gantry_angle: float  #: [rad]
    status: MeasurementStatus = MeasurementStatus.FRESH
    age_s: float = 0.0  #: the sample was taken at stamp_s - age_s

    def for_axis(self, axis: str) -> tuple[float, float, MeasurementStatus]:
        """``(sample_time_s, angle_rad, status)`` of ``axis``'s plane."""
        angle = self.trolley_angle if axis == "trolley" else self.gantry_angle
        return (self.stamp_s - self.age_s, angle, self.status)


@dataclass(frozen=True)
class BridgeParams:
    """Everything the bridge needs; build from the shared crane description with
    :meth:`from_crane`."""

    trolley: AxisParams = field(default_factory=AxisParams)
    gantry: AxisParams = field(
        default_factory=lambda: AxisParams.tuned(
            175_000.0, 30_000.0, force_max_n=250_000.0, force_rate_max_n_s=800_000.0
        )
    )
    hoist: HoistParams = field(default_factory=HoistParams)
    trolley_limits: SoftLimitParams = field(default_factory=SoftLimitParams)
    gantry_limits: SoftLimitParams = field(
        default_factory=lambda: SoftLimitParams(position_min_m=-50.0, position_max_m=50.0)
    )
    arbiter: ArbiterParams = field(default_factory=ArbiterParams)
    gravity_m_s2: float = 9.81
    control_period_s: float = 0.01  #: nominal step [s]: first step and open-loop stops
    sway_damping_ratio: float = 0.0  #: used by the default ZV shaper design [1]
    rest_speed_m_s: float = 0.01  #: |v| below which a stopped axis counts as at rest
    #: Apply the soft travel limits to a running move too. Off by default: the planner
    #: checks its whole plan against the same travel limits (ErrorTrajectoryOutsideLimits)
    #: and the trajectory node refuses targets outside them, while the guard's shaped-ramp
    #: braking envelope is not the plan's braking: latching it on a move that brakes to a
    #: target near the limit bent the move (seen: 8.5 cm off target, twice the sway).
    soft_limits_on_moves: bool = False
    #: the closed sway loop's mode; ``positioning`` positions the load on moves and damps
    #: under the operator (the operator drives the trolley)
    sway_mode: SwayControlMode = SwayControlMode.OFF
    trolley_sway: SwayControlParams = field(default_factory=SwayControlParams)
    gantry_sway: SwayControlParams = field(
        default_factory=lambda: SwayControlParams(accel_max_m_s2=0.2, speed_max_m_s=0.75)
    )

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "sway_mode", SwayControlMode(self.sway_mode))
        except ValueError:
            raise ValueError(
                f"sway_mode={self.sway_mode!r} is not one of {[m.value for m in SwayControlMode]}"
            ) from None
        for name, kind in (
            ("trolley_sway", SwayControlParams),
            ("gantry_sway", SwayControlParams),
            ("trolley", AxisParams),
            ("gantry", AxisParams),
            ("hoist", HoistParams),
            ("trolley_limits", SoftLimitParams),
            ("gantry_limits", SoftLimitParams),
            ("arbiter", ArbiterParams),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"{name}={getattr(self, name)!r} must be a {kind.__name__}")
        check_range("gravity_m_s2", self.gravity_m_s2, 0.0, 100.0, low_open=True)
        check_range("control_period_s", self.control_period_s, 0.0, 1.0, low_open=True)
        check_range("sway_damping_ratio", self.sway_damping_ratio, 0.0, 1.0, high_open=True)
        check_range("rest_speed_m_s", self.rest_speed_m_s, 0.0, 1.0, low_open=True)

    def replace_checked(self, **changes: Any) -> BridgeParams:
        """Validated copy with ``changes``."""
        return replace_checked(self, **changes)

    def axis(self, name: str) -> AxisParams:
        """Axis params by name."""
        return self.trolley if name == "trolley" else self.gantry

    def limits(self, name: str) -> SoftLimitParams:
        """Soft-limit params by axis name."""
        return self.trolley_limits if name == "trolley" else self.gantry_limits

    def sway(self, name: str) -> SwayControlParams:
        """Sway-loop params by axis name."""
        return self.trolley_sway if name == "trolley" else self.gantry_sway

    @classmethod
    def from_crane(
        cls,
        crane: Any,
        *,
        trolley: dict[str, Any] | None = None,
        gantry: dict[str, Any] | None = None,
        margin_m: float = 0.5,
        **others: Any,
    ) -> BridgeParams:
        """From an object with crane_sim ``CraneParams`` attribute names.

        Masses, travel range, rope range, hoist limits and gravity come from ``crane``;
        ``trolley``/``gantry`` are extra :meth:`AxisParams.tuned` keyword arguments (force
        limits, mode, speeds). Gains are tuned for the masses. Defaults: trolley F_max 60
        kN and 200 kN/s; gantry F_max 250 kN and 800 kN/s (the same headroom over
        (M+m) a_max).
        """
        m = crane.payload_mass
        t_kw: dict[str, Any] = {"force_max_n": 60_000.0, "force_rate_max_n_s": 200_000.0}
        t_kw.update(trolley or {})
        g_kw: dict[str, Any] = {"force_max_n": 250_000.0, "force_rate_max_n_s": 800_000.0}
        g_kw.update(gantry or {})
        trolley_axis = AxisParams.tuned(crane.trolley_mass, m, **t_kw)
        gantry_axis = AxisParams.tuned(crane.gantry_mass + crane.trolley_mass, m, **g_kw)
        sway = others.pop("sway", {})

        def loop(axis: AxisParams) -> SwayControlParams:
            return SwayControlParams(
                gravity_m_s2=crane.gravity,
                accel_max_m_s2=axis.decel_max_m_s2,
                speed_max_m_s=axis.speed_max_m_s,
                **sway,
            )

        return cls(
            trolley=trolley_axis,
            gantry=gantry_axis,
            trolley_sway=loop(trolley_axis),
            gantry_sway=loop(gantry_axis),
            hoist=HoistParams.from_crane(crane),
            trolley_limits=SoftLimitParams(crane.trolley_min, crane.trolley_max, margin_m),
            gantry_limits=SoftLimitParams(crane.gantry_min, crane.gantry_max, margin_m),
            gravity_m_s2=crane.gravity,
            sway_damping_ratio=getattr(crane, "sway_damping_ratio", 0.0),
            **others,
        )


@dataclass(frozen=True)
class BridgeCommand:
    """One step's output: DriveForce fields plus what /diagnostics needs."""

    stamp_s: float
    trolley_force_n: float
    gantry_force_n: float
    hoist_rate_m_s: float
    source: Source | None
    status: DriveStatus
    reason: StopReason
    events: tuple[str, ...]
    level: int  #: diagnostic_msgs level (0 OK, 1 WARN, 2 ERROR)
    trolley_reference: tuple[float, float]  #: (v [m/s], a [m/s^2]) fed to the speed loop
    gantry_reference: tuple[float, float]
    soft_limit_active: tuple[bool, bool]  #: (trolley, gantry)
    #: the sway loop's step per axis (None where it did not run: force mode, open loop)
    sway: tuple[AxisCommand | None, AxisCommand | None] = (None, None)
    sway_note: str = ""  #: why the sway loop is faded out, if it is

    @property
    def message(self) -> str:
        """Human-readable status line for DiagnosticStatus.message."""
        text = self.status.value
        if self.reason is not StopReason.NONE:
            text += f" ({self.reason.value})"
        if self.source is not None:
            text += f", source {self.source.value}"
        limited = [a for a, on in zip(AXES, self.soft_limit_active, strict=True) if on]
        if limited:
            text += ", soft limit: " + "+".join(limited)
        if self.sway_note:
            text += f", sway loop: {self.sway_note}"
        return text


class _Axis:
    """Per-axis memory of the bridge."""

    def __init__(
        self,
        name: str,
        params: AxisParams,
        limits: SoftLimitParams,
        braking_model: BrakingModel | None,
        sway: SwayControlParams,
    ) -> None:
        self.name = name
        self.drive = AxisDrive(params)
        self.sway = SwayAxisLoop(sway)
        self.sway_command: AxisCommand | None = None
        self.guard = SoftLimitGuard(limits, params.decel_max_m_s2, braking_model)
        self.offsets: list[ShapedRamp] = []
        self.ff_stop: ShapedRamp | None = None
        self.v_prev: float | None = None  #: previous reference before the soft limit [m/s]
        self.v_est = 0.0  #: centre-of-mass speed estimate for open-loop stops [m/s]

    @property
    def params(self) -> AxisParams:
        return self.drive.params

    def at_rest(self, t_s: float, v_meas: float | None, rest: float) -> bool:
        ramps_done = not self.offsets and (self.ff_stop is None or self.ff_stop.done(t_s))
        speed_ok = abs(v_meas if v_meas is not None else self.v_est) < rest
        return ramps_done and speed_ok


class DriveBridge:
    """The drive bridge (module docstring).

    Parameters
    ----------
    params : BridgeParams
    shaper_design : callable, optional
        ``omega [rad/s] -> ImpulseShaper`` used for stops, hand-overs and soft limits.
        Default: ZV with ``params.sway_damping_ratio``. The node passes the active shaper's.
        It must be a function of ``omega`` alone: its shapers are memoized by ``omega`` (and
        ``params.sway_damping_ratio``), since the rope, and so the shaper, changes only
        while hoisting.
    braking_model : callable, optional
        ``speed [m/s] -> distance [m]`` for the soft limits (default: the shaped-ramp
        model with the shaper's centroid, :func:`~crane_drive.soft_limits.braking_distance`).
    """

    def __init__(
        self,
        params: BridgeParams | None = None,
        shaper_design: ShaperDesign | None = None,
        braking_model: BrakingModel | None = None,
    ) -> None:
        self.params = params or BridgeParams()
        self._shaper_design: Callable[[float], ImpulseShaper] = shaper_design or (
            lambda omega: zv_shaper(omega, self.params.sway_damping_ratio)
        )
        self.arbiter = Arbiter(self.params.arbiter)
        self._axes = {
            name: _Axis(
                name,
                self.params.axis(name),
                self.params.limits(name),
                braking_model,
                self.params.sway(name),
            )
            for name in AXES
        }
        self._reading: SwayReading | None = None
        self._reading_stamp: float | None = None
        self._positioning = False  # the last active source was a move
        self.hoist = HoistLimiter(self.params.hoist)
        #: the shapers designed so far, by (omega, damping ratio): see ``_shaper``
        self._shapers: dict[tuple[float, float], ImpulseShaper] = {}
        self._state: DriveState | None = None
        self._t_prev: float | None = None
        self._open_loop = False

    # ----------------------------------------------------------------- inputs
    @property
    def counters(self) -> Counters:
        """Event counters (shared with the arbiter)."""
        return self.arbiter.counters

    def on_reference(
        self, source: Source | str, ref: Reference, now_s: float | None = None
    ) -> bool:
        """Feed a reference; NaN/inf, out-of-order or (given ``now_s``) stale ones are rejected."""
        return self.arbiter.on_reference(source, ref, now_s)

    def on_state(self, state: DriveState) -> bool:
        """Feed state feedback; non-finite or older-than-latest states are rejected."""
        if not state.is_finite():
            self.arbiter.on_state(state.stamp_s, finite=False)
            return False
        if self._state is not None and state.stamp_s < self._state.stamp_s:
            self.counters.rejected_out_of_order += 1
            return False
        self._state = state
        self.arbiter.on_state(state.stamp_s)
        return True

    def on_sway(self, reading: SwayReading) -> bool:
        """Feed the newest sway reading; the next :meth:`step` hands it to the estimators.

        A reading not newer than the last one fed is ignored (returns False): each sample
        is applied once.
        """
        if self._reading_stamp is not None and reading.stamp_s <= self._reading_stamp:
            return False
        self._reading = reading
        self._reading_stamp = reading.stamp_s
        return True

    def sway_counters(self) -> dict[str, int]:
        """The sway loops' and estimators' counters, per axis (for /diagnostics)."""
        out: dict[str, int] = {}
        for name, axis in self._axes.items():
            for key, value in {
                **axis.sway.counters.as_dict(),
                **axis.sway.estimator.counters.as_dict(),
            }.items():
                out[f"{name}_{key}"] = value
        return out

    def update_params(self, params: BridgeParams) -> None:
        """Live parameter change (validated by construction); controller memory is kept."""
        self.params = params
        self.arbiter.params = params.arbiter
        for name, axis in self._axes.items():
            axis.drive.params = params.axis(name)
            axis.guard.params = params.limits(name)
            axis.guard.decel_m_s2 = params.axis(name).decel_max_m_s2
            if params.sway(name) != axis.sway.params:
                axis.sway = SwayAxisLoop(params.sway(name))
        self.hoist.params = params.hoist

    # ------------------------------------------------------------------- step
    def _shaper(self, omega: float) -> ImpulseShaper:
        """The design's shaper at ``omega``, designed once per frequency.

        Every speed-mode step asks for one; without the memo that was a new ZV shaper (and
        its validation) per axis and step, at a rope that changes only while hoisting.
        """
        key = (omega, self.params.sway_damping_ratio)
        shaper = self._shapers.get(key)
        if shaper is None:
            if len(self._shapers) >= 64:  # hoisting: a new rope each step
                self._shapers.clear()
            shaper = self._shapers[key] = self._shaper_design(omega)
        return shaper

    def _shaper_speed_mode(self, rope_m: float) -> ImpulseShaper:
        return self._shaper(sway_frequency(rope_m, self.params.gravity_m_s2))

    def _shaper_force_mode(self, axis: _Axis, rope_m: float) -> ImpulseShaper:
        p = axis.params
        omega = sway_frequency(
            rope_m,
            self.params.gravity_m_s2,
            axis_mass_kg=p.axis_mass_kg,
            payload_mass_kg=p.payload_mass_kg,
        )
        return self._shaper(omega)

    def _ff_stop_force(self, axis: _Axis, ramp: ShapedRamp, t_s: float, dt_s: float) -> float:
        target = axis.params.total_mass_kg * ramp.mean_derivative(t_s, self.params.control_period_s)
        return axis.drive.apply_force(target, dt_s)

    def step(self, now_s: float) -> BridgeCommand:
        """Compute the command for the control step at ``now_s`` [s]."""
        dt = self.params.control_period_s
        if self._t_prev is not None and now_s > self._t_prev:
            dt = now_s - self._t_prev
        self._t_prev = now_s
        decision = self.arbiter.decide(now_s)
        events = list(decision.events)
        state = self._state

        if decision.status is DriveStatus.WAITING_FOR_STATE or state is None:
            return BridgeCommand(
                now_s,
                0.0,
                0.0,
                0.0,
                None,
                decision.status,
                decision.reason,
                tuple(events),
                diagnostic_level(decision.status, decision.reason),
                (0.0, 0.0),
                (0.0, 0.0),
                (False, False),
            )

        rope = state.rope_length
        open_loop = not decision.state_fresh
        if open_loop != self._open_loop:
            for axis in self._axes.values():
                axis.offsets.clear()
                axis.ff_stop = None
                axis.guard.reset()
                # back on feedback: the new reference chain starts from the measured speed
                axis.v_prev = None
            self._open_loop = open_loop
        if decision.source is Source.TRAJECTORY and decision.status is DriveStatus.MOVE:
            self._positioning = True
        elif decision.source is Source.SHAPER and decision.reference is not None:
            if decision.reference.active:
                self._positioning = False

        forces: dict[str, float] = {}
        refs: dict[str, tuple[float, float]] = {}
        for name, axis in self._axes.items():
            v_meas = None if open_loop else state.velocity(name)
            if v_meas is not None:
                axis.v_est = v_meas
            force, ref, event = self._step_axis(axis, decision, state, v_meas, now_s, dt)
            if event is not None:
                events.append(f"{name}:{event}")
                self.counters.soft_limit_stops += 1
            forces[name], refs[name] = force, ref
            if axis.sway_command is None and axis.sway.started:
                # force mode or open loop: the loop starts anew when it runs again
                axis.sway.reset()
            # open loop the CM speed is integrated from the applied force
            if v_meas is None:
                axis.v_est += force * dt / axis.params.total_mass_kg

        self._reading = None  # each reading is handed to the estimators once
        rope_ref = decision.reference.rope_rate if decision.reference is not None else 0.0
        hoist_rate = self.hoist.step(rope_ref, rope, dt)
        sway = (self._axes["trolley"].sway_command, self._axes["gantry"].sway_command)
        note = self._sway_note()

        status = decision.status
        if status is DriveStatus.STOPPING:
            rest = self.params.rest_speed_m_s
            rope_meas = None if open_loop else state.rope_rate
            if (
                all(
                    a.at_rest(now_s, None if open_loop else state.velocity(n), rest)
                    for n, a in self._axes.items()
                )
                and hoist_rate == 0.0
                and (rope_meas is None or abs(rope_meas) < rest)
            ):
                self.arbiter.mark_stop_complete()
                status = DriveStatus.STOPPED
        level = diagnostic_level(status, decision.reason)
        if note and level == 0:
            level = 1  # WARN: the loop is faded out, the open-loop path goes on
        return BridgeCommand(
            now_s,
            forces["trolley"],
            forces["gantry"],
            hoist_rate,
            decision.source,
            status,
            decision.reason,
            tuple(events),
            level,
            refs["trolley"],
            refs["gantry"],
            (self._axes["trolley"].guard.active, self._axes["gantry"].guard.active),
            sway,
            note,
        )

    def _loop_mode(self) -> SwayControlMode:
        mode = self.params.sway_mode
        if mode is SwayControlMode.POSITIONING and not self._positioning:
            return SwayControlMode.DAMPING  # the operator drives the trolley
        return mode

    def _sway_note(self) -> str:
        """Why the sway loop is not fully in, or "" (mode off, or the loop is in)."""
        if self.params.sway_mode is SwayControlMode.OFF:
            return ""
        notes = []
        for name, axis in self._axes.items():
            if axis.sway_command is None:
                continue
            health = axis.sway.estimator.health()
            if health is not EstimatorHealth.OK:
                notes.append(f"{name} {health.value}")
        return ", ".join(notes)

    def _step_axis(
        self,
        axis: _Axis,
        decision: ArbiterDecision,
        state: DriveState,
        v_meas: float | None,
        now_s: float,
        dt: float,
    ) -> tuple[float, tuple[float, float], str | None]:
        p = axis.params
        name = axis.name
        ref = decision.reference
        if ref is not None:
            v_b = ref.trolley_velocity if name == "trolley" else ref.gantry_velocity
            a_b = ref.trolley_acceleration if name == "trolley" else ref.gantry_acceleration
        else:
            v_b, a_b = 0.0, 0.0
        rope = state.rope_length

        axis.sway_command = None
        # --- open loop (no state feedback) or a force-mode watchdog stop: feed-forward stop
        if v_meas is None or (p.mode is DriveMode.FORCE and ref is None):
            if axis.ff_stop is None:
                axis.ff_stop = ShapedRamp(
                    now_s, axis.v_est, p.decel_max_m_s2, self._shaper_force_mode(axis, rope)
                )
            force = self._ff_stop_force(axis, axis.ff_stop, now_s, dt)
            return force, (axis.ff_stop.value(now_s), axis.ff_stop.derivative(now_s)), None
        axis.ff_stop = None

        position = state.position(name)
        if p.mode is DriveMode.FORCE:
            shaper = self._shaper_force_mode(axis, rope)
            event = axis.guard.latch_if_needed(now_s, position, v_meas, shaper, 1.5 * dt)
            demand = v_b / p.speed_max_m_s
            guard = axis.guard
            if guard.active and guard.ramp is not None:
                if not guard.ramp.done(now_s):
                    force = self._ff_stop_force(axis, guard.ramp, now_s, dt)
                    return force, (guard.ramp.value(now_s), guard.ramp.derivative(now_s)), event
                if demand * guard.direction > 0.0:
                    demand = 0.0  # still pushing toward the limit: no force that way
                else:
                    guard.reset()
            force = axis.drive.step(demand * p.speed_max_m_s, a_b, v_meas, dt)
            return force, (v_b, a_b), event

        # --- speed mode: bumpless hand-over offsets, soft limit, speed loop
        shaper = self._shaper_speed_mode(rope)
        if axis.v_prev is None:
            axis.v_prev = v_meas
            handover = True
        else:
            handover = decision.handover
        if handover:
            current = v_b + math.fsum(o.value(now_s) for o in axis.offsets)
            mismatch = axis.v_prev - current
            if abs(mismatch) > 1e-9:
                axis.offsets.append(ShapedRamp(now_s, mismatch, p.decel_max_m_s2, shaper))
        if axis.offsets:
            v = v_b + math.fsum(o.value(now_s) for o in axis.offsets)
            a = a_b + math.fsum(o.derivative(now_s) for o in axis.offsets)
            axis.offsets = [o for o in axis.offsets if not o.done(now_s)]
        else:  # the sums of no offsets, fsum(()) == 0.0 (which also turns -0.0 into 0.0)
            v, a = v_b + 0.0, a_b + 0.0
        axis.v_prev = v
        event = None
        if decision.source is not Source.TRAJECTORY or self.params.soft_limits_on_moves:
            v, a, event = axis.guard.apply(now_s, position, v, a, shaper, 1.5 * dt)
        else:
            axis.guard.reset()
        reading = self._reading.for_axis(name) if self._reading is not None else None
        cmd = axis.sway.step(
            now_s, position, v_meas, rope, state.rope_rate, v, a, reading, self._loop_mode()
        )
        axis.sway_command = cmd
        v, a = cmd.velocity_m_s, cmd.acceleration_m_s2
        force = axis.drive.step(v, a, v_meas, dt, cmd.rope_pull_m_s2)
        return force, (v, a), event
