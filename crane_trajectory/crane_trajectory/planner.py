"""The planner: whole sway-free moves over the paper 001 laws (Ruckig's ``Ruckig`` class).

The public API is exported from :mod:`crane_trajectory` (``from crane_trajectory import
MoveInput, Planner, Result``); :class:`Planner` says how a move is planned.
"""

from __future__ import annotations

import bisect
import math
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from crane_trajectory import exact
from crane_trajectory._axis import (
    _Axis,
    _cubic_taylor,
    _RopeNodes,
)
from crane_trajectory.duration_curve import short_curves
from crane_trajectory.inputs import (
    MoveInput,
)
from crane_trajectory.profiles import plan_hoist
from crane_trajectory.result import Calculation, Result
from crane_trajectory.trajectory import (
    AxisPlan,
    SpeedChange,
    Trajectory,
)

if TYPE_CHECKING:
    from crane_trajectory.speed_change import SpeedChangeDesigner

__all__ = ["Planner"]


class _Infeasible(Exception):
    def __init__(self, result: Result, reason: str) -> None:
        super().__init__(reason)
        self.result = result
        self.reason = reason


class Planner:
    r"""Plans sway-free moves (Ruckig's ``Ruckig`` class, offline form).

    Infeasible inputs give an error :class:`~crane_trajectory.Result` with
    ``calculate(inp).reason``; the planner never raises from inside (a malformed
    :class:`~crane_trajectory.MoveInput` raises ``ValueError`` when it is built).
    :class:`~crane_trajectory.OnlineTrajectory` runs the same plan cycle by cycle.

    What a sample holds (:class:`~crane_trajectory.Sample`, contract signs of
    docs/design.md §4): per axis the suspension point's position, velocity, acceleration
    and jerk, the predicted sway angle and rate, and the drive force of the nominal plant
    (the force the drive will see; friction and wind are not in it); the rope length, rate
    and acceleration. A speed-controlled drive takes velocity with acceleration as
    feed-forward; a winch with a first-order lag ``tau`` follows the planned rope exactly
    when commanded ``rope_rate + tau * rope_accel`` (keep the
    :class:`~crane_trajectory.HoistLimits` a little inside the winch's own so that command
    is never clipped).

    Parameters
    ----------
    nodes
        Gauss-Legendre nodes per piece for the exact integration.
    max_iterations
        Exact fixed-point sweeps per design.
    tolerance
        Speed [m/s] and position [m] accuracy of the exact plan.

    Notes
    -----
    How a move is planned:

    1. Hoist: a jerk-limited, time-optimal rope profile :math:`\ell(t)` to the target length
       (:func:`~crane_trajectory.profiles.plan_hoist`), starting at t = 0.
    2. Each travel axis (trolley x with :math:`m_1 = M`; gantry y with
       :math:`m_1 = M + M_g`) is at most two speed changes around a cruise
       (:mod:`crane_trajectory.profiles`). The laws are designed for the *longest rope* of the
       move and, for the hold, for the largest rope acceleration (:math:`-m_2\ddot\ell\varphi`
       in the force), so one design covers the whole hoist. Short moves never cruise.
    3. Two axes are either each at their own limits or *synchronized*: the faster one's
       cruise speed is lowered until both arrive together.
    4. Exactness: the suspension-point accelerations are the nonlinear inverse of the planned
       angles (:mod:`crane_trajectory.exact`, including the hoist and the coupling of the two
       sway planes), integrated exactly. A few fixed-point sweeps adjust the designed speed
       changes (hold or peak) so every change ends exactly at its speed, and the cruise time
       (or, with no cruise, the peak speed) so the axis stops exactly on the target.
    5. The drive forces of the plan are checked against :math:`F_{max}` (sign constant in each
       change), :math:`F'_{max}`, :math:`a_{max}` and :math:`j_{max}`; a violation by the
       nonlinear or hoist terms tightens the design (inflates the shape :math:`\lambda` for the
       transitions, lowers the hold angle, lowers the rate) and re-plans. The first design
       already carries margins of a few :math:`\varphi^2` (and a bound of the hoist terms), so a
       second round is rare.

    Lower bounds in :meth:`Trajectory.report`: per change the impulse bound and the sway-free
    bound of :mod:`crane_trajectory.bounds`; per move the rigid-load time-optimal move under the
    same speed, force and acceleration limits, and the same accelerate-cruise-brake move built
    from sway-free-bound changes (a reference, not a proof: the true time-optimal sway-free
    move may be structured differently).

    Robust option (``robust="zv"`` / ``"zvd"``): every designed angle law is convolved with a
    ZV (ZVD) impulse pair (triple) tuned to the half period :math:`\pi\sqrt{L/g}` of the pendulum
    under a speed-controlled suspension point, at the rope length at the start of the change.
    The angle still returns exactly to zero for the design rope, the force stays a convex
    combination (limits and sign kept), the speed change is unchanged, and the residual for a
    wrong rope length gains a factor :math:`|\cos(\pi\omega/(2\omega_d))|` (ZV). Each change
    lasts one half period :math:`\tau` longer (ZVD: :math:`2\tau`) but also covers
    :math:`\tau(v_a+v_b)/2` more, so a move with a cruise costs :math:`\tau` in all (ZVD
    :math:`2\tau`).

    Examples
    --------
    >>> from crane_trajectory import AxisState, MoveInput, Planner, Result
    >>> inp = MoveInput(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0)
    >>> result, traj = Planner().calculate(inp)
    >>> result is Result.Finished
    True
    >>> s = traj.at_time(traj.duration)
    >>> round(s.trolley.position, 6), round(abs(s.trolley.velocity), 6)
    (35.0, 0.0)
    """

    def __init__(self, nodes: int = 10, max_iterations: int = 20, tolerance: float = 1e-9) -> None:
        self.nodes = nodes
        self.max_iterations = max_iterations
        self.tolerance = tolerance

    def calculate(self, inp: MoveInput) -> Calculation:
        """Plan the move; never raises (errors come back as a :class:`Result`)."""
        try:
            return Calculation(Result.Finished, self._calculate(inp))
        except _Infeasible as exc:
            return Calculation(exc.result, None, exc.reason)
        except Exception as exc:  # reported, by contract never raised
            return Calculation(Result.ErrorNumerical, None, f"{type(exc).__name__}: {exc}")

    # -- checks ------------------------------------------------------------------------

    @staticmethod
    def _check(inp: MoveInput) -> None:
        hl = inp.hoist_limits
        for name, st, lim, tgt in (
            ("trolley", inp.trolley, inp.trolley_limits, inp.trolley_target),
            ("gantry", inp.gantry, inp.gantry_limits, inp.gantry_target),
        ):
            if abs(st.velocity) > lim.max_velocity * (1 + 1e-9):
                raise _Infeasible(
                    Result.ErrorInvalidInput,
                    f"{name} start velocity {st.velocity!r} m/s exceeds the limit "
                    f"{lim.max_velocity!r} m/s",
                )
            if not lim.min_position <= st.position <= lim.max_position:
                raise _Infeasible(
                    Result.ErrorStartOutsideLimits,
                    f"{name} start position {st.position!r} m is outside "
                    f"[{lim.min_position!r}, {lim.max_position!r}] m",
                )
            if tgt is not None and not lim.min_position <= tgt <= lim.max_position:
                raise _Infeasible(
                    Result.ErrorTargetOutsideLimits,
                    f"{name} target {tgt!r} m is outside "
                    f"[{lim.min_position!r}, {lim.max_position!r}] m",
                )
        if not hl.min_length <= inp.rope_length <= hl.max_length:
            raise _Infeasible(
                Result.ErrorStartOutsideLimits,
                f"rope length {inp.rope_length!r} m is outside "
                f"[{hl.min_length!r}, {hl.max_length!r}] m",
            )
        if abs(inp.rope_rate) > hl.max_rate * (1 + 1e-9):
            raise _Infeasible(
                Result.ErrorInvalidInput,
                f"rope rate {inp.rope_rate!r} m/s exceeds the limit {hl.max_rate!r} m/s",
            )
        if inp.rope_target is not None and not hl.min_length <= inp.rope_target <= hl.max_length:
            raise _Infeasible(
                Result.ErrorTargetOutsideLimits,
                f"rope target {inp.rope_target!r} m is outside "
                f"[{hl.min_length!r}, {hl.max_length!r}] m",
            )

    # -- the work ----------------------------------------------------------------------

    def _calculate(self, inp: MoveInput) -> Trajectory:
        self._check(inp)
        hl = inp.hoist_limits
        rope_target = inp.rope_target
        if rope_target is None and inp.rope_rate == 0.0:
            rope_target = inp.rope_length
        hoist = plan_hoist(
            inp.rope_length, inp.rope_rate, rope_target, hl.max_rate, hl.max_accel, hl.max_jerk
        )
        l_lo, l_hi, v_hi, a_hi = hoist.envelope()
        j_hi = float(np.abs(hoist.jerk).max()) if len(hoist.starts) else 0.0
        if l_lo < hl.min_length - 1e-9 or l_hi > hl.max_length + 1e-9:
            raise _Infeasible(
                Result.ErrorTrajectoryOutsideLimits,
                f"the rope would run to [{l_lo:.3f}, {l_hi:.3f}] m, outside "
                f"[{hl.min_length!r}, {hl.max_length!r}] m",
            )
        cr = inp.crane
        axes = {
            "trolley": _Axis(
                "trolley",
                inp.trolley,
                inp.trolley_target,
                inp.trolley_limits,
                cr.axis_mass("trolley"),
                inp,
                l_hi,
                v_hi,
                a_hi,
                j_hi,
            ),
            "gantry": _Axis(
                "gantry",
                inp.gantry,
                inp.gantry_target,
                inp.gantry_limits,
                cr.axis_mass("gantry"),
                inp,
                l_hi,
                v_hi,
                a_hi,
                j_hi,
            ),
        }
        notes: dict[str, Any] = {"verification_rounds": 0}
        total_iter = 0
        rope_nodes = _RopeNodes(hoist)
        for _round in range(6):
            notes["verification_rounds"] = _round + 1
            for ax in axes.values():
                if ax.moving:
                    ax.setup()
            # the duration curves of both axes in one pass (choose() needs them)
            curves = [ax.designer for ax in axes.values() if ax.moving and ax.designer]
            if len(curves) > 1:
                short_curves([d for d in curves if d.needs_curve])
            totals = {n: ax.choose() for n, ax in axes.items()}
            if inp.synchronize:
                moving = [n for n, ax in axes.items() if ax.moving and ax.target is not None]
                if len(moving) > 1:
                    t_sync = max(totals[n] for n in moving)
                    for n in moving:
                        if totals[n] < t_sync - 1e-9:
                            axes[n].stretch(t_sync)
            for ax in axes.values():
                if ax.moving:
                    ax.set_taps(hoist)
                    if _round == 0 and rope_nodes.moving:
                        ax.hoist_guess(rope_nodes)
            motions, iters = self._exact_loop(axes, rope_nodes, inp)
            total_iter += iters
            ok = self._verify(axes, motions, inp)
            if ok:
                break
        else:
            raise _Infeasible(
                Result.ErrorLimitsNotMet,
                f"no design met the force, rate and acceleration limits after 6 rounds ({notes})",
            )
        plans = {}
        for n, ax in axes.items():
            if ax.target is not None:
                end_pos = ax.target
            elif ax.changes:  # a stop: wherever the motion ends
                end_pos = motions[n].position(ax.end_time)
            else:
                end_pos = ax.start.position
            plans[n] = AxisPlan(
                n, ax.start, ax.target, ax.changes, ax.end_time, end_pos, ax.m1, ax.limits
            )
            lim = ax.limits
            if ax.changes:
                lo, hi = self._span(motions[n], ax.end_time)
                if lo < lim.min_position - 1e-6 or hi > lim.max_position + 1e-6:
                    raise _Infeasible(
                        Result.ErrorTrajectoryOutsideLimits,
                        f"the {n} would travel over [{lo:.3f}, {hi:.3f}] m, "
                        f"outside [{lim.min_position!r}, {lim.max_position!r}] "
                        "m (it cannot stop in time)",
                    )
        notes["margins"] = {n: dict(vars(ax.margins)) for n, ax in axes.items()}
        return Trajectory(inp, plans, hoist, motions, total_iter, notes)

    @staticmethod
    def _span(motion: exact.PiecewiseMotion, t_end: float) -> tuple[float, float]:
        """Extremes of the position: the knots, and where the speed changes sign.

        A speed within 1e-12 m/s of zero at a knot (an axis come to rest, to rounding) is
        no sign change: the position cannot pass the knot by more than ~1e-12 m there.
        """
        lo, hi = float(motion.x_knots.min()), float(motion.x_knots.max())
        vk = motion.v_knots
        flips = (vk[:-1] * vk[1:] < 0.0) & (np.minimum(np.abs(vk[:-1]), np.abs(vk[1:])) > 1e-12)
        for i in np.nonzero(flips)[0].tolist():
            x = motion.piece_positions(i, 33)
            lo, hi = min(lo, float(x.min())), max(hi, float(x.max()))
        return lo, hi

    @staticmethod
    def _breaks(axes: dict[str, _Axis], rope_breaks: list[float]) -> np.ndarray:
        """Sorted piece boundaries of every law and the hoist (closer than 1 ns: merged)."""
        pts = [0.0, *rope_breaks]
        for ax in axes.values():
            for ch in ax.changes:
                pts += ch.break_list()
        pts.sort()
        if len(pts) < 2 or pts[-1] <= 1e-9:
            return np.array([0.0, 1.0])
        b = np.array(pts)
        keep = np.empty(len(b), dtype=bool)
        keep[0] = True
        np.greater(b[1:] - b[:-1], 1e-9, out=keep[1:])
        return b[keep]

    def _evaluate_nodes(
        self,
        axes: dict[str, _Axis],
        rope_nodes: _RopeNodes,
        b: np.ndarray,
        mid: np.ndarray,
        half: np.ndarray,
        inp: MoveInput,
    ) -> dict[str, Any]:
        """Angles, rope and exact accelerations at the nodes of the pieces between the
        breaks ``b`` (``(pieces, nodes)`` arrays).

        An axis at rest has the angles ``(0.0, 0.0, 0.0)`` and acceleration ``0.0`` (plain
        floats); a still rope has a float length and zero rate and acceleration.
        """
        n = self.nodes
        ang: dict[str, Any] = {}
        # every piecewise cubic (rope, angle layers) is evaluated in one pass
        cubic: list[tuple[str, int]] = []  # (name, number of layers)
        layers: list[tuple[list[float], ...]] = []
        if rope_nodes.moving:
            cubic.append(("rope", 1))
            layers.append(rope_nodes.layer)
        for name, ax in axes.items():
            if not ax.changes:
                ang[name] = (0.0, 0.0, 0.0)
                continue
            got = ax.angle_layers()
            if got is None:  # not piecewise cubic (harmonic law)
                ang[name] = self._angle_nodes(ax, b)
            else:
                cubic.append((name, len(got)))
                layers += got
        if layers:
            per_layer = _cubic_taylor(layers, mid)
            taylor = []
            first = 0
            for _, size in cubic:
                part = per_layer[:, first]
                for i in range(first + 1, first + size):  # robust taps: sum the layers
                    part = part + per_layer[:, i]
                taylor.append(part)
                first += size
            for (name, _), (x, v, acc) in zip(
                cubic, exact.cubic_nodes(taylor, half, n), strict=True
            ):
                ang[name] = (x, v, acc)
        rope, rope_rate, rope_acc = ang.pop("rope", (rope_nodes.length, 0.0, 0.0))
        a, bb = ang["trolley"], ang["gantry"]
        g = inp.crane.gravity
        out: dict[str, Any] = {
            "alpha": a,
            "beta": bb,
            "rope": rope,
            "rope_rate": rope_rate,
            "rope_acc": rope_acc,
            "trolley": 0.0,
            "gantry": 0.0,
        }
        moving = [name for name in ("trolley", "gantry") if axes[name].changes]
        if len(moving) == 2:
            trig = (np.sin(a[0]), np.cos(a[0]), np.sin(bb[0]), np.cos(bb[0]))
            out["trolley"], out["gantry"] = exact.suspension_accelerations(
                a[0], a[1], a[2], bb[0], bb[1], bb[2], rope, rope_rate, g, trig=trig
            )
            out["trig"] = trig
        elif moving:  # one sway plane: the planar inverse, cheaper
            p = a if moving[0] == "trolley" else bb
            s, c = np.sin(p[0]), np.cos(p[0])
            if rope_nodes.moving:
                acc = -(g * s + 2.0 * rope_rate * p[1] + rope * p[2]) / c
            else:  # the rope-rate term is exactly zero
                acc = -(g * s + rope * p[2]) / c
            out[moving[0]] = acc
            out["planar"] = (s, c)
        return out

    def _angle_nodes(self, ax: _Axis, b: np.ndarray) -> tuple[np.ndarray, ...]:
        """Cardan angle and derivatives at the nodes, change by change (any law)."""
        tn = exact.node_times(b, self.nodes)
        t = tn.ravel()
        acc = [np.zeros_like(t) for _ in range(3)]
        for ch in ax.changes:
            i0, i1 = np.searchsorted(t, (ch.start, ch.end))
            if i1 <= i0:
                continue
            p = ch.phi(t[i0:i1])
            for k in range(3):
                acc[k][i0:i1] -= p[k]  # Cardan angle = -phi
        return tuple(v.reshape(tn.shape) for v in acc)

    def _exact_loop(
        self, axes: dict[str, _Axis], rope_nodes: _RopeNodes, inp: MoveInput
    ) -> tuple[dict[str, exact.PiecewiseMotion], int]:
        motions: dict[str, exact.PiecewiseMotion] = {}
        it = 0
        for it in range(1, self.max_iterations + 1):
            for ax in axes.values():
                ax.assemble()
            motions = self._build(axes, rope_nodes, inp)
            if rope_nodes.moving:
                self._fall_rates(axes)
            err = max(ax.correct(motions[n], self.tolerance) for n, ax in axes.items())
            if err < self.tolerance:
                return motions, it
        raise _Infeasible(
            Result.ErrorNumerical,
            f"the exact plan did not converge in {self.max_iterations} sweeps",
        )

    def _fall_rates(self, axes: dict[str, _Axis]) -> None:
        r"""For every change with a hold, how its speed gain moves when its fall starts later
        [m/s^2], from the last sweep's nodes (hoisting only: with a still rope it is zero).

        Delaying the fall by :math:`h` shifts the angles but not the rope, so with
        :math:`\ddot x = -(g\sin\alpha + 2\dot\ell\dot\alpha + \ell\ddot\alpha)/\cos\alpha`
        (one sway plane; the other plane's coupling is left out of this slope)

        .. math::

            \frac{d}{dh}\int_{fall}\ddot x\,dt = -\int_{fall}
                \frac{\dot\ell\ddot\alpha + 2\ddot\ell\dot\alpha}{\cos\alpha}\,dt .
        """
        vals = self._last
        mid = vals["mid"].tolist()
        half = vals["half"]
        rate, acc = vals["rope_rate"], vals["rope_acc"]
        weights = exact.basis(self.nodes).knot_weights[:, 0]  # node values -> integral in s
        for name, key in (("trolley", "alpha"), ("gantry", "beta")):
            ax = axes[name]
            holds = [(k, ch) for k, ch in zip(ax._kidx, ax.changes, strict=True) if ch.design.hold]
            if not holds:
                continue
            ang, ang_d, ang_dd = vals[key]
            f = (rate * ang_dd + 2.0 * acc * ang_d) / np.cos(ang)
            for idx, ch in holds:
                fall = ch.start + ch.design.shape.duration + ch.design.hold
                i0, i1 = bisect.bisect_right(mid, fall), bisect.bisect_left(mid, ch.end)
                ax.fall_rate[idx] = -float(((f[i0:i1] @ weights) * half[i0:i1]).sum())

    def _build(
        self, axes: dict[str, _Axis], rope_nodes: _RopeNodes, inp: MoveInput
    ) -> dict[str, exact.PiecewiseMotion]:
        b = self._breaks(axes, rope_nodes.breaks)
        # the pieces' midpoints and half lengths, shared by the node evaluation, the
        # integration and the motions
        mid = 0.5 * (b[1:] + b[:-1])
        half = 0.5 * (b[1:] - b[:-1])
        vals = self._evaluate_nodes(axes, rope_nodes, b, mid, half, inp)
        vals["mid"], vals["half"] = mid, half
        out = {n: ax.rest_motion for n, ax in axes.items() if not ax.changes}
        moving = [n for n, ax in axes.items() if ax.changes]
        if moving:
            got = exact.PiecewiseMotion.from_nodes(
                b,
                [vals[n] for n in moving],
                [(axes[n].start.position, axes[n].start.velocity) for n in moving],
                half,
                mid,
            )
            out.update(zip(moving, got, strict=True))
        self._last = vals
        return {n: out[n] for n in axes}

    def _forces(
        self, axes: dict[str, _Axis], vals: dict[str, Any], inp: MoveInput
    ) -> dict[str, Any]:
        """Exact drive forces at the nodes of the last sweep, per moving axis."""
        cr = inp.crane
        m = cr.payload_mass
        a, bb = vals["alpha"], vals["beta"]
        rope, rope_rate, rope_acc = vals["rope"], vals["rope_rate"], vals["rope_acc"]
        if not (axes["trolley"].changes or axes["gantry"].changes):
            return {}
        if "planar" not in vals:
            fx, fy = exact.drive_forces(
                a[0],
                a[1],
                a[2],
                bb[0],
                bb[1],
                bb[2],
                rope,
                rope_rate,
                rope_acc,
                vals["trolley"],
                vals["gantry"],
                cr.trolley_mass,
                cr.gantry_mass,
                m,
                trig=vals["trig"],
            )
            return {"trolley": fx, "gantry": fy}
        # one sway plane: exact.drive_forces with the other angle zero, its zero terms
        # dropped (the same arithmetic otherwise)
        s, c = vals["planar"]
        if axes["trolley"].changes:
            ad = a[1]
            load = rope * (c * a[2] - s * ad**2)
            if not isinstance(rope_rate, float):
                load = rope_acc * s + 2.0 * rope_rate * (c * ad) + load
            return {"trolley": (cr.trolley_mass + m) * vals["trolley"] + m * load}
        bd = bb[1]
        load = rope * (c * bb[2] - s * bd**2)
        if not isinstance(rope_rate, float):
            load = rope_acc * s + 2.0 * rope_rate * c * bd + load
        return {"gantry": (cr.trolley_mass + cr.gantry_mass + m) * vals["gantry"] + m * load}

    def _verify(
        self,
        axes: dict[str, _Axis],
        motions: dict[str, exact.PiecewiseMotion],
        inp: MoveInput,
    ) -> bool:
        """Check the exact forces and accelerations; tighten margins on a violation.

        The fitted polynomials are sampled at 17 points per piece; every check is a max or
        min over the pieces of one change (or of its hold, or its transitions), so the
        per-piece extremes are taken once (for both axes together) and each change reduces
        contiguous runs of them.
        """
        vals = self._last
        forces = self._forces(axes, vals, inp)
        if not forces:
            return True
        names = list(forces)
        n = self.nodes
        value, slope = _sample_basis(n)
        half = vals["half"]
        mid = vals["mid"].tolist()
        jerk_law = inp.law == "jerk_limited"
        f_hi, f_lo, f_rate = _piece_extremes(
            [forces[k] for k in names], value, slope, half, True, jerk_law
        )
        # the acceleration (and jerk) limits of the suspension point, where finite
        acc_ext: dict[str, tuple[list[float], list[float]]] = {}
        needs = [
            k
            for k in names
            if math.isfinite(axes[k].limits.max_acceleration)
            or (math.isfinite(axes[k].limits.max_jerk) and jerk_law)
        ]
        if needs:
            a_abs, _, j_abs = _piece_extremes(
                [vals[k] for k in needs], value, slope, half, False, jerk_law
            )
            for i, k in enumerate(needs):
                acc_ext[k] = (a_abs[i], j_abs[i] if j_abs else [])
        ok = True
        for ia, name in enumerate(names):
            ax = axes[name]
            lim = ax.limits
            mg = ax.margins
            check_acc = math.isfinite(lim.max_acceleration)
            check_jerk = math.isfinite(lim.max_jerk) and jerk_law
            for ch in ax.changes:
                # pieces with their midpoint inside the change, and inside its hold
                i0, i1 = bisect.bisect_right(mid, ch.start), bisect.bisect_left(mid, ch.end)
                if i1 <= i0:
                    continue
                lo, hi = self._hold_window(ch)
                h0 = max(bisect.bisect_right(mid, lo), i0)
                h1 = min(bisect.bisect_left(mid, hi), i1)
                hold = h1 > h0
                # sign * force: max and min from the piece extremes (sign is +-1, exact)
                if ch.sign > 0.0:
                    top, bot = f_hi[ia], f_lo[ia]
                    over = max(top[i0:i1])
                    neg = -min(bot[i0:i1])
                    trans = top[i0:h0] + top[h1:i1] if hold else top[i0:i1]
                    trans_over = max(trans) if trans else 0.0
                    hold_over = max(top[h0:h1]) if hold else 0.0
                else:
                    top, bot = f_lo[ia], f_hi[ia]
                    over = -min(top[i0:i1])
                    neg = max(bot[i0:i1])
                    trans = top[i0:h0] + top[h1:i1] if hold else top[i0:i1]
                    trans_over = -min(trans) if trans else 0.0
                    hold_over = -min(top[h0:h1]) if hold else 0.0
                over /= lim.max_force
                neg /= lim.max_force
                trans_over /= lim.max_force
                if neg > 1e-9 or (trans and trans_over > 1 + 1e-9):
                    ok = False
                    worst = max(neg, trans_over - 1.0 if trans else 0.0)
                    # inflating lambda by d moves the touch points by about
                    # F_peak d / lambda: scale by this change's own peak force
                    own = max(over, 1e-6)
                    mg.lam_extra += cast("SpeedChangeDesigner", ax.designer).lam_shape * (
                        3.0 * worst / own + 1e-6
                    )
                if hold and hold_over / lim.max_force > 1 + 1e-9:
                    ok = False
                    mg.force_scale *= (1 - 1e-7) / over
                if jerk_law:
                    rate = max(f_rate[ia][i0:i1]) / lim.max_force_rate
                    if rate > 1 + 1e-7:
                        ok = False
                        # overshoot the correction: part of the rate does not scale with it
                        mg.rate_scale /= 1.0 + 1.5 * (rate - 1.0) + 1e-4
                if check_acc:
                    acc_abs = acc_ext[name][0]
                    acc_r = max(acc_abs[i0:i1]) / lim.max_acceleration
                    if acc_r > 1 + 1e-9:
                        ok = False
                        if hold and max(acc_abs[h0:h1]) / lim.max_acceleration > 1 + 1e-9:
                            mg.accel_scale *= (1 - 1e-7) / acc_r
                        else:
                            mg.lam_extra += cast("SpeedChangeDesigner", ax.designer).lam_shape * (
                                3.0 * (acc_r - 1) + 1e-6
                            )
                if check_jerk:
                    jr = max(acc_ext[name][1][i0:i1]) / lim.max_jerk
                    if jr > 1 + 1e-7:
                        ok = False
                        mg.jerk_scale /= 1.0 + 1.5 * (jr - 1.0) + 1e-4
        return ok

    @staticmethod
    def _hold_window(ch: SpeedChange) -> tuple[float, float]:
        """Open time interval inside the hold of every tap (the angle is constant there)."""
        d = ch.design
        lo = ch.start + ch.taps[-1][1] + d.shape.duration
        hi = ch.start + d.shape.duration + d.hold
        return lo, hi


