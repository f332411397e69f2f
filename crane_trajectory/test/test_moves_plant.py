"""Planned moves on the nonlinear crane_sim plant (CranePlant, force-driven).

How the plan drives the plant: each control step applies the plan's drive force (the exact
inverse dynamics of the nominal plant, ``Trajectory.forces``) at the middle of the step, plus
an optional stiff PD correction on the planned position and velocity (a stand-in for the
drive's speed loop); the hoist is commanded ``rope_rate + tau_h * rope_accel`` so the
plant's first-order winch follows the planned rope exactly. Residual sway is the free-swing
amplitude :math:`\\sqrt{\\theta^2 + (\\dot\\theta/\\omega)^2}` after the plan has ended.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_sim.model import CraneParams, CranePlant
from crane_trajectory import (
    AxisState,
    MoveInput,
    Planner,
    Result,
    Trajectory,
)
from crane_trajectory.presets import PAPER_GANTRY, PAPER_HOIST, PAPER_TROLLEY

G = 9.81
# paper 000 Table 1: F = 20 kN for M = 25 t, m = 30 t; F'_max is a parameter (paper 001)
TROLLEY, GANTRY, HOIST = PAPER_TROLLEY, PAPER_GANTRY, PAPER_HOIST


def plan(**kw) -> Trajectory:
    base = {"trolley_limits": TROLLEY, "gantry_limits": GANTRY, "hoist_limits": HOIST}
    base.update(kw)
    calc = Planner().calculate(MoveInput(**base))
    assert calc.result is Result.Finished, calc.reason
    return calc.trajectory


def run(
    tr: Trajectory, *, dt: float, settle: float, track: bool = True, true_rope: float | None = None
) -> dict[str, np.ndarray]:
    """Drive a CranePlant with the plan; returns the plant outputs after every step."""
    inp = tr.input
    rope0 = inp.rope_length if true_rope is None else true_rope
    params = CraneParams(rope_length=rope0)
    plant = CranePlant(
        params,
        trolley_position=inp.trolley.position,
        gantry_position=inp.gantry.position,
        trolley_velocity=inp.trolley.velocity,
        gantry_velocity=inp.gantry.velocity,
    )
    n = int(math.ceil((tr.duration + settle) / dt))
    tk = np.arange(n) * dt
    mid = tr.sample(tk + 0.5 * dt)
    now = tr.sample(tk)
    hoist = mid["rope_rate"] + params.hoist_time_constant * mid["rope_accel"]
    wc = 10.0 if track else 0.0  # PD corner [rad/s], on the moving mass of each axis
    mx, my = params.trolley_mass, params.trolley_mass + params.gantry_mass
    kx, dx = mx * wc * wc, 1.6 * mx * wc
    ky, dy = my * wc * wc, 1.6 * my * wc
    out = plant.output()
    rows = np.empty((n, 8))
    for k in range(n):
        fx = (
            mid["trolley_force"][k]
            + kx * (now["trolley_position"][k] - out.trolley_position)
            + dx * (now["trolley_velocity"][k] - out.trolley_velocity)
        )
        fy = (
            mid["gantry_force"][k]
            + ky * (now["gantry_position"][k] - out.gantry_position)
            + dy * (now["gantry_velocity"][k] - out.gantry_velocity)
        )
        out = plant.advance(fx, fy, hoist[k], dt)
        rows[k] = (
            out.time,
            out.trolley_position,
            out.gantry_position,
            out.rope_length,
            out.trolley_angle,
            out.trolley_rate,
            out.gantry_angle,
            out.gantry_rate,
        )
    names = ("time", "x", "y", "rope", "ax", "wx", "ay", "wy")
    return {name: rows[:, i] for i, name in enumerate(names)}


def residual(res: dict[str, np.ndarray], t_end: float, omega: float, plane: str = "x") -> float:
    after = res["time"] >= t_end
    a, w = res[f"a{plane}"][after], res[f"w{plane}"][after]
    return float(np.sqrt(a * a + (w / omega) ** 2).max())


def test_50m_move_open_loop_force_is_exact() -> None:
    """The plan's force alone (no feedback) moves the plant 50 m with no residual sway."""
    tr = plan(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0)
    res = run(tr, dt=1e-3, settle=3.0, track=False)
    omega = math.sqrt(55_000.0 * G / (25_000.0 * 10.0))  # free (force-driven) sway mode
    assert residual(res, tr.duration, omega) < 1e-5
    assert abs(res["x"][-1] - 35.0) < 0.01
    # the plant's sway follows the predicted angle throughout
    pred = tr.sample(res["time"])
    assert np.abs(pred["trolley_angle"] - res["ax"]).max() < 1e-6
    assert np.abs(pred["trolley_angle"]).max() > 0.03  # (it did sway on the way)


