"""The trigger's input filter (``trigger.filter``, docs/choices.md "Pose noise"): the rule on
the kernel (exact first-order step, off = untouched, noise attenuation), what the closed loop
sends (the filtered u_bar, computed here independently from the recorded u_bar), and what it
does with centimetre pose noise (messages, true tracking error, barriers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_formation.config import ConfigError, load_config
from auv_formation.engine import simulate
from auv_formation.scenario import build_scenario
from auv_formation.triggers.filter import filter_gain, filter_inputs
from auv_formation.triggers.layout import (
    TC_GATE,
    TG_FILT,
    TRIGGER_CONSTANTS,
    TRIGGER_STATE,
    TS_EF,
    TS_UF,
)
from tests.conftest import ROOT

EFFICIENT = ROOT / "config" / "efficient.yaml"
H = 0.01
NOISE = (f"sensors.pose_noise_std=[0.01, 0.01, 0.01, {math.radians(0.5)!r}, "
         f"{math.radians(0.5)!r}]")


def _tc(n: int, gain: float) -> np.ndarray:
    tc = np.zeros((n, TRIGGER_CONSTANTS, 5))
    tc[:, TC_GATE, TG_FILT] = gain
    return tc


def test_filter_gain_is_the_exact_step_and_zero_when_off() -> None:
    assert filter_gain(0.0, H) == 0.0
    assert filter_gain(0.1, H) == pytest.approx(1.0 - math.exp(-0.1), rel=1e-15)
    assert 0.0 < filter_gain(1e-3, H) < 1.0 and filter_gain(1e-3, H) == pytest.approx(1.0, rel=1e-4)


def test_off_passes_the_inputs_through_and_keeps_the_state() -> None:
    rng = np.random.default_rng(1)
    u, e2 = rng.normal(size=(3, 5)), rng.normal(size=(3, 5))
    st = np.full((3, TRIGGER_STATE), 7.0)
    for first in (True, False):
        uf, ef = filter_inputs(_tc(3, 0.0), st, first, u, e2)
        np.testing.assert_array_equal(uf, u)
        np.testing.assert_array_equal(ef, e2)
    assert np.all(st == 7.0)


def test_first_step_starts_at_the_input_then_a_step_response_is_exp() -> None:
    tau = 0.25
    g = filter_gain(tau, H)
    st = np.zeros((1, TRIGGER_STATE))
    u0, e0 = np.full((1, 5), -2.0), np.full((1, 5), 0.5)
    uf, ef = filter_inputs(_tc(1, g), st, True, u0, e0)
    np.testing.assert_array_equal(uf, u0)
    np.testing.assert_array_equal(ef, e0)
    u1, e1 = np.full((1, 5), 3.0), np.full((1, 5), -1.0)
    for n in range(1, 101):
        uf, ef = filter_inputs(_tc(1, g), st, False, u1, e1)
        decay = math.exp(-n * H / tau)  # tau y' = u - y, u held
        np.testing.assert_allclose(uf, 3.0 + (-2.0 - 3.0) * decay, rtol=1e-12)
        np.testing.assert_allclose(ef, -1.0 + (0.5 + 1.0) * decay, rtol=1e-12)
    np.testing.assert_array_equal(st[0, TS_UF:TS_UF + 5], uf[0])
    np.testing.assert_array_equal(st[0, TS_EF:TS_EF + 5], ef[0])


def test_white_noise_is_attenuated_as_an_ar1_filter_predicts() -> None:
    """Stationary variance of y_k = y_k-1 + g (u_k - y_k-1) for white u of variance s^2 is
    g s^2 / (2 - g): with tau = 0.1 s, h = 0.01 s the spread falls to 0.22 of the input's."""
    g = filter_gain(0.1, H)
    rng = np.random.default_rng(7)
    u = rng.normal(scale=1.5, size=(40000, 1, 5))
    st = np.zeros((1, TRIGGER_STATE))
    out = np.empty_like(u)
    for k in range(u.shape[0]):
        out[k], _ = filter_inputs(_tc(1, g), st, k == 0, u[k], u[k])
    got = out[1000:].std(axis=0)[0]
    want = 1.5 * math.sqrt(g / (2.0 - g))
    assert want == pytest.approx(1.5 * 0.2235, rel=1e-3)
    np.testing.assert_allclose(got, want, rtol=0.05)


