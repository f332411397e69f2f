"""Metrics of a crane run, per phase of the cycle (pure numpy; live, offline and bag alike).

Definitions (angles are the larger of the trolley and gantry sway at each instant):

* peak sway: max |angle| over the phase [rad];
* residual sway: max |angle| over the last ``residual_window`` seconds of the phase [rad];
* settling time: time from the phase start to the last instant the sway leaves ``band``
  (0.01 rad, the positioning requirement of paper 000) [s], provided it then stays inside
  for at least one sway period (2 pi sqrt(L/g) at the phase's mean rope, the hold) before
  the phase ends; 0 when it never leaves the band; None (printed "-") when it has not
  settled: still outside at the end, or back inside for less than the hold. A swinging
  load passes through zero twice a period, so one sample inside proves nothing;
* peak force: max |drive force| of the trolley and the gantry [N];
* arrival error: for a phase that starts with a move goal, the distance between the goal
  and where the suspension point is at the end of the phase, per goal axis [m].
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

SWAY_BAND_RAD = 0.01  # paper 000: 0.01 rad (about 0.1 m at the load)
RESIDUAL_WINDOW_S = 2.0


@dataclass(frozen=True)
class RunArrays:
    """One run sampled at its state steps (all arrays of the same length), SI units."""

    t: np.ndarray
    trolley_position: np.ndarray
    trolley_velocity: np.ndarray
    gantry_position: np.ndarray
    rope_length: np.ndarray
    trolley_angle: np.ndarray
    gantry_angle: np.ndarray
    trolley_force: np.ndarray
    gantry_force: np.ndarray
    #: the sway sensor's reading and the drive's estimate (trolley plane), where recorded;
    #: ``trolley_angle`` is then the true sway
    measured_trolley_angle: np.ndarray | None = None
    estimated_trolley_angle: np.ndarray | None = None

    @property
    def load_position(self) -> np.ndarray:
        """The container's position along x [m]: trolley + L sin(angle)."""
        return self.trolley_position + self.rope_length * np.sin(self.trolley_angle)

    @property
    def sway(self) -> np.ndarray:
        return np.maximum(np.abs(self.trolley_angle), np.abs(self.gantry_angle))


def sway_period(rope_m: float, g: float = 9.81) -> float:
    """Small-angle period of the pendulum [s]: 2 pi sqrt(L / g)."""
    return 2.0 * math.pi * math.sqrt(max(rope_m, 0.0) / g)


def settling_time(
    t: np.ndarray, sway: np.ndarray, band: float = SWAY_BAND_RAD, hold_s: float = 0.0
) -> float | None:
    """Time from ``t[0]`` until the sway is back inside ``band`` for good [s] (the first
    sample after the last one outside), or None if it has not settled.

    Settled means inside the band from then to the end, and for at least ``hold_s``
    (use one sway period: a swinging load crosses zero twice a period). 0.0 when ``sway``
    never leaves the band.

    Examples
    --------
    >>> t = np.linspace(0.0, 30.0, 3001)
    >>> swinging = 0.06 * np.abs(np.cos(2 * np.pi * t / 9.0))  # zero at the end
    >>> settling_time(t, swinging, 0.01, hold_s=9.0) is None
    True
    >>> decaying = 0.06 * np.exp(-t / 3.0) * np.abs(np.cos(2 * np.pi * t / 9.0))
    >>> round(settling_time(t, decaying, 0.01, hold_s=9.0), 2)
    5.11
    """
    if len(t) == 0:
        return None
    outside = np.nonzero(sway >= band)[0]
    if len(outside) == 0:
        return 0.0
    last = outside[-1]
    if last == len(t) - 1 or t[-1] - t[last + 1] < hold_s:
        return None
    return float(t[last + 1] - t[0])


