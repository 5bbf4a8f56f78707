"""The 1 Hz status of every node on /diagnostics (auv_formation/ros/heartbeat.py), and a bag
whose /diagnostics does not depend on it.

A free-running run (``ros.clock: wall``) lasts its simulated duration in wall time whatever
the machine's speed, so a 6 s run spans several steady-clock periods; a foreign monitor
subscribes VOLATILE, as diagnostic_aggregator does, and must see a periodic status from every
node, the plant's and each controller's step growing between two of them. The recorder,
subscribed TRANSIENT_LOCAL for the final counters, must record none of them.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap_ros2.reader import read_ros2_messages

from auv_formation.ros.launch import launch
from auv_formation.ros.topics import graph
from tests.conftest import paper_config
from tests.ros.helpers import StatusMonitor, isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]


def test_every_node_sends_a_growing_1_hz_status_and_the_bag_keeps_none(tmp_path: Path) -> None:
    cfg = paper_config("ros.clock=wall", "simulation.duration=6.0", "ros.step_timeout=5",
                       "ros.discovery_timeout=30")
    bag = tmp_path / "bag"
    with isolated_ros_env():
        mon = StatusMonitor()
        try:
            res = launch(cfg, str(bag), composed=True, quiet=True)
            assert mon.grown.wait(timeout=30), "no growing step from /plant"
        finally:
            mon.close()
    assert res.code == 0, res
    nodes = {n.fqn for n in graph(cfg).nodes}
    assert set(mon.seen) == nodes, sorted(nodes - set(mon.seen))
    for name in ["/plant", *(f"/{f.name}/controller" for f in cfg.followers)]:
        steps = [s for s, _, _ in mon.seen[name]]
        assert steps == sorted(steps) and steps[-1] > steps[0], (name, steps)
        assert any(level == 0 and msg.startswith("step ") for _, level, msg in mon.seen[name])
    # the bag: only the latched statuses (one final per node), none of the periodic ones
    statuses = []
    with next(bag.glob("*.mcap")).open("rb") as fh:
        for m in read_ros2_messages(fh, topics=["/diagnostics"]):
            statuses += [{kv.key: kv.value for kv in st.values} | {"name": st.name}
                         for st in m.ros_msg.status]
    assert [s for s in statuses if "periodic" in s] == []
    finals = sorted(s["name"] for s in statuses if s.get("final") == "true")
    assert finals == sorted(nodes - {"/recorder"})
