"""The 5-DOF AUV model of Chen, Wang & Wang (2025), Eq. (10) and Table A1.

State per vehicle: pose ``eta = [x, y, z, theta, psi]`` (earth frame, NED, roll neglected) and
body velocity ``sigma = [u, v, w, q, r]``. Dynamics::

    eta_dot   = R(eta) sigma
    M sigma_dot = tau + psi_d(t) - C(sigma) sigma - D(sigma) sigma - g(eta)

The kernels (numba, :mod:`plant_sim.jit`) work on one vehicle: 5-vectors and the packed
parameter vector of :attr:`AUVParams.vector` (layout :data:`M_`, :data:`MINV`, :data:`DLIN`,
:data:`DQUAD`, :data:`G_`), writing into output arrays. The array functions below them
(:func:`kinematics`, :func:`body_acceleration`, ...) take and return arrays of shape ``(..., 5)``
(one row per vehicle) and never mutate their arguments; they run the same kernels row by row.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from plant_sim.jit import inline_kernel, kernel
from plant_sim.params import (  # noqa: F401  (the kernels below and callers use them)
    DLIN,
    DOF_NAMES,
    DQUAD,
    G_,
    GRAVITY,
    M_,
    MINV,
    MODEL_SIZE,
    PSI,
    R_,
    THETA,
    THETA_LIMIT,
    AUVParams,
    Q,
    SingularAttitudeError,
    U,
    V,
    W,
    X,
    Y,
    Z,
)

__all__ = [
    "DOF_NAMES",
    "MODEL_SIZE",
    "THETA_LIMIT",
    "AUVParams",
    "SingularAttitudeError",
    "body_acceleration",
    "coriolis_times_velocity",
    "damping_times_velocity",
    "derivatives",
    "kinematics",
    "kinematics_inverse",
    "pose_problem",
    "restoring",
]


def pose_problem(eta: np.ndarray, who: str) -> str | None:
    """Why the pose ``eta`` (5,) (m, rad) of ``who`` stops a run, said as what it is, or None
    when it is usable: not finite (the state diverged); a pitch in the 0.05 rad band before
    +-pi/2 (near the singularity of R(eta)); or a pitch beyond +-pi/2, which no step reaches
    from inside the band without diverging (said modulo 2 pi too beyond +-pi, so a reader
    sees the number the state holds and the angle it stands for)."""
    bad = [f"{c} = {v!r}" for c, v in zip(DOF_NAMES, np.asarray(eta, dtype=float).tolist(),
                                         strict=True) if not math.isfinite(v)]
    if bad:
        return f"the state of {who} diverged: its pose is not finite ({', '.join(bad)})"
    theta = float(eta[THETA])
    if abs(theta) < THETA_LIMIT:
        return None
    if abs(theta) <= np.pi / 2:
        return (f"pitch theta = {theta:.6g} rad of {who} is within "
                f"{np.pi / 2 - THETA_LIMIT:.3g} rad of +-pi/2, where R(eta) is singular")
    wrapped = math.remainder(theta, 2.0 * math.pi)
    turns = f" ({wrapped:.6g} rad modulo 2 pi)" if abs(theta) > math.pi else ""
    return (f"the state of {who} diverged: its pitch went from inside +-{THETA_LIMIT:.4g} rad "
            f"to theta = {theta:.6g} rad{turns} in one step, past the singularity of R(eta) "
            "at +-pi/2")


def check_attitude(eta: np.ndarray, names: Sequence[str] | None = None) -> None:
    """Raise :class:`SingularAttitudeError` if a pose of ``eta`` (..., 5) is not finite or its
    |theta| >= THETA_LIMIT, saying which (:func:`pose_problem`; a pose that is not finite is
    named first). ``names``: the vehicles' names (default ``vehicle i``)."""
    rows = np.asarray(eta, dtype=float).reshape(-1, 5)
    who = [f"vehicle {i}" if names is None else f"follower {names[i]}"
           for i in range(rows.shape[0])]
    problems = [(not np.isfinite(r).all(), pose_problem(r, w))
                for r, w in zip(rows, who, strict=True)]
    found = [p for nonfinite, p in problems if nonfinite] + [p for _, p in problems if p]
    if found:
        raise SingularAttitudeError(found[0])


# ----------------------------------------------------------------------------- kernels


@inline_kernel
def attitude(eta: np.ndarray) -> tuple[float, float, float, float]:
    """(cos theta, sin theta, cos psi, sin psi) of a pose."""
    return np.cos(eta[THETA]), np.sin(eta[THETA]), np.cos(eta[PSI]), np.sin(eta[PSI])


