"""A recorded run read back from its bag into arrays (any recording, not in-memory state).

Used by ``auv-formation count`` and ``report``. Decoding is columnar
(:mod:`msgs_adapters.columns`) with the same checks and the same attitude decoding as the
per-message adapters the nodes use; the bag itself is read with :mod:`auv_formation.bag`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from auv_formation.bag import decode, read_metadata_records, read_payloads, topic_stats
from auv_formation.config import ScenarioConfig, parse_config
from auv_formation.ros.topics import (
    ack_topic,
    disturbance_topic,
    estimate_topic,
    truth_topic,
    wrench_topic,
)
from msgs_adapters import YawUnwrapper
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
    counting needs (acknowledgements, wrench stamps, diagnostics).

    Decoding is columnar (:mod:`msgs_adapters.columns`: every payload of a topic at once,
    with numpy) with the per-message adapters' checks; a payload they would refuse, or one
    that does not share its topic's layout (this project's recorder writes none: only a
    foreign publisher on the topic does), is counted in ``refused`` and not used."""
    path = Path(path)
    key = _bag_key(path)
    for want in ((True,) if signals else (False, True)):
        hit = _RUNS.get((key, want))
        if hit is not None:
            return hit
    run = _read_run(path, signals)
    _RUNS.clear()  # keep one bag's reading (count and report read the same bag twice)
    _RUNS[(key, signals)] = run
    return run


_RUNS: dict[tuple[tuple[Any, ...], bool], RecordedRun] = {}


def _bag_key(path: Path) -> tuple[Any, ...]:
    """Identity of a bag on disk: its files with size and modification time."""
    from auv_formation.bag import open_bag

    files = open_bag(path).files
    return tuple((str(f.resolve()), f.stat().st_size, f.stat().st_mtime_ns) for f in files)


def _read_run(path: Path, signals: bool) -> RecordedRun:
    meta = read_metadata_records(path)
    cfg, dt_ns = _config(meta)
    if cfg:
        names = [f.name for f in cfg.followers]
    else:
        names = sorted(t.split("/")[1] for t in topic_stats(path) if t.endswith("/ack"))
    dt_ns = dt_ns or 10_000_000
    K_max = cfg.simulation.steps if cfg else 0
    wanted = {ack_topic(n) for n in names} | {wrench_topic(n) for n in names} | {"/diagnostics"}
    if signals:
        wanted |= {truth_topic(n) for n in names} | {estimate_topic(n) for n in names}
        wanted |= {disturbance_topic(n) for n in names} | {"/leader/reference"}
    payloads = read_payloads(path, wanted)
    stats = topic_stats(path)  # counted by the same pass
    refused: dict[str, int] = {}
    final: dict[str, dict[str, str]] = {}
    for data in payloads.pop("/diagnostics", ("", []))[1]:
        for st in decode("diagnostic_msgs/msg/DiagnosticArray", data).status:
            values = {kv.key: kv.value for kv in st.values}
            if values.get("final") == "true":
                final[st.name] = values
    frames = cfg.ros.frames if cfg else "ned"
    cols = {t: topic_columns(t, type_name, data, dt_ns, refused, frames)
            for t, (type_name, data) in payloads.items()}
    return _assemble(path, cfg, dt_ns, K_max, names, cols, final, stats, meta, refused)


#: 5-vector columns of a decoded ``Twist``/``Accel`` (linear x, y, z; angular y, z)
_V5 = np.array([0, 1, 2, 4, 5])