def phase_metrics(
    run: RunArrays, start: float, end: float, goal: dict[str, float] | None = None
) -> dict[str, Any]:
    sel = (run.t >= start - 1e-9) & (run.t <= end + 1e-9)
    if not np.any(sel):
        return {"start_s": start, "end_s": end, "duration_s": end - start, "samples": 0}
    t, sway = run.t[sel], run.sway[sel]
    tail = t >= t[-1] - RESIDUAL_WINDOW_S
    out: dict[str, Any] = {
        "start_s": float(start),
        "end_s": float(end),
        "duration_s": float(end - start),
        "samples": int(np.count_nonzero(sel)),
        "peak_sway_rad": float(np.max(sway)),
        "residual_sway_rad": float(np.max(sway[tail])),
        "settling_time_s": settling_time(
            t, sway, hold_s=sway_period(float(np.mean(run.rope_length[sel])))
        ),
        "peak_force_n": float(
            max(np.max(np.abs(run.trolley_force[sel])), np.max(np.abs(run.gantry_force[sel])))
        ),
    }
    if goal:
        last = np.nonzero(sel)[0][-1]
        actual = {
            "trolley_position": run.trolley_position[last],
            "gantry_position": run.gantry_position[last],
            "rope_length": run.rope_length[last],
        }
        out["arrival_error_m"] = {
            k: float(abs(actual[k] - v))
            for k, v in goal.items()
            if v is not None and not math.isnan(v)
        }
    return out


def run_metrics(
    run: RunArrays,
    phases: list[tuple[str, float, float]],
    goals_by_time: dict[float, dict[str, float]],
) -> dict[str, Any]:
    """The whole run and each named phase."""
    whole = phase_metrics(
        run, float(run.t[0]) if len(run.t) else 0.0, float(run.t[-1]) if len(run.t) else 0.0
    )
    per_phase = {}
    for name, start, end in phases:
        goal = next((g for t, g in goals_by_time.items() if abs(t - start) < 1e-6), None)
        per_phase[name] = phase_metrics(run, start, end, goal)
    return {"run": whole, "phases": per_phase}


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def to_json(data: Any, indent: int | None = 2) -> str:
    """``data`` as strict JSON: NaN and infinities become ``null`` (a kept goal axis, a
    metric that does not apply), numpy scalars plain numbers, anything else its ``str``.
    Python's ``json`` would write bare ``NaN``, which JSON parsers such as Node's reject.

    >>> to_json({"goal": {"rope_length": float("nan")}, "n": np.int64(3)}, indent=None)
    '{"goal": {"rope_length": null}, "n": 3}'
    """
    return json.dumps(_json_safe(data), indent=indent, allow_nan=False)


def format_summary(title: str, metrics: dict[str, Any]) -> str:
    """The table bringup prints at the end of a run."""

    def fmt(v: Any, spec: str) -> str:
        return "-" if v is None else format(v, spec)

    rows = [("whole run", metrics["run"])] + list(metrics["phases"].items())
    w = max(16, max(len(name) for name, _ in rows) + 2)
    lines = [
        title,
        f"{'phase':<{w}}{'dur [s]':>9}{'peak [rad]':>12}{'last 2 s [rad]':>16}"
        f"{'settle [s]':>12}{'peak F [kN]':>13}{'end error [m]':>15}",
    ]
    for name, m in rows:
        if not m.get("samples"):
            lines.append(f"{name:<{w}}{m['duration_s']:>9.2f}  (no samples)")
            continue
        arrival = m.get("arrival_error_m")
        arr = max(arrival.values()) if arrival else None
        lines.append(
            f"{name:<{w}}{m['duration_s']:>9.2f}{m['peak_sway_rad']:>12.4f}"
            f"{m['residual_sway_rad']:>16.5f}{fmt(m['settling_time_s'], '.2f'):>12}"
            f"{m['peak_force_n'] / 1e3:>13.1f}{fmt(arr, '.4f'):>15}"
        )
    lines += [
        f"sway: the larger of the two planes; last 2 s: its max over the phase's last "
        f"{RESIDUAL_WINDOW_S:g} s;",
        f"settle: back inside {SWAY_BAND_RAD:g} rad for good, held one sway period "
        "(- not settled);",
        "end error: to the phase's goal at the phase's end (the move line: at its arrival)",
    ]
    return "\n".join(lines)


def format_goal(goal: dict[str, Any]) -> str:
    """One line for a move goal of the run, its outcome in words."""
    head = f"  move at t={goal['t_sent']:.2f} s: "
    if "status" in goal:
        message = goal.get("message") or ""
        return head + goal["status"] + (f", {message}" if message else "")
    if goal.get("accepted") is None:
        return head + "never answered by the trajectory node"
    if not goal["accepted"]:
        return head + "rejected by the trajectory node"
    return head + "still running when the run ended (no result)"


