"""The 1 Hz status of every node during a *lockstep* run (auv_formation/ros/heartbeat.py;
tests/test_diagnostics_periodic.py covers the free-running clock), and a bag that stays
deterministic.

A lockstep run lasts as long as the machine takes, so its wall time cannot be relied on: the
test holds it instead, by events. The leader runs as its own process with its tick remapped
(``-r /lockstep/tick:=/gate/tick``); a gate node of the test relays the plant's ticks to it
and holds the tick of step 100, then of step 200, until a foreign monitor on
``/diagnostics`` (VOLATILE, as diagnostic_aggregator subscribes) has had a periodic status
from every node of the graph at that step (a generous timeout says which node did not
answer). So every node sends at least two statuses, and their ``step`` grows between them,
whatever the machine's speed. The bag must still hold only the final statuses (the periodic
ones never match the recorder's TRANSIENT_LOCAL subscription), and the run must give the
engine's numbers.
"""

from __future__ import annotations

import collections
import subprocess
import threading
import time
import uuid
from pathlib import Path

import pytest
from mcap_ros2.reader import read_ros2_messages

from auv_formation.config.dump import config_to_yaml
from auv_formation.ros.launch import _script, launch
from auv_formation.ros.topics import RUN_ID_ENV, TICK, graph
from tests.conftest import paper_config
from tests.oracles import assert_same_as_engine
from tests.ros.helpers import ForeignNode, StatusMonitor, isolated_ros_env
from tests.ros.test_stack import STEPS

pytestmark = [pytest.mark.ros, pytest.mark.timeout(420)]

GATE_TICK = "/gate/tick"
HOLDS = (100, 200)  # ticks held until every node has reported that step
#: a node reports a step within this many steps of the held tick (the recorder's newest
#: stamp, a follower's next step)
SLACK = 3
HOLD_TIMEOUT_S = 45.0  # generous: well below the stall warning at ros.step_timeout / 2
#: statuses of the run; step_timeout large so that no hold ever makes a stall warning
CFG = (f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=120",
       "ros.discovery_timeout=60")


class TickGate(ForeignNode):
    """Relays ``/lockstep/tick`` to the leader's remapped tick topic, holding each tick of
    :data:`HOLDS` until ``ready(step)`` is true (checked by a timer: nothing blocks)."""

    def __init__(self, dt_ns: int, ready: object) -> None:
        from rosgraph_msgs.msg import Clock

        from auv_formation.ros.qos import profile, recorder_profile

        super().__init__("tick_gate")
        self.dt_ns, self.ready, self.queue = dt_ns, ready, collections.deque()
        self.held_since: dict[int, float] = {}
        self.timed_out: dict[int, list[str]] = {}
        self.pub = self.node.create_publisher(Clock, GATE_TICK, profile("lockstep"))
        self.node.create_subscription(Clock, TICK, self._on_tick, recorder_profile("lockstep"))
        self.node.create_timer(0.01, self._drain)
        self.start()

    def _on_tick(self, msg: object) -> None:
        self.queue.append(msg)
        self._drain()

    def _drain(self) -> None:
        while self.queue:
            msg = self.queue[0]
            k = (msg.clock.sec * 1_000_000_000 + msg.clock.nanosec) // self.dt_ns
            if k in HOLDS and k not in self.timed_out:
                start = self.held_since.setdefault(k, time.monotonic())
                missing = self.ready(k)
                if missing and time.monotonic() - start < HOLD_TIMEOUT_S:
                    return
                if missing:
                    self.timed_out[k] = missing  # let the run end; the test reports it
            self.pub.publish(self.queue.popleft())


def test_every_node_reports_twice_with_a_growing_step_in_a_lockstep_run(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = paper_config(*CFG)
    nodes = {n.fqn for n in graph(cfg).nodes}
    bag = tmp_path / "bag"
    cfg_file = tmp_path / "config.yaml"
    cfg_file.write_text(config_to_yaml(cfg))
    monkeypatch.setenv(RUN_ID_ENV, uuid.uuid4().hex[:16])  # one run: leader here, rest there
    only = ["plant", *[f"follower:{f.name}" for f in cfg.followers], "recorder"]
    out: dict[str, object] = {}
    with isolated_ros_env():
        mon = StatusMonitor()
        gate = TickGate(cfg.simulation.dt_ns, lambda k: mon.lacking(nodes, k - SLACK))
        leader = subprocess.Popen([*_script("leader"), "--config", str(cfg_file), "--ros-args",
                                   "-r", f"{TICK}:={GATE_TICK}"], stderr=subprocess.PIPE,
                                  stdout=subprocess.DEVNULL, start_new_session=True)
        try:
            t = threading.Thread(target=lambda: out.update(r=launch(cfg, str(bag), only=only,
                                                                    quiet=True)), daemon=True)
            t.start()
            t.join(360)
            assert not t.is_alive(), "the run did not end within 360 s"
            _, err = leader.communicate(timeout=60)
        finally:
            if leader.poll() is None:
                leader.kill()
                leader.wait()
            gate.close()
            mon.close()
    res = out["r"]
    assert res.code == 0 and leader.returncode == 0, (res, err.decode()[-2000:])
    assert gate.timed_out == {}, f"no status at the held step from: {gate.timed_out}"
    assert set(gate.held_since) == set(HOLDS)
    for name in sorted(nodes):
        rows = mon.seen.get(name, [])
        steps = [s for s, _, _ in rows]
        assert len(rows) >= 2, (name, rows)
        assert steps == sorted(steps) and steps[-1] > steps[0], (name, steps)
        assert any(s >= HOLDS[1] - SLACK for s in steps), (name, steps)
        assert all(level in (0, 1) for _, level, _ in rows), (name, rows)  # OK or WARN (held)
    # the bag: the final statuses only (no periodic one, no stall warning), and the engine's
    # numbers: the statuses and the holds change nothing the run computes
    statuses = []
    with next(bag.glob("*.mcap")).open("rb") as fh:
        for m in read_ros2_messages(fh, topics=["/diagnostics"]):
            statuses += [{kv.key: kv.value for kv in st.values} | {"name": st.name}
                         for st in m.ros_msg.status]
    assert [s for s in statuses if "periodic" in s] == []
    assert sorted(s["name"] for s in statuses) == sorted(nodes - {"/recorder"})
    assert all(s.get("final") == "true" for s in statuses)
    assert_same_as_engine(bag, cfg, STEPS)
