"""Faults in free-running mode (``ros.clock: wall``), and what the plant says about them: a
plant stopped for seconds (it drops the ticks it missed instead of integrating a backlog,
and blames no controller for its own silence), a killed leader (the controllers stop, naming
it, instead of holding a frozen reference), the end of a short run (the counts hold what
was still in flight), and a holding controller at the smallest watchdog (its
acknowledgements keep it alive).

Real nodes over real DDS in their own domain. Faults are applied on a step of the run
(:class:`~tests.ros.helpers.StepWatch`), never after a sleep, and what is asserted holds
however loaded the machine is.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from auv_formation.bag import read_metadata_records
from auv_formation.config import load_config
from auv_formation.counting import count_bag
from auv_formation.recording import read_run
from auv_formation.ros.launch import LaunchResult, launch
from tests.conftest import ROOT, paper_config
from tests.ros.helpers import StepWatch, isolated_ros_env, launch_and_act

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

FREE = ("ros.clock=wall", "ros.discovery_timeout=30")


def _summary(bag: Path) -> dict:
    return json.loads(read_metadata_records(bag)["auv_formation_recording"]["summary"])


def _launch_and(cfg, bag: Path, at_step: int, act) -> LaunchResult:
    """Launch ``cfg`` as processes; at step ``at_step`` call ``act(processes, step_watch)``."""
    res, procs = launch_and_act(cfg, str(bag), at_step, act)
    assert all(p.poll() is not None for p in procs.values())  # nothing left behind
    return res


def test_a_stalled_plant_drops_its_missed_ticks_and_blames_no_controller(tmp_path: Path) -> None:
    """SIGSTOP the plant for 3 s at step 150, then SIGCONT. Before: both live controllers
    were cut by the watchdog ("no acknowledgement ... input zeroed") and the plant then
    integrated the ~300 missed steps in one burst (step 387 -> 655 in 6 ms), open loop.
    Later, with Fast DDS's 3 s heartbeat, about half the runs lost one sample to the stopped
    plant and got the next 150 steps of wrenches in one burst 1.5 s late (reliable readers
    deliver in order), ran open loop and crossed a barrier; the nodes' DDS profile
    (auv_formation/data/fastdds.xml: 50 ms) repairs such a gap within a few steps."""
    cfg = paper_config(*FREE, "simulation.duration=6.0", "ros.step_timeout=10",
                       "ros.input_watchdog=2")
    bag = tmp_path / "bag"
    stall = 3.0

    def stop_plant(procs: dict[str, subprocess.Popen[bytes]], _: StepWatch) -> None:
        procs["plant"].send_signal(signal.SIGSTOP)
        time.sleep(stall)  # the fault itself: a plant that cannot run for 3 s
        procs["plant"].send_signal(signal.SIGCONT)

    with isolated_ros_env():
        res = _launch_and(cfg, bag, 150, stop_plant)
    assert res.code == 0, res
    summary = _summary(bag)
    assert summary["run"]["ok"] and summary["run"]["steps_done"] == 600
    plant = summary["final_counters"]["/plant"]
    # the plant's own stall is not the controllers' silence
    assert plant["watchdog_steps:auv1"] == plant["watchdog_steps:auv2"] == "0"
    # it said it was late: the first tick after the stall came >= 3 s after its step was
    # due, and the floor(3 s / dt) - 1 ticks it missed were dropped, not integrated
    assert float(plant["longest_late_s"]) >= stall - 0.01
    assert int(plant["dropped_ticks"]) >= round(stall / 0.01) - 1
    assert int(plant["late_ticks"]) >= 1
    # no input held back for a heartbeat of seconds after the stall (the burst was 1.5 s)
    assert float(plant["input_latency_p99_us"]) < 0.5e6, plant["input_latency_p99_us"]
    # every step was still published and recorded once, and the counts agree
    rep = count_bag(bag)
    assert rep.topics["/auv1/pose"]["count"] == 600 and rep.topics["/clock"]["count"] == 600
    assert rep.problems == [] and all(f.counts_agree for f in rep.followers)


@pytest.mark.parametrize("clock", ["wall", "sim"])
def test_a_killed_leader_is_named(tmp_path: Path, clock: str) -> None:
    """SIGKILL the leader at step 100. Free-running, the controllers used to go on
    acknowledging with the last reference for ever; now a reference that lags the poses by
    ros.step_timeout stops them, naming the leader, and that ends the run. Lockstep, the
    plant's step timeout names it."""
    # lockstep, the plant names the leader from the controllers' stall reports, which they
    # send after half the step timeout: 4 s leaves them 2 s to arrive on a loaded machine
    # (with 2 s, one CI run had the plant end before they came, naming only the silent
    # controllers)
    timeout = 4 if clock == "sim" else 2
    cfg = paper_config(f"ros.clock={clock}", "ros.discovery_timeout=30",
                       "simulation.duration=60.0", f"ros.step_timeout={timeout}")
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = _launch_and(cfg, bag, 100,
                          lambda procs, _: procs["leader"].send_signal(signal.SIGKILL))
    assert res.code == 1
    assert res.returncodes["leader"] == -signal.SIGKILL
    run = _summary(bag)["run"]
    assert not run["ok"] and run["steps_done"] < 6000
    assert "/leader" in run["reason"], run["reason"]
    if clock == "wall":
        assert "no reference from /leader for" in run["reason"]
        assert "is /leader running?" in run["reason"]
        # the leader died first, then a controller stopped because of it: the leader is
        # blamed and the controller's reason says why it stopped
        assert res.first == "leader", res.message
        said = [why for k, why in res.reasons.items() if k.startswith("controller:")]
        assert said and all("no reference from /leader" in why for why in said)
    else:
        assert "lockstep timed out" in run["reason"] and "reference from /leader" in run["reason"]


