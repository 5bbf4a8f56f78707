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
:data:`P_WIDTH`, :data:`~auv_formation.observers.kinds.P_STEP`).

Discretisations of ``gamma sgn(x~)`` (``switch``): ``sgn`` (the paper, explicit Euler: a limit
cycle of size gamma dt in d_hat), ``tanh`` (a boundary layer of width ``switch_width``), and
``implicit``: backward Euler of (11) with every rate at t_k+1 and the set-valued sign resolved
exactly (:func:`rsdaso_implicit_correct`, :func:`rsdaso_predict`; docs/choices.md), and
``implicit_zoh``: the same implicit correction after a prediction that is exact for the input
the plant holds over the step (the chain x' = v, v' = d + u with u held), which removes the
``h/2`` lag of ``v_hat`` and the chatter of ``implicit`` at small steps (docs/choices.md). With
either the state handed from the advance to the output is the one-step *prediction*
``(x_bar, v_bar, d_bar)``; the output corrects it with the new measurement.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from auv_formation.observers.exponents import exponents
from auv_formation.observers.kinds import (
    OBS_RSDASO_IMPLICIT,
    OBS_RSDASO_SGN,
    OBS_RSDASO_TANH,
    OBS_SIZE,
    P_STEP,
)
from auv_formation.sig import log_abs, sgn
from plant_sim.jit import inline_kernel, kernel

__all__ = ["IMPLICIT_MAX_ITER", "IMPLICIT_TOL", "P_ZOH", "RSDASO", "ZOH_INPUT", "ZOH_SWITCH",
           "exponents", "hurwitz_matrix", "implicit_solve", "rsdaso_implicit_correct",
           "rsdaso_predict", "rsdaso_rates"]

#: Newton iterations of :func:`implicit_solve` (it converges in <= 12 from its start point)
#: and its stopping tolerance on ``log F(y) - log(|w| - h^3 gamma)`` (-).
IMPLICIT_MAX_ITER = 60
IMPLICIT_TOL = 1e-13

#: Layout of the parameter vector: -(1 - a_bar) and b_bar - 1 (the exponents of r and q), the
#: gains (mu1, eps1, mu2, eps2, mu3, eps3), gamma, the tanh width (m).
P_RB, P_GAIN, P_GAMMA, P_WIDTH = 0, 6, 12, 13
#: Entry of the parameter vector selecting the implicit step's model of the held input: 0 the
#: backward-Euler chain (``switch = "implicit"``), 1 the exact zero-order-hold chain
#: (``switch = "implicit_zoh"``): :data:`ZOH_INPUT`, :data:`ZOH_SWITCH`.
P_ZOH = 15
#: ``implicit_zoh``: weight of ``h^2 (d_hat + u)`` in the predicted pose (the exact hold gives
#: 1/2; backward Euler 1) and of ``h^2 (phi3 + gamma s)`` in the corrected velocity (3/2 makes
#: the sliding set dead-beat for the held-input plant; backward Euler 1), both (-).
ZOH_INPUT, ZOH_SWITCH = 0.5, 1.5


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


