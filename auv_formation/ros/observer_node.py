"""Observer node of one follower: pose (and the applied input) in, estimate out.

:class:`LockstepObserver`: step k needs the measured pose of step k and, for k > 0, the
controller's acknowledgement of step k-1 (which carries the input applied from t_{k-1}: what the
Euler step integrates). :class:`FreeObserver`: every pose newer than the last is used on
arrival, with the input of the newest acknowledgement received so far (an older one than k-1 is
counted as stale); a gap of g steps since the previous pose is integrated as one Euler step of g
dt.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from auv_formation.ros.base import GraphNode
from auv_formation.ros.inbox import StepInbox
from auv_formation.ros.timing import FreeRunning
from auv_formation.ros.topics import (
    PLANT,
    NodeSpec,
    ack_topic,
    controller_fqn,
    disturbance_topic,
    estimate_topic,
    observer_fqn,
    pose_topic,
)
from auv_formation.scenario import build_scenario
from auv_formation.stepper import ObserverStepper
from msgs_adapters import BadMessageError, YawUnwrapper
from msgs_adapters.ack import raw_to_applied
from msgs_adapters.multidof import (
    disturbance_to_bytes,
    disturbance_writer,
    multidof_to_bytes,
    multidof_writer,
)
from msgs_adapters.odometry import pose_reader, raw_to_pose
from msgs_adapters.raw import RawReader

__all__ = ["FreeObserver", "LockstepObserver", "ObserverNode"]


class ObserverNode(GraphNode):
    """Runs the configured observer (RSDASO, FDO or FTDO) for one follower; which pose and
    input a step uses is the subclass's timing policy."""

    def __init__(self, cfg: Any, graph: Any, follower: str, **kwargs: Any) -> None:
        super().__init__(NodeSpec(observer_fqn(follower), "observer", follower), cfg, graph,
                         **kwargs)
        sc = build_scenario(cfg, validate_config=False)
        self.row = sc.rows(sc.names.index(follower))
        self.obs = ObserverStepper(self.row)
        self.follower = follower
        self.pub = self.lockstep_publisher(MultiDOFJointTrajectory, estimate_topic(follower))
        self.dist_pub = self.lockstep_publisher(AccelStamped, disturbance_topic(follower))
        self._est_w = multidof_writer(follower)  # serialised into a template payload
        self._dist_w = disturbance_writer()
        #: continuous yaw of the received pose stream (state of the quaternion decoding)
        self.pose_yaw = YawUnwrapper()
        # received as CDR bytes and read at fixed offsets (msgs_adapters.raw): no message
        # objects per step; another layout falls back to the ordinary decoder
        self._pose_raw = pose_reader()
        self._ack_raw = RawReader("std_msgs/msg/Float64MultiArray")
        self.lockstep_subscription(Odometry, pose_topic(follower), self.on_pose, raw=True)
        self.lockstep_subscription(Float64MultiArray, ack_topic(follower), self.on_ack,
                                   raw=True)

    def decode_pose(self, data: bytes, admit: Any) -> tuple[int, np.ndarray]:
        """(step, eta) of a raw pose, refused by ``admit(k)`` before the yaw is unwrapped."""
        return raw_to_pose(data, self.dt_ns, self.pose_yaw, self._pose_raw, admit,
                           self.cfg.ros.frames)

    def on_pose(self, data: bytes) -> None:
        raise NotImplementedError

    def on_ack(self, data: bytes) -> None:
        raise NotImplementedError

    def run_step(self, k: int, eta: np.ndarray, u_eq: np.ndarray | None, h: float) -> None:
        """Compute the estimate of step k and publish it."""
        for pub, msg in self.compute(k, eta, u_eq, h):
            self.publish(pub, msg)
        self.step = k + 1
        self.progressed()

    def compute(self, k: int, eta: np.ndarray, u_eq: np.ndarray | None, h: float
                ) -> Iterable[tuple[Any, Any]]:
        """One Euler step of length ``h`` (s) with the input applied since the previous pose
        (none before the first), then the estimate of step k: the messages to publish
        (estimate, disturbance), each made as it is published (the estimate, which the
        controller waits for, first)."""
        o = self.obs
        if u_eq is not None:
            o.advance(u_eq, h)
        o.output(eta)
        yield self.pub, multidof_to_bytes(k, self.dt_ns, o.x_hat, o.v_hat, o.drift,
                                          self._est_w)
        yield self.dist_pub, disturbance_to_bytes(k, self.dt_ns, o.d_hat, self._dist_w)


