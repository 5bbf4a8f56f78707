"""``auv-formation sweep``: communication against accuracy over trigger modes and thresholds.

In-process engine runs of one scenario over the trigger modes ``switching``, ``relative``,
``fixed`` and ``synchronous`` times a grid of threshold scale factors (the thresholds named by
``scale``, by default ``s1`` and ``s2``, multiplied by each factor; factor 1 is the config's
own operating point, for ``config/paper.yaml`` the paper's s1 = s2 = 0.01, chi = 0.1), plus
one time-triggered run. Each run is scored by its wrench-topic messages (x) and its tail RMS
of e1 (y); the Pareto chart and a CSV are written to the output directory.

The default horizon is 10,000 steps (100 s at dt = 0.01 s), not the paper's 30,000, so the
default sweep is quick; ``--steps 30000`` gives the full run (every run is a row of one batch
of the compiled engine).

CSV columns (one row per run; ``sweep.md`` repeats them):

======================  ======================================================================
run                     index of the run
mode                    trigger mode
factor                  threshold scale factor (empty for ``time``)
scaled                  which thresholds were scaled (``s1+s2``, ...)
s1, s2, chi, ell        threshold values used (m/s^2, rad/s^2; ell -); five values joined by
                        ``;`` when per-channel
steps, steps_done       steps asked for and run (fewer if a barrier was crossed)
completed               1 if the run ended normally
wrench_<follower>       messages on ``/<follower>/wrench`` (steps at which any channel fired)
wrench_total            sum over followers
updates_<channel>       events of that channel summed over followers (x, y, z, theta, psi)
updates_total           sum over channels
tail_rms_e1_max         max over followers and channels of the RMS of e1 over the tail (the
                        config's ``metrics.tail_fraction``; m for x, y, z and rad for angles)
tail_rms_e1_mean        mean of the same ten numbers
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
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from auv_formation.config import ScenarioConfig, load_config
from auv_formation.config_loader import ConfigError
from plant_sim.model import DOF_NAMES

__all__ = [
    "DEFAULT_FACTORS",
    "DEFAULT_MODES",
    "DEFAULT_STEPS",
    "SweepOutput",
    "SweepPoint",
    "SweepRow",
    "build_points",
    "csv_columns",
    "pareto_front",
    "plot_sweep",
    "run_sweep",
    "summary_text",
    "sweep",
    "write_csv",
]

DEFAULT_MODES: tuple[str, ...] = ("switching", "relative", "fixed", "synchronous", "time")
DEFAULT_FACTORS: tuple[float, ...] = (0.25, 1.0, 4.0, 16.0, 64.0)
DEFAULT_STEPS = 10_000
SCALABLE: tuple[str, ...] = ("s1", "s2", "chi", "ell")


@dataclass(frozen=True)
class SweepPoint:
    """One run of the grid: its mode, factor and the validated config."""

    mode: str
    factor: float | None
    scaled: tuple[str, ...]
    config: ScenarioConfig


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

    @property
    def wrench_total(self) -> int:
        return int(sum(self.wrench.values()))


def _fmt(value: float | tuple[float, ...]) -> str:
    if isinstance(value, tuple):
        return ";".join(f"{v:g}" for v in value)
    return f"{value:g}"


def _scaled_value(value: float | tuple[float, ...], factor: float) -> str:
    """YAML text of ``value * factor`` (a number or a list of five)."""
    if isinstance(value, tuple):
        return "[" + ", ".join(repr(float(v) * factor) for v in value) + "]"
    return repr(float(value) * factor)


def build_points(config: str | Path, overrides: Sequence[str] = (),
                 modes: Sequence[str] = DEFAULT_MODES,
                 factors: Sequence[float] = DEFAULT_FACTORS,
                 scale: Sequence[str] = ("s1", "s2"),
                 steps: int | None = DEFAULT_STEPS) -> list[SweepPoint]:
    """Every run of the grid, each config loaded and validated up front (a bad value fails
    here, before any run, with :class:`ConfigError`)."""
    for key in scale:
        if key not in SCALABLE:
            raise ConfigError("--scale", key, f"must be one of {', '.join(SCALABLE)}")
    if not factors:
        raise ConfigError("--grid", "", "at least one factor is required")
    for f in factors:
        if not f > 0:
            raise ConfigError("--grid", f, "factors must be > 0")
    base_over = list(overrides)
    base = load_config(config, base_over)
    if steps is not None:
        if steps < 1:
            raise ConfigError("--steps", steps, "must be >= 1")
        base_over.append(f"simulation.duration={steps * base.simulation.dt!r}")
        base = load_config(config, base_over)
    points = []
    for mode in modes:
        if mode == "time":
            cfg = load_config(config, [*base_over, "trigger.mode=time"])
            points.append(SweepPoint("time", None, (), cfg))
            continue
        for f in factors:
            over = [*base_over, f"trigger.mode={mode}"]
            over += [f"trigger.{k}={_scaled_value(getattr(base.trigger, k), f)}" for k in scale]
            points.append(SweepPoint(mode, float(f), tuple(scale), load_config(config, over)))
    return points


def _row(idx: int, p: SweepPoint, followers: list, steps_done: int, stop_reason: str | None,
         wall: float) -> SweepRow:
    """The CSV row of one run from its accumulated figures of merit."""
    cfg = p.config
    steps = cfg.simulation.steps
    rms = [v for fm in followers for v in fm.tail_rms_e1]
    gaps = [v for fm in followers for v in fm.min_inter_event_s if v is not None]
    tr = cfg.trigger
    return SweepRow(
        run=idx, mode=p.mode, factor=p.factor, scaled="+".join(p.scaled), s1=_fmt(tr.s1),
        s2=_fmt(tr.s2), chi=_fmt(tr.chi), ell=_fmt(tr.ell), steps=steps, steps_done=steps_done,
        completed=int(steps_done == steps and stop_reason is None),
        wrench={f.name: int(fm.wrench_messages)
                for f, fm in zip(cfg.followers, followers, strict=True)},
        updates=[int(sum(fm.channel_updates[j] for fm in followers)) for j in range(5)],
        tail_rms_e1_max=float(max(rms)) if rms and steps_done else float("nan"),
        tail_rms_e1_mean=float(np.mean(rms)) if rms and steps_done else float("nan"),
        max_abs_e_over_kappa=float(max(max(fm.max_abs_e1_over_kappa + fm.max_abs_e2_over_kappa)
                                       for fm in followers)) if steps_done else float("nan"),
        violations=int(sum(fm.constraint_violations for fm in followers)),
        min_inter_event_s=min(gaps) if gaps else None, wall_s=wall,
        stop_reason=stop_reason or "")


def run_sweep(points: Sequence[SweepPoint], jobs: int = 2,
              progress: bool | None = None) -> list[SweepRow]:
    """Run every point as one batch of the compiled engine (scenarios as rows, parallel over
    ``jobs`` threads), keeping only the accumulated figures of merit; rows in grid order with
    the Pareto flag set. ``wall_s`` of a row is the batch's wall time shared equally."""
    import numba

    from auv_formation.engine import simulate_metrics

    if not points:
        return []
    numba.set_num_threads(max(1, min(jobs, numba.config.NUMBA_NUM_THREADS)))
    if progress is None:
        progress = sys.stderr.isatty()
    bm = simulate_metrics([p.config for p in points], progress=progress)
    share = bm.wall_s / len(points)
    rows = [_row(i, p, bm.followers[i], bm.steps_done[i], bm.stop_reasons[i], share)
            for i, p in enumerate(points)]
    for i in pareto_front(rows):
        rows[i].pareto = 1
    return rows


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


