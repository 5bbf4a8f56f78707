"""The node processes that compute nothing stay small over real DDS (issue 23, memory).

A short lockstep run as separate processes; the bag's summary holds each process's peak RSS.
The leader and the recorder load no compiler (numba and LLVM: ~65 MB and more), so each must
stay well below the smallest computing node, which loads its cached kernels.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from auv_formation.bag import read_metadata_records
from auv_formation.bench import rss_per_role
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env

#: numba + llvmlite alone add ~65 MB to a process; half of that is the margin asked for
COMPILER_MB = 32


@pytest.mark.ros
@pytest.mark.timeout(180)
def test_leader_and_recorder_processes_hold_no_compiler(tmp_path: Path) -> None:
    from auv_formation.ros.launch import launch

    cfg = paper_config("simulation.duration=0.2", "ros.step_timeout=10",
                       "ros.discovery_timeout=30")
    with isolated_ros_env():
        res = launch(cfg, str(tmp_path / "bag"), composed=False, quiet=True)
    assert res.code == 0, res
    summary = json.loads(read_metadata_records(tmp_path / "bag")["auv_formation_recording"]
                         ["summary"])
    kb = {n: int(v["peak_rss_kb"]) for n, v in summary["final_counters"].items()}
    kb["/recorder"] = int(summary["recorder_peak_rss_kb"])
    mb = rss_per_role(kb)
    assert set(mb) == {"controller", "leader", "observer", "plant", "recorder"}
    computing = min(mb["controller"], mb["observer"], mb["plant"])
    assert mb["leader"] < computing - COMPILER_MB, mb
    assert mb["recorder"] < computing - COMPILER_MB, mb
