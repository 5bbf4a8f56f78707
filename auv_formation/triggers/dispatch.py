"""One entry point for every trigger rule, selected by the mode's integer code.

:func:`rule_row` is the rule of one follower at one step, as
:func:`~auv_formation.event_controller.control_row` (the engine's loop and the controller node)
calls it after the input filter (:func:`~auv_formation.triggers.filter.filter_row`; one call
site of each): the mode's rule, a per-channel one
(:func:`~auv_formation.triggers.channel.decide_row`, Eqs. (20)-(22) and its comparison modes)
or a whole-message one (:func:`message_row`). :func:`message_row` is the one place a
whole-message rule's code is mapped to its kernels (:mod:`auv_formation.triggers.message`);
docs/extending.md adds one. The codes are :mod:`auv_formation.triggers.registry`'s.
"""

from __future__ import annotations

import numpy as np

from auv_formation.controller import L_UBAR
from auv_formation.triggers.channel import decide_row
from auv_formation.triggers.layout import TC_OPT, TO_RAW, TRIGGER_STATE
from auv_formation.triggers.message import (
    cap_rule,
    dynamic_after,
    dynamic_rule,
    integral_after,
    integral_rule,
    lyapunov_rule,
    message_finish,
    message_start,
    mismatch_norm,
    resend_due,
    vector_rule,
)
from auv_formation.triggers.params import TriggerDecision
from auv_formation.triggers.registry import (
    MODE_CODES,
    MODE_DYNAMIC,
    MODE_INTEGRAL,
    MODE_LYAPUNOV,
    MODE_VECTOR,
    WHOLE_MESSAGE_CODES,
)
from plant_sim.jit import inline_kernel, kernel, swapped

__all__ = ["message_decide", "message_row", "rule_row", "rule_row_channel", "rule_row_message"]


@inline_kernel
def message_row(mode: int, tc: np.ndarray, tstate: np.ndarray, first: bool,
                held: np.ndarray, lout: np.ndarray, u_bar: np.ndarray, gains: np.ndarray,
                lopts: np.ndarray, dt: float, new_held: np.ndarray, fired: np.ndarray,
                varpi: np.ndarray, relative: np.ndarray) -> None:
    """One whole-message decision for one follower (:mod:`auv_formation.triggers.message`):
    ``held`` is the input applied now, ``lout`` the law's outputs
    (:func:`~auv_formation.controller.law_row`), ``u_bar`` the input the rule compares with
    and sends (the law's ``u_bar``, or its low-pass with ``trigger.filter``), ``dt`` the step
    h (s). With ``tc[TC_OPT, TO_RAW] = 1`` (``trigger.integral_reference: raw``) the integral
    rule integrates the mismatch against the law's raw ``u_bar`` (row ``L_UBAR`` of ``lout``)
    while the event still sends ``u_bar`` (the low-pass). Every rule also fires at the cap
    (:func:`~auv_formation.triggers.message.cap_rule`, on the mismatch with ``u_bar``).
    On an event all five channels take ``u_bar``; ``first`` forces one and resets the
    state (I = 0, eta = eta0); an unknown code never fires after the first step. With
    ``transport.resend`` an event is also due once a lost wrench's receipt is overdue
    (:func:`~auv_formation.triggers.message.resend_due`; the caller, which offers the
    message to the link, schedules it with :func:`~auv_formation.triggers.message.
    resend_after`)."""
    allow = message_start(tc, tstate, first)
    norm = mismatch_norm(tc, held, u_bar)
    if mode == MODE_VECTOR:
        rule = vector_rule(norm)
    elif mode == MODE_INTEGRAL:  # one call site of the inlined rule (docs/performance.md)
        ref = lout[L_UBAR] if tc[TC_OPT, TO_RAW] > 0.0 else u_bar
        rule = integral_rule(tc, tstate, held, ref, dt)
    elif mode == MODE_DYNAMIC:
        rule = dynamic_rule(tc, tstate, norm)
    elif mode == MODE_LYAPUNOV:
        rule = lyapunov_rule(tc, held, u_bar, lout, gains, lopts)
    else:
        rule = False
    fire = ((rule or cap_rule(tc, norm) or resend_due(tstate)) and allow) or first
    if mode == MODE_INTEGRAL:
        integral_after(tstate, fire)
    elif mode == MODE_DYNAMIC:
        dynamic_after(tc, tstate, fire, norm)
    message_finish(tstate, fire, held, u_bar, new_held, fired, varpi, relative)


