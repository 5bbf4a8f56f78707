"""Bad input and lost tails on real ROS runs: ``count`` on a bag cut short (by a truncated
copy, or where a killed recorder stops), the refused-message counts ``count`` shows, and a
node that fails before the run starts in processes mode.

Real nodes over real DDS in their own domain; bags are cut from real recordings and read
back with ``rosbags``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import SeekingReader
from rosbags.highlevel import AnyReader

from auv_formation.cli import main
from auv_formation.counting import count_bag, table1_text
from auv_formation.ros import launch as launch_mod
from auv_formation.ros.launch import launch
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env, run_split

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

FAST = ("ros.step_timeout=2", "ros.discovery_timeout=30")
#: a discovery timeout no run of this file reaches (pytest's timeout, 300 s, comes first): a
#: launcher that waited for it instead of stopping the others fails on any machine, and one that
#: did not passes however slow the machine is (these asserted a wall time under 60 s)
NEVER_DISCOVERED = ("ros.discovery_timeout=3600",)


@pytest.fixture(scope="module")
def short_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 3 s composed run."""
    bag = tmp_path_factory.mktemp("runs") / "b3"
    with isolated_ros_env():
        res = launch(paper_config("simulation.duration=3.0", *FAST), str(bag), composed=True,
                     quiet=True)
    assert res.code == 0, res
    return bag


def _mcap(bag: Path) -> Path:
    return next(bag.glob("*.mcap"))


def _cut_copy(src: Path, dst: Path, size: int) -> Path:
    dst.mkdir()
    data = _mcap(src).read_bytes()[:size]
    (dst / f"{dst.name}_0.mcap").write_bytes(data)
    return dst


