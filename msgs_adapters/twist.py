"""5-DOF rate and acceleration vectors in ``geometry_msgs/Twist`` / ``Accel`` fields.

A 5-vector ``[x, y, z, theta, psi]``-rate goes to ``linear.x/y/z`` (m/s or m/s^2) and
``angular.y/z`` (rad/s or rad/s^2); ``angular.x`` (roll) is 0 on output and ignored on input
(roll is not modelled). The angular slots hold the *Euler-angle* rates of the model's
coordinates (theta_dot, psi_dot), which are the angular velocity about the world z axis
(``psi_dot``) and about the yawed y axis (``theta_dot``), as in the paper's 5-DOF model.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from msgs_adapters.errors import BadMessageError

__all__ = ["read_vec5", "write_vec5"]


def write_vec5(out: Any, v: np.ndarray) -> None:
    """Fill a Twist/Accel (fields ``linear``, ``angular``) from a 5-vector."""
    lin, ang = out.linear, out.angular
    lin.x, lin.y, lin.z = float(v[0]), float(v[1]), float(v[2])
    ang.x, ang.y, ang.z = 0.0, float(v[3]), float(v[4])


def read_vec5(src: Any, kind: str, what: str, step: int | None = None) -> np.ndarray:
    """The 5-vector of a Twist/Accel; :class:`BadMessageError` if not finite."""
    lin, ang = src.linear, src.angular
    v = np.array([lin.x, lin.y, lin.z, ang.y, ang.z])
    if not (np.isfinite(v).all() and math.isfinite(ang.x)):
        raise BadMessageError(kind, f"{what} is not finite", step)
    return v
