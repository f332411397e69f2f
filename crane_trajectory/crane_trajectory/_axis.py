"""One travel axis while a move is planned (private to :mod:`crane_trajectory.planner`)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from crane_trajectory import exact
from crane_trajectory.inputs import AxisLimits, AxisState, MoveInput
from crane_trajectory.laws import (
    Channel,
    JerkLimitedShape,
    acceleration_channel,
    force_channel,
)
from crane_trajectory.profiles import HoistProfile, choose_cruise, stretch_cruise
from crane_trajectory.speed_change import SpeedChangeDesign, SpeedChangeDesigner
from crane_trajectory.trajectory import (
    SpeedChange,
    _taps,
)

# sample points of _Axis.hoist_guess, as fractions of a change
_GUESS_SAMPLES = np.linspace(0.0, 1.0, 33)


@functools.lru_cache(maxsize=128)
def _designer(
    channels: tuple[Channel, ...], gravity: float, law: str, lam: float, peak: float
) -> SpeedChangeDesigner:
    """Designers are pure functions of their inputs: re-planning the same crane and rope
    (an online re-plan, a new target) reuses the full-peak shape and the duration curve."""
    return SpeedChangeDesigner(channels, gravity, law, lam, peak)


@dataclass
class _Margins:
    """Design tightening used by the verification loop (per axis)."""

    force_scale: float = 1.0  # hold force limit multiplier
    rate_scale: float = 1.0
    accel_scale: float = 1.0
    jerk_scale: float = 1.0
    lam_extra: float = 0.0  # [s^2] added to the shape lambda


class _Axis:
    """Working state of one travel axis during planning."""

    def __init__(
        self,
        name: str,
        start: AxisState,
        target: float | None,
        limits: AxisLimits,
        m1: float,
        inp: MoveInput,
        rope_hi: float,
        rope_rate_hi: float,
        rope_acc_hi: float,
        rope_jerk_hi: float,
    ) -> None:
        self.name = name
        self.start = start
        self.target = target
        self.limits = limits
        self.m1 = m1
        self.inp = inp
        self.rope_hi = rope_hi
        self.rope_rate_hi = rope_rate_hi
        self.rope_acc_hi = rope_acc_hi
        self.rope_jerk_hi = rope_jerk_hi
        self._hoist_primed = False
        self.margins = _Margins()
        self._margins_primed = False
        self.designer: SpeedChangeDesigner | None = None
        self.vel = 0.0  # cruise speed V
        self.cruise = 0.0  # cruise time
        self.cruise_mode = False
        self.kappa = [1.0, 1.0]
        self.taps: list[tuple[tuple[float, float], ...]] = [((1.0, 0.0),), ((1.0, 0.0),)]
        self.changes: tuple[SpeedChange, ...] = ()
        self._kidx: list[int] = []
        self._cache: dict[tuple[int, float], SpeedChangeDesign] = {}
        self.moving = not (target is None and start.velocity == 0.0) and not (
            target is not None and abs(target - start.position) < 1e-12 and start.velocity == 0.0
        )

    # -- design ------------------------------------------------------------------------

    def setup(self) -> None:
        cr = self.inp.crane
        g = cr.gravity
        m2 = cr.payload_mass
        lim = self.limits
        mg = self.margins
        fch = force_channel(
            self.m1,
            m2,
            self.rope_hi,
            g,
            lim.max_force * mg.force_scale,
            lim.max_force_rate * mg.rate_scale,
        )
        chans: list[Channel] = [fch]
        # hold: (m1+m2) g tan(phi) - m2 l_ddot sin(phi) <= F  <=  tan(phi)(Mg + m2 a_l) <= F
        peak = math.atan(fch.peak / (fch.gain + m2 * self.rope_acc_hi))
        if math.isfinite(lim.max_acceleration):
            ach = acceleration_channel(
                self.rope_hi, g, lim.max_acceleration * mg.accel_scale, lim.max_jerk * mg.jerk_scale
            )
            chans.append(ach)
            peak = min(peak, math.atan(ach.peak / g))
        lam = max(c.lam for c in chans) + mg.lam_extra
        if not self._margins_primed:
            # The nonlinear terms raise the force rate by up to ~2 phi^2 (phi <= 0.1 rad):
            # start with that margin so the verification rarely needs a second round.
            # The force touches 0 and F_max inside each transition by design; the same terms
            # move those touch points by a few phi^2: inflate the shape lambda by 3 phi^2.
            self._margins_primed = True
            mg.rate_scale = mg.jerk_scale = 1.0 / (1.0 + 3.0 * peak * peak)
            mg.lam_extra = 3.0 * peak * peak * max(c.lam for c in chans)
            return self.setup()
        self.designer = _designer(tuple(chans), g, self.inp.law, lam, peak)
        if not self._hoist_primed and self.rope_rate_hi > 0.0 and self.inp.law == "jerk_limited":
            # Hoisting adds 3 m1 dl phi_dd + (2 m1 - m2) ddl phi_d - m2 dddl phi to the force
            # rate (linearized): bound it on the full-peak shape and start with that margin.
            self._hoist_primed = True
            sh = cast(JerkLimitedShape, self.designer.full)
            j = peak * sh.jerk
            extra = (
                3.0 * self.m1 * self.rope_rate_hi * j * sh.t11
                + abs(2.0 * self.m1 - m2) * self.rope_acc_hi * j * (sh.t11**2 + sh.t11 * sh.t12)
                + m2 * self.rope_jerk_hi * peak
            )
            mg.rate_scale /= 1.0 + extra / lim.max_force_rate
            return self.setup()
        self._cache = {}
        self._secant: dict[int, tuple[float, float]] = {}  # idx -> (kappa, got / want)
        self.fall_rate: dict[int, float] = {}  # idx -> d(gain)/d(fall delay) [m/s^2]
        if self.kappa == [1.0, 1.0] and peak > 0.0:
            # first guess of the nonlinear gain: the hold accelerates at g tan(phi)
            self.kappa = [peak / math.tan(peak)] * 2

    def duration_fn(self) -> Any:
        """Vectorized speed-change duration [s] of ``|dv|`` (robust taps included)."""
        des = self.designer
        assert des is not None
        extra = self._tap_delay()
        if extra == 0.0:  # designer durations are already 0 at dv == 0
            return des.duration

        def dur(dv: np.ndarray) -> np.ndarray:
            d = des.duration(dv)
            return np.where(np.asarray(dv) == 0.0, 0.0, d + extra)

        return dur

    def duration_at(self, dv: float) -> float:
        """:meth:`duration_fn` at one ``|dv|`` (plain floats, the same value)."""
        if dv == 0.0:
            return 0.0
        assert self.designer is not None
        return self.designer.duration_at(dv) + self._tap_delay()

    def _tap_delay(self) -> float:
        return self._last_tap

    @functools.cached_property
    def _last_tap(self) -> float:
        """Delay of the last robust tap at the longest rope (fixed for the plan)."""
        return _taps(self.inp.robust, self.rope_hi, self.inp.crane.gravity)[-1][1]

    def choose(self) -> float:
        """Pick the cruise speed; returns the planned duration (linear model)."""
        if not self.moving:
            self.vel, self.cruise = 0.0, 0.0
            return 0.0
        v0 = self.start.velocity
        if self.target is None:
            self.vel, self.cruise, self.cruise_mode = 0.0, 0.0, False
            return self.duration_at(abs(v0))
        vel, tc, total = choose_cruise(
            v0,
            self.target - self.start.position,
            self.limits.max_velocity,
            self.duration_fn(),
            dur1=self.duration_at,
        )
        self.vel, self.cruise = vel, tc
        self.cruise_mode = tc > 1e-9
        return total

    def stretch(self, total: float) -> None:
        """Slow the cruise so that the move lasts ``total`` [s] (synchronization)."""
        if self.target is None or not self.moving or self.vel == 0.0:
            return
        vel, tc = stretch_cruise(
            self.start.velocity,
            self.target - self.start.position,
            self.vel,
            self.duration_fn(),
            total,
            dur1=self.duration_at,
        )
        self.vel, self.cruise = vel, tc
        self.cruise_mode = tc > 1e-9

    def targets(self) -> list[float]:
        v0 = self.start.velocity
        return [self.vel - v0, -self.vel]

    def _first_starts(self) -> tuple[float, float]:
        """Start times [s] of the two changes in the linear model (before any sweep)."""
        return 0.0, self.duration_at(abs(self.vel - self.start.velocity)) + self.cruise

    def set_taps(self, hoist: HoistProfile) -> None:
        """Tune the robust taps to the rope at each change's (first-guess) start."""
        if self.inp.robust == "none":
            return
        g = self.inp.crane.gravity
        for k, t0 in enumerate(self._first_starts()):
            rope = float(hoist.evaluate(np.array([t0]))[0][0])
            self.taps[k] = _taps(self.inp.robust, rope, g)

    def hoist_guess(self, rope_nodes: _RopeNodes) -> None:
        r"""Refine the first guess of kappa for a moving rope (before the first sweep).

        By parts (the angle and its rate vanish at both ends of a change), the linear
        model of :mod:`crane_trajectory.exact` gains
        :math:`\int(2\dot\ell\dot\varphi + \ell\ddot\varphi + g\varphi)\,dt
        = \int(g - \ddot\ell)\varphi\,dt` (contract angle): the rope's acceleration
        takes :math:`r = \int\ddot\ell\varphi / (g\int\varphi)` of the gain, and kappa
        becomes :math:`\kappa/(1 - r\kappa)`. ``r`` is summed over 33 samples of the
        first-guess design at the change's planned place (:math:`\ddot\ell` is piecewise
        linear: interpolated exactly); a few percent of ``r`` would do. 35 m -> 20 m during
        travel: ``r = -6.0e-3``; kappa starts 2e-4 off instead of 5.7e-3, and the plan
        takes 3 sweeps instead of 5.
        """
        g = self.inp.crane.gravity
        rope_t, rope_acc = rope_nodes.breaks, rope_nodes.layer[4]
        for k, (dv, t0) in enumerate(zip(self.targets(), self._first_starts(), strict=True)):
            if dv == 0.0 or t0 >= rope_t[-1]:  # no change, or the rope is still by then
                continue
            des = self._design(k, dv)
            taps = self.taps[k]
            tau = _GUESS_SAMPLES * (des.duration + taps[-1][1])
            pieces = des.cubic_pieces
            if pieces is not None:  # the cubic pieces at once: (starts, jerk, r, r', r'')
                tab = np.array(pieces)
            u = np.zeros_like(tau)
            for w, d in taps:
                if pieces is None:  # harmonic law
                    u += w * des.unit(tau - d)[0]
                    continue
                x = np.clip(tau - d, 0.0, des.duration)
                st, jerk, r0, r1, r2 = tab[:, np.searchsorted(tab[0], x, side="right") - 1]
                x -= st
                u += w * (r0 + (r1 + (0.5 * r2 + jerk * x / 6.0) * x) * x)
            r = float(np.interp(t0 + tau, rope_t, rope_acc) @ u) / (g * float(u.sum()))
            self.kappa[k] /= 1.0 - r * self.kappa[k]

    def assemble(self) -> None:
        if not self.moving:
            self.changes, self._kidx = (), []
            return
        v0 = self.start.velocity
        t = 0.0
        out: list[SpeedChange] = []
        self._kidx = []
        vels = [v0, self.vel, 0.0]
        for k, dv in enumerate(self.targets()):
            if not self.moving or dv == 0.0:
                if k == 0:
                    t += self.cruise if self.target is not None else 0.0
                continue
            design = self._design(k, dv)
            ch = SpeedChange(t, 1.0 if dv > 0 else -1.0, design, self.taps[k], vels[k], vels[k + 1])
            out.append(ch)
            self._kidx.append(k)
            t = ch.end
            if k == 0 and self.target is not None:
                t += self.cruise
        self.changes = tuple(out)

    @property
    def end_time(self) -> float:
        return self.changes[-1].end if self.changes else 0.0

    @functools.cached_property
    def rest_motion(self) -> exact.PiecewiseMotion:
        """The motion of this axis when it does not move (made once a plan)."""
        return exact.PiecewiseMotion.constant(self.start.position)

    def angle_layers(self) -> list[tuple[list[float], ...]] | None:
        """The Cardan angle :math:`-\\varphi` of this axis as tables of cubics in absolute
        time, one per robust tap (the layers of successive changes never overlap), for
        :func:`_cubic_taylor`; ``None`` if a change is not piecewise cubic (harmonic law).

        Each layer is the columns ``(start, gain, r, r', r'', jerk)``: from ``start`` on,
        ``gain`` times the unit profile that has the values ``r, r', r''`` there; the
        first entry (from 0) and the one after each change are at rest.
        """
        layers: list[tuple[list[float], ...]] = []
        for ch in self.changes:
            pieces = ch.design.cubic_pieces
            if pieces is None:
                return None
            p_start, p_jerk, p_r0, p_r1, p_r2 = pieces
            amp = -ch.sign * ch.design.peak  # Cardan alpha = -phi
            end = ch.design.duration
            for i, (w, d) in enumerate(ch.taps):
                if i == len(layers):
                    layers.append(([0.0], [0.0], [0.0], [0.0], [0.0], [0.0]))
                st, gain, r0, r1, r2, jerk = layers[i]
                t0 = ch.start + d
                st += [t0 + x for x in p_start]
                st.append(t0 + end)
                gain += [amp * w] * len(p_start)
                gain.append(0.0)
                for col, val in ((r0, p_r0), (r1, p_r1), (r2, p_r2), (jerk, p_jerk)):
                    col += val
                    col.append(0.0)
        return layers

    # -- exact corrections -------------------------------------------------------------

    def correct(self, motion: exact.PiecewiseMotion, tol: float) -> float:
        """Measure the exact plan; unless within ``tol``, update kappa and the cruise.

        Returns the largest speed [m/s] / position [m] error before the update.
        """
        if not self.changes:
            return 0.0
        err = 0.0
        ratios = []
        misses = []
        for ch in self.changes:
            v_a = motion.knot(ch.start)[1]
            v_b = motion.knot(ch.end)[1]
            got = v_b - v_a
            want = ch.v_after - ch.v_before
            ratios.append(want / got if got != 0.0 and want != 0.0 else 1.0)
            misses.append(want - got)
            err = max(err, abs(got - want))
        e = 0.0
        if self.target is not None:
            e = self.target - motion.knot(self.end_time)[0]
            err = max(err, abs(e))
        if err < tol:
            return err
        # New designs. The end point moves by the speed each change missed (carried to the
        # end of the move) and by the change of its duration (linear model).
        shift = 0.0
        t_end = self.end_time
        for idx, ch, r, miss in zip(self._kidx, self.changes, ratios, misses, strict=True):
            self.kappa[idx] += miss / self._kappa_slope(idx, ch, r, miss)
            new = self._design(idx, abs(ch.v_after - ch.v_before))
            shift += (new.duration - ch.design.duration) * (ch.v_before + ch.v_after) / 2
            shift += miss * (t_end - ch.end + 0.5 * ch.duration)
        if self.target is None:
            return err
        e -= shift
        if self.cruise_mode:
            new_c = self.cruise + e / self.vel
            if new_c > 0.0:
                self.cruise = new_c
                return err
            self.cruise, self.cruise_mode = 0.0, False
        # no cruise: move the peak speed; slope of f(V) from the linear model
        dur1 = self.duration_at
        v0, d = self.start.velocity, 1e-6 * max(1.0, abs(self.vel))
        f = []
        for vv in (self.vel - d, self.vel + d):
            f.append(dur1(abs(vv - v0)) * (v0 + vv) / 2 + dur1(abs(vv)) * vv / 2)
        slope = (f[1] - f[0]) / (2 * d)
        if slope != 0.0 and math.isfinite(slope):
            self.vel += e / slope
        vmax = self.limits.max_velocity
        if abs(self.vel) > vmax:
            # the root sits at the speed limit: cruise at the limit instead (the next sweep
            # sets the cruise time; the two regimes meet continuously there)
            self.vel = math.copysign(vmax, self.vel)
            self.cruise, self.cruise_mode = 1e-9, True
        return err

    def _kappa_slope(self, idx: int, ch: SpeedChange, ratio: float, miss: float) -> float:
        """d(speed gained) / d(kappa) of change ``idx`` [m/s] for the next sweep's kappa.

        Without a hold: in proportion to kappa. With one, kappa lengthens the hold (the
        fall starts later): the hold accelerates at exactly g tan(phi_p), so the speed
        gained grows like ``want tan(phi_p) / phi_p`` with kappa, plus, when the rope
        moves, the change of the fall's gain with its delay (:attr:`fall_rate`, measured on
        the sweep's nodes by :meth:`Planner._fall_rates`). The secant through the last two
        sweeps measures what is left; it is used when it agrees with the model within a
        factor 2. On changes without a hold (two coupled axes) the secant cost a sweep, so
        it is not used there.
        """
        want = ch.v_after - ch.v_before
        got = want - miss
        k_now = self.kappa[idx]
        if ch.design.hold <= 0.0:
            return want / ratio / k_now  # = got / kappa
        pk = ch.design.peak
        # kappa lengthens the hold by |dv| / (g phi_p) per unit: the hold gains g tan(phi_p)
        # for the extra time and the later fall meets a different rope (fall_rate)
        g = self.inp.crane.gravity
        slope = want * math.tan(pk) / pk + self.fall_rate.get(idx, 0.0) * abs(want) / (g * pk)
        prev = self._secant.get(idx)
        self._secant[idx] = (k_now, got / want)
        if prev is not None and abs(miss) > 1e-12 * abs(want):
            dk = k_now - prev[0]
            if dk != 0.0:
                measured = (got / want - prev[1]) * want / dk
                if 0.5 < measured / slope < 2.0:
                    slope = measured
        return slope

    def _design(self, idx: int, dv: float) -> SpeedChangeDesign:
        """Design (cached on the requested magnitude) of change ``idx``."""
        assert self.designer is not None
        key = (idx, abs(dv) * self.kappa[idx])
        got = self._cache.get(key)
        if got is None:
            got = self.designer.design(key[1])
            self._cache[key] = got
        return got


