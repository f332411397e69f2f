"""The planar pendulum under a moving suspension point: one equation for every sway model.

The load hangs on a rope of length :math:`L(t)` from a suspension point that accelerates
horizontally with :math:`a(t)`; :math:`\\theta` is the rope angle from the vertical, + when
the load is at +x of the suspension point, and :math:`w` a horizontal force per unit load
mass acting on the load (wind, :math:`f/m`). The load's acceleration perpendicular to the
rope gives

.. math::

    L\\ddot\\theta + 2\\dot L\\dot\\theta + g\\sin\\theta + (a - w)\\cos\\theta = 0,

which has no :math:`\\ddot L` (that acts along the rope) and no masses: the suspension point's
acceleration is an input. The rope tension is

.. math::

    T/m = g\\cos\\theta - (a - w)\\sin\\theta + L\\dot\\theta^2 - \\ddot L,

and its horizontal pull on the suspension point :math:`T\\sin\\theta` (+ toward +x).

:func:`pendulum_step` integrates it over one control period with RK4; the reference sway
(the sway a reference implies), the estimator's prediction and the drive's feed-forward all
use it, so the three never disagree about the pendulum.
"""

from __future__ import annotations

import math

__all__ = ["angular_acceleration", "pendulum_step", "rope_pull"]


def angular_acceleration(
    theta: float, rate: float, accel: float, w: float, rope: float, rope_rate: float, g: float
) -> float:
    """:math:`\\ddot\\theta` [rad/s^2] of the module's equation.

    Examples
    --------
    At rest under a suspension point accelerating at ``a``, the load lags: the angle's
    acceleration is :math:`-a/L`.

    >>> angular_acceleration(0.0, 0.0, 0.3, 0.0, 10.0, 0.0, 9.81)
    -0.03
    """
    return -(g * math.sin(theta) + 2.0 * rope_rate * rate + (accel - w) * math.cos(theta)) / rope


def pendulum_step(
    theta: float,
    rate: float,
    accel_start: float,
    accel_end: float,
    w: float,
    rope: float,
    rope_rate: float,
    g: float,
    dt: float,
) -> tuple[float, float]:
    """Advance ``(theta [rad], rate [rad/s])`` by ``dt`` [s] with one RK4 step.

    The suspension point's acceleration goes linearly from ``accel_start`` to ``accel_end``
    [m/s^2] over the step (a trapezoid of the sampled reference), the rope lengthens at the
    constant ``rope_rate`` [m/s] from ``rope`` [m], and ``w`` [m/s^2] is held.

    Examples
    --------
    A small swing at ``sqrt(g/L)`` returns after one period:

    >>> g, el = 9.81, 10.0
    >>> period = 2 * math.pi * math.sqrt(el / g)
    >>> n = 2000
    >>> th, om = 0.001, 0.0
    >>> for _ in range(n):
    ...     th, om = pendulum_step(th, om, 0.0, 0.0, 0.0, el, 0.0, g, period / n)
    >>> round(th, 6)
    0.001
    """
    h = 0.5 * dt
    a_mid = 0.5 * (accel_start + accel_end)
    r_mid = rope + rope_rate * h
    r_end = rope + rope_rate * dt
    # angular_acceleration written out (the same expression, term for term): four calls a
    # step, and the estimator and the reference sway each take a step per control step
    sin, cos = math.sin, math.cos
    c = 2.0 * rope_rate
    f_mid = a_mid - w
    k1t = rate
    k1w = -(g * sin(theta) + c * rate + (accel_start - w) * cos(theta)) / rope
    t2, w2 = theta + h * k1t, rate + h * k1w
    k2t = w2
    k2w = -(g * sin(t2) + c * w2 + f_mid * cos(t2)) / r_mid
    t3, w3 = theta + h * k2t, rate + h * k2w
    k3t = w3
    k3w = -(g * sin(t3) + c * w3 + f_mid * cos(t3)) / r_mid
    t4, w4 = theta + dt * k3t, rate + dt * k3w
    k4t = w4
    k4w = -(g * sin(t4) + c * w4 + (accel_end - w) * cos(t4)) / r_end
    return (
        theta + dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t),
        rate + dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w),
    )


def rope_pull(theta: float, rate: float, accel: float, w: float, rope: float, g: float) -> float:
    """Horizontal rope pull on the suspension point per unit load mass, :math:`T\\sin\\theta/m`
    [m/s^2] (+ toward +x), with :math:`\\ddot L = 0`.

    Examples
    --------
    A load hanging still at a lean of ``theta`` pulls with about :math:`g\\tan\\theta`:

    >>> round(rope_pull(0.01, 0.0, 0.0, 0.0, 10.0, 9.81), 6)
    0.098095
    """
    tension = g * math.cos(theta) - (accel - w) * math.sin(theta) + rope * rate * rate
    return tension * math.sin(theta)
