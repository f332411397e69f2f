"""The crane's equations of motion and winch law, written once.

The scalar plant (:mod:`crane_sim.kernels`) and the batch (:mod:`crane_sim.batch`) both
integrate code that :func:`crane_sim.codegen.make_step` generates from these functions, so
the two can never disagree about the physics. Each function's positional arguments are the
integrated state, its keyword-only arguments the constants of a plant (floats, or arrays of
N scenarios); the names ``sin``, ``cos``, ``sqrt``, ``minimum`` and ``maximum`` are bound
to :mod:`math` or numpy by the generator, which also inlines the calls of
:func:`winch_acceleration` and ``cos_of`` (so a direct call works with ``hoist_on=False``
only). The derivation is in :mod:`crane_sim.dynamics`
(and docs/design.md §3), where :func:`crane_sim.dynamics.accelerations` is the same closed
form written for readability and checked against the Lagrangian.
"""

from __future__ import annotations

from math import cos, sin, sqrt
from pathlib import Path
from typing import Any

#: The text these definitions were imported from: what the generator parses.
SOURCE = Path(__file__).read_text(encoding="utf-8")

minimum, maximum = min, max  # the scalar namespace; numpy's for the batch

__all__ = ["cos_exact", "cos_from_sine", "planar_rhs", "spatial_rhs", "winch_acceleration"]


def winch_acceleration(
    rope: Any,
    ld: Any,
    *,
    v_cmd: Any,
    amax: Any,
    inv_tau: Any,
    inv_4tau: Any,
    r_lo: Any,
    r_hi: Any,
    limits: bool,
) -> Any:
    r"""Rope acceleration of the speed-controlled winch [m/s²].

    .. math::

        \ddot\ell = \mathrm{clip}\big((v^* - \dot\ell)/\tau_h,\ \pm a_{max}\big),\qquad
        v^* = \min\!\big(v_c,\ \sqrt{a_{max} d_{hi}},\ d_{hi}/(4\tau_h)\big)
        \ \text{and}\ \max\!\big(\cdot,\ -\sqrt{a_{max} d_{lo}},\ -d_{lo}/(4\tau_h)\big)

    with :math:`v_c` the command already clipped to :math:`\pm v_{max}` (``v_cmd`` [m/s])
    and, with rope limits on, :math:`d_{hi}, d_{lo} \ge 0` the distances [m] to
    ``r_hi`` / ``r_lo``: the braking curve of half the acceleration limit (a lagging winch
    can follow it) and, near the limit, a position loop that with the lag is critically
    damped, so the rope creeps onto the limit without overshoot.

    Parameters
    ----------
    rope, ld
        Rope length :math:`\ell` [m] and rate :math:`\dot\ell` [m/s].
    v_cmd, amax
        Clipped speed command [m/s], acceleration limit [m/s²].
    inv_tau, inv_4tau
        :math:`1/\tau_h` and :math:`1/(4\tau_h)` [1/s].
    r_lo, r_hi, limits
        Rope limits [m] and whether they are on.
    """
    v = v_cmd
    if limits:
        d_hi = maximum(r_hi - rope, 0.0)
        d_lo = maximum(rope - r_lo, 0.0)
        v = minimum(minimum(v, sqrt(amax * d_hi)), d_hi * inv_4tau)
        v = maximum(maximum(v, -sqrt(amax * d_lo)), -d_lo * inv_4tau)
    return minimum(maximum((v - ld) * inv_tau, -amax), amax)


def cos_exact(angle: Any, sine: Any) -> Any:
    """``cos(angle)``; the generator inlines this or :func:`cos_from_sine`."""
    return cos(angle)


def cos_from_sine(angle: Any, sine: Any) -> Any:
    """``sqrt(1 - sin^2)``: cos on (-pi/2, pi/2) to round-off, one numpy call cheaper."""
    return sqrt(1.0 - sine * sine)


cos_of = cos_exact


