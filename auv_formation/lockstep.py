"""The lockstep loop: every step of every follower, in the order the ROS graph follows.

::

    plant pose x_k (+ sensor noise) -> observer output (x_hat, v_hat, d_hat, drift)_k
        -> controller: law (23) + trigger -> message if fired, applied u_eq_k
        -> observer Euler step with u_eq_k;  link;  plant RK4 to k+1 with the held input

:func:`run_steps` advances steps ``k0 .. k1-1`` of every *group* (a scenario: a set of
followers that stop together) in parallel over groups. Each step calls the same per-vehicle
kernels as the ROS nodes (:func:`~auv_formation.observers.dispatch.observer_output`,
:func:`~auv_formation.event_controller.control_row`, :func:`~plant_sim.plant.offer_row`,
:func:`~plant_sim.plant.advance_row`), so a lockstep ROS run and the engine give the same
numbers. State lives in the arrays of :class:`Rows`; per-step arrays are only written where the
caller asked for them (:class:`Logs`, empty arrays otherwise); the figures of merit are always
accumulated (:mod:`auv_formation.accumulators`).

Rows reach the kernels as :func:`~plant_sim.jit.row` / :func:`~plant_sim.jit.unowned` views
(``a[i]`` without a reference count; every array they view outlives them): with
numba's own views the loop made 138 reference-count calls per follower-step, 51 of them atomic
increments of a shared count, 23-36 % of its CPU in two profiles (docs/performance.md).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from auv_formation.accumulators import accumulate_row
from auv_formation.controller import L_E1, L_E2, L_UBAR, L_VD
from auv_formation.event_controller import (
    H_TAU,
    KIND_CHANNEL,
    KIND_FULL,
    KIND_MESSAGE,
    KIND_MIXED,
    WK_NEW,
    WK_OBS,
    WK_VARPI,
    WORK_ROWS,
    control_row,
    control_row_channel,
    control_row_message,
    control_row_plain,
)
from auv_formation.observers.dispatch import observer_advance, observer_output
from auv_formation.triggers.message import resend_after
from plant_sim.integrate import RK4_WORK, stage_trig
from plant_sim.jit import parallel_kernel, prange, row, serial_twin, swapped, unowned
from plant_sim.model import attitude, rotate
from plant_sim.noise import measure
from plant_sim.plant import advance_row, advance_row_wrench, offer_row

__all__ = ["SIG_INDEX", "STATUS_RUNNING", "STATUS_SINGULAR", "STATUS_VIOLATION", "Logs",
           "Rows", "Shared", "loop_for", "run_steps", "run_steps_channel", "run_steps_message",
           "run_steps_plain"]

#: Index of each recordable signal (the order of :data:`auv_formation.result.SIGNALS`).
SIG_INDEX: dict[str, int] = {n: i for i, n in enumerate(
    ("x_hat", "v_hat", "d_hat", "x_tilde", "e1", "e2", "v_d", "u_bar", "varpi", "u_eq", "tau",
     "e1_true"))}
_XH, _VH, _DH, _XT, _E1, _E2, _VD, _UB, _VP, _UQ, _TAU, _E1T = range(12)

#: Group status.
STATUS_RUNNING, STATUS_VIOLATION, STATUS_SINGULAR = 0, 1, 2


class Shared(NamedTuple):
    """What every follower of the run shares."""

    freqs: np.ndarray  # (F,) disturbance frequencies (rad/s)
    mass: np.ndarray  # (5,) the controller's nominal M diagonal (kg, kg m^2)
    obs_kind: int
    obs_params: np.ndarray  # (OBS_SIZE,)
    law_options: np.ndarray  # (LAW_SIZE,)
    x0: np.ndarray  # (K+1, 5) leader reference (m, rad)
    x0d: np.ndarray  # (K+1, 5) (m/s, rad/s)
    x0dd: np.ndarray  # (K+1, 5) (m/s^2, rad/s^2)
    dt: float  # s
    substeps: int
    wrench: bool  # wrench transport (else channels)
    drop_p: float  # link loss probability (-)
    delay: int  # link delay (steps)
    stop_on_violation: bool
    pose_estimate: bool  # the law uses the observer's x_hat instead of the measured pose
    tail_start: int  # first step of the metrics' tail
    band_x: float  # observer settling band, pose (m, rad)
    band_v: float  # observer settling band, velocity (m/s, rad/s)


class Rows(NamedTuple):
    """Per-follower parameters (first block) and state (second block)."""

    model: np.ndarray  # (N, MODEL_SIZE) the plant's model of each vehicle
    d_const: np.ndarray  # (N, 5) disturbance coefficients
    d_sin: np.ndarray  # (N, F, 5)
    d_cos: np.ndarray  # (N, F, 5)
    offsets: np.ndarray  # (N, 5) formation offsets P_i (m, rad)
    gains: np.ndarray  # (N, 6, 5) law gains and bounds
    modes: np.ndarray  # (N,) trigger mode codes
    tc: np.ndarray  # (N, TRIGGER_CONSTANTS = 9, 5) trigger constants (triggers/layout.py)
    row_id: np.ndarray  # (N,) index of the follower in its scenario (random draws)
    link_seed: np.ndarray  # (N,)
    noise_std: np.ndarray  # (N, 5) pose noise (m, rad)
    noise_seed: np.ndarray  # (N,)
    band_e1: np.ndarray  # (N, 5) settling band of e1 (m, rad)
    group_start: np.ndarray  # (G,) first row of each group
    group_end: np.ndarray  # (G,) one past its last row
    # --- state
    eta: np.ndarray  # (N, 5) true pose (m, rad)
    sigma: np.ndarray  # (N, 5) body velocity (m/s, rad/s)
    held: np.ndarray  # (N, 5) the plant's held input
    ring_val: np.ndarray  # (N, D+1, 5) link
    ring_mask: np.ndarray  # (N, D+1, 5) link
    link_counts: np.ndarray  # (N, 2) offered, dropped
    delivered: np.ndarray  # (N,) messages applied by the plant
    xh: np.ndarray  # (N, 5) observer state
    vh: np.ndarray  # (N, 5)
    dh: np.ndarray  # (N, 5)
    hold: np.ndarray  # (N, 3 + d, 5) controller memory (d: controller.link_delay_steps)
    tstate: np.ndarray  # (N, TRIGGER_STATE = 23) trigger and filter memory (triggers/layout.py)
    fa: np.ndarray  # accumulators
    ia: np.ndarray
    counts: np.ndarray
    status: np.ndarray  # (G,) STATUS_*
    stop_step: np.ndarray  # (G,) step at which the group stopped (K if it did not)
    first_violation: np.ndarray  # (G, 4): row, channel, error (1|2), value
    act: np.ndarray  # (N, A_ROWS, C) thruster layouts and governor (N, 0, 5): none
    pst: np.ndarray  # (N, P_ROWS, C) the plant's thruster state (N, 0, 5): none


class Logs(NamedTuple):
    """Per-step arrays; an array with a zero-length first axis is not written."""

    eta: np.ndarray  # (K+1, N, 5)
    sigma: np.ndarray  # (K+1, N, 5)
    fired: np.ndarray  # (K, N, 5) bool
    relative: np.ndarray  # (K, N, 5) bool
    sent: np.ndarray  # (K, N) bool
    signals: np.ndarray  # (S, K, N, 5)
    slot: np.ndarray  # (len(SIG_INDEX) = 12,) position of each signal in ``signals`` (-1: none)


@parallel_kernel
def run_steps(k0: int, k1: int, sh: Shared, r: Rows, lg: Logs) -> None:
    """Advance every running group from step ``k0`` to ``k1`` (exclusive), in place."""
    n_freq = sh.freqs.shape[0]
    trig = np.empty((k1 - k0, sh.substeps, 3, n_freq, 2))
    for k in range(k0, k1):
        stage_trig(sh.freqs, k * sh.dt, sh.dt, sh.substeps, row(trig, k - k0))
    ideal = sh.drop_p == 0.0 and sh.delay == 0
    thr = r.act.shape[1] > 0 and sh.wrench
    # numba loses a direct store into an array field of a NamedTuple inside prange: every
    # array written below is taken out of its tuple first
    xh_all = r.xh
    vh_all = r.vh
    dh_all = r.dh
    status = r.status
    stop_step = r.stop_step
    first_violation = r.first_violation
    delivered = r.delivered
    tstate_all = r.tstate
    link_counts = r.link_counts
    log_eta = lg.eta
    log_sigma = lg.sigma
    log_fired = lg.fired
    log_rel = lg.relative
    log_sent = lg.sent
    log_sig = lg.signals
    states = lg.eta.shape[0] > 0
    events = lg.fired.shape[0] > 0
    nsig = lg.signals.shape[0]
    n_groups = r.group_start.shape[0]
    for g in prange(n_groups):
        if status[g] != STATUS_RUNNING:
            continue
        a, b = r.group_start[g], r.group_end[g]
        m = b - a
        x = np.empty((m, 5))
        xt = np.empty((m, 5))
        xhd = np.empty((m, 5))
        drift = np.empty((m, 5))
        dhd = np.empty((m, 5))
        lout = np.empty((m, 6, 5))
        bad = np.zeros((m, 2, 5), dtype=np.bool_)
        work = np.empty((m, WORK_ROWS, 5))
        flags = np.zeros((m, 2, 5), dtype=np.bool_)
        send = np.zeros(m, dtype=np.bool_)
        vtrue = np.empty(5)
        xerr = np.empty(5)
        verr = np.empty(5)
        e1t = np.empty(5)
        w = np.empty((RK4_WORK, 5))
        op = unowned(sh.obs_params)
        for k in range(k0, k1):
            violated = False
            for q in range(m):
                i = a + q
                measure(row(r.eta, i), row(r.noise_std, i), r.noise_seed[i], r.row_id[i], k,
                        row(x, q))
                if k == 0:  # x_hat = x(0), v_hat = d_hat = 0
                    for j in range(5):
                        xh_all[i, j] = x[q, j]
                        vh_all[i, j] = 0.0
                        dh_all[i, j] = 0.0
                observer_output(sh.obs_kind, op, row(r.xh, i), row(r.vh, i), row(r.dh, i),
                                row(x, q), row(xt, q), row(xhd, q), row(drift, q), row(dhd, q))
                if nsig > 0:
                    for j in range(5):
                        if lg.slot[_XH] >= 0:
                            log_sig[lg.slot[_XH], k, i, j] = r.xh[i, j]
                        if lg.slot[_VH] >= 0:
                            log_sig[lg.slot[_VH], k, i, j] = r.vh[i, j]
                        if lg.slot[_DH] >= 0:
                            log_sig[lg.slot[_DH], k, i, j] = r.dh[i, j]
                pose = row(r.xh, i) if sh.pose_estimate else row(x, q)
                send[q] = control_row(pose, row(sh.x0, k), row(sh.x0d, k), row(sh.x0dd, k),
                                      row(r.offsets, i), row(r.vh, i), row(drift, q),
                                      row(r.gains, i), unowned(sh.law_options), r.modes[i],
                                      row(r.tc, i), row(r.tstate, i), unowned(sh.mass),
                                      sh.wrench, k, sh.dt, row(r.hold, i), row(lout, q),
                                      row(bad, q), row(work, q), row(flags, q), row(r.act, i))
                # figures of merit against the truth (the controller never sees it)
                ct, st, cp, sp = attitude(row(r.eta, i))
                rotate(ct, st, cp, sp, row(r.sigma, i), unowned(vtrue))
                for j in range(5):
                    xerr[j] = r.eta[i, j] - r.xh[i, j]
                    verr[j] = vtrue[j] - r.vh[i, j]
                    e1t[j] = r.eta[i, j] - sh.x0[k, j] + r.offsets[i, j]
                lq = row(lout, q)
                gi = row(r.gains, i)
                accumulate_row(k, sh.tail_start, row(row(flags, q), 0), send[q], row(lq, L_E1),
                               row(lq, L_E2), row(gi, 0), row(gi, 1), unowned(xerr),
                               unowned(verr), unowned(e1t), sh.band_x, sh.band_v,
                               row(r.band_e1, i), row(r.fa, i), row(r.ia, i), row(r.counts, i))
                if events:
                    log_sent[k, i] = send[q]
                    for j in range(5):
                        log_fired[k, i, j] = flags[q, 0, j]
                        log_rel[k, i, j] = flags[q, 1, j]
                if nsig > 0:
                    for j in range(5):
                        if lg.slot[_XT] >= 0:
                            log_sig[lg.slot[_XT], k, i, j] = xt[q, j]
                        if lg.slot[_E1] >= 0:
                            log_sig[lg.slot[_E1], k, i, j] = lout[q, L_E1, j]
                        if lg.slot[_E2] >= 0:
                            log_sig[lg.slot[_E2], k, i, j] = lout[q, L_E2, j]
                        if lg.slot[_VD] >= 0:
                            log_sig[lg.slot[_VD], k, i, j] = lout[q, L_VD, j]
                        if lg.slot[_UB] >= 0:
                            log_sig[lg.slot[_UB], k, i, j] = lout[q, L_UBAR, j]
                        if lg.slot[_VP] >= 0:
                            log_sig[lg.slot[_VP], k, i, j] = work[q, WK_VARPI, j]
                        if lg.slot[_UQ] >= 0:
                            log_sig[lg.slot[_UQ], k, i, j] = work[q, WK_OBS, j]
                        if lg.slot[_TAU] >= 0:
                            log_sig[lg.slot[_TAU], k, i, j] = r.hold[i, H_TAU, j]
                        if lg.slot[_E1T] >= 0:
                            log_sig[lg.slot[_E1T], k, i, j] = e1t[j]
                for j in range(5):
                    if (bad[q, 0, j] or bad[q, 1, j]) and not violated:
                        violated = True
                        if first_violation[g, 0] < 0:
                            first_violation[g, 0] = q
                            first_violation[g, 1] = j
                            first_violation[g, 2] = 1 if bad[q, 0, j] else 2
                            first_violation[g, 3] = (lout[q, L_E1, j] if bad[q, 0, j]
                                                       else lout[q, L_E2, j])
            if violated and sh.stop_on_violation:
                status[g] = STATUS_VIOLATION
                stop_step[g] = k
                break
            singular = False
            for q in range(m):
                i = a + q
                observer_advance(sh.obs_kind, op, row(r.xh, i), row(r.vh, i), row(r.dh, i),
                                 row(x, q), row(xt, q), row(xhd, q), row(drift, q), row(dhd, q),
                                 row(row(work, q), WK_OBS), sh.dt)
                if sh.wrench:
                    if send[q]:
                        lost_before = link_counts[i, 1]
                        delivered[i] += offer_row(  # sh.wrench, not True: one signature
                            ideal, sh.wrench, sh.drop_p, sh.delay, r.link_seed[i], r.row_id[i], k,
                            row(row(r.hold, i), H_TAU), row(row(flags, q), 0), row(r.held, i),
                            row(r.ring_val, i), row(r.ring_mask, i), row(link_counts, i))
                        # transport.resend: the receipt of a lost wrench never comes
                        resend_after(row(r.tc, i), row(tstate_all, i),
                                     link_counts[i, 1] > lost_before)
                else:
                    delivered[i] += offer_row(  # sh.wrench, not False: one signature
                        ideal, sh.wrench, sh.drop_p, sh.delay, r.link_seed[i], r.row_id[i], k,
                        row(row(work, q), WK_NEW), row(row(flags, q), 0), row(r.held, i),
                        row(r.ring_val, i), row(r.ring_mask, i), row(r.link_counts, i))
                n_applied, sing = advance_row(
                    ideal, sh.wrench, sh.delay, k, row(r.model, i), row(r.eta, i),
                    row(r.sigma, i), row(r.held, i), row(r.ring_val, i), row(r.ring_mask, i),
                    row(trig, k - k0), row(r.d_const, i), row(r.d_sin, i), row(r.d_cos, i),
                    sh.dt, sh.substeps, unowned(w), row(r.act, i), row(r.pst, i), thr)
                delivered[i] += n_applied
                singular = singular or sing
                if states:
                    for j in range(5):
                        log_eta[k + 1, i, j] = r.eta[i, j]
                        log_sigma[k + 1, i, j] = r.sigma[i, j]
            if singular:
                status[g] = STATUS_SINGULAR
                stop_step[g] = k
                break


#: :func:`run_steps` for scenarios with the ``wrench`` transport and no thrusters (the
#: paper's) and any trigger modes: the same operations, with
#: :func:`~auv_formation.event_controller.control_row_plain` and
#: :func:`~plant_sim.plant.advance_row_wrench`, which compile neither the thrusters nor the
#: earth-frame input's RK4 (docs/performance.md, "Cold start, part 4"). Its serial twin is
#: ``serial_twin(run_steps_plain)``; :func:`loop_for` chooses.
run_steps_plain = swapped(run_steps, "run_steps_plain", control_row=control_row_plain,
                          advance_row=advance_row_wrench)
#: :func:`run_steps_plain` for per-channel trigger modes only (the paper's: the control row
#: without the whole-message rules, :func:`~auv_formation.event_controller.control_row_channel`;
#: docs/performance.md, "Cold start, part 5").
run_steps_channel = swapped(run_steps, "run_steps_channel", control_row=control_row_channel,
                            advance_row=advance_row_wrench)
#: :func:`run_steps_plain` for whole-message trigger modes only.
run_steps_message = swapped(run_steps, "run_steps_message", control_row=control_row_message,
                            advance_row=advance_row_wrench)

#: The loop of each kind (:func:`~auv_formation.event_controller.kernel_kind`).
_LOOP_OF_KIND = {KIND_CHANNEL: run_steps_channel, KIND_MESSAGE: run_steps_message,
                 KIND_MIXED: run_steps_plain, KIND_FULL: run_steps}


def loop_for(kind: str, parallel: bool) -> Callable[..., None]:
    """The loop of a run whose kernels are of the kind ``kind``
    (:func:`~auv_formation.event_controller.kernel_kind` of its transport, thrusters and
    trigger modes); its serial twin unless ``parallel``."""
    loop = _LOOP_OF_KIND[kind]
    return loop if parallel else serial_twin(loop)
