"""``auv-formation report``: the paper's figures and report.md from a bag."""

from __future__ import annotations

import argparse
import sys
import time

from auv_formation.cli.common import EXIT_FAILED
from auv_formation.cli_args import bounded_int
from auv_formation.outputs import (
    bag_inputs,
    check_output_dir,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``report`` subcommand and its flags."""
    p = sub.add_parser("report", help="figures and report.md from a bag")
    p.add_argument("bag", help="bag directory recorded by this project")
    p.add_argument("--out", metavar="REPORT_DIR",
                   help="output directory (default: <bag>_report next to the bag)")
    p.add_argument("--baseline", metavar="DIR",
                   help="a time-triggered bag of the same scenario to count reductions against")
    p.add_argument("--observer-runs", nargs=3, metavar="BAG",
                   help="three bags differing only in observer.kind (rsdaso, ftdo, fdo) for "
                        "Figs. 31-33 (default: in-process engine runs of the bag's config)")
    p.add_argument("--jobs", type=bounded_int("--jobs", 1, 256, why=" (worker processes)"),
                   default=2, help="processes for the engine runs")
    p.add_argument("--all", action="store_true", dest="all_figures",
                   help="draw every figure (velocities, wrench, observer figures, Figs. 31-33, "
                        "the GIF); by default only the headline ones")
    p.add_argument("--gif", action="store_true",
                   help="also draw formation.gif, the formation moving (from the bag)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Figures and report.md from a bag (any recording of this project)."""
    t0 = time.perf_counter()
    from auv_formation.bag.reader import BagError
    from auv_formation.compile import ensure_compiled, flavoured
    from auv_formation.report import build_report, default_out

    # the default (<bag>_report beside the bag, or beside a file's stem) is checked too
    check_output_dir("--out", args.out or default_out(args.bag), inputs={
        **bag_inputs("BAG", args.bag), **bag_inputs("--baseline", args.baseline),
        **bag_inputs("--observer-runs", args.observer_runs)},
        writes=("report.md", "report.json"))
    try:
        from auv_formation.recording import read_run

        run = read_run(args.bag)  # with its signals: the report's own reading is this one
        done = (run.run or {}).get("steps_done", run.steps)
        if run.steps == 0 or done == 0:
            print(f"report: {args.bag} holds no completed step (the run stopped at step 0: "
                  f"{(run.run or {}).get('reason') or 'no reason recorded'}); nothing to plot",
                  file=sys.stderr)
            return EXIT_FAILED
        # the report runs the engine (Figs. 31-33) and the observer replay
        ensure_compiled(*flavoured(("engine", "replay", "kinematics"),
                                   [run.config] if run.config is not None else []))
        out = build_report(args.bag, args.out, args.baseline, args.observer_runs,
                           jobs=args.jobs, all_figures=args.all_figures, gif=args.gif)
    except BagError as exc:
        print(f"report: {exc}", file=sys.stderr)
        return 2
    total = time.perf_counter() - t0  # the bag is read (and checked) before build_report
    print(f"report: {out.markdown} ({len(out.figures)} figures) in {total:.1f} s (reading "
          f"the bag and loading the kernels {total - out.wall_s:.1f} s, the report "
          f"{out.wall_s:.1f} s)")
    return 0
