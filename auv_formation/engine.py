"""In-process lockstep engine: every follower, one compiled loop (:mod:`auv_formation.lockstep`).

The step order is the one the ROS graph follows (docs/ros.md, "Lockstep")::

    plant pose x_k -> observer output (x_hat, v_hat, d_hat, drift)_k
                   -> controller: law (23) + trigger -> wrench if fired, applied u_eq_k
                   -> observer Euler step with u_eq_k;  plant RK4 to k+1 with the held input

:func:`simulate` keeps per-step arrays (a :class:`~auv_formation.result.SimResult`);
:func:`simulate_batch` runs many scenarios as the rows of one loop, parallel over scenarios;
:func:`simulate_metrics` keeps no per-step arrays at all, only the figures of merit
(sweeps, Monte Carlo studies).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from auv_formation.accumulators import Accumulators, metrics_from_accumulators, settling_e1
from auv_formation.config import ScenarioConfig
from auv_formation.controller import O_HOLD
from auv_formation.crossings import crossing, governed_left
from auv_formation.event_controller import (
    HOLD_ROWS,
    KIND_CHANNEL,
    KIND_MESSAGE,
    KIND_MIXED,
    kernel_kind,
)
from auv_formation.lockstep import (
    SIG_INDEX,
    STATUS_RUNNING,
    STATUS_SINGULAR,
    STATUS_VIOLATION,
    Logs,
    Rows,
    Shared,
    loop_for,
)
from auv_formation.metrics import FollowerMetrics
from auv_formation.result import SIGNALS, SimResult, Violation
from auv_formation.scenario import Scenario, build_scenario, stack_scenarios
from auv_formation.triggers import TRIGGER_STATE
from plant_sim.model import SingularAttitudeError, check_attitude

__all__ = ["BatchMetrics", "simulate", "simulate_batch", "simulate_metrics"]

#: Steps per call of the compiled loop (the progress bar moves between calls).
CHUNK = 2000
#: Settling band of e1 for the accumulated settling time: this fraction of kappa1 (the
#: paper's "1 % band", Figs. 2-6).
E1_BAND_FRACTION = 0.01


def _progress(total: int, enabled: bool | None, desc: str):
    if enabled is None:
        enabled = sys.stderr.isatty() and total >= 5000
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", unit_scale=True, leave=False,
                mininterval=0.5)


def _inputs(sc: Scenario, row_ids: np.ndarray | None = None,
            link_seeds: np.ndarray | None = None) -> tuple[Shared, Rows]:
    """The loop's shared inputs and per-row arrays for scenario ``sc`` at step 0."""
    cfg = sc.config
    n, K = sc.n, sc.steps
    ref = sc.references()
    tr = cfg.transport
    obs = sc.observer
    m = cfg.metrics
    shared = Shared(
        freqs=sc.disturbance.freqs, mass=sc.params.mass_diag, obs_kind=obs.kind,
        obs_params=obs.vector, law_options=sc.law_options,
        x0=np.ascontiguousarray(ref.x0), x0d=np.ascontiguousarray(ref.x0_dot),
        x0dd=np.ascontiguousarray(ref.x0_ddot), dt=float(sc.dt),
        substeps=int(cfg.simulation.plant_substeps), wrench=sc.transport == "wrench",
        drop_p=float(tr.drop_probability), delay=int(tr.delay_steps),
        stop_on_violation=cfg.controller.on_violation == "stop",
        pose_estimate=cfg.controller.pose == "estimate",
        tail_start=int(np.floor(K * (1.0 - m.tail_fraction))), band_x=float(m.observer_band_x),
        band_v=float(m.observer_band_v),
    )
    sizes = sc.group_sizes
    ends = np.cumsum(sizes)
    d_const, d_sin, d_cos = sc.row_disturbances()
    acc = Accumulators(n)
    rows = Rows(
        model=sc.row_models(), d_const=d_const, d_sin=d_sin, d_cos=d_cos,
        offsets=np.ascontiguousarray(sc.offsets), gains=sc.gains.stacked,
        modes=sc.trigger.codes(n), tc=sc.trigger.stacked,
        row_id=np.asarray(sc.row_ids if row_ids is None else row_ids, dtype=np.int64),
        link_seed=np.asarray(sc.link_seeds if link_seeds is None else link_seeds,
                             dtype=np.int64),
        noise_std=np.ascontiguousarray(sc.noise_std, dtype=float),
        noise_seed=np.asarray(sc.noise_seed, dtype=np.int64),
        band_e1=np.ascontiguousarray(E1_BAND_FRACTION * sc.gains.kappa1),
        group_start=(ends - np.asarray(sizes)).astype(np.int64),
        group_end=ends.astype(np.int64),
        eta=np.array(sc.eta0, dtype=float), sigma=np.array(sc.sigma0, dtype=float),
        held=np.zeros((n, 5)),
        ring_val=np.zeros((n, tr.delay_steps + 1, 5)),
        ring_mask=np.zeros((n, tr.delay_steps + 1, 5), dtype=np.bool_),
        link_counts=np.zeros((n, 2), dtype=np.int64), delivered=np.zeros(n, dtype=np.int64),
        xh=np.zeros((n, 5)), vh=np.zeros((n, 5)), dh=np.zeros((n, 5)),
        hold=np.zeros((n, HOLD_ROWS + cfg.controller.link_delay_steps, 5)),
        tstate=np.zeros((n, TRIGGER_STATE)),
        fa=acc.fa, ia=acc.ia, counts=acc.counts,
        status=np.zeros(len(sizes), dtype=np.int64),
        stop_step=np.full(len(sizes), K, dtype=np.int64),
        first_violation=np.full((len(sizes), 4), -1.0),
        act=sc.thruster_rows(),
        pst=_plant_thruster_state(sc),
    )
    return _writable(shared), _writable(rows)


