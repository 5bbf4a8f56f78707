"""Sensor noise over ROS: the plant publishes the noisy pose, the graph sees it, and a lockstep
run still equals the engine (both draw the same counter-based noise)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auv_formation.engine import simulate
from auv_formation.recording import read_run
from auv_formation.ros.launch import launch
from tests.conftest import paper_config
from tests.ros.helpers import isolated_ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]

STEPS = 200


#: the remedy for pose noise on a whole-message rule (docs/choices.md, "Pose noise"): the
#: trigger's low-pass with its state in the controller node
FILTERED = ("observer.switch=implicit", "trigger.mode=integral", "controller.hold=0.1",
            "trigger.tolerance=0.01", "trigger.filter=0.1")


@pytest.mark.parametrize("pose,extra", [("measured", ()), ("estimate", ()),
                                        ("measured", FILTERED)],
                         ids=["measured", "estimate", "measured-filtered-integral"])
def test_a_noisy_run_over_ros_equals_the_engine(tmp_path: Path, pose: str,
                                                extra: tuple[str, ...]) -> None:
    cfg = paper_config(f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
                       "ros.discovery_timeout=30", "sensors.seed=3", f"controller.pose={pose}",
                       "sensors.pose_noise_std=[0.01, 0.01, 0.01, 0.0087, 0.0087]", *extra)
    bag = tmp_path / "bag"
    with isolated_ros_env():
        res = launch(cfg, str(bag), composed=True, quiet=True)
    assert res.code == 0, res
    rr = read_run(bag)
    eng = simulate(cfg, progress=False)
    assert rr.steps == eng.steps_done == STEPS
    for i, f in enumerate(rr.followers):
        np.testing.assert_array_equal(f.fired, eng.fired[:, i])
        np.testing.assert_allclose(f.u_eq, eng.signals["u_eq"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.v_hat, eng.signals["v_hat"][:, i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(f.e1, eng.signals["e1"][:, i], rtol=0, atol=1e-9)
    if extra:  # the filter really holds messages back (unfiltered: every step fires)
        assert 0 < eng.sent.sum() < 0.5 * eng.sent.size
    # the noise is really there: the estimate's innovation x - x_hat has centimetre spread
    assert 0.005 < float(np.std(eng.signals["x_tilde"][STEPS // 2:, :, 0])) < 0.03
