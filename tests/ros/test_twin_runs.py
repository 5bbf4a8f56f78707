"""Two runs of the graph in one ROS domain: each would take the other's wrenches and poses.

The second stops and says why; the first either runs to the end untouched (the second
stopped before its messages reached it; in lockstep it is then the engine's run to the bit)
or stops too with the same kind of message. Ready messages carry each node's run id, so a
plant never takes another run's nodes for its own, and of two plants the one that became
ready second stops. Before, a second run on the default domain refused the first's stamps,
timed out naming a message that "never arrived", and its ``done`` stopped the first run's
nodes, which now refuse a ``done`` of another run id; and a second ``--composed`` run was not
detected at all.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from auv_formation.bag import read_metadata_records
from auv_formation.config.dump import config_to_yaml
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.launch import launch
from auv_formation.ros.topics import RUN_ID_ENV
from tests.conftest import paper_config
from tests.ros.helpers import StepWatch, isolated_ros_env, run_split

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

TWIN = "another run shares ROS_DOMAIN_ID"
#: free-running, whether the second run steps before either plant has heard of the other
#: depends on discovery order, which these machines do not fix (issue 20)
_FREE = ("known gap: free-running, the second run sometimes starts stepping on the first's "
         "messages before either plant has heard of the other (a barrier is then crossed, or "
         "the first names an unnamed intruder); seen in fresh-clone CI and locally, "
         "2026-12-17")


def _reason(bag: Path) -> str:
    doc = json.loads(read_metadata_records(bag)["auv_formation_recording"]["summary"])
    return str(doc["run"]["reason"])


@pytest.mark.parametrize(("clock", "first_composed", "second_composed"), [
    ("sim", False, True), ("sim", False, False),
    pytest.param("wall", False, True, marks=pytest.mark.xfail(strict=False, reason=_FREE)),
    pytest.param("wall", True, False, marks=pytest.mark.xfail(strict=False, reason=_FREE))],
    ids=["lockstep-processes-composed", "lockstep-processes-processes",
         "free-processes-composed", "free-composed-processes"])
def test_a_second_run_in_the_same_domain_stops_and_says_why(
        tmp_path: Path, clock: str, first_composed: bool, second_composed: bool) -> None:
    """A second free-running run started --composed beside a first used to go undetected:
    its nodes were all ready within its own process before discovery showed it the first
    run (and the first run's latched ready messages counted as its own), so it stepped on
    the first run's reference until a barrier broke. Ready messages carry the run id now,
    and the plant that became ready second stops, stepping or not.

    The first run must still be there while the second starts, on any machine: lockstep,
    its leader (run by the test) holds it at step 100 until the second has exited (a long
    ros.step_timeout); free-running, it is 60 s long."""
    steps = 2000 if clock == "sim" else 6000
    cfg = paper_config(f"simulation.duration={steps * 0.01}", "ros.discovery_timeout=60",
                       f"ros.clock={clock}", "ros.step_timeout=120")
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(config_to_yaml(cfg))
    out: dict[str, object] = {}
    held, release = threading.Event(), threading.Event()

    def hold(k: int) -> None:
        if k == 100:
            held.set()
            release.wait(240)

    with isolated_ros_env():
        if clock == "sim":  # the first run: every node but its leader, and the test's leader
            first = threading.Thread(target=lambda: out.update(a=run_split(
                cfg, str(tmp_path / "a"), set(), hold)[0]), daemon=True)
        else:
            first = threading.Thread(target=lambda: out.update(a=launch(
                cfg, str(tmp_path / "a"), composed=first_composed, quiet=True)), daemon=True)
        watch = StepWatch(cfg.simulation.dt_ns)
        try:
            first.start()
            if clock == "sim":
                assert held.wait(120), "the first run did not reach step 100"
            else:
                watch.wait_for(100)  # the first run is stepping
            try:
                assert first.is_alive()
                second = subprocess.run(  # a composed graph per process: a CLI run
                    [str(Path(sys.executable).parent / "auv-formation"), "launch",
                     str(cfg_path), "--bag", str(tmp_path / "b"), "--no-count",
                     *(["--composed"] if second_composed else [])],
                    capture_output=True, text=True, timeout=180,
                    env={k: v for k, v in os.environ.items() if k != RUN_ID_ENV})  # elsewhere
            finally:
                release.set()
            first.join(240)
        finally:
            watch.close()
    assert not first.is_alive()
    assert second.returncode == 1, second.stderr[-3000:]
    assert TWIN in second.stderr and "Traceback" not in second.stderr, second.stderr[-3000:]
    reason = _reason(tmp_path / "b")
    assert TWIN in reason and "barrier" not in reason, reason
    a = out["a"]
    doc = json.loads(read_metadata_records(tmp_path / "a")["auv_formation_recording"]["summary"])
    if a.code == 0:  # type: ignore[attr-defined]
        # the second stopped before it could disturb the first: the first ran every step,
        # and in lockstep exactly the engine's run (nothing of the second was applied)
        assert doc["run"]["ok"] and doc["run"]["steps_done"] == steps
        if clock == "sim":
            rr, eng = read_run(tmp_path / "a"), simulate(cfg, progress=False)
            for i, f in enumerate(rr.followers):
                np.testing.assert_array_equal(f.fired, eng.fired[:, i])
    else:  # the second's messages reached the first: it stopped too, saying why
        assert TWIN in str(doc["run"]["reason"]), (a.reasons, doc["run"])  # type: ignore