def _writable(t: tuple) -> tuple:
    """``t`` (a :class:`Shared` or :class:`Rows`) with every read-only array replaced by a
    writable copy. numba compiles a kernel once per argument type and a read-only array is
    another type: with one follower ``np.ascontiguousarray(np.broadcast_to(...))`` returns
    the read-only view itself (with two or more it copies), so a one-follower run would
    compile the whole loop a second time."""
    return type(t)(*(a.copy() if isinstance(a, np.ndarray) and not a.flags.writeable else a
                     for a in t))


def _plant_thruster_state(sc: Scenario) -> np.ndarray:
    """(N, P_ROWS, C) a fresh plant thruster state per row ((N, 0, 5) without thrusters)."""
    from plant_sim.thrusters import plant_state

    if sc.act is None:
        return np.zeros((sc.n, 0, 5))
    return np.ascontiguousarray(np.stack([plant_state(a) for a in sc.act]))


def _no_logs() -> Logs:
    e = np.zeros((0, 0, 5))
    b = np.zeros((0, 0, 5), dtype=np.bool_)
    return Logs(eta=e, sigma=e, fired=b, relative=b, sent=np.zeros((0, 0), dtype=np.bool_),
                signals=np.zeros((0, 0, 0, 5)), slot=np.full(len(SIG_INDEX), -1, np.int64))


def _run(sc: Scenario, shared: Shared, rows: Rows, logs: Logs, progress: bool | None,
         kind: str | None = None) -> float:
    """Run every step in chunks (a progress bar between them); return the wall time (s).
    One scenario (one group) runs the loop's serial twin: the parallel loop has nothing to
    share out and compiles in three times as long (:func:`plant_sim.jit.serial_twin`). Runs with
    the ``wrench`` transport and no thrusters run a twin without them, of the trigger family
    (or families) of its rows (:func:`loop_for`, :func:`kernel_kind`), or those of ``kind`` if
    given (a kind that covers the rows': :data:`~auv_formation.event_controller.KIND_MIXED`
    for either trigger family)."""
    K = sc.steps
    own = kernel_kind(bool(shared.wrench), rows.act.shape[1] > 0, rows.modes,
                      bool(shared.law_options[O_HOLD] > 0.0))
    if kind is None:
        kind = own
    elif not (kind == own or (kind == KIND_MIXED and own in (KIND_CHANNEL, KIND_MESSAGE))):
        raise ValueError(f"the kernels of kind {kind!r} cannot run a run of kind {own!r}")
    loop = loop_for(kind, len(rows.group_start) > 1)
    bar = _progress(K, progress, sc.config.name)
    t0 = time.perf_counter()
    try:
        for k0 in range(0, K, CHUNK):
            k1 = min(k0 + CHUNK, K)
            loop(k0, k1, shared, rows, logs)
            if bar is not None:
                bar.update(k1 - k0)
            if not (rows.status == 0).any():
                break
    finally:
        if bar is not None:
            bar.close()
    return time.perf_counter() - t0


