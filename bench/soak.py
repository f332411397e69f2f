"""The 10-minute soak: the real-time graph at 500 Hz for 600 s (``make soak``).

Same harness as bench_realtime (``_realtime.py``), default executor. Passes when nothing
was lost on the control path (every plant step answered by the shaper, the trajectory node
and the drive, every force received by the plant, every joystick message received by the
shaper), every toggle of the operator's joystick was answered within 0.5 s, the drive was
never lost, and no node's RSS grew by more than 5 % (and 5 MB) from after warm-up to the
end. Late steps (a force not in by the plant's next tick) are
reported, not failed: they are the machine's load, not a loss. Prints the figures, PASS
or FAIL per check, writes bench/results/soak.json and exits 1 on a failed check.

With ``--rt-priority N`` the stages run SCHED_FIFO as ``crane-bringup --rt-priority N``
starts them (``make soak SOAK_ARGS="--rt-priority 10"``). Issue 18's three checks (late
steps, answers, the plant's loop delay p99) are printed too, as bench_realtime prints them.

Run: ``.venv/bin/python bench/soak.py [SECONDS] [--rt-priority N]`` (default 600 s, the
normal priority).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import _realtime
import bench_realtime

RSS_GROWTH = 0.05
RSS_SLACK_MB = 5.0


def checks(f: dict) -> dict[str, bool]:
    start, end = f["rss_mb"]["start"], f["rss_mb"]["end"]
    flat = all(
        end.get(n) is not None
        and end[n] <= max(start[n] * (1 + RSS_GROWTH), start[n] + RSS_SLACK_MB)
        for n in _realtime.NODES
    )
    cp = f["control_path"]
    steps = cp["plant_steps"]
    return {
        "every state step answered by shaper, trajectory and drive": bool(steps)
        and steps == cp["shaper_steps"] == cp["trajectory_steps"] == cp["drive_steps"],
        "every force reached the plant": cp["plant_forces_received"] == cp["drive_steps"],
        "every joystick message reached the shaper": cp["joysticks_sent"]
        == cp["shaper_joysticks_accepted"],
        "every joystick toggle answered within 0.5 s": f["joystick_to_force_ms"][
            "unanswered_toggles"
        ]
        == 0,
        "drive never lost": cp["drive_lost_events"] == 0,
        "node memory flat": flat,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description="The real-time graph at 500 Hz for a while.")
    parser.add_argument("seconds", nargs="?", type=float, default=600.0)
    parser.add_argument("--rt-priority", type=int, default=0, choices=range(0, 100), metavar="N")
    args = parser.parse_args()
    figures = _realtime.run(args.seconds, 500.0, rt_priority=args.rt_priority)
    _realtime.print_figures("soak", figures)
    figures["issue_18"] = bench_realtime.verdicts(figures)
    result = checks(figures)
    for name, ok in result.items():
        print(f"  {'PASS' if ok else 'FAIL'}: {name}")
    figures["checks"] = result
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "soak.json").write_text(json.dumps(figures, indent=2))
    return 0 if all(result.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