def _piece_extremes(
    node_values: list[np.ndarray],
    value: np.ndarray,
    slope: np.ndarray,
    half: np.ndarray,
    signed: bool,
    rate: bool,
) -> tuple[list[list[float]], list[list[float]], list[list[float]]]:
    """Per axis and piece, over the 17 samples of :func:`_sample_basis`: the max and min
    (``signed``; else max |.| and ``[]``), and the max |d/dt| (``rate``; else ``[]``)."""
    v = np.array(node_values)  # (axes, pieces, nodes)
    s = v @ value  # (axes, pieces, 17)
    if signed:
        hi, lo = s.max(axis=2).tolist(), s.min(axis=2).tolist()
    else:
        hi, lo = np.abs(s).max(axis=2).tolist(), []
    # max |x / h| = max |x| / h (h > 0: the division is monotone, the same value)
    d = (np.abs(v @ slope).max(axis=2) / half).tolist() if rate else []
    return hi, lo, d


_SAMPLE_BASES: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _sample_basis(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(n, 17)`` matrices from the node values of a piece to its fitted polynomial (and its
    s-derivative) at 17 points of [-1, 1] (cached)."""
    got = _SAMPLE_BASES.get(n)
    if got is None:
        s_eval = np.linspace(-1.0, 1.0, 17)
        vander = np.vander(s_eval, n, increasing=True)  # (17, n)
        dvander = np.zeros_like(vander)
        dvander[:, 1:] = vander[:, :-1] * np.arange(1, n)[None, :]
        fit = exact.basis(n).inv_vander_t
        got = (fit @ vander.T, fit @ dvander.T)
        _SAMPLE_BASES[n] = got
    return got
