"""``auv-formation bench``: the engine and the ROS stack against the bare-DDS floor."""

from __future__ import annotations

import argparse
import json
import sys

from auv_formation.cli.common import EXIT_FAILED
from auv_formation.cli_args import bounded_int
from auv_formation.outputs import (
    check_output_file,
    write_json,
)

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``bench`` subcommand and its flags."""
    p = sub.add_parser("bench", help="benchmark: engine and ROS stack against the DDS floor")
    p.add_argument("--json", metavar="PATH", help="write every figure as JSON")
    p.add_argument("--repeats", type=bounded_int("--repeats", 1, 100), default=3,
                   help="repeats per figure (default 3)")
    p.add_argument("--quick", action="store_true", help="short horizons (CI smoke run)")
    p.add_argument("--no-ros", action="store_true", help="engine only")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Speed of the engine and of the ROS stack against its bare-DDS floor."""
    import os

    from auv_formation.bench import run_bench
    from auv_formation.ros.entry import check_ros_environment

    if not args.no_ros:
        check_ros_environment()
    check_output_file("--json", args.json)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    doc = run_bench(repeats=args.repeats, quick=args.quick, ros=not args.no_ros,
                    log=lambda m: print(m, file=sys.stderr, flush=True))
    if args.json:
        write_json(args.json, doc)
    print(json.dumps({"engine": {k: doc["engine"][k] for k in (
        "paper_wall_s", "steps_per_s", "batch_follower_steps_per_s")},
        "ros": {m: {n: ({k: v[k] for k in ("steps_per_s", "floor_steps_per_s")}
                        if "failed" not in v else {"failed": len(v["failed"])})
                    for n, v in d.items()} for m, d in doc.get("ros", {}).items()}},
        indent=2))
    lost = [f"{m} N = {n}" for m, d in doc.get("ros", {}).items() for n, v in d.items()
            if "failed" in v] + [f"the {k} study" for k, v in doc.get("studies", {}).items()
                                 if "failed" in v]
    if lost:
        print(f"bench: not measured (failed twice): {', '.join(lost)}; every other figure is "
              "above" + (f" and in {args.json}" if args.json else ""), file=sys.stderr)
        return EXIT_FAILED
    return 0
