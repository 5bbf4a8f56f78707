"""Figures the bench of an older checkout lacks, measured the way today's ``bench`` measures
them (``auv_formation/bench.py``: ``cold_start_per_command``, ``bench_studies``): the cold start
per command (each from an empty numba cache), the paper Monte Carlo study of 1,000 runs and the
default report of a whole paper bag recorded composed. Run it with that checkout's interpreter
from that checkout's directory::

    cd OLD && .venv/bin/python /path/to/research/bench/extra.py before_extra.json
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = "import sys; from auv_formation.cli import main; sys.exit(main(sys.argv[1:]))"
PAPER = str(Path.cwd() / "config" / "paper.yaml")


def cmd(argv: list[str], cache: str | None = None) -> dict[str, float]:
    """Wall time, CPU-s (with children) and the 1-minute load of ``auv-formation ARGV``."""
    env = {**os.environ, **({"NUMBA_CACHE_DIR": cache} if cache else {})}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CLI, *argv], env=env, capture_output=True,
                         text=True, timeout=3600, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode:
        raise SystemExit(f"{' '.join(argv[:2])} failed: {out.stderr[-600:]}")
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    r = {"wall_s": wall, "cpu_s": cpu, "load": load}
    print(argv[0], r, flush=True)
    return r


def main() -> None:
    tmp = tempfile.mkdtemp(prefix="bench-extra-")
    doc: dict[str, object] = {}
    try:
        commands = {
            "simulate": ["simulate", PAPER, "--steps", "1", "--no-progress"],
            "launch": ["launch", PAPER, "--steps", "20", "--bag", f"{tmp}/bag", "--no-count"],
            "report": ["report", f"{tmp}/bag", "--out", f"{tmp}/rep"],
        }
        doc["cold_start_per_command"] = {n: cmd(a, tempfile.mkdtemp(dir=tmp))
                                         for n, a in commands.items()}
        doc["montecarlo_1000"] = cmd(["montecarlo", PAPER, "--runs", "1000", "--jobs", "2",
                                      "--no-progress", "--out", f"{tmp}/mc"])
        cmd(["launch", PAPER, "--composed", "--bag", f"{tmp}/pbag", "--no-count"])
        doc["report_paper_bag"] = cmd(["report", f"{tmp}/pbag", "--out", f"{tmp}/prep"])
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    Path(sys.argv[1]).write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
