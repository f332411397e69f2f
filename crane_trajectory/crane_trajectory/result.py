"""Outcomes of :meth:`~crane_trajectory.Planner.calculate` and
:meth:`~crane_trajectory.OnlineTrajectory.update` (Ruckig's ``Result``).
"""

from __future__ import annotations

import enum
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from crane_trajectory.trajectory import Trajectory


class Result(enum.Enum):
    """Outcome of :meth:`Planner.calculate` / :meth:`OnlineTrajectory.update` (Ruckig-like)."""

    Working = 0  #: online: the move is running
    Finished = 1  #: a plan exists (calculate) / the move has ended (online)
    ErrorInvalidInput = -100  #: start state not admissible (speed over the limit, ...)
    ErrorStartOutsideLimits = -101  #: start position or rope outside the limits
    ErrorTargetOutsideLimits = -102  #: a target outside the travel or rope limits
    ErrorTrajectoryOutsideLimits = -103  #: the move would leave the travel limits
    ErrorLimitsNotMet = -104  #: no design met the force / rate / acceleration limits
    ErrorNumerical = -110  #: an internal failure (reported, never raised)

    @property
    def is_error(self) -> bool:
        return self.value < 0


class Calculation(tuple[Result, "Trajectory | None"]):
    """``(result, trajectory)`` pair with the ``reason`` of an error attached.

    Unpacks like Ruckig's return: ``result, traj = planner.calculate(inp)``.
    """

    _reason: str

    def __new__(
        cls, result: Result, trajectory: Trajectory | None, reason: str = ""
    ) -> Calculation:
        self = super().__new__(cls, (result, trajectory))
        self._reason = reason
        return self

    @property
    def result(self) -> Result:
        return self[0]

    @property
    def trajectory(self) -> Trajectory | None:
        return self[1]

    @property
    def reason(self) -> str:
        """Why the input is infeasible ('' on success)."""
        return self._reason
