"""Virtual leader node: answers each tick k with the reference x0(t_k), x0_dot, x0_ddot
(free-running: each ``/clock`` newer than the last, so any simulator's clock drives it)."""

from __future__ import annotations

from typing import Any

import numpy as np
from nav_msgs.msg import Path
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from auv_formation.leader import leader_references
from auv_formation.ros.base import GraphNode
from auv_formation.ros.topics import (
    CLOCK,
    LEADER,
    LEADER_PATH,
    PATH_SAMPLE_S,
    REFERENCE,
    TICK,
    NodeSpec,
    every,
)
from msgs_adapters import BadMessageError, ns_to_step, stamp_ns
from msgs_adapters.multidof import multidof_to_bytes, multidof_writer
from msgs_adapters.viz import path_to_msg

__all__ = ["LeaderNode"]


class LeaderNode(GraphNode):
    """Publishes the reference on the same time grid the engine uses (one copy of the path)."""

    def __init__(self, cfg: Any, graph: Any, **kwargs: Any) -> None:
        super().__init__(NodeSpec(LEADER, "leader"), cfg, graph, **kwargs)
        self.ref = leader_references(cfg)  # no kernels: this process loads no compiler
        self.pub = self.lockstep_publisher(MultiDOFJointTrajectory, REFERENCE)
        self._w = multidof_writer("leader")  # serialised into a template payload
        self.path_pub = self.lockstep_publisher(Path, LEADER_PATH)
        self.lockstep_subscription(Clock, CLOCK if self.free else TICK, self.on_tick)

    def on_tick(self, msg: Clock) -> None:
        k = ns_to_step(stamp_ns(msg.clock), self.dt_ns, "tick")
        if self.free and k < self.step:
            raise BadMessageError("clock", f"stamp from the past (step {k} < {self.step})")
        if not self.free and k != self.step:
            raise BadMessageError("tick", f"stamp of step {k}, expected step {self.step}")
        if k >= len(self.ref.x0):
            raise BadMessageError("tick", f"step {k} beyond the horizon")
        self.publish(self.pub, self.compute(k))
        if k == 0 or (self.free and self.step == 0):
            n = every(PATH_SAMPLE_S, self.dt_ns * 1e-9)
            steps = np.arange(0, len(self.ref.x0), n)
            self.publish(self.path_pub, path_to_msg(k, self.dt_ns, steps, self.ref.x0[steps]))
        self.step = k + 1
        self.progressed()

    def compute(self, k: int) -> bytes:
        """The reference of step k, from the precomputed time grid (its CDR payload)."""
        r = self.ref
        return multidof_to_bytes(k, self.dt_ns, r.x0[k], r.x0_dot[k], r.x0_ddot[k], self._w)

    def waiting_for(self) -> str:
        return f"{'clock' if self.free else 'tick'} {self.step} from /plant"
