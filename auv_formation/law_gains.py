"""The gains of the law (19), (23) and the signals of one evaluation, as arrays: what the
configuration builds and :mod:`auv_formation.controller` reads (plain Python: no kernel here,
so building gains compiles nothing)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["BarrierGains", "ControlOutput"]


@dataclass(frozen=True)
class BarrierGains:
    """Controller gains; arrays broadcast to ``(N, 5)`` (one row per follower).

    kappa1: bound on |e1| (m, rad); kappa2: bound on |e2| (m/s, rad/s); b1, c1: gains of
    (19) (1/s); b2, c2: gains of (23) (1/s); 0 < alpha < 1 < beta (exponents).
    ``margin`` sets where a violated error is saturated: (1 - margin) kappa.
    """

    kappa1: np.ndarray
    kappa2: np.ndarray
    b1: np.ndarray
    c1: np.ndarray
    b2: np.ndarray
    c2: np.ndarray
    alpha: float = 0.8
    beta: float = 1.2
    margin: float = 1e-3
    hold: float = 0.0  # s: implicit evaluation of the barrier terms (0 = the paper's law)
    #: 1/s: cap w_c on the rate of the cross term e_bar (coupling_weight); 0 = the paper's
    coupling_rate: float = 0.0
    hold_alpha_only: bool = False  # hold only the sig^alpha term (the sig^beta one explicit)
    #: per-step gain 1 - exp(-h / tau_d) of the drift's low-pass (controller.drift_filter;
    #: 0 = off): read by the control row, not by the law itself
    drift_gain: float = 0.0

    @cached_property
    def kappa1_sq(self) -> np.ndarray:
        return self.kappa1 * self.kappa1

    @cached_property
    def kappa2_sq(self) -> np.ndarray:
        return self.kappa2 * self.kappa2

    @cached_property
    def stacked(self) -> np.ndarray:
        """(N, 6, 5): the kernel's gain array of every follower."""
        parts = np.broadcast_arrays(self.kappa1, self.kappa2, self.b1, self.c1, self.b2,
                                    self.c2)
        return np.ascontiguousarray(np.stack([np.asarray(p, float).reshape(-1, 5)
                                              for p in parts], axis=1))

    def options(self, backward: bool = False) -> np.ndarray:
        """The kernel's option vector."""
        return np.array([self.alpha, self.beta, self.margin, 1.0 if backward else 0.0,
                         self.hold, self.coupling_rate, 1.0 if self.hold_alpha_only else 0.0,
                         self.drift_gain])


@dataclass(frozen=True)
class ControlOutput:
    """Signals of one control evaluation, each ``(N, 5)``."""

    e1: np.ndarray  # m, rad
    e2: np.ndarray  # m/s, rad/s
    v_d: np.ndarray  # m/s, rad/s
    v_d_dot: np.ndarray  # m/s^2, rad/s^2
    e_bar: np.ndarray  # coupling term of (23)
    u_bar: np.ndarray  # nominal law (23), earth-frame acceleration (m/s^2, rad/s^2)
    violated1: np.ndarray  # bool: |e1| >= kappa1
    violated2: np.ndarray  # bool: |e2| >= kappa2