@dataclass(frozen=True)
class StepTiming:
    """How well a run kept its clock (from bringup's side and the plant's own counters).

    ``late_steps``: real time, steps whose drive force had not come by the next tick (the
    plant applied the previous force for one more period); lockstep, steps that timed out
    waiting for it. ``missed_steps``: state steps that no drive force answered at all.
    ``real_time_factor``: simulated seconds per wall second while stepping.
    ``loop_delay_p99_ms``: the plant's own loop delay (state k published -> drive force k
    received, its /diagnostics ``loop_delay_p99_ms``), None when it was not reported.
    """

    steps: int
    late_steps: int | None  # None: the plant's counters never came
    missed_steps: int
    simulated_s: float
    stepping_wall_s: float
    loop_delay_p99_ms: float | None = None

    @property
    def real_time_factor(self) -> float:
        return self.simulated_s / self.stepping_wall_s if self.stepping_wall_s > 0 else math.nan

    def as_dict(self) -> dict[str, Any]:
        return {
            "steps": self.steps,
            "late_steps": self.late_steps,
            "missed_steps": self.missed_steps,
            "simulated_s": self.simulated_s,
            "stepping_wall_s": self.stepping_wall_s,
            "real_time_factor": self.real_time_factor,
            "loop_delay_p99_ms": self.loop_delay_p99_ms,
        }


def step_timing(
    t: np.ndarray,
    answered: np.ndarray,
    late_steps: int | None,
    stepping_wall_s: float,
    loop_delay_p99_ms: float | None = None,
) -> StepTiming:
    """:class:`StepTiming` of a run: ``t`` the state steps' times [s], ``answered`` whether a
    drive force with that stamp arrived. The last step is excluded from the missed count: a
    run that ends may stop before the drive's answer to it is read."""
    t = np.asarray(t, dtype=float)
    answered = np.asarray(answered, dtype=bool)
    missed = int(np.count_nonzero(~answered[:-1])) if len(answered) > 1 else 0
    return StepTiming(
        steps=len(t),
        late_steps=late_steps,
        missed_steps=missed,
        simulated_s=float(t[-1] - t[0]) if len(t) > 1 else 0.0,
        stepping_wall_s=stepping_wall_s,
        loop_delay_p99_ms=loop_delay_p99_ms,
    )


class FallingBehind:
    """Tells, while a real-time run goes on, when its steps come late.

    Fed the plant's counters as its /diagnostics status reports them (``steps`` and
    ``late_steps``, about once a second), :meth:`check` returns a warning when more than
    ``late_fraction`` of the steps of the last ``window_s`` [s, wall] were late, at most
    once a window; the run's summary gives the whole run's count. ``rate_hz`` is the
    control rate, named in the warning.

    Examples
    --------
    >>> watch = FallingBehind(500.0, window_s=5.0)
    >>> watch.check({"steps": "1000", "late_steps": "0"}, 0.0) is None
    True
    >>> print(watch.check({"steps": "3500", "late_steps": "400"}, 5.0))
    400 of the last 2500 steps were late (16.0 %): this machine does not keep up with 500 Hz
    """

    def __init__(self, rate_hz: float, window_s: float = 5.0, late_fraction: float = 0.01) -> None:
        self.rate_hz = rate_hz
        self.window_s = window_s
        self.late_fraction = late_fraction
        self._start: tuple[float, int, int] | None = None  # (wall, steps, late) of the window

    def check(self, counters: dict[str, str] | None, now_s: float) -> str | None:
        if not counters or "steps" not in counters or "late_steps" not in counters:
            return None
        steps, late = int(counters["steps"]), int(counters["late_steps"])
        if self._start is None:
            self._start = (now_s, steps, late)
            return None
        t0, steps0, late0 = self._start
        if now_s - t0 < self.window_s:
            return None
        self._start = (now_s, steps, late)
        n, k = steps - steps0, late - late0
        if n <= 0 or k <= self.late_fraction * n:
            return None
        return (
            f"{k} of the last {n} steps were late ({100.0 * k / n:.1f} %): this machine does "
            f"not keep up with {self.rate_hz:g} Hz"
        )


