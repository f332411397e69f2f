"""shaper_node's parameters onto the core, and the Joy mapping (no unit test reached them
before the mutation run, tools/mutation.py)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from crane_common import crane as crane_desc
from crane_common.params import defaults
from crane_shaper.config import NODE_SPECS, build_config, map_joy


def values(**overrides) -> dict:
    merged = {**defaults(NODE_SPECS), **defaults(crane_desc.SPECS)}
    merged.update({k.replace("__", "."): v for k, v in overrides.items()})
    return merged


def test_every_node_parameter_reaches_the_stage_config():
    config = build_config(
        values(
            control_rate=250.0,
            drive_mode="force",
            shaper__kind="zv",
            shaper__damping_ratio=0.1,
            shaper__frequency_override=0.8,
            joystick_timeout=2.0,
        )
    )
    assert config.control_period_s == pytest.approx(1.0 / 250.0)
    assert (config.drive_mode, config.kind) == ("force", "zv")
    assert config.damping_ratio == pytest.approx(0.1)
    assert config.frequency_override_rad_s == pytest.approx(0.8)
    assert config.joystick_timeout_s == pytest.approx(2.0)


def test_the_crane_description_sets_the_limits_and_masses():
    config = build_config(
        values(crane__trolley_max_speed=1.5, crane__payload_mass=12_000.0, crane__gravity=9.0)
    )
    assert config.trolley_max_speed == pytest.approx(1.5)
    assert config.payload_mass == pytest.approx(12_000.0)
    assert config.gravity == pytest.approx(9.0)
    assert config.gantry_max_speed == pytest.approx(crane_desc.CraneDescription().gantry_max_speed)


def joy(axes, buttons) -> SimpleNamespace:
    return SimpleNamespace(axes=list(axes), buttons=list(buttons))


def test_joy_axes_map_with_their_sign_deadzone_and_the_dead_man():
    v = values(joy__sign_gantry=-0.5, joy__deadman_button=2)
    axes = [0.6, 0.8, 0.0, 0.0, 0.03]  # trolley 0, gantry 1, hoist 4 (in the deadzone)
    demand = map_joy(joy(axes, [0, 0, 1]), v)
    assert demand.trolley == pytest.approx(0.6)
    assert demand.gantry == pytest.approx(-0.4)
    assert demand.hoist == 0.0 and demand.enable is True
    assert map_joy(joy(axes, [1, 1, 0]), v).enable is False


def test_a_non_finite_joy_axis_is_passed_on_for_the_stage_to_refuse():
    demand = map_joy(joy([math.nan, 0.0, 0.0, 0.0, 0.0], [0] * 5), values())
    assert math.isnan(demand.trolley)


@pytest.mark.parametrize("n_axes, n_buttons", [(4, 5), (5, 4)])
def test_a_joy_message_too_short_for_the_mapping_is_malformed(n_axes, n_buttons):
    # The defaults read axis 4 (hoist) and button 4 (dead-man): 5 of each are needed.
    assert map_joy(joy([0.0] * n_axes, [1] * n_buttons), values()) == "malformed_joy"
    assert map_joy(joy([0.0] * 5, [1] * 5), values()) != "malformed_joy"
