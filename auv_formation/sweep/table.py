"""The sweep's tables: ``sweep.csv``, ``sweep.md`` and the table printed at the end of
``auv-formation sweep``.

CSV columns (one row per run; ``sweep.md`` repeats them):

======================  ======================================================================
run                     index of the run
mode                    trigger mode
factor                  threshold scale factor (empty for ``time``)
scaled                  which thresholds were scaled (``s1+s2``, ``tolerance``, ...)
s1, s2, chi, ell        threshold values used (m/s^2, rad/s^2; ell -); five values joined by
                        ``;`` when per-channel
design                  the overrides of a design beyond the paper (``;``-joined; empty: the
                        config's own observer and law)
tolerance               trigger.tolerance of the whole-message modes (m, rad)
steps, steps_done       steps asked for and run (fewer if a barrier was crossed)
completed               1 if the run ended normally
wrench_<follower>       messages on ``/<follower>/wrench`` (steps at which any channel fired)
wrench_total            sum over followers
updates_<channel>       events of that channel summed over followers (x, y, z, theta, psi)
updates_total           sum over channels
tail_rms_e1_max         max over followers and channels of the RMS of e1 over the tail (the
                        config's ``metrics.tail_fraction``; m for x, y, z and rad for angles);
                        empty for a run that stopped early (it never reached its tail)
tail_rms_e1_mean        mean of the same ten numbers (empty likewise)
fair_baseline           1 for a fair baseline run (time-triggered, the paper's law)
observer                observer.switch of the run (the fair baseline it is compared with)
tail_ratio_fair         tail_rms_e1_max over that of the fair baseline with the same observer
                        (empty when either is not measured)
max_abs_e_over_kappa    max over followers, channels and time of abs(e1)/kappa1, abs(e2)/kappa2
violations              (step, channel) pairs with abs(e) >= kappa
min_inter_event_s       smallest interval between two events of one channel (s)
wall_s                  wall time of the batch divided by its runs (s)
pareto                  1 if the run is on the Pareto front (fewest messages for its error)
stop_reason             why the run stopped early, if it did
======================  ======================================================================
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from auv_formation.outputs import atomic_write, write_text
from auv_formation.sweep.rows import SweepRow, pareto_front
from plant_sim.model import DOF_NAMES

__all__ = ["csv_columns", "markdown", "summary_text", "write_csv"]


def csv_columns(rows: Sequence[SweepRow]) -> list[str]:
    """Column names, in order (the follower names come from the runs)."""
    names = list(rows[0].wrench) if rows else []
    return ["run", "mode", "factor", "scaled", "s1", "s2", "chi", "ell", "design", "tolerance",
            "steps", "steps_done",
            "completed", *(f"wrench_{n}" for n in names), "wrench_total",
            *(f"updates_{c}" for c in DOF_NAMES), "updates_total", "tail_rms_e1_max",
            "tail_rms_e1_mean", "fair_baseline", "observer", "tail_ratio_fair",
            "max_abs_e_over_kappa", "violations", "min_inter_event_s", "wall_s", "pareto",
            "stop_reason"]


def write_csv(rows: Sequence[SweepRow], path: Path) -> Path:
    """One row per run, columns :func:`csv_columns`."""
    cols = csv_columns(rows)
    with atomic_write(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            d = asdict(r)
            d.update({f"wrench_{n}": v for n, v in r.wrench.items()})
            d.update({f"updates_{c}": v for c, v in zip(DOF_NAMES, r.updates, strict=True)})
            d["wrench_total"] = r.wrench_total
            d["updates_total"] = int(sum(r.updates))
            d["factor"] = "" if r.factor is None else f"{r.factor:g}"
            d["min_inter_event_s"] = "" if r.min_inter_event_s is None else \
                f"{r.min_inter_event_s:.6g}"
            for k in ("tail_rms_e1_max", "tail_rms_e1_mean", "max_abs_e_over_kappa",
                      "tail_ratio_fair"):
                d[k] = f"{d[k]:.6g}" if np.isfinite(d[k]) else ""  # empty: not measured
            d["wall_s"] = f"{r.wall_s:.6g}"
            w.writerow([d[c] for c in cols])
    return path


def markdown(rows: Sequence[SweepRow], steps: int, dt: float, path: Path) -> Path:
    """``sweep.md``: the Pareto front and the CSV columns (this module's docstring)."""
    doc = (__doc__ or "").split("CSV columns", 1)[1]
    lines = [f"# Sweep: {len(rows)} runs of {steps} steps (dt = {dt:g} s)", "",
             "Files: `sweep.csv` (one row per run), `sweep.png` (Pareto chart).", "",
             "## Pareto front", "",
             "| mode | design | factor | wrench messages | tail RMS e1 max | x fair baseline | "
             "tail RMS e1 mean |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for i in pareto_front(rows):
        r = rows[i]
        lines.append(f"| {r.mode} | {r.design.replace(';', ', ')} | "
                     f"{'' if r.factor is None else f'{r.factor:g}'} | "
                     f"{r.wrench_total} | {r.tail_rms_e1_max:.3g} | "
                     f"{_num(r.tail_ratio_fair, '.3g')} | {r.tail_rms_e1_mean:.3g} |")
    lines += ["", "## CSV columns", "", "```text", doc.strip("\n :"), "```", ""]
    write_text(path, "\n".join(lines))
    return path


def summary_text(rows: Sequence[SweepRow], steps: int, dt: float) -> str:
    """The table printed at the end of a sweep."""
    head = (f"{'run':>4} {'mode':<12}{'factor':>7}{'wrench msgs':>13}{'tail RMS e1 max':>17}"
            f"{'x fair':>9}{'mean':>11}{'max|e|/k':>10}{'done':>6}{'wall s':>8}  pareto")
    lines = [f"sweep: {len(rows)} runs of {steps} steps (dt = {dt:g} s; the paper's horizon "
             "is 30000 steps, use --steps 30000 for it)", head, "-" * len(head)]
    for r in rows:
        f = "" if r.factor is None else f"{r.factor:g}"
        mode = r.mode + ("*" if r.design else "")
        lines.append(f"{r.run:>4} {mode:<12}{f:>7}{r.wrench_total:>13}"
                     f"{_num(r.tail_rms_e1_max, '.3e'):>17}{_num(r.tail_ratio_fair, '.3g'):>9}"
                     f"{_num(r.tail_rms_e1_mean, '.2e'):>11}"
                     f"{_num(r.max_abs_e_over_kappa, '.3f'):>10}"
                     f"{'yes' if r.completed else 'no':>6}"
                     f"{r.wall_s:>8.4f}  {'*' if r.pareto else ''}")
    if any(r.design for r in rows):
        lines.append("* with " + next(r.design for r in rows if r.design and not
                                      r.fair_baseline).replace(";", ", ")
                     if any(r.design and not r.fair_baseline for r in rows) else "")
    if any(r.fair_baseline for r in rows):
        lines.append("x fair: tail RMS e1 over that of the fair baseline (time-triggered, the "
                     "same observer, the paper's law: runs " + ", ".join(
                         str(r.run) for r in rows if r.fair_baseline) + ")")
    stopped = [r for r in rows if not r.completed]
    if stopped:
        lines.append(f"{len(stopped)} of {len(rows)} runs stopped early (n/a: no tail figures; "
                     "not on the Pareto front): " + "; ".join(
                         f"run {r.run}: {r.stop_reason or 'stopped'}" for r in stopped[:10])
                     + (f"; +{len(stopped) - 10} more" if len(stopped) > 10 else ""))
    return "\n".join(lines)


def _num(v: float, fmt: str) -> str:
    """A figure, or ``n/a`` where it was not measured (NaN)."""
    return format(v, fmt) if np.isfinite(v) else "n/a"