def planar_rhs(
    vx: Any,
    a: Any,
    wa: Any,
    rope: Any,
    ld: Any,
    *,
    g: Any,
    m: Any,
    inv_m: Any,
    big_m: Any,
    cx: Any,
    zk: Any,
    force_x: Any,
    wind_x: Any,
    damped: bool,
    hoist_on: bool,
) -> tuple[Any, Any, Any]:
    r"""Accelerations on the invariant plane :math:`\beta = \dot\beta = \dot y = 0`.

    With no y forcing the spatial equations keep :math:`\beta \equiv 0` and reduce to
    paper 000's Eqs. (9)-(10) plus hoist, damping, friction and wind:

    .. math::

        A_\alpha &= -g s_\alpha - (2\dot\ell + k_d\ell)\dot\alpha + W_x c_\alpha/m\\
        R_x &= F_x - b_x\dot x + W_x
               - m(\ddot\ell s_\alpha + 2\dot\ell c_\alpha\dot\alpha - \ell s_\alpha\dot\alpha^2)\\
        \ddot x &= \frac{R_x - m c_\alpha A_\alpha}{M + m s_\alpha^2},\qquad
        \ddot\alpha = \frac{A_\alpha - c_\alpha \ddot x}{\ell}

    with :math:`k_d = 2\zeta\sqrt{g/\ell}` = ``zk / sqrt(rope)``.

    Parameters
    ----------
    vx, a, wa, rope, ld
        Trolley speed [m/s], sway angle [rad] and rate [rad/s], rope [m] and rope rate [m/s].
    g, m, inv_m, big_m
        Gravity [m/s²], payload mass m [kg] and 1/m, trolley mass M [kg].
    cx
        Trolley rail friction [N s/m].
    zk
        :math:`2\zeta\sqrt g` [m^0.5/s]; ``damped`` says whether it is nonzero.
    force_x, wind_x
        Drive force on the trolley and wind force on the load [N].
    hoist_on
        False when the winch rests under a zero command (its acceleration is then zero).

    Returns
    -------
    (x_acc [m/s²], alpha_acc [rad/s²], rope_acc [m/s²])
    """
    if hoist_on:
        ldd = winch_acceleration(rope, ld)  # type: ignore[call-arg]  # codegen inlines it
    else:
        ldd = 0.0
    sa = sin(a)
    ca = cos_of(a, sa)
    d = 2.0 * ld + zk / sqrt(rope) * rope if damped else 2.0 * ld
    aa = -g * sa - d * wa + wind_x * ca * inv_m
    rx = force_x - cx * vx + wind_x - m * (ldd * sa + 2.0 * ld * ca * wa - rope * sa * wa * wa)
    ax = (rx - m * ca * aa) / (big_m + m * sa * sa)
    return ax, (aa - ca * ax) / rope, ldd


