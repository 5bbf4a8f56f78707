"""``ros.frames: enu`` (docs/ros.md, "Frames for REP-103 stacks"): the conversions, the
messages they give, and a live FLU thruster allocator of the test's own fed by the controller.

The live test wires a small allocator the way a user wires Plankton's ``thruster_manager``:
a real rclpy node subscribing ``WrenchStamped`` on ``thruster_manager/input_stamped``,
remapped (``--ros-args -r``) onto ``/auv1/wrench``, allocating with a fixed FLU thruster matrix
``T`` (``u = pinv(T) @ [Fx, Fy, Fz, Mx, My, Mz]``). The expected thrusts are computed here from
the engine's wrench at each step with the FRD -> FLU sign flips written out (not through
``msgs_adapters.frames``). Checked to fail without the fix: with one sign of
``frd_to_flu_vector`` mutated the plant applies a wrong Z and the run stops (barrier crossed
at step 52); with the same sign mutated in both directions (a self-consistent wrong "FLU":
the run equals the engine's) the thrust assertion fails at step 0; with the bag readback's
conversion of the wrench, the pose or the body velocity removed, the readback assertions
fail; with the refusal of the other convention's frame removed, the unit tests fail and the
run with a ned intruder stops (its wrench and pose are used).
"""

from __future__ import annotations

import math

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
from tests.ros.helpers import ForeignNode, isolated_ros_env, run_split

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


# ------------------------------------------------------------------------------ live

#: a fixed FLU thruster layout: (position (m), direction) per thruster, forward-left-up
THRUSTERS = [((0.6, 0.3, 0.05), (math.cos(0.6), -math.sin(0.6), 0.0)),
             ((0.6, -0.3, -0.05), (math.cos(0.6), math.sin(0.6), 0.0)),
             ((-0.6, 0.3, -0.05), (math.cos(0.6), math.sin(0.6), 0.0)),
             ((-0.6, -0.3, 0.05), (math.cos(0.6), -math.sin(0.6), 0.0)),
             ((0.4, 0.2, 0.0), (0.0, 0.0, 1.0)),
             ((-0.4, 0.2, 0.0), (0.0, 0.0, 1.0))]
T = np.array([[*d, *np.cross(r, d)] for r, d in THRUSTERS]).T  # (6, 6): wrench = T @ u
T_PINV = np.linalg.pinv(T)


class FluAllocator(ForeignNode):
    """An FLU thruster allocator (a real rclpy node of the test's own): ``WrenchStamped`` on
    ``thruster_manager/input_stamped`` (remapped by ``remap``), thrusts ``pinv(T) @ wrench``
    published as ``Float64MultiArray`` on ``thruster_manager/thrusts`` and kept per step."""

    def __init__(self, remap: str, dt_ns: int) -> None:
        from geometry_msgs.msg import WrenchStamped
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray

        super().__init__("thruster_manager", cli_args=[
            "--ros-args", "-r", f"thruster_manager/input_stamped:={remap}"])
        self.dt_ns = dt_ns
        self.thrusts: dict[int, np.ndarray] = {}
        self.frames: set[str] = set()
        self._float = Float64MultiArray
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL)
        self.sub = self.node.create_subscription(WrenchStamped, "thruster_manager/input_stamped",
                                                 self._on_wrench, qos)
        self.pub = self.node.create_publisher(Float64MultiArray, "thruster_manager/thrusts", qos)
        self.start()

    def _on_wrench(self, msg: object) -> None:
        f, m = msg.wrench.force, msg.wrench.torque
        u = T_PINV @ np.array([f.x, f.y, f.z, m.x, m.y, m.z])
        k = (msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec) // self.dt_ns
        self.thrusts[int(k)] = u
        self.frames.add(msg.header.frame_id)
        self.pub.publish(self._float(data=u.tolist()))


def _live(frames: str, tmp_path: object) -> tuple[dict[int, np.ndarray], set[str], object]:
    from auv_formation.ros.launch import launch
    from tests.conftest import paper_config

    cfg = paper_config("simulation.duration=3.0", f"ros.frames={frames}",
                       "ros.discovery_timeout=60")
    dt_ns = round(cfg.simulation.dt * 1e9)
    with isolated_ros_env():
        alloc = FluAllocator("/auv1/wrench", dt_ns)
        try:
            res = launch(cfg, str(tmp_path / f"bag_{frames}"), composed=True, quiet=True)
        finally:
            alloc.close()
    assert res.code == 0, res
    assert alloc.node is not None
    return alloc.thrusts, alloc.frames, cfg


