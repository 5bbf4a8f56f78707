"""Shared fixtures: the paper configuration and cached engine runs (they are costly)."""

from __future__ import annotations

import fcntl
import tempfile
from functools import cache
from pathlib import Path

import pytest
from hypothesis import settings

from auv_formation.config import ScenarioConfig, load_config

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "config" / "paper.yaml"
#: reason prefix of the multi-host tests' skip (counted and reported loudly at the end)
SKIP_PREFIX = "multi-host test skipped, no network namespaces:"

#: no property test has a wall-clock deadline (hypothesis's default is 200 ms per example): on
#: a loaded machine, or beside a second worker, a first example that imports rclpy took 648 ms
#: and failed as DeadlineExceeded. Examples are bounded by count, the test by pytest-timeout.
settings.register_profile("auv-formation", deadline=None)
settings.load_profile("auv-formation")


@cache
def paper_config(*overrides: str) -> ScenarioConfig:
    """config/paper.yaml with overrides (cached per distinct override tuple)."""
    return load_config(PAPER, list(overrides))


@cache
def paper_run(*overrides: str):
    """An engine run of the paper scenario with overrides (cached)."""
    from auv_formation.engine import simulate

    return simulate(paper_config(*overrides), progress=False)


@pytest.fixture(scope="session")
def paper_path() -> Path:
    return PAPER


def pytest_terminal_summary(terminalreporter) -> None:
    """Say loudly, at the end, how many multi-host tests were skipped and why: a green run
    without them has not checked the cross-host claim (CI requires them instead)."""
    skipped = [r for r in terminalreporter.stats.get("skipped", [])
               if SKIP_PREFIX in str(getattr(r, "longrepr", ""))]
    if skipped:
        reason = str(skipped[0].longrepr[-1]) if isinstance(skipped[0].longrepr, tuple) else ""
        terminalreporter.write_sep("!", f"{len(skipped)} MULTI-HOST TESTS SKIPPED", red=True)
        terminalreporter.write_line(reason)
        terminalreporter.write_line("set AUV_REQUIRE_MULTIHOST=1 to make this a failure "
                                    "(CI does); they need root and iproute2")


#: Test files whose runs are free-running (on the wall clock) or race two graphs: their
#: outcome depends on getting the CPU, so `scripts/test` runs them after the two-worker pass,
#: alone (marked ``alone``), as the whole suite ran before it had workers.
ALONE = frozenset({"test_freerun.py", "test_freerun_faults.py", "test_twin_runs.py",
                   "test_security.py", "test_heartbeat.py"})


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.name in ALONE and item.path.parent.name == "ros":
            item.add_marker(pytest.mark.alone)


#: the kernels a ROS graph's nodes load (auv_formation/ros/launch.py compiles them first), the
#: engine most ROS tests compare the run with (``simulate`` compiles it silently) and what the
#: report of a bag adds (auv_formation/cli/report.py: replay, kinematics); both kinds of each
#: (auv_formation/compile.py: the paper's wrench transport without thrusters, and the rest),
#: the whole-message trigger modes' twins (config/efficient.yaml's) and the twins of both
#: families a sweep runs (its check of step 0 and its batches: a test that counts a sweep's
#: lines of output must not see the compile notice)
ROS_STAGES = ("plant", "follower", "engine", "replay", "kinematics", "plant_full",
              "follower_full", "engine_full", "follower_message", "engine_message",
              "follower_mixed", "engine_mixed", "batch_mixed")


def pytest_collection_finish(session: pytest.Session) -> None:
    """Compile the kernels of the ROS graph once, after collection and before the first test,
    when a selected test is marked ``ros`` and the cache is cold (a fresh clone, an edited
    kernel). Inside a test it counted against that test's timeout: in a fresh worktree under
    a CPU hog, the first ROS test (180 s) timed out while compiling, and its killed compiler
    left the cache cold for the next run; the bad-message test took 116 s the first time
    (the cold engine compiled there, inferred) and 37 s the next. Two xdist workers take
    turns (a file lock), so the second loads what the first compiled."""
    if not any(item.get_closest_marker("ros") for item in session.items):
        return
    from auv_formation.compile import cold_stages, ensure_compiled

    if not cold_stages(ROS_STAGES):
        return
    lock = Path(tempfile.gettempdir()) / f"auv-formation-compile-{ROOT.name}.lock"
    with lock.open("a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        ensure_compiled(*ROS_STAGES)
