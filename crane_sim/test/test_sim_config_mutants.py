"""plant_node's parameters onto the core, and its drive-force check (no unit test reached
crane_sim.config before the mutation run, tools/mutation.py)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from crane_common import crane as crane_desc
from crane_common.params import defaults
from crane_sim.config import (
    FORCE_TOLERANCE,
    NODE_SPECS,
    build_params,
    force_rejection,
    initial_state,
    sim_specs,
)
from crane_sim.model import CraneParams
from crane_sim.params import FIELD_SPECS

CRANE = crane_desc.CraneDescription()


def values(**overrides) -> dict:
    merged = {**defaults(NODE_SPECS), **defaults(crane_desc.SPECS), **defaults(sim_specs())}
    merged.update({k.replace("__", "."): v for k, v in overrides.items()})
    return merged


def test_sim_parameters_are_the_plant_only_fields_with_their_defaults_and_ranges():
    specs = {s.name: s for s in sim_specs()}
    shared = {f"sim.{name}" for name in crane_desc.CraneDescription.__dataclass_fields__}
    assert not shared & set(specs) and "sim.rope_length" not in specs
    assert "sim.payload_mass_factor" in specs
    plant = CraneParams()
    for name, fs in FIELD_SPECS.items():
        spec = specs.get(f"sim.{name}")
        if spec is None:
            continue
        assert spec.default == getattr(plant, name)
        if fs.kind == "str":
            assert spec.choices == fs.choices
        elif fs.kind in ("float", "int"):
            assert spec.min == (None if math.isinf(fs.low) else fs.low)
            assert spec.max == (None if math.isinf(fs.high) else fs.high)
            assert spec.unit == ("" if fs.unit == "1" else fs.unit)


def test_the_plant_takes_the_crane_the_sim_fields_and_the_true_payload():
    params = build_params(
        values(
            crane__trolley_mass=20_000.0,
            sim__trolley_friction=500.0,
            sim__payload_mass_factor=1.5,
            initial__rope_length=25.0,
        )
    )
    assert params.trolley_mass == pytest.approx(20_000.0)
    assert params.trolley_friction == pytest.approx(500.0)
    # the plant integrates the true payload; the other nodes keep the nominal one
    assert params.payload_mass == pytest.approx(1.5 * CRANE.payload_mass)
    assert params.rope_length == pytest.approx(25.0)


def test_the_initial_parameters_set_the_start_state():
    state = initial_state(values(initial__gantry_position=3.0, initial__trolley_rate=0.1))
    assert state["gantry_position"] == 3.0 and state["trolley_rate"] == 0.1
    assert set(state) == {
        "trolley_position",
        "gantry_position",
        "rope_length",
        "trolley_angle",
        "trolley_rate",
        "gantry_angle",
        "gantry_rate",
    }


def force(trolley: float = 0.0, gantry: float = 0.0, hoist_rate: float = 0.0) -> SimpleNamespace:
    return SimpleNamespace(trolley=trolley, gantry=gantry, hoist_rate=hoist_rate)


def test_a_force_within_the_drives_limits_and_their_tolerance_is_applied():
    edge = 1.0 + 0.99 * FORCE_TOLERANCE
    ok = force(-CRANE.trolley_max_force * edge, CRANE.gantry_max_force * edge, -2.0)
    assert force_rejection(ok, CRANE) is None


@pytest.mark.parametrize(
    "msg, reason",
    [
        (force(trolley=math.nan), "non_finite_trolley"),
        (force(gantry=math.inf), "non_finite_gantry"),
        (force(hoist_rate=-math.inf), "non_finite_hoist_rate"),
        (force(trolley=1.06 * CRANE.trolley_max_force), "out_of_range_trolley"),
        (force(gantry=-1.06 * CRANE.gantry_max_force), "out_of_range_gantry"),
        (force(hoist_rate=1.06 * CRANE.hoist_max_rate), "out_of_range_hoist_rate"),
    ],
)
def test_a_force_no_drive_can_make_is_refused_with_the_reason(msg, reason):
    assert force_rejection(msg, CRANE) == reason
