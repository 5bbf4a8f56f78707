"""``auv-formation sweep``: communication against accuracy over trigger modes and thresholds.

In-process engine runs of one scenario over the trigger modes ``switching``, ``relative``,
``fixed`` and ``synchronous`` times a grid of threshold scale factors (the thresholds named by
``scale``, by default ``s1`` and ``s2``, multiplied by each factor; factor 1 is the config's
own operating point, for ``config/paper.yaml`` the paper's s1 = s2 = 0.01, chi = 0.1), plus
one time-triggered run; then every design beyond the paper (docs/choices.md): the
whole-message modes ``vector``, ``integral``, ``dynamic`` and ``lyapunov`` with the
``message_design`` settings (by default those of ``config/efficient.yaml``: the exact-hold
implicit observer, the held law, the coupling cap, the mismatch cap and its tolerance) times a
grid of factors on that ``trigger.tolerance``, and one *fair baseline*: time-triggered control
with the design's observer and the paper's law (19), (23) (no hold, the paper's cross term;
for the paper's family the config's own time-triggered run is its fair baseline). Each run is
scored by its wrench-topic messages (x), its tail RMS of e1 (y) and that error's ratio to the
fair baseline of its observer; the Pareto chart (which marks the fair baselines) and a CSV
are written to the output directory. Runs that share the observer and the law's options run as one
batch of the compiled engine.

The default horizon is 10,000 steps (100 s at dt = 0.01 s), not the paper's 30,000, so the
default sweep is quick; ``--steps 30000`` gives the full run (every run is a row of one batch
of the compiled engine).

The package, one job a module: :mod:`~auv_formation.sweep.grid` (the grid of runs),
:mod:`~auv_formation.sweep.rows` (a run's row and the scores across rows: Pareto front, ratio
to the fair baseline), :mod:`~auv_formation.sweep.run` (the grid run as batches of the engine),
:mod:`~auv_formation.sweep.table` (``sweep.csv``, whose columns it describes, ``sweep.md`` and
the printed table), :mod:`~auv_formation.sweep.chart` (``sweep.png``) and
:mod:`~auv_formation.sweep.study` (all of it, for ``auv-formation sweep``). This facade only
hands their names on.
"""

from __future__ import annotations

from auv_formation.sweep.chart import plot_sweep
from auv_formation.sweep.grid import (
    DEFAULT_FACTORS,
    DEFAULT_MESSAGE_DESIGN,
    DEFAULT_MODES,
    DEFAULT_STEPS,
    DEFAULT_TOLERANCE_FACTORS,
    PAPER_LAW,
    SCALABLE,
    SweepPoint,
    build_points,
)
from auv_formation.sweep.rows import SweepRow, pareto_front, set_fair_ratios
from auv_formation.sweep.run import run_sweep
from auv_formation.sweep.study import SweepOutput, sweep
from auv_formation.sweep.table import csv_columns, summary_text, write_csv

__all__ = [
    "DEFAULT_FACTORS",
    "DEFAULT_MESSAGE_DESIGN",
    "DEFAULT_MODES",
    "DEFAULT_STEPS",
    "DEFAULT_TOLERANCE_FACTORS",
    "PAPER_LAW",
    "SCALABLE",
    "SweepOutput",
    "SweepPoint",
    "SweepRow",
    "build_points",
    "csv_columns",
    "pareto_front",
    "plot_sweep",
    "run_sweep",
    "set_fair_ratios",
    "summary_text",
    "sweep",
    "write_csv",
]
