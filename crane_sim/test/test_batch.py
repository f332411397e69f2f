"""The vectorized path equals the scalar plant, scenario by scenario."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_sim.batch import VECTOR_FIELDS, BatchOutput, CraneBatch
from crane_sim.dynamics import IA, IB, IL, IVY, IWA, IWB, IY
from crane_sim.model import CraneParams, CranePlant

OUTPUT_FIELDS = [f.name for f in dataclasses.fields(BatchOutput) if f.name != "time"]


def _run_both(base: CraneParams, per: dict, states: np.ndarray, inputs, dt_ctrl: float):
    n = states.shape[0]
    batch = CraneBatch(base, n, per_scenario=per, state=states)
    plants = [
        CranePlant.from_state(
            base.replace_checked(**{k: float(v[i]) for k, v in per.items()}), states[i]
        )
        for i in range(n)
    ]
    for fx, fy, hr in inputs:
        bo = batch.advance(fx, fy, hr, dt_ctrl)
        outs = [
            pl.advance(*(float(np.broadcast_to(u, (n,))[i]) for u in (fx, fy, hr)), dt_ctrl)
            for i, pl in enumerate(plants)
        ]
    return batch, plants, bo, outs


def _random_states(rng: np.random.Generator, n: int, ropes: np.ndarray, planar: bool) -> np.ndarray:
    s = np.zeros((n, 10))
    s[:, IL] = ropes
    s[:, IA] = rng.uniform(-0.2, 0.2, n)
    s[:, IWA] = rng.uniform(-0.1, 0.1, n)
    if not planar:
        s[:, IB] = rng.uniform(-0.2, 0.2, n)
        s[:, IWB] = rng.uniform(-0.1, 0.1, n)
    return s


def test_batch_equals_scalar_spatial_with_every_effect():
    """3-D sway, hoisting into the rope limits, end stops hit, damping, friction, wind, and
    per-scenario payload mass and rope length."""
    rng = np.random.default_rng(42)
    n = 8
    base = CraneParams(
        sway_damping_ratio=0.03,
        trolley_friction=200.0,
        gantry_friction=400.0,
        wind_force=600.0,
        wind_force_y=-400.0,
        end_stops=True,
        trolley_max=2.0,
        gantry_min=-1.5,
        rope_limits=True,
        rope_min=4.0,
    )
    masses = rng.uniform(20e3, 40e3, n)
    ropes = rng.uniform(5.0, 7.0, n)
    per = {"payload_mass": masses, "rope_length": ropes}
    states = _random_states(rng, n, ropes, planar=False)
    fx, fy, hr = rng.uniform(2e4, 3e4, n), rng.uniform(-8e4, -6e4, n), rng.uniform(-2.5, -1.5, n)
    inputs = [(fx * (1 + 0.5 * np.cos(0.1 * k)), fy, hr) for k in range(300)]
    batch, plants, bo, outs = _run_both(base, per, states, inputs, 0.02)
    scalar_state = np.array([pl.state for pl in plants])
    assert_allclose(batch.state, scalar_state, rtol=1e-10, atol=1e-10)
    for name in OUTPUT_FIELDS:
        assert_allclose(
            getattr(bo, name), [getattr(o, name) for o in outs], rtol=1e-9, atol=1e-9, err_msg=name
        )
    assert bo.time == pytest.approx(outs[0].time)
    # the scenario really exercised the constraints, identically
    assert_allclose(batch.trolley_stop_contacts, [pl.trolley_stop_contacts for pl in plants])
    assert_allclose(batch.gantry_stop_contacts, [pl.gantry_stop_contacts for pl in plants])
    assert_allclose(batch.rope_limit_stops, [pl.rope_limit_stops for pl in plants])
    assert batch.trolley_stop_contacts.min() >= 1
    assert batch.gantry_stop_contacts.min() >= 1
    assert batch.rope_limit_stops.min() >= 1


def test_batch_equals_scalar_planar_fast_path():
    """Gantry still, no out-of-plane sway: the planar paths of both must agree."""
    rng = np.random.default_rng(1)
    n = 6
    base = CraneParams()
    ropes = rng.uniform(5.0, 20.0, n)
    per = {"rope_length": ropes, "trolley_mass": rng.uniform(2e4, 3e4, n)}
    states = _random_states(rng, n, ropes, planar=True)
    inputs = [(2e4 if k < 250 else -1e4, 0.0, 0.0) for k in range(500)]
    batch, plants, bo, outs = _run_both(base, per, states, inputs, 0.01)
    assert_allclose(batch.state, [pl.state for pl in plants], rtol=1e-11, atol=1e-11)
    assert np.all(batch.state[:, IB] == 0.0)


def test_a_gantry_coasting_with_no_gantry_force_moves_in_the_batch_too():
    """Zero gantry force is not a still gantry: one that coasts at 1 m/s (a scenario's
    initial speed) must not take the planar fast path, which would freeze it at y = 0."""
    base = CraneParams(gantry_friction=0.0)
    states = np.zeros((2, 10))
    states[:, IL] = [10.0, 20.0]
    states[:, IVY] = 1.0  # [m/s]
    inputs = [(1e4, 0.0, 0.0)] * 100  # 1 s, trolley pushed, gantry force exactly 0.0
    batch, plants, _bo, _outs = _run_both(base, {}, states, inputs, 0.01)
    assert_allclose(batch.state, [pl.state for pl in plants], rtol=1e-11, atol=1e-11)
    assert_allclose(batch.state[:, IY], 1.0, rtol=1e-3)  # it travelled its 1 m


def test_batch_hoisting_without_limits_and_friction():
    rng = np.random.default_rng(5)
    n = 5
    base = CraneParams(trolley_friction=500.0, sway_damping_ratio=0.01)
    ropes = rng.uniform(8.0, 12.0, n)
    per = {"rope_length": ropes, "hoist_max_accel": rng.uniform(0.5, 1.5, n)}
    states = _random_states(rng, n, ropes, planar=True)
    inputs = [(1e4, 0.0, rng.uniform(-1, 1, n)) for _ in range(100)]
    batch, plants, _, _ = _run_both(base, per, states, inputs, 0.02)
    assert_allclose(batch.state, [pl.state for pl in plants], rtol=1e-11, atol=1e-11)


def test_from_params_and_validation():
    params = [CraneParams(payload_mass=m) for m in (20e3, 30e3, 40e3)]
    batch = CraneBatch.from_params(params)
    out = batch.advance(2e4, 0.0, 0.0, 1.0)
    # heavier payload, slower trolley under the same force
    assert np.all(np.diff(out.trolley_velocity) < 0)
    with pytest.raises(ValueError, match="dt"):
        CraneBatch.from_params([CraneParams(), CraneParams(dt=5e-4)])
    with pytest.raises(ValueError, match="gust"):
        CraneBatch(CraneParams(wind_gust_std=1.0), 2)
    with pytest.raises(ValueError, match="sensor"):
        CraneBatch(CraneParams(sensor_latency=0.1), 2)
    with pytest.raises(ValueError, match="cannot vary"):
        CraneBatch(CraneParams(), 2, per_scenario={"dt": [1e-3, 2e-3]})
    with pytest.raises(ValueError, match="payload_mass"):
        CraneBatch(CraneParams(), 2, per_scenario={"payload_mass": [3e4, -1.0]})
    with pytest.raises(ValueError, match="finite"):
        batch.advance([1.0, np.nan, 0.0], 0.0, 0.0, 0.1)
    with pytest.raises(ValueError, match="shape"):
        batch.advance([1.0, 2.0], 0.0, 0.0, 0.1)
    assert set(VECTOR_FIELDS) <= {f.name for f in dataclasses.fields(CraneParams)}
