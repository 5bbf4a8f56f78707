"""What the report needs from a recording, as plain arrays (read from a bag, never from an
in-memory run), and the observer-comparison traces (engine runs or bags).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from auv_formation.config import ScenarioConfig, with_changes
from auv_formation.config.parsing import ConfigError
from auv_formation.recording import FollowerRecord, RecordedRun, read_run
from auv_formation.scenario import build_scenario

__all__ = ["OBSERVERS", "ObserverTrace", "RunView", "ThrusterTrack", "engine_traces", "run_view",
           "thruster_tracks", "trace_of_bag"]

#: Observers compared in Figs. 31-33, in plotting order.
OBSERVERS: tuple[str, ...] = ("rsdaso", "ftdo", "fdo")


@dataclass(frozen=True)
class RunView:
    """A recorded run with the scenario quantities the figures need.

    ``t`` (K,) s; ``kappa1``/``kappa2``/``offsets`` (N, 5); ``x0`` (K, 5) the leader reference
    (m, rad), from the bag's ``/leader/reference`` when recorded, else from the config.
    """

    run: RecordedRun
    config: ScenarioConfig
    t: np.ndarray
    kappa1: np.ndarray
    kappa2: np.ndarray
    offsets: np.ndarray
    x0: np.ndarray

    @property
    def followers(self) -> list[FollowerRecord]:
        return self.run.followers

    @property
    def names(self) -> list[str]:
        return [f.name for f in self.run.followers]

    @property
    def dt(self) -> float:
        return self.run.dt

    @property
    def steps(self) -> int:
        return self.run.steps


def run_view(bag: str | Path) -> RunView:
    """Read ``bag`` (every signal) and attach the scenario quantities from its stored config.

    Raises
    ------
    ConfigError
        The bag carries no configuration (not recorded by this project's recorder) or lacks
        the truth / estimate topics the figures need.
    """
    run = read_run(bag)
    if run.config is None:
        raise ConfigError(str(bag), None, "the bag has no auv_formation configuration record")
    missing = [f.name for f in run.followers if f.eta is None or f.x_hat is None]
    if missing:
        raise ConfigError(str(bag), None, f"no /<f>/truth or /<f>/estimate topics for "
                          f"{', '.join(missing)} (record with ros.publish_truth: true)")
    sc = build_scenario(run.config, validate_config=False)
    t = np.arange(run.steps) * run.dt
    x0 = run.reference[0] if run.reference is not None else sc.leader(t).x0
    return RunView(run=run, config=run.config, t=t, kappa1=sc.gains.kappa1,
                   kappa2=sc.gains.kappa2, offsets=sc.offsets, x0=x0)


@dataclass(frozen=True)
class ObserverTrace:
    """One observer's closed-loop run, arrays (K, N, 5): ``e1`` (m, rad); ``x_err = x - x_hat``
    (m, rad); ``v_err = v - v_hat`` (m/s, rad/s); ``d_hat`` (m/s^2, rad/s^2); ``fired`` bool.
    ``source`` says where it came from (``engine`` or a bag path)."""

    observer: str
    source: str
    dt: float
    e1: np.ndarray
    x_err: np.ndarray
    v_err: np.ndarray
    d_hat: np.ndarray
    fired: np.ndarray
    stop_reason: str | None = None


def trace_of_bag(bag: str | Path) -> ObserverTrace:
    """An :class:`ObserverTrace` from a recorded run (its observer from its config)."""
    v = run_view(bag)
    fs = v.followers

    def stack(get):
        return np.stack([get(f) for f in fs], axis=1)

    return ObserverTrace(
        observer=v.config.observer.kind, source=str(bag), dt=v.dt,
        e1=stack(lambda f: f.e1), x_err=stack(lambda f: f.eta - f.x_hat),
        v_err=stack(lambda f: f.eta_dot - f.v_hat), d_hat=stack(lambda f: f.d_hat),
        fired=stack(lambda f: f.fired), stop_reason=None if v.run.run is None else
        v.run.run.get("reason"))


def _engine_trace(args: tuple[ScenarioConfig, str]) -> ObserverTrace:
    from auv_formation.engine import simulate
    from auv_formation.metrics import true_earth_velocity

    cfg, kind = args
    cfg = with_changes(cfg, observer=replace(cfg.observer, kind=kind))
    r = simulate(cfg, progress=False, signals=("x_hat", "v_hat", "d_hat", "e1"))
    r = r.truncated() if r.steps_done < r.steps else r
    K = r.steps
    s = r.signals
    return ObserverTrace(
        observer=kind, source="engine", dt=r.dt, e1=s["e1"], x_err=r.eta[:K] - s["x_hat"],
        v_err=true_earth_velocity(r)[:K] - s["v_hat"], d_hat=s["d_hat"], fired=r.fired,
        stop_reason=r.stop_reason)


def engine_traces(cfg: ScenarioConfig, steps: int, jobs: int = 2) -> list[ObserverTrace]:
    """In-process engine runs of ``cfg`` (first ``steps`` steps) that differ only in
    ``observer.kind`` (:data:`OBSERVERS`), on ``jobs`` processes."""
    cfg = with_changes(cfg, simulation=replace(cfg.simulation,
                                               duration=steps * cfg.simulation.dt))
    work = [(cfg, kind) for kind in OBSERVERS]
    if jobs <= 1:
        return [_engine_trace(w) for w in work]
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(min(jobs, len(work))) as pool:
        return pool.map(_engine_trace, work)


@dataclass(frozen=True)
class ThrusterTrack:
    """One follower's per-thruster commands from the bag's ``/<f>/thrusters`` topic.

    ``command`` (K, n) N: each message placed at the step of the wrench it goes with and held
    until the next (zero before the first), as the plant holds the wrench; ``limit`` (n,) N
    and ``thrusters`` (names) from the bag's configuration (the layout it ran with).
    """

    follower: str
    thrusters: tuple[str, ...]
    limit: np.ndarray
    command: np.ndarray
    messages: int


def thruster_tracks(view: RunView) -> list[ThrusterTrack] | None:
    """The thruster commands of every follower (None when the run had no thrusters).

    The controller publishes one ``/<f>/thrusters`` message with every wrench, after it, on
    the same reliable link (docs/ros.md): the k-th message belongs to the k-th wrench, whose
    step the wrench's stamp gives. A bag where the two counts differ is refused (one
    :class:`ConfigError` naming the topic), never drawn misaligned.
    """
    from auv_formation.bag import read_payloads
    from auv_formation.config.thrusters import follower_layouts
    from auv_formation.ros.topics import thrusters_topic
    from msgs_adapters.columns import decode_columns

    cfg = view.config
    if not (cfg.thrusters.enabled and cfg.transport.mode == "wrench"):
        return None
    lays = follower_layouts(cfg)
    topics = [thrusters_topic(f.name) for f in view.followers]
    payloads = read_payloads(view.run.path, topics)
    out = []
    for f, lay, topic in zip(view.followers, lays, topics, strict=True):
        _, data = payloads.get(topic, ("", []))
        c = decode_columns("std_msgs/msg/Float64MultiArray", data)
        steps = f.wrench_steps
        if c.rest.size or len(data) != steps.size or (
                c.values.size and c.values.shape[1] != lay.n):
            raise ConfigError(topic, len(data),
                              f"needs one {lay.n}-value message per wrench ({steps.size} on "
                              f"/{f.name}/wrench) to be drawn against the thrust limits")
        K = view.steps
        cmd = np.full((K, lay.n), np.nan)
        ok = steps < K
        cmd[steps[ok]] = c.values.reshape(-1, lay.n)[ok]
        idx = np.where(np.isfinite(cmd[:, 0]), np.arange(K), 0)
        np.maximum.accumulate(idx, out=idx)
        cmd = np.where(np.isfinite(cmd[idx]), cmd[idx], 0.0)
        out.append(ThrusterTrack(follower=f.name, thrusters=tuple(lay.names),
                                 limit=np.asarray(lay.limit, dtype=float), command=cmd,
                                 messages=len(data)))
    return out
