"""Observer estimate as a one-point ``JointTrajectory`` (earth frame):
positions = x_hat (m, rad), velocities = v_hat (m/s, rad/s), accelerations = drift
``v_hat_dot - u_eq`` (m/s^2, rad/s^2; what law (23) uses), effort = d_hat, the lumped
disturbance estimate (m/s^2, rad/s^2)."""

from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectory

from msgs_adapters.trajectory import decode_point, encode_point

__all__ = ["estimate_to_msg", "msg_to_estimate"]


def estimate_to_msg(step: int, dt_ns: int, x_hat: np.ndarray, v_hat: np.ndarray,
                    drift: np.ndarray, d_hat: np.ndarray, out: JointTrajectory | None = None
                    ) -> JointTrajectory:
    return encode_point(step, dt_ns, x_hat, v_hat, drift, d_hat, out=out)


def msg_to_estimate(msg: JointTrajectory, dt_ns: int
                    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    step, (x_hat, v_hat, drift, d_hat) = decode_point(msg, dt_ns, 4, "estimate")
    return step, x_hat, v_hat, drift, d_hat
