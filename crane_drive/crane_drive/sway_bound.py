"""The best any linear controller can hold a load in gusts with a given sway camera.

Holding a load on target in gusty wind is limited by what the camera tells about the gusts,
not by the gains: the disturbance must be inferred from a late, noisy, seldom sampled rope
angle. This module computes that limit, so that a measured hold can be judged against it.

Model (one axis, linear, at rest under the rope's steady lean):

.. math::

    \\dot p = v, \\quad \\dot v = a, \\quad
    \\ddot r = -\\frac{g}{L} r - a + w, \\quad
    \\dot w = -\\frac{w}{\\tau} + \\xi, \\quad
    E[\\xi(t)\\xi(s)] = \\frac{2\\sigma_w^2}{\\tau}\\delta(t-s)

with :math:`p, v` the trolley's position [m] and speed [m/s], :math:`a` its acceleration
[m/s^2] (the input), :math:`r = L\\sin\\theta` the load's offset from the trolley [m] and
:math:`w` the gusts' acceleration of the load [m/s^2], an Ornstein-Uhlenbeck process of std
:math:`\\sigma_w` and correlation time :math:`\\tau` (the plant's ``GustGenerator``). The
load's position error is :math:`e = p + r`. The camera measures :math:`\\theta = r/L` every
``camera_every`` control periods, ``latency_steps`` periods late, with white noise of std
``angle_noise_rad``; the drive knows :math:`p` and :math:`v`.

For the cost :math:`E[e^2 + \\rho a^2]` the optimal controller is the LQG one (separation
principle): a Kalman filter with the camera's periodic timing and a linear-quadratic
regulator. :func:`hold_bound` computes its closed-loop covariance exactly (the periodic
Lyapunov recursion of plant and filter), so the result is the lowest error rms that any
linear controller reaches with the acceleration rms it uses. Sweeping ``rho`` traces the
trade-off between load error and acceleration.

A second limit needs no computation: while the load is held, its acceleration
:math:`g\\theta - w` (per unit mass; here :math:`\\ddot e = -g\\,r/L + w`) is nearly zero, so
the rope must lean with the gusts, :math:`\\theta \\approx w/g`. The sway's std cannot fall
below about :math:`\\sigma_w/g` when the load is positioned; only the swing about that lean
(:math:`\\theta - w/g`) can be removed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Required, TypeAlias, TypedDict, Unpack

import numpy as np
import numpy.typing as npt
import scipy.linalg as sl

if TYPE_CHECKING:

    class _HoldModel(TypedDict, total=False):
        """The keyword arguments of :func:`hold_bound` after ``rope_m`` and ``rho``."""

        gust_std_m_s2: Required[float]
        gust_time_s: Required[float]
        angle_noise_rad: Required[float]
        dt_s: float
        camera_every: int
        latency_steps: int
        g: float

    _Matrix: TypeAlias = npt.NDArray[np.float64]

__all__ = ["HoldBound", "HoldDesign", "bound_at_accel", "hold_bound", "hold_design", "hold_model"]


@dataclass(frozen=True)
class HoldBound:
    """Closed-loop standard deviations of the LQG hold (stationary, averaged over a frame)."""

    error_rms_m: float  #: load position error e
    accel_rms_m_s2: float  #: trolley acceleration a
    sway_std_rad: float  #: rope angle theta = r / L
    swing_std_rad: float  #: theta - w / g, the swing about the gusts' lean


def _discretize(
    ac: np.ndarray, bc: np.ndarray, qc: np.ndarray, dt: float
) -> tuple[_Matrix, _Matrix, _Matrix]:
    """Zero-order-hold A, B and the process noise covariance (Van Loan's method)."""
    n = ac.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n], m[:n, n:], m[n:, n:] = -ac, qc, ac.T
    e = sl.expm(m * dt)
    ad = e[n:, n:].T
    qd = ad @ e[:n, n:]
    ab = np.zeros((n + 1, n + 1))
    ab[:n, :n], ab[:n, n:] = ac, bc
    bd = sl.expm(ab * dt)[:n, n:]
    return ad, bd, 0.5 * (qd + qd.T)


