"""Closed loop: the paper scenario against the paper's claims and the theory's invariants."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from auv_formation.cli import main
from auv_formation.config import load_config
from auv_formation.engine import simulate
from auv_formation.metrics import run_metrics
from auv_formation.scenario import build_scenario
from tests.conftest import PAPER, paper_config, paper_run


@pytest.fixture(scope="module")
def paper_metrics():
    r = paper_run()
    return r, run_metrics(r)


def test_paper_scenario_completes_without_constraint_violation(paper_metrics) -> None:
    r, ms = paper_metrics
    assert r.steps_done == 30000 and r.stop_reason is None
    assert r.violations == []
    for m in ms:
        assert m.constraint_violations == 0
        assert max(m.max_abs_e1_over_kappa) < 1 and max(m.max_abs_e2_over_kappa) < 1
        assert min(m.min_margin_e1) > 0 and min(m.min_margin_e2) > 0
    assert np.isfinite(r.eta).all() and np.isfinite(r.signals["u_eq"]).all()


def test_paper_tail_error_is_inside_the_one_percent_band(paper_metrics) -> None:
    _, ms = paper_metrics
    for m in ms:
        assert all(v < 0.01 for v in m.tail_rms_e1), (m.name, m.tail_rms_e1)


def test_paper_update_reduction_is_in_the_papers_neighbourhood(paper_metrics) -> None:
    """Table 1 reports 72.9-82.4 % per channel; our reference run gives 70.1-83.0 %."""
    _, ms = paper_metrics
    for m in ms:
        for j, red in enumerate(m.reduction_pct):
            assert 60.0 <= red <= 92.0, (m.name, j, red)
        # a wrench carries all five channels: it is sent more often than any one channel
        assert m.wrench_messages >= max(m.channel_updates)
        assert m.wrench_messages <= sum(m.channel_updates)


def test_no_zeno_inter_event_interval_never_below_one_step(paper_metrics) -> None:
    r, ms = paper_metrics
    for m in ms:
        assert all(v is not None and v >= r.dt - 1e-12 for v in m.min_inter_event_s)
        assert all(v is not None and v >= r.dt for v in m.median_inter_event_s)


def test_time_triggered_baseline_updates_every_step() -> None:
    r = simulate(paper_config("trigger.mode=time", "simulation.duration=20.0"), progress=False)
    for m in run_metrics(r):
        assert m.channel_updates == [2000] * 5
        assert m.wrench_messages == 2000
        assert m.reduction_pct == [0.0] * 5
    assert r.violations == []


def test_first_step_fires_every_channel() -> None:
    r = simulate(paper_config("simulation.duration=1.0"), progress=False)
    assert r.fired[0].all()
    assert r.sent[0].all()


def test_followers_together_equal_followers_alone() -> None:
    """Vectorising across followers changes nothing: the ROS nodes run one follower each."""
    cfg = paper_config("simulation.duration=5.0")
    both = simulate(cfg, progress=False)
    sc = build_scenario(cfg)
    for i in range(sc.n):
        alone = simulate(sc.rows(i), progress=False)
        np.testing.assert_array_equal(alone.fired[:, 0], both.fired[:, i])
        np.testing.assert_allclose(alone.eta[:, 0], both.eta[:, i], rtol=0, atol=1e-12)
        np.testing.assert_allclose(alone.signals["u_eq"][:, 0], both.signals["u_eq"][:, i],
                                   rtol=0, atol=1e-12)


def test_sixty_four_followers_are_practical() -> None:
    base = load_config(PAPER)
    offs = [f"{{name: f{i}, offset: [{3 * np.cos(i):.3f}, {3 * np.sin(i):.3f}, {i % 4}, 0, 0],"
            f" kappa1: 2.0, kappa2: 2.0, initial_error: [0.3, -0.2, 0.1, 0.05, 0.05]}}"
            for i in range(64)]
    cfg = load_config(PAPER, ["followers=[" + ", ".join(offs) + "]", "simulation.duration=5.0"])
    assert len(cfg.followers) == 64 and base.simulation.dt == cfg.simulation.dt
    r = simulate(cfg, progress=False, signals=("e1", "e2"))
    assert r.steps_done == 500 and r.violations == []
    assert r.fired.shape == (500, 64, 5)


def test_channels_transport_is_close_to_wrench_transport() -> None:
    """Holding u_eq instead of the body wrench changes counts and errors only slightly."""
    w = run_metrics(paper_run("simulation.duration=60.0"))
    c = run_metrics(paper_run("simulation.duration=60.0", "transport.mode=channels"))
    for mw, mc in zip(w, c, strict=True):
        tot_w, tot_c = sum(mw.channel_updates), sum(mc.channel_updates)
        assert abs(tot_w - tot_c) / tot_w < 0.03, (tot_w, tot_c)
        assert max(mc.tail_rms_e1) < 0.01


def test_broken_barrier_stops_with_a_message_or_saturates_without_nan() -> None:
    """An unmeasured 6 m/s initial surge: the estimate v_hat reaches it before the controller
    brakes, so |e2| crosses kappa2 = 1 of follower 2 (a violation the theory excludes only
    for admissible initial states)."""
    broken = ("followers[1].initial_velocity=[6, 0, 0, 0, 0]", "simulation.duration=10.0")
    stop = simulate(paper_config(*broken), progress=False)
    assert stop.stop_reason is not None and "barrier crossed" in stop.stop_reason
    v = stop.violations[0]
    assert (v.follower, v.channel, v.error) == ("auv2", 0, 2)
    assert v.step == stop.steps_done and abs(v.value) >= v.kappa == 1.0
    assert np.isfinite(stop.signals["u_bar"][: stop.steps_done + 1]).all()
    sat = simulate(paper_config(*broken, "controller.on_violation=saturate"), progress=False)
    assert sat.stop_reason is None and sat.steps_done == 1000
    assert len(sat.violations) > 0 and sat.violations[0] == v
    for name in ("u_bar", "u_eq", "e2", "tau"):
        assert np.isfinite(sat.signals[name]).all(), name
    # it recovers: the last second is back inside both barriers
    m = run_metrics(sat)[1]
    assert m.constraint_violations == len([w for w in sat.violations if w.follower == "auv2"])
    assert np.all(np.abs(sat.signals["e2"][-100:, 1]) < 1.0)


def test_summary_json_has_the_promised_shape(tmp_path: Path) -> None:
    out = tmp_path / "s.json"
    rc = main(["simulate", str(PAPER), "--steps", "500", "--summary-json", str(out),
               "--no-progress"])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["steps"] == 500 and doc["dt"] == 0.01
    assert doc["trigger"] == "switching" and doc["observer"] == "rsdaso"
    assert [f["name"] for f in doc["followers"]] == ["auv1", "auv2"]
    for f in doc["followers"]:
        for key in ("channel_updates", "tail_rms_e1", "max_abs_e1_over_kappa",
                    "max_abs_e2_over_kappa", "min_inter_event_s"):
            assert len(f[key]) == 5, key
        assert all(isinstance(u, int) for u in f["channel_updates"])
        assert isinstance(f["wrench_messages"], int)
        assert isinstance(f["constraint_violations"], int)
        assert all(isinstance(v, float) for v in f["tail_rms_e1"])


def test_batch_rows_equal_individual_runs_across_trigger_modes() -> None:
    """A batch (scenarios stacked as rows, one mode per row) gives each scenario's own run."""
    from auv_formation.engine import simulate_batch

    modes = ("switching", "relative", "fixed", "synchronous", "time")
    cfgs = [paper_config("simulation.duration=4.0", f"trigger.mode={m}", "trigger.s1=0.02")
            for m in modes]
    batch, slices = simulate_batch(cfgs, progress=False)
    assert batch.trigger == "mixed" and batch.fired.shape == (400, 10, 5)
    for cfg, sl in zip(cfgs, slices, strict=True):
        alone = simulate(cfg, progress=False)
        np.testing.assert_array_equal(batch.fired[:, sl], alone.fired)
        np.testing.assert_allclose(batch.signals["e1"][:, sl], alone.signals["e1"],
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.eta[:, sl], alone.eta, rtol=0, atol=1e-12)


def test_batch_refuses_scenarios_that_cannot_share_a_run() -> None:
    from auv_formation.engine import simulate_batch

    with pytest.raises(ValueError, match="'observer'"):
        simulate_batch([paper_config("simulation.duration=1.0"),
                        paper_config("simulation.duration=1.0", "observer.kind=fdo")])
