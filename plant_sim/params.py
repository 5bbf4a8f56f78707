"""The model's parameters without its kernels: the DOF names, the pitch limit, the layout of
the packed parameter vector and :class:`AUVParams` (Eq. (10), Table A1).

A module of pure Python and numpy (no numba), so that a process that only reads a
configuration (the leader, the recorder, the command line) need not load the compiler;
:mod:`plant_sim.model` holds the kernels and hands these names on. It is listed in
:data:`plant_sim.jit.KERNEL_MODULES` because the kernels compile its constants in.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = [
    "DLIN",
    "DOF_NAMES",
    "DQUAD",
    "GRAVITY",
    "G_",
    "MINV",
    "MODEL_SIZE",
    "M_",
    "PSI",
    "R_",
    "THETA",
    "THETA_LIMIT",
    "AUVParams",
    "Q",
    "SingularAttitudeError",
    "U",
    "V",
    "W",
    "X",
    "Y",
    "Z",
]

#: Degree-of-freedom names, in column order.
DOF_NAMES: tuple[str, ...] = ("x", "y", "z", "theta", "psi")
X, Y, Z, THETA, PSI = range(5)
U, V, W, Q, R_ = range(5)

#: |theta| beyond which R(eta) is treated as singular (rad). R has 1/cos(theta) in its yaw row.
THETA_LIMIT: float = np.pi / 2 - 0.05

GRAVITY = 9.81  # m/s^2

#: Layout of :attr:`AUVParams.vector`: M diagonal (kg, kg m^2), its inverse, linear and
#: quadratic damping (positive), restoring coefficients (W - B, W - B, BG W) (N, N, N m).
M_, MINV, DLIN, DQUAD, G_ = 0, 5, 10, 15, 20
MODEL_SIZE = 23


class SingularAttitudeError(ValueError):
    """Raised when a pitch angle reaches the kinematic singularity theta = +-pi/2."""


@dataclass(frozen=True)
class AUVParams:
    """Rigid-body and hydrodynamic parameters, Table A1 (SI units).

    Added-mass and damping derivatives keep the paper's (negative) sign convention.
    ``N_rr`` is printed +300 in the paper; it is taken as -300 (dissipative) [choice,
    docs/equations.md]. Restoring data are not published: neutral buoyancy and ``BG = 0.02 m``
    [choice].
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
        (w q, v r, u r, u q, u w, u v): the added-mass Coriolis terms (docs/equations.md)."""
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

    @cached_property
    def vector(self) -> np.ndarray:
        """Everything the kernels need, packed (layout :data:`M_` ... :data:`G_`)."""
        v = np.zeros(MODEL_SIZE)
        v[M_:M_ + 5] = self.mass_diag
        v[MINV:MINV + 5] = self.inverse_mass
        v[DLIN:DLIN + 5] = self.linear_damping
        v[DQUAD:DQUAD + 5] = self.quadratic_damping
        v[G_:G_ + 3] = self.restoring_coefficients
        return v
