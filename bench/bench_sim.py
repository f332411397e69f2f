"""Benchmark of the crane_sim core: real-time factor of one scenario, batch throughput,
each next to scipy's solve_ivp on the same planar model, measured in the same run.

Scenario (paper 000's situation, 60 s): force-driven trolley, +20 kN for 5 s, coast, -20 kN
for 5 s from t = 30 s, coast; gantry and hoist still; Table 1 crane; dt = 1 ms RK4.

Workloads:

* ``control``: the inputs are handed over every 10 ms control period (``advance(..., 0.01)``
  6000 times), as the plant node and the offline runner use the core;
* ``held``: one ``advance`` per constant-force segment (4 calls): the integrator alone.

Targets (issue 3): one scenario >= 200x real time; the batch of 1000 scenarios >= 20x
faster per scenario than the scalar path. Run: ``python bench/bench_sim.py``; writes
``bench/results/bench_sim.json``.
"""

from __future__ import annotations

import json
import math
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from crane_sim import dynamics
from crane_sim.batch import CraneBatch
from crane_sim.model import CraneParams, CranePlant

T_END = 60.0  # [s]
CONTROL_DT = 0.01  # [s]
N_BATCH = 1000
SEGMENTS = [(0.0, 5.0, 2e4), (5.0, 30.0, 0.0), (30.0, 35.0, -2e4), (35.0, 60.0, 0.0)]
RESULTS = Path(__file__).resolve().parent / "results" / "bench_sim.json"


def force_at(t: float) -> float:
    for t0, t1, f in SEGMENTS:
        if t0 <= t < t1:
            return f
    return 0.0


def best_of(n: int, fn: Callable[[], object]) -> tuple[float, object]:
    """Best wall time of n runs (the machine is shared: the minimum is the cost)."""
    best, result = math.inf, None
    for _ in range(n):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


# ------------------------------------------------------------------- scalar


def scalar_control(p: CraneParams, gantry: float = 0.0, hoist: float = 0.0) -> CranePlant:
    plant = CranePlant(p)
    n = int(round(T_END / CONTROL_DT))
    for k in range(n):
        plant.advance(force_at(k * CONTROL_DT), gantry, hoist, CONTROL_DT)
    return plant


def scalar_held(p: CraneParams, gantry: float = 0.0, hoist: float = 0.0) -> CranePlant:
    plant = CranePlant(p)
    for t0, t1, f in SEGMENTS:
        plant.advance(f, gantry, hoist, t1 - t0)
    return plant


# ------------------------------------------------------------------- scipy


def ivp_rhs(p: CraneParams, force: float) -> Callable[[float, np.ndarray], np.ndarray]:
    """Paper 000 Eqs. (9)-(10), state (x, x_rate, theta, theta_rate)."""

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        return dynamics.paper_planar_rhs(
            y, force, p.trolley_mass, p.payload_mass, p.gravity, p.rope_length
        )

    return rhs


def ivp_held(p: CraneParams, rtol: float, atol: float) -> np.ndarray:
    y = np.zeros(4)
    for t0, t1, f in SEGMENTS:
        sol = solve_ivp(ivp_rhs(p, f), (t0, t1), y, method="RK45", rtol=rtol, atol=atol)
        y = sol.y[:, -1]
    return y


def ivp_same_step(p: CraneParams) -> np.ndarray:
    """solve_ivp RK45 held to the plant's resolution (max_step = dt)."""
    y = np.zeros(4)
    for t0, t1, f in SEGMENTS:
        sol = solve_ivp(
            ivp_rhs(p, f), (t0, t1), y, method="RK45", rtol=1e-9, atol=1e-12, max_step=p.dt
        )
        y = sol.y[:, -1]
    return y


def ivp_control(p: CraneParams, rtol: float, atol: float) -> np.ndarray:
    y = np.zeros(4)
    n = int(round(T_END / CONTROL_DT))
    for k in range(n):
        t0 = k * CONTROL_DT
        sol = solve_ivp(
            ivp_rhs(p, force_at(t0)), (t0, t0 + CONTROL_DT), y, method="RK45", rtol=rtol, atol=atol
        )
        y = sol.y[:, -1]
    return y