def _cubic_taylor(layers: list[tuple[list[float], ...]], mid: np.ndarray) -> np.ndarray:
    """Value and first three derivatives at the piece midpoints ``mid`` of every layer of
    :meth:`_Axis.angle_layers` (and the rope's), all at once: a ``(4, layers, pieces)``
    array.

    Every piece of the grid lies inside one entry of each layer (the grid has all their
    starts as breaks), found from its midpoint.
    """
    cols = layers[0] if len(layers) == 1 else [sum((ly[c] for ly in layers), []) for c in range(6)]
    tab = np.array(cols, dtype=float)
    starts = tab[0]
    ks = []
    first = 0
    for layer in layers:
        size = len(layer[0])
        ks.append(np.searchsorted(starts[first + 1 : first + size], mid, side="right") + first)
        first += size
    tab[2:] *= tab[1]  # the gains
    st, _, r0, r1, r2, jerk = tab[:, ks[0] if len(ks) == 1 else np.concatenate(ks)].reshape(
        6, len(layers), len(mid)
    )
    u = mid - st
    ju = jerk * u
    out = np.empty((4, len(layers), len(mid)))
    out[0] = r0 + (r1 + (0.5 * r2 + ju / 6.0) * u) * u
    out[1] = r1 + (r2 + 0.5 * ju) * u
    np.add(r2, ju, out=out[2])
    out[3] = jerk
    return out


class _RopeNodes:
    """The hoist profile prepared for the node evaluation of the sweeps (built once a plan):
    its pieces as a table for :func:`_cubic_taylor` (gain 1), with a last entry at rest from
    the end on."""

    def __init__(self, hoist: HoistProfile) -> None:
        self.moving = len(hoist.starts) > 0
        self.length = hoist.final_length
        self.breaks: list[float] = hoist.breaks().tolist() if self.moving else []
        self.layer: tuple[list[float], ...] = ()
        if self.moving:
            self.layer = (
                self.breaks,
                [1.0] * len(self.breaks),
                hoist.length.tolist() + [hoist.final_length],
                hoist.rate.tolist() + [0.0],
                hoist.accel.tolist() + [0.0],
                hoist.jerk.tolist() + [0.0],
            )
