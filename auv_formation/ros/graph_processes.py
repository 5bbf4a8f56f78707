"""The node processes of a graph, as ``ros2 launch auv_formation formation.launch.py`` starts
them: one :class:`NodeProcess` (executable, arguments) per node of
``auv-formation launch`` (processes mode), with the same checks before anything starts.

No rclpy, launch or launch_ros import: the launch file (``launch/formation.launch.py``) turns
each entry into a ``launch_ros.actions.Node``; tests compare the entries with the commands
``auv_formation.ros.launch`` runs.
"""

from __future__ import annotations

import os
import uuid
from dataclasses import dataclass
from pathlib import Path

from auv_formation.config import ScenarioConfig, load_config
from auv_formation.config.parsing import ConfigError
from auv_formation.ros.topics import RUN_ID_ENV, graph

__all__ = ["EXECUTORS", "PACKAGE", "NodeProcess", "executable", "graph_processes",
           "params_file_processes", "warm_kernel_cache"]

#: the ROS 2 package name (package.xml), under which ``ros2 run`` finds the executables
PACKAGE = "auv_formation"
EXECUTORS = ("events", "single")


@dataclass(frozen=True)
class NodeProcess:
    """One node process: ``label`` as ``auv-formation launch`` names it (``plant``,
    ``observer:auv1``, ...), the executable in ``lib/auv_formation/`` and its arguments;
    started from a params file: that file and the node's namespace (a follower's node:
    ``/auv1``; launch passes them as ``--params-file`` and ``-r __ns:=``)."""

    label: str
    executable: str
    arguments: tuple[str, ...]
    namespace: str | None = None
    params_file: str | None = None


def executable(role: str) -> str:
    """The console script of a node role (``pyproject.toml`` ``[project.scripts]``)."""
    return f"auv-{role}"


def graph_processes(config: str | Path, bag: str | None, executor: str = "events",
                    ) -> tuple[str, list[NodeProcess]]:
    """Check the launch arguments as ``auv-formation launch`` checks its flags, then return
    the run id shared by the graph's nodes (``AUV_FORMATION_RUN_ID``: the caller's, or a new
    one) and the node processes of the whole graph of ``config``.

    Raises
    ------
    ConfigError
        a bad config, an executor not in :data:`EXECUTORS`, no ``bag`` or one that exists.
    """
    from auv_formation.ros.launch import _select  # the node list of `auv-formation launch`

    cfg = load_config(config)
    if executor not in EXECUTORS:
        raise ConfigError("executor", executor, f"must be one of {list(EXECUTORS)}")
    if not bag:
        raise ConfigError("bag", bag, "a bag directory is required (the recorder runs)")
    if Path(bag).exists():
        raise ConfigError("bag", bag, "already exists; choose a new directory")
    graph(cfg)  # validates the graph can be built
    config = str(Path(config).resolve())
    procs = []
    for role, follower in _select(cfg, None):
        args = ["--config", config, "--executor", executor]
        if follower is not None:
            args += ["--follower", follower]
        if role == "recorder":
            args += ["--bag", str(Path(bag).resolve())]
        label = role if follower is None else f"{role}:{follower}"
        procs.append(NodeProcess(label, executable(role), tuple(args)))
    run_id = os.environ.get(RUN_ID_ENV) or uuid.uuid4().hex[:16]
    return run_id, procs


def params_file_processes(params_file: str | Path, executor: str = "events",
                          ) -> tuple[str, list[NodeProcess]]:
    """As :func:`graph_processes`, for nodes started from a params file (``auv-formation
    params``): the file is checked as the nodes will read it (its ``config`` and ``set``
    load, it has a section for every node of the graph, the recorder's ``bag`` is new), and
    each node gets only the file, its namespace and the executor.

    Raises
    ------
    ConfigError
        an unreadable file, a bad config or override, a node without its section or with
        another ``config`` or ``set`` than the plant's, no ``bag`` or one that exists, an
        executor not in :data:`EXECUTORS`.
    """
    from auv_formation.config.parsing import read_yaml_file
    from auv_formation.ros.launch import _select

    if executor not in EXECUTORS:
        raise ConfigError("executor", executor, f"must be one of {list(EXECUTORS)}")
    path = Path(params_file).resolve()
    doc = read_yaml_file(path)

    def section(fqn: str) -> dict:
        entry = doc.get(fqn) if isinstance(doc, dict) else None
        params = entry.get("ros__parameters") if isinstance(entry, dict) else None
        if not isinstance(params, dict):
            raise ConfigError("params_file", str(params_file), f"has no section {fqn} with "
                              "ros__parameters (write it with auv-formation params)")
        return params

    plant = section("/plant")
    if not isinstance(plant.get("config"), str):
        raise ConfigError("params_file", str(params_file), "/plant names no config")
    sets = plant.get("set") or []
    cfg = load_config(plant["config"], [sets] if isinstance(sets, str) else list(sets))
    g = graph(cfg)
    for node in g.nodes:  # one scenario for the whole graph
        params = section(node.fqn)
        for key in ("config", "set"):
            if params.get(key) != plant.get(key):
                raise ConfigError("params_file", str(params_file), f"{node.fqn} has {key} = "
                                  f"{params.get(key)!r}, /plant {plant.get(key)!r}: every node "
                                  "of a graph runs the same scenario")
    bag = section("/recorder").get("bag")
    if not bag:
        raise ConfigError("bag", bag, "the params file's /recorder names no bag (auv-formation "
                          "params --bag DIR)")
    if Path(bag).exists():
        raise ConfigError("bag", bag, "already exists; choose a new directory")
    procs = []
    for role, follower in _select(cfg, None):
        label = role if follower is None else f"{role}:{follower}"
        procs.append(NodeProcess(label, executable(role), ("--executor", executor),
                                 follower, str(path)))
    run_id = os.environ.get(RUN_ID_ENV) or uuid.uuid4().hex[:16]
    return run_id, procs


def warm_kernel_cache(cfg: ScenarioConfig | None = None) -> None:
    """Compile (once, on both cores, with a progress bar when the cache is cold) the kernels
    the nodes call before any node starts, as ``auv-formation launch`` does: the nodes then
    load them from the cache instead of each compiling them at its first step. Those of the
    configuration ``cfg``; without one, those of every kind of run."""
    from auv_formation.compile import ensure_compiled, flavoured

    ensure_compiled(*flavoured(("plant", "follower"), [] if cfg is None else [cfg],
                               every=cfg is None))
