"""A 1 Hz status per node on ``/diagnostics`` (docs/ros.md, "Diagnostics").

Every node publishes, once a second of *steady* (wall) time, a ``diagnostic_msgs/
DiagnosticArray`` with one ``DiagnosticStatus``: ``name`` the node's name, ``hardware_id`` its
follower (or role), ``level`` OK while it steps, WARN when its step has not moved for
:data:`STALL_S` or it refused messages in the last period, ``message`` e.g.
``"step 1234/30000"``, and ``values`` (step, steps_total, sim_time_s, the published /
received / rejected counters, the node's own counters). A steady clock, not simulated time:
simulated time stops when the graph stalls, which is when a status matters most.

These statuses come from a second publisher, VOLATILE (RELIABLE, KEEP_LAST 10, what
diagnostic_aggregator and rqt_runtime_monitor subscribe with). The plant and the recorder
read the final counters with a TRANSIENT_LOCAL subscription, which does not match a VOLATILE
writer, so they never see these: the lockstep and the bag's ``/diagnostics`` stay
independent of wall time. The timer only reads counters.
"""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks

from auv_formation.ros.qos import DIAGNOSTICS_PERIODIC
from auv_formation.ros.topics import DIAGNOSTICS, run_id

__all__ = ["LATCHED_ONLY", "PERIOD_S", "STALL_S", "Heartbeat", "ignore_incompatible"]

#: steady-clock period of the status (s)
PERIOD_S = 1.0
#: no step progress for this long (s, steady clock) after the start is a WARN
STALL_S = 2.0


def ignore_incompatible(_event: Any) -> None:
    """The latched and the periodic /diagnostics endpoints do not match, by design: no
    warning for that."""


#: event callbacks of a TRANSIENT_LOCAL /diagnostics subscription: the periodic writers do not
#: match it, and that is not worth a warning per node
LATCHED_ONLY = SubscriptionEventCallbacks(incompatible_qos=ignore_incompatible)


class Heartbeat:
    """The periodic status of ``node`` (a GraphNode)."""

    def __init__(self, node: Any) -> None:
        self.node = node
        self.pub = node.create_publisher(
            DiagnosticArray, DIAGNOSTICS, DIAGNOSTICS_PERIODIC,
            event_callbacks=PublisherEventCallbacks(incompatible_qos=ignore_incompatible))
        sim = node.cfg.simulation
        self.steps_total = round(sim.duration / sim.dt)
        self.last_step = -1
        self.moved_at = time.monotonic()
        self.last_rejected = 0
        self.sent = 0
        self.timer = node.create_timer(PERIOD_S, self.beat,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def step(self) -> int:
        """The node's step: the next it will produce (the recorder: its newest stamp's)."""
        ns = getattr(self.node, "last_ns", None)
        return int(ns // self.node.dt_ns) if ns is not None else int(self.node.step)

    def status(self) -> DiagnosticStatus:
        node, now, k = self.node, time.monotonic(), self.step()
        if k != self.last_step:
            self.last_step, self.moved_at = k, now
        rejected = sum(node.rejected.values())
        level, message = DiagnosticStatus.OK, f"step {k}/{self.steps_total}"
        idle = now - self.moved_at
        if not node._ready_sent:
            message = f"starting: waiting for {node.waiting_for()}"
        elif idle > STALL_S and node.spec.role != "recorder":
            level = DiagnosticStatus.WARN
            message = (f"no step for {idle:.1f} s at step {k}: waiting for "
                       f"{node.waiting_for()}")
        if rejected > self.last_rejected:
            level = DiagnosticStatus.WARN
            message += f"; refused {rejected - self.last_rejected} messages in the last period"
        self.last_rejected = rejected
        # the run id, and once ready the ready time (s since the epoch): a plant that never got
        # another run's latched ready message still learns of that run's plant from these
        ident = {"run_id": run_id(), **({"ready_at": f"{node.ready_at:.6f}"}
                                        if node._ready_sent else {})}
        values = {"periodic": "true", **ident, "step": str(k),
                  "steps_total": str(self.steps_total),
                  "sim_time_s": f"{k * node.dt_ns * 1e-9:.9g}",
                  **{f"published:{t}": str(n) for t, n in sorted(node.published.items())},
                  **{f"received:{t}": str(n) for t, n in sorted(node.received.items())},
                  "rejected": str(rejected), **node.extra_diagnostics()}
        return DiagnosticStatus(level=level, name=node.spec.fqn, message=message,
                                hardware_id=node.spec.follower or node.spec.role,
                                values=[KeyValue(key=a, value=b) for a, b in values.items()])

    def beat(self) -> None:
        if self.node.outcome.done():
            self.timer.cancel()
            return
        arr = DiagnosticArray()
        # simulated time, as every stamp of the graph (the node's step)
        arr.header.stamp.sec, arr.header.stamp.nanosec = divmod(self.step() * self.node.dt_ns,
                                                                1_000_000_000)
        arr.status = [self.status()]
        self.pub.publish(arr)
        self.sent += 1
