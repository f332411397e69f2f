"""The nonlinear crane plant: trolley (x), gantry (y), speed-controlled hoist, spherical load.

Public surface (the contract other packages code against):

* :class:`CraneParams` - frozen, validated parameters (defaults: paper 000, Table 1);
* :class:`PlantOutput` - the contract quantities, SI, sign conventions of docs/design.md §4;
* :class:`CranePlant` - fixed-step RK4 integration at ``params.dt`` with zero-order-hold
  inputs, independent of the caller's publish/control rate;
* :func:`natural_frequency`, :func:`damping_ratio` - the linearized sway mode;
* :func:`validate_field`, :data:`FIELD_SPECS` - parameter checking for a node.

The equations of motion (derived from the Lagrangian) are in :mod:`crane_sim.dynamics`;
the hot loops in :mod:`crane_sim.kernels`; the vectorized N-scenario path in
:mod:`crane_sim.batch`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from crane_common.shapers import sway_frequency
from crane_common.validation import check_range
from crane_sim import dynamics
from crane_sim.dynamics import IA, IB, IL, ILD, IVX, IVY, IWA, IWB, IX, IY, N_STATE
from crane_sim.kernels import Coeffs, Counters, integrate_planar, integrate_spatial
from crane_sim.params import FIELD_SPECS, CraneParams, FieldSpec, validate_field
from crane_sim.sensor import SwaySensor
from crane_sim.wind import GustGenerator

__all__ = [
    "FIELD_SPECS",
    "CraneParams",
    "CranePlant",
    "FieldSpec",
    "PlantOutput",
    "damping_ratio",
    "natural_frequency",
    "validate_field",
]


@dataclass(frozen=True)
class PlantOutput:
    """Contract quantities of the plant at one instant (SI; docs/design.md §4 signs).

    Angles are rope angles from the vertical: ``trolley_angle`` in the x-z plane, + when the
    load is at +x of the suspension point (Theta of paper 000); ``gantry_angle`` in the y-z
    plane, + when the load is at +y. ``rope_rate`` is + when the rope lengthens.
    """

    time: float  # [s]
    trolley_position: float  # [m]
    trolley_velocity: float  # [m/s]
    trolley_acceleration: float  # [m/s^2]
    gantry_position: float  # [m]
    gantry_velocity: float  # [m/s]
    gantry_acceleration: float  # [m/s^2]
    rope_length: float  # [m]
    rope_rate: float  # [m/s]
    trolley_angle: float  # [rad]
    trolley_rate: float  # [rad/s]
    gantry_angle: float  # [rad]
    gantry_rate: float  # [rad/s]
    sway_status: int = 0  # the sensor's status (crane_sim.sensor FRESH, HELD, LOST)
    sway_age: float = 0.0  # age of the sway sample [s]


def _axis_mass(params: CraneParams, axis: str) -> float:
    if axis == "trolley":
        return params.trolley_mass
    if axis == "gantry":
        return params.trolley_mass + params.gantry_mass
    raise ValueError(f"axis={axis!r} must be 'trolley' or 'gantry'")


def natural_frequency(
    params: CraneParams,
    rope_length: float | None = None,
    trolley_held: bool = False,
    *,
    axis: str = "trolley",
) -> float:
    r"""Linearized sway frequency [rad/s] (undamped).

    Force-driven (free) suspension point of mass :math:`M_a`:
    :math:`\omega = \sqrt{(M_a + m) g / (M_a L)}` (paper 000 Eq. 13; :math:`M_a = M` for the
    trolley axis, :math:`M + M_g` for the gantry axis). Held suspension point (stiff speed
    loop): :math:`\omega = \sqrt{g / L}`. Both by :func:`crane_common.shapers.sway_frequency`.

    Parameters
    ----------
    params
        Masses and gravity.
    rope_length
        L [m]; defaults to ``params.rope_length``.
    trolley_held
        True for a suspension point held by a stiff speed loop.
    axis
        ``"trolley"`` (x) or ``"gantry"`` (y).
    """
    el = params.rope_length if rope_length is None else float(rope_length)
    check_range("rope_length", el, 0.0, low_open=True, unit="m")
    g = params.gravity
    if trolley_held:
        return sway_frequency(el, g)
    big_m = _axis_mass(params, axis)
    return sway_frequency(el, g, axis_mass_kg=big_m, payload_mass_kg=params.payload_mass)


def damping_ratio(
    params: CraneParams,
    trolley_held: bool = False,
    *,
    axis: str = "trolley",
) -> float:
    r"""Damping ratio [1] of the linearized sway mode produced by ``sway_damping_ratio``.

    The damper is defined on the pendulum about a held suspension point (ratio
    :math:`\zeta`); with a force-driven free suspension point of mass :math:`M_a` the same
    damper gives :math:`\zeta\sqrt{(M_a+m)/M_a}` (independent of the rope length).
    """
    zeta = params.sway_damping_ratio
    if trolley_held:
        return zeta
    big_m = _axis_mass(params, axis)
    return zeta * math.sqrt((big_m + params.payload_mass) / big_m)


_new_instance = object.__new__


def _finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name}={value!r} must be finite")
    return v


class CranePlant:
    """Nonlinear three-axis crane integrated at the fixed internal step ``params.dt``.

    Parameters
    ----------
    params
        Crane parameters.
    trolley_position, gantry_position
        Initial travel [m] (within the travel limits if end stops are on).
    rope_length
        Initial rope length [m]; defaults to ``params.rope_length``.
    trolley_velocity, gantry_velocity, rope_rate
        Initial rates [m/s].
    trolley_angle, trolley_rate, gantry_angle, gantry_rate
        Initial sway in the contract angles [rad, rad/s].

    Notes
    -----
    :meth:`advance` holds its inputs over ``duration`` (zero-order hold) and integrates
    whole internal steps; the plant's time is ``steps * dt`` exactly. A duration that is not
    a whole number of steps is carried over, so the plant never drifts from the sum of the
    requested durations by more than one step. The sensor model (noise, latency) applies to
    :meth:`output` only; :meth:`true_output` is the exact state.
    """

    def __init__(
        self,
        params: CraneParams,
        *,
        trolley_position: float = 0.0,
        gantry_position: float = 0.0,
        rope_length: float | None = None,
        trolley_velocity: float = 0.0,
        gantry_velocity: float = 0.0,
        rope_rate: float = 0.0,
        trolley_angle: float = 0.0,
        trolley_rate: float = 0.0,
        gantry_angle: float = 0.0,
        gantry_rate: float = 0.0,
    ) -> None:
        if not isinstance(params, CraneParams):
            raise TypeError(f"params must be CraneParams, got {type(params).__name__}")
        el = params.rope_length if rope_length is None else _finite("rope_length", rope_length)
        if not params.rope_min <= el <= params.rope_max:
            raise ValueError(
                f"rope_length={el!r} is outside [rope_min, rope_max] = "
                f"[{params.rope_min!r}, {params.rope_max!r}] m"
            )
        for name, value in (("trolley_angle", trolley_angle), ("gantry_angle", gantry_angle)):
            if not abs(_finite(name, value)) < 0.5 * math.pi:
                raise ValueError(f"{name}={value!r} must be in (-pi/2, pi/2) rad")
        a, b, wa, wb = dynamics.contract_to_cardan(
            float(trolley_angle),
            float(gantry_angle),
            _finite("trolley_rate", trolley_rate),
            _finite("gantry_rate", gantry_rate),
        )
        state = [0.0] * N_STATE
        state[IX] = _finite("trolley_position", trolley_position)
        state[IY] = _finite("gantry_position", gantry_position)
        state[IA], state[IB], state[IWA], state[IWB] = a, b, wa, wb
        state[IL] = el
        state[IVX] = _finite("trolley_velocity", trolley_velocity)
        state[IVY] = _finite("gantry_velocity", gantry_velocity)
        state[ILD] = _finite("rope_rate", rope_rate)
        self._init(params, state)

    @classmethod
    def from_state(cls, params: CraneParams, state: np.ndarray | list[float]) -> CranePlant:
        """A plant started from an internal state vector (see :mod:`crane_sim.dynamics`)."""
        if not isinstance(params, CraneParams):
            raise TypeError(f"params must be CraneParams, got {type(params).__name__}")
        s = [float(v) for v in state]
        if len(s) != N_STATE or not all(math.isfinite(v) for v in s):
            raise ValueError(f"state must be {N_STATE} finite numbers, got {state!r}")
        plant = cls.__new__(cls)
        plant._init(params, s)
        return plant

    def _init(self, params: CraneParams, state: list[float]) -> None:
        if params.end_stops and not (
            params.trolley_min <= state[IX] <= params.trolley_max
            and params.gantry_min <= state[IY] <= params.gantry_max
        ):
            raise ValueError(
                f"initial travel (x={state[IX]!r}, y={state[IY]!r}) m is outside the end "
                f"stops [{params.trolley_min!r}, {params.trolley_max!r}] x "
                f"[{params.gantry_min!r}, {params.gantry_max!r}]"
            )
        self._params = params
        self._k = Coeffs.from_params(params)
        self._s = state
        self._steps = 0
        self._target_time = 0.0
        self._inputs = (0.0, 0.0, 0.0)
        self._counters = Counters()
        self._gusts: GustGenerator | None = None
        if params.wind_gust_std > 0.0:
            self._gusts = GustGenerator(
                params.wind_gust_std, params.wind_gust_time_constant, params.dt, params.wind_seed
            )
        self._gust_now = (0.0, 0.0)
        self._sensor = SwaySensor(
            params.sensor_angle_noise,
            params.sensor_rate_noise,
            params.sensor_latency,
            params.dt,
            params.sensor_seed,
            (state[IA], state[IB], state[IWA], state[IWB]),
            rate=params.sensor_rate,
            dropout_start=params.sensor_dropout_start,
            dropout_duration=params.sensor_dropout_duration,
            fault=params.sensor_fault,
        )
        self._previous_output_step = -1  # internal step of the previous advance's start
        # output() until the next advance: it is a function of the state, the inputs and the
        # sensor (whose reading at one step is the same however often it is asked), and the
        # node and the offline runner ask for it again after advance() has returned it.
        self._output_now: PlantOutput | None = None

    # ----------------------------------------------------------------- properties

    @property
    def params(self) -> CraneParams:
        return self._params

    @property
    def time(self) -> float:
        """Plant time [s] = internal steps taken * dt."""
        return self._steps * self._params.dt

    @property
    def steps(self) -> int:
        """Internal steps taken."""
        return self._steps

    @property
    def state(self) -> np.ndarray:
        """Copy of the internal state vector (Cardan angles; :data:`dynamics.STATE_NAMES`)."""
        return np.array(self._s)

    @property
    def trolley_stop_contacts(self) -> int:
        """Contacts with a trolley end stop so far (a resting contact counts once)."""
        return self._counters.trolley_contacts

    @property
    def gantry_stop_contacts(self) -> int:
        """Contacts with a gantry end stop so far."""
        return self._counters.gantry_contacts

    @property
    def rope_limit_stops(self) -> int:
        """Times the winch was stopped at a rope limit (or the rope floor)."""
        return self._counters.rope_stops

    def energy(self) -> float:
        """Total mechanical energy [J] (:func:`crane_sim.dynamics.energy`)."""
        return dynamics.energy(self._params, self._s)

    # ------------------------------------------------------------------ stepping

    def advance(
        self, trolley_force: float, gantry_force: float, hoist_rate: float, duration: float
    ) -> PlantOutput:
        """Hold the inputs (zero-order hold) and integrate ``duration`` seconds at params.dt.

        Parameters
        ----------
        trolley_force
            Horizontal drive force on the trolley [N], + toward +x.
        gantry_force
            Horizontal drive force on the gantry [N], + toward +y.
        hoist_rate
            Rope speed commanded to the winch [m/s], + lengthens the rope.
        duration
            Time to integrate [s], >= 0.

        Returns
        -------
        PlantOutput
            :meth:`output` at the new time.

        Raises
        ------
        ValueError
            On a non-finite input or a negative duration (nothing is integrated).
        """
        fx = _finite("trolley_force", trolley_force)
        fy = _finite("gantry_force", gantry_force)
        hr = _finite("hoist_rate", hoist_rate)
        dur = _finite("duration", duration)
        if dur < 0.0:
            raise ValueError(f"duration={duration!r} must be >= 0 s")
        self._inputs = (fx, fy, hr)
        self._previous_output_step = self._steps
        self._output_now = None
        dt = self._params.dt
        self._target_time += dur
        # whole steps up to the requested time; the tolerance absorbs float round-off in the
        # running sum (e.g. 100 * 0.01 s at dt = 1 ms must be exactly 1000 steps)
        n = int(math.floor(self._target_time / dt + 1e-6)) - self._steps
        if n > 0:
            self._integrate(n, fx, fy, hr)
        return self.output()

    def _integrate(self, n: int, fx: float, fy: float, hr: float) -> None:
        p, s = self._params, self._s
        gx = gy = None
        if self._gusts is not None:
            gx, gy = self._gusts.take(n)
            self._gust_now = (gx[-1], gy[-1])
        record = self._sensor.history
        planar = (
            s[IB] == 0.0
            and s[IWB] == 0.0
            and s[IVY] == 0.0
            and fy == 0.0
            and p.wind_force_y == 0.0
            and gx is None
        )
        if planar:
            integrate_planar(s, n, self._k, fx, hr, p.wind_force, self._counters, gx, record)
        else:
            integrate_spatial(
                s,
                n,
                self._k,
                fx,
                fy,
                hr,
                p.wind_force,
                p.wind_force_y,
                self._counters,
                gx,
                gy,
                record,
            )
        self._steps += n
        if not all(map(math.isfinite, s)):
            raise FloatingPointError(f"crane state diverged at t={self.time:.6f} s: {s!r}")

    # ------------------------------------------------------------------- outputs

    def _accelerations(self) -> tuple[float, float]:
        """Trolley and gantry accelerations at the current state and inputs [m/s^2]."""
        # Not through dynamics.state_derivative: its copy of the state and its array of all
        # thirteen derivatives were a fifth of a control step's cost. Same calls, same floats.
        p = self._params
        fx, fy, hr = self._inputs
        x_acc, y_acc, _, _, _ = dynamics.motion_accelerations(
            p,
            self._s,
            fx,
            fy,
            hr,
            wind_x=p.wind_force + self._gust_now[0],
            wind_y=p.wind_force_y + self._gust_now[1],
        )
        return float(x_acc), float(y_acc)

    def _output(
        self,
        sway: tuple[float, float, float, float],
        noise: tuple[float, float, float, float],
        status: int = 0,
        age: float = 0.0,
        rope_scale: float = 1.0,
    ) -> PlantOutput:
        s = self._s
        ax, ay = self._accelerations()
        if math.isnan(sway[0]):
            ta = tr = ga = gr = math.nan
        else:
            ta, tr, ga, gr = dynamics.cardan_to_contract(*sway, xp=math)
        # PlantOutput is frozen: its __init__ sets each of the 15 fields through
        # object.__setattr__ (3 us, 6 % of a 10 ms control step at dt = 1 ms). Filling the
        # new instance's dict builds the same object in a third of the time; a test holds
        # it equal to PlantOutput(**fields) with every field set.
        out = _new_instance(PlantOutput)
        out.__dict__.update(
            time=self.time,
            trolley_position=s[IX],
            trolley_velocity=s[IVX],
            trolley_acceleration=ax,
            gantry_position=s[IY],
            gantry_velocity=s[IVY],
            gantry_acceleration=ay,
            rope_length=s[IL] * rope_scale,
            rope_rate=s[ILD] * rope_scale,
            trolley_angle=ta + noise[0],
            trolley_rate=tr + noise[1],
            gantry_angle=ga + noise[2],
            gantry_rate=gr + noise[3],
            sway_status=status,
            sway_age=age,
        )
        return out

    def output(self) -> PlantOutput:
        """Contract quantities now as the crane's sensors report them: the sway as the
        camera sees it (frame rate, latency, noise, target loss), the rope length with its
        bias (``rope_length_bias``).

        Accelerations are those of the current state under the inputs last applied.
        """
        if self._output_now is None:
            s = self._s
            r = self._sensor.reading(
                self._steps, self._previous_output_step, (s[IA], s[IB], s[IWA], s[IWB])
            )
            bias = 1.0 + self._params.rope_length_bias
            self._output_now = self._output(r.sample, r.noise, r.status, r.age, bias)
        return self._output_now

    def wind_force(self) -> tuple[float, float]:
        """The wind's force on the load over the last step, steady part plus gust,
        ``(x, y)`` [N]: ground truth for evaluation (a controller never sees it)."""
        p = self._params
        return p.wind_force + self._gust_now[0], p.wind_force_y + self._gust_now[1]

    def true_sway(self) -> tuple[float, float, float, float]:
        """The exact sway now in the contract terms ``(trolley_angle, trolley_rate,
        gantry_angle, gantry_rate)``: what :meth:`true_output` holds, without computing the
        accelerations (the plant node publishes it every step)."""
        s = self._s
        return dynamics.cardan_to_contract(s[IA], s[IB], s[IWA], s[IWB], xp=math)

    def true_output(self) -> PlantOutput:
        """Contract quantities now without the sensor model (exact sway and rope)."""
        s = self._s
        return self._output((s[IA], s[IB], s[IWA], s[IWB]), (0.0, 0.0, 0.0, 0.0))
