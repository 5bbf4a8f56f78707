"""A run stopped by the law's governed bound says so, in the engine and in the words the ROS
plant uses (auv_formation/crossings.py; docs/choices.md, "Thrusters").

While the reference governor runs the law keeps ``|e1 - d| < kappa1 - D``; a realistic Monte
Carlo draw (seed 0 of config/realistic.yaml with the default governor room, 5 % of kappa1,
instead of the preset's: 2 cm pose noise) leaves that bound at step 32 with ``|e1|`` far
inside kappa1. Its stop reason used to read "|e1| = 0.1848 >= kappa1 = 1".
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from auv_formation.config import load_config
from auv_formation.crossings import first_crossing
from auv_formation.engine import simulate, simulate_metrics
from auv_formation.governor_plan import profile
from auv_formation.montecarlo.draws import drawn_scenario
from auv_formation.montecarlo.spec import DrawSpec
from auv_formation.result import SimResult, Violation
from auv_formation.scenario import Scenario
from plant_sim.thruster_layout import A_GOV_D0, A_GOV_K, A_GOV_T, A_GOV_V0

ROOT = Path(__file__).resolve().parents[1]


@cache
def _governed_stop() -> tuple[Scenario, SimResult]:
    cfg = load_config(ROOT / "config" / "realistic.yaml", ["simulation.duration=1.0",
                                                           "thrusters.room=0.05"])
    sc, _ = drawn_scenario(cfg, DrawSpec(margin=0.05), 0)
    return sc, simulate(sc)


def test_a_stop_on_the_governed_bound_names_that_bound_not_kappa1() -> None:
    sc, r = _governed_stop()
    assert r.steps_done < sc.steps and r.stop_reason is not None
    (v,) = r.violations  # the stopping step's, and no crossing of kappa anywhere
    assert v.governed is not None and v.error == 1 and v.step == r.steps_done
    i = sc.names.index(v.follower)
    e1 = r.signals["e1"][v.step, i, v.channel]
    assert v.value == e1 and abs(e1) < v.kappa == sc.gains.kappa1[i, v.channel]
    act = sc.act[i]
    T = act[A_GOV_T, v.channel]
    d, _, _ = profile(act[A_GOV_D0, v.channel], act[A_GOV_V0, v.channel], T, v.t)
    assert v.t < T and v.governed == (float(d), act[A_GOV_K, v.channel])
    assert abs(e1 - d) >= act[A_GOV_K, v.channel]
    # every earlier step kept the law's error inside the governed bound
    ks = np.arange(v.step)
    dk = profile(act[A_GOV_D0, v.channel], act[A_GOV_V0, v.channel], T, ks * sc.dt)[0]
    assert np.all(np.abs(r.signals["e1"][ks, i, v.channel] - dk) < act[A_GOV_K, v.channel])
    assert r.stop_reason == v.describe()
    assert r.stop_reason.startswith(f"governed bound left: follower {v.follower} channel "
                                    f"{v.channel + 1} |e1 - d| = {abs(e1 - d):.4g} >= kappa1 "
                                    f"- D = {act[A_GOV_K, v.channel]:.4g}")
    assert "barrier crossed" not in r.stop_reason


def test_the_metrics_path_and_the_plants_words_are_the_engines() -> None:
    """simulate_metrics (Monte Carlo, sweep) gives the same reason, and the ROS plant's
    :func:`first_crossing` on the stopping step's errors (what the controller's
    acknowledgement carries) the same Violation."""
    sc, r = _governed_stop()
    assert simulate_metrics(sc).stop_reasons == [r.stop_reason]
    (v,) = r.violations
    i, k = sc.names.index(v.follower), v.step
    got = first_crossing(v.follower, sc.gains.kappa1[i], sc.gains.kappa2[i], sc.act[i], k,
                         sc.dt, r.signals["e1"][k, i], r.signals["e2"][k, i])
    assert got == v
    # the step before: nothing left
    assert first_crossing(v.follower, sc.gains.kappa1[i], sc.gains.kappa2[i], sc.act[i], k - 1,
                          sc.dt, r.signals["e1"][k - 1, i], r.signals["e2"][k - 1, i]) is None


def test_a_crossing_of_kappa_is_still_a_barrier_crossing() -> None:
    """Outside the governor (no thrusters: a (0, 5) array) e1 past kappa1 is named as ever."""
    none = np.zeros((0, 5))
    k1, k2 = np.full(5, 1.0), np.full(5, 2.0)
    e1, e2 = np.zeros(5), np.zeros(5)
    e1[2], e2[1] = -1.25, 2.5  # e2 of an earlier channel comes first: channel order
    v = first_crossing("auv7", k1, k2, none, 40, 0.01, e1, e2)
    assert v == Violation("auv7", 1, 2, 40, 0.4, 2.5, 2.0, None)
    assert v.describe() == ("barrier crossed: follower auv7 channel 2 |e2| = 2.5 >= kappa2 = 2 "
                            "at t = 0.40 s (step 40)")
    e2[1] = 0.0
    assert first_crossing("auv7", k1, k2, none, 40, 0.01, e1, e2).describe().startswith(
        "barrier crossed: follower auv7 channel 3 |e1| = 1.25 >= kappa1 = 1")
