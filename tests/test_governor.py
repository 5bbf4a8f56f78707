"""The reference governor and the thrusters' feasibility check (auv_formation/governor.py, the
kernel, and auv_formation/governor_plan.py):
the profile's promises (hypothesis), the kernel against the Python profile, the refusal at
load (one line, exit 2, naming the follower and the thrust limit), and a run whose law sees
the governed error while its records keep the true one."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_formation.cli import main
from auv_formation.config import ConfigError, load_config, read_yaml
from auv_formation.engine import simulate
from auv_formation.governor import governed_reference
from auv_formation.governor_plan import (
    peak,
    peak_acceleration,
    profile,
    reachable_peak,
    shortest_duration,
)
from auv_formation.scenario import build_scenario
from plant_sim.thrusters import builtin_layout
from tests.conftest import ROOT

THR = ROOT / "config" / "thrusters.yaml"


@settings(max_examples=150, deadline=None)
@given(d0=st.floats(-2.0, 2.0), v0=st.floats(-1.0, 1.0), a=st.floats(0.01, 2.0))
def test_profile_starts_at_the_error_ends_at_rest_and_respects_the_acceleration(
        d0: float, v0: float, a: float) -> None:
    T = shortest_duration(d0, v0, a)
    if d0 == 0.0 and v0 == 0.0:
        assert T == 0.0
        return
    d, dd, ddd = profile(d0, v0, T, np.array([0.0, T * (1 - 1e-12), T]))
    assert d[0] == pytest.approx(d0, abs=1e-12) and dd[0] == pytest.approx(v0, abs=1e-12)
    assert ddd[0] == pytest.approx(0.0, abs=1e-9 * (1 + abs(d0) / T**2 + abs(v0) / T))
    assert abs(d[1]) < 1e-6 * (1 + abs(d0)) and d[2] == 0.0 and dd[2] == 0.0
    t = np.linspace(0.0, T, 4001)
    # the duration is found on the exact peak acceleration: no sample exceeds a
    assert np.abs(profile(d0, v0, T, t)[2]).max() <= a * (1 + 1e-12)
    # no input with |acceleration| <= a does better than the physical bound
    assert peak(d0, v0, T) >= reachable_peak(d0, v0, a) * (1 - 1e-9)


@settings(max_examples=200, deadline=None)
@given(d0=st.floats(-2.0, 2.0), v0=st.floats(-1.0, 1.0), T=st.floats(0.05, 50.0))
def test_peak_and_peak_acceleration_are_exact(d0: float, v0: float, T: float) -> None:
    """The closed forms are the profile's maxima: never below any sample of a dense grid
    (a sampled maximum misses the peak between samples, and the governor would ask for
    more than its share), and the grid reaches them to its resolution."""
    t = np.linspace(0.0, T * (1 - 1e-15), 200001)
    d, _, ddd = profile(d0, v0, T, t)
    acc, D = peak_acceleration(d0, v0, T), peak(d0, v0, T)
    assert np.abs(ddd).max() <= acc * (1 + 1e-12) + 1e-300
    assert np.abs(d).max() <= D * (1 + 1e-12) + 1e-300
    assert acc <= np.abs(ddd).max() * (1 + 1e-8) + 1e-12
    assert D <= np.abs(d).max() * (1 + 1e-8) + 1e-12


@settings(max_examples=100, deadline=None)
@given(e=st.floats(-2.0, 2.0), w=st.floats(-1.0, 1.0), a=st.floats(0.01, 2.0))
def test_reachable_peak_is_what_a_bang_bang_input_reaches(e: float, w: float,
                                                          a: float) -> None:
    """Full braking from (e, w): the peak |e| of e + w t - sgn(w) a t^2 / 2 until rest."""
    stop = abs(w) / a
    t = np.linspace(0.0, stop, 20001)
    path = e + w * t - math.copysign(1.0, w) * a * t**2 / 2 if w else np.array([e])
    assert reachable_peak(e, w, a) == pytest.approx(np.abs(path).max(), rel=1e-6, abs=1e-9)


def test_kernel_reference_equals_the_profile() -> None:
    sc = build_scenario(load_config(THR))
    act = sc.thruster_rows()[1]
    ref, d = np.zeros((3, 5)), np.zeros(5)
    x0, x0d, x0dd = np.full(5, 1.0), np.full(5, 2.0), np.full(5, 3.0)
    from plant_sim.thrusters import A_GOV_D0, A_GOV_T, A_GOV_V0

    for t in (0.0, 0.37, 2.5, 7.9, 1e3):
        on = governed_reference(act, t, x0, x0d, x0dd, ref, d)
        assert on == bool(np.any(t < act[A_GOV_T, :5]))
        for j in range(5):
            p = profile(act[A_GOV_D0, j], act[A_GOV_V0, j], act[A_GOV_T, j], t)
            np.testing.assert_allclose([ref[0, j] - 1.0, ref[1, j] - 2.0, ref[2, j] - 3.0, d[j]],
                                       [p[0], p[1], p[2], p[0]], rtol=1e-12, atol=1e-12)


def test_law_sees_the_governed_error_records_keep_the_true_one() -> None:
    cfg = load_config(THR, ["simulation.duration=0.2"])
    r = simulate(cfg, progress=False, signals=("e1", "e2"))
    e1_0 = np.array([f.initial_error for f in cfg.followers])
    np.testing.assert_allclose(r.signals["e1"][0], e1_0, atol=1e-12)  # true error
    np.testing.assert_allclose(r.signals["e2"][0], 0.0, atol=1e-9)  # the law's starts at 0


def _weak_config(tmp_path: Path, limit: float, law: str) -> Path:
    """config/thrusters.yaml on the hover6 geometry with every thruster limited to
    ``limit`` N (a user layout)."""
    data = read_yaml(THR)
    lay = builtin_layout("hover6")
    data["thrusters"].update(layout="weak", law=law, layouts=[{"name": "weak", "thrusters": [
        {"name": n, "position": [float(v) for v in p], "direction": [float(v) for v in d],
         "limit": limit} for n, p, d in zip(lay.names, lay.position, lay.direction,
                                            strict=True)]}])
    path = tmp_path / "weak.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(("limit", "law", "words"), [
    (100.0, "governor", ["reference governor", "100 N"]),
    # no input keeps auv2 inside: named before the governor's rule for auv1
    (40.0, "governor", ["cannot be kept inside", "auv2", "40 N", "kappa1 = 1"]),
    (40.0, "clip", ["cannot be kept inside", "auv2", "40 N", "kappa1 = 1"]),
])
def test_infeasible_initial_state_is_refused_at_load(
        tmp_path: Path, limit: float, law: str, words: list[str],
        capsys: pytest.CaptureFixture[str]) -> None:
    """The paper's follower 2 starts at rest 0.3 m ahead of a leader doing 0.4 m/s: with
    40 N thrusters no input keeps it inside kappa1 = 1 m (it falls 1.24 m behind before it
    matches the speed); with 100 N it can, but not on the governor's share."""
    path = _weak_config(tmp_path, limit, law)
    with pytest.raises(ConfigError):
        load_config(path)
    rc = main(["simulate", str(path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1, err
    m = re.search(r"followers\[(\d)\]\.initial_error\[\d\] = ", err)
    assert m, err
    assert f"follower auv{int(m.group(1)) + 1}" in err  # the key and the name agree
    for w in words:
        assert w in err, err


def test_clip_law_admits_what_the_physics_admits(tmp_path: Path) -> None:
    """With 100 N the whole thrust can do it: the clipped law is allowed to try."""
    load_config(_weak_config(tmp_path, 100.0, "clip"))


def test_bad_thrusters_sections_are_one_line_errors() -> None:
    for over, key in ((["thrusters.layout=nope"], "thrusters.layout"),
                      (["thrusters.budget=1.5"], "thrusters.budget"),
                      (["transport.mode=channels"], "transport.mode"),
                      (["thrusters.per_follower=[hover6]"], "thrusters.per_follower")):
        with pytest.raises(ConfigError) as ei:
            load_config(THR, over)
        assert str(ei.value).startswith(key), str(ei.value)


def test_the_governor_kernel_module_holds_only_kernels() -> None:
    """The compiled cache is keyed on every kernel module's source: the governor's plan
    (durations, peaks, feasibility; plain Python) lives outside them, so editing it
    recompiles nothing, and the kernel module holds only compiled functions."""
    import ast

    from plant_sim.jit import KERNEL_MODULES

    tree = ast.parse((ROOT / "auv_formation" / "governor.py").read_text())
    funcs = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert funcs, "the kernel module has its kernel"
    plain = [f.name for f in funcs
             if not any(isinstance(d, ast.Name) and d.id == "kernel" for d in f.decorator_list)]
    assert plain == []
    assert "auv_formation/governor.py" in KERNEL_MODULES
    assert "auv_formation/governor_plan.py" not in KERNEL_MODULES
    plan = ast.parse((ROOT / "auv_formation" / "governor_plan.py").read_text())
    assert not any(isinstance(n, ast.ImportFrom) and n.module == "plant_sim.jit"
                   for n in ast.walk(plan))  # no compiled code in the plan


def test_a_governor_refusal_names_the_budget_that_would_admit_it(tmp_path: Path) -> None:
    """With 100 N thrusters the whole thrust can keep the paper's followers inside, the
    governor's half cannot: the refusal names the smallest budget that admits the follower
    (to 0.01) and the clipped law; that budget admits it, 0.02 less does not."""
    path = _weak_config(tmp_path, 100.0, "governor")
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    msg = str(exc.value)
    key = msg.split(" = ")[0]
    m = re.search(r"thrusters\.budget >= ([0-9.]+) would admit it", msg)
    assert m, msg
    assert "thrusters.law: clip" in msg
    # and why the clipped law is offered: the whole thrust, not the governor's share, admits it
    assert msg.endswith("thrusters.law: clip runs it without the governor's guarantee (the "
                        "whole thrust can keep it inside)"), msg
    need = float(m.group(1))
    assert 0.5 < need <= 0.9
    try:
        load_config(path, [f"thrusters.budget={need}"])
    except ConfigError as other:  # another follower may still need more: not this one
        assert str(other).split(" = ")[0] != key, str(other)
    with pytest.raises(ConfigError) as less:
        load_config(path, [f"thrusters.budget={need - 0.02:.2f}"])
    assert str(less.value).split(" = ")[0] == key


@pytest.mark.parametrize("budget", [0.5, 0.8])
def test_the_pitch_reference_asks_its_share_of_the_guaranteed_pitch_moment(
        budget: float) -> None:
    """The paper's followers start with a pitch error (0.1 and 0.05 rad) and a leader that
    does not pitch: the governed pitch reference's largest moment, m_q max |d_ddot|, is the
    budget's share of the pitch side c_theta of the layout's guaranteed wrench box, no more
    (the duration is the shortest that keeps inside it) and no less; with v0 = 0 the quintic's
    peak |d_ddot| is (10 / sqrt 3) |d0| / T^2, so T = sqrt(10 |d0| m_q / (sqrt 3 budget
    c_theta)). And the allocation gives that moment exactly (kills the sampled mutant
    ``channel_budget`` 22 of docs/mutation.md, sample 4: ``share / c_theta / m_q``)."""
    from plant_sim.thruster_layout import A_GOV_D0, A_GOV_T, A_GOV_V0
    from plant_sim.thrusters import allocate, inscribed_box, pack, thruster_wrench

    cfg = load_config(THR, ["simulation.duration=0.1", f"thrusters.budget={budget}"])
    sc = build_scenario(cfg)
    m_q = float(cfg.model.mass_diag[3])
    lay = builtin_layout("hover6")
    c_theta = float(inscribed_box(lay)[3])
    assert c_theta == pytest.approx(181.818, rel=1e-5)  # 5/11 of the pitch pair's 1.6 F = 400 N m
    for i, f in enumerate(cfg.followers):
        d0, v0, T = (float(sc.act[i, row, 3]) for row in (A_GOV_D0, A_GOV_V0, A_GOV_T))
        assert d0 == f.initial_error[3] != 0.0 and v0 == 0.0
        by_hand = math.sqrt(10.0 * abs(d0) * m_q / (math.sqrt(3.0) * budget * c_theta))
        assert T == pytest.approx(by_hand, rel=1e-9), (f.name, T, by_hand)
        t = np.linspace(0.0, T, 20001)
        moment = m_q * np.abs(profile(d0, v0, T, t)[2]).max()
        assert moment == pytest.approx(budget * c_theta, rel=1e-6), (f.name, moment)
        act = pack(lay)
        tau = np.array([0.0, 0.0, 0.0, moment, 0.0])
        thrust, out = np.zeros(act.shape[1]), np.zeros(5)
        assert allocate(act, tau, thrust) == 0  # inside the box: B+ tau, no iteration
        thruster_wrench(act, thrust, out)
        np.testing.assert_allclose(out, tau, atol=1e-9 * moment)
