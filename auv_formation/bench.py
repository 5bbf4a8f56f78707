"""``auv-formation bench``: speed and scale of the engine and of the ROS stack, against the
bare-DDS floor of the same graph. A benchmark, not a test: figures are min/median over
repeats within one run on one machine, and ROS stack and floor runs alternate so that their
ratio is measured under the same conditions.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from auv_formation.config import ScenarioConfig, load_config

__all__ = ["formation_config", "run_bench"]

PAPER = Path(__file__).resolve().parents[1] / "config" / "paper.yaml"


def formation_config(n: int, steps: int, extra: list[str] | None = None) -> ScenarioConfig:
    """The paper scenario with ``n`` followers on a 3 m ring around the leader's path."""
    fs = []
    for i in range(n):
        a = 2 * np.pi * i / n
        fs.append(f"{{name: f{i + 1}, offset: [{3 * np.cos(a):.4f}, {3 * np.sin(a):.4f}, 0, 0, "
                  f"0], kappa1: 2.0, kappa2: 2.0, initial_error: [0.3, -0.2, 0.1, 0.05, "
                  f"0.05]}}")
    return load_config(PAPER, ["followers=[" + ", ".join(fs) + "]",
                               f"simulation.duration={steps * 0.01!r}", *(extra or [])])


def _stats(values: list[float]) -> dict[str, float]:
    return {"min": min(values), "median": statistics.median(values), "max": max(values)}


def _timed(fn: Callable[[], float], repeats: int) -> list[float]:
    return [fn() for _ in range(repeats)]


def bench_engine(repeats: int, quick: bool, log: Callable[[str], None]) -> dict[str, Any]:
    from auv_formation.engine import simulate, simulate_batch

    out: dict[str, Any] = {}
    paper = load_config(PAPER, ["simulation.duration=60.0"] if quick else [])
    walls = _timed(lambda: simulate(paper, progress=False).wall_s, repeats)
    scale = 30000 / paper.simulation.steps
    out["paper_wall_s"] = statistics.median(walls) * scale
    out["paper_wall_s_stats"] = {k: v * scale for k, v in _stats(walls).items()}
    out["paper_wall_s_note"] = "30,000 steps" + (" (scaled from 6,000: --quick)" if quick else "")
    log(f"engine: paper scenario {out['paper_wall_s']:.2f} s (median of {repeats})")
    rates: dict[str, float] = {}
    details: dict[str, Any] = {}
    for n in (2, 8, 32, 128):
        steps = (500 if quick else 3000) if n <= 32 else (300 if quick else 1500)
        cfg = formation_config(n, steps)
        r = [steps / simulate(cfg, progress=False, signals=("e1", "e2")).wall_s
             for _ in range(repeats)]
        rates[str(n)] = statistics.median(r)
        details[str(n)] = {**_stats(r), "steps": steps, "follower_steps_per_s":
                           statistics.median(r) * n}
        log(f"engine: N = {n:3d}: {rates[str(n)]:8.0f} steps/s")
    out["steps_per_s"] = rates
    out["steps_per_s_stats"] = details
    rows_cfgs = [formation_config(2, 200 if quick else 1000,
                                  [f"trigger.s1={0.005 * (1 + i % 7)!r}"]) for i in range(256)]
    b = []
    for _ in range(repeats):
        res, _ = simulate_batch(rows_cfgs, progress=False)
        b.append(res.fired.shape[1] * res.steps_done / res.wall_s)
    out["batch_follower_steps_per_s"] = statistics.median(b)
    out["batch_stats"] = {**_stats(b), "rows": 512, "steps": res.steps_done}
    log(f"engine: batch of 512 rows: {out['batch_follower_steps_per_s']:.3g} follower-steps/s")
    return out


def _ros_run(cfg: ScenarioConfig, composed: bool, floor: bool) -> dict[str, Any]:
    from auv_formation.bag import read_metadata_records
    from auv_formation.ros.launch import launch

    tmp = Path(tempfile.mkdtemp(prefix="auv-bench-"))
    bag = tmp / "bag"
    try:
        res = launch(cfg, str(bag), composed=composed, quiet=True, floor=floor)
        if res.code != 0:
            raise RuntimeError(f"benchmark run failed: {res.message}")
        summary = json.loads(read_metadata_records(bag)["auv_formation_recording"]["summary"])
        finals = summary["final_counters"]
        plant = finals["/plant"]
        steps = int(plant["steps"])
        wall = float(plant["wall_s"])
        return {
            "steps_per_s": steps / wall, "wall_s": wall, "launch_wall_s": res.wall_s,
            "latency_us": {q: float(plant[f"step_latency_{q}_us"])
                           for q in ("p50", "p90", "p99", "max")},
            "peak_rss_kb": {**{n: int(v["peak_rss_kb"]) for n, v in finals.items()},
                            "/recorder": int(summary.get("recorder_peak_rss_kb", 0))},
            "messages": sum(summary["recorded"].values()),
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def bench_ros(repeats: int, quick: bool, log: Callable[[str], None]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for mode in ("processes", "composed"):
        out[mode] = {}
        for n in (2, 4, 8):
            steps = 500 if quick else (2000 if n <= 4 else 1000)
            cfg = formation_config(n, steps, ["ros.step_timeout=20", "ros.discovery_timeout=60"])
            stack, floor = [], []
            for _ in range(repeats):  # alternate: the ratio sees the same machine state
                stack.append(_ros_run(cfg, mode == "composed", floor=False))
                floor.append(_ros_run(cfg, mode == "composed", floor=True))
            s = [r["steps_per_s"] for r in stack]
            f = [r["steps_per_s"] for r in floor]
            best = stack[int(np.argmax(s))]
            out[mode][str(n)] = {
                "steps_per_s": statistics.median(s), "floor_steps_per_s": statistics.median(f),
                "stack_over_floor": statistics.median(f) / statistics.median(s),
                "steps_per_s_stats": _stats(s), "floor_steps_per_s_stats": _stats(f),
                "steps": steps, "latency_us": best["latency_us"],
                "floor_latency_us": floor[int(np.argmax(f))]["latency_us"],
                "peak_rss_kb": best["peak_rss_kb"], "messages": best["messages"],
            }
            r = out[mode][str(n)]
            log(f"ros {mode:9s} N = {n}: {r['steps_per_s']:6.0f} steps/s, floor "
                f"{r['floor_steps_per_s']:6.0f}, stack/floor time {r['stack_over_floor']:.2f}, "
                f"p50/p99 latency {r['latency_us']['p50']:.0f}/{r['latency_us']['p99']:.0f} us")
    return out


def run_bench(repeats: int = 3, quick: bool = False, ros: bool = True,
              log: Callable[[str], None] = print) -> dict[str, Any]:
    """All figures of the benchmark issue, in its JSON shape (more keys than asked)."""
    t0 = time.monotonic()
    doc: dict[str, Any] = {"machine": {"cpus": os.cpu_count(), "repeats": repeats,
                                       "quick": quick}}
    doc["engine"] = bench_engine(repeats, quick, log)
    if ros:
        doc["ros"] = bench_ros(max(1, repeats - 1), quick, log)
    doc["wall_s"] = time.monotonic() - t0
    return doc
