"""A ``/lockstep/done`` of another run (docs/deployment.md, "Security"): every node refuses it,
and a plant that reads one saying that run stopped because of a second run in the domain
(``twin``), from a plant that became ready before this one (``ready_at``), stops: it is the
second run. Seen once under load in ``tests/ros/test_twin_runs.py``: the first run, reached by
the second's messages, stopped, while its ready message and heartbeat had not reached the
second's plant, and the second, which came second, ran to its end.

The other run is a node of the test's own that publishes that ``done`` (latched) before the
run starts; the test's leader holds the run at step 10 until the plant has ended the run (its
own ``done`` arrives) or 120 s have passed (the step timeout is 150 s), so the outcome does
not depend on when discovery delivers the message.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from auv_formation.ros.topics import DONE
from tests.conftest import paper_config
from tests.ros.helpers import ForeignNode, isolated_ros_env, run_split

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

TWIN = "another run shares ROS_DOMAIN_ID"
OTHER = "0123456789abcdef"


class OtherRunsDone(ForeignNode):
    """Publishes another run's latched ``done`` and notes the run's own ``done``."""

    def __init__(self, doc: dict[str, object]) -> None:
        from std_msgs.msg import String

        from auv_formation.ros.qos import LATCHED

        super().__init__("other_runs_plant")
        self.ended = threading.Event()
        self.pub = self.node.create_publisher(String, DONE, LATCHED)
        self.node.create_subscription(String, DONE, self._on_done, LATCHED)
        self.pub.publish(String(data=json.dumps(doc)))
        self.start()

    def _on_done(self, msg: object) -> None:
        if json.loads(msg.data).get("run_id") != OTHER:  # type: ignore[attr-defined]
            self.ended.set()


def _run(tmp_path: Path, twin: bool) -> tuple[object, dict[str, object]]:
    cfg = paper_config("simulation.duration=2.0", "ros.step_timeout=150")
    with isolated_ros_env():
        other = OtherRunsDone({"steps_done": 100, "ok": False, "run_id": OTHER,
                               "reason": f"{TWIN} 0: (the test's)", "wall_s": 1.0,
                               "twin": twin, "ready_at": f"{time.time() - 100.0:.6f}"})

        def hold(k: int) -> None:
            if k == 10 and twin:
                other.ended.wait(120)

        try:
            result, _ = run_split(cfg, str(tmp_path / "bag"), set(), hold)
        finally:
            other.close()
    doc = json.loads(_summary(tmp_path / "bag"))
    return result, doc


def _summary(bag: Path) -> str:
    from auv_formation.bag import read_metadata_records

    return read_metadata_records(bag)["auv_formation_recording"]["summary"]


def test_a_plant_that_reads_an_earlier_runs_twin_stop_stops_naming_it(tmp_path: Path) -> None:
    result, doc = _run(tmp_path, twin=True)
    assert result.code != 0  # type: ignore[attr-defined]
    reason = str(doc["run"]["reason"])
    assert TWIN in reason and OTHER in reason, reason
    # before its first step (discovery delivered the done during the start) or held at step 10
    assert "stopped before the first step" in reason or "this run stopped at step" in reason


def test_another_runs_ordinary_done_is_refused_and_the_run_goes_on(tmp_path: Path) -> None:
    result, doc = _run(tmp_path, twin=False)
    assert result.code == 0, result  # type: ignore[attr-defined]
    assert doc["run"]["ok"] and doc["run"]["steps_done"] == 200, doc["run"]
