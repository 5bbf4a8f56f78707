"""A trigger's per-follower constants and one decision's outcome, as arrays of rows.

:class:`TriggerParams` holds the constants of every follower and packs them into the kernels'
(N, :data:`~auv_formation.triggers.layout.TRIGGER_CONSTANTS`, 5) array
(:attr:`TriggerParams.stacked`, layout :mod:`auv_formation.triggers.layout`) and the mode codes
(:meth:`TriggerParams.codes`, :mod:`auv_formation.triggers.registry`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from auv_formation.triggers.registry import MODE_CODES

__all__ = ["TriggerDecision", "TriggerParams"]


@dataclass(frozen=True)
class TriggerParams:
    """Per-channel trigger constants, arrays broadcast to ``(N, 5)``.

    delta: tanh smoothing (units of e2 * u); ell in (0, 1): relative threshold (-);
    s1, s2: absolute thresholds (m/s^2, rad/s^2); chi: switching level (m/s^2, rad/s^2).
    """

    mode: str
    delta: np.ndarray
    ell: np.ndarray
    s1: np.ndarray
    s2: np.ndarray
    chi: np.ndarray
    #: per-row modes (batch runs mixing modes); ``mode`` is then ``"mixed"``
    row_modes: tuple[str, ...] | None = None
    #: whole-message rules (auv_formation/triggers/message.py), each (N, 5): acceleration
    #: tolerance (m/s^2, rad/s^2), velocity tolerance (m/s, rad/s), the rules' scalars (row
    #: TC_RULE) and the gate's (row TC_GATE, also the filter's gain); None = unused (zeros)
    tol_u: np.ndarray | None = None
    tol_v: np.ndarray | None = None
    rule: np.ndarray | None = None
    gate: np.ndarray | None = None
    #: options (row TC_OPT, (N, 5)): TO_RAW, the integral rule's reference; None = zeros
    opts: np.ndarray | None = None

    #: fields with one row per follower (sliced and concatenated with the rows), in the row
    #: order of the constant array (TC_DELTA ... TC_OPT)
    ROW_FIELDS = ("delta", "ell", "s1", "s2", "chi", "tol_u", "tol_v", "rule", "gate",
                  "opts")

    @cached_property
    def stacked(self) -> np.ndarray:
        """(N, TRIGGER_CONSTANTS, 5): the kernel's constant array of every follower."""
        parts = np.broadcast_arrays(self.delta, self.ell, self.s1, self.s2, self.chi)
        rows = [np.asarray(p, float).reshape(-1, 5) for p in parts]
        n = rows[0].shape[0]
        for extra in (self.tol_u, self.tol_v, self.rule, self.gate, self.opts):
            rows.append(np.zeros((n, 5)) if extra is None else
                        np.broadcast_to(np.asarray(extra, float), (n, 5)))
        return np.ascontiguousarray(np.stack(rows, axis=1))

    def codes(self, n: int) -> np.ndarray:
        """(n,) integer mode of every row."""
        modes = self.row_modes if self.row_modes is not None else (self.mode,) * n
        return np.array([MODE_CODES[m] for m in modes], dtype=np.int64)


@dataclass(frozen=True)
class TriggerDecision:
    """Outcome of one decision, each ``(N, 5)``."""

    held: np.ndarray  # u_eq after the decision (m/s^2, rad/s^2)
    fired: np.ndarray  # bool
    varpi: np.ndarray  # candidate value (m/s^2, rad/s^2)
    relative: np.ndarray  # bool: which branch was active
