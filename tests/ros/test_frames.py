"""``ros.frames: enu`` (docs/ros.md, "Frames for REP-103 stacks") live: a FLU thruster
allocator of the test's own fed by the controller, and messages of the other convention
refused (the conversions themselves: tests/test_frames.py).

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

from msgs_adapters.wrench import wrench_to_msg
from tests.ros.helpers import ForeignNode, isolated_ros_env, run_split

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
