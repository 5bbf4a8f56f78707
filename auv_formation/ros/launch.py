"""``auv-formation launch``: start every node (separate processes, or ``--composed`` in one
process on one executor), run the scenario, shut everything down, report.

There is no ``ros2 launch`` here (PyPI wheels): this module is the launcher. Children inherit
the environment (the ROS wheels' bootstrap needs it). Ctrl-C or SIGTERM stops every node and
still leaves a finished bag; the exit status says how the run ended.
"""

from __future__ import annotations

import collections
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from auv_formation.config import ScenarioConfig
from auv_formation.config.dump import config_to_yaml
from auv_formation.config.parsing import ConfigError
from auv_formation.ros.entry import parse_fatal_line
from auv_formation.ros.topics import RUN_ID_ENV, graph

__all__ = ["LaunchResult", "launch"]

EXIT_OK, EXIT_FAILED, EXIT_INTERRUPTED = 0, 1, 130
#: after the plant exits, how long the others may take to finish (s)
GRACE_S = 30.0
#: after a signal, how long nodes get before SIGKILL (s)
KILL_AFTER_S = 8.0
#: stderr lines kept per node, shown when it fails
TAIL_LINES = 12
#: what the plant logs when every node is ready and the run starts (plant_node.py)
RUN_STARTED = "nodes ready: running"


@dataclass
class LaunchResult:
    """Exit status and what each process returned (``None``: killed by the launcher);
    ``stderr_tail``: the last error lines of each node that failed without saying why
    (processes mode); ``reasons``: each failed node's own reason (its fatal line, or its
    outcome when composed), ``first``: the node that stopped first on its own, the one to
    blame (not one that stopped because another did)."""

    code: int
    returncodes: dict[str, int | None]
    wall_s: float
    message: str
    stderr_tail: dict[str, list[str]] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    first: str | None = None
    #: label -> the node whose end that node's followed (only for those that say so)
    causes: dict[str, str] = field(default_factory=dict)


def _blame(stops: dict[str, tuple[float, str | None]]) -> str | None:
    """The node to blame among ``stops`` (label -> (when it stopped, the node whose end it
    followed or None)): the earliest of those that stopped on their own, else the earliest."""
    if not stops:
        return None
    return min(stops, key=lambda k: (stops[k][1] is not None, stops[k][0]))


class _StderrTail:
    """Forwards a child's stderr to ours as it comes and keeps its last lines. Through a
    pseudo-terminal when our stderr is a terminal (the child's progress bar still shows)."""

    def __init__(self, label: str, on_line: Callable[[str, str], None]) -> None:
        self.label, self.on_line = label, on_line
        self.lines: collections.deque[str] = collections.deque(maxlen=TAIL_LINES)
        self._partial = b""
        self.muted = False  # keep the lines but stop forwarding them
        self.tty = sys.stderr.isatty()
        if self.tty:
            import pty

            self.read_fd, self.child_fd = pty.openpty()
        else:
            self.read_fd, self.child_fd = os.pipe()
        self.thread = threading.Thread(target=self._pump, daemon=True,
                                       name=f"stderr:{label}")

    def start(self) -> None:
        os.close(self.child_fd)  # the child holds its own copy now
        self.thread.start()

    def _pump(self) -> None:
        out = getattr(sys.stderr, "buffer", None)
        while True:
            try:
                chunk = os.read(self.read_fd, 65536)
            except OSError:  # EIO: the pty's other side closed
                chunk = b""
            if not chunk:
                break
            if out is not None and not self.muted:
                try:
                    out.write(chunk)
                    out.flush()
                except (OSError, ValueError):
                    out = None
            self._keep(chunk)
        self._keep(b"\n")
        os.close(self.read_fd)

    def _keep(self, chunk: bytes) -> None:
        text = self._partial + chunk
        *done, self._partial = text.replace(b"\r", b"\n").split(b"\n")
        for raw in done:
            line = raw.decode("utf-8", "replace").rstrip()
            if line.strip():
                self.lines.append(line)
                self.on_line(self.label, line)

    def join(self, timeout: float = 2.0) -> list[str]:
        self.thread.join(timeout)
        return list(self.lines)


