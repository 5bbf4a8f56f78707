"""One entry point for every observer kernel, selected by an integer kind.

:func:`observer_output` evaluates the observer's rates at step k (Eq. (11) for RSDASO, the
baselines of Figs. 31-33 otherwise); :func:`observer_advance` takes the step to k+1 once the
applied input ``u_eq_k`` is known (explicit Euler, the paper's Algorithm A1 loop). The implicit
RSDASO (``OBS_RSDASO_IMPLICIT``) predicts in the advance and corrects its state in place in the
output. The engine's loop and the observer node call exactly these.
"""

from __future__ import annotations

import numpy as np

from auv_formation.observers.base import OBS_FDO, OBS_FTDO, OBS_RSDASO_IMPLICIT, OBS_RSDASO_TANH
from auv_formation.observers.levant import fdo_rates, ftdo_rates
from auv_formation.observers.rsdaso import rsdaso_implicit_correct, rsdaso_predict, rsdaso_rates
from plant_sim.jit import kernel

__all__ = ["advance_rows", "observer_advance", "observer_output", "output_rows"]


@kernel
def observer_output(kind: int, op: np.ndarray, xh: np.ndarray, vh: np.ndarray,
                    dh: np.ndarray, x: np.ndarray, xt: np.ndarray, xhd: np.ndarray,
                    drift: np.ndarray, dhd: np.ndarray) -> None:
    """The observer's rates for one vehicle at the measured pose ``x`` (all (5,)); the
    implicit RSDASO also corrects ``xh, vh, dh`` in place."""
    if kind == OBS_RSDASO_IMPLICIT:
        rsdaso_implicit_correct(op, xh, vh, dh, x, xt, xhd, drift, dhd)
    elif kind == OBS_FDO:
        fdo_rates(op, xh, vh, dh, x, xt, xhd, drift, dhd)
    elif kind == OBS_FTDO:
        ftdo_rates(op, xh, vh, dh, x, xt, xhd, drift, dhd)
    else:
        rsdaso_rates(op, kind == OBS_RSDASO_TANH, xh, vh, dh, x, xt, xhd, drift, dhd)


@kernel
def observer_advance(kind: int, op: np.ndarray, xh: np.ndarray, vh: np.ndarray,
                     dh: np.ndarray, x: np.ndarray, xt: np.ndarray, xhd: np.ndarray,
                     drift: np.ndarray, dhd: np.ndarray, u_eq: np.ndarray, dt: float) -> None:
    """State k -> k+1 in place: ``x_hat += dt x_hat_dot``, ``v_hat += dt (drift + u_eq)``,
    ``d_hat += dt d_hat_dot`` (explicit Euler at dt, s); the implicit RSDASO's prediction."""
    if kind == OBS_RSDASO_IMPLICIT:
        rsdaso_predict(xh, vh, dh, u_eq, dt)
        return
    for j in range(5):
        xh[j] = xh[j] + dt * xhd[j]
        vh[j] = vh[j] + dt * (drift[j] + u_eq[j])
        dh[j] = dh[j] + dt * dhd[j]


@kernel
def output_rows(kind: int, op: np.ndarray, xh: np.ndarray, vh: np.ndarray, dh: np.ndarray,
                x: np.ndarray, xt: np.ndarray, xhd: np.ndarray, drift: np.ndarray,
                dhd: np.ndarray) -> None:
    """:func:`observer_output` for every row of (M, 5) arrays."""
    for i in range(xh.shape[0]):
        observer_output(kind, op, xh[i], vh[i], dh[i], x[i], xt[i], xhd[i], drift[i], dhd[i])


@kernel
def advance_rows(kind: int, op: np.ndarray, xh: np.ndarray, vh: np.ndarray, dh: np.ndarray,
                 x: np.ndarray, xt: np.ndarray, xhd: np.ndarray, drift: np.ndarray,
                 dhd: np.ndarray, u_eq: np.ndarray, dt: float) -> None:
    """:func:`observer_advance` for every row of (M, 5) arrays (state arrays in place)."""
    for i in range(xh.shape[0]):
        observer_advance(kind, op, xh[i], vh[i], dh[i], x[i], xt[i], xhd[i], drift[i],
                         dhd[i], u_eq[i], dt)
