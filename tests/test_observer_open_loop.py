"""The open-loop observer run of the report's replay (``observers.dispatch.run_open_loop``) is
the observer the nodes step (``KernelObserver``): the same estimates at every step, each row
from its own initial state."""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.observers import FDO, FTDO, RSDASO, KernelObserver, ObserverState
from auv_formation.observers.dispatch import run_open_loop

K, M, DT = 300, 2, 0.01
T = DT * np.arange(K)
# a smooth measured path and input per row, and two different initial estimates
X = np.stack([np.stack([np.sin(0.7 * T + r + j) * (1 + j) for j in range(5)], -1)
              for r in range(M)], 1)
U = np.stack([np.stack([0.3 * np.cos(1.3 * T + 2 * r - j) for j in range(5)], -1)
              for r in range(M)], 1)
XH0 = np.array([[0.5, -0.2, 0.1, 0.0, 0.3], [-1.0, 0.4, 0.0, 0.2, -0.1]])
VH0 = np.array([[0.1, 0.0, -0.3, 0.05, 0.0], [0.0, 0.2, 0.1, 0.0, -0.2]])
OBSERVERS = [RSDASO(), RSDASO(switch="tanh"), FDO(), FTDO()]


@pytest.mark.parametrize("params", OBSERVERS, ids=lambda p: f"{p.name}-{getattr(p, 'switch', '')}")
def test_open_loop_run_is_the_stepped_observer(params: RSDASO | FDO | FTDO) -> None:
    x_hat, v_hat = np.full((K, M, 5), np.nan), np.full((K, M, 5), np.nan)
    run_open_loop(params.kind, params.vector, X, U, XH0, VH0, DT, x_hat, v_hat)
    obs = KernelObserver(params)
    for i in range(M):
        state = ObserverState(x_hat=XH0[i].copy(), v_hat=VH0[i].copy(), d_hat=np.zeros(5))
        for k in range(K):
            np.testing.assert_allclose(x_hat[k, i], state.x_hat, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(v_hat[k, i], state.v_hat, rtol=1e-12, atol=1e-12)
            state = obs.advance(obs.output(state, X[k, i]), U[k, i], DT)
    # the estimates moved from their start, towards the measurements
    assert np.abs(v_hat[-1] - VH0).max() > 1e-2
    assert np.abs(x_hat[-1] - X[-1]).max() < np.abs(XH0 - X[0]).max()
