"""Thrusters: the layout, the allocation of a body wrench to thruster commands, and what the
thrusters give the plant (docs/choices.md, "Thrusters").

One file: the allocation kernels (``allocate``, ``_solve_spd``, ``_polish``,
``_face_optimum``, ``achieved``, ``thrusters_step``) call one another and are compiled as one
kernel module; the numba-free layout lives in :mod:`plant_sim.thruster_layout`.

A layout is a list of thrusters, each with a position ``r`` (m) and a unit direction ``d`` in
the body frame, a thrust limit ``f_max`` (N, symmetric: ``-f_max <= f <= f_max``) and a
first-order time constant (s, 0 = none). Thrust ``f`` gives the body wrench of the 5-DOF
model (surge X, sway Y, heave Z in N; pitch M, yaw N in N m)::

    tau = B f,   B[:, i] = [d_x, d_y, d_z, (r x d)_y, (r x d)_z]
                         = [d_x, d_y, d_z, r_z d_x - r_x d_z, r_x d_y - r_y d_x]

(roll is not modelled: the default layouts put every thruster where it gives no roll moment).

Allocation, :func:`allocate` (a weighted bounded least-squares problem)::

    minimise  || W (B f - tau) ||^2 + eps ||f||^2   subject to  |f_i| <= f_max,i

First the minimum-norm exact solution ``f0 = B+ tau`` (``B+`` the pseudo-inverse over the
working thrusters); when it is inside the limits it is the answer (exact: ``B f0 = tau``).
Otherwise a primal active-set method on the box-constrained quadratic programme, started from
``clip(f0)``, finds the optimum in a finite number of steps; every iterate is inside the box,
so no command ever exceeds a limit. ``W`` sets the priority when the demand is infeasible:
the weight of each DOF is its priority divided by the largest wrench the layout gives in that
DOF alone, so heave and pitch (priority 1000), then yaw (100), then sway (10), then surge (1)
are kept in that order (:data:`PRIORITY`, docs/choices.md). ``eps`` (1e-9 of the mean
diagonal) makes the programme strictly convex; a second pass without it (:func:`_polish`)
removes its bias, so a feasible demand is given exactly.

The kernels read one follower's layout from a packed ``(A_ROWS, C)`` array (:func:`pack`,
``C`` = max(thrusters, 5)); an array with no rows means no thrusters (unlimited input).
"""

from __future__ import annotations

import math

import numpy as np

from plant_sim.jit import kernel
from plant_sim.thruster_layout import (  # noqa: F401  (the kernels below and callers use them)
    A_B,
    A_FCMD,
    A_GOV_D0,
    A_GOV_K,
    A_GOV_T,
    A_GOV_V0,
    A_HI,
    A_INFO,
    A_LO,
    A_MODEL,
    A_PINV,
    A_ROWS,
    A_SCRATCH,
    A_TC,
    A_W,
    BUILTIN_LAYOUTS,
    DEFAULT_LIMIT_N,
    EPS_REL,
    I_EPS,
    I_LAW,
    I_N,
    LAW_CLIP,
    LAW_GOVERNOR,
    P_APPLIED,
    P_CMD,
    P_COUNT,
    P_LAST,
    P_PEAK,
    P_ROWS,
    P_THRUST,
    PRIORITY,
    SAT_TOL,
    Layout,
    builtin_layout,
    no_thrusters,
    plant_state,
)

__all__ = [
    "A_B",
    "A_FCMD",
    "A_GOV_D0",
    "A_GOV_K",
    "A_GOV_T",
    "A_GOV_V0",
    "A_HI",
    "A_INFO",
    "A_LO",
    "A_MODEL",
    "A_PINV",
    "A_ROWS",
    "A_TC",
    "A_W",
    "BUILTIN_LAYOUTS",
    "DEFAULT_LIMIT_N",
    "LAW_CLIP",
    "LAW_GOVERNOR",
    "PRIORITY",
    "P_APPLIED",
    "P_CMD",
    "P_COUNT",
    "P_LAST",
    "P_PEAK",
    "P_ROWS",
    "P_THRUST",
    "Layout",
    "achieved",
    "allocate",
    "builtin_layout",
    "dof_max",
    "inscribed_box",
    "lagged",
    "no_achieved",
    "no_lagged",
    "no_thrusters",
    "no_thrusters_step",
    "pack",
    "plant_state",
    "thruster_wrench",
    "thrusters_step",
]


