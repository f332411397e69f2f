"""Sway-free, jerk-limited point-to-point crane moves (paper 001 laws, corrected).

The public API, after Ruckig's::

    from crane_trajectory import AxisState, MoveInput, Planner, Result

    result, traj = Planner().calculate(
        MoveInput(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0)
    )
    s = traj.at_time(3.2)  # s.trolley.velocity, s.trolley.angle, ...

Modules: :mod:`~crane_trajectory.inputs` (``MoveInput`` and the limits),
:mod:`~crane_trajectory.result`, :mod:`~crane_trajectory.trajectory` (a planned move),
:mod:`~crane_trajectory.planner` (``Planner``, with the private per-axis module ``_axis``),
:mod:`~crane_trajectory.online` (the cycle-by-cycle stepper); the sway-angle laws and their
design in :mod:`~crane_trajectory.laws`, the nonlinear inverse dynamics in
:mod:`~crane_trajectory.exact`. All pure numpy/scipy; the ROS node is
:mod:`~crane_trajectory.trajectory_node`.
"""

from crane_trajectory.inputs import AxisLimits, AxisState, CraneMasses, HoistLimits, MoveInput
from crane_trajectory.online import OnlineTrajectory
from crane_trajectory.planner import Planner
from crane_trajectory.result import Calculation, Result
from crane_trajectory.trajectory import AxisSample, Sample, SpeedChange, Trajectory

__all__ = [
    "AxisLimits",
    "AxisSample",
    "AxisState",
    "Calculation",
    "CraneMasses",
    "HoistLimits",
    "MoveInput",
    "OnlineTrajectory",
    "Planner",
    "Result",
    "Sample",
    "SpeedChange",
    "Trajectory",
]