def _select(cfg: ScenarioConfig, only: list[str] | None) -> list[tuple[str, str | None]]:
    """(role, follower) of every node to start here; ``only`` picks a subset:
    ``plant``, ``leader``, ``recorder``, ``follower:NAME`` (observer and controller),
    ``observer:NAME``, ``controller:NAME``."""
    every: list[tuple[str, str | None]] = [("plant", None), ("leader", None)]
    for f in cfg.followers:
        every += [("observer", f.name), ("controller", f.name)]
    every.append(("recorder", None))
    if not only:
        return every
    names = {f.name for f in cfg.followers}
    picked: list[tuple[str, str | None]] = []
    for item in only:
        role, _, who = item.partition(":")
        if role in ("plant", "leader", "recorder") and not who:
            picked.append((role, None))
        elif role == "follower" and who in names:
            picked += [("observer", who), ("controller", who)]
        elif role in ("observer", "controller") and who in names:
            picked.append((role, who))
        else:
            raise ConfigError("--only", item, "must be plant, leader, recorder, "
                              f"follower:NAME, observer:NAME or controller:NAME with NAME in "
                              f"{sorted(names)}")
    return [x for x in every if x in picked]


def _script(role: str) -> list[str]:
    exe = Path(sys.executable).parent / f"auv-{role}"
    if exe.exists():
        return [str(exe)]
    return [sys.executable, "-c", f"import sys; from auv_formation.ros.entry import "
            f"{role}_main as m; sys.exit(m())"]


def launch(cfg: ScenarioConfig, bag: str | None, composed: bool = False,
           only: list[str] | None = None, executor: str | None = None,
           quiet: bool = False, floor: bool = False,
           on_started: Callable[[dict[str, subprocess.Popen[bytes]]], None] | None = None,
           ) -> LaunchResult:
    """Run the graph of ``cfg``; the recorder (if started here) writes ``bag``.
    ``on_started`` receives the child processes (processes mode), e.g. for fault tests."""
    nodes = _select(cfg, only)
    if any(r == "recorder" for r, _ in nodes):
        if not bag:
            raise ConfigError("--bag", bag, "a bag directory is required when the recorder "
                              "runs here")
        if Path(bag).exists():
            raise ConfigError("--bag", bag, "already exists; choose a new directory")
    graph(cfg)  # validates the graph can be built
    from auv_formation.compile import compile_kernels, ensure_compiled, flavoured

    # what the nodes call, compiled here (on both cores, with a note and a progress bar) when
    # the cache is cold: the node processes then load it instead of each compiling it
    stages = flavoured(("plant", "follower"), [cfg])
    ensure_compiled(*stages)
    if composed:  # the nodes run in this process: load their kernels before the first step
        compile_kernels(stages)
    saved = os.environ.get(RUN_ID_ENV)
    if not saved and only is None:
        # the whole graph starts here: one id for its nodes (inherited by children). A graph
        # split over hosts (--only) keeps the caller's id, if any: the same on every host
        os.environ[RUN_ID_ENV] = uuid.uuid4().hex[:16]
    try:
        if composed:
            return _launch_composed(cfg, nodes, bag, executor or "events", floor)
        return _launch_processes(cfg, nodes, bag, executor or "events", quiet, floor,
                                 on_started)
    finally:
        if saved is None:
            os.environ.pop(RUN_ID_ENV, None)
        else:
            os.environ[RUN_ID_ENV] = saved


def _config_file(cfg: ScenarioConfig) -> Path:
    """``cfg`` written to a new temporary file: the ``config`` the nodes start from."""
    cfg_path = Path(tempfile.mkdtemp(prefix="auv-formation-")) / "config.yaml"
    cfg_path.write_text(config_to_yaml(cfg))
    return cfg_path


