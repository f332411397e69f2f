"""Gaps the mutation run (tools/mutation.py) found in the bridge, the sway estimator and
the shaped ramp: the speed reference when state feedback comes back after an open-loop
stop, a reset estimator's tuning, and the name in the ramp's refusal of a bad step."""

from __future__ import annotations

import pytest

from crane_drive.arbitration import DriveStatus, Reference, Source
from crane_drive.bridge import BridgeParams, DriveBridge, DriveState
from crane_drive.shaped_ramp import ShapedRamp, zv_shaper
from crane_drive.sway_estimator import EstimatorParams, SwayEstimator
from crane_sim.model import CraneParams

DT = 0.01


def test_back_on_feedback_the_reference_starts_from_the_measured_speed() -> None:
    """The operator asks for 1 m/s throughout; the state feedback (at 1 m/s) stops at 1 s,
    the bridge stops open loop, and at 1.5 s the feedback is back at a measured 0.7 m/s:
    the reference chain restarts there and ramps back up, no jump to the 1 m/s asked."""
    params = BridgeParams.from_crane(CraneParams(rope_length=10.0), control_period_s=DT)
    bridge = DriveBridge(params)
    decel = params.trolley.decel_max_m_s2
    refs, status = [], []
    for k in range(250):
        t = k * DT
        if t < 1.0 - 1e-9 or t > 1.5 - 1e-9:
            v = 1.0 if t < 1.0 else 0.7
            bridge.on_state(DriveState(t, trolley_position=v * t, trolley_velocity=v))
        bridge.on_reference(Source.SHAPER, Reference(t, trolley_velocity=1.0))
        cmd = bridge.step(t)
        refs.append(cmd.trolley_reference[0])
        status.append(cmd.status)
    back = 150  # t = 1.5 s
    assert status[back - 1] is DriveStatus.STOPPING and status[back] is DriveStatus.OPERATOR
    assert refs[back - 1] < 1.0  # the open-loop stop had begun
    assert refs[back] == pytest.approx(0.7, abs=1e-9)
    steps = [b - a for a, b in zip(refs[back:], refs[back + 1 :], strict=False)]
    assert all(0.0 <= s <= decel * DT + 1e-12 for s in steps)
    assert refs[-1] > 0.7 + 0.1  # on its way back up


def test_a_reset_estimator_keeps_its_tuning() -> None:
    params = EstimatorParams(gate_sigma=3.0, angle_noise_rad=2e-3, history_s=0.4)
    est = SwayEstimator(params)
    est.counters.accepted = 5
    est.reset()
    assert est.params == params
    assert est.counters.accepted == 5  # the counters go on
    assert est.params != EstimatorParams()


@pytest.mark.parametrize("dt", [0.0, -0.01])
def test_mean_derivative_refuses_a_step_that_is_not_positive(dt: float) -> None:
    ramp = ShapedRamp(0.0, 1.0, 0.3, zv_shaper(1.0))
    with pytest.raises(ValueError, match=r"^dt_s="):
        ramp.mean_derivative(0.5, dt)
    assert ramp.mean_derivative(0.5, DT) == pytest.approx(
        (ramp.value(0.5 + DT) - ramp.value(0.5)) / DT
    )
