"""Free-running mode (``ros.clock: wall``) and driving the follower nodes by remapping.

Real nodes over real DDS in their own domain. Timings are never asserted: what is checked is
what must hold whatever the machine's load (counts agree, nothing waits, every step recorded),
and equality with the engine exactly when the run reports it met every deadline.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from auv_formation.bag import read_metadata_records
from auv_formation.config.dump import config_to_yaml
from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.launch import launch
from tests.conftest import paper_config
from tests.ros.helpers import StepWatch, isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]

STEPS = 300
FREE = ("ros.clock=wall", f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=5",
        "ros.discovery_timeout=30")


def _summary(bag: Path) -> dict:
    return json.loads(read_metadata_records(bag)["auv_formation_recording"]["summary"])


@pytest.mark.parametrize("composed", [True, False])
def test_free_running_records_every_step_and_the_counts_agree(tmp_path: Path,
                                                               composed: bool) -> None:
    """On a loaded machine the wrenches come late (free-running: they are applied when they
    arrive) and the formation may cross a barrier ("barrier crossed at step 91" was seen);
    ``on_violation: saturate`` keeps the run going, since what is checked here is the
    recording and the counts, which must agree however late anything was."""
    cfg = paper_config(*FREE, "controller.on_violation=saturate")
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=composed, quiet=True)
    assert res.code == 0, res
    rep = count_bag(bag)
    assert rep.problems == []
    assert "/lockstep/tick" not in rep.topics  # the leader follows /clock
    assert rep.topics["/clock"]["count"] == STEPS
    for t in ("/auv1/pose", "/auv2/pose", "/leader/reference", "/auv1/estimate"):
        assert rep.topics[t]["count"] == STEPS, t
    for f in rep.followers:
        assert f.controller_count == f.plant_count == f.bag_count > 0
    finals = _summary(bag)["final_counters"]
    plant = finals["/plant"]
    assert plant["clock"] == "wall" and int(plant["steps"]) == STEPS
    rr = read_run(bag)
    for f in rr.followers:  # a step the controller skipped has no acknowledgement
        skipped = int(finals[f"/{f.name}/controller"]["skipped_steps"])
        assert int(f.acked.sum()) + skipped == STEPS
    late = int(plant["late_steps"]) + int(plant["late_inputs"])
    stale = sum(int(v.get("stale_inputs", 0)) + int(v.get("stale_references", 0))
                + int(v.get("skipped_steps", 0)) for v in finals.values())
    if late == 0 and stale == 0:
        # every input was in time: free-running is the lockstep computation, to the bit
        eng = simulate(cfg, progress=False)
        for i, f in enumerate(rr.followers):
            np.testing.assert_array_equal(f.fired, eng.fired[:, i])
            np.testing.assert_allclose(f.eta, eng.eta[:STEPS, i], rtol=0, atol=1e-9)


def _truth_states(bag: Path, follower: str) -> tuple[np.ndarray, np.ndarray]:
    """Every step's true pose eta (from the project's reader) and body velocity sigma (read
    by mcap-ros2-support, an independent reader) of one follower."""
    from mcap_ros2.reader import read_ros2_messages

    eta = read_run(bag).followers[[f.name for f in read_run(bag).followers].index(follower)].eta
    sigma = np.full_like(eta, np.nan)
    with next(bag.glob("*.mcap")).open("rb") as fh:
        for m in read_ros2_messages(fh, topics=[f"/{follower}/truth"]):
            t = m.ros_msg.twist.twist
            sigma[m.log_time_ns // 10_000_000] = [t.linear.x, t.linear.y, t.linear.z,
                                                  t.angular.y, t.angular.z]
    return eta, sigma


def _replay(cfg, row: int, eta0: np.ndarray, sigma0: np.ndarray, k0: int, steps: int,
            tau: np.ndarray) -> np.ndarray:
    """Follower ``row``'s plant from its true state at step k0, integrated ``steps`` steps
    with the body wrench ``tau`` held (the same RK4 kernel as the plant node)."""
    from auv_formation.scenario import build_scenario
    from plant_sim.plant import Plant

    sc = build_scenario(cfg, validate_config=False)
    plant = Plant(sc.params, eta0[None].copy(), sigma0[None].copy(), sc.disturbance, sc.dt,
                  cfg.simulation.plant_substeps, sc.transport,
                  row_ids=np.array([row], dtype=np.int64))
    plant.k = k0
    plant.held[0] = tau
    for _ in range(steps):
        plant.step()
    return plant.eta[0].copy()


def test_a_free_running_plant_waits_for_nobody(tmp_path: Path) -> None:
    """SIGKILL one controller mid-run (at a given step): the plant keeps its clock and
    finishes every step, and its command watchdog zeroes the dead controller's held wrench
    (in lockstep the same kill ends the run with a timeout naming the controller). The
    applied input is checked from the bag: from the cut on, auv2's recorded true state is
    the one a zero input gives, not the one its last wrench would."""
    cfg = paper_config("ros.clock=wall", "simulation.duration=8.0", "ros.step_timeout=3",
                       "ros.discovery_timeout=30", "ros.input_watchdog=1")
    bag = tmp_path / "bag"
    procs: dict[str, subprocess.Popen[bytes]] = {}
    started = threading.Event()
    out: dict[str, object] = {}

    def on_started(p: dict[str, subprocess.Popen[bytes]]) -> None:
        procs.update(p)
        started.set()

    with isolated_ros_env():
        watch = StepWatch(cfg.simulation.dt_ns)
        try:
            t = threading.Thread(target=lambda: out.update(r=launch(
                cfg, str(bag), quiet=True, on_started=on_started)), daemon=True)
            t.start()
            assert started.wait(30)
            watch.wait_for(200)
            procs["controller:auv2"].send_signal(signal.SIGKILL)
            t.join(120)
        finally:
            watch.close()
    assert not t.is_alive()
    res = out["r"]
    assert res.returncodes["controller:auv2"] == -signal.SIGKILL
    assert res.returncodes["plant"] == 0
    run = _summary(bag)["run"]
    assert run["ok"] and run["steps_done"] == 800
    rep = count_bag(bag)
    assert rep.topics["/auv2/pose"]["count"] == 800
    acks = rep.topics["/auv2/ack"]["count"]
    assert 0 < acks < 800  # auv2's controller stopped answering; the plant went on
    plant = _summary(bag)["final_counters"]["/plant"]
    cut, first = int(plant["watchdog_steps:auv2"]), int(plant["watchdog_first_step:auv2"])
    rr = read_run(bag)
    last_ack = int(np.flatnonzero(rr.followers[1].acked)[-1])
    # cut for good, 1 s (100 of the plant's steps) after it last heard from the controller,
    # which is no earlier than that controller's last acknowledgement
    assert first >= last_ack + 100 and cut == 800 - first
    assert int(plant["watchdog_steps:auv1"]) == 0  # a live controller is never cut
    assert plant["watchdog_first_step:auv1"] == "-1"
    # what the plant applied from the cut on: zero (replayed from the recorded true state)
    eta, sigma = _truth_states(bag, "auv2")
    n = 799 - first
    zero = _replay(cfg, 1, eta[first], sigma[first], first, n, np.zeros(5))
    np.testing.assert_allclose(eta[799], zero, rtol=0, atol=1e-9)
    held = rr.followers[1].tau[first - 1]  # the wrench the dead controller left on
    assert np.abs(held).max() > 1.0
    kept = _replay(cfg, 1, eta[first], sigma[first], first, n, held)
    assert np.abs(kept - eta[799]).max() > 1e-3  # the replay tells the two apart


def test_follower_nodes_drive_a_plant_published_under_foreign_names(tmp_path: Path) -> None:
    """The plant's auv1 topics are remapped to a foreign vehicle's names; auv1's observer and
    controller are pointed at them with the usual ``--ros-args -r`` rules, free-running."""
    cfg_path = tmp_path / "c.yaml"
    cfg = paper_config(*FREE)
    cfg_path.write_text(config_to_yaml(cfg))
    exe = Path(sys.executable).parent
    odom, thrust = "/myauv/odom", "/myauv/thruster_manager/input_stamped"
    plant_side = ["--ros-args", "-r", f"/auv1/pose:={odom}", "-r", f"/auv1/wrench:={thrust}"]
    follower_side = ["--ros-args", "-r", f"pose:={odom}", "-r", f"wrench:={thrust}"]
    bag = tmp_path / "bag"
    cmds = [
        ["auv-plant", *plant_side],
        ["auv-leader"],
        ["auv-observer", "--follower", "auv1", *follower_side],
        ["auv-controller", "--follower", "auv1", *follower_side],
        ["auv-observer", "--follower", "auv2"],
        ["auv-controller", "--follower", "auv2"],
        ["auv-recorder", "--bag", str(bag), *plant_side],
    ]
    with isolated_ros_env():
        procs = []
        for c in cmds:
            args = [str(exe / c[0]), "--config", str(cfg_path)]
            if "--ros-args" in c:
                i = c.index("--ros-args")
                args += c[1:i] + c[i:]
            else:
                args += c[1:]
            procs.append(subprocess.Popen(args, env=dict(os.environ),
                                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                          start_new_session=True))
        try:
            rcs = [p.wait(timeout=120) for p in procs]
        finally:
            for p in procs:
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGKILL)
    assert rcs == [0] * len(cmds), [p.stderr.read().decode()[-800:] for p in procs]
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        wrench_conn = [c for c in reader.connections if c.topic == thrust]
        frames = {reader.deserialize(raw, c.msgtype).header.frame_id
                  for c, _, raw in reader.messages(connections=wrench_conn)}
    assert "/auv1/pose" not in counts and "/auv1/wrench" not in counts
    assert counts[odom] == STEPS and counts["/auv2/pose"] == STEPS
    finals = _summary(bag)["final_counters"]
    sent = int(finals["/auv1/controller"]["messages_sent"])
    assert 0 < sent == int(finals["/plant"]["messages_received:auv1"]) == counts[thrust]
    assert frames == {"auv1/base_link_frd"}
    # the follower nodes subscribed and published under the foreign names
    assert int(finals["/auv1/observer"][f"received:{odom}"]) == STEPS
    assert int(finals["/auv1/controller"][f"published:{thrust}"]) == sent


def test_the_clock_comparison_reports_each_runs_tail(tmp_path: Path,
                                                     capfd: pytest.CaptureFixture[str]) -> None:
    """``python -m auv_formation.clock_study``: the same scenario lockstep and free-running,
    compared from the two bags. Every figure is recomputed here from the bags (the tail RMS
    of e1 over the last metrics.tail_fraction of the steps, not the whole run; the largest
    pose difference; the steps fired differently) and the lockstep figures against the
    engine."""
    from auv_formation import clock_study as freerun

    steps = 400
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(config_to_yaml(paper_config(f"simulation.duration={steps * 0.01}",
                                                    "ros.step_timeout=10",
                                                    "ros.discovery_timeout=30")))
    out = tmp_path / "clocks"
    with isolated_ros_env():
        rc = freerun.main([str(cfg_path), "--out", str(out), "--composed"])
    doc = json.loads((out / "clocks.json").read_text())
    assert rc == 0, doc
    printed = capfd.readouterr().out
    assert "| | lockstep | free-running |" in printed
    cfg = paper_config(f"simulation.duration={steps * 0.01}")
    eng = simulate(cfg, progress=False)
    runs = {name: read_run(out / name) for name in ("lockstep", "free")}
    tail = slice(int(steps * (1 - cfg.metrics.tail_fraction)), steps)
    for name, rr in runs.items():
        d = doc[name]
        assert d["exit"] == 0 and d["ok"] and d["steps"] == steps and d["counts_agree"]
        for f in rr.followers:
            e1 = f.e1
            want = float(np.sqrt(np.nanmean(e1[tail] ** 2, axis=0)).max())
            whole = float(np.sqrt(np.nanmean(e1 ** 2, axis=0)).max())
            assert d["tail_rms_e1"][f.name] == pytest.approx(want, rel=1e-12, abs=0)
            assert whole > 2 * want  # the transient: a whole-run figure would differ
            assert d["wrench_messages"][f.name] == int(f.wrench_steps.size)
    lock = doc["lockstep"]
    assert lock["late_steps"] == lock["late_inputs"] == lock["late_ticks"] == 0
    assert list(lock["wrench_messages"].values()) == eng.sent.sum(axis=0).tolist()
    a, b = runs["lockstep"], runs["free"]
    pairs = list(zip(a.followers, b.followers, strict=True))
    assert doc["max_abs_eta_difference"] == max(
        float(np.nanmax(np.abs(fa.eta - fb.eta))) for fa, fb in pairs)
    assert doc["steps_fired_differently"] == sum(
        int(np.any(fa.fired != fb.fired, axis=1).sum()) for fa, fb in pairs)
    assert doc["free"]["wall_s"] >= steps * 0.01 * 0.99  # free-running keeps the wall clock