def _first_per_step(steps: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rows in file order, keeping the first row of every step (an injected duplicate
    arrives after the real message in lockstep)."""
    _, first = np.unique(steps, return_index=True)
    first.sort()
    return (steps[first], *(a[first] for a in arrays))


def _angles(pos_quat: np.ndarray, exact: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(theta, psi) per row, exactly as the per-message adapters decide along one stream:
    the carried exact angles where they agree with the quaternion, else the quaternion's,
    with yaw unwrapped against the previous row."""
    from msgs_adapters.attitude import AGREE_RAD, TWO_PI, angles_of_array

    theta_q, psi_w = angles_of_array(pos_quat[:, 3:7])
    use = np.zeros(len(psi_w), dtype=bool)
    if exact is not None:
        with np.errstate(invalid="ignore"):
            d = exact[:, 1] - psi_w
            use = (np.isfinite(exact).all(axis=1) & (np.abs(exact[:, 0] - theta_q) <= AGREE_RAD)
                   & (np.abs(d - TWO_PI * np.round(d / TWO_PI)) <= AGREE_RAD))
    theta = np.where(use, exact[:, 0] if exact is not None else theta_q, theta_q)
    if use.all():
        return theta, exact[:, 1].copy()
    yaw = YawUnwrapper()
    psi = []
    ex = exact[:, 1].tolist() if exact is not None else []
    for r, (pw, u) in enumerate(zip(psi_w.tolist(), use.tolist(), strict=True)):
        psi.append(yaw.accept(ex[r]) if u else yaw(pw))
    return theta, np.array(psi)


def topic_columns(topic: str, type_name: str, data: list[bytes], dt_ns: int,
                  refused: dict[str, int], frames: str = "ned") -> dict[str, np.ndarray]:
    """One topic's payloads as arrays keyed by step: ``step`` (M,) and per field (M, 5)
    (or (M, 34) ``ack``), with the adapters' checks; refused rows are counted. A bag
    recorded with ``ros.frames: enu`` (``frames``) has its poses, body velocities and
    wrenches turned back into NED/FRD (:mod:`msgs_adapters.frames`)."""
    from msgs_adapters.columns import decode_columns
    from msgs_adapters.frames import FLU_SIGNS, enu_to_ned_columns

    c = decode_columns(type_name, data)
    v = c.values
    good = np.isfinite(v).all(axis=1) if v.size else np.ones(len(c.rows), bool)
    out: dict[str, np.ndarray] = {}
    if type_name == "std_msgs/msg/Float64MultiArray":
        if v.ndim != 2 or v.shape[1] != 34:  # not acknowledgements: nothing usable
            v = np.zeros((len(c.rows), 34))
            good[:] = False
        ints = v[:, :4]
        good &= (ints >= 0).all(axis=1) & (ints == np.floor(ints)).all(axis=1)
        steps = v[:, 0].astype(np.int64)
        out["ack"] = v
    else:
        ns = c.stamp_ns
        good &= (ns >= 0) & (ns % dt_ns == 0)
        steps = ns // dt_ns
        if type_name == "nav_msgs/msg/Odometry":
            q = v[:, 3:7]
            good &= np.abs((q * q).sum(axis=1) - 1.0) <= 1e-6
            exact = np.where((v[:, 49] == -1.0)[:, None], v[:, 53:55], np.nan)
            out["pose"], out["exact"] = v[:, :7], exact
            out["sigma"] = v[:, 43 + _V5]
            if frames == "enu":
                out["pose"], out["sigma"] = enu_to_ned_columns(v[:, :7]), out["sigma"] * FLU_SIGNS
        elif type_name == "trajectory_msgs/msg/MultiDOFJointTrajectory":
            q = v[:, 3:7]
            good &= np.abs((q * q).sum(axis=1) - 1.0) <= 1e-6
            out["pose"], out["exact"] = v[:, :7], v[:, 8:10]
            out["rate"], out["acc"] = v[:, 14 + _V5], v[:, 26 + _V5]
        else:  # WrenchStamped / AccelStamped
            if topic.endswith("/wrench"):
                good &= v[:, 3] == 0.0  # no roll moment
            out["vec"] = v[:, _V5]
            if frames == "enu" and topic.endswith("/wrench"):
                out["vec"] = out["vec"] * FLU_SIGNS
    if c.rest.size or not good.all():
        refused[topic] = refused.get(topic, 0) + int(c.rest.size + (~good).sum())
    keep = {k: a[good] for k, a in out.items()}
    steps = steps[good]
    fields = list(keep)
    steps, *vals = _first_per_step(steps, *(keep[k] for k in fields))
    res = dict(zip(fields, vals, strict=True))
    if "pose" in res:
        theta, psi = _angles(res["pose"], res.pop("exact"))
        res["eta"] = np.column_stack([res.pop("pose")[:, :3], theta, psi])
    res["step"] = steps
    return res


def _assemble(path: Path, cfg: ScenarioConfig | None, dt_ns: int, K_max: int,
              names: list[str], cols: dict[str, dict[str, np.ndarray]],
              final: dict[str, dict[str, str]], stats: dict[str, Any],
              meta: dict[str, dict[str, str]], refused: dict[str, int]) -> RecordedRun:
    acks = {n: cols.get(ack_topic(n), {"step": np.zeros(0, np.int64), "ack": np.zeros((0, 34))})
            for n in names}
    K = max([int(a["step"].max()) + 1 if a["step"].size else 0 for a in acks.values()] + [0])
    if K_max:
        K = min(K, K_max)

    def placed(step: np.ndarray, values: np.ndarray, width: int = 5) -> np.ndarray:
        arr = np.full((K, width), np.nan)
        ok = step < K
        arr[step[ok]] = values[ok]
        return arr

    followers = []
    for n in names:
        a = acks[n]
        ack = placed(a["step"], a["ack"], 34)
        acked = np.isfinite(ack[:, 0])
        mask = np.where(acked, ack[:, 1], 0).astype(np.int64)
        v = ack[:, 4:].reshape(K, 6, 5)
        rec = FollowerRecord(
            name=n, fired=((mask[:, None] >> np.arange(5)) & 1).astype(bool),
            u_eq=v[:, 0].copy(), u_bar=v[:, 1].copy(), e1=v[:, 2].copy(), e2=v[:, 3].copy(),
            v_d=v[:, 4].copy(), varpi=v[:, 5].copy(),
            flags=np.where(acked, ack[:, 3], 0).astype(np.int64), acked=acked)
        t = cols.get(truth_topic(n))
        if t is not None and t["step"].size:
            rec.eta = placed(t["step"], t["eta"])
            sigma = placed(t["step"], t["sigma"])
            fin = np.isfinite(rec.eta[:, 0])
            rec.eta_dot = np.full((K, 5), np.nan)
            if fin.any():
                rec.eta_dot[fin] = kinematics(rec.eta[fin], sigma[fin])
        e = cols.get(estimate_topic(n))
        if e is not None and e["step"].size:
            rec.x_hat = placed(e["step"], e["eta"])
            rec.v_hat = placed(e["step"], e["rate"])
            rec.drift = placed(e["step"], e["acc"])
            d = cols.get(disturbance_topic(n))
            rec.d_hat = (placed(d["step"], d["vec"]) if d is not None
                         else np.full((K, 5), np.nan))
        w = cols.get(wrench_topic(n))
        if w is not None:
            rec.wrench_steps = w["step"].astype(np.int64)
            if w["step"].size:
                tau = placed(w["step"], w["vec"])
                # zero-order hold between events (the plant holds the last wrench)
                idx = np.where(np.isfinite(tau[:, 0]), np.arange(K), 0)
                np.maximum.accumulate(idx, out=idx)
                rec.tau = np.where(np.isfinite(tau[idx]), tau[idx], 0.0)
        followers.append(rec)
    reference = None
    r = cols.get("/leader/reference")
    if r is not None and r["step"].size:
        reference = (placed(r["step"], r["eta"]), placed(r["step"], r["rate"]),
                     placed(r["step"], r["acc"]))
    summary = meta.get("auv_formation_recording", {}).get("summary")
    run = json.loads(summary).get("run") if summary else None
    return RecordedRun(path=path, config=cfg, dt_ns=dt_ns, steps=K, followers=followers,
                       topics=stats, final_counters=final, run=run, reference=reference,
                       refused=refused)