def test_a_run_cut_inside_any_chunk_is_recovered_and_counted(
        short_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with AnyReader([short_bag]) as reader:
        total = sum(c.msgcount for c in reader.connections)
    with open(_mcap(short_bag), "rb") as fh:
        summary = SeekingReader(fh).get_summary()
    assert summary is not None
    end_record = next(m.offset for m in summary.metadata_indexes
                      if m.name == "auv_formation_recording")
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 3  # closed during the run, by size (256 KiB) or by age (0.5 s)
    for i, chunk in enumerate(chunks):
        at = chunk.chunk_start_offset + chunk.chunk_length // 2
        cut = _cut_copy(short_bag, tmp_path / f"cut{i}", at)
        rc = main(["recover", str(cut)])
        if i == 0 and rc == 1:
            # the first chunk holds the channel records; a zstd block decodes only whole
            # (up to 128 KiB), so a cut inside its first block saves nothing: said, untouched
            assert "nothing could be saved" in capsys.readouterr().err
            assert [p.name for p in cut.iterdir()] == [f"cut{i}_0.mcap"]
            continue
        assert rc == 0
        said = capsys.readouterr().out
        kept = int(said.split("recovered ", 1)[1].split(" ", 1)[0])
        assert 0 < kept < total
        assert "lost: the rest of the chunk" in said
        with AnyReader([cut]) as reader:
            assert sum(c.msgcount for c in reader.connections) == kept
        assert main(["count", str(cut)]) == 0  # what can be compared agrees
        out = capsys.readouterr().out
        assert "-> agree" in out and "DISAGREE" not in out and "problem:" not in out
        if at > end_record:  # the recorder's end-of-run record survived: it says what is lost
            assert f"the bag holds {kept} of the {total} messages the recorder wrote" in out
            assert "cannot be compared" in out
        else:
            assert "were lost with the tail of the recording" in out
        rep = count_bag(cut)
        assert rep.problems == [] and all(f.counts_agree for f in rep.followers)
        assert all(f.controller_count is None and f.bag_count == f.acked_count
                   for f in rep.followers)


def test_a_bag_ending_where_a_killed_recorder_stops(short_bag: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # a killed recorder's file ends after its last complete chunk, before the end-of-run
    # record and the final counters: cut the finished file exactly there
    with open(_mcap(short_bag), "rb") as fh:
        summary = SeekingReader(fh).get_summary()
    assert summary is not None
    end_record = next(m.offset for m in summary.metadata_indexes
                      if m.name == "auv_formation_recording")
    chunks = [c for c in summary.chunk_indexes if c.chunk_start_offset < end_record]
    assert chunks, "the recorder closes chunks during the run (by size or by age)"
    cut = _cut_copy(short_bag, tmp_path / "killed", end_record)
    assert main(["recover", str(cut)]) == 0
    capsys.readouterr()
    assert main(["count", str(cut)]) == 0
    out = capsys.readouterr().out
    assert "were lost with the tail of the recording" in out
    assert "refused messages: unknown" in out and "DISAGREE" not in out


def test_count_shows_the_refused_messages(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    # the injector also publishes on /auv2/wrench and /auv1/ack: reported, not stopped
    # (injected on given steps as the leader answers them: the counts do not depend on
    # the machine's speed)
    # a long step timeout: the plant stands in for a step whose only message was refused after
    # 0.2 x ros.step_timeout; with 2 s (0.4 s) a controller slowed by a loaded machine came
    # after that, and its own wrench was refused too (16 refusals for 15 injected, in CI)
    cfg = paper_config("simulation.duration=8.0", "ros.on_intruder=report",
                       "ros.step_timeout=30", "ros.discovery_timeout=30")
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res, leader = run_split(cfg, str(bag), set(range(40, 601, 40)))
    inj = leader.injector
    assert res.code == 0, res
    assert inj.sent["wrench"] == 15
    rep = count_bag(bag)
    refused_wrench = rep.rejected["/plant"]
    text = table1_text(rep)
    assert "refused messages (counted by the receiving node, never used):" in text
    n = sum(v for k, v in refused_wrench.items() if k.startswith("/auv2/wrench:"))
    assert n == inj.sent["wrench"]
    assert ("intruders (publishers the graph does not name, on topics the plant obeys; "
            "ros.on_intruder: report let the run go on): /injector on /auv1/ack; "
            "/injector on /auv2/wrench") in text
    for what, count in refused_wrench.items():
        assert f"/plant: {what}: {count}" in text


def _failing(role: str):
    real = launch_mod._script

    def script(r: str) -> list[str]:
        if r == role:  # a node that cannot start: says why on stderr, exits 3
            return [sys.executable, "-c", "import sys, time; time.sleep(0.5); "
                    "print('RuntimeError: the sonar driver is missing', file=sys.stderr); "
                    "sys.exit(3)"]
        return real(r)

    return script


@pytest.mark.parametrize("role", ["leader", "plant"])
def test_a_node_that_fails_before_the_start_stops_the_others_and_says_why(
        role: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(launch_mod, "_script", _failing(role))
    cfg = paper_config("simulation.duration=3.0", *NEVER_DISCOVERED)
    with isolated_ros_env():
        res = launch(cfg, str(tmp_path / "bag"), quiet=True)
    assert res.code == 1
    assert res.returncodes[role] == 3
    assert f"{role} failed before the run started" in res.message
    assert res.stderr_tail == {role: ["RuntimeError: the sonar driver is missing"]}
    assert res.wall_s < 3600  # not the discovery timeout (pytest's 300 s comes first)
    assert all(rc is not None for rc in res.returncodes.values())  # nothing left running


_CLI_WITH_FAILING_PLANT = """
import sys
from auv_formation.ros import launch as L
real = L._script
failing = [sys.executable, "-c", "import sys; print('line one', file=sys.stderr); "
           "print('ValueError: bad seed', file=sys.stderr); sys.exit(1)"]
L._script = lambda role: failing if role == "plant" else real(role)
from auv_formation.cli import main
sys.exit(main(["launch", sys.argv[1], "--bag", sys.argv[2],
               "--set", "ros.discovery_timeout=120"]))
"""


def test_cli_shows_the_failing_nodes_last_lines(tmp_path: Path) -> None:
    paper = Path(__file__).resolve().parents[2] / "config" / "paper.yaml"
    with isolated_ros_env():
        proc = subprocess.run([sys.executable, "-c", _CLI_WITH_FAILING_PLANT, str(paper),
                               str(tmp_path / "b")], capture_output=True, text=True,
                              timeout=280, env=dict(os.environ))
    assert proc.returncode == 1, proc.stderr
    assert "launch: failed: " in proc.stderr and "plant (1)" in proc.stderr
    assert "launch: last lines plant wrote to stderr:" in proc.stderr
    assert "  plant| line one\n  plant| ValueError: bad seed" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_node_killed_during_discovery_does_not_leave_the_others_waiting(
        tmp_path: Path) -> None:
    cfg = paper_config("simulation.duration=3.0", *NEVER_DISCOVERED)

    def kill_leader(procs: dict) -> None:
        time.sleep(0.3)
        procs["leader"].send_signal(signal.SIGKILL)

    with isolated_ros_env():
        res = launch(cfg, str(tmp_path / "bag"), quiet=True, on_started=kill_leader)
    assert res.code == 1 and res.returncodes["leader"] == -signal.SIGKILL
    assert "leader failed before the run started" in res.message
    assert "leader (killed by SIGKILL)" in res.message
    assert res.wall_s < 3600  # not the discovery timeout (pytest's 300 s comes first)


def test_a_failed_node_of_a_split_graph_stops_the_rest_of_its_launch(tmp_path: Path) -> None:
    """A launch with part of the graph (``--only follower:auv1``, the plant on another host)
    cannot tell whether the run started: when one of its nodes fails, it stops the others
    instead of leaving them to their own timeouts (the discovery timeout here is an hour)."""
    cfg = paper_config("simulation.duration=3.0", *NEVER_DISCOVERED)

    def kill_controller(procs: dict) -> None:
        time.sleep(0.3)
        procs["controller:auv1"].send_signal(signal.SIGKILL)

    with isolated_ros_env():
        res = launch(cfg, None, only=["follower:auv1"], quiet=True,
                     on_started=kill_controller)
    assert set(res.returncodes) == {"observer:auv1", "controller:auv1"}
    assert res.code == 1 and res.returncodes["controller:auv1"] == -signal.SIGKILL
    assert res.returncodes["observer:auv1"] != 0  # stopped by the launch, not finished
    assert "controller:auv1 failed; stopped the others started here" in res.message
    assert res.wall_s < 3600  # not the discovery timeout (pytest's 300 s comes first)


#: gains inside the config's ranges whose first wrench is not finite for both followers: with
#: beta = 1e4 and c1 = 2.5, |e2(0)| is below kappa2 (the config's check) but above kappa2 / sqrt 2
#: on some channel of each, so (e2^2 / (kappa2^2 - e2^2))^((beta - 1) / 2) in law (23) overflows
NOT_FINITE_AT_STEP_0 = ("controller.beta=1e4", "controller.c1=2.5")


def test_a_ros_run_whose_first_step_is_not_finite(tmp_path: Path,
                                                  capfd: pytest.CaptureFixture[str]) -> None:
    capsys = capfd  # the EventsExecutor needs a real stderr file descriptor
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(paper_config(*NOT_FINITE_AT_STEP_0, *FAST), str(bag), composed=True,
                     quiet=True)
    assert res.code == 1
    assert main(["count", str(bag)]) == 1
    out = capsys.readouterr().out
    assert "problem: the run did not finish: stopped at step 0: " in out
    # ... at once and saying why, not after ros.step_timeout as a message "never arrived"
    assert "was refused (not finite) and there is no earlier input to hold" in out
    assert "never arrived" not in out
    # the plant refused the non-finite wrench of each controller, and count says so
    assert "/plant: /auv1/wrench:not finite: 1" in out
    assert "/plant: /auv2/wrench:not finite: 1" in out
    assert main(["report", str(bag), "--out", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert "holds no completed step (the run stopped at step 0: " in err
    assert "Traceback" not in err and not (tmp_path / "r").exists()
