"""One follower's observer and controller, step by step: what the ROS nodes call.

A node handles one follower and one step at a time, so the cost that matters is the call,
not the arithmetic. :class:`ObserverStepper` and :class:`ControllerStepper` hold the
follower's state and every work array preallocated and call the per-vehicle kernels directly
(:func:`~auv_formation.observers.dispatch.observer_output`,
:func:`~auv_formation.event_controller.control_row`): one compiled call per step and role, the
same kernels the engine's loop calls, so a lockstep ROS run equals the engine.
"""

from __future__ import annotations

import numpy as np

from auv_formation.controller import L_E1, L_E2, L_UBAR, L_VD, O_HOLD
from auv_formation.event_controller import (
    H_TAU,
    HOLD_ROWS,
    WK_OBS,
    WK_VARPI,
    WORK_ROWS,
    control_row_for,
    kernel_kind,
)
from auv_formation.observers.dispatch import observer_advance, observer_output
from auv_formation.observers.kinds import OBS_RSDASO_IMPLICIT, P_STEP
from auv_formation.scenario import Scenario
from auv_formation.triggers import TRIGGER_STATE
from auv_formation.triggers.layout import TC_OPT, TO_RESEND
from auv_formation.triggers.message import resend_after
from plant_sim.link import wrench_lost

__all__ = ["ControllerStepper", "ObserverStepper"]


class ObserverStepper:
    """The observer of follower ``row`` of ``sc``: :meth:`output` at step k, then
    :meth:`advance` with the input applied from t_k over the step length the caller gives."""

    def __init__(self, sc: Scenario) -> None:
        obs = sc.observer
        # a copy: an implicit observer's step h is the length of its last advance (free-running
        # nodes advance over a gap of several steps)
        self.kind, self.params = int(obs.kind), obs.vector.copy()
        self.x_hat, self.v_hat, self.d_hat = np.zeros(5), np.zeros(5), np.zeros(5)
        self.x = np.zeros(5)
        self.x_tilde, self.x_hat_dot = np.zeros(5), np.zeros(5)
        self.drift, self.d_hat_dot = np.zeros(5), np.zeros(5)
        self.started = False

    def output(self, x: np.ndarray) -> None:
        """Estimate and rates at the measured pose ``x`` (m, rad); the first call starts the
        observer at x_hat = x, v_hat = d_hat = 0. Results in the attributes."""
        self.x[:] = x
        if not self.started:
            self.x_hat[:], self.v_hat[:], self.d_hat[:] = self.x, 0.0, 0.0
            self.started = True
        observer_output(self.kind, self.params, self.x_hat, self.v_hat, self.d_hat, self.x,
                        self.x_tilde, self.x_hat_dot, self.drift, self.d_hat_dot)

    def advance(self, u_eq: np.ndarray, h: float) -> None:
        """One Euler step of length ``h`` (s; dt, or g dt over a gap of g steps) with the
        applied input ``u_eq`` (m/s^2, rad/s^2), Eq. (11)."""
        if self.kind == OBS_RSDASO_IMPLICIT:
            self.params[P_STEP] = h
        observer_advance(self.kind, self.params, self.x_hat, self.v_hat, self.d_hat, self.x,
                         self.x_tilde, self.x_hat_dot, self.drift, self.d_hat_dot,
                         np.ascontiguousarray(u_eq, dtype=float), h)


