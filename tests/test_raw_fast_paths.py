"""The per-message shortcuts of the composed graph (docs/performance.md, "Composed graph,
part 2") give what the general decoders give: a pose reader of ten fields against one of
all 85, the observer's (step, u_eq) against the whole acknowledgement, and the finiteness
checks that sum first (a sum of finite values that overflows is still accepted)."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message

import msgs_adapters as ma
from msgs_adapters.ack import _ack_of, mask_of, new_ack_message, raw_to_ack, raw_to_applied
from msgs_adapters.frames import WORLD_ENU_FRAME
from msgs_adapters.multidof import raw_to_reference
from msgs_adapters.odometry import pose_reader, raw_to_pose
from msgs_adapters.raw import RawReader, frame_id_of

DT_NS = 10_000_000


def test_a_pose_reader_of_ten_fields_reads_what_a_full_one_reads() -> None:
    rng = np.random.default_rng(3)
    few, full = pose_reader(), RawReader("nav_msgs/msg/Odometry")
    y1, y2, y3 = (ma.YawUnwrapper() for _ in range(3))
    for k in range(40):
        eta = rng.normal(size=5)
        msg = ma.pose_to_msg(k, DT_NS, "auv1", eta)
        if k % 5 == 2:
            msg.twist.covariance = np.zeros(36)  # no exact angles: read from the quaternion
        if k % 9 == 4:
            msg.child_frame_id = "other/base_link"  # another length: the object path
        raw = bytes(serialize_message(msg))
        a, b = raw_to_pose(raw, DT_NS, y1, few), raw_to_pose(raw, DT_NS, y2, full)
        c = ma.msg_to_pose(msg, DT_NS, y3)
        assert a[0] == b[0] == c[0] and np.array_equal(a[1], b[1]) and np.array_equal(
            a[1], c[1]), k
        got = few.read(raw)
        if got is not None:
            assert few.frame_id == frame_id_of(raw) and len(got[1]) == 10
    enu = ma.pose_to_msg(1, DT_NS, "auv1", np.zeros(5))
    enu.header.frame_id = WORLD_ENU_FRAME  # the other convention's earth frame: refused
    for reader in (pose_reader(), RawReader("nav_msgs/msg/Odometry")):
        with pytest.raises(ma.BadMessageError, match="convention"):
            raw_to_pose(bytes(serialize_message(enu)), DT_NS, ma.YawUnwrapper(), reader)
    with pytest.raises(ValueError):
        RawReader("nav_msgs/msg/Odometry", keep=(3, 2))


def test_the_observer_reads_the_acknowledgement_as_the_plant_does() -> None:
    rng = np.random.default_rng(4)
    r1, r2 = RawReader("std_msgs/msg/Float64MultiArray"), RawReader(
        "std_msgs/msg/Float64MultiArray")
    for k in range(20):
        v = rng.normal(size=(6, 5)) * 10.0 ** (k % 5)
        raw = bytes(serialize_message(ma.ack_to_msg(ma.Ack(k, k % 32, k, k % 2, *v))))
        whole, (step, u_eq) = raw_to_ack(raw, r1), raw_to_applied(raw, r2)
        assert step == whole.step == k and np.array_equal(u_eq, whole.u_eq)
        assert u_eq.flags.writeable and u_eq.dtype == np.float64
    bad = [(np.nan, "not finite"), (np.inf, "not finite"), (-1.0, "non-negative integers"),
           (0.5, "non-negative integers")]
    for value, reason in bad:
        d = [3.0, 1.0, 2.0, 0.0] + [0.0] * 30
        d[0 if value in (-1.0, 0.5) else 7] = value
        msg = new_ack_message()
        msg.data = d
        raw = bytes(serialize_message(msg))
        for fn in (raw_to_ack, raw_to_applied):
            with pytest.raises(ma.BadMessageError, match=reason):
                fn(raw, RawReader("std_msgs/msg/Float64MultiArray"))
    short = new_ack_message()
    short.data = [0.0] * 7
    with pytest.raises(ma.BadMessageError, match="7 values"):
        raw_to_applied(bytes(serialize_message(short)), r2)


def test_sums_that_overflow_are_still_finite_values() -> None:
    huge = [4.0, 3.0, 2.0, 1.0] + [1e308] * 30
    ack = _ack_of(huge)
    assert (ack.step, ack.fired_mask, ack.wrench_seq, ack.flags) == (4, 3, 2, 1)
    assert all(np.array_equal(getattr(ack, f), np.full(5, 1e308))
               for f in ("u_eq", "u_bar", "e1", "e2", "v_d", "varpi"))
    with pytest.raises(ma.BadMessageError, match="not finite"):
        _ack_of([4.0, 3.0, 2.0, 1.0, np.inf, -np.inf] + [0.0] * 28)
    pose = ma.pose_to_msg(2, DT_NS, "auv1", np.array([1e308, 1e308, 1e308, 0.1, 0.2]))
    k, eta = raw_to_pose(bytes(serialize_message(pose)), DT_NS, ma.YawUnwrapper(),
                         pose_reader())
    assert k == 2 and eta[0] == 1e308
    ref = ma.reference_to_msg(2, DT_NS, np.zeros(5), np.full(5, 1e308), np.zeros(5))
    got = ma.msg_to_reference(ref, DT_NS, ma.YawUnwrapper())
    raw = raw_to_reference(bytes(serialize_message(ref)), DT_NS, ma.YawUnwrapper(),
                           RawReader("trajectory_msgs/msg/MultiDOFJointTrajectory"))
    assert np.array_equal(raw[2], got[2])


def test_a_mask_of_a_list_is_the_mask_of_the_array() -> None:
    for m in range(32):
        bits = np.array([(m >> j) & 1 for j in range(5)], dtype=bool)
        assert mask_of(bits) == mask_of(bits.tolist()) == m
    assert mask_of(np.array([1.9, 0.0, 2.0, 0.0, 0.0])) == 1 + 8
    with pytest.raises(ValueError):
        mask_of([True] * 4)
