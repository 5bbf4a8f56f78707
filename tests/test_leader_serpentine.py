"""The serpentine survey leader (``config/survey.yaml``): its derivatives are those of its
path, and the path is the documented one (test_leader.py covers the helix, circle and line)."""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.leader import Serpentine

LEADERS = [Serpentine(), Serpentine(speed=1.1, amplitude=4.0, omega=0.2, depth_amplitude=-3.0,
                                    depth_omega=0.05)]
T = np.linspace(0.0, 300.0, 301)
H = 1e-3  # s, finite-difference step


@pytest.mark.parametrize("leader", LEADERS, ids=repr)
def test_serpentine_rates_are_the_derivatives_of_its_path(leader: Serpentine) -> None:
    # central differences: error H^2/6 |x'''| < 1e-8 for these paths, rounding < 1e-10
    ref = leader(T)
    fd1 = (leader(T + H).x0 - leader(T - H).x0) / (2.0 * H)
    fd2 = (leader(T + H).x0_dot - leader(T - H).x0_dot) / (2.0 * H)
    np.testing.assert_allclose(ref.x0_dot, fd1, rtol=0, atol=1e-7)
    np.testing.assert_allclose(ref.x0_ddot, fd2, rtol=0, atol=1e-7)


def test_serpentine_is_the_documented_path_at_scalar_and_array_times() -> None:
    v, A, w, zc, wz = 0.5, 10.0, 0.03, 2.0, 0.01
    expected = np.stack([v * T, A * np.sin(w * T), zc * np.sin(wz * T), 0 * T,
                         np.arctan(A * w * np.cos(w * T) / v)], axis=-1)
    ref = Serpentine()(T)
    assert ref.x0.shape == ref.x0_dot.shape == ref.x0_ddot.shape == (T.size, 5)
    np.testing.assert_allclose(ref.x0, expected, rtol=0, atol=1e-12)
    one = Serpentine()(37.0)
    assert one.x0.shape == one.x0_dot.shape == one.x0_ddot.shape == (5,)
    np.testing.assert_allclose(one.x0_dot, Serpentine()(np.array([37.0])).x0_dot[0], rtol=0,
                               atol=0)
    # forward speed v, zero pitch
    np.testing.assert_array_equal(ref.x0_dot[:, 0], v)
    np.testing.assert_array_equal(ref.x0[:, 3], 0.0)
