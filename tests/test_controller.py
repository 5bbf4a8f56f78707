"""Barrier-Lyapunov backstepping: errors (18), virtual law (19), nominal law (23)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auv_formation.controller import (
    E_FLOOR,
    BarrierGains,
    ControlOutput,
    barrier_term,
    barrier_term_derivative,
    nominal_control,
    virtual_control,
)
from auv_formation.leader import Helix

HYP = settings(max_examples=200, deadline=None)
ALPHA, BETA = 0.8, 1.2


def gains(n: int = 2, kappa1: float | np.ndarray = 2.0, kappa2: float | np.ndarray = 1.5,
          margin: float = 1e-3) -> BarrierGains:
    shape = (n, 5)
    return BarrierGains(
        kappa1=np.broadcast_to(np.asarray(kappa1, float), shape).copy(),
        kappa2=np.broadcast_to(np.asarray(kappa2, float), shape).copy(),
        b1=np.full(shape, 1.0), c1=np.full(shape, 1.0),
        b2=np.full(shape, 1.0), c2=np.full(shape, 2.0),
        alpha=ALPHA, beta=BETA, margin=margin,
    )


def direct_term(e: np.ndarray, kappa: np.ndarray, gain: np.ndarray, p: float) -> np.ndarray:
    """gain sig^p(e) / (kappa^2 - e^2)^((p-1)/2), written as in (19)."""
    return gain * np.abs(e) ** p * np.sign(e) / (kappa**2 - e**2) ** ((p - 1.0) / 2.0)


# --- barrier_term and its derivative ----------------------------------------------------------


@HYP
@given(
    frac=st.floats(0.02, 0.9).flatmap(lambda f: st.sampled_from([f, -f])),
    kappa=st.floats(0.2, 5.0),
    gain=st.floats(0.1, 3.0),
    p=st.sampled_from([ALPHA, BETA, 0.6, 1.5]),
)
def test_barrier_derivative_matches_central_difference(
    frac: float, kappa: float, gain: float, p: float
) -> None:
    e = np.array([frac * kappa])
    k, g = np.array([kappa]), np.array([gain])
    h = 1e-6 * kappa
    fd = (barrier_term(e + h, k, g, p) - barrier_term(e - h, k, g, p)) / (2 * h)
    np.testing.assert_allclose(barrier_term_derivative(e, k, g, p), fd, rtol=1e-5, atol=1e-8)


@HYP
@given(
    frac=st.floats(-0.999, 0.999).filter(lambda f: f == 0.0 or abs(f) > 1e-100),  # no underflow
    kappa=st.floats(0.2, 5.0), gain=st.floats(0.1, 3.0), p=st.sampled_from([ALPHA, BETA]),
)
def test_barrier_term_matches_formula_and_is_odd(
    frac: float, kappa: float, gain: float, p: float
) -> None:
    e, k, g = np.array([frac * kappa]), np.array([kappa]), np.array([gain])
    np.testing.assert_allclose(barrier_term(e, k, g, p), direct_term(e, k, g, p), rtol=1e-12,
                               atol=1e-300)
    np.testing.assert_array_equal(barrier_term(-e, k, g, p), -barrier_term(e, k, g, p))
    assert np.sign(barrier_term(e, k, g, p)[0]) == np.sign(e[0])
    # p > 1: p D + (p-1) e^2 > 0, monotone; p < 1: the factor (k^2 - e^2)^((1-p)/2) -> 0 at the
    # barrier, so the term decreases for |e| > sqrt(p) kappa (a property of (19), not a bug)
    slope = barrier_term_derivative(e, k, g, p)[0]
    if p > 1 or abs(frac) < np.sqrt(p) - 1e-9:
        assert slope > 0.0
    elif abs(frac) > np.sqrt(p) + 1e-9:
        assert slope < 0.0


def test_barrier_derivative_floor_at_zero() -> None:
    k, g = np.array([2.0]), np.array([1.0])
    d0 = barrier_term_derivative(np.array([0.0]), k, g, ALPHA)
    expected = ALPHA * E_FLOOR ** (ALPHA - 1.0) * 2.0 ** (1.0 - ALPHA)  # p D^(-(p-1)/2) floor
    np.testing.assert_allclose(d0, expected, rtol=1e-12)
    assert np.all(np.isfinite(d0))


# --- virtual law (19) --------------------------------------------------------------------


@HYP
@given(
    e1=arrays(np.float64, (2, 5), elements=st.floats(-0.999, 0.999).filter(
        lambda v: abs(v) > 1e-12)),
    kappa=st.floats(0.5, 3.0),
)
def test_virtual_law_pushes_error_to_zero(e1: np.ndarray, kappa: float) -> None:
    g = gains(kappa1=kappa)
    v_d = virtual_control(e1 * kappa, np.zeros((2, 5)), g)
    np.testing.assert_array_equal(np.sign(v_d), -np.sign(e1))
    assert np.all(e1 * v_d < 0.0)


def test_virtual_law_zero_error_tracks_leader() -> None:
    x0_dot = np.array([[0.4, -0.1, 0.05, 0.0, 0.02]] * 2)
    np.testing.assert_array_equal(virtual_control(np.zeros((2, 5)), x0_dot, gains()), x0_dot)


def test_virtual_law_is_eq_19() -> None:
    rng = np.random.default_rng(0)
    g = gains()
    e1 = rng.uniform(-1.9, 1.9, (2, 5))
    x0_dot = rng.normal(size=(2, 5))
    expected = (x0_dot - direct_term(e1, g.kappa1, g.b1, BETA)
                - direct_term(e1, g.kappa1, g.c1, ALPHA))
    np.testing.assert_allclose(virtual_control(e1, x0_dot, g), expected, rtol=1e-12, atol=1e-14)


def test_laws_accept_one_vehicle_as_a_flat_vector() -> None:
    """A single follower's (5,) vectors (as a node holds them) give the (1, 5) row's values."""
    rng = np.random.default_rng(9)
    g2 = gains(n=1)
    g1 = BarrierGains(kappa1=g2.kappa1[0], kappa2=g2.kappa2[0], b1=g2.b1[0], c1=g2.c1[0],
                      b2=g2.b2[0], c2=g2.c2[0], alpha=ALPHA, beta=BETA)
    e1 = rng.uniform(-1.9, 1.9, 5)
    x0_dot = rng.normal(size=5)
    np.testing.assert_allclose(virtual_control(e1, x0_dot, g1),
                               virtual_control(e1[None], x0_dot[None], g2)[0], rtol=1e-14)
    np.testing.assert_allclose(barrier_term(e1, g1.kappa1, g1.b1, BETA),
                               barrier_term(e1[None], g2.kappa1, g2.b1, BETA)[0], rtol=1e-14)


# --- nominal law (23) inside the barrier ---------------------------------------------------


def _inputs(rng: np.random.Generator, g: BarrierGains, scale1: float = 0.8,
            scale2: float = 0.3) -> dict[str, np.ndarray]:
    ref = Helix()(np.array([10.0, 10.0]))
    offset = np.array([[0, 3, 0, 0, 0], [0, -3, 0, 0, 0]], dtype=float)
    e1 = rng.uniform(-scale1, scale1, (2, 5)) * g.kappa1
    x = ref.x0 - offset + e1
    v_d = virtual_control(e1, ref.x0_dot, g)
    v_hat = v_d + rng.uniform(-scale2, scale2, (2, 5)) * g.kappa2
    return dict(x=x, x0=ref.x0, x0_dot=ref.x0_dot, x0_ddot=ref.x0_ddot, offset=offset,
                v_hat=v_hat, drift=rng.normal(size=(2, 5)))


def test_nominal_control_inside_barrier_is_direct_formula() -> None:
    rng = np.random.default_rng(1)
    g = gains(kappa1=np.array([2.0, 1.0])[:, None], kappa2=np.array([2.0, 1.0])[:, None])
    a = _inputs(rng, g)
    out = nominal_control(**a, g=g)
    k1, k2 = g.kappa1, g.kappa2
    e1 = a["x"] - a["x0"] + a["offset"]
    v_d = a["x0_dot"] - direct_term(e1, k1, g.b1, BETA) - direct_term(e1, k1, g.c1, ALPHA)
    e2 = a["v_hat"] - v_d
    slope = (  # d/de1 of the two barrier terms of (19), by hand
        g.b1 * np.abs(e1) ** (BETA - 1) * (k1**2 - e1**2) ** (-(BETA + 1) / 2)
        * (BETA * (k1**2 - e1**2) + (BETA - 1) * e1**2)
        + g.c1 * np.abs(e1) ** (ALPHA - 1) * (k1**2 - e1**2) ** (-(ALPHA + 1) / 2)
        * (ALPHA * (k1**2 - e1**2) + (ALPHA - 1) * e1**2)
    )
    v_d_dot = a["x0_ddot"] - slope * (a["v_hat"] - a["x0_dot"])
    e_bar = e1 * (k2**2 - e2**2) / (k1**2 - e1**2)
    u_bar = (-a["drift"] + v_d_dot - e_bar - direct_term(e2, k2, g.b2, BETA)
             - direct_term(e2, k2, g.c2, ALPHA))
    tol = dict(rtol=1e-11, atol=1e-12)
    np.testing.assert_array_equal(out.e1, e1)
    np.testing.assert_allclose(out.v_d, v_d, **tol)
    np.testing.assert_allclose(out.e2, e2, **tol)
    np.testing.assert_allclose(out.v_d_dot, v_d_dot, **tol)
    np.testing.assert_allclose(out.e_bar, e_bar, **tol)
    np.testing.assert_allclose(out.u_bar, u_bar, **tol)
    assert not out.violated1.any() and not out.violated2.any()


def test_e_bar_is_eq_23_coupling() -> None:
    rng = np.random.default_rng(2)
    g = gains()
    a = _inputs(rng, g)
    out = nominal_control(**a, g=g)
    np.testing.assert_allclose(
        out.e_bar, out.e1 * (g.kappa2**2 - out.e2**2) / (g.kappa1**2 - out.e1**2), rtol=1e-13)
    # ē has the sign of e1 inside the barrier
    np.testing.assert_array_equal(np.sign(out.e_bar), np.sign(out.e1))


def test_analytic_v_d_dot_is_time_derivative_along_consistent_trajectory() -> None:
    """With x(t) = x(0) + v_hat t (so e1_dot = v_hat - x0_dot exactly), the analytic v_d_dot of
    nominal_control equals the time derivative of v_d along the trajectory."""
    g = gains(n=1)
    leader = Helix(radius=5.0, omega=0.3)
    offset = np.array([[0.0, 3.0, 0.0, 0.0, 0.0]])
    v_hat = np.array([[1.1, 0.8, -0.05, 0.02, 0.35]])
    x_start = leader(0.0).x0 - offset + np.array([[0.6, -0.5, 0.4, 0.1, 0.15]])
    drift = np.zeros((1, 5))

    def at(t: float) -> ControlOutput:
        ref = leader(t)
        return nominal_control(x_start + v_hat * t, ref.x0[None], ref.x0_dot[None],
                               ref.x0_ddot[None], offset, v_hat, drift, g)

    t, h = 0.7, 1e-5
    fd = (at(t + h).v_d - at(t - h).v_d) / (2 * h)
    out = at(t)
    assert np.all(np.abs(out.e1) > 0.01) and not out.violated1.any()
    np.testing.assert_allclose(out.v_d_dot, fd, rtol=1e-6, atol=1e-8)


def test_backward_difference_option() -> None:
    rng = np.random.default_rng(3)
    g = gains()
    a = _inputs(rng, g)
    first = nominal_control(**a, g=g, v_d_prev=None, dt=0.01)
    np.testing.assert_array_equal(first.v_d_dot, np.broadcast_to(a["x0_ddot"], (2, 5)))
    prev = first.v_d - 0.003
    nxt = nominal_control(**a, g=g, v_d_prev=prev, dt=0.01)
    np.testing.assert_allclose(nxt.v_d_dot, 0.3, rtol=1e-9)
    # only v_d_dot changes with the option; u_bar shifts by exactly the same amount
    analytic = nominal_control(**a, g=g)
    np.testing.assert_allclose(nxt.u_bar - analytic.u_bar, nxt.v_d_dot - analytic.v_d_dot,
                               rtol=1e-9, atol=1e-12)


# --- outside the barrier: masks, no NaN, no silent clipping of the reported errors ----------


def test_violation_masks_are_exact() -> None:
    g = gains(kappa1=2.0, kappa2=1.5)
    ref = Helix()(np.array([5.0, 5.0]))
    offset = np.zeros((2, 5))
    e1 = np.array([[2.0, -2.5, 0.3, 1.999, 0.0], [-2.0, 0.1, 10.0, -0.5, 0.7]])
    x = ref.x0 + e1
    # v_d does not depend on v_hat: get it, then place e2 on both sides of kappa2
    v_d = nominal_control(x, ref.x0, ref.x0_dot, ref.x0_ddot, offset, np.zeros((2, 5)),
                          np.zeros((2, 5)), g).v_d
    e2 = np.array([[0.0, 1.5, -1.6, 0.2, -1.4999], [3.0, 0.0, 0.1, -1.5, 0.0]])
    out = nominal_control(x, ref.x0, ref.x0_dot, ref.x0_ddot, offset, v_d + e2,
                          np.zeros((2, 5)), g)
    exp1 = np.array([[1, 1, 0, 0, 0], [1, 0, 1, 0, 0]], dtype=bool)
    np.testing.assert_array_equal(out.violated1, exp1)
    np.testing.assert_array_equal(out.violated2, ~(np.abs(out.e2) < 1.5))
    np.testing.assert_array_equal(out.violated2, np.abs(e2) >= 1.5 - 1e-12)
    np.testing.assert_allclose(out.e1, e1, rtol=0, atol=1e-12)  # raw, not clipped
    np.testing.assert_allclose(out.e2, e2, rtol=0, atol=1e-12)
    for name in ("e1", "e2", "v_d", "v_d_dot", "e_bar", "u_bar"):
        assert np.all(np.isfinite(getattr(out, name))), name


def test_violated_entries_use_saturated_errors() -> None:
    """Violated entries enter the laws as (1 - margin) kappa sgn(e); the others unchanged."""
    margin = 1e-3
    g = gains(n=1, kappa1=2.0, kappa2=1.5, margin=margin)
    z = np.zeros((1, 5))
    e1 = np.array([[2.5, -2.0, 0.5, -0.3, 0.0]])
    sat = np.array([[(1 - margin) * 2.0, -(1 - margin) * 2.0, 0.5, -0.3, 0.0]])
    out = nominal_control(e1, z, z, z, z, z, z, g)
    np.testing.assert_allclose(out.v_d, virtual_control(sat, z, g), rtol=1e-14)
    np.testing.assert_array_equal(out.violated1, [[True, True, False, False, False]])


@HYP
@given(
    e1=arrays(np.float64, (2, 5), elements=st.floats(-6.0, 6.0)),
    e2=arrays(np.float64, (2, 5), elements=st.floats(-6.0, 6.0)),
    drift=arrays(np.float64, (2, 5), elements=st.floats(-10.0, 10.0)),
)
def test_never_nan_and_masks_match(e1: np.ndarray, e2: np.ndarray, drift: np.ndarray) -> None:
    g = gains(kappa1=np.array([2.0, 1.0])[:, None], kappa2=np.array([2.0, 1.0])[:, None])
    z = np.zeros((2, 5))
    v_d = nominal_control(e1, z, z, z, z, z, drift, g).v_d
    out = nominal_control(e1, z, z, z, z, v_d + e2, drift, g)
    for name in ("e1", "e2", "v_d", "v_d_dot", "e_bar", "u_bar"):
        assert np.all(np.isfinite(getattr(out, name))), name
    np.testing.assert_array_equal(out.violated1, ~(np.abs(e1) < g.kappa1))
    np.testing.assert_array_equal(out.violated2, ~(np.abs(out.e2) < g.kappa2))
    np.testing.assert_array_equal(out.e1, e1)


@pytest.mark.parametrize("kappa1", [2.0, 1.0])
def test_violation_on_exact_boundary(kappa1: float) -> None:
    g = gains(n=1, kappa1=kappa1, kappa2=kappa1)
    z = np.zeros((1, 5))
    e1 = np.full((1, 5), kappa1)
    out = nominal_control(e1, z, z, z, z, z, z, g)
    assert out.violated1.all()
    assert np.all(np.isfinite(out.u_bar))
