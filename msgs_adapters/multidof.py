"""Leader reference and observer estimate as a one-point
``trajectory_msgs/MultiDOFJointTrajectory`` (frame ``world_ned``).

Joint 0, ``<vehicle>/base_link_fsd``: ``transforms[0]`` the 5-DOF pose (translation in m,
rotation the quaternion of ``(theta, psi)``, roll 0), ``velocities[0]`` its earth-frame rate
and ``accelerations[0]`` a second 5-vector, both as in :mod:`msgs_adapters.twist` (linear in
m/s or m/s^2; angular.y/z the theta/psi rates in rad/s or rad/s^2).

Joint 1, ``<vehicle>/attitude_rpy``: the same attitude as exact, continuous Euler angles in
``transforms[1].translation = (roll 0, theta, psi)`` (rad), identity rotation, zero rate: a
quaternion round trip is not bit-exact and the controller needs the reference to the last bit
to equal the in-process engine. Decoders use joint 1 when present and consistent with the
quaternion (1e-9 rad); otherwise (any other publisher, one joint) the quaternion, with yaw
unwrapped continuously per stream.

* reference ``/leader/reference``: pose ``x0`` (m, rad), rate ``x0_dot``, acceleration
  ``x0_ddot``.
* estimate ``/<f>/estimate``: pose ``x_hat``, rate ``v_hat``, acceleration the drift
  ``v_hat_dot - u_eq`` (what law (23) uses). The lumped disturbance estimate ``d_hat`` goes on
  ``/<f>/disturbance`` (:func:`disturbance_to_msg`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from geometry_msgs.msg import AccelStamped, Transform, Twist
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from msgs_adapters.attitude import YawUnwrapper, angles_of, consistent, quaternion_of
from msgs_adapters.errors import BadMessageError
from msgs_adapters.frames import WORLD_FRAME, body_frame
from msgs_adapters.stamps import ns_to_step, stamp_ns, step_stamp
from msgs_adapters.twist import read_vec5, write_vec5

__all__ = ["attitude_joint", "disturbance_to_msg", "estimate_to_msg", "msg_to_disturbance",
           "msg_to_estimate", "msg_to_reference", "new_multidof", "reference_to_msg"]

Admit = Callable[[int], None]
#: how far from 1 a received quaternion's norm may be
NORM_TOL = 1e-6


def attitude_joint(vehicle: str) -> str:
    return f"{vehicle}/attitude_rpy"


def new_multidof(vehicle: str) -> MultiDOFJointTrajectory:
    """A reusable one-point, two-joint message for ``vehicle``."""
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = WORLD_FRAME
    msg.joint_names = [body_frame(vehicle), attitude_joint(vehicle)]
    pt = MultiDOFJointTrajectoryPoint()
    pt.transforms = [Transform(), Transform()]
    pt.velocities = [Twist(), Twist()]
    pt.accelerations = [Twist(), Twist()]
    msg.points = [pt]
    return msg


def _encode(vehicle: str, step: int, dt_ns: int, pose: np.ndarray, rate: np.ndarray,
            acc: np.ndarray, out: MultiDOFJointTrajectory | None) -> MultiDOFJointTrajectory:
    msg = out if out is not None else new_multidof(vehicle)
    step_stamp(step, dt_ns, msg.header.stamp)
    pt = msg.points[0]
    tf, exact = pt.transforms[0], pt.transforms[1].translation
    tr, q = tf.translation, tf.rotation
    tr.x, tr.y, tr.z = float(pose[0]), float(pose[1]), float(pose[2])
    q.x, q.y, q.z, q.w = quaternion_of(float(pose[3]), float(pose[4]))
    exact.x, exact.y, exact.z = 0.0, float(pose[3]), float(pose[4])
    write_vec5(pt.velocities[0], rate)
    write_vec5(pt.accelerations[0], acc)
    return msg


def _decode(msg: MultiDOFJointTrajectory, dt_ns: int, kind: str, yaw: YawUnwrapper,
            admit: Admit | None) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    step = ns_to_step(stamp_ns(msg.header.stamp), dt_ns, kind)
    if len(msg.points) != 1:
        raise BadMessageError(kind, f"expected 1 trajectory point, got {len(msg.points)}", step)
    pt = msg.points[0]
    if not pt.transforms or len(pt.velocities) < 1 or len(pt.accelerations) < 1:
        raise BadMessageError(kind, "joint 0 needs a transform, a velocity and an "
                              "acceleration", step)
    tr, q = pt.transforms[0].translation, pt.transforms[0].rotation
    vals = (tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in vals):
        raise BadMessageError(kind, "pose is not finite", step)
    n = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
    if abs(n - 1.0) > NORM_TOL:
        raise BadMessageError(kind, f"rotation is not a unit quaternion (norm^2 {n:.6g})", step)
    rate = read_vec5(pt.velocities[0], kind, "velocity", step)
    acc = read_vec5(pt.accelerations[0], kind, "acceleration", step)
    if admit is not None:
        try:
            admit(step)
        except BadMessageError as exc:
            raise BadMessageError(kind, exc.reason, step) from None
    theta_q, psi_w = angles_of(q.x, q.y, q.z, q.w)
    exact = pt.transforms[1].translation if len(pt.transforms) > 1 else None
    if exact is not None and consistent(theta_q, psi_w, exact.y, exact.z):
        theta, psi = exact.y, yaw.accept(exact.z)
    else:
        theta, psi = theta_q, yaw(psi_w)
    return step, np.array([tr.x, tr.y, tr.z, theta, psi]), rate, acc


def reference_to_msg(step: int, dt_ns: int, x0: np.ndarray, x0_dot: np.ndarray,
                     x0_ddot: np.ndarray, out: MultiDOFJointTrajectory | None = None,
                     vehicle: str = "leader") -> MultiDOFJointTrajectory:
    return _encode(vehicle, step, dt_ns, x0, x0_dot, x0_ddot, out)


def msg_to_reference(msg: MultiDOFJointTrajectory, dt_ns: int, yaw: YawUnwrapper,
                     admit: Admit | None = None
                     ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """(step, x0, x0_dot, x0_ddot); ``yaw`` and ``admit`` as in
    :func:`msgs_adapters.odometry.msg_to_pose`."""
    return _decode(msg, dt_ns, "reference", yaw, admit)


def estimate_to_msg(step: int, dt_ns: int, vehicle: str, x_hat: np.ndarray, v_hat: np.ndarray,
                    drift: np.ndarray, out: MultiDOFJointTrajectory | None = None
                    ) -> MultiDOFJointTrajectory:
    return _encode(vehicle, step, dt_ns, x_hat, v_hat, drift, out)


def msg_to_estimate(msg: MultiDOFJointTrajectory, dt_ns: int, yaw: YawUnwrapper,
                    admit: Admit | None = None
                    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """(step, x_hat, v_hat, drift)."""
    return _decode(msg, dt_ns, "estimate", yaw, admit)


def disturbance_to_msg(step: int, dt_ns: int, d_hat: np.ndarray,
                       out: AccelStamped | None = None) -> AccelStamped:
    """The observer's lumped disturbance estimate ``d_hat`` (m/s^2, rad/s^2; earth frame)."""
    msg = out if out is not None else AccelStamped()
    step_stamp(step, dt_ns, msg.header.stamp)
    msg.header.frame_id = WORLD_FRAME
    write_vec5(msg.accel, d_hat)
    return msg


def msg_to_disturbance(msg: AccelStamped, dt_ns: int) -> tuple[int, np.ndarray]:
    step = ns_to_step(stamp_ns(msg.header.stamp), dt_ns, "disturbance")
    return step, read_vec5(msg.accel, "disturbance", "accel", step)
