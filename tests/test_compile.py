"""The compile stages of :mod:`auv_formation.compile`: each command's stages compile every
kernel it then calls (its first step loads them all from the cache and compiles nothing), a
stage in the cache is seen as warm, and stages run after the stages they need."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from auv_formation.compile import ALL_STAGES, STAGES, stage_order
from plant_sim.jit import jit_enabled
from tests.conftest import ROOT

needs_jit = pytest.mark.skipif(not jit_enabled(), reason="nothing compiles without the JIT")

# Runs a command in a process with an empty cache and counts, per numba dispatcher, the
# versions compiled because the cache had none (numba's own counters) after the command's
# ensure_compiled returned: what its stages missed.
_MISSES = r"""
import gc, json, sys
from numba.core.dispatcher import Dispatcher
sys.path.insert(0, {root!r})
import auv_formation.compile as C

def misses():
    return {{d.py_func.__qualname__: sum(d.stats.cache_misses.values())
             for d in gc.get_objects() if isinstance(d, Dispatcher)}}

seen = {{}}
ensure = C.ensure_compiled

def ensure_then_count(*names):
    ensure(*names)
    seen["names"] = list(names)
    seen["before"] = misses()

C.ensure_compiled = ensure_then_count
seen["before"] = misses()
{body}
after = misses()
print(json.dumps({{"names": seen.get("names"),
                   "compiled": {{k: n - seen["before"].get(k, 0) for k, n in after.items()
                                if n > seen["before"].get(k, 0)}}}}))
