"""The drives' own reaction to a lost master: a quick-stop ramp (what the plant applies
when the drive bridge stops answering).

A variable-frequency drive whose fieldbus master goes silent does not hold its last torque:
after its communication-loss timeout it ramps its speed to zero on its quick-stop ramp
(the fault reaction of CiA 402 / PROFIdrive, "OFF3"). The plant models that, so a killed
drive bridge leaves the simulated crane stopping the way a real one would: promptly, within
the force limits, but not sway-free (nothing shapes the ramp; the load swings with an
amplitude of about decel / g).

Per travel axis the ramp is ``v_r(t) = sign(v0) max(|v0| - a (t - t0), 0)`` and the force
is ``F = (M_axis + m) (dv_r/dt + k (v_r - v))``, clipped to the axis's F_max: a rigid-load
feed-forward plus a proportional speed loop of bandwidth ``k`` [rad/s]. The hoist's rate
command follows the same ramp at its own deceleration (the winch is speed-controlled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class AxisStop:
    """One axis's quick stop: mass moved, ramp, limits (SI)."""

    mass: float  # M_axis + m, the mass the drive accelerates with a rigid load [kg]
    deceleration: float  # quick-stop ramp [m/s^2]
    max_force: float  # |F| limit [N]
    gain: float = 5.0  # speed-loop bandwidth [rad/s]

    def __post_init__(self) -> None:
        for name in ("mass", "deceleration", "max_force", "gain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"AxisStop.{name} must be finite and > 0, got {value}")


def ramp(v0: float, deceleration: float, elapsed: float) -> tuple[float, float]:
    """Speed [m/s] and acceleration [m/s^2] of the quick-stop ramp ``elapsed`` s after start."""
    speed = abs(v0) - deceleration * max(elapsed, 0.0)
    if speed <= 0.0:
        return 0.0, 0.0
    return math.copysign(speed, v0), -math.copysign(deceleration, v0)


def axis_force(stop: AxisStop, v0: float, elapsed: float, velocity: float) -> float:
    """Drive force [N] that keeps the axis on its quick-stop ramp."""
    v_ref, a_ref = ramp(v0, stop.deceleration, elapsed)
    force = stop.mass * (a_ref + stop.gain * (v_ref - velocity))
    return max(-stop.max_force, min(stop.max_force, force))


@dataclass(frozen=True)
class QuickStop:
    """A quick stop engaged at ``t0`` [s] from the velocities the axes had then.

    ``command(t, trolley_velocity, gantry_velocity)`` gives (trolley force [N], gantry force
    [N], hoist rate command [m/s]).
    """

    trolley: AxisStop
    gantry: AxisStop
    hoist_deceleration: float  # [m/s^2]
    t0: float  # [s]
    trolley_v0: float  # [m/s]
    gantry_v0: float  # [m/s]
    hoist_v0: float  # rope rate at t0 [m/s]

    def command(
        self, t: float, trolley_velocity: float, gantry_velocity: float
    ) -> tuple[float, float, float]:
        elapsed = t - self.t0
        hoist_rate, _ = ramp(self.hoist_v0, self.hoist_deceleration, elapsed)
        return (
            axis_force(self.trolley, self.trolley_v0, elapsed, trolley_velocity),
            axis_force(self.gantry, self.gantry_v0, elapsed, gantry_velocity),
            hoist_rate,
        )

    def ramp_done(self, t: float) -> bool:
        """True once every axis's ramp has reached zero speed."""
        elapsed = t - self.t0
        return all(
            abs(v0) <= dec * elapsed
            for v0, dec in (
                (self.trolley_v0, self.trolley.deceleration),
                (self.gantry_v0, self.gantry.deceleration),
                (self.hoist_v0, self.hoist_deceleration),
            )
        )
