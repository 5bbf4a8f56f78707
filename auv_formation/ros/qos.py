"""Named QoS profiles (docs/ros.md, "QoS and counting")."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["LATCHED", "LOCKSTEP", "profile"]

#: Counted and lockstep topics: nothing may be lost, whatever the backlog.
LOCKSTEP = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL,
                      durability=DurabilityPolicy.VOLATILE)
#: Run control (ready, done, diagnostics): late joiners still get it.
LATCHED = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def profile(name: str) -> QoSProfile:
    """The profile a :class:`~auv_formation.ros.topics.TopicSpec` names."""
    return {"lockstep": LOCKSTEP, "latched": LATCHED}[name]
