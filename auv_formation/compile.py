"""Compile what a command uses, once, on both cores, before anything time-critical starts.

The first run after an install (or after a kernel's source changed) compiles the numba kernels
and caches them on disk (:mod:`plant_sim.jit`); later processes load them from the cache. The
kernels are compiled in *stages*, each the calls one part of the project makes:

========== ======================================================= ====================
stage      what it compiles (for the kind of the run, below)       used by
========== ======================================================= ====================
plant      the plant's step, link and noise (:class:`Plant`)        plant node
plant_loop the same kernels as the loops call them                  engine, batch
follower   one follower's observer and controller (the steppers)    observer and
                                                                    controller nodes,
                                                                    engine
engine     the lockstep loop for one scenario (serial)              ``simulate``,
                                                                    ``report``
batch      the lockstep loop over many scenarios (parallel)         ``sweep``,
                                                                    ``montecarlo``
replay     the observers run open loop on a recording               ``report``
kinematics earth-frame velocity from the pose and body velocity     metrics, ``report``
========== ======================================================= ====================

The kernels a run calls are twins of one source (:func:`plant_sim.jit.swapped`) of the
*kind* of the run (:func:`kind_of`, i.e. :func:`auv_formation.event_controller.kernel_kind`,
the one choice the loop, the controller's stepper and the :class:`Plant` make too):

=========== ========================================================== ==================
kind        runs                                                       stages
=========== ========================================================== ==================
``channel`` ``wrench`` transport, no thrusters, per-channel trigger     plant, follower,
            modes (the paper's): ``advance_row_wrench``,                engine, batch
            ``control_row_channel``, ``run_steps_channel``
``message`` the same with whole-message modes: ``control_row_message``, ``*_message``
            ``run_steps_message``
``mixed``   the same with modes of both families (a sweep's batches     ``*_mixed``
            and its check of step 0): ``control_row_plain``,
            ``run_steps_plain``
``full``    any other run (``channels`` transport, thrusters):          ``*_full``
            ``advance_row``, ``control_row``, ``run_steps``
=========== ========================================================== ==================

A twin without thrusters compiles neither the thrusters nor the earth-frame input's RK4; a
twin of one trigger family compiles none of the other family's rules (its stand-ins are
never reached: the numbers are the same). The plant has no trigger: ``plant`` serves the
first three kinds. :func:`flavoured` turns a command's stages into those its configurations
use (``together``: of one kind for all of them, as a sweep runs them).

The loops call the kernels of ``plant_loop`` (the plant's kernels as a loop calls them; the
plant node's ``plant`` adds its whole-plant kernels) and ``follower`` and find them in the
cache, so these two compile first, side by side in two processes (this one and a helper
started with ``python -m auv_formation.compile STAGE``), and the loop after them: numba
compiles a callee in the caller's process when it is not in the cache, so the loop cannot
start earlier (a process compiling it from an empty cache compiles every callee too: 21.7
CPU-s against 5.9; docs/performance.md, "Cold start, part 5"). Every entry point calls
:func:`ensure_compiled` with the stages it needs (``simulate``: engine and kinematics; the
launcher: plant and follower, before it starts the node processes, which then load them; a
node started alone: its own stage); a stage already in the cache costs nothing. ``bench``
reports what a cold start costs per command. The engine itself never compiles ahead: this
module stands above it (it runs the engine to compile it).
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_formation.config import (
    FollowerConfig,
    ScenarioConfig,
    SimulationConfig,
    TransportConfig,
    TriggerConfig,
)
from auv_formation.engine import _inputs as engine_inputs
from auv_formation.engine import simulate, simulate_metrics
from auv_formation.event_controller import (
    H_TAU,
    KERNEL_KINDS,
    KIND_CHANNEL,
    KIND_FULL,
    KIND_MESSAGE,
    KIND_MIXED,
    control_row_for,
    kernel_kind,
)
from auv_formation.lockstep import loop_for
from auv_formation.observers.dispatch import observer_advance, observer_output, run_open_loop
from auv_formation.scenario import build_scenario
from auv_formation.stepper import ControllerStepper, ObserverStepper
from auv_formation.triggers.registry import MESSAGE_MODES, MODE_CODES, TRIGGER_MODES
from plant_sim.integrate import RK4_WORK, stage_trig
from plant_sim.link import Link
from plant_sim.model import _kinematics_rows, kinematics, kinematics_inverse
from plant_sim.noise import measure
from plant_sim.plant import (
    Plant,
    advance_row_wrench,
    advance_rows,
    advance_rows_wrench,
    measure_rows,
    offer_row,
)

__all__ = ["ALL_STAGES", "FLAVOURED", "STAGES", "Stage", "cold_stages", "compile_kernels",
           "ensure_compiled", "flavoured", "kind_of", "plain", "stage_order"]

#: How long a helper process may take to compile one stage (s): ten times the slowest stage
#: measured on a loaded 2-core machine.
HELPER_TIMEOUT_S = 1800.0


#: A trigger mode of each family, for the stages' tiny runs (:func:`_tiny_config`).
_MODE_OF_FAMILY = {KIND_CHANNEL: TRIGGER_MODES[0], KIND_MESSAGE: MESSAGE_MODES[0]}


def _tiny_config(kind: str = KIND_CHANNEL) -> ScenarioConfig:
    """A one-follower run of three steps whose kernels are of the kind ``kind``
    (:func:`~auv_formation.event_controller.kernel_kind`; ``mixed`` has no run of one
    scenario: that of :data:`KIND_CHANNEL`)."""
    f = FollowerConfig(name="f", offset=(0.0, 1.0, 0.0, 0.0, 0.0), kappa1=2.0, kappa2=2.0,
                       initial_error=(0.1, -0.1, 0.1, 0.01, 0.01))
    sim = SimulationConfig(dt=0.01, duration=0.03)
    if kind != KIND_FULL:
        mode = _MODE_OF_FAMILY.get(kind, TRIGGER_MODES[0])
        return ScenarioConfig(followers=(f,), simulation=sim, trigger=TriggerConfig(mode=mode))
    return ScenarioConfig(followers=(f,), simulation=sim,
                          transport=TransportConfig(mode="channels", drop_probability=0.5,
                                                    delay_steps=1))


def _plant(kind: str = KIND_CHANNEL) -> None:
    """What the plant node calls (``auv_formation/ros/plant_node.py``): the ``wrench``
    transport without thrusters, or (kind ``full``) the ``channels`` one and the kernels that
    the thrusters' step calls."""
    cfg = _tiny_config(kind)
    sc = build_scenario(cfg)
    tr = cfg.transport
    plant = Plant(sc.params, sc.eta0, sc.sigma0, sc.disturbance, sc.dt,
                  cfg.simulation.plant_substeps, sc.transport,
                  Link(tr.drop_probability, tr.delay_steps, tr.seed),
                  noise_std=sc.noise_std, noise_seed=sc.noise_seed)
    for _ in range(2):
        plant.measured()
        plant.offer_wrench(0, np.zeros(5))
        plant.offer_channel(0, 1, 0.1)
        plant.step()