def hold_model(
    rope_m: float,
    gust_std_m_s2: float,
    gust_time_s: float,
    dt_s: float,
    latency_steps: int,
    g: float = 9.81,
) -> tuple[_Matrix, _Matrix, _Matrix, _Matrix, _Matrix]:
    """Discrete model of the held load with the camera's delay line.

    Returns ``(A, B, Q, C_camera, C_drive)`` for the state
    ``(p, v, r, r_dot, w, r[k-1], ..., r[k-latency_steps])``: the camera reads the last one,
    the drive reads ``p`` and ``v``.
    """
    ac = np.zeros((5, 5))
    ac[0, 1] = ac[2, 3] = 1.0
    ac[3, 2], ac[3, 4], ac[4, 4] = -g / rope_m, 1.0, -1.0 / gust_time_s
    bc = np.array([[0.0], [1.0], [0.0], [-1.0], [0.0]])
    qc = np.zeros((5, 5))
    qc[4, 4] = 2.0 * gust_std_m_s2**2 / gust_time_s
    a5, b5, q5 = _discretize(ac, bc, qc, dt_s)
    n = 5 + latency_steps
    a = np.zeros((n, n))
    a[:5, :5] = a5
    if latency_steps:
        a[5, 2] = 1.0
        for i in range(6, n):
            a[i, i - 1] = 1.0
    b = np.zeros((n, 1))
    b[:5] = b5
    q = np.zeros((n, n))
    q[:5, :5] = q5
    c_cam = np.zeros((1, n))
    c_cam[0, n - 1 if latency_steps else 2] = 1.0 / rope_m
    c_drive = np.zeros((2, n))
    c_drive[0, 0] = c_drive[1, 1] = 1.0
    return a, b, q, c_cam, c_drive


@dataclass(frozen=True)
class HoldDesign:
    """The LQG hold's matrices: model ``x' = A x + B u + xi`` (``cov xi = Q``), per control
    period of a frame the measurement ``(C, R)`` and the filter gain ``K``, and the
    regulator ``u = -F x_filtered``."""

    a: np.ndarray
    b: np.ndarray
    q: np.ndarray
    phases: tuple[tuple[np.ndarray, np.ndarray], ...]
    gains: tuple[np.ndarray, ...]
    f: np.ndarray


def hold_design(
    rope_m: float,
    rho: float,
    *,
    gust_std_m_s2: float,
    gust_time_s: float,
    angle_noise_rad: float,
    dt_s: float = 0.01,
    camera_every: int = 5,
    latency_steps: int = 5,
    g: float = 9.81,
) -> HoldDesign:
    """The periodic Kalman filter and the LQR of the hold (arguments as :func:`hold_bound`)."""
    a, b, q, c_cam, c_drive = hold_model(rope_m, gust_std_m_s2, gust_time_s, dt_s, latency_steps, g)
    n = a.shape[0]
    # the drive's own p and v are exact; a tiny noise keeps the filter's algebra regular
    eps = 1e-12
    c_frame, r_frame = np.vstack([c_cam, c_drive]), np.diag([angle_noise_rad**2, eps, eps])
    r_between = np.diag([eps, eps])
    phases = [(c_frame, r_frame)] + [(c_drive, r_between)] * (camera_every - 1)
    # the filter's periodic steady state: iterate the Riccati recursion over frames
    p = np.eye(n) * 1e-2
    gains: list[np.ndarray] = []
    for _ in range(2000):
        gains = []
        p_start = p
        for c, r in phases:
            k = p @ c.T @ np.linalg.inv(c @ p @ c.T + r)
            p = a @ ((np.eye(n) - k @ c) @ p) @ a.T + q
            gains.append(k)
        if np.allclose(p, p_start, rtol=1e-10, atol=1e-14):
            break
    # the regulator: the stationary LQR (the camera's timing does not enter it)
    ce = np.zeros((1, n))
    ce[0, 0] = ce[0, 2] = 1.0
    s = sl.solve_discrete_are(a, b, ce.T @ ce * dt_s + 1e-12 * np.eye(n), np.array([[rho * dt_s]]))
    f = np.linalg.solve(rho * dt_s + b.T @ s @ b, b.T @ s @ a)
    return HoldDesign(a, b, q, tuple(phases), tuple(gains), f)


