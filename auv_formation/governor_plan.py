"""The saturation-aware law's plan: the reference governor's duration and peak per channel,
the packed arrays the kernels read, and the feasibility check of an initial state against
the thrust (docs/choices.md, "Thrusters"). Plain Python, run once per scenario; the kernel
that evaluates the governed reference at every step is :mod:`auv_formation.governor`.

The paper's law (19), (23) asks for an input proportional to how far the initial state is
from the formation, whatever the vehicle can give (kilonewtons at t = 0). The governor lets
the law track the shifted reference ``x_r = x_0 - P + d(t)`` instead, with, per channel j,
the quintic ::

    d(t) = d0 p0(s) + v0 T p1(s),   s = t / T in [0, 1],   d = 0 for t >= T
    p0(s) = 1 - 10 s^3 + 15 s^4 - 6 s^5,   p1(s) = s - 6 s^3 + 8 s^4 - 3 s^5

with ``d0 = e1(0)`` and ``v0 = v_hat(0) - x0_dot(0) = -x0_dot(0)`` (v_hat(0) = 0), so the
law's own errors start at ``e1'(0) = 0`` and ``e2'(0) = 0``, and d, d_dot, d_ddot are
continuous (zero at both ends but for d(0), d_dot(0)). The duration ``T_j`` is the shortest
with ``max |d_ddot| <= a_j``, the acceleration the governor may ask of channel j:
``budget`` times the layout's guaranteed wrench box (every wrench inside it is given
exactly), divided by the inertia, the three linear channels sharing it so that any rotation
of the earth-frame demand stays inside the box. The true error is ``e1 = e1' + d``; the law's
bound on e1' is ``kappa1 - D`` with ``D = max_t |d(t)|`` while the governor runs (kappa1
after), so ``|e1| < kappa1`` whenever the law keeps ``|e1'| < kappa1 - D``.

Feasibility (:func:`check_feasible`): a follower whose ``D_j`` leaves less than
``thrusters.room`` of kappa1 (:data:`GOVERNOR_ROOM` by default) is refused at load, and so is
(with either law) one whose smallest reachable peak error with the whole box,
``|e1(0)| + max(0, w sgn e1(0))^2 / (2 a_max)`` with ``w = -x0_dot(0)``, reaches kappa1.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from plant_sim.thruster_layout import (
    A_GOV_D0,
    A_GOV_K,
    A_GOV_T,
    A_GOV_V0,
    A_INFO,
    I_LAW,
    LAW_CLIP,
    LAW_GOVERNOR,
    Layout,
)

__all__ = ["GOVERNOR_ROOM", "InfeasibleError", "admissible_thrust", "channel_budget",
           "check_feasible", "durations", "follower_arrays", "governed_bound",
           "governed_channel", "peak", "peak_acceleration", "profile", "reachable_peak",
           "shortest_duration"]

#: The default of ``thrusters.room``: the governor must leave at least this share of kappa1
#: to the law's own error (-).
GOVERNOR_ROOM = 0.05

_DOF = ("x", "y", "z", "theta", "psi")
_UNIT = ("m", "m", "m", "rad", "rad")


def profile(d0: float, v0: float, T: float, t: np.ndarray | float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """d, d_dot, d_ddot of the quintic at times t (s)."""
    t = np.asarray(t, dtype=float)
    if T <= 0.0:
        z = np.zeros_like(t)
        return z, z, z
    s = np.clip(t / T, 0.0, 1.0)
    on = t < T
    p0 = 1 - 10 * s**3 + 15 * s**4 - 6 * s**5
    p1 = s - 6 * s**3 + 8 * s**4 - 3 * s**5
    q0 = -30 * s**2 + 60 * s**3 - 30 * s**4
    q1 = 1 - 18 * s**2 + 32 * s**3 - 15 * s**4
    r0 = -60 * s + 180 * s**2 - 120 * s**3
    r1 = -36 * s + 96 * s**2 - 60 * s**3
    d = np.where(on, d0 * p0 + v0 * T * p1, 0.0)
    dd = np.where(on, d0 * q0 / T + v0 * q1, 0.0)
    ddd = np.where(on, d0 * r0 / T**2 + v0 * r1 / T, 0.0)
    return d, dd, ddd


def governed_channel(act: np.ndarray, j: int) -> tuple[float, float, float, float] | None:
    """``(d0, v0, T, kappa1 - D)`` of channel j of a follower's packed thruster array when its
    governor has something to govern there (T > 0), else None (no thrusters, the clip law)."""
    if act.shape[0] == 0 or act[A_INFO, I_LAW] != LAW_GOVERNOR or not act[A_GOV_T, j] > 0.0:
        return None
    return (float(act[A_GOV_D0, j]), float(act[A_GOV_V0, j]), float(act[A_GOV_T, j]),
            float(act[A_GOV_K, j]))


def governed_bound(act: np.ndarray, j: int, t: float) -> tuple[float, float] | None:
    """``(d(t), kappa1 - D)`` of channel j of a follower's packed thruster array at time t (s)
    while its governor runs, else None: the law then keeps ``|e1 - d| < kappa1 - D`` (the
    module docstring), the bound a stopped run names when that, not kappa1, was left."""
    plan = governed_channel(act, j)
    if plan is None or not t < plan[2]:
        return None
    d0, v0, T, bound = plan
    d, _, _ = profile(d0, v0, T, t)
    return float(d), bound


def peak_acceleration(d0: float, v0: float, T: float) -> float:
    """max_t |d_ddot(t)| (m/s^2, rad/s^2), exact: d_ddot = g(s) / T^2 with the cubic
    g(s) = d0 r0(s) + v0 T r1(s), zero at s = 0 and s = 1, so its largest |g| on [0, 1] is at
    a root of the quadratic g'(s) (closed form; no sampling, which would miss the peak
    between samples and let the governor ask for more than its share)."""
    c = v0 * T
    k = max(abs(d0), abs(c))  # g is linear in (d0, c): work on the unit scale
    if T <= 0.0 or k == 0.0:
        return 0.0
    d0, c = d0 / k, c / k
    a1 = -60.0 * d0 - 36.0 * c  # g(s) = a1 s + a2 s^2 + a3 s^3
    a2 = 180.0 * d0 + 96.0 * c
    a3 = -120.0 * d0 - 60.0 * c
    A, B, C = 3.0 * a3, 2.0 * a2, a1  # g'(s) = A s^2 + B s + C
    roots: list[float] = []
    if A == 0.0:
        if B != 0.0:
            roots.append(-C / B)
    else:
        disc = B * B - 4.0 * A * C
        if disc >= 0.0:
            q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
            roots += [q / A, C / q] if q != 0.0 else [0.0]
    best = 0.0
    for r in roots:
        if 0.0 <= r <= 1.0:
            best = max(best, abs(r * (a1 + r * (a2 + r * a3))))
    return k * best / (T * T)


def shortest_duration(d0: float, v0: float, a: float) -> float:
    """The shortest T (s) with max |d_ddot| <= a (0 when there is nothing to govern)."""
    if d0 == 0.0 and v0 == 0.0:
        return 0.0
    lo, hi = 1e-6, 1.0
    while peak_acceleration(d0, v0, hi) > a:
        hi *= 2.0
        if hi > 1e7:
            return math.inf
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        if peak_acceleration(d0, v0, mid) > a:
            lo = mid
        else:
            hi = mid
    return hi


def peak(d0: float, v0: float, T: float) -> float:
    """D = max_t |d(t)| (m, rad), exact: besides s = 0 (|d0|) and s = 1 (0), the extrema of
    d are at the real roots in [0, 1] of the quartic T d_dot = d0 q0(s) + v0 T q1(s)."""
    c = v0 * T
    k = max(abs(d0), abs(c))  # d is linear in (d0, c): work on the unit scale
    if T <= 0.0 or k == 0.0:
        return abs(d0)
    d0, c = d0 / k, c / k
    quartic = [-30.0 * d0 - 15.0 * c, 60.0 * d0 + 32.0 * c, -30.0 * d0 - 18.0 * c, 0.0, c]
    best = abs(d0)
    if any(quartic):
        for r in np.roots(quartic):
            if abs(r.imag) <= 1e-9 and -1e-12 <= r.real <= 1.0 + 1e-12:
                s = min(max(float(r.real), 0.0), 1.0)
                s3 = s * s * s
                d = d0 * (1 - 10 * s3 + 15 * s3 * s - 6 * s3 * s * s) + c * (
                    s - 6 * s3 + 8 * s3 * s - 3 * s3 * s * s)
                best = max(best, abs(d))
    return float(k * best)


def channel_budget(layout: Layout, mass: np.ndarray, share: float) -> np.ndarray:
    """(3,) what a share of the layout's guaranteed box c allows (m/s^2, rad/s^2): the norm A
    of the linear earth-frame acceleration (the linear block of R(eta)^-1 is a rotation, so
    every body component of a demand of norm A is at most A: A = share min_j c_j / m_j over
    surge, sway, heave), and the pitch and yaw accelerations (|M| = m_q |a_theta|,
    |N| = m_r cos(theta) |a_psi| <= m_r |a_psi|)."""
    from plant_sim.thrusters import inscribed_box  # the allocation's kernels, on first use

    c = inscribed_box(layout)
    a_lin = share * min(c[0] / mass[0], c[1] / mass[1], c[2] / mass[2])
    return np.array([a_lin, share * c[3] / mass[3], share * c[4] / mass[4]])


def _linear_acc(d0: np.ndarray, v0: np.ndarray, T: float) -> float:
    """The norm of the three linear channels' peak accelerations for a common T."""
    return math.sqrt(sum(peak_acceleration(float(d0[j]), float(v0[j]), T) ** 2
                         for j in range(3)))


