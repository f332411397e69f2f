"""Equations of motion: Lagrangian finite differences, paper 000 reduction, energy,
linearized model, momentum balance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.linalg import expm

from crane_sim import codegen, eom
from crane_sim import dynamics as dyn
from crane_sim.dynamics import IA, IB, IL, ILD, IVX, IVY, IWA, IWB, IX, IY
from crane_sim.kernels import Coeffs, Counters, integrate_planar, integrate_spatial
from crane_sim.model import CraneParams, CranePlant

P0 = CraneParams()


# --------------------------------------------------------------------- helpers


def _fd_lagrange_accelerations(
    p: CraneParams, s: np.ndarray, fx: float, fy: float, rope_acc: float
) -> np.ndarray:
    r"""q_ddot from the Euler-Lagrange equations of ``dyn.lagrangian``, numerically.

    d/dt dL/dqdot = H qddot + C qdot + dL/dqdot/dl * ldot + dL/dqdot/dldot * lddot, so
    H qddot = Q + dL/dq - C qdot - (...) with H = d2L/dqdot2, C = d2L/dqdot dq. First
    derivatives by complex step (exact to round-off), second by central differences.
    """
    q, qd, el, eld = s[[IX, IY, IA, IB]], s[[IVX, IVY, IWA, IWB]], s[IL], s[ILD]
    eye = np.eye(4)
    hc = 1e-30

    def lag(q_, qd_, el_, eld_):
        return dyn.lagrangian(q_, qd_, el_, eld_, p)

    def grad_qd(q_, qd_, el_, eld_):
        return np.array([lag(q_, qd_ + 1j * hc * eye[i], el_, eld_).imag / hc for i in range(4)])

    def grad_q(q_, qd_, el_, eld_):
        return np.array([lag(q_ + 1j * hc * eye[i], qd_, el_, eld_).imag / hc for i in range(4)])

    e = 1e-5
    h_mat = np.empty((4, 4))
    c_mat = np.empty((4, 4))
    for j in range(4):
        h_mat[:, j] = (
            grad_qd(q, qd + e * eye[j], el, eld) - grad_qd(q, qd - e * eye[j], el, eld)
        ) / (2 * e)
        c_mat[:, j] = (
            grad_qd(q + e * eye[j], qd, el, eld) - grad_qd(q - e * eye[j], qd, el, eld)
        ) / (2 * e)
    d_el = (grad_qd(q, qd, el + e, eld) - grad_qd(q, qd, el - e, eld)) / (2 * e)
    d_eld = (grad_qd(q, qd, el, eld + e) - grad_qd(q, qd, el, eld - e)) / (2 * e)
    gen_q = dyn.generalized_forces(p, s, fx, fy, p.wind_force, p.wind_force_y)
    rhs = gen_q + grad_q(q, qd, el, eld) - c_mat @ qd - d_el * eld - d_eld * rope_acc
    return np.linalg.solve(h_mat, rhs)


def _closed_form(p: CraneParams, s: np.ndarray, fx: float, fy: float, rope_acc: float):
    return np.array(
        dyn.accelerations(
            s[IVX],
            s[IVY],
            s[IA],
            s[IB],
            s[IWA],
            s[IWB],
            s[IL],
            s[ILD],
            rope_acc,
            fx,
            fy,
            trolley_mass=p.trolley_mass,
            gantry_mass=p.gantry_mass,
            payload_mass=p.payload_mass,
            gravity=p.gravity,
            trolley_friction=p.trolley_friction,
            gantry_friction=p.gantry_friction,
            damping_ratio=p.sway_damping_ratio,
            wind_x=p.wind_force,
            wind_y=p.wind_force_y,
        )
    )


def _random_state(rng: np.random.Generator) -> np.ndarray:
    s = np.zeros(10)
    s[IX], s[IY] = rng.uniform(-10, 10, 2)
    s[IA], s[IB] = rng.uniform(-0.7, 0.7, 2)
    s[IL] = rng.uniform(2.0, 40.0)
    s[IVX], s[IVY] = rng.uniform(-2, 2, 2)
    s[IWA], s[IWB] = rng.uniform(-1, 1, 2)
    s[ILD] = rng.uniform(-2, 2)
    return s


# ------------------------------------------------------------ Lagrangian check


def test_closed_form_equals_lagrangian_finite_differences():
    """The implemented accelerations equal those of the Lagrangian to 1e-6 (random states,
    random parameters, every generalized force on, rope moving and accelerating)."""
    rng = np.random.default_rng(20240503)
    for _ in range(25):
        p = CraneParams(
            trolley_mass=rng.uniform(5e3, 5e4),
            payload_mass=rng.uniform(1e3, 6e4),
            gantry_mass=rng.uniform(5e4, 3e5),
            sway_damping_ratio=rng.uniform(0, 0.3),
            trolley_friction=rng.uniform(0, 5e3),
            gantry_friction=rng.uniform(0, 5e3),
            wind_force=rng.uniform(-5e3, 5e3),
            wind_force_y=rng.uniform(-5e3, 5e3),
        )
        s = _random_state(rng)
        fx, fy, rope_acc = rng.uniform(-5e4, 5e4), rng.uniform(-5e4, 5e4), rng.uniform(-1, 1)
        expected = _fd_lagrange_accelerations(p, s, fx, fy, rope_acc)
        assert_allclose(_closed_form(p, s, fx, fy, rope_acc), expected, rtol=1e-6, atol=1e-6)


def test_fd_check_detects_a_wrong_term():
    """The finite-difference check is sharp: dropping the rope-rate Coriolis term fails it."""
    rng = np.random.default_rng(7)
    s = _random_state(rng)
    s[ILD] = 1.5
    good = _fd_lagrange_accelerations(P0, s, 1e4, 0.0, 0.0)
    s_wrong = s.copy()
    s_wrong[ILD] = 0.0  # closed form without the l_dot terms
    wrong = _closed_form(P0, s_wrong, 1e4, 0.0, 0.0)
    assert np.max(np.abs(wrong - good)) > 1e-3


def test_planar_reduces_to_paper_eqs_9_10():
    """Gantry and hoist still, no out-of-plane sway: Eqs. (9)-(10) of paper 000."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        th, w, v = rng.uniform(-1.2, 1.2), rng.uniform(-2, 2), rng.uniform(-2, 2)
        force, el = rng.uniform(-4e4, 4e4), rng.uniform(2, 50)
        s = np.zeros(10)
        s[IA], s[IWA], s[IVX], s[IL] = th, w, v, el
        ax, ay, aa, ab = _closed_form(P0, s, force, 0.0, 0.0)
        ref = dyn.paper_planar_rhs(
            [0.0, v, th, w], force, P0.trolley_mass, P0.payload_mass, P0.gravity, el
        )
        assert_allclose([ax, aa], [ref[1], ref[3]], rtol=1e-12, atol=1e-12)
        assert ay == pytest.approx(0.0, abs=1e-15)
        assert ab == pytest.approx(0.0, abs=1e-15)


