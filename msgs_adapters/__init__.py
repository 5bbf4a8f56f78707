"""The one place where numpy arrays become ROS 2 messages and back.

Every ``*_to_msg`` builds a standard-interface message (``nav_msgs/Odometry`` for poses,
``trajectory_msgs/MultiDOFJointTrajectory`` for the reference and the estimate,
``geometry_msgs/WrenchStamped`` / ``AccelStamped`` for inputs); every ``msg_to_*`` checks what it
reads (lengths, finiteness) and raises :class:`BadMessageError` instead of returning NaN, so a node
can reject, count, and keep its last good value. Stamps are simulated time: step ``k`` is
``k * dt_ns`` nanoseconds, exact.
"""

from msgs_adapters.ack import ACK_FIELDS, Ack, ack_to_msg, msg_to_ack
from msgs_adapters.attitude import YawUnwrapper, angles_of, quaternion_of, unwrap_yaw
from msgs_adapters.errors import BadMessageError
from msgs_adapters.frames import DOF, WORLD_FRAME, body_frame
from msgs_adapters.multidof import (
    disturbance_to_msg,
    estimate_to_msg,
    msg_to_disturbance,
    msg_to_estimate,
    msg_to_reference,
    reference_to_msg,
)
from msgs_adapters.odometry import msg_to_pose, msg_to_truth, pose_to_msg, truth_to_msg
from msgs_adapters.stamps import ns_to_step, stamp_ns, step_stamp
from msgs_adapters.wrench import (
    CHANNEL_SLOTS,
    channel_to_msg,
    msg_to_channel,
    msg_to_wrench,
    wrench_to_msg,
)

__all__ = [
    "ACK_FIELDS",
    "CHANNEL_SLOTS",
    "DOF",
    "WORLD_FRAME",
    "Ack",
    "BadMessageError",
    "YawUnwrapper",
    "ack_to_msg",
    "angles_of",
    "body_frame",
    "channel_to_msg",
    "disturbance_to_msg",
    "estimate_to_msg",
    "msg_to_ack",
    "msg_to_channel",
    "msg_to_disturbance",
    "msg_to_estimate",
    "msg_to_pose",
    "msg_to_reference",
    "msg_to_truth",
    "msg_to_wrench",
    "ns_to_step",
    "pose_to_msg",
    "quaternion_of",
    "reference_to_msg",
    "stamp_ns",
    "step_stamp",
    "truth_to_msg",
    "unwrap_yaw",
    "wrench_to_msg",
]
