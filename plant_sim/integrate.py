"""Fixed-step RK4 of the plant with the input held over the step (zero-order hold).

The held input is either the body wrench ``tau`` (N, N m) or, with ``earth_input``, the
earth-frame equivalent input ``u_eq`` (m/s^2, rad/s^2), turned into the wrench
``M R(eta)^-1 u_eq`` at each RK4 stage's pose (the ``channels`` transport: the plant holds
u_eq itself). The disturbance enters through the sines and cosines of its frequencies at the
stage times (:func:`stage_trig`), computed once per step for every vehicle.
"""

from __future__ import annotations

import numpy as np

from plant_sim.disturbance import Disturbance, disturbance_from_trig, trig_at
from plant_sim.jit import inline_kernel, kernel, swapped
from plant_sim.model import M_, AUVParams, attitude, derivatives_into, rotate_inverse

__all__ = ["RK4_WORK", "rk4_row", "rk4_row_body", "rk4_step", "stage_trig"]

#: Rows of the work array :func:`rk4_row` needs.
RK4_WORK = 15
_K1E, _K1S, _K2E, _K2S, _K3E, _K3S, _K4E, _K4S, _E, _S, _D0, _DM, _D1, _TAU, _SCR = range(15)


@kernel
def stage_trig(freqs: np.ndarray, t: float, dt: float, substeps: int, out: np.ndarray) -> None:
    """Sines and cosines of the disturbance frequencies at the stage times of a step from t:
    ``out[s, 0|1|2]`` at ``t0, t0 + h/2, t0 + h`` with ``t0 = t + s h``, ``h = dt / substeps``."""
    h = dt / substeps
    for s in range(substeps):
        t0 = t + s * h
        trig_at(freqs, t0, out[s, 0])
        trig_at(freqs, t0 + 0.5 * h, out[s, 1])
        trig_at(freqs, t0 + h, out[s, 2])


@inline_kernel
def _stage(mv: np.ndarray, eta: np.ndarray, sigma: np.ndarray, held: np.ndarray,
           earth_input: bool, dist: np.ndarray, w: np.ndarray, eta_dot: np.ndarray,
           sigma_dot: np.ndarray) -> None:
    """One RK4 stage: the wrench at this pose, then Eq. (10)."""
    if earth_input:
        ct, st, cp, sp = attitude(eta)
        rotate_inverse(ct, st, cp, sp, held, w[_TAU])
        for j in range(5):
            w[_TAU, j] *= mv[M_ + j]
        derivatives_into(mv, eta, sigma, w[_TAU], dist, w[_SCR], eta_dot, sigma_dot)
    else:
        derivatives_into(mv, eta, sigma, held, dist, w[_SCR], eta_dot, sigma_dot)


@inline_kernel
def _body_stage(mv: np.ndarray, eta: np.ndarray, sigma: np.ndarray, held: np.ndarray,
                earth_input: bool, dist: np.ndarray, w: np.ndarray, eta_dot: np.ndarray,
                sigma_dot: np.ndarray) -> None:
    """:func:`_stage` when ``earth_input`` is False (the held input is the body wrench)."""
    derivatives_into(mv, eta, sigma, held, dist, w[_SCR], eta_dot, sigma_dot)


