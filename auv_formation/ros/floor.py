"""The bare-DDS floor of the graph, for the benchmark: the same nodes, topics, message types, QoS
and lockstep pattern (lockstep only: each subclasses its role's lockstep class), but callbacks
that do no computation. Each node restamps prebuilt payloads with the same raw writers the stack
uses; inputs (raw bytes, as in the stack) are read for their stamp only. The controller "fires"
on 7 steps out of 10 (the paper scenario sends a wrench on 66-71 % of the steps), so the traffic
is comparable.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped

from auv_formation.ros.controller_node import LockstepController
from auv_formation.ros.leader_node import LockstepLeader
from auv_formation.ros.observer_node import LockstepObserver
from auv_formation.ros.plant_lockstep import LockstepPlant
from msgs_adapters import Ack, ns_to_step, stamp_ns
from msgs_adapters.ack import ack_to_bytes
from msgs_adapters.columns import layout
from msgs_adapters.multidof import disturbance_to_bytes, multidof_to_bytes
from msgs_adapters.odometry import pose_to_bytes, truth_to_bytes
from msgs_adapters.raw import stamp_of
from msgs_adapters.wrench import wrench_to_bytes

__all__ = ["FloorController", "FloorLeader", "FloorObserver", "FloorPlant", "fires"]

_V = np.linspace(0.1, 0.5, 5)
_ZERO = np.zeros(5)


def fires(k: int) -> bool:
    """The floor controller's fixed event pattern: 70 % of the steps."""
    return k % 10 < 7


def _step_of(msg: Any, dt_ns: int) -> int:
    if isinstance(msg, bytes):  # a raw subscription (as the stack's)
        return ns_to_step(stamp_of(msg), dt_ns)
    return ns_to_step(stamp_ns(msg.header.stamp), dt_ns)


_ACK_HEAD = None


def _ack_fields(data: bytes) -> tuple[float, float, float]:
    """step, fired mask, wrench seq of a raw acknowledgement (its first three values)."""
    global _ACK_HEAD
    if _ACK_HEAD is None:
        w = layout("std_msgs/msg/Float64MultiArray", data)
        _ACK_HEAD = (4 + w.doubles[0][0], struct.Struct("<3d"))
    off, s = _ACK_HEAD
    return s.unpack_from(data, off)


class FloorLeader(LockstepLeader):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        multidof_to_bytes(0, self.dt_ns, _V, _V, _V, self._w)

    def compute(self, k: int) -> bytes:
        return self._w.pack(k * self.dt_ns)


class FloorObserver(LockstepObserver):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        multidof_to_bytes(0, self.dt_ns, _V, _V, _V, self._est_w)
        disturbance_to_bytes(0, self.dt_ns, _V, self._dist_w)

    def on_pose(self, msg: bytes) -> None:
        self.poses.put(_step_of(msg, self.dt_ns), _ZERO)
        self._advance()

    def on_ack(self, msg: bytes) -> None:
        self.acks.put(int(_ack_fields(msg)[0]), _ZERO)
        self._advance()

    def compute(self, k: int, eta: np.ndarray, u_eq: np.ndarray | None, h: float
                ) -> list[tuple[Any, Any]]:
        ns = k * self.dt_ns
        return [(self.pub, self._est_w.pack(ns)), (self.dist_pub, self._dist_w.pack(ns))]


class FloorController(LockstepController):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        wrench_to_bytes(0, self.dt_ns, _V, self._wrench_w)
        ack_to_bytes(Ack(0, 0, 0, 0, *([_V] * 6)), self._ack_w)

    def on_pose(self, msg: bytes) -> None:
        self.poses.put(_step_of(msg, self.dt_ns), _ZERO)
        self._advance()

    def on_estimate(self, msg: bytes) -> None:
        self.estimates.put(_step_of(msg, self.dt_ns), (_ZERO, _ZERO, _ZERO))
        self._advance()

    def on_reference(self, msg: bytes) -> None:
        self.refs.put(_step_of(msg, self.dt_ns), (_ZERO, _ZERO, _ZERO))
        self._advance()

    def compute(self, k: int, *_: Any) -> list[tuple[Any, Any]]:
        out: list[tuple[Any, Any]] = []
        fired = fires(k) or k == 0
        if fired:
            out.append((self.wrench_pub, self._wrench_w.pack(k * self.dt_ns)))
            self.sent += 1
        v = self._ack_w.values
        v[0], v[1], v[2] = float(k), 31.0 if fired else 0.0, float(self.sent)
        out.append((self.ack_pub, self._ack_w.pack()))
        return out


class FloorPlant(LockstepPlant):
    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        for w in self._pose_w:
            pose_to_bytes(0, self.dt_ns, _V, w)
        for w in self._truth_w:
            truth_to_bytes(0, self.dt_ns, _V, _V, w)

    def state_messages(self, k: int) -> list[tuple[Any, Any]]:
        ns = k * self.dt_ns
        out = [(p, w.pack(ns)) for p, w in zip(self.pose_pubs, self._pose_w, strict=True)]
        if self.truth_pubs is not None:
            out += [(p, w.pack(ns)) for p, w in zip(self.truth_pubs, self._truth_w, strict=True)]
        return out

    def integrate(self) -> None:
        """No dynamics in the floor."""

    def on_ack(self, i: int, msg: bytes) -> None:
        d = _ack_fields(msg)
        self.acks[i].put(int(d[0]), Ack(int(d[0]), int(d[1]), int(d[2]), 0, *([_ZERO] * 6)))
        self.try_advance()

    def on_wrench(self, i: int, msg: WrenchStamped) -> None:
        self.inputs[i].put(_step_of(msg, self.dt_ns), _ZERO)
        self.wrenches_received[i] += 1
        self.try_advance()
