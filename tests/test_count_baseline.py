"""``count --baseline`` / ``report --baseline`` accept only a time-triggered run of the same
scenario (issue 18: a switching baseline gave 0 % reductions, another scenario's -397 %, and
``report`` then concluded "the bands do not overlap")."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from auv_formation.cli import main
from auv_formation.config.parsing import ConfigError
from auv_formation.counting import check_baseline
from auv_formation.recording import FollowerRecord, RecordedRun
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env

K = 50


def _run(*overrides: str, steps: int = K, fired: bool | None = None) -> RecordedRun:
    """A RecordedRun as read_run gives it: the config record and per-step acknowledgements
    (every channel fired on every step for a time-triggered config)."""
    cfg = paper_config(f"simulation.duration={steps * 0.01!r}", *overrides)
    every = cfg.trigger.mode == "time" if fired is None else fired
    fs = []
    for f in cfg.followers:
        fire = np.zeros((steps, 5), dtype=bool)
        fire[:] = every
        fire[0] = True
        z = np.zeros((steps, 5))
        fs.append(FollowerRecord(name=f.name, fired=fire, u_eq=z, u_bar=z, e1=z, e2=z, v_d=z,
                                 varpi=z, flags=np.zeros(steps, dtype=np.int64),
                                 acked=np.ones(steps, dtype=bool)))
    return RecordedRun(path=Path("bag"), config=cfg, dt_ns=cfg.simulation.dt_ns, steps=steps,
                       followers=fs, topics={}, final_counters={}, run={"ok": True})


def _refused(run: RecordedRun, base: RecordedRun) -> str:
    with pytest.raises(ConfigError) as exc:
        check_baseline(run, base, "BASE")
    text = str(exc.value)
    assert text.startswith("--baseline = 'BASE': ") and "\n" not in text
    return text


def test_a_time_triggered_run_of_the_same_scenario_is_accepted() -> None:
    check_baseline(_run(), _run("trigger.mode=time"), "BASE")
    # how it decided, estimated and ran may differ: that is what is compared
    check_baseline(_run(), _run("trigger.mode=time", "observer.switch=implicit",
                                "controller.hold=0.1", "ros.clock=wall",
                                "transport.drop_probability=0.3"), "BASE")


def test_a_baseline_that_is_not_time_triggered_is_refused() -> None:
    assert "must be time-triggered (trigger.mode: time); it ran trigger.mode = switching" in \
        _refused(_run(), _run())
    assert "integral" in _refused(_run(), _run("trigger.mode=integral"))


@pytest.mark.parametrize(("override", "key"), [
    ("followers[1].offset=[0, -4, 0, 0, 0]", "followers[1].offset[1]"),
    ("followers[0].kappa1=1.5", "followers[0].kappa1"),
    ("simulation.dt=0.02", "simulation.dt"),
    ("leader.radius=25", "leader.radius"),
    ("disturbance.scale=2", "disturbance.scale"),
    ("transport.mode=channels", "transport.mode"),
    ("followers[0].name=auv9", "followers[0].name"),
])
def test_a_baseline_of_another_scenario_is_refused(override: str, key: str) -> None:
    text = _refused(_run(), _run("trigger.mode=time", override))
    assert f"must be a run of the same scenario: its {key} is" in text, text


def test_a_baseline_with_other_followers_or_steps_is_refused() -> None:
    three = _run("trigger.mode=time", "followers=[{name: a, offset: [0, 3, 0, 0, 0], "
                 "kappa1: 2, kappa2: 2, initial_error: [0, 0, 0, 0, 0]}]")
    assert "it has 1 followers, the bag 2" in _refused(_run(), three)
    assert "simulation.duration" in _refused(_run(), _run("trigger.mode=time", steps=K + 10))
    short = _run("trigger.mode=time")
    cut = replace(short, steps=K - 5,
                  followers=[replace(f, fired=f.fired[:K - 5]) for f in short.followers])
    assert "holds 45 acknowledged steps, the bag 50" in _refused(_run(), cut)
    holes = _run("trigger.mode=time")
    holes.followers[1].fired[7] = False  # a step without an update (free-running)
    assert "auv2 has 49 updates in 50 steps" in _refused(_run(), holes)
    assert "no auv_formation configuration record" in \
        _refused(_run(), replace(_run("trigger.mode=time"), config=None))


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_count_and_report_refuse_a_wrong_baseline_bag_in_one_line(
        tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """Real bags: a switching bag, a time-triggered bag of the same scenario and one of
    another scenario (another follower offset); count and report exit 2 with one line for
    the wrong ones and accept the right one."""
    from auv_formation.ros.launch import launch

    base = ("simulation.duration=1.0", "ros.step_timeout=10", "ros.discovery_timeout=30")
    bags = {}
    for name, over in (("switching", ()), ("time", ("trigger.mode=time",)),
                       ("other", ("trigger.mode=time", "followers[1].offset=[0, -4, 0, 0, 0]"))):
        bags[name] = tmp_path / name
        with isolated_ros_env():
            res = launch(paper_config(*base, *over), str(bags[name]), composed=True, quiet=True)
        assert res.code == 0, res
    capfd.readouterr()
    assert main(["count", str(bags["switching"]), "--baseline", str(bags["time"])]) == 0
    out = capfd.readouterr().out
    assert "reductions against measured in" in out
    for wrong, words in (("switching", "must be time-triggered"),
                         ("other", "followers[1].offset[1] is -4.0, the bag's -3.0")):
        for cmd in (["count", str(bags["switching"])],
                    ["report", str(bags["switching"]), "--out", str(tmp_path / "r")]):
            assert main([*cmd, "--baseline", str(bags[wrong])]) == 2, (cmd, wrong)
            err = capfd.readouterr().err.strip().splitlines()
            assert len(err) == 1 and err[0].startswith("config error: --baseline = ") \
                and words in err[0], err
        assert not (tmp_path / "r" / "report.md").exists()