@inline_kernel
def rotate(ct: float, st: float, cp: float, sp: float, sigma: np.ndarray,
           out: np.ndarray) -> None:
    """``out = R(eta) sigma`` (Eq. (10)) from the attitude's trigonometry: a pitch rotation of
    the linear velocity, then a yaw rotation; ``theta_dot = q``, ``psi_dot = r / cos(theta)``."""
    u, v, w = sigma[U], sigma[V], sigma[W]
    a = ct * u + st * w  # surge after the pitch rotation
    out[X] = cp * a - sp * v
    out[Y] = sp * a + cp * v
    out[Z] = ct * w - st * u
    out[THETA] = sigma[Q]
    out[PSI] = sigma[R_] / ct


@inline_kernel
def rotate_inverse(ct: float, st: float, cp: float, sp: float, rate: np.ndarray,
                   out: np.ndarray) -> None:
    """``out = R(eta)^-1 rate``: the linear block of R is a rotation (inverse = transpose)."""
    a, b, c = rate[X], rate[Y], rate[Z]
    out[U] = cp * ct * a + sp * ct * b - st * c
    out[V] = -sp * a + cp * b
    out[W] = cp * st * a + sp * st * b + ct * c
    out[Q] = rate[THETA]
    out[R_] = ct * rate[PSI]


@inline_kernel
def coriolis(mv: np.ndarray, sigma: np.ndarray, out: np.ndarray) -> None:
    """``out = C(sigma) sigma``, the added-mass Coriolis terms (docs/equations.md, Eq. (10))::

        [m33 w q - m22 v r,  m11 u r,  -m11 u q,  (m11 - m33) u w,  (m22 - m11) u v]
    """
    m11, m22, m33 = mv[M_], mv[M_ + 1], mv[M_ + 2]
    u, v, w, q, r = sigma[U], sigma[V], sigma[W], sigma[Q], sigma[R_]
    out[X] = m33 * (w * q) - m22 * (v * r)
    out[Y] = m11 * (u * r)
    out[Z] = -m11 * (u * q)
    out[THETA] = (m11 - m33) * (u * w)
    out[PSI] = (m22 - m11) * (u * v)


@inline_kernel
def net_force(mv: np.ndarray, ct: float, st: float, sigma: np.ndarray, tau: np.ndarray,
              dist: np.ndarray, scratch: np.ndarray, out: np.ndarray) -> None:
    """``out = tau + psi_d - C(sigma) sigma - D(sigma) sigma - g(eta)`` (N, N m), Eq. (10),
    with ``D = diag(d_lin + d_quad |sigma|)`` and
    ``g = [(W-B) s_th, 0, -(W-B) c_th, BG W s_th, 0]``."""
    coriolis(mv, sigma, scratch)
    for j in range(5):
        damp = (mv[DLIN + j] + mv[DQUAD + j] * np.abs(sigma[j])) * sigma[j]
        out[j] = tau[j] + dist[j] - scratch[j] - damp
    gx, gz, gm = mv[G_], mv[G_ + 1], mv[G_ + 2]
    if gx != 0.0:
        out[X] -= gx * st
        out[Z] += gz * ct
    out[THETA] -= gm * st


@inline_kernel
def derivatives_into(mv: np.ndarray, eta: np.ndarray, sigma: np.ndarray, tau: np.ndarray,
                     dist: np.ndarray, scratch: np.ndarray, eta_dot: np.ndarray,
                     sigma_dot: np.ndarray) -> None:
    """``eta_dot = R(eta) sigma`` and ``sigma_dot = M^-1 (tau + psi_d - C sigma - D sigma - g)``
    (Eq. (10)), the attitude's trigonometry computed once."""
    ct, st, cp, sp = attitude(eta)
    rotate(ct, st, cp, sp, sigma, eta_dot)
    net_force(mv, ct, st, sigma, tau, dist, scratch, sigma_dot)
    for j in range(5):
        sigma_dot[j] *= mv[MINV + j]


@inline_kernel
def singular(eta: np.ndarray) -> bool:
    """True when |theta| >= THETA_LIMIT or the pose is not finite (R(eta) unusable)."""
    for j in range(5):
        if not np.isfinite(eta[j]):
            return True
    return not (np.abs(eta[THETA]) < THETA_LIMIT)


# ----------------------------------------------------------------------------- rows


