"""``auv-formation params``: the ROS 2 params file of a scenario's graph (docs/ros.md,
"Parameters"), for ``--ros-args --params-file FILE`` and launch files."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from auv_formation.outputs import check_new_dir, check_output_file, write_text

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``params`` subcommand and its flags."""
    p = sub.add_parser("params", help="write the ROS 2 params file of a scenario's nodes")
    p.add_argument("config", help="scenario YAML file (e.g. config/paper.yaml)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value (repeatable); written to the file's set "
                        "parameter, the config file itself is not changed")
    p.add_argument("--bag", help="the bag directory the recorder will create (new)")
    p.add_argument("--out", required=True, metavar="FILE", help="params file to write (YAML)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the scenario with its overrides, write its params file."""
    from auv_formation.config import load_config
    from auv_formation.ros.params_file import params_yaml

    check_new_dir("--bag", args.bag, inputs={"CONFIG": args.config})
    check_output_file("--out", args.out, inputs={"CONFIG": args.config, "--bag": args.bag},
                      bag_dirs=("--bag",))
    cfg = load_config(args.config, list(args.overrides))  # the nodes will load the same
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)  # checked: it can be created
    write_text(args.out, params_yaml(cfg, args.config, list(args.overrides), args.bag))
    print(f"params: wrote {args.out} ({cfg.name}: {len(cfg.followers)} followers, "
          f"{len(args.overrides)} overrides)", file=sys.stderr)
    return 0
