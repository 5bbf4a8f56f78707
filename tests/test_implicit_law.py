"""Implicit (hold-aware) evaluation of the barrier terms of laws (19) and (23),
``controller.hold = T`` (docs/choices.md), inside the law kernel: ``y + T phi(y) = e`` is
solved, the point lies between 0 and e, it is odd and monotone in e, ``T = 0`` is the paper's
explicit law bit for bit, the law with T uses ``phi(y)`` and the slope ``phi'/(1 + T phi')``,
and sending the law every P steps no longer overshoots (the measurement behind the option)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_formation.config import load_config
from auv_formation.controller import (
    BarrierGains,
    barrier_slope,
    barrier_sum,
    implicit_points,
    nominal_control,
)
from auv_formation.engine import simulate_metrics
from tests.conftest import ROOT

ONE = np.ones((1, 5))
K2 = 4.0 * ONE
G, PS = (ONE, ONE), (1.2, 0.8)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from([-1.0, 1.0]), st.floats(min_value=-30.0, max_value=0.29),
       st.floats(min_value=1e-3, max_value=1.0))
def test_point_solves_the_backward_euler_equation(sign: float, log_e: float,
                                                  hold: float) -> None:
    e = sign * 10.0**log_e  # |e| from 1e-30 to 1.95 (kappa = 2)
    ev = np.full((1, 5), e)
    y = implicit_points(ev, K2, G, PS, hold)
    assert np.all(np.abs(y) <= np.abs(ev)) and np.all(y * ev >= 0.0)
    res = y + hold * barrier_sum(y, K2, G, PS) - ev
    assert np.all(np.abs(res) <= 1e-12 * abs(e))


def test_point_is_odd_monotone_and_never_overshoots() -> None:
    e = np.sort(np.concatenate([-np.logspace(-14, 0, 60), np.logspace(-14, 0, 60)]))[None, :]
    k2 = np.full(e.shape, 4.0)
    g = (np.ones(e.shape), np.ones(e.shape))
    y = implicit_points(e, k2, g, PS, 0.1)
    assert np.all(np.diff(y[0]) > 0.0)
    np.testing.assert_array_equal(implicit_points(-e, k2, g, PS, 0.1), -y)
    assert implicit_points(np.zeros((1, 5)), K2, G, PS, 0.1).tolist() == [[0.0] * 5]
    # the feedback over the hold removes at most the whole error: T phi(y) = e - y, |.| <= |e|
    fb = 0.1 * barrier_sum(y, k2, g, PS)
    assert np.all(np.abs(fb) <= np.abs(e) * (1 + 1e-12))


def _inputs(n: int = 2):
    rng = np.random.default_rng(5)
    x0, xd, xdd = rng.normal(size=5), rng.normal(size=5) * 0.3, rng.normal(size=5) * 0.01
    x = x0 + rng.normal(scale=0.2, size=(n, 5))
    v_hat, drift = rng.normal(scale=0.3, size=(n, 5)), rng.normal(scale=0.1, size=(n, 5))
    one = np.ones((n, 5))
    g = BarrierGains(kappa1=2 * one, kappa2=2 * one, b1=one, c1=one, b2=one, c2=2 * one)
    return x, x0, xd, xdd, v_hat, drift, g


def test_hold_zero_is_the_explicit_law_and_the_hold_uses_the_point() -> None:
    x, x0, xd, xdd, v_hat, drift, g = _inputs()
    z = np.zeros((2, 5))
    a = nominal_control(x, x0, xd, xdd, z, v_hat, drift, g)
    assert g.options()[4] == 0.0
    T = 0.1
    c = nominal_control(x, x0, xd, xdd, z, v_hat, drift, replace(g, hold=T))
    e1 = x - x0
    y1 = implicit_points(e1, g.kappa1_sq, (g.b1, g.c1), (1.2, 0.8), T)
    np.testing.assert_allclose(c.v_d, xd - barrier_sum(y1, g.kappa1_sq, (g.b1, g.c1),
                                                       (1.2, 0.8)), rtol=1e-13, atol=1e-15)
    s = barrier_slope(y1, g.kappa1_sq, (g.b1, g.c1), (1.2, 0.8))
    np.testing.assert_allclose(c.v_d_dot, xdd - s / (1 + T * s) * (v_hat - xd), rtol=1e-12,
                               atol=1e-14)
    e2 = v_hat - c.v_d
    y2 = implicit_points(e2, g.kappa2_sq, (g.b2, g.c2), (1.2, 0.8), T)
    e_bar = e1 * (g.kappa2_sq - e2**2) / (g.kappa1_sq - e1**2)
    np.testing.assert_allclose(c.u_bar, c.v_d_dot - drift - e_bar - barrier_sum(
        y2, g.kappa2_sq, (g.b2, g.c2), (1.2, 0.8)), rtol=1e-12, atol=1e-14)
    # softer, never stronger, than the explicit law
    assert np.all(np.abs(c.v_d - xd) <= np.abs(a.v_d - xd) + 1e-15)


def test_points_do_not_depend_on_the_batch() -> None:
    """A ROS node solves one follower, the engine all of them: each entry's Newton iteration
    stops on its own convergence, so both give the same bits."""
    rng = np.random.default_rng(11)
    e = rng.normal(scale=1e-3, size=(6, 5)) * 10.0 ** rng.integers(-8, 0, size=(6, 5))
    k2 = np.full(e.shape, 4.0)
    g = (np.ones(e.shape), np.ones(e.shape))
    whole = implicit_points(e, k2, g, PS, 0.1)
    for i in range(6):
        np.testing.assert_array_equal(implicit_points(e[i:i + 1], k2[i:i + 1],
                                                      (g[0][i:i + 1], g[1][i:i + 1]), PS, 0.1),
                                      whole[i:i + 1])


def test_periodic_sending_is_what_the_hold_repairs() -> None:
    """The measurement behind the option (docs/choices.md): the paper's law sent every P = 20
    steps (a 95 % saving) overshoots near zero and the tail error grows; with T = 0.1 s the
    same period tracks at least 10x better. A vector rule with a tolerance it can never reach
    between the forced sends is periodic sending (dwell_steps = P - 1 and an absurdly small
    tolerance: it fires exactly every P steps)."""
    base = ["trigger.mode=vector", "trigger.tolerance=1e-12", "trigger.dwell_steps=19",
            "simulation.duration=100.0"]
    cfgs = [load_config(ROOT / "config" / "efficient.yaml", [*base, f"controller.hold={T}"])
            for T in (0.0, 0.1)]
    bm0 = simulate_metrics(cfgs[:1])
    bm1 = simulate_metrics(cfgs[1:])
    msgs = [fm.wrench_messages for fm in bm0.followers[0]]
    assert msgs == [500, 500]  # every 20 steps
    err0 = max(max(fm.tail_rms_e1) for fm in bm0.followers[0])
    err1 = max(max(fm.tail_rms_e1) for fm in bm1.followers[0])
    print(f"periodic every 20 steps, 100 s: explicit {err0:.3g}, hold 0.1 s {err1:.3g}")
    assert err1 < 0.1 * err0
