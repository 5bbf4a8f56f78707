"""RSDASO, the paper's fixed-time observer, Eq. (11).

::

    x_hat_dot = v_hat + mu1 sig^a1(x~) + eps1 sig^b1(x~)
    v_hat_dot = d_hat + u_eq + mu2 sig^a2(x~) + eps2 sig^b2(x~)
    d_hat_dot = mu3 sig^a3(x~) + eps3 sig^b3(x~) + gamma sgn(x~)

with ``x~ = x - x_hat``, ``a_i = i a_bar - (i - 1)`` and ``b_i = i b_bar - (i - 1)``.
``N1`` and ``N2`` of Theorem 1 must be Hurwitz (checked by the configuration loader).
The kernel :func:`rsdaso_rates` evaluates one vehicle. Because ``a_i = 1 - i (1 - a_bar)`` and
``b_i = 1 + i (b_bar - 1)``, every power is ``x~`` times a power of two numbers::

    sig^a_i(x~) = x~ r^i,   r = |x~|^-(1 - a_bar);     sig^b_i(x~) = x~ q^i,   q = |x~|^(b_bar - 1)

so the six signed powers of a channel cost one log and two exps (at x~ = 0, r is large but
finite, r^3 < 1e300 for the admissible a_bar > 2/3, and every term is exactly 0). Parameters are
packed by :meth:`RSDASO.vector` (layout :data:`P_RB`, :data:`P_GAIN`, :data:`P_GAMMA`,
:data:`P_WIDTH`).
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
from auv_formation.sig import log_abs, sgn
from plant_sim.jit import kernel

__all__ = ["RSDASO", "exponents", "hurwitz_matrix", "rsdaso_rates"]

#: Layout of the parameter vector: -(1 - a_bar) and b_bar - 1 (the exponents of r and q), the
#: gains (mu1, eps1, mu2, eps2, mu3, eps3), gamma, the tanh width (m).
P_RB, P_GAIN, P_GAMMA, P_WIDTH = 0, 6, 12, 13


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
    mu1, eps1, mu2, eps2, mu3, eps3 = (op[P_GAIN], op[P_GAIN + 1], op[P_GAIN + 2],
                                       op[P_GAIN + 3], op[P_GAIN + 4], op[P_GAIN + 5])
    for j in range(5):
        e = x[j] - xh[j]
        xt[j] = e
        la = log_abs(e)
        r = np.exp(op[P_RB] * la)  # |x~|^-(1 - a_bar)
        q = np.exp(op[P_RB + 1] * la)  # |x~|^(b_bar - 1)
        ea1 = e * r  # sig^a1(x~)
        eb1 = e * q  # sig^b1(x~)
        ea2 = ea1 * r
        eb2 = eb1 * q
        robust = np.tanh(e / op[P_WIDTH]) if smooth else sgn(e)
        xhd[j] = vh[j] + mu1 * ea1 + eps1 * eb1
        drift[j] = dh[j] + mu2 * ea2 + eps2 * eb2
        dhd[j] = mu3 * (ea2 * r) + eps3 * (eb2 * q) + gamma * robust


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
        v = np.zeros(OBS_SIZE)
        v[P_RB:P_RB + 2] = [-(1.0 - self.a_bar), self.b_bar - 1.0]
        v[P_GAIN:P_GAIN + 6] = [self.mu[0], self.eps[0], self.mu[1], self.eps[1],
                                self.mu[2], self.eps[2]]
        v[P_GAMMA] = self.gamma
        v[P_WIDTH] = self.switch_width
        return v
