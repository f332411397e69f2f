"""Benchmark of crane_trajectory: planning time, durations over the bounds, robustness.

1. Planning time per move (``Planner.calculate``, exact nonlinear plan included): median and
   95th percentile over repeated calls, for a 50 m trolley move, a short move, a moving
   start, hoisting 35 m -> 20 m during travel, two synchronized axes, and the robust
   option. "cold" varies the rope length by a few mm per call so no design is reused;
   "warm" repeats the same input (a re-plan of the same crane and rope reuses the cached
   full-peak shape and duration curve).
2. Paper 001 cases: one speed change 0 -> 2 m/s at L = 10 m and 35 m, paper 000's crane
   (M = 25 t, m = 30 t, F_max = 20 kN), F'_max = 20 and 100 kN/s, both laws: duration next
   to the impulse bound (m1+m2) V / F_max and the sway-free bound (see
   ``crane_trajectory.laws``), and the whole 50 m move next to the rigid-load bound.
3. Residual sway versus rope-length error (-20 % .. +20 %) for the plain law and the robust
   ZV / ZVD options, and their duration cost, on the nonlinear crane_sim plant. The plant is
   driven by the plan's drive force plus a stiff PD on the planned motion (a stand-in for the
   drive's speed loop), the true rope differs from the design one; residual = the largest
   free-swing amplitude sqrt(theta^2 + (theta'/w)^2), w = sqrt(g/L_true), after the end.

Run: ``PYTHONPATH=crane_sim:crane_trajectory python bench/bench_trajectory.py``.
Writes bench/results/bench_trajectory.json.
"""

from __future__ import annotations

import json
import math
import pathlib
import platform
import time

import numpy as np

from crane_sim.model import CraneParams, CranePlant
from crane_trajectory import (
    AxisLimits,
    AxisState,
    MoveInput,
    Planner,
    Result,
    Trajectory,
)
from crane_trajectory.presets import PAPER_GANTRY, PAPER_HOIST, PAPER_TROLLEY

G = 9.81
TROLLEY, GANTRY, HOIST = PAPER_TROLLEY, PAPER_GANTRY, PAPER_HOIST
ERRORS = (-0.2, -0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.2)


def move(**kw) -> MoveInput:
    base = {"trolley_limits": TROLLEY, "gantry_limits": GANTRY, "hoist_limits": HOIST}
    base.update(kw)
    return MoveInput(**base)


CASES = {
    "50 m trolley": {"trolley": AxisState(-15.0), "trolley_target": 35.0, "rope_length": 10.0},
    "short 1 m": {"trolley": AxisState(-10.0), "trolley_target": -9.0, "rope_length": 15.0},
    "moving start (reverse)": {
        "trolley": AxisState(-10.0, 1.5),
        "trolley_target": -9.0,
        "rope_length": 15.0,
    },
    "hoist 35->20 during travel": {
        "trolley": AxisState(-15.0),
        "trolley_target": 35.0,
        "rope_length": 35.0,
        "rope_target": 20.0,
    },
    "two axes synchronized": {
        "trolley": AxisState(-10.0),
        "trolley_target": 30.0,
        "gantry": AxisState(-20.0),
        "gantry_target": 10.0,
        "rope_length": 15.0,
    },
    "robust zv": {
        "trolley": AxisState(-15.0),
        "trolley_target": 35.0,
        "rope_length": 10.0,
        "robust": "zv",
    },
}


def bench_planning(repeats: int = 60) -> dict[str, dict[str, float]]:
    planner = Planner()
    out = {}
    for name, kw in CASES.items():
        rows = {}
        for mode in ("cold", "warm"):
            times = []
            for k in range(repeats):
                kk = dict(kw)
                if mode == "cold":
                    kk["rope_length"] = kw["rope_length"] + 1e-3 * (k + 1)
                inp = move(**kk)
                t0 = time.perf_counter()
                calc = planner.calculate(inp)
                times.append(time.perf_counter() - t0)
                assert calc.result is Result.Finished, (name, calc.reason)
            a = np.array(times[2:]) * 1e3
            rows[f"{mode}_median_ms"] = float(np.median(a))
            rows[f"{mode}_p95_ms"] = float(np.percentile(a, 95))
        rows["duration_s"] = calc.trajectory.duration
        out[name] = rows
    return out