@inline_kernel
def implicit_solve(op: np.ndarray, h: float, w: float) -> tuple[float, float]:
    """Solve the generalised equation of the implicit RSDASO step for ``e = x~_k+1``::

        F(e) + theta Sgn(e)  contains  w,    F(e) = e + h phi1(e) + h^2 phi2(e) + h^3 phi3(e),
        theta = h^3 gamma,                   phi_i(e) = mu_i sig^a_i(e) + eps_i sig^b_i(e)

    ``Sgn`` is the set-valued sign ({-1}, [-1, 1], {+1}). F is odd, continuous and strictly
    increasing (F' >= 1), so the solution is unique:

    * ``|w| <= theta``: ``e = 0`` exactly and ``s = w / theta`` in [-1, 1];
    * otherwise ``s = sgn(w)`` and ``e = sgn(w) y`` with ``F(y) = |w| - theta``, ``y > 0``,
      by Newton's method on ``G(z) = log F(e^z) - log(|w| - theta)`` (convex, increasing in
      ``z = log y``) from ``z_0 = log(|w| - theta)``, right of the root since ``F(y) >= y``:
      the iterates decrease monotonically to it.

    ``w`` (m, rad); returns ``(e, s)``.
    """
    theta = h * h * h * op[P_GAMMA]
    aw = np.abs(w)
    r = aw - theta
    if not r > 0.0:
        return 0.0, w / theta
    ra, rb = op[P_RB], op[P_RB + 1]
    h2, h3 = h * h, h * h * h
    c0, c1 = h * op[P_GAIN], h * op[P_GAIN + 1]
    c2, c3 = h2 * op[P_GAIN + 2], h2 * op[P_GAIN + 3]
    c4, c5 = h3 * op[P_GAIN + 4], h3 * op[P_GAIN + 5]
    p0, p1, p2, p3, p4, p5 = 1.0 + ra, 1.0 + rb, 1.0 + 2.0 * ra, 1.0 + 2.0 * rb, \
        1.0 + 3.0 * ra, 1.0 + 3.0 * rb
    lr = np.log(r)
    z = lr
    for _ in range(IMPLICIT_MAX_ITER):
        ez = np.exp(z)
        t0, t1 = c0 * np.exp(p0 * z), c1 * np.exp(p1 * z)
        t2, t3 = c2 * np.exp(p2 * z), c3 * np.exp(p3 * z)
        t4, t5 = c4 * np.exp(p4 * z), c5 * np.exp(p5 * z)
        f = ez + t0 + t1 + t2 + t3 + t4 + t5
        g = np.log(f) - lr
        if np.abs(g) < IMPLICIT_TOL:
            break
        df = ez + p0 * t0 + p1 * t1 + p2 * t2 + p3 * t3 + p4 * t4 + p5 * t5
        z = z - g * f / df
    sw = sgn(w)
    return sw * np.exp(z), sw


@kernel
def rsdaso_implicit_correct(op: np.ndarray, xh: np.ndarray, vh: np.ndarray, dh: np.ndarray,
                            x: np.ndarray, xt: np.ndarray, xhd: np.ndarray, drift: np.ndarray,
                            dhd: np.ndarray) -> None:
    """The implicit step's correction for one vehicle, in place: ``(xh, vh, dh)`` hold the
    prediction ``(x_bar, v_bar, d_bar)`` of :func:`rsdaso_predict` and become the estimate at
    the measured pose ``x``::

        e = x~_k+1 solves  F(e) + h^3 gamma Sgn(e)  contains  w = x - x_bar   (s selected)
        d_hat = d_bar + h (phi3(e) + gamma s)
        v_hat = v_bar + h phi2(e) + c h^2 (phi3(e) + gamma s)
        x_hat = x - e

    (every rate of (11) at t_k+1, the input at t_k), with ``c = 1`` (``implicit``) or
    ``c = ZOH_SWITCH = 3/2`` (``implicit_zoh``: on the sliding set e = 0 the errors of
    ``(v_hat, h d_hat)`` against a plant that holds its input then map by the nilpotent
    ``[[-1/2, 1/4], [-1, 1/2]]``, so two steps on it make both exact for a constant
    disturbance). The reported rates are (11) at the corrected state with the selected ``s``
    in place of sgn: ``x_hat_dot = v_hat + phi1(e)``, ``drift = d_hat + phi2(e)``,
    ``d_hat_dot = phi3(e) + gamma s``. ``h = op[P_STEP]``.
    """
    h = op[P_STEP]
    gamma = op[P_GAMMA]
    w3 = ZOH_SWITCH if op[P_ZOH] != 0.0 else 1.0
    mu1, eps1, mu2, eps2, mu3, eps3 = (op[P_GAIN], op[P_GAIN + 1], op[P_GAIN + 2],
                                       op[P_GAIN + 3], op[P_GAIN + 4], op[P_GAIN + 5])
    for j in range(5):
        e, s = implicit_solve(op, h, x[j] - xh[j])
        la = log_abs(e)
        r = np.exp(op[P_RB] * la)
        q = np.exp(op[P_RB + 1] * la)
        ea1, eb1 = e * r, e * q
        ea2, eb2 = ea1 * r, eb1 * q
        phi1 = mu1 * ea1 + eps1 * eb1
        phi2 = mu2 * ea2 + eps2 * eb2
        rate3 = mu3 * (ea2 * r) + eps3 * (eb2 * q) + gamma * s
        dh[j] = dh[j] + h * rate3
        vh[j] = vh[j] + h * phi2 + (w3 * h * h) * rate3
        xh[j] = x[j] - e
        xt[j] = e
        xhd[j] = vh[j] + phi1
        drift[j] = dh[j] + phi2
        dhd[j] = rate3