def dof_max(layout: Layout) -> np.ndarray:
    """(5,) the largest wrench in each DOF alone (N, N m): max tau_j subject to
    |f| <= f_max and every other DOF zero, by a small linear programme (bounded by the
    sum |B[j]| f_max)."""
    return np.array([_dof_max(layout.matrix(), layout.limit, j) for j in range(5)])


def _dof_max(B: np.ndarray, limit: np.ndarray, j: int) -> float:
    """max t subject to B f = t e_j, |f| <= limit: bisection on t with the allocation."""
    lo, hi = 0.0, float(np.abs(B[j]) @ limit)
    if hi == 0.0:
        return 0.0
    act = pack(Layout("probe", tuple(f"t{i}" for i in range(B.shape[1])), np.zeros((B.shape[1], 3)),
                      np.zeros((B.shape[1], 3)), limit, np.zeros(B.shape[1])), B=B,
               weights=np.ones(5))
    f = np.zeros(act.shape[1])
    tau = np.zeros(5)
    out = np.zeros(5)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        tau[:] = 0.0
        tau[j] = mid
        allocate(act, tau, f)
        thruster_wrench(act, f, out)
        if np.abs(out - tau).max() <= 1e-6 * mid:
            lo = mid
        else:
            hi = mid
    return lo


def inscribed_box(layout: Layout) -> np.ndarray:
    """(5,) c: every wrench with |tau_j| <= c_j is feasible (given exactly by ``B+ tau``
    within the limits). c = lambda tau_max with the largest lambda such that
    ``sum_j |B+[i, j]| c_j <= f_max,i`` for every working thruster i (N, N m)."""
    B = layout.matrix()
    ok = layout.working()
    pinv = np.zeros((layout.n, 5))
    pinv[ok] = np.linalg.pinv(B[:, ok])
    tmax = dof_max(layout)
    need = np.abs(pinv) @ tmax
    lam = np.min(np.where(ok & (need > 0), layout.limit / np.where(need > 0, need, 1.0),
                          np.inf))
    return lam * tmax


def pack(layout: Layout, law: int = LAW_CLIP, B: np.ndarray | None = None,
         weights: np.ndarray | None = None) -> np.ndarray:
    """The kernels' ``(A_ROWS, C)`` array of one follower's layout (governor rows zero:
    :mod:`auv_formation.governor` fills them)."""
    B = layout.matrix() if B is None else B
    n = B.shape[1]
    C = max(n, 5)
    a = np.zeros((A_ROWS, C))
    a[A_B:A_B + 5, :n] = B
    ok = layout.limit > 0.0
    pinv = np.zeros((n, 5))
    if ok.any():
        pinv[ok] = np.linalg.pinv(B[:, ok])
    a[A_PINV:A_PINV + 5, :n] = pinv.T
    a[A_LO, :n] = -layout.limit
    a[A_HI, :n] = layout.limit
    if weights is None:
        tmax = dof_max(layout)
        weights = np.asarray(PRIORITY) / np.where(tmax > 0, tmax, 1.0)
    a[A_W, :5] = weights
    a[A_TC, :n] = layout.time_constant
    H = B.T @ np.diag(np.asarray(weights) ** 2) @ B
    a[A_INFO, I_N] = n
    a[A_INFO, I_LAW] = law
    a[A_INFO, I_EPS] = EPS_REL * max(float(np.trace(H)) / max(n, 1), 1e-300)
    a[A_MODEL:A_MODEL + P_ROWS] = plant_state(a)
    return a


_MAX_ITER = 100  # active-set iterations of :func:`allocate`


@kernel
def lagged(act: np.ndarray) -> bool:
    """Whether any thruster of the layout has a first-order lag (time constant > 0)."""
    for i in range(int(act[A_INFO, I_N])):
        if act[A_TC, i] > 0.0:
            return True
    return False


@kernel
def thruster_wrench(act: np.ndarray, f: np.ndarray, tau: np.ndarray) -> None:
    """``tau = B f`` (N, N m)."""
    n = int(act[A_INFO, I_N])
    for j in range(5):
        s = 0.0
        for i in range(n):
            s += act[A_B + j, i] * f[i]
        tau[j] = s