def _eom_constants(p: CraneParams, fx: float, fy: float) -> dict:
    m = p.payload_mass
    return {
        "g": p.gravity,
        "m": m,
        "inv_m": 1.0 / m,
        "big_m": p.trolley_mass,
        "myy": p.trolley_mass + p.gantry_mass,
        "cx": p.trolley_friction,
        "cy": p.gantry_friction,
        "zk": 2.0 * p.sway_damping_ratio * math.sqrt(p.gravity),
        "force_x": fx,
        "force_y": fy,
        "wind_x": p.wind_force,
        "wind_y": p.wind_force_y,
        "damped": p.sway_damping_ratio != 0.0,
        "hoist_on": False,
    }


def test_the_one_definition_is_the_closed_form():
    """eom's spatial and planar right-hand sides (which both plants integrate) give the
    accelerations of dynamics.accelerations (checked against the Lagrangian above)."""
    rng = np.random.default_rng(4)
    p = CraneParams(
        sway_damping_ratio=0.1,
        trolley_friction=300.0,
        gantry_friction=200.0,
        wind_force=800.0,
        wind_force_y=-300.0,
    )
    for _ in range(20):
        s = _random_state(rng)
        k = _eom_constants(p, 2e4, -1e4)
        got = eom.spatial_rhs(*s[[IVX, IVY, IA, IB, IWA, IWB, IL, ILD]], **k)
        assert_allclose(got[:4], _closed_form(p, s, 2e4, -1e4, 0.0), rtol=1e-12, atol=1e-12)
        s[IB] = s[IWB] = s[IVY] = 0.0
        pp = p.replace_checked(wind_force_y=0.0)
        kp = {n: v for n, v in _eom_constants(pp, 2e4, 0.0).items() if n not in _SPATIAL_ONLY}
        ax, aa, _ = eom.planar_rhs(*s[[IVX, IA, IWA, IL, ILD]], **kp)
        full = _closed_form(pp, s, 2e4, 0.0, 0.0)
        assert_allclose([ax, aa], full[[0, 2]], rtol=1e-12, atol=1e-12)


