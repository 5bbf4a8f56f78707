"""Leader reference and observer estimate as a one-point
``trajectory_msgs/MultiDOFJointTrajectory`` (frame ``world_ned``).

Joint 0, ``<vehicle>/base_link_frd``: ``transforms[0]`` the 5-DOF pose (translation in m,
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
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from msgs_adapters.attitude import YawUnwrapper, quaternion_of
from msgs_adapters.errors import BadMessageError
from msgs_adapters.frames import WORLD_FRAME, body_frame
from msgs_adapters.odometry import eta_from
from msgs_adapters.raw import RawReader, RawWriter
from msgs_adapters.stamps import ns_to_step, stamp_ns, step_stamp
from msgs_adapters.twist import read_vec5, write_vec5
from msgs_adapters.vectors import floats

__all__ = [
    "attitude_joint",
    "disturbance_to_bytes",
    "disturbance_to_msg",
    "disturbance_writer",
    "estimate_to_msg",
    "msg_to_disturbance",
    "msg_to_estimate",
    "msg_to_reference",
    "multidof_to_bytes",
    "multidof_writer",
    "new_multidof",
    "raw_to_estimate",
    "raw_to_reference",
    "reference_to_msg",
]

Admit = Callable[[int], None]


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


def multidof_writer(vehicle: str) -> RawWriter:
    """A :class:`~msgs_adapters.raw.RawWriter` for ``vehicle``'s reference or estimate."""
    return RawWriter(new_multidof(vehicle))


def _put5(v: list[float], at: int, x: np.ndarray) -> None:
    f = floats(x)
    v[at:at + 6] = f[0], f[1], f[2], 0.0, f[3], f[4]


def multidof_to_bytes(step: int, dt_ns: int, pose: np.ndarray, rate: np.ndarray,
                      acc: np.ndarray, w: RawWriter) -> bytes:
    """The CDR payload :func:`reference_to_msg` / :func:`estimate_to_msg` would give."""
    v = w.values  # transforms 0-13, velocities 14-25, accelerations 26-37
    p, r, a = floats(pose), floats(rate), floats(acc)
    v[0:10] = (p[0], p[1], p[2], *quaternion_of(p[3], p[4]), 0.0, p[3], p[4])
    v[14:20] = r[0], r[1], r[2], 0.0, r[3], r[4]
    v[26:32] = a[0], a[1], a[2], 0.0, a[3], a[4]
    return w.pack(step * dt_ns)


def disturbance_writer() -> RawWriter:
    return RawWriter(disturbance_to_msg(0, 1, np.zeros(5)))


def disturbance_to_bytes(step: int, dt_ns: int, d_hat: np.ndarray, w: RawWriter) -> bytes:
    """The CDR payload :func:`disturbance_to_msg` would give."""
    _put5(w.values, 0, d_hat)
    return w.pack(step * dt_ns)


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
    rate = read_vec5(pt.velocities[0], kind, "velocity", step)
    acc = read_vec5(pt.accelerations[0], kind, "acceleration", step)
    ex = pt.transforms[1].translation if len(pt.transforms) > 1 else None
    eta = eta_from(kind, step, (tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w),
                   (ex.y, ex.z) if ex is not None else None, yaw, admit)
    return step, eta, rate, acc


def _vec5(v: tuple[float, ...], at: int, kind: str, what: str, step: int) -> np.ndarray:
    """The 5-vector of the twist at ``v[at:at + 6]`` (angular.x dropped), every one of the
    six values checked finite."""
    fin = math.isfinite
    a, b, c, d, e, f = v[at:at + 6]
    # a sum of finite floats is finite unless it overflows (then each value is looked at)
    if not fin(a + b + c + d + e + f) and not (fin(a) and fin(b) and fin(c) and fin(d)
                                               and fin(e) and fin(f)):
        raise BadMessageError(kind, f"{what} is not finite", step)
    return np.array([a, b, c, e, f])


def _decode_raw(data: bytes, dt_ns: int, kind: str, yaw: YawUnwrapper, reader: RawReader,
                admit: Admit | None) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    got = reader.read(data)
    if got is None:
        return _decode(deserialize_message(data, MultiDOFJointTrajectory), dt_ns, kind, yaw,
                       admit)
    ns, v = got  # two joints: transforms 0-13, velocities 14-25, accelerations 26-37
    step = ns_to_step(ns, dt_ns, kind)
    rate = _vec5(v, 14, kind, "velocity", step)
    acc = _vec5(v, 26, kind, "acceleration", step)
    return step, eta_from(kind, step, v[0:3], v[3:7], (v[8], v[9]), yaw, admit), rate, acc


def raw_to_reference(data: bytes, dt_ns: int, yaw: YawUnwrapper, reader: RawReader,
                     admit: Admit | None = None
                     ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`msg_to_reference` of a raw CDR payload (same checks and result)."""
    return _decode_raw(data, dt_ns, "reference", yaw, reader, admit)


def raw_to_estimate(data: bytes, dt_ns: int, yaw: YawUnwrapper, reader: RawReader,
                    admit: Admit | None = None
                    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`msg_to_estimate` of a raw CDR payload (same checks and result)."""
    return _decode_raw(data, dt_ns, "estimate", yaw, reader, admit)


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