def csv_columns(rows: Sequence[SweepRow]) -> list[str]:
    """Column names, in order (the follower names come from the runs)."""
    names = list(rows[0].wrench) if rows else []
    return ["run", "mode", "factor", "scaled", "s1", "s2", "chi", "ell", "steps", "steps_done",
            "completed", *(f"wrench_{n}" for n in names), "wrench_total",
            *(f"updates_{c}" for c in DOF_NAMES), "updates_total", "tail_rms_e1_max",
            "tail_rms_e1_mean", "max_abs_e_over_kappa", "violations", "min_inter_event_s",
            "wall_s", "pareto", "stop_reason"]


def write_csv(rows: Sequence[SweepRow], path: Path) -> Path:
    """One row per run, columns :func:`csv_columns`."""
    cols = csv_columns(rows)
    with path.open("w", newline="") as fh:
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
            for k in ("tail_rms_e1_max", "tail_rms_e1_mean", "max_abs_e_over_kappa"):
                d[k] = f"{d[k]:.6g}"
            d["wall_s"] = f"{r.wall_s:.6g}"
            w.writerow([d[c] for c in cols])
    return path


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


_MARKERS = {"switching": "o", "relative": "^", "fixed": "s", "synchronous": "D", "time": "X"}


def plot_sweep(rows: Sequence[SweepRow], path: Path, steps: int, dt: float) -> Path:
    """Pareto chart: wrench messages (x) against tail RMS e1 (y, log), one marker per mode,
    the Pareto front, the config's own operating point (factor 1, switching) and the
    time-triggered baseline marked; runs that stopped early drawn hollow."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 7), layout="constrained")
    ax = fig.add_subplot()
    n_f = len(rows[0].wrench) if rows else 1
    for mode, marker in _MARKERS.items():
        rs = [r for r in rows if r.mode == mode]
        if not rs:
            continue
        good = [r for r in rs if r.completed]
        bad = [r for r in rs if not r.completed]
        sc = ax.scatter([r.wrench_total for r in good], [r.tail_rms_e1_max for r in good],
                        marker=marker, s=110 if mode == "time" else 55, label=mode,
                        zorder=5 if mode == "time" else 3)
        if bad:
            ax.scatter([r.wrench_total for r in bad], [r.tail_rms_e1_max for r in bad],
                       marker=marker, s=55, facecolors="none",
                       edgecolors=sc.get_facecolor()[0], label=f"{mode}: stopped early")
    done = [r for r in rows if r.completed]
    for (x, y), fs in _label_groups(done, n_steps=steps * n_f).items():
        ax.annotate("×" + ",".join(f"{f:g}" for f in sorted(set(fs))), (x, y), fontsize=7,
                    xytext=(5, 4), textcoords="offset points", color="0.3")
    front = [rows[i] for i in pareto_front(rows)]
    if front:
        ax.plot([r.wrench_total for r in front], [r.tail_rms_e1_max for r in front],
                color="k", lw=1.0, ls="--", drawstyle="steps-post", label="Pareto front",
                zorder=2)
    op = [r for r in rows if r.mode == "switching" and r.factor == 1.0]
    for r in op:
        ax.scatter([r.wrench_total], [r.tail_rms_e1_max], marker="*", s=320,
                   facecolors="none", edgecolors="red", lw=1.5, zorder=4,
                   label="paper's operating point (switching, config thresholds)")
    for r in (r for r in rows if r.mode == "time"):
        ax.annotate("time-triggered baseline", (r.wrench_total, r.tail_rms_e1_max),
                    xytext=(-40, 45), textcoords="offset points", ha="right", fontsize=8,
                    arrowprops={"arrowstyle": "->", "lw": 0.8})
    ax.set_yscale("log")
    ax.set_xlabel(f"wrench-topic messages, all {n_f} followers (count; time-triggered = "
                  f"{n_f * steps})")
    ax.set_ylabel("tail RMS of e1, worst follower and channel (m or rad)")
    fig.suptitle(f"Communication against accuracy over trigger modes and thresholds "
                 f"({steps} steps of {dt:g} s; labels: threshold scale factor)")
    ax.grid(alpha=0.3, which="both")
    tt = max(n_f * steps, 1)
    top = ax.secondary_xaxis("top", functions=(lambda x: 100.0 * x / tt,
                                               lambda q: q * tt / 100.0))
    top.set_xlabel("messages, % of time-triggered")
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right center", fontsize=8)
    fig.savefig(path, dpi=110)
    return path


def _markdown(rows: Sequence[SweepRow], steps: int, dt: float, path: Path) -> Path:
    doc = (__doc__ or "").split("CSV columns", 1)[1]
    lines = [f"# Sweep: {len(rows)} runs of {steps} steps (dt = {dt:g} s)", "",
             "Files: `sweep.csv` (one row per run), `sweep.png` (Pareto chart).", "",
             "## Pareto front", "",
             "| mode | factor | wrench messages | tail RMS e1 max | tail RMS e1 mean |",
             "| --- | --- | --- | --- | --- |"]
    for i in pareto_front(rows):
        r = rows[i]
        lines.append(f"| {r.mode} | {'' if r.factor is None else f'{r.factor:g}'} | "
                     f"{r.wrench_total} | {r.tail_rms_e1_max:.3g} | {r.tail_rms_e1_mean:.3g} |")
    lines += ["", "## CSV columns", "", "```text", doc.strip("\n :"), "```", ""]
    path.write_text("\n".join(lines))
    return path


def summary_text(rows: Sequence[SweepRow], steps: int, dt: float) -> str:
    """The table printed at the end of a sweep."""
    head = (f"{'run':>4} {'mode':<12}{'factor':>7}{'wrench msgs':>13}{'tail RMS e1 max':>17}"
            f"{'mean':>11}{'max|e|/k':>10}{'done':>6}{'wall s':>8}  pareto")
    lines = [f"sweep: {len(rows)} runs of {steps} steps (dt = {dt:g} s; the paper's horizon "
             "is 30000 steps, use --steps 30000 for it)", head, "-" * len(head)]
    for r in rows:
        f = "" if r.factor is None else f"{r.factor:g}"
        lines.append(f"{r.run:>4} {r.mode:<12}{f:>7}{r.wrench_total:>13}"
                     f"{r.tail_rms_e1_max:>17.3e}{r.tail_rms_e1_mean:>11.2e}"
                     f"{r.max_abs_e_over_kappa:>10.3f}{'yes' if r.completed else 'no':>6}"
                     f"{r.wall_s:>8.4f}  {'*' if r.pareto else ''}")
    return "\n".join(lines)


@dataclass(frozen=True)
class SweepOutput:
    """What :func:`sweep` wrote; ``steps`` and ``dt`` (s) of every run."""

    rows: list[SweepRow]
    csv: Path
    png: Path
    markdown: Path
    steps: int
    dt: float
    wall_s: float


def sweep(config: str | Path, out: str | Path, overrides: Sequence[str] = (),
          modes: Sequence[str] = DEFAULT_MODES, factors: Sequence[float] = DEFAULT_FACTORS,
          scale: Sequence[str] = ("s1", "s2"), steps: int | None = DEFAULT_STEPS,
          jobs: int = 2, progress: bool | None = None) -> SweepOutput:
    """Build the grid, run it, write ``sweep.csv``, ``sweep.png`` and ``sweep.md`` into
    ``out``."""
    t0 = time.perf_counter()
    points = build_points(config, overrides, modes, factors, scale, steps)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = run_sweep(points, jobs, progress)
    sim = points[0].config.simulation
    return SweepOutput(
        rows=rows, csv=write_csv(rows, out_dir / "sweep.csv"),
        png=plot_sweep(rows, out_dir / "sweep.png", sim.steps, sim.dt),
        markdown=_markdown(rows, sim.steps, sim.dt, out_dir / "sweep.md"),
        steps=sim.steps, dt=sim.dt, wall_s=time.perf_counter() - t0)