_SPATIAL_ONLY = ("myy", "cy", "force_y", "wind_y")


def test_generated_scalar_code_has_the_definitions_bits():
    """The scalar plant's generated right-hand side is the definition to the bit (exact
    folding only), and the batch's numpy code agrees with it to round-off."""
    rng = np.random.default_rng(11)
    p = CraneParams(sway_damping_ratio=0.05, trolley_friction=120.0, wind_force=500.0)
    k = _eom_constants(p, 1.5e4, 0.0)
    flags = {n: k.pop(n) for n in ("damped", "hoist_on")}
    k = {n: v for n, v in k.items() if n not in _SPATIAL_ONLY}
    steps = {"h": 1e-3, "h2": 5e-4, "h6": 1e-3 / 6.0, "hh6": 1e-6 / 6.0}
    inline = {"winch_acceleration": eom.winch_acceleration, "cos_of": eom.cos_exact}
    f, f_np = (
        codegen.make_step(
            eom.planar_rhs,
            pos=("x", "a", "rope"),
            vel=("vx", "wa", "ld"),
            flags={**flags, "limits": False},
            values={**k, **steps},
            namespace=namespace,
            inline=inline,
            loose=loose,
        )[1]
        for namespace, loose in ((codegen.MATH, False), (codegen.NUMPY, True))
    )
    for _ in range(200):
        s = _random_state(rng)
        args = [float(v) for v in s[[IVX, IA, IWA, IL, ILD]]]
        want = eom.planar_rhs(*args, **k, **flags)
        assert f(*args) == want  # bit for bit
        ax, aa, *_ = f_np(*(np.array([v]) for v in args))
        assert_allclose([ax[0], aa[0]], want[:2], rtol=1e-14)


def _rk4_reference(p, s, fx, fy, hr, n):
    h = p.dt
    y = np.array(s, dtype=float)
    for _ in range(n):
        k1 = dyn.state_derivative(p, y, fx, fy, hr)
        k2 = dyn.state_derivative(p, y + h / 2 * k1, fx, fy, hr)
        k3 = dyn.state_derivative(p, y + h / 2 * k2, fx, fy, hr)
        k4 = dyn.state_derivative(p, y + h * k3, fx, fy, hr)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def test_kernels_are_rk4_of_the_closed_form():
    """The scalar kernels integrate the closed form (RK4 of state_derivative), with the
    winch, rope limits and every effect on."""
    p = CraneParams(
        sway_damping_ratio=0.05,
        trolley_friction=150.0,
        gantry_friction=250.0,
        wind_force=400.0,
        wind_force_y=-250.0,
        rope_limits=True,
    )
    s0 = [1.0, 2.0, 0.2, -0.1, 10.0, 0.5, -0.3, 0.1, 0.2, 0.5]
    s = list(s0)
    integrate_spatial(
        s, 200, Coeffs.from_params(p), 2e4, -1e4, 1.5, p.wind_force, p.wind_force_y, Counters()
    )
    assert_allclose(s, _rk4_reference(p, s0, 2e4, -1e4, 1.5, 200), rtol=1e-13, atol=1e-13)

    pp = p.replace_checked(wind_force_y=0.0)
    s0p = [1.0, 0.0, 0.2, 0.0, 10.0, 0.5, 0.0, 0.1, 0.0, -0.5]
    sp = list(s0p)
    integrate_planar(sp, 200, Coeffs.from_params(pp), 2e4, -1.5, pp.wind_force, Counters())
    assert_allclose(sp, _rk4_reference(pp, s0p, 2e4, 0.0, -1.5, 200), rtol=1e-13, atol=1e-13)


