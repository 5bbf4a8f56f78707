"""The nodes' ROS parameters (auv_formation/ros/node_params.py, ros/params_file.py,
``auv-formation params``; docs/ros.md, "Parameters").

- the generator: the params file parses back (YAML, and by rcl for every node's name) with
  one section per node of ``topics.graph``; the mirror ``scenario.*`` holds the same keys and
  values as the config (applied back as ``set`` overrides, it gives the same config);
- real node processes started with only ``--ros-args --params-file FILE`` (followers' nodes
  with their namespace, ``-r __ns:=/auvN``, as launch's ``namespace=`` gives it) run the
  lockstep graph and give the engine's numbers;
- a bad value in the params file is one line naming the key, exit status 2, no traceback;
- a foreign node calls ``/auv1/controller/get_parameters`` and ``set_parameters`` (what
  ``ros2 param get/set`` call) during a run: it sees the values, and every change refused.
"""

from __future__ import annotations

import json
import subprocess
import threading
import uuid
from pathlib import Path

import pytest
import yaml

from auv_formation.cli import main
from auv_formation.config import load_config
from auv_formation.config.dump import config_to_yaml
from auv_formation.ros.node_params import REFUSAL
from auv_formation.ros.params_file import params_yaml, scenario_parameters
from auv_formation.ros.topics import RUN_ID_ENV, graph
from tests.conftest import PAPER, ROOT
from tests.test_launch_file import _describe
from tests.test_launch_file import prefix as launch_prefix  # noqa: F401 (a fixture)
from tests.test_launch_file import standins as launch_standins  # noqa: F401 (a fixture)

STEPS = 300
SHORT = [f"simulation.duration={STEPS * 0.01}", "ros.step_timeout=10",
         "ros.discovery_timeout=60"]


