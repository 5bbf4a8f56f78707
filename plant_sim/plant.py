"""The plant simulator's state and step: every vehicle, with the inputs it holds.

Shared by the in-process engine and the ROS plant node. The plant holds either the body
wrench (``wrench`` transport) or the earth-frame input ``u_eq`` (``channels`` transport: the
wrench is re-rotated with attitude at each RK4 stage), zero-order hold between messages.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from plant_sim.integrate import rk4_step
from plant_sim.link import Link
from plant_sim.model import AUVParams, check_attitude, kinematics_inverse

__all__ = ["Plant"]


class Plant:
    """N vehicles' pose ``eta`` and body velocity ``sigma`` (each ``(N, 5)``) at step ``k``."""

    def __init__(
        self,
        params: AUVParams,
        eta0: np.ndarray,
        sigma0: np.ndarray,
        disturbance: Callable[[float], np.ndarray],
        dt: float,
        substeps: int = 1,
        transport: str = "wrench",
        link: Link | None = None,
    ) -> None:
        check_attitude(eta0)
        self.params = params
        self.eta = np.array(eta0, dtype=float)
        self.sigma = np.array(sigma0, dtype=float)
        self.disturbance = disturbance
        self.dt = dt
        self.substeps = substeps
        self.transport = transport
        self.link = link if link is not None else Link()
        self.k = 0
        n = self.eta.shape[0]
        self.tau = np.zeros((n, 5))  # N, N m (wrench transport)
        self.u_eq = np.zeros((n, 5))  # m/s^2, rad/s^2 (channels transport)
        self.delivered = np.zeros(n, dtype=np.int64)  # messages applied (after the link)

    @property
    def t(self) -> float:
        return self.k * self.dt

    def offer_wrench(self, row: int, tau: np.ndarray) -> None:
        """A wrench message for vehicle ``row`` sent at the current step (through the link)."""
        if self.link.ideal:  # delivered now, i.e. before this step's integration
            self.tau[row] = tau
            self.delivered[row] += 1
            return
        self.link.offer(self.k, ("w", row, np.asarray(tau, dtype=float)))

    def offer_channel(self, row: int, channel: int, value: float) -> None:
        """One channel's new ``u_eq,j`` for vehicle ``row`` (channels transport)."""
        if self.link.ideal:
            self.u_eq[row, channel] = value
            self.delivered[row] += 1
            return
        self.link.offer(self.k, ("c", row, channel, float(value)))

    def offer_wrenches(self, rows: np.ndarray, tau: np.ndarray) -> None:
        """Wrench messages of the vehicles where ``rows`` (N,) is True, ``tau`` (N, 5).
        With an ideal link this is one vectorised assignment."""
        if self.link.ideal:
            self.tau[rows] = tau[rows]
            self.delivered += rows
            return
        for i in np.flatnonzero(rows):
            self.offer_wrench(int(i), tau[i])

    def offer_channels(self, fired: np.ndarray, u_eq: np.ndarray) -> None:
        """One message per fired channel (``fired`` (N, 5)) carrying ``u_eq`` (N, 5)."""
        if self.link.ideal:
            self.u_eq[fired] = u_eq[fired]
            self.delivered += fired.sum(axis=1)
            return
        for i, j in zip(*np.nonzero(fired), strict=True):
            self.offer_channel(int(i), int(j), u_eq[i, j])

    def _apply_due(self) -> None:
        if self.link.ideal:
            return
        for msg in self.link.deliver(self.k):
            if msg[0] == "w":
                _, row, tau = msg
                self.tau[row] = tau
            else:
                _, row, ch, val = msg
                self.u_eq[row, ch] = val
            self.delivered[msg[1]] += 1

    def step(self) -> None:
        """Integrate from t_k to t_{k+1} with the held inputs (RK4, zero-order hold)."""
        self._apply_due()
        if self.transport == "wrench":
            u: np.ndarray | Callable[[np.ndarray], np.ndarray] = self.tau
        else:
            mass, held = self.params.mass_diag, self.u_eq.copy()

            def u(eta: np.ndarray) -> np.ndarray:
                return mass * kinematics_inverse(eta, held)

        self.eta, self.sigma = rk4_step(self.params, self.t, self.eta, self.sigma, u,
                                        self.disturbance, self.dt, self.substeps)
        self.k += 1
        check_attitude(self.eta)
