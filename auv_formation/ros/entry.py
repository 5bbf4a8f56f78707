"""Console-script entry points of the nodes (``auv-plant``, ``auv-leader``, ``auv-observer``,
``auv-controller``, ``auv-recorder``) and the in-process runner used by ``--composed``.

Each node reads its ROS parameters (docs/ros.md, "Parameters"): ``config`` (a scenario YAML),
``set`` (overrides), and where it applies ``follower`` or ``bag``, from ``--ros-args``
(``--params-file FILE``, ``-p NAME:=VALUE``, ``-r __ns:=/auv1``) as any ROS node does. The
flags ``--config PATH``, ``--follower NAME``, ``--bag DIR`` are the same parameters (turned
into ``-p`` overrides after the user's own, so a flag wins): one path
(:mod:`auv_formation.ros.node_params`).
"""

from __future__ import annotations

import ipaddress
import os
import re
import socket
import sys
from collections.abc import Callable, Sequence
from typing import Any

from auv_formation.config import ScenarioConfig
from auv_formation.config.parsing import NO_VALUE, ConfigError
from auv_formation.one_line_parser import OneLineParser
from auv_formation.outputs import check_new_dir
from auv_formation.ros.node_params import (
    StartupParams,
    flag_overrides,
    load_startup,
    read_startup,
)

__all__ = ["EXIT_CONFIG", "EXIT_FAILED", "EXIT_INTERRUPTED", "FATAL_PREFIX",
           "check_discovery_server", "fatal_line", "make_executor", "parse_fatal_line",
           "run_nodes"]

EXIT_FAILED = 1
EXIT_CONFIG = 2
EXIT_INTERRUPTED = 130
#: a node process that failed says why in one stderr line starting with this (the launcher
#: finds it there): ``fatal: <node> [after <node>]: <reason>``
FATAL_PREFIX = "fatal: "
_FATAL = re.compile(r"^fatal: (?P<node>\S+)(?: \[after (?P<cause>\S+)\])?: (?P<reason>.*)$")


def fatal_line(node: str, reason: str | None, cause: str | None = None) -> str:
    """The one stderr line of a node process that failed: its name, the node whose end it
    followed (if any) and its reason."""
    after = f" [after {cause}]" if cause else ""
    text = " ".join((reason or "no reason given").split())  # one line
    return f"{FATAL_PREFIX}{node}{after}: {text}"


def parse_fatal_line(line: str) -> tuple[str, str | None, str] | None:
    """(node, cause, reason) of a :func:`fatal_line`, or None for any other line."""
    m = _FATAL.match(line.strip())
    return (m["node"], m["cause"], m["reason"]) if m else None