@inline_kernel
def rk4_row(mv: np.ndarray, eta: np.ndarray, sigma: np.ndarray, held: np.ndarray,
            earth_input: bool, trig: np.ndarray, const: np.ndarray, a_sin: np.ndarray,
            a_cos: np.ndarray, dt: float, substeps: int, w: np.ndarray) -> None:
    """Advance one vehicle's ``eta`` and ``sigma`` (5,) in place by ``dt`` (s) with classical
    RK4 in ``substeps`` sub-steps, holding ``held`` (body wrench, or ``u_eq`` with
    ``earth_input``). ``trig`` is :func:`stage_trig` of the step; ``const``, ``a_sin``,
    ``a_cos`` the vehicle's disturbance coefficients; ``w`` a (RK4_WORK, 5) work array."""
    h = dt / substeps
    hh = 0.5 * h
    h6 = h / 6.0
    for s in range(substeps):
        disturbance_from_trig(const, a_sin, a_cos, trig[s, 0], w[_D0])
        disturbance_from_trig(const, a_sin, a_cos, trig[s, 1], w[_DM])
        disturbance_from_trig(const, a_sin, a_cos, trig[s, 2], w[_D1])
        _stage(mv, eta, sigma, held, earth_input, w[_D0], w, w[_K1E], w[_K1S])
        for j in range(5):
            w[_E, j] = eta[j] + hh * w[_K1E, j]
            w[_S, j] = sigma[j] + hh * w[_K1S, j]
        _stage(mv, w[_E], w[_S], held, earth_input, w[_DM], w, w[_K2E], w[_K2S])
        for j in range(5):
            w[_E, j] = eta[j] + hh * w[_K2E, j]
            w[_S, j] = sigma[j] + hh * w[_K2S, j]
        _stage(mv, w[_E], w[_S], held, earth_input, w[_DM], w, w[_K3E], w[_K3S])
        for j in range(5):
            w[_E, j] = eta[j] + h * w[_K3E, j]
            w[_S, j] = sigma[j] + h * w[_K3S, j]
        _stage(mv, w[_E], w[_S], held, earth_input, w[_D1], w, w[_K4E], w[_K4S])
        for j in range(5):
            eta[j] = eta[j] + h6 * (w[_K1E, j] + 2.0 * (w[_K2E, j] + w[_K3E, j]) + w[_K4E, j])
            sigma[j] = sigma[j] + h6 * (w[_K1S, j] + 2.0 * (w[_K2S, j] + w[_K3S, j])
                                        + w[_K4S, j])


@kernel
def _rk4_rows(mv: np.ndarray, eta: np.ndarray, sigma: np.ndarray, held: np.ndarray,
              earth_input: bool, trig: np.ndarray, const: np.ndarray, a_sin: np.ndarray,
              a_cos: np.ndarray, dt: float, substeps: int) -> None:
    w = np.empty((RK4_WORK, 5))
    for i in range(eta.shape[0]):
        rk4_row(mv, eta[i], sigma[i], held[i], earth_input, trig, const, a_sin, a_cos, dt,
                substeps, w)


def rk4_step(
    p: AUVParams,
    t: float,
    eta: np.ndarray,
    sigma: np.ndarray,
    tau: np.ndarray,
    disturbance: Disturbance,
    dt: float,
    substeps: int = 1,
    earth_input: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance ``(eta, sigma)`` from ``t`` to ``t + dt`` with classical RK4.

    Parameters
    ----------
    p : model parameters (Table A1).
    t : start time (s).
    eta, sigma : pose and body velocity, shape ``(N, 5)``; not modified.
    tau : body wrench held over the step, ``(N, 5)`` or ``(5,)`` (N, N m); with
        ``earth_input`` the earth-frame input ``u_eq`` (m/s^2, rad/s^2), re-rotated with the
        pose at each stage.
    disturbance : ``psi_d(t)``, body frame, the same for every vehicle.
    dt : step (s); ``substeps`` RK4 sub-steps of ``dt / substeps`` each.
    """
    if callable(tau) and not isinstance(tau, np.ndarray):
        raise TypeError("rk4_step holds an array: a body wrench, or u_eq with earth_input=True")
    e = np.array(eta, dtype=float, ndmin=2)
    s = np.array(sigma, dtype=float, ndmin=2)
    held = np.ascontiguousarray(np.broadcast_to(np.asarray(tau, dtype=float), e.shape))
    d = disturbance
    trig = np.empty((substeps, 3, d.freqs.shape[0], 2))
    stage_trig(d.freqs, float(t), float(dt), int(substeps), trig)
    _rk4_rows(p.vector, e, s, held, bool(earth_input), trig, d.const, d.a_sin, d.a_cos,
              float(dt), int(substeps))
    return e.reshape(np.shape(eta)), s.reshape(np.shape(sigma))


#: :func:`rk4_row` for a held body wrench only (``earth_input`` False: the ``wrench``
#: transport, with or without thrusters): the same operations on that path, with four
#: inlined copies of Eq. (10) instead of eight (the earth-frame input's are not compiled).
rk4_row_body = swapped(rk4_row, "rk4_row_body", _stage=_body_stage)
