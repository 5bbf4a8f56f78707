"""Why a node stopped reaches the launcher's output, and the node that stopped first is the
one blamed (not one that stopped because another did). Separate-process mode used to print
"wrote nothing to stderr" for all of these: a plant started alone (``--only plant``), a
follower node started alone with its topics remapped, a killed plant, an unreachable
discovery server. Ctrl-C stops every node quietly (no ``[FATAL] Exception in 'timers'
callback`` stacks).

Real node processes over real DDS in their own domain; faults applied on a step of the run.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from auv_formation.ros.entry import parse_fatal_line
from auv_formation.ros.launch import LaunchResult, launch
from tests.conftest import PAPER, paper_config
from tests.ros.helpers import StepWatch, isolated_ros_env, launch_and_act

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

EXE = Path(sys.executable).parent


def _fatal_lines(stderr: str) -> list[tuple[str, str | None, str]]:
    return [x for x in map(parse_fatal_line, stderr.splitlines()) if x is not None]


def test_a_plant_started_alone_says_why_it_stops(tmp_path: Path) -> None:
    with isolated_ros_env():
        proc = subprocess.run([str(EXE / "auv-formation"), "launch", str(PAPER), "--only",
                               "plant", "--bag", str(tmp_path / "b"), "--set",
                               "ros.discovery_timeout=3"], capture_output=True, text=True,
                              timeout=120)
    assert proc.returncode == 1
    assert "wrote nothing to stderr" not in proc.stderr
    assert _fatal_lines(proc.stderr) == [("/plant", None, _fatal_lines(proc.stderr)[0][2])]
    assert _fatal_lines(proc.stderr)[0][2].startswith("discovery timed out after 3 s; "
                                                       "not matched: /clock (0/1 subscribers)")
    # and which nodes discovery never showed (here: every other node of the graph)
    assert _fatal_lines(proc.stderr)[0][2].endswith(
        "; not in the ROS graph: /leader, /auv1/observer, /auv1/controller, /auv2/observer, "
        "/auv2/controller, /recorder"), _fatal_lines(proc.stderr)
    assert "launch: failed: plant (1); plant stopped first: discovery timed out after 3 s" \
        in proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_remapped_follower_node_alone_says_why_it_stops(tmp_path: Path) -> None:
    from auv_formation.config.dump import config_to_yaml

    cfg = tmp_path / "c.yaml"
    cfg.write_text(config_to_yaml(paper_config("ros.discovery_timeout=3")))
    with isolated_ros_env():
        proc = subprocess.run([str(EXE / "auv-controller"), "--config", str(cfg),
                               "--follower", "auv1", "--clock", "wall", "--ros-args",
                               "-r", "pose:=/myauv/odom", "-r", "wrench:=/myauv/thrust"],
                              capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    said = _fatal_lines(proc.stderr)
    assert len(said) == 1 and said[0][0] == "/auv1/controller" and said[0][1] is None
    # its reason names the remapped topic it never matched
    assert said[0][2].startswith("discovery timed out after 3 s; not matched: "), said
    assert "/myauv/thrust (0/1 subscribers)" in said[0][2], said
    assert "/myauv/odom (0/1 publishers)" in said[0][2], said


def _launch_then(cfg, bag: Path, at_step: int, act) -> LaunchResult:
    return launch_and_act(cfg, str(bag), at_step, lambda procs, _: act(procs))[0]


def test_a_killed_plant_is_blamed_and_every_other_node_says_why_it_stopped(
        tmp_path: Path) -> None:
    cfg = paper_config("simulation.duration=300.0", "ros.step_timeout=2",
                       "ros.discovery_timeout=30")
    with isolated_ros_env():
        res = _launch_then(cfg, tmp_path / "bag", 100,
                           lambda p: p["plant"].send_signal(signal.SIGKILL))
    assert res.code == 1
    assert res.first == "plant", res.message
    assert "plant stopped first: killed by SIGKILL" in res.message
    others = {k for k, rc in res.returncodes.items() if k != "plant"}
    assert all(res.returncodes[k] == 1 for k in others), res.returncodes
    # none stopped silently, the recorder included: each waited ros.step_timeout (+5 s)
    assert set(res.reasons) == others, res.reasons
    for k in others:
        assert "no progress for" in res.reasons[k] and "did the plant stop?" in res.reasons[k]
    # the raw tail is shown only for the node that said nothing (it was killed)
    assert set(res.stderr_tail) == {"plant"}


def test_an_unreachable_discovery_server_is_named(tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # a port nobody serves
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cfg = paper_config("simulation.duration=3.0", "ros.discovery_timeout=3")
    with isolated_ros_env():
        os.environ["ROS_DISCOVERY_SERVER"] = f"127.0.0.1:{port}"
        try:
            res = launch(cfg, str(tmp_path / "bag"), quiet=True)
        finally:
            del os.environ["ROS_DISCOVERY_SERVER"]
    assert res.code == 1
    assert res.first is not None and res.first in res.reasons, res
    why = res.reasons[res.first]
    assert why.startswith("discovery timed out after 3 s"), why
    assert f"(ROS_DISCOVERY_SERVER=127.0.0.1:{port}: is that discovery server running and " \
           "reachable?)" in why


@pytest.mark.parametrize("composed", [False, True], ids=["processes", "composed"])
def test_ctrl_c_is_quiet(tmp_path: Path, composed: bool) -> None:
    bag = tmp_path / "bag"
    cmd = [str(EXE / "auv-formation"), "launch", str(PAPER), "--bag", str(bag), "--no-count",
           "--set", "ros.step_timeout=5"] + (["--composed"] if composed else [])
    with isolated_ros_env():
        watch = StepWatch(paper_config().simulation.dt_ns)
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
        try:
            watch.wait_for(300)
            os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
            _, err = proc.communicate(timeout=60)
        finally:
            watch.close()
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err[-2000:]
    assert "Exception in" not in err and "Traceback" not in err, err[-3000:]
    assert "[FATAL]" not in err and "KeyboardInterrupt" not in err
    assert "launch: interrupted by SIGINT" in err
