"""``auv-formation simulate``: one scenario in-process (no ROS), its table and summary JSON."""

from __future__ import annotations

import argparse
import sys

from auv_formation.cli.common import EXIT_FAILED, memory_key
from auv_formation.cli_args import config_args, load_from_args
from auv_formation.outputs import (
    check_output_file,
    write_json,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``simulate`` subcommand and its flags."""
    p = sub.add_parser("simulate", help="run a scenario in-process (no ROS)")
    config_args(p)
    p.add_argument("--summary-json", metavar="PATH", help="write the run summary as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    from auv_formation.cli.montecarlo import add_draw_args

    add_draw_args(p, for_simulate=True)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the scenario in-process; print the table; optionally write the summary JSON."""
    import numpy as np

    from auv_formation.budget import check_memory, engine_bytes
    from auv_formation.compile import ensure_compiled, flavoured
    from auv_formation.engine import simulate
    from auv_formation.metrics import run_metrics, summary_dict
    from auv_formation.tables import metrics_table

    check_output_file("--summary-json", args.summary_json, inputs={"CONFIG": args.config})
    cfg = load_from_args(args)
    from auv_formation.cli.montecarlo import seeded_row, seeded_run, seeded_text

    seeded = seeded_run(cfg, args)  # --seed S: run S of a montecarlo study, alone
    check_memory(cfg, engine_bytes(cfg), "the in-process run's per-step record",
                 key=memory_key(args))
    ensure_compiled(*flavoured(("engine", "kinematics"), [cfg]))
    with np.errstate(all="ignore"):  # a diverging run stops with its reason, not warnings
        result = simulate(cfg if seeded is None else seeded[0],
                          progress=None if not args.no_progress else False)
    header = (f"{cfg.name}: {result.steps_done} of {result.steps} steps, dt {result.dt:g} s, "
              f"trigger {result.trigger}, observer {result.observer}, transport "
              f"{result.transport}; wall {result.wall_s:.2f} s")
    mc = None
    if seeded is not None:  # the run's row of the montecarlo study, and its draws
        row = seeded_row(seeded)
        mc = {"draws": seeded[2].to_dict(), "row": row}
    if result.steps_done == 0:  # nothing ran: there is nothing to take metrics of
        print(header)
        if mc is not None:
            print(seeded_text(seeded, mc["row"]))
        if args.summary_json:
            write_json(args.summary_json, {**summary_dict(result, []),
                                            **({"montecarlo": mc} if mc else {})})
        print(f"run stopped at step 0: {result.stop_reason or 'no step completed'}",
              file=sys.stderr)
        return EXIT_FAILED
    m = cfg.metrics
    with np.errstate(all="ignore"):
        metrics = run_metrics(result, m.observer_band_x, m.observer_band_v, m.tail_fraction)
    print(metrics_table(metrics, header))
    summary = summary_dict(result, metrics)
    if mc is not None:
        print(seeded_text(seeded, mc["row"]))
        summary["montecarlo"] = mc
    if args.summary_json:
        write_json(args.summary_json, summary)
    if result.stop_reason:
        print(f"run stopped: {result.stop_reason}", file=sys.stderr)
        return EXIT_FAILED
    return 0
