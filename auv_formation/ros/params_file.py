"""The nodes' ROS parameters as data: which start-up parameters each role takes, the read-only
mirror of a scenario (``scenario.<section>.<key>``) and the params file (ROS format) of a
whole graph. Pure Python (no rclpy): ``auv-formation params`` and the tests use it as it is;
:mod:`auv_formation.ros.node_params` declares the same names on the nodes.

The scenario YAML stays the one source of truth: a params file only names it (``config``,
an absolute path) and the ``set`` overrides, plus each node's own ``follower`` or ``bag``.

    /plant:
      ros__parameters:
        config: /abs/config/paper.yaml
        set: [trigger.s1=0.02]
    /auv1/controller:
      ros__parameters:
        config: /abs/config/paper.yaml
        set: [trigger.s1=0.02]
        follower: auv1
    /recorder:
      ros__parameters: {config: ..., set: [...], bag: /abs/runs/b1}

``set`` is left out when there are no overrides: ROS cannot type an empty list (rcl reads
``[]`` as "not set").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from auv_formation.config import ScenarioConfig
from auv_formation.config.dump import config_to_dict
from auv_formation.ros.topics import graph

__all__ = ["MIRROR_PREFIX", "STARTUP_BY_ROLE", "STARTUP_PARAMETERS", "params_document",
           "params_yaml", "scenario_parameters", "startup_names"]

#: prefix of the read-only mirror of the effective scenario
MIRROR_PREFIX = "scenario"
#: every start-up parameter and what it holds (docs/ros.md, "Parameters")
STARTUP_PARAMETERS = {
    "config": "scenario YAML (path; the one source of truth)",
    "set": "overrides KEY=VALUE, the --set language of auv-formation (string array)",
    "follower": "the follower this node serves (observer, controller)",
    "bag": "bag directory the recorder creates (new)",
}
#: which start-up parameters a role declares
STARTUP_BY_ROLE = {
    "plant": ("config", "set"),
    "leader": ("config", "set"),
    "observer": ("config", "set", "follower"),
    "controller": ("config", "set", "follower"),
    "recorder": ("config", "set", "bag"),
}


def startup_names(role: str) -> tuple[str, ...]:
    """The start-up parameters of ``role`` (:data:`STARTUP_BY_ROLE`)."""
    return STARTUP_BY_ROLE[role]


def _is_scalar(v: Any) -> bool:
    return isinstance(v, bool | int | float | str)


def _array(values: list[Any]) -> list[Any] | None:
    """``values`` as one ROS array parameter (bool, integer, double or string array), or
    None if it cannot be one (mixed kinds, nested items). Integers among doubles become
    doubles."""
    if all(isinstance(v, bool) for v in values):
        return list(values)
    if any(isinstance(v, bool) for v in values):
        return None
    if all(isinstance(v, int) for v in values):
        return list(values)
    if all(isinstance(v, int | float) for v in values):
        return [float(v) for v in values]
    if all(isinstance(v, str) for v in values):
        return list(values)
    return None


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}", v, out)
    elif isinstance(value, list | tuple):
        items = list(value)
        arr = _array(items) if items and all(_is_scalar(v) for v in items) else None
        if arr is not None:
            out[prefix] = arr
        elif not items:
            out[prefix] = []  # an empty list: declared "not set" (ROS cannot type it)
        else:  # a list of sections or of lists: one entry per item, as --set indexes them
            for i, v in enumerate(items):
                _flatten(f"{prefix}[{i}]", v, out)
    else:
        out[prefix] = value  # a scalar, or None (declared "not set")


def scenario_parameters(cfg: ScenarioConfig) -> dict[str, Any]:
    """The effective scenario as ROS parameter values, by name: ``scenario.<section>.<key>``,
    the same key ``set`` takes (``scenario.trigger.s1`` for ``trigger.s1=...``,
    ``scenario.followers[0].kappa1`` for ``followers[0].kappa1=...``). A list of numbers,
    booleans or strings is one array parameter; ``None`` and ``[]`` stay ``None`` / ``[]``
    (declared "not set": ROS has no null and cannot type an empty list)."""
    out: dict[str, Any] = {}
    for key, value in config_to_dict(cfg).items():
        _flatten(f"{MIRROR_PREFIX}.{key}", value, out)
    return out


def params_document(cfg: ScenarioConfig, config: str | Path, overrides: list[str] | None = None,
                    bag: str | Path | None = None) -> dict[str, Any]:
    """The params file of the graph of ``cfg`` (already loaded from ``config`` with
    ``overrides``): one section per node of :func:`~auv_formation.ros.topics.graph`, named by
    its fully qualified name, with that node's start-up parameters. Paths are made absolute
    (a params file is read from wherever a node starts)."""
    common: dict[str, Any] = {"config": str(Path(config).resolve())}
    if overrides:
        common["set"] = list(overrides)
    doc: dict[str, Any] = {}
    for node in graph(cfg).nodes:
        # a copy per node: a shared list would be written as a YAML alias, which rcl's
        # params-file reader does not take
        params = {k: list(v) if isinstance(v, list) else v for k, v in common.items()}
        if node.follower is not None:
            params["follower"] = node.follower
        if node.role == "recorder" and bag is not None:
            params["bag"] = str(Path(bag).resolve())
        doc[node.fqn] = {"ros__parameters": params}
    return doc


def params_yaml(cfg: ScenarioConfig, config: str | Path, overrides: list[str] | None = None,
                bag: str | Path | None = None) -> str:
    """:func:`params_document` as YAML text, with a header saying where it came from."""
    head = ("# ROS 2 parameters of the auv-formation graph (auv-formation params): start each "
            "node with\n#   --ros-args --params-file THIS_FILE   (an observer or controller "
            "also with -r __ns:=/<follower>)\n# The scenario YAML named by `config` stays the "
            "source of truth; every node mirrors it read-only as scenario.<section>.<key>.\n")
    return head + yaml.safe_dump(params_document(cfg, config, overrides, bag), sort_keys=False,
                                 default_flow_style=False)
