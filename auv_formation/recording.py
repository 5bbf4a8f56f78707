"""A recorded run read back from its bag into arrays (any recording, not in-memory state).

Used by ``auv-formation count`` and ``report``. Decoding goes through the same message
adapters the nodes use; the bag itself is read with :mod:`auv_formation.bag`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from auv_formation.bag import decode, iter_messages, read_metadata_records, topic_stats
from auv_formation.config import ScenarioConfig, parse_config
from msgs_adapters import (
    BadMessageError,
    YawUnwrapper,
    msg_to_ack,
    msg_to_disturbance,
    msg_to_estimate,
    msg_to_reference,
    msg_to_truth,
)
from plant_sim.model import kinematics

__all__ = ["FollowerRecord", "RecordedRun", "read_run"]


@dataclass
class FollowerRecord:
    """One follower's per-step arrays, (K, 5) unless said otherwise; NaN where missing."""

    name: str
    fired: np.ndarray  # bool, from the acknowledgements
    u_eq: np.ndarray
    u_bar: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    v_d: np.ndarray
    varpi: np.ndarray
    flags: np.ndarray  # (K,) int
    acked: np.ndarray  # (K,) bool: an acknowledgement was recorded for the step
    eta: np.ndarray | None = None  # from the truth topic
    eta_dot: np.ndarray | None = None
    x_hat: np.ndarray | None = None  # from the estimate topic
    v_hat: np.ndarray | None = None
    drift: np.ndarray | None = None
    d_hat: np.ndarray | None = None
    wrench_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    tau: np.ndarray | None = None  # (K, 5) held body wrench (N, N m), from the wrench topic


@dataclass
class RecordedRun:
    """What a bag holds about a run."""

    path: Path
    config: ScenarioConfig | None
    dt_ns: int
    steps: int  # steps acknowledged by every follower
    followers: list[FollowerRecord]
    topics: dict[str, Any]
    final_counters: dict[str, dict[str, str]]
    run: dict[str, Any] | None
    reference: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    refused: dict[str, int] = field(default_factory=dict)  # undecodable messages per topic

    @property
    def dt(self) -> float:
        return self.dt_ns * 1e-9


def _config(meta: dict[str, dict[str, str]]) -> tuple[ScenarioConfig | None, int | None]:
    rec = meta.get("auv_formation")
    if not rec:
        return None, None
    cfg = parse_config(yaml.safe_load(rec["config"]), "bag metadata")
    return cfg, int(rec["dt_ns"])


def read_run(path: str | Path, signals: bool = True) -> RecordedRun:
    """Read a bag written by this project's recorder. ``signals=False`` reads only what
    counting needs (acknowledgements, wrench stamps, diagnostics)."""
    path = Path(path)
    meta = read_metadata_records(path)
    cfg, dt_ns = _config(meta)
    stats = topic_stats(path)
    names = [f.name for f in cfg.followers] if cfg else sorted(
        t.split("/")[1] for t in stats if t.endswith("/ack"))
    dt_ns = dt_ns or 10_000_000
    K_max = cfg.simulation.steps if cfg else 0
    acks: dict[str, list[Any]] = {n: [] for n in names}
    wanted = {f"/{n}/ack" for n in names} | {f"/{n}/wrench" for n in names} | {"/diagnostics"}
    if signals:
        wanted |= {f"/{n}/truth" for n in names} | {f"/{n}/estimate" for n in names}
        wanted |= {f"/{n}/disturbance" for n in names} | {"/leader/reference"}
    truth: dict[str, list[Any]] = {n: [] for n in names}
    est: dict[str, list[Any]] = {n: [] for n in names}
    wrench: dict[str, list[tuple[int, np.ndarray]]] = {n: [] for n in names}
    dist: dict[str, dict[int, np.ndarray]] = {n: {} for n in names}
    refs: list[Any] = []
    final: dict[str, dict[str, str]] = {}
    refused: dict[str, int] = {}
    yaw: dict[str, YawUnwrapper] = {}
    for m in iter_messages(path, [t for t in wanted if t in stats]):
        try:
            _read_one(m, decode(m.type_name, m.data), dt_ns, final, refs, acks, truth, est,
                      wrench, dist, yaw.setdefault(m.topic, YawUnwrapper()))
        except BadMessageError:  # recorded faithfully, but not ours to use (e.g. injected)
            refused[m.topic] = refused.get(m.topic, 0) + 1
    est = {n: [(k, xh, vh, dr, dist[n].get(k)) for k, xh, vh, dr in v]
           for n, v in est.items()}
    return _assemble(path, cfg, dt_ns, K_max, names, acks, truth, est, wrench, refs, final,
                     stats, meta, refused)


