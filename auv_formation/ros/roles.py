"""The one place that picks a node's class: (role, timing policy) -> class. The node processes
(:mod:`~auv_formation.ros.entry`) and the composed launch (:mod:`~auv_formation.ros.launch`)
both build their nodes through :func:`build_node`.

``ros.clock: sim`` picks the lockstep class of a role, ``wall`` the free-running one; the
benchmark's floor (``--floor``: same graph and traffic, no computation) exists in lockstep only.
Classes are imported when picked: a process imports only the role it runs.
"""

from __future__ import annotations

import importlib
from typing import Any

from auv_formation.config import ScenarioConfig

__all__ = ["CLASSES", "FLOOR", "ROLES", "build_node", "node_class"]

#: (role, free-running) -> "module:Class"
CLASSES: dict[tuple[str, bool], str] = {
    ("plant", False): "auv_formation.ros.plant_lockstep:LockstepPlant",
    ("plant", True): "auv_formation.ros.plant_free:FreePlant",
    ("leader", False): "auv_formation.ros.leader_node:LockstepLeader",
    ("leader", True): "auv_formation.ros.leader_node:FreeLeader",
    ("observer", False): "auv_formation.ros.observer_node:LockstepObserver",
    ("observer", True): "auv_formation.ros.observer_node:FreeObserver",
    ("controller", False): "auv_formation.ros.controller_node:LockstepController",
    ("controller", True): "auv_formation.ros.controller_node:FreeController",
    ("recorder", False): "auv_formation.ros.recorder_node:RecorderNode",
    ("recorder", True): "auv_formation.ros.recorder_node:RecorderNode",
}
#: role -> "module:Class" of the benchmark floor (lockstep)
FLOOR: dict[str, str] = {
    "plant": "auv_formation.ros.floor:FloorPlant",
    "leader": "auv_formation.ros.floor:FloorLeader",
    "observer": "auv_formation.ros.floor:FloorObserver",
    "controller": "auv_formation.ros.floor:FloorController",
}
ROLES = ("plant", "leader", "observer", "controller", "recorder")


def _load(path: str) -> type:
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def node_class(role: str, free: bool, floor: bool = False) -> type:
    """The class of a ``role`` node under a timing policy (``free``: ``ros.clock: wall``);
    ``floor``: the benchmark's no-computation variant (lockstep only; the recorder has
    none)."""
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r}: one of {', '.join(ROLES)}")
    if floor and role in FLOOR:
        if free:
            raise ValueError("the benchmark floor runs in lockstep only (ros.clock: sim)")
        return _load(FLOOR[role])
    return _load(CLASSES[(role, free)])


def build_node(role: str, cfg: ScenarioConfig, follower: str | None = None,
               bag: str | None = None, floor: bool = False, **kwargs: Any) -> Any:
    """Create one node of the graph by role, of the class :func:`node_class` picks for
    ``cfg.ros.clock`` (``floor``: the no-computation variant)."""
    from auv_formation.ros.topics import graph

    cls = node_class(role, cfg.ros.clock == "wall", floor)
    g = graph(cfg)
    if role == "recorder":
        return cls(cfg, g, bag, **kwargs)
    if role in ("observer", "controller"):
        return cls(cfg, g, follower, **kwargs)
    return cls(cfg, g, **kwargs)
