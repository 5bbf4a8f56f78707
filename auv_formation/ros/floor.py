"""The bare-DDS floor of the graph, for the benchmark: the same nodes, topics, message types,
QoS and lockstep pattern, but callbacks that do no computation. Each node restamps prebuilt
messages; inputs are read for their stamp only. The controller "fires" on 7 steps out of 10
(the paper scenario sends a wrench on 66-71 % of the steps), so the traffic is comparable.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from auv_formation.ros.controller_node import ControllerNode
from auv_formation.ros.leader_node import LeaderNode
from auv_formation.ros.observer_node import ObserverNode
from auv_formation.ros.plant_node import PlantNode
from msgs_adapters import (
    Ack,
    ack_to_msg,
    disturbance_to_msg,
    estimate_to_msg,
    ns_to_step,
    pose_to_msg,
    reference_to_msg,
    stamp_ns,
    step_stamp,
    truth_to_msg,
    wrench_to_msg,
)

__all__ = ["FloorController", "FloorLeader", "FloorObserver", "FloorPlant", "fires"]

_V = np.linspace(0.1, 0.5, 5)
_ZERO = np.zeros(5)


def fires(k: int) -> bool:
    """The floor controller's fixed event pattern: 70 % of the steps."""
    return k % 10 < 7


def _stamped(msg: Any, k: int, dt_ns: int) -> Any:
    step_stamp(k, dt_ns, msg.header.stamp)
    return msg


def _step_of(msg: Any, dt_ns: int) -> int:
    return ns_to_step(stamp_ns(msg.header.stamp), dt_ns)


class FloorLeader(LeaderNode):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        self._msg = reference_to_msg(0, self.dt_ns, _V, _V, _V)

    def compute(self, k: int) -> MultiDOFJointTrajectory:
        return _stamped(self._msg, k, self.dt_ns)


class FloorObserver(ObserverNode):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        self._msg = estimate_to_msg(0, self.dt_ns, self.follower, _V, _V, _V)
        self._dist_msg = disturbance_to_msg(0, self.dt_ns, _V)

    def on_pose(self, msg: Odometry) -> None:
        self.poses.put(_step_of(msg, self.dt_ns), _ZERO)
        self._advance()

    def on_ack(self, msg: Float64MultiArray) -> None:
        self.acks.put(int(msg.data[0]), _ZERO)
        self._advance()

    def compute(self, k: int, eta: np.ndarray, u_eq: np.ndarray | None, gap: int = 1
                ) -> list[tuple[Any, Any]]:
        return [(self.pub, _stamped(self._msg, k, self.dt_ns)),
                (self.dist_pub, _stamped(self._dist_msg, k, self.dt_ns))]


class FloorController(ControllerNode):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        self._wrench = wrench_to_msg(0, self.dt_ns, self.follower, _V)
        self._ack = ack_to_msg(Ack(0, 0, 0, 0, *([_V] * 6)))

    def on_pose(self, msg: Odometry) -> None:
        self.poses.put(_step_of(msg, self.dt_ns), _ZERO)
        self._advance()

    def on_estimate(self, msg: MultiDOFJointTrajectory) -> None:
        self.estimates.put(_step_of(msg, self.dt_ns), (_ZERO, _ZERO))
        self._advance()

    def on_reference(self, msg: MultiDOFJointTrajectory) -> None:
        self.refs.put(_step_of(msg, self.dt_ns), (_ZERO, _ZERO, _ZERO))
        self._advance()

    def compute(self, k: int, *_: Any) -> list[tuple[Any, Any]]:
        out: list[tuple[Any, Any]] = []
        fired = fires(k) or k == 0
        if fired:
            out.append((self.wrench_pub, _stamped(self._wrench, k, self.dt_ns)))
            self.sent += 1
        data = self._ack.data
        data[0], data[1], data[2] = float(k), 31.0 if fired else 0.0, float(self.sent)
        out.append((self.ack_pub, self._ack))
        return out


class FloorPlant(PlantNode):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        self._poses = [pose_to_msg(0, self.dt_ns, n, _V) for n in self.names]
        self._truth = [truth_to_msg(0, self.dt_ns, n, _V, _V) for n in self.names]

    def state_messages(self, k: int) -> list[tuple[Any, Any]]:
        out = [(p, _stamped(m, k, self.dt_ns)) for p, m in zip(self.pose_pubs, self._poses,
                                                               strict=True)]
        if self.truth_pubs is not None:
            out += [(p, _stamped(m, k, self.dt_ns))
                    for p, m in zip(self.truth_pubs, self._truth, strict=True)]
        return out

    def integrate(self) -> None:
        """No dynamics in the floor."""

    def on_ack(self, i: int, msg: Float64MultiArray) -> None:
        d = msg.data
        self.acks[i].put(int(d[0]), Ack(int(d[0]), int(d[1]), int(d[2]), 0, *([_ZERO] * 6)))
        self.try_advance()

    def on_wrench(self, i: int, msg: WrenchStamped) -> None:
        self.inputs[i].put(_step_of(msg, self.dt_ns), _ZERO)
        self.wrenches_received[i] += 1
        self.try_advance()