# ------------------------------------------------------------------- energy


def test_energy_conserved_over_60_s():
    """No force, no damping, rope still: energy constant to 1e-6 of the swing energy."""
    plant = CranePlant(
        P0,
        trolley_velocity=0.8,
        gantry_velocity=-0.5,
        trolley_angle=0.25,
        gantry_angle=-0.15,
        trolley_rate=0.1,
        gantry_rate=0.2,
    )
    e0 = plant.energy()
    e_rest = -P0.payload_mass * P0.gravity * P0.rope_length  # minimum of V, load at rest
    swing = e0 - e_rest
    assert swing > 1e4  # a real swing, not a trivial state
    worst = 0.0
    for _ in range(60):
        plant.advance(0.0, 0.0, 0.0, 1.0)
        worst = max(worst, abs(plant.energy() - e0) / swing)
    assert plant.time == pytest.approx(60.0)
    assert worst < 1e-6


def test_energy_decreases_monotonically_with_damping():
    p = CraneParams(sway_damping_ratio=0.05)
    plant = CranePlant(p, trolley_angle=0.2, gantry_angle=0.1, gantry_rate=0.05)
    energies = [plant.energy()]
    for _ in range(400):
        plant.advance(0.0, 0.0, 0.0, 0.05)
        energies.append(plant.energy())
    de = np.diff(energies)
    scale = energies[0] + p.payload_mass * p.gravity * p.rope_length
    assert np.all(de <= 1e-9 * scale)
    assert energies[-1] < energies[0] - 0.5 * scale  # and it really dissipates


def test_energy_decreases_monotonically_with_rail_friction():
    p = CraneParams(trolley_friction=2e3)
    plant = CranePlant(p, trolley_velocity=1.0, trolley_angle=0.1)
    energies = [plant.energy()]
    for _ in range(200):
        plant.advance(0.0, 0.0, 0.0, 0.05)
        energies.append(plant.energy())
    assert np.all(np.diff(energies) <= 1e-9 * abs(energies[0]))
    assert energies[-1] < energies[0]


def test_damping_ratio_of_held_pendulum():
    """Held suspension point: log decrement gives back the configured damping ratio."""
    zeta = 0.05
    p = CraneParams(trolley_mass=1e12, sway_damping_ratio=zeta)
    plant = CranePlant(p, trolley_angle=0.01)
    th, t = [], []
    for _ in range(5000):
        out = plant.advance(0.0, 0.0, 0.0, 0.005)
        th.append(out.trolley_angle)
        t.append(out.time)
    th = np.array(th)
    peaks = [i for i in range(1, len(th) - 1) if th[i - 1] < th[i] > th[i + 1]]
    delta = math.log(th[peaks[0]] / th[peaks[2]]) / 2.0  # per period
    zeta_measured = delta / math.sqrt(4 * math.pi**2 + delta**2)
    assert zeta_measured == pytest.approx(zeta, rel=2e-3)


# -------------------------------------------------------------- momentum balance


def test_horizontal_momentum_equals_applied_impulse():
    """M_x x_dot + m r_dot_x = integral of (F_x + W_x); the same along y. An exact
    consequence of the equations that exercises the spatial path with hoisting."""
    p = CraneParams(wind_force=1500.0, wind_force_y=-700.0)
    plant = CranePlant(p, gantry_angle=0.05, trolley_angle=-0.03)
    impulse = np.zeros(2)
    profile = [(2e4, -1e4, 1.0, 3.0), (0.0, 5e3, -1.5, 4.0), (-1.5e4, 0.0, 0.0, 5.0)]
    for fx, fy, hr, dur in profile:
        for _ in range(int(round(dur / 0.02))):
            plant.advance(fx, fy, hr, 0.02)
        impulse += np.array([fx + p.wind_force, fy + p.wind_force_y]) * dur
    s = plant.state
    r_dot = np.array(
        dyn._load_velocity(s[[IX, IY, IA, IB]], s[[IVX, IVY, IWA, IWB]], s[IL], s[ILD]), float
    )
    momentum = np.array(
        [
            p.trolley_mass * s[IVX] + p.payload_mass * r_dot[0],
            (p.trolley_mass + p.gantry_mass) * s[IVY] + p.payload_mass * r_dot[1],
        ]
    )
    assert_allclose(momentum, impulse, rtol=1e-9)


