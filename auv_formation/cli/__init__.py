"""``auv-formation``: the command line, one module per subcommand.

=====================  ============================================================
``simulate``           one scenario in-process (no ROS)
``launch``             the scenario as ROS 2 nodes, recorded to MCAP and counted
``bench``              the engine and the ROS stack against the bare-DDS floor
``recover``            salvage a damaged or unfinished bag
``discovery_server``   Fast DDS's discovery server (several machines)
``count``              message counts and Table 1 from a bag
``params``             the ROS 2 params file of a scenario's nodes
``report``             the paper's figures and report.md from a bag
``sweep``              trigger modes x thresholds: messages against error
``montecarlo``         robustness study over initial states, disturbances, model error
=====================  ============================================================

A configuration problem prints one line (``config error: key = value: rule``) and exits 2
(:data:`~auv_formation.cli.common.EXIT_CONFIG`); each module's ``add_parser`` adds its
subcommand with ``func=run``.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence

from auv_formation.cli import (
    bench,
    count,
    discovery_server,
    launch,
    montecarlo,
    params,
    recover,
    report,
    simulate,
    sweep,
)
from auv_formation.cli.common import EXIT_CONFIG
from auv_formation.cli_args import Parser
from auv_formation.config.parsing import ConfigError

__all__ = ["build_parser", "join_negative_values", "main"]

#: The subcommands, in the order ``--help`` lists them.
COMMANDS = (simulate, launch, bench, recover, discovery_server, count, params, report,
            sweep, montecarlo)


def build_parser() -> argparse.ArgumentParser:
    """The ``auv-formation`` parser: one subcommand per module of this package."""
    parser = Parser(
        prog="auv-formation",
        description="Event-triggered fixed-time multi-AUV formation control "
                    "(Chen, Wang & Wang 2025) in-process and on ROS 2.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


# -- a flag's value that starts with '-' (cli-messages): --noise -0.01,0.5, --margin -1e-3
_NEGATIVE = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _value_flags(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string (of the parser and its subcommands) that takes one value."""
    flags: set[str] = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                flags |= _value_flags(sub)
        elif action.option_strings and action.nargs is None:
            flags.update(o for o in action.option_strings if o.startswith("--"))
    return flags


def join_negative_values(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
    """``--flag -0.01,0.5`` as ``--flag=-0.01,0.5`` for the flags that take a value: argparse
    reads a word starting with '-' as an option unless it is a plain negative number, so a
    negative pair or an exponent would be 'expected one argument'; the value then meets its
    own rule."""
    flags = _value_flags(parser)
    out: list[str] = []
    i = 0
    argv = list(argv)
    while i < len(argv):
        a = argv[i]
        if a in flags and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(join_negative_values(parser, argv))
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    args.argv = argv  # montecarlo's resume hint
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
