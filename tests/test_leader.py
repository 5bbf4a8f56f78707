"""Virtual-leader references: analytic derivatives, helix geometry, scalar/array time."""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.leader import Circle, Helix, LeaderReference, StraightLine, make_leader

LEADERS: list[LeaderReference] = [
    Helix(),
    Helix(radius=5.0, omega=0.3, climb_rate=-0.2),
    Circle(),
    Circle(radius=3.0, omega=-0.5),
    StraightLine(),
    StraightLine(speed=1.2, heading=2.1, climb_rate=0.3, start=(1.0, -2.0, 4.0)),
]
T = np.linspace(0.0, 300.0, 301)
H = 1e-3  # s, finite-difference step


@pytest.mark.parametrize("leader", LEADERS, ids=repr)
def test_x0_dot_is_derivative_of_x0(leader: LeaderReference) -> None:
    fd = (leader(T + H).x0 - leader(T - H).x0) / (2.0 * H)
    # central-difference error H^2/6 |x0'''| <= 1e-6/6 r |w|^3 <= 6.3e-8 for these paths;
    # rounding ~ |x0| eps / H < 1e-10. A wrong formula is off by >= 1e-3.
    np.testing.assert_allclose(leader(T).x0_dot, fd, rtol=0, atol=1e-7)


@pytest.mark.parametrize("leader", LEADERS, ids=repr)
def test_x0_ddot_is_derivative_of_x0_dot(leader: LeaderReference) -> None:
    fd = (leader(T + H).x0_dot - leader(T - H).x0_dot) / (2.0 * H)
    # error H^2/6 r w^4 <= 3.2e-8
    np.testing.assert_allclose(leader(T).x0_ddot, fd, rtol=0, atol=1e-7)


def test_helix_is_the_documented_path() -> None:
    ref = Helix()(T)
    w = 0.02
    expected = np.stack(
        [20 * np.sin(w * T), 20 * (1 - np.cos(w * T)), 0.05 * T, 0 * T, w * T], axis=-1
    )
    np.testing.assert_allclose(ref.x0, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("leader", [Helix(), Circle(), Helix(radius=7.0, omega=0.1)], ids=repr)
def test_helix_speed_and_tangent_heading(leader: Helix) -> None:
    ref = leader(T)
    vx, vy = ref.x0_dot[:, 0], ref.x0_dot[:, 1]
    np.testing.assert_allclose(np.hypot(vx, vy), leader.radius * abs(leader.omega), rtol=1e-12)
    heading = np.arctan2(vy, vx)
    wrapped = np.angle(np.exp(1j * (ref.x0[:, 4] - heading)))
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.x0_dot[:, 4], leader.omega, rtol=1e-15)
    np.testing.assert_array_equal(ref.x0[:, 3], 0.0)  # level pitch


def test_paper_helix_speed_is_0p4() -> None:
    ref = Helix()(T)
    np.testing.assert_allclose(np.hypot(ref.x0_dot[:, 0], ref.x0_dot[:, 1]), 0.4, rtol=1e-12)
    np.testing.assert_allclose(ref.x0_dot[:, 2], 0.05, rtol=0, atol=0)


def test_circle_has_no_climb() -> None:
    ref = Circle()(T)
    np.testing.assert_array_equal(ref.x0[:, 2], 0.0)
    np.testing.assert_array_equal(ref.x0_dot[:, 2], 0.0)


def test_straight_line_geometry() -> None:
    line = StraightLine(speed=1.2, heading=2.1, climb_rate=0.3, start=(1.0, -2.0, 4.0))
    ref = line(T)
    np.testing.assert_allclose(np.hypot(ref.x0_dot[:, 0], ref.x0_dot[:, 1]), 1.2, rtol=1e-14)
    np.testing.assert_allclose(np.arctan2(ref.x0_dot[:, 1], ref.x0_dot[:, 0]), 2.1, rtol=1e-14)
    np.testing.assert_allclose(ref.x0[:, 4], 2.1, rtol=0)
    np.testing.assert_allclose(ref.x0[0, :3], [1.0, -2.0, 4.0], rtol=0)
    np.testing.assert_array_equal(ref.x0_ddot, 0.0)


@pytest.mark.parametrize("leader", LEADERS, ids=repr)
def test_scalar_and_array_time_agree(leader: LeaderReference) -> None:
    arr = leader(T)
    assert arr.x0.shape == arr.x0_dot.shape == arr.x0_ddot.shape == (T.size, 5)
    for k in (0, 17, 300):
        one = leader(float(T[k]))
        assert one.x0.shape == one.x0_dot.shape == one.x0_ddot.shape == (5,)
        np.testing.assert_allclose(one.x0, arr.x0[k], rtol=1e-15, atol=0)
        np.testing.assert_allclose(one.x0_dot, arr.x0_dot[k], rtol=1e-15, atol=0)
        np.testing.assert_allclose(one.x0_ddot, arr.x0_ddot[k], rtol=1e-15, atol=0)


def test_make_leader_by_name() -> None:
    assert make_leader("helix", radius=5.0) == Helix(radius=5.0)
    assert make_leader("circle") == Circle()
    assert make_leader("line", speed=0.7) == StraightLine(speed=0.7)
    with pytest.raises(KeyError):
        make_leader("spiral")