@pytest.mark.ros
@pytest.mark.timeout(600)
def test_an_flu_allocator_gets_the_engine_thrusts_with_enu_and_wrong_ones_with_ned(
        tmp_path: object) -> None:
    from auv_formation.engine import simulate
    from auv_formation.recording import read_run
    from plant_sim.model import kinematics

    got, frame_ids, cfg = _live("enu", tmp_path)
    eng = simulate(cfg, progress=False)
    i = list(eng.names).index("auv1")
    sent = [int(k) for k in np.flatnonzero(eng.sent[:, i])]
    assert frame_ids == {"auv1/base_link"}
    # reliable, keep-all once matched: every wrench from the first one received on
    steps = sorted(got)
    assert len(steps) >= len(sent) // 2 and steps == sent[len(sent) - len(steps):], (
        len(steps), len(sent))

    def flu(tau: np.ndarray) -> np.ndarray:  # FRD [X, Y, Z, M, N] -> FLU six-vector
        return np.array([tau[0], -tau[1], -tau[2], 0.0, -tau[3], -tau[4]])

    for k in steps:
        np.testing.assert_allclose(got[k], T_PINV @ flu(eng.tau[k, i]), rtol=0, atol=1e-9,
                                   err_msg=f"step {k}")
    # the bag of the enu run reads back as the model's NED/FRD numbers: the same events and
    # wrenches, the true pose and its rate (from the FLU body velocity) as the engine's
    rr = read_run(tmp_path / "bag_enu")
    assert rr.steps == eng.steps_done
    f0 = rr.followers[0]
    assert f0.wrench_steps.tolist() == sent
    np.testing.assert_array_equal(f0.tau[sent], eng.tau[sent, i])
    for j, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, j])
        np.testing.assert_allclose(f.eta, eng.eta[:eng.steps_done, j], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.eta_dot, kinematics(eng.eta[:eng.steps_done, j],
                                                         eng.sigma[:eng.steps_done, j]),
                                   rtol=0, atol=1e-9)

    # the same run in ned: an FLU allocator silently reads FRD values as FLU
    got_ned, frames_ned, _ = _live("ned", tmp_path)
    assert frames_ned == {"auv1/base_link_frd"}
    common = sorted(set(got_ned) & set(got))
    assert len(common) >= len(sent) // 2
    raw = np.array([[*eng.tau[k, i, :3], 0.0, *eng.tau[k, i, 3:]] for k in common])
    for row, k in zip(raw, common, strict=True):
        np.testing.assert_allclose(got_ned[k], T_PINV @ row, rtol=0, atol=1e-9)
    diff = np.array([got_ned[k] - got[k] for k in common])
    # the thrust error is pinv(T) applied to twice the Fy, Fz, My, Mz of the wrench
    yz = np.array([[0.0, *(2 * row[1:3]), 0.0, *(2 * row[4:6])] for row in raw])
    np.testing.assert_allclose(diff, yz @ T_PINV.T, rtol=0, atol=1e-9)
    assert np.abs(diff).max() > 1.0  # N: not a rounding difference


class NedIntruder(ForeignNode):
    """Publishes finite, well-stamped messages in the *ned* convention into an enu run: a
    wrench on ``/auv2/wrench``, a pose on ``/auv1/pose`` (:meth:`inject`, called by the
    test's leader before it answers a step, so the steps do not depend on machine speed)."""

    def __init__(self, dt_ns: int) -> None:
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry

        from auv_formation.ros.qos import LOCKSTEP

        super().__init__("ned_intruder")
        self.dt_ns = dt_ns
        self.wrench = self.node.create_publisher(WrenchStamped, "/auv2/wrench", LOCKSTEP)
        self.pose = self.node.create_publisher(Odometry, "/auv1/pose", LOCKSTEP)
        self.sent = 0
        self.start()

    def inject(self, k: int) -> None:
        import time

        from msgs_adapters.odometry import pose_to_msg

        deadline = time.monotonic() + 60
        while self.wrench.get_subscription_count() < 2 or self.pose.get_subscription_count() < 3:
            assert time.monotonic() < deadline, "the graph never matched the intruder"
            time.sleep(0.05)
        self.wrench.publish(wrench_to_msg(k, self.dt_ns, "auv2",
                                          np.array([1.0, 2.0, 3.0, 4.0, 5.0])))
        self.pose.publish(pose_to_msg(k, self.dt_ns, "auv1", np.zeros(5)))
        self.sent += 1


@pytest.mark.ros
@pytest.mark.timeout(600)
def test_messages_in_the_other_convention_are_refused_and_counted(tmp_path: object) -> None:
    from auv_formation.counting import count_bag
    from auv_formation.engine import simulate
    from auv_formation.recording import read_run
    from tests.conftest import paper_config

    cfg = paper_config("simulation.duration=3.0", "ros.frames=enu", "ros.on_intruder=report",
                       "ros.step_timeout=5", "ros.discovery_timeout=60")
    steps = set(range(40, 201, 40))
    bag = tmp_path / "bag"
    with isolated_ros_env():
        intruder = NedIntruder(cfg.simulation.dt_ns)
        try:
            res, _ = run_split(cfg, str(bag),
                               set(), lambda k: intruder.inject(k) if k in steps else None)
        finally:
            intruder.close()
    assert res.code == 0, res
    assert intruder.sent == len(steps)
    rej = count_bag(bag).rejected
    why = "is the ned convention but ros.frames is enu"

    def counted(node: str, topic: str) -> int:
        return sum(n for key, n in rej.get(node, {}).items()
                   if key.startswith(f"{topic}:") and why in key)

    assert counted("/plant", "/auv2/wrench") == len(steps)
    assert counted("/auv1/observer", "/auv1/pose") == len(steps)
    assert counted("/auv1/controller", "/auv1/pose") == len(steps)
    # never used: the run is the engine's
    eng = simulate(cfg, progress=False)
    for j, f in enumerate(read_run(bag).followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, j])
