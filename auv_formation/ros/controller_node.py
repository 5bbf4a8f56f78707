"""Controller node of one follower: law (23) + event trigger; the wrench is published only at steps
where the trigger fires, then a per-step acknowledgement.

:class:`LockstepController`: step k waits for the pose, the estimate and the reference of step
k. :class:`FreeController`: step k runs as soon as the pose and the estimate of step k are both
in, with the newest reference received (one older than k is counted as stale); a step is
computed at most once and steps whose pair never completes are skipped. A reference that stays
older than the pose for more than ``ros.step_timeout`` of simulated time (the poses go on, the
leader does not answer: it died or hangs) stops the controller, naming the leader, instead of
holding a frozen reference for ever.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from geometry_msgs.msg import AccelStamped, WrenchStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from auv_formation.ros.base import GraphNode
from auv_formation.ros.inbox import StepInbox
from auv_formation.ros.timing import FreeRunning
from auv_formation.ros.topics import (
    LEADER,
    PLANT,
    REFERENCE,
    NodeSpec,
    ack_topic,
    channel_topic,
    controller_fqn,
    estimate_topic,
    observer_fqn,
    pose_topic,
    thrusters_topic,
    wrench_topic,
)
from auv_formation.scenario import build_scenario
from auv_formation.stepper import ControllerStepper
from msgs_adapters import (
    BadMessageError,
    YawUnwrapper,
    channel_to_msg,
)
from msgs_adapters.ack import FLAG_VIOLATION, ack_fields_to_bytes, ack_writer, mask_of
from msgs_adapters.multidof import raw_to_estimate, raw_to_reference
from msgs_adapters.odometry import pose_reader, raw_to_pose
from msgs_adapters.raw import RawReader
from msgs_adapters.wrench import wrench_to_bytes, wrench_writer

__all__ = ["ControllerNode", "FreeController", "LockstepController"]


def thrust_message(thrust: Any, names: tuple[str, ...]) -> Float64MultiArray:
    """The thruster commands (N) as a Float64MultiArray, one labelled dimension."""
    from std_msgs.msg import MultiArrayDimension

    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=",".join(names), size=len(names),
                                          stride=len(names))]
    msg.data = [float(v) for v in thrust]
    return msg


class ControllerNode(GraphNode):
    """Runs :func:`~auv_formation.event_controller.control_step` for one follower; when a
    step runs, and with which inputs, is the subclass's timing policy."""

    def __init__(self, cfg: Any, graph: Any, follower: str, **kwargs: Any) -> None:
        super().__init__(NodeSpec(controller_fqn(follower), "controller", follower), cfg,
                         graph, **kwargs)
        sc = build_scenario(cfg, validate_config=False)
        self.row = sc.rows(sc.names.index(follower))
        self.follower = follower
        self.ctl = ControllerStepper(self.row)
        self.sent = 0  # wrench (or channel) messages sent
        self.updates = np.zeros(5, dtype=np.int64)  # trigger events per channel
        self._wrench_mode, self._frames = cfg.transport.mode == "wrench", cfg.ros.frames
        self.violations = 0
        if cfg.transport.mode == "wrench":
            self.wrench_pub = self.lockstep_publisher(WrenchStamped, wrench_topic(follower))
        else:
            self.channel_pubs = [self.lockstep_publisher(AccelStamped, channel_topic(follower, j))
                                 for j in range(5)]
        #: per-thruster commands (std_msgs/Float64MultiArray, N), with every wrench
        self.thrust_pub = None
        if cfg.transport.mode == "wrench" and cfg.thrusters.enabled:
            from auv_formation.config.thrusters import follower_layouts

            self.thrust_pub = self.lockstep_publisher(Float64MultiArray,
                                                      thrusters_topic(follower))
            self.thruster_names = follower_layouts(cfg)[sc.names.index(follower)].names
        self.ack_pub = self.lockstep_publisher(Float64MultiArray, ack_topic(follower))
        # serialised into template payloads (msgs_adapters.raw)
        self._ack_w = ack_writer()
        self._wrench_w = wrench_writer(follower, cfg.ros.frames)
        #: continuous yaw of each received stream (state of the quaternion decoding)
        self.pose_yaw, self.estimate_yaw, self.ref_yaw = (YawUnwrapper() for _ in range(3))
        # received as CDR bytes and read at fixed offsets (msgs_adapters.raw)
        self._raw = {"pose": pose_reader(), **{k: RawReader(
            "trajectory_msgs/msg/MultiDOFJointTrajectory") for k in ("estimate", "reference")}}
        self.lockstep_subscription(Odometry, pose_topic(follower), self.on_pose, raw=True)
        self.lockstep_subscription(MultiDOFJointTrajectory, estimate_topic(follower),
                                   self.on_estimate, raw=True)
        self.lockstep_subscription(MultiDOFJointTrajectory, REFERENCE, self.on_reference,
                                   raw=True)

    # ------------------------------------------------------------------ decoding

    def admitter(self, kind: str) -> Callable[[int], None]:
        """What refuses a stamp of input ``kind`` (pose, estimate, reference) before the
        decoders update their state (override)."""
        raise NotImplementedError

    def take(self, kind: str, k: int, value: Any) -> None:
        """Hold a decoded input of step k and run what can run (override)."""
        raise NotImplementedError

    def on_pose(self, data: bytes) -> None:
        k, eta = raw_to_pose(data, self.dt_ns, self.pose_yaw, self._raw["pose"],
                             self.admitter("pose"), self.cfg.ros.frames)
        self.take("pose", k, eta)

    def on_estimate(self, data: bytes) -> None:
        k, x_hat, v_hat, drift = raw_to_estimate(data, self.dt_ns, self.estimate_yaw,
                                                 self._raw["estimate"], self.admitter("estimate"))
        self.take("estimate", k, (x_hat, v_hat, drift))

    def on_reference(self, data: bytes) -> None:
        k, x0, x0_dot, x0_ddot = raw_to_reference(data, self.dt_ns, self.ref_yaw,
                                                  self._raw["reference"],
                                                  self.admitter("reference"))
        self.take("reference", k, (x0, x0_dot, x0_ddot))

    # ------------------------------------------------------------------ the step

    def run_step(self, k: int, eta: np.ndarray, v_hat: np.ndarray, drift: np.ndarray,
                 ref: tuple[np.ndarray, ...]) -> None:
        """Compute step k, publish its messages (the wrench, if any, first, the ack last)."""
        for pub, msg in self.compute(k, eta, v_hat, drift, ref):
            self.publish(pub, msg)
        self.step = k + 1
        self.progressed()

    def compute(self, k: int, eta: np.ndarray, v_hat: np.ndarray, drift: np.ndarray,
                ref: tuple[np.ndarray, ...]) -> Iterable[tuple[Any, Any]]:
        """Law (23) and the trigger at step k: the messages to publish, in order, each made
        as it is published (the wrench goes out before the acknowledgement is written)."""
        x0, x0_dot, x0_ddot = ref
        c = self.ctl
        send = c.step(k, eta, x0, x0_dot, x0_ddot, v_hat, drift)
        fired = c.fired
        bits = fired.tolist()  # one conversion for the mask and the per-channel counts
        if self._wrench_mode:
            if send:
                self.sent += 1
                yield self.wrench_pub, wrench_to_bytes(k, self.dt_ns, c.tau, self._wrench_w,
                                                       self._frames)
                if self.thrust_pub is not None:
                    yield self.thrust_pub, thrust_message(c.thrust, self.thruster_names)
        else:
            for j in np.flatnonzero(fired):
                self.sent += 1
                yield self.channel_pubs[j], channel_to_msg(k, self.dt_ns, int(j),
                                                           c.applied[j])
        upd = self.updates
        for j, b in enumerate(bits):
            if b:
                upd[j] += 1
        crossed = int(np.count_nonzero(c.bad))  # c.violated is crossed > 0
        self.violations += crossed
        yield self.ack_pub, ack_fields_to_bytes(k, mask_of(bits), self.sent,
                                                FLAG_VIOLATION if crossed else 0,
                                                c.ack_vectors, self._ack_w)

    def extra_diagnostics(self) -> dict[str, str]:
        return {"messages_sent": str(self.sent),
                "channel_updates": ",".join(str(int(u)) for u in self.updates),
                "constraint_violations": str(self.violations)}