@inline_kernel
def rule_row(mode: int, tc: np.ndarray, tstate: np.ndarray, first: bool, held: np.ndarray,
             lout: np.ndarray, gains: np.ndarray, lopts: np.ndarray, dt: float,
             u_f: np.ndarray, e2_f: np.ndarray, new_held: np.ndarray, fired: np.ndarray,
             varpi: np.ndarray, relative: np.ndarray) -> None:
    """The rule of code ``mode`` on the law's ``u_bar`` and ``e2`` already through the filter
    (``u_f``, ``e2_f``) decides from the applied input ``held``; writes the input after the
    decision, the fired and relative-branch flags and the candidate ``varpi`` (all (5,)).
    ``tc`` and ``tstate`` are the follower's constants and memory
    (:mod:`auv_formation.triggers.layout`), ``lout`` the law's outputs. The controller calls
    the filter, then this, once each, also when it filters the law before allocating it to
    thrusters (:func:`~auv_formation.event_controller.control_row`)."""
    if WHOLE_MESSAGE_CODES[mode]:
        message_row(mode, tc, tstate, first, held, lout, u_f, gains, lopts, dt, new_held,
                    fired, varpi, relative)
    else:
        decide_row(mode, tc, tstate, first, held, u_f, e2_f, new_held, fired, varpi, relative)


@inline_kernel
def _no_message_row(mode: int, tc: np.ndarray, tstate: np.ndarray, first: bool,
                    held: np.ndarray, lout: np.ndarray, u_bar: np.ndarray, gains: np.ndarray,
                    lopts: np.ndarray, dt: float, new_held: np.ndarray, fired: np.ndarray,
                    varpi: np.ndarray, relative: np.ndarray) -> None:
    """:func:`message_row` where every mode is a per-channel one: never called (a stand-in
    in the twins of :func:`plant_sim.jit.swapped`)."""
    return None


@inline_kernel
def _no_decide_row(mode: int, tc: np.ndarray, tstate: np.ndarray, first: bool,
                   held: np.ndarray, u_bar: np.ndarray, e2: np.ndarray, new_held: np.ndarray,
                   fired: np.ndarray, varpi: np.ndarray, relative: np.ndarray) -> None:
    """:func:`~auv_formation.triggers.channel.decide_row` where every mode is a
    whole-message one: never called (a stand-in, as :func:`_no_message_row`)."""
    return None


#: :func:`rule_row` for the per-channel modes only (:data:`~auv_formation.triggers.registry.
#: PER_CHANNEL`, the paper's ``switching`` among them): the same operations for those codes;
#: it compiles none of the whole-message rules (docs/performance.md, "Cold start, part 5").
rule_row_channel = swapped(rule_row, "rule_row_channel", message_row=_no_message_row)
#: :func:`rule_row` for the whole-message modes only: it compiles no per-channel rule.
rule_row_message = swapped(rule_row, "rule_row_message", decide_row=_no_decide_row)


@kernel
def _message_rows(modes: np.ndarray, tc: np.ndarray, tstate: np.ndarray, first: bool,
                  held: np.ndarray, lout: np.ndarray, gains: np.ndarray, lopts: np.ndarray,
                  dt: float, new_held: np.ndarray, fired: np.ndarray, varpi: np.ndarray,
                  relative: np.ndarray) -> None:
    for i in range(held.shape[0]):
        message_row(modes[i], tc[i], tstate[i], first, held[i], lout[i], lout[i, L_UBAR],
                    gains[i], lopts, dt, new_held[i], fired[i], varpi[i], relative[i])


def message_decide(mode: str, tc: np.ndarray, tstate: np.ndarray, first: bool,
                   held: np.ndarray, lout: np.ndarray, gains: np.ndarray, lopts: np.ndarray,
                   dt: float) -> TriggerDecision:
    """:func:`message_row` for every row (tests and analysis): ``tc`` (N, TRIGGER_CONSTANTS,
    5), ``tstate`` (N, TRIGGER_STATE) updated in place, ``held`` (N, 5), ``lout`` (N, 6, 5),
    ``gains`` (N, 6, 5)."""
    n = held.shape[0]
    if tstate.shape != (n, TRIGGER_STATE):
        raise ValueError(f"tstate must be ({n}, {TRIGGER_STATE})")
    out = [np.empty((n, 5)), np.zeros((n, 5), np.bool_), np.empty((n, 5)),
           np.zeros((n, 5), np.bool_)]
    _message_rows(np.full(n, MODE_CODES[mode], dtype=np.int64), np.ascontiguousarray(tc),
                  tstate, bool(first), np.ascontiguousarray(held, dtype=float),
                  np.ascontiguousarray(lout, dtype=float), np.ascontiguousarray(gains),
                  np.ascontiguousarray(lopts, dtype=float), float(dt), *out)
    return TriggerDecision(held=out[0], fired=out[1], varpi=out[2], relative=out[3])
