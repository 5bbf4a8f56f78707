"""Virtual-leader references ``x_0(t)`` with analytic ``x0_dot`` and ``x0_ddot``.

The paper does not publish its leader path (docs/equations.md §7 [choice]); the default is the
helix of that section.
All references are 5-DOF ``[x, y, z, theta, psi]`` in the earth (NED) frame, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

__all__ = ["Circle", "Helix", "LeaderReference", "Reference", "Serpentine", "StraightLine",
           "leader_from_config", "leader_references", "make_leader", "time_grid"]


@dataclass(frozen=True)
class Reference:
    """Leader reference at one or many times: each array has shape ``(..., 5)``."""

    x0: np.ndarray  # m, rad
    x0_dot: np.ndarray  # m/s, rad/s
    x0_ddot: np.ndarray  # m/s^2, rad/s^2


class LeaderReference(Protocol):
    """A path ``t -> (x0, x0_dot, x0_ddot)``; ``t`` may be a scalar or an array (s)."""

    def __call__(self, t: float | np.ndarray) -> Reference: ...


def _stack(*cols: np.ndarray | float, like: np.ndarray) -> np.ndarray:
    return np.stack([np.broadcast_to(np.asarray(c, dtype=float), like.shape) for c in cols], -1)


@dataclass(frozen=True)
class Helix:
    """``x0 = [r sin(wt), r (1 - cos(wt)), c t, 0, w t]`` (docs/equations.md §7): yaw along the
    tangent.

    radius: m; omega: rad/s; climb_rate: m/s (positive = deeper in NED).
    """

    radius: float = 20.0  # m
    omega: float = 0.02  # rad/s
    climb_rate: float = 0.05  # m/s

    def __call__(self, t: float | np.ndarray) -> Reference:
        t = np.asarray(t, dtype=float)
        r, w, c = self.radius, self.omega, self.climb_rate
        s, co = np.sin(w * t), np.cos(w * t)
        z = np.zeros_like(t)
        return Reference(
            x0=_stack(r * s, r * (1.0 - co), c * t, z, w * t, like=t),
            x0_dot=_stack(r * w * co, r * w * s, c + z, z, w + z, like=t),
            x0_ddot=_stack(-r * w * w * s, r * w * w * co, z, z, z, like=t),
        )


@dataclass(frozen=True)
class Circle(Helix):
    """A horizontal circle: the helix with no climb."""

    climb_rate: float = 0.0  # m/s


@dataclass(frozen=True)
class StraightLine:
    """Constant-velocity line from ``start`` with horizontal ``speed`` along ``heading``.

    speed: m/s; heading: rad (yaw of the path); climb_rate: m/s; start: m (x, y, z).
    """

    speed: float = 0.4  # m/s
    heading: float = 0.0  # rad
    climb_rate: float = 0.0  # m/s
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m

    def __call__(self, t: float | np.ndarray) -> Reference:
        t = np.asarray(t, dtype=float)
        vx, vy = self.speed * np.cos(self.heading), self.speed * np.sin(self.heading)
        x0, y0, z0 = self.start
        z = np.zeros_like(t)
        return Reference(
            x0=_stack(x0 + vx * t, y0 + vy * t, z0 + self.climb_rate * t, z, self.heading + z,
                      like=t),
            x0_dot=_stack(vx + z, vy + z, self.climb_rate + z, z, z, like=t),
            x0_ddot=_stack(z, z, z, z, z, like=t),
        )


@dataclass(frozen=True)
class Serpentine:
    """A survey leg: constant forward speed, a sinusoidal sway and depth, yaw along the
    horizontal tangent::

        x0 = [v t, A sin(w t), zc sin(wz t), 0, atan(A w cos(w t) / v)]

    speed v: m/s; amplitude A: m; omega w: rad/s; depth_amplitude zc: m; depth_omega wz: rad/s.
    With ``y1 = A w cos(w t)``, ``y2 = -A w^2 sin(w t)``, ``y3 = -A w^3 cos(w t)`` (the first
    three derivatives of the sway) and ``q = v^2 + y1^2``::

        psi_dot  = v y2 / q
        psi_ddot = v (y3 q - 2 y1 y2^2) / q^2
    """

    speed: float = 0.5  # m/s
    amplitude: float = 10.0  # m
    omega: float = 0.03  # rad/s
    depth_amplitude: float = 2.0  # m
    depth_omega: float = 0.01  # rad/s

    def __call__(self, t: float | np.ndarray) -> Reference:
        t = np.asarray(t, dtype=float)
        v, A, w = self.speed, self.amplitude, self.omega
        zc, wz = self.depth_amplitude, self.depth_omega
        s, c = np.sin(w * t), np.cos(w * t)
        y1, y2, y3 = A * w * c, -A * w * w * s, -A * w**3 * c
        q = v * v + y1 * y1
        z = np.zeros_like(t)
        return Reference(
            x0=_stack(v * t, A * s, zc * np.sin(wz * t), z, np.arctan2(y1, v), like=t),
            x0_dot=_stack(v + z, y1, zc * wz * np.cos(wz * t), z, v * y2 / q, like=t),
            x0_ddot=_stack(z, y2, -zc * wz * wz * np.sin(wz * t), z,
                           v * (y3 * q - 2.0 * y1 * y2 * y2) / (q * q), like=t),
        )


def make_leader(kind: str, **params: float | tuple[float, ...]) -> LeaderReference:
    """Build a leader path by name: ``helix``, ``circle``, ``line`` or ``serpentine``."""
    table: dict[str, type] = {"helix": Helix, "circle": Circle, "line": StraightLine,
                              "serpentine": Serpentine}
    return table[kind](**params)


def leader_from_config(L: Any) -> LeaderReference:
    """The path described by a ``leader`` config section (``LeaderConfig``)."""
    if L.kind == "line":
        return make_leader("line", speed=L.speed, heading=L.heading, climb_rate=L.climb_rate,
                           start=L.start)
    if L.kind == "serpentine":
        return make_leader("serpentine", speed=L.speed, amplitude=L.amplitude, omega=L.omega,
                           depth_amplitude=L.depth_amplitude, depth_omega=L.depth_omega)
    if L.kind == "circle":
        return make_leader("circle", radius=L.radius, omega=L.omega)
    return make_leader("helix", radius=L.radius, omega=L.omega, climb_rate=L.climb_rate)


def time_grid(simulation: Any) -> np.ndarray:
    """``t_k = k dt`` for k = 0..K (s) of a ``simulation`` config section: the grid on which
    every path (engine, ROS nodes, report) evaluates the leader's reference."""
    return np.arange(simulation.steps + 1) * simulation.dt


def leader_references(cfg: Any) -> Reference:
    """The leader's reference of a ``ScenarioConfig`` on :func:`time_grid`, each ``(K + 1, 5)``
    (what :meth:`auv_formation.scenario.Scenario.references` gives, without building the
    scenario's kernels: the leader node needs no compiler)."""
    return leader_from_config(cfg.leader)(time_grid(cfg.simulation))