def _launch_composed(cfg: ScenarioConfig, nodes: list[tuple[str, str | None]],
                     bag: str | None, executor: str, floor: bool = False) -> LaunchResult:
    from auv_formation.ros.entry import build_node, init_rclpy, run_nodes
    from auv_formation.ros.node_params import StartupParams, load_startup

    t0 = time.monotonic()
    # the same start-up as a node process's: parameters naming the config file, the config
    # loaded from them, each node given them as its parameter_overrides
    path = str(_config_file(cfg))
    startup = {(r, f): StartupParams(r, path, follower=f, bag=bag if r == "recorder" else None)
               for r, f in nodes}
    cfg = load_startup(StartupParams("plant", path))
    init_rclpy()
    built = [build_node(r, cfg, follower=f, bag=bag, floor=floor, startup=startup[(r, f)])
             for r, f in nodes]
    recorders = [n for (r, _), n in zip(nodes, built, strict=True) if r == "recorder"]

    def close() -> None:
        for rec in recorders:
            rec.close_bag("interrupted")

    code = run_nodes(built, executor, close)
    interrupted = code > 128
    failed = {n.spec.fqn: n.outcome.result() for n in built
              if n.outcome.done() and not n.outcome.result().ok}
    rcs: dict[str, int | None] = {
        n.spec.fqn: (0 if n.outcome.done() and n.outcome.result().ok else
                     code if interrupted else EXIT_FAILED)
        for n in built}
    first = _blame({k: (o.at, o.cause) for k, o in failed.items()})
    reasons = {k: o.reason or "no reason given" for k, o in failed.items()}
    if interrupted:
        message = f"interrupted by {signal.Signals(code - 128).name}"
    elif first is not None:
        rest = [k for k in failed if k != first]
        message = f"{first}: {reasons[first]}" + (
            f" (then {len(rest)} more stopped: {', '.join(rest)})" if rest else "")
    else:
        message = "ok"
    return LaunchResult(code, rcs, time.monotonic() - t0, message, reasons=reasons,
                        first=None if interrupted else first,
                        causes={k: o.cause for k, o in failed.items() if o.cause})


