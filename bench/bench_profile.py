"""Where a lockstep step's time goes: a cProfile of every process of the graph.

Runs ``crane-bringup koper-demo`` (30 s simulated, recorded, no baseline) with
``CRANE_PROFILE_DIR`` set, so each node, the recorder and the scenario player write a
profile of their spin; then prints, per process, its CPU time per step and the functions
that take most of it (own time), and writes ``bench/results/profile.json`` and
``bench/results/profile.txt``. Profiling slows every call, so the per-step figures are
larger than an unprofiled run's; the shares are what matters.
"""

from __future__ import annotations

import json
import os
import pstats
import random
import subprocess
import sys
import tempfile
from pathlib import Path

from crane_bringup.paths import use_dds_defaults

BIN = Path(sys.executable).parent
RESULTS = Path(__file__).resolve().parent / "results"
SCENARIO, DURATION_S, STEPS = "koper-demo", 30, 3001
TOP = 8


def _where(func: tuple[str, int, str]) -> str:
    path, line, name = func
    parts = Path(path).parts
    short = "/".join(parts[-2:]) if len(parts) >= 2 else path
    return f"{short}:{line}({name})" if line else name


def main() -> int:
    work = Path(tempfile.mkdtemp(prefix="crane-profile-"))
    env = dict(os.environ, CRANE_PROFILE_DIR=str(work / "prof"))
    env.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(101, 200)))
    use_dds_defaults(env)
    cmd = [str(BIN / "crane-bringup"), SCENARIO, "--duration", str(DURATION_S), "--no-compare"]
    cmd += ["--record", str(work / "bag")]
    run = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    if run.returncode != 0:
        print(run.stdout + run.stderr, file=sys.stderr)
        return 1
    report: dict[str, dict] = {}
    lines = [f"{SCENARIO}, {DURATION_S} s simulated ({STEPS} steps), lockstep, recorded"]
    for prof in sorted((work / "prof").glob("*.prof")):
        stats = pstats.Stats(str(prof))
        total = stats.total_tt  # type: ignore[attr-defined]
        rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)  # type: ignore[attr-defined]
        top = [
            {"function": _where(func), "own_s": tt, "share": tt / total, "calls": nc}
            for func, (_cc, nc, tt, _ct, _callers) in rows[:TOP]
        ]
        # cProfile's clock is the wall clock: the spin's time, waiting for messages included
        report[prof.stem] = {"spin_wall_s": total, "us_per_step": 1e6 * total / STEPS, "top": top}
        lines.append(
            f"\n{prof.stem}: {total:.2f} s in its spin (wall, waiting included), "
            f"{1e6 * total / STEPS:.0f} us per step; own time of the top functions:"
        )
        lines += [
            f"  {t['share']:6.1%} {t['own_s']:7.3f} s {t['calls']:>8} calls  {t['function']}"
            for t in top
        ]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "profile.json").write_text(json.dumps(report, indent=2) + "\n")
    (RESULTS / "profile.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"\nwritten: {RESULTS / 'profile.json'}, {RESULTS / 'profile.txt'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
