"""Processes that compute nothing load no compiler (issue 23, memory per node process).

``import numba`` alone takes a process from ~25 MB to ~90 MB. The leader node (an analytic
path on a time grid) and the recorder (bytes to a file) need no kernel, so importing them, and
reading a configuration, must not import numba; the leader's reference must be the one every
other path computes (:meth:`auv_formation.scenario.Scenario.references`).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from auv_formation.leader import leader_references
from auv_formation.scenario import build_scenario
from tests.conftest import PAPER, paper_config

_PROBE = """
import json, sys
{body}
print(json.dumps(sorted(m for m in ("numba", "llvmlite", "matplotlib") if m in sys.modules)))
"""


def _heavy_modules(body: str) -> list[str]:
    """The heavy modules a fresh interpreter holds after running ``body``."""
    out = subprocess.run([sys.executable, "-c", _PROBE.format(body=body)], capture_output=True,
                         text=True, timeout=120, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("module", ["auv_formation.ros.leader_node",
                                    "auv_formation.ros.recorder_node"])
def test_leader_and_recorder_import_no_compiler(module: str) -> None:
    assert _heavy_modules(f"import {module}") == []


@pytest.mark.parametrize("config", ["paper.yaml", "efficient.yaml", "thrusters.yaml"])
def test_what_the_leader_and_recorder_do_with_a_config_imports_no_compiler(config: str) -> None:
    """As the node entry does for them (``kernels=False``), then what they compute."""
    body = ("from auv_formation.config import load_config\n"
            "from auv_formation.config.dump import config_to_yaml\n"
            "from auv_formation.leader import leader_references\n"
            "from auv_formation.ros.topics import graph\n"
            f"cfg = load_config({str(PAPER.parent / config)!r}, kernels=False)\n"
            "config_to_yaml(cfg)\nleader_references(cfg)\ngraph(cfg)")
    assert _heavy_modules(body) == []


def test_kernels_false_leaves_out_only_the_rules_that_compute() -> None:
    """Without kernels the rules of the initial state and the thrusters' feasibility are left
    to the computing nodes; every other rule still refuses a bad value."""
    from auv_formation.config import ConfigError, load_config

    bad_start = ["followers[0].initial_error=[0.0, 0.0, 0.0, 0.0, 5.0]"]
    with pytest.raises(ConfigError, match=r"initial_error\[4\]"):
        load_config(PAPER, bad_start)
    load_config(PAPER, bad_start, kernels=False)
    with pytest.raises(ConfigError, match=r"simulation\.dt"):
        load_config(PAPER, ["simulation.dt=-1.0"], kernels=False)


def test_a_computing_node_still_has_its_kernels() -> None:
    """The probe can fail: a module with kernels does import numba."""
    assert "numba" in _heavy_modules("import auv_formation.ros.plant_node")


@pytest.mark.parametrize("leader", [
    [], ["leader.kind=circle"], ["leader.kind=line", "leader.speed=0.7", "leader.heading=0.3"],
    ["leader.kind=serpentine"]])
def test_leader_references_are_the_scenarios(leader: list[str]) -> None:
    cfg = paper_config("simulation.duration=3.0", *leader)
    mine = leader_references(cfg)
    ref = build_scenario(cfg).references()
    for a, b in ((mine.x0, ref.x0), (mine.x0_dot, ref.x0_dot), (mine.x0_ddot, ref.x0_ddot)):
        assert a.shape == (cfg.simulation.steps + 1, 5)
        np.testing.assert_array_equal(a, b)


def test_bench_reports_the_largest_process_of_each_role() -> None:
    from auv_formation.bench import rss_per_role

    kb = {"/leader": 61_440, "/plant": 190_464, "/recorder": 65_536, "/f1/observer": 184_320,
          "/f2/observer": 186_368, "/f1/controller": 187_392, "/f2/controller": 183_296}
    assert rss_per_role(kb) == {"controller": 183.0, "leader": 60.0, "observer": 182.0,
                                "plant": 186.0, "recorder": 64.0}
