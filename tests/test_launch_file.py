"""``launch/formation.launch.py`` describes the graph ``auv-formation launch`` starts.

``launch`` and ``launch_ros`` have no wheels, so the file cannot be run by ``ros2 launch``
here. What these tests do instead, and what that shows:

- they import the file as ``ros2 launch`` does (a module from its path, then
  ``generate_launch_description()``), with minimal stand-ins for ``launch`` and ``launch_ros``
  written below: classes that record their arguments, with the constructor signatures of
  the Jazzy sources (ros2/launch, ``launch/launch/actions/execute_process.py``,
  ``execute_local.py``, ``declare_launch_argument.py``, ``opaque_function.py``,
  ``substitutions/launch_configuration.py``; ros2/launch_ros,
  ``launch_ros/launch_ros/actions/node.py``), so a keyword those do not take fails here too;
  ``ament_index_python`` is the real one, over a prefix laid out as colcon installs it;
- they evaluate the description as launch would (launch arguments: given, else defaults, in
  order; ``OpaqueFunction`` called with the context) and compare the ``Node`` actions with the
  commands the project's own launcher runs (captured from its real child processes).

So they show: the file asks for exactly the node processes, executables (by package, as
``ros2 run`` finds them) and arguments of ``auv-formation launch``, with one run id, its
launch arguments and their defaults. They do not show that the real launch_ros accepts and
runs them: that was run by hand (README, "Use it as a ROS 2 package"), not here.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

from auv_formation.config import load_config
from auv_formation.config.dump import config_to_yaml
from auv_formation.ros.graph_processes import PACKAGE, graph_processes
from auv_formation.ros.topics import RUN_ID_ENV
from tests.conftest import PAPER
from tests.ros.helpers import isolated_ros_env

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / "launch" / "formation.launch.py"
SCRIPTS = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"])

STANDINS = {
    "launch/__init__.py": '''
        """Stand-in for ROS 2 launch (Jazzy): records what the launch file builds."""
        class LaunchContext:
            def __init__(self):
                self.launch_configurations = {}

        class LaunchDescription:
            def __init__(self, initial_entities=None, *, deprecated_reason=None):
                self.entities = list(initial_entities or [])
        ''',
    "launch/actions.py": '''
        class DeclareLaunchArgument:
            def __init__(self, name, *, default_value=None, description=None, choices=None):
                self.name, self.default_value, self.choices = name, default_value, choices

        class OpaqueFunction:
            def __init__(self, *, function, args=None, kwargs=None):
                self.function, self.args, self.kwargs = function, args or [], kwargs or {}
        ''',
    "launch/substitutions.py": '''
        class LaunchConfiguration:
            def __init__(self, variable_name, *, default=None):
                self.variable_name, self.default = variable_name, default

            def perform(self, context):
                if self.variable_name in context.launch_configurations:
                    return context.launch_configurations[self.variable_name]
                if self.default is None:
                    raise LookupError(f"launch configuration {self.variable_name!r} not set")
                return self.default
        ''',
    "launch_ros/__init__.py": "",
    "launch_ros/actions.py": '''
        # keywords Node passes on to ExecuteProcess / ExecuteLocal / Action (Jazzy)
        PASSED_ON = {"prefix", "cwd", "env", "additional_env", "shell", "sigterm_timeout",
                     "sigkill_timeout", "emulate_tty", "output", "output_format",
                     "cached_output", "log_cmd", "on_exit", "respawn", "respawn_delay",
                     "respawn_max_retries", "condition"}

        class Node:
            def __init__(self, *, executable, package=None, name=None, namespace=None,
                         exec_name=None, parameters=None, remappings=None, ros_arguments=None,
                         arguments=None, **kwargs):
                unknown = set(kwargs) - PASSED_ON
                if unknown:
                    raise TypeError(f"Node() got unexpected keyword arguments {unknown}")
                self.recorded = dict(executable=executable, package=package, name=name,
                                     namespace=namespace, parameters=parameters,
                                     remappings=remappings, ros_arguments=ros_arguments,
                                     arguments=arguments, **kwargs)
        ''',
}

#: ``ros2 launch``'s part: load the file as a module, evaluate its description
DRIVER = '''
import importlib.util, json, sys
from launch import LaunchContext
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch_ros.actions import Node

path, given = sys.argv[1], json.loads(sys.argv[2])
spec = importlib.util.spec_from_file_location("formation_launch", path)
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
description = module.generate_launch_description()
context = LaunchContext()
context.launch_configurations.update(given)
declared, nodes, pending = {}, [], list(description.entities)
while pending:
    e = pending.pop(0)
    if isinstance(e, DeclareLaunchArgument):
        declared[e.name] = {"default": e.default_value, "choices": e.choices}
        context.launch_configurations.setdefault(e.name, e.default_value)
    elif isinstance(e, OpaqueFunction):
        pending[:0] = list(e.function(context, *e.args, **e.kwargs) or [])
    elif isinstance(e, Node):
        nodes.append(e.recorded)
    else:
        raise TypeError(f"unexpected entity {e!r}")
print(json.dumps({"declared": declared, "nodes": nodes}))
'''


@pytest.fixture(scope="module")
def standins(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("launch-standins")
    for rel, text in STANDINS.items():
        (d / rel).parent.mkdir(parents=True, exist_ok=True)
        (d / rel).write_text(textwrap.dedent(text))
    (d / "driver.py").write_text(DRIVER)
    return d


@pytest.fixture(scope="module")
def prefix(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An install prefix laid out as colcon installs the package (tests/test_ros_package.py
    checks that layout against a real colcon build): marker and configs."""
    p = tmp_path_factory.mktemp("prefix")
    (p / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (p / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).touch()
    shutil.copytree(ROOT / "config", p / "share" / PACKAGE / "config")
    return p


def _describe(standins: Path, prefix: Path, tmp: Path, **given: str
              ) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(standins), "AMENT_PREFIX_PATH": str(prefix)}
    env.pop(RUN_ID_ENV, None)
    return subprocess.run([sys.executable, str(standins / "driver.py"), str(LAUNCH_FILE),
                           json.dumps(given)], env=env, cwd=tmp, capture_output=True,
                          text=True, timeout=600)


