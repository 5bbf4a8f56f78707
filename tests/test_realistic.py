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
from tests.oracles import node_path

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


# --- config/realistic.yaml, pinned -------------------------------------------------------------

REALISTIC = ROOT / "config" / "realistic.yaml"
#: ``config/realistic.yaml``, its first 60 s, as measured on the machine that pinned them (an
#: AMD EPYC, AVX2, 2026-12-18, with the resend ``transport.resend: true`` at tolerance 0.009,
#: the drift filter ``controller.drift_filter: 2`` and ``trigger.filter: 0.1``). A change of the
#: preset or of the thruster/filter order moves them (the previous preset, without the resend
#: at tolerance 0.008, sent 509 / 549; the held law at tolerance 0.04 without the drift filter
#: 456 / 565; the paper's law at tolerance 0.045, 565 / 601). They are not exact on every CPU:
#: with pose noise, loss and a trigger, one decision that differs in the last bit changes the
#: rest of the run. Between two CPUs the paper's-law preset gave messages -1.4 % / +2.7 %
#: apart, tail errors up to 38 %, min_margin_e2 up to 6.1 % and min_margin_e1 (set early,
#: before any decision differs) 2e-10: hence REALISTIC_BANDS, about twice those spreads.
REALISTIC_PINS = {
    "auv1": dict(wrench_messages=496,
                 tail_rms_e1_true=[0.009726886747, 0.01051572056, 0.01126162585, 0.002201762559,
                                   0.002048131261],
                 min_margin_e1=[1.376647453, 1.443451238, 1.555928473, 1.896313244,
                                1.847388402],
                 min_margin_e2=[1.725271735, 1.73430308, 1.713418794, 1.924855092,
                                1.915388549]),
    "auv2": dict(wrench_messages=526,
                 tail_rms_e1_true=[0.01018982122, 0.01315356557, 0.01009898448, 0.001955260487,
                                   0.002222489675],
                 min_margin_e1=[0.473010328, 0.6400398432, 0.6861676548, 0.9470891065,
                                0.9425570529],
                 min_margin_e2=[0.7274799725, 0.7505623353, 0.7530648849, 0.9332632818,
                                0.9171212616]),
}


def test_realistic_preset_is_what_its_file_says() -> None:
    c = load_config(REALISTIC)
    assert c.thrusters.enabled and c.thrusters.layout == "hover6"
    assert c.sensors.pose_noise_std == (0.02, 0.02, 0.02, math.radians(0.1), math.radians(0.1))
    assert (c.transport.drop_probability, c.transport.delay_steps,
            c.controller.link_delay_steps, c.transport.resend) == (0.1, 5, 5, True)
    assert (c.trigger.mode, c.trigger.filter, c.trigger.integral_reference,
            c.trigger.tolerance) == ("integral", 0.1, "raw", 0.009)
    assert (c.controller.hold, c.controller.hold_terms, c.controller.drift_filter) == (
        0.3, "alpha", 2.0)
    assert (c.thrusters.budget, c.thrusters.room) == (0.5, 0.25)


#: relative band of each pinned figure across CPUs (see REALISTIC_PINS)
REALISTIC_BANDS = {"wrench_messages": 0.05, "tail_rms_e1_true": 0.8, "min_margin_e1": 1e-8,
                   "min_margin_e2": 0.12}


def test_realistic_preset_short_run_is_pinned() -> None:
    """Every step run, no bound crossed, and the figures within REALISTIC_BANDS of the pins."""
    from auv_formation.engine import simulate_metrics

    cfg = load_config(REALISTIC, ["simulation.duration=60.0"])
    bm = simulate_metrics([cfg], progress=False)
    assert bm.steps_done == [6000] and bm.stop_reasons == [None]
    for name, fm in zip(cfg_names(cfg), bm.followers[0], strict=True):
        pin = REALISTIC_PINS[name]
        assert fm.constraint_violations == 0
        for key, band in REALISTIC_BANDS.items():
            np.testing.assert_allclose(np.asarray(getattr(fm, key), dtype=float), pin[key],
                                       rtol=band, err_msg=f"{name} {key}")


def cfg_names(cfg) -> list[str]:
    return [f.name for f in cfg.followers]


def test_with_thrusters_the_law_is_filtered_before_it_is_allocated() -> None:
    """With ``trigger.filter`` and thrusters the rule sees the allocated low-pass of the law's
    own u_bar (event_controller.control_row): the recorded u_bar is the unallocated law,
    whose 2 cm noise asks for far more than hover6 gives (the box allows about 1.1 m/s^2 in
    surge, 0.7 in sway), while every wrench sent is within the limits. Allocating the noisy
    law first (the previous order) would record a u_bar inside the box. Measured without the
    drift filter, which takes most of that noise out of the law (the preset's own law stays
    below 1.5 m/s^2 after 5 s)."""
    cfg = load_config(REALISTIC, ["simulation.duration=20.0", "controller.drift_filter=0.0"])
    sc = build_scenario(cfg)
    r = simulate(sc, progress=False, signals=("u_bar", "tau"))
    assert r.steps_done == 2000 and not r.violations
    planar = np.hypot(r.u_bar[..., 0], r.u_bar[..., 1])
    assert float(planar[500:].max()) > 3.0
    own = simulate(build_scenario(load_config(REALISTIC, ["simulation.duration=20.0"])),
                   progress=False, signals=("u_bar",))
    assert float(np.hypot(own.u_bar[500:, :, 0], own.u_bar[500:, :, 1]).max()) < 1.5
    # the wrenches sent: surge and sway within what six 250 N thrusters give (500 N each)
    tau = r.tau[r.sent]
    assert float(np.abs(tau[:, 0]).max()) <= 500.0 + 1e-6
    assert float(np.abs(tau[:, 1]).max()) <= 500.0 + 1e-6


def test_the_node_path_sends_the_engines_wrenches_on_the_realistic_preset() -> None:
    """The per-follower objects the ROS nodes use (observer and controller steppers, the plant
    with thrusters, noise, loss and delay), one step at a time (tests/oracles.node_path),
    against the compiled engine: the same events and poses over 3 s (one copy of the
    filter-then-allocate path)."""
    cfg = load_config(REALISTIC, ["simulation.duration=3.0"])
    sc = build_scenario(cfg)
    assert cfg.thrusters.enabled and cfg.controller.pose == "measured"
    run = node_path(cfg)
    eng = simulate(sc, progress=False, signals=("u_eq",))
    assert eng.steps_done == sc.steps and 0 < int(eng.sent.sum()) < sc.steps * sc.n
    np.testing.assert_array_equal(eng.sent, run["sent"])
    np.testing.assert_allclose(eng.eta[1:], run["eta"][1:], rtol=0, atol=1e-9)
    assert run["dropped"] > 0  # the 10 % loss is in it