@kernel
def _kinematics_rows(eta: np.ndarray, sigma: np.ndarray, inverse: bool, out: np.ndarray) -> None:
    for i in range(eta.shape[0]):
        ct, st, cp, sp = attitude(eta[i])
        if inverse:
            rotate_inverse(ct, st, cp, sp, sigma[i], out[i])
        else:
            rotate(ct, st, cp, sp, sigma[i], out[i])


@kernel
def _forces_rows(mv: np.ndarray, eta: np.ndarray, sigma: np.ndarray, tau: np.ndarray,
                 dist: np.ndarray, what: int, out: np.ndarray, out2: np.ndarray) -> None:
    scratch = np.empty(5)
    for i in range(sigma.shape[0]):
        if what == 0:  # C(sigma) sigma
            coriolis(mv, sigma[i], out[i])
        elif what == 1:  # D(sigma) sigma
            for j in range(5):
                out[i, j] = (mv[DLIN + j] + mv[DQUAD + j] * np.abs(sigma[i, j])) * sigma[i, j]
        elif what == 2:  # g(eta)
            st, ct = np.sin(eta[i, THETA]), np.cos(eta[i, THETA])
            out[i, X] = mv[G_] * st
            out[i, Y] = 0.0
            out[i, Z] = -mv[G_ + 1] * ct
            out[i, THETA] = mv[G_ + 2] * st
            out[i, PSI] = 0.0
        else:  # derivatives
            derivatives_into(mv, eta[i], sigma[i], tau[i], dist[i], scratch, out[i], out2[i])


def _rows(*arrays: np.ndarray) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast to a common shape (..., 5); return it and C-contiguous (M, 5) copies."""
    b = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in arrays])
    shape = b[0].shape
    return shape, [np.array(x.reshape(-1, 5), order="C") for x in b]


def kinematics(eta: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Earth-frame rate ``eta_dot = R(eta) sigma`` (Eq. (10))."""
    shape, (e, s) = _rows(eta, sigma)
    out = np.empty(e.shape)
    _kinematics_rows(e, s, False, out)
    return out.reshape(shape)


def kinematics_inverse(eta: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """Body vector ``R(eta)^-1 rate``. The linear block of R is a rotation (inverse = transpose)."""
    shape, (e, r) = _rows(eta, rate)
    out = np.empty(e.shape)
    _kinematics_rows(e, r, True, out)
    return out.reshape(shape)


def _forces(p: AUVParams, what: int, eta: np.ndarray, sigma: np.ndarray,
            tau: np.ndarray | None = None, dist: np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
    zero = np.zeros(5)
    shape, (e, s, t, d) = _rows(eta, sigma, zero if tau is None else tau,
                                zero if dist is None else dist)
    out, out2 = np.empty(e.shape), np.empty(e.shape)
    _forces_rows(p.vector, e, s, t, d, what, out, out2)
    return out.reshape(shape), out2.reshape(shape)


def coriolis_times_velocity(p: AUVParams, sigma: np.ndarray) -> np.ndarray:
    """``C(sigma) sigma`` with the added-mass Coriolis terms (Eq. (10), docs/equations.md)."""
    return _forces(p, 0, np.zeros(5), sigma)[0]


def damping_times_velocity(p: AUVParams, sigma: np.ndarray) -> np.ndarray:
    """``D(sigma) sigma`` with D = diag(d_lin + d_quad |sigma|) (Eq. (10))."""
    return _forces(p, 1, np.zeros(5), sigma)[0]


def restoring(p: AUVParams, eta: np.ndarray) -> np.ndarray:
    """Restoring forces ``g(eta) = [(W-B) s_th, 0, -(W-B) c_th, BG W s_th, 0]`` (Eq. (10))."""
    return _forces(p, 2, eta, np.zeros(5))[0]


def derivatives(
    p: AUVParams,
    eta: np.ndarray,
    sigma: np.ndarray,
    tau: np.ndarray,
    disturbance: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``(eta_dot, sigma_dot)`` of Eq. (10) (kernel :func:`derivatives_into`)."""
    return _forces(p, 3, eta, sigma, tau, disturbance)


def body_acceleration(
    p: AUVParams,
    eta: np.ndarray,
    sigma: np.ndarray,
    tau: np.ndarray,
    disturbance: np.ndarray,
) -> np.ndarray:
    """``sigma_dot = M^-1 (tau + psi_d - C sigma - D sigma - g)`` (Eq. (10))."""
    return derivatives(p, eta, sigma, tau, disturbance)[1]
