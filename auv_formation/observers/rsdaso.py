"""RSDASO, the paper's fixed-time observer, Eq. (11).

::

    x_hat_dot = v_hat + mu1 sig^a1(x~) + eps1 sig^b1(x~)
    v_hat_dot = d_hat + u_eq + mu2 sig^a2(x~) + eps2 sig^b2(x~)
    d_hat_dot = mu3 sig^a3(x~) + eps3 sig^b3(x~) + gamma sgn(x~)

with ``x~ = x - x_hat``, ``a_i = i a_bar - (i - 1)`` and ``b_i = i b_bar - (i - 1)``.
``N1`` and ``N2`` of Theorem 1 must be Hurwitz (checked by the configuration loader).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from auv_formation.observers.base import (
    ObserverOutput,
    ObserverState,
    euler_advance,
    start_from_pose,
)
from auv_formation.sig import sig_powers

__all__ = ["RSDASO", "exponents", "hurwitz_matrix"]


def exponents(a_bar: float, b_bar: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``a_i = i a_bar - (i-1)``, ``b_i = i b_bar - (i-1)`` for i = 1, 2, 3 (Eq. (11))."""
    a = tuple(i * a_bar - (i - 1) for i in (1, 2, 3))
    b = tuple(i * b_bar - (i - 1) for i in (1, 2, 3))
    return a, b


def hurwitz_matrix(g1: float, g2: float, g3: float) -> np.ndarray:
    """``N = [[-g1, 1, 0], [-g2, 0, 1], [-g3, 0, 0]]`` (Theorem 1's N1 / N2)."""
    return np.array([[-g1, 1.0, 0.0], [-g2, 0.0, 1.0], [-g3, 0.0, 0.0]])


@dataclass(frozen=True)
class RSDASO:
    """Rapid and stable dimension-augmented state observer, Eq. (11).

    Gains are dimensionless in the paper's normalisation; ``gamma`` is the robust gain on
    ``sgn(x~)`` (m/s^3 per unit). ``switch = "sgn"`` is the paper; ``"tanh"`` replaces
    ``sgn(x~)`` with ``tanh(x~ / switch_width)`` (a smooth variant to study chatter).
    """

    a_bar: float = 0.8
    b_bar: float = 1.2
    mu: tuple[float, float, float] = (11.0, 26.0, 16.0)
    eps: tuple[float, float, float] = (11.0, 26.0, 16.0)
    gamma: float = 5.0
    switch: str = "sgn"
    switch_width: float = 1e-3  # m (only for switch = "tanh")
    name: str = "rsdaso"

    @cached_property
    def _powers(self) -> tuple[np.ndarray, np.ndarray]:
        """Exponents (a1, b1, a2, b2, a3, b3) and their gains (mu1, eps1, ...), as arrays."""
        a, b = exponents(self.a_bar, self.b_bar)
        p = np.array([a[0], b[0], a[1], b[1], a[2], b[2]])
        g = np.array([self.mu[0], self.eps[0], self.mu[1], self.eps[1], self.mu[2],
                      self.eps[2]])
        return p, g

    def initial_state(self, x0: np.ndarray) -> ObserverState:
        return start_from_pose(x0)

    def output(self, state: ObserverState, x: np.ndarray) -> ObserverOutput:
        p, g = self._powers
        xt = x - state.x_hat
        # terms[i] = g_i sig^{p_i}(x~): mu1 sig^a1, eps1 sig^b1, mu2 sig^a2, ... (Eq. (11))
        terms = g.reshape(6, 1, 1) * sig_powers(xt, p)
        if self.switch == "sgn":
            robust = np.sign(xt)
        else:
            robust = np.tanh(xt / self.switch_width)
        return ObserverOutput(
            state=state,
            x_tilde=xt,
            x_hat_dot=state.v_hat + terms[0] + terms[1],
            drift=state.d_hat + terms[2] + terms[3],
            d_hat_dot=terms[4] + terms[5] + self.gamma * robust,
        )

    def advance(self, out: ObserverOutput, u_eq: np.ndarray, dt: float) -> ObserverState:
        return euler_advance(out, u_eq, dt)
