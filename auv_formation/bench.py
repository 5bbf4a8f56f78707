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
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from auv_formation.config import ScenarioConfig, load_config

__all__ = ["BenchRunError", "bench_studies", "formation_config", "rss_per_role", "run_bench"]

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


def calibration(log: Callable[[str], None]) -> dict[str, float]:
    """Figures that need no project code, to set every absolute figure against: the same
    machine runs these several-fold faster or slower from one day to the next."""
    def python_loop() -> float:
        t = time.perf_counter()
        acc = 0.0
        for i in range(2_000_000):
            acc += (i % 7) * 0.5
        return time.perf_counter() - t

    def numpy_exp() -> float:
        x = np.linspace(0.0, 1.0, 1_000_000)
        t = time.perf_counter()
        for _ in range(20):
            np.exp(x)
        return time.perf_counter() - t

    out = {"python_loop_s": min(python_loop() for _ in range(3)),
           "numpy_exp_s": min(numpy_exp() for _ in range(3))}
    log(f"calibration: a 2e6-iteration Python loop {out['python_loop_s']:.3f} s, 2e7 numpy "
        f"exp {out['numpy_exp_s']:.3f} s")
    return out


_COLD = ("import time, sys; t = time.perf_counter(); "
         "from auv_formation.compile import compile_kernels; c = compile_kernels(); "
         "print(time.perf_counter() - t, c)")


def cold_start(log: Callable[[str], None]) -> dict[str, float]:
    """Compiling every kernel into an empty cache, then loading them from it, each in a new
    process (the wall time of the import and of :func:`compile_kernels`)."""
    import subprocess
    import sys

    tmp = tempfile.mkdtemp(prefix="auv-numba-")
    env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
    try:
        runs = []
        for _ in range(2):
            out = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True,
                                 text=True, check=True, timeout=1800)
            runs.append(float(out.stdout.split()[0]))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    log(f"engine: compiling every kernel {runs[0]:.1f} s (empty cache), loading them "
        f"{runs[1]:.2f} s (warm cache)")
    return {"cold_start_s": runs[0], "warm_start_s": runs[1]}


_CLI = "import sys; from auv_formation.cli import main; sys.exit(main(sys.argv[1:]))"

#: The commands whose cold start ``bench`` reports, each from an empty cache of its own:
#: simulate's first engine step, launch's first lockstep step over ROS (its nodes in their
#: own processes, recording a bag of 20 steps) and the report of that bag. ``{tmp}`` is a
#: temporary directory shared by the three.
COLD_COMMANDS: dict[str, list[str]] = {
    "simulate": ["simulate", str(PAPER), "--steps", "1", "--no-progress"],
    "launch": ["launch", str(PAPER), "--steps", "20", "--bag", "{tmp}/bag", "--no-count"],
    "report": ["report", "{tmp}/bag", "--out", "{tmp}/report"],
}


