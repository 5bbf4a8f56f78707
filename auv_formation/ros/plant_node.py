"""Plant simulator node: owns simulated time and every vehicle's dynamics. What both timing
policies share: the plant, the publishers of step k (``/clock``, every vehicle's measured pose
and true state, the viewer topics of :mod:`~auv_formation.ros.plant_viewer`), the start of the
run, who may command a vehicle, the end of the run and the diagnostics.

When step k+1 is integrated is the policy's: :class:`~auv_formation.ros.plant_lockstep.
LockstepPlant` (``ros.clock: sim``) waits for every controller's answer to step k;
:class:`~auv_formation.ros.plant_free.FreePlant` (``ros.clock: wall``) integrates on a
wall-clock timer with whatever has arrived.

Either clock: only ``/lockstep/ready`` messages of this run's id count; a ready plant of another
run id is a second run of the graph in the ROS domain, and the plant that became ready second
stops its run at once, stepping or not. Every publisher on a topic the plant obeys must be the
controller the graph names (:mod:`~auv_formation.ros.plant_guard`). A node the run needs that
reports a fatal error in its final diagnostics ends the run, naming it.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Iterable
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String

from auv_formation.crossings import first_crossing
from auv_formation.ros.base import GraphNode, parse_ready
from auv_formation.ros.guard import START_SETTLE_S
from auv_formation.ros.heartbeat import LATCHED_ONLY
from auv_formation.ros.plant_guard import PlantGuard
from auv_formation.ros.plant_viewer import PlantViewer
from auv_formation.ros.qos import DIAGNOSTICS_PERIODIC, LATCHED
from auv_formation.ros.topics import (
    CLOCK,
    DIAGNOSTICS,
    DONE,
    PLANT,
    READY,
    RECORDER,
    NodeSpec,
    ack_topic,
    channel_topic,
    pose_topic,
    run_id,
    truth_topic,
    wrench_topic,
)
from auv_formation.scenario import build_scenario
from msgs_adapters import Ack, msg_to_channel, msg_to_wrench, step_stamp
from msgs_adapters.ack import raw_to_ack
from msgs_adapters.odometry import pose_to_bytes, pose_writer, truth_to_bytes, truth_writer
from msgs_adapters.raw import RawReader
from plant_sim.link import Link
from plant_sim.model import SingularAttitudeError
from plant_sim.plant import Plant

__all__ = ["END_WAIT_S", "INTRUDER_CHECK_S", "PlantNode"]

#: an end before the first step waits at most this long (s) for the recorder to be ready,
#: so that the reason reaches the bag
END_WAIT_S = 5.0
#: how often the plant looks at who publishes on the topics it obeys (s)
INTRUDER_CHECK_S = 0.25


class PlantNode(GraphNode):
    """The plant simulator of every follower (one :class:`~plant_sim.plant.Plant`); the
    timing policy is the subclass's (:meth:`take_ack`, :meth:`take_wrench`,
    :meth:`take_channel`, :meth:`on_start`, :meth:`check_running`, :meth:`after_last_step`)."""

    #: the progress bar's label
    BAR_DESC = "lockstep"

    def __init__(self, cfg: Any, graph: Any, **kwargs: Any) -> None:
        super().__init__(NodeSpec(PLANT, "plant"), cfg, graph, **kwargs)
        sc = build_scenario(cfg, validate_config=False)
        self.sc = sc
        tr = cfg.transport
        self.plant = Plant(sc.params, sc.eta0, sc.sigma0, sc.disturbance, self.dt,
                           cfg.simulation.plant_substeps, sc.transport,
                           Link(tr.drop_probability, tr.delay_steps, tr.seed),
                           noise_std=sc.noise_std, noise_seed=sc.noise_seed,
                           thrusters=sc.thruster_rows())
        self.names = sc.names
        self.K = sc.steps
        self.clock_pub = self.lockstep_publisher(Clock, CLOCK)
        self.tick_pub: Any = None  # the lockstep policy's /lockstep/tick
        self.pose_pubs = [self.lockstep_publisher(Odometry, pose_topic(n)) for n in self.names]
        self.viewer = PlantViewer(self, self.names, sc.references().x0, self.dt, self.dt_ns,
                                  cfg.ros.viewer_period)
        self.truth_pubs = ([self.lockstep_publisher(Odometry, truth_topic(n))
                            for n in self.names] if cfg.ros.publish_truth else None)
        self._ack_raw = [RawReader("std_msgs/msg/Float64MultiArray") for _ in self.names]
        self.wrenches_received = np.zeros(len(self.names), dtype=np.int64)
        for i, n in enumerate(self.names):
            self.lockstep_subscription(Float64MultiArray, ack_topic(n),
                                       lambda m, i=i: self.on_ack(i, m), raw=True)
            if sc.transport == "wrench":
                self.lockstep_subscription(WrenchStamped, wrench_topic(n),
                                           lambda m, i=i: self.on_wrench(i, m))
            else:
                for j in range(5):
                    self.lockstep_subscription(AccelStamped, channel_topic(n, j),
                                               lambda m, i=i, j=j: self.on_channel(i, j, m))
        self.expected_ready = {x.fqn for x in graph.nodes if x.fqn != PLANT}
        self.ready: set[str] = set()
        self.stalls: dict[str, str] = {}
        #: who may command a vehicle, and a second run in the domain (plant_guard.py)
        self.guard = PlantGuard(self)
        self.create_subscription(String, READY, self.on_ready_msg, LATCHED)
        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self.on_diagnostics, LATCHED,
                                 event_callbacks=LATCHED_ONLY)
        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self.guard.on_heartbeat,
                                 DIAGNOSTICS_PERIODIC)
        self.done_pub = self.create_publisher(String, DONE, LATCHED)
        self.started = False
        self.self_ready = False
        #: an end asked for before the first step, held for the recorder: (ok, reason, when)
        self._end_pending: tuple[bool, str | None, float] | None = None
        self.step_started = time.monotonic()
        self.created = time.monotonic()
        self.wall_start = 0.0
        self.step_timer = self.create_timer(0.2, self.check_step_timeout)
        self.intruder_timer = self.create_timer(INTRUDER_CHECK_S, self._intruder_tick)
        self.bar = None
        # serialised straight into template payloads (msgs_adapters.raw): standard types on
        # the wire without building message objects every step
        self.frames = cfg.ros.frames
        self._pose_w = [pose_writer(n, self.frames) for n in self.names]
        self._truth_w = [truth_writer(n, self.frames) for n in self.names]

    # ------------------------------------------------------------------ policy (override)

    def take_ack(self, i: int, ack: Ack) -> None:
        """Follower i's controller acknowledged step ``ack.step``."""
        raise NotImplementedError

    def take_wrench(self, i: int, k: int, tau: np.ndarray) -> None:
        """Follower i's controller sent the body wrench ``tau`` (N, N m) stamped k."""
        raise NotImplementedError

    def take_channel(self, i: int, j: int, k: int, value: float) -> None:
        """Follower i's controller sent channel j's input ``value`` stamped k."""
        raise NotImplementedError

    def on_start(self) -> None:
        """Every node is ready and step 0 is out: start the clock (if any)."""

    def check_running(self) -> None:
        """Every 0.2 s once the run has started: end it if it cannot go on."""

    def after_last_step(self) -> None:
        """The last step has been integrated."""
        self.end_run(True, None)

    def step_latencies(self) -> np.ndarray:
        """Per step: from publishing it to its last answer (s)."""
        return np.zeros(0)

    def policy_diagnostics(self) -> dict[str, str]:
        """The policy's own counters (before the latency percentiles)."""
        return {}

    def follower_diagnostics(self, i: int, name: str) -> dict[str, str]:
        """The policy's own counters of follower i (before the message counts)."""
        return {}

    # ------------------------------------------------------------------ start

    def on_ready(self) -> None:
        self.self_ready = True
        self.maybe_start()

    def on_ready_msg(self, msg: String) -> None:
        node, theirs, at = parse_ready(msg.data)
        if theirs != run_id():
            if node == PLANT:
                self.guard.another_run(theirs, at)
            return
        self.ready.add(node)
        self.maybe_start()

    def maybe_start(self) -> None:
        if self.started or not self.self_ready or not self.expected_ready <= self.ready:
            return
        if time.monotonic() - self.created < START_SETTLE_S:
            return  # the intruder timer calls again: discovery may show another run first
        self.guard.check()
        if self.outcome.done():
            return
        if self.guard.twin_suspected():
            return  # the intruder timer calls again; a second run shows itself meanwhile
        self.started = True
        self.wall_start = time.monotonic()
        self.get_logger().info(f"all {len(self.expected_ready)} nodes ready: running "
                               f"{self.K} steps")
        if sys.stderr.isatty() and self.K >= 5000:
            from tqdm import tqdm

            self.bar = tqdm(total=self.K, desc=self.BAR_DESC, unit="step", unit_scale=True,
                            leave=False, mininterval=0.5)
        self.publish_step()
        self.on_start()

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.message.startswith("stalled"):
                self.stalls[st.name] = st.message
            values = {kv.key: kv.value for kv in st.values}
            if (values.get("final") == "true" and st.level == DiagnosticStatus.ERROR
                    and values.get("run_id", "") == run_id() and st.name in self.needed
                    and not self.outcome.done()):
                # a node the run needs stopped on its own: it is the one to blame
                self.end_run(False, f"{st.name} stopped: {st.message}")

    @property
    def needed(self) -> set[str]:
        """The nodes without which the run cannot go on (every one but the recorder)."""
        return {x.fqn for x in self.graph.nodes if x.role in ("leader", "observer",
                                                               "controller")}

    # ------------------------------------------------------------------ step

    def publish_step(self) -> None:
        k = self.step
        stamp = step_stamp(k, self.dt_ns)
        self.publish(self.clock_pub, Clock(clock=stamp))
        if self.tick_pub is not None:
            self.publish(self.tick_pub, Clock(clock=stamp))
        for pub, msg in self.state_messages(k):
            self.publish(pub, msg)
        self.viewer.publish(k, self.plant.eta)
        self.step_started = time.monotonic()

    def state_messages(self, k: int) -> Iterable[tuple[Any, Any]]:
        """Every vehicle's measured pose (and true state) at step k, each made as it is
        published (the poses go out before the true states are written)."""
        eta, sigma = self.plant.eta, self.plant.sigma
        measured = self.plant.measured()
        for i, pub in enumerate(self.pose_pubs):
            yield pub, pose_to_bytes(k, self.dt_ns, measured[i], self._pose_w[i], self.frames)
        if self.truth_pubs is not None:
            for i, pub in enumerate(self.truth_pubs):
                yield pub, truth_to_bytes(k, self.dt_ns, eta[i], sigma[i], self._truth_w[i],
                                          self.frames)

    def integrate(self) -> None:
        """RK4 from t_k to t_{k+1} with the held inputs."""
        self.plant.step()

    def advance(self, k: int) -> bool:
        """Integrate k -> k+1 and publish step k+1; False once the run has ended (the last
        step, or a singular attitude)."""
        try:
            self.integrate()
        except SingularAttitudeError as exc:
            self.end_run(False, f"step {k}: {exc}")
            return False
        self.step = k + 1
        if self.bar is not None and self.step % 500 == 0:
            self.bar.update(500)
        if self.step >= self.K:
            self.after_last_step()
            return False
        self.publish_step()
        return True

    def on_ack(self, i: int, data: bytes) -> None:
        self.take_ack(i, raw_to_ack(data, self._ack_raw[i]))

    def on_wrench(self, i: int, msg: WrenchStamped) -> None:
        k, tau = msg_to_wrench(msg, self.dt_ns, self.frames, self.names[i])
        self.take_wrench(i, k, tau)

    def on_channel(self, i: int, j: int, msg: AccelStamped) -> None:
        k, value = msg_to_channel(msg, self.dt_ns, j)
        self.take_channel(i, j, k, value)

    def barrier_crossed(self, i: int, ack: Ack) -> str:
        """The stop reason of follower i's acknowledgement that flags a crossing, in the
        engine's words (:func:`~auv_formation.crossings.first_crossing`)."""
        g = self.sc.gains
        v = first_crossing(self.names[i], g.kappa1[i], g.kappa2[i], self.sc.thruster_rows()[i],
                           ack.step, self.dt, ack.e1, ack.e2)
        if v is None:  # the controller flagged what its errors do not show (a bad message)
            return (f"barrier crossed: follower {self.names[i]} (flagged by its controller) at "
                    f"t = {ack.step * self.dt:.2f} s (step {ack.step})")
        return v.describe()

    def reject(self, topic: str, reason: str) -> None:
        super().reject(topic, reason)
        self.guard.rejected(topic, reason)

    # ------------------------------------------------------------------ timeouts / end

    def _intruder_tick(self) -> None:
        self.guard.check()
        if not self.started:
            self.maybe_start()  # a start put off by a twin name or START_SETTLE_S

    def check_step_timeout(self) -> None:
        if self._end_pending is not None:
            self.end_run(*self._end_pending[:2], wait_for_recorder=True)
            return
        if self.started:
            self.check_running()
            return
        if self.outcome.done():
            return
        if time.monotonic() - self.created > self.cfg.ros.discovery_timeout:
            missing = sorted(self.expected_ready - self.ready)
            if not self.self_ready:
                missing.append(f"{PLANT} itself ({', '.join(self._missing_peers())})")
            self.end_run(False, f"start-up timed out after "
                         f"{self.cfg.ros.discovery_timeout:g} s: not ready: "
                         + ", ".join(missing))

    def end_run(self, ok: bool, reason: str | None, wait_for_recorder: bool = False) -> None:
        """End the run: ``done`` for every node, then this node's own end.
        ``wait_for_recorder`` (before the first step): first wait, at most END_WAIT_S, for
        the recorder to be ready, so that the reason reaches the bag."""
        if self.outcome.done():
            return
        if (wait_for_recorder or self._end_pending) and not self.started \
                and self._recorder_not_ready():
            # stopped before the first step (a second run in the domain): its reason must
            # reach the bag, and a recorder that has not matched the latched ``done`` yet
            # would miss it once this process has gone. Wait for its ready message (the
            # step timer calls again), at most END_WAIT_S
            if self._end_pending is None:
                self._end_pending = (ok, reason, time.monotonic())
            return
        self._end_pending = None
        if self.bar is not None:
            self.bar.close()
        self.stop_clock()
        if ok and self.cfg.ros.on_intruder == "report":
            self.guard.check()  # a last look: who published during the run's last 0.25 s
        wall = time.monotonic() - self.wall_start if self.wall_start else 0.0
        doc = {"steps_done": self.step, "ok": ok, "reason": reason, "wall_s": wall,
               "run_id": run_id(), "twin": self.guard.twin_stop,
               **({"ready_at": f"{self.ready_at:.6f}"} if self._ready_sent else {})}
        self.done_pub.publish(String(data=json.dumps(doc)))
        self.finish(ok, reason)

    def flushed_publishers(self) -> list[Any]:
        """``done`` first: it must be delivered before this process may exit."""
        return [self.done_pub, *super().flushed_publishers()]

    def _recorder_not_ready(self) -> bool:
        """Whether this graph has a recorder that has not said it is ready, while there is
        still time to wait for it (END_WAIT_S since the end was asked for)."""
        if RECORDER not in self.expected_ready or RECORDER in self.ready:
            return False
        pending = self._end_pending
        return pending is None or time.monotonic() - pending[2] < END_WAIT_S

    def stop_clock(self) -> None:
        """Stop the policy's clock, if it has one (override)."""

    def on_done(self, doc: dict[str, Any]) -> None:
        """The plant publishes ``done`` itself; nothing to do on receiving it."""

    def on_foreign_done(self, theirs: str, doc: dict[str, Any]) -> None:
        self.guard.on_foreign_done(theirs, doc)

    def role_gives_up(self) -> bool:
        return False

    def waiting_for(self) -> str:
        return "acknowledgements" if self.started else "nodes to be ready"

    def extra_diagnostics(self) -> dict[str, str]:
        out = {"steps": str(self.step), "link_offered": str(self.plant.offered),
               "intruders": "; ".join(f"{w} on {t}" for w, t in sorted(self.guard.intruders)),
               "link_dropped": str(self.plant.dropped),
               "wall_s": f"{time.monotonic() - self.wall_start:.6f}" if self.wall_start else "0",
               **self.policy_diagnostics()}
        lat = self.step_latencies()
        if lat.size:
            for q in (50, 90, 99):
                out[f"step_latency_p{q}_us"] = f"{np.percentile(lat, q) * 1e6:.1f}"
            out["step_latency_max_us"] = f"{lat.max() * 1e6:.1f}"
        for i, n in enumerate(self.names):
            out.update(self.follower_diagnostics(i, n))
            out[f"messages_received:{n}"] = str(int(self.wrenches_received[i]))
            out[f"messages_applied:{n}"] = str(int(self.plant.delivered[i]))
        return out
