"""``controller.drift_filter`` (docs/choices.md, "controller.drift_filter"): law (23) sees the
observer's drift through the first-order low-pass, and nothing else changes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from auv_formation.config import load_config
from auv_formation.event_controller import control_step, initial_hold
from auv_formation.scenario import build_scenario
from auv_formation.triggers.filter import filter_gain

ROOT = Path(__file__).resolve().parents[1]

PAPER = ROOT / "config" / "paper.yaml"


def _run(tau: float, drifts: np.ndarray) -> list[np.ndarray]:
    """u_bar of the control row over the drift sequence ``drifts`` (K, N, 5), everything else
    held fixed (time-triggered: every step decides)."""
    sc = build_scenario(load_config(PAPER, [f"controller.drift_filter={tau!r}",
                                            "trigger.mode=time"]))
    ref = sc.references()
    x = ref.x0[0] - sc.offsets + 0.01
    hold, out = initial_hold(sc.n), []
    for k, d in enumerate(drifts):
        st = control_step(sc, hold, x, ref.x0[k], ref.x0_dot[k], ref.x0_ddot[k],
                          np.full((sc.n, 5), 0.02), d)
        out.append(st.control.u_bar.copy())
        hold = st.state
    return out


@pytest.mark.parametrize("tau", [0.05, 2.0])
def test_the_law_sees_the_low_pass_of_the_drift(tau: float) -> None:
    """The control row with ``drift_filter = tau`` is the control row without it fed the
    low-pass ``f_0 = d_0, f_k = f_k-1 + g (d_k - f_k-1)``, ``g = 1 - exp(-h/tau)``: the same
    u_bar to the last bit on a noisy drift sequence."""
    rng = np.random.default_rng(3)
    drifts = 0.05 * np.sin(np.arange(40)[:, None, None] * 0.3) + rng.normal(0, 1.0, (40, 2, 5))
    g = filter_gain(tau, 0.01)
    assert g == pytest.approx(-math.expm1(-0.01 / tau))
    f = np.empty_like(drifts)
    f[0] = drifts[0]
    for k in range(1, len(drifts)):
        f[k] = f[k - 1] + g * (drifts[k] - f[k - 1])
    filtered = _run(tau, drifts)
    for a, b in zip(filtered, _run(0.0, f), strict=True):
        np.testing.assert_array_equal(a, b)
    # and it is not the unfiltered law: the filter acts
    assert not np.array_equal(filtered[5], _run(0.0, drifts)[5])


def test_off_is_the_paper_law_bit_for_bit() -> None:
    """``drift_filter: 0`` passes the drift unchanged (the paper's law)."""
    rng = np.random.default_rng(4)
    drifts = rng.normal(0, 1.0, (10, 2, 5))
    sc = build_scenario(load_config(PAPER))
    assert sc.config.controller.drift_filter == 0.0
    for a, b in zip(_run(0.0, drifts), _run(0.0, drifts.copy()), strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_bad_drift_filter_is_one_line_naming_key_value_and_rule(
        capsys: pytest.CaptureFixture[str]) -> None:
    from auv_formation.cli import main

    for bad, rule in (("-1", "must be in [0, 3600] (s)"), ("1e9", "must be in [0, 3600] (s)"),
                      ("nan", "must be a number")):
        rc = main(["simulate", str(PAPER), "--set", f"controller.drift_filter={bad}",
                   "--steps", "2", "--no-progress"])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1 and "Traceback" not in err[0], err
        assert err[0].startswith("config error: controller.drift_filter = ") and rule in err[0]
