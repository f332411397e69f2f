"""Nonlinear inverse dynamics against the crane_sim plant's forward equations."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_sim import dynamics
from crane_trajectory import exact

G = 9.81
MX, MG, MP = 25_000.0, 150_000.0, 30_000.0


@pytest.mark.parametrize("planar", [True, False])
def test_inverse_is_the_plant_forward_model(planar: bool) -> None:
    """Angles + rope -> (x'', y'', F) -> the plant's own EOM gives back alpha'', beta''."""
    rng = np.random.default_rng(7)
    n = 200
    a, ad, add = (rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-0.5, 0.5, n))
    if planar:
        b = bd = bdd = np.zeros(n)
    else:
        b, bd, bdd = (
            rng.uniform(-0.3, 0.3, n),
            rng.uniform(-0.3, 0.3, n),
            rng.uniform(-0.5, 0.5, n),
        )
    rope, rope_rate, rope_acc = (
        rng.uniform(3, 50, n),
        rng.uniform(-2, 2, n),
        rng.uniform(-1, 1, n),
    )
    xa, ya = exact.suspension_accelerations(a, ad, add, b, bd, bdd, rope, rope_rate, G)
    fx, fy = exact.drive_forces(
        a, ad, add, b, bd, bdd, rope, rope_rate, rope_acc, xa, ya, MX, MG, MP
    )
    vx, vy = rng.uniform(-2, 2, n), rng.uniform(-1, 1, n)  # speeds do not enter (no friction)
    got = dynamics.accelerations(
        vx,
        vy,
        a,
        b,
        ad,
        bd,
        rope,
        rope_rate,
        rope_acc,
        fx,
        fy,
        trolley_mass=MX,
        gantry_mass=MG,
        payload_mass=MP,
        gravity=G,
        xp=np,
    )
    assert_allclose(got[0], xa, rtol=1e-10, atol=1e-10)
    assert_allclose(got[1], ya, rtol=1e-10, atol=1e-10)
    assert_allclose(got[2], add, rtol=1e-9, atol=1e-10)
    assert_allclose(got[3], bdd, rtol=1e-9, atol=1e-10)


def test_planar_inverse_closed_form() -> None:
    """x'' = -(L a'' + 2 L' a' + g sin a) / cos a with the contract sign (+ load at +x)."""
    a = np.array([0.05, -0.1, 0.2])
    ad = np.array([0.1, 0.0, -0.2])
    add = np.array([-0.3, 0.2, 0.1])
    rope = np.array([10.0, 20.0, 35.0])
    rr = np.array([0.0, 1.0, -2.0])
    xa, ya = exact.suspension_accelerations(a, ad, add, 0 * a, 0 * a, 0 * a, rope, rr, G)
    assert_allclose(xa, -(rope * add + 2 * rr * ad + G * np.sin(a)) / np.cos(a), rtol=1e-14)
    assert_allclose(ya, 0.0, atol=1e-15)
    # a steady lean behind the load (a < 0) needs a forward acceleration g tan|a|
    assert exact.suspension_accelerations(
        np.array([-0.1]),
        np.zeros(1),
        np.zeros(1),
        np.zeros(1),
        np.zeros(1),
        np.zeros(1),
        np.array([10.0]),
        np.zeros(1),
        G,
    )[0][0] == pytest.approx(G * np.tan(0.1))


def test_piecewise_integration_is_exact_for_smooth_pieces() -> None:
    breaks = np.array([0.0, 0.7, 2.0, 2.05, 5.0])
    n = 14
    tn = exact.node_times(breaks, n)
    acc = np.cos(1.3 * tn) + 0.2 * tn**3  # smooth on each piece
    coef = exact.fit_pieces(acc, n)
    x0, v0 = 1.5, -0.4
    xc, xk, vk = exact.integrate_pieces(breaks, coef, x0, v0)
    motion = exact.PiecewiseMotion(breaks, xc, xk, vk)
    t = np.linspace(0.0, 5.0, 777)
    x, v, a, j = motion.evaluate(t)
    w = 1.3
    x_true = x0 + v0 * t + (1 - np.cos(w * t)) / w**2 + 0.2 * t**5 / 20
    v_true = v0 + np.sin(w * t) / w + 0.2 * t**4 / 4
    assert_allclose(x, x_true, atol=1e-12)
    assert_allclose(v, v_true, atol=1e-12)
    assert_allclose(a, np.cos(w * t) + 0.2 * t**3, atol=1e-11)
    assert_allclose(j, -w * np.sin(w * t) + 0.6 * t**2, atol=1e-8)
    assert_allclose(
        xk, x0 + v0 * breaks + (1 - np.cos(w * breaks)) / w**2 + 0.01 * breaks**5, atol=1e-12
    )


def test_batch_paths_equal_the_plain_ones() -> None:
    """from_nodes, cubic_nodes and the position-only evaluators are the planner's fast
    paths: each must give what fit_pieces + integrate_pieces + evaluate give."""
    breaks = np.array([0.0, 0.7, 2.0, 2.05, 5.0])
    n = 10
    tn = exact.node_times(breaks, n)
    mid, half = 0.5 * (breaks[1:] + breaks[:-1]), 0.5 * np.diff(breaks)
    accs = [np.cos(1.3 * tn) + 0.2 * tn**3, np.sin(0.4 * tn) - tn]
    starts = [(1.5, -0.4), (-2.0, 0.3)]
    t = np.linspace(0.0, 5.0, 301)
    for motions in (
        exact.PiecewiseMotion.from_nodes(breaks, accs, starts, half, mid),
        exact.PiecewiseMotion.from_nodes(breaks, accs[:1], starts[:1], half, mid),  # one
    ):
        for got, acc, (x0, v0) in zip(motions, accs, starts, strict=False):
            xc, xk, vk = exact.integrate_pieces(breaks, exact.fit_pieces(acc, n), x0, v0)
            plain = exact.PiecewiseMotion(breaks, xc, xk, vk)
            assert_allclose(got.x_knots, xk, rtol=0, atol=1e-12)
            assert_allclose(got.v_knots, vk, rtol=0, atol=1e-12)
            x, v, a, j = plain.evaluate(t)
            for mine, ref in zip(got.evaluate(t), (x, v, a, j), strict=True):
                assert_allclose(mine, ref, rtol=0, atol=1e-9)
            assert_allclose(got.positions(t), x, rtol=0, atol=1e-12)
            assert_allclose([got.position(float(s)) for s in t], x, rtol=0, atol=1e-12)
            for i in range(len(breaks) - 1):
                grid = np.linspace(breaks[i], breaks[i + 1], 33)
                assert_allclose(got.piece_positions(i, 33), plain.evaluate(grid)[0], atol=1e-12)
    # Piecewise cubics from their midpoint Taylor coefficients, at the nodes.
    # rows: value and first three derivatives at each piece's midpoint; columns: pieces
    cub = np.array(
        [
            [0.5, 1.0, 0.1, -0.2],
            [-1.0, 0.0, 0.2, 0.7],
            [2.0, -3.0, 0.3, 0.0],
            [0.25, 0.0, 0.4, -1.5],
        ]
    )
    x, v, a = exact.cubic_nodes(cub[None], half, n)[0]
    u = tn - mid[:, None]
    c0, c1, c2, c3 = (cub[k][:, None] for k in range(4))
    assert_allclose(x, c0 + c1 * u + c2 * u**2 / 2 + c3 * u**3 / 6, atol=1e-12)
    assert_allclose(v, c1 + c2 * u + c3 * u**2 / 2, atol=1e-12)
    assert_allclose(a, c2 + c3 * u, atol=1e-12)
