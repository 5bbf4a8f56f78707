"""The compile stages: what each part of the project calls, for each kind of run
(:mod:`auv_formation.compile` runs them).

The kernels are compiled in *stages*, each the calls one part of the project makes:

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
"""


from __future__ import annotations

import functools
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

__all__ = ["ALL_STAGES", "FLAVOURED", "STAGES", "Stage", "flavoured", "kind_of"]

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
