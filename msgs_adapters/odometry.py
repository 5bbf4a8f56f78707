"""Measured pose and true state of a vehicle as ``nav_msgs/Odometry`` (REP-105).

``header.frame_id = world_ned`` (earth, north-east-down), ``child_frame_id =
<vehicle>/base_link_frd`` (body, forward-starboard-down). ``pose.pose``: position (m) and the
attitude quaternion of ``(theta, psi)`` with roll 0 (:mod:`msgs_adapters.attitude`).

* **Measured pose** (``/<f>/pose``): velocity is never measured, so the twist block is marked
  unknown: ``twist.twist = 0`` and every diagonal entry of ``twist.covariance`` is ``-1``.
  ``pose.covariance`` is 0 (a noise-free simulated measurement). Because a quaternion round
  trip is not bit-exact, the plant also carries the exact continuous angles in two
  off-diagonal entries of that unused twist covariance: ``twist.covariance[4] = theta`` and
  ``[5] = psi`` (rad; row 0, columns rotY/rotZ). A decoder uses them only when the twist is
  marked unknown and they agree with the quaternion to 1e-9 rad; any other publisher (a real
  vehicle, a simulator) is read from its quaternion, yaw unwrapped continuously.
* **True state** (``/<f>/truth``, evaluation only): the same pose, and in ``twist.twist`` the
  body velocity ``sigma = [u, v, w, q, r]`` in the child (body) frame as REP-105 says:
  ``linear = (u, v, w)`` (m/s), ``angular = (p = 0, q, r)`` (rad/s); covariances 0.
* **``ros.frames: enu``** (REP-103): ``header.frame_id = world`` (east-north-up),
  ``child_frame_id = <vehicle>/base_link`` (forward-left-up); position ``(y, x, -z)``, the
  quaternion ``ENU_FROM_NED * q * FLU_FROM_FRD``, the body velocity ``(u, -v, -w)``,
  ``(0, -q, -r)`` (:mod:`msgs_adapters.frames`). The carried exact angles stay the model's
  (theta, psi) (NED/FRD), checked against the quaternion converted back. A decoder told the
  convention converts back to NED/FRD and refuses a message whose ``header.frame_id`` is the
  other convention's earth frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message

from msgs_adapters.attitude import YawUnwrapper, angles_of, consistent, quaternion_of
from msgs_adapters.errors import BadMessageError
from msgs_adapters.frames import (
    WORLD_ENU_FRAME,
    WORLD_FRAME,
    Frames,
    body_frame_of,
    enu_flu_to_ned_frd_quaternion,
    enu_to_ned_position,
    flu_to_frd_vector,
    frd_to_flu_vector,
    ned_frd_to_enu_flu_quaternion,
    ned_to_enu_position,
    world_frame_of,
    wrong_frame,
)
from msgs_adapters.raw import RawReader, RawWriter
from msgs_adapters.stamps import ns_to_step, stamp_ns, step_stamp
from msgs_adapters.vectors import floats

__all__ = ["EXACT_SLOTS", "POSE_FIELDS", "eta_from", "msg_to_pose", "msg_to_truth",
           "new_odometry", "pose_reader", "pose_to_bytes", "pose_to_msg", "pose_writer",
           "raw_to_pose", "truth_to_bytes", "truth_to_msg", "truth_writer"]

#: indices of ``twist.covariance`` carrying the exact theta, psi in a measured pose
EXACT_SLOTS = (4, 5)
_UNKNOWN = np.zeros(36)
_UNKNOWN[::7] = -1.0
#: how far from 1 a received quaternion's norm may be
NORM_TOL = 1e-6

Admit = Callable[[int], None]


def new_odometry(vehicle: str, measured: bool, frames: Frames = "ned") -> Odometry:
    """A reusable message for ``vehicle`` (``measured``: twist marked unknown) in the frames
    of ``frames``."""
    msg = Odometry()
    msg.header.frame_id = world_frame_of(frames)
    msg.child_frame_id = body_frame_of(vehicle, frames)
    if measured:
        msg.twist.covariance = _UNKNOWN.copy()
    return msg


def _pose_slots(eta: np.ndarray | list[float], frames: Frames) -> tuple[float, ...]:
    """(x, y, z, qx, qy, qz, qw) of the pose ``eta`` (m, rad; NED/FRD; or its
    :func:`~msgs_adapters.vectors.floats`) in ``frames``."""
    e = eta if type(eta) is list else floats(eta)
    pos = (e[0], e[1], e[2])
    q = quaternion_of(e[3], e[4])
    if frames == "enu":
        pos, q = ned_to_enu_position(pos), ned_frd_to_enu_flu_quaternion(q)
    return (*pos, *q)


def _twist_slots(sigma: np.ndarray, frames: Frames) -> tuple[float, ...]:
    """(vx, vy, vz, wx, wy, wz) of the body velocity ``sigma`` (m/s, rad/s; FRD) in
    ``frames``."""
    s = floats(sigma)
    lin = (s[0], s[1], s[2])
    ang = (0.0, s[3], s[4])
    if frames == "enu":
        lin, ang = frd_to_flu_vector(lin), frd_to_flu_vector(ang)
    return (*lin, *ang)


def _write_pose(msg: Odometry, step: int, dt_ns: int, eta: np.ndarray,
                frames: Frames = "ned") -> None:
    step_stamp(step, dt_ns, msg.header.stamp)
    p = msg.pose.pose
    pos, q = p.position, p.orientation
    pos.x, pos.y, pos.z, q.x, q.y, q.z, q.w = _pose_slots(eta, frames)


def pose_to_msg(step: int, dt_ns: int, vehicle: str, eta: np.ndarray,
                out: Odometry | None = None, frames: Frames = "ned") -> Odometry:
    """Measured pose ``eta`` (m, rad) at step ``step``; twist unknown, exact angles carried."""
    msg = out if out is not None else new_odometry(vehicle, measured=True, frames=frames)
    _write_pose(msg, step, dt_ns, eta, frames)
    cov = msg.twist.covariance
    cov[EXACT_SLOTS[0]], cov[EXACT_SLOTS[1]] = float(eta[3]), float(eta[4])
    return msg


def truth_to_msg(step: int, dt_ns: int, vehicle: str, eta: np.ndarray, sigma: np.ndarray,
                 out: Odometry | None = None, frames: Frames = "ned") -> Odometry:
    """True pose (m, rad) and body velocity ``sigma`` (m/s, rad/s) at step ``step``."""
    msg = out if out is not None else new_odometry(vehicle, measured=False, frames=frames)
    _write_pose(msg, step, dt_ns, eta, frames)
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = _twist_slots(sigma, frames)
    return msg


def eta_from(kind: str, step: int, pos: tuple[float, float, float],
             q: tuple[float, float, float, float], exact: tuple[float, float] | None,
             yaw: YawUnwrapper, admit: Admit | None) -> np.ndarray:
    """The checked 5-DOF pose of a decoded message (shared by every pose-carrying decoder,
    object or raw): finite, a unit quaternion, the stamp admitted, then the attitude: the
    carried exact angles when given and consistent with the quaternion, else the
    quaternion's, yaw unwrapped on ``yaw`` (updated only here, after every check)."""
    fin = math.isfinite
    # a sum of finite floats is finite unless it overflows (then each value is looked at)
    if not fin(pos[0] + pos[1] + pos[2] + q[0] + q[1] + q[2] + q[3]) and not (
            fin(pos[0]) and fin(pos[1]) and fin(pos[2]) and fin(q[0]) and fin(q[1])
            and fin(q[2]) and fin(q[3])):
        raise BadMessageError(kind, "pose is not finite", step)
    n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    if abs(n - 1.0) > NORM_TOL:
        raise BadMessageError(kind, f"orientation is not a unit quaternion (norm^2 {n:.6g})",
                              step)
    if admit is not None:
        try:
            admit(step)
        except BadMessageError as exc:
            raise BadMessageError(kind, exc.reason, step) from None
    theta_q, psi_w = angles_of(*q)
    if exact is not None and consistent(theta_q, psi_w, exact[0], exact[1]):
        theta, psi = exact[0], yaw.accept(exact[1])
    else:
        theta, psi = theta_q, yaw(psi_w)
    return np.array([pos[0], pos[1], pos[2], theta, psi])


