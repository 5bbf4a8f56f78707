"""Every trigger mode with and without pose noise, and with the law fed by the observer's
estimate: one Monte Carlo study per cell, the same seeds in every cell (paired draws).

``python -m auv_formation.montecarlo.grid config/paper.yaml --runs 200 --out runs/grid``
writes each cell's study into ``DIR/<mode>-<setting>/`` and the table ``DIR/grid.md`` /
``DIR/grid.csv``: per cell, wrench messages (% of the time-triggered count, median and 95 %
over runs), tail RMS of e1 (worst follower and channel; median and 95 %), runs with a barrier
crossing, runs stopped early. Settings:

- ``exact``: no pose noise, the law uses the measured pose (the paper);
- ``noise``: pose noise of sigma ``--noise`` (default 1 cm, 0.5 deg), measured pose;
- ``noise+estimate``: the same noise, the law and trigger fed by the observer's x_hat
  (``controller.pose: estimate``);
- ``exact+estimate``: no noise, x_hat;
- ``noise+aware``, ``noise+estimate+aware``: the noisy cells with the noise-aware switching
  threshold (:mod:`~auv_formation.montecarlo.remedy`, k = ``--aware-k``) calibrated for them;
- ``exact+filter``, ``noise+filter``, ``noise+estimate+filter``: the trigger's low-pass
  (``trigger.filter = --filter`` s) with the whole-message rules' tolerance raised to the
  pose noise (``trigger.tolerance = --filter-tolerance``; docs/choices.md, "Pose noise").

Each cell reports the tail RMS of e1 as the law sees it (with the sensor noise in it) and of
the true pose error (``eta - x0 + P``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from auv_formation.config.parsing import ConfigError
from auv_formation.montecarlo.spec import DrawSpec
from auv_formation.outputs import atomic_write, check_output_dir, write_text

__all__ = ["SETTINGS", "grid"]

#: (name, pose noise on, controller.pose, noise-aware switching threshold, trigger filter)
SETTINGS: tuple[tuple[str, bool, str, bool, bool], ...] = (
    ("exact", False, "measured", False, False), ("noise", True, "measured", False, False),
    ("noise+estimate", True, "estimate", False, False),
    ("exact+estimate", False, "estimate", False, False),
    ("noise+aware", True, "measured", True, False),
    ("noise+estimate+aware", True, "estimate", True, False),
    ("exact+filter", False, "measured", False, True),
    ("noise+filter", True, "measured", False, True),
    ("noise+estimate+filter", True, "estimate", False, True))


def _pct(rows: Sequence[dict[str, object]], n_followers: int, steps: int) -> np.ndarray:
    return np.array([100.0 * int(r["wrench_total"]) / (n_followers * steps)  # type: ignore
                     for r in rows])


def grid(config: str | Path, out: str | Path, runs: int, seed: int = 0,
         modes: Sequence[str] | None = None, noise: tuple[float, float] = (0.01, 0.5),
         spec: DrawSpec | None = None, overrides: Sequence[str] = (), jobs: int = 2,
         progress: bool | None = None, aware_k: float = 3.0,
         settings: Sequence[str] | None = None, filter_s: float = 0.1,
         filter_tolerance: float = 0.01) -> list[dict[str, object]]:
    """Run every (mode, setting) cell; write ``grid.csv`` and ``grid.md``; return the rows."""
    from auv_formation.config import load_config
    from auv_formation.montecarlo.remedy import noise_aware_thresholds
    from auv_formation.montecarlo.run import montecarlo
    from auv_formation.triggers import TRIGGER_MODES

    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = spec or DrawSpec()
    table: list[dict[str, object]] = []
    aware: dict[str, list[str]] = {}
    for mode in modes or TRIGGER_MODES:
        for name, noisy, pose, remedy, filtered in SETTINGS:
            if settings is not None and name not in settings:
                continue
            cell = replace(base, pose_noise=noise if noisy else (0.0, 0.0))
            over = [*overrides, f"trigger.mode={mode}", f"controller.pose={pose}"]
            if filtered:
                over += [f"trigger.filter={filter_s!r}", f"trigger.tolerance={filter_tolerance!r}"]
            if remedy:
                if pose not in aware:
                    p_m, a_deg = cell.pose_noise  # type: ignore[misc]
                    a = math.radians(a_deg)
                    cal = load_config(config, [*over, "sensors.pose_noise_std="
                                               f"[{p_m!r}, {p_m!r}, {p_m!r}, {a!r}, {a!r}]"])
                    aware[pose] = noise_aware_thresholds(cal, k=aware_k).overrides
                over += aware[pose]
            t0 = time.perf_counter()
            res = montecarlo(config, out_dir / f"{mode}-{name}", runs, seed, cell, over,
                             jobs=jobs, progress=progress)
            rows = res.study.rows
            n_f = len(res.summary["followers"])
            steps = int(json.loads(res.json.read_text())["steps"])
            done = [r for r in rows if int(r["completed"])]  # type: ignore[call-overload]
            pct = _pct(done, n_f, steps)
            tail = np.array([float(r["tail_rms_e1_max"]) for r in done])  # type: ignore
            true = np.array([float(r["tail_rms_true_e1_max"]) for r in done])  # type: ignore
            table.append({
                "mode": mode, "setting": name, "pose": pose,
                "aware": " ".join(aware[pose]) if remedy else "",
                "noise_m": cell.pose_noise[0], "noise_deg": cell.pose_noise[1],
                "runs": len(rows), "completed": len(done),
                "violation_runs": sum(int(r["violations"]) > 0 for r in rows),  # type: ignore
                "msgs_pct_median": float(np.median(pct)) if pct.size else float("nan"),
                "msgs_pct_p95": float(np.percentile(pct, 95)) if pct.size else float("nan"),
                "tail_rms_e1_median": float(np.median(tail)) if tail.size else float("nan"),
                "tail_rms_e1_p95": float(np.percentile(tail, 95)) if tail.size else float("nan"),
                "tail_rms_true_e1_median": float(np.median(true)) if true.size else float("nan"),
                "tail_rms_true_e1_p95": float(np.percentile(true, 95)) if true.size
                else float("nan"),
                "wall_s": time.perf_counter() - t0,
            })
            print(f"grid: {mode} {name}: messages {table[-1]['msgs_pct_median']:.1f} % "
                  f"(median), tail RMS e1 {table[-1]['tail_rms_e1_median']:.3g}, true "
                  f"{table[-1]['tail_rms_true_e1_median']:.3g} (medians), "
                  f"{table[-1]['violation_runs']} runs with violations, "
                  f"{table[-1]['wall_s']:.0f} s", file=sys.stderr, flush=True)
    _write(table, out_dir)
    return table


def _write(table: list[dict[str, object]], out_dir: Path) -> None:
    cols = list(table[0])
    with atomic_write(out_dir / "grid.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in table:
            w.writerow([repr(v) if isinstance(v, float) else v for v in (r[c] for c in cols)])
    lines = ["| trigger | setting | wrench msgs, % of steps: median (95 %) | tail RMS e1: "
             "median (95 %) | true tail RMS e1: median (95 %) | runs crossing a barrier | "
             "completed |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in table:
        lines.append(f"| {r['mode']} | {r['setting']} | {r['msgs_pct_median']:.1f} "
                     f"({r['msgs_pct_p95']:.1f}) | {r['tail_rms_e1_median']:.3g} "
                     f"({r['tail_rms_e1_p95']:.3g}) | {r['tail_rms_true_e1_median']:.3g} "
                     f"({r['tail_rms_true_e1_p95']:.3g}) | {r['violation_runs']} | "
                     f"{r['completed']} of {r['runs']} |")
    write_text(out_dir / "grid.md", "\n".join(lines) + "\n")


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m auv_formation.montecarlo.grid",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("config")
    p.add_argument("--runs", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    p.add_argument("--modes", help="comma-separated trigger modes (default: every mode)")
    p.add_argument("--noise", default="0.01,0.5", help="POS_M,ATT_DEG (default 0.01,0.5)")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--aware-k", type=float, default=3.0,
                   help="k of the noise-aware switching threshold (default 3)")
    p.add_argument("--settings", help="comma-separated settings (default: all)")
    p.add_argument("--filter", type=float, default=0.1,
                   help="trigger.filter (s) of the '+filter' settings (default 0.1)")
    p.add_argument("--filter-tolerance", type=float, default=0.01,
                   help="trigger.tolerance (m, rad) of the '+filter' settings (default 0.01)")
    p.add_argument("--margin", type=float, default=0.0,
                   help="draw e1(0) inside (1 - M) kappa (default 0)")
    a = p.parse_args(argv)
    try:
        check_output_dir("--out", a.out, inputs={"CONFIG": a.config},
                         writes=("grid.csv", "grid.md"))
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        return 2
    pos, att = (float(x) for x in a.noise.split(","))
    grid(a.config, a.out, a.runs, a.seed, a.modes.split(",") if a.modes else None,
         (pos, att), spec=DrawSpec(margin=a.margin), overrides=a.overrides, jobs=a.jobs,
         progress=False, aware_k=a.aware_k, settings=a.settings.split(",") if a.settings else None,
         filter_s=a.filter, filter_tolerance=a.filter_tolerance)
    print((Path(a.out) / "grid.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
