"""Stepping time of the offline runner: koper-demo through the cores in one loop, no bag.

``crane-offline koper-demo --no-compare`` runs the ship-to-shore cycle (110 s simulated,
11001 control steps of 10 ms) through the same plant, shaper, trajectory and drive cores
the live graph uses. This measures the loop of ``run_offline`` alone (its ``timing``: not
the imports, the cores' set-up or the metrics), without a bag, the best of a few runs (the
machine is shared: the minimum is the cost), and its split by stage: the plant (outputs
and integration), the shaper, the trajectory, the drive bridge, and the rest (scenario
actions and the log). Target (issue 14): stepping <= 1 s wall on a 2-core machine.

Run: ``python bench/bench_offline.py``; writes ``bench/results/bench_offline.json``.
"""

from __future__ import annotations

import json
import platform
import tempfile
from pathlib import Path

from crane_bringup import graph, paths
from crane_bringup.offline import run_offline
from crane_bringup.scenario import load

SCENARIO = "koper-demo"
RUNS = 3
TARGET_S = 1.0  # stepping wall time (issue 14) [s]
STAGES = ("plant", "shaper", "trajectory", "drive", "rest")
RESULTS = Path(__file__).resolve().parent / "results" / "bench_offline.json"


def main() -> None:
    scenario = load(paths.scenario_path(SCENARIO))
    graph.check_inputs(scenario, None, paths.default_params_file())
    runs: list[dict[str, float]] = []
    with tempfile.TemporaryDirectory(prefix="bench-offline-") as work:
        run_file = graph.write_run_params(Path(work) / "run.yaml", scenario, lockstep=True)
        files = [paths.default_params_file(), run_file]
        for _ in range(RUNS):
            timing: dict[str, float] = {}
            run_offline(scenario, files, None, timing=timing)
            runs.append(timing)
    best = min(runs, key=lambda r: r["stepping"])
    steps = scenario.steps + 1
    verdict = "PASS" if best["stepping"] <= TARGET_S else "FAIL"
    print(
        f"offline {SCENARIO}, no bag: stepping {best['stepping']:.2f} s wall for {steps} steps "
        f"({1e6 * best['stepping'] / steps:.0f} us a step; target <= {TARGET_S:g} s: "
        f"{verdict}; the best of {RUNS})"
    )
    print(
        "  by stage: "
        + ", ".join(
            f"{stage} {best[stage]:.2f} s ({100 * best[stage] / best['stepping']:.0f} %)"
            for stage in STAGES
        )
    )
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(
        json.dumps(
            {
                "scenario": SCENARIO,
                "steps": steps,
                "target_stepping_s": TARGET_S,
                "pass": verdict == "PASS",
                "best": best,
                "runs": runs,
                "machine": platform.platform(),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