def bench_paper_cases() -> list[dict[str, float | str]]:
    rows = []
    for rope in (10.0, 35.0):
        for rate in (20_000.0, 100_000.0):
            lim = AxisLimits(max_velocity=2.0, max_force=20_000.0, max_force_rate=rate)
            for law in ("jerk_limited", "harmonic"):
                tr = (
                    Planner()
                    .calculate(
                        move(
                            trolley=AxisState(-15.0),
                            trolley_target=35.0,
                            rope_length=rope,
                            trolley_limits=lim,
                            law=law,
                        )
                    )
                    .trajectory
                )
                rep = tr.report()["axes"]["trolley"]
                ch = rep["changes"][0]
                rows.append(
                    {
                        "rope_m": rope,
                        "force_rate_N_s": rate,
                        "law": law,
                        "change_duration_s": ch["duration"],
                        "impulse_bound_s": ch["impulse_bound"],
                        "sway_free_bound_s": ch["sway_free_bound"],
                        "over_impulse": ch["duration"] / ch["impulse_bound"],
                        "over_sway_free": ch["duration"] / ch["sway_free_bound"],
                        "move_50m_s": rep["duration"],
                        "move_rigid_bound_s": rep["rigid_bound"],
                        "move_sway_free_ref_s": rep["sway_free_reference"],
                    }
                )
    return rows


def run_plant(tr: Trajectory, true_rope: float, dt: float = 2e-3, settle: float = 1.0) -> float:
    """Residual sway [rad] of the plan on a plant whose rope is ``true_rope``."""
    inp = tr.input
    params = CraneParams(rope_length=true_rope)
    plant = CranePlant(params, trolley_position=inp.trolley.position)
    n = int(math.ceil((tr.duration + settle) / dt))
    tk = np.arange(n) * dt
    mid, now = tr.sample(tk + 0.5 * dt), tr.sample(tk)
    mx = params.trolley_mass
    kp, kd = mx * 100.0, 1.6 * mx * 10.0
    out = plant.output()
    omega = math.sqrt(G / true_rope)
    worst = 0.0
    for k in range(n):
        fx = (
            mid["trolley_force"][k]
            + kp * (now["trolley_position"][k] - out.trolley_position)
            + kd * (now["trolley_velocity"][k] - out.trolley_velocity)
        )
        out = plant.advance(fx, 0.0, 0.0, dt)
        if out.time >= tr.duration:
            worst = max(worst, math.hypot(out.trolley_angle, out.trolley_rate / omega))
    return worst


def bench_robustness() -> dict[str, dict[str, object]]:
    out: dict[str, dict[str, object]] = {}
    for rope in (10.0, 35.0):
        plain_duration = None
        for robust in ("none", "zv", "zvd"):
            tr = (
                Planner()
                .calculate(
                    move(
                        trolley=AxisState(-15.0),
                        trolley_target=35.0,
                        rope_length=rope,
                        robust=robust,
                    )
                )
                .trajectory
            )
            if plain_duration is None:
                plain_duration = tr.duration
            res = [run_plant(tr, rope * (1 + e)) for e in ERRORS]
            out[f"L={rope:g} m {robust}"] = {
                "duration_s": tr.duration,
                "duration_cost_s": tr.duration - plain_duration,
                "residual_rad": dict(zip([f"{e:+.0%}" for e in ERRORS], res, strict=True)),
            }
    return out


def main() -> None:
    results: dict[str, object] = {
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    print("== planning time per move (exact nonlinear plan) ==")
    plan = bench_planning()
    results["planning"] = plan
    for name, r in plan.items():
        print(
            f"  {name:28s} cold {r['cold_median_ms']:6.2f} ms (p95 {r['cold_p95_ms']:6.2f})"
            f"  warm {r['warm_median_ms']:6.2f} ms (p95 {r['warm_p95_ms']:6.2f})"
            f"  move {r['duration_s']:6.2f} s"
        )
    print("== paper 001 cases: 0 -> 2 m/s, M = 25 t, m = 30 t, F_max = 20 kN ==")
    cases = bench_paper_cases()
    results["paper_cases"] = cases
    for r in cases:
        print(
            f"  L {r['rope_m']:4.0f} m  F' {r['force_rate_N_s'] / 1e3:5.0f} kN/s  "
            f"{r['law']:12s} change {r['change_duration_s']:6.3f} s  impulse "
            f"{r['impulse_bound_s']:5.2f} s (x{r['over_impulse']:.3f})  sway-free "
            f"{r['sway_free_bound_s']:5.2f} s (x{r['over_sway_free']:.3f})  "
            f"50 m move {r['move_50m_s']:6.2f} s  rigid {r['move_rigid_bound_s']:5.2f} s "
            f" sf-ref {r['move_sway_free_ref_s']:5.2f} s"
        )
    print("== residual sway [rad] vs rope-length error (true = design * (1 + e)) ==")
    rob = bench_robustness()
    results["robustness"] = rob
    head = "  ".join(f"{e:+5.0%}" for e in ERRORS)
    print(f"  {'':18s} {'dur s':>7s} {'cost':>6s}  {head}")
    for name, r in rob.items():
        vals = "  ".join(f"{v:.0e}" for v in r["residual_rad"].values())
        print(f"  {name:18s} {r['duration_s']:7.2f} {r['duration_cost_s']:6.2f}  {vals}")
    folder = pathlib.Path(__file__).resolve().parent / "results"
    folder.mkdir(exist_ok=True)
    path = folder / "bench_trajectory.json"
    path.write_text(json.dumps(results, indent=2))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