# -------------------------------------------------------- linearized model

_KAPPA = P0.payload_mass / P0.trolley_mass
_OMEGA0 = math.sqrt(
    (P0.trolley_mass + P0.payload_mass) * P0.gravity / (P0.trolley_mass * P0.rope_length)
)
# Lindstedt: omega(A) = omega0 (1 - c A^2), c = kappa/4 + 1/16, for the free trolley
_C_SHIFT = _KAPPA / 4 + 1 / 16


def _linear_response(force_of_t, theta0: float, t_end: float, dt: float, rope: float):
    """Exact zero-order-hold solution of paper 000 Eqs. (13)-(14)."""
    a, b = dyn.linearized_planar_matrices(P0.trolley_mass, P0.payload_mass, P0.gravity, rope)
    aug = np.zeros((5, 5))
    aug[:4, :4] = a * dt
    aug[:4, 4] = b * dt
    e = expm(aug)
    ad, bd = e[:4, :4], e[:4, 4]
    y = np.array([0.0, 0.0, theta0, 0.0])
    out = []
    for k in range(int(round(t_end / dt))):
        y = ad @ y + bd * force_of_t(k * dt)
        out.append(y.copy())
    return np.array(out)


def _nonlinear_response(force_of_t, theta0: float, t_end: float, dt: float):
    plant = CranePlant(P0, trolley_angle=theta0)
    out = []
    for k in range(int(round(t_end / dt))):
        o = plant.advance(force_of_t(k * dt), 0.0, 0.0, dt)
        out.append([o.trolley_position, o.trolley_velocity, o.trolley_angle, o.trolley_rate])
    return np.array(out)


def test_linearized_model_matches_paper_force_step():
    """Paper 000 Fig. 4 situation (20 kN for 5 s): linear and nonlinear agree closely.

    The linear step response peaks at 2 F / ((M+m) g) = 0.074 rad; the nonlinear frequency
    shift c A^2 (c = m/(4M) + 1/16) bounds the phase lag after 20 s by c A^2 omega0 20 s,
    about 6 % of the amplitude (the swing after the step is smaller, so less in fact).
    """
    force_n = 2e4

    def force(t: float) -> float:
        return force_n if t < 5.0 else 0.0

    lin = _linear_response(force, 0.0, 20.0, 0.01, P0.rope_length)
    nl = _nonlinear_response(force, 0.0, 20.0, 0.01)
    amp = np.max(np.abs(lin[:, 2]))
    assert amp == pytest.approx(
        2 * force_n / ((P0.trolley_mass + P0.payload_mass) * P0.gravity), rel=1e-4
    )
    bound = _C_SHIFT * amp**2 * _OMEGA0 * 20.0
    assert np.max(np.abs(nl[:, 2] - lin[:, 2])) < min(bound, 0.02) * amp
    assert_allclose(nl[:, 0], lin[:, 0], rtol=0, atol=0.01 * np.max(np.abs(lin[:, 0])))


@pytest.mark.parametrize(
    ("theta0", "agree"),
    [(0.005, True), (0.02, True), (0.1, False), (0.3, False)],
)
def test_linearized_vs_nonlinear_free_swing_table(theta0: float, agree: bool):
    """Free swing from theta0 for 10 s: small angles agree with Eqs. (13)-(14) (to the
    predicted phase error), large angles do not (error above 5 % of the amplitude)."""
    t_end = 10.0
    lin = _linear_response(lambda t: 0.0, theta0, t_end, 0.01, P0.rope_length)
    nl = _nonlinear_response(lambda t: 0.0, theta0, t_end, 0.01)
    predicted = _OMEGA0 * t_end * _C_SHIFT * theta0**2  # phase error [rad] ~ rel. error
    if agree:
        assert_allclose(nl[:, 2], lin[:, 2], rtol=0, atol=2.0 * predicted * theta0 + 1e-12)
        assert predicted < 0.01
    else:
        assert np.max(np.abs(nl[:, 2] - lin[:, 2])) > 0.05 * theta0