def hold_bound(
    rope_m: float,
    rho: float,
    *,
    gust_std_m_s2: float,
    gust_time_s: float,
    angle_noise_rad: float,
    dt_s: float = 0.01,
    camera_every: int = 5,
    latency_steps: int = 5,
    g: float = 9.81,
) -> HoldBound:
    """Stationary error of the LQG hold for the cost ``E[e^2 + rho a^2]``.

    Parameters
    ----------
    rope_m : rope length L [m].
    rho : weight of the acceleration [s^4]; smaller spends more acceleration.
    gust_std_m_s2, gust_time_s : the gusts' std (force / load mass) and correlation time.
    angle_noise_rad : std of the camera's angle noise.
    dt_s : control period; ``camera_every`` periods per frame; ``latency_steps`` periods late.

    Examples
    --------
    A 10 m rope, 1.5 kN gusts on 30 t (0.05 m/s^2, 3 s), a 20 Hz camera 50 ms late with
    1 mrad of noise, spending about 0.09 m/s^2 rms:

    >>> b = hold_bound(10.0, 0.1, gust_std_m_s2=0.05, gust_time_s=3.0, angle_noise_rad=1e-3)
    >>> round(b.error_rms_m, 3), round(b.accel_rms_m_s2, 3)
    (0.052, 0.094)
    """
    d = hold_design(
        rope_m,
        rho,
        gust_std_m_s2=gust_std_m_s2,
        gust_time_s=gust_time_s,
        angle_noise_rad=angle_noise_rad,
        dt_s=dt_s,
        camera_every=camera_every,
        latency_steps=latency_steps,
        g=g,
    )
    a, b, q, f = d.a, d.b, d.q, d.f
    n = a.shape[0]
    # closed loop on z = (x, x_hat): xf = (I-KC) xh + K C x + K nu, u = -F xf
    #   x'  = A x + B u + xi,   xh' = A xf + B u
    eye = np.eye(n)
    maps = []
    for (c, r), k in zip(d.phases, d.gains, strict=True):
        xf = np.hstack([k @ c, eye - k @ c])  # xf from z
        u = -f @ xf
        phi = np.vstack([np.hstack([a, np.zeros((n, n))]) + b @ u, a @ xf + b @ u])
        noise_in = np.vstack([-b @ f @ k, a @ k - b @ f @ k])  # measurement noise into z
        qz = np.zeros((2 * n, 2 * n))
        qz[:n, :n] = q
        maps.append((phi, noise_in @ r @ noise_in.T + qz, xf, k, r))
    sigma = np.zeros((2 * n, 2 * n))
    for _ in range(5000):
        start = sigma
        for phi, qz, *_ in maps:
            sigma = phi @ sigma @ phi.T + qz
        if np.allclose(sigma, start, rtol=1e-11, atol=1e-16):
            break
    # the quadratic forms are numpy scalars, which numpy's stubs type as arrays
    e_var: float | _Matrix
    th_var: float | _Matrix
    sw_var: float | _Matrix
    e_var = u_var = th_var = sw_var = 0.0
    sel_e = np.zeros(2 * n)
    sel_e[0] = sel_e[2] = 1.0
    sel_th = np.zeros(2 * n)
    sel_th[2] = 1.0 / rope_m
    sel_sw = sel_th.copy()
    sel_sw[4] = -1.0 / g
    for phi, qz, xf, k, r in maps:
        e_var += sel_e @ sigma @ sel_e
        th_var += sel_th @ sigma @ sel_th
        sw_var += sel_sw @ sigma @ sel_sw
        fu = f @ xf
        u_var += float((fu @ sigma @ fu.T + f @ k @ r @ k.T @ f.T)[0, 0])
        sigma = phi @ sigma @ phi.T + qz
    m = len(maps)
    return HoldBound(
        float(np.sqrt(e_var / m)),
        float(np.sqrt(u_var / m)),
        float(np.sqrt(th_var / m)),
        float(np.sqrt(sw_var / m)),
    )


def bound_at_accel(rope_m: float, accel_rms_m_s2: float, **model: Unpack[_HoldModel]) -> HoldBound:
    """The LQG hold that spends ``accel_rms_m_s2`` of acceleration (rms): the lowest load
    error any linear controller reaches with that much, found by bisection on ``rho``
    (``model``: the keyword arguments of :func:`hold_bound`)."""
    lo, hi = -8.0, 4.0  # log10 rho; the acceleration falls as rho grows
    for _ in range(28):  # 12 decades / 2^28: the spend to about 1e-6 relative
        mid = 0.5 * (lo + hi)
        if hold_bound(rope_m, 10.0**mid, **model).accel_rms_m_s2 > accel_rms_m_s2:
            lo = mid
        else:
            hi = mid
    return hold_bound(rope_m, 10.0 ** (0.5 * (lo + hi)), **model)