def _launch_processes(cfg: ScenarioConfig, nodes: list[tuple[str, str | None]],
                      bag: str | None, executor: str, quiet: bool,
                      floor: bool = False,
                      on_started: Callable[[dict[str, subprocess.Popen[bytes]]], None] | None
                      = None) -> LaunchResult:
    t0 = time.monotonic()
    cfg_path = _config_file(cfg)
    procs: dict[str, subprocess.Popen[bytes]] = {}
    tails: dict[str, _StderrTail] = {}
    started = threading.Event()  # the plant logged that every node is ready
    #: label -> (cause, reason, when): the one line a failing node process writes
    fatal: dict[str, tuple[str | None, str, float]] = {}
    exited: dict[str, float] = {}  # label -> when the launcher saw it exit

    def on_line(label: str, line: str) -> None:
        if label == "plant" and RUN_STARTED in line:
            started.set()
        said = parse_fatal_line(line)
        if said is not None and label not in fatal:
            fatal[label] = (said[1], said[2], time.monotonic())

    env = dict(os.environ)
    out = subprocess.DEVNULL if quiet else None
    for role, follower in nodes:
        cmd = [*_script(role), "--config", str(cfg_path), "--executor", executor]
        label = f"{role}" if follower is None else f"{role}:{follower}"
        if follower is not None:
            cmd += ["--follower", follower]
        if floor:
            cmd.append("--floor")
        if role == "recorder":
            cmd += ["--bag", str(bag)]
        tails[label] = _StderrTail(label, on_line)
        procs[label] = subprocess.Popen(cmd, env=env, stdout=out, stderr=tails[label].child_fd,
                                        start_new_session=True)
        tails[label].start()
    if on_started is not None:
        on_started(procs)
    interrupted: list[int] = []

    def on_signal(signum: int, _frame: object) -> None:
        interrupted.append(signum)

    in_main = threading.current_thread() is threading.main_thread()
    old = ({s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
           if in_main else {})
    plant_exit: float | None = None
    stopped: set[str] = set()  # children the launcher itself stopped

    def stop() -> None:
        stopped.update(k for k, p in procs.items() if p.poll() is None)
        _stop_all(procs)

    message = "ok"
    try:
        while True:
            if interrupted:
                message = f"interrupted by {signal.Signals(interrupted[0]).name}"
                stop()
                break
            alive = [k for k, p in procs.items() if p.poll() is None]
            now = time.monotonic()
            for k in procs:
                if k not in alive:
                    exited.setdefault(k, now)
            if not alive:
                break
            dead = [k for k, p in procs.items() if p.returncode not in (None, 0)]
            # before the run starts every node is needed: one that failed means the others
            # would only wait for the discovery timeout. After the start the plant's lockstep
            # timeout names a missing node (in the bag), and the recorder is not waited for.
            # A part of a graph split over hosts (--only, no plant here) cannot tell whether
            # the run started, and a node it started failed, so the run cannot complete: the
            # others are stopped rather than left to their own timeouts (a multi-host test
            # under load saw a follower's launch still running 240 s after its controller
            # had failed).
            why = None
            if dead and "plant" not in procs:
                why = (f"{dead[0]} failed; stopped the others started here (the run cannot "
                       "complete without it)")
            elif dead and not started.is_set():
                why = (f"{dead[0]} failed before the run started; stopped the others rather "
                       f"than let them wait {cfg.ros.discovery_timeout:g} s for discovery")
            if why is not None:
                message = why
                for k, p in procs.items():  # their interrupted start-up is only noise
                    if p.poll() is None:
                        tails[k].muted = True
                stop()
                break
            if "plant" in procs and procs["plant"].poll() is not None:
                plant_exit = plant_exit or time.monotonic()
                if time.monotonic() - plant_exit > GRACE_S:
                    message = f"still running {GRACE_S:g} s after the plant ended: " + \
                        ", ".join(alive)
                    stop()
                    break
            time.sleep(0.05)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _stop_all(procs)
    rcs = {k: p.returncode for k, p in procs.items()}
    lines = {k: t.join() for k, t in tails.items()}
    end = time.monotonic()
    failed = {k: rc for k, rc in rcs.items() if rc != 0}
    own = {k: rc for k, rc in failed.items() if k not in stopped}  # failed on their own

    def how(rc: int | None) -> str:
        return f"killed by {signal.Signals(-rc).name}" if rc and rc < 0 else str(rc)

    reasons = {k: fatal[k][1] for k in failed if k in fatal}
    # who stopped first on its own: a failing node says when it decided (its fatal line),
    # a killed one only exits; the ones the launcher stopped are not to blame
    stops = {k: (min(fatal[k][2] if k in fatal else end, exited.get(k, end)),
                 fatal[k][0] if k in fatal else None)
             for k in failed if k in own or k in fatal}
    first = None if interrupted else _blame(stops)
    if interrupted:
        code = 128 + interrupted[0]  # 130 for SIGINT, 143 for SIGTERM
    elif failed:
        code = EXIT_FAILED
        order = sorted(failed, key=lambda k: stops.get(k, (end, None))[0])
        listed = "failed: " + ", ".join(f"{k} ({how(failed[k])})" for k in order)
        if first is not None:
            why = reasons.get(first) or (how(failed[first]) if failed[first] < 0 else
                                         f"exit status {failed[first]}, no reason given")
            listed += f"; {first} stopped first: {why}"
        message = listed if message == "ok" else f"{listed}; {message}"
    else:
        code = EXIT_OK
    tail = ({k: lines.get(k, []) for k in (own or failed) if k not in reasons}
            if code == EXIT_FAILED else {})
    causes = {k: c for k, (c, _, _) in fatal.items() if c and k in failed}
    return LaunchResult(code, rcs, end - t0, message, tail, reasons, first, causes)


def _stop_all(procs: dict[str, subprocess.Popen[bytes]]) -> None:
    """SIGINT every live child, then SIGKILL whatever is left after KILL_AFTER_S."""
    live = [p for p in procs.values() if p.poll() is None]
    for p in live:
        try:
            os.killpg(p.pid, signal.SIGINT)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + KILL_AFTER_S
    for p in live:
        try:
            p.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
