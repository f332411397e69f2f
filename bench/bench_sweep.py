"""Benchmark of crane-sweep: local parallel speed-up, per-case overhead, the two campaigns.

1. Speed-up: the same 16-case campaign (paper-000, 10 s, 4 shapers x 4 rope errors) on a
   LocalCluster of 1 worker and of 2, one after the other in this run; cases per second of
   each once the cluster is up (and over the whole campaign) and their ratio (target
   >= 1.8x on 2 cores), and the tables equal.
2. Overhead: with 1 worker, the campaign's wall time between the cluster's start and its
   close beyond the sum of its cases' own wall times (scheduling, results, a row file),
   per case; the fixed start and close are reported on their own.
3. The two shipped campaigns at a small size, their worst-case tables printed:
   ``shaper-rope-error`` (5 shapers incl. none x 5 rope errors) and ``wind-rope-payload``
   (open vs closed loop x gusts x rope, payload at its default).

Writes ``bench/results/bench_sweep.json`` and each campaign's table under
``build/bench-sweep/``.
"""

from __future__ import annotations

import json
import pathlib
import shutil
import time

from crane_bringup import paths
from crane_bringup.scenario import load
from crane_bringup.sweep import (
    METRICS,
    check_campaign,
    load_table,
    parse_vary,
    plan_cases,
    run_campaign,
)
from crane_bringup.sweep_cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
WORK = ROOT / "build" / "bench-sweep"
ROWS: list[dict] = []


def report(name: str, value: float, target: str, ok: bool | None, unit: str = "") -> None:
    ROWS.append({"figure": name, "value": value, "unit": unit, "target": target, "met": ok})
    verdict = "" if ok is None else ("PASS" if ok else "MISS")
    print(f"  {name:<52} {value:>10.4g} {unit:<8} target {target:<10} {verdict}")


def campaign(out: pathlib.Path, *args: str) -> float:
    shutil.rmtree(out, ignore_errors=True)
    started = time.perf_counter()
    code = main([*args, "--out", str(out), "--no-progress"])
    if code != 0:
        raise SystemExit(f"crane-sweep {' '.join(args)} exited {code}")
    return time.perf_counter() - started


def timed_run(out: pathlib.Path, workers: int):
    """The 16-case speed-up campaign through the API: (wall s, CampaignRun)."""
    shutil.rmtree(out, ignore_errors=True)
    base = load(paths.scenario_path("paper-000"))
    varies = [parse_vary("duration=10"), parse_vary("shaper.kind=zv,zvd,ei,mzv")]
    varies.append(parse_vary("sim.rope_length_bias=-0.2:0.2:4"))
    cases = plan_cases(varies)
    check_campaign(base, cases)
    started = time.perf_counter()
    status = run_campaign(base, cases, out, workers=workers, progress=False)
    return time.perf_counter() - started, status


def main_bench() -> None:
    WORK.mkdir(parents=True, exist_ok=True)
    print("== speed-up: 16 cases (paper-000, 10 s), 1 worker then 2 workers, one run")
    wall_1, s1 = timed_run(WORK / "w1", 1)
    wall_2, s2 = timed_run(WORK / "w2", 2)
    t1, t2 = load_table(WORK / "w1"), load_table(WORK / "w2")
    cols = ["case_id", *METRICS]
    same = t1[cols].equals(t2[cols])
    n = len(t1)
    report("cluster start (workers up, cores imported), 1 worker", s1.startup_s, "-", None, "s")
    report("cluster start, 2 workers", s2.startup_s, "-", None, "s")
    steady_1 = n / (wall_1 - s1.startup_s - s1.finish_s)
    steady_2 = n / (wall_2 - s2.startup_s - s2.finish_s)
    report("cases per second between start and close, 1 worker", steady_1, "-", None, "case/s")
    report("cases per second between start and close, 2 workers", steady_2, "-", None, "case/s")
    ratio = steady_2 / steady_1
    report("speed-up 2 workers / 1 (between start and close)", ratio, ">= 1.8", ratio >= 1.8, "x")
    whole = (n / wall_2) / (n / wall_1)
    report("speed-up 2 workers / 1 (whole campaign)", whole, "-", None, "x")
    report("tables of 1 and 2 workers equal (metrics)", float(same), "1", same)
    own = float(t1["wall_s"].sum())
    report("cluster close and table, 1 worker", s1.finish_s, "-", None, "s")
    overhead = (wall_1 - s1.startup_s - s1.finish_s - own) / n  # scheduling, a row file
    report("overhead per case beyond its own run, 1 worker", 1e3 * overhead, "-", None, "ms")
    share = 100 * overhead / (own / n)
    report("overhead / mean case wall time", share, "<= 5", share <= 5.0, "%")

    print("== campaign shaper-rope-error (small)")
    wall = campaign(
        WORK / "shaper-rope-error",
        "--campaign", "shaper-rope-error",
        "--vary", "shaper.kind=none,zv,zvd,zvdd,ei",
        "--vary", "sim.rope_length_bias=-0.3:0.3:5",
    )  # fmt: skip
    report("shaper-rope-error, 25 cases, wall", wall, "-", None, "s")
    print("== campaign wind-rope-payload (small)")
    wall = campaign(
        WORK / "wind-rope-payload",
        "--campaign", "wind-rope-payload",
        "--vary", "crane.payload_mass=30000",
    )  # fmt: skip
    report("wind-rope-payload, 8 cases, wall", wall, "-", None, "s")
    table = load_table(WORK / "wind-rope-payload")
    keys = ["sim.wind_gust_std", "initial.rope_length"]
    for metric in ("residual_sway_rad", "load_error_m"):
        pivot = table.pivot_table(
            index=keys, columns="sway_control.mode", values=metric, aggfunc="first"
        )
        print(f"{metric}:")
        print(pivot.to_string(float_format=lambda v: f"{v:.4g}"))
        worse = int((pivot["positioning"] > pivot["off"]).sum())
        report(f"cases where the closed loop has the larger {metric}", worse, "0", worse == 0)

    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_sweep.json").write_text(json.dumps(ROWS, indent=2))


if __name__ == "__main__":
    main_bench()
