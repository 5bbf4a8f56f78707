"""Whole-message trigger rules (auv_formation/triggers/message.py; docs/choices.md), as the
compiled kernel ``message_row`` (auv_formation/triggers/dispatch.py) decides them.

Unit and property tests of each rule on its own (what fires, what the state does, Girard's
budget staying >= 0, the rules' minimum inter-event times on exogenous mismatch sequences, the
dwell gate), then short closed-loop engine runs of each mode: no barrier crossed, an event
sends the nominal law on all five channels, and every measured inter-event time respects the
rule's own lower bound computed from the run's measured mismatch rate; and the delay model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_formation.config import ConfigError, load_config
from auv_formation.controller import L_E1, L_E2, L_UBAR, O_MARGIN, BarrierGains, barrier_sum
from auv_formation.engine import simulate
from auv_formation.scenario import build_scenario
from auv_formation.triggers import MESSAGE_MODES
from auv_formation.triggers.dispatch import message_decide
from auv_formation.triggers.layout import (
    TC_GATE,
    TC_RULE,
    TC_TOL_U,
    TC_TOL_V,
    TRIGGER_CONSTANTS,
    TRIGGER_STATE,
    TS_AGE,
    TS_ETA,
    TS_INT,
)
from auv_formation.triggers.message import law_tolerances, lyapunov_floor, message_constants
from plant_sim.model import kinematics
from tests.conftest import ROOT

H = 0.01
EFFICIENT = ROOT / "config" / "efficient.yaml"


def _gains(n: int, kappa: float = 2.0) -> BarrierGains:
    one = np.ones((n, 5))
    return BarrierGains(kappa1=kappa * one, kappa2=kappa * one, b1=one, c1=one, b2=one,
                        c2=2 * one)


class Rule:
    """One follower row (or n rows) of a whole-message rule, stepped by the kernel."""

    def __init__(self, mode: str, n: int = 1, eps1: float = 5e-4, kappa: float = 2.0,
                 sigma: float = 0.5, lam: float = 1.0, theta: float = 1.0, eta0: float = 0.0,
                 dwell: int = 0) -> None:
        self.mode = mode
        self.g = _gains(n, kappa)
        tol_u, tol_v, rule, gate = message_constants(
            np.full((n, 5), eps1), self.g.kappa1, self.g.kappa2, self.g.b1, self.g.c1,
            self.g.b2, self.g.c2, 0.8, 1.2, sigma, lam, theta, eta0, dwell, H)
        self.tc = np.zeros((n, TRIGGER_CONSTANTS, 5))
        self.tc[:, TC_TOL_U], self.tc[:, TC_TOL_V] = tol_u, tol_v
        self.tc[:, TC_RULE], self.tc[:, TC_GATE] = rule, gate
        self.tol_u, self.tol_v = tol_u, tol_v
        self.tstate = np.zeros((n, TRIGGER_STATE))
        self.n = n
        self.k = 0

    def __call__(self, held: np.ndarray, u_bar: np.ndarray, e1: np.ndarray | None = None,
                 e2: np.ndarray | None = None):
        lout = np.zeros((self.n, 6, 5))
        lout[:, L_UBAR] = u_bar
        lout[:, L_E1] = 0.0 if e1 is None else e1
        lout[:, L_E2] = 0.0 if e2 is None else e2
        d = message_decide(self.mode, self.tc, self.tstate, self.k == 0,
                           np.broadcast_to(held, (self.n, 5)), lout, self.g.stacked,
                           self.g.options(), H)
        self.k += 1
        return d


def _started(rule: Rule) -> Rule:
    """Past the first step (which always fires and resets the state)."""
    d = rule(np.zeros((rule.n, 5)), np.zeros((rule.n, 5)))
    assert d.fired.all()
    return rule


def test_tolerances_are_the_laws_terms() -> None:
    one = np.ones((1, 5))
    tol_v, tol_u = law_tolerances(5e-4 * one, 2 * one, 2 * one, one, one, one, 2 * one, 0.8,
                                  1.2)
    np.testing.assert_allclose(tol_v, barrier_sum(5e-4 * one, 4 * one, (one, one), (1.2, 0.8)))
    np.testing.assert_allclose(tol_u, barrier_sum(tol_v, 4 * one, (one, 2 * one), (1.2, 0.8)))
    tv2, tu2 = law_tolerances(1e-3 * one, 2 * one, 2 * one, one, one, one, 2 * one, 0.8, 1.2)
    assert np.all(tv2 > tol_v) and np.all(tu2 > tol_u)
    # near 0 the alpha term dominates, ~ kappa^(1 - alpha): a tighter bound, tighter tolerances
    tv3, tu3 = law_tolerances(5e-4 * one, 0.5 * one, 0.5 * one, one, one, one, 2 * one, 0.8,
                              1.2)
    assert np.all(tv3 < tol_v) and np.all(tu3 < tol_u)
    # scenario.py computes them once per follower, from each follower's own bounds
    sc = build_scenario(load_config(EFFICIENT))
    np.testing.assert_allclose(sc.trigger.stacked[:, TC_TOL_V], sc.trigger.tol_v)
    assert np.all(sc.trigger.tol_v[0] > sc.trigger.tol_v[1])  # kappa 2 against 1


@pytest.mark.parametrize("mode", MESSAGE_MODES)
def test_first_step_fires_everything_and_sends_u_bar(mode: str) -> None:
    rule = Rule(mode, n=2, eta0=0.3)
    rule.tstate[:] = 7.0  # whatever was there before
    u_bar = np.random.default_rng(0).normal(size=(2, 5))
    d = rule(u_bar, u_bar)  # no mismatch at all: the first step still fires
    assert d.fired.all() and not d.relative.any()
    np.testing.assert_array_equal(d.held, u_bar)
    np.testing.assert_array_equal(d.varpi, u_bar)
    np.testing.assert_array_equal(rule.tstate[:, TS_INT:TS_INT + 5], 0.0)
    assert np.all(rule.tstate[:, TS_AGE] == 1.0)
    if mode == "dynamic":  # eta0 then one exact step with q = 1
        a = math.exp(-H)
        np.testing.assert_allclose(rule.tstate[:, TS_ETA], a * 0.3 + (1 - a))


def test_vector_rule_fires_on_any_channel_and_never_on_zero_mismatch() -> None:
    rule = _started(Rule("vector"))
    u_bar = np.random.default_rng(0).normal(size=(1, 5))
    for _ in range(5):
        assert not rule(u_bar, u_bar).fired.any()
    tol_u = rule.tol_u[0]
    for j in range(5):
        m = np.zeros((1, 5))
        m[0, j] = 0.999 * tol_u[j]
        assert not rule(u_bar + m, u_bar).fired.any()
        m[0, j] = -1.001 * tol_u[j]
        d = rule(u_bar + m, u_bar)
        assert d.fired.all()  # one decision for the whole wrench
        np.testing.assert_array_equal(d.held, u_bar)
        m[0, j] = tol_u[j]  # exactly at the threshold fires (>=)
        assert rule(m, 0 * m).fired.all()


@pytest.mark.parametrize("rate", [1e-3, 1e-2, 0.1])
def test_integral_rule_fires_at_its_bound_under_a_constant_mismatch(rate: float) -> None:
    """A constant mismatch m on one channel: the rule fires every n steps with n h |m| >=
    tol_v, n minimal; the continuous-time bound is tau >= tol_v / sup|m|."""
    rule = _started(Rule("integral"))
    held = np.zeros((1, 5))
    held[0, 2] = rate
    events = []
    for k in range(3000):
        if rule(held, np.zeros((1, 5))).fired[0, 0]:
            events.append(k)
            held = np.zeros((1, 5))  # the event sends u_bar: the mismatch restarts
            held[0, 2] = rate
    n = math.ceil(rule.tol_v[0, 2] / (H * rate) - 1e-12)
    assert len(events) > 2 and np.all(np.diff(events) == n)
    assert n * H >= rule.tol_v[0, 2] / rate - 1e-12


def test_integral_rule_resets_and_signs_cancel() -> None:
    rule = _started(Rule("integral"))
    tol_v = rule.tol_v[0, 0]
    m = np.zeros((1, 5))
    m[0, 0] = 0.6 * tol_v / H
    assert not rule(m, 0 * m).fired.any()
    np.testing.assert_allclose(rule.tstate[0, TS_INT], 0.6 * tol_v)
    assert not rule(-m, 0 * m).fired.any()  # the deviation comes back
    assert abs(rule.tstate[0, TS_INT]) <= 1e-18
    assert not rule(m, 0 * m).fired.any()
    assert rule(m, 0 * m).fired.all()  # 1.2 tol_v: fire, reset
    assert np.all(rule.tstate[0, TS_INT:TS_INT + 5] == 0.0)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(min_value=0.0, max_value=5.0), min_size=1, max_size=120),
       st.floats(min_value=0.1, max_value=10.0), st.floats(min_value=1.0, max_value=20.0),
       st.floats(min_value=0.0, max_value=5.0))
def test_dynamic_budget_stays_nonnegative_and_only_fires_past_static(
        norms: list[float], lam: float, theta_factor: float, eta0: float) -> None:
    """Any sequence of mismatch sizes ||m||_S: eta >= 0 as long as theta >= b/a (the loader's
    rule), and the dynamic rule never fires where the static one would not, so its
    inter-event times are never shorter than the vector rule's."""
    theta = theta_factor * math.expm1(lam * H) / lam
    rule = _started(Rule("dynamic", lam=lam, theta=theta, eta0=eta0))
    tol_u = rule.tol_u
    for r in norms:
        held = r * tol_u
        if rule(held, 0 * held).fired[0, 0]:
            assert r >= 1.0
        assert rule.tstate[0, TS_ETA] >= 0.0


