"""The stack fails loudly and loses nothing: bad messages, dead nodes, killed recorders,
interrupts, broken barriers, lossy links, and two runs side by side.

Every test starts real nodes over real DDS in its own domain and never waits unboundedly.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from auv_formation.bag import is_complete, read_metadata_records
from auv_formation.cli import main
from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.inbox import StepInbox
from auv_formation.ros.launch import launch
from msgs_adapters import BadMessageError
from tests.conftest import PAPER, paper_config
from tests.ros.helpers import isolated_ros_env, run_split

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

FAST = ("ros.step_timeout=2", "ros.discovery_timeout=30")


def _finals(bag: Path) -> dict[str, dict[str, str]]:
    summary = json.loads(read_metadata_records(bag)["auv_formation_recording"]["summary"])
    return summary["final_counters"]


def _readable(bag: Path) -> int:
    """The bag is finished and rosbags reads it: total message count."""
    assert (bag / "metadata.yaml").is_file()
    assert is_complete(next(bag.glob("*.mcap")))
    with AnyReader([bag]) as reader:
        return sum(c.msgcount for c in reader.connections)


# ------------------------------------------------------------------ bad messages


def test_bad_messages_are_refused_counted_and_change_nothing(tmp_path: Path) -> None:
    # the injector is also an intruder on /auv2/wrench and /auv1/ack: reported, not stopped.
    # It injects on given steps, just before the leader answers them (InjectingLeader), so
    # what is sent does not depend on the machine's speed
    cfg = paper_config("simulation.duration=12.0", "ros.on_intruder=report", *FAST)
    bag = tmp_path / "bag"
    steps = set(range(40, 1001, 40))
    with isolated_ros_env():
        res, leader = run_split(cfg, str(bag), steps)
    inj = leader.injector
    assert res.code == 0, res
    assert sorted(leader.injected) == sorted(steps)
    assert inj.sent == {"pose": 3 * len(steps), "estimate": len(steps),
                        "reference": len(steps), "ack": len(steps), "wrench": len(steps)}
    finals = _finals(bag)

    def refused(node: str, topic: str) -> int:
        return sum(int(v) for k, v in finals[node].items()
                   if k.startswith(f"rejected:{topic}:"))

    # every injected message reached every subscriber of its topic and was refused there
    assert refused("/auv1/observer", "/auv1/pose") == inj.sent["pose"]
    assert refused("/auv1/controller", "/auv1/pose") == inj.sent["pose"]
    assert refused("/auv2/controller", "/auv2/estimate") == inj.sent["estimate"]
    assert refused("/auv1/controller", "/leader/reference") == inj.sent["reference"]
    assert refused("/auv2/controller", "/leader/reference") == inj.sent["reference"]
    assert refused("/plant", "/auv1/ack") == inj.sent["ack"]
    assert refused("/auv1/observer", "/auv1/ack") == inj.sent["ack"]
    assert refused("/plant", "/auv2/wrench") == inj.sent["wrench"]
    assert finals["/plant"]["intruders"] == "/injector on /auv1/ack; /injector on /auv2/wrench"
    reasons = " ".join(finals["/auv1/observer"])
    assert "not finite" in reasons and "the past" in reasons and "the future" in reasons
    # nothing the stack computed moved: the run equals the engine, bit for bit
    rr = read_run(bag)
    eng = simulate(cfg, progress=False)
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        np.testing.assert_array_equal(f.u_eq, eng.signals["u_eq"][:, i])
        assert np.isfinite(f.u_eq).all() and np.isfinite(f.v_hat).all()
    # the recording keeps the foreign messages; the count says the bag holds more
    # wrenches than the controller sent, instead of hiding it
    rep = count_bag(bag)
    assert any("auv2" in p and "counts differ" in p for p in rep.problems)
    assert rep.followers[0].counts_agree
    assert rep.intruders == ["/injector on /auv1/ack", "/injector on /auv2/wrench"]


def test_a_refused_step_holds_the_last_good_value() -> None:
    box: StepInbox[str] = StepInbox("/x/pose")
    box.put(0, "good-0")
    assert box.take(0) == "good-0"
    with pytest.raises(BadMessageError, match="the past"):
        box.put(0, "again")
    with pytest.raises(BadMessageError, match="the future"):
        box.put(9, "late")
    box.refused[1] = time.monotonic() - 1.0  # the only message of step 1 was refused
    assert not box.substitute_due(1, time.monotonic(), grace=5.0)
    assert box.substitute_due(1, time.monotonic(), grace=0.5)
    box.put(1, box.last)
    assert box.take(1) == "good-0"


# ------------------------------------------------------------------ dead nodes


def _launch_in_thread(cfg, bag: Path, composed: bool = False):
    procs: dict[str, subprocess.Popen[bytes]] = {}
    out: dict[str, object] = {}
    started = threading.Event()

    def on_started(p: dict[str, subprocess.Popen[bytes]]) -> None:
        procs.update(p)
        started.set()

    def run() -> None:
        out["result"] = launch(cfg, str(bag), composed=composed, quiet=True,
                               on_started=on_started)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    assert started.wait(30)
    return t, procs, out


def _wait_for_progress(bag: Path, timeout: float = 60.0, size: int = 200_000) -> None:
    """Until the recording on disk is ``size`` bytes long (AssertionError after timeout)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        files = list(bag.glob("*.mcap"))
        if files and files[0].stat().st_size > size:
            return
        time.sleep(0.1)
    raise AssertionError(f"the recording did not reach {size} bytes within {timeout:g} s")