def format_timing(timing: StepTiming, real_time: bool) -> str:
    """The timing line of the summary, and a WARNING line when a step was late or missed
    or a real-time run fell behind the wall clock (by more than 2 %)."""
    late = "?" if timing.late_steps is None else str(timing.late_steps)
    late_what = "late" if real_time else "timed out"
    line = (
        f"  timing: {timing.steps} steps, {late} {late_what}, {timing.missed_steps} "
        f"unanswered; {timing.real_time_factor:.2f}x real time"
    )
    if timing.loop_delay_p99_ms is not None:
        line += f"; loop delay p99 {timing.loop_delay_p99_ms:.2f} ms"
    problems = []
    if timing.late_steps:
        problems.append(f"{timing.late_steps} steps {late_what}")
    if timing.late_steps is None:
        problems.append("the plant's step counters never came")
    if timing.missed_steps:
        problems.append(f"{timing.missed_steps} steps no drive force answered")
    if real_time and timing.real_time_factor < 0.98:
        problems.append(f"the run fell behind the wall clock ({timing.real_time_factor:.2f}x)")
    if problems:
        clean = "an undisturbed real-time run" if real_time else "a clean lockstep run"
        line += f"\n  WARNING: {'; '.join(problems)} (the figures above are not those of {clean})"
    return line


# A fault stop (a node died mid-run) is over when every travel speed has stayed under
# REST_SPEED_M_S for FAULT_SETTLE_S simulated seconds; it is given up FAULT_MAX_S after the
# fault. The rest speed allows for a quick-stopped drive that gives way to the swinging load.
REST_SPEED_M_S = 0.05
FAULT_SETTLE_S = 5.0
FAULT_MAX_S = 60.0


@dataclass
class FaultStopWatch:
    """Follows the crane after a fault until it is at rest, reading only new samples."""

    t_fault: float
    rest_speed: float = REST_SPEED_M_S
    settle_s: float = FAULT_SETTLE_S
    max_s: float = FAULT_MAX_S
    rest_since: float | None = None  # sim time from which every speed stayed at rest [s]
    last_t: float | None = None
    _seen: int = 0

    def update(self, t: list[float], *speeds: list[float]) -> bool:
        """Feed the run's samples so far (time and each axis's speed); True once done."""
        for i in range(self._seen, len(t)):
            if t[i] < self.t_fault:
                continue
            self.last_t = t[i]
            if max(abs(v[i]) for v in speeds) < self.rest_speed:
                if self.rest_since is None:
                    self.rest_since = t[i]
            else:
                self.rest_since = None
        self._seen = len(t)
        return self.at_rest or self.given_up

    @property
    def at_rest(self) -> bool:
        return (
            self.rest_since is not None
            and self.last_t is not None
            and self.last_t - self.rest_since >= self.settle_s - 1e-9
        )

    @property
    def given_up(self) -> bool:
        return self.last_t is not None and self.last_t - self.t_fault >= self.max_s - 1e-9


def fault_stop_metrics(run: RunArrays, watch: FaultStopWatch) -> dict[str, Any]:
    """How the crane stopped after the fault at ``watch.t_fault``.

    ``residual_sway_rad`` is the max sway over the rest window (from when the crane came to
    rest to the end), ``peak_sway_rad`` the max from the fault on.
    """
    after = run.t >= watch.t_fault - 1e-9
    out: dict[str, Any] = {
        "fault_at_s": float(watch.t_fault),
        "at_rest": watch.at_rest,
        "stopped_after_s": None,
        "peak_sway_rad": float(np.max(run.sway[after])) if np.any(after) else None,
        "residual_sway_rad": None,
        "trolley_position_m": float(run.trolley_position[-1]) if len(run.t) else None,
    }
    rest_since = watch.rest_since  # set whenever at_rest
    if watch.at_rest and rest_since is not None:
        rest = run.t >= rest_since - 1e-9
        out["stopped_after_s"] = float(rest_since - watch.t_fault)
        out["residual_sway_rad"] = float(np.max(run.sway[rest]))
    return out


def format_fault_stop(m: dict[str, Any]) -> str:
    if not m["at_rest"]:
        return (
            f"fault stop: the crane did not come to rest within {FAULT_MAX_S:g} s of the fault "
            f"at t={m['fault_at_s']:.2f} s (peak sway {m['peak_sway_rad']:.4f} rad)"
        )
    return (
        f"fault stop: at rest {m['stopped_after_s']:.2f} s after the fault at "
        f"t={m['fault_at_s']:.2f} s; residual sway {m['residual_sway_rad']:.2e} rad over the "
        f"last {FAULT_SETTLE_S:g} s (peak {m['peak_sway_rad']:.4f} rad after the fault), "
        f"trolley at {m['trolley_position_m']:.3f} m"
    )
