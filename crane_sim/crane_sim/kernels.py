"""Scalar fixed-step RK4 kernels of the crane plant, in plain Python float math.

Why plain floats: one control step of the plant is a few hundred floating-point operations
on ten numbers, where numpy's per-call overhead (about 1 us) would dominate. The loops run
code generated from the one definition of the equations of motion (:mod:`crane_sim.eom`,
by :func:`crane_sim.codegen.make_loop`), with the RK4 step and the right-hand side in local
variables.

Two kernels:

* :func:`integrate_spatial` - the full three-axis model (:func:`crane_sim.eom.spatial_rhs`);
* :func:`integrate_planar` - the invariant subspace ``beta = beta_rate = y_rate = 0`` with
  no y forcing, paper 000's trolley-pendulum with a hoist (:func:`crane_sim.eom.planar_rhs`).
  The plant uses it whenever that subspace holds, because it is twice as fast.

After every step the kernels apply the hard constraints: the rope stops at its limits and,
with end stops on, the travel is clamped at its limits. A stop is an impulse on one axis;
the other velocities change by the mass matrix's response to it (:func:`impulse_response`),
so the load's momentum is treated consistently (a hard stop of the trolley does not teleport
the load).
"""

from __future__ import annotations

import functools
import math
from collections import deque
from collections.abc import Callable
from types import ModuleType
from typing import Any, NamedTuple

from crane_sim import eom
from crane_sim.codegen import make_loop
from crane_sim.dynamics import ROPE_FLOOR, ROPE_SNAP
from crane_sim.params import CraneParams

__all__ = ["Coeffs", "Counters", "impulse_response", "integrate_planar", "integrate_spatial"]


class Coeffs(NamedTuple):
    """Per-plant constants unpacked into the kernels' locals (SI)."""

    trolley_mass: float
    gantry_mass: float
    payload_mass: float
    gravity: float
    trolley_friction: float
    gantry_friction: float
    damping_ratio: float
    hoist_max_rate: float
    hoist_max_accel: float
    hoist_time_constant: float
    rope_limits: bool
    rope_lo: float  # rope_min with limits, else ROPE_FLOOR
    rope_hi: float  # rope_max with limits, else inf
    end_stops: bool
    trolley_min: float
    trolley_max: float
    gantry_min: float
    gantry_max: float
    dt: float

    @classmethod
    def from_params(cls, p: CraneParams) -> Coeffs:
        return cls(
            trolley_mass=float(p.trolley_mass),
            gantry_mass=float(p.gantry_mass),
            payload_mass=float(p.payload_mass),
            gravity=float(p.gravity),
            trolley_friction=float(p.trolley_friction),
            gantry_friction=float(p.gantry_friction),
            damping_ratio=float(p.sway_damping_ratio),
            hoist_max_rate=float(p.hoist_max_rate),
            hoist_max_accel=float(p.hoist_max_accel),
            hoist_time_constant=float(p.hoist_time_constant),
            rope_limits=bool(p.rope_limits),
            rope_lo=float(p.rope_min) if p.rope_limits else ROPE_FLOOR,
            rope_hi=float(p.rope_max) if p.rope_limits else math.inf,
            end_stops=bool(p.end_stops),
            trolley_min=float(p.trolley_min),
            trolley_max=float(p.trolley_max),
            gantry_min=float(p.gantry_min),
            gantry_max=float(p.gantry_max),
            dt=float(p.dt),
        )


class Counters:
    """Contact bookkeeping carried across kernel calls (mutable on purpose)."""

    __slots__ = ("trolley_contacts", "gantry_contacts", "rope_stops", "in_contact")

    def __init__(self) -> None:
        self.trolley_contacts = 0  # new contacts with a trolley end stop
        self.gantry_contacts = 0  # new contacts with a gantry end stop
        self.rope_stops = 0  # times the winch was stopped at a rope limit
        # [trolley, gantry, rope] currently at a stop (a contact is counted when it begins)
        self.in_contact = [False, False, False]


def impulse_response(
    alpha: float,
    beta: float,
    rope: float,
    fx: float,
    fy: float,
    trolley_mass: float,
    gantry_mass: float,
    payload_mass: float,
    xp: ModuleType = math,
) -> tuple[float, float, float, float]:
    r"""Velocity change :math:`\Delta\dot q = M(q)^{-1}(f_x, f_y, 0, 0)` for a generalized
    impulse on the x, y coordinates [N s].

    The angle rows of :math:`M \Delta\dot q = f` give
    :math:`\Delta\dot\alpha = -c_\alpha\Delta\dot x/(\ell c_\beta)`,
    :math:`\Delta\dot\beta = (s_\beta s_\alpha\Delta\dot x - c_\beta\Delta\dot y)/\ell`;
    what is left is the 2x2 Schur system of :func:`crane_sim.eom.spatial_rhs`. Floats
    (``xp=math``) or arrays of scenarios (``xp=numpy``, the batch).
    """
    m = payload_mass
    sa, ca, sb, cb = xp.sin(alpha), xp.cos(alpha), xp.sin(beta), xp.cos(beta)
    a11 = trolley_mass + m * sa * sa * cb * cb
    a12 = m * sb * sa * cb
    a22 = trolley_mass + gantry_mass + m * sb * sb
    inv_det = 1.0 / (a11 * a22 - a12 * a12)
    dvx = (fx * a22 - a12 * fy) * inv_det
    dvy = (a11 * fy - a12 * fx) * inv_det
    return dvx, dvy, -ca * dvx / (rope * cb), (sb * sa * dvx - cb * dvy) / rope


