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
from auv_formation.ros.topics import channel_topic, controller_fqn, wrench_topic
from plant_sim.model import DOF_NAMES

__all__ = ["CountReport", "FollowerCount", "check_baseline", "complete_steps", "count_bag",
           "paper_table1", "rejected_text", "table1_text"]

#: what ``count`` says when the final counters are not in the bag
LOST_COUNTERS = ("the run's own counters (the controller's and the plant's final diagnostics, "
                 "published when the run ends) are not in the bag: they were lost with the "
                 "tail of the recording (recovered or interrupted bag)")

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
    #: the counts that could be compared (at least the bag and the acknowledgements)
    compared: list[str] = field(default_factory=list)
    #: messages the acknowledgements announce over the steps every follower acknowledged
    acked_count: int = 0
    #: why the controller's / plant's counts are missing from the comparison ("" if not)
    not_compared: str = ""

    def agreement_text(self) -> str:
        """One line: each count that exists, and whether they agree."""
        parts = [f"{k} {v}" for k, v in (("controller", self.controller_count),
                                          ("plant", self.plant_count)) if v is not None]
        parts += [f"bag {self.bag_count}", f"acknowledged {self.acked_count}"]
        state = "agree" if self.counts_agree else "DISAGREE"
        tail = f" ({self.not_compared})" if self.not_compared else ""
        return f"{self.name}: {self.wrench_topic} messages: {', '.join(parts)} -> {state}{tail}"


@dataclass
class CountReport:
    steps: int
    topics: dict[str, dict[str, Any]]
    followers: list[FollowerCount] = field(default_factory=list)
    baseline: str = "theoretical time-triggered: one update per channel per step"
    run: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)
    #: facts that limit what could be compared (not problems: exit status 0)
    notes: list[str] = field(default_factory=list)
    #: messages the nodes refused, from their final diagnostics: node -> "topic: reason" -> n
    rejected: dict[str, dict[str, int]] = field(default_factory=dict)
    #: awaited messages replaced by the last good value: node -> topic -> n
    substituted: dict[str, dict[str, int]] = field(default_factory=dict)
    #: publishers the plant found on topics it obeys that the graph does not name ("node on
    #: topic"; with ``ros.on_intruder: report`` the run went on)
    intruders: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {"steps": self.steps, "topics": self.topics,
                "followers": [asdict(f) for f in self.followers], "baseline": self.baseline,
                "run": self.run, "problems": self.problems, "notes": self.notes,
                "rejected": self.rejected, "substituted": self.substituted,
                "intruders": self.intruders}


def paper_table1() -> dict[str, Any]:
    """The paper's Table 1 (updates per channel over 30,000 steps)."""
    return json.loads(PAPER_TABLE1.read_text())


def _int(values: dict[str, str] | None, key: str) -> int | None:
    if not values or key not in values:
        return None
    return int(values[key])


def _node_counters(final: dict[str, dict[str, str]], prefix: str) -> dict[str, dict[str, int]]:
    out: dict[str, dict[str, int]] = {}
    for node, values in sorted(final.items()):
        for key, value in values.items():
            if key.startswith(prefix) and value.isdigit() and int(value):
                out.setdefault(node, {})[key[len(prefix):]] = int(value)
    return out


def _recording_summary(path: str | Path) -> dict[str, Any]:
    """The recorder's end-of-recording record (written when it finished the bag), or {}."""
    from auv_formation.bag import read_metadata_records

    text = read_metadata_records(path).get("auv_formation_recording", {}).get("summary")
    try:
        doc = json.loads(text) if text else {}
    except json.JSONDecodeError:
        return {}
    return doc if isinstance(doc, dict) else {}


def _messages_before(path: str | Path, topics: list[str], end_ns: int) -> int:
    """Messages on ``topics`` logged before ``end_ns`` (the recorder logs stamped messages at
    their stamp, so this counts the messages of the first steps only)."""
    from auv_formation.bag import iter_messages

    return sum(1 for m in iter_messages(path, topics) if m.log_time_ns < end_ns)


def complete_steps(run: RecordedRun) -> int:
    """Steps a bag cut short holds completely: from step 0 up to the first step some
    follower's acknowledgement is missing for (the tail of a cut recording holds the last
    step of one follower and not of another; comparing over that step would count a wrench
    whose acknowledgement was lost)."""
    if not run.followers:
        return run.steps
    every = np.logical_and.reduce([f.acked[:run.steps] for f in run.followers])
    missing = np.flatnonzero(~every)
    return int(missing[0]) if missing.size else run.steps


