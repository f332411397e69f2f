"""Named limit sets for the paper 001 cases, shared by the tests and the benchmark.

Paper 000 Table 1's trolley (M = 25 t, m = 30 t, F = 20 kN) with the force-rate limit of
paper 001 made a parameter (here 20 kN/s), the travel range -17 m .. 37 m; a gantry with
its own limits; the hoist a little inside the plant winch's 2 m/s and 1 m/s^2, so that the
winch-lag lead term of a test never clips.
"""

from __future__ import annotations

from crane_trajectory.inputs import AxisLimits, HoistLimits

PAPER_TROLLEY = AxisLimits(
    max_velocity=2.0,
    max_force=20_000.0,
    max_force_rate=20_000.0,
    min_position=-17.0,
    max_position=37.0,
)
PAPER_GANTRY = AxisLimits(
    max_velocity=0.75,
    max_force=60_000.0,
    max_force_rate=100_000.0,
    min_position=-50.0,
    max_position=50.0,
)
PAPER_HOIST = HoistLimits(max_rate=1.8, max_accel=0.8, max_jerk=1.6)