def _plant_loop() -> None:
    """The plant's kernels as the loops without thrusters call them (one follower-step each,
    with the loop's own argument types: its rows are C-contiguous views, as here), not the
    plant node's whole-plant kernels: what ``engine`` and ``batch`` need of the plant."""
    sc = build_scenario(_tiny_config())
    sh, r = engine_inputs(sc)
    k0, x = 0, np.empty((1, 5))
    trig = np.empty((1, sh.substeps, 3, sh.freqs.shape[0], 2))
    w = np.empty((RK4_WORK, 5))
    flags = np.ones((1, 2, 5), dtype=np.bool_)
    ideal = sh.drop_p == 0.0 and sh.delay == 0
    thr = r.act.shape[1] > 0 and sh.wrench
    stage_trig(sh.freqs, k0 * sh.dt, sh.dt, sh.substeps, trig[0])
    measure(r.eta[0], r.noise_std[0], r.noise_seed[0], r.row_id[0], k0, x[0])
    offer_row(ideal, sh.wrench, sh.drop_p, sh.delay, r.link_seed[0], r.row_id[0], k0,
              r.hold[0][H_TAU], flags[0][0], r.held[0], r.ring_val[0], r.ring_mask[0],
              r.link_counts[0])
    advance_row_wrench(ideal, sh.wrench, sh.delay, k0, r.model[0], r.eta[0], r.sigma[0],
                       r.held[0], r.ring_val[0], r.ring_mask[0], trig[0], r.d_const[0],
                       r.d_sin[0], r.d_cos[0], sh.dt, sh.substeps, w, r.act[0], r.pst[0], thr)


