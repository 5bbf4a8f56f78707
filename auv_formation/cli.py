"""``auv-formation``: the command line. Each subcommand is a thin wrapper over a module.

A configuration problem prints one line (``config error: key = value: rule``) and exits 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from auv_formation.config_loader import ConfigError

__all__ = ["main"]

EXIT_CONFIG = 2


def _config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", help="scenario YAML file (e.g. config/paper.yaml)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set trigger.mode=time "
                        "--set followers[0].kappa1=1.5 (repeatable)")
    p.add_argument("--trigger", choices=("switching", "relative", "fixed", "synchronous",
                                         "time"), help="shortcut for --set trigger.mode=...")
    p.add_argument("--observer", choices=("rsdaso", "fdo", "ftdo"),
                   help="shortcut for --set observer.kind=...")
    p.add_argument("--steps", type=int, help="run only this many steps (sets duration)")


def load_from_args(args: argparse.Namespace):
    """The validated config named on the command line, with every override applied."""
    from auv_formation.config import load_config

    overrides = list(args.overrides)
    if args.trigger:
        overrides.append(f"trigger.mode={args.trigger}")
    if args.observer:
        overrides.append(f"observer.kind={args.observer}")
    cfg = load_config(args.config, overrides)
    if args.steps is not None:
        if args.steps < 1:
            raise ConfigError("--steps", args.steps, "must be >= 1")
        overrides.append(f"simulation.duration={args.steps * cfg.simulation.dt!r}")
        cfg = load_config(args.config, overrides)
    return cfg


def _write_json(path: str, doc: object) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(doc, indent=2) + "\n")


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run the scenario in-process; print the table; optionally write the summary JSON."""
    from auv_formation.engine import simulate
    from auv_formation.metrics import run_metrics, summary_dict
    from auv_formation.tables import metrics_table

    cfg = load_from_args(args)
    result = simulate(cfg, progress=None if not args.no_progress else False)
    m = cfg.metrics
    metrics = run_metrics(result, m.observer_band_x, m.observer_band_v, m.tail_fraction)
    header = (f"{cfg.name}: {result.steps_done} of {result.steps} steps, dt {result.dt:g} s, "
              f"trigger {result.trigger}, observer {result.observer}, transport "
              f"{result.transport}; wall {result.wall_s:.2f} s")
    print(metrics_table(metrics, header))
    if args.summary_json:
        _write_json(args.summary_json, summary_dict(result, metrics))
    if result.stop_reason:
        print(f"run stopped: {result.stop_reason}", file=sys.stderr)
        return 1
    return 0


def _print_count(bag: str, baseline: str | None, json_path: str | None) -> int:
    from auv_formation.counting import count_bag, table1_text, topics_text

    report = count_bag(bag, baseline)
    print(topics_text(report))
    if report.followers:
        print()
        print(table1_text(report))
    if json_path:
        _write_json(json_path, report.to_json())
    return 1 if report.problems else 0


def cmd_launch(args: argparse.Namespace) -> int:
    """Run the scenario on ROS 2 (processes or composed), record, count."""
    from auv_formation.ros.launch import launch

    cfg = load_from_args(args)
    mode = "composed (one process)" if args.composed else "separate processes"
    print(f"{cfg.name}: {cfg.simulation.steps} steps, {len(cfg.followers)} followers, "
          f"trigger {cfg.trigger.mode}, transport {cfg.transport.mode}; {mode}",
          file=sys.stderr)
    result = launch(cfg, args.bag, composed=args.composed, only=args.only,
                    executor=args.executor)
    print(f"launch: {result.message}; wall {result.wall_s:.2f} s; exit codes "
          + ", ".join(f"{k}={v}" for k, v in result.returncodes.items()), file=sys.stderr)
    code = result.code
    if args.bag and Path(args.bag, "metadata.yaml").exists() and not args.no_count:
        counted = _print_count(args.bag, None, args.count_json)
        code = code or counted
    return code


def cmd_count(args: argparse.Namespace) -> int:
    """Messages per topic, updates per channel, three-way agreement, Table 1."""
    from auv_formation.bag.reader import BagError

    try:
        return _print_count(args.bag, args.baseline, args.json)
    except BagError as exc:
        print(f"count: {exc}", file=sys.stderr)
        return 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="auv-formation",
        description="Event-triggered fixed-time multi-AUV formation control "
                    "(Chen, Wang & Wang 2025) in-process and on ROS 2.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("simulate", help="run a scenario in-process (no ROS)")
    _config_args(p)
    p.add_argument("--summary-json", metavar="PATH", help="write the run summary as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("launch", help="run a scenario as ROS 2 nodes, record a bag, count")
    _config_args(p)
    p.add_argument("--bag", help="bag directory to create (required if the recorder runs here)")
    p.add_argument("--composed", action="store_true",
                   help="all nodes in one process on one executor (faster)")
    p.add_argument("--only", action="append", metavar="NODES",
                   help="start only some nodes here: plant, leader, recorder, follower:NAME, "
                        "observer:NAME, controller:NAME (repeatable, or comma-separated)")
    p.add_argument("--executor", choices=("single", "events"),
                   help="rclpy executor (default: events, rclpy.experimental.EventsExecutor)")
    p.add_argument("--count-json", metavar="PATH", help="write the count report as JSON")
    p.add_argument("--no-count", action="store_true", help="do not count the bag afterwards")
    p.set_defaults(func=cmd_launch)

    p = sub.add_parser("count", help="count messages and updates in a bag")
    p.add_argument("bag", help="bag directory (or .mcap file)")
    p.add_argument("--baseline", metavar="DIR", help="a time-triggered bag to compare with")
    p.add_argument("--json", metavar="PATH", help="write the report as JSON")
    p.set_defaults(func=cmd_count)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "only", None):
        args.only = [x for item in args.only for x in item.split(",") if x]
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