def test_dynamic_allows_a_longer_excursion_than_static() -> None:
    """A mismatch growing linearly from 0: the static rule fires when it reaches tol_u, the
    dynamic one later (it spends the budget gathered while the mismatch was small)."""
    ramp = np.arange(1, 400) / 100.0  # ||m||_S after k steps
    static = int(np.argmax(ramp >= 1.0))
    rule = _started(Rule("dynamic", lam=0.5, theta=0.05))
    k_dyn = next((k for k, r in enumerate(ramp)
                  if rule(r * rule.tol_u, 0 * rule.tol_u).fired[0, 0]), None)
    assert k_dyn is not None and k_dyn > static


def test_lyapunov_rule_ignores_a_helping_mismatch() -> None:
    rng = np.random.default_rng(3)
    n = 8
    e1 = rng.normal(scale=1e-3, size=(n, 5))
    e2 = rng.normal(scale=1e-3, size=(n, 5))
    helping = -np.sign(e2) * 10.0  # e2 * m < 0 on every channel, however large
    rule = _started(Rule("lyapunov", n=n))
    assert not rule(helping, 0 * e2, e1, e2).fired.any()
    rule = _started(Rule("lyapunov", n=n))
    assert rule(-helping, 0 * e2, e1, e2).fired.all()
    # with eps_V > 0 zero mismatch never fires, even with sigma = 0 and zero errors
    rule = _started(Rule("lyapunov", n=n, sigma=0.0))
    assert np.all(rule.tc[:, TC_RULE, 4] > 0.0)
    for _ in range(3):
        assert not rule(0 * e2, 0 * e2, 0 * e1, 0 * e2).fired.any()
    g = _gains(n)
    one = np.ones((n, 5))
    tol_v, tol_u = law_tolerances(5e-4 * one, g.kappa1, g.kappa2, one, one, one, 2 * one,
                                  0.8, 1.2)
    np.testing.assert_allclose(rule.tc[:, TC_RULE, 4],
                               lyapunov_floor(5e-4 * one, tol_v, tol_u, g.kappa1, g.kappa2))