def count_bag(path: str | Path, baseline: str | Path | None = None) -> CountReport:
    """Count a bag; with ``baseline`` (a time-triggered bag of the same scenario) reductions
    are against its measured updates instead of the theoretical one per step.

    A bag cut short (recovered) has no final counters: the bag's messages are then compared
    with the acknowledgements over the steps every follower acknowledged, and the lost
    counters are named in :attr:`CountReport.notes` (not a problem)."""
    stats = topic_stats(path)
    base_stats = topic_stats(baseline) if baseline else None  # a bad baseline fails first
    topics = {t: {"type": s.type, "count": s.count, "bytes": s.bytes}
              for t, s in sorted(stats.items())}
    if not any(t.endswith("/ack") for t in stats):
        return CountReport(steps=0, topics=topics, baseline="none (not a run of this project)")
    run = read_run(path, signals=False)
    base: RecordedRun | None = None
    if baseline:
        if base_stats is not None and not any(t.endswith("/ack") for t in base_stats):
            from auv_formation.bag import BagError

            raise BagError(f"--baseline {baseline}: not a run of this project (no /<f>/ack "
                           "topics)")
        base = read_run(baseline, signals=False)
    report = CountReport(steps=run.steps, topics=topics, run=run.run)
    if base is not None:
        check_baseline(run, base, str(baseline))
        report.baseline = f"measured in {baseline}"
    summary = _recording_summary(path)
    final = run.final_counters or summary.get("final_counters") or {}
    report.rejected = _node_counters(final, "rejected:")
    report.substituted = _node_counters(final, "substituted:")
    named = (final.get("/plant") or {}).get("intruders", "")
    report.intruders = [x.strip() for x in named.split(";") if x.strip()]
    recorded: dict[str, int] = summary.get("recorded") or {}
    short = {t: (stats[t].count if t in stats else 0, n) for t, n in recorded.items()
             if (stats[t].count if t in stats else 0) < n}
    cut = run.run is None or bool(short)
    plant = None if cut else final.get("/plant")
    if run.run is None:
        report.notes.append(LOST_COUNTERS if not final else
                            "the recording has no end-of-run record (interrupted or "
                            "recovered bag)")
    elif short:
        kept, wrote = sum(k for k, _ in short.values()), sum(n for _, n in short.values())
        report.notes.append(
            f"the bag holds {sum(x.count for x in stats.values())} of the "
            f"{sum(recorded.values())} messages the recorder wrote: {wrote - kept} were lost "
            f"(recovered bag: a cut tail or a damaged chunk); the run's own counters cover all "
            f"{run.run.get('steps_done', '?')} steps of the run and cannot be compared with "
            "the part kept")
    steps = complete_steps(run) if cut else run.steps
    if cut:
        report.steps = steps
        report.notes.append(f"compared over the {steps} steps the bag holds completely (every "
                            "follower's acknowledgement of each, from step 0)")
    mode = run.config.transport.mode if run.config else "wrench"
    end_ns = steps * run.dt_ns
    for i, f in enumerate(run.followers):
        fired = f.fired[:steps]
        updates = fired.sum(axis=0).astype(int).tolist()
        msgs = int(fired.any(axis=1).sum())
        if base is not None:
            b = base.followers[i].fired.sum(axis=0).astype(int).tolist()
        else:
            b = [steps] * 5
        if mode == "wrench":
            topic = wrench_topic(f.name)
            names = [topic]
        else:
            topic = f"/{f.name}/u_eq/*"
            names = [channel_topic(f.name, j) for j in range(5)]
        if cut:  # only the messages of the steps that were acknowledged by every follower
            per_channel = [_messages_before(path, [t], end_ns) if t in stats else 0
                           for t in names]
        else:
            per_channel = [stats[t].count if t in stats else 0 for t in names]
        bag_count = sum(per_channel)
        if mode != "wrench" and per_channel != updates:
            report.problems.append(f"{f.name}: per-channel topic counts {per_channel} "
                                   f"differ from acknowledged updates {updates}")
        ctl = None if cut else final.get(controller_fqn(f.name))
        ctl_count = _int(ctl, "messages_sent")
        plant_count = _int(plant, f"messages_received:{f.name}")
        expected_msgs = msgs if mode == "wrench" else int(np.sum(updates))
        why = ("" if not cut else "the run's counters cover the whole run, the bag only "
               "its first steps" if final else "the controller's and the plant's counters "
               "were lost with the tail")
        if not cut and (ctl_count is None or plant_count is None):
            why = "missing from the final counters: " + " and ".join(
                k for k, v in (("controller", ctl_count), ("plant", plant_count)) if v is None)
        known = {k: v for k, v in (("controller", ctl_count), ("plant", plant_count))
                 if v is not None}
        agree = bag_count == expected_msgs and all(v == bag_count for v in known.values())
        if not cut and len(known) < 2:
            agree = False
            report.problems.append(f"{f.name}: the finished bag lacks counters ({why})")
        if known and not all(v == bag_count for v in known.values()):
            report.problems.append(f"{f.name}: counts differ: " + ", ".join(
                f"{k} {v}" for k, v in known.items()) + f", bag {bag_count}")
        if bag_count != expected_msgs:
            report.problems.append(f"{f.name}: {bag_count} messages in the bag but the "
                                   f"acknowledgements announce {expected_msgs}")
        report.followers.append(FollowerCount(
            name=f.name, wrench_topic=topic, wrench_messages=msgs, channel_updates=updates,
            baseline_updates=b,
            reduction_pct=[100.0 * (1.0 - u / bb) if bb else 0.0
                           for u, bb in zip(updates, b, strict=True)],
            wrench_reduction_pct=100.0 * (1.0 - msgs / steps) if steps else 0.0,
            controller_count=ctl_count, plant_count=plant_count, bag_count=bag_count,
            counts_agree=agree, compared=[*known, "bag", "acknowledgements"],
            acked_count=expected_msgs, not_compared=why))
    if run.run is not None and not run.run.get("ok", True):
        report.problems.append(f"the run did not finish: stopped at step "
                               f"{run.run.get('steps_done', '?')}: {run.run.get('reason')}")
    if not final and not cut:
        report.problems.append("the bag has an end-of-run record but no final counters")
    return report


