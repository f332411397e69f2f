r"""Equations of motion of the three-axis crane, derived from its Lagrangian.

Model
-----
Inertial frame: x along the trolley travel (boom), y along the gantry travel, z up.
The suspension point (trolley) is at :math:`s = (x, y, 0)`. The trolley (mass M) moves in
x on the gantry portal; the portal (mass :math:`M_g`) moves in y carrying the trolley, so
the y inertia of the suspension point is :math:`M + M_g`. The load (point mass m) hangs on
an inextensible massless rope whose length :math:`\ell(t)` is *prescribed* by the winch
(the rope tension is the constraint force that enforces it).

Sway parametrization (Cardan angles, nonsingular near the vertical):

.. math::

    u(\alpha, \beta) = (\cos\beta \sin\alpha,\ \sin\beta,\ -\cos\beta\cos\alpha),
    \qquad r = s + \ell\, u .

:math:`\alpha` is exactly the contract's x-z plane angle, :math:`\mathrm{atan2}(d_x, -d_z)`;
:math:`\beta` is the rope's elevation out of the x-z plane. The contract's y-z plane angle is
:math:`\theta_y = \mathrm{atan2}(\sin\beta, \cos\beta\cos\alpha)`
(see :func:`cardan_to_contract`). The parametrization is singular only for a horizontal
rope, far outside any crane's range.

Lagrangian (generalized coordinates :math:`q = (x, y, \alpha, \beta)`, :math:`\ell(t)` given):

.. math::

    \mathcal L = \tfrac12 M (\dot x^2 + \dot y^2) + \tfrac12 M_g \dot y^2
               + \tfrac12 m\, \dot r \cdot \dot r - m g\, r_z ,
    \qquad \dot r = \dot s + \dot\ell\, u + \ell(\dot\alpha\, u_\alpha + \dot\beta\, u_\beta),

with :math:`u_\alpha \cdot u_\beta = 0`, :math:`|u_\alpha|^2 = \cos^2\beta`,
:math:`|u_\beta| = 1`. The Euler-Lagrange equations
:math:`\frac{d}{dt}\partial_{\dot q}\mathcal L - \partial_q \mathcal L = Q` give
(``c`` = cos, ``s`` = sin; :math:`k_d = 2\zeta\sqrt{g/\ell}`):

.. math::

    (M+m)\ddot x + m\ell(c_\beta c_\alpha \ddot\alpha - s_\beta s_\alpha \ddot\beta) &= R_x\\
    (M+M_g+m)\ddot y + m\ell c_\beta \ddot\beta &= R_y\\
    \ell c_\beta \ddot\alpha + c_\alpha \ddot x &= A_\alpha\\
    \ell \ddot\beta - s_\beta s_\alpha \ddot x + c_\beta \ddot y &= A_\beta

where

.. math::

    R_x &= F_x - b_x\dot x + W_x - m[\ddot\ell c_\beta s_\alpha
           + 2\dot\ell(c_\beta c_\alpha\dot\alpha - s_\beta s_\alpha\dot\beta)
           - \ell(c_\beta s_\alpha(\dot\alpha^2+\dot\beta^2)
           + 2 s_\beta c_\alpha\dot\alpha\dot\beta)]\\
    R_y &= F_y - b_y\dot y + W_y - m[\ddot\ell s_\beta + 2\dot\ell c_\beta\dot\beta
           - \ell s_\beta\dot\beta^2]\\
    A_\alpha &= -g s_\alpha - 2\dot\ell c_\beta\dot\alpha + 2\ell s_\beta\dot\alpha\dot\beta
           - k_d\ell c_\beta\dot\alpha + W_x c_\alpha/m\\
    A_\beta &= -g s_\beta c_\alpha - \ell s_\beta c_\beta\dot\alpha^2 - 2\dot\ell\dot\beta
           - k_d\ell\dot\beta + (W_y c_\beta - W_x s_\beta s_\alpha)/m

(:math:`F` drive forces, :math:`b` rail friction, :math:`W` wind force on the load). The
angle rows give :math:`\ddot\alpha, \ddot\beta` in terms of :math:`\ddot x, \ddot y`;
substituting leaves the symmetric positive definite 2x2 Schur system

.. math::

    \begin{pmatrix} M + m s_\alpha^2 c_\beta^2 & m s_\beta s_\alpha c_\beta\\
                    m s_\beta s_\alpha c_\beta & M + M_g + m s_\beta^2 \end{pmatrix}
    \begin{pmatrix}\ddot x\\ \ddot y\end{pmatrix} =
    \begin{pmatrix} R_x - m c_\alpha A_\alpha + m s_\beta s_\alpha A_\beta\\
                    R_y - m c_\beta A_\beta \end{pmatrix}

solved in closed form by :func:`accelerations`. With :math:`\beta = \dot\beta = 0`,
:math:`\dot y = F_y = W_y = 0` and a still rope this is paper 000's Eqs. (9)-(10):
:math:`\ddot x = (F_x + m g c_\alpha s_\alpha + m\ell\dot\alpha^2 s_\alpha)/(M + m s_\alpha^2)`.

Sway damping is an internal damper between load and suspension point (force
:math:`-c\,\ell(\dot\alpha u_\alpha + \dot\beta u_\beta)` on the load, its reaction on the
trolley), :math:`c = 2\zeta m\sqrt{g/\ell}`: the pendulum about a held suspension point then
has damping ratio :math:`\zeta`, and the dissipated power is
:math:`c\,\ell^2(c_\beta^2\dot\alpha^2 + \dot\beta^2) \ge 0`.

Winch
-----
Speed controlled: :math:`\ddot\ell = \mathrm{clip}((\mathrm{clip}(v_c, \pm v_{max})
- \dot\ell)/\tau_h,\ \pm a_{max})` (:func:`hoist_acceleration`). With rope limits on, the
command toward a limit at distance d is also capped (braking curve plus a critically damped
final approach), so the winch brakes onto ``rope_min`` / ``rope_max`` within its acceleration
limit; within :data:`ROPE_SNAP` of the limit the plant stops it there (rate zero).

State vector
------------
``(x, y, alpha, beta, rope, x_rate, y_rate, alpha_rate, beta_rate, rope_rate)``, indices
:data:`IX` ... :data:`IRATE`; SI units, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from crane_sim.params import CraneParams

__all__ = [
    "N_STATE",
    "STATE_NAMES",
    "accelerations",
    "cardan_to_contract",
    "contract_to_cardan",
    "energy",
    "generalized_forces",
    "hoist_acceleration",
    "lagrangian",
    "linearized_planar_matrices",
    "linearized_planar_rhs",
    "load_position",
    "paper_planar_rhs",
    "state_derivative",
]

STATE_NAMES = (
    "x",
    "y",
    "alpha",
    "beta",
    "rope",
    "x_rate",
    "y_rate",
    "alpha_rate",
    "beta_rate",
    "rope_rate",
)
N_STATE = len(STATE_NAMES)
IX, IY, IA, IB, IL, IVX, IVY, IWA, IWB, ILD = range(N_STATE)

# Hard floor of the rope length [m] when rope limits are off: the pendulum model is
# singular at zero length, so the winch is stopped here whatever the command.
ROPE_FLOOR = 0.1
# Distance to a rope limit [m] within which a winch that is not moving away is stopped
# exactly at the limit (the braking approach is asymptotic).
ROPE_SNAP = 1e-6


# --------------------------------------------------------------------------- geometry


def rope_direction(alpha: Any, beta: Any, xp: ModuleType = np) -> tuple[Any, Any, Any]:
    """Unit vector from the suspension point to the load, ``u(alpha, beta)``."""
    cb = xp.cos(beta)
    return cb * xp.sin(alpha), xp.sin(beta), -cb * xp.cos(alpha)


def load_position(state: Sequence[float]) -> np.ndarray:
    """Load position ``r = s + l u`` [m] in the inertial frame (z up, trolley at z = 0)."""
    ux, uy, uz = rope_direction(state[IA], state[IB])
    rope = state[IL]
    return np.array([state[IX] + rope * ux, state[IY] + rope * uy, rope * uz])


def cardan_to_contract(
    alpha: Any, beta: Any, alpha_rate: Any, beta_rate: Any, xp: ModuleType = np
) -> tuple[Any, Any, Any, Any]:
    r"""Contract sway angles and rates from the Cardan angles.

    ``trolley_angle = alpha`` (x-z plane angle, + load at +x);
    ``gantry_angle = atan2(sin beta, cos beta cos alpha)`` (y-z plane angle, + load at +y).
    With :math:`p = \tan\theta_y = \tan\beta/\cos\alpha`,
    :math:`\dot\theta_y = \dot p/(1+p^2)`,
    :math:`\dot p = \dot\beta/(\cos^2\beta\cos\alpha) + \tan\beta\tan\alpha\,\dot\alpha/\cos\alpha`.

    Returns
    -------
    (trolley_angle, trolley_rate, gantry_angle, gantry_rate) [rad, rad/s]
    """
    sa, ca = xp.sin(alpha), xp.cos(alpha)
    sb, cb = xp.sin(beta), xp.cos(beta)
    theta_y = xp.arctan2(sb, cb * ca) if xp is np else math.atan2(sb, cb * ca)
    tb = sb / cb
    p = tb / ca
    p_rate = beta_rate / (cb * cb * ca) + tb * sa * alpha_rate / (ca * ca)
    return alpha, alpha_rate, theta_y, p_rate / (1.0 + p * p)


def contract_to_cardan(
    trolley_angle: float, gantry_angle: float, trolley_rate: float, gantry_rate: float
) -> tuple[float, float, float, float]:
    r"""Inverse of :func:`cardan_to_contract`.

    :math:`\tan\beta = \tan\theta_y\cos\alpha`,
    :math:`\dot\beta = (\dot p\cos\alpha - p\sin\alpha\,\dot\alpha)/(1 + \tan^2\beta)`,
    :math:`\dot p = \dot\theta_y (1 + p^2)`.

    Returns
    -------
    (alpha, beta, alpha_rate, beta_rate)
    """
    alpha = trolley_angle
    p = math.tan(gantry_angle)
    ca, sa = math.cos(alpha), math.sin(alpha)
    tb = p * ca
    beta = math.atan(tb)
    p_rate = gantry_rate * (1.0 + p * p)
    beta_rate = (p_rate * ca - p * sa * trolley_rate) / (1.0 + tb * tb)
    return alpha, beta, trolley_rate, beta_rate


# ---------------------------------------------------------------- Lagrangian, energy


def _load_velocity(q: Sequence[Any], qdot: Sequence[Any], rope: float, rope_rate: float) -> Any:
    """``r_dot = s_dot + l_dot u + l (alpha_dot u_alpha + beta_dot u_beta)``, 3 components."""
    _, _, a, b = q
    vx, vy, wa, wb = qdot
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    u = (cb * sa, sb, -cb * ca)
    u_a = (cb * ca, 0.0, cb * sa)  # d u / d alpha
    u_b = (-sb * sa, cb, sb * ca)  # d u / d beta
    s_dot = (vx, vy, 0.0)
    return [s_dot[i] + rope_rate * u[i] + rope * (wa * u_a[i] + wb * u_b[i]) for i in range(3)]


def lagrangian(
    q: Sequence[Any],
    qdot: Sequence[Any],
    rope: float,
    rope_rate: float,
    params: CraneParams,
) -> Any:
    r"""Lagrangian :math:`\mathcal L = T - V` [J] for a prescribed rope :math:`\ell(t)`.

    Parameters
    ----------
    q
        ``(x, y, alpha, beta)`` [m, m, rad, rad].
    qdot
        ``(x_rate, y_rate, alpha_rate, beta_rate)``.
    rope, rope_rate
        :math:`\ell` [m] and :math:`\dot\ell` [m/s] at this instant.
    params
        Masses and gravity.

    Notes
    -----
    Written from the positions (not the expanded equations) so that a numerical
    differentiation of it checks :func:`accelerations` independently. Works on complex
    arguments too (complex-step differentiation).
    """
    vx, vy = qdot[0], qdot[1]
    big_m, m = params.trolley_mass, params.payload_mass
    r_dot = _load_velocity(q, qdot, rope, rope_rate)
    kinetic = (
        0.5 * big_m * (vx * vx + vy * vy)
        + 0.5 * params.gantry_mass * vy * vy
        + 0.5 * m * (r_dot[0] * r_dot[0] + r_dot[1] * r_dot[1] + r_dot[2] * r_dot[2])
    )
    r_z = -rope * np.cos(q[3]) * np.cos(q[2])
    return kinetic - m * params.gravity * r_z


def energy(params: CraneParams, state: Sequence[float]) -> float:
    r"""Total mechanical energy :math:`T + V` [J] of a state (potential zero at z = 0).

    Conserved when the rope is still and no force, friction, damping or wind acts; with
    damping or friction it decreases (dissipated power
    :math:`c\ell^2(c_\beta^2\dot\alpha^2+\dot\beta^2) + b_x\dot x^2 + b_y\dot y^2`).
    """
    q = (state[IX], state[IY], state[IA], state[IB])
    qdot = (state[IVX], state[IVY], state[IWA], state[IWB])
    big_m, m = params.trolley_mass, params.payload_mass
    r_dot = _load_velocity(q, qdot, state[IL], state[ILD])
    kinetic = (
        0.5 * big_m * (qdot[0] ** 2 + qdot[1] ** 2)
        + 0.5 * params.gantry_mass * qdot[1] ** 2
        + 0.5 * m * sum(float(v) ** 2 for v in r_dot)
    )
    r_z = -state[IL] * math.cos(state[IB]) * math.cos(state[IA])
    return float(kinetic + m * params.gravity * r_z)


def generalized_forces(
    params: CraneParams,
    state: Sequence[float],
    trolley_force: float,
    gantry_force: float,
    wind_x: float = 0.0,
    wind_y: float = 0.0,
) -> np.ndarray:
    r"""Generalized forces :math:`Q_j = \sum_k F_k \cdot \partial r_k/\partial q_j` on q.

    Drive forces and rail friction act on the suspension point, the wind on the load, the
    sway damper between load and suspension point (so it has no net x, y component).
    Independent of :func:`accelerations`: used with :func:`lagrangian` to check it.
    """
    a, b, rope = state[IA], state[IB], state[IL]
    sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
    u_a = np.array([cb * ca, 0.0, cb * sa])
    u_b = np.array([-sb * sa, cb, sb * ca])
    c = 2.0 * params.sway_damping_ratio * params.payload_mass * math.sqrt(params.gravity / rope)
    rel = rope * (state[IWA] * u_a + state[IWB] * u_b)  # load velocity relative to s, normal to u
    damper = -c * rel  # on the load; -damper on the trolley
    wind = np.array([wind_x, wind_y, 0.0])
    on_load = wind + damper
    on_trolley = (
        np.array(
            [
                trolley_force - params.trolley_friction * state[IVX],
                gantry_force - params.gantry_friction * state[IVY],
                0.0,
            ]
        )
        - damper
    )
    # dr/dq: (e_x, e_y, l u_a, l u_b); ds/dq: (e_x, e_y, 0, 0)
    return np.array(
        [
            on_load[0] + on_trolley[0],
            on_load[1] + on_trolley[1],
            rope * float(on_load @ u_a),
            rope * float(on_load @ u_b),
        ]
    )


# ---------------------------------------------------------------- closed-form EOM


_SCALAR = (int, float)  # a tuple: isinstance(c, int | float) built the union at every call


def _zero(c: Any) -> bool:
    """True for a plain scalar zero: a term it multiplies is skipped (exactly the same)."""
    return isinstance(c, _SCALAR) and c == 0


def accelerations(
    x_rate: Any,
    y_rate: Any,
    alpha: Any,
    beta: Any,
    alpha_rate: Any,
    beta_rate: Any,
    rope: Any,
    rope_rate: Any,
    rope_accel: Any,
    force_x: Any,
    force_y: Any,
    *,
    trolley_mass: Any,
    gantry_mass: Any,
    payload_mass: Any,
    gravity: Any,
    trolley_friction: Any = 0.0,
    gantry_friction: Any = 0.0,
    damping_ratio: Any = 0.0,
    wind_x: Any = 0.0,
    wind_y: Any = 0.0,
    xp: ModuleType = math,
    trig: tuple[Any, Any, Any, Any] | None = None,
) -> tuple[Any, Any, Any, Any]:
    r"""Closed-form accelerations :math:`(\ddot x, \ddot y, \ddot\alpha, \ddot\beta)`.

    The equations are in the module docstring. Every argument may be a float (``xp=math``)
    or a numpy array (``xp=numpy``, elementwise). Terms whose coefficient is a plain scalar
    zero are skipped, which changes nothing but the cost. This is the readable reference,
    checked against the Lagrangian, from which the plants' outputs take their
    accelerations; both plants integrate :func:`crane_sim.eom.spatial_rhs` (the same
    equations in the fast paths' operation order; a test holds the two equal).

    Parameters
    ----------
    x_rate, y_rate
        Suspension-point velocity [m/s].
    alpha, beta, alpha_rate, beta_rate
        Cardan sway angles [rad] and rates [rad/s].
    rope, rope_rate, rope_accel
        :math:`\ell, \dot\ell, \ddot\ell` [m, m/s, m/s^2].
    force_x, force_y
        Drive forces on trolley (x) and gantry (y) [N].
    trolley_mass, gantry_mass, payload_mass, gravity
        M, M_g, m [kg], g [m/s^2].
    trolley_friction, gantry_friction
        Viscous rail friction [N s/m].
    damping_ratio
        Sway damping ratio zeta [1] (held-suspension-point definition).
    wind_x, wind_y
        Horizontal force on the load [N].
    xp
        ``math`` or ``numpy``.
    trig
        Optional precomputed ``(sin alpha, cos alpha, sin beta, cos beta)``.

    Returns
    -------
    (x_acc [m/s^2], y_acc [m/s^2], alpha_acc [rad/s^2], beta_acc [rad/s^2])
    """
    m = payload_mass
    g = gravity
    if trig is None:
        sa, ca, sb, cb = xp.sin(alpha), xp.cos(alpha), xp.sin(beta), xp.cos(beta)
    else:
        sa, ca, sb, cb = trig
    wa2 = alpha_rate * alpha_rate
    wb2 = beta_rate * beta_rate
    wab = alpha_rate * beta_rate
    sbsa = sb * sa
    # Rates of the sway angles are braked by the rope-rate Coriolis term 2 l_dot and by the
    # damper k_d l with k_d = c/m = 2 zeta sqrt(g/l).
    brake = None
    if not _zero(rope_rate):
        brake = 2.0 * rope_rate
    if not _zero(damping_ratio):
        kdl = 2.0 * damping_ratio * xp.sqrt(g / rope) * rope
        brake = kdl if brake is None else brake + kdl
    a_alpha = -g * sa + 2.0 * rope * sb * wab
    a_beta = -g * sb * ca - rope * sb * cb * wa2
    r_x = m * rope * (cb * sa * (wa2 + wb2) + 2.0 * sb * ca * wab)
    r_y = m * rope * sb * wb2
    if brake is not None:
        a_alpha = a_alpha - brake * cb * alpha_rate
        a_beta = a_beta - brake * beta_rate
    if not (_zero(wind_x) and _zero(wind_y)):
        a_alpha = a_alpha + wind_x * ca / m
        a_beta = a_beta + (wind_y * cb - wind_x * sbsa) / m
        r_x = r_x + wind_x
        r_y = r_y + wind_y
    if not _zero(force_x):
        r_x = r_x + force_x
    if not _zero(force_y):
        r_y = r_y + force_y
    if not _zero(trolley_friction):
        r_x = r_x - trolley_friction * x_rate
    if not _zero(gantry_friction):
        r_y = r_y - gantry_friction * y_rate
    if not _zero(rope_accel):
        r_x = r_x - m * rope_accel * cb * sa
        r_y = r_y - m * rope_accel * sb
    if not _zero(rope_rate):
        r_x = r_x - 2.0 * m * rope_rate * (cb * ca * alpha_rate - sbsa * beta_rate)
        r_y = r_y - 2.0 * m * rope_rate * cb * beta_rate
    a11 = trolley_mass + m * sa * sa * cb * cb
    a12 = m * sbsa * cb
    a22 = trolley_mass + gantry_mass + m * sb * sb
    b1 = r_x - m * ca * a_alpha + m * sbsa * a_beta
    b2 = r_y - m * cb * a_beta
    inv_det = 1.0 / (a11 * a22 - a12 * a12)
    x_acc = (b1 * a22 - a12 * b2) * inv_det
    y_acc = (a11 * b2 - a12 * b1) * inv_det
    alpha_acc = (a_alpha - ca * x_acc) / (rope * cb)
    beta_acc = (a_beta + sbsa * x_acc - cb * y_acc) / rope
    return x_acc, y_acc, alpha_acc, beta_acc


def hoist_acceleration(
    rope: Any,
    rope_rate: Any,
    command: Any,
    *,
    max_rate: Any,
    max_accel: Any,
    time_constant: Any,
    rope_min: Any = None,
    rope_max: Any = None,
    xp: ModuleType = math,
) -> Any:
    r"""Rope acceleration of the speed-controlled winch [m/s^2].

    .. math::

        v^* = \mathrm{clip}(v_c, \pm v_{max}),\quad
        \ddot\ell = \mathrm{clip}\big((v^* - \dot\ell)/\tau_h,\ \pm a_{max}\big)

    With ``rope_min``/``rope_max`` given (rope limits on), :math:`v^*` toward a limit at
    distance d is also capped at :math:`\min(\sqrt{2 (a_{max}/2) d},\ d/(4\tau_h))`: the
    braking curve of half the acceleration limit (so the lagging winch can follow it within
    the limit) and, close to the limit, a position loop that with the lag is critically
    damped, so the rope creeps onto the limit without overshoot. Works on floats
    (``xp=math``) and arrays (``xp=numpy``).
    """
    if xp is math:
        v = min(max(command, -max_rate), max_rate)
        if rope_min is not None:
            d_hi, d_lo = max(rope_max - rope, 0.0), max(rope - rope_min, 0.0)
            v = min(v, math.sqrt(max_accel * d_hi), d_hi / (4.0 * time_constant))
            v = max(v, -math.sqrt(max_accel * d_lo), -d_lo / (4.0 * time_constant))
        acc = (v - rope_rate) / time_constant
        return min(max(acc, -max_accel), max_accel)
    v = np.minimum(np.maximum(command, -max_rate), max_rate)
    if rope_min is not None:
        d_hi, d_lo = np.maximum(rope_max - rope, 0.0), np.maximum(rope - rope_min, 0.0)
        v = np.minimum(v, np.minimum(np.sqrt(max_accel * d_hi), d_hi / (4.0 * time_constant)))
        v = np.maximum(v, -np.minimum(np.sqrt(max_accel * d_lo), d_lo / (4.0 * time_constant)))
    acc = (v - rope_rate) / time_constant
    return np.minimum(np.maximum(acc, -max_accel), max_accel)


def state_derivative(
    params: CraneParams,
    state: Sequence[float],
    trolley_force: float,
    gantry_force: float,
    hoist_rate: float,
    wind_x: float | None = None,
    wind_y: float | None = None,
) -> np.ndarray:
    """Time derivative of the full state (reference, scalar; slow but plain).

    ``wind_x``/``wind_y`` default to the steady wind of ``params``.
    """
    s = [float(v) for v in state]
    *acc, rope_acc = motion_accelerations(
        params, s, trolley_force, gantry_force, hoist_rate, wind_x, wind_y
    )
    return np.array([s[IVX], s[IVY], s[IWA], s[IWB], s[ILD], *acc, rope_acc])


def motion_accelerations(
    params: CraneParams,
    s: Sequence[float],
    trolley_force: float,
    gantry_force: float,
    hoist_rate: float,
    wind_x: float | None = None,
    wind_y: float | None = None,
) -> tuple[float, float, float, float, float]:
    """``(x_acc, y_acc, alpha_acc, beta_acc, rope_acc)`` at the state ``s`` (floats):
    :func:`accelerations` under the winch's :func:`hoist_acceleration`, with ``params``'
    constants. The plant's outputs take their accelerations from here.
    """
    limits = (params.rope_min, params.rope_max) if params.rope_limits else (None, None)
    rope_acc = hoist_acceleration(
        s[IL],
        s[ILD],
        hoist_rate,
        max_rate=params.hoist_max_rate,
        max_accel=params.hoist_max_accel,
        time_constant=params.hoist_time_constant,
        rope_min=limits[0],
        rope_max=limits[1],
    )
    x_acc, y_acc, alpha_acc, beta_acc = accelerations(
        s[IVX],
        s[IVY],
        s[IA],
        s[IB],
        s[IWA],
        s[IWB],
        s[IL],
        s[ILD],
        rope_acc,
        trolley_force,
        gantry_force,
        trolley_mass=params.trolley_mass,
        gantry_mass=params.gantry_mass,
        payload_mass=params.payload_mass,
        gravity=params.gravity,
        trolley_friction=params.trolley_friction,
        gantry_friction=params.gantry_friction,
        damping_ratio=params.sway_damping_ratio,
        wind_x=params.wind_force if wind_x is None else wind_x,
        wind_y=params.wind_force_y if wind_y is None else wind_y,
    )
    return x_acc, y_acc, alpha_acc, beta_acc, rope_acc


# ---------------------------------------------------------- paper 000 planar models


def paper_planar_rhs(
    state: Sequence[float],
    force: float,
    trolley_mass: float,
    payload_mass: float,
    gravity: float,
    rope: float,
) -> np.ndarray:
    r"""Paper 000 Eqs. (9)-(10) as printed: nonlinear planar trolley-pendulum.

    State ``(x, x_rate, theta, theta_rate)``; returns its derivative.

    .. math::

        \ddot x = \frac{F + m g\cos\Theta\sin\Theta + m l\dot\Theta^2\sin\Theta}
                       {M + m - m\cos^2\Theta},\qquad
        \ddot\Theta = \frac{-F\cos\Theta - m l\dot\Theta^2\cos\Theta\sin\Theta
                            - (M+m) g\sin\Theta}{l(M + m\sin^2\Theta)}
    """
    _, v, th, w = state
    big_m, m, g, el = trolley_mass, payload_mass, gravity, rope
    s, c = math.sin(th), math.cos(th)
    x_acc = (force + m * g * c * s + m * el * w * w * s) / (big_m + m - m * c * c)
    th_acc = (-force * c - m * el * w * w * c * s - big_m * g * s - m * g * s) / (
        el * (big_m + m * s * s)
    )
    return np.array([v, x_acc, w, th_acc])


def linearized_planar_matrices(
    trolley_mass: float, payload_mass: float, gravity: float, rope: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""State-space form of paper 000 Eqs. (13)-(14), state ``(x, x_rate, theta, theta_rate)``.

    .. math::

        \ddot\Theta = -\Big[\frac{M+m}{M l} g\Theta + \frac{F}{M l}\Big],\qquad
        \ddot x = \frac{m}{M} g\Theta + \frac{F}{M}

    Returns
    -------
    (A, B): ``d state/dt = A state + B F`` (A 4x4, B length 4).
    """
    big_m, m, g, el = trolley_mass, payload_mass, gravity, rope
    a = np.zeros((4, 4))
    a[0, 1] = 1.0
    a[1, 2] = m * g / big_m
    a[2, 3] = 1.0
    a[3, 2] = -(big_m + m) * g / (big_m * el)
    b = np.array([0.0, 1.0 / big_m, 0.0, -1.0 / (big_m * el)])
    return a, b


def linearized_planar_rhs(
    state: Sequence[float],
    force: float,
    trolley_mass: float,
    payload_mass: float,
    gravity: float,
    rope: float,
) -> np.ndarray:
    """Derivative of ``(x, x_rate, theta, theta_rate)`` by paper 000 Eqs. (13)-(14)."""
    a, b = linearized_planar_matrices(trolley_mass, payload_mass, gravity, rope)
    rate: np.ndarray = a @ np.asarray(state, dtype=float) + b * force
    return rate
