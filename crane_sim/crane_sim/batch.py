"""Vectorized plant: N crane scenarios integrated at once (robustness sweeps).

:class:`CraneBatch` integrates the same equations and the same fixed-step RK4 as
:class:`crane_sim.model.CranePlant`, on arrays of N scenarios, each with its own inputs and,
optionally, its own values of the numeric parameters (payload mass, rope length, ...). The
tests check it equal to the scalar plant run scenario by scenario.

Layout: the public state is ``(N, 10)`` (rows = scenarios, columns =
:data:`crane_sim.dynamics.STATE_NAMES`); internally each state component is one contiguous
length-N array, so every numpy call works on contiguous memory.

Not modelled here (a ``ValueError`` says so): wind gusts and the sway sensor's noise and
latency, which are per-plant random processes; use :class:`CranePlant` for those.

Speed notes: at N = 1000 a numpy call costs about 1 us of overhead, so the step is written
to make few calls: terms with an exactly zero coefficient are skipped, the rope terms are
skipped while every hoist is idle (which is exact), the planar subspace (no gantry motion,
no out-of-plane sway) uses the planar equations, and cos is taken as sqrt(1 - sin^2) while
every angle is well inside (-pi/2, pi/2), where that is exact to round-off.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from crane_sim import dynamics, eom
from crane_sim.codegen import NUMPY, make_step
from crane_sim.dynamics import (
    IA,
    IB,
    IL,
    ILD,
    IVX,
    IVY,
    IWA,
    IWB,
    IX,
    IY,
    N_STATE,
    ROPE_FLOOR,
    ROPE_SNAP,
)
from crane_sim.kernels import impulse_response
from crane_sim.params import CraneParams

__all__ = ["VECTOR_FIELDS", "BatchOutput", "CraneBatch"]

#: Parameters that may differ between the scenarios of a batch.
VECTOR_FIELDS = (
    "trolley_mass",
    "payload_mass",
    "gantry_mass",
    "gravity",
    "rope_length",
    "trolley_min",
    "trolley_max",
    "gantry_min",
    "gantry_max",
    "rope_min",
    "rope_max",
    "hoist_max_rate",
    "hoist_max_accel",
    "hoist_time_constant",
    "sway_damping_ratio",
    "trolley_friction",
    "gantry_friction",
    "wind_force",
    "wind_force_y",
)

# Beyond this |angle| [rad] (with margin for the motion within a chunk) cos is computed
# with numpy's cos instead of sqrt(1 - sin^2), which is only valid on (-pi/2, pi/2).
_SQRT_COS_LIMIT = 1.2
_CHUNK = 100  # steps between re-checks of the trig mode and the planar subspace


@dataclass(frozen=True)
class BatchOutput:
    """:class:`crane_sim.model.PlantOutput` for N scenarios: each field a length-N array."""

    time: float
    trolley_position: np.ndarray
    trolley_velocity: np.ndarray
    trolley_acceleration: np.ndarray
    gantry_position: np.ndarray
    gantry_velocity: np.ndarray
    gantry_acceleration: np.ndarray
    rope_length: np.ndarray
    rope_rate: np.ndarray
    trolley_angle: np.ndarray
    trolley_rate: np.ndarray
    gantry_angle: np.ndarray
    gantry_rate: np.ndarray


class _Mode(NamedTuple):
    sqrt_cos: bool
    hoist_idle: bool
    planar: bool


_PLANAR = (("x", "a", "rope"), ("vx", "wa", "ld"))
_SPATIAL = (("x", "y", "a", "b", "rope"), ("vx", "vy", "wa", "wb", "ld"))
_INDEX = dict(
    zip(("x", "y", "a", "b", "rope", "vx", "vy", "wa", "wb", "ld"), range(N_STATE), strict=True)
)


def _per_mass(value: Any, inv_m: Any) -> Any:
    """``value / m``, keeping an exact 0.0 a Python float (so its terms are dropped)."""
    return 0.0 if isinstance(value, float) and value == 0.0 else value * inv_m


class CraneBatch:
    """N crane scenarios integrated together at the fixed step ``params.dt``.

    Parameters
    ----------
    params
        Parameters shared by all scenarios.
    n_scenarios
        N.
    per_scenario
        Optional ``{field: values}`` for fields in :data:`VECTOR_FIELDS`; each value is a
        scalar or a length-N array. Every scenario's parameter set is validated like a
        :class:`CraneParams`.
    state
        Optional initial state ``(N, 10)`` (or ``(10,)`` for all). Default: at rest at the
        origin, hanging straight down, with each scenario's ``rope_length``.
    """

    def __init__(
        self,
        params: CraneParams,
        n_scenarios: int,
        *,
        per_scenario: Mapping[str, ArrayLike] | None = None,
        state: ArrayLike | None = None,
    ) -> None:
        if not isinstance(params, CraneParams):
            raise TypeError(f"params must be CraneParams, got {type(params).__name__}")
        n = int(n_scenarios)
        if n < 1:
            raise ValueError(f"n_scenarios={n_scenarios!r} must be >= 1")
        if params.wind_gust_std > 0.0:
            raise ValueError("wind_gust_std > 0: gusts are not modelled in CraneBatch")
        if (
            params.sensor_angle_noise > 0
            or params.sensor_rate_noise > 0
            or params.sensor_latency > 0
        ):
            raise ValueError("sensor noise/latency are not modelled in CraneBatch")
        self._n = n
        self._params = params
        values: dict[str, Any] = {}
        for name, value in (per_scenario or {}).items():
            if name not in VECTOR_FIELDS:
                raise ValueError(f"{name!r} cannot vary per scenario; allowed: {VECTOR_FIELDS}")
            arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
            values[name] = arr
        # Validate every scenario (a uniform field stays a Python float: cheaper numpy math).
        if values:
            for i in range(n):
                params.replace_checked(**{k: float(v[i]) for k, v in values.items()})
        c: dict[str, Any] = {f: float(getattr(params, f)) for f in VECTOR_FIELDS}
        c.update(values)
        self._c = c
        self._rope_lo = c["rope_min"] if params.rope_limits else ROPE_FLOOR
        self._rope_hi = c["rope_max"] if params.rope_limits else math.inf
        if state is None:
            s = np.zeros((N_STATE, n))
            s[IL] = c["rope_length"]
        else:
            arr = np.asarray(state, dtype=float)
            arr = np.broadcast_to(arr, (n, N_STATE)) if arr.ndim == 1 else arr
            if arr.shape != (n, N_STATE) or not np.all(np.isfinite(arr)):
                raise ValueError(
                    f"state must be finite with shape ({n}, {N_STATE}), got {arr.shape}"
                )
            s = np.ascontiguousarray(arr.T).copy()
        self._s = [s[i].copy() for i in range(N_STATE)]
        if params.end_stops and not (
            np.all((c["trolley_min"] <= self._s[IX]) & (self._s[IX] <= c["trolley_max"]))
            and np.all((c["gantry_min"] <= self._s[IY]) & (self._s[IY] <= c["gantry_max"]))
        ):
            raise ValueError("initial travel outside the end stops in some scenario")
        self._steps = 0
        self._target_time = 0.0
        self._inputs: tuple[Any, Any, Any] = (0.0, 0.0, 0.0)
        self.trolley_stop_contacts = np.zeros(n, dtype=np.int64)
        self.gantry_stop_contacts = np.zeros(n, dtype=np.int64)
        self.rope_limit_stops = np.zeros(n, dtype=np.int64)
        self._in_contact = [np.zeros(n, dtype=bool) for _ in range(3)]

    @classmethod
    def from_params(
        cls, params_list: Sequence[CraneParams], *, state: ArrayLike | None = None
    ) -> CraneBatch:
        """A batch with one scenario per ``CraneParams``; they may differ only in
        :data:`VECTOR_FIELDS`."""
        base = params_list[0]
        fixed = [f.name for f in dataclasses.fields(base) if f.name not in VECTOR_FIELDS]
        for p in params_list[1:]:
            for f in fixed:
                if getattr(p, f) != getattr(base, f):
                    raise ValueError(f"{f!r} differs between scenarios; it cannot vary in a batch")
        per = {f: [getattr(p, f) for p in params_list] for f in VECTOR_FIELDS}
        return cls(base, len(params_list), per_scenario=per, state=state)

    # ----------------------------------------------------------------- properties

    @property
    def n_scenarios(self) -> int:
        return self._n

    @property
    def time(self) -> float:
        return self._steps * self._params.dt

    @property
    def state(self) -> np.ndarray:
        """Copy of the state, shape ``(N, 10)``."""
        return np.stack(self._s, axis=1)

    # ------------------------------------------------------------------ stepping

    def advance(
        self,
        trolley_force: ArrayLike,
        gantry_force: ArrayLike,
        hoist_rate: ArrayLike,
        duration: float,
    ) -> BatchOutput:
        """Hold the inputs (scalars or length-N arrays) and integrate ``duration`` seconds.

        Same semantics as :meth:`crane_sim.model.CranePlant.advance`.
        """
        fx = self._input("trolley_force", trolley_force)
        fy = self._input("gantry_force", gantry_force)
        hr = self._input("hoist_rate", hoist_rate)
        dur = float(duration)
        if not (math.isfinite(dur) and dur >= 0.0):
            raise ValueError(f"duration={duration!r} must be finite and >= 0 s")
        self._inputs = (fx, fy, hr)
        dt = self._params.dt
        self._target_time += dur
        n = int(math.floor(self._target_time / dt + 1e-6)) - self._steps
        while n > 0:
            chunk = min(n, _CHUNK)
            self._integrate(chunk, fx, fy, hr)
            n -= chunk
        return self.output()

    def _input(self, name: str, value: ArrayLike) -> Any:
        arr = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite")
        if arr.ndim == 0:
            return float(arr)
        if arr.shape != (self._n,):
            raise ValueError(f"{name} must be a scalar or shape ({self._n},), got {arr.shape}")
        if np.all(arr == arr[0]):
            return float(arr[0])  # uniform: a scalar makes cheaper numpy math
        return arr.copy()

    def _integrate(self, n: int, fx: Any, fy: Any, hr: Any) -> None:
        """``n`` RK4 steps of the generated step (:func:`crane_sim.codegen.make_step`)."""
        mode = self._mode(n, fy, hr)
        step, names = self._step(mode, fx, fy, hr)
        self._run(step, [_INDEX[v] for v in names], n, mode.hoist_idle)
        self._steps += n
        if not all(np.all(np.isfinite(v)) for v in self._s):
            raise FloatingPointError(f"a scenario diverged by t={self.time:.6f} s")

    def _mode(self, n: int, fy: Any, hr: Any) -> _Mode:
        """What holds over the next ``n`` steps in every scenario (decided once per chunk)."""
        s, c = self._s, self._c
        span = n * self._params.dt
        return _Mode(
            # cos as sqrt(1 - sin^2) is exact to round-off while every angle stays inside
            # (-pi/2, pi/2), with margin for the motion within the chunk
            sqrt_cos=bool(
                np.max(np.abs(s[IA]) + span * np.abs(s[IWA])) < _SQRT_COS_LIMIT
                and np.max(np.abs(s[IB]) + span * np.abs(s[IWB])) < _SQRT_COS_LIMIT
            ),
            # a winch at rest under a zero command stays at rest: the rope is fixed exactly
            hoist_idle=isinstance(hr, float) and hr == 0.0 and not np.any(s[ILD]),
            # no gantry motion, force or wind and no out-of-plane sway: the invariant plane
            planar=(
                isinstance(fy, float)
                and fy == 0.0
                and dynamics._zero(c["wind_force_y"])
                and not np.any(s[IB])
                and not np.any(s[IWB])
                and not np.any(s[IVY])
            ),
        )

    def _step(self, mode: _Mode, fx: Any, fy: Any, hr: Any) -> tuple[Any, list[str]]:
        """The generated RK4 step for this chunk and the state names it takes and returns.

        The step works per unit payload mass (forces and masses divided by m): the same
        equations with fewer array products. Constants that are exactly zero drop their
        terms (``loose`` folding), so an effect that is off costs no numpy call.
        """
        p, c = self._params, self._c
        inv_m = 1.0 / c["payload_mass"]
        g, zeta, tau = c["gravity"], c["sway_damping_ratio"], c["hoist_time_constant"]
        h = p.dt
        h6 = h / 6.0
        values = {
            "g": g,
            "m": 1.0,
            "inv_m": 1.0,
            "big_m": c["trolley_mass"] * inv_m,
            "myy": (c["trolley_mass"] + c["gantry_mass"]) * inv_m,
            "cx": _per_mass(c["trolley_friction"], inv_m),
            "cy": _per_mass(c["gantry_friction"], inv_m),
            "zk": 0.0 if dynamics._zero(zeta) else 2.0 * zeta * np.sqrt(g),
            "force_x": _per_mass(fx, inv_m),
            "force_y": _per_mass(fy, inv_m),
            "wind_x": _per_mass(c["wind_force"], inv_m),
            "wind_y": _per_mass(c["wind_force_y"], inv_m),
            "v_cmd": np.minimum(np.maximum(hr, -c["hoist_max_rate"]), c["hoist_max_rate"]),
            "amax": c["hoist_max_accel"],
            "inv_tau": 1.0 / tau,
            "inv_4tau": 1.0 / (4.0 * tau),
            "r_lo": self._rope_lo,
            "r_hi": self._rope_hi,
            "rope": self._s[IL],  # read only while the rope is held (hoist idle)
            "h": h,
            "h2": 0.5 * h,
            "h6": h6,
            "hh6": h * h6,
        }
        flags = {
            "hoist_on": not mode.hoist_idle,
            "damped": not dynamics._zero(zeta),
            "limits": p.rope_limits,
        }
        pos, vel = _PLANAR if mode.planar else _SPATIAL
        still = (("rope", "ld"),) if mode.hoist_idle else ()
        step, _ = make_step(
            eom.planar_rhs if mode.planar else eom.spatial_rhs,
            pos=pos,
            vel=vel,
            flags=flags,
            values=values,
            namespace=NUMPY,
            inline={
                "winch_acceleration": eom.winch_acceleration,
                "cos_of": eom.cos_from_sine if mode.sqrt_cos else eom.cos_exact,
            },
            loose=True,
            still=still,
        )
        held = {name for pair in still for name in pair}
        return step, [v for v in (*pos, *vel) if v not in held]

    def _run(self, step: Any, index: list[int], n: int, hoist_idle: bool) -> None:
        """``n`` steps of the state components ``index``, with the constraints after each."""
        s = self._s
        # contacts are possible only with a moving rope or with end stops
        check = (not hoist_idle) or self._params.end_stops
        values = [s[i] for i in index]
        for _ in range(n):
            values = step(*values)
            if check:
                for i, v in zip(index, values, strict=True):
                    s[i] = v
                if self._needs_constraints(hoist_idle):
                    self._constrain()
                    values = [s[i] for i in index]
        for i, v in zip(index, values, strict=True):
            s[i] = v

    # --------------------------------------------------------------- constraints

    def _needs_constraints(self, hoist_idle: bool) -> bool:
        s, c, cont = self._s, self._c, self._in_contact
        if not hoist_idle and (
            np.any(s[IL] < self._rope_lo + ROPE_SNAP)
            or np.any(s[IL] > self._rope_hi - ROPE_SNAP)
            or cont[2].any()
        ):
            return True
        if self._params.end_stops:
            return bool(
                cont[0].any()
                or cont[1].any()
                or np.any(s[IX] < c["trolley_min"])
                or np.any(s[IX] > c["trolley_max"])
                or np.any(s[IY] < c["gantry_min"])
                or np.any(s[IY] > c["gantry_max"])
            )
        return False

    def _constrain(self) -> None:
        """Vectorized :func:`crane_sim.kernels._constrain` (same order: rope, x, y)."""
        c = self._c
        big_m, big_mg, m = c["trolley_mass"], c["gantry_mass"], c["payload_mass"]
        lo = np.broadcast_to(self._rope_lo, (self._n,))
        hi = np.broadcast_to(self._rope_hi, (self._n,))
        self._stop(IL, ILD, lo, hi, 2, self.rope_limit_stops, rope=True, masses=(big_m, big_mg, m))
        if self._params.end_stops:
            xlo = np.broadcast_to(c["trolley_min"], (self._n,))
            xhi = np.broadcast_to(c["trolley_max"], (self._n,))
            self._stop(IX, IVX, xlo, xhi, 0, self.trolley_stop_contacts, masses=(big_m, big_mg, m))
            ylo = np.broadcast_to(c["gantry_min"], (self._n,))
            yhi = np.broadcast_to(c["gantry_max"], (self._n,))
            self._stop(IY, IVY, ylo, yhi, 1, self.gantry_stop_contacts, masses=(big_m, big_mg, m))

    def _stop(
        self,
        ipos: int,
        ivel: int,
        lo: np.ndarray,
        hi: np.ndarray,
        which: int,
        counter: np.ndarray,
        *,
        masses: tuple[Any, Any, Any],
        rope: bool = False,
    ) -> None:
        s = self._s
        pos, vel = s[ipos], s[ivel]
        if rope:  # as the scalar kernel: also stop within ROPE_SNAP unless moving away
            at_lo = (pos < lo) | ((pos < lo + ROPE_SNAP) & (vel <= 0.0))
            out = at_lo | (pos > hi) | ((pos > hi - ROPE_SNAP) & (vel >= 0.0))
        else:
            at_lo = pos < lo
            out = at_lo | (pos > hi)
        contact = self._in_contact[which]
        if np.any(out):
            idx = np.flatnonzero(out)
            low = at_lo[idx]
            pos[idx] = np.where(low, lo[idx], hi[idx])
            v = vel[idx]
            moving_out = np.where(low, v < 0.0, v > 0.0)
            if np.any(moving_out):
                j = idx[moving_out]
                vj = vel[j]
                big_m, big_mg, m = (np.broadcast_to(q, (self._n,))[j] for q in masses)
                a, b, r = s[IA][j], s[IB][j], s[IL][j]
                if rope:
                    # generalized momentum jump -m dLd (u_x, u_y) with dLd = -Ld
                    jx, jy = m * vj * np.cos(b) * np.sin(a), m * vj * np.sin(b)
                    dvx, dvy, dwa, dwb = impulse_response(a, b, r, jx, jy, big_m, big_mg, m, np)
                    s[IVX][j] += dvx
                    s[IVY][j] += dvy
                    s[IWA][j] += dwa
                    s[IWB][j] += dwb
                    vel[j] = 0.0
                else:
                    unit = (1.0, 0.0) if ipos == IX else (0.0, 1.0)
                    zx, zy, za, zb = impulse_response(a, b, r, *unit, big_m, big_mg, m, np)
                    impulse = -vj / (zx if ipos == IX else zy)
                    s[IVX][j] += impulse * zx
                    s[IVY][j] += impulse * zy
                    s[IWA][j] += impulse * za
                    s[IWB][j] += impulse * zb
                    vel[j] = 0.0  # exactly, as in the scalar kernel
        counter += out & ~contact
        contact[:] = out | (contact & ((pos == lo) | (pos == hi)))

    # ------------------------------------------------------------------- outputs

    def output(self) -> BatchOutput:
        """Contract quantities of every scenario now (arrays of length N)."""
        s, c = self._s, self._c
        fx, fy, hr = self._inputs
        limits = self._params.rope_limits
        ldd = dynamics.hoist_acceleration(
            s[IL],
            s[ILD],
            hr,
            max_rate=c["hoist_max_rate"],
            max_accel=c["hoist_max_accel"],
            time_constant=c["hoist_time_constant"],
            rope_min=self._rope_lo if limits else None,
            rope_max=self._rope_hi if limits else None,
            xp=np,
        )
        ax, ay, _, _ = dynamics.accelerations(
            s[IVX],
            s[IVY],
            s[IA],
            s[IB],
            s[IWA],
            s[IWB],
            s[IL],
            s[ILD],
            ldd,
            fx,
            fy,
            trolley_mass=c["trolley_mass"],
            gantry_mass=c["gantry_mass"],
            payload_mass=c["payload_mass"],
            gravity=c["gravity"],
            trolley_friction=c["trolley_friction"],
            gantry_friction=c["gantry_friction"],
            damping_ratio=c["sway_damping_ratio"],
            wind_x=c["wind_force"],
            wind_y=c["wind_force_y"],
            xp=np,
        )
        ta, tr, ga, gr = dynamics.cardan_to_contract(s[IA], s[IB], s[IWA], s[IWB], xp=np)
        n = self._n
        return BatchOutput(
            time=self.time,
            trolley_position=s[IX].copy(),
            trolley_velocity=s[IVX].copy(),
            trolley_acceleration=np.broadcast_to(ax, (n,)).copy(),
            gantry_position=s[IY].copy(),
            gantry_velocity=s[IVY].copy(),
            gantry_acceleration=np.broadcast_to(ay, (n,)).copy(),
            rope_length=s[IL].copy(),
            rope_rate=s[ILD].copy(),
            trolley_angle=ta.copy(),
            trolley_rate=tr.copy(),
            gantry_angle=ga.copy(),
            gantry_rate=gr.copy(),
        )
