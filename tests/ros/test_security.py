"""Who may command a vehicle: the plant names a node that publishes on a follower's wrench
topic without being that follower's controller, and stops (or reports and goes on) as
configured. Real nodes, real DDS, an injector node of its own."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from auv_formation.bag import read_metadata_records
from auv_formation.cli import main
from auv_formation.ros.launch import launch
from tests.conftest import paper_config
from tests.ros.helpers import ForeignNode, isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(180)]

BASE = ("simulation.duration=4.0", "ros.step_timeout=3", "ros.discovery_timeout=30")


class WrenchInjector(ForeignNode):
    """A node called ``/intruder`` publishing well-formed wrenches on ``/auv1/wrench``."""

    def __init__(self) -> None:
        from geometry_msgs.msg import WrenchStamped

        import msgs_adapters as ma
        from auv_formation.ros.qos import LOCKSTEP

        super().__init__("intruder")
        pub = self.node.create_publisher(WrenchStamped, "/auv1/wrench", LOCKSTEP)
        msg = ma.wrench_to_msg(0, 10_000_000, "auv1", np.array([50.0, 0, 0, 0, 0]))
        self.node.create_timer(0.05, lambda: pub.publish(msg))
        self.start()


#: long enough that no machine finishes it before the plant's check (every 0.25 s, and an
#: endpoint whose node name discovery has not reported yet counts after 2 s) names the
#: intruder: the run ends there, however fast or slow the machine (it took 3.2 s to run all of
#: a 400-step run under load before the intruder was flagged)
LONG = ("simulation.duration=120.0", "ros.step_timeout=3", "ros.discovery_timeout=30")


@pytest.mark.parametrize("clock", ["sim", "wall"])
def test_an_intruder_on_a_wrench_topic_stops_the_run_naming_it(tmp_path: Path,
                                                               clock: str) -> None:
    cfg = paper_config(*LONG, f"ros.clock={clock}")
    with isolated_ros_env():
        inj = WrenchInjector()
        try:
            res = launch(cfg, str(tmp_path / "bag"), composed=True, quiet=True)
        finally:
            inj.close()
    assert res.code == 1
    assert "intruder: node /intruder publishes on /auv1/wrench" in res.message
    assert "/auv1/controller" in res.message  # who may
    assert res.first == "/plant"
    run = json.loads(read_metadata_records(tmp_path / "bag")["auv_formation_recording"]
                     ["summary"])["run"]
    assert not run["ok"] and run["steps_done"] < cfg.simulation.steps
    assert "intruder: node /intruder" in run["reason"]


def test_report_mode_names_the_intruder_and_goes_on(tmp_path: Path,
                                                    capfd: pytest.CaptureFixture[str]) -> None:
    # the plant looks once more as the run ends, so a short run still names an intruder
    # that was there all along
    cfg = paper_config(*BASE, "ros.on_intruder=report")
    with isolated_ros_env():
        inj = WrenchInjector()
        try:
            res = launch(cfg, str(tmp_path / "bag"), composed=True, quiet=True)
        finally:
            inj.close()
    assert res.code == 0, res
    summary = json.loads(read_metadata_records(tmp_path / "bag")["auv_formation_recording"]
                         ["summary"])
    assert summary["run"]["steps_done"] == 400
    assert summary["final_counters"]["/plant"]["intruders"] == "/intruder on /auv1/wrench"
    main(["count", str(tmp_path / "bag")])  # the count names it too
    out = capfd.readouterr().out  # (the EventsExecutor needs a real stderr descriptor)
    assert "ros.on_intruder: report let the run go on): /intruder on /auv1/wrench" in out


def test_no_intruder_no_report(tmp_path: Path) -> None:
    with isolated_ros_env():
        res = launch(paper_config(*BASE), str(tmp_path / "bag"), composed=True, quiet=True)
    assert res.code == 0, res
    summary = json.loads(read_metadata_records(tmp_path / "bag")["auv_formation_recording"]
                         ["summary"])
    assert summary["final_counters"]["/plant"]["intruders"] == ""
