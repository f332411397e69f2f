"""Real time at 500 Hz (paper 001's prototype sampled at 2 ms): latency and jitter.

The four nodes as processes in real-time mode at 500 Hz, a probe node as the operator (see
``_realtime.py`` for what is measured and how). 20 s after a 3 s warm-up, at the normal
priority and with the stages under SCHED_FIFO (crane-bringup's ``--rt-priority``), side by
side in one run, and at 200 Hz and 100 Hz (the scenarios' control rate) at the normal
priority; the EventsExecutor throughout. Targets: joystick -> force p99 under 2 ms
(issue 8); per run, issue 18's late steps under 1 %, every step answered and state ->
force p99 under 2 ms (the loop delay as the plant times it, /diagnostics'
``loop_delay_p99_ms``), and the highest rate that passes all three, for each priority.

Prints the figures and writes bench/results/bench_realtime.json.
Run: ``.venv/bin/python bench/bench_realtime.py [SECONDS]``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import _realtime

#: issue 18's real-time targets: late steps under 1 %, every step answered, state -> force
#: p99 under 2 ms
LATE_MAX = 0.01
STATE_TO_FORCE_P99_MAX_MS = 2.0


def verdicts(f: dict) -> dict[str, bool]:
    """Issue 18's three checks of one run, printed with their figures."""
    # the loop delay as the plant times it (state k published -> force k in): the probe's
    # own figure adds the probe's wake-ups, a process beside the graph
    cp, chain = f["control_path"], f["plant_loop_delay_ms"]
    p99 = float("nan") if chain["p99"] is None else chain["p99"]  # none: no step answered
    steps = cp["plant_steps"]
    late = cp["late_steps"] / steps if steps else 1.0
    answered = min(cp["shaper_steps"], cp["trajectory_steps"], cp["drive_steps"])
    checks = {
        "late": late < LATE_MAX,
        "answered": steps > 0 and answered >= steps and cp["plant_forces_received"] >= steps,
        "p99": p99 < STATE_TO_FORCE_P99_MAX_MS,
    }
    word = {True: "PASS", False: "FAIL"}
    print(
        f"  issue 18: late steps {100 * late:.2f} % (target < {100 * LATE_MAX:g} %) "
        f"{word[checks['late']]}; every step answered ({answered} of {steps}) "
        f"{word[checks['answered']]}; state -> force p99 (the plant's) {p99:.2f} ms (target "
        f"< {STATE_TO_FORCE_P99_MAX_MS:g} ms) {word[checks['p99']]}"
    )
    return checks


#: the SCHED_FIFO priority of the stages in the ``--rt-priority`` runs (crane-bringup's flag)
RT_PRIORITY = 10


def _label(priority: int) -> str:
    return f"--rt-priority {priority}" if priority else "normal priority"


def main() -> None:
    # 20 s a run (4,000 steps at 200 Hz) keeps `make bench` under 10 min: with 30 s it
    # took 10 min 11 s
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    results = {}
    # (rate [Hz], executor, SCHED_FIFO priority of the stages; 0: the normal priority).
    # rclpy's SingleThreadedExecutor at 500 Hz (99.9 % late, issue 8's comparison) gave its
    # place to the stages under SCHED_FIFO, so that `make bench` keeps its time.
    runs = (
        (500.0, "events", 0),
        (500.0, "events", RT_PRIORITY),
        (200.0, "events", 0),
        (100.0, "events", 0),
    )
    held: dict[int, list[float]] = {priority: [] for _, _, priority in runs}
    for rate, executor, priority in runs:
        figures = _realtime.run(duration, rate, executor, rt_priority=priority)
        _realtime.print_figures(f"real-time graph, {executor}, {_label(priority)}", figures)
        figures["issue_18"] = verdicts(figures)
        if all(figures["issue_18"].values()):
            held[priority].append(rate)
        results[f"{executor}@{rate:g}Hz" + (f"+fifo{priority}" if priority else "")] = figures
    for priority, rates in held.items():
        tried = ", ".join(f"{r:g}" for r, _, p in runs if p == priority)
        print(
            f"highest rate held ({_label(priority)}, every check passed): "
            + (f"{max(rates):g} Hz" if rates else f"none of {tried} Hz")
        )
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "bench_realtime.json").write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
