"""Triggers on what one message carries (beyond the paper): the whole body wrench.

The paper's rule (20)-(22) decides per channel and sends a robustified candidate ``varpi``.
The rules here decide once per follower and step, and on an event send the nominal law (23)
itself on all five channels (``tau = M R(eta_k)^-1 u_bar_k``), so right after an event the
applied input equals ``u_bar``. With the applied input ``u_a(t) = R(eta(t)) M^-1 tau_k`` (it
drifts with attitude) the *mismatch* is ``m = u_a - u_bar`` (m/s^2, rad/s^2), ``m(t_k) = 0``.

Tolerances come from the laws (:func:`law_tolerances`), from one number per channel, the
tracking error ``eps1`` (m, rad) the trigger may cost (``trigger.tolerance``)::

    tol_v = phi1(eps1)   the velocity correction law (19) makes at e1 = eps1          (m/s)
    tol_u = phi2(tol_v)  the acceleration correction law (23) makes at e2 = tol_v     (m/s^2)

with ``phi1``, ``phi2`` the barrier terms of (19) and (23). With ``||m||_S = max_j |m_j| /
tol_u,j`` and the step h (s), the rules (docs/choices.md, with the arguments against Zeno):

* ``vector``: fire when ``||m_k||_S >= 1``.
* ``integral``: ``I`` is the velocity the held input has added since the last event; fire
  when ``max_j |I_k + h m_k|_j / tol_v,j >= 1``, then ``I = 0``, else ``I <- I_k + h m_k``.
* ``dynamic`` (Girard, IEEE TAC 2015): ``eta' = -lam eta + q``, ``q = 1 - ||m||_S``; fire when
  ``eta + theta q < 0``; ``eta_k+1 = a eta_k + b q_k`` (``a = exp(-lam h)``,
  ``b = (1 - a)/lam``, ``q_k = 1`` on a step that fired).
* ``lyapunov``: fire when the held input's share of the barrier-Lyapunov derivative,
  ``sum_j e2_j m_j / (k2_j^2 - e2_j^2)``, reaches ``sigma D + eps_V`` (``D`` the decrease the
  nominal law makes, ``eps_V`` the decrease at the tolerated error).

``trigger.cap = c > 0``: every rule also fires when ``||m||_S >= c`` (:func:`cap_rule`), so
that ``|m_j| <= c tol_u,j`` between events (the bound the barrier argument of docs/choices.md
needs; the integral rule alone bounds only the integral of m).

``trigger.dwell_steps = d``: an event is allowed only when more than d steps have passed since
the last (every inter-event time >= (d + 1) h).

Each rule is a small kernel here (:func:`vector_rule`, :func:`integral_rule`,
:func:`dynamic_rule`, :func:`lyapunov_rule`, the cap :func:`cap_rule` every rule adds, and
for the rules with memory the update after the decision); what they share is here too
(:func:`message_start`, :func:`mismatch_norm`, :func:`message_finish`).
:func:`~auv_formation.triggers.dispatch.message_row` puts them together for one follower,
choosing the rule by its code; the memory is the follower's trigger state (``I`` in ``TS_INT``
.. +4, ``eta`` in ``TS_ETA``, the steps since the last event in ``TS_AGE``;
:mod:`auv_formation.triggers.layout`). docs/extending.md adds a rule.
"""

from __future__ import annotations

import numpy as np

from auv_formation.barrier import inside, pair_sum
from auv_formation.controller import (
    G_B1,
    G_B2,
    G_C1,
    G_C2,
    G_KAPPA1,
    G_KAPPA2,
    L_E1,
    L_E2,
    O_ALPHA,
    O_BETA,
    O_MARGIN,
    barrier_sum,
)
from auv_formation.triggers.layout import (
    TC_GATE,
    TC_OPT,
    TC_RULE,
    TC_TOL_U,
    TC_TOL_V,
    TG_A,
    TG_B,
    TG_CAP,
    TG_DWELL,
    TO_RESEND,
    TR_EPS_V,
    TR_ETA0,
    TR_LAM,
    TR_SIGMA,
    TR_THETA,
    TS_AGE,
    TS_ETA,
    TS_INT,
    TS_RESEND,
    gate_rows,
)
from plant_sim.jit import inline_kernel

__all__ = ["cap_rule", "dynamic_after", "dynamic_rule", "integral_after", "integral_rule",
           "law_tolerances", "lyapunov_floor", "lyapunov_rule", "message_constants",
           "message_finish", "message_start", "mismatch_norm", "resend_after", "resend_due",
           "vector_rule"]


# ----------------------------------------------------------------------------- shared