@pytest.mark.parametrize("mode", MESSAGE_MODES)
def test_dwell_gate_spaces_events_by_d_plus_one(mode: str) -> None:
    rule = _started(Rule(mode, dwell=4))
    held = np.full((1, 5), 100.0)  # a mismatch every rule fires on, at every step
    e2 = np.full((1, 5), 1e-3)
    events = [k for k in range(60) if rule(held, 0 * held, e2=e2).fired[0, 0]]
    assert np.all(np.diff(events) == 5) and events[0] == 4
    rule = _started(Rule(mode, dwell=0))
    assert all(rule(held, 0 * held, e2=e2).fired[0, 0] for _ in range(5))


def test_rows_are_independent() -> None:
    """A batch of rows decides as each row alone (the engine against a node)."""
    rng = np.random.default_rng(5)
    for mode in MESSAGE_MODES:
        many = _started(Rule(mode, n=6))
        alone = [_started(Rule(mode, n=1)) for _ in range(6)]
        for _ in range(40):
            u = rng.normal(scale=0.05, size=(6, 5))
            e1 = rng.normal(scale=1e-3, size=(6, 5))
            e2 = rng.normal(scale=1e-3, size=(6, 5))
            d = many(u, 0 * u, e1, e2)
            for i in range(6):
                di = alone[i](u[i:i + 1], 0 * u[i:i + 1], e1[i:i + 1], e2[i:i + 1])
                np.testing.assert_array_equal(d.fired[i], di.fired[0])
            np.testing.assert_array_equal(many.tstate, np.concatenate([a.tstate
                                                                       for a in alone]))