def _follower(kind: str = KIND_CHANNEL) -> None:
    """What an observer node and a controller node call, one step after another: the
    controller's twin of the kind ``kind`` (:func:`~auv_formation.event_controller.
    control_row_for`; ``mixed``: the one a batch of both trigger families calls)."""
    sc = build_scenario(_tiny_config(kind))
    ref = sc.references()
    o = ObserverStepper(sc.rows(0))
    c = ControllerStepper(sc.rows(0), kind=KIND_MIXED if kind == KIND_MIXED else None)
    x = np.array(sc.eta0[0])
    for k in range(2):
        o.output(x)
        c.step(k, x, ref.x0[k], ref.x0_dot[k], ref.x0_ddot[k], o.v_hat, o.drift)
        o.advance(c.applied, sc.dt)


def _replay() -> None:
    """The report's open-loop observer runs (:mod:`auv_formation.report.replay`)."""
    sc = build_scenario(_tiny_config())
    obs = sc.observer
    x = np.zeros((3, 2, 5))
    run_open_loop(obs.kind, obs.vector, x, np.zeros_like(x), np.zeros((2, 5)),
                  np.zeros((2, 5)), sc.dt, np.empty_like(x), np.empty_like(x))


def _kinematics() -> None:
    kinematics_inverse(np.zeros((1, 5)), kinematics(np.zeros((1, 5)), np.ones((1, 5))))


def _engine(kind: str = KIND_CHANNEL) -> None:
    # one scenario: the loop's serial twin (mixed: a sweep's check of step 0)
    simulate(_tiny_config(kind), progress=False, kind=kind)


def _batch(kind: str = KIND_CHANNEL) -> None:
    # two scenarios: the parallel loop (mixed: one of each trigger family)
    if kind == KIND_MIXED:
        simulate_metrics([_tiny_config(KIND_CHANNEL), _tiny_config(KIND_MESSAGE)])
    else:
        simulate_metrics([_tiny_config(kind), _tiny_config(kind)])


@dataclass(frozen=True)
class Stage:
    """One group of kernels: ``run`` calls them; ``kernels`` are the dispatchers whose cache
    entries mean the stage is compiled; ``needs`` the stages whose kernels they call."""

    name: str
    run: Callable[[], None]
    kernels: Callable[[], list[Any]]
    needs: tuple[str, ...] = ()
    #: what compiling it took (CPU-s, one process, empty cache, load 2-3; docs/performance.md):
    #: of the stages ready at once, this process takes the longest, the helpers the others
    #: (a helper first spends ~2 s importing)
    cpu_s: float = 1.0


#: The name of each stage of :data:`FLAVOURED` per kind of kernels (:func:`kind_of`): the
#: paper's kind (``channel``) has the stage's own name.
_SUFFIX = {KIND_CHANNEL: "", KIND_MESSAGE: "_message", KIND_MIXED: "_mixed", KIND_FULL: "_full"}


def _name(stage: str, kind: str) -> str:
    if stage == "plant":  # the plant has no trigger: one plant without thrusters
        return "plant_full" if kind == KIND_FULL else "plant"
    if stage == "plant_loop":  # what the loops call of it
        return "plant_full" if kind == KIND_FULL else "plant_loop"
    return stage + _SUFFIX[kind]


def _stages() -> list[Stage]:
    out = [Stage("plant", _plant, lambda: [measure_rows, offer_row, advance_rows_wrench],
                 cpu_s=7.5),
           Stage("plant_loop", _plant_loop,
                 lambda: [stage_trig, measure, offer_row, advance_row_wrench], cpu_s=5.3),
           Stage("plant_full", functools.partial(_plant, KIND_FULL),
                 lambda: [measure_rows, offer_row, advance_rows], cpu_s=19.6)]
    follower_s = {KIND_CHANNEL: 7.6, KIND_MESSAGE: 8.5, KIND_MIXED: 10.7, KIND_FULL: 13.6}
    for kind in KERNEL_KINDS:
        row = control_row_for(kind)
        out.append(Stage(_name("follower", kind), functools.partial(_follower, kind),
                         lambda row=row: [observer_output, observer_advance, row],
                         cpu_s=follower_s[kind]))
    for kind in KERNEL_KINDS:
        needs = (_name("plant_loop", kind), _name("follower", kind))
        out.append(Stage(_name("engine", kind), functools.partial(_engine, kind),
                         lambda kind=kind: [loop_for(kind, parallel=False)], needs,
                         cpu_s=6.0))
        out.append(Stage(_name("batch", kind), functools.partial(_batch, kind),
                         lambda kind=kind: [loop_for(kind, parallel=True)], needs,
                         cpu_s=16.9))
    out += [Stage("replay", _replay, lambda: [run_open_loop], ("follower",), cpu_s=0.3),
            Stage("kinematics", _kinematics, lambda: [_kinematics_rows], cpu_s=0.3)]
    return out


