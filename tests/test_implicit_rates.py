"""The implicit observer's reported rates are Eq. (11) at the corrected state, each gain in
its own term (issue 19: the sampled mutant ``rsdaso_implicit_correct`` 4, ``eps1`` read from
the empty slot before ``mu1``, survived: no test told eps1 from zero).

With ``e = x~`` the corrected pose error, (11) gives ``x_hat_dot = v_hat + mu1 sig^a(e) + eps1
sig^b(e)``, ``drift = d_hat + mu2 sig^(2a-1)(e) + eps2 sig^(2b-1)(e)`` and the disturbance
estimate moves by ``h d_hat_dot``; every gain is distinct here, so a gain read from another
slot changes a rate.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_formation.observers import RSDASO
from auv_formation.observers.rsdaso import rsdaso_implicit_correct
from auv_formation.sig import sig

GAINS = RSDASO(mu=(2.0, 3.0, 4.0), eps=(5.0, 7.0, 9.0), gamma=0.5, switch="implicit",
               dt=0.01)
vec5 = st.lists(st.floats(-2.0, 2.0), min_size=5, max_size=5).map(np.array)


@pytest.mark.parametrize("switch", ["implicit", "implicit_zoh"])
@settings(max_examples=60, deadline=None)
@given(xh=vec5, vh=vec5, dh=vec5, x=vec5)
def test_the_reported_rates_are_eq_11_at_the_corrected_state(
        switch: str, xh: np.ndarray, vh: np.ndarray, dh: np.ndarray, x: np.ndarray) -> None:
    o = replace(GAINS, switch=switch)
    op = np.ascontiguousarray(o.vector)
    xh1, vh1, dh1 = xh.copy(), vh.copy(), dh.copy()
    xt, xhd, drift, dhd = (np.zeros(5) for _ in range(4))
    rsdaso_implicit_correct(op, xh1, vh1, dh1, x.copy(), xt, xhd, drift, dhd)
    e = xt
    a, b = o.a_bar, o.b_bar
    np.testing.assert_allclose(xh1, x - e, rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        xhd, vh1 + o.mu[0] * sig(e, a) + o.eps[0] * sig(e, b), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(
        drift, dh1 + o.mu[1] * sig(e, 2 * a - 1) + o.eps[1] * sig(e, 2 * b - 1),
        rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(dh1, dh + o.dt * dhd, rtol=1e-12, atol=1e-14)
    # off the sliding set the switch is sgn(e): d_hat_dot is (11)'s third rate exactly
    off = e != 0.0
    np.testing.assert_allclose(
        dhd[off], (o.mu[2] * sig(e, 3 * a - 2) + o.eps[2] * sig(e, 3 * b - 2)
                   + o.gamma * np.sign(e))[off], rtol=1e-12, atol=1e-14)