def _cold_command(argv: list[str], cache: str | None) -> dict[str, float]:
    """Run ``auv-formation ARGV`` in a new process with the numba cache ``cache`` (None: the
    usual one, warm after :func:`~auv_formation.compile.compile_kernels`); its wall time and
    the CPU time of it and its children (node processes, compile helpers), s."""
    import resource
    import subprocess
    import sys

    env = {**os.environ, **({"NUMBA_CACHE_DIR": cache} if cache else {})}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _CLI, *argv], env=env, capture_output=True,
                         text=True, timeout=3600, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise RuntimeError(f"cold start of '{' '.join(argv[:2])}' failed (exit "
                           f"{out.returncode}): {out.stderr.strip()[-400:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "load": load}


def cold_start_per_command(log: Callable[[str], None], ros: bool = True) -> dict[str, Any]:
    """:data:`COLD_COMMANDS`, each from an empty cache of its own (what a new user's first
    ``simulate``, ``scripts/run``'s launch and its report wait for), with the machine's
    1-minute load before each; with ``ros`` also the peak memory of each node process of the
    launched graph (from the bag's summary), MB."""
    from auv_formation.bag import read_metadata_records

    tmp = tempfile.mkdtemp(prefix="auv-cold-")
    out: dict[str, Any] = {}
    try:
        for name, argv in COLD_COMMANDS.items():
            if name != "simulate" and not ros:
                continue
            cache = tempfile.mkdtemp(prefix="auv-numba-", dir=tmp)
            out[name] = _cold_command([a.replace("{tmp}", tmp) for a in argv], cache)
            log(f"cold start: {name} {out[name]['wall_s']:.1f} s wall, "
                f"{out[name]['cpu_s']:.1f} CPU-s (load {out[name]['load']:.1f})")
        if ros:
            summary = json.loads(read_metadata_records(Path(tmp) / "bag")
                                 ["auv_formation_recording"]["summary"])
            rss = {n: int(v["peak_rss_kb"]) / 1024 for n, v in summary["final_counters"].items()}
            rss["/recorder"] = int(summary.get("recorder_peak_rss_kb", 0)) / 1024
            out["node_peak_rss_mb"] = rss
            out["node_peak_rss_mb_per_role"] = rss_per_role({k: v * 1024
                                                             for k, v in rss.items()})
            log("memory per node process (peak RSS, MB): " + ", ".join(
                f"{n} {v:.0f}" for n, v in sorted(rss.items())))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def bench_engine(repeats: int, quick: bool, log: Callable[[str], None],
                 ros: bool = True) -> dict[str, Any]:
    from auv_formation.compile import compile_kernels
    from auv_formation.engine import simulate, simulate_metrics

    compile_kernels()
    out: dict[str, Any] = {}
    if not quick:
        out.update(cold_start(log))
        out["cold_start_per_command"] = cold_start_per_command(log, ros)
    paper = load_config(PAPER, ["simulation.duration=60.0"] if quick else [])
    walls = _timed(lambda: simulate(paper, progress=False).wall_s, repeats)
    scale = 30000 / paper.simulation.steps
    out["paper_wall_s"] = statistics.median(walls) * scale
    out["paper_wall_s_stats"] = {k: v * scale for k, v in _stats(walls).items()}
    out["paper_wall_s_note"] = "30,000 steps" + (" (scaled from 6,000: --quick)" if quick else "")
    log(f"engine: paper scenario {out['paper_wall_s']:.3f} s (median of {repeats})")
    out.update(bench_thrusters(paper, repeats, scale, log))
    rates: dict[str, float] = {}
    details: dict[str, Any] = {}
    for n in (2, 8, 32, 128):
        steps = (1000 if quick else 6000) if n <= 32 else (500 if quick else 3000)
        cfg = formation_config(n, steps)
        r = [steps / simulate(cfg, progress=False, signals=("e1", "e2")).wall_s
             for _ in range(repeats)]
        rates[str(n)] = statistics.median(r)
        details[str(n)] = {**_stats(r), "steps": steps, "follower_steps_per_s":
                           statistics.median(r) * n}
        log(f"engine: N = {n:3d}: {rates[str(n)]:8.0f} steps/s")
    out["steps_per_s"] = rates
    out["steps_per_s_stats"] = details
    scenarios, steps = (128, 500) if quick else (512, 2000)
    rows_cfgs = [formation_config(2, steps, [f"trigger.s1={0.005 * (1 + i % 7)!r}"])
                 for i in range(scenarios)]
    b = []
    for _ in range(repeats):
        bm = simulate_metrics(rows_cfgs)
        b.append(2 * scenarios * steps / bm.wall_s)
    out["batch_follower_steps_per_s"] = statistics.median(b)
    out["batch_stats"] = {**_stats(b), "rows": 2 * scenarios, "steps": steps,
                          "threads": _threads()}
    log(f"engine: batch of {2 * scenarios} rows: {out['batch_follower_steps_per_s']:.3g} "
        f"follower-steps/s on {_threads()} threads")
    return out


def bench_thrusters(paper: ScenarioConfig, repeats: int, scale: float,
                    log: Callable[[str], None]) -> dict[str, Any]:
    """The paper scenario on real thrusters (``hover6``, the paper's law clipped by the
    allocation; docs/choices.md, "Thrusters") against the same scenario without, run
    alternately so that their ratio is measured under the same load (issue 24's target:
    at most 2x)."""
    from auv_formation.config import with_changes
    from auv_formation.engine import simulate

    thr = with_changes(paper, thrusters=replace(paper.thrusters, enabled=True, law="clip"))
    plain, limited = [], []
    for _ in range(repeats):
        plain.append(simulate(paper, progress=False).wall_s)
        limited.append(simulate(thr, progress=False).wall_s)
    ratio = statistics.median(limited) / statistics.median(plain)
    log(f"engine: paper scenario on thrusters {statistics.median(limited) * scale:.3f} s "
        f"against {statistics.median(plain) * scale:.3f} s without: {ratio:.2f}x (alternated, "
        f"median of {repeats})")
    return {"paper_thrusters_wall_s": statistics.median(limited) * scale,
            "paper_thrusters_wall_s_stats": {k: v * scale for k, v in _stats(limited).items()},
            "paper_thrusters_ratio": ratio,
            "paper_thrusters_note": "the paper scenario with thrusters.enabled=true, "
                                    "thrusters.law=clip (hover6, 250 N), alternated with the "
                                    "run without; ratio of the medians"}


def _threads() -> int:
    import numba

    return int(numba.get_num_threads())


class BenchRunError(RuntimeError):
    """One ROS run of the benchmark did not finish (its launcher's message)."""


def _ros_run(cfg: ScenarioConfig, composed: bool, floor: bool,
             launcher: Callable[..., Any] | None = None) -> dict[str, Any]:
    from auv_formation.bag import read_metadata_records
    from auv_formation.ros.launch import launch

    tmp = Path(tempfile.mkdtemp(prefix="auv-bench-"))
    bag = tmp / "bag"
    try:
        res = (launcher or launch)(cfg, str(bag), composed=composed, quiet=True, floor=floor)
        if res.code != 0:
            raise BenchRunError(res.message)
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
            "startup_s": {n: float(v.get("startup_s", 0.0)) for n, v in finals.items()},
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def rss_per_role(peak_rss_kb: dict[str, int]) -> dict[str, float]:
    """Peak RSS per node role (MB; the largest of the role's processes): ``/leader``,
    ``/plant``, ``/recorder``, ``/<f>/observer``, ``/<f>/controller`` -> their last name."""
    out: dict[str, float] = {}
    for name, kb in peak_rss_kb.items():
        role = name.rstrip("/").rsplit("/", 1)[-1]
        out[role] = max(out.get(role, 0.0), int(kb) / 1024)
    return dict(sorted(out.items()))


def _attempt(cfg: ScenarioConfig, composed: bool, floor: bool, what: str,
             log: Callable[[str], None], failures: list[str],
             launcher: Callable[..., Any] | None = None) -> dict[str, Any] | None:
    """One ROS run of the benchmark, retried once if it fails; None (and the launcher's
    messages in ``failures``) if both attempts failed."""
    for attempt in (1, 2):
        try:
            return _ros_run(cfg, composed, floor, launcher)
        except BenchRunError as exc:
            failures.append(f"{what}, attempt {attempt}: {exc}")
            log(f"bench: {what} failed (attempt {attempt} of 2): {exc}"
                + ("; retrying once" if attempt == 1 else "; going on without it"))
    return None


def bench_ros(repeats: int, quick: bool, log: Callable[[str], None],
              launcher: Callable[..., Any] | None = None,
              sizes: tuple[int, ...] = (2, 4, 8),
              modes: tuple[str, ...] = ("processes", "composed")) -> dict[str, Any]:
    """Stack and floor runs per launch mode and size; a run that fails is retried once, and a
    figure that cannot be measured is replaced by ``{"failed": [...]}`` (the launcher's
    messages) while every other figure is still measured. ``launcher``: :func:`launch` (or a
    stand-in with its signature)."""
    out: dict[str, Any] = {}
    for mode in modes:
        out[mode] = {}
        for n in sizes:
            steps = 500 if quick else (2000 if n <= 4 else 1000)
            cfg = formation_config(n, steps, ["ros.step_timeout=20", "ros.discovery_timeout=60"])
            stack, floor = [], []
            failures: list[str] = []
            for _ in range(repeats):  # alternate: the ratio sees the same machine state
                for kind, into in (("stack", stack), ("floor", floor)):
                    r = _attempt(cfg, mode == "composed", kind == "floor",
                                 f"ros {mode} N = {n} {kind} run", log, failures, launcher)
                    if r is not None:
                        into.append(r)
            if not stack or not floor:  # no ratio: keep what was measured and why not
                cell: dict[str, Any] = {"failed": failures, "steps": steps}
                if stack:
                    cell["steps_per_s"] = statistics.median(r["steps_per_s"] for r in stack)
                if floor:
                    cell["floor_steps_per_s"] = statistics.median(r["steps_per_s"]
                                                                  for r in floor)
                out[mode][str(n)] = cell
                log(f"ros {mode:9s} N = {n}: no stack/floor ratio ({len(failures)} failed "
                    "runs)")
                continue
            s = [r["steps_per_s"] for r in stack]
            f = [r["steps_per_s"] for r in floor]
            best = stack[int(np.argmax(s))]
            out[mode][str(n)] = {
                "steps_per_s": statistics.median(s), "floor_steps_per_s": statistics.median(f),
                "stack_over_floor": statistics.median(f) / statistics.median(s),
                "steps_per_s_stats": _stats(s), "floor_steps_per_s_stats": _stats(f),
                "steps": steps, "latency_us": best["latency_us"],
                "floor_latency_us": floor[int(np.argmax(f))]["latency_us"],
                "peak_rss_kb": best["peak_rss_kb"],
                "peak_rss_mb_per_role": rss_per_role(best["peak_rss_kb"]),
                "messages": best["messages"],
                # process start -> all topics matched; composed nodes share the launcher's process
                "startup_s": best["startup_s"] if mode == "processes" else None,
                "failed_runs": failures,
            }
            r = out[mode][str(n)]
            log(f"ros {mode:9s} N = {n}: {r['steps_per_s']:6.0f} steps/s, floor "
                f"{r['floor_steps_per_s']:6.0f}, stack/floor time {r['stack_over_floor']:.2f}, "
                f"p50/p99 latency {r['latency_us']['p50']:.0f}/{r['latency_us']['p99']:.0f} us")
            if mode == "processes":  # composed nodes share one process: one figure
                log(f"ros {mode:9s} N = {n}: peak RSS per role (MB): " + ", ".join(
                    f"{k} {v:.0f}" for k, v in r["peak_rss_mb_per_role"].items()))
    return out


def bench_studies(quick: bool, log: Callable[[str], None], ros: bool = True) -> dict[str, Any]:
    """What a study costs a user, as commands on a warm cache: the paper Monte Carlo study
    (``montecarlo config/paper.yaml``, 1,000 runs of 30,000 steps on the batch engine; with
    ``quick`` 20 runs of 2,000 steps) and, with ``ros``, the default ``report`` of a recorded
    paper run (the whole 300 s recorded composed; with ``quick`` 500 steps)."""
    tmp = tempfile.mkdtemp(prefix="auv-studies-")
    out: dict[str, Any] = {}
    try:
        runs, steps = (20, 2000) if quick else (1000, 30000)
        try:
            mc = _cold_command(["montecarlo", str(PAPER), "--runs", str(runs), "--steps",
                                str(steps), "--jobs", "2", "--no-progress", "--out",
                                f"{tmp}/mc"], None)
            out["montecarlo"] = {**mc, "runs": runs, "steps": steps,
                                 "follower_steps_per_s": 2 * runs * steps / mc["wall_s"]}
            log(f"studies: montecarlo of {runs} paper runs ({steps} steps) "
                f"{mc['wall_s']:.1f} s wall, {mc['cpu_s']:.1f} CPU-s (load {mc['load']:.1f})")
        except (RuntimeError, OSError) as exc:  # the other figures are still measured
            out["montecarlo"] = {"failed": [str(exc)], "runs": runs, "steps": steps}
            log(f"bench: the Monte Carlo study failed: {exc}")
        if ros:
            rec_steps = 500 if quick else 30000
            try:
                _cold_command(["launch", str(PAPER), "--composed", "--steps", str(rec_steps),
                               "--bag", f"{tmp}/bag", "--no-count"], None)
                rep = _cold_command(["report", f"{tmp}/bag", "--out", f"{tmp}/report"], None)
                out["report"] = {**rep, "steps": rec_steps}
                log(f"studies: report of a {rec_steps}-step paper bag {rep['wall_s']:.1f} s "
                    f"wall, {rep['cpu_s']:.1f} CPU-s (load {rep['load']:.1f})")
            except (RuntimeError, OSError) as exc:
                out["report"] = {"failed": [str(exc)], "steps": rec_steps}
                log(f"bench: the report study failed: {exc}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def run_bench(repeats: int = 3, quick: bool = False, ros: bool = True,
              log: Callable[[str], None] = print) -> dict[str, Any]:
    """All figures of the benchmark issue, in its JSON shape (more keys than asked)."""
    t0 = time.monotonic()
    doc: dict[str, Any] = {"machine": {"cpus": os.cpu_count(), "repeats": repeats,
                                       "quick": quick, "calibration": calibration(log)}}
    doc["engine"] = bench_engine(repeats, quick, log, ros)
    doc["studies"] = bench_studies(quick, log, ros)
    if ros:
        doc["ros"] = bench_ros(max(1, repeats - 1), quick, log)
    doc["wall_s"] = time.monotonic() - t0
    return doc