STAGES: dict[str, Stage] = {s.name: s for s in _stages()}
#: The stages with a version per kind of kernels (:func:`flavoured`).
FLAVOURED: tuple[str, ...] = ("plant", "follower", "engine", "batch")


def kind_of(*configs: Any) -> str:
    """The kind of kernels the runs of ``configs`` use together (one configuration: its run;
    several: one batch of them, or a sweep's runs; :func:`~auv_formation.event_controller.
    kernel_kind` of their transport, thrusters and trigger modes: what
    :func:`~auv_formation.lockstep.loop_for`, :class:`~auv_formation.stepper.ControllerStepper`
    and :class:`~plant_sim.plant.Plant` choose their kernels by)."""
    return kernel_kind(all(c.transport.mode == "wrench" for c in configs),
                       any(c.thrusters.enabled for c in configs),
                       [MODE_CODES[c.trigger.mode] for c in configs],
                       any(c.controller.hold > 0.0 for c in configs))


def plain(cfg: Any) -> bool:
    """Whether a run of ``cfg`` uses kernels without thrusters (the ``wrench`` transport and
    no thrusters: every kind but ``full``, :func:`kind_of`)."""
    return kind_of(cfg) != KIND_FULL


def flavoured(names: Iterable[str], configs: Iterable[Any] = (), every: bool = False,
              together: bool = False) -> tuple[str, ...]:
    """The stages ``names`` as the runs of ``configs`` use them: each of :data:`FLAVOURED` in
    the version of each configuration's kind (:func:`kind_of`), or with ``every`` of every
    kind (a run of one scenario is never ``mixed``); no configurations: the paper's
    (``channel``). With ``together`` the configurations' runs share the kernels of one kind
    (:func:`kind_of` of them all: a sweep over trigger modes, whose batches and check of step
    0 run ``mixed`` when the modes are of both families)."""
    configs = list(configs)
    if every:
        kinds = [k for k in KERNEL_KINDS if k != KIND_MIXED]
    elif together and configs:
        kinds = [kind_of(*configs)]
    else:
        kinds = list(dict.fromkeys(kind_of(c) for c in configs)) or [KIND_CHANNEL]
    out: list[str] = []
    for n in names:
        if n not in FLAVOURED:
            out.append(n)
            continue
        for kind in list(KERNEL_KINDS) if every and n == "batch" else kinds:
            m = _name(n, kind)
            if m not in out:
                out.append(m)
    return tuple(out)


#: Every stage, in an order that respects ``needs``.
ALL_STAGES: tuple[str, ...] = tuple(STAGES)


def stage_order(names: Iterable[str]) -> list[str]:
    """``names`` and every stage they need, each after what it needs."""
    out: list[str] = []

    def add(n: str) -> None:
        if n not in STAGES:
            raise ValueError(f"unknown compile stage {n!r} (one of {', '.join(STAGES)})")
        for m in STAGES[n].needs:
            add(m)
        if n not in out:
            out.append(n)

    for n in names:
        add(n)
    return out


def _in_cache(dispatcher: Any) -> bool | None:
    """Whether numba's on-disk cache holds a compiled version of ``dispatcher`` for this
    source, this CPU and this numba (None: cannot tell). Reads numba's cache index (numba
    keys it on the signature, the CPU and the function's bytecode; a changed source file
    empties it)."""
    try:
        cache = dispatcher._cache
        codegen = dispatcher.targetctx.codegen()
        index = cache._cache_file._load_index()
        _, magic, code = cache._index_key(None, codegen)
    except (AttributeError, TypeError):  # another numba's cache: the first call will tell
        return None
    return any(key[1] == magic and key[2] == code for key in index)


def cold_stages(names: Iterable[str]) -> list[str]:
    """The stages of ``names`` (and what they need) whose kernels are not all in the cache;
    none when the JIT is off (``NUMBA_DISABLE_JIT=1``)."""
    from plant_sim.jit import jit_enabled

    if not jit_enabled():
        return []
    return [n for n in stage_order(names)
            if not all(_in_cache(k) is not False for k in STAGES[n].kernels())]


