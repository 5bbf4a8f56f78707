"""The Monte Carlo study's run: draw, run, and write every output of
``auv-formation montecarlo`` (the package's docstring, :mod:`auv_formation.montecarlo`, gives
the whole path)."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from auv_formation.montecarlo.reproduce import reproduce_command
from auv_formation.montecarlo.spec import DEFAULT_CHUNK, DEFAULT_STALL_S, DrawSpec
from auv_formation.outputs import write_json

if TYPE_CHECKING:
    from auv_formation.montecarlo.study import StudyResult

__all__ = ["MonteCarloOutput", "montecarlo"]


@dataclass(frozen=True)
class MonteCarloOutput:
    """What :func:`montecarlo` wrote, and its rows and costs."""

    study: StudyResult
    summary: dict
    csv: Path
    figures: list[Path]
    json: Path
    markdown: Path
    wall_s: float


def montecarlo(config: str | Path, out: str | Path, runs: int, seed: int = 0,
               spec: DrawSpec | None = None, overrides: Sequence[str] = (),
               chunk: int = DEFAULT_CHUNK, jobs: int = 2, scheduler: str | None = None,
               progress: bool | None = None, log: Callable[[str], None] | None = None,
               stall_s: float = DEFAULT_STALL_S, resume: bool = False) -> MonteCarloOutput:
    """Run the study and write ``montecarlo.csv``, ``settling.png``, ``histograms.png``,
    ``constraints.png``, ``montecarlo.json`` and ``montecarlo.md`` into ``out``.

    The CSV gets each chunk's rows as the chunk finishes (:mod:`~auv_formation.montecarlo.
    resume`), so a study that stops early (a lost cluster, an interrupt) keeps them;
    ``resume``: run only the seeds that ``out``'s CSV of the same study does not hold yet. The
    outputs are the same bytes as an uninterrupted study's (the times aside)."""
    import numpy as np

    from auv_formation.config import load_config
    from auv_formation.config.dump import config_to_dict
    from auv_formation.montecarlo.figures import plot_constraints, plot_histograms, plot_settling
    from auv_formation.montecarlo.resume import StudyLog, study_identity
    from auv_formation.montecarlo.rows import csv_columns
    from auv_formation.montecarlo.study import code_digest, run_study
    from auv_formation.montecarlo.summary import aggregate, write_markdown
    from auv_formation.theory import theorem1_bound

    t0 = time.perf_counter()
    spec = (spec or DrawSpec()).check()
    cfg = load_config(config, list(overrides))
    seeds = list(range(seed, seed + runs))
    out_dir = Path(out)
    names = [f.name for f in cfg.followers]
    study_log = StudyLog(out_dir, study_identity(config_to_dict(cfg), spec.to_dict(), seed,
                                                 csv_columns(names, cfg.thrusters.enabled),
                                                 code_digest()),
                         seeds, resume)
    if resume and log is not None:
        log(f"montecarlo: resuming: {study_log.resumed} of {runs} runs already in "
            f"{study_log.csv}, {runs - study_log.resumed} to run")
    have = study_log.done_seeds
    todo = [(i, s) for i, s in enumerate(seeds) if s not in have]
    res = run_study(cfg, spec, [s for _, s in todo], chunk=chunk, jobs=jobs,
                    scheduler=scheduler, progress=progress, log=log, stall_s=stall_s,
                    runs=[i for i, _ in todo], on_chunk=lambda c: study_log.append(c.rows))
    rows = study_log.finish()
    res.rows = rows  # the whole study's rows, those of an earlier invocation included
    steps = cfg.simulation.steps
    csv_path = study_log.csv
    o = cfg.observer
    t1 = theorem1_bound(o.mu, o.eps, o.a_bar, o.b_bar)
    summary = aggregate(rows, names, steps, t1)
    noise = np.broadcast_to(np.asarray(spec.noise_std(cfg), dtype=float), (5,))
    title = (f"{cfg.name}: {runs} runs, trigger {cfg.trigger.mode}, pose "
             f"{cfg.controller.pose}, pose noise {noise[:3].max():.3g} m / "
             f"{np.degrees(noise[3:].max()):.3g}°, model error ±{spec.model_error:g} "
             f"({spec.model_draw})")
    figures = [
        plot_settling(rows, names, t1, cfg.simulation.duration, out_dir / "settling.png",
                      title),
        plot_histograms(rows, names, steps, out_dir / "histograms.png", title),
        plot_constraints(rows, names, out_dir / "constraints.png", title),
    ]
    doc = {
        "config": str(config), "config_name": cfg.name, "overrides": list(overrides),
        "seeds": [seed, seed + runs - 1], "runs": runs, "steps": steps,
        "dt": cfg.simulation.dt, "trigger": cfg.trigger.mode, "pose": cfg.controller.pose,
        "draws": spec.to_dict(), "reproduce": reproduce_command(config, overrides, spec),
        "wall_s": res.wall_s, "engine_s": res.engine_s, "draw_s": res.draw_s,
        "cpu_s": res.cpu_s, "chunks": res.chunks, "chunk": chunk, "jobs": jobs,
        "scheduler": scheduler, "hosts": res.hosts, "workers": res.workers,
        "resumed_runs": study_log.resumed, "summary": summary,
    }
    json_path = out_dir / "montecarlo.json"
    write_json(json_path, doc)
    md = write_markdown(doc, out_dir / "montecarlo.md")
    return MonteCarloOutput(study=res, summary=summary, csv=csv_path, figures=figures,
                            json=json_path, markdown=md, wall_s=time.perf_counter() - t0)
