"""The sweep's Pareto chart, ``sweep.png``: wrench messages against the tail error."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from auv_formation.outputs import save_figure
from auv_formation.sweep.rows import SweepRow, pareto_front
from auv_formation.triggers.registry import ALL_MODES

__all__ = ["plot_sweep"]


def _label_groups(rows: Sequence[SweepRow], n_steps: int) -> dict[tuple[float, float],
                                                                  list[float]]:
    """Factor labels of nearby points merged (within 2 % of the time-triggered count in x and
    10 % in y), so a cluster gets one label instead of a pile."""
    groups: dict[tuple[float, float], list[float]] = {}
    for r in sorted(rows, key=lambda r: r.factor or 0.0):
        if r.factor is None:
            continue
        for (x, y), fs in groups.items():
            if abs(r.wrench_total - x) <= 0.02 * n_steps and \
                    abs(r.tail_rms_e1_max - y) <= 0.1 * y:
                fs.append(r.factor)
                break
        else:
            groups[(float(r.wrench_total), r.tail_rms_e1_max)] = [r.factor]
    return groups


#: the chart's marker of every mode, in the registry's order
_MARKERS = dict(zip(ALL_MODES, itertools.cycle("o^sDX>hvp<d8P"), strict=False))


def _label(mode: str, design: str) -> str:
    """Legend entry of a mode and design: the paper's family with the config's observer and
    law, the whole-message rules (and their time-triggered run) with theirs."""
    if not design:
        return mode if mode != "time" else "time-triggered"
    short = design.replace("observer.switch=", "").replace("controller.hold=", "hold ")
    short = short.replace("controller.hold_terms=", "held ").replace(
        "controller.coupling_rate=", "w_c ").replace("trigger.cap=", "cap ").replace(
        "trigger.tolerance=", "tol ")
    return f"{mode} ({short.replace(';', ', ')})" if mode != "time" else \
        f"time-triggered ({short.replace(';', ', ')})"


def plot_sweep(rows: Sequence[SweepRow], path: Path, steps: int, dt: float) -> Path:
    """Pareto chart: wrench messages (x) against tail RMS e1 (y, log), one marker per mode,
    the Pareto front, the config's own operating point (factor 1, switching), the design's
    point and the fair baselines (time-triggered, same observer, the paper's law) marked;
    runs that stopped early drawn hollow."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 7), layout="constrained")
    ax = fig.add_subplot()
    n_f = len(rows[0].wrench) if rows else 1
    # both axes are logarithmic: a run with no finite, positive error or no message has no
    # place on them (matplotlib would warn, or refuse the scale); the title counts them
    everything = len(rows)
    rows = [r for r in rows if np.isfinite(r.tail_rms_e1_max) and r.tail_rms_e1_max > 0
            and r.wrench_total > 0]
    designs = sorted({r.design for r in rows})
    for design in designs:
        for mode, marker in _MARKERS.items():
            rs = [r for r in rows if r.mode == mode and r.design == design]
            if not rs:
                continue
            good = [r for r in rs if r.completed]
            bad = [r for r in rs if not r.completed]
            name = _label(mode, design)
            sc = ax.scatter([r.wrench_total for r in good], [r.tail_rms_e1_max for r in good],
                            marker=marker, s=110 if mode == "time" else 55, label=name,
                            zorder=5 if mode == "time" else 3)
            if bad:
                ax.scatter([r.wrench_total for r in bad], [r.tail_rms_e1_max for r in bad],
                           marker=marker, s=55, facecolors="none",
                           edgecolors=sc.get_facecolor()[0], label=f"{name}: stopped early")
    done = [r for r in rows if r.completed]
    for (x, y), fs in _label_groups(done, n_steps=steps * n_f).items():
        ax.annotate("×" + ",".join(f"{f:g}" for f in sorted(set(fs))), (x, y), fontsize=7,
                    xytext=(5, 4), textcoords="offset points", color="0.3")
    front = [rows[i] for i in pareto_front(rows)]
    if front:
        ax.plot([r.wrench_total for r in front], [r.tail_rms_e1_max for r in front],
                color="k", lw=1.0, ls="--", drawstyle="steps-post", label="Pareto front",
                zorder=2)
    op = [r for r in rows if r.mode == "switching" and r.factor == 1.0 and not r.design]
    for r in op:
        ax.scatter([r.wrench_total], [r.tail_rms_e1_max], marker="*", s=320,
                   facecolors="none", edgecolors="red", lw=1.5, zorder=4,
                   label="paper's operating point (switching, config thresholds)")
    best = [r for r in rows if r.mode == "integral" and r.factor == 1.0 and r.design]
    for r in best:
        ax.scatter([r.wrench_total], [r.tail_rms_e1_max], marker="o", s=380,
                   facecolors="none", edgecolors="green", lw=1.8, zorder=4,
                   label="config/efficient.yaml's design (integral, tolerance x1)")
    fair = [r for r in rows if r.fair_baseline]
    for r in fair:
        ax.scatter([r.wrench_total], [r.tail_rms_e1_max], marker="s", s=420,
                   facecolors="none", edgecolors="purple", lw=1.8, zorder=6,
                   label=f"fair baseline, observer {r.observer}: time-triggered, the "
                         "paper's law")
    for r in (r for r in rows if r.mode == "time"):
        text = (f"FAIR BASELINE ({r.observer} observer, paper's law)" if r.fair_baseline
                else "time-triggered, " + _label("time", r.design).split("(", 1)[-1]
                .rstrip(")"))
        ax.annotate(text, (r.wrench_total, r.tail_rms_e1_max),
                    xytext=(-40, 45 if not r.design else 30), textcoords="offset points",
                    ha="right", fontsize=8, arrowprops={"arrowstyle": "->", "lw": 0.8})
    if rows:
        ax.set_yscale("log")
        ax.set_xscale("log")  # the designs beyond the paper sit at a few % of time-triggered
    else:
        ax.text(0.5, 0.5, "no run with a finite, positive tail error and a message to show",
                transform=ax.transAxes, ha="center", va="center", color="0.4")
    ax.set_xlabel(f"wrench-topic messages, all {n_f} followers (count; time-triggered = "
                  f"{n_f * steps})")
    ax.set_ylabel("tail RMS of e1, worst follower and channel (m or rad)")
    left_out = (f"; {everything - len(rows)} of {everything} runs not shown (no finite, "
                "positive tail error or no message)") if len(rows) < everything else ""
    fig.suptitle(f"Communication against accuracy over trigger modes and thresholds "
                 f"({steps} steps of {dt:g} s{left_out})\nlabels: scale factor of the "
                 "thresholds (of trigger.tolerance for the whole-message modes)")
    ax.grid(alpha=0.3, which="both")
    tt = max(n_f * steps, 1)
    top = ax.secondary_xaxis("top", functions=(lambda x: 100.0 * x / tt,
                                               lambda q: q * tt / 100.0))
    top.set_xlabel("messages, % of time-triggered")
    if ax.get_legend_handles_labels()[0]:
        fig.legend(*ax.get_legend_handles_labels(), loc="outside right center", fontsize=8)
    save_figure(fig, path, dpi=110)
    return path
