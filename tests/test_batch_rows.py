"""The batch engine equals the single-scenario engine row by row, bit for bit (issue 23).

A batch stacks scenarios as the rows of one call of the parallel loop
(:func:`auv_formation.lockstep.run_steps`); one scenario runs the loop's serial twin. Each
prange iteration is independent of the others, so whatever the batch loop does to go faster
(thread count, where each group's state lives during a call) must leave every number of every
row as that scenario's own run gives it: exact equality, no tolerance.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
import pytest

from auv_formation.bench import formation_config
from auv_formation.engine import CHUNK, simulate, simulate_batch, simulate_metrics
from auv_formation.result import SIGNALS

#: The benchmark's batch (auv_formation/bench.py): N = 2 formations, one trigger constant per
#: row, plus other trigger modes and a three-follower group (groups of unequal size).
STEPS = 160


def _configs():
    cfgs = [formation_config(2, STEPS, [f"trigger.s1={0.005 * (1 + i % 7)!r}"])
            for i in range(5)]
    cfgs.append(formation_config(3, STEPS, ["trigger.mode=relative"]))
    cfgs.append(formation_config(2, STEPS, ["trigger.mode=fixed", "trigger.s1=0.02"]))
    return cfgs


def _same(a, b) -> bool:
    """Equal, NaN equal to NaN (floats compared exactly)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def test_batch_rows_equal_single_runs_bit_for_bit() -> None:
    cfgs = _configs()
    batch, slices = simulate_batch(cfgs, progress=False, signals=SIGNALS)
    for cfg, sl in zip(cfgs, slices, strict=True):
        alone = simulate(cfg, progress=False, signals=SIGNALS)
        np.testing.assert_array_equal(batch.eta[:, sl], alone.eta)
        np.testing.assert_array_equal(batch.sigma[:, sl], alone.sigma)
        np.testing.assert_array_equal(batch.fired[:, sl], alone.fired)
        np.testing.assert_array_equal(batch.relative[:, sl], alone.relative)
        np.testing.assert_array_equal(batch.sent[:, sl], alone.sent)
        for name in SIGNALS:
            np.testing.assert_array_equal(batch.signals[name][:, sl], alone.signals[name],
                                          err_msg=name)
        np.testing.assert_array_equal(batch.delivered[sl], alone.delivered)
        assert batch.fired[:, sl].any()  # the rows did something


@pytest.mark.parametrize("threads", [1, 2])
def test_batch_metrics_equal_single_runs_on_any_thread_count(threads: int) -> None:
    """The accumulated figures of merit of every row, with the batch on 1 or 2 threads, equal
    the scenario's own run exactly; and a batch longer than one call of the loop (``CHUNK``
    steps) carries its state from one call to the next."""
    steps = CHUNK + 37
    cfgs = [formation_config(2, steps, [f"trigger.s1={0.005 * (1 + i)!r}"]) for i in range(3)]
    before = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        bm = simulate_metrics(cfgs)
    finally:
        numba.set_num_threads(before)
    for g, cfg in enumerate(cfgs):
        single = simulate_metrics([cfg])
        assert bm.steps_done[g] == single.steps_done[0] == steps
        assert bm.stop_reasons[g] is None
        for a, b in zip(bm.followers[g], single.followers[0], strict=True):
            assert a.name.split("/")[-1] == b.name.split("/")[-1]  # batch names: "g/name"
            for f in dataclasses.fields(a):
                if f.name == "name":
                    continue
                assert _same(getattr(a, f.name), getattr(b, f.name)), (g, a.name, f.name)
        assert _same(bm.e1_settling_s[g], single.e1_settling_s[0])