def spatial_rhs(
    vx: Any,
    vy: Any,
    a: Any,
    b: Any,
    wa: Any,
    wb: Any,
    rope: Any,
    ld: Any,
    *,
    g: Any,
    m: Any,
    inv_m: Any,
    big_m: Any,
    myy: Any,
    cx: Any,
    cy: Any,
    zk: Any,
    force_x: Any,
    force_y: Any,
    wind_x: Any,
    wind_y: Any,
    damped: bool,
    hoist_on: bool,
) -> tuple[Any, Any, Any, Any, Any]:
    r"""Accelerations :math:`(\ddot x, \ddot y, \ddot\alpha, \ddot\beta, \ddot\ell)` of the
    three-axis crane (Cardan sway angles; see :mod:`crane_sim.dynamics`).

    The angle rows give :math:`\ddot\alpha, \ddot\beta` in terms of :math:`\ddot x,\ddot y`
    (``c`` = cos, ``s`` = sin, :math:`d = 2\dot\ell + k_d\ell`):

    .. math::

        A_\alpha &= -g s_\alpha - d c_\beta\dot\alpha + 2\ell s_\beta\dot\alpha\dot\beta
                    + W_x c_\alpha/m\\
        A_\beta &= -g s_\beta c_\alpha - \ell s_\beta c_\beta\dot\alpha^2 - d\dot\beta
                   + (W_y c_\beta - W_x s_\beta s_\alpha)/m\\
        R_x &= F_x - b_x\dot x + W_x - m[\ddot\ell c_\beta s_\alpha
               + 2\dot\ell(c_\beta c_\alpha\dot\alpha - s_\beta s_\alpha\dot\beta)
               - \ell(c_\beta s_\alpha(\dot\alpha^2+\dot\beta^2)
               + 2 s_\beta c_\alpha\dot\alpha\dot\beta)]\\
        R_y &= F_y - b_y\dot y + W_y - m[\ddot\ell s_\beta + 2\dot\ell c_\beta\dot\beta
               - \ell s_\beta\dot\beta^2]

    and substituting them leaves the symmetric positive definite Schur system

    .. math::

        \begin{pmatrix} M + m s_\alpha^2 c_\beta^2 & m s_\beta s_\alpha c_\beta\\
                        m s_\beta s_\alpha c_\beta & M + M_g + m s_\beta^2 \end{pmatrix}
        \begin{pmatrix}\ddot x\\ \ddot y\end{pmatrix} =
        \begin{pmatrix} R_x - m c_\alpha A_\alpha + m s_\beta s_\alpha A_\beta\\
                        R_y - m c_\beta A_\beta \end{pmatrix},

    solved by Cramer's rule; then :math:`\ddot\alpha = (A_\alpha - c_\alpha\ddot x)/(\ell
    c_\beta)` and :math:`\ddot\beta = (A_\beta + s_\beta s_\alpha\ddot x - c_\beta\ddot y)/\ell`.

    Parameters
    ----------
    vx, vy, a, b, wa, wb, rope, ld
        Trolley and gantry speeds [m/s], Cardan angles [rad] and rates [rad/s], rope [m]
        and rope rate [m/s].
    g, m, inv_m, big_m, myy
        Gravity [m/s²], payload m [kg] and 1/m, trolley mass M, and M + M_g [kg].
    cx, cy
        Rail friction of trolley and gantry [N s/m].
    zk, damped, hoist_on
        As for :func:`planar_rhs`.
    force_x, force_y, wind_x, wind_y
        Drive forces on trolley and gantry, wind force on the load [N].

    Returns
    -------
    (x_acc, y_acc [m/s²], alpha_acc, beta_acc [rad/s²], rope_acc [m/s²])
    """
    if hoist_on:
        ldd = winch_acceleration(rope, ld)  # type: ignore[call-arg]  # codegen inlines it
    else:
        ldd = 0.0
    sa = sin(a)
    ca = cos_of(a, sa)
    sb = sin(b)
    cb = cos_of(b, sb)
    wa2 = wa * wa
    wb2 = wb * wb
    wab = wa * wb
    sbsa = sb * sa
    d = 2.0 * ld + zk / sqrt(rope) * rope if damped else 2.0 * ld
    aa = -g * sa - d * cb * wa + 2.0 * rope * sb * wab + wind_x * ca * inv_m
    ab = -g * sb * ca - rope * sb * cb * wa2 - d * wb + (wind_y * cb - wind_x * sbsa) * inv_m
    rx = (
        force_x
        - cx * vx
        + wind_x
        - m
        * (
            ldd * cb * sa
            + 2.0 * ld * (cb * ca * wa - sbsa * wb)
            - rope * (cb * sa * (wa2 + wb2) + 2.0 * sb * ca * wab)
        )
    )
    ry = force_y - cy * vy + wind_y - m * (ldd * sb + 2.0 * ld * cb * wb - rope * sb * wb2)
    a11 = big_m + m * sa * sa * cb * cb
    a12 = m * sbsa * cb
    a22 = myy + m * sb * sb
    b1 = rx - m * ca * aa + m * sbsa * ab
    b2 = ry - m * cb * ab
    inv_det = 1.0 / (a11 * a22 - a12 * a12)
    ax = (b1 * a22 - a12 * b2) * inv_det
    ay = (a11 * b2 - a12 * b1) * inv_det
    return ax, ay, (aa - ca * ax) / (rope * cb), (ab + sbsa * ax - cb * ay) / rope, ldd