@kernel
def rsdaso_predict(op: np.ndarray, xh: np.ndarray, vh: np.ndarray, dh: np.ndarray,
                   u_eq: np.ndarray, dt: float) -> None:
    """The explicit part of the implicit step, in place (input held over [t_k, t_k+1))::

        x_bar = x_hat + h v_hat + c h^2 (d_hat + u_eq),  v_bar = v_hat + h (d_hat + u_eq),
        d_bar = d_hat                                                          (h = dt, s)

    with ``c = 1`` (``implicit``, backward Euler: ``v_hat`` ends up the mean velocity of the
    last step, ``h/2`` behind) or ``c = ZOH_INPUT = 1/2`` (``implicit_zoh``: the exact
    position gain of an input held over the step). ``op`` is the observer's parameter vector
    (:data:`P_ZOH`).
    """
    c = ZOH_INPUT if op[P_ZOH] != 0.0 else 1.0
    for j in range(5):
        a = dh[j] + u_eq[j]
        xh[j] = xh[j] + dt * vh[j] + (c * dt * dt) * a
        vh[j] = vh[j] + dt * a


@dataclass(frozen=True)
class RSDASO:
    """Gains of the rapid and stable dimension-augmented state observer, Eq. (11) (the
    observer is ``KernelObserver(RSDASO(...))``, :mod:`auv_formation.observers.base`).

    Gains are dimensionless in the paper's normalisation; ``gamma`` is the robust gain on
    ``sgn(x~)`` (m/s^3 per unit). ``switch = "sgn"`` is the paper; ``"tanh"`` replaces
    ``sgn(x~)`` with ``tanh(x~ / switch_width)`` (a smooth variant to study chatter);
    ``"implicit"`` is the backward-Euler / set-valued step and ``"implicit_zoh"`` the same
    with the exact held-input prediction (module docstring), whose step ``dt`` (s) must be the
    one the observer is advanced with.
    """

    a_bar: float = 0.8
    b_bar: float = 1.2
    mu: tuple[float, float, float] = (11.0, 26.0, 16.0)
    eps: tuple[float, float, float] = (11.0, 26.0, 16.0)
    gamma: float = 5.0
    switch: str = "sgn"
    switch_width: float = 1e-3  # m (only for switch = "tanh")
    dt: float = 0.01  # s (only for switch = "implicit" and "implicit_zoh")
    name: str = "rsdaso"

    @property
    def kind(self) -> int:
        if self.switch in ("implicit", "implicit_zoh"):
            return OBS_RSDASO_IMPLICIT
        return OBS_RSDASO_TANH if self.switch == "tanh" else OBS_RSDASO_SGN

    @cached_property
    def vector(self) -> np.ndarray:
        v = np.zeros(OBS_SIZE)
        v[P_RB:P_RB + 2] = [-(1.0 - self.a_bar), self.b_bar - 1.0]
        v[P_GAIN:P_GAIN + 6] = [self.mu[0], self.eps[0], self.mu[1], self.eps[1],
                                self.mu[2], self.eps[2]]
        v[P_GAMMA] = self.gamma
        v[P_WIDTH] = self.switch_width
        v[P_STEP] = self.dt
        v[P_ZOH] = 1.0 if self.switch == "implicit_zoh" else 0.0
        return v
