"""The shaper driving a speed-controlled trolley on the nonlinear crane_sim plant (in
``tests/``: it needs two stages, the shaper and the simulator).

The "stiff speed loop" is modelled here as a high-gain P loop on velocity with the shaped
acceleration as feed-forward, F = (M+m) a_ref + K (v_ref - v), K = 20 (M+m) 1/s, so the
trolley follows the shaped velocity and the sway frequency is sqrt(g/L) (docs/design.md §3).
A joystick demand in [-1, 1] is a fraction of v_max = 2 m/s; the filter's rate limit is
a_max / v_max = 0.15 1/s (paper 000 Table 1: a_max = 0.3 m/s^2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_shaper.design import design_frequency
from crane_shaper.filter import FilterParams, ShapingFilter
from crane_sim import model

V_MAX = 2.0  # [m/s]
A_MAX = 0.3  # [m/s^2]
DT = 0.01  # control period [s]
LOOP_GAIN = 20.0  # [1/s], K / (M + m)
T_TRAVEL = 16.0  # joystick held at full demand [s]; the demand then goes to 0 (stop)
SETTLE = 15.0  # [s] after the stop command: rate limit (6.7 s) + shaper (<= 7 s) + margin
WINDOW = 15.0  # [s] of free sway over which the residual is measured (> 2 periods at 10 m)


def _run(
    kind: str,
    *,
    plant_rope_m: float = 10.0,
    design_rope_m: float = 10.0,
    hoist_rate_m_s: float = 0.0,
    adaptive: bool = True,
    settle_s: float = SETTLE,
) -> tuple[float, float]:
    """Full-speed joystick run, then a stop; returns (residual sway [rad], max speed [m/s]).

    With ``hoist_rate_m_s`` the rope is paid out from the start until the shaped velocity
    reference is back at zero, and ``adaptive`` feeds the filter the frequency of the
    measured rope length each period (otherwise the frequency at the start stays frozen).
    """
    params = model.CraneParams(rope_length=plant_rope_m)
    plant = model.CranePlant(params)
    total_mass = params.trolley_mass + params.payload_mass
    omega0 = design_frequency("speed", design_rope_m, gravity_m_s2=params.gravity)
    filt = ShapingFilter(FilterParams(DT, A_MAX / V_MAX, kind), omega0)
    out = plant.output()
    angles, speeds = [], []
    for k in range(int((T_TRAVEL + settle_s + WINDOW) / DT)):
        t = k * DT
        demand = 1.0 if t < T_TRAVEL else 0.0
        omega = omega0
        if adaptive and hoist_rate_m_s:
            omega = design_frequency("speed", out.rope_length, gravity_m_s2=params.gravity)
        shaped = filt.update(demand, omega)
        v_ref, a_ref = V_MAX * shaped.value, V_MAX * shaped.rate
        force = total_mass * a_ref + LOOP_GAIN * total_mass * (v_ref - out.trolley_velocity)
        moving = t < T_TRAVEL or abs(shaped.value) > 1e-9
        out = plant.advance(force, 0.0, hoist_rate_m_s if moving else 0.0, DT)
        angles.append(out.trolley_angle)
        speeds.append(out.trolley_velocity)
    tail = np.asarray(angles)[int((T_TRAVEL + settle_s) / DT) :]
    return float(np.max(np.abs(tail))), float(np.max(speeds))


@pytest.fixture(scope="module")
def unshaped_10m() -> float:
    return _run("none")[0]


def test_unshaped_baseline_sways(unshaped_10m):
    # Rate-limited but unshaped: a ramp of 6.7 s at a 6.3 s period leaves a real swing.
    assert unshaped_10m > 0.01


@pytest.mark.parametrize("kind", ["zv", "zvd"])
def test_tuned_shaper_stops_sway_free(kind, unshaped_10m):
    residual, top_speed = _run(kind)
    assert residual < 1e-3
    assert residual < unshaped_10m / 10.0
    assert top_speed == pytest.approx(V_MAX, rel=0.01)  # the run really went at full speed


@pytest.mark.parametrize("plant_rope_m", [9.0, 11.0])
def test_zvd_robust_to_ten_percent_rope_error(plant_rope_m):
    residual, _ = _run("zvd", plant_rope_m=plant_rope_m, design_rope_m=10.0)
    assert residual < 0.01
    unshaped, _ = _run("none", plant_rope_m=plant_rope_m)
    assert residual < unshaped / 10.0
    # The derivative constraint is what buys the robustness: ZV, equally mistuned, is worse.
    zv, _ = _run("zv", plant_rope_m=plant_rope_m, design_rope_m=10.0)
    assert residual < zv / 5.0


def test_live_retune_beats_a_frozen_shaper_while_hoisting():
    # 10 m -> ~25 m: the stop ends at a ~10 s period, so the shaper needs ~10 s after the ramp.
    adaptive, _ = _run("zvd", hoist_rate_m_s=0.5, adaptive=True, settle_s=20.0)
    frozen, _ = _run("zvd", hoist_rate_m_s=0.5, adaptive=False, settle_s=20.0)
    assert adaptive < 1e-3
    assert adaptive < frozen / 5.0


def test_loop_frequency_is_the_speed_mode_one():
    # Sanity of the set-up: the design frequency used above is sqrt(g/L).
    assert design_frequency("speed", 10.0) == pytest.approx(math.sqrt(9.81 / 10.0))
