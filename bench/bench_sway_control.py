"""Benchmark of the closed sway loop (crane_drive.sway_control) on the nonlinear plant.

Every case runs offline through the live graph's cores (``crane_bringup.offline.run_case``)
and is judged on the plant's true state, each next to the same case with the loop off:

1. Gusty hold (paper-001-wind: 3 kN steady, 1.5 kN gusts, 3 s correlation; camera 20 Hz,
   50 ms, 1 mrad): load position error over the 30 s hold at the target, and sway std,
   at ropes 10, 20 and 30 m, each beside its bound: the load error of the LQG hold
   (``crane_drive.sway_bound``) that spends the same acceleration, and the sway a held
   load must keep (theta = (w - load acceleration) / g, so std theta ~ std w / g).
2. Off-centre pickup (0.05 rad at 10 m, at rest): time until the load stays within 50 mm of
   the trolley; the trolley's offset from 15 s on.
3. Model errors on paper-001 (rope reported 10 % off, payload 50 % off): sway and load
   error at the end of the move.
4. Calm nominal paper-001: sway at the end of the move, the smallest trolley force while
   accelerating (one sign), the move's duration.
5. Cost: the bridge's step with the loop on against off, per control step and axis.

Each figure is printed with its target and whether it is met. Writes
``bench/results/bench_sway_control.json``.
"""

from __future__ import annotations

import json
import math
import pathlib
import time

import numpy as np

from crane_bringup.metrics import settling_time, sway_period
from crane_bringup.offline import run_case
from crane_bringup.scenario import variant as scenario

RESULTS = pathlib.Path(__file__).parent / "results"
ROWS: list[dict] = []


def report(name: str, value: float, target: str, ok: bool, unit: str = "") -> None:
    ROWS.append({"figure": name, "value": value, "unit": unit, "target": target, "met": ok})
    print(f"  {name:<58} {value:>10.4g} {unit:<6} target {target:<12} {'PASS' if ok else 'MISS'}")


def settle_time(t, y, band):
    """The run's metric (inside for good, held one sway period at 10 m); inf if never."""
    settle = settling_time(t, np.abs(y), band, hold_s=sway_period(10.0))
    return math.inf if settle is None else settle


LOAD_KG = 30_000.0  # paper-001-wind's payload (payload_mass_factor 1)
G = 9.81


def gusty_hold() -> None:
    print("1. gusty hold at the target (30 s), true load position")
    print("   bound: the LQG hold (crane_drive.sway_bound) with the same camera and gusts")
    from crane_drive.sway_bound import bound_at_accel

    gusts = {"gust_std_m_s2": 1500.0 / LOAD_KG, "gust_time_s": 3.0, "angle_noise_rad": 1e-3}
    for rope in (10.0, 20.0, 30.0):
        stats = {}
        for mode in ("positioning", "off"):
            tr, _ = run_case(
                scenario("paper-001-wind", {"sway_control.mode": mode}, {"rope_length": rope})
            )
            t = tr["t"]
            hold = (t >= 40.0) & (t <= 70.0)
            err = tr["load_position"][hold] - 25.0
            accel = np.gradient(tr["trolley_velocity"], t)[hold]
            theta = tr["trolley_angle"][hold]
            w = tr["wind_force"][hold] / LOAD_KG
            stats[mode] = {
                "max": float(np.abs(err).max()),
                "rms": float(np.sqrt(np.mean(err**2))),
                "accel": float(np.std(accel)),
                "sway": float(np.std(theta)),
                # theta - w/g = -(load acceleration)/g: the swing about the gusts' lean
                "swing": float(np.std(theta - w / G)),
                "lean": float(np.std(w)) / G,
                "gust": float(np.std(w)),
            }
        c, o = stats["positioning"], stats["off"]
        best = bound_at_accel(rope, c["accel"], **gusts)
        limit = bound_at_accel(rope, 0.1, **gusts)  # 3 sigma at the 0.3 m/s^2 limit
        report(
            f"L={rope:.0f} m: load error max, closed (open {o['max']:.3f})",
            c["max"],
            "<= 0.1",
            c["max"] <= 0.1,
            "m",
        )
        report(
            f"L={rope:.0f} m: load error rms, closed (open {o['rms']:.3f})",
            c["rms"],
            "<= 0.03",
            c["rms"] <= 0.03,
            "m",
        )
        report(
            f"L={rope:.0f} m: ... LQG bound at the same accel rms {c['accel']:.3f} m/s^2",
            best.error_rms_m,
            "(bound)",
            True,
            "m",
        )
        report(
            f"L={rope:.0f} m: ... LQG bound at 0.1 m/s^2 rms (3 sigma = limit)",
            limit.error_rms_m,
            "(bound)",
            True,
            "m",
        )
        ratio = c["rms"] / best.error_rms_m
        report(f"L={rope:.0f} m: load error rms / bound", ratio, "<= 1.5", ratio <= 1.5, "x")
        # the 30 s window's gusts are one draw of the process: the bound for their own std
        drawn = bound_at_accel(rope, c["accel"], **{**gusts, "gust_std_m_s2": c["gust"]})
        report(
            f"L={rope:.0f} m: ... bound for this window's gusts (std {c['gust']:.3f} m/s^2)",
            drawn.error_rms_m,
            "(bound)",
            True,
            "m",
        )
        sway = o["sway"] / c["sway"]
        cap = o["sway"] / c["lean"]
        report(f"L={rope:.0f} m: sway std open / closed", sway, ">= 10", sway >= 10.0, "x")
        report(
            f"L={rope:.0f} m: ... most a held load allows, open / (std w)/g",
            cap,
            "(bound)",
            True,
            "x",
        )
        swing = o["swing"] / c["swing"]
        report(f"L={rope:.0f} m: swing (theta - w/g) std open / closed", swing, "(ref)", True, "x")