def _constrain(s: list[float], k: Coeffs, cnt: Counters) -> None:
    """Apply rope limits and end stops to ``s`` = [x, y, a, b, L, vx, vy, wa, wb, Ld]."""
    x, y, a, b, rope, vx, vy, wa, wb, ld = s
    big_m, big_mg, m = k.trolley_mass, k.gantry_mass, k.payload_mass
    # Rope: the winch stops at the limit (or within ROPE_SNAP of it unless it is moving
    # away). The jump of the rope rate is an impulse along the rope; the generalized
    # momentum changes by -m dLd (u_x, u_y, 0, 0).
    lo, hi = k.rope_lo, k.rope_hi
    at_lo = rope < lo or (rope < lo + ROPE_SNAP and ld <= 0.0)
    if at_lo or rope > hi or (rope > hi - ROPE_SNAP and ld >= 0.0):
        rope = lo if at_lo else hi
        if (ld < 0.0) if at_lo else (ld > 0.0):
            cb = math.cos(b)
            jx, jy = m * ld * cb * math.sin(a), m * ld * math.sin(b)  # -m * (0 - ld) * u
            dvx, dvy, dwa, dwb = impulse_response(a, b, rope, jx, jy, big_m, big_mg, m)
            vx, vy, wa, wb, ld = vx + dvx, vy + dvy, wa + dwa, wb + dwb, 0.0
        if not cnt.in_contact[2]:
            cnt.rope_stops += 1
        cnt.in_contact[2] = True
    elif cnt.in_contact[2]:
        cnt.in_contact[2] = rope == lo or rope == hi
    if k.end_stops:
        if x < k.trolley_min or x > k.trolley_max:
            at_lo = x < k.trolley_min
            x = k.trolley_min if at_lo else k.trolley_max
            if (vx < 0.0) if at_lo else (vx > 0.0):
                # plastic impact: the impulse P e_x that brings vx to zero
                zx, zy, za, zb = impulse_response(a, b, rope, 1.0, 0.0, big_m, big_mg, m)
                p = -vx / zx
                vx, vy, wa, wb = 0.0, vy + p * zy, wa + p * za, wb + p * zb
            if not cnt.in_contact[0]:
                cnt.trolley_contacts += 1
            cnt.in_contact[0] = True
        elif cnt.in_contact[0]:
            cnt.in_contact[0] = x == k.trolley_min or x == k.trolley_max
        if y < k.gantry_min or y > k.gantry_max:
            at_lo = y < k.gantry_min
            y = k.gantry_min if at_lo else k.gantry_max
            if (vy < 0.0) if at_lo else (vy > 0.0):
                zx, zy, za, zb = impulse_response(a, b, rope, 0.0, 1.0, big_m, big_mg, m)
                p = -vy / zy
                vx, vy, wa, wb = vx + p * zx, 0.0, wa + p * za, wb + p * zb
            if not cnt.in_contact[1]:
                cnt.gantry_contacts += 1
            cnt.in_contact[1] = True
        elif cnt.in_contact[1]:
            cnt.in_contact[1] = y == k.gantry_min or y == k.gantry_max
    s[:] = [x, y, a, b, rope, vx, vy, wa, wb, ld]


_STATE = ("x", "y", "a", "b", "rope", "vx", "vy", "wa", "wb", "ld")
_RECORD = ("a", "b", "wa", "wb")
_INLINE: dict[str, Callable[..., Any]] = {
    "winch_acceleration": eom.winch_acceleration,
    "cos_of": eom.cos_exact,
}
# After a step the constraints apply only when a limit is near or a contact holds (cheap
# comparisons of locals, so the common step pays no call).
_SPATIAL_GUARD = (
    "rope < r_lo_snap or rope > r_hi_snap"
    " or (stops and not (x_lo < x < x_hi and y_lo < y < y_hi))"
    " or contact[0] or contact[1] or contact[2]"
)
_PLANAR_GUARD = (
    "rope < r_lo_snap or rope > r_hi_snap or (stops and not (x_lo < x < x_hi))"
    " or contact[0] or contact[2]"
)


