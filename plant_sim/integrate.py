"""Fixed-step RK4 of the plant with the input held over the step (zero-order hold)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from plant_sim.model import AUVParams, derivatives

__all__ = ["InputLaw", "rk4_step"]

#: ``tau(eta) -> tau`` evaluated at each RK4 stage; lets a plant hold the earth-frame input
#: ``u_eq`` (re-rotated with attitude) instead of a fixed body wrench.
InputLaw = Callable[[np.ndarray], np.ndarray]


def rk4_step(
    p: AUVParams,
    t: float,
    eta: np.ndarray,
    sigma: np.ndarray,
    tau: np.ndarray | InputLaw,
    disturbance: Callable[[float], np.ndarray],
    dt: float,
    substeps: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance ``(eta, sigma)`` from ``t`` to ``t + dt`` with classical RK4.

    Parameters
    ----------
    p : model parameters (Table A1).
    t : start time (s).
    eta, sigma : pose and body velocity, shape ``(N, 5)``; not modified.
    tau : body wrench held over the step, shape ``(N, 5)`` (N, N m), or a callable giving
        the wrench from the pose at each stage.
    disturbance : ``psi_d(t)``, body frame, broadcast to every vehicle.
    dt : step (s); ``substeps`` RK4 sub-steps of ``dt / substeps`` each.
    """
    h = dt / substeps
    law = tau if callable(tau) else None
    for s in range(substeps):
        t0 = t + s * h
        d0 = disturbance(t0)
        dm = disturbance(t0 + 0.5 * h)
        d1 = disturbance(t0 + h)

        def f(e: np.ndarray, sg: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return derivatives(p, e, sg, law(e) if law is not None else tau, d)

        hh = 0.5 * h
        k1e, k1s = f(eta, sigma, d0)
        k2e, k2s = f(eta + hh * k1e, sigma + hh * k1s, dm)
        k3e, k3s = f(eta + hh * k2e, sigma + hh * k2s, dm)
        k4e, k4s = f(eta + h * k3e, sigma + h * k3s, d1)
        h6 = h / 6.0
        eta = eta + h6 * (k1e + 2.0 * (k2e + k3e) + k4e)
        sigma = sigma + h6 * (k1s + 2.0 * (k2s + k3s) + k4s)
    return eta, sigma