@pytest.mark.parametrize(("steps", "composed"), [(1, True), (2, True), (5, True), (2, False)])
def test_a_short_free_run_counts_what_was_in_flight(tmp_path: Path, steps: int,
                                                    composed: bool) -> None:
    """Runs of 1, 2 or 5 steps used to end "counts differ: controller 1, plant 0": the plant
    ended before the last wrench arrived (and a composed controller computed a step after
    it had published its final counters). The plant now waits (bounded) for the last
    acknowledgements and the inputs they announce."""
    cfg = paper_config(*FREE, f"simulation.duration={steps * 0.01!r}", "ros.step_timeout=10")
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=composed, quiet=True)
    assert res.code == 0, res
    rep = count_bag(bag)
    assert rep.problems == [], rep.problems
    for f in rep.followers:
        assert f.controller_count == f.plant_count == f.bag_count == f.acked_count > 0
    plant = _summary(bag)["final_counters"]["/plant"]
    assert plant["drain_missing"] == ""


def test_a_starved_controller_cut_by_the_watchdog_is_waited_for_at_the_end(
        tmp_path: Path) -> None:
    """A controller that cannot run (SIGSTOP at step 200 of 300) is cut by the watchdog
    (0.5 s) while the plant goes on to its last step; it resumes once the plant has reached
    the end. The plant waits for it (the acknowledgement of the last step and the inputs it
    announces) instead of ending at once because it was cut: every step is acknowledged and
    the three counts agree. (The plant used to skip a cut controller at the end: it ended the
    run while that controller still had steps to answer, so those were never acknowledged
    and what it sent then escaped the plant's count.) ``on_violation: saturate``: what the
    resumed controller computes with the newest reference (the leader did not stop) may flag
    a barrier, which is not what this test is about."""
    cfg = paper_config(*FREE, "simulation.duration=3.0", "ros.step_timeout=30",
                       "ros.input_watchdog=0.5", "controller.on_violation=saturate")
    bag = tmp_path / "bag"

    def starve(procs: dict[str, subprocess.Popen[bytes]], watch: StepWatch) -> None:
        procs["controller:auv2"].send_signal(signal.SIGSTOP)
        try:
            watch.wait_for(295)
            # the plant publishes nothing while it drains: give it time to get there (only
            # whether the old code fails here depends on this; the new one passes either way)
            time.sleep(1.0)
        finally:
            procs["controller:auv2"].send_signal(signal.SIGCONT)

    with isolated_ros_env():
        res = _launch_and(cfg, bag, 200, starve)
    assert res.code == 0, res
    plant = _summary(bag)["final_counters"]["/plant"]
    assert int(plant["watchdog_first_step:auv2"]) >= 200  # it was cut while it was stopped
    assert plant["drain_missing"] == ""
    rep = count_bag(bag)
    assert rep.problems == [], rep.problems
    for f in rep.followers:
        assert f.controller_count == f.plant_count == f.bag_count == f.acked_count > 0
    finals = _summary(bag)["final_counters"]
    for f in read_run(bag).followers:  # every step answered (a skipped one has no ack)
        skipped = int(finals[f"/{f.name}/controller"]["skipped_steps"])
        assert int(f.acked.sum()) + skipped == 300, f.name


def test_a_holding_controller_is_not_cut_at_the_smallest_watchdog(tmp_path: Path) -> None:
    """The efficient preset held for 0.5 s (``controller.hold``) keeps its wrench for long
    stretches (0.8-0.9 s between wrenches in the engine), but acknowledges every step: at the
    smallest watchdog the configuration accepts (0.5 s), it must never be cut. (Before, only
    inputs counted as hearing from a controller, and a 0.1 s watchdog was accepted, which
    cut the preset itself: gaps up to 0.43 s.)"""
    cfg = load_config(ROOT / "config" / "efficient.yaml",
                      [*FREE, "simulation.duration=8.0", "ros.step_timeout=10",
                       "ros.input_watchdog=0.5", "controller.hold=0.5"])
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=True, quiet=True)
    assert res.code == 0, res
    rr = read_run(bag)
    longest = min(int(np.diff(f.wrench_steps).max()) for f in rr.followers)
    assert longest * cfg.simulation.dt > 0.5  # inputs alone would have let each be cut
    plant = _summary(bag)["final_counters"]["/plant"]
    assert plant["watchdog_steps:auv1"] == plant["watchdog_steps:auv2"] == "0"