class LockstepController(ControllerNode):
    """Step k runs once the pose, the estimate and the reference of step k are all in."""

    def __init__(self, cfg: Any, graph: Any, follower: str, **kwargs: Any) -> None:
        super().__init__(cfg, graph, follower, **kwargs)
        self.poses: StepInbox[np.ndarray] = StepInbox(pose_topic(follower))
        self.estimates: StepInbox[tuple[np.ndarray, np.ndarray, np.ndarray]] = StepInbox(
            estimate_topic(follower))
        self.refs: StepInbox[tuple[np.ndarray, ...]] = StepInbox(REFERENCE)
        self._boxes = {"pose": self.poses, "estimate": self.estimates, "reference": self.refs}
        self.inboxes.update({pose_topic(follower): self.poses,
                             estimate_topic(follower): self.estimates, REFERENCE: self.refs})

    def admitter(self, kind: str) -> Callable[[int], None]:
        return self._boxes[kind].admit

    def take(self, kind: str, k: int, value: Any) -> None:
        self._boxes[kind].put(k, value)
        self._advance()

    def resume(self) -> None:
        self._advance()

    def _advance(self) -> None:
        k = self.step
        while self.poses.has(k) and self.estimates.has(k) and self.refs.has(k):
            eta = self.poses.take(k)
            x_hat, v_hat, drift = self.estimates.take(k)
            if self.cfg.controller.pose == "estimate":
                eta = x_hat
            self.run_step(k, eta, v_hat, drift, self.refs.take(k))
            k = self.step

    def waiting_for(self) -> str:
        k = self.step
        need = [name for name, box in ((f"pose from {PLANT}", self.poses),
                                       (f"estimate from {observer_fqn(self.follower)}",
                                        self.estimates),
                                       (f"reference from {LEADER}", self.refs))
                if not box.has(k)]
        return f"step {k}: " + (", ".join(need) or "nothing")


