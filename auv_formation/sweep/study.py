"""``auv-formation sweep``: build the grid, run it and write ``sweep.csv``, ``sweep.png`` and
``sweep.md`` (:mod:`auv_formation.sweep`)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from auv_formation.sweep.chart import plot_sweep
from auv_formation.sweep.grid import (
    DEFAULT_FACTORS,
    DEFAULT_MESSAGE_DESIGN,
    DEFAULT_MODES,
    DEFAULT_STEPS,
    DEFAULT_TOLERANCE_FACTORS,
    build_points,
)
from auv_formation.sweep.rows import SweepRow
from auv_formation.sweep.run import run_sweep
from auv_formation.sweep.table import markdown, write_csv

__all__ = ["SweepOutput", "sweep"]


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
          jobs: int = 2, progress: bool | None = None,
          tolerance_factors: Sequence[float] = DEFAULT_TOLERANCE_FACTORS,
          message_design: Sequence[str] = DEFAULT_MESSAGE_DESIGN) -> SweepOutput:
    """Build the grid, run it, write ``sweep.csv``, ``sweep.png`` and ``sweep.md`` into
    ``out``."""
    t0 = time.perf_counter()
    points = build_points(config, overrides, modes, factors, scale, steps, tolerance_factors,
                          message_design)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = run_sweep(points, jobs, progress)
    sim = points[0].config.simulation
    return SweepOutput(
        rows=rows, csv=write_csv(rows, out_dir / "sweep.csv"),
        png=plot_sweep(rows, out_dir / "sweep.png", sim.steps, sim.dt),
        markdown=markdown(rows, sim.steps, sim.dt, out_dir / "sweep.md"),
        steps=sim.steps, dt=sim.dt, wall_s=time.perf_counter() - t0)
