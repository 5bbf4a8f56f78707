"""The observer's step length is the caller's (ObserverStepper.advance(u_eq, h), Eq. (11)): a
free-running observer node integrates a gap of g steps as one step of g dt, and that step
leaves the next one of dt untouched (no node sets a step length on the stepper and resets it).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from auv_formation.observers.kinds import OBS_RSDASO_IMPLICIT, P_STEP
from auv_formation.scenario import build_scenario
from auv_formation.stepper import ObserverStepper
from tests.conftest import paper_config

KINDS = [(), ("observer.kind=fdo",), ("observer.kind=ftdo",),
         ("observer.switch=implicit",), ("observer.switch=implicit_zoh",)]


def _started(*overrides: str) -> tuple[ObserverStepper, float, np.ndarray]:
    sc = build_scenario(paper_config(*overrides))
    o, u = ObserverStepper(sc.rows(0)), np.linspace(-0.3, 0.4, 5)
    x = np.array(sc.eta0[0])
    o.output(x)  # starts at x_hat = x, v_hat = 0
    o.advance(u, sc.dt)
    o.output(x + 0.05)  # a pose away from the estimate: x_hat_dot != 0 in every channel
    return o, sc.dt, u


@pytest.mark.parametrize("overrides", KINDS, ids=lambda c: ",".join(c) or "rsdaso")
def test_a_long_step_leaves_the_next_step_at_dt(overrides: tuple[str, ...]) -> None:
    o, dt, u = _started(*overrides)
    o.advance(u, 3 * dt)
    after_gap = copy.deepcopy(o)
    for s in (o, after_gap):
        s.output(s.x + 0.01)
    o.advance(u, dt)
    fresh = copy.deepcopy(after_gap)  # the same state, never advanced over a gap since
    fresh.advance(u, dt)
    np.testing.assert_array_equal(o.x_hat, fresh.x_hat)
    np.testing.assert_array_equal(o.v_hat, fresh.v_hat)
    np.testing.assert_array_equal(o.d_hat, fresh.d_hat)
    if o.kind == OBS_RSDASO_IMPLICIT:
        assert o.params[P_STEP] == dt


@pytest.mark.parametrize("overrides", KINDS, ids=lambda c: ",".join(c) or "rsdaso")
def test_the_step_length_is_the_callers(overrides: tuple[str, ...]) -> None:
    one, dt, u = _started(*overrides)
    three = copy.deepcopy(one)
    one.advance(u, dt)
    three.advance(u, 3 * dt)
    start = _started(*overrides)[0]
    d1, d3 = one.x_hat - start.x_hat, three.x_hat - start.x_hat
    assert np.all(np.abs(d1) > 0)
    if start.kind == OBS_RSDASO_IMPLICIT:  # backward Euler: its step h is a parameter
        assert one.params[P_STEP] == dt and three.params[P_STEP] == 3 * dt
        assert np.all(np.abs(d3) > np.abs(d1))
    else:  # explicit Euler: x_hat moves by h x_hat_dot, three times as far over 3 dt
        np.testing.assert_allclose(d3, 3 * d1, rtol=1e-12, atol=0)