#: config sections a time-triggered baseline may set otherwise: how it decides and
#: estimates, and how it ran; everything else is the scenario and must be the same
BASELINE_FREE = ("name", "trigger", "observer", "controller", "ros", "metrics")
#: of ``transport``, only the mode is the scenario (loss and delay are how the link behaved)
BASELINE_TRANSPORT = ("mode",)


def _first_difference(a: Any, b: Any, key: str) -> tuple[str, Any, Any] | None:
    """The first leaf key where two config trees (dicts, lists, values) differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a:
            d = _first_difference(a[k], b.get(k), f"{key}.{k}" if key else k)
            if d:
                return d
        return None
    if isinstance(a, list | tuple) and isinstance(b, list | tuple) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _first_difference(x, y, f"{key}[{i}]")
            if d:
                return d
        return None
    return None if a == b else (key, a, b)


def check_baseline(run: RecordedRun, base: RecordedRun, baseline: str) -> None:
    """Refuse a ``--baseline`` bag that is not a time-triggered run of ``run``'s scenario, in
    one line (:class:`~auv_formation.config.parsing.ConfigError`, exit status 2): reductions
    against anything else are not savings (a switching baseline gave 0 %, another scenario
    -397 %). The scenario is every config section but :data:`BASELINE_FREE` (and the link's
    loss and delay); the baseline must also hold the same number of recorded steps and
    update every channel on every one of them."""
    from dataclasses import asdict

    from auv_formation.config.parsing import ConfigError

    if base.config is None or run.config is None:
        which = baseline if base.config is None else "the bag"
        raise ConfigError("--baseline", baseline, f"{which} has no auv_formation configuration "
                          "record, so it cannot be checked to be a time-triggered run of the "
                          "same scenario")
    mode = base.config.trigger.mode
    if mode != "time":
        raise ConfigError("--baseline", baseline, f"must be time-triggered (trigger.mode: "
                          f"time); it ran trigger.mode = {mode}")

    def scenario(cfg) -> dict[str, Any]:
        doc = {k: v for k, v in asdict(cfg).items() if k not in BASELINE_FREE}
        doc["transport"] = {k: doc["transport"][k] for k in BASELINE_TRANSPORT}
        return doc

    ours, theirs = scenario(run.config), scenario(base.config)
    if len(ours["followers"]) != len(theirs["followers"]):
        raise ConfigError("--baseline", baseline, f"must be a run of the same scenario: it has "
                          f"{len(theirs['followers'])} followers, the bag "
                          f"{len(ours['followers'])}")
    diff = _first_difference(ours, theirs, "")
    if diff:
        key, mine, other = diff
        raise ConfigError("--baseline", baseline, f"must be a run of the same scenario: its "
                          f"{key} is {other!r}, the bag's {mine!r}")
    if base.steps != run.steps:
        raise ConfigError("--baseline", baseline, f"must hold as many steps as the bag: it "
                          f"holds {base.steps} acknowledged steps, the bag {run.steps}")
    for f in base.followers:
        updates = f.fired.sum(axis=0)
        if not (updates == base.steps).all():
            raise ConfigError("--baseline", baseline, f"must update every channel on every "
                              f"step: {f.name} has {int(updates.min())} updates in "
                              f"{base.steps} steps (not a complete time-triggered count)")


def rejected_text(report: CountReport) -> str:
    """The messages the nodes refused (never used) and the values they held instead."""
    if not report.rejected and not report.substituted:
        if report.run is None:
            return "refused messages: unknown (the nodes' final counters were lost)"
        return "refused messages: none"
    lines = ["refused messages (counted by the receiving node, never used):"]
    for node, items in report.rejected.items():
        for what, n in sorted(items.items()):
            lines.append(f"  {node}: {what}: {n}")
    for node, items in report.substituted.items():
        for topic, n in sorted(items.items()):
            lines.append(f"  {node}: {topic}: {n} awaited message(s) held at the last good "
                         "value")
    return "\n".join(lines)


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
        lines.append(f.agreement_text())
    for n in report.notes:
        lines.append(f"note: {n}")
    for p in report.problems:
        lines.append(f"problem: {p}")
    if report.intruders:
        lines.append("intruders (publishers the graph does not name, on topics the plant obeys;"
                     " ros.on_intruder: report let the run go on): "
                     + "; ".join(report.intruders))
    lines.append(rejected_text(report))
    return "\n".join(lines)
