"""What every observer provides: explicit state in, explicit state out.

All observers estimate, from the measured pose ``x`` alone and the applied equivalent input
``u_eq = R M^-1 tau``, the pose ``x_hat``, the earth-frame velocity ``v_hat`` and the lumped
disturbance ``d_hat`` (``psi_bar_hat`` in the paper). The controller's law (23) also needs the
observer's *drift*: ``v_hat_dot - u_eq``, so every observer reports it (spec §6).

A step is split in two so that a distributed node can publish its estimate before the
input for that step is known:

* :meth:`Observer.output` at step k: estimate and the rates at (state_k, x_k);
* :meth:`Observer.advance` once ``u_eq_k`` is known: explicit Euler to step k+1.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = ["Observer", "ObserverOutput", "ObserverState"]


@dataclass(frozen=True)
class ObserverState:
    """Observer state, each ``(N, 5)``: pose (m, rad), velocity (m/s, rad/s), disturbance
    (m/s^2, rad/s^2)."""

    x_hat: np.ndarray
    v_hat: np.ndarray
    d_hat: np.ndarray


@dataclass(frozen=True)
class ObserverOutput:
    """Estimate at step k plus what :meth:`Observer.advance` needs, each ``(N, 5)``.

    ``x_tilde = x - x_hat``; ``drift = v_hat_dot - u_eq``; ``x_hat_dot`` and ``d_hat_dot`` are
    the other two rates of the observer at step k.
    """

    state: ObserverState
    x_tilde: np.ndarray
    x_hat_dot: np.ndarray
    drift: np.ndarray
    d_hat_dot: np.ndarray


class Observer(Protocol):
    """An observer of pose, velocity and lumped disturbance from pose measurements."""

    name: str

    def initial_state(self, x0: np.ndarray) -> ObserverState:
        """State at t = 0 given the first measured pose (spec §7: x_hat = x(0), rest 0)."""
        ...

    def output(self, state: ObserverState, x: np.ndarray) -> ObserverOutput:
        """Estimate and rates at the measured pose ``x`` (no input needed)."""
        ...

    def advance(self, out: ObserverOutput, u_eq: np.ndarray, dt: float) -> ObserverState:
        """Explicit-Euler step of length ``dt`` (s) with the applied input ``u_eq``."""
        ...


def euler_advance(out: ObserverOutput, u_eq: np.ndarray, dt: float) -> ObserverState:
    """The shared explicit-Euler update used by every observer (Algorithm A1's loop)."""
    s = out.state
    return ObserverState(
        x_hat=s.x_hat + dt * out.x_hat_dot,
        v_hat=s.v_hat + dt * (out.drift + u_eq),
        d_hat=s.d_hat + dt * out.d_hat_dot,
    )


def start_from_pose(x0: np.ndarray) -> ObserverState:
    """``x_hat = x(0)``, ``v_hat = 0``, ``d_hat = 0`` (spec §7)."""
    x0 = np.array(x0, dtype=float)
    return ObserverState(x_hat=x0, v_hat=np.zeros_like(x0), d_hat=np.zeros_like(x0))
