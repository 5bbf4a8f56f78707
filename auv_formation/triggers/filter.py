"""The trigger's input filter (``trigger.filter = tau_f`` s; docs/choices.md, "Pose noise").

Every rule sees the law's ``u_bar`` (23) and ``e2`` (18) through a first-order low-pass and
sends the filtered ``u_bar``; the law's own outputs are never filtered. With
``g = 1 - exp(-h / tau_f)`` (:func:`filter_gain`, row ``TC_GATE`` entry ``TG_FILT``)::

    y_0 = u_0,    y_k = y_k-1 + g (u_k - y_k-1)

the exact discretisation of ``tau_f y' = u - y`` for ``u`` held over the step h. ``g = 0``
(the default): no filter, the rules see the law's numbers bit for bit.
"""

from __future__ import annotations

import numpy as np

from auv_formation.triggers.layout import TC_GATE, TG_FILT, TRIGGER_STATE, TS_DF, TS_EF, TS_UF
from plant_sim.jit import inline_kernel, kernel

__all__ = ["drift_filter_row", "filter_gain", "filter_inputs", "filter_row"]


def filter_gain(tau_f: float, dt: float) -> float:
    """``1 - exp(-h / tau_f)``: the exact step of ``tau_f y' = u - y`` for ``u`` held over
    ``h = dt`` (s); 0 when ``tau_f = 0`` (no filter)."""
    return float(-np.expm1(-dt / tau_f)) if tau_f > 0.0 else 0.0


@inline_kernel
def filter_row(tc: np.ndarray, tstate: np.ndarray, first: bool, u_bar: np.ndarray,
               e2: np.ndarray, u_f: np.ndarray, e2_f: np.ndarray) -> None:
    """The filter of one follower (module docstring) for ``u = u_bar`` (23) and ``u = e2``
    (18), ``g = tc[TC_GATE, TG_FILT]``; the state is the follower's trigger state
    (:data:`~auv_formation.triggers.layout.TS_UF`, ``TS_EF``). ``g = 0``: no filter,
    ``u_f = u_bar``, ``e2_f = e2`` (the same numbers, bit for bit)."""
    g = tc[TC_GATE, TG_FILT]
    for j in range(5):
        if g > 0.0:
            if first:
                tstate[TS_UF + j] = u_bar[j]
                tstate[TS_EF + j] = e2[j]
            else:
                tstate[TS_UF + j] = tstate[TS_UF + j] + g * (u_bar[j] - tstate[TS_UF + j])
                tstate[TS_EF + j] = tstate[TS_EF + j] + g * (e2[j] - tstate[TS_EF + j])
            u_f[j] = tstate[TS_UF + j]
            e2_f[j] = tstate[TS_EF + j]
        else:
            u_f[j] = u_bar[j]
            e2_f[j] = e2[j]


@inline_kernel
def drift_filter_row(g: float, tstate: np.ndarray, first: bool, drift: np.ndarray,
                     out: np.ndarray) -> None:
    """The drift law (23) uses, for one follower (``controller.drift_filter = tau_d``,
    ``g = 1 - exp(-h / tau_d)``; docs/choices.md): the same low-pass as :func:`filter_row`
    applied to the observer's drift ``d_hat + mu2 sig^a2(x~) + eps2 sig^b2(x~)`` (Eq. (11)),
    whose innovation terms carry the pose noise, state in
    :data:`~auv_formation.triggers.layout.TS_DF`. ``g = 0``: ``out = drift`` bit for bit
    (the paper's law); the observer itself always integrates its own, unfiltered drift."""
    for j in range(5):
        if g > 0.0:
            if first:
                tstate[TS_DF + j] = drift[j]
            else:
                tstate[TS_DF + j] = tstate[TS_DF + j] + g * (drift[j] - tstate[TS_DF + j])
            out[j] = tstate[TS_DF + j]
        else:
            out[j] = drift[j]


@kernel
def _filter_rows(tc: np.ndarray, tstate: np.ndarray, first: bool, u_bar: np.ndarray,
                 e2: np.ndarray, u_f: np.ndarray, e2_f: np.ndarray) -> None:
    for i in range(u_bar.shape[0]):
        filter_row(tc[i], tstate[i], first, u_bar[i], e2[i], u_f[i], e2_f[i])


def filter_inputs(tc: np.ndarray, tstate: np.ndarray, first: bool, u_bar: np.ndarray,
                  e2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`filter_row` for every row (tests and analysis): ``tc`` (N, TRIGGER_CONSTANTS,
    5), ``tstate`` (N, TRIGGER_STATE) updated in place, ``u_bar`` and ``e2`` (N, 5); returns
    the filtered ``(u_bar, e2)``."""
    n = u_bar.shape[0]
    if tstate.shape != (n, TRIGGER_STATE):
        raise ValueError(f"tstate must be ({n}, {TRIGGER_STATE})")
    u_f, e2_f = np.empty((n, 5)), np.empty((n, 5))
    _filter_rows(np.ascontiguousarray(tc, dtype=float), tstate, bool(first),
                 np.ascontiguousarray(u_bar, dtype=float), np.ascontiguousarray(e2, dtype=float),
                 u_f, e2_f)
    return u_f, e2_f
