"""The cycle-by-cycle stepper over the planner (Ruckig's ``update()`` loop)."""

from __future__ import annotations

import dataclasses
from typing import Any, cast

from crane_trajectory.inputs import (
    AxisState,
    _positive,
)
from crane_trajectory.planner import Planner
from crane_trajectory.result import Calculation, Result
from crane_trajectory.trajectory import Sample, Trajectory


class OnlineTrajectory:
    """Cycle-by-cycle use of the planner (Ruckig's ``update()`` loop).

    Usage::

        result, traj = planner.calculate(inp)      # check the status first
        online = OnlineTrajectory(planner, traj, dt=0.01)
        while (res := online.update())[0] is Result.Working:
            send(res[1].trolley.velocity, res[1].trolley.acceleration, ...)

    ``update()`` advances by ``dt`` and returns ``(Result.Working | Result.Finished,
    Sample)``. :meth:`set_target` re-plans to new targets and :meth:`stop` to a sway-free
    stop; both switch at the next *junction* at or after the current time: a time where every
    travel axis is between speed changes (no sway) and the rope acceleration is zero, so the
    new plan starts from an exact sway-free state. Until then the old plan runs on (at most
    the rest of the current speed change, i.e. up to one change duration, ~10 s at full
    speed). The same :class:`Planner` serves the offline and the online use.

    Parameters
    ----------
    planner
        The planner used for re-plans.
    trajectory
        The first move (from :meth:`Planner.calculate`), started at time 0.
    dt
        Control period [s].
    """

    def __init__(self, planner: Planner, trajectory: Trajectory, dt: float) -> None:
        _positive("OnlineTrajectory", "dt", dt)
        if not isinstance(trajectory, Trajectory):
            raise ValueError("OnlineTrajectory needs the Trajectory of a successful calculate()")
        self.planner = planner
        self.dt = float(dt)
        self.time = 0.0
        self._segments: list[tuple[float, Trajectory]] = [(0.0, trajectory)]
        self.input = trajectory.input

    @property
    def trajectory(self) -> Trajectory:
        """The plan currently being followed (the last segment)."""
        return self._segments[-1][1]

    @property
    def end_time(self) -> float:
        """Absolute time [s] at which the current plan ends."""
        t0, tr = self._segments[-1]
        return t0 + tr.duration

    def sample_at(self, t: float) -> Sample:
        """The chained plan at absolute time ``t`` [s]."""
        for t0, tr in reversed(self._segments):
            if t >= t0:
                s = tr.at_time(t - t0)
                return dataclasses.replace(s, time=t)
        t0, tr = self._segments[0]
        return dataclasses.replace(tr.at_time(0.0), time=t)

    def update(self) -> tuple[Result, Sample]:
        """Advance one period; return the status and the new sample."""
        self.time += self.dt
        s = self.sample_at(self.time)
        return (Result.Finished if self.time >= self.end_time else Result.Working), s

    def junction(self, after: float) -> float:
        """Earliest absolute time >= ``after`` at which the plan is sway-free and rope-still
        in acceleration (a valid start for a new plan)."""
        t0, tr = self._segments[-1]
        local = max(after - t0, 0.0)
        busy: list[tuple[float, float]] = []
        for ax in tr.axes.values():
            busy += [(ch.start, ch.end) for ch in ax.changes]
        hz = tr.hoist
        for k in range(len(hz.starts)):
            end = hz.starts[k + 1] if k + 1 < len(hz.starts) else hz.duration
            if hz.jerk[k] != 0.0 or hz.accel[k] != 0.0:
                busy.append((float(hz.starts[k]), float(end)))
        t = local
        changed = True
        while changed:
            changed = False
            for a, b in busy:
                if a < t < b - 1e-12:
                    t = b
                    changed = True
        return t0 + t

    def set_target(
        self,
        trolley: float | None = None,
        gantry: float | None = None,
        rope: float | None = None,
        **changes: Any,
    ) -> Calculation:
        """Re-plan to new targets from the next junction (``None``/NaN: stop that axis).

        Other :class:`MoveInput` fields (limits, law, ...) may be changed via ``changes``.
        On an infeasible request the current plan continues and the error is returned.
        """
        tj = self.junction(self.time)
        s = self.sample_at(tj)
        inp = self.input.replace(
            trolley=AxisState(s.trolley.position, s.trolley.velocity),
            gantry=AxisState(s.gantry.position, s.gantry.velocity),
            rope_length=s.rope_length,
            rope_rate=s.rope_rate,
            trolley_target=trolley,
            gantry_target=gantry,
            rope_target=rope,
            **changes,
        )
        calc = self.planner.calculate(inp)
        if not calc.result.is_error:
            self._segments.append((tj, cast(Trajectory, calc.trajectory)))
            self.input = inp
        return calc

    def stop(self) -> Calculation:
        """Sway-free stop as soon as possible (from the next junction)."""
        return self.set_target(None, None, None)
