"""RSDASO with ``observer.switch: implicit`` (docs/choices.md): the backward-Euler step of
(11) with the set-valued sign, as compiled kernels (observer kind OBS_RSDASO_IMPLICIT).

Facts checked: the generalised equation ``F(e) + h^3 gamma Sgn(e) ∋ w`` is solved (residual,
the selection lies in Sgn(e), exact zero when |w| <= h^3 gamma); the split step (prediction in
the advance, correction in the output) is the backward-Euler step of (11); an exact estimate
is a fixed point; a node's stepper that advances over a gap of several steps corrects with that
gap's h; on the open-loop plant run of tests/test_observers.py the implicit step settles like
sgn and tanh and ends with much smaller velocity and disturbance errors than sgn.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_formation.observers import RSDASO, KernelObserver, ObserverState
from auv_formation.observers.kinds import OBS_RSDASO_IMPLICIT, P_STEP
from auv_formation.observers.rsdaso import exponents, implicit_solve
from auv_formation.sig import sig
from auv_formation.stepper import ObserverStepper
from tests.conftest import paper_config
from tests.test_observers import DT, NROWS, OFFSET_V, OFFSET_X, _open_loop_run, _settling

H = DT
GAINS = RSDASO(switch="implicit", dt=H)
OBS = KernelObserver(GAINS)
OP = OBS.vector
A, B = exponents(GAINS.a_bar, GAINS.b_bar)
THETA = H**3 * GAINS.gamma


def F(e: np.ndarray) -> np.ndarray:
    """``e + h phi1(e) + h^2 phi2(e) + h^3 phi3(e)``."""
    out = np.array(e, dtype=float)
    for i in range(3):
        out = out + H ** (i + 1) * (GAINS.mu[i] * sig(e, A[i]) + GAINS.eps[i] * sig(e, B[i]))
    return out


def solve(w: float) -> tuple[float, float]:
    return implicit_solve(OP, H, float(w))


def test_the_kind_and_its_step_are_in_the_parameter_vector() -> None:
    assert OBS.kind == OBS_RSDASO_IMPLICIT and OP[P_STEP] == H
    cfg = paper_config("observer.switch=implicit", "simulation.dt=0.005")
    from auv_formation.scenario import build_scenario

    assert build_scenario(cfg).observer.vector[P_STEP] == 0.005


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-10.0, max_value=10.0, allow_nan=False),
       st.floats(min_value=-12, max_value=1))
def test_correction_solves_the_inclusion(mag: float, log_scale: float) -> None:
    w = mag * 10.0**log_scale
    e, s = solve(w)
    assert abs(s) <= 1.0
    if e != 0.0:
        assert s == np.sign(e) == np.sign(w)
    # F(e) + theta s = w, to rounding of the largest term
    np.testing.assert_allclose(F(np.array(e)) + THETA * s, w, rtol=1e-11, atol=1e-18)


def test_small_prediction_error_gives_exact_zero() -> None:
    for w in np.linspace(-THETA, THETA, 11):
        e, s = solve(w)
        assert e == 0.0
        assert abs(s - w / THETA) <= 1e-15
    e1, s1 = solve(1.001 * THETA)
    e2, s2 = solve(-1.001 * THETA)
    assert e1 > 0 > e2 and abs(s1) == abs(s2) == 1.0


def test_correction_is_odd_and_monotone() -> None:
    w = np.sort(np.random.default_rng(1).normal(scale=0.1, size=200))
    e = np.array([solve(v)[0] for v in w])
    assert np.all(np.diff(e) >= 0.0)
    np.testing.assert_array_equal(np.array([solve(-v)[0] for v in w]), -e)


def test_step_is_backward_euler_of_eq_11() -> None:
    rng = np.random.default_rng(2)
    st0 = ObserverState(x_hat=rng.normal(size=(3, 5)), v_hat=rng.normal(size=(3, 5)),
                        d_hat=rng.normal(size=(3, 5)))
    u = rng.normal(size=(3, 5))
    out0 = OBS.output(st0, st0.x_hat)  # x = x_hat: w = 0, the state is unchanged
    np.testing.assert_array_equal(out0.state.v_hat, st0.v_hat)
    prior = OBS.advance(out0, u, H)
    x_next = prior.x_hat + rng.normal(scale=1e-3, size=(3, 5))
    out = OBS.output(prior, x_next)
    nxt, e = out.state, out.x_tilde
    np.testing.assert_allclose(x_next - nxt.x_hat, e, atol=1e-15)
    phi = [m * sig(e, ai) + g * sig(e, bi) for m, g, ai, bi in
           zip(GAINS.mu, GAINS.eps, A, B, strict=True)]
    s = (out.d_hat_dot - phi[2]) / GAINS.gamma
    assert np.all(np.abs(s) <= 1.0 + 1e-12)
    # every rate of (11) at t_k+1, the input at t_k
    np.testing.assert_allclose(nxt.d_hat, st0.d_hat + H * (phi[2] + GAINS.gamma * s),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(nxt.v_hat, st0.v_hat + H * (nxt.d_hat + u + phi[1]),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(nxt.x_hat, st0.x_hat + H * (nxt.v_hat + phi[0]),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out.drift, nxt.d_hat + phi[1], rtol=1e-12, atol=1e-12)
    # the output does not touch its input state (the arrays wrappers copy)
    assert not np.shares_memory(out.state.x_hat, prior.x_hat)


def test_exact_estimate_is_a_fixed_point() -> None:
    """Constant velocity v and disturbance d, input -d: the pose moves on a line, and an
    estimate that is exact stays exact, x~ = 0 at every step (the sliding set is reached)."""
    x0 = np.array([[1.0, 2.0, 3.0, 0.1, 0.2]])
    v, d = np.full((1, 5), 0.3), np.full((1, 5), 0.05)
    state = ObserverState(x_hat=x0, v_hat=v, d_hat=d)
    for k in range(1, 50):
        out = OBS.output(state, x0 + (k - 1) * H * v)
        assert np.all(out.x_tilde == 0.0)
        state = OBS.advance(out, -d, H)
    np.testing.assert_allclose(out.state.v_hat, v, rtol=1e-9)
    np.testing.assert_allclose(out.state.d_hat, d, rtol=1e-7)


def test_advance_refuses_another_step() -> None:
    out = OBS.output(OBS.initial_state(np.zeros((1, 5))), np.zeros((1, 5)))
    with pytest.raises(ValueError, match="dt"):
        OBS.advance(out, np.zeros((1, 5)), 0.02)


def test_a_stepper_advancing_over_a_gap_corrects_with_that_gap() -> None:
    """Free-running nodes advance once over a gap of g steps (dt = g h): the correction that
    follows must use that step, as an observer built for g h would."""
    from auv_formation.scenario import build_scenario

    sc = build_scenario(paper_config("observer.switch=implicit")).rows(0)
    st = ObserverStepper(sc)
    x = np.array([0.1, 0.2, 0.3, 0.01, 0.02])
    st.output(x)
    st.advance(np.full(5, 0.01), 3 * H)
    st.output(x + 0.004)
    wide = KernelObserver(RSDASO(switch="implicit", dt=3 * H))
    out = wide.output(wide.initial_state(x[None]), x[None])
    out = wide.output(wide.advance(out, np.full((1, 5), 0.01), 3 * H), (x + 0.004)[None])
    np.testing.assert_array_equal(st.v_hat, out.state.v_hat[0])
    np.testing.assert_array_equal(st.d_hat, out.state.d_hat[0])
    assert OBS.vector[P_STEP] == H  # the shared vector is not touched by the stepper


# --- settling on the open-loop plant run of tests/test_observers.py ------------------------


def _errors(obs: KernelObserver) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x - x_hat, v - v_hat, psi_bar - d_hat of the estimate at t_k (K, NROWS, 5)."""
    run = _open_loop_run()
    K = run.t.size
    meas = np.broadcast_to(run.eta[:, None, :], (K, NROWS, 5))
    s0 = obs.initial_state(meas[0])
    state = ObserverState(x_hat=s0.x_hat + OFFSET_X, v_hat=run.v[0] + OFFSET_V, d_hat=s0.d_hat)
    ex, ev, ed = (np.empty((K, NROWS, 5)) for _ in range(3))
    for k in range(K):
        out = obs.output(state, meas[k])
        ex[k] = meas[k] - out.state.x_hat
        ev[k] = run.v[k] - out.state.v_hat
        ed[k] = run.psi_bar[k] - out.state.d_hat
        state = obs.advance(out, np.broadcast_to(run.u_eq[k], (NROWS, 5)), DT)
    return ex, ev, ed