def _plant_values(k: Coeffs) -> dict[str, Any]:
    """The constants of the definitions in :mod:`crane_sim.eom` and the loop for plant ``k``."""
    m, g = k.payload_mass, k.gravity
    h = k.dt
    h6 = h / 6.0
    return {
        "g": g,
        "m": m,
        "inv_m": 1.0 / m,
        "big_m": k.trolley_mass,
        "myy": k.trolley_mass + k.gantry_mass,
        "cx": k.trolley_friction,
        "cy": k.gantry_friction,
        "zk": 2.0 * k.damping_ratio * math.sqrt(g),  # k_d = zk / sqrt(l) = 2 zeta sqrt(g/l)
        "amax": k.hoist_max_accel,
        "inv_tau": 1.0 / k.hoist_time_constant,
        "inv_4tau": 1.0 / (4.0 * k.hoist_time_constant),
        "r_lo": k.rope_lo,
        "r_hi": k.rope_hi,
        "r_lo_snap": k.rope_lo + ROPE_SNAP,
        "r_hi_snap": k.rope_hi - ROPE_SNAP,
        "stops": k.end_stops,
        "x_lo": k.trolley_min,
        "x_hi": k.trolley_max,
        "y_lo": k.gantry_min,
        "y_hi": k.gantry_max,
        "constrain": _constrain,
        "k": k,
        "h": h,
        "h2": 0.5 * h,
        "h6": h6,
        "hh6": h * h6,
    }


@functools.lru_cache(maxsize=256)
def _binder(k: Coeffs, planar: bool, hoist_on: bool, gusty: bool) -> Any:
    """``bind(force..., wind..., v_cmd)`` of the generated loop for plant ``k``."""
    flags = {
        # A winch at rest under a zero command stays at rest exactly (its acceleration is
        # zero at every stage): its terms are left out then, like the damper's without one.
        "hoist_on": hoist_on,
        "damped": k.damping_ratio != 0.0,
        "limits": k.rope_limits,
    }
    if planar:
        return make_loop(
            eom.planar_rhs,
            pos=("x", "a", "rope"),
            vel=("vx", "wa", "ld"),
            state=_STATE,
            record=_RECORD,
            guard=_PLANAR_GUARD,
            flags=flags,
            plant=_plant_values(k),
            per_call=("force_x", "wind_x", "v_cmd"),
            gusts=("wind_x",) if gusty else (),
            inline=_INLINE,
        )
    return make_loop(
        eom.spatial_rhs,
        pos=("x", "y", "a", "b", "rope"),
        vel=("vx", "vy", "wa", "wb", "ld"),
        state=_STATE,
        record=_RECORD,
        guard=_SPATIAL_GUARD,
        flags=flags,
        plant=_plant_values(k),
        per_call=("force_x", "force_y", "wind_x", "wind_y", "v_cmd"),
        gusts=("wind_x", "wind_y") if gusty else (),
        inline=_INLINE,
    )


def integrate_spatial(
    s: list[float],
    n_steps: int,
    k: Coeffs,
    force_x: float,
    force_y: float,
    hoist_rate: float,
    wind_x: float,
    wind_y: float,
    cnt: Counters,
    gust_x: list[float] | None = None,
    gust_y: list[float] | None = None,
    record: deque[tuple[float, float, float, float]] | None = None,
) -> None:
    """Advance ``s`` (10 floats, modified in place) by ``n_steps`` RK4 steps of ``k.dt``.

    Inputs are held over the call. ``wind_x``/``wind_y`` is the steady wind on the load [N];
    ``gust_x``/``gust_y`` (if given, ``n_steps`` values) add a gust force held per step.
    ``record`` (if given) receives ``(alpha, beta, alpha_rate, beta_rate)`` after each step.
    The step is RK4 of :func:`crane_sim.eom.spatial_rhs`, generated with exactly the
    definition's operations (:func:`crane_sim.codegen.make_loop`).
    """
    v_cmd = min(max(hoist_rate, -k.hoist_max_rate), k.hoist_max_rate)
    hoist_on = not (v_cmd == 0.0 and s[9] == 0.0)
    bind = _binder(k, False, hoist_on, gust_x is not None)
    bind(force_x, force_y, wind_x, wind_y, v_cmd)(n_steps, s, record, cnt, gust_x, gust_y)


def integrate_planar(
    s: list[float],
    n_steps: int,
    k: Coeffs,
    force_x: float,
    hoist_rate: float,
    wind_x: float,
    cnt: Counters,
    gust_x: list[float] | None = None,
    record: deque[tuple[float, float, float, float]] | None = None,
) -> None:
    """:func:`integrate_spatial` restricted to ``beta = beta_rate = y_rate = 0``, no y force.

    The caller guarantees the restriction (the plant checks it before every call); y, beta
    and their rates stay exactly as they are. The step is RK4 of
    :func:`crane_sim.eom.planar_rhs`.
    """
    v_cmd = min(max(hoist_rate, -k.hoist_max_rate), k.hoist_max_rate)
    hoist_on = not (v_cmd == 0.0 and s[9] == 0.0)
    bind = _binder(k, True, hoist_on, gust_x is not None)
    bind(force_x, wind_x, v_cmd)(n_steps, s, record, cnt, gust_x, None)
