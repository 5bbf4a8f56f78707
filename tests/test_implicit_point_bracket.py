"""The implicit law's point ``y + T phi(y) = e`` when Newton's step leaves its bracket
(issue 19: the sampled mutant ``controller.implicit_point`` 88, bisection at ``0.5 / (lo +
hi)`` for ``0.5 * (lo + hi)``, survived: no test drove Newton out of the bracket).

An error near its bound (``|e|`` above 0.8 kappa), a strong ``sig^alpha`` gain and a long hold
make the first Newton steps in ``z = log|y|`` leave ``[lo, hi]``: the safeguard bisects. The
point must still solve the equation, keep the sign of e and ``|y| <= |e|`` (docstring of
:func:`auv_formation.controller.implicit_point`).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_formation.controller import barrier_sum, implicit_points

#: found by search (numpy, 20,000 draws): each needs the bisection, whose wrong midpoint gave
#: y = 0.73 for e = 0.27 in the first
CASES = [  # e, kappa, g0, p0, g1, p1, hold (s)
    (0.2707004240342966, 0.3068970899839757, 1.0436462327962233, 1.191984647867005,
     7.174918673716809, 0.5479979102659032, 5.117532206946162),
    (0.09263018972116636, 0.10752548651165275, 0.7068502765208305, 1.0122245115653772,
     55.4601686377689, 0.5251809393971938, 1.7843463756918394),
    (0.5638696949353877, 0.6468867724190437, 0.010430819080901505, 1.250141266478689,
     58.46389242836237, 0.5483489148851621, 3.854005272507147),
]


def _check(e: float, kappa: float, g0: float, p0: float, g1: float, p1: float,
           hold: float) -> None:
    k2 = np.array([kappa * kappa])
    gains = (np.array([g0]), np.array([g1]))
    y = implicit_points(np.array([e]), k2, gains, (p0, p1), hold)
    assert np.isfinite(y).all() and np.sign(y[0]) == np.sign(e) and abs(y[0]) <= abs(e)
    residual = y + hold * barrier_sum(y, k2, gains, (p0, p1))
    np.testing.assert_allclose(residual, [e], rtol=1e-9)


def test_points_that_need_the_bisection_solve_the_equation() -> None:
    for case in CASES:
        for sign in (1.0, -1.0):  # phi is odd: the point of -e is minus that of e
            _check(sign * case[0], *case[1:])


@settings(max_examples=200, deadline=None)
@given(frac=st.floats(0.8, 0.999), kappa=st.floats(0.1, 10.0), g0=st.floats(0.01, 2.0),
       p0=st.floats(1.01, 1.5), g1=st.floats(5.0, 100.0), p1=st.floats(0.5, 0.6),
       hold=st.floats(1.0, 10.0))
def test_a_point_near_the_bound_with_a_long_hold_solves_the_equation(
        frac: float, kappa: float, g0: float, p0: float, g1: float, p1: float,
        hold: float) -> None:
    _check(frac * kappa, kappa, g0, p0, g1, p1, hold)
