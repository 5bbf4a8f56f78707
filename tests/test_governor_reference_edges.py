"""The governed reference (``auv_formation.governor.governed_reference``, the kernel the law
reads with thrusters) at its edges: a channel with nothing to govern (T = 0, and every channel
under the clip law) is the leader's reference at every time, t = 0 included, and the governor
reports itself running exactly while some channel has t < T."""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.governor import governed_reference
from plant_sim.thrusters import (
    A_GOV_D0,
    A_GOV_T,
    A_GOV_V0,
    A_INFO,
    I_LAW,
    LAW_CLIP,
    LAW_GOVERNOR,
    builtin_layout,
    pack,
)

X0 = np.array([1.0, -2.0, 3.0, 0.1, -0.4])
X0D = np.array([0.3, 0.2, -0.1, 0.0, 0.02])
X0DD = np.array([0.0, -0.01, 0.02, 0.0, 0.001])
T_GOV = np.array([0.0, 1.5, 2.0, 0.0, 0.5])  # s, channels 0 and 3 with nothing to govern


def _act(law: int) -> np.ndarray:
    act = pack(builtin_layout("hover6"), law=law)
    if law == LAW_GOVERNOR:
        act[A_GOV_T, :5] = T_GOV
        act[A_GOV_D0, :5] = np.where(T_GOV > 0, [0.0, 0.8, -0.3, 0.0, 0.2], 0.0)
        act[A_GOV_V0, :5] = np.where(T_GOV > 0, [0.0, -0.1, 0.05, 0.0, 0.3], 0.0)
    assert act[A_INFO, I_LAW] == law
    return act


def _reference(act: np.ndarray, t: float) -> tuple[bool, np.ndarray, np.ndarray]:
    ref, d = np.zeros((3, 5)), np.zeros(5)
    on = bool(governed_reference(act, t, X0, X0D, X0DD, ref, d))
    return on, ref, d


@pytest.mark.parametrize("t", [0.0, 0.01, 7.0])
def test_the_clip_law_reference_is_the_leaders_at_every_time(t: float) -> None:
    on, ref, d = _reference(_act(LAW_CLIP), t)
    assert not on
    np.testing.assert_array_equal(ref, np.stack([X0, X0D, X0DD]))
    np.testing.assert_array_equal(d, 0.0)


def test_channels_with_nothing_to_govern_are_the_leaders_at_t_zero() -> None:
    on, ref, d = _reference(_act(LAW_GOVERNOR), 0.0)
    assert on
    for j in (0, 3):
        assert d[j] == 0.0
        assert [ref[0, j], ref[1, j], ref[2, j]] == [X0[j], X0D[j], X0DD[j]]
    np.testing.assert_array_equal(d[[1, 2, 4]], [0.8, -0.3, 0.2])  # d(0) = d0


def test_the_governor_runs_exactly_while_some_channel_has_t_below_its_T() -> None:
    act = _act(LAW_GOVERNOR)
    last = float(T_GOV.max())
    assert _reference(act, np.nextafter(last, 0.0))[0]
    on, ref, d = _reference(act, last)
    assert not on
    np.testing.assert_array_equal(d, 0.0)
    np.testing.assert_array_equal(ref, np.stack([X0, X0D, X0DD]))
