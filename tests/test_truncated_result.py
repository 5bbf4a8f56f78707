"""``SimResult.truncated`` (the steps that ran of a stopped run) keeps why the run stopped and
every per-run field; only the per-step arrays are cut to ``steps_done``."""

from __future__ import annotations

import dataclasses

import numpy as np

from auv_formation.engine import simulate
from tests.conftest import paper_config


def test_a_truncated_result_keeps_its_stop_reason_and_run_fields() -> None:
    full = simulate(paper_config("simulation.duration=0.1"), progress=False)
    stopped = dataclasses.replace(full, steps_done=4, stop_reason="stopped by the test")
    cut = stopped.truncated()
    assert cut.stop_reason == "stopped by the test"
    assert cut.steps_done == 4
    assert cut.eta.shape[0] == 5 and cut.fired.shape[0] == 4
    np.testing.assert_array_equal(cut.eta, full.eta[:5])
    for f in dataclasses.fields(full):
        if f.name in ("names", "trigger", "observer", "transport", "violations", "wall_s",
                      "group_steps_done", "group_stop_reasons", "dt"):
            assert getattr(cut, f.name) == getattr(stopped, f.name), f.name
