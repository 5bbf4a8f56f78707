"""What every node of the graph shares: the ready/done protocol, counters, diagnostics and
the watchdog that makes sure no node waits forever.

Protocol (docs/ros.md, "Lockstep"): a node publishes its name on ``/lockstep/ready`` once all
its topics are matched; the plant starts when every node is ready; the plant publishes
``/lockstep/done`` when the run ends; each node then publishes its final counters on
``/diagnostics`` and stops. Every wait has a timeout that names what is missing.
"""

from __future__ import annotations

import json
import os
import resource
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import String

from auv_formation.config import ScenarioConfig
from auv_formation.ros.heartbeat import Heartbeat
from auv_formation.ros.node_params import declare_node_parameters
from auv_formation.ros.qos import LATCHED, profile, recorder_profile
from auv_formation.ros.topics import DIAGNOSTICS, DONE, PLANT, READY, Graph, NodeSpec, run_id
from msgs_adapters import BadMessageError

__all__ = ["GraphNode", "RunOutcome", "parse_ready", "ready_message"]


def peak_rss_kb() -> int:
    """Peak resident memory of this process (kB): ``VmHWM`` of /proc/self/status, which is
    per address space (``ru_maxrss`` would report the launcher's peak across fork/exec)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def process_age_s() -> float:
    """Seconds since this process started (from /proc; 0 where it is not available)."""
    try:
        with open("/proc/self/stat") as fh:
            start_ticks = int(fh.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as fh:
            uptime = float(fh.read().split()[0])
        return max(0.0, uptime - start_ticks / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return 0.0


class RunOutcome:
    """How a node's part of the run ended: ``cause`` names the node whose end this one
    followed (the plant, when its ``/lockstep/done`` said the run failed), ``None`` when this
    node stopped on its own; ``at`` is when it decided (``time.monotonic()``, s)."""

    def __init__(self, ok: bool, reason: str | None, steps: int,
                 cause: str | None = None) -> None:
        self.ok, self.reason, self.steps, self.cause = ok, reason, steps, cause
        self.at = time.monotonic()

    def __repr__(self) -> str:
        return (f"RunOutcome(ok={self.ok}, steps={self.steps}, reason={self.reason!r}, "
                f"cause={self.cause!r})")


def ready_message(fqn: str, at: float) -> str:
    """The payload of ``/lockstep/ready`` (JSON): the node's name, its run id and when it
    became ready (``at``, s since the epoch), so that a plant never counts a node of another
    run in the same ROS domain as one of its own, and two plants can tell which run came
    second."""
    return json.dumps({"node": fqn, "run_id": run_id(), "t": at})


def parse_ready(data: str) -> tuple[str, str, float]:
    """(node name, run id, ready time) of a ``/lockstep/ready`` payload; a bare name has run
    id ``""`` and time 0."""
    try:
        doc = json.loads(data)
    except json.JSONDecodeError:
        return data, "", 0.0
    if not isinstance(doc, dict):
        return data, "", 0.0
    try:
        at = float(doc.get("t", 0.0))
    except (TypeError, ValueError):
        at = 0.0
    return str(doc.get("node", "")), str(doc.get("run_id", "")), at


class GraphNode(Node):
    """Base of every node: knows its place in the graph (``spec``) and the scenario."""

    #: how long after the last progress a node gives up on its own (s), beyond step_timeout
    ABANDON_EXTRA = 5.0
    #: whether an awaited step whose only message was refused may be stood in for by the last
    #: good value (lockstep; a free-running node awaits nothing step by step)
    HOLDS_REFUSED = True

    def __init__(self, spec: NodeSpec, cfg: ScenarioConfig, graph: Graph, **kwargs: Any) -> None:
        super().__init__(spec.name, namespace=spec.namespace, **kwargs)
        self.spec, self.cfg, self.graph = spec, cfg, graph
        # read-only start-up parameters and the scenario's mirror (docs/ros.md, "Parameters")
        declare_node_parameters(self, spec.role, cfg)
        #: the step (s, and the same in integer ns: stamps are k * dt_ns): the one copy every
        #: role reads
        self.dt, self.dt_ns = cfg.simulation.dt, cfg.simulation.dt_ns
        self.published: Counter[str] = Counter()
        self.received: Counter[str] = Counter()
        self.rejected: Counter[tuple[str, str]] = Counter()
        self.outcome: Future = Future()
        self.step = 0  # next step this node will produce
        #: per input topic, the inbox whose last good value may stand in for a refused message
        self.inboxes: dict[str, Any] = {}
        self.substituted: Counter[str] = Counter()
        self.after_end = 0  # messages that arrived after this node's part had ended
        self._expected: list[tuple[Any, str, int]] = []  # (endpoint, kind, peers)
        self._ready_sent = False
        self.ready_at = 0.0  # when this node became ready (s since the epoch)
        self.startup_s = 0.0  # process start -> every topic matched (s)
        self._stalled_at: int | None = None
        self._created = time.monotonic()
        self._last_progress = time.monotonic()
        self._ready_pub = self.create_publisher(String, READY, LATCHED)
        self._diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS, LATCHED)
        self.create_subscription(String, DONE, self._on_done, LATCHED)
        self._ready_timer = self.create_timer(0.02, self._check_ready)
        self._watchdog = self.create_timer(0.1, self._check_progress)
        self.heartbeat = Heartbeat(self)  # the 1 Hz status (steady clock)

    # ------------------------------------------------------------------ endpoints

    def lockstep_publisher(self, msg_type: type, topic: str) -> Any:
        """A publisher with its role's QoS (RELIABLE/KEEP_ALL for lockstep topics, see
        :mod:`~auv_formation.ros.qos`); ready waits for all subscribers of the graph."""
        pub = self.create_publisher(msg_type, topic, profile(self.graph.topic(topic).qos))
        self._expected.append((pub, "pub", len(self.graph.topic(topic).subscribers)))
        return pub

    def lockstep_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                              raw: bool = False) -> Any:
        """A RELIABLE/KEEP_ALL subscription (transient-local for static topics) whose
        callback counts and rejects bad messages."""

        seen = self.resolve_topic_name(topic)  # counted under the remapped name, if any

        def guarded(msg: Any) -> None:
            if self.outcome.done():  # counters are final: nothing is taken after the end
                self.after_end += 1
                return
            self.received[seen] += 1
            try:
                callback(msg)
            except BadMessageError as exc:
                self.reject(seen, exc.reason)
                box = self.inboxes.get(topic)
                # only a refused message for a step still awaited may later be stood in for
                # (a stamp from the past or the far future says nothing about that step)
                if (box is not None and exc.step is not None
                        and box.next <= exc.step <= box.next + box.window):
                    box.refused.setdefault(exc.step, time.monotonic())
                    box.refused_reason.setdefault(exc.step, exc.reason)

        sub = self.create_subscription(msg_type, topic, guarded,
                                       recorder_profile(self.graph.topic(topic).qos), raw=raw)
        self._expected.append((sub, "sub", len(self.graph.topic(topic).publishers)))
        return sub

    def publish(self, pub: Any, msg: Any) -> None:
        pub.publish(msg)
        self.published[pub.topic_name] += 1

    def reject(self, topic: str, reason: str) -> None:
        """Count a refused message; its value is never used."""
        self.rejected[(topic, reason)] += 1
        if sum(self.rejected.values()) <= 20:
            self.get_logger().warning(f"rejected a message on {topic}: {reason}")

    def progressed(self) -> None:
        self._last_progress = time.monotonic()
        self._stalled_at = None

    # ------------------------------------------------------------------ ready / done

    def _missing_peers(self) -> list[str]:
        out = []
        relaxed = self.peers_relaxed(time.monotonic() - self._created)
        for ep, kind, peers in self._expected:
            if relaxed:
                peers = min(peers, 1)
            if kind == "pub":
                have = ep.get_subscription_count()
                what = "subscriber"
            else:
                have = self.count_publishers(ep.topic_name)
                what = "publisher"
            if have < peers:
                out.append(f"{ep.topic_name} ({have}/{peers} {what}s)")
        return out

    def _check_ready(self) -> None:
        if self._ready_sent:
            return
        missing = self._missing_peers()
        if not missing:
            self.startup_s = process_age_s()
            self._ready_sent = True
            self.ready_at = time.time()
            self._ready_timer.cancel()
            self.resend_ready()
            self.on_ready()
            return
        if time.monotonic() - self._created > self.cfg.ros.discovery_timeout:
            server = os.environ.get("ROS_DISCOVERY_SERVER", "").strip()
            hint = (f" (ROS_DISCOVERY_SERVER={server}: is that discovery server running and "
                    "reachable?)" if server else "")
            self.finish(False, f"discovery timed out after "
                        f"{self.cfg.ros.discovery_timeout:g} s; not matched: "
                        + ", ".join(missing) + "; " + self._unseen_nodes() + hint)

    def _unseen_nodes(self) -> str:
        """Which nodes of the graph discovery does not show at all, for the discovery
        timeout's message: a node not in the ROS graph has not started or not been
        discovered; one in it whose topics are unmatched has not created them, or their
        discovery has not completed."""
        try:
            seen = {(ns.rstrip("/") + "/" + name) for name, ns
                    in self.get_node_names_and_namespaces()}
        except Exception:  # a context already shut down: say nothing rather than fail
            return "nodes in the ROS graph: unknown"
        unseen = [n.fqn for n in self.graph.nodes
                  if n.fqn != self.spec.fqn and n.fqn not in seen]
        if not unseen:
            return "every node of the graph is in the ROS graph"
        return "not in the ROS graph: " + ", ".join(unseen)

    def resend_ready(self) -> None:
        """Publish this node's ready message (once ready): its name, run id and ready time."""
        self._ready_pub.publish(String(data=ready_message(self.spec.fqn, self.ready_at)))

    def peers_relaxed(self, age_s: float) -> bool:
        """Whether, ``age_s`` seconds after its creation, this node is ready with one peer
        per endpoint instead of every peer the graph names (override: free-running nodes
        after a grace, see :class:`~auv_formation.ros.timing.FreeRunning`)."""
        return False

    def on_ready(self) -> None:
        """Called once this node's topics are all matched (override)."""

    def _on_done(self, msg: String) -> None:
        try:
            doc = json.loads(msg.data)
        except json.JSONDecodeError:
            self.reject(DONE, "not JSON")
            return
        ours, theirs = run_id(), str(doc.get("run_id", ""))
        if ours and theirs != ours:  # a second graph in this ROS domain ended its run
            self.reject(DONE, "from another run")
            self.on_foreign_done(theirs, doc)
            return
        self.on_done(doc)

    def on_foreign_done(self, theirs: str, doc: dict[str, Any]) -> None:
        """Another run's plant (run id ``theirs``) ended its run with ``doc``: refused above;
        override to learn from it (the plant: its guard's ``PlantGuard.on_foreign_done``)."""

    def on_done(self, doc: dict[str, Any]) -> None:
        """The plant ended the run (override to do more before finishing)."""
        ok = bool(doc.get("ok"))
        self.finish(ok, None if ok else f"the plant ended the run: {doc.get('reason')}",
                    cause=None if ok else PLANT)

    # ------------------------------------------------------------------ watchdog

    def waiting_for(self) -> str:
        """What this node is waiting for right now (override)."""
        return "nothing"

    def resume(self) -> None:
        """Try to make progress with what the inboxes hold (override)."""

    def _substitute_refused(self) -> None:
        """Hold the last good value for an awaited step whose only message was refused."""
        if not self.HOLDS_REFUSED:  # nothing is awaited step by step
            return
        now, grace = time.monotonic(), 0.2 * self.cfg.ros.step_timeout
        changed = False
        for topic, box in self.inboxes.items():
            k = box.next
            if box.cannot_substitute(k, now, grace):
                self.unrecoverable(topic, k, box.refused_reason.get(k, "refused"))
                return
            if box.substitute_due(k, now, grace):
                box.put(k, box.last)
                self.substituted[topic] += 1
                self.get_logger().warning(f"{topic}: step {k} had only a refused message; "
                                          "holding the last good value")
                changed = True
        if changed:
            self.resume()

    def unrecoverable(self, topic: str, step: int, reason: str) -> None:
        """An awaited step's only message was refused and nothing can stand in for it
        (override: the plant ends the run; the other nodes wait for it to)."""

    def _check_progress(self) -> None:
        if self.outcome.done() or not self._ready_sent:
            return
        self._substitute_refused()
        idle = time.monotonic() - self._last_progress
        # before the first step the whole graph may still be discovering itself
        timeout = self.cfg.ros.step_timeout if self.step > 0 else self.cfg.ros.discovery_timeout
        if idle > 0.5 * timeout and self._stalled_at != self.step:
            self._stalled_at = self.step
            self.send_diagnostics(final=False, level=DiagnosticStatus.WARN,
                                  message=f"stalled at step {self.step}: waiting for "
                                          f"{self.waiting_for()}")
        if idle > timeout + self.ABANDON_EXTRA and self.role_gives_up():
            self.finish(False, f"no progress for {idle:.1f} s at step {self.step}; waiting "
                        f"for {self.waiting_for()} (did the plant stop?)")

    def role_gives_up(self) -> bool:
        """Whether this node ends itself when starved (the plant ends runs instead)."""
        return True

    # ------------------------------------------------------------------ diagnostics / end

    def extra_diagnostics(self) -> dict[str, str]:
        """Role-specific counters (override)."""
        return {}

    def send_diagnostics(self, final: bool, level: int = DiagnosticStatus.OK,
                         message: str = "") -> None:
        values = {"final": str(final).lower(), "step": str(self.step), "run_id": run_id(),
                  **{f"published:{t}": str(n) for t, n in sorted(self.published.items())},
                  **{f"received:{t}": str(n) for t, n in sorted(self.received.items())},
                  **{f"rejected:{t}:{r}": str(n) for (t, r), n in sorted(self.rejected.items())},
                  **{f"substituted:{t}": str(n) for t, n in sorted(self.substituted.items())},
                  "peak_rss_kb": str(peak_rss_kb()),
                  "startup_s": f"{self.startup_s:.3f}",
                  **self.extra_diagnostics()}
        arr = DiagnosticArray()
        arr.header.stamp.sec, arr.header.stamp.nanosec = divmod(self.step * self.dt_ns,
                                                                1_000_000_000)
        arr.status = [DiagnosticStatus(
            level=level, name=self.spec.fqn, message=message, hardware_id=self.spec.role,
            values=[KeyValue(key=k, value=v) for k, v in values.items()])]
        self._diag_pub.publish(arr)

    def finish(self, ok: bool, reason: str | None, cause: str | None = None) -> None:
        """End this node's part: final diagnostics, flush, resolve :attr:`outcome`
        (``cause``: the node whose end this one follows, see :class:`RunOutcome`)."""
        if self.outcome.done():
            return
        outcome = RunOutcome(ok, reason, self.step, cause)
        level = DiagnosticStatus.OK if ok else DiagnosticStatus.ERROR
        self.send_diagnostics(final=True, level=level, message=reason or "ok")
        self.flush_publishers()
        self.outcome.set_result(outcome)

    def flushed_publishers(self) -> list[Any]:
        """The publishers :meth:`flush_publishers` waits for, in order (override to add)."""
        pubs = [ep for ep, kind, _ in self._expected if kind == "pub"]
        return [*pubs, self._diag_pub, self._ready_pub]

    def flush_publishers(self, timeout_s: float = 3.0) -> None:
        """Wait (bounded) until every reliable publisher's samples are acknowledged."""
        deadline = time.monotonic() + timeout_s
        for pub in self.flushed_publishers():
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
            except Exception:
                break
