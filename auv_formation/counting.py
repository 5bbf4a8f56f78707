"""``auv-formation count``: messages per topic and per-channel updates from a bag, the
communication saving against time-triggered control, and the check that three independent
counts agree (the controller's own counter, the plant's count of what it received, the bag).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auv_formation.bag import topic_stats
from auv_formation.recording import RecordedRun, read_run
from auv_formation.ros.topics import channel_topic, controller_fqn
from plant_sim.model import DOF_NAMES

__all__ = ["CountReport", "FollowerCount", "count_bag", "paper_table1", "table1_text"]

PAPER_TABLE1 = Path(__file__).resolve().parent / "data" / "table1.json"


@dataclass
class FollowerCount:
    """Counts of one follower. ``wrench_messages``: steps at which any channel fired (what
    one wrench topic carries); ``channel_updates``: events per channel; reductions are
    against ``baseline_updates`` (a time-triggered bag, or one update per step)."""

    name: str
    wrench_topic: str
    wrench_messages: int
    channel_updates: list[int]
    baseline_updates: list[int]
    reduction_pct: list[float]
    wrench_reduction_pct: float
    controller_count: int | None
    plant_count: int | None
    bag_count: int
    counts_agree: bool


@dataclass
class CountReport:
    steps: int
    topics: dict[str, dict[str, Any]]
    followers: list[FollowerCount] = field(default_factory=list)
    baseline: str = "theoretical time-triggered: one update per channel per step"
    run: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {"steps": self.steps, "topics": self.topics,
                "followers": [asdict(f) for f in self.followers], "baseline": self.baseline,
                "run": self.run, "problems": self.problems}


def paper_table1() -> dict[str, Any]:
    """The paper's Table 1 (updates per channel over 30,000 steps)."""
    return json.loads(PAPER_TABLE1.read_text())


def _int(values: dict[str, str] | None, key: str) -> int | None:
    if not values or key not in values:
        return None
    return int(values[key])


def count_bag(path: str | Path, baseline: str | Path | None = None) -> CountReport:
    """Count a bag; with ``baseline`` (a time-triggered bag of the same scenario) reductions
    are against its measured updates instead of the theoretical one per step."""
    stats = topic_stats(path)
    topics = {t: {"type": s.type, "count": s.count, "bytes": s.bytes}
              for t, s in sorted(stats.items())}
    if not any(t.endswith("/ack") for t in stats):
        return CountReport(steps=0, topics=topics, baseline="none (not a run of this project)")
    run = read_run(path, signals=False)
    base: RecordedRun | None = read_run(baseline, signals=False) if baseline else None
    report = CountReport(steps=run.steps, topics=topics, run=run.run)
    if base is not None:
        report.baseline = f"measured in {baseline}"
    plant = run.final_counters.get("/plant")
    mode = run.config.transport.mode if run.config else "wrench"
    for i, f in enumerate(run.followers):
        updates = f.fired.sum(axis=0).astype(int).tolist()
        msgs = int(f.fired.any(axis=1).sum())
        if base is not None:
            b = base.followers[i].fired.sum(axis=0).astype(int).tolist()
        else:
            b = [run.steps] * 5
        if mode == "wrench":
            topic = f"/{f.name}/wrench"
            bag_count = stats[topic].count if topic in stats else 0
        else:
            topic = f"/{f.name}/u_eq/*"
            per_channel = [stats[channel_topic(f.name, j)].count
                           if channel_topic(f.name, j) in stats else 0 for j in range(5)]
            bag_count = sum(per_channel)
            if per_channel != updates:
                report.problems.append(f"{f.name}: per-channel topic counts {per_channel} "
                                       f"differ from acknowledged updates {updates}")
        ctl = run.final_counters.get(controller_fqn(f.name))
        ctl_count = _int(ctl, "messages_sent")
        plant_count = _int(plant, f"messages_received:{f.name}")
        agree = ctl_count == plant_count == bag_count
        if not agree:
            report.problems.append(f"{f.name}: counts differ: controller {ctl_count}, plant "
                                   f"{plant_count}, bag {bag_count}")
        expected_msgs = msgs if mode == "wrench" else int(np.sum(updates))
        if bag_count != expected_msgs:
            report.problems.append(f"{f.name}: {bag_count} messages in the bag but the "
                                   f"acknowledgements announce {expected_msgs}")
        report.followers.append(FollowerCount(
            name=f.name, wrench_topic=topic, wrench_messages=msgs, channel_updates=updates,
            baseline_updates=b,
            reduction_pct=[100.0 * (1.0 - u / bb) if bb else 0.0
                           for u, bb in zip(updates, b, strict=True)],
            wrench_reduction_pct=100.0 * (1.0 - msgs / run.steps) if run.steps else 0.0,
            controller_count=ctl_count, plant_count=plant_count, bag_count=bag_count,
            counts_agree=agree))
    if run.run is None:
        report.problems.append("the recording has no end-of-run record (interrupted or "
                               "recovered bag)")
    return report


def topics_text(report: CountReport) -> str:
    w = max([len(t) for t in report.topics] + [10])
    lines = [f"{'topic':<{w}}  {'type':<38}{'messages':>10}{'bytes':>12}"]
    for t, s in report.topics.items():
        lines.append(f"{t:<{w}}  {s['type']:<38}{s['count']:>10}{s['bytes']:>12}")
    return "\n".join(lines)


def table1_text(report: CountReport) -> str:
    """Table 1 of the paper with our counts beside it (and the wrench-topic messages)."""
    paper = paper_table1()
    lines = [f"Table 1: updates per channel over {report.steps} steps; reductions against "
             f"{report.baseline}"]
    head = f"{'':<22}" + "".join(f"{c:>15}" for c in DOF_NAMES) + f"{'wrench topic':>22}"
    lines += [head, "-" * len(head)]
    lines.append(f"{'time-triggered':<22}" + "".join(f"{report.steps:>15}" for _ in DOF_NAMES)
                 + f"{report.steps:>22}")
    pf = list(paper["followers"].values())
    for i, f in enumerate(report.followers):
        cells = "".join(f"{u:>8} ({r:4.1f}%)" for u, r in
                        zip(f.channel_updates, f.reduction_pct, strict=True))
        lines.append(f"{f.name + ' (ours)':<22}{cells}"
                     f"{f.wrench_messages:>12} ({f.wrench_reduction_pct:4.1f}%)")
        if i < len(pf) and report.steps == paper["time_triggered_updates_per_channel"]:
            tt = paper["time_triggered_updates_per_channel"]
            pcells = "".join(f"{u:>8} ({100 * (1 - u / tt):4.1f}%)"
                             for u in pf[i]["channel_updates"])
            lines.append(f"{'follower ' + str(i + 1) + ' (paper)':<22}{pcells}{'n/a':>22}")
    if report.steps != paper["time_triggered_updates_per_channel"]:
        lines.append(f"(the paper's rows are for 30,000 steps; this run has {report.steps})")
    lines.append("")
    for f in report.followers:
        state = "agree" if f.counts_agree else "DISAGREE"
        lines.append(f"{f.name}: {f.wrench_topic} messages: controller {f.controller_count}, "
                     f"plant {f.plant_count}, bag {f.bag_count} -> {state}")
    for p in report.problems:
        lines.append(f"problem: {p}")
    return "\n".join(lines)
