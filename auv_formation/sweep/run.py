"""The sweep's grid run as batches of the compiled engine (one batch per observer and law
design), each run reduced to its row (:class:`~auv_formation.sweep.rows.SweepRow`)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

import numpy as np

from auv_formation.config import ScenarioConfig
from auv_formation.sweep.grid import SweepPoint, fmt_threshold
from auv_formation.sweep.rows import SweepRow, pareto_front, set_fair_ratios

__all__ = ["run_sweep"]


def _row(idx: int, p: SweepPoint, followers: list, steps_done: int, stop_reason: str | None,
         wall: float) -> SweepRow:
    """The CSV row of one run from its accumulated figures of merit."""
    cfg = p.config
    steps = cfg.simulation.steps
    completed = steps_done == steps and stop_reason is None
    rms = [v for fm in followers for v in fm.tail_rms_e1]
    # a stopped run never reached its tail: no tail figure (NaN), never 0 or a partial one
    measured = completed and bool(rms) and bool(np.all(np.isfinite(rms)))
    gaps = [v for fm in followers for v in fm.min_inter_event_s if v is not None]
    extremes = [v for fm in followers
                for v in fm.max_abs_e1_over_kappa + fm.max_abs_e2_over_kappa]
    tr = cfg.trigger
    return SweepRow(
        run=idx, mode=p.mode, factor=p.factor, scaled="+".join(p.scaled),
        s1=fmt_threshold(tr.s1), s2=fmt_threshold(tr.s2), chi=fmt_threshold(tr.chi),
        ell=fmt_threshold(tr.ell), design=";".join(p.design),
        tolerance=fmt_threshold(tr.tolerance) if tr.mode in _message_modes() else "",
        steps=steps, steps_done=steps_done,
        completed=int(completed),
        wrench={f.name: int(fm.wrench_messages)
                for f, fm in zip(cfg.followers, followers, strict=True)},
        updates=[int(sum(fm.channel_updates[j] for fm in followers)) for j in range(5)],
        tail_rms_e1_max=float(max(rms)) if measured else float("nan"),
        tail_rms_e1_mean=float(np.mean(rms)) if measured else float("nan"),
        max_abs_e_over_kappa=float(max(extremes)) if extremes and np.all(np.isfinite(extremes))
        else float("nan"),
        violations=int(sum(fm.constraint_violations for fm in followers)),
        min_inter_event_s=min(gaps) if gaps else None, wall_s=wall,
        stop_reason=stop_reason or "", fair_baseline=int(p.fair_baseline),
        observer=cfg.observer.switch)


def _message_modes() -> tuple[str, ...]:
    from auv_formation.triggers import MESSAGE_MODES

    return MESSAGE_MODES


def _batch_key(cfg: ScenarioConfig) -> tuple:
    """What the rows of one batch must share beyond the scenario: the observer and the law's
    options (auv_formation.scenario.stack_scenarios)."""
    c = cfg.controller
    return (cfg.observer, c.alpha, c.beta, c.vd_dot, c.on_violation, c.saturation_margin,
            c.pose, c.hold, c.hold_terms, c.coupling_rate, c.link_delay_steps)


def run_sweep(points: Sequence[SweepPoint], jobs: int = 2,
              progress: bool | None = None) -> list[SweepRow]:
    """Run the points as batches of the compiled engine (scenarios as rows, parallel over
    ``jobs`` threads; one batch per observer and law design), keeping only the accumulated
    figures of merit; rows in grid order with the Pareto flag set. ``wall_s`` of a row is its
    batch's wall time shared equally."""
    import numba

    from auv_formation.compile import kind_of
    from auv_formation.engine import simulate_metrics
    from auv_formation.montecarlo.study import unstacked_reason

    if not points:
        return []
    numba.set_num_threads(max(1, min(jobs, numba.config.NUMBA_NUM_THREADS)))
    if progress is None:
        progress = sys.stderr.isatty()
    groups: dict[tuple, list[int]] = {}
    for i, p in enumerate(points):
        groups.setdefault(_batch_key(p.config), []).append(i)
    slots: list[SweepRow | None] = [None] * len(points)
    # every batch with the kernels of all the points' kind, which the command compiled
    # (mixed for modes of both trigger families: one loop, not one per family)
    kind = kind_of(*[p.config for p in points])
    for idx in groups.values():
        bm = simulate_metrics([points[i].config for i in idx], progress=progress, kind=kind)
        share = bm.wall_s / len(idx)
        for g, i in enumerate(idx):
            slots[i] = _row(i, points[i], bm.followers[g], bm.steps_done[g],
                            unstacked_reason(bm.stop_reasons[g], g), share)
    rows = [r for r in slots if r is not None]
    for i in pareto_front(rows):
        rows[i].pareto = 1
    set_fair_ratios(rows)
    return rows