def test_a_killed_node_ends_the_run_naming_it(tmp_path: Path) -> None:
    cfg = paper_config("simulation.duration=300.0", *FAST)
    bag = tmp_path / "bag"
    with isolated_ros_env():
        t, procs, out = _launch_in_thread(cfg, bag)
        _wait_for_progress(bag)
        procs["observer:auv1"].send_signal(signal.SIGKILL)
        t.join(120)
    assert not t.is_alive()
    res = out["result"]
    assert res.code == 1
    assert res.returncodes["observer:auv1"] == -signal.SIGKILL
    assert "observer:auv1 (killed by SIGKILL)" in res.message
    assert all(p.poll() is not None for p in procs.values())  # nothing left behind
    assert _readable(bag) > 0
    run = read_run(bag, signals=False).run
    assert run is not None and not run["ok"]
    assert "lockstep timed out" in run["reason"] and "/auv1/observer" in run["reason"]
    assert run["steps_done"] < 30000


def test_a_killed_recorder_leaves_a_recoverable_bag(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    cfg = paper_config("simulation.duration=40.0", *FAST)
    bag = tmp_path / "bag"
    with isolated_ros_env():
        t, procs, out = _launch_in_thread(cfg, bag)
        # several chunks on disk (what is there, not how long it took to get there)
        _wait_for_progress(bag, timeout=120, size=400_000)
        procs["recorder"].send_signal(signal.SIGKILL)
        t.join(120)
    res = out["result"]
    assert res.code == 1 and res.returncodes["recorder"] == -signal.SIGKILL
    assert res.returncodes["plant"] == 0  # the run itself went on to the end
    assert not (bag / "metadata.yaml").exists()
    assert main(["recover", str(bag)]) == 0
    said = capsys.readouterr().out
    kept = int(said.split("recovered ", 1)[1].split(" ", 1)[0])
    assert kept > 1000
    assert _readable(bag) == kept
    rr = read_run(bag, signals=False)
    assert rr.steps > 100 and rr.run is None  # no end-of-run record: it was cut


# ------------------------------------------------------------------ interrupts


@pytest.mark.parametrize(("sig", "composed"), [(signal.SIGINT, False), (signal.SIGTERM, False),
                                               (signal.SIGINT, True), (signal.SIGTERM, True)])
def test_an_interrupt_stops_every_node_and_finishes_the_bag(tmp_path: Path, sig: int,
                                                            composed: bool) -> None:
    bag = tmp_path / "bag"
    exe = Path(sys.executable).parent / "auv-formation"
    cmd = [str(exe), "launch", str(PAPER), "--bag", str(bag), "--no-count",
           "--set", "ros.step_timeout=2"] + (["--composed"] if composed else [])
    with isolated_ros_env():
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                start_new_session=True)
        try:
            _wait_for_progress(bag)
            t0 = time.monotonic()
            os.kill(proc.pid, sig)
            rc = proc.wait(timeout=30)
            took = time.monotonic() - t0
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    assert rc == 128 + sig, proc.stderr.read().decode()[-2000:]
    assert took < 15
    assert _readable(bag) > 0
    left = subprocess.run(["pgrep", "-f", str(bag)], capture_output=True, text=True)
    assert left.stdout.strip() == ""