# -------------------------------------------------------------------- batch


def batch_params(p: CraneParams) -> dict[str, np.ndarray]:
    """Robustness sweep of paper 000: rope length and payload mass up to +5 %."""
    rng = np.random.default_rng(0)
    return {
        "rope_length": p.rope_length * (1 + 0.05 * rng.random(N_BATCH)),
        "payload_mass": p.payload_mass * (1 + 0.05 * rng.random(N_BATCH)),
    }


def batch_control(p: CraneParams, per: dict, gantry: float = 0.0) -> CraneBatch:
    batch = CraneBatch(p, N_BATCH, per_scenario=per)
    n = int(round(T_END / CONTROL_DT))
    for k in range(n):
        batch.advance(force_at(k * CONTROL_DT), gantry, 0.0, CONTROL_DT)
    return batch


def batch_held(p: CraneParams, per: dict, gantry: float = 0.0) -> CraneBatch:
    batch = CraneBatch(p, N_BATCH, per_scenario=per)
    for t0, t1, f in SEGMENTS:
        batch.advance(f, gantry, 0.0, t1 - t0)
    return batch


def main() -> dict:
    p = CraneParams()
    res: dict = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scenario_s": T_END,
        "dt_s": p.dt,
        "control_period_s": CONTROL_DT,
        "n_batch": N_BATCH,
    }
    print(
        f"crane_sim bench: {T_END:.0f} s scenario, dt = {p.dt * 1e3:g} ms RK4, "
        f"control period {CONTROL_DT * 1e3:g} ms, batch N = {N_BATCH}"
    )

    # --- scalar, planar model (the target)
    t_sc, plant_c = best_of(3, lambda: scalar_control(p))
    t_sh, plant_h = best_of(3, lambda: scalar_held(p))
    res["scalar_planar_control_s"] = t_sc
    res["scalar_planar_held_s"] = t_sh
    res["rtf_scalar_planar_control"] = T_END / t_sc
    res["rtf_scalar_planar_held"] = T_END / t_sh

    # --- scipy solve_ivp, same planar model
    tol = (1e-9, 1e-12)
    t_ih, y_ih = best_of(2, lambda: ivp_held(p, *tol))
    t_ic, y_ic = best_of(1, lambda: ivp_control(p, *tol))
    t_is, _ = best_of(1, lambda: ivp_same_step(p))
    res["ivp_same_step_s"] = t_is
    res["rtf_ivp_same_step"] = T_END / t_is
    res["ivp_held_s"] = t_ih
    res["ivp_control_s"] = t_ic
    res["rtf_ivp_held"] = T_END / t_ih
    res["rtf_ivp_control"] = T_END / t_ic
    s = plant_h.state
    ours = np.array([s[0], s[5], s[2], s[7]])
    res["max_abs_diff_final_state_vs_ivp"] = float(np.max(np.abs(ours - y_ih)))
    res["max_abs_diff_control_vs_held"] = float(np.max(np.abs(plant_c.state - plant_h.state)))

    # --- scalar, spatial model (gantry driven too, out-of-plane sway)
    t_ss, _ = best_of(2, lambda: scalar_held(p, gantry=1e4))
    t_ssc, _ = best_of(1, lambda: scalar_control(p, gantry=1e4))
    res["rtf_scalar_spatial_held"] = T_END / t_ss
    res["rtf_scalar_spatial_control"] = T_END / t_ssc

    # --- batch
    per = batch_params(p)
    t_bh, bh = best_of(1, lambda: batch_held(p, per))
    t_bc, bc = best_of(1, lambda: batch_control(p, per))
    t_bs, _ = best_of(1, lambda: batch_held(p, per, gantry=1e4))
    res["batch_planar_held_s"] = t_bh
    res["batch_planar_control_s"] = t_bc
    res["batch_spatial_held_s"] = t_bs
    res["batch_scenarios_per_s_planar_held"] = N_BATCH / t_bh
    res["batch_scenarios_per_s_planar_control"] = N_BATCH / t_bc
    res["batch_scenarios_per_s_spatial_held"] = N_BATCH / t_bs
    res["ratio_batch_vs_scalar_planar_held"] = t_sh / (t_bh / N_BATCH)
    res["ratio_batch_vs_scalar_planar_control"] = t_sc / (t_bc / N_BATCH)
    res["ratio_batch_vs_scalar_spatial_held"] = t_ss / (t_bs / N_BATCH)
    res["ratio_batch_vs_ivp_held"] = t_ih / (t_bh / N_BATCH)
    # the batch's nominal-parameter neighbour agrees with the scalar plant
    res["batch_residual_sway_spread_rad"] = float(np.ptp(bh.output().trolley_angle))
    res["batch_control_vs_held_max_abs_diff"] = float(np.max(np.abs(bc.state - bh.state)))

    rows = [
        ("scalar plant, planar, control 10 ms", t_sc, T_END / t_sc, None),
        ("scalar plant, planar, held input", t_sh, T_END / t_sh, None),
        ("solve_ivp RK45 planar, held input", t_ih, T_END / t_ih, None),
        ("solve_ivp RK45 planar, control 10 ms", t_ic, T_END / t_ic, None),
        ("solve_ivp RK45 planar, max_step = dt", t_is, T_END / t_is, None),
        ("scalar plant, spatial, held input", t_ss, T_END / t_ss, None),
        ("scalar plant, spatial, control 10 ms", t_ssc, T_END / t_ssc, None),
        ("batch 1000, planar, held input", t_bh, T_END / (t_bh / N_BATCH), N_BATCH / t_bh),
        ("batch 1000, planar, control 10 ms", t_bc, T_END / (t_bc / N_BATCH), N_BATCH / t_bc),
        ("batch 1000, spatial, held input", t_bs, T_END / (t_bs / N_BATCH), N_BATCH / t_bs),
    ]
    print(f"{'run':40s} {'wall [s]':>9s} {'x real time':>12s} {'scen/s':>8s}")
    for name, wall, rtf, sps in rows:
        sps_txt = f"{sps:8.1f}" if sps is not None else f"{'':8s}"
        print(f"{name:40s} {wall:9.3f} {rtf:12.0f} {sps_txt}")
    print(
        f"plant vs solve_ivp (rtol {tol[0]:g}): final state max |diff| = "
        f"{res['max_abs_diff_final_state_vs_ivp']:.2e}"
    )
    print(
        "ratios per scenario: batch/scalar planar held "
        f"{res['ratio_batch_vs_scalar_planar_held']:.1f}x, "
        f"control {res['ratio_batch_vs_scalar_planar_control']:.1f}x, "
        f"spatial held {res['ratio_batch_vs_scalar_spatial_held']:.1f}x; "
        f"plant/solve_ivp held {t_ih / t_sh:.2f}x, control {t_ic / t_sc:.1f}x, "
        f"same step {t_is / t_sh:.1f}x"
    )
    res["target_rtf_200_met"] = (
        res["rtf_scalar_planar_control"] >= 200 and res["rtf_scalar_planar_held"] >= 200
    )
    res["target_batch_20x_met"] = (
        res["ratio_batch_vs_scalar_planar_held"] >= 20
        and res["ratio_batch_vs_scalar_planar_control"] >= 20
    )
    word = {True: "PASS", False: "FAIL"}
    print(
        f"targets: scalar planar >= 200x real time (control {T_END / t_sc:.0f}x, held "
        f"{T_END / t_sh:.0f}x): {word[res['target_rtf_200_met']]}; batch >= 20x per "
        f"scenario: {word[res['target_batch_20x_met']]}"
    )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(res, indent=2, sort_keys=True) + "\n")
    print(f"wrote {RESULTS}")
    return res


if __name__ == "__main__":
    main()
