"""What a stopped run crossed: kappa itself, or the law's governed bound (docs/choices.md,
"Thrusters"). One copy for the in-process engine and the ROS plant, which both name the
crossing that stopped a run in the same words.

While the reference governor runs on channel j the law keeps its own error ``e1' = e1 - d``
inside ``kappa1 - D`` (:mod:`auv_formation.governor_plan`), so ``|e1| < kappa1`` follows; a run
with ``controller.on_violation: stop`` stops when either is left. A stop on the governed
bound with ``|e1| < kappa1`` is not a barrier crossing and is not named as one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from auv_formation.governor_plan import governed_bound, governed_channel, profile
from auv_formation.result import Violation

__all__ = ["crossing", "first_crossing", "governed_left"]


def crossing(name: str, kappa: float, act: np.ndarray, j: int, err: int, k: int, dt: float,
             value: float) -> Violation:
    """Channel j's crossing of error ``err`` (1 or 2) at step k (``value`` the true error,
    ``kappa`` its kappa, ``act`` the follower's packed thruster array, (0, 5) without):
    of kappa itself, or, for an e1 inside kappa1 while the governor runs, of kappa1 - D."""
    gov = governed_bound(act, j, k * dt) if err == 1 and abs(value) < kappa else None
    return Violation(name, j, err, k, k * dt, value, kappa, gov)


def first_crossing(name: str, kappa1: np.ndarray, kappa2: np.ndarray, act: np.ndarray, k: int,
                   dt: float, e1: np.ndarray, e2: np.ndarray) -> Violation | None:
    """The crossing the engine's loop records for a follower whose errors at step k are
    e1, e2 (true errors, (5,)): the first channel with either left, e1 before e2
    (:func:`auv_formation.lockstep.run_steps`); None if nothing was left."""
    for j in range(5):
        gov = governed_bound(act, j, k * dt)
        left1 = not abs(e1[j]) < kappa1[j] or (
            gov is not None and not abs(e1[j] - gov[0]) < gov[1])
        if left1:
            return crossing(name, float(kappa1[j]), act, j, 1, k, dt, float(e1[j]))
        if not abs(e2[j]) < kappa2[j]:
            return crossing(name, float(kappa2[j]), act, j, 2, k, dt, float(e2[j]))
    return None


def governed_left(names: Sequence[str], kappa1: np.ndarray, act: np.ndarray, e1: np.ndarray,
                  rows: range, upto: int, dt: float) -> list[Violation]:
    """Every step below ``upto`` where a row's e1 (``e1`` (K, N, 5), true errors) is inside
    kappa1 but ``e1 - d`` has left the governed bound kappa1 - D."""
    out: list[Violation] = []
    for i in rows:
        for j in range(5):
            plan = governed_channel(act[i], j)
            if plan is None:
                continue
            d0, v0, T, bound = plan
            ks = np.arange(min(upto, int(np.ceil(T / dt))))
            ks = ks[ks * dt < T]
            d = profile(d0, v0, T, ks * dt)[0]
            e = e1[ks, i, j]
            kap = float(kappa1[i, j])
            for n in np.flatnonzero((np.abs(e) < kap) & ~(np.abs(e - d) < bound)):
                k = int(ks[n])
                out.append(Violation(names[i], j, 1, k, k * dt, float(e[n]), kap,
                                     (float(d[n]), bound)))
    return out
