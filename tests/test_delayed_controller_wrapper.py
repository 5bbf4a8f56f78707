"""The controller's array wrapper (``event_controller.control_step``, which the ROS-free node
path of tests/oracles.py steps) keeps the history of held inputs that the link-delay model
(``controller.link_delay_steps`` > 0) gives the observer: step by step it is the engine."""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.engine import simulate
from tests.conftest import paper_config
from tests.oracles import node_path


@pytest.mark.parametrize("delay", [1, 2])
def test_control_step_with_a_link_delay_model_is_the_engine(delay: int) -> None:
    cfg = paper_config("simulation.duration=0.5", f"transport.delay_steps={delay}",
                       f"controller.link_delay_steps={delay}")
    run = node_path(cfg, steppers=False)
    r = simulate(cfg, progress=False)
    np.testing.assert_array_equal(np.array(run["fired"]), r.fired)
    np.testing.assert_allclose(run["eta"], r.eta, rtol=0, atol=1e-9)