def _helper(name: str) -> subprocess.Popen:
    # its output is not read: a helper that fails has its stage run again here, with the error
    return subprocess.Popen([sys.executable, "-m", "auv_formation.compile", name],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def compile_kernels(names: Iterable[str] | None = None, progress: bool = False,
                    processes: int | None = None, only_cold: bool = False) -> float:
    """Compile (or load from the cache) the kernels of the stages ``names`` (default: all)
    and of the stages they need; return the wall time it took (s).

    Stages whose ``needs`` are done run at once, up to ``processes`` at a time (default: the
    CPU count, at most 3): one in this process, the others in helper processes, which leave
    their kernels in the cache. ``only_cold`` skips the stages already in the cache (their
    kernels are then loaded by their first call). ``progress`` shows a bar over the stages.
    """
    t0 = time.perf_counter()
    order = stage_order(ALL_STAGES if names is None else names)
    cold = set(cold_stages(order))
    pending = [n for n in order if n in cold or not only_cold]
    slots = max(1, min(3, os.cpu_count() or 1) if processes is None else processes)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(pending), desc="compiling kernels (once per install)",
                   unit="stage", leave=False,
                   bar_format="{desc}: {n}/{total} stages [{elapsed}]{postfix}")
    done = set(order) - set(pending)
    helpers: dict[str, tuple[subprocess.Popen, float]] = {}

    def finish(name: str) -> None:
        done.add(name)
        if bar is not None:
            bar.update(1)

    try:
        while pending or helpers:
            ready = sorted((n for n in pending if all(m in done for m in STAGES[n].needs)),
                           key=lambda n: -STAGES[n].cpu_s)  # the longest here
            # a cold stage goes to a helper when this process has another one to do
            for n in [r for r in ready if r in cold][1:]:
                if len(helpers) + 1 >= slots:
                    break
                helpers[n] = (_helper(n), time.monotonic())
                pending.remove(n)
                ready.remove(n)
            if bar is not None:
                bar.set_postfix_str(", ".join([*ready[:1], *helpers]))
            if ready:
                STAGES[ready[0]].run()
                pending.remove(ready[0])
                finish(ready[0])
                continue
            _wait_for_helper(helpers, finish)
    finally:
        for proc, _ in helpers.values():
            proc.kill()
            proc.wait()
        if bar is not None:
            bar.close()
    return time.perf_counter() - t0


def _wait_for_helper(helpers: dict[str, tuple[subprocess.Popen, float]],
                     finish: Callable[[str], None]) -> None:
    """Wait for the first helper to end; a helper that failed has its stage run here (where
    its error, if it is one, is raised with its own traceback)."""
    while True:
        for name, (proc, started) in list(helpers.items()):
            code = proc.poll()
            if code is None:
                if time.monotonic() - started > HELPER_TIMEOUT_S:
                    raise TimeoutError(f"compiling the kernels of stage {name!r} in a helper "
                                       f"process (pid {proc.pid}) took over "
                                       f"{HELPER_TIMEOUT_S:.0f} s")
                continue
            del helpers[name]
            if code != 0:
                STAGES[name].run()
            finish(name)
            return
        time.sleep(0.05)


def ensure_compiled(*names: str) -> None:
    """Called by the entry points before their first step with the stages they use (default:
    all): when some are not in the cache (the first run after an install or an upgrade),
    compile them now, on both cores, with a note and a progress bar on stderr, instead of a
    silent wait inside the first step. Once per process and set of stages."""
    _ensure(tuple(sorted(names or ALL_STAGES)))


@functools.cache
def _ensure(names: tuple[str, ...]) -> None:
    cold = cold_stages(names)
    if cold:
        print(f"compiling the numerical kernels ({', '.join(cold)}): once after an install "
              "or an upgrade (10-60 s)", file=sys.stderr)
        compile_kernels(names, progress=sys.stderr.isatty(), only_cold=True)


def main(argv: list[str] | None = None) -> int:
    """``python -m auv_formation.compile STAGE...``: compile the stages given (a helper of
    :func:`compile_kernels`), or all of them."""
    names = (sys.argv[1:] if argv is None else argv) or list(ALL_STAGES)
    for n in names:
        if n not in STAGES:
            print(f"compile: unknown stage {n!r} (one of {', '.join(STAGES)})",
                  file=sys.stderr)
            return 2
    for n in names:
        STAGES[n].run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
