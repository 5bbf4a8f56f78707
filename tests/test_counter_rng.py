"""The counter-based generator behind the link's loss and the pose noise."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from plant_sim.counter_rng import STREAM_LINK, STREAM_NOISE, gaussian, uniform


def _u(seed: int, stream: int, n: int) -> np.ndarray:
    return np.array([uniform(seed, stream, k, k % 7, k % 5) for k in range(n)])


def test_uniform_draws_have_the_moments_of_u01() -> None:
    u = _u(3, STREAM_LINK, 40000)
    assert u.min() >= 0.0 and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 0.01 and abs(u.var() - 1 / 12) < 0.003
    hist = np.histogram(u, bins=20, range=(0, 1))[0]
    assert np.all(np.abs(hist - 2000) < 200)  # ~4.5 sigma of a binomial count


def test_gaussian_draws_have_unit_variance_and_no_lag_correlation() -> None:
    g = np.array([gaussian(9, STREAM_NOISE, k, 1, 2) for k in range(40000)])
    assert abs(g.mean()) < 0.02 and abs(g.std() - 1.0) < 0.02
    assert abs(np.corrcoef(g[:-1], g[1:])[0, 1]) < 0.02
    assert abs(np.mean(np.abs(g) < 1.0) - 0.6827) < 0.01


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**63 - 1), k=st.integers(0, 10**9), row=st.integers(0, 1000),
       slot=st.integers(0, 5))
def test_a_draw_depends_only_on_its_coordinates(seed: int, k: int, row: int, slot: int) -> None:
    a = uniform(seed, STREAM_LINK, k, row, slot)
    _u(seed + 1, STREAM_NOISE, 10)  # other draws in between change nothing
    assert uniform(seed, STREAM_LINK, k, row, slot) == a
    assert uniform(seed, STREAM_NOISE, k, row, slot) != a
    assert uniform(seed ^ 1, STREAM_LINK, k, row, slot) != a