"""

_COMMANDS = {
    # `auv-formation simulate config/paper.yaml`: its first steps (main() of the CLI)
    "simulate": "from auv_formation.cli import main\n"
                "assert main(['simulate', 'config/paper.yaml', '--steps', '2',"
                " '--no-progress']) == 0",
    # the same on real thrusters (the allocation and the governor inside the loop)
    "simulate-thrusters": "from auv_formation.cli import main\n"
                          "assert main(['simulate', 'config/thrusters.yaml', '--steps', '2',"
                          " '--no-progress']) == 0",
    # a whole-message trigger mode (config/efficient.yaml's integral): the twins of that family
    "simulate-message": "from auv_formation.cli import main\n"
                        "assert main(['simulate', 'config/efficient.yaml', '--steps', '2',"
                        " '--no-progress']) == 0",
    # a sweep over modes of both families: its check of step 0 and its batches run the
    # kernels of both (mixed), compiled by its ensure_compiled
    "sweep": "import sys, tempfile\nfrom auv_formation.cli import main\n"
             "assert main(['sweep', 'config/paper.yaml', '--out', tempfile.mkdtemp(),"
             " '--steps', '2', '--grid', '1', '--tolerance-grid', '1',"
             " '--modes', 'switching,vector', '--no-progress']) == 0",
    # the node processes of `launch` after the launcher's ensure_compiled: the plant node's
    # Plant and each follower's steppers, as tests/oracles.py runs them, both transports
    "nodes": "from auv_formation.compile import ensure_compiled\n"
             "from tests.conftest import paper_config\n"
             "from tests.oracles import node_path\n"
             "ensure_compiled('plant', 'follower', 'plant_full', 'follower_full')\n"
             "node_path(paper_config('simulation.duration=0.03'), steppers=True)\n"
             "node_path(paper_config('simulation.duration=0.03', 'transport.mode=channels',"
             " 'transport.drop_probability=0.2', 'transport.delay_steps=1'), steppers=True)",
}


def _run(code: str, cache: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    env.pop("NUMBA_DISABLE_JIT", None)
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=1800, check=False)


def test_stage_order_puts_needs_first_and_refuses_unknown_names() -> None:
    assert stage_order(["engine"]) == ["plant_loop", "follower", "engine"]
    assert stage_order(["replay", "engine"]) == ["follower", "replay", "plant_loop", "engine"]
    assert stage_order(ALL_STAGES) == list(ALL_STAGES)
    for name in ALL_STAGES:
        order = stage_order([name])
        assert all(order.index(m) < order.index(name) for m in STAGES[name].needs)
    with pytest.raises(ValueError, match="unknown compile stage 'engin'"):
        stage_order(["engin"])


@needs_jit
@pytest.mark.timeout(3600)
@pytest.mark.parametrize("command", sorted(_COMMANDS))
def test_a_command_compiles_nothing_after_its_stages(command: str, tmp_path: Path) -> None:
    """From an empty cache, a command's ensure_compiled compiles its stages (``simulate``:
    engine and kinematics, and the plant and follower stages they need; the nodes: plant and
    follower); after it returns, the command's own steps compile nothing: every kernel they
    call is loaded from the cache."""
    out = _run(_MISSES.format(root=str(ROOT), body=_COMMANDS[command]), tmp_path / "cache")
    assert out.returncode == 0, out.stderr[-3000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["names"], "the command did not call ensure_compiled"
    assert got["compiled"] == {}, got


@needs_jit
def test_cold_stages_reads_the_cache(tmp_path: Path) -> None:
    """A stage is cold in an empty cache and warm once compiled (by another process)."""
    code = ("import json\nfrom auv_formation.compile import cold_stages, compile_kernels\n"
            "before = cold_stages(['kinematics'])\ncompile_kernels(['kinematics'])\n"
            "print(json.dumps(before))")
    first = _run(code, tmp_path)
    assert first.returncode == 0, first.stderr[-3000:]
    assert json.loads(first.stdout.strip().splitlines()[-1]) == ["kinematics"]
    second = _run(code, tmp_path)
    assert json.loads(second.stdout.strip().splitlines()[-1]) == []


def test_one_predicate_chooses_the_kernels_of_every_caller() -> None:
    """``kernel_kind`` is the one choice of twins: the compile stages (``kind_of`` of a
    configuration), the controller's stepper and the Plant (its plant-level half) agree on
    every kind of run, and the loop and the control row of each kind are its twins."""
    from auv_formation.compile import flavoured, kind_of
    from auv_formation.config import load_config
    from auv_formation.event_controller import (
        KIND_CHANNEL,
        KIND_FULL,
        KIND_MESSAGE,
        KIND_MIXED,
        control_row_for,
        kernel_kind,
    )
    from auv_formation.lockstep import loop_for, run_steps_channel
    from auv_formation.scenario import build_scenario
    from auv_formation.stepper import ControllerStepper
    from auv_formation.triggers.registry import MODE_CODES
    from plant_sim.jit import serial_twin
    from plant_sim.plant import plain_plant
    from tests.conftest import paper_config

    s, v = MODE_CODES["switching"], MODE_CODES["vector"]
    assert kernel_kind(True, False, [s, s], False) == KIND_CHANNEL
    assert kernel_kind(True, False, [v], False) == kernel_kind(True, False, [v], True) == \
        KIND_MESSAGE
    assert kernel_kind(True, False, [s, v], False) == KIND_MIXED
    assert kernel_kind(True, False, [s], True) == KIND_MIXED  # the channel twin has no hold
    assert kernel_kind(False, False, [s], False) == kernel_kind(True, True, [v], False) == \
        KIND_FULL
    assert loop_for(KIND_CHANNEL, parallel=True) is run_steps_channel
    assert loop_for(KIND_CHANNEL, parallel=False) is serial_twin(run_steps_channel)
    for overrides, kind in [((), KIND_CHANNEL), (("trigger.mode=integral",), KIND_MESSAGE),
                            (("controller.hold=0.1",), KIND_MIXED),
                            (("transport.mode=channels",), KIND_FULL),
                            (("config/thrusters.yaml",), KIND_FULL)]:
        cfg = (load_config(ROOT / overrides[0]) if overrides[:1] == ("config/thrusters.yaml",)
               else paper_config(*overrides))
        sc = build_scenario(cfg)
        assert kind_of(cfg) == kind, overrides
        stepper = ControllerStepper(sc.rows(0))
        assert stepper.kind == kind and stepper._row is control_row_for(kind)
        assert plain_plant(sc.transport == "wrench", sc.act is not None) == (kind != KIND_FULL)
        assert flavoured(("follower", "engine"), [cfg]) == (
            ("follower", "engine") if kind == KIND_CHANNEL
            else (f"follower_{kind}", f"engine_{kind}"))
    both = [paper_config(), paper_config("trigger.mode=vector")]
    assert kind_of(*both) == KIND_MIXED
    assert flavoured(("batch",), both, together=True) == ("batch_mixed",)
    assert flavoured(("batch",), both) == ("batch", "batch_message")


def test_a_kind_that_covers_a_run_gives_its_numbers() -> None:
    """The stand-ins of a trigger family's twins are never reached: the paper scenario run
    with the kernels of both families (``mixed``, a sweep's) gives the same numbers as with
    its own (``channel``), and a kind that does not cover a run is refused."""
    import numpy as np

    from auv_formation.engine import simulate
    from tests.conftest import paper_config

    cfg = paper_config("simulation.duration=2.0")
    own, mixed = simulate(cfg, progress=False), simulate(cfg, progress=False, kind="mixed")
    assert np.array_equal(own.eta, mixed.eta) and np.array_equal(own.fired, mixed.fired)
    for name in own.signals:
        assert np.array_equal(own.signals[name], mixed.signals[name], equal_nan=True), name
    with pytest.raises(ValueError, match="cannot run"):
        simulate(cfg, progress=False, kind="message")
