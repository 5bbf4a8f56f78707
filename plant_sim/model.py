"""The 5-DOF AUV model of Chen, Wang & Wang (2025), Eq. (10) and Table A1.

State per vehicle: pose ``eta = [x, y, z, theta, psi]`` (earth frame, NED, roll neglected) and
body velocity ``sigma = [u, v, w, q, r]``. Dynamics (spec §1)::

    eta_dot   = R(eta) sigma
    M sigma_dot = tau + psi_d(t) - C(sigma) sigma - D(sigma) sigma - g(eta)

Every function takes and returns arrays of shape ``(N, 5)`` (one row per vehicle) and never
mutates its arguments.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = [
    "DOF_NAMES",
    "THETA_LIMIT",
    "AUVParams",
    "SingularAttitudeError",
    "body_acceleration",
    "coriolis_times_velocity",
    "damping_times_velocity",
    "derivatives",
    "kinematics",
    "kinematics_inverse",
    "restoring",
]

#: Degree-of-freedom names, in column order.
DOF_NAMES: tuple[str, ...] = ("x", "y", "z", "theta", "psi")
X, Y, Z, THETA, PSI = range(5)
U, V, W, Q, R_ = range(5)

#: |theta| beyond which R(eta) is treated as singular (rad). R has 1/cos(theta) in its yaw row.
THETA_LIMIT: float = np.pi / 2 - 0.05

GRAVITY = 9.81  # m/s^2


class SingularAttitudeError(ValueError):
    """Raised when a pitch angle reaches the kinematic singularity theta = +-pi/2."""


@dataclass(frozen=True)
class AUVParams:
    """Rigid-body and hydrodynamic parameters, Table A1 (SI units).

    Added-mass and damping derivatives keep the paper's (negative) sign convention.
    ``N_rr`` is printed +300 in the paper; it is taken as -300 (dissipative), spec §1 [choice].
    Restoring data are not published: neutral buoyancy and ``BG = 0.02 m`` [choice].
    """

    m: float = 390.0  # kg
    I_y: float = 305.67  # kg m^2
    I_z: float = 305.67  # kg m^2
    X_udot: float = -49.12  # kg
    Y_vdot: float = -311.52  # kg
    Z_wdot: float = -311.52  # kg
    M_qdot: float = -87.63  # kg m^2
    N_rdot: float = -87.63  # kg m^2
    X_u: float = -20.0  # kg/s
    Y_v: float = -200.0  # kg/s
    Z_w: float = -200.0  # kg/s
    M_q: float = -200.0  # kg m^2/s
    N_r: float = -100.0  # kg m^2/s
    X_uu: float = -30.0  # kg/m
    Y_vv: float = -300.0  # kg/m
    Z_ww: float = -300.0  # kg/m
    M_qq: float = -300.0  # kg m^2
    N_rr: float = -300.0  # kg m^2  [choice: sign]
    buoyancy_ratio: float = 1.0  # B/W (-), neutral buoyancy [choice]
    BG: float = 0.02  # m, z_G - z_B [choice]

    @cached_property
    def mass_diag(self) -> np.ndarray:
        """Diagonal of M = diag(m - X_udot, m - Y_vdot, m - Z_wdot, I_y - M_qdot, I_z - N_rdot)."""
        return np.array(
            [
                self.m - self.X_udot,
                self.m - self.Y_vdot,
                self.m - self.Z_wdot,
                self.I_y - self.M_qdot,
                self.I_z - self.N_rdot,
            ]
        )

    @cached_property
    def linear_damping(self) -> np.ndarray:
        """Linear damping coefficients of D(sigma) (positive)."""
        return -np.array([self.X_u, self.Y_v, self.Z_w, self.M_q, self.N_r])

    @cached_property
    def quadratic_damping(self) -> np.ndarray:
        """Quadratic damping coefficients of D(sigma) (positive)."""
        return -np.array([self.X_uu, self.Y_vv, self.Z_ww, self.M_qq, self.N_rr])

    @property
    def weight(self) -> float:
        """W = m g (N)."""
        return self.m * GRAVITY

    @cached_property
    def inverse_mass(self) -> np.ndarray:
        """Diagonal of M^-1 (1/kg, 1/(kg m^2)), computed once."""
        return 1.0 / self.mass_diag

    @cached_property
    def coriolis_matrix(self) -> np.ndarray:
        """``K`` (6, 5) with ``C(sigma) sigma = products(sigma) @ K``, products =
        (w q, v r, u r, u q, u w, u v): the added-mass Coriolis terms of spec §1."""
        m11, m22, m33 = self.mass_diag[:3]
        K = np.zeros((6, 5))
        K[0, 0], K[1, 0] = m33, -m22  # X: m33 w q - m22 v r
        K[2, 1] = m11  # Y: m11 u r
        K[3, 2] = -m11  # Z: -m11 u q
        K[4, 3] = m11 - m33  # M: (m11 - m33) u w
        K[5, 4] = m22 - m11  # N: (m22 - m11) u v
        return K

    @cached_property
    def restoring_coefficients(self) -> tuple[float, float, float]:
        """(W - B, W - B, BG W) of g(eta) (N, N, N m)."""
        W = self.weight
        WmB = W * (1.0 - self.buoyancy_ratio)
        return WmB, WmB, self.BG * W


def check_attitude(eta: np.ndarray) -> None:
    """Raise :class:`SingularAttitudeError` if any |theta| >= THETA_LIMIT."""
    theta = eta[..., THETA]
    bad = ~(np.abs(theta) < THETA_LIMIT)  # NaN counts as bad
    if bad.any():
        idx = int(np.flatnonzero(bad.ravel())[0])
        raise SingularAttitudeError(
            f"pitch theta = {theta.ravel()[idx]:.6g} rad of vehicle {idx} is within "
            f"{np.pi / 2 - THETA_LIMIT:.3g} rad of +-pi/2, where R(eta) is singular"
        )


def _attitude(eta: np.ndarray) -> tuple[np.ndarray, ...]:
    """(cos theta, sin theta, cos psi, sin psi), one cos and one sin call."""
    angles = eta[..., THETA:]
    c, s = np.cos(angles), np.sin(angles)
    return c[..., 0], s[..., 0], c[..., 1], s[..., 1]


def _rotate(ct: np.ndarray, st: np.ndarray, cp: np.ndarray, sp: np.ndarray,
            sigma: np.ndarray) -> np.ndarray:
    """``R(eta) sigma`` given the attitude's trigonometry: a pitch rotation of the linear
    velocity, then a yaw rotation; ``theta_dot = q``, ``psi_dot = r / cos(theta)``."""
    u, v, w = sigma[..., U], sigma[..., V], sigma[..., W]
    a = ct * u + st * w  # surge after the pitch rotation
    out = np.empty(np.broadcast_shapes((*ct.shape, 5), sigma.shape))
    out[..., X] = cp * a - sp * v
    out[..., Y] = sp * a + cp * v
    out[..., Z] = ct * w - st * u
    out[..., THETA] = sigma[..., Q]
    out[..., PSI] = sigma[..., R_] / ct
    return out


def kinematics(eta: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Earth-frame rate ``eta_dot = R(eta) sigma`` (Eq. (10), spec §1)."""
    return _rotate(*_attitude(eta), sigma)


