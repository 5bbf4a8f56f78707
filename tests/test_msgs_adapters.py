"""numpy <-> message round trips are exact, bad messages are refused, and what we publish is
readable by an independent CDR implementation (mcap-ros2-support)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap_ros2._dynamic import generate_dynamic
from rclpy.serialization import serialize_message
from rosbags.typesys import Stores, get_typestore

import msgs_adapters as ma
from auv_formation.bag import message_definition

DT_NS = 10_000_000
finite = st.floats(-1e6, 1e6, allow_nan=False)
vec5 = st.lists(finite, min_size=5, max_size=5).map(np.array)
steps = st.integers(0, 10**9)
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def _mcap_ros2_decode(msg: object, type_name: str) -> object:
    """Deserialize rclpy's bytes with mcap-ros2-support (independent CDR code)."""
    schema = type_name.replace("/msg/", "/")
    decoders = generate_dynamic(schema, message_definition(type_name))
    return decoders[schema](bytes(serialize_message(msg)))


@settings(max_examples=100, deadline=None)
@given(steps, vec5, vec5)
def test_pose_and_truth_round_trip_exactly(k: int, eta: np.ndarray, rate: np.ndarray) -> None:
    step, back = ma.msg_to_pose(ma.pose_to_msg(k, DT_NS, eta), DT_NS)
    assert step == k
    np.testing.assert_array_equal(back, eta)
    msg = ma.truth_to_msg(k, DT_NS, eta, rate)
    step, e2, r2 = ma.msg_to_truth(msg, DT_NS)
    assert step == k
    np.testing.assert_array_equal(e2, eta)
    np.testing.assert_array_equal(r2, rate)


def test_measured_pose_carries_no_velocity() -> None:
    msg = ma.pose_to_msg(3, DT_NS, np.arange(5.0))
    assert list(msg.joint_names) == ma.DOF and msg.header.frame_id == ma.WORLD_FRAME
    assert len(msg.points[0].velocities) == 0


@settings(max_examples=100, deadline=None)
@given(steps, vec5, vec5, vec5, vec5)
def test_estimate_and_reference_round_trip(k: int, a: np.ndarray, b: np.ndarray, c: np.ndarray,
                                           d: np.ndarray) -> None:
    step, *vals = ma.msg_to_estimate(ma.estimate_to_msg(k, DT_NS, a, b, c, d), DT_NS)
    assert step == k
    for got, want in zip(vals, (a, b, c, d), strict=True):
        np.testing.assert_array_equal(got, want)
    step, *vals = ma.msg_to_reference(ma.reference_to_msg(k, DT_NS, a, b, c), DT_NS)
    assert step == k
    for got, want in zip(vals, (a, b, c), strict=True):
        np.testing.assert_array_equal(got, want)


@settings(max_examples=100, deadline=None)
@given(steps, vec5)
def test_wrench_round_trip_and_frame(k: int, tau: np.ndarray) -> None:
    msg = ma.wrench_to_msg(k, DT_NS, "auv1", tau)
    assert msg.header.frame_id == "auv1/base_link_fsd" and msg.wrench.torque.x == 0.0
    step, back = ma.msg_to_wrench(msg, DT_NS)
    assert step == k
    np.testing.assert_array_equal(back, tau)


@pytest.mark.parametrize("j", range(5))
def test_channel_round_trip_uses_its_own_slot(j: int) -> None:
    msg = ma.channel_to_msg(7, DT_NS, j, -0.25)
    assert ma.msg_to_channel(msg, DT_NS, j) == (7, -0.25)
    others = [ma.msg_to_channel(msg, DT_NS, i)[1] for i in range(5) if i != j]
    assert others == [0.0] * 4


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**40), st.integers(0, 31), st.integers(0, 2**40), st.integers(0, 1),
       st.lists(vec5, min_size=6, max_size=6))
def test_ack_round_trip(k: int, mask: int, seq: int, flags: int, vecs: list[np.ndarray]) -> None:
    ack = ma.Ack(k, mask, seq, flags, *vecs)
    back = ma.msg_to_ack(ma.ack_to_msg(ack))
    assert (back.step, back.fired_mask, back.wrench_seq, back.flags) == (k, mask, seq, flags)
    for name in ("u_eq", "u_bar", "e1", "e2", "v_d", "varpi"):
        np.testing.assert_array_equal(getattr(back, name), getattr(ack, name))
    assert back.fired.tolist() == [(mask >> j) & 1 == 1 for j in range(5)]


def test_stamps_are_exact_nanoseconds() -> None:
    t = ma.step_stamp(30000, DT_NS)
    assert (t.sec, t.nanosec) == (300, 0)
    assert ma.ns_to_step(ma.stamp_ns(ma.step_stamp(12345, DT_NS)), DT_NS) == 12345
    with pytest.raises(ma.BadMessageError, match="not a step"):
        ma.ns_to_step(12345 * DT_NS + 1, DT_NS)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_refused_everywhere(bad: float) -> None:
    v = np.arange(5.0)
    w = v.copy()
    w[2] = bad
    cases = [
        (ma.msg_to_pose, ma.pose_to_msg(1, DT_NS, w)),
        (ma.msg_to_estimate, ma.estimate_to_msg(1, DT_NS, v, v, w, v)),
        (ma.msg_to_reference, ma.reference_to_msg(1, DT_NS, v, w, v)),
        (ma.msg_to_wrench, ma.wrench_to_msg(1, DT_NS, "a", w)),
    ]
    for decode, msg in cases:
        with pytest.raises(ma.BadMessageError, match="not finite"):
            decode(msg, DT_NS)
    with pytest.raises(ma.BadMessageError, match="not finite"):
        ma.msg_to_ack(ma.ack_to_msg(ma.Ack(1, 0, 0, 0, v, v, w, v, v, v)))
    with pytest.raises(ma.BadMessageError, match="not finite"):
        ma.msg_to_channel(ma.channel_to_msg(1, DT_NS, 3, bad), DT_NS, 3)


