"""RSDASO, the paper's fixed-time observer, Eq. (11).

::

    x_hat_dot = v_hat + mu1 sig^a1(x~) + eps1 sig^b1(x~)
    v_hat_dot = d_hat + u_eq + mu2 sig^a2(x~) + eps2 sig^b2(x~)
    d_hat_dot = mu3 sig^a3(x~) + eps3 sig^b3(x~) + gamma sgn(x~)

with ``x~ = x - x_hat``, ``a_i = i a_bar - (i - 1)`` and ``b_i = i b_bar - (i - 1)``.
``N1`` and ``N2`` of Theorem 1 must be Hurwitz (checked by the configuration loader).
The kernel :func:`rsdaso_rates` evaluates one vehicle; parameters are packed by
:meth:`RSDASO.vector` (layout :data:`P_EXP`, :data:`P_GAIN`, :data:`P_GAMMA`, :data:`P_WIDTH`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from auv_formation.observers.base import (
    OBS_RSDASO_SGN,
    OBS_RSDASO_TANH,
    OBS_SIZE,
    KernelObserver,
)
from auv_formation.sig import log_abs, sgn, sig_from_log
from plant_sim.jit import kernel

__all__ = ["RSDASO", "exponents", "hurwitz_matrix", "rsdaso_rates"]

#: Layout of the parameter vector: exponents (a1, b1, a2, b2, a3, b3), their gains
#: (mu1, eps1, mu2, eps2, mu3, eps3), gamma, the tanh width (m).
P_EXP, P_GAIN, P_GAMMA, P_WIDTH = 0, 6, 12, 13


def exponents(a_bar: float, b_bar: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``a_i = i a_bar - (i-1)``, ``b_i = i b_bar - (i-1)`` for i = 1, 2, 3 (Eq. (11))."""
    a = tuple(i * a_bar - (i - 1) for i in (1, 2, 3))
    b = tuple(i * b_bar - (i - 1) for i in (1, 2, 3))
    return a, b


def hurwitz_matrix(g1: float, g2: float, g3: float) -> np.ndarray:
    """``N = [[-g1, 1, 0], [-g2, 0, 1], [-g3, 0, 0]]`` (Theorem 1's N1 / N2)."""
    return np.array([[-g1, 1.0, 0.0], [-g2, 0.0, 1.0], [-g3, 0.0, 0.0]])


@kernel
def rsdaso_rates(op: np.ndarray, smooth: bool, xh: np.ndarray, vh: np.ndarray,
                 dh: np.ndarray, x: np.ndarray, xt: np.ndarray, xhd: np.ndarray,
                 drift: np.ndarray, dhd: np.ndarray) -> None:
    """Eq. (11) for one vehicle at the measured pose ``x``: ``xt = x - x_hat``, the rates
    ``x_hat_dot`` and ``d_hat_dot``, and ``drift = v_hat_dot - u_eq``. ``smooth`` replaces
    ``sgn(x~)`` with ``tanh(x~ / width)``."""
    gamma = op[P_GAMMA]
    for j in range(5):
        e = x[j] - xh[j]
        xt[j] = e
        la = log_abs(e)
        s = sgn(e)
        t0 = op[P_GAIN] * sig_from_log(la, s, op[P_EXP])
        t1 = op[P_GAIN + 1] * sig_from_log(la, s, op[P_EXP + 1])
        t2 = op[P_GAIN + 2] * sig_from_log(la, s, op[P_EXP + 2])
        t3 = op[P_GAIN + 3] * sig_from_log(la, s, op[P_EXP + 3])
        t4 = op[P_GAIN + 4] * sig_from_log(la, s, op[P_EXP + 4])
        t5 = op[P_GAIN + 5] * sig_from_log(la, s, op[P_EXP + 5])
        robust = np.tanh(e / op[P_WIDTH]) if smooth else s
        xhd[j] = vh[j] + t0 + t1
        drift[j] = dh[j] + t2 + t3
        dhd[j] = t4 + t5 + gamma * robust


@dataclass(frozen=True)
class RSDASO(KernelObserver):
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

    @property
    def kind(self) -> int:
        return OBS_RSDASO_TANH if self.switch == "tanh" else OBS_RSDASO_SGN

    @cached_property
    def vector(self) -> np.ndarray:
        a, b = exponents(self.a_bar, self.b_bar)
        v = np.zeros(OBS_SIZE)
        v[P_EXP:P_EXP + 6] = [a[0], b[0], a[1], b[1], a[2], b[2]]
        v[P_GAIN:P_GAIN + 6] = [self.mu[0], self.eps[0], self.mu[1], self.eps[1],
                                self.mu[2], self.eps[2]]
        v[P_GAMMA] = self.gamma
        v[P_WIDTH] = self.switch_width
        return v
