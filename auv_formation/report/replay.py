"""Observer convergence from a known initial error, replayed on a recording's measurements.

In the paper scenario every observer starts on the measured pose with ``v_hat = v(0) = 0``
(docs/equations.md §7), so in closed loop there is almost nothing to converge from and Theorem 1's
fixed-time claim cannot be seen. Here each observer is run *open loop* on the bag's recorded
pose ``x_k`` and applied input ``u_eq,k`` (exactly what it saw in the run), started with
``x_hat(0) = x(0) + s`` for a few sizes ``s`` (m for x, y, z; rad for theta, psi), and its
errors against the recorded truth give measured settling times to compare with T1.
All sizes and followers are rows of one compiled run of the observer's kernel.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from auv_formation.config import with_changes
from auv_formation.metrics import settling_time
from auv_formation.observers.dispatch import run_open_loop
from auv_formation.report.data import OBSERVERS, RunView
from auv_formation.scenario import build_observer

__all__ = ["DEFAULT_SIZES", "ReplayResult", "replay_observers"]

#: Initial pose-estimate errors s (m / rad) of the replay.
DEFAULT_SIZES: tuple[float, ...] = (0.01, 0.1, 1.0, 10.0, 100.0, 1000.0)
#: Length of the replay (s).
HORIZON_S = 60.0


@dataclass(frozen=True)
class ReplayResult:
    """One observer, one initial-error size: errors (K, N, 5) and settling (s, or None)."""

    observer: str
    size: float
    t: np.ndarray
    x_err: np.ndarray  # m, rad
    v_err: np.ndarray  # m/s, rad/s
    settle_x_s: float | None  # worst over followers and channels
    settle_v_s: float | None
    diverged: bool


def _worst(values: list[float | None]) -> float | None:
    return None if any(v is None for v in values) else max(values)  # type: ignore[type-var]


def replay_observers(view: RunView, sizes: tuple[float, ...] = DEFAULT_SIZES,
                     horizon_s: float = HORIZON_S) -> list[ReplayResult]:
    """Run every observer of :data:`OBSERVERS` on the recorded pose and input."""
    K = min(view.steps, max(1, round(horizon_s / view.dt)))
    fs = view.followers
    N, S = len(fs), len(sizes)
    x = np.stack([f.eta[:K] for f in fs], axis=1)  # (K, N, 5)
    v = np.stack([f.eta_dot[:K] for f in fs], axis=1)
    u = np.stack([f.u_eq[:K] for f in fs], axis=1)
    xs, vs, us = (np.tile(a, (1, S, 1)) for a in (x, v, u))  # rows: size-major
    offset = np.repeat(np.asarray(sizes, dtype=float), N)[:, None] * np.ones((1, 5))
    t = np.arange(K) * view.dt
    m = view.config.metrics
    out = []
    for kind in OBSERVERS:
        cfg = with_changes(view.config, observer=replace(view.config.observer, kind=kind))
        obs = build_observer(cfg)
        xh = np.empty(xs.shape)
        vh = np.empty(xs.shape)
        with np.errstate(all="ignore"):
            run_open_loop(obs.kind, obs.vector, np.ascontiguousarray(xs),
                          np.ascontiguousarray(us), np.ascontiguousarray(xs[0] + offset),
                          np.zeros(xs.shape[1:]), view.dt, xh, vh)
        xe = xs - xh
        ve = vs - vh
        for s_i, size in enumerate(sizes):
            rows = slice(s_i * N, (s_i + 1) * N)
            xe_s, ve_s = xe[:, rows], ve[:, rows]
            bad = not (np.all(np.isfinite(xe_s)) and np.all(np.isfinite(ve_s)))
            sx = [v for i in range(N) for v in settling_time(np.nan_to_num(xe_s[:, i],
                                                                          nan=np.inf), t,
                                                            m.observer_band_x)]
            sv = [v for i in range(N) for v in settling_time(np.nan_to_num(ve_s[:, i],
                                                                          nan=np.inf), t,
                                                            m.observer_band_v)]
            out.append(ReplayResult(observer=kind, size=float(size), t=t, x_err=xe_s,
                                    v_err=ve_s, settle_x_s=_worst(sx), settle_v_s=_worst(sv),
                                    diverged=bad))
    return out
