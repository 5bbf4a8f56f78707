"""Followers on other "hosts": network namespaces joined by veth pairs, with no code change.

Host 0 runs the plant, the leader and the recorder; hosts 1 and 2 each run one follower's
observer and controller (``launch --only``). DDS discovers across the namespaces with
multicast (the default), with unicast only (localhost range plus static peers), or through a
Fast DDS discovery server, over UDP
(shared memory cannot be the only transport between namespaces). The run must fire on the
same steps as the engine.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from auv_formation.bag import read_metadata_records
from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from tests.conftest import PAPER, SKIP_PREFIX, paper_config
from tests.ros.netns import can_make_namespaces, hosts

WHY_NOT = can_make_namespaces()
#: CI sets this (.ci/run): there the tests must run, and fail rather than skip when they cannot
REQUIRED = os.environ.get("AUV_REQUIRE_MULTIHOST") == "1"
pytestmark = [pytest.mark.ros, pytest.mark.timeout(300),
              pytest.mark.skipif(WHY_NOT is not None and not REQUIRED,
                                 reason=f"{SKIP_PREFIX} {WHY_NOT}")]

STEPS = 1500
#: ros.discovery_timeout of the multi-host runs (s)
DISCOVERY_S = 120.0


@pytest.mark.parametrize("discovery", ["multicast", "unicast", "server"])
def test_followers_on_other_hosts_give_the_engine_numbers(tmp_path: Path,
                                                          discovery: str) -> None:
    if WHY_NOT is not None:
        pytest.fail(f"AUV_REQUIRE_MULTIHOST=1 but the multi-host test cannot run: {WHY_NOT}")
    exe = str(Path(sys.executable).parent / "auv-formation")
    bag = tmp_path / "bag"
    # three launches started independently, as on three hosts: a node waits for the others
    # for DISCOVERY_S from its own creation (not the default 30 s: one loaded CI run timed
    # out there with one observer not yet publishing, docs/robustness.md); a run that cannot
    # start still ends, naming what it did not match, well inside the 240 s wait below
    common = ["launch", str(PAPER), "--set", f"simulation.duration={STEPS * 0.01}",
              "--set", "ros.step_timeout=10", "--set", f"ros.discovery_timeout={DISCOVERY_S}"]
    with hosts(3) as h:
        env = {"PATH": os.environ["PATH"], "HOME": os.environ.get("HOME", "/root"),
               "ROS_DOMAIN_ID": str(40 + os.getpid() % 50),
               "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
        server = None
        if discovery == "unicast":
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
            env["ROS_STATIC_PEERS"] = ";".join(h.addresses)
        elif discovery == "server":
            server = h.run(0, [exe, "discovery-server", "--address", h.addresses[0]],
                           {k: env[k] for k in ("PATH", "HOME")})
            env["ROS_DISCOVERY_SERVER"] = f"{h.addresses[0]}:11811"
            time.sleep(1.0)
        t0 = time.monotonic()
        procs = [
            h.run(0, [exe, *common, "--only", "plant,leader,recorder", "--bag", str(bag),
                      "--no-count"], env),
            h.run(1, [exe, *common, "--only", "follower:auv1"], env),
            h.run(2, [exe, *common, "--only", "follower:auv2"], env),
        ]
        rcs = [p.wait(timeout=240) for p in procs]
        wall = time.monotonic() - t0
        if server is not None:
            server.kill()
            server.wait(10)
    assert rcs == [0, 0, 0]
    cfg = paper_config(f"simulation.duration={STEPS * 0.01}")
    eng = simulate(cfg, progress=False)
    rr = read_run(bag)
    assert rr.steps == STEPS
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        np.testing.assert_allclose(f.eta, eng.eta[:STEPS, i], rtol=0, atol=1e-9)
    rep = count_bag(bag)
    assert rep.problems == [] and all(f.counts_agree for f in rep.followers)
    summary = json.loads(read_metadata_records(bag)["auv_formation_recording"]["summary"])
    plant = summary["final_counters"]["/plant"]
    rate = int(plant["steps"]) / float(plant["wall_s"])
    print(f"\n{discovery}: {rate:.0f} steps/s across namespaces (wall {wall:.1f} s)")
    assert rate > 0
