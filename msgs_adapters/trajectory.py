"""A one-point ``trajectory_msgs/JointTrajectory`` carrying 5-DOF vectors exactly."""

from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from msgs_adapters.errors import BadMessageError
from msgs_adapters.frames import DOF, WORLD_FRAME
from msgs_adapters.stamps import ns_to_step, stamp_ns, step_stamp
from msgs_adapters.vectors import checked, to_seq

__all__ = ["decode_point", "encode_point", "new_point_message"]

FIELDS = ("positions", "velocities", "accelerations", "effort")


def new_point_message() -> JointTrajectory:
    """An empty one-point trajectory in ``world_ned`` with the 5-DOF joint names."""
    msg = JointTrajectory()
    msg.header.frame_id = WORLD_FRAME
    msg.joint_names = DOF
    msg.points = [JointTrajectoryPoint()]
    return msg


def encode_point(step: int, dt_ns: int, *vectors: np.ndarray,
                 out: JointTrajectory | None = None) -> JointTrajectory:
    """Up to four 5-vectors into positions, velocities, accelerations, effort.

    ``out`` (from :func:`new_point_message`) is filled in place and returned: a publisher may
    reuse one message object, rclpy serialises it at ``publish``.
    """
    msg = out if out is not None else new_point_message()
    step_stamp(step, dt_ns, msg.header.stamp)
    pt = msg.points[0]
    for name, vec in zip(FIELDS, vectors, strict=False):
        setattr(pt, name, to_seq(vec))
    return msg


def decode_point(msg: JointTrajectory, dt_ns: int, n: int, kind: str
                 ) -> tuple[int, list[np.ndarray]]:
    """(step, first ``n`` vectors) of a one-point trajectory; :class:`BadMessageError` if bad."""
    step = ns_to_step(stamp_ns(msg.header.stamp), dt_ns, kind)
    if len(msg.points) != 1:
        raise BadMessageError(kind, f"expected 1 trajectory point, got {len(msg.points)}", step)
    pt = msg.points[0]
    try:
        return step, [checked(getattr(pt, f), 5, kind, f) for f in FIELDS[:n]]
    except BadMessageError as exc:
        raise BadMessageError(kind, exc.reason, step) from None
