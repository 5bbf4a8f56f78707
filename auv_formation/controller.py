"""Barrier-Lyapunov fixed-time backstepping: virtual law (19), nominal law (23).

Errors (18)::

    e1 = x - x0 + P              (pose error; desired pose is x0 - P)
    e2 = v_hat - v_d             (velocity error against the virtual control)

The scheme is defined only while ``|e1| < kappa1`` and ``|e2| < kappa2`` (the full-state
constraints). A violated channel is never clipped silently: :class:`ControlOutput` carries the
violation masks, the entries used in the laws are replaced by ``(1 - margin) kappa sgn(e)`` so
that no NaN can appear, and the caller decides (stop, or continue saturated: configuration).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from auv_formation.sig import TINY

__all__ = [
    "BarrierGains",
    "ControlOutput",
    "barrier_slope",
    "barrier_sum",
    "barrier_term",
    "barrier_term_derivative",
    "nominal_control",
    "virtual_control",
]

#: Floor on |e| inside |e|^(alpha - 1) of the analytic v_d derivative (spec §3 [choice]).
E_FLOOR = 1e-6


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

    @cached_property
    def kappa1_sq(self) -> np.ndarray:
        return self.kappa1 * self.kappa1

    @cached_property
    def kappa2_sq(self) -> np.ndarray:
        return self.kappa2 * self.kappa2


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


def _inside(e: np.ndarray, kappa: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (e used in the laws, violation mask). Inside the barrier e is unchanged."""
    bad = ~(np.abs(e) < kappa)
    if not bad.any():
        return e, bad
    return np.where(bad, np.sign(e) * (1.0 - margin) * kappa, e), bad


def barrier_sum(e: np.ndarray, kappa_sq: np.ndarray, gains: tuple[np.ndarray, ...],
                ps: tuple[float, ...]) -> np.ndarray:
    """``sum_i gain_i sig^{p_i}(e) / (kappa^2 - e^2)^((p_i - 1)/2)``: the barrier terms of (19)
    and (23), evaluated with one log per base and one batched exp."""
    le = np.log(np.abs(e) + TINY)
    ld = np.log(kappa_sq - e * e)
    pe = np.array(ps).reshape(-1, 1, 1) if e.ndim == 2 else np.array(ps).reshape(-1, 1)
    powers = np.exp(pe * le + (0.5 * (1.0 - pe)) * ld)
    total = gains[0] * powers[0]
    for i in range(1, len(ps)):
        total = total + gains[i] * powers[i]
    return np.sign(e) * total


def barrier_slope(e: np.ndarray, kappa_sq: np.ndarray, gains: tuple[np.ndarray, ...],
                  ps: tuple[float, ...]) -> np.ndarray:
    """d/de of :func:`barrier_sum`: ``sum_i gain_i |e|^(p_i-1) (k^2-e^2)^(-(p_i+1)/2)
    [p_i (k^2-e^2) + (p_i-1) e^2]``, with ``|e| >= E_FLOOR`` inside ``|e|^(p-1)``."""
    D = kappa_sq - e * e
    e2 = e * e
    le = np.log(np.maximum(np.abs(e), E_FLOOR))
    ld = np.log(D)
    total = None
    for g, p in zip(gains, ps, strict=True):
        term = g * np.exp((p - 1.0) * le - (0.5 * (p + 1.0)) * ld) * (p * D + (p - 1.0) * e2)
        total = term if total is None else total + term
    return total


def barrier_term(e: np.ndarray, kappa: np.ndarray, gain: np.ndarray, p: float) -> np.ndarray:
    """``gain sig^p(e) / (kappa^2 - e^2)^((p - 1)/2)`` (the shape shared by (19) and (23))."""
    return barrier_sum(e, kappa * kappa, (gain,), (p,))


def barrier_term_derivative(
    e: np.ndarray, kappa: np.ndarray, gain: np.ndarray, p: float
) -> np.ndarray:
    """d/de of :func:`barrier_term`:
    ``gain |e|^(p-1) (k^2 - e^2)^(-(p+1)/2) [p (k^2 - e^2) + (p - 1) e^2]``, |e| floored."""
    return barrier_slope(e, kappa * kappa, (gain,), (p,))


def virtual_control(
    e1: np.ndarray, x0_dot: np.ndarray, g: BarrierGains
) -> np.ndarray:
    """Virtual velocity law (19)::

    v_d = x0_dot - b1 sig^beta(e1) / (k1^2 - e1^2)^((beta-1)/2)
                 - c1 sig^alpha(e1) / (k1^2 - e1^2)^((alpha-1)/2)
    """
    return x0_dot - barrier_sum(e1, g.kappa1_sq, (g.b1, g.c1), (g.beta, g.alpha))


def nominal_control(
    x: np.ndarray,
    x0: np.ndarray,
    x0_dot: np.ndarray,
    x0_ddot: np.ndarray,
    offset: np.ndarray,
    v_hat: np.ndarray,
    drift: np.ndarray,
    g: BarrierGains,
    v_d_prev: np.ndarray | None = None,
    dt: float | None = None,
) -> ControlOutput:
    """Errors (18), virtual law (19) and the nominal law (23)::

        e_bar = e1 (k2^2 - e2^2) / (k1^2 - e1^2)
        u_bar = -drift + v_d_dot - e_bar - b2 sig^beta(e2)/(k2^2-e2^2)^((beta-1)/2)
                                         - c2 sig^alpha(e2)/(k2^2-e2^2)^((alpha-1)/2)

    where ``drift = v_hat_dot - u_eq`` of the observer (for RSDASO:
    ``mu2 sig^a2(x~) + eps2 sig^b2(x~) + d_hat``, spec §4 and §6).

    ``v_d_dot`` is analytic by default (spec §3 [choice]): ``x0_ddot - (d v_d-terms/de1)
    (v_hat - x0_dot)``. Given ``dt`` it is the backward difference ``(v_d - v_d_prev) / dt``
    instead (``x0_ddot`` at the first step, where there is no ``v_d_prev``).
    """
    e1_raw = x - x0 + offset
    e1, bad1 = _inside(e1_raw, g.kappa1, g.margin)
    v_d = virtual_control(e1, x0_dot, g)
    e2_raw = v_hat - v_d
    e2, bad2 = _inside(e2_raw, g.kappa2, g.margin)
    if dt is None:
        slope = barrier_slope(e1, g.kappa1_sq, (g.b1, g.c1), (g.beta, g.alpha))
        v_d_dot = x0_ddot - slope * (v_hat - x0_dot)
    elif v_d_prev is None:
        v_d_dot = np.broadcast_to(x0_ddot, v_d.shape).copy()
    else:
        v_d_dot = (v_d - v_d_prev) / dt
    e_bar = e1 * (g.kappa2_sq - e2 * e2) / (g.kappa1_sq - e1 * e1)
    u_bar = v_d_dot - drift - e_bar - barrier_sum(e2, g.kappa2_sq, (g.b2, g.c2),
                                                  (g.beta, g.alpha))
    return ControlOutput(
        e1=e1_raw, e2=e2_raw, v_d=v_d, v_d_dot=v_d_dot, e_bar=e_bar, u_bar=u_bar,
        violated1=bad1, violated2=bad2,
    )
