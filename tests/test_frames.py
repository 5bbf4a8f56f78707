"""``ros.frames: enu`` (docs/ros.md, "Frames for REP-103 stacks"): the conversions and the
messages they give (the live FLU thruster allocator: tests/ros/test_frames.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from msgs_adapters import frames as fr
from msgs_adapters.attitude import YawUnwrapper, quaternion_of
from msgs_adapters.errors import BadMessageError
from msgs_adapters.odometry import (
    msg_to_truth,
    pose_to_bytes,
    pose_writer,
    raw_to_pose,
    truth_to_msg,
)
from msgs_adapters.raw import RawReader
from msgs_adapters.wrench import msg_to_wrench, wrench_to_bytes, wrench_to_msg, wrench_writer

finite = st.floats(-1e3, 1e3, allow_nan=False)
angle = st.floats(-1.4, 1.4)  # |theta| < pi/2: the 5-DOF attitude
yaw = st.floats(-7.0, 7.0)
vec3 = st.tuples(finite, finite, finite)

#: the rotation matrices written out: world (ENU) from world_ned, FRD from FLU
C_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
C_FRD_FLU = np.diag([1.0, -1.0, -1.0])


def _rot(q: tuple[float, float, float, float]) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


# ----------------------------------------------------------------------- conversions


@given(vec3)
def test_position_round_trips_and_is_the_enu_swap(p: tuple[float, float, float]) -> None:
    e = fr.ned_to_enu_position(p)
    assert e == (p[1], p[0], -p[2])
    assert fr.enu_to_ned_position(e) == tuple(float(v) for v in p)


@given(vec3, vec3)
def test_wrench_round_trips_exactly(f: tuple[float, float, float],
                                    m: tuple[float, float, float]) -> None:
    ff, mm = fr.frd_to_flu_wrench(f, m)
    assert ff == (f[0], -f[1], -f[2]) and mm == (m[0], -m[1], -m[2])
    assert fr.flu_to_frd_wrench(ff, mm) == (f, m)


@given(angle, yaw)
def test_quaternion_is_the_rep103_attitude_and_round_trips(theta: float, psi: float) -> None:
    q = quaternion_of(theta, psi)
    q_enu = fr.ned_frd_to_enu_flu_quaternion(q)
    assert abs(sum(c * c for c in q_enu) - 1.0) < 1e-12
    # R_world_flu = C_enu_ned R_ned_frd C_frd_flu, written out with matrices
    np.testing.assert_allclose(_rot(q_enu), C_ENU_NED @ _rot(q) @ C_FRD_FLU, atol=1e-12)
    back = fr.enu_flu_to_ned_frd_quaternion(q_enu)
    np.testing.assert_allclose(back, q, atol=1e-12)


@given(st.lists(st.tuples(finite, finite, finite, angle, yaw), min_size=1, max_size=5))
def test_the_columnar_inverse_equals_the_per_message_one(rows: list[tuple[float, ...]]) -> None:
    pose = np.array([(*fr.ned_to_enu_position(r[:3]),
                      *fr.ned_frd_to_enu_flu_quaternion(quaternion_of(r[3], r[4])))
                     for r in rows])
    ned = fr.enu_to_ned_columns(pose)
    for r, got in zip(rows, ned, strict=True):
        assert tuple(got[:3]) == (r[0], r[1], r[2])
        np.testing.assert_allclose(got[3:], quaternion_of(r[3], r[4]), atol=1e-12)


# --------------------------------------------------------------------------- messages


@given(st.tuples(finite, finite, finite, finite, finite))
def test_enu_wrench_message_is_flu_and_decodes_back(tau: tuple[float, ...]) -> None:
    t = np.array(tau)
    msg = wrench_to_msg(3, 10, "auv1", t, frames="enu")
    assert msg.header.frame_id == "auv1/base_link"
    f, m = msg.wrench.force, msg.wrench.torque
    assert (f.x, f.y, f.z, m.x, m.y, m.z) == (tau[0], -tau[1], -tau[2], 0.0, -tau[3], -tau[4])
    k, back = msg_to_wrench(msg, 10, "enu", "auv1")
    assert k == 3 and back.tolist() == list(tau)
    # the fast writer gives the same bytes as the message
    from rclpy.serialization import serialize_message
    w = wrench_writer("auv1", "enu")
    assert wrench_to_bytes(3, 10, t, w, "enu") == bytes(serialize_message(msg))


def test_a_wrench_in_the_other_convention_is_refused() -> None:
    tau = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    with pytest.raises(BadMessageError, match=r"enu convention but ros\.frames is ned"):
        msg_to_wrench(wrench_to_msg(1, 10, "auv1", tau, frames="enu"), 10, "ned", "auv1")
    with pytest.raises(BadMessageError, match=r"ned convention but ros\.frames is enu"):
        msg_to_wrench(wrench_to_msg(1, 10, "auv1", tau), 10, "enu", "auv1")
    # the default (ned) message is unchanged: FRD frame, values in their slots
    msg = wrench_to_msg(1, 10, "auv1", tau)
    assert msg.header.frame_id == "auv1/base_link_frd"
    assert (msg.wrench.force.y, msg.wrench.torque.z) == (2.0, 5.0)


@given(st.tuples(finite, finite, finite, angle, yaw))
def test_enu_pose_decodes_to_the_exact_model_pose(eta_t: tuple[float, ...]) -> None:
    eta = np.array(eta_t)
    b = pose_to_bytes(7, 10, eta, pose_writer("auv1", "enu"), "enu")
    k, got = raw_to_pose(b, 10, YawUnwrapper(eta_t[4]), RawReader("nav_msgs/msg/Odometry"),
                         None, "enu")
    assert k == 7 and got.tolist() == eta.tolist()  # bit-exact: the carried angles
    with pytest.raises(BadMessageError, match="enu convention"):
        raw_to_pose(b, 10, YawUnwrapper(), RawReader("nav_msgs/msg/Odometry"), None, "ned")


def test_enu_truth_is_rep103_and_decodes_back() -> None:
    eta, sigma = np.array([1.0, 2.0, 3.0, 0.2, 1.0]), np.array([0.5, 0.1, -0.2, 0.03, 0.04])
    msg = truth_to_msg(4, 10, "auv1", eta, sigma, frames="enu")
    assert (msg.header.frame_id, msg.child_frame_id) == ("world", "auv1/base_link")
    p = msg.pose.pose.position
    assert (p.x, p.y, p.z) == (2.0, 1.0, -3.0)
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    assert (lin.x, lin.y, lin.z, ang.y, ang.z) == (0.5, -0.1, 0.2, -0.03, -0.04)
    k, e, s = msg_to_truth(msg, 10, YawUnwrapper(1.0), frames="enu")
    assert k == 4 and s.tolist() == sigma.tolist()
    np.testing.assert_allclose(e, eta, atol=1e-12)