def pose_writer(vehicle: str, frames: Frames = "ned") -> RawWriter:
    """A :class:`~msgs_adapters.raw.RawWriter` for ``vehicle``'s measured pose."""
    return RawWriter(new_odometry(vehicle, measured=True, frames=frames))


def truth_writer(vehicle: str, frames: Frames = "ned") -> RawWriter:
    return RawWriter(new_odometry(vehicle, measured=False, frames=frames))


def pose_to_bytes(step: int, dt_ns: int, eta: np.ndarray, w: RawWriter,
                  frames: Frames = "ned") -> bytes:
    """The CDR payload :func:`pose_to_msg` would give (``w`` from :func:`pose_writer` with
    the same ``frames``)."""
    v, e = w.values, floats(eta)
    v[0:7] = _pose_slots(e, frames)
    v[53], v[54] = e[3], e[4]  # twist.covariance[4], [5]: the exact angles, float(eta[i])
    return w.pack(step * dt_ns)


def truth_to_bytes(step: int, dt_ns: int, eta: np.ndarray, sigma: np.ndarray,
                   w: RawWriter, frames: Frames = "ned") -> bytes:
    """The CDR payload :func:`truth_to_msg` would give (``w`` from :func:`truth_writer`)."""
    v = w.values
    v[0:7] = _pose_slots(eta, frames)
    v[43:49] = _twist_slots(sigma, frames)
    return w.pack(step * dt_ns)


