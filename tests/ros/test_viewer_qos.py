"""A viewer that stops reading must not hold back the lockstep (viewer QoS, docs/ros.md).

A foreign node subscribes to every viewer topic with the most demanding profile a reader can
ask for (RELIABLE, KEEP_ALL) and never reads: its first callback blocks on an event that the
test sets only after the run. With the viewer writers' KEEP_LAST 100 history the writer
replaces its oldest sample instead of waiting for that reader, so the run ends normally with
the engine's numbers and every counted topic complete in the bag.

Checked to fail without it: with ``VIEWER = LOCKSTEP`` (KEEP_ALL) the blocked reader's history
fills (Fast DDS's default limit is 5000 samples), then the writer's (5000 more), and the
plant's ``publish`` of the 10001st viewer message fails ("cannot publish data"): the run ends
with an error. That needs more than 10000 messages on one viewer topic, hence the viewer
period of one step and 10200 steps here. No wall time is asserted (machine dependent).
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from auv_formation.bag import message_class
from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.launch import launch
from auv_formation.ros.topics import graph
from tests.conftest import paper_config
from tests.ros.helpers import ForeignNode, isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(1500)]

STEPS = 10_200


class NeverReads(ForeignNode):
    """Subscribes RELIABLE, KEEP_ALL to ``topics``; its first callback blocks until
    :attr:`release` is set (a single-threaded executor: nothing more is taken)."""

    def __init__(self, topics: list[tuple[str, str]]) -> None:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        super().__init__("never_reads")
        self.release = threading.Event()
        self.got = 0
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL, durability=DurabilityPolicy.VOLATILE)
        for name, type_name in topics:
            self.node.create_subscription(message_class(type_name), name, self._block, qos,
                                          raw=True)
        self.start()

    def _block(self, _data: bytes) -> None:
        self.got += 1
        self.release.wait(timeout=1200)


def test_a_viewer_that_never_reads_does_not_hold_back_the_lockstep(tmp_path: Path) -> None:
    cfg = paper_config(f"simulation.duration={STEPS * 0.01}", "ros.viewer_period=0.01",
                       "ros.step_timeout=10", "ros.discovery_timeout=60")
    viewer = [(t.name, t.type) for t in graph(cfg).topics
              if t.qos == "viewer" and not t.bag_only]
    assert {"/formation/markers", "/formation/poses", "/auv1/tf", "/leader/path"} <= {
        n for n, _ in viewer}
    bag = tmp_path / "bag"
    with isolated_ros_env():
        slow = NeverReads(viewer)
        try:
            res = launch(cfg, str(bag), composed=True, quiet=True)
        finally:
            got = slow.got
            slow.release.set()
            slow.close()
    assert res.code == 0, res
    assert got >= 1  # it matched and took a first message, then never another
    eng = simulate(cfg, progress=False)
    rr = read_run(bag)
    assert rr.steps == eng.steps_done == STEPS
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        np.testing.assert_array_equal(f.wrench_steps, np.flatnonzero(eng.sent[:, i]))
        np.testing.assert_allclose(f.eta, eng.eta[:STEPS, i], rtol=0, atol=1e-9)
    rep = count_bag(bag)
    assert rep.problems == []
    names = [f.name for f in cfg.followers]
    for f in rep.followers:
        assert f.counts_agree and f.bag_count == int(eng.sent[:, names.index(f.name)].sum())
        for t in ("ack", "pose", "estimate", "truth"):
            assert rep.topics[f"/{f.name}/{t}"]["count"] == STEPS
        assert rep.topics[f"/{f.name}/tf"]["count"] == STEPS  # the recorder lost none
    assert rep.topics["/formation/markers"]["count"] == STEPS
