"""``trigger.cap`` (docs/choices.md, "Beyond the paper"): every whole-message rule also fires
when the mismatch ``||m||_S = max_j |m_j| / tol_u,j`` reaches the cap, so ``|m_j| <= cap tol_u,j``
between events: the bound the barrier argument for the integral rule needs (the rule itself
bounds only the integral of m).

Facts checked, on the kernel (message_decide): a mismatch at the cap fires although the
integral is far below its tolerance, one just below it does not (and the integral rule then
fires only when the integral reaches tol_v); with the cap off nothing changes; the loader
puts the cap in every follower's constants and refuses a negative one with one line.
"""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.config import ConfigError, load_config
from auv_formation.scenario import build_scenario
from auv_formation.triggers import MESSAGE_MODES
from auv_formation.triggers.layout import TC_GATE, TG_CAP
from tests.conftest import ROOT
from tests.test_triggers_message import Rule, _started

EFFICIENT = ROOT / "config" / "efficient.yaml"


def _capped(mode: str, cap: float) -> Rule:
    r = Rule(mode, eps1=1e-4)
    r.tc[:, TC_GATE, TG_CAP] = cap
    return _started(r)


@pytest.mark.parametrize("mode", MESSAGE_MODES)
def test_mismatch_at_the_cap_fires(mode: str) -> None:
    cap = 5.0  # below tol_v / (h tol_u) ~ 10 here, so the integral alone waits
    r = _capped(mode, cap)
    m = np.zeros((1, 5))
    m[0, 2] = 1.0001 * cap * r.tol_u[0, 2]
    # the integral rule alone would wait: one step adds h |m| << tol_v
    assert 0.01 * m[0, 2] < 0.5 * r.tol_v[0, 2]
    d = r(m, np.zeros((1, 5)))
    assert d.fired.all()
    np.testing.assert_array_equal(d.held, np.zeros((1, 5)))  # it sends the law


def test_below_the_cap_the_integral_rule_decides() -> None:
    cap = 5.0  # below tol_v / (h tol_u) ~ 10 here, so the integral alone waits
    r = _capped("integral", cap)
    m = np.zeros((1, 5))
    m[0, 0] = 0.999 * cap * r.tol_u[0, 0]
    steps = 0
    while True:
        steps += 1
        d = r(m, np.zeros((1, 5)))
        if d.fired.any():
            break
    # fires when h * steps * |m| reaches tol_v, not before
    need = int(np.ceil(r.tol_v[0, 0] / (0.01 * m[0, 0]) - 1e-9))
    assert steps == need and steps > 1


def test_cap_off_changes_nothing() -> None:
    rng = np.random.default_rng(8)
    a, b = _capped("integral", 0.0), Rule("integral", eps1=1e-4)
    b = _started(b)
    for _ in range(200):
        held = rng.normal(scale=0.05, size=(1, 5))
        ub = rng.normal(scale=0.05, size=(1, 5))
        da, db = a(held, ub), b(held, ub)
        np.testing.assert_array_equal(da.fired, db.fired)
        np.testing.assert_array_equal(da.held, db.held)


def test_the_loader_sets_the_cap_and_refuses_a_negative_one() -> None:
    sc = build_scenario(load_config(EFFICIENT))
    assert np.all(sc.trigger.stacked[:, TC_GATE, TG_CAP] == 20.0)
    with pytest.raises(ConfigError, match=r"trigger\.cap = -1.0: must be >= 0"):
        load_config(EFFICIENT, ["trigger.cap=-1.0"])
