"""The compiled loop against the per-vehicle path the ROS nodes take, and the JIT against plain
Python: one copy of the maths must give one set of numbers, whichever way it is called."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auv_formation.accumulators import Accumulators
from auv_formation.engine import simulate, simulate_metrics
from auv_formation.metrics import run_metrics
from plant_sim.jit import KERNEL_MODULES
from tests.conftest import ROOT, paper_config
from tests.oracles import node_path

CASES = [
    ("simulation.duration=3.0",),
    ("simulation.duration=2.0", "transport.mode=channels"),
    ("simulation.duration=2.0", "transport.drop_probability=0.3", "transport.delay_steps=3",
     "transport.seed=11"),
    ("simulation.duration=2.0", "transport.mode=channels", "transport.drop_probability=0.2",
     "transport.delay_steps=2", "simulation.plant_substeps=3", "observer.kind=ftdo"),
    ("simulation.duration=1.0", "trigger.mode=synchronous", "observer.kind=fdo",
     "controller.vd_dot=backward"),
    ("simulation.duration=2.0", "sensors.pose_noise_std=[0.01, 0.01, 0.01, 0.0087, 0.0087]",
     "sensors.seed=5"),
    ("simulation.duration=2.0", "sensors.pose_noise_std=0.01", "controller.pose=estimate"),
    # the designs beyond the paper (docs/choices.md)
    ("simulation.duration=2.0", "observer.switch=implicit", "trigger.mode=integral",
     "controller.hold=0.1", "trigger.tolerance=0.0005"),
    ("simulation.duration=2.0", "observer.switch=implicit", "trigger.mode=vector",
     "trigger.dwell_steps=3", "trigger.tolerance=0.0005"),
    ("simulation.duration=2.0", "observer.switch=implicit", "trigger.mode=dynamic",
     "controller.hold=0.1", "trigger.tolerance=0.0005", "trigger.lam=2.0", "trigger.theta=0.5",
     "trigger.eta0=0.1"),
    ("simulation.duration=2.0", "observer.switch=implicit", "trigger.mode=lyapunov",
     "controller.hold=0.1", "trigger.tolerance=0.0005", "transport.delay_steps=5",
     "controller.link_delay_steps=5", "transport.drop_probability=0.2", "transport.seed=3"),
    ("simulation.duration=2.0", "observer.switch=implicit", "trigger.mode=time",
     "controller.pose=estimate", "sensors.pose_noise_std=0.01"),
    # the trigger's low-pass against pose noise (trigger.filter): a whole-message rule, and
    # the paper's per-channel rule fed the filtered u_bar and e2
    ("simulation.duration=2.0", "observer.switch=implicit", "trigger.mode=integral",
     "controller.hold=0.1", "trigger.tolerance=0.01", "trigger.filter=0.1",
     "sensors.pose_noise_std=[0.01, 0.01, 0.01, 0.0087, 0.0087]", "sensors.seed=4"),
    ("simulation.duration=2.0", "trigger.filter=0.05", "sensors.pose_noise_std=0.01",
     "controller.pose=estimate", "transport.mode=channels"),
    ("simulation.duration=2.0", "followers[1].initial_velocity=[6, 0, 0, 0, 0]"),  # stops
]


@pytest.mark.parametrize("steppers", [True, False], ids=["steppers", "wrappers"])
@pytest.mark.parametrize("overrides", CASES, ids=lambda c: ",".join(c[1:]) or "paper")
def test_compiled_loop_equals_the_node_path(overrides: tuple[str, ...], steppers: bool) -> None:
    cfg = paper_config(*overrides)
    r = simulate(cfg, progress=False)
    ref = node_path(cfg, steppers)
    k = r.steps_done
    assert ref["fired"].shape[0] >= k
    np.testing.assert_array_equal(r.fired[:k], ref["fired"][:k])
    np.testing.assert_array_equal(r.eta[:k + 1], ref["eta"][:k + 1])
    np.testing.assert_array_equal(r.u_eq[:k], ref["u_eq"][:k])
    np.testing.assert_array_equal(r.delivered, ref["delivered"])
    assert r.link_dropped == ref["dropped"]
    if "transport.drop_probability=0.3" in overrides:
        assert 0 < r.link_dropped < r.link_offered  # the link really drops
    if any(o.startswith("sensors.pose_noise_std") for o in overrides):
        noise = r.signals["x_tilde"][1:] + r.x_hat[1:] - r.eta[1:-1]  # measured - true
        assert 0.005 < np.std(noise[..., 0]) < 0.02  # 1 cm noise really reaches the graph


def test_a_barrier_crossing_stops_at_the_same_step_on_both_paths() -> None:
    cfg = paper_config(*CASES[-1])
    r = simulate(cfg, progress=False)
    assert r.stop_reason is not None and "barrier crossed" in r.stop_reason
    assert r.steps_done == node_path(cfg)["fired"].shape[0] - 1


def test_accumulated_metrics_equal_the_metrics_of_the_arrays() -> None:
    cfg = paper_config("simulation.duration=20.0")
    full = run_metrics(simulate(cfg, progress=False), cfg.metrics.observer_band_x,
                       cfg.metrics.observer_band_v, cfg.metrics.tail_fraction)
    acc = simulate_metrics([cfg]).followers[0]
    for a, b in zip(full, acc, strict=True):
        assert a.channel_updates == b.channel_updates
        assert a.wrench_messages == b.wrench_messages
        assert a.constraint_violations == b.constraint_violations
        assert a.min_inter_event_s == b.min_inter_event_s
        assert a.observer_settling_x_s == b.observer_settling_x_s
        assert a.observer_settling_v_s == b.observer_settling_v_s
        for key in ("tail_rms_e1", "max_abs_e1_over_kappa", "max_abs_e2_over_kappa",
                    "min_margin_e1", "min_margin_e2", "observer_tail_rms_v", "tail_rms_e1_true"):
            np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=1e-12,
                                       err_msg=key)


def test_batch_groups_equal_single_runs_and_stop_alone() -> None:
    ok = paper_config("simulation.duration=2.0")
    broken = paper_config("simulation.duration=2.0",
                          "followers[1].initial_velocity=[6, 0, 0, 0, 0]")
    bm = simulate_metrics([ok, broken, ok])
    single = simulate_metrics([ok])
    assert bm.steps_done[0] == bm.steps_done[2] == ok.simulation.steps
    assert bm.steps_done[1] < ok.simulation.steps and "barrier" in bm.stop_reasons[1]
    for g in (0, 2):
        for a, b in zip(bm.followers[g], single.followers[0], strict=True):
            assert a.channel_updates == b.channel_updates
            assert a.tail_rms_e1 == b.tail_rms_e1


def test_a_batch_mixing_trigger_families_equals_single_runs() -> None:
    """Rows of one batch may use any trigger mode: whole-message rules beside the paper's
    per-channel rule and time-triggered control (the observer and the law options shared)."""
    common = ("simulation.duration=3.0", "observer.switch=implicit", "controller.hold=0.1",
              "trigger.tolerance=0.0005")
    cfgs = [paper_config(*common, f"trigger.mode={m}")
            for m in ("integral", "switching", "lyapunov", "time", "dynamic", "vector")]
    bm = simulate_metrics(cfgs)
    for g, cfg in enumerate(cfgs):
        single = simulate_metrics([cfg])
        for a, b in zip(bm.followers[g], single.followers[0], strict=True):
            assert a.channel_updates == b.channel_updates
            assert a.wrench_messages == b.wrench_messages
            assert a.tail_rms_e1 == b.tail_rms_e1


def test_accumulators_start_empty() -> None:
    a = Accumulators(3)
    assert a.fa.shape == (3, 7, 5) and a.ia.shape == (3, 7, 5) and a.counts.sum() == 0


_SCRIPT = """
import json, sys
import numpy as np
from tests.conftest import paper_config
from auv_formation.engine import simulate
cfg = paper_config("simulation.duration=0.6", *sys.argv[1:])
r = simulate(cfg, progress=False)
print(json.dumps({"fired": r.fired.astype(int).tolist(), "eta": r.eta.tolist()}))
"""


@pytest.mark.parametrize("overrides", [(), ("transport.mode=channels",
                                            "transport.drop_probability=0.3",
                                            "transport.delay_steps=2"),
                                       ("observer.switch=implicit", "trigger.mode=integral",
                                        "controller.hold=0.1", "trigger.tolerance=0.0005",
                                        "transport.delay_steps=2",
                                        "controller.link_delay_steps=2"),
                                       ("observer.switch=implicit", "trigger.mode=lyapunov",
                                        "controller.hold=0.1", "trigger.tolerance=0.0005")])
def test_the_same_source_runs_without_the_jit(overrides: tuple[str, ...]) -> None:
    """NUMBA_DISABLE_JIT=1 runs every kernel as plain Python: same decisions, same states to
    rounding (numpy's scalar functions may differ from libm's in the last bit)."""
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", _SCRIPT, *overrides], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=300, check=True)
    plain = json.loads(out.stdout)
    r = simulate(paper_config("simulation.duration=0.6", *overrides), progress=False)
    np.testing.assert_array_equal(np.array(plain["fired"], dtype=bool), r.fired)
    np.testing.assert_allclose(np.array(plain["eta"]), r.eta, rtol=0, atol=1e-9)


def test_every_module_with_kernels_is_in_the_cache_digest() -> None:
    """The cache directory is named after the kernel modules' sources; a module missing from
    the list could leave stale compiled code in the cache."""
    found = set()
    for path in [*ROOT.glob("plant_sim/**/*.py"), *ROOT.glob("auv_formation/**/*.py")]:
        text = path.read_text()
        if re.search(r"^@(kernel|inline_kernel|parallel_kernel)\b", text, re.M):
            found.add(str(path.relative_to(ROOT)))
    assert found <= set(KERNEL_MODULES), sorted(found - set(KERNEL_MODULES))
    assert all(Path(ROOT, m).exists() for m in KERNEL_MODULES)