def _first_violation(sc: Scenario, rows: Rows, g: int) -> Violation:
    """The crossing that stopped group ``g`` (status STATUS_VIOLATION), as the loop recorded
    it: the row, channel and error of its first flag, at the stopping step."""
    q, j, err, value = rows.first_violation[g]
    i, e = int(rows.group_start[g]) + int(q), int(err)
    return crossing(sc.names[i], float(rows.gains[i, e - 1, int(j)]), rows.act[i], int(j), e,
                    int(rows.stop_step[g]), sc.dt, float(value))


def _stop_reason(sc: Scenario, rows: Rows, g: int) -> str | None:
    """Why group ``g`` stopped, in words (None if it ran to the end)."""
    status, k = int(rows.status[g]), int(rows.stop_step[g])
    a, b = int(rows.group_start[g]), int(rows.group_end[g])
    if status == STATUS_VIOLATION:
        return _first_violation(sc, rows, g).describe()
    if status == STATUS_SINGULAR:
        try:
            check_attitude(rows.eta[a:b], sc.names[a:b])
        except SingularAttitudeError as exc:
            return f"step {k}: {exc}"
        return f"step {k}: the pose became singular"
    return None


def simulate(
    config: ScenarioConfig | Scenario,
    progress: bool | None = None,
    signals: tuple[str, ...] = SIGNALS,
    kind: str | None = None,
) -> SimResult:
    """Run a scenario in-process and record it.

    ``signals`` selects which per-step arrays are kept (all by default); ``progress`` shows a
    progress bar (default: when stderr is a terminal and the run is long); ``kind`` the
    kernels' kind if not the run's own (:func:`_run`: a sweep's check of step 0 runs those of
    its batches, which it has compiled).
    """
    sc = config if isinstance(config, Scenario) else build_scenario(config)
    K, N = sc.steps, sc.n
    shared, rows = _inputs(sc)
    slot = np.full(len(SIG_INDEX), -1, dtype=np.int64)
    for s, name in enumerate(signals):
        slot[SIG_INDEX[name]] = s
    logs = Logs(
        eta=np.full((K + 1, N, 5), np.nan), sigma=np.full((K + 1, N, 5), np.nan),
        fired=np.zeros((K, N, 5), dtype=np.bool_), relative=np.zeros((K, N, 5), dtype=np.bool_),
        sent=np.zeros((K, N), dtype=np.bool_), signals=np.full((len(signals), K, N, 5), np.nan),
        slot=slot)
    logs.eta[0], logs.sigma[0] = sc.eta0, sc.sigma0
    wall = _run(sc, shared, rows, logs, progress, kind)
    result = SimResult(
        names=sc.names, dt=sc.dt, t=sc.time_grid(), eta=logs.eta, sigma=logs.sigma,
        fired=logs.fired, relative=logs.relative, sent=logs.sent,
        signals={name: logs.signals[s] for s, name in enumerate(signals)},
        kappa1=sc.gains.kappa1, kappa2=sc.gains.kappa2, trigger=sc.trigger.mode,
        observer=sc.observer.name, transport=sc.transport,
    )
    result.steps_done = int(rows.stop_step.min())
    result.group_steps_done = [int(s) for s in rows.stop_step]
    reasons = [_stop_reason(sc, rows, g) for g in range(len(sc.group_sizes))]
    result.group_stop_reasons = reasons
    result.stop_reason = next((r for r in reasons if r), None)
    result.violations = _violations(sc, rows, result, signals)
    result.link_offered = int(rows.link_counts[:, 0].sum())
    result.link_dropped = int(rows.link_counts[:, 1].sum())
    result.delivered = rows.delivered.copy()
    result.wall_s = wall
    from auv_formation.thruster_summary import thruster_summary

    result.thrusters = thruster_summary(sc, rows.pst)
    return result


