"""The controller's side of one step: law (23), trigger (20)-(22), and the held input.

What travels on the wire [choice, docs/equations.md]: in ``wrench`` transport a trigger sends
the body wrench ``tau_k = M R(eta_k)^-1 u_eq`` and the plant holds it; the input the vehicle
receives between events, ``R(eta) M^-1 tau_k``, drifts with attitude, and the trigger and the
observer use that *applied* value. In ``channels`` transport each fired channel sends its
``u_eq,j`` and the plant holds ``u_eq`` itself.

The kernel :func:`control_row` is one follower's step; its memory between steps is the
(3 + d, 5) ``hold`` array (rows :data:`H_TAU`, :data:`H_UEQ`, :data:`H_VDPREV`, then the last d
wrenches sent when ``controller.link_delay_steps = d``) and the trigger's state.

Delay model (``controller.link_delay_steps = d``, wrench transport; docs/choices.md): over a
link that delays every wrench by d steps the plant holds, over [t_k, t_k+1), the wrench last
sent at or before step k - d (zero before the first). The controller keeps
``tau_k-d .. tau_k-1`` and gives the observer ``R(eta_k) M^-1 tau_k-d`` as the applied input
(row :data:`WK_OBS` of the work array); the trigger still compares with the wrench last sent.
With d = 0 the observer gets the input after the decision (:data:`WK_OBS` = :data:`WK_NEW`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from auv_formation.controller import (
    L_E1,
    L_E2,
    L_EBAR,
    L_UBAR,
    L_VD,
    L_VDD,
    O_DRIFT,
    ControlOutput,
    law_row,
    law_row_explicit,
)
from auv_formation.governor import governed_reference, no_governor
from auv_formation.triggers.dispatch import rule_row, rule_row_channel, rule_row_message
from auv_formation.triggers.filter import drift_filter_row, filter_row
from auv_formation.triggers.layout import TC_GATE, TG_FILT, TRIGGER_STATE
from auv_formation.triggers.params import TriggerDecision
from auv_formation.triggers.registry import WHOLE_MESSAGE_CODES
from plant_sim.jit import kernel, swapped
from plant_sim.model import attitude, kinematics, kinematics_inverse, rotate, rotate_inverse
from plant_sim.plant import plain_plant
from plant_sim.thrusters import (
    A_FCMD,
    A_GOV_K,
    A_GOV_T,
    A_MODEL,
    A_SCRATCH,
    P_APPLIED,
    P_ROWS,
    achieved,
    lagged,
    no_achieved,
    no_lagged,
    no_thrusters_step,
    thrusters_step,
)

if TYPE_CHECKING:  # only annotations: the scenario stands above the kernels
    from auv_formation.scenario import Scenario

__all__ = ["HOLD_ROWS", "KERNEL_KINDS", "KIND_CHANNEL", "KIND_FULL", "KIND_MESSAGE",
           "KIND_MIXED", "WORK_ROWS", "ControlStep", "HoldState", "applied_input",
           "control_row", "control_row_channel", "control_row_for", "control_row_message",
           "control_row_plain", "control_step", "initial_hold", "kernel_kind",
           "wrench_from_input"]

#: Rows of the hold array: body wrench last sent (N, N m), earth-frame input last sent
#: (m/s^2, rad/s^2), previous virtual velocity (m/s, rad/s); from H_HIST on, the wrenches
#: last sent as of steps k-d .. k-1 (N, N m; delay model).
H_TAU, H_UEQ, H_VDPREV, H_HIST = range(4)
HOLD_ROWS = 3
#: Rows of the work array (prefix WK_, unlike the model's velocity index W): applied input
#: before the decision, after it, varpi, the input the observer integrates (all m/s^2,
#: rad/s^2), the trigger's u_bar and e2 (filtered with ``trigger.filter``, else the law's), the
#: drift law (23) uses (its low-pass with ``controller.drift_filter``, else the observer's).
WK_HELD, WK_NEW, WK_VARPI, WK_OBS, WK_UF, WK_EF, WK_DRIFT = range(7)
WORK_ROWS = 7


@kernel
def allocated_input(act: np.ndarray, mass: np.ndarray, ct: float, st: float, cp: float,
                    sp: float, u: np.ndarray) -> None:
    """``u`` (earth-frame input, m/s^2, rad/s^2) replaced in place by what the thrusters can
    give for it: its wrench ``M R(x)^-1 u`` allocated within the limits
    (:func:`~plant_sim.thrusters.achieved`), rotated back (scratch rows ``A_SCRATCH + 10``,
    ``+ 11`` of ``act``)."""
    tw = act[A_SCRATCH + 10]
    fw = act[A_SCRATCH + 11]
    rotate_inverse(ct, st, cp, sp, u, tw)
    for j in range(5):
        tw[j] = mass[j] * tw[j]
    achieved(act, tw, fw, tw)
    for j in range(5):
        tw[j] = tw[j] / mass[j]
    rotate(ct, st, cp, sp, tw, u)


@kernel
def control_row(x: np.ndarray, x0: np.ndarray, x0d: np.ndarray, x0dd: np.ndarray,
                offset: np.ndarray, vh: np.ndarray, drift: np.ndarray, gains: np.ndarray,
                lopts: np.ndarray, mode: int, tc: np.ndarray, tstate: np.ndarray,
                mass: np.ndarray, wrench: bool, step: int, dt: float, hold: np.ndarray,
                lout: np.ndarray, bad: np.ndarray, work: np.ndarray, flags: np.ndarray,
                act: np.ndarray) -> bool:
    """Law (23) and the trigger for one follower at step ``step``; updates ``hold`` and
    ``tstate`` in place and returns whether a message is sent (any channel fired).

    ``act`` is the follower's packed thruster layout (:func:`plant_sim.thrusters.pack`; no
    rows: unlimited input, the paper's). With thrusters (docs/choices.md, "Thrusters"): the
    law runs on the governed reference (:func:`~auv_formation.governor.governed_reference`,
    the law's bound kappa1 - D while the governor runs) when the governor is on; the
    trigger sees the input the thrusters can give (u_bar's wrench allocated, then rotated
    back), a message carries the allocated wrench ``B f`` (``f`` kept in
    ``act[A_FCMD]``), and the observer integrates that achieved input; with a thruster lag
    it integrates what the lagged thrusters give for the wrench the plant holds (the plant's
    own :func:`~plant_sim.thrusters.thrusters_step` run on a model of its thruster state,
    ``act[A_MODEL:]``, as the delay model does for the link). ``lout``'s e1 is the true error
    ``e1' + d`` and ``bad`` flags it against kappa1 as well as the law's bounds.

    ``x`` is the measured pose; ``vh`` and ``drift`` the observer's estimate; ``lout``/``bad``
    receive :func:`~auv_formation.controller.law_row`'s outputs; ``work`` rows: the applied
    input before the decision, the input after it, varpi, the input the observer integrates
    (the one after the decision, or with the delay model the wrench sent d steps ago);
    ``flags`` rows: fired, relative branch. The trigger is
    :func:`~auv_formation.triggers.filter.filter_row` then
    :func:`~auv_formation.triggers.dispatch.rule_row`, each called once (mode ``mode``,
    constants ``tc``):
    it sees ``u_bar`` and ``e2`` through the filter (unchanged unless ``trigger.filter > 0``);
    the law's own outputs in ``lout`` are never filtered. With thrusters *and* the filter the
    order is filter, then allocate: the rule sees (and an event sends) the allocated low-pass
    of the law's own ``u_bar``, which stays unallocated in ``lout`` (the reference of
    ``trigger.integral_reference: raw``); allocating a noisy ``u_bar`` at every step and
    filtering that would bias the mean input (the clipped noise).
    """
    thr = act.shape[0] > 0
    g = gains
    r0, r1, r2 = x0, x0d, x0dd
    if thr:
        ref = act[A_SCRATCH:A_SCRATCH + 3]
        g = act[A_SCRATCH + 3:A_SCRATCH + 9]
        dgov = act[A_SCRATCH + 9]
        governed_reference(act, step * dt, x0, x0d, x0dd, ref, dgov)
        t = step * dt
        for r in range(6):
            for j in range(5):
                g[r, j] = gains[r, j]
        for j in range(5):
            if t < act[A_GOV_T, j]:
                g[0, j] = act[A_GOV_K, j]
        r0, r1, r2 = ref[0], ref[1], ref[2]
    # one call of each inlined kernel (law_row, rule_row), whichever branch: numba types and
    # lowers an inlined kernel once per call site (docs/performance.md, "Cold start")
    # the drift the law uses (controller.drift_filter; a bitwise copy when off)
    drift_filter_row(lopts[O_DRIFT], tstate, step == 0, drift, work[WK_DRIFT])
    law_row(x, r0, r1, r2, offset, vh, work[WK_DRIFT], g, lopts, hold[H_VDPREV], step > 0, dt,
            lout, bad)
    ct, st, cp, sp = attitude(x)
    # with trigger.filter and thrusters the law is filtered first and the low-pass allocated
    # (clipping a noisy u_bar and then filtering it would bias the mean the vehicle gets)
    prefilter = thr and wrench and tc[TC_GATE, TG_FILT] > 0.0
    if thr and wrench and not prefilter:  # the trigger decides on what the thrusters give
        allocated_input(act, mass, ct, st, cp, sp, lout[L_UBAR])
    # the trigger's filter (one call site, as for law_row and rule_row)
    filter_row(tc, tstate, step == 0, lout[L_UBAR], lout[L_E2], work[WK_UF], work[WK_EF])
    if prefilter:
        allocated_input(act, mass, ct, st, cp, sp, work[WK_UF])
    held = work[WK_HELD]
    if wrench:  # R(x) M^-1 tau: what the held wrench gives at this attitude
        for j in range(5):
            work[WK_NEW, j] = hold[H_TAU, j] / mass[j]
        rotate(ct, st, cp, sp, work[WK_NEW], held)
    else:
        for j in range(5):
            held[j] = hold[H_UEQ, j]
    rule_row(mode, tc, tstate, step == 0, held, lout, g, lopts, dt, work[WK_UF], work[WK_EF],
             work[WK_NEW], flags[0], work[WK_VARPI], flags[1])
    send = False
    for j in range(5):
        send = send or flags[0, j]
    if send or not wrench:  # tau = M R(x)^-1 u_eq
        rotate_inverse(ct, st, cp, sp, work[WK_NEW], hold[H_TAU])
        for j in range(5):
            hold[H_TAU, j] = mass[j] * hold[H_TAU, j]
        if thr and wrench:  # the wrench the thrusters give, and the input it is
            achieved(act, hold[H_TAU], act[A_FCMD], hold[H_TAU])
            for j in range(5):
                act[A_SCRATCH + 10, j] = hold[H_TAU, j] / mass[j]
            rotate(ct, st, cp, sp, act[A_SCRATCH + 10], work[WK_NEW])
    if thr:  # the true error e1 = e1' + d, against kappa1 as well
        for j in range(5):
            e = lout[L_E1, j] + act[A_SCRATCH + 9, j]
            lout[L_E1, j] = e
            if not np.abs(e) < gains[0, j]:
                bad[0, j] = True
    for j in range(5):
        hold[H_UEQ, j] = work[WK_NEW, j]
        hold[H_VDPREV, j] = lout[L_VD, j]
    d = hold.shape[0] - HOLD_ROWS
    if thr and wrench and lagged(act):  # what the lagged thrusters give for the held wrench
        model = act[A_MODEL:A_MODEL + P_ROWS]
        thrusters_step(act, model, hold[H_HIST] if d > 0 else hold[H_TAU], dt)
        lag = act[A_SCRATCH + 12]
        for j in range(5):
            lag[j] = model[P_APPLIED, j] / mass[j]
        rotate(ct, st, cp, sp, lag, work[WK_OBS])
    if d > 0:  # the plant holds tau_k-d: the observer integrates that, at this attitude
        for j in range(5):
            hold[H_HIST, j] = hold[H_HIST, j] / mass[j]
        if not (thr and wrench and lagged(act)):
            rotate(ct, st, cp, sp, hold[H_HIST], work[WK_OBS])
        for r in range(H_HIST, H_HIST + d - 1):
            for j in range(5):
                hold[r, j] = hold[r + 1, j]
        for j in range(5):
            hold[H_HIST + d - 1, j] = hold[H_TAU, j]
    elif not (thr and wrench and lagged(act)):
        for j in range(5):
            work[WK_OBS, j] = work[WK_NEW, j]
    return send


@kernel
def _no_allocated_input(act: np.ndarray, mass: np.ndarray, ct: float, st: float, cp: float,
                        sp: float, u: np.ndarray) -> None:
    """:func:`allocated_input` where there are no thrusters: never called."""
    return None


_PLAIN = dict(governed_reference=no_governor, allocated_input=_no_allocated_input,
              achieved=no_achieved, lagged=no_lagged, thrusters_step=no_thrusters_step)
#: :func:`control_row` for a follower without thrusters (``act`` with no rows, so ``thr`` is
#: False) and any trigger mode: the same operations on that path; it compiles neither the
#: allocation nor the governor (docs/performance.md, "Cold start, part 4").
control_row_plain = swapped(control_row, "control_row_plain", **_PLAIN)
#: :func:`control_row_plain` for the per-channel trigger modes only and a law without a hold
#: (the paper's: ``switching``, ``controller.hold = 0``;
#: :func:`~auv_formation.triggers.dispatch.rule_row_channel`,
#: :func:`~auv_formation.controller.law_row_explicit`): it compiles none of the whole-message
#: rules and no implicit point (docs/performance.md, "Cold start, part 5").
control_row_channel = swapped(control_row, "control_row_channel", **_PLAIN,
                              rule_row=rule_row_channel, law_row=law_row_explicit)
#: :func:`control_row_plain` for the whole-message trigger modes only
#: (:func:`~auv_formation.triggers.dispatch.rule_row_message`).
control_row_message = swapped(control_row, "control_row_message", **_PLAIN,
                              rule_row=rule_row_message)

#: The kinds of kernels a run uses (:func:`kernel_kind`): the ``wrench`` transport without
#: thrusters and per-channel trigger modes only with a law without a hold (the paper's),
#: whole-message modes only, or any modes and law (a batch of several modes); every other
#: run (``channels``, thrusters).
KIND_CHANNEL, KIND_MESSAGE, KIND_MIXED, KIND_FULL = "channel", "message", "mixed", "full"
KERNEL_KINDS: tuple[str, ...] = (KIND_CHANNEL, KIND_MESSAGE, KIND_MIXED, KIND_FULL)


def kernel_kind(wrench: bool, thrusters: bool, modes: Iterable[int], hold: bool) -> str:
    """Which twins a run of the ``wrench`` transport (``wrench``), with thrusters or not
    (``thrusters``), the trigger mode codes ``modes`` (one per row; none: any) and a law with
    a hold or not (``hold``: ``controller.hold > 0``, ``lopts[O_HOLD]``) runs: the one choice
    the loop (:func:`auv_formation.lockstep.loop_for`), the controller's stepper and the
    compile stages (:func:`auv_formation.compile.kind_of`) all make with it, and
    :class:`~plant_sim.plant.Plant` its plant-level half (:func:`~plant_sim.plant.plain_plant`).
    A twin is only ever called with the rows it was chosen for, so its stand-ins are never
    reached and the numbers are those of :func:`control_row` (:func:`plant_sim.jit.swapped`).
    Per-channel modes with a hold run the ``mixed`` twin (it has every rule and the hold)."""
    if not plain_plant(bool(wrench), bool(thrusters)):
        return KIND_FULL
    families = {bool(WHOLE_MESSAGE_CODES[int(m)]) for m in modes}
    if families == {False} and not hold:
        return KIND_CHANNEL
    if families == {True}:
        return KIND_MESSAGE
    return KIND_MIXED


#: The control row of each kind (:func:`kernel_kind`).
_ROW_OF_KIND = {KIND_CHANNEL: control_row_channel, KIND_MESSAGE: control_row_message,
                KIND_MIXED: control_row_plain, KIND_FULL: control_row}


def control_row_for(kind: str) -> Callable[..., bool]:
    """The control row (a twin of :func:`control_row`) of the kind ``kind``
    (:func:`kernel_kind`)."""
    return _ROW_OF_KIND[kind]


@dataclass(frozen=True)
class HoldState:
    """What the controller side remembers between steps, each ``(N, 5)``.

    tau: body wrench last sent (N, N m); u_eq: earth-frame input last sent (m/s^2, rad/s^2);
    v_d_prev: previous virtual velocity (for the backward-difference option); step: next k;
    trigger: the trigger rules' internal state (N, TRIGGER_STATE); history: the wrenches last
    sent as of steps k-d .. k-1 (N, d, 5) (N, N m; delay model, d = 0 without).
    """

    tau: np.ndarray
    u_eq: np.ndarray
    v_d_prev: np.ndarray | None
    step: int
    trigger: np.ndarray = field(default_factory=lambda: np.zeros((0, TRIGGER_STATE)))
    history: np.ndarray | None = None


@dataclass(frozen=True)
class ControlStep:
    """Result of :func:`control_step` at step k."""

    control: ControlOutput
    decision: TriggerDecision
    #: (N, 5) input applied from t_k on (what the observer integrates; with
    #: ``controller.link_delay_steps = d`` the wrench sent d steps earlier, rotated to eta_k)
    applied: np.ndarray
    tau: np.ndarray  # (N, 5) body wrench held from t_k on
    send: np.ndarray  # (N,) bool: a wrench message at this step (any channel fired)
    state: HoldState

    @property
    def u_eq(self) -> np.ndarray:
        """The applied input (alias of :attr:`applied`, the name the records use)."""
        return self.applied


def initial_hold(n: int) -> HoldState:
    """Nothing sent yet: ``u_eq = 0`` (Algorithm A1, line 1)."""
    return HoldState(tau=np.zeros((n, 5)), u_eq=np.zeros((n, 5)), v_d_prev=None, step=0,
                     trigger=np.zeros((n, TRIGGER_STATE)))


def applied_input(sc: Scenario, hold: HoldState, eta: np.ndarray) -> np.ndarray:
    """The equivalent input the vehicle receives at pose ``eta``: ``R(eta) M^-1 tau`` (wrench
    transport) or ``u_eq`` (channels transport)."""
    if sc.transport == "wrench":
        return kinematics(eta, hold.tau / sc.params.mass_diag)
    return hold.u_eq


def wrench_from_input(sc: Scenario, eta: np.ndarray, u_eq: np.ndarray) -> np.ndarray:
    """Body wrench ``tau = M R(eta)^-1 u_eq`` (N, N m)."""
    return sc.params.mass_diag * kinematics_inverse(eta, u_eq)


@kernel
def _control_rows(x: np.ndarray, x0: np.ndarray, x0d: np.ndarray, x0dd: np.ndarray,
                  offset: np.ndarray, vh: np.ndarray, drift: np.ndarray, gains: np.ndarray,
                  lopts: np.ndarray, modes: np.ndarray, tc: np.ndarray, tstate: np.ndarray,
                  mass: np.ndarray, wrench: bool, step: int, dt: float, hold: np.ndarray,
                  lout: np.ndarray, bad: np.ndarray, work: np.ndarray, flags: np.ndarray,
                  send: np.ndarray, act: np.ndarray) -> None:
    for i in range(x.shape[0]):
        send[i] = control_row(x[i], x0[i], x0d[i], x0dd[i], offset[i], vh[i], drift[i],
                              gains[i], lopts, modes[i], tc[i], tstate[i], mass, wrench, step,
                              dt, hold[i], lout[i], bad[i], work[i], flags[i], act[i])


def control_step(
    sc: Scenario,
    hold: HoldState,
    x: np.ndarray,
    x0: np.ndarray,
    x0_dot: np.ndarray,
    x0_ddot: np.ndarray,
    v_hat: np.ndarray,
    drift: np.ndarray,
) -> ControlStep:
    """One control decision at step ``hold.step`` for every row of ``sc`` (kernel
    :func:`control_row`).

    ``x`` is the measured pose (N, 5); ``x0``, ``x0_dot``, ``x0_ddot`` the leader reference
    (5,) or (N, 5); ``v_hat`` and ``drift`` (= v_hat_dot - u_eq) the observer's estimate at
    this step (N, 5).
    """
    n = sc.n

    def rows(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (n, 5)))

    d = sc.config.controller.link_delay_steps
    h = np.zeros((n, HOLD_ROWS + d, 5))
    h[:, H_TAU], h[:, H_UEQ] = hold.tau, hold.u_eq
    h[:, H_VDPREV] = 0.0 if hold.v_d_prev is None else hold.v_d_prev
    if d > 0 and hold.history is not None:
        h[:, H_HIST:] = hold.history
    tstate = (np.array(hold.trigger, dtype=float) if hold.trigger.shape[0] == n
              else np.zeros((n, TRIGGER_STATE)))
    lout, bad = np.empty((n, 6, 5)), np.zeros((n, 2, 5), np.bool_)
    work, flags = np.empty((n, WORK_ROWS, 5)), np.zeros((n, 2, 5), np.bool_)
    send = np.zeros(n, np.bool_)
    _control_rows(rows(x), rows(x0), rows(x0_dot), rows(x0_ddot), rows(sc.offsets),
                  rows(v_hat), rows(drift), sc.gains.stacked, sc.law_options,
                  sc.trigger.codes(n), sc.trigger.stacked, tstate, sc.params.mass_diag,
                  sc.transport == "wrench", hold.step, sc.dt, h, lout, bad, work, flags, send,
                  sc.thruster_rows())
    ctl = ControlOutput(e1=lout[:, L_E1], e2=lout[:, L_E2], v_d=lout[:, L_VD],
                        v_d_dot=lout[:, L_VDD], e_bar=lout[:, L_EBAR], u_bar=lout[:, L_UBAR],
                        violated1=bad[:, 0], violated2=bad[:, 1])
    dec = TriggerDecision(held=work[:, WK_NEW], fired=flags[:, 0], varpi=work[:, WK_VARPI],
                          relative=flags[:, 1])
    state = HoldState(tau=h[:, H_TAU], u_eq=h[:, H_UEQ], v_d_prev=h[:, H_VDPREV],
                      step=hold.step + 1, trigger=tstate, history=h[:, H_HIST:].copy())
    return ControlStep(control=ctl, decision=dec, applied=work[:, WK_OBS], tau=h[:, H_TAU],
                       send=send, state=state)
