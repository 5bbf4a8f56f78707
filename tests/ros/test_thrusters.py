"""config/thrusters.yaml over ROS 2, lockstep, against the engine: real rclpy nodes, real DDS,
the bag read back by an independent reader (rosbags).

The plant node applies the thruster model, the controller publishes the per-thruster commands
(std_msgs/Float64MultiArray) with every wrench; the run must equal the engine's (states,
estimates, inputs, the steps that send), the counts must agree, and the thruster commands in
the bag must be the allocation of the wrench sent, inside every limit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auv_formation.config import load_config
from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.launch import launch
from auv_formation.scenario import build_scenario
from plant_sim.thrusters import A_B, allocate
from tests.conftest import ROOT
from tests.ros.helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(400)]

STEPS = 1000  # 10 s: the governor's transient and the first saturation-free events
SHORT = [f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
         "ros.discovery_timeout=30"]


@pytest.mark.parametrize("composed", [True, False], ids=["composed", "processes"])
def test_thrusters_preset_over_ros_equals_the_engine(tmp_path: Path, composed: bool) -> None:
    from rosbags.highlevel import AnyReader

    cfg = load_config(ROOT / "config" / "thrusters.yaml", SHORT)
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=composed, quiet=True)
    assert res.code == 0, res
    rr = read_run(bag)
    eng = simulate(cfg, progress=False)
    assert rr.steps == eng.steps_done == STEPS
    assert eng.violations == []
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.wrench_steps, np.flatnonzero(eng.sent[:, i]))
        np.testing.assert_allclose(f.eta, eng.eta[:STEPS, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.v_hat, eng.signals["v_hat"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.u_eq, eng.signals["u_eq"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.e1, eng.signals["e1"][:, i], rtol=0, atol=1e-9)
    rep = count_bag(bag)
    assert rep.problems == []
    for i, f in enumerate(rep.followers):
        assert f.counts_agree
        assert f.controller_count == f.bag_count == f.wrench_messages == int(eng.sent[:, i].sum())
    # the per-thruster commands, read back independently
    sc = build_scenario(cfg)
    got: dict[str, list[np.ndarray]] = {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic.endswith("/thrusters")]
        assert sorted(c.topic for c in conns) == sorted(f"/{n}/thrusters" for n in sc.names)
        for conn, _t, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            got.setdefault(conn.topic, []).append(np.array(msg.data))
            assert msg.layout.dim[0].label.split(",")[0] == "stern_port"
    for i, n in enumerate(sc.names):
        cmds = np.array(got[f"/{n}/thrusters"])
        steps = np.flatnonzero(eng.sent[:, i])
        assert cmds.shape == (len(steps), 6)
        assert np.all(np.abs(cmds) <= 250.0)
        # each is the allocation of the wrench the engine sent at that step
        tau = eng.signals["tau"][steps, i]
        f = np.zeros(6)
        for c, t in zip(cmds, tau, strict=True):
            allocate(sc.act[i], np.ascontiguousarray(t), f)
            np.testing.assert_allclose(c, f, rtol=0, atol=1e-9)


def test_the_report_draws_each_thruster_against_its_limit(tmp_path: Path) -> None:
    """``auv-formation report`` on a thrusters bag (the clipped law, which sits at its limits
    at first): thrusters.png is drawn and listed, and the commands it draws, read from the
    bag, are the allocation of each wrench the engine sent, held between messages."""
    from matplotlib.image import imread

    from auv_formation.cli import main
    from auv_formation.report.data import run_view, thruster_tracks
    from auv_formation.report.figures_thrusters import at_limit

    steps = 200
    cfg = load_config(ROOT / "config" / "thrusters.yaml",
                      [f"simulation.duration={steps * 0.01}", "ros.step_timeout=10",
                       "ros.discovery_timeout=30", "thrusters.law=clip"])
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=True, quiet=True)
    assert res.code == 0, res
    out = tmp_path / "report"
    assert main(["report", str(bag), "--out", str(out), "--jobs", "1"]) == 0
    png = out / "thrusters.png"
    img = imread(png)
    assert img.shape[0] > 1000 and img.shape[1] > 1000 and float(np.var(img[..., :3])) > 1e-3
    assert "(thrusters.png)" in (out / "report.md").read_text()
    eng = simulate(cfg, progress=False, signals=("tau",))
    sc = build_scenario(cfg)
    tracks = thruster_tracks(run_view(bag))
    assert [t.follower for t in tracks] == list(sc.names)
    for i, tr in enumerate(tracks):
        assert tr.messages == int(eng.sent[:, i].sum())
        assert np.all(np.abs(tr.command) <= tr.limit[None, :])
        # held between messages, the commands give the wrench the engine held, step by step
        B = sc.act[i, A_B:A_B + 5, :6]
        np.testing.assert_allclose(tr.command @ B.T, eng.signals["tau"][:steps, i], rtol=0,
                                   atol=1e-9)
        assert at_limit(tr)[:10].any()  # the clipped law starts at the limits
