"""One run's row of the sweep (the CSV's columns, :mod:`auv_formation.sweep.table`) and the
scores that compare rows: the Pareto front and the ratio to the fair baseline."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["SweepRow", "pareto_front", "set_fair_ratios"]


@dataclass
class SweepRow:
    """One CSV row (see the module docstring for the columns)."""

    run: int
    mode: str
    factor: float | None
    scaled: str
    s1: str
    s2: str
    chi: str
    ell: str
    design: str
    tolerance: str
    steps: int
    steps_done: int
    completed: int
    wrench: dict[str, int]
    updates: list[int]
    tail_rms_e1_max: float
    tail_rms_e1_mean: float
    max_abs_e_over_kappa: float
    violations: int
    min_inter_event_s: float | None
    wall_s: float
    stop_reason: str = ""
    pareto: int = 0
    fair_baseline: int = 0
    observer: str = ""
    tail_ratio_fair: float = float("nan")

    @property
    def wrench_total(self) -> int:
        return int(sum(self.wrench.values()))


def set_fair_ratios(rows: Sequence[SweepRow]) -> None:
    """``tail_ratio_fair`` of every row: its ``tail_rms_e1_max`` over that of the fair
    baseline run with the same observer (NaN when there is none or either is not measured)."""
    base = {r.observer: r.tail_rms_e1_max for r in rows if r.fair_baseline}
    for r in rows:
        b = base.get(r.observer, float("nan"))
        ok = np.isfinite(b) and b > 0 and np.isfinite(r.tail_rms_e1_max)
        r.tail_ratio_fair = float(r.tail_rms_e1_max / b) if ok else float("nan")


def pareto_front(rows: Sequence[SweepRow]) -> list[int]:
    """Indices of the completed runs that no other completed run beats in both wrench
    messages and ``tail_rms_e1_max`` (lower is better in both), sorted by messages."""
    ok = [i for i, r in enumerate(rows) if r.completed and np.isfinite(r.tail_rms_e1_max)]
    front = []
    for i in ok:
        a = rows[i]
        dominated = any(
            rows[j].wrench_total <= a.wrench_total
            and rows[j].tail_rms_e1_max <= a.tail_rms_e1_max
            and (rows[j].wrench_total < a.wrench_total
                 or rows[j].tail_rms_e1_max < a.tail_rms_e1_max)
            for j in ok if j != i)
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: rows[i].wrench_total)
