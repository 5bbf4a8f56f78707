"""The README's performance table (issue 23) from two ``auv-formation bench --json`` runs on
the same machine, one after the other: ``before.json`` (the code when issue 23 was filed,
f1c4c4c, whose bench lacks the per-command cold start and the studies: those come from
``before_extra.json``, measured the same way by ``extra.py`` with that checkout's interpreter)
and ``after.json`` (main's code). Each figure keeps the load its run saw.

    python research/bench/table.py          # prints the table (tests/test_research.py checks
                                            # the README's copy against it)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent


def _load(name: str) -> dict[str, Any]:
    path = HERE / name
    return json.loads(path.read_text()) if path.exists() else {}


def _get(doc: dict[str, Any], *keys: str) -> Any:
    for k in keys:
        if not isinstance(doc, dict) or k not in doc:
            return None
        doc = doc[k]
    return doc


def _s(v: Any, fmt: str = "{:.1f} s") -> str:
    return "-" if v is None else fmt.format(v)


def _per_role(kb: dict[str, int]) -> dict[str, float]:
    """Peak RSS per node role (MB, the largest of the role's processes) from the per-node
    figures of an older bench (``/f1/controller`` -> ``controller``)."""
    out: dict[str, float] = {}
    for name, v in kb.items():
        role = name.rsplit("/", 1)[-1]
        out[role] = max(out.get(role, 0.0), v / 1024)
    return dict(sorted(out.items()))


def figures(after: bool) -> dict[str, str]:
    """Every figure of the table for one run, as text."""
    d = _load("after.json" if after else "before.json")
    x = d if after else _load("before_extra.json")
    cold = _get(x, "engine", "cold_start_per_command") if after else _get(
        x, "cold_start_per_command")
    mc = _get(x, "studies", "montecarlo") if after else _get(x, "montecarlo_1000")
    rep = _get(x, "studies", "report") if after else _get(x, "report_paper_bag")

    def ratio(mode: str, n: str) -> str:
        c = _get(d, "ros", mode, n)
        if c is None or "stack_over_floor" not in c:
            return "-"
        return (f"{c['stack_over_floor']:.2f} ({c['steps_per_s']:.0f} / "
                f"{c['floor_steps_per_s']:.0f})")

    def cmd(c: Any) -> str:
        if not c or "wall_s" not in c:
            return "-"
        return f"{c['wall_s']:.1f} s ({c['cpu_s']:.1f} CPU-s, load {c['load']:.1f})"

    rss = {k.lstrip("/"): v for k, v in (
        _get(d, "ros", "processes", "2", "peak_rss_mb_per_role")
        or _per_role(_get(d, "ros", "processes", "2", "peak_rss_kb") or {})).items()}
    cal = _get(d, "machine", "calibration") or {}
    return {
        "calibration": (f"{cal['python_loop_s']:.3f} s / {cal['numpy_exp_s']:.3f} s"
                        if cal else "-"),
        "cold simulate": cmd(_get(cold, "simulate")),
        "cold launch": cmd(_get(cold, "launch")),
        "cold report": cmd(_get(cold, "report")),
        "compile all": _s(_get(d, "engine", "cold_start_s")),
        "paper": _s(_get(d, "engine", "paper_wall_s"), "{:.3f} s"),
        "batch": _s(_get(d, "engine", "batch_follower_steps_per_s"), "{:.3g}"),
        "mc": cmd(mc),
        "report": cmd(rep),
        "processes 2": ratio("processes", "2"),
        "processes 8": ratio("processes", "8"),
        "composed 2": ratio("composed", "2"),
        "composed 8": ratio("composed", "8"),
        "rss": ", ".join(f"{k} {v:.0f}" for k, v in rss.items()) or "-",
    }


ROWS = [
    ("calibration", "calibration: 2e6-iteration Python loop / 2e7 numpy exp", ""),
    ("cold simulate", "cold start: `simulate config/paper.yaml --steps 1`, whole command",
     "<= 15 s"),
    ("cold launch", "cold start: `launch config/paper.yaml --steps 20`, whole command",
     "<= 30 s"),
    ("cold report", "cold start: `report` of that bag", ""),
    ("compile all", "compiling every kernel, one process, empty cache", ""),
    ("paper", "engine: paper scenario, 30,000 steps", "keep"),
    ("batch", "engine: batch, follower-steps/s (1,024 rows, 2 threads)", ">= 3e6"),
    ("mc", "`montecarlo config/paper.yaml`, 1,000 runs", "<= 30 s"),
    ("report", "`report` of a whole paper bag (warm)", "<= 10 s at load 4"),
    ("processes 2", "ROS processes N = 2: stack/floor time (steps/s)", "<= 1.2"),
    ("processes 8", "ROS processes N = 8", "reported"),
    ("composed 2", "ROS composed N = 2", "<= 1.3"),
    ("composed 8", "ROS composed N = 8", "reported"),
    ("rss", "peak RSS per node process, N = 2 (MB)", "halve"),
]


def table() -> str:
    b, a = figures(False), figures(True)
    lines = ["| figure | before (f1c4c4c) | now | target |", "|---|---|---|---|"]
    lines += [f"| {label} | {b[k]} | {a[k]} | {t} |" for k, label, t in ROWS]
    return "\n".join(lines)


if __name__ == "__main__":
    print(table())