def test_rows_are_independent() -> None:
    g = filter_gain(0.2, H)
    rng = np.random.default_rng(3)
    u, e = rng.normal(size=(4, 5)), rng.normal(size=(4, 5))
    many = np.zeros((4, TRIGGER_STATE))
    alone = [np.zeros((1, TRIGGER_STATE)) for _ in range(4)]
    for k in range(5):
        uf, ef = filter_inputs(_tc(4, g), many, k == 0, u * (k + 1), e - k)
        for i in range(4):
            ufi, efi = filter_inputs(_tc(1, g), alone[i], k == 0, u[i:i + 1] * (k + 1),
                                     e[i:i + 1] - k)
            np.testing.assert_array_equal(uf[i], ufi[0])
            np.testing.assert_array_equal(ef[i], efi[0])


@pytest.mark.parametrize("over,key", [
    (["trigger.filter=-0.1"], r"trigger\.filter"),
    (["trigger.filter=.inf"], r"trigger\.filter"),
    (["trigger.filter=1000.0"], r"trigger\.filter"),  # longer than the run
])
def test_bad_filter_settings_are_one_line_config_errors(over: list[str], key: str) -> None:
    with pytest.raises(ConfigError, match=key):
        load_config(EFFICIENT, over)


def test_a_zero_filter_is_the_unfiltered_run_bit_for_bit() -> None:
    base = ["simulation.duration=3.0", NOISE, "sensors.seed=2"]
    a = simulate(load_config(EFFICIENT, base), progress=False, signals=("u_eq", "e1"))
    b = simulate(load_config(EFFICIENT, [*base, "trigger.filter=0.0"]), progress=False,
                 signals=("u_eq", "e1"))
    np.testing.assert_array_equal(a.sent, b.sent)
    np.testing.assert_array_equal(a.u_eq, b.u_eq)
    np.testing.assert_array_equal(a.eta, b.eta)


# --- closed loop with pose noise ---------------------------------------------------------------

STEPS = 3000  # 30 s
TAU, TOL = 0.1, 0.01


def _run(mode: str, *extra: str):
    cfg = load_config(EFFICIENT, [f"trigger.mode={mode}", f"simulation.duration={STEPS * H}",
                                  NOISE, "sensors.seed=3", *extra])
    sc = build_scenario(cfg)
    return sc, simulate(sc, progress=False, signals=("u_bar", "u_eq", "e1", "e2", "e1_true"))


def _offline_filter(u_bar: np.ndarray, tau: float) -> np.ndarray:
    g = 1.0 - math.exp(-H / tau)
    y = np.empty_like(u_bar)
    y[0] = u_bar[0]
    for k in range(1, u_bar.shape[0]):
        y[k] = y[k - 1] + g * (u_bar[k] - y[k - 1])
    return y


@pytest.fixture(scope="module", params=["integral", "lyapunov"])
def noisy(request):
    mode = request.param
    return (mode, _run(mode)[1],
            _run(mode, f"trigger.filter={TAU}", f"trigger.tolerance={TOL}"))


def _true_tail(r) -> float:
    e = r.e1_true[r.steps // 2:]
    return float(np.sqrt((e ** 2).mean(axis=0)).max())


def test_the_filtered_rule_sends_the_filtered_u_bar(noisy) -> None:
    _, _, (_, r) = noisy
    uf = _offline_filter(r.u_bar, TAU)  # from the law's recorded u_bar, by numpy
    assert np.array_equal(r.fired.all(axis=2), r.fired.any(axis=2))
    np.testing.assert_allclose(r.u_eq[r.sent], uf[r.sent], rtol=1e-10, atol=1e-12)
    # and not the raw law: the noise makes them differ by far more than rounding
    assert np.median(np.abs(r.u_eq[r.sent] - r.u_bar[r.sent])) > 0.05


def test_with_pose_noise_the_filter_saves_messages_at_a_bounded_accuracy_cost(noisy) -> None:
    """Measured (30 s, seed 3): without the filter both rules fire on >= 90 % of the steps;
    with tau = 0.1 s and the tolerance at the 1 cm noise, on <= 20 %, and the true tail error
    stays within 1.5x of the unfiltered one (about 1.1-1.3x)."""
    mode, raw, (_, filt) = noisy
    assert raw.steps_done == filt.steps_done == STEPS
    assert not raw.violations and not filt.violations
    p_raw, p_filt = raw.sent.mean(), filt.sent.mean()
    assert p_raw >= 0.90, (mode, p_raw)
    assert p_filt <= 0.20, (mode, p_filt)
    assert _true_tail(filt) < 1.5 * _true_tail(raw), (mode, _true_tail(filt), _true_tail(raw))
    # the law's e1 carries the sensor noise, the true error does not: e1 - e1_true = noise
    noise = (r := filt).e1[:, :, 0] - r.e1_true[:, :, 0]
    assert 0.007 < float(noise.std()) < 0.013