def durations(e1: np.ndarray, v0: np.ndarray, budget: np.ndarray) -> np.ndarray:
    """(5,) the governor's duration per channel (s): one common T for x, y, z, the shortest
    whose peak accelerations have a norm <= budget[0] (so the linear demand never leaves the
    ball of radius A at any attitude), and the shortest per angle with budget[1], budget[2]."""
    T = np.zeros(5)
    if np.any(e1[:3] != 0.0) or np.any(v0[:3] != 0.0):
        lo, hi = 1e-6, 1.0
        while _linear_acc(e1, v0, hi) > budget[0]:
            hi *= 2.0
            if hi > 1e7:
                hi = math.inf
                break
        if math.isfinite(hi):
            for _ in range(80):
                mid = math.sqrt(lo * hi)
                if _linear_acc(e1, v0, mid) > budget[0]:
                    lo = mid
                else:
                    hi = mid
        T[:3] = hi
    for j, a in ((3, budget[1]), (4, budget[2])):
        T[j] = shortest_duration(float(e1[j]), float(v0[j]), float(a))
    return T


def reachable_peak(e: float, w: float, a: float) -> float:
    """The smallest peak |e1| any input with |e1_ddot| <= a reaches from e1(0) = e,
    e1_dot(0) = w (m, rad): moving away, |e| + w^2 / (2a); moving towards zero, |e| if it can
    stop before zero, else the overshoot w^2 / (2a) - |e| past it."""
    stop = w * w / (2.0 * a) if a > 0 else math.inf
    if e == 0.0 or w * e >= 0.0:
        return abs(e) + stop
    return max(abs(e), stop - abs(e))


