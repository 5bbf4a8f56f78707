"""The lockstep plant (``ros.clock: sim``): at step k it publishes ``/lockstep/tick``,
``/clock`` and every vehicle's measured pose (and true state); it then waits for every
controller's acknowledgement of step k and, where the acknowledgement says a wrench (or channel
value) was sent, for that message, matched by stamp. Then it integrates to k+1 with the inputs
it holds (zero-order hold). A wait longer than ``ros.step_timeout`` ends the run with a message
naming who did not answer. This is the policy whose numbers equal the engine's.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from rosgraph_msgs.msg import Clock

from auv_formation.ros.inbox import StepInbox
from auv_formation.ros.plant_node import PlantNode
from auv_formation.ros.topics import TICK, ack_topic, channel_topic, controller_fqn, wrench_topic
from msgs_adapters import Ack
from msgs_adapters.ack import FLAG_VIOLATION

__all__ = ["LockstepPlant"]


class LockstepPlant(PlantNode):
    """Integrates step k -> k+1 once every controller has answered step k."""

    def __init__(self, cfg: Any, graph: Any, **kwargs: Any) -> None:
        super().__init__(cfg, graph, **kwargs)
        self.tick_pub = self.lockstep_publisher(Clock, TICK)
        names = self.names
        self.acks: list[StepInbox[Ack]] = [StepInbox(ack_topic(n)) for n in names]
        self.inputs: list[StepInbox[Any]] = [StepInbox(wrench_topic(n), window=2)
                                             for n in names]
        self.channel_inputs: list[list[StepInbox[float]]] = [
            [StepInbox(channel_topic(n, j)) for j in range(5)] for n in names]
        self.last_seq = np.zeros(len(names), dtype=np.int64)  # newest wrench_seq applied
        for i, n in enumerate(names):
            if self.sc.transport == "wrench":
                self.inboxes[wrench_topic(n)] = self.inputs[i]
            else:
                self.inboxes.update({b.kind: b for b in self.channel_inputs[i]})
        self.latency = np.zeros(self.K)  # s, from publishing step k to its last answer

    # ------------------------------------------------------------------ inputs

    def take_ack(self, i: int, ack: Ack) -> None:
        self.acks[i].put(ack.step, ack)
        self.try_advance()

    def take_wrench(self, i: int, k: int, tau: np.ndarray) -> None:
        self.inputs[i].put(k, tau)
        self.wrenches_received[i] += 1
        self.try_advance()

    def take_channel(self, i: int, j: int, k: int, value: float) -> None:
        self.channel_inputs[i][j].put(k, value)
        self.wrenches_received[i] += 1
        self.try_advance()

    def resume(self) -> None:
        self.try_advance()

    # ------------------------------------------------------------------ step

    def _inputs_complete(self, i: int, ack: Ack) -> bool:
        new = ack.wrench_seq - int(self.last_seq[i])
        if new <= 0:
            return True
        if self.sc.transport == "wrench":
            return self.inputs[i].has(ack.step)
        boxes = self.channel_inputs[i]
        return all(boxes[j].has(ack.step) for j in np.flatnonzero(ack.fired))

    def try_advance(self) -> None:
        if not self.started or self.outcome.done():
            return
        k = self.step
        acks = [box.peek(k) for box in self.acks]
        if any(a is None for a in acks) or not all(
                self._inputs_complete(i, a) for i, a in enumerate(acks)):
            return
        stop = None
        for i, a in enumerate(acks):
            self.acks[i].take(k)
            if a.wrench_seq > self.last_seq[i]:
                if self.sc.transport == "wrench":
                    self.plant.offer_wrench(i, self.inputs[i].take(k))
                else:
                    for j in np.flatnonzero(a.fired):
                        self.plant.offer_channel(i, int(j), self.channel_inputs[i][j].take(k))
                self.last_seq[i] = a.wrench_seq
            for box in (self.inputs[i], *self.channel_inputs[i]):
                box.skip_to(k + 1)
            if a.flags & FLAG_VIOLATION and stop is None:
                stop = self.barrier_crossed(i, a)
        self.progressed()
        if stop is not None and self.cfg.controller.on_violation == "stop":
            self.end_run(False, stop)
            return
        if k < len(self.latency):
            self.latency[k] = time.monotonic() - self.step_started
        self.advance(k)

    def step_latencies(self) -> np.ndarray:
        return self.latency[: self.step]

    # ------------------------------------------------------------------ timeouts

    def check_running(self) -> None:
        """End the run, naming who did not answer, once step k has waited longer than
        ``ros.step_timeout``."""
        if self.outcome.done():
            return
        if time.monotonic() - self.step_started <= self.cfg.ros.step_timeout:
            return
        k = self.step
        silent = []
        for i, n in enumerate(self.names):
            a = self.acks[i].peek(k)
            who = controller_fqn(n)
            if a is None:
                note = self.stalls.get(who)
                silent.append(f"no acknowledgement of step {k} from {who}"
                              + (f" ({who} reports: {note})" if note else ""))
            elif not self._inputs_complete(i, a):
                why = self._refusal(i, k)
                silent.append(f"{who} acknowledged step {k} with a message that "
                              + (f"the plant refused ({why})" if why else "never arrived"))
        self.end_run(False, f"lockstep timed out after {self.cfg.ros.step_timeout:g} s at "
                     f"step {k}: " + "; ".join(silent))

    def _refusal(self, i: int, k: int) -> str | None:
        """Why the plant refused follower i's input message for step k, if it did."""
        boxes = [self.inputs[i]] if self.sc.transport == "wrench" else self.channel_inputs[i]
        return next((b.refused_reason[k] for b in boxes if k in b.refused_reason), None)

    def unrecoverable(self, topic: str, step: int, reason: str) -> None:
        self.end_run(False, f"step {step}: the only message on {topic} for step {step} was "
                     f"refused ({reason}) and there is no earlier input to hold instead")
