"""The designs beyond the paper over ROS 2 (config/efficient.yaml: implicit observer switch,
controller.hold, the integral whole-message trigger), lockstep, against the engine: real rclpy
nodes in separate processes and composed in one process, real DDS, bags read back.

A lockstep run must send a wrench on exactly the engine's steps, with the same states,
estimates and inputs; the controller's, the plant's and the bag's counts must agree; and the
delay model (``controller.link_delay_steps``) over a lossy, delayed link must give the
observer node the same input as the engine's loop (it travels in the controller's ack).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auv_formation.config import load_config
from auv_formation.counting import count_bag
from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.launch import launch
from tests.conftest import ROOT
from tests.oracles import assert_same_as_engine
from tests.ros.helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

STEPS = 1000
SHORT = [f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
         "ros.discovery_timeout=30"]


def _run(tmp: Path, composed: bool, *overrides: str):
    cfg = load_config(ROOT / "config" / "efficient.yaml", [*SHORT, *overrides])
    bag = tmp / ("composed" if composed else "processes")
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=composed, quiet=True)
    assert res.code == 0, res
    return bag, cfg


def _assert_same_as_engine(bag: Path, cfg) -> None:
    eng = assert_same_as_engine(bag, cfg, STEPS)
    rep = count_bag(bag)
    assert rep.problems == []
    for i, f in enumerate(rep.followers):
        assert f.counts_agree
        assert f.controller_count == f.bag_count == f.wrench_messages == int(eng.sent[:, i].sum())
        assert 0 < f.wrench_messages < 0.2 * STEPS  # the saving is real


#: wrench messages per follower of config/efficient.yaml over the first 1000 steps, measured
#: (engine and ROS agree). Pinned so that a change of the preset itself fails here, which a
#: comparison with the engine cannot see: trigger.tolerance 0.001 gives 44 / 40,
#: controller.hold 0.05 gives 124 / 106, observer.switch tanh 83 / 74
PINNED_MESSAGES = [83, 70]
#: the first wrench steps of auv1 in that run
PINNED_AUV1_STEPS = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 13]


@pytest.mark.parametrize("composed", [False, True], ids=["processes", "composed"])
def test_efficient_preset_over_ros_equals_the_engine(tmp_path: Path, composed: bool) -> None:
    bag, cfg = _run(tmp_path, composed)
    _assert_same_as_engine(bag, cfg)
    rr = read_run(bag)
    assert [int(f.wrench_steps.size) for f in rr.followers] == PINNED_MESSAGES
    assert rr.followers[0].wrench_steps[:12].tolist() == PINNED_AUV1_STEPS
    rep = count_bag(bag)
    assert [f.bag_count for f in rep.followers] == PINNED_MESSAGES


@pytest.mark.parametrize("change", ["trigger.tolerance=0.001", "controller.hold=0.05",
                                    "observer.switch=tanh"])
def test_the_pinned_figures_see_a_change_of_the_preset(change: str) -> None:
    """The pin above is not vacuous: each of these changes to the preset moves the messages
    (engine only; the ROS runs equal the engine, as the test above checks)."""
    cfg = load_config(ROOT / "config" / "efficient.yaml", [*SHORT, change])
    assert simulate(cfg, progress=False).sent.sum(axis=0).tolist() != PINNED_MESSAGES


def test_delay_model_over_a_lossy_delayed_link_equals_the_engine(tmp_path: Path) -> None:
    bag, cfg = _run(tmp_path, True, "transport.delay_steps=5", "controller.link_delay_steps=5",
                    "transport.drop_probability=0.2", "transport.seed=4",
                    "trigger.mode=lyapunov")
    _assert_same_as_engine(bag, cfg)


def test_resend_over_a_lossy_delayed_link_equals_the_engine(tmp_path: Path) -> None:
    """``transport.resend``: the controller node schedules the fresh event of a lost wrench
    as the engine's loop does (both read the link's loss draw of that wrench), so the ROS run
    sends on the engine's steps, resends included; and the resend acts on these draws (the
    engine's events differ without it; tests/test_resend.py checks what they are)."""
    lossy = ("transport.delay_steps=5", "controller.link_delay_steps=5",
             "transport.drop_probability=0.2", "transport.seed=4")
    bag, cfg = _run(tmp_path, True, *lossy, "transport.resend=true")
    _assert_same_as_engine(bag, cfg)
    without = load_config(ROOT / "config" / "efficient.yaml", [*SHORT, *lossy])
    assert not np.array_equal(simulate(cfg, progress=False).sent,
                              simulate(without, progress=False).sent)