def _initial(cfg: Any) -> tuple[np.ndarray, np.ndarray]:
    """(N, 5) e1(0) and (5,) v0 = -x0_dot(0)."""
    from auv_formation.leader import leader_from_config

    with np.errstate(all="ignore"):
        ref = leader_from_config(cfg.leader)(0.0)
    e1 = np.array([f.initial_error for f in cfg.followers], dtype=float)
    return e1, -np.asarray(ref.x0_dot, dtype=float)


class InfeasibleError(ValueError):
    """A follower's initial state the thrusters cannot keep inside its bounds: the key, its
    value and the rule (the configuration turns it into its one-line ``ConfigError``)."""

    def __init__(self, key: str, value: float, rule: str) -> None:
        super().__init__(f"{key} = {value!r}: {rule}")
        self.key, self.value, self.rule = key, value, rule


def check_feasible(cfg: Any, layouts: list[Layout]) -> None:
    """Refuse (one :class:`InfeasibleError`) a follower whose initial state cannot be brought
    inside its bounds with the thrust its layout (``layouts``, one per follower) has (module
    docstring)."""
    e1, v0 = _initial(cfg)
    mass = cfg.model.mass_diag
    tc = cfg.thrusters
    # the physical rule for every follower first: a state no input can keep inside is named
    # before one the governor cannot
    for i, (f, lay) in enumerate(zip(cfg.followers, layouts, strict=True)):
        k1 = np.broadcast_to(np.asarray(f.kappa1, dtype=float), (5,))
        full = channel_budget(lay, mass, 1.0)
        a_max = np.array([full[0], full[0], full[0], full[1], full[2]])
        lim = float(lay.limit.max())
        for j in range(5):
            key = f"followers[{i}].initial_error[{j}]"
            e = float(e1[i, j])
            reach = reachable_peak(e, float(v0[j]), float(a_max[j]))
            if reach >= k1[j]:
                raise InfeasibleError(key, e, f"follower {f.name} cannot be kept inside kappa1 = "
                                  f"{k1[j]:g} {_UNIT[j]} in {_DOF[j]} with the thrust of layout "
                                  f"{lay.name} (thrust limit {lim:g} N per thruster, "
                                  f"{a_max[j]:.3g} {_UNIT[j]}/s^2 guaranteed): the smallest "
                                  f"reachable peak error is {reach:.4g} {_UNIT[j]}")
    if tc.law != "governor":
        return
    for i, (f, lay) in enumerate(zip(cfg.followers, layouts, strict=True)):
        k1 = np.broadcast_to(np.asarray(f.kappa1, dtype=float), (5,))
        lim = float(lay.limit.max())
        peaks = _governor_peaks(e1[i], v0, lay, mass, tc.budget)
        for j in range(5):
            e = float(e1[i, j])
            D = float(peaks[j])
            if not D <= (1.0 - tc.room) * k1[j]:
                need = _budget_needed(e1[i], v0, lay, mass, k1, tc.budget, tc.room)
                hint = (f"thrusters.budget >= {need:.2f} would admit it (less thrust left for "
                        "the disturbance and the feedback)" if need is not None else
                        f"no thrusters.budget up to {MAX_BUDGET:g} admits it")
                raise InfeasibleError(f"followers[{i}].initial_error[{j}]", e,
                                  f"follower {f.name}: the reference governor's peak error "
                                  f"{D:.4g} {_UNIT[j]} in {_DOF[j]} leaves less than "
                                  f"{tc.room:.0%} of kappa1 = {k1[j]:g} (thrusters.room) with "
                                  f"the thrust of layout {lay.name} (thrust limit {lim:g} N per "
                                  f"thruster, budget {tc.budget:g} of it); {hint}; "
                                  "thrusters.law: clip "
                                  "runs it without the governor's guarantee (the whole thrust "
                                  "can keep it inside)")