@kernel
def _solve_spd(H: np.ndarray, rhs: np.ndarray, free: np.ndarray, x: np.ndarray,
               L: np.ndarray) -> None:
    """Solve ``H[F, F] x[F] = rhs[F]`` on the free set F by Cholesky (H SPD); x off F is
    untouched."""
    n = H.shape[0]
    for a in range(n):
        if not free[a]:
            continue
        for b in range(a + 1):
            if not free[b]:
                continue
            s = H[a, b]
            for c in range(b):
                if free[c]:
                    s -= L[a, c] * L[b, c]
            if a == b:
                L[a, a] = math.sqrt(max(s, 1e-300))
            else:
                L[a, b] = s / L[b, b]
    y = np.empty(n)
    for a in range(n):
        if free[a]:
            s = rhs[a]
            for c in range(a):
                if free[c]:
                    s -= L[a, c] * y[c]
            y[a] = s / L[a, a]
    for a in range(n - 1, -1, -1):
        if free[a]:
            s = y[a]
            for c in range(a + 1, n):
                if free[c]:
                    s -= L[c, a] * x[c]
            x[a] = s / L[a, a]


@kernel
def allocate(act: np.ndarray, tau: np.ndarray, f: np.ndarray) -> int:
    """Thruster commands ``f`` (N) for the body wrench ``tau`` (module docstring). Returns 0
    when the minimum-norm exact solution is inside the limits, else the number of
    active-set iterations (>= 1). Every command is inside its limits."""
    n = int(act[A_INFO, I_N])
    inside = True
    for i in range(n):
        s = 0.0
        for j in range(5):
            s += act[A_PINV + j, i] * tau[j]
        f[i] = s
        if s < act[A_LO, i] or s > act[A_HI, i]:
            inside = False
    if inside:
        return 0
    # box-constrained QP: H = B' W^2 B + eps I, g = B' W^2 tau
    eps = act[A_INFO, I_EPS]
    H = np.empty((n, n))
    g = np.empty(n)
    for a in range(n):
        for b in range(n):
            s = 0.0
            for j in range(5):
                w = act[A_W, j]
                s += act[A_B + j, a] * w * w * act[A_B + j, b]
            H[a, b] = s + (eps if a == b else 0.0)
        s = 0.0
        for j in range(5):
            w = act[A_W, j]
            s += act[A_B + j, a] * w * w * tau[j]
        g[a] = s
    state = np.zeros(n, dtype=np.int64)  # 0 free, -1 at lower, +1 at upper bound
    free = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        lo, hi = act[A_LO, i], act[A_HI, i]
        if f[i] <= lo:
            f[i] = lo
            state[i] = -1
        elif f[i] >= hi:
            f[i] = hi
            state[i] = 1
        free[i] = state[i] == 0 and hi > lo
        if hi <= lo:
            f[i] = lo
            state[i] = -1
    rhs = np.empty(n)
    x = np.empty(n)
    L = np.zeros((n, n))
    scale = 0.0
    for i in range(n):
        scale = max(scale, act[A_HI, i])
    tol = 1e-12 * max(scale, 1.0)
    it = 0
    while it < _MAX_ITER:
        it += 1
        any_free = False
        for a in range(n):
            if free[a]:
                any_free = True
                s = g[a]
                for b in range(n):
                    if not free[b]:
                        s -= H[a, b] * f[b]
                rhs[a] = s
                x[a] = f[a]
        if any_free:
            _solve_spd(H, rhs, free, x, L)
        step = 0.0
        for a in range(n):
            if free[a]:
                step = max(step, abs(x[a] - f[a]))
        if step <= tol:
            # optimal on this face: check the multipliers of the bounds held
            worst, drop = -tol, -1
            for a in range(n):
                if state[a] == 0 or act[A_HI, a] <= act[A_LO, a]:
                    continue
                gr = -g[a]
                for b in range(n):
                    gr += H[a, b] * f[b]
                lam = gr if state[a] < 0 else -gr
                if lam < worst * max(abs(g[a]), 1.0):
                    worst, drop = lam / max(abs(g[a]), 1.0), a
            if drop < 0:
                break
            state[drop] = 0
            free[drop] = True
            continue
        alpha, block, to_hi = 1.0, -1, False
        for a in range(n):
            if not free[a]:
                continue
            p = x[a] - f[a]
            if p > 0.0 and f[a] + p > act[A_HI, a]:
                t = (act[A_HI, a] - f[a]) / p
                if t < alpha:
                    alpha, block, to_hi = t, a, True
            elif p < 0.0 and f[a] + p < act[A_LO, a]:
                t = (act[A_LO, a] - f[a]) / p
                if t < alpha:
                    alpha, block, to_hi = t, a, False
        for a in range(n):
            if free[a]:
                f[a] = f[a] + alpha * (x[a] - f[a])
        if block >= 0:  # the blocking thruster stays at the bound it reached
            f[block] = act[A_HI, block] if to_hi else act[A_LO, block]
            state[block] = 1 if to_hi else -1
            free[block] = False
    _polish(act, tau, f, state, n, g, tol)
    for i in range(n):  # round-off never leaves the box
        f[i] = min(max(f[i], act[A_LO, i]), act[A_HI, i])
    return it