def test_linearization_error_grows_with_angle():
    amplitudes = [0.005, 0.02, 0.05, 0.1, 0.2, 0.4]
    errors = []
    for th0 in amplitudes:
        lin = _linear_response(lambda t: 0.0, th0, 6.0, 0.01, P0.rope_length)
        nl = _nonlinear_response(lambda t: 0.0, th0, 6.0, 0.01)
        errors.append(np.max(np.abs(nl[:, 2] - lin[:, 2])) / th0)
    assert np.all(np.diff(errors) > 0)
    # relative error ~ A^2: from 0.02 to 0.2 it grows about 100x
    assert 50 < errors[4] / errors[1] < 150


def test_nonlinear_frequency_shift_matches_lindstedt():
    """Free trolley: omega(A) = omega0 (1 - (m/(4M) + 1/16) A^2) to first order."""
    amp = 0.15
    nl = _nonlinear_response(lambda t: 0.0, amp, 30.0, 0.002)
    th = nl[:, 2]
    t = (np.arange(len(th)) + 1) * 0.002
    idx = np.flatnonzero((th[:-1] > 0) & (th[1:] <= 0))
    crossings = t[idx] + 0.002 * th[idx] / (th[idx] - th[idx + 1])
    period = np.mean(np.diff(crossings))
    omega = 2 * math.pi / period
    expected_shift = _C_SHIFT * amp**2
    assert (1 - omega / _OMEGA0) == pytest.approx(expected_shift, rel=0.05)


# -------------------------------------------------------------- geometry


def test_contract_angle_conversions_round_trip_and_geometry():
    rng = np.random.default_rng(11)
    for _ in range(50):
        ta, ga = rng.uniform(-1.2, 1.2, 2)
        tr, gr = rng.uniform(-1, 1, 2)
        a, b, wa, wb = dyn.contract_to_cardan(ta, ga, tr, gr)
        back = dyn.cardan_to_contract(a, b, wa, wb, xp=math)
        assert_allclose(back, [ta, tr, ga, gr], rtol=1e-12, atol=1e-12)
        s = np.zeros(10)
        s[IA], s[IB], s[IL] = a, b, 7.0
        r = dyn.load_position(s)
        # contract definitions: atan2(dx, -dz), atan2(dy, -dz)
        assert math.atan2(r[0], -r[2]) == pytest.approx(ta, abs=1e-12)
        assert math.atan2(r[1], -r[2]) == pytest.approx(ga, abs=1e-12)
        assert np.linalg.norm(r) == pytest.approx(7.0)


def test_contract_rates_are_time_derivatives_of_contract_angles():
    plant = CranePlant(P0, trolley_angle=0.2, gantry_angle=0.3, trolley_rate=-0.1, gantry_rate=0.2)
    h = 0.001
    o0 = plant.true_output()
    o1 = plant.advance(5e3, -4e3, 0.5, h)
    plant2 = CranePlant(P0, trolley_angle=0.2, gantry_angle=0.3, trolley_rate=-0.1, gantry_rate=0.2)
    plant2.advance(5e3, -4e3, 0.5, 2 * h)
    o2 = plant2.true_output()
    # central difference around o1
    assert (o2.trolley_angle - o0.trolley_angle) / (2 * h) == pytest.approx(
        o1.trolley_rate, rel=1e-5
    )
    assert (o2.gantry_angle - o0.gantry_angle) / (2 * h) == pytest.approx(o1.gantry_rate, rel=1e-5)
    assert (o2.trolley_velocity - o0.trolley_velocity) / (2 * h) == pytest.approx(
        o1.trolley_acceleration, rel=1e-4
    )
    assert (o2.gantry_velocity - o0.gantry_velocity) / (2 * h) == pytest.approx(
        o1.gantry_acceleration, rel=1e-4
    )