@inline_kernel
def message_start(tc: np.ndarray, tstate: np.ndarray, first: bool) -> bool:
    """Whether the dwell gate allows an event now (more than ``TG_DWELL`` steps since the
    last, or the first step); ``first`` resets the memory (I = 0, eta = eta0, age 0)."""
    if first:
        for j in range(5):
            tstate[TS_INT + j] = 0.0
        tstate[TS_ETA] = tc[TC_RULE, TR_ETA0]
        tstate[TS_AGE] = 0.0
        tstate[TS_RESEND] = 0.0
    return first or tstate[TS_AGE] > tc[TC_GATE, TG_DWELL]


@inline_kernel
def mismatch_norm(tc: np.ndarray, held: np.ndarray, u_bar: np.ndarray) -> float:
    """``||m||_S = max_j |held_j - u_bar_j| / tol_u,j`` (-)."""
    norm = 0.0
    for j in range(5):
        norm = max(norm, np.abs(held[j] - u_bar[j]) / tc[TC_TOL_U, j])
    return norm


@inline_kernel
def message_finish(tstate: np.ndarray, fire: bool, held: np.ndarray, u_bar: np.ndarray,
                   new_held: np.ndarray, fired: np.ndarray, varpi: np.ndarray,
                   relative: np.ndarray) -> None:
    """After the decision: the steps since the last event, and on an event all five channels
    take ``u_bar`` (``varpi = u_bar``, no relative branch)."""
    tstate[TS_AGE] = 1.0 if fire else tstate[TS_AGE] + 1.0
    for j in range(5):
        varpi[j] = u_bar[j]
        new_held[j] = u_bar[j] if fire else held[j]
        fired[j] = fire
        relative[j] = False


@inline_kernel
def resend_due(tstate: np.ndarray) -> bool:
    """``transport.resend``: an event is due when the last event's wrench was lost and its
    age has reached ``TS_RESEND`` (``delay_steps + 1``: the step whose pose would have
    carried the plant's receipt)."""
    return tstate[TS_RESEND] > 0.0 and tstate[TS_AGE] >= tstate[TS_RESEND]


@inline_kernel
def resend_after(tc: np.ndarray, tstate: np.ndarray, lost: bool) -> None:
    """After the link took (or lost) the wrench of an event: a delivered one clears a pending
    resend, a ``lost`` one schedules one at age ``tc[TC_OPT, TO_RESEND]``."""
    tstate[TS_RESEND] = tc[TC_OPT, TO_RESEND] if lost else 0.0


# ----------------------------------------------------------------------------- rules


@inline_kernel
def cap_rule(tc: np.ndarray, norm: float) -> bool:
    """``trigger.cap``: fire when ``||m||_S >= TG_CAP`` (never when the cap is 0), so that
    ``|m_j| <= cap tol_u,j`` holds between events whatever the rule."""
    cap = tc[TC_GATE, TG_CAP]
    return cap > 0.0 and norm >= cap


@inline_kernel
def vector_rule(norm: float) -> bool:
    """``vector``: fire when ``||m||_S >= 1``."""
    return norm >= 1.0


@inline_kernel
def integral_rule(tc: np.ndarray, tstate: np.ndarray, held: np.ndarray, u_bar: np.ndarray,
                  dt: float) -> bool:
    """``integral``: ``I <- I + h m`` (m/s, rad/s); fire when ``max_j |I_j| / tol_v,j >= 1``."""
    worst = 0.0
    for j in range(5):
        pred = tstate[TS_INT + j] + dt * (held[j] - u_bar[j])
        tstate[TS_INT + j] = pred
        worst = max(worst, np.abs(pred) / tc[TC_TOL_V, j])
    return worst >= 1.0


@inline_kernel
def integral_after(tstate: np.ndarray, fire: bool) -> None:
    """``integral``: an event restarts the integral (I = 0)."""
    if fire:
        for j in range(5):
            tstate[TS_INT + j] = 0.0


@inline_kernel
def dynamic_rule(tc: np.ndarray, tstate: np.ndarray, norm: float) -> bool:
    """``dynamic``: fire when ``eta + theta q < 0``, ``q = 1 - ||m||_S``."""
    return tstate[TS_ETA] + tc[TC_RULE, TR_THETA] * (1.0 - norm) < 0.0


@inline_kernel
def dynamic_after(tc: np.ndarray, tstate: np.ndarray, fire: bool, norm: float) -> None:
    """``dynamic``: ``eta <- a eta + b q`` with ``q = 1`` on an event (``TG_A``, ``TG_B``)."""
    q = 1.0 if fire else 1.0 - norm
    tstate[TS_ETA] = tc[TC_GATE, TG_A] * tstate[TS_ETA] + tc[TC_GATE, TG_B] * q


