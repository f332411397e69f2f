"""Real time at 500 Hz (paper 001's prototype sampled at 2 ms): latency and jitter.

The four nodes as processes in real-time mode at 500 Hz, a probe node as the operator (see
``_realtime.py`` for what is measured and how). 60 s after a 3 s warm-up, once per
executor kind (the EventsExecutor, our default, and rclpy's SingleThreadedExecutor), side
by side in one run, and once at 200 Hz for comparison. Target (issue 8): joystick -> force
p99 under 2 ms.

Prints the figures and writes bench/results/bench_realtime.json.
Run: ``.venv/bin/python bench/bench_realtime.py [SECONDS]``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import _realtime


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    results = {}
    for rate, executor in ((500.0, "events"), (500.0, "single_threaded"), (200.0, "events")):
        figures = _realtime.run(duration, rate, executor)
        _realtime.print_figures(f"real-time graph, {executor}", figures)
        results[f"{executor}@{rate:g}Hz"] = figures
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "bench_realtime.json").write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