class ControllerStepper:
    """Law (23) and the trigger of the single follower of ``sc`` (a ``Scenario.rows`` view).
    After :meth:`step`: ``applied`` (the input from t_k, what the observer integrates),
    ``tau`` (the body wrench held), ``fired``, and the law's signals."""

    def __init__(self, sc: Scenario, kind: str | None = None) -> None:
        assert sc.n == 1, "a stepper runs one follower"
        self.sc = sc
        self.offset = np.ascontiguousarray(sc.offsets[0])
        self.gains = np.ascontiguousarray(sc.gains.stacked[0])
        self.options = sc.law_options
        self.mode = int(sc.trigger.codes(1)[0])
        self.tc = np.ascontiguousarray(sc.trigger.stacked[0])
        self.mass = sc.params.mass_diag
        self.wrench = sc.transport == "wrench"
        self.dt = float(sc.dt)
        self.hold = np.zeros((HOLD_ROWS + sc.config.controller.link_delay_steps, 5))
        self.tstate = np.zeros(TRIGGER_STATE)
        self.lout = np.zeros((6, 5))
        self.bad = np.zeros((2, 5), dtype=np.bool_)
        self.work = np.zeros((WORK_ROWS, 5))
        self.flags = np.zeros((2, 5), dtype=np.bool_)
        self._x = np.zeros(5)
        self._in = np.zeros((5, 5))  # x0, x0_dot, x0_ddot, v_hat, drift
        #: the packed thruster layout and governor (no rows: unlimited input)
        self.act = np.ascontiguousarray(sc.thruster_rows()[0])
        # the twin of this follower's kind, as the loop chooses its own (lockstep.loop_for):
        # without thrusters it compiles neither the allocation nor the governor, and only the
        # trigger family of its mode. ``kind`` (a kind that covers this follower's: the
        # compile stage of a batch of both families) overrides it.
        self.kind = kernel_kind(self.wrench, self.act.shape[0] > 0, (self.mode,),
                                bool(self.options[O_HOLD] > 0.0)) if kind is None else kind
        self._row = control_row_for(self.kind)
        # the kernel's arguments before and after k: the same arrays every step (filled in
        # place), so a step builds no views and looks up no attributes
        self._rows = tuple(self._in)  # x0, x0_dot, x0_ddot, v_hat, drift
        r = self._rows
        self._head = (self._x, r[0], r[1], r[2], self.offset, r[3], r[4], self.gains,
                      self.options, self.mode, self.tc, self.tstate, self.mass, self.wrench)
        self._tail = (self.dt, self.hold, self.lout, self.bad, self.work, self.flags, self.act)
        # the rows the properties below return: views made once (the arrays are never
        # replaced, only filled)
        self._views = {"applied": self.work[WK_OBS], "varpi": self.work[WK_VARPI],
                       "tau": self.hold[H_TAU], "fired": self.flags[0],
                       "e1": self.lout[L_E1], "e2": self.lout[L_E2], "v_d": self.lout[L_VD],
                       "u_bar": self.lout[L_UBAR]}
        v = self._views
        #: the acknowledgement's six vectors, in its order (msgs_adapters.ack: u_eq, u_bar,
        #: e1, e2, v_d, varpi): the same views, filled in place every step
        self.ack_vectors = (v["applied"], v["u_bar"], v["e1"], v["e2"], v["v_d"], v["varpi"])
        #: transport.resend: the link's loss draw of this row (drop probability, seed, row),
        #: read as the plant's receipt that never comes; None when off
        tr = sc.config.transport
        self._lost = ((float(tr.drop_probability), int(sc.link_seeds[0]), int(sc.row_ids[0]))
                      if self.wrench and self.tc[TC_OPT, TO_RESEND] > 0.0 else None)

    def step(self, k: int, x: np.ndarray, x0: np.ndarray, x0_dot: np.ndarray,
             x0_ddot: np.ndarray, v_hat: np.ndarray, drift: np.ndarray) -> bool:
        """The decision at step k; True when a message goes out (any channel fired)."""
        self._x[:] = x
        r = self._rows
        r[0][:], r[1][:], r[2][:], r[3][:], r[4][:] = x0, x0_dot, x0_ddot, v_hat, drift
        send = bool(self._row(*self._head, k, *self._tail))
        if send and self._lost is not None:  # as the engine's loop does after the link
            drop_p, seed, row_id = self._lost
            resend_after(self.tc, self.tstate, bool(wrench_lost(drop_p, seed, row_id, k)))
        return send

    @property
    def applied(self) -> np.ndarray:
        """The input the observer integrates from t_k (the one after the decision, or with
        the delay model the wrench sent d steps ago at this attitude)."""
        return self._views["applied"]  # self.work[WK_OBS]

    @property
    def varpi(self) -> np.ndarray:
        return self._views["varpi"]  # self.work[WK_VARPI]

    @property
    def tau(self) -> np.ndarray:
        return self._views["tau"]  # self.hold[H_TAU]

    @property
    def thrust(self) -> np.ndarray | None:
        """The thruster commands of the last wrench sent (N), or None without thrusters."""
        from plant_sim.thrusters import A_FCMD, A_INFO, I_N

        if self.act.shape[0] == 0:
            return None
        return self.act[A_FCMD, :int(self.act[A_INFO, I_N])]

    @property
    def fired(self) -> np.ndarray:
        return self._views["fired"]  # self.flags[0]

    @property
    def e1(self) -> np.ndarray:
        return self._views["e1"]  # self.lout[L_E1]

    @property
    def e2(self) -> np.ndarray:
        return self._views["e2"]  # self.lout[L_E2]

    @property
    def v_d(self) -> np.ndarray:
        return self._views["v_d"]  # self.lout[L_VD]

    @property
    def u_bar(self) -> np.ndarray:
        return self._views["u_bar"]  # self.lout[L_UBAR]

    @property
    def violated(self) -> bool:
        return bool(self.bad.any())