class LockstepObserver(ObserverNode):
    """Step k runs once the pose of k and (k > 0) the acknowledgement of k-1 are in."""

    def __init__(self, cfg: Any, graph: Any, follower: str, **kwargs: Any) -> None:
        super().__init__(cfg, graph, follower, **kwargs)
        self.poses: StepInbox[np.ndarray] = StepInbox(pose_topic(follower))
        self.acks: StepInbox[np.ndarray] = StepInbox(ack_topic(follower))
        self.inboxes[pose_topic(follower)] = self.poses

    def on_pose(self, data: bytes) -> None:
        k, eta = self.decode_pose(data, self.poses.admit)
        self.poses.put(k, eta)
        self._advance()

    def on_ack(self, data: bytes) -> None:
        step, u_eq = raw_to_applied(data, self._ack_raw)
        self.acks.put(step, u_eq)
        self._advance()

    def resume(self) -> None:
        self._advance()

    def _advance(self) -> None:
        k = self.step
        while self.poses.has(k) and (k == 0 or self.acks.has(k - 1)):
            eta = self.poses.take(k)
            u_eq = self.acks.take(k - 1) if k > 0 else None
            self.run_step(k, eta, u_eq, self.dt)
            k = self.step

    def waiting_for(self) -> str:
        k = self.step
        need = [] if self.poses.has(k) else [f"pose {k} from {PLANT}"]
        if k > 0 and not self.acks.has(k - 1):
            need.append(f"ack {k - 1} from {controller_fqn(self.follower)}")
        return ", ".join(need) or "nothing"


class FreeObserver(FreeRunning, ObserverNode):
    """Every pose newer than the last is used on arrival, with the newest input received; a
    gap of g steps is one Euler step of g dt."""

    def __init__(self, cfg: Any, graph: Any, follower: str, **kwargs: Any) -> None:
        super().__init__(cfg, graph, follower, **kwargs)
        # newest pose step used, newest (step, u_eq) acknowledged, counters
        self.last_pose_step: int | None = None
        self.latest_ack: tuple[int, np.ndarray] | None = None
        self.stale_inputs = 0
        self.skipped = 0

    def on_pose(self, data: bytes) -> None:
        k, eta = self.decode_pose(data, self._admit_newer)
        self._free_step(k, eta)

    def on_ack(self, data: bytes) -> None:
        step, u_eq = raw_to_applied(data, self._ack_raw)
        if self.latest_ack is None or step > self.latest_ack[0]:
            self.latest_ack = (step, u_eq)

    def _admit_newer(self, k: int) -> None:
        if self.last_pose_step is not None and k <= self.last_pose_step:
            raise BadMessageError("pose", f"stamp from the past (step {k} <= "
                                  f"{self.last_pose_step})", k)

    def _free_step(self, k: int, eta: np.ndarray) -> None:
        """Estimate of step k from the pose of k and the newest input received."""
        if self.last_pose_step is None:
            u_eq, gap = None, 1
        else:
            gap = k - self.last_pose_step
            self.skipped += gap - 1
            if self.latest_ack is None:
                u_eq = np.zeros(5)
                self.stale_inputs += 1
            else:
                if self.latest_ack[0] != k - 1:
                    self.stale_inputs += 1
                u_eq = self.latest_ack[1]
        self.last_pose_step = k
        # one Euler step over the gap (h = dt when no pose was missed)
        self.run_step(k, eta, u_eq, self.dt * gap)

    def extra_diagnostics(self) -> dict[str, str]:
        return {"stale_inputs": str(self.stale_inputs), "skipped_poses": str(self.skipped)}

    def waiting_for(self) -> str:
        return f"a pose newer than step {self.last_pose_step}"
