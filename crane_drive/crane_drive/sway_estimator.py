"""Per-axis sway estimator: a Kalman filter with a disturbance state and latency rollback.

State :math:`z = (\\theta, \\dot\\theta, w)`: the rope angle [rad], its rate [rad/s] and the
horizontal force per unit load mass on the load [m/s^2] (wind, and whatever the model
misses), a random walk. The input is the suspension point's acceleration, known from the
drive (the change of the measured speed over the control period); rope length and rate are
scheduled from the hoist. The model is :mod:`crane_drive.pendulum`.

A camera sees the sway late (its latency) and seldom (its frame rate). Each control step
the filter predicts one period ahead; a measurement taken at ``sample_time_s`` is applied
where it belongs: the filter rolls back to the stored step at that time, updates there and
re-predicts to now with the stored inputs. The estimate between frames and over the latency
is therefore the model's prediction from the newest information, the best a linear filter
can do, not a held or delayed value.

Measurements are screened: NaN or infinite values and lost-target readings are not used
(counted); an innovation beyond ``gate_sigma`` standard deviations is an outlier (counted
and not used); a reading that repeats to 1e-12 rad while noise is expected is a stuck
sensor. After ``relock_after`` outliers in a row the filter's covariance is widened so that
it can lock on again (a long dropout may have left it far off). :meth:`SwayEstimator.health`
says whether the estimate can be used for control.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from crane_drive.pendulum import pendulum_step

_dot = np.dot

__all__ = ["EstimatorHealth", "EstimatorParams", "MeasurementStatus", "SwayEstimator"]


class MeasurementStatus(enum.IntEnum):
    """How a sway reading came about (the ``status`` field of SwayAngle)."""

    FRESH = 0  #: a new camera sample
    HELD = 1  #: the previous sample repeated (between frames)
    LOST = 2  #: the target is not seen; the values are NaN


class EstimatorHealth(enum.StrEnum):
    """Whether the estimate can be used for control, and if not, why."""

    OK = "ok"
    NO_MEASUREMENT = "no_measurement"  #: none yet, or the newest is older than max_age_s
    OUTLIERS = "outliers"  #: the recent measurements disagree with the model
    STUCK = "stuck"  #: the sensor repeats one value


@dataclass(frozen=True)
class EstimatorParams:
    """Tuning of :class:`SwayEstimator` (SI units)."""

    gravity_m_s2: float = 9.81
    angle_noise_rad: float = 1e-3  #: std of the measured angle's noise
    #: white acceleration noise on the angle's rate [(rad/s^2)^2 s]: what the model misses
    rate_noise_psd: float = 1e-5
    #: random-walk intensity of the disturbance [(m/s^2)^2 / s]: the gusts' own, 2 sigma^2 / tau
    #: for 1.5 kN std on 30 t over 3 s (measured better on the gusty hold at 10-30 m than
    #: the 3e-4 the gains were first tuned with: rms 0.056/0.093/0.111 m against
    #: 0.069/0.127/0.138 m, every other figure of bench_sway_control unchanged)
    disturbance_psd: float = 1.7e-3
    gate_sigma: float = 6.0  #: innovations beyond this many standard deviations are outliers
    relock_after: int = 6  #: outliers in a row after which the covariance is widened
    stuck_after: int = 4  #: identical fresh readings in a row that make a stuck sensor
    max_age_s: float = 0.5  #: no accepted measurement for this long: NO_MEASUREMENT
    history_s: float = 1.0  #: how far back a measurement may be applied
    initial_angle_std_rad: float = 0.1
    initial_rate_std_rad_s: float = 0.1
    initial_disturbance_std_m_s2: float = 0.2


@dataclass
class EstimatorCounters:
    accepted: int = 0
    held: int = 0
    lost: int = 0
    non_finite: int = 0
    outliers: int = 0
    too_old: int = 0
    stuck: int = 0
    relocks: int = 0

    def as_dict(self) -> dict[str, int]:
        return {f"estimator_{k}": v for k, v in vars(self).items()}


class _Step:
    """One stored control step: its time, the inputs that led to it, the posterior.

    ``z`` is a tuple of floats and ``p`` an array that nothing changes in place (every
    update makes new ones), so a step and the filter can share them without copies.
    """

    __slots__ = ("t", "u", "rope", "rope_rate", "dt", "z", "p")

    def __init__(
        self,
        t: float,
        u: float,
        rope: float,
        rope_rate: float,
        dt: float,
        z: tuple[float, float, float],
        p: npt.NDArray[np.float64],
    ) -> None:
        self.t, self.u = t, u  # time [s], the mean acceleration over the step [m/s^2]
        # the rope at the step's start [m], its rate [m/s], the step's length [s]
        self.rope, self.rope_rate, self.dt = rope, rope_rate, dt
        self.z, self.p = z, p  # posterior at t


class SwayEstimator:
    """Kalman filter of one sway plane (module docstring).

    Examples
    --------
    A load swinging freely at 0.02 rad under a 10 m rope, seen at 20 Hz with 50 ms latency
    and no noise, controlled at 100 Hz:

    >>> import math
    >>> est = SwayEstimator(EstimatorParams(angle_noise_rad=1e-3))
    >>> w = math.sqrt(9.81 / 10.0)
    >>> for k in range(1001):
    ...     t = k * 0.01
    ...     est.predict(t, 0.0, 10.0, 0.0)
    ...     if k % 5 == 0 and t >= 0.05:
    ...         _ = est.measure(t - 0.05, 0.02 * math.cos(w * (t - 0.05)))
    >>> abs(est.angle - 0.02 * math.cos(w * 10.0)) < 1e-3, est.health().value
    (True, 'ok')
    """

    def __init__(self, params: EstimatorParams | None = None) -> None:
        self.params = params or EstimatorParams()
        self.counters = EstimatorCounters()
        self._steps: deque[_Step] = deque()
        self._cache: dict[
            tuple[float, float, float], tuple[np.ndarray, np.ndarray, np.ndarray]
        ] = {}
        # (theta, theta_rate, w) as floats: read every step, where numpy scalars cost most
        self._z: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._p = self._initial_covariance()
        self._t: float | None = None
        self._last_accept_t: float | None = None
        self._outliers_in_row = 0
        self._last_fresh: float | None = None
        self._same_in_row = 0

    def _initial_covariance(self) -> np.ndarray:
        p = self.params
        return np.diag(
            [
                p.initial_angle_std_rad**2,
                p.initial_rate_std_rad_s**2,
                p.initial_disturbance_std_m_s2**2,
            ]
        )

    # ---------------------------------------------------------------- estimate
    @property
    def angle(self) -> float:
        """Estimated rope angle now [rad]."""
        return self._z[0]

    @property
    def rate(self) -> float:
        """Estimated angle rate now [rad/s]."""
        return self._z[1]

    @property
    def disturbance(self) -> float:
        """Estimated horizontal force per unit load mass on the load [m/s^2]."""
        return self._z[2]

    @property
    def angle_std(self) -> float:
        """Standard deviation of the angle estimate [rad]."""
        return math.sqrt(max(float(self._p[0, 0]), 0.0))

    def health(self, now_s: float | None = None) -> EstimatorHealth:
        """Whether the estimate at ``now_s`` (default: the last predicted time) is usable."""
        now = self._t if now_s is None else now_s
        if self._stuck:
            return EstimatorHealth.STUCK
        if self._outliers_in_row >= 2:
            return EstimatorHealth.OUTLIERS
        if (
            self._last_accept_t is None
            or now is None
            or now - self._last_accept_t > self.params.max_age_s
        ):
            return EstimatorHealth.NO_MEASUREMENT
        return EstimatorHealth.OK

    @property
    def _stuck(self) -> bool:
        """``stuck_after`` identical fresh readings in a row."""
        return self._same_in_row > 0 and self._same_in_row >= self.params.stuck_after - 1

    # ------------------------------------------------------------------ model
    def _transition(self, rope: float, rope_rate: float, dt: float) -> tuple[np.ndarray, ...]:
        """Linearized transition (about theta = 0), its transpose and the process noise of
        one step.

        :math:`\\Phi = I + Ah + A^2h^2/2 + A^3h^3/6` of
        :math:`A = [[0, 1, 0], [a, b, c], [0, 0, 0]]`, :math:`a = -g/L`,
        :math:`b = -2\\dot L/L`, :math:`c = 1/L`, written out (a control step is a few
        hundredths of the sway period, so the fourth-order term is below 1e-7). Cached: a
        rollback and a constant rope reuse the same steps.
        """
        key = (rope, rope_rate, dt)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        g = self.params.gravity_m_s2
        a, b, c = -g / rope, -2.0 * rope_rate / rope, 1.0 / rope
        h = dt
        h2, h3 = h * h / 2.0, h * h * h / 6.0
        # rows of A^2 and A^3 (their last rows are zero)
        a2_0 = (a, b, c)
        a2_1 = (a * b, a + b * b, b * c)
        a3_0 = a2_1
        a3_1 = ((a + b * b) * a, a * b + (a + b * b) * b, (a + b * b) * c)
        phi = np.array(
            [
                [
                    1.0 + a2_0[0] * h2 + a3_0[0] * h3,
                    h + a2_0[1] * h2 + a3_0[1] * h3,
                    a2_0[2] * h2 + a3_0[2] * h3,
                ],
                [
                    a * h + a2_1[0] * h2 + a3_1[0] * h3,
                    1.0 + b * h + a2_1[1] * h2 + a3_1[1] * h3,
                    c * h + a2_1[2] * h2 + a3_1[2] * h3,
                ],
                [0.0, 0.0, 1.0],
            ]
        )
        qr, qw = self.params.rate_noise_psd, self.params.disturbance_psd
        # Q of white noise on the rate and on w, to second order in dt
        q = np.array(
            [
                [qr * dt**3 / 3.0, qr * dt**2 / 2.0, 0.0],
                [qr * dt**2 / 2.0, qr * dt + qw * dt**3 * c * c / 3.0, qw * dt**2 * c / 2.0],
                [0.0, qw * dt**2 * c / 2.0, qw * dt],
            ]
        )
        if len(self._cache) > 256:
            self._cache.clear()
        hit = self._cache[key] = (phi, phi.T, q)
        return hit

    def _propagate(
        self,
        z: tuple[float, float, float],
        p: npt.NDArray[np.float64],
        u: float,
        rope: float,
        rope_rate: float,
        dt: float,
    ) -> tuple[tuple[float, float, float], npt.NDArray[np.float64]]:
        w = z[2]
        th, om = pendulum_step(z[0], z[1], u, u, w, rope, rope_rate, self.params.gravity_m_s2, dt)
        phi, phi_t, q = self._transition(rope + 0.5 * rope_rate * dt, rope_rate, dt)
        # numpy (BLAS) on purpose: its 3x3 products are fused multiply-adds, which plain
        # floats cannot reproduce to the bit. np.dot is the same gemm as the @ it replaces
        # (equal to the bit), with less overhead per call.
        return (th, om, w), _dot(_dot(phi, p), phi_t) + q

    def predict(self, t_s: float, accel_m_s2: float, rope_m: float, rope_rate_m_s: float) -> None:
        """Advance the estimate to ``t_s`` [s].

        ``accel_m_s2`` is the suspension point's mean acceleration since the previous call
        (the change of the measured speed over the step: drive forces are held over a step,
        so it is nearly constant); ``rope_m`` and ``rope_rate_m_s`` are the rope at ``t_s``.
        The first call only sets the time.
        """
        if self._t is None:
            self._t = t_s
            self._steps.append(_Step(t_s, accel_m_s2, rope_m, rope_rate_m_s, 0.0, self._z, self._p))
            return
        if t_s <= self._t:
            return
        dt = t_s - self._t
        rope0 = rope_m - rope_rate_m_s * dt  # the step's rope at its start
        self._z, self._p = self._propagate(self._z, self._p, accel_m_s2, rope0, rope_rate_m_s, dt)
        self._t = t_s
        self._steps.append(_Step(t_s, accel_m_s2, rope0, rope_rate_m_s, dt, self._z, self._p))
        while self._steps[0].t < t_s - self.params.history_s:
            self._steps.popleft()

    # ------------------------------------------------------------ measurement
    def measure(
        self,
        sample_time_s: float,
        angle_rad: float,
        status: MeasurementStatus = MeasurementStatus.FRESH,
    ) -> str:
        """Apply a reading taken at ``sample_time_s``; returns what became of it.

        ``"accepted"``, ``"held"`` (not used: it repeats an earlier sample), ``"lost"``,
        ``"non_finite"``, ``"outlier"``, ``"too_old"`` (before the stored history) or
        ``"stuck"``.
        """
        c = self.counters
        if status is MeasurementStatus.HELD:
            c.held += 1
            return "held"
        if status is MeasurementStatus.LOST:
            c.lost += 1
            return "lost"
        if not (math.isfinite(angle_rad) and math.isfinite(sample_time_s)):
            c.non_finite += 1
            return "non_finite"
        # A live camera's noise never repeats a reading to 1e-12 rad; a frozen one does.
        # Repeats count as stuck only while the model says the load moves.
        repeat = self._last_fresh is not None and abs(angle_rad - self._last_fresh) < 1e-12
        self._last_fresh = angle_rad
        moving = abs(self.rate) > 3.0 * math.sqrt(max(float(self._p[1, 1]), 0.0)) + 1e-3
        self._same_in_row = self._same_in_row + 1 if repeat and moving else 0
        if self._stuck:
            c.stuck += 1
            return "stuck"
        index = self._find(sample_time_s)
        if index is None:
            c.too_old += 1
            return "too_old"
        base = self._steps[index]
        z = base.z
        p00, p01, p02, p10, p11, p12, p20, p21, p22 = base.p.ravel().tolist()
        r = self.params.angle_noise_rad**2 + 1e-12
        s = p00 + r
        nu = angle_rad - z[0]
        if nu * nu > self.params.gate_sigma**2 * s:
            c.outliers += 1
            self._outliers_in_row += 1
            if self._outliers_in_row >= self.params.relock_after:
                self._relock()
            return "outlier"
        self._outliers_in_row = 0
        # The Kalman update, element by element as numpy would do it (gain = P[:, 0] / s,
        # z + gain nu, P - outer(gain, P[0, :]), then (P + P^T) / 2): the same operations
        # on the same floats, without numpy's cost per call on 3-vectors.
        g0, g1, g2 = p00 / s, p10 / s, p20 / s
        z = (z[0] + g0 * nu, z[1] + g1 * nu, z[2] + g2 * nu)
        m00, m01, m02 = p00 - g0 * p00, p01 - g0 * p01, p02 - g0 * p02
        m10, m11, m12 = p10 - g1 * p00, p11 - g1 * p01, p12 - g1 * p02
        m20, m21, m22 = p20 - g2 * p00, p21 - g2 * p01, p22 - g2 * p02
        s01, s02, s12 = 0.5 * (m01 + m10), 0.5 * (m02 + m20), 0.5 * (m12 + m21)
        p = np.array(
            [0.5 * (m00 + m00), s01, s02, s01, 0.5 * (m11 + m11), s12, s02, s12, 0.5 * (m22 + m22)]
        ).reshape(3, 3)
        base.z, base.p = z, p
        for k in range(index + 1, len(self._steps)):
            step, prev = self._steps[k], self._steps[k - 1]
            step.z, step.p = self._propagate(
                prev.z, prev.p, step.u, step.rope, step.rope_rate, step.dt
            )
        last = self._steps[-1]
        self._z, self._p = last.z, last.p
        self._last_accept_t = self._t
        c.accepted += 1
        return "accepted"

    def _find(self, t_s: float) -> int | None:
        """Index of the stored step nearest ``t_s``, within half a step, else None."""
        steps = self._steps
        if not steps:
            return None
        for k in range(len(steps) - 1, -1, -1):
            step = steps[k]
            half = 0.5 * (step.dt if step.dt > 0.0 else 1e-3) + 1e-9
            if abs(step.t - t_s) <= half:
                return k
            if step.t < t_s:
                return None
        return None

    def _relock(self) -> None:
        """Widen the covariance around the current estimate so that it can lock on again."""
        self.counters.relocks += 1
        self._outliers_in_row = 0
        p0 = self._initial_covariance()
        for step in self._steps:
            step.p = p0
        self._p = p0

    def reset(self) -> None:
        """Forget the estimate (as new); the counters go on, as /diagnostics counts do."""
        counters = self.counters
        self.__init__(self.params)  # type: ignore[misc]  # re-runs this class's own __init__
        self.counters = counters
