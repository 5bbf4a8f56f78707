"""The ``thrusters:`` section of a scenario: its schema and its rules, including the
feasibility of the initial state with the thrust the layout has (docs/choices.md,
"Thrusters").

``config/schema.py`` holds the field; ``config/rules.py``'s ``validate`` calls
:func:`validate_thrusters`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from auv_formation.config.parsing import ConfigError
from auv_formation.governor_plan import GOVERNOR_ROOM, InfeasibleError, check_feasible
from plant_sim.thruster_layout import BUILTIN_LAYOUTS, Layout, builtin_layout

__all__ = ["LayoutConfig", "ThrusterConfig", "ThrustersConfig",
           "follower_layouts", "layout_from_config", "validate_thrusters"]

Vec3 = tuple[float, float, float]

@dataclass(frozen=True)
class ThrusterConfig:
    """One thruster: ``position`` (m) and unit ``direction`` in the body frame (x forward,
    y starboard, z down), thrust ``limit`` (N, symmetric; 0 = failed) and first-order
    ``time_constant`` (s; 0 = none)."""

    name: str
    position: Vec3
    direction: Vec3
    limit: float  # N
    time_constant: float = 0.0  # s


@dataclass(frozen=True)
class LayoutConfig:
    """A named thruster layout of the user's."""

    name: str
    thrusters: tuple[ThrusterConfig, ...]


@dataclass(frozen=True)
class ThrustersConfig:
    """Real thrusters (off by default: the paper's unlimited input).

    ``layout``: the layout of every follower, a built-in one (``hover6``,
    ``hover6_stern_failed``) or one of ``layouts``; ``per_follower``: one layout name per
    follower instead (empty: ``layout`` for all); ``law``: ``clip`` (the paper's law, its
    wrench allocated within the limits) or ``governor`` (the paper's law on a reference
    governed for the initial transient, docs/choices.md); ``budget``: the share of the
    layout's guaranteed wrench box the governor's profile may use (-); ``room``: the share
    of kappa1 the governor's peak offset must leave to the law's own error (-), below which
    an initial state is refused (docs/choices.md, "Thrusters": under pose noise the law's
    error in the governed transient needs more than the noise-free 5 %)."""

    enabled: bool = False
    layout: str = "hover6"
    per_follower: tuple[str, ...] = ()
    layouts: tuple[LayoutConfig, ...] = ()
    law: Literal["clip", "governor"] = "governor"
    budget: float = 0.5
    room: float = GOVERNOR_ROOM


def layout_from_config(tc: ThrustersConfig, name: str) -> Layout:
    """The layout called ``name`` (user layouts first, then the built-in ones)."""
    for lay in tc.layouts:
        if lay.name == name:
            ts = lay.thrusters
            d = np.array([t.direction for t in ts], dtype=float)
            return Layout(name=name, names=tuple(t.name for t in ts),
                          position=np.array([t.position for t in ts], dtype=float),
                          direction=d / np.linalg.norm(d, axis=1, keepdims=True),
                          limit=np.array([t.limit for t in ts], dtype=float),
                          time_constant=np.array([t.time_constant for t in ts], dtype=float))
    return builtin_layout(name)


def follower_layouts(cfg: Any) -> list[Layout]:
    """Each follower's layout."""
    tc: ThrustersConfig = cfg.thrusters
    names = tc.per_follower or (tc.layout,) * len(cfg.followers)
    return [layout_from_config(tc, n) for n in names]


def _require(cond: bool, key: str, value: object, rule: str) -> None:
    if not cond:
        raise ConfigError(key, value, rule)


def validate_thrusters(cfg: Any, kernels: bool = True) -> None:
    """Every rule of the ``thrusters`` section, then (with ``kernels``: it runs the
    allocation's kernels) the feasibility of each follower's initial state
    (:func:`auv_formation.governor_plan.check_feasible`)."""
    tc: ThrustersConfig = cfg.thrusters
    if not tc.enabled:
        return
    known = set(BUILTIN_LAYOUTS)
    for i, lay in enumerate(tc.layouts):
        key = f"thrusters.layouts[{i}]"
        _require(lay.name not in known, f"{key}.name", lay.name,
                 "layout names must be unique and not a built-in one "
                 f"({', '.join(BUILTIN_LAYOUTS)})")
        known.add(lay.name)
        _require(len(lay.thrusters) >= 5, f"{key}.thrusters", len(lay.thrusters),
                 "at least 5 thrusters are needed to actuate the 5 controlled DOF")
        for k, t in enumerate(lay.thrusters):
            tk = f"{key}.thrusters[{k}]"
            norm = math.sqrt(sum(v * v for v in t.direction))
            _require(abs(norm - 1.0) <= 1e-6, f"{tk}.direction", t.direction,
                     f"must be a unit vector (its norm is {norm:.6g})")
            _require(t.limit >= 0.0, f"{tk}.limit", t.limit, "must be >= 0 N (0 = failed)")
            _require(t.time_constant >= 0.0, f"{tk}.time_constant", t.time_constant,
                     "must be >= 0 s (0 = no lag)")
    _require(tc.layout in known, "thrusters.layout", tc.layout,
             f"must be one of {', '.join(sorted(known))}")
    n = len(cfg.followers)
    _require(len(tc.per_follower) in (0, n), "thrusters.per_follower", list(tc.per_follower),
             f"needs one layout per follower ({n}), or none")
    for i, name in enumerate(tc.per_follower):
        _require(name in known, f"thrusters.per_follower[{i}]", name,
                 f"must be one of {', '.join(sorted(known))}")
    _require(0.0 < tc.budget < 1.0, "thrusters.budget", tc.budget,
             "must be in (0, 1): the governor's share of the thrust, the rest is left for "
             "the disturbance, drag and feedback")
    _require(0.0 < tc.room < 1.0, "thrusters.room", tc.room,
             "must be in (0, 1): the share of kappa1 the governor leaves to the law's own "
             "error while it runs")
    _require(cfg.transport.mode == "wrench", "transport.mode", cfg.transport.mode,
             "thrusters need the wrench transport (the plant allocates the wrench it holds)")
    if not kernels:
        return
    for i, lay in enumerate(follower_layouts(cfg)):
        _require(lay.rank() == 5, "thrusters.per_follower" if tc.per_follower
                 else "thrusters.layout", lay.name,
                 f"its working thrusters do not actuate all 5 controlled DOF (rank "
                 f"{lay.rank()}), needed by followers[{i}]")
    try:
        check_feasible(cfg, follower_layouts(cfg))
    except InfeasibleError as exc:
        raise ConfigError(exc.key, exc.value, exc.rule) from None
