r"""Nonlinear inverse dynamics of the crane load and exact integration of the plan.

Geometry (the crane_sim plant, docs/design.md §4): suspension point :math:`s = (x, y, 0)`,
rope direction :math:`u = (\cos\beta\sin\alpha, \sin\beta, -\cos\beta\cos\alpha)`, load
:math:`r = s + \ell u`, z up. :math:`\alpha` is the contract trolley angle (+ load at +x);
:math:`\beta` the Cardan elevation out of the x-z plane (equal to the contract gantry angle
when :math:`\alpha = 0`). The rope length :math:`\ell(t)` is prescribed by the winch.

Suspension-point reference
--------------------------
For a massless rope the load's acceleration is along the rope, so its components along the
two tangents :math:`u_\alpha/\cos\beta` and :math:`u_\beta` vanish together with gravity's:
:math:`(\ddot r + g e_z)\cdot u_\alpha = 0` and :math:`(\ddot r + g e_z)\cdot u_\beta = 0`.
Expanding :math:`\ddot r` gives the two pendulum rows of the plant (independent of the
masses and of :math:`\ddot\ell`)

.. math::

    \ell c_\beta\ddot\alpha + c_\alpha\ddot x &= A_\alpha = -g s_\alpha - 2\dot\ell c_\beta
        \dot\alpha + 2\ell s_\beta\dot\alpha\dot\beta,\\
    \ell\ddot\beta - s_\beta s_\alpha\ddot x + c_\beta\ddot y &= A_\beta = -g s_\beta c_\alpha
        - \ell s_\beta c_\beta\dot\alpha^2 - 2\dot\ell\dot\beta .

Given planned angles :math:`\alpha(t), \beta(t)` and rope :math:`\ell(t)`, they are solved
for the suspension-point accelerations, exactly (no small-angle step):

.. math::

    \ddot x = (A_\alpha - \ell c_\beta\ddot\alpha)/c_\alpha, \qquad
    \ddot y = (A_\beta - \ell\ddot\beta + s_\beta s_\alpha\ddot x)/c_\beta .

In one plane (:math:`\beta = 0`) this is
:math:`\ddot x = -(\ell\ddot\alpha + 2\dot\ell\dot\alpha + g\sin\alpha)/\cos\alpha`; with the
lag angle :math:`\varphi = -\alpha` of :mod:`crane_trajectory.laws`,
:math:`\ddot x = (\ell\ddot\varphi + 2\dot\ell\dot\varphi + g\sin\varphi)/\cos\varphi`.
A suspension point that follows :math:`x(t), y(t)` makes the planned angles exact for the
nonlinear pendulum with varying rope, whatever the masses.

Drive forces (what the drives see)
----------------------------------
Horizontal momentum of each axis with the load: :math:`F_x = (M + m)\ddot x + m(\ell
c_\beta s_\alpha)''`, :math:`F_y = (M + M_g + m)\ddot y + m(\ell s_\beta)''` (friction, wind
and damping of the nominal plant are zero); this is the plant's x and y rows.

Exact integration
-----------------
:math:`\ddot x(t)` is analytic between breakpoints (law pieces, hoist pieces). On each piece it
is interpolated at ``n`` Gauss-Legendre nodes by a polynomial in :math:`s \in [-1, 1]`
(error far below 1e-12 of the signal for the smooth pieces here) and integrated twice in
closed form, so velocity and position are exact to rounding and continuous.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any, TypeVar, cast

import numpy as np

__all__ = [
    "PiecewiseMotion",
    "drive_forces",
    "fit_pieces",
    "integrate_pieces",
    "suspension_accelerations",
]

# arrays (xp=numpy) or plain floats (xp=math)
_A = TypeVar("_A", np.ndarray, float)


def suspension_accelerations(
    alpha: _A,
    alpha_d: _A,
    alpha_dd: _A,
    beta: _A,
    beta_d: _A,
    beta_dd: _A,
    rope: _A,
    rope_rate: _A,
    gravity: float,
    xp: Any = np,
    trig: tuple[Any, Any, Any, Any] | None = None,
) -> tuple[_A, _A]:
    """Suspension-point accelerations ``(x_acc, y_acc)`` [m/s^2] that realize the angles.

    Parameters
    ----------
    alpha, alpha_d, alpha_dd
        Cardan alpha (= contract trolley angle) [rad] and its first two derivatives.
    beta, beta_d, beta_dd
        Cardan beta [rad] and derivatives.
    rope, rope_rate
        :math:`\\ell` [m], :math:`\\dot\\ell` [m/s].
    gravity
        g [m/s^2].
    xp
        ``numpy`` (arrays) or ``math`` (floats, faster for one sample).
    trig
        ``(sin alpha, cos alpha, sin beta, cos beta)`` if the caller has them already.
    """
    sa, ca, sb, cb = trig if trig is not None else _trig(alpha, beta, xp)
    a_alpha = -gravity * sa - 2.0 * rope_rate * cb * alpha_d + 2.0 * rope * sb * alpha_d * beta_d
    a_beta = -gravity * sb * ca - rope * sb * cb * alpha_d**2 - 2.0 * rope_rate * beta_d
    x_acc = (a_alpha - rope * cb * alpha_dd) / ca
    y_acc = (a_beta - rope * beta_dd + sb * sa * x_acc) / cb
    return x_acc, y_acc


def drive_forces(
    alpha: _A,
    alpha_d: _A,
    alpha_dd: _A,
    beta: _A,
    beta_d: _A,
    beta_dd: _A,
    rope: _A,
    rope_rate: _A,
    rope_accel: _A,
    x_acc: _A,
    y_acc: _A,
    trolley_mass: float,
    gantry_mass: float,
    payload_mass: float,
    xp: Any = np,
    trig: tuple[Any, Any, Any, Any] | None = None,
) -> tuple[_A, _A]:
    """Drive forces ``(F_x, F_y)`` [N] of the nominal plant for the planned motion.

    :math:`F_x = (M+m)\\ddot x + m(\\ell c_\\beta s_\\alpha)''`,
    :math:`F_y = (M+M_g+m)\\ddot y + m(\\ell s_\\beta)''`. ``trig`` as for
    :func:`suspension_accelerations`.
    """
    m = payload_mass
    sa, ca, sb, cb = trig if trig is not None else _trig(alpha, beta, xp)
    w = cb * sa
    w_d = cb * ca * alpha_d - sb * sa * beta_d
    w_dd = (
        cb * ca * alpha_dd
        - sb * sa * beta_dd
        - cb * sa * (alpha_d**2 + beta_d**2)
        - 2.0 * sb * ca * alpha_d * beta_d
    )
    rx_dd = rope_accel * w + 2.0 * rope_rate * w_d + rope * w_dd
    ry_dd = rope_accel * sb + 2.0 * rope_rate * cb * beta_d + rope * (cb * beta_dd - sb * beta_d**2)
    fx = (trolley_mass + m) * x_acc + m * rx_dd
    fy = (trolley_mass + gantry_mass + m) * y_acc + m * ry_dd
    return fx, fy


def _trig(alpha: Any, beta: Any, xp: Any) -> tuple[Any, Any, Any, Any]:
    return xp.sin(alpha), xp.cos(alpha), xp.sin(beta), xp.cos(beta)


# ----------------------------------------------------------------------------- pieces


@dataclass(frozen=True)
class _Basis:
    nodes: np.ndarray  # Gauss-Legendre nodes on [-1, 1]
    inv_vander_t: np.ndarray  # values @ inv_vander_t -> monomial coefficients in s
    end_weights: np.ndarray  # values @ end_weights -> P(-1), P(1), Q(-1), Q(1) (see below)
    knot_weights: np.ndarray  # values @ knot_weights -> P(1) - P(-1), Q(1) - Q(-1) - 2 P(-1)
    cubic_block: np.ndarray  # (4, n): Taylor coefficients in s -> values at the nodes


_BASES: dict[int, _Basis] = {}


def basis(n: int) -> _Basis:
    """Gauss-Legendre interpolation basis with ``n`` nodes (cached)."""
    b = _BASES.get(n)
    if b is None:
        nodes, _ = np.polynomial.legendre.leggauss(n)
        vander = np.vander(nodes, n, increasing=True)
        inv_t = np.linalg.inv(vander).T
        # s^m / m! at the nodes (Taylor terms of a cubic in s)
        block = np.vander(nodes, 4, increasing=True).T / np.array([1.0, 1.0, 2.0, 6.0])[:, None]
        ends = inv_t @ _integration_weights(n)[0]
        knots = ends @ np.array([[-1.0, -2.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
        b = _Basis(nodes, inv_t, ends, knots, block)
        _BASES[n] = b
    return b


# Taylor rows of a cubic's value, rate and acceleration: the coefficient of s^m (times m!)
# of derivative q is taylor[q + m] * half^m (row 4: zero, past the cubic)
_SHIFT = np.array([[0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 4]])
_HALF_POWERS = np.arange(4.0)[:, None]


def cubic_nodes(taylor: Any, half: np.ndarray, n: int) -> np.ndarray:
    """Value, first and second derivative at the ``n`` nodes of every piece of piecewise
    cubics, each given by its value and first three derivatives at the piece midpoints
    (``(4, pieces)`` arrays, or one ``(cubics, 4, pieces)`` array; every piece inside one
    cubic).

    With :math:`u = t - t_m = h s`: :math:`x + x_1 u + x_2 u^2/2 + x_3 u^3/6`. The Taylor
    coefficients in :math:`s` of all the cubics go through one small matrix product: the
    same polynomials as evaluating every node directly (to rounding), for a fraction of the
    array operations. Returns a ``(cubics, 3, pieces, n)`` array.
    """
    k, npieces = len(taylor), len(half)
    rows = np.zeros((k, 5, npieces))
    rows[:, :4] = taylor
    coef = rows[:, _SHIFT] * half**_HALF_POWERS  # (cubics, 3, 4, pieces)
    out: np.ndarray = np.matmul(coef.transpose(0, 1, 3, 2), basis(n).cubic_block)
    return out


def node_times(breaks: np.ndarray, n: int) -> np.ndarray:
    """Node times, shape ``(pieces, n)``, for pieces between consecutive ``breaks``."""
    mid = 0.5 * (breaks[1:] + breaks[:-1])
    half = 0.5 * (breaks[1:] - breaks[:-1])
    out: np.ndarray = mid[:, None] + half[:, None] * basis(n).nodes[None, :]
    return out


def fit_pieces(values: np.ndarray, n: int) -> np.ndarray:
    """Monomial coefficients in s (``(pieces, n)``) interpolating ``values`` at the nodes."""
    out: np.ndarray = values @ basis(n).inv_vander_t
    return out


def integrate_pieces(
    breaks: np.ndarray,
    acc_coef: np.ndarray,
    x0: float,
    v0: float,
    half: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Position coefficients (``(pieces, n + 2)``, monomials in s) from acceleration ones.

    With :math:`t = t_m + (h/2)s`, :math:`P(s) = \sum c_k s^{k+1}/(k+1)`,
    :math:`Q(s) = \sum c_k s^{k+2}/((k+1)(k+2))`:
    :math:`v = v_i + (h/2)(P(s) - P(-1))`,
    :math:`x = x_i + v_i (h/2)(s+1) + (h/2)^2 (Q(s) - Q(-1) - P(-1)(s+1))`.

    ``half`` (the half piece lengths) may be passed when the caller has it already.

    Returns
    -------
    (coef, x_knots, v_knots): coefficients and position / velocity at every break.
    """
    if half is None:
        half = 0.5 * (breaks[1:] - breaks[:-1])
    ends = acc_coef @ _integration_weights(acc_coef.shape[1])[0]
    x_knots, v_knots, aux = _knots(ends, half, x0, v0)
    return _position_coef(acc_coef, half, x_knots, v_knots, aux), x_knots, v_knots


