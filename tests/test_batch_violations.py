"""A batch of scenarios reports each barrier crossing with the bound of the follower that
crossed it: the same violations as the scenario run alone (issue 19: the mutant
``engine._violations`` 92, ``kap[a - q]`` for ``kap[a + q]``, survived every test, since no
test had a crossing outside the first rows of a batch)."""

from __future__ import annotations

from dataclasses import replace

from auv_formation.engine import simulate, simulate_batch
from auv_formation.result import Violation
from tests.conftest import paper_config

#: An unmeasured 6 m/s initial surge of auv2: |e2| crosses its kappa2 = 1 m/s
#: (tests/test_engine.py::test_broken_barrier_stops_with_a_message_or_saturates_without_nan).
BROKEN = ("followers[1].initial_velocity=[6, 0, 0, 0, 0]", "simulation.duration=3.0",
          "controller.on_violation=saturate")


def _order(v: Violation) -> tuple[int, int, int]:
    return v.step, v.error, v.channel


def test_a_crossing_in_a_later_scenario_of_a_batch_reports_its_own_bound() -> None:
    # first scenario: the paper with a wider bound for auv2 (1.5 m/s), which it keeps; second:
    # the broken one (auv2's kappa2 = 1). The crossing is on row 3 of 4 (scenario 2, follower
    # 2): a bound read from any other row would be 1.5 or 2.
    wide = paper_config("simulation.duration=3.0", "controller.on_violation=saturate",
                        "followers[1].kappa2=1.5")
    broken = paper_config(*BROKEN)
    batch, slices = simulate_batch([wide, broken], progress=False)
    alone = simulate(broken, progress=False)
    assert alone.violations, "the broken scenario must cross a barrier"
    assert {v.follower for v in alone.violations} == {"auv2"}
    assert 2 in {v.error for v in alone.violations}
    assert all(v.kappa == 1.0 and abs(v.value) >= 1.0 for v in alone.violations)  # auv2's
    # the batch's crossings are the lone run's, bound and all, under the batch's name of the
    # follower (scenario index / name); the wide scenario has none
    assert sorted(batch.violations, key=_order) == sorted(
        (replace(v, follower=f"1/{v.follower}") for v in alone.violations), key=_order)
    assert slices[1] == slice(2, 4)
