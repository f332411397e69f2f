"""CranePlant: swing periods, winch, limits, end stops, wind, sensor, validation, API."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_sim import dynamics as dyn
from crane_sim.dynamics import IA, IB, IL, ILD, IVX, IVY, IWA, IWB, IX, IY
from crane_sim.kernels import impulse_response
from crane_sim.model import (
    CraneParams,
    CranePlant,
    PlantOutput,
    damping_ratio,
    natural_frequency,
    validate_field,
)
from crane_sim.wind import GustGenerator

P0 = CraneParams()


def _zero_crossing_period(plant: CranePlant, t_end: float, dt: float, attr: str) -> float:
    values, times = [], []
    for _ in range(int(round(t_end / dt))):
        out = plant.advance(0.0, 0.0, 0.0, dt)
        values.append(getattr(out, attr))
        times.append(out.time)
    th, t = np.array(values), np.array(times)
    idx = np.flatnonzero((th[:-1] > 0) & (th[1:] <= 0))
    crossings = t[idx] + (t[idx + 1] - t[idx]) * th[idx] / (th[idx] - th[idx + 1])
    assert len(crossings) >= 4
    return float(np.mean(np.diff(crossings)))


# ----------------------------------------------------------------- frequencies


def test_natural_frequency_matches_design_figures():
    """docs/design.md §3: 1.469 rad/s force-driven, 0.990 rad/s held (Table 1, l = 10 m)."""
    assert natural_frequency(P0, 10.0, trolley_held=False) == pytest.approx(1.469, abs=5e-4)
    assert natural_frequency(P0, 10.0, trolley_held=True) == pytest.approx(0.990, abs=5e-4)
    assert math.pi / natural_frequency(P0, 10.0, False) == pytest.approx(2.139, abs=1e-3)
    assert math.pi / natural_frequency(P0, 10.0, True) == pytest.approx(3.172, abs=1e-3)
    # gantry axis: the suspension point carries the portal too
    m_y = P0.trolley_mass + P0.gantry_mass
    expected = math.sqrt((m_y + P0.payload_mass) * P0.gravity / (m_y * 10.0))
    assert natural_frequency(P0, 10.0, False, axis="gantry") == pytest.approx(expected)
    with pytest.raises(ValueError, match="rope_length"):
        natural_frequency(P0, 0.0)


def test_free_trolley_swing_period_at_10_m():
    plant = CranePlant(P0, trolley_angle=0.01)
    period = _zero_crossing_period(plant, 25.0, 0.01, "trolley_angle")
    m, big_m, g, el = P0.payload_mass, P0.trolley_mass, P0.gravity, 10.0
    assert period == pytest.approx(
        2 * math.pi / math.sqrt((big_m + m) * g / (big_m * el)), rel=1e-4
    )


def test_held_trolley_swing_period_at_10_m():
    """An (effectively) infinitely heavy trolley holds the suspension point."""
    p = CraneParams(trolley_mass=1e13)
    plant = CranePlant(p, trolley_angle=0.01)
    period = _zero_crossing_period(plant, 30.0, 0.01, "trolley_angle")
    assert period == pytest.approx(2 * math.pi / math.sqrt(P0.gravity / 10.0), rel=1e-4)


def test_free_gantry_swing_period_uses_portal_mass():
    plant = CranePlant(P0, gantry_angle=0.01)
    period = _zero_crossing_period(plant, 25.0, 0.01, "gantry_angle")
    assert period == pytest.approx(2 * math.pi / natural_frequency(P0, axis="gantry"), rel=1e-4)


def test_damping_ratio_helper():
    p = CraneParams(sway_damping_ratio=0.1)
    assert damping_ratio(p, trolley_held=True) == pytest.approx(0.1)
    assert damping_ratio(p) == pytest.approx(0.1 * math.sqrt(55.0 / 25.0))


# ----------------------------------------------------------------------- winch


def test_winch_rate_and_acceleration_limits():
    plant = CranePlant(P0)
    rates, times = [0.0], [0.0]
    for _ in range(400):
        out = plant.advance(0.0, 0.0, 5.0, 0.01)  # command beyond hoist_max_rate
        rates.append(out.rope_rate)
        times.append(out.time)
    rates = np.array(rates)
    acc = np.diff(rates) / np.diff(times)
    assert np.max(rates) <= P0.hoist_max_rate + 1e-9
    assert rates[-1] == pytest.approx(P0.hoist_max_rate, rel=1e-9)
    assert np.max(np.abs(acc)) <= P0.hoist_max_accel * (1 + 1e-9)
    # accel-limited ramp: 1 m/s^2 for the first second
    assert rates[100] == pytest.approx(1.0, rel=1e-6)


def test_winch_first_order_lag_for_small_commands():
    """Below the acceleration limit the rope rate is v (1 - exp(-t/tau))."""
    plant = CranePlant(P0)
    v, tau = 0.02, P0.hoist_time_constant
    for k in range(1, 11):
        out = plant.advance(0.0, 0.0, v, 0.01)
        assert out.rope_rate == pytest.approx(v * (1 - math.exp(-k * 0.01 / tau)), rel=1e-7)


def test_rope_limits_stop_the_winch():
    p = CraneParams(rope_limits=True, rope_length=6.0)
    plant = CranePlant(p)
    rates = []
    for _ in range(800):
        out = plant.advance(0.0, 0.0, -2.0, 0.01)  # hoist up (shorten) into rope_min
        rates.append(out.rope_rate)
        assert out.rope_length >= p.rope_min - 1e-12
    assert out.rope_length == pytest.approx(p.rope_min, abs=1e-9)
    assert out.rope_rate == 0.0
    assert plant.rope_limit_stops == 1
    # it braked within the acceleration limit (no crash stop)
    assert np.max(np.abs(np.diff(rates))) / 0.01 <= p.hoist_max_accel * (1 + 1e-6)
    # and lowering from the limit works again
    out = plant.advance(0.0, 0.0, 1.0, 1.0)
    assert out.rope_length > p.rope_min


def test_rope_limits_are_off_by_default():
    plant = CranePlant(CraneParams(rope_length=3.0))
    out = plant.advance(0.0, 0.0, -1.0, 2.5)
    assert out.rope_length < P0.rope_min
    assert plant.rope_limit_stops == 0


def test_rope_floor_keeps_model_defined_without_limits():
    plant = CranePlant(CraneParams(rope_length=2.0), trolley_angle=0.05)
    out = plant.advance(0.0, 0.0, -2.0, 5.0)
    assert out.rope_length == pytest.approx(dyn.ROPE_FLOOR)
    assert out.rope_rate == 0.0
    assert plant.rope_limit_stops == 1
    assert all(math.isfinite(v) for v in plant.state)


def test_a_rope_stop_keeps_the_horizontal_momentum():
    """The winch stopped hard at the rope floor is an impulse along the rope, internal to
    trolley and load: with no horizontal force on them the horizontal momentum
    P = (M + m) vx + m (L' sin a + L a' cos a) is kept through the stop. Setting L' = 0
    without the impulse changes P by about m L' sin a (here -52 kN s); the stop's snap of
    L onto the floor (the step overshot it) leaves a small rest (-0.7 kN s)."""
    p = CraneParams(rope_length=2.0, sway_damping_ratio=0.0, trolley_friction=0.0)
    plant = CranePlant(p, trolley_angle=0.3)

    def momentum() -> float:
        _x, _y, a, _b, rope, vx, _vy, wa, _wb, ld = plant.state
        load_vx = vx + ld * math.sin(a) + rope * wa * math.cos(a)
        return p.trolley_mass * vx + p.payload_mass * load_vx

    start = momentum()
    for _ in range(600):
        before, rate, angle = momentum(), plant.state[ILD], plant.state[IA]
        plant.advance(0.0, 0.0, -2.0, 0.01)  # hoist up hard into the floor
        if plant.rope_limit_stops:
            break
        assert momentum() == pytest.approx(start, abs=1e-6 * p.payload_mass)  # free flight
    scale = abs(p.payload_mass * rate * math.sin(angle))  # what the impulse must make up
    assert abs(rate) > 1.0 and scale > 10_000.0  # a real impact, not a braked stop
    assert abs(momentum() - before) < 0.05 * scale


# ------------------------------------------------------------------ end stops


def test_end_stops_clamp_and_count():
    p = CraneParams(end_stops=True, trolley_max=3.0)
    plant = CranePlant(p)
    for _ in range(300):
        out = plant.advance(2e4, 0.0, 0.0, 0.02)
        assert out.trolley_position <= 3.0
    assert out.trolley_position == 3.0
    assert out.trolley_velocity == 0.0
    assert plant.trolley_stop_contacts == 1  # resting against the stop counts once
    plant.advance(-2e4, 0.0, 0.0, 2.0)
    assert plant.output().trolley_position < 3.0
    assert plant.trolley_stop_contacts == 1
    for _ in range(1000):
        plant.advance(2e4, 0.0, 0.0, 0.02)
    assert plant.output().trolley_position == 3.0
    assert plant.trolley_stop_contacts >= 2  # the swinging load may bounce it off again
    # without end stops the trolley runs through
    free = CranePlant(CraneParams(trolley_max=3.0))
    assert free.advance(2e4, 0.0, 0.0, 6.0).trolley_position > 3.0


def test_gantry_end_stop():
    p = CraneParams(end_stops=True, gantry_min=-1.0)
    plant = CranePlant(p)
    out = plant.advance(0.0, -5e4, 0.0, 10.0)
    assert out.gantry_position == -1.0
    assert out.gantry_velocity == 0.0
    assert plant.gantry_stop_contacts == 1


def _load_velocity(s: list[float]) -> np.ndarray:
    return np.array(
        dyn._load_velocity(
            [s[IX], s[IY], s[IA], s[IB]], [s[IVX], s[IVY], s[IWA], s[IWB]], s[IL], s[ILD]
        ),
        dtype=float,
    )


@pytest.mark.parametrize("axis", [0, 1])
def test_stop_impulse_changes_load_velocity_only_along_the_rope(axis: int):
    """A hard stop acts on the suspension point; the load only feels it through the rope
    (rigid), so its velocity changes along the rope direction only."""
    s = [0.0, 0.0, 0.3, -0.2, 12.0, 1.2, -0.7, 0.1, 0.3, 0.0]
    dq = impulse_response(
        s[IA],
        s[IB],
        s[IL],
        float(axis == 0),
        float(axis == 1),
        P0.trolley_mass,
        P0.gantry_mass,
        P0.payload_mass,
    )
    v_axis = s[IVX] if axis == 0 else s[IVY]
    scale = -v_axis / dq[axis]
    after = list(s)
    for i, j in enumerate((IVX, IVY, IWA, IWB)):
        after[j] += scale * dq[i]
    assert after[IVX if axis == 0 else IVY] == pytest.approx(0.0, abs=1e-15)
    dv = _load_velocity(after) - _load_velocity(s)
    u = np.array(dyn.rope_direction(s[IA], s[IB]))
    assert np.linalg.norm(np.cross(dv, u)) < 1e-12 * np.linalg.norm(dv) + 1e-15


# ------------------------------------------------------------------------ wind


def test_steady_wind_deflects_held_load():
    """Held trolley, damped sway: the load settles at atan(W / (m g))."""
    p = CraneParams(trolley_mass=1e13, wind_force=3e4, sway_damping_ratio=0.5)
    out = CranePlant(p).advance(0.0, 0.0, 0.0, 40.0)
    assert out.trolley_angle == pytest.approx(
        math.atan(3e4 / (p.payload_mass * p.gravity)), rel=1e-6
    )


def test_gusts_are_deterministic_given_seed():
    p = CraneParams(wind_gust_std=2e3, wind_seed=5)
    a, b = CranePlant(p), CranePlant(p)
    c = CranePlant(p.replace_checked(wind_seed=6))
    for _ in range(200):
        oa, ob, oc = (pl.advance(0.0, 0.0, 0.0, 0.01) for pl in (a, b, c))
    assert oa == ob
    assert oa.trolley_angle != oc.trolley_angle
    assert abs(oa.gantry_angle) > 1e-5  # the gusts act along y too


def test_wind_force_reports_the_steady_part_plus_the_gust_that_acted():
    steady = CranePlant(CraneParams(wind_force=3e3, wind_force_y=-1e3))
    steady.advance(0.0, 0.0, 0.0, 0.5)
    assert steady.wind_force() == (3e3, -1e3)
    p = CraneParams(wind_force=3e3, wind_gust_std=1.5e3, wind_seed=2)
    plant = CranePlant(p)
    gusts = GustGenerator(p.wind_gust_std, p.wind_gust_time_constant, p.dt, p.wind_seed)
    seen = []
    for _ in range(20):
        plant.advance(0.0, 0.0, 0.0, 0.01)
        seen.append(plant.wind_force())
    gx, gy = gusts.take(len(seen) * round(0.01 / p.dt))
    step = round(0.01 / p.dt)
    assert_allclose([s[0] for s in seen], 3e3 + np.array(gx[step - 1 :: step]), rtol=1e-12)
    assert_allclose([s[1] for s in seen], np.array(gy[step - 1 :: step]), rtol=1e-12)


def test_gust_generator_statistics_and_chunking():
    sigma, tau, dt = 1000.0, 0.5, 0.01
    gen = GustGenerator(sigma, tau, dt, seed=1)
    gx, gy = gen.take(200_000)
    x = np.array(gx)
    assert np.std(x) == pytest.approx(sigma, rel=0.05)
    assert np.std(gy) == pytest.approx(sigma, rel=0.05)
    lag = int(round(tau / dt))
    rho = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert rho == pytest.approx(math.exp(-1.0), abs=0.03)
    one = GustGenerator(sigma, tau, dt, seed=9).take(15)
    g2 = GustGenerator(sigma, tau, dt, seed=9)
    parts = g2.take(10), g2.take(5)
    assert_allclose(one[0], parts[0][0] + parts[1][0], rtol=1e-14)


# ---------------------------------------------------------------------- sensor


def test_sensor_latency_delays_the_sway():
    latency = 0.05
    p = CraneParams(sensor_latency=latency)
    delayed, exact = CranePlant(p, trolley_angle=0.1), CranePlant(P0, trolley_angle=0.1)
    history = {}
    for k in range(300):
        od = delayed.advance(1e4, 0.0, 0.0, 0.01)
        oe = exact.advance(1e4, 0.0, 0.0, 0.01)
        history[k + 1] = oe
        if k + 1 > 5:
            ref = history[k + 1 - 5]
            assert od.trolley_angle == pytest.approx(ref.trolley_angle, abs=1e-14)
            assert od.trolley_rate == pytest.approx(ref.trolley_rate, abs=1e-14)
        assert od.trolley_position == pytest.approx(oe.trolley_position, abs=1e-12)
    assert delayed.true_output().trolley_angle == pytest.approx(oe.trolley_angle, abs=1e-14)


def test_sensor_noise_statistics_and_repeatability():
    p = CraneParams(sensor_angle_noise=1e-3, sensor_rate_noise=2e-3, sensor_seed=3)
    plant = CranePlant(p, trolley_angle=0.05)
    errs = []
    for _ in range(3000):
        out = plant.advance(0.0, 0.0, 0.0, 0.01)
        assert plant.output() == out  # same instant, same reading
        true = plant.true_output()
        errs.append(
            [
                out.trolley_angle - true.trolley_angle,
                out.trolley_rate - true.trolley_rate,
                out.gantry_angle - true.gantry_angle,
                out.gantry_rate - true.gantry_rate,
            ]
        )
    errs = np.array(errs)
    assert_allclose(np.std(errs, axis=0), [1e-3, 2e-3, 1e-3, 2e-3], rtol=0.06)
    assert_allclose(np.mean(errs, axis=0), 0.0, atol=2e-4)
    again = CranePlant(p, trolley_angle=0.05)
    for _ in range(3000):
        out2 = again.advance(0.0, 0.0, 0.0, 0.01)
    assert out2 == out


# ----------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("trolley_mass", 0.0),
        ("trolley_mass", -1.0),
        ("payload_mass", float("nan")),
        ("gantry_mass", float("inf")),
        ("gravity", 0.0),
        ("rope_min", 0.0),
        ("hoist_max_rate", -2.0),
        ("hoist_max_accel", 0.0),
        ("sway_damping_ratio", 1.0),
        ("sway_damping_ratio", -0.1),
        ("trolley_friction", -1.0),
        ("wind_gust_std", -5.0),
        ("sensor_latency", -0.01),
        ("dt", 0.0),
        ("dt", -1e-3),
        ("dt", 1.0),
        ("end_stops", 1),
        ("trolley_mass", True),
        ("wind_seed", 1.5),
        ("rope_length", "10"),
    ],
)
def test_params_reject_bad_single_values(field: str, value: object):
    with pytest.raises(ValueError) as err:
        CraneParams(**{field: value})
    msg = str(err.value)
    assert field in msg
    assert repr(value) in msg
    reason = validate_field(field, value)
    assert reason is not None and field in reason


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"rope_min": 50.0}, "rope_min"),
        ({"rope_min": 60.0, "rope_max": 55.0, "rope_length": 58.0}, "rope_min"),
        ({"rope_length": 1.0}, "rope_length"),
        ({"rope_length": 60.0}, "rope_length"),
        ({"trolley_min": 40.0}, "trolley_min"),
        ({"gantry_max": -60.0}, "gantry_min"),
        ({"dt": 0.02, "hoist_time_constant": 0.01}, "dt"),
    ],
)
def test_params_reject_bad_combinations(changes: dict, needle: str):
    with pytest.raises(ValueError, match=needle):
        CraneParams(**changes)
    with pytest.raises(ValueError, match=needle):
        P0.replace_checked(**changes)


def test_validate_field_and_replace_checked():
    assert validate_field("payload_mass", 32_000.0) is None
    assert validate_field("payload_mass", 32_000) is None  # ints are fine for floats
    assert "allowed range" in validate_field("payload_mass", -3.0)
    assert "not a crane parameter" in validate_field("colour", 1.0)
    # with the current params, cross-field rules are checked too
    assert validate_field("rope_max", 5.0) is None
    reason = validate_field("rope_max", 5.0, P0)  # rope_length 10 m would be outside
    assert reason is not None and "rope_length" in reason
    p = P0.replace_checked(payload_mass=31_500.0)
    assert p.payload_mass == 31_500.0 and P0.payload_mass == 30_000.0
    with pytest.raises(ValueError, match="not a CraneParams field"):
        P0.replace_checked(colour=1.0)


def test_defaults_are_paper_table_1_and_effects_off():
    p = CraneParams()
    assert (p.trolley_mass, p.payload_mass, p.rope_length, p.gravity) == (25e3, 30e3, 10.0, 9.81)
    assert (p.trolley_min, p.trolley_max) == (-17.0, 37.0)
    assert p.dt == 1e-3
    assert not p.end_stops and not p.rope_limits
    assert p.sway_damping_ratio == p.trolley_friction == p.wind_force == p.wind_gust_std == 0
    assert p.sensor_angle_noise == p.sensor_rate_noise == p.sensor_latency == 0


# ------------------------------------------------------------------------ API


def test_advance_time_accounting():
    plant = CranePlant(P0)
    for _ in range(100):
        plant.advance(0.0, 0.0, 0.0, 0.01)
    assert plant.steps == 1000
    assert plant.time == pytest.approx(1.0, abs=1e-12)
    plant.advance(0.0, 0.0, 0.0, 0.0105)  # 10.5 steps: 10 now, the half carried
    assert plant.steps == 1010
    plant.advance(0.0, 0.0, 0.0, 0.0005)
    assert plant.steps == 1011
    out = plant.advance(0.0, 0.0, 0.0, 0.0)
    assert isinstance(out, PlantOutput) and out.time == pytest.approx(1.011)


@pytest.mark.parametrize(
    "args",
    [
        (float("nan"), 0.0, 0.0, 0.01),
        (0.0, float("inf"), 0.0, 0.01),
        (0.0, 0.0, float("nan"), 0.01),
        (0.0, 0.0, 0.0, -0.01),
    ],
)
def test_advance_rejects_bad_inputs_without_integrating(args: tuple):
    plant = CranePlant(P0, trolley_angle=0.1)
    before = plant.state
    with pytest.raises(ValueError):
        plant.advance(*args)
    assert_allclose(plant.state, before, rtol=0, atol=0)
    assert plant.time == 0.0


def test_initial_conditions_are_validated():
    with pytest.raises(ValueError, match="rope_length"):
        CranePlant(P0, rope_length=100.0)
    with pytest.raises(ValueError, match="trolley_angle"):
        CranePlant(P0, trolley_angle=2.0)
    with pytest.raises(ValueError, match="end stops"):
        CranePlant(CraneParams(end_stops=True), trolley_position=40.0)
    with pytest.raises(ValueError, match="trolley_velocity"):
        CranePlant(P0, trolley_velocity=float("nan"))


def test_output_sign_conventions():
    """+ trolley_angle: load at +x of the suspension point; + gantry_angle: load at +y;
    a +x force accelerates the trolley and swings the load back (negative angle)."""
    plant = CranePlant(P0, trolley_angle=0.1, gantry_angle=-0.2, rope_rate=0.0)
    r = dyn.load_position(plant.state)
    assert r[0] > 0 and r[1] < 0 and r[2] < 0
    out = plant.true_output()
    assert out.trolley_angle == pytest.approx(0.1)
    assert out.gantry_angle == pytest.approx(-0.2)
    out = CranePlant(P0).advance(2e4, 0.0, 0.5, 0.5)
    assert out.trolley_velocity > 0 and out.trolley_acceleration > 0
    assert out.trolley_angle < 0 and out.trolley_rate < 0
    assert out.rope_rate > 0 and out.rope_length > P0.rope_length


def test_planar_and_spatial_kernels_agree_on_the_plane():
    """The plant's planar fast path gives what the spatial kernel gives."""
    from crane_sim.kernels import Coeffs, Counters, integrate_spatial

    p = CraneParams(
        sway_damping_ratio=0.02,
        trolley_friction=50.0,
        wind_force=200.0,
        end_stops=True,
        trolley_max=4.0,
        rope_limits=True,
    )
    plant = CranePlant(p, trolley_angle=0.1)
    s = list(plant.state)
    for fx, hr in [(2e4, -1.0), (-1e4, 2.0), (3e4, 0.0)]:
        plant.advance(fx, 0.0, hr, 2.0)
    cnt = Counters()
    k = Coeffs.from_params(p)
    for fx, hr in [(2e4, -1.0), (-1e4, 2.0), (3e4, 0.0)]:
        integrate_spatial(s, 2000, k, fx, 0.0, hr, p.wind_force, 0.0, cnt)
    assert_allclose(plant.state, s, rtol=1e-12, atol=1e-12)
    assert plant.trolley_stop_contacts == cnt.trolley_contacts >= 1


def test_the_output_is_a_whole_frozen_plant_output():
    """``_output`` fills the instance's dict instead of running the frozen __init__: the
    object must be the one __init__ would build, every field set, and still frozen."""
    import dataclasses

    plant = CranePlant(CraneParams(), trolley_angle=0.05, trolley_rate=0.01, gantry_angle=0.02)
    out = plant.advance(1e4, 2e3, 0.1, 0.05)
    names = [f.name for f in dataclasses.fields(PlantOutput)]
    assert list(vars(out)) == names
    assert out == PlantOutput(**vars(out))
    assert repr(out) == repr(PlantOutput(**vars(out)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        out.trolley_position = 0.0  # type: ignore[misc]