#: The largest governor budget a refusal suggests (-).
MAX_BUDGET = 0.9


def _governor_peaks(e1: np.ndarray, v0: np.ndarray, lay: Layout, mass: np.ndarray,
                    share: float) -> np.ndarray:
    """(5,) the governor's peak offset D_j with budget ``share`` (m, rad)."""
    T = durations(e1, v0, channel_budget(lay, mass, share))
    return np.array([peak(float(e1[j]), float(v0[j]), float(T[j])) for j in range(5)])


def _budget_needed(e1: np.ndarray, v0: np.ndarray, lay: Layout, mass: np.ndarray,
                   k1: np.ndarray, share: float, room: float) -> float | None:
    """The smallest budget in (share, MAX_BUDGET] whose peaks leave the room (share of k1)
    in every channel (bisection, to 0.01; the peaks shrink as the budget grows), or None."""
    def fits(b: float) -> bool:
        return bool(np.all(_governor_peaks(e1, v0, lay, mass, b) <= (1.0 - room) * k1))

    if not fits(MAX_BUDGET):
        return None
    lo, hi = share, MAX_BUDGET
    while hi - lo > 0.005:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if fits(mid) else (mid, hi)
    return math.ceil(hi * 100) / 100


def admissible_thrust(cfg: Any, i: int, lay: Layout, e1: np.ndarray) -> np.ndarray:
    """(5,) bool: which channels of follower ``i``'s initial error ``e1`` the thrust of its
    layout ``lay`` admits
    (every channel without thrusters): the physical bound of :func:`check_feasible` and the
    governor's room, whatever ``thrusters.law`` (so a study of either law draws the same
    states). The linear channels share the governor's duration: a channel is flagged when its
    own peak leaves too little room."""
    ok = np.ones(5, dtype=bool)
    if not cfg.thrusters.enabled:
        return ok
    _, v0 = _initial(cfg)
    mass = cfg.model.mass_diag
    k1 = np.broadcast_to(np.asarray(cfg.followers[i].kappa1, dtype=float), (5,))
    full = channel_budget(lay, mass, 1.0)
    a_max = np.array([full[0], full[0], full[0], full[1], full[2]])
    T = durations(np.asarray(e1, dtype=float), v0, channel_budget(lay, mass,
                                                                  cfg.thrusters.budget))
    for j in range(5):
        e = float(e1[j])
        ok[j] = (reachable_peak(e, float(v0[j]), float(a_max[j])) < k1[j]
                 and peak(e, float(v0[j]), float(T[j])) <= (1.0 - cfg.thrusters.room) * k1[j])
    return ok