def test_50m_move_tracked_residual_and_arrival() -> None:
    tr = plan(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=10.0)
    res = run(tr, dt=1e-3, settle=3.0)
    assert residual(res, tr.duration, math.sqrt(G / 10.0)) < 1e-5
    at_end = res["time"] >= tr.duration
    assert np.abs(res["x"][at_end] - 35.0).max() < 0.01


def test_hoisting_35_to_20_during_travel() -> None:
    tr = plan(trolley=AxisState(-15.0), trolley_target=35.0, rope_length=35.0, rope_target=20.0)
    assert tr.hoist.duration > 5.0 and tr.axes["trolley"].changes[0].duration > 5.0
    res = run(tr, dt=2e-3, settle=2.0)
    assert np.abs(res["rope"] - tr.sample(res["time"])["rope_length"]).max() < 1e-5
    assert residual(res, tr.duration, math.sqrt(G / 20.0)) < 1e-5
    assert abs(res["x"][-1] - 35.0) < 0.01
    assert res["rope"][-1] == pytest.approx(20.0, abs=1e-4)


def test_two_axes_synchronized_arrival() -> None:
    tr = plan(
        trolley=AxisState(-10.0),
        trolley_target=30.0,
        gantry=AxisState(-20.0),
        gantry_target=10.0,
        rope_length=15.0,
        rope_target=25.0,
        synchronize=True,
    )
    t_x, t_y = tr.axes["trolley"].end_time, tr.axes["gantry"].end_time
    assert abs(t_x - t_y) < 0.01
    res = run(tr, dt=2e-3, settle=2.0)
    omega = math.sqrt(G / 25.0)
    assert residual(res, tr.duration, omega, "x") < 1e-5
    assert residual(res, tr.duration, omega, "y") < 1e-5
    arrive = np.searchsorted(res["time"], max(t_x, t_y))
    assert abs(res["x"][arrive] - 30.0) < 0.01 and abs(res["y"][arrive] - 10.0) < 0.01
    # both were still travelling 2 s before: they arrive together, not one after the other
    before = np.searchsorted(res["time"], max(t_x, t_y) - 2.0)
    assert abs(res["x"][before] - 30.0) > 0.05 and abs(res["y"][before] - 10.0) > 0.05


@pytest.mark.parametrize("error", [0.1, -0.1])
def test_robust_option_with_rope_10_percent_off(error: float) -> None:
    design = 10.0
    true_rope = design * (1 + error)
    omega = math.sqrt(G / true_rope)
    kw = {"trolley": AxisState(-15.0), "trolley_target": 35.0, "rope_length": design}
    plain = plan(**kw)
    robust = plan(robust="zv", **kw)
    r_plain = residual(run(plain, dt=2e-3, settle=1.0, true_rope=true_rope), plain.duration, omega)
    r_robust = residual(
        run(robust, dt=2e-3, settle=1.0, true_rope=true_rope), robust.duration, omega
    )
    assert r_plain > 1.2e-3  # the plain law leaves visible sway (about 2-5e-3 here)
    assert r_robust < 1e-3
    assert r_robust < 0.3 * r_plain
