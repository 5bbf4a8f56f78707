"""The plant's side of who may command a vehicle: it asks DDS who publishes on the topics it
obeys, hands the endpoint lists to the pure rules of :mod:`~auv_formation.ros.guard`, and
stops (``ros.on_intruder: stop``) or reports (``report``) what they find: an intruder, a twin
node name with live evidence of a second run, or the plant of another run id in the domain.
DDS here has no security plugin: this is a check, not a protection; see README "Security".
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

from auv_formation.ros import guard
from auv_formation.ros.topics import PLANT, run_id

__all__ = ["PlantGuard"]


def _domain() -> str:
    return os.environ.get("ROS_DOMAIN_ID", "0") or "0"


class PlantGuard:
    """The intruder and twin checks of plant node ``node`` (a PlantNode: its graph, config,
    logger and ``end_run``)."""

    def __init__(self, node: Any) -> None:
        self.node = node
        #: (node, topic) -> first seen: publishers on topics the plant obeys that the graph
        #: does not name (ros.on_intruder decides whether that stops the run)
        self.intruders: dict[tuple[str, str], float] = {}
        self.unnamed: dict[tuple[str, str], float] = {}  # (gid, topic) -> first seen
        self.foreign_stamp_at: dict[str, float] = {}  # topic -> last stamp out of our window
        self.twin_seen: dict[str, float] = {}  # topic -> first twin name before the start
        self.other_runs: dict[str, float] = {}  # run id -> when its plant was ready
        #: whether this plant ends (or ended) its run because of another run in the domain
        #: (its ``done`` says so, with its ready time, for that run's plant to read)
        self.twin_stop = False
        self.obeyed = guard.obeyed_topics(node.graph.subscribed_by(PLANT),
                                          node.resolve_topic_name)

    def _endpoints(self, topic: str) -> list[guard.Endpoint]:
        return guard.endpoints(self.node.get_publishers_info_by_topic(topic))

    def _stop_or_report(self, what: str, twin: bool = False) -> bool:
        """End the run with ``what`` (True) or log it and go on (False), as configured;
        ``twin``: the stop is for a second run in the domain."""
        if self.node.cfg.ros.on_intruder == "stop":
            self.twin_stop = self.twin_stop or twin
            self.node.end_run(False, what + " (ros.on_intruder: stop)")
            return True
        self.node.get_logger().error(what + "; going on (ros.on_intruder: report)")
        return False

    def rejected(self, topic: str, reason: str) -> None:
        """The plant refused a message on ``topic``: one stamped out of this run's window of
        steps is evidence of a second run."""
        if reason.startswith("stamp from the"):
            self.foreign_stamp_at[topic] = time.monotonic()

    def check(self) -> None:
        """Every publisher on a wrench / channel / ack topic must be the controller the graph
        names for it (:func:`~auv_formation.ros.guard.intruders`)."""
        if self.node.outcome.done():
            return
        now = time.monotonic()
        for topic, allowed in self.obeyed:
            eps = self._endpoints(topic)
            if self._twin_graph(topic, eps, now):
                return
            self.unnamed = guard.note_unnamed(eps, topic, self.unnamed, now)
            for who in guard.intruders(eps, topic, allowed, self.unnamed, now):
                if (who, topic) in self.intruders:
                    continue
                self.intruders[(who, topic)] = now
                what = (f"intruder: node {who} publishes on {topic}, which only "
                        f"{', '.join(sorted(allowed))} may command")
                other = self._another_run_known()
                if other:  # most likely a node of that run, not yet named by discovery
                    what = (f"another run shares ROS_DOMAIN_ID {_domain()}: the plant of run "
                            f"{other} is there too, and {what}; give each run its own "
                            "ROS_DOMAIN_ID")
                if self._stop_or_report(what, twin=bool(other)):
                    return

    def _twin_graph(self, topic: str, eps: list[guard.Endpoint], now: float) -> bool:
        """Two publishers under one of our node names on a topic the plant obeys, with live
        evidence (:func:`~auv_formation.ros.guard.twins_live`): a second run of this graph
        shares the ROS domain, and each run would take the other's wrenches and poses. Stop
        (or report) with a message that says so; return True if stopped."""
        twins = guard.twins_live(eps, self.foreign_stamp_at.get(topic), now)
        if not twins or (twins[0], topic) in self.intruders:
            return False
        self.intruders[(twins[0], topic)] = now
        return self._stop_or_report(
            f"another run shares ROS_DOMAIN_ID {_domain()}: {len(guard.named(eps))} "
            f"publishers on {topic} are named {', '.join(twins)}, which this graph runs once; "
            "give each run its own ROS_DOMAIN_ID", twin=True)

    def twin_suspected(self) -> bool:
        """Before the first step: a twin controller name on a topic the plant obeys, seen for
        less than TWIN_SETTLE_S (:func:`~auv_formation.ros.guard.twin_pending`)."""
        now = time.monotonic()
        for topic, _ in self.obeyed:
            eps = self._endpoints(topic)
            if guard.twin_names(eps):
                first = self.twin_seen.setdefault(topic, now)
                if guard.twin_pending(eps, first, now):
                    return True
        return False

    def another_run(self, theirs: str, at: float) -> None:
        """The plant of another run (id ``theirs``, ready at ``at``) is in this ROS domain: a
        second run of the graph, whose nodes take this run's poses and wrenches. The run that
        became ready second stops at once, stepping or not (ties go by run id); the first
        goes on, and stops too only if the second's messages reach it (:meth:`_twin_graph`),
        saying so in its ``done`` with its ready time, from which a second that has not heard
        of it otherwise learns that it came second
        (:meth:`on_foreign_done`)."""
        node = self.node
        if theirs in self.other_runs or node.outcome.done():
            return
        self.other_runs[theirs] = at
        what = (f"another run shares ROS_DOMAIN_ID {_domain()}: the plant of run "
                f"{theirs or '(no id)'} is there too, and each run would take the other's "
                "poses and wrenches; give each run its own ROS_DOMAIN_ID")
        mine = node.ready_at if node._ready_sent else time.time()
        if (mine, run_id()) > (at, theirs):  # this run came second
            self.twin_stop = True
            node.end_run(False, what + (f" (this run stopped at step {node.step})"
                                        if node.started else " (stopped before the first step)"),
                         wait_for_recorder=True)
        else:
            node.get_logger().warning(what + f"; that run came second and stops itself; this "
                                      f"one (at step {node.step}) goes on unless its messages "
                                      "reach it")
            if node._ready_sent:
                # a fresh copy of our ready message for the newcomer: its copy of the latched
                # one comes by late-joiner replay, which has been seen to take longer than a
                # whole composed run on a loaded machine (the second then never stopped)
                node.resend_ready()

    def on_foreign_done(self, theirs: str, doc: dict[str, Any]) -> None:
        """Another run's plant (run id ``theirs``) ended its run with ``doc``: one that stopped
        because it found a second run in the domain (``twin``) and says when it became ready
        is a third channel beside its latched ready message and its heartbeat, for a run
        that became ready second without either reaching it in time (under load discovery
        has been seen to deliver the first run's stop before its ready message: the first,
        reached by this run's messages, stopped, and this one, which came second, ran on).
        The rule is :meth:`another_run`'s."""
        node = self.node
        # always said (the plant's rejection log stops after 20 lines): a twin run that ran
        # on although another's plant had ended for it left no trace of whether this came in
        node.get_logger().warning(
            f"the plant of run {theirs or '(no id)'} ended its run (twin: {doc.get('twin')}, "
            f"ready at {doc.get('ready_at')}; this plant ready at "
            f"{f'{node.ready_at:.6f}' if node._ready_sent else '(not yet)'}, known runs "
            f"{sorted(self.other_runs) or 'none'})")
        if doc.get("twin") is True:
            self._heard_of(theirs, doc.get("ready_at"))

    def _heard_of(self, theirs: str, ready_at: Any) -> None:
        """Another run's plant said when it became ready (``ready_at``, s since the epoch, as
        its messages write it): :meth:`another_run` if that is a finite time."""
        try:
            at = float(ready_at)
        except (TypeError, ValueError):
            return
        if math.isfinite(at):
            self.another_run(theirs, at)

    def _another_run_known(self) -> str:
        """The id of another run whose plant is in this domain ('' if none): one whose ready
        message came in, or a second node named like our plant in the ROS graph."""
        if self.other_runs:
            return next(iter(self.other_runs)) or "(no id)"
        mine = (self.node.get_name(), self.node.get_namespace())
        names = self.node.get_node_names_and_namespaces()
        return "(id not yet known)" if names.count(mine) > 1 else ""

    def on_heartbeat(self, msg: Any) -> None:
        """Periodic ``/diagnostics`` (a DiagnosticArray read VOLATILE; docs/ros.md,
        "Diagnostics"), read for one thing: another run's plant, heard on its heartbeat, a
        second channel beside its latched ready message (whose late-joiner delivery has been
        seen to fail under load, both plants then stepping unaware of each other). Nothing
        else here reads them: results do not depend on wall time."""
        for st in msg.status:
            if st.name != PLANT:
                continue
            values = {kv.key: kv.value for kv in st.values}
            theirs = values.get("run_id", "")
            if theirs and theirs != run_id() and "ready_at" in values:
                self._heard_of(theirs, values["ready_at"])