def _knots(
    ends: np.ndarray, half: np.ndarray, x0: float, v0: float
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Knot positions and velocities of :func:`integrate_pieces` from the end values
    ``(pieces, 4)`` = ``P(-1), P(1), Q(-1), Q(1)`` (and what the position coefficients need
    besides: ``P(-1)``, ``Q(-1)``, ``(h/2)^2``)."""
    npieces = len(half)
    p_m1, p_p1, q_m1, q_p1 = ends.T
    half2 = half * half
    dv = half * (p_p1 - p_m1)
    dx_free = half2 * (q_p1 - q_m1 - 2.0 * p_m1)  # displacement with zero start speed
    v_knots = np.empty(npieces + 1)
    v_knots[0] = v0
    v_knots[1:] = dv.cumsum() + v0
    x_knots = np.empty(npieces + 1)
    x_knots[0] = x0
    x_knots[1:] = (v_knots[:-1] * 2.0 * half + dx_free).cumsum() + x0
    return x_knots, v_knots, (p_m1, q_m1, half2)


def _position_coef(
    acc_coef: np.ndarray,
    half: np.ndarray,
    x_knots: np.ndarray,
    v_knots: np.ndarray,
    aux: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> np.ndarray:
    """Position coefficients of :func:`integrate_pieces` from its knots."""
    p_m1, q_m1, half2 = aux
    npieces, n = acc_coef.shape
    _, den = _integration_weights(n)
    v_start, x_start = v_knots[:-1], x_knots[:-1]
    coef = np.empty((npieces, n + 2))
    coef[:, 2:] = half2[:, None] * acc_coef / den
    coef[:, 1] = v_start * half - half2 * p_m1
    coef[:, 0] = x_start + v_start * half + half2 * (-q_m1 - p_m1)
    return coef


_WEIGHTS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _integration_weights(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(w, den)``: the (n, 4) end-value weights of P and Q, and (k+1)(k+2) (cached)."""
    got = _WEIGHTS.get(n)
    if got is None:
        k = np.arange(n)
        w = np.stack(
            [
                (-1.0) ** (k + 1) / (k + 1),
                1.0 / (k + 1),
                (-1.0) ** (k + 2) / ((k + 1) * (k + 2)),
                1.0 / ((k + 1) * (k + 2)),
            ],
            axis=1,
        )
        got = (w, ((k + 1) * (k + 2)).astype(float)[None, :])
        _WEIGHTS[n] = got
    return got


def _horner(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    out = coef[:, -1].copy()
    for j in range(coef.shape[1] - 2, -1, -1):
        out = out * s + coef[:, j]
    return out


def _deriv(coef: np.ndarray) -> np.ndarray:
    k = np.arange(1, coef.shape[1])
    return coef[:, 1:] * k[None, :]


class PiecewiseMotion:
    """A continuous piecewise polynomial position :math:`x(t)` with its derivatives.

    Parameters
    ----------
    breaks
        Piece boundaries [s], increasing, ``pieces + 1`` values.
    coef
        Position coefficients, monomials in :math:`s = 2(t - t_m)/h \\in [-1, 1]`.
    x_knots, v_knots
        Position [m] and velocity [m/s] at every break.

    :meth:`evaluate` clips ``t`` to ``[breaks[0], breaks[-1]]``.
    """

    def __init__(
        self,
        breaks: np.ndarray,
        coef: np.ndarray,
        x_knots: np.ndarray,
        v_knots: np.ndarray,
        half: np.ndarray | None = None,
        mid: np.ndarray | None = None,
    ) -> None:
        self.breaks = breaks
        self.x_knots = x_knots
        self.v_knots = v_knots
        # half lengths and midpoints of the pieces (the caller may have them already)
        self._half = 0.5 * np.diff(breaks) if half is None else half
        self._mid = 0.5 * (breaks[1:] + breaks[:-1]) if mid is None else mid
        self._c0_value = coef
        self._lazy: tuple[Any, ...] | None = None
        self._coefs: tuple[np.ndarray, ...] | None = None
        self._rows: list[list[list[float]]] | None = None
        self._lists: tuple[list[float], list[float], list[float]] | None = None

    @classmethod
    def from_nodes(
        cls,
        breaks: np.ndarray,
        acc: list[np.ndarray],
        start: list[tuple[float, float]],
        half: np.ndarray,
        mid: np.ndarray,
    ) -> list[PiecewiseMotion]:
        """The motions whose accelerations interpolate ``acc`` (``(pieces, n)`` arrays at the
        Gauss nodes of :func:`node_times`), each from its ``(x0, v0)``: :func:`fit_pieces` and
        :func:`integrate_pieces`, for several motions at once. The knots are computed now
        (straight from the node values), the coefficients on first use: the planner's
        sweeps only read the knots."""
        n = acc[0].shape[1]
        npieces = len(half)
        if len(acc) == 1:  # one motion: 1-d knots, plain-float start
            a = acc[0][None]
            (x0, v0), shape = start[0], (1, npieces + 1)
        else:
            a = np.array(acc)  # (motions, pieces, n)
            x0, v0 = np.array(start).T[:, :, None]
            shape = (len(acc), npieces + 1)
        w = a @ basis(n).knot_weights  # (motions, pieces, 2)
        dpv, dqx = w[:, :, 0], w[:, :, 1]  # (motions, pieces) each
        # the speed gained on each piece, and the displacement from a standing start
        v_knots = np.empty(shape)
        v_knots[:, :1] = v0
        v_knots[:, 1:] = (half * dpv).cumsum(axis=1) + v0
        x_knots = np.empty(shape)
        x_knots[:, :1] = x0
        x_knots[:, 1:] = (v_knots[:, :-1] * 2.0 * half + half * half * dqx).cumsum(axis=1) + x0
        out = []
        for k in range(len(acc)):
            m = cls(breaks, None, x_knots[k], v_knots[k], half, mid)  # type: ignore[arg-type]
            m._lazy = (a[k], half, x_knots[k], v_knots[k])
            out.append(m)
        return out

    @property
    def _c0(self) -> np.ndarray:
        """Position coefficients, monomials in s (``(pieces, n + 2)``)."""
        if self._c0_value is None:
            assert self._lazy is not None
            acc, half, x_knots, v_knots = self._lazy
            coef = fit_pieces(acc, acc.shape[1])
            p_m1, _, q_m1, _ = (acc @ basis(acc.shape[1]).end_weights).T
            aux = (p_m1, q_m1, half * half)
            self._c0_value = _position_coef(coef, half, x_knots, v_knots, aux)
            self._lazy = None
        return self._c0_value

    @classmethod
    def constant(cls, position: float) -> PiecewiseMotion:
        """An axis at rest at ``position`` [m]."""
        return cls(
            np.array([0.0, 1.0]),
            np.array([[position, 0.0, 0.0, 0.0]]),
            np.array([position, position]),
            np.zeros(2),
        )

    def knot(self, t: float) -> tuple[float, float]:
        """Position and velocity at the break nearest to ``t`` (exact knot values; the
        earlier break on a tie)."""
        if self._lists is None:
            self._lists = (self.breaks.tolist(), self.x_knots.tolist(), self.v_knots.tolist())
        b, xk, vk = self._lists
        i = bisect.bisect_left(b, t)
        if i == len(b) or (i > 0 and abs(b[i - 1] - t) <= abs(b[i] - t)):
            i -= 1
        return xk[i], vk[i]

    def position(self, t: float) -> float:
        """:meth:`evaluate`'s position at one time ``t`` (plain floats, the same arithmetic)."""
        b = self.breaks
        t = min(max(t, float(b[0])), float(b[-1]))
        i = min(max(int(np.searchsorted(b, t, side="right")) - 1, 0), len(self._half) - 1)
        half = float(self._half[i])
        s = (t - float(self._mid[i])) / half
        row = self._c0[i].tolist()
        out: float = row[-1]
        for c in reversed(row[:-1]):
            out = out * s + c
        return out

    def at(self, t: float) -> tuple[float, float, float, float]:
        """``(x, v, a, jerk)`` at one time ``t`` (plain floats; fast path for one sample)."""
        if self._rows is None:
            self.evaluate(np.zeros(1))
            self._blist = self.breaks.tolist()
            self._rows = [
                [c.tolist() for c in cs]
                for cs in zip(*cast("tuple[np.ndarray, ...]", self._coefs), strict=True)
            ]
        b = self._blist
        t = min(max(t, b[0]), b[-1])
        i = min(max(bisect.bisect_right(b, t) - 1, 0), len(b) - 2)
        half = 0.5 * (b[i + 1] - b[i])
        s = (t - 0.5 * (b[i + 1] + b[i])) / half
        out = []
        scale = 1.0
        for row in self._rows[i]:
            acc = 0.0
            for c in reversed(row):
                acc = acc * s + c
            out.append(acc * scale)
            scale /= half
        return out[0], out[1], out[2], out[3]

    def piece_positions(self, i: int, num: int) -> np.ndarray:
        """``positions(np.linspace(breaks[i], breaks[i + 1], num))``, the same values, with
        the piece's coefficients as plain floats (the end point belongs to the next piece)."""
        b0, b1 = float(self.breaks[i]), float(self.breaks[i + 1])
        t = np.linspace(b0, b1, num)
        if not t[-2] < b1:  # a piece too short to hold the samples: the general path
            return self.positions(t)
        s = (t[:-1] - float(self._mid[i])) / float(self._half[i])
        row = self._c0[i].tolist()
        out = row[-1] * s + row[-2]
        for c in reversed(row[:-2]):
            out = out * s + c
        return np.append(out, self.position(b1))

    def positions(self, t: np.ndarray) -> np.ndarray:
        """Position of :meth:`evaluate` only (the same arithmetic, less work)."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self.breaks[0], self.breaks[-1])
        i = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self._half) - 1)
        return _horner(self._c0[i], (t - self._mid[i]) / self._half[i])

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(x, v, a, jerk)`` at times ``t`` (clipped to the span)."""
        if self._coefs is None:
            c1 = _deriv(self._c0)
            c2 = _deriv(c1)
            self._coefs = (self._c0, c1, c2, _deriv(c2))
        t = np.atleast_1d(np.asarray(t, dtype=float))
        t = np.clip(t, self.breaks[0], self.breaks[-1])
        i = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self._half) - 1)
        half = self._half[i]
        s = (t - self._mid[i]) / half
        out = []
        scale = np.ones_like(s)
        for c in self._coefs:
            out.append(_horner(c[i], s) * scale)
            scale = scale / half
        return out[0], out[1], out[2], out[3]
