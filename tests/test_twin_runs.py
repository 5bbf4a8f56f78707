"""Two runs of the graph in one ROS domain: each would take the other's wrenches and poses.

The second stops before its first step and says why; the first goes on untouched (its nodes
ignore the second's ``done``, which carries another run id). Before, a second run on the
default domain refused the first's stamps, timed out naming a message that "never arrived",
and its ``done`` stopped the first run's nodes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from auv_formation.bag import read_metadata_records
from auv_formation.config_dump import config_to_yaml
from auv_formation.ros.launch import launch
from tests.conftest import paper_config
from tests.ros_helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]

TWIN = "another run shares ROS_DOMAIN_ID"


def _reason(bag: Path) -> str:
    doc = json.loads(read_metadata_records(bag)["auv_formation_recording"]["summary"])
    return str(doc["run"]["reason"])


def test_a_second_run_in_the_same_domain_stops_and_the_first_goes_on(tmp_path: Path) -> None:
    cfg = paper_config("simulation.duration=60.0", "ros.discovery_timeout=60")
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(config_to_yaml(cfg))
    out: dict[str, object] = {}
    with isolated_ros_env():
        first = threading.Thread(target=lambda: out.update(a=launch(
            cfg, str(tmp_path / "a"), composed=True, quiet=True)), daemon=True)
        first.start()
        deadline = time.monotonic() + 90  # until the first run has recorded steps
        while time.monotonic() < deadline and not (
                list((tmp_path / "a").glob("*.mcap"))
                and next((tmp_path / "a").glob("*.mcap")).stat().st_size > 50_000):
            time.sleep(0.1)
        assert first.is_alive()
        second = subprocess.run(  # one composed graph per process: the second is a CLI run
            [str(Path(sys.executable).parent / "auv-formation"), "launch", str(cfg_path),
             "--composed", "--bag", str(tmp_path / "b"), "--no-count"],
            capture_output=True, text=True, timeout=120, env=dict(os.environ))
        first.join(120)
    assert not first.is_alive()
    assert second.returncode == 1, second.stderr
    assert TWIN in second.stderr and "Traceback" not in second.stderr
    reason = _reason(tmp_path / "b")
    assert TWIN in reason and ("/auv1/controller" in reason or "/auv2/controller" in reason)
    a = out["a"]
    assert a.code == 0, a.message  # type: ignore[attr-defined]
    doc = json.loads(read_metadata_records(tmp_path / "a")["auv_formation_recording"]["summary"])
    assert doc["run"]["ok"] and doc["run"]["steps_done"] == 6000
    # the second run's done reached the first run's nodes and was refused by each
    refused = [k for v in doc["final_counters"].values() for k in v
               if "from another run" in k]
    assert refused, doc["final_counters"]