def test_the_launch_file_declares_its_arguments_with_the_installed_paper_config(
        standins: Path, prefix: Path, tmp_path: Path) -> None:
    done = _describe(standins, prefix, tmp_path, bag=str(tmp_path / "bag"))
    assert done.returncode == 0, done.stderr
    declared = json.loads(done.stdout.splitlines()[-1])["declared"]
    assert set(declared) == {"config", "bag", "executor", "params_file"}
    assert declared["config"]["default"] == str(prefix / "share" / PACKAGE / "config" /
                                                "paper.yaml")
    assert declared["executor"] == {"default": "events", "choices": ["events", "single"]}


@pytest.mark.parametrize("config", ["paper.yaml", "survey.yaml"])
def test_the_launch_file_starts_every_node_of_the_graph_from_the_package(
        config: str, standins: Path, prefix: Path, tmp_path: Path) -> None:
    path = ROOT / "config" / config
    bag = tmp_path / "bag"
    done = _describe(standins, prefix, tmp_path, config=str(path), bag=str(bag),
                     executor="single")
    assert done.returncode == 0, done.stderr
    nodes = json.loads(done.stdout.splitlines()[-1])["nodes"]
    _, expected = graph_processes(path, str(bag), "single")
    assert [(n["executable"], n["arguments"]) for n in nodes] == [
        (p.executable, list(p.arguments)) for p in expected]
    followers = [f.name for f in load_config(path).followers]
    assert len(nodes) == 3 + 2 * len(followers)
    assert {n["package"] for n in nodes} == {PACKAGE}
    assert {n["executable"] for n in nodes} <= SCRIPTS
    assert all(n["name"] is None and n["namespace"] is None for n in nodes)  # own names
    run_ids = {n["additional_env"][RUN_ID_ENV] for n in nodes}
    assert len(run_ids) == 1 and run_ids != {""}


def test_the_launch_file_refuses_a_missing_or_existing_bag_in_one_line(
        standins: Path, prefix: Path, tmp_path: Path) -> None:
    done = _describe(standins, prefix, tmp_path)
    assert done.returncode != 0 and done.stderr.strip().splitlines()[-1].startswith(
        "auv_formation.config.parsing.ConfigError: bag = ''"), done.stderr
    (tmp_path / "old").mkdir()
    done = _describe(standins, prefix, tmp_path, bag=str(tmp_path / "old"))
    assert "already exists" in done.stderr.strip().splitlines()[-1], done.stderr


@pytest.mark.ros
def test_the_node_processes_are_the_ones_auv_formation_launch_runs(tmp_path: Path) -> None:
    """The project's launcher starts its real child processes; their command lines are read
    and the children killed at once (before they join any graph). Each is
    ``<bin>/auv-<role>`` and :func:`graph_processes`'s arguments, with the launcher's copy of
    the config (a file of the same content) for the config path."""
    from auv_formation.ros.launch import launch

    cfg = load_config(PAPER)
    bag = tmp_path / "bag"
    seen: dict[str, list[str]] = {}

    def capture(procs: dict[str, subprocess.Popen[bytes]]) -> None:
        for label, p in procs.items():
            seen[label] = [str(a) for a in p.args]
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    with isolated_ros_env():
        result = launch(cfg, str(bag), quiet=True, on_started=capture)
    assert result.code != 0  # its nodes were killed
    _, expected = graph_processes(PAPER, str(bag), "events")
    assert list(seen) == [p.label for p in expected]
    for p in expected:
        cmd = seen[p.label]
        assert Path(cmd[0]).name == p.executable
        args = cmd[1:]
        i = args.index("--config")
        assert config_to_yaml(load_config(args[i + 1])) == config_to_yaml(cfg)
        args[i + 1] = str(PAPER.resolve())
        if "--bag" in args:
            j = args.index("--bag")
            args[j + 1] = str(Path(args[j + 1]).resolve())
        assert tuple(args) == p.arguments, p.label
