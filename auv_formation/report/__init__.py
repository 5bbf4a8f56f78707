"""``auv-formation report``: the paper's figures and a ``report.md`` from a recorded run.

Everything is read from the bag (:func:`auv_formation.recording.read_run`), so any recording
will do. The observer comparison (Figs. 31-33) needs three runs that differ only in the
observer: by default in-process engine runs of the bag's own configuration with
``observer.kind`` changed (a lockstep ROS run is identical to the engine run, which the ROS
tests check and the report re-checks against the bag), or bags given with
``--observer-runs``.

Output directory: ``REPORT_DIR`` if given, else ``<bag>_report`` next to the bag (for
``runs/c1`` that is ``runs/c1_report``).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from auv_formation.config.parsing import ConfigError
from auv_formation.counting import count_bag
from auv_formation.outputs import write_json
from auv_formation.report.data import (
    OBSERVERS,
    ObserverTrace,
    engine_traces,
    run_view,
    thruster_tracks,
    trace_of_bag,
)
from auv_formation.report.figures import (
    fig_errors,
    fig_inputs,
    fig_trajectories,
    fig_velocities,
    fig_wrench,
)
from auv_formation.report.figures_events import fig_intervals, fig_updates
from auv_formation.report.figures_observer import (
    fig_chatter,
    fig_observer_comparison,
    fig_observer_error,
    fig_replay,
    fig_velocity_estimate,
)
from auv_formation.report.figures_thrusters import fig_thrusters
from auv_formation.report.markdown import report_markdown
from auv_formation.report.numbers import compute_numbers
from auv_formation.report.replay import replay_observers

__all__ = ["DEFAULT_FIGURES", "GIF_TITLE", "ReportOutput", "build_report", "default_out"]

#: The figures drawn by default (by their title up to a colon); ``report --all`` draws every
#: figure. Chosen for the time a report takes (issue 23: <= 10 s at load 4): matplotlib costs
#: about 0.1 CPU-s per axes, so the default is the trajectories (3 axes), the pose errors
#: against their bounds (10) and the updates per channel (2), and the thruster commands of a
#: run with thrusters; the held inputs (Figs. 12-16, 20 axes: 2.0 CPU-s on the paper bag) and
#: the inter-event intervals (Figs. 25-29, 10 log axes: 1.4 CPU-s) are drawn with ``--all``
#: (report.md gives their numbers either way).
DEFAULT_FIGURES: frozenset[str] = frozenset({
    "Fig. 1", "Figs. 2-6", "Fig. 30", "Thruster commands against their limits (N)"})

#: The animation's title in report.md (drawn with ``--all`` or ``--gif``).
GIF_TITLE = "The formation moving (leader reference and true positions, GIF)"

#: the figure jobs of the running report, inherited by forked workers (no pickling of data)
_JOBS: dict[int, list[Callable[[], Path]]] = {}


def _draw(i: tuple[int, int]) -> Path:
    return _JOBS[i[0]][i[1]]()


class Drawing:
    """Figure jobs drawn on ``processes`` forked workers while the caller goes on (each
    figure is independent; the arrays are shared copy-on-write); in this process, at
    :meth:`get`, where there is one process or the platform does not fork."""

    def __init__(self, jobs_list: list[Callable[[], Path]], processes: int) -> None:
        import multiprocessing as mp

        self.jobs, self.pool, self.result = jobs_list, None, None
        if processes > 1 and "fork" in mp.get_all_start_methods() and jobs_list:
            self.key = max(_JOBS, default=0) + 1
            _JOBS[self.key] = jobs_list  # seen by the workers forked below
            self.pool = mp.get_context("fork").Pool(min(processes, len(jobs_list)))
            self.result = self.pool.map_async(_draw, [(self.key, i) for i in
                                                      range(len(jobs_list))], chunksize=1)

    def get(self) -> list[Path]:
        if self.pool is None:
            return [fn() for fn in self.jobs]
        try:
            return self.result.get()
        finally:
            self.pool.close()
            self.pool.join()
            _JOBS.pop(self.key, None)


@dataclass(frozen=True)
class ReportOutput:
    """What :func:`build_report` wrote."""

    directory: Path
    markdown: Path
    figures: list[Path]
    json: Path
    wall_s: float


def _formation_gif(view, path: Path) -> Path:
    """The GIF (Pillow and the 3-D axes are imported only when it is drawn: ``--all``)."""
    from auv_formation.report.animation import formation_gif

    return formation_gif(view, path, frames=30)


def default_out(bag: str | Path) -> Path:
    """``<bag>_report`` beside the bag directory (or beside an ``.mcap`` file's stem)."""
    p = Path(bag)
    stem = p.stem if p.suffix == ".mcap" else p.name
    return p.with_name(f"{stem}_report")


def _log(msg: str, quiet: bool) -> None:
    if not quiet:
        print(f"report: {msg}", file=sys.stderr, flush=True)


def _observer_traces(view, observer_runs: list[str] | None, jobs: int,
                     quiet: bool) -> tuple[list[ObserverTrace], str]:
    if observer_runs:
        traces = [trace_of_bag(b) for b in observer_runs]
        kinds = [t.observer for t in traces]
        if sorted(kinds) != sorted(set(kinds)):
            raise ConfigError("--observer-runs", kinds, "each bag must use a different observer")
        traces.sort(key=lambda t: OBSERVERS.index(t.observer))
        return traces, ("From the recorded bags " + ", ".join(f"`{t.source}` ({t.observer})"
                                                             for t in traces) + ".")
    _log(f"engine runs of the bag's config with observer {', '.join(OBSERVERS)} "
         f"({view.steps} steps, in this process: the compiled engine takes well under a "
         "second per run, less than starting a worker)", quiet)
    traces = engine_traces(view.config, view.steps, 1)
    src = (f"Three in-process engine runs (`auv_formation.engine.simulate`) of the bag's own "
           f"configuration, {view.steps} steps, differing only in `observer.kind`. A lockstep "
           "ROS run gives the same states as the engine run (tests/ros/test_stack.py requires "
           "1e-9); the check below compares the engine run with the bag.")
    return traces, src


def build_report(bag: str | Path, out: str | Path | None = None,
                 baseline: str | Path | None = None, observer_runs: list[str] | None = None,
                 jobs: int = 2, quiet: bool = False, all_figures: bool = False,
                 gif: bool = False) -> ReportOutput:
    """Read ``bag``, draw its figures and write ``report.md`` and ``report.json``.

    By default the paper's headline figures (:data:`DEFAULT_FIGURES`: trajectories, pose
    errors, held inputs, inter-event intervals, updates per channel, and the thruster
    commands of a run with thrusters); ``all_figures`` draws every figure (velocities, the
    wrench, the observer's errors and estimates, its replay, Figs. 31-33 and the fluctuation
    per follower, the GIF). report.md and report.json hold the same numbers either way.

    Parameters
    ----------
    bag : a bag directory recorded by this project.
    out : output directory (default :func:`default_out`).
    baseline : a time-triggered bag of the same scenario; reductions are then against its
        measured updates instead of one update per step.
    observer_runs : bags differing only in ``observer.kind`` for Figs. 31-33 (default:
        engine runs).
    jobs : processes for drawing the figures (the engine runs stay in this process).
    all_figures : draw every figure, not only :data:`DEFAULT_FIGURES`.
    gif : draw the animation of the formation (``formation.gif``, :data:`GIF_TITLE`) beside the
        default figures (``all_figures`` draws it too).
    """
    t0 = time.perf_counter()
    out_dir = Path(out) if out else default_out(bag)
    if baseline is not None:  # a wrong baseline is refused before anything is read or written
        from auv_formation.counting import check_baseline
        from auv_formation.recording import read_run

        check_baseline(read_run(bag, signals=False), read_run(baseline, signals=False),
                       str(baseline))
    _log(f"reading {bag}", quiet)
    view = run_view(bag)
    out_dir.mkdir(parents=True, exist_ok=True)
    counts = count_bag(bag, baseline)
    _log(f"{time.perf_counter() - t0:.1f} s: bag read; drawing its figures on {jobs} "
         "processes meanwhile", quiet)
    o = out_dir
    from_bag: list[tuple[str, Callable[[], Path]]] = [
        ("Fig. 1: 3-D trajectories", lambda: fig_trajectories(view, o / "fig01_trajectories.png")),
        ("Figs. 2-6: pose errors e1 with ±κ1 and the 1 % band",
         lambda: fig_errors(view, o / "fig02-06_e1.png")),
        ("Figs. 7-11: velocities against v_d",
         lambda: fig_velocities(view, o / "fig07-11_velocity.png")),
        ("Figs. 12-16: held input u_eq against ū",
         lambda: fig_inputs(view, o / "fig12-16_inputs.png")),
        ("Held body wrench (N, N m)", lambda: fig_wrench(view, o / "wrench.png")),
        ("Figs. 17-21: observer pose error",
         lambda: fig_observer_error(view, o / "fig17-21_observer_x.png")),
        ("Figs. 22-24: estimated against true velocity",
         lambda: fig_velocity_estimate(view, o / "fig22-24_velocity_estimate.png")),
        ("Figs. 25-29: inter-event intervals",
         lambda: fig_intervals(view, o / "fig25-29_intervals.png")),
        (GIF_TITLE, lambda: _formation_gif(view, o / "formation.gif")),
    ]
    tracks = thruster_tracks(view)  # None: the run had no thrusters
    if tracks:
        from_bag.insert(5, ("Thruster commands against their limits (N)",
                            lambda: fig_thrusters(view, tracks, o / "thrusters.png")))
    if not all_figures:
        from_bag = [f for f in from_bag if f[0].split(":")[0] in DEFAULT_FIGURES
                    or (gif and f[0] == GIF_TITLE)]
    drawing = Drawing([fn for _, fn in from_bag], jobs)
    traces, source = _observer_traces(view, observer_runs, jobs, quiet)
    replay = replay_observers(view)
    numbers = compute_numbers(view, counts, traces, replay)
    _log(f"{time.perf_counter() - t0:.1f} s: observer runs and replay done", quiet)
    later: list[tuple[str, Callable[[], Path]]] = [
        ("Fig. 30: updates per channel",
         lambda: fig_updates(counts, numbers.paper, o / "fig30_updates.png")),
        ("Observer convergence from an initial error (replay)",
         lambda: fig_replay(replay, numbers.t1, view.names[0], o / "observers_replay.png")),
    ]
    for i, name in enumerate(view.names if all_figures else ()):
        later.append((f"Figs. 31-33: RSDASO, FTDO, FDO, {name}",
                      lambda i=i, name=name: fig_observer_comparison(
                          traces, i, name, view.kappa1, o / f"fig31-33_observers_{name}.png")))
        later.append((f"Observer fluctuation in closed loop, {name}",
                      lambda i=i, name=name: fig_chatter(
                          traces, i, name, o / f"observers_chatter_{name}.png")))
    if not all_figures:
        later = [f for f in later if f[0].split(":")[0] in DEFAULT_FIGURES]
    second = Drawing([fn for _, fn in later], jobs)  # on its own workers, beside the first
    later_done = list(zip([t for t, _ in later], second.get(), strict=True))
    drawn = list(zip([t for t, _ in from_bag], drawing.get(), strict=True))
    # the paper's order, the animation (drawn only with all_figures) last
    gif = [d for d in drawn if d[1].suffix == ".gif"]
    figs = [d for d in drawn if d[1].suffix != ".gif"] + later_done + gif
    md = report_markdown(view, numbers, figs, out_dir, source, all_figures)
    js = out_dir / "report.json"
    write_json(js, numbers.to_json())
    wall = time.perf_counter() - t0
    _log(f"wrote {md} and {len(figs)} figures in {wall:.1f} s", quiet)
    return ReportOutput(directory=out_dir, markdown=md, figures=[p for _, p in figs], json=js,
                        wall_s=wall)
