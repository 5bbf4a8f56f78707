"""Baseline observers for Figs. 31-33 (spec §6 [choice]): sliding-mode differentiators with
known input, from the pose only, so all three observers get the same information.

**FDO** (finite time): Levant's recursive 2nd-order differentiator with input::

    nu0 = -lam2 L^(1/3) sig^(2/3)(z0 - x) + z1
    nu1 = -lam1 L^(1/2) sig^(1/2)(z1 - nu0) + z2
    z0_dot = nu0,  z1_dot = nu1 + u_eq,  z2_dot = -lam0 L sgn(z2 - nu1)

**FTDO** (fixed time): the non-recursive bi-homogeneous (uniform) robust exact differentiator
(Cruz-Zavala, Moreno & Fridman 2011; Moreno 2021): each correction has Levant's low-degree
branch (degree -1: powers 2/3, 1/3, 0) plus a high-degree branch (degree +1: powers 4/3,
5/3, 2), so the convergence time is bounded independently of the initial error. With
``e = z0 - x``::

    z0_dot = z1        - k1 (L^(1/3) sig^(2/3)(e) + h   sig^(4/3)(e))
    z1_dot = z2 + u_eq - k2 (L^(2/3) sig^(1/3)(e) + h^2 sig^(5/3)(e))
    z2_dot =           - k3 (L       sgn(e)       + h^3 sig^2(e))

In both, ``x_hat = z0``, ``v_hat = z1``, ``d_hat = z2`` and the drift is ``z1_dot - u_eq``.
``L`` is the assumed bound on ``|d_hat_dot|`` (spec: ``L ~ gamma``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auv_formation.observers.base import (
    ObserverOutput,
    ObserverState,
    euler_advance,
    start_from_pose,
)
from auv_formation.sig import sig

__all__ = ["FDO", "FTDO"]


@dataclass(frozen=True)
class FDO:
    """Finite-time observer: Levant's recursive differentiator; ``lam = (lam0, lam1, lam2)``."""

    L: float = 5.0
    lam: tuple[float, float, float] = (1.1, 1.5, 2.0)
    name: str = "fdo"

    def initial_state(self, x0: np.ndarray) -> ObserverState:
        return start_from_pose(x0)

    def output(self, state: ObserverState, x: np.ndarray) -> ObserverOutput:
        lam0, lam1, lam2 = self.lam
        L = self.L
        z0, z1, z2 = state.x_hat, state.v_hat, state.d_hat
        nu0 = -lam2 * L ** (1 / 3) * sig(z0 - x, 2 / 3) + z1
        nu1 = -lam1 * L**0.5 * sig(z1 - nu0, 0.5) + z2
        return ObserverOutput(
            state=state,
            x_tilde=x - z0,
            x_hat_dot=nu0,
            drift=nu1,
            d_hat_dot=-lam0 * L * np.sign(z2 - nu1),
        )

    def advance(self, out: ObserverOutput, u_eq: np.ndarray, dt: float) -> ObserverState:
        return euler_advance(out, u_eq, dt)


@dataclass(frozen=True)
class FTDO:
    """Fixed-time observer: bi-homogeneous non-recursive URED; ``k`` = (k1, k2, k3) are
    Levant's non-recursive gains (2, 2.12, 1.1); ``h`` scales the high-degree branch."""

    L: float = 5.0
    k: tuple[float, float, float] = (2.0, 2.12, 1.1)
    h: float = 1.0
    name: str = "ftdo"

    def initial_state(self, x0: np.ndarray) -> ObserverState:
        return start_from_pose(x0)

    def output(self, state: ObserverState, x: np.ndarray) -> ObserverOutput:
        k1, k2, k3 = self.k
        L, h = self.L, self.h
        e = state.x_hat - x
        return ObserverOutput(
            state=state,
            x_tilde=-e,
            x_hat_dot=state.v_hat - k1 * (L ** (1 / 3) * sig(e, 2 / 3) + h * sig(e, 4 / 3)),
            drift=state.d_hat - k2 * (L ** (2 / 3) * sig(e, 1 / 3) + h**2 * sig(e, 5 / 3)),
            d_hat_dot=-k3 * (L * np.sign(e) + h**3 * sig(e, 2.0)),
        )

    def advance(self, out: ObserverOutput, u_eq: np.ndarray, dt: float) -> ObserverState:
        return euler_advance(out, u_eq, dt)
