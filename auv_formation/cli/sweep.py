"""``auv-formation sweep``: trigger modes x threshold factors, messages against error."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from auv_formation.cli.common import EXIT_FAILED, split_items
from auv_formation.cli_args import bounded_int
from auv_formation.config.parsing import ConfigError
from auv_formation.outputs import (
    check_output_dir,
)
from auv_formation.triggers.registry import ALL_MODES

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The ``sweep`` subcommand and its flags."""
    p = sub.add_parser("sweep", help="trigger modes x thresholds: messages against error")
    p.add_argument("config", help="scenario YAML file (e.g. config/paper.yaml)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value of every run (repeatable)")
    p.add_argument("--steps", type=bounded_int("--steps", 1), default=10_000,
                   help="steps per run (default 10000 = 100 s; the paper's horizon is 30000)")
    p.add_argument("--grid", metavar="FACTORS",
                   help="comma-separated scale factors for the thresholds (default "
                        "0.25,1,4,16,64; 1 = the config's own values)")
    p.add_argument("--scale", default="s1,s2", metavar="KEYS",
                   help="thresholds the factors multiply: comma-separated from s1, s2, chi, ell "
                        "(default s1,s2)")
    p.add_argument("--modes", action="append", metavar="MODES",
                   help="trigger modes to sweep (default: every mode, "
                        f"{', '.join(ALL_MODES)}; the time-triggered one runs once, and once "
                        "more with the whole-message modes' design)")
    p.add_argument("--tolerance-grid", metavar="FACTORS",
                   help="comma-separated factors on trigger.tolerance for the whole-message "
                        "modes (default 0.25,0.5,1,2,4)")
    p.add_argument("--message-design", metavar="KEY=VALUE,...",
                   help="overrides the whole-message modes (and one more time-triggered run) "
                        "are swept with (default observer.switch=implicit,controller.hold=0.1;"
                        " 'none': the config's own)")
    p.add_argument("--jobs", type=bounded_int("--jobs", 1, 256, why=" (worker processes)"),
                   default=2, help="worker processes (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _floats(text: str, flag: str = "--grid") -> list[float]:
    import math

    items = split_items(flag, text) or []
    try:
        values = [float(x) for x in items]
    except ValueError:
        raise ConfigError(flag, text, "must be comma-separated numbers") from None
    for v in values:
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(flag, text, f"factors must be finite and > 0 (got {v!r})")
    return values


def _stops_at_step_0(config: str, overrides: list[str], modes: Sequence[str],
                     kind: str | None = None) -> str | None:
    """The stop reason if the scenario's first step fails in one of ``modes`` (a run with no
    completed step has no metrics), else None. One step per mode: milliseconds, with the
    kernels of the kind ``kind`` (those of the sweep's batches; default: each run's own)."""
    from dataclasses import replace

    import numpy as np

    from auv_formation.config import load_config
    from auv_formation.engine import simulate
    from auv_formation.scenario import build_scenario

    for mode in modes:
        cfg = load_config(config, [*overrides, f"trigger.mode={mode}"])
        # the swept config (its rules checked against the swept horizon), cut to one step
        one = replace(cfg, simulation=replace(cfg.simulation, duration=cfg.simulation.dt))
        with np.errstate(all="ignore"):
            r = simulate(build_scenario(one, validate_config=False), progress=False,
                         signals=(), kind=kind)
        if r.steps_done == 0:
            return f"trigger {mode}: {r.stop_reason or 'no step completed'}"
    return None


# -- sweep's own flags (cli-messages): what the sweep sets per run cannot also be given
#: keys the sweep sets in every run, and the flag that sets them
_SWEPT = {"trigger.mode": "--modes picks the modes",
          "trigger.tolerance": "--tolerance-grid multiplies the config's trigger.tolerance",
          "simulation.duration": "--steps sets the horizon"}


def _override_key(flag: str, item: str) -> str:
    key, eq, _ = item.partition("=")
    if not eq or not key.strip():
        raise ConfigError(flag, item, "each item must look like key=value (e.g. "
                          "observer.switch=implicit)" + (", or be 'none'"
                                                         if flag == "--message-design" else ""))
    return key.strip()


def _message_design(text: str) -> tuple[str, ...]:
    """``--message-design``: key=value items (or 'none'), none of them a key the sweep sets
    per run (it would be labelled in the design but replaced in every run)."""
    out = []
    for item in split_items("--message-design", [text]) or []:
        if item == "none":
            continue
        key = _override_key("--message-design", item)
        if key in _SWEPT:
            raise ConfigError("--message-design", item, f"sets {key}, which the sweep sets in "
                              f"every run ({_SWEPT[key]}); give only the observer and law "
                              "settings the whole-message modes run with")
        out.append(item)
    return tuple(out)


def _sweep_sets(overrides: Sequence[str]) -> None:
    """``sweep --set``: not a key the sweep sets per run (it would be silently replaced)."""
    for item in overrides:
        key = item.partition("=")[0].strip()  # a malformed item: apply_overrides says so
        if key in _SWEPT:
            raise ConfigError("--set", item, f"sets {key}, which the sweep sets in every run "
                              f"({_SWEPT[key]})")


def run(args: argparse.Namespace) -> int:
    """Trigger modes x threshold factors: CSV and Pareto chart of messages against error."""
    from dataclasses import replace

    from auv_formation.budget import check_memory, engine_bytes
    from auv_formation.compile import ensure_compiled, flavoured, kind_of
    from auv_formation.config import load_config, steps_override
    from auv_formation.sweep import (
        DEFAULT_FACTORS,
        DEFAULT_MESSAGE_DESIGN,
        DEFAULT_MODES,
        DEFAULT_TOLERANCE_FACTORS,
        summary_text,
        sweep,
    )
    from auv_formation.sweep.grid import check_grid

    check_output_dir("--out", args.out, inputs={"CONFIG": args.config},
                     writes=("sweep.csv", "sweep.png", "sweep.md"))
    modes = split_items("--modes", args.modes)
    for m in modes or ():
        if m not in DEFAULT_MODES:
            raise ConfigError("--modes", m, f"must be one of {', '.join(DEFAULT_MODES)}")
    scale = split_items("--scale", args.scale) or []
    factors = _floats(args.grid) if args.grid is not None else DEFAULT_FACTORS
    tol_factors = (_floats(args.tolerance_grid, "--tolerance-grid")
                   if args.tolerance_grid is not None else DEFAULT_TOLERANCE_FACTORS)
    design = DEFAULT_MESSAGE_DESIGN if args.message_design is None else \
        _message_design(args.message_design)
    _sweep_sets(args.overrides)
    check_grid(scale, factors, tol_factors)  # before anything compiles
    cfg = load_config(args.config, [*args.overrides, steps_override(
        args.config, list(args.overrides), args.steps)])
    check_memory(cfg, engine_bytes(cfg, signals=2), "each sweep run's record",
                 copies=args.jobs, key="--steps")
    # the check of step 0, then the batches: the kernels of every swept mode (kind_of)
    runs = [replace(cfg, trigger=replace(cfg.trigger, mode=m)) for m in modes or DEFAULT_MODES]
    ensure_compiled(*flavoured(("engine", "batch"), runs, together=True))
    reason = _stops_at_step_0(args.config, [*args.overrides, steps_override(
        args.config, list(args.overrides), args.steps)], modes or DEFAULT_MODES,
        kind_of(*runs))
    if reason:
        print(f"sweep: runs would stop at step 0, with no step to take metrics of: {reason}",
              file=sys.stderr)
        return EXIT_FAILED
    res = sweep(args.config, args.out, args.overrides, modes=modes or DEFAULT_MODES,
                factors=factors, scale=scale, steps=args.steps,
                jobs=args.jobs, progress=False if args.no_progress else None,
                tolerance_factors=tol_factors, message_design=design)
    print(summary_text(res.rows, res.steps, res.dt))
    print(f"sweep: wrote {res.csv}, {res.png}, {res.markdown} in {res.wall_s:.1f} s")
    return 0
