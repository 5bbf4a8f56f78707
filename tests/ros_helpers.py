"""Isolation for tests that start real ROS 2 nodes: own domain id, localhost discovery."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

from domain_coordinator import domain_id


@contextlib.contextmanager
def isolated_ros_env() -> Iterator[int]:
    """A free ROS_DOMAIN_ID (held for the duration) and localhost-only discovery, set in
    this process's environment (inherited by every node process it starts)."""
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                           "ROS_LOCALHOST_ONLY")}
    with domain_id() as did:
        os.environ["ROS_DOMAIN_ID"] = str(did)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        os.environ.pop("ROS_LOCALHOST_ONLY", None)
        try:
            yield did
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


class ForeignNode:
    """An rclpy node of the test's own (own context), outside the graph under test, spun on a
    thread: ``__init__`` creates ``self.node``, the subclass adds its publishers and timers,
    then calls :meth:`start`; :meth:`close` stops and destroys it."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.context import Context

        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(name, context=self.ctx)

    def start(self) -> None:
        import threading

        from rclpy.executors import SingleThreadedExecutor

        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop:
            self.ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop = True
        self.thread.join(timeout=5)
        self.node.destroy_node()
        self.ctx.try_shutdown()


class Injector(ForeignNode):
    """A foreign rclpy node that publishes bad messages into a running graph: non-finite
    values and stamps from the past and the future, on the lockstep topics, while the run
    goes on (it follows ``/clock``)."""

    def __init__(self, dt_ns: int, every: int = 25) -> None:
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        from auv_formation.ros.qos import LOCKSTEP

        super().__init__("injector")
        self.dt_ns, self.every = dt_ns, every
        n = self.node
        self.pubs = {
            "pose": n.create_publisher(Odometry, "/auv1/pose", LOCKSTEP),
            "estimate": n.create_publisher(MultiDOFJointTrajectory, "/auv2/estimate", LOCKSTEP),
            "reference": n.create_publisher(MultiDOFJointTrajectory, "/leader/reference",
                                            LOCKSTEP),
            "ack": n.create_publisher(Float64MultiArray, "/auv1/ack", LOCKSTEP),
            "wrench": n.create_publisher(WrenchStamped, "/auv2/wrench", LOCKSTEP),
        }
        self.sent: dict[str, int] = {k: 0 for k in self.pubs}
        #: subscribers each topic has in the graph: inject only once all of them matched
        self.expected = {"pose": 3, "estimate": 2, "reference": 3, "ack": 3, "wrench": 2}
        self.last = -1
        n.create_subscription(Clock, "/clock", self._on_clock, 10)
        self.start()

    def _on_clock(self, msg: object) -> None:
        import numpy as np

        import msgs_adapters as ma

        k = (msg.clock.sec * 10**9 + msg.clock.nanosec) // self.dt_ns
        if k // self.every == self.last // self.every:
            return
        self.last = k
        nan = np.array([0.0, np.nan, 0.0, 0.0, np.inf])
        ok = np.zeros(5)
        for step in (k, k + 50, max(k - 5, 0)):  # current, future, past stamps
            bad = nan if step == k else ok
            self._pub("pose", ma.pose_to_msg(step, self.dt_ns, "auv1", bad))
        self._pub("estimate", ma.estimate_to_msg(k, self.dt_ns, "auv2", ok, nan, ok))
        self._pub("reference", ma.reference_to_msg(k, self.dt_ns, nan, ok, ok))
        short = ma.ack_to_msg(ma.Ack(k, 0, 0, 0, ok, ok, ok, ok, ok, ok))
        short.data = short.data[:7]
        self._pub("ack", short)
        self._pub("wrench", ma.wrench_to_msg(k, self.dt_ns, "auv2", nan))

    def _pub(self, key: str, msg: object) -> None:
        if self.pubs[key].get_subscription_count() < self.expected[key]:
            return
        self.pubs[key].publish(msg)
        self.sent[key] += 1