# ------------------------------------------------------------------ broken barrier


def test_a_broken_barrier_stops_or_saturates_as_configured(tmp_path: Path) -> None:
    broken = ("followers[1].initial_velocity=[6, 0, 0, 0, 0]", "simulation.duration=5.0", *FAST)
    with isolated_ros_env():
        stop = launch(paper_config(*broken), str(tmp_path / "stop"), composed=True, quiet=True)
        sat = launch(paper_config(*broken, "controller.on_violation=saturate"),
                     str(tmp_path / "sat"), composed=True, quiet=True)
    assert stop.code == 1 and "barrier crossed: follower auv2 channel 1" in stop.message
    eng = simulate(paper_config(*broken), progress=False)
    assert eng.stop_reason is not None and eng.stop_reason in stop.message  # the same words
    run = read_run(tmp_path / "stop", signals=False)
    assert run.run["steps_done"] == eng.steps_done == eng.violations[0].step
    assert sat.code == 0
    finals = _finals(tmp_path / "sat")
    assert int(finals["/auv2/controller"]["constraint_violations"]) > 0
    rr = read_run(tmp_path / "sat")
    f = rr.followers[1]
    assert (f.flags & 1).any() and np.isfinite(f.u_eq).all() and np.isfinite(f.u_bar).all()


# ------------------------------------------------------------------ lossy link


def test_a_lossy_link_drops_reproducibly_in_one_place(tmp_path: Path) -> None:
    lossy = ("transport.drop_probability=0.3", "transport.seed=7", "simulation.duration=6.0",
             *FAST)
    with isolated_ros_env():
        res = launch(paper_config(*lossy), str(tmp_path / "bag"), composed=True, quiet=True)
    assert res.code == 0
    eng = simulate(paper_config(*lossy), progress=False)
    rr = read_run(tmp_path / "bag")
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        np.testing.assert_allclose(f.eta, eng.eta[:600, i], rtol=0, atol=1e-9)
    plant = _finals(tmp_path / "bag")["/plant"]
    dropped, offered = int(plant["link_dropped"]), int(plant["link_offered"])
    assert 0.2 < dropped / offered < 0.4
    # the plant received every message; the link, not DDS, dropped them
    rep = count_bag(tmp_path / "bag")
    assert all(f.counts_agree for f in rep.followers)
    applied = sum(int(plant[f"messages_applied:{n}"]) for n in ("auv1", "auv2"))
    assert applied == offered - dropped


# ------------------------------------------------------------------ isolation


def test_two_runs_at_once_in_different_domains_do_not_see_each_other(tmp_path: Path) -> None:
    exe = Path(sys.executable).parent / "auv-formation"
    procs = []
    with isolated_ros_env() as d1:
        with isolated_ros_env() as d2:
            assert d1 != d2
            for d, name in ((d1, "a"), (d2, "b")):
                env = {**os.environ, "ROS_DOMAIN_ID": str(d)}
                procs.append(subprocess.Popen(
                    [str(exe), "launch", str(PAPER), "--bag", str(tmp_path / name),
                     "--composed", "--no-count", "--set", "simulation.duration=5.0"],
                    env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE))
            rcs = [p.wait(timeout=120) for p in procs]
    assert rcs == [0, 0], [p.stderr.read().decode()[-1500:] for p in procs]
    eng = simulate(paper_config("simulation.duration=5.0"), progress=False)
    for name in ("a", "b"):
        rep = count_bag(tmp_path / name)
        assert rep.problems == []
        assert rep.topics["/lockstep/ready"]["count"] == 7  # only its own seven nodes
        assert [f.wrench_messages for f in rep.followers] == eng.sent.sum(axis=0).tolist()


def test_a_delayed_link_is_applied_in_the_same_place_as_in_the_engine(tmp_path: Path) -> None:
    delayed = ("transport.delay_steps=5", "simulation.duration=4.0", *FAST)
    with isolated_ros_env():
        res = launch(paper_config(*delayed), str(tmp_path / "bag"), composed=True, quiet=True)
    assert res.code == 0
    eng = simulate(paper_config(*delayed), progress=False)
    undelayed = simulate(paper_config("simulation.duration=4.0"), progress=False)
    assert not np.array_equal(eng.eta, undelayed.eta)  # the delay does something
    rr = read_run(tmp_path / "bag")
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        np.testing.assert_allclose(f.eta, eng.eta[:400, i], rtol=0, atol=1e-9)
