"""The free-running plant (``ros.clock: wall``): a wall-clock timer at 1/dt integrates k -> k+1
with whatever inputs have arrived by then and publishes step k+1; nothing waits.

A wrench is applied the moment it arrives (to the next integration); one stamped k that arrives
after the integration of step k is *late*. Acknowledgements are only watched (barrier
crossings, loop latency): a step whose acknowledgement is not in when its integration starts is
a *late step* (deadline miss). A tick never integrates more than one step: one that comes a
period or more after its step was due (the plant was stopped or starved of CPU) is a *late
tick*, and the ticks it missed are *dropped* (:class:`~auv_formation.ros.wallclock.
TickSchedule`; logged, counted), never integrated in one burst. A follower whose controller has
sent neither an acknowledgement nor an input for ``ros.input_watchdog`` seconds of the plant's
steps (:class:`~auv_formation.ros.watchdog.CommandWatchdog`: a stalled plant's own silence
never counts) has its held input zeroed (thrusters off, logged once, counted in
``watchdog_steps``) until it is heard again: a dead controller's last wrench is not held for
ever. After the last step the plant waits (at most ``ros.step_timeout``) for every
controller's acknowledgement of it and the inputs that acknowledgement announces (also a
controller the watchdog cut: it may be starved, not dead), so its final count holds what was
still in flight.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from auv_formation.ros.plant_node import PlantNode
from auv_formation.ros.timing import FreeRunning
from auv_formation.ros.topics import controller_fqn, input_topics
from auv_formation.ros.wallclock import TickSchedule
from auv_formation.ros.watchdog import CommandWatchdog
from msgs_adapters import Ack, BadMessageError
from msgs_adapters.ack import FLAG_VIOLATION

__all__ = ["STALL_LOG_MAX", "STALL_LOG_S", "FreePlant"]

#: a free-running tick this late (s) is logged (every late tick is counted)
STALL_LOG_S = 0.25
#: at most this many of those are logged
STALL_LOG_MAX = 10


class FreePlant(FreeRunning, PlantNode):
    """Integrates on a wall-clock timer at 1/dt; watches, never waits for, the controllers."""

    BAR_DESC = "free-running"
    #: the plant waits for every peer the graph names (no start-up grace)
    RELAX_PEERS = False

    def __init__(self, cfg: Any, graph: Any, **kwargs: Any) -> None:
        super().__init__(cfg, graph, **kwargs)
        N = len(self.names)
        # wall times are time.monotonic(), s
        self.pub_wall = np.full(self.K + 1, np.nan)  # when pose k was published
        self.ack_wall = np.full((N, self.K + 1), np.nan)  # when ack k of follower i arrived
        self.input_step = np.full((N, 5), -1, dtype=np.int64)  # newest input stamp applied
        self.late_steps = 0  # integration of k began before every ack of k was in
        self.late_inputs = 0  # wrench/channel messages that arrived after their step
        self.input_latency: list[float] = []  # s, pose k published -> its wrench arrived
        self.watchdog = CommandWatchdog(N, cfg.ros.input_watchdog, self.dt)
        self.watchdog_steps = np.zeros(N, dtype=np.int64)  # steps integrated with it zeroed
        self.schedule: TickSchedule | None = None
        self._stalls_logged = 0
        self.free_timer: Any = None
        # the end of the run: wait for what is in flight (acks, inputs)
        self.draining: float | None = None  # when the drain began (monotonic, s)
        self.drain_missing: list[str] = []  # who had not answered when the drain ended
        self.ack_seq = np.zeros(N, dtype=np.int64)  # newest wrench_seq acknowledged
        self.inputs_refused = np.zeros(N, dtype=np.int64)  # input messages refused
        self._input_topic = {self.resolve_topic_name(t): i for i, n in enumerate(self.names)
                             for t in input_topics(n, self.sc.transport)}

    # ------------------------------------------------------------------ the clock

    def on_start(self) -> None:
        self.schedule = TickSchedule(self.dt, self.wall_start)
        self.free_timer = self.create_timer(self.dt, self.on_tick)

    def stop_clock(self) -> None:
        if self.free_timer is not None:
            self.free_timer.cancel()

    def publish_step(self) -> None:
        super().publish_step()
        if self.step <= self.K:
            self.pub_wall[self.step] = self.step_started

    def on_tick(self) -> None:
        """Wall-clock timer: integrate one step when it is due and publish the next; a tick
        that comes a period or more late drops the ticks it missed (TickSchedule)."""
        if self.outcome.done() or self.schedule is None or self.draining is not None:
            return
        k = self.step
        dropped = self.schedule.on_tick(time.monotonic(), k)
        if dropped is None:
            return
        if dropped and dropped * self.dt >= STALL_LOG_S and self._stalls_logged < STALL_LOG_MAX:
            self._stalls_logged += 1
            self.get_logger().warning(
                f"the plant ran {dropped * self.dt:.2f} s behind its wall clock at step {k} "
                f"(it was stopped, or starved of CPU): {dropped} ticks dropped; simulated time "
                "paused instead of integrating them in one burst")
        if not np.isfinite(self.ack_wall[:, k]).all():
            self.late_steps += 1
        self.watch_inputs()
        self.progressed()
        self.advance(k)

    def watch_inputs(self) -> None:
        """The command watchdog (``ros.input_watchdog``): zero the held input of every
        follower whose controller has been silent that long (in the plant's steps)."""
        for i in self.watchdog.before_step(self.step):
            silent = self.watchdog.silence(i, self.step)
            self.get_logger().warning(
                f"no acknowledgement or input from {controller_fqn(self.names[i])} for "
                f"{silent} steps ({silent * self.dt:.2f} s; ros.input_watchdog = "
                f"{self.cfg.ros.input_watchdog:g} s): its input is zeroed from step {self.step}")
        for i in np.flatnonzero(self.watchdog.cut):
            self.plant.cut_input(int(i))
            self.watchdog_steps[i] += 1

    # ------------------------------------------------------------------ inputs

    def take_ack(self, i: int, ack: Ack) -> None:
        """Watch an acknowledgement (never wait for one): loop latency, barrier crossings."""
        k = ack.step
        if k > self.step:
            raise BadMessageError("ack", f"stamp from the future (step {k} > {self.step})", k)
        if np.isfinite(self.ack_wall[i, k]):
            raise BadMessageError("ack", f"duplicate for step {k}", k)
        self.ack_wall[i, k] = time.monotonic()
        self.ack_seq[i] = max(int(self.ack_seq[i]), ack.wrench_seq)
        self.hear(i, f"acknowledgement of step {k}")
        if ack.flags & FLAG_VIOLATION and self.cfg.controller.on_violation == "stop":
            self.end_run(False, self.barrier_crossed(i, ack))

    def take_wrench(self, i: int, k: int, tau: np.ndarray) -> None:
        self.check_input(i, k, range(5))
        self.plant.offer_wrench(i, tau)

    def take_channel(self, i: int, j: int, k: int, value: float) -> None:
        self.check_input(i, k, (j,))
        self.plant.offer_channel(i, j, value)

    def check_input(self, i: int, k: int, channels: Any) -> None:
        """Check and count an input message stamped k (raises BadMessageError to refuse);
        the caller then hands it to the plant, which applies it to the next integration."""
        if k > self.step:
            raise BadMessageError("wrench", f"stamp from the future (step {k} > {self.step})", k)
        newest = int(max(self.input_step[i, j] for j in channels))
        if k <= newest:
            raise BadMessageError("wrench", f"stamp from the past (step {k} <= {newest})", k)
        for j in channels:
            self.input_step[i, j] = k
        self.wrenches_received[i] += 1
        now = time.monotonic()
        self.hear(i, f"input of step {k}")
        if k < self.step:
            self.late_inputs += 1
        if np.isfinite(self.pub_wall[k]):
            self.input_latency.append(now - self.pub_wall[k])

    def hear(self, i: int, what: str) -> None:
        """Follower i's controller was heard (an accepted acknowledgement or input)."""
        if self.watchdog.heard(i, self.step):
            self.get_logger().info(f"{controller_fqn(self.names[i])} is back ({what}) at "
                                   f"step {self.step}: its input is applied again")
        if self.draining is not None:
            self.check_drain()

    def reject(self, topic: str, reason: str) -> None:
        super().reject(topic, reason)
        if topic in self._input_topic:
            self.inputs_refused[self._input_topic[topic]] += 1

    # ------------------------------------------------------------------ the end of the run

    def after_last_step(self) -> None:
        """Stop the clock and wait for every controller's acknowledgement of the last step
        published and for the inputs that acknowledgement announces (they may still be in
        flight), so that the plant's count agrees with the controller's and the bag's."""
        self.stop_clock()
        self.draining = time.monotonic()
        self.check_drain()

    def check_running(self) -> None:
        if self.draining is not None:
            self.check_drain()

    def drain_waiting(self) -> list[str]:
        """What the end of the run still waits for."""
        last = self.K - 1
        out = []
        for i, n in enumerate(self.names):
            # a controller cut by the watchdog is waited for too: it may only be starved of
            # CPU and answer every step it owes once it runs (a dead one costs the timeout)
            who = controller_fqn(n)
            owed = self.ack_seq[i] - self.wrenches_received[i] - self.inputs_refused[i]
            if not np.isfinite(self.ack_wall[i, last]):
                out.append(f"the acknowledgement of step {last} from {who}")
            elif owed > 0:
                out.append(f"{owed} input message(s) from {who}")
        return out

    def check_drain(self) -> None:
        if self.draining is None or self.outcome.done():
            return
        missing = self.drain_waiting()
        if missing and time.monotonic() - self.draining <= self.cfg.ros.step_timeout:
            return
        if missing:
            self.drain_missing = missing
            self.get_logger().warning(
                f"ran every step, but after {self.cfg.ros.step_timeout:g} s (ros.step_timeout) "
                "still no " + "; ".join(missing) + ": the counts may not agree")
        self.end_run(True, None)

    # ------------------------------------------------------------------ diagnostics

    def step_latencies(self) -> np.ndarray:
        """Per step: pose k published -> the last acknowledgement of k arrived (s)."""
        n = min(self.step + 1, self.K)
        lat = np.max(self.ack_wall[:, :n], axis=0) - self.pub_wall[:n]
        return lat[np.isfinite(lat)]

    def policy_diagnostics(self) -> dict[str, str]:
        sch = self.schedule
        out = {"clock": "wall", "late_steps": str(self.late_steps),
               "late_inputs": str(self.late_inputs),
               "late_ticks": str(sch.late_ticks if sch else 0),
               "dropped_ticks": str(sch.dropped if sch else 0),
               "longest_late_s": f"{sch.longest_late_s if sch else 0.0:.3f}",
               "drain_missing": "; ".join(self.drain_missing)}
        il = np.asarray(self.input_latency)
        if il.size:
            for q in (50, 99):
                out[f"input_latency_p{q}_us"] = f"{np.percentile(il, q) * 1e6:.1f}"
        return out

    def follower_diagnostics(self, i: int, name: str) -> dict[str, str]:
        return {f"watchdog_steps:{name}": str(int(self.watchdog_steps[i])),
                f"watchdog_first_step:{name}": str(int(self.watchdog.first_cut[i]))}
