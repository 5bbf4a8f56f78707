"""``trigger.integral_reference: raw``: the integral rule integrates the mismatch against the
law's raw ``u_bar`` (row ``L_UBAR`` of the law's outputs), not against the low-pass it sends
(``auv_formation.triggers.dispatch.message_row``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_formation.controller import L_UBAR
from auv_formation.triggers.dispatch import message_row
from auv_formation.triggers.layout import TC_OPT, TC_TOL_V, TO_RAW, TS_INT
from auv_formation.triggers.registry import MODE_INTEGRAL
from tests.test_triggers_message import H, Rule

RAW = 0.02  # the law's raw u_bar on channel 2; the low-pass sent (and held) is 0


def _events(raw_reference: bool, steps: int) -> tuple[list[int], float, float]:
    rule = Rule("integral")
    tc, tstate = rule.tc[0].copy(), rule.tstate[0]
    tc[TC_OPT, TO_RAW] = 1.0 if raw_reference else 0.0
    held, u_bar = np.zeros(5), np.zeros(5)
    lout = np.zeros((6, 5))
    lout[L_UBAR, 2] = RAW
    new_held, varpi = np.empty(5), np.empty(5)
    fired, relative = np.zeros(5, np.bool_), np.zeros(5, np.bool_)
    events = []
    last = 0.0
    for k in range(steps):
        message_row(MODE_INTEGRAL, tc, tstate, k == 0, held, lout, u_bar, rule.g.stacked[0],
                    rule.g.options(), H, new_held, fired, varpi, relative)
        if k == 1:
            last = float(tstate[TS_INT + 2])
        if k > 0 and fired.all():
            events.append(k)
    return events, last, float(tc[TC_TOL_V, 2])


def test_the_raw_reference_integrates_against_the_laws_u_bar() -> None:
    events, first_integral, tol = _events(True, 4000)
    assert first_integral == pytest.approx(-H * RAW, rel=1e-12)
    n = math.ceil(tol / (H * RAW) - 1e-12)
    assert len(events) >= 2 and events[0] == n and np.all(np.diff(events) == n)


def test_the_filtered_reference_sees_no_mismatch() -> None:
    events, first_integral, _ = _events(False, 4000)
    assert first_integral == 0.0 and events == []
