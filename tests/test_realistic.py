"""``trigger.integral_reference: raw`` and ``config/realistic.yaml`` (docs/choices.md, "Pose
noise, loss and delay together").

* The option's decision, recomputed here from the run's recorded law ``u_bar`` and held input
  by numpy: the integral rule integrates ``held - u_bar`` (the raw law), the cap compares
  ``held - y`` (the low-pass), an event sends ``y``. The same reconstruction with the
  filtered reference (``held - y`` in the integral: what the rule does with the key
  ignored) does not give the run's events.
* Its configuration rule: ``raw`` needs the integral rule and a filter; a bad value is one
  line naming the key, exit status 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_formation.cli import main
from auv_formation.config import ConfigError, load_config
from auv_formation.engine import simulate
from auv_formation.scenario import build_scenario
from tests.conftest import ROOT

EFFICIENT = ROOT / "config" / "efficient.yaml"
H = 0.01
TAU, TOL, CAP = 0.2, 0.01, 20.0
NOISE = (f"sensors.pose_noise_std=[0.02, 0.02, 0.02, {math.radians(0.1)!r}, "
         f"{math.radians(0.1)!r}]")
# channels transport: the plant holds u_eq itself, so the held input before step k's decision
# is the recorded u_eq of step k - 1, exactly
BASE = ["simulation.duration=5.0", NOISE, "sensors.seed=3", "transport.mode=channels",
        f"trigger.filter={TAU}", f"trigger.tolerance={TOL}"]


def _replay(u_bar: np.ndarray, u_eq: np.ndarray, tol_v: np.ndarray, tol_u: np.ndarray,
            reference: str) -> tuple[np.ndarray, np.ndarray]:
    """The integral rule with the cap, replayed from a run's record: (K, N) events and the
    (K, N, 5) low-pass ``y`` (docs/choices.md: ``I <- I + h (u_a - r)``, ``r = u_bar`` (raw)
    or ``y`` (filtered); fire at ``max_j |I_j| / tol_v,j >= 1`` or ``max_j |u_a,j - y_j| /
    tol_u,j >= cap``)."""
    g = 1.0 - math.exp(-H / TAU)
    k_steps, n, _ = u_bar.shape
    y = np.empty_like(u_bar)
    y[0] = u_bar[0]
    integral = np.zeros((n, 5))
    fired = np.zeros((k_steps, n), dtype=bool)
    fired[0] = True
    for k in range(1, k_steps):
        y[k] = y[k - 1] + g * (u_bar[k] - y[k - 1])
        held = u_eq[k - 1]
        integral += H * (held - (u_bar[k] if reference == "raw" else y[k]))
        fire = (np.abs(integral) / tol_v).max(axis=1) >= 1.0
        fire |= (np.abs(held - y[k]) / tol_u).max(axis=1) >= CAP
        fired[k] = fire
        integral[fire] = 0.0
    return fired, y


@pytest.fixture(scope="module")
def raw_run():
    sc = build_scenario(load_config(EFFICIENT, [*BASE, "trigger.integral_reference=raw"]))
    return sc, simulate(sc, progress=False, signals=("u_bar", "u_eq"))


def test_raw_reference_fires_on_the_integral_of_the_raw_mismatch(raw_run) -> None:
    sc, r = raw_run
    assert r.steps_done == 500 and not r.violations
    tol_v, tol_u = sc.trigger.tol_v, sc.trigger.tol_u
    fired, y = _replay(r.u_bar, r.u_eq, tol_v, tol_u, "raw")
    np.testing.assert_array_equal(r.sent, fired)
    # it sends the low-pass, not the raw law
    np.testing.assert_allclose(r.u_eq[r.sent], y[r.sent], rtol=1e-10, atol=1e-12)
    assert np.median(np.abs(r.u_eq[r.sent] - r.u_bar[r.sent])) > 0.05
    # the filtered reference (the key ignored) decides otherwise on this very record
    other, _ = _replay(r.u_bar, r.u_eq, tol_v, tol_u, "filtered")
    assert int((other != r.sent).sum()) > 100


def test_filtered_reference_is_the_default_and_replays_as_filtered() -> None:
    sc = build_scenario(load_config(EFFICIENT, BASE))
    assert sc.config.trigger.integral_reference == "filtered"
    r = simulate(sc, progress=False, signals=("u_bar", "u_eq"))
    fired, _ = _replay(r.u_bar, r.u_eq, sc.trigger.tol_v, sc.trigger.tol_u, "filtered")
    np.testing.assert_array_equal(r.sent, fired)


@pytest.mark.parametrize("over,rule", [
    (["trigger.integral_reference=raw"], "trigger.filter > 0"),  # efficient.yaml: no filter
    (["trigger.integral_reference=raw", "trigger.filter=0.2", "trigger.mode=vector"],
     "trigger.mode: integral"),
    (["trigger.integral_reference=noisy"], "filtered"),
])
def test_bad_integral_reference_is_one_config_error(over: list[str], rule: str) -> None:
    with pytest.raises(ConfigError, match=r"trigger\.integral_reference") as err:
        load_config(EFFICIENT, over)
    assert rule in str(err.value) and "\n" not in str(err.value)


def test_bad_integral_reference_on_the_command_line_is_one_line_exit_2(
        capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["simulate", str(EFFICIENT), "--set", "trigger.integral_reference=raw",
               "--steps", "3", "--no-progress"])
    out = capsys.readouterr()
    lines = [x for x in out.err.strip().splitlines() if x.strip()]
    assert rc == 2 and out.out == "" and len(lines) == 1 and "Traceback" not in out.err
    assert lines[0].startswith("config error: trigger.integral_reference = 'raw'"), lines[0]
    assert "trigger.filter > 0" in lines[0]