@kernel
def _face_optimum(act: np.ndarray, tau: np.ndarray, f: np.ndarray, free: np.ndarray,
                  n: int, g: np.ndarray) -> None:
    """``g``: ``f`` with the free thrusters at the weighted least-squares optimum without
    ``eps``, the others held where they are (at most 5 free: the normal equations; more:
    the minimum-norm exact solution)."""
    m = 0
    for i in range(n):
        g[i] = f[i]
        if free[i]:
            m += 1
    if m == 0:
        return
    r = np.empty(5)  # tau - B_A f_A
    for j in range(5):
        s = tau[j]
        for i in range(n):
            if not free[i]:
                s -= act[A_B + j, i] * f[i]
        r[j] = s
    if m <= 5:
        H = np.zeros((n, n))
        rhs = np.zeros(n)
        tr = 0.0
        for a in range(n):
            if not free[a]:
                continue
            for b in range(n):
                if not free[b]:
                    continue
                s = 0.0
                for j in range(5):
                    w = act[A_W, j]
                    s += act[A_B + j, a] * w * w * act[A_B + j, b]
                H[a, b] = s
            s = 0.0
            for j in range(5):
                w = act[A_W, j]
                s += act[A_B + j, a] * w * w * r[j]
            rhs[a] = s
            tr += H[a, a]
        for a in range(n):
            if free[a]:
                H[a, a] += 1e-15 * tr
        _solve_spd(H, rhs, free, g, np.zeros((n, n)))
    else:
        G = np.zeros((5, 5))
        for j in range(5):
            for k in range(5):
                s = 0.0
                for i in range(n):
                    if free[i]:
                        s += act[A_B + j, i] * act[A_B + k, i]
                G[j, k] = s
        y = np.zeros(5)
        _solve_spd(G, r, np.ones(5, dtype=np.bool_), y, np.zeros((5, 5)))
        for i in range(n):
            if free[i]:
                s = 0.0
                for j in range(5):
                    s += act[A_B + j, i] * y[j]
                g[i] = s


@kernel
def _polish(act: np.ndarray, tau: np.ndarray, f: np.ndarray, state: np.ndarray,
            n: int, gs: np.ndarray, tol: float) -> None:
    """Remove the regularisation's bias: a second active-set pass, on the problem without
    ``eps``, warm-started from the regularised optimum and its bounds held.

    ``eps`` is relative to the mean weighted diagonal, so in a weakly weighted DOF (surge,
    priority 1) its bias can reach 1e-4 of the demand and hold a thruster at a bound the
    exact answer does not need; the first pass's face can then be wrong. Each step moves
    toward the face's optimum :func:`_face_optimum` and stops at the first bound it meets
    (so the objective never rises and no command leaves its limits); on the face's optimum
    a held bound whose multiplier, from the gradient without ``eps``, has the wrong sign is
    released. A feasible demand is therefore given exactly. ``gs`` (``B' W^2 tau``, the
    multipliers' scale) and ``tol`` are :func:`allocate`'s."""
    free = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        free[i] = state[i] == 0 and act[A_HI, i] > act[A_LO, i]
    g = np.empty(n)
    res = np.empty(5)
    for _ in range(_MAX_ITER):
        _face_optimum(act, tau, f, free, n, g)
        for a in range(n):
            if not math.isfinite(g[a]):
                return  # a singular face: keep what the first pass gave
        alpha, block, to_hi = 1.0, -1, False
        for a in range(n):
            if not free[a]:
                continue
            p = g[a] - f[a]
            if p > 0.0 and g[a] > act[A_HI, a]:
                t = (act[A_HI, a] - f[a]) / p
                if t < alpha:
                    alpha, block, to_hi = t, a, True
            elif p < 0.0 and g[a] < act[A_LO, a]:
                t = (act[A_LO, a] - f[a]) / p
                if t < alpha:
                    alpha, block, to_hi = t, a, False
        if block < 0:
            for a in range(n):
                f[a] = g[a]
        else:  # the blocking thruster stays at the bound it reached
            for a in range(n):
                if free[a]:
                    f[a] = f[a] + alpha * (g[a] - f[a])
            f[block] = act[A_HI, block] if to_hi else act[A_LO, block]
            state[block] = 1 if to_hi else -1
            free[block] = False
            continue
        for j in range(5):  # on the face's optimum: the multipliers of the bounds held
            s = -tau[j]
            for i in range(n):
                s += act[A_B + j, i] * f[i]
            res[j] = s
        worst, drop = -tol, -1
        for a in range(n):
            if state[a] == 0 or act[A_HI, a] <= act[A_LO, a]:
                continue
            gr = 0.0
            for j in range(5):
                w = act[A_W, j]
                gr += act[A_B + j, a] * w * w * res[j]
            lam = gr if state[a] < 0 else -gr
            if lam < worst * max(abs(gs[a]), 1.0):
                worst, drop = lam / max(abs(gs[a]), 1.0), a
        if drop < 0:
            return
        state[drop] = 0
        free[drop] = True


