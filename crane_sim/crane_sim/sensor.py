"""Sway sensor model: a camera on the trolley that sees a reflector on the spreader.

The plant records the true Cardan sway state after every internal step ``dt``. The sensor
takes a sample every ``frame_steps`` internal steps (its frame rate; every step when the
rate is 0) and reports it ``delay_steps`` steps later (its latency); in between it repeats
the newest sample it has. White Gaussian noise of the configured standard deviations is
added once per sample, from a generator seeded by ``sensor_seed``, so a run is
reproducible and asking twice gives the same reading.

Target loss: from ``dropout_start`` for ``dropout_duration`` seconds of plant time the
sensor fails as ``fault`` says: ``lost`` (it knows: status LOST, NaN values), ``nan`` (it
reports fresh samples of NaN) or ``stuck`` (it repeats the last sample before the fault as
if it were fresh).

Each reading carries its status (:data:`FRESH`, :data:`HELD`, :data:`LOST`, the SwayAngle
constants) and its age, the time since its sample was taken.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple, cast

import numpy as np

__all__ = ["FAULTS", "FRESH", "HELD", "LOST", "Reading", "SwaySensor"]

FRESH, HELD, LOST = 0, 1, 2
FAULTS = ("lost", "nan", "stuck")
_NAN4 = (math.nan, math.nan, math.nan, math.nan)


class Reading(NamedTuple):
    """One reading: the Cardan sample ``(alpha, beta, alpha_rate, beta_rate)``, the noise
    to add to the contract values, the status and the age [s]."""

    sample: tuple[float, float, float, float]
    noise: tuple[float, float, float, float]
    status: int
    age: float


class SwaySensor:
    """Frame rate, latency, noise and target loss on the measured sway.

    Parameters
    ----------
    angle_noise, rate_noise
        Standard deviations of the noise on the angles [rad] and on the rates [rad/s].
    latency
        Measurement delay [s], rounded to whole internal steps ``dt``.
    dt
        Internal step of the plant [s].
    seed
        Seed of the noise generator.
    initial
        Cardan sway sample ``(alpha, beta, alpha_rate, beta_rate)`` at time 0.
    rate
        Frame rate [Hz]; 0 samples every internal step.
    dropout_start, dropout_duration
        The fault's window [s of plant time]; a duration of 0 means no fault.
    fault
        One of :data:`FAULTS`.
    """

    def __init__(
        self,
        angle_noise: float,
        rate_noise: float,
        latency: float,
        dt: float,
        seed: int,
        initial: tuple[float, float, float, float],
        *,
        rate: float = 0.0,
        dropout_start: float = 0.0,
        dropout_duration: float = 0.0,
        fault: str = "lost",
    ) -> None:
        if fault not in FAULTS:
            raise ValueError(f"fault={fault!r} is not one of {', '.join(FAULTS)}")
        self.angle_noise = float(angle_noise)
        self.rate_noise = float(rate_noise)
        self.dt = float(dt)
        self.delay_steps = int(round(latency / dt))
        self.frame_steps = max(1, int(round(1.0 / (rate * dt)))) if rate > 0.0 else 1
        self.noisy = self.angle_noise > 0.0 or self.rate_noise > 0.0
        self.dropout = (float(dropout_start), float(dropout_start) + float(dropout_duration))
        self.fault = fault
        self._initial = cast("tuple[float, float, float, float]", tuple(initial))
        depth = self.delay_steps + self.frame_steps
        # history[-1] is the newest internal step; the kernels append to it after each step
        self.history: deque[tuple[float, float, float, float]] | None = None
        if depth > 1:
            self.history = deque([self._initial] * depth, maxlen=depth)
        self._rng = np.random.default_rng(seed)
        self._noise_key = -1
        self._noise = (0.0, 0.0, 0.0, 0.0)
        # (sample, noise) of the last reading before a ``stuck`` fault
        self._stuck: (
            tuple[tuple[float, float, float, float], tuple[float, float, float, float]] | None
        ) = None

    def _sample_step(self, step: int) -> int:
        """Internal step at which the newest sample available at ``step`` was taken."""
        return (step - self.delay_steps) // self.frame_steps * self.frame_steps

    def _noise_for(self, key: int) -> tuple[float, float, float, float]:
        if not self.noisy:
            return (0.0, 0.0, 0.0, 0.0)
        if key != self._noise_key:
            n = self._rng.standard_normal(4)
            sa, sr = self.angle_noise, self.rate_noise
            self._noise = (sa * n[0], sr * n[1], sa * n[2], sr * n[3])
            self._noise_key = key
        return self._noise

    def reading(
        self, step: int, previous_step: int, current: tuple[float, float, float, float]
    ) -> Reading:
        """What the sensor reports at internal ``step``.

        ``previous_step`` is the step of the plant's previous output: a sample first
        available after it is FRESH, an older one HELD. ``current`` is the true sample now.
        """
        j = self._sample_step(step)
        back = step - j
        if self.history is None:
            sample = current
        else:
            sample = self.history[-1 - min(back, len(self.history) - 1)]
        fresh = j + self.delay_steps > previous_step or step == 0
        status = FRESH if fresh else HELD
        age = back * self.dt
        noise = self._noise_for(j)
        lo, hi = self.dropout
        t = step * self.dt
        if lo <= t < hi:
            if self.fault == "lost":
                return Reading(_NAN4, (0.0, 0.0, 0.0, 0.0), LOST, math.nan)
            if self.fault == "nan":
                return Reading(_NAN4, (0.0, 0.0, 0.0, 0.0), status, age)
            if self._stuck is None:
                self._stuck = (sample, noise)
            return Reading(self._stuck[0], self._stuck[1], status, age)
        self._stuck = None
        return Reading(sample, noise, status, age)