def follower_arrays(cfg: Any, layouts: list[Layout],
                    eta_errors: np.ndarray | None = None) -> np.ndarray | None:
    """(N, A_ROWS, C) the packed layout (``layouts``, one per follower) and governor of every
    follower (None without thrusters). ``eta_errors`` (N, 5) overrides the configured initial
    errors."""
    tc = cfg.thrusters
    if not tc.enabled:
        return None
    from plant_sim.thrusters import pack  # the allocation's kernels, on first use

    e1, v0 = _initial(cfg)
    if eta_errors is not None:
        e1 = np.asarray(eta_errors, dtype=float)
    mass = cfg.model.mass_diag
    law = LAW_GOVERNOR if tc.law == "governor" else LAW_CLIP
    lays = layouts
    C = max(max(lay.n for lay in lays), 5)
    out = []
    for i, (f, lay) in enumerate(zip(cfg.followers, lays, strict=True)):
        a = pack(lay, law=law)
        if a.shape[1] < C:
            a = np.pad(a, ((0, 0), (0, C - a.shape[1])))
        if law == LAW_GOVERNOR:
            k1 = np.broadcast_to(np.asarray(f.kappa1, dtype=float), (5,))
            Ts = durations(e1[i], v0, channel_budget(lay, mass, tc.budget))
            for j in range(5):
                T = float(Ts[j])
                a[A_GOV_D0, j] = e1[i, j]
                a[A_GOV_V0, j] = v0[j]
                a[A_GOV_T, j] = T
                a[A_GOV_K, j] = k1[j] - peak(float(e1[i, j]), float(v0[j]), T)
        out.append(a)
    return np.ascontiguousarray(np.stack(out))
