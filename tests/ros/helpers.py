"""Isolation for tests that start real ROS 2 nodes: own domain id, localhost discovery."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from typing import ClassVar

from domain_coordinator import domain_id

#: the domain ids :func:`domain_coordinator.domain_id` hands out (it tries at most 100)
DOMAIN_IDS = range(1, 101)


class WorkerDomains:
    """The order in which one test process tries domain ids: pytest-xdist worker ``gw<i>`` of
    ``n`` starts in its own block of :data:`DOMAIN_IDS` (``i * 100 // n + 1`` on), and each
    call goes on from where the last one stopped, so consecutive tests of a worker never reuse
    the domain just released (a node process of the last test still shutting down cannot
    meet the next test's nodes). Exclusivity itself comes from ``domain_coordinator``, which
    holds a bound port per domain id for as long as the id is used: two processes of this
    machine (two workers, or another suite run beside this one) never hold the same id."""

    def __init__(self, worker: str | None, count: str | None) -> None:
        i = int(worker[2:]) if worker and worker.startswith("gw") and worker[2:].isdigit() \
            else 0
        n = max(int(count), 1) if count and count.isdigit() else 1
        self.next = (i % n) * len(DOMAIN_IDS) // n

    def __call__(self) -> int:
        did = DOMAIN_IDS[self.next % len(DOMAIN_IDS)]
        self.next += 1
        return did


#: this process's order (from the worker pytest-xdist says this process is)
_DOMAINS = WorkerDomains(os.environ.get("PYTEST_XDIST_WORKER"),
                         os.environ.get("PYTEST_XDIST_WORKER_COUNT"))


@contextlib.contextmanager
def isolated_ros_env() -> Iterator[int]:
    """A free ROS_DOMAIN_ID (held for the duration, never one another process of this machine
    holds: see :class:`WorkerDomains`) and localhost-only discovery, set in this process's
    environment (inherited by every node process it starts)."""
    from auv_formation.ros.dds_profile import use_profile

    use_profile()  # the nodes' DDS profile for this process's own participants too
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE",
                                           "ROS_LOCALHOST_ONLY")}
    with domain_id(_DOMAINS) as did:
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

    def __init__(self, name: str, cli_args: list[str] | None = None) -> None:
        import rclpy
        from rclpy.context import Context

        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(name, context=self.ctx, cli_args=cli_args)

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


class StepWatch(ForeignNode):
    """Follows ``/clock`` (best effort: it never slows the plant down) and tells when the
    run has reached a step: tests act on a step of the run, not after a sleep."""

    def __init__(self, dt_ns: int) -> None:
        import threading

        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        super().__init__("step_watch")
        self.dt_ns, self.step = dt_ns, -1
        self._cond = threading.Condition()
        self.node.create_subscription(
            Clock, "/clock", self._on_clock,
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.start()

    def _on_clock(self, msg: object) -> None:
        k = (msg.clock.sec * 10**9 + msg.clock.nanosec) // self.dt_ns
        with self._cond:
            self.step = max(self.step, k)
            self._cond.notify_all()

    def wait_for(self, step: int, timeout: float = 120.0) -> None:
        """Return once a clock of ``step`` or later was seen (AssertionError after timeout)."""
        with self._cond:
            if not self._cond.wait_for(lambda: self.step >= step, timeout):
                raise AssertionError(f"the run did not reach step {step} within {timeout:g} s "
                                     f"(last seen: {self.step})")


class Injector:
    """Publishes bad messages into a running graph for one step at a time (:meth:`inject`):
    non-finite values and stamps from the past and the far future, on the lockstep topics.
    A plain rclpy node (``/injector``) in the context it is given; :class:`InjectingLeader`
    calls it, so injection follows the lockstep's steps, never a timer."""

    #: subscribers each topic has in the graph: :meth:`matched` waits for all of them
    EXPECTED: ClassVar[dict[str, int]] = {"pose": 3, "estimate": 2, "reference": 3,
                                          "ack": 3, "wrench": 2}

    def __init__(self, dt_ns: int, context: object) -> None:
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        from auv_formation.ros.qos import LOCKSTEP

        self.dt_ns = dt_ns
        self.node = n = rclpy.create_node("injector", context=context)
        self.pubs = {
            "pose": n.create_publisher(Odometry, "/auv1/pose", LOCKSTEP),
            "estimate": n.create_publisher(MultiDOFJointTrajectory, "/auv2/estimate", LOCKSTEP),
            "reference": n.create_publisher(MultiDOFJointTrajectory, "/leader/reference",
                                            LOCKSTEP),
            "ack": n.create_publisher(Float64MultiArray, "/auv1/ack", LOCKSTEP),
            "wrench": n.create_publisher(WrenchStamped, "/auv2/wrench", LOCKSTEP),
        }
        self.sent: dict[str, int] = {k: 0 for k in self.pubs}

    def matched(self) -> bool:
        """Every subscriber of the graph has matched every publisher of the injector."""
        return all(self.pubs[k].get_subscription_count() >= n for k, n in self.EXPECTED.items())

    def inject(self, k: int) -> None:
        """The bad messages of step k: a non-finite pose stamped k, a finite one stamped far
        in the future (k + 1000) and one from the past (k - 5); a non-finite estimate,
        reference and wrench; an acknowledgement with too few fields."""
        import numpy as np

        import msgs_adapters as ma

        nan = np.array([0.0, np.nan, 0.0, 0.0, np.inf])
        ok = np.zeros(5)
        for step in (k, k + 1000, max(k - 5, 0)):  # current, future, past stamps
            bad = nan if step == k else ok
            self._pub("pose", ma.pose_to_msg(step, self.dt_ns, "auv1", bad))
        self._pub("estimate", ma.estimate_to_msg(k, self.dt_ns, "auv2", ok, nan, ok))
        self._pub("reference", ma.reference_to_msg(k, self.dt_ns, nan, ok, ok))
        short = ma.ack_to_msg(ma.Ack(k, 0, 0, 0, ok, ok, ok, ok, ok, ok))
        short.data = short.data[:7]
        self._pub("ack", short)
        self._pub("wrench", ma.wrench_to_msg(k, self.dt_ns, "auv2", nan))

    def _pub(self, key: str, msg: object) -> None:
        self.pubs[key].publish(msg)
        self.sent[key] += 1


class InjectingLeader:
    """The graph's leader run by the test (a real :class:`LockstepLeader` in its own context, on a
    thread) with an :class:`Injector` beside it: before the leader answers the tick of a step
    in ``steps``, the injector publishes that step's bad messages. The lockstep cannot pass
    step k before the leader has answered it, so what is injected, and on which steps, does
    not depend on how fast the machine is. Start the rest of the graph first (``launch``
    with ``only`` every other node, in a thread): :meth:`start` waits until every graph
    subscriber has matched the injector, and only then creates the leader, without which
    the plant does not start."""

    def __init__(self, cfg: object, steps: set[int],
                 before_answer: Callable[[int], None] | None = None) -> None:
        import rclpy
        from rclpy.context import Context

        self.cfg, self.steps, self.before_answer = cfg, set(steps), before_answer
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        # no steps: no injector at all (its publishers would be intruders to the plant)
        self.injector = Injector(cfg.simulation.dt_ns, self.ctx) if steps else None
        self.injected: list[int] = []
        self.leader = None

    def start(self, timeout: float = 90.0) -> None:
        import threading
        import time

        from rclpy.executors import SingleThreadedExecutor

        from auv_formation.ros.leader_node import LockstepLeader
        from auv_formation.ros.topics import graph
        from msgs_adapters import ns_to_step, stamp_ns

        self.ex = SingleThreadedExecutor(context=self.ctx)
        if self.injector is not None:
            self.ex.add_node(self.injector.node)
        self._stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()
        deadline = time.monotonic() + timeout
        while self.injector is not None and not self.injector.matched():
            if time.monotonic() > deadline:
                raise AssertionError("the graph's subscribers never matched the injector: "
                                     + str({k: p.get_subscription_count()
                                            for k, p in self.injector.pubs.items()}))
            time.sleep(0.05)
        outer = self

        class Leader(LockstepLeader):
            def on_tick(self, msg: object) -> None:
                k = ns_to_step(stamp_ns(msg.clock), self.dt_ns, "tick")
                if k == self.step and k in outer.steps and k not in outer.injected:
                    outer.injected.append(k)
                    outer.injector.inject(k)
                if k == self.step and outer.before_answer is not None:
                    outer.before_answer(k)  # e.g. hold the lockstep at a step for a while
                super().on_tick(msg)

        self.leader = Leader(self.cfg, graph(self.cfg), context=self.ctx)
        self.ex.add_node(self.leader)

    def _spin(self) -> None:
        while not self._stop:
            self.ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop = True
        self.thread.join(timeout=5)
        for n in (self.leader, self.injector.node if self.injector else None):
            if n is not None:
                n.destroy_node()
        self.ctx.try_shutdown()


def run_split(cfg: object, bag: str, steps: set[int],
              before_answer: Callable[[int], None] | None = None
              ) -> tuple[object, InjectingLeader]:
    """Launch every node but the leader as processes (in a thread), then the
    :class:`InjectingLeader` (``before_answer(k)`` runs before it answers tick k); return
    the launch result and the leader (closed)."""
    import threading
    import uuid

    from auv_formation.ros.launch import launch
    from auv_formation.ros.topics import RUN_ID_ENV

    names = [f.name for f in cfg.followers]
    only = ["plant", *[f"follower:{n}" for n in names], "recorder"]
    saved = os.environ.get(RUN_ID_ENV)
    os.environ[RUN_ID_ENV] = uuid.uuid4().hex[:16]  # one run: the leader here, the rest there
    out: dict[str, object] = {}
    leader = InjectingLeader(cfg, steps, before_answer)
    try:
        t = threading.Thread(target=lambda: out.update(r=launch(cfg, bag, only=only,
                                                                quiet=True)), daemon=True)
        t.start()
        leader.start()
        t.join(240)
        assert not t.is_alive(), "the run did not end within 240 s"
    finally:
        leader.close()
        if saved is None:
            os.environ.pop(RUN_ID_ENV, None)
        else:
            os.environ[RUN_ID_ENV] = saved
    return out["r"], leader


def launch_and_act(cfg, bag: str, at_step: int, act: Callable) -> tuple:
    """Launch ``cfg`` as processes; once the run reaches step ``at_step`` (seen on ``/clock``)
    call ``act(processes, step_watch)``; wait for the run to end. Returns the
    :class:`~auv_formation.ros.launch.LaunchResult` and the node processes."""
    import subprocess
    import threading

    from auv_formation.ros.launch import launch

    procs: dict[str, subprocess.Popen[bytes]] = {}
    started = threading.Event()
    out: dict[str, object] = {}

    def on_started(p: dict[str, subprocess.Popen[bytes]]) -> None:
        procs.update(p)
        started.set()

    watch = StepWatch(cfg.simulation.dt_ns)
    try:
        t = threading.Thread(target=lambda: out.update(r=launch(
            cfg, bag, quiet=True, on_started=on_started)), daemon=True)
        t.start()
        assert started.wait(60)
        watch.wait_for(at_step)
        act(procs, watch)
        t.join(240)
    finally:
        watch.close()
    assert not t.is_alive(), "the run did not end"
    return out["r"], procs


class StatusMonitor(ForeignNode):
    """Every periodic ``/diagnostics`` status (VOLATILE, as diagnostic aggregators subscribe):
    ``seen``: node name -> [(step, level, message)]; ``grown`` is set once ``/plant`` has
    reported two different steps."""

    def __init__(self) -> None:
        import threading

        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        super().__init__("monitor")
        self.cond = threading.Condition()
        self.seen: dict[str, list[tuple[int, int, str]]] = {}
        self.grown = threading.Event()
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST, depth=100,
                         durability=DurabilityPolicy.VOLATILE)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, qos)
        self.start()

    def _on(self, msg: object) -> None:
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if values.get("periodic") != "true":
                continue
            level = int.from_bytes(st.level, "little") if isinstance(st.level, bytes) \
                else int(st.level)
            with self.cond:
                rows = self.seen.setdefault(st.name, [])
                rows.append((int(values["step"]), level, st.message))
                if st.name == "/plant" and len({r[0] for r in rows}) >= 2:
                    self.grown.set()
                self.cond.notify_all()

    def lacking(self, nodes: set[str], step: int) -> list[str]:
        """The nodes without a status at ``step`` or later."""
        with self.cond:
            return sorted(n for n in nodes
                          if not any(s >= step for s, _, _ in self.seen.get(n, [])))
