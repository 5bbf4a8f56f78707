"""Leader reference ``(x0, x0_dot, x0_ddot)`` as a one-point ``JointTrajectory``:
positions (m, rad), velocities (m/s, rad/s), accelerations (m/s^2, rad/s^2), earth frame."""

from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectory

from msgs_adapters.trajectory import decode_point, encode_point

__all__ = ["msg_to_reference", "reference_to_msg"]


def reference_to_msg(step: int, dt_ns: int, x0: np.ndarray, x0_dot: np.ndarray,
                     x0_ddot: np.ndarray, out: JointTrajectory | None = None
                     ) -> JointTrajectory:
    return encode_point(step, dt_ns, x0, x0_dot, x0_ddot, out=out)


def msg_to_reference(msg: JointTrajectory, dt_ns: int
                     ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    step, (x0, x0_dot, x0_ddot) = decode_point(msg, dt_ns, 3, "reference")
    return step, x0, x0_dot, x0_ddot
