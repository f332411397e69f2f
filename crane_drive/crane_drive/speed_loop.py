"""Per-axis drive: PI speed loop with acceleration feed-forward (speed mode) or force mode.

Speed mode (a modern variable-frequency drive)
----------------------------------------------
.. math::

    e &= v_{ref} - v,\\qquad F_{ff} = M_{axis}\\,a_{ref} - m\\,r, \\\\
    F_u &= F_{ff} + K_p e + I, \\\\
    F &= \\operatorname{rate}_{\\dot F_{max}}\\big(\\operatorname{clip}_{F_{max}}(F_u)\\big), \\\\
    \\dot I &= K_i e + (F - F_u)/T_t.

``M_axis`` is the moving mass of the axis without the payload (the trolley for the trolley
axis; gantry plus trolley for the gantry axis), ``m`` the payload and :math:`r` the rope's
horizontal pull on the suspension point per unit load mass
(:func:`crane_drive.pendulum.rope_pull`) of the sway the reference implies: the force the
plan needs, so that the loop only corrects errors. Without it (``rope_pull_m_s2=None``) the
feed-forward is the quasi-static :math:`(M_{axis}+m)a_{ref}` (the load taken to follow the
suspension point), which misses the rope force of the planned sway.

Anti-windup is *back-calculation*: whenever the applied force ``F`` differs from the
unconstrained demand ``F_u`` (force limit or force-rate limit active) the integrator is
driven toward the value that would make them equal, with time constant ``T_t``
(``tracking_time_s``). It handles both limits with one mechanism and never freezes the
integrator at a stale value (as conditional integration can when the limit is the rate).

Tuning. The plant seen from the force is, linearized, with the pendulum,

.. math:: \\frac{v}{F} = \\frac{L s^2 + g}{s\\,(M_{axis} L s^2 + (M_{axis}+m) g)},

a collocated (passive, positive-real) mechanical impedance: zeros at
:math:`\\pm j\\sqrt{g/L}`, poles at :math:`\\pm j\\sqrt{(M_{axis}+m)g/(M_{axis}L)}`. Any PI
with positive gains closes a stable loop on it. Above the sway frequencies the plant is
:math:`1/(M_{axis}s)`, so the crossover is :math:`\\omega_c \\approx K_p / M_{axis}`;
:meth:`AxisParams.tuned` sets :math:`K_p = M_{axis}\\omega_c` with :math:`\\omega_c` = 10
rad/s by default and :math:`K_i = K_p\\,\\omega_c/4` (integral corner a quarter of the
crossover: the PI costs atan(1/4) = 14 deg at crossover, 76 deg of phase margin on the
:math:`1/(M s)` asymptote). On the bare axis mass that is a critically damped double pole
at :math:`-\\omega_c/2` = -5 rad/s (closed-loop -3 dB bandwidth about 12 rad/s), well above
the ~1 rad/s sway, so the load sees a stiff speed source and sways at
:math:`\\sqrt{g/L}`. The closed-loop sway pair sits near the undamped plant zeros: the
speed loop barely damps sway; the shaper upstream removes it. A finite loop is not
infinitely stiff: the pendulum's restoring force :math:`m g \\theta` pushes the axis back,
lowering the sway frequency by about 2 % at L = 10 m and 7 % at L = 2 m (6 rad/s would give
5 % and 12 %), which is why the default is on the stiff side. The back-calculation time
constant is :math:`T_t = T_i/2 = K_p/(2K_i)` = 0.2 s.

Force mode (paper 000's drive)
------------------------------
The demand :math:`u \\in [-1, 1]` (the shaped joystick fraction) sets the force directly:
:math:`F = \\operatorname{rate}_{\\dot F_{max}}(u F_{max})`.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any

from crane_common.validation import check_range, replace_checked


class DriveMode(enum.StrEnum):
    """How an axis turns references into force."""

    SPEED = "speed"  #: PI speed loop with acceleration feed-forward
    FORCE = "force"  #: demand fraction times F_max (paper 000)


#: default crossover of the speed loop [rad/s]
DEFAULT_BANDWIDTH_RAD_S = 10.0
#: integral corner as a fraction of the crossover [1]
DEFAULT_INTEGRAL_RATIO = 0.25


@dataclass(frozen=True)
class AxisParams:
    """Parameters of one horizontal axis drive. Defaults: the trolley of paper 000.

    ``force_max_n`` defaults to 60 kN: a speed loop needs headroom over the feed-forward
    (M+m) a_max = 55 t * 0.3 m/s^2 = 16.5 kN to correct errors and hold the swinging load
    (paper 000's 20 kN is a force-mode drive that only ever applies +-F). Gains are those of
    :meth:`tuned` for these masses (crossover 10 rad/s).
    """

    mode: DriveMode = DriveMode.SPEED
    axis_mass_kg: float = 25_000.0  #: moving mass without payload [kg]
    payload_mass_kg: float = 30_000.0  #: [kg]
    force_max_n: float = 60_000.0  #: |F| limit [N]
    force_rate_max_n_s: float = 200_000.0  #: |dF/dt| limit [N/s]; inf = none
    speed_max_m_s: float = 2.0  #: axis top speed [m/s] (demand 1 in force mode)
    decel_max_m_s2: float = 0.3  #: deceleration used by stops and soft limits [m/s^2]
    kp_n_s_m: float = 25_000.0 * DEFAULT_BANDWIDTH_RAD_S  #: proportional gain [N s/m]
    ki_n_m: float = 25_000.0 * DEFAULT_BANDWIDTH_RAD_S**2 * DEFAULT_INTEGRAL_RATIO  #: [N/m]
    tracking_time_s: float = 0.2  #: back-calculation time constant T_t [s] (T_i / 2)
    feedforward: bool = True  #: use the acceleration (and rope force) feed-forward

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "mode", DriveMode(self.mode))
        except ValueError:
            raise ValueError(
                f"mode={self.mode!r} is not one of {[m.value for m in DriveMode]}"
            ) from None
        check_range("axis_mass_kg", self.axis_mass_kg, 0.0, low_open=True)
        check_range("payload_mass_kg", self.payload_mass_kg, 0.0)
        check_range("force_max_n", self.force_max_n, 0.0, low_open=True)
        check_range(
            "force_rate_max_n_s", self.force_rate_max_n_s, 0.0, low_open=True, allow_inf=True
        )
        check_range("speed_max_m_s", self.speed_max_m_s, 0.0, low_open=True)
        check_range("decel_max_m_s2", self.decel_max_m_s2, 0.0, low_open=True)
        check_range("kp_n_s_m", self.kp_n_s_m, 0.0)
        check_range("ki_n_m", self.ki_n_m, 0.0)
        check_range("tracking_time_s", self.tracking_time_s, 0.0, low_open=True)
        if not isinstance(self.feedforward, bool):
            raise ValueError(f"feedforward={self.feedforward!r} must be a bool")

    @property
    def total_mass_kg(self) -> float:
        """Mass accelerated by the axis force, :math:`M_{axis} + m` [kg]."""
        return self.axis_mass_kg + self.payload_mass_kg

    def replace_checked(self, **changes: Any) -> AxisParams:
        """Validated copy with ``changes`` (for live parameter changes)."""
        return replace_checked(self, **changes)

    @classmethod
    def tuned(
        cls,
        axis_mass_kg: float,
        payload_mass_kg: float,
        *,
        bandwidth_rad_s: float = DEFAULT_BANDWIDTH_RAD_S,
        integral_ratio: float = DEFAULT_INTEGRAL_RATIO,
        **others: Any,
    ) -> AxisParams:
        """Params with K_p = M_axis omega_c, K_i = K_p r omega_c and T_t = T_i / 2."""
        check_range("bandwidth_rad_s", bandwidth_rad_s, 0.0, low_open=True)
        check_range("integral_ratio", integral_ratio, 0.0)
        kp = axis_mass_kg * bandwidth_rad_s
        ki = kp * integral_ratio * bandwidth_rad_s
        others.setdefault("tracking_time_s", 0.5 * kp / ki if ki > 0.0 else 1.0)
        return cls(
            axis_mass_kg=axis_mass_kg,
            payload_mass_kg=payload_mass_kg,
            kp_n_s_m=kp,
            ki_n_m=ki,
            **others,
        )


@dataclass(frozen=True)
class AxisState:
    """Controller memory: integrator [N] and the last applied force [N]."""

    integral_n: float = 0.0
    force_n: float = 0.0


def rate_limit(previous: float, target: float, rate_max: float, dt_s: float) -> float:
    """Move from ``previous`` toward ``target`` by at most ``rate_max * dt_s``."""
    step = rate_max * dt_s
    return min(max(target, previous - step), previous + step)


def _clip(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


def speed_loop_step(
    params: AxisParams,
    state: AxisState,
    v_ref_m_s: float,
    a_ref_m_s2: float,
    v_meas_m_s: float,
    dt_s: float,
    rope_pull_m_s2: float | None = None,
) -> tuple[float, AxisState]:
    """One step of the PI speed loop (module docstring). Returns ``(force_n, new_state)``.

    ``dt_s`` is the time since the previous step (the force is held for about this long);
    ``rope_pull_m_s2`` the rope's pull per unit load mass for the feed-forward.
    """
    error = v_ref_m_s - v_meas_m_s
    if not params.feedforward:
        f_ff = 0.0
    elif rope_pull_m_s2 is None:
        f_ff = params.total_mass_kg * a_ref_m_s2
    else:
        f_ff = params.axis_mass_kg * a_ref_m_s2 - params.payload_mass_kg * rope_pull_m_s2
    f_unsat = f_ff + params.kp_n_s_m * error + state.integral_n
    f_sat = _clip(f_unsat, params.force_max_n)
    force = rate_limit(state.force_n, f_sat, params.force_rate_max_n_s, dt_s)
    integral = state.integral_n + dt_s * (
        params.ki_n_m * error + (force - f_unsat) / params.tracking_time_s
    )
    return force, AxisState(integral_n=integral, force_n=force)


def force_mode_step(
    params: AxisParams, state: AxisState, demand: float, dt_s: float
) -> tuple[float, AxisState]:
    """Force mode: :math:`F = u F_{max}` (``demand`` clipped to [-1, 1]), rate limited."""
    target = _clip(demand, 1.0) * params.force_max_n
    force = rate_limit(state.force_n, target, params.force_rate_max_n_s, dt_s)
    return force, AxisState(integral_n=0.0, force_n=force)


def force_step(
    params: AxisParams, state: AxisState, force_target_n: float, dt_s: float
) -> tuple[float, AxisState]:
    """Apply a force target directly (feed-forward stops), within F_max and F'_max.

    The integrator is kept, so a speed loop resumed afterwards starts from what it had.
    """
    target = _clip(force_target_n, params.force_max_n)
    force = rate_limit(state.force_n, target, params.force_rate_max_n_s, dt_s)
    return force, AxisState(integral_n=state.integral_n, force_n=force)


class AxisDrive:
    """Stateful convenience wrapper around the pure step functions of one axis."""

    def __init__(self, params: AxisParams) -> None:
        self.params = params
        self.state = AxisState()

    def set_params(self, **changes: Any) -> None:
        """Validated live change; the controller memory is kept."""
        self.params = self.params.replace_checked(**changes)

    def reset(self) -> None:
        """Forget the integrator and the last force."""
        self.state = AxisState()

    def step(
        self,
        v_ref_m_s: float,
        a_ref_m_s2: float,
        v_meas_m_s: float,
        dt_s: float,
        rope_pull_m_s2: float | None = None,
    ) -> float:
        """Speed mode: speed loop; force mode: demand = v_ref / speed_max. Returns force [N]."""
        if self.params.mode is DriveMode.SPEED:
            force, self.state = speed_loop_step(
                self.params, self.state, v_ref_m_s, a_ref_m_s2, v_meas_m_s, dt_s, rope_pull_m_s2
            )
        else:
            force, self.state = force_mode_step(
                self.params, self.state, v_ref_m_s / self.params.speed_max_m_s, dt_s
            )
        return force

    def apply_force(self, force_target_n: float, dt_s: float) -> float:
        """Open-loop force (see :func:`force_step`). Returns the applied force [N]."""
        force, self.state = force_step(self.params, self.state, force_target_n, dt_s)
        return force


def is_finite(*values: float) -> bool:
    """True if every value is a finite float."""
    return all(math.isfinite(v) for v in values)
