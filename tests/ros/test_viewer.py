"""What a viewer gets from a lockstep run: transforms (live ``TransformStamped``, the bag's
``tf2_msgs/TFMessage`` on ``/tf`` and ``/tf_static``) and ``/formation/poses``, read back by
two independent readers and compared with the true states in the same bag and the engine."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader

from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.ros.launch import launch
from auv_formation.ros.topics import every
from msgs_adapters.frames import ENU_FROM_NED, FLU_FROM_FRD
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

STEPS = 300
SHORT = (f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
         "ros.discovery_timeout=30")
NAMES = ("auv1", "auv2")


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    cfg = paper_config(*SHORT)
    bag = tmp_path_factory.mktemp("viewer") / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=True, quiet=True)
    assert res.code == 0, res
    return bag, cfg


def _mcap(bag: Path, topics: list[str]) -> dict[str, list]:
    out: dict[str, list] = {t: [] for t in topics}
    with next(bag.glob("*.mcap")).open("rb") as fh:
        for m in read_ros2_messages(fh, topics=topics):
            out[m.channel.topic].append((m.log_time_ns, m.ros_msg))
    return out


def _rosbags(bag: Path, topics: list[str]) -> dict[str, list]:
    out: dict[str, list] = {t: [] for t in topics}
    with AnyReader([bag]) as reader:  # type hashes checked against metadata.yaml
        conns = [c for c in reader.connections if c.topic in topics]
        for c, t, raw in reader.messages(connections=conns):
            out[c.topic].append((t, reader.deserialize(raw, c.msgtype)))
    return out


def _truth(bag: Path) -> dict[str, dict[int, object]]:
    """The true pose of each follower per log time (ns), from /<f>/truth in the same bag."""
    got = _mcap(bag, [f"/{n}/truth" for n in NAMES])
    return {n: {t: m.pose.pose for t, m in got[f"/{n}/truth"]} for n in NAMES}


def _xyz(v: object) -> tuple[float, ...]:
    return (v.x, v.y, v.z)


def _xyzw(q: object) -> tuple[float, ...]:
    return (q.x, q.y, q.z, q.w)


def test_tf_static_holds_the_fixed_links_once(run) -> None:
    bag, _ = run
    for got in (_mcap(bag, ["/tf_static"]), _rosbags(bag, ["/tf_static"])):
        (only,) = got["/tf_static"]
        t, msg = only
        assert t == 0
        links = [(tr.header.frame_id, tr.child_frame_id, _xyz(tr.transform.translation),
                  _xyzw(tr.transform.rotation)) for tr in msg.transforms]
        assert links == [("world", "world_ned", (0.0, 0.0, 0.0), ENU_FROM_NED),
                         *((f"{n}/base_link_frd", f"{n}/base_link", (0.0, 0.0, 0.0),
                            FLU_FROM_FRD) for n in NAMES)]


def test_tf_is_every_follower_s_true_pose_every_viewer_period(run) -> None:
    bag, cfg = run
    truth = _truth(bag)
    eng = simulate(cfg, progress=False)
    period = every(cfg.ros.viewer_period, cfg.simulation.dt)
    want_steps = list(range(0, STEPS, period))
    for got in (_mcap(bag, ["/tf"]), _rosbags(bag, ["/tf"])):
        seen: dict[str, list[int]] = {n: [] for n in NAMES}
        for t, msg in got["/tf"]:
            (tr,) = msg.transforms
            assert tr.header.stamp.sec * 10**9 + tr.header.stamp.nanosec == t
            assert tr.header.frame_id == "world_ned"
            n = tr.child_frame_id.removesuffix("/base_link_frd")
            pose = truth[n][t]  # the same numbers as the true state at that step, bit for bit
            assert _xyz(tr.transform.translation) == _xyz(pose.position)
            assert _xyzw(tr.transform.rotation) == _xyzw(pose.orientation)
            k = t // cfg.simulation.dt_ns
            np.testing.assert_allclose(_xyz(tr.transform.translation),
                                       eng.eta[k, NAMES.index(n), :3], rtol=0, atol=1e-9)
            seen[n].append(k)
        assert {n: sorted(v) for n, v in seen.items()} == {n: want_steps for n in NAMES}


def test_formation_poses_are_the_true_poses_in_config_order(run) -> None:
    bag, cfg = run
    truth = _truth(bag)
    period = every(cfg.ros.viewer_period, cfg.simulation.dt)
    for got in (_mcap(bag, ["/formation/poses"]), _rosbags(bag, ["/formation/poses"])):
        msgs = got["/formation/poses"]
        assert [t for t, _ in msgs] == [k * cfg.simulation.dt_ns
                                        for k in range(0, STEPS, period)]
        for t, msg in msgs:
            assert msg.header.frame_id == "world_ned"
            assert len(msg.poses) == len(NAMES)
            for n, p in zip(NAMES, msg.poses, strict=True):
                assert _xyz(p.position) == _xyz(truth[n][t].position)
                assert _xyzw(p.orientation) == _xyzw(truth[n][t].orientation)


def test_the_live_transform_topics_are_recorded_and_counted(run) -> None:
    bag, cfg = run
    rep = count_bag(bag)
    assert rep.problems == []
    n_views = len(range(0, STEPS, every(cfg.ros.viewer_period, cfg.simulation.dt)))
    counts = {t: s["count"] for t, s in rep.topics.items()}
    assert counts["/formation/tf_static"] == 1 and counts["/tf_static"] == 1
    for n in NAMES:
        assert counts[f"/{n}/tf"] == n_views and counts[f"/{n}/tf_static"] == 1
    assert counts["/tf"] == len(NAMES) * n_views
    assert counts["/formation/poses"] == counts["/formation/markers"] == n_views
    live = _mcap(bag, ["/auv2/tf", "/auv2/tf_static"])
    (_, st), = live["/auv2/tf_static"]
    assert (st.header.frame_id, st.child_frame_id) == ("auv2/base_link_frd", "auv2/base_link")
    assert {m.child_frame_id for _, m in live["/auv2/tf"]} == {"auv2/base_link_frd"}