def kinematics_inverse(eta: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """Body vector ``R(eta)^-1 rate``. The linear block of R is a rotation (inverse = transpose)."""
    th, ps = eta[..., THETA], eta[..., PSI]
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
    a, b, c = rate[..., X], rate[..., Y], rate[..., Z]
    out = np.empty(np.broadcast_shapes(eta.shape, rate.shape))
    out[..., U] = cp * ct * a + sp * ct * b - st * c
    out[..., V] = -sp * a + cp * b
    out[..., W] = cp * st * a + sp * st * b + ct * c
    out[..., Q] = rate[..., THETA]
    out[..., R_] = ct * rate[..., PSI]
    return out


_PAIR_A = np.array([2, 1, 0, 0, 0, 0])  # w, v, u, u, u, u
_PAIR_B = np.array([3, 4, 4, 3, 2, 1])  # q, r, r, q, w, v


def coriolis_times_velocity(p: AUVParams, sigma: np.ndarray) -> np.ndarray:
    """``C(sigma) sigma`` with the added-mass Coriolis terms of spec §1, as the velocity
    products (w q, v r, u r, u q, u w, u v) times :attr:`AUVParams.coriolis_matrix`."""
    return (sigma[..., _PAIR_A] * sigma[..., _PAIR_B]) @ p.coriolis_matrix


def damping_times_velocity(p: AUVParams, sigma: np.ndarray) -> np.ndarray:
    """``D(sigma) sigma`` with D = diag(d_lin + d_quad |sigma|) (spec §1)."""
    return (p.linear_damping + p.quadratic_damping * np.abs(sigma)) * sigma


def _net_force(p: AUVParams, ct: np.ndarray, st: np.ndarray, sigma: np.ndarray,
               tau: np.ndarray, disturbance: np.ndarray) -> np.ndarray:
    """``tau + psi_d - C sigma - D sigma - g`` (N, N m), g from the pitch's trigonometry."""
    rhs = (tau + disturbance - coriolis_times_velocity(p, sigma)
           - damping_times_velocity(p, sigma))
    gx, gz, gm = p.restoring_coefficients
    if gx != 0.0:
        rhs[..., X] -= gx * st
        rhs[..., Z] += gz * ct
    rhs[..., THETA] -= gm * st
    return rhs


def restoring(p: AUVParams, eta: np.ndarray) -> np.ndarray:
    """Restoring forces ``g(eta) = [(W-B) s_th, 0, -(W-B) c_th, BG W s_th, 0]`` (spec §1)."""
    gx, gz, gm = p.restoring_coefficients
    th = eta[..., THETA]
    st, ct = np.sin(th), np.cos(th)
    out = np.zeros(eta.shape)
    out[..., X] = gx * st
    out[..., Z] = -gz * ct
    out[..., THETA] = gm * st
    return out


def derivatives(
    p: AUVParams,
    eta: np.ndarray,
    sigma: np.ndarray,
    tau: np.ndarray,
    disturbance: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``(eta_dot, sigma_dot)`` of Eq. (10), the attitude's trigonometry computed once (the
    plant calls this four times a step): :func:`kinematics` and :func:`body_acceleration`."""
    ct, st, cp, sp = _attitude(eta)
    return _rotate(ct, st, cp, sp, sigma), \
        _net_force(p, ct, st, sigma, tau, disturbance) * p.inverse_mass


def body_acceleration(
    p: AUVParams,
    eta: np.ndarray,
    sigma: np.ndarray,
    tau: np.ndarray,
    disturbance: np.ndarray,
) -> np.ndarray:
    """``sigma_dot = M^-1 (tau + psi_d - C sigma - D sigma - g)`` (Eq. (10))."""
    th = eta[..., THETA]
    return _net_force(p, np.cos(th), np.sin(th), sigma, tau, disturbance) * p.inverse_mass