def _split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    argv = list(argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def make_executor(kind: str, context: Any = None) -> Any:
    """``events`` (rclpy.experimental.EventsExecutor) or ``single`` (SingleThreadedExecutor)."""
    import rclpy.executors

    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    return rclpy.executors.SingleThreadedExecutor(context=context)


#: the largest ROS_DOMAIN_ID Fast DDS can compute its UDP ports for (7400 + 250 d + offsets
#: must stay below 65536)
MAX_DOMAIN_ID = 232


def check_ros_environment(environ: dict[str, str] | None = None) -> None:
    """Refuse a ROS_DOMAIN_ID that rcl or Fast DDS would fail on later (a traceback from
    rclpy.init, or a DDS error and a graph that never discovers itself), with one line
    (:class:`ConfigError`). Unset or empty means domain 0."""
    env = os.environ if environ is None else environ
    server = env.get("ROS_DISCOVERY_SERVER")
    if server is not None and server.strip():
        check_discovery_server(server)
    raw = env.get("ROS_DOMAIN_ID", "")
    if raw.strip() == "":
        return
    rule = (f"must be an integer in [0, {MAX_DOMAIN_ID}] (environment variable; Fast DDS "
            "computes its UDP ports from it)")
    digits = raw.strip()
    if not (digits.isascii() and digits.isdigit()) or int(digits) > MAX_DOMAIN_ID:
        raise ConfigError("ROS_DOMAIN_ID", raw, rule)  # rcl reads plain decimal digits only


_TRANSPORT = re.compile(r"^(?:(?P<kind>UDPv4|UDPv6|TCPv4|TCPv6):)?(?P<rest>.*)$")
_HOSTNAME = re.compile(r"^(?=.{1,253}$)[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
                       r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*$")


def check_discovery_server(raw: str, resolve: bool = True) -> None:
    """Refuse a ``ROS_DISCOVERY_SERVER`` that Fast DDS would reject (with seven coloured
    errors per process, then a graph that never discovers itself) with one line
    (:class:`ConfigError`). Fast DDS's rule: servers separated by ``;`` (an empty entry keeps
    a server id free), at least one given; each ``ADDRESS[:PORT]`` with an IPv4 address, an
    IPv6 address in brackets or a host name that resolves, an optional ``UDPv4:``/``UDPv6:``/
    ``TCPv4:``/``TCPv6:`` prefix, and a port in [1, 65535]."""
    rule = ("must be servers separated by ';', each ADDRESS[:PORT] (an IPv4 address, an IPv6 "
            "address in [brackets] or a host name that resolves; port 1-65535), e.g. "
            "192.168.1.10:11811 (environment variable; Fast DDS reads it)")
    entries = [e.strip() for e in raw.split(";")]
    if not any(entries):
        raise ConfigError("ROS_DISCOVERY_SERVER", raw, rule + ": no server given")
    for entry in entries:
        if not entry:
            continue
        m = _TRANSPORT.match(entry)
        rest = m["rest"] if m else entry
        host, port = rest, None
        if rest.startswith("["):
            host, sep, tail = rest[1:].partition("]")
            if not sep or (tail and not tail.startswith(":")):
                raise ConfigError("ROS_DISCOVERY_SERVER", raw, f"{rule}: {entry!r}")
            port = tail[1:] if tail else None
        elif rest.count(":") == 1:
            host, port = rest.split(":")
        elif rest.count(":") > 1:
            raise ConfigError("ROS_DISCOVERY_SERVER", raw,
                              f"{rule}: {entry!r} (an IPv6 address needs [brackets])")
        if port is not None and not (port.isascii() and port.isdigit()
                                     and 1 <= int(port) <= 65535):
            raise ConfigError("ROS_DISCOVERY_SERVER", raw, f"{rule}: port {port!r} of {entry!r}")
        try:
            ipaddress.ip_address(host)
            continue
        except ValueError:
            pass
        if re.fullmatch(r"[0-9.]+", host) or not _HOSTNAME.match(host):
            raise ConfigError("ROS_DISCOVERY_SERVER", raw, f"{rule}: {host!r} is not an address")
        if resolve:
            try:
                socket.getaddrinfo(host, None)
            except (OSError, UnicodeError):
                raise ConfigError("ROS_DISCOVERY_SERVER", raw,
                                  f"{rule}: host name {host!r} does not resolve") from None


def _no_signals() -> object:
    from rclpy.signals import SignalHandlerOptions

    return SignalHandlerOptions.NO


def _rcl_message(exc: BaseException) -> str:
    """rcl's error text without its source locations and placeholders."""
    text = str(exc)
    if type(exc).__name__ == "UnknownROSArgsError":
        return f"unknown ROS arguments {text}"
    text = re.sub(r", at /\S+:\d+", "", text)
    text = text.replace(" Error: error not set", "").replace("failed to initialize rcl: ", "")
    return text.strip().rstrip(".")


def init_rclpy(args: list[str] | None = None, quiet_errors: bool = False) -> None:
    """``rclpy.init`` without rclpy's own SIGINT/SIGTERM handlers: :func:`run_nodes` handles
    the signals between bounded spins, so a signal never lands inside the executor.
    ``quiet_errors``: rcl's own log line about arguments it cannot parse is not shown (the
    caller says it in one line from the exception)."""
    import rclpy

    from auv_formation.ros.dds_profile import use_profile

    use_profile()  # before the first participant (docs/ros.md, "DDS profile")
    if not quiet_errors:
        rclpy.init(args=args, signal_handler_options=_no_signals())
        return
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        rclpy.init(args=args, signal_handler_options=_no_signals())
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def run_nodes(nodes: list[Any], executor_kind: str, on_exit: Callable[[], None] | None = None,
              teardown: bool = True) -> int:
    """Spin ``nodes`` on one executor until each has resolved its outcome, or until SIGINT /
    SIGTERM (exit status 128 + signal). ``on_exit`` runs in every case (the recorder's
    ``close_bag``: an interrupted run still leaves a finished bag). ``teardown=False`` skips
    destroying the nodes and shutting rclpy down, for a process that exits right after
    (:func:`_main`): that teardown has been seen to spin for ever in the EventsExecutor."""
    import signal
    import threading

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.task import Future

    executor = make_executor(executor_kind)
    for n in nodes:
        executor.add_node(n)
    everything = Future()

    def check(_: Any = None) -> None:
        if all(n.outcome.done() for n in nodes) and not everything.done():
            everything.set_result(True)

    for n in nodes:
        n.outcome.add_done_callback(check)
    caught: list[int] = []

    def end_spin() -> None:
        if not everything.done():
            everything.set_result(False)

    def on_signal(signum: int, _frame: object) -> None:
        # runs between two bytecodes of whatever callback is executing: raising here would
        # unwind through the executor, which logs a [FATAL] stack for it in every node. Note
        # it and complete the future being spun on from another thread (the Future takes a
        # lock the interrupted code may hold): the EventsExecutor returns from a spin as soon
        # as that future is done, but not at its timeout while events keep coming
        caught.append(signum)
        threading.Thread(target=end_spin, daemon=True).start()

    old = {}
    if threading.current_thread() is threading.main_thread():
        old = {sg: signal.signal(sg, on_signal) for sg in (signal.SIGINT, signal.SIGTERM)}
    code = 0
    try:
        # bounded spins: the EventsExecutor does not always wake up for a future completed
        # inside a callback
        while not everything.done() and not caught:
            executor.spin_until_future_complete(everything, timeout_sec=0.1)
        if caught:
            code = 128 + caught[0]
        else:
            outcomes = [n.outcome.result() for n in nodes]
            code = 0 if all(o.ok for o in outcomes) else EXIT_FAILED
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 128 + caught[0] if caught else EXIT_INTERRUPTED
    except BaseException:
        # the executor may re-raise the KeyboardInterrupt of a signal wrapped in another
        # exception type (seen under load); without a signal it is a real error
        if not caught:
            raise
        code = 128 + caught[0]
    finally:
        for sg, handler in old.items():
            signal.signal(sg, handler)
        if on_exit is not None:
            on_exit()
        if teardown:
            for n in nodes:
                try:
                    n.destroy_node()
                except Exception:
                    pass
            rclpy.try_shutdown()
    return code


def _main(role: str, argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    ours, ros_args = _split_ros_args(argv[1:])
    p = OneLineParser(prog=f"auv-{role}", description=f"the {role} node (its parameters: "
                      "docs/ros.md, \"Parameters\")")
    p.add_argument("--config", help="scenario YAML (the parameter config: -p config:=PATH)")
    if role in ("observer", "controller"):
        p.add_argument("--follower", help="follower name (the parameter follower)")
    if role == "recorder":
        p.add_argument("--bag", help="bag directory to create (the parameter bag)")
    p.add_argument("--executor", choices=("single", "events"), default="events")
    p.add_argument("--clock", choices=("sim", "wall"),
                   help="override ros.clock: sim (lockstep) or wall (free-running)")
    p.add_argument("--floor", action="store_true",
                   help="benchmark floor: same graph and traffic, no computation")
    try:  # every argument problem is one line (auv_formation/one_line_parser.py)
        args = p.parse_args(ours)
        check_ros_environment()
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    follower_flag = getattr(args, "follower", None)
    bag_flag = getattr(args, "bag", None)
    flags = {name: f"--{name}" for name, v in (("config", args.config),
                                               ("follower", follower_flag),
                                               ("bag", bag_flag)) if v is not None}
    # the flags are parameter overrides after the user's own (a flag wins, as a later -p),
    # in a --ros-args section of their own; messages quote the user's part only
    overrides = flag_overrides(args.config, follower_flag, bag_flag)
    rcl_args = [*ros_args, *(["--ros-args", *overrides] if overrides else [])]
    try:
        init_rclpy([argv[0], *rcl_args], quiet_errors=True)
    except KeyboardInterrupt:
        os._exit(EXIT_INTERRUPTED)
    except Exception as exc:  # RCLError, UnknownROSArgsError: rcl refused --ros-args
        err = ConfigError("--ros-args", " ".join(ros_args[1:]), f"refused by rcl: "
                          f"{_rcl_message(exc)}")
        print(f"config error: {err}", file=sys.stderr)
        return EXIT_CONFIG
    try:
        startup = read_startup(role, follower_flag, flags)
        cfg: ScenarioConfig = load_startup(startup, [f"ros.clock={args.clock}"] if args.clock
                                           else [])
        if role == "recorder":
            if startup.bag is None:
                raise ConfigError("bag", NO_VALUE, "required for /recorder: --bag DIR, "
                                  "-p bag:=DIR or a params file (auv-formation params --bag)")
            check_new_dir(startup.key("bag"), startup.bag)
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        sys.stderr.flush()
        os._exit(EXIT_CONFIG)  # rclpy is initialised: leave without its teardown
    except KeyboardInterrupt:
        os._exit(EXIT_INTERRUPTED)
    except Exception as exc:  # e.g. a node name or namespace remap rcl refuses
        err = ConfigError("--ros-args", " ".join(ros_args[1:]), f"refused by rcl: "
                          f"{_rcl_message(exc)}")
        print(f"config error: {err}", file=sys.stderr)
        sys.stderr.flush()
        os._exit(EXIT_CONFIG)
    follower = startup.follower
    if role in ("plant", "observer", "controller") and not args.floor:
        from auv_formation.compile import ensure_compiled, flavoured

        # a warm cache after launch; a note and a bar if started alone
        ensure_compiled(*flavoured(("plant" if role == "plant" else "follower",), [cfg]))
    fqn = f"/{follower}/{role}" if follower else f"/{role}"
    try:
        node = build_node(role, cfg, follower=follower, bag=startup.bag, floor=args.floor,
                          startup=startup)
    except KeyboardInterrupt:
        os._exit(EXIT_INTERRUPTED)
    except Exception as exc:  # e.g. a remap to a name rclpy refuses when creating a topic
        print(fatal_line(fqn, f"could not start: {type(exc).__name__}: "
                         f"{_rcl_message(exc)}"), file=sys.stderr)
        sys.stderr.flush()
        os._exit(EXIT_FAILED)
    on_exit = node.close_bag if role == "recorder" else None
    code = run_nodes([node], args.executor, on_exit, teardown=False)
    if node.outcome.done() and not node.outcome.result().ok:
        out = node.outcome.result()
        print(fatal_line(node.spec.fqn, out.reason, out.cause), file=sys.stderr)
    # the run is over and its results are out (bag closed, counters published): leave
    # without rclpy's teardown, which can hang a finished node process (seen: a plant
    # spinning at 60 % CPU in EventHandler.__exit__ for minutes after its run)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def build_node(role: str, cfg: ScenarioConfig, follower: str | None = None,
               bag: str | None = None, floor: bool = False,
               startup: StartupParams | None = None, **kwargs: Any) -> Any:
    """Create one node of the graph by role, of the class the timing policy picks
    (:func:`auv_formation.ros.roles.build_node`; ``floor``: the no-computation variant);
    ``startup``: the parameters it was started from, declared on it (``parameter_overrides``,
    which win over the command line's)."""
    from auv_formation.ros.roles import build_node as build

    if startup is not None:
        kwargs["parameter_overrides"] = [*kwargs.get("parameter_overrides", []),
                                         *startup.as_overrides()]
    return build(role, cfg, follower=follower, bag=bag, floor=floor, **kwargs)


def _quiet_main(role: str) -> int:
    """:func:`_main`, with Ctrl-C before the node spins an exit status, not a traceback."""
    try:
        return _main(role)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED


def plant_main() -> int:
    return _quiet_main("plant")


def leader_main() -> int:
    return _quiet_main("leader")


def observer_main() -> int:
    return _quiet_main("observer")


def controller_main() -> int:
    return _quiet_main("controller")


def recorder_main() -> int:
    return _quiet_main("recorder")
