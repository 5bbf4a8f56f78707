"""The ROS 2 stack against the engine: real rclpy nodes, real DDS, real bags.

A lockstep run (separate processes, and composed in one process) must fire on exactly the
same steps and channels as the in-process engine, with the same states; the three counts
(controller, plant, bag) must agree; independent readers must read the bag.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader

from auv_formation.cli import main
from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.launch import launch
from tests.conftest import paper_config
from tests.oracles import assert_same_as_engine
from tests.ros.helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]

STEPS = 300
SHORT = (f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
         "ros.discovery_timeout=30")


def _run(tmp: Path, composed: bool, *overrides: str) -> tuple[Path, object]:
    cfg = paper_config(*SHORT, *overrides)
    bag = tmp / ("composed" if composed else "processes")
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=composed, quiet=True)
    assert res.code == 0, res
    return bag, cfg


@pytest.fixture(scope="module")
def process_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    return _run(tmp_path_factory.mktemp("ros"), composed=False)


@pytest.fixture(scope="module")
def composed_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    return _run(tmp_path_factory.mktemp("ros"), composed=True)


def test_processes_fire_on_the_same_steps_as_the_engine(process_run) -> None:
    assert_same_as_engine(*process_run, STEPS)


def test_composed_fires_on_the_same_steps_as_the_engine(composed_run) -> None:
    assert_same_as_engine(*composed_run, STEPS)


def test_three_independent_counts_agree(process_run, composed_run) -> None:
    for bag, _ in (process_run, composed_run):
        rep = count_bag(bag)
        assert rep.problems == []
        assert rep.steps == STEPS
        for f in rep.followers:
            assert f.counts_agree
            assert f.controller_count == f.plant_count == f.bag_count == f.wrench_messages
            assert 0 < f.wrench_messages < STEPS
            assert rep.topics[f"/{f.name}/ack"]["count"] == STEPS
            assert rep.topics[f"/{f.name}/pose"]["count"] == STEPS


def test_rosbags_reads_the_bag_directory_and_its_counts(process_run) -> None:
    bag, _ = process_run
    rep = count_bag(bag)
    with AnyReader([bag]) as reader:  # checks type hashes against metadata.yaml
        counts = {c.topic: c.msgcount for c in reader.connections}
        for topic, s in rep.topics.items():
            assert counts[topic] == s["count"], topic
        wrench = [c for c in reader.connections if c.topic == "/auv1/wrench"]
        values = [reader.deserialize(raw, c.msgtype).wrench.force.x
                  for c, _, raw in reader.messages(connections=wrench)]
    rr = read_run(bag)
    tau = [rr.followers[0].tau[k, 0] for k in rr.followers[0].wrench_steps]
    assert values == tau


def test_mcap_ros2_decodes_every_message_with_sim_time(composed_run) -> None:
    bag, cfg = composed_run
    mcap = next(bag.glob("*.mcap"))
    eng = simulate(cfg, progress=False)
    seen = 0
    with mcap.open("rb") as fh:
        for m in read_ros2_messages(fh, topics=["/auv2/truth"]):
            k = m.log_time_ns // 10_000_000
            assert m.log_time_ns == k * 10_000_000 == m.publish_time_ns
            assert m.ros_msg.header.stamp.sec * 10**9 + m.ros_msg.header.stamp.nanosec == \
                m.log_time_ns
            p = m.ros_msg.pose.pose.position
            np.testing.assert_allclose([p.x, p.y, p.z], eng.eta[k, 1, :3], rtol=0, atol=1e-9)
            seen += 1
    assert seen == STEPS


def test_every_stamped_message_is_logged_at_its_own_stamp(composed_run) -> None:
    """Log time = the message's header stamp (a MarkerArray's: its first marker's), for every
    topic: recover, report and any reader that orders by log time rely on it."""
    bag, _ = composed_run
    checked: dict[str, int] = {}
    with next(bag.glob("*.mcap")).open("rb") as fh:
        for m in read_ros2_messages(fh):
            msg = m.ros_msg
            if hasattr(msg, "markers"):
                if not msg.markers:
                    continue
                msg = msg.markers[0]
            if not hasattr(msg, "header"):
                continue
            st = msg.header.stamp
            assert st.sec * 10**9 + st.nanosec == m.log_time_ns, m.channel.topic
            checked[m.channel.topic] = checked.get(m.channel.topic, 0) + 1
    assert checked.get("/formation/markers", 0) > 0 and checked.get("/auv1/pose", 0) > 0


def test_every_message_of_every_topic_decodes_with_both_independent_readers(
        composed_run) -> None:
    """rosbags (directory, type hashes checked) and mcap-ros2-support read each message."""
    bag, _ = composed_run
    rep = count_bag(bag)
    with AnyReader([bag]) as reader:
        by_topic: dict[str, int] = {}
        for c, _, raw in reader.messages():
            reader.deserialize(raw, c.msgtype)
            by_topic[c.topic] = by_topic.get(c.topic, 0) + 1
    mcap_counts: dict[str, int] = {}
    with next(bag.glob("*.mcap")).open("rb") as fh:
        for m in read_ros2_messages(fh):
            assert m.ros_msg is not None
            mcap_counts[m.channel.topic] = mcap_counts.get(m.channel.topic, 0) + 1
    want = {t: s["count"] for t, s in rep.topics.items() if s["count"]}
    assert by_topic == want == mcap_counts
    for t in ("/auv1/pose", "/auv1/truth", "/auv1/estimate", "/auv1/disturbance",
              "/leader/reference"):
        assert want[t] == STEPS, t


def test_a_leader_turning_several_full_circles_equals_the_engine(tmp_path: Path) -> None:
    """psi reaches 20 rad (wrapped, it crosses +-pi three times): the decoding keeps it
    continuous (truth and estimate from their quaternions, unwrapped along the stream) and the run
    stays equal to the engine."""
    turn = ("leader.kind=circle", "leader.radius=0.05", "leader.omega=0.8",
            "followers[0].initial_velocity=[0, 0, 0, 0, 0.8]",
            "followers[1].initial_velocity=[0, 0, 0, 0, 0.8]")
    steps = 2500
    cfg = paper_config(f"simulation.duration={steps * 0.01}", "ros.step_timeout=10",
                       "ros.discovery_timeout=30", *turn)
    with isolated_ros_env():
        res = launch(cfg, str(tmp_path / "bag"), composed=True, quiet=True)
    assert res.code == 0, res
    rr = read_run(tmp_path / "bag")
    eng = simulate(cfg, progress=False)
    assert rr.steps == eng.steps_done == steps
    assert eng.eta[steps - 1, :, 4].min() > 3 * 2 * np.pi  # more than three turns
    np.testing.assert_allclose(rr.reference[0][:, 4], 0.8 * np.arange(steps) * 0.01,
                               rtol=0, atol=1e-12)
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        np.testing.assert_allclose(f.eta, eng.eta[:steps, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.x_hat, eng.signals["x_hat"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.u_eq, eng.signals["u_eq"][:, i], rtol=0, atol=1e-9)


def test_channels_transport_publishes_one_message_per_fired_channel(tmp_path: Path) -> None:
    bag, cfg = _run(tmp_path, True, "transport.mode=channels")
    assert_same_as_engine(bag, cfg, STEPS)
    rep = count_bag(bag)
    assert rep.problems == []
    eng = simulate(cfg, progress=False)
    for i, f in enumerate(rep.followers):
        per_topic = [rep.topics[f"/{f.name}/u_eq/{c}"]["count"]
                     for c in ("x", "y", "z", "theta", "psi")]
        assert per_topic == eng.fired[:, i].sum(axis=0).tolist() == f.channel_updates
        assert f.bag_count == sum(per_topic) == f.controller_count == f.plant_count


def test_count_cli_json_shape_and_time_triggered_baseline(tmp_path: Path,
                                                         process_run) -> None:
    bag, _ = process_run
    ttm, _ = _run(tmp_path, True, "trigger.mode=time")
    out = tmp_path / "c.json"
    assert main(["count", str(bag), "--baseline", str(ttm), "--json", str(out)]) == 0
    import json

    doc = json.loads(out.read_text())
    assert doc["steps"] == STEPS
    assert doc["topics"]["/auv1/wrench"]["type"] == "geometry_msgs/msg/WrenchStamped"
    for f in doc["followers"]:
        assert f["wrench_topic"] == f"/{f['name']}/wrench"
        assert len(f["channel_updates"]) == 5 and isinstance(f["wrench_messages"], int)
        assert f["baseline_updates"] == [STEPS] * 5  # the TTM bag updates every step
    ttm_rep = count_bag(ttm)
    assert all(f.wrench_messages == STEPS for f in ttm_rep.followers)


def test_count_reads_a_bag_written_by_rosbag2(capsys: pytest.CaptureFixture[str]) -> None:
    fixture = Path(__file__).resolve().parents[1] / "fixtures" / "rosbag2"
    assert main(["count", str(fixture / "talker.mcap")]) == 0
    out = capsys.readouterr().out
    assert "/topic" in out and "/rosout" in out
    rep = count_bag(fixture / "talker.mcap")
    assert rep.topics["/topic"]["count"] == 10 and rep.topics["/rosout"]["count"] == 10
    assert rep.topics["/parameter_events"]["count"] == 0
