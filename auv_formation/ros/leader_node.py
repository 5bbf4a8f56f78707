"""Virtual leader node: answers each step k with the reference x0(t_k), x0_dot, x0_ddot.

:class:`LockstepLeader` answers ``/lockstep/tick`` k, in order; :class:`FreeLeader` answers
each ``/clock`` newer than the last (so any simulator's clock drives it). Both publish the
planned path once, with their first answer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from nav_msgs.msg import Path
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from auv_formation.leader import leader_references
from auv_formation.ros.base import GraphNode
from auv_formation.ros.timing import FreeRunning
from auv_formation.ros.topics import (
    CLOCK,
    LEADER,
    LEADER_PATH,
    PATH_SAMPLE_S,
    PLANT,
    REFERENCE,
    TICK,
    NodeSpec,
    every,
)
from msgs_adapters import BadMessageError, ns_to_step, stamp_ns
from msgs_adapters.multidof import multidof_to_bytes, multidof_writer
from msgs_adapters.viz import path_to_msg

__all__ = ["FreeLeader", "LeaderNode", "LockstepLeader"]


class LeaderNode(GraphNode):
    """Publishes the reference on the same time grid the engine uses (one copy of the path);
    the timing policy (which clock, which steps) is the subclass's."""

    #: the topic whose stamps say which step to answer
    CLOCK_TOPIC = TICK
    #: the name of that clock in messages
    CLOCK_NAME = "tick"

    def __init__(self, cfg: Any, graph: Any, **kwargs: Any) -> None:
        super().__init__(NodeSpec(LEADER, "leader"), cfg, graph, **kwargs)
        self.ref = leader_references(cfg)  # no kernels: this process loads no compiler
        self.pub = self.lockstep_publisher(MultiDOFJointTrajectory, REFERENCE)
        self._w = multidof_writer("leader")  # serialised into a template payload
        self.path_pub = self.lockstep_publisher(Path, LEADER_PATH)
        self.lockstep_subscription(Clock, self.CLOCK_TOPIC, self.on_tick)

    def admit(self, k: int) -> None:
        """Raise :class:`BadMessageError` unless step k is one to answer now (override)."""
        raise NotImplementedError

    def on_tick(self, msg: Clock) -> None:
        k = ns_to_step(stamp_ns(msg.clock), self.dt_ns, "tick")
        self.admit(k)
        if k >= len(self.ref.x0):
            raise BadMessageError("tick", f"step {k} beyond the horizon")
        first = self.step == 0
        self.publish(self.pub, self.compute(k))
        if first:
            n = every(PATH_SAMPLE_S, self.dt)
            steps = np.arange(0, len(self.ref.x0), n)
            self.publish(self.path_pub, path_to_msg(k, self.dt_ns, steps, self.ref.x0[steps]))
        self.step = k + 1
        self.progressed()

    def compute(self, k: int) -> bytes:
        """The reference of step k, from the precomputed time grid (its CDR payload)."""
        r = self.ref
        return multidof_to_bytes(k, self.dt_ns, r.x0[k], r.x0_dot[k], r.x0_ddot[k], self._w)

    def waiting_for(self) -> str:
        return f"{self.CLOCK_NAME} {self.step} from {PLANT}"


class LockstepLeader(LeaderNode):
    """Answers ``/lockstep/tick`` k only when k is the next step."""

    def admit(self, k: int) -> None:
        if k != self.step:
            raise BadMessageError("tick", f"stamp of step {k}, expected step {self.step}")


class FreeLeader(FreeRunning, LeaderNode):
    """Answers every ``/clock`` not older than the next step (steps in between are skipped)."""

    CLOCK_TOPIC = CLOCK
    CLOCK_NAME = "clock"

    def admit(self, k: int) -> None:
        if k < self.step:
            raise BadMessageError("clock", f"stamp from the past (step {k} < {self.step})")
