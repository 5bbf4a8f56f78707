"""A ``leader`` section of a scenario file gives the path it names (issue 19: the sampled
mutant ``leader.leader_from_config`` 34, a ``circle`` section read as a helix, survived: no
test built a circle from a configuration, and the helix then climbs at the section's default
``climb_rate``, 0.05 m/s)."""

from __future__ import annotations

import numpy as np

from auv_formation.config import load_config
from auv_formation.leader import Circle, leader_from_config, make_leader
from tests.conftest import ROOT


def test_a_circle_section_is_a_circle_at_constant_depth() -> None:
    L = load_config(ROOT / "config" / "fast_circle.yaml").leader
    assert L.kind == "circle" and L.climb_rate != 0.0  # the default, which a circle ignores
    path = leader_from_config(L)
    assert isinstance(path, Circle) and path == make_leader("circle", radius=L.radius,
                                                            omega=L.omega)
    t = np.linspace(0.0, 300.0, 301)
    ref = path(t)
    z = np.asarray(ref.x0)[..., 2]
    assert np.all(z == z[0])  # no climb


def test_a_line_section_keeps_its_climb_rate() -> None:
    """(issue 19, sample 3: ``leader_from_config`` 12, the line built without its
    ``climb_rate``, survived.) A line section's climb rate is the path's depth rate."""
    cfg = load_config(ROOT / "config" / "paper.yaml",
                      ["leader.kind=line", "leader.climb_rate=0.3", "leader.speed=0.5"])
    path = leader_from_config(cfg.leader)
    t = np.linspace(0.0, 100.0, 101)
    ref = path(t)
    np.testing.assert_array_equal(np.asarray(ref.x0_dot)[..., 2], 0.3)
    np.testing.assert_allclose(np.asarray(ref.x0)[..., 2] - np.asarray(ref.x0)[0, 2], 0.3 * t,
                               rtol=1e-12, atol=1e-12)
