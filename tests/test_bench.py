"""The benchmark runs and writes the promised JSON shape (no timing is asserted: benchmarks
measure, tests check facts)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from auv_formation.bench import formation_config
from auv_formation.cli import main


def test_formation_config_builds_n_followers_inside_their_barriers() -> None:
    cfg = formation_config(8, 100)
    assert len(cfg.followers) == 8 and cfg.simulation.steps == 100
    assert len({f.offset for f in cfg.followers}) == 8


@pytest.mark.timeout(300)
def test_bench_engine_json_shape(tmp_path: Path) -> None:
    out = tmp_path / "b.json"
    assert main(["bench", "--quick", "--repeats", "1", "--no-ros", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    eng = doc["engine"]
    assert isinstance(eng["paper_wall_s"], float) and eng["paper_wall_s"] > 0
    assert set(eng["steps_per_s"]) == {"2", "8", "32", "128"}
    assert all(v > 0 for v in eng["steps_per_s"].values())
    assert eng["batch_follower_steps_per_s"] > 0
    # issue 24: the paper scenario on thrusters against the same runs without
    assert eng["paper_thrusters_wall_s"] > 0 and eng["paper_thrusters_ratio"] > 0
    # issue 23: a Monte Carlo study as a user runs it (quick: 20 runs of 2,000 steps); no
    # report without ROS (it needs a recorded bag)
    mc = doc["studies"]["montecarlo"]
    assert (mc["runs"], mc["steps"]) == (20, 2000) and mc["wall_s"] > 0 and mc["cpu_s"] > 0
    assert "report" not in doc["studies"]


@pytest.mark.ros
@pytest.mark.timeout(600)
def test_a_failed_bench_run_is_retried_once_reported_and_the_rest_measured() -> None:
    """Under load a floor run once ended "failed: recorder (1)" and ``bench`` died with a
    traceback, losing every figure already measured. A failed run is now retried once; one
    that fails twice is reported in its cell, and the other figures are still measured. The
    failures here are real: runs of a configuration whose first input is not finite."""
    from auv_formation.bench import bench_ros
    from auv_formation.config import with_changes
    from auv_formation.ros.launch import launch
    from tests.ros.helpers import isolated_ros_env

    calls: list[str] = []

    def flaky(fail: set[int]):
        def run(cfg, bag, **kw):
            calls.append("floor" if kw.get("floor") else "stack")
            if len(calls) in fail:  # a real failing run: it stops at step 0 (gains inside
                from dataclasses import replace  # the ranges whose first wrench is not finite)

                cfg = with_changes(cfg, controller=replace(cfg.controller, beta=1e4, c1=5.0))
            return launch(cfg, bag, **kw)
        return run

    logged: list[str] = []
    with isolated_ros_env():
        once = bench_ros(1, True, logged.append, launcher=flaky({1}), sizes=(2,),
                         modes=("composed",))
    cell = once["composed"]["2"]
    assert calls == ["stack", "stack", "floor"]  # the failed stack run was retried once
    assert cell["steps_per_s"] > 0 and cell["floor_steps_per_s"] > 0
    assert len(cell["failed_runs"]) == 1 and "stack run, attempt 1" in cell["failed_runs"][0]
    assert "barrier" in cell["failed_runs"][0] or "not finite" in cell["failed_runs"][0]
    assert any("failed (attempt 1 of 2)" in m and "retrying once" in m for m in logged)

    calls.clear()
    with isolated_ros_env():
        twice = bench_ros(1, True, logged.append, launcher=flaky({1, 2}), sizes=(2,),
                          modes=("composed",))
    cell = twice["composed"]["2"]
    assert calls == ["stack", "stack", "floor"]  # the floor run is still made
    assert set(cell) == {"failed", "steps", "floor_steps_per_s"} and len(cell["failed"]) == 2
    assert cell["floor_steps_per_s"] > 0  # what could be measured is kept


def test_cold_commands_are_the_documented_ones() -> None:
    """bench's cold start per command runs what a new user runs first: simulate of the paper
    scenario, launch of it over ROS (its first lockstep steps) and the report of that bag."""
    from auv_formation.bench import COLD_COMMANDS, PAPER

    assert list(COLD_COMMANDS) == ["simulate", "launch", "report"]
    assert COLD_COMMANDS["simulate"][:2] == ["simulate", str(PAPER)]
    assert COLD_COMMANDS["launch"][:2] == ["launch", str(PAPER)]
    bag = COLD_COMMANDS["launch"][COLD_COMMANDS["launch"].index("--bag") + 1]
    assert COLD_COMMANDS["report"][:2] == ["report", bag]


@pytest.mark.timeout(300)
def test_a_cold_command_is_timed_in_its_own_process_and_a_failure_named(
        tmp_path: Path) -> None:
    from auv_formation.bench import _cold_command

    out = _cold_command(["simulate", "--help"], str(tmp_path / "cache"))
    assert out["wall_s"] > 0 and out["cpu_s"] > 0 and out["load"] >= 0
    with pytest.raises(RuntimeError, match=r"cold start of 'simulate .*missing\.yaml' failed "
                                           r"\(exit 2\)"):
        _cold_command(["simulate", str(tmp_path / "missing.yaml")], str(tmp_path / "cache"))


@pytest.mark.timeout(300)
def test_a_study_that_fails_is_reported_and_the_others_measured(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A failed study command (here: the Monte Carlo study given a config that does not
    exist) is reported in its cell instead of ending the benchmark."""
    import auv_formation.bench as bench

    monkeypatch.setattr(bench, "PAPER", Path("/nonexistent/paper.yaml"))
    logged: list[str] = []
    out = bench.bench_studies(True, logged.append, ros=False)
    assert set(out) == {"montecarlo"} and "failed" in out["montecarlo"]
    assert "exit 2" in out["montecarlo"]["failed"][0]
    assert any("the Monte Carlo study failed" in m for m in logged)