def _read_one(m: Any, msg: Any, dt_ns: int, final: dict[str, dict[str, str]], refs: list[Any],
              acks: dict[str, list[Any]], truth: dict[str, list[Any]],
              est: dict[str, list[Any]], wrench: dict[str, list[Any]],
              dist: dict[str, dict[int, np.ndarray]], yaw: YawUnwrapper) -> None:
    """File one decoded message under its topic (adapters check it: BadMessageError).
    ``yaw`` is the topic's own unwrapper (continuous psi along the recorded stream)."""
    from msgs_adapters import msg_to_wrench

    kind = m.topic.rsplit("/", 1)[-1]
    who = m.topic.split("/")[1]
    if m.topic == "/diagnostics":
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if values.get("final") == "true":
                final[st.name] = values
    elif m.topic == "/leader/reference":
        refs.append(msg_to_reference(msg, dt_ns, yaw))
    elif kind == "ack":
        acks[who].append(msg_to_ack(msg))
    elif kind == "truth":
        k, eta, sigma = msg_to_truth(msg, dt_ns, yaw)
        truth[who].append((k, eta, kinematics(eta[None, :], sigma[None, :])[0]))
    elif kind == "estimate":
        est[who].append(msg_to_estimate(msg, dt_ns, yaw))
    elif kind == "disturbance":
        k, d = msg_to_disturbance(msg, dt_ns)
        dist[who].setdefault(k, d)
    elif kind == "wrench":
        wrench[who].append(msg_to_wrench(msg, dt_ns))


def _assemble(path: Path, cfg: ScenarioConfig | None, dt_ns: int, K_max: int,
              names: list[str], acks: dict[str, list[Any]], truth: dict[str, list[Any]],
              est: dict[str, list[Any]], wrench: dict[str, list[Any]], refs: list[Any],
              final: dict[str, dict[str, str]], stats: dict[str, Any],
              meta: dict[str, dict[str, str]], refused: dict[str, int]) -> RecordedRun:
    # an injected message may duplicate a step: the first valid one per step is kept
    acks = {n: list({a.step: a for a in reversed(v)}.values()) for n, v in acks.items()}
    K = max([len(a) for a in acks.values()] + [0])
    K = max(K, max((a.step + 1 for v in acks.values() for a in v), default=0))
    if K_max:
        K = min(K, K_max)
    followers = []
    for n in names:
        nan = np.full((K, 5), np.nan)
        rec = FollowerRecord(
            name=n, fired=np.zeros((K, 5), dtype=bool), u_eq=nan.copy(), u_bar=nan.copy(),
            e1=nan.copy(), e2=nan.copy(), v_d=nan.copy(), varpi=nan.copy(),
            flags=np.zeros(K, dtype=np.int64), acked=np.zeros(K, dtype=bool))
        for a in acks[n]:
            if a.step < K:
                k = a.step
                rec.fired[k], rec.acked[k], rec.flags[k] = a.fired, True, a.flags
                rec.u_eq[k], rec.u_bar[k], rec.e1[k], rec.e2[k] = a.u_eq, a.u_bar, a.e1, a.e2
                rec.v_d[k], rec.varpi[k] = a.v_d, a.varpi
        if truth[n]:
            rec.eta, rec.eta_dot = nan.copy(), nan.copy()
            for k, eta, rate in truth[n]:
                if k < K:
                    rec.eta[k], rec.eta_dot[k] = eta, rate
        if est[n]:
            rec.x_hat, rec.v_hat, rec.drift, rec.d_hat = (nan.copy() for _ in range(4))
            for k, xh, vh, dr, dh in est[n]:
                if k < K:
                    rec.x_hat[k], rec.v_hat[k], rec.drift[k] = xh, vh, dr
                    if dh is not None:
                        rec.d_hat[k] = dh
        rec.wrench_steps = np.array([k for k, _ in wrench[n]], dtype=np.int64)
        if wrench[n]:
            tau = nan.copy()
            for k, t in wrench[n]:
                if k < K:
                    tau[k] = t
            # zero-order hold between events (the plant holds the last wrench)
            idx = np.where(np.isfinite(tau[:, 0]), np.arange(K), 0)
            np.maximum.accumulate(idx, out=idx)
            rec.tau = np.where(np.isfinite(tau[idx]), tau[idx], 0.0)
        followers.append(rec)
    reference = None
    if refs:
        x0, x0d, x0dd = (np.full((K, 5), np.nan) for _ in range(3))
        for k, a, b, c in refs:
            if k < K:
                x0[k], x0d[k], x0dd[k] = a, b, c
        reference = (x0, x0d, x0dd)
    summary = meta.get("auv_formation_recording", {}).get("summary")
    run = json.loads(summary).get("run") if summary else None
    return RecordedRun(path=path, config=cfg, dt_ns=dt_ns, steps=K, followers=followers,
                       topics=stats, final_counters=final, run=run, reference=reference,
                       refused=refused)
