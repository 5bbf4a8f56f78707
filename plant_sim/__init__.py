"""5-DOF AUV plant: Table A1 model, Section 4 disturbance and fixed-step RK4.

Pure numpy, no ROS. Arrays are shaped ``(N, 5)``: one row per vehicle, columns in the
order of :data:`plant_sim.model.DOF_NAMES` (surge/x, sway/y, heave/z, pitch/theta, yaw/psi).
"""

from plant_sim.disturbance import paper_disturbance, zero_disturbance
from plant_sim.integrate import rk4_step
from plant_sim.model import (
    DOF_NAMES,
    THETA_LIMIT,
    AUVParams,
    SingularAttitudeError,
    body_acceleration,
    coriolis_times_velocity,
    damping_times_velocity,
    kinematics,
    kinematics_inverse,
    restoring,
)

__all__ = [
    "DOF_NAMES",
    "THETA_LIMIT",
    "AUVParams",
    "SingularAttitudeError",
    "body_acceleration",
    "coriolis_times_velocity",
    "damping_times_velocity",
    "kinematics",
    "kinematics_inverse",
    "paper_disturbance",
    "restoring",
    "rk4_step",
    "zero_disturbance",
]