def test_malformed_messages_are_refused() -> None:
    v = np.arange(5.0)
    msg = ma.pose_to_msg(1, DT_NS, v)
    msg.points[0].positions = [1.0, 2.0]
    with pytest.raises(ma.BadMessageError, match="2 values, expected 5"):
        ma.msg_to_pose(msg, DT_NS)
    msg = ma.estimate_to_msg(1, DT_NS, v, v, v, v)
    msg.points = []
    with pytest.raises(ma.BadMessageError, match="1 trajectory point"):
        ma.msg_to_estimate(msg, DT_NS)
    wr = ma.wrench_to_msg(1, DT_NS, "a", v)
    wr.wrench.torque.x = 1.0
    with pytest.raises(ma.BadMessageError, match="roll"):
        ma.msg_to_wrench(wr, DT_NS)
    ack = ma.ack_to_msg(ma.Ack(1, 0, 0, 0, v, v, v, v, v, v))
    ack.data = ack.data[:-1]
    with pytest.raises(ma.BadMessageError, match="expected 34"):
        ma.msg_to_ack(ack)


def _published_examples() -> list[tuple[object, str]]:
    v = np.arange(5.0) + 0.5
    return [
        (ma.pose_to_msg(2, DT_NS, v), "trajectory_msgs/msg/JointTrajectory"),
        (ma.truth_to_msg(2, DT_NS, v, v), "trajectory_msgs/msg/JointTrajectory"),
        (ma.estimate_to_msg(2, DT_NS, v, v, v, v), "trajectory_msgs/msg/JointTrajectory"),
        (ma.reference_to_msg(2, DT_NS, v, v, v), "trajectory_msgs/msg/JointTrajectory"),
        (ma.wrench_to_msg(2, DT_NS, "auv1", v), "geometry_msgs/msg/WrenchStamped"),
        (ma.channel_to_msg(2, DT_NS, 4, 0.5), "geometry_msgs/msg/AccelStamped"),
        (ma.ack_to_msg(ma.Ack(2, 5, 9, 0, v, v, v, v, v, v)), "std_msgs/msg/Float64MultiArray"),
    ]


def _as_tree(msg: object) -> object:
    """An rclpy message as nested dicts / lists of Python values."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: _as_tree(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or hasattr(msg, "tolist"):
        return [_as_tree(x) for x in (msg.tolist() if hasattr(msg, "tolist") else msg)]
    return msg


def _same_fields(tree: object, decoded: object, where: str = "") -> None:
    """Every field of ``tree`` equals the same field of another library's decoded object."""
    if isinstance(tree, dict):
        for f, sub in tree.items():
            _same_fields(sub, getattr(decoded, f), f"{where}.{f}")
    elif isinstance(tree, list):
        items = decoded.tolist() if hasattr(decoded, "tolist") else list(decoded)
        assert len(items) == len(tree), where
        for i, (a, b) in enumerate(zip(tree, items, strict=True)):
            _same_fields(a, b, f"{where}[{i}]")
    else:
        assert decoded == tree, (where, decoded, tree)


def test_every_published_message_is_readable_by_an_independent_cdr_decoder() -> None:
    v = np.arange(5.0) + 0.5
    for msg, type_name in _published_examples():
        _same_fields(_as_tree(msg), _mcap_ros2_decode(msg, type_name), type_name)
    pose = _mcap_ros2_decode(*_published_examples()[0])
    assert list(pose.points[0].positions) == v.tolist() and pose.points[0].velocities == []
    assert pose.header.stamp.nanosec == 20_000_000 and pose.joint_names == ma.DOF
    ack = _mcap_ros2_decode(*_published_examples()[-1])
    assert ack.data[:3] == [2.0, 5.0, 9.0]


def test_rosbags_reads_every_message_without_an_empty_float_array() -> None:
    """Documented limitation: Fast CDR aligns an *empty* float64[] to 8 bytes, rosbags 0.11
    does not, so rosbags refuses the measured pose (velocities empty: unmeasured) and the
    reference (effort empty). Everything else must decode with rosbags too."""
    for msg, type_name in _published_examples():
        empty_float_array = any(
            len(getattr(p, f)) == 0 for p in getattr(msg, "points", [])
            for f in ("positions", "velocities", "accelerations", "effort"))
        raw = bytes(serialize_message(msg))
        if empty_float_array:
            with pytest.raises(Exception, match="size mismatch"):
                TYPESTORE.deserialize_cdr(raw, type_name)
        else:
            _same_fields(_as_tree(msg), TYPESTORE.deserialize_cdr(raw, type_name), type_name)