@kernel
def achieved(act: np.ndarray, tau: np.ndarray, f: np.ndarray, out: np.ndarray) -> int:
    """Allocate ``tau`` into ``f`` and write the wrench the thrusters give, ``B f``, to
    ``out`` (``out`` may be ``tau``). Returns :func:`allocate`'s code."""
    code = allocate(act, tau, f)
    thruster_wrench(act, f, out)
    return code


@kernel
def thrusters_step(act: np.ndarray, st: np.ndarray, held: np.ndarray, dt: float) -> None:
    """What the thrusters give over one plant step for the held wrench ``held``: allocate it
    when it changed (``st[P_CMD]``), pass each command through its first-order lag
    ``T f' = f_cmd - f`` (the exact mean over the step with the command held; the end value
    is kept in ``st[P_THRUST]``), write the applied wrench ``B f`` to ``st[P_APPLIED]`` and
    fold the step into the peak and saturation counters."""
    n = int(act[A_INFO, I_N])
    changed = False
    for j in range(5):
        if not held[j] == st[P_LAST, j]:
            changed = True
    if changed:
        allocate(act, held, st[P_CMD])
        for j in range(5):
            st[P_LAST, j] = held[j]
        st[P_COUNT, 2] += 1.0
    for j in range(5):
        st[P_APPLIED, j] = 0.0
    sat = False
    for i in range(n):
        c = st[P_CMD, i]
        tc = act[A_TC, i]
        if tc > 0.0:
            prev = st[P_THRUST, i]
            a = math.exp(-dt / tc)
            thrust = c + (prev - c) * (tc / dt) * (1.0 - a)
            st[P_THRUST, i] = c + (prev - c) * a
        else:
            thrust = c
            st[P_THRUST, i] = c
        if abs(thrust) > st[P_PEAK, i]:
            st[P_PEAK, i] = abs(thrust)
        lim = act[A_HI, i]
        if lim > 0.0 and abs(c) >= (1.0 - SAT_TOL) * lim:
            sat = True
        for j in range(5):
            st[P_APPLIED, j] += act[A_B + j, i] * thrust
    st[P_COUNT, 0] += 1.0
    if sat:
        st[P_COUNT, 1] += 1.0


# --- stand-ins for the kernels above in the twins of a run without thrusters
# (:func:`plant_sim.jit.swapped`): their callers reach them only with thrusters, so these are
# never called; a twin that names them does not compile the allocation (docs/performance.md,
# "Cold start, part 4").

@kernel
def no_lagged(act: np.ndarray) -> bool:
    """:func:`lagged` where there are no thrusters."""
    return False


@kernel
def no_achieved(act: np.ndarray, tau: np.ndarray, f: np.ndarray, out: np.ndarray) -> int:
    """:func:`achieved` where there are no thrusters: never called."""
    return 0


@kernel
def no_thrusters_step(act: np.ndarray, st: np.ndarray, held: np.ndarray, dt: float) -> None:
    """:func:`thrusters_step` where there are no thrusters: never called."""
    return None