def test_implicit_settles_like_sgn_and_tanh_and_removes_the_chatter() -> None:
    run = _open_loop_run()
    t = run.t
    tail = t >= 10.0
    res = {}
    for gains in (RSDASO(), RSDASO(switch="tanh"), GAINS):
        ex, ev, ed = _errors(KernelObserver(gains))
        res[gains.switch] = (_settling(ex, t, 1e-3), _settling(ev, t, 0.03),
                           float(np.sqrt(np.mean(ev[tail] ** 2))),
                           float(np.sqrt(np.mean(ed[tail] ** 2))))
    print({k: (v[0].tolist(), v[1].tolist(), v[2], v[3]) for k, v in res.items()})
    t_x, t_v, tail_v, tail_d = res["implicit"]
    assert np.all(t_x < 5.0) and np.all(t_v < 5.0)
    # not slower than the explicit switches by more than 20 % (per starting error)
    assert np.all(t_x <= 1.2 * np.maximum(res["sgn"][0], res["tanh"][0]))
    assert np.all(t_v <= 1.2 * np.maximum(res["sgn"][1], res["tanh"][1]))
    # the sgn limit cycle is gone: tail velocity and disturbance errors >= 10x smaller
    assert tail_v < 0.1 * res["sgn"][2]
    assert tail_d < 0.1 * res["sgn"][3]


def test_same_gains_other_switch_is_the_only_difference() -> None:
    assert replace(GAINS, switch="sgn").vector[:P_STEP].tolist() == OP[:P_STEP].tolist()
