"""Thrusters with a first-order lag: the observer integrates what the plant actually applies.

The plant passes each thruster's command through ``T f' = f_cmd - f`` and applies the mean
thrust of each step (plant_sim/thrusters.py, ``thrusters_step``). The controller runs the same
kernel on its own model of the plant's thruster state, so the input the observer integrates
from t_k is ``R(eta_k) M^-1 B f_lag,k``: step by step the plant's applied wrench, not the
wrench sent (docs/choices.md, "Thrusters")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from auv_formation.config import load_config, read_yaml
from auv_formation.engine import simulate
from auv_formation.event_controller import HOLD_ROWS
from auv_formation.scenario import build_scenario
from auv_formation.stepper import ControllerStepper
from plant_sim.model import kinematics
from plant_sim.thrusters import builtin_layout
from tests.conftest import ROOT
from tests.oracles import node_path

THR = ROOT / "config" / "thrusters.yaml"


def lagged_config(tmp_path: Path, tc: float, *overrides: str):
    """config/thrusters.yaml on the hover6 geometry with every thruster lagged by ``tc`` s."""
    data = read_yaml(THR)
    lay = builtin_layout("hover6")
    data["thrusters"].update(layout="lagged", layouts=[{"name": "lagged", "thrusters": [
        {"name": n, "position": [float(v) for v in p], "direction": [float(v) for v in d],
         "limit": 250.0, "time_constant": tc}
        for n, p, d in zip(lay.names, lay.position, lay.direction, strict=True)]}])
    path = tmp_path / f"lagged_{tc}.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_config(path, ["simulation.duration=2.0", *overrides])


def _node_path(cfg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nodes' objects one step at a time (tests/oracles.node_path): the poses after each
    step, what the observer integrated and what the plant applied (both as earth-frame inputs
    at eta_k, m/s^2, rad/s^2)."""
    sc = build_scenario(cfg)
    assert cfg.controller.pose == "measured"
    assert all(c.hold.shape[0] == HOLD_ROWS + cfg.controller.link_delay_steps
               for c in (ControllerStepper(sc.rows(i)) for i in range(sc.n)))
    run = node_path(cfg)
    mass = sc.params.mass_diag
    eta, thrust = run["eta"], run["thrust_applied"]
    applied = np.array([[kinematics(eta[k, i], thrust[k, i] / mass) for i in range(sc.n)]
                        for k in range(len(thrust))])
    return eta[1:], run["u_eq"], applied


@pytest.mark.parametrize(("tc", "overrides"), [
    (0.3, ()),
    (0.05, ()),
    (0.3, ("transport.delay_steps=3", "controller.link_delay_steps=3")),
], ids=["0.3s", "0.05s", "0.3s-delay3"])
def test_the_observer_integrates_what_the_lagged_thrusters_apply(
        tmp_path: Path, tc: float, overrides: tuple[str, ...]) -> None:
    cfg = lagged_config(tmp_path, tc, *overrides)
    etas, integrated, applied = _node_path(cfg)
    scale = np.abs(applied).max()
    assert scale > 0.05  # the transient asks for something
    np.testing.assert_allclose(integrated, applied, rtol=0, atol=1e-12 * scale)
    # the lag matters: the wrench sent is not what the plant applied
    sent = build_scenario(cfg)
    eng = simulate(cfg, progress=False, signals=("tau",))
    k = 20
    tau = eng.signals["tau"][k]
    mass = sent.params.mass_diag
    unlagged = np.array([kinematics(eng.eta[k, i], tau[i] / mass) for i in range(sent.n)])
    assert np.abs(unlagged - applied[k]).max() > 1e-3 * scale
    # the compiled engine runs the same steps as the node path
    np.testing.assert_allclose(eng.eta[1:len(etas) + 1], etas, rtol=0, atol=1e-9)


def test_without_a_lag_the_observer_input_is_the_wrench_sent(tmp_path: Path) -> None:
    """tc = 0: the applied wrench is B f of the allocation of the sent B f, the input the
    observer already integrated (to round-off)."""
    cfg = lagged_config(tmp_path, 0.0)
    _, integrated, applied = _node_path(cfg)
    np.testing.assert_allclose(integrated, applied, rtol=0,
                               atol=1e-12 * np.abs(applied).max())


def test_summary_of_a_stopped_run_with_thrusters_is_strict_json(tmp_path: Path) -> None:
    """A run that crosses a barrier (the clipped law, 50 N thrusters lagged 0.3 s: with the
    efficient design of config/thrusters.yaml 80 N no longer crosses) has no tail: its
    summary is strict JSON (null, never NaN) and still carries each follower's thruster
    figures over the steps it ran, within the limits."""
    import json
    from dataclasses import replace

    from auv_formation.metrics import run_metrics, summary_dict

    cfg = lagged_config(tmp_path, 0.3, "simulation.duration=10.0", "thrusters.law=clip")
    lay = [replace(t, limit=50.0) for t in cfg.thrusters.layouts[0].thrusters]
    cfg = replace(cfg, thrusters=replace(cfg.thrusters, layouts=(
        replace(cfg.thrusters.layouts[0], thrusters=tuple(lay)),)))
    r = simulate(cfg, progress=False)
    assert r.stop_reason is not None and r.steps_done < r.steps, r.stop_reason
    text = json.dumps(summary_dict(r, run_metrics(r)), allow_nan=False)
    doc = json.loads(text)
    assert doc["completed"] is False and doc["not_measured"]
    for f in doc["followers"]:
        assert f["tail_rms_e1"] == [None] * 5
        assert f["thrust_limit_N"] == [50.0] * 6
        assert 0.0 < max(f["thrust_peak_N"]) <= 50.0
        assert 0.0 < f["saturated_fraction"] <= 1.0
