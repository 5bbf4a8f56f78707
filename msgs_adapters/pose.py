"""Measured pose and true state of a vehicle as a one-point ``trajectory_msgs/JointTrajectory``.

The 5-DOF pose ``[x, y, z, theta, psi]`` (earth frame ``world_ned``; m, rad) is carried exactly
in ``positions`` with ``joint_names = DOF``. The measured pose has *empty* ``velocities``:
velocity is never measured. The truth topic (evaluation only) also carries the earth-frame rate
``R(eta) sigma`` in ``velocities`` (m/s, rad/s).
"""

from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectory

from msgs_adapters.trajectory import decode_point, encode_point

__all__ = ["msg_to_pose", "msg_to_truth", "pose_to_msg", "truth_to_msg"]


def pose_to_msg(step: int, dt_ns: int, eta: np.ndarray,
                out: JointTrajectory | None = None) -> JointTrajectory:
    """Measured pose at step ``step`` (velocities left empty: unmeasured)."""
    return encode_point(step, dt_ns, eta, out=out)


def msg_to_pose(msg: JointTrajectory, dt_ns: int) -> tuple[int, np.ndarray]:
    """(step, eta) of a pose message; :class:`BadMessageError` if malformed or non-finite."""
    step, (eta,) = decode_point(msg, dt_ns, 1, "pose")
    return step, eta


def truth_to_msg(step: int, dt_ns: int, eta: np.ndarray, eta_dot: np.ndarray,
                 out: JointTrajectory | None = None) -> JointTrajectory:
    """True pose and earth-frame rate (evaluation only; controllers never read it)."""
    return encode_point(step, dt_ns, eta, eta_dot, out=out)


def msg_to_truth(msg: JointTrajectory, dt_ns: int) -> tuple[int, np.ndarray, np.ndarray]:
    """(step, eta, eta_dot) of a truth message."""
    step, (eta, eta_dot) = decode_point(msg, dt_ns, 2, "truth")
    return step, eta, eta_dot
