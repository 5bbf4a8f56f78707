"""The step loop's singularity check (``plant_sim.model.singular``, a kernel) and the check of a
pose handed in (``check_attitude``) are one rule: ``|theta| >= THETA_LIMIT`` or a pose that is
not finite, the limit itself included."""

from __future__ import annotations

import numpy as np
import pytest

from plant_sim.model import THETA_LIMIT, SingularAttitudeError, check_attitude, singular

THETAS = [0.0, 1.4, THETA_LIMIT, -THETA_LIMIT, np.nextafter(THETA_LIMIT, 0.0),
          -np.nextafter(THETA_LIMIT, 0.0), np.nextafter(THETA_LIMIT, 2.0), np.pi / 2, np.nan,
          np.inf]


def _rejected(eta: np.ndarray) -> bool:
    try:
        check_attitude(eta)
    except SingularAttitudeError:
        return True
    return False


@pytest.mark.parametrize("theta", THETAS)
def test_singular_agrees_with_check_attitude(theta: float) -> None:
    eta = np.array([1.0, -2.0, 3.0, theta, 0.4])
    assert singular(eta) == _rejected(eta)


def test_the_limit_itself_is_singular_and_just_inside_is_not() -> None:
    at, inside = np.zeros(5), np.zeros(5)
    at[3], inside[3] = THETA_LIMIT, np.nextafter(THETA_LIMIT, 0.0)
    assert singular(at)
    assert not singular(inside)