def _violations(sc: Scenario, rows: Rows, result: SimResult,
                signals: tuple[str, ...]) -> list[Violation]:
    """Every barrier crossing in the steps that ran (the stopping step included)."""
    if "e1" not in signals or "e2" not in signals:  # only the crossing that stopped a group
        return [_first_violation(sc, rows, g) for g in range(len(sc.group_sizes))
                if rows.status[g] == STATUS_VIOLATION]
    out: list[Violation] = []
    for g in range(len(sc.group_sizes)):
        a, b = int(rows.group_start[g]), int(rows.group_end[g])
        last = int(rows.stop_step[g])
        upto = last + 1 if rows.status[g] == STATUS_VIOLATION else last
        for err, name, kap in ((1, "e1", sc.gains.kappa1), (2, "e2", sc.gains.kappa2)):
            e = result.signals[name][:upto, a:b]
            bad = ~(np.abs(e) < kap[a:b])
            for k, q, j in zip(*np.nonzero(bad), strict=True):
                out.append(Violation(sc.names[a + q], int(j), err, int(k), int(k) * sc.dt,
                                     float(e[k, q, j]), float(kap[a + q, j])))
        out += governed_left(sc.names, rows.gains[:, 0], rows.act, result.signals["e1"],
                             range(a, b), upto, sc.dt)
    out.sort(key=lambda v: (v.step, v.error))
    return out


def simulate_batch(
    configs: list[ScenarioConfig],
    progress: bool | None = None,
    signals: tuple[str, ...] = ("e1", "e2"),
) -> tuple[SimResult, list[slice]]:
    """Run many scenarios at once as the rows of one loop (parallel over scenarios).

    The scenarios may differ in trigger (mode and constants), gains, bounds, offsets and
    initial state, and must share the rest (:data:`~auv_formation.scenario.SHARED_SECTIONS`).
    Returns the joint result and the row slice of each scenario; with
    ``controller.on_violation: stop`` a barrier crossing stops that scenario (its rows keep
    the values of the steps before; ``group_steps_done`` says where each stopped).
    """
    stacked, slices = stack_scenarios([build_scenario(c) for c in configs])
    return simulate(stacked, progress=progress, signals=signals), slices


@dataclass
class BatchMetrics:
    """Figures of merit of a batch run without per-step arrays, one entry per scenario."""

    followers: list[list[FollowerMetrics]]  # per scenario, per follower
    e1_settling_s: list[list[list[float | None]]]  # per scenario, follower, channel (s)
    steps_done: list[int]
    stop_reasons: list[str | None]
    wall_s: float
    #: per scenario, per follower: thrust_peak_N, thrust_limit_N, saturated_fraction (None
    #: without thrusters; auv_formation/thruster_summary.py)
    thrusters: list[list[dict]] | None = None


def simulate_metrics(
    configs: Sequence[ScenarioConfig] | Scenario,
    progress: bool | None = None,
    row_ids: np.ndarray | None = None,
    link_seeds: np.ndarray | None = None,
    kind: str | None = None,
) -> BatchMetrics:
    """Run scenarios as one batch keeping only the accumulated figures of merit (no per-step
    arrays: memory stays O(rows) whatever the horizon); ``kind``: the kernels' kind if not
    the batch's own (:func:`_run`; a sweep runs all its batches with one kind)."""
    if isinstance(configs, Scenario):
        sc = configs
    else:
        sc, _ = stack_scenarios([build_scenario(c) for c in configs])
    shared, rows = _inputs(sc, row_ids, link_seeds)
    wall = _run(sc, shared, rows, _no_logs(), progress, kind)
    acc = Accumulators(0)
    acc.fa, acc.ia, acc.counts = rows.fa, rows.ia, rows.counts
    followers, settle = [], []
    for g in range(len(sc.group_sizes)):
        a, b = int(rows.group_start[g]), int(rows.group_end[g])
        # reached the horizon (else NaN tails and no settling times)
        done = int(rows.status[g]) == STATUS_RUNNING
        followers.append([metrics_from_accumulators(acc, i, sc.names[i], sc.dt, done)
                          for i in range(a, b)])
        settle.append([settling_e1(acc, i, sc.dt, done) for i in range(a, b)])
    from auv_formation.thruster_summary import thruster_summary

    thr = thruster_summary(sc, rows.pst)
    return BatchMetrics(
        followers=followers, e1_settling_s=settle,
        steps_done=[int(s) for s in rows.stop_step],
        stop_reasons=[_stop_reason(sc, rows, g) for g in range(len(sc.group_sizes))],
        wall_s=wall,
        thrusters=None if thr is None else [
            thr[int(rows.group_start[g]):int(rows.group_end[g])]
            for g in range(len(sc.group_sizes))])
