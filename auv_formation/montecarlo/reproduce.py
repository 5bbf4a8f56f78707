"""The command line that reruns one run of a Monte Carlo study alone: its draw flags
(``auv-formation simulate CONFIG --seed S+i`` with the study's ``--set`` and draw flags gives
run ``S + i`` of :func:`auv_formation.montecarlo.run.montecarlo`)."""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from pathlib import Path

from auv_formation.montecarlo.spec import DrawSpec

__all__ = ["draw_flags", "reproduce_command"]


def draw_flags(spec: DrawSpec) -> list[str]:
    """The command-line flags that give ``spec`` (``repr`` floats: exact)."""
    flags = ["--model-error", repr(spec.model_error)]
    if spec.model_draw != "uniform":
        flags += ["--model-draw", spec.model_draw]
    flags += ["--disturbance-scale", f"{spec.scale_low!r},{spec.scale_high!r}",
              "--velocity", f"{spec.velocity_linear!r},{spec.velocity_angular!r}"]
    if not spec.phases:
        flags.append("--no-phases")
    if spec.margin:
        flags += ["--margin", repr(spec.margin)]
    if spec.pose_noise is not None:
        flags += ["--noise", f"{spec.pose_noise[0]!r},{spec.pose_noise[1]!r}"]
    return flags


def reproduce_command(config: str | Path, overrides: Sequence[str], spec: DrawSpec,
                      seed: str | int = "S") -> str:
    """``auv-formation simulate ...`` that runs one run of the study alone."""
    parts = ["auv-formation", "simulate", str(config)]
    for o in overrides:
        parts += ["--set", o]
    parts += ["--seed", str(seed), *draw_flags(spec)]
    return " ".join(shlex.quote(p) if p != "S" else p for p in parts)