def pickup() -> None:
    print("2. off-centre pickup, 0.05 rad at 10 m")
    for mode in ("damping", "off"):
        tr, _ = run_case(scenario("offcentre-pickup", {"sway_control.mode": mode}))
        rel = tr["rope_length"] * np.sin(tr["trolley_angle"])
        settle = settle_time(tr["t"], rel, 0.05)
        later = tr["t"] >= 15.0
        offset = float(np.abs(tr["trolley_position"][later]).max())
        if mode == "damping":
            report("settle within +-50 mm, damping", settle, "< 5", settle < 5.0, "s")
            report("trolley offset from 15 s, damping", offset, "<= 0.1", offset <= 0.1, "m")
        else:
            report("settle within +-50 mm, loop off", settle, "(inf)", True, "s")


def manual_stop() -> None:
    print("2b. manual mode: full-speed joystick stop at 10 m, ZV shaper tuned for 12 m")
    for mode in ("damping", "off"):
        tr, _ = run_case(scenario("manual-stop", {"sway_control.mode": mode}))
        rel = tr["rope_length"] * np.sin(tr["trolley_angle"])
        after = tr["t"] >= 25.0  # the ZV-shaped stop from 15 s is over at 24.8 s
        settle = settle_time(tr["t"][after], rel[after], 0.05) if after.any() else 0.0
        settle = max(settle, 0.0)
        late = tr["t"] >= 30.0
        peak = float(np.abs(rel[after]).max())
        late_peak = float(np.abs(rel[late]).max())
        report(f"{mode}: load off the trolley after the stop, max", peak, "(ref)", True, "m")
        report(f"{mode}: ... from 5 s after the stop", late_peak, "(ref)", True, "m")
        if mode == "damping":
            report(
                "damping: settle within +-50 mm after the stop", settle, "< 5", settle < 5.0, "s"
            )


def model_errors() -> None:
    print("3. model errors, paper-001 (sway and load error at the end of the move)")
    for label, params in (
        ("rope +10 %", {"sim.rope_length_bias": 0.1}),
        ("rope -10 %", {"sim.rope_length_bias": -0.1}),
        ("mass x1.5", {"sim.payload_mass_factor": 1.5}),
        ("mass x0.5", {"sim.payload_mass_factor": 0.5}),
    ):
        for mode in ("positioning", "off"):
            tr, result = run_case(scenario("paper-001", {"sway_control.mode": mode, **params}))
            g = result["goals"][0]
            end = tr["t"] >= 0.5 + g["duration"]
            sway = float(np.abs(tr["trolley_angle"][end]).max())
            err = float(np.abs(tr["load_position"][end] - 25.0).max())
            if mode == "positioning":
                report(f"{label}: end sway, closed", sway, "< 1e-3", sway < 1e-3, "rad")
                report(f"{label}: end load error, closed", err, "< 0.02", err < 0.02, "m")
            else:
                report(f"{label}: end sway, loop off", sway, "(ref)", True, "rad")


def calm() -> None:
    print("4. calm air, nominal model, paper-001")
    durations = {}
    for mode in ("positioning", "off"):
        tr, result = run_case(scenario("paper-001", {"sway_control.mode": mode}))
        g = result["goals"][0]
        durations[mode] = g["duration"]
        end = tr["t"] >= 0.5 + g["duration"]
        sway = float(np.abs(tr["trolley_angle"][end]).max())
        accel = (tr["t"] > 0.5) & (tr["t"] < 10.0)
        fmin = float(tr["trolley_force"][accel].min())
        report(f"{mode}: end sway", sway, "<= 1e-4", sway <= 1e-4, "rad")
        report(f"{mode}: smallest force while accelerating", fmin, ">= 0", fmin >= 0.0, "N")
    longer = durations["positioning"] - durations["off"]
    report("move duration, loop on - off", longer, "<= 0", longer <= 1e-9, "s")


def cost() -> None:
    print("5. cost of the estimator and controller per control step and axis")
    from crane_drive.sway_control import SwayAxisLoop, SwayControlMode
    from crane_drive.sway_estimator import MeasurementStatus

    per_call = []
    for _ in range(5):
        loop = SwayAxisLoop()
        n = 3000
        start = time.perf_counter()
        for k in range(n):
            t = k * 0.01
            reading = None
            if k % 5 == 0 and k >= 5:  # a 20 Hz camera, 50 ms late: a rollback of 5 steps
                reading = (t - 0.05, 1e-3 * math.sin(0.1 * k), MeasurementStatus.FRESH)
            loop.step(t, 0.001 * k, 0.1, 10.0, 0.0, 0.1, 0.0, reading, SwayControlMode.POSITIONING)
        per_call.append((time.perf_counter() - start) / n * 1e6)
    best, median = min(per_call), float(np.median(per_call))
    report(
        f"SwayAxisLoop.step, median of 5 runs (best {best:.1f})",
        median,
        "<= 100",
        median <= 100.0,
        "us",
    )


def main() -> None:
    start = time.monotonic()
    for part in (gusty_hold, pickup, manual_stop, model_errors, calm, cost):
        part()
    RESULTS.mkdir(exist_ok=True)
    out = {"rows": ROWS, "wall_s": time.monotonic() - start}
    (RESULTS / "bench_sway_control.json").write_text(json.dumps(out, indent=2))
    met = sum(r["met"] for r in ROWS)
    print(f"bench_sway_control: {met} of {len(ROWS)} figures met ({out['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