class FreeController(FreeRunning, ControllerNode):
    """Step k runs as soon as the pose and the estimate of step k are both in, with the newest
    reference (one older than k is stale); a step is computed at most once."""

    def __init__(self, cfg: Any, graph: Any, follower: str, **kwargs: Any) -> None:
        super().__init__(cfg, graph, follower, **kwargs)
        #: newest (step, value) per input
        self.latest: dict[str, tuple[int, Any]] = {}
        self.stale_refs = 0
        self.skipped = 0
        self.first_step: int | None = None  # the first pose step computed

    def admitter(self, kind: str) -> Callable[[int], None]:
        def admit(k: int) -> None:
            have = self.latest.get(kind)
            if have is not None and k <= have[0]:
                raise BadMessageError(kind, f"stamp from the past (step {k} <= {have[0]})", k)
        return admit

    def take(self, kind: str, k: int, value: Any) -> None:
        self.latest[kind] = (k, value)
        self._free_advance()

    def reference_lost(self, k: int, ref_step: int | None) -> bool:
        """The pose is at step k and the newest reference is for ``ref_step`` (None: none
        yet). True (and this node stops, naming the leader) once the reference has lagged the
        poses by more than ``ros.step_timeout`` of simulated time."""
        since = ref_step if ref_step is not None else self.first_step
        if since is None:
            return False
        lag = k - since
        if lag * self.dt <= self.cfg.ros.step_timeout:
            return False
        have = (f"the newest is for step {ref_step}" if ref_step is not None
                else "none has arrived")
        self.finish(False, f"no reference from {LEADER} for {lag} steps ({lag * self.dt:.2f}"
                    f" s of simulated time, ros.step_timeout = {self.cfg.ros.step_timeout:g} s) "
                    f"while the poses went on to step {k}: {have}; is {LEADER} running?")
        return True

    def _free_advance(self) -> None:
        pose, est, ref = (self.latest.get(x) for x in ("pose", "estimate", "reference"))
        if pose is None or est is None or pose[0] != est[0]:
            return
        if ref is None:
            if self.first_step is None:
                self.first_step = pose[0]
            self.reference_lost(pose[0], None)
            return
        k = pose[0]
        if k < self.step:  # already computed
            return
        if self.first_step is None:
            self.first_step = k
        if ref[0] != k:
            self.stale_refs += 1
            if self.reference_lost(k, ref[0]):
                return
        self.skipped += k - self.step
        x_hat, v_hat, drift = est[1]
        eta = x_hat if self.cfg.controller.pose == "estimate" else pose[1]
        self.run_step(k, eta, v_hat, drift, ref[1])

    def waiting_for(self) -> str:
        have = {x: v[0] for x, v in self.latest.items()}
        return f"a pose and estimate of one step newer than {self.step - 1} (have {have})"

    def extra_diagnostics(self) -> dict[str, str]:
        return {"stale_references": str(self.stale_refs), "skipped_steps": str(self.skipped),
                **super().extra_diagnostics()}
