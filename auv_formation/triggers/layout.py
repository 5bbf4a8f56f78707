"""Index tables of a follower's two trigger arrays, in one place.

Every name here starts with ``TC_`` (rows of the constants), ``TR_`` (entries of the rule row),
``TG_`` (entries of the gate row) or ``TS_`` (slots of the state); no other index table of the
project uses these prefixes (the gains' ``G_``, the model's ``G_`` and ``M_``, the work rows'
``WK_`` are elsewhere). The kernels see them as compile-time constants, so this module is one
of ``plant_sim.jit.KERNEL_MODULES``.

``tc``, the constants, (:data:`TRIGGER_CONSTANTS`, 5) per follower, one column per channel::

    TC_DELTA, TC_ELL, TC_S1, TC_S2, TC_CHI   Eqs. (20)-(22): delta (-), ell (-), s1, s2, chi
                                             (m/s^2, rad/s^2)
    TC_TOL_U, TC_TOL_V                       whole-message tolerances (m/s^2, rad/s^2; m/s, rad/s)
    TC_RULE                                  whole-message scalars: TR_SIGMA (-), TR_LAM (1/s),
                                             TR_THETA (s), TR_ETA0 (-), TR_EPS_V (1/s)
    TC_GATE                                  TG_DWELL (steps), TG_A (-), TG_B (s): the dynamic
                                             rule's exact step; TG_FILT (-): the filter's gain;
                                             TG_CAP (-): trigger.cap, a whole-message rule
                                             also fires at ||m||_S >= TG_CAP (0: off)
    TC_OPT                                   TO_RAW (-): 1 = the integral rule integrates the
                                             mismatch against the law's raw u_bar, not its
                                             low-pass (trigger.integral_reference: raw);
                                             TO_RESEND (steps): transport.resend, the age of
                                             an event whose wrench was lost at which a fresh
                                             one is due (delay_steps + 1; 0: off)

``tstate``, the memory, (:data:`TRIGGER_STATE`,) per follower::

    TS_INT .. +4    the integral rule's I (m/s, rad/s)
    TS_ETA          the dynamic rule's eta (-)
    TS_AGE          steps since the last event (whole-message rules)
    TS_RESEND       the age at which a resend is due (0: none; transport.resend)
    TS_UF .. +4     the filter's u_bar (m/s^2, rad/s^2)
    TS_EF .. +4     the filter's e2 (m/s, rad/s)
    TS_DF .. +4     the drift's low-pass (controller.drift_filter; m/s^2, rad/s^2)
"""

from __future__ import annotations

import numpy as np

__all__ = ["TC_CHI", "TC_DELTA", "TC_ELL", "TC_GATE", "TC_OPT", "TC_RULE", "TC_S1", "TC_S2",
           "TC_TOL_U", "TC_TOL_V", "TG_A", "TG_B", "TG_CAP", "TG_DWELL", "TG_FILT",
           "TO_RAW", "TO_RESEND", "TRIGGER_CONSTANTS", "TRIGGER_STATE", "TR_EPS_V",
           "TR_ETA0", "TR_LAM", "TR_SIGMA", "TR_THETA", "TS_AGE", "TS_DF", "TS_EF", "TS_ETA",
           "TS_INT", "TS_RESEND", "TS_UF", "gate_rows", "option_rows"]

#: Rows of the constant array.
TC_DELTA, TC_ELL, TC_S1, TC_S2, TC_CHI, TC_TOL_U, TC_TOL_V, TC_RULE, TC_GATE, TC_OPT = range(10)
TRIGGER_CONSTANTS = 10
#: Entries of row TC_RULE.
TR_SIGMA, TR_LAM, TR_THETA, TR_ETA0, TR_EPS_V = range(5)
#: Entries of row TC_GATE.
TG_DWELL, TG_A, TG_B, TG_FILT, TG_CAP = range(5)
#: Entries of row TC_OPT.
TO_RAW, TO_RESEND = 0, 1
#: Slots of the state.
TS_INT, TS_ETA, TS_AGE, TS_RESEND, TS_UF, TS_EF, TS_DF = 0, 5, 6, 7, 8, 13, 18
TRIGGER_STATE = 23


def gate_rows(n: int, dwell_steps: float = 0.0, a: float = 0.0, b: float = 0.0,
              filt: float = 0.0, cap: float = 0.0) -> np.ndarray:
    """(n, 5) row :data:`TC_GATE` of every follower: the dwell (steps), the dynamic rule's
    ``a = exp(-lam h)`` (-) and ``b = (1 - a) / lam`` (s), the filter's gain (-), the
    mismatch cap (-, 0: off)."""
    gate = np.zeros((n, 5))
    gate[:, TG_DWELL], gate[:, TG_A], gate[:, TG_B], gate[:, TG_FILT] = dwell_steps, a, b, filt
    gate[:, TG_CAP] = cap
    return gate


def option_rows(n: int, raw: bool = False, resend_age: int = 0) -> np.ndarray:
    """(n, 5) row :data:`TC_OPT` of every follower: ``TO_RAW`` = 1 when the integral rule
    integrates the mismatch against the law's raw ``u_bar`` (``trigger.integral_reference:
    raw``), 0 (the default) against the input it sends; ``TO_RESEND`` the age (steps) at
    which an event whose wrench was lost is followed by a fresh one (0: never)."""
    opts = np.zeros((n, 5))
    opts[:, TO_RAW] = 1.0 if raw else 0.0
    opts[:, TO_RESEND] = float(resend_age)
    return opts
