"""drive_node's parameters and their mapping onto the core (no rclpy: the offline runner
uses the same)."""

from __future__ import annotations

from typing import Any

from crane_common import crane as crane_desc
from crane_common.params import EXECUTOR_SPEC, ParamSpec
from crane_drive.arbitration import ArbiterParams, Source
from crane_drive.bridge import BridgeParams
from crane_drive.sway_estimator import EstimatorParams

NODE_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "drive_mode",
        "speed",
        "speed: PI speed loop; force: demand x F_max (paper 000)",
        choices=("speed", "force"),
    ),
    ParamSpec("control_rate", 100.0, "control rate (the plant's publish_rate)", "Hz", 1.0, 2000.0),
    ParamSpec("command_timeout", 0.2, "a reference older than this is ignored", "s", 0.001, 60.0),
    ParamSpec(
        "state_timeout", 0.2, "state feedback older than this stops the crane", "s", 0.001, 60.0
    ),
    ParamSpec("soft_limit_margin", 0.5, "stop this far before the travel limits", "m", 0.0, 100.0),
    ParamSpec("speed_loop_bandwidth", 10.0, "crossover of the PI speed loop", "rad/s", 0.1, 200.0),
    ParamSpec(
        "sway_control.mode",
        "positioning",
        "closed sway loop: off (open loop, the reference's feed-forward only), damping (damp "
        "the sway, the trolley back to the reference), positioning (moves put the load on "
        "target; the operator's motion is damped)",
        choices=("off", "damping", "positioning"),
    ),
    ParamSpec(
        "sway_control.sensor_noise",
        1e-3,
        "standard deviation of the sway sensor's angle noise the estimator expects",
        "rad",
        1e-6,
        0.1,
    ),
    ParamSpec(
        "sway_control.fade_time",
        1.0,
        "time the loop takes to fade out when the sensor is lost, and back in",
        "s",
        0.01,
        60.0,
    ),
    ParamSpec("lockstep", False, "answer step k only with both references stamped t_k"),
    ParamSpec(
        "lockstep_timeout", 1.0, "wall time to wait for a step's references", "s", 0.001, 60.0
    ),
    EXECUTOR_SPEC,
)

SOURCES = {"shaper": Source.SHAPER, "trajectory": Source.TRAJECTORY}


def build_params(values: dict[str, Any]) -> BridgeParams:
    crane = crane_desc.CraneDescription.from_parameters(values)
    common = {
        "mode": values["drive_mode"],
        "bandwidth_rad_s": values["speed_loop_bandwidth"],
        "force_rate_max_n_s": crane.max_force_rate,
    }
    return BridgeParams.from_crane(
        crane,
        trolley={
            **common,
            "force_max_n": crane.trolley_max_force,
            "speed_max_m_s": crane.trolley_max_speed,
            "decel_max_m_s2": crane.trolley_max_accel,
        },
        gantry={
            **common,
            "force_max_n": crane.gantry_max_force,
            "speed_max_m_s": crane.gantry_max_speed,
            "decel_max_m_s2": crane.gantry_max_accel,
        },
        margin_m=values["soft_limit_margin"],
        control_period_s=1.0 / values["control_rate"],
        sway_mode=values["sway_control.mode"],
        sway={
            "fade_time_s": values["sway_control.fade_time"],
            "estimator": EstimatorParams(
                gravity_m_s2=crane.gravity, angle_noise_rad=values["sway_control.sensor_noise"]
            ),
        },
        arbiter=ArbiterParams(
            command_timeout_s=values["command_timeout"], state_timeout_s=values["state_timeout"]
        ),
    )