@pytest.mark.parametrize("over,key", [
    (["trigger.mode=dynamic", "trigger.lam=2.0", "trigger.theta=0.005"], r"trigger\.theta"),
    (["trigger.sigma=1.0"], r"trigger\.sigma"),
    (["trigger.tolerance=0.0"], r"trigger\.tolerance"),
    (["trigger.tolerance=0.999"], r"trigger\.tolerance"),  # follower 2 has kappa1 = 1
    (["trigger.dwell_steps=-1"], r"trigger\.dwell_steps"),
    (["controller.hold=-0.1"], r"controller\.hold"),
    (["transport.mode=channels", "controller.link_delay_steps=2"],
     r"controller\.link_delay_steps"),
    (["leader.kind=serpentine", "leader.speed=0.0"], r"leader\.speed"),
])
def test_bad_settings_are_one_line_config_errors(over: list[str], key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        load_config(EFFICIENT, over)


# --- closed loop -----------------------------------------------------------------------------

STEPS = 3000
CLOSED_LOOP = [(m, 0.1) for m in MESSAGE_MODES] + [("integral", 0.0), ("vector", 0.0)]


@pytest.fixture(scope="module", params=CLOSED_LOOP, ids=lambda c: f"{c[0]}-hold{c[1]}")
def closed_loop(request):
    mode, hold = request.param
    cfg = load_config(EFFICIENT, [f"trigger.mode={mode}", f"controller.hold={hold}",
                                  f"simulation.duration={STEPS * H}"])
    sc = build_scenario(cfg)
    return sc, simulate(sc, progress=False, signals=("e1", "e2", "u_bar", "u_eq", "tau"))


def test_closed_loop_keeps_the_barrier_and_sends_u_bar(closed_loop) -> None:
    _, r = closed_loop
    assert r.steps_done == STEPS and not r.violations
    assert np.all(np.abs(r.e1) < r.kappa1) and np.all(np.abs(r.e2) < r.kappa2)
    # one decision per message: all five channels fire together, and send u_bar itself
    assert np.array_equal(r.fired.all(axis=2), r.fired.any(axis=2))
    assert np.array_equal(r.sent, r.fired.any(axis=2))
    np.testing.assert_array_equal(r.u_eq[r.sent], r.u_bar[r.sent])
    assert r.sent.sum() < 0.2 * r.sent.size  # it does save messages


def test_closed_loop_inter_event_times_respect_the_rule_bounds(closed_loop) -> None:
    """After an event the applied input equals u_bar (m = 0); between events the mismatch
    changes by at most L_j h per step, L_j the largest step-to-step change measured in the run
    (channel j, per unit time). So n steps after an event ``|m_j| <= n h L_j`` and
    ``|I_j| <= h^2 L_j n (n + 1) / 2``: the vector rule cannot fire before
    ``n h L_j >= tol_u,j`` for some j, the integral rule before
    ``h^2 L_j n (n + 1) / 2 >= tol_v,j``. An earlier event means the rule fired below its
    threshold."""
    sc, r = closed_loop
    mode = sc.trigger.mode
    mass = sc.params.mass_diag
    # the mismatch each decision saw (held wrench rotated to the pose), and right after it
    pre = kinematics(r.eta[1:STEPS], r.tau[:-1] / mass) - r.u_bar[1:]
    post = np.where(r.sent[1:, :, None], 0.0, pre)
    jump = np.abs(pre[1:] - post[:-1]) / H
    skip = 200  # the first 2 s: the initial transient
    for i in range(sc.n):
        ev = np.flatnonzero(r.sent[skip:, i]) + skip
        n = np.diff(ev)
        L = jump[skip:, i].max(axis=0)
        assert n.size > 0
        if mode in ("vector", "dynamic"):  # dynamic never fires where vector would not
            need = np.min(sc.trigger.tol_u[i] / (H * L))
            assert n.min() >= need - 1e-9, (mode, i, n.min(), need)
        elif mode == "integral":
            reach = H * H * L * n.min() * (n.min() + 1) / 2.0
            assert np.any(reach >= sc.trigger.tol_v[i] * (1 - 1e-9)), (mode, i, n.min())
        else:
            assert n.min() >= 2, (mode, i, n.min())  # lyapunov: measured 16-21 steps here


# --- delayed link: the controller's model of what the plant holds -------------------------


def test_link_delay_model_gives_the_observer_the_held_wrench() -> None:
    """Over a link delaying every wrench by d steps, with controller.link_delay_steps = d the
    input the observer integrates at step k is the wrench the plant holds (the last one sent
    at or before k - d, zero before), rotated to the pose at k."""
    d, steps = 5, 400
    cfg = load_config(EFFICIENT, [f"transport.delay_steps={d}",
                                  f"controller.link_delay_steps={d}",
                                  f"simulation.duration={steps * H}"])
    sc = build_scenario(cfg)
    r = simulate(sc, progress=False, signals=("u_eq", "tau"))
    mass = sc.params.mass_diag
    held = np.concatenate([np.zeros((d, sc.n, 5)), r.tau[:-d]])
    np.testing.assert_allclose(r.u_eq, kinematics(r.eta[:steps], held / mass), rtol=1e-12,
                               atol=1e-12)
    assert r.sent.sum() < 0.5 * r.sent.size
    # and the plant really holds it: its count of applied messages equals what was sent
    # more than d steps before the end
    assert int(r.delivered.sum()) == int(r.sent[:steps - d].sum())


def _barrier_term(e: np.ndarray, kappa: float, b: float, c: float, alpha: float,
                  beta: float) -> np.ndarray:
    """``b sig^beta(e)/(k^2-e^2)^((beta-1)/2) + c sig^alpha(e)/(k^2-e^2)^((alpha-1)/2)``, the
    barrier term of laws (19) and (23), written out here from the equations."""
    d = kappa * kappa - e * e
    return np.sign(e) * (b * np.abs(e) ** beta / d ** ((beta - 1) / 2)
                         + c * np.abs(e) ** alpha / d ** ((alpha - 1) / 2))


@settings(max_examples=150, deadline=None)
@given(e1=st.lists(st.floats(-1.8, 1.8), min_size=5, max_size=5),
       e2=st.lists(st.floats(-0.5, 0.5), min_size=5, max_size=5),
       sigma=st.floats(0.05, 1.0), j=st.integers(0, 4), side=st.sampled_from([-1, 1]))
def test_lyapunov_rule_decides_against_the_decrease_by_hand_near_its_threshold(
        e1: list[float], e2: list[float], sigma: float, j: int, side: int) -> None:
    """The rule fires when ``share = sum_j e2_j m_j / (k2^2 - e2_j^2)`` reaches ``sigma D +
    eps_V`` with ``D = sum_j [e1_j phi1_j / (k1^2 - e1_j^2) + e2_j phi2_j / (k2^2 - e2_j^2)]``
    computed here by hand: a mismatch on channel j puts the share 1e-6 (relative) below or
    above the threshold, with e1 != 0 so that D's e1 part matters."""
    e1a, e2a = np.array([e1]), np.array([e2])
    if abs(e2a[0, j]) < 1e-3 or np.abs(e1a).max() < 0.05:
        return  # the mismatch needs e2_j != 0; D's e1 part needs some e1
    kappa, eps1 = 2.0, 5e-4
    rule = _started(Rule("lyapunov", sigma=sigma, kappa=kappa, eps1=eps1))
    g = rule.g
    one = np.ones((1, 5))
    tol_v, tol_u = law_tolerances(eps1 * one, g.kappa1, g.kappa2, g.b1, g.c1, g.b2, g.c2,
                                  g.alpha, g.beta)
    eps_v = float(lyapunov_floor(eps1 * one, tol_v, tol_u, g.kappa1, g.kappa2)[0])
    d1, d2 = kappa ** 2 - e1a ** 2, kappa ** 2 - e2a ** 2
    phi1 = _barrier_term(e1a, kappa, 1.0, 1.0, g.alpha, g.beta)  # b1 = c1 = 1
    phi2 = _barrier_term(e2a, kappa, 1.0, 2.0, g.alpha, g.beta)  # b2 = 1, c2 = 2
    part1, part2 = float(np.sum(e1a * phi1 / d1)), float(np.sum(e2a * phi2 / d2))
    assert part1 > 0.0  # the e1 part of the decrease
    threshold = sigma * (part1 + part2) + eps_v
    share = threshold * (1.0 + side * 1e-6)
    m = np.zeros((1, 5))
    m[0, j] = share * d2[0, j] / e2a[0, j]
    assert sigma * part1 > 1e-5 * abs(threshold)  # dropping it would cross the 1e-6 margin
    d = rule(m, 0 * m, e1a, e2a)
    assert d.fired.all() == (side > 0), (threshold, part1, part2)


def test_message_decide_names_the_state_shape_it_needs() -> None:
    """A trigger state of the wrong shape is refused naming the shape (kills the sampled
    mutant ``message_decide`` 4 of docs/mutation.md, whose message is empty)."""
    rule = Rule("vector", n=2)
    n_state = rule.tstate.shape[1]
    with pytest.raises(ValueError, match=rf"^tstate must be \(2, {n_state}\)$"):
        message_decide("vector", rule.tc, np.zeros((2, n_state + 1)), True,
                       np.zeros((2, 5)), np.zeros((2, 6, 5)), rule.g.stacked,
                       rule.g.options(), H)


@pytest.mark.parametrize("e1_out", [2.0, 2.6, -7.0])  # kappa1 = 2: on, past and far past
@pytest.mark.parametrize("side", [-1, 1])
def test_lyapunov_rule_reads_a_crossed_e1_at_its_saturated_value(e1_out: float,
                                                                 side: int) -> None:
    """With ``controller.on_violation: saturate`` a run goes on after ``|e1| >= kappa1``
    and the laws read the crossed entry at ``(1 - margin) kappa1 sgn(e1)`` (docs/choices.md,
    "barrier"): so does the rule's decrease D, computed here by hand at that value; a
    mismatch puts the share 1e-6 (relative) below or above ``sigma D + eps_V``, where
    dropping D's crossed e1 term would cross the margin (kills the sampled mutant
    ``lyapunov_rule`` 15 of docs/mutation.md, sample 4, which raises on a crossed e1)."""
    kappa, eps1, sigma, j = 2.0, 5e-4, 0.5, 2
    rule = _started(Rule("lyapunov", sigma=sigma, kappa=kappa, eps1=eps1))
    g = rule.g
    margin = float(g.options()[O_MARGIN])
    assert margin == pytest.approx(1e-3)
    e1 = np.array([[0.3, -0.2, e1_out, 0.1, 0.05]])
    e2 = np.array([[0.01, -0.02, 0.05, 0.0, 0.03]])
    e1_law = e1.copy()
    e1_law[0, 2] = math.copysign((1.0 - margin) * kappa, e1_out)
    one = np.ones((1, 5))
    tol_v, tol_u = law_tolerances(eps1 * one, g.kappa1, g.kappa2, g.b1, g.c1, g.b2, g.c2,
                                  g.alpha, g.beta)
    eps_v = float(lyapunov_floor(eps1 * one, tol_v, tol_u, g.kappa1, g.kappa2)[0])
    d1, d2 = kappa ** 2 - e1_law ** 2, kappa ** 2 - e2 ** 2
    terms1 = e1_law * _barrier_term(e1_law, kappa, 1.0, 1.0, g.alpha, g.beta) / d1
    part2 = float(np.sum(e2 * _barrier_term(e2, kappa, 1.0, 2.0, g.alpha, g.beta) / d2))
    threshold = sigma * (float(np.sum(terms1)) + part2) + eps_v
    assert sigma * terms1[0, 2] > 0.5 * threshold  # the crossed channel dominates D
    m = np.zeros((1, 5))
    m[0, j] = threshold * (1.0 + side * 1e-6) * d2[0, j] / e2[0, j]
    d = rule(m, 0 * m, e1, e2)
    assert d.fired.all() == (side > 0), (threshold, terms1)
