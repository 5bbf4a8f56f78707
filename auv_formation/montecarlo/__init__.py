"""Monte Carlo robustness study over initial states, disturbances, model error, sensor noise
and the link (README "Robustness").

``auv-formation montecarlo CONFIG --runs N --seed S --out DIR`` draws N runs with seeds
S .. S+N-1 (:mod:`~auv_formation.montecarlo.draws`), runs them as the rows of batch-engine calls
(:mod:`~auv_formation.montecarlo.study`, in-process or on a Dask cluster) and writes
``montecarlo.csv`` (:mod:`~auv_formation.montecarlo.rows`), the figures
(:mod:`~auv_formation.montecarlo.figures`), ``montecarlo.json`` and ``montecarlo.md``
(:mod:`~auv_formation.montecarlo.summary`). Run ``S + i`` alone:
``auv-formation simulate CONFIG --seed S+i`` with the same ``--set`` and draw flags. Rows
reach the CSV as their chunk finishes; a study that stopped early is finished by the same
command with ``--resume`` (:mod:`~auv_formation.montecarlo.resume`).

This facade only hands names on: the study's run is :func:`~auv_formation.montecarlo.run.
montecarlo`, the command that reruns one of its runs :mod:`~auv_formation.montecarlo.reproduce`.
"""

from __future__ import annotations

from auv_formation.montecarlo.reproduce import draw_flags, reproduce_command
from auv_formation.montecarlo.run import MonteCarloOutput, montecarlo
from auv_formation.montecarlo.spec import DrawSpec

__all__ = ["DrawSpec", "MonteCarloOutput", "draw_flags", "montecarlo", "reproduce_command"]
