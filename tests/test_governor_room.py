"""``thrusters.room``: the share of kappa1 the reference governor must leave to the law's own
error (auv_formation/governor_plan.py; docs/choices.md, "Thrusters" and "Pose noise, loss and
delay together").

The rule is exact at its edge (a room just above a follower's own refuses it, one just below
admits it), its refusal names the key it comes from, the Monte Carlo draws obey it, and a bad
value is one line naming the key.
"""

from __future__ import annotations

import numpy as np
import pytest

from auv_formation.cli import main
from auv_formation.config import ConfigError, load_config
from auv_formation.config.thrusters import follower_layouts
from auv_formation.governor_plan import GOVERNOR_ROOM, admissible_thrust
from auv_formation.montecarlo.draws import drawn_scenario
from auv_formation.montecarlo.spec import DrawSpec
from auv_formation.scenario import build_scenario
from plant_sim.thruster_layout import A_GOV_K, A_GOV_T
from tests.conftest import ROOT

THR = ROOT / "config" / "thrusters.yaml"
REALISTIC = ROOT / "config" / "realistic.yaml"


def _rooms(sc: object) -> np.ndarray:
    """(N, 5) the governed room over kappa1 of every channel (inf where nothing is governed)."""
    act, k1 = sc.act, sc.gains.kappa1  # type: ignore[attr-defined]
    on = act[:, A_GOV_T, :5] > 0.0
    return np.where(on, act[:, A_GOV_K, :5] / k1, np.inf)


def test_the_room_rule_is_exact_at_the_followers_own_room() -> None:
    cfg = load_config(THR, ["simulation.duration=0.1"])
    assert cfg.thrusters.room == GOVERNOR_ROOM == 0.05  # the default, thrusters.yaml unchanged
    share = _rooms(build_scenario(cfg))
    i, j = np.unravel_index(int(np.argmin(share)), share.shape)
    r = float(share[i, j])
    assert 0.05 < r < 1.0
    below = load_config(THR, [f"thrusters.room={r - 1e-6!r}"])  # just below: admitted
    with pytest.raises(ConfigError) as exc:
        load_config(THR, [f"thrusters.room={r + 1e-6!r}"])
    msg = str(exc.value)
    assert msg.startswith(f"followers[{i}].initial_error[{j}] = "), msg
    assert "(thrusters.room)" in msg and f"of kappa1 = {cfg.followers[i].kappa1:g}" in msg, msg
    # admissible_thrust, the Monte Carlo's rule, draws the same line
    lay = follower_layouts(cfg)[i]
    e1 = np.asarray(cfg.followers[i].initial_error, dtype=float)
    above = load_config(THR, [f"thrusters.room={r + 1e-6!r}"], kernels=False)
    assert admissible_thrust(below, i, lay, e1)[j]
    assert not admissible_thrust(above, i, lay, e1)[j]


def test_monte_carlo_draws_leave_the_room_the_preset_asks() -> None:
    """Every governed channel of every drawn run leaves at least ``thrusters.room`` of kappa1
    (realistic.yaml's), where the default 5 % lets the draws come within 6 % (seed 0)."""
    for room in (0.05, 0.25):
        cfg = load_config(REALISTIC, ["simulation.duration=1.0", f"thrusters.room={room}"])
        low = np.inf
        for seed in range(12):
            sc, _ = drawn_scenario(cfg, DrawSpec(margin=0.05), seed)
            share = _rooms(sc)
            assert np.all(share >= room - 1e-12), (room, seed, share.min())
            low = min(low, float(share.min()))
        assert low < 0.1 if room == 0.05 else low >= 0.25


@pytest.mark.parametrize("value", ["0", "1", "-0.1", "1.5"])
def test_a_bad_room_is_one_line_naming_the_key(value: str,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ConfigError) as exc:
        load_config(THR, [f"thrusters.room={value}"])
    assert str(exc.value).startswith(f"thrusters.room = {float(value)!r}: must be in (0, 1)")
    rc = main(["simulate", str(THR), "--set", f"thrusters.room={value}"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "thrusters.room" in err, err
