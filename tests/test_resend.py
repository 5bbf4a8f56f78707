"""``transport.resend`` (docs/choices.md, "Pose noise, loss and delay together"): an event whose
wrench the link lost is followed by a fresh event ``delay_steps + 1`` steps later, the step
whose pose would carry the plant's missing receipt, unless the trigger fired before.

The facts checked on engine runs, against the link's own loss draw of every event
(:func:`plant_sim.link.wrench_lost`, the draw the plant's link makes):

* with the resend, no lost event waits longer than ``delay_steps + 1`` steps for the next
  event, and some wait exactly that (the resend fired, not the rule); without it, some lost
  events wait longer (so the check above is not vacuous);
* on a link that loses nothing the resend changes nothing, bit for bit;
* a resend that cannot work is refused in one line (exit status 2).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from auv_formation.cli import main
from auv_formation.config import load_config
from auv_formation.engine import simulate
from plant_sim.link import wrench_lost
from tests.conftest import ROOT

EFFICIENT = ROOT / "config" / "efficient.yaml"
DELAY = 5
LOSSY = ["simulation.duration=20.0", f"transport.delay_steps={DELAY}",
         f"controller.link_delay_steps={DELAY}", "transport.drop_probability=0.2",
         "transport.seed=4"]


def _waits_after_losses(resend: bool) -> list[int]:
    """Steps from each lost event to the next event, every follower."""
    cfg = load_config(EFFICIENT, [*LOSSY, f"transport.resend={str(resend).lower()}"])
    r = simulate(cfg, progress=False)
    tr = cfg.transport
    waits = []
    for i in range(r.sent.shape[1]):
        steps = np.flatnonzero(r.sent[:, i])
        for k, nxt in itertools.pairwise(steps):
            if wrench_lost(tr.drop_probability, tr.seed, i, int(k)):
                waits.append(int(nxt - k))
    return waits


def test_a_lost_wrench_is_followed_by_an_event_by_the_step_of_its_receipt() -> None:
    waits = _waits_after_losses(True)
    assert len(waits) > 20
    assert max(waits) <= DELAY + 1
    assert waits.count(DELAY + 1) > 0  # resends, not only the rule firing early
    assert max(_waits_after_losses(False)) > DELAY + 1


def test_on_a_link_that_loses_nothing_the_resend_changes_nothing() -> None:
    base = ["simulation.duration=20.0", f"transport.delay_steps={DELAY}",
            f"controller.link_delay_steps={DELAY}"]
    a = simulate(load_config(EFFICIENT, base), progress=False)
    b = simulate(load_config(EFFICIENT, [*base, "transport.resend=true"]), progress=False)
    assert np.array_equal(a.sent, b.sent) and np.array_equal(a.eta, b.eta)


@pytest.mark.parametrize("override", ["transport.mode=channels", "trigger.mode=switching"])
def test_a_resend_that_cannot_work_is_one_line_exit_2(
        override: str, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["simulate", str(EFFICIENT), "--set", "transport.resend=true", "--set", override,
               "--steps", "3", "--no-progress"])
    out = capsys.readouterr()
    lines = [x for x in out.err.strip().splitlines() if x.strip()]
    assert rc == 2 and len(lines) == 1 and "Traceback" not in out.err, out.err
    assert lines[0].startswith("config error: transport.resend = True"), lines[0]
