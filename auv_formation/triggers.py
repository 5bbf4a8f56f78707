"""Event triggers: when does a channel's held input ``u_eq,j`` get a new value?

The paper's switching-threshold mechanism, Eqs. (20)-(22), per channel j, with
``m_j = varpi_j - u_eq,j`` and the held (applied) value ``u_eq,j``::

    |u_eq,j| <= chi_j  (relative threshold):
        varpi_j = -(1 + l_j) [u_bar_j tanh(e2_j u_bar_j / delta_j) + e2_j / (2 (1 - l_j)^2)]
        fire when |m_j| >= l_j |u_eq,j| + s1_j
    |u_eq,j| >  chi_j  (fixed threshold):
        varpi_j = u_bar_j - e2_j / 2
        fire when |m_j| >= s2_j
    on fire: u_eq,j <- varpi_j; the first step always fires.

Other modes, for comparison (spec §5): ``relative`` (first branch always), ``fixed`` (second
branch always), ``synchronous`` (the switching rule, but any channel firing sends all five)
and ``time`` (time-triggered: every channel every step, with the nominal law ``u_bar``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np

__all__ = ["TRIGGER_MODES", "TriggerDecision", "TriggerParams", "decide", "varpi_fixed",
           "varpi_relative"]

TriggerMode = Literal["switching", "relative", "fixed", "synchronous", "time"]
TRIGGER_MODES: tuple[str, ...] = ("switching", "relative", "fixed", "synchronous", "time")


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


@dataclass(frozen=True)
class TriggerDecision:
    """Outcome of one decision, each ``(N, 5)``."""

    held: np.ndarray  # u_eq after the decision (m/s^2, rad/s^2)
    fired: np.ndarray  # bool
    varpi: np.ndarray  # candidate value (m/s^2, rad/s^2)
    relative: np.ndarray  # bool: which branch was active


def varpi_relative(u_bar: np.ndarray, e2: np.ndarray, p: TriggerParams) -> np.ndarray:
    """Eq. (21), first case: ``-(1+l)[u_bar tanh(e2 u_bar/delta) + e2/(2(1-l)^2)]``."""
    one_m = 1.0 - p.ell
    return -(1.0 + p.ell) * (u_bar * np.tanh(e2 * u_bar / p.delta) + e2 / (2.0 * one_m * one_m))


def varpi_fixed(u_bar: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """Eq. (21), second case: ``u_bar - e2 / 2``."""
    return u_bar - 0.5 * e2


def decide(
    held: np.ndarray,
    u_bar: np.ndarray,
    e2: np.ndarray,
    p: TriggerParams,
    first: bool,
) -> TriggerDecision:
    """One trigger decision, Eqs. (20)-(22), for every follower and channel.

    ``held`` is the input currently applied (m/s^2, rad/s^2); ``first`` forces every channel
    to fire (t = t_0).
    """
    mode = p.mode
    if mode == "mixed":
        return _decide_mixed(held, u_bar, e2, p, first)
    if mode == "time":
        fired = np.ones(u_bar.shape, dtype=bool)
        return TriggerDecision(held=u_bar, fired=fired, varpi=u_bar, relative=~fired)
    if mode == "relative":
        relative = np.ones(u_bar.shape, dtype=bool)
    elif mode == "fixed":
        relative = np.zeros(u_bar.shape, dtype=bool)
    else:
        relative = np.abs(held) <= p.chi
    varpi = np.where(relative, varpi_relative(u_bar, e2, p), varpi_fixed(u_bar, e2))
    m = np.abs(varpi - held)
    fired = np.where(relative, m >= p.ell * np.abs(held) + p.s1, m >= p.s2)
    if first:
        fired = np.ones_like(fired)
    elif mode == "synchronous":
        fired = np.broadcast_to(fired.any(axis=-1, keepdims=True), fired.shape).copy()
    return TriggerDecision(
        held=np.where(fired, varpi, held), fired=fired, varpi=varpi, relative=relative
    )


@lru_cache(maxsize=64)
def _row_masks(row_modes: tuple[str, ...]) -> dict[str, np.ndarray]:
    """(N, 1) masks of the rows in each mode (computed once per batch)."""
    return {m: np.array([r == m for r in row_modes])[:, None] for m in TRIGGER_MODES}


def _decide_mixed(held: np.ndarray, u_bar: np.ndarray, e2: np.ndarray, p: TriggerParams,
                  first: bool) -> TriggerDecision:
    """:func:`decide` with a mode per row (batch runs of several scenarios)."""
    assert p.row_modes is not None
    masks = _row_masks(p.row_modes)
    time_rows, rel_rows, fix_rows = masks["time"], masks["relative"], masks["fixed"]
    sync_rows = masks["synchronous"]
    relative = np.where(rel_rows, True, np.where(fix_rows, False, np.abs(held) <= p.chi))
    relative = relative & ~time_rows
    varpi = np.where(relative, varpi_relative(u_bar, e2, p), varpi_fixed(u_bar, e2))
    varpi = np.where(time_rows, u_bar, varpi)
    m = np.abs(varpi - held)
    fired = np.where(relative, m >= p.ell * np.abs(held) + p.s1, m >= p.s2)
    fired = fired | np.broadcast_to(time_rows, fired.shape)
    if first:
        fired = np.ones_like(fired)
    else:
        any_row = fired.any(axis=-1, keepdims=True)
        fired = np.where(sync_rows, any_row, fired)
    return TriggerDecision(held=np.where(fired, varpi, held), fired=fired, varpi=varpi,
                           relative=relative)
