"""The nodes' ROS parameters (docs/ros.md, "Parameters"): read at start-up, declared
read-only, and every change refused.

Start-up, one path for every way a node is started: the command-line flags ``--config``,
``--follower``, ``--bag`` become ``-p NAME:=VALUE`` parameter overrides after the user's own
``--ros-args`` (so a flag wins over a params file, as a later ``-p`` does in rcl);
:func:`read_startup` reads the node's parameters as rcl resolves them for the node's name
(params files, ``/**`` wildcards, ``-p``, ``-r __ns:=`` remaps) through a short-lived probe
node of that name, before the node itself exists, because the node classes need the
scenario to build their topics; :func:`load_startup` loads and validates the scenario they
name. The node is then created with the same values as ``parameter_overrides`` (composed
mode builds the same :class:`StartupParams` directly), and :func:`declare_node_parameters`
(called by :class:`~auv_formation.ros.base.GraphNode`) declares them read-only with the
effective scenario mirrored as ``scenario.<section>.<key>``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from auv_formation.config import ScenarioConfig, load_config
from auv_formation.config.parsing import NO_VALUE, ConfigError
from auv_formation.ros.params_file import (
    MIRROR_PREFIX,
    STARTUP_PARAMETERS,
    scenario_parameters,
    startup_names,
)

__all__ = ["REFUSAL", "StartupParams", "declare_node_parameters", "flag_overrides",
           "load_startup", "read_startup"]

#: why every parameter change is refused (the reason set_parameters returns)
REFUSAL = ("parameters are fixed for the run: the config file (parameters config and set) is "
           "the source of truth, and changing a value mid-run would break the lockstep's "
           "equality with the engine; stop the run, change the config, start again")
#: parameters rclpy itself declares on every node (not ours to refuse in a params file)
RCLPY_OWN = ("use_sim_time", "start_type_description_service")


@dataclass(frozen=True)
class StartupParams:
    """What a node starts from: the scenario YAML, its overrides, its follower or bag.
    ``source`` names where each came from, for error messages (``--config`` or ``config``)."""

    role: str
    config: str
    overrides: tuple[str, ...] = ()
    follower: str | None = None
    bag: str | None = None
    source: tuple[tuple[str, str], ...] = ()

    def key(self, name: str) -> str:
        """How an error names parameter ``name``: the flag it came from, or the parameter."""
        return dict(self.source).get(name, name)

    def as_overrides(self) -> list[Any]:
        """The values as rclpy ``Parameter`` objects (a node's ``parameter_overrides``)."""
        from rclpy.parameter import Parameter

        out = [Parameter("config", Parameter.Type.STRING, self.config)]
        if self.overrides:
            out.append(Parameter("set", Parameter.Type.STRING_ARRAY, list(self.overrides)))
        if self.follower is not None and "follower" in startup_names(self.role):
            out.append(Parameter("follower", Parameter.Type.STRING, self.follower))
        if self.bag is not None and "bag" in startup_names(self.role):
            out.append(Parameter("bag", Parameter.Type.STRING, self.bag))
        return out


def flag_overrides(config: str | None, follower: str | None, bag: str | None) -> list[str]:
    """The ``-p NAME:=VALUE`` arguments of the command-line flags given (values as JSON
    strings, so rcl's YAML reading keeps a path such as ``123`` or ``true`` a string)."""
    out: list[str] = []
    for name, value in (("config", config), ("follower", follower), ("bag", bag)):
        if value is not None:
            out += ["-p", f"{name}:={json.dumps(str(value))}"]
    return out


def _probe_name(role: str) -> str:
    return role  # every node of the graph is named after its role (topics.graph)


def _as_string(name: str, value: Any, key: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(key, value if value is not None else NO_VALUE,
                          f"must be a non-empty string ({STARTUP_PARAMETERS[name]})")
    return value


def _as_overrides(value: Any, key: str) -> tuple[str, ...]:
    if value is None:  # rcl reads `set: []` as not set
        return ()
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list | tuple) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise ConfigError(key, value, "must be a list of KEY=VALUE strings, e.g. "
                      "[\"trigger.s1=0.02\"]")


def read_startup(role: str, follower_flag: str | None, flags: dict[str, str],
                 context: Any = None) -> StartupParams:
    """The start-up parameters of a ``role`` node as rcl resolves them for its name (rclpy
    initialised with the process's ``--ros-args``). ``follower_flag``: the ``--follower``
    flag, which also gives the node's namespace; ``flags``: parameter -> the flag it was
    given as (for messages).

    Raises
    ------
    ConfigError
        a parameter of the wrong type, an unknown parameter name (a typo in a params file),
        a ``scenario.*`` override (a read-only mirror), a missing ``config`` or follower, or a
        follower that disagrees with the node's namespace.
    """
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    ns = f"/{follower_flag}" if follower_flag else None
    probe = Node(_probe_name(role), namespace=ns, context=context, enable_rosout=False,
                 start_parameter_services=False,
                 parameter_overrides=[Parameter("start_type_description_service",
                                                Parameter.Type.BOOL, False)])
    try:
        # rclpy's overrides for this node's name (argv -p, params files): read, not declared
        given = {k: p.value for k, p in getattr(probe, "_parameter_overrides", {}).items()}
        namespace = probe.get_namespace()
        fqn = probe.get_fully_qualified_name()
    finally:
        probe.destroy_node()
    known = startup_names(role)
    for name in given:
        if name.startswith(f"{MIRROR_PREFIX}."):
            raise ConfigError(name, given[name], f"is a read-only mirror of the config on {fqn};"
                              " change the config file or the set parameter instead")
        if name not in STARTUP_PARAMETERS and name not in RCLPY_OWN:
            raise ConfigError(name, given[name], f"is not a parameter of {fqn}: it takes "
                              + ", ".join(known))
    source = tuple(flags.items())
    keys = dict(source)
    follower = None
    if "follower" in known:
        key = keys.get("follower", "follower")
        if "follower" in given:
            follower = _as_string("follower", given["follower"], key)
        elif namespace != "/":
            follower = namespace.rsplit("/", 1)[1]  # -r __ns:=/auv1, launch's namespace=
        else:
            raise ConfigError("follower", NO_VALUE, f"required for {fqn}: --follower NAME, "
                              "-p follower:=NAME, or the namespace /NAME (-r __ns:=/NAME) "
                              "with the params file's section /NAME/" + role)
        if namespace not in ("/", f"/{follower}"):
            raise ConfigError(key, follower, f"disagrees with the node's namespace "
                              f"{namespace}: the graph names it /{follower}/{role}")
    config = _as_string("config", given.get("config"), keys.get("config", "config")) \
        if "config" in given else None
    if config is None:
        raise ConfigError("config", NO_VALUE, f"required for {fqn}: --config PATH, "
                          "-p config:=PATH or a params file (auv-formation params)")
    overrides = _as_overrides(given.get("set"), "set")
    bag = None
    if "bag" in known and "bag" in given:
        bag = _as_string("bag", given["bag"], keys.get("bag", "bag"))
    return StartupParams(role, config, overrides, follower, bag, source)


def load_startup(params: StartupParams, extra: list[str] | None = None) -> ScenarioConfig:
    """The validated scenario of ``params`` (``extra``: overrides of other flags, e.g.
    ``--clock``); a follower not in it is refused."""
    try:
        # the leader and recorder run no compiled code: the two rules that do (initial
        # state, thruster feasibility) are checked by the launcher and every computing node
        cfg = load_config(params.config, [*params.overrides, *(extra or [])],
                          kernels=params.role not in ("leader", "recorder"))
    except ConfigError as exc:
        if exc.key.startswith("--set "):  # a node has no --set flag: it is the parameter
            raise ConfigError("set " + exc.key[len("--set "):], NO_VALUE, exc.rule) from None
        raise
    if params.follower is not None and "follower" in startup_names(params.role):
        names = [f.name for f in cfg.followers]
        if params.follower not in names:
            raise ConfigError(params.key("follower"), params.follower,
                              f"must be one of {names}")
    return cfg


def _mirror_entry(name: str, value: Any, description: str) -> tuple[str, Any, Any]:
    """``(name, value, descriptor)`` of one mirrored scenario value, for
    ``Node.declare_parameters``."""
    from rcl_interfaces.msg import ParameterDescriptor

    if value is None or (isinstance(value, list) and not value):
        # ROS has no null and cannot type an empty list: "not set", saying which it was
        what = "null" if value is None else "[]"
        return name, None, ParameterDescriptor(read_only=True, dynamic_typing=True,
                                               description=f"{description} (value: {what})")
    return name, value, ParameterDescriptor(read_only=True, description=description)


def declare_node_parameters(node: Any, role: str, cfg: ScenarioConfig) -> None:
    """Declare ``node``'s start-up parameters (values from its overrides: the command line,
    a params file, or ``parameter_overrides``) and the mirror of ``cfg``, all read-only, and
    refuse every later change (:data:`REFUSAL`)."""
    from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
    from rclpy.parameter import Parameter

    types = {"config": Parameter.Type.STRING, "set": Parameter.Type.STRING_ARRAY,
             "follower": Parameter.Type.STRING, "bag": Parameter.Type.STRING}
    for name in startup_names(role):
        desc = ParameterDescriptor(read_only=True, dynamic_typing=name == "set",
                                   description=STARTUP_PARAMETERS[name])
        if name == "set":  # rcl reads an empty list as not set: declared as it comes
            node.declare_parameter(name, None, desc)
        else:
            node.declare_parameter(name, types[name], desc)
    mirror = [_mirror_entry(name, value, "the effective scenario (read-only mirror)")
              for name, value in scenario_parameters(cfg).items()]
    node.declare_parameters("", mirror, ignore_override=True)  # one parameter event

    def refuse(_params: list[Any]) -> SetParametersResult:
        return SetParametersResult(successful=False, reason=REFUSAL)

    node.add_on_set_parameters_callback(refuse)
