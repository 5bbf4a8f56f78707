"""The ``integral`` whole-message rule fires at its bound itself: ``max_j |I_j| / tol_v,j >= 1``
(its docstring, docs/choices.md), on an integral that reaches the tolerance exactly."""

from __future__ import annotations

import numpy as np

from auv_formation.triggers.layout import TC_TOL_V, TRIGGER_CONSTANTS, TRIGGER_STATE, TS_INT
from auv_formation.triggers.message import integral_rule


def _integrate_once(held_value: float, tol: float, dt: float) -> tuple[bool, np.ndarray]:
    tc = np.ones((TRIGGER_CONSTANTS, 5))
    tc[TC_TOL_V] = tol
    tstate = np.zeros(TRIGGER_STATE)
    held = np.zeros(5)
    held[3] = held_value
    fired = bool(integral_rule(tc, tstate, held, np.zeros(5), dt))
    return fired, tstate


def test_an_integral_exactly_at_the_tolerance_fires() -> None:
    # 0.5 s * 1.0 = 0.5 = tol exactly in binary floating point
    fired, tstate = _integrate_once(1.0, 0.5, 0.5)
    assert tstate[TS_INT + 3] == 0.5
    assert fired


def test_an_integral_just_below_the_tolerance_does_not_fire() -> None:
    fired, tstate = _integrate_once(np.nextafter(1.0, 0.0), 0.5, 0.5)
    assert tstate[TS_INT + 3] < 0.5
    assert not fired
