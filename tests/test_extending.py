"""docs/extending.md, "Add a trigger rule", replayed: its diffs are applied to a copy of the
package and the new whole-message mode runs there, so the walkthrough cannot go stale.

The copy is run in subprocesses (its own modules first on the path, its own numba cache):
the configuration and the command line accept the mode (they read the registry), the sweep
grids it, the engine runs it as plain Python (``NUMBA_DISABLE_JIT=1``: no compile of the whole
core) and the rule's kernel compiles under numba and decides as the plain-Python one does.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT

DOC = ROOT / "docs" / "extending.md"
SECTION = "## Add a trigger rule"
COPIED = ("auv_formation", "plant_sim", "msgs_adapters", "config")
MODE = "proportional"


def _section(text: str, title: str) -> str:
    assert title in text, f"{DOC} has no section {title!r}"
    return text.split(title, 1)[1].split("\n## ", 1)[0]


def _diffs(section: str) -> list[str]:
    return re.findall(r"```diff\n(.*?)```", section, flags=re.S)


def _files(patch: str) -> list[str]:
    return re.findall(r"^\+\+\+ b/(\S+)", patch, flags=re.M)


@pytest.fixture(scope="module")
def patch() -> str:
    blocks = _diffs(_section(DOC.read_text(), SECTION))
    assert blocks, "the walkthrough shows no diff"
    return "".join(blocks)


def test_the_walkthrough_touches_at_most_three_files(patch: str) -> None:
    files = _files(patch)
    assert len(set(files)) == len(files) <= 3, files
    assert all((ROOT / f).is_file() for f in files), files


@pytest.fixture(scope="module")
def extended(patch: str, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the package with the walkthrough's diffs applied."""
    root = tmp_path_factory.mktemp("extended")
    for d in COPIED:
        shutil.copytree(ROOT / d, root / d, ignore=shutil.ignore_patterns("__pycache__"))
    (root / "walkthrough.diff").write_text(patch)
    done = subprocess.run(["git", "apply", "--verbose", "walkthrough.diff"], cwd=root,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, f"docs/extending.md's diffs no longer apply:\n{done.stderr}"
    return root


_SCRIPT = r"""
import json, sys
import numpy as np
from auv_formation.triggers import registry
assert registry.__file__.startswith(sys.argv[1]), registry.__file__  # the copy, not the tree
from auv_formation.config import load_config
from auv_formation.scenario import build_scenario
from auv_formation.triggers import TRIGGER_STATE
from auv_formation.triggers.dispatch import message_decide
out = {"codes": registry.MODE_CODES, "message": list(registry.MESSAGE_MODES)}
E = "config/efficient.yaml"
# the kernel on rows: the same random inputs in every process
sc = build_scenario(load_config(E, ["trigger.mode=%(mode)s", "trigger.sigma=0.5"]))
rng = np.random.default_rng(11)
tstate = np.zeros((sc.n, TRIGGER_STATE))
held = np.zeros((sc.n, 5))
lout = rng.normal(0.0, 0.01, (sc.n, 6, 5))
fired = []
for k in range(60):
    lout = lout + rng.normal(0.0, 0.01, lout.shape)  # the law's outputs drift
    d = message_decide("%(mode)s", sc.trigger.stacked, tstate, k == 0, held, lout,
                       sc.gains.stacked, sc.law_options, sc.dt)
    fired.append(d.fired[:, 0].tolist())
    held = d.held
out["decide_fired"] = fired
from auv_formation.triggers import dispatch
out["compiled"] = bool(getattr(dispatch._message_rows, "signatures", None))
if sys.argv[2] == "engine":
    from auv_formation.cli import build_parser
    from auv_formation.engine import simulate
    from auv_formation.sweep import DEFAULT_MODES, build_points
    from plant_sim.model import kinematics
    out["cli"] = build_parser().parse_args(["simulate", E, "--trigger", "%(mode)s"]).trigger
    out["sweep_default"] = "%(mode)s" in DEFAULT_MODES
    pts = build_points(E, modes=("%(mode)s",), steps=10, tolerance_factors=(0.5, 1.0))
    out["sweep_points"] = [[p.mode, p.factor, p.config.trigger.mode] for p in pts]
    D = "simulation.duration=1.5"
    def run(*o):
        return simulate(load_config(E, [D, *o]), progress=False)
    a = run("trigger.mode=%(mode)s", "trigger.sigma=0.0")
    b = run("trigger.mode=vector", "trigger.sigma=0.0")
    out["sigma0_sent"] = [int(a.sent.sum()), int(b.sent.sum())]
    out["sigma0_equal"] = bool(np.array_equal(a.sent, b.sent) and np.array_equal(a.eta, b.eta)
                               and np.array_equal(a.signals["tau"], b.signals["tau"]))
    # the rule alone: without the preset's mismatch cap (trigger.cap, which every rule adds)
    cfg = load_config(E, [D, "trigger.mode=%(mode)s", "trigger.sigma=0.5", "trigger.cap=0.0"])
    sc = build_scenario(cfg)
    r = simulate(cfg, progress=False)
    K = r.steps_done
    # the input applied before step k's decision: the wrench held since k - 1 at eta_k
    before = kinematics(r.eta[1:K], r.signals["tau"][:K - 1] / sc.params.mass_diag)
    ub = r.signals["u_bar"][1:K]
    ratio = np.max(np.abs(before - ub) / (sc.trigger.tol_u + 0.5 * np.abs(ub)), axis=-1)
    out["steps"] = [K, r.steps]
    out["sent"] = r.sent[1:K].tolist()
    out["ratio"] = ratio.tolist()
    out["violations"] = len(r.violations)
print(json.dumps(out))
"""


def _run(root: Path, what: str, jit: bool) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(root / "numba-cache"),
           "PYTHONPATH": str(root)}
    env.pop("NUMBA_DISABLE_JIT", None)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run([sys.executable, "-c", _SCRIPT % {"mode": MODE}, str(root), what],
                          cwd=root, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def plain(extended: Path) -> dict:
    return _run(extended, "engine", jit=False)


def test_the_new_mode_is_registered_after_the_others(plain: dict) -> None:
    from auv_formation.triggers.registry import MESSAGE_MODES, MODE_CODES

    assert plain["codes"] == {**MODE_CODES, MODE: len(MODE_CODES)}  # earlier codes unchanged
    assert plain["message"] == [*MESSAGE_MODES, MODE]


def test_the_configuration_the_command_line_and_the_sweep_take_it(plain: dict) -> None:
    assert plain["cli"] == MODE
    assert plain["sweep_default"] is True
    # one time-triggered run with the whole-message design, then the tolerance grid
    assert plain["sweep_points"] == [["time", None, "time"], [MODE, 0.5, MODE],
                                     [MODE, 1.0, MODE]]


def test_with_sigma_zero_it_is_the_vector_rule_bit_for_bit(plain: dict) -> None:
    sent, vector = plain["sigma0_sent"]
    assert sent == vector and sent > 2  # events after the first step
    assert plain["sigma0_equal"] is True


def test_it_sends_exactly_when_its_formula_says(plain: dict) -> None:
    """Every step after the first: sent if and only if max_j |m_j| / (tol_u,j + sigma
    |u_bar_j|) >= 1 (the preset's trigger.cap off), the mismatch recomputed from the recorded
    pose, wrench and u_bar (to 1e-9 of the threshold: the rotation is recomputed outside the
    kernel)."""
    K, steps = plain["steps"]
    assert K == steps and plain["violations"] == 0
    sent = np.array(plain["sent"], dtype=bool)
    ratio = np.array(plain["ratio"])
    assert sent.shape == ratio.shape == (K - 1, 2)
    assert np.all(ratio[sent] >= 1.0 - 1e-9)
    assert np.all(ratio[~sent] < 1.0 + 1e-9)
    assert 2 < sent.sum() < sent.size // 2  # it fires, and it holds more often than not


def test_the_rule_compiles_and_decides_as_plain_python(extended: Path, plain: dict) -> None:
    compiled = _run(extended, "decide", jit=True)
    assert compiled["compiled"] is True and plain["compiled"] is False
    assert compiled["decide_fired"] == plain["decide_fired"]
    fired = np.array(plain["decide_fired"], dtype=bool)
    assert fired[0].all() and 0 < fired[1:].sum() < fired[1:].size
