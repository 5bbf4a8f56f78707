"""A signal asked for alone is recorded as in a run that asks for every signal (the engine
logs only the signals it is asked for: :data:`auv_formation.result.SIGNALS`). A run's numbers
do not depend on what it records, and no recorded signal depends on which others are recorded
beside it (the loop writes a signal's slot only when some signal is asked for: a condition on
their number, ``nsig > 0``, that a mutant ``nsig > 1`` turned into 'only with two or more')."""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.engine import simulate
from auv_formation.result import SIGNALS
from tests.conftest import paper_config

SHORT = ("simulation.duration=0.5",)


@pytest.fixture(scope="module")
def every_signal():
    return simulate(paper_config(*SHORT), progress=False, signals=SIGNALS)


@pytest.mark.parametrize("name", SIGNALS)
def test_a_signal_recorded_alone_is_the_one_recorded_with_every_other(every_signal,
                                                                      name: str) -> None:
    alone = simulate(paper_config(*SHORT), progress=False, signals=(name,))
    assert set(alone.signals) == {name}
    assert alone.signals[name].shape == every_signal.signals[name].shape
    assert np.isfinite(alone.signals[name]).all()
    np.testing.assert_array_equal(alone.signals[name], every_signal.signals[name])
    np.testing.assert_array_equal(alone.fired, every_signal.fired)