def _doc(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


# ---------------------------------------------------------------- the generator (no ROS)


def test_the_params_file_has_one_section_per_graph_node_with_its_parameters(
        tmp_path: Path) -> None:
    out, bag = tmp_path / "new" / "dir" / "p.yaml", tmp_path / "runs" / "b1"
    sets = ["trigger.s1=0.02", "trigger.ell=[0.01, 0.02, 0.05, 0.03, 0.1]"]
    argv = ["params", str(PAPER), "--bag", str(bag), "--out", str(out)]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 0
    text = out.read_text()
    assert "&" not in text and "*" not in text, "YAML aliases: rcl's reader does not take them"
    doc = _doc(out)
    cfg = load_config(PAPER, sets)
    nodes = {n.fqn: n for n in graph(cfg).nodes}
    assert list(doc) == list(nodes)
    for fqn, section in doc.items():
        assert list(section) == ["ros__parameters"]
        params = section["ros__parameters"]
        node = nodes[fqn]
        want = {"config": str(PAPER.resolve()), "set": sets}
        if node.follower is not None:
            want["follower"] = node.follower
        if node.role == "recorder":
            want["bag"] = str(bag.resolve())
        assert params == want, fqn
    # no overrides: no `set` (rcl reads [] as not set)
    assert main(["params", str(PAPER), "--out", str(out)]) == 0
    assert all(set(s["ros__parameters"]) <= {"config", "follower"} for s in _doc(out).values())


def test_the_params_file_is_read_by_rcl_for_every_node_name(tmp_path: Path) -> None:
    """What each node receives from ``--params-file``, read back by rclpy (a node of each
    name in a context initialised with the file), equals the generated sections."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    cfg = load_config(PAPER, ["trigger.s1=0.02"])
    path = tmp_path / "p.yaml"
    path.write_text(params_yaml(cfg, PAPER, ["trigger.s1=0.02"], tmp_path / "bag"))
    ctx = Context()
    rclpy.init(args=["x", "--ros-args", "--params-file", str(path)], context=ctx)
    try:
        for node_spec in graph(cfg).nodes:
            n = Node(node_spec.name, namespace=node_spec.namespace, context=ctx,
                     automatically_declare_parameters_from_overrides=True,
                     start_parameter_services=False)
            got = {k: n.get_parameter(k).value for k in ("config", "set", "follower", "bag")
                   if n.has_parameter(k)}
            n.destroy_node()
            assert got == _doc(path)[node_spec.fqn]["ros__parameters"], node_spec.fqn
    finally:
        ctx.try_shutdown()


@pytest.mark.parametrize("config", ["paper.yaml", "thrusters.yaml"])
def test_the_mirror_holds_every_config_value_under_its_set_key(config: str) -> None:
    """Each ``scenario.<key>`` applied back as ``set <key>=<value>`` gives the same config:
    the mirror's names are the keys ``set`` takes and its values are the config's."""
    path = ROOT / "config" / config
    cfg = load_config(path)
    mirror = scenario_parameters(cfg)
    assert {"scenario.trigger.s1", "scenario.followers[0].kappa1", "scenario.name"} <= set(mirror)
    assert mirror["scenario.followers[1].name"] == cfg.followers[1].name
    assert mirror["scenario.trigger.ell"] == list(cfg.trigger.ell)
    overrides = [f"{k.removeprefix('scenario.')}={yaml.safe_dump(v, default_flow_style=True)}"
                 .strip().removesuffix("...").strip() for k, v in mirror.items()]
    assert config_to_yaml(load_config(path, overrides)) == config_to_yaml(cfg)
    # and a changed value shows: the mirror is the effective config, not the file
    changed = scenario_parameters(load_config(path, ["trigger.s1=0.03"]))
    assert changed["scenario.trigger.s1"] == 0.03
    assert {k for k in mirror if mirror[k] != changed[k]} == {"scenario.trigger.s1"}


def test_params_cli_bad_input_is_one_line(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    cases = [
        (["params", str(PAPER), "--set", "trigger.s1=-1", "--out", str(tmp_path / "a.yaml")],
         "trigger.s1"),
        (["params", str(PAPER), "--out", str(PAPER)], "--out"),
        (["params", str(PAPER), "--bag", str(tmp_path / "b"), "--out",
          str(tmp_path / "b" / "p.yaml")], "--out"),
        (["params", str(PAPER), "--bag", str(tmp_path), "--out", str(tmp_path / "c.yaml")],
         "--bag"),
        (["params", str(PAPER)], "--out"),
    ]
    for argv, key in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("config error: ") and key in err[0], err
    assert not any(tmp_path.glob("*.yaml"))


# ---------------------------------------------------------------- real nodes over DDS

ros = [pytest.mark.ros, pytest.mark.timeout(420)]


def _node_cmd(role: str, ros_args: list[str]) -> list[str]:
    from auv_formation.ros.launch import _script

    return [*_script(role), "--ros-args", *ros_args]


def _start_graph(cfg, params: Path) -> dict[str, subprocess.Popen[bytes]]:
    """Every node of ``cfg``'s graph as its own process, started with only the params file
    (and, for a follower's node, its namespace)."""
    procs = {}
    for node in graph(cfg).nodes:
        extra = ["-r", f"__ns:={node.namespace}"] if node.follower else []
        procs[node.fqn] = subprocess.Popen(
            _node_cmd(node.role, ["--params-file", str(params), *extra]),
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    return procs


def _wait_all(procs: dict[str, subprocess.Popen[bytes]], timeout: float = 300.0
              ) -> dict[str, tuple[int, str]]:
    out = {}
    try:
        for fqn, p in procs.items():
            _, err = p.communicate(timeout=timeout)
            out[fqn] = (p.returncode, err.decode(errors="replace"))
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    return out


@pytest.mark.ros
@pytest.mark.timeout(420)
def test_nodes_started_with_only_a_params_file_give_the_engines_numbers(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from auv_formation.compile import ensure_compiled
    from tests.oracles import assert_same_as_engine
    from tests.ros.helpers import isolated_ros_env

    ensure_compiled("plant", "follower")
    bag = tmp_path / "bag"
    params = tmp_path / "params.yaml"
    assert main(["params", str(PAPER), *[a for s in SHORT for a in ("--set", s)],
                 "--bag", str(bag), "--out", str(params)]) == 0
    cfg = load_config(PAPER, SHORT)
    monkeypatch.setenv(RUN_ID_ENV, uuid.uuid4().hex[:16])
    with isolated_ros_env():
        results = _wait_all(_start_graph(cfg, params))
    assert {k: rc for k, (rc, _) in results.items()} == dict.fromkeys(results, 0), results
    assert_same_as_engine(bag, cfg, STEPS)


@pytest.mark.ros
@pytest.mark.timeout(120)
@pytest.mark.parametrize("role", ["controller", "plant"])
def test_a_bad_value_in_the_params_file_is_one_line_and_exit_2(tmp_path: Path,
                                                                role: str) -> None:
    params = tmp_path / "params.yaml"
    assert main(["params", str(PAPER), "--bag", str(tmp_path / "bag"),
                 "--out", str(params)]) == 0
    doc = _doc(params)
    for section in doc.values():
        section["ros__parameters"]["set"] = ["trigger.s1=-1"]
    params.write_text(yaml.safe_dump(doc))
    from tests.ros.helpers import isolated_ros_env

    extra = ["-r", "__ns:=/auv1"] if role == "controller" else []
    with isolated_ros_env():
        p = subprocess.run(_node_cmd(role, ["--params-file", str(params), *extra]),
                           capture_output=True, timeout=100)
    err = p.stderr.decode().strip().splitlines()
    assert p.returncode == 2, err
    assert len(err) == 1 and "Traceback" not in err[0], err
    assert err[0].startswith("config error: trigger.s1 = -1") and "must be > 0" in err[0], err


@pytest.mark.ros
@pytest.mark.timeout(120)
def test_params_file_problems_are_one_line_naming_the_parameter(tmp_path: Path) -> None:
    """A typo'd name, a mirror value set by hand, a follower that disagrees with the
    namespace, a missing follower: each one line naming it, exit status 2."""
    from tests.ros.helpers import isolated_ros_env

    params = tmp_path / "params.yaml"
    assert main(["params", str(PAPER), "--out", str(params)]) == 0
    cases = [
        ("leader", ["-p", "folower:=auv1"], "folower = 'auv1': is not a parameter of /leader"),
        ("leader", ["-p", "scenario.trigger.s1:=2.0"], "scenario.trigger.s1 = 2.0: is a "
         "read-only mirror"),
        ("controller", ["-r", "__ns:=/auv2", "-p", "follower:=auv1"],
         "follower = 'auv1': disagrees with the node's namespace /auv2"),
        ("controller", [], "follower: required for /controller"),
        ("plant", ["-p", "set:=bogus"], "set bogus: an override must look like key=value"),
        ("plant", ["-p", "set:=[1, 2]"], "set = [1, 2]: must be a list of KEY=VALUE strings"),
        ("observer", ["-r", "__ns:=/auv9"], "config: required for /auv9/observer"),
        ("observer", ["-r", "__ns:=/auv9", "-p", f"config:={PAPER}"],
         "follower = 'auv9': must be one of"),
    ]
    with isolated_ros_env():
        for role, extra, want in cases:
            p = subprocess.run(_node_cmd(role, ["--params-file", str(params), *extra]),
                               capture_output=True, timeout=100)
            err = p.stderr.decode().strip().splitlines()
            assert p.returncode == 2 and len(err) == 1, (role, extra, err)
            assert err[0] == f"config error: {want}" or err[0].startswith(
                f"config error: {want}"), (role, extra, err)


class ParamClient:
    """``ros2 param get/set`` of a foreign node: the parameter services of a graph node."""

    def __init__(self, fqn: str) -> None:
        from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

        from tests.ros.helpers import ForeignNode

        self.foreign = ForeignNode("param_client")
        node = self.foreign.node
        self.get = node.create_client(GetParameters, f"{fqn}/get_parameters")
        self.set = node.create_client(SetParameters, f"{fqn}/set_parameters")
        self.list = node.create_client(ListParameters, f"{fqn}/list_parameters")
        self.foreign.start()

    def call(self, client, request, timeout: float = 60.0):
        assert client.wait_for_service(timeout_sec=timeout), f"{client.srv_name}: no service"
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        assert done.wait(timeout), f"{client.srv_name}: no answer within {timeout:g} s"
        return future.result()

    def close(self) -> None:
        self.foreign.close()


@pytest.mark.ros
@pytest.mark.timeout(420)
def test_parameter_services_show_the_values_and_refuse_every_change(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The run is held at a tick (the leader's tick goes through a gate of the test) until the
    calls are done: a short run can no longer end before the client found the services."""
    import time

    from rcl_interfaces.msg import Parameter as ParamMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

    from auv_formation.ros.launch import _script, launch
    from auv_formation.ros.topics import TICK
    from tests.conftest import paper_config
    from tests.ros.helpers import isolated_ros_env
    from tests.ros.test_diagnostics_lockstep import GATE_TICK, HOLDS, TickGate

    cfg = paper_config(*SHORT, "trigger.s1=0.02", "ros.step_timeout=120")
    bag = tmp_path / "bag"
    cfg_file = tmp_path / "config.yaml"
    cfg_file.write_text(config_to_yaml(cfg))
    monkeypatch.setenv(RUN_ID_ENV, uuid.uuid4().hex[:16])  # one run: leader here, rest there
    only = ["plant", *[f"follower:{f.name}" for f in cfg.followers], "recorder"]
    done = threading.Event()
    out: dict[str, object] = {}
    with isolated_ros_env():
        gate = TickGate(cfg.simulation.dt_ns, lambda k: [] if done.is_set() else ["calls"])
        client = ParamClient("/auv1/controller")
        leader = subprocess.Popen([*_script("leader"), "--config", str(cfg_file), "--ros-args",
                                   "-r", f"{TICK}:={GATE_TICK}"], stderr=subprocess.PIPE,
                                  stdout=subprocess.DEVNULL, start_new_session=True)
        try:
            t = threading.Thread(target=lambda: out.update(r=launch(cfg, str(bag), only=only,
                                                                    quiet=True)), daemon=True)
            t.start()
            deadline = time.monotonic() + 240  # the run is under way and held: the node exists
            while HOLDS[0] not in gate.held_since and time.monotonic() < deadline and \
                    t.is_alive():
                time.sleep(0.05)
            assert HOLDS[0] in gate.held_since, "the run did not reach the held tick in 240 s"
            names = ["config", "set", "follower", "scenario.trigger.s1",
                     "scenario.followers[0].kappa1", "scenario.trigger.ell"]
            got = client.call(client.get, GetParameters.Request(names=names)).values
            listed = client.call(client.list, ListParameters.Request()).result.names
            req = SetParameters.Request(parameters=[
                ParamMsg(name="scenario.trigger.s1", value=ParameterValue(
                    type=ParameterType.PARAMETER_DOUBLE, double_value=5.0)),
                ParamMsg(name="use_sim_time", value=ParameterValue(
                    type=ParameterType.PARAMETER_BOOL, bool_value=True))])
            refused = client.call(client.set, req).results
            again = client.call(client.get, GetParameters.Request(
                names=["scenario.trigger.s1"])).values
            done.set()
            t.join(300)
            leader.communicate(timeout=60)
        finally:
            done.set()
            if leader.poll() is None:
                leader.kill()
                leader.wait()
            client.close()
            gate.close()
    assert gate.timed_out == {}, "a hold timed out before the calls were done"
    assert not t.is_alive(), "the run did not end"
    assert out["r"].code == 0, out["r"]
    config, sets, follower, s1, kappa1, ell = got
    assert config.type == ParameterType.PARAMETER_STRING and config.string_value.endswith(
        "config.yaml")  # the launcher's copy of the effective config
    assert sets.type == ParameterType.PARAMETER_NOT_SET  # no overrides: the config is whole
    assert follower.string_value == "auv1"
    assert s1.type == ParameterType.PARAMETER_DOUBLE and s1.double_value == 0.02
    assert kappa1.double_value == cfg.followers[0].kappa1
    assert list(ell.double_array_value) == list(cfg.trigger.ell)
    assert set(scenario_parameters(cfg)) <= set(listed)
    assert [r.successful for r in refused] == [False, False]
    assert "read-only" in refused[0].reason and refused[1].reason == REFUSAL
    assert again[0].double_value == 0.02  # unchanged


# ---------------------------------------------------------------- the launch file

def _launch(request: pytest.FixtureRequest, tmp: Path, **given: str
            ) -> subprocess.CompletedProcess[str]:
    """The launch file evaluated with tests/test_launch_file.py's stand-ins and prefix."""
    return _describe(request.getfixturevalue("launch_standins"),
                     request.getfixturevalue("launch_prefix"), tmp, **given)


def test_the_launch_file_gives_every_node_the_params_file_and_its_namespace(
        request: pytest.FixtureRequest, tmp_path: Path) -> None:
    """``ros2 launch auv_formation formation.launch.py params_file:=FILE`` (evaluated with
    the stand-ins of tests/test_launch_file.py): the graph's nodes, each with
    ``parameters=[FILE]``, a follower's node in its namespace, only the executor as
    argument."""
    from auv_formation.ros.graph_processes import graph_processes

    params, bag = tmp_path / "params.yaml", tmp_path / "bag"
    assert main(["params", str(PAPER), "--bag", str(bag), "--out", str(params)]) == 0
    done = _launch(request, tmp_path, params_file=str(params))
    assert done.returncode == 0, done.stderr
    nodes = json.loads(done.stdout.splitlines()[-1])["nodes"]
    _, by_flags = graph_processes(PAPER, str(bag))
    specs = graph(load_config(PAPER)).nodes
    assert [n["executable"] for n in nodes] == [p.executable for p in by_flags]
    assert [n["namespace"] for n in nodes] == [s.follower for s in specs]
    assert all(n["parameters"] == [str(params.resolve())] for n in nodes)
    assert all(n["arguments"] == ["--executor", "events"] for n in nodes)
    assert len({n["additional_env"][RUN_ID_ENV] for n in nodes}) == 1


def test_the_launch_file_refuses_a_params_file_it_cannot_run_in_one_line(
        request: pytest.FixtureRequest, tmp_path: Path) -> None:
    params = tmp_path / "params.yaml"
    assert main(["params", str(PAPER), "--out", str(params)]) == 0  # no --bag
    done = _launch(request, tmp_path, params_file=str(params))
    assert done.returncode != 0
    assert done.stderr.strip().splitlines()[-1].startswith(
        "auv_formation.config.parsing.ConfigError: bag = None: the params file's /recorder "
        "names no bag"), done.stderr
    doc = _doc(params)
    doc["/auv1/observer"]["ros__parameters"]["set"] = ["trigger.s1=0.02"]
    params.write_text(yaml.safe_dump(doc))
    done = _launch(request, tmp_path, params_file=str(params))
    assert "/auv1/observer has set = ['trigger.s1=0.02'], /plant None: every node" in \
        done.stderr.strip().splitlines()[-1], done.stderr
    del doc["/auv1/observer"]["ros__parameters"]["set"], doc["/auv2/controller"]
    params.write_text(yaml.safe_dump(doc))
    done = _launch(request, tmp_path, params_file=str(params))
    assert "has no section /auv2/controller" in done.stderr.strip().splitlines()[-1]
