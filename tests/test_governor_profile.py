"""The governor's quintic: each returned rate is the time derivative of the one before
(issue 19: the sample-2 mutant ``governor_plan.profile`` 104, ``-96 s^2`` for ``+96 s^2`` in
d_ddot's ``v0`` term, survived: the tests bound |d_ddot| and compare the kernel with this
function, which share nothing that checks d_ddot against d_dot)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_formation.governor_plan import profile


@settings(max_examples=100, deadline=None)
@given(d0=st.floats(-2.0, 2.0), v0=st.floats(-1.0, 1.0), T=st.floats(0.5, 20.0))
def test_each_rate_of_the_profile_is_the_derivative_of_the_one_before(
        d0: float, v0: float, T: float) -> None:
    t = np.linspace(0.02 * T, 0.98 * T, 49)
    h = 1e-5 * T
    d_m, dd_m, _ = profile(d0, v0, T, t - h)
    d_p, dd_p, _ = profile(d0, v0, T, t + h)
    _, dd, ddd = profile(d0, v0, T, t)
    scale = abs(d0) / T**2 + abs(v0) / T + 1e-12  # the size of d_ddot
    np.testing.assert_allclose((d_p - d_m) / (2 * h), dd, rtol=0, atol=1e-6 * scale * T)
    np.testing.assert_allclose((dd_p - dd_m) / (2 * h), ddd, rtol=0, atol=1e-6 * scale)
