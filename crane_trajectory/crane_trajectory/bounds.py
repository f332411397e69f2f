"""Lower bounds on the duration of a speed change: the impulse bound and the sway-free bound."""

from __future__ import annotations

import math


def impulse_bound(dv: float, total_mass: float, f_max: float) -> float:
    """Impulse bound :math:`(m_1+m_2)|\\Delta v| / F_{max}` [s]."""
    return total_mass * abs(dv) / f_max


def sway_free_bound(t_imp: float, omega: float) -> float:
    r"""Smallest :math:`T \ge T_{imp}` with
    :math:`T - T_{imp} \ge (2/\omega)|\sin(\omega T/2)|`.

    Parameters
    ----------
    t_imp
        Impulse time [s] (``M |dv| / F_max`` or ``|dv| / a_max``).
    omega
        Sway frequency of the matching drive mode [rad/s].

    Notes
    -----
    Bounds.

    Impulse bound: :math:`T \ge M|\Delta v|/F_{max}`. Time-optimal sway-free bound (defined
    here): with :math:`\omega^2 = 1/\lambda` (force-driven pendulum, constant rope), a speed
    change is sway-free iff :math:`\int_0^T F e^{i\omega t}dt = 0`. Writing
    :math:`F = F_{max} - G` with :math:`G \ge 0` and :math:`\int G = F_{max}T - M|\Delta v|`,
    :math:`|\int G e^{i\omega t}| \le \int G` gives the necessary condition

    .. math::

        T - T_{imp} \ge \tfrac{2}{\omega}\,|\sin(\omega T / 2)|,

    whose smallest root :math:`T^*` bounds every sway-free change with :math:`|F| \le F_{max}`
    (of either sign). The same bound with the acceleration channel (:math:`T_{imp} =
    |\Delta v|/a_{max}`, :math:`\omega^2 = g/L`) holds too; the larger of the two is reported.
    """
    if t_imp <= 0.0:
        return 0.0

    def g(t: float) -> float:
        return t - t_imp - (2.0 / omega) * abs(math.sin(0.5 * omega * t))

    if g(t_imp) >= 0.0:
        return t_imp
    from scipy.optimize import brentq  # imported when needed: see crane_trajectory.stage

    # g is continuous; g(t_imp + 2/omega) >= 0. Scan for the first sign change.
    hi_end = t_imp + 2.0 / omega
    n = 64
    prev = t_imp
    for k in range(1, n + 1):
        t = t_imp + (hi_end - t_imp) * k / n
        if g(t) >= 0.0:
            root: float = brentq(g, prev, t, xtol=1e-12)
            return root
        prev = t
    return hi_end