def _to_model(kind: str, step: int, frame_id: str, pos: tuple[float, ...],
              q: tuple[float, ...], frames: Frames
              ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Position and quaternion of a received pose back in NED/FRD (refused if written in
    the other convention's earth frame)."""
    why = wrong_frame(frame_id, frames, WORLD_FRAME, WORLD_ENU_FRAME)
    if why is not None:
        raise BadMessageError(kind, why, step)
    if frames == "enu":
        return enu_to_ned_position(pos), enu_flu_to_ned_frd_quaternion(q)
    return pos, q


def _read_pose(msg: Odometry, dt_ns: int, kind: str, yaw: YawUnwrapper,
               admit: Admit | None, frames: Frames = "ned") -> tuple[int, np.ndarray]:
    step = ns_to_step(stamp_ns(msg.header.stamp), dt_ns, kind)
    p = msg.pose.pose
    pos, q = _to_model(kind, step, msg.header.frame_id,
                       (p.position.x, p.position.y, p.position.z),
                       (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w),
                       frames)
    cov = msg.twist.covariance
    exact = ((float(cov[EXACT_SLOTS[0]]), float(cov[EXACT_SLOTS[1]])) if cov[0] == -1.0
             else None)
    return step, eta_from(kind, step, pos, q, exact, yaw, admit)


#: the float64 fields of an ``Odometry`` a pose decoder reads (wire order): position and
#: quaternion, ``twist.covariance[0]`` (-1: twist unknown) and the exact angles [4], [5]
POSE_FIELDS = (0, 1, 2, 3, 4, 5, 6, 49, 53, 54)


def pose_reader() -> RawReader:
    """The :class:`~msgs_adapters.raw.RawReader` of a pose subscription: only the fields
    :func:`raw_to_pose` reads (:data:`POSE_FIELDS`)."""
    return RawReader("nav_msgs/msg/Odometry", keep=POSE_FIELDS)


def raw_to_pose(data: bytes, dt_ns: int, yaw: YawUnwrapper, reader: RawReader,
                admit: Admit | None = None, frames: Frames = "ned") -> tuple[int, np.ndarray]:
    """:func:`msg_to_pose` of a raw CDR payload (``reader``: this subscription's
    :class:`~msgs_adapters.raw.RawReader`, best :func:`pose_reader`'s); the same checks
    and result."""
    got = reader.read(data)
    if got is None:
        return msg_to_pose(deserialize_message(data, Odometry), dt_ns, yaw, admit, frames)
    ns, v = got
    if reader.keep != POSE_FIELDS:  # a reader of every field
        v = tuple(v[i] for i in POSE_FIELDS)
    step = ns_to_step(ns, dt_ns, "pose")
    if frames == "ned" and reader.frame_id != WORLD_ENU_FRAME:  # _to_model's own shortcut
        pos, q = v[0:3], v[3:7]
    else:
        pos, q = _to_model("pose", step, reader.frame_id, v[0:3], v[3:7], frames)
    exact = (v[8], v[9]) if v[7] == -1.0 else None
    return step, eta_from("pose", step, pos, q, exact, yaw, admit)


def msg_to_pose(msg: Odometry, dt_ns: int, yaw: YawUnwrapper, admit: Admit | None = None,
                frames: Frames = "ned") -> tuple[int, np.ndarray]:
    """(step, eta) of a pose message written in ``frames`` (eta NED/FRD); ``yaw`` is this
    stream's unwrapper, updated only when the message is used; ``admit(step)`` may refuse
    the stamp (raising :class:`BadMessageError`) before that. Non-finite values, a non-unit
    quaternion, the other convention's earth frame: :class:`BadMessageError`."""
    return _read_pose(msg, dt_ns, "pose", yaw, admit, frames)


def msg_to_truth(msg: Odometry, dt_ns: int, yaw: YawUnwrapper, admit: Admit | None = None,
                 frames: Frames = "ned") -> tuple[int, np.ndarray, np.ndarray]:
    """(step, eta, sigma) of a truth message (body velocity ``sigma``, FRD)."""
    step, eta = _read_pose(msg, dt_ns, "truth", yaw, admit, frames)
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lv, av = (lin.x, lin.y, lin.z), (ang.x, ang.y, ang.z)
    if frames == "enu":
        lv, av = flu_to_frd_vector(lv), flu_to_frd_vector(av)
    sigma = np.array([lv[0], lv[1], lv[2], av[1], av[2]])
    if not np.isfinite(sigma).all():
        raise BadMessageError("truth", "twist is not finite", step)
    return step, eta, sigma
