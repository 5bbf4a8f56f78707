"""The controller's side of one step: law (23), trigger (20)-(22), and the held input.

What travels on the wire (spec §5 [choice]): in ``wrench`` transport a trigger sends the body
wrench ``tau_k = M R(eta_k)^-1 u_eq`` and the plant holds it; the input the vehicle receives
between events, ``R(eta) M^-1 tau_k``, drifts with attitude, and the trigger and the observer
use that *applied* value. In ``channels`` transport each fired channel sends its ``u_eq,j``
and the plant holds ``u_eq`` itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auv_formation.controller import ControlOutput, nominal_control
from auv_formation.scenario import Scenario
from auv_formation.triggers import TriggerDecision, decide
from plant_sim.model import kinematics, kinematics_inverse

__all__ = ["ControlStep", "HoldState", "applied_input", "control_step", "initial_hold",
           "wrench_from_input"]


@dataclass(frozen=True)
class HoldState:
    """What the controller side remembers between steps, each ``(N, 5)``.

    tau: body wrench last sent (N, N m); u_eq: earth-frame input last sent (m/s^2, rad/s^2);
    v_d_prev: previous virtual velocity (for the backward-difference option); step: next k.
    """

    tau: np.ndarray
    u_eq: np.ndarray
    v_d_prev: np.ndarray | None
    step: int


@dataclass(frozen=True)
class ControlStep:
    """Result of :func:`control_step` at step k."""

    control: ControlOutput
    decision: TriggerDecision
    applied: np.ndarray  # (N, 5) input applied from t_k on (what the observer integrates)

    @property
    def u_eq(self) -> np.ndarray:
        """The applied input (alias of :attr:`applied`, the name the records use)."""
        return self.applied
    tau: np.ndarray  # (N, 5) body wrench held from t_k on
    send: np.ndarray  # (N,) bool: a wrench message at this step (any channel fired)
    state: HoldState


def initial_hold(n: int) -> HoldState:
    """Nothing sent yet: ``u_eq = 0`` (Algorithm A1, line 1)."""
    return HoldState(tau=np.zeros((n, 5)), u_eq=np.zeros((n, 5)), v_d_prev=None, step=0)


def applied_input(sc: Scenario, hold: HoldState, eta: np.ndarray) -> np.ndarray:
    """The equivalent input the vehicle receives at pose ``eta``: ``R(eta) M^-1 tau`` (wrench
    transport) or ``u_eq`` (channels transport)."""
    if sc.transport == "wrench":
        return kinematics(eta, hold.tau / sc.params.mass_diag)
    return hold.u_eq


def wrench_from_input(sc: Scenario, eta: np.ndarray, u_eq: np.ndarray) -> np.ndarray:
    """Body wrench ``tau = M R(eta)^-1 u_eq`` (N, N m)."""
    return sc.params.mass_diag * kinematics_inverse(eta, u_eq)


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
    """One control decision at step ``hold.step`` for every row of ``sc``.

    ``x`` is the measured pose (N, 5); ``x0``, ``x0_dot``, ``x0_ddot`` the leader reference
    (5,) or (N, 5); ``v_hat`` and ``drift`` (= v_hat_dot - u_eq) the observer's estimate at
    this step (N, 5).
    """
    backward_dt = sc.dt if sc.config.controller.vd_dot == "backward" else None
    ctl = nominal_control(x, x0, x0_dot, x0_ddot, sc.offsets, v_hat, drift,
                          sc.gains, hold.v_d_prev, backward_dt)
    held = applied_input(sc, hold, x)
    dec = decide(held, ctl.u_bar, ctl.e2, sc.trigger, first=hold.step == 0)
    send = dec.fired.any(axis=1)
    if sc.transport == "wrench":
        if send.all():
            tau = wrench_from_input(sc, x, dec.held)
        elif send.any():
            tau = np.where(send[:, None], wrench_from_input(sc, x, dec.held), hold.tau)
        else:
            tau = hold.tau
        u_eq = dec.held
    else:
        u_eq = dec.held
        tau = wrench_from_input(sc, x, u_eq)
    return ControlStep(
        control=ctl, decision=dec, applied=dec.held, tau=tau, send=send,
        state=HoldState(tau=tau, u_eq=u_eq, v_d_prev=ctl.v_d, step=hold.step + 1),
    )