@inline_kernel
def lyapunov_rule(tc: np.ndarray, held: np.ndarray, u_bar: np.ndarray, lout: np.ndarray,
                  gains: np.ndarray, lopts: np.ndarray) -> bool:
    """``lyapunov``: fire when ``sum_j e2_j m_j / (k2_j^2 - e2_j^2) >= sigma D + eps_V``, ``D``
    the decrease the nominal law makes (``lout``: the law's outputs, ``gains``, ``lopts``: its
    gains and options; :func:`~auv_formation.controller.law_row`)."""
    alpha, beta, margin = lopts[O_ALPHA], lopts[O_BETA], lopts[O_MARGIN]
    share = 0.0
    decrease = 0.0
    for j in range(5):
        k1sq = gains[G_KAPPA1, j] * gains[G_KAPPA1, j]
        k2sq = gains[G_KAPPA2, j] * gains[G_KAPPA2, j]
        e1, _ = inside(lout[L_E1, j], gains[G_KAPPA1, j], margin)
        e2, _ = inside(lout[L_E2, j], gains[G_KAPPA2, j], margin)
        d1 = k1sq - e1 * e1
        d2 = k2sq - e2 * e2
        phi1 = pair_sum(e1, k1sq, gains[G_B1, j], beta, gains[G_C1, j], alpha)
        phi2 = pair_sum(e2, k2sq, gains[G_B2, j], beta, gains[G_C2, j], alpha)
        decrease += e1 * phi1 / d1 + e2 * phi2 / d2
        share += e2 * (held[j] - u_bar[j]) / d2
    return share >= tc[TC_RULE, TR_SIGMA] * decrease + tc[TC_RULE, TR_EPS_V]


# ----------------------------------------------------------------------------- constants


def law_tolerances(eps1: np.ndarray, kappa1: np.ndarray, kappa2: np.ndarray,
                   b1: np.ndarray, c1: np.ndarray, b2: np.ndarray, c2: np.ndarray,
                   alpha: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
    """``(tol_v, tol_u)`` (m/s, m/s^2 per channel) from the error tolerance ``eps1`` (m, rad)
    via the barrier terms of the virtual law (19) and the nominal law (23) (module
    docstring). Arrays broadcast to (N, 5)."""
    tol_v = barrier_sum(eps1, kappa1 * kappa1, (b1, c1), (beta, alpha))
    if np.any(tol_v >= kappa2):
        raise ValueError("trigger tolerance gives a velocity tolerance >= kappa2")
    tol_u = barrier_sum(tol_v, kappa2 * kappa2, (b2, c2), (beta, alpha))
    return tol_v, tol_u


def lyapunov_floor(eps1: np.ndarray, tol_v: np.ndarray, tol_u: np.ndarray,
                   kappa1: np.ndarray, kappa2: np.ndarray) -> np.ndarray:
    """``eps_V = sum_j [eps1 tol_v / (k1^2 - eps1^2) + tol_v tol_u / (k2^2 - tol_v^2)]`` (1/s),
    (N,): the decrease the laws make at ``e1 = eps1``, ``e2 = tol_v``."""
    return np.sum(eps1 * tol_v / (kappa1 * kappa1 - eps1 * eps1)
                  + tol_v * tol_u / (kappa2 * kappa2 - tol_v * tol_v), axis=-1)


def message_constants(eps1: np.ndarray, kappa1: np.ndarray, kappa2: np.ndarray,
                      b1: np.ndarray, c1: np.ndarray, b2: np.ndarray, c2: np.ndarray,
                      alpha: float, beta: float, sigma: float, lam: float, theta: float,
                      eta0: float, dwell_steps: int, dt: float, filt: float = 0.0,
                      cap: float = 0.0
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's rows TC_TOL_U, TC_TOL_V, TC_RULE, TC_GATE, each (N, 5), computed once per
    scenario: the law tolerances, (sigma, lam (1/s), theta (s), eta0, eps_V (1/s)) and
    (dwell_steps, a = exp(-lam dt), b = (1 - a)/lam (s), the filter's gain ``filt``, the
    mismatch cap ``cap`` (-, 0: off))."""
    tol_v, tol_u = law_tolerances(eps1, kappa1, kappa2, b1, c1, b2, c2, alpha, beta)
    n = tol_v.shape[0]
    eps_v = lyapunov_floor(eps1, tol_v, tol_u, kappa1, kappa2)
    rule = np.zeros((n, 5))
    rule[:, TR_SIGMA], rule[:, TR_LAM], rule[:, TR_THETA] = sigma, lam, theta
    rule[:, TR_ETA0], rule[:, TR_EPS_V] = eta0, eps_v
    a = float(np.exp(-lam * dt))
    gate = gate_rows(n, float(dwell_steps), a, -np.expm1(-lam * dt) / lam, filt, cap)
    return tol_u, tol_v, rule, gate
